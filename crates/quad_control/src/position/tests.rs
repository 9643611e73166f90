//! Closed-loop tests of the position controllers with the point-mass harness.
//! Run with `--nocapture` to see the measured figures.

use super::*;
use crate::harness::{simulate, Sim};

const M: f64 = 0.8;
const G: f64 = 9.81;

fn ctl(kind: ControllerKind) -> PositionController {
    PositionController::new(
        kind,
        M,
        G,
        PositionGains::default(),
        AdaptiveParams::default(),
    )
    .unwrap()
}

/// True lost thrust in hover at effectiveness `lambda`.
fn theta_true(lambda: f64) -> f64 {
    M * G * (1.0 / lambda - 1.0)
}

fn ramp(t: f64) -> f64 {
    // 1 -> 0.8 linearly over [5, 305] s.
    1.0 - 0.2 * ((t - 5.0) / 300.0).clamp(0.0, 1.0)
}

#[test]
fn defaults_build_and_solve_lyapunov() {
    for kind in ControllerKind::ALL {
        let c = ctl(kind);
        if kind.is_adaptive() {
            let p = c.lyapunov_p();
            assert!(p.cholesky().is_some());
            let a = match kind {
                ControllerKind::Mrac => *c.a_ref(),
                ControllerKind::Cmrac => {
                    c.a_ref() - Matrix6::from_diagonal(&c.adaptive_params().cmrac_l)
                }
                _ => -Matrix6::from_diagonal(&c.adaptive_params().pmrac_k_pr),
            };
            let q = Matrix6::from_diagonal(&c.adaptive_params().q_weight);
            assert!((p * a + a.transpose() * p + q).abs().max() < 1e-10);
        }
        assert_eq!(c.theta_hat(), 0.0);
    }
    // PMRAC: P_pr = Q / (2 k_pr).
    let c = ctl(ControllerKind::Pmrac);
    assert!((c.lyapunov_p()[(3, 3)] - 1.0 / 20.0).abs() < 1e-14);
}

#[test]
fn invalid_parameters_are_named() {
    let name_of = |r: Result<PositionController, ControlError>| match r.unwrap_err() {
        ControlError::Param(e) => e.name,
        ControlError::Lyapunov { name, .. } => name,
    };
    let mk = |kind, gains: PositionGains, ad: AdaptiveParams| {
        PositionController::new(kind, M, G, gains, ad)
    };
    let d = PositionGains::default;
    let a = AdaptiveParams::default;
    let mut g = d();
    g.kp.z = -1.0;
    assert_eq!(name_of(mk(ControllerKind::Mrac, g, a())), "kp.z");
    let mut g = d();
    g.kv.x = 0.0;
    assert_eq!(name_of(mk(ControllerKind::Pd, g, a())), "kv.xy");
    let mut g = d();
    g.kp.y = f64::NAN;
    assert_eq!(name_of(mk(ControllerKind::Pmrac, g, a())), "kp.xy");
    let mut g = d();
    g.ki.z = 100.0; // kv kp = 50 < m ki = 80
    assert_eq!(name_of(mk(ControllerKind::Pid, g.clone(), a())), "ki.z");
    assert!(mk(ControllerKind::Pd, g, a()).is_ok(), "ki unused by PD");
    let mut ad = a();
    ad.pmrac_k_pr[4] = 0.0;
    assert_eq!(
        name_of(mk(ControllerKind::Pmrac, d(), ad.clone())),
        "pmrac.k_pr"
    );
    ad.pmrac_k_pr[4] = -3.0;
    assert_eq!(name_of(mk(ControllerKind::Pmrac, d(), ad)), "pmrac.k_pr");
    let mut ad = a();
    ad.cmrac_l[0] = -1.0;
    assert_eq!(name_of(mk(ControllerKind::Cmrac, d(), ad)), "cmrac.l");
    let mut ad = a();
    ad.theta_max = -1.0;
    assert_eq!(name_of(mk(ControllerKind::Mrac, d(), ad)), "theta_max");
    let mut ad = a();
    ad.theta_init = 100.0;
    assert_eq!(name_of(mk(ControllerKind::Mrac, d(), ad)), "theta_init");
    let mut ad = a();
    ad.q_weight[2] = 0.0;
    assert_eq!(name_of(mk(ControllerKind::Mrac, d(), ad)), "q_weight");
    let mut ad = a();
    ad.gamma_theta = f64::INFINITY;
    assert_eq!(name_of(mk(ControllerKind::Pmrac, d(), ad)), "gamma_theta");
    assert_eq!(
        name_of(PositionController::new(
            ControllerKind::Pd,
            0.0,
            G,
            d(),
            a()
        )),
        "mass"
    );
    // The message is readable and names the parameter.
    let mut g = d();
    g.kp.z = -1.0;
    let msg = mk(ControllerKind::Mrac, g, a()).unwrap_err().to_string();
    assert!(msg.contains("kp.z"), "{msg}");
}

