"""Run an SSP archive in one co-simulation engine with nothing of the project: what a
vehicle engineer does with TowedWheelSystem.ssp in a Python that has only the engine's
package and numpy (tests/test_python_free_system.py runs this file in such a venv, from
outside the tree).

    python run_archive.py ecos|libcosim ARCHIVE T_END STEP OUT.npz comp.var ...

Writes OUT.npz with "time" and every comp.var sampled at k STEP, k = 0 .. T_END/STEP.
Exit 1 with a message when the engine cannot initialise or step the system.
"""

import sys

import numpy as np


def ecos(archive, t_end, h, names):
    from ecospy import EcosLib, EcosSimulation
    n = int(round(t_end / h))
    out = np.zeros((n + 1, len(names)))
    keys = [nm.replace(".", "::", 1) for nm in names]
    with EcosSimulation(step_size=h, ssp_path=archive) as sim:
        # the archive's one parameter set (every component's values)
        if not sim.init(start_time=0.0, parameter_set="initial_values"):
            sys.exit(f"ecos: init failed: {EcosLib.get_last_error()}")
        out[0] = [sim.get_real(k) for k in keys]
        for i in range(1, n + 1):
            if not sim.step(1):
                sys.exit(f"ecos: step {i} failed: {EcosLib.get_last_error()}")
            out[i] = [sim.get_real(k) for k in keys]
        sim.terminate()
    return out


def libcosim(archive, t_end, h, names):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    n = int(round(t_end / h))
    ex = CosimExecution.from_ssp_file(archive, step_size=int(round(h * 1e9)))
    slaves = {(s.name.decode() if isinstance(s.name, bytes) else s.name): s.index
              for s in ex.slave_infos()}
    refs = {}
    for nm in names:
        comp, var = nm.split(".", 1)
        vs = {(v.name.decode() if isinstance(v.name, bytes) else v.name): v.reference
              for v in ex.slave_variables(slaves[comp])}
        refs[nm] = (slaves[comp], vs[var])
    obs = CosimObserver.create_time_series(buffer_size=n + 16)
    ex.add_observer(obs)
    for s, r in refs.values():
        obs.start_time_series(s, r, CosimVariableType.REAL)
    if not ex.simulate_until(target_time=int(round(t_end * 1e9))):
        sys.exit("libcosim: simulate_until failed")
    out = np.full((n + 1, len(names)), np.nan)
    for j, nm in enumerate(names):
        s, r = refs[nm]
        step = 0
        while step <= n:      # the observer hands out at most count - 1 samples a call
            _, steps, vals = obs.time_series_real_samples(s, r, from_step=step,
                                                          sample_count=n + 2 - step)
            fresh = [(int(k), float(x)) for k, x in zip(steps, vals) if int(k) >= step]
            if not fresh:
                break
            for k, x in fresh:
                out[k, j] = x
            step = fresh[-1][0] + 1
    if np.isnan(out).any():
        sys.exit("libcosim: samples missing")
    return out


def main(argv):
    engine, archive, t_end, h, path, *names = argv
    t_end, h = float(t_end), float(h)
    out = {"ecos": ecos, "libcosim": libcosim}[engine](archive, t_end, h, names)
    np.savez(path, time=h * np.arange(out.shape[0]),
             **{nm: out[:, j] for j, nm in enumerate(names)})


if __name__ == "__main__":
    main(sys.argv[1:])
