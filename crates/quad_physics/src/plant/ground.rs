//! Ground contact at z = 0 (NED, z down; docs/equations.md, "Ground and pad").
//!
//! - On the ground the vehicle is *held* (position fixed, velocity and body rates zero,
//!   attitude frozen) as long as the net vertical force does not lift it:
//!   lift-off when `g - (T/m) (R e3)_z + f_e,z / m < 0` (net acceleration upwards), evaluated
//!   at the start of each internal step. A crashed vehicle never lifts off.
//! - In the air, an internal step ending with `z > 0` is a touchdown: `z = 0`, velocity and
//!   rates zero, attitude levelled keeping the yaw (resting on the landing gear), `on_ground`.
//!   The touchdown speed is `|v|` at the end of that step. It is a crash when the speed
//!   exceeds `max_touchdown_speed` or when the battery was depleted in flight (the fall of an
//!   empty vehicle; docs/equations.md, "Rint battery"): `crashed` stays true and the vehicle stays down.

use serde::{Deserialize, Serialize};

/// Why the vehicle crashed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CrashCause {
    /// Touched down faster than `max_touchdown_speed`.
    TouchdownSpeed,
    /// Fell after the battery was depleted in flight.
    DepletedInFlight,
}

/// Outcome of a touchdown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Touchdown {
    /// A landing.
    Landed,
    /// A crash.
    Crashed(CrashCause),
}

/// Classify a touchdown at `speed` (m/s).
pub fn classify_touchdown(speed: f64, max_speed: f64, depleted_in_flight: bool) -> Touchdown {
    if depleted_in_flight {
        Touchdown::Crashed(CrashCause::DepletedInFlight)
    } else if speed > max_speed {
        Touchdown::Crashed(CrashCause::TouchdownSpeed)
    } else {
        Touchdown::Landed
    }
}

/// True when a vehicle resting on the ground lifts off: net vertical acceleration upwards.
pub fn lifts_off(net_accel_down: f64) -> bool {
    net_accel_down < 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classification() {
        assert_eq!(classify_touchdown(0.5, 1.0, false), Touchdown::Landed);
        assert_eq!(classify_touchdown(1.0, 1.0, false), Touchdown::Landed);
        assert_eq!(
            classify_touchdown(1.01, 1.0, false),
            Touchdown::Crashed(CrashCause::TouchdownSpeed)
        );
        assert_eq!(
            classify_touchdown(0.1, 1.0, true),
            Touchdown::Crashed(CrashCause::DepletedInFlight)
        );
        assert!(lifts_off(-1e-9) && !lifts_off(0.0) && !lifts_off(1.0));
    }
}
