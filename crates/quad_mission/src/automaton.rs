//! The hybrid automaton of section 5.4: modes q in {-1, 0, 1, 2, 3, 4}, the emergency
//! flag j, generalized time t_gen (eq. 36).
//!
//! [`Automaton::update`] runs one step in this order: the recharge event and the return
//! policy's observation of the measurements, the forced-landing latch, the battery
//! predicates, at most one transition with its entry actions, the mode's setpoint target,
//! and the advance of t_gen (only in q = 1, eq. 36). The pieces:
//!
//! - [`machine`]: the modes, the edges E, hysteresis bands, the time in the mode and the
//!   transition log. The mechanism, no paper-specific decision.
//! - [`guards`]: when a transition is taken (the corrected guard logic of section 5.4,
//!   written out in its module documentation).
//! - [`entry`]: what a transition and a recharge do (take-off point, disarm, the mission
//!   status, the policy's resets).
//! - [`target`]: the setpoint error each mode hands the setpoint generator (48, 50, 53,
//!   54, 38-39).
//! - [`crate::policy`]: the return policies that judge the battery.
//!
//! Every transition is checked against [`ALLOWED_EDGES`] (debug assertion) and reported in
//! [`AutomatonOutput::transitions`] with its reason.

pub mod entry;
pub mod guards;
pub mod machine;
pub mod target;

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::params::{MissionParams, ModeGains};
use super::policy::{ActivePolicy, Observation};
use super::threshold::ThrustLossCurve;
use super::trajectory::RefPoint;
use guards::ForcedLanding;
pub use machine::{
    is_allowed_edge, Hysteresis, Mode, ModeMachine, Transition, TransitionReason, ALLOWED_EDGES,
    TAKEOFF_EDGE,
};
pub use target::SetpointTarget;

type V3 = Vector3<f64>;

quad_core::code_table! {
    /// Overall state of the mission: the `mission_status` output.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
    pub enum MissionStatus ("mission_status") {
        /// The mission goes on.
        Running = 0 => "running",
        /// `t_gen_end` (or the end of an open route) reached and landed on the pad.
        Complete = 1 => "complete",
        /// Emergency landing off the pad, or no charge on the pad within `charge_timeout`.
        Emergency = 2 => "emergency",
    }
}

/// Why the current safe landing was started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ReturnReason {
    /// theta >= dT_M.
    ThrustLoss,
    /// Filtered voltage below `voltage_return`.
    Voltage,
    /// t_gen reached t_end.
    MissionComplete,
    /// Critical loss / voltage (j = 1 from the mission macro-mode).
    Critical,
}

/// The vehicle's measurements for one step (the QuadController inputs the mission uses).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MissionInputs {
    /// Measured position, NED, m.
    pub p: V3,
    /// Measured velocity, NED, m/s.
    pub v: V3,
    /// Normalized estimated thrust loss theta (controller output of the previous step).
    pub thrust_loss_est: f64,
    /// Resting on the ground.
    pub on_ground: bool,
    /// Battery restored on the pad (until the next take-off).
    pub charge_complete: bool,
    /// Loaded battery voltage, V (<= 0 or non-finite: no measurement).
    pub voltage: f64,
    /// The controller's last thrust command was limited by `thrust_max`.
    pub thrust_saturated: bool,
}

/// Inputs of one update: the measurements, and what the manager derives for this step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AutomatonInput {
    /// The measurements.
    pub measured: MissionInputs,
    /// The current dT_M of eq. (44) (non-finite: dT_M_max is used).
    pub dt_m: f64,
    /// The reference at the current t_gen ([`Automaton::t_gen`]).
    pub reference: RefPoint,
    /// The vehicle has run out of thrust: the last command was limited by `thrust_max`
    /// and the vehicle is more than `eps_z` below its altitude setpoint (see
    /// [`super::MissionManager::step`]).
    pub thrust_exhausted: bool,
}

