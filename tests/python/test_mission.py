"""Mission-level tests of QuadController.fmu + QuadPlant.fmu through fmpy (issue 4).

Two long missions, a circle and a lawnmower (Table 1 parameters, nominal discharge, h = 2 ms,
Gauss-Seidel with the controller first, the shipped calibration), each flown until the
vehicle has resumed the trajectory after its third recharge; every test of the long
missions reads the same module-scoped run. Short runs check faster discharges and the
Python route of the endurance-test calibration.

What is observed and how:

- every communication step, a callback reads ``mode`` and ``emergency`` with raw FMI calls;
  at every change it takes a snapshot (time, step index, t_gen, p_r(t_gen), position,
  true and estimated loss, SOE, ...): the transitions of the automaton, exactly;
- every 25 steps (50 ms) the runner records :data:`RECORD` (a table).

The mission manager's outputs ``t_gen`` and ``ref.pos.*`` = p_r(t_gen) are those the step
used (before its advance), and the guards see the plant outputs of the previous step; the
tests compare accordingly.
"""

from __future__ import annotations

import ctypes
import json
import math
import time
import zipfile
from dataclasses import dataclass, field

import numpy as np
import pytest
from fmpy import read_model_description

from quadsim.fmus import fmu_path
from quadsim.runner import CoSimulation
from quadsim.scenarios import area_parameters

H = 0.002
EVERY = 25

#: Table 1 of the paper (and eps_z); the controller's start values must be these.
TABLE1 = {"dT_M_max": 0.20, "delta_M": 0.05, "dT_crit": 0.35, "delta_crit": 0.03,
          "K_eps": 0.5, "v_traj": 0.5, "v_M": 0.8, "z_traj": -1.5, "r_m": 0.15,
          "r_t": 0.25, "h_a": 0.05, "R_m": 0.07, "R_t": 0.13, "eps_z": 0.1}

#: The edges of the automaton, written down from the module documentation of
#: crates/quad_mission/src/automaton.rs (ALLOWED_EDGES and TAKEOFF_EDGE): the mission macro-mode
#: {-1, 0, 1} goes to any landing mode {2, 3, 4}; -1 -> 0, -1 -> 1, 0 -> 1, 1 -> 0 inside it;
#: 2 -> 3, 2 -> 4, 3 -> 2, 3 -> 4 and 3 -> 3 (a change of j while landing) in the landing
#: macro-mode; 2 and 3 back to 0 or 1 (resume); 4 -> -1 (take-off after a recharge). Not
#: edges: 0 -> -1 (Guard(0,-1) is empty), 4 -> {0, 1, 2, 3} (motors off), 2/3 -> -1.
EDGES = {(-1, 0), (-1, 1), (0, 1), (1, 0),
         (-1, 2), (-1, 3), (-1, 4), (0, 2), (0, 3), (0, 4), (1, 2), (1, 3), (1, 4),
         (2, 3), (2, 4), (3, 2), (3, 4), (3, 3),
         (2, 0), (2, 1), (3, 0), (3, 1),
         (4, -1)}

#: Mode changes per battery cycle: the nominal cycle is -1 -> 0 -> 1 -> 2 -> 3 -> 4 -> -1
#: (6); allowed on top, one fall-back from tracking to the approach and back (1 -> 0 -> 1,
#: the transient at the entry into tracking). More is chattering.
MAX_SWITCHES_PER_CYCLE = 8

#: |thrust_loss_est - thrust_loss| while tracking (q = 1).
EST_ERROR_TRACKING = 0.01

RECORD = [
    "plant.pos.x", "plant.pos.y", "plant.pos.z", "plant.thrust_loss", "plant.battery.soe",
    "plant.on_ground", "plant.crashed", "plant.charge_complete", "plant.charge_count",
    "controller.mode", "controller.emergency", "controller.t_gen",
    "controller.thrust_loss_est", "controller.dT_M", "controller.ref.pos.x",
    "controller.ref.pos.y", "controller.ref.pos.z", "controller.tracking_error",
    "controller.mission_status", "controller.return_count", "controller.armed",
]

