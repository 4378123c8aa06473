//! Line panels: curves over a shared x (Bode-like plots, slices, time histories).

use super::frame::{AxisPlan, FrameOpts, LegendEntry, Sample, frame};
use super::geom::styled;
use super::{hover_value, slug_of};
use crate::axis::{db_range, extent, nice_range};
use crate::place::{Placed, Rect};
use crate::scene::{DataItem, FrameItem, Plot2D, SeriesCurve, SeriesView};
use crate::style::{INK, band_fill, color, dash_lengths, width};
use crate::text::{LABEL_H, short};
use acoss_analyses::plot::{Curve, LinePanel, LinePlot, Scale, Timeline};

/// Hover points kept per curve at most (local extrema are always kept).
const HOVER_PER_CURVE: usize = 500;

/// The x range of a line plot in data coordinates.
pub fn x_axis(l: &LinePlot) -> AxisPlan {
    let log = l.x_scale == Scale::Log10;
    let finite: Vec<f64> =
        l.xs.iter()
            .copied()
            .filter(|v| v.is_finite() && (!log || *v > 0.0))
            .collect();
    let (lo, hi) = l
        .x_range_hint
        .or_else(|| extent(&finite))
        .unwrap_or((if log { 1.0 } else { 0.0 }, if log { 10.0 } else { 1.0 }));
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else if log {
        (lo / 10.0, lo * 10.0)
    } else {
        (lo - 1.0, hi + 1.0)
    };
    AxisPlan {
        quantity: l.x.clone(),
        log,
        range: if log { (lo.log10(), hi.log10()) } else { (lo, hi) },
        step: None,
    }
}

/// The y range of a panel in data coordinates.
pub fn y_axis(p: &LinePanel) -> AxisPlan {
    let log = p.y_scale == Scale::Log10;
    let vals: Vec<f64> = p
        .curves
        .iter()
        .flat_map(|c| c.y.iter())
        .chain(p.marks.iter().map(|m| &m.y))
        .chain(p.y_guides.iter().map(|g| &g.at))
        .copied()
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .collect();
    let is_db = p.y.unit.starts_with("dB");
    let (range, step) = match (p.y_range_hint, extent(&vals)) {
        (Some(r), _) if log => ((r.0.log10(), r.1.log10()), None),
        (Some(r), _) => (r, p.y_step_hint),
        (None, None) => ((0.0, 1.0), None),
        (None, Some((lo, hi))) if log => {
            let a = lo.log10().floor();
            let b = hi.log10().ceil();
            ((a, if b > a { b } else { a + 1.0 }), None)
        }
        (None, Some((lo, hi))) if is_db => (db_range(lo, hi), Some(20.0)),
        (None, Some((lo, hi))) => {
            let pad = 0.04 * (hi - lo);
            let (a, b, _) = nice_range(lo - pad, hi + pad, 6);
            ((a, b), p.y_step_hint)
        }
    };
    AxisPlan {
        quantity: p.y.clone(),
        log,
        range,
        step: step.or(p.y_step_hint),
    }
}

fn legend(p: &LinePanel) -> Vec<LegendEntry> {
    p.curves
        .iter()
        .map(|c| LegendEntry {
            name: c.name.clone(),
            color: color(c.tone),
            sample: Sample::Line(dash_lengths(c.dash), width(c.tone)),
        })
        .collect()
}

/// Indices of the samples that carry hover text: every `stride`-th and every local extremum.
fn hover_indices(y: &[f64]) -> Vec<usize> {
    let n = y.len();
    let stride = n.div_ceil(HOVER_PER_CURVE).max(1);
    (0..n)
        .filter(|&i| {
            if !y[i].is_finite() {
                return false;
            }
            if i % stride == 0 || i + 1 == n {
                return true;
            }
            let prev = if i > 0 { y[i - 1] } else { f64::NAN };
            let next = if i + 1 < n { y[i + 1] } else { f64::NAN };
            (y[i] > prev && y[i] >= next) || (y[i] < prev && y[i] <= next)
        })
        .collect()
}

