//! A figure as data: panels of named curves over a shared x grid, with axes, styles and
//! annotations. The same [`Figure`] is written as a Rerun recording, a PNG and a CSV, so
//! the three always show the same numbers.

use serde::Serialize;

/// Axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Scale {
    /// Linear.
    Linear,
    /// Base-10 logarithmic (decade grid).
    Log10,
}

/// An axis: label, unit, scale and the range shown.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Axis {
    /// Quantity, e.g. `frequency ω`.
    pub label: String,
    /// Unit, e.g. `rad/s`.
    pub unit: String,
    /// Scale.
    pub scale: Scale,
    /// Range shown, `(min, max)` in data units.
    pub range: (f64, f64),
    /// Tick spacing for linear axes (data units); decades for log axes.
    pub tick_step: Option<f64>,
    /// Column name in the CSV, with the unit in it (e.g. `omega_rad_per_s`).
    pub csv_name: String,
}

impl Axis {
    /// The frequency axis used by every Bode-like figure.
    pub fn omega(range: (f64, f64)) -> Self {
        Axis {
            label: "frequency ω".into(),
            unit: "rad/s".into(),
            scale: Scale::Log10,
            range,
            tick_step: None,
            csv_name: "omega_rad_per_s".into(),
        }
    }

    /// A linear axis.
    pub fn linear(label: &str, unit: &str, range: (f64, f64), tick_step: f64, csv_name: &str) -> Self {
        Axis {
            label: label.into(),
            unit: unit.into(),
            scale: Scale::Linear,
            range,
            tick_step: Some(tick_step),
            csv_name: csv_name.into(),
        }
    }

    /// "label (unit)".
    pub fn title(&self) -> String {
        if self.unit.is_empty() {
            self.label.clone()
        } else {
            format!("{} ({})", self.label, self.unit)
        }
    }
}

/// Line dash pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Dash {
    /// Continuous line.
    Solid,
    /// Long dashes.
    Dashed,
    /// Short dots.
    Dotted,
    /// Dash-dot.
    DashDot,
}

/// How a curve is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Style {
    /// sRGB colour.
    pub color: [u8; 3],
    /// Dash pattern.
    pub dash: Dash,
    /// Line width in points.
    pub width: f32,
}

impl Style {
    /// Solid line of a palette colour.
    pub fn solid(k: usize) -> Self {
        Style {
            color: palette(k),
            dash: Dash::Solid,
            width: 1.5,
        }
    }
    /// Reference line: dark, dashed or otherwise patterned.
    pub fn reference(dash: Dash, color: [u8; 3]) -> Self {
        Style {
            color,
            dash,
            width: 1.8,
        }
    }
}

/// Curve colours: σ₁ blue, σ₂ orange, σ₃ green, then more.
pub fn palette(k: usize) -> [u8; 3] {
    const P: [[u8; 3]; 8] = [
        [31, 119, 180],
        [230, 110, 20],
        [44, 160, 44],
        [148, 103, 189],
        [214, 39, 40],
        [140, 86, 75],
        [23, 190, 207],
        [188, 189, 34],
    ];
    P[k % P.len()]
}

/// Colours for reference lines (distinct from the curve palette).
pub const REFERENCE_COLORS: [[u8; 3]; 4] = [[20, 20, 20], [200, 0, 120], [90, 90, 90], [0, 120, 120]];

/// A named curve on the figure's x grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    /// Legend name.
    pub name: String,
    /// CSV column name (with unit, e.g. `sigma_1_db`).
    pub csv_name: String,
    /// Values on the figure's x grid (NaN = gap).
    pub y: Vec<f64>,
    /// Drawing style.
    pub style: Style,
}

/// A labelled point (e.g. a mode number at its resonance peak).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Marker {
    /// x in data units.
    pub x: f64,
    /// y in data units.
    pub y: f64,
    /// Text.
    pub label: String,
}

/// One panel: a y axis and its curves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Panel {
    /// Short name, used for entity paths (`/panels/<name>`).
    pub name: String,
    /// Title shown above the panel.
    pub title: String,
    /// y axis.
    pub y_axis: Axis,
    /// Curves.
    pub series: Vec<Series>,
    /// Annotations.
    pub markers: Vec<Marker>,
}

/// A figure of one or more panels sharing an x axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure {
    /// Figure id (`fig-3-8`), also the file stem.
    pub id: String,
    /// Title.
    pub title: String,
    /// Markdown shown in the recording's text panel (what the figure is, which seed
    /// figure it reproduces, model, intensities, differences from the report).
    pub description_md: String,
    /// Shared x axis.
    pub x_axis: Axis,
    /// Shared x values.
    pub x: Vec<f64>,
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
}

impl Figure {
    /// Checks that every series has one value per x sample and that names are unique:
    /// a malformed figure is a bug in the caller, reported instead of drawn wrong.
    pub fn validate(&self) -> Result<(), String> {
        let mut names = std::collections::BTreeSet::new();
        for p in &self.panels {
            if p.y_axis.scale == Scale::Log10 {
                // The renderers draw linear y axes only; log quantities are plotted as
                // dB or log₁₀ values by the caller (which names the transform in the label).
                return Err(format!(
                    "figure {}: panel `{}` asks for a log y axis (plot log₁₀ values on a linear axis)",
                    self.id, p.name
                ));
            }
            for s in &p.series {
                if s.y.len() != self.x.len() {
                    return Err(format!(
                        "figure {}: series `{}` has {} values for {} x samples",
                        self.id,
                        s.name,
                        s.y.len(),
                        self.x.len()
                    ));
                }
                if !names.insert(s.csv_name.clone()) {
                    return Err(format!("figure {}: duplicate CSV column `{}`", self.id, s.csv_name));
                }
            }
        }
        Ok(())
    }
}
