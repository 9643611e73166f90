//! The hybrid automaton of section 5.4: modes q in {-1, 0, 1, 2, 3, 4}, emergency flag j,
//! generalized time t_gen (eq. 36).
//!
//! | q  | mode                | error eps (setpoint law 40-41)                 | v_r, a_r |
//! |----|---------------------|-------------------------------------------------|----------|
//! | -1 | take-off            | `[p_xy - o_xy, z - z_traj]` (53)                | 0        |
//! | 0  | trajectory approach | `p - p_r(t_gen)` (54)                           | 0        |
//! | 1  | trajectory tracking | `p - p_r(t_gen)`, eps_dot = `v - v_r` (38, 39)  | v_r, a_r |
//! | 2  | landing approach    | `[Psi_perp, 0]` (48)                            | 0        |
//! | 3  | landing             | `[Psi_perp, z]` (j = 0), `[0, 0, z]` (j = 1) (50) | 0      |
//! | 4  | disarm (motors off) | as landing                                      | 0        |
//!
//! `o_xy` is the take-off origin: the pad after a nominal landing (53, j = 0), the landing
//! spot after an emergency landing (53, j = 1), and the initial position at the very first
//! take-off. Outside tracking eps_dot is the time derivative of eps (v on the controlled
//! axes, 0 on an axis whose error is identically 0); the paper writes eps_dot = v, which
//! differs only on those axes. t_gen advances only in q = 1 (eq. 36).
//!
//! # Corrected guard logic
//!
//! Notation: theta = `thrust_loss_est`, dT_M the current threshold of eq. (44), d =
//! |Psi_perp| (planar distance to the pad), h = -z (altitude), e = |p - p_r(t_gen)|.
//!
//! The battery predicates depend on the policy:
//!
//! | predicate  | thrust_loss (paper)        | voltage (PX4-like, filtered U_L) | mission disabled |
//! |------------|----------------------------|----------------------------------|------------------|
//! | `critical` | theta >= dT_crit           | U < voltage_critical             | never            |
//! | `low`      | theta >= dT_M              | U < voltage_return               | never            |
//! | `resume`   | theta <= dT_M - delta_M    | never (latched, as PX4)          | -                |
//! | `cancel`   | theta <= dT_crit - delta_crit | never (latched)               | -                |
//! | `ready`    | theta <= dT_M - delta_M    | always (fresh pack)              | -                |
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
//! is complete ([`super::reserve`], reason [`TransitionReason::ReserveShort`]): a battery
//! draining many times faster than the calibration assumed collapses within seconds of
//! dT_crit, too late to land from there.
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
//!    (self-edge (3,3)) and now descends in place.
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
//! vehicle. On entry: j = 1 and d > r_t (an emergency landing off the pad), the mission ends
//! with status emergency; a return for `complete` ends it with status complete. Otherwise
//! the vehicle waits for the pad: the rising edge of `charge_complete` requests an estimate
//! reset, and take-off (4 -> -1) happens once `charge_complete` has risen since touchdown,
//! is still true, and `ready` holds; j is cleared. With `charge_timeout` > 0, waiting longer
//! without a charge ends the mission (status emergency).
//!
//! Departures from the printed guards, all deliberate:
//! - The paper's edges (4,2), (4,3), (4,0), (4,1) exist because its simulation "hovers at
//!   zero height" after disarming. With motors really off the vehicle cannot move, so
//!   those edges would only chatter with ground-contact noise; q = 4 is left only by
//!   take-off (4,-1) after a recharge (docs/equations.md, correction 12). Guard(4,4) = Guard(3,4) is the
//!   trivial stay.
//! - Guard(3,4) and Guard(4,3) printed j = 0 and j = 1 branches with the same condition;
//!   the j = 1 branch is "h <= h_a" (land in place, no pad distance), consistent with C_3
//!   and C_4 whose second branches ignore d.
//! - Inside the landing macro-mode the domains require dT_M <= theta, but leaving it needs
//!   theta <= dT_M - delta_M (Guards (2,1), (2,0)): the effective domain includes the
//!   hysteresis band, otherwise the automaton would be blocked between the two.
//! - "z >= h_a" is read as altitude h >= h_a (NED).
//!
//! Every transition is checked against [`ALLOWED_EDGES`] (debug assertion) and reported in
//! [`AutomatonOutput::transitions`] with its reason.

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::params::{MissionParams, ModeGains, ReturnPolicy};
use super::reserve::{descent_time, ThrustReserve};
use super::threshold::ThrustLossCurve;
use super::trajectory::RefPoint;

type V3 = Vector3<f64>;

