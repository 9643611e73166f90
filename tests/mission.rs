//! Mission-level integration tests on the native master (QuadController + QuadPlant,
//! equal names, Gauss-Seidel, controller first, h = 2 ms, Table 1 parameters, the
//! endurance-test calibration that fmu_build ships): consecutive missions on a circle and a
//! lawnmower, the robustness of section 6 (faster discharge), and the thrust-loss return
//! policy against the voltage policy over discharge factors and R0 noise seeds.
//!
//! `cargo test --release --test mission -- --nocapture` prints the measured figures and
//! the tables (Markdown).

mod common;

use common::*;
use quadfmu::mission::automaton::{is_allowed_edge, Mode};

/// Mode changes per battery cycle: the nominal cycle -1 -> 0 -> 1 -> 2 -> 3 -> 4 -> -1 has
/// 6; allowed on top, one fall-back from tracking to the approach and back (1 -> 0 -> 1, the
/// transient right after entering tracking). More would be chattering.
const MAX_SWITCHES_PER_CYCLE: usize = 8;

/// |thrust_loss_est - thrust_loss| while tracking.
const EST_ERROR_TRACKING: f64 = 0.01;

fn r(x: f64, digits: i32) -> f64 {
    let s = 10f64.powi(digits);
    (x * s).round() / s
}

#[test]
fn the_edges_written_down_are_the_automatons() {
    for a in -1..=4 {
        for b in -1..=4 {
            let code = is_allowed_edge(Mode::from_code(a).unwrap(), Mode::from_code(b).unwrap());
            assert_eq!(is_edge(a, b), code, "edge ({a}, {b})");
        }
    }
}

