"""Quantities the scenarios report, from time series (window = the last seconds)."""

from __future__ import annotations

import csv
import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from ..nonlinear.simulate import amplitude_spectrum as spectrum
from ..nonlinear.simulate import window_frequency

__all__ = ["window_summary", "spectrum", "write_json_and_csv"]


def window_summary(t: np.ndarray, r: dict[str, Any], window: float) -> dict[str, Any]:
    """amplitude (half peak-to-peak of psi), spectral peak (null with a note when the
    window holds no oscillation or only round-off), q_max, mean powers (docs/outputs.md)."""
    sel = t >= t[-1] - window - 1e-12
    psi = r["psi"][sel]
    freq, note = window_frequency(t, r["psi"], window)
    out: dict[str, Any] = {
        "amplitude_rad": float(0.5 * (psi.max() - psi.min())),
        "frequency_hz": freq,
        "q_max_m": float(np.max(np.abs(r["q_absmax"][sel]))) if "q_absmax" in r else None,
        "mean_slip_power_w": float(np.mean(r["P_slip"][sel])) if "P_slip" in r else None,
        "mean_tow_power_w": float(np.mean(r["P_tow"][sel])) if "P_tow" in r else None,
        # the accuracy monitor (docs/outputs.md): the energy residual at the end, and
        # whether the FMU warned that it exceeded its energy_tolerance
        "energy_residual": (float(r["energy_residual"][-1]) if "energy_residual" in r
                            else None),
        "accuracy_warning": bool(r.get("accuracy_warnings")),
    }
    if note:
        out["frequency_note"] = note   # why frequency_hz is null
    return out


def write_json_and_csv(out: Path, stem: str, data: dict[str, Any], header: list[str],
                       rows: Iterable[list[Any]]) -> None:
    """``out/STEM.json`` (all of ``data``) and ``out/STEM.csv`` (``header``, ``rows``):
    the scenarios' two result files, ``out`` made if missing."""
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{stem}.json").write_text(json.dumps(data, indent=1, default=float))
    with (out / f"{stem}.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
