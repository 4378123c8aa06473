//! # acoss-viz
//!
//! Turns acoss analysis results into reviewable files: Rerun recordings (`.rrd`) that
//! carry their own blueprint, PNG figures of the same data, the CSV of what is plotted and
//! the JSON record beside it. No numerics beyond formatting happen here.
#![forbid(unsafe_code)]

pub mod blueprint;
pub mod csv;
pub mod figure;
pub mod files;
pub mod freq;
pub mod plane;
pub mod png;
pub mod readback;
pub mod rrd;
pub mod structure;
pub mod surface;
pub mod timeline;

use std::path::Path;

pub use figure::{Axis, Dash, Figure, Marker, Panel, Scale, Series, Style};
pub use files::{Outputs, write_atomic};

/// Errors while producing files.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// The figure is malformed (a caller bug).
    #[error("{0}")]
    Figure(String),
    /// Recording failed.
    #[error(transparent)]
    Rrd(#[from] rrd::RrdError),
    /// PNG failed.
    #[error(transparent)]
    Png(#[from] png::PngError),
    /// JSON serialisation failed.
    #[error("serialising JSON for {0}: {1}")]
    Json(String, String),
}

/// Pixel width of PNG figures.
pub const PNG_WIDTH: u32 = 1400;
/// Pixel height of one PNG panel.
pub const PNG_PANEL_HEIGHT: u32 = 620;

/// Prepares the four files of a figure, `<id>.rrd`, `<id>.png`, `<id>.csv` and
/// `<id>.json`, in memory (nothing is written until [`Outputs::commit`]).
pub fn figure_outputs(dir: &Path, fig: &Figure, json: &serde_json::Value) -> Result<Outputs, VizError> {
    fig.validate().map_err(VizError::Figure)?;
    let mut out = Outputs::new();
    out.add(dir.join(format!("{}.rrd", fig.id)), rrd::figure_rrd(fig)?);
    out.add(
        dir.join(format!("{}.png", fig.id)),
        png::figure_png(fig, PNG_WIDTH, PNG_PANEL_HEIGHT)?,
    );
    out.add(dir.join(format!("{}.csv", fig.id)), csv::figure_csv(fig).into_bytes());
    out.add(dir.join(format!("{}.json", fig.id)), json_bytes(&fig.id, json)?);
    Ok(out)
}

/// Pretty JSON with a trailing newline.
pub fn json_bytes(id: &str, v: &serde_json::Value) -> Result<Vec<u8>, VizError> {
    let mut s = serde_json::to_string_pretty(v).map_err(|e| VizError::Json(id.into(), e.to_string()))?;
    s.push('\n');
    Ok(s.into_bytes())
}
