//! The Rint battery of the paper's section 2.2 (equivalent circuit of ref. \[7\], Fig. 1).
//!
//! Equations (SI units; `E_crit = 3600 * battery.energy` J, `Q_c = battery.capacity` Ah):
//! - eq. (7) with erratum 3: `U_oc = v_L + k_soe SOE + lambda_b exp(-gamma SOE)`, with
//!   `lambda_b <= 0` (a knee at low SOE) and `k_soe >= 0`; `k_soe = 0` is eq. (7) as printed.
//!   SOE is clamped to [0, 1] inside the formula.
//! - eq. (8), solved stably: `I_L = 2 P / (U_oc + sqrt(U_oc^2 - 4 R0 P))` (algebraically
//!   the printed root, without the cancellation for small P).
//!   Erratum 4 (brownout): when `U_oc^2 < 4 R0 P` the battery delivers its maximum power
//!   `U_oc^2 / (4 R0)` at `I_L = U_oc / (2 R0)`, `U_L = U_oc / 2`, and reports `limited`.
//!   Cut-off: at SOE <= 0 a positive demand gets nothing (`I_L = 0`, `U_L = 0`,
//!   `limited`): the pack's protection has disconnected it. Negative demand (charging) is
//!   accepted by the standalone model.
//! - eq. (6): `U_L = U_oc - I_L R0`, so that `U_L I_L = P` whenever not limited.
//! - eq. (4) with erratum 2 and the discharge factor `df`:
//!   `dSOE/dt = -df (P_delivered + I_L^2 R0) / E_crit`; eq. (3):
//!   `dSOC/dt = -df I_L / (3600 Q_c)`. Both saturate at 0 (and at 1 when charging).
//! - eq. (5): `dR0 = r0_drift dt + r0_sigma dW`, integrated by Euler-Maruyama once per
//!   internal step of length `h` *after* the RK4 update of SOE and SOC (R0 is held constant
//!   within the step): `R0 <- max(R0 + r0_drift h + r0_sigma sqrt(h) N, r0_init)`, `N` one
//!   [`Rng::normal`] draw (no draw at all when `r0_sigma = 0`). R0 never goes below its
//!   initial value.
//!
//! Standalone integration ([`RintBattery::step`], [`BatteryModel::integrate`]):
//! `n = ceil(h / step_max - 1e-9)` equal substeps ([`quad_core::math::substep_count`]); in each,
//! classic RK4 ([`quad_core::math::rk4::rk4_step`]) on (SOE, SOC) with the power held at its
//! input value and R0 held, then saturation, then the R0 update. The plant integrates the
//! same derivatives through [`RintModel`] (the battery plus the reference of the `U_oc`
//! expansion [`OcvNear`]) inside its own RK4 and ends each internal step with the same
//! [`RintBattery::end_substep`], so a plant drawing constant power and the standalone
//! battery agree.

pub use super::model::{operating_point, BatteryStepSummary, Electrical};
use super::model::{BatteryModel, BatteryState};
use quad_core::math::rng::Rng;
use quad_core::math::{
    check_finite, check_non_negative, check_positive, check_range, ParamError, StepError,
};
use serde::{Deserialize, Serialize};

/// Parameters of the Rint battery. Public FMI names are `battery.<name>` as listed on each
/// field. Defaults: a 4S 1500 mAh LiPo.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RintParams {
    /// `battery.capacity`, Q_c in Ah. Default 1.5 (a 1500 mAh pack).
    pub capacity_ah: f64,
    /// `battery.energy`, E_crit in Wh. Default 22.2 = 4 cells x 3.7 V nominal x 1.5 Ah.
    pub energy_wh: f64,
    /// `battery.v_L`, V. Default 14.4: with `k_soe` and `lambda_b` below,
    /// U_oc(1) = 16.8 V (4.2 V/cell, full), U_oc(0.5) = 15.58 V, U_oc(0.1) = 13.76 V,
    /// U_oc(0) = 12.0 V (3.0 V/cell, empty).
    pub v_l: f64,
    /// `battery.k_soe`, V per unit SOE (erratum 3 linear term). Default 2.4: the plateau slope
    /// of a LiPo, 0.6 V/cell from empty to full.
    pub k_soe: f64,
    /// `battery.lambda_b`, V. Default -2.4 (erratum 3: negative, the knee at low SOE).
    pub lambda_b: f64,
    /// `battery.gamma`, 1. Default 10: the knee is confined below SOE ~ 0.3
    /// (exp(-3) = 5%).
    pub gamma: f64,
    /// `battery.r0_init`, Ohm. Default 0.04: about 10 mOhm per cell including wiring, typical
    /// DC resistance of a healthy 4S 1500 mAh pack.
    pub r0_init: f64,
    /// `battery.r0_drift`, Ohm/s. Default 1e-5: +6 mOhm (+15%) over a 10 min flight.
    pub r0_drift: f64,
    /// `battery.r0_sigma`, Ohm/sqrt(s). Default 1e-4: standard deviation 2.4 mOhm after
    /// 10 min, below the drift.
    pub r0_sigma: f64,
    /// `battery.seed`: seed of the R0 noise (an FMI Integer; the glue maps it to u64).
    /// Default 1.
    pub seed: u64,
    /// `battery.soe_init`, in [0, 1]. Default 1 (full). SOC starts at the same value (the
    /// paper treats SOE and SOC as equivalent, section 2.2).
    pub soe_init: f64,
    /// `battery.discharge_factor`, > 0. Default 1 (nominal); > 1 drains faster than the model
    /// predicts (the paper's robustness test).
    pub discharge_factor: f64,
}

