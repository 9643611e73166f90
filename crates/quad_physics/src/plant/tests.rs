//! Plant-level tests: hover power, energy bookkeeping, step-size independence, ground,
//! charger, brownout/depletion, external battery, serialization.

use super::*;
use crate::battery::rint::{RintBattery, RintParams};
use nalgebra::Vector3;

const M: f64 = 0.8;
const G: f64 = 9.81;

fn params_at(z: f64) -> PlantParams {
    PlantParams {
        init_pos: [0.0, 0.0, z],
        ..PlantParams::default()
    }
}

/// A test-side altitude hold (PD on z, feed-forward 1/lambda from the plant's own
/// thrust_effectiveness output), level attitude.
fn hover_inputs(plant: &Plant, z_ref: f64) -> PlantInputs {
    let o = plant.outputs();
    let lam = o.thrust_effectiveness.max(0.05);
    let e = o.pos.z - z_ref;
    PlantInputs {
        thrust_cmd: M * (G + 4.0 * e + 4.0 * o.vel.z) / lam,
        armed: true,
        ..PlantInputs::default()
    }
}

fn run(plant: &mut Plant, inputs: &PlantInputs, h: f64, steps: usize) -> Vec<PlantEvent> {
    let mut ev = Vec::new();
    for _ in 0..steps {
        plant.step(inputs, h, &mut ev).unwrap();
    }
    ev
}

fn assert_finite(o: &PlantOutputs) {
    let v = [
        o.pos.x,
        o.pos.y,
        o.pos.z,
        o.vel.x,
        o.vel.y,
        o.vel.z,
        o.att[0],
        o.att[1],
        o.att[2],
        o.att[3],
        o.omega.x,
        o.thrust,
        o.thrust_effectiveness,
        o.thrust_loss,
        o.power,
        o.battery_soe,
        o.battery_soc,
        o.battery_voltage,
        o.battery_ocv,
        o.battery_current,
        o.battery_r0,
    ];
    assert!(v.iter().all(|x| x.is_finite()), "{o:?}");
}

#[test]
fn initial_state_and_hover_power_at_defaults() {
    let mut p = Plant::new(PlantParams::default()).unwrap();
    let o = p.outputs();
    assert_eq!(o.pos, Vector3::zeros());
    assert_eq!(o.att, [1.0, 0.0, 0.0, 0.0]);
    assert!(o.on_ground && !o.crashed && !o.charge_complete && o.charge_count == 0);
    assert_eq!(o.battery_soe, 1.0);
    // Disarmed: avionics only.
    assert_eq!(o.power, 5.0);
    // Armed at exactly the hover thrust on the ground (lambda = 1 at SOE 1): the net force
    // is zero, the vehicle stays down, and the demand is the hover power by hand
    // (see power::tests::hover_power_by_hand): 120.29758 W.
    assert!(o.thrust_loss.abs() < 1e-12);
    let inp = PlantInputs {
        thrust_cmd: M * G,
        armed: true,
        ..PlantInputs::default()
    };
    run(&mut p, &inp, 0.002, 1);
    let o = p.outputs();
    assert!(o.on_ground);
    // After one 2 ms step the SOE is a hair below 1 and lambda a hair below 1: in still air
    // both P_i and P_0 scale with T^1.5, so P = 115.29758 (T / 7.848)^1.5 + 5.
    assert!(o.thrust < M * G && o.thrust > 0.999 * M * G);
    let expected = 115.29758 * (o.thrust / 7.848).powf(1.5) + 5.0;
    assert!(
        (o.power - expected).abs() < 1e-4,
        "{} vs {expected}",
        o.power
    );
    // eq. (8) identity on the outputs: U_L I_L = P.
    assert!((o.battery_voltage * o.battery_current - o.power).abs() < 1e-9 * o.power);
    assert!((o.battery_voltage - (o.battery_ocv - o.battery_current * o.battery_r0)).abs() < 1e-12);
}

