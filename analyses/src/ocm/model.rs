//! The optimal-control model (OCM) of the human operator: task, parameters, conventions
//! and the closed-loop solution (seed 001, eqs. (1), (2); Kleinman, Baron & Levison).
//!
//! # Purpose
//! For a tracking task — command filter $\dot y_c = A_c y_c + Dw$ (1), plant
//! $\dot x = Ax + Bu_p$, observations $y_p = \bar C\chi(t-\tau) + v_y$ (2) on the
//! augmented state $\chi = [y_c;\ x;\ u_p]$ (the paper's state order, the control last) —
//! and the operator's parameters (cost weights, delay, neuromotor lag, noise ratios),
//! compute the operator's gains, the Kalman filter on the delayed observations with its
//! $e^{A\tau}$ predictor, and the closed-loop covariance $E\{\chi\chi^\mathsf{T}\}$.
//!
//! # Equations (default formulation)
//! * Cost $J = E\{\sum_i q_i y_i^2 + g\,\dot u_p^2\}$ ($F = 0$, weights on any observed
//!   variables); the control-rate regulator on $\chi$ gives
//!   $\dot u_p = -G_x\hat\chi - G_u u_p + v_u$, with $T_n = G_u^{-1}$ the neuromotor lag;
//!   $g$ is solved so that $\operatorname{diag} T_n = \tau_n$ (or given, an option).
//! * Physically $T_n\dot u_p + u_p = u_c + v_m$ with the commanded control
//!   $u_c = -T_nG_x\hat\chi$ and motor noise $v_m$ of intensity
//!   $V_m = \rho_u\,\pi\,E\{u_c^2\}$ (so $v_u = G_u v_m$).
//! * Observation noise $V_{y,i} = \rho_i\,\pi\,E\{y_i^2\}$, $\rho = 10^{\text{dB}/10}$;
//!   two-sided intensities. The signal-dependent noises need a fixed-point iteration; its
//!   count and last relative change are reported.
//! * Delayed filter: $\dot p = Ap + Bu_c(t-\tau) + K_f(y_p - Cp)$, $K_f = \Sigma C^\mathsf{T}V_y^{-1}$,
//!   $A\Sigma + \Sigma A^\mathsf{T} + W - \Sigma C^\mathsf{T}V_y^{-1}C\Sigma = 0$; predictor
//!   $\hat\chi = e^{A\tau}p + \int_{t-\tau}^t e^{A(t-s)}Bu_c(s)\,ds$.
//! * Covariance (orthogonality of estimate and error):
//!   $E\{\chi\chi^\mathsf{T}\} = \hat X + E_\tau$, $E_\tau = e^{A\tau}\Sigma e^{A^\mathsf{T}\tau} +
//!   \int_0^\tau e^{As}We^{A^\mathsf{T}s}ds$,
//!   $(A - BΛ)\hat X + \hat X(A - BΛ)^\mathsf{T} + e^{A\tau}K_fV_yK_f^\mathsf{T}e^{A^\mathsf{T}\tau} = 0$.
//!
//! # Options (named in every record)
//! No π in the noise ratios; motor noise relative to $E\{u_p^2\}$ instead of $E\{u_c^2\}$;
//! $g$ given instead of solved for $\tau_n$; a first-order Padé delay on every observation
//! instead of the exact delay (its states appended to the estimator's model).
//!
//! # Errors
//! [`OcmError`]: a parameter outside its domain (names it and the value), a Riccati or
//! Lyapunov failure, or a fixed point that does not converge.

use crate::linalg::error::LinalgError;
use crate::linalg::expm::expm;
use crate::linalg::lyapunov::lyap;
use crate::linalg::riccati::Condition;
use crate::lti::discretize::van_loan;
use crate::lti::lqg::{lqe, lqr};
use faer::Mat;
use serde::{Deserialize, Serialize};

/// Why an OCM computation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OcmError {
    /// A parameter or task field is outside its domain.
    #[error("{field} = {value}: {why}")]
    Domain {
        /// Field name, e.g. `tau_s`.
        field: String,
        /// The value as given.
        value: String,
        /// The rule it breaks.
        why: String,
    },
    /// A kernel failed.
    #[error("{what}: {source}")]
    Linalg {
        /// Which step.
        what: &'static str,
        /// The kernel's error.
        source: LinalgError,
    },
    /// An iteration did not converge.
    #[error("{what} did not converge in {iterations} iterations (last relative change {last_change:.3e})")]
    NoConvergence {
        /// Which iteration.
        what: &'static str,
        /// Iterations made.
        iterations: usize,
        /// Last relative change.
        last_change: f64,
    },
}