/// The checks of the consecutive-missions figures on one trajectory.
fn consecutive_missions(trajectory: i32, name: &str) {
    let t0 = std::time::Instant::now();
    let run = fly(&Setup::mission(trajectory).stop(Stop::Resumes { n: 3, settle: 20.0 }));
    println!(
        "{name}: {} steps ({:.0} s) in {:.2?}; {}",
        run.steps,
        run.steps as f64 * H,
        t0.elapsed(),
        run.why
    );
    let last = run.last;
    // Three consecutive returns, landings on the pad and recharges; the mission goes on.
    let landings = run.landings();
    let takeoffs = run.takeoffs();
    assert!(last.return_count >= 3 && last.charge_count >= 3, "{last:?}");
    assert!(landings.len() >= 3 && takeoffs.len() >= 3);
    assert!(run.aborted_takeoffs.is_empty());
    assert_eq!(last.status, 0);
    for (n, (l, t)) in landings.iter().zip(&takeoffs).enumerate() {
        let a = l.after;
        assert!(l.from() == 3 && !a.emergency, "nominal landing: {a:?}");
        assert!(a.pad_distance() <= R_T_PAD, "{a:?}");
        assert!(a.loss < DT_CRIT && a.est < DT_CRIT, "{a:?}");
        assert!(t.after.t > a.t && t.after.charge_count == n as i32 + 1);
        // The estimate resets on the recharge (the take-off starts from theta_init = 0).
        assert!(a.est > 0.15 && t.after.est < 0.01, "{a:?} {:?}", t.after);
        println!(
            "  landing {}: t = {:.1} s, {:.2} cm from the pad, true loss {:.4}, estimate {:.4}, \
             SOE {:.3}; estimate at the take-off {:.4}",
            n + 1,
            a.t,
            a.pad_distance() * 100.0,
            a.loss,
            a.est,
            a.soe,
            t.after.est
        );
    }
    // Never depleted in flight, never crashed.
    assert!(run.min_soe_airborne > 0.0 && run.depleted_airborne_steps == 0);
    assert!(
        !last.crashed && run.plant_alarms.is_empty(),
        "{:?}",
        run.plant_alarms
    );
    // t_gen: +h in every step of q = 1, constant in every other step.
    assert_eq!(run.t_gen_moved_outside_tracking, 0);
    assert_eq!(run.t_gen_stalled_in_tracking, 0);
    // Resume where the trajectory was left.
    let pairs = run.interruption_resume_pairs();
    assert!(pairs.len() >= 3);
    for (i, e) in &pairs {
        let (ia, ea) = (i.after, e.after);
        assert!(
            dist(&ea.r, &ia.r) < 1e-9,
            "p_r at the resume is p_r at the interruption"
        );
        assert_eq!(ea.t_gen, ia.t_gen, "the resume uses the frozen t_gen");
        let from_left = dist(&ea.r, &i.before.p);
        assert!(
            from_left <= R_M,
            "resume point {from_left} m from the interruption"
        );
        assert!(ea.tracking_error <= R_M + 1e-12);
        println!(
            "  left at t = {:.1} s (t_gen {:.2} s, |p - p_r| {:.2} mm), resumed at t = {:.1} s \
             from q = {}: |p_r(resume) - p(interruption)| {:.2} mm, |p(resume) - \
             p(interruption)| {:.1} mm",
            ia.t,
            ia.t_gen,
            dist(&i.before.p, &ia.r) * 1e3,
            ea.t,
            e.from(),
            from_left * 1e3,
            dist(&e.before.p, &i.before.p) * 1e3
        );
    }
    // Only edges of the automaton; j changes alone only while landing.
    for s in &run.switches {
        assert!(
            is_edge(s.from(), s.to()),
            "({}, {}) at {}",
            s.from(),
            s.to(),
            s.after.t
        );
        if s.from() == s.to() {
            assert_eq!(s.from(), 3);
        }
    }
    // Few switches per battery cycle.
    let bounds: Vec<f64> = std::iter::once(0.0)
        .chain(takeoffs.iter().map(|s| s.after.t))
        .collect();
    let counts: Vec<usize> = bounds
        .windows(2)
        .map(|w| {
            run.mode_changes()
                .filter(|s| s.after.t > w[0] && s.after.t <= w[1])
                .count()
        })
        .collect();
    println!("  mode changes per battery cycle {counts:?} (bound {MAX_SWITCHES_PER_CYCLE})");
    assert!(counts.len() >= 3);
    assert!(counts
        .iter()
        .all(|&c| (6..=MAX_SWITCHES_PER_CYCLE).contains(&c)));
    // The estimate follows the true loss while tracking.
    let (e, at) = run.max_est_error_tracking;
    println!(
        "  max |est - true| in tracking {e:.4} (at t = {at:.1} s); max tracking error {:.4} m; \
         smallest SOE in flight {:.3}; flight time per cycle {:?} s",
        run.max_tracking_error,
        run.min_soe_airborne,
        run.cycle_flight_times()
            .iter()
            .map(|t| r(*t, 1))
            .collect::<Vec<_>>()
    );
    assert!(e < EST_ERROR_TRACKING);
}

#[test]
fn consecutive_missions_on_a_circle() {
    consecutive_missions(0, "circle");
}

#[test]
fn consecutive_missions_on_a_lawnmower() {
    consecutive_missions(1, "lawnmower");
}

/// How the first battery cycle with a faster discharge ended.
#[derive(Debug, Clone)]
struct Outcome {
    factor: f64,
    /// First landing: planar distance to the pad, true loss, estimate, j.
    landing: Option<(f64, f64, f64, bool)>,
    /// Where j was raised: mode before and after, planar distance to the pad, true loss.
    emergency_at: Option<(i32, i32, f64, f64, [f64; 3])>,
    /// Planar distance between where j was raised and the touchdown.
    emergency_drift: Option<f64>,
    status: i32,
    charges: i32,
    crashed: bool,
    min_soe_airborne: f64,
    depleted_steps: u64,
    run: Run,
}

impl Outcome {
    /// A nominal landing on the pad: j = 0, within r_t, recharged, no crash, no depletion.
    fn nominal_on_pad(&self) -> bool {
        matches!(self.landing, Some((d, _, _, false)) if d <= R_T_PAD)
            && self.charges >= 1
            && !self.crashed
            && self.depleted_steps == 0
    }

