//! The thrust reserve: will the thrust last until the vehicle is on the ground?
//!
//! Eq. (44) chooses the return from a calibrated endurance test at the nominal discharge
//! speed, and dT_crit lands in place at a fixed loss. When the battery drains several
//! times faster than calibrated, the loss can run from dT_crit to the point where full
//! thrust no longer carries the vehicle faster than the vehicle can land: it then falls
//! the last metre and crashes. This module predicts that case so the automaton can land in
//! place while there is still time.
//!
//! **Requirement.** A landing in place started now must be on the ground before the motors
//! at their limit deliver less than the weight: `T_down <= K T_exh`, with `T_down` the
//! descent time, `T_exh` the predicted time until the loss reaches `L_max`, and `K` the
//! safety factor of eq. (44). The automaton lands in place as soon as `K T_exh < T_down`.
//!
//! - **Loss limit** `L_max = 1 - m g / thrust_max`: above it the motors at their limit
//!   deliver less than the weight, so no controlled descent (and no braking at touchdown)
//!   is possible.
//! - **Time to touch down** from the altitude `h` with the landing mode's setpoint law
//!   (40) on the vertical axis, `dh/dt = -v_M tanh(K h / v_M)`, whose solution reaches
//!   `h_a` after `T_down = ln(sinh(K h / v_M) / sinh(K h_a / v_M)) / K` ([`descent_time`]).
//! - **Time to exhaustion along the calibrated curve** (with a calibration). The endurance
//!   test's curve `dT_fun` (eq. 44) gives the loss as a function of the hover time since a
//!   full battery; its inverse `tau(theta)` is the hover time the battery has used. A
//!   battery draining `phi` times faster than calibrated moves along the same curve at
//!   `d tau / dt = phi`: constant where the loss itself accelerates into the collapse of the
//!   knee, so a slow, noise-proof measurement of `phi` over the window [`PHI_WINDOW`]
//!   predicts the collapse before it starts:
//!   `T_exh = (tau(L_max) - tau(theta)) / phi - ESTIMATE_LAG`.
//! - **Time to exhaustion at the current rate** (always): `(L_max - theta) / r - ESTIMATE_LAG`
//!   with `r = d theta / dt` from a first-order filtered difference with the time constant
//!   [`RATE_TAU`], the linear extrapolation for a vehicle without calibration. With a
//!   calibration the smaller of the two predictions is used.
//!
//! At the nominal discharge `phi` is about 1 and `tau(L_max) - tau(theta)` is still 50 s at
//! dT_M_max = 0.20 (the shipped calibration), so the prediction is not short before the
//! paper's thresholds; at ten times the nominal speed the collapse from dT_M to `L_max` takes
//! about 8 s, and the prediction lands the vehicle in place right after the return starts.
//! The linear extrapolation alone sees the collapse only once it is under way (at a loss of
//! about 0.26 at eight to ten times the nominal speed, 2 s before `L_max`): too late to land
//! from 1.5 m.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use super::threshold::ThrustLossCurve;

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

/// How much the estimate trails the true loss, s: the dominant time constant of the
/// estimation loop ([`RATE_TAU`]). The thrust runs out this much before the estimate says.
pub const ESTIMATE_LAG: f64 = RATE_TAU;

/// Window over which the discharge speed `phi` along the calibrated curve is measured, s:
/// the slope of a least-squares line through the samples `tau(theta)` of the window (the
/// line's value now is also the `tau` the prediction starts from).
///
/// Requirement: a manoeuvre's excursion of the estimate must neither make the prediction
/// short at the nominal discharge nor delay it by more than a second at ten times the
/// nominal discharge. The largest excursions measured on the missions are dips of 0.005 (the
/// return starts) to 0.010 (the descent starts) for about 1 s; in the flat part of the curve
/// (slope 1.9e-4 1/s) a dip of 0.010 is 53 s of `tau`. Two samples of a line fitted to
/// `n = W / PHI_SAMPLE + 1` samples over `W` have at most the leverage
/// `2 (1/n + 3/n)` on its end value and `2 (W/2) / (n W^2 / 12)` on its slope, so a dip at
/// the end moves the end value by `424 / n` s and the slope by `636 / (n W)`: with W = 30 s
/// (n = 61) by 7 s and 0.35. At ten times the nominal speed 7 s of `tau` are 0.7 s of
/// prediction; at the nominal speed the prediction at dT_M_max = 0.20 (50 s of hover left
/// to `L_max`) stays at 50 / 1.35 - 1 = 36 s, far above the descent budget `T_down / K` =
/// 7.9 s. The window is full 35 s after lift-off, before the collapse of the shortest
/// cycle of interest (55 s airborne at ten times the nominal discharge).
pub const PHI_WINDOW: f64 = 30.0;