#[test]
fn hover_discharge_energy_bookkeeping_and_endurance() {
    // Hover at 1.5 m until the true thrust loss reaches 30%; integrate P + I^2 R0
    // (trapezoid on the 2 ms outputs) and compare with the SOE drop times E_crit.
    let mut p = Plant::new(params_at(-1.5)).unwrap();
    let e_crit = p.params().battery.energy_j();
    let h = 0.002;
    let ptot = |o: &PlantOutputs| o.power + o.battery_current.powi(2) * o.battery_r0;
    let mut prev = ptot(&p.outputs());
    let (mut energy, mut t) = (0.0, 0.0);
    let (mut t20, mut t30) = (None, None);
    let mut ev = Vec::new();
    let mut max_alt_err: f64 = 0.0;
    while t < 900.0 && t30.is_none() {
        let inp = hover_inputs(&p, -1.5);
        p.step(&inp, h, &mut ev).unwrap();
        t += h;
        let o = p.outputs();
        assert!(o.battery_r0 >= 0.04);
        let now = ptot(&o);
        energy += 0.5 * h * (prev + now);
        prev = now;
        if t > 5.0 {
            max_alt_err = max_alt_err.max((o.pos.z + 1.5).abs());
        }
        if t20.is_none() && o.thrust_loss >= 0.2 {
            t20 = Some(t);
        }
        if o.thrust_loss >= 0.3 {
            t30 = Some(t);
        }
    }
    let o = p.outputs();
    assert!(ev.is_empty(), "{ev:?}");
    let expected = (1.0 - o.battery_soe) * e_crit;
    let rel = (energy - expected).abs() / expected;
    assert!(
        rel < 1e-3,
        "energy {energy} J vs SOE drop {expected} J ({rel:e})"
    );
    let t30 = t30.expect("loss reaches 30%");
    let t20 = t20.unwrap();
    println!(
        "hover endurance: loss 20% at {t20:.1} s, 30% at {t30:.1} s (SOE {:.4}), power {:.2} W, \
         altitude error {max_alt_err:.2e} m, energy rel. error {rel:.2e}",
        o.battery_soe, o.power
    );
    // About 10 minutes of hover on the 4S 1500 mAh pack.
    assert!((540.0..=720.0).contains(&t30), "{t30}");
    assert!(max_alt_err < 1e-3);
}

/// The 60 s open-loop scenario of the step-size test: hover thrust for the initial SOE,
/// a piecewise-constant rate and wind sequence changing every 0.5 s.
fn open_loop(t: f64, thrust: f64) -> PlantInputs {
    let k = (t / 0.5 + 1e-9).floor() as i64;
    let r = match k % 4 {
        0 => 0.2,
        1 => -0.2,
        2 => -0.2,
        _ => 0.2,
    };
    PlantInputs {
        thrust_cmd: thrust * if k % 6 < 3 { 1.0 } else { 1.01 },
        omega_cmd: Vector3::new(r, -0.5 * r, 0.1),
        armed: true,
        wind_force: Vector3::new(0.05, -0.02 * (k % 3) as f64, 0.0),
        ..PlantInputs::default()
    }
}

fn run_open_loop(h: f64, p: &PlantParams) -> Plant {
    let mut plant = Plant::new(p.clone()).unwrap();
    let lam = plant.outputs().thrust_effectiveness;
    let thrust = M * G / lam;
    let n = (60.0 / h).round() as usize;
    let mut ev = Vec::new();
    for i in 0..n {
        let t = i as f64 * h;
        plant.step(&open_loop(t, thrust), h, &mut ev).unwrap();
    }
    assert!(ev.is_empty(), "{ev:?}");
    plant
}

#[test]
fn communication_step_independence() {
    // 60 s in the air from 300 m, SOE 0.6, no R0 noise (with noise, different internal
    // step sizes draw different dW and legitimately differ).
    let p = PlantParams {
        init_pos: [0.0, 0.0, -300.0],
        battery: RintParams {
            soe_init: 0.6,
            r0_sigma: 0.0,
            ..RintParams::default()
        },
        ..PlantParams::default()
    };
    let a = run_open_loop(0.001, &p);
    let oa = a.outputs();
    // Multiples of step_max run the very same internal steps, bit for bit (the expansion
    // references move only at internal steps, wherever the communication points fall).
    for h in [0.002, 0.004, 0.02] {
        let o = run_open_loop(h, &p).outputs();
        assert_eq!(o, oa, "h {h}");
    }
    // Other step sizes use other internal steps (2.5 ms -> 3 x 0.833 ms, 0.5 ms -> 1 x
    // 0.5 ms): agreement to RK4 accuracy, bound 1e-6 m and 1e-6 m/s after 60 s.
    for h in [0.0025, 0.0005] {
        let o = run_open_loop(h, &p).outputs();
        let dp = (o.pos - oa.pos).norm();
        let dv = (o.vel - oa.vel).norm();
        println!("h = {h}: |dp| = {dp:.3e} m, |dv| = {dv:.3e} m/s");
        assert!(dp <= 1e-6 && dv <= 1e-6, "h {h}: {dp:e} {dv:e}");
        assert!((o.battery_soe - oa.battery_soe).abs() <= 1e-10);
    }
    // The scenario really moves: tilts, drifts and sinks.
    assert!(oa.pos.xy().norm() > 1.0, "{:?}", oa.pos);
    assert!((oa.pos.z + 300.0).abs() > 1.0, "{:?}", oa.pos);
}

