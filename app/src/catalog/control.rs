//! Loop analysis of ACOSS-16 Section 6 ("Control Design"): the baseline rate-feedback loops
//! (Fig. 6-1a..c), the eight-step LQG procedure for the advanced concept (Figs 6-5..6-11,
//! 6-17..6-19), pole–zero maps (Figs 6-12..6-15, with the recovery animation), the certified
//! Nyquist test (Fig. 6-16: `nyquist-advanced`, `nyquist-baseline`), the recovery table and
//! the stability test (5-79a,b) under identification error.

use super::{Entry, Kind, Product, Status, Table, json_header, nice_step};
use crate::context::{BaselineLoopArg, Ctx, LoadedModel};
use crate::error::BadInput;
use acoss_analyses::control::ControlError;
use acoss_analyses::control::ilas::{LoopBode, lead_lag, siso_loop, static_gain};
use acoss_analyses::control::lqg::{LqgDesign, LqgOptions, design, identification_stability, loop_sigmas};
use acoss_analyses::control::nyquist::{NyquistOptions, NyquistResult, Piece, closed_loop_eigen, nyquist};
use acoss_analyses::control::rom::{RomSelection, multiplicative_perturbation, select_rom};
use acoss_analyses::control::transfer::{ModalPlant, SsTransfer, Transfer};
use acoss_analyses::freq::{log_grid, log_grid_with_modes, to_db};
use acoss_analyses::linalg::c64;
use acoss_analyses::lti::ss::StateSpace;
use acoss_analyses::lti::zeros::invariant_zeros;
use acoss_analyses::model::{ModalModel, OutputKind};
use acoss_analyses::section3::{Intensities, TestSignal};
use acoss_viz::figure::{Axis, Dash, Figure, Marker, Panel, REFERENCE_COLORS, Series, Style, palette};
use acoss_viz::plane::{AnimFrame, Animation, Curve, Glyph, Part, PlaneFigure, PlanePanel, PointSet};
use serde_json::{Value, json};

const BASELINE: &str = "acoss2-baseline";
const ADVANCED: &str = "acoss2-advanced";
/// "Damping for isolator modes was assumed to [be] 0.005 for this design" (Section 6).
const DESIGN_ISOLATOR_ZETA: f64 = 0.005;
/// Section 6: "a control gain of k = 1 × 10⁵ in each axis".
const RATE_GAIN: f64 = 1e5;
/// Section 6 ROM: "truncating the full-order model past 100 r/s".
const ROM_CUTOFF: f64 = 100.0;
/// Relative peak-gain threshold of the ROM: with 1e-3 the ROM (10 modes) drops modes
/// 26, 29, 30, 33, 37, 38 and the q = 1e9 design is unstable on the 21-mode truth
/// (spillover); with 2e-4 (16 modes) it is stable and σ̄(L) < 1 below 30 r/s.
const ROM_TOL: f64 = 2e-4;
const OMEGA: (f64, f64) = (0.1, 1000.0);
const N_GRID: usize = 2000;

const DIFFERS: &str = "The truth here is the set of modes the report prints (the 21 advanced-concept modes of Tables 6-3/6-4, the 14 baseline modes of Tables 6-1/6-2); the 84-mode NASTRAN model with its rigid-body, isolator and higher modes is not public, so the ROM, the compensator and every number differ from the report's; the disturbance-to-LOS figures (6-2, 6-4, 6-20) cannot be made since the LOS coefficients are unpublished.";

struct Spec {
    id: &'static str,
    reproduces: &'static str,
    kind: Kind,
    note: &'static str,
}

const SPECS: &[Spec] = &[
    Spec {
        id: "fig-6-1a",
        reproduces: "ACOSS-16 Fig. 6-1a",
        kind: Kind::Figure,
        note: "published roll-axis modes; rate feedback k = 1e5 and the lead-lag 1e7(s+1)/(s+100); isolator ζ = 0.005 as the report assumed",
    },
    Spec {
        id: "fig-6-1b",
        reproduces: "ACOSS-16 Fig. 6-1b",
        kind: Kind::Figure,
        note: "as fig-6-1a, pitch axis",
    },
    Spec {
        id: "fig-6-1c",
        reproduces: "ACOSS-16 Fig. 6-1c",
        kind: Kind::Figure,
        note: "as fig-6-1a, yaw axis",
    },
    Spec {
        id: "fig-6-5",
        reproduces: "ACOSS-16 Fig. 6-5",
        kind: Kind::Figure,
        note: "truth = the 21 published advanced modes (no rigid-body modes, so no 1/s² asymptote)",
    },
    Spec {
        id: "fig-6-6",
        reproduces: "ACOSS-16 Fig. 6-6",
        kind: Kind::Figure,
        note: "ROM of the published modes: 16 modes below 100 rad/s with peak gain ≥ 2e-4 of the largest (report: 24 modes)",
    },
    Spec {
        id: "fig-6-7",
        reproduces: "ACOSS-16 Fig. 6-7",
        kind: Kind::Figure,
        note: "σ(Ĝ⁻¹G − I) of that ROM against the 21-mode truth",
    },
    Spec {
        id: "fig-6-8",
        reproduces: "ACOSS-16 Fig. 6-8",
        kind: Kind::Figure,
        note: "H = hC with σ̄ = 1 at 30 rad/s",
    },
    Spec {
        id: "fig-6-9",
        reproduces: "ACOSS-16 Fig. 6-9",
        kind: Kind::Figure,
        note: "LQ loop of the ROM design",
    },
    Spec {
        id: "fig-6-10",
        reproduces: "ACOSS-16 Fig. 6-10",
        kind: Kind::Figure,
        note: "LQG loop after recovery to q = 1e9 against the LQ loop",
    },
    Spec {
        id: "fig-6-11",
        reproduces: "ACOSS-16 Fig. 6-11",
        kind: Kind::Figure,
        note: "final LQG loop, finer grid, 0.01..1e4 rad/s",
    },
    Spec {
        id: "fig-6-12",
        reproduces: "ACOSS-16 Fig. 6-12",
        kind: Kind::Figure,
        note: "open-loop poles of the 21 published modes (no isolator or rigid-body poles)",
    },
    Spec {
        id: "fig-6-13",
        reproduces: "ACOSS-16 Fig. 6-13",
        kind: Kind::Figure,
        note: "transmission zeros of the 21-mode truth and of the ROM",
    },
    Spec {
        id: "fig-6-14",
        reproduces: "ACOSS-16 Fig. 6-14",
        kind: Kind::Figure,
        note: "regulator poles λ(A − BK_c) of the ROM design",
    },
    Spec {
        id: "fig-6-15",
        reproduces: "ACOSS-16 Fig. 6-15",
        kind: Kind::Figure,
        note: "estimator poles at q = 1e9, animated over the recovery sweep, with the ROM zeros and their mirror images",
    },
    Spec {
        id: "fig-6-17",
        reproduces: "ACOSS-16 Fig. 6-17",
        kind: Kind::Figure,
        note: "σ(K) of the ROM compensator",
    },
    Spec {
        id: "fig-6-18",
        reproduces: "ACOSS-16 Fig. 6-18",
        kind: Kind::Figure,
        note: "σ(I + KG) with the 21-mode truth",
    },
    Spec {
        id: "fig-6-19",
        reproduces: "ACOSS-16 Fig. 6-19",
        kind: Kind::Figure,
        note: "σ(I + (KĜ)⁻¹) with σ̄(L) of Fig. 6-7 and the unstructured margin below 30 rad/s",
    },
    Spec {
        id: "nyquist-advanced",
        reproduces: "ACOSS-16 Fig. 6-16 (det[I + KG] contour, certified count)",
        kind: Kind::Figure,
        note: "advanced LQG compensator on the 21-mode truth; Nyquist count checked against closed-loop eigenvalues",
    },
    Spec {
        id: "nyquist-baseline",
        reproduces: "ACOSS-16 Section 6 baseline design, Nyquist test (new)",
        kind: Kind::Figure,
        note: "3-axis rate feedback k = 1e5 on the 14 baseline modes; checked against eigenvalues",
    },
    Spec {
        id: "lqg-recovery",
        reproduces: "ACOSS-16 Section 6 Steps 6-8, the recovery iteration on q (new table)",
        kind: Kind::Table,
        note: "gap to the LQ loop, estimator poles vs zeros, Riccati accuracy and stability on the truth per q",
    },
    Spec {
        id: "lqg-ident-stability",
        reproduces: "ACOSS-16 (5-79a,b) for the Section 6 LQG compensator (new)",
        kind: Kind::Figure,
        note: "exact Hessian errors of the ROM at T_ID = 300 s (TS1, position, Table 3-2)",
    },
];

