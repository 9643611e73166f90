//! The tilt bound on the force of eq. (11).
//!
//! The motors push only along the body's thrust axis, one way. Eq. (11) takes the thrust
//! direction from the demanded force `f_0 = m (a_d - g e3) + u_bl` whatever it is: when the
//! position and velocity errors together ask for more than gravity downwards, or for a
//! horizontal force much larger than the vertical one, `Phi = f_0 / |f_0|` points below the
//! horizon or close to it, and the vehicle rolls over and falls (a touchdown at 12.8 m/s
//! was measured after an emergency landing started during the climb of a return's turn).
//!
//! Requirement: never command an attitude from which full thrust cannot hold the altitude.
//! At a tilt `alpha` the motors at their limit lift `thrust_max cos(alpha)`, so the thrust
//! axis must stay within `alpha_max = acos(m g / thrust_max)` of the vertical (60.6 deg for
//! the default 0.8 kg and 16 N). [`limit`] keeps the vertical part of `f_0` (the altitude is
//! served first; an upward part only: a demand to fall faster than gravity becomes no
//! force) and scales the horizontal part down to `|f_z| tan(alpha_max)`.

use nalgebra::Vector3;

/// `cos(alpha_max) = m g / thrust_max`, clamped to [0, 1]: 0 without a thrust limit (any
/// tilt short of the horizon), 1 for a vehicle that cannot hover (upright only).
pub fn cos_max_tilt(mass: f64, g: f64, thrust_max: f64) -> f64 {
    if thrust_max.is_finite() && thrust_max > 0.0 {
        (mass * g / thrust_max).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// `f_0` (NED, z down) within the tilt bound `cos_max` (see the module documentation), and
/// whether it had to be changed.
pub fn limit(f0: Vector3<f64>, cos_max: f64) -> (Vector3<f64>, bool) {
    let up = -f0.z;
    if up <= 0.0 {
        // Downwards or level: the thrust axis would point at or below the horizon.
        let changed = f0.norm() > 0.0;
        return (Vector3::zeros(), changed);
    }
    if cos_max <= 0.0 {
        return (f0, false);
    }
    // Within the bound when |f_h|^2 <= (|f_z| tan(alpha_max))^2: squares, so the common
    // case needs no square root.
    let horizontal_sq = f0.x * f0.x + f0.y * f0.y;
    let tan_max_sq = (1.0 - cos_max * cos_max).max(0.0) / (cos_max * cos_max);
    if horizontal_sq <= up * up * tan_max_sq {
        return (f0, false);
    }
    let horizontal = f0.x.hypot(f0.y);
    let sin_max = (1.0 - cos_max * cos_max).max(0.0).sqrt();
    let h_max = up * sin_max / cos_max;
    if horizontal <= h_max {
        return (f0, false);
    }
    let s = if horizontal > 0.0 {
        h_max / horizontal
    } else {
        0.0
    };
    (Vector3::new(f0.x * s, f0.y * s, f0.z), true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bound_is_where_full_thrust_holds_the_altitude() {
        let c = cos_max_tilt(0.8, 9.81, 16.0);
        assert!(
            (c.acos().to_degrees() - 60.63).abs() < 0.01,
            "{}",
            c.acos().to_degrees()
        );
        assert_eq!(cos_max_tilt(0.8, 9.81, f64::INFINITY), 0.0);
        assert_eq!(cos_max_tilt(2.0, 9.81, 16.0), 1.0);
    }

    #[test]
    fn within_the_bound_nothing_changes() {
        let c = cos_max_tilt(0.8, 9.81, 16.0);
        let f = Vector3::new(5.0, -3.0, -7.85); // 36.6 deg
        assert_eq!(limit(f, c), (f, false));
        assert_eq!(limit(f, 0.0), (f, false), "no thrust limit: no bound");
    }

    #[test]
    fn beyond_it_the_horizontal_part_is_scaled_to_the_bound() {
        let c = cos_max_tilt(0.8, 9.81, 16.0);
        let f = Vector3::new(12.0, 9.0, -2.0); // 82 deg
        let (g, changed) = limit(f, c);
        assert!(changed);
        assert_eq!(g.z, -2.0, "the vertical part is kept");
        let tilt = (g.x.hypot(g.y) / -g.z).atan();
        assert!((tilt.cos() - c).abs() < 1e-12, "{}", tilt.to_degrees());
        assert!(
            (g.y / g.x - 0.75).abs() < 1e-12,
            "same horizontal direction"
        );
    }

    #[test]
    fn a_demand_to_fall_faster_than_gravity_is_no_force() {
        let c = cos_max_tilt(0.8, 9.81, 16.0);
        assert_eq!(
            limit(Vector3::new(3.0, 0.0, 1.0), c),
            (Vector3::zeros(), true)
        );
        assert_eq!(
            limit(Vector3::new(3.0, 0.0, 0.0), 0.0),
            (Vector3::zeros(), true)
        );
        assert_eq!(limit(Vector3::zeros(), c), (Vector3::zeros(), false));
    }
}