/// The items of one curve: clipped, patterned strips and hover points.
fn curve_items(
    k: usize,
    c: &Curve,
    xs: &[f64],
    x: &AxisPlan,
    y: &AxisPlan,
    v: &Plot2D,
) -> (DataItem, Option<DataItem>) {
    let frame_pts: Vec<[f32; 2]> = xs
        .iter()
        .zip(&c.y)
        .map(|(&a, &b)| v.map.apply([x.coord(a), y.coord(b)]))
        .collect();
    let pieces = styled(&frame_pts, &v.plot, dash_lengths(c.dash));
    let strips: Vec<Vec<[f64; 2]>> = pieces
        .iter()
        .map(|s| s.iter().map(|q| v.map.invert(*q)).collect())
        .collect();
    let order = 10.0 + 0.01 * k as f32;
    let lines = DataItem::Lines {
        leaf: format!("curves/{}", slug_of(&c.csv)),
        strips,
        color: color(c.tone),
        width: width(c.tone),
        order,
    };
    let inside = |q: [f32; 2]| q[0] >= -0.5 && q[0] <= v.plot.x1 + 0.5 && q[1] >= -0.5 && q[1] <= v.plot.y1 + 0.5;
    let mut points = Vec::new();
    let mut hover = Vec::new();
    // Hover carriers would fill the gaps of a patterned line: only solid curves get them
    // (every value is in the Data tab).
    let carriers = if c.dash == acoss_analyses::plot::Dash::Solid {
        hover_indices(&c.y)
    } else {
        vec![]
    };
    for i in carriers {
        let (a, b) = (xs[i], c.y[i]);
        let p = [x.coord(a), y.coord(b)];
        if !(p[0].is_finite() && p[1].is_finite() && inside(v.map.apply(p))) {
            continue;
        }
        points.push(p);
        hover.push(format!(
            "{}: {}, {}",
            c.name,
            hover_value(&x.quantity, a),
            hover_value(&y.quantity, b)
        ));
    }
    let hp = (!points.is_empty()).then(|| DataItem::Points {
        leaf: format!("values/{}", slug_of(&c.csv)),
        points,
        colors: vec![color(c.tone)],
        radius: 0.9,
        hover,
        order: order + 0.5,
    });
    (lines, hp)
}

/// Margins shared by the panels of a plot stacked in cells of `cell`, so that their x axes
/// line up: the widest tick labels and the widest legend.
pub fn align(l: &LinePlot, cell: (f32, f32)) -> FrameOpts {
    let h = super::frame::plot_height(cell);
    FrameOpts {
        min_left: l
            .panels
            .iter()
            .map(|p| super::frame::left_margin(&y_axis(p), h))
            .fold(0.0, f32::max),
        min_legend_w: l
            .panels
            .iter()
            .flat_map(|p| p.curves.iter())
            .map(|c| crate::text::text_width(&c.name))
            .fold(0.0, f32::max),
        ..FrameOpts::default()
    }
}

/// The view of panel `k` of `l` in its cell, with margins `opts` (see [`align`]).
pub fn panel(l: &LinePlot, k: usize, cell: (f32, f32), prefix: &str, opts: FrameOpts) -> Plot2D {
    panel_view(l, &l.panels[k], cell, &x_axis(l), prefix, opts)
}

