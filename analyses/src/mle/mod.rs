//! Maximum-likelihood identification from records: ACOSS-16 Sections 4 and 5 on data,
//! and the identification simulation of the report's first recommendation.
//!
//! # Purpose
//! The identifiability analyses ([`crate::ident`], [`crate::likelihood`]) *predict* how
//! well modes can be identified. This module does it: it simulates identification
//! experiments on any truth model ([`experiment`]), identifies $\omega_i^2$, $2\zeta_i\omega_i$,
//! $b_i$, $c_i$ from a record by maximum likelihood without a filter (output error) or
//! with the steady-state Kalman filter (innovations) ([`criterion`]), with the report's
//! two-step procedure — modified gradient on each frequency (5-28), then Newton–Raphson
//! (5-29) — all modes at once, one mode at a time (5-40) or adding one mode at a time
//! (Fig. 6-3) ([`procedure`]), and checks the predictions by Monte Carlo
//! ([`procedure::monte_carlo`]).
//!
//! * [`experiment`] — test signal TS1/TS2, actuator error, process and measurement
//!   noise, sampling, quantisation, seed → record.
//! * [`layout`] — the identified parameters (Cases 1–3 of the exact analysis).
//! * [`criterion`] — $I(\alpha)$ of a record, exact gradient from sensitivity filters,
//!   Gauss–Newton Hessian; output error and Kalman filter.
//! * [`procedure`] — the procedures, the parameter covariance $[N\nabla^2I]^{-1}$,
//!   residual whiteness, Monte Carlo.

pub mod criterion;
pub mod experiment;
pub mod layout;
pub mod predict;
pub mod procedure;

use crate::ident::IdentError;
use crate::linalg::LinalgError;

/// Errors of the identification from data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MleError {
    /// An option out of range.
    #[error("{field} = {value}: {reason}")]
    InvalidOption {
        /// Setting name (the library field; the app maps it to its flag).
        field: &'static str,
        /// Value given.
        value: String,
        /// What is required.
        reason: String,
    },
    /// A model that cannot be used.
    #[error("{0}")]
    InvalidModel(String),
    /// The minimisation failed (no convergence, singular Hessian).
    #[error(transparent)]
    Ident(#[from] IdentError),
    /// A numerical kernel failed.
    #[error(transparent)]
    Linalg(#[from] LinalgError),
}

impl MleError {
    pub(crate) fn option(field: &'static str, value: f64, reason: &str) -> Self {
        MleError::InvalidOption {
            field,
            value: format!("{value}"),
            reason: reason.into(),
        }
    }
}
