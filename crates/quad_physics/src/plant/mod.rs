//! QuadPlant physics: the quadrotor of the paper's eq. (1), its propulsion power
//! (docs/equations.md, "Power"; the paper's ref. \[7\]), the Rint battery of eqs. (2)-(8)
//! (or, with `battery.model = 1`, the Thevenin battery of [`crate::battery::thevenin`], behind
//! the same interface [`crate::battery::model::BatteryModel`], see [`battery`]), the battery-to-thrust coupling
//! of section 2.3 / eq. (9), ground contact and the charging pad, integrated by fixed-step
//! RK4. Plain safe Rust, no FMI here: the FMU model `quad_models::fmu::quad_plant` drives
//! [`Plant`].
//!
//! This page states every equation, rule and default, so that an independent
//! re-implementation (e.g. in Python) can be written from it alone. Units SI; frames: NED
//! inertial (z down, ground at z = 0, altitude h = -z), FRD body; `e3 = (0, 0, 1)`.
//!
//! # Errata of the paper applied (docs/equations.md, "Corrections to the paper")
//! 1. Eq. (1) in NED: `m dv/dt = m g e3 - T R e3 + f_e`.
//! 2. Eq. (4): `dSOE/dt = -(P + I_L^2 R0) / E_crit` (discharge lowers the SOE).
//! 3. Eq. (7): `U_oc = v_L + k_soe SOE + lambda_b exp(-gamma SOE)`, `lambda_b <= 0`.
//! 4. Eq. (8): no real root when `U_oc^2 < 4 R0 P`: the battery delivers `U_oc^2 / (4 R0)`.
//! 5. Eq. (9): thrust loss `1 - lambda = K_U (1 - U_L / U_L_full)`, clamped to [0, 1).
//!
//! # State
//! `p` (3), `v` (3), attitude quaternion `q = (w, x, y, z)` body to NED (Hamilton), body
//! rates `omega` (3), the internal battery's state (Rint: SOE, SOC, R0 and its noise
//! generator; Thevenin: SOC and the RC voltage U_1), `on_ground`, `crashed`,
//! a "depleted in flight" flag, the charger (timer, `charge_complete`, `charge_count`), event
//! edge flags, the simulated time and the algebraic outputs (evaluated at the state at the
//! end of the last step with that step's inputs; at initialization, at the initial state
//! with the inputs set before it, [`Plant::evaluate`]). Initial state:
//! `p = init.pos` (on the ground iff `init.pos.z = 0`; `init.pos.z > 0` is refused),
//! `v = 0`, `q = (1, 0, 0, 0)`, `omega = 0`, `SOE = SOC = battery.soe_init`,
//! `R0 = battery.r0_init`, generator seeded with `battery.seed`.
//!
//! # Algebraic part (evaluated at every RK4 stage)
//! Inputs held over the communication step: `T_c` (`thrust_cmd`), `omega_cmd`, `armed`,
//! `f_e` (`wind_force`), `ext_battery.voltage`, `ext_battery.soe`.
//!
//! 1. Requested thrust `T_req = clamp(T_c, 0, thrust_max)` if armed and not crashed, else 0.
//! 2. Geometry: `b3 = R e3 = (2(xz + wy), 2(yz - wx), w^2 - x^2 - y^2 + z^2) / |q|^2`,
//!    thrust axis `n = -b3`, `rho = rho_ISA(-z)` ([`atmosphere`]:
//!    `1.225 (1 - 0.0065 h / 288.15)^4.255876`, h clamped to [0, 11000] m).
//! 3. Power demand for a delivered thrust T ([`power`]): `P(T) = avionics` if `T <= 0`, else
//!    `A = rotor.count pi rotor.radius^2`, `v_h = sqrt(T / (2 rho A))`, `V_perp = v . n`,
//!    `V_par = |v - V_perp n|`; induced velocity `v_i` from
//!    `v_i = v_h^2 / sqrt(V_par^2 + (V_perp + v_i)^2)`, solved by Newton on the axial flow
//!    `u = v_i + V_perp`: `G(u) = (u - V_perp)^2 (V_par^2 + u^2) - v_h^4` (the equation
//!    squared), from the root `u_s` of the previous evaluation (the previous RK4 stage; the
//!    last stage of the previous internal step for the first stage and the outputs; kept
//!    in the state) if `max(0, V_perp) < u_s`, else from
//!    `u_ax = V_perp / 2 + sqrt(V_perp^2 / 4 + v_h^2)` (the root in axial flight, an upper
//!    bound); `u -= G/G'` with `G' = 2 (u - V_perp) (V_par^2 + u^2 + u (u - V_perp))`,
//!    safeguarded by the bracket of the points evaluated; stop when
//!    `|du| <= 1e-12 (1 + |u|)` or the error bound `4 K du^2 <= 1e-14 (1 + |u|)`,
//!    `K = G''/(2 G')`, or after 60 iterations ([`power`] has the details); then
//!    `v_i = max(u, max(0, V_perp)) - V_perp` (>= 0); if `V_perp < 0` and
//!    `-V_perp V_par >= v_h^2`, `v_i = -V_perp` (u = 0, no normal-state root).
//!    `P_i = max(0, T (v_i + V_perp) / power.figure_of_merit)`,
//!    `P_0 = power.profile_fraction T v_h (1 + 4.65 (V_par / rotor.tip_speed)^2)`,
//!    `P_par = 0.5 rho power.drag_area |v|^3`,
//!    `P = max((P_i + P_0 + P_par) / power.efficiency + power.avionics, power.avionics)`.
//! 4. Internal battery ([`crate::battery::rint`]) at stage values SOE and the current R0:
//!    `U_oc(SOE)` of eq. (7) (SOE clamped to [0, 1]); operating point for demand P:
//!    if `SOE <= 0` and `P > 0`: `I = 0, U_L = 0, P_del = 0, limited`; else if
//!    `U_oc^2 - 4 R0 P < 0`: `I = U_oc / (2 R0), U_L = U_oc / 2, P_del = U_oc^2 / (4 R0),
//!    limited`; else `I = 2P / (U_oc + sqrt(U_oc^2 - 4 R0 P))`, `U_L = U_oc - I R0`,
//!    `P_del = P`.
//! 5. Coupling lambda_c = (1 - loss) (1 - thrust.extra_loss)
//!    ([`crate::battery::thrust_loss`]; `thrust.extra_loss`, default 0, is a tunable extra
//!    loss: a damaged propeller or a test of a sudden drop), loss clamped to
//!    [0, 0.999]:
//!    - `thrust_model = 0` (soe_spline): `loss = s(clamp(SOE, 0, 1))`, `s` the least-squares
//!      cubic spline (clamped B-spline basis, boundary knots at the table range 0 and 1,
//!      interior knots 0.1 and 0.9, unweighted least squares) of `thrust.loss_table`.
//!      Default table (exactly the reference curve, so the fit reproduces it):
//!      `loss = 0.20 + 0.125 tau + 587.5 tau^3` for SOE < 0.1 (`tau = 0.1 - SOE`),
//!      `0.10 + 0.125 (0.9 - SOE)` on [0.1, 0.9], `0.10 - 0.125 t - 87.5 t^3` for
//!      SOE > 0.9 (`t = SOE - 0.9`), sampled at SOE = 0, 0.025, 0.05, 0.075, 0.1, 0.2, ...,
//!      0.8, 0.9, 0.925, 0.95, 0.975, 1 (loss 0.8 at SOE 0, 0.2 at 0.1, 0.1 at 0.9, 0 at 1).
//!      Loss depends on SOE only: `lambda_c = (1 - s(SOE)) (1 - extra_loss)`, `P = P(lambda_c T_req)`.
//!    - `thrust_model = 1` (voltage): `loss = thrust.K_U (1 - U_L / U_L_full)`, with
//!      `U_L_full = thrust.u_full` if > 0, else the loaded voltage of a full internal battery
//!      (SOE 1, R0 = r0_init) at the hover power `P(m g)` at h = 0 in still air
//!      (16.508 V at the defaults). The loop lambda -> P -> U_L -> lambda is solved by
//!      fixed-point iteration from lambda = 1: `lambda <- 1 - loss(U_L(P(lambda T_req)))`,
//!      at most 8 times, stopping when the change is <= 1e-12; then `P = P(lambda T_req)`
//!      and the operating point at that P. (With `T_req = 0`: `P = avionics`, one pass.)
//! 6. Brownout / cut-off factor: `beta = 1` if not limited; if limited,
//!    `beta = min(1, ((P_del - av) / (P - av))^(2/3))` when `P > av` and `P_del > av`
//!    (`av = power.avionics`; in hover P - av grows like T^1.5), else 0.
//!    Effective `lambda = lambda_c beta`; delivered thrust `T = lambda T_req`. The outputs
//!    `thrust_effectiveness = lambda`, `thrust_loss = 1 - lambda` (so
//!    `thrust = thrust_effectiveness clamp(thrust_cmd, 0, thrust_max)` always), `power = P`
//!    (the demand), `battery.voltage = U_L`, `battery.current = I`, `battery.ocv = U_oc`.
//! 7. External battery (`battery_source = 1`): the internal battery is frozen and bypassed;
//!    `U = ext_battery.voltage`, `SOE_e = clamp(ext_battery.soe, 0, 1)`;
//!    `lambda_c = (1 - loss(SOE_e, max(U, 0))) (1 - extra_loss)`, `P = P(lambda_c T_req)`; if `U <= 0` ("no
//!    measurement yet"): `lambda = 0` (no thrust), `I = 0`, else `lambda = lambda_c`,
//!    `I = P / U`. Outputs mirror the inputs: `battery.voltage = battery.ocv = max(U, 0)`,
//!    `battery.soe = battery.soc = SOE_e`, `battery.r0 = 0` (unknown). `power = P` is what
//!    the external battery must deliver. U_L_full for the voltage law: set `thrust.u_full`.
//!
//! # Derivatives
//! When held on the ground (below) the kinematic derivatives are zero. Otherwise
//! `dp/dt = v`, `dv/dt = g e3 - (T/m) b3 + f_e / m`, `dq/dt = 0.5 q (x) (0, omega)`
//! (`dq_w = -(q_x w_x + q_y w_y + q_z w_z)/2`, `dq_x = (q_w w_x + q_y w_z - q_z w_y)/2`,
//! `dq_y = (q_w w_y + q_z w_x - q_x w_z)/2`, `dq_z = (q_w w_z + q_x w_y - q_y w_x)/2`),
//! `d omega/dt = (omega_cmd - omega) / rate_time_constant` if `rate_time_constant > 0`,
//! else 0 (omega is set to omega_cmd at the start of each internal step).
//! Internal battery: `dSOE/dt = -df (P_del + I^2 R0) / (3600 battery.energy)`,
//! `dSOC/dt = -df I / (3600 battery.capacity)`, `df = battery.discharge_factor` (Thevenin:
//! `dSOC/dt` the same, `dU_1/dt = I / C1 - U_1 / (R1 C1)`, its operating point with
//! `OCV(SOC) - U_1` for `U_oc`; [`crate::battery::thevenin`]).
//!
//! # Integration
//! A communication step h (finite, > 0) is split into
//! `n = max(1, ceil(h / step_max - 1e-9))` equal internal steps `hs = h / n`; `n > 1e7` is
//! refused (error naming the limit), as are non-finite inputs; the state is then unchanged.
//! Each internal step, in this order:
//! 1. held = on_ground. If held: omega = 0; else if rate_time_constant = 0:
//!    omega = omega_cmd.
//! 2. Algebraic part at the start state. If on the ground and not crashed and
//!    `g - (T/m) b3_z + f_e,z / m < 0`: lift-off (on_ground = false, held = false,
//!    `charge_complete` cleared if armed, event), omega = omega_cmd when there is no lag.
//! 3. Classic RK4 ([`quad_core::math::rk4::rk4_step`]) on the 15-vector (p, v, q, omega and
//!    the battery's two states, Rint SOE and SOC, Thevenin SOC and U_1) with R0 and the
//!    inputs held: `k1 = f(x0)`, `k2 = f(x0 + hs/2 k1)`, `k3 = f(x0 + hs/2 k2)`,
//!    `k4 = f(x0 + hs k3)`, `x = x0 + hs/6 (k1 + 2 k2 + 2 k3 + k4)`. Every evaluation takes
//!    the density and `exp(-gamma SOE)` from series expansions about a reference altitude
//!    and SOE (the formulas to rounding: [`atmosphere::DensityNear`],
//!    [`crate::battery::rint::OcvNear`]). The references are part of the state; they move
//!    to x0 at the start of an internal step when x0 is farther from them than half the
//!    expansions' range (0.17-0.22 m of altitude, `5e-4 / gamma` of SOE), and never
//!    elsewhere (not at the outputs, not at a communication point).
//! 4. q normalised (sign chosen so that w >= 0). SOE, SOC clamped to [0, 1]. R0 by
//!    Euler-Maruyama of eq. (5): `R0 <- max(R0 + r0_drift hs + r0_sigma sqrt(hs) N,
//!    r0_init)`, N one standard normal of the generator ([`quad_core::math::rng`]:
//!    xoshiro256** seeded by SplitMix64, Marsaglia's polar method), no draw if
//!    `r0_sigma = 0`. (Thevenin: SOC clamped to [0, 1]. External mode: none of this.)
//! 5. Touchdown if airborne and z > 0: speed = |v|, z = 0, v = 0, omega = 0, attitude
//!    levelled keeping the yaw, on_ground. Crash (`crashed`, stays down for good, no more
//!    thrust) if speed > `max_touchdown_speed` or the battery was depleted in flight,
//!    else a landing.
//! 6. Depletion (internal SOE <= 0): event once; if airborne, "depleted in flight" is set.
//! 7. Charger ([`charger`]): if disarmed, on the ground, not crashed and within `pad.radius`
//!    of (`pad.x`, `pad.y`) and not `charge_complete`: timer += hs, else timer = 0; when the
//!    timer reaches `charge_time` (within 1e-9 s): SOE = SOC = 1, R0 = r0_init (Thevenin:
//!    SOC = 1, U_1 = 0),
//!    `charge_complete` = true (until the next take-off), `charge_count` += 1.
//!
//! With this rule every communication step that is a multiple of step_max runs exactly the
//! same internal steps (results identical bit for bit); other sizes agree to RK4 accuracy
//! (the test finds 3e-8 m to 1e-7 m after 60 s of manoeuvring).
//!
//! # Events ([`PlantEvent`]), each on its rising edge only
//! ThrustSaturated (armed and T_c outside [0, thrust_max], per communication step), Brownout
//! (limited with SOE > 0), Depleted, NoExternalVoltage, Liftoff, Touchdown, Crash,
//! ChargeComplete.
//!
//! # Defaults (see each field for the reasoning)
//! Vehicle: `mass` 0.8 kg, `g` 9.81, `thrust_max` 16 N (~2 m g), `rate_time_constant` 0,
//! `step_max` 1e-3 s, `init.pos` (0, 0, 0). Power: `rotor.count` 4, `rotor.radius`
//! 0.0635 m (5-inch), `rotor.tip_speed` 120 m/s, `power.figure_of_merit` 0.68,
//! `power.efficiency` 0.85, `power.profile_fraction` 0.10, `power.drag_area` 0.01 m^2,
//! `power.avionics` 5 W: hover power 120.30 W (hover thrust 7.848 N). Battery (4S 1500 mAh
//! LiPo): `battery.capacity` 1.5 Ah, `battery.energy` 22.2 Wh, `battery.v_L` 14.4 V,
//! `battery.k_soe` 2.4 V, `battery.lambda_b` -2.4 V, `battery.gamma` 10 (U_oc 16.8 V full,
//! 12.0 V empty), `battery.r0_init` 0.04 Ohm, `battery.r0_drift` 1e-5 Ohm/s,
//! `battery.r0_sigma` 1e-4 Ohm/sqrt(s), `battery.seed` 1, `battery.soe_init` 1,
//! `battery.discharge_factor` 1. Coupling: `thrust_model` 0, `thrust.K_U` 1,
//! `thrust.u_full` 0 (auto). Pad: `pad.x` = `pad.y` = 0, `pad.radius` 0.3 m,
//! `charge_time` 10 s, `max_touchdown_speed` 1.5 m/s. Measured hover endurance at 1.5 m
//! (test `hover_discharge_energy_bookkeeping_and_endurance`): thrust loss 20% after 584 s,
//! 30% after 619 s (10.3 min, SOE 0.046).

pub mod atmosphere;
pub mod battery;
pub mod charger;
pub mod ground;
pub mod params;
pub mod power;
pub mod quad;
pub mod rigid_body;

pub use battery::PlantBattery;
pub use ground::CrashCause;
pub use params::{BatteryModelKind, BatterySource, PlantParams, ThrustModelKind};
pub use power::PowerParams;
pub use quad::{Algebraic, Plant, PlantError, PlantEvent, PlantInputs, PlantOutputs};

#[cfg(test)]
mod tests;
#[cfg(test)]
mod thevenin_tests;
