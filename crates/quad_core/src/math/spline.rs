//! Least-squares cubic splines (B-spline basis), as used for the thrust-loss curve of the
//! paper's Fig. 2a (section 2.3: "least-squares spline approximation ... placing two nodes at
//! 10% and 90%") and, later, for the mission manager's thrust-loss-versus-hover-time fit
//! (three pieces, [`fit_three_pieces`]).
//!
//! Construction ([`CubicSpline::fit`]):
//! - boundary knots at the data range `a = min(xs)`, `b = max(xs)`, each repeated 4 times,
//!   the given interior knots once (clamped cubic B-spline basis, `m + 4` functions for `m`
//!   interior knots, Cox-de Boor recursion);
//! - coefficients minimise `sum_i (s(x_i) - y_i)^2` (unweighted), solved by Householder QR
//!   of the design matrix (no normal equations);
//! - the result is stored in piecewise-polynomial form: on piece `j` (between consecutive
//!   breaks `a, k_1, ..., k_m, b`), `s(x) = c0 + c1 t + c2 t^2 + c3 t^3`, `t = x - break_j`.
//!   Outside `[a, b]` the end polynomials are extended (callers that must not extrapolate
//!   clamp their argument first).
//!
//! Evaluation is allocation-free (a short scan over the breaks and Horner's rule).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Why a spline fit was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum SplineError {
    /// `xs` and `ys` have different lengths.
    LengthMismatch { xs: usize, ys: usize },
    /// A data value or knot is NaN or infinite.
    NonFinite,
    /// Fewer distinct abscissae than basis functions.
    TooFewPoints { distinct: usize, needed: usize },
    /// Interior knots must be strictly increasing and strictly inside the data range.
    BadKnots { knots: Vec<f64>, lo: f64, hi: f64 },
    /// The data leave some basis function undetermined (no points in some knot interval).
    Singular,
}

impl fmt::Display for SplineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SplineError::LengthMismatch { xs, ys } => {
                write!(f, "spline fit: {xs} abscissae but {ys} ordinates")
            }
            SplineError::NonFinite => write!(f, "spline fit: data contain NaN or infinity"),
            SplineError::TooFewPoints { distinct, needed } => write!(
                f,
                "spline fit: {distinct} distinct abscissae, at least {needed} needed"
            ),
            SplineError::BadKnots { knots, lo, hi } => write!(
                f,
                "spline fit: interior knots {knots:?} must be strictly increasing and \
                 strictly inside the data range ({lo}, {hi})"
            ),
            SplineError::Singular => write!(
                f,
                "spline fit: the data do not determine the spline (some knot interval \
                 has too few points)"
            ),
        }
    }
}

impl std::error::Error for SplineError {}

/// A cubic spline in piecewise-polynomial form, with the RMS residual of its fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CubicSpline {
    /// Breaks `a, k_1, ..., k_m, b` (strictly increasing).
    breaks: Vec<f64>,
    /// Per piece `[c0, c1, c2, c3]` in the local variable `t = x - breaks[j]`.
    coeffs: Vec<[f64; 4]>,
    /// sqrt(mean((s(x_i) - y_i)^2)) over the fitted data.
    rms_residual: f64,
}

