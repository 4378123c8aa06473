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

/// Largest matrix dimension the stack-based kernel handles without allocation.
pub const MAX_DIM: usize = 8;

/// Singular values of the column-major `m × n` matrix `a` (length `m·n`), written to
/// `out[..min(m, n)]` in decreasing order. `a` is used as workspace and overwritten.
///
/// Panics only on programmer error (`a.len() != m·n`, `out` too short, or a dimension
/// above [`MAX_DIM`] on the wide side); callers validate shapes first.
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
    let mut buf = [c64::new(0.0, 0.0); MAX_DIM * 64];
    let work: &mut [c64] = if n <= m {
        a
    } else {
        // Conjugate transpose into the stack buffer (rows = n up to 64 supported here).
        assert!(rows * cols <= buf.len(), "singular_values_in_place: matrix too large");
        for i in 0..m {
            for j in 0..n {
                buf[i * n + j] = a[j * m + i].conj();
            }
        }
        &mut buf[..rows * cols]
    };
    jacobi_columns(work, rows, cols);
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
    if m.min(n) <= MAX_DIM && m.max(n) <= 64 {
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

fn jacobi_columns(a: &mut [c64], rows: usize, cols: usize) {
    let eps = 4.0 * f64::EPSILON;
    for _sweep in 0..30 {
        let mut rotated = false;
        for p in 0..cols {
            for q in (p + 1)..cols {
                let (head, tail) = a.split_at_mut(q * rows);
                let ap = &mut head[p * rows..(p + 1) * rows];
                let aq = &mut tail[..rows];
                let mut alpha = 0.0;
                let mut beta = 0.0;
                let mut gamma = c64::new(0.0, 0.0);
                for i in 0..rows {
                    alpha += ap[i].re * ap[i].re + ap[i].im * ap[i].im;
                    beta += aq[i].re * aq[i].re + aq[i].im * aq[i].im;
                    gamma += ap[i].conj() * aq[i];
                }
                let g = gamma.norm();
                if g == 0.0 || g <= eps * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                let phase = gamma / g; // e^{iφ}
                let zeta = (beta - alpha) / (2.0 * g);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let t = if zeta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for i in 0..rows {
                    let x = ap[i];
                    let y = aq[i] * phase.conj(); // e^{-iφ} a_q
                    ap[i] = x * c - y * s;
                    aq[i] = x * s + y * c;
                }
            }
        }
        if !rotated {
            break;
        }
    }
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