#[test]
fn ground_cannot_be_penetrated_and_fast_touchdown_crashes() {
    // Disarmed at 2 m: free fall, touchdown at sqrt(2 g 2) = 6.26 m/s > 1 m/s: a crash.
    let mut p = Plant::new(params_at(-2.0)).unwrap();
    let mut ev = Vec::new();
    for _ in 0..1000 {
        p.step(&PlantInputs::default(), 0.002, &mut ev).unwrap();
        assert!(p.outputs().pos.z <= 0.0);
    }
    let o = p.outputs();
    assert!(o.on_ground && o.crashed);
    assert_eq!(o.pos.z, 0.0);
    assert_eq!(o.vel, Vector3::zeros());
    assert_eq!(ev.len(), 1, "{ev:?}");
    match ev[0] {
        PlantEvent::Crash { speed, cause } => {
            assert_eq!(cause, CrashCause::TouchdownSpeed);
            assert!((speed - (2.0f64 * G * 2.0).sqrt()).abs() < 0.02, "{speed}");
        }
        e => panic!("{e:?}"),
    }
    // The vehicle stays down even at full thrust.
    let inp = PlantInputs {
        thrust_cmd: 16.0,
        armed: true,
        ..PlantInputs::default()
    };
    let ev = run(&mut p, &inp, 0.002, 500);
    assert!(ev.is_empty());
    let o = p.outputs();
    assert!(o.on_ground && o.crashed && o.pos.z == 0.0 && o.thrust == 0.0);
}

#[test]
fn gentle_landing_is_not_a_crash_and_rests_on_the_ground() {
    // From 1 m with 97% of the hover thrust: a = 0.03 g, touchdown at
    // sqrt(2 * 0.2943 * 1) = 0.767 m/s < 1 m/s.
    let mut p = Plant::new(params_at(-1.0)).unwrap();
    let lam = p.outputs().thrust_effectiveness;
    let inp = PlantInputs {
        thrust_cmd: 0.97 * M * G / lam,
        armed: true,
        ..PlantInputs::default()
    };
    let mut ev = Vec::new();
    for _ in 0..2000 {
        p.step(&inp, 0.002, &mut ev).unwrap();
        assert!(p.outputs().pos.z <= 0.0);
    }
    let o = p.outputs();
    assert!(o.on_ground && !o.crashed, "{ev:?}");
    assert_eq!(o.vel, Vector3::zeros());
    assert_eq!(o.pos.z, 0.0);
    assert_eq!(ev.len(), 1);
    let PlantEvent::Touchdown { speed } = ev[0] else {
        panic!("{ev:?}")
    };
    // The loss rises a little during the 2.6 s descent, so slightly faster than 0.767.
    assert!(speed > 0.7 && speed < 0.85, "{speed}");
    // Lift-off again with more thrust than weight.
    let up = PlantInputs {
        thrust_cmd: 1.2 * M * G / lam,
        armed: true,
        ..PlantInputs::default()
    };
    let ev = run(&mut p, &up, 0.002, 100);
    assert_eq!(ev, vec![PlantEvent::Liftoff]);
    assert!(!p.outputs().on_ground && p.outputs().pos.z < 0.0);
}

