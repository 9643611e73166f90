"""FMU-state pointers and serialized states misused: null and foreign pointers at every
entry point, short buffers, every truncation and byte flip of a serialized state, states
of other FMUs and other builds, random payload bytes with the checksum recomputed, and a
resealed state whose parameters are invalid. (test_hostile_states.py forges the fields of
a state one by one.)"""

from __future__ import annotations

import ctypes
import math
import random
import struct
import sys
from ctypes import byref, c_size_t, c_void_p
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "harness"))
from fmi2raw import ERROR, OK  # noqa: E402

from conftest import FMUS  # noqa: E402
from hostile import (  # noqa: E402
    H, INST, STEP, a_state_blob, envelope, new, new_error, probe_state, reseal)


@pytest.mark.parametrize("name", FMUS)
def test_fmu_state_pointer_abuse(libs, name):
    other_name = next(n for n in FMUS if n != name)
    # Null pointers where the standard needs a state or a slot.
    cases = [
        ("fmi2SetFMUstate", (None,), "FMUstate is null or not a state of this library"),
        ("fmi2GetFMUstate", (None,), "FMUstate is a null pointer"),
        ("fmi2SerializedFMUstateSize", (None, byref(c_size_t())), "not a state of this library"),
        ("fmi2SerializeFMUstate", (None, ctypes.create_string_buffer(8), 8),
         "not a state of this library"),
        ("fmi2DeSerializeFMUstate", (None, 16, byref(c_void_p())),
         "serializedState is a null pointer"),
    ]
    # Memory that is not a state of this library (readable, all zeros).
    junk = ctypes.create_string_buffer(64)
    cases.append(("fmi2SetFMUstate", (ctypes.cast(junk, c_void_p),), "not a state of this library"))
    for fn, args, why in cases:
        r = new(libs, name, STEP)
        n = len(r.messages)
        assert r.call(fn, *args) == ERROR, fn
        assert why in new_error(r, n), (fn, r.errors(n))
        r.free()
    r = new(libs, name, STEP)
    # Freeing nothing is fine.
    assert r.call("fmi2FreeFMUstate", None) == OK
    assert r.call("fmi2FreeFMUstate", byref(c_void_p())) == OK
    s, st_ = r.get_state()
    # A size query or serialization with a null out-pointer or a short buffer.
    n = len(r.messages)
    assert r.call("fmi2SerializedFMUstateSize", st_, None) == ERROR
    assert "size is a null pointer" in new_error(r, n)
    size = c_size_t()
    assert r.call("fmi2SerializedFMUstateSize", st_, byref(size)) == OK
    n = len(r.messages)
    short = ctypes.create_string_buffer(size.value - 1)
    assert r.call("fmi2SerializeFMUstate", st_, short, size.value - 1) == ERROR
    assert f"the buffer has {size.value - 1} bytes, the state needs {size.value}" in new_error(r, n)
    n = len(r.messages)
    assert r.call("fmi2SerializeFMUstate", st_, None, size.value) == ERROR
    assert "serializedState is a null pointer" in new_error(r, n)
    assert r.call("fmi2SetFMUstate", st_) == OK  # the state itself is still good
    probe_state(r, STEP)
    r.free_state(st_)
    # States of another FMU, at every entry point.
    o = new(libs, other_name, STEP)
    s, foreign = o.get_state()
    assert s == OK
    for fn, args in (("fmi2SetFMUstate", (foreign,)),
                     ("fmi2SerializedFMUstateSize", (foreign, byref(c_size_t()))),
                     ("fmi2SerializeFMUstate", (foreign, ctypes.create_string_buffer(1 << 16),
                                                1 << 16)),
                     ("fmi2GetFMUstate", (byref(foreign),))):
        r = new(libs, name, STEP)
        n = len(r.messages)
        assert r.call(fn, *args) == ERROR, fn
        why = new_error(r, n)
        assert f"{fn}: " in why and f"belongs to {other_name}, not to {name}" in why, why
        r.free()
    assert foreign.value is not None  # not overwritten by the refused fmi2GetFMUstate
    assert o.call("fmi2SetFMUstate", foreign) == OK
    o.free_state(foreign)


DAMAGE_WORDS = ("truncated", "magic", "checksum", "format version", "belongs to", "GUID",
                "after its end", "cannot be decoded", "payload length", "not UTF-8",
                "invalid state")


