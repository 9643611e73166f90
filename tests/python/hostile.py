"""Shared by the test_hostile_* files: each FMU's shared library called the way a buggy
master calls it.

The library is loaded with ctypes from the extracted FMU and every exported function is
called directly (``tests/harness/fmi2raw.py``): in every state, with wrong value
references, null arrays, NaN and infinite values, bad step sizes, foreign and damaged FMU
states, and in long random sequences. Every call must come back (nothing aborts the
process) with the status the FMI 2.0 standard prescribes, and every fmi2Error with a log
line that says why.

The expected statuses are written here from the standard (section 4.2.4, the table of
which function may be called in which state; section 2.2.7, which variables may be set
when), independently of the Rust state machine they check.

Documented choices of this FMU that the standard leaves open, and the tests hold it to:
- A call in a state that does not allow it returns fmi2Error, logs "illegal call
  sequence", and leaves the state as it was.
- Any other fmi2Error moves the instance to the error state, except three refusals that
  change nothing: an unknown log category in fmi2SetDebugLogging, and the derivative
  functions the description declares unsupported (fmi2GetDirectionalDerivative,
  fmi2SetRealInputDerivatives, fmi2GetRealOutputDerivatives).
- fmi2Get*Status answers fmi2Discard for a status kind it cannot provide (a synchronous
  FMU has no pending step); fmi2LastSuccessfulTime and fmi2Terminated are provided.

Here: the state table (``ALLOWED``, ``UNSUPPORTED``, ``AFTER``, ``may_set``), instances
brought into a state (``new``), the state probe, the error-message check, and a valid call
of every function (``valid_call``), and the envelope of a serialized state (``envelope``,
``reseal``). The ``libs`` fixture the tests call them with is in
conftest.py.
"""

from __future__ import annotations

import struct
import sys
from ctypes import byref, c_char_p, c_double, c_int, c_size_t
from pathlib import Path


sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "harness"))
import fmi2raw as F  # noqa: E402
from fmi2raw import DISCARD, ERROR, OK, ints, reals, strings, vrs  # noqa: E402

import scenarios  # noqa: E402

H = 0.002
NAN, INF = float("nan"), float("inf")

INST, INIT, STEP, TERM, ERR = (
    "instantiated", "initializationMode", "stepComplete", "terminated", "error")
STATES = (INST, INIT, STEP, TERM, ERR)
ALL = frozenset(STATES)
GETTABLE = frozenset({INIT, STEP, TERM, ERR})
SETTABLE = frozenset({INST, INIT, STEP})

#: FMI 2.0 section 4.2.4: the states in which each function may be called (stepFailed,
#: stepCanceled and stepInProgress are never reached by a synchronous FMU).
ALLOWED = {
    "fmi2SetDebugLogging": ALL,
    "fmi2SetupExperiment": {INST},
    "fmi2EnterInitializationMode": {INST},
    "fmi2ExitInitializationMode": {INIT},
    "fmi2Terminate": {STEP},
    "fmi2Reset": ALL,
    **{f"fmi2Get{t}": GETTABLE for t in ("Real", "Integer", "Boolean", "String")},
    **{f"fmi2Set{t}": SETTABLE for t in ("Real", "Integer", "Boolean", "String")},
    **{f: ALL for f in ("fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
                        "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate",
                        "fmi2DeSerializeFMUstate")},
    "fmi2GetDirectionalDerivative": GETTABLE,
    "fmi2SetRealInputDerivatives": SETTABLE,
    "fmi2GetRealOutputDerivatives": {STEP, TERM, ERR},
    "fmi2DoStep": {STEP},
    "fmi2CancelStep": set(),  # stepInProgress only
    **{f"fmi2Get{t}Status": {STEP, TERM}
       for t in ("", "Real", "Integer", "Boolean", "String")},
}

#: Refusals that leave the state unchanged (the capability is declared absent).
UNSUPPORTED = {
    "fmi2GetDirectionalDerivative": "providesDirectionalDerivative",
    "fmi2SetRealInputDerivatives": "canInterpolateInputs",
    "fmi2GetRealOutputDerivatives": "maxOutputDerivativeOrder",
}


