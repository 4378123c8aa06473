//! Bar charts: one bar per category and series, grouped; values read on hover.

use super::frame::{AxisPlan, FrameOpts, LegendEntry, Sample, frame};
use super::{hover_value, slug_of};
use crate::axis::{extent, nice_range};
use crate::scene::{DataItem, FrameItem, Plot2D};
use crate::style::{INK, color};
use acoss_analyses::plot::{BarPanel, BarPlot, Quantity, Scale};

fn y_axis(p: &BarPanel) -> AxisPlan {
    let log = p.scale == Scale::Log10;
    let vals: Vec<f64> = p
        .series
        .iter()
        .flat_map(|s| s.values.iter())
        .chain(p.guides.iter().map(|g| &g.at))
        .copied()
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .collect();
    let range = match extent(&vals) {
        None => (0.0, 1.0),
        Some((lo, hi)) if log => {
            let a = lo.log10().floor();
            let b = hi.log10().ceil();
            (a, if b > a { b } else { a + 1.0 })
        }
        Some((lo, hi)) => {
            let (a, b, _) = nice_range(lo.min(0.0), hi.max(0.0) * 1.05, 6);
            (a, b)
        }
    };
    AxisPlan {
        quantity: p.value.clone(),
        log,
        range,
        step: None,
    }
}

/// One view per panel.
pub fn views(b: &BarPlot, cells: &[(f32, f32)], prefix: &str) -> Vec<Plot2D> {
    b.panels
        .iter()
        .zip(cells)
        .map(|(p, &cell)| panel_view(b, p, cell, prefix))
        .collect()
}

fn panel_view(b: &BarPlot, p: &BarPanel, cell: (f32, f32), prefix: &str) -> Plot2D {
    let n = b.categories.len().max(1);
    let x = AxisPlan {
        quantity: Quantity::new(
            b.category.label.clone(),
            b.category.unit.clone(),
            b.category.csv.clone(),
        ),
        log: false,
        range: (-0.6, n as f64 - 0.4),
        step: Some(f64::INFINITY),
    };
    let y = y_axis(p);
    let legend: Vec<LegendEntry> = p
        .series
        .iter()
        .map(|s| LegendEntry {
            name: s.name.clone(),
            color: color(s.tone),
            sample: Sample::Line(None, 6.0),
        })
        .collect();
    let mut f = frame(
        &format!("{prefix}{}", slug_of(&p.name)),
        &p.title,
        cell,
        x,
        y,
        &legend,
        FrameOpts::default(),
    );
    let (xa, ya) = (f.x.clone(), f.y.clone());
    let ns = p.series.len().max(1);
    let slot = 0.8 / ns as f64;
    let unit_px = f.view.map.bx as f32;
    let bar_w = (slot as f32 * unit_px * 0.85).clamp(1.5, 40.0);
    let base = ya.range.0;
    for (k, s) in p.series.iter().enumerate() {
        let mut strips = Vec::new();
        let mut tops = Vec::new();
        let mut hover = Vec::new();
        for (i, &v) in s.values.iter().enumerate() {
            let c = ya.coord(v);
            if !c.is_finite() {
                continue;
            }
            let xc = i as f64 + (k as f64 - (ns as f64 - 1.0) / 2.0) * slot;
            let top = c.clamp(ya.range.0, ya.range.1);
            // Round line caps would overshoot by half the width: stop short of both ends.
            let inset = (bar_w as f64 / 2.0) / (-f.view.map.by);
            if top - base > 2.0 * inset {
                strips.push(vec![[xc, base + inset], [xc, top - inset]]);
            }
            tops.push([xc, top]);
            hover.push(format!(
                "{} {}: {}",
                b.category.label,
                b.categories.get(i).map_or("", |s| s.as_str()),
                hover_value(&Quantity::new(s.name.clone(), p.value.unit.clone(), String::new()), v)
            ));
        }
        f.view.data.push(DataItem::Lines {
            leaf: format!("bars/{}", slug_of(&s.csv)),
            strips,
            color: color(s.tone),
            width: bar_w,
            order: 10.0 + k as f32 * 0.01,
        });
        if !tops.is_empty() {
            f.view.data.push(DataItem::Points {
                leaf: format!("values/{}", slug_of(&s.csv)),
                points: tops,
                colors: vec![color(s.tone)],
                radius: (bar_w / 2.0).max(1.5),
                hover,
                order: 11.0 + k as f32 * 0.01,
            });
        }
    }
    // Category labels under the axis (crowded ones dropped by the placer).
    let mut labels = Vec::new();
    for (i, c) in b.categories.iter().enumerate() {
        let fx = f.view.map.apply([i as f64, 0.0])[0];
        if let Some(pl) = f.placer.exact((fx, f.view.plot.y1 + 4.0), c, &f.view.bounds.clone()) {
            labels.push(pl);
        }
    }
    f.view.frame.push(FrameItem::Labels {
        leaf: "categories".into(),
        labels,
        ink: INK,
        order: 40.0,
    });
    super::lines::guides(&mut f.view, &mut f.placer, &[], &p.guides, &xa, &ya);
    f.view
}
