//! Mission parameters with the paper's Table 1 defaults, and their validation.

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::automaton::{Hysteresis, Mode};
use super::error::MissionError;
pub use super::policy::ReturnPolicy;

/// Speed limit and gains of the setpoint law (40)-(41) for one mode (Remark 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ModeGains {
    /// v_M, m/s (> 0).
    pub v_m: f64,
    /// diag(K_eps), 1/s (> 0 each).
    pub k_eps: Vector3<f64>,
}

impl ModeGains {
    /// Same gain on the three axes.
    pub fn uniform(v_m: f64, k_eps: f64) -> Self {
        ModeGains {
            v_m,
            k_eps: Vector3::repeat(k_eps),
        }
    }
}

/// [`ModeGains`] for each mode. All default to Table 1 (v_M = 0.8 m/s, K_eps = 0.5 I).
/// Typical overrides: a slower landing (`landing.v_m = 0.3`) for a gentler touchdown, or a
/// stiffer tracking gain. The disarm mode's gains only shape the (unused) setpoint while
/// the motors are off.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModeGainTable {
    /// q = -1.
    pub take_off: ModeGains,
    /// q = 0.
    pub approach: ModeGains,
    /// q = 1.
    pub tracking: ModeGains,
    /// q = 2.
    pub landing_approach: ModeGains,
    /// q = 3.
    pub landing: ModeGains,
    /// q = 4.
    pub disarm: ModeGains,
}

impl ModeGainTable {
    /// The same gains for every mode.
    pub fn uniform(g: ModeGains) -> Self {
        ModeGainTable {
            take_off: g,
            approach: g,
            tracking: g,
            landing_approach: g,
            landing: g,
            disarm: g,
        }
    }

    /// Gains of mode `q`.
    pub fn get(&self, q: Mode) -> ModeGains {
        match q {
            Mode::TakeOff => self.take_off,
            Mode::Approach => self.approach,
            Mode::Tracking => self.tracking,
            Mode::LandingApproach => self.landing_approach,
            Mode::Landing => self.landing,
            Mode::Disarm => self.disarm,
        }
    }

