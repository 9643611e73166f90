//! Attitude planning and the body-rate law (the inner loop the paper takes from its
//! ref. \[17\] and assumes fast: R ~ R_d).
//!
//! - [`desired_attitude`]: `R_d = [b1_d, b2_d, b3_d]` with `b3_d = -Phi` (body z down,
//!   thrust along -b3 = the desired thrust direction `Phi = f_d/|f_d|`), and heading from
//!   the yaw setpoint: `b2_d = b3_d x b1_c / |.|`, `b1_d = b2_d x b3_d`,
//!   `b1_c = (cos yaw, sin yaw, 0)` (the usual geometric-control construction).
//! - [`AttitudeController::rate_command`]: quaternion law in the body frame,
//!   `q_e = q^-1 q_d` (the rotation from the current to the desired body frame, in body
//!   coordinates), taken on the shortest path (`q_e.w >= 0`), rotation vector
//!   `phi = angle * axis` of `q_e`, and
//!   `omega_cmd = K phi + q_e omega_ff`, `omega_ff` the desired body rate expressed in the
//!   desired body frame (rotated into the current body frame). The command is saturated in
//!   norm at `omega_max` (direction kept). With `omega = omega_cmd` exactly (the plant's
//!   default), each rotation-vector component decays like `exp(-k t)` near the target; from
//!   large errors the rate is `omega_max` along the error axis.
//!
//! Inputs are raw quaternions: a zero, non-finite or otherwise invalid attitude or
//! setpoint (an all-zero first exchange from a Jacobi master) gives zero rates and a
//! status saying so; the output is never NaN.

use nalgebra::{Quaternion, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Quaternions with a norm below this are "no measurement".
pub const MIN_QUATERNION_NORM: f64 = 1e-6;

/// Desired attitude `R_d` (body -> NED) for the thrust direction `thrust_dir` (NED, need not
/// be normalized) and heading `yaw` (rad). An invalid (zero, non-finite) direction gives
/// level attitude; a non-finite yaw counts as 0; a horizontal thrust along the heading (the
/// degenerate case of the construction) uses the heading's perpendicular for `b2_d`.
pub fn desired_attitude(thrust_dir: &Vector3<f64>, yaw: f64) -> UnitQuaternion<f64> {
    let yaw = if yaw.is_finite() { yaw } else { 0.0 };
    let n = thrust_dir.norm();
    let b3 = if n.is_finite() && n > 1e-12 {
        -thrust_dir / n
    } else {
        Vector3::z()
    };
    let b1c = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
    let c = b3.cross(&b1c);
    let b2 = if c.norm() > 1e-6 {
        c.normalize()
    } else {
        // Thrust horizontal along the heading: take b2 along the heading's perpendicular,
        // made orthogonal to b3.
        let b2c = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
        (b2c - b3 * b3.dot(&b2c)).normalize()
    };
    let b1 = b2.cross(&b3);
    let r = Rotation3::from_basis_unchecked(&[b1, b2, b3]);
    UnitQuaternion::from_rotation_matrix(&r)
}

/// Desired body rate (in the desired body frame) from two successive desired attitudes
/// `h` seconds apart: `2 log(q_prev^-1 q_d) / h` on the shortest path. Zero for invalid
/// inputs or `h <= 0`. Use as the feed-forward of [`AttitudeController::rate_command`].
pub fn desired_rate_feedforward(
    q_d_prev: &UnitQuaternion<f64>,
    q_d: &UnitQuaternion<f64>,
    h: f64,
) -> Vector3<f64> {
    if !(h.is_finite() && h > 0.0) {
        return Vector3::zeros();
    }
    let w = rotation_vector(&(q_d_prev.inverse() * q_d)) / h;
    if w.iter().all(|x| x.is_finite()) {
        w
    } else {
        Vector3::zeros()
    }
}

/// Rotation vector (angle * axis) of a unit quaternion, on the shortest path (angle <= pi).
fn rotation_vector(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = q.quaternion();
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let s = v.norm();
    if s < 1e-12 {
        return v * 2.0;
    }
    v * (2.0 * s.atan2(w) / s)
}

/// Normalize a raw quaternion, or `None` if it is not a valid attitude.
pub fn normalize_quaternion(q: &Quaternion<f64>) -> Option<UnitQuaternion<f64>> {
    let n = q.norm();
    if n.is_finite() && n > MIN_QUATERNION_NORM {
        Some(UnitQuaternion::new_unchecked(q / n))
    } else {
        None
    }
}

/// Outcome of a rate-command evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AttitudeStatus {
    /// Normal.
    Ok,
    /// The command was limited to `omega_max`.
    Saturated,
    /// The measured attitude was zero or not finite: zero rates.
    InvalidAttitude,
    /// The desired attitude was zero or not finite: zero rates.
    InvalidSetpoint,
}