@pytest.mark.parametrize("name", FMUS)
def test_truncated_and_byte_flipped_states_are_refused(libs, name):
    """Every prefix of a serialized state and a flip of every single byte: fmi2Error with
    a message naming the damage, every time (the checksum covers every byte)."""
    blob = a_state_blob(libs, name)
    r = new(libs, name, STEP)
    for n_bytes in range(len(blob)):
        k = len(r.messages)
        s, _ = r.deserialize(blob[:n_bytes])
        assert s == ERROR, n_bytes
        why = new_error(r, k)
        assert "truncated" in why or "magic" in why, (n_bytes, why)
    rng = random.Random(1)
    for i in range(len(blob)):
        bad = bytearray(blob)
        bad[i] ^= rng.randrange(1, 256)
        k = len(r.messages)
        s, _ = r.deserialize(bytes(bad))
        assert s == ERROR, f"flip at byte {i} accepted"
        why = new_error(r, k)
        assert any(w in why for w in DAMAGE_WORDS), (i, why)
    k = len(r.messages)
    s, _ = r.deserialize(blob + b"\0")
    assert s == ERROR and "after its end" in new_error(r, k)
    # The good bytes are still accepted by the instance, now in the error state, and
    # restore it.
    s, st_ = r.deserialize(blob)
    assert s == OK and r.call("fmi2SetFMUstate", st_) == OK
    probe_state(r, STEP)
    r.free_state(st_)


@pytest.mark.parametrize("name", FMUS)
def test_states_of_other_fmus_and_other_builds_are_refused(libs, name):
    blob = a_state_blob(libs, name)
    for other in FMUS:
        if other == name:
            continue
        r = new(libs, other, STEP)
        k = len(r.messages)
        s, _ = r.deserialize(blob)
        assert s == ERROR
        assert f"belongs to {name}, not to {other}" in new_error(r, k)
        r.free()
    # The same FMU from another build (another GUID) or another format version, with a
    # correct checksum: refused by name.
    body = blob[:-8]
    guid = libs[name][0].guid.encode()
    assert guid in body
    other_guid = guid[:-2] + (b"1" if guid[-2:-1] != b"1" else b"2") + b"}"
    for bad, why in ((body.replace(guid, other_guid), "made by a build with GUID"),
                     (body[:8] + struct.pack("<I", 99) + body[12:], "format version 99")):
        r = new(libs, name, STEP)
        k = len(r.messages)
        s, _ = r.deserialize(reseal(bad))
        assert s == ERROR and why in new_error(r, k), r.errors(k)
        r.free()


@pytest.mark.parametrize("name", FMUS)
def test_resealed_payload_mutations_never_break_the_process(libs, name):
    """Random bytes written into the payload of a serialized state, with the checksum
    recomputed so the decoder and the model's checks see them: deserializing, restoring
    and stepping such a state ends in fmi2OK (with finite outputs) or fmi2Error (with a
    reason), never in a crash, a hang or a NaN reported as fmi2OK."""
    fmu = libs[name][0]
    blob = a_state_blob(libs, name)
    start, length = envelope(blob)
    outs = [v.vr for v in fmu.of("Real", "output")]
    rng = random.Random(20260101 + len(name))
    accepted = 0
    for _ in range(250):
        body = bytearray(blob[:-8])
        for _ in range(rng.randint(1, 3)):
            body[start + rng.randrange(length)] = rng.randrange(256)
        r = new(libs, name, INST, instance_name="mutant")
        k = len(r.messages)
        s, st_ = r.deserialize(reseal(bytes(body)))
        assert s in (OK, ERROR)
        if s == ERROR:
            assert new_error(r, k)
            r.free()
            continue
        accepted += 1
        s = r.call("fmi2SetFMUstate", st_)
        r.free_state(st_)
        assert s in (OK, ERROR)
        t = H
        for _ in range(2):
            k = len(r.messages)
            s = r.step(t, H)
            assert s in (OK, ERROR)
            if s == ERROR:
                assert new_error(r, k)
                break
            t += H
            s2, vals = r.get_reals(outs)
            assert s2 in (OK, ERROR)
            if s2 == OK:
                assert all(math.isfinite(x) for x in vals)
        r.free()
    assert accepted > 0  # some mutations hit plain numbers and are legitimately accepted


def test_a_restored_state_with_invalid_parameters_is_refused(libs):
    """A state whose checksum is right but whose thrust_max is negative (both copies, the
    variable and the plant's parameter). The restore validates the plant's parameters, so
    the state is refused with fmi2Error naming thrust_max (restored, it would make the next
    step clamp with min > max inside the plant), and the instance, reset, initializes and
    steps."""
    fmu = libs["QuadPlant"][0]
    blob = a_state_blob(libs, "QuadPlant")
    good = struct.pack("<d", float(fmu.var("thrust_max").start))
    assert blob.count(good) == 2
    bad = reseal(blob[:-8].replace(good, struct.pack("<d", -1.0)))
    r = new(libs, "QuadPlant", INST, instance_name="invalid")
    s, _ = r.deserialize(bad)
    assert s == ERROR
    assert any("thrust_max must be > 0, got -1" in m for m in r.errors()), r.errors()
    assert r.call("fmi2Reset") == OK
    assert r.setup() == OK and r.call("fmi2EnterInitializationMode") == OK
    assert r.call("fmi2ExitInitializationMode") == OK
    assert r.step(0.0, H) == OK
