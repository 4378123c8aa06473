//! The frame of a 2-D view: margins, the data → frame map, grid, ticks, axis titles and
//! the legend, all laid out for the view's cell at the reference window.

use crate::axis::{decades, linear_ticks, step_for};
use crate::place::{Placed, Placer, Rect};
use crate::scene::{Affine, DataItem, FrameItem, Plot2D};
use crate::style::{GRID_MAJOR, GRID_MINOR, INK, Rgba};
use crate::text::{LABEL_H, label_box, text_width, tick_decade, tick_linear};
use acoss_analyses::plot::{Glyph, Quantity};

/// Top margin: panel title row and y-axis title row.
const TOP: f32 = 56.0;
/// Bottom margin: tick labels and the x-axis title.
const BOTTOM: f32 = 50.0;

/// One axis of a view.
#[derive(Debug, Clone)]
pub struct AxisPlan {
    /// Quantity.
    pub quantity: Quantity,
    /// Log axis: data coordinates are log₁₀ of the values.
    pub log: bool,
    /// Range in data coordinates (log₁₀ values on a log axis).
    pub range: (f64, f64),
    /// Tick step wish (linear axes).
    pub step: Option<f64>,
}

impl AxisPlan {
    /// The data coordinate of a value.
    pub fn coord(&self, v: f64) -> f64 {
        if self.log {
            if v > 0.0 { v.log10() } else { f64::NAN }
        } else {
            v
        }
    }

    /// The axis title, saying when the coordinate is log₁₀.
    pub fn title(&self) -> String {
        if self.log {
            format!("{} (log scale; coordinates are log₁₀)", self.quantity.title())
        } else {
            self.quantity.title()
        }
    }

    /// Major ticks `(coordinate, label)` and minor grid coordinates for an axis `len`
    /// frame units long whose labels need `along` units each (their width on x, their
    /// height on y).
    fn ticks(&self, len: f32, along: impl Fn(&str) -> f32) -> (Vec<(f64, String)>, Vec<f64>) {
        let (a, b) = self.range;
        if self.log {
            let (major, minor) = decades(10f64.powf(a), 10f64.powf(b));
            let labels: Vec<(f64, String)> = major.iter().map(|&e| (e as f64, tick_decade(e))).collect();
            // Thin decades if the labels would touch.
            let per = len as f64 / (b - a).max(1e-9);
            let widest = labels.iter().map(|(_, l)| along(l)).fold(0.0, f32::max) as f64 + 12.0;
            let every = ((widest / per).ceil() as usize).max(1);
            let shown = labels
                .into_iter()
                .enumerate()
                .filter(|(k, _)| k % every == 0)
                .map(|(_, t)| t)
                .collect();
            let minor = if every == 1 {
                minor.iter().map(|v| v.log10()).collect()
            } else {
                vec![]
            };
            (shown, minor)
        } else {
            let probe = [tick_linear(a, (b - a) / 6.0), tick_linear(b, (b - a) / 6.0)];
            let w = probe.iter().map(|l| along(l)).fold(0.0, f32::max);
            let step = step_for((a, b), len, w, self.step);
            let ticks = linear_ticks((a, b), step)
                .into_iter()
                .map(|v| (v, tick_linear(v, step)))
                .collect();
            (ticks, vec![])
        }
    }
}

/// A legend entry.
#[derive(Debug, Clone)]
pub struct LegendEntry {
    /// Text.
    pub name: String,
    /// Colour.
    pub color: Rgba,
    /// Line pattern (`None`: solid) or a glyph.
    pub sample: Sample,
}

/// What a legend entry shows.
#[derive(Debug, Clone, Copy)]
pub enum Sample {
    /// A line of the given pattern.
    Line(Option<(f32, f32)>, f32),
    /// A point glyph.
    Glyph(Glyph),
}

/// What else occupies the right margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RightExtra {
    /// Nothing.
    None,
    /// A colour bar with tick labels.
    ColorBar,
}

