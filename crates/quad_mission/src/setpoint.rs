//! Setpoint generation, eqs. (40)-(42) of the paper, with erratum 7 (d tanh / dx = sech^2).
//!
//! Per axis i, with the mode's error `eps` and its rate `eps_dot` (eqs. 38-39, 46-53):
//!
//! ```text
//! v_d,i = -v_M tanh(K_i eps_i / v_M) + v_r,i                      (40)
//! a_d,i = -K_i sech^2(K_i eps_i / v_M) eps_dot_i + a_r,i          (41, corrected)
//! dp_d/dt = v_d                                                   (37), (42)
//! ```
//!
//! `v_M > 0` saturates the approach speed per axis, `K = diag(k_eps)` sets the linear gain
//! near the target. v_r and a_r are the trajectory feed-forward (zero outside tracking).
//!
//! p_d is integrated, not computed: it is the state of the generator. The integration uses
//! the second-order step `p_d += h v_d + h^2/2 a_d`. Initialization and resets: the manager
//! sets `p_d` to the measured position at the first step and every step while the motors
//! are off (mode 4), so the next take-off starts from where the vehicle really is. On every
//! other mode change p_d is kept (the paper's reset map is the identity), so p_d never jumps;
//! only v_d and a_d change with the mode's error (their jumps are bounded by v_M and the
//! trajectory speed).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

type V3 = Vector3<f64>;

/// The output y of eq. (42): position, velocity and acceleration setpoints (NED).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Setpoint {
    /// p_d, m.
    pub p: V3,
    /// v_d, m/s.
    pub v: V3,
    /// a_d, m/s^2.
    pub a: V3,
}

/// The setpoint generator of eqs. (40)-(42), state p_d.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SetpointGenerator {
    p_d: V3,
    initialized: bool,
}

impl Default for SetpointGenerator {
    fn default() -> Self {
        Self::new()
    }
}

/// v_d and a_d of eqs. (40)-(41) without the integration (pure function).
pub fn guidance_law(eps: &V3, eps_dot: &V3, v_r: &V3, a_r: &V3, v_m: f64, k_eps: &V3) -> (V3, V3) {
    let mut v_d = V3::zeros();
    let mut a_d = V3::zeros();
    for i in 0..3 {
        let x = k_eps[i] * eps[i] / v_m;
        let th = x.tanh();
        let sech2 = 1.0 - th * th;
        v_d[i] = -v_m * th + v_r[i];
        a_d[i] = -k_eps[i] * sech2 * eps_dot[i] + a_r[i];
    }
    (v_d, a_d)
}

impl SetpointGenerator {
    /// A generator that initializes p_d from the first [`SetpointGenerator::reset`] (or at
    /// the origin if [`SetpointGenerator::update`] comes first).
    pub fn new() -> Self {
        SetpointGenerator {
            p_d: V3::zeros(),
            initialized: false,
        }
    }

    /// Set p_d (used at the first step and while disarmed: p_d follows the vehicle).
    pub fn reset(&mut self, p: V3) {
        self.p_d = p;
        self.initialized = true;
    }

    /// Whether p_d has been set at least once.
    pub fn is_initialized(&self) -> bool {
        self.initialized
    }

    /// The current p_d.
    pub fn p_d(&self) -> V3 {
        self.p_d
    }

