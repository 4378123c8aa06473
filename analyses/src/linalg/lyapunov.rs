//! Lyapunov, Stein and Sylvester equations by Bartels–Stewart on real Schur forms.
//!
//! # Purpose
//! * continuous Lyapunov $AX + XA^\mathsf{T} + Q = 0$ (state covariance (5-10a,b));
//! * discrete Lyapunov (Stein) $X = AXA^\mathsf{T} + Q$ ((5-8a,b), (4-12c)′);
//! * Sylvester $AX + XB + C = 0$ (cross-covariance (5-10c));
//! * discrete Sylvester $X = AXB^\mathsf{T} + C$ (cross-covariance (5-8c)).
//!
//! # Method
//! With $A = U T U^\mathsf{T}$, $B = V S V^\mathsf{T}$ real Schur forms
//! ([`super::schur::real_schur`]), the equation is transformed to one in
//! $Y = U^\mathsf{T} X V$ with quasi-triangular coefficients and solved by blocks of
//! size 1 or 2 (Bartels & Stewart 1972; the discrete forms as Barraud 1977 / SLICOT
//! `SB03MD`, `SB04QD`); each block is a Kronecker system of order ≤ 4 solved by
//! Gaussian elimination with complete pivoting (as LAPACK `DLASY2`). Cost
//! $O(m^3 + n^3 + m^2 n + m n^2)$; the Schur forms can be computed once and reused
//! ([`SylvesterSolver`]) when only the right-hand side or one coefficient changes.
//!
//! # Accuracy
//! Backward stable in the sense of Higham (1993): the computed solution has a residual of
//! order $u\,(\|A\| + \|B\|)\|X\|$. Tests require relative residuals
//! $\|AX + XA^\mathsf{T} + Q\|_F / ((2\|A\|_F\|X\|_F + \|Q\|_F)) \le 10^{-12}$.
//!
//! # Errors
//! [`LinalgError::Shape`] for inconsistent dimensions, [`LinalgError::NotFinite`] for
//! NaN/∞ input, [`LinalgError::Singular`] when the equation has no unique solution
//! ($\lambda_i(A) + \lambda_j(B) = 0$, or $\lambda_i\mu_j = 1$ in discrete time).

use super::error::{LinalgError, check_finite, check_square};
use super::schur::{RealSchur, real_schur};
use faer::Mat;

/// Relative pivot threshold below which a block system counts as singular: a pivot at
/// the level of one rounding error of the block's largest entry (LAPACK `DLASY2`
/// perturbs such pivots; here the equation is reported as having no unique solution).
const SINGULAR_TOL: f64 = 4.0 * f64::EPSILON;

/// Solves the small system $M x = b$ of order ≤ 4 with complete pivoting. Returns
/// `false` if a pivot is below `SINGULAR_TOL · max|M|`.
fn small_solve(m: &mut [[f64; 4]; 4], b: &mut [f64; 4], n: usize) -> bool {
    let scale = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| m[i][j].abs())
        .fold(0.0, f64::max);
    if scale == 0.0 {
        return false;
    }
    let mut colperm = [0usize, 1, 2, 3];
    for k in 0..n {
        // complete pivoting
        let (mut pi, mut pj, mut pv) = (k, k, 0.0);
        for i in k..n {
            for j in k..n {
                if m[i][j].abs() > pv {
                    pv = m[i][j].abs();
                    pi = i;
                    pj = j;
                }
            }
        }
        if pv <= SINGULAR_TOL * scale {
            return false;
        }
        m.swap(k, pi);
        b.swap(k, pi);
        if pj != k {
            for row in m.iter_mut() {
                row.swap(k, pj);
            }
            colperm.swap(k, pj);
        }
        for i in k + 1..n {
            let f = m[i][k] / m[k][k];
            if f != 0.0 {
                for j in k..n {
                    m[i][j] -= f * m[k][j];
                }
                b[i] -= f * b[k];
            }
        }
    }
    let mut x = [0.0; 4];
    for k in (0..n).rev() {
        let mut s = b[k];
        for j in k + 1..n {
            s -= m[k][j] * x[j];
        }
        x[k] = s / m[k][k];
    }
    for k in 0..n {
        b[colperm[k]] = x[k];
    }
    true
}

/// Which equation the block solver handles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// $T Y + Y S^\mathsf{T} = R$.
    Continuous,
    /// $T Y S^\mathsf{T} - Y = R$.
    Discrete,
}

