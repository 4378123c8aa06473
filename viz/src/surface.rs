//! Surfaces over a 2-D parameter grid (expected-likelihood sweeps, Figs 4-4..4-6): a 3-D
//! mesh, a colour-banded heat map and 1-D slices, as one recording with its blueprint, a
//! PNG of the same data and a CSV of the grid.
//!
//! The caller supplies the displayed height (e.g. $\log_{10}(1 + (I^*-\min I^*)/s)$) as well
//! as the raw values; this module only maps them to geometry and colours.

use crate::blueprint::{BlueprintSpec, Node, TimePanel, ViewKind, ViewSpec};
use crate::figure::{Axis, Figure, Scale};
use crate::files::Outputs;
use crate::png::{PngError, draw_err, draw_legend, draw_panel, encode_png, ensure_font};
use crate::rrd::{Recording, RrdError, description_view, log_panel_at, panel_bounds, sdk};
use crate::{PNG_WIDTH, VizError, json_bytes};
use plotters::prelude::*;
use plotters::style::Color as _;
use rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D;
use rerun::{Color, Image, LineStrips3D, Mesh3D, Points2D, Points3D, Radius};
use std::path::Path;

/// A labelled point on the surface (truth, minima).
#[derive(Debug, Clone)]
pub struct SurfacePoint {
    /// x (data units).
    pub x: f64,
    /// y (data units).
    pub y: f64,
    /// Label.
    pub label: String,
    /// Colour.
    pub color: [u8; 3],
}

/// A surface figure.
#[derive(Debug, Clone)]
pub struct SurfaceFigure {
    /// Id (file stem).
    pub id: String,
    /// Title.
    pub title: String,
    /// Text panel (Markdown).
    pub description_md: String,
    /// x axis, e.g. ω: linear, or [`Scale::Log10`] for a log-spaced grid (geometry, heat map
    /// and labels are then uniform in log₁₀ x).
    pub x_axis: Axis,
    /// y axis (linear), e.g. ζ.
    pub y_axis: Axis,
    /// x grid.
    pub x: Vec<f64>,
    /// y grid.
    pub y: Vec<f64>,
    /// Displayed height `z[i][j]` at `(x[i], y[j])`.
    pub z: Vec<Vec<f64>>,
    /// What the height is (label with unit/transform).
    pub z_label: String,
    /// CSV name of the height column.
    pub z_csv: String,
    /// Raw values for the CSV, with their column name.
    pub raw: Vec<Vec<f64>>,
    /// CSV name of the raw column.
    pub raw_csv: String,
    /// Marked points.
    pub points: Vec<SurfacePoint>,
    /// 1-D slices, one single-panel figure each.
    pub slices: Vec<Figure>,
}

/// Colour map (a perceptual dark-blue → yellow ramp) quantised into `bands` bands.
fn colormap(t: f64, bands: usize) -> [u8; 3] {
    const STOPS: [[f64; 3]; 6] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [190.0, 223.0, 38.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 1.0 };
    let t = if bands > 0 {
        ((t * bands as f64).floor() / bands as f64 + 0.5 / bands as f64).min(1.0)
    } else {
        t
    };
    let s = t * (STOPS.len() - 1) as f64;
    let k = (s.floor() as usize).min(STOPS.len() - 2);
    let f = s - k as f64;
    let mut c = [0u8; 3];
    for i in 0..3 {
        c[i] = (STOPS[k][i] + f * (STOPS[k + 1][i] - STOPS[k][i])).round() as u8;
    }
    c
}

impl SurfaceFigure {
    fn z_range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for v in self.z.iter().flatten().filter(|v| v.is_finite()) {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        if lo >= hi || lo.is_nan() || hi.is_nan() {
            (lo.min(0.0), lo.min(0.0) + 1.0)
        } else {
            (lo, hi)
        }
    }

    /// Checks the grid shapes (a caller bug otherwise).
    pub fn validate(&self) -> Result<(), String> {
        if self.z.len() != self.x.len() || self.z.iter().any(|r| r.len() != self.y.len()) {
            return Err(format!(
                "surface {}: z must be {}×{}",
                self.id,
                self.x.len(),
                self.y.len()
            ));
        }
        if self.raw.len() != self.x.len() || self.raw.iter().any(|r| r.len() != self.y.len()) {
            return Err(format!(
                "surface {}: raw must be {}×{}",
                self.id,
                self.x.len(),
                self.y.len()
            ));
        }
        if self.x_axis.scale == Scale::Log10 && self.x.iter().any(|&x| x.is_nan() || x <= 0.0) {
            return Err(format!("surface {}: a log x axis needs positive x", self.id));
        }
        for f in &self.slices {
            f.validate()?;
        }
        Ok(())
    }

