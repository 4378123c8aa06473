//! # acoss-viz
//!
//! Turns what a study plots ([`acoss_analyses::plot::FigureData`]) into reviewable files:
//! a Rerun recording (`.rrd`) that carries its own blueprint, its data in real units and
//! the plotted table, a PNG of the same figure, the CSV of what is plotted and the JSON
//! record beside it. No numerics beyond layout and formatting happen here.
//!
//! The path of a figure: [`build::scene`] lays the plot data out into a [`scene::Scene`]
//! (views, styled items, placed labels, the data table, the text panel); [`rrd`] and
//! [`png`] translate that one description, so the two always agree; [`table`] writes the
//! CSV that [`rrd`] also logs. [`index`] writes the static HTML index of a directory of
//! recordings.
#![forbid(unsafe_code)]

pub mod about;
pub mod axis;
pub mod blueprint;
pub mod build;
pub mod files;
pub mod glyphs;
pub mod index;
pub mod place;
pub mod png;
pub mod readback;
pub mod rrd;
pub mod scene;
pub mod style;
pub mod table;
pub mod text;

use acoss_analyses::plot::FigureData;
use std::path::Path;

pub use build::Meta;
pub use files::{CommitError, Outputs, write_atomic};

/// Errors while producing files.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// The figure is malformed (a caller bug).
    #[error("figure {0}: {1}")]
    Figure(String, String),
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

/// The scene of a figure (exposed for tests and tools).
pub fn figure_scene(meta: &Meta, fig: &FigureData, record: &serde_json::Value) -> Result<scene::Scene, VizError> {
    build::scene(meta, fig, record).map_err(|e| VizError::Figure(meta.id.to_string(), e))
}

/// Prepares the files of a figure in memory — `<id>.rrd`, `<id>.png`, `<id>.csv` (plus
/// `<id>-<suffix>.csv` for further plotted tables, e.g. the slices of a surface) and
/// `<id>.json` — nothing is written until [`Outputs::commit`].
pub fn figure_outputs(
    dir: &Path,
    meta: &Meta,
    fig: &FigureData,
    record: &serde_json::Value,
) -> Result<Outputs, VizError> {
    let scene = figure_scene(meta, fig, record)?;
    let (_, extras) = table::figure_tables(fig);
    let mut out = Outputs::new();
    out.add(dir.join(format!("{}.rrd", meta.id)), rrd::scene_rrd(&scene)?);
    out.add(dir.join(format!("{}.png", meta.id)), png::scene_png(&scene)?);
    out.add(dir.join(format!("{}.csv", meta.id)), scene.table.csv().into_bytes());
    for e in &extras {
        out.add(
            dir.join(format!("{}-{}.csv", meta.id, e.suffix)),
            e.table.csv().into_bytes(),
        );
    }
    out.add(dir.join(format!("{}.json", meta.id)), json_bytes(meta.id, record)?);
    out.set_manifest(dir.join(format!("{}.json", meta.id)));
    Ok(out)
}

/// Pretty JSON with a trailing newline.
pub fn json_bytes(id: &str, v: &serde_json::Value) -> Result<Vec<u8>, VizError> {
    let mut s = serde_json::to_string_pretty(v).map_err(|e| VizError::Json(id.into(), e.to_string()))?;
    s.push('\n');
    Ok(s.into_bytes())
}
