//! Projection operator for the scalar estimate `theta_hat` (Lavretsky & Wise, "Robust and
//! Adaptive Control", sec. 11.4; the paper's ref. \[22, p. 239\]).
//!
//! Smooth projection with a boundary layer. With centre `c = (theta_min + theta_max)/2`,
//! half-width `d = (theta_max - theta_min)/2` and inner half-width `d_in = (1 - eps) d`,
//! the convex function
//!
//! ```text
//! f(theta) = ((theta - c)^2 - d_in^2) / (d^2 - d_in^2)
//! ```
//!
//! is `<= 0` on the inner set `|theta - c| <= d_in`, `0..1` in the boundary layer and `1`
//! on the bounds. The operator is
//!
//! ```text
//! Proj(theta, y) = y (1 - f(theta))   if f(theta) > 0 and y f'(theta) > 0  (pointing out)
//!                = y                  otherwise,
//! ```
//!
//! so the outward rate fades to zero at the bound and the continuous-time flow never leaves
//! `[theta_min, theta_max]`; for any `Theta` in the inner set,
//! `(theta - Theta)(Proj(theta, y) - y) <= 0`, which keeps the Lyapunov derivative of the
//! adaptive laws non-positive. In discrete time a projected Euler step could still step over
//! the bound, so [`Projection::step`] finally clamps to `[theta_min, theta_max]`: the
//! estimate never leaves the set, whatever the step size.
//!
//! `eps` in (0, 1]; `eps = 1` spreads the layer over the whole set. If
//! `theta_min == theta_max` the estimate is pinned.

use serde::{Deserialize, Serialize};

/// Smooth projection on `[min, max]` with boundary-layer fraction `epsilon`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Projection {
    /// Lower bound `theta_min`.
    pub min: f64,
    /// Upper bound `theta_max`.
    pub max: f64,
    /// Boundary-layer width as a fraction of the half-width, in (0, 1].
    pub epsilon: f64,
}

impl Projection {
    /// A projection on `[min, max]`. The caller validates `min <= max` and
    /// `0 < epsilon <= 1` (see `PositionController::new`).
    pub fn new(min: f64, max: f64, epsilon: f64) -> Self {
        Projection { min, max, epsilon }
    }

    /// The convex function `f` (see the module docs). Returns `None` for a degenerate set.
    fn f(&self, theta: f64) -> Option<f64> {
        let d = 0.5 * (self.max - self.min);
        if d <= 0.0 {
            return None;
        }
        let c = 0.5 * (self.max + self.min);
        let d_in = (1.0 - self.epsilon) * d;
        Some(((theta - c).powi(2) - d_in * d_in) / (d * d - d_in * d_in))
    }

    /// The continuous projection `Proj(theta, y)` of the update direction `y`.
    pub fn apply(&self, theta: f64, y: f64) -> f64 {
        let Some(f) = self.f(theta) else {
            return 0.0;
        };
        let c = 0.5 * (self.max + self.min);
        let outward = y * (theta - c) > 0.0;
        if f > 0.0 && outward {
            y * (1.0 - f).max(0.0)
        } else {
            y
        }
    }

    /// One projected Euler step `theta + h Proj(theta, y)`, clamped to the set. Non-finite
    /// inputs leave `theta` (clamped) unchanged.
    pub fn step(&self, theta: f64, y: f64, h: f64) -> f64 {
        let theta = self.clamp(theta);
        if !y.is_finite() || !h.is_finite() || h <= 0.0 {
            return theta;
        }
        self.clamp(theta + h * self.apply(theta, y))
    }

    /// Clamp to `[min, max]` (NaN goes to `min`).
    pub fn clamp(&self, theta: f64) -> f64 {
        if theta.is_nan() {
            self.min
        } else {
            theta.max(self.min).min(self.max)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_inside_and_fades_at_bound() {
        let p = Projection::new(0.0, 4.0, 0.1);
        // Inner set: untouched.
        assert_eq!(p.apply(2.0, 5.0), 5.0);
        assert_eq!(p.apply(0.3, -5.0), -5.0);
        // On the bound, outward: zero; inward: untouched.
        assert!(p.apply(4.0, 5.0).abs() < 1e-12);
        assert_eq!(p.apply(4.0, -5.0), -5.0);
        assert!(p.apply(0.0, -5.0).abs() < 1e-12);
        assert_eq!(p.apply(0.0, 5.0), 5.0);
        // In the layer: scaled between.
        let mid = p.apply(3.9, 1.0);
        assert!(mid > 0.0 && mid < 1.0, "{mid}");
    }

    #[test]
    fn never_leaves_the_set() {
        let p = Projection::new(0.0, 4.0, 0.1);
        let mut theta = 3.0;
        for i in 0..10_000 {
            // Huge pushes both ways, large steps.
            let y = if (i / 100) % 2 == 0 { 1e6 } else { -1e6 };
            theta = p.step(theta, y, 0.01);
            assert!((0.0..=4.0).contains(&theta), "{theta}");
        }
        // NaN is replaced by the lower bound before the step.
        assert_eq!(p.step(f64::NAN, -1.0, 0.01), 0.0);
        assert_eq!(p.step(f64::NAN, 1.0, 0.01), 0.01);
        assert_eq!(p.step(2.0, f64::NAN, 0.01), 2.0);
        assert_eq!(p.step(9.0, 0.0, 0.01), 4.0);
        // Degenerate set pins the value.
        let pin = Projection::new(1.0, 1.0, 0.1);
        assert_eq!(pin.step(1.0, 100.0, 0.1), 1.0);
    }

    #[test]
    fn lyapunov_inequality() {
        // (theta - Theta)(Proj(theta, y) - y) <= 0 for Theta in the inner set.
        let p = Projection::new(-1.0, 3.0, 0.2);
        for i in 0..=40 {
            let theta = -1.0 + 4.0 * i as f64 / 40.0;
            for star in [-0.5, 0.0, 1.0, 2.5] {
                for y in [-3.0, -0.1, 0.1, 3.0] {
                    let v = (theta - star) * (p.apply(theta, y) - y);
                    assert!(v <= 1e-12, "theta {theta} star {star} y {y}: {v}");
                }
            }
        }
    }
}
