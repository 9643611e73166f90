//! Plant-level tests of the Thevenin battery (`battery.model = 1`): energy bookkeeping in
//! hover, agreement with the standalone model, step-size independence, the voltage law,
//! recharge, serialization and the parameter checks.

use super::*;
use crate::battery::model::BatteryModel;
use crate::battery::thevenin::{TheveninBattery, TheveninParams};

const M: f64 = 0.8;
const G: f64 = 9.81;

fn thevenin_at(z: f64) -> PlantParams {
    PlantParams {
        init_pos: [0.0, 0.0, z],
        battery_model: BatteryModelKind::Thevenin,
        ..PlantParams::default()
    }
}

/// The altitude hold of the plant tests (PD on z, feed-forward 1/lambda).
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

fn u1(plant: &Plant) -> f64 {
    plant.battery().as_thevenin().unwrap().u1
}

#[test]
fn hover_energy_bookkeeping() {
    // Hover at 1.5 m for 300 s. The cells give OCV I = P + R0 I^2 + U_1^2 / R1 +
    // d/dt (C1 U_1^2 / 2): the delivered power plus the losses, integrated (trapezoids on
    // the 2 ms outputs), plus the energy left in C1, is the SOE drop times E_full; the
    // integral of I is the SOC drop times 3600 Q_c.
    let mut plant = Plant::new(thevenin_at(-1.5)).unwrap();
    let e_full = plant.battery().full_energy();
    let (r0, r1, c1) = (0.04, 0.025, 1300.0);
    let rates = |p: &Plant| {
        let o = p.outputs();
        let u = u1(p);
        let i = o.battery_current;
        (o.power + r0 * i * i + u * u / r1, i)
    };
    let h = 0.002;
    let mut prev = rates(&plant);
    let (mut energy, mut charge) = (0.0, 0.0);
    let mut ev = Vec::new();
    for _ in 0..150_000 {
        let inp = hover_inputs(&plant, -1.5);
        plant.step(&inp, h, &mut ev).unwrap();
        let now = rates(&plant);
        energy += 0.5 * h * (prev.0 + now.0);
        charge += 0.5 * h * (prev.1 + now.1);
        prev = now;
    }
    assert!(ev.is_empty(), "{ev:?}");
    let o = plant.outputs();
    assert!((o.pos.z + 1.5).abs() < 1e-3);
    let stored = 0.5 * c1 * u1(&plant).powi(2);
    let drawn = (1.0 - o.battery_soe) * e_full;
    assert!(drawn > 0.3 * e_full, "{drawn}");
    let rel = (energy + stored - drawn).abs() / drawn;
    assert!(rel < 1e-4, "{energy} + {stored} J vs {drawn} J ({rel:e})");
    let q = (1.0 - o.battery_soc) * 3600.0 * 1.5;
    assert!((charge - q).abs() < 1e-4 * q, "{charge} vs {q}");
    // The RC branch carries about the current through R1 (it lags a slowly rising I).
    assert!((u1(&plant) / (r1 * o.battery_current) - 1.0).abs() < 0.02);
    // Outputs: R0 is the circuit's, U_L = OCV - U_1 - R0 I.
    assert_eq!(o.battery_r0, r0);
    let ul = o.battery_ocv - u1(&plant) - r0 * o.battery_current;
    assert!((o.battery_voltage - ul).abs() < 1e-12);
}

#[test]
fn plant_battery_agrees_with_standalone_thevenin() {
    // Disarmed on the ground the plant draws the avionics power only: its battery follows
    // the standalone model stepped with that power, bit for bit.
    let mut plant = Plant::new(thevenin_at(0.0)).unwrap();
    let mut bat = TheveninBattery::new(TheveninParams::default(), 1.5, 1.0, 1.0).unwrap();
    let mut ev = Vec::new();
    for _ in 0..3000 {
        plant.step(&PlantInputs::default(), 0.002, &mut ev).unwrap();
        bat.integrate(5.0, 0.002, 1e-3).unwrap();
    }
    assert!(ev.is_empty());
    assert_eq!(plant.battery().as_thevenin(), Some(&bat));
    assert!(bat.u1 > 0.0 && bat.soc < 1.0);
}

