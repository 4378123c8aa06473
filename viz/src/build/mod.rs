//! Plot data → [`Scene`]: the layout of the views at the reference window, the styling
//! of every series, the placement of every label, the text panel and the data table.

mod bars;
pub mod frame;
pub mod geom;
mod lines;
mod plane;
mod structure;
mod surface;

pub use structure::PHASE_TIMELINE;
pub use surface::heat_range;

use crate::scene::{REF_FIGURE_H, REF_TAB_H, REF_TIME_PANEL_H, Row, Scene, TimePanel, View};
use crate::table::figure_tables;
use crate::text::{short, text_width};
use acoss_analyses::plot::{FigureData, Part, Quantity, Timeline};
use serde_json::Value;

/// What a figure is, beside its data.
#[derive(Debug, Clone)]
pub struct Meta<'a> {
    /// Id (file stem).
    pub id: &'a str,
    /// Title.
    pub title: &'a str,
    /// Markdown prose for the text panel: what the figure shows, its source, what differs.
    pub about_md: &'a str,
}

/// An ASCII entity-path segment from any name (`sigma_1_db`, `open_loop_poles`).
pub fn slug_of(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('_') && !out.is_empty() {
            out.push('_');
        }
    }
    let t = out.trim_end_matches('_').to_string();
    if t.is_empty() { "x".into() } else { t }
}

/// `label = value unit` for hover texts, the number in short form.
pub fn hover_value(q: &Quantity, v: f64) -> String {
    if q.unit.is_empty() {
        format!("{} = {}", q.label, short(v, 5))
    } else {
        format!("{} = {} {}", q.label, short(v, 5), q.unit)
    }
}