    fn iter(&self) -> [(&'static str, ModeGains); 6] {
        [
            ("take_off", self.take_off),
            ("approach", self.approach),
            ("tracking", self.tracking),
            ("landing_approach", self.landing_approach),
            ("landing", self.landing),
            ("disarm", self.disarm),
        ]
    }
}

impl Default for ModeGainTable {
    fn default() -> Self {
        Self::uniform(ModeGains::uniform(0.8, 0.5))
    }
}

/// Parameters of the mission manager. Defaults: Table 1 of the paper where it gives a value;
/// the others are documented on each field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionParams {
    /// dT_M^Max, eq. (44) (Table 1: 0.20).
    pub dt_m_max: f64,
    /// delta_M: hysteresis below dT_M for resuming / taking off (Table 1: 0.05).
    pub delta_m: f64,
    /// dT_crit: emergency landing in place (Table 1: 0.35).
    pub dt_crit: f64,
    /// delta_crit: hysteresis below dT_crit to cancel an emergency in flight (Table 1: 0.03).
    pub delta_crit: f64,
    /// v_traj, trajectory speed, m/s (Table 1: 0.5).
    pub v_traj: f64,
    /// z_traj, NED height of the trajectory and of take-off, m (Table 1: -1.5).
    pub z_traj: f64,
    /// r_m: enter landing within this planar distance of the pad, m (Table 1: 0.15).
    pub pad_entry_radius: f64,
    /// r_t: leave landing beyond this planar distance of the pad, m (Table 1: 0.25).
    pub pad_exit_radius: f64,
    /// h_a: disarm below this altitude, m (Table 1: 0.05).
    pub h_a: f64,
    /// R_m: enter tracking within this distance of p_r(t_gen), m (Table 1: 0.07).
    pub tracking_entry_radius: f64,
    /// R_t: leave tracking beyond this distance of p_r(t_gen), m (Table 1: 0.13).
    pub tracking_exit_radius: f64,
    /// Resume radius of Guards (2,1)/(2,0): resuming from the landing macro-mode goes to
    /// tracking within this distance of p_r(t_gen), to the approach beyond. Default
    /// (R_m + R_t)/2 = 0.10 m, the "intermediate value" the text describes; the printed
    /// formula (R_t - R_m)/2 (= 0.03 m, not between R_m and R_t) is taken as a copy error.
    pub resume_radius: f64,
    /// eps_z: take-off complete within this vertical distance of z_traj, m (Table 1: 0.1).
    pub eps_z: f64,
    /// Per-mode v_M and K_eps (Table 1: 0.8 m/s, 0.5).
    pub gains: ModeGainTable,
    /// Pad position x (north), m.
    pub pad_x: f64,
    /// Pad position y (east), m.
    pub pad_y: f64,
    /// K of eq. (44), the safety scale factor (default 0.9; the paper gives no value).
    pub k_safety: f64,
    /// T_land of eq. (44), s: descent from z_traj to the ground. Default 10 s (1.5 m with
    /// the tanh law at K = 0.5, v_M = 0.8 takes about 8 s to reach h_a).
    pub t_land: f64,
    /// false: take off and track forever, no battery decisions, no `t_gen_end`.
    pub mission_enabled: bool,
    /// End the mission when t_gen reaches this value (return, land, complete); 0: never.
    pub t_gen_end: f64,
    /// Return rule.
    pub return_policy: ReturnPolicy,
    /// Voltage policy: return below this filtered loaded voltage, V (default 14.0 V:
    /// 3.5 V per cell of a 4S pack under load).
    pub voltage_return: f64,
    /// Voltage policy: land in place below this filtered loaded voltage, V (default
    /// 13.2 V: 3.3 V per cell).
    pub voltage_critical: f64,
    /// Voltage policy: time constant of the first-order filter on the voltage, s (default
    /// 1 s; 0 disables the filter). Load steps in manoeuvres sag the voltage briefly.
    pub voltage_filter_tau: f64,
    /// Disarmed on the pad for longer than this without `charge_complete` ends the mission
    /// (status emergency), s; 0 (default) waits forever.
    pub charge_timeout: f64,
    /// The loss above which full thrust no longer carries the vehicle, `1 - m g /
    /// thrust_max` ([`super::reserve`]); `None`: the vehicle is not known, no reserve check.
    pub loss_limit: Option<f64>,
}

impl Default for MissionParams {
    fn default() -> Self {
        MissionParams {
            dt_m_max: 0.20,
            delta_m: 0.05,
            dt_crit: 0.35,
            delta_crit: 0.03,
            v_traj: 0.5,
            z_traj: -1.5,
            pad_entry_radius: 0.15,
            pad_exit_radius: 0.25,
            h_a: 0.05,
            tracking_entry_radius: 0.07,
            tracking_exit_radius: 0.13,
            resume_radius: 0.10,
            eps_z: 0.1,
            gains: ModeGainTable::default(),
            pad_x: 0.0,
            pad_y: 0.0,
            k_safety: 0.9,
            t_land: 10.0,
            mission_enabled: true,
            t_gen_end: 0.0,
            return_policy: ReturnPolicy::ThrustLoss,
            voltage_return: 14.0,
            voltage_critical: 13.2,
            voltage_filter_tau: 1.0,
            charge_timeout: 0.0,
            loss_limit: None,
        }
    }
}

fn finite(name: &str, v: f64) -> Result<f64, MissionError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(MissionError::param(
            name,
            format!("must be finite, got {v}"),
        ))
    }
}

fn positive(name: &str, v: f64) -> Result<f64, MissionError> {
    if finite(name, v)? > 0.0 {
        Ok(v)
    } else {
        Err(MissionError::param(name, format!("must be > 0, got {v}")))
    }
}

fn non_negative(name: &str, v: f64) -> Result<f64, MissionError> {
    if finite(name, v)? >= 0.0 {
        Ok(v)
    } else {
        Err(MissionError::param(name, format!("must be >= 0, got {v}")))
    }
}

