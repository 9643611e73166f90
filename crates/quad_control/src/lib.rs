//! Position and attitude control of the quadrotor (paper section 3, eqs. 10-35).
//!
//! - [`position`]: the position loop, eqs. (10)-(17), with the baseline PD, a PID for
//!   comparison, and the adaptive augmentations MRAC (23)-(28), CMRAC (29)-(30) and
//!   PMRAC (31)-(35).
//! - [`lyapunov`]: the continuous Lyapunov equations (27), (30), (34), solved once at
//!   initialization.
//! - [`projection`]: the projection operator that keeps the estimate in
//!   `[theta_min, theta_max]`.
//! - [`tuning`]: the adaptation gain from the design time constant of the estimation
//!   loop (equal estimation bandwidth for MRAC, CMRAC, PMRAC).
//! - [`attitude`]: the desired attitude R_d from the thrust direction and the body-rate law.
//!
//! # Conventions
//!
//! Inertial frame NED (z down), body FRD, attitude quaternion body -> NED. The propellers
//! push along the body -z axis (-b3 = -R e3). Altitude is -z.
//!
//! # Derivation in NED (docs/equations.md, corrections 1 and 6)
//!
//! The paper writes eq. (1) with thrust up, gravity down and prints the uncertainty with
//! inconsistent signs in (12), (13), (22), (28), (35). Everything below is re-derived in the
//! NED convention of the plant, and the adaptive laws are obtained from the Lyapunov
//! functions (26) and (33) so that dV/dt <= 0.
//!
//! **Plant, eq. (1) in NED** with the attitude loop ideal (R = R_d):
//!
//! ```text
//! m dv/dt = m g e3 - lambda T_c R_d e3 = m g e3 + lambda T_c Phi,   Phi := -R_d e3,
//! ```
//!
//! where `Phi` is the unit thrust direction in NED (pointing up, `Phi ~ -e3`, in hover).
//!
//! **Eq. (10).** With `lambda = 1 - Delta T_c / T_c`, the delivered thrust is
//! `T_c - Delta T_c`, and `Theta := Delta T_c >= 0` is the thrust lost to the battery (N).
//!
//! **Eq. (11) in NED.** `f_d = m (a_d - g e3) + u`, `T_c = |f_d|`, `Phi = f_d / |f_d|`
//! (so `-R_d e3 = f_d/|f_d|`). Then `T_c Phi = f_d` and
//!
//! ```text
//! (12)  m dv/dt = m a_d + u - Theta Phi.
//! (13)  dx/dt = A_p x + B_p (u - Theta Phi) + B_pr r,   x = [p; v], r = [p_d; v_d; a_d]
//! ```
//!
//! with `A_p`, `B_p = [0; I/m]`, `B_pr` as in (14)-(15).
//!
//! **Baseline (17)** `u_bl = -K_p (p - p_d) - K_v (v - v_d)` and **adaptive input (22)**
//! `u_ad = + theta_hat Phi` (it *adds* the estimated lost thrust along the thrust
//! direction). With `Delta Theta := theta_hat - Theta` (21), the closed loop is
//!
//! ```text
//! (18)  dx/dt = A_ref x + B_ref r + B_p Phi Delta Theta,
//! ```
//!
//! `A_ref`, `B_ref` the PD closed loop of (19)-(20): per axis
//! `dv/dt = a_d - (k_p/m)(p - p_d) - (k_v/m)(v - v_d)`. (Eq. (20) is printed with
//! `-K_p/m, -K_v/m` in `B_ref`; the closed loop of (17) has `+K_p/m, +K_v/m` on `p_d, v_d`,
//! which is what we use.)
//!
//! **MRAC (23)-(28).** Reference model `dx_ref/dt = A_ref x_ref + B_ref r` (23), mismatch
//! `e = x - x_ref` (25), so `de/dt = A_ref e + B_p Phi Delta Theta`. With
//! `V = e' P e + Delta Theta^2 / gamma` (eq. (26); the factor 2 of `2 gamma` is absorbed
//! in the printed gamma so that the law reads exactly like (28)), `P` from (27)
//! `P A_ref + A_ref' P = -Q`, and a constant (slowly varying) `Theta`:
//!
//! ```text
//! dV/dt = -e' Q e + 2 Delta Theta (Phi' B_p' P e + (d theta_hat/dt) / gamma).
//! (28)  d theta_hat/dt = -gamma Phi' B_p' P e      =>  dV/dt = -e' Q e <= 0.
//! ```
//!
//! Sign check in hover: a thrust deficit makes the vehicle sink, `e_z, e_vz > 0`,
//! `Phi = -e3`, so `Phi' B_p' P e = -(P e)_vz / m < 0` and `theta_hat` grows. Good.
//!
//! **CMRAC (29)-(30).** Reference model with output injection
//! `dx_ref/dt = A_ref x_ref + B_ref r + L e` (29), so `de/dt = (A_ref - L) e + B_p Phi
//! Delta Theta`; the same `V`, with `P` from (30) `P (A_ref - L) + (A_ref - L)' P = -Q`,
//! gives the same law (28). `A_ref - L` must be Hurwitz (erratum 8); `L = diag(l) >= 0`.
//!
//! **PMRAC (31)-(35).** Predictor `dx_hat/dt = A_pr (x_hat - x) + A_ref x + B_ref r` (31)
//! with `A_pr = -diag(k_pr)`, `k_pr > 0` (erratum 8). (31) is the plant model (13) with
//! the estimate in place of `Theta`: `A_p x + B_p (u - theta_hat Phi) + B_pr r` equals
//! `A_ref x + B_ref r` because `u = u_bl + theta_hat Phi`. Prediction error
//! `e_hat = x_hat - x` (32): `de_hat/dt = A_pr e_hat - B_p Phi Delta Theta`. With
//! `V = e_hat' P_pr e_hat + Delta Theta^2 / gamma` (33), `P_pr A_pr + A_pr' P_pr = -Q` (34):
//!
//! ```text
//! (35)  d theta_hat/dt = +gamma Phi' B_p' P_pr e_hat   =>  dV/dt = -e_hat' Q e_hat <= 0.
//! ```
//!
//! The opposite sign of (28) and (35) comes from `e = x - x_ref` versus
//! `e_hat = x_hat - x`. The PMRAC estimation loop does not go through the PD loop: with a
//! diagonal `Q`, the velocity prediction error along the thrust, `y = Phi' e_hat_v`, and
//! the estimation error obey `dy/dt = -k_pr y - Delta Theta / m`,
//! `d Delta Theta/dt = gamma q_v / (2 k_pr m) y`, a damped second-order system whose
//! damping is set by `k_pr` and `gamma` alone; this is why PMRAC has the cleaner transient.
//!
//! **Projection.** Every law is applied through the projection operator of
//! [`projection`]: `d theta_hat/dt = Proj(theta_hat, y)`. Since
//! `(theta_hat - Theta)(Proj(theta_hat, y) - y) <= 0` for `Theta` in the set, the
//! Lyapunov inequalities above still hold, and `theta_hat` never leaves
//! `[theta_min, theta_max]`.
//!
//! **Regressor depends on u_ad (fixed point).** `Phi` is defined from `f_d`, which contains
//! `u_ad = theta_hat Phi`. Write `f_0 = m (a_d - g e3) + u_bl`; then
//! `f_d = f_0 + theta_hat f_d/|f_d|` has, for `|f_d| > theta_hat`, the unique solution
//! `Phi = f_0 / |f_0|`, `|f_d| = |f_0| + theta_hat`. We use this exact fixed point (no
//! previous-step approximation): the adaptive part adds `theta_hat` newtons to the
//! collective thrust and leaves the thrust direction to the baseline. If `|f_0|` is
//! below 1e-9 m g (a commanded free fall) the direction defaults to straight up
//! (`Phi = -e3`); a negative `theta_min` can make `|f_0| + theta_hat < 0`, then the thrust
//! is clamped at 0.
//!
//! In hover at equilibrium `u_bl = 0`, `lambda T_c = m g`, `theta_hat = Theta = T_c - m g`.
//! In any manoeuvre with the loss compensated `theta_hat = (1 - lambda) T_c`, so the
//! reported estimate `theta_hat / T_c` (with the feed-forward thrust for `T_c`) is
//! `1 - lambda` (`theta_hat / (m g + theta_hat)` agrees with it in hover only); see
//! [`position`], "Reported estimate".
//!
//! # Sampled-data implementation
//!
//! The controller is called once per communication step `h` and its output is held (ZOH).
//! See [`position`] for the discretization (exact ZOH matrix exponentials for the reference
//! models, exact exponential decay of the prediction error, projected Euler for the
//! adaptive law), which is stable for any `h` the gains allow (tested for 1-10 ms).
#![forbid(unsafe_code)]

