//! ACOSS-16 Tables 6-1..6-7: computed errors side by side with the printed ones.
//!
//! # Purpose
//! Builds, for every entry of a printed table, the value acoss computes with the same
//! inputs (or with the user's options), the printed value and the relative deviation, and
//! decides agreement with the table's tolerance ([`crate::printed::errors`]).
//!
//! | table | analysis | model | tolerance |
//! |---|---|---|---|
//! | 6-1a/b/c | [`super::approx`], SISO ILAS per axis | baseline, axis group | 0.1 % or printed rounding |
//! | 6-2 | approximate, 3×3 ILAS | baseline | 0.1 % or printed rounding |
//! | 6-3 | approximate, non-ILAS | advanced | 0.1 % or printed rounding |
//! | 6-4 | [`super::exact`] at α* | advanced | 0.5 % or printed rounding |
//! | 6-5 | exact, $T_{ID}$ = 300 s, worst mode per column | advanced | printed rounding (3 digits) |
//! | 6-6 | approximate W errors, 300 s, worst mode | advanced | printed rounding, or the rounding inherited from Table 6-3 |
//! | 6-7 | $100(\sigma_\text{exact}/\sigma_\text{approx} - 1)$ | advanced | ±0.3 points |

use super::approx::{ModeAccuracy, approximate_errors};
use super::exact::{ExactOptions, ExpectedLikelihood};
use super::fisher::{BLOCK_MODES, FisherErrors, exact_errors_at_truth};
use super::{IdentError, NoiseSetup, ParamKind, Source};
use crate::model::ModalModel;
use crate::printed::errors::{Cell, Channels, PrintedErrorTable, WorstCaseTables};
use crate::section3::TestSignal;
use serde::Serialize;
use std::collections::BTreeMap;

/// Per mode id: (parameter, nominal value, absolute 1σ error).
pub type ModeErrors = BTreeMap<u32, Vec<(ParamKind, f64, f64)>>;

/// Relative tolerance of Tables 6-1a/b/c, 6-2, 6-3 (acceptance of the identifiability issue).
pub const TOL_APPROX: f64 = 1e-3;
/// Relative tolerance of Table 6-4's absolute errors.
pub const TOL_EXACT: f64 = 5e-3;
/// Tolerance of Table 6-7's percentages (points).
pub const TOL_PCT_POINTS: f64 = 0.3;

/// `abs` or `rel`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ErrKind {
    /// Absolute 1σ error.
    Abs,
    /// Relative 1σ error.
    Rel,
}

impl ErrKind {
    /// `abs`/`rel`.
    pub fn as_str(self) -> &'static str {
        match self {
            ErrKind::Abs => "abs",
            ErrKind::Rel => "rel",
        }
    }
}

/// One entry of a table.
#[derive(Debug, Clone, Serialize)]
pub struct Entry {
    /// Table id (`6-3`, `6-5 TS1 position`, …).
    pub table: String,
    /// Mode id.
    pub mode: u32,
    /// Parameter name (`w2`, `2zw`, `b1`..`b3`, `c1`..`c3`, `cb`).
    pub parameter: String,
    /// Error source.
    pub source: Source,
    /// Absolute or relative.
    pub kind: ErrKind,
    /// The printed value as transcribed (`None` when the options differ from the report's).
    pub printed: Option<String>,
    /// Printed value parsed (None when illegible or not compared).
    pub printed_value: Option<f64>,
    /// acoss's value.
    pub acoss: f64,
    /// (acoss − printed)/printed, when both exist and printed ≠ 0.
    pub rel_dev: Option<f64>,
    /// Agreement within the table's tolerance (None: not compared).
    pub agrees: Option<bool>,
    /// Exempt from the acceptance (inferred nominal value).
    pub exempt: bool,
    /// OCR note of the printed cell.
    pub note: Option<String>,
}

/// Condition (6-1) per mode: printed RATIO and the value from the published modes.
#[derive(Debug, Clone, Serialize)]
pub struct RatioEntry {
    /// Mode.
    pub mode: u32,
    /// Printed RATIO.
    pub printed: Option<String>,
    /// From the published modes only (not comparable: the report includes unpublished lower modes).
    pub acoss: f64,
}

/// A computed table.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorTable {
    /// Table id.
    pub id: String,
    /// Whether printed values were compared (report inputs).
    pub compared: bool,
    /// Entries.
    pub entries: Vec<Entry>,
    /// RATIO column (Tables 6-1..6-3).
    pub ratios: Vec<RatioEntry>,
    /// Summary.
    pub summary: Summary,
}

