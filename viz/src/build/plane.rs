//! Planes: pole–zero maps, det-plane contours, parameter planes. Coordinates are the
//! data's (Re s, Im s, …); a complex plane has equal scales on both axes.

use super::frame::{AxisPlan, FrameOpts, LegendEntry, Sample, frame, glyph_strips};
use super::geom::styled;
use super::slug_of;
use crate::axis::extent;
use crate::place::Placed;
use crate::scene::{Animation2D, DataItem, Plot2D};
use crate::style::{color, dash_lengths, width};
use crate::text::{LABEL_H, label_box};
use acoss_analyses::plot::{Glyph, PlanePanel, PointSet};

/// Half-size of a glyph in frame units.
const GLYPH: f32 = 5.5;

fn window(p: &PlanePanel) -> ((f64, f64), (f64, f64)) {
    if let Some(w) = p.window_hint {
        return w;
    }
    let mut xs: Vec<f64> = Vec::new();
    let mut ys: Vec<f64> = Vec::new();
    let mut add = |x: f64, y: f64| {
        if x.is_finite() && y.is_finite() {
            xs.push(x);
            ys.push(y);
        }
    };
    for c in &p.curves {
        for &(x, y) in &c.points {
            add(x, y);
        }
    }
    let sets = p.sets.iter().chain(
        p.animation
            .iter()
            .flat_map(|a| a.frames.iter().flat_map(|f| f.sets.iter())),
    );
    for s in sets {
        for q in &s.points {
            add(q.x, q.y);
        }
    }
    for m in &p.marks {
        add(m.x, m.y);
    }
    let pad = |r: Option<(f64, f64)>| {
        let (a, b) = r.unwrap_or((-1.0, 1.0));
        let d = (b - a).max(1e-12 * a.abs().max(b.abs()).max(1e-300));
        (a - 0.06 * d, b + 0.06 * d)
    };
    (pad(extent(&xs)), pad(extent(&ys)))
}

fn legend(p: &PlanePanel) -> Vec<LegendEntry> {
    let mut v: Vec<LegendEntry> = p
        .curves
        .iter()
        .map(|c| LegendEntry {
            name: c.name.clone(),
            color: color(c.tone),
            sample: Sample::Line(dash_lengths(c.dash), width(c.tone)),
        })
        .collect();
    let last = p.animation.as_ref().and_then(|a| a.frames.last());
    for s in p.sets.iter().chain(last.iter().flat_map(|f| f.sets.iter())) {
        v.push(LegendEntry {
            name: s.name.clone(),
            color: color(s.tone),
            sample: Sample::Glyph(s.glyph),
        });
    }
    v
}

/// The items of a point set: glyph strips and hoverable centre points.
fn set_items(s: &PointSet, view: &Plot2D, leaf: &str) -> Vec<DataItem> {
    let c = color(s.tone);
    let inside = |q: [f32; 2]| q[0] >= 0.0 && q[0] <= view.plot.x1 && q[1] >= 0.0 && q[1] <= view.plot.y1;
    let mut strips = Vec::new();
    let mut pts = Vec::new();
    let mut hover = Vec::new();
    for q in &s.points {
        let p = [q.x, q.y];
        if !(p[0].is_finite() && p[1].is_finite()) {
            continue;
        }
        let f = view.map.apply(p);
        if !inside(f) {
            continue;
        }
        for g in glyph_strips(s.glyph, f, GLYPH) {
            strips.push(g.iter().map(|z| view.map.invert(*z)).collect::<Vec<_>>());
        }
        pts.push(p);
        hover.push(q.hover.clone());
    }
    let mut items = Vec::new();
    if !strips.is_empty() {
        items.push(DataItem::Lines {
            leaf: format!("{leaf}/glyphs"),
            strips,
            color: c,
            width: 1.4,
            order: 15.0,
        });
    }
    if !pts.is_empty() {
        items.push(DataItem::Points {
            leaf: leaf.to_string(),
            points: pts,
            colors: vec![c],
            radius: if s.glyph == Glyph::Dot { 2.6 } else { 1.6 },
            hover,
            order: 16.0,
        });
    }
    items
}