pub mod attitude;
pub mod lyapunov;
pub mod position;
pub mod projection;
pub mod tuning;

#[cfg(test)]
mod harness;

pub use attitude::{
    desired_attitude, desired_rate_feedforward, AttitudeController, AttitudeStatus, RateCommand,
};
pub use lyapunov::{solve_lyapunov, LyapunovError, LyapunovSolution};
pub use position::{AdaptiveParams, PositionController, PositionGains, PositionOutput};
pub use projection::Projection;

pub use quad_core::ParamError;
use serde::{Deserialize, Serialize};
use std::fmt;

quad_core::code_table! {
    /// Which position controller runs: the `controller` parameter.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    pub enum ControllerKind ("controller") {
        /// Baseline PD, eq. (17).
        Pd = 0 => "pd",
        /// PD plus integral with anti-windup: the "typical autopilot" comparison.
        Pid = 1 => "pid",
        /// PD + MRAC, eqs. (23)-(28).
        Mrac = 2 => "mrac",
        /// PD + closed-loop MRAC, eqs. (29)-(30).
        Cmrac = 3 => "cmrac",
        /// PD + predictor-based MRAC, eqs. (31)-(35). The default (the paper's best).
        Pmrac = 4 => "pmrac",
    }
}

// Written out: the code table declares the variants, and `#[default]` cannot go through it.
#[allow(clippy::derivable_impls)]
impl Default for ControllerKind {
    fn default() -> Self {
        ControllerKind::Pmrac
    }
}

