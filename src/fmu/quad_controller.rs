//! `QuadController.fmu` (under construction).

use crate::model::{Environment, Log, Model, ModelError, VariableAccess};
use serde::{Deserialize, Serialize};

/// The variables of `modelDescription/QuadController.xml`, one field each (QuadController).
///
/// Field names are the structured names with dots as underscores; the value
/// references and start values live only in the XML (see `build.rs`).
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerVars {
    // inputs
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
    pub battery_voltage: f64,
    pub on_ground: bool,
    pub charge_complete: bool,
    // outputs
    pub thrust_cmd: f64,
    pub omega_cmd_x: f64,
    pub omega_cmd_y: f64,
    pub omega_cmd_z: f64,
    pub armed: bool,
    pub att_sp_w: f64,
    pub att_sp_x: f64,
    pub att_sp_y: f64,
    pub att_sp_z: f64,
    pub mode: i32,
    pub emergency: bool,
    pub t_gen: f64,
    pub theta_hat: f64,
    pub thrust_loss_est: f64,
    pub dT_M: f64,
    pub sp_pos_x: f64,
    pub sp_pos_y: f64,
    pub sp_pos_z: f64,
    pub sp_vel_x: f64,
    pub sp_vel_y: f64,
    pub sp_vel_z: f64,
    pub sp_acc_x: f64,
    pub sp_acc_y: f64,
    pub sp_acc_z: f64,
    pub ref_pos_x: f64,
    pub ref_pos_y: f64,
    pub ref_pos_z: f64,
    pub tracking_error: f64,
    pub mission_status: i32,
    pub return_count: i32,
    // parameters
    pub mass: f64,
    pub g: f64,
    pub controller: i32,
    pub kp_xy: f64,
    pub kp_z: f64,
    pub kv_xy: f64,
    pub kv_z: f64,
    pub ki_xy: f64,
    pub ki_z: f64,
    pub gamma_theta: f64,
    pub theta_min: f64,
    pub theta_max: f64,
    pub theta_init: f64,
    pub cmrac_l: f64,
    pub pmrac_k_pr: f64,
    pub att_k: f64,
    pub omega_max: f64,
    pub yaw_sp: f64,
    pub dT_M_max: f64,
    pub delta_M: f64,
    pub dT_crit: f64,
    pub delta_crit: f64,
    pub K_eps: f64,
    pub v_traj: f64,
    pub v_M: f64,
    pub z_traj: f64,
    pub r_m: f64,
    pub r_t: f64,
    pub h_a: f64,
    pub R_m: f64,
    pub R_t: f64,
    pub eps_z: f64,
    pub K_safety: f64,
    pub T_batt: f64,
    pub T_land: f64,
    pub calibration_file: String,
    pub landing_v_M: f64,
    pub landing_K_eps: f64,
    pub takeoff_v_M: f64,
    pub takeoff_K_eps: f64,
    pub pad_x: f64,
    pub pad_y: f64,
    pub trajectory: i32,
    pub circle_center_x: f64,
    pub circle_center_y: f64,
    pub circle_radius: f64,
    pub lawn_x0: f64,
    pub lawn_y0: f64,
    pub lawn_x1: f64,
    pub lawn_y1: f64,
    pub lawn_spacing: f64,
    pub mission_file: String,
    pub mission_enabled: bool,
    pub t_gen_end: f64,
    pub return_policy: i32,
    pub voltage_return: f64,
    pub voltage_critical: f64,
}

include!(concat!(env!("OUT_DIR"), "/QuadController_variables.rs"));

/// The QuadController FMU model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct QuadController {
    vars: ControllerVars,
}

impl Model for QuadController {
    type Vars = ControllerVars;
    const MODEL_IDENTIFIER: &'static str = MODEL_IDENTIFIER;
    const GUID: &'static str = GUID;
    const LOG_CATEGORIES: &'static [&'static str] = &LOG_CATEGORIES;

    fn new(_env: &Environment) -> Self {
        QuadController {
            vars: ControllerVars::start(),
        }
    }
    fn vars(&self) -> &ControllerVars {
        &self.vars
    }
    fn vars_mut(&mut self) -> &mut ControllerVars {
        &mut self.vars
    }
    fn initialize(&mut self, _t: f64, _log: &mut Log) -> Result<(), ModelError> {
        Err(ModelError::new("QuadController is under construction"))
    }
    fn do_step(&mut self, _t: f64, _h: f64, _log: &mut Log) -> Result<(), ModelError> {
        Err(ModelError::new("QuadController is under construction"))
    }
}
