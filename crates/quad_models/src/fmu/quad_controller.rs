//! `QuadController.fmu`: once per communication step, the mission manager (section 5:
//! automaton, generalized time, setpoint generator), the position controller (section 3:
//! PD, PID, MRAC, CMRAC or PMRAC) and the attitude loop that turns the desired thrust vector
//! into body-rate commands.
//!
//! The control update uses the inputs at the start of the step and its outputs hold over
//! the step (sample and hold), so no output depends directly on an input set after the
//! step: the description's `dependencies=""` is the truth, and Jacobi masters work.
//!
//! Before the first real measurement (an all-zero attitude quaternion, which fmpy's SSP
//! master hands over at t = 0) the controller commands motors off and logs it once.

use super::quad_plant::resource_path;
use super::{initialized, model_error};
use fmi2_export::model::{Environment, Log, Model, ModelError, VariableAccess};
use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector6};
use quad_control::attitude::{desired_attitude, desired_rate_feedforward, AttitudeController};
use quad_control::position::{AdaptiveParams, PositionController, PositionGains};
use quad_control::ControllerKind;
use quad_mission::manager::{MissionInputs, MissionManager};
use quad_mission::params::{MissionParams, ModeGainTable, ModeGains, ReturnPolicy};
use quad_mission::threshold::Calibration;
use quad_mission::trajectory::{Trajectory, TrajectoryKind};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The calibration shipped in the FMU's resources (written by `fmu_build`).
pub const CALIBRATION_RESOURCE: &str = "calibration.json";

/// The variables of `modelDescription/QuadController.xml`, one field each (QuadController).
///
/// Field names are the structured names with dots as underscores; the value
/// references and start values live only in the XML (see `build.rs`).
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerVars {
    // inputs
    pub pos_x: f64,
    pub pos_y: f64,
    pub pos_z: f64,
    pub vel_x: f64,
    pub vel_y: f64,
    pub vel_z: f64,
    pub att_w: f64,
    pub att_x: f64,
    pub att_y: f64,
    pub att_z: f64,
    pub battery_voltage: f64,
    pub on_ground: bool,
    pub charge_complete: bool,
    // outputs
    pub thrust_cmd: f64,
    pub omega_cmd_x: f64,
    pub omega_cmd_y: f64,
    pub omega_cmd_z: f64,
    pub armed: bool,
    pub att_sp_w: f64,
    pub att_sp_x: f64,
    pub att_sp_y: f64,
    pub att_sp_z: f64,
    pub mode: i32,
    pub emergency: bool,
    pub t_gen: f64,
    pub theta_hat: f64,
    pub thrust_loss_est: f64,
    pub dT_M: f64,
    pub sp_pos_x: f64,
    pub sp_pos_y: f64,
    pub sp_pos_z: f64,
    pub sp_vel_x: f64,
    pub sp_vel_y: f64,
    pub sp_vel_z: f64,
    pub sp_acc_x: f64,
    pub sp_acc_y: f64,
    pub sp_acc_z: f64,
    pub ref_pos_x: f64,
    pub ref_pos_y: f64,
    pub ref_pos_z: f64,
    pub tracking_error: f64,
    pub mission_status: i32,
    pub return_count: i32,
    // parameters
    pub mass: f64,
    pub g: f64,
    pub controller: i32,
    pub kp_xy: f64,
    pub kp_z: f64,
    pub kv_xy: f64,
    pub kv_z: f64,
    pub ki_xy: f64,
    pub ki_z: f64,
    pub gamma_theta: f64,
    pub theta_min: f64,
    pub theta_max: f64,
    pub theta_init: f64,
    pub cmrac_l: f64,
    pub pmrac_k_pr: f64,
    pub att_k: f64,
    pub omega_max: f64,
    pub yaw_sp: f64,
    pub dT_M_max: f64,
    pub delta_M: f64,
    pub dT_crit: f64,
    pub delta_crit: f64,
    pub K_eps: f64,
    pub v_traj: f64,
    pub v_M: f64,
    pub z_traj: f64,
    pub r_m: f64,
    pub r_t: f64,
    pub h_a: f64,
    pub R_m: f64,
    pub R_t: f64,
    pub eps_z: f64,
    pub K_safety: f64,
    pub T_batt: f64,
    pub T_land: f64,
    pub calibration_file: String,
    pub landing_v_M: f64,
    pub landing_K_eps: f64,
    pub takeoff_v_M: f64,
    pub takeoff_K_eps: f64,
    pub pad_x: f64,
    pub pad_y: f64,
    pub trajectory: i32,
    pub circle_center_x: f64,
    pub circle_center_y: f64,
    pub circle_radius: f64,
    pub lawn_x0: f64,
    pub lawn_y0: f64,
    pub lawn_x1: f64,
    pub lawn_y1: f64,
    pub lawn_spacing: f64,
    pub mission_file: String,
    pub mission_enabled: bool,
    pub t_gen_end: f64,
    pub return_policy: i32,
    pub voltage_return: f64,
    pub voltage_critical: f64,
    pub att_k_yaw: f64,
    pub ki_limit: f64,
    pub adapt_max_axis_error: f64,
    pub resume_radius: f64,
    pub voltage_filter_tau: f64,
    pub charge_timeout: f64,
    pub thrust_max: f64,
    pub adapt_tau: f64,
}

