//! The battery: the Rint equivalent circuit of the paper (section 2.2, eqs. (2)-(8)) and the
//! battery-to-thrust coupling (section 2.3, Fig. 2a and eq. (9)).
//!
//! - [`rint`]: [`rint::RintParams`], [`rint::RintBattery`]: SOE, SOC and R0 dynamics, the
//!   open-circuit voltage and the loaded current and voltage. Errata applied: eq. (4) sign
//!   (discharge lowers the SOE), eq. (7) with `lambda_b < 0` plus the optional linear term
//!   `k_soe SOE`, eq. (8) brownout (maximum power `U_oc^2 / (4 R0)` when the demand has no
//!   real solution), and a cut-off at SOE = 0 (nothing delivered).
//! - [`thrust_loss`]: [`thrust_loss::ThrustLossModel`]: thrust loss `1 - lambda` from the
//!   SOE (least-squares cubic spline, knots at SOE 0.1 and 0.9) or from the loaded voltage
//!   (eq. (9) as intended: `K_U (1 - U_L / U_L_full)`, clamped to [0, 1)).

pub mod rint;
pub mod thrust_loss;
