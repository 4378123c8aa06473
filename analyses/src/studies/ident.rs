//! Identifiability of ACOSS-16 Sections 5 and 6: the error tables (Tables 6-1a..6-7),
//! the truncation study (Tables 6-8, 6-9 in kind), the convergence regions (Figs 5-3, 5-4),
//! the transfer-function error bounds (Figs 5-8..5-13), the order sweep (Fig. 6-3) and the
//! per-mode error charts.

use super::{FigureStudy, SourcedModel, TableStudy};
use crate::fmt::short;
use crate::freq::{ModalResponse, log_grid_with_modes, to_db};
use crate::ident::approx::{ModeAccuracy, approximate_errors};
use crate::ident::bias::{BiasStudy, order_sweep, truncation_bias};
use crate::ident::convergence::{damping_gain_region, frequency_region, pd_boundary};
use crate::ident::exact::{ExactOptions, ExpectedLikelihood};
use crate::ident::minimize::MinimizeOptions;
use crate::ident::tables::{self, ErrorTable, approximate_table, exact_table};
use crate::ident::tf_error::{bounds, coefficient, tf_relative_error, time_for};
use crate::ident::{IdentError, NoiseSetup, ParamKind, Source, Structure};
use crate::model::OutputKind;
use crate::plot::{
    BarPanel, BarPlot, BarSeries, Curve, Dash, FigureData, Guide, LinePanel, LinePlot, Mark, Part, Quantity, Scale,
    Timeline, Tone,
};
use crate::printed::errors::{PrintedErrorTable, WorstCaseTables};
use crate::section3::TestSignal;
use serde_json::{Value, json};

/// T_ID of Tables 6-5, 6-6, Figs 5-8..5-13 and the error charts (Section 5/6: 5 minutes).
pub const T_ID_300: f64 = 300.0;
/// Nominal damping of the bounds of Figs 5-8..5-13.
pub const ZETA0: f64 = 0.005;
/// Rate-feedback gain of the baseline nominal design (Section 6: k = 1e5 in each axis).
pub const BASELINE_RATE_GAIN: f64 = 1e5;

fn fmt_num(x: f64) -> String {
    if x == 0.0 { "0".into() } else { format!("{x:.6e}") }
}

fn table_rows(t: &ErrorTable) -> Vec<Vec<String>> {
    t.entries
        .iter()
        .map(|e| {
            let printed = match (&e.printed, e.printed_value) {
                (Some(_), Some(v)) => e.printed.clone().filter(|_| v.is_finite()).unwrap_or_default(),
                _ => String::new(),
            };
            vec![
                e.table.clone(),
                e.mode.to_string(),
                e.parameter.clone(),
                e.source.as_str().into(),
                e.kind.as_str().into(),
                printed,
                fmt_num(e.acoss),
                e.rel_dev.map(|d| format!("{d:+.3e}")).unwrap_or_default(),
            ]
        })
        .collect()
}

const HEADER: [&str; 8] = [
    "table",
    "mode",
    "parameter",
    "source",
    "kind",
    "printed",
    "acoss",
    "rel_dev",
];

fn summary_md(t: &ErrorTable, tol: &str) -> String {
    let s = &t.summary;
    let mut md = String::new();
    if t.compared {
        md.push_str(&format!(
            "**Comparison:** {} legible printed entries compared, **{} agree** ({tol}); {} illegible or absent in the OCR; {} exempt. Largest |rel. dev.| {} (four-decimal relative errors are compared at their rounding).\n\n",
            s.compared,
            s.agree,
            s.illegible,
            s.exempt,
            short(s.max_abs_rel_dev, 3)
        ));
        let bad: Vec<String> = t
            .entries
            .iter()
            .filter(|e| e.agrees == Some(false))
            .map(|e| {
                format!(
                    "- mode {} {} {} {}: printed {} acoss {:.5e}",
                    e.mode,
                    e.parameter,
                    e.source.as_str(),
                    e.kind.as_str(),
                    e.printed.clone().unwrap_or_default(),
                    e.acoss
                )
            })
            .collect();
        if !bad.is_empty() {
            md.push_str(&format!("Disagreements:\n{}\n\n", bad.join("\n")));
        }
        let notes: Vec<String> = t
            .entries
            .iter()
            .filter_map(|e| {
                e.note.as_ref().filter(|n| n.as_str() != "as printed").map(|n| {
                    format!(
                        "- mode {} {}.{}{}: {n}",
                        e.mode,
                        e.parameter,
                        e.kind.as_str(),
                        e.source.as_str()
                    )
                })
            })
            .collect();
        if !notes.is_empty() {
            md.push_str(&format!(
                "OCR resolutions (printed text and cross-check):\n\n{}\n",
                notes.join("\n")
            ));
        }
    } else {
        md.push_str("**Comparison:** none — the options or the model differ from the report's inputs, so the printed values do not apply.\n");
    }
    md
}

/// The identification setup in a record.
pub fn setup_json(s: &NoiseSetup) -> Value {
    json!({
        "t_id_s": s.t_id_s, "u0": s.u0, "r0": s.r0, "w0": s.w0,
        "test_signal": s.test_signal.as_str(), "output": s.output.as_str(),
    })
}

/// The model in a record.
pub fn model_json(lm: &SourcedModel) -> Value {
    json!({"name": lm.model.name, "source": lm.source, "n_modes": lm.model.n_modes(), "ilas": lm.model.ilas})
}

