//! Battery-to-thrust coupling, the paper's section 2.3.
//!
//! The plant's thrust effectiveness is `lambda = 1 - loss`, `loss` from one of:
//!
//! - [`ThrustLossModel::SoeSpline`] (default, `thrust_model = 0`): `loss = s(SOE)`, a
//!   least-squares cubic spline with interior knots at SOE = 0.1 and 0.9
//!   ([`SOE_SPLINE_KNOTS`], the paper's Fig. 2a), boundary knots at the table range, fitted
//!   at construction to a table of (SOE, loss) points ([`DEFAULT_SOE_LOSS_TABLE`] by
//!   default). The table must span SOE 0 to 1 with losses in [0, 1). The fitted curve must be
//!   monotone (loss non-increasing in SOE, i.e. effectiveness never rises as the battery
//!   drains; checked exactly on each piece, tolerance 1e-9): a table whose fit is not
//!   monotone is refused with an error naming the offending slope.
//! - [`ThrustLossModel::Voltage`] (`thrust_model = 1`): eq. (9) as intended (erratum 5),
//!   `loss = K_U (1 - U_L / U_L_full)`, `U_L_full` the loaded voltage of a full battery at
//!   hover power ([`loaded_voltage_full`]).
//!
//! Either way the SOE argument is clamped to [0, 1] and the result to `[0, MAX_LOSS]`
//! (`MAX_LOSS = 0.999`, so `loss` is always in [0, 1) and lambda > 0 as the paper requires;
//! total loss of thrust happens only through the battery cut-off or brownout).

use super::rint::RintParams;
use quad_core::math::spline::CubicSpline;
use quad_core::math::{check_non_negative, check_positive, ParamError};
use serde::{Deserialize, Serialize};

/// Largest loss any model returns (loss is in [0, 1)).
pub const MAX_LOSS: f64 = 0.999;

/// Interior knots of the SOE spline (paper, section 2.3: "two nodes at 10% and 90%").
pub const SOE_SPLINE_KNOTS: [f64; 2] = [0.1, 0.9];

/// FMI-facing name used in the errors about the loss table.
pub const LOSS_TABLE_NAME: &str = "thrust.loss_table";

/// Default (SOE, thrust loss) table, the shape of the paper's Fig. 2a. The points are
/// sampled from a reference curve that lies in the spline space (C2 at the knots), so the
/// least-squares fit reproduces them to rounding:
/// - centre, SOE in [0.1, 0.9]: linear, `0.10 + 0.125 (0.9 - SOE)`, from 10% loss at SOE 0.9
///   to 20% at SOE 0.1 (the paper's nominal 10-20% band, the voltage plateau);
/// - top, `t = SOE - 0.9` in [0, 0.1]: `0.10 - 0.125 t - 87.5 t^3`, no loss when full, the
///   loss rising fastest right after full charge (the quick initial voltage drop of a LiPo);
/// - bottom, `tau = 0.1 - SOE` in [0, 0.1]: `0.20 + 0.125 tau + 587.5 tau^3`, the steep
///   collapse of the knee: 28% at SOE 0.05, 30% at SOE ~0.045, 80% at SOE 0.
pub const DEFAULT_SOE_LOSS_TABLE: [(f64, f64); 17] = [
    (0.0, 0.8),
    (0.025, 0.457_226_562_5),
    (0.05, 0.279_687_5),
    (0.075, 0.212_304_687_5),
    (0.1, 0.2),
    (0.2, 0.1875),
    (0.3, 0.175),
    (0.4, 0.1625),
    (0.5, 0.15),
    (0.6, 0.1375),
    (0.7, 0.125),
    (0.8, 0.1125),
    (0.9, 0.1),
    (0.925, 0.095_507_812_5),
    (0.95, 0.082_812_5),
    (0.975, 0.053_710_937_5),
    (1.0, 0.0),
];

/// The thrust-loss law.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ThrustLossModel {
    /// loss = spline(SOE).
    SoeSpline(CubicSpline),
    /// loss = k_u (1 - u_l / u_full), eq. (9) corrected.
    Voltage {
        /// `thrust.K_U`, >= 0.
        k_u: f64,
        /// U_L_full, V, > 0.
        u_full: f64,
    },
}