SNAP_CONTROLLER = ["t_gen", "ref.pos.x", "ref.pos.y", "ref.pos.z", "thrust_loss_est", "dT_M",
                   "tracking_error", "mission_status", "return_count", "armed"]
SNAP_PLANT = ["pos.x", "pos.y", "pos.z", "thrust_loss", "battery.soe", "on_ground",
              "crashed", "charge_complete", "charge_count"]


def start_values(name: str) -> dict:
    md = read_model_description(str(fmu_path(name)))
    return {v.name: v.start for v in md.modelVariables}


@dataclass
class Switch:
    """A change of mode or of j between step k-1 and step k, with the state after step k."""

    k: int
    frm: int
    to: int
    j_from: bool
    j_to: bool
    s: dict

    @property
    def t(self):
        return self.s["time"]

    def p(self):
        return np.array([self.s["pos.x"], self.s["pos.y"], self.s["pos.z"]])

    def r(self):
        return np.array([self.s["ref.pos.x"], self.s["ref.pos.y"], self.s["ref.pos.z"]])

    def pad_distance(self):
        return math.hypot(self.s["pos.x"], self.s["pos.y"])


class Watch:
    """The per-step callback: reads mode and j with raw FMI calls; snapshots at changes."""

    def __init__(self, sim: CoSimulation):
        self.c, self.p = sim.units["controller"], sim.units["plant"]
        sl = self.c.slave
        self._get_int, self._get_bool = sl.dll.fmi2GetInteger, sl.dll.fmi2GetBoolean
        self._comp = sl.component
        self._vr_mode = (ctypes.c_uint * 1)(self.c.vr("mode"))
        self._vr_j = (ctypes.c_uint * 1)(self.c.vr("emergency"))
        self._mode = (ctypes.c_int * 1)()
        self._j = (ctypes.c_int * 1)()
        self.k = 0
        self.mode, self.j = self._read()
        self.switches: list[Switch] = []
        self.resumes_after_recharge = 0
        self._after_recharge = False
        self.t_first_stop = None

    def _read(self):
        self._get_int(self._comp, self._vr_mode, 1, self._mode)
        self._get_bool(self._comp, self._vr_j, 1, self._j)
        return self._mode[0], bool(self._j[0])

    def snapshot(self, t):
        s = {"time": t}
        for n in SNAP_CONTROLLER:
            s[n] = self.c.get(n)
        for n in SNAP_PLANT:
            s[n] = self.p.get(n)
        return s

    def __call__(self, sim):
        self.k += 1
        mode, j = self._read()
        if mode != self.mode or j != self.j:
            sw = Switch(self.k, self.mode, mode, self.j, j, self.snapshot(sim.time))
            self.switches.append(sw)
            if sw.frm == 4 and sw.to == -1:
                self._after_recharge = True
            if sw.to == 1 and self._after_recharge:
                self._after_recharge = False
                self.resumes_after_recharge += 1
            self.mode, self.j = mode, j


@dataclass
class Mission:
    table: dict
    switches: list
    steps: int
    wall: float
    params: dict = field(default_factory=dict)

    def col(self, name):
        return self.table[name]

    def mode_changes(self):
        return [s for s in self.switches if s.frm != s.to]

    def landings(self):
        return [s for s in self.switches if s.to == 4 and s.frm != 4]

    def takeoffs(self):
        return [s for s in self.switches if s.frm == 4 and s.to == -1]

    def interruption_resume_pairs(self):
        entries = [s for s in self.switches if s.to == 1 and s.frm != 1]
        pairs = []
        for i in (s for s in self.switches if s.frm == 1 and s.to >= 2):
            later = [e for e in entries if e.k > i.k]
            if later:
                pairs.append((i, later[0]))
        return pairs

    def mode_at_steps(self, ks):
        """The mode output at step indices ``ks`` (from the exact switch list)."""
        ks = np.asarray(ks)
        k_sw = np.array([s.k for s in self.switches if s.frm != s.to] or [np.iinfo(int).max])
        m_sw = np.array([s.to for s in self.switches if s.frm != s.to] or [0])
        first = self.switches[0].frm if self.switches else int(self.table["controller.mode"][0])
        idx = np.searchsorted(k_sw, ks, side="right") - 1
        return np.where(idx >= 0, m_sw[np.maximum(idx, 0)], first)


