"""Running the towed-wheel FMU (TowedWheelNative.fmu or TowedWheel.fmu) through fmpy: the
scenarios' way to simulate.

``run_fmu()`` runs one simulation and returns time series as numpy arrays.  The FMU comes
from ``towedwheel.fmu_build.ensure_fmu()`` (built when it is missing or older than the
sources) and is extracted once per process by ``towedwheel.importer.unzipped()``; its
start values from ``towedwheel.params.fmu_start_values``.
"""

from __future__ import annotations

from typing import Any


import numpy as np

from ..importer import FmuError, FmuLog, kept_cwd, restore_fmpy_logger
from ..params import TowedWheelParams, fmu_start_values

__all__ = ["run_fmu", "accuracy_warnings"]

#: what the accuracy monitor's warnings say (twcore.c): the error estimate above
#: accuracy, the companion run diverged, the relaxation at its cap, a speed below v_min's
#: mesh, the energy residual above energy_tolerance; the friction-limit warning is not
#: one (the model's range, not the solution's accuracy)
_ACCURACY_MARKERS = ("above accuracy", "above energy_tolerance", "results are not converged",
                     "relaxation stopped at its cap", "less accurate than asked")


def accuracy_warnings(messages: list[tuple[int, str]]) -> list[str]:
    """The accuracy monitor's warnings among an FMU's (status, text) messages."""
    return [m for st, m in messages if st == 1 and any(k in m for k in _ACCURACY_MARKERS)]


def run_fmu(fmu_dir: str, p: TowedWheelParams, *, t_end: float, h: float,
            psi0: float = 0.0, psidot0: float = 0.0, sliding: bool = True,
            inputs: np.ndarray | None = None, outputs: Any = None, **options: Any) -> dict[str, np.ndarray]:
    """One FMU run via fmpy.simulate_fmu; ``inputs`` columns: time, v_hitch_x,
    v_hitch_y, a_hitch_y (a_hitch_x = 0) or time, v_hitch_x, v_hitch_y, a_hitch_x,
    a_hitch_y."""
    import fmpy

    sv = fmu_start_values(p, psi0=psi0, psidot0=psidot0, sliding=bool(sliding), **options)
    sig = None
    if inputs is not None:
        rows = [tuple(r) if len(r) == 5 else (r[0], r[1], r[2], 0.0, r[3]) for r in inputs]
        names = ("time", "v_hitch_x", "v_hitch_y", "a_hitch_x", "a_hitch_y")
        sig = np.array(rows, dtype=[(n, float) for n in names])
    from fmpy.fmi1 import FMICallException

    log = FmuLog("TowedWheel FMU")
    try:
        with kept_cwd():
            res = fmpy.simulate_fmu(fmu_dir, stop_time=t_end, output_interval=h,
                                    start_values=sv, input=sig, output=outputs,
                                    logger=log.logger)
    except FMICallException as exc:
        raise log.error(exc) from None
    except Exception as exc:  # noqa: BLE001
        # fmpy's bare Exception when the FMU does not instantiate (a pythonfmu FMU whose
        # module does not import): the FMU's own messages say why
        if log.messages:
            raise log.error(exc) from None
        raise
    finally:
        restore_fmpy_logger()      # fmpy's proxy would keep pointing at log.logger
    t_last = float(res["time"][-1]) if len(res) else float("nan")
    if not t_last >= t_end - 0.5 * h:
        # fmpy ends a run quietly when doStep answers fmi2Discard: say so, with the reason
        said = "; ".join(m for st, m in log.messages if st >= 2) or "(no message)"
        raise FmuError(f"TowedWheel FMU: the run stopped at t = {t_last:g} s of {t_end:g} s: "
                       f"{said}")
    out: dict[str, Any] = {name: np.asarray(res[name]) for name in res.dtype.names}
    # the FMU's accuracy monitor: its warning (once per run), for the summaries
    # (only the energy residual's warning was counted: a run whose error estimate
    # exceeded accuracy said accuracy_warning false)
    out["accuracy_warnings"] = accuracy_warnings(log.messages)
    return out
