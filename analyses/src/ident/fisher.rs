//! Exact identification errors of large models: the Fisher information at the truth in
//! frequency-ordered blocks and its selected inverse.
//!
//! # Purpose
//! The exact analysis (Table 6-4's method, Step 3 of the report's procedure) inverts the
//! Hessian $\nabla^2J(\alpha^*)$ over every parameter of every mode. For a 500-mode 6×6
//! model that is a 6500 × 6500 matrix (340 MB, and 1.7 GB with the copies of a dense
//! inverse). Only the diagonal of the inverse is wanted, and the coupling of two lightly
//! damped modes falls off with their frequency separation (the normalised coupling of
//! the 500-mode benchmark model is 0.33 for neighbours, 2e-3 at 16 and 1e-4 at 64
//! neighbours). This module keeps every coupling between modes less than `block_modes`
//! apart in frequency order (and some up to twice that), as a block-tridiagonal matrix of
//! super-blocks of `block_modes` modes, and computes the diagonal of its inverse exactly.
//! A model of at most `2·block_modes` modes is one or two super-blocks: nothing is
//! dropped and the result is the dense inverse's.
//!
//! # Method
//! At the truth with $\varepsilon = 0$ the Hessian is the Gram matrix
//! $\langle\partial G/\partial\alpha_p, \partial G/\partial\alpha_q\rangle$
//! ([`ExpectedLikelihood::gram_block`]). With Jacobi scaling $D^{-1/2}HD^{-1/2}$, diagonal
//! super-blocks $A_i$ and sub-diagonal ones $B_i$:
//! $$S_0 = A_0,\quad M_i = B_iS_i^{-1},\quad S_{i+1} = A_{i+1} - M_iB_i^\mathsf{T}$$
//! (Cholesky of each $S_i$), then backwards
//! $$Z_{N-1} = S_{N-1}^{-1},\quad Z_i = S_i^{-1} + M_i^\mathsf{T}Z_{i+1}M_i,$$
//! the diagonal blocks of $H^{-1}$ (the block form of the Takahashi recurrence). Cost
//! $O(N b^3)$ for $N$ super-blocks of $b$ parameters, memory $O(N b^2)$.
//!
//! # Accuracy
//! With super-blocks of $B$ modes every pair closer than $B$ modes is kept. The
//! truncation error is estimated by repeating the computation with $B/2$: the record
//! carries the largest relative change of a 1σ error, which bounds the error at $B/2$
//! and, as the error falls off faster than $1/B$ (benchmark model: 2e-5 at 16, 1.8e-6 at
//! 32, 1.6e-7 at 64), overstates the error at $B$.
//!
//! # Errors
//! A Hessian that is not positive definite (a mode that cannot be identified from the
//! data) is [`IdentError::NotPositiveDefinite`].

use super::IdentError;
use super::exact::{ExactParamError, ExpectedLikelihood};
use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{Mat, Side};

/// Default super-block size (modes).
pub const BLOCK_MODES: usize = 64;

/// Result of [`exact_errors_at_truth`].
#[derive(Debug, Clone, serde::Serialize)]
pub struct FisherErrors {
    /// 1σ errors after $T_{ID}$, in the order of α.
    #[serde(skip)]
    pub errors: Vec<ExactParamError>,
    /// Super-block size in modes.
    pub block_modes: usize,
    /// Number of super-blocks (1 or 2: the dense inverse).
    pub n_blocks: usize,
    /// Whether every mode pair was kept (the result is the dense inverse's).
    pub all_pairs_kept: bool,
    /// Largest relative change of a 1σ error between super-blocks of `block_modes` and
    /// `block_modes / 2` (`None` when every pair is kept at both sizes).
    pub truncation_estimate: Option<f64>,
}

fn chol(s: &Mat<f64>, what: &str) -> Result<faer::linalg::solvers::Llt<f64>, IdentError> {
    s.llt(Side::Lower).map_err(|_| {
        IdentError::NotPositiveDefinite(format!(
            "{what}: the Fisher information is not positive definite (a parameter cannot be identified from the data)"
        ))
    })
}

