//! Electrical power of the propulsion, from helicopter momentum theory (docs/equations.md,
//! "Power", the model of the paper's reference \[7\]).
//!
//! For delivered thrust `T > 0`, air density `rho`, vehicle velocity `v` in still air and unit
//! thrust axis `n` (body up, `-R e3` in NED):
//! - `A = rotor.count * pi * rotor.radius^2`, `v_h = sqrt(T / (2 rho A))`;
//! - `V_perp = v . n` (climb along the thrust axis positive), `V_par = |v - V_perp n|`;
//! - induced velocity `v_i`: the root of `v_i = v_h^2 / sqrt(V_par^2 + (V_perp + v_i)^2)` in
//!   the normal working state. Written for the total axial flow `u = v_i + V_perp` and
//!   squared (both sides are >= 0 there), it is the root on `u >= max(0, V_perp)` of the
//!   polynomial `G(u) = (u - V_perp)^2 (V_par^2 + u^2) - v_h^4`, with
//!   `G' = 2 (u - V_perp) (V_par^2 + u^2 + u (u - V_perp))` and
//!   `G'' = 2 (V_par^2 + u^2) + 8 u (u - V_perp) + 2 (u - V_perp)^2`: G is increasing and
//!   convex there. The root lies in `(max(0, V_perp), u_ax]`, where
//!   `u_ax = V_perp / 2 + sqrt(V_perp^2 / 4 + v_h^2)` is the root with `V_par = 0` (axial
//!   flight; `G(u_ax) >= 0`). Newton (`u -= G / G'`, no square root in the loop) from
//!   `u_ax` decreases monotonically to the root. The points evaluated bracket the root
//!   (`G < 0` below, `G >= 0` above): a step that leaves the bracket, which only rounding
//!   next to the root or `G'` rounding to 0 (a thrust so small that `u_ax` rounds to
//!   `V_perp`), or a start far above the root, can cause, goes to the end it crossed (the
//!   upper end if it is not finite). Stop when the step `du` is below `1e-12 (1 + |u|)`,
//!   or when a Newton step taken from the right of the root (`G >= 0`, kept in the
//!   bracket) leaves an error below `1e-14 (1 + |u|)`: that error is at most `4 K du^2`,
//!   `K = G'' / (2 G')` at the point the step was taken from (quadratic convergence, G''
//!   growing with u), so no step is spent to confirm convergence; or after 60 iterations.
//!   From `u_ax` (v_h = 8 m/s): 1 iteration in hover and axial flight (`u_ax` is the root),
//!   3 at 0.5 m/s forward, 4-5 at 2-10 m/s.
//!   A caller that knows the root of a nearby problem (the RK4 stages of one internal
//!   step) may start from it instead ([`PowerModel::power_from`]) if it is above
//!   `max(0, V_perp)`.
//!   The bracket's upper end is then `max(0, V_perp) + v_h`, which is `>= u_ax`
//!   (`sqrt(x + y) <= sqrt(x) + sqrt(y)`) and costs no square root: a warm start computes
//!   none. The safeguard keeps any start convergent, and a near one saves iterations
//!   (the plant, each stage from the previous one: 1.6 iterations on average over the
//!   first 10 s of the default mission, where the root moves by 6e-7 of itself between
//!   stages in the median). If `V_perp < 0` and `-V_perp V_par >= v_h^2` (fast descent,
//!   windmill-brake region, no normal-state root) the
//!   flow is taken as `u = 0` (`v_i = -V_perp`): induced power 0, continuous at the boundary;
//! - induced power `P_i = T u / figure_of_merit` (includes the climb power `T V_perp`);
//! - profile power `P_0 = profile_fraction * T v_h * (1 + 4.65 mu^2)`,
//!   `mu = V_par / rotor.tip_speed` (advance ratio);
//! - parasite power `P_par = 0.5 rho drag_area |v|^3`;
//! - `P = (P_i + P_0 + P_par) / efficiency + avionics`, and `P >= avionics`.
//!
//! With `T <= 0` (motors off or stopped) the propulsion draws nothing: `P = avionics`.

use nalgebra::Vector3;
use quad_core::math::{check_non_negative, check_positive, check_range, ParamError};
use serde::{Deserialize, Serialize};

