//! Closed-loop tests of the mission manager with a tiny kinematic vehicle.
//!
//! Vehicle: armed, `v = v_d + 2 (p_d - p)` (it follows the setpoint with a first-order lag
//! of 0.5 s), ground at z = 0; disarmed, it drops to the ground and stays. Battery: the
//! thrust loss rises linearly with flight time (plus optional uniform noise on the
//! estimate), and is restored after 10 s disarmed on the pad (`charge_complete` until the
//! next take-off); the estimate resets when the manager asks for it.

use nalgebra::Vector3;

use super::automaton::{is_allowed_edge, MissionStatus, Mode, Transition, TransitionReason};
use super::manager::{MissionInputs, MissionManager, MissionOutputs};
use super::params::{MissionParams, ReturnPolicy};
use super::threshold::calibrate;
use super::trajectory::Trajectory;

type V3 = Vector3<f64>;

const H: f64 = 0.01;
const PAD_RADIUS: f64 = 0.3;
const CHARGE_TIME: f64 = 10.0;

struct Lcg(u64);

impl Lcg {
    /// Uniform in [-1, 1).
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// The synthetic battery: thrust loss as a function of the flight time since the last
/// charge, and the loaded voltage.
type LossFn = Box<dyn Fn(f64) -> f64>;

struct Sim {
    mgr: MissionManager,
    p: V3,
    v: V3,
    t: f64,
    flight_time: f64,
    loss: LossFn,
    voltage: LossFn,
    noise: f64,
    rng: Lcg,
    estimate_offset_time: f64,
    charge_timer: f64,
    charge_complete: bool,
    charges: u32,
    armed: bool,
    steps: Vec<Step>,
    transitions: Vec<(f64, V3, Transition)>,
}

#[derive(Clone)]
struct Step {
    t: f64,
    p: V3,
    theta: f64,
    out: MissionOutputs,
}

impl Sim {
    fn new(params: MissionParams, traj: Trajectory, loss: LossFn) -> Self {
        Self::with_calibration(params, traj, loss, false)
    }

    fn with_calibration(
        params: MissionParams,
        traj: Trajectory,
        loss: LossFn,
        calibrated: bool,
    ) -> Self {
        let cal = calibrated.then(|| {
            // Endurance test of the same linear battery: 0.002 / s, saturating at 0.45.
            let times: Vec<f64> = (0..2000).map(|i| i as f64 * 0.15).collect();
            let losses: Vec<f64> = times.iter().map(|&x| (0.002 * x).min(0.45)).collect();
            calibrate(&times, &losses).unwrap()
        });
        Sim {
            mgr: MissionManager::new(params, traj, cal.as_ref()).unwrap(),
            p: V3::zeros(),
            v: V3::zeros(),
            t: 0.0,
            flight_time: 0.0,
            loss,
            voltage: Box::new(|_| 16.0),
            noise: 0.0,
            rng: Lcg(7),
            estimate_offset_time: 0.0,
            charge_timer: 0.0,
            charge_complete: false,
            charges: 0,
            armed: false,
            steps: Vec::new(),
            transitions: Vec::new(),
        }
    }

    fn theta(&mut self) -> f64 {
        // The estimate follows the true loss; after a reset request it starts from the
        // fresh battery (the flight time restarts with the charge).
        let base = (self.loss)(self.flight_time.max(0.0) - self.estimate_offset_time);
        base + self.noise * self.rng.next()
    }

