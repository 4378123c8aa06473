//! Polyline geometry in frame units: clipping to the plot area and dash patterns.

use crate::place::Rect;

/// Clips the segment `a`–`b` to `r` (Liang–Barsky); `None` if it misses.
fn clip_segment(a: [f32; 2], b: [f32; 2], r: &Rect) -> Option<([f32; 2], [f32; 2])> {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let mut t0 = 0.0f32;
    let mut t1 = 1.0f32;
    for (p, q) in [
        (-dx, a[0] - r.x0),
        (dx, r.x1 - a[0]),
        (-dy, a[1] - r.y0),
        (dy, r.y1 - a[1]),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                if t > t1 {
                    return None;
                }
                t0 = t0.max(t);
            } else {
                if t < t0 {
                    return None;
                }
                t1 = t1.min(t);
            }
        }
    }
    Some(([a[0] + t0 * dx, a[1] + t0 * dy], [a[0] + t1 * dx, a[1] + t1 * dy]))
}

/// Splits a polyline (NaN or non-finite vertices break it) into pieces inside `r`.
pub fn clip_polyline(points: &[[f32; 2]], r: &Rect) -> Vec<Vec<[f32; 2]>> {
    let mut out: Vec<Vec<[f32; 2]>> = Vec::new();
    let mut cur: Vec<[f32; 2]> = Vec::new();
    let finite = |p: &[f32; 2]| p[0].is_finite() && p[1].is_finite();
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        if !(finite(&a) && finite(&b)) {
            if cur.len() > 1 {
                out.push(std::mem::take(&mut cur));
            }
            cur.clear();
            continue;
        }
        match clip_segment(a, b, r) {
            None => {
                if cur.len() > 1 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
            Some((p, q)) => {
                let continues = cur
                    .last()
                    .is_some_and(|l| (l[0] - p[0]).abs() < 1e-3 && (l[1] - p[1]).abs() < 1e-3);
                if !continues {
                    if cur.len() > 1 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur = vec![p];
                }
                cur.push(q);
                // Left the rectangle: end this piece.
                if q != b {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// Splits a polyline into dash pieces of the given on/off lengths.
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

/// Clips to `r`, then applies the pattern (`None`: solid).
pub fn styled(points: &[[f32; 2]], r: &Rect, dash: Option<(f32, f32)>) -> Vec<Vec<[f32; 2]>> {
    let pieces = clip_polyline(points, r);
    match dash {
        None => pieces,
        Some((on, off)) => pieces.iter().flat_map(|p| dash_polyline(p, on, off)).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dashes_cover_the_line_with_gaps() {
        let d = dash_polyline(&[[0.0, 0.0], [100.0, 0.0]], 10.0, 5.0);
        assert_eq!(d.len(), 7);
        let on: f32 = d.iter().map(|s| s.last().unwrap()[0] - s[0][0]).sum();
        assert!((on - 70.0).abs() < 1e-3, "{on}");
    }

    #[test]
    fn clipping_breaks_at_the_border_instead_of_clamping() {
        let r = Rect::new(0.0, 0.0, 100.0, 100.0);
        // Down out of the box and back up: two pieces, each ending on the border.
        let pts = [[10.0, 50.0], [20.0, 150.0], [30.0, 50.0]];
        let p = clip_polyline(&pts, &r);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!((p[0].last().unwrap()[1] - 100.0).abs() < 1e-4);
        assert!((p[1][0][1] - 100.0).abs() < 1e-4);
        // NaN breaks.
        let p = clip_polyline(&[[1.0, 1.0], [2.0, 2.0], [f32::NAN, 0.0], [3.0, 3.0], [4.0, 4.0]], &r);
        assert_eq!(p.len(), 2);
    }
}
