"""Forged FMU states: serialized states whose checksum is right but whose fields are not.

The checksum of a serialized state (FNV-1a 64, crates/fmi2_export/src/fmu_state.rs) guards against
damage, not against a forger: anyone can recompute it, as these tests do. So
fmi2DeSerializeFMUstate (and fmi2SetFMUstate) check every field of the state as the call
that set it checks it: the instance clock (finite, within [start, stop]), the stop time
(finite), the state machine against the model (step complete only with an initialized
model), every parameter and input (the checks of fmi2Set and of the initialization),
and the model's internal copies of its parameters (the battery's own E_crit, r0_drift,
r0_sigma; the plant's step_max). A refused state is fmi2Error with the reason; nothing
of the instance's model or clock changes.

Envelope (little endian): magic "QFMUSTAT" | version u32 | identifier (u16 length +
bytes) | GUID (u16 length + bytes) | payload length u64 | payload | FNV-1a 64 of all
before. Payload (bincode, fixed-width integers): machine state u32 | time f64 |
start time f64 | stop time (u8 tag, f64 if 1) | tunables changed u8 | the model.
"""

from __future__ import annotations

import math
import struct
import sys
from ctypes import byref, c_double
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "harness"))
import fmi2raw as F  # noqa: E402
from fmi2raw import ERROR, OK  # noqa: E402

from conftest import FMUS  # noqa: E402
from hostile import envelope, reseal  # noqa: E402

H = 0.002
NAN, INF = float("nan"), float("inf")
INSTANTIATED, STEP_COMPLETE = 0, 2  # MachineState variant indices


def f64(x: float) -> bytes:
    return struct.pack("<d", x)


def instance(libs, name, label="forged") -> F.Raw:
    fmu, lib = libs[name]
    r = F.Raw(lib, fmu, instance_name=label)
    assert r.component
    return r


def stepped(libs, name, stop: float | None = None) -> F.Raw:
    """An instance after one step of H from t = 0 (with a stop time if given)."""
    r = instance(libs, name, "donor")
    if stop is None:
        assert r.setup() == OK
    else:
        assert r.call("fmi2SetupExperiment", 0, 0.0, 0.0, 1, stop) == OK
    assert r.call("fmi2EnterInitializationMode") == OK
    assert r.call("fmi2ExitInitializationMode") == OK, r.errors()
    assert r.step(0.0, H) == OK, r.errors()
    return r


def blob_of(r: F.Raw) -> bytes:
    s, st_ = r.get_state()
    assert s == OK
    s, blob = r.serialize(st_)
    assert s == OK
    r.free_state(st_)
    return blob


def body_of(blob: bytes) -> bytearray:
    return bytearray(blob[:-8])


def replace_nth(body: bytearray, old: float, new: float, which: int, count: int) -> None:
    """Replaces occurrence `which` (0-based) of the f64 `old` in the payload, which must
    hold it exactly `count` times (so the test knows which copy it forges)."""
    pat = f64(old)
    start = envelope(bytes(body) + b"\0" * 8)[0]
    hits = []
    i = body.find(pat, start)
    while i >= 0:
        hits.append(i)
        i = body.find(pat, i + 1)
    assert len(hits) == count, (old, len(hits))
    body[hits[which]:hits[which] + 8] = f64(new)


def refused(libs, name, forged: bytes, why: str) -> None:
    """The forged state is refused by a stepped instance with `why` in the message, and
    the instance's clock and outputs are what they were."""
    r = stepped(libs, name)
    outs = [v.vr for v in r.fmu.of("Real", "output")]
    _, before = r.get_reals(outs)
    k = len(r.messages)
    s, _ = r.deserialize(forged)
    assert s == ERROR, f"forged state accepted ({why})"
    msg = " | ".join(r.errors(k))
    assert "invalid state" in msg and why in msg, msg
    s, after = r.get_reals(outs)
    assert s == OK and after == before
    r.free()


@pytest.mark.parametrize("name", FMUS)
def test_the_unforged_state_resealed_is_accepted(libs, name):
    """The control: the same bytes, resealed by the test's own FNV-1a, restore."""
    donor = stepped(libs, name, stop=10.0)
    blob = blob_of(donor)
    assert reseal(body_of(blob)) == blob
    r = instance(libs, name)
    s, st_ = r.deserialize(blob)
    assert s == OK, r.errors()
    assert r.call("fmi2SetFMUstate", st_) == OK
    assert r.step(H, H) == OK, r.errors()


