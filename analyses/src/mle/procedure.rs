//! The identification procedures and their Monte-Carlo check.
//!
//! # Procedures
//! * **All modes at once**: the two-step procedure ([`crate::ident::minimize::two_step`]):
//!   Step 1 the modified gradient (5-28) on each $\omega_i^2$ alone (the frequency valleys
//!   are $\approx 2\zeta\omega^2$ wide, Fig. 5-3), Step 2 Newton–Raphson (5-29) on every
//!   parameter with the Gauss–Newton Hessian, backtracking and Levenberg safeguards.
//! * **One mode at a time** (5-40): each mode's parameters in turn (frequency order)
//!   with the others held at their latest values, sweeps repeated until no parameter
//!   moves by more than 0.1 of its standard deviation (at most [`MAX_SWEEPS`]).
//! * **Add one mode at a time** (Section 6, Fig. 6-3): a one-mode model, then one more
//!   mode at a time from low to high frequency, estimating only the new mode's
//!   parameters; modes closer than `add_together` (default [`ADD_TOGETHER_FACTOR`])
//!   times (5-40)'s bound are added together ([`add_groups`]); $I$ is kept per model
//!   order.
//!
//! # Stopping rules
//! Newton–Raphson stops when every step is below `step_tol` (default $10^{-3}$) of the
//! parameter's standard deviation ($|\Delta\alpha_p|\sqrt{NH_{pp}/m}$, $m \ge 1$ the stage's
//! starting residual variance over $R_d$), when no step along
//! the Newton direction decreases $I$ (the minimum to rounding), or when the steps
//! stagnate at the rounding floor; otherwise after `max_nr` iterations it is an error.
//!
//! # Measurement-noise weighting
//! Without the filter $R_d$ is the given $R/T$ or, when not given, estimated with the
//! parameters: $\hat R_{d,jj} = \frac1N\sum_k e_{kj}^2$ at the start, the minimisation, the
//! estimate again at the minimum — repeated until it changes by less than 5 %
//! (at most 4 rounds; floored at $10^{-24}$ of the output's mean square so that a
//! noise-free record stays finite). The filter needs $R$ and $W$.
//!
//! # Covariance
//! $\operatorname{cov}\hat\alpha = [N\nabla^2I(\hat\alpha)]^{-1}$ with the Gauss–Newton Hessian
//! over every free parameter of every identified mode, whatever the procedure.

use super::MleError;
use super::criterion::{DataCriterion, Filter};
use super::experiment::{Design, Experiment, simulate};
use super::layout::Layout;
use crate::ident::exact::{FreeKind, ParamId, spd_inverse};
use crate::ident::minimize::{Iterate, MinimizeOptions, two_step};
use crate::model::ModalModel;
use faer::Mat;
use rayon::prelude::*;
use serde::Serialize;

/// Most sweeps of the one-mode-at-a-time procedure.
pub const MAX_SWEEPS: usize = 8;
/// Lags of the residual whiteness check.
pub const WHITENESS_LAGS: usize = 50;

/// The procedure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// All modes at once.
    All,
    /// One mode at a time (5-40).
    OneMode,
    /// Add one mode at a time (Fig. 6-3).
    AddOneMode,
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "all" => Ok(Method::All),
            "one-mode" => Ok(Method::OneMode),
            "add-one-mode" => Ok(Method::AddOneMode),
            o => Err(format!("unknown method `{o}` (expected all, one-mode or add-one-mode)")),
        }
    }
}

/// Options of [`identify`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IdentifyOptions {
    /// Filter.
    #[serde(skip)]
    pub filter: Filter,
    /// Procedure.
    pub method: Method,
    /// Parameter kinds identified (all when `None`).
    pub free: Option<Vec<FreeKind>>,
    /// Modes identified (all when `None`); the others are held at their values.
    pub modes: Option<Vec<u32>>,
    /// Measurement-noise intensity $R$ (estimated when `None`; required with the filter).
    pub r0: Option<f64>,
    /// The minimiser.
    pub minimize: MinimizeOptions,
    /// Before Step 1, search each identified frequency over [ω/f, fω] (`None`: no search;
    /// see [`DataCriterion::scan_frequency`]).
    pub scan: Option<f64>,
    /// Add one mode at a time: modes closer than this multiple of (5-40)'s bound are added
    /// together (0: strictly one at a time; see [`add_groups`]).
    pub add_together: f64,
}

