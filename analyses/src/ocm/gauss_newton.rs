//! The paper's parameter search ("Parameter Search Technique"): the matching cost
//! $M = e^\mathsf{T}We$, the Gauss–Newton step $\Delta p = -[Q^\mathsf{T}WQ]^{-1}Q^\mathsf{T}We$
//! with $Q = \partial e/\partial p$ by numerical perturbation, and the sensitivities
//! $\Delta M_i = V^\mathsf{T}Q^\mathsf{T}WQV(\Delta p_i)^2$,
//! $V_r = -[Q_r^\mathsf{T}WQ_r]^{-1}Q_r^\mathsf{T}Wq_i$.
//!
//! # Arguments
//! A residual function $p \mapsto e(p)$ whose entries are already divided by the
//! standard deviation of the measured value ($W = I/N$ then gives the paper's
//! $M_T = \frac1N\sum((X_{ij} - \hat X_{ij})/\sigma_{ij})^2$ and $M_F$), the starting
//! parameters with their perturbation scales.
//!
//! # Method and stopping rules
//! * $Q$ by central differences with step $h_j = 10^{-4}\max(|p_j|, s_j)$ ($s_j$ the
//!   parameter's typical scale).
//! * The step is computed in scaled coordinates $p_j/s'_j$, $s'_j = \max(|p_j|, s_j)$, by
//!   the SVD of $W^{1/2}Q$; singular values below $10^{-7}\sigma_{\max}$ are not inverted
//!   (a rank-deficient problem takes the minimum-norm step and is reported as such, never
//!   as a plain convergence).
//! * Trial points are clamped to the parameters' domains (a parameter driven to a bound
//!   stays there and is reported); step halving while $M$ does not decrease (at most 30
//!   halvings); stop when $M$ no longer
//!   improves (relative decrease < 1e-12 after halving) — "no more improvement in matching
//!   cost" — or when every $|\Delta p_j| < 10^{-10}s'_j$ — "the required changes … are very
//!   small" — or after 100 iterations.
//! * The covariance of the estimate is $[Q^\mathsf{T}Q]^{-1}$ (residuals in units of their
//!   σ), reported only when the Jacobian has full rank.

use super::model::OcmError;
use faer::Mat;
use serde::Serialize;

/// One parameter of the search.
#[derive(Debug, Clone, Serialize)]
pub struct ParamSpec {
    /// Name, e.g. `tau_s`.
    pub name: String,
    /// Unit, e.g. `s`, `dB`.
    pub unit: String,
    /// Typical scale (for the perturbation step and the scaled coordinates).
    pub scale: f64,
    /// Lower bound of the parameter's domain.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
}

/// One iteration.
#[derive(Debug, Clone, Serialize)]
pub struct Iteration {
    /// 0 = the start.
    pub iteration: usize,
    /// $M$ at the parameters.
    pub cost: f64,
    /// The parameters.
    pub params: Vec<f64>,
    /// Step fraction taken (1 = full Gauss–Newton step).
    pub step_fraction: f64,
}

/// The result of a search.
#[derive(Debug, Clone, Serialize)]
pub struct Fit {
    /// Parameter names and units.
    pub specs: Vec<ParamSpec>,
    /// Estimated parameters.
    pub params: Vec<f64>,
    /// $M$ at the estimate.
    pub cost: f64,
    /// Iteration history (the start first).
    pub iterations: Vec<Iteration>,
    /// Why the search stopped.
    pub stop: String,
    /// Whether it stopped by a convergence rule on a full-rank problem.
    pub converged: bool,
    /// Singular values of the scaled Jacobian $W^{1/2}QS$ at the estimate.
    pub singular_values: Vec<f64>,
    /// Numerical rank (σ > 1e-7 σ_max).
    pub rank: usize,
    /// Standard deviations from $[Q^\mathsf{T}Q]^{-1}$ (`None` when rank-deficient).
    pub std: Option<Vec<f64>>,
    /// Covariance of the estimate (`None` when rank-deficient).
    pub covariance: Option<Vec<Vec<f64>>>,
    /// Sensitivities $\Delta M_i$ for a 10 % change of $p_i$ (the others re-optimised).
    pub sensitivity: Vec<f64>,
    /// Number of residuals $N$.
    pub n_residuals: usize,
    /// Names of the parameters that ended on a bound of their domain.
    pub at_bound: Vec<String>,
}