fn panel_view(l: &LinePlot, p: &LinePanel, cell: (f32, f32), xa: &AxisPlan, prefix: &str, opts: FrameOpts) -> Plot2D {
    let slug = format!("{prefix}{}", slug_of(&p.name));
    let ya = y_axis(p);
    let mut f = frame(&slug, &p.title, cell, xa.clone(), ya, &legend(p), opts);
    let (x, y) = (f.x.clone(), f.y.clone());
    let region = f.view.plot;
    guides(&mut f.view, &mut f.placer, &p.x_guides, &p.y_guides, &x, &y);
    // Bands are drawn under everything; their labels are placed after the guides'.
    let widest = p
        .x_bands
        .iter()
        .enumerate()
        .max_by(|a, b| (x.coord(a.1.to) - x.coord(a.1.from)).total_cmp(&(x.coord(b.1.to) - x.coord(b.1.from))))
        .map(|(k, _)| k);
    for (k, b) in p.x_bands.iter().enumerate() {
        let (a, c) = (x.coord(b.from), x.coord(b.to));
        let (a, c) = (a.max(x.range.0), c.min(x.range.1));
        if a.partial_cmp(&c) != Some(std::cmp::Ordering::Less) {
            continue;
        }
        f.view.data.push(DataItem::Fill {
            leaf: format!("bands/b{k}"),
            x: (a, c),
            y: y.range,
            color: band_fill(),
            order: -60.0,
        });
        let fx = 0.5 * (f.view.map.apply([a, y.range.1])[0] + f.view.map.apply([c, y.range.1])[0]);
        // One label for the widest band (they all say the same).
        if Some(k) == widest
            && let Some(pl) = f.placer.near((fx, LABEL_H + 12.0), &b.label, &region)
        {
            f.view.frame.push(label_item(format!("bands/b{k}_label"), pl));
        }
    }
    for (k, c) in p.curves.iter().enumerate() {
        let (lines, hp) = curve_items(k, c, &l.xs, &x, &y, &f.view);
        f.view.data.push(lines);
        if let Some(h) = hp {
            f.view.data.push(h);
        }
    }
    marks(&mut f.view, &mut f.placer, &p.marks, &x, &y);
    if l.timeline != Timeline::None {
        f.view.series = Some(series_view(l, p, &x, &y));
    }
    f.view
}

/// Marks as hoverable points with labels placed clear of each other.
pub(super) fn marks(
    view: &mut Plot2D,
    placer: &mut crate::place::Placer,
    marks: &[acoss_analyses::plot::Mark],
    x: &AxisPlan,
    y: &AxisPlan,
) {
    let region: Rect = view.plot;
    let mut pts = Vec::new();
    let mut hover = Vec::new();
    let mut labels = Vec::new();
    let mut leaders = Vec::new();
    // Higher peaks first: they get the free space above them.
    let mut order: Vec<usize> = (0..marks.len()).collect();
    order.sort_by(|&a, &b| marks[b].y.total_cmp(&marks[a].y));
    for &k in &order {
        let m = &marks[k];
        let p = [x.coord(m.x), y.coord(m.y)];
        if !(p[0].is_finite() && p[1].is_finite()) {
            continue;
        }
        let q = view.map.apply(p);
        if !(q[0] >= 0.0 && q[0] <= region.x1 && q[1] >= 0.0 && q[1] <= region.y1) {
            continue;
        }
        pts.push(p);
        hover.push(if m.hover.is_empty() {
            m.label.clone()
        } else {
            m.hover.clone()
        });
        if !m.label.is_empty()
            && let Some(pl) = placer.near((q[0], q[1]), &m.label, &region)
        {
            if let Some(l) = pl.leader {
                leaders.push(vec![[l[0].0, l[0].1], [l[1].0, l[1].1]]);
            }
            labels.push(pl);
        }
    }
    if pts.is_empty() {
        return;
    }
    view.data.push(DataItem::Points {
        leaf: "marks/points".into(),
        points: pts,
        colors: vec![INK],
        radius: 2.2,
        hover,
        order: 20.0,
    });
    if !leaders.is_empty() {
        view.frame.push(FrameItem::Lines {
            leaf: "marks/leaders".into(),
            strips: leaders,
            color: [120, 120, 120, 255],
            width: 0.7,
            order: 35.0,
        });
    }
    view.frame.push(FrameItem::Labels {
        leaf: "marks/labels".into(),
        labels,
        ink: INK,
        order: 42.0,
    });
}

fn label_item(leaf: String, pl: Placed) -> FrameItem {
    FrameItem::Labels {
        leaf,
        labels: vec![pl],
        ink: INK,
        order: 41.0,
    }
}

