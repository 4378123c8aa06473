//! Steps 4–8 of the LQG procedure of ACOSS-16 Section 6 with robustness recovery
//! (Figs 6-8..6-15, 6-17..6-19).
//!
//! # Purpose
//! * Step 4: $H = hC$ with the scalar $h$ "chosen such that the bandwidth of the loop would
//!   be 30 r/s": here $h = 1/\bar\sigma[C(j\omega_bI - A)^{-1}B]$, so that the largest
//!   singular value of the target loop $H(sI-A)^{-1}B$ is 1 at $\omega_b$ (Fig. 6-8).
//! * Step 5: $K_c = B^\mathsf{T}X$ minimising $J = \int x^\mathsf{T}H^\mathsf{T}Hx + u^\mathsf{T}u\,dt$;
//!   the LQ loop $K_c(sI - A)^{-1}B$ (Fig. 6-9).
//! * Step 6: the Kalman filter $K_f = PC^\mathsf{T}$ for process noise $q^2BB^\mathsf{T}$ and
//!   unit measurement noise.
//! * Step 7: $K(s) = K_c(sI - A + BK_c + K_fC)^{-1}K_f$.
//! * Step 8: increase $q$ until $K\hat G$ has the desired loop. As $q\to\infty$ the loop
//!   broken at the plant input, $K(s)\hat G(s)$, approaches the LQ loop when $\hat G$ is
//!   minimum phase, and the estimator poles $\lambda(A - K_fC)$ approach the transmission
//!   zeros of $\hat G$ or their mirror images (the remaining ones go to infinity).
//!
//! # Method
//! $q$ runs over $q_0 10^{k/s}$ ($s$ steps per decade) until `q_limit` or until the filter
//! Riccati equation no longer has an accurate stabilising solution (relative residual
//! above $10^{-8}$, or an error from [`crate::linalg::riccati`]): that is "how far acoss
//! gets" (the report stopped at $q = 10^9$ "for numerical reasons"). The gap between the
//! loops is $\max_\omega |20\log_{10}\bar\sigma(K\hat G) - 20\log_{10}\bar\sigma(K_c\Phi B)|$
//! over the band (and the same for every singular value, which non-minimum-phase zeros
//! keep from closing).

use super::ControlError;
use super::transfer::{ModalPlant, SsTransfer, Transfer, inverse, matmul, plus_identity};
use crate::fmt::short;
use crate::freq::log_grid;
use crate::linalg::c64;
use crate::linalg::riccati::{Condition, RiccatiDiagnostics};
use crate::linalg::svd_small::singular_values;
use crate::lti::lqg::{lqe, lqr};
use crate::lti::ss::StateSpace;
use crate::lti::zeros::{invariant_zeros, poles};
use crate::model::ModalModel;
use faer::Mat;
use serde::Serialize;

/// Options of the design.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LqgOptions {
    /// Desired loop bandwidth $\omega_b$ (rad/s), 30 in the report.
    pub bandwidth_rad_per_s: f64,
    /// The $q$ of the final design (the report's $10^9$).
    pub q_design: f64,
    /// First $q$ of the recovery sweep.
    pub q_first: f64,
    /// Last $q$ tried.
    pub q_limit: f64,
    /// Sweep steps per decade of $q$.
    pub steps_per_decade: usize,
    /// Band over which the loop gap is measured (rad/s).
    pub gap_band_rad_per_s: (f64, f64),
}

impl LqgOptions {
    /// The report's choices: $\omega_b = 30$ r/s, $q$ up to $10^9$; the sweep continues to
    /// $10^{14}$ (or the numerical limit), two steps per decade; gap over 1–30 r/s.
    pub fn report() -> Self {
        LqgOptions {
            bandwidth_rad_per_s: 30.0,
            q_design: 1e9,
            q_first: 1.0,
            q_limit: 1e14,
            steps_per_decade: 2,
            gap_band_rad_per_s: (1.0, 30.0),
        }
    }