/// Settings of the search.
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    /// Iteration limit.
    pub max_iterations: usize,
    /// Relative singular-value threshold for the rank.
    pub rank_tol: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            max_iterations: 100,
            rank_tol: 1e-7,
        }
    }
}

fn cost(e: &[f64]) -> f64 {
    e.iter().map(|v| v * v).sum::<f64>() / e.len().max(1) as f64
}

/// $Q = \partial e/\partial p$ by central differences, the columns in parallel (each is
/// two independent model solutions; the result does not depend on the order).
pub fn jacobian<F>(f: &F, p: &[f64], specs: &[ParamSpec]) -> Result<Mat<f64>, OcmError>
where
    F: Fn(&[f64]) -> Result<Vec<f64>, OcmError> + Sync,
{
    use rayon::prelude::*;
    let column = |j: usize| -> Result<Vec<f64>, OcmError> {
        let h = 1e-4 * p[j].abs().max(specs[j].scale);
        let mut pp = p.to_vec();
        pp[j] = p[j] + h;
        let ep = f(&pp);
        pp[j] = p[j] - h;
        let em = f(&pp);
        // At a domain edge (e.g. τ = 0, a noise ratio at its bound) a one-sided difference.
        Ok(match (ep, em) {
            (Ok(a), Ok(b)) => a.iter().zip(&b).map(|(x, y)| (x - y) / (2.0 * h)).collect(),
            (Ok(a), Err(_)) => {
                let e0 = f(p)?;
                a.iter().zip(&e0).map(|(x, y)| (x - y) / h).collect()
            }
            (Err(_), Ok(b)) => {
                let e0 = f(p)?;
                e0.iter().zip(&b).map(|(x, y)| (x - y) / h).collect()
            }
            (Err(e), Err(_)) => return Err(e),
        })
    };
    let results: Vec<Result<Vec<f64>, OcmError>> = (0..p.len()).into_par_iter().map(column).collect();
    // The first failing column's error, as a sequential loop would report it.
    let cols = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    let n = cols.first().map_or(0, Vec::len);
    Ok(Mat::from_fn(n, p.len(), |i, j| cols[j][i]))
}

fn scales(p: &[f64], specs: &[ParamSpec]) -> Vec<f64> {
    p.iter().zip(specs).map(|(v, s)| v.abs().max(s.scale)).collect()
}

/// SVD-based minimum-norm solve of $\min\|Js + e\|$; returns `(s, singular values, rank)`.
fn min_norm_step(j: &Mat<f64>, e: &[f64], rank_tol: f64) -> Result<(Vec<f64>, Vec<f64>, usize), OcmError> {
    let (n, k) = (j.nrows(), j.ncols());
    let svd = j.thin_svd().map_err(|_| OcmError::NoConvergence {
        what: "SVD of the Gauss–Newton Jacobian",
        iterations: 0,
        last_change: f64::NAN,
    })?;
    let r = n.min(k);
    let sv: Vec<f64> = (0..r).map(|i| svd.S()[i]).collect();
    let smax = sv.iter().copied().fold(0.0, f64::max);
    let rank = sv.iter().filter(|s| **s > rank_tol * smax).count();
    let u = svd.U();
    let v = svd.V();
    let mut step = vec![0.0; k];
    for (i, s) in sv.iter().enumerate().take(r) {
        if *s <= rank_tol * smax {
            continue;
        }
        let ue: f64 = (0..n).map(|row| u[(row, i)] * e[row]).sum();
        for (c, st) in step.iter_mut().enumerate() {
            *st -= v[(c, i)] * ue / s;
        }
    }
    Ok((step, sv, rank))
}