/// An error table of the report (6-1a..6-4): printed values beside acoss's exact or
/// approximate errors.
pub fn error_table(
    table_id: &str,
    printed: &PrintedErrorTable,
    lm: &SourcedModel,
    setup: &NoiseSetup,
    compare: bool,
) -> Result<TableStudy<Value>, IdentError> {
    let exact = printed.analysis == "exact";
    let t = if exact {
        exact_table(printed, &lm.model, setup, compare)
    } else {
        approximate_table(printed, &lm.model, setup, compare)
    }?;
    let tol = if exact {
        "within 0.5 % or the printed rounding"
    } else {
        "within 0.1 % or the printed rounding"
    };
    let mut notes = String::new();
    notes.push_str(&format!(
        "Inputs: {} ({}), T_ID = {} s, U0 = {:e}, R0 = {:e}, W0 = {:e}, {} / {}. Printed values: `assets/printed/table-{}.toml` (seed lines {}).\n\n",
        lm.model.name,
        lm.source,
        setup.t_id_s,
        setup.u0,
        setup.r0,
        setup.w0,
        setup.test_signal.label(),
        setup.output.as_str(),
        if table_id.starts_with("6-1") { "6-1" } else { table_id },
        printed.lines
    ));
    if exact {
        notes.push_str("Relative c errors are normalised by |c3| as the report prints them (the text says |c|; see the asset's header).\n\n");
    }
    notes.push_str(&summary_md(&t, tol));
    if !t.ratios.is_empty() {
        notes.push_str("\nRATIO, condition (6-1) — not comparable: the report's sum over lower modes includes rigid-body and unpublished modes.\n\n| mode | printed | acoss (published modes) |\n|---|---|---|\n");
        for r in &t.ratios {
            notes.push_str(&format!(
                "| {} | {} | {:.4} |\n",
                r.mode,
                r.printed.clone().unwrap_or_default(),
                r.acoss
            ));
        }
    }
    Ok(TableStudy {
        title: format!("Table {table_id} — {} (printed vs acoss)", printed.title),
        header: HEADER.iter().map(|s| s.to_string()).collect(),
        rows: table_rows(&t),
        notes_md: notes,
        record: json!({
            "title": printed.title,
            "inputs": {"setup": setup_json(setup), "model": model_json(lm), "printed_source": printed.lines},
            "headline": t.summary,
            "comparison": t.entries,
            "ratios": t.ratios,
        }),
    })
}

fn worst_table(
    t: ErrorTable,
    id: &str,
    title: &str,
    setups: &[NoiseSetup],
    lm: &SourcedModel,
    note: &str,
) -> TableStudy<Value> {
    let mut notes = String::from(note);
    notes.push_str("\n\n");
    notes.push_str(&summary_md(&t, "within the printed rounding"));
    TableStudy {
        title: format!("Table {id} — {title} (printed vs acoss)"),
        header: HEADER.iter().map(|s| s.to_string()).collect(),
        rows: table_rows(&t),
        notes_md: notes,
        record: json!({
            "title": title,
            "inputs": {"setups": setups.iter().map(setup_json).collect::<Vec<_>>(), "model": model_json(lm)},
            "headline": t.summary,
            "comparison": t.entries,
        }),
    }
}

/// Table 6-5: worst-case measurement-noise errors at T_ID = 300 s (TS1/position and
/// TS2/rate, or the given setup twice).
pub fn table_6_5(
    lm: &SourcedModel,
    setups: &[NoiseSetup; 2],
    printed: Option<&WorstCaseTables>,
) -> Result<TableStudy<Value>, IdentError> {
    let t = tables::table_6_5(&lm.model, setups, printed)?;
    let mut worst_modes: Vec<String> = Vec::new();
    for e in &t.entries {
        let s = format!("{}: mode {}", e.table, e.mode);
        if !worst_modes.contains(&s) {
            worst_modes.push(s);
        }
    }
    let printed_modes: Vec<String> = printed.map_or(vec![], |p| {
        p.table_6_5
            .column
            .iter()
            .map(|c| format!("{} {}: mode {}", c.test_signal, c.output, c.mode))
            .collect()
    });
    let note = format!(
        "acoss's worst modes: {}; printed: {}. Worst mode per column (largest of its relative errors), exact analysis at T_ID = 300 s. Relative c errors as Table 6-4 prints them (over |c3|). Test Signal 2 with rate sensors: the exact position/Test-Signal-1 Hessian with each mode's errors scaled by the Section 5 substitution √((U1/R1)/(U2ω²·ω²/R2)), which is what the printed column is (mode 10's Table 6-4 entries × 0.5/ω² /√300).",
        worst_modes.join(", "),
        if printed_modes.is_empty() {
            "not compared".to_string()
        } else {
            printed_modes.join(", ")
        }
    );
    Ok(worst_table(
        t,
        "6-5",
        "Worst-case results for stochastic error due to measurement noise, T_ID = 300 s",
        setups,
        lm,
        &note,
    ))
}

/// Table 6-6: worst-case process-noise errors.
pub fn table_6_6(
    lm: &SourcedModel,
    setup: &NoiseSetup,
    printed: Option<&WorstCaseTables>,
) -> Result<TableStudy<Value>, IdentError> {
    let t = tables::table_6_6(&lm.model, setup, printed)?;
    let note = "Worst mode (largest relative process-noise error), approximate analysis with SNR_W = ζω U0/W0 (the upper bound (5-45a)), W0 = 0.01 U0, T_ID = 300 s.";
    Ok(worst_table(
        t,
        "6-6",
        "Worst-case results for stochastic error due to process noise, T_ID = 300 s",
        std::slice::from_ref(setup),
        lm,
        note,
    ))
}

/// Table 6-7: exact vs approximate errors for the close pairs.
pub fn table_6_7(
    lm: &SourcedModel,
    setup: &NoiseSetup,
    printed: Option<&WorstCaseTables>,
) -> Result<TableStudy<Value>, IdentError> {
    let t = tables::table_6_7(&lm.model, setup, printed)?;
    let note = "Percent increase 100 (σ_exact/σ_approx − 1) of the measurement-noise errors (absolute, so independent of the normalisation) for the close pairs 29/30, 33/34, 36/37 (Δω/ω = 0.025, 0.013, 0.010 against 2ζ = 0.010). The `printed`/`acoss` columns are percentages; agreement is ±0.3 points.";
    Ok(worst_table(
        t,
        "6-7",
        "Percent increase in stochastic error due to close modal frequencies",
        std::slice::from_ref(setup),
        lm,
        note,
    ))
}

/// The truncation study: the lowest `n` modes of the truth identified (two-step
/// minimisation from the true values).
pub fn truncation_study(lm: &SourcedModel, setup: &NoiseSetup, n: usize) -> Result<(Vec<u32>, BiasStudy), IdentError> {
    let ids = lm.model.lowest_mode_ids(n);
    let study = truncation_bias(
        &lm.model,
        &ids,
        &ExactOptions::position(setup.u0, setup.r0),
        setup.t_id_s,
        &MinimizeOptions::default(),
    )?;
    Ok((ids, study))
}

