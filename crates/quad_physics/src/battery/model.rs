//! The interface a battery model offers the plant: [`BatteryModel`].
//!
//! The plant integrates the battery's state inside its own RK4 without knowing what the
//! numbers mean: it carries [`BATTERY_STATES`] slots of its state vector, asks the model for
//! the operating point at each stage (open-circuit voltage `U_oc`, current `I_L`, loaded
//! voltage `U_L`, the power delivered, whether the demand was limited) and for the state
//! derivative there, and hands the RK4 result back at the end of each internal step. A
//! model also answers the bookkeeping questions of the plant's outputs and events (SOE, SOC,
//! R0, depletion) and restores a full pack on the charging pad.
//!
//! Implementations: [`super::rint::RintBattery`] (the paper's eqs. (2)-(8), exact `U_oc`;
//! the standalone `RintBattery.fmu`), [`super::rint::RintModel`] (the same battery with the
//! plant's `U_oc` expansion, [`super::rint::OcvNear`]) and
//! [`super::thevenin::TheveninBattery`] (R0 plus one RC branch, tabulated OCV).
//!
//! Recipe for a new model: a module in `crates/quad_physics/src/battery/` with its parameters (checked, errors
//! naming the FMI parameter) and a type implementing this trait; a variant of
//! [`crate::plant::battery::PlantBattery`] and of [`crate::plant::params::BatteryModelKind`];
//! its parameters in `modelDescription/QuadPlant.xml` and `crates/quad_models/src/fmu/quad_plant.rs`.

use nalgebra::SVector;
use quad_core::math::rk4::rk4_step;
use quad_core::math::{substep_count, ParamError, StepError};
use serde::{Deserialize, Serialize};

/// Number of integrated battery states the plant carries (Rint: SOE, SOC; Thevenin: SOC,
/// U_1).
pub const BATTERY_STATES: usize = 2;

/// A battery model's integrated state (its meaning is the model's).
pub type BatteryState = SVector<f64, BATTERY_STATES>;

/// The electrical operating point for a power demand.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Electrical {
    /// U_oc, V.
    pub ocv: f64,
    /// I_L, A.
    pub current: f64,
    /// U_L, V.
    pub voltage: f64,
    /// Power actually delivered to the load, W (= demand unless `limited`).
    pub power_delivered: f64,
    /// The demand could not be met (brownout, eq. (8) erratum 4, or the cut-off of an empty
    /// pack).
    pub limited: bool,
}

/// The loaded voltage of a full battery (open-circuit voltage `ocv_full`, series
/// resistance `r0`) at the hover power `p_hover`, eq. (8); an error naming the resistance
/// parameter `r0_name` when the battery cannot deliver that power.
pub fn full_loaded_voltage(
    ocv_full: f64,
    r0: f64,
    r0_name: &str,
    p_hover: f64,
) -> Result<f64, ParamError> {
    quad_core::math::check_finite("hover power", p_hover)?;
    let e = operating_point(ocv_full, r0, p_hover, false);
    if e.limited {
        return Err(ParamError::new(
            r0_name,
            format!(
                "too large: a full battery cannot deliver the hover power {p_hover} W \
                 (maximum {} W)",
                e.power_delivered
            ),
        ));
    }
    Ok(e.voltage)
}

/// Eqs. (6)-(8) for a source voltage `ocv` behind a resistance `r0` > 0 and demand `p`, with
/// the brownout rule (maximum power `ocv^2 / (4 r0)` when eq. (8) has no real root) and the
/// cut-off (`depleted`: a positive demand gets nothing). Never NaN for finite inputs.
pub fn operating_point(ocv: f64, r0: f64, p: f64, depleted: bool) -> Electrical {
    if depleted && p > 0.0 {
        return Electrical {
            ocv,
            current: 0.0,
            voltage: 0.0,
            power_delivered: 0.0,
            limited: true,
        };
    }
    let disc = ocv * ocv - 4.0 * r0 * p;
    if disc < 0.0 {
        let current = ocv / (2.0 * r0);
        Electrical {
            ocv,
            current,
            voltage: 0.5 * ocv,
            power_delivered: ocv * ocv / (4.0 * r0),
            limited: true,
        }
    } else {
        let current = 2.0 * p / (ocv + disc.sqrt());
        Electrical {
            ocv,
            current,
            voltage: ocv - current * r0,
            power_delivered: p,
            limited: false,
        }
    }
}

/// Summary of a standalone [`BatteryModel::integrate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatteryStepSummary {
    /// Operating point at the end of the step (state after the step, same demand).
    pub electrical: Electrical,
    /// The demand was limited (brownout or cut-off) in at least one substep.
    pub any_limited: bool,
    /// SOE reached 0 during this step (it was > 0 before).
    pub depleted_now: bool,
}

