//! CASES (NASA Langley, seed `002`) — the boom stand-in and its mode shapes, the impulse
//! response, the sine-dwell campaign, ERA, influence coefficients and the closed loop.
//! The simulator and each campaign (per seed and ERA order) are built once per process.

use super::{Entry, Item, Kind, ModelUse, Preset, Product, Status, figure_product, table_product};
use crate::context::{Ctx, Opt};
use crate::error::BadInput;
use acoss_analyses::cases::sid::SidOptions;
use acoss_analyses::cases::{CasesError, CasesPrinted};
use acoss_analyses::studies::cases::{self as st, Bench, Campaign, DEFAULT_LQR_WEIGHT};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

const FE_NOTE: &str = "the CASES FE model (663 grid points, 2050 beam elements) is not public: a documented 3-D frame stand-in (assets/cases/cases-boom.toml) tuned to the paper's frequency table (within 3.8 %) replaces it";

/// A CASES item.
#[derive(Debug, Clone, Copy)]
pub enum CasesPreset {
    /// Animated mode shapes (or a user's structure file).
    Modes,
    /// The frequency table.
    FeModes,
    /// The impulse response.
    Impulse,
    /// The sine dwell of flexible mode k (0-based).
    SineDwell(usize),
    /// ERA results.
    Era,
    /// The identification table.
    IdTable,
    /// Influence coefficients.
    Influence,
    /// Closed loop.
    ClosedLoop,
}

/// The options a preset uses.
pub fn accepts(p: &CasesPreset) -> Vec<Opt> {
    match p {
        CasesPreset::Modes => vec![Opt::Model],
        CasesPreset::FeModes | CasesPreset::Impulse => Vec::new(),
        CasesPreset::SineDwell(_) | CasesPreset::Era | CasesPreset::IdTable | CasesPreset::Influence => {
            vec![Opt::Seed, Opt::EraOrder]
        }
        CasesPreset::ClosedLoop => vec![Opt::Seed, Opt::EraOrder, Opt::LqrWeight],
    }
}

/// What `--model` means for a preset.
pub fn model_use(p: &CasesPreset) -> ModelUse {
    match p {
        CasesPreset::Modes => ModelUse::Structure,
        _ => ModelUse::None(
            "the CASES campaign runs on the simulator of the boom stand-in (assets/cases/cases-boom.toml); run your own structure's mode shapes with `acoss modes FILE` and your own free-decay records with `acoss era DATA`",
        ),
    }
}

fn cases_err(e: CasesError) -> anyhow::Error {
    match e {
        CasesError::InvalidParameter { field, value, reason } if field == "era_order" || field == "lqr_weight" => {
            BadInput(format!("option --{} = {value}: {reason}", field.replace('_', "-"))).into()
        }
        CasesError::InvalidParameter { .. } => BadInput(format!("{}: {e}", acoss_assets::CASES_BOOM.path)).into(),
        other => anyhow::anyhow!(other),
    }
}

fn bench() -> anyhow::Result<Arc<Bench>> {
    static BENCH: OnceLock<Arc<Bench>> = OnceLock::new();
    if let Some(b) = BENCH.get() {
        return Ok(b.clone());
    }
    let b = Arc::new(st::bench(acoss_assets::CASES_BOOM.text).map_err(cases_err)?);
    Ok(BENCH.get_or_init(|| b).clone())
}

fn seed(ctx: &Ctx) -> u64 {
    ctx.options.seed.unwrap_or(1)
}

fn era_order(ctx: &Ctx) -> anyhow::Result<usize> {
    let n = ctx.options.era_order.unwrap_or(SidOptions::default().order);
    if !(2..=40).contains(&n) || !n.is_multiple_of(2) {
        return Err(BadInput(format!("option --era-order = {n}: must be even and in 2..=40")).into());
    }
    Ok(n)
}

/// Campaigns by (seed, ERA order).
type CampaignCache = HashMap<(u64, usize), Arc<Campaign>>;

fn campaign(ctx: &Ctx) -> anyhow::Result<(Arc<Bench>, Arc<Campaign>)> {
    static CACHE: OnceLock<Mutex<CampaignCache>> = OnceLock::new();
    let s = seed(ctx);
    let order = era_order(ctx)?;
    let b = bench()?;
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(c) = cache
        .lock()
        .map_err(|_| anyhow::anyhow!("campaign cache poisoned"))?
        .get(&(s, order))
    {
        return Ok((b, c.clone()));
    }
    let bar = ctx.show_progress.then(|| {
        let pb = indicatif::ProgressBar::new_spinner();
        pb.set_message(format!(
            "CASES: {} sine-dwell tests, ERA and influence coefficients (seed {s})",
            b.tests.len()
        ));
        pb.enable_steady_tick(std::time::Duration::from_millis(120));
        pb
    });
    let c = Arc::new(st::campaign(&b, s, order).map_err(cases_err)?);
    if let Some(pb) = bar {
        pb.finish_and_clear();
    }
    cache
        .lock()
        .map_err(|_| anyhow::anyhow!("campaign cache poisoned"))?
        .insert((s, order), c.clone());
    Ok((b, c))
}

fn printed() -> anyhow::Result<CasesPrinted> {
    CasesPrinted::from_toml(acoss_assets::CASES_PRINTED.text).map_err(cases_err)
}