@pytest.mark.parametrize("name", FMUS)
@pytest.mark.parametrize("clock", [NAN, INF, -INF, -1.0, 11.0])
def test_a_clock_that_is_not_finite_or_outside_start_stop_is_refused(libs, name, clock):
    donor = stepped(libs, name, stop=10.0)
    body = body_of(blob_of(donor))
    p = envelope(bytes(body) + b"\0" * 8)[0]
    assert struct.unpack_from("<I", body, p)[0] == STEP_COMPLETE
    assert struct.unpack_from("<d", body, p + 4)[0] == H
    body[p + 4:p + 12] = f64(clock)
    refused(libs, name, reseal(body), "the instance time is")
    # Restoring it would have reported the forged clock as fmi2LastSuccessfulTime.
    r = stepped(libs, name)
    v = c_double()
    assert r.call("fmi2GetRealStatus", F.LAST_SUCCESSFUL_TIME, byref(v)) == OK
    assert math.isfinite(v.value)


@pytest.mark.parametrize("name", FMUS)
@pytest.mark.parametrize("stop", [NAN, INF, -5.0])
def test_a_stop_time_that_is_not_finite_or_before_the_start_is_refused(libs, name, stop):
    donor = stepped(libs, name, stop=10.0)
    body = body_of(blob_of(donor))
    p = envelope(bytes(body) + b"\0" * 8)[0]
    assert body[p + 20] == 1 and struct.unpack_from("<d", body, p + 21)[0] == 10.0
    body[p + 21:p + 29] = f64(stop)
    refused(libs, name, reseal(body), "the stop time is")


@pytest.mark.parametrize("name", FMUS)
def test_step_complete_on_a_model_never_initialized_is_refused(libs, name):
    donor = instance(libs, name, "never-initialized")
    body = body_of(blob_of(donor))
    p = envelope(bytes(body) + b"\0" * 8)[0]
    assert struct.unpack_from("<I", body, p)[0] == INSTANTIATED
    body[p:p + 4] = struct.pack("<I", STEP_COMPLETE)
    refused(libs, name, reseal(body), "step complete but the model was never initialized")


@pytest.mark.parametrize("name,count", [("RintBattery", 2), ("QuadPlant", 3)])
def test_a_negative_energy_in_the_batterys_own_copy_is_refused(libs, name, count):
    """battery.energy reads 22.2 Wh, the battery's own copy says -22.2: the SOE would
    stand still. The copy is the last occurrence (the variables come first)."""
    body = body_of(blob_of(stepped(libs, name)))
    replace_nth(body, 22.2, -22.2, count - 1, count)
    refused(libs, name, reseal(body), "battery.energy must be > 0, got -22.2")


@pytest.mark.parametrize("name,count", [("RintBattery", 2), ("QuadPlant", 3)])
@pytest.mark.parametrize("param,value", [("battery.r0_drift", 1e-5),
                                         ("battery.r0_sigma", 1e-4)])
def test_nan_battery_parameters_in_any_copy_are_refused(libs, name, count, param, value):
    for which in range(count):
        body = body_of(blob_of(stepped(libs, name)))
        replace_nth(body, value, NAN, which, count)
        refused(libs, name, reseal(body), param)


@pytest.mark.parametrize("name,count", [("RintBattery", 1), ("QuadPlant", 2)])
def test_a_nan_step_max_in_any_copy_is_refused(libs, name, count):
    for which in range(count):
        body = body_of(blob_of(stepped(libs, name)))
        replace_nth(body, 0.001, NAN, which, count)
        refused(libs, name, reseal(body), "step_max")


def test_a_discharge_factor_of_zero_in_a_state_is_refused(libs):
    """A tunable the set path refuses cannot come in through a state either."""
    body = body_of(blob_of(stepped(libs, "RintBattery")))
    fmu = libs["RintBattery"][0]
    # The variables come first in the model, in the order of the struct: the discharge
    # factor is the last f64 before step_max (0.001), whose first occurrence is the
    # variable.
    pat = f64(0.001)
    i = body.find(pat, envelope(bytes(body) + b"\0" * 8)[0])
    assert struct.unpack_from("<d", body, i - 8)[0] == float(
        fmu.var("battery.discharge_factor").start)
    body[i - 8:i] = f64(0.0)
    refused(libs, "RintBattery", reseal(body), "battery.discharge_factor must be > 0, got 0")
