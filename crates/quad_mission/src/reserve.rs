//! The thrust reserve: will the thrust last until the vehicle is on the ground?
//!
//! Eq. (44) chooses the return from a calibrated endurance test at the nominal discharge
//! speed, and dT_crit lands in place at a fixed loss. When the battery drains several
//! times faster than calibrated, the loss can run from dT_crit to the point where full
//! thrust no longer carries the vehicle faster than the vehicle can land: it then falls
//! the last metre and crashes. This module predicts that case so the automaton can land in
//! place while there is still time:
//!
//! - **Loss limit** `L_max = 1 - m g / thrust_max`: above it the motors at their limit
//!   deliver less than the weight, so no controlled descent (and no braking at touchdown)
//!   is possible.
//! - **Rate** of the estimate, `r = d theta / dt`, from a first-order filtered difference
//!   with the time constant [`RATE_TAU`].
//! - **Time to exhaustion** `(L_max - theta) / r` (a linear extrapolation; infinite while
//!   the estimate does not rise).
//! - **Time to touch down** from the altitude `h` with the landing mode's setpoint law
//!   (40) on the vertical axis, `dh/dt = -v_M tanh(K h / v_M)`, whose solution reaches
//!   `h_a` after `T_down = ln(sinh(K h / v_M) / sinh(K h_a / v_M)) / K` ([`descent_time`]).
//!
//! The vehicle must land in place once `T_down / K_safety` (the safety factor of eq. (44))
//! exceeds the time to exhaustion. At the nominal discharge the rate is about 2e-4 1/s in
//! the flat part of the loss curve and a few 1e-3 1/s in its final collapse, so the time to
//! exhaustion stays in the hundreds of seconds and the rule never pre-empts the paper's
//! thresholds; at eight times the nominal speed the collapse runs at about 0.08 1/s and the
//! rule lands the vehicle seconds before the thrust would run out.

use serde::{Deserialize, Serialize};

/// Time constant of the filter on the estimate's rate, s: the estimate itself follows the
/// true loss with a dominant time constant of about 1 s (the estimation loop), so a filter
/// of the same scale removes the sample-to-sample noise of the difference without adding
/// a lag the estimate does not already have.
pub const RATE_TAU: f64 = 1.0;

/// Airborne time before the rate is trusted, s. After lift-off the estimate converges from
/// its initial value to the loss of the battery it flies on (fast when the pack is already
/// partly drained); that rise is the estimator learning, not the battery discharging. The
/// slowest adaptive law settles to 5% in about 2 s with the default gains, and the rate
/// filter forgets a transient in a few `RATE_TAU`: 5 s covers both.
pub const SETTLE_TIME: f64 = 5.0;

/// Time for the setpoint law (40) with gain `k` (1/s) and speed limit `v_m` (m/s) to bring
/// the altitude from `h` down to `h_a` (s); 0 at or below `h_a`.
pub fn descent_time(h: f64, h_a: f64, k: f64, v_m: f64) -> f64 {
    if h <= h_a || h_a <= 0.0 {
        return 0.0;
    }
    let s = |x: f64| (k * x / v_m).sinh();
    (s(h) / s(h_a)).ln() / k
}

/// The filtered rate of the normalized thrust-loss estimate and the prediction built on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThrustReserve {
    /// `L_max`, or `None` when the thrust limit is not known (no prediction).
    loss_limit: Option<f64>,
    last: Option<f64>,
    rate: f64,
    /// Time airborne since the last touchdown, s.
    airborne: f64,
}

impl ThrustReserve {
    /// `loss_limit` = `1 - m g / thrust_max`; `None` or a value outside (0, 1) disables the
    /// prediction (a vehicle that cannot hover at all has no reserve to predict).
    pub fn new(loss_limit: Option<f64>) -> Self {
        ThrustReserve {
            loss_limit: loss_limit.filter(|l| *l > 0.0 && *l < 1.0),
            last: None,
            rate: 0.0,
            airborne: 0.0,
        }
    }

