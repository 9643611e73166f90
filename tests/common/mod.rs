//! Helpers of the mission-level integration tests: the closed loop QuadController +
//! QuadPlant on the native master ([`quadfmu::cosim::Master`], equal names, Gauss-Seidel,
//! controller first), watched at every communication step.
//!
//! The master owns the units; to read the outputs at every step without a name lookup, each
//! model is wrapped in [`Shared`], a [`Unit`] that keeps a second handle on the model.

#![allow(dead_code)]

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::OnceLock;

use quadfmu::calibration::{calibrate_by_flight, EnduranceSetup};
use quadfmu::cosim::{Master, ModelUnit, Unit, Value};
use quadfmu::fmu::quad_controller::{ControllerVars, QuadController};
use quadfmu::fmu::quad_plant::{PlantVars, QuadPlant};
use quadfmu::model::{Environment, LogEntry, Model, VariableInfo};

/// A [`ModelUnit`] shared between the master and the test.
pub struct Shared<M: Model> {
    name: String,
    pub unit: Rc<RefCell<ModelUnit<M>>>,
}

impl<M: Model> Shared<M> {
    pub fn new(unit: &Rc<RefCell<ModelUnit<M>>>) -> Self {
        let name = unit.borrow().name.clone();
        Shared {
            name,
            unit: unit.clone(),
        }
    }
}

impl<M: Model> Unit for Shared<M> {
    fn name(&self) -> &str {
        &self.name
    }
    fn variables(&self) -> &'static [VariableInfo] {
        self.unit.borrow().variables()
    }
    fn get(&self, v: &VariableInfo) -> Value {
        self.unit.borrow().get(v)
    }
    fn set(&mut self, v: &VariableInfo, value: &Value) -> Result<(), String> {
        self.unit.borrow_mut().set(v, value)
    }
    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        self.unit.borrow_mut().initialize(start_time)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        self.unit.borrow_mut().do_step(t, h)
    }
    fn take_log(&mut self) -> Vec<LogEntry> {
        self.unit.borrow_mut().take_log()
    }
}

/// Table 1 and the project defaults of the quantities the tests compare against.
pub const H: f64 = 0.002;
pub const R_M: f64 = 0.07;
pub const R_T: f64 = 0.13;
pub const R_M_PAD: f64 = 0.15;
pub const R_T_PAD: f64 = 0.25;
pub const DT_CRIT: f64 = 0.35;
pub const DELTA_CRIT: f64 = 0.03;
pub const PAD_RADIUS: f64 = 0.3;
/// The plant's `max_touchdown_speed` (default): a faster touchdown is a crash, m/s.
pub const MAX_TOUCHDOWN_SPEED: f64 = 1.5;

/// The native endurance-test calibration of the default plant, written once per test
/// process (the same fit `fmu_build` ships in QuadController.fmu).
pub fn default_calibration_file() -> &'static Path {
    static FILE: OnceLock<PathBuf> = OnceLock::new();
    FILE.get_or_init(|| {
        let (cal, _) = calibrate_by_flight(&EnduranceSetup::default()).expect("calibration");
        let dir =
            std::env::temp_dir().join(format!("quadfmu-mission-tests-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("calibration.json");
        std::fs::write(&path, cal.to_json_string()).unwrap();
        path
    })
}

/// A landing counts as one when the vehicle climbed above this altitude since the take-off
/// (m; h_a = 0.05 m is where the automaton disarms).
pub const FLOWN_ALTITUDE: f64 = 0.2;

/// What a run observes at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Snap {
    pub t: f64,
    pub mode: i32,
    pub emergency: bool,
    pub t_gen: f64,
    pub p: [f64; 3],
    /// Measured velocity, NED, m/s.
    pub v: [f64; 3],
    pub r: [f64; 3],
    pub loss: f64,
    pub est: f64,
    pub dt_m: f64,
    pub soe: f64,
    pub voltage: f64,
    pub on_ground: bool,
    pub crashed: bool,
    pub charge_complete: bool,
    pub charge_count: i32,
    pub status: i32,
    pub return_count: i32,
    pub armed: bool,
    pub tracking_error: f64,
}

impl Snap {
    fn read(t: f64, c: &ControllerVars, p: &PlantVars) -> Snap {
        Snap {
            t,
            mode: c.mode,
            emergency: c.emergency,
            t_gen: c.t_gen,
            p: [p.pos_x, p.pos_y, p.pos_z],
            v: [p.vel_x, p.vel_y, p.vel_z],
            r: [c.ref_pos_x, c.ref_pos_y, c.ref_pos_z],
            loss: p.thrust_loss,
            est: c.thrust_loss_est,
            dt_m: c.dT_M,
            soe: p.battery_soe,
            voltage: p.battery_voltage,
            on_ground: p.on_ground,
            crashed: p.crashed,
            charge_complete: p.charge_complete,
            charge_count: p.charge_count,
            status: c.mission_status,
            return_count: c.return_count,
            armed: c.armed,
            tracking_error: c.tracking_error,
        }
    }