impl Default for RintParams {
    fn default() -> Self {
        RintParams {
            capacity_ah: 1.5,
            energy_wh: 22.2,
            v_l: 14.4,
            k_soe: 2.4,
            lambda_b: -2.4,
            gamma: 10.0,
            r0_init: 0.04,
            r0_drift: 1e-5,
            r0_sigma: 1e-4,
            seed: 1,
            soe_init: 1.0,
            discharge_factor: 1.0,
        }
    }
}

/// The check of `battery.discharge_factor` (> 0: at 0 the battery would stop
/// discharging), the one [`RintParams::validate`] and every later change use.
pub fn check_discharge_factor(df: f64) -> Result<(), ParamError> {
    check_positive("battery.discharge_factor", df)
}

impl RintParams {
    /// Check every parameter; the error names it by its FMI name.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_positive("battery.capacity", self.capacity_ah)?;
        check_positive("battery.energy", self.energy_wh)?;
        check_finite("battery.v_L", self.v_l)?;
        check_non_negative("battery.k_soe", self.k_soe)?;
        check_finite("battery.lambda_b", self.lambda_b)?;
        if self.lambda_b > 0.0 {
            return Err(ParamError::new(
                "battery.lambda_b",
                format!(
                    "must be <= 0 (a knee at low SOE, erratum 3 of eq. (7)), got {}",
                    self.lambda_b
                ),
            ));
        }
        check_positive("battery.gamma", self.gamma)?;
        check_positive("battery.r0_init", self.r0_init)?;
        check_non_negative("battery.r0_drift", self.r0_drift)?;
        check_non_negative("battery.r0_sigma", self.r0_sigma)?;
        check_range("battery.soe_init", self.soe_init, 0.0, 1.0)?;
        check_discharge_factor(self.discharge_factor)?;
        // With k_soe >= 0 and lambda_b <= 0, U_oc increases with SOE: U_oc(0) > 0 suffices.
        let u0 = self.v_l + self.lambda_b;
        if u0 <= 0.0 {
            return Err(ParamError::new(
                "battery.v_L",
                format!(
                    "must make the open-circuit voltage at SOE 0 positive: \
                     v_L + lambda_b = {u0} V"
                ),
            ));
        }
        Ok(())
    }

    /// Open-circuit voltage, eq. (7) with the erratum-3 linear term; SOE clamped to [0, 1].
    pub fn ocv(&self, soe: f64) -> f64 {
        let s = soe.clamp(0.0, 1.0);
        self.v_l + self.k_soe * s + self.knee(s)
    }

    /// The knee term `lambda_b exp(-gamma s)` of eq. (7) at a clamped SOE `s`.
    fn knee(&self, s: f64) -> f64 {
        self.lambda_b * (-self.gamma * s).exp()
    }

    /// E_crit in joules.
    pub fn energy_j(&self) -> f64 {
        3600.0 * self.energy_wh
    }
}

/// Largest `|gamma (s - s0)|` for which [`OcvNear::at`] uses the expansion.
const NEAR_X_MAX: f64 = 1e-3;

/// Eq. (7) at SOE values near a reference `s0`, without an `exp` per call: the RK4 stages of
/// one internal step differ in SOE by about 1e-6.
///
/// `lambda_b exp(-gamma s) = knee(s0) exp(-x)`, `x = gamma (s - s0)`; for `|x| <= 1e-3` the
/// Taylor series to fourth order, `exp(-x) = 1 - x (1 - x (1/2 - x (1/6 - x / 24)))`, leaves
/// a remainder of about `|x|^5 / 120 = 8.3e-18` relative (below 8.4e-18 for either sign):
/// eq. (7) to rounding (within an ulp or two, not bit for bit). Farther from `s0`
/// the exponential is evaluated. SOE is clamped to [0, 1] as in [`RintParams::ocv`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OcvNear {
    s0: f64,
    knee0: f64,
}