    fn step(&mut self) {
        let on_ground = self.p.z >= -1e-9;
        let theta = self.theta();
        let inp = MissionInputs {
            p: self.p,
            v: self.v,
            thrust_loss_est: theta,
            on_ground,
            charge_complete: self.charge_complete,
            voltage: (self.voltage)(self.flight_time),
            thrust_saturated: false,
        };
        let out = self.mgr.step(&inp, H);
        for tr in &out.automaton.transitions {
            assert!(
                is_allowed_edge(tr.from, tr.to),
                "edge ({}, {})",
                tr.from.code(),
                tr.to.code()
            );
            self.transitions.push((self.t, self.p, *tr));
        }
        self.armed = out.automaton.armed;
        // Vehicle.
        if self.armed {
            self.v = out.setpoint.v + (out.setpoint.p - self.p) * 2.0;
            self.p += self.v * H;
            if self.p.z > 0.0 {
                self.p.z = 0.0;
                self.v.z = 0.0;
            }
            self.flight_time += H;
            self.charge_complete = false;
            self.charge_timer = 0.0;
        } else {
            self.v = V3::zeros();
            self.p.z = 0.0;
            let d = (self.p.x.powi(2) + self.p.y.powi(2)).sqrt();
            if d <= PAD_RADIUS && !self.charge_complete {
                self.charge_timer += H;
                if self.charge_timer >= CHARGE_TIME {
                    self.charge_complete = true;
                    self.charges += 1;
                    self.flight_time = 0.0;
                }
            }
        }
        self.steps.push(Step {
            t: self.t,
            p: inp.p,
            theta,
            out,
        });
        self.t += H;
    }

    fn run(&mut self, seconds: f64) {
        let n = (seconds / H).round() as usize;
        for _ in 0..n {
            self.step();
        }
    }

