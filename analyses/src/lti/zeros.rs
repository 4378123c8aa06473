//! Poles and invariant (transmission) zeros of $(A, B, C, D)$.
//!
//! # Purpose
//! The invariant zeros are the finite $\lambda$ where the system matrix
//! $$S(\lambda) = \begin{bmatrix}A - \lambda I & B\\ C & D\end{bmatrix}$$
//! loses rank below its normal rank; for a minimal realisation they are the transmission
//! zeros of $G(s) = C(sI - A)^{-1}B + D$. Square and non-square systems are handled.
//!
//! # Method
//! Emami-Naeini & Van Dooren (Automatica 18, 1982), as organised in SLICOT `AB08ND`:
//! 1. reduce the compound matrix $\begin{bmatrix}B & A\\ D & C\end{bmatrix}$ by orthogonal
//!    row and column compressions to one with the same invariant zeros and $D$ of full
//!    row rank (the normal rank $r$); every compression step removes states that belong to
//!    infinite zeros or left Kronecker blocks;
//! 2. apply the same reduction to the dual (transposed) system, making $D$ square
//!    invertible ($r\times r$);
//! 3. compress the columns of $[D\ C]$ with an orthogonal $W$ (QR of $[D\ C]^\mathsf{T}$):
//!    $S(\lambda)W = \begin{bmatrix}X & A_f - \lambda B_f\\ Y & 0\end{bmatrix}$ with $Y$
//!    invertible, so the zeros are the generalised eigenvalues of the regular pencil
//!    $(A_f, B_f)$ (QZ, faer).
//!
//! Rank decisions use singular values: a value counts if it exceeds
//! $\text{tol}\cdot\max(\|S\|_F, \sigma_1)$ with $\text{tol} = \sqrt{(n+p)(n+m)}\,u$
//! (the `AB08ND` default). Infinite eigenvalues never enter the final pencil, so finite
//! and infinite zeros are separated structurally, not by thresholding $|\beta|$.

use crate::linalg::c64;
use crate::linalg::error::{LinalgError, check_finite, check_shape, check_square};
use faer::Mat;

/// Result of a zero computation.
#[derive(Debug, Clone, PartialEq)]
pub struct Zeros {
    /// Finite invariant zeros.
    pub finite: Vec<c64>,
    /// Normal rank of $G(s)$.
    pub normal_rank: usize,
    /// Number of infinite zeros of each order: `infinite_orders[k]` zeros of order `k+1`.
    pub infinite_orders: Vec<usize>,
}

/// Eigenvalues of a square matrix (the poles of a state-space system).
pub fn poles(a: &Mat<f64>) -> Result<Vec<c64>, LinalgError> {
    check_square("A", a)?;
    check_finite("A", a)?;
    if a.nrows() == 0 {
        return Ok(vec![]);
    }
    a.eigenvalues().map_err(|_| LinalgError::NoConvergence {
        method: "eigenvalues",
        iterations: 0,
        detail: "QR iteration did not converge".into(),
    })
}

/// A full SVD: (U, singular values, V).
type FullSvd = (Mat<f64>, Vec<f64>, Mat<f64>);

/// The system matrices (B, A, D, C) in the order the reduction works on them.
type Bdac = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>);

/// Tolerances of the reduction: rank tolerance and the norm scale of the pencil.
#[derive(Debug, Clone, Copy)]
struct RankTol {
    tol: f64,
    svlmax: f64,
}

/// Dense SVD returning (U, s, V) of an r×c matrix (full U and V).
fn svd_full(m: &Mat<f64>) -> Result<FullSvd, LinalgError> {
    let (r, c) = (m.nrows(), m.ncols());
    if r == 0 || c == 0 {
        return Ok((Mat::identity(r, r), vec![], Mat::identity(c, c)));
    }
    let svd = m.svd().map_err(|_| LinalgError::NoConvergence {
        method: "SVD (zeros)",
        iterations: 0,
        detail: "did not converge".into(),
    })?;
    let s: Vec<f64> = (0..r.min(c)).map(|i| svd.S()[i]).collect();
    Ok((svd.U().to_owned(), s, svd.V().to_owned()))
}