impl OcvNear {
    /// The reference at SOE `s0`.
    pub fn new(params: &RintParams, s0: f64) -> Self {
        let s0 = s0.clamp(0.0, 1.0);
        OcvNear {
            s0,
            knee0: params.knee(s0),
        }
    }

    /// True when `soe` is within half the expansion's range of the reference
    /// (`|gamma (soe - s0)| <= 5e-4`).
    pub fn covers(&self, params: &RintParams, soe: f64) -> bool {
        (params.gamma * (soe.clamp(0.0, 1.0) - self.s0)).abs() <= 0.5 * NEAR_X_MAX
    }

    /// True when the fields are what [`OcvNear::new`] computes for `params` from the
    /// reference SOE, to 1e-14 of `|lambda_b|` (a check of a restored state; not bit for
    /// bit, so that a state saved with another `libm` is accepted).
    pub fn is_consistent(&self, params: &RintParams) -> bool {
        (0.0..=1.0).contains(&self.s0)
            && (self.knee0 - params.knee(self.s0)).abs() <= 1e-14 * params.lambda_b.abs()
    }

    /// U_oc at SOE `soe`, V (`params` must be those the reference was built with).
    pub fn at(&self, params: &RintParams, soe: f64) -> f64 {
        let s = soe.clamp(0.0, 1.0);
        let x = params.gamma * (s - self.s0);
        let knee = if x == 0.0 {
            self.knee0
        } else if x.abs() <= NEAR_X_MAX {
            self.knee0 * (1.0 - x * (1.0 - x * (0.5 - x * (1.0 / 6.0 - x * (1.0 / 24.0)))))
        } else {
            params.knee(s)
        };
        params.v_l + params.k_soe * s + knee
    }
}

/// State and parameters of one Rint battery.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RintBattery {
    params: RintParams,
    /// State of energy in [0, 1].
    pub soe: f64,
    /// State of charge in [0, 1].
    pub soc: f64,
    /// Internal resistance R0, Ohm, >= r0_init.
    pub r0: f64,
    rng: Rng,
}

/// `1 / E_crit` (1/J) and `1 / (3600 Q_c)` (1/C), the reciprocals of eqs. (3) and (4),
/// from [`RintBattery::reciprocals`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Reciprocals {
    energy: f64,
    charge: f64,
}

