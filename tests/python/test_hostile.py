"""Each FMU's shared library called the way a buggy master calls it.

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
"""

from __future__ import annotations

import ctypes
import math
import random
import struct
import sys
from ctypes import byref, c_char_p, c_double, c_int, c_size_t, c_void_p
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "harness"))
import fmi2raw as F  # noqa: E402
from fmi2raw import DISCARD, ERROR, OK, ints, reals, strings, vrs  # noqa: E402

import scenarios  # noqa: E402
from conftest import FMUS  # noqa: E402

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


# ---------------------------------------------------------------------------------------
# Fixtures and helpers
# ---------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def libs(fmus, tmp_path_factory):
    """Each FMU extracted, its own copy of the library loaded."""
    return F.load_all({n: fmus[n] for n in FMUS}, tmp_path_factory.mktemp, "hostile")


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


# ---------------------------------------------------------------------------------------
# Every function in every state
# ---------------------------------------------------------------------------------------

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


@pytest.mark.parametrize("state", STATES)
@pytest.mark.parametrize("name", FMUS)
def test_every_function_in_every_state(libs, name, state):
    """Each of the 33 instance functions, on a fresh instance in each of the five states:
    the status of the standard's state table, a log line for every refusal ("illegal call
    sequence" when the state forbids the call), and the state it leaves the instance in."""
    blob = a_state_blob(libs, name)
    problems = []
    for fname in F.FUNCTIONS:
        if fname in ("fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2Instantiate",
                     "fmi2FreeInstance"):
            continue
        r = new(libs, name, state)
        n = len(r.messages)
        got = valid_call(r, fname, blob)
        want = expected_status(fname, state)
        if got != want:
            problems.append(f"{fname}: {F.STATUS_NAMES[got]}, expected "
                            f"{F.STATUS_NAMES[want]} ({r.errors(n)})")
            r.free()
            continue
        if got == ERROR:
            why = new_error(r, n)
            if state not in ALLOWED[fname]:
                key = "synchronously" if fname == "fmi2CancelStep" else "illegal call sequence"
                if key not in why:
                    problems.append(f"{fname}: refused without saying why: {why}")
            elif UNSUPPORTED[fname] not in why:
                problems.append(f"{fname}: refused without naming the capability: {why}")
        elif r.errors(n):
            problems.append(f"{fname}: {F.STATUS_NAMES[got]} but logged {r.errors(n)}")
        after = AFTER.get(fname, state) if got == OK else state
        try:
            t = {INIT: 0.0}.get(state, H) + (H if fname == "fmi2DoStep" else 0.0)
            probe_state(r, after, t=t)
        except AssertionError as e:
            problems.append(f"{fname}: not in state {after} afterwards: {e}")
        r.free()
    assert not problems, "\n".join(problems)


def test_version_and_types_platform(libs):
    for name in FMUS:
        lib = libs[name][1]
        assert lib.fmi2GetVersion() == b"2.0"
        assert lib.fmi2GetTypesPlatform() == b"default"


@pytest.mark.parametrize("state", STATES)
@pytest.mark.parametrize("name", FMUS)
def test_free_instance_in_every_state_and_null(libs, name, state):
    r = new(libs, name, state)
    s, st_ = r.get_state()
    assert s == OK
    r.free()  # the instance goes; a state taken from it stays usable by another
    other = new(libs, name, INST, instance_name="other")
    assert other.call("fmi2SetFMUstate", st_) == OK
    assert other.free_state(st_) == OK and st_.value is None
    other.free()
    libs[name][1].fmi2FreeInstance(None)


# ---------------------------------------------------------------------------------------
# Instantiation and logging arguments
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", FMUS)
def test_instantiate_refuses_bad_arguments_with_a_reason(libs, name):
    fmu, lib = libs[name]
    cases = {
        "instanceName is a null pointer": dict(instance_name=None),
        "co-simulation only": dict(fmu_type=0),
        "matches no model": dict(guid="{00000000-0000-0000-0000-000000000000}"),
    }
    for why, kw in cases.items():
        r = F.Raw(lib, fmu, **kw)
        assert r.component is None, why
        assert any(why in m for m in r.errors()), (why, r.messages)
    # No callbacks at all: NULL (there is no logger to say why).
    assert F.Raw(lib, fmu, with_callbacks=False).component is None
    # A null GUID.
    cb = F.CallbackFunctions(logger=F.LOGGER(lambda *a: None))
    assert lib.fmi2Instantiate(b"x", 1, None, None, byref(cb), 0, 0) is None


@pytest.mark.parametrize("name", FMUS)
def test_resource_location_missing_or_not_a_file_uri_is_a_warning(libs, name):
    for uri in (None, "http://example.com/resources", "file://otherhost/x"):
        r = new(libs, name, INST, resource_uri=uri, logging_on=True)
        assert any(s == F.WARNING and "fmuResourceLocation" in m for s, _, m in r.messages)
        r.free()


@pytest.mark.parametrize("name", FMUS)
def test_set_debug_logging_null_arrays_and_null_entries(libs, name):
    r = new(libs, name, STEP)
    n = len(r.messages)
    assert r.call("fmi2SetDebugLogging", 1, 2, None) == ERROR
    assert "categories is a null pointer but nvr = 2" in new_error(r, n)
    n = len(r.messages)
    assert r.call("fmi2SetDebugLogging", 1, 2, strings([b"logCalls", None])) == ERROR
    assert "a category is null" in new_error(r, n)
    n = len(r.messages)
    assert r.call("fmi2SetDebugLogging", 1, 1, strings([b"\xff\xfe"])) == ERROR
    assert "not UTF-8" in new_error(r, n)


