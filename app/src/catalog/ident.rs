//! Identifiability items of ACOSS-16 Sections 5 and 6: Tables 6-1a..6-9, Figs 5-3, 5-4,
//! 5-8..5-13, 6-3 and per-mode error charts.

use super::sigma::{N_GRID, OMEGA_RANGE};
use super::{Entry, Kind, Product, Status, Table, json_header};
use crate::context::{Ctx, LoadedModel};
use crate::error::BadInput;
use acoss_analyses::freq::{ModalResponse, log_grid_with_modes, to_db};
use acoss_analyses::ident::approx::approximate_errors;
use acoss_analyses::ident::bias::{order_sweep, truncation_bias};
use acoss_analyses::ident::convergence::{damping_gain_region, frequency_region};
use acoss_analyses::ident::exact::ExactOptions;
use acoss_analyses::ident::minimize::MinimizeOptions;
use acoss_analyses::ident::tables::{self, ErrorTable, approximate_table, exact_table};
use acoss_analyses::ident::tf_error::{bounds, coefficient, tf_relative_error, time_for};
use acoss_analyses::ident::{IdentError, NoiseSetup, ParamKind, Source, Structure};
use acoss_analyses::model::OutputKind;
use acoss_analyses::printed::errors::{PrintedErrorTable, WorstCaseTables, parse_error_tables, parse_worst_case};
use acoss_analyses::section3::{Overlay, TestSignal};
use acoss_viz::figure::{Axis, Dash, Figure, Marker, Panel, REFERENCE_COLORS, Series, Style};
use acoss_viz::freq::{Reference, SigmaFigure, reference_style};
use serde_json::{Value, json};

const BASELINE: &str = "acoss2-baseline";
const ADVANCED: &str = "acoss2-advanced";
/// T_ID of Tables 6-5, 6-6, Figs 5-8..5-13 and the error charts (Section 5/6: 5 minutes).
const T_ID_300: f64 = 300.0;
/// Nominal damping of the bounds of Figs 5-8..5-13.
const ZETA0: f64 = 0.005;
/// Rate-feedback gain of the baseline nominal design (Section 6: k = 1e5 in each axis).
const BASELINE_RATE_GAIN: f64 = 1e5;

fn ident_err(e: IdentError) -> anyhow::Error {
    match e {
        IdentError::InvalidOption { .. } | IdentError::InvalidMode { .. } | IdentError::Mismatch(_) => {
            anyhow::Error::new(BadInput(e.to_string()))
        }
        other => anyhow::anyhow!(other),
    }
}

fn printed_tables() -> anyhow::Result<Vec<PrintedErrorTable>> {
    let mut v = Vec::new();
    for a in acoss_assets::ERROR_TABLES_PRINTED {
        v.extend(parse_error_tables(a.text).map_err(|e| anyhow::anyhow!("{}: {e}", a.path))?);
    }
    Ok(v)
}

fn printed_table(id: &str) -> anyhow::Result<PrintedErrorTable> {
    printed_tables()?
        .into_iter()
        .find(|t| t.id == id)
        .ok_or_else(|| anyhow::anyhow!("no printed table {id}"))
}

fn worst_case() -> anyhow::Result<WorstCaseTables> {
    let a = acoss_assets::TABLES_6_5_6_7_PRINTED;
    parse_worst_case(a.text).map_err(|e| anyhow::anyhow!("{}: {e}", a.path))
}

/// The catalogue entries.
pub fn entries() -> Vec<Entry> {
    let t = |id: &'static str, reproduces: &'static str, note: &'static str, run: super::RunFn| Entry {
        id,
        reproduces,
        kind: Kind::Table,
        status: Status::Reproduced,
        note,
        run: Some(run),
    };
    let f = |id: &'static str, reproduces: &'static str, status: Status, note: &'static str, run: super::RunFn| Entry {
        id,
        reproduces,
        kind: Kind::Figure,
        status,
        note,
        run: Some(run),
    };
    let mut v = vec![
        t(
            "table-6-1a",
            "ACOSS-16 Table 6-1a",
            "Table 5-4a per axis; every legible entry agrees; RATIO not comparable (needs unpublished lower modes)",
            |c| error_table(c, "6-1a"),
        ),
        t("table-6-1b", "ACOSS-16 Table 6-1b", "as 6-1a", |c| {
            error_table(c, "6-1b")
        }),
        t("table-6-1c", "ACOSS-16 Table 6-1c", "as 6-1a", |c| {
            error_table(c, "6-1c")
        }),
        t(
            "table-6-2",
            "ACOSS-16 Table 6-2",
            "3-axis ILAS; mode 7's inferred b_44z entries exempt",
            |c| error_table(c, "6-2"),
        ),
        t(
            "table-6-3",
            "ACOSS-16 Table 6-3",
            "Table 5-4b with the b/c rows derived from the Fig. 5-6b Hessian",
            |c| error_table(c, "6-3"),
        ),
        t(
            "table-6-4",
            "ACOSS-16 Table 6-4",
            "exact Hessian (5-22) at the truth; rel c errors printed over |c3|, reproduced as printed",
            |c| error_table(c, "6-4"),
        ),
        t(
            "table-6-5",
            "ACOSS-16 Table 6-5",
            "exact analysis, 300 s; TS2/rate by the Section 5 substitution as the report",
            table_6_5,
        ),
        t(
            "table-6-6",
            "ACOSS-16 Table 6-6",
            "approximate W errors, 300 s; w2 entry carries Table 6-3's rounding",
            table_6_6,
        ),
        t(
            "table-6-7",
            "ACOSS-16 Table 6-7",
            "exact vs approximate for the close pairs",
            table_6_7,
        ),
        Entry {
            id: "table-6-8",
            reproduces: "ACOSS-16 Table 6-8 (in kind)",
            kind: Kind::Table,
            status: Status::Approximated,
            note: "the 78-mode truth is not public: the published 21 modes are the truth and the 10 lowest are identified",
            run: Some(table_6_8),
        },
        Entry {
            id: "table-6-9",
            reproduces: "ACOSS-16 Table 6-9 (in kind)",
            kind: Kind::Table,
            status: Status::Approximated,
            note: "worst-case biases of the same substitute study",
            run: Some(table_6_9),
        },
        f(
            "fig-5-3",
            "ACOSS-16 Fig. 5-3",
            Status::Reproduced,
            "computed curves (the report sketches them); exact NR edges 1 ± 4ζ/√3 vs the printed 1 ± 2ζ",
            fig_5_3,
        ),
        f(
            "fig-5-4",
            "ACOSS-16 Fig. 5-4",
            Status::Reproduced,
            "PD region v > u²/(1+u) (derived), inscribed radius 0.395 (report: 0.4)",
            fig_5_4,
        ),
        f(
            "fig-6-3",
            "ACOSS-16 Fig. 6-3",
            Status::Approximated,
            "truth = the published 21 modes (the 78-mode truth is not public)",
            fig_6_3,
        ),
        f(
            "errors-baseline",
            "ACOSS-16 Table 6-2 as a chart (new view)",
            Status::Reproduced,
            "relative 1σ errors per mode at 300 s",
            |c| fig_errors(c, BASELINE),
        ),
        f(
            "errors-advanced",
            "ACOSS-16 Tables 6-3/6-4 as a chart (new view)",
            Status::Reproduced,
            "relative 1σ errors per mode at 300 s",
            |c| fig_errors(c, ADVANCED),
        ),
    ];
    for b in BOUNDS_SPECS {
        v.push(f(b.id, b.reproduces, Status::Approximated, b.note, bounds_run(b.id)));
    }
    v
}