#[test]
fn depleted_battery_in_flight_falls_and_crashes_without_nan() {
    // thrust_max 50 N so that the hover holds through the collapse of lambda (loss 0.8 at
    // SOE 0) until the battery is empty; with the default 16 N the vehicle would sink and
    // crash (too fast) before depletion.
    let p = PlantParams {
        init_pos: [0.0, 0.0, -3.0],
        thrust_max: 50.0,
        battery: RintParams {
            soe_init: 0.002,
            ..RintParams::default()
        },
        ..PlantParams::default()
    };
    let mut plant = Plant::new(p).unwrap();
    let mut ev = Vec::new();
    for _ in 0..5000 {
        let inp = hover_inputs(&plant, -3.0);
        plant.step(&inp, 0.002, &mut ev).unwrap();
        assert_finite(&plant.outputs());
    }
    let o = plant.outputs();
    assert!(o.crashed && o.on_ground);
    assert_eq!(o.battery_soe, 0.0);
    assert_eq!(
        (o.thrust, o.battery_current, o.battery_voltage),
        (0.0, 0.0, 0.0)
    );
    let kinds: Vec<_> = ev.iter().map(std::mem::discriminant).collect();
    assert!(matches!(ev[0], PlantEvent::Depleted { airborne: true, .. }));
    assert!(ev.iter().any(|e| matches!(
        e,
        PlantEvent::Crash {
            cause: CrashCause::DepletedInFlight,
            ..
        }
    )));
    // Depleted reported once.
    assert_eq!(
        kinds.iter().filter(|k| **k == kinds[0]).count(),
        1,
        "{ev:?}"
    );
}

#[test]
fn brownout_limits_power_reports_once_and_never_nan() {
    // R0 = 0.6 Ohm: maximum power at full charge 16.8^2 / 2.4 = 117.6 W, below the demand
    // at 8.5 N (~131 W). The brownout cuts the thrust to what 117.6 W can lift, about
    // 7.7 N < weight, so the vehicle stays on the ground and the brownout persists: one
    // event.
    let p = PlantParams {
        battery: RintParams {
            r0_init: 0.6,
            ..RintParams::default()
        },
        ..PlantParams::default()
    };
    let mut plant = Plant::new(p).unwrap();
    let inp = PlantInputs {
        thrust_cmd: 8.5,
        armed: true,
        ..PlantInputs::default()
    };
    let ev = run(&mut plant, &inp, 0.002, 2500);
    let a = *plant.algebraic_outputs();
    let o = plant.outputs();
    assert_finite(&o);
    assert!(a.electrical.limited && a.brownout);
    let u = o.battery_ocv;
    assert!((a.electrical.power_delivered - u * u / (4.0 * o.battery_r0)).abs() < 1e-9);
    assert!(o.power > a.electrical.power_delivered);
    assert!(o.on_ground && o.thrust < M * G);
    assert!((o.thrust - 8.5 * o.thrust_effectiveness).abs() < 1e-12);
    let n_brownout = ev
        .iter()
        .filter(|e| matches!(e, PlantEvent::Brownout { .. }))
        .count();
    assert_eq!(n_brownout, 1, "{ev:?}");
    // Enormous demand in the air: still finite.
    let mut plant = Plant::new(PlantParams {
        init_pos: [0.0, 0.0, -100.0],
        battery: RintParams {
            r0_init: 5.0,
            ..RintParams::default()
        },
        ..PlantParams::default()
    })
    .unwrap();
    let inp = PlantInputs {
        thrust_cmd: 1e9,
        armed: true,
        omega_cmd: Vector3::new(3.0, -2.0, 1.0),
        ..PlantInputs::default()
    };
    let ev = run(&mut plant, &inp, 0.01, 300);
    assert_finite(&plant.outputs());
    assert!(matches!(ev[0], PlantEvent::ThrustSaturated { limit, .. } if limit == 16.0));
}