    fn validate(&self) -> Result<(), ControlError> {
        let pos = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ControlError::InvalidOption {
                    field,
                    value: format!("{v}"),
                    reason: "must be finite and > 0".into(),
                })
            }
        };
        pos("bandwidth_rad_per_s", self.bandwidth_rad_per_s)?;
        pos("q", self.q_design)?;
        pos("q_first", self.q_first)?;
        pos("q_limit", self.q_limit)?;
        if self.q_design < self.q_first || self.q_design > self.q_limit {
            return Err(ControlError::InvalidOption {
                field: "q",
                value: format!("{:e}", self.q_design),
                reason: format!("must lie in [{:e}, {:e}]", self.q_first, self.q_limit),
            });
        }
        if self.steps_per_decade == 0
            || self.gap_band_rad_per_s.0 <= 0.0
            || self.gap_band_rad_per_s.1 <= self.gap_band_rad_per_s.0
        {
            return Err(ControlError::InvalidOption {
                field: "gap band",
                value: format!("{:?}", self.gap_band_rad_per_s),
                reason: "needs 0 < low < high and ≥ 1 step per decade".into(),
            });
        }
        Ok(())
    }
}

/// One $q$ of the recovery sweep.
#[derive(Debug, Clone, Serialize)]
pub struct RecoveryStep {
    /// $q$.
    pub q: f64,
    /// Estimator poles $\lambda(A - K_fC)$.
    #[serde(skip)]
    pub estimator_poles: Vec<c64>,
    /// Filter Riccati relative residual.
    pub rel_residual: f64,
    /// Filter Riccati condition estimate.
    pub condition_estimate: f64,
    /// $\max_\omega|\Delta\bar\sigma|$ (dB) between $K\hat G$ and the LQ loop over the band.
    pub gap_sigma_max_db: f64,
    /// The same over every singular value.
    pub gap_all_db: f64,
    /// Unstable poles of the compensator $K(s)$.
    pub compensator_unstable_poles: usize,
    /// Worst relative distance of a transmission zero (mirrored into the left half-plane)
    /// to its nearest estimator pole.
    pub zero_match_rel: f64,
    /// The filter gain $K_f$.
    #[serde(skip)]
    pub kf: Mat<f64>,
}

/// The design.
#[derive(Debug, Clone)]
pub struct LqgDesign {
    /// The ROM realisation $(A, B, C)$ (modal form (4-3)).
    pub rom: StateSpace,
    /// Options used.
    pub options: LqgOptions,
    /// $h$ of $H = hC$.
    pub h: f64,
    /// $K_c$.
    pub kc: Mat<f64>,
    /// Regulator poles $\lambda(A - BK_c)$.
    pub regulator_poles: Vec<c64>,
    /// Regulator Riccati diagnostics.
    pub regulator_diagnostics: RiccatiDiagnostics,
    /// Open-loop poles of the ROM.
    pub rom_poles: Vec<c64>,
    /// Finite transmission zeros of the ROM.
    pub rom_zeros: Vec<c64>,
    /// The recovery sweep, increasing $q$, every step numerically accepted.
    pub steps: Vec<RecoveryStep>,
    /// Why the sweep stopped.
    pub stopped: String,
    /// Index in `steps` of the final design ($q$ = `q_design`, or the last accepted below it).
    pub design_index: usize,
}

fn sigma(v: &[c64], p: usize, m: usize) -> Vec<f64> {
    singular_values(v, p, m)
}

fn db(x: f64) -> f64 {
    20.0 * x.log10()
}

/// The compensator $K(s) = K_c(sI - A + BK_c + K_fC)^{-1}K_f$ as a state space.
pub fn compensator(rom: &StateSpace, kc: &Mat<f64>, kf: &Mat<f64>) -> Result<StateSpace, ControlError> {
    let a = &rom.a - &rom.b * kc - kf * &rom.c;
    Ok(StateSpace::new(
        a,
        kf.clone(),
        kc.clone(),
        Mat::zeros(kc.nrows(), kf.ncols()),
    )?)
}

/// The LQ loop $K_c(sI - A)^{-1}B$ as a state space.
pub fn lq_loop(rom: &StateSpace, kc: &Mat<f64>) -> Result<StateSpace, ControlError> {
    Ok(StateSpace::new(
        rom.a.clone(),
        rom.b.clone(),
        kc.clone(),
        Mat::zeros(kc.nrows(), rom.b.ncols()),
    )?)
}

/// The target loop $H(sI - A)^{-1}B$, $H = hC$.
pub fn target_loop(rom: &StateSpace, h: f64) -> Result<StateSpace, ControlError> {
    Ok(StateSpace::new(
        rom.a.clone(),
        rom.b.clone(),
        &rom.c * h,
        Mat::zeros(rom.c.nrows(), rom.b.ncols()),
    )?)
}

