#!/usr/bin/env python3
"""Build the FMUs into ``dist/``: the same as ``towedwheel build-fmu`` (the builder is the
package module ``towedwheel.fmu_build``; this script is its thin wrapper in the source tree).

    python build_fmu.py [--out dist] [--car] [--vehicle] [--tyres] [--ssp] [--readme]
"""

import sys
from pathlib import Path

try:
    from towedwheel.fmu_build import main
except ImportError:  # run from the source tree before 'pip install -e .'
    sys.path.insert(0, str(Path(__file__).resolve().parent / "fmu_src"))
    from towedwheel.fmu_build import main

if __name__ == "__main__":
    sys.exit(main())
