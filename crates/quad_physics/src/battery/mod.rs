//! The battery: the Rint equivalent circuit of the paper (section 2.2, eqs. (2)-(8)) and the
//! battery-to-thrust coupling (section 2.3, Fig. 2a and eq. (9)).
//!
//! - [`rint`]: [`rint::RintParams`], [`rint::RintBattery`]: SOE, SOC and R0 dynamics, the
//!   open-circuit voltage and the loaded current and voltage. Errata applied: eq. (4) sign
//!   (discharge lowers the SOE), eq. (7) with `lambda_b < 0` plus the optional linear term
//!   `k_soe SOE`, eq. (8) brownout (maximum power `U_oc^2 / (4 R0)` when the demand has no
//!   real solution), and a cut-off at SOE = 0 (nothing delivered).
//! - [`model`]: [`model::BatteryModel`], the interface a battery model offers the plant
//!   (its state and derivative, the operating point for a power, recharge, SOE bookkeeping),
//!   and the shared [`model::operating_point`] of eqs. (6)-(8).
//! - [`thevenin`]: [`thevenin::TheveninBattery`]: R0 plus one RC branch with a tabulated
//!   OCV(SOC), the plant's second built-in model (`battery.model = 1`).
//! - [`thrust_loss`]: [`thrust_loss::ThrustLossModel`]: thrust loss `1 - lambda` from the
//!   SOE (least-squares cubic spline, knots at SOE 0.1 and 0.9) or from the loaded voltage
//!   (eq. (9) as intended: `K_U (1 - U_L / U_L_full)`, clamped to [0, 1)).

pub mod model;
pub mod rint;
pub mod thevenin;
pub mod thrust_loss;
