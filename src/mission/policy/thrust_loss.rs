//! The paper's return policy (section 5.4): the normalized thrust-loss estimate theta
//! against the return threshold dT_M of eq. (44) and the critical loss dT_crit, each with
//! its hysteresis (delta_M, delta_crit); and the thrust reserve of [`crate::mission::reserve`],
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
use crate::mission::automaton::{Hysteresis, TransitionReason};
use crate::mission::params::MissionParams;
use crate::mission::reserve::{descent_time, ThrustReserve};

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
    /// `T_exhaust K < T_down` ([`crate::mission::reserve`]).
    fn reserve_short(&self, params: &MissionParams, theta: f64, altitude: f64) -> bool {
        let landing = params.gains.landing;
        let t_down = descent_time(altitude, params.h_a, landing.k_eps.z, landing.v_m);
        self.reserve.time_to_exhaustion(theta) * params.k_safety < t_down
    }

    fn return_reason(&self) -> TransitionReason {
        TransitionReason::ThrustLossReturn
    }
}
