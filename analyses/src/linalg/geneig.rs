//! # Symmetric-definite generalised eigenproblem
//!
//! **Purpose.** The natural frequencies and mass-normalised mode shapes of a structure:
//! $$K\phi = \lambda M\phi, \qquad \phi^\mathsf{T} M \phi = I,$$
//! for symmetric $K$ and symmetric positive definite $M$ (the CASES boom stand-in, a
//! NASTRAN `kxx`/`mxx` pair).
//!
//! **Method.** Symmetric equilibration $D = \operatorname{diag}(M)^{-1/2}$ (a rigid base of
//! $10^5$ kg next to 0.05 kg elements would otherwise cost digits in the reduction),
//! Cholesky $DMD = LL^\mathsf{T}$, the standard symmetric problem
//! $\tilde K = L^{-1}(DKD)L^{-\mathsf{T}}$ (symmetrised against rounding) solved by faer's
//! self-adjoint eigensolver, and $\phi = D L^{-\mathsf{T}} v$.
//!
//! **Arguments.** `k`, `m`: $n \times n$; `n_vectors`: how many eigenvectors (lowest
//! first) to return.
//!
//! **Errors.** A non-positive (or NaN) diagonal of $M$, an $M$ that is not positive
//! definite, or an eigensolver that does not converge: a message saying which.

use faer::{Mat, MatRef, Side};

/// Eigenvalues of $K\phi = \lambda M\phi$ (all $n$, ascending) and the first `n_vectors`
/// mass-normalised eigenvectors as columns.
pub fn sym_def_eigen(k: MatRef<'_, f64>, m: MatRef<'_, f64>, n_vectors: usize) -> Result<(Vec<f64>, Mat<f64>), String> {
    let n = k.nrows();
    if k.ncols() != n || m.nrows() != n || m.ncols() != n {
        return Err(format!(
            "need two square matrices of one size ({}×{} and {}×{})",
            k.nrows(),
            k.ncols(),
            m.nrows(),
            m.ncols()
        ));
    }
    let n_vectors = n_vectors.min(n);
    let mut dsc = vec![1.0; n];
    for (i, d) in dsc.iter_mut().enumerate() {
        let v = m[(i, i)];
        if v.is_nan() || v <= 0.0 {
            return Err(format!("mass diagonal {} = {v:e} is not positive", i + 1));
        }
        *d = 1.0 / v.sqrt();
    }
    let ms = Mat::from_fn(n, n, |i, j| dsc[i] * m[(i, j)] * dsc[j]);
    let ks = Mat::from_fn(n, n, |i, j| dsc[i] * k[(i, j)] * dsc[j]);
    let llt = ms
        .llt(Side::Lower)
        .map_err(|_| "mass matrix is not positive definite".to_string())?;
    let l = llt.L().to_owned();
    // A = L^{-1} K, then K~ = L^{-1} A^T (K symmetric).
    let mut a = ks;
    l.solve_lower_triangular_in_place(a.as_mut());
    let mut kt = a.transpose().to_owned();
    l.solve_lower_triangular_in_place(kt.as_mut());
    let kt = Mat::from_fn(n, n, |i, j| 0.5 * (kt[(i, j)] + kt[(j, i)]));
    let evd = kt
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| "symmetric eigensolver did not converge".to_string())?;
    let s = evd.S().column_vector();
    let lambda: Vec<f64> = (0..n).map(|j| s[j]).collect();
    let mut phi = evd.U().subcols(0, n_vectors).to_owned();
    l.transpose().solve_upper_triangular_in_place(phi.as_mut());
    for j in 0..n_vectors {
        for (i, d) in dsc.iter().enumerate() {
            phi[(i, j)] *= d;
        }
    }
    Ok((lambda, phi))
}
