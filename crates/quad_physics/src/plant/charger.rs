//! The charging pad (docs/equations.md, "Ground and pad").
//!
//! A pad at (`pad.x`, `pad.y`) on the ground, radius `pad.radius` (horizontal distance
//! `<= pad.radius` counts as on the pad). Each internal step of length `h` in which the
//! vehicle is disarmed, on the ground, not crashed, on the pad and not yet charged adds `h`
//! to a timer; any other step resets the timer to 0. When the timer reaches `charge_time`
//! (within 1e-9 s) the battery is restored (SOE = SOC = 1, R0 = r0_init),
//! `charge_complete` becomes true and `charge_count` increments. `charge_complete` stays true
//! (and no further charge happens) until the next take-off: armed and leaving the ground.
//! Landing outside the pad never charges.
//!
//! A charge is counted only for a battery a flight has used: after a take-off since the
//! start or the last charge. A plant that starts in the air, or with a pack below full
//! (`battery.soe_init < 1`, the state after an earlier flight), counts as flown. So a
//! plant left on the pad with its default inputs (disarmed, full pack) never charges:
//! the avionics draw alone does not make a charge.

use serde::{Deserialize, Serialize};

/// Charger state.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Charger {
    /// Time spent charging so far, s.
    pub timer: f64,
    /// Battery restored on the pad, until the next take-off.
    pub charge_complete: bool,
    /// Completed recharges.
    pub charge_count: u32,
    /// A flight has used the battery since the start or the last charge.
    pub flown: bool,
}

/// Whether the horizontal position (x, y) is on the pad.
pub fn on_pad(x: f64, y: f64, pad_x: f64, pad_y: f64, radius: f64) -> bool {
    let (dx, dy) = (x - pad_x, y - pad_y);
    dx * dx + dy * dy <= radius * radius
}

impl Charger {
    /// A charger with no charge yet; `flown` says whether the battery counts as used by a
    /// flight already (see the module docs).
    pub fn new(flown: bool) -> Self {
        Charger {
            flown,
            ..Charger::default()
        }
    }

    /// Advance by an internal step `h`; `charging` is "disarmed, on the ground, not
    /// crashed, on the pad". Returns true when the charge completes in this step.
    pub fn update(&mut self, h: f64, charging: bool, charge_time: f64) -> bool {
        if !charging || self.charge_complete || !self.flown {
            self.timer = 0.0;
            return false;
        }
        self.timer += h;
        if self.timer >= charge_time - 1e-9 {
            self.timer = 0.0;
            self.charge_complete = true;
            self.charge_count += 1;
            self.flown = false;
            return true;
        }
        false
    }

    /// Take-off (armed and leaving the ground): clears `charge_complete`; the flight uses
    /// the battery.
    pub fn take_off(&mut self) {
        self.charge_complete = false;
        self.timer = 0.0;
        self.flown = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charges_after_charge_time_only_while_conditions_hold() {
        let mut c = Charger::new(true);
        for _ in 0..9999 {
            assert!(!c.update(1e-3, true, 10.0));
        }
        assert!(c.update(1e-3, true, 10.0));
        assert!(c.charge_complete && c.charge_count == 1);
        // No second charge until take-off.
        for _ in 0..20000 {
            assert!(!c.update(1e-3, true, 10.0));
        }
        c.take_off();
        // Interrupted charging restarts the timer.
        for _ in 0..5000 {
            c.update(1e-3, true, 10.0);
        }
        c.update(1e-3, false, 10.0);
        for _ in 0..9999 {
            assert!(!c.update(1e-3, true, 10.0));
        }
        assert!(c.update(1e-3, true, 10.0));
        assert_eq!(c.charge_count, 2);
        assert!(on_pad(0.2, 0.2, 0.0, 0.0, 0.3));
    }

    #[test]
    fn a_battery_no_flight_has_used_is_not_charged() {
        let mut c = Charger::new(false);
        for _ in 0..100_000 {
            assert!(!c.update(1e-3, true, 10.0));
        }
        assert!(!c.charge_complete && c.charge_count == 0);
        // A flight, then the pad: one charge; the next needs another flight.
        c.take_off();
        for _ in 0..9999 {
            assert!(!c.update(1e-3, true, 10.0));
        }
        assert!(c.update(1e-3, true, 10.0));
        assert!(!c.flown && c.charge_count == 1);
        assert!(!on_pad(0.3, 0.01, 0.0, 0.0, 0.3));
    }
}
