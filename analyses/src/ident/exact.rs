//! Exact expected likelihood of MLE identification without a Kalman filter (5-17..5-23).
//!
//! # Purpose
//! For a truth model $G_*$ with $n_*$ modes and an identification model $G(\alpha)$ with
//! $n$ modes (any $n$), evaluate the $\alpha$-dependent part of the expected negative log
//! likelihood per unit time,
//! $$J(\alpha) = \tfrac12\,\frac1{2\pi}\int \operatorname{tr}\!\left[R^{-1}\big((1+\varepsilon)G_* - G\big)U\big((1+\varepsilon)G_* - G\big)^H\right]d\omega
//! = \tfrac12\sum_{k,l} s_ks_l\,\beta_{kl}\,g_{kl},$$
//! so that $I^*(\alpha) = \text{const} + T\,J(\alpha)$ (5-17). The sum runs over all truth
//! ($s = 1+\varepsilon$) and model ($s = -1$) modes, $\beta_{kl} = \operatorname{tr}(R^{-1}r_kUr_l^T)$
//! with residues $r = cb^T$ ($\beta_{ij}$, $\beta^c_{ij}$, $\beta^*_{ij}$ of (5-19)), and
//! $g_{kl}$ the pair kernel of [`super::pair`] ($e_1^TX_{kl}e_1$, $e_1^TM_{kl}e_1$, …).
//! $\varepsilon$ is the test-signal/process-noise correlation $E[uw] = \varepsilon E[u^2]$
//! of (5-34) (zero in the standard analysis; the uncorrelated part of the process noise
//! only adds a constant).
//!
//! The gradient (5-20) and Hessian (5-22) are assembled in the same double loop over mode
//! pairs; the partials of $g_{kl}$ come from [`super::jet`] (the closed forms of (5-21),
//! (5-23)), those of $\beta_{kl}$ are bilinear in the influence coefficients. The error
//! covariance after an identification time $T_{ID}$ is $[\nabla^2J(\hat\alpha)]^{-1}/T_{ID}$
//! (Step 3 of the report's procedure).
//!
//! # Parameters
//! Per identification-model mode, in this order: $\omega^2$, $2\zeta\omega$, then the
//! influence coefficients of its [`Structure`] (SISO: $cb$; ILAS: $b$; non-ILAS: $b$, $c$
//! with the element chosen by (5-41) fixed at its initial value). Any subset may be freed
//! ([`ExactOptions::free`]); [`ExactOptions::fixed_damping_ratio`] replaces the pair
//! $(\omega^2, 2\zeta\omega)$ by $\omega^2$ alone with $2\zeta\omega = 2\zeta\sqrt{\omega^2}$
//! (the parametrisation of (5-35)).
//!
//! # Cost
//! $\tfrac12(n_*+n)^2$ kernel evaluations with second-order jets (Table 5-1 counts 2×2
//! ALEs); the Hessian is dense over all $(2+n_\theta)n$ parameters.

use super::jet::Jet;
use super::pair::{Kernel, kernel_jet, kernel_value};
use super::{IdentError, ParamKind, Structure, approx::choose_elimination, require_identifiable};
use crate::model::ModalModel;
use faer::Mat;
use serde::Serialize;

/// Options of the exact analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExactOptions {
    /// Output kernel (position, rate, sampled acceleration).
    pub kernel: Kernel,
    /// Test-signal intensity $U_0$ ($U = U_0I$).
    pub u0: f64,
    /// Measurement-noise intensity $R_0$ ($R = R_0I$).
    pub r0: f64,
    /// Test-signal/process-noise correlation $\varepsilon$ of (5-34).
    pub test_correlation: f64,
    /// Parameter kinds that are identified (`None`: all of them).
    pub free: Option<Vec<FreeKind>>,
    /// Identify $\omega^2$ with the damping *ratio* fixed (5-35) instead of $2\zeta\omega$.
    pub fixed_damping_ratio: bool,
}

impl ExactOptions {
    /// Position kernel, the given intensities, all parameters free, no correlation.
    pub fn position(u0: f64, r0: f64) -> Self {
        ExactOptions {
            kernel: Kernel::Position,
            u0,
            r0,
            test_correlation: 0.0,
            free: None,
            fixed_damping_ratio: false,
        }
    }
}

/// Kinds of parameters that can be freed as a group.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum FreeKind {
    /// $\omega^2$.
    Omega2,
    /// $2\zeta\omega$.
    TwoZetaOmega,
    /// All influence coefficients ($b$, $c$ or $cb$).
    Influence,
}

/// An identified parameter: mode id and kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ParamId {
    /// Mode id (of the identification model).
    pub mode: u32,
    /// Kind.
    pub kind: ParamKind,
}

/// Value, gradient and Hessian of $J$ at one point.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// $J(\alpha)$.
    pub value: f64,
    /// $\nabla J$.
    pub gradient: Vec<f64>,
    /// $\nabla^2 J$ (present when requested).
    pub hessian: Option<Mat<f64>>,
}

/// One mode (truth or model) in slot form.
#[derive(Debug, Clone)]
struct ModeSlots {
    id: u32,
    /// $\omega^2$, $2\zeta\omega$.
    a: (f64, f64),
    /// Influence coefficients θ.
    theta: Vec<f64>,
    /// Fixed damping ratio (model modes with `fixed_damping_ratio`).
    zeta_fixed: Option<f64>,
}

