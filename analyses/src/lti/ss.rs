//! State-space systems $\dot x = Ax + Bu$, $y = Cx + Du$ and the block-diagonal modal
//! realisation (4-3) of ACOSS-16.

use crate::linalg::c64;
use crate::linalg::error::{LinalgError, check_finite, check_shape, check_square};
use crate::model::{InputChannel, ModalModel, Mode, OutputChannel, OutputKind, Provenance};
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
    /// Checks shapes and finiteness: $A$ square $n\times n$, $B$ $n\times m$, $C$
    /// $p\times n$, $D$ $p\times m$.
    pub fn new(a: Mat<f64>, b: Mat<f64>, c: Mat<f64>, d: Mat<f64>) -> Result<Self, LinalgError> {
        check_square("A", &a)?;
        let n = a.nrows();
        check_shape("B", &b, n, b.ncols(), "rows of B = order of A")?;
        check_shape("C", &c, c.nrows(), n, "columns of C = order of A")?;
        check_shape("D", &d, c.nrows(), b.ncols(), "rows of C × columns of B")?;
        for (name, m) in [("A", &a), ("B", &b), ("C", &c), ("D", &d)] {
            check_finite(name, m)?;
        }
        Ok(StateSpace { a, b, c, d })
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.b.ncols()
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.c.nrows()
    }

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

/// Series connection $y = G_2(G_1 u)$: $G_1$ first.
pub fn series(g1: &StateSpace, g2: &StateSpace) -> Result<StateSpace, LinalgError> {
    if g2.n_inputs() != g1.n_outputs() {
        return Err(LinalgError::Shape {
            arg: "G2",
            expected: format!("{} inputs (outputs of G1)", g1.n_outputs()),
            got: format!("{} inputs", g2.n_inputs()),
        });
    }
    let (n1, n2) = (g1.n_states(), g2.n_states());
    let n = n1 + n2;
    let a = Mat::from_fn(n, n, |i, j| match (i < n1, j < n1) {
        (true, true) => g1.a[(i, j)],
        (true, false) => 0.0,
        (false, true) => (0..g1.n_outputs()).map(|k| g2.b[(i - n1, k)] * g1.c[(k, j)]).sum(),
        (false, false) => g2.a[(i - n1, j - n1)],
    });
    let bd = &g2.b * &g1.d;
    let b = Mat::from_fn(
        n,
        g1.n_inputs(),
        |i, j| if i < n1 { g1.b[(i, j)] } else { bd[(i - n1, j)] },
    );
    let dc = &g2.d * &g1.c;
    let c = Mat::from_fn(
        g2.n_outputs(),
        n,
        |i, j| if j < n1 { dc[(i, j)] } else { g2.c[(i, j - n1)] },
    );
    let d = &g2.d * &g1.d;
    Ok(StateSpace { a, b, c, d })
}

