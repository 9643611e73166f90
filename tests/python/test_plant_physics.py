"""Independent check of the QuadPlant physics against `reference_plant.py`.

The reference is a numpy/scipy re-implementation written from docs/equations.md and the module docs of
`crates/quad_physics/src/plant/mod.rs` (not from the Rust code), integrated by scipy's DOP853 at rtol 1e-10.
Everything runs airborne (init.pos.z = -2), with omega = omega_cmd (rate_time_constant 0)
and, where the reference is involved, a deterministic R0 (r0_sigma = r0_drift = 0).
"""

from __future__ import annotations

import math
import zipfile

import numpy as np
import pytest

from conftest import Instance, fmu_path
import reference_plant as rp

H = 0.002            # communication step of the reference comparison, s
PIECE = 0.1          # inputs are piecewise constant over 100 ms (a multiple of 20 ms)
T_END = 60.0
N_PIECES = round(T_END / PIECE)
START = {"init.pos.z": -2.0}
DETERMINISTIC_R0 = {"battery.r0_sigma": 0.0, "battery.r0_drift": 0.0}

OUT = ["pos.x", "pos.y", "pos.z", "vel.x", "vel.y", "vel.z", "att.w", "att.x", "att.y",
       "att.z", "battery.soe", "battery.soc", "omega.x", "omega.y", "omega.z", "thrust",
       "thrust_effectiveness", "thrust_loss", "power", "battery.voltage", "battery.ocv",
       "battery.current", "battery.r0"]
IX = {n: i for i, n in enumerate(OUT)}
POS, VEL, ATT = slice(0, 3), slice(3, 6), slice(6, 10)
SOE, SOC = IX["battery.soe"], IX["battery.soc"]


def defaults(name: str = "QuadPlant") -> dict:
    """The parameter defaults of the packaged FMU's own modelDescription.xml."""
    with zipfile.ZipFile(fmu_path(name)) as z:
        return rp.fmu_defaults(z.read("modelDescription.xml").decode())


@pytest.fixture(scope="module")
def params() -> rp.PlantParams:
    return rp.PlantParams.from_fmu(defaults(), DETERMINISTIC_R0)


def rotation(q) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def command(p: rp.PlantParams, y, lam: float, p_ref, wind, d_thrust: float, d_rate,
            yaw_rate: float) -> rp.Inputs:
    """A sampled PD position law + tilt law (evaluated once per piece): keeps the open-loop
    plant airborne near p_ref, plus deterministic dither on thrust and rates."""
    m = p.mass
    a_d = -0.25 * (y[POS] - p_ref) - 1.0 * y[VEL]
    f = m * (a_d - np.array([0.0, 0.0, p.g])) - np.asarray(wind)
    thrust_cmd = float(np.linalg.norm(f) / lam * (1.0 + d_thrust))
    b3_d = -f / np.linalg.norm(f)
    r = rotation(y[ATT])
    e = r.T @ (b3_d - r[:, 2])
    omega = (float(-2.0 * e[1] + d_rate[0]), float(2.0 * e[0] + d_rate[1]),
             float(yaw_rate + d_rate[2]))
    return rp.Inputs(thrust_cmd=thrust_cmd, omega_cmd=omega, armed=True,
                     wind_force=tuple(float(w) for w in wind))


def manoeuvre_ref(t: float) -> np.ndarray:
    """A slow circle (radius 1.5 m, 30 s) with an altitude oscillation (0.5 m, 20 s)."""
    return np.array([1.5 * math.sin(2 * math.pi * t / 30), 1.5 * (1 - math.cos(2 * math.pi * t / 30)),
                     -2.0 - 0.5 * math.sin(2 * math.pi * t / 20)])


def manoeuvre_wind(t: float):
    return (0.15, -0.10, 0.05) if t < 30.0 else (-0.10, 0.20, -0.05)


SATURATED_PIECE = 200   # t = 20.0 .. 20.1 s: thrust_cmd = 17 N > thrust_max = 16 N