def may_set(v: F.Variable, state: str) -> bool:
    """FMI 2.0 section 2.2.7 (and 4.2.4): may variable v be set in this state?"""
    if v.variability == "constant":
        return False
    if state == INST:
        return v.causality == "input" or v.initial in ("exact", "approx")
    if state == INIT:
        return v.causality == "input" or v.initial == "exact"
    if state == STEP:
        return v.causality == "input" or (v.causality == "parameter"
                                           and v.variability == "tunable")
    return False


def first_input(fmu: F.Fmu) -> F.Variable:
    return next(v for v in fmu.variables if v.causality == "input" and v.type == "Real")


def new(libs, name, state=INST, **kw) -> F.Raw:
    """A fresh instance brought into `state` (stepComplete: one step done, at t = H)."""
    fmu, lib = libs[name]
    r = F.Raw(lib, fmu, instance_name=kw.pop("instance_name", f"{name}-{state}"), **kw)
    assert r.component, r.messages
    if state == INST:
        return r
    assert r.setup() == OK and r.call("fmi2EnterInitializationMode") == OK, r.messages
    if state == INIT:
        return r
    assert r.call("fmi2ExitInitializationMode") == OK, r.messages
    assert r.set(scenarios.inputs(name, 0.0)) == OK, r.messages
    assert r.step(0.0, H) == OK, r.messages
    if state == STEP:
        return r
    if state == TERM:
        assert r.call("fmi2Terminate") == OK, r.messages
        return r
    v = first_input(fmu)
    assert r.call("fmi2SetReal", vrs([v.vr]), 1, reals([NAN])) == ERROR
    return r


def probe_state(r: F.Raw, state: str, t: float = H) -> None:
    """Asserts the instance is (still) in `state`, by a call only that state allows."""
    n = len(r.messages)
    if state == INST:
        assert r.setup() == OK, r.errors(n)
    elif state == INIT:
        assert r.call("fmi2ExitInitializationMode") == OK, r.errors(n)
    elif state == STEP:
        assert r.step(t, H) == OK, r.errors(n)
    elif state == TERM:
        v = c_double()
        assert r.call("fmi2GetRealStatus", F.LAST_SUCCESSFUL_TIME, byref(v)) == OK
        assert r.step(t, H) == ERROR and "terminated" in r.errors(n)[-1]
    else:
        # Gettable (not instantiated), not settable (not instantiated, initialization
        # mode or step complete), no status (not terminated): the error state.
        out = next(v for v in r.fmu.variables if v.type == "Real")
        assert r.get_reals([out.vr])[0] == OK, r.errors(n)
        assert r.call("fmi2SetReal", vrs([out.vr]), 1, reals([0.0])) == ERROR
        assert r.call("fmi2GetRealStatus", F.LAST_SUCCESSFUL_TIME, byref(c_double())) == ERROR
        assert all("illegal call sequence" in e for e in r.errors(n)), r.errors(n)


def new_error(r: F.Raw, since: int) -> str:
    """The error logged since message `since` (there must be one, and it must say why)."""
    errs = r.errors(since)
    assert errs, "fmi2Error without a log line"
    assert all(len(e) > 20 for e in errs), errs
    return " | ".join(errs)


def a_state_blob(libs, name) -> bytes:
    r = new(libs, name, STEP, instance_name="donor")
    s, st_ = r.get_state()
    assert s == OK
    s, blob = r.serialize(st_)
    assert s == OK and blob
    r.free_state(st_)
    r.free()
    return blob