def fly(controller: dict, plant: dict | None = None, t_max: float = 2600.0,
        stop=None, settle: float = 10.0, chunk: float = 50.0) -> Mission:
    """The closed loop through fmpy, in chunks of ``chunk`` s; after a chunk in which
    ``stop(watch)`` became true, runs ``settle`` s more and ends."""
    params = {"controller": dict(controller), "plant": dict(plant or {})}
    fmus = {"controller": fmu_path("QuadController"), "plant": fmu_path("QuadPlant")}
    t0 = time.perf_counter()
    parts = []
    with CoSimulation(fmus, parameters=params, order=["controller", "plant"]) as sim:
        watch = Watch(sim)
        t_stop = None
        while sim.time < t_max - 1e-9:
            t_end = min(sim.time + chunk, t_max)
            if t_stop is not None:
                t_end = min(t_end, t_stop)
            tab = sim.run(t_end, H, RECORD, every=EVERY, callback=watch)
            parts.append(tab if not parts else {k: v[1:] for k, v in tab.items()})
            if t_stop is not None and sim.time >= t_stop - 1e-9:
                break
            if t_stop is None and stop is not None and stop(watch):
                t_stop = sim.time + settle
        steps = watch.k
    table = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return Mission(table, watch.switches, steps, time.perf_counter() - t0, params)


def resumed_three_times(w: Watch) -> bool:
    return w.resumes_after_recharge >= 3


def landed_once(w: Watch) -> bool:
    return any(s.to == 4 for s in w.switches)


TRAJECTORIES = {"circle": 0, "lawnmower": 1}


@pytest.fixture(scope="module", params=list(TRAJECTORIES))
def mission(request, fmus):
    m = fly({"trajectory": TRAJECTORIES[request.param]}, stop=resumed_three_times)
    m.name = request.param
    print(f"\n{request.param}: {m.steps} steps ({m.steps * H:.0f} s) in {m.wall:.1f} s wall")
    return m


# -- Table 1 -------------------------------------------------------------------------------

def test_controller_defaults_are_table1(fmus):
    sv = start_values("QuadController")
    assert {k: float(sv[k]) for k in TABLE1} == TABLE1


# -- the long missions ---------------------------------------------------------------------

def test_three_consecutive_returns_land_on_the_pad_and_recharge(mission):
    landings, takeoffs = mission.landings(), mission.takeoffs()
    rc, cc = mission.col("controller.return_count"), mission.col("plant.charge_count")
    assert rc[-1] >= 3 and cc[-1] >= 3, (rc[-1], cc[-1])
    assert len(landings) >= 3 and len(takeoffs) >= 3
    # Consecutive: every landing is a nominal one (j = 0), followed by a recharge and a
    # take-off; the mission never ends.
    assert all(not s.j_to for s in landings)
    for n, (l, t) in enumerate(zip(landings, takeoffs), start=1):
        assert l.t < t.t
        # (charge_complete itself is cleared by the take-off step the snapshot follows.)
        assert t.s["charge_count"] == n
        assert t.s["return_count"] == n
    assert np.all(mission.col("controller.mission_status") == 0)
    assert not np.any(mission.col("controller.emergency"))


def test_every_landing_disarms_over_the_pad_below_the_critical_loss(mission):
    sv = start_values("QuadController")
    r_t, dT_crit = float(sv["r_t"]), float(sv["dT_crit"])
    for s in mission.landings():
        assert s.frm == 3, "a nominal landing disarms from the landing mode"
        assert s.pad_distance() <= r_t, (s.t, s.pad_distance())
        assert s.s["thrust_loss"] < dT_crit, (s.t, s.s["thrust_loss"])
        assert s.s["thrust_loss_est"] < dT_crit
        assert not s.s["armed"]
        print(f"{mission.name}: landing at t = {s.t:.1f} s, {s.pad_distance() * 100:.2f} cm "
              f"from the pad, true loss {s.s['thrust_loss']:.4f}, estimate "
              f"{s.s['thrust_loss_est']:.4f}, SOE {s.s['battery.soe']:.3f}")


