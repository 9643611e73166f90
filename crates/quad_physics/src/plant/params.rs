//! QuadPlant parameters ([`PlantParams`]) with their documented defaults and validation.

use super::power::PowerParams;
use crate::battery::rint::RintParams;
use crate::battery::thevenin::TheveninParams;
use crate::battery::thrust_loss::DEFAULT_SOE_LOSS_TABLE;
use quad_core::math::{check_finite, check_non_negative, check_positive, check_range, ParamError};
use serde::{Deserialize, Serialize};

quad_core::code_table! {
    /// Where the loaded voltage comes from: the `battery_source` parameter.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
    pub enum BatterySource ("battery_source") {
        /// The plant's own Rint battery.
        Internal = 0 => "internal",
        /// Inputs `ext_battery.voltage` / `ext_battery.soe` from a battery FMU.
        External = 1 => "external",
    }
}

quad_core::code_table! {
    /// The equivalent circuit of the plant's internal battery: the `battery.model` parameter.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
    pub enum BatteryModelKind ("battery.model") {
        /// The paper's Rint battery, eqs. (2)-(8) (default).
        Rint = 0 => "rint",
        /// The Thevenin battery, R0 plus one RC branch, tabulated OCV(SOC)
        /// ([`crate::battery::thevenin`]).
        Thevenin = 1 => "thevenin",
    }
}

quad_core::code_table! {
    /// The battery-to-thrust law: the `thrust_model` parameter.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
    pub enum ThrustModelKind ("thrust_model") {
        /// Thrust loss from the SOE spline (Fig. 2a; the default).
        SoeSpline = 0 => "soe_spline",
        /// Thrust loss from the loaded voltage, eq. (9) corrected.
        Voltage = 1 => "voltage",
    }
}

/// All QuadPlant parameters (docs/interface.md), FMI names on each field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantParams {
    /// `mass`, kg. Default 0.8 (docs/interface.md).
    pub mass: f64,
    /// `g`, m/s^2. Default 9.81 (paper, section 2.1).
    pub g: f64,
    /// `init.pos.x/y/z`, m, NED; z <= 0 (not below the ground). Default (0, 0, 0): on the
    /// ground at the default pad.
    pub init_pos: [f64; 3],
    /// `thrust_max`, N. Default 16: about 2x the hover thrust m g = 7.85 N (thrust-to-weight
    /// 2, a conservative 5-inch 4S setup).
    pub thrust_max: f64,
    /// `rate_time_constant`, s, >= 0. Default 0: omega = omega_cmd exactly (the paper).
    pub rate_time_constant: f64,
    /// `step_max`, s: largest internal RK4 step. Default 1e-3 (docs/equations.md, "Integration").
    pub step_max: f64,
    /// `battery_source`. Default internal.
    pub battery_source: BatterySource,
    /// `thrust_model`. Default soe_spline.
    pub thrust_model: ThrustModelKind,
    /// `thrust.K_U`, >= 0, slope of the voltage law. Default 1.0: thrust proportional to the
    /// loaded voltage (Fig. 2b).
    pub thrust_k_u: f64,
    /// `thrust.u_full`, V, >= 0: U_L_full of the voltage law; 0 (default) computes it as the
    /// loaded voltage of a full internal battery (`battery.*` parameters) at the hover power
    /// at h = 0 (16.508 V at the defaults). Set it when an external battery is used.
    pub thrust_u_full: f64,
    /// `thrust.loss_table`: (SOE, loss) points of the SOE spline. Default
    /// [`DEFAULT_SOE_LOSS_TABLE`].
    pub loss_table: Vec<(f64, f64)>,
    /// `thrust.extra_loss`, in [0, 0.99] (tunable): a thrust loss on top of the battery's,
    /// `lambda = (1 - loss) (1 - extra_loss)`, for a damaged propeller or a test of a
    /// sudden effectiveness drop. Default 0.
    pub extra_loss: f64,
    /// `battery.model`. Default rint.
    pub battery_model: BatteryModelKind,
    /// `battery.*`: the internal Rint battery; with `battery.model = thevenin` only
    /// `battery.capacity`, `battery.soe_init` (the initial SOC) and
    /// `battery.discharge_factor` are used (all are checked either way).
    pub battery: RintParams,
    /// `battery.thevenin.*`: the Thevenin circuit (`battery.model = thevenin`).
    pub thevenin: TheveninParams,
    /// `rotor.*`, `power.*`: the power model.
    pub power: PowerParams,
    /// `pad.x`, m. Default 0.
    pub pad_x: f64,
    /// `pad.y`, m. Default 0.
    pub pad_y: f64,
    /// `pad.radius`, m, >= 0. Default 0.3 (about twice the mission manager's landing radius
    /// r_m = 0.15 of Table 1).
    pub pad_radius: f64,
    /// `charge_time`, s, >= 0. Default 10 (the paper's simulation).
    pub charge_time: f64,
    /// `max_touchdown_speed`, m/s, > 0. Default 1.5: a landing-gear limit for a small
    /// multirotor. The mission's landing descends at well under 1 m/s, but it disarms at
    /// h_a = 5 cm and a fall from there reaches 1 m/s, so the limit must be above that.
    pub max_touchdown_speed: f64,
}

