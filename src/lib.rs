//! Battery-aware adaptive flight control and mission management for quadrotors, as FMI 2.0
//! co-simulation FMUs: the workspace's crates under one name.
//!
//! The code lives in the crates of `crates/`, each built for one concern, and every FMU is
//! a cdylib of `fmus/` that exports one model (docs/architecture.md draws the map):
//! - [`math`], [`files`], [`codes`] (crate `quad_core`): least-squares splines, the
//!   seeded random generator, parameter checks, reading the files parameters name, and the
//!   integer code tables.
//! - [`battery`], [`plant`] (crate `quad_physics`): the Rint equivalent circuit (paper
//!   eqs. 2-8), the battery-to-thrust coupling (section 2.3), the quadrotor rigid body
//!   (eq. 1), the momentum-theory power model, ground contact and the charging pad.
//! - [`control`] (crate `quad_control`): the position loop (eqs. 10-17), MRAC, CMRAC and
//!   PMRAC (eqs. 23-35) and the attitude loop.
//! - [`mission`] (crate `quad_mission`): trajectories, the setpoint generator with
//!   generalized time (eqs. 36-42) and the hybrid-automaton mission manager (section 5).
//! - [`model`], [`fmi2`] (crate `fmi2_export`): the [`model::Model`] trait and the only FFI
//!   of the workspace, every `extern "C"` function of the FMI 2.0 co-simulation API.
//! - [`fmu`], [`cosim`], [`calibration`] (crate `quad_models`): the three FMU models, a
//!   Rust co-simulation master over them, and the endurance flight that calibrates the
//!   return threshold.
//!
//! Everything but [`fmi2`] is plain safe Rust and can be stepped directly from Rust; this
//! crate only re-exports, for the integration tests in `tests/`, `fmu_build` and Rust users.

pub use fmi2_export as fmi2;
pub use fmi2_export::model;
pub use quad_control as control;
pub use quad_core::{codes, files, math};
pub use quad_mission as mission;
pub use quad_models::{calibration, cosim, fmu};
pub use quad_physics::{battery, plant};