/// A body-rate command and how it was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RateCommand {
    /// Body-rate command `omega_cmd` (rad/s, FRD).
    pub omega: Vector3<f64>,
    /// Rotation vector of the attitude error `q^-1 q_d` (rad, body frame).
    pub error: Vector3<f64>,
    /// Status.
    pub status: AttitudeStatus,
}

/// Proportional attitude law on the quaternion error with rate feed-forward and saturation.
///
/// Defaults: `k = (38, 38, 4)` 1/s (roll, pitch, yaw). Requirement (time-scale separation,
/// docs/controllers.md): the roll/pitch loop, a first-order lag `1 / (1 + s / k)` on the
/// thrust direction, at least three times faster than the horizontal position loop's
/// crossover (12.6 rad/s), so the position loop sees `R ~ R_d` and the lag costs it at
/// most `atan(1/3)` = 18 deg at crossover: `k >= 37.8`. The horizontal loop then keeps a
/// phase margin of 65 deg (83 without the lag). `k h = 0.38` at the largest communication
/// step, 10 ms: inside the limit `k h < 1` of the sampled loop with the one-step delay of
/// the co-simulation. `omega_max = 3.5 rad/s` (200 deg/s, a typical autopilot rate limit).
/// Yaw (4 1/s) is not coupled to the position loop and keeps its slower gain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AttitudeController {
    /// Proportional gains per body axis (1/s), each >= 0.
    pub k: Vector3<f64>,
    /// Norm limit of the rate command (rad/s), > 0.
    pub omega_max: f64,
}

impl Default for AttitudeController {
    fn default() -> Self {
        AttitudeController {
            k: Vector3::new(38.0, 38.0, 4.0),
            omega_max: 3.5,
        }
    }
}

impl AttitudeController {
    /// A controller with the same gain `k` on all axes (the interface's `att.k`).
    pub fn new(k: f64, omega_max: f64) -> Result<Self, super::ControlError> {
        Self::with_gains(Vector3::repeat(k), omega_max)
    }