/// Interval of the `tau` samples kept over [`PHI_WINDOW`], s.
pub const PHI_SAMPLE: f64 = 0.5;

/// The line `tau = tau + phi (t - t)` fitted to the samples of the window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Fit {
    /// Airborne time of the newest sample, s.
    t: f64,
    /// The line's `tau` there, s.
    tau: f64,
    /// Its slope, the discharge speed.
    phi: f64,
}

/// Time for the setpoint law (40) with gain `k` (1/s) and speed limit `v_m` (m/s) to bring
/// the altitude from `h` down to `h_a` (s); 0 at or below `h_a`.
///
/// `ln(sinh(a) / sinh(b)) = (a - b) + ln((1 - e^(-2a)) / (1 - e^(-2b)))` with
/// `a = K h / v_M`, `b = K h_a / v_M`: finite where `sinh(a)` overflows (`a` > 710, e.g.
/// 7 m at K = 10, v_M = 0.1), and accurate for small `b` through `exp_m1`.
pub fn descent_time(h: f64, h_a: f64, k: f64, v_m: f64) -> f64 {
    if h <= h_a || h_a <= 0.0 {
        return 0.0;
    }
    let (a, b) = (k * h / v_m, k * h_a / v_m);
    ((a - b) + ((-2.0 * a).exp_m1() / (-2.0 * b).exp_m1()).ln()) / k
}

/// An upper bound of [`descent_time`] by algebra alone (one square root, no `sinh` or `ln`),
/// so the reserve check can skip the exact time while the reserve is far from short.
///
/// With `a = K h / v_M > b = K h_a / v_M > 0`:
/// `sinh(a) / sinh(b) = e^(a - b) (1 - e^(-2a)) / (1 - e^(-2b)) <= e^(a - b) / (1 - e^(-2b))`;
/// `1 - e^(-x) >= x / (1 + x)` (from `e^x >= 1 + x`), so with `x = 2b`, `y = (1 + x) / x`:
/// `T_down <= (a - b) / K + ln(y) / K`, and `ln(y) <= (y - 1) / sqrt(y)` for `y >= 1`. Hence
/// `T_down <= (h - h_a) / v_M + (y - 1) / (K sqrt(y))`: 9.6 s against the exact 7.1 s from
/// 1.5 m with the default landing gains. 0 where [`descent_time`] is 0.
pub fn descent_time_bound(h: f64, h_a: f64, k: f64, v_m: f64) -> f64 {
    if h <= h_a || h_a <= 0.0 {
        return 0.0;
    }
    let x = 2.0 * k * h_a / v_m;
    let y = (1.0 + x) / x;
    (h - h_a) / v_m + (y - 1.0) / (k * y.sqrt())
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
    /// The calibrated loss curve dT_fun (eq. 44), for the prediction along it.
    curve: Option<ThrustLossCurve>,
    /// `(airborne time, tau(theta))` every [`PHI_SAMPLE`] s over the last [`PHI_WINDOW`] s.
    history: VecDeque<(f64, f64)>,
    /// The line through `history` once it spans the window.
    fit: Option<Fit>,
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
            curve: None,
            history: VecDeque::new(),
            fit: None,
        }
    }

    /// Predict also along the calibrated loss curve (see the module documentation).
    pub fn with_curve(mut self, curve: ThrustLossCurve) -> Self {
        self.curve = Some(curve);
        self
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
        if self.airborne < SETTLE_TIME {
            self.history.clear();
            self.fit = None;
        } else if let Some(curve) = &self.curve {
            let due = self
                .history
                .back()
                .is_none_or(|(t, _)| self.airborne - t >= PHI_SAMPLE - 1e-9);
            if due {
                self.history
                    .push_back((self.airborne, hover_time(curve, theta)));
                while self
                    .history
                    .front()
                    .is_some_and(|(t, _)| self.airborne - t > PHI_WINDOW + 1e-9)
                {
                    self.history.pop_front();
                }
                self.fit = fit_line(&self.history);
            }
        }
    }

    /// Forget the history (a fresh battery: the estimate jumps back to its initial value).
    pub fn reset(&mut self) {
        self.last = None;
        self.rate = 0.0;
        self.airborne = 0.0;
        self.history.clear();
        self.fit = None;
    }

    /// The filtered rate of the estimate, 1/s.
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// The discharge speed along the calibrated curve, `d tau / dt` over the last
    /// [`PHI_WINDOW`] s (about 1 at the calibrated discharge); `None` without a curve or
    /// before the window is full.
    pub fn discharge_speed(&self) -> Option<f64> {
        self.fit.map(|f| f.phi)
    }

    /// Seconds until the true loss reaches `L_max` (see the module documentation): the
    /// smaller of the prediction at the current rate and the one along the calibrated curve;
    /// infinite while the estimate does not rise, without a limit, or before [`SETTLE_TIME`]
    /// airborne.
    pub fn time_to_exhaustion(&self, theta: f64) -> f64 {
        let l = match self.loss_limit {
            Some(l) if self.airborne >= SETTLE_TIME => l,
            _ => return f64::INFINITY,
        };
        let linear = if self.rate > 0.0 {
            ((l - theta) / self.rate - ESTIMATE_LAG).max(0.0)
        } else {
            f64::INFINITY
        };
        let along_curve = match (self.curve.as_ref(), self.fit) {
            (Some(curve), Some(f)) if f.phi > 0.0 => {
                let tau_now = f.tau + f.phi * (self.airborne - f.t);
                let left = hover_time(curve, l) - tau_now;
                (left / f.phi - ESTIMATE_LAG).max(0.0)
            }
            _ => f64::INFINITY,
        };
        linear.min(along_curve)
    }
}

