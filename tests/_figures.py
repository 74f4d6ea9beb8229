"""Figures as a reader sees them (probe21b): ``saved_figures(monkeypatch)`` records every
figure saved through ``Figure.savefig`` while a test runs, each with whether its titles,
axis labels and texts lie inside the figure as saved (a title that runs past the edge is
cut off in the PNG), so that tests assert on the figure's content, not on a snapshot."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from matplotlib.figure import Figure


@dataclass
class Saved:
    fig: Any
    path: str
    inside: bool          # every title, suptitle, axis label and text inside the figure
    outside: list[str]    # the texts that are not


def _texts(fig: Any) -> list[Any]:
    out = [fig._suptitle] if fig._suptitle is not None else []
    for ax in fig.axes:
        out += [ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label,
                *ax.texts]
    out += list(fig.texts)
    return [t for t in out if t.get_text() and t.get_visible()]


def saved_figures(monkeypatch: Any) -> list[Saved]:
    figs: list[Saved] = []
    real = Figure.savefig

    def savefig(self, fname, *args, **kwargs):
        self.canvas.draw()
        frame = self.bbox
        bad = []
        if kwargs.get("bbox_inches") != "tight":      # "tight" grows the frame to fit
            for t in _texts(self):
                b = t.get_window_extent()
                if not (b.x0 >= frame.x0 - 1 and b.x1 <= frame.x1 + 1
                        and b.y0 >= frame.y0 - 1 and b.y1 <= frame.y1 + 1):
                    bad.append(t.get_text())
        figs.append(Saved(self, str(fname), not bad, bad))
        return real(self, fname, *args, **kwargs)
    monkeypatch.setattr(Figure, "savefig", savefig)
    return figs