impl ControllerKind {
    /// True for MRAC, CMRAC and PMRAC (the kinds that estimate the thrust loss).
    pub fn is_adaptive(self) -> bool {
        matches!(
            self,
            ControllerKind::Mrac | ControllerKind::Cmrac | ControllerKind::Pmrac
        )
    }
}

/// Errors of controller construction. Each names the offending parameter by its interface
/// name (`kp.z`, `pmrac.k_pr`, ...).
#[derive(Debug, Clone, PartialEq)]
pub enum ControlError {
    /// A parameter is out of its admissible range.
    Param(ParamError),
    /// A Lyapunov equation (27), (30) or (34) has no symmetric positive definite solution
    /// for the given gains (the system matrix is not Hurwitz).
    Lyapunov {
        /// Interface name of the parameter(s) that define the matrix.
        name: String,
        /// The solver's diagnosis.
        error: LyapunovError,
    },
}

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ControlError::Param(e) => e.fmt(f),
            ControlError::Lyapunov { name, error } => write!(
                f,
                "parameter `{name}`: the Lyapunov equation has no valid solution: {error}"
            ),
        }
    }
}

impl std::error::Error for ControlError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip() {
        for k in ControllerKind::ALL {
            assert_eq!(ControllerKind::from_code(k.code()).unwrap(), k);
        }
        assert_eq!(ControllerKind::from_code(0).unwrap(), ControllerKind::Pd);
        assert_eq!(ControllerKind::from_code(4).unwrap(), ControllerKind::Pmrac);
        assert_eq!(ControllerKind::default(), ControllerKind::Pmrac);
        let e = ControllerKind::from_code(5).unwrap_err();
        assert!(e.to_string().contains("controller"), "{e}");
        assert!(ControllerKind::from_code(-1).is_err());
    }
}