    /// The x coordinate the geometry is uniform in: x, or log₁₀ x on a log axis.
    fn xc(&self, x: f64) -> f64 {
        if self.x_axis.scale == Scale::Log10 {
            x.log10()
        } else {
            x
        }
    }

    /// The data x at a fraction `f` of the axis (inverse of [`Self::xc`] along the range).
    fn x_at(&self, f: f64) -> f64 {
        let (a, b) = (self.xc(self.x_axis.range.0), self.xc(self.x_axis.range.1));
        let c = a + f * (b - a);
        if self.x_axis.scale == Scale::Log10 {
            10f64.powf(c)
        } else {
            c
        }
    }

    fn norm(&self, x: f64, y: f64) -> (f32, f32) {
        let (x0, x1) = (self.xc(self.x_axis.range.0), self.xc(self.x_axis.range.1));
        let (y0, y1) = self.y_axis.range;
        (((self.xc(x) - x0) / (x1 - x0)) as f32, ((y - y0) / (y1 - y0)) as f32)
    }

    /// Height of the displayed surface at a grid-interpolated point (nearest grid node).
    fn z_at(&self, x: f64, y: f64) -> f64 {
        let i = nearest(&self.x, x);
        let j = nearest(&self.y, y);
        self.z[i][j]
    }
}

fn nearest(v: &[f64], x: f64) -> usize {
    v.iter()
        .enumerate()
        .min_by(|a, b| (a.1 - x).abs().total_cmp(&(b.1 - x).abs()))
        .map_or(0, |p| p.0)
}

const BANDS: usize = 12;
const HEIGHT: f32 = 0.5;

fn rgb(c: [u8; 3]) -> Color {
    Color::from_rgb(c[0], c[1], c[2])
}

/// The blueprint: 3-D surface and heat map on the left, slices in the middle, text right.
fn blueprint(sf: &SurfaceFigure) -> BlueprintSpec {
    let eye = EyeControls3D::new()
        .with_position([1.9f32, -1.3, 1.5])
        .with_look_target([0.5f32, 0.5, 0.1])
        .with_eye_up([0.0f32, 0.0, 1.0]);
    let left = Node::vertical(
        vec![
            Node::View(
                ViewSpec::new(ViewKind::Spatial3D, "surface (3-D)", "/surface").with_property("EyeControls3D", &eye),
            ),
            Node::View(
                ViewSpec::new(ViewKind::Spatial2D, "heat map", "/heatmap").with_bounds_2d(-0.25, 1.1, -0.12, 1.22),
            ),
        ],
        vec![1.2, 1.0],
    );
    let slices: Vec<Node> = sf
        .slices
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let p = &f.panels[0];
            let (x0, x1, y0, y1) = panel_bounds(p);
            Node::View(
                ViewSpec::new(ViewKind::Spatial2D, p.title.clone(), format!("/slices/s{k}"))
                    .with_bounds_2d(x0, x1, y0, y1),
            )
        })
        .collect();
    let n = slices.len().max(1);
    let mid = Node::vertical(slices, vec![1.0; n]);
    let text = description_view();
    BlueprintSpec {
        root: Node::horizontal(vec![left, mid, text], vec![2.2, 2.0, 1.0]),
        time_panel: TimePanel::default(),
    }
}