const TRUNCATION_NOTE: &str = "The report's Table 6-8 used the 78 flexible modes of the NASTRAN model as truth and identified 21; that truth is not public. Here the truth is the published 21 modes (Tables 6-3/6-4) and the identification model is the 10 lowest of them, started at their true values and minimised with the report's two-step procedure (modified gradient on each ω², then Newton–Raphson). Biases are (estimate − truth); relative biases over ω², 2ζω, |b| or |c| (Table 6-8's definitions). σ is the 1σ stochastic error at T_ID from the inverse Hessian of J at the estimate.";

/// Table 6-8 in kind: biases of a truncated identification model.
pub fn table_6_8(lm: &SourcedModel, setup: &NoiseSetup, st: &BiasStudy) -> TableStudy<Value> {
    let header = [
        "mode",
        "parameter",
        "truth",
        "estimate",
        "abs_bias",
        "rel_bias",
        "sigma_at_t_id",
    ];
    let rows: Vec<Vec<String>> = st
        .params
        .iter()
        .map(|p| {
            vec![
                p.id.mode.to_string(),
                p.id.kind.name(),
                p.truth.map(fmt_num).unwrap_or_default(),
                fmt_num(p.estimate),
                p.abs_bias.map(fmt_num).unwrap_or_default(),
                p.rel_bias.map(|x| format!("{x:+.3e}")).unwrap_or_default(),
                fmt_num(p.sigma),
            ]
        })
        .collect();
    let notes = format!(
        "{TRUNCATION_NOTE}\n\nJ at the truth values {:.6e}, at the minimum {:.6e} (J of an empty model {:.6e}); {} Newton–Raphson iterations; condition number of the scaled Hessian {:.3e}.\n",
        st.j_start, st.j_min, st.j_empty, st.nr_iterations, st.condition
    );
    TableStudy {
        title: "Table 6-8 (in kind) — biases of a 10-mode model against the 21 published modes".into(),
        header: header.iter().map(|s| s.to_string()).collect(),
        rows,
        notes_md: notes,
        record: json!({
            "title": "Systematic errors (biases) from model truncation",
            "inputs": {"setup": setup_json(setup), "model": model_json(lm), "identified_modes": st.model_modes},
            "headline": {"j_start": st.j_start, "j_min": st.j_min, "nr_iterations": st.nr_iterations},
            "comparison": "not comparable: the report's 78-mode truth is not public",
            "biases": st.params,
        }),
    }
}

/// Table 6-9 in kind: the worst relative bias per parameter kind.
pub fn table_6_9(lm: &SourcedModel, setup: &NoiseSetup, st: &BiasStudy) -> TableStudy<Value> {
    let mut worst: Vec<(String, u32, f64)> = Vec::new();
    // The report's order first, then any other kind the model has.
    let mut kinds: Vec<String> = ["w2", "2zw", "b1", "b2", "b3", "c1", "c2", "c3"]
        .iter()
        .map(|s| s.to_string())
        .filter(|k| st.params.iter().any(|p| &p.id.kind.name() == k))
        .collect();
    for p in &st.params {
        let k = p.id.kind.name();
        if !kinds.contains(&k) {
            kinds.push(k);
        }
    }
    for name in kinds {
        if let Some(p) = st.params.iter().filter(|p| p.id.kind.name() == name).max_by(|a, b| {
            a.rel_bias
                .unwrap_or(0.0)
                .abs()
                .total_cmp(&b.rel_bias.unwrap_or(0.0).abs())
        }) {
            worst.push((name, p.id.mode, p.rel_bias.unwrap_or(f64::NAN)));
        }
    }
    let header = ["parameter", "worst_mode", "rel_bias_percent"];
    let rows = worst
        .iter()
        .map(|(n, m, b)| vec![n.clone(), m.to_string(), format!("{:+.4}", 100.0 * b)])
        .collect();
    TableStudy {
        title: "Table 6-9 (in kind) — worst-case relative biases, 10 of 21 published modes identified".into(),
        header: header.iter().map(|s| s.to_string()).collect(),
        rows,
        notes_md: format!(
            "{TRUNCATION_NOTE}\n\nThe report's Table 6-9 (78-mode truth) prints mode 28 with ≈0 (ω²), 21 % (2ζω) and up to 78 % in the influence coefficients; its frequency biases are at single-precision noise, as here.\n"
        ),
        record: json!({
            "title": "Worst-case biases of the truncation study",
            "inputs": {"setup": setup_json(setup), "model": model_json(lm), "identified_modes": st.model_modes},
            "headline": worst.iter().map(|(n, m, b)| json!({"parameter": n, "mode": m, "rel_bias": b})).collect::<Vec<_>>(),
            "comparison": "not comparable: the report's worst case (mode 28: 21 % in 2ζω) comes from the unpublished 78-mode truth",
        }),
    }
}

fn guide(at: f64, label: &str) -> Guide {
    Guide {
        at,
        label: label.into(),
    }
}

