//! [`MissionManager`]: trajectory, return threshold (44), automaton and setpoint generator
//! (40)-(42) wired together for one control step. This is the piece the controller FMU
//! drives once per `doStep`.
//!
//! Per step: sample the reference at the automaton's t_gen, compute dT_M from the distance
//! to the pad (eq. 44; `dT_M_max` when no calibration is given), run the automaton, then the
//! setpoint generator with the mode's error and gains. p_d is set to the measured position
//! at the first step and while the motors are off (q = 4, setpoint at rest there), and is
//! continuous across every other mode change.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

pub use super::automaton::MissionInputs;
use super::automaton::{Automaton, AutomatonInput, AutomatonOutput, Mode};
use super::error::MissionError;
use super::params::MissionParams;
use super::setpoint::{Setpoint, SetpointGenerator};
use super::threshold::{Calibration, ReturnThreshold};
use super::trajectory::{RefPoint, Trajectory};

type V3 = Vector3<f64>;

/// Everything one step produces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionOutputs {
    /// p_d, v_d, a_d for the position controller.
    pub setpoint: Setpoint,
    /// p_r, v_r, a_r at this step's t_gen.
    pub reference: RefPoint,
    /// dT_M of eq. (44) used this step.
    pub dt_m: f64,
    /// |p - p_r(t_gen)|.
    pub tracking_error: f64,
    /// The automaton's outputs (mode, j, t_gen, armed, status, transitions, ...).
    pub automaton: AutomatonOutput,
}

/// The mission manager.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionManager {
    params: MissionParams,
    trajectory: Trajectory,
    threshold: Option<ReturnThreshold>,
    automaton: Automaton,
    setpoint: SetpointGenerator,
}

impl MissionManager {
    /// Validate the parameters and build the manager. Without a calibration dT_M is the
    /// constant `dT_M_max`.
    pub fn new(
        params: MissionParams,
        trajectory: Trajectory,
        calibration: Option<&Calibration>,
    ) -> Result<Self, MissionError> {
        params.validate()?;
        let threshold = calibration
            .map(|c| ReturnThreshold::new(c, params.t_land, params.k_safety, params.dt_m_max));
        let mut automaton = Automaton::new(params.clone(), trajectory.duration());
        if let Some(c) = calibration {
            automaton = automaton.with_loss_curve(c.curve.clone());
        }
        Ok(MissionManager {
            params,
            trajectory,
            threshold,
            automaton,
            setpoint: SetpointGenerator::new(),
        })
    }

    /// The automaton (mode, t_gen, status, ...).
    pub fn automaton(&self) -> &Automaton {
        &self.automaton
    }

    /// The trajectory.
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    /// The parameters.
    pub fn params(&self) -> &MissionParams {
        &self.params
    }

    /// The return threshold, when calibrated.
    pub fn threshold(&self) -> Option<&ReturnThreshold> {
        self.threshold.as_ref()
    }

    /// dT_M at position `p` (eq. 44).
    pub fn dt_m_at(&self, p: &V3) -> f64 {
        let pad_distance = self.params.psi_perp(p).norm();
        match &self.threshold {
            Some(threshold) => threshold.dt_m(pad_distance, self.params.return_speed()),
            None => self.params.dt_m_max,
        }
    }

    /// One control step of length `h`.
    pub fn step(&mut self, inp: &MissionInputs, h: f64) -> MissionOutputs {
        let reference = self.trajectory.sample(self.automaton.t_gen());
        let dt_m = self.dt_m_at(&inp.p);
        // Airborne, below the altitude setpoint by more than eps_z with the command at its
        // limit (on the ground the vehicle is still spinning up, not sinking).
        let thrust_exhausted = inp.thrust_saturated
            && !inp.on_ground
            && self.setpoint.is_initialized()
            && inp.p.z - self.setpoint.p_d().z > self.params.eps_z;
        let out = self.automaton.update(
            &AutomatonInput {
                measured: *inp,
                dt_m,
                reference,
                thrust_exhausted,
            },
            h,
        );
        let setpoint = if out.mode == Mode::Disarm {
            self.setpoint.reset(inp.p);
            Setpoint {
                p: inp.p,
                v: V3::zeros(),
                a: V3::zeros(),
            }
        } else {
            if !self.setpoint.is_initialized() {
                self.setpoint.reset(inp.p);
            }
            let gains = out.gains;
            let target = &out.target;
            self.setpoint.update(
                &target.eps,
                &target.eps_dot,
                &target.v_r,
                &target.a_r,
                gains.v_m,
                &gains.k_eps,
                h,
            )
        };
        MissionOutputs {
            setpoint,
            reference,
            dt_m,
            tracking_error: (inp.p - reference.p).norm(),
            automaton: out,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(p: V3, saturated: bool) -> MissionInputs {
        MissionInputs {
            p,
            v: V3::zeros(),
            thrust_loss_est: 0.1,
            on_ground: false,
            charge_complete: false,
            voltage: 15.0,
            thrust_saturated: saturated,
        }
    }

    /// Take-off from 1 m up, then one step with the given sink below the setpoint.
    fn after_sink(sink: f64, saturated: bool) -> MissionOutputs {
        let params = MissionParams::default();
        let traj = Trajectory::hover(0.0, 0.0, params.z_traj).unwrap();
        let mut manager = MissionManager::new(params, traj, None).unwrap();
        let p = V3::new(0.0, 0.0, -1.0);
        let first = manager.step(&inputs(p, false), 0.002);
        assert_eq!(first.automaton.mode, Mode::TakeOff);
        let sp = manager.setpoint.p_d();
        manager.step(&inputs(sp + V3::new(0.0, 0.0, sink), saturated), 0.002)
    }

    #[test]
    fn a_saturated_command_on_the_ground_is_a_take_off() {
        let params = MissionParams::default();
        let traj = Trajectory::hover(0.0, 0.0, params.z_traj).unwrap();
        let mut manager = MissionManager::new(params, traj, None).unwrap();
        let mut inp = inputs(V3::zeros(), true);
        inp.on_ground = true;
        for _ in 0..1000 {
            let out = manager.step(&inp, 0.002);
            assert_eq!(out.automaton.mode, Mode::TakeOff);
            assert!(!out.automaton.emergency);
        }
    }

    #[test]
    fn a_saturated_command_below_the_setpoint_is_exhausted_thrust() {
        let eps_z = MissionParams::default().eps_z;
        let out = after_sink(eps_z + 0.01, true);
        assert!(
            out.automaton.emergency,
            "sinking with the command at its limit"
        );
        assert_eq!(out.automaton.mode, Mode::Landing);
        // Within eps_z, or not saturated, or above the setpoint: nothing happens.
        for (sink, sat) in [(eps_z - 0.01, true), (eps_z + 0.2, false), (-0.3, true)] {
            let out = after_sink(sink, sat);
            assert!(!out.automaton.emergency, "sink {sink}, saturated {sat}");
            assert_eq!(out.automaton.mode, Mode::TakeOff);
        }
    }
}
