"""Figures of the paper, drawn with matplotlib (Agg backend, PNG files)."""
