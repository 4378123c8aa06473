//! Identification of the OCM parameters from measured statistics: the time-domain cost
//! $M_T = \frac1N\sum_{i\le j}((X_{ij} - \hat X_{ij})/\sigma_{ij})^2$ on the augmented
//! covariance and the frequency-domain cost
//! $M_F = \frac1N\sum_i[((G_i - \hat G_i)/\sigma_{G_i})^2 + ((\psi_i - \hat\psi_i)/\sigma_{\psi_i})^2 +
//! ((R_i - \hat R_i)/\sigma_{R_i})^2]$ on the effective describing function and the
//! remnant (seed 001, "Pursuit Tracking Analysis"), searched by [`super::gauss_newton`].

use super::freq::describing_function;
use super::gauss_newton::{Fit, ParamSpec, Settings, fit, identifiable_subset, jacobian_rank};
use super::model::{Conventions, OcmError, Params, Task, solve};
use faer::Mat;
use serde::{Deserialize, Serialize};

/// A parameter of [`Params`] that a search may free.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", content = "index")]
pub enum ParamId {
    /// τ (s).
    Tau,
    /// τ_n of control k (s).
    TauN(usize),
    /// Cost weight on observation i.
    Q(usize),
    /// Observation-noise ratio of observation i (dB).
    ObsNoise(usize),
    /// Motor-noise ratio of control k (dB).
    MotorNoise(usize),
}

impl ParamId {
    /// Reads the parameter.
    pub fn get(self, p: &Params) -> f64 {
        match self {
            ParamId::Tau => p.tau_s,
            ParamId::TauN(k) => p.tau_n_s[k],
            ParamId::Q(i) => p.q[i],
            ParamId::ObsNoise(i) => p.obs_noise_db[i],
            ParamId::MotorNoise(k) => p.motor_noise_db[k],
        }
    }
    /// Writes the parameter.
    pub fn set(self, p: &mut Params, v: f64) {
        match self {
            ParamId::Tau => p.tau_s = v,
            ParamId::TauN(k) => p.tau_n_s[k] = v,
            ParamId::Q(i) => p.q[i] = v,
            ParamId::ObsNoise(i) => p.obs_noise_db[i] = v,
            ParamId::MotorNoise(k) => p.motor_noise_db[k] = v,
        }
    }
    /// Name with the task's variable names, e.g. `q[ε̇]`.
    pub fn name(self, task: &Task) -> String {
        let obs = |i: usize| task.obs_names.get(i).map_or(format!("{i}"), |s| short_name(s));
        let ctl = |k: usize| task.control_names.get(k).map_or(format!("{k}"), |s| short_name(s));
        match self {
            ParamId::Tau => "τ".into(),
            ParamId::TauN(k) => format!("τ_n[{}]", ctl(k)),
            ParamId::Q(i) => format!("q[{}]", obs(i)),
            ParamId::ObsNoise(i) => format!("ρ[{}]", obs(i)),
            ParamId::MotorNoise(k) => format!("ρ_u[{}]", ctl(k)),
        }
    }
    /// Unit.
    pub fn unit(self) -> &'static str {
        match self {
            ParamId::Tau | ParamId::TauN(_) => "s",
            ParamId::Q(_) => "",
            ParamId::ObsNoise(_) | ParamId::MotorNoise(_) => "dB",
        }
    }
    /// The domain [`super::model::check_params`] accepts.
    pub fn bounds(self) -> (f64, f64) {
        match self {
            ParamId::Tau => (0.0, 5.0),
            ParamId::TauN(_) => (1e-3, 10.0),
            ParamId::Q(_) => (0.0, 1e12),
            ParamId::ObsNoise(_) | ParamId::MotorNoise(_) => (-80.0, 20.0),
        }
    }

    /// Typical scale for perturbation steps.
    pub fn scale(self) -> f64 {
        match self {
            ParamId::Tau | ParamId::TauN(_) => 0.1,
            ParamId::Q(_) => 1.0,
            ParamId::ObsNoise(_) | ParamId::MotorNoise(_) => 10.0,
        }
    }
}

fn short_name(s: &str) -> String {
    s.split(" (").next().unwrap_or(s).to_string()
}

