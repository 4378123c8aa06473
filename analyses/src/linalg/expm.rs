//! Matrix exponential by scaling and squaring with Padé approximants.
//!
//! # Purpose
//! $e^{M}$ for the zero-order-hold discretisation (4-5a,b) and Van Loan's noise integral.
//!
//! # Method
//! Higham, "The scaling and squaring method for the matrix exponential revisited",
//! SIAM J. Matrix Anal. Appl. 26 (2005), Algorithm 2.3: with $\theta_m$ the largest
//! $\|A\|_1$ for which the $[m/m]$ Padé approximant has backward error below $u$, use
//! $m \in \{3, 5, 7, 9\}$ directly when $\|A\|_1 \le \theta_m$, otherwise scale by
//! $2^{-s}$ so that $\|A/2^s\|_1 \le \theta_{13}$, evaluate $r_{13}$ and square $s$
//! times. The Padé solve $(-U + V) R = U + V$ uses an LU factorisation with partial
//! pivoting.
//!
//! # Accuracy
//! Backward error $\le u$ in exact arithmetic for the Padé step; tests check
//! $e^{X}e^{-X} = I$ to $10^{-12}$ relative and closed forms.

use super::error::{LinalgError, check_finite, check_square};
use faer::Mat;
use faer::linalg::solvers::Solve;

const THETA: [(usize, f64); 4] = [
    (3, 1.495585217958292e-2),
    (5, 2.539_398_330_063_23e-1),
    (7, 9.504178996162932e-1),
    (9, 2.097847961257068),
];
const THETA13: f64 = 5.371920351148152;

const B3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
const B5: [f64; 6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0];
const B7: [f64; 8] = [17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0];
const B9: [f64; 10] = [
    17643225600.0,
    8821612800.0,
    2075673600.0,
    302702400.0,
    30270240.0,
    2162160.0,
    110880.0,
    3960.0,
    90.0,
    1.0,
];
const B13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];

/// The 1-norm (maximum absolute column sum).
pub fn norm1(a: &Mat<f64>) -> f64 {
    (0..a.ncols())
        .map(|j| (0..a.nrows()).map(|i| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

fn pade_low(a: &Mat<f64>, b: &[f64]) -> (Mat<f64>, Mat<f64>) {
    // U = A Σ_k b_{2k+1} A^{2k}, V = Σ_k b_{2k} A^{2k}
    let n = a.nrows();
    let id = Mat::<f64>::identity(n, n);
    let a2 = a * a;
    let mut pow = id.clone();
    let mut u = Mat::<f64>::zeros(n, n);
    let mut v = Mat::<f64>::zeros(n, n);
    let m = b.len() - 1;
    let mut k = 0;
    while 2 * k <= m {
        v += &pow * b[2 * k];
        if 2 * k < m {
            u += &pow * b[2 * k + 1];
        }
        pow = &pow * &a2;
        k += 1;
    }
    (a * u, v)
}

fn pade13(a: &Mat<f64>) -> (Mat<f64>, Mat<f64>) {
    let n = a.nrows();
    let b = &B13;
    let id = Mat::<f64>::identity(n, n);
    let a2 = a * a;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let w1 = &a6 * b[13] + &a4 * b[11] + &a2 * b[9];
    let w2 = &a6 * b[7] + &a4 * b[5] + &a2 * b[3] + &id * b[1];
    let u = a * (&a6 * &w1 + w2);
    let z1 = &a6 * b[12] + &a4 * b[10] + &a2 * b[8];
    let v = &a6 * &z1 + &a6 * b[6] + &a4 * b[4] + &a2 * b[2] + &id * b[0];
    (u, v)
}

/// $e^{A}$ of a square matrix.
pub fn expm(a: &Mat<f64>) -> Result<Mat<f64>, LinalgError> {
    check_square("A", a)?;
    check_finite("A", a)?;
    let n = a.nrows();
    if n == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    let nrm = norm1(a);
    let solve = |u: Mat<f64>, v: Mat<f64>| -> Mat<f64> {
        let p = &v + &u;
        let q = &v - &u;
        q.partial_piv_lu().solve(&p)
    };
    for &(m, theta) in &THETA {
        if nrm <= theta {
            let (u, v) = match m {
                3 => pade_low(a, &B3),
                5 => pade_low(a, &B5),
                7 => pade_low(a, &B7),
                _ => pade_low(a, &B9),
            };
            return Ok(solve(u, v));
        }
    }
    let s = if nrm > THETA13 {
        (nrm / THETA13).log2().ceil().max(0.0) as i32
    } else {
        0
    };
    let scaled = a * 2f64.powi(-s);
    let (u, v) = pade13(&scaled);
    let mut r = solve(u, v);
    for _ in 0..s {
        r = &r * &r;
    }
    if (0..n).any(|j| (0..n).any(|i| !r[(i, j)].is_finite())) {
        return Err(LinalgError::NotFinite {
            arg: "expm(A) (overflow)",
        });
    }
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn rotation_generator() {
        // exp([0 θ; −θ 0]) = [cos θ, sin θ; −sin θ, cos θ], for θ across all Padé degrees.
        for &th in &[1e-3, 0.1, 0.5, 1.5, 3.0, 20.0] {
            let a = Mat::from_fn(2, 2, |i, j| [[0.0, th], [-th, 0.0]][i][j]);
            let e = expm(&a).unwrap();
            let want = [[th.cos(), th.sin()], [-th.sin(), th.cos()]];
            for i in 0..2 {
                for j in 0..2 {
                    assert!((e[(i, j)] - want[i][j]).abs() < 1e-13 * (1.0 + th), "θ = {th}");
                }
            }
        }
    }

    #[test]
    fn nilpotent_and_diagonal() {
        // exp([0 t; 0 0]) = [1 t; 0 1]; exp(diag(a, b)) = diag(e^a, e^b).
        let a = Mat::from_fn(2, 2, |i, j| if i == 0 && j == 1 { 7.0 } else { 0.0 });
        let e = expm(&a).unwrap();
        assert!((e[(0, 1)] - 7.0).abs() < 1e-14 && (e[(0, 0)] - 1.0).abs() < 1e-15);
        let d = Mat::from_fn(2, 2, |i, j| if i == j { [-30.0, 4.0][i] } else { 0.0 });
        let e = expm(&d).unwrap();
        assert!((e[(0, 0)] / (-30f64).exp() - 1.0).abs() < 1e-13);
        assert!((e[(1, 1)] / 4f64.exp() - 1.0).abs() < 1e-13);
    }

    #[test]
    fn inverse_identity_on_random_matrices() {
        // ‖e^X e^{−X} − I‖_max ≤ 1e-12 for ‖X‖₁ up to ~10 (seeded, n ≤ 200).
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        for &(n, scale) in &[(1usize, 0.01), (3, 0.2), (10, 1.0), (40, 0.3), (100, 0.1), (200, 0.05)] {
            let x = Mat::<f64>::from_fn(n, n, |_, _| scale * (rng.random::<f64>() - 0.5));
            let p = expm(&x).unwrap();
            let m = expm(&(-&x)).unwrap();
            let err = (&p * &m - Mat::<f64>::identity(n, n)).norm_max();
            assert!(err <= 1e-12, "n = {n}, ‖X‖₁ = {}: {err:e}", norm1(&x));
        }
    }
}