@pytest.fixture(scope="module")
def reference(params):
    """The input schedule (600 pieces of 100 ms, built by running the command law on the
    reference model itself) and the reference solution (dense output of every piece)."""
    rng = np.random.default_rng(20240611)
    d_thrust = rng.uniform(-0.03, 0.03, N_PIECES)
    d_rate = rng.uniform(-0.05, 0.05, (N_PIECES, 3))
    y = rp.initial_state(pos=(0.0, 0.0, -2.0))
    schedule, sols = [], []
    for k in range(N_PIECES):
        t0, t1 = k * PIECE, (k + 1) * PIECE
        u = command(params, y, 1.0 - rp.loss(params, y[10]), manoeuvre_ref(t0),
                    manoeuvre_wind(t0), d_thrust[k], d_rate[k], 0.05)
        if k == SATURATED_PIECE:
            u.thrust_cmd = 17.0
        sol = rp.integrate_piece(params, y, u, t0, t1, method="DOP853", rtol=1e-10, atol=1e-12)
        schedule.append(u)
        sols.append(sol)
        y = sol.y[:, -1]
    return schedule, sols


def reference_at(params, schedule, sols, times):
    """Reference state (12) and algebraic outputs at the sample times (end of a step)."""
    ys, alg = [], []
    for t in times:
        k = min(max(math.ceil(t / PIECE - 1e-9) - 1, 0), N_PIECES - 1)
        y = sols[k].sol(t)
        ys.append(y)
        alg.append(rp.algebraic(params, y, schedule[k]))
    return np.array(ys), alg


def run_fmu(inst: Instance, schedule, h: float, sample_dt: float):
    """Replays the schedule at communication step h; outputs every sample_dt (and at t=0)."""
    per_piece = round(PIECE / h)
    assert abs(per_piece * h - PIECE) < 1e-12
    every = round(sample_dt / h)
    vrs = [inst.vr(n) for n in OUT]
    vr_ground = [inst.vr("on_ground")]
    times, data, ground = [0.0], [inst.slave.getReal(vrs)], []
    i = 0
    for u in schedule:
        inst.set(u.fmu())
        for _ in range(per_piece):
            inst.slave.doStep(i * h, h)
            i += 1
            if i % every == 0:
                times.append(i * h)
                data.append(inst.slave.getReal(vrs))
                ground.append(inst.slave.getBoolean(vr_ground)[0])
    return np.array(times), np.array(data), np.array(ground)


def new_plant(instance, extra=None) -> Instance:
    inst = instance("QuadPlant")
    inst.init({**START, **DETERMINISTIC_R0, **(extra or {})})
    return inst


_RUNS: dict = {}


def fmu_run(instance, schedule, h, sample_dt):
    """FMU runs of the schedule, cached by (h, sample_dt) within the module."""
    key = (h, sample_dt)
    if key not in _RUNS:
        _RUNS[key] = run_fmu(new_plant(instance), schedule, h, sample_dt)
    return _RUNS[key]


# --------------------------------------------------------------------------- trajectory


