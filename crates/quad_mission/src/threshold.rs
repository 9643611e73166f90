//! The return threshold of eq. (44) and the endurance-test calibration it rests on
//! (section 4, Fig. 4a, and section 5.1, Fig. 7).
//!
//! ```text
//! dT_M = min(dT_M_max, dT_fun(K (T_batt - T_land - |Psi_perp| / v_M)))          (44)
//! ```
//!
//! - `dT_fun` ([`ThrustLossCurve`]): thrust loss versus hover time, fitted to an endurance
//!   test (hover at z_traj until the estimate saturates). As in the paper, three cubic pieces:
//!   a nearly linear centre and two non-linear ends.
//! - `T_batt`: hover time at which the fitted loss reaches 0.30 (the design landing loss).
//! - `T_land`: time to descend from the cruise altitude to the ground.
//! - `|Psi_perp| / v_M`: time to fly back to the pad at the landing-approach speed limit.
//! - `K` (`k_safety`, in (0, 1] in practice): shrinks the remaining-time budget to cover
//!   flight phases that consume more than hovering.
//!
//! # The curve
//!
//! A least-squares cubic Hermite spline with knots at the first and last sample time and
//! at two breakpoints b1 < b2: one cubic per piece, value and slope continuous at the
//! breakpoints (C1). Default breakpoints: where the loss (running maximum of the record, to
//! ignore noise) first reaches 0.10 and 0.20, the ends of the paper's nominal 10-20% band
//! in which the loss is nearly linear. If the record does not cross those levels well inside
//! its time range (at least 5% of the range away from the ends and from each other), the
//! breakpoints fall back to 15% and 85% of the time range. After the fit the knot values
//! and slopes are made monotone (running maximum of the values, Fritsch-Carlson limiting of
//! the slopes), so [`ThrustLossCurve::eval`] is non-decreasing everywhere; it is clamped to
//! the end values outside the fitted time range.

use std::path::Path as FsPath;

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::error::MissionError;

/// Version of the [`Calibration`] JSON format.
pub const CALIBRATION_FORMAT_VERSION: u32 = 1;

/// The design landing loss that defines T_batt (the paper: 30%).
pub const DEFAULT_TARGET_LOSS: f64 = 0.30;

/// Longest hover time a calibration may describe, s (about 11.6 days; a battery of this
/// kind hovers for minutes). Knot times, `t_batt` and `saturation_time` beyond it are
/// refused as not physical.
pub const MAX_CALIBRATION_TIME: f64 = 1e6;

/// Thrust loss versus hover time: a monotone C1 piecewise cubic with 3 pieces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThrustLossCurve {
    /// Knot times `[t_start, b1, b2, t_end]`, s, strictly increasing.
    pub knots: [f64; 4],
    /// Loss at the knots (non-decreasing).
    pub values: [f64; 4],
    /// Slope at the knots, 1/s (>= 0).
    pub slopes: [f64; 4],
}

fn hermite_basis(u: f64) -> [f64; 4] {
    let u2 = u * u;
    let u3 = u2 * u;
    [
        2.0 * u3 - 3.0 * u2 + 1.0, // h00: value at the left knot
        u3 - 2.0 * u2 + u,         // h10: slope at the left knot (times the width)
        -2.0 * u3 + 3.0 * u2,      // h01: value at the right knot
        u3 - u2,                   // h11: slope at the right knot (times the width)
    ]
}

fn running_max(v: &[f64]) -> Vec<f64> {
    let mut m = f64::NEG_INFINITY;
    v.iter()
        .map(|&x| {
            m = m.max(x);
            m
        })
        .collect()
}

fn check_record(times: &[f64], losses: &[f64]) -> Result<(), MissionError> {
    if times.len() != losses.len() {
        return Err(MissionError::data(format!(
            "endurance record: {} times but {} losses",
            times.len(),
            losses.len()
        )));
    }
    if times.len() < 8 {
        return Err(MissionError::data(format!(
            "endurance record: need at least 8 samples, got {}",
            times.len()
        )));
    }
    for (i, (&t, &l)) in times.iter().zip(losses).enumerate() {
        if !t.is_finite() || !l.is_finite() {
            return Err(MissionError::data(format!(
                "endurance record: sample {i} is not finite (t = {t}, loss = {l})"
            )));
        }
        if i > 0 && t <= times[i - 1] {
            return Err(MissionError::data(format!(
                "endurance record: times must increase strictly (sample {i}: {t} after {})",
                times[i - 1]
            )));
        }
    }
    Ok(())
}

