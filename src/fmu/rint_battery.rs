//! `RintBattery.fmu`: the Rint battery of eqs. (2)-(8) on its own, power in, loaded voltage
//! out. It is the reference for the interface third-party battery FMUs plug into the
//! plant's external-battery mode with, and it integrates with the very same code and
//! substep rule as the plant's internal battery, so the two agree to coupling-delay
//! accuracy.

use super::{built, err, rint_params};
use crate::battery::rint::RintBattery as Rint;
use crate::model::{finite, positive, Environment, Log, Model, ModelError, VariableAccess};
use serde::{Deserialize, Serialize};

/// The variables of `modelDescription/RintBattery.xml`, one field each (RintBattery).
///
/// Field names are the structured names with dots as underscores; the value
/// references and start values live only in the XML (see `build.rs`).
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatteryVars {
    // inputs
    pub power: f64,
    // outputs
    pub voltage: f64,
    pub current: f64,
    pub ocv: f64,
    pub soe: f64,
    pub soc: f64,
    pub r0: f64,
    pub power_limited: bool,
    // parameters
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
    pub step_max: f64,
}

include!(concat!(env!("OUT_DIR"), "/RintBattery_variables.rs"));

/// The RintBattery FMU model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RintBattery {
    vars: BatteryVars,
    /// Built at initialization from the parameters.
    battery: Option<Rint>,
    /// The brownout warning is given once per episode of limited power.
    limited: bool,
}

impl RintBattery {
    fn write_outputs(&mut self, p_demand: f64) {
        let Some(b) = &self.battery else { return };
        let e = b.electrical(p_demand);
        let v = &mut self.vars;
        v.voltage = e.voltage;
        v.current = e.current;
        v.ocv = e.ocv;
        v.soe = b.soe;
        v.soc = b.soc;
        v.r0 = b.r0;
        v.power_limited = e.limited;
    }
}

impl Model for RintBattery {
    type Vars = BatteryVars;
    const MODEL_IDENTIFIER: &'static str = MODEL_IDENTIFIER;
    const GUID: &'static str = GUID;
    const LOG_CATEGORIES: &'static [&'static str] = &LOG_CATEGORIES;

    fn new(_env: &Environment) -> Self {
        RintBattery {
            vars: BatteryVars::start(),
            battery: None,
            limited: false,
        }
    }

    fn vars(&self) -> &BatteryVars {
        &self.vars
    }

    fn vars_mut(&mut self) -> &mut BatteryVars {
        &mut self.vars
    }

    fn initialize(&mut self, _start_time: f64, _log: &mut Log) -> Result<(), ModelError> {
        positive("step_max", self.vars.step_max)?;
        let params = rint_params!(self.vars);
        self.battery = Some(Rint::new(params).map_err(err)?);
        let p = finite("power", self.vars.power)?;
        self.write_outputs(p);
        Ok(())
    }

    fn parameters_changed(&mut self, _log: &mut Log) -> Result<(), ModelError> {
        let df = self.vars.battery_discharge_factor;
        let b = built(&mut self.battery)?;
        b.set_discharge_factor(df).map_err(err)
    }

    fn do_step(&mut self, t: f64, h: f64, log: &mut Log) -> Result<(), ModelError> {
        let p = finite("power", self.vars.power)?;
        let step_max = self.vars.step_max;
        let b = built(&mut self.battery)?;
        let s = b.step(p, h, step_max).map_err(err)?;
        if s.any_limited && !self.limited {
            log.warning(format!(
                "t = {t:.3} s: the demand of {p:.1} W exceeds what the battery can deliver \
                 (U_oc^2 / 4 R0 = {:.1} W at SOE {:.3}); it delivers {:.1} W",
                s.electrical.ocv * s.electrical.ocv / (4.0 * b.r0),
                b.soe,
                s.electrical.power_delivered
            ));
        }
        self.limited = s.any_limited;
        if s.depleted_now {
            log.event(format!("t = {:.3} s: battery depleted (SOE 0)", t + h));
        }
        self.write_outputs(p);
        Ok(())
    }

    fn validate_restored(&self) -> Result<(), ModelError> {
        if let Some(b) = &self.battery {
            for (name, x) in [("soe", b.soe), ("soc", b.soc)] {
                if !(0.0..=1.0).contains(&x) {
                    return Err(ModelError(format!("{name} = {x} is outside [0, 1]")));
                }
            }
            finite("r0", b.r0)?;
        }
        Ok(())
    }
}
