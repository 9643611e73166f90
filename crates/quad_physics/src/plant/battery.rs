//! The plant's internal battery: one of the built-in [`BatteryModel`]s, chosen by
//! `battery.model` ([`BatteryModelKind`]). The plant's integration is generic over the
//! model; [`each_model!`] hands it the model inside, so each model's code is compiled on its
//! own (no dynamic call per RK4 stage).

use super::params::{BatteryModelKind, PlantParams};
use crate::battery::model::{BatteryModel, BatteryState, Electrical};
use crate::battery::rint::{RintBattery, RintModel};
use crate::battery::thevenin::TheveninBattery;
use quad_core::math::ParamError;
use serde::{Deserialize, Serialize};

/// The internal battery.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum PlantBattery {
    /// `battery.model = 0`.
    Rint(RintModel),
    /// `battery.model = 1`.
    Thevenin(TheveninBattery),
}

/// `each_model!(battery, b => expr)`: `expr` with `b` bound to the model inside `battery`
/// (a `&PlantBattery` or `&mut PlantBattery`).
macro_rules! each_model {
    ($battery:expr, $b:ident => $e:expr) => {
        match $battery {
            $crate::plant::battery::PlantBattery::Rint($b) => $e,
            $crate::plant::battery::PlantBattery::Thevenin($b) => $e,
        }
    };
}
pub(crate) use each_model;

impl PlantBattery {
    /// The model `params.battery_model` with its parameters (checked).
    pub fn new(params: &PlantParams) -> Result<Self, ParamError> {
        let shared = &params.battery;
        Ok(match params.battery_model {
            BatteryModelKind::Rint => PlantBattery::Rint(RintModel::new(shared.clone())?),
            BatteryModelKind::Thevenin => PlantBattery::Thevenin(TheveninBattery::new(
                params.thevenin.clone(),
                shared.capacity_ah,
                shared.soe_init,
                shared.discharge_factor,
            )?),
        })
    }

    /// Which model this is.
    pub fn kind(&self) -> BatteryModelKind {
        match self {
            PlantBattery::Rint(_) => BatteryModelKind::Rint,
            PlantBattery::Thevenin(_) => BatteryModelKind::Thevenin,
        }
    }

    /// The Rint battery, if that is the model.
    pub fn as_rint(&self) -> Option<&RintBattery> {
        match self {
            PlantBattery::Rint(m) => Some(m.battery()),
            PlantBattery::Thevenin(_) => None,
        }
    }

    /// The Thevenin battery, if that is the model.
    pub fn as_thevenin(&self) -> Option<&TheveninBattery> {
        match self {
            PlantBattery::Thevenin(b) => Some(b),
            PlantBattery::Rint(_) => None,
        }
    }

    /// The operating point at the current state for a demand of `p` W (Rint: with the exact
    /// eq. (7), [`RintBattery::electrical`]).
    pub fn electrical(&self, p: f64) -> Electrical {
        match self {
            PlantBattery::Rint(m) => m.battery().electrical(p),
            PlantBattery::Thevenin(b) => b.electrical_now(p),
        }
    }

    /// The integrated state.
    pub fn state(&self) -> BatteryState {
        each_model!(self, b => b.state())
    }

    /// SOE now.
    pub fn soe(&self) -> f64 {
        each_model!(self, b => b.soe())
    }

    /// SOC now.
    pub fn soc(&self) -> f64 {
        each_model!(self, b => b.soc())
    }

    /// R0 now, Ohm.
    pub fn r0(&self) -> f64 {
        each_model!(self, b => b.r0())
    }

    /// Energy of a full pack, J.
    pub fn full_energy(&self) -> f64 {
        each_model!(self, b => b.full_energy())
    }

    /// The pack is empty (cut off).
    pub fn depleted(&self) -> bool {
        each_model!(self, b => b.depleted())
    }

    /// [`BatteryModel::begin_substep`].
    pub fn begin_substep(&mut self) {
        each_model!(self, b => b.begin_substep())
    }

    /// [`BatteryModel::end_substep`].
    pub fn end_substep(&mut self, x: &BatteryState, h: f64) {
        each_model!(self, b => b.end_substep(x, h))
    }

    /// A full pack.
    pub fn recharge(&mut self) {
        each_model!(self, b => BatteryModel::recharge(b))
    }

    /// [`BatteryModel::full_loaded_voltage`].
    pub fn full_loaded_voltage(&self, p: f64) -> Result<f64, ParamError> {
        each_model!(self, b => b.full_loaded_voltage(p))
    }

    /// [`BatteryModel::set_discharge_factor`].
    pub fn set_discharge_factor(&mut self, df: f64) -> Result<(), ParamError> {
        each_model!(self, b => BatteryModel::set_discharge_factor(b, df))
    }

    /// [`BatteryModel::validate_state`].
    pub fn validate_state(&self) -> Result<(), String> {
        each_model!(self, b => BatteryModel::validate_state(b))
    }

    /// The battery's own copy of its parameters is what `params` says (the model, and
    /// its parameters: all of `battery.*` for Rint; the circuit, capacity and discharge
    /// factor for Thevenin).
    pub fn agrees_with(&self, params: &PlantParams) -> bool {
        match self {
            PlantBattery::Rint(m) => {
                params.battery_model == BatteryModelKind::Rint
                    && m.battery().params() == &params.battery
            }
            PlantBattery::Thevenin(b) => {
                params.battery_model == BatteryModelKind::Thevenin
                    && b.params() == &params.thevenin
                    && b.capacity_ah() == params.battery.capacity_ah
                    && b.discharge_factor() == params.battery.discharge_factor
            }
        }
    }
}

/// The plant's battery is a given Rint battery when it is that Rint battery (the
/// reference of its `U_oc` expansion aside).
impl PartialEq<RintBattery> for PlantBattery {
    fn eq(&self, other: &RintBattery) -> bool {
        self.as_rint() == Some(other)
    }
}
