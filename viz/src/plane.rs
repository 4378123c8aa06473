//! Figures in a plane: pole–zero maps (× poles, ○ zeros) with an optional animation over
//! a sequence (the recovery iterations), and parametric curves such as Nyquist contours,
//! next to ordinary line figures. One recording with its blueprint, a PNG and a CSV.
//!
//! The caller supplies coordinates already transformed (e.g. the log-compressed radial
//! map of a Nyquist contour); this module only places, styles and labels them.

use crate::blueprint::{BlueprintSpec, Node, TimePanel, ViewKind, ViewSpec};
use crate::figure::{Axis, Figure, Marker, Panel, Series, Style};
use crate::files::Outputs;
use crate::png::{PngError, draw_err, draw_legend, draw_panel, encode_png, ensure_font};
use crate::rrd::{
    FRAME_H, FRAME_W, FrameMap, Recording, RrdError, description_view, legend_slot, log_panel_at, panel_bounds, sdk,
};
use crate::{PNG_PANEL_HEIGHT, PNG_WIDTH, VizError, json_bytes};
use plotters::prelude::*;
use plotters::style::Color as _;
use rerun::{Color, LineStrips2D, Points2D, Radius};
use std::path::Path;

/// How the points of a set are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Glyph {
    /// × (poles).
    Cross,
    /// ○ (zeros).
    Ring,
    /// • (anything else).
    Dot,
}

/// A named set of points.
#[derive(Debug, Clone)]
pub struct PointSet {
    /// Legend name.
    pub name: String,
    /// CSV name of the set.
    pub csv_name: String,
    /// (x, y) in data units.
    pub points: Vec<(f64, f64)>,
    /// Glyph.
    pub glyph: Glyph,
    /// Colour.
    pub color: [u8; 3],
}

/// A parametric curve (NaN breaks it).
#[derive(Debug, Clone)]
pub struct Curve {
    /// Legend name.
    pub name: String,
    /// CSV name.
    pub csv_name: String,
    /// (x, y) in data units, in order.
    pub points: Vec<(f64, f64)>,
    /// Line style.
    pub style: Style,
}

/// One frame of an animation.
#[derive(Debug, Clone)]
pub struct AnimFrame {
    /// Sequence value on the timeline.
    pub index: i64,
    /// Caption shown with the frame (e.g. `q = 1e9`).
    pub label: String,
    /// The point sets of this frame.
    pub sets: Vec<PointSet>,
}

/// An animation of point sets over a sequence timeline.
#[derive(Debug, Clone)]
pub struct Animation {
    /// Timeline name.
    pub timeline: &'static str,
    /// Frames in order.
    pub frames: Vec<AnimFrame>,
}

/// One plane panel.
#[derive(Debug, Clone)]
pub struct PlanePanel {
    /// Entity name.
    pub name: String,
    /// Title.
    pub title: String,
    /// x axis (linear).
    pub x_axis: Axis,
    /// y axis (linear).
    pub y_axis: Axis,
    /// Curves.
    pub curves: Vec<Curve>,
    /// Static point sets.
    pub sets: Vec<PointSet>,
    /// Labelled points.
    pub markers: Vec<Marker>,
    /// Animated point sets (the PNG shows the last frame).
    pub animation: Option<Animation>,
}

/// A part of a plane figure.
#[derive(Debug, Clone)]
pub enum Part {
    /// A plane panel.
    Plane(Box<PlanePanel>),
    /// An ordinary line figure (its panels are drawn in order).
    Lines(Box<Figure>),
}

/// A figure made of plane panels and line figures.
#[derive(Debug, Clone)]
pub struct PlaneFigure {
    /// Id (file stem).
    pub id: String,
    /// Title.
    pub title: String,
    /// Text panel (Markdown).
    pub description_md: String,
    /// Parts, drawn in a grid of two columns.
    pub parts: Vec<Part>,
}

const GLYPH: f32 = 7.0;

fn rgb(c: [u8; 3]) -> Color {
    Color::from_rgb(c[0], c[1], c[2])
}