/// Fig. 5-3: J(ω²), its gradient and Hessian for one mode; the Newton–Raphson and gradient
/// regions against (5-31), (5-32).
pub fn fig_5_3(zeta: f64) -> Result<FigureStudy<Value>, IdentError> {
    let x: Vec<f64> = (0..=600).map(|k| 0.94 + 0.3 * k as f64 / 600.0).collect();
    let r = frequency_region(zeta, &x)?;
    let zero = vec![0.0; x.len()];
    let jmax = r.j.iter().cloned().fold(0.0, f64::max);
    let dmax = r.dj.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let hmax = r.d2j.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let mut pj = LinePanel::new(
        "j",
        "expected likelihood J(ω²) (normalised by ½‖G*‖²)",
        Quantity::new("J / ½‖G*‖²", "", "j_normalised"),
    );
    pj.y_range_hint = Some((0.0, (jmax * 1.1).max(1e-9)));
    pj.y_step_hint = Some(0.5);
    pj.curves = vec![Curve::series(0, "J(ω²)", "j_normalised", r.j.clone())];
    pj.x_guides = vec![
        guide(r.gradient_upper, "max of J: gradient limit"),
        guide(1.0 + 4.0 * zeta.powf(2.0 / 3.0), "1+4ζ^(2/3) (5-32b)"),
    ];
    let mut pd = LinePanel::new("dj", "∂J/∂ω² (× ω*²)", Quantity::new("∂J/∂ω²", "", "dj"));
    pd.y_range_hint = Some((-1.1 * dmax, 1.1 * dmax));
    pd.curves = vec![
        Curve::series(1, "∂J/∂ω²", "dj", r.dj.clone()),
        Curve::reference(2, "zero", "zero_dj", zero.clone()).with_dash(Dash::Dotted),
    ];
    let mut ph = LinePanel::new(
        "d2j",
        "∂²J/∂(ω²)² (× ω*⁴): Newton–Raphson converges where > 0",
        Quantity::new("∂²J/∂(ω²)²", "", "d2j"),
    );
    ph.y_range_hint = Some((-1.1 * hmax, 1.1 * hmax));
    ph.curves = vec![
        Curve::series(2, "∂²J/∂(ω²)²", "d2j", r.d2j.clone()),
        Curve::reference(2, "zero", "zero_d2j", zero).with_dash(Dash::Dotted),
    ];
    ph.x_guides = vec![
        guide(r.nr_region.0, &format!("NR edge {}", short(r.nr_region.0, 5))),
        guide(r.nr_region.1, &format!("NR edge {}", short(r.nr_region.1, 5))),
        guide(r.nr_region_analytic.0, "1−2ζ (5-31)"),
        guide(r.nr_region_analytic.1, "1+2ζ (5-31)"),
    ];
    let about = format!(
        "Reproduces **ACOSS-16 Fig. 5-3** (a sketch in the report) with exact curves: one SISO mode G* = b²/(s²+2ζω*s+ω*²) identified by G = b²/(s²+2ζω*s+ω²), only ω² free (5-30). J and its partials come from the closed-form 2×2 Lyapunov pair terms.\n\n- Newton–Raphson region (∂²J > 0): **{:.5} < x < {:.5}**, i.e. |x − 1| < {:.3}ζ; the report's (5-31) prints |x − 1| < 2ζ ({:.4}..{:.4}), which lies inside (exact edge 4ζ/√3 as ζ → 0).\n- Gradient method: converges from below for any start (5-32a): {}; from above until the maximum of J at x = {:.4} (report (5-32b): 1 + 4ζ^(2/3) = {:.4}).\n\nVertical lines mark the exact and printed edges.\n",
        r.nr_region.0,
        r.nr_region.1,
        (r.nr_region.1 - 1.0) / zeta,
        r.nr_region_analytic.0,
        r.nr_region_analytic.1,
        r.gradient_converges_from_below,
        r.gradient_upper,
        r.gradient_upper_analytic
    );
    Ok(FigureStudy {
        caption: "Identifiability region for the ω² parameter (ζ = 0.005)".into(),
        about_md: about,
        record: json!({
            "inputs": {"zeta": zeta, "model": "one SISO mode, ω* = 1, b = 1, U0 = R0 = 1"},
            "headline": {"nr_region": r.nr_region, "gradient_upper": r.gradient_upper, "gradient_from_below": r.gradient_converges_from_below},
            "comparison": [
                {"report": "(5-31) NR converges for |ω²_start/ω*² − 1| < 2ζ", "printed": r.nr_region_analytic, "acoss": r.nr_region, "note": "exact edges are 1 ± 4ζ/√3 to leading order; the printed region is inside"},
                {"report": "(5-32b) gradient converges from above for x − 1 < 4ζ^(2/3)", "printed": r.gradient_upper_analytic, "acoss": r.gradient_upper},
                {"report": "(5-32a) gradient converges from below", "acoss": r.gradient_converges_from_below},
            ],
        }),
        figure: FigureData::single(Part::Lines(LinePlot {
            x: Quantity::new("ω² / ω*²", "", "omega2_ratio"),
            x_scale: Scale::Linear,
            x_range_hint: Some((x[0], *x.last().unwrap_or(&x[0]))),
            xs: x,
            panels: vec![pj, pd, ph],
            timeline: Timeline::None,
        })),
    })
}

/// Fig. 5-4: the region of positive-definite Hessian in (2ζω, b) and its inscribed circle.
pub fn fig_5_4(zeta: f64) -> Result<FigureStudy<Value>, IdentError> {
    let grid: Vec<f64> = (0..=40).map(|k| 0.2 + 0.05 * k as f64).collect();
    let r = damping_gain_region(zeta, &grid, &grid)?;
    let u: Vec<f64> = (0..=800).map(|k| 0.2 + 2.0 * k as f64 / 800.0).collect();
    let analytic: Vec<f64> = u.iter().map(|u| u * u / (1.0 + u)).collect();
    let numeric = pd_boundary(zeta, &u)?;
    let max_dev = u
        .iter()
        .zip(&numeric)
        .map(|(uu, v)| (v - uu * uu / (1.0 + uu)).abs())
        .fold(0.0, f64::max);
    let circle = |rad: f64, upper: bool| -> Vec<f64> {
        u.iter()
            .map(|&uu| {
                let d = rad * rad - (uu - 1.0).powi(2);
                if d < 0.0 {
                    f64::NAN
                } else if upper {
                    1.0 + d.sqrt()
                } else {
                    1.0 - d.sqrt()
                }
            })
            .collect()
    };
    let mut p = LinePanel::new(
        "region",
        "positive-definite Hessian above the boundary",
        Quantity::new("b / b*", "", "v_gain_ratio"),
    );
    p.y_range_hint = Some((0.0, 2.2));
    p.y_step_hint = Some(0.2);
    let inscribed = format!("largest inscribed circle r = {:.4}", r.inscribed_radius);
    p.curves = vec![
        Curve::series(0, "PD boundary v = u²/(1+u) (derived)", "v_boundary_analytic", analytic),
        Curve::reference(
            3,
            "PD boundary from the exact Hessian (bisection, dashed)",
            "v_boundary_numeric",
            numeric,
        )
        .with_dash(Dash::Dashed),
        Curve::reference(
            1,
            inscribed.clone(),
            "inscribed_upper",
            circle(r.inscribed_radius, true),
        )
        .with_dash(Dash::Dashed),
        Curve::reference(
            1,
            format!("{inscribed} (lower half)"),
            "inscribed_lower",
            circle(r.inscribed_radius, false),
        )
        .with_dash(Dash::Dashed),
        Curve::reference(
            0,
            "report: circle of radius 0.4",
            "report_circle_upper",
            circle(0.4, true),
        )
        .with_dash(Dash::Dotted),
        Curve::reference(
            0,
            "report: circle of radius 0.4 (lower half)",
            "report_circle_lower",
            circle(0.4, false),
        )
        .with_dash(Dash::Dotted),
    ];
    p.marks = vec![Mark {
        x: 1.0,
        y: 1.0,
        label: "truth".into(),
        hover: "truth: 2ζω = (2ζω)*, b = b*".into(),
    }];
    let about = format!(
        "Reproduces **ACOSS-16 Fig. 5-4** (a sketch in the report): one SISO mode with ω known, 2ζω and b free (5-33). With u = 2ζω/(2ζω)* and v = b/b*, J is proportional to v²/(2u) − 2v/(1+u) + ½ and the Hessian is positive definite exactly **above v = u²/(1+u)** (derived here; independent of ζ). The exact Hessian (bisection, dashed) lies on that curve. The largest circle about the truth inside the region has radius **{:.4}** (analytic {:.4}) — the report's \"circle of radius 0.4\". Steepest descent from a 5×5 grid of starts reaches the truth from every start: {} (\"the gradient method's region of convergence would correspond to the whole plane\").\n",
        r.inscribed_radius, r.inscribed_radius_analytic, r.single_minimum
    );
    Ok(FigureStudy {
        caption: "Identifiability region for the 2ζω and b parameters".into(),
        about_md: about,
        record: json!({
            "inputs": {"zeta": zeta},
            "headline": {"inscribed_radius": r.inscribed_radius, "inscribed_radius_analytic": r.inscribed_radius_analytic, "gradient_converges_everywhere": r.single_minimum, "max_abs_dev_numeric_vs_analytic_boundary": max_dev},
            "comparison": [{"report": "the circle of radius 0.4 is the practical region of convergence", "printed": 0.4, "acoss": r.inscribed_radius}],
        }),
        figure: FigureData::single(Part::Lines(LinePlot {
            x: Quantity::new("2ζω / (2ζω)*", "", "u_damping_ratio"),
            x_scale: Scale::Linear,
            x_range_hint: Some((0.2, 2.2)),
            xs: u,
            panels: vec![p],
            timeline: Timeline::None,
        })),
    })
}

