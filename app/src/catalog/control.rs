//! Loop analysis of ACOSS-16 Section 6 — presets of `acoss lqg`, `acoss pzmap` and
//! `acoss nyquist`: the baseline loops (Fig. 6-1a..c), the LQG design views (Figs 6-5..6-11,
//! 6-17..6-19), pole–zero maps (6-12..6-15), the Nyquist test (6-16), the recovery table
//! and the (5-79) stability test.

use super::{Entry, Item, Kind, Preset, Product, Status, figure_product, table_product};
use crate::context::{BaselineLoopArg, Ctx, LoadedModel, Opt};
use crate::error::BadInput;
use acoss_analyses::control::ControlError;
use acoss_analyses::model::OutputKind;
use acoss_analyses::section3::{Intensities, TestSignal};
use acoss_analyses::studies::control::{
    self as st, Advanced, LqgSettings, LqgView, PzView, RATE_GAIN, advanced_design, baseline_axis_model,
};

const BASELINE: &str = "acoss2-baseline";
const ADVANCED: &str = "acoss2-advanced";

/// A Section 6 item.
#[derive(Debug, Clone, Copy)]
pub enum ControlPreset {
    /// Fig. 6-1: axis index, mode group, axis name.
    BaselineLoop(usize, &'static str, &'static str),
    /// A σ view of the LQG design.
    Sigma(LqgView),
    /// A pole–zero map of the design.
    PoleZero(PzView),
    /// The Nyquist test of the advanced design.
    NyquistAdvanced,
    /// The Nyquist test of the baseline design.
    NyquistBaseline,
    /// The recovery table.
    Recovery,
    /// (5-79a,b).
    IdentStability,
}

/// The catalogue entries.
pub fn entries() -> Vec<Entry> {
    use ControlPreset as C;
    let e = |id, reproduces, kind, note, p| Entry {
        id,
        reproduces,
        kind,
        status: Status::Approximated,
        note,
        preset: Preset::Control(p),
    };
    let f = Kind::Figure;
    vec![
        e(
            "fig-6-1a",
            "ACOSS-16 Fig. 6-1a",
            f,
            "published roll-axis modes; rate feedback k = 1e5 and the lead-lag 1e7(s+1)/(s+100); isolator ζ = 0.005 as the report assumed",
            C::BaselineLoop(0, "roll", "Roll Axis (X)"),
        ),
        e(
            "fig-6-1b",
            "ACOSS-16 Fig. 6-1b",
            f,
            "as fig-6-1a, pitch axis",
            C::BaselineLoop(1, "pitch", "Pitch Axis (Y)"),
        ),
        e(
            "fig-6-1c",
            "ACOSS-16 Fig. 6-1c",
            f,
            "as fig-6-1a, yaw axis",
            C::BaselineLoop(2, "yaw", "Yaw Axis (Z)"),
        ),
        e(
            "fig-6-5",
            "ACOSS-16 Fig. 6-5",
            f,
            "truth = the 21 published advanced modes (no rigid-body modes, so no 1/s² asymptote)",
            C::Sigma(LqgView::Truth),
        ),
        e(
            "fig-6-6",
            "ACOSS-16 Fig. 6-6",
            f,
            "ROM of the published modes: 16 modes below 100 rad/s with peak gain ≥ 2e-4 of the largest (report: 24 modes)",
            C::Sigma(LqgView::Rom),
        ),
        e(
            "fig-6-7",
            "ACOSS-16 Fig. 6-7",
            f,
            "σ(Ĝ⁻¹G − I) of that ROM against the 21-mode truth",
            C::Sigma(LqgView::Perturbation),
        ),
        e(
            "fig-6-8",
            "ACOSS-16 Fig. 6-8",
            f,
            "H = hC with σ_max = 1 at 30 rad/s",
            C::Sigma(LqgView::Target),
        ),
        e(
            "fig-6-9",
            "ACOSS-16 Fig. 6-9",
            f,
            "LQ loop of the ROM design",
            C::Sigma(LqgView::Lq),
        ),
        e(
            "fig-6-10",
            "ACOSS-16 Fig. 6-10",
            f,
            "LQG loop after recovery to q = 1e9 against the LQ loop",
            C::Sigma(LqgView::Lqg),
        ),
        e(
            "fig-6-11",
            "ACOSS-16 Fig. 6-11",
            f,
            "final LQG loop, finer grid, 0.01..1e4 rad/s",
            C::Sigma(LqgView::LqgWide),
        ),
        e(
            "fig-6-12",
            "ACOSS-16 Fig. 6-12",
            f,
            "open-loop poles of the 21 published modes (no isolator or rigid-body poles)",
            C::PoleZero(PzView::OpenLoopPoles),
        ),
        e(
            "fig-6-13",
            "ACOSS-16 Fig. 6-13",
            f,
            "transmission zeros of the 21-mode truth and of the ROM",
            C::PoleZero(PzView::Zeros),
        ),
        e(
            "fig-6-14",
            "ACOSS-16 Fig. 6-14",
            f,
            "regulator poles λ(A − BK_c) of the ROM design",
            C::PoleZero(PzView::RegulatorPoles),
        ),
        e(
            "fig-6-15",
            "ACOSS-16 Fig. 6-15",
            f,
            "estimator poles at q = 1e9, animated over the recovery sweep, with the ROM zeros and their mirror images",
            C::PoleZero(PzView::EstimatorPoles),
        ),
        e(
            "fig-6-17",
            "ACOSS-16 Fig. 6-17",
            f,
            "σ(K) of the ROM compensator",
            C::Sigma(LqgView::Compensator),
        ),
        e(
            "fig-6-18",
            "ACOSS-16 Fig. 6-18",
            f,
            "σ(I + KG) with the 21-mode truth",
            C::Sigma(LqgView::ReturnDifference),
        ),
        e(
            "fig-6-19",
            "ACOSS-16 Fig. 6-19",
            f,
            "σ(I + (KĜ)⁻¹) with σ_max(L) of Fig. 6-7 and the unstructured margin below 30 rad/s",
            C::Sigma(LqgView::InverseReturnDifference),
        ),
        e(
            "nyquist-advanced",
            "ACOSS-16 Fig. 6-16 (det[I + KG] contour, certified count)",
            f,
            "advanced LQG compensator on the 21-mode truth; Nyquist count checked against closed-loop eigenvalues",
            C::NyquistAdvanced,
        ),
        e(
            "nyquist-baseline",
            "ACOSS-16 Section 6 baseline design, Nyquist test (new)",
            f,
            "3-axis rate feedback k = 1e5 on the 14 baseline modes; checked against eigenvalues",
            C::NyquistBaseline,
        ),
        e(
            "lqg-recovery",
            "ACOSS-16 Section 6 Steps 6-8, the recovery iteration on q (new table)",
            Kind::Table,
            "gap to the LQ loop, estimator poles vs zeros, Riccati accuracy and stability on the truth per q",
            C::Recovery,
        ),
        e(
            "lqg-ident-stability",
            "ACOSS-16 (5-79a,b) for the Section 6 LQG compensator (new)",
            f,
            "exact Hessian errors of the ROM at T_ID = 300 s (TS1, position, Table 3-2)",
            C::IdentStability,
        ),
    ]
}

