//! $I^*(\alpha)$ with a steady-state Kalman filter: fast block path and dense reference.
//!
//! # Method (fast path)
//! With the truth block diagonal ($A_* = \operatorname{diag}A_i$), the augmented covariance
//! splits into the truth part $X_{**}$ (computed once: $\tfrac12n_*^2$ Stein equations of size
//! 2×2), the cross-covariance $X_{*m}$ and the model part $X_{mm}$. With $N = AKC_*$,
//! $M = A(I-KC)$, $L = AK$:
//! $$X_{*m,i} = A_iX_{*m,i}M^T + A_i(X_{**}N^T)_i + B_iU_dB^T\quad(\text{one }2\times2n\text{ Stein equation per truth mode})$$
//! $$X_{mm} = MX_{mm}M^T + NX_{**}N^T + NX_{*m}M^T + MX_{*m}^TN^T + BU_dB^T + LR_d^*L^T$$
//! $$S^* = C_*X_{**}C_*^T - C_*X_{*m}C^T - CX_{*m}^TC_*^T + CX_{mm}C^T + R_d^*.$$
//! The dense path solves the $2(n_*+n)$ augmented equation (4-12c)′ directly; the two agree
//! to rounding (test: 1e-10 relative).

use super::discrete::{DiscreteModal, ModeBlock};
use super::{KalmanSetup, LikelihoodError};
use crate::linalg::lyapunov::dlyap;
use crate::linalg::riccati::dare_g_fast;
use crate::model::ModalModel;
use faer::Mat;
use faer::linalg::solvers::Solve;

/// The model's steady-state filter: gain $K$, residual covariance $S$, predictor gain
/// $L = AK$, estimate transition $M = A(I-KC)$.
type FilterParts = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>);

/// The truth with everything that does not depend on the identification model.
#[derive(Debug, Clone)]
pub struct KalmanLikelihood {
    setup: KalmanSetup,
    truth: DiscreteModal,
    /// $U_d$, $W_d^*$, $R_d$ (scalars × I).
    ud: f64,
    wd_truth: f64,
    rd: f64,
    /// $X_{**}$ (2n* × 2n*).
    x_tt: Mat<f64>,
    /// $C_*$ (n_o × 2n*).
    c_truth: Mat<f64>,
    /// $C_*X_{**}C_*^T$.
    cxc: Mat<f64>,
}

/// The parts of one evaluation.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// $I^*$.
    pub i_star: f64,
    /// Predicted residual covariance $S$.
    pub s: Mat<f64>,
    /// Actual residual covariance $S^*$.
    pub s_star: Mat<f64>,
    /// Filter gain $K$ (2n × n_o; zero without a filter).
    pub k: Mat<f64>,
}

/// Solves $X = A X M^T + Q$ for $A$ 2×2, $M$ $m\times m$, $Q$ 2×m by the Kronecker form
/// $(I - M\otimes A)\,\mathrm{vec}X = \mathrm{vec}\,Q$ (size $2m$).
fn stein_2xm(a: &Mat<f64>, m: &Mat<f64>, q: &Mat<f64>) -> Result<Mat<f64>, LikelihoodError> {
    let mm = m.nrows();
    let n = 2 * mm;
    // column-major vec: index (i, j) ↦ i + 2j.
    let big = Mat::<f64>::from_fn(n, n, |r, s| {
        let (i, j) = (r % 2, r / 2);
        let (k, l) = (s % 2, s / 2);
        let kron = m[(j, l)] * a[(i, k)];
        (if r == s { 1.0 } else { 0.0 }) - kron
    });
    let rhs = Mat::<f64>::from_fn(n, 1, |r, _| q[(r % 2, r / 2)]);
    let x = big.partial_piv_lu().solve(&rhs);
    if !x.norm_max().is_finite() {
        return Err(LikelihoodError::Linalg(crate::linalg::LinalgError::Singular {
            what: "Stein operator (λ(A)·λ(M) ≈ 1)",
            detail: String::new(),
        }));
    }
    Ok(Mat::from_fn(2, mm, |i, j| x[(i + 2 * j, 0)]))
}

fn eye_scaled(n: usize, s: f64) -> Mat<f64> {
    Mat::<f64>::identity(n, n) * s
}

fn symmetric(m: Mat<f64>) -> Mat<f64> {
    let n = m.nrows();
    Mat::from_fn(n, n, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]))
}

