//! Figures of frequency responses: singular-value Bode plots with noise overlays, and
//! per-channel Bode magnitude/phase.

use crate::figure::{Axis, Dash, Figure, Marker, Panel, REFERENCE_COLORS, Series, Style};
use acoss_analyses::freq::{Bode, SigmaResponse, to_db};
use acoss_analyses::model::ModalModel;
use acoss_analyses::section3::{Overlay, TestSignal};

/// A reference line to draw over a σ plot.
#[derive(Debug, Clone)]
pub struct Reference {
    /// The overlay values (absolute).
    pub overlay: Overlay,
    /// CSV column name.
    pub csv_name: String,
    /// Style.
    pub style: Style,
}

/// Default style of the k-th reference line: Test Signal 1 dashed, Test Signal 2
/// dash-dot (the report: "Dashed lines are used for Test Signal 1; broken lines are used
/// for Test Signal 2"), others dotted, each in its own non-curve colour.
pub fn reference_style(k: usize, ts: Option<TestSignal>) -> Style {
    let dash = match ts {
        Some(TestSignal::Ts1) => Dash::Dashed,
        Some(TestSignal::Ts2) => Dash::DashDot,
        None => [Dash::Dashed, Dash::DashDot, Dash::Dotted][k % 3],
    };
    Style::reference(dash, REFERENCE_COLORS[k % REFERENCE_COLORS.len()])
}

/// Mode-number markers at $(\omega_i, \bar\sigma(G(j\omega_i)))$ for every mode on the
/// grid (the grid must contain the mode frequencies, see
/// [`acoss_analyses::freq::log_grid_with_modes`]). Isolator modes get an `x` after the
/// number, as the report marks them.
pub fn mode_markers(model: &ModalModel, omega: &[f64], top_db: &[f64]) -> Vec<Marker> {
    model
        .modes
        .iter()
        .filter_map(|m| {
            let i = omega.iter().position(|w| *w == m.omega_rad_per_s)?;
            let label = if m.isolator {
                format!("{}x", m.id)
            } else {
                m.id.to_string()
            };
            Some(Marker {
                x: m.omega_rad_per_s,
                y: top_db[i],
                label,
            })
        })
        .collect()
}

/// A singular-value plot $\sigma_k(G(j\omega))$ in dB with reference lines.
pub struct SigmaFigure<'a> {
    /// Figure id.
    pub id: &'a str,
    /// Title.
    pub title: String,
    /// Text panel.
    pub description_md: String,
    /// The singular values.
    pub sigma: &'a SigmaResponse,
    /// The model (for mode markers).
    pub model: &'a ModalModel,
    /// Reference lines.
    pub references: Vec<Reference>,
    /// y range in dB.
    pub y_range_db: (f64, f64),
    /// y label.
    pub y_label: String,
    /// Unit of |G| (e.g. `m/(N·m)`), shown as `dB re 1 <unit>`.
    pub gain_unit: String,
}

impl SigmaFigure<'_> {
    /// Builds the figure.
    pub fn build(self) -> Figure {
        let omega = &self.sigma.omega;
        let mut series = Vec::new();
        for j in 0..self.sigma.k {
            series.push(Series {
                name: format!("σ{}(G)", j + 1),
                csv_name: format!("sigma_{}_db", j + 1),
                y: self.sigma.curve_db(j),
                style: Style::solid(j),
            });
        }
        for r in &self.references {
            series.push(Series {
                name: r.overlay.name.clone(),
                csv_name: r.csv_name.clone(),
                y: r.overlay.values.iter().map(|v| to_db(*v)).collect(),
                style: r.style,
            });
        }
        let top = self.sigma.curve_db(0);
        let markers = mode_markers(self.model, omega, &top);
        let range = (omega[0], *omega.last().unwrap_or(&omega[0]));
        Figure {
            id: self.id.to_string(),
            title: self.title,
            description_md: self.description_md,
            x_axis: Axis::omega(range),
            x: omega.clone(),
            panels: vec![Panel {
                name: "sigma".into(),
                title: "singular values of G(jω)".into(),
                y_axis: Axis::linear(
                    &self.y_label,
                    &format!("dB re 1 {}", self.gain_unit),
                    self.y_range_db,
                    20.0,
                    "db",
                ),
                series,
                markers,
            }],
        }
    }
}

/// Bode magnitude and phase of several channels (one curve each), two panels.
pub struct BodeFigure<'a> {
    /// Figure id.
    pub id: &'a str,
    /// Title.
    pub title: String,
    /// Text panel.
    pub description_md: String,
    /// Channels: (legend name, CSV stem, response).
    pub channels: Vec<(String, String, &'a Bode)>,
    /// Model for mode markers on the magnitude panel (placed on the highest channel).
    pub model: &'a ModalModel,
    /// Magnitude range (dB).
    pub mag_range_db: (f64, f64),
    /// Phase range (deg).
    pub phase_range_deg: (f64, f64),
    /// Unit of the gain.
    pub gain_unit: String,
}

impl BodeFigure<'_> {
    /// Builds the figure.
    pub fn build(self) -> Figure {
        let omega = self.channels[0].2.omega.clone();
        let mut mag = Vec::new();
        let mut ph = Vec::new();
        for (k, (name, stem, b)) in self.channels.iter().enumerate() {
            mag.push(Series {
                name: name.clone(),
                csv_name: format!("{stem}_magnitude_db"),
                y: b.magnitude_db.clone(),
                style: Style::solid(k),
            });
            ph.push(Series {
                name: name.clone(),
                csv_name: format!("{stem}_phase_deg"),
                y: b.phase_deg.clone(),
                style: Style::solid(k),
            });
        }
        // Markers sit on the highest channel at each mode frequency.
        let top: Vec<f64> = (0..omega.len())
            .map(|i| {
                self.channels
                    .iter()
                    .map(|c| c.2.magnitude_db[i])
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        let markers = mode_markers(self.model, &omega, &top);
        let range = (omega[0], *omega.last().unwrap_or(&omega[0]));
        Figure {
            id: self.id.to_string(),
            title: self.title,
            description_md: self.description_md,
            x_axis: Axis::omega(range),
            x: omega,
            panels: vec![
                Panel {
                    name: "magnitude".into(),
                    title: "magnitude".into(),
                    y_axis: Axis::linear(
                        "magnitude",
                        &format!("dB re 1 {}", self.gain_unit),
                        self.mag_range_db,
                        20.0,
                        "db",
                    ),
                    series: mag,
                    markers,
                },
                Panel {
                    name: "phase".into(),
                    title: "phase".into(),
                    y_axis: Axis::linear(
                        "phase",
                        "deg",
                        self.phase_range_deg,
                        phase_tick(self.phase_range_deg),
                        "deg",
                    ),
                    series: ph,
                    markers: vec![],
                },
            ],
        }
    }
}

/// Phase tick spacing: 45° up to a 300° span, 90° up to 720°, else 180°.
fn phase_tick(range: (f64, f64)) -> f64 {
    let span = range.1 - range.0;
    if span <= 300.0 {
        45.0
    } else if span <= 720.0 {
        90.0
    } else {
        180.0
    }
}
