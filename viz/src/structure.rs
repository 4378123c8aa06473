//! Animated mode shapes: a structure (line strips, labelled stations, static boxes)
//! deformed by each mode and animated on a `phase` timeline, one 3-D view per mode, the
//! mode table beside them. The PNG and CSV carry 2-D projections of the same shapes.

use crate::blueprint::{BlueprintSpec, Node, TimePanel, ViewKind, ViewSpec};
use crate::files::Outputs;
use crate::rrd::{Recording, RrdError, sdk};
use crate::{Figure, PNG_PANEL_HEIGHT, PNG_WIDTH, VizError, json_bytes};
use acoss_analyses::cases::shapes::StructureModes;
use rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D;
use rerun::{Boxes3D, Color, LineStrips3D, Points3D, Radius};
use std::path::Path;

/// Name of the animation timeline.
pub const PHASE_TIMELINE: &str = "phase";

/// A mode-shape figure.
#[derive(Debug, Clone)]
pub struct StructureFigure {
    /// Id (file stem).
    pub id: String,
    /// Markdown for the text panel (mode table, scales).
    pub description_md: String,
    /// The structure and its modes.
    pub structure: StructureModes,
    /// Display scale per mode (displacement multiplier).
    pub scales: Vec<f64>,
    /// Frames per cycle of the animation.
    pub frames_per_cycle: usize,
    /// 2-D projections for the PNG and CSV.
    pub projections: Figure,
}

fn station_color(kind: &str) -> Color {
    match kind {
        "target" => Color::from_rgb(40, 150, 60),
        "actuator" => Color::from_rgb(200, 40, 40),
        "sensor" => Color::from_rgb(30, 90, 200),
        _ => Color::from_rgb(90, 90, 90),
    }
}

