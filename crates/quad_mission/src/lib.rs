//! Mission management (paper section 5): trajectories, the setpoint generator with
//! generalized time (eqs. 36-42), the battery-aware return threshold (eq. 44) and the hybrid
//! automaton (eqs. 43-54 and the guards of section 5.4).
//!
//! - [`trajectory`]: the reference `t_gen -> (p_r, v_r, a_r)`: circle, lawnmower, waypoints
//!   from a JSON file. All C1 with bounded acceleration.
//! - [`setpoint`]: eqs. (40)-(42) with the sech^2 erratum: `(eps, eps_dot) -> (p_d, v_d, a_d)`.
//! - [`threshold`]: the thrust-loss-versus-hover-time curve (three spline pieces), its
//!   calibration from an endurance test, and the return threshold `dT_M` of eq. (44).
//! - [`params`]: [`MissionParams`] with the Table 1 defaults and their validation.
//! - [`reserve`]: will the thrust last until a landing in place is complete, at the rate
//!   the estimate rises (battery drains much faster than calibrated).
//! - [`policy`]: the return policies behind one interface: the paper's thrust-loss policy
//!   (eq. 44, dT_crit, the thrust reserve) and a voltage policy; how to add one.
//! - [`automaton`]: the hybrid automaton (modes q = -1..4, emergency flag j): the mode
//!   machine, the guards of section 5.4 (the corrected guard logic is written out in
//!   [`automaton::guards`]), the entry actions, and each mode's setpoint target.
//! - [`manager`]: [`MissionManager`], everything above wired together for one control step;
//!   this is what the controller FMU drives.
//!
//! Conventions: NED (z down), altitude h = -z, `Psi_perp` the planar vector from the pad to
//! the vehicle. Everything is plain safe Rust, deterministic, and every state type is
//! `serde`-serializable so that an FMU state can be saved and resumed bit-identically.
#![forbid(unsafe_code)]

pub mod automaton;
pub mod error;
pub mod manager;
pub mod params;
pub mod policy;
pub mod reserve;
pub mod setpoint;
pub mod threshold;
pub mod trajectory;

#[cfg(test)]
mod closed_loop_tests;

pub use automaton::{
    Automaton, AutomatonInput, AutomatonOutput, MissionStatus, Mode, ReturnReason, SetpointTarget,
    Transition, TransitionReason, ALLOWED_EDGES,
};
pub use error::MissionError;
pub use manager::{MissionInputs, MissionManager, MissionOutputs};
pub use params::{MissionParams, ModeGainTable, ModeGains};
pub use policy::{BatteryPolicy, ReturnPolicy, ReturnPredicates};
pub use setpoint::{Setpoint, SetpointGenerator};
pub use threshold::{calibrate, Calibration, ReturnThreshold, ThrustLossCurve};
pub use trajectory::{Path, RefPoint, Segment, Trajectory, WaypointFile};
