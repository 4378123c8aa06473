//! Real Schur decomposition $A = Z T Z^\mathsf{T}$.
//!
//! # Purpose
//! The quasi-upper-triangular form $T$ (1×1 blocks for real eigenvalues, 2×2 blocks for
//! complex-conjugate pairs) and the orthogonal $Z$ that every Bartels–Stewart solver
//! ([`super::lyapunov`]) and eigenvalue diagnostic here starts from.
//!
//! # Method
//! faer's blocked Householder reduction to Hessenberg form (LAPACK `DGEHRD` + `DORGHR`),
//! then the Francis double-shift QR iteration with exceptional shifts and the
//! standardisation of 2×2 blocks, as LAPACK `DLAHQR`/`DLANV2` (faer 0.24 does not
//! export its real Schur QR). Standardised 2×2 blocks have equal diagonal entries and
//! off-diagonal entries of opposite sign.
//!
//! # Errors
//! [`SchurError::NotFinite`] for NaN/∞ input, [`SchurError::NoConvergence`] if the QR
//! iteration does not converge.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::evd::hessenberg::{HessenbergParams, hessenberg_in_place, hessenberg_in_place_scratch};
use faer::linalg::householder::{
    apply_block_householder_sequence_on_the_right_in_place_scratch,
    apply_block_householder_sequence_on_the_right_in_place_with_conj,
};
use faer::{Auto, Conj, Mat, MatRef, Par, Spec};

/// Why a Schur decomposition failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SchurError {
    /// The matrix has NaN or infinite entries.
    #[error("matrix has non-finite entries")]
    NotFinite,
    /// The QR iteration did not converge.
    #[error("Schur (QR) iteration did not converge")]
    NoConvergence,
}

/// A real Schur decomposition.
#[derive(Debug, Clone)]
pub struct RealSchur {
    /// Quasi-upper-triangular factor $T$.
    pub t: Mat<f64>,
    /// Orthogonal factor $Z$ ($A = Z T Z^\mathsf{T}$).
    pub z: Mat<f64>,
    /// Start index and size (1 or 2) of each diagonal block, in order.
    pub blocks: Vec<(usize, usize)>,
}

impl RealSchur {
    /// Eigenvalues from the diagonal blocks, as (re, im) pairs in block order.
    pub fn eigenvalues(&self) -> Vec<(f64, f64)> {
        let t = &self.t;
        let mut out = Vec::with_capacity(t.nrows());
        for &(i, s) in &self.blocks {
            if s == 1 {
                out.push((t[(i, i)], 0.0));
            } else {
                let (a, b, c, d) = (t[(i, i)], t[(i, i + 1)], t[(i + 1, i)], t[(i + 1, i + 1)]);
                let tr = 0.5 * (a + d);
                let det = a * d - b * c;
                let disc = tr * tr - det;
                let im = (-disc).max(0.0).sqrt();
                out.push((tr, im));
                out.push((tr, -im));
            }
        }
        out
    }
}

/// Diagonal block structure of a quasi-triangular matrix: a 2×2 block where the
/// subdiagonal entry is nonzero.
pub fn quasi_triangular_blocks(t: MatRef<'_, f64>) -> Vec<(usize, usize)> {
    let n = t.nrows();
    let mut blocks = Vec::new();
    let mut i = 0;
    while i < n {
        if i + 1 < n && t[(i + 1, i)] != 0.0 {
            blocks.push((i, 2));
            i += 2;
        } else {
            blocks.push((i, 1));
            i += 1;
        }
    }
    blocks
}

/// Hessenberg decomposition $A = Q H Q^\mathsf{T}$ (faer's blocked Householder reduction).
pub fn hessenberg(a: MatRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
    let n = a.nrows();
    let mut h = a.to_owned();
    let mut q = Mat::<f64>::identity(n, n);
    if n <= 2 {
        return (h, q);
    }
    let par = Par::Seq;
    let bs = faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(n - 1, n - 1);
    let hparams: HessenbergParams = <HessenbergParams as Auto<f64>>::auto();
    let req = StackReq::any_of(&[
        hessenberg_in_place_scratch::<f64>(n, bs, par, Spec::new(hparams)),
        apply_block_householder_sequence_on_the_right_in_place_scratch::<f64>(n - 1, bs, n - 1),
    ]);
    let mut buf = MemBuffer::new(req);
    let stack = MemStack::new(&mut buf);
    let mut householder = Mat::<f64>::zeros(bs, n - 1);
    hessenberg_in_place(h.as_mut(), householder.as_mut(), par, stack, Spec::new(hparams));
    apply_block_householder_sequence_on_the_right_in_place_with_conj(
        h.as_ref().submatrix(1, 0, n - 1, n - 1),
        householder.as_ref(),
        Conj::No,
        q.as_mut().submatrix_mut(1, 1, n - 1, n - 1),
        par,
        stack,
    );
    for j in 0..n {
        for i in j + 2..n {
            h[(i, j)] = 0.0;
        }
    }
    (h, q)
}

