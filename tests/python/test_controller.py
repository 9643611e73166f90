"""Closed-loop tests of QuadController with QuadPlant through fmpy (issue 3).

What is tested, on the co-simulated closed loop (the runner of ``quadsim.runner``):

- hover at z_traj through the battery life with each controller (pd, pid, mrac, cmrac,
  pmrac, ``mission_enabled = false``): the adaptive laws hold the altitude while the true
  thrust loss grows to 20%, the PD's position loop sags by m g (1/lambda - 1) / kp.z, the PID
  holds without estimating anything;
- the PMRAC estimate in hover, on the 0.5 m/s circle and after a sudden 10% drop of
  thrust effectiveness, against the settling time the estimation loop's linear model
  predicts;
- the transients of MRAC, CMRAC and PMRAC (take-off with a loss already present, and the
  sudden drop): peak position error and overshoot of theta_hat;
- the loop at communication steps 1, 2, 5, 10 ms with Gauss-Seidel and Jacobi coupling.

``pytest -s`` prints the tables (altitude error per controller, transients per adaptive law,
robustness grid).

The hover is the controller's ``trajectory = 3`` (hold the point above the pad at z_traj,
the endurance test); the sudden drop is the plant's tunable ``thrust.extra_loss`` set
mid-run (lambda -> (1 - e) lambda). The first two tests check both through fmpy: the
description accepts trajectory code 3 and the controller then holds the point above the
pad, and the plant applies the tunable at the next step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest
from fmpy import read_model_description

from quadsim.fmus import fmu_path
from quadsim.runner import CoSimulation, run

H = 0.002
ORDER = ["controller", "plant"]
NAMES = {0: "pd", 1: "pid", 2: "mrac", 3: "cmrac", 4: "pmrac"}
ADAPTIVE = (2, 3, 4)
#: Diagonal of Q on the velocity rows (``AdaptiveParams::q_weight``, crates/quad_control/src/position.rs);
#: not an FMU parameter. PMRAC's P_pr = Q / (2 k_pr).
Q_V = 1.0


def _defaults(name: str) -> dict:
    md = read_model_description(str(fmu_path(name)))
    out = {}
    for v in md.modelVariables:
        if v.start is None:
            continue
        out[v.name] = {"Real": float, "Integer": int}.get(v.type, lambda s: s)(v.start)
    return out


CTRL = _defaults("QuadController")
PLANT = _defaults("QuadPlant")
M, G = CTRL["mass"], CTRL["g"]
MG = M * G
Z_TRAJ = CTRL["z_traj"]
assert (PLANT["mass"], PLANT["g"]) == (M, G), "controller and plant defaults must agree"

#: Hover over the pad at z_traj (the controller's trajectory 3, the endurance test).
HOVER = {"trajectory": 3}

#: How the sudden effectiveness drop is applied (see the module docs).
DROP_VIA = "extra_loss"
DROP = 0.10


def apply_drop(sim: CoSimulation, e: float) -> None:
    if DROP_VIA == "extra_loss":
        sim.units["plant"].set({"thrust.extra_loss": e})
    else:
        sim.units["plant"].set({"wind_force.z": MG * e / (1.0 - e)})


def loss_after_drop(plant_loss: np.ndarray, e: float) -> np.ndarray:
    """The true thrust loss once the drop is applied."""
    if DROP_VIA == "extra_loss":
        return plant_loss
    return 1.0 - (1.0 - plant_loss) * (1.0 - e)


def hover_lost_thrust(loss):
    """Lost thrust (N) in hover at thrust loss ``loss``: what theta_hat converges to."""
    return MG * loss / (1.0 - loss)


def settle_time(t, err, band, t0, t1=math.inf):
    """Time after ``t0`` from which ``|err| < band`` holds up to ``t1``; inf if never."""
    w = (t >= t0) & (t <= t1)
    tw, ew = t[w], np.abs(err[w])
    bad = np.nonzero(ew >= band)[0]
    if len(bad) == 0:
        return 0.0
    if bad[-1] + 1 >= len(tw):
        return math.inf
    return float(tw[bad[-1] + 1] - t0)


def pmrac_settle_prediction(step_n: float, band_n: float) -> float:
    """Time for the PMRAC estimate to settle within ``band_n`` (N) of a step ``step_n`` (N).

    From the derivation in crates/quad_control/src/lib.rs: along the thrust, the velocity prediction
    error y and the estimation error dTheta obey dy/dt = -k_pr y - dTheta/m,
    d dTheta/dt = c y with c = gamma q_v / (2 k_pr m), so
    dTheta'' + k_pr dTheta' + (c/m) dTheta = 0, dTheta(0) = -step, dTheta'(0) = 0 (y = 0
    before the step). Independent of the PD loop. ``gamma_theta = 0`` (the default) is the
    derived gain gamma = 2 k_pr m^2 sigma (k_pr - sigma) / q_v, sigma = 1 / adapt.tau
    (docs/controllers.md), for which c / m = sigma (k_pr - sigma)."""
    k, gamma = CTRL["pmrac.k_pr"], CTRL["gamma_theta"]
    if gamma == 0.0:
        sigma = 1.0 / CTRL["adapt.tau"]
        gamma = 2.0 * k * M * M * sigma * (k - sigma) / Q_V
    c = gamma * Q_V / (2.0 * k * M)
    disc = k * k - 4.0 * c / M
    assert disc > 0, "the default estimation loop is overdamped"
    p1, p2 = (k - math.sqrt(disc)) / 2.0, (k + math.sqrt(disc)) / 2.0
    t = np.linspace(0.0, 20.0, 200001)
    x = (p2 * np.exp(-p1 * t) - p1 * np.exp(-p2 * t)) / (p2 - p1)
    return float(t[np.argmax(x < band_n / step_n)])


def band_in_newtons(band: float, theta: float) -> float:
    """A band on the normalized estimate theta / (m g + theta), converted to newtons."""
    return band * (MG + theta) ** 2 / MG


def overshoot(t, theta_hat, truth_n, t0, t1):
    """Overshoot of theta_hat over the truth in [t0, t1], as a fraction of the step
    truth(t1) - theta_hat(t0); 0 when it never exceeds the truth."""
    w = (t >= t0) & (t <= t1)
    step = truth_n[w][-1] - theta_hat[w][0]
    return max(0.0, float(np.max(theta_hat[w] - truth_n[w]))) / step


def first_time(t, cond):
    i = np.nonzero(cond)[0]
    return float(t[i[0]]) if len(i) else math.inf


def fmt(x, scale=1.0, digits=2):
    return "inf" if not math.isfinite(x) else f"{x * scale:.{digits}f}"


# --------------------------------------------------------------------------------------
# The hover trajectory and the thrust-loss hook, through fmpy
# --------------------------------------------------------------------------------------


def test_hover_trajectory_code_3_is_accepted_through_fmpy():
    with CoSimulation({"controller": fmu_path("QuadController"), "plant": fmu_path("QuadPlant")},
                      parameters={"controller": {"trajectory": 3, "mission_enabled": False}},
                      order=ORDER) as sim:
        sim.run(0.01, H)
        c = sim.units["controller"]
        assert c.get("ref.pos.x") == CTRL["pad.x"] and c.get("ref.pos.y") == CTRL["pad.y"]
        assert c.get("ref.pos.z") == Z_TRAJ


def test_extra_loss_hook_takes_effect_mid_run():
    with CoSimulation({"controller": fmu_path("QuadController"), "plant": fmu_path("QuadPlant")},
                      parameters={"controller": {**HOVER, "mission_enabled": False},
                                  "plant": {"battery.soe_init": 0.9}},
                      order=ORDER) as sim:
        before = sim.run(5.0, H, ["plant.thrust_loss"])["plant.thrust_loss"][-1]
        sim.units["plant"].set({"thrust.extra_loss": 0.1})
        after = sim.run(5.0 + H, H, ["plant.thrust_loss"])["plant.thrust_loss"][-1]
    assert after == pytest.approx(1 - (1 - before) * 0.9, abs=1e-3)


# --------------------------------------------------------------------------------------
# Hover through the battery life, every controller
# --------------------------------------------------------------------------------------

#: Nominal discharge for the first LIFE_T_FAST seconds (SOE 1 -> 0.9: the steep rise of the
#: loss to ~0.10), then this many times faster than nominal through the near-linear part to
#: 0.20 (see the test docstrings).
LIFE_DISCHARGE = 4.0
LIFE_T_FAST = 60.0
LIFE_T_END = 195.0
LIFE_EVERY = 10  # record every 20 ms
LIFE_SETTLE = 10.0  # s after entering tracking before the steady window opens
LIFE_REC = ["plant.pos.z", "plant.thrust_loss", "plant.thrust_effectiveness", "plant.crashed",
            "controller.sp.pos.z", "controller.ref.pos.z", "controller.theta_hat",
            "controller.thrust_loss_est", "controller.mode"]


@dataclass
class Life:
    code: int
    r: dict
    t_track: float = 0.0   # first sample in tracking (mode 1)
    t_20: float = 0.0      # first sample with the true loss >= 0.20
    window: np.ndarray = field(default=None)

    @property
    def err_ref(self):  # altitude error w.r.t. the reference z_traj (+ = below)
        return self.r["plant.pos.z"] - self.r["controller.ref.pos.z"]

    @property
    def err_sp(self):  # position-loop error w.r.t. the setpoint p_d (+ = below)
        return self.r["plant.pos.z"] - self.r["controller.sp.pos.z"]

    @property
    def est_settle(self):
        """Time from which |thrust_loss_est - thrust_loss| < 0.01 up to the 20% point."""
        r = self.r
        return settle_time(r["time"], r["controller.thrust_loss_est"] - r["plant.thrust_loss"],
                           0.01, 0.0, self.t_20)

    @property
    def pd_sag_prediction(self):
        lam = self.r["plant.thrust_effectiveness"]
        return MG * (1.0 / lam - 1.0) / CTRL["kp.z"]


@pytest.fixture(scope="module")
def life_runs():
    cache = {}

    def get(code: int) -> Life:
        if code not in cache:
            with CoSimulation(
                    {"controller": fmu_path("QuadController"), "plant": fmu_path("QuadPlant")},
                    parameters={"controller": {**HOVER, "controller": code,
                                               "mission_enabled": False}},
                    order=ORDER) as sim:
                a = sim.run(LIFE_T_FAST, H, LIFE_REC, every=LIFE_EVERY)
                sim.units["plant"].set({"battery.discharge_factor": LIFE_DISCHARGE})
                b = sim.run(LIFE_T_END, H, LIFE_REC, every=LIFE_EVERY)
            r = {k: np.concatenate([a[k], b[k][1:]]) for k in a}
            t = r["time"]
            life = Life(code, r)
            life.t_track = first_time(t, r["controller.mode"] == 1)
            life.t_20 = first_time(t, r["plant.thrust_loss"] >= 0.20)
            life.window = (t >= life.t_track + LIFE_SETTLE) & (t <= life.t_20)
            cache[code] = life
        return cache[code]

    return get


def _check_life_run(life: Life):
    r, t = life.r, life.r["time"]
    assert math.isfinite(life.t_20), "the run must cover the thrust loss growing to 20%"
    assert life.t_track < 15.0
    after = (t >= life.t_track) & (t <= life.t_20)
    assert np.all(r["controller.mode"][after] == 1), "left tracking during the hover"
    assert not np.any(r["plant.crashed"][t <= life.t_20])
    assert r["plant.thrust_loss"][life.window][0] < 0.08  # the window spans the growth


@pytest.mark.parametrize("code", ADAPTIVE, ids=[NAMES[c] for c in ADAPTIVE])
def test_adaptive_laws_hold_altitude_through_the_battery_life(life_runs, code):
    """Hover at z_traj from a full battery until the true loss reaches 20%: the steady
    altitude error (window: 10 s after entering tracking, loss ~5%, up to the 20% point)
    stays below 1 cm, both against the reference and against the position setpoint p_d, and
    the estimate follows the true loss within 0.01.

    Nominal discharge for the first 60 s (SOE 1 -> 0.9, the steep rise of the loss to
    ~0.10); then the battery drains 4x faster (``battery.discharge_factor = 4``, tunable)
    through the near-linear part: the loss versus SOE is the same, only time is compressed
    (20% at ~191 s instead of ~585 s). A faster ramp can only increase the adaptation lag
    (PMRAC: dTheta = 2 m^2 k_pr^2 / (gamma q_v) * dTheta/dt = 1.11 s * dTheta/dt with the
    derived gain, docs/controllers.md), so the errors measured in that part bound the
    nominal ones."""
    life = life_runs(code)
    _check_life_run(life)
    w = life.window
    assert np.max(np.abs(life.err_ref[w])) < 0.01
    assert np.max(np.abs(life.err_sp[w])) < 0.01
    # The estimate is an estimate: it follows the loss within 0.01 from before the vehicle
    # reaches tracking (the mission decides from it) to the 20% point.
    assert life.est_settle < life.t_track


def test_pd_sags_by_the_amount_its_gain_predicts(life_runs):
    """PD alone, same flight as the adaptive laws (4x discharge after 60 s, see there): its
    position loop settles at ``e_z = m g (1/lambda - 1) / kp.z`` below its setpoint, lambda
    the true effectiveness (the plant's output), and the sag reaches ~0.2 m at 20% loss.

    The formula is the static equilibrium of eq. (17) in hover; the only dynamic term is the
    velocity error kv.z e_v, with e_v ~ d(sag)/dt ~ 1-2 mm/s, i.e. (kv.z/kp.z) d(sag)/dt
    ~ 1 mm, so the agreement is asserted to 2% of the sag (4 mm at 20%) plus that term."""
    life = life_runs(0)
    _check_life_run(life)
    w, t = life.window, life.r["time"]
    sag, pred = life.err_sp, life.pd_sag_prediction
    lag = CTRL["kv.z"] / CTRL["kp.z"] * np.abs(np.gradient(pred, t))
    assert np.all(np.abs(sag[w] - pred[w]) <= 0.02 * pred[w] + lag[w])
    # At the 20% point the PD has lost ~m g (1/0.8 - 1) / kp.z = 0.196 m to its setpoint.
    i20 = np.argmax(t >= life.t_20)
    assert sag[i20] == pytest.approx(MG * 0.25 / CTRL["kp.z"], rel=0.03)
    assert np.all(life.r["controller.theta_hat"] == 0.0)
    assert np.all(life.r["controller.thrust_loss_est"] == 0.0)


def test_guidance_hides_the_slow_pd_sag_from_the_altitude(life_runs):
    """The setpoint generator closes the loop on the measured position (eqs. 38-40:
    eps = p - p_r), so it raises p_d by the PD's sag and the altitude itself stays at z_traj
    during the slow discharge: the sag is in p - p_d, not in p - p_r. This is what the
    implementation does (the paper's closed-loop guidance); the PD loses altitude only in
    transients (see the effectiveness drop)."""
    life = life_runs(0)
    w = life.window
    offset = life.r["controller.sp.pos.z"] - life.r["controller.ref.pos.z"]
    assert np.all(np.abs(offset[w] + life.pd_sag_prediction[w]) < 0.01)
    assert np.max(np.abs(life.err_ref[w])) < 0.01


def test_pid_holds_altitude_but_estimates_nothing(life_runs):
    """PID, same flight (4x discharge after 60 s): its integral absorbs the lost thrust
    (setpoint and altitude errors below 1 cm while the loss grows to 20%), but it is not an
    estimate: theta_hat and thrust_loss_est stay exactly 0 throughout, so the mission
    cannot use it.

    What is left is the ramp lag of an integral: with the lost thrust rising at dTheta/dt
    the integral force can only follow with e_z = (dTheta/dt) / ki.z below the setpoint.
    In the near-linear part at 4x discharge (from 10 s after the switch) the measured error
    is asserted within 10% of that (the rate changes slowly; 10% covers the integral's own
    lag to that change). At nominal discharge the lag is 4x smaller."""
    life = life_runs(1)
    _check_life_run(life)
    w, r, t = life.window, life.r, life.r["time"]
    assert np.max(np.abs(life.err_sp[w])) < 0.01
    assert np.max(np.abs(life.err_ref[w])) < 0.01
    assert np.all(r["controller.theta_hat"] == 0.0)
    assert np.all(r["controller.thrust_loss_est"] == 0.0)
    assert r["plant.thrust_loss"][w].max() >= 0.195
    lag = np.gradient(hover_lost_thrust(r["plant.thrust_loss"]), t) / CTRL["ki.z"]
    ramp = w & (t >= LIFE_T_FAST + 10.0)
    assert np.all(np.abs(life.err_sp[ramp] - lag[ramp]) <= 0.1 * lag[ramp])


def test_altitude_error_table(life_runs):
    """The table of altitude error per controller over the steady window. The ordering the
    issue is about is asserted: each adaptive law's setpoint error RMS is below a tenth of
    the PD's."""
    rows = {c: life_runs(c) for c in NAMES}
    print(f"\n\nHover at z_traj through the battery life (discharge x{LIFE_DISCHARGE:g} after "
          f"{LIFE_T_FAST:.0f} s; window: tracking + {LIFE_SETTLE:.0f} s .. true loss 20%)")
    print(f"{'ctrl':6s} {'window s':>13s} {'loss':>11s} {'RMS z-z_ref':>12s} "
          f"{'max|z-z_ref|':>13s} {'RMS z-z_sp':>11s} {'max|z-z_sp|':>12s} "
          f"{'max|est-loss|':>14s} {'t_conv':>7s}")
    rms = {}
    for c, life in rows.items():
        w, r = life.window, life.r
        t = r["time"][w]
        loss = r["plant.thrust_loss"][w]
        e_ref, e_sp = life.err_ref[w], life.err_sp[w]
        est_err = np.abs(r["controller.thrust_loss_est"][w] - loss).max()
        t_conv = life.est_settle if c in ADAPTIVE else math.inf
        rms[c] = float(np.sqrt(np.mean(e_sp ** 2)))
        print(f"{NAMES[c]:6s} {t[0]:6.1f}-{t[-1]:6.1f} {loss[0]:.3f}-{loss[-1]:.3f} "
              f"{np.sqrt(np.mean(e_ref ** 2)) * 1e3:9.2f} mm {np.abs(e_ref).max() * 1e3:10.2f} mm "
              f"{rms[c] * 1e3:8.2f} mm {np.abs(e_sp).max() * 1e3:9.2f} mm {est_err:14.4f} "
              f"{fmt(t_conv):>5s} s")
    for c in ADAPTIVE:
        assert rms[c] < 0.1 * rms[0]


# --------------------------------------------------------------------------------------
# Transients: take-off with a loss present, and the sudden effectiveness drop
# --------------------------------------------------------------------------------------

TR_SOE = 0.9        # battery.soe_init: ~10% loss at take-off, nearly flat afterwards
TR_T_DROP = 30.0
TR_T_END = 55.0
TR_EVERY = 2        # record every 4 ms
TR_REC = ["plant.pos.z", "plant.thrust_loss", "plant.on_ground", "plant.crashed",
          "controller.sp.pos.z", "controller.ref.pos.x", "controller.ref.pos.y",
          "controller.ref.pos.z", "controller.theta_hat", "controller.thrust_loss_est",
          "controller.mode"]


@dataclass
class Transient:
    code: int
    a: dict  # take-off and hover, 0 .. TR_T_DROP
    b: dict  # after the drop, TR_T_DROP .. TR_T_END
    fig: dict = field(default_factory=dict)


def _transient_figures(tr: Transient) -> dict:
    a, b = tr.a, tr.b
    ta, tb = a["time"], b["time"]
    f = {}
    # Take-off: the climb from the pad to z_traj is the position step; the estimate starts at
    # theta_init = 0 with ~10% loss present.
    f["t_liftoff"] = first_time(ta, a["plant.on_ground"] == 0)
    f["to_peak_sp"] = float(np.max(np.abs(a["plant.pos.z"] - a["controller.sp.pos.z"])))
    truth_a = hover_lost_thrust(a["plant.thrust_loss"])
    f["to_overshoot"] = overshoot(ta, a["controller.theta_hat"], truth_a, 0.0, TR_T_DROP)
    f["to_settle"] = settle_time(ta, a["controller.thrust_loss_est"] - a["plant.thrust_loss"],
                                 0.01, f["t_liftoff"], TR_T_DROP)
    # Sudden drop.
    loss_b = loss_after_drop(b["plant.thrust_loss"], DROP)
    truth_b = hover_lost_thrust(loss_b)
    f["drop_peak_ref"] = float(np.max(b["plant.pos.z"] - b["controller.ref.pos.z"]))
    f["drop_peak_sp"] = float(np.max(b["plant.pos.z"] - b["controller.sp.pos.z"]))
    f["drop_overshoot"] = overshoot(tb, b["controller.theta_hat"], truth_b, TR_T_DROP, TR_T_END)
    f["drop_settle"] = settle_time(tb, b["controller.thrust_loss_est"] - loss_b, 0.01,
                                   TR_T_DROP)
    f["drop_step_n"] = float(truth_b[-1] - b["controller.theta_hat"][0])
    f["drop_theta_after"] = float(truth_b[-1])
    # Time for the altitude to come back within 1 cm of the reference.
    f["drop_recover"] = settle_time(tb, b["plant.pos.z"] - b["controller.ref.pos.z"], 0.01,
                                    TR_T_DROP)
    return f


@pytest.fixture(scope="module")
def transients():
    cache = {}

    def get(code: int) -> Transient:
        if code not in cache:
            with CoSimulation(
                    {"controller": fmu_path("QuadController"), "plant": fmu_path("QuadPlant")},
                    parameters={"controller": {**HOVER, "controller": code,
                                               "mission_enabled": False},
                                "plant": {"battery.soe_init": TR_SOE}},
                    order=ORDER) as sim:
                a = sim.run(TR_T_DROP, H, TR_REC, every=TR_EVERY)
                apply_drop(sim, DROP)
                b = sim.run(TR_T_END, H, TR_REC, every=TR_EVERY)
            tr = Transient(code, a, b)
            tr.fig = _transient_figures(tr)
            cache[code] = tr
        return cache[code]

    return get


def test_hover_reference_holds_the_point(transients):
    """The hover reference (:data:`HOVER`) is the point above the pad at z_traj for the
    whole flight: horizontally within 1.5 mm of the pad, exactly at z_traj."""
    tr = transients(4)
    for r in (tr.a, tr.b):
        s = slice(1, None) if r is tr.a else slice(None)
        assert np.all(np.hypot(r["controller.ref.pos.x"][s] - CTRL["pad.x"],
                               r["controller.ref.pos.y"][s] - CTRL["pad.y"]) < 1.5e-3)
        assert np.all(r["controller.ref.pos.z"][s] == Z_TRAJ)


def test_pmrac_estimate_converges_after_take_off_as_predicted(transients):
    """PMRAC in hover, ~10% loss present at take-off, estimate starting at 0: it is within
    0.01 of the true loss after t_conv (measured from lift-off) and stays there until the
    drop. t_conv agrees within 25% with the estimation loop's linear model
    (:func:`pmrac_settle_prediction`, a step of the hover lost thrust); the model ignores that
    during the climb the lost thrust (1 - lambda) T_c follows the commanded thrust, and the
    sampled implementation."""
    tr = transients(4)
    f = tr.fig
    loss0 = tr.a["plant.thrust_loss"][0]
    theta = hover_lost_thrust(loss0)
    pred = pmrac_settle_prediction(theta, band_in_newtons(0.01, theta))
    print(f"\nPMRAC take-off: t_conv = {f['to_settle']:.2f} s after lift-off "
          f"(linear model {pred:.2f} s)")
    assert f["to_settle"] == pytest.approx(pred, rel=0.25)


def test_pmrac_estimate_after_sudden_drop_converges_as_predicted(transients):
    """PMRAC in hover, sudden 10% effectiveness drop at 30 s (applied as the equivalent
    force, see the module docs): |thrust_loss_est - true loss| < 0.01 from t_conv after the
    drop to the end (25 s later). t_conv is asserted within 25% of the linear model of the
    estimation loop for the step of lost thrust (the model is exact for a step of a constant
    lost thrust; the residual is the sampled implementation and the lost thrust
    (1 - lambda) T_c growing with T_c during the transient, ~12% of the step)."""
    f = transients(4).fig
    pred = pmrac_settle_prediction(f["drop_step_n"],
                                   band_in_newtons(0.01, f["drop_theta_after"]))
    print(f"\nPMRAC drop: t_conv = {f['drop_settle']:.2f} s (linear model {pred:.2f} s)")
    assert f["drop_settle"] == pytest.approx(pred, rel=0.25)


def test_every_adaptive_law_limits_the_altitude_loss_of_a_sudden_drop(transients):
    """After the sudden 10% drop the PD and the PID lose altitude (the guidance brings the
    vehicle back in a few seconds, the PD at a larger setpoint offset); each adaptive law
    loses less than either and is back within 1 cm of z_traj sooner. The PD's new
    setpoint sag matches m g (1/lambda' - 1)/kp.z with lambda' = (1 - e) lambda."""
    figs = {c: transients(c).fig for c in NAMES}
    for c in ADAPTIVE:
        assert figs[c]["drop_peak_ref"] < min(figs[0]["drop_peak_ref"], figs[1]["drop_peak_ref"])
        assert figs[c]["drop_recover"] < min(figs[0]["drop_recover"], figs[1]["drop_recover"])
    b = transients(0).b
    tail = b["time"] >= TR_T_END - 5.0
    lam = 1.0 - loss_after_drop(b["plant.thrust_loss"][tail], DROP)
    sag = (b["plant.pos.z"] - b["controller.sp.pos.z"])[tail]
    assert np.allclose(sag, MG * (1 / lam - 1) / CTRL["kp.z"], rtol=0.02)


def test_transient_table_pmrac_against_mrac_and_cmrac(transients):
    """Transient figures per law. Asserted, because it is what the loop does: tuned to the
    same dominant estimation time constant (docs/controllers.md), no law overshoots with
    theta_hat (< 1% of the step), after the take-off and after the drop. (With one gain of
    200 for all, MRAC's estimation loop was faster and less damped than PMRAC's and
    overshot by 19%: that was the tuning, not the law.) The peak errors are reported, not
    asserted here; tests/python/test_controller_comparison.py compares them."""
    figs = {c: transients(c).fig for c in NAMES}
    print("\n\nTransients (hover, battery.soe_init = 0.9; take-off with ~10% loss present; "
          f"drop of {DROP:.0%} effectiveness at {TR_T_DROP:.0f} s via {DROP_VIA})")
    print(f"{'ctrl':6s} | {'take-off: peak|z-z_sp|':>22s} {'theta OS':>9s} {'t_conv':>7s} | "
          f"{'drop: peak z-z_ref':>18s} {'peak z-z_sp':>11s} {'theta OS':>9s} {'t_conv':>7s} "
          f"{'back <1cm':>9s}")
    for c, f in figs.items():
        os_to = f"{f['to_overshoot'] * 100:8.1f}%" if c in ADAPTIVE else f"{'-':>9s}"
        os_dr = f"{f['drop_overshoot'] * 100:8.1f}%" if c in ADAPTIVE else f"{'-':>9s}"
        print(f"{NAMES[c]:6s} | {f['to_peak_sp'] * 1e3:19.1f} mm {os_to} "
              f"{fmt(f['to_settle']):>5s} s | "
              f"{f['drop_peak_ref'] * 1e3:15.1f} mm {f['drop_peak_sp'] * 1e3:8.1f} mm {os_dr} "
              f"{fmt(f['drop_settle']):>5s} s {fmt(f['drop_recover']):>7s} s")
    for key in ("to_overshoot", "drop_overshoot"):
        for c in ADAPTIVE:
            assert figs[c][key] < 0.01, (NAMES[c], key)
    for c in ADAPTIVE:
        assert math.isfinite(figs[c]["to_settle"]) and math.isfinite(figs[c]["drop_settle"])
        assert not np.any(transients(c).b["plant.crashed"])


# --------------------------------------------------------------------------------------
# Estimation on the circle and robustness to the communication step and the coupling
# --------------------------------------------------------------------------------------

GRID_H = (0.001, 0.002, 0.005, 0.010)
GRID_SCHEMES = ("gauss-seidel", "jacobi")
GRID_T_END = 45.0
GRID_SETTLE = 10.0   # s after entering tracking before the window opens
GRID_SOE = 0.9       # ~10% loss for the estimate to find
GRID_REC = ["plant.thrust_loss", "plant.crashed", "controller.thrust_loss_est",
            "controller.mode", "controller.tracking_error"]
#: Tracking figures (the mission's): tracking is entered within R_m and abandoned beyond R_t.
R_M, R_T = CTRL["R_m"], CTRL["R_t"]


@pytest.fixture(scope="module")
def grid():
    cache = {}

    def get(h: float, scheme: str) -> dict:
        key = (h, scheme)
        if key not in cache:
            r = run({"controller": fmu_path("QuadController"), "plant": fmu_path("QuadPlant")},
                    GRID_T_END, h, GRID_REC, order=ORDER, scheme=scheme,
                    every=max(1, round(0.01 / h)),
                    parameters={"controller": {"controller": 4, "trajectory": 0,
                                               "mission_enabled": False},
                                "plant": {"battery.soe_init": GRID_SOE}})
            t = r["time"]
            t_track = first_time(t, r["controller.mode"] == 1)
            w = t >= t_track + GRID_SETTLE
            te = r["controller.tracking_error"]
            est_err = r["controller.thrust_loss_est"] - r["plant.thrust_loss"]
            cache[key] = dict(
                r=r, t_track=t_track, window=w,
                te_rms=float(np.sqrt(np.mean(te[w] ** 2))), te_max=float(te[w].max()),
                te_max_tracking=float(te[t >= t_track].max()),
                est_err=float(np.abs(est_err[w]).max()),
                t_conv=settle_time(t, est_err, 0.01, 0.0),
            )
        return cache[key]

    return get


def test_pmrac_estimate_on_the_circle(grid):
    """PMRAC on the 0.5 m/s circle (defaults, h = 2 ms, Gauss-Seidel), ~10% loss present
    at take-off: |thrust_loss_est - thrust_loss| < 0.01 on the circle, from the tracking
    entry (plus the settling allowance of the grid) to the end of 2 laps. Before, the
    approach to the circle tilts the vehicle hard (the velocity setpoint steps to v_M) and
    the attitude lag shows up as a brief excursion of the estimate, reported, not asserted
    (the convergence after take-off is asserted in hover against the linear model)."""
    cell = grid(0.002, "gauss-seidel")
    r = cell["r"]
    t = r["time"]
    err = np.abs(r["controller.thrust_loss_est"] - r["plant.thrust_loss"])
    approach = (t > 2.0) & (t < cell["t_track"])
    print(f"\nPMRAC circle: max error on the circle {cell['est_err']:.5f}, during the "
          f"approach {err[approach].max():.4f}, settled to 0.01 from t = {cell['t_conv']:.2f} s")
    assert cell["est_err"] < 0.01
    on_circle = t >= cell["t_track"]
    assert err[on_circle].max() < 0.01


@pytest.mark.parametrize("scheme", GRID_SCHEMES)
@pytest.mark.parametrize("h", GRID_H, ids=[f"{h * 1e3:g}ms" for h in GRID_H])
def test_loop_is_robust_to_step_and_coupling(grid, h, scheme):
    """PMRAC on the circle at communication step h with the given coupling (docs/equations.md: stable
    and within the tracking figures for 1 ms <= h <= 10 ms, Gauss-Seidel and Jacobi):
    tracking is entered and never left (the error stays below R_t), the tracking error
    10 s after entry has an RMS below R_m / 10 and agrees with the 1 ms Gauss-Seidel loop
    within 20% (the module docs: w_n h < 0.04, the sampled loop is the continuous one), and
    the estimate is within 0.01 of the true loss."""
    cell = grid(h, scheme)
    r, t = cell["r"], cell["r"]["time"]
    assert cell["t_track"] < 20.0
    assert np.all(r["controller.mode"][t >= cell["t_track"]] == 1)
    assert cell["te_max_tracking"] < R_T
    assert not np.any(r["plant.crashed"])
    assert cell["te_rms"] < R_M / 10
    ref = grid(0.001, "gauss-seidel")
    assert cell["te_rms"] == pytest.approx(ref["te_rms"], rel=0.2)
    assert cell["est_err"] < 0.01


def test_robustness_table(grid):
    print("\n\nPMRAC on the circle (v_traj 0.5 m/s, soe_init 0.9), window: tracking + "
          f"{GRID_SETTLE:.0f} s .. {GRID_T_END:.0f} s")
    print(f"{'scheme':12s} {'h':>5s} {'t_track':>8s} {'RMS track err':>14s} "
          f"{'max (window)':>13s} {'max (tracking)':>15s} {'max|est-loss|':>14s} "
          f"{'t_conv':>7s}")
    for scheme in GRID_SCHEMES:
        for h in GRID_H:
            c = grid(h, scheme)
            print(f"{scheme:12s} {h * 1e3:3.0f}ms {c['t_track']:7.2f}s "
                  f"{c['te_rms'] * 1e3:11.3f} mm "
                  f"{c['te_max'] * 1e3:10.3f} mm {c['te_max_tracking'] * 1e3:12.1f} mm "
                  f"{c['est_err']:14.5f} {fmt(c['t_conv']):>5s} s")
    # The mission sees the same flight at every step and coupling: tracking is entered at the
    # same time to within 5 samples of the coarsest step (the guard is sampled at h).
    t_ref = grid(0.001, "gauss-seidel")["t_track"]
    for scheme in GRID_SCHEMES:
        for h in GRID_H:
            assert abs(grid(h, scheme)["t_track"] - t_ref) <= 5 * max(GRID_H)
