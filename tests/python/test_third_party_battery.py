"""A third-party battery FMU in the plant's external-battery mode, and the recharge
interface that lets such a battery fly missions with recharges.

The battery is docs/examples/TheveninBattery.py built with pythonfmu: a different model from
the plant's Rint battery (series R0 plus one RC branch, a tabulated LiPo open-circuit-voltage
curve in SOC), with the battery interface of docs/interface.md (power in; voltage and SOE out;
``charge_complete`` in, restoring the pack on its rising edge).

The plant uses the voltage thrust law (``thrust_model = 1``): thrust loss
``K_U (1 - U_L / U_L_full)`` from the battery's loaded voltage. With the SOE spline the
battery would only hand its SOE to the plant's own loss curve, and its electrical model (the
OCV curve, the sag under load) would not reach the thrust at all; with the voltage law the
thrust loss the controller must learn is the one this battery's voltage causes. ``K_U = 1.3``
and ``U_L_full = 16.6 V`` (the pack's loaded voltage when full at hover power, about 120 W:
16.8 V - 7.2 A x 0.025 Ohm) put a loss of 0.20 at about 15% SOC, so the mission manager's
return threshold (0.20) leaves charge for the trip home.

Short missions: the battery starts at SOC 0.30 (``soc_init``), so the first return comes
after about 85 s; 135 s cover take-off, tracking, return, landing, recharge and the take-off
that resumes the mission.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT
from quadsim.campaign import RECORD, summarize
from quadsim.fmus import fmu_path
from quadsim.runner import EXT_BATTERY_CONNECTIONS, CoSimulation, run

H = 0.002
K_U = 1.3
U_FULL = 16.6
PLANT_EXT = {"battery_source": 1, "thrust_model": 1, "thrust.K_U": K_U, "thrust.u_full": U_FULL}
EXAMPLE = ROOT / "docs" / "examples" / "TheveninBattery.py"


def example_module():
    import importlib.util

    spec = importlib.util.spec_from_file_location("TheveninBattery", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def thevenin_fmu(tmp_path_factory):
    from pythonfmu.builder import FmuBuilder

    out = tmp_path_factory.mktemp("thevenin")
    return FmuBuilder.build_FMU(EXAMPLE, dest=out)


def test_the_battery_fmu_alone_conserves_charge_and_restores_on_the_rising_edge(thevenin_fmu):
    """At a constant 120 W for 60 s the SOC falls by the coulomb count of the current, the
    SOE by the chemical energy drawn, and the voltage sags; the rising edge of
    charge_complete restores the pack, a level held high does not keep it full."""
    from fmpy import simulate_fmu

    t_on = 60.0
    sig = np.array([(0.0, 120.0, False), (t_on - 1e-9, 120.0, False), (t_on, 120.0, True),
                    (90.0, 120.0, True)],
                   dtype=[("time", float), ("power", float), ("charge_complete", bool)])
    r = simulate_fmu(str(thevenin_fmu), stop_time=90.0, step_size=0.01, input=sig,
                     start_values={"soc_init": 0.8},
                     output=["voltage", "current", "soc", "soe", "ocv"])
    t = r["time"]
    before = t < t_on - 0.01
    # Coulomb counting: SOC drop = integral I dt / (3600 Q).
    i_t = np.trapezoid(r["current"][before], t[before])
    d_soc = r["soc"][0] - r["soc"][before][-1]
    assert d_soc == pytest.approx(i_t / (3600 * 1.5), rel=2e-3)
    assert 0.07 < d_soc < 0.1                       # about 7.6 A for 60 s of 1.5 Ah
    # Energy: SOE drop >= delivered energy / total energy (the resistive losses come on top).
    e_total = 3600 * 1.5 * 4 * example_module().ocv_mean_cell()
    e_out = np.trapezoid(r["voltage"][before] * r["current"][before], t[before])
    d_soe = r["soe"][0] - r["soe"][before][-1]
    assert e_out / e_total < d_soe < 1.05 * e_out / e_total
    # Sag under load: the RC branch charges, the loaded voltage falls below the OCV.
    assert np.all(r["voltage"][before][1:] < r["ocv"][before][1:])
    assert r["voltage"][before][-1] < r["voltage"][before][1] - 0.05
    # Restored on the edge, then drains again while the level stays high.
    after = t > t_on + 0.02
    assert r["soc"][after][0] > 0.999 and r["soe"][after][0] > 0.999
    assert r["soc"][-1] < r["soc"][after][0] - 0.02


def mission(fmus: dict, t_end: float, params: dict, connections=(), equal_names=True,
            extra=()) -> dict:
    return run(fmus, t_end=t_end, h=H, record=list(RECORD) + list(extra), every=25,
               parameters=params, order=["controller", "plant", "pack"],
               connections=connections, equal_names=equal_names)


def test_third_party_battery_flies_a_mission_with_a_recharge(thevenin_fmu):
    """Controller + plant (external battery, voltage law) + the Thevenin FMU through the
    runner: the thrust loss is the battery's voltage sag, the estimate tracks it, the
    mission manager returns on it, lands on the pad, the pad recharges the third-party
    battery through charge_complete, and the vehicle takes off with a fresh battery."""
    fmus = {"controller": fmu_path("QuadController"), "plant": fmu_path("QuadPlant"),
            "pack": thevenin_fmu}
    tab = mission(fmus, 135.0, {"controller": {"trajectory": 1}, "plant": PLANT_EXT,
                                "pack": {"soc_init": 0.30}},
                  EXT_BATTERY_CONNECTIONS,
                  extra=["plant.battery.voltage", "pack.voltage", "pack.soc",
                         "plant.power", "pack.current"])
    t = tab["time"]
    s = summarize(tab)
    print(f"\nThevenin battery mission, 135 s from SOC 0.30: {s}")
    # The coupling: the plant's thrust loss is the voltage law of the battery's voltage,
    # which the plant mirrors from the battery one step late.
    k = t > 0.1
    u = tab["plant.battery.voltage"][k]
    law = np.clip(K_U * (1.0 - u / U_FULL), 0.0, None)
    assert np.abs(tab["plant.thrust_loss"][k] - law).max() < 1e-9
    # One step late: within 0.05 V, but for a sample that falls in the one step after the
    # recharge restores the pack (its voltage jumps by about 2.5 V), which only the charges
    # may cause.
    pack_u = tab["pack.voltage"][k]
    jump = np.abs(np.diff(pack_u, prepend=pack_u[0])) > 1.0
    assert jump.sum() <= s["charges"], np.flatnonzero(jump)
    assert np.abs(u - pack_u)[~jump].max() < 0.05
    # The battery's own behaviour drives it: under load about 14.6 V at SOC 0.29 falling
    # to about 14.1 V at the return (SOC 0.16); the loss rises from 0.16 to about 0.19.
    fly = (tab["controller.mode"] == 1)
    loss = tab["plant.thrust_loss"]
    assert 0.13 < loss[fly][0] < 0.17 and loss[fly].max() > 0.185
    # The estimate tracks that loss.
    assert s["est_error_tracking_mean"] < 0.002 and s["est_error_tracking_p95"] < 0.005
    # The mission manager returns on it and lands on the pad; the pad recharges the battery.
    assert s["returns"] == 1 and s["landings"] == s["landings_on_pad"] == 1
    assert s["charges"] == 1 and not s["crashed"] and not s["emergency"]
    assert s["mission_status"] == 0
    assert 0.18 <= s["return_thrust_loss_est_mean"] <= 0.21
    assert 0.17 <= s["landing_thrust_loss_max"] < 0.25      # never near depletion
    assert tab["pack.soc"][t < 120].min() > 0.1
    i_to = np.flatnonzero((tab["controller.mode"][:-1] == 4) & (tab["controller.mode"][1:] == -1))
    assert len(i_to) == 1
    assert tab["pack.soc"][i_to[0] + 1] > 0.999, "the battery was not restored on the pad"
    after = t > t[i_to[0]] + 5.0
    assert tab["pack.soc"][after].min() > 0.95
    assert loss[after].max() < 0.03 and tab["controller.thrust_loss_est"][after].max() < 0.05


def test_without_charge_complete_an_external_battery_is_not_restored():
    """The limitation the recharge input removes, shown with RintBattery: the same external
    mission with the plant's charge_complete not connected to the battery takes off again
    from the pad with the depleted pack (the plant's charger only restores its internal
    battery), and returns again at once; connected, the pack is full after the pad."""
    fmus = {"controller": fmu_path("QuadController"), "plant": fmu_path("QuadPlant"),
            "pack": fmu_path("RintBattery")}
    params = {"controller": {"trajectory": 1}, "plant": {"battery_source": 1},
              "pack": {"battery.soe_init": 0.25}}
    with CoSimulation(fmus, connections=EXT_BATTERY_CONNECTIONS) as sim:
        all_conns = sim.connection_list
    cut = ("plant", "charge_complete", "pack", "charge_complete")
    assert cut in all_conns
    without = [c for c in all_conns if c != cut]
    a = mission(fmus, 110.0, params, all_conns, equal_names=False)
    b = mission(fmus, 110.0, params, without, equal_names=False)
    sa, sb = summarize(a), summarize(b)
    print(f"\nwith charge_complete: {sa}\nwithout: {sb}")
    assert sa["charges"] == 1 and sb["charges"] >= 1  # the plant's charger ran in both
    ta, tb = a["time"], b["time"]
    assert a["plant.battery.soe"][ta > 100].min() > 0.95
    assert b["plant.battery.soe"][tb > 85].max() < 0.2
    assert sa["returns"] == 1 and sb["returns"] >= 2