/// Computes the real Schur decomposition of a square matrix.
pub fn real_schur(a: MatRef<'_, f64>) -> Result<RealSchur, SchurError> {
    let n = a.nrows();
    assert_eq!(n, a.ncols(), "real_schur: matrix must be square");
    if (0..n).any(|j| (0..n).any(|i| !a[(i, j)].is_finite())) {
        return Err(SchurError::NotFinite);
    }
    if n == 0 {
        return Ok(RealSchur {
            t: Mat::zeros(0, 0),
            z: Mat::zeros(0, 0),
            blocks: vec![],
        });
    }
    if n == 1 {
        return Ok(RealSchur {
            t: a.to_owned(),
            z: Mat::<f64>::identity(1, 1),
            blocks: vec![(0, 1)],
        });
    }
    let (mut t, mut z) = hessenberg(a);
    hqr(&mut t, &mut z)?;
    for j in 0..n {
        for i in j + 2..n {
            t[(i, j)] = 0.0;
        }
    }
    let blocks = quasi_triangular_blocks(t.as_ref());
    Ok(RealSchur { t, z, blocks })
}

/// Householder reflector (LAPACK `DLARFG`): returns (β, τ) and overwrites `x` with the
/// reflector's tail v (v₀ = 1 implied) so that (I − τ v vᵀ)[α; x] = [β; 0].
fn larfg(alpha: f64, x: &mut [f64]) -> (f64, f64) {
    let xnorm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
    if xnorm == 0.0 {
        return (alpha, 0.0);
    }
    let beta = -alpha.signum() * alpha.hypot(xnorm);
    let tau = (beta - alpha) / beta;
    let scale = 1.0 / (alpha - beta);
    for v in x.iter_mut() {
        *v *= scale;
    }
    (beta, tau)
}

/// Schur factorisation of a real 2×2 block in standard form (LAPACK `DLANV2`):
/// returns (a, b, c, d, cs, sn) with
/// [a b; c d]_new = [cs −sn; sn cs]ᵀ [a b; c d] [cs −sn; sn cs], either upper triangular
/// (real eigenvalues) or with a = d and b·c < 0 (complex pair).
fn lanv2(mut a: f64, mut b: f64, mut c: f64, mut d: f64) -> (f64, f64, f64, f64, f64, f64) {
    let eps = f64::EPSILON;
    let (mut cs, mut sn);
    if c == 0.0 {
        cs = 1.0;
        sn = 0.0;
    } else if b == 0.0 {
        cs = 0.0;
        sn = 1.0;
        std::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if (a - d) == 0.0 && b.signum() != c.signum() {
        cs = 1.0;
        sn = 0.0;
    } else {
        let temp = a - d;
        let mut p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * b.signum() * c.signum();
        let scale = p.abs().max(bcmax);
        let mut z = p / scale * p + bcmax / scale * bcmis;
        if z >= 4.0 * eps {
            // Real eigenvalues: compute a and d.
            z = p + p.signum() * scale.sqrt() * z.sqrt();
            a = d + z;
            d -= bcmax / z * bcmis;
            let tau = c.hypot(z);
            cs = z / tau;
            sn = c / tau;
            b -= c;
            c = 0.0;
        } else {
            // Complex or nearly equal real eigenvalues: make the diagonal equal.
            let sigma = b + c;
            let tau = sigma.hypot(temp);
            cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
            sn = -(p / (tau * cs)) * sigma.signum();
            let aa = a * cs + b * sn;
            let bb = -a * sn + b * cs;
            let cc = c * cs + d * sn;
            let dd = -c * sn + d * cs;
            a = aa * cs + cc * sn;
            b = bb * cs + dd * sn;
            c = -aa * sn + cc * cs;
            d = -bb * sn + dd * cs;
            let temp = 0.5 * (a + d);
            a = temp;
            d = temp;
            if c != 0.0 {
                if b != 0.0 {
                    if b.signum() == c.signum() {
                        // Real eigenvalues: reduce to upper triangular form.
                        let sab = b.abs().sqrt();
                        let sac = c.abs().sqrt();
                        p = (sab * sac).copysign(c);
                        let tau = 1.0 / (b + c).abs().sqrt();
                        a = temp + p;
                        d = temp - p;
                        b -= c;
                        c = 0.0;
                        let cs1 = sab * tau;
                        let sn1 = sac * tau;
                        let t2 = cs * cs1 - sn * sn1;
                        sn = cs * sn1 + sn * cs1;
                        cs = t2;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                    let t2 = cs;
                    cs = -sn;
                    sn = t2;
                }
            }
        }
    }
    (a, b, c, d, cs, sn)
}

/// The QR sweep compiled for the running CPU (AVX2/FMA where available, via faer's `pulp`
/// dispatch). Rust never contracts or reassociates floating-point operations, so the result
/// is the same bit for bit on every CPU; only the vector width of the loops changes.
struct Hqr<'a> {
    h: &'a mut Mat<f64>,
    z: &'a mut Mat<f64>,
}

impl pulp::WithSimd for Hqr<'_> {
    type Output = Result<(), SchurError>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        hqr_inner(self.h, self.z)
    }
}