impl IdentifyOptions {
    /// All modes, all parameters, no filter, $R$ estimated.
    pub fn output_error() -> Self {
        IdentifyOptions {
            filter: Filter::None,
            method: Method::All,
            free: None,
            modes: None,
            r0: None,
            minimize: MinimizeOptions {
                gradient_iters: 60,
                max_nr: 100,
                step_tol: 1e-3,
                accept_at_limit: false,
                gradient_exit: Some(GRADIENT_EXIT),
            },
            scan: None,
            add_together: ADD_TOGETHER_FACTOR,
        }
    }
}

/// Step 1 of the identification's two-step procedure ends for a frequency once its
/// Newton step is below this fraction of the frequency's valley width
/// ([`MinimizeOptions::gradient_exit`]): well inside the valley, where Step 2 converges in
/// a few steps. Run to its own convergence (1e-14 relative), Step 1 took about 25
/// value-and-gradient passes per frequency on a one-mode record, twice what Step 2 then
/// needs.
pub const GRADIENT_EXIT: f64 = 1e-3;

/// A stage of a procedure (a sweep or a model order). A stage of one mode at a time or
/// add one mode at a time that reaches `max_nr` keeps its last iterate (`nr_iterations`
/// then equals `max_nr`): the later stages and the final covariance still describe the
/// whole model; all modes at once reaching it is an error.
#[derive(Debug, Clone, Serialize)]
pub struct Stage {
    /// What was estimated.
    pub label: String,
    /// Modes in the model at this stage.
    pub model_modes: usize,
    /// $I$ after the stage.
    pub value: f64,
    /// Newton–Raphson iterations of the stage.
    pub nr_iterations: usize,
}

/// Normalised residual autocorrelation of one output.
#[derive(Debug, Clone, Serialize)]
pub struct Whiteness {
    /// Output index.
    pub output: usize,
    /// $\rho(\tau)$, $\tau = 1..$[`WHITENESS_LAGS`].
    pub rho: Vec<f64>,
    /// The 95 % band of a white sequence, $1.96/\sqrt N$.
    pub band: f64,
    /// Fraction of lags outside the band (≈ 0.05 for white residuals).
    pub outside: f64,
}

/// The result of [`identify`].
#[derive(Debug, Clone, Serialize)]
pub struct Identification {
    /// The identified parameters.
    pub ids: Vec<ParamId>,
    /// Their starting values.
    pub start: Vec<f64>,
    /// Their estimates.
    pub estimate: Vec<f64>,
    /// Their standard deviations $\sqrt{[N\nabla^2I]^{-1}_{pp}}$.
    pub sigma: Vec<f64>,
    /// The covariance.
    #[serde(skip)]
    pub covariance: Mat<f64>,
    /// Condition number of the Jacobi-scaled Hessian.
    pub condition: f64,
    /// $I$ at the start and at the estimate.
    pub value_start: f64,
    /// See `value_start`.
    pub value: f64,
    /// The iterates, in order (all stages).
    pub history: Vec<Iterate>,
    /// Stages.
    pub stages: Vec<Stage>,
    /// $R_d$ used (per output).
    pub r_d: Vec<f64>,
    /// Whether $R_d$ was estimated.
    pub r_estimated: bool,
    /// Residual variance per output at the estimate.
    pub residual_var: Vec<f64>,
    /// Residual whiteness per output.
    pub whiteness: Vec<Whiteness>,
    /// The identified model.
    #[serde(skip)]
    pub model: ModalModel,
    /// Samples used.
    pub n_samples: usize,
}

fn r_from(exp: &Experiment, r0: f64) -> Vec<f64> {
    vec![r0 / exp.sample_time_s; exp.n_out]
}

