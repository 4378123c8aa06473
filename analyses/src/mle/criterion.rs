//! The negative log likelihood of a record and its exact gradient.
//!
//! # Without the filter (output error, Section 5)
//! The model's response $\hat y_k(\alpha)$ to the recorded input from rest, residuals
//! $e_k = y_k - \hat y_k$ and
//! $$I(\alpha) = \tfrac12\log\det R_d + \frac1{2N}\sum_k e_k^TR_d^{-1}e_k .$$
//! The gradient is exact: the sensitivities $\psi_k = \partial\hat y_k/\partial\alpha$ come
//! from per-mode sensitivity filters — the exactly sampled (ZOH) system
//! $[\dot q;\ \dot\xi_0;\ \dot\xi_1] = [F, 0, 0;\ \partial_{a_0}F, F, 0;\ \partial_{a_1}F, 0, F]
//! [q; \xi_0; \xi_1] + [g; 0; 0]\,d$ gives $\partial A/\partial a$ and $\partial B/\partial a$
//! of the sampled mode without differencing, and the response $z_{il}$ to input $l$ alone
//! gives $\partial\hat y/\partial b_{il}$. The Hessian is the one the report's Newton–Raphson
//! (5-29) uses, $\frac1N\sum_k\psi_k^TR_d^{-1}\psi_k$ (the expected Hessian (5-22) at the
//! minimum; its inverse over $N$ is the parameter covariance). Every $\psi$ column is
//! a channel vector times a scalar signal, so the sums reduce to the Gram matrix of the
//! scalar signals (one matrix product), whatever the number of outputs.
//!
//! # With the steady-state Kalman filter (innovations, Section 4, (4-6)..(4-7)′)
//! Innovations $e_k = y_k - C\hat x_k - Du_k$ of the model's predictor
//! $\hat x_{k+1} = A\hat x_k + Bu_k + Le_k$, and
//! $$I(\alpha) = \tfrac12\log\det S + \frac1{2N}\sum_k e_k^TS^{-1}e_k\quad(4\text{-}6b)$$
//! with $S$, $L$ of the filter for the assumed $W_d$, $R_d$ (process noise at the
//! actuators). The gradient includes the filter's dependence on $\alpha$: differentiating
//! the Riccati equation in its Joseph form (stationary in $L$ at the optimum),
//! $$\partial P = \bar A\,\partial P\,\bar A^T + (\partial A - L\,\partial C)P\bar A^T
//! \;+\; \bar AP(\partial A - L\,\partial C)^T + \partial B\,W_dB^T + BW_d\,\partial B^T,\quad \bar A = A - LC,$$
//! one Stein equation per parameter, then $\partial S$, $\partial L$ and the innovation
//! sensitivities $\partial e_k$ by recursion. Hessian:
//! $\frac1N\sum\partial e^TS^{-1}\partial e + \tfrac12\operatorname{tr}(S^{-1}\partial S\,S^{-1}\partial S)$.

use super::MleError;
use super::experiment::{Experiment, sensed};
use super::layout::{Layout, ModeValues, Slot};
use crate::ident::Structure;
use crate::ident::exact::Evaluation;
use crate::ident::minimize::Criterion;
use crate::linalg::lyapunov::dlyap;
use crate::linalg::riccati::Condition;
use crate::lti::discretize::zoh;
use crate::lti::lqg::kalman_steady;
use crate::model::OutputKind;
use faer::Mat;
use faer::linalg::solvers::DenseSolveCore;

/// The filter of the likelihood.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Filter {
    /// No filter: output error (the report's Section 5 simplification).
    None,
    /// Kalman filter assuming white process noise of intensity `w0` at the actuators
    /// ($W_d = (w_0/T)I$): the steady-state filter, or with `from_rest` the time-varying
    /// filter from the known rest state until it reaches the steady state (the exact
    /// likelihood of a record that starts at rest, as simulated records do).
    Kalman {
        /// Process-noise intensity the filter assumes.
        w0: f64,
        /// Start from $\hat x_0 = 0$, $P_0 = 0$ (the record starts at rest).
        from_rest: bool,
    },
}

/// One sampled mode with its $a$-sensitivities: $A$, $B$ (unit modal force) and
/// $\partial A/\partial a_j$, $\partial B/\partial a_j$.
#[derive(Debug, Clone, Copy)]
pub struct SampledMode {
    /// $A$.
    pub a: [[f64; 2]; 2],
    /// $B$.
    pub b: [f64; 2],
    /// $\partial A/\partial a_0$, $\partial A/\partial a_1$.
    pub da: [[[f64; 2]; 2]; 2],
    /// $\partial B/\partial a_0$, $\partial B/\partial a_1$.
    pub db: [[f64; 2]; 2],
}

/// Samples $\ddot q + a_1\dot q + a_0q = d$ at $T$ with its exact $a$-derivatives.
pub fn sample_with_sensitivities(a0: f64, a1: f64, t: f64) -> Result<SampledMode, MleError> {
    let mut f = Mat::<f64>::zeros(6, 6);
    for blk in 0..3 {
        f[(2 * blk, 2 * blk + 1)] = 1.0;
        f[(2 * blk + 1, 2 * blk)] = -a0;
        f[(2 * blk + 1, 2 * blk + 1)] = -a1;
    }
    // ∂F/∂a0 = [[0,0],[-1,0]], ∂F/∂a1 = [[0,0],[0,-1]] feed q into ξ0, ξ1.
    f[(3, 0)] = -1.0;
    f[(5, 1)] = -1.0;
    let mut g = Mat::<f64>::zeros(6, 1);
    g[(1, 0)] = 1.0;
    let (ad, bd) = zoh(&f, &g, t)?;
    let blk = |r: usize| [[ad[(r, 0)], ad[(r, 1)]], [ad[(r + 1, 0)], ad[(r + 1, 1)]]];
    Ok(SampledMode {
        a: blk(0),
        b: [bd[(0, 0)], bd[(1, 0)]],
        da: [blk(2), blk(4)],
        db: [[bd[(2, 0)], bd[(3, 0)]], [bd[(4, 0)], bd[(5, 0)]]],
    })
}

/// `e[k, j] -= c[j] · h[k]` for the row-major `e` with `no` columns (unrolled for the
/// usual channel counts; the same operations in the same order either way).
fn subtract_outer(e: &mut [f64], h: &[f64], c: &[f64], no: usize) {
    fn fixed<const N: usize>(e: &mut [f64], h: &[f64], c: &[f64]) {
        let c: [f64; N] = std::array::from_fn(|j| c[j]);
        for (row, hk) in e.chunks_exact_mut(N).zip(h) {
            for j in 0..N {
                row[j] -= c[j] * hk;
            }
        }
    }
    match no {
        1 => fixed::<1>(e, h, c),
        2 => fixed::<2>(e, h, c),
        3 => fixed::<3>(e, h, c),
        4 => fixed::<4>(e, h, c),
        6 => fixed::<6>(e, h, c),
        _ => {
            for (row, hk) in e.chunks_exact_mut(no).zip(h) {
                for (r, cj) in row.iter_mut().zip(c) {
                    *r -= cj * hk;
                }
            }
        }
    }
}

#[inline]
fn step(a: &[[f64; 2]; 2], x: [f64; 2]) -> [f64; 2] {
    [a[0][0] * x[0] + a[0][1] * x[1], a[1][0] * x[0] + a[1][1] * x[1]]
}

/// The likelihood of a record under an identification model.
#[derive(Debug, Clone)]
pub struct DataCriterion<'a> {
    /// The parameterisation.
    pub layout: Layout,
    exp: &'a Experiment,
    /// Diagonal of $R_d$ (per-sample measurement-noise variances).
    pub r_d: Vec<f64>,
    /// The filter.
    pub filter: Filter,
    /// Misfit factor of the stopping rules (≥ 1): steps are measured in standard
    /// deviations of a residual this many times $R_d$ (see [`Criterion::scale`]).
    pub misfit_factor: f64,
    /// The output-error residual at the last point [`DataCriterion::value_at`] or
    /// [`Criterion::partial`] computed: Step 1 of the two-step procedure asks for the
    /// value and then the partial derivative at the same point, and the partial then
    /// needs only the sensitivity of its own parameter (one mode) against that residual.
    last: LastAt<std::sync::Arc<Vec<f64>>>,
    /// The recent responses of single modes.
    responses: ModeResponses,
    /// The signal matrix of the output-error evaluation, kept for the next one.
    signals: SignalBuffer,
    /// The last full evaluation and the last value, by point and $R_d$: the two-step
    /// procedure asks for both again at the point it stops at (its final Hessian, the
    /// polish's start).
    last_eval: LastAt<DataEvaluation>,
    last_value: LastAt<f64>,
}