    fn mode(&self) -> Mode {
        self.mgr.automaton().mode()
    }
}

/// Per-cycle figures of a multi-cycle run.
#[derive(Debug)]
struct CycleReport {
    cycles: usize,
    switches_per_cycle: Vec<usize>,
    resume_dist_ref: Vec<f64>,
    resume_dist_vehicle: Vec<f64>,
    loss_at_return: Vec<f64>,
    dt_m_at_return: Vec<f64>,
    touchdown_pad_dist: Vec<f64>,
}

/// Checks common to the consecutive-mission runs; returns the figures.
fn check_cycles(sim: &Sim, params: &MissionParams) -> CycleReport {
    // t_gen: constant outside q = 1, +h in q = 1.
    for w in sim.steps.windows(2) {
        let (prev, next) = (&w[0].out.automaton, &w[1].out.automaton);
        let dt = next.t_gen - prev.t_gen;
        if prev.mode == Mode::Tracking {
            assert!(
                (dt - H).abs() < 1e-12,
                "t_gen must advance in q = 1 at {}",
                w[0].t
            );
        } else {
            assert_eq!(dt, 0.0, "t_gen must be frozen in q = {}", prev.mode.code());
        }
    }
    // Interruptions (1 -> safe landing) and resumptions (-> 1).
    let mut interrupt: Option<(f64, V3, V3)> = None; // t_gen, p_r, p
    let mut report = CycleReport {
        cycles: 0,
        switches_per_cycle: Vec::new(),
        resume_dist_ref: Vec::new(),
        resume_dist_vehicle: Vec::new(),
        loss_at_return: Vec::new(),
        dt_m_at_return: Vec::new(),
        touchdown_pad_dist: Vec::new(),
    };
    let mut since_takeoff = 0usize;
    for (k, s) in sim.steps.iter().enumerate() {
        for tr in &s.out.automaton.transitions {
            since_takeoff += 1;
            if tr.from == Mode::Tracking && tr.to.is_safe_landing() {
                assert_eq!(tr.reason, TransitionReason::ThrustLossReturn);
                interrupt = Some((s.out.automaton.t_gen, s.out.reference.p, s.p));
                report.loss_at_return.push(s.theta);
                report.dt_m_at_return.push(s.out.dt_m);
            }
            if tr.to == Mode::Tracking {
                if let Some((tg, pr, pv)) = interrupt.take() {
                    assert_eq!(
                        s.out.automaton.t_gen, tg,
                        "t_gen continuous across the stop"
                    );
                    report.resume_dist_ref.push((s.p - pr).norm());
                    report.resume_dist_vehicle.push((s.p - pv).norm());
                }
            }
            if tr.to == Mode::Disarm {
                report
                    .touchdown_pad_dist
                    .push((s.p.x.powi(2) + s.p.y.powi(2)).sqrt());
            }
            if tr.from == Mode::Disarm && tr.to == Mode::TakeOff {
                if k > 0 {
                    report.switches_per_cycle.push(since_takeoff);
                }
                report.cycles += 1;
                since_takeoff = 0;
            }
        }
        assert!(!s.out.automaton.emergency, "no emergency in a nominal run");
        assert_eq!(s.out.automaton.mission_status, MissionStatus::Running);
    }
    for d in &report.resume_dist_ref {
        assert!(
            *d <= params.tracking_entry_radius + 1e-12,
            "resume {d} m from the interruption"
        );
    }
    for d in &report.touchdown_pad_dist {
        assert!(
            *d <= params.pad_entry_radius,
            "touchdown {d} m from the pad"
        );
    }
    report
}

fn linear_loss(rate: f64) -> LossFn {
    Box::new(move |t| rate * t)
}

fn circle() -> Trajectory {
    Trajectory::circle(3.0, 0.0, 1.5, 0.5, -1.5).unwrap()
}

fn lawnmower() -> Trajectory {
    Trajectory::lawnmower(1.0, 1.0, 5.0, 4.0, 1.0, 0.5, -1.5).unwrap()
}

fn consecutive_missions(traj: Trajectory, noise: f64, calibrated: bool) -> CycleReport {
    // With the calibration (T_batt = 150 s for 0.002 / s) and K = 0.7, eq. (44) gives
    // dT_M = 0.002 * 0.7 * (140 s - d / 0.8), below dT_M_max: it binds and varies with d.
    let params = MissionParams {
        k_safety: if calibrated { 0.7 } else { 0.9 },
        ..MissionParams::default()
    };
    let mut sim = Sim::with_calibration(params.clone(), traj, linear_loss(0.002), calibrated);
    sim.noise = noise;
    sim.run(520.0);
    let rep = check_cycles(&sim, &params);
    assert!(
        rep.cycles >= 3,
        "only {} recharge cycles: {rep:?}",
        rep.cycles
    );
    assert!(rep.resume_dist_ref.len() >= 3, "{rep:?}");
    assert!(sim.charges as usize >= 3);
    // Each cycle: 4 -> -1 -> 0 -> 1 -> 2 -> 3 -> 4 (6 switches); noise must not add any.
    for &n in &rep.switches_per_cycle {
        assert!(n <= 6, "{n} switches in one cycle: {rep:?}");
    }
    let max_theta = sim.steps.iter().map(|s| s.theta).fold(0.0, f64::max);
    assert!(max_theta < params.dt_crit);
    for (&l, &dt_m) in rep.loss_at_return.iter().zip(&rep.dt_m_at_return) {
        // Returns as soon as the (noisy) estimate reaches dT_M, and not before.
        assert!(
            l >= dt_m && l <= dt_m + 0.002 * H + 2.0 * noise + 1e-9,
            "{l} vs {dt_m}"
        );
        if calibrated {
            assert!(dt_m < 0.196 && dt_m > 0.18, "eq. (44) binds: {dt_m}");
        } else {
            assert_eq!(dt_m, params.dt_m_max);
        }
    }
    eprintln!(
        "cycles {} switches/cycle {:?} resume |p - p_r(t_int)| {:?} |p - p_int| {:?} \
         loss at return {:?} dT_M {:?} touchdown from pad {:?} total switches {}",
        rep.cycles,
        rep.switches_per_cycle,
        rep.resume_dist_ref,
        rep.resume_dist_vehicle,
        rep.loss_at_return,
        rep.dt_m_at_return,
        rep.touchdown_pad_dist,
        sim.mgr.automaton().switch_count()
    );
    rep
}

#[test]
fn circle_consecutive_missions() {
    consecutive_missions(circle(), 0.0, false);
}

#[test]
fn lawnmower_consecutive_missions() {
    consecutive_missions(lawnmower(), 0.0, false);
}

#[test]
fn circle_consecutive_missions_with_noise_and_eq44_threshold() {
    consecutive_missions(circle(), 0.005, true);
}

#[test]
fn lawnmower_consecutive_missions_with_noise() {
    consecutive_missions(lawnmower(), 0.005, false);
}

#[test]
fn fast_rise_gives_an_emergency_landing_in_place() {
    // Nominal for 60 s of flight, then 0.03 / s: dT_M reached first (return), dT_crit a few
    // seconds later on the way to the pad.
    let loss: LossFn = Box::new(|t| {
        if t < 60.0 {
            0.002 * t
        } else {
            0.12 + 0.03 * (t - 60.0)
        }
    });
    let params = MissionParams::default();
    let far_circle = Trajectory::circle(8.0, 0.0, 1.5, 0.5, -1.5).unwrap();
    let mut sim = Sim::new(params.clone(), far_circle, loss);
    sim.run(140.0);
    let emergency = sim
        .transitions
        .iter()
        .find(|(_, _, tr)| tr.reason == TransitionReason::Emergency)
        .expect("emergency");
    assert_eq!(emergency.2.from, Mode::LandingApproach);
    assert_eq!(emergency.2.to, Mode::Landing);
    assert!(emergency.2.emergency);
    let p_em = emergency.1;
    let touchdown = sim
        .transitions
        .iter()
        .find(|(_, _, tr)| tr.to == Mode::Disarm)
        .expect("touchdown");
    let drift = ((touchdown.1.x - p_em.x).powi(2) + (touchdown.1.y - p_em.y).powi(2)).sqrt();
    eprintln!(
        "emergency at {:?}, touchdown at {:?}, planar drift {drift}",
        p_em, touchdown.1
    );
    assert!(drift < 0.2, "lands in place: drift {drift}");
    let d_pad = (touchdown.1.x.powi(2) + touchdown.1.y.powi(2)).sqrt();
    assert!(d_pad > params.pad_exit_radius);
    assert_eq!(sim.mgr.automaton().status(), MissionStatus::Emergency);
    assert_eq!(sim.mode(), Mode::Disarm);
    // The mission has ended: it never takes off again.
    let n = sim.steps.len();
    sim.run(60.0);
    assert!(sim.steps[n..].iter().all(|s| {
        s.out.automaton.mode == Mode::Disarm
            && !s.out.automaton.armed
            && s.out.automaton.mission_status == MissionStatus::Emergency
    }));
    // Exactly: ... -> 1 -> 2 -> 3 (j) -> 4.
    let seq: Vec<(i32, i32)> = sim
        .transitions
        .iter()
        .map(|(_, _, t)| (t.from.code(), t.to.code()))
        .collect();
    assert_eq!(&seq[seq.len() - 3..], &[(1, 2), (2, 3), (3, 4)]);
}

#[test]
fn step_past_dt_crit_in_tracking_lands_in_place() {
    let loss: LossFn = Box::new(|t| if t < 40.0 { 0.0 } else { 0.4 });
    let mut sim = Sim::new(MissionParams::default(), lawnmower(), loss);
    sim.run(80.0);
    let emergency = sim
        .transitions
        .iter()
        .find(|(_, _, tr)| tr.reason == TransitionReason::Emergency)
        .unwrap();
    assert_eq!(
        (emergency.2.from, emergency.2.to),
        (Mode::Tracking, Mode::Landing)
    );
    let touchdown = sim.transitions.last().unwrap();
    assert_eq!(touchdown.2.to, Mode::Disarm);
    let drift =
        ((touchdown.1.x - emergency.1.x).powi(2) + (touchdown.1.y - emergency.1.y).powi(2)).sqrt();
    assert!(drift < 0.2, "{drift}");
    assert_eq!(sim.mgr.automaton().status(), MissionStatus::Emergency);
    assert_eq!(sim.mgr.automaton().return_count(), 0);
}

#[test]
fn t_gen_end_completes_the_mission_on_the_pad() {
    let params = MissionParams {
        t_gen_end: 30.0,
        ..MissionParams::default()
    };
    let mut sim = Sim::new(params.clone(), circle(), linear_loss(0.0005));
    sim.run(100.0);
    let automaton = sim.mgr.automaton();
    assert_eq!(automaton.status(), MissionStatus::Complete);
    assert_eq!(automaton.mode(), Mode::Disarm);
    assert_eq!(automaton.t_gen(), 30.0);
    assert_eq!(automaton.return_count(), 1);
    let last = sim.steps.last().unwrap();
    assert!(!last.out.automaton.armed);
    let d = (last.p.x.powi(2) + last.p.y.powi(2)).sqrt();
    assert!(d <= params.pad_entry_radius, "on the pad: {d}");
    assert!(sim
        .transitions
        .iter()
        .any(|(_, _, t)| t.reason == TransitionReason::MissionComplete));
    // Charging on the pad does not restart a completed mission.
    let n = sim.steps.len();
    sim.run(30.0);
    assert!(sim.charges >= 1);
    assert!(sim.steps[n..]
        .iter()
        .all(|s| s.out.automaton.mode == Mode::Disarm));
}

#[test]
fn open_waypoint_route_is_flown_once() {
    let json = r#"{"waypoints": [[2,0,-1.5],[4,0,-1.5],[4,2,-1.5]], "loop": false,
                   "corner_radius": 0.4}"#;
    let tr = Trajectory::waypoints_from_json(json, 0.5, "route.json").unwrap();
    let dur = tr.duration().unwrap();
    let mut sim = Sim::new(MissionParams::default(), tr, linear_loss(0.0));
    sim.run(dur + 60.0);
    let automaton = sim.mgr.automaton();
    assert_eq!(automaton.status(), MissionStatus::Complete);
    assert_eq!(automaton.t_gen(), dur);
}

