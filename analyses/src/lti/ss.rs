//! State-space systems $\dot x = Ax + Bu$, $y = Cx + Du$ and the block-diagonal modal
//! realisation (4-3) of ACOSS-16.

use crate::linalg::c64;
use crate::model::{ModalModel, OutputKind};
use faer::Mat;
use faer::linalg::solvers::Solve;

/// A continuous-time state-space system.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// $A$, $n \times n$.
    pub a: Mat<f64>,
    /// $B$, $n \times m$.
    pub b: Mat<f64>,
    /// $C$, $p \times n$.
    pub c: Mat<f64>,
    /// $D$, $p \times m$.
    pub d: Mat<f64>,
}

impl StateSpace {
    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }

    /// The block-diagonal modal realisation (4-3): state $x = (q_1, \dot q_1, q_2,
    /// \dot q_2, \dots)$,
    /// $$F = \operatorname{diag}\begin{bmatrix}0 & 1\\ -\omega_i^2 & -2\zeta_i\omega_i\end{bmatrix},\quad
    /// G = \operatorname{col}\begin{bmatrix}0\\ b_i^\mathsf{T}\end{bmatrix},\quad
    /// C = \operatorname{row}[\,c_i\ \ 0\,]$$
    /// for position outputs; a rate output row is $[\,0\ \ c_i\,]$, an acceleration row
    /// $c_i[-\omega_i^2\ \ {-2\zeta_i\omega_i}]$ with feed-through $D = \sum_i c_i b_i^\mathsf{T}$.
    pub fn from_modal(model: &ModalModel) -> Self {
        let n = 2 * model.n_modes();
        let (ni, no) = (model.n_inputs(), model.n_outputs());
        let mut a = Mat::<f64>::zeros(n, n);
        let mut b = Mat::<f64>::zeros(n, ni);
        let mut c = Mat::<f64>::zeros(no, n);
        let mut d = Mat::<f64>::zeros(no, ni);
        for (k, m) in model.modes.iter().enumerate() {
            let (i0, i1) = (2 * k, 2 * k + 1);
            let w2 = m.omega_rad_per_s * m.omega_rad_per_s;
            let tzw = m.two_zeta_omega();
            a[(i0, i1)] = 1.0;
            a[(i1, i0)] = -w2;
            a[(i1, i1)] = -tzw;
            for q in 0..ni {
                b[(i1, q)] = m.b[q];
            }
            for (p, out) in model.outputs.iter().enumerate() {
                match out.kind {
                    OutputKind::Position => c[(p, i0)] = m.c[p],
                    OutputKind::Rate => c[(p, i1)] = m.c[p],
                    OutputKind::Acceleration => {
                        c[(p, i0)] = -w2 * m.c[p];
                        c[(p, i1)] = -tzw * m.c[p];
                        for q in 0..ni {
                            d[(p, q)] += m.c[p] * m.b[q];
                        }
                    }
                }
            }
        }
        StateSpace { a, b, c, d }
    }

    /// $G(s) = C(sI - A)^{-1}B + D$ at one complex frequency (column-major $p\times m$),
    /// by an LU solve of $(sI - A)X = B$.
    pub fn eval_s(&self, s: c64) -> Vec<c64> {
        let n = self.n_states();
        let (p, m) = (self.c.nrows(), self.b.ncols());
        let mut out = vec![c64::new(0.0, 0.0); p * m];
        if n == 0 {
            for j in 0..m {
                for i in 0..p {
                    out[j * p + i] = c64::new(self.d[(i, j)], 0.0);
                }
            }
            return out;
        }
        let sia = Mat::<c64>::from_fn(n, n, |i, j| {
            let v = c64::new(-self.a[(i, j)], 0.0);
            if i == j { v + s } else { v }
        });
        let rhs = Mat::<c64>::from_fn(n, m, |i, j| c64::new(self.b[(i, j)], 0.0));
        let x = sia.partial_piv_lu().solve(&rhs);
        for j in 0..m {
            for i in 0..p {
                let mut acc = c64::new(self.d[(i, j)], 0.0);
                for k in 0..n {
                    acc += x[(k, j)] * self.c[(i, k)];
                }
                out[j * p + i] = acc;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::freq::ModalResponse;
    use crate::model::ModalModel;

    const MODEL: &str = r#"
name = "t"
[[inputs]]
name = "u1"
[[inputs]]
name = "u2"
[[outputs]]
name = "p"
kind = "position"
[[outputs]]
name = "r"
kind = "rate"
[[outputs]]
name = "a"
kind = "acceleration"
[[modes]]
id = 1
omega_rad_per_s = 1.3
zeta = 0.02
b = [1.0, -0.4]
c = [0.5, 0.2, -0.7]
[[modes]]
id = 2
omega_rad_per_s = 0.0
zeta = 0.0
b = [0.3, 0.9]
c = [1.1, -0.6, 0.25]
"#;

    #[test]
    fn realisation_matches_modal_sum() {
        // C(sI-A)^{-1}B + D of (4-3) equals the modal sum, for all three output kinds and
        // a rigid-body mode; LU of a 4x4: agreement to 1e-12 relative.
        let m = ModalModel::from_toml_str(MODEL).unwrap();
        let ss = StateSpace::from_modal(&m);
        let resp = ModalResponse::new(&m);
        for &w in &[0.05, 0.7, 1.3, 4.0, 60.0] {
            let g1 = ss.eval_s(c64::new(0.0, w));
            let g2 = resp.eval(w);
            let scale = g2.iter().map(|z| z.norm()).fold(0.0, f64::max);
            for (x, y) in g1.iter().zip(&g2) {
                assert!((x - y).norm() <= 1e-12 * scale, "w = {w}: {x} vs {y}");
            }
        }
    }
}