/// The paper's sensitivity $\Delta M_i$ for $\Delta p_i$: with $N = Q^\mathsf{T}Q/N_e$
/// (the Hessian of $M$ up to the factor 2), $\Delta M_i = (N_{ii} - N_{ir}N_{rr}^{-1}N_{ri})\Delta p_i^2$.
fn sensitivities(q: &Mat<f64>, dp: &[f64]) -> Vec<f64> {
    use faer::linalg::solvers::Solve;
    let k = q.ncols();
    let ne = q.nrows().max(1) as f64;
    let h = q.transpose() * q * (1.0 / ne);
    (0..k)
        .map(|i| {
            let others: Vec<usize> = (0..k).filter(|c| *c != i).collect();
            let hii = h[(i, i)];
            if others.is_empty() {
                return hii * dp[i] * dp[i];
            }
            let hrr = Mat::from_fn(others.len(), others.len(), |a, b| h[(others[a], others[b])]);
            let hri = Mat::from_fn(others.len(), 1, |a, _| h[(others[a], i)]);
            let vr = hrr.partial_piv_lu().solve(&hri);
            let schur = hii - (0..others.len()).map(|a| hri[(a, 0)] * vr[(a, 0)]).sum::<f64>();
            let schur = if schur.is_finite() { schur.max(0.0) } else { 0.0 };
            schur * dp[i] * dp[i]
        })
        .collect()
}

/// The Gauss–Newton search from `p0`.
pub fn fit<F>(f: &F, p0: &[f64], specs: &[ParamSpec], settings: Settings) -> Result<Fit, OcmError>
where
    F: Fn(&[f64]) -> Result<Vec<f64>, OcmError> + Sync,
{
    let mut p = p0.to_vec();
    let mut e = f(&p)?;
    let mut m = cost(&e);
    let mut history = vec![Iteration {
        iteration: 0,
        cost: m,
        params: p.clone(),
        step_fraction: 0.0,
    }];
    let mut stop = format!("iteration limit {}", settings.max_iterations);
    let mut by_rule = false;
    // The Jacobian at the current point, when the search ends there (for the covariance).
    let mut q_at_p: Option<Mat<f64>> = None;
    for it in 1..=settings.max_iterations {
        let q = jacobian(f, &p, specs)?;
        let s = scales(&p, specs);
        let qs = Mat::from_fn(q.nrows(), q.ncols(), |i, j| q[(i, j)] * s[j]);
        let (step, _, _) = min_norm_step(&qs, &e, settings.rank_tol)?;
        let dp: Vec<f64> = step.iter().zip(&s).map(|(a, b)| a * b).collect();
        if dp.iter().zip(&s).all(|(d, sc)| d.abs() < 1e-10 * sc) {
            stop = "parameter changes below 1e-10 of their scale".into();
            by_rule = true;
            q_at_p = Some(q);
            break;
        }
        // The decrease the linear model predicts for the full step: below the stopping
        // rule's 1e-12 the line search could only find rounding (it then halves the step
        // some 25 times, one model solution each).
        let predicted: Vec<f64> = (0..e.len())
            .map(|i| e[i] + (0..step.len()).map(|j| qs[(i, j)] * step[j]).sum::<f64>())
            .collect();
        if (m - cost(&predicted)) <= 1e-12 * m {
            stop = "predicted relative decrease of M below 1e-12".into();
            by_rule = true;
            q_at_p = Some(q);
            break;
        }
        let mut frac = 1.0;
        let mut accepted = None;
        for _ in 0..30 {
            let trial: Vec<f64> = p
                .iter()
                .zip(&dp)
                .zip(specs)
                .map(|((a, d), sp)| (a + frac * d).clamp(sp.lower, sp.upper))
                .collect();
            if let Ok(et) = f(&trial) {
                let mt = cost(&et);
                if mt.is_finite() && mt < m {
                    accepted = Some((trial, et, mt));
                    break;
                }
            }
            frac *= 0.5;
        }
        let Some((trial, et, mt)) = accepted else {
            stop = "no decrease of M along the Gauss–Newton step (minimum reached to working precision)".into();
            by_rule = true;
            q_at_p = Some(q);
            break;
        };
        let rel = (m - mt) / m.max(f64::MIN_POSITIVE);
        p = trial;
        e = et;
        m = mt;
        history.push(Iteration {
            iteration: it,
            cost: m,
            params: p.clone(),
            step_fraction: frac,
        });
        if rel < 1e-12 || m < 1e-28 {
            stop = if m < 1e-28 {
                "M below 1e-28 (exact match)".into()
            } else {
                "relative decrease of M below 1e-12".into()
            };
            by_rule = true;
            break;
        }
    }
    let q = match q_at_p {
        Some(q) => q,
        None => jacobian(f, &p, specs)?,
    };
    let s = scales(&p, specs);
    let qs = Mat::from_fn(q.nrows(), q.ncols(), |i, j| q[(i, j)] * s[j]);
    let (_, sv, rank) = min_norm_step(&qs, &e, settings.rank_tol)?;
    let full = rank == p.len();
    let (std, covariance) = if full {
        use faer::linalg::solvers::Solve;
        let k = p.len();
        let h = q.transpose() * &q;
        let c = h.partial_piv_lu().solve(Mat::<f64>::identity(k, k));
        let cov: Vec<Vec<f64>> = (0..k).map(|i| (0..k).map(|j| c[(i, j)]).collect()).collect();
        (Some((0..k).map(|i| c[(i, i)].max(0.0).sqrt()).collect()), Some(cov))
    } else {
        (None, None)
    };
    let dp10: Vec<f64> = p
        .iter()
        .zip(specs)
        .map(|(v, sp)| 0.1 * v.abs().max(0.1 * sp.scale))
        .collect();
    let sensitivity = sensitivities(&q, &dp10);
    if !full {
        stop = format!(
            "{stop}; the Jacobian has rank {rank} of {} — the parameters are not all identifiable from these data (minimum-norm steps were taken)",
            p.len()
        );
    }
    let at_bound: Vec<String> = p
        .iter()
        .zip(specs)
        .filter(|(v, sp)| **v <= sp.lower || **v >= sp.upper)
        .map(|(v, sp)| format!("{} = {v} {}", sp.name, sp.unit))
        .collect();
    Ok(Fit {
        at_bound,
        specs: specs.to_vec(),
        params: p,
        cost: m,
        iterations: history,
        stop,
        converged: by_rule && full,
        singular_values: sv,
        rank,
        std,
        covariance,
        sensitivity,
        n_residuals: e.len(),
    })
}