impl ThrustLossModel {
    /// Fit the SOE spline to `table` (pairs (SOE, loss), any order).
    pub fn soe_spline(table: &[(f64, f64)]) -> Result<Self, ParamError> {
        let err = |m: String| ParamError::new(LOSS_TABLE_NAME, m);
        for &(s, l) in table {
            if !(s.is_finite() && (0.0..=1.0).contains(&s)) {
                return Err(err(format!("SOE values must be in [0, 1], got {s}")));
            }
            if !(l.is_finite() && (0.0..1.0).contains(&l)) {
                return Err(err(format!("loss values must be in [0, 1), got {l}")));
            }
        }
        let lo = table.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
        let hi = table.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
        if table.is_empty() || lo != 0.0 || hi != 1.0 {
            return Err(err(format!(
                "must span SOE 0 to 1, got {} points spanning [{lo}, {hi}]",
                table.len()
            )));
        }
        let xs: Vec<f64> = table.iter().map(|p| p.0).collect();
        let ys: Vec<f64> = table.iter().map(|p| p.1).collect();
        let s = CubicSpline::fit(&xs, &ys, &SOE_SPLINE_KNOTS)
            .map_err(|e| err(format!("cannot be fitted: {e}")))?;
        let (_, max_slope) = s.derivative_bounds();
        if max_slope > 1e-9 {
            return Err(err(format!(
                "gives a non-monotone thrust-loss spline (loss rises with SOE somewhere, \
                 max d(loss)/d(SOE) = {max_slope:.4}): the effectiveness would increase \
                 while the battery drains"
            )));
        }
        Ok(ThrustLossModel::SoeSpline(s))
    }

    /// The default SOE spline ([`DEFAULT_SOE_LOSS_TABLE`]).
    pub fn default_soe_spline() -> Self {
        Self::soe_spline(&DEFAULT_SOE_LOSS_TABLE).expect("the default table is valid")
    }

    /// The voltage law with `thrust.K_U = k_u` and full-battery loaded voltage `u_full`.
    pub fn voltage(k_u: f64, u_full: f64) -> Result<Self, ParamError> {
        check_non_negative("thrust.K_U", k_u)?;
        check_positive("thrust.u_full", u_full)?;
        Ok(ThrustLossModel::Voltage { k_u, u_full })
    }

    /// Thrust loss 1 - lambda in [0, MAX_LOSS] for state of energy `soe` and loaded voltage
    /// `u_l` (each model uses one of them).
    #[inline]
    pub fn loss(&self, soe: f64, u_l: f64) -> f64 {
        let loss = match self {
            ThrustLossModel::SoeSpline(spline) => spline.eval(soe.clamp(0.0, 1.0)),
            ThrustLossModel::Voltage { k_u, u_full } => k_u * (1.0 - u_l / u_full),
        };
        if loss.is_nan() {
            return MAX_LOSS; // only for NaN u_l; the plant never passes one
        }
        loss.clamp(0.0, MAX_LOSS)
    }

    /// True when the loss depends on the loaded voltage (an algebraic loop in the plant).
    pub fn uses_voltage(&self) -> bool {
        matches!(self, ThrustLossModel::Voltage { .. })
    }
}

