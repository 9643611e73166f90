//! What the automaton does when a transition is taken and on a recharge, in one place.
//!
//! | event                                   | action                                                        |
//! |-----------------------------------------|---------------------------------------------------------------|
//! | first step                              | take-off point o_xy := the initial position                   |
//! | mission -> safe landing                 | remember why ([`ReturnReason`]); j = 0: `return_count` += 1   |
//! | safe landing -> mission (resume)        | forget the return's reason                                    |
//! | entry into disarm (q = 4)               | time in disarm from 0, no charge yet; mission status (below)  |
//! | take-off after a recharge (4 -> -1)     | o_xy := pad (j was 0) or the landing spot (j was 1), eq. (53); clear the forced landing; the policy's take-off reset; no charge yet |
//! | recharge (rising edge of `charge_complete`) | the policy forgets the old pack; clear the forced landing; in q = 4: charged |
//!
//! Mission status on entry into disarm: an emergency landing (j = 1) farther than r_t from
//! the pad ends the mission with status emergency; the landing of a return for `complete`
//! ends it with status complete.

use nalgebra::Vector2;

use super::guards::GuardStep;
use super::machine::{Mode, Transition, TransitionReason};
use super::{Automaton, AutomatonInput, MissionStatus, ReturnReason};

impl Automaton {
    /// Before the first step's guards: the take-off point is where the vehicle starts.
    pub(super) fn on_first_step(&mut self, inp: &AutomatonInput) {
        self.takeoff_xy = Vector2::new(inp.measured.p.x, inp.measured.p.y);
    }

    /// A fresh pack was reported this step, before the guards.
    pub(super) fn on_recharge(&mut self) {
        self.policy.get_mut().recharged();
        if self.machine.mode() == Mode::Disarm {
            self.charged = true;
        }
        self.forced_landing = None;
    }

    /// Take the transition `next` and run the entry actions of the mode it enters.
    pub(super) fn take(&mut self, next: GuardStep, inp: &AutomatonInput) -> Transition {
        let was_emergency = self.emergency;
        let from = self.machine.switch_to(next.to);
        let to = next.to;
        self.emergency = next.emergency;
        if from.is_mission() && to.is_safe_landing() {
            self.return_reason = Some(match next.reason {
                TransitionReason::MissionComplete => ReturnReason::MissionComplete,
                TransitionReason::VoltageReturn => ReturnReason::Voltage,
                TransitionReason::Emergency
                | TransitionReason::ThrustExhausted
                | TransitionReason::ReserveShort => ReturnReason::Critical,
                _ => ReturnReason::ThrustLoss,
            });
            if !next.emergency {
                self.return_count += 1;
            }
        }
        if to.is_mission() && from.is_safe_landing() {
            self.return_reason = None;
        }
        if to == Mode::Disarm && from != Mode::Disarm {
            self.enter_disarm(inp);
        }
        if from == Mode::Disarm && to == Mode::TakeOff {
            self.enter_take_off(was_emergency, inp);
        }
        Transition {
            from,
            to,
            reason: next.reason,
            emergency: self.emergency,
            t_gen: self.t_gen,
        }
    }

    /// Entry into q = 4 (the time in the mode restarts in [`super::machine::ModeMachine`]).
    fn enter_disarm(&mut self, inp: &AutomatonInput) {
        self.charged = false;
        let pad_distance = self.params.psi_perp(&inp.measured.p).norm();
        if self.emergency && pad_distance > self.params.pad_exit_radius {
            self.status = MissionStatus::Emergency;
        } else if self.return_reason == Some(ReturnReason::MissionComplete) {
            self.status = MissionStatus::Complete;
        }
    }

    /// Entry into q = -1 after a recharge; `was_emergency`: j before the take-off.
    fn enter_take_off(&mut self, was_emergency: bool, inp: &AutomatonInput) {
        self.forced_landing = None;
        self.policy.get_mut().take_off();
        self.takeoff_xy = if was_emergency {
            Vector2::new(inp.measured.p.x, inp.measured.p.y)
        } else {
            self.params.pad()
        };
        self.charged = false;
    }
}