/// One reduction pass (`AB08NX`): returns reduced (B, A, D, C) with D of full row rank,
/// and accumulates infinite-zero orders.
fn reduce(bdac: Bdac, rt: RankTol, infz: &mut Vec<usize>, first_ro: usize) -> Result<Bdac, LinalgError> {
    let (mut b, mut a, mut d, mut c) = bdac;
    let RankTol { tol, svlmax } = rt;
    let m = b.ncols();
    let mut ro = first_ro;
    let mut iz = 0usize;
    loop {
        let nu = a.nrows();
        let mu = d.nrows();
        if mu == 0 {
            break;
        }
        // 1. Row compression of D: Uᵀ D = [RD; 0].
        let (u, s, _) = svd_full(&d)?;
        let smax = s.first().copied().unwrap_or(0.0);
        let sigma = s.iter().filter(|&&x| x > tol * svlmax.max(smax)).count();
        let ut = u.transpose().to_owned();
        d = &ut * &d;
        c = &ut * &c;
        let tau = mu - sigma;
        if iz > 0 {
            if infz.len() < iz {
                infz.resize(iz, 0);
            }
            infz[iz - 1] += ro.saturating_sub(tau);
        }
        if tau == 0 {
            break;
        }
        iz += 1;
        if nu == 0 {
            // No states left: drop the τ zero rows.
            d = Mat::from_fn(sigma, m, |i, j| d[(i, j)]);
            c = Mat::zeros(sigma, 0);
            break;
        }
        // 2. Column compression of C2 (τ × nu): C2 V = [0, LC], LC of full column rank ρ.
        let c2 = Mat::from_fn(tau, nu, |i, j| c[(sigma + i, j)]);
        let (_, s2, v) = svd_full(&c2)?;
        let s2max = s2.first().copied().unwrap_or(0.0);
        let rho = s2.iter().filter(|&&x| x > tol * svlmax.max(s2max)).count();
        if rho == 0 {
            // C2 = 0: these outputs carry no information; remove them.
            d = Mat::from_fn(sigma, m, |i, j| d[(i, j)]);
            c = Mat::from_fn(sigma, nu, |i, j| c[(i, j)]);
            break;
        }
        // V' = [null-space columns, range columns] so that C2 V' = [0, LC].
        let vp = Mat::from_fn(nu, nu, |i, j| {
            if j < nu - rho {
                v[(i, rho + j)]
            } else {
                v[(i, j - (nu - rho))]
            }
        });
        a = vp.transpose() * &a * &vp;
        b = vp.transpose() * &b;
        c = &c * &vp;
        let keep = nu - rho;
        // New system: B ← B1, A ← A11, D ← [B2; RD], C ← [A21; C11].
        let b_new = Mat::from_fn(keep, m, |i, j| b[(i, j)]);
        let a_new = Mat::from_fn(keep, keep, |i, j| a[(i, j)]);
        let d_new = Mat::from_fn(
            rho + sigma,
            m,
            |i, j| if i < rho { b[(keep + i, j)] } else { d[(i - rho, j)] },
        );
        let c_new = Mat::from_fn(rho + sigma, keep, |i, j| {
            if i < rho { a[(keep + i, j)] } else { c[(i - rho, j)] }
        });
        b = b_new;
        a = a_new;
        d = d_new;
        c = c_new;
        ro = rho;
    }
    Ok((b, a, d, c))
}