/// What a battery model offers the plant (module docs).
pub trait BatteryModel {
    /// What a stage evaluation computes from the state before the demand is known (the
    /// open-circuit voltage, ...): one per RK4 stage, used for every demand the plant tries
    /// there (the voltage thrust law's fixed-point loop tries several).
    type Stage: Copy;

    /// The integrated state now.
    fn state(&self) -> BatteryState;
    /// The stage quantities at state `x` (an RK4 stage value, not yet saturated).
    fn stage(&self, x: &BatteryState) -> Self::Stage;
    /// The operating point for a demand of `p` W at stage `s`.
    fn operating_point(&self, s: &Self::Stage, p: f64) -> Electrical;
    /// `dx/dt` at stage `s` with operating point `e` (from [`BatteryModel::operating_point`]
    /// at `s`).
    fn derivative(&self, s: &Self::Stage, e: &Electrical) -> BatteryState;
    /// SOE at stage `s`, as integrated (the caller clamps it to [0, 1]).
    fn stage_soe(&self, s: &Self::Stage) -> f64;
    /// SOC at stage `s`, as integrated (the caller clamps it to [0, 1]).
    fn stage_soc(&self, s: &Self::Stage) -> f64;
    /// The pack is cut off at stage `s` (a positive demand gets nothing).
    fn stage_depleted(&self, s: &Self::Stage) -> bool;
    /// Power dissipated inside the pack at stage `s` with operating point `e`, W (the
    /// losses: the cells give `P_delivered` plus this plus what the pack's capacitances
    /// store).
    fn losses(&self, s: &Self::Stage, e: &Electrical) -> f64;

    /// Start of an internal step, before the first stage at the current state.
    fn begin_substep(&mut self);
    /// End of an internal step of length `h`: the RK4 result `x` becomes the state
    /// (saturated to the model's bounds), then the model's own slow updates (R0).
    fn end_substep(&mut self, x: &BatteryState, h: f64);
    /// A full pack (the charging pad).
    fn recharge(&mut self);

    /// State of energy now, in [0, 1].
    fn soe(&self) -> f64;
    /// State of charge now, in [0, 1].
    fn soc(&self) -> f64;
    /// Series resistance R0 now, Ohm.
    fn r0(&self) -> f64;
    /// Energy of a full pack, J: `(1 - SOE)` times this is what the cells have given.
    fn full_energy(&self) -> f64;
    /// The pack is empty now (cut off).
    fn depleted(&self) -> bool {
        self.soe() <= 0.0
    }
    /// U_L_full of the voltage thrust law: the loaded voltage of a full, rested pack at its
    /// initial resistance delivering `p` W; an error naming the parameter if it cannot.
    fn full_loaded_voltage(&self, p: f64) -> Result<f64, ParamError>;
    /// Changes `battery.discharge_factor` (tunable) mid-run.
    fn set_discharge_factor(&mut self, df: f64) -> Result<(), ParamError>;
    /// Checks of a state restored from bytes.
    fn validate_state(&self) -> Result<(), String>;

    /// The operating point at the current state for a demand of `p` W.
    fn electrical_now(&self, p: f64) -> Electrical {
        self.operating_point(&self.stage(&self.state()), p)
    }

    /// Integrates on its own over a communication step `h` with constant demand `p_demand`:
    /// `n = ceil(h / step_max - 1e-9)` equal substeps ([`substep_count`]), each
    /// [`BatteryModel::begin_substep`], RK4 ([`rk4_step`]) with the demand held, and
    /// [`BatteryModel::end_substep`]. A non-finite demand or a bad step is refused, the
    /// state unchanged.
    fn integrate(
        &mut self,
        p_demand: f64,
        h: f64,
        step_max: f64,
    ) -> Result<BatteryStepSummary, StepError> {
        if !p_demand.is_finite() {
            return Err(StepError::NonFiniteInput {
                name: "power",
                value: p_demand,
            });
        }
        let n = substep_count(h, step_max)?;
        let hs = h / n as f64;
        let was_depleted = self.depleted();
        let mut any_limited = false;
        for _ in 0..n {
            self.begin_substep();
            let x0 = self.state();
            let s1 = self.stage(&x0);
            let e1 = self.operating_point(&s1, p_demand);
            any_limited |= e1.limited;
            let k1 = self.derivative(&s1, &e1);
            let x = rk4_step(&x0, hs, k1, &mut |x: &BatteryState| {
                let s = self.stage(x);
                self.derivative(&s, &self.operating_point(&s, p_demand))
            });
            self.end_substep(&x, hs);
        }
        let electrical = self.electrical_now(p_demand);
        Ok(BatteryStepSummary {
            electrical,
            any_limited: any_limited || electrical.limited,
            depleted_now: !was_depleted && self.depleted(),
        })
    }
}