#[test]
fn hover_with_battery_ramp() {
    // lambda ramps 1 -> 0.8 over 300 s; hold 30 s more.
    let h = 0.002;
    let t_end = 335.0;
    let sag_pred = M * G * (1.0 / 0.8 - 1.0) / PositionGains::KP_Z;
    eprintln!("predicted PD sag at lambda = 0.8: {sag_pred:.4} m");
    for kind in ControllerKind::ALL {
        let mut c = ctl(kind);
        let tr = simulate(&mut c, &Sim::hover(h, t_end, ramp));
        let rms = tr.rms_ez(0.0, t_end);
        let end_err = tr.max_abs_ez(310.0, t_end);
        let loss_err = tr.max_loss_err(20.0, t_end);
        eprintln!(
            "{:6} altitude error RMS {:.4} m, max |e_z| (t > 310 s) {:.4} m, \
             max |loss_est - (1-lambda)| (t > 20 s) {:.5}",
            kind.name(),
            rms,
            end_err,
            loss_err
        );
        match kind {
            ControllerKind::Pd => {
                let sag = tr.ez(tr.t.len() - 1);
                assert!(
                    (sag - sag_pred).abs() < 0.02 * sag_pred,
                    "PD sag {sag} vs predicted {sag_pred}"
                );
            }
            ControllerKind::Pid => {
                assert!(end_err < 0.01, "PID holds: {end_err}");
                // The integral compensates the lost thrust ...
                let fi = c.integral_force().z;
                assert!((-fi - theta_true(0.8)).abs() < 0.02, "{fi}");
                // ... but is no estimate.
                assert_eq!(c.thrust_loss_est(), 0.0);
            }
            _ => {
                assert!(
                    tr.max_abs_ez(5.0, t_end) < 0.01,
                    "{}: {end_err}",
                    kind.name()
                );
                assert!(loss_err < 0.01, "{}: {loss_err}", kind.name());
                assert!(((c.thrust_loss_est()) - 0.2).abs() < 0.002);
            }
        }
    }
}

/// Hover at lambda = 0.9 with the converged estimate, then a sudden drop to 0.8 at t = 2 s.
fn drop_run(kind: ControllerKind, h: f64) -> crate::harness::Trace {
    let mut c = ctl(kind);
    c.set_theta_hat(theta_true(0.9));
    let sim = Sim::hover(h, 14.0, |t| if t < 2.0 { 0.9 } else { 0.8 });
    simulate(&mut c, &sim)
}