/// Diagonal of the inverse of a symmetric positive definite block-tridiagonal matrix
/// with diagonal blocks `a[i]` and sub-diagonal blocks `b[i]` (= H[i+1, i]).
pub fn block_tridiagonal_inverse_diagonal(a: Vec<Mat<f64>>, b: &[Mat<f64>]) -> Result<Vec<f64>, IdentError> {
    let n = a.len();
    let mut factors = Vec::with_capacity(n);
    let mut ms: Vec<Mat<f64>> = Vec::with_capacity(n.saturating_sub(1));
    let mut s = a;
    for i in 0..n {
        let f = chol(&s[i], &format!("super-block {i}"))?;
        if i + 1 < n {
            // M_i = B_i S_i⁻¹ = (S_i⁻¹ B_iᵀ)ᵀ.
            let m = f.solve(b[i].transpose()).transpose().to_owned();
            let upd = &m * b[i].transpose();
            s[i + 1] = &s[i + 1] - &upd;
            ms.push(m);
        }
        factors.push(f);
        s[i] = Mat::zeros(0, 0);
    }
    let mut diag_blocks: Vec<Vec<f64>> = vec![Vec::new(); n];
    let mut z = factors[n - 1].inverse();
    diag_blocks[n - 1] = (0..z.nrows()).map(|p| z[(p, p)]).collect();
    for i in (0..n.saturating_sub(1)).rev() {
        let mz = ms[i].transpose() * &z * &ms[i];
        z = factors[i].inverse() + mz;
        diag_blocks[i] = (0..z.nrows()).map(|p| z[(p, p)]).collect();
    }
    Ok(diag_blocks.concat())
}

/// Diagonal of $H^{-1}$ with super-blocks of `block_modes` modes in frequency order;
/// returns it in the order of α and the number of super-blocks.
fn inverse_diagonal(lik: &ExpectedLikelihood, block_modes: usize) -> Result<(Vec<f64>, usize), IdentError> {
    let nm = lik.n_model_modes();
    let mut order: Vec<usize> = (0..nm).collect();
    order.sort_by(|&x, &y| lik.model_omega(x).total_cmp(&lik.model_omega(y)));
    let blocks: Vec<&[usize]> = order.chunks(block_modes.max(1)).collect();
    let params: Vec<Vec<usize>> = blocks
        .iter()
        .map(|bl| bl.iter().flat_map(|&k| lik.mode_params(k)).collect())
        .collect();
    // Jacobi scaling d_p = 1/√H_pp from the diagonal blocks of each mode.
    let np = lik.params().len();
    let mut d = vec![0.0; np];
    for k in 0..nm {
        let g = lik.gram_block(k, k);
        for (i, &p) in lik.mode_params(k).iter().enumerate() {
            let h = g[(i, i)];
            if !(h > 0.0 && h.is_finite()) {
                return Err(IdentError::NotPositiveDefinite(format!(
                    "diagonal element {p} of the Fisher information is {h:e}"
                )));
            }
            d[p] = 1.0 / h.sqrt();
        }
    }
    // Assemble one super-block pair (rows: block r, columns: block c), scaled.
    let assemble = |r: usize, c: usize| -> Mat<f64> {
        let (pr, pc) = (&params[r], &params[c]);
        let mut m = Mat::<f64>::zeros(pr.len(), pc.len());
        let mut i0 = 0;
        for &k in blocks[r] {
            let nk = lik.mode_params(k).len();
            let mut j0 = 0;
            for &l in blocks[c] {
                let nl = lik.mode_params(l).len();
                let g = lik.gram_block(k, l);
                for i in 0..nk {
                    for j in 0..nl {
                        m[(i0 + i, j0 + j)] = g[(i, j)] * d[pr[i0 + i]] * d[pc[j0 + j]];
                    }
                }
                j0 += nl;
            }
            i0 += nk;
        }
        m
    };
    let nb = blocks.len();
    let a: Vec<Mat<f64>> = (0..nb)
        .map(|i| {
            let m = assemble(i, i);
            // Exactly symmetric (the Gram blocks are, up to rounding of the kernel).
            Mat::from_fn(m.nrows(), m.ncols(), |p, q| 0.5 * (m[(p, q)] + m[(q, p)]))
        })
        .collect();
    let b: Vec<Mat<f64>> = (0..nb.saturating_sub(1)).map(|i| assemble(i + 1, i)).collect();
    let zd = block_tridiagonal_inverse_diagonal(a, &b)?;
    let mut out = vec![0.0; np];
    for (z, &p) in zd.iter().zip(params.iter().flatten()) {
        out[p] = z * d[p] * d[p];
    }
    Ok((out, nb))
}