impl ThrustLossCurve {
    /// Fit to an endurance record with the default breakpoints (see the module docs).
    pub fn fit(times: &[f64], losses: &[f64]) -> Result<Self, MissionError> {
        check_record(times, losses)?;
        let (b1, b2) = default_breakpoints(times, losses);
        Self::fit_with_breakpoints(times, losses, b1, b2)
    }

    /// Fit with explicit breakpoints `t_start < b1 < b2 < t_end`.
    pub fn fit_with_breakpoints(
        times: &[f64],
        losses: &[f64],
        b1: f64,
        b2: f64,
    ) -> Result<Self, MissionError> {
        check_record(times, losses)?;
        let t0 = times[0];
        let t3 = times[times.len() - 1];
        if !(t0 < b1 && b1 < b2 && b2 < t3) {
            return Err(MissionError::data(format!(
                "breakpoints must satisfy {t0} < b1 < b2 < {t3}, got b1 = {b1}, b2 = {b2}"
            )));
        }
        let knots = [t0, b1, b2, t3];
        // Unknowns: x = [y0, y1, y2, y3, s0, s1, s2, s3] with slope m_i = s_i / scale.
        let scale = (t3 - t0) / 3.0;
        let mut ata = SMatrix::<f64, 8, 8>::zeros();
        let mut atb = SVector::<f64, 8>::zeros();
        for (&t, &l) in times.iter().zip(losses) {
            let i = if t < b1 {
                0
            } else if t < b2 {
                1
            } else {
                2
            };
            let hi = knots[i + 1] - knots[i];
            let u = ((t - knots[i]) / hi).clamp(0.0, 1.0);
            let b = hermite_basis(u);
            let mut row = SVector::<f64, 8>::zeros();
            row[i] = b[0];
            row[i + 1] = b[2];
            row[4 + i] = b[1] * hi / scale;
            row[4 + i + 1] = b[3] * hi / scale;
            ata += row * row.transpose();
            atb += row * l;
        }
        let a = DMatrix::from_column_slice(8, 8, ata.as_slice());
        let rhs = DVector::from_column_slice(atb.as_slice());
        let svd = a.svd(true, true);
        let tol = 1e-12 * svd.singular_values.max();
        let x = svd
            .solve(&rhs, tol)
            .map_err(|e| MissionError::data(format!("spline fit failed: {e}")))?;
        let mut values = [x[0], x[1], x[2], x[3]];
        let mut slopes = [x[4] / scale, x[5] / scale, x[6] / scale, x[7] / scale];
        make_monotone(&knots, &mut values, &mut slopes);
        if !values.iter().chain(slopes.iter()).all(|v| v.is_finite()) {
            return Err(MissionError::data("spline fit produced non-finite values"));
        }
        Ok(ThrustLossCurve {
            knots,
            values,
            slopes,
        })
    }

    /// Check a curve read from a file: finite entries, knot times strictly increasing
    /// within [0, [`MAX_CALIBRATION_TIME`]], losses in [0, 1) and non-decreasing, slopes
    /// >= 0 (what [`ThrustLossCurve::fit`] produces).
    pub fn validate(&self) -> Result<(), String> {
        let k = &self.knots;
        if !self
            .knots
            .iter()
            .chain(&self.values)
            .chain(&self.slopes)
            .all(|v| v.is_finite())
        {
            return Err("curve has non-finite entries".into());
        }
        if !(k[0] < k[1] && k[1] < k[2] && k[2] < k[3]) {
            return Err(format!("curve knots must increase strictly, got {k:?}"));
        }
        if k[0] < 0.0 || k[3] > MAX_CALIBRATION_TIME {
            return Err(format!(
                "curve knot times must lie in [0, {MAX_CALIBRATION_TIME}] s (hover time since \
                 a full battery), got {k:?}"
            ));
        }
        if let Some(v) = self.values.iter().find(|v| !(0.0..1.0).contains(*v)) {
            return Err(format!(
                "curve values are thrust losses and must lie in [0, 1), got {v} in {:?}",
                self.values
            ));
        }
        if self.values.windows(2).any(|w| w[1] < w[0]) || self.slopes.iter().any(|&s| s < 0.0) {
            return Err("curve is not monotone (values must not decrease, slopes >= 0)".into());
        }
        Ok(())
    }