/// The recording.
pub fn surface_rrd(sf: &SurfaceFigure) -> Result<Vec<u8>, RrdError> {
    let id = sf.id.as_str();
    let r = Recording::open(id, &blueprint(sf), &sf.description_md)?;
    let rec = &r.rec;
    let (zlo, zhi) = sf.z_range();
    let h = |z: f64| (HEIGHT as f64 * (z - zlo) / (zhi - zlo)) as f32;
    // Mesh.
    let (nx, ny) = (sf.x.len(), sf.y.len());
    let mut pos = Vec::with_capacity(nx * ny);
    let mut cols = Vec::with_capacity(nx * ny);
    for i in 0..nx {
        for j in 0..ny {
            let (u, v) = sf.norm(sf.x[i], sf.y[j]);
            let z = sf.z[i][j];
            pos.push([u, v, if z.is_finite() { h(z) } else { HEIGHT }]);
            cols.push(rgb(colormap((z - zlo) / (zhi - zlo), BANDS)));
        }
    }
    let mut tri = Vec::new();
    for i in 0..nx.saturating_sub(1) {
        for j in 0..ny.saturating_sub(1) {
            let a = (i * ny + j) as u32;
            let b = ((i + 1) * ny + j) as u32;
            tri.push([a, b, a + 1]);
            tri.push([b, b + 1, a + 1]);
        }
    }
    rec.log_static(
        "surface/mesh",
        &Mesh3D::new(pos).with_vertex_colors(cols).with_triangle_indices(tri),
    )
    .map_err(sdk(id))?;
    // Base frame with ticks.
    let frame = vec![
        vec![
            [0.0f32, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0],
        ],
        vec![[0.0, 0.0, 0.0], [0.0, 0.0, HEIGHT]],
    ];
    rec.log_static(
        "surface/frame",
        &LineStrips3D::new(frame)
            .with_colors([rgb([60, 60, 60])])
            .with_radii([Radius::new_ui_points(1.0)]),
    )
    .map_err(sdk(id))?;
    let mut tick_pos = Vec::new();
    let mut tick_lbl = Vec::new();
    for (k, xv) in [0.0, 0.5, 1.0].map(|f| sf.x_at(f)).into_iter().enumerate() {
        tick_pos.push([k as f32 * 0.5, -0.08, 0.0]);
        tick_lbl.push(format!("{} = {:.4}", sf.x_axis.label, xv));
    }
    for (k, &yv) in [
        sf.y_axis.range.0,
        0.5 * (sf.y_axis.range.0 + sf.y_axis.range.1),
        sf.y_axis.range.1,
    ]
    .iter()
    .enumerate()
    {
        tick_pos.push([-0.12, k as f32 * 0.5, 0.0]);
        tick_lbl.push(format!("{} = {:.5}", sf.y_axis.label, yv));
    }
    tick_pos.push([0.0, 0.0, HEIGHT + 0.04]);
    tick_lbl.push(sf.z_label.clone());
    rec.log_static(
        "surface/ticks",
        &Points3D::new(tick_pos)
            .with_labels(tick_lbl)
            .with_radii([Radius::new_ui_points(0.0)])
            .with_show_labels(true),
    )
    .map_err(sdk(id))?;
    if !sf.points.is_empty() {
        let p3: Vec<[f32; 3]> = sf
            .points
            .iter()
            .map(|p| {
                let (u, v) = sf.norm(p.x, p.y);
                [u, v, h(sf.z_at(p.x, p.y)) + 0.02]
            })
            .collect();
        rec.log_static(
            "surface/points",
            &Points3D::new(p3)
                .with_labels(sf.points.iter().map(|p| p.label.clone()))
                .with_colors(sf.points.iter().map(|p| rgb(p.color)))
                .with_radii([Radius::new_ui_points(6.0)])
                .with_show_labels(true),
        )
        .map_err(sdk(id))?;
    }
    // Heat map: image of nx × ny pixels, ζ upward (row 0 = largest y), placed in [0,1]².
    let (w_px, h_px) = (nx as u32, ny as u32);
    let mut img = vec![0u8; (w_px * h_px * 3) as usize];
    for i in 0..nx {
        for j in 0..ny {
            let c = colormap((sf.z[i][j] - zlo) / (zhi - zlo), BANDS);
            let row = ny - 1 - j;
            let o = 3 * (row * nx + i);
            img[o..o + 3].copy_from_slice(&c);
        }
    }
    rec.log_static("heatmap/image", &Image::from_rgb24(img, [w_px, h_px]))
        .map_err(sdk(id))?;
    // The image occupies pixel space [0, nx] × [0, ny]: scale it onto the unit square the
    // labels and points use (y down, ζ up).
    let sx = nx as f32;
    let sy = ny as f32;
    rec.log_static(
        "heatmap/image",
        &rerun::Transform3D::from_scale([1.0 / sx, 1.0 / sy, 1.0]),
    )
    .map_err(sdk(id))?;
    if !sf.points.is_empty() {
        rec.log_static(
            "heatmap/points",
            &Points2D::new(sf.points.iter().map(|p| {
                let (u, v) = sf.norm(p.x, p.y);
                [u, 1.0 - v]
            }))
            .with_labels(sf.points.iter().map(|p| p.label.clone()))
            .with_colors(sf.points.iter().map(|p| rgb(p.color)))
            .with_radii([Radius::new_ui_points(5.0)])
            .with_show_labels(true)
            .with_draw_order(50.0),
        )
        .map_err(sdk(id))?;
    }
    let mut lp = Vec::new();
    let mut ll = Vec::new();
    for k in 0..=4 {
        let f = k as f64 / 4.0;
        let xv = sf.x_at(f);
        let yv = sf.y_axis.range.0 + f * (sf.y_axis.range.1 - sf.y_axis.range.0);
        lp.push([f as f32, 1.05]);
        ll.push(format!("{xv:.4}"));
        lp.push([-0.12, 1.0 - f as f32]);
        ll.push(format!("{yv:.5}"));
    }
    lp.push([0.5, 1.15]);
    ll.push(sf.x_axis.title());
    lp.push([-0.12, -0.07]);
    ll.push(format!(
        "{} ↑; colour: {} ({BANDS} bands)",
        sf.y_axis.title(),
        sf.z_label
    ));
    rec.log_static(
        "heatmap/labels",
        &Points2D::new(lp)
            .with_labels(ll)
            .with_radii([Radius::new_ui_points(0.0)])
            .with_show_labels(true)
            .with_colors([rgb([250, 250, 250])]),
    )
    .map_err(sdk(id))?;
    // Slices.
    for (k, f) in sf.slices.iter().enumerate() {
        log_panel_at(rec, f, &f.panels[0], &format!("slices/s{k}"))?;
    }
    r.finish()
}