/// Exact stochastic errors due to measurement noise at the truth,
/// $\sigma_p = \sqrt{[\nabla^2J]^{-1}_{pp}/T_{ID}}$, for models of any size (see the module
/// documentation). `lik` must be [`ExpectedLikelihood::at_truth`].
pub fn exact_errors_at_truth(
    lik: &ExpectedLikelihood,
    t_id_s: f64,
    block_modes: usize,
) -> Result<FisherErrors, IdentError> {
    if !lik.at_truth() {
        return Err(IdentError::Mismatch(
            "the Fisher form of the exact errors needs the identification model equal to the truth".into(),
        ));
    }
    let nm = lik.n_model_modes();
    let bm = block_modes.max(2);
    let (z, nb) = inverse_diagonal(lik, bm)?;
    let alpha = lik.initial_alpha();
    let errors: Vec<ExactParamError> = lik
        .params()
        .iter()
        .enumerate()
        .map(|(p, id)| ExactParamError {
            id: *id,
            nominal: alpha[p],
            abs: (z[p] / t_id_s).sqrt(),
        })
        .collect();
    let all_pairs_kept = nm <= 2 * bm;
    let truncation_estimate = if all_pairs_kept {
        None
    } else {
        let (zh, _) = inverse_diagonal(lik, bm / 2)?;
        Some(
            z.iter()
                .zip(&zh)
                .map(|(a, b)| ((a / b).sqrt() - 1.0).abs())
                .fold(0.0, f64::max),
        )
    };
    Ok(FisherErrors {
        errors,
        block_modes: bm,
        n_blocks: nb,
        all_pairs_kept,
        truncation_estimate,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ident::exact::{ExactOptions, spd_inverse};
    use crate::synthetic::{SyntheticSpec, modal_model};

    /// The Gram blocks are the Hessian of `evaluate` at the truth (5-22), entry by entry,
    /// to rounding relative to √(H_pp H_qq).
    #[test]
    fn gram_blocks_equal_the_hessian_at_the_truth() {
        for (modes, p, m) in [(6, 3, 2), (4, 1, 1), (5, 2, 3)] {
            let model = modal_model(&SyntheticSpec::new(modes, m, p).seed(3));
            let lik = ExpectedLikelihood::new(&model, &model, &ExactOptions::position(4e-2, 1e-14)).unwrap();
            assert!(lik.at_truth());
            let h = lik.evaluate(&lik.initial_alpha(), true).hessian.unwrap();
            for k in 0..modes {
                for l in 0..modes {
                    let g = lik.gram_block(k, l);
                    let (pk, pl) = (lik.mode_params(k), lik.mode_params(l));
                    for (i, &pi) in pk.iter().enumerate() {
                        for (j, &pj) in pl.iter().enumerate() {
                            let scale = (h[(pi, pi)] * h[(pj, pj)]).sqrt();
                            assert!(
                                (g[(i, j)] - h[(pi, pj)]).abs() <= 1e-10 * scale,
                                "{modes} modes {p}×{m}: ({pi},{pj}) gram {} hessian {}",
                                g[(i, j)],
                                h[(pi, pj)]
                            );
                        }
                    }
                }
            }
        }
    }

    /// The block recurrence gives the diagonal of the dense inverse of a random
    /// block-tridiagonal SPD matrix (ε-scaled: n·κ·u).
    #[test]
    fn block_tridiagonal_inverse_matches_dense() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let sizes = [5usize, 3, 6, 4];
        let n: usize = sizes.iter().sum();
        let mut full = Mat::<f64>::zeros(n, n);
        let offs: Vec<usize> = sizes
            .iter()
            .scan(0, |s, x| {
                let o = *s;
                *s += x;
                Some(o)
            })
            .collect();
        // Diagonally dominant, symmetric, block tridiagonal.
        for (bi, &o) in offs.iter().enumerate() {
            for i in 0..sizes[bi] {
                for j in 0..=i {
                    let v: f64 = rng.random::<f64>() - 0.5;
                    full[(o + i, o + j)] = v;
                    full[(o + j, o + i)] = v;
                }
                full[(o + i, o + i)] = 4.0 + rng.random::<f64>();
            }
            if bi + 1 < sizes.len() {
                let o2 = offs[bi + 1];
                for i in 0..sizes[bi + 1] {
                    for j in 0..sizes[bi] {
                        let v: f64 = rng.random::<f64>() - 0.5;
                        full[(o2 + i, o + j)] = v;
                        full[(o + j, o2 + i)] = v;
                    }
                }
            }
        }
        let a: Vec<Mat<f64>> = offs
            .iter()
            .zip(&sizes)
            .map(|(&o, &s)| full.submatrix(o, o, s, s).to_owned())
            .collect();
        let b: Vec<Mat<f64>> = (0..sizes.len() - 1)
            .map(|i| full.submatrix(offs[i + 1], offs[i], sizes[i + 1], sizes[i]).to_owned())
            .collect();
        let got = block_tridiagonal_inverse_diagonal(a, &b).unwrap();
        let (inv, cond) = spd_inverse(&full).unwrap();
        for p in 0..n {
            assert!(
                (got[p] - inv[(p, p)]).abs() <= 10.0 * n as f64 * cond * f64::EPSILON * inv[(p, p)].abs(),
                "{p}: {} vs {}",
                got[p],
                inv[(p, p)]
            );
        }
    }

    /// A model of at most two super-blocks gives the dense exact errors; a larger one
    /// (4 super-blocks of 8 modes) stays within its own truncation estimate of them.
    #[test]
    fn errors_match_the_dense_inverse() {
        let model = modal_model(&SyntheticSpec::new(40, 3, 3).seed(5).omega_range(0.5, 500.0));
        let lik = ExpectedLikelihood::new(&model, &model, &ExactOptions::position(4e-2, 1e-14)).unwrap();
        let h = lik.evaluate(&lik.initial_alpha(), true).hessian.unwrap();
        let (inv, _) = spd_inverse(&h).unwrap();
        let dense: Vec<f64> = (0..inv.nrows()).map(|p| (inv[(p, p)] / 300.0).sqrt()).collect();
        let full = exact_errors_at_truth(&lik, 300.0, 20).unwrap();
        assert!(full.all_pairs_kept && full.truncation_estimate.is_none());
        for (e, d) in full.errors.iter().zip(&dense) {
            assert!((e.abs / d - 1.0).abs() < 1e-9, "{} vs {d}", e.abs);
        }
        let banded = exact_errors_at_truth(&lik, 300.0, 8).unwrap();
        assert_eq!(banded.n_blocks, 5);
        let est = banded.truncation_estimate.unwrap();
        let worst = banded
            .errors
            .iter()
            .zip(&dense)
            .map(|(e, d)| (e.abs / d - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(worst <= est, "true error {worst:e} above the estimate {est:e}");
        assert!(worst < 1e-3, "{worst:e}");
    }
}