#[test]
fn sudden_drop_convergence_at_equal_estimation_bandwidth() {
    let h = 0.002;
    let mut figs = Vec::new();
    for kind in [
        ControllerKind::Mrac,
        ControllerKind::Cmrac,
        ControllerKind::Pmrac,
    ] {
        let tr = drop_run(kind, h);
        let settle = tr.settle_time(2.0, 14.0, 0.01);
        let peak = tr.max_abs_ez(2.0, 14.0);
        let overshoot = tr.max_theta(2.0, 14.0) - theta_true(0.8);
        eprintln!(
            "{:6} drop 0.9 -> 0.8: estimate within 0.01 after {:.2} s, peak |e_z| {:.4} m, \
             theta_hat overshoot {:.3} N, RMS e_z {:.4} m",
            kind.name(),
            settle,
            peak,
            overshoot,
            tr.rms_ez(2.0, 14.0)
        );
        assert!(settle < 3.0, "{}: settles in {settle}", kind.name());
        assert!(tr.max_loss_err(8.0, 14.0) < 0.002);
        assert!(tr.max_abs_ez(8.0, 14.0) < 0.002);
        figs.push((kind, settle, peak, overshoot));
    }
    // Tuned to the same estimation time constant (1 s, docs/controllers.md), no law's
    // estimate overshoots: MRAC's overshoot with a larger gain (19% at gamma = 200) came
    // from its faster, less damped roots, not from the law.
    for (kind, _, _, os) in &figs {
        assert!(*os < 0.02, "{} overshoot {os}", kind.name());
    }
    // PD for reference: sags by the predicted amount change.
    let tr = drop_run(ControllerKind::Pd, h);
    eprintln!("pd     drop: final e_z {:.4} m", tr.ez(tr.t.len() - 1));
}

#[test]
fn stable_for_all_step_sizes() {
    for kind in ControllerKind::ALL {
        for h in [0.001, 0.002, 0.005, 0.01] {
            // Position step of 1 m north and 0.5 m up at t = 0 with lambda = 0.85, then a
            // drop to 0.8 at t = 8 s.
            let mut c = ctl(kind);
            let mut sim = Sim::hover(h, 16.0, |t| if t < 8.0 { 0.85 } else { 0.8 });
            sim.p0 = Vector3::new(-1.0, 0.0, -1.0);
            let tr = simulate(&mut c, &sim);
            let final_err = tr.max_abs_ez(14.0, 16.0);
            let horiz = tr
                .window(6.0, 8.0)
                .map(|i| tr.p[i].x.abs())
                .fold(0.0, f64::max);
            // The PID's integral winds up during the 1 m step and takes longer to settle.
            let tol = if kind == ControllerKind::Pid {
                0.05
            } else {
                0.01
            };
            assert!(horiz < tol, "{} h={h}: x {horiz}", kind.name());
            if kind == ControllerKind::Pd {
                let pred = M * G * (1.0 / 0.8 - 1.0) / PositionGains::KP_Z;
                assert!((final_err - pred).abs() < 0.01 * pred, "{final_err}");
            } else {
                assert!(final_err < 0.005, "{} h={h}: {final_err}", kind.name());
            }
            if kind.is_adaptive() {
                let le = tr.max_loss_err(13.0, 16.0);
                assert!(le < 0.005, "{} h={h}: loss err {le}", kind.name());
            }
        }
    }
}

#[test]
fn tracking_a_circle_keeps_estimate() {
    // Circle of radius 1 m at 0.5 m/s (the mission's loiter), lambda = 0.85: the
    // regressor is not vertical, the estimate must still converge to the lost thrust.
    let r = 1.0;
    let w = 0.5 / r;
    for kind in [
        ControllerKind::Mrac,
        ControllerKind::Cmrac,
        ControllerKind::Pmrac,
        ControllerKind::Pid,
    ] {
        let mut c = ctl(kind);
        let mut sim = Sim::hover(0.002, 60.0, |_| 0.85);
        sim.setpoint = Box::new(move |t| {
            let (s, co) = (w * t).sin_cos();
            (
                Vector3::new(r * co, r * s, -1.5),
                Vector3::new(-r * w * s, r * w * co, 0.0),
                Vector3::new(-r * w * w * co, -r * w * w * s, 0.0),
            )
        });
        sim.p0 = Vector3::new(r, 0.0, -1.5);
        sim.v0 = Vector3::new(0.0, 0.5, 0.0);
        let tr = simulate(&mut c, &sim);
        let rms = tr.rms_pos_err(30.0, 60.0);
        eprintln!(
            "{:6} circle: RMS position error (t > 30 s) {:.4} m",
            kind.name(),
            rms
        );
        assert!(rms < 0.01, "{}: {rms}", kind.name());
        if kind.is_adaptive() {
            // In a turn T_c cos(tilt) = m g: the loss is still 1 - lambda of the thrust.
            let th = c.theta_hat();
            let t_c = tr.out.last().unwrap().thrust;
            assert!(
                (th - 0.15 * t_c).abs() < 0.02,
                "{}: {th} vs {}",
                kind.name(),
                0.15 * t_c
            );
        }
    }
}