/// Every parameter of a task, in the paper's order (τ, weights, noises, τ_n).
pub fn all_params(task: &Task, p: &Params) -> Vec<ParamId> {
    let mut v = vec![ParamId::Tau];
    v.extend((0..task.n_y()).filter(|i| p.q[*i] > 0.0).map(ParamId::Q));
    v.extend((0..task.m()).map(ParamId::MotorNoise));
    v.extend((0..task.n_y()).map(ParamId::ObsNoise));
    v.extend((0..task.m()).map(ParamId::TauN));
    v
}

/// One minimum found by [`Problem::fit_multistart`].
#[derive(Debug, Clone, Serialize)]
pub struct Minimum {
    /// $M$.
    pub cost: f64,
    /// $NM$ (a χ² when the residuals are independent and their σ right).
    pub chi2: f64,
    /// The free parameters there.
    pub params: Vec<f64>,
    /// Parameters on a bound of their domain.
    pub at_bound: Vec<String>,
}

/// The result of a multi-start search.
#[derive(Debug, Clone, Serialize)]
pub struct MultiFit {
    /// The lowest minimum's search.
    pub best: Fit,
    /// Every distinct minimum, the lowest first.
    pub minima: Vec<Minimum>,
    /// Number of starts.
    pub starts: usize,
}

/// A measured covariance with the standard deviation of each entry.
#[derive(Debug, Clone, Serialize)]
pub struct CovarianceData {
    /// $X_{ij}$ (the task's state order).
    pub mean: Vec<Vec<f64>>,
    /// $\sigma_{ij}$; an entry with σ = 0 or NaN is not matched.
    pub sigma: Vec<Vec<f64>>,
}

/// Measured effective describing function and remnant at the input frequencies.
#[derive(Debug, Clone, Serialize)]
pub struct FrequencyData {
    /// ω_i (rad/s).
    pub omega: Vec<f64>,
    /// $G_i = |Y_{p,\mathrm{eff}}|$.
    pub gain: Vec<f64>,
    /// σ of $G_i$.
    pub gain_sigma: Vec<f64>,
    /// $\psi_i$ (deg).
    pub phase_deg: Vec<f64>,
    /// σ of $\psi_i$ (deg).
    pub phase_sigma: Vec<f64>,
    /// Remnant power $R_i$ (two-sided, control unit²/(rad/s)).
    pub remnant: Vec<f64>,
    /// σ of $R_i$.
    pub remnant_sigma: Vec<f64>,
    /// The frequencies (rad/s) whose periodogram was averaged for $R_i$ (empty: $R_i$ is
    /// the remnant at ω_i). The model's $\hat R_i$ is averaged over the same frequencies,
    /// so a sloped spectrum is compared like with like.
    #[serde(default)]
    pub remnant_omega: Vec<Vec<f64>>,
}

/// Which data a search matches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Match {
    /// $M_T$.
    Time,
    /// $M_F$.
    Frequency,
    /// $M_T$ and $M_F$ together.
    Both,
}

impl Match {
    /// Label.
    pub fn label(self) -> &'static str {
        match self {
            Match::Time => "time (M_T)",
            Match::Frequency => "frequency (M_F)",
            Match::Both => "time + frequency (M_T + M_F)",
        }
    }
}

/// A matching problem.
#[derive(Debug, Clone)]
pub struct Problem<'a> {
    /// The task.
    pub task: &'a Task,
    /// The conventions.
    pub conv: &'a Conventions,
    /// Parameters not searched keep these values.
    pub base: Params,
    /// The free parameters.
    pub free: Vec<ParamId>,
    /// Covariance data (needed for [`Match::Time`], [`Match::Both`]).
    pub cov: Option<&'a CovarianceData>,
    /// Frequency data (needed for [`Match::Frequency`], [`Match::Both`]).
    pub freq: Option<&'a FrequencyData>,
    /// What is matched.
    pub what: Match,
}

fn wrap_deg(d: f64) -> f64 {
    let mut x = d % 360.0;
    if x > 180.0 {
        x -= 360.0;
    }
    if x <= -180.0 {
        x += 360.0;
    }
    x
}