fn la(what: &'static str) -> impl Fn(LinalgError) -> OcmError {
    move |source| OcmError::Linalg { what, source }
}

/// A tracking task: command filter, plant, observations, and which outputs are the
/// commands and the errors (for $T_{uc}$, $T_{\varepsilon c}$).
#[derive(Debug, Clone)]
pub struct Task {
    /// Name, e.g. `pursuit K/s`.
    pub name: String,
    /// Command filter $A_c$ ($n_c\times n_c$).
    pub a_c: Mat<f64>,
    /// Command noise input $D$ ($n_c\times n_w$).
    pub d_c: Mat<f64>,
    /// Command noise intensity $W$ ($n_w\times n_w$, two-sided).
    pub w_c: Mat<f64>,
    /// Plant $A$ ($n_p\times n_p$).
    pub a_p: Mat<f64>,
    /// Plant input $B$ ($n_p\times m$).
    pub b_p: Mat<f64>,
    /// Observation matrix $\bar C$ on $\chi = [y_c; x; u_p]$ ($n_y\times n$).
    pub c_obs: Mat<f64>,
    /// Command outputs on $\chi$ (the tracked commands, e.g. $\theta_c$).
    pub c_cmd: Mat<f64>,
    /// Error outputs on $\chi$ (e.g. $\varepsilon = \theta_c - \theta$).
    pub c_err: Mat<f64>,
    /// Names of the states of $\chi$ with units, e.g. `θ_c (deg)`.
    pub state_names: Vec<String>,
    /// Names of the observations.
    pub obs_names: Vec<String>,
    /// Names of the controls.
    pub control_names: Vec<String>,
}

impl Task {
    /// Command-filter order.
    pub fn n_c(&self) -> usize {
        self.a_c.nrows()
    }
    /// Plant order.
    pub fn n_p(&self) -> usize {
        self.a_p.nrows()
    }
    /// Number of controls.
    pub fn m(&self) -> usize {
        self.b_p.ncols()
    }
    /// Order of $\chi$.
    pub fn n(&self) -> usize {
        self.n_c() + self.n_p() + self.m()
    }
    /// Number of observations.
    pub fn n_y(&self) -> usize {
        self.c_obs.nrows()
    }

    /// Checks shapes and finiteness.
    pub fn validate(&self) -> Result<(), OcmError> {
        let bad = |field: &str, value: String, why: &str| {
            Err(OcmError::Domain {
                field: field.into(),
                value,
                why: why.into(),
            })
        };
        let (nc, np, m, n) = (self.n_c(), self.n_p(), self.m(), self.n());
        let shape = |x: &Mat<f64>| format!("{}x{}", x.nrows(), x.ncols());
        if nc == 0 || self.a_c.ncols() != nc {
            return bad("command.a", shape(&self.a_c), "must be square and not empty");
        }
        if self.d_c.nrows() != nc || self.d_c.ncols() == 0 {
            return bad("command.d", shape(&self.d_c), "must have the rows of command.a");
        }
        if self.w_c.nrows() != self.d_c.ncols() || self.w_c.ncols() != self.d_c.ncols() {
            return bad(
                "command.w",
                shape(&self.w_c),
                "must be square with the columns of command.d",
            );
        }
        if np == 0 || self.a_p.ncols() != np {
            return bad("plant.a", shape(&self.a_p), "must be square and not empty");
        }
        if self.b_p.nrows() != np || m == 0 {
            return bad(
                "plant.b",
                shape(&self.b_p),
                "must have the rows of plant.a and at least one column",
            );
        }
        for (f, c) in [
            ("observations", &self.c_obs),
            ("commands", &self.c_cmd),
            ("errors", &self.c_err),
        ] {
            if c.ncols() != n || c.nrows() == 0 {
                return bad(f, shape(c), &format!("needs {n} columns (χ = [y_c; x; u_p])"));
            }
        }
        if self.c_cmd.nrows() != self.c_err.nrows() {
            return bad(
                "errors",
                shape(&self.c_err),
                "needs one row per command (commands has the same number of rows)",
            );
        }
        for (f, x) in [
            ("command.a", &self.a_c),
            ("command.d", &self.d_c),
            ("command.w", &self.w_c),
            ("plant.a", &self.a_p),
            ("plant.b", &self.b_p),
            ("observations", &self.c_obs),
        ] {
            if x.col_iter().any(|c| c.iter().any(|v| !v.is_finite())) {
                return bad(f, "non-finite entry".into(), "every entry must be finite");
            }
        }
        if self.state_names.len() != n || self.obs_names.len() != self.n_y() || self.control_names.len() != m {
            return bad(
                "names",
                format!(
                    "{} states, {} observations, {} controls",
                    self.state_names.len(),
                    self.obs_names.len(),
                    self.control_names.len()
                ),
                &format!("need {n} states, {} observations, {m} controls", self.n_y()),
            );
        }
        Ok(())
    }