def test_never_depleted_in_flight_never_crashed(mission):
    airborne = mission.col("plant.on_ground") == 0
    soe = mission.col("plant.battery.soe")
    assert airborne.mean() > 0.8  # it flew most of the time
    assert np.all(soe[airborne] > 0.0), soe[airborne].min()
    assert all(s.s["battery.soe"] > 0.0 for s in mission.switches)
    assert not np.any(mission.col("plant.crashed"))
    print(f"{mission.name}: smallest SOE in flight {soe[airborne].min():.3f}")


def test_t_gen_advances_only_in_tracking(mission):
    """Between consecutive samples, t_gen advances by h for each step in q = 1 (the exact
    mode of every step comes from the switch list) and by nothing otherwise. The output at
    step k is the t_gen step k used, so it counts the steps 1 .. k - 1."""
    tg = mission.col("controller.t_gen")
    ks = np.arange(len(tg)) * EVERY
    modes = mission.mode_at_steps(np.arange(1, ks[-1] + 1))
    # in1[k]: steps in q = 1 among 1 .. k; the samples k_{i-1} < k_i differ by the steps
    # in q = 1 among k_{i-1} .. k_i - 1 (from step 1).
    in1 = np.concatenate([[0], np.cumsum(modes == 1)])
    tracking = in1[ks[1:] - 1] - in1[np.maximum(ks[:-1] - 1, 0)]
    dt = np.diff(tg)
    assert np.all(dt[tracking == 0] == 0.0), "t_gen moved outside tracking"
    np.testing.assert_allclose(dt, tracking * H, rtol=0, atol=1e-9)
    # Samples recorded in q = 1 and outside it agree with the switch list.
    np.testing.assert_array_equal(mission.mode_at_steps(ks), mission.col("controller.mode"))
    assert (mission.col("controller.mode") == 1).mean() > 0.8


def test_resume_where_the_trajectory_was_left(mission):
    sv = start_values("QuadController")
    R_m = float(sv["R_m"])
    pairs = mission.interruption_resume_pairs()
    assert len(pairs) >= 3
    for i, r in pairs:
        # The resume samples the reference at the frozen t_gen: the same point p_r.
        assert r.s["t_gen"] == i.s["t_gen"]
        np.testing.assert_allclose(r.r(), i.r(), rtol=0, atol=1e-9)
        # ... which is within R_m of where the vehicle left the trajectory,
        assert np.linalg.norm(r.r() - i.p()) <= R_m
        # and the vehicle re-enters tracking within R_m of it (Guard(0,1)).
        assert r.s["tracking_error"] <= R_m + 1e-12
        print(f"{mission.name}: left at t = {i.t:.1f} s (t_gen {i.s['t_gen']:.2f} s, "
              f"|p - p_r| {np.linalg.norm(i.p() - i.r()) * 1000:.2f} mm), resumed at "
              f"t = {r.t:.1f} s from q = {r.frm}: |p_r(resume) - p(interruption)| "
              f"{np.linalg.norm(r.r() - i.p()) * 1000:.2f} mm, |p(resume) - p(interruption)| "
              f"{np.linalg.norm(r.p() - i.p()) * 1000:.1f} mm")


def test_only_edges_of_the_automaton(mission):
    assert mission.switches
    for s in mission.switches:
        if s.frm == s.to:
            assert s.frm == 3, f"j changed outside the landing mode at t = {s.t}: {s}"
        assert (s.frm, s.to) in EDGES, f"({s.frm}, {s.to}) at t = {s.t:.3f} s is not an edge"


def test_few_mode_switches_per_battery_cycle(mission):
    changes = mission.mode_changes()
    takeoffs = [s.k for s in mission.takeoffs()]
    bounds = [0] + takeoffs
    counts = [sum(1 for s in changes if a < s.k <= b) for a, b in zip(bounds, bounds[1:])]
    assert len(counts) >= 3
    print(f"{mission.name}: mode changes per battery cycle {counts}")
    assert all(6 <= c <= MAX_SWITCHES_PER_CYCLE for c in counts), counts


