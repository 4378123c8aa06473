//! Expected-likelihood surfaces of ACOSS-16 Section 4 (Figs 4-4..4-6) and their extensions —
//! presets of `acoss likelihood`.

use super::{Entry, Item, Kind, Preset, Product, Status, figure_product};
use crate::context::{Ctx, LoadedModel, Opt};
use crate::error::BadInput;
use acoss_analyses::likelihood::{KalmanSetup, LikelihoodError};
use acoss_analyses::studies::likelihood::{LikelihoodSettings, SweepGrid, likelihood_surface};
use indicatif::{ProgressBar, ProgressStyle};

const BASELINE: &str = "acoss2-baseline";
const ADVANCED: &str = "acoss2-advanced";
/// The identified mode of every default sweep (the first non-isolator roll mode).
const DEFAULT_MODE: u32 = 9;

/// A likelihood item.
#[derive(Debug, Clone, Copy)]
pub struct LikelihoodPreset {
    /// Caption.
    pub caption: &'static str,
    /// Default truth.
    pub model: &'static str,
    /// Grid.
    pub grid: SweepGrid,
    /// Kalman filter on (W_d = W*) or off (W_d = 0).
    pub filter: bool,
    /// The report's statement.
    pub comparison: &'static str,
}

/// The catalogue entries.
pub fn entries() -> Vec<Entry> {
    let e = |id, reproduces, note, caption, model, omega, zeta, log_omega, filter, comparison| Entry {
        id,
        reproduces,
        kind: Kind::Figure,
        status: Status::Approximated,
        note,
        preset: Preset::Likelihood(LikelihoodPreset {
            caption,
            model,
            grid: SweepGrid { omega, zeta, log_omega },
            filter,
            comparison,
        }),
    };
    const NONE: &str = "no printed values (report figures are surface sketches of an unpublished model)";
    vec![
        e(
            "fig-4-4",
            "ACOSS-16 Fig. 4-4",
            "the report's 14-mode Shuttle/RMS truth is not public: 7-mode baseline roll axis at 200 Hz, mode 9 swept",
            "Expected Likelihood Function: Coarse Sweep",
            BASELINE,
            (0.8, 1.2, 41),
            (0.2, 3.0, 41),
            false,
            true,
            NONE,
        ),
        e(
            "fig-4-5",
            "ACOSS-16 Fig. 4-5",
            "as fig-4-4; filter bias here ω −0.10 %, ζ −7.5 % (report's Shuttle case: 2 %, 4 %)",
            "Expected Likelihood Function: Fine Sweep",
            BASELINE,
            (0.985, 1.015, 121),
            (0.6, 1.5, 121),
            false,
            true,
            "report (14-mode Shuttle truth, not public): minimum biased by 2 % in frequency and 4 % in damping with the filter; here the roll-axis biases are in `minima`",
        ),
        e(
            "fig-4-6",
            "ACOSS-16 Fig. 4-6",
            "as fig-4-4 with W_d = 0: only the order-mismatch bias is left (ω +0.002 %, ζ +0.8 %)",
            "Expected Likelihood Function: Fine Sweep, No Process Noise in the Filter (W_d = 0)",
            BASELINE,
            (0.985, 1.015, 121),
            (0.6, 1.5, 121),
            false,
            false,
            "report: with W_d = 0 the minimum matches the truth within the grid increments; here `minima` gives the remaining order-mismatch bias",
        ),
        e(
            "likelihood-advanced",
            "ACOSS-16 Figs. 4-5/4-6 for the advanced concept (3×3, new)",
            "new: 21-mode 3×3 truth, mode 9 swept",
            "Expected Likelihood Function, Advanced Concept (3×3): Fine Sweep",
            ADVANCED,
            (0.985, 1.015, 101),
            (0.6, 1.5, 101),
            false,
            true,
            NONE,
        ),
        e(
            "likelihood-broad-sweep",
            "ACOSS-16 remark after Fig. 4-4 (broad frequency sweep, new)",
            "new: dips near coupled modes, none near the five modes with κ ≈ 0 (below 1e-4 in magnitude)",
            "Expected Likelihood Function, Broad Frequency Sweep (advanced concept, 3×3)",
            ADVANCED,
            (1.5, 110.0, 1201),
            (0.5, 2.0, 16),
            true,
            true,
            NONE,
        ),
    ]
}

