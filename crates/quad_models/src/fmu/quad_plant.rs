//! `QuadPlant.fmu`: the quadrotor of eq. (1) with its propulsion, power consumption, Rint
//! battery, battery-to-thrust coupling, ground and charging pad ([`quad_physics::plant`]).
//!
//! The model reads its inputs, lets [`Plant::step`] integrate the communication step with
//! RK4 sub-steps, writes the outputs and logs the plant's events (saturation, brownout,
//! touchdown, crash, recharge), each once when it begins.

use super::{initialized, model_error};
use fmi2_export::model::{Environment, Log, Model, ModelError, VariableAccess};
use nalgebra::Vector3;
use quad_physics::battery::rint::check_discharge_factor;
use quad_physics::battery::thevenin::{TheveninParams, OCV_TABLE_NAME};
use quad_physics::plant::params::{
    check_extra_loss, BatteryModelKind, BatterySource, PlantParams, ThrustModelKind,
};
use quad_physics::plant::power::PowerParams;
use quad_physics::plant::quad::{Plant, PlantEvent, PlantInputs};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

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
    pub thrust_u_full: f64,
    pub rotor_tip_speed: f64,
    pub thrust_extra_loss: f64,
    pub battery_model: i32,
    pub battery_thevenin_R0: f64,
    pub battery_thevenin_R1: f64,
    pub battery_thevenin_C1: f64,
    pub battery_thevenin_ocv_table: String,
}

include!(concat!(env!("OUT_DIR"), "/QuadPlant_variables.rs"));

/// The QuadPlant FMU model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct QuadPlant {
    vars: PlantVars,
    resource_dir: Option<PathBuf>,
    /// Built at initialization from the parameters.
    plant: Option<Plant>,
    #[serde(skip)]
    events: Vec<PlantEvent>,
}

/// Reads a thrust-loss table: CSV rows `soe,loss`, `#` comments and a header allowed.
pub fn read_loss_table(path: &Path) -> Result<Vec<(f64, f64)>, ModelError> {
    read_table("thrust.loss_table", "soe,loss", path)
}

/// Reads the table of the String parameter `name`: CSV rows of two numbers (`columns`, for
/// the messages), `#` comments and a header allowed.
fn read_table(name: &str, columns: &str, path: &Path) -> Result<Vec<(f64, f64)>, ModelError> {
    let text =
        quad_core::files::read_parameter_file(name, path).map_err(|e| ModelError(e.to_string()))?;
    let mut rows = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let parsed = match cells.as_slice() {
            [a, b] => a.parse::<f64>().ok().zip(b.parse::<f64>().ok()),
            _ => None,
        };
        match parsed {
            Some(row) => rows.push(row),
            None if rows.is_empty() && n == 0 => {} // a header
            None => {
                return Err(ModelError(format!(
                    "{name}: {} line {}: expected '{columns}', got '{line}'",
                    path.display(),
                    n + 1
                )))
            }
        }
    }
    Ok(rows)
}

/// Resolves a file parameter: absolute, or relative to the resources directory.
pub(crate) fn resource_path(
    name: &str,
    file: &str,
    resource_dir: Option<&Path>,
) -> Result<PathBuf, ModelError> {
    let p = Path::new(file);
    if p.is_absolute() {
        return Ok(p.to_path_buf());
    }
    match resource_dir {
        Some(d) => Ok(d.join(p)),
        None => Err(ModelError(format!(
            "{name} = '{file}' is a relative path, but the master gave no resource location"
        ))),
    }
}

impl QuadPlant {
    /// The physics parameters from the variables, the thrust-loss table read from
    /// `thrust.loss_table` when it names one.
    pub fn params(&self) -> Result<PlantParams, ModelError> {
        let mut p = self.params_without_table()?;
        let v = &self.vars;
        if !v.thrust_loss_table.is_empty() {
            let path = resource_path(
                "thrust.loss_table",
                &v.thrust_loss_table,
                self.resource_dir.as_deref(),
            )?;
            p.loss_table = read_loss_table(&path)?;
        }
        if !v.battery_thevenin_ocv_table.is_empty() {
            let path = resource_path(
                OCV_TABLE_NAME,
                &v.battery_thevenin_ocv_table,
                self.resource_dir.as_deref(),
            )?;
            p.thevenin.ocv_table = read_table(OCV_TABLE_NAME, "soc,ocv", &path)?;
        }
        Ok(p)
    }

