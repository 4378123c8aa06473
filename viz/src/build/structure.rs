//! Animated mode shapes: one 3-D view per mode, deformed over a `phase_deg` timeline.

use crate::scene::{Eye, Item3D, Space3D};
use acoss_analyses::plot::StructurePlot;

/// Name of the animation timeline (degrees of the cycle).
pub const PHASE_TIMELINE: &str = "phase_deg";

fn station_color(kind: &str) -> [u8; 4] {
    match kind {
        "target" => [40, 150, 60, 255],
        "actuator" => [200, 40, 40, 255],
        "sensor" => [30, 90, 200, 255],
        _ => [90, 90, 90, 255],
    }
}

/// The camera every mode view shares: a diagonal view of the bounding box, z up.
pub fn eye(sp: &StructurePlot) -> Eye {
    let s = &sp.structure;
    let (lo, hi) = s.bounds();
    let c: [f32; 3] = nalgebra::center(&lo, &hi).cast::<f32>().into();
    let r = s.extent().max(1e-9) as f32;
    Eye {
        position: [c[0] + 0.9 * r, c[1] - 0.9 * r, c[2] + 0.25 * r],
        target: c,
        up: [0.0, 0.0, 1.0],
    }
}

/// One view per mode.
pub fn views(sp: &StructurePlot, prefix: &str) -> Vec<Space3D> {
    let s = &sp.structure;
    let eye = eye(sp);
    let n = sp.frames_per_cycle.max(4);
    let node = |i: usize| -> [f32; 3] { std::array::from_fn(|d| s.nodes[i][d] as f32) };
    let strips = |pos: &dyn Fn(usize) -> [f32; 3]| -> Vec<Vec<[f32; 3]>> {
        s.lines.iter().map(|l| l.iter().map(|&k| pos(k)).collect()).collect()
    };
    s.modes
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let mut statics = vec![Item3D::Lines {
                leaf: "undeformed".into(),
                strips: strips(&node),
                color: [170, 170, 170, 255],
                width: 1.0,
            }];
            // A structure without lines (modal data with no geometry) is drawn as its nodes.
            let points_only = s.lines.is_empty();
            if points_only {
                statics.push(Item3D::Points {
                    leaf: "undeformed_nodes".into(),
                    points: (0..s.nodes.len()).map(node).collect(),
                    colors: vec![[170, 170, 170, 255]],
                    radius: 2.0,
                    labels: Vec::new(),
                    show_labels: false,
                });
            }
            if !s.boxes.is_empty() {
                statics.push(Item3D::Boxes {
                    leaf: "base".into(),
                    centers: s.boxes.iter().map(|b| b.center.map(|v| v as f32)).collect(),
                    half_sizes: s.boxes.iter().map(|b| b.half_size.map(|v| v as f32)).collect(),
                    labels: s.boxes.iter().map(|b| b.label.clone()).collect(),
                    color: [120, 120, 140, 255],
                });
            }
            let frames = (0..n)
                .map(|f| {
                    let deg = (360 * f / n) as i64;
                    let amp = (2.0 * std::f64::consts::PI * f as f64 / n as f64).sin() * sp.scales[k];
                    let pos = |i: usize| -> [f32; 3] {
                        std::array::from_fn(|d| (s.nodes[i][d] + amp * m.shape[i][d]) as f32)
                    };
                    let mut items = vec![Item3D::Lines {
                        leaf: "shape".into(),
                        strips: strips(&pos),
                        color: [31, 119, 180, 255],
                        width: 2.5,
                    }];
                    if points_only {
                        items.push(Item3D::Points {
                            leaf: "nodes".into(),
                            points: (0..s.nodes.len()).map(pos).collect(),
                            colors: vec![[31, 119, 180, 255]],
                            radius: 4.0,
                            labels: Vec::new(),
                            show_labels: false,
                        });
                    }
                    for (sub, is_target) in [("targets", true), ("stations", false)] {
                        let pts: Vec<_> = s.points.iter().filter(|p| (p.kind == "target") == is_target).collect();
                        if pts.is_empty() {
                            continue;
                        }
                        items.push(Item3D::Points {
                            leaf: sub.into(),
                            points: pts.iter().map(|p| pos(p.node)).collect(),
                            colors: pts.iter().map(|p| station_color(&p.kind)).collect(),
                            radius: if is_target { 3.0 } else { 5.0 },
                            labels: pts.iter().map(|p| p.label.clone()).collect(),
                            show_labels: !is_target,
                        });
                    }
                    (deg, items)
                })
                .collect();
            Space3D {
                slug: format!("{prefix}mode_{}", k + 1),
                title: format!("{}: {:.4} Hz", m.label, m.freq_hz),
                eye,
                statics,
                animation: Some((PHASE_TIMELINE.to_string(), frames)),
                // A quarter cycle: the largest deflection.
                png_frame: n / 4,
            }
        })
        .collect()
}
