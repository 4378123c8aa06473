//! Parameter biases of MLE identification without a Kalman filter: model-order mismatch
//! (5-35a,b), correlated process noise (Table 5-2, (5-34)), and truncation of a modal model
//! (Tables 6-8/6-9 in kind, Fig. 6-3).
//!
//! # Equations
//! SISO truth with $n_*$ modes $b_i^2/(s^2+2\zeta\omega_i s+\omega_i^2)$, one-mode model of mode
//! $k$ with $\zeta$ known, $\beta_i = (b_i/b_k)^2$, $\phi_i = \omega_i/\omega_k$:
//! $$\frac{\hat b_k^2 - b_k^2}{b_k^2} \approx 8\zeta^2\sum_{i\ne k}\frac{\beta_i}{(1+\phi_i)(1-\phi_i)^2}\quad(5\text{-}35a)$$
//! $$\frac{\hat\omega_k^2 - \omega_k^2}{\omega_k^2} \approx -16\zeta^4\sum_{i\ne k}\frac{\beta_i(3\phi_i^2+2\phi_i+3)}{(1-\phi_i)^3(1+\phi_i)^2}\quad(5\text{-}35b)$$
//! The OCR of (5-35b) reads $-8\zeta^4\sum\beta_i(3\phi_i^2+2\phi_i+3)/(1-\phi_i^2)$, which
//! disagrees with the numerical minimum in magnitude and, for $\phi_i > 1$, in sign. The form
//! above was derived (first order in $\beta_i$, leading order in $\zeta$: $\delta\alpha =
//! -H_0^{-1}\nabla J_i$ with the closed-form pair kernels) and matches the numerical minimum
//! (`tests/identifiability_bias.rs`); it keeps the printed numerator $3\phi^2+2\phi+3$, and
//! the same derivation reproduces (5-35a) exactly as printed.
//! Correlated process noise $E[uw] = \varepsilon E[u^2]$ with one SISO mode (Table 5-2):
//! $\hat\zeta = (1-\varepsilon)\zeta_*$ ($\zeta$ alone), $\hat b = \sqrt{1+\varepsilon}\,b_*$ ($b$ alone, or
//! all three), $|\hat\omega-\omega_*| < 3\zeta_*^2\omega_*$ ($\omega$ alone).
//!
//! The numerical biases come from [`super::minimize::two_step`] on [`super::exact`]; the
//! tests in `tests/identifiability_bias.rs` compare them with these formulas.

use super::exact::{ExactOptions, ExpectedLikelihood, ParamId};
use super::minimize::{MinimizeOptions, Minimum, two_step};
use super::{IdentError, ParamKind};
use crate::model::ModalModel;
use serde::Serialize;

/// (5-35a): relative bias of $b_k^2$.
pub fn order_mismatch_b2_bias(zeta: f64, beta_phi: &[(f64, f64)]) -> f64 {
    8.0 * zeta
        * zeta
        * beta_phi
            .iter()
            .map(|&(b, p)| b / ((1.0 + p) * (1.0 - p).powi(2)))
            .sum::<f64>()
}

/// (5-35b), derived form (see the module docs): relative bias of $\omega_k^2$.
pub fn order_mismatch_w2_bias(zeta: f64, beta_phi: &[(f64, f64)]) -> f64 {
    -16.0
        * zeta.powi(4)
        * beta_phi
            .iter()
            .map(|&(b, p)| b * (3.0 * p * p + 2.0 * p + 3.0) / ((1.0 - p).powi(3) * (1.0 + p).powi(2)))
            .sum::<f64>()
}

/// (5-35b) as the OCR prints it (kept to document the discrepancy).
pub fn order_mismatch_w2_bias_as_printed(zeta: f64, beta_phi: &[(f64, f64)]) -> f64 {
    -8.0 * zeta.powi(4)
        * beta_phi
            .iter()
            .map(|&(b, p)| b * (3.0 * p * p + 2.0 * p + 3.0) / (1.0 - p * p))
            .sum::<f64>()
}

