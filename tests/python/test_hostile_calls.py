"""Every FMI 2.0 instance function called in every state of the instance (hostile.py says
what the standard prescribes and what this FMU chose where it leaves a choice): the
status, the log line of every refusal and the state the call leaves; freeing an instance
in every state; the status queries."""

from __future__ import annotations

import sys
from ctypes import byref, c_char_p, c_double, c_int
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "harness"))
import fmi2raw as F  # noqa: E402
from fmi2raw import DISCARD, ERROR, OK  # noqa: E402

from conftest import FMUS  # noqa: E402
from hostile import (
    AFTER, ALLOWED, H, INIT, INST, STATES, STEP, UNSUPPORTED, a_state_blob, expected_status,
    new, new_error, probe_state, valid_call)  # noqa: E402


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
