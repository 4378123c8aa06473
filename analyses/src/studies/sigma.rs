//! Singular-value and Bode plots of a modal model (ACOSS-16 Figs 2-8a/b/c, 2-9, 2-10,
//! 2-11, 3-8, 3-9, 3-12..3-15, 5-1, 5-2), with the Section 3 test-signal / noise overlays
//! and the Section 5 process-noise limits.

use super::{FigureStudy, SourcedModel, mode_marks};
use crate::freq::{ModalResponse, SigmaResponse, bode, log_grid_with_modes, to_db};
use crate::model::ModalModel;
use crate::plot::{Curve, Dash, FigureData, LinePanel, LinePlot, Part, Quantity, Scale, Timeline};
use crate::section3::{Intensities, Measurement, Overlay, TestSignal, process_noise_overlays, test_signal_overlays};
use serde::Serialize;
use serde_json::{Value, json};

/// Frequency range of every figure here (the report's ω_L..ω_H band).
pub const OMEGA_RANGE: (f64, f64) = (0.1, 1000.0);
/// Log-spaced samples (600 per decade; the mode frequencies are added exactly).
pub const N_GRID: usize = 2401;
/// ζ₀ of the overlay √(R₁/W₁)/2ζ₀ in Figs 5-1, 5-2.
pub const ZETA0: f64 = 0.005;

/// What is drawn over σ(G).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Overlays {
    /// Nothing.
    None,
    /// √(R/U) for Test Signals 1 and 2 with this measurement type (Figs 3-8..3-15).
    TestSignals(Measurement),
    /// √(R₁/U₁), √(R₁/W₁), √(R₁/W₁)/2ζ₀ (Figs 5-1, 5-2).
    ProcessNoise,
}

/// The report's statements a σ figure is compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SigmaStatements {
    /// No printed statement.
    None,
    /// Fig. 3-8: square-root SNR ranges for the baseline concept.
    Fig3_8,
    /// Fig. 3-9: Test Signal 1 below 1 for about half the modes of the advanced concept.
    Fig3_9,
    /// Figs 5-1/5-2: which modes satisfy (5-3)′ and (5-5)′; `baseline` selects the text.
    ProcessNoise {
        /// The baseline's statement (Fig. 5-1) or the advanced's (Fig. 5-2).
        baseline: bool,
    },
}

/// Settings of a σ plot.
#[derive(Debug, Clone)]
pub struct SigmaSettings {
    /// Caption.
    pub caption: String,
    /// The source item, for the prose (e.g. `ACOSS-16 Fig. 3-9`).
    pub reproduces: String,
    /// Overlays.
    pub overlays: Overlays,
    /// Isolator damping override (Section 2 plots use 0.005 to show the frequencies).
    pub isolator_zeta: Option<f64>,
    /// Frequency grid: range and log-spaced samples.
    pub grid: ((f64, f64), usize),
    /// Statements compared when the report's model is used.
    pub statements: SigmaStatements,
    /// Whether the model and intensities are the report's (printed values apply).
    pub report_inputs: bool,
    /// The paragraph on what differs from the source document.
    pub differs: String,
}

/// The model part of a record.
#[derive(Debug, Clone, Serialize)]
pub struct ModelRecord {
    /// Name.
    pub name: String,
    /// File or embedded id.
    pub source: String,
    /// Modes.
    pub n_modes: usize,
    /// Inputs.
    pub n_inputs: usize,
    /// Outputs.
    pub n_outputs: usize,
    /// Identically located actuators and sensors.
    pub ilas: bool,
    /// `name [unit]` per input.
    pub inputs: Vec<String>,
    /// `name [unit] (kind)` per output.
    pub outputs: Vec<String>,
    /// The isolator damping used instead of the model's, if any.
    pub isolator_zeta_override: Option<f64>,
}