    fn class(&self) -> &'static str {
        if self.crashed {
            "crash"
        } else if self.nominal_on_pad() {
            "pad"
        } else if self.status == 2 {
            "emergency in place"
        } else if self.landing.is_some_and(|l| l.3) && self.charges >= 1 {
            "emergency over the pad"
        } else {
            "other"
        }
    }
}

fn first_cycle(trajectory: i32, factor: f64, extra: &[(&str, quadfmu::cosim::Value)]) -> Outcome {
    let mut setup = Setup::mission(trajectory)
        .plant("battery.discharge_factor", factor)
        .stop(Stop::Landings { n: 1, settle: 15.0 })
        .t_max(1500.0);
    for (k, v) in extra {
        setup = setup.controller(k, v.clone());
    }
    let run = fly(&setup);
    let landing = run.landings().first().map(|s| {
        (
            s.after.pad_distance(),
            s.after.loss,
            s.after.est,
            s.after.emergency,
        )
    });
    let jrise = run
        .switches
        .iter()
        .find(|s| s.after.emergency && !s.before.emergency)
        .copied();
    let emergency_at = jrise.map(|s| {
        (
            s.from(),
            s.to(),
            s.after.pad_distance(),
            s.after.loss,
            s.after.p,
        )
    });
    let emergency_drift = jrise.and_then(|j| {
        run.landings()
            .first()
            .map(|l| (l.after.p[0] - j.after.p[0]).hypot(l.after.p[1] - j.after.p[1]))
    });
    Outcome {
        factor,
        landing,
        emergency_at,
        emergency_drift,
        status: run.last.status,
        charges: run.last.charge_count,
        crashed: run.last.crashed,
        min_soe_airborne: run.min_soe_airborne,
        depleted_steps: run.depleted_airborne_steps,
        run,
    }
}

fn print_outcomes(title: &str, outs: &[Outcome]) {
    println!("\n{title}\n");
    println!(
        "| factor | outcome | landing: distance to pad (m) | true loss | estimate | j raised \
         (edge, distance to pad, true loss) | drift j -> touchdown (m) | status | recharges | \
         min SOE in flight |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for o in outs {
        let (d, l, e) = o
            .landing
            .map(|(d, l, e, _)| (format!("{d:.3}"), format!("{l:.3}"), format!("{e:.3}")))
            .unwrap_or_default();
        let j = o
            .emergency_at
            .map(|(a, b, d, l, _)| format!("({a},{b}), {d:.2} m, {l:.3}"))
            .unwrap_or_else(|| "-".into());
        let drift = o
            .emergency_drift
            .map(|x| format!("{x:.3}"))
            .unwrap_or_else(|| "-".into());
        println!(
            "| {:.1} | {} | {d} | {l} | {e} | {j} | {drift} | {} | {} | {:.3} |",
            o.factor,
            o.class(),
            o.status,
            o.charges,
            o.min_soe_airborne
        );
    }
}

#[test]
fn discharge_factor_sweep() {
    // Lawnmower (the paper's Fig. 8), first battery cycle, factors 1.0 to 3.0.
    let outs: Vec<Outcome> = (0..=20)
        .map(|k| first_cycle(1, 1.0 + 0.1 * k as f64, &[]))
        .collect();
    print_outcomes(
        "Discharge-factor sweep, lawnmower, thrust-loss policy, first battery cycle",
        &outs,
    );
    let largest = outs
        .iter()
        .take_while(|o| o.nominal_on_pad())
        .last()
        .map(|o| o.factor);
    println!(
        "\nlargest discharge factor of the sweep up to which every factor lands on the pad: \
         {largest:?} (the paper: about 1.7)"
    );
    let at = |f: f64| outs.iter().find(|o| (o.factor - f).abs() < 1e-9).unwrap();
    // 1.7 lands on the pad, with a loss below dT_crit.
    assert!(at(1.7).nominal_on_pad(), "{:?}", at(1.7).landing);
    // So does every factor up to 3 with this plant: the return is decided on the measured
    // loss, which reaches dT_M at the same state of charge whatever the discharge rate, and
    // the flight back and the descent (~12-17 s) are too short for even a 3x faster
    // discharge to push the loss from dT_M to dT_crit.
    for o in &outs {
        assert!(o.nominal_on_pad(), "factor {}: {}", o.factor, o.class());
        let (_, loss, _, _) = o.landing.unwrap();
        assert!(loss < DT_CRIT - DELTA_CRIT);
    }
    // A faster discharge leaves less margin: the landing SOE falls with the factor.
    let soe_at_landing = |o: &Outcome| o.run.landings()[0].after.soe;
    assert!(soe_at_landing(at(3.0)) < soe_at_landing(at(1.0)) - 0.03);
}