/// U_L_full: the loaded voltage of a full battery (SOE = 1, R0 = r0_init) delivering
/// `p_hover` watts, eqs. (6)-(8). An error if the pack cannot deliver it.
pub fn loaded_voltage_full(battery: &RintParams, p_hover: f64) -> Result<f64, ParamError> {
    battery.validate()?;
    super::model::full_loaded_voltage(
        battery.ocv(1.0),
        battery.r0_init,
        "battery.r0_init",
        p_hover,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_spline_reproduces_its_table_and_is_monotone() {
        let m = ThrustLossModel::default_soe_spline();
        let ThrustLossModel::SoeSpline(s) = &m else {
            panic!()
        };
        assert_eq!(s.breaks(), &[0.0, 0.1, 0.9, 1.0]);
        let rms = s.rms_residual();
        // The table lies in the spline space: the residual is rounding only...
        assert!(rms < 1e-12, "rms {rms}");
        // ...and every table point is reproduced within it.
        for &(soe, loss) in &DEFAULT_SOE_LOSS_TABLE {
            let err = (s.eval(soe) - loss).abs();
            assert!(
                err <= 3.0 * rms + 1e-12,
                "SOE {soe}: fit {} table {loss}",
                s.eval(soe)
            );
        }
        // The reference curve in between (bottom, centre and top pieces).
        let reference = |x: f64| {
            if x < 0.1 {
                let tau = 0.1 - x;
                0.2 + 0.125 * tau + 587.5 * tau.powi(3)
            } else if x <= 0.9 {
                0.1 + 0.125 * (0.9 - x)
            } else {
                let t = x - 0.9;
                0.1 - 0.125 * t - 87.5 * t.powi(3)
            }
        };
        for i in 0..=1000 {
            let x = i as f64 / 1000.0;
            assert!((s.eval(x) - reference(x)).abs() < 1e-12, "{x}");
        }
        assert!(s.is_non_increasing(1e-9));
        // Shape of Fig. 2a.
        assert!(m.loss(1.0, 0.0) < 0.01);
        assert!((m.loss(0.9, 0.0) - 0.10).abs() < 1e-12);
        assert!((m.loss(0.5, 0.0) - 0.15).abs() < 1e-12);
        assert!((m.loss(0.1, 0.0) - 0.20).abs() < 1e-12);
        let l0 = m.loss(0.0, 0.0);
        assert!((0.6..=0.9).contains(&l0), "{l0}");
        // Near-linear centre: the slope on [0.2, 0.8] stays near -0.125.
        for i in 2..=8 {
            let d = s.derivative(i as f64 / 10.0);
            assert!((d + 0.125).abs() < 1e-9, "slope {d} at {}", i as f64 / 10.0);
        }
        // Always in [0, 1), also outside the range.
        for i in -10..=110 {
            let l = m.loss(i as f64 / 100.0, 0.0);
            assert!((0.0..1.0).contains(&l));
        }
    }

    #[test]
    fn noisy_monotone_table_is_accepted_with_its_residual() {
        // A measured-looking table (+-0.5% alternating noise) fits with a residual near the
        // noise and stays monotone.
        let t: Vec<(f64, f64)> = DEFAULT_SOE_LOSS_TABLE
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| (x, (y + if i % 2 == 0 { 0.005 } else { -0.005 }).max(0.0)))
            .collect();
        let ThrustLossModel::SoeSpline(s) = ThrustLossModel::soe_spline(&t).unwrap() else {
            panic!()
        };
        assert!(
            s.rms_residual() > 0.001 && s.rms_residual() <= 0.005,
            "{}",
            s.rms_residual()
        );
        assert!(s.is_non_increasing(1e-9));
    }

    #[test]
    fn non_monotone_table_is_refused() {
        let mut t = DEFAULT_SOE_LOSS_TABLE.to_vec();
        // A bump: loss at SOE 0.5 higher than at 0.3.
        for p in t.iter_mut() {
            if (0.4..=0.6).contains(&p.0) {
                p.1 = 0.30;
            }
        }
        let e = ThrustLossModel::soe_spline(&t).unwrap_err().to_string();
        assert!(e.starts_with("thrust.loss_table"), "{e}");
        assert!(e.contains("non-monotone"), "{e}");
        let e = ThrustLossModel::soe_spline(&t[1..])
            .unwrap_err()
            .to_string();
        assert!(e.contains("span SOE 0 to 1"), "{e}");
        let e = ThrustLossModel::soe_spline(&[(0.0, 1.5), (1.0, 0.0)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("[0, 1)"), "{e}");
        let e = ThrustLossModel::soe_spline(&[(0.0, 0.5), (0.5, 0.2), (1.0, 0.0)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot be fitted"), "{e}");
    }

    #[test]
    fn voltage_law_erratum_5() {
        let m = ThrustLossModel::voltage(1.2, 16.5).unwrap();
        assert_eq!(m.loss(0.3, 16.5), 0.0);
        assert!((m.loss(0.3, 14.85) - 1.2 * 0.1).abs() < 1e-12);
        assert_eq!(m.loss(0.3, 17.0), 0.0); // above full: no gain, clamped
        assert_eq!(m.loss(0.3, 0.0), MAX_LOSS); // 1.2 clamped below 1
        assert!(ThrustLossModel::voltage(-1.0, 16.0)
            .unwrap_err()
            .to_string()
            .starts_with("thrust.K_U"));
        assert!(ThrustLossModel::voltage(1.0, 0.0).is_err());
    }

    #[test]
    fn full_loaded_voltage() {
        let p = RintParams::default();
        let u = loaded_voltage_full(&p, 120.0).unwrap();
        assert!((u - 16.50914).abs() < 1e-5, "{u}");
        assert!(loaded_voltage_full(&p, 1e5).is_err());
    }
}
