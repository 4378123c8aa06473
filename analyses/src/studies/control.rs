//! Loop analysis of ACOSS-16 Section 6 ("Control Design"): the baseline rate-feedback loops
//! (Fig. 6-1a..c), the eight-step LQG procedure for the advanced concept (Figs 6-5..6-11,
//! 6-17..6-19), pole–zero maps (Figs 6-12..6-15, with the recovery animation), the certified
//! Nyquist test (Fig. 6-16), the recovery table and the stability test (5-79a,b) under
//! identification error.

use super::{FigureStudy, SourcedModel, TableStudy, mode_marks};
use crate::control::ControlError;
use crate::control::ilas::{LoopBode, lead_lag, siso_loop, static_gain};
use crate::control::lqg::{LoopSigmas, LqgDesign, LqgOptions, design, identification_stability, loop_sigmas};
use crate::control::nyquist::{
    ContourSample, EigenCheck, NyquistOptions, NyquistResult, Piece, closed_loop_eigen, nyquist,
};
use crate::control::rom::{RomSelection, multiplicative_perturbation, select_rom};
use crate::control::transfer::{ModalPlant, SsTransfer, Transfer};
use crate::fmt::short;
use crate::freq::{log_grid, log_grid_with_modes, to_db};
use crate::linalg::c64;
use crate::lti::ss::StateSpace;
use crate::lti::zeros::invariant_zeros;
use crate::model::{ModalModel, OutputKind};
use crate::plot::{
    AnimFrame, Animation, Band, Curve, Dash, FigureData, Glyph, Guide, LinePanel, LinePlot, Mark, Part, PlaneCurve,
    PlanePanel, PlanePoint, PointSet, Quantity, Scale, Timeline, Tone,
};
use serde_json::{Value, json};

/// "Damping for isolator modes was assumed to [be] 0.005 for this design" (Section 6).
pub const DESIGN_ISOLATOR_ZETA: f64 = 0.005;
/// Section 6: "a control gain of k = 1 × 10⁵ in each axis".
pub const RATE_GAIN: f64 = 1e5;
/// Section 6 ROM: "truncating the full-order model past 100 r/s".
pub const ROM_CUTOFF: f64 = 100.0;
/// Relative peak-gain threshold of the ROM: with 1e-3 the ROM (10 modes) drops modes
/// 26, 29, 30, 33, 37, 38 and the q = 1e9 design is unstable on the 21-mode truth
/// (spillover); with 2e-4 (16 modes) it is stable and σ_max(L) < 1 below 30 r/s.
pub const ROM_TOL: f64 = 2e-4;
const OMEGA: (f64, f64) = (0.1, 1000.0);
const N_GRID: usize = 2000;

/// What differs from the report in every Section 6 item.
pub const DIFFERS: &str = "The truth here is the set of modes the report prints (the 21 advanced-concept modes of Tables 6-3/6-4, the 14 baseline modes of Tables 6-1/6-2); the 84-mode NASTRAN model with its rigid-body, isolator and higher modes is not public, so the ROM, the compensator and every number differ from the report's; the disturbance-to-LOS figures (6-2, 6-4, 6-20) cannot be made since the LOS coefficients are unpublished.";

/// The settings of the advanced LQG design.
#[derive(Debug, Clone, Copy)]
pub struct LqgSettings {
    /// Desired loop bandwidth (rad/s), Section 6 Step 1.
    pub bandwidth_rad_per_s: f64,
    /// Recovery parameter q of the final design.
    pub q: f64,
    /// ROM frequency cutoff (rad/s).
    pub rom_cutoff_rad_per_s: f64,
    /// ROM relative peak-gain threshold.
    pub rom_tol: f64,
}

impl Default for LqgSettings {
    fn default() -> Self {
        LqgSettings {
            bandwidth_rad_per_s: LqgOptions::report().bandwidth_rad_per_s,
            q: LqgOptions::report().q_design,
            rom_cutoff_rad_per_s: ROM_CUTOFF,
            rom_tol: ROM_TOL,
        }
    }
}

/// The advanced design: truth, ROM selection, ROM model, options and the LQG design.
#[derive(Debug, Clone)]
pub struct Advanced {
    /// The truth.
    pub truth: SourcedModel,
    /// The ROM selection.
    pub sel: RomSelection,
    /// The ROM.
    pub rom: ModalModel,
    /// Options of the design.
    pub opts: LqgOptions,
    /// The design.
    pub d: LqgDesign,
}

/// Designs the Section 6 LQG compensator on a ROM of `truth` (Steps 1..8).
pub fn advanced_design(truth: &SourcedModel, s: &LqgSettings) -> Result<Advanced, ControlError> {
    let m = &truth.model;
    if m.outputs.iter().any(|x| x.kind != OutputKind::Position) {
        return Err(ControlError::InvalidModel(
            "the LQG design of Section 6 needs position outputs (node-11 positions)".into(),
        ));
    }
    if m.n_inputs() != m.n_outputs() {
        return Err(ControlError::InvalidModel(format!(
            "the LQG procedure of Section 6 needs a square plant (Ĝ⁻¹ in Step 3), got {} outputs × {} inputs",
            m.n_outputs(),
            m.n_inputs()
        )));
    }
    let sel = select_rom(m, s.rom_cutoff_rad_per_s, s.rom_tol)?;
    let rom = m.with_modes(&sel.kept);
    let mut opts = LqgOptions::report();
    opts.bandwidth_rad_per_s = s.bandwidth_rad_per_s;
    opts.q_design = s.q;
    opts.gap_band_rad_per_s = (
        opts.gap_band_rad_per_s.0.min(0.5 * opts.bandwidth_rad_per_s),
        opts.bandwidth_rad_per_s,
    );
    opts.q_limit = opts.q_limit.max(opts.q_design);
    let d = design(&rom, &opts)?;
    Ok(Advanced {
        truth: truth.clone(),
        sel,
        rom,
        opts,
        d,
    })
}

/// 1/σ_max(K(jω)) of the advanced LQG compensator (the "1/k" line of Figs 5-11..5-13), and
/// its q.
pub fn inverse_compensator_gain(a: &Advanced, omega: &[f64]) -> Result<(Vec<f64>, f64), ControlError> {
    let k = SsTransfer::new(&a.d.compensator()?)?;
    let (m, p) = (k.n_outputs(), k.n_inputs());
    let v = omega
        .iter()
        .map(|&w| 1.0 / crate::linalg::svd_small::singular_values(&k.eval(c64::new(0.0, w)), m, p)[0])
        .collect();
    Ok((v, a.d.steps[a.d.design_index].q))
}

/// The design part of every record.
pub fn inputs_json(a: &Advanced) -> Value {
    json!({
        "truth": {"name": a.truth.model.name, "source": a.truth.source, "n_modes": a.truth.model.n_modes()},
        "rom": {"modes": a.sel.kept, "n_states": 2 * a.sel.kept.len(), "cutoff_rad_per_s": a.sel.cutoff_rad_per_s, "rel_tol": a.sel.rel_tol,
                "dropped": a.sel.ranking.iter().filter(|r| !r.kept).map(|r| json!({"mode": r.id, "reason": r.reason})).collect::<Vec<_>>()},
        "bandwidth_rad_per_s": a.opts.bandwidth_rad_per_s,
        "h": a.d.h,
        "q_design": a.d.steps[a.d.design_index].q,
        "recovery_stopped": a.d.stopped,
    })
}

/// The record of a Section 6 figure.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ControlRecord {
    /// Inputs.
    pub inputs: Value,
    /// Headline numbers.
    pub headline: Value,
    /// The report's statement.
    pub comparison: Value,
    /// What differs.
    pub differs_from_report: String,
    /// Further fields (Nyquist counts, …), flattened into the record.
    #[serde(flatten)]
    pub extra: serde_json::Map<String, Value>,
}

fn describe(reproduces: &str, what: &str, a: Option<&Advanced>) -> String {
    let mut d = super::opening(
        reproduces,
        &format!(" (seed `000_ad7e87b8273fd773.txt`, Section 6): {what}\n\n"),
        &format!("{}\n\n", capitalised(what)),
    );
    if let Some(a) = a {
        d.push_str(&format!(
            "**Truth:** `{}` ({}, {} modes). **ROM:** modes {:?} ({} states; cutoff {} rad/s, relative peak gain ≥ {:e}). **Design:** bandwidth {} rad/s, h = {}, q = {}; the recovery sweep {}.\n\n",
            a.truth.model.name,
            a.truth.source,
            a.truth.model.n_modes(),
            a.sel.kept,
            2 * a.sel.kept.len(),
            a.sel.cutoff_rad_per_s,
            a.sel.rel_tol,
            a.opts.bandwidth_rad_per_s,
            short(a.d.h, 5),
            short(a.d.steps[a.d.design_index].q, 4),
            a.d.stopped
        ));
    }
    d.push_str(&super::differs_md(reproduces, DIFFERS));
    d
}