/// Index of the knot span containing `x` and the 4 non-zero cubic B-spline values there
/// (The NURBS Book, algorithms A2.1/A2.2). `t` is the clamped knot vector.
fn basis_funs(t: &[f64], x: f64) -> (usize, [f64; 4]) {
    const P: usize = 3;
    let n = t.len() - P - 1; // number of basis functions
                             // Span: largest i in [P, n-1] with t[i] <= x (x = b maps to the last span).
    let mut span = P;
    while span < n - 1 && x >= t[span + 1] {
        span += 1;
    }
    let mut nb = [0.0; 4];
    let mut left = [0.0; 4];
    let mut right = [0.0; 4];
    nb[0] = 1.0;
    for j in 1..=P {
        left[j] = x - t[span + 1 - j];
        right[j] = t[span + j] - x;
        let mut saved = 0.0;
        for r in 0..j {
            let den = right[r + 1] + left[j - r];
            let temp = if den != 0.0 { nb[r] / den } else { 0.0 };
            nb[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        nb[j] = saved;
    }
    (span, nb)
}

impl CubicSpline {
    /// Least-squares cubic spline through `(xs, ys)` with the given interior knots; boundary
    /// knots at the data range. Needs at least `interior_knots.len() + 4` distinct abscissae
    /// spread so that every basis function is determined.
    pub fn fit(xs: &[f64], ys: &[f64], interior_knots: &[f64]) -> Result<Self, SplineError> {
        if xs.len() != ys.len() {
            return Err(SplineError::LengthMismatch {
                xs: xs.len(),
                ys: ys.len(),
            });
        }
        if xs
            .iter()
            .chain(ys)
            .chain(interior_knots)
            .any(|v| !v.is_finite())
        {
            return Err(SplineError::NonFinite);
        }
        let nb = interior_knots.len() + 4;
        let mut sorted: Vec<f64> = xs.to_vec();
        sorted.sort_by(f64::total_cmp);
        sorted.dedup();
        if sorted.len() < nb {
            return Err(SplineError::TooFewPoints {
                distinct: sorted.len(),
                needed: nb,
            });
        }
        let (a, b) = (sorted[0], sorted[sorted.len() - 1]);
        let mut prev = a;
        for &k in interior_knots {
            if k <= prev || k >= b {
                return Err(SplineError::BadKnots {
                    knots: interior_knots.to_vec(),
                    lo: a,
                    hi: b,
                });
            }
            prev = k;
        }
        let mut t = Vec::with_capacity(nb + 4);
        t.extend_from_slice(&[a; 4]);
        t.extend_from_slice(interior_knots);
        t.extend_from_slice(&[b; 4]);

        let mut design = DMatrix::<f64>::zeros(xs.len(), nb);
        for (i, &x) in xs.iter().enumerate() {
            let (span, n) = basis_funs(&t, x);
            for (k, v) in n.iter().enumerate() {
                design[(i, span - 3 + k)] = *v;
            }
        }
        let rhs = DVector::from_column_slice(ys);
        let qr = design.clone().qr();
        let r = qr.r();
        let max_diag = (0..nb).map(|i| r[(i, i)].abs()).fold(0.0, f64::max);
        if (0..nb).any(|i| r[(i, i)].abs() <= 1e-10 * max_diag) {
            return Err(SplineError::Singular);
        }
        let qtb = qr.q().transpose() * &rhs;
        let coef = r
            .solve_upper_triangular(&qtb)
            .ok_or(SplineError::Singular)?;
        let fitted = &design * &coef;
        let rms = ((fitted - rhs).norm_squared() / xs.len() as f64).sqrt();

        // Piecewise-polynomial form: on each piece, interpolate the B-spline at 4 points
        // (u = 0, 1/3, 2/3, 1) and convert to monomials in t = x - left.
        let mut breaks = Vec::with_capacity(interior_knots.len() + 2);
        breaks.push(a);
        breaks.extend_from_slice(interior_knots);
        breaks.push(b);
        let eval_bspline = |x: f64| -> f64 {
            let (span, n) = basis_funs(&t, x);
            (0..4).map(|k| n[k] * coef[span - 3 + k]).sum()
        };
        let mut coeffs = Vec::with_capacity(breaks.len() - 1);
        for w in breaks.windows(2) {
            let (l, h) = (w[0], w[1]);
            let wd = h - l;
            // Evaluate strictly inside the piece for the inner points; the end points belong
            // to the piece by continuity (the spline is C2).
            let f0 = eval_bspline(l);
            let f1 = eval_bspline(l + wd / 3.0);
            let f2 = eval_bspline(l + 2.0 * wd / 3.0);
            let f3 = eval_bspline(h);
            // Monomial coefficients in u in [0, 1] from values at u = 0, 1/3, 2/3, 1.
            let d0 = f0;
            let d1 = (-11.0 * f0 + 18.0 * f1 - 9.0 * f2 + 2.0 * f3) / 2.0;
            let d2 = 9.0 * (2.0 * f0 - 5.0 * f1 + 4.0 * f2 - f3) / 2.0;
            let d3 = 27.0 * (-f0 + 3.0 * f1 - 3.0 * f2 + f3) / 6.0;
            coeffs.push([d0, d1 / wd, d2 / (wd * wd), d3 / (wd * wd * wd)]);
        }
        Ok(CubicSpline {
            breaks,
            coeffs,
            rms_residual: rms,
        })
    }

    /// Piece index for `x` (end pieces extended outside the range): the number of interior
    /// breaks at or below `x` (0 for NaN), counted from the top, where a discharge starts.
    #[inline]
    fn piece(&self, x: f64) -> usize {
        let interior = &self.breaks[1..self.coeffs.len()];
        interior.iter().rposition(|&b| x >= b).map_or(0, |k| k + 1)
    }

    /// s(x).
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let j = self.piece(x);
        let c = &self.coeffs[j];
        let t = x - self.breaks[j];
        c[0] + t * (c[1] + t * (c[2] + t * c[3]))
    }

    /// s'(x).
    pub fn derivative(&self, x: f64) -> f64 {
        let j = self.piece(x);
        let c = &self.coeffs[j];
        let t = x - self.breaks[j];
        c[1] + t * (2.0 * c[2] + t * 3.0 * c[3])
    }

    /// The data range `(a, b)` the spline was fitted on.
    pub fn range(&self) -> (f64, f64) {
        (self.breaks[0], self.breaks[self.breaks.len() - 1])
    }

    /// Breaks `a, k_1, ..., k_m, b`.
    pub fn breaks(&self) -> &[f64] {
        &self.breaks
    }

    /// Per-piece monomial coefficients `[c0, c1, c2, c3]` in `t = x - breaks[j]`.
    pub fn coefficients(&self) -> &[[f64; 4]] {
        &self.coeffs
    }

    /// RMS residual of the least-squares fit over its data.
    pub fn rms_residual(&self) -> f64 {
        self.rms_residual
    }

    /// Exact (min, max) of s'(x) over the fitted range (each piece's derivative is a
    /// quadratic: end points and the vertex).
    pub fn derivative_bounds(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (j, c) in self.coeffs.iter().enumerate() {
            let w = self.breaks[j + 1] - self.breaks[j];
            let d = |t: f64| c[1] + t * (2.0 * c[2] + t * 3.0 * c[3]);
            let mut consider = |v: f64| {
                lo = lo.min(v);
                hi = hi.max(v);
            };
            consider(d(0.0));
            consider(d(w));
            if c[3] != 0.0 {
                let tv = -c[2] / (3.0 * c[3]);
                if tv > 0.0 && tv < w {
                    consider(d(tv));
                }
            }
        }
        (lo, hi)
    }

    /// True when s is non-increasing on its range (s' <= `tol` everywhere).
    pub fn is_non_increasing(&self, tol: f64) -> bool {
        self.derivative_bounds().1 <= tol
    }

    /// True when s is non-decreasing on its range (s' >= -`tol` everywhere).
    pub fn is_non_decreasing(&self, tol: f64) -> bool {
        self.derivative_bounds().0 >= -tol
    }

    /// The smallest x in the fitted range with s(x) = y, if any (bisection to machine
    /// precision inside the first piece whose end values bracket y). Meant for monotone
    /// splines (e.g. "hover time at which the loss reaches 30%").
    pub fn solve(&self, y: f64) -> Option<f64> {
        if !y.is_finite() {
            return None;
        }
        for j in 0..self.coeffs.len() {
            let (mut l, mut h) = (self.breaks[j], self.breaks[j + 1]);
            let (fl, fh) = (self.eval(l) - y, self.eval(h) - y);
            if fl == 0.0 {
                return Some(l);
            }
            if fl * fh > 0.0 {
                continue;
            }
            let sl = fl.signum();
            for _ in 0..200 {
                let m = 0.5 * (l + h);
                if m <= l || m >= h {
                    break;
                }
                if (self.eval(m) - y).signum() == sl {
                    l = m;
                } else {
                    h = m;
                }
            }
            return Some(0.5 * (l + h));
        }
        None
    }
}

/// Three-piece least-squares cubic spline with interior knots at `a + f (b - a)` and
/// `b - f (b - a)` (f = `edge_fraction`, in (0, 0.5)): a nearly linear centre piece and two
/// non-linear end pieces, as the paper fits its thrust-loss curves (f = 0.1 gives the Fig. 2a
/// knots on a [0, 1] range). The mission manager uses it for thrust loss versus hover time.
pub fn fit_three_pieces(
    xs: &[f64],
    ys: &[f64],
    edge_fraction: f64,
) -> Result<CubicSpline, SplineError> {
    let (a, b) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    if !(a.is_finite() && b.is_finite() && edge_fraction.is_finite()) {
        return Err(SplineError::NonFinite);
    }
    if !(edge_fraction > 0.0 && edge_fraction < 0.5) {
        return Err(SplineError::BadKnots {
            knots: vec![a + edge_fraction * (b - a), b - edge_fraction * (b - a)],
            lo: a,
            hi: b,
        });
    }
    CubicSpline::fit(
        xs,
        ys,
        &[a + edge_fraction * (b - a), b - edge_fraction * (b - a)],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_point_falls_in_the_piece_of_the_breaks_below_it() {
        let xs: Vec<f64> = (0..=20).map(|i| i as f64 * 0.05).collect();
        let ys: Vec<f64> = xs.iter().map(|x| x * x).collect();
        let s = CubicSpline::fit(&xs, &ys, &[0.1, 0.9]).unwrap();
        let cases = [
            (-1.0, 0),
            (0.0, 0),
            (0.0999, 0),
            (0.1, 1),
            (0.5, 1),
            (0.9, 2),
            (1.0, 2),
            (7.0, 2),
            (f64::NAN, 0),
        ];
        for (x, piece) in cases {
            assert_eq!(s.piece(x), piece, "x = {x}");
        }
    }

    #[test]
    fn reproduces_a_cubic_exactly() {
        // Any cubic lies in the spline space: residual ~ 0 and exact evaluation.
        let f = |x: f64| 1.0 - 2.0 * x + 0.5 * x * x - 0.25 * x * x * x;
        let xs: Vec<f64> = (0..21).map(|i| i as f64 * 0.1).collect();
        let ys: Vec<f64> = xs.iter().map(|&x| f(x)).collect();
        let s = CubicSpline::fit(&xs, &ys, &[0.5, 1.2]).unwrap();
        assert!(s.rms_residual() < 1e-13, "{}", s.rms_residual());
        for i in 0..=40 {
            let x = i as f64 * 0.05;
            assert!((s.eval(x) - f(x)).abs() < 1e-12);
            let df = -2.0 + x - 0.75 * x * x;
            assert!((s.derivative(x) - df).abs() < 1e-10);
        }
        assert!(s.is_non_increasing(0.0));
        assert!(!s.is_non_decreasing(0.0));
    }

    #[test]
    fn spline_is_c2_at_knots_and_fits_noisy_data() {
        let xs: Vec<f64> = (0..101).map(|i| i as f64 / 100.0).collect();
        let ys: Vec<f64> = xs
            .iter()
            .enumerate()
            .map(|(i, &x)| (1.0 + x - 2.0 * x * x * x) + if i % 2 == 0 { 0.01 } else { -0.01 })
            .collect();
        let s = fit_three_pieces(&xs, &ys, 0.1).unwrap();
        assert_eq!(s.breaks(), &[0.0, 0.1, 0.9, 1.0]);
        // The underlying cubic is in the spline space and leaves exactly the noise (RMS
        // 0.01); least squares can only do better, and by little on alternating noise.
        assert!(s.rms_residual() <= 0.01 + 1e-12, "{}", s.rms_residual());
        assert!(s.rms_residual() > 0.009, "{}", s.rms_residual());
        for &k in &[0.1, 0.9] {
            let e = 1e-9;
            assert!((s.eval(k - e) - s.eval(k + e)).abs() < 1e-8);
            assert!((s.derivative(k - e) - s.derivative(k + e)).abs() < 1e-6);
        }
        // Least squares optimality: perturbing the fit increases the residual sum.
        let sse = |g: &dyn Fn(f64) -> f64| -> f64 {
            xs.iter().zip(&ys).map(|(&x, &y)| (g(x) - y).powi(2)).sum()
        };
        let base = sse(&|x| s.eval(x));
        assert!(sse(&|x| s.eval(x) + 1e-3) > base);
        assert!(sse(&|x| s.eval(x) * (1.0 + 1e-3)) > base);
    }

    #[test]
    fn solve_inverts_a_monotone_spline() {
        let xs: Vec<f64> = (0..50).map(|i| i as f64 * 12.0).collect();
        let ys: Vec<f64> = xs
            .iter()
            .map(|&x| 0.05 + 0.3 * (x / 600.0).powi(2))
            .collect();
        let s = fit_three_pieces(&xs, &ys, 0.1).unwrap();
        assert!(s.is_non_decreasing(1e-12));
        let t = s.solve(0.30).unwrap();
        let exact = 600.0 * (0.25f64 / 0.3).sqrt();
        assert!((t - exact).abs() < 1e-6, "{t} vs {exact}");
        assert!(s.solve(1.0).is_none());
    }

    #[test]
    fn refuses_bad_input() {
        let xs = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0];
        let ys = [0.0; 6];
        assert!(matches!(
            CubicSpline::fit(&xs, &ys[..5], &[0.5]),
            Err(SplineError::LengthMismatch { .. })
        ));
        assert!(matches!(
            CubicSpline::fit(&xs, &ys, &[0.5, 0.3]),
            Err(SplineError::BadKnots { .. })
        ));
        assert!(matches!(
            CubicSpline::fit(&xs, &ys, &[0.0]),
            Err(SplineError::BadKnots { .. })
        ));
        assert!(matches!(
            CubicSpline::fit(&xs[..4], &ys[..4], &[0.5]),
            Err(SplineError::TooFewPoints { .. })
        ));
        // Enough points but none between the knots 0.45 and 0.55: singular.
        let xs2 = [0.0, 0.1, 0.2, 0.3, 0.4, 0.6, 0.7, 0.8, 0.9, 1.0];
        let ys2 = [0.0; 10];
        assert!(matches!(
            CubicSpline::fit(&xs2, &ys2, &[0.42, 0.45, 0.5, 0.55, 0.58]),
            Err(SplineError::Singular)
        ));
        assert!(matches!(
            CubicSpline::fit(&[f64::NAN; 6], &ys, &[0.5]),
            Err(SplineError::NonFinite)
        ));
    }
}
