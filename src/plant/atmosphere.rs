//! ISA troposphere air density (SPEC "Power consumption").
//!
//! `rho(h) = 1.225 (1 - 0.0065 h / 288.15)^4.255876`, `h = -z` metres above the ground
//! (the ground is at sea level), clamped to [0, 11000] m (the troposphere; the vehicle cannot
//! be below the ground, and the clamp keeps the formula finite for any input).
//! The exponent is `g0 M / (R L) - 1` with g0 = 9.80665, M = 0.0289644 kg/mol,
//! R = 8.3144598 J/(mol K), L = 0.0065 K/m.

/// Sea-level density, kg/m^3.
pub const RHO0: f64 = 1.225;
/// Sea-level temperature, K.
pub const T0: f64 = 288.15;
/// Temperature lapse rate, K/m.
pub const LAPSE: f64 = 0.0065;
/// `g0 M / (R L) - 1`.
pub const DENSITY_EXPONENT: f64 = 4.255_876;

/// Air density at altitude `h` (m above the ground), kg/m^3.
pub fn density(h: f64) -> f64 {
    let h = if h.is_nan() {
        0.0
    } else {
        h.clamp(0.0, 11_000.0)
    };
    RHO0 * (1.0 - LAPSE * h / T0).powf(DENSITY_EXPONENT)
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
}