def test_estimate_resets_after_each_recharge(mission):
    """Disarmed on the pad the estimate is frozen at its landing value until the battery is
    restored (charge_complete, charge_time after the touchdown); the take-off that follows
    within steps starts from the initial estimate (theta_init = 0)."""
    charge_time = float(start_values("QuadPlant")["charge_time"])
    t, est = mission.col("time"), mission.col("controller.thrust_loss_est")
    cc = mission.col("plant.charge_count")
    for l, to in zip(mission.landings(), mission.takeoffs()):
        assert l.s["thrust_loss_est"] > 0.15
        assert charge_time <= to.t - l.t <= charge_time + 1.0, (l.t, to.t)
        on_pad = (t > l.t) & (t < to.t)
        assert on_pad.sum() > 0.9 * charge_time / (EVERY * H)
        assert np.all(mission.col("controller.mode")[on_pad] == 4)
        before = on_pad & (cc == l.s["charge_count"])
        after = on_pad & (cc == l.s["charge_count"] + 1)
        assert np.all((before | after)[on_pad])
        assert np.all(est[before] == est[before][0]), "adaptation frozen while disarmed"
        assert est[before][0] > 0.15
        # A sample between the recharge and the take-off (2 steps) shows the estimate reset,
        # or, at the very step the plant completes the charge, not yet seen by the controller.
        assert np.all((est[after] < 0.01) | (est[after] == est[before][0]))
        assert to.s["charge_count"] == l.s["charge_count"] + 1
        assert to.s["thrust_loss_est"] < 0.01, to.s["thrust_loss_est"]
        print(f"{mission.name}: estimate {est[before][0]:.4f} on the pad until the recharge, "
              f"{to.s['thrust_loss_est']:.4f} at the take-off {to.t - l.t:.2f} s after the "
              f"touchdown")


def test_estimate_follows_the_true_loss_while_tracking(mission):
    mode = mission.col("controller.mode")
    err = np.abs(mission.col("controller.thrust_loss_est") - mission.col("plant.thrust_loss"))
    print(f"{mission.name}: max |est - true| in tracking {err[mode == 1].max():.4f}, "
          f"airborne {err[mission.col('plant.on_ground') == 0].max():.4f}")
    assert err[mode == 1].max() < EST_ERROR_TRACKING
    # And the loss is a real signal: it rises across every cycle well above that bound.
    loss = mission.col("plant.thrust_loss")
    assert loss[mode == 1].max() - loss[mode == 1].min() > 10 * EST_ERROR_TRACKING


# -- faster discharge (section 6) -----------------------------------------------------------

@pytest.mark.parametrize("factor", [1.7, 3.0])
def test_faster_discharge_still_lands_on_the_pad(fmus, factor):
    """The first battery cycle of the lawnmower with a battery draining `factor` times
    faster than the calibration assumed. The paper reports landings on the pad up to about
    1.7; this plant lands on the pad also at 3 (see tests/mission.rs for the sweep)."""
    sv = start_values("QuadController")
    m = fly({"trajectory": 1}, {"battery.discharge_factor": factor}, t_max=1200.0,
            stop=landed_once, settle=15.0)
    print(f"factor {factor}: {m.steps} steps in {m.wall:.1f} s wall")
    landings = m.landings()
    assert len(landings) == 1
    l = landings[0]
    assert not l.j_to and l.frm == 3
    assert l.pad_distance() <= float(sv["r_t"])
    assert l.s["thrust_loss"] < float(sv["dT_crit"])
    returns = [s for s in m.switches if s.frm == 1 and s.to >= 2]
    assert len(returns) == 1 and returns[0].s["return_count"] == 1
    assert m.col("plant.charge_count")[-1] == 1
    assert np.all(m.col("controller.mission_status") == 0)
    assert not np.any(m.col("controller.emergency"))
    assert not np.any(m.col("plant.crashed"))
    airborne = m.col("plant.on_ground") == 0
    assert np.all(m.col("plant.battery.soe")[airborne] > 0.0)
    print(f"factor {factor}: returned at t = {returns[0].t:.1f} s, landed at t = {l.t:.1f} s, "
          f"{l.pad_distance() * 100:.2f} cm from the pad, true loss {l.s['thrust_loss']:.4f}, "
          f"SOE {l.s['battery.soe']:.3f}")


# -- the endurance-test calibration through fmpy --------------------------------------------