    /// Loss at hover time `t` (clamped to the end values outside the knots).
    pub fn eval(&self, t: f64) -> f64 {
        let k = &self.knots;
        if t.is_nan() {
            return self.values[0];
        }
        if t <= k[0] {
            return self.values[0];
        }
        if t >= k[3] {
            return self.values[3];
        }
        let i = if t < k[1] {
            0
        } else if t < k[2] {
            1
        } else {
            2
        };
        let hi = k[i + 1] - k[i];
        let b = hermite_basis((t - k[i]) / hi);
        b[0] * self.values[i]
            + b[1] * hi * self.slopes[i]
            + b[2] * self.values[i + 1]
            + b[3] * hi * self.slopes[i + 1]
    }

    /// First hover time at which the loss reaches `loss` (None if it never does).
    pub fn time_at(&self, loss: f64) -> Option<f64> {
        if self.values[0] >= loss {
            return Some(self.knots[0]);
        }
        if self.values[3] < loss {
            return None;
        }
        let (mut lo, mut hi) = (self.knots[0], self.knots[3]);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.eval(mid) >= loss {
                hi = mid;
            } else {
                lo = mid;
            }
            if hi - lo <= 1e-9 * (1.0 + hi.abs()) {
                break;
            }
        }
        Some(hi)
    }
}

fn default_breakpoints(times: &[f64], losses: &[f64]) -> (f64, f64) {
    let t0 = times[0];
    let t3 = times[times.len() - 1];
    let span = t3 - t0;
    let margin = 0.05 * span;
    let rm = running_max(losses);
    let cross =
        |level: f64| -> Option<f64> { rm.iter().position(|&l| l >= level).map(|i| times[i]) };
    if let (Some(b1), Some(b2)) = (cross(0.10), cross(0.20)) {
        if b1 > t0 + margin && b2 < t3 - margin && b2 - b1 > margin {
            return (b1, b2);
        }
    }
    (t0 + 0.15 * span, t0 + 0.85 * span)
}

/// Monotone knot data: values >= 0 (a thrust loss is never negative; the least-squares
/// value at the first knot can dip a little below 0 where the record starts at 0 with
/// noise) and non-decreasing, non-negative slopes, Fritsch-Carlson limits.
fn make_monotone(knots: &[f64; 4], values: &mut [f64; 4], slopes: &mut [f64; 4]) {
    values[0] = values[0].max(0.0);
    for i in 1..4 {
        values[i] = values[i].max(values[i - 1]);
    }
    for s in slopes.iter_mut() {
        *s = s.max(0.0);
    }
    for i in 0..3 {
        let h = knots[i + 1] - knots[i];
        let delta = (values[i + 1] - values[i]) / h;
        if delta <= 0.0 {
            slopes[i] = 0.0;
            slopes[i + 1] = 0.0;
            continue;
        }
        let a = slopes[i] / delta;
        let b = slopes[i + 1] / delta;
        let r2 = a * a + b * b;
        if r2 > 9.0 {
            let tau = 3.0 / r2.sqrt();
            slopes[i] = tau * a * delta;
            slopes[i + 1] = tau * b * delta;
        }
    }
}

/// The result of an endurance-test calibration, shipped as a JSON resource of the
/// controller FMU (`serde_json`). Note: serde_json without its `float_roundtrip` feature may
/// parse a float one ulp away from the written value; harmless for a calibration, but FMU
/// states (which must resume bit-identically) should be serialized with `bincode`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// [`CALIBRATION_FORMAT_VERSION`].
    pub format_version: u32,
    /// dT_fun of eq. (44).
    pub curve: ThrustLossCurve,
    /// Hover time at which the fitted loss reaches `target_loss`, s.
    pub t_batt: f64,
    /// The loss that defines `t_batt` (0.30).
    pub target_loss: f64,
    /// Largest loss in the record.
    pub max_loss: f64,
    /// Time at which the estimate saturated (the record is cut there), if it did.
    pub saturation_time: Option<f64>,
    /// Samples used in the fit.
    pub samples: usize,
    /// RMS residual of the fit over the samples used.
    pub rms_residual: f64,
}

