//! Rerun recordings (`.rrd`) of figures, with an embedded blueprint that opens straight
//! onto the figure.
//!
//! # Layout choice
//! Rerun 0.36's TimeSeriesView has no logarithmic axis and no x-from-data, so a Bode-like
//! plot is drawn in a Spatial2DView instead: each panel is a plot frame in its own
//! coordinates (x: $\log_{10}\omega$ mapped to [0, 1000], y: the quantity mapped to
//! [0, 500], y down as in every 2-D view), with a white background, a decade grid, tick
//! labels in rad/s and dB, a legend and labelled mode peaks. The view fits the frame on
//! opening, so frequency and magnitude can be read without touching anything; zoom and
//! pan still work. All data is logged static (no timeline), and the time, blueprint and
//! selection panels start collapsed.
//!
//! The recording is encoded in memory and returned as bytes, so the caller writes it
//! atomically.

use crate::blueprint::{BlueprintSpec, Node, TimePanel, ViewKind, ViewSpec};
use crate::figure::{Dash, Figure, Panel, Scale, Series};
use rerun::{Color, Image, LineStrips2D, Points2D, Radius, RecordingStreamBuilder, TextDocument, Transform3D};

/// Plot-frame width in scene units.
pub const FRAME_W: f32 = 1000.0;
/// Plot-frame height in scene units.
pub const FRAME_H: f32 = 500.0;

/// Errors while building a recording.
#[derive(Debug, thiserror::Error)]
pub enum RrdError {
    /// The Rerun SDK reported an error.
    #[error("recording {0}: {1}")]
    Sdk(String, String),
}

/// Maps an SDK error of recording `id` to [`RrdError::Sdk`].
pub(crate) fn sdk<E: std::fmt::Display>(id: &str) -> impl Fn(E) -> RrdError + '_ {
    move |e| RrdError::Sdk(id.to_string(), e.to_string())
}

/// An in-memory recording whose blueprint and text panel are already logged.
pub(crate) struct Recording<'a> {
    /// The stream to log into.
    pub rec: rerun::RecordingStream,
    storage: rerun::sink::MemorySinkStorage,
    id: &'a str,
}

impl<'a> Recording<'a> {
    /// Opens recording `id` (deterministic ids), sends `spec` as its active and default
    /// blueprint and logs `description_md` at `/description`.
    pub(crate) fn open(id: &'a str, spec: &BlueprintSpec, description_md: &str) -> Result<Self, RrdError> {
        let (rec, storage) = RecordingStreamBuilder::new("acoss")
            .recording_id(recording_id(id))
            .recording_name(id.to_string())
            .memory()
            .map_err(sdk(id))?;
        crate::blueprint::send(&rec, &recording_id(id), spec).map_err(|e| RrdError::Sdk(id.to_string(), e))?;
        rec.log_static("description", &TextDocument::from_markdown(description_md.to_string()))
            .map_err(sdk(id))?;
        Ok(Recording { rec, storage, id })
    }

    /// Flushes and returns the `.rrd` bytes.
    pub(crate) fn finish(self) -> Result<Vec<u8>, RrdError> {
        self.rec.flush_blocking().map_err(sdk(self.id))?;
        self.storage.drain_as_bytes().map_err(sdk(self.id))
    }
}

/// Text ink on the white plot background.
const INK: [u8; 3] = [30, 30, 30];
const GRID_MAJOR: [u8; 3] = [190, 190, 190];
const GRID_MINOR: [u8; 3] = [228, 228, 228];
/// Label boxes: Rerun draws a label on a box of the point's colour with contrasting text.
const LABEL: [u8; 3] = [250, 250, 250];

/// Maps data coordinates of a panel to plot-frame coordinates.
#[derive(Debug, Clone, Copy)]
pub struct FrameMap {
    x_scale: Scale,
    x_range: (f64, f64),
    y_range: (f64, f64),
}

impl FrameMap {
    /// The map of one panel of a figure.
    pub fn for_panel(fig: &Figure, panel: &Panel) -> Self {
        Self::new(fig, panel)
    }