def test_python_calibration_matches_the_shipped_one(fmus, tmp_path):
    from quadsim import calibration as qcal

    with zipfile.ZipFile(fmus["QuadController"]) as z:
        shipped = json.loads(z.read("resources/calibration.json"))
    out = qcal.calibrate(fmus["QuadPlant"], tmp_path / "calibration.json")
    cal = qcal.read_calibration(out)
    csv = (tmp_path / "calibration.csv").read_text().splitlines()
    assert csv[0] == "time,thrust_loss_est" and len(csv) > 1000
    print(f"T_batt: Python route {cal['t_batt']:.2f} s, shipped {shipped['t_batt']:.2f} s")
    assert abs(cal["t_batt"] - shipped["t_batt"]) < 3.0
    # The same dT_fun: knots within a second, knot values within half a percent of loss.
    np.testing.assert_allclose(cal["curve"]["knots"], shipped["curve"]["knots"], atol=1.0)
    np.testing.assert_allclose(cal["curve"]["values"], shipped["curve"]["values"], atol=0.005)
    # The record ran until the estimate saturated (at theta_max / (m g + theta_max) = 0.5).
    assert cal["max_loss"] > 0.49 and cal["samples"] > 0.95 * shipped["samples"]


# -- a survey of real size (issue 13) -------------------------------------------------------

#: The far lawnmower (``quadsim.scenarios``, area ``far``): 60 m x 40 m, near edge 20 m from
#: the pad, far corners 82 m away.
FAR_LAWNMOWER = {"trajectory": 1, **area_parameters(1, "far")}


def resumed_twice(w: Watch) -> bool:
    return w.resumes_after_recharge >= 2


@pytest.fixture(scope="module")
def far(fmus):
    """The far lawnmower flown through fmpy until it has resumed the survey after its second
    recharge: two battery cycles whose returns start from different distances."""
    m = fly(FAR_LAWNMOWER, t_max=1500.0, stop=resumed_twice)
    print(f"\nfar survey: {m.steps} steps ({m.steps * H:.0f} s) in {m.wall:.1f} s wall")
    return m


def test_far_survey_lands_every_cycle_on_the_pad_and_resumes_where_it_stopped(far):
    sv = start_values("QuadController")
    r_t, R_m, R_t = float(sv["r_t"]), float(sv["R_m"]), float(sv["R_t"])
    landings = far.landings()
    assert len(landings) >= 2
    for s in landings:
        assert s.frm == 3 and not s.j_to, (s.t, s.frm, s.j_to)
        assert s.pad_distance() <= r_t, (s.t, s.pad_distance())
    pairs = far.interruption_resume_pairs()
    assert len(pairs) >= 2
    for i, r in pairs:
        assert i.pad_distance() > 20.0, "interrupted on the survey, not on the way to it"
        # Eq. (42)'s generalized time: the mission resumes at the point where it stopped,
        # and the vehicle re-enters tracking within (R_m + R_t) / 2 of it.
        assert np.linalg.norm(r.r() - i.p()) <= (R_m + R_t) / 2
        assert np.linalg.norm(r.p() - i.p()) <= (R_m + R_t) / 2
        print(f"far survey: left at t = {i.t:.1f} s, {i.pad_distance():.1f} m from the pad, "
              f"estimate {i.s['thrust_loss_est']:.4f}; resumed at t = {r.t:.1f} s, "
              f"{np.linalg.norm(r.p() - i.p()) * 1000:.1f} mm from where it left")
    airborne = far.col("plant.on_ground") == 0
    assert np.all(far.col("plant.battery.soe")[airborne] > 0.0)
    assert not np.any(far.col("plant.crashed"))
    assert np.all(far.col("controller.mission_status") == 0)
    assert not np.any(far.col("controller.emergency"))