fn floor_r(exp: &Experiment, var: &[f64]) -> Vec<f64> {
    let no = exp.n_out;
    let n = exp.n_samples() as f64;
    (0..no)
        .map(|j| {
            let ms = exp.y.iter().skip(j).step_by(no).map(|x| x * x).sum::<f64>() / n;
            var[j].max(1e-24 * ms).max(f64::MIN_POSITIVE.sqrt())
        })
        .collect()
}

/// Minimises over the layout's free parameters; returns the estimate and the stage.
fn minimize(
    layout: Layout,
    exp: &Experiment,
    r_d: &[f64],
    opts: &IdentifyOptions,
    history: &mut Vec<Iterate>,
    full: &Layout,
    accept_at_limit: bool,
) -> Result<(Vec<f64>, f64, usize), MleError> {
    let mut crit = DataCriterion::new(layout, exp, r_d.to_vec(), opts.filter)?;
    let opts = &IdentifyOptions {
        minimize: MinimizeOptions {
            accept_at_limit: accept_at_limit || opts.minimize.accept_at_limit,
            ..opts.minimize
        },
        ..opts.clone()
    };
    let mut a0 = crit.layout.start();
    if let Some(f) = opts.scan {
        // Frequencies in increasing order, each with the others at their latest values.
        let mut ps: Vec<usize> = (0..a0.len())
            .filter(|&p| matches!(crit.layout.slots[p], super::layout::Slot::A0(_)))
            .collect();
        ps.sort_by(|a, b| a0[*a].total_cmp(&a0[*b]));
        for p in ps {
            a0[p] = crit.scan_frequency(&a0, p, f);
        }
    }
    let factor = |c: &DataCriterion, a: &[f64]| -> Result<f64, MleError> {
        let var = c.evaluate_full(a)?.residual_var;
        Ok(var.iter().zip(r_d).map(|(v, r)| v / r).fold(1.0, f64::max))
    };
    crit.misfit_factor = factor(&crit, &a0)?;
    let mut m = two_step(&crit, &a0, &opts.minimize)?;
    // Polish: once the residual has fallen, the steps are measured against the smaller
    // residual (Newton–Raphson only; at most 3 passes).
    for _ in 0..3 {
        let f = factor(&crit, &m.alpha)?;
        if f > 0.5 * crit.misfit_factor {
            break;
        }
        crit.misfit_factor = f;
        let polish = MinimizeOptions {
            gradient_iters: 0,
            ..opts.minimize
        };
        let mut m2 = two_step(&crit, &m.alpha, &polish)?;
        let mut h = std::mem::take(&mut m.history);
        h.extend(m2.history.drain(1..));
        m2.history = h;
        m2.nr_iterations += m.nr_iterations;
        m = m2;
    }
    // Iterates are kept in the full layout's coordinates.
    for it in m.history {
        let model = crit.layout.model(&it.alpha);
        history.push(Iterate {
            stage: it.stage,
            value: it.value,
            alpha: full_alpha(full, &model),
        });
    }
    Ok((m.alpha, m.value, m.nr_iterations))
}

/// The full layout's α for a model with the same modes.
fn full_alpha(full: &Layout, model: &ModalModel) -> Vec<f64> {
    let l = Layout::new(model, None, None).expect("a valid model");
    let v = l.values(&l.start());
    let mut tmp = full.clone();
    for b in tmp.base.iter_mut() {
        if let Some(x) = v.iter().find(|x| x.id == b.id) {
            *b = x.clone();
        }
    }
    tmp.start()
}