    /// Feeds the estimate of this step (`h` s after the previous one) and whether the
    /// vehicle rests on the ground.
    pub fn update(&mut self, theta: f64, on_ground: bool, h: f64) {
        if !(theta.is_finite() && h.is_finite() && h > 0.0) {
            return;
        }
        self.airborne = if on_ground { 0.0 } else { self.airborne + h };
        if let Some(prev) = self.last {
            let raw = (theta - prev) / h;
            self.rate += h / (RATE_TAU + h) * (raw - self.rate);
        }
        self.last = Some(theta);
    }

    /// Forget the history (a fresh battery: the estimate jumps back to its initial value).
    pub fn reset(&mut self) {
        self.last = None;
        self.rate = 0.0;
        self.airborne = 0.0;
    }

    /// The filtered rate of the estimate, 1/s.
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// Seconds until the estimate reaches `L_max` at the current rate; infinite while it
    /// does not rise, without a limit, or before [`SETTLE_TIME`] airborne.
    pub fn time_to_exhaustion(&self, theta: f64) -> f64 {
        match self.loss_limit {
            Some(l) if self.rate > 0.0 && self.airborne >= SETTLE_TIME => {
                ((l - theta) / self.rate).max(0.0)
            }
            _ => f64::INFINITY,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn descent_time_solves_the_setpoint_law() {
        // Integrate dh/dt = -v_M tanh(K h / v_M) from 1.5 m until h_a = 0.05 m.
        let (k, v_m, h_a) = (0.5, 0.8, 0.05);
        let (mut h, mut t, dt) = (1.5_f64, 0.0, 1e-5);
        while h > h_a {
            h -= v_m * (k * h / v_m).tanh() * dt;
            t += dt;
        }
        let exact = descent_time(1.5, h_a, k, v_m);
        assert!((exact - t).abs() < 1e-3, "{exact} vs {t}");
        assert!(
            (exact - 7.1).abs() < 0.05,
            "from the cruise altitude: {exact}"
        );
        assert_eq!(descent_time(0.04, h_a, k, v_m), 0.0);
    }

    #[test]
    fn rate_and_time_to_exhaustion() {
        let mut r = ThrustReserve::new(Some(0.5));
        // A loss rising at 0.05 1/s from 0.2: after 10 time constants the filter has the
        // rate, and the limit is (0.5 - theta) / 0.05 s away.
        let h = 0.002;
        let mut theta = 0.2;
        for _ in 0..5000 {
            r.update(theta, false, h);
            theta += 0.05 * h;
        }
        // The filter's step response: the error after 10 time constants is e^-10 of 0.05.
        assert!((r.rate() - 0.05).abs() < 0.05 * 1e-4, "{}", r.rate());
        let t = r.time_to_exhaustion(0.3);
        assert!((t - 4.0).abs() < 4.0 * 1e-4, "{t}");
        // A falling or flat estimate never runs out.
        for _ in 0..5000 {
            r.update(0.3, false, h);
        }
        assert!(r.time_to_exhaustion(0.3) > 1e6);
        r.reset();
        assert_eq!(r.rate(), 0.0);
        // No limit, or a vehicle that cannot hover: no prediction.
        assert_eq!(
            ThrustReserve::new(None).time_to_exhaustion(0.3),
            f64::INFINITY
        );
        assert!(ThrustReserve::new(Some(-0.2)).loss_limit.is_none());
    }

    #[test]
    fn the_convergence_after_lift_off_is_not_a_discharge() {
        // On the ground, then airborne with the estimate rising at 0.08 1/s (learning a
        // partly drained pack): no prediction until SETTLE_TIME airborne.
        let mut r = ThrustReserve::new(Some(0.5));
        let h = 0.002;
        for _ in 0..500 {
            r.update(0.0, true, h);
        }
        let mut theta = 0.0;
        let mut t = 0.0;
        while t < SETTLE_TIME - 0.01 {
            theta += 0.08 * h;
            r.update(theta, false, h);
            t += h;
            assert_eq!(r.time_to_exhaustion(theta), f64::INFINITY, "at {t} s");
        }
        for _ in 0..10 {
            theta += 0.08 * h;
            r.update(theta, false, h);
        }
        assert!(r.time_to_exhaustion(theta).is_finite());
    }
}