/// $K(s)G(s)$ (the loop broken at the plant input), column-major $m\times m$.
pub fn loop_kg(k: &dyn Transfer, g: &dyn Transfer, s: c64) -> Vec<c64> {
    matmul(&k.eval(s), &g.eval(s), k.n_outputs(), k.n_inputs(), g.n_inputs())
}

/// Runs the procedure on a ROM (Steps 4–8).
pub fn design(rom_model: &ModalModel, opts: &LqgOptions) -> Result<LqgDesign, ControlError> {
    opts.validate()?;
    if rom_model
        .outputs
        .iter()
        .any(|o| o.kind != crate::model::OutputKind::Position)
    {
        return Err(ControlError::InvalidModel(
            "the LQG design of Section 6 uses position sensors (node-11 positions); the ROM has other outputs".into(),
        ));
    }
    let rom = StateSpace::from_modal(rom_model);
    let (m, p) = (rom.n_inputs(), rom.n_outputs());
    let plant = ModalPlant::new(rom_model);
    let gb = sigma(&plant.eval(c64::new(0.0, opts.bandwidth_rad_per_s)), p, m);
    let h = 1.0 / gb[0];
    if !h.is_finite() {
        return Err(ControlError::InvalidModel(format!(
            "σ_max[Ĝ(j{} rad/s)] = {}: cannot scale H",
            opts.bandwidth_rad_per_s, gb[0]
        )));
    }
    let hc = &rom.c * h;
    let reg = lqr(
        &rom.a,
        &rom.b,
        &(hc.transpose() * &hc),
        &Mat::identity(m, m),
        None,
        Condition::Estimate,
    )?;
    let regulator_poles = poles(&reg.closed_loop)?;
    let rom_poles = poles(&rom.a)?;
    let z = invariant_zeros(&rom.a, &rom.b, &rom.c, &rom.d)?;
    let rom_zeros = z.finite;
    let lq = SsTransfer::new(&lq_loop(&rom, &reg.k)?)?;
    let band = log_grid(opts.gap_band_rad_per_s.0, opts.gap_band_rad_per_s.1, 300);
    let lq_sigma: Vec<Vec<f64>> = band.iter().map(|&w| sigma(&lq.eval(c64::new(0.0, w)), m, m)).collect();
    let mut steps: Vec<RecoveryStep> = Vec::new();
    let mut stopped = format!("reached the sweep limit q = {}", short(opts.q_limit, 3));
    let n_steps = ((opts.q_limit / opts.q_first).log10() * opts.steps_per_decade as f64).round() as usize;
    for k in 0..=n_steps {
        let q = opts.q_first * 10f64.powf(k as f64 / opts.steps_per_decade as f64);
        let est = match lqe(
            &rom.a,
            &rom.b,
            &rom.c,
            &(Mat::<f64>::identity(m, m) * (q * q)),
            &Mat::identity(p, p),
            Condition::Estimate,
        ) {
            Ok(e) if e.diagnostics.rel_residual <= 1e-8 && e.diagnostics.closed_loop_stability < 0.0 => e,
            Ok(e) => {
                stopped = format!(
                    "at q = {} the filter Riccati solution is no longer accurate (relative residual {}, max Re λ(A − K_fC) = {})",
                    short(q, 3),
                    short(e.diagnostics.rel_residual, 2),
                    short(e.diagnostics.closed_loop_stability, 3)
                );
                break;
            }
            Err(e) => {
                stopped = format!(
                    "at q = {} the filter Riccati equation has no accepted solution ({e})",
                    short(q, 3)
                );
                break;
            }
        };
        let comp = compensator(&rom, &reg.k, &est.l)?;
        let kt = SsTransfer::new(&comp)?;
        let (mut gap_max, mut gap_all) = (0.0f64, 0.0f64);
        for (w, ls) in band.iter().zip(&lq_sigma) {
            let ks = sigma(&loop_kg(&kt, &plant, c64::new(0.0, *w)), m, m);
            for (i, (a, b)) in ks.iter().zip(ls).enumerate() {
                let g = (db(*a) - db(*b)).abs();
                gap_all = gap_all.max(g);
                if i == 0 {
                    gap_max = gap_max.max(g);
                }
            }
        }
        let estimator_poles = poles(&est.closed_loop)?;
        let zero_match_rel = rom_zeros
            .iter()
            .map(|z| {
                let t = c64::new(-z.re.abs(), z.im);
                estimator_poles
                    .iter()
                    .map(|l| (l - t).norm())
                    .fold(f64::INFINITY, f64::min)
                    / t.norm().max(f64::MIN_POSITIVE)
            })
            .fold(0.0, f64::max);
        steps.push(RecoveryStep {
            q,
            rel_residual: est.diagnostics.rel_residual,
            condition_estimate: est.diagnostics.condition_estimate,
            gap_sigma_max_db: gap_max,
            gap_all_db: gap_all,
            compensator_unstable_poles: kt.poles().iter().filter(|l| l.re > 0.0).count(),
            zero_match_rel,
            estimator_poles,
            kf: est.l,
        });
    }
    let design_index = steps
        .iter()
        .rposition(|s| s.q <= opts.q_design * (1.0 + 1e-9))
        .ok_or_else(|| ControlError::InvalidOption {
            field: "q",
            value: format!("{:e}", opts.q_design),
            reason: format!("no accepted filter at or below it ({stopped})"),
        })?;
    Ok(LqgDesign {
        rom,
        options: *opts,
        h,
        kc: reg.k,
        regulator_poles,
        regulator_diagnostics: reg.diagnostics,
        rom_poles,
        rom_zeros,
        steps,
        stopped,
        design_index,
    })
}