include!(concat!(env!("OUT_DIR"), "/QuadController_variables.rs"));

/// What initialization builds from the parameters: the mission manager, the position and
/// attitude controllers it drives, and the bookkeeping of the previous step.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct ControlStack {
    mission: MissionManager,
    position: PositionController,
    attitude: AttitudeController,
    /// Desired attitude of the previous step, for the rate feed-forward.
    q_d_prev: Option<UnitQuaternion<f64>>,
    was_armed: bool,
    /// The last thrust command was limited by `thrust_max`.
    saturated: bool,
    /// The measured inputs of the previous step, and for how long (s) they have not
    /// changed while armed and commanding thrust: a controller run with no plant sees
    /// constant inputs, and is told so once ([`NO_PLANT_AFTER`]).
    last_inputs: [f64; 11],
    unchanged_for: f64,
    unchanged_steps: u32,
    no_plant_warned: bool,
}

/// Armed and commanding thrust for this long (s), over at least [`NO_PLANT_STEPS`]
/// communication steps, with every measured input unchanged (position, velocity,
/// attitude, battery voltage, bit for bit): the controller warns, once, that no plant
/// seems to be connected. A plant's voltage alone changes at every step while thrust is
/// drawn, so a connected loop never sees it; one long step is no evidence either way.
pub const NO_PLANT_AFTER: f64 = 2.0;
/// See [`NO_PLANT_AFTER`].
pub const NO_PLANT_STEPS: u32 = 50;

fn measured(v: &ControllerVars) -> [f64; 11] {
    [
        v.pos_x,
        v.pos_y,
        v.pos_z,
        v.vel_x,
        v.vel_y,
        v.vel_z,
        v.att_w,
        v.att_x,
        v.att_y,
        v.att_z,
        v.battery_voltage,
    ]
}

/// The QuadController FMU model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct QuadController {
    vars: ControllerVars,
    resource_dir: Option<PathBuf>,
    inner: Option<ControlStack>,
    /// "No measurement yet" was logged.
    waiting_logged: bool,
}

impl QuadController {
    fn mission_params(&self) -> Result<MissionParams, ModelError> {
        let v = &self.vars;
        let nominal = ModeGains::uniform(v.v_M, v.K_eps);
        let landing = ModeGains::uniform(v.landing_v_M, v.landing_K_eps);
        let return_policy = ReturnPolicy::from_code(v.return_policy).map_err(model_error)?;
        Ok(MissionParams {
            dt_m_max: v.dT_M_max,
            delta_m: v.delta_M,
            dt_crit: v.dT_crit,
            delta_crit: v.delta_crit,
            v_traj: v.v_traj,
            z_traj: v.z_traj,
            pad_entry_radius: v.r_m,
            pad_exit_radius: v.r_t,
            h_a: v.h_a,
            tracking_entry_radius: v.R_m,
            tracking_exit_radius: v.R_t,
            resume_radius: v.resume_radius,
            eps_z: v.eps_z,
            gains: ModeGainTable {
                take_off: ModeGains::uniform(v.takeoff_v_M, v.takeoff_K_eps),
                approach: nominal,
                tracking: nominal,
                landing_approach: nominal,
                landing,
                disarm: landing,
            },
            pad_x: v.pad_x,
            pad_y: v.pad_y,
            k_safety: v.K_safety,
            t_land: v.T_land,
            mission_enabled: v.mission_enabled,
            t_gen_end: v.t_gen_end,
            return_policy,
            voltage_return: v.voltage_return,
            voltage_critical: v.voltage_critical,
            voltage_filter_tau: v.voltage_filter_tau,
            charge_timeout: v.charge_timeout,
            loss_limit: Some(1.0 - v.mass * v.g / v.thrust_max),
        })
    }