/// The PNG: heat map with the marked points on top, the slices below.
pub fn surface_png(sf: &SurfaceFigure) -> Result<Vec<u8>, PngError> {
    ensure_font();
    let id = sf.id.as_str();
    let width = PNG_WIDTH;
    let (title_h, map_h, slice_h) = (40u32, 640u32, 520u32);
    let height = title_h + map_h + slice_h;
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err(id))?;
        let (top, rest) = root.split_vertically(title_h);
        top.titled(&sf.title, ("sans-serif", 20)).map_err(draw_err(id))?;
        let (map_area, slice_area) = rest.split_vertically(map_h);
        // Drawn in the coordinate the grid is uniform in (log₁₀ ω on a log axis), labelled in
        // data units.
        let (x0, x1) = (sf.xc(sf.x_axis.range.0), sf.xc(sf.x_axis.range.1));
        let (y0, y1) = sf.y_axis.range;
        let log_x = sf.x_axis.scale == Scale::Log10;
        let x_fmt = move |v: &f64| {
            if log_x {
                format!("{:.3}", 10f64.powf(*v))
            } else {
                format!("{v:.4}")
            }
        };
        let mut chart = ChartBuilder::on(&map_area)
            .caption(
                format!("{} over ({}, {})", sf.z_label, sf.x_axis.label, sf.y_axis.label),
                ("sans-serif", 16),
            )
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(draw_err(id))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(sf.x_axis.title())
            .y_desc(sf.y_axis.title())
            .x_label_formatter(&x_fmt)
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 15))
            .draw()
            .map_err(draw_err(id))?;
        let (zlo, zhi) = sf.z_range();
        let half = |v: &[f64], k: usize| {
            let lo = if k == 0 { v[0] } else { 0.5 * (v[k - 1] + v[k]) };
            let hi = if k + 1 == v.len() {
                v[k]
            } else {
                0.5 * (v[k] + v[k + 1])
            };
            (lo, hi)
        };
        let xs: Vec<f64> = sf.x.iter().map(|&x| sf.xc(x)).collect();
        for i in 0..sf.x.len() {
            let (xa, xb) = half(&xs, i);
            for j in 0..sf.y.len() {
                let (ya, yb) = half(&sf.y, j);
                let c = colormap((sf.z[i][j] - zlo) / (zhi - zlo), BANDS);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(xa, ya), (xb, yb)],
                        RGBColor(c[0], c[1], c[2]).filled(),
                    )))
                    .map_err(draw_err(id))?;
            }
        }
        for p in &sf.points {
            let col = RGBColor(p.color[0], p.color[1], p.color[2]);
            chart
                .draw_series(std::iter::once(Circle::new((sf.xc(p.x), p.y), 6, col.filled())))
                .map_err(draw_err(id))?
                .label(p.label.clone())
                .legend(move |(x, y)| Circle::new((x, y), 5, col.filled()));
            chart
                .draw_series(std::iter::once(Circle::new(
                    (sf.xc(p.x), p.y),
                    7,
                    BLACK.stroke_width(1),
                )))
                .map_err(draw_err(id))?;
        }
        draw_legend(&mut chart, id)?;
        let areas = slice_area.split_evenly((1, sf.slices.len().max(1)));
        for (area, f) in areas.iter().zip(&sf.slices) {
            draw_panel(area, f, &f.panels[0])?;
        }
        root.present().map_err(draw_err(id))?;
    }
    encode_png(id, width, height, buf)
}