def test_far_survey_return_threshold_falls_with_the_distance_home(far):
    """Eq. (44) along the path: in tracking, dT_M never rises with the distance from the
    pad, and it spans a visible range over the survey. dT_M is computed from the position
    at the start of the step, the sample holds the one after it (1 mm apart at 0.5 m/s):
    samples closer than 1 cm in distance are not compared."""
    tracking = far.col("controller.mode") == 1
    d = np.hypot(far.col("plant.pos.x"), far.col("plant.pos.y"))[tracking]
    dt_m = far.col("controller.dT_M")[tracking]
    order = np.argsort(d, kind="stable")
    d, dt_m = d[order], dt_m[order]
    # For each sample, the smallest dT_M among the samples more than 1 cm nearer the pad.
    nearer_min = np.minimum.accumulate(dt_m)
    k = np.searchsorted(d, d - 0.01, side="left") - 1
    has_nearer = k >= 0
    rises = dt_m[has_nearer] > nearer_min[k[has_nearer]] + 1e-12
    assert not np.any(rises), list(zip(d[has_nearer][rises][:5], dt_m[has_nearer][rises][:5]))
    print(f"far survey: dT_M {dt_m[0]:.4f} at {d[0]:.1f} m, {dt_m[-1]:.4f} at {d[-1]:.1f} m")
    assert d[0] < 25.0 and d[-1] > 75.0
    # The distance term moves the threshold by more than the estimate's accuracy band.
    assert dt_m[-1] < dt_m[0] - EST_ERROR_TRACKING


def test_far_survey_returns_at_a_lower_loss_the_farther_it_is(far):
    returns = sorted((i.pad_distance(), i.s["thrust_loss_est"])
                     for i, _ in far.interruption_resume_pairs())
    print(f"far survey: returns (distance from the pad m, estimate) {returns}")
    assert len(returns) >= 2
    for (d0, e0), (d1, e1) in zip(returns, returns[1:]):
        assert d1 > d0 + 5.0, f"returns from distinct distances: {returns}"
        assert e1 < e0, f"farther, lower loss at the return: {returns}"


def test_far_survey_at_the_largest_factor_of_the_sweep_lands_every_cycle_on_the_pad(fmus):
    """The robustness campaign of docs/results.md ("At real scale"): on the far survey every
    cycle lands on the pad up to 1.8 times the nominal discharge (the paper: about 1.7)."""
    sv = start_values("QuadController")
    m = fly(FAR_LAWNMOWER, {"battery.discharge_factor": 1.8},
            t_max=1400.0)
    landings = m.landings()
    print(f"far survey at 1.8 x: landings at {[round(s.t, 1) for s in landings]} s, "
          f"{[round(s.pad_distance() * 100, 2) for s in landings]} cm from the pad, SOE "
          f"{[round(s.s['battery.soe'], 3) for s in landings]}")
    assert len(landings) >= 3
    for s in landings:
        assert s.frm == 3 and not s.j_to
        assert s.pad_distance() <= float(sv["r_t"])
    assert np.all(m.col("controller.mission_status") == 0)
    assert not np.any(m.col("plant.crashed"))


def test_far_survey_beyond_it_lands_in_place_softly(fmus):
    """At 2.2 times the first return does not reach the pad: the thrust-reserve check lands
    the vehicle where it is (j = 1, mission_status 2) before the thrust runs out; no crash,
    never an empty battery in flight."""
    sv, pv = start_values("QuadController"), start_values("QuadPlant")
    m = fly(FAR_LAWNMOWER, {"battery.discharge_factor": 2.2},
            t_max=600.0, stop=landed_once, settle=5.0)
    landings = m.landings()
    assert len(landings) == 1
    l = landings[0]
    print(f"far survey at 2.2 x: landed in place at t = {l.t:.1f} s, "
          f"{l.pad_distance():.1f} m from the pad, true loss {l.s['thrust_loss']:.3f}, "
          f"SOE {l.s['battery.soe']:.3f}")
    assert l.j_to and l.frm == 3
    assert l.pad_distance() > float(pv["pad.radius"])
    assert m.col("controller.mission_status")[-1] == 2
    assert m.col("plant.charge_count")[-1] == 0
    assert not np.any(m.col("plant.crashed"))
    airborne = m.col("plant.on_ground") == 0
    assert np.all(m.col("plant.battery.soe")[airborne] > 0.0)
    # Landed while full thrust still carries the weight.
    assert l.s["thrust_loss"] < 1.0 - float(sv["mass"]) * float(sv["g"]) / float(sv["thrust_max"])