/// Counts of a comparison.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Summary {
    /// Entries with a legible printed value that were compared.
    pub compared: usize,
    /// Of those, agreeing.
    pub agree: usize,
    /// Entries whose printed value is illegible or absent in the OCR.
    pub illegible: usize,
    /// Exempt entries.
    pub exempt: usize,
    /// Largest |rel. dev.| among compared, non-zero printed values.
    pub max_abs_rel_dev: f64,
}

fn summarize(entries: &[Entry]) -> Summary {
    let mut s = Summary::default();
    for e in entries {
        if e.exempt {
            s.exempt += 1;
        } else if let Some(a) = e.agrees {
            s.compared += 1;
            if a {
                s.agree += 1;
            }
            if let Some(d) = e.rel_dev {
                s.max_abs_rel_dev = s.max_abs_rel_dev.max(d.abs());
            }
        } else if e.printed.as_deref() == Some("?") {
            s.illegible += 1;
        }
    }
    s
}

fn param_name(kind: ParamKind, b_offset: usize, c_offset: usize) -> String {
    match kind {
        ParamKind::B(l) => format!("b{}", l + 1 + b_offset),
        ParamKind::C(m) => format!("c{}", m + 1 + c_offset),
        k => k.name(),
    }
}

/// Which entry: table, mode, parameter, source, kind.
struct Key<'a> {
    table: &'a str,
    mode: u32,
    parameter: String,
    source: Source,
    kind: ErrKind,
}

/// The printed side of an entry: the cell, whether it is exempt, its OCR note.
type PrintedSide<'a> = Option<(&'a Cell, bool, Option<&'a str>)>;

fn entry(key: Key<'_>, acoss: f64, printed: PrintedSide<'_>, tol: f64) -> Entry {
    let Key {
        table,
        mode,
        parameter,
        source,
        kind,
    } = key;
    let (printed_text, printed_value, agrees, exempt, note) = match printed {
        None => (None, None, None, false, None),
        Some((c, exempt, note)) => {
            let agrees = if exempt { None } else { c.agrees(acoss, tol) };
            (Some(c.text.clone()), c.value, agrees, exempt, note.map(str::to_string))
        }
    };
    let rel_dev = printed_value
        .filter(|p| *p != 0.0)
        .map(|p| (acoss.abs() - p.abs()) / p.abs());
    Entry {
        table: table.into(),
        mode,
        parameter,
        source,
        kind,
        printed: printed_text,
        printed_value,
        acoss,
        rel_dev,
        agrees,
        exempt,
        note,
    }
}

/// The model a printed table was computed for: its mode group and channels.
pub fn table_model(printed: &PrintedErrorTable, model: &ModalModel) -> Result<ModalModel, IdentError> {
    let mut m = model.clone();
    if let Some(g) = &printed.group
        && let Some(group) = model.group(g)
    {
        m = m.with_modes(&group.modes.clone());
    }
    if let Channels::Siso { input, output } = printed.channels {
        if input >= model.n_inputs() || output >= model.n_outputs() {
            return Err(IdentError::InvalidOption {
                field: "model",
                value: format!("{}×{} channels", model.n_outputs(), model.n_inputs()),
                reason: format!(
                    "table {} needs input {} and output {}",
                    printed.id,
                    input + 1,
                    output + 1
                ),
            });
        }
        m = m.siso(input, output);
    }
    Ok(m)
}

fn offsets(printed: &PrintedErrorTable) -> (usize, usize) {
    match printed.channels {
        Channels::Siso { input, output } => (input, output),
        Channels::All => (0, 0),
    }
}

/// Tables 6-1a/b/c, 6-2, 6-3: approximate errors of every mode, compared with the
/// printed values when `compare` (report inputs).
pub fn approximate_table(
    printed: &PrintedErrorTable,
    model: &ModalModel,
    setup: &NoiseSetup,
    compare: bool,
) -> Result<ErrorTable, IdentError> {
    let m = table_model(printed, model)?;
    let acc: Vec<ModeAccuracy> = approximate_errors(&m, setup)?;
    let (bo, co) = offsets(printed);
    let mut entries = Vec::new();
    for ma in &acc {
        let pm = if compare { printed.mode(ma.mode) } else { None };
        for p in &ma.params {
            let name = param_name(p.kind, bo, co);
            let pi = printed.params.iter().position(|x| *x == name);
            for (source, row_abs, row_rel) in [
                (Source::R, "abs_R", "rel_R"),
                (Source::W, "abs_W", "rel_W"),
                (Source::T, "abs_T", "rel_T"),
            ] {
                for (kind, row, value) in [
                    (ErrKind::Abs, row_abs, p.abs.get(source)),
                    (ErrKind::Rel, row_rel, p.rel.get(source)),
                ] {
                    let cell = match (pm, pi) {
                        (Some(pm), Some(pi)) => pm
                            .cell(row, pi)
                            .map(|c| (c, pm.exempt.contains(&name), pm.note(&name, row))),
                        _ => None,
                    };
                    let key = Key {
                        table: &printed.id,
                        mode: ma.mode,
                        parameter: name.clone(),
                        source,
                        kind,
                    };
                    entries.push(entry(key, value, cell, TOL_APPROX));
                }
            }
        }
    }
    let ratios = super::approx::separation_ratio(&m)
        .into_iter()
        .map(|(mode, r)| RatioEntry {
            mode,
            printed: if compare {
                printed.mode(mode).and_then(|p| p.ratio.clone())
            } else {
                None
            },
            acoss: r,
        })
        .collect();
    let summary = summarize(&entries);
    Ok(ErrorTable {
        id: printed.id.clone(),
        compared: compare,
        entries,
        ratios,
        summary,
    })
}