/// Identifies `start`'s parameters from the record.
pub fn identify(exp: &Experiment, start: &ModalModel, opts: &IdentifyOptions) -> Result<Identification, MleError> {
    let full = Layout::new(start, opts.free.as_deref(), opts.modes.as_deref())?;
    let mut r_d = match (opts.r0, opts.filter) {
        (Some(r0), _) => r_from(exp, r0),
        (None, Filter::Kalman { .. }) => {
            return Err(MleError::option(
                "r0",
                f64::NAN,
                "the Kalman filter needs the measurement-noise intensity R (and W): give --r0 and --w0",
            ));
        }
        (None, Filter::None) => {
            let c = DataCriterion::new(full.clone(), exp, vec![1.0; exp.n_out], Filter::None)?;
            floor_r(exp, &c.evaluate_full(&full.start())?.residual_var)
        }
    };
    let rounds = if opts.r0.is_none() { 4 } else { 1 };
    let mut current = start.clone();
    let mut history = Vec::new();
    let mut stages = Vec::new();
    for round in 0..rounds {
        current = run_method(exp, &current, &full, &r_d, opts, &mut history, &mut stages)?;
        if opts.r0.is_some() {
            break;
        }
        let lay = Layout::new(&current, opts.free.as_deref(), opts.modes.as_deref())?;
        let c = DataCriterion::new(lay.clone(), exp, r_d.clone(), opts.filter)?;
        let new = floor_r(exp, &c.evaluate_full(&lay.start())?.residual_var);
        let change = new
            .iter()
            .zip(&r_d)
            .map(|(a, b)| (a / b - 1.0).abs())
            .fold(0.0, f64::max);
        r_d = new;
        if change < 0.05 || round + 1 == rounds {
            break;
        }
    }
    let lay = Layout::new(&current, opts.free.as_deref(), opts.modes.as_deref())?;
    let crit = DataCriterion::new(lay.clone(), exp, r_d.clone(), opts.filter)?;
    let alpha = lay.start();
    let ev = crit.evaluate_full(&alpha)?;
    let n = exp.n_samples();
    let h = ev.ev.hessian.clone().expect("requested") * (n as f64);
    let (cov, condition) = spd_inverse(&h)?;
    let sigma = (0..alpha.len()).map(|p| cov[(p, p)].sqrt()).collect();
    let e = crit.residuals(&alpha)?;
    let whiteness = whiteness(&e, exp.n_out);
    Ok(Identification {
        ids: full.ids.clone(),
        start: full.start(),
        estimate: alpha,
        sigma,
        covariance: cov,
        condition,
        value_start: DataCriterion::new(full.clone(), exp, r_d.clone(), opts.filter)?.value_at(&full.start()),
        value: ev.ev.value,
        history,
        stages,
        r_d,
        r_estimated: opts.r0.is_none(),
        residual_var: ev.residual_var,
        whiteness,
        model: lay.model(&lay.start()),
        n_samples: n,
    })
}

fn frequency_order(model: &ModalModel, only: Option<&[u32]>) -> Vec<u32> {
    let mut ids: Vec<(f64, u32)> = model
        .modes
        .iter()
        .filter(|m| only.is_none_or(|o| o.contains(&m.id)))
        .map(|m| (m.omega_rad_per_s, m.id))
        .collect();
    ids.sort_by(|a, b| a.0.total_cmp(&b.0));
    ids.into_iter().map(|x| x.1).collect()
}