impl LqgDesign {
    /// The compensator of sweep step `k`.
    pub fn compensator_at(&self, k: usize) -> Result<StateSpace, ControlError> {
        compensator(&self.rom, &self.kc, &self.steps[k].kf)
    }

    /// The final compensator.
    pub fn compensator(&self) -> Result<StateSpace, ControlError> {
        self.compensator_at(self.design_index)
    }
}

/// Singular values of the frequency responses the report plots for an LQG design, per
/// frequency, decreasing.
#[derive(Debug, Clone, Serialize)]
pub struct LoopSigmas {
    /// Frequencies (rad/s).
    pub omega_rad_per_s: Vec<f64>,
    /// $\sigma[\hat G]$ of the ROM (Fig. 6-6).
    pub rom: Vec<Vec<f64>>,
    /// $\sigma[H(sI-A)^{-1}B]$ (Fig. 6-8).
    pub target: Vec<Vec<f64>>,
    /// $\sigma[K_c(sI-A)^{-1}B]$ (Fig. 6-9).
    pub lq: Vec<Vec<f64>>,
    /// $\sigma[K\hat G]$ of the final design (Figs 6-10, 6-11).
    pub lqg: Vec<Vec<f64>>,
    /// $\sigma[K]$ (Fig. 6-17).
    pub compensator: Vec<Vec<f64>>,
    /// $\sigma[I + KG]$ with the truth $G$ (Fig. 6-18).
    pub return_difference: Vec<Vec<f64>>,
    /// $\sigma[I + (K\hat G)^{-1}]$ (Fig. 6-19); NaN where $K\hat G$ is singular.
    pub inverse_return_difference: Vec<Vec<f64>>,
}

/// Evaluates [`LoopSigmas`] of `design` (final compensator) with the `truth` plant.
pub fn loop_sigmas(
    design: &LqgDesign,
    rom_model: &ModalModel,
    truth: &ModalModel,
    omega: &[f64],
) -> Result<LoopSigmas, ControlError> {
    let m = design.rom.n_inputs();
    let plant = ModalPlant::new(rom_model);
    let true_plant = ModalPlant::new(truth);
    if true_plant.n_inputs() != m || true_plant.n_outputs() != design.rom.n_outputs() {
        return Err(ControlError::InvalidModel(
            "the truth and the ROM have different inputs/outputs".into(),
        ));
    }
    let target = SsTransfer::new(&target_loop(&design.rom, design.h)?)?;
    let lq = SsTransfer::new(&lq_loop(&design.rom, &design.kc)?)?;
    let k = SsTransfer::new(&design.compensator()?)?;
    let mut out = LoopSigmas {
        omega_rad_per_s: omega.to_vec(),
        rom: vec![],
        target: vec![],
        lq: vec![],
        lqg: vec![],
        compensator: vec![],
        return_difference: vec![],
        inverse_return_difference: vec![],
    };
    let p = design.rom.n_outputs();
    for &w in omega {
        let s = c64::new(0.0, w);
        out.rom.push(sigma(&plant.eval(s), p, m));
        out.target.push(sigma(&target.eval(s), p, m));
        out.lq.push(sigma(&lq.eval(s), m, m));
        let kg = loop_kg(&k, &plant, s);
        out.lqg.push(sigma(&kg, m, m));
        out.compensator.push(sigma(&k.eval(s), m, p));
        out.return_difference
            .push(sigma(&plus_identity(&loop_kg(&k, &true_plant, s), m), m, m));
        out.inverse_return_difference.push(match inverse(&kg, m) {
            Some(inv) => sigma(&plus_identity(&inv, m), m, m),
            None => vec![f64::NAN; m],
        });
    }
    Ok(out)
}