#[test]
fn thrust_saturation_is_reported_once_per_episode() {
    let mut plant = Plant::new(params_at(-50.0)).unwrap();
    let hi = PlantInputs {
        thrust_cmd: 40.0,
        armed: true,
        ..PlantInputs::default()
    };
    let ev = run(&mut plant, &hi, 0.002, 10);
    assert_eq!(
        ev,
        vec![PlantEvent::ThrustSaturated {
            commanded: 40.0,
            limit: 16.0
        }]
    );
    let o = plant.outputs();
    assert!((o.thrust - 16.0 * o.thrust_effectiveness).abs() < 1e-12);
    let ok = PlantInputs {
        thrust_cmd: 8.0,
        ..hi
    };
    assert!(run(&mut plant, &ok, 0.002, 3).is_empty());
    let neg = PlantInputs {
        thrust_cmd: -1.0,
        ..hi
    };
    let ev = run(&mut plant, &neg, 0.002, 3);
    assert_eq!(ev.len(), 1);
    assert_eq!(plant.outputs().thrust, 0.0);
    // Disarmed: no thrust whatever the command, no saturation event.
    let off = PlantInputs { armed: false, ..hi };
    assert!(run(&mut plant, &off, 0.002, 3).is_empty());
    assert_eq!(plant.outputs().thrust, 0.0);
}

#[test]
fn charger_charges_only_disarmed_on_the_pad() {
    let half = RintParams {
        soe_init: 0.5,
        ..RintParams::default()
    };
    let p = PlantParams {
        battery: half.clone(),
        ..PlantParams::default()
    };
    let mut plant = Plant::new(p.clone()).unwrap();
    let idle = PlantInputs::default();
    // 9.9 s: not yet.
    let ev = run(&mut plant, &idle, 0.01, 990);
    assert!(ev.is_empty());
    assert!(!plant.outputs().charge_complete && plant.outputs().battery_soe < 0.5);
    // 10 s: charged.
    let ev = run(&mut plant, &idle, 0.01, 11);
    assert_eq!(ev, vec![PlantEvent::ChargeComplete { count: 1 }]);
    let o = plant.outputs();
    assert!(o.charge_complete && o.charge_count == 1);
    assert!(o.battery_soe > 0.9999 && o.battery_soc > 0.9999);
    assert!((o.battery_r0 - 0.04).abs() < 1e-3);
    // Stays complete on the pad, no second charge.
    assert!(run(&mut plant, &idle, 0.01, 2000).is_empty());
    assert!(plant.outputs().charge_complete && plant.outputs().charge_count == 1);
    // Arming on the pad without lifting off keeps it; take-off clears it.
    let armed_idle = PlantInputs {
        armed: true,
        thrust_cmd: 1.0,
        ..idle
    };
    run(&mut plant, &armed_idle, 0.01, 10);
    assert!(plant.outputs().charge_complete);
    let up = PlantInputs {
        armed: true,
        thrust_cmd: 10.0,
        ..idle
    };
    let ev = run(&mut plant, &up, 0.01, 10);
    assert!(ev.contains(&PlantEvent::Liftoff));
    assert!(!plant.outputs().charge_complete && plant.outputs().charge_count == 1);

    // Armed on the pad: no charging.
    let mut plant = Plant::new(p.clone()).unwrap();
    run(&mut plant, &armed_idle, 0.01, 1500);
    assert!(!plant.outputs().charge_complete);
    // Outside the pad (0.31 m away, radius 0.3): never.
    let mut plant = Plant::new(PlantParams {
        init_pos: [0.31, 0.0, 0.0],
        ..p.clone()
    })
    .unwrap();
    run(&mut plant, &idle, 0.01, 3000);
    let o = plant.outputs();
    assert!(!o.charge_complete && o.charge_count == 0 && o.battery_soe < 0.5);
    // Just inside: yes.
    let mut plant = Plant::new(PlantParams {
        init_pos: [0.2, -0.2, 0.0],
        ..p
    })
    .unwrap();
    run(&mut plant, &idle, 0.01, 1001);
    assert_eq!(plant.outputs().charge_count, 1);
}

#[test]
fn plant_battery_agrees_with_standalone_battery() {
    // Disarmed on the ground the plant draws the avionics power only: its internal battery
    // must follow the standalone RintBattery stepped with that power, bit for bit.
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    let mut bat = RintBattery::new(RintParams::default()).unwrap();
    let idle = PlantInputs::default();
    let mut ev = Vec::new();
    for _ in 0..3000 {
        plant.step(&idle, 0.002, &mut ev).unwrap();
        bat.step(5.0, 0.002, 1e-3).unwrap();
    }
    // Charging would restore the plant's battery after 10 s on the pad: compare before.
    assert!(ev.is_empty());
    assert_eq!(plant.battery(), &bat);
}

