"""The Thevenin battery of QuadPlant (`battery.model = 1`) against an independent reference.

The reference below is written from the equations of docs/equations.md, "Thevenin battery"
(not from the Rust code), in plain Python (no numpy/scipy; numpy only in
reference_plant's power model, for the stepped power): OCV(SOC) by linear interpolation
of the table, `I = 2 P / (E + sqrt(E^2 - 4 R0 P))` with `E = OCV - U_1`,
`dSOC/dt = -I / (3600 Q_c)`, `dU_1/dt = I / C1 - U_1 / (R1 C1)`, integrated by classic RK4
at half the plant's internal step (0.5 ms), and `SOE = W(SOC) / W(1)` with
`W(s) = integral_0^s OCV`. The plant draws a constant power (disarmed, the avionics power
only) and a stepped one (armed on the ground, held down, thrust steps); the FMU's SOC, SOE,
loaded voltage, current and OCV must follow the reference.

Tolerances: RK4's error at these step sizes is far below rounding (the fastest time constant
is R1 C1 = 32.5 s, h / tau = 3e-5), so the two integrations differ by rounding accumulated
over 10^5 steps: about 1e-12 relative. The bound 1e-9 leaves that a large margin and is
still 10^4 below what a wrong term (e.g. the sign of U_1, a missing 3600) gives.
"""

from __future__ import annotations

import math

import numpy as np  # only for the power model of reference_plant; the battery ODE is plain
import pytest

from test_plant_physics import defaults
import reference_plant as rp

H = 0.002
TABLE = [(0.0, 11.6), (0.1, 13.6), (0.3, 14.8), (0.6, 15.7), (0.9, 16.5), (1.0, 16.8)]
CIRCUIT = {"battery.thevenin.R0": 0.05, "battery.thevenin.R1": 0.03,
           "battery.thevenin.C1": 1500.0}
OUT = ["battery.soc", "battery.soe", "battery.voltage", "battery.current", "battery.ocv",
       "power", "battery.r0"]


def ocv(table, soc):
    s = min(max(soc, 0.0), 1.0)
    for (s0, u0), (s1, u1) in zip(table, table[1:]):
        if s <= s1:
            return u0 + (u1 - u0) * (s - s0) / (s1 - s0)
    return table[-1][1]


def w(table, soc):
    """integral_0^soc OCV (trapezoids: OCV is linear on each row interval)."""
    s = min(max(soc, 0.0), 1.0)
    acc = 0.0
    for (s0, u0), (s1, u1) in zip(table, table[1:]):
        if s <= s0:
            break
        top = min(s, s1)
        acc += 0.5 * (top - s0) * (u0 + ocv(table, top))
    return acc


class Reference:
    """The Thevenin ODE from the equations; state (SOC, U_1)."""

    def __init__(self, table, r0, r1, c1, capacity_ah, soc):
        self.table, self.r0, self.r1, self.c1 = table, r0, r1, c1
        self.q = 3600.0 * capacity_ah
        self.soc, self.u1 = soc, 0.0

    def current(self, soc, u1, p):
        e = ocv(self.table, soc) - u1
        disc = e * e - 4.0 * self.r0 * p
        assert disc >= 0.0 and soc > 0.0, "these profiles never brown out or empty the pack"
        return 2.0 * p / (e + math.sqrt(disc))

    def rate(self, soc, u1, p):
        i = self.current(soc, u1, p)
        return -i / self.q, i / self.c1 - u1 / (self.r1 * self.c1)

    def advance(self, p, t, h):
        for _ in range(round(t / h)):
            s, u = self.soc, self.u1
            a1, b1 = self.rate(s, u, p)
            a2, b2 = self.rate(s + 0.5 * h * a1, u + 0.5 * h * b1, p)
            a3, b3 = self.rate(s + 0.5 * h * a2, u + 0.5 * h * b2, p)
            a4, b4 = self.rate(s + h * a3, u + h * b3, p)
            self.soc = s + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
            self.u1 = u + h / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4)

    def outputs(self, p):
        i = self.current(self.soc, self.u1, p)
        u_oc = ocv(self.table, self.soc)
        return {"battery.soc": self.soc, "battery.soe": w(self.table, self.soc) / w(self.table, 1.0),
                "battery.voltage": u_oc - self.u1 - self.r0 * i, "battery.current": i,
                "battery.ocv": u_oc}