/// The catalogue entries.
pub fn entries() -> Vec<Entry> {
    SPECS
        .iter()
        .map(|s| Entry {
            id: s.id,
            reproduces: s.reproduces,
            kind: s.kind,
            status: Status::Approximated,
            note: s.note,
            run: Some(match s.id {
                "fig-6-1a" => |c| baseline_axis(c, "fig-6-1a"),
                "fig-6-1b" => |c| baseline_axis(c, "fig-6-1b"),
                "fig-6-1c" => |c| baseline_axis(c, "fig-6-1c"),
                "fig-6-5" => |c| sigma_item(c, "fig-6-5"),
                "fig-6-6" => |c| sigma_item(c, "fig-6-6"),
                "fig-6-7" => |c| sigma_item(c, "fig-6-7"),
                "fig-6-8" => |c| sigma_item(c, "fig-6-8"),
                "fig-6-9" => |c| sigma_item(c, "fig-6-9"),
                "fig-6-10" => |c| sigma_item(c, "fig-6-10"),
                "fig-6-11" => |c| sigma_item(c, "fig-6-11"),
                "fig-6-12" => |c| pz_item(c, "fig-6-12"),
                "fig-6-13" => |c| pz_item(c, "fig-6-13"),
                "fig-6-14" => |c| pz_item(c, "fig-6-14"),
                "fig-6-15" => |c| pz_item(c, "fig-6-15"),
                "fig-6-17" => |c| sigma_item(c, "fig-6-17"),
                "fig-6-18" => |c| sigma_item(c, "fig-6-18"),
                "fig-6-19" => |c| sigma_item(c, "fig-6-19"),
                "nyquist-advanced" => |c| nyquist_item(c, "nyquist-advanced"),
                "nyquist-baseline" => |c| nyquist_item(c, "nyquist-baseline"),
                "lqg-recovery" => recovery_table,
                _ => ident_stability,
            }),
        })
        .collect()
}

fn spec(id: &str) -> &'static Spec {
    SPECS.iter().find(|s| s.id == id).expect("registered")
}

fn ctrl(e: ControlError) -> anyhow::Error {
    match e {
        ControlError::InvalidOption { .. } | ControlError::InvalidModel(_) => {
            anyhow::Error::new(BadInput(e.to_string()))
        }
        other => anyhow::anyhow!(other),
    }
}

fn positive(name: &str, v: Option<f64>, default: f64) -> anyhow::Result<f64> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => {
            Err(BadInput(format!("option {name} = {x}: must be finite and > 0")).into())
        }
        Some(x) => Ok(x),
        None => Ok(default),
    }
}

/// The advanced design: truth, ROM selection, ROM model, options and the LQG design.
struct Advanced {
    truth: LoadedModel,
    sel: RomSelection,
    rom: ModalModel,
    opts: LqgOptions,
    d: LqgDesign,
}

fn advanced(ctx: &Ctx) -> anyhow::Result<Advanced> {
    let truth = ctx.model_or(ADVANCED)?;
    let o = &ctx.options;
    if truth.model.outputs.iter().any(|x| x.kind != OutputKind::Position) {
        return Err(BadInput(format!(
            "{}: the LQG design of Section 6 needs position outputs (node-11 positions)",
            truth.source
        ))
        .into());
    }
    if truth.model.n_inputs() != truth.model.n_outputs() {
        return Err(BadInput(format!(
            "{}: the LQG procedure of Section 6 needs a square plant (Ĝ⁻¹ in Step 3), got {} outputs × {} inputs",
            truth.source,
            truth.model.n_outputs(),
            truth.model.n_inputs()
        ))
        .into());
    }
    let cutoff = positive("--rom-cutoff", o.rom_cutoff, ROM_CUTOFF)?;
    let tol = match o.rom_tol {
        Some(t) => t,
        None => ROM_TOL,
    };
    let sel = select_rom(&truth.model, cutoff, tol).map_err(|e| ctrl_named(&truth, e))?;
    let rom = truth.model.with_modes(&sel.kept);
    let mut opts = LqgOptions::report();
    opts.bandwidth_rad_per_s = positive("--bandwidth", o.bandwidth, opts.bandwidth_rad_per_s)?;
    opts.q_design = positive("--q", o.q, opts.q_design)?;
    opts.gap_band_rad_per_s = (
        opts.gap_band_rad_per_s.0.min(0.5 * opts.bandwidth_rad_per_s),
        opts.bandwidth_rad_per_s,
    );
    opts.q_limit = opts.q_limit.max(opts.q_design);
    let d = design(&rom, &opts).map_err(|e| ctrl_named(&truth, e))?;
    Ok(Advanced {
        truth,
        sel,
        rom,
        opts,
        d,
    })
}

/// 1/σ̄(K(jω)) of the default advanced LQG compensator (the "1/k" line of Figs 5-11..5-13).
pub(crate) fn advanced_inverse_gain(ctx: &Ctx, omega: &[f64]) -> anyhow::Result<(Vec<f64>, f64)> {
    let a = advanced(ctx)?;
    let k = SsTransfer::new(&a.d.compensator().map_err(ctrl)?).map_err(ctrl)?;
    let (m, p) = (k.n_outputs(), k.n_inputs());
    let v = omega
        .iter()
        .map(|&w| 1.0 / acoss_analyses::linalg::svd_small::singular_values(&k.eval(c64::new(0.0, w)), m, p)[0])
        .collect();
    Ok((v, a.d.steps[a.d.design_index].q))
}

fn ctrl_named(lm: &LoadedModel, e: ControlError) -> anyhow::Error {
    match e {
        ControlError::InvalidModel(m) => anyhow::Error::new(BadInput(format!("{}: {m}", lm.source))),
        other => ctrl(other),
    }
}

fn inputs_json(a: &Advanced) -> Value {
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

fn db_curves(prefix: &str, csv: &str, sig: &[Vec<f64>], style0: usize, dash: Dash) -> Vec<Series> {
    let k = sig.first().map_or(0, |s| s.len());
    (0..k)
        .map(|j| Series {
            name: format!("σ{}({prefix})", j + 1),
            csv_name: format!("{csv}_sigma_{}_db", j + 1),
            y: sig.iter().map(|s| to_db(s[j])).collect(),
            style: Style {
                dash,
                ..Style::solid(style0 + j)
            },
        })
        .collect()
}

fn reference(name: &str, csv: &str, y: Vec<f64>, k: usize) -> Series {
    Series {
        name: name.into(),
        csv_name: csv.into(),
        y,
        style: Style::reference(
            [Dash::Dashed, Dash::Dotted, Dash::DashDot][k % 3],
            REFERENCE_COLORS[k % REFERENCE_COLORS.len()],
        ),
    }
}

/// A y range in 20-dB steps covering the finite values (clamped to 200 dB of span).
fn db_range(series: &[Series]) -> (f64, f64) {
    let vals = series
        .iter()
        .flat_map(|s| s.y.iter())
        .cloned()
        .filter(|v| v.is_finite());
    let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| (a.0.min(v), a.1.max(v)));
    if !lo.is_finite() {
        return (-100.0, 20.0);
    }
    let hi = (hi / 20.0).ceil() * 20.0 + 20.0;
    let lo = ((lo / 20.0).floor() * 20.0).max(hi - 200.0);
    (lo, hi)
}

fn sigma_figure(
    id: &str,
    title: &str,
    desc: String,
    omega: &[f64],
    series: Vec<Series>,
    (y_label, unit): (&str, &str),
    markers: Vec<Marker>,
) -> Figure {
    let range = db_range(&series);
    Figure {
        id: id.into(),
        title: title.into(),
        description_md: desc,
        x_axis: Axis::omega((omega[0], omega[omega.len() - 1])),
        x: omega.to_vec(),
        panels: vec![Panel {
            name: "sigma".into(),
            title: title.into(),
            y_axis: Axis::linear(y_label, unit, range, 20.0, "db"),
            series,
            markers,
        }],
    }
}