#[test]
fn no_false_adaptation_in_maneuvers() {
    // lambda = 1: a 2 m step in x and 1 m in z; the estimate must stay near zero.
    for kind in [
        ControllerKind::Mrac,
        ControllerKind::Cmrac,
        ControllerKind::Pmrac,
    ] {
        let mut c = ctl(kind);
        let mut sim = Sim::hover(0.005, 10.0, |_| 1.0);
        sim.p0 = Vector3::new(-2.0, 0.0, -0.5);
        let tr = simulate(&mut c, &sim);
        let max_th = tr.max_theta(0.0, 10.0);
        eprintln!(
            "{:6} maneuver at lambda = 1: max theta_hat {:.4} N",
            kind.name(),
            max_th
        );
        assert!(max_th < 0.05, "{}: {max_th}", kind.name());
    }
}

#[test]
fn freeze_on_ground_and_realign() {
    for kind in [
        ControllerKind::Mrac,
        ControllerKind::Cmrac,
        ControllerKind::Pmrac,
        ControllerKind::Pid,
    ] {
        let mut c = ctl(kind);
        c.set_theta_hat(1.0);
        let ground = Vector3::new(0.0, 0.0, 0.0);
        let sp = Vector3::new(0.0, 0.0, -1.5);
        let z = Vector3::zeros();
        // Sitting on the ground with the setpoint 1.5 m above, frozen: nothing moves.
        for _ in 0..1000 {
            let out = c.update(&ground, &z, &sp, &z, &z, 0.002, false);
            assert!(out.valid);
            assert_eq!(out.model_error, Vector6::zeros());
        }
        if kind.is_adaptive() {
            assert_eq!(c.theta_hat(), 1.0);
        }
        assert_eq!(c.integral(), Vector3::zeros());
        // First adaptive call (airborne, at the setpoint): aligned, no mismatch.
        let out = c.update(&sp, &z, &sp, &z, &z, 0.002, true);
        assert_eq!(out.model_error, Vector6::zeros());
        if kind.is_adaptive() {
            assert_eq!(c.theta_hat(), 1.0);
            assert!((c.model_state().fixed_rows::<3>(0) - sp).norm() < 1e-12);
        }
        // Explicit realignment.
        let p = Vector3::new(1.0, 2.0, -3.0);
        c.reset_states(&p, &z);
        assert_eq!(c.model_state(), Vector6::new(1.0, 2.0, -3.0, 0.0, 0.0, 0.0));
    }
    // Full run: frozen for 3 s on the ground-like state, then released in hover.
    let mut c = ctl(ControllerKind::Pmrac);
    let mut sim = Sim::hover(0.002, 12.0, |_| 0.85);
    sim.adapt = Box::new(|t| t > 3.0);
    let tr = simulate(&mut c, &sim);
    for i in tr.window(0.0, 3.0) {
        assert_eq!(tr.out[i].theta_hat, 0.0);
    }
    assert!(tr.max_loss_err(9.0, 12.0) < 0.005);
}