    /// Planar distance to the pad at the origin.
    pub fn pad_distance(&self) -> f64 {
        self.p[0].hypot(self.p[1])
    }

    pub fn altitude(&self) -> f64 {
        -self.p[2]
    }
}

pub fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// A change of the mode or of the emergency flag between two consecutive steps.
#[derive(Debug, Clone, Copy)]
pub struct Switch {
    pub before: Snap,
    pub after: Snap,
}

impl Switch {
    pub fn from(&self) -> i32 {
        self.before.mode
    }
    pub fn to(&self) -> i32 {
        self.after.mode
    }
}

/// When a run stops (besides `t_max`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop {
    /// `n` landings (entries into q = 4), then `settle` s more (the recharge).
    Landings { n: usize, settle: f64 },
    /// The `n`-th resume (entry into q = 1 after a recharge), then `settle` s more.
    Resumes { n: usize, settle: f64 },
    /// Only `t_max`, or the end of the mission.
    Never,
}

/// A closed-loop mission on the native master.
#[derive(Debug, Clone)]
pub struct Setup {
    pub h: f64,
    pub t_max: f64,
    pub stop: Stop,
    pub plant: Vec<(String, Value)>,
    pub controller: Vec<(String, Value)>,
    /// Sample the state every this many steps into [`Run::samples`] (0: never).
    pub sample_every: u64,
    /// Use the shipped-equivalent calibration (else the controller's default: dT_M_max).
    pub calibrated: bool,
}

impl Setup {
    /// Table 1, nominal discharge, the given trajectory (0 circle, 1 lawnmower), calibrated.
    pub fn mission(trajectory: i32) -> Setup {
        Setup {
            h: H,
            t_max: 2500.0,
            stop: Stop::Never,
            plant: Vec::new(),
            controller: vec![("trajectory".into(), Value::Integer(trajectory))],
            sample_every: 0,
            calibrated: true,
        }
    }

    pub fn plant(mut self, name: &str, v: impl Into<Value>) -> Self {
        self.plant.push((name.into(), v.into()));
        self
    }

    pub fn controller(mut self, name: &str, v: impl Into<Value>) -> Self {
        self.controller.push((name.into(), v.into()));
        self
    }

    pub fn stop(mut self, s: Stop) -> Self {
        self.stop = s;
        self
    }

    pub fn t_max(mut self, t: f64) -> Self {
        self.t_max = t;
        self
    }
}

/// Everything a run observed.
#[derive(Debug, Clone)]
pub struct Run {
    pub switches: Vec<Switch>,
    /// Entries into q = 4 after a flight (the vehicle climbed above [`FLOWN_ALTITUDE`] since
    /// the previous take-off): the landings.
    pub landings: Vec<Switch>,
    /// Entries into q = 4 without a flight since the take-off (4 -> -1 -> 4 on the ground).
    pub aborted_takeoffs: Vec<Switch>,
    pub samples: Vec<Snap>,
    pub last: Snap,
    pub steps: u64,
    /// Steps outside q = 1 in which t_gen changed.
    pub t_gen_moved_outside_tracking: u64,
    /// Steps in q = 1 in which t_gen did not advance by h (to 1e-9 s).
    pub t_gen_stalled_in_tracking: u64,
    /// Smallest SOE seen while not on the ground.
    pub min_soe_airborne: f64,
    /// Steps with SOE <= 0 while not on the ground.
    pub depleted_airborne_steps: u64,
    /// Largest |est - true| in q = 1, with the time it happened, after `est_settle` s of
    /// tracking in the current segment.
    pub max_est_error_tracking: (f64, f64),
    /// Largest tracking error in q = 1.
    pub max_tracking_error: f64,
    /// Plant log messages about depletion, brownout or crash.
    pub plant_alarms: Vec<String>,
    /// Speed |v| at the last step before each touchdown (the step that ends on the
    /// ground), m/s: what the plant compares with `max_touchdown_speed`.
    pub touchdown_speeds: Vec<f64>,
    /// Landings in place the controller started for the thrust, not for dT_crit: (time,
    /// reason `ThrustExhausted` or `ReserveShort`), from its event log.
    pub forced_landings: Vec<(f64, String)>,
    pub why: String,
}

