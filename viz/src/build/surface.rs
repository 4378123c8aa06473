//! Fields over a grid: a 3-D surface (shape) and a heat map whose cells read the value.

use super::frame::{AxisPlan, FrameOpts, RightExtra, frame};
use super::{hover_value, slug_of};
use crate::axis::extent;
use crate::scene::{DataItem, Eye, FrameItem, Item3D, Plot2D, Space3D};
use crate::style::{color, viridis};
use crate::text::short;
use acoss_analyses::plot::{Scale, SurfacePlot};

/// Colour bands of the 3-D surface (they read as contour lines on the mesh).
const BANDS: usize = 12;
/// Height of the 3-D surface in its unit box.
const HEIGHT: f32 = 0.5;

fn banded(t: f64) -> [u8; 3] {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 1.0 };
    let b = ((t * BANDS as f64).floor() / BANDS as f64 + 0.5 / BANDS as f64).min(1.0);
    viridis(b)
}

fn xc(s: &SurfacePlot, x: f64) -> f64 {
    if s.x_scale == Scale::Log10 { x.log10() } else { x }
}

/// The colour range of the heat map: from the minimum to the median of the values, so
/// that the valley of a likelihood surface spans the colour map (higher values saturate).
pub fn heat_range(values: &[Vec<f64>]) -> (f64, f64) {
    let mut v: Vec<f64> = values.iter().flatten().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (0.0, 1.0);
    }
    v.sort_by(f64::total_cmp);
    let lo = v[0];
    let hi = v[v.len() / 2];
    if hi > lo {
        (lo, hi)
    } else {
        (lo, lo + lo.abs().max(1.0) * 1e-9 + 1e-300)
    }
}

