//! Position loop, eqs. (10)-(35) in NED: baseline PD (17), PID, MRAC (23)-(28),
//! CMRAC (29)-(30), PMRAC (31)-(35). The derivation of the signs is in the parent module
//! docs ([`crate::control`]).
//!
//! # Control law (one call of [`PositionController::update`])
//!
//! ```text
//! e_p = p - p_d,  e_v = v - v_d
//! u_bl = -K_p e_p - K_v e_v  [- K_i int(e_p) for PID]            (17)
//! f_0  = m (a_d - g e3) + u_bl,   Phi = f_0 / |f_0|               (11), fixed point
//! T_c  = |f_0| + theta_hat,       f_d = T_c Phi                    (11), (22): u_ad = theta_hat Phi
//! ```
//!
//! # Discretization (sampled data, output held over the step h)
//!
//! At the sample `t_k` the controller sees `x_k = [p; v]`, forms the mismatch from the
//! model state it propagated during the previous step, computes the output with the current
//! `theta_hat_k`, and then advances its states to `t_k + h`:
//!
//! - **Adaptive law**: projected explicit Euler, `theta_{k+1} = Proj-step(theta_k, y_k, h)`
//!   with `y_k` the right-hand side of (28) or (35) at `t_k`, clamped to the set (see
//!   [`super::projection`]). With the default gains the estimation loop has a bandwidth of
//!   a few rad/s, so `h <= 10 ms` is far inside the Euler stability region.
//! - **MRAC / CMRAC reference model** (23), (29): `dx_ref/dt = F x_ref + G w` with
//!   `F = A_ref - L` (`L = 0` for MRAC), `G = [B_ref, L]`, `w = [r; x]` held over the step.
//!   It is propagated with the exact zero-order-hold discretization
//!   `x_ref <- e^{F h} x_ref + (int_0^h e^{F s} ds) G w`, computed as one 21 x 21 matrix
//!   exponential of `[[F, G], [0, 0]] h` and cached for the last `h`. Exact for any `h`, so
//!   stiff reference models (large `L`) do not limit the step.
//! - **PMRAC predictor** (31): the predictor is the nominal model driven by the measured
//!   state plus the decaying prediction error. Over a step the model part is integrated
//!   exactly under ZOH (constant model acceleration `a_d + u_bl/m`, the velocity row of
//!   `A_ref x + B_ref r`), and the error part `A_pr (x_hat - x)` with its exact exponential
//!   `e^{A_pr h} = diag(exp(-k_pr h))`:
//!   `x_hat_{k+1} = Phi_model(h) x_k + e^{A_pr h} (x_hat_k - x_k)`. Stable for any
//!   `k_pr > 0` and any `h`.
//! - **PID integral**: `int += e_p h`, clamped so that `|k_i int| <= integral_limit` per axis
//!   (anti-windup by clamping).
//!
//! # Reported estimate
//!
//! `thrust_loss_est = theta_hat / T_ff`, with `T_ff = |m (a_d - g e3)| + theta_hat` the
//! collective thrust the loop commands for the setpoint's acceleration once the loss is
//! compensated (`u_bl = 0`, eq. (11)). The plant delivers `lambda T_c`, and with the loss
//! compensated (`theta_hat = Delta T_c = (1 - lambda) T_c`, eq. (10)) and `T_c = T_ff`, the
//! ratio equals `1 - lambda` in any manoeuvre the loop follows: hover, climb, turn, braking.
//! `theta_hat / (m g + theta_hat)` is the same value in hover only.
//!
//! The denominator leaves out the feedback `u_bl`: it jumps when the setpoint law changes
//! its target (a mode switch of the mission manager, a gust), while `theta_hat` follows only
//! at the estimation bandwidth, so `theta_hat / (|f_0| + theta_hat)` would dip for about a
//! second at every such jump (by 0.07 at the start of a return, enough to cross the resume
//! threshold dT_M - delta_M and chatter). Before the first valid sample `T_ff` is the hover
//! command `m g + theta_hat`.
//!
//! # Freezing and realignment
//!
//! The caller must pass `adapt = false` whenever the vehicle is not flying freely (disarmed,
//! or armed but still resting on the ground: the ground reaction would be learned as lost
//! thrust). `adapt = false` freezes
//! `theta_hat` and the PID integral and marks the reference model / predictor for
//! realignment: on the next call with `adapt = true` the model state is set to the measured
//! state before anything else, so no mismatch accumulated while frozen reaches the
//! adaptive law. [`PositionController::reset_states`] does the same explicitly (re-arm).
//!
//! A command limited by the actuator bound (`thrust_max`, [`PositionController::set_thrust_max`])
//! freezes in the same way: the missing thrust can no longer be compensated, and learning it
//! would wind the estimate up past what the vehicle can deliver. The output flags it
//! (`saturated`), so the mission manager can see that the vehicle has run out of thrust.
//! So does a force limited to the tilt bound ([`tilt`]): the vehicle then does not follow
//! the model's input.
//!
//! # Invalid inputs
//!
//! A non-finite position, velocity, setpoint or step is "no measurement": the output is a
//! level hover thrust `m g + theta_hat` (flagged `valid = false`), and no state is touched
//! (the next valid call realigns). No NaN ever enters the state.