/// Invariant zeros of $(A, B, C, D)$.
pub fn invariant_zeros(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, d: &Mat<f64>) -> Result<Zeros, LinalgError> {
    check_square("A", a)?;
    let n = a.nrows();
    check_shape("B", b, n, b.ncols(), "rows of B = order of A")?;
    check_shape("C", c, c.nrows(), n, "columns of C = order of A")?;
    let (m, p) = (b.ncols(), c.nrows());
    check_shape("D", d, p, m, "rows of C × columns of B")?;
    for (name, x) in [("A", a), ("B", b), ("C", c), ("D", d)] {
        check_finite(name, x)?;
    }
    let tol = (((n + p) * (n + m)) as f64).sqrt() * f64::EPSILON;
    let svlmax = {
        let mut s = a.norm_l2().powi(2) + b.norm_l2().powi(2) + c.norm_l2().powi(2) + d.norm_l2().powi(2);
        s = s.sqrt();
        s
    };
    let mut infz = Vec::new();
    // Step 1: D of full row rank.
    let rt = RankTol { tol, svlmax };
    let (b1, a1, d1, c1) = reduce((b.clone(), a.clone(), d.clone(), c.clone()), rt, &mut infz, p)?;
    let normal_rank = d1.nrows();
    // Step 2: dual system (Aᵀ, Cᵀ, Bᵀ, Dᵀ); D becomes square invertible.
    let (b2, a2, d2, c2) = if d1.ncols() != normal_rank {
        let dual = (
            c1.transpose().to_owned(),
            a1.transpose().to_owned(),
            d1.transpose().to_owned(),
            b1.transpose().to_owned(),
        );
        let (bt, at, dt, ct) = reduce(dual, rt, &mut infz, d1.ncols() - normal_rank)?;
        // back to the primal orientation
        (
            ct.transpose().to_owned(),
            at.transpose().to_owned(),
            dt.transpose().to_owned(),
            bt.transpose().to_owned(),
        )
    } else {
        (b1, a1, d1, c1)
    };
    let nu = a2.nrows();
    let r = d2.nrows();
    while infz.last() == Some(&0) {
        infz.pop();
    }
    if nu == 0 {
        return Ok(Zeros {
            finite: vec![],
            normal_rank,
            infinite_orders: infz,
        });
    }
    // Step 3: [D C] W = [Y 0] via QR of [D C]ᵀ ((r+nu) × r).
    let mut w11_cos_min = None;
    let (af, bf) = if r > 0 {
        // The zeros are invariant under a state scaling x = αx̃ ([A − λI, αB; C/α, D]);
        // α = ‖C‖/‖D‖ balances the two blocks compressed here, which keeps the trailing
        // block of W (the pencil's B) well conditioned.
        let (dn, cn) = (d2.norm_l2(), c2.norm_l2());
        let alpha = if dn > 0.0 && cn > 0.0 { cn / dn } else { 1.0 };
        let c2 = &c2 * (1.0 / alpha);
        let b2 = &b2 * alpha;
        let dc_t = Mat::from_fn(r + nu, r, |i, j| if i < r { d2[(j, i)] } else { c2[(j, i - r)] });
        let qr = dc_t.qr();
        let w = qr.compute_Q();
        // [B A] W and [0 I] W, trailing nu columns.
        let ba = Mat::from_fn(nu, r + nu, |i, j| if j < r { b2[(i, j)] } else { a2[(i, j - r)] });
        let baw = &ba * &w;
        let af = Mat::from_fn(nu, nu, |i, j| baw[(i, r + j)]);
        let bf = Mat::from_fn(nu, nu, |i, j| w[(r + i, r + j)]);
        let w11 = Mat::from_fn(r, r, |i, j| w[(i, j)]);
        w11_cos_min = w11
            .singular_values()
            .ok()
            .map(|sv| sv.iter().copied().fold(1.0f64, f64::min));
        (af, bf)
    } else {
        (a2, Mat::<f64>::identity(nu, nu))
    };
    let finite = if r == 0 {
        poles(&af)?
    } else if let Some(cos_min) = w11_cos_min
        && cos_min > PENCIL_COND_LIMIT.recip()
    {
        // bf = W₂₂ is the trailing block of the orthogonal W: by the CS decomposition its
        // singular values are 1 and those of the r × r leading block W₁₁, so κ(bf) =
        // 1/σ_min(W₁₁). With κ ≤ 1e4 the standard eigenvalues of bf⁻¹af are as accurate
        // as QZ (backward error κ·u) and about 10 times cheaper for large pencils.
        use faer::linalg::solvers::Solve;
        poles(&bf.partial_piv_lu().solve(&af))?
    } else {
        pencil_eigenvalues(&af, &bf)?
    };
    Ok(Zeros {
        finite,
        normal_rank,
        infinite_orders: infz,
    })
}

/// Largest condition number of the pencil's B for which the zeros are taken as the
/// eigenvalues of B⁻¹A instead of by QZ.
const PENCIL_COND_LIMIT: f64 = 1e4;

