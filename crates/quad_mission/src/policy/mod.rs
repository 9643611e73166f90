//! Return policies: the rules that judge the battery for the automaton's guards.
//!
//! A policy turns the measurements of each step into five predicates,
//! [`ReturnPredicates`]: `critical` (land in place, j := 1), `low` (return to the pad),
//! `resume` (the return is no longer needed), `cancel` (the emergency is no longer
//! needed) and `ready` (a recharged vehicle may take off). The guards of
//! [`super::automaton::guards`] act on these predicates only; they never read a
//! threshold or a voltage themselves.
//!
//! | policy (code)                          | file              | judges by                         |
//! |----------------------------------------|-------------------|-----------------------------------|
//! | [`ReturnPolicy::ThrustLoss`] (0, paper) | [`thrust_loss`]   | theta against dT_M (44), dT_crit; the thrust reserve ([`super::reserve`]) |
//! | [`ReturnPolicy::Voltage`] (1, PX4-like) | [`voltage`]       | the filtered loaded voltage       |
//!
//! Two rules stay with the guards because they hold whatever the policy: with the mission
//! disabled no predicate holds but `ready`, and a latched forced landing (thrust exhausted,
//! or [`BatteryPolicy::reserve_short`]) makes `critical` hold and `cancel` fail.
//!
//! # Adding a policy
//!
//! For example a return on the remaining flight time:
//!
//! 1. Write `policy/flight_time.rs` with a state type (`Serialize`, `Deserialize`,
//!    `Clone`, `PartialEq`, `Debug`: it is part of the FMU state) implementing
//!    [`BatteryPolicy`]: what it learns each step in [`BatteryPolicy::observe`], what it
//!    forgets on a recharge and at take-off, its [`ReturnPredicates`], and the
//!    [`TransitionReason`] a return it starts is logged with.
//! 2. Here: declare the module, add a value with the next free code to the
//!    [`ReturnPolicy`] code table (its conversions are generated) and a variant to
//!    [`ActivePolicy`] (and to [`ActivePolicy::new`] and the two accessors).
//! 3. Its parameters, if any: fields of [`super::MissionParams`] with their validation.
//! 4. The controller FMU: the `return_policy` code and the new parameters in
//!    `modelDescription/QuadController.xml` and `crates/quad_models/src/fmu/quad_controller.rs`.
//!
//! A policy that starts a return of a new kind needs a [`TransitionReason`] for it; the
//! automaton resumes the mission after a return only for [`TransitionReason::ThrustLossReturn`]
//! (the one return whose cause can go away in flight).

pub mod thrust_loss;
pub mod voltage;

use serde::{Deserialize, Serialize};

use super::automaton::TransitionReason;
use super::params::MissionParams;

pub use thrust_loss::ThrustLossPolicy;
pub use voltage::VoltagePolicy;

quad_core::code_table! {
    /// Which rule decides the return to the pad: the `return_policy` parameter.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
    pub enum ReturnPolicy ("return_policy") {
        /// The paper: the estimated thrust loss against dT_M (eq. 44) and dT_crit.
        ThrustLoss = 0 => "thrust_loss",
        /// PX4-like failsafe on the (low-pass filtered) loaded voltage: return below
        /// `voltage_return`, land in place below `voltage_critical`.
        Voltage = 1 => "voltage",
    }
}

/// The battery predicates the guards act on (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReturnPredicates {
    /// Land in place (j := 1).
    pub critical: bool,
    /// Return to the pad.
    pub low: bool,
    /// A return for thrust loss may go back to the mission.
    pub resume: bool,
    /// An emergency landing may go back to a nominal one (j := 0).
    pub cancel: bool,
    /// A recharged vehicle may take off.
    pub ready: bool,
}

impl ReturnPredicates {
    /// The mission disabled: no battery decision, take-off always allowed.
    pub const MISSION_DISABLED: ReturnPredicates = ReturnPredicates {
        critical: false,
        low: false,
        resume: false,
        cancel: false,
        ready: true,
    };
}

/// What a policy sees of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// The normalized thrust-loss estimate theta (the last finite one).
    pub theta: f64,
    /// Loaded battery voltage, V (<= 0 or non-finite: no measurement).
    pub voltage: f64,
    /// Resting on the ground.
    pub on_ground: bool,
    /// The motors are on: the mode at the start of the step is not disarm (q != 4).
    pub armed: bool,
    /// `charge_complete` rose this step: a fresh pack; [`BatteryPolicy::recharged`] was
    /// called just before.
    pub recharged: bool,
}

/// One return policy (see the module documentation for the contract and how to add one).
pub trait BatteryPolicy {
    /// Learn from this step's measurements (`h` s after the previous step).
    fn observe(&mut self, params: &MissionParams, obs: &Observation, h: f64);

    /// A fresh pack was reported (rising edge of `charge_complete`): forget what was
    /// learnt of the old one.
    fn recharged(&mut self);

    /// The vehicle takes off after a recharge (edge (4, -1)).
    fn take_off(&mut self) {}

    /// The predicates at the estimate `theta` and the current threshold `dt_m` (dT_M of
    /// eq. 44; a policy that does not judge by the estimate ignores both).
    fn predicates(&self, params: &MissionParams, theta: f64, dt_m: f64) -> ReturnPredicates;

    /// The thrust will run out before a landing in place from `altitude` (m) is complete:
    /// the guards latch a forced landing. False for a policy without such a prediction.
    fn reserve_short(&self, _params: &MissionParams, _theta: f64, _altitude: f64) -> bool {
        false
    }

    /// The reason logged for a return this policy starts (`low`).
    fn return_reason(&self) -> TransitionReason;

    /// The filtered voltage, for a policy that filters one.
    fn voltage_filtered(&self) -> Option<f64> {
        None
    }
}

/// The policy selected by [`MissionParams::return_policy`], with its state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ActivePolicy {
    /// [`ReturnPolicy::ThrustLoss`].
    ThrustLoss(ThrustLossPolicy),
    /// [`ReturnPolicy::Voltage`].
    Voltage(VoltagePolicy),
}

impl ActivePolicy {
    /// The policy `params` select, with nothing learnt yet.
    pub fn new(params: &MissionParams) -> Self {
        match params.return_policy {
            ReturnPolicy::ThrustLoss => {
                ActivePolicy::ThrustLoss(ThrustLossPolicy::new(params.loss_limit))
            }
            ReturnPolicy::Voltage => ActivePolicy::Voltage(VoltagePolicy::new()),
        }
    }

    /// The policy.
    pub fn get(&self) -> &dyn BatteryPolicy {
        match self {
            ActivePolicy::ThrustLoss(policy) => policy,
            ActivePolicy::Voltage(policy) => policy,
        }
    }

    /// The policy, to feed it.
    pub fn get_mut(&mut self) -> &mut dyn BatteryPolicy {
        match self {
            ActivePolicy::ThrustLoss(policy) => policy,
            ActivePolicy::Voltage(policy) => policy,
        }
    }
}
