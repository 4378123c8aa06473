//! The PNG of a [`Scene`]: the same views, in the same layout, with the same items, ticks
//! and label placements as the recording, drawn with plotters and the embedded DejaVu
//! Sans font (no system fonts needed); 3-D views are orthographic projections from the
//! recording's camera.

use crate::place::Rect;
use crate::scene::{DataItem, FrameItem, Item3D, Plot2D, Scene, Space3D, View};
use crate::style::{INK, Rgba, viridis};
use nalgebra::Vector3;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::Once;

/// Pixels per frame unit.
pub const SCALE: f32 = 1.2;
/// Height of the title bar in pixels.
const TITLE_H: u32 = 40;

static FONT: Once = Once::new();

fn ensure_font() {
    FONT.call_once(|| {
        // The font is embedded at build time; failure would be a corrupt asset.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, acoss_assets::FONT_SANS);
    });
}

/// Errors while drawing.
#[derive(Debug, thiserror::Error)]
pub enum PngError {
    /// plotters failed.
    #[error("drawing {0}: {1}")]
    Draw(String, String),
    /// PNG encoding failed.
    #[error("encoding PNG for {0}: {1}")]
    Encode(String, String),
}

fn draw_err<E: std::fmt::Debug>(id: &str) -> impl Fn(E) -> PngError + '_ {
    move |e| PngError::Draw(id.to_string(), format!("{e:?}"))
}

/// Encodes an RGB buffer as PNG bytes.
pub fn encode_png(id: &str, width: u32, height: u32, rgb: Vec<u8>) -> Result<Vec<u8>, PngError> {
    let img = image::RgbImage::from_raw(width, height, rgb)
        .ok_or_else(|| PngError::Encode(id.into(), "buffer size mismatch".into()))?;
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| PngError::Encode(id.into(), e.to_string()))?;
    Ok(out.into_inner())
}

fn rgba(c: Rgba) -> RGBAColor {
    RGBAColor(c[0], c[1], c[2], c[3] as f64 / 255.0)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// A cell `(x, y, width, height)` in pixels.
type Cell = (i32, i32, i32, i32);

/// Cell rectangles in pixels, per view, and the canvas size.
fn cells(scene: &Scene) -> (Vec<Cell>, u32, u32) {
    let mut rects = vec![(0, 0, 0, 0); scene.views.len()];
    let mut y = TITLE_H as i32;
    let mut width = 0i32;
    for r in &scene.rows {
        let mut x = 0i32;
        let mut row_h = 0i32;
        for &k in &r.views {
            let (w, h) = match &scene.views[k] {
                View::Plot(p) => (p.bounds.x1 - p.bounds.x0, p.bounds.y1 - p.bounds.y0),
                View::Space(_) => {
                    // As wide as the row's plot cells would be.
                    let n = r.views.len().max(1) as f32;
                    let fig_w = 1600.0 * (1.0 - scene.text_share) - 8.0;
                    let total: f32 = scene.rows.iter().map(|r| r.share).sum();
                    (fig_w / n - 4.0, 900.0 * r.share / total.max(1e-6))
                }
            };
            let (pw, ph) = ((w * SCALE).round() as i32, (h * SCALE).round() as i32 + 22);
            rects[k] = (x, y, pw, ph);
            x += pw + 4;
            row_h = row_h.max(ph);
        }
        width = width.max(x);
        y += row_h + 4;
    }
    (rects, width.max(400) as u32, y.max(TITLE_H as i32 + 100) as u32)
}

/// Renders the scene.
pub fn scene_png(scene: &Scene) -> Result<Vec<u8>, PngError> {
    ensure_font();
    let id = scene.id.as_str();
    let (rects, width, height) = cells(scene);
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err(id))?;
        let title = TextStyle::from(("sans-serif", 20).into_font())
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Center));
        root.draw(&Text::new(
            scene.title.clone(),
            (width as i32 / 2, TITLE_H as i32 / 2),
            title,
        ))
        .map_err(draw_err(id))?;
        for (v, &(x, y, w, h)) in scene.views.iter().zip(&rects) {
            let area = root.clone().shrink((x as u32, y as u32), (w as u32, h as u32));
            let tab = TextStyle::from(("sans-serif", 14).into_font())
                .color(&RGBColor(90, 90, 90))
                .pos(Pos::new(HPos::Left, VPos::Top));
            let body = area.clone().shrink((0, 22), (w as u32, (h - 22).max(1) as u32));
            match v {
                View::Plot(p) => draw_plot(&body, id, p)?,
                View::Space(s) => {
                    area.draw(&Text::new(s.title.clone(), (4, 2), tab))
                        .map_err(draw_err(id))?;
                    draw_space(&body, id, s, (w, h - 22))?
                }
            }
        }
        root.present().map_err(draw_err(id))?;
    }
    encode_png(id, width, height, buf)
}

