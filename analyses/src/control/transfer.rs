//! Transfer matrices at complex frequencies and the small dense complex kernels of the
//! loop analyses.
//!
//! # Purpose
//! The Nyquist test of ACOSS-16 evaluates the truth "as the sum of the contributions of
//! each of the … second-order modes" and the compensator from its state space, never the
//! big closed-loop matrix. [`Transfer`] is that interface: [`ModalPlant`] sums the modes
//! (4-3); [`SsTransfer`] evaluates $C(sI-A)^{-1}B + D$ from a diagonalisation computed once
//! (partial fractions $\sum_i (Cv_i)(w_i^\mathsf{T}B)/(s-\lambda_i)$), falling back to
//! the Hessenberg solve of [`crate::lti::ss::SsResponse`] when the eigenvectors are
//! ill-conditioned.
//!
//! # Tolerances
//! The diagonal form is used when $\kappa_1(V) \le 10^8$; it then loses at most
//! $\sim\kappa_1(V)\,u \approx 2\cdot10^{-8}$ relative, far below what the Nyquist
//! certification (phase steps of π/8) or the plotted singular values need.

use super::ControlError;
use crate::freq::ModalResponse;
use crate::linalg::c64;
use crate::lti::ss::{SsResponse, StateSpace};
use crate::lti::zeros::poles;
use crate::model::ModalModel;
use faer::Mat;
use faer::linalg::solvers::Solve;

/// A transfer matrix $G(s)$ ($p\times m$, column-major).
pub trait Transfer: Sync {
    /// Outputs $p$.
    fn n_outputs(&self) -> usize;
    /// Inputs $m$.
    fn n_inputs(&self) -> usize;
    /// Writes $G(s)$ into `out` (length $pm$).
    fn eval_into(&self, s: c64, out: &mut [c64]);
    /// $G(s)$.
    fn eval(&self, s: c64) -> Vec<c64> {
        let mut out = vec![c64::new(0.0, 0.0); self.n_outputs() * self.n_inputs()];
        self.eval_into(s, &mut out);
        out
    }
    /// The poles (with multiplicity).
    fn poles(&self) -> &[c64];
    /// A state-space realisation (for the closed-loop eigenvalue check).
    fn state_space(&self) -> StateSpace;
}

/// The roots of $s^2 + 2\zeta\omega s + \omega^2$.
pub fn mode_poles(omega: f64, zeta: f64) -> [c64; 2] {
    if zeta < 1.0 {
        let re = -zeta * omega;
        let im = omega * (1.0 - zeta * zeta).sqrt();
        [c64::new(re, im), c64::new(re, -im)]
    } else {
        let d = omega * (zeta * zeta - 1.0).sqrt();
        [c64::new(-zeta * omega + d, 0.0), c64::new(-zeta * omega - d, 0.0)]
    }
}

/// A modal model evaluated as the sum of its modes.
#[derive(Debug, Clone)]
pub struct ModalPlant {
    model: ModalModel,
    resp: ModalResponse,
    poles: Vec<c64>,
}

impl ModalPlant {
    /// Wraps a validated modal model.
    pub fn new(model: &ModalModel) -> Self {
        let poles = model
            .modes
            .iter()
            .flat_map(|m| mode_poles(m.omega_rad_per_s, m.zeta))
            .collect();
        ModalPlant {
            model: model.clone(),
            resp: ModalResponse::new(model),
            poles,
        }
    }

    /// The model.
    pub fn model(&self) -> &ModalModel {
        &self.model
    }
}

impl Transfer for ModalPlant {
    fn n_outputs(&self) -> usize {
        self.model.n_outputs()
    }
    fn n_inputs(&self) -> usize {
        self.model.n_inputs()
    }
    fn eval_into(&self, s: c64, out: &mut [c64]) {
        self.resp.eval_s_into(s, out);
    }
    fn poles(&self) -> &[c64] {
        &self.poles
    }
    fn state_space(&self) -> StateSpace {
        StateSpace::from_modal(&self.model)
    }
}

enum Evaluator {
    /// $D + \sum_i r_i/(s - \lambda_i)$ with residues $r_i = (Cv_i)(w_i^\mathsf{T}B)$, column-major.
    Diagonal { lambda: Vec<c64>, residues: Vec<c64> },
    /// Hessenberg solve per frequency.
    Hessenberg(SsResponse),
}

/// A state-space system as a [`Transfer`].
pub struct SsTransfer {
    ss: StateSpace,
    eval: Evaluator,
    poles: Vec<c64>,
}

impl std::fmt::Debug for SsTransfer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SsTransfer")
            .field("n_states", &self.ss.n_states())
            .field("poles", &self.poles)
            .finish()
    }
}