/// The view of a plane in its cell.
pub fn view(p: &PlanePanel, cell: (f32, f32), prefix: &str) -> Plot2D {
    let ((x0, x1), (y0, y1)) = window(p);
    let x = AxisPlan {
        quantity: p.x.clone(),
        log: false,
        range: (x0, x1),
        step: None,
    };
    let y = AxisPlan {
        quantity: p.y.clone(),
        log: false,
        range: (y0, y1),
        step: None,
    };
    let slug = format!("{prefix}{}", slug_of(&p.name));
    let mut f = frame(
        &slug,
        &p.title,
        cell,
        x,
        y,
        &legend(p),
        FrameOpts {
            equal: p.equal_aspect,
            ..FrameOpts::default()
        },
    );
    for (k, c) in p.curves.iter().enumerate() {
        let pts: Vec<[f32; 2]> = c.points.iter().map(|&(a, b)| f.view.map.apply([a, b])).collect();
        let pieces = styled(&pts, &f.view.plot, dash_lengths(c.dash));
        let strips: Vec<Vec<[f64; 2]>> = pieces
            .iter()
            .map(|s| s.iter().map(|q| f.view.map.invert(*q)).collect())
            .collect();
        let order = 10.0 + 0.01 * k as f32;
        f.view.data.push(DataItem::Lines {
            leaf: format!("curves/{}", slug_of(&c.csv)),
            strips,
            color: color(c.tone),
            width: width(c.tone),
            order,
        });
        if !c.hover.is_empty() {
            let (pts, hover): (Vec<[f64; 2]>, Vec<String>) = c
                .points
                .iter()
                .zip(&c.hover)
                .filter(|((a, b), _)| {
                    let q = f.view.map.apply([*a, *b]);
                    a.is_finite()
                        && b.is_finite()
                        && q[0] >= 0.0
                        && q[0] <= f.view.plot.x1
                        && q[1] >= 0.0
                        && q[1] <= f.view.plot.y1
                })
                .map(|((a, b), h)| ([*a, *b], h.clone()))
                .unzip();
            if !pts.is_empty() {
                f.view.data.push(DataItem::Points {
                    leaf: format!("values/{}", slug_of(&c.csv)),
                    points: pts,
                    colors: vec![color(c.tone)],
                    radius: 0.9,
                    hover,
                    order: order + 0.5,
                });
            }
        }
    }
    for s in &p.sets {
        let items = set_items(s, &f.view, &format!("sets/{}", slug_of(&s.csv)));
        f.view.data.extend(items);
    }
    let (xa, ya) = (f.x.clone(), f.y.clone());
    super::lines::marks(&mut f.view, &mut f.placer, &p.marks, &xa, &ya);
    if let Some(a) = &p.animation {
        // The caption sits at the top right inside the plot, clear of every other label.
        let frames = a
            .frames
            .iter()
            .map(|fr| {
                let items = fr
                    .sets
                    .iter()
                    .flat_map(|s| set_items(s, &f.view, &format!("animated/{}", slug_of(&s.csv))))
                    .collect();
                let w = label_box(&fr.label).0;
                let cap = Placed {
                    at: (f.view.plot.x1 - w / 2.0 - 8.0, 6.0),
                    text: fr.label.clone(),
                    leader: None,
                };
                (fr.index, cap, items)
            })
            .collect();
        // Reserve the caption's place so marks placed later avoid it.
        let widest = a.frames.iter().map(|fr| label_box(&fr.label).0).fold(0.0, f32::max);
        f.placer.reserve(crate::place::Rect::new(
            f.view.plot.x1 - widest - 8.0,
            6.0,
            f.view.plot.x1 - 8.0,
            6.0 + LABEL_H,
        ));
        f.view.animation = Some(Animation2D {
            timeline: a.timeline.clone(),
            frames,
        });
    }
    f.view
}