@pytest.mark.parametrize("name", FMUS)
def test_log_categories_at_instantiation_and_set_debug_logging(libs, name):
    """loggingOn at instantiation turns on every category but the per-call trace (masters
    such as libcosim instantiate with loggingOn whenever their own log is verbose);
    fmi2SetDebugLogging(on, no names) turns on all of them, (on, names) exactly those."""
    r = new(libs, name, STEP, logging_on=True)
    assert not [m for _, c, m in r.messages if c == "logCalls"], "call trace on by default"
    n = len(r.messages)
    assert r.call("fmi2SetDebugLogging", 1, 0, None) == OK
    assert r.step(H, H) == OK
    assert any(c == "logCalls" and "fmi2DoStep in state step complete" in m
               for _, c, m in r.messages[n:])
    assert r.call("fmi2SetDebugLogging", 1, 1, strings([b"logEvents"])) == OK
    n = len(r.messages)  # (the call above is still traced: it was on when it came)
    assert r.step(2 * H, H) == OK
    assert all(c in ("logEvents", "logStatusError") for _, c, _ in r.messages[n:]), r.messages[n:]
    # Logging off at instantiation, then one category asked for: that one only.
    q = new(libs, name, INST, resource_uri=None)
    assert q.messages == []  # the missing resource location is a warning, not shown
    assert q.call("fmi2SetDebugLogging", 1, 1, strings([b"logCalls"])) == OK
    assert q.setup() == OK and q.call("fmi2EnterInitializationMode") == OK
    s = q.call("fmi2ExitInitializationMode")
    others = [m for _, c, m in q.messages if c != "logCalls"]
    if name == "QuadController":
        # Without resources the controller has no shipped calibration: fmi2Warning, and
        # the warning it refers to is forwarded whatever the categories
        # (test_resources.py).
        assert s == F.WARNING and len(others) == 1, q.messages
        assert "no endurance-test calibration" in others[0]
    else:
        assert s == OK and others == [], q.messages
    assert any(c == "logCalls" for _, c, _ in q.messages), q.messages


# ---------------------------------------------------------------------------------------
# Value references, arrays, values
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", FMUS)
def test_unknown_and_wrong_type_value_references(libs, name):
    """A reference no variable has, or a variable of another type, for every getter and
    setter: fmi2Error naming the reference and the type."""
    fmu = libs[name][0]
    types = ("Real", "Integer", "Boolean", "String")
    for t in types:
        others = [v for v in fmu.variables if v.type != t]
        arr = {"Real": reals, "Integer": ints, "Boolean": ints, "String": strings}[t]
        for vr in (99999, 2**32 - 1, others[0].vr):
            if any(v.vr == vr and v.type == t for v in fmu.variables):
                continue
            for fn in (f"fmi2Get{t}", f"fmi2Set{t}"):
                r = new(libs, name, STEP)
                n = len(r.messages)
                vals = arr([b"x"] if t == "String" else [1])
                assert r.call(fn, vrs([vr]), 1, vals) == ERROR, (fn, vr)
                why = new_error(r, n)
                assert f"no {t} variable with value reference {vr}" in why, why
                r.free()


@pytest.mark.parametrize("name", FMUS)
def test_duplicated_value_references(libs, name):
    fmu = libs[name][0]
    r = new(libs, name, STEP)
    v = first_input(fmu)
    out = next(x for x in fmu.variables if x.causality == "output" and x.type == "Real")
    s, got = r.get_reals([out.vr, out.vr, v.vr, out.vr])
    assert s == OK and got[0] == got[1] == got[3]
    # The same input twice in one call: both are applied in order, the last one stays.
    assert r.call("fmi2SetReal", vrs([v.vr, v.vr]), 2, reals([1.25, 2.5])) == OK
    assert r.get_reals([v.vr])[1] == [2.5]
    assert r.errors() == []


@pytest.mark.parametrize("name", FMUS)
def test_empty_calls_and_null_arrays(libs, name):
    """nvr = 0 with null arrays is a valid no-op; a null array with nvr > 0 is fmi2Error
    naming the array."""
    for t in ("Real", "Integer", "Boolean", "String"):
        for fn in (f"fmi2Get{t}", f"fmi2Set{t}"):
            r = new(libs, name, STEP)
            assert r.call(fn, None, 0, None) == OK
            assert r.call(fn, vrs([1]), 0, None) == OK
            arr = {"Real": reals, "Integer": ints, "Boolean": ints,
                   "String": lambda x: strings([b"x"] * len(x))}[t]
            for vr_arg, val_arg, what in ((None, arr([0, 0]), "vr"),
                                          (vrs([1, 1]), None, "value")):
                r2 = new(libs, name, STEP)
                n = len(r2.messages)
                assert r2.call(fn, vr_arg, 2, val_arg) == ERROR
                assert f"{what} is a null pointer but nvr = 2" in new_error(r2, n)
                r2.free()
            r.free()


@pytest.mark.parametrize("state", (INST, INIT, STEP))
@pytest.mark.parametrize("name", FMUS)
def test_nan_and_infinite_inputs_are_refused_and_change_nothing(libs, name, state):
    """Every Real input set to NaN, +inf or -inf: fmi2Error naming the variable and the
    value; the call is all-or-nothing (the valid value set along with it is not applied);
    the instance is then in the error state."""
    fmu = libs[name][0]
    real_inputs = [v for v in fmu.variables if v.causality == "input" and v.type == "Real"]
    for v in real_inputs:
        for bad in (NAN, INF, -INF):
            r = new(libs, name, state)
            other = next((w for w in real_inputs if w is not v), None)
            before = r.get_reals([other.vr])[1] if other and state != INST else None
            n = len(r.messages)
            refs = [other.vr, v.vr] if other else [v.vr]
            vals = [before[0] + 1.0 if before else 1.0, bad] if other else [bad]
            assert r.call("fmi2SetReal", vrs(refs), len(refs), reals(vals)) == ERROR
            why = new_error(r, n)
            assert f"'{v.name}' set to {bad}: values must be finite" in why.replace("NaN", "nan"), why
            if before is not None:
                assert r.get_reals([other.vr])[1] == before, "a refused call changed a value"
            assert r.step(H, H) == ERROR and "illegal call sequence" in r.errors()[-1]
            r.free()