/// Options of a frame beyond its axes.
#[derive(Debug, Clone, Copy)]
pub struct FrameOpts {
    /// One unit on both axes (complex planes).
    pub equal: bool,
    /// What else sits right of the plot.
    pub extra: RightExtra,
    /// Left margin at least this wide (to align stacked panels).
    pub min_left: f32,
    /// Legend at least this wide (to align stacked panels).
    pub min_legend_w: f32,
}

impl Default for FrameOpts {
    fn default() -> Self {
        FrameOpts {
            equal: false,
            extra: RightExtra::None,
            min_left: 0.0,
            min_legend_w: 0.0,
        }
    }
}

/// The left margin the y tick labels of `y` need in a frame `h` high.
pub fn left_margin(y: &AxisPlan, h: f32) -> f32 {
    let (yt, _) = y.ticks(h, |_| LABEL_H);
    yt.iter().map(|(_, l)| label_box(l).0).fold(30.0, f32::max) + 12.0
}

/// Height left for the plot of a cell (top and bottom margins, no legend rows).
pub fn plot_height(cell: (f32, f32)) -> f32 {
    (cell.1 - TOP - BOTTOM).max(60.0)
}

/// A laid-out, decorated, empty view and the placer holding its labels.
pub struct Framed {
    /// The view (items to be added).
    pub view: Plot2D,
    /// The placer (tick labels, titles and legend already placed).
    pub placer: Placer,
    /// x axis as finally laid out.
    pub x: AxisPlan,
    /// y axis as finally laid out.
    pub y: AxisPlan,
    /// Where a colour bar goes, if asked for.
    pub colorbar: Option<Rect>,
}