/// Power-model parameters (FMI names on each field).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PowerParams {
    /// `rotor.count`. Default 4 (quadrotor).
    pub rotor_count: u32,
    /// `rotor.radius`, m. Default 0.0635: 5-inch propellers, the usual size on a 4S
    /// 1500 mAh, 0.8 kg quadrotor. (With 0.1 m rotors the same vehicle would hover on
    /// ~90 W and fly ~15 min; the smaller disk gives the ~120 W / ~10 min the project specifies.)
    pub rotor_radius: f64,
    /// `rotor.tip_speed`, m/s, for the advance ratio. Default 120: a 5-inch propeller at
    /// about 18,000 rpm in hover.
    pub tip_speed: f64,
    /// `power.figure_of_merit`, in (0, 1]. Default 0.68 (small propellers: 0.6-0.7).
    pub figure_of_merit: f64,
    /// `power.efficiency`, in (0, 1]: motor x ESC efficiency. Default 0.85.
    pub efficiency: f64,
    /// `power.profile_fraction`, >= 0: profile power as a fraction of the ideal hover
    /// power. Default 0.10.
    pub profile_fraction: f64,
    /// `power.drag_area`, m^2: C_D times frontal area. Default 0.01 (C_D ~ 1 on 0.01 m^2).
    pub drag_area: f64,
    /// `power.avionics`, W: flight controller, receiver, sensors. Default 5.
    pub avionics: f64,
}

impl Default for PowerParams {
    fn default() -> Self {
        PowerParams {
            rotor_count: 4,
            rotor_radius: 0.0635,
            tip_speed: 120.0,
            figure_of_merit: 0.68,
            efficiency: 0.85,
            profile_fraction: 0.10,
            drag_area: 0.01,
            avionics: 5.0,
        }
    }
}

impl PowerParams {
    /// Check every parameter; errors name it by its FMI name.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.rotor_count < 1 {
            return Err(ParamError::new(
                "rotor.count",
                format!("must be >= 1, got {}", self.rotor_count),
            ));
        }
        check_positive("rotor.radius", self.rotor_radius)?;
        check_positive("rotor.tip_speed", self.tip_speed)?;
        check_positive("power.figure_of_merit", self.figure_of_merit)?;
        check_range("power.figure_of_merit", self.figure_of_merit, 0.0, 1.0)?;
        check_positive("power.efficiency", self.efficiency)?;
        check_range("power.efficiency", self.efficiency, 0.0, 1.0)?;
        check_non_negative("power.profile_fraction", self.profile_fraction)?;
        check_non_negative("power.drag_area", self.drag_area)?;
        check_non_negative("power.avionics", self.avionics)?;
        Ok(())
    }

    /// Total rotor disk area A, m^2.
    pub fn disk_area(&self) -> f64 {
        self.rotor_count as f64 * std::f64::consts::PI * self.rotor_radius * self.rotor_radius
    }
}

/// The terms of the power model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerBreakdown {
    /// Hover induced velocity v_h, m/s.
    pub v_h: f64,
    /// Induced velocity v_i, m/s.
    pub v_i: f64,
    /// Total axial flow `u = v_i + V_perp`, m/s (0 without thrust).
    pub flow: f64,
    /// P_i, W (shaft).
    pub induced: f64,
    /// P_0, W (shaft).
    pub profile: f64,
    /// P_par, W (shaft).
    pub parasite: f64,
    /// Electrical total P, W.
    pub total: f64,
}

/// The power model's constants derived from its parameters (the disk area and the
/// reciprocals the terms multiply by), computed once for many evaluations: a plant step
/// evaluates the model 9 times.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerModel {
    disk_area: f64,
    inv_figure_of_merit: f64,
    inv_tip_speed: f64,
    inv_efficiency: f64,
    profile_fraction: f64,
    drag_area: f64,
    avionics: f64,
}

impl PowerModel {
    /// The constants for `p` (validated parameters).
    pub fn new(p: &PowerParams) -> Self {
        PowerModel {
            disk_area: p.disk_area(),
            inv_figure_of_merit: 1.0 / p.figure_of_merit,
            inv_tip_speed: 1.0 / p.tip_speed,
            inv_efficiency: 1.0 / p.efficiency,
            profile_fraction: p.profile_fraction,
            drag_area: p.drag_area,
            avionics: p.avionics,
        }
    }

