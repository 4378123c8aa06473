//! Identification from records (issue 14, ACOSS-16's first recommendation): the Monte-Carlo
//! checks of the predicted accuracies and biases, and add one mode at a time (Fig. 6-3) —
//! presets of `acoss_analyses::studies::records`.

use super::{Entry, Item, Kind, Preset, Product, Status, figure_product};
use crate::context::{Ctx, Opt};
use acoss_analyses::studies::records;
use indicatif::{ProgressBar, ProgressStyle};

/// What a record item computes.
#[derive(Debug, Clone, Copy)]
pub enum RecordsPreset {
    /// The 10-mode advanced Monte Carlo against the exact analysis.
    MonteCarloAdvanced,
    /// The roll-axis Monte Carlo against the expected-likelihood minima.
    MonteCarloRoll,
    /// The 12-mode Monte Carlo with two rigid-body modes against the finite-record analysis.
    MonteCarloRigid,
    /// Add one mode at a time (Fig. 6-3).
    AddOneMode,
}

/// Why `--model` does not apply.
pub const NO_MODEL: &str = "the Monte-Carlo items are fixed designs on the embedded models (their predictions are printed in ACOSS-16); `acoss simulate` and `acoss identify` take your own model and records";

/// The catalogue entries.
pub fn entries() -> Vec<Entry> {
    let e = |id, reproduces, note, p| Entry {
        id,
        reproduces,
        kind: Kind::Figure,
        status: Status::Approximated,
        note,
        preset: Preset::Records(p),
    };
    vec![
        e(
            "ident-monte-carlo",
            "ACOSS-16 Recommendations (identification simulation) checking Table 6-4's exact analysis (new)",
            "new: 50 seeded TS2/rate experiments (300 s) on the first 10 advanced modes, each identified by output-error MLE; of 55 parameters (predicted error < 10 %) the empirical spread is within [0.8, 1.25] of the exact analysis for 45 (the frequencies of the close pair 9/10 are 2.3× it), of its extension to the finite record for 47, and with the record-to-record variation of the information for all 55",
            RecordsPreset::MonteCarloAdvanced,
        ),
        e(
            "ident-monte-carlo-rigid",
            "ACOSS-16 Recommendations (rigid-body modes in the exact identifiability analysis, new)",
            "new: the design of ident-monte-carlo with two synthetic rigid-body rotations added (the report's are not public); rigid-body b and c identified, ω = ζ = 0 held; checked against the expected Fisher information of the finite record from rest ; 45 of 57 parameters within [0.8, 1.25] of that bound, 50 of 57 with the record-to-record variation of the information, the 8 rigid-body coefficients 1.01–1.28 of the bound",
            RecordsPreset::MonteCarloRigid,
        ),
        e(
            "ident-monte-carlo-roll",
            "ACOSS-16 Figs 4-5 and 4-6 checked by Monte Carlo (new)",
            "new: 50 seeds of the roll-axis experiment, a one-mode model at mode 9: the mean of the estimated ω, ζ is within 2.3 standard errors of the I* minima without the filter and with the filter from rest (the exact one for these records); the steady-state filter from the first sample misses ζ on 300 s records (−3.7 SE) and is within on 1200 s records (−0.35 SE)",
            RecordsPreset::MonteCarloRoll,
        ),
        e(
            "ident-add-one-mode",
            "ACOSS-16 Fig. 6-3 on a simulated record (add one mode at a time from data; fig-6-3 is the expected likelihood, new)",
            "I falls with every added mode and levels off as in Fig. 6-3 (from a seeded TS1/position record of the first 10 advanced modes, not the report's expected likelihood of a 78-mode truth); modes closer than 10× the bound of (5-40) added together (9+10, 14+15, 22+23+24): all 70 estimates within 0.43 σ of all modes at once, final I equal to 2e-5; strictly one at a time 55 of 70 (mode 9 estimated before its neighbour 5 % away)",
            RecordsPreset::AddOneMode,
        ),
    ]
}

/// The options a preset uses.
pub fn accepts(p: &RecordsPreset) -> Vec<Opt> {
    match p {
        RecordsPreset::MonteCarloAdvanced | RecordsPreset::MonteCarloRoll | RecordsPreset::MonteCarloRigid => {
            vec![Opt::Seed, Opt::Seeds]
        }
        RecordsPreset::AddOneMode => Vec::new(),
    }
}

/// Runs a preset.
pub fn run(e: &Item<'_>, p: &RecordsPreset, ctx: &Ctx) -> anyhow::Result<Product> {
    let internal = |x: acoss_analyses::mle::MleError| anyhow::anyhow!("{}: {x}", e.id);
    let seeds = ctx.options.seeds.unwrap_or(50) as usize;
    let seed0 = ctx.options.seed.unwrap_or(1);
    let bar = ctx.show_progress.then(|| {
        let b = ProgressBar::new(
            seeds as u64
                * if matches!(p, RecordsPreset::MonteCarloRoll) {
                    records::ROLL_RUN_SETS as u64
                } else {
                    1
                },
        );
        b.set_style(
            ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} experiments {msg}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        b.set_message(e.id.to_string());
        b
    });
    let progress = || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let st = match p {
        RecordsPreset::MonteCarloAdvanced => {
            records::monte_carlo_advanced(
                &crate::context::embedded("acoss2-advanced")?.model,
                seeds,
                seed0,
                &progress,
            )
            .map_err(internal)?
            .0
        }
        RecordsPreset::MonteCarloRigid => {
            records::monte_carlo_rigid(
                &crate::context::embedded("acoss2-advanced")?.model,
                seeds,
                seed0,
                &progress,
            )
            .map_err(internal)?
            .0
        }
        RecordsPreset::MonteCarloRoll => {
            records::monte_carlo_roll(
                &crate::context::embedded("acoss2-baseline")?.model,
                seeds,
                seed0,
                &progress,
            )
            .map_err(internal)?
            .0
        }
        RecordsPreset::AddOneMode => {
            records::add_one_mode(&crate::context::embedded("acoss2-advanced")?.model)
                .map_err(internal)?
                .0
        }
    };
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    figure_product(e.id, e.reproduces, st)
}