/// Solves, in place of `r`, the quasi-triangular equation
/// continuous: $T Y + Y S^\mathsf{T} = R$, discrete: $T Y S^\mathsf{T} - Y = R$,
/// with $T$ ($m\times m$) and $S$ ($n\times n$) upper quasi-triangular.
/// Processing order: column blocks of $Y$ from the last to the first (because
/// $S^\mathsf{T}$ is lower quasi-triangular), row blocks from the last to the first.
fn solve_quasi_triangular(t: &RealSchur, s: &RealSchur, r: &mut Mat<f64>, kind: Kind) -> Result<(), ()> {
    let tt = &t.t;
    let st = &s.t;
    let m = tt.nrows();
    let n = st.nrows();
    // For the discrete case we keep W = Y Sᵀ for solved columns: column block j of
    // T Y Sᵀ needs Σ_{l ≥ j} (T Y)_l S_jl ... handled by accumulating as we go.
    // Strategy (both kinds): for column block J (from last), the equation reads
    //   continuous: T Y_J + Σ_{L ≥ J} Y_L (Sᵀ)_{LJ} = R_J   with (Sᵀ)_{LJ} = S_{JL}ᵀ
    //   discrete:   T (Σ_{L ≥ J} Y_L S_{JL}ᵀ) − Y_J = R_J
    // so after solving a block we subtract its contributions from earlier columns.
    let blocks_s: Vec<(usize, usize)> = s.blocks.clone();
    let blocks_t: Vec<(usize, usize)> = t.blocks.clone();
    for &(j0, q) in blocks_s.iter().rev() {
        // S_{JJ} (q×q).
        let sjj = [
            [st[(j0, j0)], if q == 2 { st[(j0, j0 + 1)] } else { 0.0 }],
            [
                if q == 2 { st[(j0 + 1, j0)] } else { 0.0 },
                if q == 2 { st[(j0 + 1, j0 + 1)] } else { 0.0 },
            ],
        ];
        // Solve for Y_J row block by row block, from the bottom.
        // continuous: T_ii Y_iJ + Y_iJ S_JJᵀ = R_iJ − Σ_{k>i} T_ik Y_kJ
        // discrete:   T_ii Y_iJ S_JJᵀ − Y_iJ = R_iJ − Σ_{k>i} T_ik Y_kJ S_JJᵀ
        // (the Σ over L > J already moved into R).
        for &(i0, p) in blocks_t.iter().rev() {
            // rhs
            let mut rhs = [[0.0; 2]; 2];
            for a in 0..p {
                for b in 0..q {
                    rhs[a][b] = r[(i0 + a, j0 + b)];
                }
            }
            // subtract Σ_{k > i} T_ik Y_kJ (Y_kJ already stored in r for k > i).
            let kstart = i0 + p;
            if kstart < m {
                let mut acc = [[0.0; 2]; 2];
                for a in 0..p {
                    for b in 0..q {
                        let mut sum = 0.0;
                        for k in kstart..m {
                            sum += tt[(i0 + a, k)] * r[(k, j0 + b)];
                        }
                        acc[a][b] = sum;
                    }
                }
                match kind {
                    Kind::Continuous => {
                        for a in 0..p {
                            for b in 0..q {
                                rhs[a][b] -= acc[a][b];
                            }
                        }
                    }
                    Kind::Discrete => {
                        // acc · S_JJᵀ
                        for a in 0..p {
                            for b in 0..q {
                                let mut sum = 0.0;
                                for c in 0..q {
                                    sum += acc[a][c] * sjj[b][c];
                                }
                                rhs[a][b] -= sum;
                            }
                        }
                    }
                }
            }
            // Kronecker system for vec(Y_iJ) (column-major: index a + p·b).
            let tii = [
                [tt[(i0, i0)], if p == 2 { tt[(i0, i0 + 1)] } else { 0.0 }],
                [
                    if p == 2 { tt[(i0 + 1, i0)] } else { 0.0 },
                    if p == 2 { tt[(i0 + 1, i0 + 1)] } else { 0.0 },
                ],
            ];
            let dim = p * q;
            let mut mm = [[0.0; 4]; 4];
            let mut bb = [0.0; 4];
            for a in 0..p {
                for b in 0..q {
                    let row = a + p * b;
                    bb[row] = rhs[a][b];
                    for c in 0..p {
                        for d in 0..q {
                            let col = c + p * d;
                            let v = match kind {
                                // (T Y)_ab = Σ_c T_ac Y_cb ; (Y Sᵀ)_ab = Σ_d Y_ad S_bd
                                Kind::Continuous => {
                                    (if d == b { tii[a][c] } else { 0.0 }) + (if c == a { sjj[b][d] } else { 0.0 })
                                }
                                // (T Y Sᵀ)_ab = Σ_cd T_ac Y_cd S_bd ; − Y_ab
                                Kind::Discrete => tii[a][c] * sjj[b][d] - if c == a && d == b { 1.0 } else { 0.0 },
                            };
                            mm[row][col] = v;
                        }
                    }
                }
            }
            if !small_solve(&mut mm, &mut bb, dim) {
                return Err(());
            }
            for a in 0..p {
                for b in 0..q {
                    r[(i0 + a, j0 + b)] = bb[a + p * b];
                }
            }
        }
        // Move the contributions of the solved column block Y_J into the columns L < J:
        //   continuous: R_L −= Y_J (Sᵀ)_{JL} = Y_J S_{LJ}ᵀ   (S_{LJ} with L < J, above diagonal)
        //   discrete:   R_L −= T Y_J S_{LJ}ᵀ
        if j0 > 0 {
            match kind {
                Kind::Continuous => {
                    for l in 0..j0 {
                        for i in 0..m {
                            let mut sum = 0.0;
                            for b in 0..q {
                                sum += r[(i, j0 + b)] * st[(l, j0 + b)];
                            }
                            r[(i, l)] -= sum;
                        }
                    }
                }
                Kind::Discrete => {
                    // W = T Y_J (m×q)
                    let mut w = vec![[0.0; 2]; m];
                    for i in 0..m {
                        for b in 0..q {
                            let mut sum = 0.0;
                            let k0 = if i > 0 { i - 1 } else { 0 };
                            for k in k0..m {
                                sum += tt[(i, k)] * r[(k, j0 + b)];
                            }
                            w[i][b] = sum;
                        }
                    }
                    for l in 0..j0 {
                        for i in 0..m {
                            let mut sum = 0.0;
                            for b in 0..q {
                                sum += w[i][b] * st[(l, j0 + b)];
                            }
                            r[(i, l)] -= sum;
                        }
                    }
                }
            }
        }
    }
    let _ = n;
    Ok(())
}

