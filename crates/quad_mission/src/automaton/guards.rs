//! The guards of section 5.4: when the automaton leaves its mode, and for which mode.
//!
//! Notation: theta = `thrust_loss_est`, dT_M the current threshold of eq. (44), d =
//! |Psi_perp| (planar distance to the pad), h = -z (altitude), e = |p - p_r(t_gen)|,
//! j the emergency flag ([`Automaton::emergency`]).
//!
//! The battery predicates `critical`, `low`, `resume`, `cancel` and `ready` come from the
//! return policy ([`crate::policy`], one table per policy there); with the
//! mission disabled only `ready` holds.
//!
//! **Thrust exhausted.** With the mission enabled, whatever the policy, `critical` also
//! holds (and `cancel` does not) once the vehicle has run out of thrust: the controller's
//! command was limited by `thrust_max` while the vehicle was more than `eps_z` below its
//! altitude setpoint ([`AutomatonInput::thrust_exhausted`]). The adaptive law is frozen
//! while the command is limited, so the estimate can no longer rise to dT_M or dT_crit;
//! flying home would need at least the thrust that already fails to hold the altitude, so
//! the vehicle lands where it is (reason [`TransitionReason::ThrustExhausted`]). The flag
//! is latched until a recharge or the next take-off. `eps_z` is the vertical tolerance of
//! Table 1: a sink larger than the take-off tolerance means the altitude is not held.
//!
//! **Thrust reserve** (thrust-loss policy). `critical` also holds, latched in the same way,
//! once the estimate rises so fast that the thrust would run out before a landing in place
//! is complete ([`crate::reserve`], [`crate::policy::BatteryPolicy::reserve_short`], reason
//! [`TransitionReason::ReserveShort`]): a battery draining many times faster than the
//! calibration assumed collapses within seconds of dT_crit, too late to land from there.
//!
//! `complete` is t_gen >= t_end, with t_end = `t_gen_end` (> 0) and/or the duration of an
//! open waypoint route (never when the mission is disabled). At most one mode transition
//! is taken per step, checked in the order written.
//!
//! **Mission macro-mode, q in {-1, 0, 1}** (domains C_-1 (52), C_0 (54), C_1 (43)):
//! 1. `critical`: j := 1 and land in place: to 3 if h > h_a, else to 4
//!    (Guards (q,3), (q,4), second branches).
//! 2. `low` or `complete`: start a safe landing, j = 0, with the entry chosen by position
//!    (Guards (q,2) = C_2, (q,3) = Guard(2,3), (q,4) = Guard(2,4)): to 3 if h > h_a and
//!    d <= r_m; to 4 if h <= h_a and d <= r_t; to 2 otherwise. `return_count` += 1.
//! 3. q = -1: to 1 if e <= R_m (Guard(-1,1) = Guard(0,1)); else to 0 if
//!    |z - z_traj| <= eps_z (Guard(-1,0)).
//! 4. q = 0: to 1 if e <= R_m (Guard(0,1)). Guard(0,-1) is empty.
//! 5. q = 1: to 0 if e >= R_t (Guard(1,0)): t_gen freezes until the vehicle is back
//!    within R_m (hysteresis R_m < R_t).
//!
//! **Safe-landing macro-mode, q in {2, 3}** (domains C_2 (45), C_3 (49)):
//! 1. j = 0 and `critical`: j := 1; q = 2 goes to 3 (h > h_a) or 4; q = 3 stays in 3
//!    (self-edge (3,3)) and descends in place from there.
//! 2. j = 1 and `cancel`: j := 0 (the hysteresis delta_crit of Guard(4,2)/(3,2), whose two
//!    printed branches are identical: the j = 1 branch must read theta <= dT_crit -
//!    delta_crit); from 3 to 2 if d >= r_t, else stay in 3 and finish on the pad.
//! 3. j = 0, the return was for thrust loss (not for `complete`, not a voltage return), and
//!    `resume`: back to the mission (Guards (2,1), (3,1), (2,0), (3,0), hysteresis delta_M):
//!    to 1 if e <= resume_radius, else to 0. `resume_radius` defaults to (R_m + R_t)/2, the
//!    "intermediate value" of the text (see [`MissionParams::resume_radius`]).
//! 4. Position, q = 2 (j = 0 always in 2): to 3 if h > h_a and d <= r_m (Guard(2,3));
//!    to 4 if h <= h_a and d <= r_t (Guard(2,4)).
//! 5. Position, q = 3: j = 1: to 4 if h <= h_a. j = 0: to 2 if d >= r_t (Guard(3,2),
//!    hysteresis r_m < r_t), else to 4 if h <= h_a (Guard(3,4)).
//!
//! **Disarm, q = 4** (domain C_4 (51)): motors off, adaptation frozen, p_d follows the
//! vehicle. On entry ([`super::entry`]): j = 1 and d > r_t (an emergency landing off the
//! pad), the mission ends with status emergency; a return for `complete` ends it with
//! status complete. Otherwise the vehicle waits for the pad: the rising edge of
//! `charge_complete` requests an estimate reset, and take-off (4 -> -1) happens once
//! `charge_complete` has risen since touchdown, is still true, and `ready` holds; j is
//! cleared. With `charge_timeout` > 0, waiting longer without a charge ends the mission
//! (status emergency).
//!
//! Departures from the printed guards, all deliberate:
//! - The paper's edges (4,2), (4,3), (4,0), (4,1) exist because its simulation "hovers at
//!   zero height" after disarming. With motors really off the vehicle cannot move, so
//!   those edges would only chatter with ground-contact noise; q = 4 is left only by
//!   take-off (4,-1) after a recharge (docs/equations.md, correction 12). Guard(4,4) =
//!   Guard(3,4) is the trivial stay.
//! - Guard(3,4) and Guard(4,3) printed j = 0 and j = 1 branches with the same condition;
//!   the j = 1 branch is "h <= h_a" (land in place, no pad distance), consistent with C_3
//!   and C_4 whose second branches ignore d.
//! - Inside the landing macro-mode the domains require dT_M <= theta, but leaving it needs
//!   theta <= dT_M - delta_M (Guards (2,1), (2,0)): the effective domain includes the
//!   hysteresis band, otherwise the automaton would be blocked between the two.
//! - "z >= h_a" is read as altitude h >= h_a (NED).