/// Exact measurement-noise errors of every mode of `model` (truth = identification model,
/// α = α*), by the report's method for other test signals/measurements: the exact Hessian
/// of the position/Test-Signal-1 kernel, each mode's errors then scaled by the Section 5
/// substitution $\sqrt{(U_0/R_0)\,/\,(U_\text{eff}(\omega_i)/R_\text{eff}(\omega_i))}$.
/// Returns per mode the list of (kind, nominal, abs error).
pub fn exact_mode_errors(model: &ModalModel, setup: &NoiseSetup) -> Result<ModeErrors, IdentError> {
    exact_mode_errors_with_info(model, setup).map(|(e, _)| e)
}

/// [`exact_mode_errors`] with how the Fisher information was inverted (every mode pair
/// kept for models of up to 128 modes; see [`crate::ident::fisher`]).
pub fn exact_mode_errors_with_info(
    model: &ModalModel,
    setup: &NoiseSetup,
) -> Result<(ModeErrors, FisherErrors), IdentError> {
    setup.validate()?;
    let lik = ExpectedLikelihood::new(model, model, &ExactOptions::position(setup.u0, setup.r0))?;
    let info = exact_errors_at_truth(&lik, setup.t_id_s, BLOCK_MODES)?;
    let mut out = ModeErrors::new();
    for e in info.errors.iter().cloned() {
        let w = model.mode(e.id.mode).map(|m| m.omega_rad_per_s).unwrap_or(1.0);
        let scale = ((setup.u0 / setup.r0) / (setup.u_eff(w) / setup.r_eff(w))).sqrt();
        out.entry(e.id.mode)
            .or_default()
            .push((e.id.kind, e.nominal, e.abs * scale));
    }
    // Eliminated elements appear with zero error.
    for m in &model.modes {
        let list = out.entry(m.id).or_default();
        let kinds: Vec<ParamKind> = list.iter().map(|x| x.0).collect();
        for (l, &b) in m.b.iter().enumerate() {
            if !kinds.contains(&ParamKind::B(l)) && !model.ilas && model.n_inputs() * model.n_outputs() > 1 {
                list.push((ParamKind::B(l), b, 0.0));
            }
        }
        for (k, &c) in m.c.iter().enumerate() {
            if !kinds.contains(&ParamKind::C(k)) && !model.ilas && model.n_inputs() * model.n_outputs() > 1 {
                list.push((ParamKind::C(k), c, 0.0));
            }
        }
        list.sort_by_key(|x| x.0);
    }
    Ok((out, info))
}

/// Normaliser of a relative error: ω², 2ζω, |b|, and |c| or (Table 6-4's print) |c₃|.
fn normaliser(model: &ModalModel, mode: u32, kind: ParamKind, nominal: f64, c_last: bool) -> f64 {
    let m = model.mode(mode).expect("mode of the model");
    match kind {
        ParamKind::Omega2 | ParamKind::TwoZetaOmega | ParamKind::Cb => nominal.abs(),
        ParamKind::B(_) => m.b_norm(),
        ParamKind::C(_) => {
            if c_last {
                m.c.last().map_or(1.0, |x| x.abs())
            } else {
                m.c_norm()
            }
        }
    }
}