/// A result at one point (the bits of $\alpha$ and $R_d$); cleared by `clone`.
#[derive(Debug)]
struct LastAt<T>(std::sync::Mutex<Option<Keyed<T>>>);

impl<T> Default for LastAt<T> {
    fn default() -> Self {
        LastAt(std::sync::Mutex::new(None))
    }
}

impl<T> Clone for LastAt<T> {
    fn clone(&self) -> Self {
        LastAt::default()
    }
}

impl<T: Clone> LastAt<T> {
    fn get_or(&self, key: Vec<u64>, f: impl FnOnce() -> Result<T, MleError>) -> Result<T, MleError> {
        if let Some((k, v)) = self.0.lock().unwrap_or_else(|p| p.into_inner()).as_ref()
            && *k == key
        {
            return Ok(v.clone());
        }
        let v = f()?;
        *self.0.lock().unwrap_or_else(|p| p.into_inner()) = Some((key, v.clone()));
        Ok(v)
    }
}

/// See [`DataCriterion::signals`]: the signal matrix and the per-mode signal columns.
#[derive(Debug, Default)]
struct SignalBuffer(std::sync::Mutex<Option<Signals>>);

/// The signal matrix and the signal columns of one mode.
type Signals = (Mat<f64>, Vec<Vec<f64>>);

impl Clone for SignalBuffer {
    fn clone(&self) -> Self {
        SignalBuffer::default()
    }
}

/// Responses $h_k$ of single modes to the recorded input (before the output vector $c_k$),
/// by the mode's $(a_0, a_1, b)$: most steps of the two-step procedure move one mode, and
/// the residual $y - \sum_k c_kh_k$ then needs only that mode's recursion. The residual is
/// summed in the same order as without the cache, so it is the same to the last bit.
/// Kept only while the responses of every mode twice over fit in [`RESPONSE_CACHE_VALUES`].
#[derive(Debug, Default)]
struct ModeResponses(std::sync::Mutex<Vec<Keyed<std::sync::Arc<Vec<f64>>>>>);

/// A value by the bits of what it was computed from.
type Keyed<T> = (Vec<u64>, T);

impl Clone for ModeResponses {
    fn clone(&self) -> Self {
        ModeResponses::default()
    }
}

/// The most samples × modes the response cache holds (128 MB of `f64`).
const RESPONSE_CACHE_VALUES: usize = 16 << 20;

fn bits(alpha: &[f64]) -> Vec<u64> {
    alpha.iter().map(|x| x.to_bits()).collect()
}

/// A value, gradient and Hessian with the residual statistics of the point.
#[derive(Debug, Clone)]
pub struct DataEvaluation {
    /// $I$, $\nabla I$, $\nabla^2I$ (Gauss–Newton form).
    pub ev: Evaluation,
    /// Residual variance per output, $\frac1N\sum e_{kj}^2$.
    pub residual_var: Vec<f64>,
}

