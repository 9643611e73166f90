//! The paper's return policy (section 5.4): the normalized thrust-loss estimate theta
//! against the return threshold dT_M of eq. (44) and the critical loss dT_crit, each with
//! its hysteresis (delta_M, delta_crit); and the thrust reserve of [`crate::reserve`],
//! which forces a landing in place when the estimate rises so fast that the thrust would
//! run out before that landing is complete.
//!
//! | predicate  | holds when                     |
//! |------------|--------------------------------|
//! | `critical` | theta >= dT_crit               |
//! | `low`      | theta >= dT_M                  |
//! | `resume`   | theta <= dT_M - delta_M        |
//! | `cancel`   | theta <= dT_crit - delta_crit  |
//! | `ready`    | theta <= dT_M - delta_M        |

use serde::{Deserialize, Serialize};

use super::{BatteryPolicy, Observation, ReturnPredicates};
use crate::automaton::{Hysteresis, TransitionReason};
use crate::params::MissionParams;
use crate::reserve::{descent_time, descent_time_bound, ThrustReserve};
use crate::threshold::ThrustLossCurve;

/// The thrust-loss policy; its state is the estimate's rate for the reserve check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThrustLossPolicy {
    /// The rate of the estimate and the time to exhaustion.
    reserve: ThrustReserve,
}

impl ThrustLossPolicy {
    /// `loss_limit`: [`MissionParams::loss_limit`] (`None`: no reserve check).
    pub fn new(loss_limit: Option<f64>) -> Self {
        ThrustLossPolicy {
            reserve: ThrustReserve::new(loss_limit),
        }
    }

    /// The same policy, its reserve check also predicting along the calibrated loss curve
    /// dT_fun ([`crate::reserve`]).
    pub fn with_loss_curve(mut self, curve: ThrustLossCurve) -> Self {
        self.reserve = self.reserve.with_curve(curve);
        self
    }

    /// The rate of the estimate and the time to exhaustion.
    pub fn reserve(&self) -> &ThrustReserve {
        &self.reserve
    }
}

/// The return band of eq. (44): left (return) at theta >= dT_M, entered (resume, take
/// off) at theta <= dT_M - delta_M.
fn return_band(params: &MissionParams, dt_m: f64) -> Hysteresis {
    Hysteresis {
        enter: dt_m - params.delta_m,
        leave: dt_m,
    }
}

/// The emergency band: left (land in place) at theta >= dT_crit, entered (cancel the
/// emergency) at theta <= dT_crit - delta_crit.
fn critical_band(params: &MissionParams) -> Hysteresis {
    Hysteresis {
        enter: params.dt_crit - params.delta_crit,
        leave: params.dt_crit,
    }
}

impl BatteryPolicy for ThrustLossPolicy {
    /// The reserve learns the estimate's rate while the motors are on, except in the step
    /// a recharge is reported.
    fn observe(&mut self, _params: &MissionParams, obs: &Observation, h: f64) {
        if !obs.recharged && obs.armed {
            self.reserve.update(obs.theta, obs.on_ground, h);
        }
    }

    fn recharged(&mut self) {
        self.reserve.reset();
    }

    fn take_off(&mut self) {
        self.reserve.reset();
    }

    fn predicates(&self, params: &MissionParams, theta: f64, dt_m: f64) -> ReturnPredicates {
        let ret = return_band(params, dt_m);
        let crit = critical_band(params);
        ReturnPredicates {
            critical: crit.leaves(theta),
            low: ret.leaves(theta),
            resume: ret.enters(theta),
            cancel: crit.enters(theta),
            ready: ret.enters(theta),
        }
    }

    /// At the estimate's current rate the thrust runs out before a landing in place from
    /// `altitude` would be complete, with the safety factor K of eq. (44):
    /// `T_exhaust K < T_down` ([`crate::reserve`]).
    ///
    /// The exact descent time is computed only when the reserve may be short: not without a
    /// prediction (`T_exhaust` infinite: no thrust limit, or still settling after lift-off),
    /// and not while `T_exhaust K` is above [`descent_time_bound`] (with a margin far above
    /// the rounding of either), so the answer is the exact comparison's.
    fn reserve_short(&self, params: &MissionParams, theta: f64, altitude: f64) -> bool {
        let t_exhaust = self.reserve.time_to_exhaustion(theta);
        if t_exhaust == f64::INFINITY {
            return false;
        }
        let landing = params.gains.landing;
        let (h_a, k, v_m) = (params.h_a, landing.k_eps.z, landing.v_m);
        let budget = t_exhaust * params.k_safety;
        if budget >= descent_time_bound(altitude, h_a, k, v_m) * (1.0 + 1e-9) {
            return false;
        }
        budget < descent_time(altitude, h_a, k, v_m)
    }

    fn return_reason(&self) -> TransitionReason {
        TransitionReason::ThrustLossReturn
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn observation(theta: f64, armed: bool, recharged: bool) -> Observation {
        Observation {
            theta,
            voltage: 0.0,
            on_ground: false,
            armed,
            recharged,
        }
    }

    #[test]
    fn predicates_at_the_thresholds_of_eq_44_and_dt_crit() {
        let p = MissionParams::default();
        let policy = ThrustLossPolicy::new(None);
        let dt_m = 0.18;
        let at = |theta: f64| policy.predicates(&p, theta, dt_m);
        assert!(at(dt_m).low && !at(dt_m - 1e-9).low);
        let resume = dt_m - p.delta_m;
        assert!(at(resume).resume && at(resume).ready);
        assert!(!at(resume + 1e-9).resume && !at(resume + 1e-9).ready);
        assert!(at(p.dt_crit).critical && !at(p.dt_crit - 1e-9).critical);
        let cancel = p.dt_crit - p.delta_crit;
        assert!(at(cancel).cancel && !at(cancel + 1e-9).cancel);
    }

    #[test]
    fn the_reserve_learns_only_with_the_motors_on_and_not_in_a_recharge_step() {
        let p = MissionParams::default();
        let mut policy = ThrustLossPolicy::new(Some(0.5));
        let h = 0.01;
        for k in 0..100 {
            policy.observe(&p, &observation(0.01 * k as f64, false, false), h);
        }
        assert_eq!(policy.reserve().rate(), 0.0, "disarmed: nothing learnt");
        policy.observe(&p, &observation(0.1, true, false), h);
        policy.observe(&p, &observation(0.2, true, true), h);
        assert_eq!(policy.reserve().rate(), 0.0, "the recharge step is skipped");
        policy.observe(&p, &observation(0.3, true, false), h);
        assert!(policy.reserve().rate() > 0.0);
        policy.recharged();
        assert_eq!(policy.reserve().rate(), 0.0);
    }
}