/// Time after an entry into tracking before the estimate error is counted.
pub const EST_SETTLE: f64 = 0.0;

impl Run {
    /// The switches of the mode only (changes of j inside q = 3 are the (3,3) self-edge).
    pub fn mode_changes(&self) -> impl Iterator<Item = &Switch> {
        self.switches.iter().filter(|s| s.from() != s.to())
    }

    /// Landings: entries into q = 4 after a flight.
    pub fn landings(&self) -> Vec<&Switch> {
        self.landings.iter().collect()
    }

    /// Take-offs after a recharge (4 -> -1).
    pub fn takeoffs(&self) -> Vec<&Switch> {
        self.switches
            .iter()
            .filter(|s| s.from() == 4 && s.to() == -1)
            .collect()
    }

    /// Interruptions: tracking (1) into the landing macro-mode (2, 3, 4).
    pub fn interruptions(&self) -> Vec<&Switch> {
        self.switches
            .iter()
            .filter(|s| s.from() == 1 && s.to() >= 2)
            .collect()
    }

    /// Entries into tracking (from -1, 0, 2, 3).
    pub fn tracking_entries(&self) -> Vec<&Switch> {
        self.switches
            .iter()
            .filter(|s| s.to() == 1 && s.from() != 1)
            .collect()
    }

    /// For each interruption, the first entry into tracking after it.
    pub fn interruption_resume_pairs(&self) -> Vec<(Switch, Switch)> {
        let entries = self.tracking_entries();
        self.interruptions()
            .into_iter()
            .filter_map(|i| {
                entries
                    .iter()
                    .find(|e| e.after.t > i.after.t)
                    .map(|e| (*i, **e))
            })
            .collect()
    }

    /// Flight time of each completed cycle: from a take-off (the start or 4 -> -1) to the
    /// next landing (entry into 4).
    pub fn cycle_flight_times(&self) -> Vec<f64> {
        self.landings
            .iter()
            .map(|l| {
                let start = self
                    .takeoffs()
                    .iter()
                    .filter(|t| t.after.t < l.after.t)
                    .map(|t| t.after.t)
                    .fold(0.0, f64::max);
                l.after.t - start
            })
            .collect()
    }
}