/// The loop gain line of Figs 5-8..5-13.
#[derive(Debug, Clone)]
pub enum LoopLine {
    /// None (a user's model).
    None,
    /// 1/(kω) of the baseline rate feedback.
    RateGain(f64),
    /// 1/σ_max(K(jω)) of an LQG compensator, with its q.
    Compensator(Vec<f64>, f64),
}

/// Figs 5-8..5-13: σ(G) with the transfer-function error bounds ℓa° and √(R0/W0) for both
/// test signals at T_ID.
#[allow(clippy::too_many_arguments)]
pub fn tf_bounds(
    reproduces: &str,
    caption: &str,
    lm: &SourcedModel,
    setups: &[NoiseSetup; 2],
    c: f64,
    omega_range: (f64, f64),
    n_grid: usize,
    loop_line: &LoopLine,
    report_baseline: bool,
) -> FigureStudy<Value> {
    let model = &lm.model;
    let omega = log_grid_with_modes(model, omega_range.0, omega_range.1, n_grid);
    let loop_values = match loop_line {
        LoopLine::Compensator(v, _) if v.len() == omega.len() => Some(v.clone()),
        LoopLine::RateGain(k) => Some(omega.iter().map(|w| 1.0 / (k * w)).collect()),
        _ => None,
    };
    let sigma = ModalResponse::new(&model.with_output_kind(OutputKind::Position)).singular_values(&omega);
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
    let mut la = Vec::new();
    let mut rw = Vec::new();
    for (k, s) in setups.iter().enumerate() {
        let ts = s.test_signal;
        let b = bounds(s, ZETA0, c, &omega);
        let tsn = if ts == TestSignal::Ts1 { "TS1" } else { "TS2" };
        let dash = if ts == TestSignal::Ts1 {
            Dash::Dashed
        } else {
            Dash::DashDot
        };
        curves.push(Curve {
            name: format!("ℓa° {tsn} (TF_re = 1)"),
            csv: format!("l_a_{}_db", ts.as_str()),
            tone: Tone::Reference(if k == 0 { 0 } else { 1 }),
            dash,
            y: b.l_a.iter().map(|v| to_db(*v)).collect(),
        });
        curves.push(Curve {
            name: format!("√(R0/W0) {tsn}"),
            csv: format!("sqrt_r0_over_w0_{}_db", ts.as_str()),
            tone: Tone::Muted,
            dash,
            y: b.r_over_w.iter().map(|v| to_db(*v)).collect(),
        });
        la.push(b.l_a);
        rw.push(b.r_over_w);
    }
    let mut loop_text = "";
    if let Some(v) = &loop_values {
        let name = match loop_line {
            LoopLine::RateGain(k) => {
                loop_text = "Solid teal: 1/k of the nominal rate-feedback design (k = 1e5, Section 6), 1/(kω) at the position level.";
                format!("1/k (rate feedback k = {})", short(*k, 3))
            }
            LoopLine::Compensator(_, q) => {
                loop_text = "Solid teal: 1/σ_max(K(jω)) of the Section 6 LQG compensator (`fig-6-17`; 16-mode ROM of the published modes, q = 1e9): modes above it have loop gain above 1.";
                format!("1/σ_max(K) (LQG design, q = {q:.0e})")
            }
            LoopLine::None => String::new(),
        };
        curves.push(Curve {
            name,
            csv: "inverse_gain_db".into(),
            tone: Tone::Reference(3),
            dash: Dash::Solid,
            y: v.iter().map(|x| to_db(*x)).collect(),
        });
    }
    let s1 = sigma.curve(0);
    let mut peaks = Vec::new();
    for m in &model.modes {
        let Some(i) = omega.iter().position(|w| *w == m.omega_rad_per_s) else {
            continue;
        };
        peaks.push(json!({
            "mode": m.id, "omega_rad_per_s": m.omega_rad_per_s, "sigma1_db": to_db(s1[i]),
            "above_l_a_ts1": s1[i] > la[0][i], "above_l_a_ts2": s1[i] > la[1][i],
            "above_sqrt_r_over_w_ts1": s1[i] > rw[0][i],
        }));
    }
    let lr = bounds(&setups[0], ZETA0, c, &[1.0, 100.0]).l_r;
    let top = curves
        .iter()
        .flat_map(|c| c.y.iter())
        .filter(|v| v.is_finite())
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max);
    let top = ((top + 10.0) / 20.0).ceil() * 20.0;
    let mut panel = LinePanel::new(
        "sigma",
        "singular values of G(jω) and the error bounds",
        Quantity::new(
            "σ(G)",
            format!("dB re 1 {}", super::sigma::gain_unit(model, 0, 0)),
            "db",
        ),
    );
    panel.y_range_hint = Some((top - 200.0, top));
    panel.y_step_hint = Some(20.0);
    panel.marks = super::mode_marks(model, &omega, &sigma.curve_db(0), "σ₁ (dB)");
    panel.curves = curves;
    let output = setups[0].output;
    let about = format!(
        "Reproduces **{reproduces}** for T_ID = {} s: σ(G(jω)) of the position-level model with the bounds of (5-61..5-64). Dark lines: the lower bound ℓa° = √(c R0/(U0 ζ0 ω T_ID)) (a mode peak above it has a relative transfer-function error below 1); grey lines: √(R0/W0), above which the error stops improving (floor ℓr° = √(c W0/(U0 ζ0 ω T_ID)) = {} at 1 rad/s, {} at 100 rad/s). Dashed: Test Signal 1; dash-dot: Test Signal 2 (U0 = U2ω², W0 = W2ω²); {} sensor noise reflected to the position level (R0/ω^(2k)). c = {c}, ζ0 = {ZETA0}. {loop_text}\n\n**Differs from the report:** published modes only.\n",
        setups[0].t_id_s,
        short(lr[0], 3),
        short(lr[1], 3),
        output.as_str(),
    );
    FigureStudy {
        caption: caption.into(),
        about_md: about,
        record: json!({
            "inputs": {"setups": setups.iter().map(setup_json).collect::<Vec<_>>(), "c": c, "zeta0": ZETA0, "model": model_json(lm)},
            "headline": {"l_r_at_1_rad_s": lr[0], "l_r_at_100_rad_s": lr[1], "mode_peaks": peaks},
            "comparison": if report_baseline {
                json!([{"report": "The relative error ℓr in each case is limited to ~22% at ω = 1 r/s and ~2.2% at ω = 100 r/s", "printed": [0.22, 0.022], "acoss": lr}])
            } else { json!([]) },
        }),
        figure: FigureData::single(Part::Lines(LinePlot {
            x: Quantity::omega(),
            x_scale: Scale::Log10,
            x_range_hint: Some((omega[0], omega[omega.len() - 1])),
            xs: omega,
            panels: vec![panel],
            timeline: Timeline::None,
        })),
    }
}