impl PlanePanel {
    /// The curves as a line [`Figure`] (x concatenated with NaN gaps) so that the frame,
    /// grid, ticks and legend are drawn by the common code.
    fn frame_figure(&self, id: &str) -> Figure {
        let mut x = Vec::new();
        let mut ys: Vec<Vec<f64>> = vec![Vec::new(); self.curves.len()];
        for (k, c) in self.curves.iter().enumerate() {
            for &(px, py) in &c.points {
                // Outside the view the curve is broken, not clamped to the border.
                let (px, py) = if self.inside((px, py)) {
                    (px, py)
                } else {
                    (f64::NAN, f64::NAN)
                };
                x.push(px);
                for (j, y) in ys.iter_mut().enumerate() {
                    y.push(if j == k { py } else { f64::NAN });
                }
            }
            x.push(f64::NAN);
            for y in ys.iter_mut() {
                y.push(f64::NAN);
            }
        }
        Figure {
            id: format!("{id}-{}", self.name),
            title: self.title.clone(),
            description_md: String::new(),
            x_axis: self.x_axis.clone(),
            x,
            panels: vec![Panel {
                name: self.name.clone(),
                title: self.title.clone(),
                y_axis: self.y_axis.clone(),
                series: self
                    .curves
                    .iter()
                    .zip(ys)
                    .map(|(c, y)| Series {
                        name: c.name.clone(),
                        csv_name: c.csv_name.clone(),
                        y,
                        style: c.style,
                    })
                    .collect(),
                markers: self.markers.clone(),
            }],
        }
    }

    fn n_legend(&self) -> usize {
        let anim = self
            .animation
            .as_ref()
            .and_then(|a| a.frames.last())
            .map_or(0, |f| f.sets.len());
        self.curves.len() + self.sets.len() + anim
    }

    fn inside(&self, p: (f64, f64)) -> bool {
        let (x0, x1) = self.x_axis.range;
        let (y0, y1) = self.y_axis.range;
        p.0.is_finite() && p.1.is_finite() && p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1
    }
}

/// Glyph geometry in frame coordinates around (fx, fy).
fn glyph_strips(g: Glyph, fx: f32, fy: f32, h: f32) -> Vec<Vec<[f32; 2]>> {
    match g {
        Glyph::Cross => vec![
            vec![[fx - h, fy - h], [fx + h, fy + h]],
            vec![[fx - h, fy + h], [fx + h, fy - h]],
        ],
        Glyph::Ring => vec![
            (0..=16)
                .map(|k| {
                    let t = k as f32 / 16.0 * std::f32::consts::TAU;
                    [fx + h * t.cos(), fy + h * t.sin()]
                })
                .collect(),
        ],
        Glyph::Dot => vec![],
    }
}

fn log_set(
    rec: &rerun::RecordingStream,
    id: &str,
    panel: &PlanePanel,
    map: &FrameMap,
    set: &PointSet,
    path: &str,
    is_static: bool,
) -> Result<(), RrdError> {
    let pts: Vec<(f32, f32)> = set
        .points
        .iter()
        .filter(|p| panel.inside(**p))
        .map(|p| (map.x(p.0), map.y(p.1)))
        .collect();
    let log = |ent: String, arch: &dyn rerun::AsComponents| {
        if is_static {
            rec.log_static(ent, arch)
        } else {
            rec.log(ent, arch)
        }
    };
    match set.glyph {
        Glyph::Dot => log(
            path.to_string(),
            &Points2D::new(pts.iter().map(|p| [p.0, p.1]))
                .with_colors([rgb(set.color)])
                .with_radii([Radius::new_ui_points(2.5)])
                .with_draw_order(15.0),
        ),
        g => {
            let strips: Vec<Vec<[f32; 2]>> = pts.iter().flat_map(|p| glyph_strips(g, p.0, p.1, GLYPH)).collect();
            log(
                path.to_string(),
                &LineStrips2D::new(strips)
                    .with_colors([rgb(set.color)])
                    .with_radii([Radius::new_ui_points(1.1)])
                    .with_draw_order(15.0),
            )
        }
    }
    .map_err(sdk(id))
}

fn log_legend_entry(
    rec: &rerun::RecordingStream,
    id: &str,
    base: &str,
    slot: usize,
    set: &PointSet,
) -> Result<(), RrdError> {
    let (cx, y) = legend_slot(slot);
    let strips = glyph_strips(set.glyph, cx - 50.0, y, GLYPH);
    if set.glyph == Glyph::Dot {
        rec.log_static(
            format!("{base}/legend/glyph_{slot}"),
            &Points2D::new([[cx - 50.0, y]])
                .with_colors([rgb(set.color)])
                .with_radii([Radius::new_ui_points(3.0)])
                .with_draw_order(31.0),
        )
        .map_err(sdk(id))?;
    } else {
        rec.log_static(
            format!("{base}/legend/glyph_{slot}"),
            &LineStrips2D::new(strips)
                .with_colors([rgb(set.color)])
                .with_radii([Radius::new_ui_points(1.2)])
                .with_draw_order(31.0),
        )
        .map_err(sdk(id))?;
    }
    rec.log_static(
        format!("{base}/legend/glyph_label_{slot}"),
        &Points2D::new([[cx + 10.0, y + 5.0]])
            .with_labels([set.name.clone()])
            .with_show_labels(true)
            .with_radii([Radius::new_ui_points(0.0)])
            .with_colors([rgb([250, 250, 250])])
            .with_draw_order(32.0),
    )
    .map_err(sdk(id))
}