/// Reusable Schur factorisations for repeated Sylvester/Lyapunov solves with the same
/// coefficient matrices (different right-hand sides).
#[derive(Debug, Clone)]
pub struct SylvesterSolver {
    a: RealSchur,
    b: RealSchur,
    /// Both coefficients are the same matrix (a Lyapunov or Stein equation).
    lyapunov: bool,
}

/// $M S M^\mathsf{T}$ for a symmetric $S$: the product $W = MS$ in full, then only the
/// lower triangle of $W M^\mathsf{T}$, mirrored.
fn congruence_lower(m: faer::MatRef<'_, f64>, s: faer::MatRef<'_, f64>) -> Mat<f64> {
    use faer::linalg::matmul::triangular::{BlockStructure, matmul};
    let n = m.nrows();
    let w = m * s;
    let mut out = Mat::<f64>::zeros(n, n);
    matmul(
        out.as_mut(),
        BlockStructure::TriangularLower,
        faer::Accum::Replace,
        w.as_ref(),
        BlockStructure::Rectangular,
        m.transpose(),
        BlockStructure::Rectangular,
        1.0,
        faer::Par::Seq,
    );
    for j in 0..n {
        for i in 0..j {
            out[(i, j)] = out[(j, i)];
        }
    }
    out
}

impl SylvesterSolver {
    /// Factorises $A$ ($m\times m$) and $B$ ($n\times n$) for equations
    /// $AX + XB^\mathsf{T} + C = 0$ and $X = AXB^\mathsf{T} + C$.
    pub fn new(a: &Mat<f64>, b: &Mat<f64>) -> Result<Self, LinalgError> {
        check_square("A", a)?;
        check_square("B", b)?;
        check_finite("A", a)?;
        check_finite("B", b)?;
        let sa = real_schur(a.as_ref()).map_err(|e| LinalgError::Schur("A", e))?;
        let sb = real_schur(b.as_ref()).map_err(|e| LinalgError::Schur("B", e))?;
        Ok(SylvesterSolver {
            a: sa,
            b: sb,
            lyapunov: false,
        })
    }

