//! # CASES (NASA Langley): boom model, simulator, ERA, influence coefficients, LQG
//!
//! The on-orbit workflow of seed `002_46c5fadc8a0fa2d2.txt` ("Simulator Evaluation of
//! System Identification with On-Line Control Law Update for the Controls and
//! Astrophysics Experiment in Space"): a modal simulator of the boom, sine-dwell tests at
//! the predicted resonances, ERA on the free decay, actuator influence coefficients by
//! least squares and by the b-coefficient envelope, an LQG design from the identified
//! model only, and time-to-damp.
//!
//! * [`beam`] — the documented 3-D frame stand-in for the unpublished FE model.
//! * [`shapes`] — structures with geometry and mode shapes (the mode-shape viewer's input).
//! * [`sim`] — the 40 Hz modal simulator with actuators, sensors, noise and quantisation.
//! * [`era`] — the Eigensystem Realization Algorithm (Juang & Pappa 1985).
//! * [`sid`] — the sine-dwell identification campaign and influence coefficients.
//! * [`control`] — LQG from the identified model and the time-to-damp test.

pub mod beam;
pub mod control;
pub mod era;
pub mod shapes;
pub mod sid;
pub mod sim;

use crate::linalg::error::LinalgError;

/// Errors of the CASES analyses.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CasesError {
    /// A parameter out of range.
    #[error("{field} = {value}: {reason}")]
    InvalidParameter {
        /// Field name.
        field: String,
        /// Value given.
        value: String,
        /// What is required.
        reason: String,
    },
    /// A numerical step failed.
    #[error("{0}")]
    Numerical(String),
    /// A numerical kernel failed.
    #[error(transparent)]
    Linalg(#[from] LinalgError),
}

/// Parses a TOML file into `T`; syntax errors name `(file)`, type and key errors the
/// field path (e.g. `modes[1].shape`).
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, CasesError> {
    let de = toml::Deserializer::parse(text).map_err(|e| CasesError::InvalidParameter {
        field: "(file)".into(),
        value: String::new(),
        reason: e.to_string(),
    })?;
    serde_path_to_error::deserialize(de).map_err(|e| CasesError::InvalidParameter {
        field: e.path().to_string(),
        value: String::new(),
        reason: e.inner().to_string(),
    })
}

/// One row of the paper's "SYSTEM IDENTIFICATION RESULTS" table.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrintedMode {
    /// Flexible mode number (1..8).
    pub mode: usize,
    /// Description (frequency table).
    pub description: String,
    /// Simulator frequency (Hz).
    pub freq_true_hz: f64,
    /// Simulator damping (%).
    pub damp_true_pct: f64,
    /// Paper's identified frequency (Hz).
    pub freq_paper_hz: f64,
    /// Paper's identified damping (%).
    pub damp_paper_pct: f64,
}

/// The paper's closed-loop claim.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrintedClosedLoop {
    /// Open loop takes this many times longer to damp.
    pub speedup: f64,
    /// Closed-loop damping (%).
    pub closed_loop_damping_pct: f64,
    /// Open-loop damping (%).
    pub open_loop_damping_pct: f64,
}

/// The paper's impulse-response claim.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrintedImpulse {
    /// Impulse (N·s).
    pub impulse_n_s: f64,
    /// The tip stays above 1 cm for over this time (s).
    pub below_1cm_after_s: f64,
    /// Undetectable only after this time (s).
    pub undetectable_after_s: f64,
}

/// Printed values of the CASES paper (asset `assets/printed/cases-sid.toml`).
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CasesPrinted {
    /// Schema tag.
    pub schema: String,
    /// Identification table.
    pub modes: Vec<PrintedMode>,
    /// Closed-loop claim.
    pub closed_loop: PrintedClosedLoop,
    /// Impulse claim.
    pub impulse: PrintedImpulse,
}

impl CasesPrinted {
    /// Parses the asset.
    pub fn from_toml(text: &str) -> Result<Self, CasesError> {
        toml::from_str(text).map_err(|e| CasesError::InvalidParameter {
            field: "(printed CASES values)".into(),
            value: String::new(),
            reason: e.to_string(),
        })
    }
}