def test_trajectory_matches_the_independent_reference(instance, params, reference):
    schedule, sols = reference
    t, d, ground = fmu_run(instance, schedule, H, 0.02)
    y, alg = reference_at(params, schedule, sols, t)

    # The scenario is what it claims: airborne throughout, manoeuvring, discharging.
    assert not ground.any() and d[:, IX["pos.z"]].max() < -0.5
    assert np.ptp(d[:, 0]) > 2.0 and np.ptp(d[:, 1]) > 2.0 and np.ptp(d[:, 2]) > 0.8
    tilt = np.degrees(np.arccos(np.clip([rotation(q)[2, 2] for q in d[:, ATT]], -1, 1)))
    assert tilt.max() > 2.0
    sat = (t > SATURATED_PIECE * PIECE + 1e-9) & (t < (SATURATED_PIECE + 1) * PIECE + 1e-9)
    assert sat.sum() == 5 and np.allclose(d[sat, IX["thrust"]],
                                          16.0 * d[sat, IX["thrust_effectiveness"]], rtol=1e-14)
    assert 0.90 < d[-1, SOE] < 0.92

    e_pos = np.abs(d[:, POS] - y[:, 0:3]).max()
    e_vel = np.abs(d[:, VEL] - y[:, 3:6]).max()
    q_ref = y[:, 6:10] / np.linalg.norm(y[:, 6:10], axis=1)[:, None]
    e_att = np.abs(d[:, ATT] - q_ref).max()
    e_soe = np.abs(d[:, SOE] - y[:, 10]).max()
    e_soc = np.abs(d[:, SOC] - y[:, 11]).max()
    e_u = max(abs(d[i, IX["battery.voltage"]] - a["voltage"]) for i, a in enumerate(alg) if i)
    e_p = max(abs(d[i, IX["power"]] - a["power"]) for i, a in enumerate(alg) if i)
    print(f"\nreference vs FMU (h = 2 ms, 60 s): pos {e_pos:.3g} m, vel {e_vel:.3g} m/s, "
          f"att {e_att:.3g}, SOE {e_soe:.3g}, SOC {e_soc:.3g}, U_L {e_u:.3g} V, P {e_p:.3g} W")
    assert e_pos < 1e-3                      # the requirement
    # Integration accuracy proper: the FMU's RK4 at 1 ms and DOP853 at rtol 1e-10 should both
    # be within ~1e-8 m of the exact solution over 60 s; 1e-6 m leaves a factor 100.
    assert e_pos < 1e-6 and e_vel < 1e-6
    # SOE: the reference's rtol 1e-10 on a quantity ~1 plus the FMU's RK4 error at 1 ms
    # (h^4 ~ 1e-12 relative per unit time) give ~1e-9; 1e-8 leaves a factor 10.
    assert e_soe < 1e-8 and e_soc < 1e-8
    # U_L: dU_oc/dSOE ~ 2.4 V times 1e-8, plus dU/dP = R0/U ~ 2.4e-3 V/W times the power
    # error (~10 W per m/s of velocity error): 1e-6 V.
    assert e_u < 1e-6


def test_power_and_battery_algebra_along_the_flight(instance, params, reference):
    """At every sample: the FMU's power, loss, U_oc, current and voltage equal the documented
    formulas evaluated at the FMU's own outputs (thrust, velocity, attitude, altitude, SOE,
    R0): a pure check of the algebraic part, independent of integration."""
    schedule, _ = reference
    t, d, _ = fmu_run(instance, schedule, H, 0.02)
    worst = dict(P=0.0, loss=0.0, ocv=0.0, I=0.0, U=0.0, T=0.0)
    for i in range(1, len(t)):
        r = d[i]
        k = min(math.ceil(t[i] / PIECE - 1e-9) - 1, N_PIECES - 1)
        n_axis = -rp.body_z_axis(r[ATT])
        p_ref = rp.power_demand(params, r[IX["thrust"]], r[VEL], n_axis, rp.rho_isa(-r[2]))
        worst["P"] = max(worst["P"], abs(r[IX["power"]] / p_ref - 1))
        worst["loss"] = max(worst["loss"], abs(r[IX["thrust_loss"]] - rp.loss(params, r[SOE])))
        worst["ocv"] = max(worst["ocv"], abs(r[IX["battery.ocv"]] / rp.ocv(params, r[SOE]) - 1))
        cur, u_l, _, limited = rp.operating_point(params, r[SOE], r[IX["power"]], r[IX["battery.r0"]])
        assert not limited
        worst["I"] = max(worst["I"], abs(r[IX["battery.current"]] / cur - 1))
        worst["U"] = max(worst["U"], abs(r[IX["battery.voltage"]] / u_l - 1))
        t_req = min(max(schedule[k].thrust_cmd, 0.0), params.thrust_max)
        worst["T"] = max(worst["T"], abs(r[IX["thrust"]] - r[IX["thrust_effectiveness"]] * t_req))
    print("\nalgebra at the FMU's outputs, worst relative/abs:",
          {k: f"{v:.2g}" for k, v in worst.items()})
    assert worst["P"] < 1e-9 and worst["ocv"] < 1e-12 and worst["I"] < 1e-9 and worst["U"] < 1e-12
    assert worst["loss"] < 1e-12 and worst["T"] < 1e-12


