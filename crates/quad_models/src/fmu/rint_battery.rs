//! `RintBattery.fmu`: the Rint battery of eqs. (2)-(8) on its own, power in, loaded voltage
//! out. It is the reference for the interface third-party battery FMUs plug into the
//! plant's external-battery mode with, and it integrates with the very same code and
//! substep rule as the plant's internal battery, so the two agree to coupling-delay
//! accuracy.
//!
//! Recharging: the plant's charging pad restores only its internal battery. An external
//! battery is told by the Boolean input `charge_complete`, connected from the plant output
//! of the same name (so "connect equal names" couples it, like `power`): on its rising
//! edge, seen at the start of a communication step, the pack is restored exactly as the
//! plant restores its own (SOE = SOC = 1, R0 = `r0_init`, the noise generator continues),
//! before that step is integrated. Level, not edge, would also hold the pack full while the
//! vehicle sits on the pad; the edge is what the internal battery does, so the two modes
//! stay comparable. A third-party battery FMU needs the same input to fly missions with
//! recharges.

use super::{initialized, model_error, rint_params};
use fmi2_export::model::{Environment, Log, Model, ModelError, VariableAccess};
use quad_core::math::{check_finite, check_positive};
use quad_physics::battery::rint::{check_discharge_factor, RintBattery as Rint, RintParams};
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
    pub charge_complete: bool,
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
    /// `charge_complete` as seen at the previous step (rising-edge detection).
    charge_seen: bool,
}

impl RintBattery {
    /// The parameters from the variables, with the checks of the initialization.
    fn parameters(&self) -> Result<RintParams, ModelError> {
        check_positive("step_max", self.vars.step_max)?;
        let params = rint_params!(self.vars);
        params.validate().map_err(model_error)?;
        Ok(params)
    }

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
            charge_seen: false,
        }
    }

    fn vars(&self) -> &BatteryVars {
        &self.vars
    }

    fn vars_mut(&mut self) -> &mut BatteryVars {
        &mut self.vars
    }

    fn initialize(&mut self, _start_time: f64, _log: &mut Log) -> Result<(), ModelError> {
        let params = self.parameters()?;
        self.battery = Some(Rint::new(params).map_err(model_error)?);
        // A charger signal already high at the start is not a new charge.
        self.charge_seen = self.vars.charge_complete;
        check_finite("power", self.vars.power)?;
        let p = self.vars.power;
        self.write_outputs(p);
        Ok(())
    }

    fn check_tunables(vars: &BatteryVars) -> Result<(), ModelError> {
        check_discharge_factor(vars.battery_discharge_factor).map_err(model_error)
    }

    fn parameters_changed(&mut self, _log: &mut Log) -> Result<(), ModelError> {
        let df = self.vars.battery_discharge_factor;
        let b = initialized(&mut self.battery)?;
        b.set_discharge_factor(df).map_err(model_error)
    }

    fn do_step(&mut self, t: f64, h: f64, log: &mut Log) -> Result<(), ModelError> {
        check_finite("power", self.vars.power)?;
        let p = self.vars.power;
        let step_max = self.vars.step_max;
        let b = initialized(&mut self.battery)?;
        let charge = self.vars.charge_complete;
        if charge && !self.charge_seen {
            b.recharge();
            log.event(format!(
                "t = {t:.3} s: charge_complete rose: battery restored (SOE = SOC = 1, R0 = {} Ohm)",
                b.r0
            ));
        }
        self.charge_seen = charge;
        let s = b.step(p, h, step_max).map_err(model_error)?;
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

    fn is_initialized(&self) -> bool {
        self.battery.is_some()
    }

    fn validate_restored(&self) -> Result<(), ModelError> {
        let Some(b) = &self.battery else {
            return Ok(());
        };
        let params = self.parameters()?;
        b.validate_state().map_err(ModelError)?;
        // The battery's own copy is the variables' (the tunable discharge factor may
        // differ until the next step applies a set; it passed its own check above).
        let theirs = RintParams {
            discharge_factor: params.discharge_factor,
            ..b.params().clone()
        };
        if theirs != params {
            return Err(ModelError::new(
                "the battery's own parameters differ from what the battery.* variables say",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn discharged(power: f64, seconds: f64) -> (RintBattery, Log) {
        let mut m = RintBattery::new(&Environment::default());
        let mut log = Log::default();
        m.vars_mut().power = power;
        m.initialize(0.0, &mut log).unwrap();
        let n = (seconds / 0.01).round() as usize;
        for k in 0..n {
            m.do_step(k as f64 * 0.01, 0.01, &mut log).unwrap();
        }
        (m, log)
    }

    #[test]
    fn rising_charge_complete_restores_the_pack_once() {
        let (mut m, mut log) = discharged(150.0, 120.0);
        let soe_before = m.vars().soe;
        assert!(
            soe_before < 0.8,
            "the load must drain the pack, SOE {soe_before}"
        );
        let r0_init = m.vars().battery_r0_init;
        let r0_before = m.vars().r0;
        // 120 s of drift at 1e-5 Ohm/s: about 1.2 mOhm above r0_init.
        assert!(r0_before > r0_init + 5e-4, "R0 drifts up: {r0_before}");
        // Rising edge: restored before the step is integrated.
        m.vars_mut().charge_complete = true;
        m.do_step(120.0, 0.01, &mut log).unwrap();
        let v = m.vars();
        assert!(
            v.soe > 0.9999 && v.soe < 1.0,
            "restored, then 10 ms of load: {}",
            v.soe
        );
        assert!(v.soc > 0.9999);
        // Back to r0_init, then 10 ms of noise (sigma 1e-4 Ohm/s^0.5: ~1e-5 Ohm).
        assert!(
            v.r0 < r0_init + 1e-4,
            "R0 back to its initial value, got {}",
            v.r0
        );
        assert!(log
            .entries()
            .iter()
            .any(|e| e.message.contains("battery restored")));
        // Held high: no second restoration; the pack drains again.
        for k in 0..1000 {
            m.do_step(120.01 + k as f64 * 0.01, 0.01, &mut log).unwrap();
        }
        let held = m.vars().soe;
        assert!(
            held < 0.995,
            "a level held high must not keep the pack full: {held}"
        );
        // Low, then high again: a new charge.
        m.vars_mut().charge_complete = false;
        m.do_step(130.01, 0.01, &mut log).unwrap();
        m.vars_mut().charge_complete = true;
        m.do_step(130.02, 0.01, &mut log).unwrap();
        assert!(m.vars().soe > 0.9999);
    }

    #[test]
    fn charge_complete_high_at_initialization_is_not_a_charge() {
        let mut m = RintBattery::new(&Environment::default());
        let mut log = Log::default();
        m.vars_mut().battery_soe_init = 0.5;
        m.vars_mut().charge_complete = true;
        // No load, so that any change of the SOE would be a (wrong) restoration.
        m.vars_mut().power = 0.0;
        m.initialize(0.0, &mut log).unwrap();
        m.do_step(0.0, 0.01, &mut log).unwrap();
        assert!((m.vars().soe - 0.5).abs() < 1e-6, "SOE {}", m.vars().soe);
    }
}