/// Lays out a view in a `cell` (frame units): margins from the tick labels and legend,
/// equal scales on both axes if `equal`, grid, frame, ticks, titles and legend.
pub fn frame(
    slug: &str,
    title: &str,
    cell: (f32, f32),
    mut x: AxisPlan,
    mut y: AxisPlan,
    legend: &[LegendEntry],
    opts: FrameOpts,
) -> Framed {
    let FrameOpts { equal, extra, .. } = opts;
    let legend_w = legend
        .iter()
        .map(|e| text_width(&e.name))
        .fold(opts.min_legend_w, f32::max);
    // Narrow cells (planes side by side) put the legend under the plot, wide ones beside it.
    let below = !legend.is_empty() && cell.0 / cell.1 < 1.7;
    let mut right = if legend.is_empty() || below {
        16.0
    } else {
        legend_w + 70.0
    };
    if extra == RightExtra::ColorBar {
        right += 90.0;
    }
    // y tick labels decide the left margin; a first guess of the plot height is enough.
    let h_guess = (cell.1 - TOP - BOTTOM).max(60.0);
    let (yt, _) = y.ticks(h_guess, |_| LABEL_H);
    let left = (yt.iter().map(|(_, l)| label_box(l).0).fold(30.0, f32::max) + 12.0).max(opts.min_left);
    let mut w = (cell.0 - left - right).max(120.0);
    // Rows of the legend under the plot: entries side by side as far as the width allows.
    let legend_rows = if below {
        let mut rows = 1;
        let mut x = 0.0;
        for e in legend {
            let ew = 44.0 + label_box(&e.name).0 + 12.0;
            if x > 0.0 && x + ew > w + right {
                rows += 1;
                x = 0.0;
            }
            x += ew;
        }
        rows
    } else {
        0
    };
    let bottom = BOTTOM + legend_rows as f32 * (LABEL_H + 3.0);
    let mut h = (cell.1 - TOP - bottom).max(60.0);
    if equal {
        // Grow the data window (not the frame) so one unit is as long on both axes.
        let (dx, dy) = (x.range.1 - x.range.0, y.range.1 - y.range.0);
        let want = (w / h) as f64;
        if dx / dy < want {
            let c = 0.5 * (x.range.0 + x.range.1);
            let half = 0.5 * dy * want;
            x.range = (c - half, c + half);
        } else {
            let c = 0.5 * (y.range.0 + y.range.1);
            let half = 0.5 * dx / want;
            y.range = (c - half, c + half);
        }
    }
    w = w.max(1.0);
    h = h.max(1.0);
    let mut map = Affine::onto(x.range, y.range, w, h);
    if equal {
        // One scale for both axes, exactly (the window was grown to the frame's aspect).
        map.by = -map.bx;
        map.ay = -map.by * y.range.1;
    }
    let plot = Rect::new(0.0, 0.0, w, h);
    let bounds = Rect::new(-left, -TOP, w + right, h + bottom);
    let mut placer = Placer::new();
    let mut data = Vec::new();
    let mut frame_items = Vec::new();

    // Grid (data coordinates) and tick labels (frame coordinates).
    let (xt, xminor) = x.ticks(w, |l| label_box(l).0);
    let (yt, yminor) = y.ticks(h, |_| LABEL_H);
    let (ya, yb) = y.range;
    let (xa, xb) = x.range;
    let vertical = |v: f64| vec![[v, ya], [v, yb]];
    let horizontal = |v: f64| vec![[xa, v], [xb, v]];
    let minor: Vec<Vec<[f64; 2]>> = xminor
        .iter()
        .map(|&v| vertical(v))
        .chain(yminor.iter().map(|&v| horizontal(v)))
        .collect();
    if !minor.is_empty() {
        data.push(DataItem::Lines {
            leaf: "grid/minor".into(),
            strips: minor,
            color: GRID_MINOR,
            width: 0.6,
            order: -50.0,
        });
    }
    let major: Vec<Vec<[f64; 2]>> = xt
        .iter()
        .map(|(v, _)| vertical(*v))
        .chain(yt.iter().map(|(v, _)| horizontal(*v)))
        .collect();
    data.push(DataItem::Lines {
        leaf: "grid/major".into(),
        strips: major,
        color: GRID_MAJOR,
        width: 0.8,
        order: -45.0,
    });
    frame_items.push(FrameItem::Lines {
        leaf: "frame".into(),
        strips: vec![vec![[0.0, 0.0], [w, 0.0], [w, h], [0.0, h], [0.0, 0.0]]],
        color: INK,
        width: 1.0,
        order: -30.0,
    });
    let region = bounds;
    let mut ticks: Vec<Placed> = Vec::new();
    for (v, l) in &xt {
        let fx = map.apply([*v, ya])[0];
        if let Some(p) = placer.exact((fx, h + 4.0), l, &region) {
            ticks.push(p);
        }
    }
    for (v, l) in &yt {
        let fy = map.apply([xa, *v])[1];
        let lw = label_box(l).0;
        if let Some(p) = placer.exact((-6.0 - lw / 2.0, fy - LABEL_H / 2.0), l, &region) {
            ticks.push(p);
        }
    }
    frame_items.push(FrameItem::Labels {
        leaf: "ticks".into(),
        labels: ticks,
        ink: INK,
        order: 40.0,
    });

    // Titles: the panel's centred on top, the y axis's above its tick labels, the x axis's
    // centred below.
    let mut titles = Vec::new();
    let yt_text = y.title();
    let yw = label_box(&yt_text).0;
    if let Some(p) = placer.exact((-left + 2.0 + yw / 2.0, -LABEL_H - 13.0), &yt_text, &region) {
        titles.push(p);
    }
    let tw = label_box(title).0;
    let title_x = (w / 2.0).max(-left + tw / 2.0 + 2.0);
    if let Some(p) = placer
        .exact((title_x, -TOP + 1.0), title, &region)
        .or_else(|| placer.exact((w + right - tw / 2.0 - 2.0, -TOP + 1.0), title, &region))
    {
        titles.push(p);
    }
    let xt_text = x.title();
    if let Some(p) = placer.exact((w / 2.0, h + 26.0), &xt_text, &region) {
        titles.push(p);
    }
    frame_items.push(FrameItem::Labels {
        leaf: "titles".into(),
        labels: titles,
        ink: INK,
        order: 40.0,
    });

    // Legend to the right of the plot: a sample then the name, one row per entry.
    if !legend.is_empty() {
        let x0 = w + 14.0;
        let mut cursor = (-left + 4.0, h + BOTTOM);
        let mut lines = Vec::new();
        let mut line_colors = Vec::new();
        let mut labels = Vec::new();
        let mut dots = Vec::new();
        let mut dot_colors = Vec::new();
        for (k, e) in legend.iter().enumerate() {
            let lw = label_box(&e.name).0;
            let (x0, top) = if below {
                let ew = 44.0 + lw + 12.0;
                if cursor.0 > -left + 4.0 && cursor.0 + ew > w + right {
                    cursor = (-left + 4.0, cursor.1 + LABEL_H + 3.0);
                }
                let at = cursor;
                cursor.0 += ew;
                at
            } else {
                (x0, k as f32 * (LABEL_H + 3.0))
            };
            let yc = top + LABEL_H / 2.0;
            match e.sample {
                Sample::Line(dash, _width) => {
                    let s = vec![[x0, yc], [x0 + 34.0, yc]];
                    let pieces = match dash {
                        None => vec![s],
                        Some((on, off)) => super::geom::dash_polyline(&s, on.min(8.0), off.min(5.0)),
                    };
                    for p in pieces {
                        lines.push(p);
                        line_colors.push(e.color);
                    }
                }
                Sample::Glyph(g) => {
                    let c = [x0 + 17.0, yc];
                    for s in glyph_strips(g, c, 5.0) {
                        lines.push(s);
                        line_colors.push(e.color);
                    }
                    dots.push(c);
                    dot_colors.push(e.color);
                }
            }
            let at = (x0 + 40.0 + lw / 2.0, top);
            placer.reserve(Rect::label_at(at, &e.name));
            labels.push(Placed {
                at,
                text: e.name.clone(),
                leader: None,
            });
        }
        // One item per colour keeps the recording small and each entry hoverable.
        let mut by_color: Vec<(Rgba, Vec<Vec<[f32; 2]>>)> = Vec::new();
        for (s, c) in lines.into_iter().zip(line_colors) {
            match by_color.iter_mut().find(|(k, _)| *k == c) {
                Some((_, v)) => v.push(s),
                None => by_color.push((c, vec![s])),
            }
        }
        for (k, (c, strips)) in by_color.into_iter().enumerate() {
            frame_items.push(FrameItem::Lines {
                leaf: format!("legend/sample_{k}"),
                strips,
                color: c,
                width: 1.8,
                order: 31.0,
            });
        }
        if !dots.is_empty() {
            frame_items.push(FrameItem::Dots {
                leaf: "legend/glyphs".into(),
                points: dots,
                colors: dot_colors,
                radius: 1.5,
                order: 32.0,
            });
        }
        frame_items.push(FrameItem::Labels {
            leaf: "legend/labels".into(),
            labels,
            ink: INK,
            order: 40.0,
        });
    }
    let colorbar = (extra == RightExtra::ColorBar).then(|| {
        let x0 = w + right - 78.0;
        Rect::new(x0, 10.0, x0 + 16.0, h - 10.0)
    });
    Framed {
        view: Plot2D {
            slug: slug.to_string(),
            title: title.to_string(),
            bounds,
            plot,
            map,
            data,
            frame: frame_items,
            series: None,
            animation: None,
        },
        placer,
        x,
        y,
        colorbar,
    }
}

/// Glyph geometry in frame units around `c` with half-size `h`.
pub fn glyph_strips(g: Glyph, c: [f32; 2], h: f32) -> Vec<Vec<[f32; 2]>> {
    match g {
        Glyph::Cross => vec![
            vec![[c[0] - h, c[1] - h], [c[0] + h, c[1] + h]],
            vec![[c[0] - h, c[1] + h], [c[0] + h, c[1] - h]],
        ],
        Glyph::Ring => vec![
            (0..=20)
                .map(|k| {
                    let t = k as f32 / 20.0 * std::f32::consts::TAU;
                    [c[0] + h * t.cos(), c[1] + h * t.sin()]
                })
                .collect(),
        ],
        Glyph::Dot => vec![],
    }
}
