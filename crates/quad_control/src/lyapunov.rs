//! The continuous Lyapunov equation `P A + A' P = -Q`, eqs. (27), (30), (34).
//!
//! Solved once at initialization by vectorization: with column-major `vec`,
//! `vec(P A) = (A' (x) I) vec(P)` and `vec(A' P) = (I (x) A') vec(P)`, so
//! `(A' (x) I + I (x) A') vec(P) = -vec(Q)`, an `N^2 x N^2` linear system (36 x 36 for the
//! 6-state position loop) solved by LU with partial pivoting. The solution is then checked:
//! finite, symmetric (it is symmetrized, the asymmetry before is bounded), small relative
//! residual, and positive definite (Cholesky). For `Q > 0` a positive definite solution
//! exists if and only if `A` is Hurwitz, so a failed check means the gains are unstable.

use nalgebra::{DMatrix, DVector, SMatrix};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Relative residual above which a solution is rejected.
pub const RESIDUAL_TOLERANCE: f64 = 1e-9;

/// Why a Lyapunov equation has no acceptable solution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum LyapunovError {
    /// `A` or `Q` contains NaN or infinity.
    NotFinite,
    /// `Q` is not symmetric positive definite.
    QNotPositiveDefinite,
    /// The linear system is singular: `A` has eigenvalues with `l_i + l_j = 0`
    /// (for example a zero eigenvalue, a zero gain).
    Singular,
    /// The solution is not positive definite: `A` is not Hurwitz.
    NotPositiveDefinite,
    /// The solution does not satisfy the equation to [`RESIDUAL_TOLERANCE`]
    /// (ill-conditioned `A`).
    Residual(f64),
}

impl fmt::Display for LyapunovError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LyapunovError::NotFinite => write!(f, "the matrices contain NaN or infinity"),
            LyapunovError::QNotPositiveDefinite => {
                write!(f, "Q is not symmetric positive definite")
            }
            LyapunovError::Singular => write!(
                f,
                "singular equation: the system matrix has eigenvalues summing to zero (a zero gain?)"
            ),
            LyapunovError::NotPositiveDefinite => write!(
                f,
                "the solution P is not positive definite: the system matrix is not Hurwitz"
            ),
            LyapunovError::Residual(r) => {
                write!(f, "relative residual {r:e} too large (ill-conditioned gains)")
            }
        }
    }
}

impl std::error::Error for LyapunovError {}

/// A checked solution of `P A + A' P = -Q`.
#[derive(Debug, Clone, PartialEq)]
pub struct LyapunovSolution<const N: usize> {
    /// The symmetric positive definite solution.
    pub p: SMatrix<f64, N, N>,
    /// `max|P A + A' P + Q| / max|Q|` after symmetrization.
    pub residual: f64,
    /// `max|P - P'| / max|P|` of the raw solution (before symmetrization).
    pub asymmetry: f64,
}

fn max_abs<const N: usize>(m: &SMatrix<f64, N, N>) -> f64 {
    m.iter().fold(0.0_f64, |acc, x| acc.max(x.abs()))
}