use super::lyapunov::solve_lyapunov;
use super::projection::Projection;
use super::tuning::gamma_for_time_constant;
use super::{ControlError, ControllerKind};
use nalgebra::{DMatrix, Matrix6, SMatrix, Vector3, Vector6};
use quad_core::ParamError;
use serde::{Deserialize, Serialize};

/// 6 x 9 matrix (`B_ref`).
pub type Matrix6x9 = SMatrix<f64, 6, 9>;
/// 6 x 15 matrix (ZOH input matrix of the reference model).
pub type Matrix6x15 = SMatrix<f64, 6, 15>;

/// Gains of the baseline position loop (17) and of the PID.
///
/// Defaults, for `m = 0.8 kg` (the gains are forces per metre, so they scale with mass):
///
/// | | kp (N/m) | kv (N s/m) | ki (N/(m s)) | natural freq. | damping |
/// |---|---|---|---|---|---|
/// | xy | 16.0 | 10.0 | 4.0 | sqrt(kp/m) = 4.47 rad/s | kv/(2 sqrt(kp m)) = 1.40 |
/// | z | 10.0 | 5.0 | 4.0 | 3.54 rad/s | 0.88 |
///
/// The horizontal loop is stiffer than the vertical one for the mission's sake
/// (docs/controllers.md, section 2): entering tracking within R_m = 0.07 m of a reference
/// that starts at v_traj = 0.5 m/s, the error must stay below R_t = 0.13 m. The excursion
/// of `m s^2 + kv s + kp` after a velocity step of 0.5 m/s is 0.032 m with 16, 10 (poles
/// -1.88 and -10.6 1/s), so R_m + 0.032 = 0.102 m < R_t; with kp.xy = 6, kv.xy = 4 it is
/// 0.071 m (0.141 m > R_t: the vehicle fell back to the approach at nearly every resume).
///
/// Time-scale separation: the horizontal loop crosses over at 12.6 rad/s; the attitude
/// loop (att.k = 38 1/s, derived from that: [`crate::attitude::AttitudeController`]) is
/// three times faster and leaves it 65 deg of its 83 deg phase margin. Vertically the estimate's dominant root (-1 1/s with the
/// derived adaptive gain) is 3.1 times slower than the loop's poles (-3.13 +- 1.65i). With
/// a ZOH at `h = 10 ms`, `w_n h < 0.04`:
/// the sampled loop is practically the continuous one. PD sag in hover at thrust
/// effectiveness `lambda`: `e_z = m g (1/lambda - 1) / kp.z` = 0.196 m at `lambda = 0.8`
/// (the altitude the adaptive laws recover). PID: `m s^3 + kv s^2 + kp s + ki` is Hurwitz
/// iff `kv kp > m ki` (z: 50 > 3.2, xy: 160 > 3.2); the integral pole is near
/// `ki/kp` = 0.4 1/s (z), i.e. the integral takes several seconds to absorb a thrust step
/// (the "typical autopilot"). `integral_limit` = 5 N per axis (0.64 m g) is above the
/// 0.35 loss the mission treats as critical (`m g (1/0.65 - 1)` = 4.2 N).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PositionGains {
    /// `K_p` diagonal (N/m): (kp.xy, kp.xy, kp.z).
    pub kp: Vector3<f64>,
    /// `K_v` diagonal (N s/m): (kv.xy, kv.xy, kv.z).
    pub kv: Vector3<f64>,
    /// PID integral gains (N/(m s)): (ki.xy, ki.xy, ki.z). Used by PID only.
    pub ki: Vector3<f64>,
    /// Anti-windup bound on `|k_i int(e_p)|` per axis (N).
    pub integral_limit: f64,
}

impl PositionGains {
    /// Default `kp.xy` (N/m).
    pub const KP_XY: f64 = 16.0;
    /// Default `kp.z` (N/m).
    pub const KP_Z: f64 = 10.0;
    /// Default `kv.xy` (N s/m).
    pub const KV_XY: f64 = 10.0;
    /// Default `kv.z` (N s/m).
    pub const KV_Z: f64 = 5.0;
    /// Default `ki.xy` (N/(m s)).
    pub const KI_XY: f64 = 4.0;
    /// Default `ki.z` (N/(m s)).
    pub const KI_Z: f64 = 4.0;
    /// Default integral limit (N).
    pub const INTEGRAL_LIMIT: f64 = 5.0;