@pytest.fixture
def table_file(tmp_path):
    f = tmp_path / "ocv.csv"
    f.write_text("soc,ocv\n" + "".join(f"{s},{u}\n" for s, u in TABLE))
    return str(f)


def thevenin_plant(instance, table_file, extra):
    inst = instance("QuadPlant")
    inst.init({"battery.model": 1, "battery.thevenin.ocv_table": table_file, **CIRCUIT,
               "init.pos.x": 10.0, **extra})   # off the pad: no recharge while disarmed
    return inst


def compare(inst, ref, p, label):
    for name, want in ref.outputs(p).items():
        got = inst.get(name)
        assert abs(got - want) <= 1e-9 * max(1.0, abs(want)), (label, name, got, want)


def fly(inst, ref, schedule, p_of):
    """Steps the FMU (h = 2 ms) and the reference (0.5 ms) through `schedule`, a list of
    (seconds, FMU inputs); compares every second. Returns the worst relative differences."""
    t = 0.0
    worst = {n: 0.0 for n in ref.outputs(p_of(schedule[0][1]))}
    for seconds, inputs in schedule:
        inst.set(inputs)
        p = p_of(inputs)
        for _ in range(round(seconds)):
            for _ in range(round(1.0 / H)):
                inst.slave.doStep(t, H)
                t += H
            ref.advance(p, 1.0, 0.0005)
            assert inst.get("power") == pytest.approx(p, rel=1e-12)
            for name, want in ref.outputs(p).items():
                worst[name] = max(worst[name], abs(inst.get(name) - want) / max(1.0, abs(want)))
            compare(inst, ref, p, f"t = {t:.0f} s")
    return worst


def test_constant_power_matches_the_independent_reference(instance, table_file):
    p_avionics = 150.0
    inst = thevenin_plant(instance, table_file, {"power.avionics": p_avionics,
                                                 "battery.soe_init": 0.9})
    ref = Reference(TABLE, 0.05, 0.03, 1500.0, defaults()["battery.capacity"], 0.9)
    compare(inst, ref, p_avionics, "t = 0")
    assert inst.get("battery.r0") == 0.05
    worst = fly(inst, ref, [(200, {})], lambda _: p_avionics)
    print(f"\nconstant 150 W, 200 s: worst relative differences {worst}")
    # The scenario really moves through the table and charges the RC branch.
    assert inst.get("battery.soc") < 0.9 - 0.05
    u1 = inst.get("battery.ocv") - inst.get("battery.voltage") - 0.05 * inst.get("battery.current")
    assert u1 > 0.2


def test_stepped_power_matches_the_independent_reference(instance, table_file):
    """Armed on the ground, held down by 20 N, no thrust loss (voltage law with K_U = 0):
    the power is P(T) of the power model at rest, stepped with the thrust command."""
    d = defaults()
    # Only the power model's parameters are used (its R0 checks do not apply here).
    p = rp.PlantParams.from_fmu(d, {"battery.r0_sigma": 0.0, "battery.r0_drift": 0.0})
    rho = rp.rho_isa(0.0)

    def power(inputs):
        return rp.power_demand(p, inputs.get("thrust_cmd", 0.0), np.zeros(3),
                               np.array([0.0, 0.0, -1.0]), rho)

    inst = thevenin_plant(instance, table_file, {"thrust_model": 1, "thrust.K_U": 0.0,
                                                 "battery.soe_init": 0.5})
    inst.set({"armed": True, "wind_force.z": 20.0})
    ref = Reference(TABLE, 0.05, 0.03, 1500.0, d["battery.capacity"], 0.5)
    schedule = [(20, {"thrust_cmd": 12.0}), (30, {"thrust_cmd": 3.0}),
                (30, {"thrust_cmd": 15.0}), (20, {"thrust_cmd": 0.0})]
    worst = fly(inst, ref, schedule, power)
    print(f"\nstepped power, 100 s: worst relative differences {worst}")
    assert inst.get("on_ground") and not inst.get("crashed")
    # After the last step down to the avionics power the RC branch relaxes: U_1 falls.
    assert power({"thrust_cmd": 15.0}) > 2.5 * power({"thrust_cmd": 3.0})