/// The time-series form of a panel: every curve on the timeline, guides as short series.
fn series_view(l: &LinePlot, p: &LinePanel, x: &AxisPlan, y: &AxisPlan) -> SeriesView {
    let (timeline, seconds) = match &l.timeline {
        Timeline::Seconds => ("time".to_string(), true),
        Timeline::Sequence(name) => (name.clone(), false),
        Timeline::None => ("time".to_string(), true),
    };
    let mut curves: Vec<SeriesCurve> = p
        .curves
        .iter()
        .map(|c| {
            let (t, v): (Vec<f64>, Vec<f64>) =
                l.xs.iter()
                    .zip(&c.y)
                    .filter(|(a, b)| a.is_finite() && b.is_finite())
                    .map(|(a, b)| (*a, *b))
                    .unzip();
            SeriesCurve {
                leaf: slug_of(&c.csv),
                name: c.name.clone(),
                color: color(c.tone),
                width: width(c.tone),
                t,
                y: v,
            }
        })
        .collect();
    let (t0, t1) = (x.range.0, x.range.1);
    for (k, g) in p.x_guides.iter().enumerate() {
        curves.push(SeriesCurve {
            leaf: format!("guide_x{k}"),
            name: g.label.clone(),
            color: [60, 60, 60, 255],
            width: 1.0,
            t: vec![g.at, g.at],
            y: vec![y.range.0, y.range.1],
        });
    }
    for (k, g) in p.y_guides.iter().enumerate() {
        curves.push(SeriesCurve {
            leaf: format!("guide_y{k}"),
            name: format!("{} ({})", g.label, short(g.at, 4)),
            color: [60, 60, 60, 255],
            width: 1.0,
            t: vec![t0, t1],
            y: vec![g.at, g.at],
        });
    }
    SeriesView {
        timeline,
        seconds,
        curves,
        y_range: y.range,
        t_range: x.range,
    }
}

/// Reference lines at x values (vertical) and y values (horizontal), dashed, each labelled
/// where the placer finds room.
pub(super) fn guides(
    view: &mut Plot2D,
    placer: &mut crate::place::Placer,
    x_guides: &[acoss_analyses::plot::Guide],
    y_guides: &[acoss_analyses::plot::Guide],
    x: &AxisPlan,
    y: &AxisPlan,
) {
    let region = view.plot;
    let map = view.map;
    let mut guide_strips = Vec::new();
    let mut guide_labels = Vec::new();
    for g in x_guides {
        let c = x.coord(g.at);
        if !(c >= x.range.0 && c <= x.range.1) {
            continue;
        }
        let top = map.apply([c, y.range.1]);
        let bottom = map.apply([c, y.range.0]);
        for s in super::geom::dash_polyline(&[top, bottom], 6.0, 4.0) {
            guide_strips.push(s.iter().map(|q| map.invert(*q)).collect::<Vec<_>>());
        }
        if let Some(pl) = placer.near((top[0], LABEL_H + 12.0), &g.label, &region) {
            guide_labels.push(pl);
        }
    }
    for g in y_guides {
        let c = y.coord(g.at);
        if !(c >= y.range.0 && c <= y.range.1) {
            continue;
        }
        let a = map.apply([x.range.0, c]);
        let b = map.apply([x.range.1, c]);
        for s in super::geom::dash_polyline(&[a, b], 6.0, 4.0) {
            guide_strips.push(s.iter().map(|q| map.invert(*q)).collect::<Vec<_>>());
        }
        let lw = crate::text::label_box(&g.label).0;
        if let Some(pl) = placer.near((b[0] - lw / 2.0 - 6.0, a[1]), &g.label, &region) {
            guide_labels.push(pl);
        }
    }
    if !guide_strips.is_empty() {
        view.data.push(DataItem::Lines {
            leaf: "guides/lines".into(),
            strips: guide_strips,
            color: [60, 60, 60, 255],
            width: 1.2,
            order: 5.0,
        });
    }
    if !guide_labels.is_empty() {
        view.frame.push(FrameItem::Labels {
            leaf: "guides/labels".into(),
            labels: guide_labels,
            ink: INK,
            order: 41.0,
        });
    }
}