    /// Gains from the interface parameters `kp.xy`, `kp.z`, `kv.xy`, `kv.z`, `ki.xy`,
    /// `ki.z`.
    pub fn from_axes(kp_xy: f64, kp_z: f64, kv_xy: f64, kv_z: f64, ki_xy: f64, ki_z: f64) -> Self {
        PositionGains {
            kp: Vector3::new(kp_xy, kp_xy, kp_z),
            kv: Vector3::new(kv_xy, kv_xy, kv_z),
            ki: Vector3::new(ki_xy, ki_xy, ki_z),
            integral_limit: Self::INTEGRAL_LIMIT,
        }
    }
}

impl Default for PositionGains {
    fn default() -> Self {
        Self::from_axes(
            Self::KP_XY,
            Self::KP_Z,
            Self::KV_XY,
            Self::KV_Z,
            Self::KI_XY,
            Self::KI_Z,
        )
    }
}

/// Parameters of the adaptive laws.
///
/// The adaptive law is written `d theta_hat/dt = -/+ gamma Phi' B_p' P e` exactly as (28)
/// and (35) print it, so `gamma_theta` is the gain of the law (the Lyapunov function then
/// carries `Delta Theta^2 / gamma`). Defaults (docs/controllers.md derives each):
///
/// - `tau_est = 1 s` (`adapt.tau`) and `gamma_theta = 0`, which means "derived": the gain
///   that puts the dominant root of the law's linearized hover estimation loop at
///   `-1/tau_est` ([`super::tuning`]), so that MRAC, CMRAC and PMRAC estimate a loss
///   equally fast. Requirement: the estimation loop at least 3 times slower than the
///   vertical position loop (its poles have real part `-kv.z/(2m)` = -3.1 1/s), so the
///   estimate does not fight the PD, and fast enough that the 10% drop is learned within a
///   few seconds (4 tau to 2%). With the default gains and `m = 0.8 kg` the derived gains
///   are MRAC 85.29, CMRAC 158.0, PMRAC 115.2. A positive `gamma_theta` is used as given.
/// - `q_weight = (4, 4, 4, 1, 1, 1)`: `Q = diag(q_weight)`. Weighting the position
///   mismatch above the velocity mismatch raises `P_pv / P_vv`, the zero MRAC's real
///   estimation pole tends to as gamma grows (-1.515 1/s here; with `Q = I` it is
///   -0.5 1/s, and a 1 s design would be out of reach). PMRAC uses only the velocity
///   weights (its `P_pr = Q / (2 k_pr)`).
/// - `pmrac_k_pr = 10` (`A_pr = -10 I`, 1/s): with the derived gain the PMRAC loop
///   `s^2 + k_pr s + gamma q_v/(2 k_pr m^2)` has the real roots -1 and -9 1/s: the
///   prediction error is 9 times faster than the estimate, so the estimate's step response
///   is first order to within 1/9 of its time constant, and `k_pr h` = 0.02 at 2 ms.
/// - `cmrac_l = 1` (1/s, all six): output injection; with the derived gain the CMRAC roots
///   are -1 and -3.63 +- 4.26i 1/s (MRAC's pair is -2.63 +- 3.80i): L moves the pair away
///   from the dominant root and damps it.
/// - `theta_min = 0`, `theta_max = m g` = 7.85 N (normalized loss up to 0.5, above
///   `dT_crit` = 0.35 so the mission can see a critical battery), `theta_init = 0` (a fresh
///   battery has no loss).
/// - `proj_epsilon = 0.1`: the projection's boundary layer is the outer 10% of the
///   half-width.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveParams {
    /// Adaptation gain `gamma_theta` of (28), (35) (1/(kg s) scale, see above); 0: derived
    /// from `tau_est`.
    pub gamma_theta: f64,
    /// Design time constant of the estimation loop (s), `adapt.tau`: the dominant root of
    /// the linearized hover estimation loop is `-1/tau_est` when `gamma_theta` is derived.
    pub tau_est: f64,
    /// Lower projection bound (N).
    pub theta_min: f64,
    /// Upper projection bound (N).
    pub theta_max: f64,
    /// Initial estimate and value after [`PositionController::reset_estimate`] (N).
    pub theta_init: f64,
    /// Diagonal of the CMRAC output-injection matrix `L` (29) (1/s), each >= 0.
    pub cmrac_l: Vector6<f64>,
    /// `k_pr` with `A_pr = -diag(k_pr)` (31), each > 0 (1/s).
    pub pmrac_k_pr: Vector6<f64>,
    /// Diagonal of `Q` in (27), (30), (34), each > 0.
    pub q_weight: Vector6<f64>,
    /// Boundary-layer fraction of the projection, in (0, 1].
    pub proj_epsilon: f64,
}

