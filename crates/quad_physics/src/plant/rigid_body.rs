//! Rigid-body kinematics and translational dynamics of eq. (1), in NED (erratum 1).
//!
//! - `dp/dt = v`
//! - `m dv/dt = m g e3 - T R e3 + f_e` (NED, z down: thrust acts along the body's -z axis,
//!   `R e3` is the body z axis in NED, `T = lambda clamp(T_c, 0, thrust_max)`)
//! - attitude quaternion `q = (w, x, y, z)`, body (FRD) to NED, Hamilton convention:
//!   `dq/dt = 0.5 q (x) (0, omega)` with `omega` the body rates; `q` is renormalised after
//!   every internal step. `R e3 = (2 (x z + w y), 2 (y z - w x), w^2 - x^2 - y^2 + z^2) / |q|^2`
//!   (exact for any non-zero q, so the RK4 stage values need no renormalisation).
//! - body rates: `omega = omega_cmd` exactly when `rate_time_constant = 0` (the paper's
//!   assumption: set at the start of each internal step), else
//!   `d omega/dt = (omega_cmd - omega) / rate_time_constant`.
//!
//! The integrated state is one fixed-size vector (no allocation), layout below.

use crate::battery::model::BATTERY_STATES;
use nalgebra::{SVector, Vector3};

/// Length of [`StateVec`]: the 13 rigid-body states and the battery's.
pub const STATE_LEN: usize = IB + BATTERY_STATES;

/// Integrated state: position (0..3), velocity (3..6), quaternion w, x, y, z (6..10),
/// body rates (10..13), the battery model's state (13..15, its meaning the model's:
/// [`crate::battery::model::BatteryModel::state`]).
pub type StateVec = SVector<f64, STATE_LEN>;
/// Index of p_x in [`StateVec`].
pub const IP: usize = 0;
/// Index of v_x.
pub const IV: usize = 3;
/// Index of q_w.
pub const IQ: usize = 6;
/// Index of omega_x.
pub const IW: usize = 10;
/// Index of the first of the battery's [`BATTERY_STATES`] slots.
pub const IB: usize = 13;

/// Body z axis in NED, `R e3`, for a (not necessarily unit) quaternion (w, x, y, z).
pub fn body_z_axis(q: &[f64; 4]) -> Vector3<f64> {
    let [w, x, y, z] = *q;
    let n2 = w * w + x * x + y * y + z * z;
    Vector3::new(
        2.0 * (x * z + w * y),
        2.0 * (y * z - w * x),
        w * w - x * x - y * y + z * z,
    ) / n2
}

/// `0.5 q (x) (0, omega)`.
pub fn quat_derivative(q: &[f64; 4], w: &Vector3<f64>) -> [f64; 4] {
    let [qw, qx, qy, qz] = *q;
    let (wx, wy, wz) = (w.x, w.y, w.z);
    [
        -0.5 * (qx * wx + qy * wy + qz * wz),
        0.5 * (qw * wx + qy * wz - qz * wy),
        0.5 * (qw * wy + qz * wx - qx * wz),
        0.5 * (qw * wz + qx * wy - qy * wx),
    ]
}

/// Unit quaternion with w >= 0 (identity for a zero or non-finite input).
pub fn normalize(q: &[f64; 4]) -> [f64; 4] {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if !(n > 0.0 && n.is_finite()) {
        return [1.0, 0.0, 0.0, 0.0];
    }
    let s = if q[0] < 0.0 { -1.0 / n } else { 1.0 / n };
    [q[0] * s, q[1] * s, q[2] * s, q[3] * s]
}