/// Generalised eigenvalues of a regular pencil (A, B) with B invertible: closed forms for
/// orders 1 and 2, faer's QZ above. (faer 0.24.4's QZ sizes its workspace wrongly for
/// some small pencils and panics; orders ≤ 2 never reach it, and a panic at larger
/// orders falls back to eig(B⁻¹A).)
fn pencil_eigenvalues(a: &Mat<f64>, b: &Mat<f64>) -> Result<Vec<c64>, LinalgError> {
    let n = a.nrows();
    match n {
        0 => Ok(vec![]),
        1 => Ok(vec![c64::new(a[(0, 0)] / b[(0, 0)], 0.0)]),
        2 => {
            // det(A − λB) = α λ² − β λ + γ
            let alpha = b[(0, 0)] * b[(1, 1)] - b[(0, 1)] * b[(1, 0)];
            let beta = a[(0, 0)] * b[(1, 1)] + a[(1, 1)] * b[(0, 0)] - a[(0, 1)] * b[(1, 0)] - a[(1, 0)] * b[(0, 1)];
            let gamma = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
            let disc = beta * beta - 4.0 * alpha * gamma;
            if disc >= 0.0 {
                // numerically stable real roots
                let q = 0.5 * (beta + beta.signum() * disc.sqrt());
                let (r1, r2) = if q == 0.0 { (0.0, 0.0) } else { (q / alpha, gamma / q) };
                Ok(vec![c64::new(r1, 0.0), c64::new(r2, 0.0)])
            } else {
                let re = beta / (2.0 * alpha);
                let im = (-disc).sqrt() / (2.0 * alpha.abs());
                Ok(vec![c64::new(re, im), c64::new(re, -im)])
            }
        }
        _ => {
            let qz = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| a.generalized_eigen(b)));
            match qz {
                Ok(Ok(ge)) => {
                    let (sa, sb) = (ge.S_a(), ge.S_b());
                    Ok((0..n).map(|i| sa[i] / sb[i]).collect())
                }
                Ok(Err(_)) => Err(LinalgError::NoConvergence {
                    method: "QZ (zeros)",
                    iterations: 0,
                    detail: "did not converge".into(),
                }),
                Err(_) => {
                    use faer::linalg::solvers::Solve;
                    poles(&b.partial_piv_lu().solve(a))
                }
            }
        }
    }
}

