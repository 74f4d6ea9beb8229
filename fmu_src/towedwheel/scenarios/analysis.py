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

__all__ = ["window_summary", "spectrum", "write_json_and_csv", "amplitude_change",
           "unsettled_speeds", "SETTLED_CHANGE"]

#: a run whose amplitude changes by more than this fraction between the two halves of its
#: window has not settled (a longer t_end would move it)
SETTLED_CHANGE = 0.05


def amplitude_change(t: np.ndarray, psi: np.ndarray, window: float) -> float:
    """(a2 - a1) / max(a1, a2): the change of the half peak-to-peak amplitude of psi from
    the first half of the window (the last ``window`` s) to its second half; 0 when psi
    is constant there.  Positive: still growing, negative: still decaying."""
    t0 = t[-1] - window
    sel = t >= t0 - 1e-12
    tw, pw = t[sel], psi[sel]
    mid = t0 + 0.5 * window
    first, second = pw[tw <= mid], pw[tw >= mid]
    if first.size < 2 or second.size < 2:
        return 0.0
    a1, a2 = 0.5 * float(np.ptp(first)), 0.5 * float(np.ptp(second))
    big = max(a1, a2)
    return (a2 - a1) / big if big > 0.0 else 0.0


def unsettled_speeds(records: Iterable[dict[str, Any]], threshold: float) -> list[float]:
    """The speeds ``v`` of window blocks whose orbit-or-rolling verdict against the
    amplitude ``threshold`` a longer run could turn: growing by more than SETTLED_CHANGE
    between the window's halves while at or below the threshold, or decaying by more
    than that while above it (a decaying run below it, or a growing one above, keeps its
    verdict).  Blocks without ``amplitude_change`` (an older cache) are passed over."""
    out = set()
    for r in records:
        ch = r.get("amplitude_change")
        if ch is None:
            continue
        amp = r["amplitude_rad"]
        if (ch > SETTLED_CHANGE and not amp > threshold) or (ch < -SETTLED_CHANGE
                                                              and amp > threshold):
            out.add(float(r["v"]))
    return sorted(out)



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
        # settled? (unsettled_speeds: a sweep's verdicts from runs still growing or
        # decaying at the end of their window, probe22c)
        "amplitude_change": amplitude_change(t, r["psi"], window),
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