/// The expected-likelihood problem: truth, identification-model structure, intensities.
#[derive(Debug, Clone)]
pub struct ExpectedLikelihood {
    structure: Structure,
    n_in: usize,
    n_out: usize,
    kernel: Kernel,
    rinv: Vec<f64>,
    u: Vec<f64>,
    eps: f64,
    truth: Vec<ModeSlots>,
    model: Vec<ModeSlots>,
    /// Per model mode: for each slot (0 = a0, 1 = a1, 2.. = θ) the index in α, if free.
    index: Vec<Vec<Option<usize>>>,
    params: Vec<ParamId>,
    /// Truth residues (precomputed), and truth–truth constant.
    truth_res: Vec<Vec<f64>>,
    truth_const: f64,
    /// The identification model's modes as given (labels, provenance) for [`Self::modes_values`].
    model_source: Vec<crate::model::Mode>,
    /// $R^{-1}_{ii}U_{jj}$ (row-major n_out × n_in) when R and U are diagonal.
    weight_diag: Option<Vec<f64>>,
}

fn theta_of(structure: Structure, b: &[f64], c: &[f64]) -> Vec<f64> {
    match structure {
        Structure::Siso => vec![c[0] * b[0]],
        Structure::Ilas => b.to_vec(),
        Structure::NonIlas => b.iter().chain(c.iter()).copied().collect(),
    }
}

fn theta_kind(structure: Structure, n_in: usize, slot: usize) -> ParamKind {
    match structure {
        Structure::Siso => ParamKind::Cb,
        Structure::Ilas => ParamKind::B(slot),
        Structure::NonIlas => {
            if slot < n_in {
                ParamKind::B(slot)
            } else {
                ParamKind::C(slot - n_in)
            }
        }
    }
}