impl RintBattery {
    /// A battery at `soe_init` (SOC = SOE), R0 = `r0_init`, noise seeded from `seed`.
    pub fn new(params: RintParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(RintBattery {
            soe: params.soe_init,
            soc: params.soe_init,
            r0: params.r0_init,
            rng: Rng::new(params.seed),
            params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &RintParams {
        &self.params
    }

    /// Operating point at the current state for demand `p_demand` (W), eqs. (6)-(8).
    pub fn electrical(&self, p_demand: f64) -> Electrical {
        self.electrical_at(self.soe, p_demand)
    }

    /// Operating point at state-of-energy `soe` (an RK stage value) and the current R0.
    pub fn electrical_at(&self, soe: f64, p_demand: f64) -> Electrical {
        self.electrical_with_ocv(self.params.ocv(soe), soe, p_demand)
    }

    /// Operating point at SOE `soe` whose open-circuit voltage `ocv` the caller has
    /// computed (once for several demands, or by [`OcvNear`]).
    pub fn electrical_with_ocv(&self, ocv: f64, soe: f64, p_demand: f64) -> Electrical {
        operating_point(ocv, self.r0, p_demand, soe <= 0.0)
    }

    /// An [`OcvNear`] reference at SOE `s0` for this battery's parameters.
    pub fn ocv_near(&self, s0: f64) -> OcvNear {
        OcvNear::new(&self.params, s0)
    }

    /// (dSOE/dt, dSOC/dt, operating point) at stage values `soe` for demand `p_demand`,
    /// eqs. (3), (4) with erratum 2 and the discharge factor.
    pub fn derivatives_at(&self, soe: f64, p_demand: f64) -> (f64, f64, Electrical) {
        let e = self.electrical_at(soe, p_demand);
        let (dsoe, dsoc) = self.derivatives_from(&e);
        (dsoe, dsoc, e)
    }

    /// (dSOE/dt, dSOC/dt) for an operating point `e` computed at the current R0:
    /// `-df (P_delivered + I_L^2 R0) / E_crit` and `-df I_L / (3600 Q_c)`. The power the
    /// cells give, `P_delivered + I_L^2 R0`, is `U_oc I_L` (eq. (6), `U_L = U_oc - R0 I_L`,
    /// with `P_delivered = U_L I_L`; also on the brownout and cut-off branches), computed
    /// so: one product on the current instead of three.
    pub fn derivatives_from(&self, e: &Electrical) -> (f64, f64) {
        self.derivatives_with(e, &self.reciprocals())
    }

    /// The reciprocals [`RintBattery::derivatives_with`] multiplies by, for a caller that
    /// evaluates the derivatives many times with the same parameters.
    pub fn reciprocals(&self) -> Reciprocals {
        Reciprocals {
            energy: 1.0 / self.params.energy_j(),
            charge: 1.0 / (3600.0 * self.params.capacity_ah),
        }
    }

    /// [`RintBattery::derivatives_from`] with reciprocals `r` from
    /// [`RintBattery::reciprocals`] (the same result, without the divisions).
    pub fn derivatives_with(&self, e: &Electrical, r: &Reciprocals) -> (f64, f64) {
        let df = self.params.discharge_factor;
        let dsoe = e.current * (e.ocv * (-df * r.energy));
        let dsoc = e.current * (-df * r.charge);
        (dsoe, dsoc)
    }

    /// End of an internal step of length `h`: saturate SOE and SOC to [0, 1], then the
    /// Euler-Maruyama update of R0 (eq. (5)), floored at `r0_init`.
    pub fn end_substep(&mut self, h: f64) {
        self.soe = self.soe.clamp(0.0, 1.0);
        self.soc = self.soc.clamp(0.0, 1.0);
        let mut r0 = self.r0 + self.params.r0_drift * h;
        if self.params.r0_sigma > 0.0 {
            r0 += self.params.r0_sigma * h.sqrt() * self.rng.normal();
        }
        self.r0 = r0.max(self.params.r0_init);
    }

    /// Checks of a state restored from bytes: its own parameters pass
    /// [`RintParams::validate`], SOE and SOC in [0, 1], R0 a positive number not below
    /// `r0_init`, the noise generator's held value one it can give.
    pub fn validate_state(&self) -> Result<(), String> {
        self.params
            .validate()
            .map_err(|e| format!("the battery's own parameters are invalid: {e}"))?;
        for (name, x) in [("SOE", self.soe), ("SOC", self.soc)] {
            if !(0.0..=1.0).contains(&x) {
                return Err(format!("{name} = {x} is outside [0, 1]"));
            }
        }
        if !(self.r0.is_finite() && self.r0 >= self.params.r0_init) {
            return Err(format!(
                "R0 = {} is not a number >= r0_init = {}",
                self.r0, self.params.r0_init
            ));
        }
        self.rng.validate()
    }

    /// Changes the discharge factor (a tunable parameter of the FMUs) mid-run, checked by
    /// [`check_discharge_factor`] as at initialization.
    pub fn set_discharge_factor(&mut self, df: f64) -> Result<(), ParamError> {
        check_discharge_factor(df)?;
        self.params.discharge_factor = df;
        Ok(())
    }

    /// Restore a full battery: SOE = SOC = 1, R0 = r0_init (the noise generator continues).
    pub fn recharge(&mut self) {
        self.soe = 1.0;
        self.soc = 1.0;
        self.r0 = self.params.r0_init;
    }

    /// Integrate on its own over a communication step `h` with constant demand `p_demand`
    /// (the RintBattery FMU): the substep rule, RK4 and R0 update of the module docs
    /// ([`BatteryModel::integrate`] with the exact eq. (7)).
    pub fn step(
        &mut self,
        p_demand: f64,
        h: f64,
        step_max: f64,
    ) -> Result<BatteryStepSummary, StepError> {
        self.integrate(p_demand, h, step_max)
    }
}

/// A Rint stage: SOE and SOC as integrated, and U_oc of eq. (7) there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RintStage {
    soe: f64,
    soc: f64,
    ocv: f64,
}

/// The state vector of a Rint battery: (SOE, SOC).
fn rint_state(b: &RintBattery) -> BatteryState {
    BatteryState::new(b.soe, b.soc)
}

/// The Rint battery with the exact eq. (7) at every stage (the standalone battery).
impl BatteryModel for RintBattery {
    type Stage = RintStage;

    fn state(&self) -> BatteryState {
        rint_state(self)
    }

    fn stage(&self, x: &BatteryState) -> RintStage {
        RintStage {
            soe: x[0],
            soc: x[1],
            ocv: self.params.ocv(x[0]),
        }
    }

    fn operating_point(&self, s: &RintStage, p: f64) -> Electrical {
        self.electrical_with_ocv(s.ocv, s.soe, p)
    }

    fn derivative(&self, _s: &RintStage, e: &Electrical) -> BatteryState {
        let (dsoe, dsoc) = self.derivatives_from(e);
        BatteryState::new(dsoe, dsoc)
    }

    fn stage_soe(&self, s: &RintStage) -> f64 {
        s.soe
    }

    fn stage_soc(&self, s: &RintStage) -> f64 {
        s.soc
    }

    fn stage_depleted(&self, s: &RintStage) -> bool {
        s.soe <= 0.0
    }

    fn losses(&self, _s: &RintStage, e: &Electrical) -> f64 {
        e.current * e.current * self.r0
    }

    fn begin_substep(&mut self) {}

    fn end_substep(&mut self, x: &BatteryState, h: f64) {
        self.soe = x[0];
        self.soc = x[1];
        RintBattery::end_substep(self, h);
    }

    fn recharge(&mut self) {
        RintBattery::recharge(self);
    }

    fn soe(&self) -> f64 {
        self.soe
    }

    fn soc(&self) -> f64 {
        self.soc
    }

    fn r0(&self) -> f64 {
        self.r0
    }

    fn full_energy(&self) -> f64 {
        self.params.energy_j()
    }

    fn full_loaded_voltage(&self, p: f64) -> Result<f64, ParamError> {
        super::thrust_loss::loaded_voltage_full(&self.params, p)
    }

    fn set_discharge_factor(&mut self, df: f64) -> Result<(), ParamError> {
        RintBattery::set_discharge_factor(self, df)
    }

    fn validate_state(&self) -> Result<(), String> {
        RintBattery::validate_state(self)
    }
}

/// The Rint battery as the plant integrates it: eq. (7) by the expansion about a reference
/// SOE ([`OcvNear`], the formula to rounding without an `exp` per stage) and the reciprocals
/// of eqs. (3), (4) computed once. The reference is part of the state: it moves to the SOE
/// an internal step starts from when that SOE is no longer [covered](OcvNear::covers), and
/// only then, so a run does not depend on where the communication points fall, and a
/// restored state continues bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RintModel {
    battery: RintBattery,
    ocv_ref: OcvNear,
    rates: Reciprocals,
}

impl RintModel {
    /// A new battery ([`RintBattery::new`]), the reference at its initial SOE.
    pub fn new(params: RintParams) -> Result<Self, ParamError> {
        let battery = RintBattery::new(params)?;
        Ok(RintModel {
            ocv_ref: battery.ocv_near(battery.soe),
            rates: battery.reciprocals(),
            battery,
        })
    }