#[test]
fn reset_estimate_fresh_battery() {
    let mut c = ctl(ControllerKind::Pmrac);
    let tr = simulate(&mut c, &Sim::hover(0.002, 8.0, |_| 0.8));
    assert!((tr.out.last().unwrap().thrust_loss_est - 0.2).abs() < 0.005);
    c.reset_estimate();
    assert_eq!(c.theta_hat(), 0.0);
    assert_eq!(c.thrust_loss_est(), 0.0);
    let ad = AdaptiveParams {
        theta_init: 0.5,
        ..Default::default()
    };
    let mut c =
        PositionController::new(ControllerKind::Mrac, M, G, PositionGains::default(), ad).unwrap();
    c.set_theta_hat(3.0);
    c.reset_estimate();
    assert_eq!(c.theta_hat(), 0.5);
    let mut p = ctl(ControllerKind::Pid);
    simulate(&mut p, &Sim::hover(0.002, 3.0, |_| 0.8));
    assert!(p.integral().z.abs() > 0.0);
    p.reset_estimate();
    assert_eq!(p.integral(), Vector3::zeros());
}

#[test]
fn projection_bounds_hold_in_closed_loop() {
    // lambda = 0.5 needs theta = m g, exactly theta_max; lambda = 0.4 needs more: the
    // estimate saturates at theta_max and never exceeds it. Then lambda > 1 (more thrust than
    // expected) pushes it to theta_min = 0.
    for kind in [
        ControllerKind::Mrac,
        ControllerKind::Cmrac,
        ControllerKind::Pmrac,
    ] {
        let mut c = ctl(kind);
        let tr = simulate(
            &mut c,
            &Sim::hover(0.002, 20.0, |t| if t < 10.0 { 0.4 } else { 1.2 }),
        );
        let max = AdaptiveParams::default().theta_max;
        for o in &tr.out {
            assert!(o.theta_hat >= 0.0 && o.theta_hat <= max, "{}", o.theta_hat);
        }
        assert!(tr.max_theta(5.0, 10.0) > 0.95 * max);
        assert!(c.theta_hat() < 0.01);
    }
}

#[test]
fn invalid_inputs_never_poison_the_state() {
    let mut c = ctl(ControllerKind::Pmrac);
    let z = Vector3::zeros();
    let sp = Vector3::new(0.0, 0.0, -1.5);
    c.update(&sp, &z, &sp, &z, &z, 0.002, true);
    let before = c.clone();
    let nan = Vector3::new(f64::NAN, 0.0, 0.0);
    let out = c.update(&nan, &z, &sp, &z, &z, 0.002, true);
    assert!(!out.valid);
    assert!(out.f_d.iter().all(|x| x.is_finite()));
    assert!((out.thrust - M * G).abs() < 1e-12);
    let out = c.update(
        &sp,
        &z,
        &sp,
        &Vector3::repeat(f64::INFINITY),
        &z,
        0.002,
        true,
    );
    assert!(!out.valid);
    // Non-finite or zero step: output computed, no integration.
    let out = c.update(&sp, &z, &sp, &z, &z, f64::NAN, true);
    assert!(out.valid && out.thrust.is_finite());
    c.update(&sp, &z, &sp, &z, &z, 0.0, true);
    assert_eq!(c.theta_hat(), before.theta_hat());
    assert!(c.model_state().iter().all(|x| x.is_finite()));
    // Free-fall setpoint (a_d = g e3): thrust direction defaults to up, no NaN.
    let mut c = ctl(ControllerKind::Mrac);
    let out = c.update(&sp, &z, &sp, &z, &Vector3::new(0.0, 0.0, G), 0.002, true);
    assert!(out.valid);
    assert_eq!(out.thrust_dir, -Vector3::z());
    assert!(out.thrust.abs() < 1e-9);
}

#[test]
fn serde_resume_is_bit_identical() {
    for kind in ControllerKind::ALL {
        let mut a = ctl(kind);
        simulate(&mut a, &Sim::hover(0.002, 2.0, |_| 0.85));
        // bincode stores the f64 bits: exact. (serde_json parses floats exactly only
        // with its `float_roundtrip` feature, which this workspace does not enable; JSON
        // round trips are then only accurate to the last bit or so.)
        let bin = bincode::serialize(&a).unwrap();
        let mut b: PositionController = bincode::deserialize(&bin).unwrap();
        assert_eq!(a, b);
        let mut c = b.clone();
        let mut sim = Sim::hover(0.002, 2.0, |_| 0.8);
        sim.p0 = Vector3::new(0.1, 0.0, -1.4);
        let ta = simulate(&mut a, &sim);
        let tb = simulate(&mut b, &sim);
        let tc = simulate(&mut c, &sim);
        for i in 0..ta.out.len() {
            assert_eq!(ta.out[i], tb.out[i]);
            assert_eq!(ta.out[i], tc.out[i]);
        }
        assert_eq!(a, b);
    }
}