    fn trajectory(&self) -> Result<Trajectory, ModelError> {
        let v = &self.vars;
        match TrajectoryKind::from_code(v.trajectory).map_err(model_error)? {
            TrajectoryKind::Circle => Trajectory::circle(
                v.circle_center_x,
                v.circle_center_y,
                v.circle_radius,
                v.v_traj,
                v.z_traj,
            ),
            TrajectoryKind::Lawnmower => Trajectory::lawnmower(
                v.lawn_x0,
                v.lawn_y0,
                v.lawn_x1,
                v.lawn_y1,
                v.lawn_spacing,
                v.v_traj,
                v.z_traj,
            ),
            TrajectoryKind::Waypoints => {
                let path = resource_path(
                    "mission_file",
                    &v.mission_file,
                    self.resource_dir.as_deref(),
                )?;
                Trajectory::waypoints_from_file("mission_file", &path, v.v_traj)
            }
            TrajectoryKind::Hover => Trajectory::hover(v.pad_x, v.pad_y, v.z_traj),
        }
        .map_err(model_error)
    }

    /// The endurance-test calibration: `calibration_file`, else the shipped resource;
    /// `None` (dT_M = dT_M_max) when neither exists, logged as a warning (which makes
    /// fmi2ExitInitializationMode return fmi2Warning) when the mission would use it.
    fn calibration(&self, log: &mut Log) -> Result<Option<Calibration>, ModelError> {
        let v = &self.vars;
        let mut cal = if !v.calibration_file.is_empty() {
            let path = resource_path(
                "calibration_file",
                &v.calibration_file,
                self.resource_dir.as_deref(),
            )?;
            Some(Calibration::from_json_file("calibration_file", &path).map_err(model_error)?)
        } else {
            match &self.resource_dir {
                Some(d) if d.join(CALIBRATION_RESOURCE).is_file() => Some(
                    Calibration::from_json_file(
                        "resources/calibration.json",
                        d.join(CALIBRATION_RESOURCE),
                    )
                    .map_err(model_error)?,
                ),
                _ => {
                    if v.mission_enabled
                        && ReturnPolicy::from_code(v.return_policy) == Ok(ReturnPolicy::ThrustLoss)
                    {
                        let why = match &self.resource_dir {
                            None => "the master gave no usable fmuResourceLocation (a file: \
                                     URI)"
                                .to_string(),
                            Some(d) if !d.is_dir() => {
                                format!("the resources folder {} does not exist", d.display())
                            }
                            Some(d) => format!(
                                "{CALIBRATION_RESOURCE} is not in the resources folder {}",
                                d.display()
                            ),
                        };
                        log.warning_to_master(format!(
                            "no endurance-test calibration: {why}, and calibration_file is \
                             empty; the return threshold is the constant dT_M_max = {}",
                            v.dT_M_max
                        ));
                    }
                    None
                }
            }
        };
        if let Some(c) = cal.as_mut() {
            if v.T_batt > 0.0 {
                c.t_batt = v.T_batt;
            }
        }
        Ok(cal)
    }

    fn position_controller(&self) -> Result<PositionController, ModelError> {
        let v = &self.vars;
        let kind = ControllerKind::from_code(v.controller).map_err(model_error)?;
        let mut gains = PositionGains::from_axes(v.kp_xy, v.kp_z, v.kv_xy, v.kv_z, v.ki_xy, v.ki_z);
        gains.integral_limit = v.ki_limit;
        let adaptive = AdaptiveParams {
            gamma_theta: v.gamma_theta,
            tau_est: v.adapt_tau,
            theta_min: v.theta_min,
            theta_max: v.theta_max,
            theta_init: v.theta_init,
            cmrac_l: Vector6::repeat(v.cmrac_l),
            pmrac_k_pr: Vector6::repeat(v.pmrac_k_pr),
            ..AdaptiveParams::for_vehicle(v.mass, v.g)
        };
        let mut position =
            PositionController::new(kind, v.mass, v.g, gains, adaptive).map_err(model_error)?;
        position.set_thrust_max(v.thrust_max).map_err(model_error)?;
        Ok(position)
    }

