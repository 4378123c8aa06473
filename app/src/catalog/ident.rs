//! Identifiability items of ACOSS-16 Sections 5 and 6 — presets of `acoss identifiability`:
//! Tables 6-1a..6-9, Figs 5-3, 5-4, 5-8..5-13, 6-3 and per-mode error charts.

use super::{Entry, Item, Kind, ModelUse, Preset, Product, Status, figure_product, table_product};
use crate::context::{Ctx, Opt};
use crate::error::BadInput;
use acoss_analyses::ident::{IdentError, NoiseSetup};
use acoss_analyses::model::OutputKind;
use acoss_analyses::printed::errors::{PrintedErrorTable, WorstCaseTables, parse_error_tables, parse_worst_case};
use acoss_analyses::section3::TestSignal;
use acoss_analyses::studies::ident::{self as st, BASELINE_RATE_GAIN, LoopLine, T_ID_300};
use acoss_analyses::studies::sigma::{N_GRID, OMEGA_RANGE};

const BASELINE: &str = "acoss2-baseline";
const ADVANCED: &str = "acoss2-advanced";
/// ζ of the one-mode convergence studies (Figs 5-3, 5-4).
const ZETA: f64 = 0.005;

/// An identifiability item.
#[derive(Debug, Clone, Copy)]
pub enum IdentPreset {
    /// Tables 6-1a..6-4: the printed table's id (`6-1a`).
    ErrorTable(&'static str),
    /// Table 6-5.
    Table65,
    /// Table 6-6.
    Table66,
    /// Table 6-7.
    Table67,
    /// Table 6-8 in kind.
    Table68,
    /// Table 6-9 in kind.
    Table69,
    /// Fig. 5-3.
    Fig53,
    /// Fig. 5-4.
    Fig54,
    /// Fig. 6-3.
    Fig63,
    /// Error chart of a model.
    Errors(&'static str),
    /// Figs 5-8..5-13: default model, measurement, caption.
    Bounds(&'static str, OutputKind, &'static str),
}

/// The options a preset uses.
pub fn accepts(p: &IdentPreset) -> Vec<Opt> {
    match p {
        IdentPreset::Fig53 | IdentPreset::Fig54 => Vec::new(),
        // Figs 5-8..5-13 draw both test signals at the figure's measurement type, so the
        // test signal, its intensity and the output kind are the figure's own.
        IdentPreset::Bounds(..) => vec![Opt::Model, Opt::TId, Opt::R0, Opt::W0],
        _ => {
            let mut v = vec![Opt::Model];
            v.extend(Opt::NOISE);
            v
        }
    }
}

/// What `--model` means for a preset.
pub fn model_use(p: &IdentPreset) -> ModelUse {
    match p {
        IdentPreset::Fig53 | IdentPreset::Fig54 => ModelUse::None(
            "Figs 5-3 and 5-4 are the one-mode convergence regions of (5-40) in normalised frequency and damping (ζ = 0.005), the same for every mode",
        ),
        _ => ModelUse::Modal,
    }
}

/// Maps an analysis error: bad options and models exit 2.
pub fn ident_err(e: IdentError) -> anyhow::Error {
    match e {
        IdentError::InvalidOption { field, value, reason } => {
            anyhow::Error::new(BadInput(crate::error::option_message(field, &value, &reason)))
        }
        IdentError::InvalidMode { .. } | IdentError::Mismatch(_) | IdentError::InvalidModel(_) => {
            anyhow::Error::new(BadInput(e.to_string()))
        }
        other => anyhow::anyhow!(other),
    }
}

/// [`ident_err`] for a run on the user's model: a minimisation that does not converge or
/// a Hessian that is not positive definite is then caused by the model (a parameter the
/// experiment cannot determine), so it is bad input (exit 2) with that explanation; on the
/// report's own inputs it stays an internal failure.
pub fn ident_err_in(ctx: &Ctx) -> impl Fn(IdentError) -> anyhow::Error + '_ {
    move |e| match e {
        IdentError::NoConvergence(_) | IdentError::NotPositiveDefinite(_) if !ctx.uses_report_inputs() => {
            anyhow::Error::new(BadInput(format!(
                "{}: {e}: the expected likelihood has no well-defined minimum for this model (a parameter this experiment cannot determine, e.g. a mode with zero influence coefficients on the test inputs or sensors, or two modes closer than the experiment resolves)",
                ctx.model_override.as_ref().map_or("the model", |m| m.source.as_str())
            )))
        }
        other => ident_err(other),
    }
}

fn printed_table(id: &str) -> anyhow::Result<PrintedErrorTable> {
    for a in acoss_assets::ERROR_TABLES_PRINTED {
        let tables = parse_error_tables(a.text).map_err(|e| anyhow::anyhow!("{}: {e}", a.path))?;
        if let Some(t) = tables.into_iter().find(|t| t.id == id) {
            return Ok(t);
        }
    }
    anyhow::bail!("no printed table {id}")
}

fn worst_case() -> anyhow::Result<WorstCaseTables> {
    let a = acoss_assets::TABLES_6_5_6_7_PRINTED;
    parse_worst_case(a.text).map_err(|e| anyhow::anyhow!("{}: {e}", a.path))
}

/// The catalogue entries.
pub fn entries() -> Vec<Entry> {
    use IdentPreset as I;
    let e = |id, reproduces, kind, status, note, p| Entry {
        id,
        reproduces,
        kind,
        status,
        note,
        preset: Preset::Ident(p),
    };
    let (t, f) = (Kind::Table, Kind::Figure);
    let (rep, app) = (Status::Reproduced, Status::Approximated);
    vec![
        e(
            "table-6-1a",
            "ACOSS-16 Table 6-1a",
            t,
            rep,
            "Table 5-4a per axis; every legible entry agrees; RATIO not comparable (needs unpublished lower modes)",
            I::ErrorTable("6-1a"),
        ),
        e(
            "table-6-1b",
            "ACOSS-16 Table 6-1b",
            t,
            rep,
            "as 6-1a",
            I::ErrorTable("6-1b"),
        ),
        e(
            "table-6-1c",
            "ACOSS-16 Table 6-1c",
            t,
            rep,
            "as 6-1a",
            I::ErrorTable("6-1c"),
        ),
        e(
            "table-6-2",
            "ACOSS-16 Table 6-2",
            t,
            rep,
            "3-axis ILAS; mode 7's inferred b_44z entries exempt",
            I::ErrorTable("6-2"),
        ),
        e(
            "table-6-3",
            "ACOSS-16 Table 6-3",
            t,
            rep,
            "Table 5-4b with the b/c rows derived from the Fig. 5-6b Hessian",
            I::ErrorTable("6-3"),
        ),
        e(
            "table-6-4",
            "ACOSS-16 Table 6-4",
            t,
            rep,
            "exact Hessian (5-22) at the truth; rel c errors printed over |c3|, reproduced as printed",
            I::ErrorTable("6-4"),
        ),
        e(
            "table-6-5",
            "ACOSS-16 Table 6-5",
            t,
            rep,
            "exact analysis, 300 s; TS2/rate by the Section 5 substitution as the report",
            I::Table65,
        ),
        e(
            "table-6-6",
            "ACOSS-16 Table 6-6",
            t,
            rep,
            "approximate W errors, 300 s; w2 entry carries Table 6-3's rounding",
            I::Table66,
        ),
        e(
            "table-6-7",
            "ACOSS-16 Table 6-7",
            t,
            rep,
            "exact vs approximate for the close pairs",
            I::Table67,
        ),
        e(
            "table-6-8",
            "ACOSS-16 Table 6-8 (in kind)",
            t,
            app,
            "the 78-mode truth is not public: the published 21 modes are the truth and the 10 lowest are identified",
            I::Table68,
        ),
        e(
            "table-6-9",
            "ACOSS-16 Table 6-9 (in kind)",
            t,
            app,
            "worst-case biases of the same substitute study",
            I::Table69,
        ),
        e(
            "fig-5-3",
            "ACOSS-16 Fig. 5-3",
            f,
            rep,
            "computed curves (the report sketches them); exact NR edges 1 ± 4ζ/√3 vs the printed 1 ± 2ζ",
            I::Fig53,
        ),
        e(
            "fig-5-4",
            "ACOSS-16 Fig. 5-4",
            f,
            rep,
            "PD region v > u²/(1+u) (derived), inscribed radius 0.395 (report: 0.4)",
            I::Fig54,
        ),
        e(
            "fig-6-3",
            "ACOSS-16 Fig. 6-3 (in kind)",
            f,
            app,
            "truth = the published 21 modes (the 78-mode truth is not public)",
            I::Fig63,
        ),
        e(
            "errors-baseline",
            "ACOSS-16 Table 6-2 as a chart (new view)",
            f,
            rep,
            "relative 1σ errors per mode at 300 s",
            I::Errors(BASELINE),
        ),
        e(
            "errors-advanced",
            "ACOSS-16 Tables 6-3/6-4 as a chart (new view)",
            f,
            rep,
            "relative 1σ errors per mode at 300 s",
            I::Errors(ADVANCED),
        ),
        e(
            "fig-5-8",
            "ACOSS-16 Fig. 5-8",
            f,
            app,
            "published baseline modes only; 1/k of the k = 1e5 rate-feedback design",
            I::Bounds(
                BASELINE,
                OutputKind::Position,
                "Approximate Identification Results for Baseline Concept: Position Measurements",
            ),
        ),
        e(
            "fig-5-9",
            "ACOSS-16 Fig. 5-9",
            f,
            app,
            "as fig-5-8, rate measurements",
            I::Bounds(
                BASELINE,
                OutputKind::Rate,
                "Approximate Identification Results for Baseline Concept: Rate Measurements",
            ),
        ),
        e(
            "fig-5-10",
            "ACOSS-16 Fig. 5-10",
            f,
            app,
            "as fig-5-8, acceleration measurements",
            I::Bounds(
                BASELINE,
                OutputKind::Acceleration,
                "Approximate Identification Results for Baseline Concept: Acceleration Measurements",
            ),
        ),
        e(
            "fig-5-11",
            "ACOSS-16 Fig. 5-11",
            f,
            app,
            "published advanced modes only; 1/σ_max(K) of the Section 6 LQG design (ROM of the published modes)",
            I::Bounds(
                ADVANCED,
                OutputKind::Position,
                "Approximate Identification Results for Advanced Concept: Position Measurements",
            ),
        ),
        e(
            "fig-5-12",
            "ACOSS-16 Fig. 5-12",
            f,
            app,
            "as fig-5-11, rate measurements",
            I::Bounds(
                ADVANCED,
                OutputKind::Rate,
                "Approximate Identification Results for Advanced Concept: Rate Measurements",
            ),
        ),
        e(
            "fig-5-13",
            "ACOSS-16 Fig. 5-13",
            f,
            app,
            "as fig-5-11, acceleration measurements",
            I::Bounds(
                ADVANCED,
                OutputKind::Acceleration,
                "Approximate Identification Results for Advanced Concept: Acceleration Measurements",
            ),
        ),
    ]
}

/// The advanced model, the Test-Signal-1/position setup at `t_id_s` with the options
/// applied, and the printed Tables 6-5..6-7 when the report's inputs are used.
fn worst_case_inputs(
    ctx: &Ctx,
    t_id_s: f64,
) -> anyhow::Result<(crate::context::LoadedModel, NoiseSetup, Option<WorstCaseTables>)> {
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

/// Runs a preset.
pub fn run(e: &Item<'_>, p: &IdentPreset, ctx: &Ctx) -> anyhow::Result<Product> {
    let r = e.reproduces;
    match *p {
        IdentPreset::ErrorTable(tid) => {
            let printed = printed_table(tid)?;
            let report = NoiseSetup::report(TestSignal::Ts1, OutputKind::Position);
            let setup = ctx.noise_setup(TestSignal::Ts1, OutputKind::Position, 1.0)?;
            let lm = ctx.model_or(&printed.model)?;
            let compare = ctx.compare_printed(&setup, &report);
            table_product(
                e.id,
                r,
                st::error_table(tid, &printed, &lm, &setup, compare).map_err(ident_err_in(ctx))?,
            )
        }
        IdentPreset::Table65 => {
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
            table_product(
                e.id,
                r,
                st::table_6_5(&lm, &setups, printed.as_ref()).map_err(ident_err_in(ctx))?,
            )
        }
        IdentPreset::Table66 => {
            let (lm, setup, printed) = worst_case_inputs(ctx, T_ID_300)?;
            table_product(
                e.id,
                r,
                st::table_6_6(&lm, &setup, printed.as_ref()).map_err(ident_err_in(ctx))?,
            )
        }
        IdentPreset::Table67 => {
            let (lm, setup, printed) = worst_case_inputs(ctx, 1.0)?;
            table_product(
                e.id,
                r,
                st::table_6_7(&lm, &setup, printed.as_ref()).map_err(ident_err_in(ctx))?,
            )
        }
        IdentPreset::Table68 | IdentPreset::Table69 => {
            let lm = ctx.model_or(ADVANCED)?;
            let setup = ctx.noise_setup(TestSignal::Ts1, OutputKind::Position, T_ID_300)?;
            let (_, study) = st::truncation_study(&lm, &setup, 10).map_err(ident_err_in(ctx))?;
            let t = if matches!(p, IdentPreset::Table68) {
                st::table_6_8(&lm, &setup, &study)
            } else {
                st::table_6_9(&lm, &setup, &study)
            };
            table_product(e.id, r, t)
        }
        IdentPreset::Fig53 => figure_product(e.id, r, st::fig_5_3(ZETA).map_err(ident_err_in(ctx))?),
        IdentPreset::Fig54 => figure_product(e.id, r, st::fig_5_4(ZETA).map_err(ident_err_in(ctx))?),
        IdentPreset::Fig63 => {
            let lm = ctx.model_or(ADVANCED)?;
            let setup = ctx.noise_setup(TestSignal::Ts1, OutputKind::Position, 1.0)?;
            figure_product(e.id, r, st::fig_6_3(&lm, &setup, 10).map_err(ident_err_in(ctx))?)
        }
        IdentPreset::Errors(default_model) => {
            let lm = ctx.model_or(default_model)?;
            let setup = ctx.noise_setup(TestSignal::Ts1, OutputKind::Position, T_ID_300)?;
            let comparison = if default_model == BASELINE && ctx.uses_report_inputs() {
                st::baseline_times(&lm).map_err(ident_err_in(ctx))?
            } else {
                serde_json::json!("the printed values are compared in table-6-2 / table-6-3")
            };
            figure_product(
                e.id,
                r,
                st::error_chart(&lm, &setup, comparison).map_err(ident_err_in(ctx))?,
            )
        }
        IdentPreset::Bounds(default_model, output, caption) => {
            let lm = ctx.model_or(default_model)?;
            let report = ctx.uses_report_inputs();
            // c of (5-58a)/(5-60): 7 for one axis of the baseline (Section 5's ~22 % floor), 16 advanced.
            let c = if default_model == BASELINE && report {
                7.0
            } else {
                st::bounds_coefficient(&lm)
            };
            let mut setups = Vec::new();
            for ts in [TestSignal::Ts1, TestSignal::Ts2] {
                let s = ctx.noise_setup(ts, output, T_ID_300)?;
                setups.push(NoiseSetup { test_signal: ts, ..s });
            }
            let setups = [setups[0], setups[1]];
            let line = if default_model == BASELINE && report {
                LoopLine::RateGain(BASELINE_RATE_GAIN)
            } else if report {
                let a = super::control::advanced(ctx)?;
                let omega = acoss_analyses::freq::log_grid_with_modes(&lm.model, OMEGA_RANGE.0, OMEGA_RANGE.1, N_GRID);
                let (inv, q) = acoss_analyses::studies::control::inverse_compensator_gain(&a, &omega)
                    .map_err(|err| super::control::ctrl(Some(&a.truth), err))?;
                LoopLine::Compensator(inv, q)
            } else {
                LoopLine::None
            };
            let study = st::tf_bounds(
                r,
                caption,
                &lm,
                &setups,
                c,
                OMEGA_RANGE,
                N_GRID,
                &line,
                default_model == BASELINE && report,
            );
            figure_product(e.id, r, study)
        }
    }
}