/// The modes q of the automaton.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Mode {
    /// q = -1.
    TakeOff,
    /// q = 0.
    Approach,
    /// q = 1.
    Tracking,
    /// q = 2.
    LandingApproach,
    /// q = 3.
    Landing,
    /// q = 4.
    Disarm,
}

impl Mode {
    /// The paper's number q.
    pub fn code(self) -> i32 {
        match self {
            Mode::TakeOff => -1,
            Mode::Approach => 0,
            Mode::Tracking => 1,
            Mode::LandingApproach => 2,
            Mode::Landing => 3,
            Mode::Disarm => 4,
        }
    }

    /// From q.
    pub fn from_code(q: i32) -> Option<Mode> {
        Some(match q {
            -1 => Mode::TakeOff,
            0 => Mode::Approach,
            1 => Mode::Tracking,
            2 => Mode::LandingApproach,
            3 => Mode::Landing,
            4 => Mode::Disarm,
            _ => return None,
        })
    }

    /// q in {-1, 0, 1}.
    pub fn is_mission(self) -> bool {
        matches!(self, Mode::TakeOff | Mode::Approach | Mode::Tracking)
    }

    /// q in {2, 3, 4}.
    pub fn is_safe_landing(self) -> bool {
        !self.is_mission()
    }
}

/// The edges E of the automaton (see the module documentation). (3,3) is the change of j
/// while landing.
pub const ALLOWED_EDGES: [(Mode, Mode); 22] = {
    use Mode::*;
    [
        (TakeOff, Approach),
        (TakeOff, Tracking),
        (Approach, Tracking),
        (Tracking, Approach),
        (TakeOff, LandingApproach),
        (TakeOff, Landing),
        (TakeOff, Disarm),
        (Approach, LandingApproach),
        (Approach, Landing),
        (Approach, Disarm),
        (Tracking, LandingApproach),
        (Tracking, Landing),
        (Tracking, Disarm),
        (LandingApproach, Landing),
        (LandingApproach, Disarm),
        (Landing, LandingApproach),
        (Landing, Disarm),
        (Landing, Landing),
        (LandingApproach, Approach),
        (LandingApproach, Tracking),
        (Landing, Approach),
        (Landing, Tracking),
    ]
};

/// The take-off after a recharge, (4, -1), is also an edge; kept apart from the table
/// above so that the table reads as the paper's E minus the zero-height-hover edges.
pub const TAKEOFF_EDGE: (Mode, Mode) = (Mode::Disarm, Mode::TakeOff);

/// Whether `(from, to)` is an edge of the automaton.
pub fn is_allowed_edge(from: Mode, to: Mode) -> bool {
    (from, to) == TAKEOFF_EDGE || ALLOWED_EDGES.contains(&(from, to))
}

/// Overall state of the mission (the `mission_status` output).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MissionStatus {
    /// 0.
    Running,
    /// 1: `t_gen_end` (or the end of an open route) reached and landed on the pad.
    Complete,
    /// 2: emergency landing off the pad, or no charge on the pad within `charge_timeout`.
    Emergency,
}

impl MissionStatus {
    /// The output code.
    pub fn code(self) -> i32 {
        match self {
            MissionStatus::Running => 0,
            MissionStatus::Complete => 1,
            MissionStatus::Emergency => 2,
        }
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

/// Why a transition was taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TransitionReason {
    /// (-1, 0): |z - z_traj| <= eps_z.
    TakeOffComplete,
    /// (-1, 1), (0, 1): e <= R_m.
    TrajectoryReached,
    /// (1, 0): e >= R_t.
    TrackingLost,
    /// Mission -> landing: theta >= dT_M.
    ThrustLossReturn,
    /// Mission -> landing: voltage below `voltage_return`.
    VoltageReturn,
    /// Mission -> landing: t_gen reached t_end.
    MissionComplete,
    /// j := 1: critical loss or voltage, land in place.
    Emergency,
    /// j := 1: the thrust command is at `thrust_max` and the vehicle sinks below its
    /// altitude setpoint: no thrust left to fly home, land in place.
    ThrustExhausted,
    /// j := 1: at the rate the estimate rises, the thrust would run out before a landing
    /// in place is complete ([`super::reserve`]): land in place now.
    ReserveShort,
    /// j := 0: the estimate fell below dT_crit - delta_crit.
    EmergencyCancelled,
    /// Landing -> mission: theta <= dT_M - delta_M.
    Resume,
    /// (2, 3): within r_m of the pad.
    OverPad,
    /// (3, 2): beyond r_t of the pad.
    LeftPad,
    /// (2|3, 4): altitude <= h_a.
    Touchdown,
    /// (4, -1): recharged.
    Recharged,
}

/// A transition taken during one update.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Transition {
    /// Mode before.
    pub from: Mode,
    /// Mode after.
    pub to: Mode,
    /// Why.
    pub reason: TransitionReason,
    /// j after the transition.
    pub emergency: bool,
    /// t_gen at the transition.
    pub t_gen: f64,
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

/// What the setpoint generator must do in the current mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SetpointTarget {
    /// eps.
    pub eps: V3,
    /// d eps / dt.
    pub eps_dot: V3,
    /// Velocity feed-forward v_r (0 outside tracking).
    pub v_r: V3,
    /// Acceleration feed-forward a_r (0 outside tracking).
    pub a_r: V3,
}