/// Outputs of one update.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AutomatonOutput {
    /// Mode after this step's transition.
    pub mode: Mode,
    /// The emergency flag j.
    pub emergency: bool,
    /// t_gen of the reference used this step (before it advances).
    pub t_gen: f64,
    /// Motors on (false in q = 4).
    pub armed: bool,
    /// Setpoint law inputs for the mode.
    pub target: SetpointTarget,
    /// v_M and K_eps of the mode.
    pub gains: ModeGains,
    /// Freeze the adaptive law (disarmed or on the ground: no thrust to learn from).
    pub freeze_adaptation: bool,
    /// Reset the estimate (rising edge of `charge_complete`).
    pub reset_estimate: bool,
    /// Mission status.
    pub mission_status: MissionStatus,
    /// Safe returns started (entries into the landing macro-mode with j = 0).
    pub return_count: u32,
    /// Transitions taken this step (0 or 1 with the current logic).
    pub transitions: Vec<Transition>,
}

/// The hybrid automaton. See the module documentation for the order of a step, and
/// [`guards`] for the logic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Automaton {
    params: MissionParams,
    /// The effective end of the mission in generalized time, if any.
    t_end: Option<f64>,
    /// The mode q, the time in it, the transitions taken.
    machine: ModeMachine,
    /// The emergency flag j of section 5.4 (land in place; eqs. 50, 53): set by a
    /// critical battery or a forced landing, cleared by a cancel or the take-off.
    emergency: bool,
    /// t_gen (eq. 36): the reference's time, advancing only while tracking.
    t_gen: f64,
    status: MissionStatus,
    return_count: u32,
    /// Why the current safe landing started (`None` in the mission macro-mode).
    return_reason: Option<ReturnReason>,
    /// o_xy of eq. (53): the planar point take-off climbs above.
    takeoff_xy: Vector2<f64>,
    /// `charge_complete` of the previous step (for its rising edge).
    charge_prev: bool,
    /// `charge_complete` has risen since the last touchdown.
    charged: bool,
    /// The last finite thrust-loss estimate.
    last_theta: f64,
    /// Why the vehicle must land in place whatever the estimate does next, latched until a
    /// recharge or the next take-off.
    forced_landing: Option<ForcedLanding>,
    /// The return policy and what it has learnt.
    policy: ActivePolicy,
    /// The first step has set the take-off point.
    initialized: bool,
}

impl Automaton {
    /// A new automaton in take-off (q = -1, j = 0, t_gen = 0). `route_duration` is
    /// [`super::Trajectory::duration`] (an open route ends the mission like `t_gen_end`).
    /// The parameters should have passed [`MissionParams::validate`].
    pub fn new(params: MissionParams, route_duration: Option<f64>) -> Self {
        let user_end = (params.t_gen_end > 0.0).then_some(params.t_gen_end);
        let t_end = match (user_end, route_duration) {
            (Some(user), Some(route)) => Some(user.min(route)),
            (user, route) => user.or(route),
        };
        let policy = ActivePolicy::new(&params);
        Automaton {
            params,
            t_end,
            machine: ModeMachine::new(Mode::TakeOff),
            emergency: false,
            t_gen: 0.0,
            status: MissionStatus::Running,
            return_count: 0,
            return_reason: None,
            takeoff_xy: Vector2::zeros(),
            charge_prev: false,
            charged: false,
            last_theta: 0.0,
            forced_landing: None,
            policy,
            initialized: false,
        }
    }

    /// Current mode.
    pub fn mode(&self) -> Mode {
        self.machine.mode()
    }

    /// The emergency flag j.
    pub fn emergency(&self) -> bool {
        self.emergency
    }

    /// The generalized time at which the next update's reference must be sampled.
    pub fn t_gen(&self) -> f64 {
        self.t_gen
    }

    /// Mission status.
    pub fn status(&self) -> MissionStatus {
        self.status
    }

    /// Safe returns started.
    pub fn return_count(&self) -> u32 {
        self.return_count
    }

    /// All transitions taken since the start.
    pub fn switch_count(&self) -> u64 {
        self.machine.switch_count()
    }