impl KalmanLikelihood {
    /// Samples the truth and computes its state covariance $X_{**}$ (with $U_d + W_d^*$).
    pub fn new(truth: &ModalModel, setup: &KalmanSetup) -> Result<Self, LikelihoodError> {
        setup.validate()?;
        for m in &truth.modes {
            if !(m.omega_rad_per_s > 0.0 && m.zeta > 0.0) {
                return Err(LikelihoodError::InvalidModel(format!(
                    "truth mode {}: ω = {}, ζ = {}: the steady-state likelihood needs a stable truth (ζω > 0)",
                    m.id, m.omega_rad_per_s, m.zeta
                )));
            }
        }
        let t = setup.sample_time_s;
        let dm = DiscreteModal::new(truth, t, setup.discretization)?;
        let (ud, wd_truth, rd) = (setup.u0 / t, setup.w0_truth / t, setup.r0 / t);
        let nt = dm.n_states();
        let mut x_tt = Mat::<f64>::zeros(nt, nt);
        let q_in = ud + wd_truth;
        for (i, bi) in dm.blocks.iter().enumerate() {
            for (j, bj) in dm.blocks.iter().enumerate().skip(i) {
                let q = &bi.b * bj.b.transpose() * q_in;
                let x = stein_2xm(&bi.a, &bj.a, &q)?;
                for r in 0..2 {
                    for s in 0..2 {
                        x_tt[(2 * i + r, 2 * j + s)] = x[(r, s)];
                        x_tt[(2 * j + s, 2 * i + r)] = x[(r, s)];
                    }
                }
            }
        }
        let c_truth = dm.c();
        let cxc = symmetric(&c_truth * &x_tt * c_truth.transpose());
        Ok(KalmanLikelihood {
            setup: *setup,
            truth: dm,
            ud,
            wd_truth,
            rd,
            x_tt,
            c_truth,
            cxc,
        })
    }

    /// The setup.
    pub fn setup(&self) -> &KalmanSetup {
        &self.setup
    }

    /// Number of truth modes.
    pub fn n_truth_modes(&self) -> usize {
        self.truth.blocks.len()
    }

    fn check_model(&self, model: &ModalModel) -> Result<DiscreteModal, LikelihoodError> {
        if model.n_inputs() != self.truth.n_in || model.n_outputs() != self.truth.n_out {
            return Err(LikelihoodError::InvalidModel(format!(
                "identification model has {}×{} channels, truth {}×{}",
                model.n_outputs(),
                model.n_inputs(),
                self.truth.n_out,
                self.truth.n_in
            )));
        }
        for m in &model.modes {
            if !(m.omega_rad_per_s > 0.0 && m.zeta > 0.0 && m.omega_rad_per_s.is_finite() && m.zeta.is_finite()) {
                return Err(LikelihoodError::InvalidModel(format!(
                    "identification mode {}: ω = {}, ζ = {}: must be stable (ζω > 0)",
                    m.id, m.omega_rad_per_s, m.zeta
                )));
            }
        }
        DiscreteModal::new(model, self.setup.sample_time_s, self.setup.discretization)
    }

    /// The model's steady-state filter: (K, S, L = AK, M = A(I − KC)).
    fn filter(&self, md: &DiscreteModal) -> Result<FilterParts, LikelihoodError> {
        let (a, b, c) = (md.a(), md.b(), md.c());
        let (n, no) = (md.n_states(), md.n_out);
        let rd = eye_scaled(no, self.rd);
        if self.setup.w0_filter == 0.0 {
            return Ok((Mat::zeros(n, no), rd, Mat::zeros(n, no), a));
        }
        // Filter DARE Σ = AΣAᵀ + BW_dBᵀ − AΣCᵀ(CΣCᵀ + R_d)⁻¹CΣAᵀ in G-form (dual of the
        // control DARE): A → Aᵀ, G = CᵀR_d⁻¹C, Q = BW_dBᵀ; doubling only (small, repeated).
        let wd = self.setup.w0_filter / self.setup.sample_time_s;
        let g = c.transpose() * &c * (1.0 / self.rd);
        let q = symmetric(&b * b.transpose() * wd);
        let sigma = dare_g_fast(&a.transpose().to_owned(), &g, &q)?;
        let s = symmetric(&c * &sigma * c.transpose() + &rd);
        let kt = s.partial_piv_lu().solve(&c * &sigma);
        let k = kt.transpose().to_owned();
        let l = &a * &k;
        let m = &a - &l * &c;
        let _ = n;
        Ok((k, s, l, m))
    }