impl ExpectedLikelihood {
    /// Sets up the problem. `truth` and `model` must have the same inputs and outputs;
    /// `model`'s modes give the structure of the identification model and the starting
    /// point (and the values of eliminated/fixed elements). The structure is that of
    /// `model` ([`Structure::of`]); an ILAS model uses $b$ for $c$.
    pub fn new(truth: &ModalModel, model: &ModalModel, opts: &ExactOptions) -> Result<Self, IdentError> {
        if truth.n_inputs() != model.n_inputs() || truth.n_outputs() != model.n_outputs() {
            return Err(IdentError::Mismatch(format!(
                "truth has {}×{} channels, identification model {}×{}",
                truth.n_outputs(),
                truth.n_inputs(),
                model.n_outputs(),
                model.n_inputs()
            )));
        }
        for (field, v) in [("u0", opts.u0), ("r0", opts.r0)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(IdentError::InvalidOption {
                    field,
                    value: format!("{v}"),
                    reason: "must be finite and > 0".into(),
                });
            }
        }
        if !opts.test_correlation.is_finite() || opts.test_correlation <= -1.0 {
            return Err(IdentError::InvalidOption {
                field: "test_correlation",
                value: format!("{}", opts.test_correlation),
                reason: "must be finite and > -1".into(),
            });
        }
        if let Kernel::Acceleration { sample_time_s } = opts.kernel
            && !(sample_time_s.is_finite() && sample_time_s > 0.0)
        {
            return Err(IdentError::InvalidOption {
                field: "sample_time_s",
                value: format!("{sample_time_s}"),
                reason: "must be finite and > 0".into(),
            });
        }
        require_identifiable(model)?;
        require_identifiable(truth)?;
        let structure = Structure::of(model);
        let (n_in, n_out) = (model.n_inputs(), model.n_outputs());
        let to_slots = |m: &crate::model::Mode, zeta_fixed: Option<f64>| {
            let c: &[f64] = if structure == Structure::Ilas { &m.b } else { &m.c };
            ModeSlots {
                id: m.id,
                a: (m.omega_rad_per_s * m.omega_rad_per_s, 2.0 * m.zeta * m.omega_rad_per_s),
                theta: theta_of(structure, &m.b, c),
                zeta_fixed,
            }
        };
        let truth_slots: Vec<ModeSlots> = truth
            .modes
            .iter()
            .map(|m| {
                // A truth model's residue is always c bᵀ (ILAS truth: c = b).
                let c: &[f64] = if truth.ilas { &m.b } else { &m.c };
                ModeSlots {
                    id: m.id,
                    a: (m.omega_rad_per_s * m.omega_rad_per_s, 2.0 * m.zeta * m.omega_rad_per_s),
                    theta: m.b.iter().chain(c.iter()).copied().collect(),
                    zeta_fixed: None,
                }
            })
            .collect();
        let model_slots: Vec<ModeSlots> = model
            .modes
            .iter()
            .map(|m| to_slots(m, opts.fixed_damping_ratio.then_some(m.zeta)))
            .collect();
        let free_kind = |k: FreeKind| opts.free.as_ref().is_none_or(|f| f.contains(&k));
        let mut index = Vec::new();
        let mut params = Vec::new();
        for (mi, m) in model.modes.iter().enumerate() {
            let nslots = 2 + model_slots[mi].theta.len();
            let mut idx = vec![None; nslots];
            let elim = (structure == Structure::NonIlas).then(|| choose_elimination(&m.b, &m.c).kind);
            for (s, slot) in idx.iter_mut().enumerate() {
                let (kind, fk) = match s {
                    0 => (ParamKind::Omega2, FreeKind::Omega2),
                    1 => (ParamKind::TwoZetaOmega, FreeKind::TwoZetaOmega),
                    _ => (theta_kind(structure, n_in, s - 2), FreeKind::Influence),
                };
                let tied = s == 1 && opts.fixed_damping_ratio;
                if free_kind(fk) && !tied && Some(kind) != elim {
                    *slot = Some(params.len());
                    params.push(ParamId { mode: m.id, kind });
                }
            }
            index.push(idx);
        }
        let rinv: Vec<f64> = (0..n_out * n_out)
            .map(|k| if k % (n_out + 1) == 0 { 1.0 / opts.r0 } else { 0.0 })
            .collect();
        let u: Vec<f64> = (0..n_in * n_in)
            .map(|k| if k % (n_in + 1) == 0 { opts.u0 } else { 0.0 })
            .collect();
        let mut lik = ExpectedLikelihood {
            structure,
            n_in,
            n_out,
            kernel: opts.kernel,
            rinv,
            u,
            eps: opts.test_correlation,
            truth: truth_slots,
            model: model_slots,
            index,
            params,
            truth_res: Vec::new(),
            truth_const: 0.0,
            model_source: model.modes.clone(),
            weight_diag: None,
        };
        lik.weight_diag = Some(
            (0..n_out)
                .flat_map(|i| (0..n_in).map(move |j| (i, j)))
                .map(|(i, j)| lik.rinv[i * n_out + i] * lik.u[j * n_in + j])
                .collect(),
        );
        lik.truth_res = lik
            .truth
            .iter()
            .map(|t| outer(&t.theta[n_in..], &t.theta[..n_in]))
            .collect();
        let s = 1.0 + lik.eps;
        let mut c0 = 0.0;
        for k in 0..lik.truth.len() {
            for l in k..lik.truth.len() {
                let w = if k == l { 0.5 } else { 1.0 } * s * s;
                let beta = lik.beta(&lik.truth_res[k], &lik.truth_res[l]);
                c0 += w * beta * kernel_value(lik.kernel, lik.truth[k].a, lik.truth[l].a);
            }
        }
        lik.truth_const = c0;
        Ok(lik)
    }

    /// The scale of $J$: $\tfrac12\lVert(1+\varepsilon)G_*\rVert^2$, its value for a vanishing
    /// model (used for convergence tests).
    pub fn scale(&self) -> f64 {
        self.truth_const.abs().max(f64::MIN_POSITIVE)
    }

    /// The identified parameters, in the order of α.
    pub fn params(&self) -> &[ParamId] {
        &self.params
    }

    /// Identification-model structure.
    pub fn structure(&self) -> Structure {
        self.structure
    }

    /// The truth value of every parameter whose mode id exists in the truth model
    /// (`None` for model modes without a truth counterpart).
    pub fn truth_alpha(&self) -> Vec<Option<f64>> {
        self.params
            .iter()
            .map(|p| {
                let t = self.truth.iter().find(|t| t.id == p.mode)?;
                Some(match p.kind {
                    ParamKind::Omega2 => t.a.0,
                    ParamKind::TwoZetaOmega => t.a.1,
                    ParamKind::B(l) => t.theta[l],
                    ParamKind::C(m) => t.theta[self.n_in + m],
                    ParamKind::Cb => t.theta[0] * t.theta[1],
                })
            })
            .collect()
    }

    /// The starting point (the identification model's values).
    pub fn initial_alpha(&self) -> Vec<f64> {
        let mut alpha = vec![0.0; self.params.len()];
        for (mi, m) in self.model.iter().enumerate() {
            for (s, idx) in self.index[mi].iter().enumerate() {
                if let Some(p) = idx {
                    alpha[*p] = match s {
                        0 => m.a.0,
                        1 => m.a.1,
                        _ => m.theta[s - 2],
                    };
                }
            }
        }
        alpha
    }

    /// The identification model's modes at α as modal-model modes (ω, ζ, b, c); a SISO
    /// product $cb$ is returned as $b = cb$, $c = 1$.
    pub fn modes_values(&self, alpha: &[f64]) -> Vec<crate::model::Mode> {
        self.modes_at(alpha)
            .iter()
            .zip(&self.model_source)
            .map(|(m, src)| {
                let mut out = src.clone();
                let w = m.a.0.max(0.0).sqrt();
                out.omega_rad_per_s = w;
                out.zeta = if w > 0.0 { m.a.1 / (2.0 * w) } else { 0.0 };
                match self.structure {
                    Structure::Siso => {
                        out.b = vec![m.theta[0]];
                        out.c = vec![1.0];
                    }
                    Structure::Ilas => {
                        out.b = m.theta.clone();
                        out.c = m.theta.clone();
                    }
                    Structure::NonIlas => {
                        out.b = m.theta[..self.n_in].to_vec();
                        out.c = m.theta[self.n_in..].to_vec();
                    }
                }
                out
            })
            .collect()
    }

    /// Model modes at parameter vector `alpha` (slots not in α keep their initial values).
    fn modes_at(&self, alpha: &[f64]) -> Vec<ModeSlots> {
        let mut modes = self.model.clone();
        for (mi, m) in modes.iter_mut().enumerate() {
            for (s, idx) in self.index[mi].iter().enumerate() {
                if let Some(p) = idx {
                    match s {
                        0 => m.a.0 = alpha[*p],
                        1 => m.a.1 = alpha[*p],
                        _ => m.theta[s - 2] = alpha[*p],
                    }
                }
            }
            if let Some(z) = m.zeta_fixed {
                m.a.1 = 2.0 * z * m.a.0.max(0.0).sqrt();
            }
        }
        modes
    }

    /// Residue $r = cb^T$ (row-major n_out × n_in) of a model mode from θ.
    fn residue(&self, theta: &[f64]) -> Vec<f64> {
        match self.structure {
            Structure::Siso => vec![theta[0]],
            Structure::Ilas => outer(theta, theta),
            Structure::NonIlas => outer(&theta[self.n_in..], &theta[..self.n_in]),
        }
    }

    /// $\partial r/\partial\theta_a$.
    fn d_residue(&self, theta: &[f64], a: usize) -> Vec<f64> {
        let (ni, no) = (self.n_in, self.n_out);
        let mut d = vec![0.0; no * ni];
        match self.structure {
            Structure::Siso => d[0] = 1.0,
            Structure::Ilas => {
                // ∂(b bᵀ)/∂b_a = e_a bᵀ + b e_aᵀ
                for j in 0..ni {
                    d[a * ni + j] += theta[j];
                    d[j * ni + a] += theta[j];
                }
            }
            Structure::NonIlas => {
                if a < ni {
                    // ∂(c bᵀ)/∂b_a = c e_aᵀ
                    for i in 0..no {
                        d[i * ni + a] = theta[ni + i];
                    }
                } else {
                    let m = a - ni;
                    for j in 0..ni {
                        d[m * ni + j] = theta[j];
                    }
                }
            }
        }
        d
    }

    /// $\partial^2 r/\partial\theta_a\partial\theta_b$ (constant), or `None` when zero.
    fn d2_residue(&self, a: usize, b: usize) -> Option<Vec<f64>> {
        let (ni, no) = (self.n_in, self.n_out);
        match self.structure {
            Structure::Siso => None,
            Structure::Ilas => {
                let mut d = vec![0.0; no * ni];
                d[a * ni + b] += 1.0;
                d[b * ni + a] += 1.0;
                Some(d)
            }
            Structure::NonIlas => {
                let (bi, cm) = if a < ni && b >= ni {
                    (a, b - ni)
                } else if b < ni && a >= ni {
                    (b, a - ni)
                } else {
                    return None;
                };
                let mut d = vec![0.0; no * ni];
                d[cm * ni + bi] = 1.0;
                Some(d)
            }
        }
    }

    /// $\operatorname{tr}(R^{-1} A U B^T)$ for row-major n_out × n_in matrices.
    fn beta(&self, a: &[f64], b: &[f64]) -> f64 {
        let (ni, no) = (self.n_in, self.n_out);
        if let Some(w) = &self.weight_diag {
            // R, U diagonal (the report's R₀I, U₀I): Σ_ij R⁻¹_ii U_jj A_ij B_ij.
            return a.iter().zip(b).zip(w).map(|((x, y), w)| x * y * w).sum();
        }
        let mut s = 0.0;
        for i in 0..no {
            for k in 0..no {
                let rik = self.rinv[i * no + k];
                if rik == 0.0 {
                    continue;
                }
                for j in 0..ni {
                    for l in 0..ni {
                        let ujl = self.u[j * ni + l];
                        if ujl != 0.0 {
                            s += rik * a[k * ni + j] * ujl * b[i * ni + l];
                        }
                    }
                }
            }
        }
        s
    }

    /// Whether the identification model is the truth with no test-signal correlation and
    /// no tied damping: then at α = α* the second-derivative terms of $\nabla^2J$ cancel and
    /// the Hessian is the Gram matrix of [`Self::gram_block`] (the Fisher information per
    /// unit time, (5-22) at the truth).
    pub fn at_truth(&self) -> bool {
        self.eps == 0.0
            && self.model.len() == self.truth.len()
            && self
                .model
                .iter()
                .zip(&self.truth)
                .zip(&self.truth_res)
                .all(|((m, t), tr)| m.zeta_fixed.is_none() && m.a == t.a && self.residue(&m.theta) == *tr)
    }

    /// Number of identification-model modes.
    pub fn n_model_modes(&self) -> usize {
        self.model.len()
    }

    /// $\omega_k$ of model mode `k` (rad/s), at the starting point.
    pub fn model_omega(&self, k: usize) -> f64 {
        self.model[k].a.0.max(0.0).sqrt()
    }

    /// The indices in α of model mode `k`'s free parameters, in slot order.
    pub fn mode_params(&self, k: usize) -> Vec<usize> {
        self.index[k].iter().flatten().copied().collect()
    }

    /// The block of the Gram (Fisher) matrix $\langle\partial G/\partial\alpha_p,\,
    /// \partial G/\partial\alpha_q\rangle$ between the free parameters of model modes `k`
    /// (rows) and `l` (columns), at the starting point:
    /// $\partial G_k/\partial a = r_k\,\partial h_k/\partial a$,
    /// $\partial G_k/\partial\theta = (\partial r_k/\partial\theta)\,h_k$, and
    /// $\langle r_kx, r_ly\rangle = \beta(r_k, r_l)\langle x, y\rangle$ with the kernel's
    /// mixed partials for $\langle x, y\rangle$. Equal to the (k, l) block of
    /// `evaluate(initial_alpha, true).hessian` when [`Self::at_truth`].
    pub fn gram_block(&self, k: usize, l: usize) -> Mat<f64> {
        let (mk, ml) = (&self.model[k], &self.model[l]);
        let g = kernel_jet(self.kernel, mk.a, ml.a, false);
        let (rk, rl) = (self.residue(&mk.theta), self.residue(&ml.theta));
        let dk: Vec<Vec<f64>> = (0..mk.theta.len()).map(|a| self.d_residue(&mk.theta, a)).collect();
        let dl: Vec<Vec<f64>> = (0..ml.theta.len()).map(|a| self.d_residue(&ml.theta, a)).collect();
        let rows: Vec<usize> = (0..self.index[k].len())
            .filter(|&s| self.index[k][s].is_some())
            .collect();
        let cols: Vec<usize> = (0..self.index[l].len())
            .filter(|&s| self.index[l][s].is_some())
            .collect();
        let b_rr = self.beta(&rk, &rl);
        Mat::from_fn(rows.len(), cols.len(), |i, j| {
            let (s, t) = (rows[i], cols[j]);
            match (s < 2, t < 2) {
                (true, true) => b_rr * g.h[s][2 + t],
                (true, false) => self.beta(&rk, &dl[t - 2]) * g.g[s],
                (false, true) => self.beta(&dk[s - 2], &rl) * g.g[2 + t],
                (false, false) => self.beta(&dk[s - 2], &dl[t - 2]) * g.v,
            }
        })
    }

    /// Whether every identification-model mode at α is asymptotically stable
    /// ($\omega^2 > 0$, $2\zeta\omega > 0$), the domain where $J$ is the $H_2$ expression
    /// (the report: "the model must be asymptotically stable").
    pub fn in_domain(&self, alpha: &[f64]) -> bool {
        self.modes_at(alpha)
            .iter()
            .all(|m| m.a.0 > 0.0 && m.a.1 > 0.0 && m.a.0.is_finite() && m.a.1.is_finite())
    }

    /// $J(\alpha)$ only; $+\infty$ outside the stable domain ([`Self::in_domain`]).
    pub fn value(&self, alpha: &[f64]) -> f64 {
        if !self.in_domain(alpha) {
            return f64::INFINITY;
        }
        let modes = self.modes_at(alpha);
        let res: Vec<Vec<f64>> = modes.iter().map(|m| self.residue(&m.theta)).collect();
        let s = 1.0 + self.eps;
        let mut v = self.truth_const;
        for (k, mk) in modes.iter().enumerate() {
            for (l, ml) in modes.iter().enumerate().skip(k) {
                let w = if k == l { 0.5 } else { 1.0 };
                v += w * self.beta(&res[k], &res[l]) * kernel_value(self.kernel, mk.a, ml.a);
            }
            for (t, tm) in self.truth.iter().enumerate() {
                v -= s * self.beta(&self.truth_res[t], &res[k]) * kernel_value(self.kernel, tm.a, mk.a);
            }
        }
        v
    }

    /// $J$, $\nabla J$ and (if `hessian`) $\nabla^2 J$ at α.
    pub fn evaluate(&self, alpha: &[f64], hessian: bool) -> Evaluation {
        let modes = self.modes_at(alpha);
        let nm = modes.len();
        // Slots per mode: 0 = a0, 1 = a1, 2.. = θ. Full (slot) gradient/Hessian first.
        let nslot: Vec<usize> = modes.iter().map(|m| 2 + m.theta.len()).collect();
        let mut offset = Vec::with_capacity(nm);
        let mut total = 0;
        for n in &nslot {
            offset.push(total);
            total += n;
        }
        let mut gz = vec![0.0; total];
        let mut hz = if hessian {
            Some(Mat::<f64>::zeros(total, total))
        } else {
            None
        };
        let res: Vec<Vec<f64>> = modes.iter().map(|m| self.residue(&m.theta)).collect();
        let dres: Vec<Vec<Vec<f64>>> = modes
            .iter()
            .map(|m| (0..m.theta.len()).map(|a| self.d_residue(&m.theta, a)).collect())
            .collect();
        let nth = modes.first().map_or(0, |m| m.theta.len());
        let d2: Vec<Vec<Option<Vec<f64>>>> = (0..nth)
            .map(|a| (0..nth).map(|b| self.d2_residue(a, b)).collect())
            .collect();
        let s = 1.0 + self.eps;
        let mut value = self.truth_const;

        // Model–model pairs.
        for k in 0..nm {
            for l in k..nm {
                let same = k == l;
                let w = if same { 0.5 } else { 1.0 };
                let g = kernel_jet(self.kernel, modes[k].a, modes[l].a, same);
                let beta = self.beta(&res[k], &res[l]);
                value += w * beta * g.v;
                let ok = offset[k];
                let ol = offset[l];
                let nk = modes[k].theta.len();
                let nl = modes[l].theta.len();
                // dβ/dθ
                let db_k: Vec<f64> = (0..nk)
                    .map(|a| {
                        if same {
                            2.0 * self.beta(&dres[k][a], &res[k])
                        } else {
                            self.beta(&dres[k][a], &res[l])
                        }
                    })
                    .collect();
                let db_l: Vec<f64> = if same {
                    Vec::new()
                } else {
                    (0..nl).map(|b| self.beta(&res[k], &dres[l][b])).collect()
                };
                // gradient
                gz[ok] += w * beta * g.g[0];
                gz[ok + 1] += w * beta * g.g[1];
                for a in 0..nk {
                    gz[ok + 2 + a] += w * db_k[a] * g.v;
                }
                if !same {
                    gz[ol] += w * beta * g.g[2];
                    gz[ol + 1] += w * beta * g.g[3];
                    for b in 0..nl {
                        gz[ol + 2 + b] += w * db_l[b] * g.v;
                    }
                }
                if let Some(h) = hz.as_mut() {
                    // a–a blocks
                    let jk = [ok, ok + 1];
                    let jl = [ol, ol + 1];
                    for i in 0..2 {
                        for j in 0..2 {
                            h[(jk[i], jk[j])] += w * beta * g.h[i][j];
                            if !same {
                                h[(jl[i], jl[j])] += w * beta * g.h[2 + i][2 + j];
                                h[(jk[i], jl[j])] += w * beta * g.h[i][2 + j];
                                h[(jl[j], jk[i])] += w * beta * g.h[i][2 + j];
                            }
                        }
                    }
                    // a–θ blocks
                    for i in 0..2 {
                        for a in 0..nk {
                            let v = w * db_k[a] * g.g[i];
                            h[(jk[i], ok + 2 + a)] += v;
                            h[(ok + 2 + a, jk[i])] += v;
                        }
                        if !same {
                            for a in 0..nk {
                                let v = w * db_k[a] * g.g[2 + i];
                                h[(jl[i], ok + 2 + a)] += v;
                                h[(ok + 2 + a, jl[i])] += v;
                            }
                            for b in 0..nl {
                                let v = w * db_l[b] * g.g[i];
                                h[(jk[i], ol + 2 + b)] += v;
                                h[(ol + 2 + b, jk[i])] += v;
                                let v = w * db_l[b] * g.g[2 + i];
                                h[(jl[i], ol + 2 + b)] += v;
                                h[(ol + 2 + b, jl[i])] += v;
                            }
                        }
                    }
                    // θ–θ blocks
                    if same {
                        for a in 0..nk {
                            for b in 0..nk {
                                let mut d2b = 2.0 * self.beta(&dres[k][a], &dres[k][b]);
                                if let Some(m2) = &d2[a][b] {
                                    d2b += 2.0 * self.beta(m2, &res[k]);
                                }
                                h[(ok + 2 + a, ok + 2 + b)] += w * d2b * g.v;
                            }
                        }
                    } else {
                        for a in 0..nk {
                            for b in 0..nk {
                                if let Some(m2) = &d2[a][b] {
                                    h[(ok + 2 + a, ok + 2 + b)] += w * self.beta(m2, &res[l]) * g.v;
                                }
                            }
                        }
                        for a in 0..nl {
                            for b in 0..nl {
                                if let Some(m2) = &d2[a][b] {
                                    h[(ol + 2 + a, ol + 2 + b)] += w * self.beta(&res[k], m2) * g.v;
                                }
                            }
                        }
                        for a in 0..nk {
                            for b in 0..nl {
                                let v = w * self.beta(&dres[k][a], &dres[l][b]) * g.v;
                                h[(ok + 2 + a, ol + 2 + b)] += v;
                                h[(ol + 2 + b, ok + 2 + a)] += v;
                            }
                        }
                    }
                }
            }
        }

        // Truth–model pairs: −(1+ε) β^c g (5-17, last term).
        for (t, tm) in self.truth.iter().enumerate() {
            for (l, ml) in modes.iter().enumerate() {
                let w = -s;
                let g: Jet = kernel_jet(self.kernel, tm.a, ml.a, false);
                let beta = self.beta(&self.truth_res[t], &res[l]);
                value += w * beta * g.v;
                let ol = offset[l];
                let nl = ml.theta.len();
                let db: Vec<f64> = (0..nl).map(|b| self.beta(&self.truth_res[t], &dres[l][b])).collect();
                gz[ol] += w * beta * g.g[2];
                gz[ol + 1] += w * beta * g.g[3];
                for b in 0..nl {
                    gz[ol + 2 + b] += w * db[b] * g.v;
                }
                if let Some(h) = hz.as_mut() {
                    let jl = [ol, ol + 1];
                    for i in 0..2 {
                        for j in 0..2 {
                            h[(jl[i], jl[j])] += w * beta * g.h[2 + i][2 + j];
                        }
                        for b in 0..nl {
                            let v = w * db[b] * g.g[2 + i];
                            h[(jl[i], ol + 2 + b)] += v;
                            h[(ol + 2 + b, jl[i])] += v;
                        }
                    }
                    for a in 0..nl {
                        for b in 0..nl {
                            if let Some(m2) = &d2[a][b] {
                                h[(ol + 2 + a, ol + 2 + b)] += w * self.beta(&self.truth_res[t], m2) * g.v;
                            }
                        }
                    }
                }
            }
        }

        // Reduce slots to α (selection, plus the tied damping of `fixed_damping_ratio`:
        // a1 = 2ζ√a0, a1' = ζ/√a0, a1'' = −ζ/(2 a0^{3/2})).
        let np = self.params.len();
        let mut jac: Vec<Vec<(usize, f64)>> = vec![Vec::new(); np]; // α_p → [(slot, ∂z/∂α_p)]
        let mut curv: Vec<(usize, usize, f64)> = Vec::new(); // (p, slot, ∂²z/∂α_p²)
        for (mi, m) in modes.iter().enumerate() {
            for (sl, idx) in self.index[mi].iter().enumerate() {
                if let Some(p) = idx {
                    jac[*p].push((offset[mi] + sl, 1.0));
                    if sl == 0
                        && let Some(z) = m.zeta_fixed
                    {
                        let x = m.a.0;
                        jac[*p].push((offset[mi] + 1, z / x.sqrt()));
                        curv.push((*p, offset[mi] + 1, -z / (2.0 * x.powf(1.5))));
                    }
                }
            }
        }
        let gradient: Vec<f64> = jac.iter().map(|js| js.iter().map(|&(s, d)| d * gz[s]).sum()).collect();
        let hessian = hz.map(|h| {
            let mut ha = Mat::<f64>::zeros(np, np);
            for p in 0..np {
                for q in 0..np {
                    let mut v = 0.0;
                    for &(sp, dp) in &jac[p] {
                        for &(sq, dq) in &jac[q] {
                            v += dp * dq * h[(sp, sq)];
                        }
                    }
                    ha[(p, q)] = v;
                }
            }
            for &(p, s, d2z) in &curv {
                ha[(p, p)] += d2z * gz[s];
            }
            ha
        });
        Evaluation {
            value,
            gradient,
            hessian,
        }
    }
}