use serde::{Deserialize, Serialize};

use super::machine::{Mode, TransitionReason};
use super::{Automaton, AutomatonInput, MissionStatus, ReturnReason};
use crate::params::MissionParams;
use crate::policy::ReturnPredicates;

/// Why the vehicle lands in place regardless of the battery predicates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub(super) enum ForcedLanding {
    /// [`AutomatonInput::thrust_exhausted`].
    ThrustExhausted,
    /// The thrust reserve would run out before a landing in place
    /// ([`crate::policy::BatteryPolicy::reserve_short`]).
    ReserveShort,
}

/// A transition the guards call for: the mode to enter, j after it, and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct GuardStep {
    pub to: Mode,
    pub emergency: bool,
    pub reason: TransitionReason,
}

fn step(to: Mode, emergency: bool, reason: TransitionReason) -> Option<GuardStep> {
    Some(GuardStep {
        to,
        emergency,
        reason,
    })
}

/// The geometry the guards compare: the automaton's inputs reduced to distances.
struct Situation {
    /// h = -z, m.
    altitude: f64,
    /// d = |Psi_perp|, m.
    pad_distance: f64,
    /// e = |p - p_r(t_gen)|, m.
    tracking_error: f64,
}

impl Automaton {
    /// The battery predicates of this step: the policy's, overridden by a latched forced
    /// landing (see the module documentation).
    pub(super) fn predicates(&self, theta: f64, dt_m: f64) -> ReturnPredicates {
        let p = &self.params;
        if !p.mission_enabled {
            return ReturnPredicates::MISSION_DISABLED;
        }
        let mut predicates = self.policy.get().predicates(p, theta, dt_m);
        if self.forced_landing.is_some() {
            predicates.critical = true;
            predicates.cancel = false;
        }
        predicates
    }

    /// Latch a forced landing: the thrust is exhausted, or (checked only when it is not)
    /// the policy predicts that the reserve is short. Only with the motors on, the mission
    /// enabled and no landing latched yet.
    pub(super) fn latch_forced_landing(&mut self, inp: &AutomatonInput, theta: f64) {
        if self.forced_landing.is_some() || !self.params.mission_enabled {
            return;
        }
        if inp.thrust_exhausted {
            self.forced_landing = Some(ForcedLanding::ThrustExhausted);
        } else if self
            .policy
            .get()
            .reserve_short(&self.params, theta, -inp.measured.p.z)
        {
            self.forced_landing = Some(ForcedLanding::ReserveShort);
        }
    }

    /// Why the emergency landing starts: the thrust ran out or will, or the battery is
    /// critical.
    fn emergency_reason(&self) -> TransitionReason {
        match self.forced_landing {
            Some(ForcedLanding::ThrustExhausted) => TransitionReason::ThrustExhausted,
            Some(ForcedLanding::ReserveShort) => TransitionReason::ReserveShort,
            None => TransitionReason::Emergency,
        }
    }

    /// t_gen has reached the end of the mission.
    pub(super) fn complete(&self) -> bool {
        self.params.mission_enabled && self.t_end.is_some_and(|te| self.t_gen >= te)
    }

    /// Land in place (j := 1): landing above h_a, disarm at or below it.
    fn land_in_place(&self, s: &Situation) -> Option<GuardStep> {
        let to = if s.altitude > self.params.h_a {
            Mode::Landing
        } else {
            Mode::Disarm
        };
        step(to, true, self.emergency_reason())
    }