    /// A controller with per-axis gains.
    pub fn with_gains(k: Vector3<f64>, omega_max: f64) -> Result<Self, super::ControlError> {
        if k.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
            return Err(super::ControlError::Param(quad_core::ParamError::new(
                "att.k",
                format!(
                    "must be finite and >= 0 on every axis, got {}",
                    k.transpose()
                ),
            )));
        }
        if !(omega_max.is_finite() && omega_max > 0.0) {
            return Err(super::ControlError::Param(quad_core::ParamError::new(
                "omega_max",
                format!("must be finite and > 0, got {omega_max}"),
            )));
        }
        Ok(AttitudeController { k, omega_max })
    }

    /// Body-rate command from the measured attitude `q`, the desired attitude `q_d` (both
    /// body -> NED, raw, normalized here) and the desired body rate `omega_ff` (in the
    /// desired body frame; non-finite counts as zero).
    pub fn rate_command(
        &self,
        q: &Quaternion<f64>,
        q_d: &Quaternion<f64>,
        omega_ff: &Vector3<f64>,
    ) -> RateCommand {
        let zero = |status| RateCommand {
            omega: Vector3::zeros(),
            error: Vector3::zeros(),
            status,
        };
        let Some(q) = normalize_quaternion(q) else {
            return zero(AttitudeStatus::InvalidAttitude);
        };
        let Some(q_d) = normalize_quaternion(q_d) else {
            return zero(AttitudeStatus::InvalidSetpoint);
        };
        let q_e = q.inverse() * q_d;
        let error = rotation_vector(&q_e);
        let ff = if omega_ff.iter().all(|x| x.is_finite()) {
            q_e.transform_vector(omega_ff)
        } else {
            Vector3::zeros()
        };
        let mut omega = self.k.component_mul(&error) + ff;
        let mut status = AttitudeStatus::Ok;
        let n = omega.norm();
        if n > self.omega_max {
            omega *= self.omega_max / n;
            status = AttitudeStatus::Saturated;
        }
        if omega.iter().any(|x| !x.is_finite()) {
            return zero(AttitudeStatus::InvalidSetpoint);
        }
        RateCommand {
            omega,
            error,
            status,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    /// Integrate dq/dt = 1/2 q (0, omega) exactly over h for constant body rate.
    fn propagate(q: &UnitQuaternion<f64>, omega: &Vector3<f64>, h: f64) -> UnitQuaternion<f64> {
        q * UnitQuaternion::from_scaled_axis(omega * h)
    }

    #[test]
    fn desired_attitude_axes() {
        // Hover: thrust straight up (NED -z), yaw 0 -> identity.
        let q = desired_attitude(&Vector3::new(0.0, 0.0, -1.0), 0.0);
        assert!(q.angle() < 1e-12);
        // Body -z along the thrust direction, heading kept.
        for (dir, yaw) in [
            (Vector3::new(0.3, -0.2, -1.0), 0.7),
            (Vector3::new(-1.0, 0.5, -0.2), -2.0),
            (Vector3::new(1.0, 0.0, 0.0), 0.0), // degenerate: horizontal along heading
        ] {
            let q = desired_attitude(&dir, yaw);
            let minus_b3 = -(q * Vector3::z());
            assert!(
                (minus_b3 - dir.normalize()).norm() < 1e-9,
                "{minus_b3} {dir}"
            );
            let b1 = q * Vector3::x();
            let b2 = q * Vector3::y();
            if dir.x.abs() < 0.9 {
                // b2 is perpendicular to the heading, b1 points along it (b1 lies in the
                // plane of the heading and b3).
                let heading = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
                assert!(b2.dot(&heading).abs() < 1e-9);
                assert!(b1.dot(&heading) > 0.0);
            }
            assert!((q.quaternion().norm() - 1.0).abs() < 1e-12);
        }
        // Invalid input: level.
        let q = desired_attitude(&Vector3::new(f64::NAN, 0.0, 0.0), f64::NAN);
        assert!(q.angle() < 1e-12);
        let q = desired_attitude(&Vector3::zeros(), FRAC_PI_2);
        assert!((q.angle() - FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn converges_from_90_deg_and_saturates() {
        let ctl = AttitudeController::default();
        let q_d = UnitQuaternion::from_euler_angles(0.2, -0.1, 1.0);
        let mut q = q_d * UnitQuaternion::from_euler_angles(FRAC_PI_2, 0.0, 0.0);
        let h = 0.002;
        let mut saturated_steps = 0;
        let mut t = 0.0;
        let mut t_settle = None;
        while t < 3.0 {
            let cmd = ctl.rate_command(q.quaternion(), q_d.quaternion(), &Vector3::zeros());
            assert!(cmd.omega.norm() <= ctl.omega_max * (1.0 + 1e-12));
            if cmd.status == AttitudeStatus::Saturated {
                saturated_steps += 1;
                assert!((cmd.omega.norm() - ctl.omega_max).abs() < 1e-9);
            }
            q = propagate(&q, &cmd.omega, h);
            t += h;
            if t_settle.is_none() && q.angle_to(&q_d) < 0.01 {
                t_settle = Some(t);
            }
        }
        // Saturated at the start (90 deg * 8 1/s = 12.6 rad/s > 3.5).
        assert!(saturated_steps > 50, "{saturated_steps}");
        let err = q.angle_to(&q_d);
        assert!(err < 1e-6, "final error {err}");
        // Saturated slew of ~(pi/2 - 3.5/8) rad at 3.5 rad/s, then exp(-8 t) to 0.01 rad.
        let ts = t_settle.unwrap();
        assert!(ts < 1.2, "settle {ts}");
    }

    #[test]
    fn shortest_rotation_and_feedforward() {
        let ctl = AttitudeController::with_gains(Vector3::repeat(1.0), 100.0).unwrap();
        let q = UnitQuaternion::identity();
        // 350 deg about z is -10 deg: command must be negative.
        let q_d = UnitQuaternion::from_euler_angles(0.0, 0.0, 350f64.to_radians());
        let cmd = ctl.rate_command(q.quaternion(), q_d.quaternion(), &Vector3::zeros());
        assert!(
            (cmd.omega.z + 10f64.to_radians()).abs() < 1e-9,
            "{}",
            cmd.omega
        );
        // Same attitude with the sign-flipped quaternion (double cover).
        let neg = -*q_d.quaternion();
        let cmd2 = ctl.rate_command(q.quaternion(), &neg, &Vector3::zeros());
        assert!((cmd.omega - cmd2.omega).norm() < 1e-12);
        // At the target, the feed-forward passes through (rotated into the body frame).
        let ff = Vector3::new(0.1, -0.2, 0.3);
        let cmd = ctl.rate_command(q_d.quaternion(), q_d.quaternion(), &ff);
        assert!((cmd.omega - ff).norm() < 1e-12);
        // Feed-forward from successive setpoints.
        let q1 = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5);
        let q2 = q1 * UnitQuaternion::from_scaled_axis(Vector3::new(0.01, 0.0, 0.02));
        let w = desired_rate_feedforward(&q1, &q2, 0.01);
        assert!((w - Vector3::new(1.0, 0.0, 2.0)).norm() < 1e-9, "{w}");
        assert_eq!(desired_rate_feedforward(&q1, &q2, 0.0), Vector3::zeros());
        // Tracking a rotating setpoint with feed-forward: error stays tiny.
        let ctl = AttitudeController::default();
        let rate = Vector3::new(0.0, 0.0, 1.0);
        let mut qd = UnitQuaternion::identity();
        let mut q = qd;
        let h = 0.002;
        for _ in 0..1000 {
            let cmd = ctl.rate_command(q.quaternion(), qd.quaternion(), &rate);
            q = propagate(&q, &cmd.omega, h);
            qd = propagate(&qd, &rate, h);
        }
        assert!(q.angle_to(&qd) < 1e-9);
        let _ = PI;
    }

    #[test]
    fn invalid_inputs_give_zero_rates() {
        let ctl = AttitudeController::default();
        let good = Quaternion::new(1.0, 0.0, 0.0, 0.0);
        let zero = Quaternion::new(0.0, 0.0, 0.0, 0.0);
        let nan = Quaternion::new(f64::NAN, 0.0, 0.0, 0.0);
        let inf = Quaternion::new(f64::INFINITY, 1.0, 0.0, 0.0);
        for (q, qd, status) in [
            (zero, good, AttitudeStatus::InvalidAttitude),
            (nan, good, AttitudeStatus::InvalidAttitude),
            (inf, good, AttitudeStatus::InvalidAttitude),
            (good, zero, AttitudeStatus::InvalidSetpoint),
            (good, nan, AttitudeStatus::InvalidSetpoint),
        ] {
            let cmd = ctl.rate_command(&q, &qd, &Vector3::zeros());
            assert_eq!(cmd.status, status);
            assert_eq!(cmd.omega, Vector3::zeros());
        }
        // Non-normalized but valid quaternion works; NaN feed-forward ignored. (An error
        // of 0.05 rad stays below the rate limit: 38 x 0.05 = 1.9 < 3.5 rad/s.)
        let q = Quaternion::new(2.0, 0.0, 0.0, 0.0);
        let qd = UnitQuaternion::from_euler_angles(0.05, 0.0, 0.0);
        let cmd = ctl.rate_command(&q, qd.quaternion(), &Vector3::new(f64::NAN, 0.0, 0.0));
        assert_eq!(cmd.status, AttitudeStatus::Ok);
        assert!((cmd.omega.x - ctl.k.x * 0.05).abs() < 1e-9, "{}", cmd.omega);
        assert!(AttitudeController::new(-1.0, 3.0).is_err());
        let e = AttitudeController::new(5.0, 0.0).unwrap_err();
        assert!(e.to_string().contains("omega_max"));
    }

    #[test]
    fn serde_round_trip() {
        let ctl = AttitudeController::default();
        let s = serde_json::to_string(&ctl).unwrap();
        let back: AttitudeController = serde_json::from_str(&s).unwrap();
        assert_eq!(ctl, back);
    }
}