/// The least-squares line through `samples` once they span [`PHI_WINDOW`] (to half a
/// sample interval).
fn fit_line(samples: &VecDeque<(f64, f64)>) -> Option<Fit> {
    let (&(t0, _), &(t1, _)) = (samples.front()?, samples.back()?);
    if t1 - t0 < PHI_WINDOW - 0.5 * PHI_SAMPLE {
        return None;
    }
    let n = samples.len() as f64;
    let (st, sy) = samples
        .iter()
        .fold((0.0, 0.0), |(a, b), &(t, y)| (a + t, b + y));
    let (tm, ym) = (st / n, sy / n);
    let (sxx, sxy) = samples.iter().fold((0.0, 0.0), |(a, b), &(t, y)| {
        (a + (t - tm).powi(2), b + (t - tm) * (y - ym))
    });
    let phi = sxy / sxx;
    Some(Fit {
        t: t1,
        tau: ym + phi * (t1 - tm),
        phi,
    })
}

/// `tau(loss)`: the hover time at which the calibrated curve reaches `loss`; the end of the
/// curve for a loss beyond it (the calibration knows nothing later: the battery is
/// treated as spent there).
fn hover_time(curve: &ThrustLossCurve, loss: f64) -> f64 {
    curve.time_at(loss).unwrap_or(curve.knots[3])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_descent_time_bound_is_above_the_exact_time() {
        let mut worst = f64::INFINITY;
        for &h_a in &[0.01, 0.05, 0.2, 1.0] {
            for &k in &[0.1, 0.5, 2.0, 10.0] {
                for &v_m in &[0.1, 0.8, 3.0] {
                    for i in 1..200 {
                        let h = h_a * (1.0 + 0.05 * i as f64 * i as f64);
                        let exact = descent_time(h, h_a, k, v_m);
                        let bound = descent_time_bound(h, h_a, k, v_m);
                        assert!(
                            exact.is_finite() && exact > 0.0 && bound >= exact,
                            "h {h} h_a {h_a} k {k} v_m {v_m}: {exact} {bound}"
                        );
                        worst = worst.min(bound - exact);
                    }
                }
            }
        }
        assert!(worst >= 0.0, "{worst}");
        // At the defaults from 1.5 m the bound is within 3 s of the exact 7.1 s.
        let (exact, bound) = (
            descent_time(1.5, 0.05, 0.5, 0.8),
            descent_time_bound(1.5, 0.05, 0.5, 0.8),
        );
        assert!(
            (7.0..7.2).contains(&exact) && bound - exact < 3.0,
            "{exact} {bound}"
        );
        assert_eq!(descent_time_bound(0.05, 0.05, 0.5, 0.8), 0.0);
    }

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
        // (0.5 - 0.3) / 0.05 = 4 s for the estimate, ESTIMATE_LAG less for the loss.
        assert!((t - (4.0 - ESTIMATE_LAG)).abs() < 4.0 * 1e-4, "{t}");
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

    /// The shipped calibration's curve (fmu_build's endurance test of the default plant).
    fn shipped_curve() -> ThrustLossCurve {
        ThrustLossCurve {
            knots: [0.1, 65.8, 585.0, 637.6],
            values: [0.0, 0.1001, 0.1995, 0.5237],
            slopes: [0.00424, 0.0001885, 0.0001866, 0.01757],
        }
    }

    /// Flies `secs` s airborne with the loss on the curve at `phi` times its speed from the
    /// hover time `tau0`, `dip` subtracted from the estimate during `dip_at`; returns the
    /// reserve and the last estimate.
    fn fly_along(
        phi: f64,
        tau0: f64,
        secs: f64,
        dip: f64,
        dip_at: (f64, f64),
    ) -> (ThrustReserve, f64) {
        let curve = shipped_curve();
        let mut r = ThrustReserve::new(Some(1.0 - 0.8 * 9.81 / 16.0)).with_curve(curve.clone());
        let h = 0.01;
        let mut theta = 0.0;
        for k in 0..(secs / h).round() as usize {
            let t = k as f64 * h;
            let d = if t >= dip_at.0 && t < dip_at.1 {
                dip
            } else {
                0.0
            };
            theta = curve.eval(tau0 + phi * t) - d;
            r.update(theta, false, h);
        }
        (r, theta)
    }

    #[test]
    fn the_discharge_speed_along_the_curve_predicts_the_collapse() {
        let l_max = 1.0 - 0.8 * 9.81 / 16.0;
        let tau_l = hover_time(&shipped_curve(), l_max);
        // Ten times the calibrated speed, 40 s airborne, ending in the flat part short of the
        // knee: phi is read exactly, and the prediction is the hover time left over phi,
        // less the estimate's lag, although the loss still rises slowly.
        let (r, theta) = fly_along(10.0, 150.0, 40.0, 0.0, (0.0, 0.0));
        let phi = r.discharge_speed().unwrap();
        assert!((phi - 10.0).abs() < 1e-3, "{phi}");
        let left = (tau_l - 550.0) / 10.0 - ESTIMATE_LAG;
        let t = r.time_to_exhaustion(theta);
        assert!((t - left).abs() < 0.01, "{t} vs {left}");
        // The linear extrapolation of the same estimate sees hundreds of seconds.
        let linear = (l_max - theta) / r.rate() - ESTIMATE_LAG;
        assert!(linear > 100.0, "{linear}");
        // No prediction along the curve before the window is full.
        let (r, theta) = fly_along(10.0, 150.0, SETTLE_TIME + PHI_WINDOW - 1.0, 0.0, (0.0, 0.0));
        assert!(r.discharge_speed().is_none());
        assert!(r.time_to_exhaustion(theta) > 100.0);
    }

    #[test]
    fn a_manoeuvre_dip_of_the_estimate_does_not_make_the_nominal_reserve_short() {
        // Nominal speed, arriving at dT_M_max = 0.20 (hover time 587 s) after 40 s, with a
        // dip of 0.010 for 1 s at the start of the window (it raises phi the most) or at its
        // end: the prediction stays far above T_down / K = 7.9 s from 1.5 m.
        let budget = descent_time(1.5, 0.05, 0.5, 0.8) / 0.9;
        for dip_at in [(10.0, 11.0), (39.0, 40.0)] {
            let (r, theta) = fly_along(1.0, 547.0, 40.0, 0.010, dip_at);
            let phi = r.discharge_speed().unwrap();
            assert!((phi - 1.0).abs() < 0.36, "dip at {dip_at:?}: phi {phi}");
            let t = r.time_to_exhaustion(theta);
            assert!(t > 3.0 * budget, "dip at {dip_at:?}: {t} s");
        }
    }
}
