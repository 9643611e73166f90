"""Values set and got through the C ABI: unknown and wrong-type value references,
duplicated references, null arrays, NaN and infinite inputs, values outside min/max,
variables that may not be set in the state, tunable parameters, and a parameter
combination (a lawnmower with a 1 nm spacing) that would ask for an enormous route."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "harness"))
from fmi2raw import ERROR, OK, ints, reals, strings, vrs  # noqa: E402

from conftest import FMUS  # noqa: E402
from hostile import (
    H, INF, INIT, INST, NAN, STEP, TERM, first_input, may_set, new, new_error, probe_state)  # noqa: E402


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
    fmi2Error naming lawn.spacing. The lane count is bounded in crates/quad_mission/src/trajectory.rs;
    the call runs in a child process so that an unbounded allocation, which aborts the
    process, fails this test instead of ending the test run."""
    import subprocess

    p = subprocess.run([sys.executable, "-c", LAWNMOWER_CHILD,
                        str(Path(__file__).resolve().parents[1] / "harness"),
                        str(fmus["QuadController"]), str(tmp_path)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, f"the process died ({p.returncode}): {p.stderr[-300:]}"
    assert "status 3" in p.stdout and "lawn.spacing" in p.stdout, p.stdout