    /// PD and PID estimate no thrust loss: with the battery-aware mission and the
    /// thrust-loss return policy the vehicle could never decide to return.
    fn check_return_decision(&self, kind: ControllerKind) -> Result<(), ModelError> {
        let v = &self.vars;
        let policy = ReturnPolicy::from_code(v.return_policy);
        if v.mission_enabled && policy == Ok(ReturnPolicy::ThrustLoss) && !kind.is_adaptive() {
            return Err(ModelError(format!(
                "controller = {} ({}) estimates no thrust loss, so with mission_enabled and \
                 return_policy = 0 (thrust_loss) the vehicle could never return: set \
                 return_policy = 1 (voltage), choose an adaptive controller (2 mrac, 3 cmrac, \
                 4 pmrac) or set mission_enabled = false",
                v.controller,
                kind.name()
            )));
        }
        Ok(())
    }

    /// Motors off, nothing commanded.
    fn idle_outputs(&mut self) {
        let v = &mut self.vars;
        v.thrust_cmd = 0.0;
        (v.omega_cmd_x, v.omega_cmd_y, v.omega_cmd_z) = (0.0, 0.0, 0.0);
        v.armed = false;
    }
}

/// Angle between the measured thrust axis (body -z of `q`) and the desired one (of `q_d`),
/// rad; `None` for a quaternion that cannot be normalized.
fn thrust_axis_error(q: &Quaternion<f64>, q_d: &UnitQuaternion<f64>) -> Option<f64> {
    let q = UnitQuaternion::try_new(*q, 1e-9)?;
    let a = q * Vector3::z();
    let b = q_d * Vector3::z();
    Some(a.dot(&b).clamp(-1.0, 1.0).acos())
}

fn quat(v: &ControllerVars) -> Quaternion<f64> {
    Quaternion::new(v.att_w, v.att_x, v.att_y, v.att_z)
}