/// Singular values and rank of the scaled Jacobian at `p` (no search).
pub fn jacobian_rank<F>(f: &F, p: &[f64], specs: &[ParamSpec], rank_tol: f64) -> Result<(Vec<f64>, usize), OcmError>
where
    F: Fn(&[f64]) -> Result<Vec<f64>, OcmError> + Sync,
{
    let q = jacobian(f, p, specs)?;
    let s = scales(p, specs);
    let qs = Mat::from_fn(q.nrows(), q.ncols(), |i, j| q[(i, j)] * s[j]);
    let e = vec![0.0; q.nrows()];
    let (_, sv, rank) = min_norm_step(&qs, &e, rank_tol)?;
    Ok((sv, rank))
}

/// Columns of a full-rank subset by greedy column pivoting of the scaled Jacobian (the
/// most independent parameters first), at most `rank` of them.
pub fn identifiable_subset<F>(f: &F, p: &[f64], specs: &[ParamSpec], rank: usize) -> Result<Vec<usize>, OcmError>
where
    F: Fn(&[f64]) -> Result<Vec<f64>, OcmError> + Sync,
{
    let q = jacobian(f, p, specs)?;
    let s = scales(p, specs);
    let mut cols: Vec<Vec<f64>> = (0..q.ncols())
        .map(|j| (0..q.nrows()).map(|i| q[(i, j)] * s[j]).collect())
        .collect();
    let mut chosen = Vec::new();
    for _ in 0..rank.min(cols.len()) {
        let (best, norm) = cols
            .iter()
            .enumerate()
            .filter(|(j, _)| !chosen.contains(j))
            .map(|(j, c)| (j, c.iter().map(|v| v * v).sum::<f64>().sqrt()))
            .fold((usize::MAX, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        if best == usize::MAX || norm <= 0.0 {
            break;
        }
        chosen.push(best);
        let b: Vec<f64> = cols[best].iter().map(|v| v / norm).collect();
        for (j, c) in cols.iter_mut().enumerate() {
            if chosen.contains(&j) {
                continue;
            }
            let d: f64 = c.iter().zip(&b).map(|(x, y)| x * y).sum();
            for (x, y) in c.iter_mut().zip(&b) {
                *x -= d * y;
            }
        }
    }
    chosen.sort_unstable();
    Ok(chosen)
}
