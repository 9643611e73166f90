//! Numerical building blocks shared by the models.
//!
//! - [`spline`]: least-squares cubic splines on a B-spline basis (the paper's Fig. 2a fit,
//!   section 2.3, and the mission manager's thrust-loss-versus-time calibration).
//! - [`rng`]: a small seeded, serializable random generator (the R0 noise of eq. (5)).
//! - [`ParamError`] and the `check_*` helpers: parameter validation with messages that name the
//!   parameter by its public FMI name, e.g. `battery.capacity must be > 0, got -1`.
//!
//! - [`substep_count`]: the fixed-step substep rule shared by every integrator, and
//!   [`rk4::rk4_step`]: the one RK4 step they all take.
//!
//! Bad parameters are always reported as errors, never silently clamped.

pub mod rk4;
pub mod rng;
pub mod spline;

use std::fmt;

/// A rejected parameter value: the one way the plant, control and mission code say "bad
/// parameter" (the FMI layer turns it into its error with `From`). `name` is the public
/// (FMI) name of the parameter.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// `name message`: the message goes on from the name (`battery.capacity must be > 0,
    /// got -1`, `lawn.x1 degenerate rectangle: ...`).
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

/// Largest number of internal steps one call may take: a communication step that needs more
/// is refused (docs/equations.md, "Integration").
pub const MAX_INTERNAL_STEPS: u64 = 10_000_000;

/// A communication step that cannot be taken.
#[derive(Debug, Clone, PartialEq)]
pub enum StepError {
    /// h is NaN, infinite or not > 0.
    InvalidStepSize { h: f64 },
    /// h / step_max needs more than [`MAX_INTERNAL_STEPS`] internal steps.
    TooManyInternalSteps { h: f64, step_max: f64, steps: f64 },
    /// An input (named by its FMI name) is NaN or infinite.
    NonFiniteInput { name: &'static str, value: f64 },
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepError::InvalidStepSize { h } => {
                write!(f, "communication step size must be finite and > 0, got {h}")
            }
            StepError::TooManyInternalSteps { h, step_max, steps } => write!(
                f,
                "communication step {h} s would need {steps:.3e} internal steps of at most \
                 step_max = {step_max} s, more than the limit of {MAX_INTERNAL_STEPS}"
            ),
            StepError::NonFiniteInput { name, value } => {
                write!(f, "input {name} must be finite, got {value}")
            }
        }
    }
}

impl std::error::Error for StepError {}

/// The substep rule shared by the plant and the standalone battery: a communication step `h`
/// is split into `n = ceil(h / step_max - 1e-9)` (at least 1) equal substeps of `h / n`.
/// The `1e-9` keeps `h` that are integer multiples of `step_max` up to rounding (e.g.
/// 0.004 / 0.001) at exactly `h / step_max` substeps, so every communication step that is a
/// multiple of `step_max` runs the very same sequence of internal steps.
pub fn substep_count(h: f64, step_max: f64) -> Result<u64, StepError> {
    if !(h.is_finite() && h > 0.0) {
        return Err(StepError::InvalidStepSize { h });
    }
    let steps = (h / step_max - 1e-9).ceil().max(1.0);
    if steps.is_nan() || steps > MAX_INTERNAL_STEPS as f64 {
        return Err(StepError::TooManyInternalSteps { h, step_max, steps });
    }
    Ok(steps as u64)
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

    #[test]
    fn substep_rule() {
        assert_eq!(substep_count(0.001, 0.001).unwrap(), 1);
        assert_eq!(substep_count(0.004, 0.001).unwrap(), 4);
        assert_eq!(substep_count(0.02, 0.001).unwrap(), 20);
        assert_eq!(substep_count(0.0025, 0.001).unwrap(), 3);
        assert_eq!(substep_count(1e-6, 0.001).unwrap(), 1);
        assert_eq!(substep_count(1e4, 0.001).unwrap(), 10_000_000);
        let e = substep_count(1e5, 0.001).unwrap_err();
        assert!(e.to_string().contains("10000000"), "{e}");
        assert!(substep_count(0.0, 0.001).is_err());
        assert!(substep_count(-1.0, 0.001).is_err());
        assert!(substep_count(f64::NAN, 0.001).is_err());
        assert!(substep_count(f64::INFINITY, 0.001).is_err());
    }
}