fn header(id: &str, caption: &str) -> (serde_json::Map<String, Value>, String) {
    let s = spec(id);
    let title = format!("{id}: {caption}");
    (json_header(id, s.reproduces, &title), title)
}

fn describe(id: &str, caption: &str, what: &str, a: Option<&Advanced>) -> String {
    let s = spec(id);
    let mut d = format!(
        "## {id} — {caption}\n\nReproduces **{}** (seed `000_ad7e87b8273fd773.txt`, Section 6): {what}\n\n",
        s.reproduces
    );
    if let Some(a) = a {
        d.push_str(&format!(
            "**Truth:** `{}` ({}, {} modes). **ROM:** modes {:?} ({} states; cutoff {} rad/s, relative peak gain ≥ {:e}). **Design:** bandwidth {} rad/s, h = {:.4e}, q = {:.3e}; the recovery sweep {}.\n\n",
            a.truth.model.name,
            a.truth.source,
            a.truth.model.n_modes(),
            a.sel.kept,
            2 * a.sel.kept.len(),
            a.sel.cutoff_rad_per_s,
            a.sel.rel_tol,
            a.opts.bandwidth_rad_per_s,
            a.d.h,
            a.d.steps[a.d.design_index].q,
            a.d.stopped
        ));
    }
    d.push_str(&format!("**Differs from the report:** {DIFFERS}\n"));
    d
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

fn baseline_axis(ctx: &Ctx, id: &str) -> anyhow::Result<Product> {
    let (k, group, axis) = match id {
        "fig-6-1a" => (0, "roll", "Roll Axis (X)"),
        "fig-6-1b" => (1, "pitch", "Pitch Axis (Y)"),
        _ => (2, "yaw", "Yaw Axis (Z)"),
    };
    let lm = ctx.model_or(BASELINE)?;
    let caption = format!("Control Design for Baseline Concept: {axis}");
    let model = if ctx.uses_report_inputs() {
        let ids = lm.model.group(group).map(|g| g.modes.clone()).unwrap_or_default();
        lm.model
            .with_modes(&ids)
            .siso(k, k)
            .with_isolator_zeta(DESIGN_ISOLATOR_ZETA)
    } else {
        if lm.model.n_inputs() != 1 || lm.model.n_outputs() != 1 {
            return Err(BadInput(format!(
                "{}: {id} needs a SISO model (one axis), got {}×{}",
                lm.source,
                lm.model.n_outputs(),
                lm.model.n_inputs()
            ))
            .into());
        }
        lm.model.clone()
    };
    let gain = positive("--rate-gain", ctx.options.rate_gain, RATE_GAIN)?;
    let omega = log_grid_with_modes(&model, OMEGA.0, OMEGA.1, N_GRID);
    let pos = ModalPlant::new(&model.with_output_kind(OutputKind::Position));
    let rate = ModalPlant::new(&model.with_output_kind(OutputKind::Rate));
    let kr = SsTransfer::new(&static_gain(gain, 1)).map_err(ctrl)?;
    let kl = SsTransfer::new(&lead_lag(1e7, 1.0, 100.0, 1).map_err(ctrl)?).map_err(ctrl)?;
    let one = SsTransfer::new(&static_gain(1.0, 1)).map_err(ctrl)?;
    let lr = siso_loop(&rate, &kr, &omega).map_err(ctrl)?;
    let ll = siso_loop(&pos, &kl, &omega).map_err(ctrl)?;
    let g = siso_loop(&pos, &one, &omega).map_err(ctrl)?;
    let n = omega.len();
    let mag = vec![
        Series {
            name: format!("rate feedback: {gain:e}·G_rate"),
            csv_name: "rate_loop_db".into(),
            y: lr.magnitude_db.clone(),
            style: Style::solid(0),
        },
        Series {
            name: "lead-lag 1e7(s+1)/(s+100) on attitude".into(),
            csv_name: "lead_lag_loop_db".into(),
            y: ll.magnitude_db.clone(),
            style: Style::solid(1),
        },
        reference("0 dB", "zero_db", vec![0.0; n], 0),
    ];
    let phase = vec![
        Series {
            name: "rate loop phase".into(),
            csv_name: "rate_loop_phase_deg".into(),
            y: lr.phase_deg.clone(),
            style: Style::solid(0),
        },
        Series {
            name: "lead-lag loop phase".into(),
            csv_name: "lead_lag_loop_phase_deg".into(),
            y: ll.phase_deg.clone(),
            style: Style::solid(1),
        },
        reference("+90°", "plus_90_deg", vec![90.0; n], 1),
        reference("−90°", "minus_90_deg", vec![-90.0; n], 1),
    ];
    let markers = acoss_viz::freq::mode_markers(&model, &omega, &lr.magnitude_db);
    let (mut j, title) = header(id, &caption);
    let plo = lr.phase_deg.iter().chain(&ll.phase_deg).cloned().fold(-90.0, f64::min);
    let phi = lr.phase_deg.iter().chain(&ll.phase_deg).cloned().fold(90.0, f64::max);
    let prange = ((plo / 45.0).floor() * 45.0, (phi / 45.0).ceil() * 45.0);
    let desc = format!(
        "{}\n**Rate loop:** phase {:.1}°..{:.1}° (positive real), {} gain crossovers, phase margin {:.1}°, gain margin {}. **Lead–lag loop:** phase {:.1}°..{:.1}°, phase margin {}, gain margin {}.\n",
        describe(
            id,
            &caption,
            &format!(
                "loop transmissions of the axis (modes {:?}, torque → rotation at node 44, ILAS): rate feedback k = {gain:e} and the lead–lag alternative K(s) = 10⁷(s+1)/(s+100) on attitude; 0 dB and ±90° reference lines dashed.",
                model.modes.iter().map(|m| m.id).collect::<Vec<_>>()
            ),
            None
        ),
        lr.phase_range_deg.0,
        lr.phase_range_deg.1,
        lr.gain_crossovers.len(),
        lr.phase_margin_deg.unwrap_or(f64::NAN),
        lr.gain_margin_db.map_or("∞".into(), |g| format!("{g:.1} dB")),
        ll.phase_range_deg.0,
        ll.phase_range_deg.1,
        ll.phase_margin_deg.map_or("—".into(), |p| format!("{p:.1}°")),
        ll.gain_margin_db.map_or("∞".into(), |g| format!("{g:.1} dB")),
    );
    let fig = Figure {
        id: id.into(),
        title: title.clone(),
        description_md: desc,
        x_axis: Axis::omega(OMEGA),
        x: omega.clone(),
        panels: vec![
            Panel {
                name: "magnitude".into(),
                title: "loop transmission |L(jω)|".into(),
                y_axis: Axis::linear("|L|", "dB", db_range(&mag), 20.0, "db"),
                series: mag,
                markers,
            },
            Panel {
                name: "phase".into(),
                title: "phase of L(jω)".into(),
                y_axis: Axis::linear("∠L", "deg", prange, 45.0, "deg"),
                series: phase,
                markers: vec![],
            },
        ],
    };
    j.insert("inputs".into(), json!({"model": {"name": model.name, "source": lm.source, "modes": model.modes.iter().map(|m| m.id).collect::<Vec<_>>()}, "rate_gain": gain, "lead_lag": "1e7 (s+1)/(s+100)", "isolator_zeta": DESIGN_ISOLATOR_ZETA}));
    j.insert("headline".into(), json!({"rate_loop": loop_json(&lr), "lead_lag_loop": loop_json(&ll), "position_plant_phase_range_deg": [g.phase_range_deg.0, g.phase_range_deg.1]}));
    j.insert("comparison".into(), json!([
        {"report": "favorable phase characteristics of these loops (-90 deg < phi < 90 deg)", "acoss_rate_loop_phase_range_deg": [lr.phase_range_deg.0, lr.phase_range_deg.1]},
        {"report": "theoretical stability margins of ±∞ dB gain margin and ±90 deg phase margin", "acoss_gain_margin": lr.gain_margin_db.map_or(json!("infinite"), |g| json!(g)), "acoss_phase_margin_deg": lr.phase_margin_deg},
    ]));
    j.insert("differs_from_report".into(), json!(DIFFERS));
    Ok(Product::Figure(Box::new(fig), Value::Object(j)))
}

// ---------------------------------------------------------------- σ figures

fn sigma_item(ctx: &Ctx, id: &str) -> anyhow::Result<Product> {
    let a = advanced(ctx)?;
    let truth = &a.truth.model;
    let wide = id == "fig-6-11";
    let omega = if wide {
        log_grid_with_modes(truth, 0.01, 1e4, 8000)
    } else {
        log_grid_with_modes(truth, OMEGA.0, OMEGA.1, N_GRID)
    };
    let n = omega.len();
    let ls = loop_sigmas(&a.d, &a.rom, truth, &omega).map_err(ctrl)?;
    let unit = format!("{}/({})", truth.outputs[0].unit, truth.inputs[0].unit);
    let wb = a.opts.bandwidth_rad_per_s;
    let bw_marker = |y: f64| Marker {
        x: wb,
        y,
        label: format!("ω_b = {wb} rad/s"),
    };
    let mut j;
    let title;
    let caption;
    let what;
    let mut headline = json!({});
    let (series, y_label, yunit, markers): (Vec<Series>, &str, String, Vec<Marker>) = match id {
        "fig-6-5" => {
            caption = "Open-Loop Frequency Response (Singular Values of G_t): Truth";
            what = "singular values of the truth G_t(jω) (torques at node 44 → positions at node 11).";
            let sig = ModalPlant::new(truth);
            let s: Vec<Vec<f64>> = omega
                .iter()
                .map(|&w| acoss_analyses::linalg::svd_small::singular_values(&sig.eval(c64::new(0.0, w)), 3, 3))
                .collect();
            let series = db_curves("G_t", "g", &s, 0, Dash::Solid);
            let top: Vec<f64> = series[0].y.clone();
            (
                series,
                "σ(G_t)",
                format!("dB re 1 {unit}"),
                acoss_viz::freq::mode_markers(truth, &omega, &top),
            )
        }
        "fig-6-6" => {
            caption = "Open-Loop Frequency Response (Singular Values of Ĝ) for ROM";
            what = "singular values of the reduced-order model Ĝ(jω), truth σ̄ dashed for comparison.";
            let sig = ModalPlant::new(truth);
            let top: Vec<f64> = omega
                .iter()
                .map(|&w| {
                    to_db(acoss_analyses::linalg::svd_small::singular_values(&sig.eval(c64::new(0.0, w)), 3, 3)[0])
                })
                .collect();
            let mut series = db_curves("Ĝ", "rom", &ls.rom, 0, Dash::Solid);
            series.push(reference("σ̄(G_t) truth", "truth_sigma_1_db", top, 2));
            let rom_top = series[0].y.clone();
            (
                series,
                "σ(Ĝ)",
                format!("dB re 1 {unit}"),
                acoss_viz::freq::mode_markers(&a.rom, &omega, &rom_top),
            )
        }
        "fig-6-7" => {
            caption = "Singular Values of the Multiplicative Perturbation Implied by the ROM";
            what = "σ(L) of L = Ĝ⁻¹G − I: below 0 dB (σ̄ < 1) below the desired bandwidth is Step 3's requirement.";
            let l =
                multiplicative_perturbation(&ModalPlant::new(truth), &ModalPlant::new(&a.rom), &omega).map_err(ctrl)?;
            let below: f64 = omega
                .iter()
                .zip(&l)
                .filter(|(w, _)| **w <= wb)
                .map(|(_, s)| s[0])
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max);
            let first_above = omega.iter().zip(&l).find(|(_, s)| s[0] >= 1.0).map(|(w, _)| *w);
            headline = json!({"max_sigma_l_below_bandwidth": below, "step_3_satisfied": below < 1.0, "first_frequency_sigma_l_ge_1_rad_per_s": first_above});
            let mut series = db_curves("L", "l", &l, 0, Dash::Solid);
            series.push(reference("0 dB (σ = 1)", "zero_db", vec![0.0; n], 0));
            (series, "σ(Ĝ⁻¹G − I)", "dB".into(), vec![bw_marker(0.0)])
        }
        "fig-6-8" => {
            caption = "Singular Values of H(jωI − A)⁻¹B";
            what = "the target loop H(sI − A)⁻¹B with H = hC, h = 1/σ̄[C(jω_bI − A)⁻¹B].";
            let mut series = db_curves("HΦB", "target", &ls.target, 0, Dash::Solid);
            series.push(reference("0 dB", "zero_db", vec![0.0; n], 0));
            (series, "σ(HΦB)", "dB".into(), vec![bw_marker(0.0)])
        }
        "fig-6-9" => {
            caption = "Singular Values of Full-State Feedback Loop LQ Design";
            what = "the LQ loop K_c(sI − A)⁻¹B, with the target loop σ̄ dashed: the same below ω_b, 1/s roll-off above.";
            let mut series = db_curves("K_cΦB", "lq", &ls.lq, 0, Dash::Solid);
            series.push(reference(
                "σ̄(HΦB) target",
                "target_sigma_1_db",
                ls.target.iter().map(|s| to_db(s[0])).collect(),
                1,
            ));
            series.push(reference("0 dB", "zero_db", vec![0.0; n], 0));
            (series, "σ(K_cΦB)", "dB".into(), vec![bw_marker(0.0)])
        }
        "fig-6-10" | "fig-6-11" => {
            caption = if wide {
                "Singular Values of LQG Loop (final design, finer resolution, larger range)"
            } else {
                "Singular Values of LQG Loop KĜ and of the LQ Loop"
            };
            what = "the LQG loop K(s)Ĝ(s) (broken at the plant input) of the final design, with the LQ loop dashed: recovery closes the gap where Ĝ is minimum phase.";
            let step = &a.d.steps[a.d.design_index];
            headline = json!({"q": step.q, "gap_sigma_max_db": step.gap_sigma_max_db, "gap_all_db": step.gap_all_db, "gap_band_rad_per_s": [a.opts.gap_band_rad_per_s.0, a.opts.gap_band_rad_per_s.1]});
            let mut series = db_curves("KĜ", "lqg", &ls.lqg, 0, Dash::Solid);
            series.extend(
                db_curves("K_cΦB", "lq", &ls.lq, 0, Dash::Dashed)
                    .into_iter()
                    .map(|mut s| {
                        s.name = format!("{} LQ", s.name);
                        s
                    }),
            );
            series.push(reference("0 dB", "zero_db", vec![0.0; n], 0));
            (series, "σ(KĜ)", "dB".into(), vec![bw_marker(0.0)])
        }
        "fig-6-17" => {
            caption = "Singular Values of the Compensator Matrix Transfer Function";
            what = "σ(K(jω)) of K(s) = K_c(sI − A + BK_c + K_fC)⁻¹K_f: lead around crossover, notches at the ROM's lightly damped zeros.";
            let series = db_curves("K", "k", &ls.compensator, 0, Dash::Solid);
            (
                series,
                "σ(K)",
                format!("dB re 1 ({})/({})", truth.inputs[0].unit, truth.outputs[0].unit),
                vec![],
            )
        }
        "fig-6-18" => {
            caption = "Singular Values of the Return Difference I + KG";
            what = "σ(I + K(jω)G(jω)) with the 21-mode truth G: above 0 dB feedback attenuates, below it amplifies disturbances in that direction.";
            let below: Vec<(f64, f64)> = omega
                .iter()
                .zip(&ls.return_difference)
                .filter(|(w, _)| **w <= 20.0)
                .map(|(w, s)| (*w, s[2]))
                .collect();
            let amplifies = below.iter().filter(|x| x.1 < 1.0).count();
            headline = json!({"fraction_below_20_rad_per_s_with_sigma_min_lt_1": amplifies as f64 / below.len().max(1) as f64});
            let mut series = db_curves("I + KG", "rd", &ls.return_difference, 0, Dash::Solid);
            series.push(reference("0 dB", "zero_db", vec![0.0; n], 0));
            (series, "σ(I + KG)", "dB".into(), vec![])
        }
        _ => {
            caption = "Singular Values of I + (KĜ)⁻¹";
            what = "σ(I + (KĜ)⁻¹) against σ̄(L) of Fig. 6-7: stability is guaranteed for multiplicative perturbations with σ̄ below σ_min(I + (KĜ)⁻¹).";
            let l =
                multiplicative_perturbation(&ModalPlant::new(truth), &ModalPlant::new(&a.rom), &omega).map_err(ctrl)?;
            let margin = omega
                .iter()
                .zip(&ls.inverse_return_difference)
                .filter(|(w, _)| **w <= wb)
                .map(|(_, s)| s[2])
                .filter(|v| v.is_finite())
                .fold(f64::INFINITY, f64::min);
            let violated: Vec<f64> = omega
                .iter()
                .zip(&ls.inverse_return_difference)
                .zip(&l)
                .filter(|((_, s), lv)| lv[0] > s[2])
                .map(|((w, _), _)| *w)
                .collect();
            headline = json!({
                "unstructured_margin_below_bandwidth": margin,
                "sufficient_condition_violated_between_rad_per_s": if violated.is_empty() { Value::Null } else { json!([violated[0], violated[violated.len() - 1]]) },
            });
            let mut series = db_curves("I + (KĜ)⁻¹", "ird", &ls.inverse_return_difference, 0, Dash::Solid);
            series.push(reference(
                "σ̄(L) (Fig. 6-7)",
                "sigma_l_1_db",
                l.iter().map(|s| to_db(s[0])).collect(),
                1,
            ));
            series.push(reference("0 dB", "zero_db", vec![0.0; n], 0));
            (series, "σ", "dB".into(), vec![bw_marker(0.0)])
        }
    };
    (j, title) = header(id, caption);
    let mut desc = describe(id, caption, what, Some(&a));
    if headline.as_object().is_some_and(|o| !o.is_empty()) {
        desc.push_str(&format!("\n**Results:** `{headline}`\n"));
    }
    let fig = sigma_figure(id, &title, desc, &omega, series, (y_label, &yunit), markers);
    j.insert("inputs".into(), inputs_json(&a));
    j.insert("headline".into(), headline);
    j.insert("comparison".into(), json!(report_statement(id)));
    j.insert("differs_from_report".into(), json!(DIFFERS));
    Ok(Product::Figure(Box::new(fig), Value::Object(j)))
}