/// The coefficient c of (5-58a)/(5-60) for a model.
pub fn bounds_coefficient(lm: &SourcedModel) -> f64 {
    let m = &lm.model;
    coefficient(Structure::of(m), m.n_inputs(), m.n_outputs(), None)
}

/// Fig. 6-3: J per identification-model order, all parameters re-estimated vs add one mode
/// at a time.
pub fn fig_6_3(lm: &SourcedModel, setup: &NoiseSetup, n: usize) -> Result<FigureStudy<Value>, IdentError> {
    // Orders below the truth's: at the truth's own order J = 0 (log₁₀ J = −∞).
    let order = lm.model.lowest_mode_ids(n.min(lm.model.n_modes().saturating_sub(1)));
    if order.is_empty() {
        return Err(IdentError::InvalidModel(format!(
            "{}: the order sweep of Fig. 6-3 fits models with fewer modes than the truth: it needs a truth of at least 2 modes (this one has {})",
            lm.source,
            lm.model.n_modes()
        )));
    }
    let opts = ExactOptions::position(setup.u0, setup.r0);
    let pts = order_sweep(&lm.model, &order, &opts, &MinimizeOptions::default())?;
    let j0 = ExpectedLikelihood::new(&lm.model, &lm.model.with_modes(&order[..1]), &opts)?.scale();
    let x: Vec<f64> = pts.iter().map(|p| p.n_modes as f64).collect();
    let all: Vec<f64> = pts.iter().map(|p| p.j_all / j0).collect();
    let add: Vec<f64> = pts.iter().map(|p| p.j_add_one / j0).collect();
    // J = 0 (a model that reproduces the truth to rounding) has no logarithm: a gap.
    let log = |v: &f64| if *v > 0.0 { v.log10() } else { f64::NAN };
    let log_all: Vec<f64> = all.iter().map(log).collect();
    let log_add: Vec<f64> = add.iter().map(log).collect();
    let mut p = LinePanel::new(
        "likelihood",
        "minimum of J relative to J with no model (log₁₀)",
        Quantity::new("log₁₀ J / J(no model)", "", "log10_j_ratio"),
    );
    p.y_step_hint = Some(1.0);
    p.curves = vec![
        Curve::series(0, "all parameters re-estimated", "log10_j_all_ratio", log_all.clone()),
        Curve::reference(1, "add one mode at a time", "log10_j_add_one_ratio", log_add).with_dash(Dash::Dashed),
    ];
    p.marks = pts
        .iter()
        .zip(&log_all)
        .map(|(q, &y)| Mark {
            x: q.n_modes as f64,
            y,
            label: format!("+{}", q.added),
            hover: format!(
                "{} modes (added mode {}): J/J(no model) = {}",
                q.n_modes,
                q.added,
                short(10f64.powf(y), 4)
            ),
        })
        .collect();
    let about = format!(
        "Reproduces **ACOSS-16 Fig. 6-3** in kind. Truth: the {} modes of `{}` (the report's truth had 78 modes; not public). Modes are added from low to high frequency ({:?}); J = (I* − const)/T is the expected squared output error per unit time, shown relative to J with no model (½‖G*‖² with U0 = {:e}, R0 = {:e}). Solid: all parameters re-estimated (two-step minimisation); dashed: \"add one mode at a time\" (only the new mode estimated). The two agree, as the report found for up to 10 modes.\n",
        lm.model.n_modes(),
        lm.model.name,
        order,
        setup.u0,
        setup.r0
    );
    let n_max = order.len() as f64;
    Ok(FigureStudy {
        caption: "Expected negative log likelihood I* against identification-model order".into(),
        about_md: about,
        record: json!({
            "inputs": {"setup": setup_json(setup), "model": model_json(lm), "order": order},
            "headline": pts,
            "comparison": [{"report": "I* decreases as another mode is added; add-one-at-a-time gives essentially the same results for up to 10 modes", "acoss_monotone": all.windows(2).all(|w| w[1] < w[0]), "acoss_max_diff_add_one_over_j1": all.iter().zip(&add).map(|(a, b)| (b - a).abs() / all[0]).fold(0.0, f64::max)}],
        }),
        figure: FigureData::single(Part::Lines(LinePlot {
            x: Quantity::new("identification-model modes", "", "n_modes"),
            x_scale: Scale::Linear,
            x_range_hint: Some((0.5, n_max + 0.5)),
            xs: x,
            panels: vec![p],
            timeline: Timeline::None,
        })),
    })
}

