//! Numerical building blocks shared by the models.
//!
//! - [`spline`]: least-squares cubic splines on a B-spline basis (the paper's Fig. 2a fit,
//!   section 2.3, and the mission manager's thrust-loss-versus-time calibration).
//! - [`rng`]: a small seeded, serializable random generator (the R0 noise of eq. (5)).
//! - [`ParamError`] and the `check_*` helpers: parameter validation with messages that name the
//!   parameter by its public FMI name, e.g. `battery.capacity must be > 0, got -1`.
//!
//! Bad parameters are always reported as errors, never silently clamped.

pub mod rng;
pub mod spline;

use std::fmt;

/// A rejected parameter value. `name` is the public (FMI) name of the parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    /// Public FMI name, e.g. `battery.capacity`.
    pub name: String,
    /// What is wrong, e.g. `must be > 0, got -1`.
    pub message: String,
}

impl ParamError {
    /// A new error for parameter `name`.
    pub fn new(name: impl Into<String>, message: impl Into<String>) -> Self {
        ParamError {
            name: name.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.name, self.message)
    }
}

impl std::error::Error for ParamError {}

/// `value` must be finite.
pub fn check_finite(name: &str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ParamError::new(
            name,
            format!("must be finite, got {value}"),
        ))
    }
}

/// `value` must be finite and > 0.
pub fn check_positive(name: &str, value: f64) -> Result<(), ParamError> {
    check_finite(name, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(name, format!("must be > 0, got {value}")))
    }
}

/// `value` must be finite and >= 0.
pub fn check_non_negative(name: &str, value: f64) -> Result<(), ParamError> {
    check_finite(name, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(name, format!("must be >= 0, got {value}")))
    }
}

/// `value` must be finite and in the closed interval `[lo, hi]`.
pub fn check_range(name: &str, value: f64, lo: f64, hi: f64) -> Result<(), ParamError> {
    check_finite(name, value)?;
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ParamError::new(
            name,
            format!("must be in [{lo}, {hi}], got {value}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_parameter() {
        let e = check_positive("battery.capacity", -1.0).unwrap_err();
        assert_eq!(e.to_string(), "battery.capacity must be > 0, got -1");
        let e = check_range("battery.soe_init", 1.5, 0.0, 1.0).unwrap_err();
        assert_eq!(e.to_string(), "battery.soe_init must be in [0, 1], got 1.5");
        assert!(check_finite("mass", f64::NAN).is_err());
        assert!(check_non_negative("power.drag_area", 0.0).is_ok());
        assert!(check_non_negative("power.drag_area", -0.1).is_err());
    }
}