/// `what` with its first letter in upper case.
fn capitalised(what: &str) -> String {
    let mut c = what.chars();
    match c.next() {
        Some(f) => f.to_uppercase().chain(c).collect(),
        None => String::new(),
    }
}

fn db_curves(prefix: &str, csv: &str, sig: &[Vec<f64>], k0: usize, dash: Dash) -> Vec<Curve> {
    let k = sig.first().map_or(0, |s| s.len());
    (0..k)
        .map(|j| Curve {
            name: format!("σ{}({prefix})", j + 1),
            csv: format!("{csv}_sigma_{}_db", j + 1),
            tone: Tone::Series(k0 + j),
            dash,
            y: sig.iter().map(|s| to_db(s[j])).collect(),
        })
        .collect()
}

fn log_plot(omega: &[f64], panels: Vec<LinePanel>) -> FigureData {
    FigureData::single(Part::Lines(LinePlot {
        x: Quantity::omega(),
        x_scale: Scale::Log10,
        x_range_hint: Some((omega[0], omega[omega.len() - 1])),
        xs: omega.to_vec(),
        panels,
        timeline: Timeline::None,
    }))
}

fn db_panel(name: &str, title: &str, label: &str, unit: &str) -> LinePanel {
    let mut p = LinePanel::new(name, title, Quantity::new(label, unit, "db"));
    p.y_step_hint = Some(20.0);
    p
}

// ---------------------------------------------------------------- Fig. 6-1

fn loop_json(l: &LoopBode) -> Value {
    json!({
        "gain_crossovers": l.gain_crossovers, "phase_crossovers": l.phase_crossovers,
        "phase_margin_deg": l.phase_margin_deg,
        "gain_margin_db": l.gain_margin_db.map_or(json!("infinite"), |g| json!(g)),
        "phase_range_deg": [l.phase_range_deg.0, l.phase_range_deg.1],
    })
}

/// The one-axis model of a baseline loop: the report's group of modes on the axis' own
/// torque → rotation channel (with the design's isolator damping), or a user's SISO model.
pub fn baseline_axis_model(lm: &SourcedModel, report: bool, group: &str, k: usize) -> Result<ModalModel, ControlError> {
    if report {
        let ids = lm.model.group(group).map(|g| g.modes.clone()).unwrap_or_default();
        Ok(lm
            .model
            .with_modes(&ids)
            .siso(k, k)
            .with_isolator_zeta(DESIGN_ISOLATOR_ZETA))
    } else if lm.model.n_inputs() != 1 || lm.model.n_outputs() != 1 {
        Err(ControlError::InvalidModel(format!(
            "needs a SISO model (one axis), got {}×{}",
            lm.model.n_outputs(),
            lm.model.n_inputs()
        )))
    } else {
        Ok(lm.model.clone())
    }
}

/// Fig. 6-1: the rate loop k·G_rate and the lead–lag 1e7(s+1)/(s+100) on attitude.
pub fn baseline_loop(
    reproduces: &str,
    caption: &str,
    source: &str,
    model: &ModalModel,
    gain: f64,
) -> Result<FigureStudy<ControlRecord>, ControlError> {
    let omega = log_grid_with_modes(model, OMEGA.0, OMEGA.1, N_GRID);
    let pos = ModalPlant::new(&model.with_output_kind(OutputKind::Position));
    let rate = ModalPlant::new(&model.with_output_kind(OutputKind::Rate));
    let kr = SsTransfer::new(&static_gain(gain, 1))?;
    let kl = SsTransfer::new(&lead_lag(1e7, 1.0, 100.0, 1)?)?;
    let one = SsTransfer::new(&static_gain(1.0, 1))?;
    let lr = siso_loop(&rate, &kr, &omega)?;
    let ll = siso_loop(&pos, &kl, &omega)?;
    let g = siso_loop(&pos, &one, &omega)?;
    let mut mag = db_panel("magnitude", "loop transmission |L(jω)|", "|L|", "dB");
    mag.curves = vec![
        Curve::series(
            0,
            format!("rate feedback: {gain:e}·G_rate"),
            "rate_loop_db",
            lr.magnitude_db.clone(),
        ),
        Curve::series(
            1,
            "lead-lag 1e7(s+1)/(s+100) on attitude",
            "lead_lag_loop_db",
            ll.magnitude_db.clone(),
        ),
        Curve::reference(0, "0 dB", "zero_db", vec![0.0; omega.len()]),
    ];
    mag.marks = mode_marks(model, &omega, &lr.magnitude_db, "|L| (dB)");
    let plo = lr.phase_deg.iter().chain(&ll.phase_deg).cloned().fold(-90.0, f64::min);
    let phi = lr.phase_deg.iter().chain(&ll.phase_deg).cloned().fold(90.0, f64::max);
    let mut phase = LinePanel::new("phase", "phase of L(jω)", Quantity::new("phase of L", "deg", "deg"));
    phase.y_range_hint = Some(((plo / 45.0).floor() * 45.0, (phi / 45.0).ceil() * 45.0));
    phase.y_step_hint = Some(45.0);
    phase.curves = vec![
        Curve::series(0, "rate loop phase", "rate_loop_phase_deg", lr.phase_deg.clone()),
        Curve::series(
            1,
            "lead-lag loop phase",
            "lead_lag_loop_phase_deg",
            ll.phase_deg.clone(),
        ),
        Curve::reference(1, "+90°", "plus_90_deg", vec![90.0; omega.len()]),
        Curve::reference(1, "−90°", "minus_90_deg", vec![-90.0; omega.len()]),
    ];
    let about = format!(
        "{}\n**Rate loop:** phase {:.1}°..{:.1}° (positive real), {} gain crossovers, phase margin {}, gain margin {}. **Lead–lag loop:** phase {:.1}°..{:.1}°, phase margin {}, gain margin {}.\n",
        describe(
            reproduces,
            &format!(
                "loop transmissions of the axis (modes {:?}, torque → rotation at node 44, ILAS): rate feedback k = {gain:e} and the lead–lag alternative K(s) = 10⁷(s+1)/(s+100) on attitude; 0 dB and ±90° reference lines dashed.",
                model.modes.iter().map(|m| m.id).collect::<Vec<_>>()
            ),
            None
        ),
        lr.phase_range_deg.0,
        lr.phase_range_deg.1,
        lr.gain_crossovers.len(),
        lr.phase_margin_deg.map_or("—".into(), |p| format!("{p:.1}°")),
        lr.gain_margin_db.map_or("∞".into(), |g| format!("{g:.1} dB")),
        ll.phase_range_deg.0,
        ll.phase_range_deg.1,
        ll.phase_margin_deg.map_or("—".into(), |p| format!("{p:.1}°")),
        ll.gain_margin_db.map_or("∞".into(), |g| format!("{g:.1} dB")),
    );
    let mut extra = serde_json::Map::new();
    extra.insert("inputs".into(), json!({"model": {"name": model.name, "source": source, "modes": model.modes.iter().map(|m| m.id).collect::<Vec<_>>()}, "rate_gain": gain, "lead_lag": "1e7 (s+1)/(s+100)", "isolator_zeta": DESIGN_ISOLATOR_ZETA}));
    Ok(FigureStudy {
        caption: caption.into(),
        about_md: about,
        record: ControlRecord {
            inputs: extra.remove("inputs").unwrap_or(Value::Null),
            headline: json!({"rate_loop": loop_json(&lr), "lead_lag_loop": loop_json(&ll), "position_plant_phase_range_deg": [g.phase_range_deg.0, g.phase_range_deg.1]}),
            comparison: json!([
                {"report": "favorable phase characteristics of these loops (-90 deg < phi < 90 deg)", "acoss_rate_loop_phase_range_deg": [lr.phase_range_deg.0, lr.phase_range_deg.1]},
                {"report": "theoretical stability margins of ±∞ dB gain margin and ±90 deg phase margin", "acoss_gain_margin": lr.gain_margin_db.map_or(json!("infinite"), |g| json!(g)), "acoss_phase_margin_deg": lr.phase_margin_deg},
            ]),
            differs_from_report: super::differs_field(reproduces, DIFFERS),
            extra,
        },
        figure: log_plot(&omega, vec![mag, phase]),
    })
}