#[test]
fn voltage_policy_returns_on_falling_voltage() {
    let params = MissionParams {
        return_policy: ReturnPolicy::Voltage,
        ..MissionParams::default()
    };
    // The thrust-loss estimate is ignored by this policy: make it absurdly high.
    let mut sim = Sim::new(params.clone(), circle(), Box::new(|_| 0.5));
    sim.voltage = Box::new(|t| 16.8 - 0.03 * t);
    sim.run(300.0);
    let returns: Vec<_> = sim
        .transitions
        .iter()
        .filter(|(_, _, t)| t.reason == TransitionReason::VoltageReturn)
        .collect();
    assert!(returns.len() >= 2, "{} voltage returns", returns.len());
    // Return when the filtered voltage crosses 14 V: 93.3 s of flight plus the filter lag.
    let first = sim
        .steps
        .iter()
        .find(|s| {
            s.out
                .automaton
                .transitions
                .iter()
                .any(|t| t.reason == TransitionReason::VoltageReturn)
        })
        .unwrap();
    let v_now = 16.8 - 0.03 * first.t;
    assert!(v_now < 14.0 && v_now > 13.9, "returned at {v_now} V");
    assert!(sim.charges >= 2);
    assert!(sim
        .transitions
        .iter()
        .all(|(_, _, t)| t.reason != TransitionReason::Emergency));
    assert_eq!(sim.mgr.automaton().status(), MissionStatus::Running);

    // A fast drop below voltage_critical lands in place.
    let mut sim = Sim::new(params, circle(), Box::new(|_| 0.0));
    sim.voltage = Box::new(|t| if t < 50.0 { 16.0 } else { 12.5 });
    sim.run(100.0);
    assert!(sim
        .transitions
        .iter()
        .any(|(_, _, t)| t.reason == TransitionReason::Emergency));
    assert_eq!(sim.mgr.automaton().status(), MissionStatus::Emergency);
}