/// A parameter group of the error charts: CSV stem, label, which parameters it holds.
type Group = (&'static str, &'static str, fn(ParamKind) -> bool);

/// The groups the error charts plot: ω², 2ζω, b and (non-ILAS models) c.
fn param_groups(structure: Structure) -> Vec<Group> {
    let groups: Vec<Group> = vec![
        ("w2", "ω²", |k| k == ParamKind::Omega2),
        ("2zw", "2ζω", |k| k == ParamKind::TwoZetaOmega),
        ("b", "b (largest element)", |k| {
            matches!(k, ParamKind::B(_) | ParamKind::Cb)
        }),
        ("c", "c (largest element)", |k| matches!(k, ParamKind::C(_))),
    ];
    groups
        .into_iter()
        .filter(|g| structure == Structure::NonIlas || g.0 != "c")
        .collect()
}

/// The per-mode relative 1σ errors (Table 5-4 kind) as bars: one panel per parameter kind,
/// measurement noise R, process noise W and total T per mode.
pub fn error_chart(lm: &SourcedModel, setup: &NoiseSetup, comparison: Value) -> Result<FigureStudy<Value>, IdentError> {
    let model = &lm.model;
    let mut acc = approximate_errors(model, setup)?;
    let structure = Structure::of(model);
    acc.sort_by(|a, b| a.omega_rad_per_s.total_cmp(&b.omega_rad_per_s));
    let groups = param_groups(structure);
    let sources = [Source::R, Source::W, Source::T];
    let mut panels = Vec::new();
    let mut max_rel = 0.0f64;
    for (gname, glabel, sel) in &groups {
        let mut series = Vec::new();
        for (si, &src) in sources.iter().enumerate() {
            let values: Vec<f64> = acc
                .iter()
                .map(|a| {
                    let v = a
                        .params
                        .iter()
                        .filter(|p| sel(p.kind))
                        .map(|p| p.rel.get(src))
                        .fold(0.0, f64::max);
                    max_rel = max_rel.max(v);
                    if v > 0.0 { v } else { f64::NAN }
                })
                .collect();
            series.push(BarSeries {
                name: match src {
                    Source::R => "measurement noise (R)",
                    Source::W => "process noise (W)",
                    Source::T => "total (T)",
                }
                .into(),
                csv: format!("rel_{gname}_{}", src.as_str()),
                tone: Tone::Series(si),
                values,
            });
        }
        panels.push(BarPanel {
            name: (*gname).to_string(),
            title: format!("relative 1σ error of {glabel}"),
            value: Quantity::new(format!("σ/|{glabel}|"), "", format!("rel_{gname}")),
            scale: Scale::Log10,
            series,
            guides: vec![Guide {
                at: 1.0,
                label: "relative error = 1".into(),
            }],
        });
    }
    let tf: Vec<Value> = acc
        .iter()
        .map(|a: &ModeAccuracy| {
            let t = tf_relative_error(a, structure, |b| b.t);
            json!({"mode": a.mode, "tf_re_total": t, "t_for_tf_re_1_s": time_for(t, setup.t_id_s, 1.0), "t_for_tf_re_0_1_s": time_for(t, setup.t_id_s, 0.1)})
        })
        .collect();
    let about = format!(
        "The approximate (one-mode-at-a-time) errors of Table 5-4{} for `{}` ({}), {} with {} sensors, U0 = {:e}, R0 = {:e}, W0 = {:e}, T_ID = {} s. One group of bars per mode, in order of frequency: measurement noise R, process noise W and the total T; b and c show the largest element's error (relative to |b|, |c|). The dashed line is a relative error of 1. Errors scale as 1/√T_ID. The JSON lists each mode's relative transfer-function error (5-50) and the identification times for TF_re < 1 and < 0.1.\n",
        if structure == Structure::NonIlas { "b" } else { "a" },
        model.name,
        lm.source,
        setup.test_signal.label(),
        setup.output.as_str(),
        setup.u0,
        setup.r0,
        setup.w0,
        setup.t_id_s
    );
    Ok(FigureStudy {
        caption: format!("relative identification errors per mode, T_ID = {} s", setup.t_id_s),
        about_md: about,
        record: json!({
            "inputs": {"setup": setup_json(setup), "model": model_json(lm)},
            "headline": {"max_relative_error": max_rel, "tf_re": tf},
            "comparison": comparison,
        }),
        figure: FigureData::single(Part::Bars(BarPlot {
            category: Quantity::new("mode", "", "mode"),
            categories: acc.iter().map(|a| a.mode.to_string()).collect(),
            panels,
        })),
    })
}

/// Section 6 (6-2): identification times for TF_re < 1 / 0.1 of the baseline's roll modes,
/// against the printed values.
pub fn baseline_times(lm: &SourcedModel) -> Result<Value, IdentError> {
    let model = &lm.model;
    let report = NoiseSetup::report(TestSignal::Ts1, OutputKind::Position);
    let roll_ids = model.group("roll").map(|g| g.modes.clone()).unwrap_or_default();
    let roll = approximate_errors(&model.with_modes(&roll_ids).siso(0, 0), &report)?;
    let all = approximate_errors(model, &report)?;
    let tf = |acc: &[ModeAccuracy], id: u32| {
        acc.iter()
            .find(|a| a.mode == id)
            .map_or(f64::NAN, |a| tf_relative_error(a, Structure::Ilas, |b| b.t))
    };
    Ok(json!([
        {"report": "mode 10, roll axis: T_ID for TF_re < 1 ≈ 87 s (6-2)", "printed_s": 87.0, "acoss_s": time_for(tf(&roll, 10), 1.0, 1.0)},
        {"report": "mode 10, roll axis: 87 × 10² = 8700 s for TF_re < 0.1", "printed_s": 8700.0, "acoss_s": time_for(tf(&roll, 10), 1.0, 0.1)},
        {"report": "mode 9: roughly 12 s and 1200 s for TF_re < 1 and < 0.1", "printed_s": [12.0, 1200.0], "acoss_s": [time_for(tf(&roll, 9), 1.0, 1.0), time_for(tf(&roll, 9), 1.0, 0.1)]},
        {"report": "mode 10, all axes (Table 6-2): ≈ 112 s", "printed_s": 112.0, "acoss_s": time_for(tf(&all, 10), 1.0, 1.0)},
    ]))
}