// ---------------------------------------------------------------- σ figures

/// Which singular-value view of the design (the report's figure).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LqgView {
    /// Fig. 6-5: σ(G_t) of the truth.
    Truth,
    /// Fig. 6-6: σ(Ĝ) of the ROM, σ_max of the truth dashed.
    Rom,
    /// Fig. 6-7: σ(Ĝ⁻¹G − I).
    Perturbation,
    /// Fig. 6-8: the target loop H(sI − A)⁻¹B.
    Target,
    /// Fig. 6-9: the LQ loop.
    Lq,
    /// Fig. 6-10: the LQG loop with the LQ loop.
    Lqg,
    /// Fig. 6-11: Fig. 6-10 on a finer, wider grid.
    LqgWide,
    /// Fig. 6-17: σ(K).
    Compensator,
    /// Fig. 6-18: σ(I + KG).
    ReturnDifference,
    /// Fig. 6-19: σ(I + (KĜ)⁻¹) against σ_max(L).
    InverseReturnDifference,
}

/// σ of a transfer matrix over a grid, every singular value.
fn sigma_of(t: &dyn Transfer, omega: &[f64]) -> Vec<Vec<f64>> {
    let (p, m) = (t.n_outputs(), t.n_inputs());
    omega
        .iter()
        .map(|&w| crate::linalg::svd_small::singular_values(&t.eval(c64::new(0.0, w)), p, m))
        .collect()
}

fn report_statement(v: LqgView) -> &'static str {
    match v {
        LqgView::Perturbation => {
            "report: σ(L) less than 1 for frequencies less than the desired bandwidth of 30 r/s; larger than 1 past 40 r/s due to truncation"
        }
        LqgView::Target => "report: the minimum singular value is less than 1 below the desired bandwidth",
        LqgView::Lq => "report: approximately the same as the desired loop below 30 r/s, guaranteed 1/s rolloff above",
        LqgView::Lqg | LqgView::LqgWide => {
            "report: after iterating up to q = 1e9 the LQG loop has not quite reached the LQ loop"
        }
        LqgView::Compensator => "report: lead characteristic around 30 r/s, notches in the minimum singular value",
        LqgView::ReturnDifference => {
            "report: disturbance rejection for two directions below 20 r/s; the minimum singular value is below unity (nonminimum-phase plant)"
        }
        LqgView::InverseReturnDifference => {
            "report: stability guaranteed for unstructured multiplicative perturbations of less than 15% below 30 r/s; sufficient condition violated for 10 < ω < 250 r/s against the ROM's perturbation"
        }
        LqgView::Truth | LqgView::Rom => "no printed values (the report's figures are plots of an unpublished model)",
    }
}

/// Intervals of the grid where `bad[i]` holds, as `(from, to)`.
fn intervals(omega: &[f64], bad: &[bool]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start: Option<usize> = None;
    for i in 0..omega.len() {
        match (bad[i], start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push((omega[s], omega[i - 1]));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((omega[s], omega[omega.len() - 1]));
    }
    out
}

/// A singular-value figure of the advanced design.
pub fn lqg_sigma(reproduces: &str, a: &Advanced, view: LqgView) -> Result<FigureStudy<ControlRecord>, ControlError> {
    let truth = &a.truth.model;
    let omega = if view == LqgView::LqgWide {
        log_grid_with_modes(truth, 0.01, 1e4, 8000)
    } else {
        log_grid_with_modes(truth, OMEGA.0, OMEGA.1, N_GRID)
    };
    let n = omega.len();
    let ls: LoopSigmas = loop_sigmas(&a.d, &a.rom, truth, &omega)?;
    let unit = super::sigma::gain_unit(truth, 0, 0);
    let wb = a.opts.bandwidth_rad_per_s;
    let bw = Guide {
        at: wb,
        label: format!("ω_b = {wb} rad/s"),
    };
    let mut headline = json!({});
    let (caption, what, mut panel) = match view {
        LqgView::Truth => {
            let s = sigma_of(&ModalPlant::new(truth), &omega);
            let mut p = db_panel("sigma", "σ(G_t)", "σ(G_t)", &format!("dB re 1 {unit}"));
            p.curves = db_curves("G_t", "g", &s, 0, Dash::Solid);
            let top = p.curves[0].y.clone();
            p.marks = mode_marks(truth, &omega, &top, "σ₁ (dB)");
            (
                "Open-Loop Frequency Response (Singular Values of G_t): Truth",
                "singular values of the truth G_t(jω) (torques at node 44 → positions at node 11).",
                p,
            )
        }
        LqgView::Rom => {
            let top: Vec<f64> = sigma_of(&ModalPlant::new(truth), &omega)
                .iter()
                .map(|s| to_db(s[0]))
                .collect();
            let mut p = db_panel("sigma", "σ(Ĝ)", "σ(Ĝ)", &format!("dB re 1 {unit}"));
            p.curves = db_curves("Ĝ", "rom", &ls.rom, 0, Dash::Solid);
            let rom_top = p.curves[0].y.clone();
            p.curves
                .push(Curve::reference(2, "σ_max(G_t) truth", "truth_sigma_1_db", top));
            p.marks = mode_marks(&a.rom, &omega, &rom_top, "σ₁ (dB)");
            (
                "Open-Loop Frequency Response (Singular Values of Ĝ) for ROM",
                "singular values of the reduced-order model Ĝ(jω), truth σ_max dashed for comparison.",
                p,
            )
        }
        LqgView::Perturbation => {
            let l = multiplicative_perturbation(&ModalPlant::new(truth), &ModalPlant::new(&a.rom), &omega)?;
            let below: f64 = omega
                .iter()
                .zip(&l)
                .filter(|(w, _)| **w <= wb)
                .map(|(_, s)| s[0])
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max);
            let first_above = omega.iter().zip(&l).find(|(_, s)| s[0] >= 1.0).map(|(w, _)| *w);
            headline = json!({"max_sigma_l_below_bandwidth": below, "step_3_satisfied": below < 1.0, "first_frequency_sigma_l_ge_1_rad_per_s": first_above});
            let mut p = db_panel("sigma", "σ(Ĝ⁻¹G − I)", "σ(Ĝ⁻¹G − I)", "dB");
            p.curves = db_curves("L", "l", &l, 0, Dash::Solid);
            p.curves
                .push(Curve::reference(0, "0 dB (σ = 1)", "zero_db", vec![0.0; n]));
            p.x_guides.push(bw);
            (
                "Singular Values of the Multiplicative Perturbation Implied by the ROM",
                "σ(L) of L = Ĝ⁻¹G − I: below 0 dB (σ_max < 1) below the desired bandwidth is Step 3's requirement.",
                p,
            )
        }
        LqgView::Target => {
            let mut p = db_panel("sigma", "σ(HΦB)", "σ(HΦB)", "dB");
            p.curves = db_curves("HΦB", "target", &ls.target, 0, Dash::Solid);
            p.curves.push(Curve::reference(0, "0 dB", "zero_db", vec![0.0; n]));
            p.x_guides.push(bw);
            (
                "Singular Values of H(jωI − A)⁻¹B",
                "the target loop H(sI − A)⁻¹B with H = hC, h = 1/σ_max[C(jω_bI − A)⁻¹B].",
                p,
            )
        }
        LqgView::Lq => {
            let mut p = db_panel("sigma", "σ(K_cΦB)", "σ(K_cΦB)", "dB");
            p.curves = db_curves("K_cΦB", "lq", &ls.lq, 0, Dash::Solid);
            p.curves.push(Curve::reference(
                1,
                "σ_max(HΦB) target",
                "target_sigma_1_db",
                ls.target.iter().map(|s| to_db(s[0])).collect(),
            ));
            p.curves.push(Curve::reference(0, "0 dB", "zero_db", vec![0.0; n]));
            p.x_guides.push(bw);
            (
                "Singular Values of Full-State Feedback Loop LQ Design",
                "the LQ loop K_c(sI − A)⁻¹B, with the target loop σ_max dashed: the same below ω_b, 1/s roll-off above.",
                p,
            )
        }
        LqgView::Lqg | LqgView::LqgWide => {
            let step = &a.d.steps[a.d.design_index];
            headline = json!({"q": step.q, "gap_sigma_max_db": step.gap_sigma_max_db, "gap_all_db": step.gap_all_db, "gap_band_rad_per_s": [a.opts.gap_band_rad_per_s.0, a.opts.gap_band_rad_per_s.1]});
            let mut p = db_panel("sigma", "σ(KĜ)", "σ(KĜ)", "dB");
            p.curves = db_curves("KĜ", "lqg", &ls.lqg, 0, Dash::Solid);
            p.curves.extend(
                db_curves("K_cΦB", "lq", &ls.lq, 0, Dash::Dashed)
                    .into_iter()
                    .map(|mut s| {
                        s.name = format!("{} LQ", s.name);
                        s
                    }),
            );
            p.curves.push(Curve::reference(0, "0 dB", "zero_db", vec![0.0; n]));
            p.x_guides.push(bw);
            (
                if view == LqgView::LqgWide {
                    "Singular Values of LQG Loop (final design, finer resolution, larger range)"
                } else {
                    "Singular Values of LQG Loop KĜ and of the LQ Loop"
                },
                "the LQG loop K(s)Ĝ(s) (broken at the plant input) of the final design, with the LQ loop dashed: recovery closes the gap where Ĝ is minimum phase.",
                p,
            )
        }
        LqgView::Compensator => {
            let mut p = db_panel(
                "sigma",
                "σ(K)",
                "σ(K)",
                &format!("dB re 1 ({})/({})", truth.inputs[0].unit, truth.outputs[0].unit),
            );
            p.curves = db_curves("K", "k", &ls.compensator, 0, Dash::Solid);
            (
                "Singular Values of the Compensator Matrix Transfer Function",
                "σ(K(jω)) of K(s) = K_c(sI − A + BK_c + K_fC)⁻¹K_f: lead around crossover, notches at the ROM's lightly damped zeros.",
                p,
            )
        }
        LqgView::ReturnDifference => {
            let below: Vec<(f64, f64)> = omega
                .iter()
                .zip(&ls.return_difference)
                .filter(|(w, _)| **w <= 20.0)
                .map(|(w, s)| (*w, *s.last().unwrap_or(&f64::NAN)))
                .collect();
            let amplifies = below.iter().filter(|x| x.1 < 1.0).count();
            headline = json!({"fraction_below_20_rad_per_s_with_sigma_min_lt_1": amplifies as f64 / below.len().max(1) as f64});
            let mut p = db_panel("sigma", "σ(I + KG)", "σ(I + KG)", "dB");
            p.curves = db_curves("I + KG", "rd", &ls.return_difference, 0, Dash::Solid);
            p.curves.push(Curve::reference(0, "0 dB", "zero_db", vec![0.0; n]));
            (
                "Singular Values of the Return Difference I + KG",
                "σ(I + K(jω)G(jω)) with the 21-mode truth G: above 0 dB feedback attenuates, below it amplifies disturbances in that direction.",
                p,
            )
        }
        LqgView::InverseReturnDifference => {
            let l = multiplicative_perturbation(&ModalPlant::new(truth), &ModalPlant::new(&a.rom), &omega)?;
            let smin = |s: &Vec<f64>| *s.last().unwrap_or(&f64::NAN);
            let margin = omega
                .iter()
                .zip(&ls.inverse_return_difference)
                .filter(|(w, _)| **w <= wb)
                .map(|(_, s)| smin(s))
                .filter(|v| v.is_finite())
                .fold(f64::INFINITY, f64::min);
            let bad: Vec<bool> = ls
                .inverse_return_difference
                .iter()
                .zip(&l)
                .map(|(s, lv)| lv[0] > smin(s))
                .collect();
            let violated: Vec<f64> = omega.iter().zip(&bad).filter(|(_, b)| **b).map(|(w, _)| *w).collect();
            headline = json!({
                "unstructured_margin_below_bandwidth": margin,
                "sufficient_condition_violated_between_rad_per_s": if violated.is_empty() { Value::Null } else { json!([violated[0], violated[violated.len() - 1]]) },
            });
            let mut p = db_panel("sigma", "σ(I + (KĜ)⁻¹) and σ_max(L)", "σ", "dB");
            p.curves = db_curves("I + (KĜ)⁻¹", "ird", &ls.inverse_return_difference, 0, Dash::Solid);
            p.curves.push(Curve::reference(
                1,
                "σ_max(L) (Fig. 6-7)",
                "sigma_l_1_db",
                l.iter().map(|s| to_db(s[0])).collect(),
            ));
            p.curves.push(Curve::reference(0, "0 dB", "zero_db", vec![0.0; n]));
            p.x_guides.push(bw);
            p.x_bands = intervals(&omega, &bad)
                .into_iter()
                .map(|(from, to)| Band {
                    from,
                    to,
                    label: "σ_max(L) > σ_min: condition violated".into(),
                })
                .collect();
            (
                "Singular Values of I + (KĜ)⁻¹",
                "σ(I + (KĜ)⁻¹) against σ_max(L) of Fig. 6-7: stability is guaranteed for multiplicative perturbations with σ_max below σ_min(I + (KĜ)⁻¹); where σ_max(L) exceeds it (shaded) the sufficient condition is violated.",
                p,
            )
        }
    };
    panel.title = caption.to_string();
    let mut about = describe(reproduces, what, Some(a));
    if headline.as_object().is_some_and(|o| !o.is_empty()) {
        about.push_str("\nThe headline numbers are listed under **Results**.\n");
    }
    Ok(FigureStudy {
        caption: caption.into(),
        about_md: about,
        record: ControlRecord {
            inputs: inputs_json(a),
            headline,
            comparison: json!(report_statement(view)),
            differs_from_report: super::differs_field(reproduces, DIFFERS),
            extra: serde_json::Map::new(),
        },
        figure: log_plot(&omega, vec![panel]),
    })
}

