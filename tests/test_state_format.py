"""Serialised FMU states that cannot lie, in both towed-wheel FMUs (issue 21, item 3).

A serialised state carries its format version, a fingerprint of the parameters that
define the instance and a checksum (TowedWheelNative: the binary header of tw_fmu.h,
FNV-1a 64; TowedWheel.fmu: the TWSTATE header line of towedwheel.fmu_common, CRC-32);
a truncated, corrupted, edited or foreign state is fmi2Error with a logged message and
the instance keeps its state.  The fuzz run of the native FMU: tests/test_state_fuzz.py.
"""

import json
import struct

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from _fmi import Logger, close, run_steps, slave  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402

pytestmark = pytest.mark.fmu
ERROR = 3
MODELS = ["TowedWheelNative", "TowedWheel"]


def _restore(fmu, blob):
    """fmi2DeSerializeFMUstate and fmi2SetFMUstate: the status (0 if both accepted)."""
    try:
        st = fmu.deSerializeFMUstate(blob)
    except FMICallException as e:
        return e.status
    try:
        fmu.setFMUstate(st)
    except FMICallException as e:
        return e.status
    finally:
        fmu.freeFMUstate(st)
    return 0


def _flip(b, i, bit=1):
    return b[:i] + bytes([b[i] ^ bit]) + b[i + 1:]


def _mutations(blob, model):
    m = len(blob) // 2
    out = {"truncated": blob[:-1], "padded": blob + b"\0", "empty": b"",
           "bit flip in the body": _flip(blob, m), "bit flip at the end": _flip(blob, len(blob) - 1, 128),
           "bit flip in the header": _flip(blob, 9 if model == "TowedWheelNative" else 8, 2),
           "random bytes": bytes(np.random.default_rng(1).integers(0, 256, len(blob),
                                                                    dtype=np.uint8))}
    if model == "TowedWheel":          # the old format: plain JSON, no header
        out["format version 1 (plain JSON)"] = blob[blob.index(b"\n") + 1:]
    return out


@pytest.mark.parametrize("model", MODELS)
def test_corrupted_states_refused_previous_kept(built, model):
    log = Logger()
    d = built.dir(model)
    fmu, vr = slave(d, "a", logger=log, start={"psidot0": -2.0})
    run_steps(fmu, vr, 0.0, 1.0, 1e-3)
    keep = fmu.getFMUstate()
    blob = bytes(fmu.serializeFMUstate(keep))
    ref = run_steps(fmu, vr, 1.0, 1.1, 1e-3)
    fmu.setFMUstate(keep)
    for what, bad in _mutations(blob, model).items():
        n = len(log.messages)
        assert _restore(fmu, bad) == ERROR, what
        assert any(st == ERROR for st, _ in log.messages[n:]), what       # logged
        assert bytes(fmu.serializeFMUstate(fmu.getFMUstate())) == blob, what
    assert np.array_equal(run_steps(fmu, vr, 1.0, 1.1, 1e-3), ref)       # runs on as before
    assert _restore(fmu, blob) == 0                                      # the good one: OK
    assert np.array_equal(run_steps(fmu, vr, 1.0, 1.1, 1e-3), ref)
    # a foreign state (another n, another k): refused, previous state kept
    fmu.setFMUstate(keep)
    for other in ({"n": 50}, {"k": 7e4}):
        b, _ = slave(d, "b", start={"psidot0": -2.0, **other})
        run_steps(b, vr, 0.0, 1.0, 1e-3)
        sb = b.getFMUstate()
        foreign = bytes(b.serializeFMUstate(sb))
        b.freeFMUstate(sb)
        close(b)
        assert _restore(fmu, foreign) == ERROR, other
        assert log.has(ERROR, next(iter(other)))                           # names it
    assert np.array_equal(run_steps(fmu, vr, 1.0, 1.1, 1e-3), ref)
    fmu.freeFMUstate(keep)
    close(fmu)


def test_native_header_names_version_layout_fingerprint_checksum(built):
    """The binary header (tw_fmu.h): magic, format 6, the core's TW_STATE_LAYOUT, the
    size, the fingerprint and a checksum that covers every byte."""
    import re
    import towedwheel.fmu_build as builder
    fmu, vr = slave(built.dir("TowedWheelNative"), start={"psidot0": -2.0})
    st = fmu.getFMUstate()
    b = bytes(fmu.serializeFMUstate(st))
    layout = int(re.search(r"#define TW_STATE_LAYOUT (\d+)",
                           (builder.NATIVE / "twcore.h").read_text()).group(1))
    assert b[:8] == b"TWNSTATE"
    fmt, lay, total = struct.unpack_from("<IIQ", b, 8)
    assert (fmt, lay, total) == (6, layout, len(b))
    h = 14695981039346656037
    for x in b[:80] + bytes(8) + b[88:]:
        h = ((h ^ x) * 1099511628211) % 2 ** 64
    assert struct.unpack_from("<Q", b, 80)[0] == h                        # FNV-1a 64
    fmu.freeFMUstate(st)
    close(fmu)


def test_pythonfmu_header_line(built):
    import zlib
    fmu, vr = slave(built.dir("TowedWheel"), start={"psidot0": -2.0})
    st = fmu.getFMUstate()
    b = bytes(fmu.serializeFMUstate(st))
    head, body = b.split(b"\n", 1)
    tag, version, model, fp, length, crc = head.decode().split(" ")
    assert (tag, version, model, int(length)) == ("TWSTATE", "2", "TowedWheel", len(body))
    assert int(crc, 16) == zlib.crc32(" ".join([tag, version, model, fp, length]).encode()
                                      + b"\n" + body)
    assert json.loads(body)["fingerprint"] == fp and len(fp) == 16
    fmu.freeFMUstate(st)
    close(fmu)