/// Flies `setup` and watches every step.
pub fn fly(setup: &Setup) -> Run {
    let env = Environment::default();
    let c = Rc::new(RefCell::new(ModelUnit::<QuadController>::new(
        "controller",
        &env,
    )));
    let pl = Rc::new(RefCell::new(ModelUnit::<QuadPlant>::new("plant", &env)));
    let mut m = Master::new();
    m.add(Box::new(Shared::new(&c)));
    m.add(Box::new(Shared::new(&pl)));
    if setup.calibrated {
        m.set(
            "controller",
            "calibration_file",
            default_calibration_file().to_str().unwrap(),
        )
        .unwrap();
    }
    for (k, v) in &setup.plant {
        m.set("plant", k, v.clone()).unwrap();
    }
    for (k, v) in &setup.controller {
        m.set("controller", k, v.clone()).unwrap();
    }
    m.connect_equal_names().unwrap();
    m.initialize(0.0).unwrap();
    let h = setup.h;
    let read = |t: f64| Snap::read(t, c.borrow().model.vars(), pl.borrow().model.vars());
    let mut prev = read(0.0);
    let mut run = Run {
        switches: Vec::new(),
        landings: Vec::new(),
        aborted_takeoffs: Vec::new(),
        samples: vec![prev],
        last: prev,
        steps: 0,
        t_gen_moved_outside_tracking: 0,
        t_gen_stalled_in_tracking: 0,
        min_soe_airborne: f64::INFINITY,
        depleted_airborne_steps: 0,
        max_est_error_tracking: (0.0, 0.0),
        max_tracking_error: 0.0,
        plant_alarms: Vec::new(),
        touchdown_speeds: Vec::new(),
        forced_landings: Vec::new(),
        why: format!("t_max = {} s", setup.t_max),
    };
    let mut stop_at: Option<f64> = None;
    let mut resumes = 0usize;
    let mut after_recharge = false;
    let mut flown = false;
    let n_max = (setup.t_max / h).round() as u64;
    for k in 1..=n_max {
        m.step(h).unwrap();
        let t = k as f64 * h;
        let s = read(t);
        run.steps = k;
        // The output t_gen is the one the step used: it has advanced by h since the
        // previous sample exactly when the previous step was in tracking.
        if prev.mode == 1 {
            if (s.t_gen - prev.t_gen - h).abs() > 1e-9 {
                run.t_gen_stalled_in_tracking += 1;
            }
        } else if s.t_gen != prev.t_gen {
            run.t_gen_moved_outside_tracking += 1;
        }
        if s.mode == 1 {
            run.max_tracking_error = run.max_tracking_error.max(s.tracking_error);
            let e = (s.est - s.loss).abs();
            if e > run.max_est_error_tracking.0 {
                run.max_est_error_tracking = (e, t);
            }
        }
        if s.altitude() > FLOWN_ALTITUDE {
            flown = true;
        }
        if s.on_ground && !prev.on_ground {
            let [vx, vy, vz] = prev.v;
            run.touchdown_speeds
                .push((vx * vx + vy * vy + vz * vz).sqrt());
        }
        if !s.on_ground {
            run.min_soe_airborne = run.min_soe_airborne.min(s.soe);
            if s.soe <= 0.0 {
                run.depleted_airborne_steps += 1;
            }
        }
        if s.mode != prev.mode || s.emergency != prev.emergency {
            let sw = Switch {
                before: prev,
                after: s,
            };
            run.switches.push(sw);
            if prev.mode == 4 && s.mode == -1 {
                after_recharge = true;
                flown = false;
            }
            if s.mode == 4 && prev.mode != 4 {
                if flown {
                    run.landings.push(sw);
                } else {
                    run.aborted_takeoffs.push(sw);
                }
            }
            if s.mode == 1 && after_recharge {
                after_recharge = false;
                resumes += 1;
                if let Stop::Resumes { n, settle } = setup.stop {
                    if resumes == n && stop_at.is_none() {
                        stop_at = Some(t + settle);
                    }
                }
            }
            if s.mode == 4 && prev.mode != 4 {
                if let Stop::Landings { n, settle } = setup.stop {
                    if run.landings.len() == n && stop_at.is_none() {
                        stop_at = Some(t + settle);
                    }
                }
            }
        }
        if setup.sample_every > 0 && k % setup.sample_every == 0 {
            run.samples.push(s);
        }
        for (unit, e) in m.take_log() {
            if unit == "plant" {
                let msg = e.message.to_lowercase();
                if msg.contains("deplet") || msg.contains("crash") || msg.contains("brownout") {
                    run.plant_alarms
                        .push(format!("t = {t:.2} s: {}", e.message));
                }
            } else if unit == "controller" {
                for reason in ["ThrustExhausted", "ReserveShort"] {
                    if e.message.contains(&format!("({reason})")) {
                        run.forced_landings.push((t, reason.to_string()));
                    }
                }
            }
        }
        prev = s;
        if let Some(ts) = stop_at {
            if t >= ts {
                run.why = format!("stop condition {:?} at t = {t:.1} s", setup.stop);
                break;
            }
        }
        if s.crashed {
            run.why = format!("crashed at t = {t:.1} s");
            break;
        }
        if s.status != 0 && s.mode == 4 && s.on_ground && stop_at.is_none() {
            // The mission ended; a few seconds more show that nothing moves.
            stop_at = Some(t + 5.0);
        }
    }
    run.last = prev;
    run
}

/// The edges of the automaton, written down from the module documentation of
/// `crates/quad_mission/src/automaton.rs` (ALLOWED_EDGES plus the take-off after a recharge): the
/// mission macro-mode {-1, 0, 1} goes to any of the landing modes {2, 3, 4}; -1 -> 0, -1 -> 1,
/// 0 -> 1, 1 -> 0 inside it; 2 -> 3, 2 -> 4, 3 -> 2, 3 -> 4, 3 -> 3 (change of j) in the
/// landing macro-mode; 2 and 3 back to 0 or 1 (resume); 4 -> -1 (take-off after a recharge).
/// Not edges: 0 -> -1 (Guard(0,-1) is empty), 4 -> {0, 1, 2, 3} (motors off: the vehicle
/// cannot move), 2 -> -1, 3 -> -1.
pub const EDGES: [(i32, i32); 23] = [
    (-1, 0),
    (-1, 1),
    (0, 1),
    (1, 0),
    (-1, 2),
    (-1, 3),
    (-1, 4),
    (0, 2),
    (0, 3),
    (0, 4),
    (1, 2),
    (1, 3),
    (1, 4),
    (2, 3),
    (2, 4),
    (3, 2),
    (3, 4),
    (3, 3),
    (2, 0),
    (2, 1),
    (3, 0),
    (3, 1),
    (4, -1),
];

pub fn is_edge(from: i32, to: i32) -> bool {
    EDGES.contains(&(from, to))
}