def test_energy_bookkeeping_in_the_fmu(instance, table_file):
    """The cells give OCV I = P + R0 I^2 + U_1^2 / R1 + d/dt (C1 U_1^2 / 2): the integral
    of the delivered power plus the losses (trapezoids at 2 ms) plus the energy left in C1
    is the SOE drop times E_full = 3600 Q_c W(1). U_1 from the outputs:
    U_1 = OCV - U_L - R0 I."""
    q = defaults()["battery.capacity"]
    inst = thevenin_plant(instance, table_file, {"power.avionics": 200.0})
    r0, r1, c1 = 0.05, 0.03, 1500.0

    def state():
        i, u_l, u_oc = (inst.get(n) for n in ("battery.current", "battery.voltage", "battery.ocv"))
        u1 = u_oc - u_l - r0 * i
        return u_l * i + r0 * i * i + u1 * u1 / r1, u1

    prev, _ = state()
    energy = 0.0
    for k in range(100_000):
        inst.slave.doStep(k * H, H)
        now, u1 = state()
        energy += 0.5 * H * (prev + now)
        prev = now
    drop = (1.0 - inst.get("battery.soe")) * 3600.0 * q * w(TABLE, 1.0)
    stored = 0.5 * c1 * u1 * u1
    print(f"\nenergy: delivered + losses {energy:.3f} J, in C1 {stored:.3f} J, "
          f"SOE drop {drop:.3f} J")
    assert drop > 0.3 * 3600.0 * q * w(TABLE, 1.0)
    assert abs(energy + stored - drop) < 1e-4 * drop


def test_built_in_table_is_the_documented_curve(instance):
    """The default table: 14.4 + 2.4 SOC - 2.4 exp(-10 SOC) V at 13 SOC, rounded to mV."""
    for soc in (0.0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0):
        inst = instance("QuadPlant")
        inst.init({"battery.model": 1, "battery.soe_init": soc})
        want = round(14.4 + 2.4 * soc - 2.4 * math.exp(-10.0 * soc), 3)
        assert abs(inst.get("battery.ocv") - want) < 1e-12, soc
        assert inst.get("battery.soc") == soc


@pytest.mark.parametrize("params, message", [
    # Outside the description's range: refused by the set.
    ({"battery.model": 2}, "'battery.model' set to 2, outside its range [0, 1]"),
    ({"battery.model": 1, "battery.thevenin.R0": -0.1},
     "'battery.thevenin.R0' set to -0.1, outside its range"),
    # In range but inconsistent: refused at initialization.
    ({"battery.model": 1, "battery.thevenin.R1": 1e-3, "battery.thevenin.C1": 0.5},
     "battery.thevenin.C1 gives the RC branch a time constant R1 C1 = 0.0005 s, below "
     "step_max = 0.001 s"),
])
def test_bad_values_are_refused_naming_the_parameter(instance, params, message):
    inst = instance("QuadPlant")
    with pytest.raises(Exception):
        inst.init(params)
    assert any(message in m for m in inst.errors()), inst.messages


def test_bad_table_is_refused_naming_the_parameter(instance, tmp_path):
    f = tmp_path / "bad.csv"
    f.write_text("soc,ocv\n0,12\n0.5,11\n1,16\n")
    inst = instance("QuadPlant")
    with pytest.raises(Exception):
        inst.init({"battery.model": 1, "battery.thevenin.ocv_table": str(f)})
    assert any("battery.thevenin.ocv_table" in m and "must not fall" in m
               for m in inst.errors()), inst.messages
