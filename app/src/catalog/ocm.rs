//! Seed 001 (the optimal-control model of the human operator): Tables 1–4, Figs. 5, 6,
//! the identifiability the paper does not examine and the identification round trip —
//! presets of `acoss_analyses::studies::ocm`.

use super::{Entry, Item, Kind, Preset, Product, Status, figure_product, table_product};
use crate::context::Ctx;
use acoss_analyses::ocm::tasks::Plant;
use acoss_analyses::studies::ocm::{self, OcmPrinted};
use anyhow::Context as _;

/// What an OCM entry computes.
#[derive(Debug, Clone, Copy)]
pub enum OcmPreset {
    /// Table 1 / 2.
    Params(Plant),
    /// Table 3 / 4.
    Covariance(Plant),
    /// Fig. 5 / 6.
    DescribingFunction(Plant),
    /// Jacobian ranks per data set.
    Identifiability,
    /// Round trip on the seeded experiment.
    RoundTrip(Plant),
    /// Monte Carlo of the round trip over seeds.
    MonteCarlo(Plant, usize),
    /// Table 3 / 4 as heat maps.
    CovarianceMaps(Plant),
}

/// Why `--model` does not apply.
pub const NO_MODEL: &str = "the OCM items are computed from the pursuit tasks of seed 001 (command filter, K/s or K/s² plant), not from a modal model; `acoss ocm identify --task T.toml` takes your own task";

/// The catalogue entries.
pub fn entries() -> Vec<Entry> {
    let e = |id, reproduces, kind, status, note, p| Entry {
        id,
        reproduces,
        kind,
        status,
        note,
        preset: Preset::Ocm(p),
    };
    vec![
        e(
            "ocm-table-1",
            "OCM seed 001 Table 1 (matching results, K/s)",
            Kind::Table,
            Status::Approximated,
            "the identified values come from unpublished data, so they are listed, not recomputed; beside them acoss's sensitivities at the printed values (M_T has rank 4 of 8: four are exactly zero, unlike the printed ones) and a fit to the printed simulation covariance, which does not reach it (M = 840: the printed matrix violates the stationarity identities)",
            OcmPreset::Params(Plant::Integrator),
        ),
        e(
            "ocm-table-2",
            "OCM seed 001 Table 2 (matching results, K/s²)",
            Kind::Table,
            Status::Approximated,
            "as Table 1; M_T has rank 5 of 8, the fit to the printed simulation covariance reaches M = 5100 (identities violated)",
            OcmPreset::Params(Plant::DoubleIntegrator),
        ),
        e(
            "ocm-table-3",
            "OCM seed 001 Table 3 (augmented covariance, K/s)",
            Kind::Table,
            Status::Approximated,
            "K = 1 inferred from the printed matrices (to 2 %); the default OCM at the printed parameters does not reproduce them (Var δ_p 1.2 vs 3.5-4.0, E{θ_c θ} 0.58 vs 0.77-0.79, largest deviation 2.7); a fit reproduces the time-match matrix (M = 0.002) but needs τ = 0.011 s and τ_n = 0.051 s (printed 0.14, 0.09)",
            OcmPreset::Covariance(Plant::Integrator),
        ),
        e(
            "ocm-table-4",
            "OCM seed 001 Table 4 (augmented covariance, K/s²)",
            Kind::Table,
            Status::Approximated,
            "K = 1 inferred (to 2 %); at the printed parameters Var δ_p 4.2-4.9 vs 35-41 (largest deviation 37; with g = 1 instead of solved: 31); the fit to the time-match matrix needs τ_n = 0.10 s (printed 0.20) and reaches M = 1.4",
            OcmPreset::Covariance(Plant::DoubleIntegrator),
        ),
        e(
            "ocm-table-3-map",
            "OCM seed 001 Table 3 as heat maps (new view)",
            Kind::Figure,
            Status::Approximated,
            "printed time match, acoss at the printed parameters, their difference and the printed simulation matrix, values in every cell",
            OcmPreset::CovarianceMaps(Plant::Integrator),
        ),
        e(
            "ocm-table-4-map",
            "OCM seed 001 Table 4 as heat maps (new view)",
            Kind::Figure,
            Status::Approximated,
            "as ocm-table-3-map",
            OcmPreset::CovarianceMaps(Plant::DoubleIntegrator),
        ),
        e(
            "ocm-fig-5",
            "OCM seed 001 Fig. 5 (describing function and remnant, K/s)",
            Kind::Figure,
            Status::Approximated,
            "model curves at the printed parameters; the measured points are not printed, acoss's come from its seeded experiment",
            OcmPreset::DescribingFunction(Plant::Integrator),
        ),
        e(
            "ocm-fig-6",
            "OCM seed 001 Fig. 6 (describing function and remnant, K/s²)",
            Kind::Figure,
            Status::Approximated,
            "as Fig. 5",
            OcmPreset::DescribingFunction(Plant::DoubleIntegrator),
        ),
        e(
            "ocm-identifiability",
            "OCM seed 001 parameter search (identifiability, not examined in the paper)",
            Kind::Table,
            Status::Reproduced,
            "computed: rank of the Gauss-Newton Jacobian for M_T, M_F and both",
            OcmPreset::Identifiability,
        ),
        e(
            "ocm-identify-k-s",
            "OCM seed 001 parameter search (identification round trip, K/s)",
            Kind::Figure,
            Status::Reproduced,
            "computed: a seeded experiment with known parameters identified by M_T + M_F",
            OcmPreset::RoundTrip(Plant::Integrator),
        ),
        e(
            "ocm-identify-k-s2",
            "OCM seed 001 parameter search (identification round trip, K/s²)",
            Kind::Figure,
            Status::Reproduced,
            "computed: as for K/s",
            OcmPreset::RoundTrip(Plant::DoubleIntegrator),
        ),
        e(
            "ocm-identify-monte-carlo",
            "OCM seed 001 parameter search (Monte Carlo of the identification, K/s)",
            Kind::Figure,
            Status::Reproduced,
            "computed: 12 seeded experiments identified; empirical spread vs the Gauss-Newton σ",
            OcmPreset::MonteCarlo(Plant::Integrator, 12),
        ),
        Entry {
            id: "ocm-table-5",
            reproduces: "OCM seed 001 Table 5 (multi-axis air-to-air tracking)",
            kind: Kind::Table,
            status: Status::NotPossible,
            note: "the paper gives the target model (dφ_T/dt = -φ_T/13 + w, 5.25 deg rms), the 8 observations, the 3 controls and T_n, but not the attacker's linearised 4 g turn dynamics (the A, B of the 16-state model, Ref. 9), the sight (lead-computing) dynamics, the display gains, nor the simulation covariance it matched; Table 5's values are also illegible in the OCR",
            preset: Preset::NotPossible,
        },
    ]
}