@pytest.mark.parametrize("name", FMUS)
def test_values_outside_min_max_are_refused_naming_the_range(libs, name):
    fmu = libs[name][0]
    bounded = [v for v in fmu.variables if v.type in ("Real", "Integer")
               and (v.min is not None or v.max is not None) and may_set(v, INST)]
    assert bounded
    for v in bounded:
        for x in ([v.min - 1.0] if v.min is not None else []) + \
                 ([v.max + 1.0] if v.max is not None else []):
            r = new(libs, name, INST)
            n = len(r.messages)
            if v.type == "Real":
                s = r.call("fmi2SetReal", vrs([v.vr]), 1, reals([x]))
            else:
                if not -2**31 <= x < 2**31:
                    continue
                s = r.call("fmi2SetInteger", vrs([v.vr]), 1, ints([int(x)]))
            assert s == ERROR, (v.name, x)
            assert f"'{v.name}' set to" in new_error(r, n) and "outside its range" in r.errors()[-1]
            r.free()


@pytest.mark.parametrize("name", FMUS)
def test_outputs_and_fixed_parameters_cannot_be_set_after_initialization(libs, name):
    """Every output, fixed parameter and calculated parameter, in step complete: fmi2Error
    naming the variable and why; the FMU state saved before each attempt restores the
    instance (the standard's recovery path). Tunable parameters and inputs are accepted."""
    fmu = libs[name][0]
    r = new(libs, name, STEP)
    s, good = r.get_state()
    assert s == OK
    checked = 0
    for v in fmu.variables:
        n = len(r.messages)
        if v.type == "Real":
            status = r.call("fmi2SetReal", vrs([v.vr]), 1, reals([float(v.start or 0.5)]))
        elif v.type in ("Integer", "Boolean"):
            start = int(v.start == "true") if v.type == "Boolean" \
                else int(v.start or 0)
            status = r.call(f"fmi2Set{v.type}", vrs([v.vr]), 1, ints([start]))
        else:
            status = r.call("fmi2SetString", vrs([v.vr]), 1, strings([(v.start or "").encode()]))
        if may_set(v, STEP):
            assert status == OK, (v.name, r.errors(n))
        else:
            assert status == ERROR, v.name
            why = new_error(r, n)
            kind = {"output": "is an output",
                    "calculatedParameter": "is a calculated parameter"}.get(
                v.causality, "is a fixed parameter")
            assert f"'{v.name}' {kind}" in why, why
            checked += 1
            assert r.call("fmi2SetFMUstate", good) == OK
        probe_state(r, STEP)
        r.call("fmi2SetFMUstate", good)
    assert checked >= 8
    r.free_state(good)
    # After termination nothing may be set, inputs included.
    t = new(libs, name, TERM)
    n = len(t.messages)
    assert t.call("fmi2SetReal", vrs([first_input(fmu).vr]), 1, reals([1.0])) == ERROR
    assert "illegal call sequence" in new_error(t, n)


@pytest.mark.parametrize("name", FMUS)
def test_tunable_parameters_apply_at_the_next_step(libs, name):
    fmu = libs[name][0]
    tunable = [v for v in fmu.variables if v.variability == "tunable"]
    assert tunable
    r = new(libs, name, STEP)
    for v in tunable:
        x = float(v.start) * 0.5 if v.start and float(v.start) else 0.1
        assert r.call("fmi2SetReal", vrs([v.vr]), 1, reals([x])) == OK, r.errors()
        assert r.get_reals([v.vr])[1] == [x]
    assert r.step(H, H) == OK, r.errors()


# ---------------------------------------------------------------------------------------
# Steps
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("h", [0.0, -0.0, -H, NAN, INF, -INF])
@pytest.mark.parametrize("name", FMUS)
def test_invalid_step_sizes(libs, name, h):
    r = new(libs, name, STEP)
    n = len(r.messages)
    assert r.step(H, h) == ERROR
    assert "communicationStepSize is" in new_error(r, n)
    assert r.step(H, H) == ERROR and "not allowed in state error" in r.errors()[-1]


@pytest.mark.parametrize("name", ("QuadPlant", "RintBattery"))
def test_a_step_needing_more_than_1e7_internal_steps_is_refused(libs, name):
    for h in (1e5, 1e300, float.fromhex("0x1.fffffffffffffp+1023")):
        r = new(libs, name, STEP)
        n = len(r.messages)
        assert r.step(H, h) == ERROR
        why = new_error(r, n)
        assert "10000000" in why and "internal steps" in why and "step_max" in why, why
        r.free()


@pytest.mark.parametrize("name", FMUS)
def test_tiny_and_large_steps_finish_with_finite_outputs_or_an_error(libs, name):
    """Steps the standard allows but the physics may not like: the smallest subnormal,
    1e-12 s, and (the controller, one update per step) 1e6 s. Either fmi2OK with every
    output finite, or fmi2Error with a reason."""
    fmu = libs[name][0]
    outs = [v.vr for v in fmu.of("Real", "output")]
    for h in (5e-324, 1e-12) + ((1e6,) if name == "QuadController" else ()):
        r = new(libs, name, STEP)
        n = len(r.messages)
        s = r.step(H, h)
        if s == OK:
            s2, vals = r.get_reals(outs)
            assert s2 == OK and all(math.isfinite(x) for x in vals)
            assert r.step(H + h, H) in (OK, ERROR)
        else:
            assert s == ERROR and new_error(r, n)
        r.free()


