//! Closed-loop stability under identification error (5-69..5-79).
//!
//! # Equations
//! To first order the transfer-function error of the identified model is
//! $\Delta G(j\omega) = \sum_p \frac{\partial G}{\partial\alpha_p}(j\omega)\,\Delta\alpha_p$, which
//! for one mode is (5-69a) $g_i(\beta_i^T\Delta\alpha_i\,c_ib_i^T + c_i\Delta b_i^T + \Delta c_ib_i^T)$,
//! $g_i = 1/(-\omega^2 + j\omega\,2\zeta_i\omega_i + \omega_i^2)$, $\beta_i = -g_i[1\ \ j\omega]^T$. With the
//! parameter covariance $P$,
//! $$E[\Delta G^H\Delta G] = \sum_{p,q} P_{pq}\,\Big(\frac{\partial G}{\partial\alpha_p}\Big)^H\frac{\partial G}{\partial\alpha_q},\qquad
//! \bar\sigma_\text{rms}(\Delta G) = \lambda_{\max}^{1/2}\,E[\Delta G^H\Delta G]\quad(5\text{-}70, 5\text{-}71, 5\text{-}77)$$
//! (here with all cross-covariances, including those between modes that (5-77) neglects).
//! For a compensator $K(j\omega)$ the loop errors replace $\partial G$ by $K\,\partial G$ (additive)
//! or $(KG)^{-1}K\,\partial G$ (multiplicative), and stability of the true loop is verified by
//! $$\bar\sigma_\text{rms}(K\Delta G) < \underline\sigma(I + KG)\quad(5\text{-}79a),\qquad
//! \bar\sigma_\text{rms}((KG)^{-1}K\Delta G) < \underline\sigma(I + (KG)^{-1})\quad(5\text{-}79b)$$
//! for all $\omega$.

use super::exact::ParamId;
use super::{IdentError, ParamKind, Structure};
use crate::linalg::svd_small::singular_values;
use crate::model::ModalModel;
use faer::{Mat, c64};
use serde::Serialize;

/// $\partial G/\partial\alpha_p(j\omega)$ for the parameters `params` of `model` (each output
/// row multiplied by $(j\omega)^k$ for rate/acceleration sensors), n_out × n_in each.
pub fn sensitivities(model: &ModalModel, params: &[ParamId], omega: f64) -> Result<Vec<Mat<c64>>, IdentError> {
    let structure = Structure::of(model);
    let (no, ni) = (model.n_outputs(), model.n_inputs());
    let s = c64::new(0.0, omega);
    params
        .iter()
        .map(|p| {
            let m = model
                .mode(p.mode)
                .ok_or_else(|| IdentError::Mismatch(format!("mode {} not in model", p.mode)))?;
            let c: &[f64] = if structure == Structure::Ilas { &m.b } else { &m.c };
            let d = s * s + s * (2.0 * m.zeta * m.omega_rad_per_s) + m.omega_rad_per_s.powi(2);
            let g = c64::new(1.0, 0.0) / d;
            let res = |i: usize, j: usize| c[i] * m.b[j];
            let mut mat = match p.kind {
                ParamKind::Omega2 => Mat::from_fn(no, ni, |i, j| -(g * g) * res(i, j)),
                ParamKind::TwoZetaOmega => Mat::from_fn(no, ni, |i, j| -(g * g * s) * res(i, j)),
                ParamKind::B(l) => Mat::from_fn(no, ni, |i, j| {
                    let v = if structure == Structure::Ilas {
                        (if j == l { c[i] } else { 0.0 }) + (if i == l { m.b[j] } else { 0.0 })
                    } else if j == l {
                        c[i]
                    } else {
                        0.0
                    };
                    g * v
                }),
                ParamKind::C(k) => Mat::from_fn(no, ni, |i, j| if i == k { g * m.b[j] } else { c64::new(0.0, 0.0) }),
                ParamKind::Cb => Mat::from_fn(no, ni, |_, _| g),
            };
            // Rate/acceleration sensors see s·G, s²·G.
            for (i, out) in model.outputs.iter().enumerate() {
                let f = s.powu(out.kind.derivative_order());
                for j in 0..ni {
                    mat[(i, j)] *= f;
                }
            }
            Ok(mat)
        })
        .collect()
}