impl Model for QuadController {
    type Vars = ControllerVars;
    const MODEL_IDENTIFIER: &'static str = MODEL_IDENTIFIER;
    const GUID: &'static str = GUID;
    const LOG_CATEGORIES: &'static [&'static str] = &LOG_CATEGORIES;

    fn new(env: &Environment) -> Self {
        let mut c = QuadController {
            vars: ControllerVars::start(),
            resource_dir: env.resource_dir.clone(),
            inner: None,
            waiting_logged: false,
        };
        c.vars.att_sp_w = 1.0;
        c
    }

    fn vars(&self) -> &ControllerVars {
        &self.vars
    }

    fn vars_mut(&mut self) -> &mut ControllerVars {
        &mut self.vars
    }

    fn initialize(&mut self, _start_time: f64, log: &mut Log) -> Result<(), ModelError> {
        let params = self.mission_params()?;
        let trajectory = self.trajectory()?;
        let calibration = self.calibration(log)?;
        let mission =
            MissionManager::new(params, trajectory, calibration.as_ref()).map_err(model_error)?;
        let position = self.position_controller()?;
        self.check_return_decision(position.kind())?;
        if self.vars.mass * self.vars.g >= self.vars.thrust_max {
            log.warning(format!(
                "the weight m g = {:.2} N is not below thrust_max = {} N: the vehicle cannot \
                 hover, and the thrust-reserve check is off",
                self.vars.mass * self.vars.g,
                self.vars.thrust_max
            ));
        }
        let v = &self.vars;
        let attitude = AttitudeController::with_gains(
            Vector3::new(v.att_k, v.att_k, v.att_k_yaw),
            v.omega_max,
        )
        .map_err(model_error)?;
        let p = Vector3::new(v.pos_x, v.pos_y, v.pos_z);
        let r = mission.trajectory().sample(mission.automaton().t_gen()).p;
        let v = &mut self.vars;
        v.dT_M = mission.dt_m_at(&p);
        v.mode = mission.automaton().mode().code();
        v.t_gen = mission.automaton().t_gen();
        (v.att_sp_w, v.att_sp_x, v.att_sp_y, v.att_sp_z) = (1.0, 0.0, 0.0, 0.0);
        // Before the first step the setpoint is where the vehicle is, at rest.
        (v.sp_pos_x, v.sp_pos_y, v.sp_pos_z) = (p.x, p.y, p.z);
        (v.ref_pos_x, v.ref_pos_y, v.ref_pos_z) = (r.x, r.y, r.z);
        v.tracking_error = (p - r).norm();
        v.mission_status = mission.automaton().status().code();
        v.theta_hat = position.theta_hat();
        v.thrust_loss_est = position.thrust_loss_est();
        self.inner = Some(ControlStack {
            mission,
            position,
            attitude,
            q_d_prev: None,
            was_armed: false,
            saturated: false,
            last_inputs: measured(&self.vars),
            unchanged_for: 0.0,
            unchanged_steps: 0,
            no_plant_warned: false,
        });
        self.idle_outputs();
        Ok(())
    }

    fn is_initialized(&self) -> bool {
        self.inner.is_some()
    }

    fn validate_restored(&self) -> Result<(), ModelError> {
        let Some(stack) = &self.inner else {
            return Ok(());
        };
        // The checks of the initialization (without reading files again).
        let params = self.mission_params()?;
        params.validate().map_err(model_error)?;
        self.position_controller()?;
        let v = &self.vars;
        AttitudeController::with_gains(Vector3::new(v.att_k, v.att_k, v.att_k_yaw), v.omega_max)
            .map_err(model_error)?;
        // The mission manager's copies agree with the variables: its parameters, its
        // trajectory (rebuilt unless it came from mission_file), and its calibration
        // passes the checks of a calibration file.
        if stack.mission.params() != &params {
            return Err(ModelError::new(
                "the mission manager's parameters differ from what the variables say",
            ));
        }
        if TrajectoryKind::from_code(v.trajectory) != Ok(TrajectoryKind::Waypoints)
            && stack.mission.trajectory() != &self.trajectory()?
        {
            return Err(ModelError::new(
                "the mission manager's trajectory differs from what the variables say",
            ));
        }
        let tr = stack.mission.trajectory();
        if !(tr.length().is_finite() && tr.speed().is_finite()) {
            return Err(ModelError::new(
                "the mission manager's trajectory has a non-finite length or speed",
            ));
        }
        if let Some(th) = stack.mission.threshold() {
            th.curve.validate().map_err(ModelError)?;
            if !(th.t_batt.is_finite() && th.t_batt > 0.0) {
                return Err(ModelError(format!("T_batt is {}", th.t_batt)));
            }
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &mut Log) -> Result<(), ModelError> {
        let v = &self.vars;
        let q = quat(v);
        let norm = q.norm();
        if norm.is_nan() || norm <= 1e-6 {
            if !self.waiting_logged {
                log.warning(format!(
                    "t = {t:.3} s: the attitude input is an all-zero quaternion: no \
                     measurement yet, motors off"
                ));
                self.waiting_logged = true;
            }
            self.idle_outputs();
            return Ok(());
        }
        let p = Vector3::new(v.pos_x, v.pos_y, v.pos_z);
        let vel = Vector3::new(v.vel_x, v.vel_y, v.vel_z);
        let (on_ground, yaw) = (v.on_ground, v.yaw_sp);
        let max_axis_error = v.adapt_max_axis_error;
        let stack = initialized(&mut self.inner)?;
        let mission_in = MissionInputs {
            p,
            v: vel,
            thrust_loss_est: stack.position.thrust_loss_est(),
            on_ground,
            charge_complete: v.charge_complete,
            voltage: v.battery_voltage,
            thrust_saturated: stack.saturated,
        };
        let mission_out = stack.mission.step(&mission_in, h);
        let automaton = &mission_out.automaton;
        for tr in &automaton.transitions {
            log.event(format!(
                "t = {t:.3} s: mode {} -> {} ({:?}), t_gen = {:.2} s, thrust_loss_est = {:.3}, \
                 dT_M = {:.3}{}",
                tr.from.code(),
                tr.to.code(),
                tr.reason,
                tr.t_gen,
                mission_in.thrust_loss_est,
                mission_out.dt_m,
                if tr.emergency {
                    ", emergency landing"
                } else {
                    ""
                }
            ));
        }
        if automaton.reset_estimate {
            stack.position.reset_estimate();
            log.event(format!("t = {t:.3} s: battery recharged, estimate reset"));
        }
        let armed = automaton.armed;
        if armed && !stack.was_armed {
            stack.position.reset_states(&p, &vel);
            stack.q_d_prev = None;
        }
        stack.was_armed = armed;
        let sp = mission_out.setpoint;
        let (thrust, omega, q_d) = if armed {
            // The estimator's model (thrust lost along the commanded axis) holds only while
            // the attitude follows its setpoint (R ~ R_d, the paper's assumption): during a
            // fast tilt the thrust-axis error would be learned as lost thrust, so the law
            // pauses while the axis is off by more than adapt.max_axis_error.
            let axis_error = stack
                .q_d_prev
                .as_ref()
                .and_then(|qd| thrust_axis_error(&q, qd))
                .unwrap_or(0.0);
            let adapt = !automaton.freeze_adaptation && !on_ground && axis_error <= max_axis_error;
            let position_out = stack
                .position
                .update(&p, &vel, &sp.p, &sp.v, &sp.a, h, adapt);
            let q_d = desired_attitude(&position_out.thrust_dir, yaw);
            let ff = match &stack.q_d_prev {
                Some(prev) => desired_rate_feedforward(prev, &q_d, h),
                None => Vector3::zeros(),
            };
            let rate_cmd = stack.attitude.rate_command(&q, q_d.quaternion(), &ff);
            stack.q_d_prev = Some(q_d);
            if position_out.saturated && !stack.saturated {
                log.warning(format!(
                    "t = {t:.3} s: the thrust command is limited to thrust_max = {} N; \
                     adaptation frozen while it is",
                    stack.position.thrust_max()
                ));
            }
            stack.saturated = position_out.saturated;
            (position_out.thrust, rate_cmd.omega, q_d)
        } else {
            stack.saturated = false;
            (0.0, Vector3::zeros(), UnitQuaternion::identity())
        };
        let now = measured(v);
        let same = now
            .iter()
            .zip(&stack.last_inputs)
            .all(|(a, b)| a.to_bits() == b.to_bits());
        stack.last_inputs = now;
        if armed && thrust > 0.0 && same {
            stack.unchanged_for += h;
            stack.unchanged_steps = stack.unchanged_steps.saturating_add(1);
        } else {
            (stack.unchanged_for, stack.unchanged_steps) = (0.0, 0);
        }
        if stack.unchanged_for >= NO_PLANT_AFTER
            && stack.unchanged_steps >= NO_PLANT_STEPS
            && !stack.no_plant_warned
        {
            log.warning_to_master(format!(
                "t = {t:.3} s: armed and commanding {thrust:.1} N for {NO_PLANT_AFTER} s, \
                 but no measured input (position, velocity, attitude, battery voltage) has \
                 changed: no plant connected? The commands go nowhere; connect the plant's \
                 outputs to the inputs of the same names"
            ));
            stack.no_plant_warned = true;
        }
        let (theta, est) = (stack.position.theta_hat(), stack.position.thrust_loss_est());
        let v = &mut self.vars;
        v.thrust_cmd = thrust;
        (v.omega_cmd_x, v.omega_cmd_y, v.omega_cmd_z) = (omega.x, omega.y, omega.z);
        v.armed = armed;
        let qd = q_d.quaternion();
        (v.att_sp_w, v.att_sp_x, v.att_sp_y, v.att_sp_z) = (qd.w, qd.i, qd.j, qd.k);
        v.mode = automaton.mode.code();
        v.emergency = automaton.emergency;
        // The t_gen this step's reference was sampled at: ref.pos = p_r(t_gen) exactly.
        v.t_gen = automaton.t_gen;
        v.theta_hat = theta;
        v.thrust_loss_est = est;
        v.dT_M = mission_out.dt_m;
        (v.sp_pos_x, v.sp_pos_y, v.sp_pos_z) = (sp.p.x, sp.p.y, sp.p.z);
        (v.sp_vel_x, v.sp_vel_y, v.sp_vel_z) = (sp.v.x, sp.v.y, sp.v.z);
        (v.sp_acc_x, v.sp_acc_y, v.sp_acc_z) = (sp.a.x, sp.a.y, sp.a.z);
        let r = mission_out.reference.p;
        (v.ref_pos_x, v.ref_pos_y, v.ref_pos_z) = (r.x, r.y, r.z);
        v.tracking_error = mission_out.tracking_error;
        v.mission_status = automaton.mission_status.code();
        v.return_count = i32::try_from(automaton.return_count).unwrap_or(i32::MAX);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cosim::{Master, ModelUnit};
    use crate::fmu::quad_plant::QuadPlant;

    fn no_plant_warnings(log: &[fmi2_export::model::LogEntry]) -> usize {
        log.iter()
            .filter(|e| e.level == fmi2_export::model::Level::Warning)
            .filter(|e| e.message.contains("no plant connected?"))
            .count()
    }

    #[test]
    fn without_a_plant_the_controller_warns_once_that_no_plant_is_connected() {
        let mut c = QuadController::new(&Environment::default());
        let mut log = Log::default();
        c.initialize(0.0, &mut log).unwrap();
        let h = 0.002;
        let mut at = None;
        for k in 0..5000 {
            c.do_step(k as f64 * h, h, &mut log).unwrap();
            if at.is_none() && no_plant_warnings(log.entries()) == 1 {
                at = Some(k as f64 * h);
            }
        }
        assert!(c.vars().armed && c.vars().thrust_cmd > 0.0);
        assert_eq!(no_plant_warnings(log.entries()), 1, "{:?}", log.entries());
        // Armed from the first step: warned after NO_PLANT_AFTER of unchanged inputs.
        let at = at.unwrap();
        assert!(
            at >= NO_PLANT_AFTER - h && at <= NO_PLANT_AFTER + 0.1,
            "{at}"
        );
        // One step of 1000 s is not enough evidence: no warning.
        let mut c = QuadController::new(&Environment::default());
        let mut log = Log::default();
        c.initialize(0.0, &mut log).unwrap();
        c.do_step(0.0, h, &mut log).unwrap();
        c.do_step(h, 1000.0, &mut log).unwrap();
        assert!(c.vars().armed);
        assert_eq!(no_plant_warnings(log.entries()), 0);
    }

    #[test]
    fn huge_trajectory_parameters_never_panic() {
        // Every geometry parameter at a value near the end of f64, on every trajectory
        // kind: initialization refuses it or the steps run, never a panic (a clamp with
        // a NaN bound, an overflow into NaN).
        type Setter = fn(&mut ControllerVars, f64);
        let setters: [(&str, Setter); 9] = [
            ("circle.center.x", |v, x| v.circle_center_x = x),
            ("circle.radius", |v, x| v.circle_radius = x.abs()),
            ("lawn.x0", |v, x| v.lawn_x0 = x),
            ("lawn.y1", |v, x| v.lawn_y1 = x),
            ("lawn.spacing", |v, x| v.lawn_spacing = x.abs()),
            ("pad.x", |v, x| v.pad_x = x),
            ("z_traj", |v, x| v.z_traj = -x.abs()),
            ("v_traj", |v, x| v.v_traj = x.abs()),
            ("r_m", |v, x| v.r_m = x.abs()),
        ];
        for kind in [0, 1, 3] {
            for (name, set) in setters {
                for x in [1e308, -1e308, 1e300, 1e154] {
                    let r = std::panic::catch_unwind(|| {
                        let mut c = QuadController::new(&Environment::default());
                        let mut log = Log::default();
                        c.vars_mut().trajectory = kind;
                        set(c.vars_mut(), x);
                        if c.initialize(0.0, &mut log).is_ok() {
                            for k in 0..300 {
                                let _ = c.do_step(k as f64 * 0.002, 0.002, &mut log);
                            }
                        }
                    });
                    assert!(r.is_ok(), "trajectory {kind}, {name} = {x} panicked");
                }
            }
        }
    }

    #[test]
    fn with_the_plant_connected_there_is_no_such_warning() {
        let env = Environment::default();
        let mut m = Master::new();
        m.add(Box::new(ModelUnit::<QuadController>::new(
            "controller",
            &env,
        )));
        m.add(Box::new(ModelUnit::<QuadPlant>::new("plant", &env)));
        m.connect_equal_names().unwrap();
        m.initialize(0.0).unwrap();
        let mut warned = 0;
        for _ in 0..5000 {
            m.step(0.002).unwrap();
            let log: Vec<_> = m.take_log().into_iter().map(|(_, e)| e).collect();
            warned += no_plant_warnings(&log);
        }
        assert!(m.real("plant", "pos.z").unwrap() < -0.5, "it flies");
        assert_eq!(warned, 0);
    }
}