fn blueprint(sf: &StructureFigure) -> BlueprintSpec {
    let s = &sf.structure;
    // Look at the structure from a diagonal, z up.
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &s.nodes {
        for d in 0..3 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    let c: [f32; 3] = std::array::from_fn(|d| (0.5 * (lo[d] + hi[d])) as f32);
    let r = s.extent() as f32;
    let eye = EyeControls3D::new()
        .with_position([c[0] + 0.9 * r, c[1] - 0.9 * r, c[2] + 0.25 * r])
        .with_look_target(c)
        .with_eye_up([0.0f32, 0.0, 1.0]);
    let views: Vec<Node> = s
        .modes
        .iter()
        .enumerate()
        .map(|(k, m)| {
            Node::View(
                ViewSpec::new(
                    ViewKind::Spatial3D,
                    format!("{} — {:.4} Hz", m.label, m.freq_hz),
                    format!("/modes/m{}", k + 1),
                )
                .with_property("EyeControls3D", &eye),
            )
        })
        .collect();
    let cols = if views.len() <= 2 { views.len() as u32 } else { 4 };
    let grid = Node::grid(views, cols.max(1));
    let text = Node::View(ViewSpec::new(ViewKind::TextDocument, "Mode table", "/description"));
    BlueprintSpec {
        root: Node::horizontal(vec![grid, text], vec![4.0, 1.0]),
        time_panel: TimePanel {
            expanded: true,
            timeline: Some(PHASE_TIMELINE.into()),
            play_looping: true,
        },
    }
}

/// The recording.
pub fn structure_rrd(sf: &StructureFigure) -> Result<Vec<u8>, RrdError> {
    let id = sf.id.as_str();
    let s = &sf.structure;
    let r = Recording::open(id, &blueprint(sf), &sf.description_md)?;
    let rec = &r.rec;
    let strips = |pos: &dyn Fn(usize) -> [f32; 3]| -> Vec<Vec<[f32; 3]>> {
        s.lines.iter().map(|l| l.iter().map(|&n| pos(n)).collect()).collect()
    };
    let node = |n: usize| -> [f32; 3] { std::array::from_fn(|d| s.nodes[n][d] as f32) };
    for (k, _) in s.modes.iter().enumerate() {
        let base = format!("modes/m{}", k + 1);
        rec.log_static(
            format!("{base}/undeformed"),
            &LineStrips3D::new(strips(&node))
                .with_colors([Color::from_rgb(170, 170, 170)])
                .with_radii([Radius::new_ui_points(1.0)]),
        )
        .map_err(sdk(id))?;
        if !s.boxes.is_empty() {
            rec.log_static(
                format!("{base}/base"),
                &Boxes3D::from_centers_and_half_sizes(
                    s.boxes
                        .iter()
                        .map(|b| [b.center[0] as f32, b.center[1] as f32, b.center[2] as f32]),
                    s.boxes
                        .iter()
                        .map(|b| [b.half_size[0] as f32, b.half_size[1] as f32, b.half_size[2] as f32]),
                )
                .with_labels(s.boxes.iter().map(|b| b.label.clone()))
                .with_colors([Color::from_rgb(120, 120, 140)]),
            )
            .map_err(sdk(id))?;
        }
    }
    let n = sf.frames_per_cycle.max(4);
    for f in 0..n {
        rec.set_time_sequence(PHASE_TIMELINE, f as i64);
        let amp = (2.0 * std::f64::consts::PI * f as f64 / n as f64).sin();
        for (k, m) in s.modes.iter().enumerate() {
            let base = format!("modes/m{}", k + 1);
            let a = amp * sf.scales[k];
            let pos = |i: usize| -> [f32; 3] { std::array::from_fn(|d| (s.nodes[i][d] + a * m.shape[i][d]) as f32) };
            rec.log(
                format!("{base}/shape"),
                &LineStrips3D::new(strips(&pos))
                    .with_colors([Color::from_rgb(31, 119, 180)])
                    .with_radii([Radius::new_ui_points(2.5)]),
            )
            .map_err(sdk(id))?;
            // Stations are labelled; targets (many) carry labels shown on hover only.
            for (sub, is_target) in [("targets", true), ("stations", false)] {
                let pts: Vec<_> = s.points.iter().filter(|p| (p.kind == "target") == is_target).collect();
                if pts.is_empty() {
                    continue;
                }
                rec.log(
                    format!("{base}/{sub}"),
                    &Points3D::new(pts.iter().map(|p| pos(p.node)))
                        .with_labels(pts.iter().map(|p| p.label.clone()))
                        .with_colors(pts.iter().map(|p| station_color(&p.kind)))
                        .with_radii([Radius::new_ui_points(if is_target { 3.0 } else { 5.0 })])
                        .with_show_labels(!is_target),
                )
                .map_err(sdk(id))?;
            }
        }
    }
    rec.reset_time();
    r.finish()
}

/// `<id>.rrd`, `<id>.png` (projections), `<id>.csv` (projection data), `<id>.json`.
pub fn structure_outputs(dir: &Path, sf: &StructureFigure, json: &serde_json::Value) -> Result<Outputs, VizError> {
    sf.projections.validate().map_err(VizError::Figure)?;
    if sf.scales.len() != sf.structure.modes.len() {
        return Err(VizError::Figure(format!(
            "{}: one display scale per mode is required",
            sf.id
        )));
    }
    let mut out = Outputs::new();
    out.add(dir.join(format!("{}.rrd", sf.id)), structure_rrd(sf)?);
    out.add(
        dir.join(format!("{}.png", sf.id)),
        crate::png::figure_png(&sf.projections, PNG_WIDTH, PNG_PANEL_HEIGHT / 2)?,
    );
    out.add(
        dir.join(format!("{}.csv", sf.id)),
        crate::csv::figure_csv(&sf.projections).into_bytes(),
    );
    out.add(dir.join(format!("{}.json", sf.id)), json_bytes(&sf.id, json)?);
    Ok(out)
}