# --------------------------------------------------------------------------- hover power


def test_hover_power_at_the_defaults(instance):
    """Armed on the ground at thrust_cmd = m g (held down by 0.1 N of wind so it does not
    lift off): SOE stays at 1 (discharge_factor 1e-9, so lambda = 1 to 1e-14), h = 0, v = 0:
    `power` is the hover power P(m g) of the defaults."""
    d = defaults()
    p = rp.PlantParams.from_fmu(d, DETERMINISTIC_R0)
    p_hover = rp.hover_power(p)
    print(f"\nreference hover power at the defaults: {p_hover:.6f} W")
    assert abs(p_hover - 120.30) < 0.005          # the docs' 120.30 W
    assert 110.0 < p_hover < 130.0                # the defaults hover at about 120 W

    inst = instance("QuadPlant")
    mg = d["mass"] * d["g"]
    inst.init({"battery.discharge_factor": 1e-9})
    inst.set({"armed": True, "thrust_cmd": mg, "wind_force.z": 0.1})
    for i in range(5):
        inst.slave.doStep(i * H, H)
    assert inst.get("on_ground") and inst.get("vel.z") == 0.0 and inst.get("pos.z") == 0.0
    assert abs(inst.get("thrust") / mg - 1) < 1e-12
    p_fmu = inst.get("power")
    print(f"FMU power on the ground at thrust_cmd = m g: {p_fmu:.9f} W "
          f"(relative difference {p_fmu / p_hover - 1:.2g})")
    assert abs(p_fmu / p_hover - 1) < 1e-9


# --------------------------------------------------------------------------- step size


def test_communication_step_independence(instance, reference):
    """Same schedule (inputs change every 100 ms) at h = 1, 2, 4, 20 ms: with step_max = 1 ms
    all of these run the same 1 ms internal steps (h / n with n = h / step_max), which the
    docs promise to be identical bit for bit; we assert 1e-9 m, m/s and 1e-12 SOE (round-off
    level, far below the ~1e-7 m by which RK4 at different internal steps would differ) and
    report whether they are bit-identical. h = 2.5 ms runs three 0.833 ms steps per
    communication step instead: it agrees to RK4 accuracy (bound 1e-6 m, m/s, 1e-9 SOE;
    the docs quote 3e-8 to 1e-7 m for their own manoeuvre)."""
    schedule, _ = reference
    runs = {h: fmu_run(instance, schedule, h, PIECE) for h in (0.001, 0.004, 0.02, 0.0025)}
    t2, d2, _ = fmu_run(instance, schedule, H, 0.02)
    runs[H] = (t2[::5], d2[::5], None)
    t1, d1, _ = runs[0.001]
    for h, (t, d, _) in runs.items():
        assert np.allclose(t, t1, atol=1e-9, rtol=0) and len(t) == N_PIECES + 1
        e_pos = np.abs(d[:, POS] - d1[:, POS]).max()
        e_vel = np.abs(d[:, VEL] - d1[:, VEL]).max()
        e_soe = np.abs(d[:, SOE] - d1[:, SOE]).max()
        print(f"\nh = {h * 1e3:g} ms vs 1 ms: pos {e_pos:.3g} m, vel {e_vel:.3g} m/s, "
              f"SOE {e_soe:.3g}, bit-identical: {np.array_equal(d, d1)}")
        if h == 0.0025:
            assert e_pos < 1e-6 and e_vel < 1e-6 and e_soe < 1e-9
        else:
            assert e_pos < 1e-9 and e_vel < 1e-9 and e_soe < 1e-12