@pytest.mark.parametrize("name", FMUS)
def test_communication_point_must_match_the_fmu_time(libs, name):
    for t in (H + 1e-3, 0.0, -1.0, NAN, INF, 1e300):
        r = new(libs, name, STEP)
        n = len(r.messages)
        assert r.step(t, H) == ERROR, t
        assert "does not match the FMU's time" in new_error(r, n)
        r.free()
    r = new(libs, name, STEP)
    assert r.step(H * (1 + 1e-12), H) == OK  # rounding is not a mismatch


@pytest.mark.parametrize("name", FMUS)
def test_do_step_after_terminate(libs, name):
    r = new(libs, name, TERM)
    n = len(r.messages)
    assert r.step(H, H) == ERROR
    assert "fmi2DoStep: illegal call sequence, not allowed in state terminated" in new_error(r, n)
    assert r.call("fmi2Reset") == OK  # reset leaves terminated
    probe_state(r, INST)


@pytest.mark.parametrize("name", FMUS)
def test_stop_time_is_enforced_and_setup_arguments_checked(libs, name):
    fmu, lib = libs[name]
    r = F.Raw(lib, fmu)
    assert r.call("fmi2SetupExperiment", 0, 0.0, 0.0, 1, 5 * H) == OK
    assert r.call("fmi2EnterInitializationMode") == OK
    assert r.call("fmi2ExitInitializationMode") == OK
    for k in range(5):
        assert r.step(k * H, H) == OK, r.errors()
    n = len(r.messages)
    assert r.step(5 * H, H) == ERROR
    assert "ends after stopTime = 0.01" in new_error(r, n)
    for args in ((0, 0.0, NAN, 0, 0.0), (0, 0.0, 0.0, 1, -1.0), (0, 0.0, 0.0, 1, NAN),
                 (0, 0.0, INF, 0, 0.0)):
        r = F.Raw(lib, fmu)
        n = len(r.messages)
        assert r.call("fmi2SetupExperiment", *args) == ERROR
        assert "are not a valid interval" in new_error(r, n)
        r.free()


# ---------------------------------------------------------------------------------------
# Status queries and FMU-state pointers
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", FMUS)
def test_status_queries(libs, name):
    r = new(libs, name, STEP)
    t = c_double()
    assert r.call("fmi2GetRealStatus", F.LAST_SUCCESSFUL_TIME, byref(t)) == OK
    assert t.value == H
    b = c_int(7)
    assert r.call("fmi2GetBooleanStatus", F.TERMINATED, byref(b)) == OK and b.value == 0
    for fn, kind, out in (("fmi2GetStatus", F.DO_STEP_STATUS, c_int()),
                          ("fmi2GetStatus", 99, c_int()),
                          ("fmi2GetRealStatus", F.DO_STEP_STATUS, c_double()),
                          ("fmi2GetIntegerStatus", F.PENDING_STATUS, c_int()),
                          ("fmi2GetBooleanStatus", F.LAST_SUCCESSFUL_TIME, c_int()),
                          ("fmi2GetStringStatus", F.PENDING_STATUS, c_char_p())):
        assert r.call(fn, kind, byref(out)) == DISCARD, (fn, kind)
    for fn in ("fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
               "fmi2GetBooleanStatus", "fmi2GetStringStatus"):
        q = new(libs, name, STEP)
        n = len(q.messages)
        assert q.call(fn, F.LAST_SUCCESSFUL_TIME, None) == ERROR
        assert "value is a null pointer" in new_error(q, n)
        q.free()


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


# ---------------------------------------------------------------------------------------
# Serialized states: damaged, foreign, re-checksummed
# ---------------------------------------------------------------------------------------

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


