//! ISA troposphere air density (docs/equations.md, "Power").
//!
//! `rho(h) = 1.225 (1 - 0.0065 h / 288.15)^4.255876`, `h = -z` metres above the ground
//! (the ground is at sea level), clamped to [0, 11000] m (the troposphere; the vehicle cannot
//! be below the ground, and the clamp keeps the formula finite for any input).
//! The exponent is `g0 M / (R L) - 1` with g0 = 9.80665, M = 0.0289644 kg/mol,
//! R = 8.3144598 J/(mol K), L = 0.0065 K/m.

use serde::{Deserialize, Serialize};

/// Sea-level density, kg/m^3.
pub const RHO0: f64 = 1.225;
/// Sea-level temperature, K.
pub const T0: f64 = 288.15;
/// Temperature lapse rate, K/m.
pub const LAPSE: f64 = 0.0065;
/// `g0 M / (R L) - 1`.
pub const DENSITY_EXPONENT: f64 = 4.255_876;

/// The altitude the formula is evaluated at: `h` clamped to [0, 11000] m, NaN read as 0.
fn clamp_altitude(h: f64) -> f64 {
    if h.is_nan() {
        0.0
    } else {
        h.clamp(0.0, 11_000.0)
    }
}

/// Air density at altitude `h` (m above the ground), kg/m^3.
pub fn density(h: f64) -> f64 {
    RHO0 * (1.0 - LAPSE * clamp_altitude(h) / T0).powf(DENSITY_EXPONENT)
}

/// Largest `|e|` for which [`DensityNear::at`] uses the expansion (|h - h0| up to 0.44 m at
/// the ground, 0.33 m at 11 km).
const NEAR_E_MAX: f64 = 1e-5;

/// [`density`] at altitudes near a reference `h0`, without a `powf` per call: the RK4 stages
/// of one internal step are millimetres apart, and a vehicle at a few m/s stays within
/// [`DensityNear::covers`] of one reference for tens of internal steps.
///
/// With `b(h) = 1 - L h / T0`, `rho(h0 + d) = rho(h0) (1 - e)^n`, `e = L d / (T0 b(h0))`. For
/// `|e| <= 1e-5` the binomial series to third order,
/// `(1 - e)^n = 1 - e (n - e (C(n,2) - e C(n,3)))`, leaves a remainder of about
/// `C(n,4) e^4 = 1.64e-20` relative (below 2e-20 for either sign of e): the result is the
/// formula to rounding (within a few ulp of it, not bit for bit). Farther
/// from `h0` the exact formula is evaluated. Altitudes are clamped as in [`density`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DensityNear {
    h0: f64,
    rho0: f64,
    /// `L / (T0 b(h0))`, per metre.
    scale: f64,
}

impl DensityNear {
    /// The reference at altitude `h0` (the exact density there).
    pub fn new(h0: f64) -> Self {
        let h0 = clamp_altitude(h0);
        DensityNear {
            h0,
            rho0: density(h0),
            scale: LAPSE / (T0 - LAPSE * h0),
        }
    }

    /// True when `h` is within half the expansion's range of the reference (|h - h0| up to
    /// 0.22 m at the ground, 0.17 m at 11 km): every point as close again to `h` is then
    /// computed by the expansion.
    pub fn covers(&self, h: f64) -> bool {
        ((clamp_altitude(h) - self.h0) * self.scale).abs() <= 0.5 * NEAR_E_MAX
    }

    /// True when the fields are what [`DensityNear::new`] computes from the reference
    /// altitude, to 1e-14 relative (a check of a restored state; not bit for bit, so that a
    /// state saved with another `libm` is accepted).
    pub fn is_consistent(&self) -> bool {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs();
        let fresh = DensityNear::new(self.h0);
        (0.0..=11_000.0).contains(&self.h0)
            && close(self.rho0, fresh.rho0)
            && close(self.scale, fresh.scale)
    }

    /// The density at altitude `h`, kg/m^3.
    pub fn at(&self, h: f64) -> f64 {
        let h = clamp_altitude(h);
        if h == self.h0 {
            return self.rho0;
        }
        let e = (h - self.h0) * self.scale;
        if e.abs() > NEAR_E_MAX {
            return density(h);
        }
        const N: f64 = DENSITY_EXPONENT;
        const C2: f64 = N * (N - 1.0) / 2.0;
        const C3: f64 = N * (N - 1.0) * (N - 2.0) / 6.0;
        self.rho0 * (1.0 - e * (N - e * (C2 - e * C3)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isa_reference_values() {
        assert_eq!(density(0.0), 1.225);
        // ISA tables: 1.1117 kg/m^3 at 1000 m, 0.7361 at 5000 m, 0.3639 at 11000 m.
        assert!(
            (density(1000.0) - 1.1117).abs() < 2e-4,
            "{}",
            density(1000.0)
        );
        assert!(
            (density(5000.0) - 0.7361).abs() < 2e-4,
            "{}",
            density(5000.0)
        );
        assert!(
            (density(11000.0) - 0.3639).abs() < 2e-4,
            "{}",
            density(11000.0)
        );
        assert_eq!(density(-5.0), 1.225);
        assert_eq!(density(1e9), density(11000.0));
        assert_eq!(density(f64::NAN), 1.225);
    }

    #[test]
    fn expansion_near_a_reference_is_the_formula_to_rounding() {
        // Both the expansion and the powf formula are within about 5 ulp of the exact
        // value (as 200-bit arithmetic shows), so they may differ by twice that: the bound
        // is 10 EPSILON relative (rho < 1.225).
        let bound = 10.0 * f64::EPSILON;
        for &h0 in &[0.0, 0.7, 3.0, 120.0, 4000.0, 10_999.9] {
            let near = DensityNear::new(h0);
            assert_eq!(near.at(h0), density(h0));
            // Inside the expansion (|d| < 0.44 m) and outside it (exact formula).
            for &d in &[1e-9, -1e-6, 1e-3, -4e-3, 0.05, -0.3, 0.43, 0.5, -2.0, 50.0] {
                let (got, want) = (near.at(h0 + d), density(h0 + d));
                assert!(
                    ((got - want) / want).abs() <= bound,
                    "h0 {h0} d {d}: {got} vs {want}"
                );
            }
        }
        let mut rng = quad_core::math::rng::Rng::new(3);
        let mut worst = 0.0f64;
        for _ in 0..100_000 {
            let h0 = 11_000.0 * rng.next_f64();
            let h = h0 + 0.9 * (rng.next_f64() - 0.5);
            let (got, want) = (DensityNear::new(h0).at(h), density(h));
            worst = worst.max(((got - want) / want).abs());
        }
        assert!(worst <= bound, "{:.1} EPSILON", worst / f64::EPSILON);
        // The clamps apply before the expansion: below the ground is the ground.
        let ground = DensityNear::new(0.0);
        assert_eq!(ground.at(-0.001), RHO0);
        assert_eq!(ground.at(f64::NAN), RHO0);
        assert_eq!(DensityNear::new(11_000.0).at(11_000.2), density(11_000.0));
        // Half the range is covered; a restored reference is recomputed and compared.
        let near = DensityNear::new(10.0);
        assert!(near.covers(10.2) && near.covers(9.8) && !near.covers(10.25));
        assert!(near.is_consistent());
        let tampered = DensityNear {
            rho0: near.rho0 * 1.01,
            ..near
        };
        assert!(!tampered.is_consistent());
    }
}