# --------------------------------------------------------------------------- eq. (8)


def test_eq8_identity_without_brownout(instance, reference):
    schedule, _ = reference
    t, d, _ = fmu_run(instance, schedule, H, 0.02)
    r = d[1:]
    u, i, p = r[:, IX["battery.voltage"]], r[:, IX["battery.current"]], r[:, IX["power"]]
    p_max = r[:, IX["battery.ocv"]] ** 2 / (4 * r[:, IX["battery.r0"]])
    assert (p < 0.5 * p_max).all()                   # far from brownout
    err = np.abs(u * i / p - 1).max()
    print(f"\nmax |U_L I_L / P - 1| over 60 s: {err:.2g}")
    assert err < 1e-9


def test_brownout_outputs_stay_finite_thrust_collapses_and_is_logged(instance, params):
    """battery.r0_init = 5 Ohm: P_max = U_oc^2 / (4 R0) = 14.1 W < the ~120 W hover demand."""
    inst = instance("QuadPlant")
    inst.slave.setDebugLogging(True, ["logStatusWarning", "logEvents"])
    r0 = 5.0
    inst.init({**START, **DETERMINISTIC_R0, "battery.r0_init": r0})
    mg = params.mass * params.g
    inst.set({"armed": True, "thrust_cmd": mg})
    vrs = [inst.vr(n) for n in OUT]
    rows = []
    for k in range(250):                        # 0.5 s: falls ~1 m, still airborne
        inst.slave.doStep(k * H, H)
        rows.append(inst.slave.getReal(vrs))
    d = np.array(rows)
    assert np.isfinite(d).all()
    assert not inst.get("on_ground") and not inst.get("crashed")
    thrust, lam = d[:, IX["thrust"]], d[:, IX["thrust_effectiveness"]]
    assert thrust.max() < 0.25 * mg and (d[:, IX["vel.z"]][1:] > d[:, IX["vel.z"]][:-1]).all()
    u_oc, u_l, cur = d[:, IX["battery.ocv"]], d[:, IX["battery.voltage"]], d[:, IX["battery.current"]]
    p_max = u_oc ** 2 / (4 * r0)
    assert (d[:, IX["power"]] > p_max).all()
    assert np.abs(u_l / (u_oc / 2) - 1).max() < 1e-12
    assert np.abs(u_l * cur / p_max - 1).max() < 1e-12
    # lambda = lambda_c beta with beta = ((P_del - av) / (P - av))^(2/3) (docs, step 6).
    av = params.avionics
    lam_c = np.array([1 - rp.loss(params, s) for s in d[:, SOE]])
    beta = np.minimum(1.0, ((p_max - av) / (d[:, IX["power"]] - av)) ** (2 / 3))
    err_lam = np.abs(lam / (lam_c * beta) - 1).max()
    print(f"\nbrownout: thrust {thrust.min():.3f}..{thrust.max():.3f} N (m g = {mg:.3f}), "
          f"lambda error vs docs {err_lam:.2g}")
    assert err_lam < 1e-9
    warnings = [m for s, c, m in inst.messages if s == 1 and "brownout" in m.lower()]
    assert len(warnings) == 1, inst.messages
    # The reference, with the same brownout rule, follows the fall and the discharge
    # (dSOE/dt = -(P_del + I^2 R0) / E_crit = -U_oc^2 / (2 R0 E_crit) here).
    p5 = rp.PlantParams.from_fmu(defaults(), {**DETERMINISTIC_R0, "battery.r0_init": r0})
    sol = rp.integrate_piece(p5, rp.initial_state(), rp.Inputs(thrust_cmd=mg), 0.0, 250 * H)
    e_z = abs(sol.y[2, -1] - d[-1, IX["pos.z"]])
    e_soe = abs(sol.y[10, -1] - d[-1, SOE])
    print(f"brownout fall vs reference after 0.5 s: z {e_z:.3g} m, SOE {e_soe:.3g}")
    assert e_z < 1e-6 and e_soe < 1e-8


