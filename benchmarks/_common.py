"""What the benchmarks share, imported first by each of them (``import _common``).

- One BLAS thread: set before numpy is imported, so that no BLAS threads spin beside the
  timed runs (they took 11 % of a core on the 2-core machine).
- The package of this tree on the path (``fmu_src``), ahead of an installed one.
- ``machine()``: the CPU and the clone of the core's hot loops it runs (the figures of
  one machine compare with another's only through their ratios).
"""

import os
import sys
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
if str(ROOT / "fmu_src") not in sys.path:
    sys.path.insert(0, str(ROOT / "fmu_src"))


# the x86-64 micro-architecture levels of the core's target_clones (tw_internal.h), by
# the CPU flags that GCC's resolver tests for each (a subset: what tells them apart here)
_LEVELS = (("x86-64-v4", ("avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl")),
           ("x86-64-v3", ("avx2", "fma", "bmi2", "movbe")))


def machine() -> str:
    """One line: the CPU's model, its cores and the core's clone it selects (Linux
    /proc/cpuinfo; 'unknown' elsewhere)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return "CPU unknown"
    model = next((ln.split(":", 1)[1].strip() for ln in text.splitlines()
                  if ln.startswith("model name")), "unknown")
    flags = set(next((ln.split(":", 1)[1].split() for ln in text.splitlines()
                      if ln.startswith("flags")), []))
    level = next((name for name, need in _LEVELS if flags.issuperset(need)), "baseline")
    return f"CPU {model}, {os.cpu_count()} cores; the core's hot loops: the {level} clone"