    /// [`power`] with these constants and the induced-velocity iteration started from the
    /// axial flow `start` ([`induced_velocity_from`]): the root of a nearby problem, such
    /// as the previous RK4 stage's [`PowerBreakdown::flow`], saves iterations. Inlined: in
    /// the plant's RK4 stages that lets the work beside the chain of dependent operations
    /// overlap it (BENCHMARKS.md).
    #[inline(always)]
    pub fn power_from(
        &self,
        thrust: f64,
        rho: f64,
        vel: &Vector3<f64>,
        axis_up: &Vector3<f64>,
        start: f64,
    ) -> PowerBreakdown {
        // The reciprocal depends on the state only, not on the thrust: it is computed
        // while the thrust is still being worked out.
        let vh2 = thrust * (1.0 / (2.0 * rho * self.disk_area));
        // No thrust (also a NaN one, or one so small that v_h^2 underflows).
        if vh2.is_nan() || vh2 <= 0.0 {
            return PowerBreakdown {
                v_h: 0.0,
                v_i: 0.0,
                flow: 0.0,
                induced: 0.0,
                profile: 0.0,
                parasite: 0.0,
                total: self.avionics,
            };
        }
        let v_h = vh2.sqrt();
        let v_perp = vel.dot(axis_up);
        // Only V_par^2 is needed (the iteration and mu^2): no square root.
        let a2 = (vel - axis_up * v_perp).norm_squared();
        // The flow u = v_i + V_perp >= max(0, V_perp) (v_h^2 > 0), so P_i = T u / FM >= 0.
        let flow = induced_flow(v_h, vh2, a2, v_perp, start);
        let induced = thrust * flow * self.inv_figure_of_merit;
        let mu2 = a2 * (self.inv_tip_speed * self.inv_tip_speed);
        let profile = self.profile_fraction * thrust * v_h * (1.0 + 4.65 * mu2);
        let speed = vel.norm();
        let parasite = 0.5 * rho * self.drag_area * speed * speed * speed;
        // The terms that do not wait for the induced velocity first.
        let rest = (profile + parasite) * self.inv_efficiency + self.avionics;
        let total = (induced * self.inv_efficiency + rest).max(self.avionics);
        PowerBreakdown {
            v_h,
            v_i: flow - v_perp,
            flow,
            induced,
            profile,
            parasite,
            total,
        }
    }
}

/// Induced velocity v_i for hover induced velocity `v_h >= 0`, in-plane speed `v_par >= 0`
/// and axial speed `v_perp` (climb positive). See the module docs for the method.
pub fn induced_velocity(v_h: f64, v_par: f64, v_perp: f64) -> f64 {
    induced_velocity_from(v_h, v_par, v_perp, f64::NAN)
}

/// [`induced_velocity`] with the iteration started from the axial flow `start` when it is
/// above `max(0, v_perp)` (otherwise, NaN included, from `u_ax`): for a caller that
/// knows the root of a nearby problem.
pub fn induced_velocity_from(v_h: f64, v_par: f64, v_perp: f64, start: f64) -> f64 {
    // u >= max(0, V_perp) >= V_perp: the difference is >= 0.
    induced_flow(v_h, v_h * v_h, v_par * v_par, v_perp, start) - v_perp
}