/// The options a preset uses.
pub fn accepts(p: &ControlPreset) -> Vec<Opt> {
    let mut v = vec![Opt::Model];
    match p {
        ControlPreset::BaselineLoop(..) => v.push(Opt::RateGain),
        ControlPreset::Sigma(_) | ControlPreset::PoleZero(_) | ControlPreset::Recovery => v.extend(Opt::LQG),
        ControlPreset::NyquistAdvanced => {
            v.extend(Opt::LQG);
            v.push(Opt::GainScale);
        }
        ControlPreset::NyquistBaseline => v.extend([Opt::RateGain, Opt::BaselineLoop, Opt::GainScale]),
        ControlPreset::IdentStability => {
            v.extend(Opt::LQG);
            v.extend([Opt::U0, Opt::R0, Opt::TId]);
        }
    }
    v
}

/// Maps an analysis error to the exit code it deserves, naming the model file.
pub fn ctrl(lm: Option<&LoadedModel>, e: ControlError) -> anyhow::Error {
    match e {
        ControlError::InvalidModel(m) => match lm {
            Some(l) => anyhow::Error::new(BadInput(format!("{}: {m}", l.source))),
            None => anyhow::Error::new(BadInput(m)),
        },
        ControlError::InvalidOption { field, value, reason } => {
            anyhow::Error::new(BadInput(crate::error::option_message(field, &value, &reason)))
        }
        ControlError::NotCertified(m) => anyhow::Error::new(BadInput(match lm {
            Some(l) => format!("{}: the Nyquist count cannot be certified: {m}", l.source),
            None => format!("the Nyquist count cannot be certified: {m}"),
        })),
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

/// The LQG settings from the options.
pub fn lqg_settings(ctx: &Ctx) -> anyhow::Result<LqgSettings> {
    let o = &ctx.options;
    let d = LqgSettings::default();
    Ok(LqgSettings {
        bandwidth_rad_per_s: positive("--bandwidth", o.bandwidth, d.bandwidth_rad_per_s)?,
        q: positive("--q", o.q, d.q)?,
        rom_cutoff_rad_per_s: positive("--rom-cutoff", o.rom_cutoff, d.rom_cutoff_rad_per_s)?,
        rom_tol: o.rom_tol.unwrap_or(d.rom_tol),
    })
}

/// The advanced design for the context's truth.
pub fn advanced(ctx: &Ctx) -> anyhow::Result<Advanced> {
    let truth = ctx.model_or(ADVANCED)?;
    let s = lqg_settings(ctx)?;
    advanced_design(&truth, &s).map_err(|e| ctrl(Some(&truth), e))
}

/// Runs a preset.
pub fn run(e: &Item<'_>, p: &ControlPreset, ctx: &Ctx) -> anyhow::Result<Product> {
    let r = e.reproduces;
    match *p {
        ControlPreset::BaselineLoop(k, group, axis) => {
            let lm = ctx.model_or(BASELINE)?;
            let model = baseline_axis_model(&lm, ctx.uses_report_inputs(), group, k)
                .map_err(|err| ctrl(Some(&lm), err))
                .map_err(|err| anyhow::Error::new(BadInput(format!("{}: {}", e.id, err))))?;
            let gain = positive("--rate-gain", ctx.options.rate_gain, RATE_GAIN)?;
            let caption = format!("Control Design for Baseline Concept: {axis}");
            let study = st::baseline_loop(r, &caption, &lm.source, &model, gain).map_err(|err| ctrl(Some(&lm), err))?;
            figure_product(e.id, r, study)
        }
        ControlPreset::Sigma(view) => {
            let a = advanced(ctx)?;
            figure_product(
                e.id,
                r,
                st::lqg_sigma(r, &a, view).map_err(|err| ctrl(Some(&a.truth), err))?,
            )
        }
        ControlPreset::PoleZero(view) => {
            let a = advanced(ctx)?;
            figure_product(
                e.id,
                r,
                st::pz_map(r, &a, view).map_err(|err| ctrl(Some(&a.truth), err))?,
            )
        }
        ControlPreset::NyquistAdvanced | ControlPreset::NyquistBaseline => {
            let scale = match ctx.options.gain_scale {
                Some(x) if !x.is_finite() || x == 0.0 => {
                    return Err(BadInput(format!("option --gain-scale = {x}: must be finite and nonzero")).into());
                }
                Some(x) => x,
                None => 1.0,
            };
            let (lut, lm) = if matches!(p, ControlPreset::NyquistAdvanced) {
                let a = advanced(ctx)?;
                (
                    st::advanced_loop(&a, scale).map_err(|err| ctrl(Some(&a.truth), err))?,
                    a.truth.clone(),
                )
            } else {
                let lm = ctx.model_or(BASELINE)?;
                let gain = positive("--rate-gain", ctx.options.rate_gain, RATE_GAIN)?;
                let ll = ctx.options.baseline_loop == Some(BaselineLoopArg::LeadLag);
                (
                    st::baseline_nyquist_loop(&lm, gain, ll, scale).map_err(|err| ctrl(Some(&lm), err))?,
                    lm,
                )
            };
            let study = st::nyquist_study(r, &lut).map_err(|err| match err {
                ControlError::NotCertified(m) => anyhow::Error::new(BadInput(format!(
                    "{}: {}: the Nyquist count cannot be certified: {m}",
                    lm.source, e.id
                ))),
                other => ctrl(Some(&lm), other),
            })?;
            figure_product(e.id, r, study)
        }
        ControlPreset::Recovery => {
            let a = advanced(ctx)?;
            table_product(
                e.id,
                r,
                st::recovery_table(&a).map_err(|err| ctrl(Some(&a.truth), err))?,
            )
        }
        ControlPreset::IdentStability => {
            let a = advanced(ctx)?;
            let int = Intensities::table_3_2();
            let u0 = positive("--u0", ctx.options.u0, int.u(TestSignal::Ts1))?;
            let r0 = positive("--r0", ctx.options.r0, int.r(OutputKind::Position))?;
            let t_id = positive("--t-id", ctx.options.t_id, 300.0)?;
            figure_product(
                e.id,
                r,
                st::ident_stability(r, &a, u0, r0, t_id).map_err(|err| ctrl(Some(&a.truth), err))?,
            )
        }
    }
}