fn report_statement(id: &str) -> &'static str {
    match id {
        "fig-6-7" => {
            "report: σ(L) less than 1 for frequencies less than the desired bandwidth of 30 r/s; larger than 1 past 40 r/s due to truncation"
        }
        "fig-6-8" => "report: the minimum singular value is less than 1 below the desired bandwidth",
        "fig-6-9" => "report: approximately the same as the desired loop below 30 r/s, guaranteed 1/s rolloff above",
        "fig-6-10" | "fig-6-11" => {
            "report: after iterating up to q = 1e9 the LQG loop has not quite reached the LQ loop"
        }
        "fig-6-17" => "report: lead characteristic around 30 r/s, notches in the minimum singular value",
        "fig-6-18" => {
            "report: disturbance rejection for two directions below 20 r/s; the minimum singular value is below unity (nonminimum-phase plant)"
        }
        "fig-6-19" => {
            "report: stability guaranteed for unstructured multiplicative perturbations of less than 15% below 30 r/s; sufficient condition violated for 10 < ω < 250 r/s against the ROM's perturbation"
        }
        _ => "no printed values (the report's figures are plots of an unpublished model)",
    }
}

// ---------------------------------------------------------------- pole–zero maps

fn pts(v: &[c64]) -> Vec<(f64, f64)> {
    v.iter().map(|z| (z.re, z.im)).collect()
}

