//! The three FMU models: each binds the variables of its `modelDescription/*.xml` to the
//! plain-Rust physics, control and mission code, the way the Reference FMUs' `model.c`
//! binds `FMI2.xml` to the equations, but without any C.
//!
//! Each module has a hand-written variable struct (one field per ScalarVariable) and
//! `include!`s the accessors `build.rs` generates from the description; it implements
//! [`fmi2_export::model::Model`]: start values, parameter checks at initialization, one
//! communication step, and the events it logs.

pub mod quad_controller;
pub mod quad_plant;
pub mod rint_battery;

use fmi2_export::model::ModelError;

/// Builds the Rint battery parameters from the `battery.*` variables, which the plant and
/// the standalone battery declare with the same names and defaults.
macro_rules! rint_params {
    ($v:expr) => {
        quad_physics::battery::rint::RintParams {
            capacity_ah: $v.battery_capacity,
            energy_wh: $v.battery_energy,
            v_l: $v.battery_v_L,
            k_soe: $v.battery_k_soe,
            lambda_b: $v.battery_lambda_b,
            gamma: $v.battery_gamma,
            r0_init: $v.battery_r0_init,
            r0_drift: $v.battery_r0_drift,
            r0_sigma: $v.battery_r0_sigma,
            seed: crate::fmu::seed("battery.seed", $v.battery_seed)?,
            soe_init: $v.battery_soe_init,
            discharge_factor: $v.battery_discharge_factor,
        }
    };
}
pub(crate) use rint_params;

/// A seed parameter as the generator's `u64`.
pub(crate) fn seed(name: &str, value: i32) -> Result<u64, ModelError> {
    u64::try_from(value).map_err(|_| ModelError(format!("{name} must be >= 0, got {value}")))
}

/// What initialization built, or the error for a call before it (the FFI layer's state
/// machine prevents that; the models do not rely on it).
pub(crate) fn initialized<T>(x: &mut Option<T>) -> Result<&mut T, ModelError> {
    x.as_mut()
        .ok_or_else(|| ModelError::new("the model is not initialized"))
}

/// Any `Display` error as a [`ModelError`].
pub(crate) fn model_error(e: impl std::fmt::Display) -> ModelError {
    ModelError(e.to_string())
}
