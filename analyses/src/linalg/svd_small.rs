//! Singular values of small complex matrices by one-sided (Hestenes) Jacobi.
//!
//! # Purpose
//! $\sigma_1 \ge \dots \ge \sigma_k$, $k = \min(m, n)$, of an $m \times n$ complex matrix
//! $A$, without allocation, for the frequency-response sweeps (a 3×3 $G(j\omega)$ at
//! 10⁴ frequencies).
//!
//! # Method
//! Columns $a_p, a_q$ of $A$ (or of $A^\mathsf{H}$ when $n > m$) are rotated pairwise until
//! they are mutually orthogonal, $|a_p^\mathsf{H} a_q| \le \epsilon \|a_p\|\|a_q\|$;
//! the singular values are then the column norms. With $\gamma = a_p^\mathsf{H} a_q
//! = |\gamma| e^{i\varphi}$, $\alpha = \|a_p\|^2$, $\beta = \|a_q\|^2$, the rotation
//! $\zeta = (\beta - \alpha)/(2|\gamma|)$, $t = \operatorname{sign}(\zeta)/(|\zeta| +
//! \sqrt{1+\zeta^2})$, $c = 1/\sqrt{1+t^2}$, $s = c\,t$ applied to $(a_p, e^{-i\varphi} a_q)$
//! annihilates $\gamma$. One-sided Jacobi computes every singular value to high
//! *relative* accuracy (Demmel & Veselić 1992), so small $\sigma_k$ of an
//! ill-conditioned $G(j\omega)$ are as trustworthy as large ones.
//!
//! # Tolerances
//! Sweeps stop when every pair satisfies the orthogonality test with
//! $\epsilon = 4u$ ($u$ the unit roundoff), or after 30 sweeps (never reached in
//! practice: convergence is quadratic).
//!
//! # References
//! J. Demmel, K. Veselić, "Jacobi's method is more accurate than QR", SIAM J. Matrix
//! Anal. Appl. 13 (1992); LAPACK `ZGESVJ`.

use faer::c64;

/// Largest `min(m, n)` the Jacobi kernel handles (larger problems go to faer's SVD); up to
/// `MAX_DIM × MAX_DIM` it runs without allocation.
pub const MAX_DIM: usize = 8;

/// Singular values of the column-major `m × n` matrix `a` (length `m·n`), written to
/// `out[..min(m, n)]` in decreasing order. `a` is used as workspace and overwritten.
///
/// Panics only on programmer error (`a.len() != m·n`, `out` too short, or
/// `min(m, n)` above [`MAX_DIM`]); callers validate shapes first.
pub fn singular_values_in_place(a: &mut [c64], m: usize, n: usize, out: &mut [f64]) {
    assert_eq!(a.len(), m * n, "singular_values_in_place: a has wrong length");
    let k = m.min(n);
    assert!(out.len() >= k, "singular_values_in_place: out too short");
    if k == 0 {
        return;
    }
    // Work on columns of length `rows` with `cols <= rows`: if n > m, use A^H.
    let (rows, cols) = if n <= m { (m, n) } else { (n, m) };
    assert!(cols <= MAX_DIM, "singular_values_in_place: dimension above MAX_DIM");
    if n <= m {
        finish(a, rows, cols, out, k);
        return;
    }
    // n > m: work on the conjugate transpose (n × m), on the stack when small.
    let mut small = [c64::new(0.0, 0.0); MAX_DIM * MAX_DIM];
    let mut heap = Vec::new();
    let work: &mut [c64] = if rows * cols <= small.len() {
        &mut small[..rows * cols]
    } else {
        heap.resize(rows * cols, c64::new(0.0, 0.0));
        &mut heap
    };
    for i in 0..m {
        for j in 0..n {
            work[i * n + j] = a[j * m + i].conj();
        }
    }
    finish(work, rows, cols, out, k);
}

fn finish(work: &mut [c64], rows: usize, cols: usize, out: &mut [f64], k: usize) {
    let _ = jacobi_columns(work, rows, cols);
    for (j, o) in out.iter_mut().take(cols).enumerate() {
        *o = col_norm2(&work[j * rows..(j + 1) * rows]).sqrt();
    }
    out[..k].sort_by(|x, y| y.total_cmp(x));
}

/// Convenience wrapper that copies `a` (column-major, `m × n`) and returns the singular
/// values in decreasing order.
pub fn singular_values(a: &[c64], m: usize, n: usize) -> Vec<f64> {
    let mut work = a.to_vec();
    let mut out = vec![0.0; m.min(n)];
    if m.min(n) <= MAX_DIM {
        singular_values_in_place(&mut work, m, n, &mut out);
    } else {
        let mat = faer::Mat::<c64>::from_fn(m, n, |i, j| a[j * m + i]);
        out = mat.singular_values().unwrap_or_else(|_| vec![f64::NAN; m.min(n)]);
        out.sort_by(|x, y| y.total_cmp(x));
    }
    out
}

fn col_norm2(col: &[c64]) -> f64 {
    col.iter().map(|z| z.re * z.re + z.im * z.im).sum()
}