/// Outputs of one update.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AutomatonOutput {
    /// Mode after this step's transition.
    pub mode: Mode,
    /// j.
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

/// Why the vehicle lands in place regardless of the estimate's thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
enum ForcedLanding {
    /// [`AutomatonInput::thrust_exhausted`].
    ThrustExhausted,
    /// The thrust reserve would run out before a landing in place ([`super::reserve`]).
    ReserveShort,
}

/// The hybrid automaton. See the module documentation for the logic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Automaton {
    params: MissionParams,
    t_end: Option<f64>,
    mode: Mode,
    j: bool,
    t_gen: f64,
    status: MissionStatus,
    return_count: u32,
    return_reason: Option<ReturnReason>,
    takeoff_xy: Vector2<f64>,
    charge_prev: bool,
    charged: bool,
    disarm_time: f64,
    voltage_filtered: Option<f64>,
    last_theta: f64,
    /// Why the vehicle must land in place whatever the estimate does next, latched until a
    /// recharge or the next take-off.
    forced_landing: Option<ForcedLanding>,
    /// The rate of the estimate and the time to exhaustion (thrust-loss policy).
    reserve: ThrustReserve,
    initialized: bool,
    switch_count: u64,
}

struct Battery {
    critical: bool,
    low: bool,
    resume: bool,
    cancel: bool,
    ready: bool,
}

impl Automaton {
    /// A new automaton in take-off (q = -1, j = 0, t_gen = 0). `route_duration` is
    /// [`super::Trajectory::duration`] (an open route ends the mission like `t_gen_end`).
    /// The parameters should have passed [`MissionParams::validate`].
    pub fn new(params: MissionParams, route_duration: Option<f64>) -> Self {
        let user_end = (params.t_gen_end > 0.0).then_some(params.t_gen_end);
        let t_end = match (user_end, route_duration) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        let reserve = ThrustReserve::new(params.loss_limit);
        Automaton {
            params,
            t_end,
            mode: Mode::TakeOff,
            j: false,
            t_gen: 0.0,
            status: MissionStatus::Running,
            return_count: 0,
            return_reason: None,
            takeoff_xy: Vector2::zeros(),
            charge_prev: false,
            charged: false,
            disarm_time: 0.0,
            voltage_filtered: None,
            last_theta: 0.0,
            forced_landing: None,
            reserve,
            initialized: false,
            switch_count: 0,
        }
    }

    /// Let the thrust-reserve check also predict along the calibrated loss curve dT_fun
    /// ([`super::reserve`]).
    pub fn with_loss_curve(mut self, curve: ThrustLossCurve) -> Self {
        self.reserve = self.reserve.with_curve(curve);
        self
    }

    /// Current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// j.
    pub fn emergency(&self) -> bool {
        self.j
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
        self.switch_count
    }

    /// The parameters.
    pub fn params(&self) -> &MissionParams {
        &self.params
    }

    /// The effective end of the mission in generalized time, if any.
    pub fn t_end(&self) -> Option<f64> {
        self.t_end
    }

    /// The filtered voltage used by the voltage policy, if a measurement arrived.
    pub fn voltage_filtered(&self) -> Option<f64> {
        self.voltage_filtered
    }

    fn battery(&self, theta: f64, dt_m: f64) -> Battery {
        let p = &self.params;
        if !p.mission_enabled {
            return Battery {
                critical: false,
                low: false,
                resume: false,
                cancel: false,
                ready: true,
            };
        }
        let mut bat = match p.return_policy {
            ReturnPolicy::ThrustLoss => Battery {
                critical: theta >= p.dt_crit,
                low: theta >= dt_m,
                resume: theta <= dt_m - p.delta_m,
                cancel: theta <= p.dt_crit - p.delta_crit,
                ready: theta <= dt_m - p.delta_m,
            },
            ReturnPolicy::Voltage => {
                let (critical, low) = match self.voltage_filtered {
                    Some(u) => (u < p.voltage_critical, u < p.voltage_return),
                    None => (false, false),
                };
                Battery {
                    critical,
                    low,
                    resume: false,
                    cancel: false,
                    ready: true,
                }
            }
        };
        if self.forced_landing.is_some() {
            bat.critical = true;
            bat.cancel = false;
        }
        bat
    }