#[test]
fn much_faster_discharge_takes_the_emergency_path() {
    // Beyond the sweep: where the thrust-loss policy stops landing nominally on the pad.
    let mut outs = Vec::new();
    for traj in [0, 1] {
        let o: Vec<Outcome> = (0..=24)
            .map(|k| first_cycle(traj, 4.0 + 0.5 * k as f64, &[]))
            .collect();
        print_outcomes(
            &format!(
                "Much faster discharge, {}, thrust-loss policy, first battery cycle",
                ["circle", "lawnmower"][traj as usize]
            ),
            &o,
        );
        let first_off = o.iter().find(|o| !o.nominal_on_pad()).map(|o| o.factor);
        let first_crash = o.iter().find(|o| o.crashed).map(|o| o.factor);
        let first_status2 = o.iter().find(|o| o.status == 2).map(|o| o.factor);
        println!(
            "\nfirst factor without a nominal landing on the pad {first_off:?}, first crash \
             {first_crash:?}, first emergency landing off the pad (status 2) {first_status2:?}"
        );
        outs.extend(o);
    }
    // The emergency path is taken: j is raised for the fastest discharges, ...
    assert!(outs.iter().any(|o| o.emergency_at.is_some()));
    for o in &outs {
        // Only edges of the automaton on the emergency paths too, ...
        for s in &o.run.switches {
            assert!(
                is_edge(s.from(), s.to()),
                "factor {}: ({}, {})",
                o.factor,
                s.from(),
                s.to()
            );
        }
        // ... never is the battery depleted in flight, never does the vehicle crash (every
        // touchdown slower than the plant's max_touchdown_speed), ...
        assert!(
            o.depleted_steps == 0 && o.min_soe_airborne > 0.0,
            "factor {}",
            o.factor
        );
        assert!(
            !o.crashed && o.run.plant_alarms.is_empty(),
            "factor {}: {:?}",
            o.factor,
            o.run.plant_alarms
        );
        assert!(
            !o.run.touchdown_speeds.is_empty()
                && o.run
                    .touchdown_speeds
                    .iter()
                    .all(|&v| v < MAX_TOUCHDOWN_SPEED),
            "factor {}: touchdown at {:?} m/s",
            o.factor,
            o.run.touchdown_speeds
        );
        // ... j is raised only when the estimate the automaton saw reached dT_crit or the
        // controller found the thrust reserve short (a landing in place it logs with its
        // reason), and any touchdown with the estimate at or above dT_crit is an emergency
        // landing, ...
        for s in o
            .run
            .switches
            .iter()
            .filter(|s| s.after.emergency && !s.before.emergency)
        {
            let forced = o
                .run
                .forced_landings
                .iter()
                .any(|(t, _)| (t - s.after.t).abs() < 1e-6);
            assert!(
                s.before.est >= DT_CRIT || forced,
                "factor {}: j at {}",
                o.factor,
                s.before.est
            );
        }
        if let Some((_, _, est, j)) = o.landing {
            assert!(
                est < DT_CRIT || j,
                "factor {}: estimate {est} without j",
                o.factor
            );
        }
        // ... and an emergency landing lands in place: straight down from where j was
        // raised (the landing approach stops there).
        if let (Some(drift), Some((_, _, _, true))) = (o.emergency_drift, o.landing) {
            assert!(drift < 0.3, "factor {}: drifted {drift} m", o.factor);
        }
        // An emergency landing beyond r_t of the pad ends the mission (status 2, no
        // take-off after it), one over the pad recharges and goes on. Between r_t = 0.25 m
        // and the pad's radius 0.3 m the vehicle rests on the pad, so the charger may still
        // restore the battery; beyond the radius it cannot.
        if let Some((d, _, _, true)) = o.landing {
            if d > R_T_PAD {
                assert_eq!(o.status, 2, "factor {}", o.factor);
                assert!(o.run.takeoffs().is_empty(), "factor {}", o.factor);
            }
            if d > PAD_RADIUS {
                assert_eq!(o.charges, 0, "factor {}", o.factor);
            }
        }
    }
}