/// A view window covering the points with |s| ≤ `r_max` (the report plots "a subset …
/// with smallest magnitude"), the imaginary axis always included.
fn window(sets: &[&[c64]], r_max: f64) -> ((f64, f64), (f64, f64)) {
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

fn plane_axes(xr: (f64, f64), yr: (f64, f64)) -> (Axis, Axis) {
    let step = |r: (f64, f64)| nice_step((r.1 - r.0) / 6.0);
    (
        Axis::linear("Re s", "1/s", xr, step(xr), "re_per_s"),
        Axis::linear("Im s", "rad/s", yr, step(yr), "im_rad_per_s"),
    )
}

fn set(name: &str, csv: &str, v: &[c64], glyph: Glyph, color: [u8; 3]) -> PointSet {
    PointSet {
        name: name.into(),
        csv_name: csv.into(),
        points: pts(v),
        glyph,
        color,
    }
}

fn pz_item(ctx: &Ctx, id: &str) -> anyhow::Result<Product> {
    let a = advanced(ctx)?;
    let truth = &a.truth.model;
    let tss = StateSpace::from_modal(truth);
    let red = [214, 39, 40];
    let blue = palette(0);
    let (caption, what, sets, animation, headline): (&str, &str, Vec<PointSet>, Option<Animation>, Value) = match id {
        "fig-6-12" => {
            let p = ModalPlant::new(truth).poles().to_vec();
            (
                "Open-Loop Poles",
                "open-loop poles of the truth (ζ = 0.005, all lightly damped).",
                vec![set(
                    "open-loop poles (truth)",
                    "open_loop_poles",
                    &p,
                    Glyph::Cross,
                    blue,
                )],
                None,
                json!({"n_poles": p.len(), "max_real_part": p.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max)}),
            )
        }
        "fig-6-13" => {
            let zt = invariant_zeros(&tss.a, &tss.b, &tss.c, &tss.d)
                .map_err(|e| ctrl(e.into()))?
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
                "finite transmission zeros det[sI − A, B; −C, 0] = 0 of the truth (○) and of the ROM (×-free rings, orange); the right-half-plane ones limit performance.",
                vec![
                    set("zeros of the truth", "truth_zeros", &zt, Glyph::Ring, blue),
                    set("zeros of the ROM", "rom_zeros", &a.d.rom_zeros, Glyph::Ring, palette(1)),
                ],
                None,
                headline,
            )
        }
        "fig-6-14" => (
            "Regulator Closed-Loop Poles λ(A − BK_c) (ROM)",
            "closed-loop poles of the LQ regulator on the ROM, with the open-loop ROM poles.",
            vec![
                set(
                    "regulator poles",
                    "regulator_poles",
                    &a.d.regulator_poles,
                    Glyph::Cross,
                    red,
                ),
                set(
                    "open-loop ROM poles",
                    "rom_poles",
                    &a.d.rom_poles,
                    Glyph::Cross,
                    palette(7),
                ),
            ],
            None,
            json!({"max_real_part": a.d.regulator_poles.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max)}),
        ),
        _ => {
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
                    .enumerate()
                    .map(|(k, s)| AnimFrame {
                        index: k as i64,
                        label: format!("q = {:.1e}", s.q),
                        sets: vec![set(
                            "estimator poles at this q",
                            "estimator_poles",
                            &s.estimator_poles,
                            Glyph::Cross,
                            red,
                        )],
                    })
                    .collect();
            let d = &a.d.steps[a.d.design_index];
            (
                "Estimator Closed-Loop Poles λ(A − K_fC) (ROM) over the Recovery Iterations",
                "estimator poles as q grows (timeline `recovery_step`; the PNG shows the last step): they approach the ROM's transmission zeros (○) or, for right-half-plane zeros, their mirror images −z̄ (○, green); grey dots: every step.",
                vec![
                    set(
                        "estimator poles, every q",
                        "estimator_poles_all_steps",
                        &history,
                        Glyph::Dot,
                        [170, 170, 170],
                    ),
                    set("ROM zeros", "rom_zeros", &a.d.rom_zeros, Glyph::Ring, blue),
                    set(
                        "mirror images of RHP zeros",
                        "rom_rhp_zero_mirrors",
                        &mirror,
                        Glyph::Ring,
                        palette(2),
                    ),
                ],
                Some(Animation {
                    timeline: "recovery_step",
                    frames,
                }),
                json!({"q_design": d.q, "zero_match_rel_at_design": d.zero_match_rel, "zero_match_rel_last": a.d.steps.last().map(|s| s.zero_match_rel), "q_last": a.d.steps.last().map(|s| s.q),
                       "zero_match_rel_per_step": a.d.steps.iter().map(|s| json!([s.q, s.zero_match_rel])).collect::<Vec<_>>()}),
            )
        }
    };
    let raw: Vec<Vec<c64>> = sets
        .iter()
        .map(|s| s.points.iter().map(|p| c64::new(p.0, p.1)).collect())
        .collect();
    let mut refs: Vec<&[c64]> = raw.iter().map(|v| v.as_slice()).collect();
    if id == "fig-6-15" {
        // The window follows the zeros and the poles near them, not the far (Butterworth) ones.
        refs = vec![&raw[1], &raw[2]];
    }
    let (xr, yr) = window(&refs, 120.0);
    let (xa, ya) = plane_axes(xr, yr);
    let (mut j, title) = header(id, caption);
    let outside: usize = raw
        .iter()
        .flatten()
        .filter(|z| z.re < xr.0 || z.re > xr.1 || z.im < yr.0 || z.im > yr.1)
        .count();
    let mut desc = describe(id, caption, what, Some(&a));
    desc.push_str(&format!(
        "\nView: Re s ∈ [{:.3}, {:.3}], Im s ∈ [{:.1}, {:.1}] ({outside} points outside, listed in the CSV).\n",
        xr.0, xr.1, yr.0, yr.1
    ));
    let panel = PlanePanel {
        name: "splane".into(),
        title: caption.into(),
        x_axis: xa,
        y_axis: ya,
        curves: vec![],
        sets,
        markers: vec![],
        animation,
    };
    let pf = PlaneFigure {
        id: id.into(),
        title: title.clone(),
        description_md: desc,
        parts: vec![Part::Plane(Box::new(panel))],
    };
    j.insert("inputs".into(), inputs_json(&a));
    j.insert("headline".into(), headline);
    j.insert("comparison".into(), json!(match id {
        "fig-6-12" => "report: flexible modes lightly damped (ζ = 0.005) except six isolator modes (ζ = 0.7); four poles at the origin not shown",
        "fig-6-13" => "report: the zeros of interest are in the right half-plane; nonminimum-phase zeros of magnitude about 10 and 30 r/s",
        "fig-6-14" => "report: all stable, as the LQG design guarantees",
        _ => "report: the estimator poles approach the transmission zeros as q → ∞, or their left half-plane mirror images for nonminimum-phase zeros",
    }));
    j.insert("differs_from_report".into(), json!(DIFFERS));
    Ok(Product::Plane(Box::new(pf), Value::Object(j)))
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