impl AdaptiveParams {
    /// Default adaptation gain: 0, derived from [`AdaptiveParams::TAU_EST`].
    pub const GAMMA_THETA: f64 = 0.0;
    /// Default design time constant of the estimation loop (s).
    pub const TAU_EST: f64 = 1.0;
    /// Default `cmrac.l`.
    pub const CMRAC_L: f64 = 1.0;
    /// Default `pmrac.k_pr`.
    pub const PMRAC_K_PR: f64 = 10.0;
    /// Default projection boundary layer.
    pub const PROJ_EPSILON: f64 = 0.1;

    /// Defaults for a vehicle of mass `mass` (kg) under gravity `g`: `theta_max = m g`.
    pub fn for_vehicle(mass: f64, g: f64) -> Self {
        AdaptiveParams {
            gamma_theta: Self::GAMMA_THETA,
            tau_est: Self::TAU_EST,
            theta_min: 0.0,
            theta_max: mass * g,
            theta_init: 0.0,
            cmrac_l: Vector6::repeat(Self::CMRAC_L),
            pmrac_k_pr: Vector6::repeat(Self::PMRAC_K_PR),
            q_weight: Vector6::new(4.0, 4.0, 4.0, 1.0, 1.0, 1.0),
            proj_epsilon: Self::PROJ_EPSILON,
        }
    }
}

impl Default for AdaptiveParams {
    /// [`AdaptiveParams::for_vehicle`] with `m = 0.8 kg`, `g = 9.81`.
    fn default() -> Self {
        Self::for_vehicle(0.8, 9.81)
    }
}

/// What one position-loop update produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PositionOutput {
    /// Desired force `f_d` (N, NED), eq. (11); the thrust vector to deliver.
    pub f_d: Vector3<f64>,
    /// Commanded collective thrust `T_c = |f_d|` (N).
    pub thrust: f64,
    /// Unit thrust direction `Phi = f_d/|f_d| = -R_d e3` (NED); the regressor.
    pub thrust_dir: Vector3<f64>,
    /// Baseline input `u_bl` (N), eq. (17) (with the integral for PID).
    pub u_bl: Vector3<f64>,
    /// Adaptive input `u_ad = theta_hat Phi` (N), eq. (22).
    pub u_ad: Vector3<f64>,
    /// Estimate used in this output (N); 0 for PD and PID.
    pub theta_hat: f64,
    /// `theta_hat / T_ff` (see "Reported estimate"); 0 for PD and PID.
    pub thrust_loss_est: f64,
    /// The command was limited by `thrust_max` (adaptation frozen at this sample).
    pub saturated: bool,
    /// Mismatch `e = x - x_ref` (MRAC, CMRAC) or prediction error `x_hat - x` (PMRAC) at
    /// this sample; zero otherwise and while frozen.
    pub model_error: Vector6<f64>,
    /// False if an input was not finite (the output is then a level hover thrust).
    pub valid: bool,
}

/// Cached exact ZOH discretization of the reference model for one step size.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ZohDiscretization {
    h: f64,
    ad: Matrix6<f64>,
    bd: Matrix6x15,
}

/// The position controller: baseline PD/PID plus the selected adaptive augmentation.
///
/// The whole struct (parameters, matrices, states and the discretization cache) is
/// serializable; a deserialized controller continues bit-identically.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PositionController {
    kind: ControllerKind,
    mass: f64,
    g: f64,
    gains: PositionGains,
    adaptive: AdaptiveParams,
    /// `A_ref` of (19)/(24).
    a_ref: Matrix6<f64>,
    /// `B_ref` of (20)/(24).
    b_ref: Matrix6x9,
    /// The Lyapunov solution used by the law: `P` of (27) (MRAC), (30) (CMRAC) or `P_pr`
    /// of (34) (PMRAC); zero for PD and PID.
    p_lyap: Matrix6<f64>,
    projection: Projection,
    theta_hat: f64,
    /// `x_ref` (MRAC, CMRAC) or `x_hat` (PMRAC).
    model_state: Vector6<f64>,
    /// PID integral of `e_p` (m s).
    integral: Vector3<f64>,
    /// Set the model state to the measurement at the next adaptive call.
    realign: bool,
    disc: Option<ZohDiscretization>,
    /// Thrust limit applied to `T_c` (N); infinity = none.
    thrust_max: f64,
    /// `T_ff` of the last valid sample (N), the denominator of the reported estimate.
    thrust_ff: f64,
}

fn invalid(name: &str, reason: impl Into<String>) -> ControlError {
    ControlError::Param(ParamError::new(name, reason))
}

fn check_axes(
    v: &Vector3<f64>,
    base: &str,
    min_exclusive: Option<f64>,
) -> Result<(), ControlError> {
    for (i, x) in v.iter().enumerate() {
        let name = format!("{base}.{}", if i < 2 { "xy" } else { "z" });
        if !x.is_finite() {
            return Err(invalid(&name, format!("{x} is not finite")));
        }
        match min_exclusive {
            Some(m) if *x <= m => return Err(invalid(&name, format!("{x} must be > {m}"))),
            None if *x < 0.0 => return Err(invalid(&name, format!("{x} must be >= 0"))),
            _ => {}
        }
    }
    Ok(())
}