fn printed() -> anyhow::Result<OcmPrinted> {
    OcmPrinted::from_toml_str(acoss_assets::OCM_PRINTED.text)
        .map_err(|e| anyhow::anyhow!(e))
        .with_context(|| format!("parsing {}", acoss_assets::OCM_PRINTED.path))
}

/// Runs an OCM entry.
pub fn run(e: &Item<'_>, p: &OcmPreset, _ctx: &Ctx) -> anyhow::Result<Product> {
    let pr = printed()?;
    let internal = |x: acoss_analyses::ocm::model::OcmError| anyhow::anyhow!("{}: {x}", e.id);
    match *p {
        OcmPreset::Params(plant) => table_product(e.id, e.reproduces, ocm::table_params(&pr, plant).map_err(internal)?),
        OcmPreset::Covariance(plant) => {
            table_product(e.id, e.reproduces, ocm::table_cov(&pr, plant).map_err(internal)?)
        }
        OcmPreset::DescribingFunction(plant) => figure_product(
            e.id,
            e.reproduces,
            ocm::figure_df(&pr, plant, e.reproduces).map_err(internal)?,
        ),
        OcmPreset::Identifiability => table_product(e.id, e.reproduces, ocm::identifiability(&pr).map_err(internal)?),
        OcmPreset::RoundTrip(plant) => figure_product(
            e.id,
            e.reproduces,
            ocm::identify_roundtrip(&pr, plant).map_err(internal)?,
        ),
        OcmPreset::MonteCarlo(plant, seeds) => figure_product(
            e.id,
            e.reproduces,
            ocm::identify_monte_carlo(&pr, plant, seeds).map_err(internal)?,
        ),
        OcmPreset::CovarianceMaps(plant) => figure_product(
            e.id,
            e.reproduces,
            ocm::figure_covariance(&pr, plant, e.reproduces).map_err(internal)?,
        ),
    }
}