    /// The parameters.
    pub fn params(&self) -> &MissionParams {
        &self.params
    }

    /// The effective end of the mission in generalized time, if any.
    pub fn t_end(&self) -> Option<f64> {
        self.t_end
    }

    /// The same automaton, the thrust-loss policy's reserve check also predicting along
    /// the calibrated loss curve dT_fun ([`crate::reserve`]); other policies keep no
    /// reserve.
    pub fn with_loss_curve(mut self, curve: ThrustLossCurve) -> Self {
        if let ActivePolicy::ThrustLoss(policy) = self.policy {
            self.policy = ActivePolicy::ThrustLoss(policy.with_loss_curve(curve));
        }
        self
    }

    /// The filtered voltage used by the voltage policy, if a measurement arrived.
    pub fn voltage_filtered(&self) -> Option<f64> {
        self.policy.get().voltage_filtered()
    }

    /// One step of length `h` (s): evaluate the guards with `inp`, take at most one
    /// transition, and return the mode's outputs. t_gen advances by `h` afterwards when the
    /// (new) mode is tracking.
    pub fn update(&mut self, inp: &AutomatonInput, h: f64) -> AutomatonOutput {
        if !self.initialized {
            self.on_first_step(inp);
            self.initialized = true;
        }
        let theta = if inp.measured.thrust_loss_est.is_finite() {
            self.last_theta = inp.measured.thrust_loss_est;
            inp.measured.thrust_loss_est
        } else {
            self.last_theta
        };
        let dt_m = if inp.dt_m.is_finite() {
            inp.dt_m
        } else {
            self.params.dt_m_max
        };
        let recharged = inp.measured.charge_complete && !self.charge_prev;
        self.charge_prev = inp.measured.charge_complete;
        let armed = self.machine.mode() != Mode::Disarm;
        if recharged {
            self.on_recharge();
        }
        let observation = Observation {
            theta,
            voltage: inp.measured.voltage,
            on_ground: inp.measured.on_ground,
            armed,
            recharged,
        };
        self.policy.get_mut().observe(&self.params, &observation, h);
        if !recharged && armed {
            self.latch_forced_landing(inp, theta);
        }
        let predicates = self.predicates(theta, dt_m);

        let mut transitions = Vec::new();
        if let Some(next) = self.guard(inp, &predicates) {
            transitions.push(self.take(next, inp));
        }
        self.machine.advance(h);
        if self.charge_timed_out() {
            self.status = MissionStatus::Emergency;
        }

        let mode = self.machine.mode();
        let target = target::mode_target(&self.params, mode, self.emergency, &self.takeoff_xy, inp);
        let t_gen_used = self.t_gen;
        if mode == Mode::Tracking {
            self.t_gen += h;
            if let Some(te) = self.t_end {
                if self.params.mission_enabled && self.t_gen > te {
                    self.t_gen = te;
                }
            }
        }
        AutomatonOutput {
            mode,
            emergency: self.emergency,
            t_gen: t_gen_used,
            armed: mode != Mode::Disarm,
            target,
            gains: self.params.gains.get(mode),
            freeze_adaptation: mode == Mode::Disarm || inp.measured.on_ground,
            reset_estimate: recharged,
            mission_status: self.status,
            return_count: self.return_count,
            transitions,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(p: V3, theta: f64) -> AutomatonInput {
        AutomatonInput {
            measured: MissionInputs {
                p,
                v: V3::zeros(),
                thrust_loss_est: theta,
                on_ground: p.z >= 0.0,
                charge_complete: false,
                voltage: 0.0,
                thrust_saturated: false,
            },
            dt_m: 0.20,
            reference: RefPoint::at_rest(V3::new(2.0, 0.0, -1.5)),
            thrust_exhausted: false,
        }
    }

    #[test]
    fn guards_by_hand() {
        let params = MissionParams::default();
        let mut automaton = Automaton::new(params, None);
        // Take-off: climbing, not yet within eps_z.
        let out = automaton.update(&input(V3::new(0.0, 0.0, -1.0), 0.0), 0.01);
        assert_eq!(out.mode, Mode::TakeOff);
        assert!(out.armed && out.transitions.is_empty());
        assert!((out.target.eps - V3::new(0.0, 0.0, 0.5)).norm() < 1e-12);
        // Within eps_z: approach.
        let out = automaton.update(&input(V3::new(0.0, 0.0, -1.45), 0.0), 0.01);
        assert_eq!(out.mode, Mode::Approach);
        assert_eq!(out.transitions[0].reason, TransitionReason::TakeOffComplete);
        // Within R_m of p_r: tracking; t_gen starts.
        let out = automaton.update(&input(V3::new(1.95, 0.0, -1.5), 0.0), 0.01);
        assert_eq!(out.mode, Mode::Tracking);
        assert_eq!(out.t_gen, 0.0);
        assert!((automaton.t_gen() - 0.01).abs() < 1e-15);
        // 0.10 away: inside R_t, stays.
        let out = automaton.update(&input(V3::new(1.9, 0.0, -1.5), 0.1), 0.01);
        assert_eq!(out.mode, Mode::Tracking);
        // Beyond R_t: approach, t_gen frozen.
        let out = automaton.update(&input(V3::new(1.85, 0.0, -1.5), 0.1), 0.01);
        assert_eq!(out.mode, Mode::Approach);
        let tg = automaton.t_gen();
        automaton.update(&input(V3::new(1.9, 0.0, -1.5), 0.1), 0.01);
        assert_eq!(automaton.t_gen(), tg);
        assert_eq!(automaton.mode(), Mode::Approach, "0.10 > R_m: no re-entry");
        automaton.update(&input(V3::new(1.95, 0.0, -1.5), 0.1), 0.01);
        assert_eq!(automaton.mode(), Mode::Tracking);
        // theta >= dT_M far from the pad: landing approach, return counted.
        let out = automaton.update(&input(V3::new(1.95, 0.0, -1.5), 0.2), 0.01);
        assert_eq!(out.mode, Mode::LandingApproach);
        assert_eq!(out.return_count, 1);
        assert_eq!(out.target.eps, V3::new(1.95, 0.0, 0.0));
        assert_eq!(out.target.v_r, V3::zeros());
        // Small dip (noise) below dT_M: stays in landing (hysteresis delta_M).
        let out = automaton.update(&input(V3::new(1.0, 0.0, -1.5), 0.17), 0.01);
        assert_eq!(out.mode, Mode::LandingApproach);
        // Between r_m and r_t: still approaching.
        automaton.update(&input(V3::new(0.2, 0.0, -1.5), 0.2), 0.01);
        assert_eq!(automaton.mode(), Mode::LandingApproach);
        automaton.update(&input(V3::new(0.14, 0.0, -1.5), 0.2), 0.01);
        assert_eq!(automaton.mode(), Mode::Landing);
        // Drift to 0.2 (< r_t): stays landing; 0.26: back to approach.
        automaton.update(&input(V3::new(0.2, 0.0, -1.0), 0.2), 0.01);
        assert_eq!(automaton.mode(), Mode::Landing);
        automaton.update(&input(V3::new(0.26, 0.0, -1.0), 0.2), 0.01);
        assert_eq!(automaton.mode(), Mode::LandingApproach);
        automaton.update(&input(V3::new(0.1, 0.0, -1.0), 0.2), 0.01);
        assert_eq!(automaton.mode(), Mode::Landing);
        // Touchdown.
        let out = automaton.update(&input(V3::new(0.1, 0.0, -0.04), 0.2), 0.01);
        assert_eq!(out.mode, Mode::Disarm);
        assert!(!out.armed && out.freeze_adaptation);
        // Charge: rising edge -> reset request; next step with the reset estimate: take-off.
        let mut inp = input(V3::new(0.1, 0.0, 0.0), 0.2);
        inp.measured.charge_complete = true;
        let out = automaton.update(&inp, 0.01);
        assert!(out.reset_estimate);
        assert_eq!(out.mode, Mode::Disarm);
        inp.measured.thrust_loss_est = 0.16; // > dT_M - delta_M: wait
        let out = automaton.update(&inp, 0.01);
        assert!(!out.reset_estimate);
        assert_eq!(out.mode, Mode::Disarm);
        inp.measured.thrust_loss_est = 0.0;
        let out = automaton.update(&inp, 0.01);
        assert_eq!(out.mode, Mode::TakeOff);
        assert_eq!(out.transitions[0].reason, TransitionReason::Recharged);
        // Take-off goes above the pad: eps_xy = p - pad.
        assert_eq!(out.target.eps.x, 0.1);
    }

    #[test]
    fn resume_from_landing_uses_the_resume_radius() {
        let mut automaton = Automaton::new(MissionParams::default(), None);
        automaton.update(&input(V3::new(1.95, 0.0, -1.5), 0.0), 0.01); // -1 -> 1 directly
        assert_eq!(automaton.mode(), Mode::Tracking);
        automaton.update(&input(V3::new(1.95, 0.0, -1.5), 0.21), 0.01);
        assert_eq!(automaton.mode(), Mode::LandingApproach);
        // Estimate falls to dT_M - delta_M at 0.09 from p_r (< resume radius 0.10).
        let out = automaton.update(&input(V3::new(1.91, 0.0, -1.5), 0.15), 0.01);
        assert_eq!(out.mode, Mode::Tracking);
        assert_eq!(out.transitions[0].reason, TransitionReason::Resume);
        automaton.update(&input(V3::new(1.95, 0.0, -1.5), 0.21), 0.01);
        let out = automaton.update(&input(V3::new(1.8, 0.0, -1.5), 0.15), 0.01);
        assert_eq!(out.mode, Mode::Approach);
    }

    #[test]
    fn emergency_and_its_hysteresis() {
        let mut automaton = Automaton::new(MissionParams::default(), None);
        automaton.update(&input(V3::new(1.95, 0.0, -1.5), 0.0), 0.01);
        // Critical directly from tracking: land in place.
        let out = automaton.update(&input(V3::new(1.95, 0.0, -1.5), 0.36), 0.01);
        assert_eq!(out.mode, Mode::Landing);
        assert!(out.emergency);
        assert_eq!(out.target.eps, V3::new(0.0, 0.0, -1.5));
        assert_eq!(out.return_count, 0);
        // Just below dT_crit: stays in emergency (delta_crit).
        let out = automaton.update(&input(V3::new(1.95, 0.0, -1.2), 0.33), 0.01);
        assert!(out.emergency && out.mode == Mode::Landing);
        // Below dT_crit - delta_crit: cancelled, off the pad: landing approach.
        let out = automaton.update(&input(V3::new(1.95, 0.0, -1.2), 0.31), 0.01);
        assert!(!out.emergency);
        assert_eq!(out.mode, Mode::LandingApproach);
        // Again critical in landing approach: landing in place.
        let out = automaton.update(&input(V3::new(1.5, 0.0, -1.2), 0.4), 0.01);
        assert!(out.emergency && out.mode == Mode::Landing);
        let out = automaton.update(&input(V3::new(1.5, 0.0, -0.03), 0.4), 0.01);
        assert_eq!(out.mode, Mode::Disarm);
        assert_eq!(out.mission_status, MissionStatus::Emergency);
        // Terminal: a charge (impossible off the pad anyway) does not restart it.
        let mut inp = input(V3::new(1.5, 0.0, 0.0), 0.0);
        inp.measured.charge_complete = true;
        for _ in 0..3 {
            let out = automaton.update(&inp, 0.01);
            assert_eq!(out.mode, Mode::Disarm);
            assert_eq!(out.mission_status, MissionStatus::Emergency);
        }
    }

    #[test]
    fn exhausted_thrust_lands_in_place_and_stays_latched() {
        let mut automaton = Automaton::new(MissionParams::default(), None);
        automaton.update(&input(V3::new(1.95, 0.0, -1.5), 0.0), 0.01);
        assert_eq!(automaton.mode(), Mode::Tracking);
        // The estimate is frozen below every threshold, but the thrust is exhausted.
        let mut inp = input(V3::new(1.95, 0.0, -1.3), 0.12);
        inp.thrust_exhausted = true;
        let out = automaton.update(&inp, 0.01);
        assert_eq!(out.mode, Mode::Landing);
        assert!(out.emergency);
        assert_eq!(out.transitions[0].reason, TransitionReason::ThrustExhausted);
        assert_eq!(out.target.eps, V3::new(0.0, 0.0, -1.3), "straight down");
        assert_eq!(out.return_count, 0);
        // Descending relieves the limit; the low estimate must not cancel the emergency
        // (flying home would need the thrust that ran out).
        for k in 0..100 {
            let out = automaton.update(
                &input(V3::new(1.95, 0.0, -1.2 + 0.01 * k as f64), 0.12),
                0.01,
            );
            assert!(
                out.emergency && out.mode == Mode::Landing,
                "cancelled at step {k}"
            );
        }
        let out = automaton.update(&input(V3::new(1.95, 0.0, -0.04), 0.12), 0.01);
        assert_eq!(out.mode, Mode::Disarm);
        assert_eq!(out.mission_status, MissionStatus::Emergency, "off the pad");
    }

    #[test]
    fn exhausted_thrust_is_cleared_by_a_recharge() {
        let mut automaton = Automaton::new(MissionParams::default(), None);
        automaton.update(&input(V3::new(1.95, 0.0, -1.5), 0.0), 0.01);
        // Exhausted over the pad: lands on it, recharges, and flies again.
        let mut inp = input(V3::new(0.05, 0.0, -1.4), 0.12);
        inp.thrust_exhausted = true;
        automaton.update(&inp, 0.01);
        assert!(automaton.emergency());
        automaton.update(&input(V3::new(0.05, 0.0, -0.03), 0.12), 0.01);
        assert_eq!(automaton.mode(), Mode::Disarm);
        assert_eq!(automaton.status(), MissionStatus::Running, "on the pad");
        let mut charged = input(V3::new(0.05, 0.0, 0.0), 0.12);
        charged.measured.charge_complete = true;
        automaton.update(&charged, 0.01);
        charged.measured.thrust_loss_est = 0.0;
        let out = automaton.update(&charged, 0.01);
        assert_eq!(out.mode, Mode::TakeOff);
        assert!(!out.emergency);
        // Flying again with a low estimate: no emergency carried over.
        let out = automaton.update(&input(V3::new(0.05, 0.0, -1.0), 0.0), 0.01);
        assert_eq!(out.mode, Mode::TakeOff);
        assert!(!out.emergency);
    }

    #[test]
    fn exhausted_thrust_is_ignored_with_the_mission_disabled() {
        let params = MissionParams {
            mission_enabled: false,
            ..MissionParams::default()
        };
        let mut automaton = Automaton::new(params, None);
        automaton.update(&input(V3::new(1.95, 0.0, -1.5), 0.0), 0.01);
        let mut inp = input(V3::new(1.95, 0.0, -1.5), 0.12);
        inp.thrust_exhausted = true;
        let out = automaton.update(&inp, 0.01);
        assert_eq!(out.mode, Mode::Tracking);
        assert!(!out.emergency);
    }

    #[test]
    fn serde_round_trip_resumes_identically() {
        let mut automaton = Automaton::new(MissionParams::default(), None);
        automaton.update(&input(V3::new(1.95, 0.0, -1.5), 0.0), 0.01);
        let bytes = bincode::serialize(&automaton).unwrap();
        let mut restored: Automaton = bincode::deserialize(&bytes).unwrap();
        assert_eq!(automaton, restored);
        for k in 0..50 {
            let inp = input(V3::new(1.95 - 0.01 * k as f64, 0.0, -1.5), 0.004 * k as f64);
            assert_eq!(automaton.update(&inp, 0.01), restored.update(&inp, 0.01));
        }
    }
}