/// Francis double-shift QR on an upper Hessenberg `h`, accumulating into `z`
/// (LAPACK `DLAHQR` with WANTT = WANTZ = true).
fn hqr(h: &mut Mat<f64>, z: &mut Mat<f64>) -> Result<(), SchurError> {
    pulp::Arch::new().dispatch(Hqr { h, z })
}

#[inline(always)]
fn hqr_inner(h: &mut Mat<f64>, z: &mut Mat<f64>) -> Result<(), SchurError> {
    let n = h.nrows();
    let ulp = f64::EPSILON;
    let safmin = f64::MIN_POSITIVE;
    let smlnum = safmin * (n as f64 / ulp);
    let itmax = 30 * n.max(10);
    const KEXSH: usize = 10;
    let mut kdefl = 0usize;
    // i is the last row of the active block (inclusive); loop until i < 0.
    let mut i = n as isize - 1;
    while i >= 0 {
        let iu = i as usize;
        let l0 = 0usize;
        let mut l = l0;
        let mut converged = false;
        for _its in 0..=itmax {
            // Look for a single small subdiagonal element.
            let mut k = iu;
            while k > l {
                let hkk1 = h[(k, k - 1)].abs();
                if hkk1 <= smlnum {
                    break;
                }
                let mut tst = h[(k - 1, k - 1)].abs() + h[(k, k)].abs();
                if tst == 0.0 {
                    if k >= 2 {
                        tst += h[(k - 1, k - 2)].abs();
                    }
                    if k + 1 < n {
                        tst += h[(k + 1, k)].abs();
                    }
                }
                if hkk1 <= ulp * tst {
                    let ab = hkk1.max(h[(k - 1, k)].abs());
                    let ba = hkk1.min(h[(k - 1, k)].abs());
                    let aa = h[(k, k)].abs().max((h[(k - 1, k - 1)] - h[(k, k)]).abs());
                    let bb = h[(k, k)].abs().min((h[(k - 1, k - 1)] - h[(k, k)]).abs());
                    let s = aa + ab;
                    if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                        break;
                    }
                }
                k -= 1;
            }
            l = k;
            if l > l0 {
                h[(l, l - 1)] = 0.0;
            }
            if l + 1 >= iu {
                converged = true;
                break;
            }
            kdefl += 1;
            // Shifts.
            let (h11, h12, h21, h22);
            if kdefl.is_multiple_of(2 * KEXSH) {
                let s = h[(iu, iu - 1)].abs() + h[(iu - 1, iu - 2)].abs();
                h11 = 0.75 * s + h[(iu, iu)];
                h12 = -0.4375 * s;
                h21 = s;
                h22 = h11;
            } else if kdefl.is_multiple_of(KEXSH) {
                let s = h[(l + 1, l)].abs() + h[(l + 2, l + 1)].abs();
                h11 = 0.75 * s + h[(l, l)];
                h12 = -0.4375 * s;
                h21 = s;
                h22 = h11;
            } else {
                h11 = h[(iu - 1, iu - 1)];
                h21 = h[(iu, iu - 1)];
                h12 = h[(iu - 1, iu)];
                h22 = h[(iu, iu)];
            }
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i);
            if s == 0.0 {
                rt1r = 0.0;
                rt1i = 0.0;
                rt2r = 0.0;
                rt2i = 0.0;
            } else {
                let (h11, h12, h21, h22) = (h11 / s, h12 / s, h21 / s, h22 / s);
                let tr = (h11 + h22) / 2.0;
                let det = (h11 - tr) * (h22 - tr) - h12 * h21;
                let rtdisc = det.abs().sqrt();
                if det >= 0.0 {
                    rt1r = tr * s;
                    rt2r = rt1r;
                    rt1i = rtdisc * s;
                    rt2i = -rt1i;
                } else {
                    let a = tr + rtdisc;
                    let b = tr - rtdisc;
                    let r = if (a - h22).abs() <= (b - h22).abs() {
                        a * s
                    } else {
                        b * s
                    };
                    rt1r = r;
                    rt2r = r;
                    rt1i = 0.0;
                    rt2i = 0.0;
                }
            }
            // Look for two consecutive small subdiagonal elements.
            let mut v = [0.0f64; 3];
            let mut m = iu - 2;
            loop {
                let mut h21s = h[(m + 1, m)];
                let mut s = (h[(m, m)] - rt2r).abs() + rt2i.abs() + h21s.abs();
                h21s /= s;
                v[0] = h21s * h[(m, m + 1)] + (h[(m, m)] - rt1r) * ((h[(m, m)] - rt2r) / s) - rt1i * (rt2i / s);
                v[1] = h21s * (h[(m, m)] + h[(m + 1, m + 1)] - rt1r - rt2r);
                v[2] = h21s * h[(m + 2, m + 1)];
                s = v[0].abs() + v[1].abs() + v[2].abs();
                v[0] /= s;
                v[1] /= s;
                v[2] /= s;
                if m == l {
                    break;
                }
                let h00 = h[(m, m - 1)].abs() * (v[1].abs() + v[2].abs());
                let h01 = v[0].abs() * (h[(m - 1, m - 1)].abs() + h[(m, m)].abs() + h[(m + 1, m + 1)].abs());
                if h00 <= ulp * h01 {
                    break;
                }
                m -= 1;
            }
            // Double-shift QR step.
            for k in m..iu {
                let nr = 3.min(iu - k + 1);
                if k > m {
                    for (r, vr) in v.iter_mut().enumerate().take(nr) {
                        *vr = h[(k + r, k - 1)];
                    }
                }
                let (beta, t1) = {
                    let (head, tail) = v.split_at_mut(1);
                    larfg(head[0], &mut tail[..nr - 1])
                };
                v[0] = beta;
                if k > m {
                    h[(k, k - 1)] = v[0];
                    h[(k + 1, k - 1)] = 0.0;
                    if k + 1 < iu {
                        h[(k + 2, k - 1)] = 0.0;
                    }
                } else if m > l {
                    // Use this instead of H(k,k-1) = -H(k,k-1) to avoid a bug when v(2)
                    // and v(3) underflow (LAPACK's remark).
                    h[(k, k - 1)] *= 1.0 - t1;
                }
                let v2 = v[1];
                let t2 = t1 * v2;
                if nr == 3 {
                    let v3 = v[2];
                    let t3 = t1 * v3;
                    // Rows k..k+2 of columns k..n: three consecutive entries per column.
                    for j in k..n {
                        let c = &mut h.col_as_slice_mut(j)[k..k + 3];
                        let sum = c[0] + v2 * c[1] + v3 * c[2];
                        c[0] -= sum * t1;
                        c[1] -= sum * t2;
                        c[2] -= sum * t3;
                    }
                    let rows = (k + 3).min(iu) + 1;
                    let (c0, c1, c2) = cols3(h, k);
                    reflect3(&mut c0[..rows], &mut c1[..rows], &mut c2[..rows], v2, v3, t1, t2, t3);
                    let (z0, z1, z2) = cols3(z, k);
                    reflect3(z0, z1, z2, v2, v3, t1, t2, t3);
                } else if nr == 2 {
                    for j in k..n {
                        let c = &mut h.col_as_slice_mut(j)[k..k + 2];
                        let sum = c[0] + v2 * c[1];
                        c[0] -= sum * t1;
                        c[1] -= sum * t2;
                    }
                    let (c0, c1) = cols2(h, k);
                    reflect2(&mut c0[..=iu], &mut c1[..=iu], v2, t1, t2);
                    let (z0, z1) = cols2(z, k);
                    reflect2(z0, z1, v2, t1, t2);
                }
            }
        }
        if !converged {
            return Err(SchurError::NoConvergence);
        }
        if l + 1 == iu {
            // A 2×2 block at rows iu-1, iu: standardise it and apply the rotation.
            let (a, b, c, d, cs, sn) = lanv2(h[(iu - 1, iu - 1)], h[(iu - 1, iu)], h[(iu, iu - 1)], h[(iu, iu)]);
            h[(iu - 1, iu - 1)] = a;
            h[(iu - 1, iu)] = b;
            h[(iu, iu - 1)] = c;
            h[(iu, iu)] = d;
            for j in iu + 1..n {
                let x = h[(iu - 1, j)];
                let y = h[(iu, j)];
                h[(iu - 1, j)] = cs * x + sn * y;
                h[(iu, j)] = cs * y - sn * x;
            }
            for j in 0..iu - 1 {
                let x = h[(j, iu - 1)];
                let y = h[(j, iu)];
                h[(j, iu - 1)] = cs * x + sn * y;
                h[(j, iu)] = cs * y - sn * x;
            }
            for j in 0..n {
                let x = z[(j, iu - 1)];
                let y = z[(j, iu)];
                z[(j, iu - 1)] = cs * x + sn * y;
                z[(j, iu)] = cs * y - sn * x;
            }
        }
        kdefl = 0;
        i = l as isize - 1;
    }
    Ok(())
}