fn plane_bounds(panel: &PlanePanel) -> (f64, f64, f64, f64) {
    let rows = panel.n_legend().div_ceil(2) as f64;
    (
        -120.0,
        FRAME_W as f64 + 30.0,
        -50.0,
        FRAME_H as f64 + 84.0 + 56.0 * rows + 10.0,
    )
}

/// The blueprint: the parts in a two-column grid, the text panel on the right; the time
/// panel open on the animation's timeline when there is one.
fn blueprint(pf: &PlaneFigure) -> BlueprintSpec {
    let mut views = Vec::new();
    let mut timeline = None;
    for (k, part) in pf.parts.iter().enumerate() {
        match part {
            Part::Plane(p) => {
                let (x0, x1, y0, y1) = plane_bounds(p);
                views.push(Node::View(
                    ViewSpec::new(ViewKind::Spatial2D, p.title.clone(), format!("/parts/p{k}"))
                        .with_bounds_2d(x0, x1, y0, y1),
                ));
                if let Some(a) = &p.animation {
                    timeline = Some(a.timeline.to_string());
                }
            }
            Part::Lines(f) => {
                for (j, panel) in f.panels.iter().enumerate() {
                    let (x0, x1, y0, y1) = panel_bounds(panel);
                    views.push(Node::View(
                        ViewSpec::new(ViewKind::Spatial2D, panel.title.clone(), format!("/parts/p{k}_{j}"))
                            .with_bounds_2d(x0, x1, y0, y1),
                    ));
                }
            }
        }
    }
    let left = if views.len() == 1 {
        views.pop().expect("one view")
    } else {
        Node::grid(views, 2)
    };
    let text = description_view();
    BlueprintSpec {
        root: Node::horizontal(vec![left, text], vec![3.0, 1.0]),
        time_panel: TimePanel {
            expanded: timeline.is_some(),
            timeline,
            play_looping: false,
        },
    }
}

/// The recording.
pub fn plane_rrd(pf: &PlaneFigure) -> Result<Vec<u8>, RrdError> {
    let id = pf.id.as_str();
    let r = Recording::open(id, &blueprint(pf), &pf.description_md)?;
    let rec = &r.rec;
    for (k, part) in pf.parts.iter().enumerate() {
        match part {
            Part::Plane(p) => {
                let base = format!("parts/p{k}");
                let ff = p.frame_figure(id);
                log_panel_at(rec, &ff, &ff.panels[0], &base)?;
                let map = FrameMap::for_panel(&ff, &ff.panels[0]);
                let mut slot = p.curves.len();
                for s in &p.sets {
                    log_set(rec, id, p, &map, s, &format!("{base}/sets/{}", s.csv_name), true)?;
                    log_legend_entry(rec, id, &base, slot, s)?;
                    slot += 1;
                }
                if let Some(a) = &p.animation {
                    if let Some(last) = a.frames.last() {
                        for s in &last.sets {
                            log_legend_entry(rec, id, &base, slot, s)?;
                            slot += 1;
                        }
                    }
                    for f in &a.frames {
                        rec.set_time_sequence(a.timeline, f.index);
                        for s in &f.sets {
                            log_set(rec, id, p, &map, s, &format!("{base}/animated/{}", s.csv_name), false)?;
                        }
                        rec.log(
                            format!("{base}/animated/caption"),
                            &Points2D::new([[FRAME_W - 150.0, 24.0]])
                                .with_labels([f.label.clone()])
                                .with_show_labels(true)
                                .with_radii([Radius::new_ui_points(0.0)])
                                .with_colors([rgb([250, 250, 250])])
                                .with_draw_order(40.0),
                        )
                        .map_err(sdk(id))?;
                    }
                    rec.reset_time();
                }
            }
            Part::Lines(f) => {
                for (j, panel) in f.panels.iter().enumerate() {
                    log_panel_at(rec, f, panel, &format!("parts/p{k}_{j}"))?;
                }
            }
        }
    }
    r.finish()
}