impl ModelRecord {
    /// The record of a model.
    pub fn of(sm: &SourcedModel, isolator_zeta: Option<f64>) -> Self {
        let m = &sm.model;
        ModelRecord {
            name: m.name.clone(),
            source: sm.source.clone(),
            n_modes: m.n_modes(),
            n_inputs: m.n_inputs(),
            n_outputs: m.n_outputs(),
            ilas: m.ilas,
            inputs: m.inputs.iter().map(|c| format!("{} [{}]", c.name, c.unit)).collect(),
            outputs: m
                .outputs
                .iter()
                .map(|c| format!("{} [{}] ({})", c.name, c.unit, c.kind.as_str()))
                .collect(),
            isolator_zeta_override: isolator_zeta,
        }
    }
}

/// The record of a σ plot (the JSON beside the figure).
#[derive(Debug, Clone, Serialize)]
pub struct SigmaRecord {
    /// The model.
    pub model: ModelRecord,
    /// Grid, intensities, overlays.
    pub inputs: Value,
    /// σ₁ maximum and per-mode peak statistics.
    pub headline: Value,
    /// The report's statements with acoss's numbers.
    pub comparison: Value,
    /// What differs from the report.
    pub differs_from_report: String,
}

/// The gain unit `output/(input)` of channel (p, q).
pub fn gain_unit(m: &ModalModel, p: usize, q: usize) -> String {
    let o = &m.outputs[p].unit;
    let i = &m.inputs[q].unit;
    match (o.is_empty(), i.is_empty()) {
        (false, false) => format!("{o}/({i})"),
        _ => "(unit)".into(),
    }
}

fn intensities_json(int: &Intensities) -> Value {
    json!({
        "U1_Nm2_per_Hz": int.u1, "U2_Nms2_per_Hz": int.u2, "W1_Nm2_per_Hz": int.w1, "W2_Nms2_per_Hz": int.w2,
        "R1": int.r1, "R2": int.r2, "R3": int.r3,
        "source": "ACOSS-16 Table 3-2 (W2 OCR-resolved, see assets/printed/table-3-2.toml)",
    })
}

/// Per-mode peak statistics: σ₁ at ω_i, the one-mode bound |c||b|/(2ζω²) and, for each
/// overlay, the square-root SNR at the peak in orders of magnitude.
fn peak_stats(model: &ModalModel, sigma: &SigmaResponse, overlays: &[Overlay]) -> Vec<Value> {
    let s1 = sigma.curve(0);
    model
        .modes
        .iter()
        .filter_map(|m| {
            let i = sigma.omega.iter().position(|w| *w == m.omega_rad_per_s)?;
            let mut o = serde_json::Map::new();
            o.insert("mode".into(), json!(m.id));
            o.insert("omega_rad_per_s".into(), json!(m.omega_rad_per_s));
            o.insert("zeta".into(), json!(m.zeta));
            o.insert("isolator".into(), json!(m.isolator));
            o.insert("sigma1_db".into(), json!(to_db(s1[i])));
            o.insert("one_mode_peak_db".into(), json!(to_db(m.peak_gain())));
            let snr: Vec<Value> = overlays
                .iter()
                .map(|ov| json!({"overlay": ov.name, "log10_sigma1_over_overlay": (s1[i] / ov.values[i]).log10()}))
                .collect();
            if !snr.is_empty() {
                o.insert("sqrt_snr_orders".into(), Value::Array(snr));
            }
            Some(Value::Object(o))
        })
        .collect()
}

