"""fmi2Instantiate and fmi2SetDebugLogging with bad or unusual arguments: refusals with a
reason, a resource location that is not a file URI, null category arrays, and which log
categories each call turns on."""

from __future__ import annotations

import sys
from ctypes import byref
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "harness"))
import fmi2raw as F  # noqa: E402
from fmi2raw import ERROR, OK, strings  # noqa: E402

from conftest import FMUS  # noqa: E402
from hostile import H, INST, STEP, new, new_error  # noqa: E402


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
