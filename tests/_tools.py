"""Tests that need a tool outside Python (a C compiler, mingw-w64, Wine, ecospy).

``require(found, what)``: skip with a reason naming the tool where it is not installed,
but fail where the environment promises every tool: ``.ci/run`` installs them and sets
TOWEDWHEEL_REQUIRE_TOOLS=1, so that CI never skips such a test silently.
"""

import os

import pytest


def require(found, what: str):
    """``found`` (a path, a module, True) or skip/fail naming ``what``."""
    if found:
        return found
    msg = f"{what} is not installed"
    if os.environ.get("TOWEDWHEEL_REQUIRE_TOOLS"):
        pytest.fail(f"{msg}, but TOWEDWHEEL_REQUIRE_TOOLS is set (.ci/run installs it)")
    pytest.skip(msg)


def require_module(name: str, what: str | None = None):
    """The module ``name`` (importorskip, or fail under TOWEDWHEEL_REQUIRE_TOOLS)."""
    import importlib
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        require(False, f"{what or name} ({exc})")


def committed_text(path) -> "str | None":
    """The text of ``path`` as committed (``git show HEAD:path``), or None where there is
    no git checkout, no git or the file is not tracked (a scratch copy of the tree, as the
    mutation runner's).  A build in a source tree rewrites the generated headers
    (tw_vars.h, tv_vars.h) from the variable tables, so the file on disk alone cannot tell
    a stale committed header from a current one once a build has run."""
    import shutil
    import subprocess
    from pathlib import Path
    path = Path(path).resolve()
    if shutil.which("git") is None:
        return None
    top = subprocess.run(["git", "-C", str(path.parent), "rev-parse", "--show-toplevel"],
                         capture_output=True, text=True)
    if top.returncode != 0:
        return None
    rel = path.relative_to(Path(top.stdout.strip()).resolve()).as_posix()
    r = subprocess.run(["git", "-C", top.stdout.strip(), "show", f"HEAD:{rel}"],
                       capture_output=True, text=True)
    return r.stdout if r.returncode == 0 else None