impl PositionController {
    /// Build a controller; validates every parameter the kind uses and solves the Lyapunov
    /// equation of the kind (27), (30) or (34) once.
    ///
    /// Errors name the parameter: `mass`, `g`, `kp.xy`, `kp.z`, `kv.*`, `ki.*`,
    /// `integral_limit`, `gamma_theta`, `theta_min`, `theta_max`, `theta_init`, `cmrac.l`,
    /// `pmrac.k_pr`, `q_weight`, `proj_epsilon`.
    pub fn new(
        kind: ControllerKind,
        mass: f64,
        g: f64,
        gains: PositionGains,
        adaptive: AdaptiveParams,
    ) -> Result<Self, ControlError> {
        if !(mass.is_finite() && mass > 0.0) {
            return Err(invalid("mass", format!("{mass} must be finite and > 0")));
        }
        if !(g.is_finite() && g > 0.0) {
            return Err(invalid("g", format!("{g} must be finite and > 0")));
        }
        // K_p, K_v > 0 is exactly "A_ref Hurwitz" for diagonal gains (per axis
        // s^2 + (kv/m) s + kp/m).
        check_axes(&gains.kp, "kp", Some(0.0))?;
        check_axes(&gains.kv, "kv", Some(0.0))?;
        if kind == ControllerKind::Pid {
            check_axes(&gains.ki, "ki", None)?;
            for i in 0..3 {
                // Routh-Hurwitz of m s^3 + kv s^2 + kp s + ki.
                if gains.kv[i] * gains.kp[i] <= mass * gains.ki[i] {
                    let name = if i < 2 { "ki.xy" } else { "ki.z" };
                    return Err(invalid(
                        name,
                        format!(
                            "PID unstable: need kv*kp > m*ki ({} * {} <= {} * {})",
                            gains.kv[i], gains.kp[i], mass, gains.ki[i]
                        ),
                    ));
                }
            }
            if !(gains.integral_limit.is_finite() && gains.integral_limit >= 0.0) {
                return Err(invalid(
                    "integral_limit",
                    format!("{} must be finite and >= 0", gains.integral_limit),
                ));
            }
        }

        let mut a_ref = Matrix6::zeros();
        let mut b_ref = Matrix6x9::zeros();
        for i in 0..3 {
            a_ref[(i, 3 + i)] = 1.0;
            a_ref[(3 + i, i)] = -gains.kp[i] / mass;
            a_ref[(3 + i, 3 + i)] = -gains.kv[i] / mass;
            b_ref[(3 + i, i)] = gains.kp[i] / mass;
            b_ref[(3 + i, 3 + i)] = gains.kv[i] / mass;
            b_ref[(3 + i, 6 + i)] = 1.0;
        }

        let ad = &adaptive;
        let mut gamma = ad.gamma_theta;
        let mut p_lyap = Matrix6::zeros();
        let mut projection = Projection::new(0.0, 0.0, 1.0);
        let mut theta_hat = 0.0;
        if kind.is_adaptive() {
            if !(ad.gamma_theta.is_finite() && ad.gamma_theta >= 0.0) {
                return Err(invalid(
                    "gamma_theta",
                    format!(
                        "{} must be finite and >= 0 (0: derived from adapt.tau)",
                        ad.gamma_theta
                    ),
                ));
            }
            let mg = mass * g;
            if !(ad.theta_min.is_finite() && ad.theta_min > -mg) {
                return Err(invalid(
                    "theta_min",
                    format!("{} must be finite and > -m g = {}", ad.theta_min, -mg),
                ));
            }
            if !(ad.theta_max.is_finite() && ad.theta_max >= ad.theta_min) {
                return Err(invalid(
                    "theta_max",
                    format!(
                        "{} must be finite and >= theta_min = {}",
                        ad.theta_max, ad.theta_min
                    ),
                ));
            }
            if !(ad.theta_init >= ad.theta_min && ad.theta_init <= ad.theta_max) {
                return Err(invalid(
                    "theta_init",
                    format!(
                        "{} must lie in [theta_min, theta_max] = [{}, {}]",
                        ad.theta_init, ad.theta_min, ad.theta_max
                    ),
                ));
            }
            if !(ad.proj_epsilon > 0.0 && ad.proj_epsilon <= 1.0) {
                return Err(invalid(
                    "proj_epsilon",
                    format!("{} must lie in (0, 1]", ad.proj_epsilon),
                ));
            }
            if ad.q_weight.iter().any(|q| !(q.is_finite() && *q > 0.0)) {
                return Err(invalid(
                    "q_weight",
                    format!(
                        "every entry must be finite and > 0, got {}",
                        ad.q_weight.transpose()
                    ),
                ));
            }
            let q = Matrix6::from_diagonal(&ad.q_weight);
            let (a_lyap, name) = match kind {
                ControllerKind::Mrac => (a_ref, "kp/kv (A_ref)"),
                ControllerKind::Cmrac => {
                    if ad
                        .cmrac_l
                        .iter()
                        .any(|gain| !(gain.is_finite() && *gain >= 0.0))
                    {
                        return Err(invalid(
                            "cmrac.l",
                            format!(
                                "every entry must be finite and >= 0, got {}",
                                ad.cmrac_l.transpose()
                            ),
                        ));
                    }
                    (
                        a_ref - Matrix6::from_diagonal(&ad.cmrac_l),
                        "cmrac.l (A_ref - L)",
                    )
                }
                _ => {
                    if ad.pmrac_k_pr.iter().any(|k| !(k.is_finite() && *k > 0.0)) {
                        return Err(invalid(
                            "pmrac.k_pr",
                            format!(
                                "every entry must be finite and > 0 (A_pr = -diag(k_pr) Hurwitz), got {}",
                                ad.pmrac_k_pr.transpose()
                            ),
                        ));
                    }
                    (-Matrix6::from_diagonal(&ad.pmrac_k_pr), "pmrac.k_pr (A_pr)")
                }
            };
            p_lyap = solve_lyapunov(&a_lyap, &q)
                .map_err(|error| ControlError::Lyapunov {
                    name: name.into(),
                    error,
                })?
                .p;
            projection = Projection::new(ad.theta_min, ad.theta_max, ad.proj_epsilon);
            theta_hat = ad.theta_init;
            if ad.gamma_theta == 0.0 {
                gamma = gamma_for_time_constant(
                    kind,
                    mass,
                    &gains,
                    &ad.cmrac_l,
                    &ad.pmrac_k_pr,
                    &p_lyap,
                    ad.tau_est,
                )?;
            }
        }
        let adaptive = AdaptiveParams {
            gamma_theta: gamma,
            ..adaptive
        };

        Ok(PositionController {
            kind,
            mass,
            g,
            gains,
            adaptive,
            a_ref,
            b_ref,
            p_lyap,
            projection,
            theta_hat,
            model_state: Vector6::zeros(),
            integral: Vector3::zeros(),
            realign: true,
            disc: None,
            thrust_max: f64::INFINITY,
            thrust_ff: mass * g + theta_hat,
        })
    }