    /// [`QuadPlant::params`] with the built-in loss and OCV tables (no file is read).
    fn params_without_table(&self) -> Result<PlantParams, ModelError> {
        let v = &self.vars;
        let count = |name: &str, x: i32| {
            u32::try_from(x).map_err(|_| ModelError(format!("{name} must be >= 1, got {x}")))
        };
        let p = PlantParams {
            mass: v.mass,
            g: v.g,
            init_pos: [v.init_pos_x, v.init_pos_y, v.init_pos_z],
            thrust_max: v.thrust_max,
            rate_time_constant: v.rate_time_constant,
            step_max: v.step_max,
            battery_source: BatterySource::from_code(v.battery_source).map_err(model_error)?,
            thrust_model: ThrustModelKind::from_code(v.thrust_model).map_err(model_error)?,
            thrust_k_u: v.thrust_K_U,
            thrust_u_full: v.thrust_u_full,
            loss_table: PlantParams::default().loss_table,
            extra_loss: v.thrust_extra_loss,
            battery_model: BatteryModelKind::from_code(v.battery_model).map_err(model_error)?,
            battery: super::rint_params!(v),
            thevenin: TheveninParams {
                r0: v.battery_thevenin_R0,
                r1: v.battery_thevenin_R1,
                c1: v.battery_thevenin_C1,
                ocv_table: TheveninParams::default().ocv_table,
            },
            power: PowerParams {
                rotor_count: count("rotor.count", v.rotor_count)?,
                rotor_radius: v.rotor_radius,
                tip_speed: v.rotor_tip_speed,
                figure_of_merit: v.power_figure_of_merit,
                efficiency: v.power_efficiency,
                profile_fraction: v.power_profile_fraction,
                drag_area: v.power_drag_area,
                avionics: v.power_avionics,
            },
            pad_x: v.pad_x,
            pad_y: v.pad_y,
            pad_radius: v.pad_radius,
            charge_time: v.charge_time,
            max_touchdown_speed: v.max_touchdown_speed,
        };
        Ok(p)
    }

    fn inputs(&self) -> PlantInputs {
        let v = &self.vars;
        PlantInputs {
            thrust_cmd: v.thrust_cmd,
            omega_cmd: Vector3::new(v.omega_cmd_x, v.omega_cmd_y, v.omega_cmd_z),
            armed: v.armed,
            wind_force: Vector3::new(v.wind_force_x, v.wind_force_y, v.wind_force_z),
            ext_voltage: v.ext_battery_voltage,
            ext_soe: v.ext_battery_soe,
        }
    }

    fn write_outputs(&mut self) {
        let Some(plant) = &self.plant else { return };
        let o = plant.outputs();
        let v = &mut self.vars;
        (v.pos_x, v.pos_y, v.pos_z) = (o.pos.x, o.pos.y, o.pos.z);
        (v.vel_x, v.vel_y, v.vel_z) = (o.vel.x, o.vel.y, o.vel.z);
        [v.att_w, v.att_x, v.att_y, v.att_z] = o.att;
        (v.omega_x, v.omega_y, v.omega_z) = (o.omega.x, o.omega.y, o.omega.z);
        v.thrust = o.thrust;
        v.thrust_effectiveness = o.thrust_effectiveness;
        v.thrust_loss = o.thrust_loss;
        v.power = o.power;
        v.battery_soe = o.battery_soe;
        v.battery_soc = o.battery_soc;
        v.battery_voltage = o.battery_voltage;
        v.battery_ocv = o.battery_ocv;
        v.battery_current = o.battery_current;
        v.battery_r0 = o.battery_r0;
        v.on_ground = o.on_ground;
        v.crashed = o.crashed;
        v.charge_complete = o.charge_complete;
        v.charge_count = i32::try_from(o.charge_count).unwrap_or(i32::MAX);
    }

