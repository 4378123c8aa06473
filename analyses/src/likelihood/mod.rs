//! Steady-state expected likelihood of MLE identification **with** a Kalman filter
//! (ACOSS-16 Section 4, (4-7)′, (4-11)′, (4-12)′) and its sweeps over one mode's frequency
//! and damping (Figs 4-4..4-6).
//!
//! # Purpose
//! For a discrete truth $M_* = \{A_*, B_*, C_*, W_d^*, R_d^*\}$ and an identification model
//! $M_\alpha = \{A, B, C, W_d, R_d\}$, both from modal forms (4-3) sampled at $T$ (4-5), the
//! expected conditional negative log likelihood of the model's steady-state Kalman filter is
//! $$I^*(\alpha) = \tfrac12\log\det S + \tfrac12\operatorname{tr}(S^{-1}S^*)\quad(4\text{-}11b)'$$
//! with $S = C\Sigma C^T + R_d$ from the model's filter (4-7)′ and the actual residual
//! covariance $S^* = \bar C\bar X\bar C^T + R_d^*$ of the augmented truth/estimate state,
//! $$\bar X = \bar A\bar X\bar A^T + \bar BU_d\bar B^T + \bar Q,\quad
//! \bar A = \begin{bmatrix}A_* & 0\\ AKC_* & A(I-KC)\end{bmatrix},\ \bar B = \begin{bmatrix}B_*\\ B\end{bmatrix},\
//! \bar C = [C_*\ \ -C],\ \bar Q = \operatorname{diag}(B_*W_d^*B_*^T,\ AKR_d^*K^TA^T)\quad(4\text{-}12)'$$
//! Process noise enters through the actuators ($B_*$), as the report assumes; $W_d$ used for
//! the filter may differ from the truth's $W_d^*$ (noise mismatch), and $W_d = 0$ removes the
//! filter ($K = 0$, $S = R_d$, the case of Fig. 4-6 and Section 5).
//!
//! * [`discrete`] — modal forms sampled exactly (ZOH) or by the small-$T$ forms (4-5a,b).
//! * [`expected`] — $I^*$ by the fast block path (truth covariance once, per evaluation
//!   only the model-dependent parts: $n_*$ Stein equations of size $2\times2n$ and one of
//!   size $2n$, the report's "Computational Simplifications") and by the dense augmented
//!   Lyapunov equation for verification.
//! * [`sweep`] — grids over $(\omega, \zeta)$ of one mode (rayon), local minima refined by
//!   Newton–Raphson, biases and the curvature turned into predicted errors.
//! * [`simulate`] — Monte-Carlo check: the sample mean of (4-6b) over simulated data.

pub mod discrete;
pub mod expected;
pub mod simulate;
pub mod sweep;

use crate::linalg::LinalgError;
use serde::Serialize;

/// Errors of the likelihood analyses.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LikelihoodError {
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
    /// A model that cannot be used.
    #[error("{0}")]
    InvalidModel(String),
    /// A numerical kernel failed.
    #[error(transparent)]
    Linalg(#[from] LinalgError),
}

/// How the continuous modal forms are sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Discretization {
    /// Exact zero-order hold: $A = e^{FT}$, $B = \int_0^T e^{Fs}ds\,G$.
    Exact,
    /// The report's small-$T$ forms (4-5a,b): $A = I + FT$, $B = GT$.
    SmallT,
}

/// Intensities and sampling of a likelihood analysis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KalmanSetup {
    /// Sample interval $T$ (s); the report's 200 Hz (Table 3-2) by default.
    pub sample_time_s: f64,
    /// Test-signal intensity $U$ ($U_d = U/T$).
    pub u0: f64,
    /// Measurement-noise intensity $R$ ($R_d = R/T$, truth and model).
    pub r0: f64,
    /// Truth process-noise intensity $W_*$ ($W_d^* = W_*/T$), through the actuators.
    pub w0_truth: f64,
    /// Process-noise intensity assumed by the model's filter ($W_d = W/T$); 0 = no filter.
    pub w0_filter: f64,
    /// Identification time for predicted stochastic errors (s).
    pub t_id_s: f64,
    /// Discretisation.
    pub discretization: Discretization,
}

impl KalmanSetup {
    /// The report's inputs: 200 Hz, Table 3-2 Test Signal 1 and position noise, $W = 0.01U$
    /// for truth and filter, $T_{ID}$ = 300 s, exact ZOH.
    pub fn report() -> Self {
        let int = crate::section3::Intensities::table_3_2();
        KalmanSetup {
            sample_time_s: 1.0 / 200.0,
            u0: int.u1,
            r0: int.r1,
            w0_truth: 0.01 * int.u1,
            w0_filter: 0.01 * int.u1,
            t_id_s: 300.0,
            discretization: Discretization::Exact,
        }
    }

    /// Checks every number.
    pub fn validate(&self) -> Result<(), LikelihoodError> {
        let pos = |field: &'static str, v: f64, zero_ok: bool| {
            if v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0)) {
                Ok(())
            } else {
                Err(LikelihoodError::InvalidOption {
                    field,
                    value: format!("{v}"),
                    reason: if zero_ok {
                        "must be finite and ≥ 0".into()
                    } else {
                        "must be finite and > 0".into()
                    },
                })
            }
        };
        pos("sample_time_s", self.sample_time_s, false)?;
        pos("u0", self.u0, false)?;
        pos("r0", self.r0, false)?;
        pos("w0", self.w0_truth, true)?;
        pos("w0_filter", self.w0_filter, true)?;
        pos("t_id_s", self.t_id_s, false)?;
        Ok(())
    }
}
