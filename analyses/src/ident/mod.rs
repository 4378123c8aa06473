//! Identifiability analysis of modal models: ACOSS-16 Sections 4–6.
//!
//! # Purpose
//! How accurately can each modal parameter of
//! $$G(s) = \sum_i \frac{c_i b_i^T}{s^2 + 2\zeta_i\omega_i s + \omega_i^2}\qquad(5\text{-}26a)$$
//! be identified by maximum-likelihood estimation without a Kalman filter, how long must the
//! test run, and what biases does a truncated model suffer?
//!
//! * [`approx`] — one-mode-at-a-time accuracy, Tables 5-4a (ILAS) and 5-4b (non-ILAS),
//!   with the redundant-element elimination (5-41..5-43) and the composite SNR (5-48).
//! * [`pair`] — the closed-form 2×2 Lyapunov solutions (5-18) between two modes, with their
//!   first and second partials ([`jet`]).
//! * [`exact`] — the expected likelihood $I^*(\alpha)$ (5-17), its gradient (5-20) and
//!   Hessian (5-22) for a truth model with $n_*$ modes and an identification model with $n$.
//! * [`minimize`] — the report's two-step minimisation: modified gradient (5-28) on the
//!   frequencies one at a time, then Newton–Raphson (5-29); biases and covariances.
//! * [`bias`] — the analytic SISO biases (5-35a,b) and the correlated-process-noise
//!   biases of Table 5-2 (5-34).
//! * [`convergence`] — the identifiability regions of Figs 5-3 and 5-4.
//! * [`tf_error`] — relative transfer-function error (5-50, 5-56..5-58), identification
//!   time, and the bounds $\ell_a^\circ$, $\sqrt{R_0/W_0}$ of Figs 5-8..5-13 (5-61..5-64).
//! * [`stability`] — rms singular value of $\Delta G$ from the parameter covariances and
//!   the closed-loop tests (5-69..5-79).
//!
//! # Conventions
//! Intensities are those of Table 3-2: test signal $U = U_0 I$, process noise
//! $W = W_0 I$ (at the test-signal input), measurement noise $R = R_0 I$. All error
//! variances are for an identification time $T_{ID} = (N+1)T$: variances scale as
//! $1/T_{ID}$ and as $R_0/U_0$ (measurement noise) or $W_0/U_0$ (process noise), (6-4).
//! Parameters per mode are $\omega_i^2$, $2\zeta_i\omega_i$ and the influence coefficients
//! ($b_i$ for ILAS, $b_i$ and $c_i$ with one element eliminated for non-ILAS, the product
//! $c_ib_i$ for SISO), Cases 1–3 of "Exact Identification Analysis Software".

pub mod approx;
pub mod bias;
pub mod convergence;
pub mod exact;
pub mod fisher;
pub mod jet;
pub mod minimize;
pub mod pair;
pub mod stability;
pub mod tables;
pub mod tf_error;

use crate::model::{ModalModel, OutputKind};
use crate::section3::{Intensities, TestSignal};
use serde::Serialize;

/// Errors of the identifiability analyses.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IdentError {
    /// An analysis option is out of range.
    #[error("{field} = {value}: {reason}")]
    InvalidOption {
        /// Setting name (the library field, e.g. `t_id_s`; the app maps it to its flag).
        field: &'static str,
        /// The value given.
        value: String,
        /// What is required.
        reason: String,
    },
    /// The model cannot be analysed (e.g. an unstable or rigid mode).
    #[error("mode {mode}: {reason}")]
    InvalidMode {
        /// Mode id.
        mode: u32,
        /// Why.
        reason: String,
    },
    /// Truth and identification models are inconsistent.
    #[error("model mismatch: {0}")]
    Mismatch(String),
    /// The Hessian is not positive definite where it has to be.
    #[error("Hessian of I* is not positive definite ({0})")]
    NotPositiveDefinite(String),
    /// The minimisation did not converge.
    #[error("minimisation did not converge: {0}")]
    NoConvergence(String),
    /// A combination the analysis does not support.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// A model the analysis cannot use (too few modes, wrong channels).
    #[error("{0}")]
    InvalidModel(String),
}

/// Which influence parameters are identified: Cases 1–3 of the report's
/// "Exact Identification Analysis Software".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Structure {
    /// Case 1, SISO: only the product $c_ib_i$.
    Siso,
    /// Case 2, ILAS ($c_i = b_i$): the elements of $b_i$.
    Ilas,
    /// Case 3, non-ILAS: $b_i$ and $c_i$ with one element eliminated.
    NonIlas,
}

impl Structure {
    /// The structure a model implies.
    pub fn of(model: &ModalModel) -> Self {
        if model.ilas {
            Structure::Ilas
        } else if model.n_inputs() == 1 && model.n_outputs() == 1 {
            Structure::Siso
        } else {
            Structure::NonIlas
        }
    }
}

/// One modal parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum ParamKind {
    /// $\omega_i^2$ (rad²/s²).
    Omega2,
    /// $2\zeta_i\omega_i$ (rad/s).
    TwoZetaOmega,
    /// Element $l$ (0-based) of $b_i$.
    B(usize),
    /// Element $m$ (0-based) of $c_i$.
    C(usize),
    /// The SISO product $c_ib_i$.
    Cb,
}