# --------------------------------------------------------------------------- external battery

T_EXT = 120.0
BATTERY_PARAMS = ["battery.capacity", "battery.energy", "battery.v_L", "battery.k_soe",
                  "battery.lambda_b", "battery.gamma", "battery.r0_init", "battery.r0_drift",
                  "battery.r0_sigma", "battery.seed", "battery.soe_init",
                  "battery.discharge_factor", "step_max"]
BAT_OUT = ["voltage", "soe", "soc", "current", "ocv", "r0"]


def run_external_pair(instance, params):
    """Plant A (internal battery) and plant B (battery_source = 1) + RintBattery.fmu, stepped
    by hand at h = 2 ms for 120 s: A; B; battery `power` <- B `power`; battery; B
    `ext_battery.voltage/soe` <- battery `voltage/soe` (Gauss-Seidel, B before the battery).
    Same inputs for A and B (a hover law evaluated on A every 100 ms); default battery
    parameters on both sides, R0 noise included. Returns per-step outputs and T_req."""
    a = instance("QuadPlant", instance_name="A")
    b = instance("QuadPlant", instance_name="B")
    bat = instance("RintBattery")
    a.init(dict(START))
    b.init({**START, "battery_source": 1})
    bat.init({})
    vrs = [a.vr(n) for n in OUT]
    vr_b_power = [b.vr("power")]
    vr_b_ext = [b.vr("ext_battery.voltage"), b.vr("ext_battery.soe")]
    vr_bat = [bat.vr(n) for n in BAT_OUT]
    vr_bat_power = [bat.vr("power")]
    bat0 = bat.slave.getReal(vr_bat)
    b.slave.setReal(vr_b_ext, bat0[:2])

    rng = np.random.default_rng(7)
    n_pieces = round(T_EXT / PIECE)
    d_thrust = rng.uniform(-0.01, 0.01, n_pieces)
    d_rate = rng.uniform(-0.02, 0.02, (n_pieces, 3))
    wind = (0.05, -0.05, 0.0)
    per_piece = round(PIECE / H)
    rows_a, rows_b, rows_bat, t_req = [], [], [bat0], []
    i = 0
    for k in range(n_pieces):
        ya = np.array(a.slave.getReal(vrs[:12]))
        lam = a.get("thrust_effectiveness") if k else 1.0
        u = command(params, ya, lam, np.array([0.0, 0.0, -2.0]), wind, d_thrust[k],
                    d_rate[k], 0.0)
        a.set(u.fmu())
        b.set(u.fmu())
        tr = min(max(u.thrust_cmd, 0.0), params.thrust_max)
        for _ in range(per_piece):
            t = i * H
            a.slave.doStep(t, H)
            b.slave.doStep(t, H)
            bat.slave.setReal(vr_bat_power, b.slave.getReal(vr_b_power))
            bat.slave.doStep(t, H)
            vals = bat.slave.getReal(vr_bat)
            b.slave.setReal(vr_b_ext, vals[:2])
            i += 1
            rows_a.append(a.slave.getReal(vrs))
            rows_b.append(b.slave.getReal(vrs))
            rows_bat.append(vals)
            t_req.append(tr)
    return (np.array(rows_a), np.array(rows_b), np.array(rows_bat), np.array(t_req),
            per_piece)


