//! Label placement without overlaps, in frame units (y down).
//!
//! A label is anchored at the top centre of its box (the way the Rerun viewer draws the
//! label of a point). Every label of a view goes through one [`Placer`]: it is put at the
//! first candidate position whose box stays inside the allowed region and overlaps no box
//! placed before; a label that had to move away from its point gets a leader line; a label
//! that fits nowhere is dropped (its text stays in the point's hover text). Both renderers
//! draw the placements the placer returns, so the PNG and the recording agree.

use crate::text::label_box;

/// An axis-aligned rectangle `[x0, x1] × [y0, y1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Left.
    pub x0: f32,
    /// Top.
    pub y0: f32,
    /// Right.
    pub x1: f32,
    /// Bottom.
    pub y1: f32,
}

impl Rect {
    /// From corners.
    pub fn new(x0: f32, y0: f32, x1: f32, y1: f32) -> Self {
        Rect { x0, y0, x1, y1 }
    }

    fn overlaps(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }

    fn inside(&self, o: &Rect) -> bool {
        self.x0 >= o.x0 && self.x1 <= o.x1 && self.y0 >= o.y0 && self.y1 <= o.y1
    }

    /// The box of a label anchored at its top centre `p`.
    pub fn label_at(p: (f32, f32), text: &str) -> Rect {
        let (w, h) = label_box(text);
        Rect::new(p.0 - w / 2.0, p.1, p.0 + w / 2.0, p.1 + h)
    }
}

/// A placed label.
#[derive(Debug, Clone, PartialEq)]
pub struct Placed {
    /// Top-centre anchor in frame units.
    pub at: (f32, f32),
    /// The text.
    pub text: String,
    /// A leader line from the point to the label, when it was moved away.
    pub leader: Option<[(f32, f32); 2]>,
}

/// Places labels in a region, avoiding each other and reserved areas.
#[derive(Debug, Clone)]
pub struct Placer {
    taken: Vec<Rect>,
}

/// Gap between a point and its label.
const GAP: f32 = 5.0;

impl Placer {
    /// An empty placer.
    pub fn new() -> Self {
        Placer { taken: Vec::new() }
    }

    /// Marks an area as occupied (a legend, a title).
    pub fn reserve(&mut self, r: Rect) {
        self.taken.push(r);
    }

    /// Places `text` exactly at `at` if it fits in `region` and collides with nothing.
    pub fn exact(&mut self, at: (f32, f32), text: &str, region: &Rect) -> Option<Placed> {
        let r = Rect::label_at(at, text);
        if r.inside(region) && !self.taken.iter().any(|t| t.overlaps(&r)) {
            self.taken.push(r);
            Some(Placed {
                at,
                text: text.to_string(),
                leader: None,
            })
        } else {
            None
        }
    }

    /// Places the label of a point at `p`: above it, above-left, above-right, below, then
    /// further above with a leader line; `None` if nothing fits in `region`.
    pub fn near(&mut self, p: (f32, f32), text: &str, region: &Rect) -> Option<Placed> {
        let (w, h) = label_box(text);
        let mut candidates: Vec<((f32, f32), bool)> = vec![
            ((p.0, p.1 - GAP - h), false),
            ((p.0 - w / 2.0 - GAP, p.1 - GAP - h), false),
            ((p.0 + w / 2.0 + GAP, p.1 - GAP - h), false),
            ((p.0, p.1 + GAP), false),
        ];
        for k in 1..=8 {
            let dy = GAP + h + k as f32 * (h + 3.0);
            candidates.push(((p.0, p.1 - dy), true));
            candidates.push(((p.0 - w * 0.6, p.1 - dy), true));
            candidates.push(((p.0 + w * 0.6, p.1 - dy), true));
        }
        for (at, leader) in candidates {
            let r = Rect::label_at(at, text);
            if r.inside(region) && !self.taken.iter().any(|t| t.overlaps(&r)) {
                self.taken.push(r);
                return Some(Placed {
                    at,
                    text: text.to_string(),
                    leader: leader.then_some([(p.0, p.1 - 2.0), (at.0, at.1 + h)]),
                });
            }
        }
        None
    }
}

impl Default for Placer {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_never_overlap() {
        let region = Rect::new(0.0, 0.0, 1000.0, 500.0);
        let mut p = Placer::new();
        let mut boxes = Vec::new();
        // 30 peaks crowded into 60 units: most get moved or dropped, none overlap.
        for k in 0..30 {
            if let Some(pl) = p.near((500.0 + 2.0 * k as f32, 300.0), &format!("{k}"), &region) {
                boxes.push(Rect::label_at(pl.at, &pl.text));
            }
        }
        assert!(boxes.len() > 5);
        for (i, a) in boxes.iter().enumerate() {
            for b in &boxes[i + 1..] {
                assert!(!a.overlaps(b), "{a:?} {b:?}");
            }
            assert!(a.inside(&region));
        }
    }

    #[test]
    fn a_free_label_sits_above_its_point() {
        let region = Rect::new(0.0, 0.0, 1000.0, 500.0);
        let mut p = Placer::new();
        let pl = p.near((100.0, 200.0), "9", &region).unwrap();
        assert_eq!(pl.at.0, 100.0);
        assert!(pl.at.1 < 200.0);
        assert!(pl.leader.is_none());
    }
}