/// (5-79a,b) for a compensator designed on an identified model: the parameter covariance
/// of the identification (exact Hessian (5-22), Test Signal 1, position sensors,
/// measurement noise $R_0$, test signal $U_0$, over $T_{ID}$) turned into the rms error of
/// $G$ and checked against $\underline\sigma(I + K\hat G)$ and $\underline\sigma(I + (K\hat G)^{-1})$.
#[derive(Debug, Clone, Serialize)]
pub struct IdentStability {
    /// Identification time (s).
    pub t_id_s: f64,
    /// $U_0$ and $R_0$.
    pub u0: f64,
    /// See `u0`.
    pub r0: f64,
    /// Per frequency.
    pub points: Vec<crate::ident::stability::StabilityPoint>,
    /// (5-79a) holds at every frequency.
    pub additive_ok: bool,
    /// (5-79b) holds at every frequency (where defined).
    pub multiplicative_ok: bool,
    /// $\max_\omega \bar\sigma_\text{rms}(K\Delta G)/\underline\sigma(I + K\hat G)$ and where.
    pub worst_additive: (f64, f64),
    /// $\max_\omega \bar\sigma_\text{rms}((K\hat G)^{-1}K\Delta G)/\underline\sigma(I + (K\hat G)^{-1})$ and where.
    pub worst_multiplicative: (f64, f64),
}

/// Runs (5-79a,b) for `comp` around the identified `model` (which is also the truth of the
/// identification experiment, α = α*) on `omega`.
pub fn identification_stability(
    model: &ModalModel,
    comp: &StateSpace,
    u0: f64,
    r0: f64,
    t_id_s: f64,
    omega: &[f64],
) -> Result<IdentStability, ControlError> {
    use crate::ident::exact::{ExactOptions, ExpectedLikelihood, spd_inverse};
    let ident = |e: crate::ident::IdentError| ControlError::InvalidModel(e.to_string());
    if !(t_id_s.is_finite() && t_id_s > 0.0) {
        return Err(ControlError::InvalidOption {
            field: "t_id_s",
            value: format!("{t_id_s}"),
            reason: "must be finite and > 0 (s)".into(),
        });
    }
    let lik = ExpectedLikelihood::new(model, model, &ExactOptions::position(u0, r0)).map_err(ident)?;
    let alpha = lik.initial_alpha();
    let h = lik
        .evaluate(&alpha, true)
        .hessian
        .ok_or_else(|| ControlError::InvalidModel("no Hessian".into()))?;
    let (inv, _) = spd_inverse(&h).map_err(ident)?;
    let cov = Mat::<f64>::from_fn(inv.nrows(), inv.ncols(), |i, j| inv[(i, j)] / t_id_s);
    let kt = SsTransfer::new(comp)?;
    let (m, p) = (kt.n_outputs(), kt.n_inputs());
    let k = |w: f64| {
        let v = kt.eval(c64::new(0.0, w));
        Mat::<c64>::from_fn(m, p, |i, j| v[j * m + i])
    };
    let points = crate::ident::stability::stability_tests(model, lik.params(), &cov, &k, omega).map_err(ident)?;
    let worst = |f: &dyn Fn(&crate::ident::stability::StabilityPoint) -> f64| {
        points
            .iter()
            .map(|pt| (f(pt), pt.omega_rad_per_s))
            .filter(|x| x.0.is_finite())
            .fold((0.0, f64::NAN), |a, b| if b.0 > a.0 { b } else { a })
    };
    Ok(IdentStability {
        t_id_s,
        u0,
        r0,
        additive_ok: points.iter().all(|pt| pt.additive_ok),
        multiplicative_ok: points.iter().all(|pt| pt.multiplicative_ok || pt.rms_mult.is_nan()),
        worst_additive: worst(&|pt| pt.rms_k_dg / pt.min_i_kg),
        worst_multiplicative: worst(&|pt| pt.rms_mult / pt.min_i_kg_inv),
        points,
    })
}