// ---------------------------------------------------------------- pole–zero maps

/// Which pole–zero map of the design.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PzView {
    /// Fig. 6-12: open-loop poles of the truth.
    OpenLoopPoles,
    /// Fig. 6-13: transmission zeros of the truth and the ROM.
    Zeros,
    /// Fig. 6-14: regulator poles λ(A − BK_c).
    RegulatorPoles,
    /// Fig. 6-15: estimator poles over the recovery sweep.
    EstimatorPoles,
}

/// The hover text of a pole or zero: `p = −0.0100 ± 1.9936j rad/s, ω_n = …, ζ = …`, with the
/// mode it belongs to when `model` has one at that frequency and damping.
pub fn pz_hover(kind: &str, z: c64, model: Option<&ModalModel>) -> String {
    let wn = z.norm();
    let zeta = if wn > 0.0 { -z.re / wn } else { 0.0 };
    let sign = if z.im < 0.0 { "−" } else { "+" };
    let mut s = format!(
        "{kind} = {} {sign} {}j rad/s, ω_n = {} rad/s, ζ = {}",
        short(z.re, 4),
        short(z.im.abs(), 6),
        short(wn, 5),
        short(zeta, 3)
    );
    if let Some(md) = model.and_then(|m| {
        m.modes
            .iter()
            .find(|md| (md.omega_rad_per_s - wn).abs() <= 1e-6 * wn.max(1e-12) && (md.zeta - zeta).abs() <= 1e-6)
    }) {
        s.push_str(&format!(", mode {}", md.id));
    }
    s
}

pub(crate) fn set(
    name: &str,
    csv: &str,
    v: &[c64],
    glyph: Glyph,
    tone: Tone,
    kind: &str,
    model: Option<&ModalModel>,
) -> PointSet {
    PointSet {
        name: name.into(),
        csv: csv.into(),
        glyph,
        tone,
        points: v
            .iter()
            .map(|z| PlanePoint {
                x: z.re,
                y: z.im,
                hover: pz_hover(kind, *z, model),
            })
            .collect(),
    }
}

/// A view window covering the points with |s| ≤ `r_max` (the report plots "a subset …
/// with smallest magnitude"), the imaginary axis always included.
pub(crate) fn window(sets: &[&[c64]], r_max: f64) -> ((f64, f64), (f64, f64)) {
    let all: Vec<c64> = sets
        .iter()
        .flat_map(|s| s.iter())
        .copied()
        .filter(|z| z.norm() <= r_max && z.re.is_finite())
        .collect();
    let (mut x0, mut x1, mut y1) = (0.0f64, 0.0f64, 1.0f64);
    for z in &all {
        x0 = x0.min(z.re);
        x1 = x1.max(z.re);
        y1 = y1.max(z.im.abs());
    }
    let span = (x1 - x0).max(0.05 * y1).max(1e-3);
    let pad = 0.08 * span;
    ((x0 - pad, x1 + pad.max(0.02 * span)), (-1.05 * y1, 1.05 * y1))
}