fn bounds_run(id: &str) -> super::RunFn {
    // fn pointers cannot capture the id: one per figure.
    match id {
        "fig-5-8" => |c| fig_bounds(c, "fig-5-8"),
        "fig-5-9" => |c| fig_bounds(c, "fig-5-9"),
        "fig-5-10" => |c| fig_bounds(c, "fig-5-10"),
        "fig-5-11" => |c| fig_bounds(c, "fig-5-11"),
        "fig-5-12" => |c| fig_bounds(c, "fig-5-12"),
        _ => |c| fig_bounds(c, "fig-5-13"),
    }
}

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
            "**Comparison:** {} legible printed entries compared, **{} agree** ({tol}); {} illegible or absent in the OCR; {} exempt. Largest |rel. dev.| {:.2e} (four-decimal relative errors are compared at their rounding).\n\n",
            s.compared, s.agree, s.illegible, s.exempt, s.max_abs_rel_dev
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

fn setup_json(s: &NoiseSetup) -> Value {
    json!({
        "t_id_s": s.t_id_s, "u0": s.u0, "r0": s.r0, "w0": s.w0,
        "test_signal": s.test_signal.as_str(), "output": s.output.as_str(),
    })
}

fn model_json(lm: &LoadedModel) -> Value {
    json!({"name": lm.model.name, "source": lm.source, "n_modes": lm.model.n_modes(), "ilas": lm.model.ilas})
}

fn error_table(ctx: &Ctx, id: &str) -> anyhow::Result<Product> {
    let printed = printed_table(id)?;
    let report = NoiseSetup::report(TestSignal::Ts1, OutputKind::Position);
    let setup = ctx.noise_setup(TestSignal::Ts1, OutputKind::Position, 1.0)?;
    let lm = ctx.model_or(&printed.model)?;
    let compare = ctx.compare_printed(&setup, &report);
    let exact = printed.analysis == "exact";
    let t = if exact {
        exact_table(&printed, &lm.model, &setup, compare)
    } else {
        approximate_table(&printed, &lm.model, &setup, compare)
    }
    .map_err(ident_err)?;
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
        if id.starts_with("6-1") { "6-1" } else { id },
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
    let mut j = json_header(&format!("table-{id}"), &format!("ACOSS-16 Table {id}"), &printed.title);
    j.insert(
        "inputs".into(),
        json!({"setup": setup_json(&setup), "model": model_json(&lm), "printed_source": printed.lines}),
    );
    j.insert("headline".into(), serde_json::to_value(&t.summary)?);
    j.insert("comparison".into(), serde_json::to_value(&t.entries)?);
    j.insert("ratios".into(), serde_json::to_value(&t.ratios)?);
    Ok(Product::Table(Table {
        id: format!("table-{id}"),
        title: format!("Table {id} — {} (printed vs acoss)", printed.title),
        header: HEADER.iter().map(|s| s.to_string()).collect(),
        rows: table_rows(&t),
        notes_md: notes,
        json: Value::Object(j),
    }))
}

fn worst_table(
    ctx: &Ctx,
    t: ErrorTable,
    id: &str,
    title: &str,
    setups: &[NoiseSetup],
    note: &str,
) -> anyhow::Result<Product> {
    let mut notes = String::from(note);
    notes.push_str("\n\n");
    notes.push_str(&summary_md(&t, "within the printed rounding"));
    let mut j = json_header(&format!("table-{id}"), &format!("ACOSS-16 Table {id}"), title);
    j.insert("inputs".into(), json!({"setups": setups.iter().map(setup_json).collect::<Vec<_>>(), "model": model_json(&ctx.model_or(ADVANCED)?)}));
    j.insert("headline".into(), serde_json::to_value(&t.summary)?);
    j.insert("comparison".into(), serde_json::to_value(&t.entries)?);
    Ok(Product::Table(Table {
        id: format!("table-{id}"),
        title: format!("Table {id} — {title} (printed vs acoss)"),
        header: HEADER.iter().map(|s| s.to_string()).collect(),
        rows: table_rows(&t),
        notes_md: notes,
        json: Value::Object(j),
    }))
}

