//! Loop analysis and control design of ACOSS-16 Section 6 ("Control Design").
//!
//! # Purpose
//! * [`transfer`] — transfer matrices evaluated at complex $s$ (modal sums and state
//!   space), small dense complex kernels (products, determinants, inverses).
//! * [`ilas`] — the baseline (ILAS) per-axis loops: rate feedback $k = 10^5$ and the
//!   lead–lag alternative $K(s) = 10^7 (s+1)/(s+100)$ on attitude (Fig. 6-1a..c): Bode
//!   data, gain crossovers, gain and phase margins, the positive-real phase check.
//! * [`rom`] — Steps 2–3 of the eight-step LQG procedure: a reduced-order model by
//!   truncation and $\sigma[\hat G^{-1}G - I]$ of the multiplicative perturbation (Fig. 6-7).
//! * [`lqg`] — Steps 4–8: $H = hC$ for the bandwidth (Fig. 6-8), the LQ loop
//!   $K_c(sI-A)^{-1}B$ (Fig. 6-9), the Kalman filter with process noise $q^2BB^\mathsf{T}$ and
//!   the recovery iteration on $q$ (Figs 6-10, 6-11), the compensator
//!   $K(s) = K_c(sI - A + BK_c + K_fC)^{-1}K_f$ and its poles and zeros (Figs 6-12..6-15).
//! * [`nyquist`] — the multivariable Nyquist test on $\det[I + K(s)G(s)]$ over the
//!   D contour with indentations, with a certified encirclement count, cross-checked
//!   against the eigenvalues of the closed-loop state matrix (Fig. 6-16).
//!
//! # Conventions
//! Negative feedback $u = -K(s)y$ (6-6): the loop broken at the plant input is $K(s)G(s)$,
//! the return difference $I + KG$. Transfer matrices are column-major ($p\times m$ as
//! `v[j*p + i]`), as in [`crate::freq`].

pub mod ilas;
pub mod lqg;
pub mod nyquist;
pub mod rom;
pub mod transfer;

use crate::linalg::error::LinalgError;

/// Errors of the loop analyses.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// An option out of range.
    #[error("{field} = {value}: {reason}")]
    InvalidOption {
        /// Setting name (the library field, e.g. `rom_tol`; the app maps it to its flag).
        field: &'static str,
        /// Value given.
        value: String,
        /// What is required.
        reason: String,
    },
    /// A model that cannot be used for this analysis.
    #[error("{0}")]
    InvalidModel(String),
    /// The Nyquist count could not be certified (|det| too close to zero on the contour:
    /// a closed-loop pole on or next to the contour).
    #[error("the Nyquist count cannot be certified: {0}")]
    NotCertified(String),
    /// A numerical kernel failed.
    #[error(transparent)]
    Linalg(#[from] LinalgError),
}