/// The s-plane panel of the pole–zero maps: Re s and Im s in rad/s at equal scales,
/// point sets only, in the window `(Re range, Im range)`.
pub(crate) fn s_plane_panel(
    title: &str,
    sets: Vec<PointSet>,
    window: ((f64, f64), (f64, f64)),
    animation: Option<crate::plot::Animation>,
) -> PlanePanel {
    let (x, y) = s_axes();
    PlanePanel {
        name: "splane".into(),
        title: title.into(),
        x,
        y,
        equal_aspect: true,
        window_hint: Some(window),
        curves: vec![],
        sets,
        marks: vec![],
        animation,
    }
}

/// The s-plane quantities.
pub(crate) fn s_axes() -> (Quantity, Quantity) {
    (
        Quantity::new("Re s", "1/s", "re_per_s"),
        Quantity::new("Im s", "rad/s", "im_rad_per_s"),
    )
}

/// Caption, prose, point sets, animation, headline and the sets that frame the window.
type PzParts = (
    &'static str,
    &'static str,
    Vec<PointSet>,
    Option<Animation>,
    Value,
    Vec<Vec<c64>>,
);

/// A pole–zero map of the design.
pub fn pz_map(reproduces: &str, a: &Advanced, view: PzView) -> Result<FigureStudy<ControlRecord>, ControlError> {
    let truth = &a.truth.model;
    let tss = StateSpace::from_modal(truth);
    let (caption, what, sets, animation, headline, windows): PzParts = match view {
        PzView::OpenLoopPoles => {
            let p = ModalPlant::new(truth).poles().to_vec();
            (
                "Open-Loop Poles",
                "open-loop poles of the truth (ζ = 0.005, all lightly damped).",
                vec![set(
                    "open-loop poles (truth)",
                    "open_loop_poles",
                    &p,
                    Glyph::Cross,
                    Tone::Series(0),
                    "p",
                    Some(truth),
                )],
                None,
                json!({"n_poles": p.len(), "max_real_part": p.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max)}),
                vec![p],
            )
        }
        PzView::Zeros => {
            let zt = invariant_zeros(&tss.a, &tss.b, &tss.c, &tss.d)
                .map_err(ControlError::from)?
                .finite;
            let rhp = |z: &[c64]| {
                z.iter()
                    .filter(|x| x.re > 0.0)
                    .map(|x| json!([x.re, x.im, x.norm()]))
                    .collect::<Vec<_>>()
            };
            let headline = json!({"truth_zeros": zt.len(), "rom_zeros": a.d.rom_zeros.len(), "truth_rhp_zeros_re_im_abs": rhp(&zt), "rom_rhp_zeros_re_im_abs": rhp(&a.d.rom_zeros)});
            (
                "Open-Loop Transmission Zeros of the Plant with Smallest Magnitude",
                "finite transmission zeros det[sI − A, B; −C, 0] = 0 of the truth (blue rings) and of the ROM (orange rings); the right-half-plane ones limit performance.",
                vec![
                    set(
                        "zeros of the truth",
                        "truth_zeros",
                        &zt,
                        Glyph::Ring,
                        Tone::Series(0),
                        "z",
                        None,
                    ),
                    set(
                        "zeros of the ROM",
                        "rom_zeros",
                        &a.d.rom_zeros,
                        Glyph::Ring,
                        Tone::Series(1),
                        "z",
                        None,
                    ),
                ],
                None,
                headline,
                vec![zt.clone(), a.d.rom_zeros.clone()],
            )
        }
        PzView::RegulatorPoles => (
            "Regulator Closed-Loop Poles λ(A − BK_c) (ROM)",
            "closed-loop poles of the LQ regulator on the ROM, with the open-loop ROM poles.",
            vec![
                set(
                    "regulator poles",
                    "regulator_poles",
                    &a.d.regulator_poles,
                    Glyph::Cross,
                    Tone::Alert,
                    "λ",
                    None,
                ),
                set(
                    "open-loop ROM poles",
                    "rom_poles",
                    &a.d.rom_poles,
                    Glyph::Cross,
                    Tone::Series(7),
                    "p",
                    Some(&a.rom),
                ),
            ],
            None,
            json!({"max_real_part": a.d.regulator_poles.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max)}),
            vec![a.d.regulator_poles.clone(), a.d.rom_poles.clone()],
        ),
        PzView::EstimatorPoles => {
            let mirror: Vec<c64> =
                a.d.rom_zeros
                    .iter()
                    .filter(|z| z.re > 0.0)
                    .map(|z| c64::new(-z.re, z.im))
                    .collect();
            let history: Vec<c64> =
                a.d.steps
                    .iter()
                    .flat_map(|s| s.estimator_poles.iter().copied())
                    .collect();
            let frames =
                a.d.steps
                    .iter()
                    .map(|s| AnimFrame {
                        // The timeline counts log₁₀ q (tenths), so the time panel reads q.
                        index: (10.0 * s.q.log10()).round() as i64,
                        label: format!("q = {}", short(s.q, 2)),
                        sets: vec![set(
                            "estimator poles at this q",
                            "estimator_poles",
                            &s.estimator_poles,
                            Glyph::Cross,
                            Tone::Alert,
                            "λ",
                            None,
                        )],
                    })
                    .collect();
            let d = &a.d.steps[a.d.design_index];
            (
                "Estimator Closed-Loop Poles λ(A − K_fC) (ROM) over the Recovery Iterations",
                "estimator poles as q grows (timeline `log10_q_x10`: 10·log₁₀ q; the PNG shows the last step): they approach the ROM's transmission zeros (blue rings) or, for right-half-plane zeros, their mirror images −conj(z) (green rings); grey dots: every step.",
                vec![
                    set(
                        "estimator poles, every q",
                        "estimator_poles_all_steps",
                        &history,
                        Glyph::Dot,
                        Tone::Muted,
                        "λ",
                        None,
                    ),
                    set(
                        "ROM zeros",
                        "rom_zeros",
                        &a.d.rom_zeros,
                        Glyph::Ring,
                        Tone::Series(0),
                        "z",
                        None,
                    ),
                    set(
                        "mirror images of RHP zeros",
                        "rom_rhp_zero_mirrors",
                        &mirror,
                        Glyph::Ring,
                        Tone::Series(2),
                        "−conj(z)",
                        None,
                    ),
                ],
                Some(Animation {
                    timeline: "log10_q_x10".into(),
                    meaning: "10·log₁₀ q of the recovery step".into(),
                    frames,
                }),
                json!({"q_design": d.q, "zero_match_rel_at_design": d.zero_match_rel, "zero_match_rel_last": a.d.steps.last().map(|s| s.zero_match_rel), "q_last": a.d.steps.last().map(|s| s.q),
                           "zero_match_rel_per_step": a.d.steps.iter().map(|s| json!([s.q, s.zero_match_rel])).collect::<Vec<_>>()}),
                // The window follows the zeros and the poles near them, not the far
                // (Butterworth) ones.
                vec![a.d.rom_zeros.clone(), mirror.clone()],
            )
        }
    };
    let refs: Vec<&[c64]> = windows.iter().map(|v| v.as_slice()).collect();
    let (xr, yr) = window(&refs, 120.0);
    let raw: Vec<c64> = sets
        .iter()
        .flat_map(|s| s.points.iter().map(|p| c64::new(p.x, p.y)))
        .collect();
    let outside = raw
        .iter()
        .filter(|z| z.re < xr.0 || z.re > xr.1 || z.im < yr.0 || z.im > yr.1)
        .count();
    let mut about = describe(reproduces, what, Some(a));
    about.push_str(&format!(
        "\nView: Re s from {} to {}, Im s from {} to {} (equal scales; the window widens to fill the panel); {outside} points outside, listed in the CSV and the Data tab. Hover a pole or zero for its value, natural frequency and damping.\n",
        short(xr.0, 3),
        short(xr.1, 3),
        short(yr.0, 3),
        short(yr.1, 3)
    ));
    let panel = s_plane_panel(caption, sets, (xr, yr), animation);
    Ok(FigureStudy {
        caption: caption.into(),
        about_md: about,
        record: ControlRecord {
            inputs: inputs_json(a),
            headline,
            comparison: json!(match view {
                PzView::OpenLoopPoles =>
                    "report: flexible modes lightly damped (ζ = 0.005) except six isolator modes (ζ = 0.7); four poles at the origin not shown",
                PzView::Zeros =>
                    "report: the zeros of interest are in the right half-plane; nonminimum-phase zeros of magnitude about 10 and 30 r/s",
                PzView::RegulatorPoles => "report: all stable, as the LQG design guarantees",
                PzView::EstimatorPoles =>
                    "report: the estimator poles approach the transmission zeros as q → ∞, or their left half-plane mirror images for nonminimum-phase zeros",
            }),
            differs_from_report: super::differs_field(reproduces, DIFFERS),
            extra: serde_json::Map::new(),
        },
        figure: FigureData::single(Part::Plane(panel)),
    })
}

