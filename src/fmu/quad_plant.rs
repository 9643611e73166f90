//! `QuadPlant.fmu` (under construction).

use crate::model::{Environment, Log, Model, ModelError, VariableAccess};
use serde::{Deserialize, Serialize};

/// The variables of `modelDescription/QuadPlant.xml`, one field each (QuadPlant).
///
/// Field names are the structured names with dots as underscores; the value
/// references and start values live only in the XML (see `build.rs`).
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantVars {
    // inputs
    pub thrust_cmd: f64,
    pub omega_cmd_x: f64,
    pub omega_cmd_y: f64,
    pub omega_cmd_z: f64,
    pub armed: bool,
    pub wind_force_x: f64,
    pub wind_force_y: f64,
    pub wind_force_z: f64,
    pub ext_battery_voltage: f64,
    pub ext_battery_soe: f64,
    // outputs
    pub pos_x: f64,
    pub pos_y: f64,
    pub pos_z: f64,
    pub vel_x: f64,
    pub vel_y: f64,
    pub vel_z: f64,
    pub att_w: f64,
    pub att_x: f64,
    pub att_y: f64,
    pub att_z: f64,
    pub omega_x: f64,
    pub omega_y: f64,
    pub omega_z: f64,
    pub thrust: f64,
    pub thrust_effectiveness: f64,
    pub thrust_loss: f64,
    pub power: f64,
    pub battery_soe: f64,
    pub battery_soc: f64,
    pub battery_voltage: f64,
    pub battery_ocv: f64,
    pub battery_current: f64,
    pub battery_r0: f64,
    pub on_ground: bool,
    pub crashed: bool,
    pub charge_complete: bool,
    pub charge_count: i32,
    // parameters
    pub mass: f64,
    pub g: f64,
    pub init_pos_x: f64,
    pub init_pos_y: f64,
    pub init_pos_z: f64,
    pub thrust_max: f64,
    pub rate_time_constant: f64,
    pub step_max: f64,
    pub battery_source: i32,
    pub thrust_model: i32,
    pub thrust_K_U: f64,
    pub thrust_loss_table: String,
    pub battery_capacity: f64,
    pub battery_energy: f64,
    pub battery_v_L: f64,
    pub battery_k_soe: f64,
    pub battery_lambda_b: f64,
    pub battery_gamma: f64,
    pub battery_r0_init: f64,
    pub battery_r0_drift: f64,
    pub battery_r0_sigma: f64,
    pub battery_seed: i32,
    pub battery_soe_init: f64,
    pub battery_discharge_factor: f64,
    pub rotor_count: i32,
    pub rotor_radius: f64,
    pub power_figure_of_merit: f64,
    pub power_efficiency: f64,
    pub power_profile_fraction: f64,
    pub power_drag_area: f64,
    pub power_avionics: f64,
    pub pad_x: f64,
    pub pad_y: f64,
    pub pad_radius: f64,
    pub charge_time: f64,
    pub max_touchdown_speed: f64,
}

include!(concat!(env!("OUT_DIR"), "/QuadPlant_variables.rs"));

/// The QuadPlant FMU model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct QuadPlant {
    vars: PlantVars,
}

impl Model for QuadPlant {
    type Vars = PlantVars;
    const MODEL_IDENTIFIER: &'static str = MODEL_IDENTIFIER;
    const GUID: &'static str = GUID;
    const LOG_CATEGORIES: &'static [&'static str] = &LOG_CATEGORIES;

    fn new(_env: &Environment) -> Self {
        QuadPlant {
            vars: PlantVars::start(),
        }
    }
    fn vars(&self) -> &PlantVars {
        &self.vars
    }
    fn vars_mut(&mut self) -> &mut PlantVars {
        &mut self.vars
    }
    fn initialize(&mut self, _t: f64, _log: &mut Log) -> Result<(), ModelError> {
        Err(ModelError::new("QuadPlant is under construction"))
    }
    fn do_step(&mut self, _t: f64, _h: f64, _log: &mut Log) -> Result<(), ModelError> {
        Err(ModelError::new("QuadPlant is under construction"))
    }
}