def coupling_bounds(p: rp.PlantParams, A, pb, t_req, per_piece, soe_init=1.0):
    """Linear propagation of the two coupling-delay errors, step by step, from h and the
    rates of change seen in the internal-battery run A (and B's power, the battery's input):

    - B holds ext_battery.soe from the previous communication point, so over step j its SOE
      lags A's by at most |SOE_A(t_j+1) - SOE_A(t_j)| (+ the battery's own SOE offset
      delta), its lambda by |loss'(SOE)| times that: e_lam(j);
    - the battery holds B's power of the end of the step over the step: its SOE drifts from
      the exact integral by at most h |P_B(t_j+1) - P_B(t_j+)| (the within-step variation;
      the input jumps at piece starts are exact since B's power already reflects them),
      plus the SOE effect of B's power differing from A's: |grad_v P| |dv| + dP/dT T_req
      e_lam, times (1 + 2 R0 I / U_L) for the I^2 R0 loss, over E_crit.
    - |dv| grows by h (T_req / m) e_lam per step, |dp| by h |dv|.
    Returns bounds on |dv|, |dp|, |dSOE|, |dP| at the end of every step."""
    n = len(A)
    slope = p.spline.derivative()
    soe = np.r_[soe_init, A[:, SOE]]                      # SOE_A(t_0 = 0) = soe_init
    e_crit = 3600.0 * p.energy
    # Power sensitivities at A's state (every 10th step, held: they vary slowly).
    grad_v = np.zeros(n)
    d_dt = np.zeros(n)
    for j in range(0, n, 10):
        r = A[j]
        n_axis = -rp.body_z_axis(r[ATT])
        rho = rp.rho_isa(-r[2])
        base = rp.power_demand(p, r[IX["thrust"]], r[VEL], n_axis, rho)
        g = [(rp.power_demand(p, r[IX["thrust"]], r[VEL] + 1e-6 * np.eye(3)[c], n_axis, rho)
              - base) / 1e-6 for c in range(3)]
        grad_v[j:j + 10] = np.linalg.norm(g)
        d_dt[j:j + 10] = (rp.power_demand(p, r[IX["thrust"]] * (1 + 1e-7), r[VEL], n_axis, rho)
                          - base) / (r[IX["thrust"]] * 1e-7)
    loss_factor = 1 + 2 * A[:, IX["battery.r0"]] * A[:, IX["battery.current"]] \
        / A[:, IX["battery.voltage"]]
    bv, bp, bs, bP = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    v = x = delta = 0.0
    for j in range(n):
        stale = abs(soe[j + 1] - soe[j])
        lip = max(abs(slope(soe[j])), abs(slope(soe[j + 1])))
        e_lam = lip * (stale + delta)
        v += H * t_req[j] / p.mass * e_lam
        x += H * v
        if j % per_piece == 0:          # piece start: P_B(t_j) is before the input jump
            lead = abs(pb[j + 1] - pb[j]) if j + 1 < n else 0.0
        else:
            lead = abs(pb[j] - pb[j - 1])
        dpow = grad_v[j] * v + d_dt[j] * t_req[j] * e_lam
        delta += H * (lead + dpow) * loss_factor[j] / e_crit
        bv[j], bp[j], bs[j], bP[j] = v, x, delta, dpow
    return bv, bp, bs, bP