fn run_method(
    exp: &Experiment,
    current: &ModalModel,
    full: &Layout,
    r_d: &[f64],
    opts: &IdentifyOptions,
    history: &mut Vec<Iterate>,
    stages: &mut Vec<Stage>,
) -> Result<ModalModel, MleError> {
    let free = opts.free.as_deref();
    match opts.method {
        Method::All => {
            let lay = Layout::new(current, free, opts.modes.as_deref())?;
            let (a, v, it) = minimize(lay.clone(), exp, r_d, opts, history, full, false)?;
            stages.push(Stage {
                label: "all modes".into(),
                model_modes: current.n_modes(),
                value: v,
                nr_iterations: it,
            });
            Ok(lay.model(&a))
        }
        Method::OneMode => {
            let order = frequency_order(current, opts.modes.as_deref());
            let mut model = current.clone();
            for sweep in 0..MAX_SWEEPS {
                let mut moved = 0.0f64;
                for &id in &order {
                    let lay = Layout::new(&model, free, Some(&[id]))?;
                    let before = lay.start();
                    let (a, v, it) = minimize(lay.clone(), exp, r_d, opts, history, full, true)?;
                    // The change in units of the one-mode standard deviations.
                    let crit = DataCriterion::new(lay.clone(), exp, r_d.to_vec(), opts.filter)?;
                    let h = crit.evaluate_full(&a)?.ev.hessian.expect("requested");
                    let n = exp.n_samples() as f64;
                    for p in 0..a.len() {
                        moved = moved.max((a[p] - before[p]).abs() * (n * h[(p, p)]).sqrt());
                    }
                    model = lay.model(&a);
                    stages.push(Stage {
                        label: format!("sweep {}, mode {id}", sweep + 1),
                        model_modes: model.n_modes(),
                        value: v,
                        nr_iterations: it,
                    });
                }
                if moved < 0.1 {
                    break;
                }
            }
            Ok(model)
        }
        Method::AddOneMode => {
            let order = frequency_order(current, opts.modes.as_deref());
            let fixed: Vec<u32> = current
                .modes
                .iter()
                .map(|m| m.id)
                .filter(|id| !order.contains(id))
                .collect();
            let mut model = current.clone();
            let mut added = 0;
            for group in add_groups(current, &order, opts.add_together) {
                added += group.len();
                let mut ids: Vec<u32> = fixed.clone();
                ids.extend_from_slice(&order[..added]);
                let sub = model.with_modes(&ids);
                let lay = Layout::new(&sub, free, Some(&group))?;
                let (a, v, it) = minimize(lay.clone(), exp, r_d, opts, history, full, true)?;
                let est = lay.model(&a);
                for &id in &group {
                    let m = est.mode(id).expect("the new mode").clone();
                    if let Some(slot) = model.modes.iter_mut().find(|x| x.id == id) {
                        *slot = m;
                    }
                }
                let names = group.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(", ");
                stages.push(Stage {
                    label: if group.len() == 1 {
                        format!("order {added}: mode {names} added")
                    } else {
                        format!("order {added}: modes {names} added together")
                    },
                    model_modes: ids.len(),
                    value: v,
                    nr_iterations: it,
                });
            }
            Ok(model)
        }
    }
}

/// The default of [`IdentifyOptions::add_together`]: modes are added together when
/// $|\Delta\omega|/\omega < 10\cdot2\zeta$ (for the advanced concept's 0.5 % damping: closer
/// than 10 %).
pub const ADD_TOGETHER_FACTOR: f64 = 10.0;

/// The groups of add one mode at a time, in frequency order: a mode joins the previous
/// group when (5-40), $2\zeta \ll |\Delta\omega|/\omega$, holds by less than `factor`
/// (the report, Section 6: "in some cases it is expected that maybe two or three modes
/// would have to be added at one time"); rigid-body modes form one group (they share the
/// root $s = 0$). `factor` = 0 adds strictly one mode at a time (rigid-body modes still
/// together).
pub fn add_groups(model: &ModalModel, order: &[u32], factor: f64) -> Vec<Vec<u32>> {
    let mut groups: Vec<Vec<u32>> = Vec::new();
    let mut prev: Option<&crate::model::Mode> = None;
    for &id in order {
        let Some(m) = model.mode(id) else { continue };
        let join = prev.is_some_and(|p| {
            if p.omega_rad_per_s == 0.0 {
                m.omega_rad_per_s == 0.0
            } else {
                (m.omega_rad_per_s - p.omega_rad_per_s).abs() / p.omega_rad_per_s < factor * 2.0 * m.zeta.max(p.zeta)
            }
        });
        match groups.last_mut() {
            Some(g) if join => g.push(id),
            _ => groups.push(vec![id]),
        }
        prev = Some(m);
    }
    groups
}

/// Normalised autocorrelation of the residuals per output.
pub fn whiteness(e: &[f64], no: usize) -> Vec<Whiteness> {
    let n = e.len() / no.max(1);
    (0..no)
        .map(|j| {
            let x: Vec<f64> = e.iter().skip(j).step_by(no).copied().collect();
            let mean = x.iter().sum::<f64>() / n as f64;
            let c0: f64 = x.iter().map(|v| (v - mean).powi(2)).sum();
            let rho: Vec<f64> = (1..=WHITENESS_LAGS.min(n.saturating_sub(1)))
                .map(|tau| {
                    let c: f64 = (0..n - tau).map(|k| (x[k] - mean) * (x[k + tau] - mean)).sum();
                    if c0 > 0.0 { c / c0 } else { 0.0 }
                })
                .collect();
            let band = 1.96 / (n as f64).sqrt();
            let outside = rho.iter().filter(|r| r.abs() > band).count() as f64 / rho.len().max(1) as f64;
            Whiteness {
                output: j,
                rho,
                band,
                outside,
            }
        })
        .collect()
}

