//! The adaptation gain `gamma_theta` of eqs. (28) and (35) from a design time constant of
//! the estimation loop, so that MRAC, CMRAC and PMRAC estimate a thrust loss equally fast
//! (docs/controllers.md, "Equal estimation bandwidth").
//!
//! # The linearized estimation loops (hover, a step of a constant lost thrust)
//!
//! In hover the regressor is `Phi = -e3` and only the vertical axis carries the estimate.
//! Along the thrust (up), with `a = kp.z / m`, `b = kv.z / m`, `Delta = theta_hat - Theta`
//! (eq. 21) and `P` the z block `[[p_pp, p_pv], [p_pv, p_vv]]` of the Lyapunov solution:
//!
//! - **MRAC (23)-(28), CMRAC (29)-(30)**: the mismatch `e = [e_p; e_v]` (25) obeys
//!   `de/dt = (A_ref - L) e + [0; 1/m] Delta` and the law (28) is
//!   `d Delta/dt = -(gamma/m) (p_pv e_p + p_vv e_v)`. Eliminating `e`,
//!
//!   ```text
//!   s D(s) + (gamma/m^2) (p_vv s + p_pv + p_vv l_p) = 0,
//!   D(s) = (s + l_p)(s + b + l_v) + a,
//!   ```
//!
//!   a cubic (`l_p`, `l_v` the z entries of `L`; zero for MRAC). Requiring the root
//!   `s = -sigma`, `sigma = 1 / adapt.tau`:
//!   `gamma = m^2 sigma D(-sigma) / (p_pv + p_vv (l_p - sigma))`. The denominator is
//!   positive only for `sigma < p_pv/p_vv + l_p`: the estimate's real pole tends to the
//!   zero `-(p_pv/p_vv + l_p)` as `gamma` grows, so a faster design is unreachable.
//! - **PMRAC (31)-(35)**: the velocity prediction error along the thrust `y` and `Delta`
//!   obey `dy/dt = -k_pr y - Delta/m`, `d Delta/dt = (gamma/m) p_vv y` with
//!   `p_vv = q_v / (2 k_pr)` (34), so `s^2 + k_pr s + gamma p_vv / m^2 = 0` and
//!   `gamma = m^2 sigma (k_pr - sigma) / p_vv`: real roots `-sigma` and
//!   `-(k_pr - sigma)`, `-sigma` the slower one for `sigma <= k_pr / 2`.
//!
//! The root `-sigma` must also be the dominant one (every other root at least as fast);
//! [`gamma_for_time_constant`] checks it and refuses a design where it is not.

use super::position::PositionGains;
use super::{ControlError, ControllerKind};
use nalgebra::{Matrix6, Vector6};
use quad_core::ParamError;

/// Index of the vertical position in the 6-state `[p; v]`.
const Z: usize = 2;
/// Index of the vertical velocity.
const VZ: usize = 5;