#[test]
fn mission_disabled_never_returns() {
    let params = MissionParams {
        mission_enabled: false,
        t_gen_end: 20.0,
        ..MissionParams::default()
    };
    let mut sim = Sim::new(params, lawnmower(), linear_loss(0.002));
    sim.run(300.0);
    assert!(sim.steps.last().unwrap().theta > 0.5);
    assert!(sim.steps.iter().all(|s| s.out.automaton.mode.is_mission()));
    assert_eq!(sim.mgr.automaton().return_count(), 0);
    assert_eq!(sim.mgr.automaton().mode(), Mode::Tracking);
    assert!(
        sim.mgr.automaton().t_gen() > 200.0,
        "tracks forever, t_gen_end ignored"
    );
}

#[test]
fn serialized_manager_resumes_bit_identically() {
    let mut sim = Sim::new(MissionParams::default(), lawnmower(), linear_loss(0.002));
    sim.run(95.0);
    let bytes = bincode::serialize(&sim.mgr).unwrap();
    let mut copy: MissionManager = bincode::deserialize(&bytes).unwrap();
    assert_eq!(copy, sim.mgr);
    // Feed identical inputs to the original and the restored copy from the snapshot.
    let mut original: MissionManager = bincode::deserialize(&bytes).unwrap();
    let mut rng = Lcg(3);
    for k in 0..5000 {
        let inp = MissionInputs {
            p: V3::new(rng.next(), rng.next(), -1.5 + 0.1 * rng.next()),
            v: V3::new(rng.next(), rng.next(), rng.next()) * 0.1,
            thrust_loss_est: 0.15 + 0.06 * rng.next(),
            on_ground: false,
            charge_complete: k % 1000 > 900,
            voltage: 15.0,
            thrust_saturated: k % 500 > 480,
        };
        let out_original = original.step(&inp, H);
        let out_copy = copy.step(&inp, H);
        assert_eq!(out_original, out_copy);
    }
    assert_eq!(original, copy);
}