    /// Limit the commanded thrust to `thrust_max` (N), the plant's actuator bound, so that
    /// the controller knows what it really commands. While the limit is active the
    /// adaptive law and the PID integral are frozen and the reference model / predictor
    /// realigned afterwards (see "Freezing and realignment"). `f64::INFINITY` removes the
    /// limit; NaN, zero and negative values are refused.
    pub fn set_thrust_max(&mut self, thrust_max: f64) -> Result<(), ControlError> {
        if thrust_max.is_nan() || thrust_max <= 0.0 {
            return Err(invalid(
                "thrust_max",
                format!("{thrust_max} must be > 0 (infinity: no limit)"),
            ));
        }
        self.thrust_max = thrust_max;
        Ok(())
    }

    /// The thrust limit (N); infinity if none.
    pub fn thrust_max(&self) -> f64 {
        self.thrust_max
    }

    /// The selected controller.
    pub fn kind(&self) -> ControllerKind {
        self.kind
    }

    /// Vehicle mass (kg).
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Gravity (m/s^2).
    pub fn g(&self) -> f64 {
        self.g
    }

    /// The gains.
    pub fn gains(&self) -> &PositionGains {
        &self.gains
    }

    /// The adaptive parameters, with the effective (possibly derived) `gamma_theta`.
    pub fn adaptive_params(&self) -> &AdaptiveParams {
        &self.adaptive
    }

    /// `A_ref` (19).
    pub fn a_ref(&self) -> &Matrix6<f64> {
        &self.a_ref
    }

    /// `B_ref` (20).
    pub fn b_ref(&self) -> &Matrix6x9 {
        &self.b_ref
    }

    /// The Lyapunov solution used by the adaptive law (zero for PD, PID).
    pub fn lyapunov_p(&self) -> &Matrix6<f64> {
        &self.p_lyap
    }

    /// Current estimate of the lost thrust `Delta T_c` (N); 0 for PD and PID.
    pub fn theta_hat(&self) -> f64 {
        if self.kind.is_adaptive() {
            self.theta_hat
        } else {
            0.0
        }
    }

    /// Normalized estimate `theta_hat / T_ff` with `T_ff` of the last sample, equal to
    /// `1 - lambda` once the loss is compensated (see "Reported estimate").
    pub fn thrust_loss_est(&self) -> f64 {
        loss_fraction(self.theta_hat(), self.thrust_ff)
    }