impl<'a> DataCriterion<'a> {
    /// Sets up the criterion; `r_d` holds one variance per output.
    pub fn new(layout: Layout, exp: &'a Experiment, r_d: Vec<f64>, filter: Filter) -> Result<Self, MleError> {
        if layout.n_in != exp.n_in || layout.n_out != exp.n_out {
            return Err(MleError::InvalidModel(format!(
                "the identification model has {} inputs and {} outputs, the record {} and {}",
                layout.n_in, layout.n_out, exp.n_in, exp.n_out
            )));
        }
        if r_d.len() != exp.n_out || r_d.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
            return Err(MleError::option(
                "r0",
                r_d.first().copied().unwrap_or(0.0),
                "the measurement-noise variance must be finite and > 0",
            ));
        }
        if let Filter::Kalman { w0, .. } = filter
            && !(w0.is_finite() && w0 >= 0.0)
        {
            return Err(MleError::option("w0", w0, "must be finite and ≥ 0"));
        }
        if matches!(filter, Filter::Kalman { .. })
            && exp.output != OutputKind::Position
            && let Some(m) = layout.base.iter().find(|m| m.a0 == 0.0 && m.a1 == 0.0)
        {
            return Err(MleError::InvalidModel(format!(
                "mode {}: a rigid-body mode seen at {} level has an unobservable position, so the steady-state Kalman filter does not exist; identify it without the filter (--filter none) or from position measurements",
                m.id,
                match exp.output {
                    OutputKind::Rate => "rate",
                    _ => "acceleration",
                }
            )));
        }
        Ok(DataCriterion {
            layout,
            exp,
            r_d,
            filter,
            misfit_factor: 1.0,
            last: LastAt::default(),
            responses: ModeResponses::default(),
            signals: SignalBuffer::default(),
            last_eval: LastAt::default(),
            last_value: LastAt::default(),
        })
    }

    /// The record.
    pub fn experiment(&self) -> &Experiment {
        self.exp
    }

    fn n(&self) -> usize {
        self.exp.n_samples()
    }

    fn log_det_r(&self) -> f64 {
        self.r_d.iter().map(|r| r.ln()).sum::<f64>() * 0.5
    }

    /// Residuals of the model at `alpha` (output error or innovations), row-major.
    pub fn residuals(&self, alpha: &[f64]) -> Result<Vec<f64>, MleError> {
        let v = self.layout.values(alpha);
        match self.filter {
            Filter::None => self.oe_residuals(&v),
            Filter::Kalman { .. } => Ok(self.kalman(alpha, false)?.1),
        }
    }

    fn oe_residuals(&self, v: &[ModeValues]) -> Result<Vec<f64>, MleError> {
        self.oe_residuals_from(&self.exp.y, v)
    }

    /// The response $h$ of mode `m` alone (the sensor's reading of its state, before $c$).
    fn mode_response(&self, m: &ModeValues) -> Result<Vec<f64>, MleError> {
        let (n, ni) = (self.n(), self.exp.n_in);
        let kind = self.exp.output;
        let s = sample_with_sensitivities(m.a0, m.a1, self.exp.sample_time_s)?;
        let mut h = Vec::with_capacity(n);
        let mut q = [0.0; 2];
        for k in 0..n {
            let uk = &self.exp.u[k * ni..(k + 1) * ni];
            let d: f64 = m.b.iter().zip(uk).map(|(b, u)| b * u).sum();
            h.push(sensed(kind, m.a0, m.a1, q, d));
            let aq = step(&s.a, q);
            q = [aq[0] + s.b[0] * d, aq[1] + s.b[1] * d];
        }
        Ok(h)
    }

    /// `y0` minus the response of the modes `v`.
    fn oe_residuals_from(&self, y0: &[f64], v: &[ModeValues]) -> Result<Vec<f64>, MleError> {
        let (n, no) = (self.n(), self.exp.n_out);
        let cache = n.saturating_mul(2 * v.len()) <= RESPONSE_CACHE_VALUES;
        let mut e = y0.to_vec();
        for m in v {
            let h = if cache {
                let key: Vec<u64> = [m.a0, m.a1].iter().chain(&m.b).map(|x| x.to_bits()).collect();
                let hit = {
                    // Least recently used out: a hit moves to the end.
                    let mut memo = self.responses.0.lock().unwrap_or_else(|p| p.into_inner());
                    memo.iter().position(|(k, _)| *k == key).map(|i| {
                        let x = memo.remove(i);
                        let h = x.1.clone();
                        memo.push(x);
                        h
                    })
                };
                match hit {
                    Some(h) => h,
                    None => {
                        let h = std::sync::Arc::new(self.mode_response(m)?);
                        let mut memo = self.responses.0.lock().unwrap_or_else(|p| p.into_inner());
                        if memo.len() >= 2 * v.len() {
                            memo.remove(0);
                        }
                        memo.push((key, h.clone()));
                        h
                    }
                }
            } else {
                std::sync::Arc::new(self.mode_response(m)?)
            };
            subtract_outer(&mut e, &h, &m.c, no);
        }
        Ok(e)
    }

    /// The output-error residual at `alpha` (row-major), kept in `last` when it is
    /// the last point asked for.
    fn oe_residual_at(&self, alpha: &[f64]) -> Result<std::sync::Arc<Vec<f64>>, MleError> {
        self.last.get_or(bits(alpha), || {
            Ok(std::sync::Arc::new(self.oe_residuals(&self.layout.values(alpha))?))
        })
    }

    /// $\partial I/\partial\alpha_p$ and $\partial^2I/\partial\alpha_p^2$ (Gauss–Newton) of the
    /// output-error criterion: the sensitivity signal of parameter `p` alone (one mode's
    /// recursion) against the residual at `alpha` — the same sums as the column of
    /// [`Self::oe_evaluate`]'s gradient and Hessian diagonal, without the other modes'
    /// sensitivities.
    fn oe_partial(&self, alpha: &[f64], p: usize) -> Result<(f64, f64), MleError> {
        let e = self.oe_residual_at(alpha)?;
        let lay = &self.layout;
        let v = lay.values(alpha);
        let (n, ni, no) = (self.n(), self.exp.n_in, self.exp.n_out);
        let kind = self.exp.output;
        let accel = kind == OutputKind::Acceleration;
        let rinv: Vec<f64> = self.r_d.iter().map(|r| 1.0 / r).collect();
        let slot = lay.slots[p];
        let k = match slot {
            Slot::A0(k) | Slot::A1(k) | Slot::B(k, _) | Slot::C(k, _) => k,
        };
        let m = &v[k];
        let s = sample_with_sensitivities(m.a0, m.a1, self.exp.sample_time_s)?;
        // The channel vectors of the signal (ψ = signal · channel) and, for ILAS b, of the
        // mode's response (ψ also moves c = b).
        let unit = |j: usize| (0..no).map(|q| if q == j { 1.0 } else { 0.0 }).collect::<Vec<f64>>();
        let (chan, second): (Vec<f64>, Option<Vec<f64>>) = match slot {
            Slot::A0(_) | Slot::A1(_) => (m.c.clone(), None),
            Slot::B(_, l) => (m.c.clone(), (lay.structure == Structure::Ilas).then(|| unit(l))),
            Slot::C(_, j) => (unit(j), None),
        };
        let wdot = |a: &[f64], b: &[f64]| a.iter().zip(b).zip(&rinv).map(|((x, y), w)| x * y * w).sum::<f64>();
        let (mut q, mut x) = ([0.0; 2], [0.0; 2]);
        // Σψe/R per channel vector, Σ signal², Σ signal·response, Σ response².
        let (mut g1, mut g2, mut ss, mut sh, mut hh) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            let uk = &self.exp.u[i * ni..(i + 1) * ni];
            let ei = &e[i * no..(i + 1) * no];
            let d: f64 = m.b.iter().zip(uk).map(|(b, u)| b * u).sum();
            let h = sensed(kind, m.a0, m.a1, q, d);
            let sig = match slot {
                Slot::A0(_) | Slot::A1(_) => {
                    let j = usize::from(matches!(slot, Slot::A1(_)));
                    let y = sensed(kind, m.a0, m.a1, x, 0.0) - if accel { q[j] } else { 0.0 };
                    let (ax, ajq) = (step(&s.a, x), step(&s.da[j], q));
                    x = [ax[0] + ajq[0] + s.db[j][0] * d, ax[1] + ajq[1] + s.db[j][1] * d];
                    y
                }
                Slot::B(_, l) => {
                    let y = sensed(kind, m.a0, m.a1, x, uk[l]);
                    let ax = step(&s.a, x);
                    x = [ax[0] + s.b[0] * uk[l], ax[1] + s.b[1] * uk[l]];
                    y
                }
                Slot::C(..) => h,
            };
            let aq = step(&s.a, q);
            q = [aq[0] + s.b[0] * d, aq[1] + s.b[1] * d];
            g1 += sig * wdot(&chan, ei);
            ss += sig * sig;
            if let Some(c2) = &second {
                g2 += h * wdot(c2, ei);
                sh += sig * h;
                hh += h * h;
            }
        }
        let nf = n as f64;
        let mut grad = g1;
        let mut curv = wdot(&chan, &chan) * ss;
        if let Some(c2) = &second {
            grad += g2;
            curv += 2.0 * wdot(&chan, c2) * sh + wdot(c2, c2) * hh;
        }
        Ok((-grad / nf, curv / nf))
    }

    fn weighted_mean_square(&self, e: &[f64], w: &[f64]) -> f64 {
        let no = self.exp.n_out;
        let mut acc = 0.0;
        for row in e.chunks_exact(no) {
            for (x, wj) in row.iter().zip(w) {
                acc += x * x * wj;
            }
        }
        acc / self.n() as f64
    }

    /// Value, gradient, Gauss–Newton Hessian and residual variances at `alpha`.
    pub fn evaluate_full(&self, alpha: &[f64]) -> Result<DataEvaluation, MleError> {
        self.last_eval.get_or(self.point_key(alpha), || match self.filter {
            Filter::None => self.oe_evaluate(alpha),
            Filter::Kalman { .. } => self.kalman(alpha, true).map(|x| x.0),
        })
    }

    /// The bits of `alpha` and $R_d$ (the caches' key).
    fn point_key(&self, alpha: &[f64]) -> Vec<u64> {
        alpha.iter().chain(&self.r_d).map(|x| x.to_bits()).collect()
    }

    fn oe_evaluate(&self, alpha: &[f64]) -> Result<DataEvaluation, MleError> {
        let lay = &self.layout;
        let v = lay.values(alpha);
        let (n, ni, no) = (self.n(), self.exp.n_in, self.exp.n_out);
        let t = self.exp.sample_time_s;
        let kind = self.exp.output;
        let ilas = lay.structure == Structure::Ilas;
        // Signals needed per mode: s0 always; sa0/sa1 if free; sb_l if a b of the mode is free.
        let nm = v.len();
        let mut need_a = vec![[false; 2]; nm];
        let mut need_b = vec![false; nm];
        for s in &lay.slots {
            match *s {
                Slot::A0(k) => need_a[k][0] = true,
                Slot::A1(k) => need_a[k][1] = true,
                Slot::B(k, _) => need_b[k] = true,
                Slot::C(..) => {}
            }
        }
        // Column index of each signal.
        let mut idx_s0 = vec![0; nm];
        let mut idx_a = vec![[usize::MAX; 2]; nm];
        let mut idx_b = vec![usize::MAX; nm];
        let mut ns = 0;
        for k in 0..nm {
            idx_s0[k] = ns;
            ns += 1;
            for j in 0..2 {
                if need_a[k][j] {
                    idx_a[k][j] = ns;
                    ns += 1;
                }
            }
            if need_b[k] {
                idx_b[k] = ns;
                ns += ni;
            }
        }
        // The signal matrix of the last evaluation of this size is reused (every column
        // is written below): a fresh 60 000 × 60 one costs more in page faults and zeroing
        // than the Gram matrix does in flops.
        let (mut sig, mut cols) = {
            let mut buf = self.signals.0.lock().unwrap_or_else(|p| p.into_inner());
            match buf.take() {
                Some((m, c)) if m.nrows() == n && m.ncols() == ns => (m, c),
                _ => (Mat::<f64>::zeros(n, ns), Vec::new()),
            }
        };
        // The residual row-major (as the value's), the signals of one mode at a time in
        // plain columns, copied into `sig` for the Gram matrix.
        let mut e = self.exp.y.clone();
        for (k, m) in v.iter().enumerate() {
            let s = sample_with_sensitivities(m.a0, m.a1, t)?;
            let nb = if need_b[k] { ni } else { 0 };
            let ncols = 1 + usize::from(need_a[k][0]) + usize::from(need_a[k][1]) + nb;
            cols.resize_with(ncols, Vec::new);
            for c in cols.iter_mut() {
                c.clear();
                c.resize(n, 0.0);
            }
            let (c0, rest) = cols.split_at_mut(1);
            let (ca, cb) = rest.split_at_mut(ncols - 1 - nb);
            let c0 = &mut c0[0];
            let (mut q, mut x0, mut x1) = ([0.0; 2], [0.0; 2], [0.0; 2]);
            let mut z = vec![[0.0f64; 2]; nb];
            let accel = kind == OutputKind::Acceleration;
            for i in 0..n {
                let uk = &self.exp.u[i * ni..(i + 1) * ni];
                let d: f64 = m.b.iter().zip(uk).map(|(b, u)| b * u).sum();
                let h = sensed(kind, m.a0, m.a1, q, d);
                c0[i] = h;
                for (r, c) in e[i * no..(i + 1) * no].iter_mut().zip(&m.c) {
                    *r -= c * h;
                }
                let mut a = 0;
                if need_a[k][0] {
                    ca[a][i] = sensed(kind, m.a0, m.a1, x0, 0.0) - if accel { q[0] } else { 0.0 };
                    a += 1;
                }
                if need_a[k][1] {
                    ca[a][i] = sensed(kind, m.a0, m.a1, x1, 0.0) - if accel { q[1] } else { 0.0 };
                }
                for (l, zl) in z.iter_mut().enumerate() {
                    cb[l][i] = sensed(kind, m.a0, m.a1, *zl, uk[l]);
                    let az = step(&s.a, *zl);
                    *zl = [az[0] + s.b[0] * uk[l], az[1] + s.b[1] * uk[l]];
                }
                let (aq, a0q, a1q) = (step(&s.a, q), step(&s.da[0], q), step(&s.da[1], q));
                let (ax0, ax1) = (step(&s.a, x0), step(&s.a, x1));
                x0 = [ax0[0] + a0q[0] + s.db[0][0] * d, ax0[1] + a0q[1] + s.db[0][1] * d];
                x1 = [ax1[0] + a1q[0] + s.db[1][0] * d, ax1[1] + a1q[1] + s.db[1][1] * d];
                q = [aq[0] + s.b[0] * d, aq[1] + s.b[1] * d];
            }
            let mut put = |at: usize, c: &[f64]| sig.col_mut(at).copy_from(faer::ColRef::from_slice(c));
            put(idx_s0[k], c0);
            let mut a = 0;
            for j in 0..2 {
                if need_a[k][j] {
                    put(idx_a[k][j], &ca[a]);
                    a += 1;
                }
            }
            for (l, c) in cb.iter().enumerate() {
                put(idx_b[k] + l, c);
            }
        }
        let e = faer::MatRef::from_row_major_slice(&e, n, no).to_owned();
        let gram = sig.transpose() * &sig;
        let cross = sig.transpose() * &e;
        *self.signals.0.lock().unwrap_or_else(|p| p.into_inner()) = Some((sig, cols));
        let rinv: Vec<f64> = self.r_d.iter().map(|r| 1.0 / r).collect();
        // ψ columns: (signal, channel vector).
        let unit = |j: usize| (0..no).map(|m| if m == j { 1.0 } else { 0.0 }).collect::<Vec<f64>>();
        let cols: Vec<Vec<(usize, Vec<f64>)>> = lay
            .slots
            .iter()
            .map(|s| match *s {
                Slot::A0(k) => vec![(idx_a[k][0], v[k].c.clone())],
                Slot::A1(k) => vec![(idx_a[k][1], v[k].c.clone())],
                Slot::B(k, l) => {
                    let mut c = vec![(idx_b[k] + l, v[k].c.clone())];
                    if ilas {
                        c.push((idx_s0[k], unit(l)));
                    }
                    c
                }
                Slot::C(k, j) => vec![(idx_s0[k], unit(j))],
            })
            .collect();
        let np = cols.len();
        let nf = n as f64;
        let wdot = |a: &[f64], b: &[f64]| a.iter().zip(b).zip(&rinv).map(|((x, y), w)| x * y * w).sum::<f64>();
        let mut h = Mat::<f64>::zeros(np, np);
        for p in 0..np {
            for q in p..np {
                let mut acc = 0.0;
                for (tp, vp) in &cols[p] {
                    for (tq, vq) in &cols[q] {
                        acc += wdot(vp, vq) * gram[(*tp, *tq)];
                    }
                }
                h[(p, q)] = acc / nf;
                h[(q, p)] = acc / nf;
            }
        }
        let gradient: Vec<f64> = cols
            .iter()
            .map(|c| {
                -c.iter()
                    .map(|(t, vv)| (0..no).map(|j| vv[j] * rinv[j] * cross[(*t, j)]).sum::<f64>())
                    .sum::<f64>()
                    / nf
            })
            .collect();
        let residual_var: Vec<f64> = (0..no)
            .map(|j| (0..n).map(|i| e[(i, j)].powi(2)).sum::<f64>() / nf)
            .collect();
        let value = self.log_det_r() + 0.5 * residual_var.iter().zip(&rinv).map(|(a, b)| a * b).sum::<f64>();
        Ok(DataEvaluation {
            ev: Evaluation {
                value,
                gradient,
                hessian: Some(h),
            },
            residual_var,
        })
    }

    /// The dense state-space model at `v` and the derivative of (A, B, C, D) per free slot.
    #[allow(clippy::type_complexity)]
    fn dense(&self, v: &[ModeValues]) -> Result<([Mat<f64>; 4], Vec<[Mat<f64>; 4]>), MleError> {
        let lay = &self.layout;
        let (ni, no, nm) = (lay.n_in, lay.n_out, v.len());
        let ns = 2 * nm;
        let t = self.exp.sample_time_s;
        let kind = self.exp.output;
        let hrow = |m: &ModeValues| match kind {
            OutputKind::Position => [1.0, 0.0],
            OutputKind::Rate => [0.0, 1.0],
            OutputKind::Acceleration => [-m.a0, -m.a1],
        };
        let accel = kind == OutputKind::Acceleration;
        let mut a = Mat::<f64>::zeros(ns, ns);
        let mut b = Mat::<f64>::zeros(ns, ni);
        let mut c = Mat::<f64>::zeros(no, ns);
        let mut d = Mat::<f64>::zeros(no, ni);
        let mut sm = Vec::with_capacity(nm);
        for (k, m) in v.iter().enumerate() {
            let s = sample_with_sensitivities(m.a0, m.a1, t)?;
            let hr = hrow(m);
            for i in 0..2 {
                for j in 0..2 {
                    a[(2 * k + i, 2 * k + j)] = s.a[i][j];
                }
                for l in 0..ni {
                    b[(2 * k + i, l)] = s.b[i] * m.b[l];
                }
                for r in 0..no {
                    c[(r, 2 * k + i)] = m.c[r] * hr[i];
                }
            }
            if accel {
                for r in 0..no {
                    for l in 0..ni {
                        d[(r, l)] += m.c[r] * m.b[l];
                    }
                }
            }
            sm.push(s);
        }
        let ilas = lay.structure == Structure::Ilas;
        let derivs = lay
            .slots
            .iter()
            .map(|s| {
                let mut da = Mat::<f64>::zeros(ns, ns);
                let mut db = Mat::<f64>::zeros(ns, ni);
                let mut dc = Mat::<f64>::zeros(no, ns);
                let mut dd = Mat::<f64>::zeros(no, ni);
                match *s {
                    Slot::A0(k) | Slot::A1(k) => {
                        let j = usize::from(matches!(s, Slot::A1(_)));
                        let m = &v[k];
                        for r in 0..2 {
                            for cc in 0..2 {
                                da[(2 * k + r, 2 * k + cc)] = sm[k].da[j][r][cc];
                            }
                            for l in 0..ni {
                                db[(2 * k + r, l)] = sm[k].db[j][r] * m.b[l];
                            }
                        }
                        if accel {
                            for r in 0..no {
                                dc[(r, 2 * k + j)] = -m.c[r];
                            }
                        }
                    }
                    Slot::B(k, l) => {
                        let m = &v[k];
                        for r in 0..2 {
                            db[(2 * k + r, l)] = sm[k].b[r];
                        }
                        if accel {
                            for r in 0..no {
                                dd[(r, l)] += m.c[r];
                            }
                        }
                        if ilas {
                            let hr = hrow(m);
                            for i in 0..2 {
                                dc[(l, 2 * k + i)] = hr[i];
                            }
                            if accel {
                                for ll in 0..ni {
                                    dd[(l, ll)] += m.b[ll];
                                }
                            }
                        }
                    }
                    Slot::C(k, j) => {
                        let m = &v[k];
                        let hr = hrow(m);
                        for i in 0..2 {
                            dc[(j, 2 * k + i)] = hr[i];
                        }
                        if accel {
                            for l in 0..ni {
                                dd[(j, l)] += m.b[l];
                            }
                        }
                    }
                }
                [da, db, dc, dd]
            })
            .collect();
        Ok(([a, b, c, d], derivs))
    }

    /// The Kalman-filter likelihood (value only, or with gradient and Hessian) and the
    /// innovations.
    ///
    /// With `from_rest` the filter starts from the record's known rest state ($\hat x_0 =
    /// 0$, $P_0 = 0$) and is time-varying,
    /// $S_k = CP_kC^T + R_d$, $L_k = AP_kC^TS_k^{-1}$,
    /// $P_{k+1} = AP_kA^T + BW_dB^T - L_kS_kL_k^T$, with the derivatives $\partial P_k$,
    /// $\partial S_k$, $\partial L_k$ carried alongside, until $P_k$ and every
    /// $\partial P_k$ equal the steady state's to $10^{-12}$ relative; from there on it is
    /// the steady-state filter (the report's (4-6)..(4-12)). This is the exact likelihood of
    /// a record that starts at rest. Without it the steady-state filter runs from the first
    /// sample, which under-weights the start of such a record (its innovations are divided
    /// by $S$, larger than their variance until the covariance has grown) and corrects the
    /// state there with the steady-state gain.
    fn kalman(&self, alpha: &[f64], derivatives: bool) -> Result<(DataEvaluation, Vec<f64>), MleError> {
        let Filter::Kalman { w0, from_rest } = self.filter else {
            unreachable!("kalman() with the output-error criterion")
        };
        let v = self.layout.values(alpha);
        let ([a, b, c, d], derivs) = self.dense(&v)?;
        let (n, ni, no, ns) = (self.n(), self.exp.n_in, self.exp.n_out, a.nrows());
        let t = self.exp.sample_time_s;
        let wd = Mat::<f64>::identity(ni, ni) * (w0 / t);
        let rd = Mat::<f64>::from_fn(no, no, |i, j| if i == j { self.r_d[i] } else { 0.0 });
        let kf = kalman_steady(&a, &b, &c, &wd, &rd, Condition::Skip)?;
        let (p, s, l, abar) = (&kf.sigma, &kf.s, &kf.predictor_gain, &kf.closed_loop);
        let not_pd = || MleError::InvalidModel("the innovation covariance S is not positive definite".into());
        let llt = s.llt(faer::Side::Lower).map_err(|_| not_pd())?;
        let sinv = llt.inverse();
        let log_det: f64 = (0..no).map(|i| llt.L()[(i, i)].ln()).sum();
        let np = if derivatives { derivs.len() } else { 0 };
        // Filter derivatives (steady state).
        let mut ds = Vec::with_capacity(np);
        let mut dl = Vec::with_capacity(np);
        let mut dps = Vec::with_capacity(np);
        for [da, db, dc, _] in derivs.iter().take(np) {
            let dabar = da - l * dc;
            let m = &dabar * p * abar.transpose()
                + abar * p * dabar.transpose()
                + db * &wd * b.transpose()
                + &b * &wd * db.transpose();
            let dp = dlyap(abar, &m)?;
            let dsp = dc * p * c.transpose() + &c * &dp * c.transpose() + &c * p * dc.transpose();
            let dlp = (da * p * c.transpose() + &a * &dp * c.transpose() + &a * p * dc.transpose() - l * &dsp) * &sinv;
            ds.push(dsp);
            dl.push(dlp);
            dps.push(dp);
        }
        let tr = |m: &Mat<f64>| (0..m.nrows()).map(|i| m[(i, i)]).sum::<f64>();
        // Time-varying start (from rest): P_k, ∂P_k (row-major buffers) and the sums of its
        // steps; the gains of the current step in row-major form either way.
        let mut tv = from_rest.then(|| TvFilter::new(&a, &b, &c, &derivs[..np], w0 / t, &self.r_d));
        let (p_ss, dp_ss): (Vec<f64>, Vec<Vec<f64>>) = (row_major(p), dps.iter().map(row_major).collect());
        let steady = Gains {
            l: row_major(l),
            sinv: row_major(&sinv),
            dl: dl.iter().map(row_major).collect(),
            ds: ds.iter().map(row_major).collect(),
            sds: ds.iter().map(|x| row_major(&(&sinv * x))).collect(),
            log_det_half: log_det,
        };
        // The model and its derivatives row-major: the per-sample loop reads them by slices
        // (the sums in the same order as over the matrices).
        let model = FilterModel {
            a: row_major(&a),
            b: row_major(&b),
            c: row_major(&c),
            d: row_major(&d),
            derivs: derivs
                .iter()
                .take(np)
                .map(|[da, db, dc, dd]| [row_major(da), row_major(db), row_major(dc), row_major(dd)])
                .collect(),
        };
        let mut pass = FilterPass::new((ns, ni, no), np, n);
        // Small models (one mode, one input, one output: the roll axis) get their own
        // copy of the loop with the dimensions known, so the inner loops unroll; the
        // operations and their order are the same.
        let (u, y) = (&self.exp.u, &self.exp.y);
        let ss = (p_ss.as_slice(), dp_ss.as_slice());
        match (ns, ni, no) {
            (2, 1, 1) => pass.run_fixed::<2, 1, 1>(&model, &steady, &mut tv, ss, (u, y)),
            (4, 1, 1) => pass.run_fixed::<4, 1, 1>(&model, &steady, &mut tv, ss, (u, y)),
            dims => pass.run_any(dims, &model, &steady, &mut tv, ss, (u, y)),
        }
        .map_err(|_| not_pd())?;
        let FilterPass {
            n_tr,
            value_tr,
            grad_tr,
            hess_tr,
            ee,
            ee_rest,
            g1,
            hgn,
            innov,
            ..
        } = pass;
        let sq = |v: &[f64], k: usize| Mat::<f64>::from_fn(k, k, |i, j| v[i * k + j]);
        let (ee, ee_rest, hess_tr, hgn) = (sq(&ee, no), sq(&ee_rest, no), sq(&hess_tr, np), sq(&hgn, np));
        let nf = n as f64;
        let n_ss = (n - n_tr) as f64;
        let value = (value_tr + n_ss * log_det + 0.5 * tr(&(&sinv * &ee_rest))) / nf;
        let mut gradient = vec![0.0; np];
        let mut h = Mat::<f64>::zeros(np, np);
        let sds: Vec<Mat<f64>> = ds.iter().map(|x| &sinv * x).collect();
        for p1 in 0..np {
            gradient[p1] =
                (grad_tr[p1] + n_ss * 0.5 * tr(&sds[p1]) + g1[p1] - 0.5 * tr(&(&sds[p1] * &sinv * &ee_rest))) / nf;
            for p2 in p1..np {
                let x = (hess_tr[(p1, p2)] + hgn[(p1, p2)] + n_ss * 0.5 * tr(&(&sds[p1] * &sds[p2]))) / nf;
                h[(p1, p2)] = x;
                h[(p2, p1)] = x;
            }
        }
        let ee = ee * (1.0 / nf);
        let residual_var = (0..no).map(|j| ee[(j, j)]).collect();
        Ok((
            DataEvaluation {
                ev: Evaluation {
                    value,
                    gradient,
                    hessian: derivatives.then_some(h),
                },
                residual_var,
            },
            innov,
        ))
    }

    /// The best $\omega_k^2$ of parameter `p` (an [`Slot::A0`]) on a log grid over
    /// $[\omega/f, f\omega]$ with the damping ratio and the other parameters held, spaced by
    /// a quarter of the half-power width ($\zeta/4$ relative, at most 20 000 points): the
    /// frequency valleys are $\approx 2\zeta\omega$ wide (Fig. 5-3), too narrow for a
    /// gradient started far from them. Without the filter the other modes' response is
    /// computed once and each grid point simulates the one mode; with the filter each point
    /// is a full evaluation.
    pub fn scan_frequency(&self, alpha: &[f64], p: usize, factor: f64) -> f64 {
        let Slot::A0(k) = self.layout.slots[p] else {
            return alpha[p];
        };
        let v = self.layout.values(alpha);
        let (w0, a1) = (v[k].a0.sqrt(), v[k].a1);
        let zeta = (a1 / (2.0 * w0)).max(1e-4);
        let ratio = 1.0 + zeta / 4.0;
        let n = (((factor * factor).ln() / ratio.ln()).ceil() as usize).clamp(2, 20_000);
        let grid = (0..=n).map(|i| w0 / factor * (factor * factor).powf(i as f64 / n as f64));
        let mut best = (self.value_at(alpha), alpha[p]);
        match self.filter {
            Filter::Kalman { .. } => {
                for w in grid {
                    let mut a = alpha.to_vec();
                    a[p] = w * w;
                    if let Some(q) = self.layout.slots.iter().position(|s| *s == Slot::A1(k)) {
                        a[q] = 2.0 * zeta * w;
                    }
                    let x = self.value_at(&a);
                    if x < best.0 {
                        best = (x, a[p]);
                    }
                }
            }
            Filter::None => {
                let mut rest = v.clone();
                rest.remove(k);
                let Ok(e_rest) = self.oe_residuals(&rest) else {
                    return alpha[p];
                };
                let rinv: Vec<f64> = self.r_d.iter().map(|r| 1.0 / r).collect();
                for w in grid {
                    let mut one = v[k].clone();
                    one.a0 = w * w;
                    one.a1 = 2.0 * zeta * w;
                    let Ok(e) = self.oe_residuals_from(&e_rest, std::slice::from_ref(&one)) else {
                        continue;
                    };
                    let x = self.log_det_r() + 0.5 * self.weighted_mean_square(&e, &rinv);
                    if x < best.0 {
                        best = (x, one.a0);
                    }
                }
            }
        }
        best.1
    }

    /// The scale of $I$: $\frac1{2N}\sum y^TR_d^{-1}y$ (the zero model's misfit).
    pub fn signal_scale(&self) -> f64 {
        let rinv: Vec<f64> = self.r_d.iter().map(|r| 1.0 / r).collect();
        0.5 * self.weighted_mean_square(&self.exp.y, &rinv)
    }

    /// $I$ at `alpha` ($+\infty$ outside the domain or where the filter fails).
    pub fn value_at(&self, alpha: &[f64]) -> f64 {
        if !self.layout.in_domain(alpha) {
            return f64::INFINITY;
        }
        self.last_value
            .get_or(self.point_key(alpha), || Ok(self.value_uncached(alpha)))
            .unwrap_or(f64::INFINITY)
    }

    fn value_uncached(&self, alpha: &[f64]) -> f64 {
        match self.filter {
            Filter::None => match self.oe_residual_at(alpha) {
                Ok(e) => {
                    let rinv: Vec<f64> = self.r_d.iter().map(|r| 1.0 / r).collect();
                    let x = self.log_det_r() + 0.5 * self.weighted_mean_square(&e, &rinv);
                    if x.is_finite() { x } else { f64::INFINITY }
                }
                Err(_) => f64::INFINITY,
            },
            Filter::Kalman { .. } => self
                .kalman(alpha, false)
                .map(|x| x.0.ev.value)
                .ok()
                .filter(|x| x.is_finite())
                .unwrap_or(f64::INFINITY),
        }
    }
}