    /// Index of the first control in $\chi$.
    pub fn u0(&self) -> usize {
        self.n_c() + self.n_p()
    }
}

/// The operator's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Observation delay τ (s).
    pub tau_s: f64,
    /// Neuromotor lags, the diagonal of $T_n = G_u^{-1}$ (s), one per control.
    pub tau_n_s: Vec<f64>,
    /// Cost weights $q_i$ on the observations (one per observation; 0 = not weighted).
    pub q: Vec<f64>,
    /// Observation noise ratios (dB), one per observation.
    pub obs_noise_db: Vec<f64>,
    /// Motor noise ratios (dB), one per control.
    pub motor_noise_db: Vec<f64>,
}

/// What the motor-noise ratio refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotorReference {
    /// $V_m = \rho_u\pi E\{u_c^2\}$, $u_c$ the commanded control (default).
    Commanded,
    /// $V_m = \rho_u\pi E\{u_p^2\}$.
    Control,
}

/// How the control-rate weight $g$ is found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RateWeight {
    /// Solved so that the diagonal of $T_n$ equals $\tau_n$ (default).
    SolveForTauN,
    /// Given (one per control); τ_n then follows from the cost.
    Given(Vec<f64>),
}

/// How the observation delay is modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DelayModel {
    /// The exact delay: Kalman filter on the delayed observations and the $e^{A\tau}$
    /// predictor (default).
    Exact,
    /// A first-order Padé approximant $(1 - s\tau/2)/(1 + s\tau/2)$ on every observation,
    /// its states appended to the estimator's model (no predictor).
    Pade1,
}

/// The formulation's conventions; every record names them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Conventions {
    /// Noise intensities carry the factor π ($V = \rho\pi E\{y^2\}$).
    pub pi_factor: bool,
    /// The motor-noise reference.
    pub motor_reference: MotorReference,
    /// How $g$ is found.
    pub rate_weight: RateWeight,
    /// How the delay is modelled.
    #[serde(default = "exact_delay")]
    pub delay: DelayModel,
}

fn exact_delay() -> DelayModel {
    DelayModel::Exact
}

impl Default for Conventions {
    fn default() -> Self {
        Conventions {
            pi_factor: true,
            motor_reference: MotorReference::Commanded,
            rate_weight: RateWeight::SolveForTauN,
            delay: DelayModel::Exact,
        }
    }
}

impl Conventions {
    /// One line naming the formulation.
    pub fn describe(&self) -> String {
        format!(
            "V = ρ{}E{{y²}}; motor noise relative to E{{{}²}}; {}; {}",
            if self.pi_factor { "π" } else { "" },
            match self.motor_reference {
                MotorReference::Commanded => "u_c",
                MotorReference::Control => "u_p",
            },
            match &self.rate_weight {
                RateWeight::SolveForTauN => "g solved for τ_n".to_string(),
                RateWeight::Given(g) => format!("g given ({g:?})"),
            },
            match self.delay {
                DelayModel::Exact => "exact delay",
                DelayModel::Pade1 => "first-order Padé delay",
            }
        )
    }
}