def test_external_rint_battery_matches_the_internal_battery(instance, params):
    d = defaults()
    bd = defaults("RintBattery")
    for n in BATTERY_PARAMS:
        assert bd[n] == d[n], n                       # same defaults on both sides
    A, B, BAT, t_req, per_piece = run_external_pair(instance, params)
    BAT_end = BAT[1:]                                  # battery outputs after each step
    assert np.isfinite(A).all() and np.isfinite(B).all() and np.isfinite(BAT).all()
    assert A[:, 2].max() < -1.0 and 0.75 < A[-1, SOE] < 0.85    # airborne, a long discharge

    # R0: same seed, two 1 ms substeps per 2 ms step on both sides, and the R0 update does
    # not depend on the state: the noise sequences, hence R0, must be identical.
    assert np.array_equal(A[:, IX["battery.r0"]], BAT_end[:, 5])
    assert A[-1, IX["battery.r0"]] > d["battery.r0_init"] + 1e-4   # drift and noise are there
    print(f"\nR0 identical in plant A and RintBattery over {len(A)} steps; "
          f"R0(120 s) = {A[-1, IX['battery.r0']]:.6f} Ohm")

    # B's electrical outputs mirror the external inputs it stepped with (docs, step 7):
    # the battery's outputs of the previous communication point.
    assert np.array_equal(B[:, IX["battery.voltage"]], BAT[:-1, 0])
    assert np.array_equal(B[:, IX["battery.ocv"]], BAT[:-1, 0])
    assert np.array_equal(B[:, SOE], BAT[:-1, 1]) and np.array_equal(B[:, SOC], BAT[:-1, 1])
    assert (B[:, IX["battery.r0"]] == 0).all()
    assert np.abs(B[:, IX["battery.current"]] * BAT[:-1, 0] / B[:, IX["power"]] - 1).max() < 1e-12

    bv, bp, bs, bP = coupling_bounds(params, A, B[:, IX["power"]], t_req, per_piece,
                                     d["battery.soe_init"])
    e_vel = np.linalg.norm(A[:, VEL] - B[:, VEL], axis=1)
    e_pos = np.linalg.norm(A[:, POS] - B[:, POS], axis=1)
    e_soe = np.abs(A[:, SOE] - BAT_end[:, 1])
    e_pow = np.abs(A[:, IX["power"]] - B[:, IX["power"]])
    # U_L = U_oc(SOE) - I R0: |dU| <= |dU_oc/dSOE| |dSOE| + R0 / sqrt(U_oc^2 - 4 R0 P) |dP|.
    r0, u_oc, pw = A[:, IX["battery.r0"]], A[:, IX["battery.ocv"]], A[:, IX["power"]]
    du_dsoe = params.k_soe - params.lambda_b * params.gamma * np.exp(-params.gamma * (A[:, SOE] - bs))
    bu = du_dsoe * bs + r0 / np.sqrt(u_oc ** 2 - 4 * r0 * (pw + bP)) * bP
    e_u = np.abs(A[:, IX["battery.voltage"]] - BAT_end[:, 0])
    print(f"\nexternal vs internal battery, 120 s at 2 ms (measured / bound at the worst ratio):"
          f"\n  |dv| {e_vel.max():.3g} m/s (bound at 120 s {bv[-1]:.3g}), "
          f"|dp| {e_pos.max():.3g} m ({bp[-1]:.3g}), SOE {e_soe.max():.3g} ({bs[-1]:.3g}), "
          f"P {e_pow.max():.3g} W ({bP.max():.3g}), U_L {e_u.max():.3g} V ({bu.max():.3g})"
          f"\n  worst ratios: v {(e_vel / bv).max():.2f}, p {(e_pos / bp).max():.2f}, "
          f"SOE {(e_soe / bs).max():.2f}, P {(e_pow / bP).max():.2f}, U {(e_u / bu).max():.2f}")
    # v, p, SOE stay near half their bounds (B's SOE lags by h/2 on average, the bound takes
    # a full step). P and U_L reach their bounds at the first step: there the difference is
    # exactly the one-step staleness of ext_battery.soe, which the bound is to first order
    # (the remaining margin, 4e-4 relative, is the slope taken at the worse end of the step).
    assert (e_vel <= bv).all() and (e_pos <= bp).all()
    assert (e_soe <= bs).all() and (e_pow <= bP).all() and (e_u <= bu).all()



def test_outputs_at_initialization_use_the_inputs_set_before_it(instance):
    """thrust = thrust_effectiveness * clamp(thrust_cmd) holds at t = 0 too: the outputs of
    fmi2ExitInitializationMode are evaluated with the inputs the master set before it."""
    p = instance("QuadPlant")
    p.slave.setupExperiment(startTime=0.0)
    p.slave.enterInitializationMode()
    p.set({"armed": True, "thrust_cmd": 7.848})
    p.slave.exitInitializationMode()
    lam = p.get("thrust_effectiveness")
    assert 0.99 < lam <= 1.0
    assert p.get("thrust") == pytest.approx(lam * 7.848, rel=1e-15)
    assert p.get("power") > 100.0  # hover power, not the 5 W of the avionics alone
