//! The mode machine: the modes q of the automaton, its edges E, the hysteresis band its
//! guards compare against, and the mechanism that takes a transition (edge check, time in
//! the current mode, the count and records of the transitions taken).
//!
//! Nothing here decides *when* a transition is taken: that is [`super::guards`] (section
//! 5.4 of the paper). Nothing here acts on a transition either: that is [`super::entry`].

use serde::{Deserialize, Serialize};

quad_core::code_table! {
    /// The modes q of the automaton: the `mode` output (q itself).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    pub enum Mode ("mode") {
        /// q = -1: climb from the pad to the trajectory's height.
        TakeOff = -1 => "take-off",
        /// q = 0: fly to the trajectory's point at the generalized time.
        Approach = 0 => "trajectory approach",
        /// q = 1: follow the trajectory, the generalized time running.
        Tracking = 1 => "tracking",
        /// q = 2: fly to the point above the pad (or above the landing spot).
        LandingApproach = 2 => "landing approach",
        /// q = 3: descend to the ground.
        Landing = 3 => "landing",
        /// q = 4: motors off on the ground (recharging on the pad).
        Disarm = 4 => "disarm",
    }
}

impl Mode {
    /// q in {-1, 0, 1}.
    pub fn is_mission(self) -> bool {
        matches!(self, Mode::TakeOff | Mode::Approach | Mode::Tracking)
    }

    /// q in {2, 3, 4}.
    pub fn is_safe_landing(self) -> bool {
        !self.is_mission()
    }
}

/// The edges E of the automaton (see [`super::guards`]). (3,3) is the change of the
/// emergency flag j while landing.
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

/// Why a transition was taken: one reason per guard of [`super::guards`].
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
    /// in place is complete ([`crate::reserve`]): land in place now.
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

/// A transition taken during one update: one record of the transition log.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Transition {
    /// Mode before.
    pub from: Mode,
    /// Mode after.
    pub to: Mode,
    /// Why.
    pub reason: TransitionReason,
    /// The emergency flag j after the transition.
    pub emergency: bool,
    /// t_gen at the transition.
    pub t_gen: f64,
}

/// A hysteresis band on a distance or a level: a guard enters at or below `enter` and
/// leaves at or above `leave` (`enter < leave`, checked by
/// [`crate::MissionParams::validate`] for the bands of the parameters). Between
/// the two the current mode holds, so noise around one threshold cannot make the automaton
/// chatter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hysteresis {
    /// The value at or below which the band is entered.
    pub enter: f64,
    /// The value at or above which the band is left.
    pub leave: f64,
}

impl Hysteresis {
    /// `x <= enter`.
    pub fn enters(&self, x: f64) -> bool {
        x <= self.enter
    }

    /// `x >= leave`.
    pub fn leaves(&self, x: f64) -> bool {
        x >= self.leave
    }
}

/// The current mode, the time spent in it (the dwell), and the count of transitions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModeMachine {
    mode: Mode,
    /// Time since the current mode was entered, s (a self-edge does not restart it).
    dwell: f64,
    /// All transitions taken since the start, self-edges included.
    switch_count: u64,
}

impl ModeMachine {
    /// The machine in `initial`, no time spent in it.
    pub fn new(initial: Mode) -> Self {
        ModeMachine {
            mode: initial,
            dwell: 0.0,
            switch_count: 0,
        }
    }

    /// Current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Time spent in the current mode, s.
    pub fn dwell(&self) -> f64 {
        self.dwell
    }

    /// All transitions taken since the start.
    pub fn switch_count(&self) -> u64 {
        self.switch_count
    }

    /// Take the edge from the current mode to `to` and return the mode left. The edge must
    /// be in E (debug assertion: a guard that proposes another edge is a bug).
    pub fn switch_to(&mut self, to: Mode) -> Mode {
        let from = self.mode;
        debug_assert!(
            is_allowed_edge(from, to),
            "edge ({}, {}) is not in the automaton",
            from.code(),
            to.code()
        );
        if to != from {
            self.dwell = 0.0;
        }
        self.mode = to;
        self.switch_count += 1;
        from
    }

    /// Count `h` s spent in the current mode.
    pub fn advance(&mut self, h: f64) {
        self.dwell += h;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn dwell_restarts_on_a_mode_change_only() {
        let mut m = ModeMachine::new(Mode::TakeOff);
        m.advance(0.5);
        assert_eq!(m.switch_to(Mode::Landing), Mode::TakeOff);
        assert_eq!(m.dwell(), 0.0);
        m.advance(0.25);
        m.switch_to(Mode::Landing);
        assert_eq!(m.dwell(), 0.25, "the self-edge (3,3) keeps the dwell");
        assert_eq!(m.switch_count(), 2);
        assert_eq!(m.mode(), Mode::Landing);
    }

    #[test]
    fn hysteresis_holds_between_its_thresholds() {
        let band = Hysteresis {
            enter: 0.07,
            leave: 0.13,
        };
        assert!(band.enters(0.07) && !band.enters(0.08));
        assert!(band.leaves(0.13) && !band.leaves(0.12));
    }
}