/// The gain `gamma_theta` that puts the dominant root of the linearized hover estimation
/// loop of `kind` at `-1 / tau` (see the module docs).
///
/// `p_lyap` is the Lyapunov solution the law uses ((27), (30) or (34)), `cmrac_l` and
/// `pmrac_k_pr` the diagonals of `L` and `-A_pr`. Errors name `adapt.tau` when the design
/// cannot be reached with these gains, and say what can.
pub fn gamma_for_time_constant(
    kind: ControllerKind,
    mass: f64,
    gains: &PositionGains,
    cmrac_l: &Vector6<f64>,
    pmrac_k_pr: &Vector6<f64>,
    p_lyap: &Matrix6<f64>,
    tau: f64,
) -> Result<f64, ControlError> {
    let bad = |reason: String| ControlError::Param(ParamError::new("adapt.tau", reason));
    if !(tau.is_finite() && tau > 0.0) {
        return Err(bad(format!("must be finite and > 0, got {tau}")));
    }
    let sigma = 1.0 / tau;
    let m2 = mass * mass;
    let (p_pv, p_vv) = (p_lyap[(Z, VZ)], p_lyap[(VZ, VZ)]);
    match kind {
        ControllerKind::Mrac | ControllerKind::Cmrac => {
            let (l_p, l_v) = if kind == ControllerKind::Cmrac {
                (cmrac_l[Z], cmrac_l[VZ])
            } else {
                (0.0, 0.0)
            };
            let a = gains.kp.z / mass;
            let b = gains.kv.z / mass;
            let limit = p_pv / p_vv + l_p;
            let den = p_pv + p_vv * (l_p - sigma);
            let d_at = (l_p - sigma) * (b + l_v - sigma) + a;
            if !(den > 0.0 && d_at > 0.0) {
                return Err(bad(format!(
                    "{tau} s is faster than {} can estimate with these gains: its real \
                     estimation pole stays slower than {limit:.3} 1/s whatever gamma, so \
                     adapt.tau must exceed {:.3} s",
                    kind.name(),
                    1.0 / limit
                )));
            }
            let gamma = m2 * sigma * d_at / den;
            // The cubic s^3 + c2 s^2 + c1 s + c0, deflated by (s + sigma).
            let k = gamma / m2;
            let c2 = b + l_v + l_p;
            let c1 = l_p * (b + l_v) + a + k * p_vv;
            let beta = c2 - sigma;
            let delta = c1 - sigma * beta;
            check_dominant(kind, tau, sigma, beta, delta)?;
            Ok(gamma)
        }
        ControllerKind::Pmrac => {
            let k_pr = pmrac_k_pr[VZ];
            if sigma > 0.5 * k_pr {
                return Err(bad(format!(
                    "{tau} s is faster than pmrac with pmrac.k_pr = {k_pr}: the two real \
                     roots sigma and k_pr - sigma swap, so adapt.tau must be at least \
                     2 / k_pr = {:.3} s (or raise pmrac.k_pr)",
                    2.0 / k_pr
                )));
            }
            Ok(m2 * sigma * (k_pr - sigma) / p_vv)
        }
        ControllerKind::Pd | ControllerKind::Pid => Ok(0.0),
    }
}

/// The quadratic `s^2 + beta s + delta` left after removing the root `-sigma` must be
/// stable with every root at least as fast as `sigma`.
fn check_dominant(
    kind: ControllerKind,
    tau: f64,
    sigma: f64,
    beta: f64,
    delta: f64,
) -> Result<(), ControlError> {
    let disc = beta * beta - 4.0 * delta;
    let slowest = if disc >= 0.0 {
        0.5 * (beta - disc.sqrt())
    } else {
        0.5 * beta
    };
    if beta > 0.0 && delta > 0.0 && slowest >= sigma {
        Ok(())
    } else {
        Err(ControlError::Param(ParamError::new(
            "adapt.tau",
            format!(
                "with adapt.tau = {tau} s the other roots of the {} estimation loop decay at \
                 {slowest:.3} 1/s, slower than the design 1/tau = {sigma:.3} 1/s: choose a \
                 longer adapt.tau",
                kind.name()
            ),
        )))
    }
}