/// Negative-feedback loop of a plant $G$ and a compensator $K$ with $u = r - Ky$:
/// state $(x_G, x_K)$, input $r$, output $y$. Requires $I + D_K D_G$ invertible.
pub fn feedback_loop(plant: &StateSpace, comp: &StateSpace) -> Result<StateSpace, LinalgError> {
    let (m, p) = (plant.n_inputs(), plant.n_outputs());
    if comp.n_inputs() != p || comp.n_outputs() != m {
        return Err(LinalgError::Shape {
            arg: "K",
            expected: format!("{p} inputs and {m} outputs (the plant's outputs and inputs)"),
            got: format!("{} inputs and {} outputs", comp.n_inputs(), comp.n_outputs()),
        });
    }
    // u = r − (C_K x_K + D_K y), y = C_G x_G + D_G u ⇒ (I + D_K D_G) u = r − C_K x_K − D_K C_G x_G
    let e = Mat::<f64>::identity(m, m) + &comp.d * &plant.d;
    let lu = e.partial_piv_lu();
    let einv = lu.solve(Mat::<f64>::identity(m, m));
    if !einv.norm_max().is_finite() {
        return Err(LinalgError::SingularArg {
            arg: "I + D_K D_G",
            detail: "the loop is not well posed".into(),
        });
    }
    // u = E⁻¹ (r − D_K C_G x_G − C_K x_K)
    let u_xg = -(&einv * &comp.d * &plant.c);
    let u_xk = -(&einv * &comp.c);
    let u_r = einv.clone();
    // y = C_G x_G + D_G u
    let y_xg = &plant.c + &plant.d * &u_xg;
    let y_xk = &plant.d * &u_xk;
    let y_r = &plant.d * &u_r;
    let (ng, nk) = (plant.n_states(), comp.n_states());
    let n = ng + nk;
    let agg = &plant.a + &plant.b * &u_xg;
    let agk = &plant.b * &u_xk;
    let akg = &comp.b * &y_xg;
    let akk = &comp.a + &comp.b * &y_xk;
    let a = Mat::from_fn(n, n, |i, j| match (i < ng, j < ng) {
        (true, true) => agg[(i, j)],
        (true, false) => agk[(i, j - ng)],
        (false, true) => akg[(i - ng, j)],
        (false, false) => akk[(i - ng, j - ng)],
    });
    let bg = &plant.b * &u_r;
    let bk = &comp.b * &y_r;
    let b = Mat::from_fn(n, m, |i, j| if i < ng { bg[(i, j)] } else { bk[(i - ng, j)] });
    let c = Mat::from_fn(p, n, |i, j| if j < ng { y_xg[(i, j)] } else { y_xk[(i, j - ng)] });
    Ok(StateSpace { a, b, c, d: y_r })
}

/// Frequency response of a general state space on a grid, by one Hessenberg reduction
/// $A = QHQ^\mathsf{T}$ and an $O(n^2)$ Hessenberg solve per frequency and input
/// (Laub 1981).
pub struct SsResponse {
    h: Mat<f64>,
    bt: Mat<f64>,
    ct: Mat<f64>,
    d: Mat<f64>,
}

impl SsResponse {
    /// Prepares the Hessenberg form.
    pub fn new(ss: &StateSpace) -> Result<Self, LinalgError> {
        let n = ss.n_states();
        if n == 0 {
            return Ok(SsResponse {
                h: Mat::zeros(0, 0),
                bt: ss.b.clone(),
                ct: ss.c.clone(),
                d: ss.d.clone(),
            });
        }
        let (h, q) = crate::linalg::schur::hessenberg(ss.a.as_ref());
        let bt = q.transpose() * &ss.b;
        let ct = &ss.c * &q;
        Ok(SsResponse {
            h,
            bt,
            ct,
            d: ss.d.clone(),
        })
    }

    /// $G(s)$ at a complex frequency (column-major $p\times m$).
    pub fn eval_s(&self, s: c64) -> Vec<c64> {
        let n = self.h.nrows();
        let (p, m) = (self.ct.nrows(), self.bt.ncols());
        let mut out = vec![c64::new(0.0, 0.0); p * m];
        // Hessenberg Gaussian elimination with adjacent-row partial pivoting on sI − H.
        let mut w: Vec<c64> = vec![c64::new(0.0, 0.0); n * n];
        for j in 0..n {
            for i in 0..n {
                let v = -self.h[(i, j)];
                w[j * n + i] = if i == j { c64::new(v, 0.0) + s } else { c64::new(v, 0.0) };
            }
        }
        let mut x: Vec<c64> = vec![c64::new(0.0, 0.0); n * m];
        for q in 0..m {
            for i in 0..n {
                x[q * n + i] = c64::new(self.bt[(i, q)], 0.0);
            }
        }
        for k in 0..n.saturating_sub(1) {
            let (a0, a1) = (w[k * n + k], w[k * n + k + 1]);
            if a1.norm() > a0.norm() {
                for j in k..n {
                    w.swap(j * n + k, j * n + k + 1);
                }
                for q in 0..m {
                    x.swap(q * n + k, q * n + k + 1);
                }
            }
            let piv = w[k * n + k];
            if piv.norm() == 0.0 {
                continue;
            }
            let f = w[k * n + k + 1] / piv;
            if f.norm() != 0.0 {
                for j in k..n {
                    let v = w[j * n + k];
                    w[j * n + k + 1] -= f * v;
                }
                for q in 0..m {
                    let v = x[q * n + k];
                    x[q * n + k + 1] -= f * v;
                }
            }
        }
        for q in 0..m {
            for i in (0..n).rev() {
                let mut acc = x[q * n + i];
                for j in i + 1..n {
                    acc -= w[j * n + i] * x[q * n + j];
                }
                x[q * n + i] = acc / w[i * n + i];
            }
        }
        for q in 0..m {
            for r in 0..p {
                let mut acc = c64::new(self.d[(r, q)], 0.0);
                for i in 0..n {
                    acc += x[q * n + i] * self.ct[(r, i)];
                }
                out[q * p + r] = acc;
            }
        }
        out
    }