fn draw_plane(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    id: &str,
    p: &PlanePanel,
) -> Result<(), PngError> {
    let (x0, x1) = p.x_axis.range;
    let (y0, y1) = p.y_axis.range;
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(draw_err(id))?;
    chart
        .configure_mesh()
        .x_desc(p.x_axis.title())
        .y_desc(p.y_axis.title())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(200, 200, 200))
        .draw()
        .map_err(draw_err(id))?;
    for c in &p.curves {
        let col = RGBColor(c.style.color[0], c.style.color[1], c.style.color[2]);
        let style = ShapeStyle {
            color: col.to_rgba(),
            filled: false,
            stroke_width: c.style.width.round().max(1.0) as u32,
        };
        let mut first = true;
        let mut seg: Vec<(f64, f64)> = Vec::new();
        let dash = match c.style.dash {
            crate::figure::Dash::Solid => None,
            crate::figure::Dash::Dashed => Some((10, 6)),
            crate::figure::Dash::Dotted => Some((2, 4)),
            crate::figure::Dash::DashDot => Some((18, 5)),
        };
        let mut flush = |seg: &mut Vec<(f64, f64)>, first: &mut bool| -> Result<(), PngError> {
            if seg.len() > 1 {
                let pts = std::mem::take(seg);
                let a = match dash {
                    None => chart.draw_series(LineSeries::new(pts, style)).map_err(draw_err(id))?,
                    Some((on, off)) => chart
                        .draw_series(DashedLineSeries::new(pts, on, off, style))
                        .map_err(draw_err(id))?,
                };
                if *first {
                    match dash {
                        None => {
                            a.label(c.name.clone())
                                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 28, y)], style));
                        }
                        Some((on, off)) => {
                            a.label(c.name.clone()).legend(move |(x, y)| {
                                plotters::element::DashedPathElement::new(
                                    vec![(x, y), (x + 28, y)],
                                    on.min(8),
                                    off.min(4),
                                    style,
                                )
                            });
                        }
                    }
                    *first = false;
                }
            }
            seg.clear();
            Ok(())
        };
        for &(x, y) in &c.points {
            if p.inside((x, y)) {
                seg.push((x, y));
            } else {
                flush(&mut seg, &mut first)?;
            }
        }
        flush(&mut seg, &mut first)?;
    }
    let last: Vec<PointSet> = p
        .animation
        .as_ref()
        .and_then(|a| a.frames.last())
        .map_or(vec![], |f| f.sets.clone());
    for s in p.sets.iter().chain(last.iter()) {
        let col = RGBColor(s.color[0], s.color[1], s.color[2]);
        let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(|q| p.inside(*q)).collect();
        let style = ShapeStyle {
            color: col.to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        let anno = match s.glyph {
            Glyph::Cross => chart
                .draw_series(pts.iter().map(|q| Cross::new(*q, 5, style)))
                .map_err(draw_err(id))?,
            Glyph::Ring => chart
                .draw_series(pts.iter().map(|q| Circle::new(*q, 5, style)))
                .map_err(draw_err(id))?,
            Glyph::Dot => chart
                .draw_series(pts.iter().map(|q| Circle::new(*q, 2, col.filled())))
                .map_err(draw_err(id))?,
        };
        let g = s.glyph;
        anno.label(s.name.clone())
            .legend(move |(x, y)| -> DynElement<'static, BitMapBackend, (i32, i32)> {
                match g {
                    Glyph::Cross => Cross::new((x + 10, y), 5, style).into_dyn(),
                    Glyph::Ring => Circle::new((x + 10, y), 5, style).into_dyn(),
                    Glyph::Dot => Circle::new((x + 10, y), 3, col.filled()).into_dyn(),
                }
            });
    }
    for m in p.markers.iter().filter(|m| p.inside((m.x, m.y))) {
        let style = TextStyle::from(("sans-serif", 13).into_font()).pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Left,
            plotters::style::text_anchor::VPos::Bottom,
        ));
        chart
            .draw_series(std::iter::once(Circle::new((m.x, m.y), 3, BLACK.filled())))
            .map_err(draw_err(id))?;
        chart
            .draw_series(std::iter::once(Text::new(format!(" {}", m.label), (m.x, m.y), style)))
            .map_err(draw_err(id))?;
    }
    draw_legend(&mut chart, id)
}

