//! Mode-pair terms of the expected likelihood: the normalised 2×2 covariance equations
//! (5-18) in closed form, with their partials.
//!
//! # Purpose
//! For modes $k$, $l$ with $F_k = \begin{bmatrix}0&1\\-a_{0k}&-a_{1k}\end{bmatrix}$
//! ($a_0 = \omega^2$, $a_1 = 2\zeta\omega$), the solution of
//! $$F_kX_{kl} + X_{kl}F_l^T + e_2e_2^T = 0\qquad(5\text{-}18)$$
//! is, with $\Delta = (a_{0k}-a_{0l})^2 + (a_{1k}+a_{1l})(a_{0k}a_{1l}+a_{0l}a_{1k})$,
//! $$X_{kl} = \frac1\Delta\begin{bmatrix}a_{1k}+a_{1l} & a_{0k}-a_{0l}\\ -(a_{0k}-a_{0l}) & a_{0k}a_{1l}+a_{0l}a_{1k}\end{bmatrix}$$
//! ([`crate::linalg::lyapunov::modal_ale_2x2`]). The output kernel $g_{kl}$ that multiplies
//! $\beta_{kl}$ in (5-17) is $e_1^TX_{kl}e_1$ (position), $e_2^TX_{kl}e_2$ (rate: "replace
//! $e_1$ by $e_2$") or $d_k^TX_{kl}d_l + 1/T$ with $d^T = [-a_0\ \ -a_1]$ (acceleration,
//! (5-24), (5-25), $T$ the sample time). It is the $H_2$ inner product
//! $\frac1{2\pi}\int h_k(j\omega)\overline{h_l(j\omega)}\,d\omega$ of the modal responses
//! $h = 1/D,\ s/D,\ s^2/D$.
//!
//! Evaluating the formula on [`Jet`]s gives the partials of (5-21) and (5-23) with respect
//! to $(a_{0k}, a_{1k}, a_{0l}, a_{1l})$ (jet variables 0..3); a mode paired with itself
//! uses variables 0, 1 for both slots.

use super::jet::Jet;
use serde::Serialize;

/// Which output the kernel selects ((5-17), (5-24)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Kernel {
    /// Position output, $e_1^TXe_1$.
    Position,
    /// Rate output, $e_2^TXe_2$.
    Rate,
    /// Acceleration output sampled at `sample_time_s`, $d_k^TXd_l + 1/T$ (5-24).
    Acceleration {
        /// Sample time $T$ (s).
        sample_time_s: f64,
    },
}

/// The kernel $g_{kl}$ with its partials. `same` marks a mode paired with itself.
pub fn kernel_jet(kernel: Kernel, k: (f64, f64), l: (f64, f64), same: bool) -> Jet {
    let (p, q, r, s) = if same {
        (Jet::var(k.0, 0), Jet::var(k.1, 1), Jet::var(l.0, 0), Jet::var(l.1, 1))
    } else {
        (Jet::var(k.0, 0), Jet::var(k.1, 1), Jet::var(l.0, 2), Jet::var(l.1, 3))
    };
    let dp = p - r;
    let sum1 = q + s;
    let cross = p * s + q * r;
    let inv = (dp * dp + sum1 * cross).recip();
    match kernel {
        Kernel::Position => sum1 * inv,
        Kernel::Rate => cross * inv,
        Kernel::Acceleration { sample_time_s } => {
            // d_kᵀ X d_l = p r x11 + p s x12 + q r x21 + q s x22, x21 = −x12.
            let x11 = sum1 * inv;
            let x12 = dp * inv;
            let x22 = cross * inv;
            p * r * x11 + p * s * x12 - q * r * x12 + q * s * x22 + Jet::constant(1.0 / sample_time_s)
        }
    }
}