def valid_call(r: F.Raw, fname: str, blob: bytes):
    """Calls `fname` with arguments that are valid except, possibly, for the state."""
    fmu = r.fmu
    real_out = next(v for v in fmu.variables if v.type == "Real" and v.causality == "output")
    real_in = first_input(fmu)
    by_type = {t: [v for v in fmu.variables if v.type == t] for t in
               ("Real", "Integer", "Boolean", "String")}
    if fname == "fmi2SetDebugLogging":
        return r.call(fname, 1, 0, None)
    if fname == "fmi2SetupExperiment":
        return r.setup()
    if fname in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode",
                 "fmi2Terminate", "fmi2Reset", "fmi2CancelStep"):
        return r.call(fname)
    if fname.startswith("fmi2Get") and fname[7:] in by_type:
        t = fname[7:]
        vars_ = by_type[t][:1]
        arr = {"Real": reals, "Integer": ints, "Boolean": ints, "String": strings}[t]
        out = arr([0] * len(vars_)) if t != "String" else strings([None])
        return r.call(fname, vrs([v.vr for v in vars_]), len(vars_), out)
    if fname == "fmi2SetReal":
        return r.call(fname, vrs([real_in.vr]), 1, reals([1.0]))
    if fname in ("fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString"):
        # nvr = 0 (not every FMU has a settable variable of each type in each state):
        # the call still goes through the state check.
        return r.call(fname, None, 0, None)
    if fname == "fmi2GetFMUstate":
        s, st_ = r.get_state()
        if s == OK:
            assert r.free_state(st_) == OK
        return s
    if fname in ("fmi2SetFMUstate", "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize",
                 "fmi2SerializeFMUstate"):
        s0, st_ = r.get_state()
        assert s0 == OK
        if fname == "fmi2SetFMUstate":
            s = r.call(fname, st_)
        elif fname == "fmi2FreeFMUstate":
            return r.free_state(st_)
        elif fname == "fmi2SerializedFMUstateSize":
            n = c_size_t()
            s = r.call(fname, st_, byref(n))
        else:
            s, _ = r.serialize(st_)
        r.free_state(st_)
        return s
    if fname == "fmi2DeSerializeFMUstate":
        s, st_ = r.deserialize(blob)
        if s == OK:
            r.free_state(st_)
        return s
    if fname == "fmi2GetDirectionalDerivative":
        known, unknown = vrs([real_in.vr]), vrs([real_out.vr])
        return r.call(fname, unknown, 1, known, 1, reals([1.0]), reals([0.0]))
    if fname == "fmi2SetRealInputDerivatives":
        return r.call(fname, vrs([real_in.vr]), 1, ints([1]), reals([0.0]))
    if fname == "fmi2GetRealOutputDerivatives":
        return r.call(fname, vrs([real_out.vr]), 1, ints([1]), reals([0.0]))
    if fname == "fmi2DoStep":
        return r.step(H, H)
    if fname == "fmi2GetStatus":
        return r.call(fname, F.DO_STEP_STATUS, byref(c_int()))
    if fname == "fmi2GetRealStatus":
        return r.call(fname, F.LAST_SUCCESSFUL_TIME, byref(c_double()))
    if fname == "fmi2GetIntegerStatus":
        return r.call(fname, F.DO_STEP_STATUS, byref(c_int()))
    if fname == "fmi2GetBooleanStatus":
        return r.call(fname, F.TERMINATED, byref(c_int()))
    if fname == "fmi2GetStringStatus":
        return r.call(fname, F.PENDING_STATUS, byref(c_char_p()))
    raise AssertionError(f"no valid call for {fname}")


#: State after an accepted call with valid arguments.
AFTER = {
    "fmi2EnterInitializationMode": INIT,
    "fmi2ExitInitializationMode": STEP,
    "fmi2Terminate": TERM,
    "fmi2Reset": INST,
}


def expected_status(fname: str, state: str) -> int:
    if state not in ALLOWED[fname]:
        return ERROR
    if fname in UNSUPPORTED:
        return ERROR
    if fname in ("fmi2GetStatus", "fmi2GetIntegerStatus", "fmi2GetStringStatus"):
        return DISCARD
    return OK


# Serialized states. Envelope (little endian): magic "QFMUSTAT" | version u32 | identifier
# (u16 length + bytes) | GUID (u16 length + bytes) | payload length u64 | payload | FNV-1a 64
# of all before.

def fnv1a(data: bytes) -> int:
    h = 0xcbf29ce484222325
    for b in data:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def envelope(blob: bytes):
    """(offset of the payload, payload length) in the documented layout."""
    pos = 8 + 4
    for _ in range(2):  # identifier, GUID
        (n,) = struct.unpack_from("<H", blob, pos)
        pos += 2 + n
    (length,) = struct.unpack_from("<Q", blob, pos)
    return pos + 8, length


def reseal(body: bytes | bytearray) -> bytes:
    """The state without its checksum, `body`, with its FNV-1a checksum appended."""
    body = bytes(body)
    return body + struct.pack("<Q", fnv1a(body))
