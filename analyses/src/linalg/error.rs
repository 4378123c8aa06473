//! Typed errors of the numerical kernels: every message names the argument and, for
//! shape errors, both the expected and the actual shape.

use super::schur::SchurError;
use faer::Mat;

/// Why a numerical kernel refused or failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinalgError {
    /// An argument has the wrong shape.
    #[error("argument {arg}: expected {expected}, got {got}")]
    Shape {
        /// Argument name as in the routine's documentation (e.g. `B`).
        arg: &'static str,
        /// Expected shape, with the reason.
        expected: String,
        /// Actual shape.
        got: String,
    },
    /// An argument contains NaN or ±∞.
    #[error("argument {arg} has non-finite entries")]
    NotFinite {
        /// Argument name.
        arg: &'static str,
    },
    /// A matrix that must be nonsingular (or definite) is not.
    #[error("argument {arg} is singular or not positive definite: {detail}")]
    SingularArg {
        /// Argument name.
        arg: &'static str,
        /// Detail.
        detail: String,
    },
    /// The equation has no unique solution.
    #[error("no unique solution: {what}{detail}")]
    Singular {
        /// Which operator is singular.
        what: &'static str,
        /// The eigenvalues that make it singular (empty, or starting with ": ").
        detail: String,
    },
    /// A Schur decomposition failed.
    #[error("real Schur form of {0}: {1}")]
    Schur(&'static str, SchurError),
    /// A Riccati equation has no stabilising solution.
    #[error("no stabilising solution: {reason}")]
    NoStabilizingSolution {
        /// What was found (e.g. eigenvalues on the imaginary axis, unstable closed loop).
        reason: String,
    },
    /// An iteration did not converge.
    #[error("{method} did not converge in {iterations} iterations ({detail})")]
    NoConvergence {
        /// Method name.
        method: &'static str,
        /// Iterations performed.
        iterations: usize,
        /// Last convergence measure.
        detail: String,
    },
}

/// `m` must be square.
pub fn check_square(arg: &'static str, m: &Mat<f64>) -> Result<(), LinalgError> {
    if m.nrows() != m.ncols() {
        return Err(LinalgError::Shape {
            arg,
            expected: "a square matrix".into(),
            got: format!("{}×{}", m.nrows(), m.ncols()),
        });
    }
    Ok(())
}

/// `m` must have `rows × cols`.
pub fn check_shape(arg: &'static str, m: &Mat<f64>, rows: usize, cols: usize, why: &str) -> Result<(), LinalgError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(LinalgError::Shape {
            arg,
            expected: format!("{rows}×{cols} ({why})"),
            got: format!("{}×{}", m.nrows(), m.ncols()),
        });
    }
    Ok(())
}

/// `m` must be finite.
pub fn check_finite(arg: &'static str, m: &Mat<f64>) -> Result<(), LinalgError> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if !m[(i, j)].is_finite() {
                return Err(LinalgError::NotFinite { arg });
            }
        }
    }
    Ok(())
}