impl ParamKind {
    /// Short name as in the CSV outputs: `w2`, `2zw`, `b1`, `c3`, `cb` (1-based indices).
    pub fn name(self) -> String {
        match self {
            ParamKind::Omega2 => "w2".into(),
            ParamKind::TwoZetaOmega => "2zw".into(),
            ParamKind::B(l) => format!("b{}", l + 1),
            ParamKind::C(m) => format!("c{}", m + 1),
            ParamKind::Cb => "cb".into(),
        }
    }
}

/// Error source: measurement noise, process noise, or their root-sum-square.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Source {
    /// Measurement noise $R$.
    R,
    /// Process noise $W$.
    W,
    /// Total $T$ (root-sum-square of R and W).
    T,
}

impl Source {
    /// `R`, `W` or `T`.
    pub fn as_str(self) -> &'static str {
        match self {
            Source::R => "R",
            Source::W => "W",
            Source::T => "T",
        }
    }
}

/// Intensities, identification time, test signal and measurement type of an analysis.
///
/// `u0`, `w0` are at the test signal's own level ($U_1$, $W_1$ for Test Signal 1;
/// $U_2$, $W_2$ for Test Signal 2) and `r0` at the sensor's own level ($R_1$, $R_2$, $R_3$).
/// The one-mode analyses reflect them to the position level/Test Signal 1 by the
/// substitutions of Section 5, "Rate and Acceleration Measurements--Test Signal 2":
/// $R_0 \to R_2/\omega_i^2$ (rate), $R_3/\omega_i^4$ (acceleration);
/// $U_0 \to U_2\omega_i^2$, $W_0 \to W_2\omega_i^2$ (Test Signal 2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NoiseSetup {
    /// Identification time $T_{ID} = (N+1)T$ (s).
    pub t_id_s: f64,
    /// Test-signal intensity $U_0$.
    pub u0: f64,
    /// Measurement-noise intensity $R_0$.
    pub r0: f64,
    /// Process-noise intensity $W_0$.
    pub w0: f64,
    /// Test signal.
    pub test_signal: TestSignal,
    /// Measurement type.
    pub output: OutputKind,
}

impl NoiseSetup {
    /// The inputs of Tables 6-1..6-4: Table 3-2's intensities for the given test signal
    /// and measurement, $W_0 = 0.01\,U_0$, $T_{ID} = 1$ s.
    pub fn report(test_signal: TestSignal, output: OutputKind) -> Self {
        let int = Intensities::table_3_2();
        let u0 = int.u(test_signal);
        NoiseSetup {
            t_id_s: 1.0,
            u0,
            r0: int.r(output),
            w0: 0.01 * u0,
            test_signal,
            output,
        }
    }

    /// Whether this is exactly the report's setup for Tables 6-1..6-4
    /// (Test Signal 1, position, $T_{ID}$ = 1 s, Table 3-2 intensities).
    pub fn is_report_tables(&self) -> bool {
        *self == NoiseSetup::report(TestSignal::Ts1, OutputKind::Position)
    }

    /// Checks that every number is finite and in range.
    pub fn validate(&self) -> Result<(), IdentError> {
        let check = |field: &'static str, v: f64, allow_zero: bool| {
            let ok = v.is_finite() && (v > 0.0 || (allow_zero && v == 0.0));
            if ok {
                Ok(())
            } else {
                Err(IdentError::InvalidOption {
                    field,
                    value: format!("{v}"),
                    reason: if allow_zero {
                        "must be finite and ≥ 0".into()
                    } else {
                        "must be finite and > 0".into()
                    },
                })
            }
        };
        check("t_id_s", self.t_id_s, false)?;
        check("u0", self.u0, false)?;
        check("r0", self.r0, false)?;
        check("w0", self.w0, true)?;
        Ok(())
    }

    /// Test-signal intensity reflected to the torque level at $\omega$ (Section 5).
    pub fn u_eff(&self, omega: f64) -> f64 {
        self.u0 * omega.powi(2 * ts_order(self.test_signal))
    }

    /// Process-noise intensity reflected to the torque level at $\omega$.
    pub fn w_eff(&self, omega: f64) -> f64 {
        self.w0 * omega.powi(2 * ts_order(self.test_signal))
    }

    /// Measurement-noise intensity reflected to the position level at $\omega$.
    pub fn r_eff(&self, omega: f64) -> f64 {
        self.r0 / omega.powi(2 * self.output.derivative_order() as i32)
    }
}

fn ts_order(ts: TestSignal) -> i32 {
    match ts {
        TestSignal::Ts1 => 0,
        TestSignal::Ts2 => 1,
    }
}

/// Checks that every mode is asymptotically stable ($\zeta_i\omega_i > 0$), as the
/// report requires of identified modes ("Exact Identification Analysis Software").
pub(crate) fn require_identifiable(model: &ModalModel) -> Result<(), IdentError> {
    for m in &model.modes {
        if !(m.omega_rad_per_s > 0.0 && m.zeta > 0.0 && m.omega_rad_per_s.is_finite() && m.zeta.is_finite()) {
            return Err(IdentError::InvalidMode {
                mode: m.id,
                reason: format!(
                    "ω = {} rad/s, ζ = {}: identification needs ζω > 0 (rigid or undamped modes cannot be identified without a Kalman filter)",
                    m.omega_rad_per_s, m.zeta
                ),
            });
        }
    }
    Ok(())
}
