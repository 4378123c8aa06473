//! Study recipes: a study runs an analysis on a model with given settings and returns
//! everything a reviewer needs — the record (inputs, headline results, the comparison
//! with the printed values; serialised into the JSON beside the figure), the plot data
//! ([`crate::plot`]) and a paragraph saying what the figure shows and what differs from
//! the source document.
//!
//! The command line's figure ids are presets of these functions: the catalogue names a
//! study and its settings, nothing else.

pub mod cases;
pub mod control;
pub mod ident;
pub mod likelihood;
pub mod ocm;
pub mod records;
pub mod sigma;
pub mod workbench;

use crate::fmt::short;
use crate::model::ModalModel;
use crate::plot::{FigureData, Mark};
use serde::Serialize;

/// The result of a figure study.
#[derive(Debug, Clone, Serialize)]
pub struct FigureStudy<R: Serialize> {
    /// Caption (the figure's title after its id).
    pub caption: String,
    /// Markdown for the recording's text panel.
    pub about_md: String,
    /// The record the JSON is made from.
    pub record: R,
    /// What is plotted.
    pub figure: FigureData,
}

/// The result of a table study.
#[derive(Debug, Clone, Serialize)]
pub struct TableStudy<R: Serialize> {
    /// Title.
    pub title: String,
    /// Column names (CSV header).
    pub header: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<String>>,
    /// Markdown after the table (notes, OCR resolutions).
    pub notes_md: String,
    /// The record the JSON is made from.
    pub record: R,
}

/// The opening of a figure's text: `Reproduces **X**{rest}` for a catalogue item, or
/// `rest_own` for an analysis of the user's own data (a verb passes an empty
/// `reproduces`).
pub fn opening(reproduces: &str, rest: &str, rest_own: &str) -> String {
    if reproduces.is_empty() {
        rest_own.to_string()
    } else {
        format!("Reproduces **{reproduces}**{rest}")
    }
}

/// The closing paragraph on what differs from the source document; empty for an
/// analysis of the user's own data.
pub fn differs_md(reproduces: &str, text: &str) -> String {
    if reproduces.is_empty() || text.is_empty() {
        String::new()
    } else {
        format!("\n**Differs from the report:** {text}\n")
    }
}

/// The `differs_from_report` field of a record.
pub fn differs_field(reproduces: &str, text: &str) -> String {
    if reproduces.is_empty() {
        "not a reproduction: an analysis of the user's model".into()
    } else {
        text.into()
    }
}

/// A model with where it came from (a file path or `embedded:<id>`).
#[derive(Debug, Clone)]
pub struct SourcedModel {
    /// The model.
    pub model: ModalModel,
    /// Where it came from.
    pub source: String,
}

/// Mode-number marks at $(\omega_i, y_i)$ for every mode on the grid (the grid must hold
/// the mode frequencies exactly, see [`crate::freq::log_grid_with_modes`]); isolator modes
/// get an `x` after the number, as the report marks them. The hover text gives ω, ζ and
/// the value.
pub fn mode_marks(model: &ModalModel, omega: &[f64], y: &[f64], y_what: &str) -> Vec<Mark> {
    model
        .modes
        .iter()
        .filter_map(|m| {
            let i = omega.iter().position(|w| *w == m.omega_rad_per_s)?;
            let label = if m.isolator {
                format!("{}x", m.id)
            } else {
                m.id.to_string()
            };
            Some(Mark {
                x: m.omega_rad_per_s,
                y: y[i],
                hover: format!(
                    "mode {}{}: ω = {} rad/s, ζ = {}, {y_what} = {}",
                    m.id,
                    if m.isolator { " (isolator)" } else { "" },
                    short(m.omega_rad_per_s, 5),
                    short(m.zeta, 4),
                    short(y[i], 4)
                ),
                label,
            })
        })
        .collect()
}