/// Solve `P A + A' P = -Q` for symmetric positive definite `P` and check the result.
pub fn solve_lyapunov<const N: usize>(
    a: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
) -> Result<LyapunovSolution<N>, LyapunovError> {
    if a.iter().chain(q.iter()).any(|x| !x.is_finite()) {
        return Err(LyapunovError::NotFinite);
    }
    let q_scale = max_abs(q);
    if q_scale == 0.0 || max_abs(&(q - q.transpose())) > 1e-12 * q_scale || q.cholesky().is_none() {
        return Err(LyapunovError::QNotPositiveDefinite);
    }
    let at = DMatrix::from_iterator(N, N, a.transpose().iter().copied());
    let id = DMatrix::<f64>::identity(N, N);
    let system = at.kronecker(&id) + id.kronecker(&at);
    let rhs = -DVector::from_iterator(N * N, q.iter().copied());
    let sol = system.lu().solve(&rhs).ok_or(LyapunovError::Singular)?;
    if sol.iter().any(|x| !x.is_finite()) {
        return Err(LyapunovError::Singular);
    }
    let raw = SMatrix::<f64, N, N>::from_iterator(sol.iter().copied());
    let p_scale = max_abs(&raw);
    if p_scale == 0.0 {
        return Err(LyapunovError::Singular);
    }
    let asymmetry = max_abs(&(raw - raw.transpose())) / p_scale;
    let p = (raw + raw.transpose()) * 0.5;
    let residual = max_abs(&(p * a + a.transpose() * p + q)) / q_scale;
    if !residual.is_finite() || residual > RESIDUAL_TOLERANCE || asymmetry > 1e-6 {
        return Err(LyapunovError::Residual(residual.max(asymmetry)));
    }
    if p.cholesky().is_none() {
        return Err(LyapunovError::NotPositiveDefinite);
    }
    Ok(LyapunovSolution {
        p,
        residual,
        asymmetry,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix6};

    #[test]
    fn known_2x2_solution() {
        // A = [[0, 1], [-a, -b]], Q = I: p12 = 1/(2a), p22 = (1 + 2 p12)/(2b),
        // p11 = b p12 + a p22 (solved by hand).
        let (a, b) = (12.5, 6.25);
        let am = Matrix2::new(0.0, 1.0, -a, -b);
        let sol = solve_lyapunov(&am, &Matrix2::identity()).unwrap();
        let p12 = 1.0 / (2.0 * a);
        let p22 = (1.0 + 2.0 * p12) / (2.0 * b);
        let p11 = b * p12 + a * p22;
        let expect = Matrix2::new(p11, p12, p12, p22);
        assert!(
            (sol.p - expect).abs().max() < 1e-12,
            "{} vs {}",
            sol.p,
            expect
        );
        assert!(sol.residual < 1e-12);
    }

    #[test]
    fn diagonal_and_6x6_residual() {
        // A = -diag(k): P = Q / (2k) for diagonal Q.
        let k = [1.0, 2.0, 5.0, 10.0, 20.0, 50.0];
        let a = Matrix6::from_diagonal(&nalgebra::Vector6::from_column_slice(&k)) * -1.0;
        let q = Matrix6::from_diagonal(&nalgebra::Vector6::new(4.0, 4.0, 4.0, 1.0, 1.0, 1.0));
        let sol = solve_lyapunov(&a, &q).unwrap();
        for i in 0..6 {
            assert!((sol.p[(i, i)] - q[(i, i)] / (2.0 * k[i])).abs() < 1e-14);
        }
        // A full (coupled, non-symmetric) Hurwitz matrix: check the residual directly.
        let mut a = Matrix6::zeros();
        for i in 0..6 {
            for j in 0..6 {
                a[(i, j)] = ((i * 7 + j * 3) % 5) as f64 * 0.3 - 0.6;
            }
            a[(i, i)] -= 4.0;
        }
        let sol = solve_lyapunov(&a, &Matrix6::identity()).unwrap();
        let r = sol.p * a + a.transpose() * sol.p + Matrix6::identity();
        assert!(r.abs().max() < 1e-10, "{r}");
        assert!(sol.p.cholesky().is_some());
        assert_eq!(sol.p, sol.p.transpose());
    }

    #[test]
    fn non_hurwitz_is_rejected() {
        // Unstable (negative stiffness): a solution exists but is indefinite.
        let am = Matrix2::new(0.0, 1.0, 3.0, -2.0);
        assert_eq!(
            solve_lyapunov(&am, &Matrix2::identity()).unwrap_err(),
            LyapunovError::NotPositiveDefinite
        );
        // Zero stiffness: singular.
        let am = Matrix2::new(0.0, 1.0, 0.0, -2.0);
        assert_eq!(
            solve_lyapunov(&am, &Matrix2::identity()).unwrap_err(),
            LyapunovError::Singular
        );
        // Anti-stable diagonal: P negative definite.
        let am = Matrix2::new(1.0, 0.0, 0.0, 2.0);
        assert_eq!(
            solve_lyapunov(&am, &Matrix2::identity()).unwrap_err(),
            LyapunovError::NotPositiveDefinite
        );
        // Bad Q and NaN.
        let am = Matrix2::new(-1.0, 0.0, 0.0, -2.0);
        assert_eq!(
            solve_lyapunov(&am, &Matrix2::new(1.0, 0.0, 0.0, -1.0)).unwrap_err(),
            LyapunovError::QNotPositiveDefinite
        );
        assert_eq!(
            solve_lyapunov(
                &Matrix2::new(f64::NAN, 0.0, 0.0, -1.0),
                &Matrix2::identity()
            )
            .unwrap_err(),
            LyapunovError::NotFinite
        );
    }
}