impl MissionParams {
    /// Check ranges and the orderings the hysteresis needs. The error names the parameter.
    pub fn validate(&self) -> Result<(), MissionError> {
        let p = self;
        positive("dT_M_max", p.dt_m_max)?;
        positive("delta_M", p.delta_m)?;
        positive("dT_crit", p.dt_crit)?;
        positive("delta_crit", p.delta_crit)?;
        if p.dt_m_max >= 1.0 || p.dt_crit >= 1.0 {
            return Err(MissionError::param(
                if p.dt_m_max >= 1.0 {
                    "dT_M_max"
                } else {
                    "dT_crit"
                },
                "thrust-loss thresholds are normalized and must be < 1",
            ));
        }
        if p.dt_m_max >= p.dt_crit {
            return Err(MissionError::param(
                "dT_M_max",
                format!("must be < dT_crit ({} >= {})", p.dt_m_max, p.dt_crit),
            ));
        }
        if p.delta_m >= p.dt_m_max {
            return Err(MissionError::param(
                "delta_M",
                format!("must be < dT_M_max ({} >= {})", p.delta_m, p.dt_m_max),
            ));
        }
        if p.dt_crit - p.delta_crit <= p.dt_m_max {
            return Err(MissionError::param(
                "delta_crit",
                format!(
                    "dT_crit - delta_crit = {} must stay above dT_M_max = {}",
                    p.dt_crit - p.delta_crit,
                    p.dt_m_max
                ),
            ));
        }
        positive("v_traj", p.v_traj)?;
        if finite("z_traj", p.z_traj)? >= 0.0 {
            return Err(MissionError::param(
                "z_traj",
                format!("must be < 0 (NED, above the ground), got {}", p.z_traj),
            ));
        }
        positive("r_m", p.pad_entry_radius)?;
        positive("r_t", p.pad_exit_radius)?;
        if p.pad_entry_radius >= p.pad_exit_radius {
            return Err(MissionError::param(
                "r_m",
                format!(
                    "r_m must be < r_t for hysteresis ({} >= {})",
                    p.pad_entry_radius, p.pad_exit_radius
                ),
            ));
        }
        positive("h_a", p.h_a)?;
        positive("eps_z", p.eps_z)?;
        if p.h_a >= -p.z_traj - p.eps_z {
            return Err(MissionError::param(
                "h_a",
                format!(
                    "must be below the take-off band: h_a = {} >= -z_traj - eps_z = {}",
                    p.h_a,
                    -p.z_traj - p.eps_z
                ),
            ));
        }
        positive("R_m", p.tracking_entry_radius)?;
        positive("R_t", p.tracking_exit_radius)?;
        if p.tracking_entry_radius >= p.tracking_exit_radius {
            return Err(MissionError::param(
                "R_m",
                format!(
                    "R_m must be < R_t for hysteresis ({} >= {})",
                    p.tracking_entry_radius, p.tracking_exit_radius
                ),
            ));
        }
        positive("resume_radius", p.resume_radius)?;
        if p.resume_radius >= p.tracking_exit_radius {
            return Err(MissionError::param(
                "resume_radius",
                format!(
                    "must be < R_t ({} >= {}), or tracking is left right after resuming",
                    p.resume_radius, p.tracking_exit_radius
                ),
            ));
        }
        for (mode, g) in p.gains.iter() {
            positive(&format!("{mode}.v_M"), g.v_m)?;
            for (axis, k) in ["x", "y", "z"].iter().zip(g.k_eps.iter()) {
                positive(&format!("{mode}.K_eps.{axis}"), *k)?;
            }
        }
        finite("pad.x", p.pad_x)?;
        finite("pad.y", p.pad_y)?;
        positive("K_safety", p.k_safety)?;
        non_negative("T_land", p.t_land)?;
        non_negative("t_gen_end", p.t_gen_end)?;
        if p.return_policy == ReturnPolicy::Voltage {
            positive("voltage_return", p.voltage_return)?;
            positive("voltage_critical", p.voltage_critical)?;
            if p.voltage_critical >= p.voltage_return {
                return Err(MissionError::param(
                    "voltage_critical",
                    format!(
                        "must be < voltage_return ({} >= {})",
                        p.voltage_critical, p.voltage_return
                    ),
                ));
            }
        }
        non_negative("voltage_filter_tau", p.voltage_filter_tau)?;
        non_negative("charge_timeout", p.charge_timeout)?;
        Ok(())
    }

