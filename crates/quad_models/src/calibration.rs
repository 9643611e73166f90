//! The endurance test of the paper's section 4, natively: the controller holds the vehicle
//! in hover at `z_traj` over the pad (PMRAC, mission manager off) until the thrust-loss
//! estimate saturates, the vehicle can no longer hold altitude or the battery is empty;
//! the record of `thrust_loss_est(t)` is then fitted by
//! [`quad_mission::threshold::calibrate`] into dT_fun and T_batt of eq. (44).
//!
//! `fmu_build` runs it against the default plant and ships the result as the controller's
//! `calibration.json`; `fmu_build calibrate` runs it for other plant parameters, and
//! `fmu_build calibrate --record FILE` fits a record made elsewhere (for example by the
//! Python runner against any plant FMU).

use crate::cosim::{Master, ModelUnit, Value};
use crate::fmu::quad_controller::QuadController;
use crate::fmu::quad_plant::QuadPlant;
use fmi2_export::model::Environment;
use quad_mission::threshold::{calibrate, Calibration};

/// The record of one endurance flight.
#[derive(Debug, Clone, PartialEq)]
pub struct EnduranceRecord {
    /// Time since the start with a full battery, s.
    pub times: Vec<f64>,
    /// The controller's normalized estimate `thrust_loss_est`.
    pub losses: Vec<f64>,
    /// The plant's true `thrust_loss`, for comparison.
    pub true_losses: Vec<f64>,
    /// Why the flight ended.
    pub end: String,
}

/// Settings of the endurance flight.
#[derive(Debug, Clone)]
pub struct EnduranceSetup {
    /// Communication step, s.
    pub h: f64,
    /// Longest flight, s.
    pub t_max: f64,
    /// Sampling interval of the record, s.
    pub sample: f64,
    /// Parameters of the plant (name, value), on top of its defaults.
    pub plant: Vec<(String, Value)>,
    /// Parameters of the controller, on top of its defaults and of the hover setup.
    pub controller: Vec<(String, Value)>,
}

impl Default for EnduranceSetup {
    fn default() -> Self {
        EnduranceSetup {
            h: 0.002,
            t_max: 3600.0,
            sample: 0.1,
            plant: Vec::new(),
            controller: Vec::new(),
        }
    }
}

/// Flies the endurance test and returns its record.
pub fn endurance_flight(setup: &EnduranceSetup) -> Result<EnduranceRecord, String> {
    let env = Environment::default();
    let mut m = Master::new();
    m.add(Box::new(ModelUnit::<QuadController>::new(
        "controller",
        &env,
    )));
    m.add(Box::new(ModelUnit::<QuadPlant>::new("plant", &env)));
    m.set("controller", "trajectory", 3)?;
    m.set("controller", "mission_enabled", false)?;
    m.set("controller", "controller", 4)?;
    for (k, v) in &setup.plant {
        m.set("plant", k, v.clone())?;
    }
    for (k, v) in &setup.controller {
        m.set("controller", k, v.clone())?;
    }
    m.connect_equal_names()?;
    m.initialize(0.0)?;
    let z_traj = m.real("controller", "z_traj")?;
    let theta_max = m.real("controller", "theta_max")?;
    let mass = m.real("controller", "mass")?;
    let g = m.real("controller", "g")?;
    let est_max = theta_max / (mass * g + theta_max);
    let every = (setup.sample / setup.h).round().max(1.0) as u64;
    let mut rec = EnduranceRecord {
        times: Vec::new(),
        losses: Vec::new(),
        true_losses: Vec::new(),
        end: format!("reached t_max = {} s", setup.t_max),
    };
    let mut airborne = false;
    let mut k: u64 = 0;
    while m.time < setup.t_max {
        m.step(setup.h)?;
        k += 1;
        let z = m.real("plant", "pos.z")?;
        if !airborne && (z - z_traj).abs() < 0.1 {
            airborne = true;
        }
        if k.is_multiple_of(every) {
            rec.times.push(m.time);
            rec.losses.push(m.real("controller", "thrust_loss_est")?);
            rec.true_losses.push(m.real("plant", "thrust_loss")?);
        }
        let est = m.real("controller", "thrust_loss_est")?;
        if est >= 0.999 * est_max {
            rec.end = format!("the estimate saturated at t = {:.1} s", m.time);
            break;
        }
        if airborne && z - z_traj > 0.5 {
            rec.end = format!(
                "the vehicle could no longer hold altitude at t = {:.1} s",
                m.time
            );
            break;
        }
        if m.real("plant", "battery.soe")? <= 0.0 {
            rec.end = format!("the battery was empty at t = {:.1} s", m.time);
            break;
        }
        m.take_log();
    }
    Ok(rec)
}

/// The endurance test and its fit.
pub fn calibrate_by_flight(
    setup: &EnduranceSetup,
) -> Result<(Calibration, EnduranceRecord), String> {
    let rec = endurance_flight(setup)?;
    let cal = calibrate(&rec.times, &rec.losses)
        .map_err(|e| format!("fitting the endurance record ({}): {e}", rec.end))?;
    Ok((cal, rec))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_endurance_flight_calibrates_t_batt_where_the_true_loss_is_thirty_percent() {
        let (cal, rec) = calibrate_by_flight(&EnduranceSetup::default()).unwrap();
        // The estimate follows the truth in hover (steady hover: theta_hat / T_c
        // equals 1 - lambda), so the time the fitted estimate reaches 0.30 is where the
        // true loss does.
        let i = rec
            .true_losses
            .iter()
            .position(|l| *l >= 0.30)
            .expect("loss reaches 0.3");
        let t_true = rec.times[i];
        assert!(
            (cal.t_batt - t_true).abs() < 5.0,
            "T_batt {} vs true {}",
            cal.t_batt,
            t_true
        );
        // dT_fun is monotone and passes near the record in its central part.
        let mut last = f64::NEG_INFINITY;
        for (t, l) in rec.times.iter().zip(&rec.losses) {
            let f = cal.curve.eval(*t);
            assert!(f >= last - 1e-12, "dT_fun decreases at t = {t}");
            last = f;
            if *l > 0.1 && *l < 0.3 {
                assert!((f - l).abs() < 0.01, "fit {f} vs record {l} at t = {t}");
            }
        }
    }
}