    /// The battery itself.
    pub fn battery(&self) -> &RintBattery {
        &self.battery
    }
}

impl BatteryModel for RintModel {
    type Stage = RintStage;

    fn state(&self) -> BatteryState {
        rint_state(&self.battery)
    }

    #[inline(always)]
    fn stage(&self, x: &BatteryState) -> RintStage {
        RintStage {
            soe: x[0],
            soc: x[1],
            ocv: self.ocv_ref.at(&self.battery.params, x[0]),
        }
    }

    #[inline(always)]
    fn operating_point(&self, s: &RintStage, p: f64) -> Electrical {
        self.battery.electrical_with_ocv(s.ocv, s.soe, p)
    }

    #[inline(always)]
    fn derivative(&self, _s: &RintStage, e: &Electrical) -> BatteryState {
        let (dsoe, dsoc) = self.battery.derivatives_with(e, &self.rates);
        BatteryState::new(dsoe, dsoc)
    }

    fn stage_soe(&self, s: &RintStage) -> f64 {
        s.soe
    }

    fn stage_soc(&self, s: &RintStage) -> f64 {
        s.soc
    }

    fn stage_depleted(&self, s: &RintStage) -> bool {
        s.soe <= 0.0
    }

    fn losses(&self, s: &RintStage, e: &Electrical) -> f64 {
        self.battery.losses(s, e)
    }

    fn begin_substep(&mut self) {
        let soe = self.battery.soe;
        if !self.ocv_ref.covers(&self.battery.params, soe) {
            self.ocv_ref = self.battery.ocv_near(soe);
        }
    }

    fn end_substep(&mut self, x: &BatteryState, h: f64) {
        BatteryModel::end_substep(&mut self.battery, x, h);
    }

    fn recharge(&mut self) {
        self.battery.recharge();
    }

    fn soe(&self) -> f64 {
        self.battery.soe
    }

    fn soc(&self) -> f64 {
        self.battery.soc
    }

    fn r0(&self) -> f64 {
        self.battery.r0
    }

    fn full_energy(&self) -> f64 {
        self.battery.params.energy_j()
    }

    fn full_loaded_voltage(&self, p: f64) -> Result<f64, ParamError> {
        BatteryModel::full_loaded_voltage(&self.battery, p)
    }