/// The total axial flow `u = v_i + V_perp` (module docs) for `v_h`, `vh2 = v_h^2`,
/// `a2 = V_par^2` and `v_perp`, which is all the iteration needs: `u >= max(0, V_perp)`
/// if `vh2 > 0`; `V_perp` (v_i = 0) if not.
#[inline(always)]
fn induced_flow(v_h: f64, vh2: f64, a2: f64, v_perp: f64, start: f64) -> f64 {
    let b = v_perp;
    let lo = b.max(0.0);
    if vh2.is_nan() || vh2 <= 0.0 {
        return b; // no thrust: v_i = 0
    }
    let vh4 = vh2 * vh2;
    // -V_perp V_par >= v_h^2, squared (both sides >= 0).
    if b < 0.0 && b * b * a2 >= vh4 {
        return 0.0; // u = 0 (v_i = -V_perp): windmill-brake region
    }
    // The bracket: the root is above `below` and at most `above` (to rounding). From a
    // start, the upper end is `lo + v_h >= u_ax` (no square root on the way); cold, `u_ax`,
    // where the iteration starts.
    let (mut u, mut above) = if start > lo {
        (start, lo + v_h)
    } else {
        let u_ax = 0.5 * b + (0.25 * b * b + vh2).sqrt();
        (u_ax, u_ax)
    };
    let mut below = lo;
    for _ in 0..60 {
        let s2 = a2 + u * u;
        let ub = u - b;
        let g = ub * ub * s2 - vh4;
        if g < 0.0 {
            below = u;
        } else {
            above = above.min(u);
        }
        let dg = 2.0 * ub * (s2 + u * ub);
        let d2g = 2.0 * (s2 + ub * ub) + 8.0 * u * ub;
        let mut next = u - g / dg;
        // A Newton step from the right of the root (the bound below holds only there).
        let mut from_right = g >= 0.0;
        if !(next >= below && next <= above) {
            next = off_bracket(next, below, above);
            from_right = false;
        }
        let du = u - next;
        u = next;
        // Converged when the step is negligible, or when the error a Newton step from the
        // right leaves is (module docs): then no step is spent to confirm it.
        let tol = 1e-14 * (1.0 + u.abs());
        if du.abs() <= 1e-12 * (1.0 + u.abs()) || (from_right && 2.0 * d2g * du * du <= tol * dg) {
            break;
        }
    }
    u.max(lo)
}

/// The safeguard of the induced-velocity iteration, for a Newton step `next` outside the
/// bracket [`below`, `above`]. Below it: only rounding next to the root can do that, and
/// `below` is that close to the root. Above it or not finite (G' ~ 0, from `u_ax` rounded
/// down to max(0, V_perp)): the upper end, where G >= 0. Out of line: the iteration
/// almost never needs it.
#[cold]
#[inline(never)]
fn off_bracket(next: f64, below: f64, above: f64) -> f64 {
    if next < below {
        below
    } else {
        above
    }
}