/// Calibrate from an endurance record (hover at z_traj from a full battery until the
/// estimate saturates): `times` in s from take-off, `losses` the normalized
/// `thrust_loss_est`. Target loss 0.30.
pub fn calibrate(times: &[f64], losses: &[f64]) -> Result<Calibration, MissionError> {
    calibrate_with_target(times, losses, DEFAULT_TARGET_LOSS)
}

/// [`calibrate`] with another design landing loss.
pub fn calibrate_with_target(
    times: &[f64],
    losses: &[f64],
    target_loss: f64,
) -> Result<Calibration, MissionError> {
    check_record(times, losses)?;
    if !(target_loss.is_finite() && target_loss > 0.0 && target_loss < 1.0) {
        return Err(MissionError::data(format!(
            "target loss must be in (0, 1), got {target_loss}"
        )));
    }
    let max_loss = losses.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // Saturation (the projection operator's bound): cut the flat tail, which carries no
    // information about the battery and would bend the last piece.
    // 2% of the range below the maximum, so noise on the plateau does not move the cut.
    let min_loss = losses.iter().copied().fold(f64::INFINITY, f64::min);
    let tol = (0.02 * (max_loss - min_loss)).max(1e-4);
    let first_max = running_max(losses)
        .iter()
        .position(|&l| l >= max_loss - tol)
        .unwrap_or(losses.len() - 1);
    let flat_tail = times[times.len() - 1] - times[first_max];
    let (end, saturation_time) =
        if first_max + 1 < losses.len() && flat_tail > 0.01 * (times[times.len() - 1] - times[0]) {
            (first_max + 1, Some(times[first_max]))
        } else {
            (losses.len(), None)
        };
    let (t, l) = (&times[..end], &losses[..end]);
    let curve = ThrustLossCurve::fit(t, l)?;
    let t_batt = curve.time_at(target_loss).ok_or_else(|| {
        MissionError::data(format!(
            "endurance record: the fitted loss never reaches {target_loss} (maximum {:.4}); \
             hover longer or raise theta_max so the estimate can reach it",
            curve.values[3]
        ))
    })?;
    let rms_residual = (t
        .iter()
        .zip(l)
        .map(|(&ti, &li)| (curve.eval(ti) - li).powi(2))
        .sum::<f64>()
        / t.len() as f64)
        .sqrt();
    let cal = Calibration {
        format_version: CALIBRATION_FORMAT_VERSION,
        curve,
        t_batt,
        target_loss,
        max_loss,
        saturation_time,
        samples: end,
        rms_residual,
    };
    // What is written out must be what a reader accepts.
    cal.validate()
        .map_err(|e| MissionError::data(format!("endurance record: the calibration {e}")))?;
    Ok(cal)
}

impl Calibration {
    /// Check a calibration read from a file: the curve ([`ThrustLossCurve::validate`]),
    /// `t_batt` and `saturation_time` in (0, [`MAX_CALIBRATION_TIME`]], `target_loss` in
    /// (0, 1), `max_loss` in [0, 1), `rms_residual` finite and >= 0.
    pub fn validate(&self) -> Result<(), String> {
        self.curve.validate()?;
        let time = |name: &str, t: f64| {
            if t.is_finite() && t > 0.0 && t <= MAX_CALIBRATION_TIME {
                Ok(())
            } else {
                Err(format!(
                    "{name} must be a time in (0, {MAX_CALIBRATION_TIME}] s, got {t}"
                ))
            }
        };
        time("t_batt", self.t_batt)?;
        if let Some(t) = self.saturation_time {
            time("saturation_time", t)?;
        }
        if !(self.target_loss > 0.0 && self.target_loss < 1.0) {
            return Err(format!(
                "target_loss must lie in (0, 1), got {}",
                self.target_loss
            ));
        }
        if !(0.0..1.0).contains(&self.max_loss) {
            return Err(format!(
                "max_loss is a thrust loss and must lie in [0, 1), got {}",
                self.max_loss
            ));
        }
        if !(self.rms_residual.is_finite() && self.rms_residual >= 0.0) {
            return Err(format!(
                "rms_residual must be finite and >= 0, got {}",
                self.rms_residual
            ));
        }
        Ok(())
    }