    /// PID integral state `int(e_p)` (m s); zero for other kinds.
    pub fn integral(&self) -> Vector3<f64> {
        self.integral
    }

    /// The integral force `-K_i int(e_p)` the PID currently adds (N).
    pub fn integral_force(&self) -> Vector3<f64> {
        -self.gains.ki.component_mul(&self.integral)
    }

    /// Reference model state `x_ref` (MRAC, CMRAC) or predictor state `x_hat` (PMRAC).
    pub fn model_state(&self) -> Vector6<f64> {
        self.model_state
    }

    /// Forget what was learned about the battery (fresh battery, `charge_complete`):
    /// `theta_hat = theta_init`, and the PID integral back to zero.
    pub fn reset_estimate(&mut self) {
        if self.kind.is_adaptive() {
            self.theta_hat = self.adaptive.theta_init;
        }
        self.thrust_ff = self.mass * self.g + self.theta_hat();
        self.integral = Vector3::zeros();
    }

    /// Set the estimate (clamped into `[theta_min, theta_max]`); for tests and warm starts.
    pub fn set_theta_hat(&mut self, theta: f64) {
        if self.kind.is_adaptive() {
            self.theta_hat = self.projection.clamp(theta);
        }
    }

    /// Align the reference model / predictor with the measured state (re-arming). Ignored
    /// for non-finite input (the next valid adaptive call realigns instead).
    pub fn reset_states(&mut self, p: &Vector3<f64>, v: &Vector3<f64>) {
        if p.iter().chain(v.iter()).all(|x| x.is_finite()) {
            self.model_state = stack(p, v);
            self.realign = false;
        } else {
            self.realign = true;
        }
    }