#[test]
fn rng_reproducible_and_r0_never_below_init() {
    let p = PlantParams {
        init_pos: [0.0, 0.0, -2.0],
        battery: RintParams {
            r0_sigma: 2e-3,
            ..RintParams::default()
        },
        ..PlantParams::default()
    };
    let sim = |p: &PlantParams| {
        let mut plant = Plant::new(p.clone()).unwrap();
        let mut ev = Vec::new();
        for _ in 0..2000 {
            let inp = hover_inputs(&plant, -2.0);
            plant.step(&inp, 0.002, &mut ev).unwrap();
            assert!(plant.outputs().battery_r0 >= p.battery.r0_init);
        }
        plant
    };
    let a = sim(&p);
    let b = sim(&p);
    assert_eq!(a, b);
    let mut p2 = p.clone();
    p2.battery.seed = 99;
    let c = sim(&p2);
    assert_ne!(a.outputs().battery_r0, c.outputs().battery_r0);
}

#[test]
fn serialization_round_trip_continues_bit_identically() {
    let mut a = Plant::new(params_at(-1.5)).unwrap();
    let mut ev = Vec::new();
    for _ in 0..1500 {
        let inp = hover_inputs(&a, -1.0);
        a.step(&inp, 0.002, &mut ev).unwrap();
    }
    let cont = |p: &mut Plant| {
        let mut ev = Vec::new();
        for _ in 0..1500 {
            let inp = hover_inputs(p, -1.0);
            p.step(&inp, 0.002, &mut ev).unwrap();
        }
        ev
    };
    // Binary (what the FMU state uses): exact.
    let bytes = bincode::serialize(&a).unwrap();
    let mut b: Plant = bincode::deserialize(&bytes).unwrap();
    assert_eq!(a, b);
    // serde_json: serde_json without its `float_roundtrip` feature may parse a float one
    // ulp off; compare the JSON texts instead (identical serialization of identical
    // states) and the continuation after a JSON round trip to 1e-12.
    let json = serde_json::to_string(&a).unwrap();
    let mut c: Plant = serde_json::from_str(&json).unwrap();
    let mut a2 = a.clone();
    let ea = cont(&mut a);
    let eb = cont(&mut b);
    assert_eq!(a, b);
    assert_eq!(ea, eb);
    cont(&mut c);
    cont(&mut a2);
    assert_eq!(a2, a);
    let (oa, oc) = (a.outputs(), c.outputs());
    assert!((oa.pos - oc.pos).norm() < 1e-12);
    assert!((oa.battery_soe - oc.battery_soe).abs() < 1e-12);
    assert_eq!(
        serde_json::to_string(&a2).unwrap(),
        serde_json::to_string(&a).unwrap()
    );
}

#[test]
fn external_battery_mode() {
    let p = PlantParams {
        init_pos: [0.0, 0.0, -10.0],
        battery_source: BatterySource::External,
        ..PlantParams::default()
    };
    let mut plant = Plant::new(p.clone()).unwrap();
    let internal_before = plant.battery().clone();
    // No measurement yet (fmpy's first Jacobi step): no power, event once, no NaN.
    let zero = PlantInputs {
        thrust_cmd: 8.0,
        armed: true,
        ext_voltage: 0.0,
        ext_soe: 0.0,
        ..PlantInputs::default()
    };
    let ev = run(&mut plant, &zero, 0.002, 5);
    assert_eq!(ev, vec![PlantEvent::NoExternalVoltage { voltage: 0.0 }]);
    let o = plant.outputs();
    assert_finite(&o);
    assert_eq!(o.thrust, 0.0);
    assert!(o.power > 5.0); // the demand the external battery must deliver
                            // A voltage arrives: thrust with the SOE-spline loss at ext_soe 0.5 (15%).
    let live = PlantInputs {
        ext_voltage: 15.5,
        ext_soe: 0.5,
        ..zero
    };
    let ev = run(&mut plant, &live, 0.002, 5);
    assert!(ev.is_empty());
    let o = plant.outputs();
    assert!((o.thrust_loss - 0.15).abs() < 1e-12);
    assert!((o.thrust - 8.0 * 0.85).abs() < 1e-12);
    assert_eq!((o.battery_voltage, o.battery_soe), (15.5, 0.5));
    assert!((o.battery_current * 15.5 - o.power).abs() < 1e-9);
    assert_eq!(plant.battery(), &internal_before);
    // Negative voltage is also "no measurement".
    let ev = run(
        &mut plant,
        &PlantInputs {
            ext_voltage: -3.0,
            ..live
        },
        0.002,
        2,
    );
    assert_eq!(ev, vec![PlantEvent::NoExternalVoltage { voltage: -3.0 }]);
    assert_finite(&plant.outputs());

    // Coupled in a loop with a standalone battery (Gauss-Seidel, 2 ms): hover at 10 m.
    let mut plant = Plant::new(p).unwrap();
    let mut bat = RintBattery::new(RintParams::default()).unwrap();
    let mut ev = Vec::new();
    let mut e = bat.electrical(0.0);
    for _ in 0..5000 {
        let mut inp = hover_inputs(&plant, -10.0);
        inp.ext_voltage = e.voltage;
        inp.ext_soe = bat.soe;
        plant.step(&inp, 0.002, &mut ev).unwrap();
        e = bat
            .step(plant.outputs().power, 0.002, 1e-3)
            .unwrap()
            .electrical;
    }
    let o = plant.outputs();
    assert!((o.pos.z + 10.0).abs() < 1e-3, "{:?}", o.pos);
    assert!(bat.soe < 1.0 && bat.soe > 0.95);
    assert!((o.power - 120.3).abs() < 1.0, "{}", o.power);
}