    fn finish(&self, s: Mat<f64>, s_star: Mat<f64>, k: Mat<f64>) -> Result<Evaluation, LikelihoodError> {
        let llt = s.llt(faer::Side::Lower).map_err(|_| {
            LikelihoodError::Linalg(crate::linalg::LinalgError::Singular {
                what: "residual covariance S",
                detail: String::new(),
            })
        })?;
        let l = llt.L();
        let log_det: f64 = (0..s.nrows()).map(|i| 2.0 * l[(i, i)].ln()).sum();
        let sinv_sstar = llt.solve(&s_star);
        let tr: f64 = (0..s.nrows()).map(|i| sinv_sstar[(i, i)]).sum();
        Ok(Evaluation {
            i_star: 0.5 * log_det + 0.5 * tr,
            s,
            s_star,
            k,
        })
    }

    /// $I^*$ of the identification model `model` (its modes' ω, ζ, b, c) — fast path.
    pub fn evaluate(&self, model: &ModalModel) -> Result<Evaluation, LikelihoodError> {
        let md = self.check_model(model)?;
        let (k, s, l, mcl) = self.filter(&md)?;
        let (b, c) = (md.b(), md.c());
        let n = md.n_states();
        let nt = self.truth.n_states();
        let n_mat = &l * &self.c_truth; // N = AKC* (n × nt)
        let p = &self.x_tt * n_mat.transpose(); // X** Nᵀ (nt × n)
        let bub = b.transpose() * self.ud; // U_d Bᵀ (ni × n)
        let mut x_tm = Mat::<f64>::zeros(nt, n);
        for (i, bl) in self.truth.blocks.iter().enumerate() {
            let pi = Mat::from_fn(2, n, |r, s| p[(2 * i + r, s)]);
            let q = &bl.a * &pi + &bl.b * &bub;
            let x = stein_2xm(&bl.a, &mcl, &q)?;
            for r in 0..2 {
                for s in 0..n {
                    x_tm[(2 * i + r, s)] = x[(r, s)];
                }
            }
        }
        let nxm = &n_mat * &x_tm; // N X*m (n × n)
        let q_m =
            &n_mat * &p + &nxm * mcl.transpose() + &mcl * nxm.transpose() + &b * &bub + &l * l.transpose() * self.rd;
        let x_mm = dlyap(&mcl, &symmetric(q_m))?;
        let cross = &self.c_truth * &x_tm * c.transpose();
        let s_star =
            &self.cxc - &cross - cross.transpose() + &c * &x_mm * c.transpose() + eye_scaled(md.n_out, self.rd);
        self.finish(s, symmetric(s_star), k)
    }

    /// $I^*$ by the dense augmented equation (4-12c)′ (reference for the fast path).
    pub fn evaluate_dense(&self, model: &ModalModel) -> Result<Evaluation, LikelihoodError> {
        let md = self.check_model(model)?;
        let (k, s, l, mcl) = self.filter(&md)?;
        let (at, bt, ct) = (self.truth.a(), self.truth.b(), self.truth.c());
        let (b, c) = (md.b(), md.c());
        let (nt, n) = (self.truth.n_states(), md.n_states());
        let na = nt + n;
        let n_mat = &l * &ct;
        let abar = Mat::<f64>::from_fn(na, na, |i, j| match (i < nt, j < nt) {
            (true, true) => at[(i, j)],
            (true, false) => 0.0,
            (false, true) => n_mat[(i - nt, j)],
            (false, false) => mcl[(i - nt, j - nt)],
        });
        let bbar = Mat::<f64>::from_fn(na, md.n_in, |i, j| if i < nt { bt[(i, j)] } else { b[(i - nt, j)] });
        let qw = &bt * bt.transpose() * self.wd_truth;
        let qv = &l * l.transpose() * self.rd;
        let qbar = Mat::<f64>::from_fn(na, na, |i, j| match (i < nt, j < nt) {
            (true, true) => qw[(i, j)],
            (false, false) => qv[(i - nt, j - nt)],
            _ => 0.0,
        });
        let q = symmetric(&bbar * bbar.transpose() * self.ud + qbar);
        let mut xbar = dlyap(&abar, &q)?;
        // One step of iterative refinement: the reference should be as accurate as the
        // conditioning allows (the Stein operator has κ ~ 1/(2ζωT) ~ 1e4 here).
        let res = symmetric(&abar * &xbar * abar.transpose() + &q - &xbar);
        xbar = &xbar + dlyap(&abar, &res)?;
        let cbar = Mat::<f64>::from_fn(md.n_out, na, |i, j| if j < nt { ct[(i, j)] } else { -c[(i, j - nt)] });
        let s_star = &cbar * &xbar * cbar.transpose() + eye_scaled(md.n_out, self.rd);
        self.finish(s, symmetric(s_star), k)
    }

    /// The truth's sampled blocks.
    pub fn truth_blocks(&self) -> &[ModeBlock] {
        &self.truth.blocks
    }
}
