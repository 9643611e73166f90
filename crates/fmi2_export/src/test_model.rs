//! A model small enough to write its variable table by hand, for the layer's own tests:
//! a store drained at the input rate `power` (level' = -power / 3600).

use crate::model::{
    Causality, Environment, Initial, Log, Model, ModelError, VarType, Variability, VariableAccess,
    VariableInfo,
};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DrainVars {
    pub power: f64,
    pub level: f64,
}

static VARIABLES: [VariableInfo; 2] = [
    VariableInfo {
        name: "power",
        value_reference: 0,
        ty: VarType::Real,
        causality: Causality::Input,
        variability: Variability::Continuous,
        initial: None,
        min: None,
        max: None,
    },
    VariableInfo {
        name: "level",
        value_reference: 1,
        ty: VarType::Real,
        causality: Causality::Output,
        variability: Variability::Continuous,
        initial: Some(Initial::Calculated),
        min: None,
        max: None,
    },
];

impl VariableAccess for DrainVars {
    fn variables() -> &'static [VariableInfo] {
        &VARIABLES
    }
    fn start() -> Self {
        DrainVars {
            power: 0.0,
            level: 1.0,
        }
    }
    fn index_of(ty: VarType, vr: u32) -> Option<usize> {
        (ty == VarType::Real && vr < 2).then_some(vr as usize)
    }
    fn get_real(&self, vr: u32) -> Option<f64> {
        match vr {
            0 => Some(self.power),
            1 => Some(self.level),
            _ => None,
        }
    }
    fn set_real(&mut self, vr: u32, value: f64) -> bool {
        match vr {
            0 => self.power = value,
            1 => self.level = value,
            _ => return false,
        }
        true
    }
    fn get_integer(&self, _: u32) -> Option<i32> {
        None
    }
    fn set_integer(&mut self, _: u32, _: i32) -> bool {
        false
    }
    fn get_boolean(&self, _: u32) -> Option<bool> {
        None
    }
    fn set_boolean(&mut self, _: u32, _: bool) -> bool {
        false
    }
    fn get_string(&self, _: u32) -> Option<&str> {
        None
    }
    fn set_string(&mut self, _: u32, _: &str) -> bool {
        false
    }
    fn real_outputs_finite(&self) -> bool {
        self.level.is_finite()
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Drain {
    vars: DrainVars,
    initialized: bool,
}

impl Model for Drain {
    type Vars = DrainVars;
    const MODEL_IDENTIFIER: &'static str = "Drain";
    const GUID: &'static str = "{00000000-0000-0000-0000-000000000001}";
    const LOG_CATEGORIES: &'static [&'static str] = &[];

    fn new(_: &Environment) -> Self {
        Drain {
            vars: DrainVars::start(),
            initialized: false,
        }
    }
    fn vars(&self) -> &DrainVars {
        &self.vars
    }
    fn vars_mut(&mut self) -> &mut DrainVars {
        &mut self.vars
    }
    fn initialize(&mut self, _: f64, _: &mut Log) -> Result<(), ModelError> {
        self.initialized = true;
        Ok(())
    }
    fn do_step(&mut self, _: f64, h: f64, _: &mut Log) -> Result<(), ModelError> {
        self.vars.level -= self.vars.power / 3600.0 * h;
        Ok(())
    }
    fn is_initialized(&self) -> bool {
        self.initialized
    }
}