/// Bias of one parameter.
#[derive(Debug, Clone, Serialize)]
pub struct ParamBias {
    /// Parameter.
    pub id: ParamId,
    /// Truth value (None if the mode has no truth counterpart).
    pub truth: Option<f64>,
    /// Expected estimate $\hat\alpha_*$.
    pub estimate: f64,
    /// $\hat\alpha_* - \alpha_*$.
    pub abs_bias: Option<f64>,
    /// Bias relative to the truth value (ω², 2ζω) or to the vector norm (b, c), as Table 6-8.
    pub rel_bias: Option<f64>,
    /// 1σ stochastic error after `t_id_s`, from $[\nabla^2 J(\hat\alpha_*)]^{-1}$.
    pub sigma: f64,
}

/// A bias study: the minimum of $J$ for an identification model against a truth model.
#[derive(Debug, Clone, Serialize)]
pub struct BiasStudy {
    /// Truth mode ids.
    pub truth_modes: Vec<u32>,
    /// Identification-model mode ids.
    pub model_modes: Vec<u32>,
    /// $J$ at the starting point (truth values of the identified modes).
    pub j_start: f64,
    /// $J(\hat\alpha_*)$.
    pub j_min: f64,
    /// $\tfrac12\lVert G_*\rVert^2$ (J of an empty model).
    pub j_empty: f64,
    /// Newton–Raphson iterations.
    pub nr_iterations: usize,
    /// Condition number of the scaled Hessian at the minimum.
    pub condition: f64,
    /// Per parameter.
    pub params: Vec<ParamBias>,
}

/// Minimises $J$ for the identification model made of `model_ids` (starting from their
/// truth values, as the report does for Table 6-8) and reports biases and 1σ errors.
pub fn truncation_bias(
    truth: &ModalModel,
    model_ids: &[u32],
    opts: &ExactOptions,
    t_id_s: f64,
    min: &MinimizeOptions,
) -> Result<BiasStudy, IdentError> {
    for id in model_ids {
        if truth.mode(*id).is_none() {
            return Err(IdentError::Mismatch(format!(
                "identification mode {id} is not a truth mode"
            )));
        }
    }
    let model = truth.with_modes(model_ids);
    let lik = ExpectedLikelihood::new(truth, &model, opts)?;
    let a0 = lik.initial_alpha();
    let m: Minimum = two_step(&lik, &a0, min)?;
    let truth_alpha = lik.truth_alpha();
    let params = lik
        .params()
        .iter()
        .enumerate()
        .map(|(p, id)| {
            let t = truth_alpha[p];
            let mode = truth.mode(id.mode).expect("checked");
            let norm = match id.kind {
                ParamKind::B(_) => mode.b_norm(),
                ParamKind::C(_) => mode.c_norm(),
                _ => t.map_or(1.0, f64::abs),
            };
            ParamBias {
                id: *id,
                truth: t,
                estimate: m.alpha[p],
                abs_bias: t.map(|t| m.alpha[p] - t),
                rel_bias: t.map(|t| (m.alpha[p] - t) / norm),
                sigma: (m.inverse_hessian[(p, p)] / t_id_s).sqrt(),
            }
        })
        .collect();
    Ok(BiasStudy {
        truth_modes: truth.modes.iter().map(|m| m.id).collect(),
        model_modes: model_ids.to_vec(),
        j_start: m.value_start,
        j_min: m.value,
        j_empty: lik.scale(),
        nr_iterations: m.nr_iterations,
        condition: m.condition,
        params,
    })
}

/// One point of Fig. 6-3.
#[derive(Debug, Clone, Serialize)]
pub struct OrderPoint {
    /// Number of identified modes.
    pub n_modes: usize,
    /// Mode added at this step.
    pub added: u32,
    /// $J_{\min}$ with all parameters re-estimated.
    pub j_all: f64,
    /// $J$ after estimating only the new mode ("add one mode at a time").
    pub j_add_one: f64,
}