/// The catalogue entries.
pub fn entries() -> Vec<Entry> {
    use CasesPreset as C;
    let e = |id, reproduces, kind, note, p| Entry {
        id,
        reproduces,
        kind,
        status: Status::Approximated,
        note,
        preset: Preset::Cases(p),
    };
    let (f, t) = (Kind::Figure, Kind::Table);
    let mut v = vec![
        e(
            "cases-modes",
            "CASES frequency table (modes 7-14) and FE model sketch",
            f,
            FE_NOTE,
            C::Modes,
        ),
        e(
            "cases-fe-modes",
            "CASES 'TABLE - List of frequencies obtained from the FEM and used in the simulations'",
            t,
            FE_NOTE,
            C::FeModes,
        ),
        e(
            "cases-impulse",
            "CASES 'OPEN-LOOP RESPONSE TO AN IMPULSE 1 N-SEC'",
            f,
            "1 N·s on the tip thruster (y); tip displacement of the stand-in model",
            C::Impulse,
        ),
    ];
    const DWELL: [(&str, &str); 8] = [
        (
            "cases-sine-dwell-1",
            "CASES sine-dwell test of flexible mode 1 and 'EFFECTS OF QUANTIZATION'",
        ),
        (
            "cases-sine-dwell-2",
            "CASES sine-dwell test of flexible mode 2 and 'EFFECTS OF QUANTIZATION'",
        ),
        (
            "cases-sine-dwell-3",
            "CASES sine-dwell test of flexible mode 3 and 'EFFECTS OF QUANTIZATION'",
        ),
        (
            "cases-sine-dwell-4",
            "CASES sine-dwell test of flexible mode 4 and 'EFFECTS OF QUANTIZATION'",
        ),
        (
            "cases-sine-dwell-5",
            "CASES sine-dwell test of flexible mode 5 and 'EFFECTS OF QUANTIZATION'",
        ),
        (
            "cases-sine-dwell-6",
            "CASES sine-dwell test of flexible mode 6 and 'EFFECTS OF QUANTIZATION'",
        ),
        (
            "cases-sine-dwell-7",
            "CASES sine-dwell test of flexible mode 7 and 'EFFECTS OF QUANTIZATION'",
        ),
        (
            "cases-sine-dwell-8",
            "CASES sine-dwell test of flexible mode 8 and 'EFFECTS OF QUANTIZATION'",
        ),
    ];
    for (k, (id, reproduces)) in DWELL.iter().enumerate() {
        v.push(e(
            id,
            reproduces,
            f,
            "best-excited actuator of the mode, forced then free decay at its best sensor; noise, quantisation and the 6 × peak range rule of the paper; stand-in FE model",
            C::SineDwell(k),
        ));
    }
    v.extend([
        e("cases-era", "CASES 'SYSTEM IDENTIFICATION RESULTS' (ERA: singular values, stabilisation, MAC)", f, "ERA on the free decays of all 7 actuators per mode, refined by nonlinear least squares; stand-in FE model", C::Era),
        e("cases-id", "CASES 'SYSTEM IDENTIFICATION RESULTS' table (truth / paper / acoss)", t, "identified from the simulated campaign at the paper's noise and quantisation; truth = stand-in model", C::IdTable),
        e("cases-influence", "CASES 'ACTUATOR INFLUENCE COEFFICIENTS' (BPER vs BID)", t, "least squares and b-coefficient envelope for all 56 mode-actuator pairs, mass-normalised through collocated gyros/accelerometers and compared with the stand-in's FE b (the paper's BPER/BID numbers belong to its unpublished FE model)", C::Influence),
        e("cases-closed-loop", "CASES 'CLOSED-LOOP PERFORMANCE' (time to damp)", f, "LQG from the identified model only, run on the truth simulator with noise and quantisation", C::ClosedLoop),
    ]);
    v
}

/// Runs a preset.
pub fn run(e: &Item<'_>, p: &CasesPreset, ctx: &Ctx) -> anyhow::Result<Product> {
    let r = e.reproduces;
    match *p {
        CasesPreset::Modes => {
            let study = match &ctx.structure_override {
                Some((s, src)) => st::mode_shapes(s.clone(), src, None),
                None => {
                    if ctx.model_override.is_some() {
                        return Err(BadInput(
                            "cases-modes: --model must be a structure file (schema = \"acoss-structure-modes/1\", see the README), not a modal model".into(),
                        )
                        .into());
                    }
                    let b = bench()?;
                    st::mode_shapes(st::boom_structure(&b), acoss_assets::CASES_BOOM.path, Some(&b))
                }
            }
            .map_err(cases_err)?;
            figure_product(e.id, r, study)
        }
        CasesPreset::FeModes => table_product(e.id, r, st::fe_table(&*bench()?, acoss_assets::CASES_BOOM.path)),
        CasesPreset::Impulse => figure_product(e.id, r, st::impulse(&*bench()?, &printed()?).map_err(cases_err)?),
        CasesPreset::SineDwell(k) => {
            let (b, c) = campaign(ctx)?;
            figure_product(e.id, r, st::sine_dwell(&b, &c, &printed()?, k).map_err(cases_err)?)
        }
        CasesPreset::Era => {
            let (_, c) = campaign(ctx)?;
            figure_product(e.id, r, st::era(&c, &printed()?))
        }
        CasesPreset::IdTable => {
            let (_, c) = campaign(ctx)?;
            table_product(e.id, r, st::id_table(&c, &printed()?))
        }
        CasesPreset::Influence => {
            let (b, c) = campaign(ctx)?;
            table_product(e.id, r, st::influence_table(&b, &c))
        }
        CasesPreset::ClosedLoop => {
            let (b, c) = campaign(ctx)?;
            let rho = ctx.options.lqr_weight.unwrap_or(DEFAULT_LQR_WEIGHT);
            if !(rho.is_finite() && rho > 0.0) {
                return Err(BadInput(format!("option --lqr-weight = {rho}: must be finite and > 0")).into());
            }
            figure_product(e.id, r, st::closed_loop(&b, &c, &printed()?, rho).map_err(cases_err)?)
        }
    }
}