/// Rotates columns until mutually orthogonal; returns the number of sweeps used (4–5 for
/// the 3×3 frequency responses of `acoss2-advanced`, counting the final check sweep).
fn jacobi_columns(a: &mut [c64], rows: usize, cols: usize) -> usize {
    let eps = 4.0 * f64::EPSILON;
    let mut norms = [0.0f64; MAX_DIM];
    for sweep in 0..30 {
        // Squared column norms, recomputed each sweep and updated exactly within it
        // (α' = α − t|γ|, β' = β + t|γ| for the rotation that annihilates γ).
        for (j, n) in norms.iter_mut().take(cols).enumerate() {
            *n = col_norm2(&a[j * rows..(j + 1) * rows]);
        }
        let mut rotated = false;
        for p in 0..cols {
            for q in (p + 1)..cols {
                let (head, tail) = a.split_at_mut(q * rows);
                let ap = &mut head[p * rows..(p + 1) * rows];
                let aq = &mut tail[..rows];
                let (alpha, beta) = (norms[p], norms[q]);
                let mut gamma = c64::new(0.0, 0.0);
                for (x, y) in ap.iter().zip(aq.iter()) {
                    gamma += x.conj() * y;
                }
                // |γ|² against ε²αβ: no hypot, no square root on the convergence path.
                let g2 = gamma.re * gamma.re + gamma.im * gamma.im;
                if g2 == 0.0 || g2 <= eps * eps * alpha * beta {
                    continue;
                }
                rotated = true;
                let g = g2.sqrt();
                let inv_g = 1.0 / g;
                let phase = c64::new(gamma.re * inv_g, -gamma.im * inv_g); // e^{-iφ}
                let zeta = (beta - alpha) * 0.5 * inv_g;
                let t = if zeta == 0.0 {
                    1.0
                } else {
                    zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt())
                };
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for (x, y) in ap.iter_mut().zip(aq.iter_mut()) {
                    let xp = *x;
                    let yq = *y * phase; // e^{-iφ} a_q
                    *x = xp * c - yq * s;
                    *y = xp * s + yq * c;
                }
                norms[p] = alpha - t * g;
                norms[q] = beta + t * g;
            }
        }
        if !rotated {
            return sweep + 1;
        }
    }
    30
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_matrix(rng: &mut ChaCha8Rng, m: usize, n: usize) -> Vec<c64> {
        (0..m * n)
            .map(|_| c64::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5))
            .collect()
    }

    #[test]
    fn agrees_with_faer_on_random_matrices() {
        // faer's SVD is backward stable: its singular values carry absolute error
        // ~ u·σ₁; agreement to 1e-13·σ₁ therefore tests both against each other.
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for &(m, n) in &[(3, 3), (1, 3), (3, 1), (2, 5), (6, 4), (8, 8), (32, 7)] {
            for _ in 0..20 {
                let a = random_matrix(&mut rng, m, n);
                let ours = singular_values(&a, m, n);
                let mat = faer::Mat::<c64>::from_fn(m, n, |i, j| a[j * m + i]);
                let mut theirs = mat.singular_values().unwrap();
                theirs.sort_by(|x, y| y.total_cmp(x));
                for (x, y) in ours.iter().zip(&theirs) {
                    assert!((x - y).abs() <= 1e-13 * theirs[0], "{m}x{n}: {ours:?} vs {theirs:?}");
                }
            }
        }
    }

    #[test]
    fn known_singular_values_of_graded_matrix() {
        // A = U diag(d) Vᴴ with U the 3×3 DFT matrix and V a real rotation: σ = d.
        // Backward stability bounds the error of each σ by ~u·σ₁ ≈ 2e-16: we check
        // 1e-14 absolute for all three and 1e-9 relative for σ₁, σ₂ (σ₂ = 1e-6 turns the
        // absolute bound into ~2e-10 relative; 5× margin).
        let d = [1.0, 1e-6, 1e-12];
        let u = |i: usize, j: usize| -> c64 {
            let w = -2.0 * std::f64::consts::PI * (i * j) as f64 / 3.0;
            c64::new(w.cos(), w.sin()) / 3f64.sqrt()
        };
        let (c1, s1) = (0.6f64, 0.8f64);
        let v = [[c1, -s1, 0.0], [s1, c1, 0.0], [0.0, 0.0, 1.0]];
        let mut a = vec![c64::new(0.0, 0.0); 9];
        for i in 0..3 {
            for j in 0..3 {
                let mut acc = c64::new(0.0, 0.0);
                for k in 0..3 {
                    acc += u(i, k) * d[k] * v[j][k];
                }
                a[j * 3 + i] = acc;
            }
        }
        let s = singular_values(&a, 3, 3);
        for (x, y) in s.iter().zip(&d) {
            assert!((x - y).abs() <= 1e-14, "{s:?}");
        }
        for (x, y) in s.iter().zip(&d).take(2) {
            assert!(((x - y) / y).abs() <= 1e-9, "{s:?}");
        }
    }

    #[test]
    fn zero_matrix() {
        let a = vec![c64::new(0.0, 0.0); 6];
        assert_eq!(singular_values(&a, 2, 3), vec![0.0, 0.0]);
    }
}