/// Fig. 6-3: $J_{\min}$ against identification-model order, adding the modes `order` one at
/// a time (low to high frequency in the report), both re-estimating everything and
/// estimating only the newly added mode (Steps 1–4 of "Add One Mode at a Time").
pub fn order_sweep(
    truth: &ModalModel,
    order: &[u32],
    opts: &ExactOptions,
    min: &MinimizeOptions,
) -> Result<Vec<OrderPoint>, IdentError> {
    let mut out = Vec::new();
    let mut frozen = truth.with_modes(&[]); // estimates of the modes added so far
    frozen.modes.clear();
    for (k, &id) in order.iter().enumerate() {
        let ids = &order[..=k];
        let all = truncation_bias(truth, ids, opts, 1.0, min)?;
        // Add-one: previous modes fixed at their add-one estimates, only the new one free.
        let mut model = frozen.clone();
        let new_mode = truth
            .mode(id)
            .ok_or_else(|| IdentError::Mismatch(format!("mode {id} not in truth")))?
            .clone();
        model.modes.push(new_mode);
        let lik = ExpectedLikelihood::new(truth, &model, opts)?;
        let mut alpha = lik.initial_alpha();
        let free: Vec<usize> = lik
            .params()
            .iter()
            .enumerate()
            .filter(|(_, p)| p.mode == id)
            .map(|(i, _)| i)
            .collect();
        let sub = SubProblem {
            lik: &lik,
            base: alpha.clone(),
            free: free.clone(),
        };
        let x0: Vec<f64> = free.iter().map(|&i| alpha[i]).collect();
        let x = sub.minimize(&x0, min)?;
        for (j, &i) in free.iter().enumerate() {
            alpha[i] = x[j];
        }
        let j_add = lik.value(&alpha);
        // Freeze the new mode at its estimate.
        let est = lik.modes_values(&alpha);
        frozen.modes = est;
        out.push(OrderPoint {
            n_modes: k + 1,
            added: id,
            j_all: all.j_min,
            j_add_one: j_add,
        });
    }
    Ok(out)
}

/// Minimisation over a subset of α with the rest fixed (NR with backtracking).
struct SubProblem<'a> {
    lik: &'a ExpectedLikelihood,
    base: Vec<f64>,
    free: Vec<usize>,
}

impl SubProblem<'_> {
    fn full(&self, x: &[f64]) -> Vec<f64> {
        let mut a = self.base.clone();
        for (j, &i) in self.free.iter().enumerate() {
            a[i] = x[j];
        }
        a
    }

    fn minimize(&self, x0: &[f64], opts: &MinimizeOptions) -> Result<Vec<f64>, IdentError> {
        let n = x0.len();
        let mut x = x0.to_vec();
        let mut f = self.lik.value(&self.full(&x));
        for _ in 0..opts.max_nr {
            let e = self.lik.evaluate(&self.full(&x), true);
            let h = e.hessian.expect("requested");
            let hs = faer::Mat::<f64>::from_fn(n, n, |a, b| h[(self.free[a], self.free[b])]);
            let g: Vec<f64> = self.free.iter().map(|&i| e.gradient[i]).collect();
            let (inv, _) = super::exact::spd_inverse(&hs)?;
            let step: Vec<f64> = (0..n)
                .map(|a| -(0..n).map(|b| inv[(a, b)] * g[b]).sum::<f64>())
                .collect();
            let predicted = -0.5 * (0..n).map(|a| g[a] * step[a]).sum::<f64>();
            if predicted <= 1e-15 * (f.abs() + self.lik.scale()) {
                return Ok(x);
            }
            let mut t = 1.0;
            loop {
                let trial: Vec<f64> = (0..n).map(|a| x[a] + t * step[a]).collect();
                let ft = self.lik.value(&self.full(&trial));
                if ft <= f {
                    x = trial;
                    f = ft;
                    break;
                }
                t *= 0.5;
                if t < 1e-10 {
                    return Ok(x);
                }
            }
        }
        Err(IdentError::NoConvergence(format!(
            "sub-problem NR did not converge in {} iterations",
            opts.max_nr
        )))
    }
}