// ---------------------------------------------------------------- Nyquist

/// The log-compressed radial map z ↦ log₁₀(1 + |z|)·z/|z|: the origin stays put, |z| = 1
/// goes to radius 0.30, every decade beyond adds about 1.
fn compress(z: c64) -> (f64, f64) {
    let r = z.norm();
    if r == 0.0 {
        return (0.0, 0.0);
    }
    let k = (1.0 + r).log10() / r;
    (z.re * k, z.im * k)
}

/// A loop under test: plant, compensator, what it is.
#[derive(Debug, Clone)]
pub struct LoopUnderTest {
    /// Plant.
    pub plant: ModalModel,
    /// Where the plant came from.
    pub source: String,
    /// Compensator (u = −Ky).
    pub comp: StateSpace,
    /// One line on what the loop is.
    pub what: String,
    /// The inputs part of the record.
    pub inputs: Value,
}

/// The compensator scaled by k (C and D).
pub fn scaled(comp: &StateSpace, k: f64) -> StateSpace {
    StateSpace {
        c: &comp.c * k,
        d: &comp.d * k,
        ..comp.clone()
    }
}

/// The Section 6 compensator on the truth, optionally scaled.
pub fn advanced_loop(a: &Advanced, scale: f64) -> Result<LoopUnderTest, ControlError> {
    let comp = scaled(&a.d.compensator()?, scale);
    Ok(LoopUnderTest {
        what: format!(
            "the LQG compensator ({} states, q = {}) on the {}-mode truth{}",
            comp.n_states(),
            short(a.d.steps[a.d.design_index].q, 3),
            a.truth.model.n_modes(),
            if scale != 1.0 {
                format!(", scaled by {scale}")
            } else {
                String::new()
            }
        ),
        inputs: inputs_json(a),
        plant: a.truth.model.clone(),
        source: a.truth.source.clone(),
        comp,
    })
}

/// The baseline loop: rate feedback kI on rate sensors, or the lead–lag on attitude.
pub fn baseline_nyquist_loop(
    lm: &SourcedModel,
    gain: f64,
    lead_lag_loop: bool,
    scale: f64,
) -> Result<LoopUnderTest, ControlError> {
    if lm.model.n_inputs() != lm.model.n_outputs() {
        return Err(ControlError::InvalidModel(format!(
            "rate feedback K = kI needs as many inputs as outputs, got {}×{}",
            lm.model.n_outputs(),
            lm.model.n_inputs()
        )));
    }
    let n = lm.model.n_inputs();
    let (plant, comp, what) = if lead_lag_loop {
        (
            lm.model.with_output_kind(OutputKind::Position),
            scaled(&lead_lag(1e7, 1.0, 100.0, n)?, scale),
            format!(
                "the lead–lag K = {:e}·(s+1)/(s+100)·I on attitude, all {} modes",
                1e7 * scale,
                lm.model.n_modes()
            ),
        )
    } else {
        (
            lm.model.with_output_kind(OutputKind::Rate),
            static_gain(gain * scale, n),
            format!(
                "rate feedback K = {:e}·I on rate sensors, all {} modes (isolator ζ as in the model)",
                gain * scale,
                lm.model.n_modes()
            ),
        )
    };
    Ok(LoopUnderTest {
        what,
        inputs: json!({"truth": {"name": plant.name, "source": lm.source, "n_modes": plant.n_modes()}, "loop": if lead_lag_loop { "LeadLag" } else { "Rate" }, "rate_gain": gain, "gain_scale": scale}),
        plant,
        source: lm.source.clone(),
        comp,
    })
}

fn contour_hover(c: &ContourSample) -> String {
    format!(
        "det = {} {} {}j at s = {} {} {}j (|det| = {}, {:?})",
        short(c.det.re, 5),
        if c.det.im < 0.0 { "−" } else { "+" },
        short(c.det.im.abs(), 5),
        short(c.s.re, 4),
        if c.s.im < 0.0 { "−" } else { "+" },
        short(c.s.im.abs(), 5),
        short(c.det.norm(), 4),
        c.piece
    )
}

/// The certified Nyquist test on det[I + KG], cross-checked with the closed-loop eigenvalues.
pub fn nyquist_study(reproduces: &str, lut: &LoopUnderTest) -> Result<FigureStudy<ControlRecord>, ControlError> {
    let plant = ModalPlant::new(&lut.plant);
    let kt = SsTransfer::new(&lut.comp)?;
    // A finer phase step than the default π/8 (the certification accepts any bound below
    // π): the recorded contour is then smooth enough to read.
    let opts = NyquistOptions {
        max_phase_step_rad: std::f64::consts::PI / 32.0,
        ..NyquistOptions::default()
    };
    let r = nyquist(&plant, &kt, &opts)?;
    let e = closed_loop_eigen(&StateSpace::from_modal(&lut.plant), &lut.comp)?;
    let verdict = |s: bool| if s { "stable" } else { "unstable" };
    let eig_verdict = if e.unstable > 0 {
        "unstable"
    } else if e.marginal > 0 {
        "marginal"
    } else {
        "stable"
    };
    let caption = "Image of the Nyquist D Contour by det[I + KG]";
    let figure = nyquist_figure(&r, &e, lut);
    let about = nyquist_about(reproduces, &r, &e, lut);
    let mut extra = serde_json::Map::new();
    extra.insert("encirclements".into(), json!(r.encirclements));
    extra.insert("open_loop_unstable_poles".into(), json!(r.open_loop_unstable_poles));
    extra.insert("nyquist_verdict".into(), json!(verdict(r.stable)));
    extra.insert("eigenvalue_verdict".into(), json!(eig_verdict));
    extra.insert("max_closed_loop_real_part".into(), json!(e.max_real_part));
    extra.insert("min_abs_det".into(), json!({"value": r.min_abs_det, "omega_rad_per_s": r.min_abs_det_omega_rad_per_s, "s": [r.min_abs_det_s.0, r.min_abs_det_s.1]}));
    extra.insert("samples".into(), json!(r.samples));
    Ok(FigureStudy {
        caption: caption.into(),
        about_md: about,
        record: ControlRecord {
            inputs: lut.inputs.clone(),
            headline: json!({
                "closed_loop_unstable_poles_nyquist": r.closed_loop_unstable_poles, "closed_loop_unstable_poles_eigenvalues": e.unstable,
                "closed_loop_marginal_eigenvalues": e.marginal,
                "verdicts_agree": r.closed_loop_unstable_poles == e.unstable as i64 && (e.marginal > 0 || r.stable == e.stable),
                "note_marginal": if e.marginal > 0 { json!("closed-loop eigenvalues on the imaginary axis (e.g. a rigid-body position that rate feedback leaves unobservable) cancel in det[I + KG]: no transfer-function test sees them") } else { Value::Null },
                "turns_axis": r.turns_axis, "turns_indentations": r.turns_indentations, "turns_arc": r.turns_arc,
                "arc_radius": r.radius, "indentations_omega_eps": r.indentations, "closed_loop_states": e.n_states, "compensator_states": lut.comp.n_states(),
            }),
            comparison: json!(
                "report (84-mode truth + 48-state compensator): one counterclockwise encirclement for j0+ < jω < ∞, two clockwise for the rigid-body indentation, no net encirclements: stable"
            ),
            differs_from_report: super::differs_field(reproduces, DIFFERS),
            extra,
        },
        figure,
    })
}

fn nyquist_about(reproduces: &str, r: &NyquistResult, e: &EigenCheck, lut: &LoopUnderTest) -> String {
    let verdict = |s: bool| if s { "stable" } else { "unstable" };
    format!(
        "{}the multivariable Nyquist test for {}.\n\n**Count:** N = {} counterclockwise encirclements of the origin (axis {:+.3}, indentations {:+.3}, arc {:+.3} turns), P = {} open-loop unstable poles of K and G ⇒ Z = P − N = {} closed-loop poles in the right half-plane: **{}**. Certified with {} evaluations of det (argument steps < π/32); |det| came closest to zero, {}, at ω = {} rad/s.\n\n**Cross-check:** the {}-state closed-loop matrix has max Re λ = {}, {} eigenvalue(s) in the right half-plane and {} on the imaginary axis: **{}**.\n\nPanels: the contour in true (Re det, Im det) near the critical region (equal scales, |det| = 1 a circle); the whole contour with radius log₁₀(1 + |det|) (a compressed map: every decade adds about 1); a linear zoom at the origin; cumulative winding and |det| along the axis. Hover a contour sample for det and s.\n{}",
        super::opening(reproduces, " in kind: ", "The test: "),
        lut.what,
        r.encirclements,
        r.turns_axis,
        r.turns_indentations,
        r.turns_arc,
        r.open_loop_unstable_poles,
        r.closed_loop_unstable_poles,
        verdict(r.stable),
        r.samples,
        short(r.min_abs_det, 4),
        short(r.min_abs_det_omega_rad_per_s, 5),
        e.n_states,
        short(e.max_real_part, 4),
        e.unstable,
        e.marginal,
        if e.unstable > 0 {
            "unstable"
        } else if e.marginal > 0 {
            "marginal (hidden from det)"
        } else {
            "stable"
        },
        super::differs_md(reproduces, DIFFERS),
    )
}