/// The closed-loop solution.
#[derive(Debug, Clone)]
pub struct Solution {
    /// $E\{\chi\chi^\mathsf{T}\}$ in the task's state order.
    pub x: Mat<f64>,
    /// Covariance of the estimator's state estimate $\hat X$ (χ; with a Padé delay [χ; ξ]).
    pub x_hat: Mat<f64>,
    /// Predictor error covariance $E_\tau$.
    pub e_tau: Mat<f64>,
    /// Filter error covariance Σ (of the delayed state).
    pub sigma: Mat<f64>,
    /// Filter gain $K_f$.
    pub k_f: Mat<f64>,
    /// The estimator's model $A$ (with the neuromotor rows).
    pub a_e: Mat<f64>,
    /// Its input matrix for $u_c$.
    pub b_e: Mat<f64>,
    /// $e^{A\tau}$.
    pub e_a_tau: Mat<f64>,
    /// Commanded-control gain Λ, $u_c = -\Lambda\hat\chi$.
    pub lambda: Mat<f64>,
    /// Control-rate gains $[G_x, G_u]$ of the regulator.
    pub gains: Mat<f64>,
    /// $T_n = G_u^{-1}$.
    pub t_n: Mat<f64>,
    /// Rate weights $g$.
    pub g: Vec<f64>,
    /// Observation-noise intensities $V_y$ (diagonal).
    pub v_y: Vec<f64>,
    /// Motor-noise intensities $V_m$ (diagonal).
    pub v_m: Vec<f64>,
    /// Fixed-point iterations made.
    pub fixed_point_iterations: usize,
    /// Last relative change of the noise intensities.
    pub fixed_point_change: f64,
    /// Iterations of the $g$ solve.
    pub g_iterations: usize,
    /// The delay τ (s).
    pub tau_s: f64,
    /// The estimator's observation matrix (the task's $\bar C$; with a Padé delay
    /// $[-\bar C,\ 2I]$ on the augmented state).
    pub c_est: Mat<f64>,
    /// The delay model used.
    pub delay: DelayModel,
}

/// $10^{\text{dB}/10}$.
pub fn db_to_ratio(db: f64) -> f64 {
    10f64.powf(db / 10.0)
}

fn domain(field: impl Into<String>, value: f64, why: &str) -> OcmError {
    OcmError::Domain {
        field: field.into(),
        value: format!("{value}"),
        why: why.into(),
    }
}

/// Checks the parameters against the task.
pub fn check_params(task: &Task, p: &Params) -> Result<(), OcmError> {
    if !(p.tau_s.is_finite() && (0.0..=5.0).contains(&p.tau_s)) {
        return Err(domain("tau_s", p.tau_s, "the delay must be in 0..5 s"));
    }
    let lens = [
        ("tau_n_s", p.tau_n_s.len(), task.m()),
        ("q", p.q.len(), task.n_y()),
        ("obs_noise_db", p.obs_noise_db.len(), task.n_y()),
        ("motor_noise_db", p.motor_noise_db.len(), task.m()),
    ];
    for (f, got, want) in lens {
        if got != want {
            return Err(OcmError::Domain {
                field: f.into(),
                value: format!("{got} values"),
                why: format!("needs {want} values for task `{}`", task.name),
            });
        }
    }
    for (i, t) in p.tau_n_s.iter().enumerate() {
        if !(t.is_finite() && (1e-3..=10.0).contains(t)) {
            return Err(domain(
                format!("tau_n_s[{i}]"),
                *t,
                "the neuromotor lag must be in 0.001..10 s",
            ));
        }
    }
    for (i, q) in p.q.iter().enumerate() {
        if !(q.is_finite() && *q >= 0.0 && *q <= 1e12) {
            return Err(domain(format!("q[{i}]"), *q, "a cost weight must be in 0..1e12"));
        }
    }
    if p.q.iter().all(|q| *q == 0.0) {
        return Err(domain("q", 0.0, "at least one observation must be weighted"));
    }
    for (f, v) in [("obs_noise_db", &p.obs_noise_db), ("motor_noise_db", &p.motor_noise_db)] {
        for (i, d) in v.iter().enumerate() {
            if !(d.is_finite() && (-80.0..=20.0).contains(d)) {
                return Err(domain(format!("{f}[{i}]"), *d, "a noise ratio must be in -80..20 dB"));
            }
        }
    }
    Ok(())
}

/// The control-rate regulator of the augmented state: $A_r = \mathrm{blkdiag}(A_c, [A\ B; 0\ 0])$,
/// $B_r = [0; 0; I]$.
fn regulator_system(task: &Task) -> (Mat<f64>, Mat<f64>) {
    let (nc, np, m, n) = (task.n_c(), task.n_p(), task.m(), task.n());
    let mut a = Mat::<f64>::zeros(n, n);
    for i in 0..nc {
        for j in 0..nc {
            a[(i, j)] = task.a_c[(i, j)];
        }
    }
    for i in 0..np {
        for j in 0..np {
            a[(nc + i, nc + j)] = task.a_p[(i, j)];
        }
        for k in 0..m {
            a[(nc + i, nc + np + k)] = task.b_p[(i, k)];
        }
    }
    let b = Mat::from_fn(n, m, |i, k| if i == nc + np + k { 1.0 } else { 0.0 });
    (a, b)
}