    /// The pad position in the plane.
    pub fn pad(&self) -> Vector2<f64> {
        Vector2::new(self.pad_x, self.pad_y)
    }

    /// Psi_perp: planar vector from the pad to the vehicle at `p`.
    pub fn psi_perp(&self, p: &Vector3<f64>) -> Vector2<f64> {
        Vector2::new(p.x - self.pad_x, p.y - self.pad_y)
    }

    /// The tracking band of Guards (0,1) and (1,0): entered within R_m, left beyond R_t.
    pub fn tracking_band(&self) -> Hysteresis {
        Hysteresis {
            enter: self.tracking_entry_radius,
            leave: self.tracking_exit_radius,
        }
    }

    /// The pad band of Guards (2,3) and (3,2): entered within r_m, left beyond r_t.
    pub fn pad_band(&self) -> Hysteresis {
        Hysteresis {
            enter: self.pad_entry_radius,
            leave: self.pad_exit_radius,
        }
    }

    /// The v_M of eq. (44): the landing approach's speed limit (the flight back to the pad).
    pub fn return_speed(&self) -> f64 {
        self.gains.landing_approach.v_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table1_defaults_validate() {
        let p = MissionParams::default();
        p.validate().unwrap();
        assert_eq!(p.dt_m_max, 0.20);
        assert_eq!(p.delta_m, 0.05);
        assert_eq!(p.dt_crit, 0.35);
        assert_eq!(p.delta_crit, 0.03);
        assert_eq!(p.gains.tracking, ModeGains::uniform(0.8, 0.5));
        assert_eq!((p.v_traj, p.z_traj), (0.5, -1.5));
        assert_eq!(
            (p.pad_entry_radius, p.pad_exit_radius, p.h_a),
            (0.15, 0.25, 0.05)
        );
        assert_eq!(
            (p.tracking_entry_radius, p.tracking_exit_radius, p.eps_z),
            (0.07, 0.13, 0.1)
        );
    }

    #[test]
    fn validation_names_the_parameter() {
        type Edit = Box<dyn Fn(&mut MissionParams)>;
        let cases: Vec<(Edit, &str)> = vec![
            (Box::new(|p| p.pad_entry_radius = 0.3), "r_m"),
            (Box::new(|p| p.tracking_entry_radius = 0.2), "R_m"),
            (Box::new(|p| p.dt_m_max = 0.4), "dT_M_max"),
            (Box::new(|p| p.delta_crit = 0.2), "delta_crit"),
            (Box::new(|p| p.delta_m = 0.0), "delta_M"),
            (Box::new(|p| p.z_traj = 1.0), "z_traj"),
            (Box::new(|p| p.v_traj = f64::NAN), "v_traj"),
            (Box::new(|p| p.gains.landing.v_m = 0.0), "landing.v_M"),
            (
                Box::new(|p| p.gains.tracking.k_eps.y = -1.0),
                "tracking.K_eps.y",
            ),
            (Box::new(|p| p.resume_radius = 0.2), "resume_radius"),
            (Box::new(|p| p.h_a = 1.45), "h_a"),
            (Box::new(|p| p.t_gen_end = -1.0), "t_gen_end"),
            (
                Box::new(|p| {
                    p.return_policy = ReturnPolicy::Voltage;
                    p.voltage_critical = 15.0;
                }),
                "voltage_critical",
            ),
        ];
        for (f, name) in cases {
            let mut p = MissionParams::default();
            f(&mut p);
            let e = p.validate().unwrap_err();
            match &e {
                MissionError::Param(p) => assert_eq!(p.name, name, "{e}"),
                other => panic!("{other} is not a parameter error naming {name}"),
            }
            assert!(e.to_string().starts_with(name), "{e} should name {name}");
        }
    }
}