struct LoopUnderTest {
    plant: ModalModel,
    source: String,
    comp: StateSpace,
    what: String,
    inputs: Value,
}

fn scaled(comp: &StateSpace, k: f64) -> StateSpace {
    StateSpace {
        c: &comp.c * k,
        d: &comp.d * k,
        ..comp.clone()
    }
}

fn nyquist_item(ctx: &Ctx, id: &str) -> anyhow::Result<Product> {
    let scale = match ctx.options.gain_scale {
        Some(x) if !x.is_finite() || x == 0.0 => {
            return Err(BadInput(format!("option --gain-scale = {x}: must be finite and nonzero")).into());
        }
        Some(x) => x,
        None => 1.0,
    };
    let lut = if id == "nyquist-advanced" {
        let a = advanced(ctx)?;
        let comp = scaled(&a.d.compensator().map_err(ctrl)?, scale);
        LoopUnderTest {
            what: format!(
                "the LQG compensator ({} states, q = {:.2e}) on the {}-mode truth{}",
                comp.n_states(),
                a.d.steps[a.d.design_index].q,
                a.truth.model.n_modes(),
                if scale != 1.0 {
                    format!(", scaled by {scale}")
                } else {
                    String::new()
                }
            ),
            inputs: inputs_json(&a),
            plant: a.truth.model.clone(),
            source: a.truth.source.clone(),
            comp,
        }
    } else {
        let lm = ctx.model_or(BASELINE)?;
        if lm.model.n_inputs() != lm.model.n_outputs() {
            return Err(BadInput(format!(
                "{}: rate feedback K = kI needs as many inputs as outputs, got {}×{}",
                lm.source,
                lm.model.n_outputs(),
                lm.model.n_inputs()
            ))
            .into());
        }
        let gain = positive("--rate-gain", ctx.options.rate_gain, RATE_GAIN)?;
        let n = lm.model.n_inputs();
        let (plant, comp, what) = match ctx.options.baseline_loop {
            Some(BaselineLoopArg::LeadLag) => (
                lm.model.with_output_kind(OutputKind::Position),
                scaled(&lead_lag(1e7, 1.0, 100.0, n).map_err(ctrl)?, scale),
                format!(
                    "the lead–lag K = {:e}·(s+1)/(s+100)·I on attitude, all {} modes",
                    1e7 * scale,
                    lm.model.n_modes()
                ),
            ),
            _ => (
                lm.model.with_output_kind(OutputKind::Rate),
                static_gain(gain * scale, n),
                format!(
                    "rate feedback K = {:e}·I on rate sensors, all {} modes (isolator ζ as in the model)",
                    gain * scale,
                    lm.model.n_modes()
                ),
            ),
        };
        LoopUnderTest {
            what,
            inputs: json!({"truth": {"name": plant.name, "source": lm.source, "n_modes": plant.n_modes()}, "loop": format!("{:?}", ctx.options.baseline_loop.unwrap_or(BaselineLoopArg::Rate)), "rate_gain": gain, "gain_scale": scale}),
            plant,
            source: lm.source,
            comp,
        }
    };
    let plant = ModalPlant::new(&lut.plant);
    let kt = SsTransfer::new(&lut.comp).map_err(ctrl)?;
    // A finer phase step than the default π/8 (the certification accepts any bound below
    // π): the recorded contour is then smooth enough to read.
    let opts = NyquistOptions {
        max_phase_step_rad: std::f64::consts::PI / 32.0,
        ..NyquistOptions::default()
    };
    let r = nyquist(&plant, &kt, &opts).map_err(|e| match e {
        ControlError::NotCertified(m) => anyhow::Error::new(BadInput(format!(
            "{}: {id}: the Nyquist count cannot be certified: {m}",
            lut.source
        ))),
        other => ctrl(other),
    })?;
    let e = closed_loop_eigen(&StateSpace::from_modal(&lut.plant), &lut.comp).map_err(ctrl)?;
    let verdict = |s: bool| if s { "stable" } else { "unstable" };
    let eig_verdict = if e.unstable > 0 {
        "unstable"
    } else if e.marginal > 0 {
        "marginal"
    } else {
        "stable"
    };
    let caption = "Image of the Nyquist D Contour by det[I + KG]";
    let (mut j, title) = header(id, caption);
    let pf = nyquist_figure(id, &title, &r, &e, &lut, caption);
    j.insert("inputs".into(), lut.inputs.clone());
    j.insert("encirclements".into(), json!(r.encirclements));
    j.insert("open_loop_unstable_poles".into(), json!(r.open_loop_unstable_poles));
    j.insert("nyquist_verdict".into(), json!(verdict(r.stable)));
    j.insert("eigenvalue_verdict".into(), json!(eig_verdict));
    j.insert("max_closed_loop_real_part".into(), json!(e.max_real_part));
    j.insert("min_abs_det".into(), json!({"value": r.min_abs_det, "omega_rad_per_s": r.min_abs_det_omega_rad_per_s, "s": [r.min_abs_det_s.0, r.min_abs_det_s.1]}));
    j.insert("samples".into(), json!(r.samples));
    j.insert("headline".into(), json!({
        "closed_loop_unstable_poles_nyquist": r.closed_loop_unstable_poles, "closed_loop_unstable_poles_eigenvalues": e.unstable,
        "closed_loop_marginal_eigenvalues": e.marginal,
        "verdicts_agree": r.closed_loop_unstable_poles == e.unstable as i64 && (e.marginal > 0 || r.stable == e.stable),
        "note_marginal": if e.marginal > 0 { json!("closed-loop eigenvalues on the imaginary axis (e.g. a rigid-body position that rate feedback leaves unobservable) cancel in det[I + KG]: no transfer-function test sees them") } else { Value::Null },
        "turns_axis": r.turns_axis, "turns_indentations": r.turns_indentations, "turns_arc": r.turns_arc,
        "arc_radius": r.radius, "indentations_omega_eps": r.indentations, "closed_loop_states": e.n_states, "compensator_states": lut.comp.n_states(),
    }));
    j.insert("comparison".into(), json!("report (84-mode truth + 48-state compensator): one counterclockwise encirclement for j0+ < jω < ∞, two clockwise for the rigid-body indentation, no net encirclements: stable"));
    j.insert("differs_from_report".into(), json!(DIFFERS));
    Ok(Product::Plane(Box::new(pf), Value::Object(j)))
}