/// One Monte-Carlo run.
#[derive(Debug, Clone, Serialize)]
pub struct Run {
    /// Seed of the experiment.
    pub seed: u64,
    /// Estimates (in the order of the parameters), or the failure.
    pub estimate: Result<Vec<f64>, String>,
    /// The run's own standard deviations.
    pub sigma: Vec<f64>,
}

/// Empirical statistics of one parameter over the Monte-Carlo runs.
#[derive(Debug, Clone, Serialize)]
pub struct ParamStats {
    /// Parameter.
    pub id: ParamId,
    /// True value (from the truth model; `None` when the parameter has no counterpart).
    pub truth: Option<f64>,
    /// Mean estimate.
    pub mean: f64,
    /// Empirical standard deviation.
    pub std: f64,
    /// Standard error of the mean, std/√n.
    pub se_mean: f64,
    /// Median of the runs' own σ.
    pub median_sigma: f64,
    /// Root mean square of the runs' own σ: $\sqrt{E[(N\nabla^2I)^{-1}_{pp}]}$, the spread the
    /// runs' own information predicts (law of total variance).
    pub rms_sigma: f64,
}

/// The result of [`monte_carlo`].
#[derive(Debug, Clone, Serialize)]
pub struct MonteCarlo {
    /// The parameters.
    pub ids: Vec<ParamId>,
    /// Every run.
    pub runs: Vec<Run>,
    /// Statistics over the converged runs.
    pub stats: Vec<ParamStats>,
    /// Number of converged runs.
    pub converged: usize,
}

/// `n` seeded experiments of `design` on `truth` (seeds `seed0 ..`), each identified from
/// `start` with `opts`; `progress` is called after each run.
pub fn monte_carlo(
    truth: &ModalModel,
    design: &Design,
    start: &ModalModel,
    opts: &IdentifyOptions,
    n: usize,
    seed0: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<MonteCarlo, MleError> {
    let lay = Layout::new(start, opts.free.as_deref(), opts.modes.as_deref())?;
    design.validate()?;
    let runs: Vec<Run> = (0..n as u64)
        .into_par_iter()
        .map(|k| {
            let d = Design {
                seed: seed0 + k,
                ..design.clone()
            };
            let r = simulate(truth, &d).and_then(|exp| identify(&exp, start, opts));
            progress();
            match r {
                Ok(id) => Run {
                    seed: d.seed,
                    estimate: Ok(id.estimate),
                    sigma: id.sigma,
                },
                Err(e) => Run {
                    seed: d.seed,
                    estimate: Err(e.to_string()),
                    sigma: Vec::new(),
                },
            }
        })
        .collect();
    let ok: Vec<&Run> = runs.iter().filter(|r| r.estimate.is_ok()).collect();
    let truth_lay = truth_values(truth, &lay);
    let stats = lay
        .ids
        .iter()
        .enumerate()
        .map(|(p, id)| {
            let xs: Vec<f64> = ok.iter().map(|r| r.estimate.as_ref().expect("ok")[p]).collect();
            let m = xs.len().max(1) as f64;
            let mean = xs.iter().sum::<f64>() / m;
            let std = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m - 1.0).max(1.0)).sqrt();
            let mut s: Vec<f64> = ok.iter().map(|r| r.sigma[p]).collect();
            s.sort_by(f64::total_cmp);
            ParamStats {
                id: *id,
                truth: truth_lay[p],
                mean,
                std,
                se_mean: std / m.sqrt(),
                median_sigma: s.get(s.len() / 2).copied().unwrap_or(f64::NAN),
                rms_sigma: (s.iter().map(|x| x * x).sum::<f64>() / s.len().max(1) as f64).sqrt(),
            }
        })
        .collect();
    Ok(MonteCarlo {
        ids: lay.ids.clone(),
        converged: ok.len(),
        runs,
        stats,
    })
}

