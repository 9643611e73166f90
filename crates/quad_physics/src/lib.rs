//! The quadrotor plant, in plain safe Rust (no FMI here):
//! - [`battery`]: the Rint equivalent circuit (paper section 2.2, eqs. 2-8) and the
//!   battery-to-thrust coupling (section 2.3, eq. 9).
//! - [`plant`]: the rigid body (eq. 1), the momentum-theory power model, the atmosphere,
//!   ground contact and the charging pad, integrated together by RK4.
#![forbid(unsafe_code)]

pub mod battery;
pub mod plant;