    fn set_discharge_factor(&mut self, df: f64) -> Result<(), ParamError> {
        self.battery.set_discharge_factor(df)
    }

    /// The battery's checks ([`RintBattery::validate_state`]), the reference consistent
    /// with the parameters ([`OcvNear::is_consistent`]) and the reciprocals those of the
    /// parameters.
    fn validate_state(&self) -> Result<(), String> {
        self.battery.validate_state()?;
        if !self.ocv_ref.is_consistent(&self.battery.params) {
            return Err("the open-circuit-voltage reference is inconsistent".into());
        }
        if self.rates != self.battery.reciprocals() {
            return Err("the battery's reciprocals differ from its parameters'".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quiet() -> RintParams {
        RintParams {
            r0_drift: 0.0,
            r0_sigma: 0.0,
            ..RintParams::default()
        }
    }

    #[test]
    fn default_voltages_are_a_4s_lipo() {
        let p = RintParams::default();
        p.validate().unwrap();
        assert!((p.ocv(1.0) - 16.8).abs() < 1e-3, "{}", p.ocv(1.0));
        assert!((p.ocv(0.0) - 12.0).abs() < 1e-12);
        // Monotone with a knee: the slope at low SOE is much steeper than on the plateau.
        let slope = |s: f64| (p.ocv(s + 1e-6) - p.ocv(s)) / 1e-6;
        assert!(slope(0.02) > 5.0 * slope(0.6));
        for i in 0..100 {
            let s = i as f64 / 100.0;
            assert!(p.ocv(s + 0.01) > p.ocv(s));
        }
    }

    #[test]
    fn ocv_near_a_reference_is_eq7_to_rounding() {
        for gamma in [10.0, 0.5, 200.0] {
            let p = RintParams {
                gamma,
                ..RintParams::default()
            };
            for &s0 in &[1.0, 0.6, 0.2, 0.01, 0.0] {
                let near = OcvNear::new(&p, s0);
                assert_eq!(near.at(&p, s0), p.ocv(s0));
                // Inside the expansion (|gamma d| <= 1e-3) and outside it (exp evaluated).
                for &d in &[1e-9, -3e-7, 2e-5, -1e-4, 4e-3, -0.05, 0.3] {
                    let s = s0 + d;
                    let (got, want) = (near.at(&p, s), p.ocv(s));
                    assert!(
                        (got - want).abs() <= 4.0 * f64::EPSILON * want,
                        "gamma {gamma} s0 {s0} d {d}: {got} vs {want}"
                    );
                }
            }
        }
        let p = RintParams::default();
        let near = OcvNear::new(&p, 0.5);
        assert!(near.covers(&p, 0.5 + 4e-5) && !near.covers(&p, 0.5 - 6e-5));
        assert!(near.is_consistent(&p));
        let moved = OcvNear { s0: 0.6, ..near };
        assert!(!moved.is_consistent(&p));
    }

    #[test]
    fn eq8_identity_when_not_limited() {
        let b = RintBattery::new(RintParams::default()).unwrap();
        for &soe in &[1.0, 0.7, 0.3, 0.05] {
            for &p in &[0.0, 5.0, 120.0, 400.0, 900.0] {
                let e = b.electrical_at(soe, p);
                assert!(!e.limited);
                assert!((e.voltage * e.current - p).abs() <= 1e-9 * p.max(1.0));
                assert!((e.voltage - (e.ocv - e.current * b.r0)).abs() < 1e-12);
                assert_eq!(e.power_delivered, p);
            }
        }
        // Hand check at SOE 1: U_oc = 16.8 - 2.4 e^-10 = 16.799891, P = 120 W, R0 = 0.04:
        // I = (16.799891 - sqrt(16.799891^2 - 19.2)) / 0.08 = 7.26870 A, U_L = 16.50914 V.
        let e = b.electrical_at(1.0, 120.0);
        assert!((e.current - 7.26870).abs() < 1e-5, "{}", e.current);
        assert!((e.voltage - 16.50914).abs() < 1e-5, "{}", e.voltage);
    }

    #[test]
    fn soe_rate_is_the_cells_power_on_every_branch() {
        // dSOE/dt is computed as -df U_oc I / E_crit: eq. (3) with the cells' power
        // P_delivered + I^2 R0 written as U_oc I (eq. (6)). The two agree to rounding when
        // the demand is met, in a brownout and at the cut-off: each side is four rounded
        // operations on the same operating point, and the rounding of I itself enters only
        // with the factor U_oc - 2 R0 I (small near the maximum power): 4 EPSILON (the
        // largest difference on these points is 1.7).
        let b = RintBattery::new(RintParams {
            discharge_factor: 3.0,
            ..RintParams::default()
        })
        .unwrap();
        let pmax = |soe: f64| b.params().ocv(soe).powi(2) / (4.0 * b.r0);
        let e_crit = b.params().energy_j();
        let mut branches = [0; 3];
        for &soe in &[1.0, 0.5, 0.05, 0.0] {
            for p in [0.0, 5.0, 120.0, 0.999 * pmax(soe), 1.5 * pmax(soe), 1e6] {
                let e = b.electrical_at(soe, p);
                let branch = match (e.limited, e.current > 0.0) {
                    (false, _) => 0,
                    (true, true) => 1,
                    (true, false) => 2,
                };
                branches[branch] += 1;
                let (ds, dc) = b.derivatives_from(&e);
                let exact = -3.0 * (e.power_delivered + e.current * e.current * b.r0) / e_crit;
                assert!(
                    (ds - exact).abs() <= 4.0 * f64::EPSILON * exact.abs(),
                    "SOE {soe}, P {p}: {ds} against {exact}"
                );
                assert_eq!(dc == 0.0, e.current == 0.0);
            }
        }
        assert!(
            branches.iter().all(|&n| n > 0),
            "branches covered: {branches:?}"
        );
    }

    #[test]
    fn brownout_and_depletion_never_nan() {
        let b = RintBattery::new(RintParams::default()).unwrap();
        let u = b.params().ocv(0.5);
        let pmax = u * u / (4.0 * b.r0);
        for &p in &[pmax * 1.0001, pmax * 10.0, 1e12, f64::MAX] {
            let e = b.electrical_at(0.5, p);
            assert!(e.limited);
            assert!((e.power_delivered - pmax).abs() < 1e-9 * pmax);
            assert!((e.current - u / (2.0 * b.r0)).abs() < 1e-9);
            assert!((e.voltage - u / 2.0).abs() < 1e-12);
            let (ds, dc, _) = b.derivatives_at(0.5, p);
            assert!(ds.is_finite() && dc.is_finite() && ds < 0.0);
        }
        // Just below the limit: not limited, still the eq. (8) root.
        assert!(!b.electrical_at(0.5, pmax * 0.9999).limited);
        // SOE 0: nothing delivered, no drain, no NaN.
        let e = b.electrical_at(0.0, 120.0);
        assert!(e.limited && e.current == 0.0 && e.voltage == 0.0 && e.power_delivered == 0.0);
        let (ds, dc, _) = b.derivatives_at(0.0, 120.0);
        assert_eq!((ds, dc), (0.0, 0.0));
        let mut b2 = RintBattery::new(RintParams {
            soe_init: 0.0,
            ..RintParams::default()
        })
        .unwrap();
        let s = b2.step(1e6, 1.0, 1e-3).unwrap();
        assert!(b2.soe == 0.0 && b2.soc == 0.0 && s.electrical.voltage == 0.0);
        assert!(s.any_limited && !s.depleted_now);
        // Non-finite power and bad steps are refused, state unchanged.
        let before = b2.clone();
        let e = b2.step(f64::NAN, 0.01, 1e-3).unwrap_err().to_string();
        assert_eq!(e, "input power must be finite, got NaN");
        assert!(b2.step(5.0, 0.0, 1e-3).is_err());
        assert!(b2.step(5.0, 1e5, 1e-3).is_err());
        assert_eq!(b2, before);
        // Depletion is reported by the step that reaches SOE 0.
        let mut b3 = RintBattery::new(RintParams {
            soe_init: 1e-4,
            ..RintParams::default()
        })
        .unwrap();
        let s = b3.step(200.0, 0.1, 1e-3).unwrap();
        assert!(s.depleted_now && b3.soe == 0.0);
    }

    #[test]
    fn energy_and_charge_bookkeeping_standalone() {
        // Integrate P + I^2 R0 and I with the trapezoidal rule alongside the RK4 steps.
        let mut b = RintBattery::new(quiet()).unwrap();
        let p = 120.0;
        let h = 0.01;
        let ptot = |b: &RintBattery| {
            let e = b.electrical(p);
            (e.power_delivered + e.current * e.current * b.r0, e.current)
        };
        let (mut energy, mut charge) = (0.0, 0.0);
        let mut prev = ptot(&b);
        for _ in 0..30_000 {
            b.step(p, h, 1e-3).unwrap();
            let now = ptot(&b);
            energy += 0.5 * h * (prev.0 + now.0);
            charge += 0.5 * h * (prev.1 + now.1);
            prev = now;
        }
        let drop = 1.0 - b.soe;
        let expected = drop * b.params().energy_j();
        assert!(drop > 0.4, "{drop}");
        assert!(
            (energy - expected).abs() < 1e-4 * expected,
            "{energy} vs {expected}"
        );
        let expected_q = (1.0 - b.soc) * 3600.0 * b.params().capacity_ah;
        assert!(
            (charge - expected_q).abs() < 1e-4 * expected_q,
            "{charge} vs {expected_q}"
        );
    }

    #[test]
    fn discharge_factor_scales_the_drain() {
        let mut a = RintBattery::new(quiet()).unwrap();
        let mut b = RintBattery::new(RintParams {
            discharge_factor: 1.7,
            ..quiet()
        })
        .unwrap();
        a.step(100.0, 1.0, 1e-3).unwrap();
        b.step(100.0, 1.0, 1e-3).unwrap();
        let ra = (1.0 - b.soe) / (1.0 - a.soe);
        assert!((ra - 1.7).abs() < 1e-4, "{ra}");
    }

    #[test]
    fn r0_never_below_init_and_reproducible() {
        let p = RintParams {
            r0_drift: 0.0,
            r0_sigma: 0.05, // huge noise, no drift: would go far below without the floor
            ..RintParams::default()
        };
        let mut a = RintBattery::new(p.clone()).unwrap();
        let mut b = RintBattery::new(p.clone()).unwrap();
        let mut above = 0;
        for _ in 0..5000 {
            a.step(50.0, 0.002, 1e-3).unwrap();
            b.step(50.0, 0.002, 1e-3).unwrap();
            assert!(a.r0 >= p.r0_init);
            assert_eq!(a.r0.to_bits(), b.r0.to_bits());
            if a.r0 > p.r0_init {
                above += 1;
            }
        }
        assert!(above > 1000, "the noise must actually act: {above}");
        // Different seed, different path.
        let mut c = RintBattery::new(RintParams { seed: 2, ..p }).unwrap();
        c.step(50.0, 0.002, 1e-3).unwrap();
        c.step(50.0, 0.002, 1e-3).unwrap();
        let mut d = RintBattery::new(RintParams {
            seed: 1,
            ..c.params().clone()
        })
        .unwrap();
        d.step(50.0, 0.002, 1e-3).unwrap();
        d.step(50.0, 0.002, 1e-3).unwrap();
        assert_ne!(c.r0, d.r0);
    }

    #[test]
    fn r0_drift_with_default_noise() {
        let mut b = RintBattery::new(RintParams::default()).unwrap();
        for _ in 0..600 {
            b.step(120.0, 1.0, 1e-3).unwrap();
        }
        // Drift 1e-5 * 600 = 6 mOhm, noise sd 2.4 mOhm (plus the floor's upward bias).
        let d = b.r0 - 0.04;
        assert!(d > 0.0 && d < 0.02, "{d}");
        b.recharge();
        assert_eq!((b.soe, b.soc, b.r0), (1.0, 1.0, 0.04));
    }

    #[test]
    fn step_size_independence_standalone() {
        let mut a = RintBattery::new(RintParams::default()).unwrap();
        let mut b = a.clone();
        for _ in 0..1000 {
            a.step(150.0, 0.001, 1e-3).unwrap();
        }
        for _ in 0..50 {
            b.step(150.0, 0.02, 1e-3).unwrap();
        }
        assert_eq!(a, b);
    }

    #[test]
    fn validation_names_parameters() {
        let bad = |f: &dyn Fn(&mut RintParams)| {
            let mut p = RintParams::default();
            f(&mut p);
            p.validate().unwrap_err().to_string()
        };
        assert_eq!(
            bad(&|p| p.capacity_ah = -1.0),
            "battery.capacity must be > 0, got -1"
        );
        assert!(bad(&|p| p.energy_wh = 0.0).starts_with("battery.energy"));
        assert!(bad(&|p| p.lambda_b = 1.0).starts_with("battery.lambda_b"));
        assert!(bad(&|p| p.gamma = f64::NAN).starts_with("battery.gamma"));
        assert!(bad(&|p| p.r0_init = 0.0).starts_with("battery.r0_init"));
        assert!(bad(&|p| p.r0_drift = -1.0).starts_with("battery.r0_drift"));
        assert!(bad(&|p| p.r0_sigma = -1.0).starts_with("battery.r0_sigma"));
        assert!(bad(&|p| p.soe_init = 1.1).starts_with("battery.soe_init"));
        assert!(bad(&|p| p.discharge_factor = 0.0).starts_with("battery.discharge_factor"));
        assert!(bad(&|p| p.v_l = 2.0).starts_with("battery.v_L"));
        assert!(bad(&|p| p.k_soe = -1.0).starts_with("battery.k_soe"));
    }
}