impl SsTransfer {
    /// Prepares the evaluation (one eigendecomposition, $O(n^3)$).
    pub fn new(ss: &StateSpace) -> Result<Self, ControlError> {
        let n = ss.n_states();
        let (p, m) = (ss.n_outputs(), ss.n_inputs());
        let poles = poles(&ss.a)?;
        let diagonal = if n == 0 {
            Some(Evaluator::Diagonal {
                lambda: vec![],
                residues: vec![],
            })
        } else {
            ss.a.eigen().ok().and_then(|e| {
                let v: Mat<c64> = e.U().to_owned();
                let lambda: Vec<c64> = (0..n).map(|i| e.S()[i]).collect();
                let lu = v.partial_piv_lu();
                let vinv = lu.solve(Mat::<c64>::identity(n, n));
                let norm1 = |a: &Mat<c64>| {
                    (0..n)
                        .map(|j| (0..n).map(|i| a[(i, j)].norm()).sum::<f64>())
                        .fold(0.0, f64::max)
                };
                let cond = norm1(&v) * norm1(&vinv);
                if !(cond.is_finite() && cond <= 1e8) {
                    return None;
                }
                let bc = Mat::<c64>::from_fn(n, m, |i, j| c64::new(ss.b[(i, j)], 0.0));
                let cc = Mat::<c64>::from_fn(p, n, |i, j| c64::new(ss.c[(i, j)], 0.0));
                let wb = &vinv * &bc; // rows w_iᵀB
                let cv = &cc * &v; // columns Cv_i
                let mut residues = vec![c64::new(0.0, 0.0); n * p * m];
                for k in 0..n {
                    for j in 0..m {
                        for i in 0..p {
                            residues[k * p * m + j * p + i] = cv[(i, k)] * wb[(k, j)];
                        }
                    }
                }
                Some(Evaluator::Diagonal { lambda, residues })
            })
        };
        let eval = match diagonal {
            Some(d) => d,
            None => Evaluator::Hessenberg(SsResponse::new(ss)?),
        };
        Ok(SsTransfer {
            ss: ss.clone(),
            eval,
            poles,
        })
    }

    /// Whether the diagonal (partial-fraction) evaluation is in use.
    pub fn is_diagonal(&self) -> bool {
        matches!(self.eval, Evaluator::Diagonal { .. })
    }
}

impl Transfer for SsTransfer {
    fn n_outputs(&self) -> usize {
        self.ss.n_outputs()
    }
    fn n_inputs(&self) -> usize {
        self.ss.n_inputs()
    }
    fn eval_into(&self, s: c64, out: &mut [c64]) {
        let (p, m) = (self.ss.n_outputs(), self.ss.n_inputs());
        match &self.eval {
            Evaluator::Diagonal { lambda, residues } => {
                for j in 0..m {
                    for i in 0..p {
                        out[j * p + i] = c64::new(self.ss.d[(i, j)], 0.0);
                    }
                }
                let pm = p * m;
                for (k, &l) in lambda.iter().enumerate() {
                    let g = (s - l).inv();
                    for (o, r) in out.iter_mut().zip(&residues[k * pm..(k + 1) * pm]) {
                        *o += g * r;
                    }
                }
            }
            Evaluator::Hessenberg(r) => out.copy_from_slice(&r.eval_s(s)),
        }
    }
    fn poles(&self) -> &[c64] {
        &self.poles
    }
    fn state_space(&self) -> StateSpace {
        self.ss.clone()
    }
}

/// $C = AB$ for column-major $A$ ($p\times k$) and $B$ ($k\times m$).
pub fn matmul(a: &[c64], b: &[c64], p: usize, k: usize, m: usize) -> Vec<c64> {
    let mut c = vec![c64::new(0.0, 0.0); p * m];
    for j in 0..m {
        for l in 0..k {
            let blj = b[j * k + l];
            for i in 0..p {
                c[j * p + i] += a[l * p + i] * blj;
            }
        }
    }
    c
}

/// $I + A$ for a column-major $n\times n$ matrix.
pub fn plus_identity(a: &[c64], n: usize) -> Vec<c64> {
    let mut c = a.to_vec();
    for i in 0..n {
        c[i * n + i] += c64::new(1.0, 0.0);
    }
    c
}