/// One case of the policy comparison.
struct PolicyCase {
    policy: i32,
    factor: f64,
    seed: i32,
    run: Run,
}

impl PolicyCase {
    /// Every landing on the pad and recharged, no crash, no depletion in flight, the
    /// mission still running (j may have been raised over the pad).
    fn success(&self) -> bool {
        let r = &self.run;
        !r.landings.is_empty()
            && r.landings.iter().all(|l| l.after.pad_distance() <= R_T_PAD)
            && r.last.charge_count as usize >= r.landings.len()
            && !r.last.crashed
            && r.depleted_airborne_steps == 0
            && r.last.status == 0
    }
}

#[test]
fn thrust_loss_policy_against_voltage_policy() {
    const FACTORS: [f64; 6] = [1.0, 1.3, 1.7, 2.0, 2.5, 3.0];
    const SEEDS: [i32; 3] = [1, 2, 3];
    // Ten times the default R0 diffusion, so that the seeds matter.
    const R0_SIGMA: f64 = 1e-3;
    // After the first landing: the recharge (10 s), the take-off and, if the take-off is
    // aborted, a second recharge.
    const SETTLE: f64 = 30.0;
    let mut cases = Vec::new();
    for policy in [0, 1] {
        for factor in FACTORS {
            for seed in SEEDS {
                let run = fly(&Setup::mission(1)
                    .controller("return_policy", policy)
                    .plant("battery.discharge_factor", factor)
                    .plant("battery.seed", seed)
                    .plant("battery.r0_sigma", R0_SIGMA)
                    .stop(Stop::Landings {
                        n: 1,
                        settle: SETTLE,
                    })
                    .t_max(1200.0));
                cases.push(PolicyCase {
                    policy,
                    factor,
                    seed,
                    run,
                });
            }
        }
    }
    println!(
        "\nReturn policies, lawnmower, first battery cycle and the take-off after the \
         recharge, battery.r0_sigma = {R0_SIGMA} \
         (default 1e-4); thrust_loss = the paper (dT_M of eq. 44, dT_crit), voltage = \
         voltage_return 14.0 V / voltage_critical 13.2 V (defaults)\n"
    );
    println!(
        "| policy | discharge factor | seed | success | landings (pad / emergency) | true loss at \
         landings | SOE at landings | flight time per cycle (s) | aborted take-offs |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for c in &cases {
        let r = &c.run;
        let losses: Vec<String> = r
            .landings
            .iter()
            .map(|l| format!("{:.3}", l.after.loss))
            .collect();
        let soes: Vec<String> = r
            .landings
            .iter()
            .map(|l| format!("{:.3}", l.after.soe))
            .collect();
        let times: Vec<String> = r
            .cycle_flight_times()
            .iter()
            .map(|t| format!("{t:.1}"))
            .collect();
        let emerg = r.landings.iter().filter(|l| l.after.emergency).count();
        println!(
            "| {} | {:.1} | {} | {} | {} / {} | {} | {} | {} | {} |",
            ["thrust_loss", "voltage"][c.policy as usize],
            c.factor,
            c.seed,
            if c.success() { "yes" } else { "no" },
            r.landings.len() - emerg,
            emerg,
            losses.join(", "),
            soes.join(", "),
            times.join(", "),
            r.aborted_takeoffs.len()
        );
    }
    for c in &cases {
        assert!(c.run.switches.iter().all(|s| is_edge(s.from(), s.to())));
    }
    let tl: Vec<&PolicyCase> = cases.iter().filter(|c| c.policy == 0).collect();
    let volt: Vec<&PolicyCase> = cases.iter().filter(|c| c.policy == 1).collect();
    // The thrust-loss policy succeeds in every case: a nominal landing on the pad, below
    // dT_crit, recharged, a take-off, no crash, no depletion, no aborted take-off.
    for c in &tl {
        assert!(
            c.success(),
            "thrust_loss, factor {}, seed {}",
            c.factor,
            c.seed
        );
        assert_eq!(c.run.landings.len(), 1);
        assert_eq!(c.run.takeoffs().len(), 1);
        assert!(c.run.aborted_takeoffs.is_empty());
        assert!(c
            .run
            .landings
            .iter()
            .all(|l| l.after.loss < DT_CRIT && !l.after.emergency));
    }
    // It decides on the thrust loss itself: the R0 noise hardly moves the loss at which it
    // lands (spread over the seeds < 0.01 at every factor).
    for f in FACTORS {
        let l: Vec<f64> = tl
            .iter()
            .filter(|c| c.factor == f)
            .map(|c| c.run.landings[0].after.loss)
            .collect();
        let spread =
            l.iter().cloned().fold(f64::MIN, f64::max) - l.iter().cloned().fold(f64::MAX, f64::min);
        assert!(spread < 0.01, "factor {f}: {l:?}");
    }
    // At nominal discharge it flies the first cycle longer than the voltage policy for
    // every seed (the voltage sags with R0 and triggers early).
    for seed in SEEDS {
        let t = |v: &Vec<&PolicyCase>| {
            v.iter()
                .find(|c| c.factor == 1.0 && c.seed == seed)
                .unwrap()
                .run
                .cycle_flight_times()[0]
        };
        assert!(t(&tl) > t(&volt), "seed {seed}: {} vs {}", t(&tl), t(&volt));
    }
    // The voltage policy also brings the vehicle back to the pad at every factor (it never
    // crashes or depletes the battery), ...
    for c in &volt {
        assert!(!c.run.last.crashed && c.run.depleted_airborne_steps == 0);
        assert!(c
            .run
            .landings
            .iter()
            .all(|l| l.after.pad_distance() <= R_T_PAD));
    }
    // Aborted take-offs (4 -> -1 -> 4 on the pad) must not happen: see
    // `voltage_policy_takes_off_after_a_recharge`.
    let aborted: usize = volt.iter().map(|c| c.run.aborted_takeoffs.len()).sum();
    println!(
        "\nvoltage policy: {aborted} aborted take-offs (4 -> -1 -> 4 on the pad) in {} runs",
        volt.len()
    );
}