/// Row `r` of the row-major `m` with `cols` columns.
#[inline]
fn row(m: &[f64], r: usize, cols: usize) -> &[f64] {
    &m[r * cols..(r + 1) * cols]
}

/// `m` as a row-major vector.
fn row_major(m: &Mat<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

/// `out` = `a` (n×k) · `b` (k×m), or · `b`ᵀ with `b` given m×k when `tb`; row-major.
#[inline(always)]
fn mul(out: &mut [f64], a: &[f64], b: &[f64], (n, k, m): (usize, usize, usize), tb: bool) {
    let (out, a) = (&mut out[..n * m], &a[..n * k]);
    if tb {
        let b = &b[..m * k];
        for (orow, arow) in out.chunks_exact_mut(m).zip(a.chunks_exact(k)) {
            for (o, brow) in orow.iter_mut().zip(b.chunks_exact(k)) {
                let mut x = 0.0;
                for (al, bl) in arow.iter().zip(brow) {
                    x += al * bl;
                }
                *o = x;
            }
        }
    } else {
        let b = &b[..k * m];
        for (orow, arow) in out.chunks_exact_mut(m).zip(a.chunks_exact(k)) {
            for (j, o) in orow.iter_mut().enumerate() {
                let mut x = 0.0;
                for (l, al) in arow.iter().enumerate() {
                    x += al * b[l * m + j];
                }
                *o = x;
            }
        }
    }
}

/// The identification model of one evaluation, row-major: $A$, $B$, $C$, $D$ and
/// $\partial A$, $\partial B$, $\partial C$, $\partial D$ per parameter.
struct FilterModel {
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    derivs: Vec<[Vec<f64>; 4]>,
}

/// The running sums and states of one pass of the Kalman filter over the record
/// ([`DataCriterion`]'s filter likelihood), row-major.
struct FilterPass {
    /// Samples run with the time-varying filter.
    n_tr: usize,
    value_tr: f64,
    grad_tr: Vec<f64>,
    hess_tr: Vec<f64>,
    xh: Vec<f64>,
    xi: Vec<Vec<f64>>,
    de: Vec<Vec<f64>>,
    innov: Vec<f64>,
    e: Vec<f64>,
    se: Vec<f64>,
    ee: Vec<f64>,
    ee_rest: Vec<f64>,
    g1: Vec<f64>,
    hgn: Vec<f64>,
    sde: Vec<Vec<f64>>,
    xn: Vec<f64>,
}

impl FilterPass {
    fn new((ns, _, no): (usize, usize, usize), np: usize, n: usize) -> Self {
        FilterPass {
            n_tr: 0,
            value_tr: 0.0,
            grad_tr: vec![0.0; np],
            hess_tr: vec![0.0; np * np],
            xh: vec![0.0; ns],
            xi: vec![vec![0.0; ns]; np],
            de: vec![vec![0.0; no]; np],
            innov: Vec::with_capacity(n * no),
            e: vec![0.0; no],
            se: vec![0.0; no],
            ee: vec![0.0; no * no],
            ee_rest: vec![0.0; no * no],
            g1: vec![0.0; np],
            hgn: vec![0.0; np * np],
            sde: vec![vec![0.0; no]; np],
            xn: vec![0.0; ns],
        }
    }

    /// [`Self::run`] for dimensions known at compile time (the loops unroll).
    #[inline(never)]
    fn run_fixed<const NS: usize, const NI: usize, const NO: usize>(
        &mut self,
        model: &FilterModel,
        steady: &Gains,
        tv: &mut Option<TvFilter>,
        ss: (&[f64], &[Vec<f64>]),
        uy: (&[f64], &[f64]),
    ) -> Result<(), ()> {
        self.run((NS, NI, NO), model, steady, tv, ss, uy)
    }

    #[inline(never)]
    fn run_any(
        &mut self,
        dims: (usize, usize, usize),
        model: &FilterModel,
        steady: &Gains,
        tv: &mut Option<TvFilter>,
        ss: (&[f64], &[Vec<f64>]),
        uy: (&[f64], &[f64]),
    ) -> Result<(), ()> {
        self.run(dims, model, steady, tv, ss, uy)
    }

    /// The filter over the record `(u, y)`: the time-varying filter `tv` while it runs
    /// (until it settles on the steady state `ss`), then the steady gains. `dims` =
    /// (states, inputs, outputs); always inlined, so a call with constant `dims` gets
    /// loops of known length.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // small matrices indexed by row and column
    fn run(
        &mut self,
        (ns, ni, no): (usize, usize, usize),
        model: &FilterModel,
        steady: &Gains,
        tv: &mut Option<TvFilter>,
        ss: (&[f64], &[Vec<f64>]),
        (u, y): (&[f64], &[f64]),
    ) -> Result<(), ()> {
        let np = model.derivs.len();
        let n = u.len() / ni.max(1);
        let (am, bm, cm, dm) = (&model.a, &model.b, &model.c, &model.d);
        let FilterPass {
            n_tr,
            value_tr,
            grad_tr,
            hess_tr,
            xh,
            xi,
            de,
            innov,
            e,
            se,
            ee,
            ee_rest,
            g1,
            hgn,
            sde,
            xn,
        } = self;
        for k in 0..n {
            let uk = &u[k * ni..(k + 1) * ni];
            let yk = &y[k * no..(k + 1) * no];
            if let Some(f) = tv.as_mut() {
                f.gains((ns, ni, no))?;
            }
            let gk = tv.as_ref().map_or(steady, |f| &f.g);
            let transient = tv.is_some();
            for r in 0..no {
                let mut x = yk[r];
                for (cj, xj) in row(cm, r, ns).iter().zip(xh.iter()) {
                    x -= cj * xj;
                }
                for (dj, uj) in row(dm, r, ni).iter().zip(uk) {
                    x -= dj * uj;
                }
                e[r] = x;
            }
            innov.extend_from_slice(&e[..no]);
            for r in 0..no {
                for q in 0..no {
                    ee[r * no + q] += e[r] * e[q];
                    if !transient {
                        ee_rest[r * no + q] += e[r] * e[q];
                    }
                }
            }
            if transient {
                for (r, x) in se.iter_mut().enumerate() {
                    *x = (0..no).map(|q| gk.sinv[r * no + q] * e[q]).sum();
                }
                *value_tr += gk.log_det_half + 0.5 * se.iter().zip(e.iter()).map(|(x, y)| x * y).sum::<f64>();
            }
            if np > 0 {
                // ∂e = −C ξ − dC x̂ − dD u
                for pi in 0..np {
                    let [_, _, dc, dd] = &model.derivs[pi];
                    for r in 0..no {
                        let mut x = 0.0;
                        let (cr, dcr) = (row(cm, r, ns), row(dc, r, ns));
                        for j in 0..ns {
                            x -= cr[j] * xi[pi][j] + dcr[j] * xh[j];
                        }
                        for (dj, uj) in row(dd, r, ni).iter().zip(uk) {
                            x -= dj * uj;
                        }
                        de[pi][r] = x;
                    }
                    for (r, x) in sde[pi].iter_mut().enumerate() {
                        *x = (0..no).map(|q| gk.sinv[r * no + q] * de[pi][q]).sum();
                    }
                    let g = (0..no).map(|r| sde[pi][r] * e[r]).sum::<f64>();
                    if transient {
                        // ½ tr(S⁻¹∂S) + eᵀS⁻¹∂e − ½ (S⁻¹e)ᵀ ∂S (S⁻¹e)
                        let dsp = &gk.ds[pi];
                        let quad: f64 = (0..no)
                            .map(|r| se[r] * (0..no).map(|q| dsp[r * no + q] * se[q]).sum::<f64>())
                            .sum();
                        let trace: f64 = (0..no).map(|r| gk.sds[pi][r * no + r]).sum();
                        grad_tr[pi] += 0.5 * trace + g - 0.5 * quad;
                    } else {
                        g1[pi] += g;
                    }
                }
                for p1 in 0..np {
                    for p2 in p1..np {
                        let x = (0..no).map(|r| sde[p1][r] * de[p2][r]).sum::<f64>();
                        if transient {
                            let (x1, x2) = (&gk.sds[p1], &gk.sds[p2]);
                            let t12: f64 = (0..no)
                                .map(|i| (0..no).map(|j| x1[i * no + j] * x2[j * no + i]).sum::<f64>())
                                .sum();
                            hess_tr[p1 * np + p2] += x + 0.5 * t12;
                        } else {
                            hgn[p1 * np + p2] += x;
                        }
                    }
                }
                // ξ' = A ξ + dA x̂ + dB u + dL e + L ∂e
                for pi in 0..np {
                    let [da, db, _, _] = &model.derivs[pi];
                    for r in 0..ns {
                        let mut x = 0.0;
                        let (ar, dar) = (row(am, r, ns), row(da, r, ns));
                        for j in 0..ns {
                            x += ar[j] * xi[pi][j] + dar[j] * xh[j];
                        }
                        for (bj, uj) in row(db, r, ni).iter().zip(uk) {
                            x += bj * uj;
                        }
                        let (dlr, lr) = (row(&gk.dl[pi], r, no), row(&gk.l, r, no));
                        for j in 0..no {
                            x += dlr[j] * e[j] + lr[j] * de[pi][j];
                        }
                        xn[r] = x;
                    }
                    xi[pi][..ns].copy_from_slice(&xn[..ns]);
                }
            }
            for r in 0..ns {
                let mut x = 0.0;
                for (aj, xj) in row(am, r, ns).iter().zip(xh.iter()) {
                    x += aj * xj;
                }
                for (bj, uj) in row(bm, r, ni).iter().zip(uk) {
                    x += bj * uj;
                }
                for (lj, ej) in row(&gk.l, r, no).iter().zip(e.iter()) {
                    x += lj * ej;
                }
                xn[r] = x;
            }
            xh[..ns].copy_from_slice(&xn[..ns]);
            if let Some(f) = tv.as_mut() {
                *n_tr += 1;
                f.advance((ns, ni, no));
                if f.settled(ss.0, ss.1, 1e-12) {
                    *tv = None;
                }
            }
        }
        Ok(())
    }
}

/// The gains of one step of the filter, row-major: $L$ (n_s×n_o), $S^{-1}$, $\partial L$,
/// $\partial S$, $S^{-1}\partial S$ and $\tfrac12\log\det S$.
#[derive(Debug, Clone)]
struct Gains {
    l: Vec<f64>,
    sinv: Vec<f64>,
    dl: Vec<Vec<f64>>,
    ds: Vec<Vec<f64>>,
    sds: Vec<Vec<f64>>,
    log_det_half: f64,
}

/// The time-varying Kalman filter from $P_0 = 0$ and its parameter derivatives, in
/// row-major buffers (no allocation per step): [`Self::gains`] for the current $P_k$,
/// then [`Self::advance`] to $P_{k+1}$.
struct TvFilter {
    dims: (usize, usize, usize),
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<[Vec<f64>; 3]>,
    w: f64,
    rd: Vec<f64>,
    p: Vec<f64>,
    dp: Vec<Vec<f64>>,
    g: Gains,
    s: Vec<f64>,
    apct: Vec<f64>,
    scratch: [Vec<f64>; 7],
    m: [Vec<f64>; 6],
    /// Cholesky factor of $S_k$ and a solve vector.
    chol: (Vec<f64>, Vec<f64>),
}

impl TvFilter {
    fn new(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, derivs: &[[Mat<f64>; 4]], w: f64, rd: &[f64]) -> Self {
        let (ns, ni, no) = (a.nrows(), b.ncols(), c.nrows());
        let np = derivs.len();
        let big = ns.max(no).max(ni).pow(2);
        TvFilter {
            dims: (ns, ni, no),
            a: row_major(a),
            b: row_major(b),
            c: row_major(c),
            d: derivs
                .iter()
                .map(|[da, db, dc, _]| [row_major(da), row_major(db), row_major(dc)])
                .collect(),
            w,
            rd: rd.to_vec(),
            p: vec![0.0; ns * ns],
            dp: vec![vec![0.0; ns * ns]; np],
            g: Gains {
                l: vec![0.0; ns * no],
                sinv: vec![0.0; no * no],
                dl: vec![vec![0.0; ns * no]; np],
                ds: vec![vec![0.0; no * no]; np],
                sds: vec![vec![0.0; no * no]; np],
                log_det_half: 0.0,
            },
            s: vec![0.0; no * no],
            apct: vec![0.0; ns * no],
            scratch: std::array::from_fn(|_| vec![0.0; big]),
            m: std::array::from_fn(|_| vec![0.0; ns * ns]),
            chol: (vec![0.0; no * no], vec![0.0; no]),
        }
    }

    /// $S_k$, $S_k^{-1}$ (Cholesky), $L_k = AP_kC^TS_k^{-1}$ and their derivatives;
    /// `dims` are the filter's (states, inputs, outputs), given by the caller so that
    /// an inlined call with constants has loops of known length.
    #[inline(always)]
    fn gains(&mut self, (ns, _, no): (usize, usize, usize)) -> Result<(), ()> {
        debug_assert_eq!((ns, no), (self.dims.0, self.dims.2));
        let [pct, dpct, t1, t2, t3, x, y] = &mut self.scratch;
        mul(pct, &self.p, &self.c, (ns, ns, no), true);
        mul(&mut self.s, &self.c, pct, (no, ns, no), false);
        for i in 0..no {
            self.s[i * no + i] += self.rd[i];
        }
        // Cholesky S = G Gᵀ, then S⁻¹ column by column.
        let (gl, z) = &mut self.chol;
        for j in 0..no {
            let mut djj = self.s[j * no + j];
            for k in 0..j {
                djj -= gl[j * no + k] * gl[j * no + k];
            }
            if !(djj > 0.0 && djj.is_finite()) {
                return Err(());
            }
            let gjj = djj.sqrt();
            gl[j * no + j] = gjj;
            for i in j + 1..no {
                let mut sij = 0.5 * (self.s[i * no + j] + self.s[j * no + i]);
                for k in 0..j {
                    sij -= gl[i * no + k] * gl[j * no + k];
                }
                gl[i * no + j] = sij / gjj;
            }
        }
        self.g.log_det_half = (0..no).map(|i| gl[i * no + i].ln()).sum();
        for col in 0..no {
            // G z = e_col, Gᵀ x = z.
            for i in 0..no {
                let mut zi = if i == col { 1.0 } else { 0.0 };
                for k in 0..i {
                    zi -= gl[i * no + k] * z[k];
                }
                z[i] = zi / gl[i * no + i];
            }
            for i in (0..no).rev() {
                let mut xi = z[i];
                for k in i + 1..no {
                    xi -= gl[k * no + i] * self.g.sinv[k * no + col];
                }
                self.g.sinv[i * no + col] = xi / gl[i * no + i];
            }
        }
        mul(&mut self.apct, &self.a, pct, (ns, ns, no), false);
        mul(&mut self.g.l, &self.apct, &self.g.sinv, (ns, no, no), false);
        if self.d.is_empty() {
            return Ok(());
        }
        // AP, for ∂(APCᵀ) = dA PCᵀ + A dP Cᵀ + AP dCᵀ.
        mul(t1, &self.a, &self.p, (ns, ns, ns), false);
        for (pi, [da, _, dc]) in self.d.iter().enumerate() {
            // ∂S = dC PCᵀ + C dP Cᵀ + (dC PCᵀ)ᵀ
            mul(t2, dc, pct, (no, ns, no), false);
            mul(dpct, &self.dp[pi], &self.c, (ns, ns, no), true);
            mul(t3, &self.c, dpct, (no, ns, no), false);
            let ds = &mut self.g.ds[pi];
            for i in 0..no {
                for j in 0..no {
                    ds[i * no + j] = t2[i * no + j] + t3[i * no + j] + t2[j * no + i];
                }
            }
            // ∂L = (∂(APCᵀ) − L ∂S) S⁻¹
            mul(x, da, pct, (ns, ns, no), false);
            mul(y, &self.a, dpct, (ns, ns, no), false);
            add_to(x, y, 1.0);
            mul(y, t1, dc, (ns, ns, no), true);
            add_to(x, y, 1.0);
            mul(y, &self.g.l, ds, (ns, no, no), false);
            add_to(x, y, -1.0);
            mul(&mut self.g.dl[pi], x, &self.g.sinv, (ns, no, no), false);
            mul(&mut self.g.sds[pi], &self.g.sinv, &self.g.ds[pi], (no, no, no), false);
        }
        Ok(())
    }

    /// $P_{k+1} = AP_kA^T + BW_dB^T - L_kS_kL_k^T$ and its derivatives (the gains of
    /// [`Self::gains`] at $P_k$); `dims` as for [`Self::gains`].
    #[inline(always)]
    fn advance(&mut self, (ns, ni, no): (usize, usize, usize)) {
        debug_assert_eq!((ns, ni, no), self.dims);
        let [pat, apat, xm, um, vm, ym] = &mut self.m;
        let tmp = &mut self.scratch[0];
        mul(pat, &self.p, &self.a, (ns, ns, ns), true);
        mul(apat, &self.a, pat, (ns, ns, ns), false);
        mul(vm, &self.b, &self.b, (ns, ni, ns), true);
        mul(ym, &self.g.l, &self.apct, (ns, no, ns), true);
        for (pi, [da, db, _]) in self.d.iter().enumerate() {
            // dA P Aᵀ + A P dAᵀ = X + Xᵀ, X = dA (P Aᵀ)
            mul(xm, da, pat, (ns, ns, ns), false);
            // A dP Aᵀ
            mul(tmp, &self.a, &self.dp[pi], (ns, ns, ns), false);
            mul(um, tmp, &self.a, (ns, ns, ns), true);
            let dp = &mut self.dp[pi];
            for i in 0..ns {
                for j in 0..ns {
                    dp[i * ns + j] = xm[i * ns + j] + xm[j * ns + i] + um[i * ns + j];
                }
            }
            // W (dB Bᵀ + B dBᵀ)
            mul(xm, db, &self.b, (ns, ni, ns), true);
            for i in 0..ns {
                for j in 0..ns {
                    dp[i * ns + j] += self.w * (xm[i * ns + j] + xm[j * ns + i]);
                }
            }
            // − (dL S Lᵀ + L S dLᵀ) = −(Y + Yᵀ), Y = dL (APCᵀ)ᵀ; − L dS Lᵀ
            mul(xm, &self.g.dl[pi], &self.apct, (ns, no, ns), true);
            mul(tmp, &self.g.l, &self.g.ds[pi], (ns, no, no), false);
            mul(um, tmp, &self.g.l, (ns, no, ns), true);
            for i in 0..ns {
                for j in 0..ns {
                    dp[i * ns + j] -= xm[i * ns + j] + xm[j * ns + i] + um[i * ns + j];
                }
            }
            symmetrize(dp, ns);
        }
        for i in 0..ns * ns {
            self.p[i] = apat[i] + self.w * vm[i] - ym[i];
        }
        symmetrize(&mut self.p, ns);
    }

    /// Whether $P_k$ and every $\partial P_k$ equal the steady state's to `tol` relative.
    fn settled(&self, p: &[f64], dp: &[Vec<f64>], tol: f64) -> bool {
        let close = |x: &[f64], y: &[f64]| {
            let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            x.iter().zip(y).all(|(a, b)| (a - b).abs() <= tol * scale)
        };
        close(&self.p, p) && self.dp.iter().zip(dp).all(|(x, y)| close(x, y))
    }
}

/// `x += f y`.
fn add_to(x: &mut [f64], y: &[f64], f: f64) {
    for (a, b) in x.iter_mut().zip(y) {
        *a += f * b;
    }
}

/// The symmetric part of the n×n row-major `m`, in place.
fn symmetrize(m: &mut [f64], n: usize) {
    for i in 0..n {
        for j in i + 1..n {
            let x = 0.5 * (m[i * n + j] + m[j * n + i]);
            m[i * n + j] = x;
            m[j * n + i] = x;
        }
    }
}

impl Criterion for DataCriterion<'_> {
    fn n_params(&self) -> usize {
        self.layout.n_params()
    }
    fn is_frequency(&self, p: usize) -> bool {
        matches!(self.layout.slots[p], Slot::A0(_))
    }
    fn value(&self, alpha: &[f64]) -> f64 {
        self.value_at(alpha)
    }
    fn evaluate(&self, alpha: &[f64], hessian: bool) -> Evaluation {
        let np = alpha.len();
        match self.evaluate_full(alpha) {
            Ok(mut d) if self.layout.in_domain(alpha) => {
                if !hessian {
                    d.ev.hessian = None;
                }
                d.ev
            }
            _ => Evaluation {
                value: f64::INFINITY,
                gradient: vec![0.0; np],
                hessian: hessian.then(|| Mat::<f64>::identity(np, np)),
            },
        }
    }
    /// $m/N$: the stopping rules then measure steps in units of the parameters'
    /// standard deviations ($|\Delta\alpha_p|\sqrt{H_{pp}}\sqrt{N/m}$) for a residual $m$ times
    /// $R_d$ ($m$ = [`Self::misfit_factor`]: a stage whose model still misses modes has
    /// a residual far above the noise, and Gauss–Newton converges only linearly there).
    fn scale(&self) -> f64 {
        self.misfit_factor / self.n() as f64
    }
    /// $2\zeta\omega > 0$ ([`Layout::in_domain`]): the floor $\zeta = 10^{-9}$, i.e.
    /// $2\cdot10^{-9}\omega$.
    fn floor(&self, alpha: &[f64], p: usize) -> Option<f64> {
        let Slot::A1(k) = self.layout.slots[p] else {
            return None;
        };
        // ω² of the same mode: free, or held at the base value.
        let a0 = match self.layout.slots.iter().position(|s| *s == Slot::A0(k)) {
            Some(q) => alpha[q],
            None => self.layout.base[k].a0,
        };
        (a0 > 0.0).then(|| 2e-9 * a0.sqrt())
    }
    /// $a_1\sqrt{a_0}$ of the mode of frequency parameter `p` (its damping free, or held
    /// at the base value).
    fn valley_width(&self, alpha: &[f64], p: usize) -> Option<f64> {
        let Slot::A0(k) = self.layout.slots[p] else {
            return None;
        };
        let a1 = match self.layout.slots.iter().position(|s| *s == Slot::A1(k)) {
            Some(q) => alpha[q],
            None => self.layout.base[k].a1,
        };
        (alpha[p] > 0.0 && a1 > 0.0).then(|| a1 * alpha[p].sqrt())
    }

    fn partial(&self, alpha: &[f64], p: usize, curvature: bool) -> (f64, f64) {
        if !self.layout.in_domain(alpha) {
            return (0.0, 0.0);
        }
        if self.filter == Filter::None {
            return match self.oe_partial(alpha, p) {
                Ok((g, h)) => (g, if curvature { h } else { 0.0 }),
                Err(_) => (0.0, 0.0),
            };
        }
        // Only parameter p's sensitivity filter: a layout with that slot alone.
        let mut one = self.clone();
        one.layout.base = self.layout.values(alpha);
        one.layout.slots = vec![self.layout.slots[p]];
        one.layout.ids = vec![self.layout.ids[p]];
        match one.evaluate_full(&[alpha[p]]) {
            Ok(d) => (
                d.ev.gradient[0],
                if curvature {
                    d.ev.hessian.map_or(0.0, |h| h[(0, 0)])
                } else {
                    0.0
                },
            ),
            Err(_) => (0.0, 0.0),
        }
    }
}