/// Table 6-4: exact errors compared with the printed ones (relative c errors with the
/// table's printed normaliser).
pub fn exact_table(
    printed: &PrintedErrorTable,
    model: &ModalModel,
    setup: &NoiseSetup,
    compare: bool,
) -> Result<ErrorTable, IdentError> {
    let m = table_model(printed, model)?;
    let errs = exact_mode_errors(&m, setup)?;
    let c_last = printed.rel_c_normaliser == "|c3|" && m.n_outputs() == 3;
    let mut entries = Vec::new();
    for (mode, list) in &errs {
        let pm = if compare { printed.mode(*mode) } else { None };
        for &(kind, nominal, abs) in list {
            let name = kind.name();
            let pi = printed.params.iter().position(|x| *x == name);
            let rel = abs / normaliser(&m, *mode, kind, nominal, c_last);
            for (k, row, v) in [(ErrKind::Abs, "abs_R", abs), (ErrKind::Rel, "rel_R", rel)] {
                let cell = match (pm, pi) {
                    (Some(pm), Some(pi)) => pm
                        .cell(row, pi)
                        .map(|c| (c, pm.exempt.contains(&name), pm.note(&name, row))),
                    _ => None,
                };
                let key = Key {
                    table: &printed.id,
                    mode: *mode,
                    parameter: name.clone(),
                    source: Source::R,
                    kind: k,
                };
                entries.push(entry(key, v, cell, TOL_EXACT));
            }
        }
    }
    let summary = summarize(&entries);
    Ok(ErrorTable {
        id: printed.id.clone(),
        compared: compare,
        entries,
        ratios: Vec::new(),
        summary,
    })
}