/// The CSV of the grid: one row per grid point (the slices go to their own CSVs).
pub fn surface_csv(sf: &SurfaceFigure) -> String {
    let mut s = format!(
        "{},{},{},{}\n",
        sf.x_axis.csv_name, sf.y_axis.csv_name, sf.raw_csv, sf.z_csv
    );
    for i in 0..sf.x.len() {
        for j in 0..sf.y.len() {
            s.push_str(&format!(
                "{:e},{:e},{:e},{:e}\n",
                sf.x[i], sf.y[j], sf.raw[i][j], sf.z[i][j]
            ));
        }
    }
    s
}

/// The four files of a surface figure (nothing written until [`Outputs::commit`]).
pub fn surface_outputs(dir: &Path, sf: &SurfaceFigure, json: &serde_json::Value) -> Result<Outputs, VizError> {
    sf.validate().map_err(VizError::Figure)?;
    let mut out = Outputs::new();
    out.add(dir.join(format!("{}.rrd", sf.id)), surface_rrd(sf)?);
    out.add(dir.join(format!("{}.png", sf.id)), surface_png(sf)?);
    out.add(dir.join(format!("{}.csv", sf.id)), surface_csv(sf).into_bytes());
    // The slices are plotted too: their data beside the grid's (`<id>-slice-0.csv`, …).
    for f in &sf.slices {
        out.add(
            dir.join(format!("{}.csv", f.id)),
            crate::csv::figure_csv(f).into_bytes(),
        );
    }
    out.add(dir.join(format!("{}.json", sf.id)), json_bytes(&sf.id, json)?);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colormap_bands_are_monotone_and_distinct() {
        let c0 = colormap(0.0, BANDS);
        let c1 = colormap(1.0, BANDS);
        assert_ne!(c0, c1);
        // Quantised: values inside one band share a colour.
        assert_eq!(colormap(0.01, BANDS), colormap(0.02, BANDS));
        assert_ne!(colormap(0.01, BANDS), colormap(0.2, BANDS));
    }

    fn figure(scale: Scale) -> SurfaceFigure {
        let x: Vec<f64> = (0..5).map(|k| 10f64.powi(k - 1)).collect();
        let y = vec![0.0, 1.0];
        let mut x_axis = Axis::omega((0.1, 1000.0));
        x_axis.scale = scale;
        SurfaceFigure {
            id: "t".into(),
            title: "t".into(),
            description_md: String::new(),
            x_axis,
            y_axis: Axis::linear("y", "", (0.0, 1.0), 0.5, "y"),
            z: vec![vec![0.0, 1.0]; x.len()],
            raw: vec![vec![0.0, 1.0]; x.len()],
            x,
            y,
            z_label: "z".into(),
            z_csv: "z".into(),
            raw_csv: "raw".into(),
            points: vec![],
            slices: vec![],
        }
    }

    /// A log-spaced grid is uniform on a log axis: decades map to equal fractions, and
    /// `x_at` inverts the mapping; on a linear axis the mapping is affine.
    #[test]
    fn log_axis_geometry_is_uniform_in_log_x() {
        let sf = figure(Scale::Log10);
        for (k, &x) in sf.x.iter().enumerate() {
            let (u, _) = sf.norm(x, 0.0);
            assert!((u as f64 - k as f64 / 4.0).abs() < 1e-6, "x {x}: u {u}");
            assert!((sf.x_at(k as f64 / 4.0) / x - 1.0).abs() < 1e-12);
        }
        let lin = figure(Scale::Linear);
        assert!((lin.norm(500.05, 0.0).0 - 0.5).abs() < 1e-6);
        assert!((lin.x_at(0.5) - 500.05).abs() < 1e-9);
    }
}