/// The options the likelihood presets use.
pub fn accepts() -> Vec<Opt> {
    vec![
        Opt::Model,
        Opt::Mode,
        Opt::SampleRate,
        Opt::W0Filter,
        Opt::Discretization,
        Opt::TId,
        Opt::U0,
        Opt::R0,
        Opt::W0,
        Opt::TestSignal,
    ]
}

fn lik_err(lm: &LoadedModel, e: LikelihoodError) -> anyhow::Error {
    match e {
        LikelihoodError::InvalidOption { field, value, reason } => {
            anyhow::Error::new(BadInput(crate::error::option_message(field, &value, &reason)))
        }
        LikelihoodError::InvalidModel(m) => anyhow::Error::new(BadInput(format!("{}: {m}", lm.source))),
        // A numerical failure on the user's model (not on an embedded one) is caused by the
        // model: exit 2 with the reason.
        other if !lm.source.starts_with("embedded:") => anyhow::Error::new(BadInput(format!(
            "{}: {other}: the likelihood is not computable for this model (its values or scales are beyond what the sampled filter equations resolve)",
            lm.source
        ))),
        other => anyhow::anyhow!(other),
    }
}

/// The truth of a preset: the baseline roll axis (SISO, b₄) or the model itself.
fn truth_model(ctx: &Ctx, p: &LikelihoodPreset) -> anyhow::Result<LoadedModel> {
    let mut lm = ctx.model_or(p.model)?;
    if ctx.uses_report_inputs() && p.model == BASELINE {
        lm.model = acoss_analyses::studies::records::roll_axis(&lm.model);
        lm.source
            .push_str(" (roll axis: torque x → rotation x at node 44, modes 9, 10, 11, 16, 22, 26, 29)");
    }
    Ok(lm)
}

/// Runs a preset.
pub fn run(e: &Item<'_>, p: &LikelihoodPreset, ctx: &Ctx) -> anyhow::Result<Product> {
    let lm = truth_model(ctx, p)?;
    // The report sweeps mode 9 (the roll mode); a model without it sweeps its first mode.
    let mode = match ctx.options.sweep_mode {
        Some(m) => m,
        None if lm.model.mode(DEFAULT_MODE).is_some() => DEFAULT_MODE,
        None => lm.model.modes.first().map_or(DEFAULT_MODE, |m| m.id),
    };
    if lm.model.mode(mode).is_none() {
        return Err(BadInput(format!(
            "{}: option --mode = {mode}: the truth model has no mode {mode}",
            lm.source
        ))
        .into());
    }
    let setup = ctx.kalman_setup(KalmanSetup::report())?;
    // Fig. 4-6: the filter is designed with W_d = 0 (no filter) unless --w0-filter says otherwise.
    let setup = if !p.filter && ctx.options.w0_filter.is_none() {
        KalmanSetup {
            w0_filter: 0.0,
            ..setup
        }
    } else {
        setup
    };
    let s = LikelihoodSettings {
        caption: p.caption.into(),
        reproduces: e.reproduces.into(),
        mode,
        setup,
        grid: p.grid,
        comparison: p.comparison.into(),
    };
    let bar = ctx.show_progress.then(|| {
        let b = ProgressBar::new(p.grid.omega.2 as u64);
        b.set_style(
            ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} frequencies {msg}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        b.set_message(e.id.to_string());
        b
    });
    let progress = |k: usize| {
        if let Some(b) = &bar {
            b.set_position(k as u64);
        }
    };
    let study = likelihood_surface(&lm, &s, &progress).map_err(|err| lik_err(&lm, err))?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    figure_product(e.id, e.reproduces, study)
}
