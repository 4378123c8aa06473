//! Regulator and estimator gains from the Riccati kernels.
//!
//! # Purpose
//! * [`lqr`] / [`dlqr`]: state feedback $u = -Kx$ minimising $\int x^\mathsf{T}Qx +
//!   2x^\mathsf{T}Su + u^\mathsf{T}Ru$ (continuous) or the discrete sum;
//! * [`lqe`]: the Kalman–Bucy filter gain $L = PC^\mathsf{T}V^{-1}$ for
//!   $\dot x = Ax + Gw$, $y = Cx + v$, $E[ww^\mathsf{T}] = W\delta$, $E[vv^\mathsf{T}] = V\delta$;
//! * [`kalman_steady`]: the steady-state discrete Kalman filter of ACOSS-16 (4-7)′:
//!   $K = \Sigma C^\mathsf{T}S^{-1}$ (4-7c)′, $S = C\Sigma C^\mathsf{T} + R_d$ (4-7d)′,
//!   $\Sigma = A\Sigma A^\mathsf{T} + BW_dB^\mathsf{T} - AKSK^\mathsf{T}A^\mathsf{T}$ (4-7e)′,
//!   with the predictor $\hat x_{k+1} = A\hat x_k + Bu_k + AK r_k$ (4-7a).
//!
//! # Method
//! Duality: the filter Riccati equations are the regulator ones for
//! $(A^\mathsf{T}, C^\mathsf{T})$; see [`crate::linalg::riccati`] for methods,
//! diagnostics and errors.

use crate::linalg::error::{LinalgError, check_shape, check_square};
use crate::linalg::riccati::{Condition, RiccatiDiagnostics, care_with, dare_with};
use faer::Mat;
use faer::linalg::solvers::Solve;

/// A state-feedback design.
#[derive(Debug, Clone)]
pub struct Regulator {
    /// Gain $K$ ($m\times n$).
    pub k: Mat<f64>,
    /// Riccati solution $X$.
    pub x: Mat<f64>,
    /// Closed loop $A - BK$.
    pub closed_loop: Mat<f64>,
    /// Riccati diagnostics.
    pub diagnostics: RiccatiDiagnostics,
}

/// Continuous LQR; `cond` says whether the Riccati condition is estimated.
pub fn lqr(
    a: &Mat<f64>,
    b: &Mat<f64>,
    q: &Mat<f64>,
    r: &Mat<f64>,
    s: Option<&Mat<f64>>,
    cond: Condition,
) -> Result<Regulator, LinalgError> {
    let sol = care_with(a, b, q, r, s, cond)?;
    let closed_loop = a - b * &sol.gain;
    Ok(Regulator {
        k: sol.gain,
        x: sol.x,
        closed_loop,
        diagnostics: sol.diagnostics,
    })
}

/// Discrete LQR; `cond` says whether the Riccati condition is estimated.
pub fn dlqr(
    a: &Mat<f64>,
    b: &Mat<f64>,
    q: &Mat<f64>,
    r: &Mat<f64>,
    s: Option<&Mat<f64>>,
    cond: Condition,
) -> Result<Regulator, LinalgError> {
    let sol = dare_with(a, b, q, r, s, cond)?;
    let closed_loop = a - b * &sol.gain;
    Ok(Regulator {
        k: sol.gain,
        x: sol.x,
        closed_loop,
        diagnostics: sol.diagnostics,
    })
}

/// A continuous estimator design.
#[derive(Debug, Clone)]
pub struct Estimator {
    /// Gain $L = PC^\mathsf{T}V^{-1}$ ($n\times p$).
    pub l: Mat<f64>,
    /// Error covariance $P$.
    pub p: Mat<f64>,
    /// Closed loop $A - LC$.
    pub closed_loop: Mat<f64>,
    /// Riccati diagnostics.
    pub diagnostics: RiccatiDiagnostics,
}

/// Continuous Kalman–Bucy filter: $AP + PA^\mathsf{T} - PC^\mathsf{T}V^{-1}CP + GWG^\mathsf{T} = 0$;
/// `cond` says whether the Riccati condition is estimated.
pub fn lqe(
    a: &Mat<f64>,
    g: &Mat<f64>,
    c: &Mat<f64>,
    w: &Mat<f64>,
    v: &Mat<f64>,
    cond: Condition,
) -> Result<Estimator, LinalgError> {
    check_square("A", a)?;
    let n = a.nrows();
    check_shape("G", g, n, g.ncols(), "rows of G = order of A")?;
    check_shape("W", w, g.ncols(), g.ncols(), "columns of G")?;
    check_shape("C", c, c.nrows(), n, "columns of C = order of A")?;
    let qn = g * w * g.transpose();
    let qn = Mat::from_fn(n, n, |i, j| 0.5 * (qn[(i, j)] + qn[(j, i)]));
    let sol = care_with(&a.transpose().to_owned(), &c.transpose().to_owned(), &qn, v, None, cond)?;
    let l = sol.gain.transpose().to_owned();
    let closed_loop = a - &l * c;
    Ok(Estimator {
        l,
        p: sol.x,
        closed_loop,
        diagnostics: sol.diagnostics,
    })
}