    /// For Lyapunov equations: both coefficients are $A$.
    pub fn lyapunov(a: &Mat<f64>) -> Result<Self, LinalgError> {
        check_square("A", a)?;
        check_finite("A", a)?;
        let sa = real_schur(a.as_ref()).map_err(|e| LinalgError::Schur("A", e))?;
        Ok(SylvesterSolver {
            b: sa.clone(),
            a: sa,
            lyapunov: true,
        })
    }

    fn check_c(&self, c: &Mat<f64>) -> Result<(), LinalgError> {
        let (m, n) = (self.a.t.nrows(), self.b.t.nrows());
        if c.nrows() != m || c.ncols() != n {
            return Err(LinalgError::Shape {
                arg: "C",
                expected: format!("{m}×{n} (rows of A × rows of B)"),
                got: format!("{}×{}", c.nrows(), c.ncols()),
            });
        }
        check_finite("C", c)
    }

    fn transform_solve(&self, c: &Mat<f64>, kind: Kind, negate: bool) -> Result<Mat<f64>, LinalgError> {
        self.check_c(c)?;
        let u = &self.a.z;
        let v = &self.b.z;
        // A Lyapunov equation with symmetric C: both congruences ZᵀCZ and ZX̃Zᵀ are
        // symmetric, so only their lower triangles are computed (a quarter fewer flops).
        let symmetric = self.lyapunov && is_symmetric(c);
        let mut r = if symmetric {
            congruence_lower(u.transpose(), c.as_ref())
        } else {
            u.transpose() * c * v
        };
        if negate {
            r = -r;
        }
        self.check_separation(kind)?;
        solve_quasi_triangular(&self.a, &self.b, &mut r, kind).map_err(|_| LinalgError::Singular {
            what: match kind {
                Kind::Continuous => "Sylvester operator (λ_i(A) + λ_j(B) ≈ 0)",
                Kind::Discrete => "Stein operator (λ_i(A)·λ_j(B) ≈ 1)",
            },
            detail: String::new(),
        })?;
        if symmetric {
            symmetrize(&mut r);
            Ok(congruence_lower(u.as_ref(), r.as_ref()))
        } else {
            Ok(u * &r * v.transpose())
        }
    }

    /// Refuses an equation whose operator is singular to rounding, from the Schur spectra:
    /// $AX + XB^\mathsf{T}$ has eigenvalues $\lambda_i + \mu_j$, $X - AXB^\mathsf{T}$ has
    /// $1 - \lambda_i\mu_j$ (complex pairs included, so a Lyapunov equation with
    /// $\lambda_i + \bar\lambda_j = 0$ and a Stein equation with $\lambda_i\bar\lambda_j = 1$
    /// — a rotation — are caught). The block pivots alone miss these when rounding leaves
    /// a pivot of order $u$ that passes as nonzero and the "solution" has norm $1/u$.
    /// Threshold: $|\cdot| \le 10\,(m + n)\,u\,\max(1, |\lambda_i|, |\mu_j|)$
    /// (continuous) or $\max(1, |\lambda_i\mu_j|)$ (discrete).
    fn check_separation(&self, kind: Kind) -> Result<(), LinalgError> {
        let la = self.a.eigenvalues();
        let lb = if self.lyapunov {
            la.clone()
        } else {
            self.b.eigenvalues()
        };
        let tol = 10.0 * (la.len() + lb.len()) as f64 * f64::EPSILON;
        let tol2 = tol * tol;
        for &(ar, ai) in &la {
            let a2 = ar * ar + ai * ai;
            for &(br, bi) in &lb {
                // Squared magnitudes: no square roots in the O(mn) loop.
                let (sep2, scale2) = match kind {
                    Kind::Continuous => (
                        (ar + br) * (ar + br) + (ai + bi) * (ai + bi),
                        1f64.max(a2).max(br * br + bi * bi),
                    ),
                    Kind::Discrete => {
                        let (pr, pi) = (ar * br - ai * bi, ar * bi + ai * br);
                        ((1.0 - pr) * (1.0 - pr) + pi * pi, 1f64.max(pr * pr + pi * pi))
                    }
                };
                if sep2 <= tol2 * scale2 {
                    let sep = sep2.sqrt();
                    let z = |r: f64, i: f64| {
                        if i == 0.0 {
                            crate::fmt::short(r, 6)
                        } else {
                            format!(
                                "{} {} {}j",
                                crate::fmt::short(r, 6),
                                if i < 0.0 { "−" } else { "+" },
                                crate::fmt::short(i.abs(), 6)
                            )
                        }
                    };
                    return Err(LinalgError::Singular {
                        what: match kind {
                            Kind::Continuous => "Sylvester/Lyapunov operator",
                            Kind::Discrete => "Stein operator",
                        },
                        detail: match kind {
                            Kind::Continuous => format!(
                                ": eigenvalues λ = {} of A and μ = {} of B have λ + μ = 0 to rounding ({})",
                                z(ar, ai),
                                z(br, bi),
                                crate::fmt::short(sep, 2)
                            ),
                            Kind::Discrete => format!(
                                ": eigenvalues λ = {} of A and μ = {} of B have λ·μ = 1 to rounding (|1 − λμ| = {}): eigenvalues on the unit circle",
                                z(ar, ai),
                                z(br, bi),
                                crate::fmt::short(sep, 2)
                            ),
                        },
                    });
                }
            }
        }
        Ok(())
    }