impl Default for PlantParams {
    fn default() -> Self {
        PlantParams {
            mass: 0.8,
            g: 9.81,
            init_pos: [0.0, 0.0, 0.0],
            thrust_max: 16.0,
            rate_time_constant: 0.0,
            step_max: 1e-3,
            battery_source: BatterySource::Internal,
            thrust_model: ThrustModelKind::SoeSpline,
            thrust_k_u: 1.0,
            thrust_u_full: 0.0,
            loss_table: DEFAULT_SOE_LOSS_TABLE.to_vec(),
            extra_loss: 0.0,
            battery_model: BatteryModelKind::Rint,
            battery: RintParams::default(),
            thevenin: TheveninParams::default(),
            power: PowerParams::default(),
            pad_x: 0.0,
            pad_y: 0.0,
            pad_radius: 0.3,
            charge_time: 10.0,
            max_touchdown_speed: 1.5,
        }
    }
}

/// The check of `thrust.extra_loss` (in [0, 0.99]), the one [`PlantParams::validate`] and
/// every later change use.
pub fn check_extra_loss(extra: f64) -> Result<(), ParamError> {
    check_range("thrust.extra_loss", extra, 0.0, 0.99)
}

impl PlantParams {
    /// Check every parameter (the thrust-loss table and U_L_full are checked when the plant
    /// is built); errors name the parameter by its FMI name.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_positive("mass", self.mass)?;
        check_positive("g", self.g)?;
        check_extra_loss(self.extra_loss)?;
        check_finite("init.pos.x", self.init_pos[0])?;
        check_finite("init.pos.y", self.init_pos[1])?;
        check_finite("init.pos.z", self.init_pos[2])?;
        if self.init_pos[2] > 0.0 {
            return Err(ParamError::new(
                "init.pos.z",
                format!(
                    "must be <= 0 (NED, z down, ground at z = 0), got {}",
                    self.init_pos[2]
                ),
            ));
        }
        check_positive("thrust_max", self.thrust_max)?;
        check_non_negative("rate_time_constant", self.rate_time_constant)?;
        check_positive("step_max", self.step_max)?;
        check_non_negative("thrust.K_U", self.thrust_k_u)?;
        check_non_negative("thrust.u_full", self.thrust_u_full)?;
        self.battery.validate()?;
        if self.battery_model == BatteryModelKind::Thevenin {
            self.thevenin.validate()?;
            // RK4 is stable on dU_1/dt = -U_1 / (R1 C1) for hs / (R1 C1) < 2.78; a time
            // constant of at least one internal step keeps hs / (R1 C1) <= 1.
            let tau = self.thevenin.r1 * self.thevenin.c1;
            if tau < self.step_max {
                return Err(ParamError::new(
                    "battery.thevenin.C1",
                    format!(
                        "gives the RC branch a time constant R1 C1 = {tau} s, below \
                         step_max = {} s: the internal steps cannot resolve it",
                        self.step_max
                    ),
                ));
            }
        }
        self.power.validate()?;
        check_finite("pad.x", self.pad_x)?;
        check_finite("pad.y", self.pad_y)?;
        check_non_negative("pad.radius", self.pad_radius)?;
        check_non_negative("charge_time", self.charge_time)?;
        check_positive("max_touchdown_speed", self.max_touchdown_speed)?;
        Ok(())
    }

    /// Hover thrust m g, N.
    pub fn hover_thrust(&self) -> f64 {
        self.mass * self.g
    }

    /// Electrical hover power at h = 0 in still air, W (120.30 W at the defaults).
    pub fn hover_power(&self) -> f64 {
        super::power::power(
            &self.power,
            self.hover_thrust(),
            super::atmosphere::density(0.0),
            &nalgebra::Vector3::zeros(),
            &nalgebra::Vector3::new(0.0, 0.0, -1.0),
        )
        .total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_errors_name_parameters() {
        PlantParams::default().validate().unwrap();
        let bad = |f: &dyn Fn(&mut PlantParams)| {
            let mut p = PlantParams::default();
            f(&mut p);
            p.validate().unwrap_err().to_string()
        };
        assert_eq!(bad(&|p| p.mass = -1.0), "mass must be > 0, got -1");
        assert!(bad(&|p| p.init_pos[2] = 0.5).starts_with("init.pos.z must be <= 0"));
        assert!(bad(&|p| p.step_max = 0.0).starts_with("step_max"));
        assert!(bad(&|p| p.thrust_max = f64::NAN).starts_with("thrust_max"));
        assert!(bad(&|p| p.rate_time_constant = -0.1).starts_with("rate_time_constant"));
        assert!(bad(&|p| p.battery.capacity_ah = -1.0)
            .starts_with("battery.capacity must be > 0, got -1"));
        assert!(bad(&|p| p.power.rotor_count = 0).starts_with("rotor.count"));
        assert!(bad(&|p| p.power.efficiency = 1.5).starts_with("power.efficiency"));
        assert!(bad(&|p| p.power.figure_of_merit = 0.0).starts_with("power.figure_of_merit"));
        assert!(bad(&|p| p.pad_radius = -1.0).starts_with("pad.radius"));
        assert!(bad(&|p| p.max_touchdown_speed = 0.0).starts_with("max_touchdown_speed"));
        assert!(BatterySource::from_code(2)
            .unwrap_err()
            .to_string()
            .starts_with("battery_source"));
        assert_eq!(
            ThrustModelKind::from_code(1).unwrap(),
            ThrustModelKind::Voltage
        );
        assert_eq!(BatterySource::External.code(), 1);
    }

    #[test]
    fn default_hover_power_is_about_120_w() {
        let p = PlantParams::default();
        assert!((p.hover_thrust() - 7.848).abs() < 1e-12);
        assert!(
            (p.hover_power() - 120.29758).abs() < 1e-5,
            "{}",
            p.hover_power()
        );
        assert!(p.thrust_max > 2.0 * p.hover_thrust());
    }
}
