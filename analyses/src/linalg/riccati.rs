//! Continuous and discrete algebraic Riccati equations with diagnostics.
//!
//! # Purpose
//! * CARE $A^\mathsf{T}X + XA - (XB + S)R^{-1}(B^\mathsf{T}X + S^\mathsf{T}) + Q = 0$
//!   (LQ regulator, Kalman–Bucy filter by duality);
//! * DARE $X = A^\mathsf{T}XA - (A^\mathsf{T}XB + S)(R + B^\mathsf{T}XB)^{-1}
//!   (B^\mathsf{T}XA + S^\mathsf{T}) + Q$ (discrete regulator, the steady-state Kalman
//!   filter (4-7c..e) by duality).
//!
//! Cross terms are removed first: $\tilde A = A - BR^{-1}S^\mathsf{T}$,
//! $\tilde Q = Q - SR^{-1}S^\mathsf{T}$, $G = BR^{-1}B^\mathsf{T}$, leaving
//! $\tilde A^\mathsf{T}X + X\tilde A - XGX + \tilde Q = 0$ and
//! $X = \tilde A^\mathsf{T}X(I + GX)^{-1}\tilde A + \tilde Q$.
//!
//! # Method
//! * CARE: matrix sign function of the Hamiltonian
//!   $H = \begin{bmatrix}\tilde A & -G\\ -\tilde Q & -\tilde A^\mathsf{T}\end{bmatrix}$ by
//!   Newton's iteration with determinantal scaling (Roberts 1971; Byers 1987); $X$ spans
//!   the stable invariant subspace: $[Z_{12};\ Z_{22} + I]X = -[Z_{11} + I;\ Z_{21}]$
//!   (least squares). The iteration stops when the relative step falls below
//!   $100\cdot 2n\cdot u$, or when it stagnates below $10^{-8}$ (rounding floor at large
//!   $n$). Then Newton–Kleinman refinement (Kleinman 1968): solve
//!   $A_k^\mathsf{T}\Delta + \Delta A_k = -\mathcal{R}(X_k)$, $A_k = \tilde A - GX_k$,
//!   while the residual decreases (at most 3 steps).
//! * DARE: structure-preserving doubling (Chu, Fan, Lin & Wang 2004):
//!   $A_{k+1} = A_k(I + G_kH_k)^{-1}A_k$, $G_{k+1} = G_k + A_k(I + G_kH_k)^{-1}G_kA_k^\mathsf{T}$,
//!   $H_{k+1} = H_k + A_k^\mathsf{T}H_k(I + G_kH_k)^{-1}A_k$, $H_k \to X$ quadratically;
//!   then Newton–Hewer refinement $\Delta = A_c^\mathsf{T}\Delta A_c + \mathcal{R}(X)$.
//!
//! # Diagnostics
//! * relative residual (CARE)
//!   $\|\mathcal{R}(X)\|_F / (\|\tilde Q\|_F + 2\|\tilde A\|_F\|X\|_F + \|G\|_F\|X\|_F^2)$;
//!   (DARE) $\|\mathcal{R}(X)\|_F / (\|\tilde Q\|_F + \|X\|_F + \|\tilde A\|_F^2\|X\|_F)$;
//! * closed-loop spectral abscissa $\max\operatorname{Re}\lambda(\tilde A - GX)$ (CARE) or
//!   spectral radius $\rho((I + GX)^{-1}\tilde A)$ (DARE);
//! * condition estimate in the form of Byers (1985):
//!   $\kappa = \|\Omega^{-1}\|\,(\|\tilde Q\| + 2\|\tilde A\|\|X\| + \|G\|\|X\|^2)/\|X\|$ with
//!   $\Omega(\Delta) = A_c^\mathsf{T}\Delta + \Delta A_c$ (DARE: $\Delta - A_c^\mathsf{T}\Delta A_c$
//!   and $\|\tilde A\|^2\|X\|(1 + \|G\|\|X\|)$ in the numerator); $\|\Omega^{-1}\|_F$ is
//!   estimated by four steps of power iteration on $\Omega^{-*}\Omega^{-1}$ (a lower bound,
//!   usually within a factor 2). A relative residual near $u$ with $\kappa \gg 1/u$ warns
//!   that $X$ itself may be inaccurate.
//!
//! # Errors
//! Typed [`LinalgError`]s: shapes (naming the argument and both shapes), non-finite input,
//! $R$ not symmetric positive definite, and
//! [`LinalgError::NoStabilizingSolution`] when the Hamiltonian/symplectic spectrum
//! touches the stability boundary (e.g. an uncontrollable mode on the imaginary axis or
//! unit circle) or the computed closed loop is not stable (e.g. an uncontrollable unstable
//! mode).

use super::error::{LinalgError, check_finite, check_shape, check_square};
use super::expm::norm1;
use super::lyapunov::{SylvesterSolver, lyap};
use crate::fmt::short;
use faer::Mat;
use faer::linalg::solvers::{Solve, SolveLstsq};

/// Diagnostics of a Riccati solution.
#[derive(Debug, Clone, PartialEq)]
pub struct RiccatiDiagnostics {
    /// Relative residual (see the module documentation for the scaling).
    pub rel_residual: f64,
    /// CARE: max Re λ(A_c); DARE: ρ(A_c).
    pub closed_loop_stability: f64,
    /// Byers-type condition estimate.
    pub condition_estimate: f64,
    /// Iterations of the main method (sign function / doubling).
    pub iterations: usize,
    /// Newton refinement steps taken.
    pub refinement_steps: usize,
    /// Method name.
    pub method: &'static str,
    /// Absolute residual $\|\mathcal{R}(X)\|_F$ of the problem as given (original
    /// coordinates, after undoing any balancing).
    pub abs_residual: f64,
    /// The symplectic balancing applied (smallest and largest diagonal scale
    /// $x = D\tilde x$), or (1, 1) when none was needed.
    pub balancing: (f64, f64),
}