/// Exact (all modes coupled, the Table 6-4 method) against approximate (one mode at a
/// time, Table 5-4) relative 1σ errors due to measurement noise, per mode of the user's
/// model, as bars. The exact errors come from the expected-likelihood Hessian of every
/// parameter ([`tables::exact_mode_errors`], with the Section 5 substitution for other
/// test signals and sensors); the approximate ones ignore the coupling of neighbouring
/// modes, so a ratio far from 1 marks modes that cannot be identified one at a time.
pub fn exact_error_chart(lm: &SourcedModel, setup: &NoiseSetup) -> Result<FigureStudy<Value>, IdentError> {
    let model = &lm.model;
    let structure = Structure::of(model);
    let (exact, info) = tables::exact_mode_errors_with_info(model, setup)?;
    let mut approx = approximate_errors(model, setup)?;
    approx.sort_by(|a, b| a.omega_rad_per_s.total_cmp(&b.omega_rad_per_s));
    let groups = param_groups(structure);
    let mut panels = Vec::new();
    let mut rows = Vec::new();
    let mut worst_ratio = (1.0f64, 0u32, "");
    for (gname, glabel, sel) in &groups {
        let mut ex_v = Vec::new();
        let mut ap_v = Vec::new();
        for a in &approx {
            let m = model
                .mode(a.mode)
                .ok_or_else(|| IdentError::InvalidModel(format!("mode {} missing", a.mode)))?;
            let ap = a
                .params
                .iter()
                .filter(|p| sel(p.kind))
                .map(|p| p.rel.r)
                .fold(0.0, f64::max);
            let ex = exact
                .get(&a.mode)
                .map(|list| {
                    list.iter()
                        .filter(|(k, _, _)| sel(*k))
                        .map(|(k, nominal, abs)| {
                            let norm = match k {
                                ParamKind::Omega2 | ParamKind::TwoZetaOmega | ParamKind::Cb => nominal.abs(),
                                ParamKind::B(_) => m.b_norm(),
                                ParamKind::C(_) => m.c_norm(),
                            };
                            if norm > 0.0 { abs / norm } else { 0.0 }
                        })
                        .fold(0.0, f64::max)
                })
                .unwrap_or(0.0);
            if ap > 0.0 && ex > 0.0 {
                let ratio = ex / ap;
                if (ratio.ln()).abs() > worst_ratio.0.ln().abs() {
                    worst_ratio = (ratio, a.mode, glabel);
                }
            }
            rows.push(json!({"mode": a.mode, "parameter": glabel, "exact_rel": ex, "approximate_rel": ap}));
            ex_v.push(if ex > 0.0 { ex } else { f64::NAN });
            ap_v.push(if ap > 0.0 { ap } else { f64::NAN });
        }
        panels.push(BarPanel {
            name: (*gname).to_string(),
            title: format!("relative 1σ error of {glabel} (measurement noise)"),
            value: Quantity::new(format!("σ/|{glabel}|"), "", format!("rel_{gname}")),
            scale: Scale::Log10,
            series: vec![
                BarSeries {
                    name: "exact (all modes coupled)".into(),
                    csv: format!("exact_rel_{gname}"),
                    tone: Tone::Series(0),
                    values: ex_v,
                },
                BarSeries {
                    name: "approximate (one mode at a time)".into(),
                    csv: format!("approx_rel_{gname}"),
                    tone: Tone::Series(1),
                    values: ap_v,
                },
            ],
            guides: vec![Guide {
                at: 1.0,
                label: "relative error = 1".into(),
            }],
        });
    }
    let about = format!(
        "Exact identifiability (the method of Table 6-4: the Hessian of the expected likelihood with every parameter of every mode free, its inverse giving the 1σ errors after T_ID) against the approximate one-mode-at-a-time errors (Table 5-4) of `{}` ({}; {} modes, {}×{}), {} with {} sensors, U0 = {}, R0 = {}, T_ID = {} s. Measurement-noise errors only (the exact analysis of the report has no process noise). b and c show the largest element's error relative to |b| and |c|. Largest exact/approximate ratio: {} (mode {}, {}). {}\n",
        model.name,
        lm.source,
        model.n_modes(),
        model.n_outputs(),
        model.n_inputs(),
        setup.test_signal.label(),
        setup.output.as_str(),
        short(setup.u0, 4),
        short(setup.r0, 4),
        short(setup.t_id_s, 4),
        short(worst_ratio.0, 3),
        worst_ratio.1,
        worst_ratio.2,
        if info.all_pairs_kept {
            "Every mode pair is coupled in the Fisher information (the dense inverse).".to_string()
        } else {
            format!(
                "The Fisher information keeps every mode pair within {} modes in frequency order ({} super-blocks, block-tridiagonal inverse); estimated truncation error of the 1σ errors below {} (relative).",
                info.block_modes,
                info.n_blocks,
                short(info.truncation_estimate.unwrap_or(0.0), 2)
            )
        }
    );
    Ok(FigureStudy {
        caption: format!(
            "exact vs approximate identification errors per mode, T_ID = {} s",
            short(setup.t_id_s, 4)
        ),
        about_md: about,
        record: json!({
            "inputs": {"setup": setup_json(setup), "model": model_json(lm)},
            "headline": {"worst_exact_over_approximate": {"ratio": worst_ratio.0, "mode": worst_ratio.1, "parameter": worst_ratio.2}, "fisher_inverse": info},
            "errors": rows,
        }),
        figure: FigureData::single(Part::Bars(BarPlot {
            category: Quantity::new("mode", "", "mode"),
            categories: approx.iter().map(|a| a.mode.to_string()).collect(),
            panels,
        })),
    })
}