#[test]
fn zoh_reference_model_is_exact() {
    // The cached ZOH discretization of the MRAC reference model equals a fine RK4
    // integration of (23) with r held.
    let mut c = ctl(ControllerKind::Cmrac);
    let h = 0.01;
    let (ad, bd) = c.discretization(h);
    let x0 = Vector6::new(0.3, -0.2, -1.0, 0.5, 0.1, -0.3);
    let mut w = SMatrix::<f64, 15, 1>::zeros();
    for i in 0..15 {
        w[i] = (i as f64 * 0.37).sin();
    }
    let l = Matrix6::from_diagonal(&c.adaptive_params().cmrac_l);
    let f = c.a_ref() - l;
    let mut g = Matrix6x15::zeros();
    g.fixed_view_mut::<6, 9>(0, 0).copy_from(c.b_ref());
    g.fixed_view_mut::<6, 6>(0, 9).copy_from(&l);
    let rhs = |x: &Vector6<f64>| f * x + g * w;
    let mut x = x0;
    let n = 1000;
    let dt = h / n as f64;
    for _ in 0..n {
        let k1 = rhs(&x);
        let k2 = rhs(&(x + k1 * (dt / 2.0)));
        let k3 = rhs(&(x + k2 * (dt / 2.0)));
        let k4 = rhs(&(x + k3 * dt));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
    }
    let xd = ad * x0 + bd * w;
    assert!((xd - x).abs().max() < 1e-12, "{}", (xd - x).abs().max());
}

#[test]
fn cascade_with_attitude_loop() {
    // The position loop driving the real attitude loop (R follows the rate command,
    // thrust along the actual -b3): a 1 m horizontal step and a 0.5 m climb at
    // lambda = 0.85, h = 2 and 10 ms. Stable, settles, and the estimate is not corrupted
    // by the attitude transient.
    use crate::attitude::AttitudeController;
    for kind in ControllerKind::ALL {
        for h in [0.002, 0.01] {
            let mut c = ctl(kind);
            let mut sim = Sim::hover(h, 20.0, |_| 0.85);
            sim.p0 = Vector3::new(-1.0, 0.5, -1.0);
            sim.attitude = Some(AttitudeController::default());
            let tr = simulate(&mut c, &sim);
            let max_tilt_err = tr.tilt_err.iter().cloned().fold(0.0, f64::max);
            let final_err = tr.rms_pos_err(15.0, 20.0);
            eprintln!(
                "{:6} h={h} cascade: max thrust-direction error {:.3} rad, RMS pos err \
                 (t > 15 s) {:.4} m, loss est {:.4}",
                kind.name(),
                max_tilt_err,
                final_err,
                tr.out.last().unwrap().thrust_loss_est
            );
            if kind == ControllerKind::Pd {
                let pred = M * G * (1.0 / 0.85 - 1.0) / PositionGains::KP_Z;
                assert!(
                    (final_err - pred).abs() < 0.01 * pred,
                    "{final_err} vs {pred}"
                );
            } else {
                assert!(final_err < 0.01, "{} h={h}: {final_err}", kind.name());
            }
            if kind.is_adaptive() {
                assert!(tr.max_loss_err(12.0, 20.0) < 0.005);
            }
        }
    }
}