enum Prim<'a> {
    Data(&'a DataItem),
    Frame(&'a FrameItem),
}

fn draw_plot(area: &Area, id: &str, p: &Plot2D) -> Result<(), PngError> {
    let b = p.bounds;
    let px = |q: [f32; 2]| -> (i32, i32) {
        (
            ((q[0] - b.x0) * SCALE).round() as i32,
            ((q[1] - b.y0) * SCALE).round() as i32,
        )
    };
    let mut prims: Vec<(f32, Prim)> = Vec::new();
    for d in &p.data {
        prims.push((d.order(), Prim::Data(d)));
    }
    // The last frame of an animation.
    let last = p.animation.as_ref().and_then(|a| a.frames.last());
    if let Some((_, _, items)) = last {
        for d in items {
            prims.push((d.order(), Prim::Data(d)));
        }
    }
    for f in &p.frame {
        let o = match f {
            FrameItem::Lines { order, .. } | FrameItem::Labels { order, .. } | FrameItem::Dots { order, .. } => *order,
            FrameItem::ColorBar { .. } => 30.0,
        };
        prims.push((o, Prim::Frame(f)));
    }
    prims.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (_, prim) in prims {
        match prim {
            Prim::Data(d) => draw_data(area, id, p, d, &px)?,
            Prim::Frame(f) => draw_frame(area, id, f, &px)?,
        }
    }
    if let Some((_, cap, _)) = last {
        draw_labels(area, id, std::slice::from_ref(cap), INK, true, &px)?;
    }
    Ok(())
}

fn stroke(c: Rgba, width: f32) -> ShapeStyle {
    ShapeStyle {
        color: rgba(c),
        filled: false,
        stroke_width: (width * SCALE).round().max(1.0) as u32,
    }
}

fn draw_data(
    area: &Area,
    id: &str,
    p: &Plot2D,
    d: &DataItem,
    px: &impl Fn([f32; 2]) -> (i32, i32),
) -> Result<(), PngError> {
    let m = p.map;
    match d {
        DataItem::Lines {
            strips, color, width, ..
        } => {
            let st = stroke(*color, *width);
            for s in strips {
                let pts: Vec<(i32, i32)> = s.iter().map(|q| px(m.apply(*q))).collect();
                if st.stroke_width > 1 && pts.len() > 2 {
                    // A wide path's mitred joins spike far beyond the data at sharp turns
                    // (noise records): draw the segments without joins.
                    for w in pts.windows(2) {
                        area.draw(&PathElement::new(w.to_vec(), st)).map_err(draw_err(id))?;
                    }
                } else {
                    area.draw(&PathElement::new(pts, st)).map_err(draw_err(id))?;
                }
            }
        }
        DataItem::Points {
            points, colors, radius, ..
        } => {
            // Hover carriers on curves (radius < 1) are invisible in the recording too.
            if *radius < 1.0 {
                return Ok(());
            }
            let r = (radius * SCALE).round().max(1.0) as i32;
            for (k, q) in points.iter().enumerate() {
                let c = colors.get(k).or(colors.first()).copied().unwrap_or(INK);
                area.draw(&Circle::new(px(m.apply(*q)), r, rgba(c).filled()))
                    .map_err(draw_err(id))?;
            }
        }
        DataItem::Fill { x, y, color, .. } => {
            let a = px(m.apply([x.0, y.1]));
            let b = px(m.apply([x.1, y.0]));
            area.draw(&Rectangle::new([a, b], rgba(*color).filled()))
                .map_err(draw_err(id))?;
        }
        DataItem::Field {
            nx,
            ny,
            values,
            x,
            y,
            range,
            ..
        } => {
            let (dx, dy) = ((x.1 - x.0) / *nx as f64, (y.1 - y.0) / *ny as f64);
            for row in 0..*ny {
                for i in 0..*nx {
                    let v = values[row * nx + i] as f64;
                    let t = (v - range.0) / (range.1 - range.0);
                    let c = if v.is_finite() { viridis(t) } else { [255, 255, 255] };
                    let ytop = y.1 - row as f64 * dy;
                    let a = px(m.apply([x.0 + i as f64 * dx, ytop]));
                    let b = px(m.apply([x.0 + (i + 1) as f64 * dx, ytop - dy]));
                    area.draw(&Rectangle::new([a, b], RGBColor(c[0], c[1], c[2]).filled()))
                        .map_err(draw_err(id))?;
                }
            }
        }
    }
    Ok(())
}

fn draw_labels(
    area: &Area,
    id: &str,
    labels: &[crate::place::Placed],
    ink: Rgba,
    boxed: bool,
    px: &impl Fn([f32; 2]) -> (i32, i32),
) -> Result<(), PngError> {
    let size = (crate::text::LABEL_PX * 0.96 * SCALE) as f64;
    let ink = rgba(ink);
    let style = TextStyle::from(("sans-serif", size).into_font())
        .color(&ink)
        .pos(Pos::new(HPos::Center, VPos::Top));
    for l in labels {
        let (x, y) = px([l.at.0, l.at.1]);
        if boxed {
            let r = Rect::label_at(l.at, &l.text);
            let a = px([r.x0, r.y0 + 2.0]);
            let b = px([r.x1, r.y1 - 2.0]);
            area.draw(&Rectangle::new([a, b], RGBAColor(255, 255, 255, 0.85).filled()))
                .map_err(draw_err(id))?;
        }
        area.draw(&Text::new(l.text.clone(), (x, y + (3.0 * SCALE) as i32), style.clone()))
            .map_err(draw_err(id))?;
    }
    Ok(())
}

fn draw_frame(area: &Area, id: &str, f: &FrameItem, px: &impl Fn([f32; 2]) -> (i32, i32)) -> Result<(), PngError> {
    match f {
        FrameItem::Lines {
            strips, color, width, ..
        } => {
            let st = stroke(*color, *width);
            for s in strips {
                let pts: Vec<(i32, i32)> = s.iter().map(|q| px(*q)).collect();
                area.draw(&PathElement::new(pts, st)).map_err(draw_err(id))?;
            }
        }
        FrameItem::Labels { labels, ink, order, .. } => {
            draw_labels(area, id, labels, *ink, *order > 40.5, px)?;
        }
        FrameItem::Dots {
            points, colors, radius, ..
        } => {
            let r = (radius * SCALE).round().max(1.0) as i32;
            for (k, q) in points.iter().enumerate() {
                let c = colors.get(k).or(colors.first()).copied().unwrap_or(INK);
                area.draw(&Circle::new(px(*q), r, rgba(c).filled()))
                    .map_err(draw_err(id))?;
            }
        }
        FrameItem::ColorBar { rect, .. } => {
            const N: usize = 64;
            for k in 0..N {
                let t = 1.0 - (k as f64 + 0.5) / N as f64;
                let c = viridis(t);
                let y0 = rect.y0 + (rect.y1 - rect.y0) * k as f32 / N as f32;
                let y1 = rect.y0 + (rect.y1 - rect.y0) * (k + 1) as f32 / N as f32;
                area.draw(&Rectangle::new(
                    [px([rect.x0, y0]), px([rect.x1, y1])],
                    RGBColor(c[0], c[1], c[2]).filled(),
                ))
                .map_err(draw_err(id))?;
            }
            area.draw(&Rectangle::new(
                [px([rect.x0, rect.y0]), px([rect.x1, rect.y1])],
                stroke(INK, 0.8),
            ))
            .map_err(draw_err(id))?;
        }
    }
    Ok(())
}

/// Orthographic projection basis from a camera: right, up, forward.
fn basis(s: &Space3D) -> (Vector3<f32>, Vector3<f32>, Vector3<f32>) {
    let f = (Vector3::from(s.eye.target) - Vector3::from(s.eye.position))
        .try_normalize(1e-12)
        .unwrap_or_else(|| -Vector3::z());
    let r = f
        .cross(&Vector3::from(s.eye.up))
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::x);
    let u = r.cross(&f);
    (r, u, f)
}