#[test]
fn communication_step_independence_and_serialization() {
    let run = |h: f64| {
        let mut plant = Plant::new(PlantParams {
            battery: crate::battery::rint::RintParams {
                soe_init: 0.6,
                ..Default::default()
            },
            ..thevenin_at(-20.0)
        })
        .unwrap();
        let mut ev = Vec::new();
        // Inputs held over 20 ms pieces (a multiple of every h tried), alternating +-5%
        // thrust every 2 s.
        let per_piece = (0.02 / h).round() as usize;
        let mut inp = PlantInputs::default();
        for i in 0..(20.0 / h).round() as usize {
            if i % per_piece == 0 {
                inp = hover_inputs(&plant, -20.0);
                inp.thrust_cmd *= if (i as f64 * h) % 4.0 < 2.0 {
                    1.05
                } else {
                    0.95
                };
            }
            plant.step(&inp, h, &mut ev).unwrap();
        }
        plant
    };
    let a = run(0.002);
    for h in [0.004, 0.02] {
        assert_eq!(run(h).outputs(), a.outputs(), "h {h}");
    }
    let bytes = bincode::serialize(&a).unwrap();
    let b: Plant = bincode::deserialize(&bytes).unwrap();
    assert_eq!(a, b);
    b.validate_state().unwrap();
    // A Thevenin battery under parameters that say Rint is refused.
    let mut json: serde_json::Value = serde_json::to_value(&a).unwrap();
    json["params"]["battery_model"] = serde_json::json!("Rint");
    let forged: Plant = serde_json::from_value(json).unwrap();
    let e = forged.validate_state().unwrap_err();
    assert!(e.contains("battery.model"), "{e}");
}

#[test]
fn voltage_law_and_recharge() {
    let p = PlantParams {
        thrust_model: ThrustModelKind::Voltage,
        ..thevenin_at(0.0)
    };
    let mut plant = Plant::new(p.clone()).unwrap();
    let crate::battery::thrust_loss::ThrustLossModel::Voltage { u_full, .. } = *plant.loss_model()
    else {
        panic!()
    };
    // U_L_full: full, rested pack at the hover power 120.29758 W: OCV(1) = 16.8 V,
    // I = (16.8 - sqrt(16.8^2 - 0.16 P)) / 0.08 = 7.28700 A, U_L = 16.50852 V.
    assert!((u_full - 16.50852).abs() < 1e-5, "{u_full}");
    // Half full on the pad, disarmed, drawing 300 W of avionics: recharged after 10 s to
    // (SOC 1, U_1 0), then 6 s more of drain.
    let mut pad = Plant::new(PlantParams {
        power: PowerParams {
            avionics: 300.0,
            ..PowerParams::default()
        },
        battery: crate::battery::rint::RintParams {
            soe_init: 0.5,
            ..Default::default()
        },
        ..p
    })
    .unwrap();
    let mut ev = Vec::new();
    for _ in 0..8000 {
        pad.step(&PlantInputs::default(), 0.002, &mut ev).unwrap();
        if ev.is_empty() {
            let b = pad.battery().as_thevenin().unwrap();
            assert!(b.soc < 0.5 && b.u1 > 0.0);
        }
    }
    assert_eq!(ev, vec![PlantEvent::ChargeComplete { count: 1 }]);
    let b = pad.battery().as_thevenin().unwrap();
    let mut fresh = TheveninBattery::new(TheveninParams::default(), 1.5, 1.0, 1.0).unwrap();
    fresh.integrate(300.0, 6.0, 1e-3).unwrap();
    assert!(
        (b.soc - fresh.soc).abs() < 1e-12 && (b.u1 - fresh.u1).abs() < 1e-12,
        "{b:?} vs {fresh:?}"
    );
    // About 300 W / 16.5 V = 18 A for 6 s: 109 C of the 5400 C, SOC about 0.98.
    assert!(
        (0.975..0.985).contains(&b.soc) && b.u1 > 0.0,
        "{} {}",
        b.soc,
        b.u1
    );
    plant.step(&PlantInputs::default(), 0.002, &mut ev).unwrap();
}

#[test]
fn bad_thevenin_parameters_name_themselves() {
    let bad = |f: &dyn Fn(&mut PlantParams)| {
        let mut p = thevenin_at(0.0);
        f(&mut p);
        Plant::new(p).unwrap_err().to_string()
    };
    assert_eq!(
        bad(&|p| p.thevenin.r1 = 0.0),
        "battery.thevenin.R1 must be > 0, got 0"
    );
    assert!(bad(&|p| p.thevenin.c1 = 0.01).starts_with(
        "battery.thevenin.C1 gives the RC branch a time constant R1 C1 = 0.00025 s, below \
         step_max = 0.001 s"
    ));
    assert!(bad(&|p| p.thevenin.ocv_table[2].1 = 30.0).starts_with("battery.thevenin.ocv_table"));
    assert!(bad(&|p| p.battery.capacity_ah = -1.0).starts_with("battery.capacity"));
    // The Thevenin parameters are not checked with the Rint model (they are not used).
    let mut rint = PlantParams::default();
    rint.thevenin.r1 = 0.0;
    Plant::new(rint).unwrap();
    assert_eq!(
        BatteryModelKind::from_code(2).unwrap_err().to_string(),
        "battery.model must be one of 0 (rint), 1 (thevenin), got 2"
    );
    assert_eq!(BatteryModelKind::from_code(1).unwrap().code(), 1);
}
