#!/usr/bin/env python3
"""Physics mutation check (issue 14): every mutation must make the default suite fail.

    python tests/mutation/run_mutations.py [--only ID,ID] [--timeout S] [--report FILE]

Not part of the default suite (it runs the suite once per mutation; minutes each).
For each hand-written mutation in ``mutations.toml`` it copies the files git tracks into
a scratch folder, applies the one textual change (which must match exactly once, else
the mutation list is stale and the run stops with an error), compiles the C core there
(the files of setup.py's CORE_SOURCES in fmu_src/native, with setup.py's flags), and runs
the default suite there with ``-x`` (stop at the first failure), in one process (the
README's command spreads the same tests over the CPUs).  A mutation is *killed* when
the suite fails; the first failing test is reported as its killer.  A run cut by
--timeout is no verdict (reported as timed out, never as killed).  A survivor or a
timeout exits with status 1.

The scratch copy is imported through PYTHONPATH (it wins over the editable install),
so the installed package is never touched.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

#: the mutations (a data file: id, what, file, old, new, optional tests)
MUTATIONS = tomllib.loads((Path(__file__).resolve().parent / "mutations.toml").read_text()
                          )["mutation"]


# The pinned-physics files run first, on their own: a mutation they kill stops there.
# A mutation they do not kill then meets the whole default suite (the verdict is the
# default suite's either way; the reported killer is the first failure).  A mutation's
# optional `first` (a list of test files) replaces them: the files most likely to kill
# it, so that a kill does not wait for the suite's alphabetical order.
FIRST = ["tests/test_pinned_physics.py", "tests/test_nonlinear_fig5.py",
         "tests/test_readme_claims.py"]


# The list's own check (every mutation's text occurs once) fails in every mutated copy,
# since the mutation removed its own text: run there, it would "kill" each mutation that
# the suite lets through up to it (alphabetically about half of it) and hide survivors.
LIST_TEST = "tests/test_mutation_list.py"


def tracked_files() -> list[str]:
    out = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    return [f for f in out.splitlines() if (ROOT / f).is_file()]


def make_copy(dest: Path) -> None:
    for f in tracked_files():
        (dest / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, dest / f)


def apply(dest: Path, mut: dict) -> None:
    path = dest / mut["file"]
    text = path.read_text()
    count = text.count(mut["old"])
    if count != 1:
        raise SystemExit(f"mutation {mut['id']}: the text to change occurs {count} times in "
                         f"{mut['file']} (must be exactly once): update mutations.toml")
    path.write_text(text.replace(mut["old"], mut["new"]))


def _core_sources(setup_py: Path) -> list[str]:
    """The core's C files as setup.py lists them (CORE_SOURCES; tests/test_native_fmu.py
    checks that list against towedwheel.fmu_build's)."""
    import ast
    for node in ast.walk(ast.parse(setup_py.read_text())):
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "CORE_SOURCES" for t in node.targets):
            return list(ast.literal_eval(node.value))
    raise SystemExit(f"{setup_py}: no CORE_SOURCES list")


def build_native(dest: Path, env: dict) -> None:
    """Compile the C core in the copy (what setup.py's build_ext does at pip install, with
    the same flags), so that the package in the copy loads the mutated core."""
    native = dest / "fmu_src" / "native"
    if not (native / "twcore.c").exists():
        return
    srcs = [str(native / f) for f in _core_sources(dest / "setup.py")]
    out = dest / "fmu_src" / "towedwheel" / "_native" / "libtwcore.so"
    cmd = [os.environ.get("CC", "gcc"), "-std=c99", "-O2", "-Wall", "-Wextra",
           "-ffp-contract=off", "-shared", "-fPIC", f"-I{native}", *srcs, "-o",
           str(out), "-lm"]
    subprocess.run(cmd, cwd=dest, env=env, check=True, capture_output=True)


def run_one(mut: dict, timeout: float) -> dict:
    with tempfile.TemporaryDirectory(prefix=f"mut-{mut['id']}-") as tmp:
        dest = Path(tmp)
        make_copy(dest)
        apply(dest, mut)
        env = dict(os.environ, PYTHONPATH=f"{dest / 'fmu_src'}{os.pathsep}{dest}",
                   MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
        build_native(dest, env)
        t0 = time.perf_counter()
        rc, out = "not run", ""
        for tests in ([mut["tests"]] if "tests" in mut else [mut.get("first", FIRST),
                                                               ["tests"]]):
            try:
                r = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p",
                                    "no:cacheprovider", f"--ignore={LIST_TEST}", *tests],
                                   cwd=dest, env=env,
                                   capture_output=True, text=True, timeout=timeout)
                rc, out = r.returncode, r.stdout + r.stderr
            except subprocess.TimeoutExpired as exc:
                rc, out = "timeout", (exc.stdout or b"").decode(errors="replace")
            if rc != 0:
                break
        wall = time.perf_counter() - t0
    killer = re.findall(r"^FAILED (\S+)", out, flags=re.M)
    err = re.findall(r"^ERROR (\S+)", out, flags=re.M)
    # a run that timed out is no verdict: the suite neither failed nor passed (a hang
    # under the mutation, or a slow machine); reported apart, never counted as killed
    verdict = "TIMEOUT" if rc == "timeout" else "SURVIVED" if rc == 0 else "killed"
    return dict(id=mut["id"], what=mut["what"], file=mut["file"], rc=rc, verdict=verdict,
                killer=(killer or err or [f"rc={rc}"])[0], wall_s=wall)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=None, help="comma-separated mutation ids")
    ap.add_argument("--timeout", type=float, default=1800.0,
                    help="seconds per mutation run (default 1800)")
    ap.add_argument("--report", default=None, help="also write the table (Markdown) here")
    a = ap.parse_args()
    muts = MUTATIONS
    if a.only:
        ids = a.only.split(",")
        unknown = set(ids) - {m["id"] for m in MUTATIONS}
        if unknown:
            ap.error(f"unknown mutation id(s) {sorted(unknown)}")
        muts = [m for m in MUTATIONS if m["id"] in ids]
    rows = []
    for m in muts:
        r = run_one(m, a.timeout)
        rows.append(r)
        print(f"{r['id']:22s} {r['verdict']:8s} "
              f"{r['wall_s']:7.1f} s  {r['killer']}", flush=True)
    cell = {"killed": None, "SURVIVED": "**survived**", "TIMEOUT": "**timed out**"}
    lines = ["| id | mutation | file | killed by | s |", "|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| `{r['id']}` | {r['what']} | `{r['file']}` | "
                     f"{cell[r['verdict']] or '`' + r['killer'] + '`'} | "
                     f"{r['wall_s']:.0f} |")
    table = "\n".join(lines)
    print("\n" + table)
    if a.report:
        Path(a.report).write_text(table + "\n")
    survivors = [r["id"] for r in rows if r["verdict"] == "SURVIVED"]
    timed_out = [r["id"] for r in rows if r["verdict"] == "TIMEOUT"]
    if survivors:
        print(f"\nsurvivors: {', '.join(survivors)}")
    if timed_out:
        print(f"\ntimed out (no verdict: run again with a longer --timeout, or a test "
              f"hangs under the mutation): {', '.join(timed_out)}")
    return 1 if survivors or timed_out else 0


if __name__ == "__main__":
    sys.exit(main())