/// Regulator gains for rate weights `g`: returns $[G_x, G_u]$ ($m\times n$).
fn regulator(task: &Task, p: &Params, g: &[f64]) -> Result<Mat<f64>, OcmError> {
    let (a, b) = regulator_system(task);
    let n = task.n();
    let qy = Mat::from_fn(task.n_y(), task.n_y(), |i, j| if i == j { p.q[i] } else { 0.0 });
    let q = task.c_obs.transpose() * &qy * &task.c_obs;
    let q = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
    let r = Mat::from_fn(g.len(), g.len(), |i, j| if i == j { g[i] } else { 0.0 });
    let reg = lqr(&a, &b, &q, &r, None, Condition::Skip).map_err(la("control-rate regulator (CARE)"))?;
    Ok(reg.k)
}

fn inv_small(a: &Mat<f64>) -> Result<Mat<f64>, OcmError> {
    use faer::linalg::solvers::Solve;
    let n = a.nrows();
    let inv = a.partial_piv_lu().solve(Mat::<f64>::identity(n, n));
    if inv.col_iter().any(|c| c.iter().any(|v| !v.is_finite())) {
        return Err(OcmError::Domain {
            field: "G_u".into(),
            value: "singular".into(),
            why: "the regulator's gain on u_p is singular: no neuromotor lag".into(),
        });
    }
    Ok(inv)
}

/// Solves $g$ so that $\operatorname{diag}(G_u^{-1}) = \tau_n$: per control a secant
/// iteration on $\log g$ against $\log T_{n,kk}$ (slope ½ for a first-order lag), to a
/// relative 1e-12.
fn solve_g(task: &Task, p: &Params) -> Result<(Vec<f64>, Mat<f64>, usize), OcmError> {
    let m = task.m();
    let u0 = task.u0();
    let tn_of = |g: &[f64]| -> Result<(Mat<f64>, Mat<f64>), OcmError> {
        let k = regulator(task, p, g)?;
        let gu = Mat::from_fn(m, m, |i, j| k[(i, u0 + j)]);
        Ok((k, inv_small(&gu)?))
    };
    let mut lg: Vec<f64> = vec![0.0; m];
    let (mut k, mut tn) = tn_of(&vec![1.0; m])?;
    let mut prev: Option<(Vec<f64>, Vec<f64>)> = None;
    for it in 1..=200 {
        let f: Vec<f64> = (0..m)
            .map(|i| {
                let t = tn[(i, i)];
                if t > 0.0 { t.ln() - p.tau_n_s[i].ln() } else { f64::NAN }
            })
            .collect();
        if f.iter().any(|v| !v.is_finite()) {
            return Err(OcmError::Domain {
                field: "tau_n_s".into(),
                value: format!("{:?}", p.tau_n_s),
                why: "the regulator gives a non-positive neuromotor lag for these weights".into(),
            });
        }
        if f.iter().all(|v| v.abs() < 1e-12) {
            return Ok((lg.iter().map(|l| l.exp()).collect(), k, it));
        }
        let mut next = lg.clone();
        for i in 0..m {
            let mut slope = 0.5;
            if let Some((pl, pf)) = &prev {
                let d = lg[i] - pl[i];
                if d.abs() > 1e-14 {
                    let s = (f[i] - pf[i]) / d;
                    if s.is_finite() && s > 0.02 {
                        slope = s.min(2.0);
                    }
                }
            }
            let step = (-f[i] / slope).clamp(-4.0, 4.0);
            next[i] = lg[i] + step;
        }
        prev = Some((lg.clone(), f));
        lg = next;
        if lg.iter().any(|l| l.abs() > 150.0) {
            break;
        }
        let g: Vec<f64> = lg.iter().map(|l| l.exp()).collect();
        (k, tn) = tn_of(&g)?;
    }
    Err(OcmError::NoConvergence {
        what: "rate weight g for the neuromotor lag τ_n",
        iterations: 200,
        last_change: f64::NAN,
    })
}