impl Problem<'_> {
    /// The parameters with the free ones set to `v`.
    pub fn params(&self, v: &[f64]) -> Params {
        let mut p = self.base.clone();
        for (id, x) in self.free.iter().zip(v) {
            id.set(&mut p, *x);
        }
        p
    }

    /// The free parameters' values in `p`.
    pub fn values(&self, p: &Params) -> Vec<f64> {
        self.free.iter().map(|id| id.get(p)).collect()
    }

    /// Names and scales of the free parameters.
    pub fn specs(&self) -> Vec<ParamSpec> {
        self.free
            .iter()
            .map(|id| {
                let (lower, upper) = id.bounds();
                ParamSpec {
                    name: id.name(self.task),
                    unit: id.unit().into(),
                    scale: id.scale(),
                    lower,
                    upper,
                }
            })
            .collect()
    }

    /// The normalised residuals at free values `v`.
    pub fn residuals(&self, v: &[f64]) -> Result<Vec<f64>, OcmError> {
        let p = self.params(v);
        let sol = solve(self.task, &p, self.conv)?;
        let mut e = Vec::new();
        if matches!(self.what, Match::Time | Match::Both) {
            let c = self.cov.ok_or_else(|| missing("covariance"))?;
            let n = self.task.n();
            for i in 0..n {
                for j in i..n {
                    let s = c.sigma[i][j];
                    if s > 0.0 && s.is_finite() && c.mean[i][j].is_finite() {
                        e.push((c.mean[i][j] - sol.x[(i, j)]) / s);
                    }
                }
            }
        }
        if matches!(self.what, Match::Frequency | Match::Both) {
            let f = self.freq.ok_or_else(|| missing("describing function"))?;
            let df = describing_function(self.task, &sol, &f.omega);
            for (k, d) in df.iter().enumerate() {
                e.push((f.gain[k] - d.gain()) / f.gain_sigma[k]);
                e.push(wrap_deg(f.phase_deg[k] - d.phase_deg()) / f.phase_sigma[k]);
                let model_r = match f.remnant_omega.get(k) {
                    Some(ws) if !ws.is_empty() => {
                        describing_function(self.task, &sol, ws)
                            .iter()
                            .map(|p| p.remnant)
                            .sum::<f64>()
                            / ws.len() as f64
                    }
                    _ => d.remnant,
                };
                e.push((f.remnant[k] - model_r) / f.remnant_sigma[k]);
            }
        }
        Ok(e)
    }

    /// Gauss–Newton from the base values of the free parameters.
    pub fn fit(&self) -> Result<Fit, OcmError> {
        let f = |v: &[f64]| self.residuals(v);
        fit(&f, &self.values(&self.base), &self.specs(), Settings::default())
    }

    /// Gauss–Newton from the base values and from `extra` seeded random starts around
    /// them (delays and weights × e^{U(−0.4, 0.4)}, noise ratios ± U(0, 5) dB, clamped to
    /// their domains); returns every distinct minimum, the lowest first. A problem with
    /// more than one minimum of nearly equal cost is one whose Gauss–Newton σ does not
    /// describe the uncertainty; the records say so.
    pub fn fit_multistart(&self, extra: usize, seed: u64) -> Result<MultiFit, OcmError> {
        use rand::{RngExt, SeedableRng};
        use rayon::prelude::*;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let v0 = self.values(&self.base);
        let mut starts = vec![v0.clone()];
        for _ in 0..extra {
            let v: Vec<f64> = self
                .free
                .iter()
                .zip(&v0)
                .map(|(id, x)| {
                    let u: f64 = rng.random::<f64>() * 2.0 - 1.0;
                    let (lo, hi) = id.bounds();
                    let y = match id {
                        ParamId::ObsNoise(_) | ParamId::MotorNoise(_) => x + 5.0 * u,
                        _ => x * (0.4 * u).exp(),
                    };
                    y.clamp(lo, hi)
                })
                .collect();
            starts.push(v);
        }
        let fits: Vec<Result<Fit, OcmError>> = starts
            .par_iter()
            .map(|v| {
                let p = Problem {
                    base: self.params(v),
                    ..self.clone()
                };
                p.fit()
            })
            .collect();
        let mut ok: Vec<Fit> = Vec::new();
        let mut first_err = None;
        for f in fits {
            match f {
                Ok(f) => ok.push(f),
                Err(e) => {
                    first_err.get_or_insert(e);
                }
            }
        }
        if ok.is_empty() {
            return Err(first_err.expect("at least one start"));
        }
        ok.sort_by(|a, b| a.cost.total_cmp(&b.cost));
        let mut minima: Vec<Minimum> = Vec::new();
        for f in &ok {
            let same = minima.iter().any(|m| {
                m.params
                    .iter()
                    .zip(&f.params)
                    .zip(&self.free)
                    .all(|((a, b), id)| (a - b).abs() <= 0.01 * a.abs().max(id.scale()))
            });
            if !same {
                minima.push(Minimum {
                    cost: f.cost,
                    chi2: f.cost * f.n_residuals as f64,
                    params: f.params.clone(),
                    at_bound: f.at_bound.clone(),
                });
            }
        }
        let best = ok.swap_remove(0);
        Ok(MultiFit {
            best,
            minima,
            starts: starts.len(),
        })
    }

    /// Singular values and rank of the scaled Jacobian at the base values.
    pub fn rank(&self) -> Result<(Vec<f64>, usize), OcmError> {
        let f = |v: &[f64]| self.residuals(v);
        jacobian_rank(
            &f,
            &self.values(&self.base),
            &self.specs(),
            Settings::default().rank_tol,
        )
    }

    /// A full-rank subset of the free parameters (greedy column pivoting).
    pub fn identifiable(&self, rank: usize) -> Result<Vec<ParamId>, OcmError> {
        let f = |v: &[f64]| self.residuals(v);
        let idx = identifiable_subset(&f, &self.values(&self.base), &self.specs(), rank)?;
        Ok(idx.into_iter().map(|i| self.free[i]).collect())
    }
}