/// Smallest singular value of $S(\lambda)$ relative to its largest: how nearly $\lambda$
/// is a zero (used to verify zeros independently).
pub fn rosenbrock_rank_defect(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, d: &Mat<f64>, lambda: c64) -> f64 {
    let n = a.nrows();
    let (m, p) = (b.ncols(), c.nrows());
    let s = Mat::<c64>::from_fn(n + p, n + m, |i, j| match (i < n, j < n) {
        (true, true) => c64::new(a[(i, j)], 0.0) - if i == j { lambda } else { c64::new(0.0, 0.0) },
        (true, false) => c64::new(b[(i, j - n)], 0.0),
        (false, true) => c64::new(c[(i - n, j)], 0.0),
        (false, false) => c64::new(d[(i - n, j - n)], 0.0),
    });
    let sv = s.singular_values().unwrap_or_default();
    let max = sv.iter().cloned().fold(0.0, f64::max);
    let min = sv.iter().cloned().fold(f64::INFINITY, f64::min);
    if max == 0.0 { 0.0 } else { min / max }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rows: &[&[f64]]) -> Mat<f64> {
        Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
    }

    fn close(z: &[c64], want: &[(f64, f64)], tol: f64) -> bool {
        if z.len() != want.len() {
            return false;
        }
        let mut used = vec![false; z.len()];
        want.iter().all(|&(re, im)| {
            if let Some(k) =
                (0..z.len()).find(|&k| !used[k] && (z[k] - c64::new(re, im)).norm() <= tol * (1.0 + re.hypot(im)))
            {
                used[k] = true;
                true
            } else {
                false
            }
        })
    }

    #[test]
    fn siso_non_minimum_phase() {
        // G(s) = (s − 1)/((s + 2)(s + 3)), controllable canonical form: zero at +1.
        let a = m(&[&[0.0, 1.0], &[-6.0, -5.0]]);
        let b = m(&[&[0.0], &[1.0]]);
        let c = m(&[&[-1.0, 1.0]]);
        let d = m(&[&[0.0]]);
        let z = invariant_zeros(&a, &b, &c, &d).unwrap();
        assert!(close(&z.finite, &[(1.0, 0.0)], 1e-12), "{z:?}");
        assert_eq!(z.normal_rank, 1);
        assert_eq!(
            z.infinite_orders,
            vec![1],
            "relative degree 1: one infinite zero of order 1"
        );
    }

    #[test]
    fn square_mimo_transmission_zero() {
        // G = [1/(s+1), 2/(s+3); 1/(s+1), 1/(s+1)], det G = (1 − s)/((s+1)²(s+3)):
        // a transmission zero at s = 1 (minimal realisation of order 3).
        let a = m(&[&[-1.0, 0.0, 0.0], &[0.0, -3.0, 0.0], &[0.0, 0.0, -1.0]]);
        let b = m(&[&[1.0, 0.0], &[0.0, 1.0], &[0.0, 1.0]]);
        let c = m(&[&[1.0, 2.0, 0.0], &[1.0, 0.0, 1.0]]);
        let d = Mat::<f64>::zeros(2, 2);
        let z = invariant_zeros(&a, &b, &c, &d).unwrap();
        assert!(close(&z.finite, &[(1.0, 0.0)], 1e-12), "{z:?}");
        assert_eq!(z.normal_rank, 2);
    }

    #[test]
    fn non_square_common_zero() {
        // G = [(s+1)/((s+2)(s+3)); (s+1)/(s+4)] (2 outputs, 1 input): the common factor
        // gives the invariant zero −1; a generic tall system has none.
        let a = m(&[&[0.0, 1.0, 0.0], &[-6.0, -5.0, 0.0], &[0.0, 0.0, -4.0]]);
        let b = m(&[&[0.0], &[1.0], &[1.0]]);
        let c = m(&[&[1.0, 1.0, 0.0], &[0.0, 0.0, -3.0]]);
        let d = m(&[&[0.0], &[1.0]]);
        let z = invariant_zeros(&a, &b, &c, &d).unwrap();
        assert!(close(&z.finite, &[(-1.0, 0.0)], 1e-12), "{z:?}");
        assert_eq!(z.normal_rank, 1);
        let c2 = m(&[&[1.0, 1.0, 0.0], &[0.0, 1.0, -3.0]]);
        let z = invariant_zeros(&a, &b, &c2, &d).unwrap();
        assert!(z.finite.is_empty(), "{z:?}");
    }

    #[test]
    fn invertible_feedthrough() {
        // D square invertible: zeros = eig(A − B D⁻¹ C).
        let a = m(&[&[-1.0, 2.0], &[0.0, -3.0]]);
        let b = m(&[&[1.0, 0.0], &[1.0, 1.0]]);
        let c = m(&[&[2.0, 0.0], &[0.0, 1.0]]);
        let d = m(&[&[1.0, 0.0], &[0.0, 2.0]]);
        let z = invariant_zeros(&a, &b, &c, &d).unwrap();
        let dinv = m(&[&[1.0, 0.0], &[0.0, 0.5]]);
        let want = poles(&(&a - &b * &dinv * &c)).unwrap();
        let w: Vec<(f64, f64)> = want.iter().map(|z| (z.re, z.im)).collect();
        assert!(close(&z.finite, &w, 1e-12), "{z:?} vs {want:?}");
    }

    #[test]
    fn uncontrollable_mode_is_an_invariant_zero() {
        // A = diag(−1, −2), B = [1; 0]: the uncontrollable mode −2 is a decoupling zero.
        let a = m(&[&[-1.0, 0.0], &[0.0, -2.0]]);
        let b = m(&[&[1.0], &[0.0]]);
        let c = m(&[&[1.0, 1.0]]);
        let z = invariant_zeros(&a, &b, &c, &Mat::zeros(1, 1)).unwrap();
        assert!(close(&z.finite, &[(-2.0, 0.0)], 1e-12), "{z:?}");
    }

    #[test]
    fn random_square_zeros_make_system_matrix_singular() {
        // Each computed zero z of a seeded random 3×3, 12-state system: σ_min(S(z))/σ_max
        // ≤ 1e-8 (an independent check through the Rosenbrock matrix).
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
        let r = |rng: &mut rand_chacha::ChaCha8Rng, a: usize, b: usize| {
            Mat::<f64>::from_fn(a, b, |_, _| rng.random::<f64>() - 0.5)
        };
        for _ in 0..5 {
            let (a, b, c) = (r(&mut rng, 12, 12), r(&mut rng, 12, 3), r(&mut rng, 3, 12));
            let d = Mat::<f64>::zeros(3, 3);
            let z = invariant_zeros(&a, &b, &c, &d).unwrap();
            // generic square system with D = 0 and CB invertible: n − m finite zeros.
            assert_eq!(z.finite.len(), 12 - 3, "{z:?}");
            for zz in &z.finite {
                let defect = rosenbrock_rank_defect(&a, &b, &c, &d, *zz);
                assert!(defect <= 1e-8, "zero {zz}: {defect:e}");
            }
        }
    }

    #[test]
    fn bad_shapes() {
        let a = Mat::<f64>::identity(3, 3);
        match invariant_zeros(&a, &Mat::zeros(3, 1), &Mat::zeros(1, 2), &Mat::zeros(1, 1)) {
            Err(LinalgError::Shape {
                arg: "C",
                expected,
                got,
            }) => assert!(expected.contains("1×3") && got == "1×2"),
            other => panic!("{other:?}"),
        }
    }
}