fn nyquist_figure(
    id: &str,
    title: &str,
    r: &NyquistResult,
    e: &acoss_analyses::control::nyquist::EigenCheck,
    lut: &LoopUnderTest,
    caption: &str,
) -> PlaneFigure {
    let upper: Vec<(f64, f64)> = r.upper.iter().map(|c| compress(c.det)).collect();
    let lower: Vec<(f64, f64)> = upper.iter().rev().map(|p| (p.0, -p.1)).collect();
    let rmax = upper.iter().map(|p| p.0.hypot(p.1)).fold(0.5, f64::max) * 1.08;
    let unit: Vec<(f64, f64)> = (0..=128)
        .map(|k| {
            let t = k as f64 / 128.0 * std::f64::consts::TAU;
            (2f64.log10() * t.cos(), 2f64.log10() * t.sin())
        })
        .collect();
    let step = nice_step(2.0 * rmax / 6.0);
    let origin = PointSet {
        name: "origin".into(),
        csv_name: "origin".into(),
        points: vec![(0.0, 0.0)],
        glyph: Glyph::Cross,
        color: [0, 0, 0],
    };
    let full = PlanePanel {
        name: "contour".into(),
        title: "det[I + KG] over the D contour, radius log₁₀(1 + |det|)".into(),
        x_axis: Axis::linear("Re (compressed)", "", (-rmax, rmax), step, "re_compressed"),
        y_axis: Axis::linear("Im (compressed)", "", (-rmax, rmax), step, "im_compressed"),
        curves: vec![
            Curve {
                name: "upper half (ω: 0⁺ → ∞, then the arc)".into(),
                csv_name: "upper".into(),
                points: upper,
                style: Style::solid(0),
            },
            Curve {
                name: "lower half (mirror image)".into(),
                csv_name: "lower".into(),
                points: lower,
                style: Style {
                    dash: Dash::Dashed,
                    ..Style::solid(0)
                },
            },
            Curve {
                name: "|det| = 1".into(),
                csv_name: "unit_circle".into(),
                points: unit,
                style: Style::reference(Dash::Dotted, REFERENCE_COLORS[2]),
            },
        ],
        sets: vec![origin.clone()],
        markers: vec![],
        animation: None,
    };
    let rz = (3.0 * r.min_abs_det).clamp(1e-12, 2.0);
    let zu: Vec<(f64, f64)> = r.upper.iter().map(|c| (c.det.re, c.det.im)).collect();
    let zl: Vec<(f64, f64)> = zu.iter().rev().map(|p| (p.0, -p.1)).collect();
    let closest = PointSet {
        name: format!(
            "closest: |det| = {:.3e} at ω = {:.4} rad/s",
            r.min_abs_det, r.min_abs_det_omega_rad_per_s
        ),
        csv_name: "closest".into(),
        points: vec![(r.min_abs_det_s.0, r.min_abs_det_s.1)],
        glyph: Glyph::Ring,
        color: [214, 39, 40],
    };
    // The closest point in the det plane (not s): find it among the samples.
    let closest_det = r
        .upper
        .iter()
        .min_by(|a, b| a.det.norm().total_cmp(&b.det.norm()))
        .map(|c| (c.det.re, c.det.im))
        .unwrap_or((0.0, 0.0));
    let zs = nice_step(2.0 * rz / 6.0);
    let zoom = PlanePanel {
        name: "zoom".into(),
        title: format!("zoom near the origin (|det| ≤ {rz:.2e})"),
        x_axis: Axis::linear("Re det", "", (-rz, rz), zs, "re_det"),
        y_axis: Axis::linear("Im det", "", (-rz, rz), zs, "im_det"),
        curves: vec![
            Curve {
                name: "upper half".into(),
                csv_name: "zoom_upper".into(),
                points: zu,
                style: Style::solid(0),
            },
            Curve {
                name: "lower half".into(),
                csv_name: "zoom_lower".into(),
                points: zl,
                style: Style {
                    dash: Dash::Dashed,
                    ..Style::solid(0)
                },
            },
        ],
        sets: vec![
            origin,
            PointSet {
                points: vec![closest_det],
                ..closest
            },
        ],
        markers: vec![],
        animation: None,
    };
    let axis: Vec<&acoss_analyses::control::nyquist::ContourSample> = r
        .upper
        .iter()
        .filter(|c| c.piece == Piece::Axis && c.s.im > 0.0)
        .collect();
    let omega: Vec<f64> = axis.iter().map(|c| c.s.im).collect();
    let lines = Figure {
        id: format!("{id}-winding"),
        title: "winding along the imaginary axis".into(),
        description_md: String::new(),
        x_axis: Axis::omega((omega[0], omega[omega.len() - 1])),
        x: omega.clone(),
        panels: vec![
            Panel {
                name: "winding".into(),
                title: "cumulative encirclements along the upper half (turns)".into(),
                y_axis: {
                    let w: Vec<f64> = axis.iter().map(|c| c.winding_turns).collect();
                    let lo = w.iter().cloned().fold(-0.5, f64::min).floor();
                    let hi = w.iter().cloned().fold(0.5, f64::max).ceil();
                    Axis::linear(
                        "Δarg det / 2π",
                        "turns",
                        (lo, hi),
                        nice_step((hi - lo) / 6.0).max(0.25),
                        "turns",
                    )
                },
                series: vec![Series {
                    name: "cumulative winding (upper half)".into(),
                    csv_name: "winding_turns".into(),
                    y: axis.iter().map(|c| c.winding_turns).collect(),
                    style: Style::solid(0),
                }],
                markers: vec![],
            },
            Panel {
                name: "absdet".into(),
                title: "|det[I + K(jω)G(jω)]|".into(),
                y_axis: {
                    let v: Vec<f64> = axis.iter().map(|c| to_db(c.det.norm())).collect();
                    let lo = (v.iter().cloned().fold(f64::INFINITY, f64::min) / 20.0).floor() * 20.0;
                    let hi = (v.iter().cloned().fold(f64::NEG_INFINITY, f64::max) / 20.0).ceil() * 20.0;
                    Axis::linear(
                        "|det|",
                        "dB",
                        (lo.max(hi - 300.0), hi.max(lo + 20.0)),
                        20.0,
                        "abs_det_db",
                    )
                },
                series: vec![Series {
                    name: "|det| (dB)".into(),
                    csv_name: "abs_det_db".into(),
                    y: axis.iter().map(|c| to_db(c.det.norm())).collect(),
                    style: Style::solid(1),
                }],
                markers: vec![Marker {
                    x: r.min_abs_det_omega_rad_per_s.max(omega[0]),
                    y: to_db(r.min_abs_det),
                    label: "min |det|".into(),
                }],
            },
        ],
    };
    let verdict = |s: bool| if s { "stable" } else { "unstable" };
    let desc = format!(
        "## {id} — {caption}\n\nReproduces **{}** in kind: the multivariable Nyquist test for {}.\n\n**Count:** N = {} counterclockwise encirclements of the origin (axis {:+.3}, indentations {:+.3}, arc {:+.3} turns), P = {} open-loop unstable poles of K and G ⇒ Z = P − N = {} closed-loop poles in the right half-plane: **{}**. Certified with {} evaluations of det (argument steps < π/32); |det| came closest to zero, {:.3e}, at ω = {:.4} rad/s.\n\n**Cross-check:** the {}-state closed-loop matrix has max Re λ = {:.4e}, {} eigenvalue(s) in the right half-plane and {} on the imaginary axis: **{}**.\n\nTop left: the contour with radius log₁₀(1 + |det|) (|det| = 1 dotted); top right: linear zoom at the origin; bottom: cumulative winding and |det| along the axis.\n\n**Differs from the report:** {DIFFERS}\n",
        spec(id).reproduces,
        lut.what,
        r.encirclements,
        r.turns_axis,
        r.turns_indentations,
        r.turns_arc,
        r.open_loop_unstable_poles,
        r.closed_loop_unstable_poles,
        verdict(r.stable),
        r.samples,
        r.min_abs_det,
        r.min_abs_det_omega_rad_per_s,
        e.n_states,
        e.max_real_part,
        e.unstable,
        e.marginal,
        if e.unstable > 0 {
            "unstable"
        } else if e.marginal > 0 {
            "marginal (hidden from det)"
        } else {
            "stable"
        },
    );
    PlaneFigure {
        id: id.into(),
        title: title.into(),
        description_md: desc,
        parts: vec![
            Part::Plane(Box::new(full)),
            Part::Plane(Box::new(zoom)),
            Part::Lines(Box::new(lines)),
        ],
    }
}