/// A view request of the layout.
enum Req<'a> {
    Line(&'a acoss_analyses::plot::LinePlot, usize),
    Plane(&'a acoss_analyses::plot::PlanePanel),
    Heat(&'a acoss_analyses::plot::SurfacePlot),
    Surf3D(&'a acoss_analyses::plot::SurfacePlot),
    Bars(&'a acoss_analyses::plot::BarPlot, usize),
    Mode(&'a acoss_analyses::plot::StructurePlot, usize),
}

/// Rows of requests: line and bar panels one per row (side by side when they are the
/// slices of a surface), planes and maps two per row, mode shapes four per row.
fn plan(fig: &FigureData) -> Vec<(Vec<Req<'_>>, f32)> {
    let has_surface = fig.parts.iter().any(|p| matches!(p, Part::Surface(s) if !s.heat_only));
    let multi_part = fig.parts.len() > 1;
    let mut rows: Vec<(Vec<Req>, f32)> = Vec::new();
    let mut pending: Vec<Req> = Vec::new();
    // Planes and maps two per row, three when there are exactly three.
    fn flush<'a>(pending: &mut Vec<Req<'a>>, rows: &mut Vec<(Vec<Req<'a>>, f32)>) {
        let per = if pending.len() == 3 { 3 } else { 2 };
        while !pending.is_empty() {
            let take: Vec<Req> = pending.drain(..pending.len().min(per)).collect();
            rows.push((take, 1.5));
        }
    }
    let mut slices: Vec<Req> = Vec::new();
    for part in &fig.parts {
        match part {
            Part::Lines(l) => {
                flush(&mut pending, &mut rows);
                if has_surface {
                    for k in 0..l.panels.len() {
                        slices.push(Req::Line(l, k));
                    }
                } else if multi_part && l.panels.len() <= 3 {
                    // Beside planes or bars: the panels side by side in one row.
                    rows.push(((0..l.panels.len()).map(|k| Req::Line(l, k)).collect(), 1.0));
                } else {
                    for k in 0..l.panels.len() {
                        rows.push((vec![Req::Line(l, k)], 1.0));
                    }
                }
            }
            Part::Bars(b) => {
                flush(&mut pending, &mut rows);
                for k in 0..b.panels.len() {
                    rows.push((vec![Req::Bars(b, k)], 1.0));
                }
            }
            Part::Plane(p) => pending.push(Req::Plane(p)),
            Part::Surface(s) if s.heat_only => pending.push(Req::Heat(s)),
            Part::Surface(s) => {
                flush(&mut pending, &mut rows);
                rows.push((vec![Req::Surf3D(s), Req::Heat(s)], 1.6));
            }
            Part::Structure(s) => {
                flush(&mut pending, &mut rows);
                let n = s.structure.modes.len();
                let cols = if n <= 2 {
                    n.max(1)
                } else if n <= 6 {
                    3
                } else {
                    4
                };
                let mut k = 0;
                while k < n {
                    rows.push(((k..(k + cols).min(n)).map(|m| Req::Mode(s, m)).collect(), 1.0));
                    k += cols;
                }
            }
        }
    }
    flush(&mut pending, &mut rows);
    if !slices.is_empty() {
        rows.push((slices, 1.0));
    }
    rows
}

/// Text-panel width share: wide enough for the widest Markdown table (the viewer pads every
/// cell by about 9 points a side).
fn text_share(md: &str) -> f32 {
    let mut widest = 0.0f32;
    let mut cols: Vec<f32> = Vec::new();
    for l in md.lines().chain(std::iter::once("")) {
        let t = l.trim();
        if t.starts_with('|') {
            let cells: Vec<&str> = t.trim_matches('|').split('|').collect();
            if cells.iter().all(|c| c.trim().chars().all(|ch| ch == '-' || ch == ':')) {
                continue;
            }
            cols.resize(cols.len().max(cells.len()), 0.0);
            for (k, c) in cells.iter().enumerate() {
                let w = text_width(&c.trim().replace("**", "").replace('`', ""));
                cols[k] = cols[k].max(w);
            }
        } else if !cols.is_empty() {
            widest = widest.max(cols.iter().map(|w| w + 18.0).sum::<f32>() + 40.0);
            cols.clear();
        }
    }
    (widest / 1600.0).clamp(0.25, 0.42)
}

/// Builds the scene of a figure.
pub fn scene(meta: &Meta, fig: &FigureData, record: &Value) -> Result<Scene, String> {
    validate(fig)?;
    let about_md = crate::about::about(meta, record);
    let share = text_share(&about_md);
    let animated = fig.parts.iter().any(|p| match p {
        Part::Plane(pl) => pl.animation.is_some(),
        Part::Structure(_) => true,
        Part::Lines(l) => l.timeline != Timeline::None,
        _ => false,
    });
    let fig_w = 1600.0 * (1.0 - share) - 8.0;
    let fig_h = REF_FIGURE_H - if animated { REF_TIME_PANEL_H } else { 0.0 };
    let plan = plan(fig);
    let total: f32 = plan.iter().map(|r| r.1).sum::<f32>().max(1e-6);
    let mut views: Vec<View> = Vec::new();
    let mut rows = Vec::new();
    let multi = fig.parts.len() > 1;
    for (pi, (reqs, sh)) in plan.into_iter().enumerate() {
        let cell_h = fig_h * sh / total - REF_TAB_H - 4.0;
        let cell_w = fig_w / reqs.len() as f32 - 4.0;
        let cell = (cell_w.max(160.0), cell_h.max(100.0));
        let mut idx = Vec::new();
        for r in reqs {
            let prefix = if multi { format!("r{}_", pi + 1) } else { String::new() };
            let v = match r {
                Req::Line(l, k) => View::Plot(Box::new(lines::panel(l, k, cell, &prefix, lines::align(l, cell)))),
                Req::Plane(p) => View::Plot(Box::new(plane::view(p, cell, &prefix))),
                Req::Heat(s) => View::Plot(Box::new(surface::heat_map(s, cell, &prefix))),
                Req::Surf3D(s) => View::Space(Box::new(surface::surface_3d(s, &prefix))),
                Req::Bars(b, k) => {
                    let single = acoss_analyses::plot::BarPlot {
                        panels: vec![b.panels[k].clone()],
                        ..b.clone()
                    };
                    View::Plot(Box::new(bars::views(&single, &[cell], &prefix).remove(0)))
                }
                Req::Mode(s, k) => View::Space(Box::new(structure::views(s, &prefix).remove(k))),
            };
            idx.push(views.len());
            views.push(v);
        }
        rows.push(Row { views: idx, share: sh });
    }
    // Entity roots must be unique.
    let mut seen = std::collections::BTreeSet::new();
    for v in &mut views {
        let mut s = v.slug().to_string();
        let mut k = 2;
        while !seen.insert(s.clone()) {
            s = format!("{}_{k}", v.slug());
            k += 1;
        }
        match v {
            View::Plot(p) => p.slug = s,
            View::Space(p) => p.slug = s,
        }
    }
    let time = time_panel(fig);
    let (table, _) = figure_tables(fig);
    table.validate()?;
    Ok(Scene {
        id: meta.id.to_string(),
        title: meta.title.to_string(),
        about_md,
        text_share: share,
        views,
        rows,
        table,
        time,
    })
}

fn time_panel(fig: &FigureData) -> TimePanel {
    for p in &fig.parts {
        match p {
            Part::Structure(_) => {
                return TimePanel {
                    timeline: Some(PHASE_TIMELINE.into()),
                    expanded: true,
                    play: true,
                    follow: false,
                };
            }
            Part::Plane(pl) => {
                if let Some(a) = &pl.animation {
                    return TimePanel {
                        timeline: Some(a.timeline.clone()),
                        expanded: true,
                        play: false,
                        follow: true,
                    };
                }
            }
            Part::Lines(l) => match &l.timeline {
                Timeline::Seconds => {
                    return TimePanel {
                        timeline: Some("time".into()),
                        expanded: true,
                        play: false,
                        follow: true,
                    };
                }
                Timeline::Sequence(s) => {
                    return TimePanel {
                        timeline: Some(s.clone()),
                        expanded: true,
                        play: false,
                        follow: true,
                    };
                }
                Timeline::None => {}
            },
            _ => {}
        }
    }
    TimePanel::default()
}

/// Checks shapes (a caller bug otherwise) and that every label is drawable.
pub fn validate(fig: &FigureData) -> Result<(), String> {
    if fig.parts.is_empty() {
        return Err("a figure needs at least one part".into());
    }
    for part in &fig.parts {
        match part {
            Part::Lines(l) => {
                if l.panels.is_empty() {
                    return Err("a line plot needs a panel".into());
                }
                for p in &l.panels {
                    for c in &p.curves {
                        if c.y.len() != l.xs.len() {
                            return Err(format!(
                                "curve `{}` has {} values for {} x samples",
                                c.name,
                                c.y.len(),
                                l.xs.len()
                            ));
                        }
                    }
                }
            }
            Part::Surface(s) => {
                if s.xs.is_empty() || s.ys.is_empty() {
                    return Err(format!("surface `{}` has an empty grid", s.name));
                }
                if s.values.len() != s.xs.len() || s.values.iter().any(|r| r.len() != s.ys.len()) {
                    return Err(format!(
                        "surface `{}`: values must be {}×{}",
                        s.name,
                        s.xs.len(),
                        s.ys.len()
                    ));
                }
                if let Some((_, v)) = &s.shown
                    && (v.len() != s.xs.len() || v.iter().any(|r| r.len() != s.ys.len()))
                {
                    return Err(format!("surface `{}`: shown values have the wrong shape", s.name));
                }
            }
            Part::Bars(b) => {
                for p in &b.panels {
                    for s in &p.series {
                        if s.values.len() != b.categories.len() {
                            return Err(format!("bar series `{}` has the wrong length", s.name));
                        }
                    }
                }
            }
            Part::Structure(s) => {
                if s.scales.len() != s.structure.modes.len() {
                    return Err("one display scale per mode is required".into());
                }
            }
            Part::Plane(_) => {}
        }
    }
    Ok(())
}

/// Every human-readable string of a figure (labels, names, titles), for glyph checks.
pub fn strings(fig: &FigureData) -> Vec<String> {
    let mut v = Vec::new();
    let q = |v: &mut Vec<String>, q: &Quantity| {
        v.push(q.label.clone());
        v.push(q.unit.clone());
    };
    for part in &fig.parts {
        match part {
            Part::Lines(l) => {
                q(&mut v, &l.x);
                for p in &l.panels {
                    v.push(p.title.clone());
                    q(&mut v, &p.y);
                    v.extend(p.curves.iter().map(|c| c.name.clone()));
                    v.extend(p.marks.iter().flat_map(|m| [m.label.clone(), m.hover.clone()]));
                    v.extend(p.x_guides.iter().chain(&p.y_guides).map(|g| g.label.clone()));
                    v.extend(p.x_bands.iter().map(|b| b.label.clone()));
                }
            }
            Part::Plane(p) => {
                v.push(p.title.clone());
                q(&mut v, &p.x);
                q(&mut v, &p.y);
                v.extend(p.curves.iter().map(|c| c.name.clone()));
                for s in p
                    .sets
                    .iter()
                    .chain(p.animation.iter().flat_map(|a| a.frames.iter().flat_map(|f| &f.sets)))
                {
                    v.push(s.name.clone());
                    v.extend(s.points.iter().map(|x| x.hover.clone()));
                }
                if let Some(a) = &p.animation {
                    v.push(a.meaning.clone());
                    v.extend(a.frames.iter().map(|f| f.label.clone()));
                }
                v.extend(p.marks.iter().flat_map(|m| [m.label.clone(), m.hover.clone()]));
            }
            Part::Surface(s) => {
                v.push(s.title.clone());
                q(&mut v, &s.x);
                q(&mut v, &s.y);
                q(&mut v, &s.value);
                if let Some((sq, _)) = &s.shown {
                    q(&mut v, sq);
                }
                v.extend(s.points.iter().flat_map(|p| [p.label.clone(), p.hover.clone()]));
            }
            Part::Bars(b) => {
                q(&mut v, &b.category);
                v.extend(b.categories.iter().cloned());
                for p in &b.panels {
                    v.push(p.title.clone());
                    q(&mut v, &p.value);
                    v.extend(p.series.iter().map(|s| s.name.clone()));
                    v.extend(p.guides.iter().map(|g| g.label.clone()));
                }
            }
            Part::Structure(s) => {
                v.extend(s.structure.modes.iter().map(|m| m.label.clone()));
                v.extend(s.structure.points.iter().map(|p| p.label.clone()));
            }
        }
    }
    v
}