    /// The physics, once initialized (for tests and tools).
    pub fn plant(&self) -> Option<&Plant> {
        self.plant.as_ref()
    }
}

impl Model for QuadPlant {
    type Vars = PlantVars;
    const MODEL_IDENTIFIER: &'static str = MODEL_IDENTIFIER;
    const GUID: &'static str = GUID;
    const LOG_CATEGORIES: &'static [&'static str] = &LOG_CATEGORIES;

    fn new(env: &Environment) -> Self {
        QuadPlant {
            vars: PlantVars::start(),
            resource_dir: env.resource_dir.clone(),
            plant: None,
            events: Vec::new(),
        }
    }

    fn vars(&self) -> &PlantVars {
        &self.vars
    }

    fn vars_mut(&mut self) -> &mut PlantVars {
        &mut self.vars
    }

    fn initialize(&mut self, _start_time: f64, _log: &mut Log) -> Result<(), ModelError> {
        let params = self.params()?;
        let mut plant = Plant::new(params).map_err(model_error)?;
        plant.evaluate(&self.inputs()).map_err(model_error)?;
        self.plant = Some(plant);
        self.write_outputs();
        Ok(())
    }

    fn check_tunables(vars: &PlantVars) -> Result<(), ModelError> {
        check_discharge_factor(vars.battery_discharge_factor).map_err(model_error)?;
        check_extra_loss(vars.thrust_extra_loss).map_err(model_error)
    }

    fn parameters_changed(&mut self, _log: &mut Log) -> Result<(), ModelError> {
        let (df, extra) = (
            self.vars.battery_discharge_factor,
            self.vars.thrust_extra_loss,
        );
        let plant = initialized(&mut self.plant)?;
        plant.set_discharge_factor(df).map_err(model_error)?;
        plant.set_extra_loss(extra).map_err(model_error)
    }

    fn do_step(&mut self, _t: f64, h: f64, log: &mut Log) -> Result<(), ModelError> {
        let inputs = self.inputs();
        let plant = initialized(&mut self.plant)?;
        self.events.clear();
        let r = plant.step(&inputs, h, &mut self.events);
        for e in &self.events {
            let msg = format!("t = {:.3} s: {e}", plant.time());
            match e {
                PlantEvent::Crash { .. }
                | PlantEvent::Brownout { .. }
                | PlantEvent::ThrustSaturated { .. }
                | PlantEvent::NoExternalVoltage { .. } => log.warning(msg),
                PlantEvent::Depleted { airborne: true, .. } => log.warning(msg),
                _ => log.event(msg),
            }
        }
        r.map_err(model_error)?;
        self.write_outputs();
        Ok(())
    }

    fn is_initialized(&self) -> bool {
        self.plant.is_some()
    }

    fn validate_restored(&self) -> Result<(), ModelError> {
        let Some(plant) = &self.plant else {
            return Ok(());
        };
        // The checks of the initialization on what the variables say, then the plant's
        // own copy (its checks and the battery's, in validate_state).
        let mut params = self.params_without_table()?;
        params.validate().map_err(model_error)?;
        plant.validate_state().map_err(model_error)?;
        // The copies agree with the variables, but for the loss table (read from a file
        // at initialization) and the tunables (a set waits for the next step; the copies
        // passed their checks above).
        let own = plant.params();
        params.loss_table = own.loss_table.clone();
        params.thevenin.ocv_table = own.thevenin.ocv_table.clone();
        params.extra_loss = own.extra_loss;
        params.battery.discharge_factor = own.battery.discharge_factor;
        if params != *own || !plant.battery().agrees_with(own) {
            return Err(ModelError::new(
                "the plant's own parameters differ from what its variables say",
            ));
        }
        Ok(())
    }
}
