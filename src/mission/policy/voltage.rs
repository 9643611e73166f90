//! A PX4-like return policy on the loaded battery voltage U_L, low-pass filtered with the
//! time constant `voltage_filter_tau` (load steps in manoeuvres sag the voltage briefly).
//!
//! | predicate  | holds when                                    |
//! |------------|-----------------------------------------------|
//! | `critical` | U < `voltage_critical`                        |
//! | `low`      | U < `voltage_return`                          |
//! | `resume`   | never (a voltage return is latched, as PX4)   |
//! | `cancel`   | never (latched)                               |
//! | `ready`    | always (a recharged pack is fresh)            |
//!
//! Before the first measurement neither `critical` nor `low` holds. A recharge empties
//! the filter, so the old pack's voltage does not reach the take-off decision.

use serde::{Deserialize, Serialize};

use super::{BatteryPolicy, Observation, ReturnPredicates};
use crate::mission::automaton::TransitionReason;
use crate::mission::params::MissionParams;

/// The voltage policy; its state is the filtered voltage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VoltagePolicy {
    /// The filtered loaded voltage, V; `None` until a measurement arrives.
    filtered: Option<f64>,
}

impl VoltagePolicy {
    /// No measurement yet.
    pub fn new() -> Self {
        VoltagePolicy { filtered: None }
    }
}

impl Default for VoltagePolicy {
    fn default() -> Self {
        Self::new()
    }
}

impl BatteryPolicy for VoltagePolicy {
    /// First-order filter `U += h / (tau + h) (U_L - U)`, started at the first valid
    /// measurement; `tau = 0` passes the measurement through.
    fn observe(&mut self, params: &MissionParams, obs: &Observation, h: f64) {
        let measured = obs.voltage;
        if !(measured.is_finite() && measured > 0.0) {
            return;
        }
        let tau = params.voltage_filter_tau;
        self.filtered = Some(match self.filtered {
            None => measured,
            Some(u) if tau > 0.0 => u + h / (tau + h) * (measured - u),
            Some(_) => measured,
        });
    }

    fn recharged(&mut self) {
        self.filtered = None;
    }

    fn predicates(&self, params: &MissionParams, _theta: f64, _dt_m: f64) -> ReturnPredicates {
        let (critical, low) = match self.filtered {
            Some(u) => (u < params.voltage_critical, u < params.voltage_return),
            None => (false, false),
        };
        ReturnPredicates {
            critical,
            low,
            resume: false,
            cancel: false,
            ready: true,
        }
    }

    fn return_reason(&self) -> TransitionReason {
        TransitionReason::VoltageReturn
    }

    fn voltage_filtered(&self) -> Option<f64> {
        self.filtered
    }
}