#[test]
fn voltage_thrust_model_solves_its_algebraic_loop() {
    let p = PlantParams {
        init_pos: [0.0, 0.0, -5.0],
        thrust_model: ThrustModelKind::Voltage,
        thrust_k_u: 1.0,
        battery: RintParams {
            soe_init: 0.3,
            ..RintParams::default()
        },
        ..PlantParams::default()
    };
    let mut plant = Plant::new(p).unwrap();
    let crate::battery::thrust_loss::ThrustLossModel::Voltage { k_u, u_full } = *plant.loss_model()
    else {
        panic!()
    };
    // U_L at the hover power 120.29758 W of a full pack: U_oc = 16.799891,
    // I = (U_oc - sqrt(U_oc^2 - 0.16 P)) / 0.08 = 7.28727 A, U_L = 16.50841 V.
    assert!((u_full - 16.50841).abs() < 1e-5, "{u_full}");
    let mut ev = Vec::new();
    for _ in 0..500 {
        let inp = hover_inputs(&plant, -5.0);
        plant.step(&inp, 0.002, &mut ev).unwrap();
    }
    let o = plant.outputs();
    // Consistency of the loop: the reported loss is the law at the reported voltage,
    // and that voltage is the Rint voltage at the reported power.
    assert!((o.thrust_loss - k_u * (1.0 - o.battery_voltage / u_full)).abs() < 1e-10);
    let e = plant.battery().electrical(o.power);
    assert!((e.voltage - o.battery_voltage).abs() < 1e-12);
    assert!(
        o.thrust_loss > 0.05 && o.thrust_loss < 0.2,
        "{}",
        o.thrust_loss
    );
    assert!((o.pos.z + 5.0).abs() < 1e-2);
    // Invalid u_full parameter.
    let bad = PlantParams {
        thrust_model: ThrustModelKind::Voltage,
        battery: RintParams {
            r0_init: 5.0,
            ..RintParams::default()
        },
        ..PlantParams::default()
    };
    assert!(Plant::new(bad)
        .unwrap_err()
        .to_string()
        .contains("battery.r0_init"));
}

#[test]
fn rate_lag_follows_a_first_order_response() {
    let p = PlantParams {
        init_pos: [0.0, 0.0, -50.0],
        rate_time_constant: 0.05,
        ..PlantParams::default()
    };
    let mut plant = Plant::new(p).unwrap();
    let inp = PlantInputs {
        thrust_cmd: M * G,
        armed: true,
        omega_cmd: Vector3::new(0.0, 0.0, 1.0),
        ..PlantInputs::default()
    };
    run(&mut plant, &inp, 0.001, 50); // one time constant
    let w = plant.outputs().omega.z;
    assert!((w - (1.0 - (-1.0f64).exp())).abs() < 1e-9, "{w}");
    // Without the lag the rate is the command at once.
    let mut plant = Plant::new(params_at(-50.0)).unwrap();
    run(&mut plant, &inp, 0.001, 1);
    assert_eq!(plant.outputs().omega.z, 1.0);
}