/// With the voltage policy a recharge resets the automaton's filtered voltage
/// (`crates/quad_mission/src/automaton.rs`). Take-off after a recharge needs no battery condition
/// (`ready` is always true), so a filter still holding the low voltage of the depleted pack
/// would make the first step of the take-off "return" (return_count + 1) and disarm on the
/// pad, and the vehicle would wait for a second 10 s charge. Discharge factor 2 with the
/// default R0 noise lands with a resting voltage below voltage_return, the case this needs
/// (from a factor of about 1.9).
#[test]
fn voltage_policy_takes_off_after_a_recharge() {
    let run = fly(&Setup::mission(1)
        .controller("return_policy", 1)
        .plant("battery.discharge_factor", 2.0)
        .stop(Stop::Landings { n: 2, settle: 15.0 })
        .t_max(1000.0));
    assert_eq!(run.landings.len(), 2);
    assert!(
        run.aborted_takeoffs.is_empty(),
        "aborted take-offs at {:?}",
        run.aborted_takeoffs
            .iter()
            .map(|s| s.after.t)
            .collect::<Vec<_>>()
    );
    assert_eq!(run.last.return_count as usize, run.landings.len());
}

/// A discharge 8 times faster than nominal (lawnmower): at dT_crit the loss is already
/// collapsing faster than the vehicle can land from there (landing from dT_crit it would
/// touch down at about 1.9 m/s, with 16 N x 0.4 for 0.8 kg). The thrust-reserve check of the
/// automaton (`crates/quad_mission/src/reserve.rs`) lands it in place while the thrust still lasts.
#[test]
fn emergency_landing_at_a_much_faster_discharge_does_not_crash() {
    let o = first_cycle(1, 8.0, &[]);
    assert!(o.emergency_at.is_some());
    assert!(!o.crashed, "{:?}", o.run.plant_alarms);
    assert!(
        o.run
            .forced_landings
            .iter()
            .any(|(_, r)| r == "ReserveShort"),
        "landed by the reserve check: {:?}",
        o.run.forced_landings
    );
}

