//! Singular-value and Bode figures of ACOSS-16 Sections 2, 3 and 5: Figs 2-8a/b/c, 2-9,
//! 2-10, 2-11, 3-8, 3-9, 3-12..3-15, 5-1, 5-2 — presets of `acoss sigma` and `acoss bode`.

use super::{Entry, Item, Kind, Preset, Product, Status, figure_product};
use crate::context::Ctx;
use crate::error::BadInput;
use acoss_analyses::section3::Measurement;
use acoss_analyses::studies::sigma::{
    BodeSettings, N_GRID, OMEGA_RANGE, Overlays, SigmaSettings, SigmaStatements, bode_plot, sigma_plot,
};

/// Damping the Section 2 plots give the isolator modes "to show the location of mode
/// frequencies" (Section 2, "Disturbance to LOS Transmissions").
pub const SECTION2_ISOLATOR_ZETA: f64 = 0.005;

const BASELINE: &str = "acoss2-baseline";
const ADVANCED: &str = "acoss2-advanced";

/// What differs from the report for every figure built on the published modes.
pub const PUBLISHED_MODES_NOTE: &str = "The truth here is the set of modes the report prints (Tables 6-1..6-4): the 6 rigid-body modes, the isolator modes the tables omit and the ~60 other flexible modes of the 84-mode NASTRAN model are not public. Mode peaks of the printed modes are reproduced; the curves between peaks, the low-frequency rigid-body 1/s² asymptote and the modes above 100 rad/s are missing.";

/// A σ figure of the report.
#[derive(Debug, Clone)]
pub struct SigmaPreset {
    /// Caption.
    pub caption: &'static str,
    /// Default model.
    pub model: &'static str,
    /// Isolator damping override.
    pub isolator_zeta: Option<f64>,
    /// Overlays.
    pub overlays: Overlays,
    /// Printed statements compared.
    pub statements: SigmaStatements,
}

/// A Bode figure of the report.
#[derive(Debug, Clone)]
pub struct BodePreset {
    /// Caption.
    pub caption: &'static str,
    /// Default model.
    pub model: &'static str,
    /// Channels (output, input), 0-based.
    pub channels: &'static [(usize, usize)],
}