/// The kernel value only (no partials): $g_{kl}$ for coefficients `k`, `l`.
pub fn kernel_value(kernel: Kernel, k: (f64, f64), l: (f64, f64)) -> f64 {
    let (p, q, r, s) = (k.0, k.1, l.0, l.1);
    let dp = p - r;
    let sum1 = q + s;
    let cross = p * s + q * r;
    let d = dp * dp + sum1 * cross;
    match kernel {
        Kernel::Position => sum1 / d,
        Kernel::Rate => cross / d,
        Kernel::Acceleration { sample_time_s } => {
            (p * r * sum1 + p * s * dp - q * r * dp + q * s * cross) / d + 1.0 / sample_time_s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::lyapunov::{modal_ale_2x2, sylvester};
    use faer::Mat;

    #[test]
    fn closed_form_matches_bartels_stewart() {
        for &(wk, zk, wl, zl) in &[
            (2.0, 0.005, 2.1, 0.005),
            (1.0, 0.7, 8.4, 0.7),
            (53.85, 0.005, 52.53, 0.005),
        ] {
            let (p, q, r, s) = (wk * wk, 2.0 * zk * wk, wl * wl, 2.0 * zl * wl);
            let fk = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-p, -q]][i][j]);
            let fl = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-r, -s]][i][j]);
            let c = Mat::from_fn(2, 2, |i, j| if i == 1 && j == 1 { 1.0 } else { 0.0 });
            // F_k X + X F_lᵀ + e2e2ᵀ = 0 is Sylvester A X + X B + C = 0 with B = F_lᵀ.
            let x = sylvester(&fk, &fl.transpose().to_owned(), &c).unwrap();
            let xc = modal_ale_2x2(p, q, r, s).unwrap();
            let scale = x.norm_max();
            for i in 0..2 {
                for j in 0..2 {
                    // both are backward stable; the 2×2 solve has κ ≲ 1e4 here
                    assert!((x[(i, j)] - xc[i][j]).abs() <= 1e-11 * scale, "X[{i}{j}]");
                }
            }
            let pos = kernel_value(Kernel::Position, (p, q), (r, s));
            let rate = kernel_value(Kernel::Rate, (p, q), (r, s));
            assert!((pos - xc[0][0]).abs() <= 1e-14 * pos.abs());
            assert!((rate - xc[1][1]).abs() <= 1e-14 * rate.abs());
            let t = 0.01;
            let acc = kernel_value(Kernel::Acceleration { sample_time_s: t }, (p, q), (r, s));
            let d_k = [-p, -q];
            let d_l = [-r, -s];
            let mut want = 1.0 / t;
            for i in 0..2 {
                for j in 0..2 {
                    want += d_k[i] * x[(i, j)] * d_l[j];
                }
            }
            assert!((acc - want).abs() <= 1e-10 * want.abs());
        }
    }

    #[test]
    fn one_mode_covariances() {
        // X_kk = diag(1/(4ζω³), 1/(4ζω)): position and rate variances of one mode.
        let (w, z) = (3.0, 0.02);
        let pos = kernel_value(Kernel::Position, (w * w, 2.0 * z * w), (w * w, 2.0 * z * w));
        let rate = kernel_value(Kernel::Rate, (w * w, 2.0 * z * w), (w * w, 2.0 * z * w));
        assert!((pos - 1.0 / (4.0 * z * w.powi(3))).abs() < 1e-14 * pos);
        assert!((rate - 1.0 / (4.0 * z * w)).abs() < 1e-14 * rate);
    }

    #[test]
    fn jet_partials_match_finite_differences() {
        let k = (4.0, 0.02);
        let l = (4.4, 0.021);
        for kernel in [
            Kernel::Position,
            Kernel::Rate,
            Kernel::Acceleration { sample_time_s: 0.01 },
        ] {
            let j = kernel_jet(kernel, k, l, false);
            assert!((j.v - kernel_value(kernel, k, l)).abs() <= 1e-12 * j.v.abs());
            let x0 = [k.0, k.1, l.0, l.1];
            let f = |x: [f64; 4]| kernel_value(kernel, (x[0], x[1]), (x[2], x[3]));
            for i in 0..4 {
                let h = 1e-6 * x0[i];
                let mut xp = x0;
                let mut xm = x0;
                xp[i] += h;
                xm[i] -= h;
                let fd = (f(xp) - f(xm)) / (2.0 * h);
                // central differences: truncation O(h²) ≪ 1e-6 relative here
                assert!(
                    (j.g[i] - fd).abs() <= 1e-6 * j.g[i].abs().max(1e-3 * j.v.abs()),
                    "{kernel:?} g[{i}]"
                );
            }
            // Same mode: total derivative equals the sum of the two slot derivatives.
            let js = kernel_jet(kernel, k, k, true);
            let jd = kernel_jet(kernel, k, k, false);
            assert!((js.g[0] - (jd.g[0] + jd.g[2])).abs() <= 1e-12 * js.g[0].abs().max(1.0));
            assert!(
                (js.h[0][1] - (jd.h[0][1] + jd.h[0][3] + jd.h[2][1] + jd.h[2][3])).abs()
                    <= 1e-9 * js.h[0][1].abs().max(1.0)
            );
        }
    }
}