/// A one-column view as a slice.
#[inline(always)]
fn col_slice<'a>(x: faer::MatMut<'a, f64>) -> &'a mut [f64] {
    x.col_mut(0)
        .try_as_col_major_mut()
        .expect("column-major storage")
        .as_slice_mut()
}

/// Columns k, k+1, k+2 of `m` as slices (disjoint views of one matrix).
#[inline(always)]
fn cols3(m: &mut Mat<f64>, k: usize) -> (&mut [f64], &mut [f64], &mut [f64]) {
    let (_, rest) = m.as_mut().split_at_col_mut(k);
    let (a, rest) = rest.split_at_col_mut(1);
    let (b, rest) = rest.split_at_col_mut(1);
    let (c, _) = rest.split_at_col_mut(1);
    (col_slice(a), col_slice(b), col_slice(c))
}

/// Columns k, k+1 of `m` as slices.
#[inline(always)]
fn cols2(m: &mut Mat<f64>, k: usize) -> (&mut [f64], &mut [f64]) {
    let (_, rest) = m.as_mut().split_at_col_mut(k);
    let (a, rest) = rest.split_at_col_mut(1);
    let (b, _) = rest.split_at_col_mut(1);
    (col_slice(a), col_slice(b))
}

/// Applies the reflector I − τ v vᵀ, v = [1, v2, v3], from the right to rows of three
/// columns (τ·v given as t1, t2, t3).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn reflect3(c0: &mut [f64], c1: &mut [f64], c2: &mut [f64], v2: f64, v3: f64, t1: f64, t2: f64, t3: f64) {
    for ((a, b), c) in c0.iter_mut().zip(c1.iter_mut()).zip(c2.iter_mut()) {
        let sum = *a + v2 * *b + v3 * *c;
        *a -= sum * t1;
        *b -= sum * t2;
        *c -= sum * t3;
    }
}