/// Solves the OCM for `task` at `p` with conventions `conv`.
pub fn solve(task: &Task, p: &Params, conv: &Conventions) -> Result<Solution, OcmError> {
    task.validate()?;
    check_params(task, p)?;
    let (nc, m, n, ny) = (task.n_c(), task.m(), task.n(), task.n_y());
    let u0 = task.u0();
    let (g, gains, g_iterations) = match &conv.rate_weight {
        RateWeight::SolveForTauN => solve_g(task, p)?,
        RateWeight::Given(g) => {
            if g.len() != m || g.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(OcmError::Domain {
                    field: "g".into(),
                    value: format!("{g:?}"),
                    why: format!("needs {m} positive rate weights"),
                });
            }
            (g.clone(), regulator(task, p, g)?, 0)
        }
    };
    let gu = Mat::from_fn(m, m, |i, j| gains[(i, u0 + j)]);
    let t_n = inv_small(&gu)?;
    if (0..m).any(|i| t_n[(i, i)] <= 0.0) {
        return Err(OcmError::Domain {
            field: "g".into(),
            value: format!("{g:?}"),
            why: "the cost gives a non-positive neuromotor lag".into(),
        });
    }
    // Estimator model: the regulator system with the neuromotor rows −G_u u_p + G_u u_c.
    let (mut a_e, _) = regulator_system(task);
    for i in 0..m {
        for j in 0..m {
            a_e[(u0 + i, u0 + j)] = -gu[(i, j)];
        }
    }
    let b_e = Mat::from_fn(n, m, |i, k| if i >= u0 { gu[(i - u0, k)] } else { 0.0 });
    let gx = Mat::from_fn(m, n, |i, j| if j < u0 { gains[(i, j)] } else { 0.0 });
    let lambda = &t_n * &gx;
    // A Padé delay: one state ξ per observation, ξ̇ = (2/τ)(C̄χ − ξ), observed y_d = 2ξ − C̄χ;
    // the estimator works on [χ; ξ] with no further delay.
    let pade = conv.delay == DelayModel::Pade1 && p.tau_s > 0.0;
    let (a_e, b_e, lambda, c_est, tau_est) = if pade {
        let na = n + ny;
        let r = 2.0 / p.tau_s;
        let a = Mat::from_fn(na, na, |i, j| match (i < n, j < n) {
            (true, true) => a_e[(i, j)],
            (false, true) => r * task.c_obs[(i - n, j)],
            (false, false) if i == j => -r,
            _ => 0.0,
        });
        let b = Mat::from_fn(na, m, |i, k| if i < n { b_e[(i, k)] } else { 0.0 });
        let l = Mat::from_fn(m, na, |k, j| if j < n { lambda[(k, j)] } else { 0.0 });
        let c = Mat::from_fn(ny, na, |i, j| {
            if j < n {
                -task.c_obs[(i, j)]
            } else if j - n == i {
                2.0
            } else {
                0.0
            }
        });
        (a, b, l, c, 0.0)
    } else {
        (a_e, b_e, lambda, task.c_obs.clone(), p.tau_s)
    };
    let ne = a_e.nrows();
    let a_cl = &a_e - &b_e * &lambda;
    let e_a_tau = expm(&(&a_e * tau_est)).map_err(la("e^{Aτ}"))?;
    let rho_y: Vec<f64> = p.obs_noise_db.iter().map(|d| db_to_ratio(*d)).collect();
    let rho_u: Vec<f64> = p.motor_noise_db.iter().map(|d| db_to_ratio(*d)).collect();
    let pi = if conv.pi_factor { std::f64::consts::PI } else { 1.0 };
    // Command-noise intensity at state level.
    let wc = &task.d_c * &task.w_c * task.d_c.transpose();
    let mut v_y = vec![0.0; ny];
    let mut v_m = vec![0.0; m];
    // Start from unit signal variances.
    for i in 0..ny {
        v_y[i] = rho_y[i] * pi;
    }
    for k in 0..m {
        v_m[k] = rho_u[k] * pi;
    }
    // The process noise of the estimator model is W_e = W_c ⊕ G_u V_m G_uᵀ, linear in V_m,
    // and so is the predictor-error integral ∫₀^τ e^{As}W_e e^{Aᵀs} ds: its parts for the
    // command noise and for each motor noise are computed once (Van Loan), and each
    // iteration below combines them.
    let w_block = |vm: &[f64], with_command: bool| -> Mat<f64> {
        let vmm = Mat::from_fn(m, m, |i, j| if i == j { vm[i] } else { 0.0 });
        let wm = &gu * &vmm * gu.transpose();
        Mat::from_fn(ne, ne, |i, j| {
            if i < nc && j < nc {
                if with_command { wc[(i, j)] } else { 0.0 }
            } else if i >= u0 && j >= u0 && i < n && j < n {
                wm[(i - u0, j - u0)]
            } else {
                0.0
            }
        })
    };
    let drift_parts: Option<(Mat<f64>, Vec<Mat<f64>>)> = if tau_est > 0.0 {
        let dl = |w: &Mat<f64>| van_loan(&a_e, w, tau_est).map_err(la("predictor error integral"));
        let command = dl(&w_block(&vec![0.0; m], true))?;
        let motor = (0..m)
            .map(|k| {
                dl(&w_block(
                    &(0..m).map(|i| if i == k { 1.0 } else { 0.0 }).collect::<Vec<_>>(),
                    false,
                ))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Some((command, motor))
    } else {
        None
    };
    // The fixed point v = F(v) of the noise intensities, in x = ln v: Anderson acceleration
    // (memory ANDERSON_MEMORY, Walker & Ni 2011), restarted when the change fails to
    // shrink by 10 %; after ANDERSON_RESTARTS such failures (an oscillation, or the
    // rounding floor), the damped step for the rest of the solve (a fixed point that
    // oscillates — the K/s² task at small τ_n — is relaxed by halving the step each time
    // the change fails to shrink). Converged when no intensity changes by more than 1e-13
    // relative.
    const ANDERSON_MEMORY: usize = 4;
    const ANDERSON_RESTARTS: usize = 3;
    let mut history: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
    let mut anderson = true;
    let mut failures = 0;
    let mut change = f64::INFINITY;
    let mut last_change = f64::INFINITY;
    let mut alpha = 1.0f64;
    for it in 1..=2000 {
        let w_e = w_block(&v_m, true);
        let vy = Mat::from_fn(ny, ny, |i, j| if i == j { v_y[i] } else { 0.0 });
        let est = lqe(&a_e, &Mat::<f64>::identity(ne, ne), &c_est, &w_e, &vy, Condition::Skip)
            .map_err(la("Kalman filter on the delayed observations (CARE)"))?;
        let e_tau = match &drift_parts {
            Some((command, motor)) => {
                let mut drift = command.clone();
                for (k, d) in motor.iter().enumerate() {
                    drift += d * v_m[k];
                }
                &e_a_tau * &est.p * e_a_tau.transpose() + drift
            }
            None => est.p.clone(),
        };
        let drive = &e_a_tau * &est.l * &vy * est.l.transpose() * e_a_tau.transpose();
        let drive = Mat::from_fn(ne, ne, |i, j| 0.5 * (drive[(i, j)] + drive[(j, i)]));
        let x_hat_e = lyap(&a_cl, &drive).map_err(la("covariance of the estimate (Lyapunov)"))?;
        let x_e = &x_hat_e + &e_tau;
        // χ's block (with a Padé delay the estimator's state also holds ξ).
        let x = Mat::from_fn(n, n, |i, j| 0.5 * (x_e[(i, j)] + x_e[(j, i)]));
        let x_hat = x_hat_e.clone();
        let ey = &task.c_obs * &x * task.c_obs.transpose();
        let new_vy: Vec<f64> = (0..ny).map(|i| rho_y[i] * pi * ey[(i, i)].max(0.0)).collect();
        let new_vm: Vec<f64> = match conv.motor_reference {
            MotorReference::Commanded => {
                let uc = &lambda * &x_hat * lambda.transpose();
                (0..m).map(|k| rho_u[k] * pi * uc[(k, k)].max(0.0)).collect()
            }
            MotorReference::Control => (0..m).map(|k| rho_u[k] * pi * x[(u0 + k, u0 + k)].max(0.0)).collect(),
        };
        change = v_y
            .iter()
            .zip(&new_vy)
            .chain(v_m.iter().zip(&new_vm))
            .map(|(a, b)| (a - b).abs() / b.abs().max(f64::MIN_POSITIVE))
            .fold(0.0, f64::max);
        if new_vy.iter().chain(&new_vm).any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(OcmError::Domain {
                field: "noise".into(),
                value: format!("V_y {new_vy:?}, V_m {new_vm:?}"),
                why: "an observed variable or the commanded control has zero variance: its noise ratio cannot scale it"
                    .into(),
            });
        }
        let xk: Vec<f64> = v_y.iter().chain(&v_m).map(|v| v.ln()).collect();
        let gk: Vec<f64> = new_vy.iter().chain(&new_vm).map(|v| v.ln()).collect();
        let fk: Vec<f64> = gk.iter().zip(&xk).map(|(g, x)| g - x).collect();
        if anderson && change > 0.9 * last_change {
            failures += 1;
            history.clear();
            anderson = failures < ANDERSON_RESTARTS;
        }
        let next: Vec<f64> = if anderson && !history.is_empty() {
            // Anderson: x⁺ = x + f − (ΔX + ΔF)γ, γ = argmin ‖f − ΔF γ‖, the differences
            // between successive iterates, newest first.
            let cols = history.len();
            let dim = xk.len();
            let mut dx = Mat::<f64>::zeros(dim, cols);
            let mut df = Mat::<f64>::zeros(dim, cols);
            let mut prev = (xk.clone(), fk.clone());
            for (c, (xo, fo)) in history.iter().rev().enumerate() {
                for i in 0..dim {
                    dx[(i, c)] = prev.0[i] - xo[i];
                    df[(i, c)] = prev.1[i] - fo[i];
                }
                prev = (xo.clone(), fo.clone());
            }
            let f_col = Mat::<f64>::from_fn(dim, 1, |i, _| fk[i]);
            use faer::linalg::solvers::SolveLstsq;
            let gamma = df.qr().solve_lstsq(&f_col);
            let corr = (&dx + &df) * &gamma;
            let cand: Vec<f64> = (0..dim).map(|i| xk[i] + fk[i] - corr[(i, 0)]).collect();
            if cand.iter().all(|v| v.is_finite()) {
                cand
            } else {
                anderson = false;
                xk.iter().zip(&fk).map(|(x, f)| x + alpha * f).collect()
            }
        } else {
            // Damped in log space (halved only once Anderson has given up).
            if !anderson && failures > ANDERSON_RESTARTS && change > 0.9 * last_change {
                alpha = (alpha * 0.5).max(0.02);
            }
            if !anderson {
                failures = failures.max(ANDERSON_RESTARTS + 1);
            }
            xk.iter().zip(&fk).map(|(x, f)| x + alpha * f).collect()
        };
        if anderson {
            history.push((xk, fk));
        }
        if history.len() > ANDERSON_MEMORY {
            history.remove(0);
        }
        last_change = change;
        for (v, xn) in v_y.iter_mut().chain(v_m.iter_mut()).zip(&next) {
            *v = xn.exp();
        }
        if change < 1e-13 {
            return Ok(Solution {
                x,
                x_hat,
                e_tau,
                sigma: est.p,
                k_f: est.l,
                a_e,
                b_e,
                e_a_tau,
                lambda,
                gains,
                t_n,
                g,
                v_y,
                v_m,
                fixed_point_iterations: it,
                fixed_point_change: change,
                g_iterations,
                tau_s: tau_est,
                c_est,
                delay: if pade { DelayModel::Pade1 } else { DelayModel::Exact },
            });
        }
    }
    Err(OcmError::NoConvergence {
        what: "signal-dependent noise fixed point",
        iterations: 2000,
        last_change: change,
    })
}

/// The stationarity identities a covariance must obey whatever the operator does:
/// for the states whose derivatives are known ($y_c$ and $x$, not $u_p$),
/// $(A_S X + XA_S^\mathsf{T} + W_S)_{ij} = 0$, with $A_S$ the rows of the known dynamics.
/// Returns `(i, j, residual)` for $i \le j$ in that set.
pub fn stationarity_identities(task: &Task, x: &Mat<f64>) -> Vec<(usize, usize, f64)> {
    let (a, _) = regulator_system(task);
    let u0 = task.u0();
    let wc = &task.d_c * &task.w_c * task.d_c.transpose();
    let ax = &a * x;
    let mut out = Vec::new();
    for i in 0..u0 {
        for j in i..u0 {
            let mut r = ax[(i, j)] + ax[(j, i)];
            if i < task.n_c() && j < task.n_c() {
                r += wc[(i, j)];
            }
            out.push((i, j, r));
        }
    }
    out
}