/// The report's statements about a figure, with acoss's numbers beside them.
fn statements(st: SigmaStatements, model: &ModalModel, sigma: &SigmaResponse, overlays: &[Overlay]) -> Value {
    let s1 = sigma.curve(0);
    let orders = |k: usize| -> Vec<f64> {
        model
            .modes
            .iter()
            .filter(|m| !m.isolator)
            .filter_map(|m| sigma.omega.iter().position(|w| *w == m.omega_rad_per_s))
            .map(|i| (s1[i] / overlays[k].values[i]).log10())
            .collect()
    };
    let range = |v: &[f64]| {
        (
            v.iter().cloned().fold(f64::INFINITY, f64::min),
            v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    match st {
        SigmaStatements::Fig3_8 if overlays.len() >= 2 => {
            let (a, b) = range(&orders(0));
            let (c, d) = range(&orders(1));
            json!([
                {"report": "Test Signal 1: square-root SNR ranges from roughly 1 to 2.5 orders of magnitude for all mode peaks", "printed_range_orders": [1.0, 2.5], "acoss_range_orders": [a, b]},
                {"report": "Test Signal 2: square-root SNRs for the baseline case now range from roughly 2.5 to 4.5 orders of magnitude", "printed_range_orders": [2.5, 4.5], "acoss_range_orders": [c, d]},
            ])
        }
        SigmaStatements::Fig3_9 if overlays.len() >= 2 => {
            let o1 = orders(0);
            let below = o1.iter().filter(|x| **x < 0.0).count();
            let o2 = orders(1);
            json!([
                {"report": "Test Signal 1: square-root SNR is less than 1 for roughly half the modes", "printed_fraction_below_1": 0.5, "acoss_modes_below_1": below, "acoss_modes": o1.len()},
                {"report": "Test Signal 2: all indicated modes should, in principle, be identifiable (square-root SNR > 1)", "acoss_modes_below_1": o2.iter().filter(|x| **x < 0.0).count(), "acoss_min_orders": range(&o2).0},
            ])
        }
        SigmaStatements::ProcessNoise { baseline } if overlays.len() >= 3 => {
            let lim_53 = overlays[1].values[0];
            let lim_55 = overlays[2].values[0];
            let mut sat53 = Vec::new();
            let mut sat55 = Vec::new();
            let mut between = Vec::new();
            for m in model.modes.iter().filter(|m| !m.isolator) {
                let Some(i) = sigma.omega.iter().position(|w| *w == m.omega_rad_per_s) else {
                    continue;
                };
                if s1[i] < lim_53 {
                    sat53.push(m.id);
                } else if s1[i] > lim_55 {
                    sat55.push(m.id);
                } else {
                    between.push(m.id);
                }
            }
            let report = if baseline {
                "only the last four modes satisfy the first condition (5-3)', none satisfy the second condition (5-5)'; the first six modes lie intermediate"
            } else {
                "all but four modes satisfy the first condition (5-3)'"
            };
            json!([{ "report": report, "acoss_satisfy_5_3": sat53, "acoss_intermediate": between, "acoss_satisfy_5_5": sat55 }])
        }
        _ => json!([]),
    }
}

fn describe(s: &SigmaSettings, sm: &SourcedModel, int: &Intensities, overlays: &[Overlay]) -> String {
    let m = &sm.model;
    let mut d = super::opening(&s.reproduces, " (seed `000_ad7e87b8273fd773.txt`).\n\n", "");
    d.push_str(&format!(
        "**Model:** `{}` ({}; {} modes, {}×{}).  \n",
        m.name,
        sm.source,
        m.n_modes(),
        m.n_outputs(),
        m.n_inputs()
    ));
    if let Some(z) = s.isolator_zeta {
        d.push_str(&format!(
            "**Isolator damping:** ζ = {z} as in the report's Section 2 plots (the model's value is 0.7).  \n"
        ));
    }
    d.push_str(&format!(
        "**Curves:** singular values σ₁ ≥ … ≥ σ{} of G(jω), in dB; mode numbers at their peaks (`x` = isolator mode).  \n",
        m.n_outputs().min(m.n_inputs())
    ));
    if !overlays.is_empty() {
        d.push_str(&format!(
            "**Intensities (Table 3-2):** U₁ = {:e} (N·m)²/Hz, U₂ = {:e} (N·m·s)²/Hz, W₁ = {:e}, R₁ = {:e}, R₂ = {:e}, R₃ = {:e}.  \n**Reference lines:**\n",
            int.u1, int.u2, int.w1, int.r1, int.r2, int.r3
        ));
        for o in overlays {
            d.push_str(&format!("- {} = `{}`\n", o.name, o.formula));
        }
        d.push_str("\nNoise and test signal are both reflected to the position/torque level (rate noise R₂/ω², acceleration noise R₃/ω⁴; Test Signal 2 is U₂ω² at the torque level). Where σ(G) exceeds a line, its height above the line is the square-root SNR at the output.\n");
    }
    d.push_str(&super::differs_md(&s.reproduces, &s.differs));
    d
}

/// The reference-line dash of an overlay: Test Signal 1 dashed, Test Signal 2 dash-dot
/// ("Dashed lines are used for Test Signal 1; broken lines are used for Test Signal 2").
fn overlay_curve(k: usize, o: &Overlay, csv: String) -> Curve {
    let c = Curve::reference(k, o.name.clone(), csv, o.values.iter().map(|v| to_db(*v)).collect());
    match o.test_signal {
        Some(TestSignal::Ts1) => c.with_dash(Dash::Dashed),
        Some(TestSignal::Ts2) => c.with_dash(Dash::DashDot),
        None => c,
    }
}

/// The σ plot of a model: σ_k(G(jω)) in dB over a log grid holding the mode frequencies,
/// the overlays of `s.overlays`, mode marks on σ₁, per-mode SNR statistics and the
/// report's statements.
pub fn sigma_plot(sm: &SourcedModel, s: &SigmaSettings) -> FigureStudy<SigmaRecord> {
    let mut sm = sm.clone();
    if let Some(z) = s.isolator_zeta {
        sm.model = sm.model.with_isolator_zeta(z);
    }
    let model = &sm.model;
    let ((w0, w1), n) = s.grid;
    let omega = log_grid_with_modes(model, w0, w1, n);
    let sigma = ModalResponse::new(model).singular_values(&omega);
    let int = Intensities::table_3_2();
    let overlays: Vec<Overlay> = match s.overlays {
        Overlays::None => vec![],
        Overlays::TestSignals(m) => test_signal_overlays(&int, m, &omega),
        Overlays::ProcessNoise => process_noise_overlays(&int, ZETA0, &omega),
    };
    let mut curves: Vec<Curve> = (0..sigma.k)
        .map(|j| {
            Curve::series(
                j,
                format!("σ{}(G)", j + 1),
                format!("sigma_{}_db", j + 1),
                sigma.curve_db(j),
            )
        })
        .collect();
    for (k, o) in overlays.iter().enumerate() {
        let csv = match (s.overlays, o.test_signal) {
            (Overlays::TestSignals(_), Some(ts)) => format!("sqrt_r_over_u_{}_db", ts.as_str()),
            _ => [
                "sqrt_r1_over_u1_db",
                "sqrt_r1_over_w1_db",
                "sqrt_r1_over_w1_over_2zeta0_db",
            ][k.min(2)]
            .to_string(),
        };
        curves.push(overlay_curve(k, o, csv));
    }
    let top = sigma.curve_db(0);
    let mut panel = LinePanel::new(
        "sigma",
        "singular values of G(jω)",
        Quantity::new("σ(G)", format!("dB re 1 {}", gain_unit(model, 0, 0)), "db"),
    );
    panel.marks = mode_marks(model, &omega, &top, "σ₁ (dB)");
    panel.curves = curves;
    panel.y_step_hint = Some(20.0);
    let figure = FigureData::single(Part::Lines(LinePlot {
        x: Quantity::omega(),
        x_scale: Scale::Log10,
        x_range_hint: Some((omega[0], *omega.last().unwrap_or(&omega[0]))),
        xs: omega.clone(),
        panels: vec![panel],
        timeline: Timeline::None,
    }));
    let record = SigmaRecord {
        model: ModelRecord::of(&sm, s.isolator_zeta),
        inputs: json!({
            "grid": {"omega_min_rad_per_s": w0, "omega_max_rad_per_s": w1, "n_log_spaced": n, "n_total_with_mode_frequencies": omega.len()},
            "intensities": if overlays.is_empty() { Value::Null } else { intensities_json(&int) },
            "zeta0": if s.overlays == Overlays::ProcessNoise { json!(ZETA0) } else { Value::Null },
            "overlays": overlays.iter().map(|o| json!({"name": o.name, "formula": o.formula})).collect::<Vec<_>>(),
        }),
        headline: json!({
            "sigma1_max_db": top.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            "mode_peaks": peak_stats(model, &sigma, &overlays),
        }),
        comparison: if s.report_inputs {
            statements(s.statements, model, &sigma, &overlays)
        } else {
            json!("model differs from the report's: no printed values to compare")
        },
        differs_from_report: super::differs_field(&s.reproduces, &s.differs),
    };
    FigureStudy {
        caption: s.caption.clone(),
        about_md: describe(s, &sm, &int, &overlays),
        record,
        figure,
    }
}

/// Settings of a Bode plot.
#[derive(Debug, Clone)]
pub struct BodeSettings {
    /// Caption.
    pub caption: String,
    /// The source item, for the prose.
    pub reproduces: String,
    /// Channels `(output, input)`, 0-based.
    pub channels: Vec<(usize, usize)>,
    /// Isolator damping override.
    pub isolator_zeta: Option<f64>,
    /// Frequency grid.
    pub grid: ((f64, f64), usize),
    /// What differs from the report.
    pub differs: String,
}

/// The record of a Bode plot.
#[derive(Debug, Clone, Serialize)]
pub struct BodeRecord {
    /// The model.
    pub model: ModelRecord,
    /// Modes marked on the magnitude panel.
    pub modes_marked: Vec<u32>,
    /// Channels and grid.
    pub inputs: Value,
    /// Phase and magnitude extremes.
    pub headline: Value,
    /// The report's statement on the phase.
    pub comparison: Value,
    /// What differs from the report.
    pub differs_from_report: String,
}

/// A phase range in 45° steps covering all curves (at least [−225°, 45°]).
fn phase_range(bodes: &[crate::freq::Bode]) -> (f64, f64) {
    let lo = bodes
        .iter()
        .flat_map(|b| b.phase_deg.iter())
        .cloned()
        .fold(-180.0, f64::min);
    let hi = bodes
        .iter()
        .flat_map(|b| b.phase_deg.iter())
        .cloned()
        .fold(0.0, f64::max);
    (((lo - 10.0) / 45.0).floor() * 45.0, ((hi + 10.0) / 45.0).ceil() * 45.0)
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

/// Errors of the study inputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StudyError {
    /// A channel or option the model cannot provide.
    #[error("{0}")]
    Invalid(String),
}

/// Bode magnitude and phase of the given channels.
pub fn bode_plot(sm: &SourcedModel, s: &BodeSettings) -> Result<FigureStudy<BodeRecord>, StudyError> {
    let mut sm = sm.clone();
    for &(p, q) in &s.channels {
        if p >= sm.model.n_outputs() || q >= sm.model.n_inputs() {
            return Err(StudyError::Invalid(format!(
                "the plot needs G_{}{} (output {}, input {}), but the model has {} output(s) and {} input(s)",
                p + 1,
                q + 1,
                p + 1,
                q + 1,
                sm.model.n_outputs(),
                sm.model.n_inputs()
            )));
        }
    }
    if let Some(z) = s.isolator_zeta {
        sm.model = sm.model.with_isolator_zeta(z);
    }
    let model = &sm.model;
    let ((w0, w1), n) = s.grid;
    let omega = log_grid_with_modes(model, w0, w1, n);
    let bodes: Vec<_> = s.channels.iter().map(|&(p, q)| bode(model, p, q, &omega)).collect();
    let names: Vec<String> = s
        .channels
        .iter()
        .map(|&(p, q)| format!("{} → {}", model.inputs[q].name, model.outputs[p].name))
        .collect();
    let channel_list = s
        .channels
        .iter()
        .map(|&(p, q)| {
            format!(
                "G_{}{} (`{}` → `{}`)",
                p + 1,
                q + 1,
                model.inputs[q].name,
                model.outputs[p].name
            )
        })
        .collect::<Vec<_>>()
        .join(", ");
    let mut desc = format!(
        "{}Bode magnitude and phase of {channel_list}.\n\n**Model:** `{}` ({}), all {} modes.  \n",
        super::opening(&s.reproduces, " (seed `000_ad7e87b8273fd773.txt`): ", ""),
        model.name,
        sm.source,
        model.n_modes(),
    );
    if let Some(z) = s.isolator_zeta {
        desc.push_str(&format!(
            "**Isolator damping:** ζ = {z} as in the Section 2 plots (the model's value is 0.7).  \n"
        ));
    }
    if model.ilas && s.channels.iter().all(|(p, q)| p == q) {
        desc.push_str("ILAS (c = b): the phase stays within [−180°, 0°] and poles and zeros alternate.\n");
    } else {
        desc.push_str("Non-ILAS: the phase is no longer confined to [−180°, 0°] (Section 2, Concept 5).\n");
    }
    desc.push_str(&super::differs_md(&s.reproduces, &s.differs));
    // Mark only the modes that show: one-mode peak |c_p b_q|/(2ζω²) at least 10 % of
    // |G_pq(jω_i)| in some plotted channel (other-axis modes are invisible in an
    // uncoupled channel).
    let shown: Vec<u32> = model
        .modes
        .iter()
        .filter(|m| {
            let Some(i) = omega.iter().position(|w| *w == m.omega_rad_per_s) else {
                return false;
            };
            s.channels.iter().zip(&bodes).any(|(&(p, q), b)| {
                let g = 10f64.powf(b.magnitude_db[i] / 20.0);
                let peak = (m.c[p] * m.b[q]).abs() / (2.0 * m.zeta * m.omega_rad_per_s.powi(2));
                peak >= 0.1 * g
            })
        })
        .map(|m| m.id)
        .collect();
    let marked = model.with_modes(&shown);
    // Marks sit on the highest channel at each mode frequency.
    let top: Vec<f64> = (0..omega.len())
        .map(|i| {
            bodes
                .iter()
                .map(|b| b.magnitude_db[i])
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    let (p0, q0) = s.channels[0];
    let mut mag = LinePanel::new(
        "magnitude",
        "magnitude",
        Quantity::new("magnitude", format!("dB re 1 {}", gain_unit(model, p0, q0)), "db"),
    );
    mag.y_step_hint = Some(20.0);
    mag.marks = mode_marks(&marked, &omega, &top, "|G| (dB)");
    let prange = phase_range(&bodes);
    let mut ph = LinePanel::new("phase", "phase", Quantity::new("phase", "deg", "deg"));
    ph.y_range_hint = Some(prange);
    ph.y_step_hint = Some(phase_tick(prange));
    for (k, ((&(p, q), b), nm)) in s.channels.iter().zip(&bodes).zip(&names).enumerate() {
        let stem = format!("g{}{}", p + 1, q + 1);
        mag.curves.push(Curve::series(
            k,
            nm.clone(),
            format!("{stem}_magnitude_db"),
            b.magnitude_db.clone(),
        ));
        ph.curves.push(Curve::series(
            k,
            nm.clone(),
            format!("{stem}_phase_deg"),
            b.phase_deg.clone(),
        ));
    }
    let figure = FigureData::single(Part::Lines(LinePlot {
        x: Quantity::omega(),
        x_scale: Scale::Log10,
        x_range_hint: Some((omega[0], *omega.last().unwrap_or(&omega[0]))),
        xs: omega.clone(),
        panels: vec![mag, ph],
        timeline: Timeline::None,
    }));
    let phase_min = bodes
        .iter()
        .flat_map(|b| b.phase_deg.iter())
        .cloned()
        .fold(f64::INFINITY, f64::min);
    let phase_max = bodes
        .iter()
        .flat_map(|b| b.phase_deg.iter())
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max);
    let statement = if model.ilas {
        "Section 2: phase plots for the ILAS case are confined to -180 deg <= phi <= 0 deg"
    } else {
        "Section 2, Concept 5: since this is a non-ILAS concept, phase is no longer confined to -180 deg <= phi <= 0 deg"
    };
    let record = BodeRecord {
        model: ModelRecord::of(&sm, s.isolator_zeta),
        modes_marked: shown,
        inputs: json!({"channels": names, "grid": {"omega_min_rad_per_s": w0, "omega_max_rad_per_s": w1, "n": omega.len()}}),
        headline: json!({
            "phase_min_deg": phase_min,
            "phase_max_deg": phase_max,
            "magnitude_max_db": bodes.iter().flat_map(|b| b.magnitude_db.iter()).cloned().fold(f64::NEG_INFINITY, f64::max),
        }),
        comparison: json!([{"report": statement, "acoss_phase_range_deg": [phase_min, phase_max]}]),
        differs_from_report: super::differs_field(&s.reproduces, &s.differs),
    };
    Ok(FigureStudy {
        caption: s.caption.clone(),
        about_md: desc,
        record,
        figure,
    })
}
