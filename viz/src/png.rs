//! PNG rendering of a [`Figure`] with plotters and the embedded DejaVu Sans font (no
//! system fonts needed), encoded in memory so the caller can write it atomically.

use crate::figure::{Axis, Dash, Figure, Panel, Scale, Series};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::Once;

static FONT: Once = Once::new();

pub(crate) fn ensure_font() {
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

pub(crate) fn draw_err<E: std::fmt::Debug>(id: &str) -> impl Fn(E) -> PngError + '_ {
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

/// Renders the figure as a PNG, `width` pixels wide; each panel gets `panel_height` pixels.
pub fn figure_png(fig: &Figure, width: u32, panel_height: u32) -> Result<Vec<u8>, PngError> {
    ensure_font();
    let title_h = 40u32;
    let height = title_h + panel_height * fig.panels.len().max(1) as u32;
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err(&fig.id))?;
        let (top, rest) = root.split_vertically(title_h);
        top.titled(&fig.title, ("sans-serif", 20)).map_err(draw_err(&fig.id))?;
        let areas = rest.split_evenly((fig.panels.len().max(1), 1));
        for (area, panel) in areas.iter().zip(&fig.panels) {
            draw_panel(area, fig, panel)?;
        }
        root.present().map_err(draw_err(&fig.id))?;
    }
    encode_png(&fig.id, width, height, buf)
}

fn segments(x: &[f64], y: &[f64], xr: (f64, f64), yr: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    // Split at NaN and clip to the y range (points outside are clamped at the border
    // only where the curve crosses it, so no vertical artefacts appear).
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for (&xi, &yi) in x.iter().zip(y) {
        if !(xi.is_finite() && yi.is_finite()) || xi < xr.0 || xi > xr.1 {
            if cur.len() > 1 {
                out.push(std::mem::take(&mut cur));
            }
            cur.clear();
            continue;
        }
        cur.push((xi, yi.clamp(yr.0, yr.1)));
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    out
}

fn axis_desc(a: &Axis) -> String {
    a.title()
}

/// Draws one panel of `fig` into `area`.
pub fn draw_panel(area: &DrawingArea<BitMapBackend<'_>, Shift>, fig: &Figure, panel: &Panel) -> Result<(), PngError> {
    let id = fig.id.as_str();
    let (x0, x1) = fig.x_axis.range;
    let (y0, y1) = panel.y_axis.range;
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(&panel.title, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(70);
    match fig.x_axis.scale {
        Scale::Log10 => {
            let mut chart = builder
                .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                .map_err(draw_err(id))?;
            let ystep = panel.y_axis.tick_step.unwrap_or((y1 - y0) / 10.0);
            let ny = ((y1 - y0) / ystep).round() as usize + 1;
            chart
                .configure_mesh()
                .x_desc(axis_desc(&fig.x_axis))
                .y_desc(axis_desc(&panel.y_axis))
                .x_label_formatter(&|v| format_tick(*v))
                .y_labels(ny)
                .y_label_formatter(&|v| format!("{v:.dec$}", dec = ((-ystep.log10()).ceil().max(0.0) as usize)))
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 15))
                .light_line_style(RGBColor(235, 235, 235))
                .bold_line_style(RGBColor(200, 200, 200))
                .draw()
                .map_err(draw_err(id))?;
            for s in &panel.series {
                draw_series(&mut chart, fig, s, (x0, x1), (y0, y1), id)?;
            }
            for m in &panel.markers {
                if m.x >= x0 && m.x <= x1 && m.y >= y0 && m.y <= y1 {
                    chart
                        .draw_series(std::iter::once(marker_text(m)))
                        .map_err(draw_err(id))?;
                }
            }
            draw_legend(&mut chart, id)?;
        }
        Scale::Linear => {
            let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1).map_err(draw_err(id))?;
            chart
                .configure_mesh()
                .x_desc(axis_desc(&fig.x_axis))
                .y_desc(axis_desc(&panel.y_axis))
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 15))
                .light_line_style(RGBColor(235, 235, 235))
                .bold_line_style(RGBColor(200, 200, 200))
                .draw()
                .map_err(draw_err(id))?;
            for s in &panel.series {
                draw_series(&mut chart, fig, s, (x0, x1), (y0, y1), id)?;
            }
            for m in &panel.markers {
                if m.x >= x0 && m.x <= x1 && m.y >= y0 && m.y <= y1 {
                    chart
                        .draw_series(std::iter::once(marker_text(m)))
                        .map_err(draw_err(id))?;
                }
            }
            draw_legend(&mut chart, id)?;
        }
    }
    Ok(())
}

/// The legend box every chart uses (upper right, translucent white, black border).
pub(crate) fn draw_legend<'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, BitMapBackend<'a>, CT>,
    id: &str,
) -> Result<(), PngError> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(draw_err(id))
}

fn marker_text(m: &crate::figure::Marker) -> Text<'static, (f64, f64), String> {
    let style = TextStyle::from(("sans-serif", 12).into_font()).pos(Pos::new(HPos::Center, VPos::Bottom));
    Text::new(m.label.clone(), (m.x, m.y), style)
}

fn draw_series<'a, X>(
    chart: &mut ChartContext<'a, BitMapBackend<'a>, Cartesian2d<X, plotters::coord::types::RangedCoordf64>>,
    fig: &Figure,
    s: &Series,
    xr: (f64, f64),
    yr: (f64, f64),
    id: &str,
) -> Result<(), PngError>
where
    X: Ranged<ValueType = f64>,
{
    let color = RGBColor(s.style.color[0], s.style.color[1], s.style.color[2]);
    let width = s.style.width.round().max(1.0) as u32;
    let style = ShapeStyle {
        color: color.to_rgba(),
        filled: false,
        stroke_width: width,
    };
    let dash: Option<(i32, i32)> = match s.style.dash {
        Dash::Solid => None,
        Dash::Dashed => Some((10, 6)),
        Dash::Dotted => Some((2, 4)),
        Dash::DashDot => Some((18, 5)),
    };
    let segs = segments(&fig.x, &s.y, xr, yr);
    let mut first = true;
    for seg in segs {
        let anno = match dash {
            None => chart.draw_series(LineSeries::new(seg, style)).map_err(draw_err(id))?,
            Some((a, b)) => chart
                .draw_series(DashedLineSeries::new(seg, a, b, style))
                .map_err(draw_err(id))?,
        };
        if first {
            let name = s.name.clone();
            match dash {
                None => {
                    anno.label(name)
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 28, y)], style));
                }
                Some((a, b)) => {
                    anno.label(name).legend(move |(x, y)| {
                        plotters::element::DashedPathElement::new(vec![(x, y), (x + 28, y)], a.min(8), b.min(4), style)
                    });
                }
            }
            first = false;
        }
    }
    Ok(())
}

/// Tick label for a log axis value: 0.1, 1, 10, 100, 1e+04 …
pub fn format_tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let l = v.abs().log10();
    if (l - l.round()).abs() < 1e-9 && !(-3.0..=4.0).contains(&l.round()) {
        format!("1e{}", l.round() as i32)
    } else if v.abs() >= 1.0 {
        format!("{}", (v * 1000.0).round() / 1000.0)
    } else {
        let s = format!("{v:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}