// ---------------------------------------------------------------- recovery table

fn recovery_table(ctx: &Ctx) -> anyhow::Result<Product> {
    let id = "lqg-recovery";
    let a = advanced(ctx)?;
    let plant = ModalPlant::new(&a.truth.model);
    let tss = StateSpace::from_modal(&a.truth.model);
    let header_row: Vec<String> = [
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
        let comp = a.d.compensator_at(k).map_err(ctrl)?;
        let n = nyquist(
            &plant,
            &SsTransfer::new(&comp).map_err(ctrl)?,
            &NyquistOptions::default(),
        )
        .map_err(ctrl)?;
        let e = closed_loop_eigen(&tss, &comp).map_err(ctrl)?;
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
        "Gap: max over {:.1}–{:.0} rad/s of |Δ 20log₁₀σ| between KĜ and the LQ loop K_cΦB (σ̄ only, and every σ). Zero match: worst relative distance from a ROM zero (mirrored into the left half-plane) to the nearest estimator pole. Closed-loop columns: the compensator on the {}-mode truth, by the Nyquist count and by the eigenvalues. The sweep {}. The report stopped at q = 1e9 \"for numerical reasons\"; acoss reaches q = {:.1e}. First q unstable on the truth: {}.\n\n**Differs from the report:** {DIFFERS}\n",
        a.opts.gap_band_rad_per_s.0,
        a.opts.gap_band_rad_per_s.1,
        a.truth.model.n_modes(),
        a.d.stopped,
        a.d.steps.last().map_or(0.0, |s| s.q),
        first_unstable.map_or("none".into(), |q| format!("{q:.1e}")),
    );
    let mut j = json_header(id, spec(id).reproduces, &title);
    j.insert("inputs".into(), inputs_json(&a));
    j.insert("rows".into(), Value::Array(recs));
    j.insert("headline".into(), json!({"q_reached": a.d.steps.last().map(|s| s.q), "stopped": a.d.stopped, "first_q_unstable_on_truth": first_unstable,
        "gap_sigma_max_db_first": a.d.steps.first().map(|s| s.gap_sigma_max_db), "gap_sigma_max_db_last": a.d.steps.last().map(|s| s.gap_sigma_max_db)}));
    j.insert("comparison".into(), json!("report: iterated up to q = 1e9; the LQG loop had not quite reached the LQ loop; numerical difficulties prevented increasing q further"));
    Ok(Product::Table(Table {
        id: id.into(),
        title,
        header: header_row,
        rows,
        notes_md: notes,
        json: Value::Object(j),
    }))
}

// ---------------------------------------------------------------- (5-79)

fn ident_stability(ctx: &Ctx) -> anyhow::Result<Product> {
    let id = "lqg-ident-stability";
    let a = advanced(ctx)?;
    let int = Intensities::table_3_2();
    let u0 = positive("--u0", ctx.options.u0, int.u(TestSignal::Ts1))?;
    let r0 = positive("--r0", ctx.options.r0, int.r(OutputKind::Position))?;
    let t_id = positive("--t-id", ctx.options.t_id, 300.0)?;
    let omega = log_grid(0.5, 200.0, 160);
    let comp = a.d.compensator().map_err(ctrl)?;
    let st = identification_stability(&a.rom, &comp, u0, r0, t_id, &omega).map_err(ctrl)?;
    let col = |f: &dyn Fn(&acoss_analyses::ident::stability::StabilityPoint) -> f64| {
        st.points.iter().map(|p| to_db(f(p))).collect::<Vec<_>>()
    };
    let caption = "Stability under Identification Error, (5-79a,b)";
    let (mut j, title) = header(id, caption);
    let add = vec![
        Series {
            name: "σ_rms(KΔG)".into(),
            csv_name: "rms_k_dg_db".into(),
            y: col(&|p| p.rms_k_dg),
            style: Style::solid(0),
        },
        reference("σ_min(I + KĜ)", "min_i_kg_db", col(&|p| p.min_i_kg), 1),
    ];
    let mult = vec![
        Series {
            name: "σ_rms((KĜ)⁻¹KΔG)".into(),
            csv_name: "rms_mult_db".into(),
            y: col(&|p| p.rms_mult),
            style: Style::solid(1),
        },
        reference("σ_min(I + (KĜ)⁻¹)", "min_i_kg_inv_db", col(&|p| p.min_i_kg_inv), 1),
    ];
    let desc = format!(
        "{}\n**Identification:** exact Hessian (5-22) of the ROM's parameters, Test Signal 1, position sensors, U₀ = {u0:e}, R₀ = {r0:e}, T_ID = {t_id} s. **(5-79a)** {} (worst ratio {:.3} at {:.3} rad/s); **(5-79b)** {} (worst ratio {:.3} at {:.3} rad/s). The tests are sufficient, not necessary.\n",
        describe(
            id,
            caption,
            "the rms error of the identified ROM, mapped through the compensator, against the return-difference margins.",
            Some(&a)
        ),
        if st.additive_ok {
            "holds at every frequency"
        } else {
            "fails"
        },
        st.worst_additive.0,
        st.worst_additive.1,
        if st.multiplicative_ok {
            "holds at every frequency"
        } else {
            "fails"
        },
        st.worst_multiplicative.0,
        st.worst_multiplicative.1,
    );
    let fig = Figure {
        id: id.into(),
        title: title.clone(),
        description_md: desc,
        x_axis: Axis::omega((omega[0], omega[omega.len() - 1])),
        x: omega.clone(),
        panels: vec![
            Panel {
                name: "additive".into(),
                title: "(5-79a): σ_rms(KΔG) < σ_min(I + KĜ)".into(),
                y_axis: Axis::linear("σ", "dB", db_range(&add), 20.0, "db"),
                series: add,
                markers: vec![],
            },
            Panel {
                name: "multiplicative".into(),
                title: "(5-79b): σ_rms((KĜ)⁻¹KΔG) < σ_min(I + (KĜ)⁻¹)".into(),
                y_axis: Axis::linear("σ", "dB", db_range(&mult), 20.0, "db"),
                series: mult,
                markers: vec![],
            },
        ],
    };
    j.insert(
        "inputs".into(),
        json!({"design": inputs_json(&a), "u0": u0, "r0": r0, "t_id_s": t_id}),
    );
    j.insert("headline".into(), json!({"additive_ok": st.additive_ok, "multiplicative_ok": st.multiplicative_ok, "worst_additive_ratio": st.worst_additive.0, "worst_additive_omega_rad_per_s": st.worst_additive.1,
        "worst_multiplicative_ratio": st.worst_multiplicative.0, "worst_multiplicative_omega_rad_per_s": st.worst_multiplicative.1}));
    j.insert("comparison".into(), json!("report (Section 6): the compensator's notches indicate the need for very accurate identification for non-ILAS designs"));
    j.insert("differs_from_report".into(), json!(DIFFERS));
    Ok(Product::Figure(Box::new(fig), Value::Object(j)))
}