fn outer(c: &[f64], b: &[f64]) -> Vec<f64> {
    let mut r = Vec::with_capacity(c.len() * b.len());
    for &ci in c {
        for &bj in b {
            r.push(ci * bj);
        }
    }
    r
}

/// Inverse of a symmetric positive definite Hessian with Jacobi (unit-diagonal) scaling,
/// as the report's NR loop does ("appropriate scaling ... ones along the diagonal").
///
/// Returns the inverse and the 1-norm condition number of the scaled matrix.
pub fn spd_inverse(h: &Mat<f64>) -> Result<(Mat<f64>, f64), IdentError> {
    let n = h.nrows();
    let mut d = vec![0.0; n];
    for i in 0..n {
        let hii = h[(i, i)];
        if !(hii > 0.0 && hii.is_finite()) {
            return Err(IdentError::NotPositiveDefinite(format!(
                "diagonal element {i} is {hii}"
            )));
        }
        d[i] = 1.0 / hii.sqrt();
    }
    let hs = Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (h[(i, j)] + h[(j, i)]) * d[i] * d[j]);
    let llt = match hs.llt(faer::Side::Lower) {
        Ok(l) => l,
        Err(_) => {
            let lo = hs
                .self_adjoint_eigenvalues(faer::Side::Lower)
                .map(|ev| ev.iter().copied().fold(f64::INFINITY, f64::min))
                .unwrap_or(f64::NAN);
            return Err(IdentError::NotPositiveDefinite(format!(
                "smallest eigenvalue of the scaled Hessian is {lo:.3e}"
            )));
        }
    };
    let inv_s = faer::linalg::solvers::DenseSolveCore::inverse(&llt);
    // 1-norm condition number of the scaled Hessian (exact, from the explicit inverse).
    let norm1 = |m: &Mat<f64>| {
        (0..n)
            .map(|j| (0..n).map(|i| m[(i, j)].abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    let cond = norm1(&hs) * norm1(&inv_s);
    let inv = Mat::<f64>::from_fn(n, n, |i, j| inv_s[(i, j)] * d[i] * d[j]);
    Ok((inv, cond))
}

/// Exact stochastic errors due to measurement noise of one parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExactParamError {
    /// Parameter.
    pub id: ParamId,
    /// Nominal value.
    pub nominal: f64,
    /// Absolute 1σ error after $T_{ID}$.
    pub abs: f64,
}

/// Stochastic errors due to measurement noise from the exact Hessian at α (usually α*):
/// $\sigma_p = \sqrt{[\nabla^2J]^{-1}_{pp}/T_{ID}}$, with optional per-parameter scale
/// factors (the Section 5 substitutions for other test signals/measurements).
pub fn exact_errors(
    lik: &ExpectedLikelihood,
    alpha: &[f64],
    t_id_s: f64,
) -> Result<(Vec<ExactParamError>, f64), IdentError> {
    let ev = lik.evaluate(alpha, true);
    let h = ev.hessian.expect("requested");
    let (inv, cond) = spd_inverse(&h)?;
    let out = lik
        .params()
        .iter()
        .enumerate()
        .map(|(p, id)| ExactParamError {
            id: *id,
            nominal: alpha[p],
            abs: (inv[(p, p)] / t_id_s).sqrt(),
        })
        .collect();
    Ok((out, cond))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModalModel;

    fn model(modes: &[(f64, f64, Vec<f64>, Vec<f64>)], ilas: bool) -> ModalModel {
        let ni = modes[0].2.len();
        let no = if ilas { ni } else { modes[0].3.len() };
        let list = |v: &[f64]| v.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(", ");
        let mut text =
            format!("name = \"t\"\ntitle = \"t\"\nilas = {ilas}\n[provenance]\ndocument = \"test\"\nseed = \"none\"\n");
        for i in 0..ni {
            text += &format!("[[inputs]]\nname = \"u{i}\"\nunit = \"N\"\n");
        }
        for i in 0..no {
            text += &format!("[[outputs]]\nname = \"y{i}\"\nunit = \"m\"\nkind = \"position\"\n");
        }
        for (k, (w, z, b, c)) in modes.iter().enumerate() {
            let c = if ilas {
                "\"b\"".to_string()
            } else {
                format!("[{}]", list(c))
            };
            text += &format!(
                "[[modes]]\nid = {}\nomega_rad_per_s = {w:e}\nzeta = {z:e}\nb = [{}]\nc = {c}\n",
                k + 1,
                list(b)
            );
        }
        ModalModel::from_toml_str(&text).unwrap()
    }

    fn check_derivatives(lik: &ExpectedLikelihood, alpha: &[f64]) {
        let ev = lik.evaluate(alpha, true);
        assert!((ev.value - lik.value(alpha)).abs() <= 1e-12 * lik.value(alpha).abs().max(1e-300) + 1e-300);
        let h = ev.hessian.unwrap();
        for p in 0..alpha.len() {
            let step = 1e-5 * alpha[p].abs().max(1e-8);
            let mut ap = alpha.to_vec();
            let mut am = alpha.to_vec();
            ap[p] += step;
            am[p] -= step;
            let fd = (lik.value(&ap) - lik.value(&am)) / (2.0 * step);
            let gp = lik.evaluate(&ap, false).gradient;
            let gm = lik.evaluate(&am, false).gradient;
            // Central differences: truncation O(step²) ~ 1e-10 relative, rounding
            // O(u·|J|/step); the tolerance covers both with a margin of ~100.
            let scale_g = ev.gradient.iter().map(|x| x.abs()).fold(0.0, f64::max);
            assert!(
                (ev.gradient[p] - fd).abs() <= 1e-5 * scale_g,
                "grad[{p}] {} vs {fd}",
                ev.gradient[p]
            );
            for q in 0..alpha.len() {
                let fd2 = (gp[q] - gm[q]) / (2.0 * step);
                let scale = (h[(p, p)].abs() * h[(q, q)].abs()).sqrt();
                assert!(
                    (h[(q, p)] - fd2).abs() <= 1e-5 * scale,
                    "hess[{q},{p}] {} vs {fd2}",
                    h[(q, p)]
                );
            }
        }
    }

    #[test]
    fn derivatives_match_finite_differences_nonilas() {
        let truth = model(
            &[
                (2.0, 0.02, vec![1.0, 0.3], vec![0.5, -0.8, 0.2]),
                (2.3, 0.03, vec![-0.4, 0.9], vec![0.1, 0.7, 0.6]),
                (5.0, 0.05, vec![0.2, 0.2], vec![1.0, 0.1, -0.3]),
            ],
            false,
        );
        // Identification model: two modes, perturbed away from the truth.
        let mut id = truth.with_modes(&[1, 2]);
        id.modes[0].omega_rad_per_s *= 1.01;
        id.modes[1].zeta *= 1.3;
        id.modes[1].b[1] *= 0.9;
        for kernel in [
            Kernel::Position,
            Kernel::Rate,
            Kernel::Acceleration { sample_time_s: 0.05 },
        ] {
            let opts = ExactOptions {
                kernel,
                ..ExactOptions::position(2.0, 0.5)
            };
            let lik = ExpectedLikelihood::new(&truth, &id, &opts).unwrap();
            assert_eq!(lik.params().len(), 2 * (2 + 5 - 1));
            let a0 = lik.initial_alpha();
            check_derivatives(&lik, &a0);
        }
    }

    #[test]
    fn derivatives_match_finite_differences_ilas_siso_and_tied_damping() {
        let truth = model(
            &[
                (1.0, 0.05, vec![1.0, 0.2], vec![0.0, 0.0]),
                (1.2, 0.05, vec![0.3, -0.7], vec![0.0, 0.0]),
            ],
            true,
        );
        let mut id = truth.clone();
        id.modes[0].omega_rad_per_s = 1.03;
        let lik = ExpectedLikelihood::new(&truth, &id, &ExactOptions::position(1.0, 1.0)).unwrap();
        check_derivatives(&lik, &lik.initial_alpha());
        let siso = model(
            &[(1.0, 0.05, vec![1.0], vec![2.0]), (3.0, 0.05, vec![0.5], vec![1.0])],
            false,
        );
        let mut id = siso.with_modes(&[1]);
        id.modes[0].omega_rad_per_s = 0.98;
        for tied in [false, true] {
            let opts = ExactOptions {
                fixed_damping_ratio: tied,
                test_correlation: 0.1,
                ..ExactOptions::position(1.0, 1.0)
            };
            let lik = ExpectedLikelihood::new(&siso, &id, &opts).unwrap();
            assert_eq!(lik.params().len(), if tied { 2 } else { 3 });
            check_derivatives(&lik, &lik.initial_alpha());
        }
    }

    #[test]
    fn zero_bias_and_psd_hessian_at_truth() {
        let truth = model(
            &[
                (2.0, 0.005, vec![1.0, 0.3, 0.1], vec![0.5, -0.8, 0.2]),
                (3.0, 0.005, vec![-0.4, 0.9, 0.0], vec![0.1, 0.7, 0.6]),
            ],
            false,
        );
        let lik = ExpectedLikelihood::new(&truth, &truth, &ExactOptions::position(4e-2, 1e-14)).unwrap();
        let a = lik.initial_alpha();
        let ev = lik.evaluate(&a, true);
        // J(α*) = 0 and ∇J(α*) = 0 exactly up to rounding of the cancelling sums.
        let scale = lik.evaluate(&a, false).gradient.len() as f64;
        assert!(ev.value.abs() <= 1e-12 * lik.truth_const, "J(α*) = {}", ev.value);
        let h = ev.hessian.unwrap();
        for (p, g) in ev.gradient.iter().enumerate() {
            assert!(
                g.abs() <= 1e-10 * h[(p, p)].abs().sqrt() * lik.truth_const.sqrt() * scale,
                "grad[{p}] = {g}"
            );
        }
        assert!(spd_inverse(&h).is_ok());
    }
}