/// Yaw angle (rad, about NED z) of a unit quaternion.
pub fn yaw(q: &[f64; 4]) -> f64 {
    let [w, x, y, z] = *q;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// Level attitude with the same yaw (the vehicle resting on its landing gear).
pub fn level_keep_yaw(q: &[f64; 4]) -> [f64; 4] {
    let psi = yaw(q);
    [(0.5 * psi).cos(), 0.0, 0.0, (0.5 * psi).sin()]
}

/// Translational acceleration, eq. (1) in NED: `g e3 - (T/m) R e3 + f_e / m`.
pub fn acceleration(
    mass: f64,
    g: f64,
    thrust: f64,
    body_z: &Vector3<f64>,
    f_e: &Vector3<f64>,
) -> Vector3<f64> {
    acceleration_from(
        &thrustless_acceleration(mass, g, f_e),
        1.0 / mass,
        thrust,
        body_z,
    )
}

/// The part of eq. (1) that does not depend on the thrust, `g e3 + f_e / m`: constant while
/// the external force is.
pub fn thrustless_acceleration(mass: f64, g: f64, f_e: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(0.0, 0.0, g) + f_e / mass
}

/// Eq. (1) from its thrust-independent part `rest` ([`thrustless_acceleration`]) and
/// `inv_mass = 1 / m`: `rest - (T / m) R e3`, a multiplication and a subtraction after the
/// thrust.
pub fn acceleration_from(
    rest: &Vector3<f64>,
    inv_mass: f64,
    thrust: f64,
    body_z: &Vector3<f64>,
) -> Vector3<f64> {
    rest - body_z * (thrust * inv_mass)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_attitude_thrust_points_up() {
        let q = [1.0, 0.0, 0.0, 0.0];
        assert_eq!(body_z_axis(&q), Vector3::new(0.0, 0.0, 1.0));
        // Hover: T = m g cancels gravity.
        let a = acceleration(0.8, 9.81, 0.8 * 9.81, &body_z_axis(&q), &Vector3::zeros());
        assert!(a.norm() < 1e-15);
        // Thrust above weight accelerates up (negative z in NED).
        let a = acceleration(0.8, 9.81, 10.0, &body_z_axis(&q), &Vector3::zeros());
        assert!(a.z < 0.0);
    }

    #[test]
    fn positive_roll_tilts_thrust_to_the_east() {
        // Positive roll (right side down, about body x = north) by 30 deg:
        // R e3 = (0, -sin phi, cos phi), so the thrust along -R e3 pushes east (+y).
        let phi: f64 = 30f64.to_radians();
        let q = [(phi / 2.0).cos(), (phi / 2.0).sin(), 0.0, 0.0];
        let bz = body_z_axis(&q);
        assert!((bz - Vector3::new(0.0, -phi.sin(), phi.cos())).norm() < 1e-15);
        let a = acceleration(1.0, 9.81, 10.0, &bz, &Vector3::zeros());
        assert!(a.y > 0.0);
        // Non-unit quaternion gives the same axis.
        let q2 = [2.0 * q[0], 2.0 * q[1], 0.0, 0.0];
        assert!((body_z_axis(&q2) - bz).norm() < 1e-15);
    }

    #[test]
    fn constant_rate_integrates_to_the_right_angle() {
        // RK4 on dq/dt = 0.5 q (0, w) for 1 s of yaw rate 1 rad/s in 1 ms steps.
        let mut q = [1.0, 0.0, 0.0, 0.0];
        let w = Vector3::new(0.0, 0.0, 1.0);
        let h = 1e-3;
        let add = |a: &[f64; 4], b: &[f64; 4], s: f64| {
            [
                a[0] + s * b[0],
                a[1] + s * b[1],
                a[2] + s * b[2],
                a[3] + s * b[3],
            ]
        };
        for _ in 0..1000 {
            let k1 = quat_derivative(&q, &w);
            let k2 = quat_derivative(&add(&q, &k1, h / 2.0), &w);
            let k3 = quat_derivative(&add(&q, &k2, h / 2.0), &w);
            let k4 = quat_derivative(&add(&q, &k3, h), &w);
            for i in 0..4 {
                q[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            q = normalize(&q);
        }
        assert!((yaw(&q) - 1.0).abs() < 1e-12, "{}", yaw(&q));
        let tilted = normalize(&[0.9, 0.3, 0.1, 0.2]);
        let level = level_keep_yaw(&tilted);
        assert!((yaw(&level) - yaw(&tilted)).abs() < 1e-12);
        assert!((body_z_axis(&level) - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-15);
        assert_eq!(normalize(&[0.0; 4]), [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(normalize(&[-2.0, 0.0, 0.0, 0.0]), [1.0, 0.0, 0.0, 0.0]);
    }
}
