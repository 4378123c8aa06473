//! Discretisation of continuous systems: zero-order hold (4-5a,b), exact process-noise
//! covariance (Van Loan 1978), and the report's small-sample-time approximations
//! (4-5c..e), (5-9).
//!
//! # Exact forms
//! With sample interval $T$:
//! $$\begin{bmatrix}A & B\\ 0 & I\end{bmatrix} = \exp\left(\begin{bmatrix}F & G\\ 0 & 0\end{bmatrix}T\right),$$
//! i.e. $A = e^{FT}$, $B = \int_0^T e^{Fs}\,ds\,G$ — computed without inverting $F$, so
//! rigid-body modes (singular $F$) are handled exactly. The discrete covariance of
//! continuous white noise with intensity $W_c$ entering as $G_w w$ is
//! $Q_d = \int_0^T e^{Fs} G_w W_c G_w^\mathsf{T} e^{F^\mathsf{T}s}\,ds$, from
//! $\exp\left(\begin{bmatrix}-F & G_wW_cG_w^\mathsf{T}\\ 0 & F^\mathsf{T}\end{bmatrix}T\right)
//! = \begin{bmatrix}\cdot & \Phi^{-1}Q_d\\ 0 & \Phi^\mathsf{T}\end{bmatrix}$, $Q_d = \Phi\,(\Phi^{-1}Q_d)$.
//!
//! # Report approximations (ACOSS-16 (4-5), (5-9))
//! For $|\omega_i T| \ll 1$: $A \approx I + FT$, $B \approx GT$, and white-noise
//! intensities become discrete variances $W_d = W/T$, $R_d = R/T$, $U_d = U/T$. With
//! these, $B W_d B^\mathsf{T} \approx G W G^\mathsf{T} T \approx Q_d$ to first order in $T$.

use crate::linalg::error::{LinalgError, check_finite, check_shape, check_square};
use crate::linalg::expm::expm;
use faer::Mat;

/// Which discretisation to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Discretization {
    /// Zero-order hold and Van Loan's exact noise integral.
    Exact,
    /// The report's first-order forms (4-5a..e): $I + FT$, $GT$, intensities $/T$.
    SmallT,
}

fn check_t(t: f64) -> Result<(), LinalgError> {
    if !(t.is_finite() && t > 0.0) {
        return Err(LinalgError::Shape {
            arg: "T",
            expected: "a finite sample interval > 0".into(),
            got: format!("{t}"),
        });
    }
    Ok(())
}

/// Zero-order-hold discretisation: $(A, B) = (e^{FT}, \int_0^T e^{Fs}ds\,G)$.
pub fn zoh(f: &Mat<f64>, g: &Mat<f64>, t: f64) -> Result<(Mat<f64>, Mat<f64>), LinalgError> {
    check_square("F", f)?;
    let n = f.nrows();
    check_shape("G", g, n, g.ncols(), "rows of G = order of F")?;
    check_finite("F", f)?;
    check_finite("G", g)?;
    check_t(t)?;
    let m = g.ncols();
    let mut big = Mat::<f64>::zeros(n + m, n + m);
    for j in 0..n {
        for i in 0..n {
            big[(i, j)] = f[(i, j)] * t;
        }
    }
    for j in 0..m {
        for i in 0..n {
            big[(i, n + j)] = g[(i, j)] * t;
        }
    }
    let e = expm(&big)?;
    let a = Mat::from_fn(n, n, |i, j| e[(i, j)]);
    let b = Mat::from_fn(n, m, |i, j| e[(i, n + j)]);
    Ok((a, b))
}

/// Exact ZOH of one mode $\ddot q + 2\zeta\omega\dot q + \omega^2 q = f$ (state $(q, \dot q)$,
/// unit input): the rows of $\Phi = e^{FT}$ and the column $\Gamma = \int_0^T e^{Fs}ds\,e_2$,
/// through [`zoh`] (so $\omega = 0$, a rigid-body mode, needs no special case).
pub fn mode_zoh(omega: f64, zeta: f64, t: f64) -> Result<([[f64; 2]; 2], [f64; 2]), LinalgError> {
    let f = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-omega * omega, -2.0 * zeta * omega]][i][j]);
    let g = Mat::from_fn(2, 1, |i, _| if i == 1 { 1.0 } else { 0.0 });
    let (a, b) = zoh(&f, &g, t)?;
    Ok(([[a[(0, 0)], a[(0, 1)]], [a[(1, 0)], a[(1, 1)]]], [b[(0, 0)], b[(1, 0)]]))
}