/// The PNG: the parts in a two-column grid.
pub fn plane_png(pf: &PlaneFigure) -> Result<Vec<u8>, PngError> {
    ensure_font();
    let id = pf.id.as_str();
    // Every panel is one cell.
    let cells: Vec<(usize, Option<usize>)> = pf
        .parts
        .iter()
        .enumerate()
        .flat_map(|(k, part)| match part {
            Part::Plane(_) => vec![(k, None)],
            Part::Lines(f) => (0..f.panels.len()).map(|j| (k, Some(j))).collect(),
        })
        .collect();
    let cols = if cells.len() == 1 { 1 } else { 2 };
    let rows = cells.len().div_ceil(cols);
    let title_h = 40u32;
    let height = title_h + rows as u32 * PNG_PANEL_HEIGHT;
    let width = PNG_WIDTH;
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err(id))?;
        let (top, rest) = root.split_vertically(title_h);
        top.titled(&pf.title, ("sans-serif", 20)).map_err(draw_err(id))?;
        let areas = rest.split_evenly((rows, cols));
        for (area, &(k, j)) in areas.iter().zip(&cells) {
            match (&pf.parts[k], j) {
                (Part::Plane(p), _) => draw_plane(area, id, p)?,
                (Part::Lines(f), Some(j)) => draw_panel(area, f, &f.panels[j])?,
                (Part::Lines(_), None) => {}
            }
        }
        root.present().map_err(draw_err(id))?;
    }
    encode_png(id, width, height, buf)
}

/// The CSV: long format `part,set,frame,x,y` (frame empty for static data); line parts
/// list their series over their x grid.
pub fn plane_csv(pf: &PlaneFigure) -> String {
    let mut s = String::from("part,set,frame,x,y\n");
    let mut row =
        |part: &str, set: &str, frame: &str, x: f64, y: f64| s.push_str(&format!("{part},{set},{frame},{x:e},{y:e}\n"));
    for part in &pf.parts {
        match part {
            Part::Plane(p) => {
                for c in &p.curves {
                    for &(x, y) in &c.points {
                        row(&p.name, &c.csv_name, "", x, y);
                    }
                }
                for set in &p.sets {
                    for &(x, y) in &set.points {
                        row(&p.name, &set.csv_name, "", x, y);
                    }
                }
                if let Some(a) = &p.animation {
                    for f in &a.frames {
                        for set in &f.sets {
                            for &(x, y) in &set.points {
                                row(&p.name, &set.csv_name, &f.index.to_string(), x, y);
                            }
                        }
                    }
                }
            }
            Part::Lines(f) => {
                for panel in &f.panels {
                    for ser in &panel.series {
                        for (&x, &y) in f.x.iter().zip(&ser.y) {
                            row(&panel.name, &ser.csv_name, "", x, y);
                        }
                    }
                }
            }
        }
    }
    s
}

/// Checks the parts (a caller bug otherwise).
pub fn validate(pf: &PlaneFigure) -> Result<(), String> {
    for part in &pf.parts {
        match part {
            Part::Plane(p) => {
                if p.x_axis.scale != crate::figure::Scale::Linear || p.y_axis.scale != crate::figure::Scale::Linear {
                    return Err(format!("{}: plane panel {} needs linear axes", pf.id, p.name));
                }
                if !(p.x_axis.range.0 < p.x_axis.range.1 && p.y_axis.range.0 < p.y_axis.range.1) {
                    return Err(format!("{}: plane panel {} has an empty range", pf.id, p.name));
                }
            }
            Part::Lines(f) => f.validate()?,
        }
    }
    Ok(())
}

/// Writes `<id>.rrd`, `.png`, `.csv`, `.json`.
pub fn plane_outputs(dir: &Path, pf: &PlaneFigure, json: &serde_json::Value) -> Result<Outputs, VizError> {
    validate(pf).map_err(VizError::Figure)?;
    let mut out = Outputs::new();
    out.add(dir.join(format!("{}.rrd", pf.id)), plane_rrd(pf)?);
    out.add(dir.join(format!("{}.png", pf.id)), plane_png(pf)?);
    out.add(dir.join(format!("{}.csv", pf.id)), plane_csv(pf).into_bytes());
    out.add(dir.join(format!("{}.json", pf.id)), json_bytes(&pf.id, json)?);
    Ok(out)
}