    /// One control update at the sample time; integrates the reference model / predictor /
    /// adaptive law / PID integral once over the following step `h` (s).
    ///
    /// `p`, `v`: measured position and velocity (NED); `sp_p`, `sp_v`, `sp_a`: the setpoint
    /// `p_d`, `v_d`, `a_d` of eq. (42); `adapt = false` freezes adaptation (see module docs).
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        p: &Vector3<f64>,
        v: &Vector3<f64>,
        sp_p: &Vector3<f64>,
        sp_v: &Vector3<f64>,
        sp_a: &Vector3<f64>,
        h: f64,
        adapt: bool,
    ) -> PositionOutput {
        let m = self.mass;
        let e3 = Vector3::z();
        let all_finite = [p, v, sp_p, sp_v, sp_a]
            .iter()
            .all(|x| x.iter().all(|c| c.is_finite()));
        if !all_finite {
            self.realign = true;
            let theta = self.theta_hat();
            let unlimited = (m * self.g + theta).max(0.0);
            let thrust = unlimited.min(self.thrust_max);
            let dir = -e3;
            return PositionOutput {
                f_d: dir * thrust,
                thrust,
                thrust_dir: dir,
                u_bl: Vector3::zeros(),
                u_ad: dir * theta,
                theta_hat: theta,
                thrust_loss_est: self.thrust_loss_est(),
                saturated: unlimited > self.thrust_max,
                model_error: Vector6::zeros(),
                valid: false,
            };
        }

        let e_p = p - sp_p;
        let e_v = v - sp_v;
        let u_pd = -self.gains.kp.component_mul(&e_p) - self.gains.kv.component_mul(&e_v);
        let u_bl = if self.kind == ControllerKind::Pid {
            u_pd + self.integral_force()
        } else {
            u_pd
        };
        // Eq. (11) and the exact fixed point of Phi (see the parent module docs), within
        // the tilt from which full thrust still holds the altitude ([`tilt`]).
        let (f0, tilt_limited) = tilt::limit(
            (sp_a - self.g * e3) * m + u_bl,
            tilt::cos_max_tilt(m, self.g, self.thrust_max),
        );
        let n0 = f0.norm();
        let dir = if n0 > 1e-9 * m * self.g { f0 / n0 } else { -e3 };
        let theta = self.theta_hat();
        // A demand to fall faster than gravity is no force at all ([`tilt`]): no
        // compensation of a loss on a thrust that is not asked for either.
        let no_force = tilt_limited && n0 == 0.0;
        let unlimited = if no_force { 0.0 } else { (n0 + theta).max(0.0) };
        let thrust = unlimited.min(self.thrust_max);
        let saturated = unlimited > self.thrust_max;
        let f_d = dir * thrust;

        self.thrust_ff = ((sp_a - self.g * e3) * m).norm() + theta;

        let x = stack(p, v);
        let step_ok = h.is_finite() && h > 0.0;
        let mut model_error = Vector6::zeros();
        if !adapt || saturated || tilt_limited {
            self.realign = true;
        } else if step_ok {
            if self.realign && self.kind.is_adaptive() {
                self.model_state = x;
            }
            self.realign = false;
            let gamma_over_m = self.adaptive.gamma_theta / m;
            match self.kind {
                ControllerKind::Pd => {}
                ControllerKind::Pid => {
                    let lim = self.gains.integral_limit;
                    for i in 0..3 {
                        let ki = self.gains.ki[i];
                        self.integral[i] = if ki > 0.0 {
                            let bound = lim / ki;
                            (self.integral[i] + e_p[i] * h).clamp(-bound, bound)
                        } else {
                            0.0
                        };
                    }
                }
                ControllerKind::Mrac | ControllerKind::Cmrac => {
                    // (25) e = x - x_ref; (28) d theta/dt = -gamma Phi' B_p' P e.
                    let e = x - self.model_state;
                    model_error = e;
                    let pe = self.p_lyap * e;
                    let y = -gamma_over_m * dir.dot(&pe.fixed_rows::<3>(3));
                    self.theta_hat = self.projection.step(self.theta_hat, y, h);
                    // (23) / (29), exact ZOH with w = [r; x].
                    let (ad, bd) = self.discretization(h);
                    let mut w = SMatrix::<f64, 15, 1>::zeros();
                    w.fixed_rows_mut::<3>(0).copy_from(sp_p);
                    w.fixed_rows_mut::<3>(3).copy_from(sp_v);
                    w.fixed_rows_mut::<3>(6).copy_from(sp_a);
                    w.fixed_rows_mut::<6>(9).copy_from(&x);
                    self.model_state = ad * self.model_state + bd * w;
                }
                ControllerKind::Pmrac => {
                    // (32) e_hat = x_hat - x; (35) d theta/dt = +gamma Phi' B_p' P_pr e_hat.
                    let e_hat = self.model_state - x;
                    model_error = e_hat;
                    let pe = self.p_lyap * e_hat;
                    let y = gamma_over_m * dir.dot(&pe.fixed_rows::<3>(3));
                    self.theta_hat = self.projection.step(self.theta_hat, y, h);
                    // (31): nominal model from the measurement (exact ZOH with constant
                    // model acceleration a_d + u_bl/m, the velocity row of
                    // A_ref x + B_ref r) plus the exactly decaying prediction error.
                    let a_model = sp_a + u_pd / m;
                    let p_next = p + v * h + a_model * (0.5 * h * h);
                    let v_next = v + a_model * h;
                    let mut next = stack(&p_next, &v_next);
                    for i in 0..6 {
                        next[i] += (-self.adaptive.pmrac_k_pr[i] * h).exp() * e_hat[i];
                    }
                    self.model_state = next;
                }
            }
        }

        PositionOutput {
            f_d,
            thrust,
            thrust_dir: dir,
            u_bl,
            u_ad: dir * theta,
            theta_hat: theta,
            thrust_loss_est: self.thrust_loss_est(),
            saturated,
            model_error,
            valid: true,
        }
    }

    /// Exact ZOH discretization of `dx_ref/dt = F x_ref + G w`, cached for the last `h`.
    fn discretization(&mut self, h: f64) -> (Matrix6<f64>, Matrix6x15) {
        if let Some(d) = &self.disc {
            if d.h.to_bits() == h.to_bits() {
                return (d.ad, d.bd);
            }
        }
        // L of eq. (29): the output injection (zero for MRAC).
        let injection = if self.kind == ControllerKind::Cmrac {
            Matrix6::from_diagonal(&self.adaptive.cmrac_l)
        } else {
            Matrix6::zeros()
        };
        let f = self.a_ref - injection;
        let mut aug = DMatrix::<f64>::zeros(21, 21);
        aug.view_mut((0, 0), (6, 6)).copy_from(&(f * h));
        aug.view_mut((0, 6), (6, 9)).copy_from(&(self.b_ref * h));
        aug.view_mut((0, 15), (6, 6)).copy_from(&(injection * h));
        let ex = aug.exp();
        let ad: Matrix6<f64> = ex
            .view((0, 0), (6, 6))
            .into_owned()
            .fixed_view::<6, 6>(0, 0)
            .into();
        let bd: Matrix6x15 = ex
            .view((0, 6), (6, 15))
            .into_owned()
            .fixed_view::<6, 15>(0, 0)
            .into();
        self.disc = Some(ZohDiscretization { h, ad, bd });
        (ad, bd)
    }
}

/// `theta / thrust`, the lost fraction of the thrust; 0 without a positive thrust.
fn loss_fraction(theta: f64, thrust: f64) -> f64 {
    if thrust > 0.0 {
        theta / thrust
    } else {
        0.0
    }
}

fn stack(p: &Vector3<f64>, v: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(p.x, p.y, p.z, v.x, v.y, v.z)
}

pub mod tilt;

#[cfg(test)]
mod tests;