#[test]
fn thrust_limit() {
    // lambda = 0.6 needs T_c = m g / 0.6 = 13.1 N; the limit 12 N cannot hold altitude.
    // From a converged hover at lambda = 0.8 (theta = 0.2 * m g / 0.8 = 1.96 N, T_c = 9.81 N)
    // the loss steps to 0.4 at t = 8 s: the command saturates and every law freezes, so
    // the estimate stays where it was when the limit was reached instead of learning a
    // loss the vehicle can no longer compensate.
    let t_max = 12.0;
    for kind in [
        ControllerKind::Pmrac,
        ControllerKind::Cmrac,
        ControllerKind::Mrac,
        ControllerKind::Pid,
    ] {
        let mut c = ctl(kind);
        c.set_thrust_max(t_max).unwrap();
        let tr = simulate(
            &mut c,
            &Sim::hover(0.002, 16.0, |t| if t < 8.0 { 0.8 } else { 0.6 }),
        );
        assert!(tr.out.iter().all(|o| o.thrust <= t_max));
        let first_sat = tr
            .out
            .iter()
            .position(|o| o.saturated)
            .expect("the command saturates after the drop");
        assert!(
            tr.t[first_sat] >= 8.0,
            "{kind:?}: saturated before the drop"
        );
        let last = tr.out.last().unwrap();
        assert!(last.saturated, "{kind:?}: still saturated at the end");
        // Frozen from the first saturated sample on (the PID integral likewise).
        let (th_sat, fi_sat) = (tr.out[first_sat].theta_hat, tr.integral[first_sat]);
        if kind.is_adaptive() {
            assert!(
                (th_sat - 0.2 * M * G / 0.8).abs() < 0.8,
                "{kind:?}: estimate at saturation {th_sat}"
            );
            assert_eq!(
                c.theta_hat(),
                th_sat,
                "{kind:?}: no learning while saturated"
            );
            // theta / T_ff with T_ff = m g + theta (a hover setpoint).
            assert!((last.thrust_loss_est - th_sat / (M * G + th_sat)).abs() < 1e-12);
        } else {
            assert_eq!(c.integral(), fi_sat, "PID integral frozen while saturated");
        }
    }
    let mut c = ctl(ControllerKind::Pd);
    assert!(c.set_thrust_max(f64::NAN).is_err());
    assert!(c.set_thrust_max(0.0).is_err());
    assert!(c.set_thrust_max(-1.0).is_err());
    c.set_thrust_max(f64::INFINITY).unwrap();
    assert_eq!(c.thrust_max(), f64::INFINITY);
}

#[test]
fn estimate_is_exact_in_a_climb() {
    // A steady vertical acceleration a (NED, up is -z) needs T_c = m (g + a) / lambda; the
    // compensated loss is theta = (1 - lambda) T_c, so theta / T_c = 1 - lambda, while
    // theta / (m g + theta) is off by the factor of the manoeuvre.
    // PMRAC only: the MRAC and CMRAC reference models are the continuous closed loop
    // driven by the held setpoint, while the plant is the sampled loop, which lags it by
    // about h/2; at a climb speed v the mismatch grows like v h / 2 and the estimate
    // absorbs it (at 12 m/s and h = 2 ms MRAC's theta drifts 6% below the lost thrust).
    let lambda = 0.8;
    let a_up = 1.0;
    let kind = ControllerKind::Pmrac;
    let mut c = ctl(kind);
    let tr = simulate(&mut c, &Sim::climb(0.002, 12.0, a_up, move |_| lambda));
    let last = tr.out.last().unwrap();
    let expected_theta = (1.0 - lambda) * M * (G + a_up) / lambda;
    assert!(
        (last.theta_hat - expected_theta).abs() < 0.02 * expected_theta,
        "{kind:?}: theta {} vs {expected_theta}",
        last.theta_hat
    );
    assert!(
        (last.thrust_loss_est - (1.0 - lambda)).abs() < 0.002,
        "{kind:?}: estimate {}",
        last.thrust_loss_est
    );
    let hover_formula = last.theta_hat / (M * G + last.theta_hat);
    assert!(
        (hover_formula - (1.0 - lambda)).abs() > 0.01,
        "the hover formula would be off in the climb: {hover_formula}"
    );
}
