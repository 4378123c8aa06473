//! Dense linear-algebra kernels, one file per problem.
//!
//! Built on faer where a general dense decomposition is needed; small fixed problems that
//! the analyses call millions of times (singular values of a 3×3 frequency response) have
//! their own allocation-free kernels here.

// The kernels follow LAPACK/SLICOT index notation (A[i][j], loops over k..n); rewriting
// them as iterator chains would obscure the correspondence with the references.
#![allow(clippy::needless_range_loop)]

pub mod error;
pub mod expm;
pub mod geneig;
pub mod lyapunov;
pub mod riccati;
pub mod schur;
pub mod svd_small;

pub use error::LinalgError;
pub use faer::c64;