/// Symplectic balancing of the Hamiltonian $\begin{bmatrix}A & -G\\ -Q & -A^\mathsf{T}\end{bmatrix}$
/// (Benner 2000): a diagonal $D$ of powers of two such that in $\tilde A = D^{-1}AD$,
/// $\tilde G = D^{-1}GD^{-1}$, $\tilde Q = DQD$ row $i$ of $[\tilde A\ \tilde G]$ and column
/// $i$ of $[\tilde A;\ \tilde Q]$ have comparable norms (Osborne's iteration, LAPACK
/// `DGEBAL`'s criterion). The CARE and the DARE in $\tilde{\ }$ coordinates have the
/// solution $\tilde X = DXD$. Returns $D$'s diagonal, all ones when no entry would move
/// by more than a factor $2^3$ (well-scaled problems are solved as given).
fn symplectic_balance(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut d = vec![1.0f64; n];
    // Row-major copies (the sweeps read rows and columns of each n² times).
    let rm = |m: &Mat<f64>| -> Vec<f64> { (0..n).flat_map(|i| (0..n).map(move |j| m[(i, j)])).collect() };
    let (a, g, q) = (rm(a), rm(g), rm(q));
    for _sweep in 0..100 {
        let mut changed = false;
        for i in 0..n {
            let (mut c, mut r) = (0.0f64, 0.0f64);
            for j in 0..n {
                if j != i {
                    c += (a[j * n + i] * d[i] / d[j]).abs();
                    r += (a[i * n + j] * d[j] / d[i]).abs();
                }
                c += (q[j * n + i] * d[j] * d[i]).abs();
                r += (g[i * n + j] / (d[i] * d[j])).abs();
            }
            if c == 0.0 || r == 0.0 || !c.is_finite() || !r.is_finite() {
                continue;
            }
            // f = 2^k with c·f ≈ r/f.
            let mut f = 1.0;
            let (mut cc, mut rr) = (c, r);
            while cc < rr / 2.0 && f < 2f64.powi(60) {
                f *= 2.0;
                cc *= 2.0;
                rr /= 2.0;
            }
            while cc > 2.0 * rr && f > 2f64.powi(-60) {
                f /= 2.0;
                cc /= 2.0;
                rr *= 2.0;
            }
            if (cc + rr) < 0.95 * (c + r) {
                d[i] *= f;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    if d.iter().all(|x| x.log2().abs() <= 3.0) {
        vec![1.0; n]
    } else {
        d
    }
}

/// Whether a solver estimates the condition of the equation.
///
/// The estimate costs two real Schur forms and eight Lyapunov/Stein solves of order $n$
/// on top of the solution: what a design reports once, not what a fixed-point iteration
/// that solves thousands of equations needs (the operator model's regulator and filter).
/// Skipping it changes nothing else: the solution, residual and closed loop are the same.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Condition {
    /// Estimate it ([`RiccatiDiagnostics::condition_estimate`]).
    Estimate,
    /// Do not; the diagnostic is NaN.
    Skip,
}

/// Solves a CARE (`continuous`) or DARE in $G$-form after symplectic balancing; the
/// solution, closed loop and residuals are those of the problem as given.
fn solve_balanced(
    a: &Mat<f64>,
    g: &Mat<f64>,
    q: &Mat<f64>,
    continuous: bool,
    cond: Condition,
) -> Result<RiccatiSolution, LinalgError> {
    let d = symplectic_balance(a, g, q);
    if d.iter().all(|x| *x == 1.0) {
        return if continuous {
            care_core(a, g, q, cond)
        } else {
            dare_core(a, g, q, cond)
        };
    }
    let n = a.nrows();
    let at = Mat::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
    let gt = Mat::from_fn(n, n, |i, j| g[(i, j)] / (d[i] * d[j]));
    let qt = Mat::from_fn(n, n, |i, j| q[(i, j)] * d[i] * d[j]);
    // The balanced problem's own estimate is replaced by the given problem's below.
    let mut sol = if continuous {
        care_core(&at, &gt, &qt, Condition::Skip)
    } else {
        dare_core(&at, &gt, &qt, Condition::Skip)
    }
    .map_err(|e| match e {
        LinalgError::NoStabilizingSolution { reason } => LinalgError::NoStabilizingSolution {
            reason: format!(
                "{reason} (after balancing the badly scaled problem by 2^{} .. 2^{})",
                d.iter().map(|x| x.log2()).fold(f64::INFINITY, f64::min),
                d.iter().map(|x| x.log2()).fold(f64::NEG_INFINITY, f64::max)
            ),
        },
        other => other,
    })?;
    // X = D⁻¹ X̃ D⁻¹; closed loop A − GX = D (Ã − G̃X̃) D⁻¹ (DARE likewise).
    sol.x = symmetrize(&Mat::from_fn(n, n, |i, j| sol.x[(i, j)] / (d[i] * d[j])));
    sol.closed_loop = Mat::from_fn(n, n, |i, j| sol.closed_loop[(i, j)] * d[i] / d[j]);
    let (res, rel) = if continuous {
        let r = care_residual(a, g, q, &sol.x);
        let rel = care_rel(a, g, q, &sol.x, &r);
        (r, rel)
    } else {
        let (r, _) = dare_residual(a, g, q, &sol.x);
        let rel = dare_rel(a, q, &sol.x, &r);
        (r, rel)
    };
    sol.diagnostics.abs_residual = fro(&res);
    // The condition of the problem as given (Byers' estimate is not invariant under the
    // diagonal similarity; balancing improves the accuracy reached, not the sensitivity of
    // X to norm-wise perturbations of the given data).
    let ac = &sol.closed_loop;
    let xn = fro(&sol.x).max(f64::MIN_POSITIVE);
    sol.diagnostics.condition_estimate = match cond {
        Condition::Skip => f64::NAN,
        Condition::Estimate => {
            let inv_norm = (|| {
                let s_act = SylvesterSolver::lyapunov(&ac.transpose().to_owned())?;
                let s_ac = SylvesterSolver::lyapunov(ac)?;
                if continuous {
                    inverse_operator_norm(n, |c| s_act.solve_continuous(&(-c)), |c| s_ac.solve_continuous(&(-c)))
                } else {
                    inverse_operator_norm(n, |c| s_act.solve_discrete(c), |c| s_ac.solve_discrete(c))
                }
            })()
            .unwrap_or(f64::INFINITY);
            if continuous {
                inv_norm * (fro(q) + 2.0 * fro(a) * xn + fro(g) * xn * xn) / xn
            } else {
                inv_norm * (fro(q) + fro(a).powi(2) * xn * (1.0 + fro(g) * xn)) / xn
            }
        }
    };
    // The balanced problem's relative residual is the meaningful one (rounding in the
    // given coordinates is amplified by the scaling); keep the larger of the two.
    sol.diagnostics.rel_residual = sol.diagnostics.rel_residual.max(rel.min(1.0));
    sol.diagnostics.balancing = (
        d.iter().copied().fold(f64::INFINITY, f64::min),
        d.iter().copied().fold(0.0, f64::max),
    );
    Ok(sol)
}

/// A stabilising Riccati solution.
#[derive(Debug, Clone)]
pub struct RiccatiSolution {
    /// $X = X^\mathsf{T}$.
    pub x: Mat<f64>,
    /// Closed-loop matrix: CARE $\tilde A - GX$; DARE $(I + GX)^{-1}\tilde A$.
    pub closed_loop: Mat<f64>,
    /// Gain: CARE $R^{-1}(B^\mathsf{T}X + S^\mathsf{T})$, DARE
    /// $(R + B^\mathsf{T}XB)^{-1}(B^\mathsf{T}XA + S^\mathsf{T})$ (empty for the `_g` forms).
    pub gain: Mat<f64>,
    /// Diagnostics.
    pub diagnostics: RiccatiDiagnostics,
}

fn fro(m: &Mat<f64>) -> f64 {
    m.norm_l2()
}

fn symmetrize(x: &Mat<f64>) -> Mat<f64> {
    let n = x.nrows();
    Mat::from_fn(n, n, |i, j| 0.5 * (x[(i, j)] + x[(j, i)]))
}

fn check_symmetric(arg: &'static str, m: &Mat<f64>) -> Result<(), LinalgError> {
    let n = m.nrows();
    let scale = m.norm_max().max(f64::MIN_POSITIVE);
    for j in 0..n {
        for i in 0..j {
            if (m[(i, j)] - m[(j, i)]).abs() > 1e-10 * scale {
                return Err(LinalgError::SingularArg {
                    arg,
                    detail: format!(
                        "not symmetric: entry ({i},{j}) = {} vs ({j},{i}) = {}",
                        m[(i, j)],
                        m[(j, i)]
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Reduced data of a Riccati problem: Ã, G, Q̃ and what is needed for the gain.
struct Reduced {
    a: Mat<f64>,
    g: Mat<f64>,
    q: Mat<f64>,
    /// R⁻¹ (for the gain), B, S.
    rinv: Mat<f64>,
    b: Mat<f64>,
    s: Mat<f64>,
    r: Mat<f64>,
}

fn reduce(
    a: &Mat<f64>,
    b: &Mat<f64>,
    q: &Mat<f64>,
    r: &Mat<f64>,
    s: Option<&Mat<f64>>,
) -> Result<Reduced, LinalgError> {
    check_square("A", a)?;
    let n = a.nrows();
    check_shape("B", b, n, b.ncols(), "rows of B = order of A")?;
    let m = b.ncols();
    check_shape("Q", q, n, n, "same as A")?;
    check_shape("R", r, m, m, "columns of B")?;
    for (name, mat) in [("A", a), ("B", b), ("Q", q), ("R", r)] {
        check_finite(name, mat)?;
    }
    check_symmetric("Q", q)?;
    check_symmetric("R", r)?;
    let s = match s {
        Some(s) => {
            check_shape("S", s, n, m, "rows of A × columns of B")?;
            check_finite("S", s)?;
            s.clone()
        }
        None => Mat::zeros(n, m),
    };
    let llt = r.llt(faer::Side::Lower).map_err(|_| LinalgError::SingularArg {
        arg: "R",
        detail: "not positive definite (Cholesky failed); singular control weighting is not supported".into(),
    })?;
    let rinv = llt.solve(Mat::<f64>::identity(m, m));
    let rinv = symmetrize(&rinv);
    let at = a - b * &rinv * s.transpose();
    let g = symmetrize(&(b * &rinv * b.transpose()));
    let qt = symmetrize(&(q - &s * &rinv * s.transpose()));
    Ok(Reduced {
        a: at,
        g,
        q: qt,
        rinv,
        b: b.clone(),
        s,
        r: r.clone(),
    })
}

fn care_residual(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>, x: &Mat<f64>) -> Mat<f64> {
    let r = a.transpose() * x + x * a - x * g * x + q;
    symmetrize(&r)
}

fn care_rel(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>, x: &Mat<f64>, res: &Mat<f64>) -> f64 {
    let xn = fro(x);
    fro(res) / (fro(q) + 2.0 * fro(a) * xn + fro(g) * xn * xn).max(f64::MIN_POSITIVE)
}

fn spectral_abscissa(m: &Mat<f64>) -> Result<f64, LinalgError> {
    let ev = m.eigenvalues().map_err(|_| LinalgError::NoConvergence {
        method: "eigenvalues of the closed loop",
        iterations: 0,
        detail: "QR did not converge".into(),
    })?;
    Ok(ev.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max))
}

fn spectral_radius(m: &Mat<f64>) -> Result<f64, LinalgError> {
    let ev = m.eigenvalues().map_err(|_| LinalgError::NoConvergence {
        method: "eigenvalues of the closed loop",
        iterations: 0,
        detail: "QR did not converge".into(),
    })?;
    Ok(ev.iter().map(|z| z.norm()).fold(0.0, f64::max))
}

/// A relative residual above this after refinement means the returned matrix would be
/// wrong, not merely inaccurate: report an error instead.
const MAX_REL_RESIDUAL: f64 = 1e-6;

fn check_residual(method: &'static str, rel: f64) -> Result<(), LinalgError> {
    if rel > MAX_REL_RESIDUAL || !rel.is_finite() {
        return Err(LinalgError::NoConvergence {
            method,
            iterations: 0,
            detail: format!(
                "relative residual {} after refinement exceeds {}: the problem is too ill-conditioned",
                short(rel, 3),
                short(MAX_REL_RESIDUAL, 2)
            ),
        });
    }
    Ok(())
}

/// Estimates ‖Ω⁻¹‖ (operator norm on the Frobenius space) by power iteration on
/// Ω⁻*Ω⁻¹, given solvers for Ω⁻¹ and its adjoint.
fn inverse_operator_norm(
    n: usize,
    inv: impl Fn(&Mat<f64>) -> Result<Mat<f64>, LinalgError>,
    inv_adj: impl Fn(&Mat<f64>) -> Result<Mat<f64>, LinalgError>,
) -> Result<f64, LinalgError> {
    // Deterministic start: a smooth symmetric matrix with all entries nonzero.
    let mut y = Mat::<f64>::from_fn(n, n, |i, j| 1.0 + 0.1 * (((i + 1) * (j + 1)) as f64).sin());
    let mut est = 0.0;
    for _ in 0..4 {
        let nrm = fro(&y);
        if nrm == 0.0 {
            return Ok(0.0);
        }
        y = &y * (1.0 / nrm);
        let w = inv(&y)?;
        est = fro(&w);
        y = inv_adj(&w)?;
    }
    Ok(est)
}

/// CARE $A^\mathsf{T}X + XA - XGX + Q = 0$ with $G = G^\mathsf{T} \succeq 0$ given directly.
pub fn care_g(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>) -> Result<RiccatiSolution, LinalgError> {
    check_square("A", a)?;
    let n = a.nrows();
    check_shape("G", g, n, n, "same as A")?;
    check_shape("Q", q, n, n, "same as A")?;
    for (name, mat) in [("A", a), ("G", g), ("Q", q)] {
        check_finite(name, mat)?;
    }
    check_symmetric("G", g)?;
    check_symmetric("Q", q)?;
    solve_balanced(a, &symmetrize(g), &symmetrize(q), true, Condition::Estimate)
}

fn care_core(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>, cond: Condition) -> Result<RiccatiSolution, LinalgError> {
    let n = a.nrows();
    if n == 0 {
        return Ok(RiccatiSolution {
            x: Mat::zeros(0, 0),
            closed_loop: Mat::zeros(0, 0),
            gain: Mat::zeros(0, 0),
            diagnostics: RiccatiDiagnostics {
                rel_residual: 0.0,
                closed_loop_stability: f64::NEG_INFINITY,
                condition_estimate: 0.0,
                iterations: 0,
                refinement_steps: 0,
                method: "sign function",
                abs_residual: 0.0,
                balancing: (1.0, 1.0),
            },
        });
    }
    let nn = 2 * n;
    // Hamiltonian H = [A, −G; −Q, −Aᵀ].
    let mut z = Mat::<f64>::zeros(nn, nn);
    for j in 0..n {
        for i in 0..n {
            z[(i, j)] = a[(i, j)];
            z[(i, n + j)] = -g[(i, j)];
            z[(n + i, j)] = -q[(i, j)];
            z[(n + i, n + j)] = -a[(j, i)];
        }
    }
    let id = Mat::<f64>::identity(nn, nn);
    let tol = 1e2 * nn as f64 * f64::EPSILON;
    let mut iterations = 0;
    let mut converged = false;
    let mut last = f64::INFINITY;
    for k in 0..100 {
        iterations = k + 1;
        let prev = last;
        let lu = z.partial_piv_lu();
        // |det Z|^{1/(2n)} from the U factor.
        let u = lu.U();
        let mut logdet = 0.0;
        let mut singular = false;
        for i in 0..nn {
            let d = u[(i, i)].abs();
            if d == 0.0 || !d.is_finite() {
                singular = true;
                break;
            }
            logdet += d.ln();
        }
        if singular {
            return Err(LinalgError::NoStabilizingSolution {
                reason: "the Hamiltonian matrix has an eigenvalue at 0 (or the sign iteration broke down)".into(),
            });
        }
        let c = (logdet / nn as f64).exp();
        let zinv = lu.solve(&id);
        let znew = (&z * (1.0 / c) + &zinv * c) * 0.5;
        let diff = norm1(&(&znew - &z));
        let scale = norm1(&znew);
        z = znew;
        if !diff.is_finite() {
            break;
        }
        last = diff / scale;
        // Converged, or stagnated at the rounding floor (large n: the step stops
        // decreasing once it is dominated by rounding; Newton refinement follows).
        if last <= tol || (last <= 1e-8 && last >= 0.5 * prev) {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(LinalgError::NoStabilizingSolution {
            reason: format!(
                "the sign iteration did not converge ({iterations} iterations, last relative step {}): the Hamiltonian has eigenvalues on or near the imaginary axis",
                short(last, 3)
            ),
        });
    }
    // [Z12; Z22 + I] X = −[Z11 + I; Z21]
    let lhs = Mat::<f64>::from_fn(nn, n, |i, j| {
        if i < n {
            z[(i, n + j)]
        } else {
            z[(i, n + j)] + if i - n == j { 1.0 } else { 0.0 }
        }
    });
    let rhs = Mat::<f64>::from_fn(nn, n, |i, j| {
        if i < n {
            -(z[(i, j)] + if i == j { 1.0 } else { 0.0 })
        } else {
            -z[(i, j)]
        }
    });
    let x0 = lhs.qr().solve_lstsq(&rhs);
    if (0..n).any(|j| (0..n).any(|i| !x0[(i, j)].is_finite())) {
        return Err(LinalgError::NoStabilizingSolution {
            reason: "the stable invariant subspace of the Hamiltonian is not a graph [I; X] ((A, B) not stabilisable)"
                .into(),
        });
    }
    let mut x = symmetrize(&x0);
    // Newton–Kleinman refinement.
    let mut res = care_residual(a, g, q, &x);
    let mut rel = care_rel(a, g, q, &x, &res);
    let mut steps = 0;
    for _ in 0..3 {
        if rel <= 4.0 * f64::EPSILON {
            break;
        }
        let ak = a - g * &x;
        // A_kᵀ Δ + Δ A_k + R = 0 → lyap(A_kᵀ, R)
        let Ok(delta) = lyap(&ak.transpose().to_owned(), &res) else {
            break;
        };
        let xn = symmetrize(&(&x + &delta));
        let resn = care_residual(a, g, q, &xn);
        let reln = care_rel(a, g, q, &xn, &resn);
        if reln < rel {
            x = xn;
            res = resn;
            rel = reln;
            steps += 1;
        } else {
            break;
        }
    }
    check_residual("CARE", rel)?;
    let ac = a - g * &x;
    let abscissa = spectral_abscissa(&ac)?;
    let axis_tol = 1e-10 * fro(a).max(f64::MIN_POSITIVE);
    if abscissa >= 0.0 {
        return Err(LinalgError::NoStabilizingSolution {
            reason: if abscissa <= axis_tol {
                format!(
                    "the computed closed loop A − GX has an eigenvalue on the imaginary axis to the precision of the data (Re λ = {}, within 1e-10·‖A‖_F = {}): a mode on the axis that the inputs cannot move ((A, B) not stabilisable) or the weights do not see, or a problem too ill-conditioned to decide",
                    short(abscissa, 3),
                    short(axis_tol, 3)
                )
            } else {
                format!(
                    "the computed closed loop A − GX has an eigenvalue with Re λ = {} > 0: an unstable mode is not stabilisable",
                    short(abscissa, 3)
                )
            },
        });
    }
    // Condition estimate (∞ when the closed-loop Lyapunov operator is numerically singular).
    let cond = match cond {
        Condition::Skip => f64::NAN,
        Condition::Estimate => {
            let inv_norm = (|| {
                let s_act = SylvesterSolver::lyapunov(&ac.transpose().to_owned())?;
                let s_ac = SylvesterSolver::lyapunov(&ac)?;
                inverse_operator_norm(n, |c| s_act.solve_continuous(&(-c)), |c| s_ac.solve_continuous(&(-c)))
            })()
            .unwrap_or(f64::INFINITY);
            let xn = fro(&x).max(f64::MIN_POSITIVE);
            inv_norm * (fro(q) + 2.0 * fro(a) * xn + fro(g) * xn * xn) / xn
        }
    };
    Ok(RiccatiSolution {
        x,
        closed_loop: ac,
        gain: Mat::zeros(0, 0),
        diagnostics: RiccatiDiagnostics {
            rel_residual: rel,
            closed_loop_stability: abscissa,
            condition_estimate: cond,
            iterations,
            refinement_steps: steps,
            method: "matrix sign function + Newton–Kleinman",
            abs_residual: fro(&res),
            balancing: (1.0, 1.0),
        },
    })
}

/// CARE with $B$, $R$ and optional cross term $S$; the gain is
/// $K = R^{-1}(B^\mathsf{T}X + S^\mathsf{T})$ and the closed loop $A - BK$.
pub fn care(
    a: &Mat<f64>,
    b: &Mat<f64>,
    q: &Mat<f64>,
    r: &Mat<f64>,
    s: Option<&Mat<f64>>,
) -> Result<RiccatiSolution, LinalgError> {
    care_with(a, b, q, r, s, Condition::Estimate)
}

/// [`care`], estimating the condition or not ([`Condition`]).
pub fn care_with(
    a: &Mat<f64>,
    b: &Mat<f64>,
    q: &Mat<f64>,
    r: &Mat<f64>,
    s: Option<&Mat<f64>>,
    cond: Condition,
) -> Result<RiccatiSolution, LinalgError> {
    let red = reduce(a, b, q, r, s)?;
    let mut sol = solve_balanced(&red.a, &red.g, &red.q, true, cond)?;
    sol.gain = &red.rinv * (red.b.transpose() * &sol.x + red.s.transpose());
    Ok(sol)
}

fn dare_residual(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>, x: &Mat<f64>) -> (Mat<f64>, Mat<f64>) {
    // R(X) = Aᵀ X (I + G X)⁻¹ A − X + Q ; A_c = (I + G X)⁻¹ A
    let n = a.nrows();
    let w = Mat::<f64>::identity(n, n) + g * x;
    let ac = w.partial_piv_lu().solve(a);
    let r = a.transpose() * x * &ac - x + q;
    (symmetrize(&r), ac)
}

fn dare_rel(a: &Mat<f64>, q: &Mat<f64>, x: &Mat<f64>, res: &Mat<f64>) -> f64 {
    let xn = fro(x);
    fro(res) / (fro(q) + xn + fro(a).powi(2) * xn).max(f64::MIN_POSITIVE)
}

/// DARE $X = A^\mathsf{T}X(I + GX)^{-1}A + Q$ with $G = G^\mathsf{T} \succeq 0$ given directly.
pub fn dare_g(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>) -> Result<RiccatiSolution, LinalgError> {
    check_square("A", a)?;
    let n = a.nrows();
    check_shape("G", g, n, n, "same as A")?;
    check_shape("Q", q, n, n, "same as A")?;
    for (name, mat) in [("A", a), ("G", g), ("Q", q)] {
        check_finite(name, mat)?;
    }
    check_symmetric("G", g)?;
    check_symmetric("Q", q)?;
    solve_balanced(a, &symmetrize(g), &symmetrize(q), false, Condition::Estimate)
}

/// The structure-preserving doubling iteration alone for $X = A^TXA - A^TXG(I+GX)^{-1}...$,
/// i.e. the DARE in $G$-form of [`dare_g`], without the Hewer refinement and the
/// diagnostics: for small problems solved many times (a likelihood sweep calls it once per
/// grid point). Inputs are not validated beyond shapes; the caller owns the problem. The
/// iteration stops at a relative step of $10n\,u$; a stagnating or diverging iteration is an
/// error, as in [`dare_g`].
pub fn dare_g_fast(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>) -> Result<Mat<f64>, LinalgError> {
    check_square("A", a)?;
    let n = a.nrows();
    check_shape("G", g, n, n, "same as A")?;
    check_shape("Q", q, n, n, "same as A")?;
    let (x, _, _) = sda(a, g, q)?;
    Ok(x)
}

/// SDA iterations: returns (X, iterations, last relative step).
fn sda(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>) -> Result<(Mat<f64>, usize, f64), LinalgError> {
    let n = a.nrows();
    let id = Mat::<f64>::identity(n, n);
    let mut ak = a.clone();
    let mut gk = g.clone();
    let mut hk = q.clone();
    let mut iterations = 0;
    let mut converged = false;
    let mut last = f64::INFINITY;
    let tol = 1e1 * n.max(1) as f64 * f64::EPSILON;
    for k in 0..100 {
        iterations = k + 1;
        let w = &id + &gk * &hk;
        let lu = w.partial_piv_lu();
        let v1 = lu.solve(&ak); // W⁻¹ A_k
        let v2 = lu.solve(&gk); // W⁻¹ G_k
        let a_next = &ak * &v1;
        let g_next = symmetrize(&(&gk + &ak * &v2 * ak.transpose()));
        let h_next = symmetrize(&(&hk + ak.transpose() * &hk * &v1));
        let diff = fro(&(&h_next - &hk));
        let scale = fro(&h_next);
        ak = a_next;
        gk = g_next;
        hk = h_next;
        if !(diff.is_finite() && scale.is_finite()) {
            break;
        }
        last = diff / scale.max(f64::MIN_POSITIVE);
        if last <= tol || (fro(&ak) <= tol * fro(a).max(1.0) && last <= 1e3 * tol) {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(LinalgError::NoStabilizingSolution {
            reason: if last.is_finite() {
                format!(
                    "the doubling iteration did not converge ({iterations} iterations, last relative step {}): the symplectic pencil has eigenvalues on or near the unit circle",
                    short(last, 3)
                )
            } else {
                format!(
                    "the doubling iteration broke down at step {iterations} (I + G_k H_k singular or overflow): a mode on or outside the unit circle that the inputs cannot move ((A, B) not stabilisable) or the weights do not see"
                )
            },
        });
    }
    Ok((hk, iterations, last))
}

fn dare_core(a: &Mat<f64>, g: &Mat<f64>, q: &Mat<f64>, cond: Condition) -> Result<RiccatiSolution, LinalgError> {
    let (hk, iterations, _) = sda(a, g, q)?;
    let n = a.nrows();
    let mut x = hk;
    let (mut res, mut ac) = dare_residual(a, g, q, &x);
    let mut rel = dare_rel(a, q, &x, &res);
    let mut steps = 0;
    for _ in 0..3 {
        if rel <= 4.0 * f64::EPSILON {
            break;
        }
        // Δ = A_cᵀ Δ A_c + R
        let Ok(solver) = SylvesterSolver::lyapunov(&ac.transpose().to_owned()) else {
            break;
        };
        let Ok(delta) = solver.solve_discrete(&res) else { break };
        let xn = symmetrize(&(&x + &delta));
        let (resn, acn) = dare_residual(a, g, q, &xn);
        let reln = dare_rel(a, q, &xn, &resn);
        if reln < rel {
            x = xn;
            res = resn;
            ac = acn;
            rel = reln;
            steps += 1;
        } else {
            break;
        }
    }
    check_residual("DARE", rel)?;
    let rho = spectral_radius(&ac)?;
    if rho >= 1.0 {
        return Err(LinalgError::NoStabilizingSolution {
            reason: if (rho - 1.0).abs() <= 1e-8 {
                format!(
                    "the computed closed loop has an eigenvalue on the unit circle (spectral radius {}): a mode on the circle that the inputs cannot move ((A, B) not stabilisable) or the weights do not see",
                    short(rho, 10)
                )
            } else {
                format!(
                    "the computed closed loop has spectral radius {} > 1: an unstable mode is not stabilisable",
                    short(rho, 6)
                )
            },
        });
    }
    let cond = match cond {
        Condition::Skip => f64::NAN,
        Condition::Estimate => {
            let inv_norm = (|| {
                let s_act = SylvesterSolver::lyapunov(&ac.transpose().to_owned())?;
                let s_ac = SylvesterSolver::lyapunov(&ac)?;
                inverse_operator_norm(n, |c| s_act.solve_discrete(c), |c| s_ac.solve_discrete(c))
            })()
            .unwrap_or(f64::INFINITY);
            let xn = fro(&x).max(f64::MIN_POSITIVE);
            inv_norm * (fro(q) + fro(a).powi(2) * xn * (1.0 + fro(g) * xn)) / xn
        }
    };
    Ok(RiccatiSolution {
        x,
        closed_loop: ac,
        gain: Mat::zeros(0, 0),
        diagnostics: RiccatiDiagnostics {
            rel_residual: rel,
            closed_loop_stability: rho,
            condition_estimate: cond,
            iterations,
            refinement_steps: steps,
            method: "structure-preserving doubling + Newton–Hewer",
            abs_residual: fro(&res),
            balancing: (1.0, 1.0),
        },
    })
}

/// DARE with $B$, $R$ and optional cross term $S$; the gain is
/// $K = (R + B^\mathsf{T}XB)^{-1}(B^\mathsf{T}XA + S^\mathsf{T})$ and the closed loop
/// $A - BK$.
pub fn dare(
    a: &Mat<f64>,
    b: &Mat<f64>,
    q: &Mat<f64>,
    r: &Mat<f64>,
    s: Option<&Mat<f64>>,
) -> Result<RiccatiSolution, LinalgError> {
    dare_with(a, b, q, r, s, Condition::Estimate)
}

/// [`dare`], estimating the condition or not ([`Condition`]).
pub fn dare_with(
    a: &Mat<f64>,
    b: &Mat<f64>,
    q: &Mat<f64>,
    r: &Mat<f64>,
    s: Option<&Mat<f64>>,
    cond: Condition,
) -> Result<RiccatiSolution, LinalgError> {
    let red = reduce(a, b, q, r, s)?;
    let mut sol = solve_balanced(&red.a, &red.g, &red.q, false, cond)?;
    let m = red.r.nrows();
    let lhs = &red.r + red.b.transpose() * &sol.x * &red.b;
    let rhs = red.b.transpose() * &sol.x * a + red.s.transpose();
    sol.gain = lhs.partial_piv_lu().solve(&rhs);
    let _ = m;
    Ok(sol)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rows: &[&[f64]]) -> Mat<f64> {
        Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
    }

    #[test]
    fn scalar_care() {
        // 2 a x − (b²/r) x² + q = 0 → x = r (a + sqrt(a² + b² q / r)) / b².
        let (a, b, q, r) = (0.7, 2.0, 3.0, 0.5);
        let sol = care(&m(&[&[a]]), &m(&[&[b]]), &m(&[&[q]]), &m(&[&[r]]), None).unwrap();
        let want = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
        assert!((sol.x[(0, 0)] - want).abs() < 1e-14 * want);
        assert!((sol.gain[(0, 0)] - b * want / r).abs() < 1e-13);
        assert!(sol.diagnostics.closed_loop_stability < 0.0);
    }

    #[test]
    fn scalar_dare() {
        // x = a² x r/(r + b² x) + q → b² x² + (r(1 − a²) − q b²) x − q r = 0.
        let (a, b, q, r) = (1.3, 0.8, 2.0, 1.5);
        let sol = dare(&m(&[&[a]]), &m(&[&[b]]), &m(&[&[q]]), &m(&[&[r]]), None).unwrap();
        let p = r * (1.0 - a * a) - q * b * b;
        let want = (-p + (p * p + 4.0 * b * b * q * r).sqrt()) / (2.0 * b * b);
        assert!(
            (sol.x[(0, 0)] - want).abs() < 1e-13 * want,
            "{} vs {want}",
            sol.x[(0, 0)]
        );
        assert!(sol.diagnostics.closed_loop_stability < 1.0);
    }

    #[test]
    fn double_integrator_lq() {
        // A = [0 1; 0 0], B = [0; 1], Q = I, R = 1: X = [√3 1; 1 √3].
        let a = m(&[&[0.0, 1.0], &[0.0, 0.0]]);
        let b = m(&[&[0.0], &[1.0]]);
        let sol = care(&a, &b, &Mat::identity(2, 2), &m(&[&[1.0]]), None).unwrap();
        let s3 = 3f64.sqrt();
        let want = m(&[&[s3, 1.0], &[1.0, s3]]);
        assert!((&sol.x - &want).norm_max() < 1e-13);
        assert!(sol.diagnostics.rel_residual < 1e-15);
    }

    #[test]
    fn cross_term_matches_completed_square() {
        // With S, the CARE equals the S = 0 CARE of (A − B R⁻¹ Sᵀ, Q − S R⁻¹ Sᵀ).
        let a = m(&[&[0.2, 1.0], &[-2.0, -0.3]]);
        let b = m(&[&[0.0], &[1.0]]);
        let q = m(&[&[2.0, 0.1], &[0.1, 1.0]]);
        let r = m(&[&[0.5]]);
        let s = m(&[&[0.3], &[0.2]]);
        let with = care(&a, &b, &q, &r, Some(&s)).unwrap();
        let rinv = 2.0;
        let at = &a - &b * s.transpose() * rinv;
        let qt = &q - &s * s.transpose() * rinv;
        let without = care(&at, &b, &qt, &r, None).unwrap();
        assert!((&with.x - &without.x).norm_max() < 1e-12);
        // gain includes Sᵀ: K = R⁻¹ (Bᵀ X + Sᵀ)
        let k = (b.transpose() * &with.x + s.transpose()) * rinv;
        assert!((&with.gain - &k).norm_max() < 1e-12);
    }

    #[test]
    fn uncontrollable_unstable_mode_is_reported() {
        // A = diag(1, −1), B = [0; 1]: the unstable mode 1 is uncontrollable.
        let a = m(&[&[1.0, 0.0], &[0.0, -1.0]]);
        let b = m(&[&[0.0], &[1.0]]);
        let e = care(&a, &b, &Mat::identity(2, 2), &m(&[&[1.0]]), None).unwrap_err();
        assert!(matches!(e, LinalgError::NoStabilizingSolution { .. }), "{e}");
        let ad = m(&[&[1.5, 0.0], &[0.0, 0.5]]);
        let e = dare(&ad, &b, &Mat::identity(2, 2), &m(&[&[1.0]]), None).unwrap_err();
        assert!(matches!(e, LinalgError::NoStabilizingSolution { .. }), "{e}");
    }

    #[test]
    fn imaginary_axis_eigenvalue_is_reported() {
        // Undamped oscillator, uncontrollable and unweighted: Hamiltonian eigenvalues ±j.
        let a = m(&[&[0.0, 1.0], &[-1.0, 0.0]]);
        let b = Mat::<f64>::zeros(2, 1);
        let e = care(&a, &b, &Mat::zeros(2, 2), &m(&[&[1.0]]), None).unwrap_err();
        assert!(matches!(e, LinalgError::NoStabilizingSolution { .. }), "{e}");
    }

    fn random(rng: &mut rand_chacha::ChaCha8Rng, r: usize, c: usize) -> Mat<f64> {
        use rand::RngExt;
        Mat::from_fn(r, c, |_, _| rng.random::<f64>() - 0.5)
    }

    #[test]
    fn random_care_and_dare_invariants() {
        // Seeded random, well-posed problems up to n = 200: A with entries of size
        // ~1/√n (spectrum in a disc of radius ~0.6 for CARE, ~1.4 for DARE, so part of the
        // open loop is unstable), B with m = max(1, n/10) columns, Q = I, R = I.
        // Checks: relative residual ≤ 1e-12 (scaling in the module docs), X exactly
        // symmetric and positive definite, closed loop stable, A − BK = closed_loop.
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(99);
        for &n in &[1usize, 2, 5, 20, 48, 100, 200] {
            let mm = (n / 10).max(1);
            let base = random(&mut rng, n, n) * (2.0 / (n as f64).sqrt());
            let b = random(&mut rng, n, mm);
            let q = Mat::<f64>::identity(n, n);
            let r = Mat::<f64>::identity(mm, mm);
            for (kind, a) in [("CARE", base.clone()), ("DARE", &base * 2.5)] {
                let sol = if kind == "CARE" {
                    care(&a, &b, &q, &r, None)
                } else {
                    dare(&a, &b, &q, &r, None)
                }
                .unwrap_or_else(|e| panic!("{kind} n = {n}: {e}"));
                let d = &sol.diagnostics;
                assert!(d.rel_residual <= 1e-12, "{kind} n = {n}: {d:?}");
                if kind == "CARE" {
                    assert!(d.closed_loop_stability < 0.0);
                } else {
                    assert!(d.closed_loop_stability < 1.0);
                }
                assert!((&sol.x - sol.x.transpose()).norm_max() == 0.0);
                let ev = sol.x.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
                assert!(ev.iter().all(|v| *v > 0.0), "{kind} n = {n}: X not positive definite");
                // A − BK equals the closed loop (matrix inversion lemma for DARE): the two
                // are computed through different inverses; agreement to 1e-10·(1 + ‖X‖).
                let acl = &a - &b * &sol.gain;
                let dev = (&acl - &sol.closed_loop).norm_max();
                assert!(dev <= 1e-10 * (1.0 + sol.x.norm_max()), "{kind} n = {n}: {dev:e}");
            }
        }
    }

    #[test]
    fn bad_input_names_argument_and_shapes() {
        let a = Mat::<f64>::identity(3, 3);
        let b = Mat::<f64>::zeros(2, 1);
        match care(&a, &b, &Mat::identity(3, 3), &m(&[&[1.0]]), None) {
            Err(LinalgError::Shape {
                arg: "B",
                expected,
                got,
            }) => {
                assert!(expected.contains("3×1") && got == "2×1", "{expected} / {got}");
            }
            other => panic!("{other:?}"),
        }
        let b = Mat::<f64>::zeros(3, 1);
        assert!(matches!(
            care(&a, &b, &Mat::identity(3, 3), &m(&[&[0.0]]), None),
            Err(LinalgError::SingularArg { arg: "R", .. })
        ));
        let mut q = Mat::<f64>::identity(3, 3);
        q[(0, 1)] = f64::NAN;
        assert!(matches!(
            care(&a, &b, &q, &m(&[&[1.0]]), None),
            Err(LinalgError::NotFinite { arg: "Q" })
        ));
        assert!(matches!(
            dare(&a, &b, &Mat::identity(3, 3), &Mat::identity(2, 2), None),
            Err(LinalgError::Shape { arg: "R", .. })
        ));
    }
}