    /// Singular values of $G(j\omega)$ on a grid (decreasing at each frequency).
    pub fn singular_values(&self, omega: &[f64]) -> crate::freq::SigmaResponse {
        let (p, m) = (self.ct.nrows(), self.bt.ncols());
        let k = p.min(m);
        let mut sigma = Vec::with_capacity(omega.len() * k);
        for &w in omega {
            let g = self.eval_s(c64::new(0.0, w));
            sigma.extend(crate::linalg::svd_small::singular_values(&g, p, m));
        }
        crate::freq::SigmaResponse {
            omega: omega.to_vec(),
            k,
            sigma,
        }
    }
}

/// Reads a block-diagonal modal realisation (4-3) back into a modal model: each 2×2
/// block $[0\ 1; -\omega^2\ -2\zeta\omega]$ with $B$ rows $(0, b_i^\mathsf{T})$ and
/// position outputs $C = [c_i\ 0]$. Returns an error naming the offending entry if the
/// system is not in that form (up to `tol` relative).
pub fn to_modal(ss: &StateSpace, tol: f64) -> Result<ModalModel, LinalgError> {
    let n = ss.n_states();
    if !n.is_multiple_of(2) {
        return Err(LinalgError::Shape {
            arg: "A",
            expected: "an even order (2 states per mode)".into(),
            got: format!("{n}×{n}"),
        });
    }
    let scale =
        ss.a.norm_max()
            .max(ss.b.norm_max())
            .max(ss.c.norm_max())
            .max(f64::MIN_POSITIVE);
    let bad = |what: &'static str, detail: String| Err(LinalgError::SingularArg { arg: what, detail });
    for i in 0..n {
        for j in 0..n {
            if i / 2 != j / 2 && ss.a[(i, j)].abs() > tol * scale {
                return bad(
                    "A",
                    format!("entry ({i},{j}) = {:e} outside the 2×2 modal blocks", ss.a[(i, j)]),
                );
            }
        }
    }
    let mut modes = Vec::new();
    for k in 0..n / 2 {
        let (i0, i1) = (2 * k, 2 * k + 1);
        if (ss.a[(i0, i0)].abs() > tol * scale) || ((ss.a[(i0, i1)] - 1.0).abs() > tol) {
            return bad("A", format!("block {k} is not of the form [0 1; −ω² −2ζω]"));
        }
        let w2 = -ss.a[(i1, i0)];
        let tzw = -ss.a[(i1, i1)];
        if w2 < -tol * scale {
            return bad("A", format!("block {k}: ω² = {w2:e} < 0"));
        }
        let w = w2.max(0.0).sqrt();
        let zeta = if w > 0.0 { tzw / (2.0 * w) } else { 0.0 };
        let b: Vec<f64> = (0..ss.n_inputs()).map(|q| ss.b[(i1, q)]).collect();
        if (0..ss.n_inputs()).any(|q| ss.b[(i0, q)].abs() > tol * scale) {
            return bad("B", format!("mode {k}: the position row of B is not zero"));
        }
        if (0..ss.n_outputs()).any(|p| ss.c[(p, i1)].abs() > tol * scale) {
            return bad(
                "C",
                format!("mode {k}: the rate column of C is not zero (position outputs expected)"),
            );
        }
        let c: Vec<f64> = (0..ss.n_outputs()).map(|p| ss.c[(p, i0)]).collect();
        modes.push(Mode {
            id: (k + 1) as u32,
            omega_rad_per_s: w,
            zeta,
            b,
            c,
            label: None,
            isolator: false,
            source: None,
            note: None,
            printed_b_mag: None,
            printed_c_mag: None,
        });
    }
    Ok(ModalModel {
        name: "from-state-space".into(),
        title: String::new(),
        ilas: false,
        provenance: Provenance::default(),
        inputs: (0..ss.n_inputs())
            .map(|q| InputChannel {
                name: format!("u{}", q + 1),
                unit: String::new(),
                description: String::new(),
            })
            .collect(),
        outputs: (0..ss.n_outputs())
            .map(|p| OutputChannel {
                name: format!("y{}", p + 1),
                unit: String::new(),
                kind: OutputKind::Position,
                description: String::new(),
            })
            .collect(),
        modes,
        groups: vec![],
    })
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
    fn hessenberg_response_matches_lu_and_modal() {
        let m = ModalModel::from_toml_str(MODEL).unwrap();
        let ss = StateSpace::from_modal(&m);
        let fr = SsResponse::new(&ss).unwrap();
        for &w in &[0.05, 0.7, 1.3, 4.0] {
            let g1 = fr.eval_s(c64::new(0.0, w));
            let g2 = ss.eval_s(c64::new(0.0, w));
            let scale = g2.iter().map(|z| z.norm()).fold(0.0, f64::max);
            for (x, y) in g1.iter().zip(&g2) {
                assert!((x - y).norm() <= 1e-12 * scale);
            }
        }
    }

    #[test]
    fn modal_round_trip() {
        let text = MODEL
            .replace("kind = \"rate\"", "kind = \"position\"")
            .replace("kind = \"acceleration\"", "kind = \"position\"");
        let m = ModalModel::from_toml_str(&text).unwrap();
        let back = to_modal(&StateSpace::from_modal(&m), 1e-14).unwrap();
        for (a, b) in m.modes.iter().zip(&back.modes) {
            assert!((a.omega_rad_per_s - b.omega_rad_per_s).abs() < 1e-14 && (a.zeta - b.zeta).abs() < 1e-14);
            assert_eq!(a.b, b.b);
            assert_eq!(a.c, b.c);
        }
        // a rate output is not position form
        assert!(
            to_modal(
                &StateSpace::from_modal(&ModalModel::from_toml_str(MODEL).unwrap()),
                1e-14
            )
            .is_err()
        );
    }

    #[test]
    fn feedback_loop_matches_closed_form() {
        // G = 1/(s + 1), K = 3 (static): closed loop 1/(s + 4) from r to y.
        let g = StateSpace::new(
            Mat::from_fn(1, 1, |_, _| -1.0),
            Mat::from_fn(1, 1, |_, _| 1.0),
            Mat::from_fn(1, 1, |_, _| 1.0),
            Mat::zeros(1, 1),
        )
        .unwrap();
        let k = StateSpace::new(
            Mat::zeros(0, 0),
            Mat::zeros(0, 1),
            Mat::zeros(1, 0),
            Mat::from_fn(1, 1, |_, _| 3.0),
        )
        .unwrap();
        let cl = feedback_loop(&g, &k).unwrap();
        assert!((cl.a[(0, 0)] + 4.0).abs() < 1e-15);
        let s2 = series(&g, &g).unwrap();
        let v = s2.eval_s(c64::new(0.0, 1.0))[0];
        let want = c64::new(1.0, 0.0) / (c64::new(1.0, 1.0) * c64::new(1.0, 1.0));
        assert!((v - want).norm() < 1e-15);
    }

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