/// The worst mode: the one whose largest relative error is largest.
fn worst_mode(rel: &BTreeMap<u32, Vec<(ParamKind, f64)>>) -> Option<u32> {
    rel.iter()
        .map(|(m, v)| (*m, v.iter().map(|x| x.1).fold(0.0, f64::max)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|x| x.0)
}

fn cell_of(values: &[String], params: &[String], name: &str) -> Option<Cell> {
    let i = params.iter().position(|p| p == name)?;
    Cell::parse(&values[i]).ok()
}

/// Table 6-5: worst-case relative errors due to measurement noise at $T_{ID}$ = 300 s
/// (or the setup's $T_{ID}$) for Test Signal 1/position and Test Signal 2/rate, from the
/// exact analysis (relative c errors normalised as Table 6-4 prints them).
/// `setups` gives the two columns' setups (report: [`NoiseSetup::report`] with 300 s).
pub fn table_6_5(
    model: &ModalModel,
    setups: &[NoiseSetup; 2],
    printed: Option<&WorstCaseTables>,
) -> Result<ErrorTable, IdentError> {
    let mut entries = Vec::new();
    for (ci, setup) in setups.iter().enumerate() {
        let errs = exact_mode_errors(model, setup)?;
        let c_last = model.n_outputs() == 3;
        let rel: BTreeMap<u32, Vec<(ParamKind, f64)>> = errs
            .iter()
            .map(|(m, v)| {
                (
                    *m,
                    v.iter()
                        .map(|&(k, nom, a)| (k, a / normaliser(model, *m, k, nom, c_last)))
                        .collect(),
                )
            })
            .collect();
        let Some(worst) = worst_mode(&rel) else { continue };
        let col = printed.map(|p| &p.table_6_5.column[ci]);
        let label = format!(
            "6-5 {} {}",
            match setup.test_signal {
                TestSignal::Ts1 => "TS1",
                TestSignal::Ts2 => "TS2",
            },
            setup.output.as_str()
        );
        for &(kind, v) in &rel[&worst] {
            let name = kind.name();
            let cell = col.and_then(|c| cell_of(&c.values, &printed.expect("col").table_6_5.params, &name));
            let note = col.and_then(|c| c.notes.iter().find(|(k, _)| *k == name).map(|(_, n)| n.as_str()));
            let key = Key {
                table: &label,
                mode: worst,
                parameter: name,
                source: Source::R,
                kind: ErrKind::Rel,
            };
            let mut e = entry(key, v, cell.as_ref().map(|c| (c, false, note)), 0.0);
            // The printed worst mode must be acoss's worst mode too.
            if let Some(c) = col
                && c.mode.parse::<u32>().ok() != Some(worst)
            {
                e.agrees = Some(false);
                e.note = Some(format!("printed worst mode {} differs from acoss's {worst}", c.mode));
            }
            entries.push(e);
        }
    }
    let summary = summarize(&entries);
    Ok(ErrorTable {
        id: "6-5".into(),
        compared: printed.is_some(),
        entries,
        ratios: Vec::new(),
        summary,
    })
}

/// Table 6-6: worst-case relative errors due to process noise at 300 s (approximate
/// analysis, whose W errors are the report's upper bound (5-45a)).
pub fn table_6_6(
    model: &ModalModel,
    setup: &NoiseSetup,
    printed: Option<&WorstCaseTables>,
) -> Result<ErrorTable, IdentError> {
    let acc = approximate_errors(model, setup)?;
    let worst = acc
        .iter()
        .max_by(|a, b| {
            let fa = a.params.iter().map(|p| p.rel.w).fold(0.0, f64::max);
            let fb = b.params.iter().map(|p| p.rel.w).fold(0.0, f64::max);
            fa.total_cmp(&fb)
        })
        .ok_or_else(|| IdentError::Mismatch("model has no modes".into()))?;
    let mut entries = Vec::new();
    for p in &worst.params {
        let name = p.kind.name();
        let t66 = printed.map(|t| &t.table_6_6);
        let cell = t66.and_then(|t| cell_of(&t.values, &t.params, &name));
        // An entry computed by the report from a rounded Table 6-3 value inherits that
        // rounding: widen its tolerance to the source's half unit (documented in the asset).
        let inherited = t66.and_then(|t| t.source_rounding.iter().find(|(k, _, _)| *k == name));
        let tol = inherited
            .and_then(|(_, src, _)| Cell::parse(src).ok())
            .and_then(|c| c.value.map(|v| c.half_unit / v.abs()))
            .unwrap_or(0.0);
        let note = inherited
            .map(|(_, _, n)| n.clone())
            .or_else(|| t66.and_then(|t| t.notes.iter().find(|(k, _)| *k == name).map(|(_, n)| n.clone())));
        let key = Key {
            table: "6-6",
            mode: worst.mode,
            parameter: name,
            source: Source::W,
            kind: ErrKind::Rel,
        };
        let mut e = entry(key, p.rel.w, cell.as_ref().map(|c| (c, false, None)), tol);
        e.note = note;
        entries.push(e);
    }
    let summary = summarize(&entries);
    Ok(ErrorTable {
        id: "6-6".into(),
        compared: printed.is_some(),
        entries,
        ratios: Vec::new(),
        summary,
    })
}

/// Table 6-7: percent increase of the exact over the approximate measurement-noise
/// errors for the close mode pairs (29/30, 33/34, 36/37).
pub fn table_6_7(
    model: &ModalModel,
    setup: &NoiseSetup,
    printed: Option<&WorstCaseTables>,
) -> Result<ErrorTable, IdentError> {
    let exact = exact_mode_errors(model, setup)?;
    let approx = approximate_errors(model, setup)?;
    let modes: Vec<u32> = match printed {
        Some(p) => p.table_6_7.row.iter().map(|r| r.mode).collect(),
        None => close_modes(model),
    };
    let mut entries = Vec::new();
    for mode in modes {
        let (Some(ex), Some(ap)) = (exact.get(&mode), approx.iter().find(|a| a.mode == mode)) else {
            continue;
        };
        let row = printed.and_then(|p| p.table_6_7.row.iter().find(|r| r.mode == mode));
        for &(kind, _, e_abs) in ex {
            let Some(a) = ap.param(kind) else { continue };
            if a.eliminated || e_abs == 0.0 {
                continue;
            }
            let pct = 100.0 * (e_abs / a.abs.r - 1.0);
            let name = kind.name();
            let cell = row.and_then(|r| cell_of(&r.values, &printed.expect("row").table_6_7.params, &name));
            let key = Key {
                table: "6-7",
                mode,
                parameter: name,
                source: Source::R,
                kind: ErrKind::Rel,
            };
            let mut e = entry(key, pct, cell.as_ref().map(|c| (c, false, None)), 0.0);
            // ±0.3 points, not a relative tolerance.
            if let Some(c) = &cell
                && let Some(v) = c.value
            {
                e.agrees = Some((pct - v).abs() <= TOL_PCT_POINTS);
            }
            entries.push(e);
        }
    }
    let summary = summarize(&entries);
    Ok(ErrorTable {
        id: "6-7".into(),
        compared: printed.is_some(),
        entries,
        ratios: Vec::new(),
        summary,
    })
}

/// Modes whose nearest neighbour is within $\Delta\omega/\omega \le 3\cdot 2\zeta$ (where the
/// one-mode-at-a-time assumption (5-40)' weakens).
pub fn close_modes(model: &ModalModel) -> Vec<u32> {
    let s = model.sorted_by_frequency();
    let mut out = Vec::new();
    for (i, m) in s.modes.iter().enumerate() {
        let near = s.modes.iter().enumerate().any(|(j, o)| {
            j != i && ((o.omega_rad_per_s - m.omega_rad_per_s).abs() / m.omega_rad_per_s) <= 6.0 * m.zeta.max(o.zeta)
        });
        if near {
            out.push(m.id);
        }
    }
    out
}
