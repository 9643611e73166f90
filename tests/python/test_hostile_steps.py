"""fmi2DoStep and fmi2SetupExperiment with bad arguments: step sizes, steps needing too many
internal steps, tiny and huge steps, a communication point off the FMU's time, a step
after fmi2Terminate or past the stop time; and steps whose results are not finite (absurd
inputs, a NaN injected into a flying mission)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "harness"))
import fmi2raw as F  # noqa: E402
from fmi2raw import ERROR, OK, ints, reals, vrs  # noqa: E402

from conftest import FMUS  # noqa: E402
from hostile import H, INF, INST, NAN, STEP, TERM, new, new_error, probe_state  # noqa: E402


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
