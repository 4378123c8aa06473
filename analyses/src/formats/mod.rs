//! Structural-dynamics files written by other programs: universal files (UFF/UNV),
//! NASTRAN OUTPUT4 matrices and MATLAB level-5 MAT files.
//!
//! Readers take bytes (the app reads the file) and return plain structs; writers return
//! bytes. Nothing here touches the file system. Every error is a [`FormatError`] naming
//! the file, the place (dataset and line, matrix and byte) and the field.
//!
//! * [`uff`] — datasets 15, 2411 (nodes), 18, 2420 (coordinate systems), 82, 2412 (trace
//!   lines, elements), 55 (modal data), 58 and 58b (function records), 2414 (analysis
//!   results), 151 (header), 164 (units); writers for 15, 82, 55, 58.
//! * [`op4`] — NASTRAN OUTPUT4 in every variant pyyeti reads; an ASCII writer.
//! * [`mat`] — MATLAB level-5 MAT files: numeric matrices in and out.
//! * [`summary`] — the per-item summary `acoss inspect` prints (sizes, sums, first and
//!   last values, in the form the peer readers' outputs are compared in).

pub mod import;
pub mod mat;
pub mod op4;
pub mod summary;
pub mod uff;

/// A problem in a file: where, which field, which value, what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {place}: {field}: {reason}")]
pub struct FormatError {
    /// File name.
    pub file: String,
    /// Place (dataset and line, matrix and byte).
    pub place: String,
    /// The field or value.
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

impl FormatError {
    /// A new error.
    pub fn new(
        file: impl Into<String>,
        place: impl Into<String>,
        field: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        FormatError {
            file: file.into(),
            place: place.into(),
            field: field.into(),
            reason: reason.into(),
        }
    }
}