    /// Entry into the safe-landing macro-mode with j = 0, by position.
    fn landing_entry(&self, s: &Situation) -> Mode {
        let p = &self.params;
        let pad = p.pad_band();
        if s.altitude > p.h_a {
            if pad.enters(s.pad_distance) {
                Mode::Landing
            } else {
                Mode::LandingApproach
            }
        } else if s.pad_distance <= pad.leave {
            Mode::Disarm
        } else {
            Mode::LandingApproach
        }
    }

    /// The guard evaluation: the transition to take this step, or None to stay.
    pub(super) fn guard(
        &self,
        inp: &AutomatonInput,
        predicates: &ReturnPredicates,
    ) -> Option<GuardStep> {
        let s = Situation {
            altitude: -inp.measured.p.z,
            pad_distance: self.params.psi_perp(&inp.measured.p).norm(),
            tracking_error: (inp.measured.p - inp.reference.p).norm(),
        };
        match self.machine.mode() {
            Mode::TakeOff | Mode::Approach | Mode::Tracking => {
                self.mission_guard(inp, predicates, &s)
            }
            Mode::LandingApproach | Mode::Landing => self.landing_guard(predicates, &s),
            Mode::Disarm => self.disarm_guard(inp, predicates),
        }
    }

    /// Mission macro-mode, q in {-1, 0, 1}.
    fn mission_guard(
        &self,
        inp: &AutomatonInput,
        predicates: &ReturnPredicates,
        s: &Situation,
    ) -> Option<GuardStep> {
        use TransitionReason as R;
        let p = &self.params;
        if predicates.critical {
            return self.land_in_place(s);
        }
        let complete = self.complete();
        if predicates.low || complete {
            let reason = if complete {
                R::MissionComplete
            } else {
                self.policy.get().return_reason()
            };
            return step(self.landing_entry(s), false, reason);
        }
        let tracking = p.tracking_band();
        match self.machine.mode() {
            Mode::TakeOff => {
                if tracking.enters(s.tracking_error) {
                    step(Mode::Tracking, false, R::TrajectoryReached)
                } else if (inp.measured.p.z - p.z_traj).abs() <= p.eps_z {
                    step(Mode::Approach, false, R::TakeOffComplete)
                } else {
                    None
                }
            }
            Mode::Approach => {
                if tracking.enters(s.tracking_error) {
                    step(Mode::Tracking, false, R::TrajectoryReached)
                } else {
                    None
                }
            }
            _ => {
                if tracking.leaves(s.tracking_error) {
                    step(Mode::Approach, false, R::TrackingLost)
                } else {
                    None
                }
            }
        }
    }

    /// Safe-landing macro-mode, q in {2, 3}.
    fn landing_guard(&self, predicates: &ReturnPredicates, s: &Situation) -> Option<GuardStep> {
        use TransitionReason as R;
        let p = &self.params;
        let pad = p.pad_band();
        if !self.emergency && predicates.critical {
            return self.land_in_place(s);
        }
        if self.emergency && predicates.cancel {
            let to = if pad.leaves(s.pad_distance) {
                Mode::LandingApproach
            } else {
                Mode::Landing
            };
            return step(to, false, R::EmergencyCancelled);
        }
        if !self.emergency
            && predicates.resume
            && self.return_reason == Some(ReturnReason::ThrustLoss)
            && !self.complete()
        {
            let to = if s.tracking_error <= p.resume_radius {
                Mode::Tracking
            } else {
                Mode::Approach
            };
            return step(to, false, R::Resume);
        }
        let touchdown = s.altitude <= p.h_a;
        if self.machine.mode() == Mode::LandingApproach {
            if s.altitude > p.h_a && pad.enters(s.pad_distance) {
                step(Mode::Landing, false, R::OverPad)
            } else if touchdown && s.pad_distance <= pad.leave {
                step(Mode::Disarm, false, R::Touchdown)
            } else {
                None
            }
        } else if self.emergency {
            touchdown.then_some(GuardStep {
                to: Mode::Disarm,
                emergency: true,
                reason: R::Touchdown,
            })
        } else if pad.leaves(s.pad_distance) {
            step(Mode::LandingApproach, false, R::LeftPad)
        } else {
            touchdown.then_some(GuardStep {
                to: Mode::Disarm,
                emergency: false,
                reason: R::Touchdown,
            })
        }
    }

    /// Disarm, q = 4: take-off after a recharge while the mission runs.
    fn disarm_guard(
        &self,
        inp: &AutomatonInput,
        predicates: &ReturnPredicates,
    ) -> Option<GuardStep> {
        if self.status != MissionStatus::Running {
            return None;
        }
        if self.charged && inp.measured.charge_complete && predicates.ready {
            step(Mode::TakeOff, false, TransitionReason::Recharged)
        } else {
            None
        }
    }

    /// Waiting on the pad for longer than `charge_timeout` without a charge ends the
    /// mission (status emergency).
    pub(super) fn charge_timed_out(&self) -> bool {
        let p: &MissionParams = &self.params;
        self.machine.mode() == Mode::Disarm
            && self.status == MissionStatus::Running
            && p.charge_timeout > 0.0
            && !self.charged
            && self.machine.dwell() > p.charge_timeout
    }
}