/// Electrical power for delivered thrust `thrust` (N), density `rho`, NED velocity `vel` and
/// unit thrust axis `axis_up` (NED).
pub fn power(
    p: &PowerParams,
    thrust: f64,
    rho: f64,
    vel: &Vector3<f64>,
    axis_up: &Vector3<f64>,
) -> PowerBreakdown {
    PowerModel::new(p).power_from(thrust, rho, vel, axis_up, f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn residual(v_h: f64, v_par: f64, v_perp: f64, v_i: f64) -> f64 {
        v_i - v_h * v_h / (v_par * v_par + (v_perp + v_i).powi(2)).sqrt()
    }

    #[test]
    fn hover_power_by_hand() {
        // Defaults, T = m g = 0.8 * 9.81 = 7.848 N, rho = 1.225, still air:
        // A = 4 pi 0.0635^2 = 0.0506707 m^2; v_h = sqrt(7.848 / (2 * 1.225 * 0.0506707))
        //   = sqrt(63.21725) = 7.950928 m/s; ideal power T v_h = 62.39888 W;
        // P_i = 62.39888 / 0.68 = 91.76306 W; P_0 = 0.10 * 62.39888 = 6.23989 W; P_par = 0;
        // P = (91.76306 + 6.23989) / 0.85 + 5 = 115.29758 + 5 = 120.29758 W.
        let p = PowerParams::default();
        let b = power(
            &p,
            7.848,
            1.225,
            &Vector3::zeros(),
            &Vector3::new(0.0, 0.0, -1.0),
        );
        assert!((p.disk_area() - 0.0506707).abs() < 1e-7);
        assert!((b.v_h - 7.950928).abs() < 1e-6, "{}", b.v_h);
        assert_eq!(b.v_i, b.v_h);
        assert!((b.induced - 91.76306).abs() < 1e-5, "{}", b.induced);
        assert!((b.profile - 6.23989).abs() < 1e-5, "{}", b.profile);
        assert!((b.total - 120.29758).abs() < 1e-5, "{}", b.total);
    }

    #[test]
    fn induced_velocity_closed_forms_and_residuals() {
        let vh: f64 = 8.0;
        // Axial climb / slow descent: v_i = -V/2 + sqrt(V^2/4 + v_h^2).
        for &v in &[0.0f64, 1.0, 5.0, 30.0, -1.0, -5.0, -8.0] {
            let exact = -v / 2.0 + (v * v / 4.0 + vh * vh).sqrt();
            let vi = induced_velocity(vh, 0.0, v);
            assert!((vi - exact).abs() < 1e-10 * vh, "V {v}: {vi} vs {exact}");
        }
        // Forward flight at every speed, climbing and descending: converged root.
        for &vpar in &[0.1, 1.0, 10.0, 100.0, 1e4] {
            for &vperp in &[-10.0, -2.0, -0.5, 0.0, 0.5, 2.0, 10.0, 1e3] {
                let vi = induced_velocity(vh, vpar, vperp);
                assert!(vi.is_finite() && vi >= 0.0);
                if !(vperp < 0.0 && -vperp * vpar >= vh * vh) {
                    assert!(
                        residual(vh, vpar, vperp, vi).abs() < 1e-9 * vh,
                        "{vpar} {vperp}"
                    );
                    assert!(vi + vperp >= 0.0);
                } else {
                    assert_eq!(vi, -vperp);
                }
            }
        }
        // High speed: v_i -> v_h^2 / V.
        let vi = induced_velocity(vh, 1e4, 0.0);
        assert!((vi - vh * vh / 1e4).abs() < 1e-9);
        assert_eq!(induced_velocity(0.0, 3.0, -2.0), 0.0);
    }

    /// 20,000 random (v_h, V_par, V_perp) of the flight envelope: v_h 0.05-20 m/s,
    /// V_par 0-60 m/s, |V_perp| <= 60 m/s (always the same points).
    fn envelope_points() -> impl Iterator<Item = (f64, f64, f64)> {
        let mut rng = quad_core::math::rng::Rng::new(5);
        (0..20_000).map(move |_| {
            let vh = 0.05 + 19.95 * rng.next_f64();
            let vpar = 60.0 * rng.next_f64();
            (vh, vpar, 120.0 * rng.next_f64() - 60.0)
        })
    }

    #[test]
    fn induced_velocity_solves_its_equation_over_the_flight_envelope() {
        // Random points (v_h 0.05-20 m/s, V_par 0-60 m/s, |V_perp| <= 60 m/s): the residual
        // of the unsquared equation, relative to v_h, is at the tolerance, in the normal
        // working state (u >= 0), and the result is the same as bisection on F finds.
        let mut worst = 0.0f64;
        for (vh, vpar, vperp) in envelope_points() {
            let vi = induced_velocity(vh, vpar, vperp);
            assert!(vi.is_finite() && vi >= 0.0, "{vh} {vpar} {vperp}");
            if vperp < 0.0 && -vperp * vpar >= vh * vh {
                assert_eq!(vi, -vperp);
                continue;
            }
            let f = |u: f64| (u - vperp) * (vpar * vpar + u * u).sqrt() - vh * vh;
            let (mut lo, mut hi) = (vperp.max(0.0), vperp.max(0.0) + vh);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if f(mid) < 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            worst = worst.max(((vi + vperp) - 0.5 * (lo + hi)).abs() / (1.0 + vh));
        }
        assert!(worst <= 1e-10, "Newton and bisection differ by {worst:e}");
    }

    #[test]
    fn induced_velocity_converges_from_any_start() {
        // Random physical points and starts anywhere: at the bracket's lower end and just
        // above it (G' = 0 there), at the root, just and far above it, above u_ax, NaN,
        // negative. The same root as the cold start, to the iteration's accuracy.
        let mut worst = 0.0f64;
        for (vh, vpar, vperp) in envelope_points() {
            let cold = induced_velocity(vh, vpar, vperp);
            let lo = vperp.max(0.0);
            let u = cold + vperp;
            for start in [
                lo,
                lo + f64::EPSILON * (1.0 + lo),
                lo + 1e-12 * (u - lo),
                lo + 1e-6 * (u - lo),
                u * (1.0 - 1e-4),
                u,
                u * (1.0 + 1e-4),
                u * 1e6,
                f64::INFINITY,
                f64::NAN,
                -1.0,
            ] {
                let warm = induced_velocity_from(vh, vpar, vperp, start);
                assert!(warm.is_finite(), "{vh} {vpar} {vperp} from {start}");
                worst = worst.max((warm - cold).abs() / (1.0 + cold));
            }
        }
        assert!(worst <= 1e-12, "warm and cold starts differ by {worst:e}");
    }

    #[test]
    fn induced_velocity_is_smooth_at_the_last_bit() {
        // One ulp more of v_h moves the root by about one ulp, not by the iteration's
        // tolerance: the iteration converges to the root to rounding, it does not stop
        // somewhere within 1e-12 of it (as a safeguard that bisects on a rounding-level
        // undershoot would, making the plant's power jump by 1e-12 between neighbours).
        let mut rng = quad_core::math::rng::Rng::new(11);
        let mut worst = 0.0f64;
        for _ in 0..20_000 {
            let vh = 0.05 + 19.95 * rng.next_f64();
            let vpar = 10f64.powf(-6.0 + 7.7 * rng.next_f64());
            let vperp = (2.0 * rng.next_f64() - 1.0) * 10f64.powf(-7.0 + 8.7 * rng.next_f64());
            let a = induced_velocity(vh, vpar, vperp);
            let b = induced_velocity(vh * (1.0 + f64::EPSILON), vpar, vperp);
            worst = worst.max((a - b).abs() / (a + vperp.abs()));
        }
        assert!(
            worst <= 2e-14,
            "one ulp of v_h moved v_i by {worst:e} relative"
        );
    }

    #[test]
    fn induced_velocity_with_vanishing_thrust_in_a_climb() {
        // v_h far below one ulp of V_perp: u_ax rounds to V_perp, where G' = 0. The result
        // is the axial root v_i = v_h^2 / V_perp (to first order), never inf or NaN.
        for &vh in &[1e-8, 1e-12, 8.6e-16, 1e-17, 1e-30, 1e-100] {
            for &vperp in &[10.0, 1e3] {
                let vi = induced_velocity(vh, 0.0, vperp);
                assert!(vi.is_finite() && vi >= 0.0, "{vh} {vperp}: {vi}");
                assert!(
                    vi <= vh * vh / vperp * (1.0 + 1e-6) + 1e-12,
                    "{vh} {vperp}: {vi}"
                );
                let vi = induced_velocity(vh, 3.0, vperp);
                assert!(vi.is_finite() && vi >= 0.0, "{vh} {vperp}: {vi}");
            }
        }
    }

    #[test]
    fn power_is_finite_and_floored_everywhere() {
        let p = PowerParams::default();
        let up = Vector3::new(0.0, 0.0, -1.0);
        for &t in &[0.0, -1.0, 1e-12, 1.0, 7.848, 20.0, 1e6] {
            for v in [
                Vector3::zeros(),
                Vector3::new(0.0, 0.0, 20.0),
                Vector3::new(0.0, 0.0, -20.0),
                Vector3::new(1e3, -1e3, 1e3),
                Vector3::new(0.3, 0.0, 0.5),
            ] {
                let b = power(&p, t, 1.225, &v, &up);
                assert!(b.total.is_finite() && b.total >= p.avionics, "{t} {v:?}");
            }
        }
        let off = power(&p, 0.0, 1.225, &Vector3::new(5.0, 0.0, 0.0), &up);
        assert_eq!(off.total, p.avionics);
        // Climbing costs more than hovering; forward flight at moderate speed costs less
        // induced power (translational lift); descending costs less.
        let hov = power(&p, 7.848, 1.225, &Vector3::zeros(), &up).total;
        let climb = power(&p, 7.848, 1.225, &Vector3::new(0.0, 0.0, -2.0), &up).total;
        let desc = power(&p, 7.848, 1.225, &Vector3::new(0.0, 0.0, 1.0), &up).total;
        let fwd = power(&p, 7.848, 1.225, &Vector3::new(5.0, 0.0, 0.0), &up);
        assert!(climb > hov && desc < hov);
        assert!(fwd.induced < power(&p, 7.848, 1.225, &Vector3::zeros(), &up).induced);
        // Axial climb at V = 2 m/s: u = V/2 + sqrt(V^2/4 + v_h^2), profile unchanged
        // (mu = 0), so the extra power is T (u - v_h) / (FM eff) plus the parasite power
        // 0.5 rho S V^3 / eff.
        let vh = (7.848f64 / (2.0 * 1.225 * p.disk_area())).sqrt();
        let u = 1.0 + (1.0 + vh * vh).sqrt();
        let extra = 7.848 * (u - vh) / (0.68 * 0.85) + 0.5 * 1.225 * 0.01 * 8.0 / 0.85;
        assert!(
            (climb - hov - extra).abs() < 1e-9,
            "{} vs {extra}",
            climb - hov
        );
    }
}