/// Decimates hover texts along a contour to about `n` (every sample stays in the CSV).
fn sparse_hover(samples: &[ContourSample], n: usize) -> Vec<String> {
    let stride = samples.len().div_ceil(n.max(1)).max(1);
    samples
        .iter()
        .enumerate()
        .map(|(i, c)| {
            if i % stride == 0 {
                contour_hover(c)
            } else {
                String::new()
            }
        })
        .collect()
}

fn nyquist_figure(r: &NyquistResult, _e: &EigenCheck, lut: &LoopUnderTest) -> FigureData {
    let _ = lut;
    let circle = |rad: f64| -> Vec<(f64, f64)> {
        (0..=128)
            .map(|k| {
                let t = k as f64 / 128.0 * std::f64::consts::TAU;
                (rad * t.cos(), rad * t.sin())
            })
            .collect()
    };
    let origin = PointSet {
        name: "origin (critical point of det)".into(),
        csv: "origin".into(),
        glyph: Glyph::Cross,
        tone: Tone::Ink,
        points: vec![PlanePoint {
            x: 0.0,
            y: 0.0,
            hover: "det = 0".into(),
        }],
    };
    let closest_det = r
        .upper
        .iter()
        .min_by(|a, b| a.det.norm().total_cmp(&b.det.norm()))
        .copied();
    let closest = |x: f64, y: f64| PointSet {
        name: format!(
            "closest: |det| = {} at ω = {} rad/s",
            short(r.min_abs_det, 3),
            short(r.min_abs_det_omega_rad_per_s, 4)
        ),
        csv: "closest".into(),
        glyph: Glyph::Ring,
        tone: Tone::Alert,
        points: vec![PlanePoint {
            x,
            y,
            hover: closest_det.map_or(String::new(), |c| contour_hover(&c)),
        }],
    };
    let halves = |f: &dyn Fn(c64) -> (f64, f64), suffix: &str, hover: bool| -> Vec<PlaneCurve> {
        let up: Vec<(f64, f64)> = r.upper.iter().map(|c| f(c.det)).collect();
        let low: Vec<(f64, f64)> = up.iter().rev().map(|p| (p.0, -p.1)).collect();
        vec![
            PlaneCurve {
                name: "upper half (ω: 0⁺ → ∞, then the arc)".into(),
                csv: format!("upper{suffix}"),
                tone: Tone::Series(0),
                dash: Dash::Solid,
                points: up,
                hover: if hover { sparse_hover(&r.upper, 1500) } else { vec![] },
            },
            PlaneCurve {
                name: "lower half (mirror image)".into(),
                csv: format!("lower{suffix}"),
                tone: Tone::Series(0),
                dash: Dash::Dashed,
                points: low,
                hover: vec![],
            },
        ]
    };
    // 1) True coordinates around the critical region: |det| ≤ a few.
    let reach = r
        .upper
        .iter()
        .map(|c| c.det.norm())
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let rt = reach.clamp(1.5, 3.0);
    let mut true_curves = halves(&|z| (z.re, z.im), "_true", true);
    true_curves.push(PlaneCurve {
        name: "|det| = 1".into(),
        csv: "unit_circle_true".into(),
        tone: Tone::Reference(2),
        dash: Dash::Dotted,
        points: circle(1.0),
        hover: vec![],
    });
    let true_panel = PlanePanel {
        name: "contour_true".into(),
        title: "det[I + KG] near the origin (true coordinates)".into(),
        x: Quantity::new("Re det", "", "re_det"),
        y: Quantity::new("Im det", "", "im_det"),
        equal_aspect: true,
        window_hint: Some(((-rt, rt), (-rt, rt))),
        curves: true_curves,
        sets: vec![
            origin.clone(),
            closest(
                closest_det.map_or(0.0, |c| c.det.re),
                closest_det.map_or(0.0, |c| c.det.im),
            ),
        ],
        marks: vec![],
        animation: None,
    };
    // 2) The whole contour, log-compressed.
    let up_c: Vec<(f64, f64)> = r.upper.iter().map(|c| compress(c.det)).collect();
    let rmax = up_c.iter().map(|p| p.0.hypot(p.1)).fold(0.5, f64::max) * 1.08;
    let mut full_curves = halves(&compress, "", false);
    full_curves.push(PlaneCurve {
        name: "|det| = 1".into(),
        csv: "unit_circle".into(),
        tone: Tone::Reference(2),
        dash: Dash::Dotted,
        points: circle(2f64.log10()),
        hover: vec![],
    });
    let full = PlanePanel {
        name: "contour".into(),
        title: "the whole contour, radius log₁₀(1 + |det|)".into(),
        x: Quantity::new("Re det, log-compressed", "", "re_compressed"),
        y: Quantity::new("Im det, log-compressed", "", "im_compressed"),
        equal_aspect: true,
        window_hint: Some(((-rmax, rmax), (-rmax, rmax))),
        curves: full_curves,
        sets: vec![origin.clone()],
        marks: vec![],
        animation: None,
    };
    // 3) Linear zoom at the origin.
    let rz = (3.0 * r.min_abs_det).clamp(1e-12, 2.0);
    let zoom = PlanePanel {
        name: "zoom".into(),
        title: format!("zoom near the origin (|det| ≤ {})", short(rz, 3)),
        x: Quantity::new("Re det", "", "re_det"),
        y: Quantity::new("Im det", "", "im_det"),
        equal_aspect: true,
        window_hint: Some(((-rz, rz), (-rz, rz))),
        curves: halves(&|z| (z.re, z.im), "_zoom", false)
            .into_iter()
            .map(|mut c| {
                c.csv = c
                    .csv
                    .replace("upper_zoom", "zoom_upper")
                    .replace("lower_zoom", "zoom_lower");
                c.name = if c.csv == "zoom_upper" {
                    "upper half".into()
                } else {
                    "lower half".into()
                };
                c
            })
            .collect(),
        sets: vec![
            origin,
            closest(
                closest_det.map_or(0.0, |c| c.det.re),
                closest_det.map_or(0.0, |c| c.det.im),
            ),
        ],
        marks: vec![],
        animation: None,
    };
    // 4) Winding and |det| along the axis.
    let axis: Vec<&ContourSample> = r
        .upper
        .iter()
        .filter(|c| c.piece == Piece::Axis && c.s.im > 0.0)
        .collect();
    let omega: Vec<f64> = axis.iter().map(|c| c.s.im).collect();
    let mut wind = LinePanel::new(
        "winding",
        "cumulative encirclements along the upper half",
        Quantity::new("Δarg det / 2π", "turns", "turns"),
    );
    wind.curves = vec![Curve::series(
        0,
        "cumulative winding (upper half)",
        "winding_turns",
        axis.iter().map(|c| c.winding_turns).collect(),
    )];
    let mut absdet = LinePanel::new(
        "absdet",
        "|det[I + K(jω)G(jω)]|",
        Quantity::new("|det|", "dB", "abs_det_db"),
    );
    absdet.curves = vec![Curve::series(
        1,
        "|det| (dB)",
        "abs_det_db",
        axis.iter().map(|c| to_db(c.det.norm())).collect(),
    )];
    {
        let v: Vec<f64> = absdet.curves[0].y.iter().copied().filter(|x| x.is_finite()).collect();
        let lo = (v.iter().cloned().fold(f64::INFINITY, f64::min) / 20.0).floor() * 20.0;
        let hi = (v.iter().cloned().fold(f64::NEG_INFINITY, f64::max) / 20.0).ceil() * 20.0;
        if lo.is_finite() && hi.is_finite() {
            // Keep the notch: the whole range of |det| down to its minimum.
            absdet.y_range_hint = Some((lo - 10.0, hi.max(lo + 20.0) + 10.0));
            absdet.y_step_hint = Some(20.0);
        }
    }
    absdet.marks = vec![Mark {
        x: r.min_abs_det_omega_rad_per_s.max(omega.first().copied().unwrap_or(1.0)),
        y: to_db(r.min_abs_det),
        label: "min |det|".into(),
        hover: format!(
            "min |det| = {} ({} dB) at ω = {} rad/s",
            short(r.min_abs_det, 4),
            short(to_db(r.min_abs_det), 4),
            short(r.min_abs_det_omega_rad_per_s, 5)
        ),
    }];
    let lines = LinePlot {
        x: Quantity::omega(),
        x_scale: Scale::Log10,
        x_range_hint: omega.first().zip(omega.last()).map(|(a, b)| (*a, *b)),
        xs: omega,
        panels: vec![wind, absdet],
        timeline: Timeline::None,
    };
    FigureData {
        parts: vec![
            Part::Plane(true_panel),
            Part::Plane(full),
            Part::Plane(zoom),
            Part::Lines(lines),
        ],
    }
}