fn table_6_5(ctx: &Ctx) -> anyhow::Result<Product> {
    let lm = ctx.model_or(ADVANCED)?;
    let mut r1 = NoiseSetup::report(TestSignal::Ts1, OutputKind::Position);
    r1.t_id_s = T_ID_300;
    let mut r2 = NoiseSetup::report(TestSignal::Ts2, OutputKind::Rate);
    r2.t_id_s = T_ID_300;
    let (setups, printed) = if ctx.options.has_ident_options() || !ctx.uses_report_inputs() {
        let s = ctx.noise_setup(TestSignal::Ts1, OutputKind::Position, T_ID_300)?;
        ([s, s], None)
    } else {
        ([r1, r2], Some(worst_case()?))
    };
    let t = tables::table_6_5(&lm.model, &setups, printed.as_ref()).map_err(ident_err)?;
    let mut worst_modes: Vec<String> = Vec::new();
    for e in &t.entries {
        let s = format!("{}: mode {}", e.table, e.mode);
        if !worst_modes.contains(&s) {
            worst_modes.push(s);
        }
    }
    let printed_modes: Vec<String> = printed.as_ref().map_or(vec![], |p| {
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
    worst_table(
        ctx,
        t,
        "6-5",
        "Worst-case results for stochastic error due to measurement noise, T_ID = 300 s",
        &setups,
        &note,
    )
}

/// The advanced model, the Test-Signal-1/position setup at `t_id_s` with the options
/// applied, and the printed Tables 6-5..6-7 when the report's inputs are used.
fn worst_case_inputs(ctx: &Ctx, t_id_s: f64) -> anyhow::Result<(LoadedModel, NoiseSetup, Option<WorstCaseTables>)> {
    let lm = ctx.model_or(ADVANCED)?;
    let mut report = NoiseSetup::report(TestSignal::Ts1, OutputKind::Position);
    report.t_id_s = t_id_s;
    let setup = ctx.noise_setup(TestSignal::Ts1, OutputKind::Position, t_id_s)?;
    let printed = if ctx.compare_printed(&setup, &report) {
        Some(worst_case()?)
    } else {
        None
    };
    Ok((lm, setup, printed))
}

fn table_6_6(ctx: &Ctx) -> anyhow::Result<Product> {
    let (lm, setup, printed) = worst_case_inputs(ctx, T_ID_300)?;
    let t = tables::table_6_6(&lm.model, &setup, printed.as_ref()).map_err(ident_err)?;
    let note = "Worst mode (largest relative process-noise error), approximate analysis with SNR_W = ζω U0/W0 (the upper bound (5-45a)), W0 = 0.01 U0, T_ID = 300 s.";
    worst_table(
        ctx,
        t,
        "6-6",
        "Worst-case results for stochastic error due to process noise, T_ID = 300 s",
        &[setup],
        note,
    )
}

fn table_6_7(ctx: &Ctx) -> anyhow::Result<Product> {
    let (lm, setup, printed) = worst_case_inputs(ctx, 1.0)?;
    let t = tables::table_6_7(&lm.model, &setup, printed.as_ref()).map_err(ident_err)?;
    let note = "Percent increase 100 (σ_exact/σ_approx − 1) of the measurement-noise errors (absolute, so independent of the normalisation) for the close pairs 29/30, 33/34, 36/37 (Δω/ω = 0.025, 0.013, 0.010 against 2ζ = 0.010). The `printed`/`acoss` columns are percentages; agreement is ±0.3 points.";
    worst_table(
        ctx,
        t,
        "6-7",
        "Percent increase in stochastic error due to close modal frequencies",
        &[setup],
        note,
    )
}

fn truncation_study(ctx: &Ctx) -> anyhow::Result<(LoadedModel, NoiseSetup, acoss_analyses::ident::bias::BiasStudy)> {
    let lm = ctx.model_or(ADVANCED)?;
    let setup = ctx.noise_setup(TestSignal::Ts1, OutputKind::Position, T_ID_300)?;
    let ids: Vec<u32> = lm
        .model
        .sorted_by_frequency()
        .modes
        .iter()
        .take(10)
        .map(|m| m.id)
        .collect();
    let study = truncation_bias(
        &lm.model,
        &ids,
        &ExactOptions::position(setup.u0, setup.r0),
        setup.t_id_s,
        &MinimizeOptions::default(),
    )
    .map_err(ident_err)?;
    Ok((lm, setup, study))
}

const TRUNCATION_NOTE: &str = "The report's Table 6-8 used the 78 flexible modes of the NASTRAN model as truth and identified 21; that truth is not public. Here the truth is the published 21 modes (Tables 6-3/6-4) and the identification model is the 10 lowest of them, started at their true values and minimised with the report's two-step procedure (modified gradient on each ω², then Newton–Raphson). Biases are α̂* − α*; relative biases over ω², 2ζω, |b| or |c| (Table 6-8's definitions). σ is the 1σ stochastic error at T_ID from [∇²J(α̂*)]⁻¹.";

fn table_6_8(ctx: &Ctx) -> anyhow::Result<Product> {
    let (lm, setup, st) = truncation_study(ctx)?;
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
    let mut j = json_header(
        "table-6-8",
        "ACOSS-16 Table 6-8 (in kind)",
        "Systematic errors (biases) from model truncation",
    );
    j.insert(
        "inputs".into(),
        json!({"setup": setup_json(&setup), "model": model_json(&lm), "identified_modes": st.model_modes}),
    );
    j.insert(
        "headline".into(),
        json!({"j_start": st.j_start, "j_min": st.j_min, "nr_iterations": st.nr_iterations}),
    );
    j.insert(
        "comparison".into(),
        json!("not comparable: the report's 78-mode truth is not public"),
    );
    j.insert("biases".into(), serde_json::to_value(&st.params)?);
    Ok(Product::Table(Table {
        id: "table-6-8".into(),
        title: "Table 6-8 (in kind) — biases of a 10-mode model against the 21 published modes".into(),
        header: header.iter().map(|s| s.to_string()).collect(),
        rows,
        notes_md: notes,
        json: Value::Object(j),
    }))
}

fn table_6_9(ctx: &Ctx) -> anyhow::Result<Product> {
    let (lm, setup, st) = truncation_study(ctx)?;
    let mut worst: Vec<(String, u32, f64)> = Vec::new();
    for name in ["w2", "2zw", "b1", "b2", "b3", "c1", "c2", "c3"] {
        if let Some(p) = st.params.iter().filter(|p| p.id.kind.name() == name).max_by(|a, b| {
            a.rel_bias
                .unwrap_or(0.0)
                .abs()
                .total_cmp(&b.rel_bias.unwrap_or(0.0).abs())
        }) {
            worst.push((name.into(), p.id.mode, p.rel_bias.unwrap_or(f64::NAN)));
        }
    }
    let header = ["parameter", "worst_mode", "rel_bias_percent"];
    let rows = worst
        .iter()
        .map(|(n, m, b)| vec![n.clone(), m.to_string(), format!("{:+.4}", 100.0 * b)])
        .collect();
    let mut j = json_header(
        "table-6-9",
        "ACOSS-16 Table 6-9 (in kind)",
        "Worst-case biases of the truncation study",
    );
    j.insert(
        "inputs".into(),
        json!({"setup": setup_json(&setup), "model": model_json(&lm), "identified_modes": st.model_modes}),
    );
    j.insert(
        "headline".into(),
        json!(
            worst
                .iter()
                .map(|(n, m, b)| json!({"parameter": n, "mode": m, "rel_bias": b}))
                .collect::<Vec<_>>()
        ),
    );
    j.insert(
        "comparison".into(),
        json!(
            "not comparable: the report's worst case (mode 28: 21 % in 2ζω) comes from the unpublished 78-mode truth"
        ),
    );
    Ok(Product::Table(Table {
        id: "table-6-9".into(),
        title: "Table 6-9 (in kind) — worst-case relative biases, 10 of 21 published modes identified".into(),
        header: header.iter().map(|s| s.to_string()).collect(),
        rows,
        notes_md: format!(
            "{TRUNCATION_NOTE}\n\nThe report's Table 6-9 (78-mode truth) prints mode 28 with ≈0 (ω²), 21 % (2ζω) and up to 78 % in the influence coefficients; its frequency biases are at single-precision noise, as here.\n"
        ),
        json: Value::Object(j),
    }))
}

fn line(name: &str, csv: &str, y: Vec<f64>, style: Style) -> Series {
    Series {
        name: name.into(),
        csv_name: csv.into(),
        y,
        style,
    }
}

fn fig_5_3(ctx: &Ctx) -> anyhow::Result<Product> {
    let zeta = 0.005;
    let x: Vec<f64> = (0..=600).map(|k| 0.94 + 0.3 * k as f64 / 600.0).collect();
    let r = frequency_region(zeta, &x).map_err(ident_err)?;
    let zero = vec![0.0; x.len()];
    let mk = |xv: f64, y: f64, label: &str| Marker {
        x: xv,
        y,
        label: label.into(),
    };
    let jmax = r.j.iter().cloned().fold(0.0, f64::max);
    let dmax = r.dj.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let hmax = r.d2j.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let ref0 = Style::reference(Dash::Dotted, REFERENCE_COLORS[2]);
    let panels = vec![
        Panel {
            name: "j".into(),
            title: "expected likelihood J(ω²) (normalised by ½‖G*‖²)".into(),
            y_axis: Axis::linear("J / ½‖G*‖²", "", (0.0, (jmax * 1.1).max(1e-9)), 0.5, "j_normalised"),
            series: vec![line("J(ω²)", "j_normalised", r.j.clone(), Style::solid(0))],
            markers: vec![
                mk(r.gradient_upper, 0.05 * jmax, "max of J: gradient limit"),
                mk(1.0 + 4.0 * zeta.powf(2.0 / 3.0), 0.15 * jmax, "1+4ζ^(2/3) (5-32b)"),
            ],
        },
        Panel {
            name: "dj".into(),
            title: "∂J/∂ω² (× ω*²)".into(),
            y_axis: Axis::linear("∂J/∂ω²", "", (-1.1 * dmax, 1.1 * dmax), dmax.max(1e-9) / 2.0, "dj"),
            series: vec![
                line("∂J/∂ω²", "dj", r.dj.clone(), Style::solid(1)),
                line("zero", "zero_dj", zero.clone(), ref0),
            ],
            markers: vec![],
        },
        Panel {
            name: "d2j".into(),
            title: "∂²J/∂(ω²)² (× ω*⁴): Newton–Raphson converges where > 0".into(),
            y_axis: Axis::linear("∂²J/∂(ω²)²", "", (-1.1 * hmax, 1.1 * hmax), hmax.max(1e-9) / 2.0, "d2j"),
            series: vec![
                line("∂²J/∂(ω²)²", "d2j", r.d2j.clone(), Style::solid(2)),
                line("zero", "zero_d2j", zero, ref0),
            ],
            markers: vec![
                mk(r.nr_region.0, 0.6 * hmax, "NR edge"),
                mk(r.nr_region.1, 0.6 * hmax, "NR edge"),
                mk(r.nr_region_analytic.1, -0.6 * hmax, "1+2ζ (5-31)"),
                mk(r.nr_region_analytic.0, -0.6 * hmax, "1−2ζ"),
            ],
        },
    ];
    let fig = Figure {
        id: "fig-5-3".into(),
        title: "fig-5-3: Identifiability region for the ω² parameter (ζ = 0.005)".into(),
        description_md: format!(
            "## fig-5-3 — Identifiability Region for ω² Parameter\n\nReproduces **ACOSS-16 Fig. 5-3** (a sketch in the report) with exact curves: one SISO mode G* = b²/(s²+2ζω*s+ω*²) identified by G = b²/(s²+2ζω*s+ω²), only ω² free (5-30). J and its partials come from the closed-form 2×2 Lyapunov pair terms.\n\n- Newton–Raphson region (∂²J > 0): **{:.5} < x < {:.5}**, i.e. |x − 1| < {:.3}ζ; the report's (5-31) prints |x − 1| < 2ζ ({:.4}..{:.4}), which lies inside (exact edge 4ζ/√3 as ζ → 0).\n- Gradient method: converges from below for any start (5-32a): {}; from above until the maximum of J at x = {:.4} (report (5-32b): 1 + 4ζ^(2/3) = {:.4}).\n",
            r.nr_region.0,
            r.nr_region.1,
            (r.nr_region.1 - 1.0) / zeta,
            r.nr_region_analytic.0,
            r.nr_region_analytic.1,
            r.gradient_converges_from_below,
            r.gradient_upper,
            r.gradient_upper_analytic
        ),
        x_axis: Axis::linear("ω² / ω*²", "", (x[0], *x.last().unwrap()), 0.05, "omega2_ratio"),
        x,
        panels,
    };
    let mut j = json_header("fig-5-3", "ACOSS-16 Fig. 5-3", &fig.title);
    j.insert(
        "inputs".into(),
        json!({"zeta": zeta, "model": "one SISO mode, ω* = 1, b = 1, U0 = R0 = 1"}),
    );
    j.insert("headline".into(), json!({"nr_region": r.nr_region, "gradient_upper": r.gradient_upper, "gradient_from_below": r.gradient_converges_from_below}));
    j.insert("comparison".into(), json!([
        {"report": "(5-31) NR converges for |ω²_start/ω*² − 1| < 2ζ", "printed": r.nr_region_analytic, "acoss": r.nr_region, "note": "exact edges are 1 ± 4ζ/√3 to leading order; the printed region is inside"},
        {"report": "(5-32b) gradient converges from above for x − 1 < 4ζ^(2/3)", "printed": r.gradient_upper_analytic, "acoss": r.gradient_upper},
        {"report": "(5-32a) gradient converges from below", "acoss": r.gradient_converges_from_below},
    ]));
    let _ = ctx;
    Ok(Product::Figure(Box::new(fig), Value::Object(j)))
}

fn fig_5_4(ctx: &Ctx) -> anyhow::Result<Product> {
    let _ = ctx;
    let zeta = 0.005;
    let grid: Vec<f64> = (0..=40).map(|k| 0.2 + 0.05 * k as f64).collect();
    let r = damping_gain_region(zeta, &grid, &grid).map_err(ident_err)?;
    let u: Vec<f64> = (0..=800).map(|k| 0.2 + 2.0 * k as f64 / 800.0).collect();
    let analytic: Vec<f64> = u.iter().map(|u| u * u / (1.0 + u)).collect();
    let numeric = acoss_analyses::ident::convergence::pd_boundary(zeta, &u).map_err(ident_err)?;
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
    let c_in = Style::reference(Dash::Dashed, REFERENCE_COLORS[1]);
    let c_rep = Style::reference(Dash::Dotted, REFERENCE_COLORS[0]);
    let mut pts = Style::reference(Dash::Dashed, REFERENCE_COLORS[3]);
    pts.width = 3.0;
    let series = vec![
        line(
            "PD boundary v = u²/(1+u) (derived)",
            "v_boundary_analytic",
            analytic,
            Style::solid(0),
        ),
        line(
            "PD boundary from the exact Hessian (bisection, dashed)",
            "v_boundary_numeric",
            numeric,
            pts,
        ),
        line(
            &format!("largest inscribed circle r = {:.4}", r.inscribed_radius),
            "inscribed_upper",
            circle(r.inscribed_radius, true),
            c_in,
        ),
        line(
            "  (same circle, lower half)",
            "inscribed_lower",
            circle(r.inscribed_radius, false),
            c_in,
        ),
        line(
            "report: circle of radius 0.4",
            "report_circle_upper",
            circle(0.4, true),
            c_rep,
        ),
        line(
            "  (same circle, lower half)",
            "report_circle_lower",
            circle(0.4, false),
            c_rep,
        ),
    ];
    let fig = Figure {
        id: "fig-5-4".into(),
        title: "fig-5-4: Identifiability region for the 2ζω and b parameters".into(),
        description_md: format!(
            "## fig-5-4 — Identifiability Region for 2ζω and b Parameters\n\nReproduces **ACOSS-16 Fig. 5-4** (a sketch in the report): one SISO mode with ω known, 2ζω and b free (5-33). With u = 2ζω/(2ζω)* and v = b/b*, J ∝ v²/(2u) − 2v/(1+u) + ½ and the Hessian is positive definite exactly **above v = u²/(1+u)** (derived here; independent of ζ). The exact Hessian (bisection, dots) lies on that curve. The largest circle about the truth inside the region has radius **{:.4}** (analytic {:.4}) — the report's \"circle of radius 0.4\". Steepest descent from a 5×5 grid of starts reaches the truth from every start: {} (\"the gradient method's region of convergence would correspond to the whole plane\").\n",
            r.inscribed_radius, r.inscribed_radius_analytic, r.single_minimum
        ),
        x_axis: Axis::linear("2ζω / (2ζω)*", "", (0.2, 2.2), 0.2, "u_damping_ratio"),
        x: u,
        panels: vec![Panel {
            name: "region".into(),
            title: "positive-definite Hessian above the boundary".into(),
            y_axis: Axis::linear("b / b*", "", (0.0, 2.2), 0.2, "v_gain_ratio"),
            series,
            markers: vec![Marker {
                x: 1.0,
                y: 1.0,
                label: "truth".into(),
            }],
        }],
    };
    let mut j = json_header("fig-5-4", "ACOSS-16 Fig. 5-4", &fig.title);
    j.insert("inputs".into(), json!({"zeta": zeta}));
    j.insert("headline".into(), json!({"inscribed_radius": r.inscribed_radius, "inscribed_radius_analytic": r.inscribed_radius_analytic, "gradient_converges_everywhere": r.single_minimum, "max_abs_dev_numeric_vs_analytic_boundary": max_dev}));
    j.insert("comparison".into(), json!([{"report": "the circle of radius 0.4 is the practical region of convergence", "printed": 0.4, "acoss": r.inscribed_radius}]));
    Ok(Product::Figure(Box::new(fig), Value::Object(j)))
}

struct BoundsSpec {
    id: &'static str,
    reproduces: &'static str,
    note: &'static str,
    model: &'static str,
    output: OutputKind,
    caption: &'static str,
}

const BOUNDS_SPECS: &[BoundsSpec] = &[
    BoundsSpec {
        id: "fig-5-8",
        reproduces: "ACOSS-16 Fig. 5-8",
        note: "published baseline modes only; 1/k of the k = 1e5 rate-feedback design",
        model: BASELINE,
        output: OutputKind::Position,
        caption: "Approximate Identification Results for Baseline Concept: Position Measurements",
    },
    BoundsSpec {
        id: "fig-5-9",
        reproduces: "ACOSS-16 Fig. 5-9",
        note: "as fig-5-8, rate measurements",
        model: BASELINE,
        output: OutputKind::Rate,
        caption: "Approximate Identification Results for Baseline Concept: Rate Measurements",
    },
    BoundsSpec {
        id: "fig-5-10",
        reproduces: "ACOSS-16 Fig. 5-10",
        note: "as fig-5-8, acceleration measurements",
        model: BASELINE,
        output: OutputKind::Acceleration,
        caption: "Approximate Identification Results for Baseline Concept: Acceleration Measurements",
    },
    BoundsSpec {
        id: "fig-5-11",
        reproduces: "ACOSS-16 Fig. 5-11",
        note: "published advanced modes only; 1/σ̄(K) of the Section 6 LQG design (ROM of the published modes)",
        model: ADVANCED,
        output: OutputKind::Position,
        caption: "Approximate Identification Results for Advanced Concept: Position Measurements",
    },
    BoundsSpec {
        id: "fig-5-12",
        reproduces: "ACOSS-16 Fig. 5-12",
        note: "as fig-5-11, rate measurements",
        model: ADVANCED,
        output: OutputKind::Rate,
        caption: "Approximate Identification Results for Advanced Concept: Rate Measurements",
    },
    BoundsSpec {
        id: "fig-5-13",
        reproduces: "ACOSS-16 Fig. 5-13",
        note: "as fig-5-11, acceleration measurements",
        model: ADVANCED,
        output: OutputKind::Acceleration,
        caption: "Approximate Identification Results for Advanced Concept: Acceleration Measurements",
    },
];

fn fig_bounds(ctx: &Ctx, id: &str) -> anyhow::Result<Product> {
    let spec = BOUNDS_SPECS.iter().find(|s| s.id == id).expect("registered");
    let lm = ctx.model_or(spec.model)?;
    let model = &lm.model;
    let omega = log_grid_with_modes(model, OMEGA_RANGE.0, OMEGA_RANGE.1, N_GRID);
    let sigma = ModalResponse::new(&model.with_output_kind(OutputKind::Position)).singular_values(&omega);
    let structure = Structure::of(model);
    // c of (5-58a)/(5-60): 7 for one axis of the baseline (Section 5's ~22 % floor), 16 advanced.
    let c = if spec.model == BASELINE && ctx.uses_report_inputs() {
        7.0
    } else {
        coefficient(structure, model.n_inputs(), model.n_outputs(), None)
    };
    let mut refs = Vec::new();
    let mut k = 0;
    let mut setups = Vec::new();
    for ts in [TestSignal::Ts1, TestSignal::Ts2] {
        let s = ctx.noise_setup(ts, spec.output, T_ID_300)?;
        let s = NoiseSetup { test_signal: ts, ..s };
        setups.push(s);
        let b = bounds(&s, ZETA0, c, &omega);
        let tsn = if ts == TestSignal::Ts1 { "TS1" } else { "TS2" };
        let mk = |name: String, formula: &str, values: Vec<f64>, csv: String, k: usize, width: f32| {
            let mut style = reference_style(k, Some(ts));
            style.width = width;
            Reference {
                overlay: Overlay {
                    name,
                    formula: formula.into(),
                    values,
                    test_signal: Some(ts),
                },
                csv_name: csv,
                style,
            }
        };
        refs.push(mk(
            format!("ℓa° {tsn} (TF_re = 1)"),
            "sqrt(c R0/(U0 ζ0 ω T_ID))",
            b.l_a,
            format!("l_a_{}_db", ts.as_str()),
            k,
            2.6,
        ));
        refs.push(mk(
            format!("√(R0/W0) {tsn}"),
            "sqrt(R0/W0)",
            b.r_over_w,
            format!("sqrt_r0_over_w0_{}_db", ts.as_str()),
            k + 1,
            1.0,
        ));
        k += 2;
    }
    let mut has_k = false;
    if spec.model == BASELINE && ctx.uses_report_inputs() {
        has_k = true;
        refs.push(Reference {
            overlay: Overlay {
                name: "1/k (rate feedback k = 1e5)".into(),
                formula: "1/(k ω)".into(),
                values: omega.iter().map(|w| 1.0 / (BASELINE_RATE_GAIN * w)).collect(),
                test_signal: None,
            },
            csv_name: "inverse_gain_db".into(),
            style: Style::reference(Dash::Solid, REFERENCE_COLORS[3]),
        });
    }
    if spec.model == ADVANCED && ctx.uses_report_inputs() {
        has_k = true;
        let (inv, q) = super::control::advanced_inverse_gain(ctx, &omega)?;
        refs.push(Reference {
            overlay: Overlay {
                name: format!("1/σ̄(K) (LQG design, q = {q:.0e})"),
                formula: "1/sigma_max(K(jω))".into(),
                values: inv,
                test_signal: None,
            },
            csv_name: "inverse_gain_db".into(),
            style: Style::reference(Dash::Solid, REFERENCE_COLORS[3]),
        });
    }
    // Mode peaks against the bounds (TS1 and TS2 ℓa at each mode).
    let s1 = sigma.curve(0);
    let mut peaks = Vec::new();
    for m in &model.modes {
        let Some(i) = omega.iter().position(|w| *w == m.omega_rad_per_s) else {
            continue;
        };
        peaks.push(json!({
            "mode": m.id, "omega_rad_per_s": m.omega_rad_per_s, "sigma1_db": to_db(s1[i]),
            "above_l_a_ts1": s1[i] > refs[0].overlay.values[i], "above_l_a_ts2": s1[i] > refs[2].overlay.values[i],
            "above_sqrt_r_over_w_ts1": s1[i] > refs[1].overlay.values[i],
        }));
    }
    let lr = bounds(&setups[0], ZETA0, c, &[1.0, 100.0]).l_r;
    let mut curves: Vec<Vec<f64>> = (0..sigma.k).map(|j| sigma.curve_db(j)).collect();
    for r in &refs {
        curves.push(r.overlay.values.iter().map(|v| to_db(*v)).collect());
    }
    let top = curves
        .iter()
        .flatten()
        .filter(|v| v.is_finite())
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max);
    let y_range = (
        ((top + 10.0) / 20.0).ceil() * 20.0 - 200.0,
        ((top + 10.0) / 20.0).ceil() * 20.0,
    );
    let title = format!("{id}: {}", spec.caption);
    let desc = format!(
        "## {id} — {}\n\nReproduces **ACOSS-16 {}** for T_ID = {} s: σ(G(jω)) of the position-level model with the bounds of (5-61..5-64). Heavy lines: the lower bound ℓa° = √(c R0/(U0 ζ0 ω T_ID)) (a mode peak above it has a relative transfer-function error below 1); fine lines: √(R0/W0), above which the error stops improving (floor ℓr° = √(c W0/(U0 ζ0 ω T_ID)) = {:.3} at 1 rad/s, {:.4} at 100 rad/s). Dashed: Test Signal 1; dash-dot: Test Signal 2 (U0 = U2ω², W0 = W2ω²); {} sensor noise reflected to the position level (R0/ω^(2k)). c = {c}, ζ0 = {ZETA0}. {}\n\n**Differs from the report:** published modes only.\n",
        spec.caption,
        id.replace("fig-", "Fig. "),
        setups[0].t_id_s,
        lr[0],
        lr[1],
        spec.output.as_str(),
        if has_k && spec.model == BASELINE {
            "Solid grey: 1/k of the nominal rate-feedback design (k = 1e5, Section 6), 1/(kω) at the position level."
        } else if has_k {
            "Solid grey: 1/σ̄(K(jω)) of the Section 6 LQG compensator (`fig-6-17`; 16-mode ROM of the published modes, q = 1e9): modes above it have loop gain above 1."
        } else {
            ""
        }
    );
    let fig = SigmaFigure {
        id,
        title: title.clone(),
        description_md: desc,
        sigma: &sigma,
        model,
        references: refs,
        y_range_db: y_range,
        y_label: "σ(G)".into(),
        gain_unit: {
            let o = &model.outputs[0].unit;
            let i = &model.inputs[0].unit;
            format!("{o}/({i})")
        },
    }
    .build();
    let mut j = json_header(id, &format!("ACOSS-16 {}", id.replace("fig-", "Fig. ")), &title);
    j.insert("inputs".into(), json!({"setups": setups.iter().map(setup_json).collect::<Vec<_>>(), "c": c, "zeta0": ZETA0, "model": model_json(&lm)}));
    j.insert(
        "headline".into(),
        json!({"l_r_at_1_rad_s": lr[0], "l_r_at_100_rad_s": lr[1], "mode_peaks": peaks}),
    );
    j.insert("comparison".into(), if spec.model == BASELINE && ctx.uses_report_inputs() {
        json!([{"report": "The relative error ℓr in each case is limited to ~22% at ω = 1 r/s and ~2.2% at ω = 100 r/s", "printed": [0.22, 0.022], "acoss": lr}])
    } else { json!([]) });
    Ok(Product::Figure(Box::new(fig), Value::Object(j)))
}

fn fig_6_3(ctx: &Ctx) -> anyhow::Result<Product> {
    let lm = ctx.model_or(ADVANCED)?;
    let setup = ctx.noise_setup(TestSignal::Ts1, OutputKind::Position, 1.0)?;
    let order: Vec<u32> = lm
        .model
        .sorted_by_frequency()
        .modes
        .iter()
        .take(10)
        .map(|m| m.id)
        .collect();
    let opts = ExactOptions::position(setup.u0, setup.r0);
    let pts = order_sweep(&lm.model, &order, &opts, &MinimizeOptions::default()).map_err(ident_err)?;
    let j0 = acoss_analyses::ident::exact::ExpectedLikelihood::new(&lm.model, &lm.model.with_modes(&order[..1]), &opts)
        .map_err(ident_err)?
        .scale();
    let x: Vec<f64> = pts.iter().map(|p| p.n_modes as f64).collect();
    let all: Vec<f64> = pts.iter().map(|p| p.j_all / j0).collect();
    let add: Vec<f64> = pts.iter().map(|p| p.j_add_one / j0).collect();
    let log_all: Vec<f64> = all.iter().map(|v| v.log10()).collect();
    let log_add: Vec<f64> = add.iter().map(|v| v.log10()).collect();
    let mut dots = Style::reference(Dash::Dashed, REFERENCE_COLORS[1]);
    dots.width = 2.0;
    let lo = all.iter().cloned().fold(f64::INFINITY, f64::min).log10().floor();
    let fig = Figure {
        id: "fig-6-3".into(),
        title: "fig-6-3: Expected negative log likelihood I* against identification-model order".into(),
        description_md: format!(
            "## fig-6-3 — Expected Value of the Negative Log Likelihood Function (I*): Dependence on ID Model Order\n\nReproduces **ACOSS-16 Fig. 6-3** in kind. Truth: the 21 published modes of `{}` (the report's truth had 78 modes; not public). Modes are added from low to high frequency ({:?}); J = (I* − const)/T is the expected squared output error per unit time, shown relative to J with no model (½‖G*‖² with U0 = {:e}, R0 = {:e}). Solid: all parameters re-estimated (two-step minimisation); dashed: \"add one mode at a time\" (only the new mode estimated). The two agree, as the report found for up to 10 modes.\n",
            lm.model.name, order, setup.u0, setup.r0
        ),
        x_axis: Axis::linear("identification-model modes", "", (0.5, 10.5), 1.0, "n_modes"),
        x,
        panels: vec![Panel {
            name: "likelihood".into(),
            title: "minimum of J relative to J with no model (log₁₀)".into(),
            y_axis: Axis::linear("log₁₀ J / J(no model)", "", (lo, 0.0), 1.0, "log10_j_ratio"),
            series: vec![
                line(
                    "all parameters re-estimated",
                    "log10_j_all_ratio",
                    log_all,
                    Style::solid(0),
                ),
                line("add one mode at a time", "log10_j_add_one_ratio", log_add, dots),
            ],
            markers: pts
                .iter()
                .map(|p| Marker {
                    x: p.n_modes as f64,
                    y: (p.j_all / j0).log10(),
                    label: format!("+{}", p.added),
                })
                .collect(),
        }],
    };
    let mut j = json_header("fig-6-3", "ACOSS-16 Fig. 6-3 (in kind)", &fig.title);
    j.insert(
        "inputs".into(),
        json!({"setup": setup_json(&setup), "model": model_json(&lm), "order": order}),
    );
    j.insert("headline".into(), serde_json::to_value(&pts)?);
    j.insert("comparison".into(), json!([{"report": "I* decreases as another mode is added; add-one-at-a-time gives essentially the same results for up to 10 modes", "acoss_monotone": all.windows(2).all(|w| w[1] < w[0]), "acoss_max_diff_add_one_over_j1": all.iter().zip(&add).map(|(a, b)| (b - a).abs() / all[0]).fold(0.0, f64::max)}]));
    Ok(Product::Figure(Box::new(fig), Value::Object(j)))
}

/// A panel of the error chart: short name, label, which parameters it shows.
type ParamGroup = (&'static str, &'static str, fn(ParamKind) -> bool);

fn fig_errors(ctx: &Ctx, default_model: &str) -> anyhow::Result<Product> {
    let lm = ctx.model_or(default_model)?;
    let model = &lm.model;
    let setup = ctx.noise_setup(TestSignal::Ts1, OutputKind::Position, T_ID_300)?;
    let acc = approximate_errors(model, &setup).map_err(ident_err)?;
    let structure = Structure::of(model);
    let id = if default_model == BASELINE {
        "errors-baseline"
    } else {
        "errors-advanced"
    };
    let groups: Vec<ParamGroup> = vec![
        ("w2", "ω²", |k| k == ParamKind::Omega2),
        ("2zw", "2ζω", |k| k == ParamKind::TwoZetaOmega),
        ("b", "b (largest element)", |k| {
            matches!(k, ParamKind::B(_) | ParamKind::Cb)
        }),
        ("c", "c (largest element)", |k| matches!(k, ParamKind::C(_))),
    ];
    let groups: Vec<_> = groups
        .into_iter()
        .filter(|g| structure == Structure::NonIlas || g.0 != "c")
        .collect();
    let sources = [Source::R, Source::W, Source::T];
    let mut acc = acc;
    acc.sort_by(|a, b| a.omega_rad_per_s.total_cmp(&b.omega_rad_per_s));
    // One sample per mode (x = its frequency); lines join the modes' values so that each
    // source reads as a profile over the spectrum, with the mode numbers on top.
    let x: Vec<f64> = acc.iter().map(|a| a.omega_rad_per_s).collect();
    // Plotted as log₁₀ of the relative error (the renderers' y axes are linear).
    let floor = -6.0;
    let mut panels = Vec::new();
    let mut csv_max = 0.0f64;
    for (gi, (gname, glabel, sel)) in groups.iter().enumerate() {
        let mut series = Vec::new();
        for (si, &src) in sources.iter().enumerate() {
            let y: Vec<f64> = acc
                .iter()
                .map(|a| {
                    let v = a
                        .params
                        .iter()
                        .filter(|p| sel(p.kind))
                        .map(|p| p.rel.get(src))
                        .fold(0.0, f64::max);
                    csv_max = csv_max.max(v);
                    if v > 0.0 { v.log10().max(floor) } else { floor }
                })
                .collect();
            let mut st = Style::solid(si);
            st.width = if src == Source::T { 2.5 } else { 1.5 };
            if src == Source::W {
                st.dash = Dash::Dotted;
            }
            series.push(Series {
                name: format!(
                    "{} ({})",
                    match src {
                        Source::R => "measurement noise",
                        Source::W => "process noise",
                        Source::T => "total",
                    },
                    src.as_str()
                ),
                csv_name: format!("log10_rel_{gname}_{}", src.as_str()),
                y,
                style: st,
            });
        }
        let one: Vec<f64> = x.iter().map(|_| 0.0).collect();
        series.push(Series {
            name: "relative error = 1".into(),
            csv_name: format!("log10_one_{gname}"),
            y: one,
            style: Style::reference(Dash::Dashed, REFERENCE_COLORS[0]),
        });
        panels.push(Panel {
            name: (*gname).to_string(),
            title: format!("relative 1σ error of {glabel}"),
            y_axis: Axis::linear(
                &format!("log₁₀ σ/|{glabel}|"),
                "",
                (floor, 3.0),
                1.0,
                &format!("log10_rel_{gname}"),
            ),
            series,
            markers: if gi == 0 {
                acc.iter()
                    .map(|a| Marker {
                        x: a.omega_rad_per_s,
                        y: 2.2,
                        label: a.mode.to_string(),
                    })
                    .collect()
            } else {
                vec![]
            },
        });
    }
    let tf: Vec<Value> = acc
        .iter()
        .map(|a| {
            let t = tf_relative_error(a, structure, |b| b.t);
            json!({"mode": a.mode, "tf_re_total": t, "t_for_tf_re_1_s": time_for(t, setup.t_id_s, 1.0), "t_for_tf_re_0_1_s": time_for(t, setup.t_id_s, 0.1)})
        })
        .collect();
    let fig = Figure {
        id: id.into(),
        title: format!(
            "{id}: relative identification errors per mode, T_ID = {} s",
            setup.t_id_s
        ),
        description_md: format!(
            "## {id} — relative 1σ identification errors per mode\n\nThe approximate (one-mode-at-a-time) errors of Table 5-4{} for `{}` ({}), {} with {} sensors, U0 = {:e}, R0 = {:e}, W0 = {:e}, T_ID = {} s. One point per mode (numbers at the top; lines join the modes): measurement noise R, process noise W (dotted), total T (heavy); b and c show the largest element's error (relative to |b|, |c|). Errors scale as 1/√T_ID. The JSON lists each mode's relative transfer-function error (5-50) and the identification times for TF_re < 1 and < 0.1.\n",
            if structure == Structure::NonIlas { "b" } else { "a" },
            model.name,
            lm.source,
            setup.test_signal.label(),
            setup.output.as_str(),
            setup.u0,
            setup.r0,
            setup.w0,
            setup.t_id_s
        ),
        x_axis: Axis::omega((
            0.5 * acc.iter().map(|a| a.omega_rad_per_s).fold(f64::INFINITY, f64::min),
            2.0 * acc.iter().map(|a| a.omega_rad_per_s).fold(0.0, f64::max),
        )),
        x,
        panels,
    };
    let mut j = json_header(id, "ACOSS-16 Tables 6-2/6-3 (chart)", &fig.title);
    j.insert(
        "inputs".into(),
        json!({"setup": setup_json(&setup), "model": model_json(&lm)}),
    );
    j.insert("headline".into(), json!({"max_relative_error": csv_max, "tf_re": tf}));
    let comparison = if default_model == BASELINE && ctx.uses_report_inputs() {
        // Section 6 (6-2): identification times for TF_re < 1 / 0.1 from Tables 6-1a and 6-2.
        let report = NoiseSetup::report(TestSignal::Ts1, OutputKind::Position);
        let roll_ids = model.group("roll").map(|g| g.modes.clone()).unwrap_or_default();
        let roll = approximate_errors(&model.with_modes(&roll_ids).siso(0, 0), &report).map_err(ident_err)?;
        let all = approximate_errors(model, &report).map_err(ident_err)?;
        let tf = |acc: &[acoss_analyses::ident::approx::ModeAccuracy], id: u32| {
            acc.iter()
                .find(|a| a.mode == id)
                .map_or(f64::NAN, |a| tf_relative_error(a, Structure::Ilas, |b| b.t))
        };
        json!([
            {"report": "mode 10, roll axis: T_ID for TF_re < 1 ≈ 87 s (6-2)", "printed_s": 87.0, "acoss_s": time_for(tf(&roll, 10), 1.0, 1.0)},
            {"report": "mode 10, roll axis: 87 × 10² = 8700 s for TF_re < 0.1", "printed_s": 8700.0, "acoss_s": time_for(tf(&roll, 10), 1.0, 0.1)},
            {"report": "mode 9: roughly 12 s and 1200 s for TF_re < 1 and < 0.1", "printed_s": [12.0, 1200.0], "acoss_s": [time_for(tf(&roll, 9), 1.0, 1.0), time_for(tf(&roll, 9), 1.0, 0.1)]},
            {"report": "mode 10, all axes (Table 6-2): ≈ 112 s", "printed_s": 112.0, "acoss_s": time_for(tf(&all, 10), 1.0, 1.0)},
        ])
    } else {
        json!("the printed values are compared in table-6-2 / table-6-3")
    };
    j.insert("comparison".into(), comparison);
    Ok(Product::Figure(Box::new(fig), Value::Object(j)))
}