/// $\bar\sigma_\text{rms}$ of $\sum_p L\,\partial_pG\,\Delta\alpha_p$ for covariance `cov`, with an
/// optional left factor $L$ (n_l × n_out; `None` = identity).
pub fn rms_sigma(sens: &[Mat<c64>], cov: &Mat<f64>, left: Option<&Mat<c64>>) -> f64 {
    let n = sens.len();
    if n == 0 {
        return 0.0;
    }
    let ls: Vec<Mat<c64>> = match left {
        Some(l) => sens.iter().map(|s| l * s).collect(),
        None => sens.to_vec(),
    };
    let ni = ls[0].ncols();
    let mut e = Mat::<c64>::zeros(ni, ni);
    for p in 0..n {
        for q in 0..n {
            let w = cov[(p, q)];
            if w == 0.0 {
                continue;
            }
            let prod = ls[p].adjoint() * &ls[q];
            for i in 0..ni {
                for j in 0..ni {
                    e[(i, j)] += prod[(i, j)] * w;
                }
            }
        }
    }
    // Hermitian PSD: λ_max = σ_max.
    let flat: Vec<c64> = (0..ni * ni).map(|k| e[(k % ni, k / ni)]).collect();
    singular_values(&flat, ni, ni).first().copied().unwrap_or(0.0).sqrt()
}

/// One frequency of the stability tests.
#[derive(Debug, Clone, Serialize)]
pub struct StabilityPoint {
    /// ω (rad/s).
    pub omega_rad_per_s: f64,
    /// $\bar\sigma_\text{rms}(\Delta G)$.
    pub rms_dg: f64,
    /// $\bar\sigma_\text{rms}(K\Delta G)$.
    pub rms_k_dg: f64,
    /// $\underline\sigma(I + KG)$.
    pub min_i_kg: f64,
    /// $\bar\sigma_\text{rms}((KG)^{-1}K\Delta G)$ (NaN where $KG$ is singular).
    pub rms_mult: f64,
    /// $\underline\sigma(I + (KG)^{-1})$.
    pub min_i_kg_inv: f64,
    /// (5-79a) holds.
    pub additive_ok: bool,
    /// (5-79b) holds.
    pub multiplicative_ok: bool,
}

/// (5-79a,b) over `omega` for the compensator frequency response `k(ω)` (n_in × n_out).
pub fn stability_tests(
    model: &ModalModel,
    params: &[ParamId],
    cov: &Mat<f64>,
    k: &dyn Fn(f64) -> Mat<c64>,
    omega: &[f64],
) -> Result<Vec<StabilityPoint>, IdentError> {
    let (no, ni) = (model.n_outputs(), model.n_inputs());
    let resp = crate::freq::ModalResponse::new(model);
    let mut out = Vec::with_capacity(omega.len());
    for &w in omega {
        let sens = sensitivities(model, params, w)?;
        let kw = k(w);
        if kw.nrows() != ni || kw.ncols() != no {
            return Err(IdentError::Mismatch(format!(
                "K(jω) is {}×{}, expected {ni}×{no}",
                kw.nrows(),
                kw.ncols()
            )));
        }
        let gv = resp.eval(w);
        let g = Mat::<c64>::from_fn(no, ni, |i, j| gv[j * no + i]);
        let kg = &kw * &g;
        let ikg = Mat::<c64>::from_fn(ni, ni, |i, j| {
            kg[(i, j)] + if i == j { c64::new(1.0, 0.0) } else { c64::new(0.0, 0.0) }
        });
        let min_sv = |m: &Mat<c64>| {
            let n = m.nrows();
            let flat: Vec<c64> = (0..n * m.ncols()).map(|q| m[(q % n, q / n)]).collect();
            singular_values(&flat, n, m.ncols()).last().copied().unwrap_or(0.0)
        };
        let rms_dg = rms_sigma(&sens, cov, None);
        let rms_k_dg = rms_sigma(&sens, cov, Some(&kw));
        let min_i_kg = min_sv(&ikg);
        let inv = faer::linalg::solvers::DenseSolveCore::inverse(&kg.partial_piv_lu());
        let (rms_mult, min_i_kg_inv) = if inv.norm_max().is_finite() && min_sv(&kg) > 0.0 {
            let left = &inv * &kw;
            let iinv = Mat::<c64>::from_fn(ni, ni, |i, j| {
                inv[(i, j)] + if i == j { c64::new(1.0, 0.0) } else { c64::new(0.0, 0.0) }
            });
            (rms_sigma(&sens, cov, Some(&left)), min_sv(&iinv))
        } else {
            (f64::NAN, f64::NAN)
        };
        out.push(StabilityPoint {
            omega_rad_per_s: w,
            rms_dg,
            rms_k_dg,
            min_i_kg,
            rms_mult,
            min_i_kg_inv,
            additive_ok: rms_k_dg < min_i_kg,
            multiplicative_ok: rms_mult < min_i_kg_inv,
        });
    }
    Ok(out)
}