    fn new(fig: &Figure, panel: &Panel) -> Self {
        FrameMap {
            x_scale: fig.x_axis.scale,
            x_range: fig.x_axis.range,
            y_range: panel.y_axis.range,
        }
    }

    /// Frame x of a data x.
    pub fn x(&self, x: f64) -> f32 {
        let (a, b) = self.x_range;
        let t = match self.x_scale {
            Scale::Log10 => (x.log10() - a.log10()) / (b.log10() - a.log10()),
            Scale::Linear => (x - a) / (b - a),
        };
        (t * FRAME_W as f64) as f32
    }

    /// Frame y of a data y (y down).
    pub fn y(&self, y: f64) -> f32 {
        let (a, b) = self.y_range;
        ((b - y) / (b - a) * FRAME_H as f64) as f32
    }
}

/// Splits a polyline (frame coordinates) into dash pieces of the given on/off lengths.
pub fn dash_polyline(points: &[[f32; 2]], on: f32, off: f32) -> Vec<Vec<[f32; 2]>> {
    let mut out = Vec::new();
    let mut cur: Vec<[f32; 2]> = Vec::new();
    let mut drawing = true;
    let mut left = on;
    for w in points.windows(2) {
        let (mut p, q) = (w[0], w[1]);
        let mut seg = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
        if drawing && cur.is_empty() {
            cur.push(p);
        }
        while seg > left {
            let t = left / seg;
            let m = [p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t];
            if drawing {
                cur.push(m);
                out.push(std::mem::take(&mut cur));
            } else {
                cur = vec![m];
            }
            drawing = !drawing;
            seg -= left;
            left = if drawing { on } else { off };
            p = m;
        }
        left -= seg;
        if drawing {
            cur.push(q);
        }
    }
    if drawing && cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// Splits a series into continuous polylines in frame coordinates, breaking at NaN and
/// clipping to the panel's y range (values beyond are clamped at the border).
fn series_polylines(map: &FrameMap, x: &[f64], y: &[f64]) -> Vec<Vec<[f32; 2]>> {
    let (ya, yb) = map.y_range;
    let (xa, xb) = map.x_range;
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for (&xi, &yi) in x.iter().zip(y) {
        if !(xi.is_finite() && yi.is_finite()) || xi < xa || xi > xb {
            if cur.len() > 1 {
                out.push(std::mem::take(&mut cur));
            }
            cur.clear();
            continue;
        }
        cur.push([map.x(xi), map.y(yi.clamp(ya, yb))]);
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    out
}

fn dash_lengths(d: Dash) -> Option<(f32, f32)> {
    match d {
        Dash::Solid => None,
        Dash::Dashed => Some((14.0, 8.0)),
        Dash::Dotted => Some((3.0, 5.0)),
        Dash::DashDot => Some((24.0, 7.0)),
    }
}

fn styled_strips(s: &Series, polylines: Vec<Vec<[f32; 2]>>) -> Vec<Vec<[f32; 2]>> {
    match dash_lengths(s.style.dash) {
        None => polylines,
        Some((on, off)) => polylines.iter().flat_map(|p| dash_polyline(p, on, off)).collect(),
    }
}

fn color(c: [u8; 3]) -> Color {
    Color::from_rgb(c[0], c[1], c[2])
}

/// Tick values of a log axis: decades, with the 2..9 minor lines.
fn log_ticks(range: (f64, f64)) -> (Vec<f64>, Vec<f64>) {
    let (a, b) = (range.0.log10().floor() as i32, range.1.log10().ceil() as i32);
    let mut major = Vec::new();
    let mut minor = Vec::new();
    for e in a..=b {
        let d = 10f64.powi(e);
        if d >= range.0 * (1.0 - 1e-9) && d <= range.1 * (1.0 + 1e-9) {
            major.push(d);
        }
        for k in 2..10 {
            let v = k as f64 * d;
            if v > range.0 && v < range.1 {
                minor.push(v);
            }
        }
    }
    (major, minor)
}

/// A linear tick label with as many decimals as the step needs (no `1.4000000000000001`).
pub fn linear_tick_label(v: f64, step: f64) -> String {
    let decimals = if step > 0.0 && step < 1.0 {
        (-step.log10()).ceil().max(0.0) as usize + 1
    } else {
        0
    };
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

fn linear_ticks(range: (f64, f64), step: f64) -> Vec<f64> {
    let first = (range.0 / step).ceil() as i64;
    let last = (range.1 / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

fn log_panel(rec: &rerun::RecordingStream, fig: &Figure, panel: &Panel) -> Result<(), RrdError> {
    log_panel_at(rec, fig, panel, &format!("panels/{}", panel.name))
}

/// Logs one panel of `fig` (frame, grid, ticks, curves, legend, markers) below `base`; the
/// 2-D view showing it should use [`panel_bounds`].
pub fn log_panel_at(rec: &rerun::RecordingStream, fig: &Figure, panel: &Panel, base: &str) -> Result<(), RrdError> {
    let id = fig.id.as_str();
    let base = base.to_string();
    let map = FrameMap::new(fig, panel);
    let (w, h) = (FRAME_W, FRAME_H);

    // White background over the whole visible region: a 4×4 white image scaled into place.
    let (bx0, bx1, by0, by1) = panel_bounds(panel);
    let bg = Image::from_rgb24(vec![255u8; 4 * 4 * 3], [4, 4]).with_draw_order(-100.0);
    let place = Transform3D::from_translation([bx0 as f32, by0 as f32, 0.0]).with_scale([
        (bx1 - bx0) as f32 / 4.0,
        (by1 - by0) as f32 / 4.0,
        1.0,
    ]);
    rec.log_static(format!("{base}/background"), &[&bg as &dyn rerun::AsComponents, &place])
        .map_err(sdk(id))?;

    // Grid.
    let mut major_lines = Vec::new();
    let mut minor_lines = Vec::new();
    let mut tick_pos = Vec::new();
    let mut tick_lbl = Vec::new();
    match fig.x_axis.scale {
        Scale::Log10 => {
            let (major, minor) = log_ticks(fig.x_axis.range);
            for v in major {
                let x = map.x(v);
                major_lines.push(vec![[x, 0.0], [x, h]]);
                tick_pos.push([x, h + 16.0]);
                tick_lbl.push(crate::png::format_tick(v));
            }
            for v in minor {
                let x = map.x(v);
                minor_lines.push(vec![[x, 0.0], [x, h]]);
            }
        }
        Scale::Linear => {
            let step = fig
                .x_axis
                .tick_step
                .unwrap_or((fig.x_axis.range.1 - fig.x_axis.range.0) / 10.0);
            for v in linear_ticks(fig.x_axis.range, step) {
                let x = map.x(v);
                major_lines.push(vec![[x, 0.0], [x, h]]);
                tick_pos.push([x, h + 16.0]);
                tick_lbl.push(linear_tick_label(v, step));
            }
        }
    }
    let ystep = panel
        .y_axis
        .tick_step
        .unwrap_or((panel.y_axis.range.1 - panel.y_axis.range.0) / 10.0);
    for v in linear_ticks(panel.y_axis.range, ystep) {
        let y = map.y(v);
        major_lines.push(vec![[0.0, y], [w, y]]);
        tick_pos.push([-34.0, y]);
        tick_lbl.push(linear_tick_label(v, ystep));
    }
    rec.log_static(
        format!("{base}/grid/minor"),
        &LineStrips2D::new(minor_lines)
            .with_colors([color(GRID_MINOR)])
            .with_radii([Radius::new_ui_points(0.5)])
            .with_draw_order(-50.0),
    )
    .map_err(sdk(id))?;
    rec.log_static(
        format!("{base}/grid/major"),
        &LineStrips2D::new(major_lines)
            .with_colors([color(GRID_MAJOR)])
            .with_radii([Radius::new_ui_points(0.6)])
            .with_draw_order(-40.0),
    )
    .map_err(sdk(id))?;
    rec.log_static(
        format!("{base}/grid/frame"),
        &LineStrips2D::new([vec![[0.0, 0.0], [w, 0.0], [w, h], [0.0, h], [0.0, 0.0]]])
            .with_colors([color(INK)])
            .with_radii([Radius::new_ui_points(1.0)])
            .with_draw_order(-30.0),
    )
    .map_err(sdk(id))?;
    rec.log_static(
        format!("{base}/grid/tick_labels"),
        &Points2D::new(tick_pos)
            .with_labels(tick_lbl)
            .with_show_labels(true)
            .with_radii([Radius::new_ui_points(0.0)])
            .with_colors([color(LABEL)])
            .with_draw_order(40.0),
    )
    .map_err(sdk(id))?;
    rec.log_static(
        format!("{base}/grid/axis_titles"),
        &Points2D::new([[w / 2.0, h + 44.0], [-34.0, -22.0], [w / 2.0, -26.0]])
            .with_labels([fig.x_axis.title(), panel.y_axis.title(), panel.title.clone()])
            .with_show_labels(true)
            .with_radii([Radius::new_ui_points(0.0)])
            .with_colors([color(LABEL)])
            .with_draw_order(40.0),
    )
    .map_err(sdk(id))?;

    // Curves.
    for s in &panel.series {
        let strips = styled_strips(s, series_polylines(&map, &fig.x, &s.y));
        rec.log_static(
            format!("{base}/curves/{}", s.csv_name),
            &LineStrips2D::new(strips)
                .with_colors([color(s.style.color)])
                .with_radii([Radius::new_ui_points(s.style.width * 0.55)])
                .with_draw_order(10.0),
        )
        .map_err(sdk(id))?;
    }

    // Legend below the frame, two entries per row: a line sample with its label under it.
    let mut legend_lines = Vec::new();
    let mut legend_colors = Vec::new();
    let mut legend_pos = Vec::new();
    let mut legend_lbl = Vec::new();
    for (k, s) in panel.series.iter().enumerate() {
        let (cx, y) = legend_slot(k);
        let sample = vec![[cx - 70.0, y], [cx + 70.0, y]];
        let pieces = match dash_lengths(s.style.dash) {
            None => vec![sample],
            Some((on, off)) => dash_polyline(&sample, on * 0.7, off * 0.7),
        };
        for p in pieces {
            legend_lines.push(p);
            legend_colors.push(color(s.style.color));
        }
        legend_pos.push([cx, y + 5.0]);
        legend_lbl.push(s.name.clone());
    }
    if !panel.series.is_empty() {
        rec.log_static(
            format!("{base}/legend/samples"),
            &LineStrips2D::new(legend_lines)
                .with_colors(legend_colors)
                .with_radii([Radius::new_ui_points(1.4)])
                .with_draw_order(31.0),
        )
        .map_err(sdk(id))?;
        rec.log_static(
            format!("{base}/legend/labels"),
            &Points2D::new(legend_pos)
                .with_labels(legend_lbl)
                .with_show_labels(true)
                .with_radii([Radius::new_ui_points(0.0)])
                .with_colors([color(LABEL)])
                .with_draw_order(32.0),
        )
        .map_err(sdk(id))?;
    }

    // Markers (mode numbers at their peaks).
    let visible: Vec<_> = panel
        .markers
        .iter()
        .filter(|m| {
            m.x >= fig.x_axis.range.0
                && m.x <= fig.x_axis.range.1
                && m.y >= panel.y_axis.range.0
                && m.y <= panel.y_axis.range.1
        })
        .collect();
    if !visible.is_empty() {
        rec.log_static(
            format!("{base}/markers/points"),
            &Points2D::new(visible.iter().map(|m| [map.x(m.x), map.y(m.y)]))
                .with_radii([Radius::new_ui_points(2.0)])
                .with_colors([color(INK)])
                .with_draw_order(20.0),
        )
        .map_err(sdk(id))?;
        rec.log_static(
            format!("{base}/markers/labels"),
            &Points2D::new(visible.iter().map(|m| [map.x(m.x), map.y(m.y) - 22.0]))
                .with_labels(visible.iter().map(|m| m.label.clone()))
                .with_show_labels(true)
                .with_radii([Radius::new_ui_points(0.0)])
                .with_colors([color(LABEL)])
                .with_draw_order(21.0),
        )
        .map_err(sdk(id))?;
    }
    Ok(())
}

/// Centre and height of the k-th legend entry (two per row below the frame).
pub fn legend_slot(k: usize) -> (f32, f32) {
    let col = (k % 2) as f32;
    let row = (k / 2) as f32;
    (FRAME_W * (0.25 + 0.5 * col), FRAME_H + 84.0 + 56.0 * row)
}

/// Visible region of a panel's 2-D view: the frame plus room for tick labels, titles
/// and the legend rows below.
pub fn panel_bounds(panel: &Panel) -> (f64, f64, f64, f64) {
    let rows = panel.series.len().div_ceil(2) as f64;
    (
        -120.0,
        FRAME_W as f64 + 30.0,
        -50.0,
        FRAME_H as f64 + 84.0 + 56.0 * rows + 10.0,
    )
}

/// The blueprint of a figure: its panels stacked on the left (each framed by
/// [`panel_bounds`]), the text panel on the right, side panels collapsed.
pub fn figure_blueprint(fig: &Figure) -> BlueprintSpec {
    let views: Vec<Node> = fig
        .panels
        .iter()
        .map(|p| {
            let (x0, x1, y0, y1) = panel_bounds(p);
            Node::View(
                ViewSpec::new(ViewKind::Spatial2D, p.title.clone(), format!("/panels/{}", p.name))
                    .with_bounds_2d(x0, x1, y0, y1),
            )
        })
        .collect();
    let n = views.len();
    let left = if n == 1 {
        views.into_iter().next().expect("one view")
    } else {
        Node::vertical(views, vec![1.0; n])
    };
    let text = description_view();
    BlueprintSpec {
        root: Node::horizontal(vec![left, text], vec![3.0, 1.0]),
        time_panel: TimePanel::default(),
    }
}

/// The text panel that every figure's blueprint carries beside its plots.
pub fn description_view() -> Node {
    Node::View(ViewSpec::new(
        ViewKind::TextDocument,
        "About this figure",
        "/description",
    ))
}

/// A deterministic recording id derived from the figure id (same command, same ids).
pub fn recording_id(id: &str) -> String {
    // FNV-1a 64-bit, formatted as a UUID-like string.
    let mut h: u64 = 0xcbf29ce484222325;
    for b in id.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("acoss-{id}-{h:016x}")
}

/// Encodes the figure as an `.rrd` (recording plus blueprint) in memory.
pub fn figure_rrd(fig: &Figure) -> Result<Vec<u8>, RrdError> {
    let r = Recording::open(&fig.id, &figure_blueprint(fig), &fig.description_md)?;
    for p in &fig.panels {
        log_panel(&r.rec, fig, p)?;
    }
    r.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dashes_cover_the_line_with_gaps() {
        let line = [[0.0f32, 0.0], [100.0, 0.0]];
        let d = dash_polyline(&line, 10.0, 5.0);
        // 100 units with period 15: 7 dashes (the 7th starts at 90 and ends at 100).
        assert_eq!(d.len(), 7);
        assert!((d[0][1][0] - 10.0).abs() < 1e-4);
        assert!((d[1][0][0] - 15.0).abs() < 1e-4);
        let on: f32 = d.iter().map(|s| s.last().unwrap()[0] - s[0][0]).sum();
        assert!((on - 70.0).abs() < 1e-3, "{on}");
    }

    #[test]
    fn linear_tick_labels_are_clean() {
        assert_eq!(linear_tick_label(1.4000000000000001, 0.2), "1.4");
        assert_eq!(linear_tick_label(-120.0, 20.0), "-120");
        assert_eq!(linear_tick_label(0.05, 0.05), "0.05");
        assert_eq!(linear_tick_label(-0.0000000001, 0.5), "0");
    }

    #[test]
    fn log_ticks_are_decades() {
        let (major, minor) = log_ticks((0.1, 1000.0));
        assert_eq!(major, vec![0.1, 1.0, 10.0, 100.0, 1000.0]);
        assert_eq!(minor.len(), 4 * 8);
    }
}
