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


def _resign(b: bytes) -> bytes:
    """The native state with its FNV-1a 64 checksum (at byte 80, over every byte with
    that field zero: tw_fmu.c, checksum) recomputed: an edit the checksum cannot see."""
    h = 14695981039346656037
    for x in b[:80] + bytes(8) + b[88:]:
        h = ((h ^ x) * 1099511628211) % 2 ** 64
    return b[:80] + struct.pack("<Q", h) + b[88:]


def test_resigned_state_with_disagreeing_fields_refused(built):
    """A re-signed native state (a valid checksum) whose core fields disagree with each
    other is refused (fmi2Error, the field named, the instance's state kept): the step
    count nsteps below the grid index i, and a grid time t_base + i dt 1.5 steps after
    the communication time t_comm (the driver leaves it within one step, tw_state.c).
    The core's state follows the header (88 bytes), t0, the values (nvars doubles), the
    strings (nstr x strlen bytes) and the message (msglen bytes), the sizes in the
    header; its fields: t_base, i, dt, nsteps, status, E0, t_comm, ... (twcore.h)."""
    log = Logger()
    fmu, vr = slave(built.dir("TowedWheelNative"), logger=log, start={"psidot0": -2.0})
    run_steps(fmu, vr, 0.0, 0.05, 1e-3)
    keep = fmu.getFMUstate()
    blob = bytes(fmu.serializeFMUstate(keep))
    nvars, nstr, strlen, msglen = struct.unpack_from("<IIII", blob, 60)
    core = 88 + 8 + 8 * nvars + nstr * strlen + msglen
    t_base, i, dt, nsteps, _, _, t_comm = struct.unpack_from("<7d", blob, core)
    assert i >= 1 and nsteps >= i and 0 < dt and t_base + i * dt <= t_comm + dt
    assert _restore(fmu, _resign(blob)) == 0                 # re-signing alone: accepted

    def edit(k, x):
        return _resign(blob[:core + 8 * k] + struct.pack("<d", x) + blob[core + 8 * k + 8:])

    for what, bad, needle in (
            ("nsteps < i", edit(3, i - 1.0), "'nsteps'"),
            ("grid time 1.5 dt after t_comm", edit(0, t_comm + 1.5 * dt - i * dt),
             "'t_base + i dt'")):
        n = len(log.messages)
        assert _restore(fmu, bad) == ERROR, what
        assert any(st == ERROR and needle in m for st, m in log.messages[n:]), (what,
                                                                               log.messages[n:])
        assert bytes(fmu.serializeFMUstate(fmu.getFMUstate())) == blob, what
    fmu.freeFMUstate(keep)
    close(fmu)


def test_resigned_state_with_another_cores_n_is_refused_naming_n(built):
    """A re-signed native state whose header and core are another instance's (n = 61)
    grafted onto this one's parameters (n = 41; the fingerprint theirs, the sizes
    consistent) is refused for its n (tw_model.c, check_values: the header's n against
    the parameter n), not later for its size: the message names both n.  The layout of
    the header: tw_fmu.c (total at byte 16, nst at 40, n at 48, the core after the
    payload t0, the values, the strings and the message)."""
    log = Logger()
    d = built.dir("TowedWheelNative")
    blobs = {}
    for n in (41, 61):
        f, vr = slave(d, f"n{n}", logger=log, start={"psidot0": -2.0, "n": n})
        run_steps(f, vr, 0.0, 0.02, 1e-3)
        s = f.getFMUstate()
        blobs[n] = bytes(f.serializeFMUstate(s))
        f.freeFMUstate(s)
        if n == 61:
            close(f)
        else:
            fmu = f
    a, b = blobs[41], blobs[61]
    nvars, nstr, strlen, msglen = struct.unpack_from("<IIII", a, 60)
    core = 88 + 8 + 8 * nvars + nstr * strlen + msglen
    assert struct.unpack_from("<I", a, 48)[0] == 41 and struct.unpack_from("<I", b, 48)[0] == 61
    g = bytearray(a[:core] + b[core:])
    struct.pack_into("<Q", g, 16, len(g))
    struct.pack_into("<Q", g, 40, struct.unpack_from("<Q", b, 40)[0])
    struct.pack_into("<I", g, 48, 61)
    keep = fmu.getFMUstate()
    before = bytes(fmu.serializeFMUstate(keep))
    k = len(log.messages)
    assert _restore(fmu, _resign(bytes(g))) == ERROR
    assert any(st == ERROR and "header n = 61, parameter n = 41" in m
               for st, m in log.messages[k:]), log.messages[k:]
    assert bytes(fmu.serializeFMUstate(fmu.getFMUstate())) == before       # state kept
    fmu.freeFMUstate(keep)
    close(fmu)


def test_resigned_state_with_its_companion_left_behind_is_refused(built):
    """A re-signed native state whose error-estimator companion is 1.5 of its steps
    behind the run's grid time is refused, naming that field (tw_state.c: the driver
    leaves the companion within half its step of the run, and a restored one within
    one step).  The core's layout (twcore.h): the instance's own state of
    TW_BASE_SIZE(n) = Y + 2n + 7 doubles (Y = TW_ST_Y, t_base, i and dt its first three),
    the estimator's control block (6), then the companion's state of
    TW_BASE_SIZE((n - 1)/2 + 1); so nst = 2 Y + 144 at n = 41 gives Y."""
    log = Logger()
    fmu, vr = slave(built.dir("TowedWheelNative"), logger=log,
                    start={"psidot0": -2.0, "n": 41})
    run_steps(fmu, vr, 0.0, 0.05, 1e-3)
    keep = fmu.getFMUstate()
    blob = bytes(fmu.serializeFMUstate(keep))
    nvars, nstr, strlen, msglen = struct.unpack_from("<IIII", blob, 60)
    core = 88 + 8 + 8 * nvars + nstr * strlen + msglen
    nst = struct.unpack_from("<Q", blob, 40)[0]
    Y = (nst - 144) // 2
    assert 2 * Y + 144 == nst and len(blob) == core + 8 * nst
    kc = core + 8 * (Y + 2 * 41 + 7 + 6)             # the companion's t_base
    t_base, i, dt = struct.unpack_from("<3d", blob, core)
    kt, ki, kdt = struct.unpack_from("<3d", blob, kc)
    tg = t_base + i * dt
    assert kdt in (dt, 2 * dt) and abs(kt + ki * kdt - tg) <= 0.5 * kdt * (1 + 1e-9)
    bad = _resign(blob[:kc] + struct.pack("<d", tg - 1.5 * kdt - ki * kdt) + blob[kc + 8:])
    n = len(log.messages)
    assert _restore(fmu, bad) == ERROR
    assert any(st == ERROR and "'companion grid time'" in m for st, m in log.messages[n:]), \
        log.messages[n:]
    assert bytes(fmu.serializeFMUstate(fmu.getFMUstate())) == blob     # state kept
    fmu.freeFMUstate(keep)
    close(fmu)