fn draw_space(area: &Area, id: &str, s: &Space3D, (w, h): (i32, i32)) -> Result<(), PngError> {
    let (r, u, f) = basis(s);
    let t = Vector3::from(s.eye.target);
    // Camera coordinates (right, up, depth) of a point.
    let proj = |p: [f32; 3]| {
        let d = Vector3::from(p) - t;
        (d.dot(&r), d.dot(&u), d.dot(&f))
    };
    let mut items: Vec<&Item3D> = s.statics.iter().collect();
    if let Some((_, frames)) = &s.animation
        && let Some((_, it)) = frames.get(s.png_frame.min(frames.len().saturating_sub(1)))
    {
        items.extend(it.iter());
    }
    // Fit the projected extent into the cell.
    let (mut x0, mut x1, mut y0, mut y1) = (f32::INFINITY, f32::NEG_INFINITY, f32::INFINITY, f32::NEG_INFINITY);
    let mut grow = |p: [f32; 3]| {
        let (a, b, _) = proj(p);
        if a.is_finite() && b.is_finite() {
            x0 = x0.min(a);
            x1 = x1.max(a);
            y0 = y0.min(b);
            y1 = y1.max(b);
        }
    };
    for it in &items {
        match it {
            Item3D::Lines { strips, .. } => strips.iter().flatten().for_each(|p| grow(*p)),
            Item3D::Points { points, .. } => points.iter().for_each(|p| grow(*p)),
            Item3D::Boxes {
                centers, half_sizes, ..
            } => {
                for (c, hs) in centers.iter().zip(half_sizes) {
                    grow([c[0] - hs[0], c[1] - hs[1], c[2] - hs[2]]);
                    grow([c[0] + hs[0], c[1] + hs[1], c[2] + hs[2]]);
                }
            }
            Item3D::Mesh { positions, .. } => positions.iter().for_each(|p| grow(*p)),
        }
    }
    if x1.partial_cmp(&x0) != Some(std::cmp::Ordering::Greater)
        || y1.partial_cmp(&y0) != Some(std::cmp::Ordering::Greater)
    {
        return Ok(());
    }
    let margin = 30.0;
    // Labels drawn beside points must stay on the canvas: each label (≈ 0.6 em per glyph
    // of the 12-pt font) ends at its point's x + its width. Shrink the scale only as far
    // as the labelled points need (bisection on k), then centre what is drawn.
    let glyph_px = 7.5 * SCALE;
    let mut anchors: Vec<(f32, f32)> = Vec::new(); // (projected x, label width in px)
    for it in &items {
        if let Item3D::Points {
            points,
            labels,
            show_labels: true,
            ..
        } = it
        {
            for (p, l) in points.iter().zip(labels) {
                anchors.push((proj(*p).0, (l.chars().count() as f32 + 1.0) * glyph_px));
            }
        }
    }
    let span = |k: f32| -> (f32, f32) {
        // Leftmost and rightmost pixel offsets relative to the projected x0, at scale k.
        let right = anchors
            .iter()
            .map(|(a, lw)| (a - x0) * k + lw)
            .fold((x1 - x0) * k, f32::max);
        (0.0, right)
    };
    let room = w as f32 - 2.0 * margin;
    let mut k = (room / (x1 - x0)).min((h as f32 - 2.0 * margin) / (y1 - y0));
    if span(k).1 > room {
        // The structure shrinks by at most half: labels longer than the panel is wide
        // (the CASES station lists in a 4-column grid) are clipped rather than leaving a
        // dot of a structure.
        let (mut lo, mut hi) = (0.5 * k, k);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if span(mid).1 <= room { lo = mid } else { hi = mid }
        }
        k = lo;
    }
    let left = margin + 0.5 * (room - span(k).1).max(0.0);
    let cy = 0.5 * (y0 + y1);
    let to_px = |p: [f32; 3]| -> (i32, i32) {
        let (a, b, _) = proj(p);
        (
            (left + (a - x0) * k).round() as i32,
            (h as f32 / 2.0 - (b - cy) * k).round() as i32,
        )
    };
    for it in &items {
        match it {
            Item3D::Mesh {
                positions,
                colors,
                triangles,
                ..
            } => {
                // Painter's algorithm: far triangles first.
                let mut tri: Vec<&[u32; 3]> = triangles.iter().collect();
                let depth = |t: &[u32; 3]| t.iter().map(|&i| proj(positions[i as usize]).2).sum::<f32>();
                tri.sort_by(|a, b| depth(b).total_cmp(&depth(a)));
                for t in tri {
                    let pts: Vec<(i32, i32)> = t.iter().map(|&i| to_px(positions[i as usize])).collect();
                    let c = colors[t[0] as usize];
                    area.draw(&Polygon::new(pts, rgba(c).filled())).map_err(draw_err(id))?;
                }
            }
            Item3D::Lines {
                strips, color, width, ..
            } => {
                let st = stroke(*color, *width);
                for s in strips {
                    let pts: Vec<(i32, i32)> = s.iter().map(|p| to_px(*p)).collect();
                    area.draw(&PathElement::new(pts, st)).map_err(draw_err(id))?;
                }
            }
            Item3D::Boxes {
                centers,
                half_sizes,
                color,
                ..
            } => {
                for (c, hs) in centers.iter().zip(half_sizes) {
                    let corner = |sx: f32, sy: f32, sz: f32| [c[0] + sx * hs[0], c[1] + sy * hs[1], c[2] + sz * hs[2]];
                    let edges = [
                        ((-1., -1., -1.), (1., -1., -1.)),
                        ((-1., 1., -1.), (1., 1., -1.)),
                        ((-1., -1., 1.), (1., -1., 1.)),
                        ((-1., 1., 1.), (1., 1., 1.)),
                        ((-1., -1., -1.), (-1., 1., -1.)),
                        ((1., -1., -1.), (1., 1., -1.)),
                        ((-1., -1., 1.), (-1., 1., 1.)),
                        ((1., -1., 1.), (1., 1., 1.)),
                        ((-1., -1., -1.), (-1., -1., 1.)),
                        ((1., -1., -1.), (1., -1., 1.)),
                        ((-1., 1., -1.), (-1., 1., 1.)),
                        ((1., 1., -1.), (1., 1., 1.)),
                    ];
                    for (a, b) in edges {
                        let pa = to_px(corner(a.0, a.1, a.2));
                        let pb = to_px(corner(b.0, b.1, b.2));
                        area.draw(&PathElement::new(vec![pa, pb], stroke(*color, 1.0)))
                            .map_err(draw_err(id))?;
                    }
                }
            }
            Item3D::Points {
                points,
                colors,
                radius,
                labels,
                show_labels,
                ..
            } => {
                let style = TextStyle::from(("sans-serif", 12.0 * SCALE as f64).into_font())
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Left, VPos::Center));
                for (kk, p) in points.iter().enumerate() {
                    let q = to_px(*p);
                    let c = colors.get(kk).or(colors.first()).copied().unwrap_or(INK);
                    if *radius > 0.0 {
                        area.draw(&Circle::new(
                            q,
                            (radius * SCALE * 0.7).round().max(1.0) as i32,
                            rgba(c).filled(),
                        ))
                        .map_err(draw_err(id))?;
                    }
                    if *show_labels && let Some(l) = labels.get(kk) {
                        area.draw(&Text::new(l.clone(), (q.0 + 6, q.1), style.clone()))
                            .map_err(draw_err(id))?;
                    }
                }
            }
        }
    }
    Ok(())
}