/// The 3-D view of the surface (height and colour from the displayed field).
pub fn surface_3d(s: &SurfacePlot, prefix: &str) -> Space3D {
    let shown = s.shown.as_ref().map_or(&s.values, |(_, v)| v);
    let (zlo, zhi) = extent(shown.iter().flatten()).unwrap_or((0.0, 1.0));
    let zspan = if zhi > zlo { zhi - zlo } else { 1.0 };
    let (x0, x1) = (xc(s, s.xs[0]), xc(s, *s.xs.last().unwrap_or(&s.xs[0])));
    let (y0, y1) = (s.ys[0], *s.ys.last().unwrap_or(&s.ys[0]));
    let u = |x: f64| ((xc(s, x) - x0) / (x1 - x0).max(1e-300)) as f32;
    let v = |y: f64| ((y - y0) / (y1 - y0).max(1e-300)) as f32;
    let h = |z: f64| {
        if z.is_finite() {
            (HEIGHT as f64 * (z - zlo) / zspan) as f32
        } else {
            HEIGHT
        }
    };
    let (nx, ny) = (s.xs.len(), s.ys.len());
    let mut pos = Vec::with_capacity(nx * ny);
    let mut cols = Vec::with_capacity(nx * ny);
    for (i, row) in shown.iter().enumerate() {
        for (j, &z) in row.iter().enumerate() {
            pos.push([u(s.xs[i]), v(s.ys[j]), h(z)]);
            let c = banded((z - zlo) / zspan);
            cols.push([c[0], c[1], c[2], 255]);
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
    // One label per axis with its span (the heat map beside it has the full scales).
    let mut tick_pos = Vec::new();
    let mut tick_lbl = Vec::new();
    let xv = |f: f64| {
        let v = x0 + f * (x1 - x0);
        if s.x_scale == Scale::Log10 { 10f64.powf(v) } else { v }
    };
    let unit = |q: &acoss_analyses::plot::Quantity| {
        if q.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", q.unit)
        }
    };
    tick_pos.push([0.5, -0.16, 0.0]);
    tick_lbl.push(format!(
        "{}: {} → {}{}",
        s.x.label,
        short(xv(0.0), 5),
        short(xv(1.0), 5),
        unit(&s.x)
    ));
    tick_pos.push([1.25, 0.5, 0.0]);
    tick_lbl.push(format!(
        "{}: {} → {}{}",
        s.y.label,
        short(y0, 4),
        short(y1, 4),
        unit(&s.y)
    ));
    tick_pos.push([0.0, 1.0, HEIGHT + 0.08]);
    tick_lbl.push(match &s.shown {
        Some((q, _)) => format!("height: {}", q.title()),
        None => format!("height: {}", s.value.title()),
    });
    let mut statics = vec![
        Item3D::Mesh {
            leaf: "mesh".into(),
            positions: pos,
            colors: cols,
            triangles: tri,
        },
        Item3D::Lines {
            leaf: "frame".into(),
            strips: frame,
            color: [60, 60, 60, 255],
            width: 1.0,
        },
        Item3D::Points {
            leaf: "ticks".into(),
            points: tick_pos,
            colors: vec![[250, 250, 250, 255]],
            radius: 0.0,
            labels: tick_lbl,
            show_labels: true,
        },
    ];
    if !s.points.is_empty() {
        let nearest = |g: &[f64], x: f64| {
            g.iter()
                .enumerate()
                .min_by(|a, b| (a.1 - x).abs().total_cmp(&(b.1 - x).abs()))
                .map_or(0, |p| p.0)
        };
        statics.push(Item3D::Points {
            leaf: "points".into(),
            points: s
                .points
                .iter()
                .map(|p| {
                    [
                        u(p.x),
                        v(p.y),
                        h(shown[nearest(&s.xs, p.x)][nearest(&s.ys, p.y)]) + 0.02,
                    ]
                })
                .collect(),
            colors: s.points.iter().map(|p| color(p.tone)).collect(),
            radius: 6.0,
            labels: s.points.iter().map(|p| p.label.clone()).collect(),
            show_labels: true,
        });
    }
    Space3D {
        slug: format!("{prefix}{}_3d", slug_of(&s.name)),
        title: format!("{} (3-D)", s.title),
        eye: Eye {
            position: [1.85, -1.25, 1.35],
            target: [0.5, 0.5, 0.12],
            up: [0.0, 0.0, 1.0],
        },
        statics,
        animation: None,
        png_frame: 0,
    }
}

/// The heat map: the raw values on the grid, readable on hover, with a colour bar.
pub fn heat_map(s: &SurfacePlot, cell: (f32, f32), prefix: &str) -> Plot2D {
    let (nx, ny) = (s.xs.len(), s.ys.len());
    let cx: Vec<f64> = s.xs.iter().map(|&x| xc(s, x)).collect();
    let half = |g: &[f64]| {
        if g.len() > 1 {
            0.5 * (g[g.len() - 1] - g[0]) / (g.len() - 1) as f64
        } else {
            0.5
        }
    };
    let (dx, dy) = (half(&cx), half(&s.ys));
    let xr = (cx[0] - dx, cx[nx - 1] + dx);
    let yr = (s.ys[0] - dy, s.ys[ny - 1] + dy);
    let x = AxisPlan {
        quantity: s.x.clone(),
        log: s.x_scale == Scale::Log10,
        range: xr,
        step: None,
    };
    let y = AxisPlan {
        quantity: s.y.clone(),
        log: false,
        range: yr,
        step: None,
    };
    let title = format!("{} (colour: {})", s.title, s.value.title());
    let mut f = frame(
        &format!("{prefix}{}_map", slug_of(&s.name)),
        &title,
        cell,
        x,
        y,
        &[],
        FrameOpts {
            extra: RightExtra::ColorBar,
            ..FrameOpts::default()
        },
    );
    let range = heat_range(&s.values);
    let mut values = vec![f32::NAN; nx * ny];
    for i in 0..nx {
        for j in 0..ny {
            values[(ny - 1 - j) * nx + i] = s.values[i][j] as f32;
        }
    }
    f.view.data.push(DataItem::Field {
        leaf: "field".into(),
        nx,
        ny,
        values,
        x: xr,
        y: yr,
        range,
        order: -70.0,
    });
    if let Some(rect) = f.colorbar {
        f.view.frame.push(FrameItem::ColorBar {
            leaf: "colorbar".into(),
            rect,
            range,
        });
        // Colour-bar ticks to the right of it.
        let step = crate::axis::nice_step((range.1 - range.0) / 5.0);
        let mut labels = Vec::new();
        for v in crate::axis::linear_ticks(range, step) {
            let t = ((v - range.0) / (range.1 - range.0)) as f32;
            let yy = rect.y1 - t * (rect.y1 - rect.y0);
            let text = crate::text::tick_linear(v, step);
            let w = crate::text::label_box(&text).0;
            if let Some(p) = f
                .placer
                .exact((rect.x1 + 4.0 + w / 2.0, yy - 10.0), &text, &f.view.bounds.clone())
            {
                labels.push(p);
            }
        }
        f.view.frame.push(FrameItem::Labels {
            leaf: "colorbar_ticks".into(),
            labels,
            ink: crate::style::INK,
            order: 40.0,
        });
    }
    let (xa, ya) = (f.x.clone(), f.y.clone());
    let marks: Vec<acoss_analyses::plot::Mark> = s
        .points
        .iter()
        .map(|p| acoss_analyses::plot::Mark {
            x: p.x,
            y: p.y,
            label: p.label.clone(),
            hover: if p.hover.is_empty() {
                format!("{}: {}, {}", p.label, hover_value(&s.x, p.x), hover_value(&s.y, p.y))
            } else {
                p.hover.clone()
            },
        })
        .collect();
    super::lines::marks(&mut f.view, &mut f.placer, &marks, &xa, &ya);
    f.view
}
