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
use crate::automaton::TransitionReason;
use crate::params::MissionParams;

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

#[cfg(test)]
mod tests {
    use super::*;

    fn observation(voltage: f64) -> Observation {
        Observation {
            theta: 0.0,
            voltage,
            on_ground: false,
            armed: true,
            recharged: false,
        }
    }

    #[test]
    fn filter_starts_at_the_first_measurement_and_a_recharge_empties_it() {
        let p = MissionParams::default();
        let mut policy = VoltagePolicy::new();
        assert!(!policy.predicates(&p, 0.0, 0.0).low, "no measurement yet");
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            policy.observe(&p, &observation(bad), 0.01);
        }
        assert_eq!(policy.voltage_filtered(), None);
        policy.observe(&p, &observation(15.0), 0.01);
        assert_eq!(policy.voltage_filtered(), Some(15.0));
        // One step of the first-order filter towards 13.0 V with tau = 1 s.
        policy.observe(&p, &observation(13.0), 0.01);
        let expected = 15.0 + 0.01 / (1.0 + 0.01) * (13.0 - 15.0);
        assert_eq!(policy.voltage_filtered(), Some(expected));
        policy.recharged();
        assert_eq!(policy.voltage_filtered(), None);
    }

    #[test]
    fn predicates_against_the_return_and_critical_voltages() {
        let p = MissionParams {
            voltage_filter_tau: 0.0,
            ..MissionParams::default()
        };
        let mut policy = VoltagePolicy::new();
        let mut at = |u: f64| {
            policy.observe(&p, &observation(u), 0.01);
            policy.predicates(&p, 0.0, 0.0)
        };
        let above = at(p.voltage_return);
        assert!(!above.low && !above.critical && above.ready);
        let low = at(p.voltage_return - 0.01);
        assert!(low.low && !low.critical && !low.resume);
        let critical = at(p.voltage_critical - 0.01);
        assert!(critical.critical && !critical.cancel);
    }
}