    /// Solves $AX + XB^\mathsf{T} + C = 0$.
    pub fn solve_continuous(&self, c: &Mat<f64>) -> Result<Mat<f64>, LinalgError> {
        self.transform_solve(c, Kind::Continuous, true)
    }

    /// Solves $X = AXB^\mathsf{T} + C$.
    pub fn solve_discrete(&self, c: &Mat<f64>) -> Result<Mat<f64>, LinalgError> {
        // T Y Sᵀ − Y = −Ĉ
        self.transform_solve(c, Kind::Discrete, true)
    }

    /// The Schur form of the first coefficient.
    pub fn schur_a(&self) -> &RealSchur {
        &self.a
    }
}

fn symmetrize(x: &mut Mat<f64>) {
    let n = x.nrows();
    for j in 0..n {
        for i in 0..j {
            let v = 0.5 * (x[(i, j)] + x[(j, i)]);
            x[(i, j)] = v;
            x[(j, i)] = v;
        }
    }
}

fn check_same(a_name: &'static str, a: &Mat<f64>, q_name: &'static str, q: &Mat<f64>) -> Result<(), LinalgError> {
    if q.nrows() != a.nrows() || q.ncols() != a.nrows() {
        return Err(LinalgError::Shape {
            arg: q_name,
            expected: format!("{}×{} (same as {a_name})", a.nrows(), a.nrows()),
            got: format!("{}×{}", q.nrows(), q.ncols()),
        });
    }
    Ok(())
}

/// Continuous Lyapunov equation $AX + XA^\mathsf{T} + Q = 0$; $Q$ symmetric gives a
/// symmetric $X$ (symmetrised on output).
pub fn lyap(a: &Mat<f64>, q: &Mat<f64>) -> Result<Mat<f64>, LinalgError> {
    check_square("A", a)?;
    check_same("A", a, "Q", q)?;
    let s = SylvesterSolver::lyapunov(a)?;
    let mut x = s.solve_continuous(q)?;
    if is_symmetric(q) {
        symmetrize(&mut x);
    }
    Ok(x)
}

/// Discrete Lyapunov (Stein) equation $X = AXA^\mathsf{T} + Q$.
pub fn dlyap(a: &Mat<f64>, q: &Mat<f64>) -> Result<Mat<f64>, LinalgError> {
    check_square("A", a)?;
    check_same("A", a, "Q", q)?;
    let s = SylvesterSolver::lyapunov(a)?;
    let mut x = s.solve_discrete(q)?;
    if is_symmetric(q) {
        symmetrize(&mut x);
    }
    Ok(x)
}

/// Sylvester equation $AX + XB + C = 0$ ($A$: $m\times m$, $B$: $n\times n$,
/// $C$: $m\times n$).
pub fn sylvester(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>) -> Result<Mat<f64>, LinalgError> {
    let bt = b.transpose().to_owned();
    SylvesterSolver::new(a, &bt)?.solve_continuous(c)
}

/// Discrete Sylvester equation $X = AXB^\mathsf{T} + C$.
pub fn dsylvester(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>) -> Result<Mat<f64>, LinalgError> {
    SylvesterSolver::new(a, b)?.solve_discrete(c)
}

/// Whether `m` is exactly symmetric.
pub fn is_symmetric(m: &Mat<f64>) -> bool {
    let n = m.nrows();
    n == m.ncols() && (0..n).all(|j| (0..j).all(|i| m[(i, j)] == m[(j, i)]))
}