#[test]
fn bad_steps_and_inputs_are_refused_with_names() {
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    let before = plant.clone();
    let mut ev = Vec::new();
    let inp = PlantInputs::default();
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = plant.step(&inp, h, &mut ev).unwrap_err();
        assert!(e.to_string().contains("step size"), "{e}");
    }
    let e = plant.step(&inp, 1e5, &mut ev).unwrap_err().to_string();
    assert!(e.contains("10000000") && e.contains("step_max"), "{e}");
    let mut nan = inp;
    nan.wind_force.y = f64::NAN;
    let e = plant.step(&nan, 0.002, &mut ev).unwrap_err().to_string();
    assert_eq!(e, "input wind_force.y must be finite, got NaN");
    let mut inf = inp;
    inf.thrust_cmd = f64::INFINITY;
    assert!(plant
        .step(&inf, 0.002, &mut ev)
        .unwrap_err()
        .to_string()
        .contains("thrust_cmd"));
    assert_eq!(plant, before);
    assert!(ev.is_empty());
    let e = Plant::new(PlantParams {
        loss_table: vec![(0.0, 0.5), (1.0, 0.0)],
        ..PlantParams::default()
    })
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("thrust.loss_table"), "{e}");
}

#[test]
fn anchored_expansions_give_the_formulas_along_a_flight() {
    // The stages evaluate the density and U_oc by expansions about references carried in the
    // state; the outputs (evaluated the same way) must be the formulas to rounding all along
    // a flight that sinks by metres and drains the battery at 20x, recharge-free.
    use super::atmosphere::density;
    use super::power::power;
    use super::rigid_body::body_z_axis;
    let p = PlantParams {
        init_pos: [0.0, 0.0, -300.0],
        battery: RintParams {
            soe_init: 0.9,
            discharge_factor: 20.0,
            ..RintParams::default()
        },
        ..PlantParams::default()
    };
    let mut plant = Plant::new(p.clone()).unwrap();
    let thrust = M * G / plant.outputs().thrust_effectiveness;
    let (z0, soe0) = (plant.outputs().pos.z, plant.outputs().battery_soe);
    let mut ev = Vec::new();
    let (mut worst_ocv, mut worst_power) = (0.0f64, 0.0f64);
    for i in 0..10_000 {
        plant
            .step(&open_loop(i as f64 * 0.002, thrust), 0.002, &mut ev)
            .unwrap();
        let o = plant.outputs();
        let ocv = p.battery.ocv(o.battery_soe);
        worst_ocv = worst_ocv.max(((o.battery_ocv - ocv) / ocv).abs());
        let up = -body_z_axis(&o.att);
        let exact = power(&p.power, o.thrust, density(-o.pos.z), &o.vel, &up).total;
        worst_power = worst_power.max(((o.power - exact) / exact).abs());
    }
    let o = plant.outputs();
    assert!(
        (o.pos.z - z0).abs() > 2.0,
        "the altitude must move: {}",
        o.pos.z
    );
    assert!(
        soe0 - o.battery_soe > 0.05,
        "the SOE must move: {}",
        o.battery_soe
    );
    // U_oc: rounding only, a few ulp. Power: the density within 10 EPSILON (see
    // atmosphere), of which P_i ~ rho^-1/2 takes half, and the induced-velocity iteration,
    // accurate to 1e-14 (1 + |u|) in u (P_i ~ u, u ~ 8 m/s): 1.2e-14 + 1.1e-15.
    assert!(worst_ocv <= 4.0 * f64::EPSILON, "U_oc off by {worst_ocv:e}");
    assert!(worst_power <= 1.4e-14, "power off by {worst_power:e}");

    // A restored state whose reference does not match its own formula is refused.
    let mut json: serde_json::Value = serde_json::to_value(&plant).unwrap();
    let rho0 = &mut json["anchor"]["rho"]["rho0"];
    *rho0 = serde_json::json!(rho0.as_f64().unwrap() * 1.001);
    let tampered: Plant = serde_json::from_value(json).unwrap();
    let e = tampered.validate_state().unwrap_err();
    assert!(e.contains("reference"), "{e}");
    plant.validate_state().unwrap();
}