/// The catalogue entries of this module.
pub fn entries() -> Vec<Entry> {
    let baseline_note = "baseline modes of Tables 6-1/6-2 only; isolator damping 0.005 as in Section 2's plots";
    let bode = |id, reproduces, channels, caption, model: &'static str| Entry {
        id,
        reproduces,
        kind: Kind::Figure,
        status: Status::Approximated,
        note: if model == BASELINE {
            baseline_note
        } else {
            "the 21 modes of Tables 6-3/6-4 only (rigid-body, isolator and unpublished modes missing)"
        },
        preset: Preset::Bode(BodePreset {
            caption,
            model,
            channels,
        }),
    };
    let sigma = |id, reproduces, caption, model: &'static str, isolator_zeta, overlays, statements| Entry {
        id,
        reproduces,
        kind: Kind::Figure,
        status: Status::Approximated,
        note: if model == BASELINE {
            "baseline modes of Tables 6-1/6-2 only (rigid-body and unpublished modes missing)"
        } else {
            "the 21 modes of Tables 6-3/6-4 only (rigid-body, isolator and unpublished modes missing)"
        },
        preset: Preset::Sigma(SigmaPreset {
            caption,
            model,
            isolator_zeta,
            overlays,
            statements,
        }),
    };
    use Measurement::{Acceleration, Position, Rate};
    use Overlays::{None as NoOverlay, ProcessNoise, TestSignals};
    use SigmaStatements as St;
    vec![
        bode(
            "fig-2-8a",
            "ACOSS-16 Fig. 2-8a",
            &[(0, 0)],
            "Loop Transmission for Concepts 3 and 4: T_x44 to θ_x44 (roll)",
            BASELINE,
        ),
        bode(
            "fig-2-8b",
            "ACOSS-16 Fig. 2-8b",
            &[(1, 1)],
            "Loop Transmission for Concepts 3 and 4: T_y44 to θ_y44 (pitch)",
            BASELINE,
        ),
        bode(
            "fig-2-8c",
            "ACOSS-16 Fig. 2-8c",
            &[(2, 2)],
            "Loop Transmission for Concepts 3 and 4: T_z44 to θ_z44 (yaw)",
            BASELINE,
        ),
        bode(
            "fig-2-10",
            "ACOSS-16 Fig. 2-10",
            &[(2, 0), (2, 1), (2, 2)],
            "Loop Transmissions for Concept 5: T_x44, T_y44, T_z44 to z position at node 11",
            ADVANCED,
        ),
        sigma(
            "fig-2-9",
            "ACOSS-16 Fig. 2-9",
            "Singular Values of G(jω): Concepts 3 and 4 (baseline)",
            BASELINE,
            Some(SECTION2_ISOLATOR_ZETA),
            NoOverlay,
            St::None,
        ),
        sigma(
            "fig-2-11",
            "ACOSS-16 Fig. 2-11",
            "Singular Values of G(jω): Concept 5 (advanced)",
            ADVANCED,
            None,
            NoOverlay,
            St::None,
        ),
        sigma(
            "fig-3-8",
            "ACOSS-16 Fig. 3-8",
            "Test Signal Limitations for Baseline Concept: Position Measurements",
            BASELINE,
            None,
            TestSignals(Position),
            St::Fig3_8,
        ),
        sigma(
            "fig-3-9",
            "ACOSS-16 Fig. 3-9",
            "Test Signal Limitations for Advanced Concept: Position Measurements",
            ADVANCED,
            None,
            TestSignals(Position),
            St::Fig3_9,
        ),
        sigma(
            "fig-3-12",
            "ACOSS-16 Fig. 3-12",
            "Test Signal Limitations for Baseline Concept: Rate Measurements",
            BASELINE,
            None,
            TestSignals(Rate),
            St::None,
        ),
        sigma(
            "fig-3-13",
            "ACOSS-16 Fig. 3-13",
            "Test Signal Limitations for Advanced Concept: Rate Measurements",
            ADVANCED,
            None,
            TestSignals(Rate),
            St::None,
        ),
        sigma(
            "fig-3-14",
            "ACOSS-16 Fig. 3-14",
            "Test Signal Limitations for Baseline Concept: Acceleration Measurements",
            BASELINE,
            None,
            TestSignals(Acceleration),
            St::None,
        ),
        sigma(
            "fig-3-15",
            "ACOSS-16 Fig. 3-15",
            "Test Signal Limitations for Advanced Concept: Acceleration Measurements",
            ADVANCED,
            None,
            TestSignals(Acceleration),
            St::None,
        ),
        sigma(
            "fig-5-1",
            "ACOSS-16 Fig. 5-1",
            "Process Noise Limitations for Baseline Concept: Position Measurements, Test Signal 1",
            BASELINE,
            None,
            ProcessNoise,
            St::ProcessNoise { baseline: true },
        ),
        sigma(
            "fig-5-2",
            "ACOSS-16 Fig. 5-2",
            "Process Noise Limitations for Advanced Concept: Position Measurements, Test Signal 1",
            ADVANCED,
            None,
            ProcessNoise,
            St::ProcessNoise { baseline: false },
        ),
    ]
}

/// Runs a σ preset.
pub fn run_sigma(e: &Item<'_>, p: &SigmaPreset, ctx: &Ctx) -> anyhow::Result<Product> {
    let sm = ctx.model_or(p.model)?;
    let s = SigmaSettings {
        caption: p.caption.into(),
        reproduces: e.reproduces.into(),
        overlays: p.overlays,
        isolator_zeta: p.isolator_zeta,
        grid: (OMEGA_RANGE, N_GRID),
        statements: p.statements,
        report_inputs: ctx.uses_report_inputs(),
        differs: PUBLISHED_MODES_NOTE.into(),
    };
    figure_product(e.id, e.reproduces, sigma_plot(&sm, &s))
}

/// Runs a Bode preset.
pub fn run_bode(e: &Item<'_>, p: &BodePreset, ctx: &Ctx) -> anyhow::Result<Product> {
    let sm = ctx.model_or(p.model)?;
    let s = BodeSettings {
        caption: p.caption.into(),
        reproduces: e.reproduces.into(),
        channels: p.channels.to_vec(),
        isolator_zeta: (p.model == BASELINE).then_some(SECTION2_ISOLATOR_ZETA),
        grid: (OMEGA_RANGE, N_GRID),
        differs: PUBLISHED_MODES_NOTE.into(),
    };
    let st = bode_plot(&sm, &s).map_err(|err| BadInput(format!("{}: {}: {err}", sm.source, e.id)))?;
    figure_product(e.id, e.reproduces, st)
}