/// Closed-form solution of the 2×2 "modal" Lyapunov/Sylvester equation (5-18) of
/// ACOSS-16, $F_i X + X F_j^\mathsf{T} + e_2 e_2^\mathsf{T} = 0$ with
/// $F_k = \begin{bmatrix}0 & 1\\ -a_k & -c_k\end{bmatrix}$, $a_k = \omega_k^2$,
/// $c_k = 2\zeta_k\omega_k$: returns $X$ as `[[x11, x12], [x21, x22]]`.
///
/// Derivation: the four scalar equations give $x_{21} = -x_{12}$ and, with
/// $D = (a_i - a_j)^2 + (c_i + c_j)(a_i c_j + a_j c_i)$,
/// $$x_{11} = \frac{c_i + c_j}{D},\quad x_{12} = \frac{a_i - a_j}{D},\quad
/// x_{22} = \frac{a_i c_j + a_j c_i}{D}.$$
/// In $\omega, \zeta$ form $x_{11}$ is (5-38). For $i = j$: $x_{11} = 1/(2ac) =
/// 1/(4\zeta\omega^3)$, $x_{22} = 1/(2c)$, $x_{12} = 0$ (the one-mode covariance).
///
/// Cost: a dozen flops, no branches beyond the singularity check; this is the kernel the
/// identifiability analyses call millions of times.
pub fn modal_ale_2x2(ai: f64, ci: f64, aj: f64, cj: f64) -> Option<[[f64; 2]; 2]> {
    // Unknowns x11, x12, x21, x22 of F_i X + X F_jᵀ = −e2 e2ᵀ:
    // (1,1): x21 + x12 = 0
    // (1,2): x22 − aj x11 − cj x12 = 0
    // (2,1): −ai x11 − ci x21 + x22 = 0
    // (2,2): −ai x12 − ci x22 − aj x21 − cj x22 = −1
    // With x21 = −x12: from (1,2),(2,1): aj x11 + cj x12 = ai x11 − ci x12 ⇒
    //   x12 (ci + cj) = (ai − aj) x11.
    // x22 = aj x11 + cj x12.  (2,2): −ai x12 + aj x12 − (ci + cj) x22 = −1.
    let s = ci + cj;
    let d = (ai - aj) * (ai - aj) + s * (ai * cj + aj * ci);
    if d == 0.0 || s == 0.0 || !d.is_finite() {
        return None;
    }
    // x11 = s / d ; x12 = (ai − aj)/d ; x22 = (aj s + cj (ai − aj))/d = (ai cj + aj ci)/d
    let x11 = s / d;
    let x12 = (ai - aj) / d;
    let x22 = (ai * cj + aj * ci) / d;
    Some([[x11, x12], [-x12, x22]])
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random(rng: &mut ChaCha8Rng, m: usize, n: usize) -> Mat<f64> {
        Mat::from_fn(m, n, |_, _| rng.random::<f64>() - 0.5)
    }

    fn stable(rng: &mut ChaCha8Rng, n: usize) -> Mat<f64> {
        // A = R − (ρ(R) + 0.5) I is stable.
        let r = random(rng, n, n);
        let ev = r.eigenvalues().unwrap();
        let shift = ev.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max) + 0.5;
        &r - Mat::<f64>::identity(n, n) * shift
    }

    #[test]
    fn scalar_cases() {
        // a x + x a + q = 0 → x = −q/(2a); x = a² x + q → x = q/(1 − a²).
        let a = Mat::from_fn(1, 1, |_, _| -3.0);
        let q = Mat::from_fn(1, 1, |_, _| 2.0);
        assert!((lyap(&a, &q).unwrap()[(0, 0)] - 1.0 / 3.0).abs() < 1e-15);
        let a = Mat::from_fn(1, 1, |_, _| 0.5);
        assert!((dlyap(&a, &q).unwrap()[(0, 0)] - 2.0 / 0.75).abs() < 1e-15);
    }

    #[test]
    fn two_by_two_oscillator_closed_form() {
        // F = [0 1; −ω² −2ζω], Q = e2 e2ᵀ: X = diag(1/(4ζω³), 1/(4ζω)) (the one-mode
        // covariance behind (5-38)).
        let (w, z) = (3.0f64, 0.02f64);
        let f = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-w * w, -2.0 * z * w]][i][j]);
        let q = Mat::from_fn(2, 2, |i, j| if i == 1 && j == 1 { 1.0 } else { 0.0 });
        let x = lyap(&f, &q).unwrap();
        assert!((x[(0, 0)] - 1.0 / (4.0 * z * w.powi(3))).abs() < 1e-13 * x[(0, 0)]);
        assert!((x[(1, 1)] - 1.0 / (4.0 * z * w)).abs() < 1e-13 * x[(1, 1)]);
        assert!(x[(0, 1)].abs() < 1e-13 * x[(0, 0)]);
    }

    #[test]
    fn modal_2x2_is_acoss_5_38() {
        // (5-38): e₁ᵀX_ij e₁ = 2(ζᵢωᵢ + ζⱼωⱼ) / [(ωᵢ² − ωⱼ²)² + 4ωᵢωⱼ(ζᵢωᵢ + ζⱼωⱼ)(ζⱼωᵢ + ζᵢωⱼ)]
        // (the denominator's OCR is garbled; this is its form from the 2×2 ALE), and for
        // i = j it is 1/(4ζω³), the one-mode position variance.
        let (wi, zi, wj, zj) = (1.9936f64, 0.005f64, 2.0916f64, 0.005f64);
        let x = modal_ale_2x2(wi * wi, 2.0 * zi * wi, wj * wj, 2.0 * zj * wj).unwrap();
        let num = 2.0 * (zi * wi + zj * wj);
        let den = (wi * wi - wj * wj).powi(2) + 4.0 * wi * wj * (zi * wi + zj * wj) * (zj * wi + zi * wj);
        assert!((x[0][0] - num / den).abs() <= 1e-14 * x[0][0]);
        let x = modal_ale_2x2(wi * wi, 2.0 * zi * wi, wi * wi, 2.0 * zi * wi).unwrap();
        assert!((x[0][0] - 1.0 / (4.0 * zi * wi.powi(3))).abs() <= 1e-14 * x[0][0]);
        assert!((x[1][1] - 1.0 / (4.0 * zi * wi)).abs() <= 1e-14 * x[1][1]);
    }

    #[test]
    fn modal_2x2_matches_general_solver() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..50 {
            let (wi, wj) = (0.5 + 10.0 * rng.random::<f64>(), 0.5 + 10.0 * rng.random::<f64>());
            let (zi, zj) = (0.001 + 0.5 * rng.random::<f64>(), 0.001 + 0.5 * rng.random::<f64>());
            let (ai, ci, aj, cj) = (wi * wi, 2.0 * zi * wi, wj * wj, 2.0 * zj * wj);
            let fi = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-ai, -ci]][i][j]);
            let fj = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-aj, -cj]][i][j]);
            let e = Mat::from_fn(2, 2, |i, j| if i == 1 && j == 1 { 1.0 } else { 0.0 });
            let x = SylvesterSolver::new(&fi, &fj).unwrap().solve_continuous(&e).unwrap();
            let y = modal_ale_2x2(ai, ci, aj, cj).unwrap();
            let scale = x.norm_max();
            for r in 0..2 {
                for c in 0..2 {
                    assert!((x[(r, c)] - y[r][c]).abs() <= 1e-12 * scale, "{x:?} vs {y:?}");
                }
            }
        }
    }

    fn rel_residual_lyap(a: &Mat<f64>, x: &Mat<f64>, q: &Mat<f64>) -> f64 {
        let r = a * x + x * a.transpose() + q;
        r.norm_l2() / (2.0 * a.norm_l2() * x.norm_l2() + q.norm_l2())
    }

    #[test]
    fn random_lyapunov_residuals() {
        // Relative residual ‖AX + XAᵀ + Q‖_F / (2‖A‖_F‖X‖_F + ‖Q‖_F) ≤ 1e-12 (backward
        // stability gives O(n·u); n ≤ 200 and u = 2.2e-16 leave a margin of ~20).
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for &n in &[1usize, 2, 3, 7, 20, 60, 200] {
            let a = stable(&mut rng, n);
            let g = random(&mut rng, n, n);
            let q = &g * g.transpose();
            let x = lyap(&a, &q).unwrap();
            let res = rel_residual_lyap(&a, &x, &q);
            assert!(res <= 1e-12, "n = {n}: {res:e}");
            assert!(is_symmetric(&x));
        }
    }

    #[test]
    fn random_stein_residuals() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        for &n in &[1usize, 2, 5, 30, 60, 200] {
            // Schur-stable A: scale so that ρ(A) = 0.9.
            let r = random(&mut rng, n, n);
            let rho = r.eigenvalues().unwrap().iter().map(|z| z.norm()).fold(0.0, f64::max);
            let a = &r * (0.9 / rho);
            let g = random(&mut rng, n, n);
            let q = &g * g.transpose();
            let x = dlyap(&a, &q).unwrap();
            let res = (&a * &x * a.transpose() - &x + &q).norm_l2()
                / (a.norm_l2().powi(2) * x.norm_l2() + x.norm_l2() + q.norm_l2());
            assert!(res <= 1e-12, "n = {n}: {res:e}");
        }
    }

    #[test]
    fn random_sylvester_residuals() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        for &(m, n) in &[(1usize, 1usize), (2, 5), (7, 3), (40, 12), (80, 80)] {
            let a = stable(&mut rng, m);
            let b = stable(&mut rng, n);
            let c = random(&mut rng, m, n);
            let x = sylvester(&a, &b, &c).unwrap();
            let res = (&a * &x + &x * &b + &c).norm_l2() / ((a.norm_l2() + b.norm_l2()) * x.norm_l2() + c.norm_l2());
            assert!(res <= 1e-12, "{m}x{n}: {res:e}");
            let ad = &a * 0.1;
            let bd = &b * 0.1;
            let x = dsylvester(&ad, &bd, &c).unwrap();
            let res = (&ad * &x * bd.transpose() - &x + &c).norm_l2()
                / ((ad.norm_l2() * bd.norm_l2() + 1.0) * x.norm_l2() + c.norm_l2());
            assert!(res <= 1e-12, "discrete {m}x{n}: {res:e}");
        }
    }

    #[test]
    fn singular_stein_with_unit_circle_pairs() {
        // A rotation by 0.4 rad: λ = e^{±0.4j}, λ·λ̄ = 1, so X = AXAᵀ + I has no solution
        // (scipy returns ‖X‖ ≈ 5e15 here).
        let (c, s) = (0.4f64.cos(), 0.4f64.sin());
        let a = Mat::from_fn(2, 2, |i, j| [[c, -s], [s, c]][i][j]);
        let q = Mat::<f64>::identity(2, 2);
        let e = dlyap(&a, &q).unwrap_err();
        assert!(matches!(e, LinalgError::Singular { .. }), "{e}");
        assert!(e.to_string().contains("unit circle"), "{e}");
        // Embedded in a larger stable system, with the pair rotated by a random
        // orthogonal similarity: still caught.
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let n = 7;
        let mut a7 = Mat::<f64>::zeros(n, n);
        for i in 0..n {
            a7[(i, i)] = 0.3 * (rng.random::<f64>() - 0.5);
        }
        a7[(0, 0)] = c;
        a7[(0, 1)] = -s;
        a7[(1, 0)] = s;
        a7[(1, 1)] = c;
        let qr = random(&mut rng, n, n).qr();
        let u = qr.compute_Q();
        let a7 = &u * &a7 * u.transpose();
        assert!(matches!(
            dlyap(&a7, &Mat::identity(n, n)),
            Err(LinalgError::Singular { .. })
        ));
        // An undamped oscillator: λ + λ̄ = 0 for the continuous equation.
        let osc = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-4.0, 0.0]][i][j]);
        let e = lyap(&osc, &q).unwrap_err();
        assert!(e.to_string().contains("λ + μ = 0"), "{e}");
        // Slightly inside the unit circle: solvable, with an absolute residual at rounding.
        let r = 0.999;
        let ar = &a * r;
        let x = dlyap(&ar, &q).unwrap();
        let res = &ar * &x * ar.transpose() - &x + &q;
        assert!(res.norm_l2() <= 1e-12 * x.norm_l2(), "{}", res.norm_l2());
    }

    #[test]
    fn singular_and_bad_input() {
        // λ(A) + λ(Aᵀ) = 0 for A = [0 1; −1 0] (undamped oscillator): no unique solution.
        let a = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-1.0, 0.0]][i][j]);
        let q = Mat::<f64>::identity(2, 2);
        assert!(matches!(lyap(&a, &q), Err(LinalgError::Singular { .. })));
        let q3 = Mat::<f64>::identity(3, 3);
        match lyap(&a, &q3) {
            Err(LinalgError::Shape { arg, expected, got }) => {
                assert_eq!(arg, "Q");
                assert!(expected.contains("2×2") && got == "3×3");
            }
            other => panic!("{other:?}"),
        }
        let mut an = a.clone();
        an[(0, 0)] = f64::NAN;
        assert!(matches!(lyap(&an, &q), Err(LinalgError::NotFinite { arg: "A" })));
        let rect = Mat::<f64>::zeros(2, 3);
        assert!(matches!(lyap(&rect, &q), Err(LinalgError::Shape { arg: "A", .. })));
    }
}