/// The steady-state discrete Kalman filter (4-7)′.
#[derive(Debug, Clone)]
pub struct DiscreteKalman {
    /// Predicted state covariance $\Sigma$.
    pub sigma: Mat<f64>,
    /// Residual covariance $S = C\Sigma C^\mathsf{T} + R_d$.
    pub s: Mat<f64>,
    /// Filter gain $K = \Sigma C^\mathsf{T}S^{-1}$ (4-7c)′.
    pub k: Mat<f64>,
    /// Predictor gain $AK$.
    pub predictor_gain: Mat<f64>,
    /// $A(I - KC)$, the estimate's transition matrix in (4-12d)′.
    pub closed_loop: Mat<f64>,
    /// Riccati diagnostics.
    pub diagnostics: RiccatiDiagnostics,
}

/// Steady-state discrete Kalman filter for $x_{k+1} = Ax_k + Bu_k + Bw_k$,
/// $y_k = Cx_k + v_k$ with $E[w w^\mathsf{T}] = W_d$, $E[v v^\mathsf{T}] = R_d$ (4-1), (4-2).
/// `bw` is the noise input matrix ($B$ in the report, which assumes process noise enters
/// through the actuators). `cond` says whether the Riccati condition is estimated.
pub fn kalman_steady(
    a: &Mat<f64>,
    bw: &Mat<f64>,
    c: &Mat<f64>,
    wd: &Mat<f64>,
    rd: &Mat<f64>,
    cond: Condition,
) -> Result<DiscreteKalman, LinalgError> {
    check_square("A", a)?;
    let n = a.nrows();
    check_shape("B", bw, n, bw.ncols(), "rows of B = order of A")?;
    check_shape("W_d", wd, bw.ncols(), bw.ncols(), "columns of B")?;
    check_shape("C", c, c.nrows(), n, "columns of C = order of A")?;
    let p = c.nrows();
    check_shape("R_d", rd, p, p, "rows of C")?;
    let qn = bw * wd * bw.transpose();
    let qn = Mat::from_fn(n, n, |i, j| 0.5 * (qn[(i, j)] + qn[(j, i)]));
    let sol = dare_with(
        &a.transpose().to_owned(),
        &c.transpose().to_owned(),
        &qn,
        rd,
        None,
        cond,
    )?;
    let sigma = sol.x;
    let s = c * &sigma * c.transpose() + rd;
    let s = Mat::from_fn(p, p, |i, j| 0.5 * (s[(i, j)] + s[(j, i)]));
    // K = Σ Cᵀ S⁻¹  ⇔  S Kᵀ = C Σ
    let kt = s.partial_piv_lu().solve(c * &sigma);
    let k = kt.transpose().to_owned();
    let predictor_gain = a * &k;
    let closed_loop = a * (Mat::<f64>::identity(n, n) - &k * c);
    Ok(DiscreteKalman {
        sigma,
        s,
        k,
        predictor_gain,
        closed_loop,
        diagnostics: sol.diagnostics,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_mode_mimo_kalman_filter_closed_form() {
        // ACOSS-16 (5-1), (5-2b..d): one mode, 3 inputs, 2 outputs, W = W0 I, R = R0 I.
        // (5-2d) p = −2ζω + sqrt((2ζω)² + 2(sqrt(ω⁴ + bᵀWb cᵀR⁻¹c) − ω²)),
        // (5-2c) P = (p/κ) [1, p/2; p/2, (p² + 2ζωp + 2ω²)/2], κ = cᵀR⁻¹c,
        // (5-2b) K = PCᵀR⁻¹ = (p/κ) [1; p/2] cᵀR⁻¹.
        // Tolerance 1e-10 relative: the CARE solution carries rounding of order
        // κ_CARE·u with κ_CARE ~ 1e3 here, plus the closed form's own cancellation in p.
        let (w, z) = (2.0f64, 0.01f64);
        let b = [0.3f64, -0.2, 0.5];
        let c = [0.7f64, 0.4];
        let (w0, r0) = (2e-3f64, 1e-4f64);
        let f = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-w * w, -2.0 * z * w]][i][j]);
        let g = Mat::from_fn(2, 3, |i, j| if i == 1 { b[j] } else { 0.0 });
        let cm = Mat::from_fn(2, 2, |i, j| if j == 0 { c[i] } else { 0.0 });
        let wm = Mat::<f64>::identity(3, 3) * w0;
        let rm = Mat::<f64>::identity(2, 2) * r0;
        let est = lqe(&f, &g, &cm, &wm, &rm, Condition::Estimate).unwrap();
        let btwb = w0 * b.iter().map(|x| x * x).sum::<f64>();
        let kappa = c.iter().map(|x| x * x).sum::<f64>() / r0;
        let tzw = 2.0 * z * w;
        let p = -tzw + (tzw * tzw + 2.0 * ((w.powi(4) + btwb * kappa).sqrt() - w * w)).sqrt();
        let p11 = p / kappa;
        let p12 = p * p / (2.0 * kappa);
        let p22 = p / kappa * (p * p + tzw * p + 2.0 * w * w) / 2.0;
        assert!(
            (est.p[(1, 1)] - p22).abs() <= 1e-10 * p22,
            "P22 {} vs {p22}",
            est.p[(1, 1)]
        );
        assert!(
            (est.p[(0, 0)] - p11).abs() <= 1e-10 * p11,
            "P11 {} vs {p11}",
            est.p[(0, 0)]
        );
        assert!(
            (est.p[(0, 1)] - p12).abs() <= 1e-10 * p12.abs(),
            "P12 {} vs {p12}",
            est.p[(0, 1)]
        );
        // (5-2b) K = P Cᵀ R⁻¹ = (p/κ) [1; p/2] cᵀR⁻¹
        for (i, &ci) in c.iter().enumerate() {
            let want0 = p / kappa * ci / r0;
            let want1 = p / kappa * (p / 2.0) * ci / r0;
            assert!((est.l[(0, i)] - want0).abs() <= 1e-9 * want0.abs());
            assert!((est.l[(1, i)] - want1).abs() <= 1e-9 * want1.abs());
        }
        assert!(est.diagnostics.rel_residual < 1e-13);
    }

    #[test]
    fn steady_kalman_satisfies_4_7() {
        // Σ = AΣAᵀ + BW_dBᵀ − AKSKᵀAᵀ with K = ΣCᵀS⁻¹, S = CΣCᵀ + R_d (4-7c..e)'.
        let a = Mat::from_fn(2, 2, |i, j| [[0.99, 0.05], [-0.4, 0.97]][i][j]);
        let b = Mat::from_fn(2, 1, |i, _| [0.001, 0.05][i]);
        let c = Mat::from_fn(1, 2, |_, j| [1.0, 0.0][j]);
        let wd = Mat::from_fn(1, 1, |_, _| 2.0);
        let rd = Mat::from_fn(1, 1, |_, _| 1e-3);
        let kf = kalman_steady(&a, &b, &c, &wd, &rd, Condition::Estimate).unwrap();
        let lhs = &kf.sigma;
        let rhs = &a * &kf.sigma * a.transpose() + &b * &wd * b.transpose()
            - &a * &kf.k * &kf.s * kf.k.transpose() * a.transpose();
        assert!((lhs - &rhs).norm_max() <= 1e-12 * lhs.norm_max());
        let ev = kf.closed_loop.eigenvalues().unwrap();
        assert!(ev.iter().all(|z| z.norm() < 1.0));
    }

    #[test]
    fn zero_process_noise_gives_zero_gain() {
        // W_d = 0 (the report's "no Kalman filter", 5-7): Σ = 0, K = 0, S = R_d.
        let a = Mat::from_fn(2, 2, |i, j| [[0.9, 0.1], [-0.2, 0.8]][i][j]);
        let b = Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]);
        let c = Mat::from_fn(1, 2, |_, j| [1.0, 0.5][j]);
        let kf = kalman_steady(
            &a,
            &b,
            &c,
            &Mat::zeros(1, 1),
            &Mat::from_fn(1, 1, |_, _| 3.0),
            Condition::Estimate,
        )
        .unwrap();
        assert!(kf.k.norm_max() == 0.0 && (kf.s[(0, 0)] - 3.0).abs() < 1e-15);
    }

    #[test]
    fn lqr_closed_loop_is_stable_and_optimal_for_double_integrator() {
        let a = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [0.0, 0.0]][i][j]);
        let b = Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]);
        let reg = lqr(
            &a,
            &b,
            &Mat::identity(2, 2),
            &Mat::identity(1, 1),
            None,
            Condition::Estimate,
        )
        .unwrap();
        // K = [1, √3]
        assert!((reg.k[(0, 0)] - 1.0).abs() < 1e-13 && (reg.k[(0, 1)] - 3f64.sqrt()).abs() < 1e-13);
        let dreg = dlqr(
            &(Mat::<f64>::identity(2, 2) + &a * 0.1),
            &(&b * 0.1),
            &Mat::identity(2, 2),
            &Mat::identity(1, 1),
            None,
            Condition::Estimate,
        )
        .unwrap();
        assert!(dreg.closed_loop.eigenvalues().unwrap().iter().all(|z| z.norm() < 1.0));
    }
}