// ---------------------------------------------------------------- recovery table

/// The recovery iteration on q (Steps 6-8): gap, zero match, Riccati accuracy, closed-loop
/// stability on the truth by the Nyquist count and by the eigenvalues, per q.
pub fn recovery_table(a: &Advanced) -> Result<TableStudy<Value>, ControlError> {
    let plant = ModalPlant::new(&a.truth.model);
    let tss = StateSpace::from_modal(&a.truth.model);
    let header: Vec<String> = [
        "q",
        "gap_sigma_max_db",
        "gap_all_db",
        "zero_match_pct",
        "filter_rel_residual",
        "filter_condition",
        "compensator_unstable_poles",
        "nyquist_closed_loop_unstable",
        "eigen_closed_loop_unstable",
        "max_closed_loop_real_part",
        "design",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut rows = Vec::new();
    let mut recs = Vec::new();
    for (k, s) in a.d.steps.iter().enumerate() {
        let comp = a.d.compensator_at(k)?;
        let n = nyquist(&plant, &SsTransfer::new(&comp)?, &NyquistOptions::default())?;
        let e = closed_loop_eigen(&tss, &comp)?;
        rows.push(vec![
            format!("{:.3e}", s.q),
            format!("{:.2}", s.gap_sigma_max_db),
            format!("{:.2}", s.gap_all_db),
            format!("{:.2}", 100.0 * s.zero_match_rel),
            format!("{:.1e}", s.rel_residual),
            format!("{:.1e}", s.condition_estimate),
            s.compensator_unstable_poles.to_string(),
            n.closed_loop_unstable_poles.to_string(),
            e.unstable.to_string(),
            format!("{:.4e}", e.max_real_part),
            if k == a.d.design_index {
                "←".into()
            } else {
                String::new()
            },
        ]);
        recs.push(json!({"q": s.q, "step": s, "nyquist_closed_loop_unstable": n.closed_loop_unstable_poles, "eigen_closed_loop_unstable": e.unstable, "max_closed_loop_real_part": e.max_real_part}));
    }
    let title = "LQG recovery iteration on q (ACOSS-16 Section 6, Steps 6-8)".to_string();
    let first_unstable =
        a.d.steps
            .iter()
            .zip(&recs)
            .find(|(_, r)| r["eigen_closed_loop_unstable"].as_u64() != Some(0))
            .map(|(s, _)| s.q);
    let notes = format!(
        "Gap: max over {}–{} rad/s of |Δ 20log₁₀σ| between KĜ and the LQ loop K_cΦB (σ_max only, and every σ). Zero match: worst relative distance from a ROM zero (mirrored into the left half-plane) to the nearest estimator pole. Closed-loop columns: the compensator on the {}-mode truth, by the Nyquist count and by the eigenvalues. The sweep {}. The report stopped at q = 1e9 \"for numerical reasons\"; acoss reaches q = {}. First q unstable on the truth: {}.\n\n**Differs from the report:** {DIFFERS}\n",
        short(a.opts.gap_band_rad_per_s.0, 3),
        short(a.opts.gap_band_rad_per_s.1, 3),
        a.truth.model.n_modes(),
        a.d.stopped,
        short(a.d.steps.last().map_or(0.0, |s| s.q), 2),
        first_unstable.map_or("none".into(), |q| short(q, 2)),
    );
    Ok(TableStudy {
        title,
        header,
        rows,
        notes_md: notes,
        record: json!({
            "inputs": inputs_json(a),
            "rows": recs,
            "headline": {"q_reached": a.d.steps.last().map(|s| s.q), "stopped": a.d.stopped, "first_q_unstable_on_truth": first_unstable,
                "gap_sigma_max_db_first": a.d.steps.first().map(|s| s.gap_sigma_max_db), "gap_sigma_max_db_last": a.d.steps.last().map(|s| s.gap_sigma_max_db)},
            "comparison": "report: iterated up to q = 1e9; the LQG loop had not quite reached the LQ loop; numerical difficulties prevented increasing q further",
        }),
    })
}

// ---------------------------------------------------------------- (5-79)

/// (5-79a,b) for the compensator under the identification error of its ROM.
pub fn ident_stability(
    reproduces: &str,
    a: &Advanced,
    u0: f64,
    r0: f64,
    t_id: f64,
) -> Result<FigureStudy<ControlRecord>, ControlError> {
    let omega = log_grid(0.5, 200.0, 160);
    let comp = a.d.compensator()?;
    let st = identification_stability(&a.rom, &comp, u0, r0, t_id, &omega)?;
    let col = |f: &dyn Fn(&crate::ident::stability::StabilityPoint) -> f64| {
        st.points.iter().map(|p| to_db(f(p))).collect::<Vec<_>>()
    };
    let caption = "Stability under Identification Error, (5-79a,b)";
    let mut add = db_panel("additive", "(5-79a): σ_rms(KΔG) < σ_min(I + KĜ)", "σ", "dB");
    add.curves = vec![
        Curve::series(0, "σ_rms(KΔG)", "rms_k_dg_db", col(&|p| p.rms_k_dg)),
        Curve::reference(1, "σ_min(I + KĜ)", "min_i_kg_db", col(&|p| p.min_i_kg)),
    ];
    let mut mult = db_panel(
        "multiplicative",
        "(5-79b): σ_rms((KĜ)⁻¹KΔG) < σ_min(I + (KĜ)⁻¹)",
        "σ",
        "dB",
    );
    mult.curves = vec![
        Curve::series(1, "σ_rms((KĜ)⁻¹KΔG)", "rms_mult_db", col(&|p| p.rms_mult)),
        Curve::reference(1, "σ_min(I + (KĜ)⁻¹)", "min_i_kg_inv_db", col(&|p| p.min_i_kg_inv)),
    ];
    let about = format!(
        "{}\n**Identification:** exact Hessian (5-22) of the ROM's parameters, Test Signal 1, position sensors, U₀ = {u0:e}, R₀ = {r0:e}, T_ID = {t_id} s. **(5-79a)** {} (worst ratio {} at {} rad/s); **(5-79b)** {} (worst ratio {} at {} rad/s). The tests are sufficient, not necessary.\n",
        describe(
            reproduces,
            "the rms error of the identified ROM, mapped through the compensator, against the return-difference margins.",
            Some(a)
        ),
        if st.additive_ok {
            "holds at every frequency"
        } else {
            "fails"
        },
        short(st.worst_additive.0, 3),
        short(st.worst_additive.1, 4),
        if st.multiplicative_ok {
            "holds at every frequency"
        } else {
            "fails"
        },
        short(st.worst_multiplicative.0, 3),
        short(st.worst_multiplicative.1, 4),
    );
    Ok(FigureStudy {
        caption: caption.into(),
        about_md: about,
        record: ControlRecord {
            inputs: json!({"design": inputs_json(a), "u0": u0, "r0": r0, "t_id_s": t_id}),
            headline: json!({"additive_ok": st.additive_ok, "multiplicative_ok": st.multiplicative_ok, "worst_additive_ratio": st.worst_additive.0, "worst_additive_omega_rad_per_s": st.worst_additive.1,
                "worst_multiplicative_ratio": st.worst_multiplicative.0, "worst_multiplicative_omega_rad_per_s": st.worst_multiplicative.1}),
            comparison: json!(
                "report (Section 6): the compensator's notches indicate the need for very accurate identification for non-ILAS designs"
            ),
            differs_from_report: super::differs_field(reproduces, DIFFERS),
            extra: serde_json::Map::new(),
        },
        figure: log_plot(&omega, vec![add, mult]),
    })
}