def reseal(body: bytes) -> bytes:
    return body + struct.pack("<Q", fnv1a(body))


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
    variable and the plant's parameter). It used to pass the restore checks and make the
    next step panic inside the plant (f64::clamp with min > max; the panic was caught and
    reported as fmi2Error). The restore now validates the plant's parameters: the state is
    refused with fmi2Error naming thrust_max, and a fresh instance is unaffected."""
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


# ---------------------------------------------------------------------------------------
# Non-finite results
# ---------------------------------------------------------------------------------------

def test_finite_but_absurd_inputs_make_the_step_fail_naming_the_output(libs):
    """Finite inputs far outside the physics (1e150 rad/s, 1e300 N) drive the plant's
    state to infinity: the step that does it returns fmi2Error naming the output, never
    fmi2OK with a NaN."""
    fmu = libs["QuadPlant"][0]
    outs = [v.vr for v in fmu.of("Real", "output")]
    for var, x in (("omega_cmd.x", 1e150), ("wind_force.x", 1e300), ("wind_force.z", -1e300)):
        r = new(libs, "QuadPlant", STEP)
        r.set({"armed": True, "thrust_cmd": 12.0})
        t = H
        for _ in range(50):
            assert r.step(t, H) == OK
            t += H
        assert r.set({var: x}) == OK
        k = len(r.messages)
        s = r.step(t, H)
        assert s == ERROR, f"{var} = {x}: the step returned {F.STATUS_NAMES[s]}"
        why = new_error(r, k)
        assert "output '" in why and "after the step" in why, why
        s, vals = r.get_reals(outs)
        assert s == ERROR and "fmi2GetReal: '" in r.errors()[-1]
        r.free()


def test_nan_injected_into_a_mission_ends_with_an_error_naming_the_variable(libs):
    """Controller and plant coupled by hand (equal names, Gauss-Seidel, h = 2 ms): after
    two seconds of flight a NaN is injected into one input for one step. The injection is
    refused with fmi2Error naming the variable; every value the FMUs reported with fmi2OK
    before was finite, and the mission stops there (the instance refuses to step)."""
    ctrl_fmu, plant_fmu = libs["QuadController"][0], libs["QuadPlant"][0]
    ctrl = new(libs, "QuadController", INST, instance_name="controller")
    plant = new(libs, "QuadPlant", INST, instance_name="plant")
    for u in (ctrl, plant):
        u.init()

    def links(src, dst):
        out = {v.name: v for v in src.fmu.variables if v.causality == "output"}
        return [(out[v.name], v) for v in dst.fmu.variables
                if v.causality == "input" and v.name in out and out[v.name].type == v.type]

    p2c, c2p = links(plant, ctrl), links(ctrl, plant)

    def move(src, dst, pairs):
        for t, fn in (("Real", "Real"), ("Boolean", "Boolean")):
            ps = [(a, b) for a, b in pairs if a.type == t]
            if not ps:
                continue
            arr = reals if t == "Real" else ints
            buf = arr([0] * len(ps))
            assert src.call(f"fmi2Get{fn}", vrs([a.vr for a, _ in ps]), len(ps), buf) == OK
            vals = list(buf)[:len(ps)]
            if t == "Real":
                assert all(math.isfinite(x) for x in vals)
            assert dst.call(f"fmi2Set{fn}", vrs([b.vr for _, b in ps]), len(ps), buf) == OK

    t, inject_at, altitude = 0.0, 1000, 0.0
    for k in range(inject_at + 10):
        move(plant, ctrl, p2c)
        if k == inject_at:
            n = len(ctrl.messages)
            pos_z = ctrl_fmu.var("pos.z")
            s = ctrl.call("fmi2SetReal", vrs([pos_z.vr]), 1, reals([NAN]))
            assert s == ERROR
            assert "'pos.z' set to NaN: values must be finite" in new_error(ctrl, n)
            n = len(ctrl.messages)
            assert ctrl.step(t, H) == ERROR
            assert "illegal call sequence" in new_error(ctrl, n)
            # What it still reports is for debugging, and never a NaN with fmi2OK.
            s, vals = ctrl.get_reals([v.vr for v in ctrl_fmu.of("Real", "output")])
            assert s == ERROR or all(math.isfinite(x) for x in vals)
            break
        assert ctrl.step(t, H) == OK, ctrl.errors()
        move(ctrl, plant, c2p)
        assert plant.step(t, H) == OK, plant.errors()
        t += H
        altitude = -plant.get_reals([plant_fmu.var("pos.z").vr])[1][0]
    assert altitude > 0.3, "the mission was flying when the NaN came"


# ---------------------------------------------------------------------------------------
# Random call sequences (hypothesis)
# ---------------------------------------------------------------------------------------

SPECIAL = [0.0, -0.0, 1.0, -1.0, 0.5, 1e-300, 5e-324, 1e300, -1e300, NAN, INF, -INF]
KINDS = (F.DO_STEP_STATUS, F.PENDING_STATUS, F.LAST_SUCCESSFUL_TIME, F.TERMINATED, 42)
#: Parameters left out of random setting. step_max only scales the work of a step (min
#: 1e-7 s: up to 2e4 internal steps per 2 ms), which other tests cover. lawn.spacing: a
#: random spacing over a random rectangle builds routes of up to 1e5 lanes, slow for a
#: random test; test_lawnmower_with_a_tiny_spacing_is_refused covers the extreme.
NOT_RANDOM = {"step_max", "lawn.spacing"}


#: What a master plausibly calls next in each state.
PLAUSIBLE = {
    INST: ("fmi2SetupExperiment",) * 2 + ("fmi2EnterInitializationMode",) * 3
    + ("fmi2SetReal",) * 2 + ("fmi2SetInteger", "fmi2SetBoolean", "fmi2GetFMUstate"),
    INIT: ("fmi2SetReal",) * 2 + ("fmi2ExitInitializationMode",) * 5 + ("fmi2GetReal",),
    STEP: ("fmi2DoStep",) * 8 + ("fmi2SetReal",) * 4 + ("fmi2GetReal",) * 3
    + ("fmi2SetBoolean", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString",
       "fmi2GetFMUstate", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
       "fmi2SetFMUstate", "fmi2GetRealStatus", "fmi2SetDebugLogging", "fmi2Terminate"),
    TERM: ("fmi2GetReal", "fmi2Reset", "fmi2Reset", "fmi2GetFMUstate", "fmi2FreeInstance"),
    ERR: ("fmi2Reset",) * 3 + ("fmi2SetFMUstate",) * 2 + ("fmi2GetReal",),
}


class Oracle:
    """What one instance must answer, from the standard and the choices documented at the
    top of this file; updated from the actual status where the outcome depends on the
    model (a parameter combination it refuses, a step it cannot compute)."""

    def __init__(self, name, raw):
        self.name, self.raw = name, raw
        self.state, self.time, self.start, self.stop = INST, 0.0, 0.0, None

    def meta(self):
        return (self.name, self.state, self.time, self.start, self.stop)

    def restore(self, meta):
        _, self.state, self.time, self.start, self.stop = meta


class Random:
    """Random calls with random arguments across the three FMUs."""

    def __init__(self, libs, data):
        self.libs, self.data = libs, data
        self.units = {n: Oracle(n, new(libs, n, INST, instance_name=f"rnd-{n}")) for n in FMUS}
        self.states = []  # [c_void_p, meta]
        self.blobs = []  # (bytes, meta)
        self.calls = 0

    def draw(self, s):
        return self.data.draw(s)

    def close(self):
        u = next(iter(self.units.values()))
        for st_, _ in self.states:
            assert u.raw.free_state(st_) == OK
        for u in self.units.values():
            u.raw.free()

    # -- arguments ---------------------------------------------------------------------
    def refs(self, fmu, t, plausible=False, settable_in=None):
        """Value references of type t: mostly valid ones, some of other types, some
        random; when plausible, only variables of that type that may be set in state
        `settable_in` (or, for a get, any of that type)."""
        pool = [v.vr for v in fmu.variables if v.type == t and v.name not in NOT_RANDOM]
        if plausible:
            good = [v.vr for v in fmu.variables if v.type == t and v.name not in NOT_RANDOM
                    and (settable_in is None or may_set(v, settable_in))]
            if good:
                return self.draw(st.lists(st.sampled_from(good), min_size=1, max_size=4))
        other = [v.vr for v in fmu.variables if v.type != t]
        one = st.one_of(st.sampled_from(pool) if pool else st.just(99999),
                        st.sampled_from(other), st.integers(0, 2**32 - 1))
        return self.draw(st.lists(st.one_of(*([st.sampled_from(pool)] * 4 if pool else []),
                                            one), min_size=0, max_size=4))

    def value(self, fmu, t, vr, plausible=False):
        v = next((x for x in fmu.variables if x.vr == vr and x.type == t), None)
        base = scenarios.inputs(fmu.name, 0.0).get(v.name) if v else None
        if base is None and v is not None and v.start is not None and t != "String":
            base = float(v.start == "true") if t == "Boolean" else float(v.start)
        if plausible and base is not None:
            if t == "Real":
                return base * self.draw(st.sampled_from([1.0, 1.0, 0.95, 1.05, 0.5]))
            if t == "Integer":
                return int(base)
            if t == "Boolean":
                return int(bool(base))
        if plausible and t == "String":
            return (v.start or "").encode() if v else b""
        if t == "Real":
            near = [base * f for f in (0.5, 1.0, 1.1)] if base is not None else []
            return self.draw(st.one_of(st.sampled_from(SPECIAL + near),
                                       st.floats(allow_nan=True, allow_infinity=True)))
        if t == "Integer":
            near = [int(base)] if base is not None else []
            return self.draw(st.one_of(st.sampled_from([0, 1, 2, 3, 4, -1] + near),
                                       st.integers(-2**31, 2**31 - 1)))
        if t == "Boolean":
            return self.draw(st.sampled_from([0, 1, 2, -1]))
        return self.draw(st.sampled_from([b"", b"x", b"/nonexistent/table.csv", None,
                                          b"\xff\xfe", b"a" * 300]))

    # -- the expectation for a set -----------------------------------------------------
    def set_ok(self, fmu, t, refs, values, state):
        for vr, x in zip(refs, values):
            v = next((w for w in fmu.variables if w.vr == vr and w.type == t), None)
            if v is None or not may_set(v, state):
                return False
            if t in ("Real", "Integer"):
                if not math.isfinite(x):
                    return False
                if (v.min is not None and x < v.min) or (v.max is not None and x > v.max):
                    return False
            if t == "String" and (x is None or x == b"\xff\xfe"):
                return False
        return True

    # -- one call ----------------------------------------------------------------------
    def call(self):
        name = self.draw(st.sampled_from(FMUS))
        u = self.units[name]
        r, fmu = u.raw, u.raw.fmu
        # Six calls in ten are what a master would plausibly call next, with plausible
        # arguments (so the instances get through initialization and step); the rest are
        # any function with any arguments.
        plausible = self.draw(st.integers(0, 9)) < 6
        if plausible:
            fname = self.draw(st.sampled_from(PLAUSIBLE[u.state]))
        else:
            fname = self.draw(st.sampled_from(F.FUNCTIONS[2:]))
        p = plausible
        legal = u.state in ALLOWED.get(fname, ALL)
        n = len(r.messages)
        allowed, after = {ERROR}, None  # statuses allowed; state after an fmi2OK
        finite_check = None

        if fname == "fmi2Instantiate":
            r.free()
            u.raw = new(self.libs, name, INST, instance_name=f"rnd-{name}")
            u.state, u.time, u.start, u.stop = INST, 0.0, 0.0, None
            self.calls += 1
            return
        if fname == "fmi2FreeInstance":  # free and instantiate again: never twice
            r.free()
            u.raw = new(self.libs, name, INST, instance_name=f"rnd-{name}")
            u.state, u.time, u.start, u.stop = INST, 0.0, 0.0, None
            self.calls += 1
            return
        if fname == "fmi2SetDebugLogging":
            cats = self.draw(st.sampled_from([[], [b"logCalls"], [b"logEvents", b"logStatusError"],
                                              [b"noSuchCategory"], None]))
            on = self.draw(st.sampled_from([0, 1]))
            if cats is None:
                s = r.call(fname, on, 2, None)
            else:
                s = r.call(fname, on, len(cats), strings(cats))
            if cats is not None and b"noSuchCategory" not in cats:
                allowed = {OK}
            self.check(u, fname, s, allowed, n, legal, keep_state=cats is not None)
            return
        if fname == "fmi2SetupExperiment":
            start = self.draw(st.sampled_from([0.0] if p else [0.0, 1.5, -3.0, NAN, INF]))
            stop_def = self.draw(st.sampled_from([0, 0, 1]))
            stop = self.draw(st.sampled_from([start + 100.0] if p else
                                             [start + 1.0, start + 0.01, start - 1.0, NAN, 1e9]))
            s = r.call(fname, 0, 0.0, start, stop_def, stop)
            if legal and math.isfinite(start) and (not stop_def or (math.isfinite(stop)
                                                                    and stop >= start)):
                allowed = {OK}
                if s == OK:
                    u.start = u.time = start
                    u.stop = stop if stop_def else None
            self.check(u, fname, s, allowed, n, legal)
            return
        if fname in ("fmi2EnterInitializationMode", "fmi2Terminate"):
            s = r.call(fname)
            allowed = {OK} if legal else {ERROR}
            self.check(u, fname, s, allowed, n, legal, after=AFTER[fname])
            return
        if fname == "fmi2ExitInitializationMode":
            s = r.call(fname)
            allowed = {OK, ERROR} if legal else {ERROR}  # the parameters may be refused
            if s == OK:
                u.time = u.start
            self.check(u, fname, s, allowed, n, legal, after=STEP)
            return
        if fname == "fmi2Reset":
            s = r.call(fname)
            self.check(u, fname, s, {OK}, n, legal, after=INST)
            if s == OK:
                u.time, u.start, u.stop = 0.0, 0.0, None
            return
        if fname.startswith("fmi2Get") and fname[7:] in ("Real", "Integer", "Boolean", "String"):
            t = fname[7:]
            refs = self.refs(fmu, t, plausible=p)
            null = self.draw(st.sampled_from([None, None, None, "vr", "value"])) \
                if refs and not p else None
            arr = {"Real": reals, "Integer": ints, "Boolean": ints, "String": strings}[t]
            out = arr([0] * len(refs)) if t != "String" else strings([None] * len(refs))
            s = r.call(fname, None if null == "vr" else vrs(refs), len(refs),
                       None if null == "value" else out)
            valid = null is None and all(any(v.vr == x and v.type == t for v in fmu.variables)
                                         for x in refs)
            if legal and valid:
                # In initialization mode a get computes the initial values from what was set
                # so far, and refuses as fmi2ExitInitializationMode would when the
                # parameters set are outside what the model accepts.
                allowed = {OK, ERROR} if ((t == "Real" and u.state == ERR)
                                          or (t != "String" and u.state == INIT)) else {OK}
            if s == OK and t == "Real":
                finite_check = list(out)[:len(refs)]
            self.check(u, fname, s, allowed, n, legal)
            if finite_check is not None:
                assert all(math.isfinite(x) for x in finite_check), (fname, refs, finite_check)
            return
        if fname.startswith("fmi2Set") and fname[7:] in ("Real", "Integer", "Boolean", "String"):
            t = fname[7:]
            refs = self.refs(fmu, t, plausible=p, settable_in=u.state)
            values = [self.value(fmu, t, x, plausible=p) for x in refs]
            null = self.draw(st.sampled_from([None, None, None, "vr", "value"])) \
                if refs and not p else None
            arr = {"Real": reals, "Integer": ints, "Boolean": ints, "String": strings}[t]
            s = r.call(fname, None if null == "vr" else vrs(refs), len(refs),
                       None if null == "value" else arr(values))
            if legal and null is None and self.set_ok(fmu, t, refs, values, u.state):
                allowed = {OK}
            self.check(u, fname, s, allowed, n, legal)
            return
        if fname == "fmi2DoStep":
            if p:
                t, h = u.time, self.draw(st.sampled_from([H, H, H, 0.001, 0.004]))
            else:
                t = self.draw(st.sampled_from([u.time] * 3 + [u.time + 0.1, u.time - H, NAN]))
                h = self.draw(st.sampled_from([H, 0.001, 0.0105, 0.0, -H, NAN, INF, 1e5,
                                               1e300, 5e-324]))
            s = r.call(fname, t, h, 1)
            ok_args = (math.isfinite(h) and h > 0 and math.isfinite(t)
                       and abs(t - u.time) <= 1e-9 * max(abs(u.time), 1.0)
                       and (u.stop is None or t + h <= u.stop + 1e-9 * max(abs(u.stop), 1.0))
                       and not (name != "QuadController" and h > 1e4))
            if legal and ok_args:
                allowed = {OK, ERROR}  # the model may refuse what random inputs ask
            if s == OK:
                u.time = t + h
            self.check(u, fname, s, allowed, n, legal)
            return
        if fname == "fmi2GetFMUstate":
            reuse = self.draw(st.booleans()) and self.states
            if reuse:
                i = self.draw(st.integers(0, len(self.states) - 1))
                slot, meta = self.states[i]
                s = r.call(fname, byref(slot))
                if meta[0] == name:
                    allowed = {OK}
                    if s == OK:
                        self.states[i][1] = u.meta()
            else:
                slot = c_void_p()
                s = r.call(fname, byref(slot))
                allowed = {OK}
                if s == OK:
                    self.states.append([slot, u.meta()])
            self.check(u, fname, s, allowed, n, legal)
            return
        if fname in ("fmi2SetFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate",
                     "fmi2FreeFMUstate"):
            mine_pool = [i for i, (_, m) in enumerate(self.states) if m[0] == name]
            if not self.states or (not p and self.draw(st.integers(0, 9)) == 0):
                args = {"fmi2SetFMUstate": (None,),
                        "fmi2SerializedFMUstateSize": (None, byref(c_size_t())),
                        "fmi2SerializeFMUstate": (None, ctypes.create_string_buffer(8), 8),
                        "fmi2FreeFMUstate": (byref(c_void_p()),)}[fname]
                s = r.call(fname, *args)
                allowed = {OK} if fname == "fmi2FreeFMUstate" else {ERROR}
                self.check(u, fname, s, allowed, n, legal)
                return
            if p and mine_pool:
                i = self.draw(st.sampled_from(mine_pool))
            else:
                i = self.draw(st.integers(0, len(self.states) - 1))
            slot, meta = self.states[i]
            mine = meta[0] == name
            if fname == "fmi2SetFMUstate":
                s = r.call(fname, slot)
                allowed = {OK} if mine else {ERROR}
                if s == OK:
                    u.restore(meta)
                self.check(u, fname, s, allowed, n, legal, after=u.state)
            elif fname == "fmi2FreeFMUstate":
                s = r.call(fname, byref(slot))
                assert s == OK and slot.value is None
                self.states.pop(i)
                self.check(u, fname, s, {OK}, n, legal)
            else:
                s, blob = r.serialize(slot)
                allowed = {OK} if mine else {ERROR}
                if s == OK:
                    self.blobs.append((blob, meta))
                self.check(u, fname, s, allowed, n, legal)
            return
        if fname == "fmi2DeSerializeFMUstate":
            if not self.blobs:
                blob, meta = b"QFMUSTAT", None
            else:
                blob, meta = self.blobs[self.draw(st.integers(0, len(self.blobs) - 1))]
            damage = None if p else self.draw(st.sampled_from([None, None, "cut", "flip"]))
            if damage == "cut":
                blob = blob[: self.draw(st.integers(0, max(len(blob) - 1, 0)))]
            elif damage == "flip" and blob:
                i = self.draw(st.integers(0, len(blob) - 1))
                blob = blob[:i] + bytes([blob[i] ^ 0x10]) + blob[i + 1:]
            s, st_ = r.deserialize(blob)
            if meta is not None and meta[0] == name and damage is None:
                allowed = {OK}
            if s == OK:
                self.states.append([st_, meta])
            self.check(u, fname, s, allowed, n, legal)
            return
        if fname in UNSUPPORTED or fname == "fmi2CancelStep":
            s = valid_call(r, fname, b"")
            self.check(u, fname, s, {ERROR}, n, legal, keep_state=True)
            return
        if fname.endswith("Status"):
            kind = self.draw(st.sampled_from(KINDS))
            null = self.draw(st.integers(0, 5)) == 0
            out = {"fmi2GetStatus": c_int, "fmi2GetRealStatus": c_double,
                   "fmi2GetIntegerStatus": c_int, "fmi2GetBooleanStatus": c_int,
                   "fmi2GetStringStatus": c_char_p}[fname]()
            s = r.call(fname, kind, None if null else byref(out))
            if legal and not null:
                provided = ((fname == "fmi2GetRealStatus" and kind == F.LAST_SUCCESSFUL_TIME)
                            or (fname == "fmi2GetBooleanStatus" and kind == F.TERMINATED))
                allowed = {OK} if provided else {DISCARD}
                if s == OK and fname == "fmi2GetRealStatus":
                    assert out.value == u.time
            self.check(u, fname, s, allowed, n, legal)
            return
        raise AssertionError(f"no random call for {fname}")

    def check(self, u, fname, s, allowed, n, legal, after=None, keep_state=False):
        """The status is one the standard allows; an error says why; the state follows."""
        self.calls += 1
        assert s in allowed, (f"{u.name}.{fname} in state {u.state} returned "
                              f"{F.STATUS_NAMES[s]}, allowed {sorted(allowed)}: "
                              f"{u.raw.errors(n)}")
        if s == ERROR:
            why = new_error(u.raw, n)
            if not legal:
                assert "illegal call sequence" in why or "synchronously" in why, why
            elif not keep_state:
                assert "illegal call sequence" not in why, why
                u.state = ERR
        elif s == OK and after is not None:
            u.state = after


def test_random_call_sequences_across_the_three_fmus(libs):
    """At least 10,000 calls in random order with random arguments, on one instance of
    each FMU (freed and instantiated again now and then), with FMU states passed between
    them: after every call the status is one the standard allows in the state the oracle
    tracks, every fmi2Error has a log line (an illegal call sequence when the state
    forbids the call), every fmi2OK GetReal is finite, and the process is alive."""
    total = []

    @settings(max_examples=110, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(data=st.data())
    def run(data):
        rnd = Random(libs, data)
        try:
            for _ in range(100):
                rnd.call()
        finally:
            total.append(rnd.calls)
            rnd.close()

    run()
    assert sum(total) >= 10_000, sum(total)


# ---------------------------------------------------------------------------------------
# Known model bugs (outside the FFI layer): documented by tests that fail until fixed
# ---------------------------------------------------------------------------------------

LAWNMOWER_CHILD = r"""
import sys
sys.path.insert(0, sys.argv[1])
from pathlib import Path
import fmi2raw as F
fmu = F.extract(Path(sys.argv[2]), Path(sys.argv[3]))
r = F.Raw(F.Library(fmu.so), fmu)
r.setup()
r.call("fmi2EnterInitializationMode")
r.set({"trajectory": 1, "lawn.spacing": 1e-9, "lawn.x1": 1e6, "lawn.y1": 1e6})
s = r.call("fmi2ExitInitializationMode")
print("status", s, "|".join(r.errors()))
"""


def test_lawnmower_with_a_tiny_spacing_is_refused(fmus, tmp_path):
    """A 1000 km square surveyed with lanes 1 nm apart: fmi2ExitInitializationMode returns
    fmi2Error naming lawn.spacing (run in a child process: before the lane count was bounded
    in crates/quad_mission/src/trajectory.rs the allocation aborted the process)."""
    import subprocess

    p = subprocess.run([sys.executable, "-c", LAWNMOWER_CHILD,
                        str(Path(__file__).resolve().parents[1] / "harness"),
                        str(fmus["QuadController"]), str(tmp_path)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, f"the process died ({p.returncode}): {p.stderr[-300:]}"
    assert "status 3" in p.stdout and "lawn.spacing" in p.stdout, p.stdout