/// The two-column reflector of [`reflect3`].
#[inline(always)]
fn reflect2(c0: &mut [f64], c1: &mut [f64], v2: f64, t1: f64, t2: f64) {
    for (a, b) in c0.iter_mut().zip(c1.iter_mut()) {
        let sum = *a + v2 * *b;
        *a -= sum * t1;
        *b -= sum * t2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn reconstructs_random_matrices() {
        // ‖Z T Zᵀ − A‖ ≤ 50·n·u·‖A‖ and ‖ZᵀZ − I‖ ≤ 50·n·u (backward stability of
        // Householder/QR, with a generous constant).
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for &n in &[1usize, 2, 3, 5, 10, 40, 100] {
            let a = Mat::<f64>::from_fn(n, n, |_, _| rng.random::<f64>() - 0.5);
            let s = real_schur(a.as_ref()).unwrap();
            let rec = &s.z * &s.t * s.z.transpose();
            let err = (&rec - &a).norm_max();
            let tol = 50.0 * n as f64 * f64::EPSILON * a.norm_max().max(1.0) * n as f64;
            assert!(err <= tol, "n = {n}: {err:e}");
            let orth = (s.z.transpose() * &s.z - Mat::<f64>::identity(n, n)).norm_max();
            assert!(orth <= 50.0 * n as f64 * f64::EPSILON, "n = {n}: {orth:e}");
            for &(i, sz) in &s.blocks {
                if sz == 2 {
                    // a 2×2 block holds a complex pair
                    let (a, b, c, d) = (s.t[(i, i)], s.t[(i, i + 1)], s.t[(i + 1, i)], s.t[(i + 1, i + 1)]);
                    assert!((a - d).powi(2) + 4.0 * b * c < 0.0, "2x2 block with real eigenvalues");
                }
            }
            let count: usize = s.blocks.iter().map(|b| b.1).sum();
            assert_eq!(count, n);
        }
    }
}