/// Roots of the linearized hover estimation loop of a built controller (for the docs and
/// the tests): three for MRAC and CMRAC, two for PMRAC, as `(re, im)` pairs.
pub fn estimation_poles(
    kind: ControllerKind,
    mass: f64,
    gains: &PositionGains,
    cmrac_l: &Vector6<f64>,
    pmrac_k_pr: &Vector6<f64>,
    p_lyap: &Matrix6<f64>,
    gamma: f64,
) -> Vec<(f64, f64)> {
    use nalgebra::DMatrix;
    let (p_pv, p_vv) = (p_lyap[(Z, VZ)], p_lyap[(VZ, VZ)]);
    let a = match kind {
        ControllerKind::Mrac | ControllerKind::Cmrac => {
            let (l_p, l_v) = if kind == ControllerKind::Cmrac {
                (cmrac_l[Z], cmrac_l[VZ])
            } else {
                (0.0, 0.0)
            };
            // States e_p, e_v, Delta.
            DMatrix::from_row_slice(
                3,
                3,
                &[
                    -l_p,
                    1.0,
                    0.0,
                    -gains.kp.z / mass,
                    -gains.kv.z / mass - l_v,
                    1.0 / mass,
                    -gamma / mass * p_pv,
                    -gamma / mass * p_vv,
                    0.0,
                ],
            )
        }
        ControllerKind::Pmrac => {
            let k_pr = pmrac_k_pr[VZ];
            // States y, Delta.
            DMatrix::from_row_slice(2, 2, &[-k_pr, -1.0 / mass, gamma / mass * p_vv, 0.0])
        }
        ControllerKind::Pd | ControllerKind::Pid => return Vec::new(),
    };
    a.complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::{simulate, Sim};
    use crate::position::{AdaptiveParams, PositionController};
    use nalgebra::Vector3;

    const M: f64 = 0.8;
    const G: f64 = 9.81;
    const ADAPTIVE: [ControllerKind; 3] = [
        ControllerKind::Mrac,
        ControllerKind::Cmrac,
        ControllerKind::Pmrac,
    ];

    fn tuned(kind: ControllerKind, tau: f64) -> PositionController {
        let ad = AdaptiveParams {
            tau_est: tau,
            ..AdaptiveParams::for_vehicle(M, G)
        };
        PositionController::new(kind, M, G, PositionGains::default(), ad).unwrap()
    }

    fn poles(c: &PositionController) -> Vec<(f64, f64)> {
        let ad = c.adaptive_params();
        estimation_poles(
            c.kind(),
            c.mass(),
            c.gains(),
            &ad.cmrac_l,
            &ad.pmrac_k_pr,
            c.lyapunov_p(),
            ad.gamma_theta,
        )
    }

    #[test]
    fn derived_gains_put_the_dominant_root_at_minus_one_over_tau() {
        for tau in [0.8, 1.0, 2.0, 5.0] {
            for kind in ADAPTIVE {
                let c = tuned(kind, tau);
                let p = poles(&c);
                let slowest = p.iter().map(|z| -z.0).fold(f64::INFINITY, f64::min);
                assert!(
                    (slowest - 1.0 / tau).abs() < 1e-9,
                    "{} tau {tau}: {p:?}",
                    kind.name()
                );
                // The design root is real, every other root strictly faster.
                let at = p
                    .iter()
                    .filter(|z| (z.0 + 1.0 / tau).abs() < 1e-9)
                    .collect::<Vec<_>>();
                assert_eq!(at.len(), 1, "{} tau {tau}: {p:?}", kind.name());
                assert!(at[0].1.abs() < 1e-9);
            }
        }
        // The default gains (docs/controllers.md, the position module's table).
        let gamma = |k| tuned(k, 1.0).adaptive_params().gamma_theta;
        assert!((gamma(ControllerKind::Mrac) - 4.64 / 0.0544).abs() < 1e-9);
        assert!((gamma(ControllerKind::Cmrac) - 158.0).abs() < 1e-9);
        assert!((gamma(ControllerKind::Pmrac) - 115.2).abs() < 1e-9);
    }

    #[test]
    fn unreachable_designs_are_refused_with_the_limit() {
        // MRAC's real root tends to -(p_pv/p_vv) = -1.515 1/s: tau = 0.5 s is out of reach.
        let ad = AdaptiveParams {
            tau_est: 0.5,
            ..AdaptiveParams::for_vehicle(M, G)
        };
        for kind in [ControllerKind::Mrac, ControllerKind::Cmrac] {
            let e = PositionController::new(kind, M, G, PositionGains::default(), ad.clone())
                .unwrap_err()
                .to_string();
            assert!(e.contains("adapt.tau"), "{e}");
        }
        let e = PositionController::new(
            ControllerKind::Mrac,
            M,
            G,
            PositionGains::default(),
            ad.clone(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("0.660 s"), "{e}");
        // PMRAC with k_pr = 10 reaches tau = 0.5 s (roots -2, -8), not 0.19 s.
        assert!(
            tuned(ControllerKind::Pmrac, 0.5)
                .adaptive_params()
                .gamma_theta
                > 0.0
        );
        let ad = AdaptiveParams {
            tau_est: 0.19,
            ..AdaptiveParams::for_vehicle(M, G)
        };
        let e = PositionController::new(ControllerKind::Pmrac, M, G, PositionGains::default(), ad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("adapt.tau") && e.contains("0.200 s"), "{e}");
        for tau in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let ad = AdaptiveParams {
                tau_est: tau,
                ..AdaptiveParams::for_vehicle(M, G)
            };
            let r =
                PositionController::new(ControllerKind::Pmrac, M, G, PositionGains::default(), ad);
            assert!(r.unwrap_err().to_string().contains("adapt.tau"));
        }
        // A given gain is used as given, whatever tau.
        let ad = AdaptiveParams {
            gamma_theta: 200.0,
            tau_est: f64::NAN,
            ..AdaptiveParams::for_vehicle(M, G)
        };
        let c = PositionController::new(ControllerKind::Mrac, M, G, PositionGains::default(), ad)
            .unwrap();
        assert_eq!(c.adaptive_params().gamma_theta, 200.0);
    }

    /// Time constant of the tail of `1 - theta_hat/theta` after a step of lost thrust at
    /// `t_step`: least-squares slope of `ln |r|` over the samples from the last one with
    /// `|r| > 0.05` to the first with `|r| < 0.002`.
    fn fitted_time_constant(t: &[f64], r: &[f64]) -> f64 {
        let i0 = r.iter().rposition(|x| x.abs() > 0.05).unwrap() + 1;
        let i1 = i0 + r[i0..].iter().position(|x| x.abs() < 0.002).unwrap();
        let n = (i1 - i0) as f64;
        let (sx, sy) = (
            t[i0..i1].iter().sum::<f64>(),
            r[i0..i1].iter().map(|x| x.abs().ln()).sum::<f64>(),
        );
        let (mx, my) = (sx / n, sy / n);
        let (mut sxy, mut sxx) = (0.0, 0.0);
        for i in i0..i1 {
            sxy += (t[i] - mx) * (r[i].abs().ln() - my);
            sxx += (t[i] - mx) * (t[i] - mx);
        }
        -sxx / sxy
    }

    /// The closed loop (point mass, ideal attitude, controller sampled at 2 ms) with a
    /// step of 1 N of lost thrust in hover: the fitted time constant of the estimate's
    /// tail is the design value within 2%. Where the 2% comes from: the linear model
    /// itself, fitted over the same window, gives 1.0045 s (MRAC), 1.0003 s (CMRAC),
    /// 1.0000 s (PMRAC) for tau = 1 s, so the faster roots bias the fit by at most 0.5%;
    /// the sampled loop (the law sees the mismatch or prediction error of the previous
    /// step) shifts the roots by O(h times the loop's fastest rate), for PMRAC
    /// `k_pr h` = 0.02 at 2 ms, and measured 1.3% at 2 ms, 0.7% at 1 ms (first order in h).
    /// The bound is the larger of the two, rounded up.
    #[test]
    fn fitted_step_response_time_constant_is_the_design_value() {
        for tau in [1.0, 2.0] {
            for kind in ADAPTIVE {
                let mut c = tuned(kind, tau);
                let theta = 1.0;
                let t_step = 1.0;
                let sim = Sim {
                    wind: Box::new(move |t| {
                        if t >= t_step {
                            Vector3::z() * theta
                        } else {
                            Vector3::zeros()
                        }
                    }),
                    ..Sim::hover(0.002, t_step + 12.0 * tau, |_| 1.0)
                };
                let tr = simulate(&mut c, &sim);
                let (t, r): (Vec<f64>, Vec<f64>) =
                    tr.t.iter()
                        .zip(&tr.out)
                        .filter(|(t, _)| **t > t_step)
                        .map(|(t, o)| (*t, 1.0 - o.theta_hat / theta))
                        .unzip();
                let fit = fitted_time_constant(&t, &r);
                let overshoot = -r.iter().cloned().fold(f64::INFINITY, f64::min);
                println!(
                    "{:6} tau {tau}: fitted {fit:.4} s, overshoot {:.2}%",
                    kind.name(),
                    overshoot.max(0.0) * 100.0
                );
                assert!(
                    (fit / tau - 1.0).abs() < 0.02,
                    "{} tau {tau}: {fit}",
                    kind.name()
                );
            }
        }
    }
}