#[test]
fn gust_freezes_t_gen_until_back_on_the_trajectory() {
    let mut sim = Sim::new(MissionParams::default(), circle(), linear_loss(0.0));
    sim.run(40.0);
    assert_eq!(sim.mode(), Mode::Tracking);
    let tg = sim.mgr.automaton().t_gen();
    // A gust displaces the vehicle by 0.3 m (> R_t).
    sim.p.y += 0.3;
    sim.step();
    assert_eq!(sim.mode(), Mode::Approach);
    let frozen = sim.mgr.automaton().t_gen();
    assert_eq!(frozen, tg, "the guard is evaluated before t_gen advances");
    let n = sim.steps.len();
    sim.run(20.0);
    let back = sim.steps[n..]
        .iter()
        .position(|s| s.out.automaton.mode == Mode::Tracking)
        .expect("back to tracking");
    assert!(sim.steps[n..n + back]
        .iter()
        .all(|s| s.out.automaton.t_gen == frozen));
    let s = &sim.steps[n + back];
    assert!(s.out.tracking_error <= MissionParams::default().tracking_entry_radius);
    // 1 -> 0 -> 1 and nothing else.
    let seq: Vec<(i32, i32)> = sim
        .transitions
        .iter()
        .map(|(_, _, t)| (t.from.code(), t.to.code()))
        .collect();
    assert_eq!(seq, vec![(-1, 0), (0, 1), (1, 0), (0, 1)]);
}

#[test]
fn estimate_dithering_at_the_threshold_does_not_chatter() {
    // The estimate sits at dT_M +- 0.005 for a long time (worst case for the return guard):
    // exactly one return, no resume, no extra switches.
    let loss: LossFn = Box::new(|t| (0.002 * t).min(0.2));
    let mut sim = Sim::new(MissionParams::default(), circle(), loss);
    sim.noise = 0.005;
    sim.run(140.0);
    let seq: Vec<(i32, i32)> = sim
        .transitions
        .iter()
        .map(|(_, _, t)| (t.from.code(), t.to.code()))
        .collect();
    // Take-off, tracking, return; after the recharge the estimate restarts from 0.
    assert_eq!(
        &seq[..5],
        &[(-1, 0), (0, 1), (1, 2), (2, 3), (3, 4)],
        "{seq:?}"
    );
    assert!(seq.len() <= 8, "{seq:?}");
}