/// Determinant of a column-major $n\times n$ complex matrix (LU with partial pivoting).
pub fn det(a: &[c64], n: usize) -> c64 {
    let mut w = a.to_vec();
    let mut d = c64::new(1.0, 0.0);
    for k in 0..n {
        let (piv, _) = (k..n)
            .map(|i| (i, w[k * n + i].norm()))
            .fold((k, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        if w[k * n + piv].norm() == 0.0 {
            return c64::new(0.0, 0.0);
        }
        if piv != k {
            for j in 0..n {
                w.swap(j * n + k, j * n + piv);
            }
            d = -d;
        }
        let pk = w[k * n + k];
        d *= pk;
        for i in k + 1..n {
            let f = w[k * n + i] / pk;
            if f.norm() != 0.0 {
                for j in k + 1..n {
                    let v = w[j * n + k];
                    w[j * n + i] -= f * v;
                }
            }
        }
    }
    d
}

/// Inverse of a column-major $n\times n$ complex matrix (Gauss–Jordan with partial
/// pivoting); `None` if singular to working precision.
pub fn inverse(a: &[c64], n: usize) -> Option<Vec<c64>> {
    let mut w = a.to_vec();
    let mut inv = plus_identity(&vec![c64::new(0.0, 0.0); n * n], n);
    let scale = a.iter().map(|z| z.norm()).fold(0.0, f64::max);
    for k in 0..n {
        let (piv, pn) = (k..n)
            .map(|i| (i, w[k * n + i].norm()))
            .fold((k, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        if pn <= 1e-15 * scale || pn == 0.0 {
            return None;
        }
        for j in 0..n {
            w.swap(j * n + k, j * n + piv);
            inv.swap(j * n + k, j * n + piv);
        }
        let pk = w[k * n + k].inv();
        for j in 0..n {
            w[j * n + k] *= pk;
            inv[j * n + k] *= pk;
        }
        for i in 0..n {
            if i == k {
                continue;
            }
            let f = w[k * n + i];
            if f.norm() == 0.0 {
                continue;
            }
            for j in 0..n {
                let (wk, ik) = (w[j * n + k], inv[j * n + k]);
                w[j * n + i] -= f * wk;
                inv[j * n + i] -= f * ik;
            }
        }
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> c64 {
        c64::new(re, im)
    }

    #[test]
    fn det_and_inverse_of_a_small_complex_matrix() {
        // [[1+i, 2], [3, 4−i]] column-major: det = (1+i)(4−i) − 6 = −1 + 3i.
        let a = vec![c(1.0, 1.0), c(3.0, 0.0), c(2.0, 0.0), c(4.0, -1.0)];
        let d = det(&a, 2);
        assert!((d - c(-1.0, 3.0)).norm() < 1e-14);
        let inv = inverse(&a, 2).unwrap();
        let e = matmul(&a, &inv, 2, 2, 2);
        for (k, z) in e.iter().enumerate() {
            let want = if k == 0 || k == 3 { 1.0 } else { 0.0 };
            assert!((z - c(want, 0.0)).norm() < 1e-14, "{e:?}");
        }
        assert!(inverse(&[c(1.0, 0.0), c(2.0, 0.0), c(2.0, 0.0), c(4.0, 0.0)], 2).is_none());
    }

    /// The diagonal evaluation equals the direct LU solve of (sI − A)X = B.
    #[test]
    fn ss_transfer_matches_direct_solve() {
        let a = Mat::from_fn(4, 4, |i, j| {
            [
                [-0.3, 2.0, 0.1, 0.0],
                [-2.0, -0.3, 0.0, 0.5],
                [0.2, 0.0, -1.0, 3.0],
                [0.0, 0.1, -3.0, -0.2],
            ][i][j]
        });
        let b = Mat::from_fn(4, 2, |i, j| (i + 2 * j) as f64 * 0.3 - 0.4);
        let cm = Mat::from_fn(3, 4, |i, j| ((i * 4 + j) as f64 * 0.7).sin());
        let d = Mat::from_fn(3, 2, |i, j| 0.1 * (i as f64 - j as f64));
        let ss = StateSpace::new(a, b, cm, d).unwrap();
        let t = SsTransfer::new(&ss).unwrap();
        assert!(t.is_diagonal());
        for s in [c(0.0, 0.7), c(0.1, 3.0), c(-0.5, 10.0)] {
            let x = t.eval(s);
            let y = ss.eval_s(s);
            for (u, v) in x.iter().zip(&y) {
                assert!((u - v).norm() < 1e-12 * (1.0 + v.norm()), "{u} vs {v}");
            }
        }
        assert_eq!(t.poles().len(), 4);
    }

    #[test]
    fn modal_plant_poles_are_the_mode_roots() {
        let p = mode_poles(2.0, 0.1);
        for z in p {
            assert!((z * z + z * 0.4 + 4.0).norm() < 1e-12);
        }
        let r = mode_poles(1.0, 2.0);
        for z in r {
            assert!(z.im == 0.0 && (z * z + z * 4.0 + 1.0).norm() < 1e-12);
        }
        assert_eq!(mode_poles(0.0, 0.0), [c(0.0, 0.0), c(0.0, 0.0)]);
    }
}
