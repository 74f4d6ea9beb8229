"""Process-level plumbing of the co-simulation engines (``towedwheel.master``): the C
library's stdout captured for a run, ecos's log of the FMUs' statuses read from it, and a
private temporary folder for an engine that leaves files behind.

ecos (ecospy 0.7.2) reports an FMU's fmi2Warning, fmi2Discard and fmi2Error only in its
debug log, which it writes to the C stdout (file descriptor 1), and goes on stepping
after a failed step; ecospy has no log callback.  These functions change process-wide
state (file descriptor 1, TMPDIR) for the length of a run: two engine runs in threads of
one process at the same time would see each other's.
"""

from __future__ import annotations

import re
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from .importer import FmuError
from .system import SystemStructure

__all__ = ["c_stdout_captured", "ecos_messages", "private_tmpdir"]


@contextmanager
def c_stdout_captured() -> Iterator[list[str]]:
    """The process's C-level stdout (file descriptor 1) into a temporary file for the
    block; its text is in the yielded list afterwards.  ecos (ecospy 0.7.2) logs an
    FMU's messages, its fmi2Discard and fmi2Error among them, only there and only at its
    debug level; ecospy has no log callback and its step returns the time either way.
    Whatever else the process printed to fd 1 in the block (another thread, fmi4c's
    notes) is in the text too: the caller passes it on."""
    import ctypes
    import os
    import sys
    import tempfile

    try:
        # the C library's stdio buffers flushed around the switch (POSIX: the process's
        # own symbols); where there is none to load by that name (Windows) the switch
        # goes without it, and a line still buffered there may land on either side
        libc: Any = ctypes.CDLL(None)
    except (OSError, TypeError):
        libc = None
    text: list[str] = []
    sys.stdout.flush()
    if libc is not None:
        libc.fflush(None)
    saved = os.dup(1)
    with tempfile.TemporaryFile() as f:
        os.dup2(f.fileno(), 1)
        try:
            yield text
        finally:
            sys.stdout.flush()
            if libc is not None:
                libc.fflush(None)
            os.dup2(saved, 1)
            os.close(saved)
            f.seek(0)
            text.append(f.read().decode(errors="replace"))


# ecos's log line of an FMU's message: "[time] [ecos] [debug] [<FMU path (FMI 2.0) or
# instance name (FMI 3.0)>] fmi2Discard <message>" (FMI 3.0: "Discard <message>")
_ECOS_FMU_LINE = re.compile(r"^\[[^\]]*\] \[ecos\] \[debug\] \[(?P<who>[^\]]*)\] "
                            r"(?:fmi2)?(?P<status>OK|Warning|Discard|Error|Fatal|Pending) "
                            r"(?P<msg>.*)$")
_ECOS_LINE = re.compile(r"^\[[^\]]*\] \[ecos\] \[debug\] ")


def ecos_messages(text: str, system: SystemStructure) -> None:
    """Act on ecos's captured debug log (c_stdout_captured): an FMU's warning printed
    to stderr as run_master prints it, a discard, error or fatal status (ecos goes on
    stepping: the FMU refuses every later step and its outputs stay where it stopped) an
    FmuError naming the component and the FMU's message, the first of them; lines that
    are not ecos's debug log passed on to stdout."""
    import sys

    by_path: dict[str, list[str]] = {}
    for name, fmu in system.simulators.items():
        by_path.setdefault(str(Path(fmu).resolve()), []).append(name)
    failed = None
    other = []
    for line in text.splitlines():
        m = _ECOS_FMU_LINE.match(line)
        if m is None:
            if line.strip() and not _ECOS_LINE.match(line):
                other.append(line)
            continue
        who = m["who"]
        comp = " or ".join(by_path.get(who, [who]))
        status = m["status"].lower()
        if status == "warning":
            print(f"towedwheel: {comp} FMU warning: {m['msg']}", file=sys.stderr)
        elif status in ("discard", "error", "fatal") and failed is None:
            failed = f"{comp} FMU: a doStep failed in ecos [{status}]: {m['msg']}"
    if other:
        print("\n".join(other))
    if failed is not None:
        raise FmuError(failed + " (ecos goes on stepping after a failed step: the run "
                                "is refused)")


@contextmanager
def private_tmpdir(prefix: str) -> Iterator[str]:
    """TMPDIR (the C and C++ libraries' temporary folder) set to a new folder for the
    block, then restored and the folder removed with whatever was left in it."""
    import os
    import shutil
    import tempfile

    d = tempfile.mkdtemp(prefix=prefix)
    old = os.environ.get("TMPDIR")
    os.environ["TMPDIR"] = d
    try:
        yield d
    finally:
        if old is None:
            del os.environ["TMPDIR"]
        else:
            os.environ["TMPDIR"] = old
        shutil.rmtree(d, ignore_errors=True)