    /// One step of length `h`: returns (p_d(t), v_d(t), a_d(t)) and advances p_d to t + h.
    /// `v_m` must be > 0 (validated by the parameters).
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        eps: &V3,
        eps_dot: &V3,
        v_r: &V3,
        a_r: &V3,
        v_m: f64,
        k_eps: &V3,
        h: f64,
    ) -> Setpoint {
        let (v_d, a_d) = guidance_law(eps, eps_dot, v_r, a_r, v_m, k_eps);
        let out = Setpoint {
            p: self.p_d,
            v: v_d,
            a: a_d,
        };
        self.p_d += v_d * h + a_d * (0.5 * h * h);
        self.initialized = true;
        out
    }

    /// [`SetpointGenerator::update`] with the same gain on all axes.
    #[allow(clippy::too_many_arguments)]
    pub fn update_scalar(
        &mut self,
        eps: &V3,
        eps_dot: &V3,
        v_r: &V3,
        a_r: &V3,
        v_m: f64,
        k_eps: f64,
        h: f64,
    ) -> Setpoint {
        self.update(eps, eps_dot, v_r, a_r, v_m, &V3::repeat(k_eps), h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_values() {
        // K = 0.5, v_M = 0.8, eps = (1.6, -0.8, 0): x = (1, -0.5, 0).
        let mut g = SetpointGenerator::new();
        g.reset(V3::new(1.0, 2.0, -1.0));
        let eps = V3::new(1.6, -0.8, 0.0);
        let eps_dot = V3::new(0.2, 0.1, -0.3);
        let v_r = V3::new(0.5, 0.0, 0.0);
        let a_r = V3::new(0.0, 0.1, 0.0);
        let sp = g.update_scalar(&eps, &eps_dot, &v_r, &a_r, 0.8, 0.5, 0.01);
        let t1 = 1.0f64.tanh(); // 0.7615941559557649
        let t05 = 0.5f64.tanh(); // 0.46211715726000974
        assert!((sp.v.x - (-0.8 * t1 + 0.5)).abs() < 1e-15);
        assert!((sp.v.x - (-0.109_275_324_764_611_9)).abs() < 1e-12);
        assert!((sp.v.y - 0.8 * t05).abs() < 1e-15);
        assert_eq!(sp.v.z, 0.0);
        // sech^2(1) = 0.41997434161402614, sech^2(0.5) = 0.7864477329659274.
        assert!((sp.a.x - (-0.5 * 0.419_974_341_614_026_1 * 0.2)).abs() < 1e-12);
        assert!((sp.a.y - (-0.5 * 0.786_447_732_965_927_4 * 0.1 + 0.1)).abs() < 1e-12);
        assert!((sp.a.z - (-0.5 * 1.0 * -0.3)).abs() < 1e-15);
        // Output p is the state before the step; the state advances by h v + h^2/2 a.
        assert_eq!(sp.p, V3::new(1.0, 2.0, -1.0));
        let expect = V3::new(1.0, 2.0, -1.0) + sp.v * 0.01 + sp.a * 0.5e-4;
        assert!((g.p_d() - expect).norm() < 1e-15);
        // The erratum matters: sech(1) = 0.648 would give a different a_d.
        assert!((sp.a.x - (-0.5 * (1.0 / 1.0f64.cosh()) * 0.2)).abs() > 1e-2);
    }

    #[test]
    fn per_axis_gain_and_saturation() {
        let mut g = SetpointGenerator::new();
        g.reset(V3::zeros());
        let k = V3::new(0.5, 1.0, 2.0);
        let big = V3::new(1e3, -1e3, 1e3);
        let sp = g.update(
            &big,
            &V3::zeros(),
            &V3::zeros(),
            &V3::zeros(),
            0.8,
            &k,
            0.01,
        );
        assert!((sp.v - V3::new(-0.8, 0.8, -0.8)).norm() < 1e-12);
        assert_eq!(sp.a, V3::zeros());
        let small = V3::new(1e-4, 1e-4, 1e-4);
        let (v, _) = guidance_law(&small, &V3::zeros(), &V3::zeros(), &V3::zeros(), 0.8, &k);
        assert!(
            (v + k.component_mul(&small)).norm() < 1e-10,
            "linear region: v = -K eps"
        );
    }

    #[test]
    fn a_d_is_the_time_derivative_of_v_d() {
        // eps(t) = eps0 + eps_dot t with v_r const: d v_d / dt must equal a_d - a_r.
        let eps0 = V3::new(0.7, -0.3, 1.2);
        let eps_dot = V3::new(-0.4, 0.25, -0.6);
        let k = V3::new(0.5, 0.8, 0.3);
        let dt = 1e-6;
        let (v0, a0) = guidance_law(&eps0, &eps_dot, &V3::zeros(), &V3::zeros(), 0.8, &k);
        let (v1, _) = guidance_law(
            &(eps0 + eps_dot * dt),
            &eps_dot,
            &V3::zeros(),
            &V3::zeros(),
            0.8,
            &k,
        );
        assert!(((v1 - v0) / dt - a0).norm() < 1e-5);
    }

    #[test]
    fn converges_to_the_target_without_overshoot() {
        // Kinematic point p = p_d, target at the origin: eps = p_d.
        let mut g = SetpointGenerator::new();
        g.reset(V3::new(5.0, -3.0, -1.5));
        let mut last = f64::INFINITY;
        for _ in 0..6000 {
            let p = g.p_d();
            let sp = g.update_scalar(&p, &V3::zeros(), &V3::zeros(), &V3::zeros(), 0.8, 0.5, 0.01);
            assert!(sp.v.norm() <= 0.8 * 3f64.sqrt() + 1e-12);
            let d = g.p_d().norm();
            assert!(d <= last + 1e-12);
            last = d;
        }
        assert!(last < 1e-3, "{last}");
    }
}