    /// The thrust-loss policy's reserve check: at the estimate's current rate the thrust
    /// runs out before a landing in place from altitude `alt` would be complete (with the
    /// safety factor K of eq. (44)).
    fn reserve_short(&self, theta: f64, alt: f64) -> bool {
        let p = &self.params;
        if !p.mission_enabled || p.return_policy != ReturnPolicy::ThrustLoss {
            return false;
        }
        let g = p.gains.landing;
        let t_down = descent_time(alt, p.h_a, g.k_eps.z, g.v_m);
        self.reserve.time_to_exhaustion(theta) * p.k_safety < t_down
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

    fn complete(&self) -> bool {
        self.params.mission_enabled && self.t_end.is_some_and(|te| self.t_gen >= te)
    }

    /// Entry into the safe-landing macro-mode with j = 0, by position.
    fn landing_entry(&self, d: f64, alt: f64) -> Mode {
        let p = &self.params;
        if alt > p.h_a {
            if d <= p.r_m {
                Mode::Landing
            } else {
                Mode::LandingApproach
            }
        } else if d <= p.r_t {
            Mode::Disarm
        } else {
            Mode::LandingApproach
        }
    }

    /// The guard evaluation: `Some((to, j_after, reason))` or None to stay.
    fn guard(
        &self,
        inp: &AutomatonInput,
        bat: &Battery,
        charge_complete: bool,
    ) -> Option<(Mode, bool, TransitionReason)> {
        use Mode::*;
        use TransitionReason as R;
        let p = &self.params;
        let alt = -inp.measured.p.z;
        let d = self.params.psi_perp(&inp.measured.p).norm();
        let e = (inp.measured.p - inp.reference.p).norm();
        match self.mode {
            TakeOff | Approach | Tracking => {
                if bat.critical {
                    let to = if alt > p.h_a { Landing } else { Disarm };
                    return Some((to, true, self.emergency_reason()));
                }
                let complete = self.complete();
                if bat.low || complete {
                    let reason = if complete {
                        R::MissionComplete
                    } else if p.return_policy == ReturnPolicy::Voltage {
                        R::VoltageReturn
                    } else {
                        R::ThrustLossReturn
                    };
                    return Some((self.landing_entry(d, alt), false, reason));
                }
                match self.mode {
                    TakeOff => {
                        if e <= p.tracking_r_m {
                            Some((Tracking, false, R::TrajectoryReached))
                        } else if (inp.measured.p.z - p.z_traj).abs() <= p.eps_z {
                            Some((Approach, false, R::TakeOffComplete))
                        } else {
                            None
                        }
                    }
                    Approach => {
                        (e <= p.tracking_r_m).then_some((Tracking, false, R::TrajectoryReached))
                    }
                    _ => (e >= p.tracking_r_t).then_some((Approach, false, R::TrackingLost)),
                }
            }
            LandingApproach | Landing => {
                if !self.j && bat.critical {
                    let to = if alt > p.h_a { Landing } else { Disarm };
                    return Some((to, true, self.emergency_reason()));
                }
                if self.j && bat.cancel {
                    let to = if d >= p.r_t { LandingApproach } else { Landing };
                    return Some((to, false, R::EmergencyCancelled));
                }
                if !self.j
                    && bat.resume
                    && self.return_reason == Some(ReturnReason::ThrustLoss)
                    && !self.complete()
                {
                    let to = if e <= p.resume_radius {
                        Tracking
                    } else {
                        Approach
                    };
                    return Some((to, false, R::Resume));
                }
                if self.mode == LandingApproach {
                    if alt > p.h_a && d <= p.r_m {
                        Some((Landing, false, R::OverPad))
                    } else if alt <= p.h_a && d <= p.r_t {
                        Some((Disarm, false, R::Touchdown))
                    } else {
                        None
                    }
                } else if self.j {
                    (alt <= p.h_a).then_some((Disarm, true, R::Touchdown))
                } else if d >= p.r_t {
                    Some((LandingApproach, false, R::LeftPad))
                } else {
                    (alt <= p.h_a).then_some((Disarm, false, R::Touchdown))
                }
            }
            Disarm => {
                if self.status != MissionStatus::Running {
                    return None;
                }
                (self.charged && charge_complete && bat.ready).then_some((
                    TakeOff,
                    false,
                    R::Recharged,
                ))
            }
        }
    }

    /// One step of length `h` (s): evaluate the guards with `inp`, take at most one
    /// transition, and return the mode's outputs. t_gen advances by `h` afterwards when the
    /// (new) mode is tracking.
    pub fn update(&mut self, inp: &AutomatonInput, h: f64) -> AutomatonOutput {
        let p = self.params.clone();
        if !self.initialized {
            self.takeoff_xy = Vector2::new(inp.measured.p.x, inp.measured.p.y);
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
            p.dt_m_max
        };
        let reset_estimate = inp.measured.charge_complete && !self.charge_prev;
        if reset_estimate {
            // A fresh pack: the filter must not carry the old pack's voltage into the
            // take-off decision.
            self.voltage_filtered = None;
        }
        if p.return_policy == ReturnPolicy::Voltage
            && inp.measured.voltage.is_finite()
            && inp.measured.voltage > 0.0
        {
            self.voltage_filtered = Some(match self.voltage_filtered {
                None => inp.measured.voltage,
                Some(u) if p.voltage_filter_tau > 0.0 => {
                    u + h / (p.voltage_filter_tau + h) * (inp.measured.voltage - u)
                }
                Some(_) => inp.measured.voltage,
            });
        }
        self.charge_prev = inp.measured.charge_complete;
        if reset_estimate && self.mode == Mode::Disarm {
            self.charged = true;
        }
        if reset_estimate {
            self.forced_landing = None;
            self.reserve.reset();
        } else if self.mode != Mode::Disarm {
            self.reserve.update(theta, inp.measured.on_ground, h);
            if self.forced_landing.is_none() && p.mission_enabled {
                if inp.thrust_exhausted {
                    self.forced_landing = Some(ForcedLanding::ThrustExhausted);
                } else if self.reserve_short(theta, -inp.measured.p.z) {
                    self.forced_landing = Some(ForcedLanding::ReserveShort);
                }
            }
        }
        let bat = self.battery(theta, dt_m);

        let mut transitions = Vec::new();
        if let Some((to, j_after, reason)) = self.guard(inp, &bat, inp.measured.charge_complete) {
            let from = self.mode;
            debug_assert!(
                is_allowed_edge(from, to),
                "edge ({}, {}) is not in the automaton",
                from.code(),
                to.code()
            );
            self.enter(from, to, j_after, reason, inp);
            transitions.push(Transition {
                from,
                to,
                reason,
                emergency: self.j,
                t_gen: self.t_gen,
            });
            self.switch_count += 1;
        }
        if self.mode == Mode::Disarm {
            self.disarm_time += h;
            if self.status == MissionStatus::Running
                && p.charge_timeout > 0.0
                && !self.charged
                && self.disarm_time > p.charge_timeout
            {
                self.status = MissionStatus::Emergency;
            }
        }

        let target = self.target(inp);
        let t_gen_used = self.t_gen;
        if self.mode == Mode::Tracking {
            self.t_gen += h;
            if let Some(te) = self.t_end {
                if p.mission_enabled && self.t_gen > te {
                    self.t_gen = te;
                }
            }
        }
        AutomatonOutput {
            mode: self.mode,
            emergency: self.j,
            t_gen: t_gen_used,
            armed: self.mode != Mode::Disarm,
            target,
            gains: p.gains.get(self.mode),
            freeze_adaptation: self.mode == Mode::Disarm || inp.measured.on_ground,
            reset_estimate,
            mission_status: self.status,
            return_count: self.return_count,
            transitions,
        }
    }

    fn enter(
        &mut self,
        from: Mode,
        to: Mode,
        j_after: bool,
        reason: TransitionReason,
        inp: &AutomatonInput,
    ) {
        let was_emergency = self.j;
        self.mode = to;
        self.j = j_after;
        if from.is_mission() && to.is_safe_landing() {
            self.return_reason = Some(match reason {
                TransitionReason::MissionComplete => ReturnReason::MissionComplete,
                TransitionReason::VoltageReturn => ReturnReason::Voltage,
                TransitionReason::Emergency
                | TransitionReason::ThrustExhausted
                | TransitionReason::ReserveShort => ReturnReason::Critical,
                _ => ReturnReason::ThrustLoss,
            });
            if !j_after {
                self.return_count += 1;
            }
        }
        if to.is_mission() && from.is_safe_landing() {
            self.return_reason = None;
        }
        if to == Mode::Disarm && from != Mode::Disarm {
            self.disarm_time = 0.0;
            self.charged = false;
            let d = self.params.psi_perp(&inp.measured.p).norm();
            if self.j && d > self.params.r_t {
                self.status = MissionStatus::Emergency;
            } else if self.return_reason == Some(ReturnReason::MissionComplete) {
                self.status = MissionStatus::Complete;
            }
        }
        if from == Mode::Disarm && to == Mode::TakeOff {
            self.forced_landing = None;
            self.reserve.reset();
            self.takeoff_xy = if was_emergency {
                Vector2::new(inp.measured.p.x, inp.measured.p.y)
            } else {
                self.params.pad()
            };
            self.charged = false;
        }
    }

    fn target(&self, inp: &AutomatonInput) -> SetpointTarget {
        let p = &self.params;
        let z0 = V3::zeros();
        let psi = p.psi_perp(&inp.measured.p);
        let v = inp.measured.v;
        let (eps, eps_dot, v_r, a_r) = match self.mode {
            Mode::TakeOff => (
                V3::new(
                    inp.measured.p.x - self.takeoff_xy.x,
                    inp.measured.p.y - self.takeoff_xy.y,
                    inp.measured.p.z - p.z_traj,
                ),
                v,
                z0,
                z0,
            ),
            Mode::Approach => (inp.measured.p - inp.reference.p, v, z0, z0),
            Mode::Tracking => (
                inp.measured.p - inp.reference.p,
                v - inp.reference.v,
                inp.reference.v,
                inp.reference.a,
            ),
            Mode::LandingApproach => (V3::new(psi.x, psi.y, 0.0), V3::new(v.x, v.y, 0.0), z0, z0),
            Mode::Landing | Mode::Disarm => {
                if self.j {
                    (
                        V3::new(0.0, 0.0, inp.measured.p.z),
                        V3::new(0.0, 0.0, v.z),
                        z0,
                        z0,
                    )
                } else {
                    (V3::new(psi.x, psi.y, inp.measured.p.z), v, z0, z0)
                }
            }
        };
        SetpointTarget {
            eps,
            eps_dot,
            v_r,
            a_r,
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
    fn edges_table_is_consistent() {
        for &(a, b) in &ALLOWED_EDGES {
            assert!(is_allowed_edge(a, b));
        }
        assert!(is_allowed_edge(Mode::Disarm, Mode::TakeOff));
        assert!(
            !is_allowed_edge(Mode::Approach, Mode::TakeOff),
            "Guard(0,-1) is empty"
        );
        assert!(!is_allowed_edge(Mode::Disarm, Mode::Tracking));
        assert!(!is_allowed_edge(Mode::Disarm, Mode::LandingApproach));
        for q in -1..=4 {
            assert_eq!(Mode::from_code(q).unwrap().code(), q);
        }
    }

    #[test]
    fn guards_by_hand() {
        let params = MissionParams::default();
        let mut a = Automaton::new(params, None);
        // Take-off: climbing, not yet within eps_z.
        let o = a.update(&input(V3::new(0.0, 0.0, -1.0), 0.0), 0.01);
        assert_eq!(o.mode, Mode::TakeOff);
        assert!(o.armed && o.transitions.is_empty());
        assert!((o.target.eps - V3::new(0.0, 0.0, 0.5)).norm() < 1e-12);
        // Within eps_z: approach.
        let o = a.update(&input(V3::new(0.0, 0.0, -1.45), 0.0), 0.01);
        assert_eq!(o.mode, Mode::Approach);
        assert_eq!(o.transitions[0].reason, TransitionReason::TakeOffComplete);
        // Within R_m of p_r: tracking; t_gen starts.
        let o = a.update(&input(V3::new(1.95, 0.0, -1.5), 0.0), 0.01);
        assert_eq!(o.mode, Mode::Tracking);
        assert_eq!(o.t_gen, 0.0);
        assert!((a.t_gen() - 0.01).abs() < 1e-15);
        // 0.10 away: inside R_t, stays.
        let o = a.update(&input(V3::new(1.9, 0.0, -1.5), 0.1), 0.01);
        assert_eq!(o.mode, Mode::Tracking);
        // Beyond R_t: approach, t_gen frozen.
        let o = a.update(&input(V3::new(1.85, 0.0, -1.5), 0.1), 0.01);
        assert_eq!(o.mode, Mode::Approach);
        let tg = a.t_gen();
        a.update(&input(V3::new(1.9, 0.0, -1.5), 0.1), 0.01);
        assert_eq!(a.t_gen(), tg);
        assert_eq!(a.mode(), Mode::Approach, "0.10 > R_m: no re-entry");
        a.update(&input(V3::new(1.95, 0.0, -1.5), 0.1), 0.01);
        assert_eq!(a.mode(), Mode::Tracking);
        // theta >= dT_M far from the pad: landing approach, return counted.
        let o = a.update(&input(V3::new(1.95, 0.0, -1.5), 0.2), 0.01);
        assert_eq!(o.mode, Mode::LandingApproach);
        assert_eq!(o.return_count, 1);
        assert_eq!(o.target.eps, V3::new(1.95, 0.0, 0.0));
        assert_eq!(o.target.v_r, V3::zeros());
        // Small dip (noise) below dT_M: stays in landing (hysteresis delta_M).
        let o = a.update(&input(V3::new(1.0, 0.0, -1.5), 0.17), 0.01);
        assert_eq!(o.mode, Mode::LandingApproach);
        // Between r_m and r_t: still approaching.
        a.update(&input(V3::new(0.2, 0.0, -1.5), 0.2), 0.01);
        assert_eq!(a.mode(), Mode::LandingApproach);
        a.update(&input(V3::new(0.14, 0.0, -1.5), 0.2), 0.01);
        assert_eq!(a.mode(), Mode::Landing);
        // Drift to 0.2 (< r_t): stays landing; 0.26: back to approach.
        a.update(&input(V3::new(0.2, 0.0, -1.0), 0.2), 0.01);
        assert_eq!(a.mode(), Mode::Landing);
        a.update(&input(V3::new(0.26, 0.0, -1.0), 0.2), 0.01);
        assert_eq!(a.mode(), Mode::LandingApproach);
        a.update(&input(V3::new(0.1, 0.0, -1.0), 0.2), 0.01);
        assert_eq!(a.mode(), Mode::Landing);
        // Touchdown.
        let o = a.update(&input(V3::new(0.1, 0.0, -0.04), 0.2), 0.01);
        assert_eq!(o.mode, Mode::Disarm);
        assert!(!o.armed && o.freeze_adaptation);
        // Charge: rising edge -> reset request; next step with the reset estimate: take-off.
        let mut i = input(V3::new(0.1, 0.0, 0.0), 0.2);
        i.measured.charge_complete = true;
        let o = a.update(&i, 0.01);
        assert!(o.reset_estimate);
        assert_eq!(o.mode, Mode::Disarm);
        i.measured.thrust_loss_est = 0.16; // > dT_M - delta_M: wait
        let o = a.update(&i, 0.01);
        assert!(!o.reset_estimate);
        assert_eq!(o.mode, Mode::Disarm);
        i.measured.thrust_loss_est = 0.0;
        let o = a.update(&i, 0.01);
        assert_eq!(o.mode, Mode::TakeOff);
        assert_eq!(o.transitions[0].reason, TransitionReason::Recharged);
        // Take-off goes above the pad: eps_xy = p - pad.
        assert_eq!(o.target.eps.x, 0.1);
    }

    #[test]
    fn resume_from_landing_uses_the_resume_radius() {
        let mut a = Automaton::new(MissionParams::default(), None);
        a.update(&input(V3::new(1.95, 0.0, -1.5), 0.0), 0.01); // -1 -> 1 directly
        assert_eq!(a.mode(), Mode::Tracking);
        a.update(&input(V3::new(1.95, 0.0, -1.5), 0.21), 0.01);
        assert_eq!(a.mode(), Mode::LandingApproach);
        // Estimate falls to dT_M - delta_M at 0.09 from p_r (< resume radius 0.10).
        let o = a.update(&input(V3::new(1.91, 0.0, -1.5), 0.15), 0.01);
        assert_eq!(o.mode, Mode::Tracking);
        assert_eq!(o.transitions[0].reason, TransitionReason::Resume);
        a.update(&input(V3::new(1.95, 0.0, -1.5), 0.21), 0.01);
        let o = a.update(&input(V3::new(1.8, 0.0, -1.5), 0.15), 0.01);
        assert_eq!(o.mode, Mode::Approach);
    }

    #[test]
    fn emergency_and_its_hysteresis() {
        let mut a = Automaton::new(MissionParams::default(), None);
        a.update(&input(V3::new(1.95, 0.0, -1.5), 0.0), 0.01);
        // Critical directly from tracking: land in place.
        let o = a.update(&input(V3::new(1.95, 0.0, -1.5), 0.36), 0.01);
        assert_eq!(o.mode, Mode::Landing);
        assert!(o.emergency);
        assert_eq!(o.target.eps, V3::new(0.0, 0.0, -1.5));
        assert_eq!(o.return_count, 0);
        // Just below dT_crit: stays in emergency (delta_crit).
        let o = a.update(&input(V3::new(1.95, 0.0, -1.2), 0.33), 0.01);
        assert!(o.emergency && o.mode == Mode::Landing);
        // Below dT_crit - delta_crit: cancelled, off the pad: landing approach.
        let o = a.update(&input(V3::new(1.95, 0.0, -1.2), 0.31), 0.01);
        assert!(!o.emergency);
        assert_eq!(o.mode, Mode::LandingApproach);
        // Again critical in landing approach: landing in place.
        let o = a.update(&input(V3::new(1.5, 0.0, -1.2), 0.4), 0.01);
        assert!(o.emergency && o.mode == Mode::Landing);
        let o = a.update(&input(V3::new(1.5, 0.0, -0.03), 0.4), 0.01);
        assert_eq!(o.mode, Mode::Disarm);
        assert_eq!(o.mission_status, MissionStatus::Emergency);
        // Terminal: a charge (impossible off the pad anyway) does not restart it.
        let mut i = input(V3::new(1.5, 0.0, 0.0), 0.0);
        i.measured.charge_complete = true;
        for _ in 0..3 {
            let o = a.update(&i, 0.01);
            assert_eq!(o.mode, Mode::Disarm);
            assert_eq!(o.mission_status, MissionStatus::Emergency);
        }
    }

    #[test]
    fn exhausted_thrust_lands_in_place_and_stays_latched() {
        let mut a = Automaton::new(MissionParams::default(), None);
        a.update(&input(V3::new(1.95, 0.0, -1.5), 0.0), 0.01);
        assert_eq!(a.mode(), Mode::Tracking);
        // The estimate is frozen below every threshold, but the thrust is exhausted.
        let mut i = input(V3::new(1.95, 0.0, -1.3), 0.12);
        i.thrust_exhausted = true;
        let o = a.update(&i, 0.01);
        assert_eq!(o.mode, Mode::Landing);
        assert!(o.emergency);
        assert_eq!(o.transitions[0].reason, TransitionReason::ThrustExhausted);
        assert_eq!(o.target.eps, V3::new(0.0, 0.0, -1.3), "straight down");
        assert_eq!(o.return_count, 0);
        // Descending relieves the limit; the low estimate must not cancel the emergency
        // (flying home would need the thrust that ran out).
        for k in 0..100 {
            let o = a.update(
                &input(V3::new(1.95, 0.0, -1.2 + 0.01 * k as f64), 0.12),
                0.01,
            );
            assert!(
                o.emergency && o.mode == Mode::Landing,
                "cancelled at step {k}"
            );
        }
        let o = a.update(&input(V3::new(1.95, 0.0, -0.04), 0.12), 0.01);
        assert_eq!(o.mode, Mode::Disarm);
        assert_eq!(o.mission_status, MissionStatus::Emergency, "off the pad");
    }

    #[test]
    fn exhausted_thrust_is_cleared_by_a_recharge() {
        let mut a = Automaton::new(MissionParams::default(), None);
        a.update(&input(V3::new(1.95, 0.0, -1.5), 0.0), 0.01);
        // Exhausted over the pad: lands on it, recharges, and flies again.
        let mut i = input(V3::new(0.05, 0.0, -1.4), 0.12);
        i.thrust_exhausted = true;
        a.update(&i, 0.01);
        assert!(a.emergency());
        a.update(&input(V3::new(0.05, 0.0, -0.03), 0.12), 0.01);
        assert_eq!(a.mode(), Mode::Disarm);
        assert_eq!(a.status(), MissionStatus::Running, "on the pad");
        let mut c = input(V3::new(0.05, 0.0, 0.0), 0.12);
        c.measured.charge_complete = true;
        a.update(&c, 0.01);
        c.measured.thrust_loss_est = 0.0;
        let o = a.update(&c, 0.01);
        assert_eq!(o.mode, Mode::TakeOff);
        assert!(!o.emergency);
        // Flying again with a low estimate: no emergency carried over.
        let o = a.update(&input(V3::new(0.05, 0.0, -1.0), 0.0), 0.01);
        assert_eq!(o.mode, Mode::TakeOff);
        assert!(!o.emergency);
    }

    #[test]
    fn exhausted_thrust_is_ignored_with_the_mission_disabled() {
        let params = MissionParams {
            mission_enabled: false,
            ..MissionParams::default()
        };
        let mut a = Automaton::new(params, None);
        a.update(&input(V3::new(1.95, 0.0, -1.5), 0.0), 0.01);
        let mut i = input(V3::new(1.95, 0.0, -1.5), 0.12);
        i.thrust_exhausted = true;
        let o = a.update(&i, 0.01);
        assert_eq!(o.mode, Mode::Tracking);
        assert!(!o.emergency);
    }

    #[test]
    fn serde_round_trip_resumes_identically() {
        let mut a = Automaton::new(MissionParams::default(), None);
        a.update(&input(V3::new(1.95, 0.0, -1.5), 0.0), 0.01);
        let bytes = bincode::serialize(&a).unwrap();
        let mut b: Automaton = bincode::deserialize(&bytes).unwrap();
        assert_eq!(a, b);
        for k in 0..50 {
            let i = input(V3::new(1.95 - 0.01 * k as f64, 0.0, -1.5), 0.004 * k as f64);
            assert_eq!(a.update(&i, 0.01), b.update(&i, 0.01));
        }
    }
}