fn missing(what: &str) -> OcmError {
    OcmError::Domain {
        field: "data".into(),
        value: "none".into(),
        why: format!("this match needs the {what}"),
    }
}

/// Noise-free statistics at known parameters, with stated standard deviations: σ_ij =
/// `rel_cov`·$\sqrt{X_{ii}X_{jj}}$, σ_G = `rel_gain`·G, σ_ψ = `phase_sigma_deg`,
/// σ_R = `rel_remnant`·R.
pub fn exact_statistics(
    task: &Task,
    p: &Params,
    conv: &Conventions,
    omegas: &[f64],
    rel: (f64, f64, f64, f64),
) -> Result<(CovarianceData, FrequencyData), OcmError> {
    let sol = solve(task, p, conv)?;
    let n = task.n();
    let x = &sol.x;
    let mean: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| x[(i, j)]).collect()).collect();
    let sigma: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| rel.0 * (x[(i, i)] * x[(j, j)]).sqrt()).collect())
        .collect();
    let df = describing_function(task, &sol, omegas);
    Ok((
        CovarianceData { mean, sigma },
        FrequencyData {
            omega: omegas.to_vec(),
            gain: df.iter().map(|d| d.gain()).collect(),
            gain_sigma: df.iter().map(|d| rel.1 * d.gain()).collect(),
            phase_deg: df.iter().map(|d| d.phase_deg()).collect(),
            phase_sigma: vec![rel.2; omegas.len()],
            remnant: df.iter().map(|d| d.remnant).collect(),
            remnant_sigma: df.iter().map(|d| rel.3 * d.remnant).collect(),
            remnant_omega: Vec::new(),
        },
    ))
}

/// The plant gain that best satisfies the stationarity identities of a covariance
/// (least squares; the residuals are affine in K for the pursuit tasks): returns
/// `(K, rms residual at K, number of identities used)`.
pub fn infer_gain(make: impl Fn(f64) -> Task, x: &Mat<f64>) -> (f64, f64, usize) {
    let r0 = super::model::stationarity_identities(&make(0.0), x);
    let r1 = super::model::stationarity_identities(&make(1.0), x);
    let (mut num, mut den, mut used) = (0.0, 0.0, 0);
    for (a, b) in r0.iter().zip(&r1) {
        let slope = b.2 - a.2;
        if slope.abs() > 1e-12 {
            num += a.2 * slope;
            den += slope * slope;
            used += 1;
        }
    }
    let k = if den > 0.0 { -num / den } else { f64::NAN };
    let rk = super::model::stationarity_identities(&make(k), x);
    let rms = (rk.iter().map(|r| r.2 * r.2).sum::<f64>() / rk.len().max(1) as f64).sqrt();
    (k, rms, used)
}