/// The truth's value of each of the layout's parameters (same mode id; the eliminated
/// element scaled as the layout's: the truth's b, c rescaled so that its eliminated element
/// equals the start's).
///
/// Two or more rigid-body modes (non-ILAS) are compared after the mixing that brings the
/// truth's held block to the start's: $B' = B_*M$, $C' = C_*M^{-T}$ with
/// $M = (B_{*,L})^{-1}B_{0,L}$ (see [`super::layout::RigidHold`]); ILAS rigid-body groups
/// are compared as given (the truth should share the start's held triangle).
pub fn truth_values(truth: &ModalModel, lay: &Layout) -> Vec<Option<f64>> {
    use super::layout::Slot;
    use crate::ident::{ParamKind, Structure};
    // The mixed truth of a non-ILAS rigid-body group: (mode index → (b', c')).
    let mixed: Vec<(usize, Vec<f64>, Vec<f64>)> = lay
        .rigid
        .as_ref()
        .filter(|_| lay.structure == Structure::NonIlas)
        .and_then(|h| {
            let r = h.modes.len();
            let tm: Vec<&crate::model::Mode> = h
                .modes
                .iter()
                .map(|&k| truth.mode(lay.base[k].id))
                .collect::<Option<Vec<_>>>()?;
            let bl = Mat::<f64>::from_fn(r, r, |j, i| tm[i].b[h.rows[j]]);
            let b0 = Mat::<f64>::from_fn(r, r, |j, i| lay.base[h.modes[i]].b[h.rows[j]]);
            let lu = bl.partial_piv_lu();
            let m = faer::linalg::solvers::Solve::solve(&lu, &b0);
            let minv_t = faer::linalg::solvers::DenseSolveCore::inverse(&m.partial_piv_lu())
                .transpose()
                .to_owned();
            Some(
                h.modes
                    .iter()
                    .enumerate()
                    .map(|(i, &k)| {
                        let b = (0..lay.n_in)
                            .map(|l| (0..r).map(|q| tm[q].b[l] * m[(q, i)]).sum())
                            .collect();
                        let c = (0..lay.n_out)
                            .map(|j| (0..r).map(|q| tm[q].c[j] * minv_t[(q, i)]).sum())
                            .collect();
                        (k, b, c)
                    })
                    .collect(),
            )
        })
        .unwrap_or_default();
    lay.slots
        .iter()
        .zip(&lay.ids)
        .map(|(s, id)| {
            let m = truth.mode(id.mode)?;
            let k = match *s {
                Slot::A0(k) | Slot::A1(k) | Slot::B(k, _) | Slot::C(k, _) => k,
            };
            if let Some((_, b, c)) = mixed.iter().find(|x| x.0 == k) {
                return match *s {
                    Slot::B(_, l) => Some(b[l]),
                    Slot::C(_, j) => Some(c[j]),
                    _ => None,
                };
            }
            let start = &lay.base[k];
            // Scale of the eliminated element (non-ILAS): b·γ, c/γ keep cbᵀ.
            let gamma = if lay.structure == Structure::NonIlas {
                let elim =
                    crate::ident::approx::choose_elimination(&lay.source.modes[k].b, &lay.source.modes[k].c).kind;
                match elim {
                    ParamKind::B(l) if m.b[l] != 0.0 => start.b[l] / m.b[l],
                    ParamKind::C(j) if m.c[j] != 0.0 => m.c[j] / start.c[j],
                    _ => 1.0,
                }
            } else {
                1.0
            };
            Some(match *s {
                Slot::A0(_) => m.omega_rad_per_s.powi(2),
                Slot::A1(_) => m.two_zeta_omega(),
                Slot::B(_, l) => m.b[l] * gamma,
                Slot::C(_, j) => match lay.structure {
                    Structure::Siso => m.c[0] * m.b[0],
                    _ => m.c[j] / gamma,
                },
            })
        })
        .collect()
}