/// A survey of real size: a 60 m x 40 m lawnmower (5 m between lines) whose near edge is
/// 20 m from the pad, so the flight home takes 25 to 100 s of a 620 s battery and the
/// distance term of eq. (44) matters. The survey is longer than a battery: two cycles.
fn far_survey() -> Setup {
    Setup::mission(1)
        .controller("lawn.x0", 20.0)
        .controller("lawn.y0", -20.0)
        .controller("lawn.x1", 80.0)
        .controller("lawn.y1", 20.0)
        .controller("lawn.spacing", 5.0)
}

#[test]
fn far_survey_lands_every_cycle_on_the_pad_and_resumes_where_it_stopped() {
    let mut setup = far_survey().stop(Stop::Resumes { n: 2, settle: 10.0 });
    setup.sample_every = 250;
    let run = fly(&setup.t_max(3000.0));
    assert!(
        !run.last.crashed && run.depleted_airborne_steps == 0,
        "{}",
        run.why
    );
    let landings = run.landings();
    assert!(landings.len() >= 2, "{}", run.why);
    for l in &landings {
        assert!(l.from() == 3 && !l.after.emergency, "{:?}", l.after);
        assert!(l.after.pad_distance() <= R_T_PAD, "{:?}", l.after);
    }
    // Resumed within the resume radius (R_m + R_t) / 2 of the interruption point.
    let pairs = run.interruption_resume_pairs();
    assert!(pairs.len() >= 2);
    for (i, e) in &pairs {
        let from_left = dist(&e.after.r, &i.before.p);
        assert!(from_left <= (R_M + R_T) / 2.0, "resumed {from_left} m away");
        assert!(i.before.pad_distance() > 20.0, "interrupted on the survey");
    }
    // Eq. (44) along the path: dT_M is a non-increasing function of the distance home, and
    // it spans a visible range over the survey.
    let mut track: Vec<(f64, f64)> = run
        .samples
        .iter()
        .filter(|s| s.mode == 1)
        .map(|s| (s.pad_distance(), s.dt_m))
        .collect();
    track.sort_by(|a, b| a.0.total_cmp(&b.0));
    // dT_M is computed from the position at the start of the step, the sample holds the
    // position after it: up to 1 mm apart at 0.5 m/s. Pairs closer than 1 cm are not
    // compared.
    for (i, a) in track.iter().enumerate() {
        if let Some(b) = track[i..].iter().find(|b| b.0 > a.0 + 0.01) {
            assert!(b.1 <= a.1 + 1e-12, "dT_M rises with distance: {a:?} {b:?}");
        }
    }
    let (near, far) = (track[0], track[track.len() - 1]);
    println!(
        "far survey: dT_M {:.4} at {:.1} m, {:.4} at {:.1} m; returns at {:?}",
        near.1,
        near.0,
        far.1,
        far.0,
        run.interruptions()
            .iter()
            .map(|s| (r(s.before.pad_distance(), 1), r(s.before.est, 4)))
            .collect::<Vec<_>>()
    );
    assert!(far.0 - near.0 > 40.0 && far.1 < near.1);
}