    /// JSON text (pretty) of the calibration.
    pub fn to_json_string(&self) -> String {
        serde_json::to_string_pretty(self).expect("calibration serializes")
    }

    /// Parse and validate calibration JSON; `source` names it in errors.
    pub fn from_json_str(text: &str, source: &str) -> Result<Self, MissionError> {
        let err = |m: String| MissionError::File {
            path: source.to_string(),
            message: m,
        };
        let cal: Calibration = serde_json::from_str(text)
            .map_err(|e| err(format!("malformed calibration JSON: {e}")))?;
        if cal.format_version != CALIBRATION_FORMAT_VERSION {
            return Err(err(format!(
                "calibration format version {} is not supported (expected {})",
                cal.format_version, CALIBRATION_FORMAT_VERSION
            )));
        }
        cal.validate().map_err(err)?;
        Ok(cal)
    }

    /// Read a calibration file that parameter `parameter` names (or the shipped resource),
    /// by [`quad_core::files::read_parameter_file`]; every error names the file.
    pub fn from_json_file(parameter: &str, path: impl AsRef<FsPath>) -> Result<Self, MissionError> {
        let path = path.as_ref();
        let text = quad_core::files::read_parameter_file(parameter, path).map_err(|e| {
            MissionError::file(
                path,
                format!("cannot read calibration ({}): {}", e.parameter, e.reason),
            )
        })?;
        Self::from_json_str(&text, &path.display().to_string())
    }
}

/// Eq. (44): the return threshold as a function of the distance to the pad.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReturnThreshold {
    /// dT_fun.
    pub curve: ThrustLossCurve,
    /// T_batt, s.
    pub t_batt: f64,
    /// T_land, s.
    pub t_land: f64,
    /// K, the safety scale factor.
    pub k_safety: f64,
    /// dT_M^Max.
    pub dt_m_max: f64,
}

impl ReturnThreshold {
    /// From a calibration and the mission parameters `T_land`, `K`, `dT_M^Max`.
    pub fn new(cal: &Calibration, t_land: f64, k_safety: f64, dt_m_max: f64) -> Self {
        ReturnThreshold {
            curve: cal.curve.clone(),
            t_batt: cal.t_batt,
            t_land,
            k_safety,
            dt_m_max,
        }
    }