/// Van Loan's exact discrete covariance $Q_d$ of continuous white noise with
/// (state-level) intensity $Q_c = G_w W_c G_w^\mathsf{T}$ over one sample interval.
pub fn van_loan(f: &Mat<f64>, qc: &Mat<f64>, t: f64) -> Result<Mat<f64>, LinalgError> {
    check_square("F", f)?;
    let n = f.nrows();
    check_shape("Qc", qc, n, n, "same as F")?;
    check_finite("F", f)?;
    check_finite("Qc", qc)?;
    check_t(t)?;
    let mut big = Mat::<f64>::zeros(2 * n, 2 * n);
    for j in 0..n {
        for i in 0..n {
            big[(i, j)] = -f[(i, j)] * t;
            big[(i, n + j)] = qc[(i, j)] * t;
            big[(n + i, n + j)] = f[(j, i)] * t;
        }
    }
    let e = expm(&big)?;
    let phi = Mat::from_fn(n, n, |i, j| e[(n + j, n + i)]); // (E22)ᵀ = e^{FT}
    let e12 = Mat::from_fn(n, n, |i, j| e[(i, n + j)]);
    let qd = &phi * &e12;
    Ok(Mat::from_fn(n, n, |i, j| 0.5 * (qd[(i, j)] + qd[(j, i)])))
}

/// The report's small-T forms (4-5a,b): $(I + FT,\ GT)$.
pub fn small_t(f: &Mat<f64>, g: &Mat<f64>, t: f64) -> Result<(Mat<f64>, Mat<f64>), LinalgError> {
    check_square("F", f)?;
    let n = f.nrows();
    check_shape("G", g, n, g.ncols(), "rows of G = order of F")?;
    check_t(t)?;
    Ok((Mat::<f64>::identity(n, n) + f * t, g * t))
}

/// (4-5c..e): a white-noise intensity $W$ (per Hz) as the variance of its sampled
/// equivalent, $W/T$.
pub fn intensity_to_variance(w: &Mat<f64>, t: f64) -> Result<Mat<f64>, LinalgError> {
    check_t(t)?;
    Ok(w * (1.0 / t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::Solve;

    fn m(rows: &[&[f64]]) -> Mat<f64> {
        Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
    }

    #[test]
    fn double_integrator_zoh() {
        // F = [0 1; 0 0], G = [0; 1]: A = [1 T; 0 1], B = [T²/2; T] (F singular).
        let t = 0.37;
        let (a, b) = zoh(&m(&[&[0.0, 1.0], &[0.0, 0.0]]), &m(&[&[0.0], &[1.0]]), t).unwrap();
        assert!((&a - &m(&[&[1.0, t], &[0.0, 1.0]])).norm_max() < 1e-15);
        assert!((&b - &m(&[&[t * t / 2.0], &[t]])).norm_max() < 1e-15);
        // Van Loan: Q_d = [T³/3 T²/2; T²/2 T] for unit intensity on the velocity.
        let qd = van_loan(&m(&[&[0.0, 1.0], &[0.0, 0.0]]), &m(&[&[0.0, 0.0], &[0.0, 1.0]]), t).unwrap();
        let want = m(&[&[t.powi(3) / 3.0, t * t / 2.0], &[t * t / 2.0, t]]);
        assert!((&qd - &want).norm_max() < 1e-15);
    }

    #[test]
    fn oscillator_zoh_closed_form() {
        // ẍ + 2ζω ẋ + ω² x = u: A = e^{FT} in closed form with ω_d = ω√(1−ζ²),
        // B = F⁻¹(A − I)G (F nonsingular here), checked to 1e-13.
        let (w, z, t) = (3.0f64, 0.05f64, 0.2f64);
        let f = m(&[&[0.0, 1.0], &[-w * w, -2.0 * z * w]]);
        let g = m(&[&[0.0], &[1.0]]);
        let (a, b) = zoh(&f, &g, t).unwrap();
        let wd = w * (1.0 - z * z).sqrt();
        let s = z * w;
        let e = (-s * t).exp();
        let (c, sn) = ((wd * t).cos(), (wd * t).sin());
        let want = m(&[
            &[e * (c + s / wd * sn), e * sn / wd],
            &[-e * w * w / wd * sn, e * (c - s / wd * sn)],
        ]);
        assert!((&a - &want).norm_max() < 1e-13, "{a:?}");
        let finv = f.partial_piv_lu().solve(Mat::<f64>::identity(2, 2));
        let bwant = finv * (&a - Mat::<f64>::identity(2, 2)) * &g;
        assert!((&b - &bwant).norm_max() < 1e-13);
        // Small-T forms agree to first order: ‖A − (I + FT)‖ = O(T²).
        let (a1, b1) = small_t(&f, &g, t).unwrap();
        assert!((&a - &a1).norm_max() < (w * w * t).powi(2));
        assert!((&b - &b1).norm_max() < w * w * t * t);
    }

    #[test]
    fn bad_sample_time() {
        let f = Mat::<f64>::identity(2, 2);
        let g = Mat::<f64>::zeros(2, 1);
        assert!(matches!(zoh(&f, &g, 0.0), Err(LinalgError::Shape { arg: "T", .. })));
        assert!(matches!(
            zoh(&f, &Mat::zeros(3, 1), 0.1),
            Err(LinalgError::Shape { arg: "G", .. })
        ));
    }
}