#[test]
fn the_farther_the_interruption_the_lower_the_loss_at_the_return() {
    // The same far survey from three states of charge: the first return comes at three
    // different points of the survey, at three distances from the pad.
    let mut returns: Vec<(f64, f64, f64)> = [0.45, 0.7, 1.0]
        .iter()
        .map(|&soe| {
            let run = fly(&far_survey()
                .plant("battery.soe_init", soe)
                .stop(Stop::Landings { n: 1, settle: 1.0 })
                .t_max(1500.0));
            let i = run
                .switches
                .iter()
                .find(|s| s.from() <= 1 && s.to() >= 2)
                .unwrap_or_else(|| panic!("SOE {soe}: no return; {}", run.why));
            println!(
                "SOE {soe}: return from q = {} at t = {:.1} s",
                i.from(),
                i.after.t
            );
            (i.before.pad_distance(), i.before.est, i.before.dt_m)
        })
        .collect();
    returns.sort_by(|a, b| a.0.total_cmp(&b.0));
    println!("returns (distance m, estimate, dT_M): {returns:?}");
    for w in returns.windows(2) {
        assert!(w[1].0 > w[0].0 + 5.0, "distinct distances: {returns:?}");
        assert!(
            w[1].1 < w[0].1,
            "farther, lower loss at the return: {returns:?}"
        );
    }
}

/// The circle of real size: radius 20 m centred 40 m from the pad (20 m to 60 m away).
fn far_circle() -> Setup {
    Setup::mission(0)
        .controller("circle.center.x", 40.0)
        .controller("circle.center.y", 0.0)
        .controller("circle.radius", 20.0)
}

/// The paper's robustness claim pushed to ten times the nominal discharge on both surveys of
/// real size: never a crash, never a depleted battery in flight, and where the vehicle
/// cannot get home it lands where it is (q = 3 with j = 1), softly. The thrust-reserve check
/// (`crates/quad_mission/src/reserve.rs`) predicts the collapse of the loss along the calibrated curve;
/// the tilt bound of the position controller keeps a landing in place that starts in a
/// manoeuvre upright.
#[test]
fn up_to_ten_times_the_nominal_discharge_far_from_the_pad_no_crash_no_depletion() {
    println!(
        "\n| survey | factor | landing: distance to pad (m) | j | true loss | SOE | touchdown \
         speed (m/s) | min SOE in flight | status |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (name, setup) in [("lawnmower", far_survey()), ("circle", far_circle())] {
        for factor in [3.0, 5.0, 7.0, 9.0, 10.0] {
            let run = fly(&setup
                .clone()
                .plant("battery.discharge_factor", factor)
                .stop(Stop::Landings { n: 1, settle: 5.0 })
                .t_max(1500.0));
            let l = *run
                .landings()
                .first()
                .unwrap_or_else(|| panic!("{name} {factor}: no landing; {}", run.why));
            let a = l.after;
            println!(
                "| {name} | {factor:.1} | {:.2} | {} | {:.3} | {:.3} | {:?} | {:.3} | {} |",
                a.pad_distance(),
                a.emergency as i32,
                a.loss,
                a.soe,
                run.touchdown_speeds
                    .iter()
                    .map(|v| r(*v, 3))
                    .collect::<Vec<_>>(),
                run.min_soe_airborne,
                run.last.status
            );
            assert!(
                !run.last.crashed && run.plant_alarms.is_empty(),
                "{name} {factor}: {:?}",
                run.plant_alarms
            );
            assert!(
                run.touchdown_speeds
                    .iter()
                    .all(|&v| v < MAX_TOUCHDOWN_SPEED),
                "{name} {factor}: touchdown at {:?} m/s",
                run.touchdown_speeds
            );
            assert!(
                run.depleted_airborne_steps == 0 && run.min_soe_airborne > 0.0,
                "{name} {factor}: SOE {} in flight",
                run.min_soe_airborne
            );
            assert!(
                l.from() == 3,
                "{name} {factor}: landed from q = {}",
                l.from()
            );
            if a.pad_distance() > R_T_PAD {
                // Off the pad: an emergency landing straight down from where j was raised,
                // and the mission ends there.
                let j = run
                    .switches
                    .iter()
                    .find(|s| s.after.emergency && !s.before.emergency)
                    .expect("j raised before a landing off the pad");
                assert!(a.emergency, "{name} {factor}: off the pad without j");
                let drift = (a.p[0] - j.after.p[0]).hypot(a.p[1] - j.after.p[1]);
                assert!(drift < 0.3, "{name} {factor}: drifted {drift} m");
                assert_eq!(run.last.status, 2, "{name} {factor}");
            }
        }
    }
}