    /// dT_M = min(dT_M_max, dT_fun(K (T_batt - T_land - |Psi_perp| / v_M))), eq. (44).
    pub fn dt_m(&self, psi_perp_norm: f64, v_m: f64) -> f64 {
        let t_dist = psi_perp_norm / v_m;
        let arg = self.k_safety * (self.t_batt - self.t_land - t_dist);
        self.dt_m_max.min(self.curve.eval(arg))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic endurance test: fast initial rise to ~10%, linear to ~20%, steep
    /// collapse, saturation at 0.45 (the projection bound).
    pub(crate) fn synthetic_record(t_end: f64, n: usize, noise: f64) -> (Vec<f64>, Vec<f64>) {
        let mut seed: u64 = 12345;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let times: Vec<f64> = (0..n).map(|i| t_end * i as f64 / (n - 1) as f64).collect();
        let losses = times
            .iter()
            .map(|&t| {
                let x = t / 500.0;
                let l =
                    0.10 * (1.0 - (-x / 0.03).exp()) + 0.10 * x + 0.25 * ((x - 1.0) / 0.04).exp();
                l.min(0.45) + noise * rnd()
            })
            .collect();
        (times, losses)
    }

    #[test]
    fn fit_is_monotone_c1_and_accurate() {
        let (t, l) = synthetic_record(560.0, 2000, 0.0);
        let c = ThrustLossCurve::fit(&t, &l).unwrap();
        c.validate().unwrap();
        // Breakpoints at the 0.10 / 0.20 crossings.
        let b1 = c.knots[1];
        let b2 = c.knots[2];
        assert!(b1 > 20.0 && b1 < 100.0, "b1 = {b1}");
        assert!(b2 > 400.0 && b2 < 480.0, "b2 = {b2}");
        let mut prev = f64::NEG_INFINITY;
        for k in 0..=10_000 {
            let ti = -50.0 + 700.0 * k as f64 / 10_000.0;
            let v = c.eval(ti);
            assert!(v >= prev - 1e-15, "not monotone at {ti}");
            prev = v;
        }
        for &b in &c.knots[1..3] {
            let d = 1e-6;
            assert!((c.eval(b - d) - c.eval(b + d)).abs() < 1e-6);
            let sl = (c.eval(b - d) - c.eval(b - 2.0 * d)) / d;
            let sr = (c.eval(b + 2.0 * d) - c.eval(b + d)) / d;
            assert!((sl - sr).abs() < 1e-4, "slope jump at {b}: {sl} vs {sr}");
        }
        // Centre piece near-linear, fit accurate to < 1% in the centre.
        for &ti in &[150.0, 250.0, 350.0, 420.0] {
            let x: f64 = ti / 500.0;
            let truth =
                0.10 * (1.0 - (-x / 0.03).exp()) + 0.10 * x + 0.25 * ((x - 1.0) / 0.04).exp();
            assert!(
                (c.eval(ti) - truth).abs() < 0.01,
                "at {ti}: {} vs {truth}",
                c.eval(ti)
            );
        }
        assert_eq!(c.eval(-10.0), c.values[0]);
        assert_eq!(c.eval(1e6), c.values[3]);
    }

    #[test]
    fn calibrate_cuts_saturation_and_finds_t_batt() {
        let (t, l) = synthetic_record(700.0, 3500, 0.003);
        let cal = calibrate(&t, &l).unwrap();
        let sat = cal.saturation_time.expect("saturates");
        assert!(sat > 490.0 && sat < 505.0, "sat {sat}");
        // Truth: 0.1 + 0.1 x + 0.25 exp((x-1)/0.04) = 0.30 at x = 0.963 (t = 481.7 s).
        assert!(
            cal.t_batt > 470.0 && cal.t_batt < 495.0,
            "t_batt {}",
            cal.t_batt
        );
        assert!((cal.curve.eval(cal.t_batt) - 0.30).abs() < 1e-6);
        assert!(cal.rms_residual < 0.01, "rms {}", cal.rms_residual);
        // JSON round trip, and file errors name the file.
        let js = cal.to_json_string();
        let back = Calibration::from_json_str(&js, "x.json").unwrap();
        // serde_json (without its float_roundtrip feature) may parse a float 1 ulp off.
        assert!((back.t_batt - cal.t_batt).abs() < 1e-12);
        for k in 0..4 {
            assert!((back.curve.values[k] - cal.curve.values[k]).abs() < 1e-15);
        }
        let dir = std::env::temp_dir().join(format!("quadfmu_cal_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("cal.json");
        std::fs::write(&f, &js).unwrap();
        let back = Calibration::from_json_file("calibration_file", &f).unwrap();
        assert!((back.curve.eval(300.0) - cal.curve.eval(300.0)).abs() < 1e-14);
        std::fs::write(&f, "{").unwrap();
        let e = Calibration::from_json_file("calibration_file", &f)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cal.json") && e.contains("malformed"), "{e}");
        let mut bad = cal.clone();
        bad.curve.knots[2] = bad.curve.knots[1];
        std::fs::write(&f, bad.to_json_string()).unwrap();
        let e = Calibration::from_json_file("calibration_file", &f)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cal.json") && e.contains("knots"), "{e}");
        let e = Calibration::from_json_file("calibration_file", dir.join("nope.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("nope.json"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn calibration_values_outside_the_physical_range_are_refused_with_the_reason() {
        let (t, l) = synthetic_record(600.0, 601, 0.0);
        let cal = calibrate(&t, &l).unwrap();
        cal.validate().unwrap();
        let refused = |f: &dyn Fn(&mut Calibration), want: &str| {
            let mut c = cal.clone();
            f(&mut c);
            let e = Calibration::from_json_str(&c.to_json_string(), "c.json")
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("c.json") && e.contains(want),
                "{e} should say {want}"
            );
        };
        // Negative losses would give a negative dT_M: the vehicle would return at once.
        refused(
            &|c| c.curve.values = [-10.0, -5.0, -1.0, -0.5],
            "must lie in [0, 1), got -10",
        );
        refused(&|c| c.curve.values[3] = 1.0, "must lie in [0, 1), got 1");
        refused(
            &|c| c.curve.knots[0] = -5.0,
            "knot times must lie in [0, 1000000]",
        );
        refused(
            &|c| c.curve.knots[3] = 2e6,
            "knot times must lie in [0, 1000000]",
        );
        refused(&|c| c.t_batt = 1e7, "t_batt must be a time in (0, 1000000]");
        refused(&|c| c.t_batt = 0.0, "t_batt must be a time");
        refused(&|c| c.saturation_time = Some(-1.0), "saturation_time");
        refused(&|c| c.target_loss = 1.5, "target_loss");
        refused(&|c| c.max_loss = -0.1, "max_loss");
        refused(&|c| c.rms_residual = -1.0, "rms_residual");
        refused(&|c| c.curve.slopes[1] = -1e-3, "not monotone");
    }

    #[test]
    fn the_fit_never_gives_a_negative_loss() {
        // A record starting just below 0 (an estimate with an offset, and noise): the
        // least-squares value at the first knot falls below 0; the fitted curve starts at
        // 0 or above, so the fit passes validate.
        let (t, l) = synthetic_record(600.0, 601, 0.002);
        let l: Vec<f64> = l.iter().map(|x| x - 0.02).collect();
        let cal = calibrate(&t, &l).unwrap();
        assert!(cal.curve.values[0] >= 0.0, "{:?}", cal.curve.values);
        cal.validate().unwrap();
    }

    #[test]
    fn calibrate_errors() {
        // Saturating below 0.30.
        let t: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let l: Vec<f64> = t.iter().map(|&x| (0.002 * x).min(0.15)).collect();
        let e = calibrate(&t, &l).unwrap_err().to_string();
        assert!(e.contains("never reaches 0.3"), "{e}");
        assert!(calibrate(&t[..5], &l[..5]).is_err());
        let mut l2 = l.clone();
        l2[3] = f64::NAN;
        assert!(calibrate(&t, &l2)
            .unwrap_err()
            .to_string()
            .contains("sample 3"));
        let mut t2 = t.clone();
        t2[10] = t2[9];
        assert!(calibrate(&t2, &l)
            .unwrap_err()
            .to_string()
            .contains("increase"));
    }

    #[test]
    fn threshold_eq44() {
        let (t, l) = synthetic_record(700.0, 3500, 0.0);
        let cal = calibrate(&t, &l).unwrap();
        let thr = ReturnThreshold::new(&cal, 10.0, 0.9, 0.20);
        // Hand value: the formula with the fitted curve.
        let want = 0.20f64.min(cal.curve.eval(0.9 * (cal.t_batt - 10.0 - 4.0 / 0.8)));
        assert_eq!(thr.dt_m(4.0, 0.8), want);
        // Never above dT_M_max, non-increasing with distance.
        let mut prev = f64::INFINITY;
        for k in 0..200 {
            let d = k as f64 * 2.0;
            let v = thr.dt_m(d, 0.8);
            assert!(v <= 0.20 && v <= prev + 1e-15);
            prev = v;
        }
        // Far away the threshold drops below dT_M_max (return earlier).
        assert!(thr.dt_m(200.0, 0.8) < thr.dt_m(0.0, 0.8));
        assert_eq!(
            thr.dt_m(0.0, 0.8),
            cal.curve.eval(0.9 * (cal.t_batt - 10.0)).min(0.2)
        );
        // K = 1, T_land = 0, at the pad: dT_fun(T_batt) = 0.30, capped at dT_M_max.
        let thr1 = ReturnThreshold::new(&cal, 0.0, 1.0, 0.20);
        assert_eq!(thr1.dt_m(0.0, 0.8), 0.20);
        let thr2 = ReturnThreshold::new(&cal, 0.0, 1.0, 0.32);
        assert!((thr2.dt_m(0.0, 0.8) - 0.30).abs() < 1e-6);
    }
}
