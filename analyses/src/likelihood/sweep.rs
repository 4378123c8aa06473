//! Sweeps of $I^*$ over one mode's frequency and damping (Figs 4-4..4-6), local minima,
//! their Newton–Raphson refinement, biases and predicted errors.
//!
//! # Method
//! The grid is evaluated in parallel (rayon, one task per frequency row) with the fast
//! path of [`super::expected`]. Grid points lower than their eight neighbours are local
//! minima; each is refined by Newton–Raphson on $(\ln\omega, \ln\zeta)$ with central
//! finite-difference gradient and Hessian (steps $10^{-5}$ and $10^{-4}$ in the log
//! coordinates: $I^*$ varies by $\sim10^{-8}$–$10^{-3}$ over them while its rounding is
//! $\sim10^{-15}$), with backtracking. The curvature at the minimum gives the predicted
//! stochastic errors $\mathrm{Cov} = [\nabla^2I^*]^{-1}/(N+1)$ with $(N+1)T = T_{ID}$ (4-15a)′.

use super::LikelihoodError;
use super::expected::KalmanLikelihood;
use crate::model::ModalModel;
use rayon::prelude::*;
use serde::Serialize;

/// An $I^*$ grid over $(\omega, \zeta)$ of one identification-model mode.
#[derive(Debug, Clone, Serialize)]
pub struct Surface {
    /// Swept mode.
    pub mode: u32,
    /// Frequencies (rad/s).
    pub omega: Vec<f64>,
    /// Damping ratios.
    pub zeta: Vec<f64>,
    /// $I^*$ at `(omega[i], zeta[j])`: `i_star[i][j]`.
    pub i_star: Vec<Vec<f64>>,
}

impl Surface {
    /// Smallest value and its grid indices.
    pub fn grid_min(&self) -> (f64, usize, usize) {
        let mut best = (f64::INFINITY, 0, 0);
        for (i, row) in self.i_star.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                if v < best.0 {
                    best = (v, i, j);
                }
            }
        }
        best
    }

    /// Grid points strictly below all their (up to eight) neighbours, by increasing $I^*$.
    pub fn local_minima(&self) -> Vec<(usize, usize)> {
        let (ni, nj) = (self.omega.len(), self.zeta.len());
        let mut out = Vec::new();
        for i in 0..ni {
            for j in 0..nj {
                let v = self.i_star[i][j];
                let mut is_min = v.is_finite();
                for di in -1i64..=1 {
                    for dj in -1i64..=1 {
                        if di == 0 && dj == 0 {
                            continue;
                        }
                        let (a, b) = (i as i64 + di, j as i64 + dj);
                        if a < 0 || b < 0 || a >= ni as i64 || b >= nj as i64 {
                            continue;
                        }
                        if self.i_star[a as usize][b as usize] <= v {
                            is_min = false;
                        }
                    }
                }
                if is_min {
                    out.push((i, j));
                }
            }
        }
        out.sort_by(|a, b| self.i_star[a.0][a.1].total_cmp(&self.i_star[b.0][b.1]));
        out
    }
}

/// A dip of $I^*$ along ω at one fixed ζ (a 1-D local minimum of a grid row).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Dip {
    /// Frequency of the dip (rad/s): the grid point refined by a parabola through it and its
    /// two neighbours in ln ω.
    pub omega_rad_per_s: f64,
    /// $I^*$ at the grid point.
    pub i_star: f64,
    /// Prominence: how far the dip lies below the lower of the two maxima that bound it
    /// (per sample).
    pub prominence: f64,
}

impl Surface {
    /// The dips of $I^*$ along ω at the grid damping `zeta[j]`, in increasing ω, with
    /// prominence above `min_prominence` (use it to discard rounding-level wiggles).
    ///
    /// This is the view of the remark after Fig. 4-4: "a broader sweep in frequency reveals
    /// that local minima occur at frequencies near several of the modes of the truth model".
    pub fn frequency_dips(&self, j: usize, min_prominence: f64) -> Vec<Dip> {
        let v: Vec<f64> = self.i_star.iter().map(|r| r[j]).collect();
        let n = v.len();
        let mut out = Vec::new();
        for k in 1..n.saturating_sub(1) {
            if !(v[k] < v[k - 1] && v[k] < v[k + 1]) {
                continue;
            }
            let climb = |step: i64| {
                let mut i = k as i64;
                while i + step >= 0 && ((i + step) as usize) < n && v[(i + step) as usize] >= v[i as usize] {
                    i += step;
                }
                v[i as usize]
            };
            let prominence = climb(-1).min(climb(1)) - v[k];
            if prominence <= min_prominence {
                continue;
            }
            let (x0, x1, x2) = (self.omega[k - 1].ln(), self.omega[k].ln(), self.omega[k + 1].ln());
            let (f0, f1, f2) = (v[k - 1], v[k], v[k + 1]);
            // Vertex of the parabola through the three points.
            let num = (x1 - x0).powi(2) * (f1 - f2) - (x1 - x2).powi(2) * (f1 - f0);
            let den = (x1 - x0) * (f1 - f2) - (x1 - x2) * (f1 - f0);
            let x = if den != 0.0 {
                (x1 - 0.5 * num / den).clamp(x0, x2)
            } else {
                x1
            };
            out.push(Dip {
                omega_rad_per_s: x.exp(),
                i_star: f1,
                prominence,
            });
        }
        out
    }
}

/// Coupling of every truth mode with the identified mode `id` through the fixed influence
/// coefficients: $\kappa_j = (b_k\cdot b_j)(c_k\cdot c_j)/(|b_k|^2|c_k|^2)$, the projection of
/// mode j's residue $c_jb_j^T$ on the model's $c_kb_k^T$ (Frobenius inner product over
/// $\|c_kb_k^T\|^2$). $\kappa_k = 1$; $\kappa_j \approx 0$ where the influence coefficients
/// are nearly orthogonal, the case in which the report found no local minima.
pub fn coupling(truth: &ModalModel, id: u32) -> Result<Vec<(u32, f64)>, LikelihoodError> {
    let k = truth
        .mode(id)
        .ok_or_else(|| LikelihoodError::InvalidModel(format!("the truth model has no mode {id}")))?;
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let ck = |m: &crate::model::Mode| if truth.ilas { m.b.clone() } else { m.c.clone() };
    let (bk, ckv) = (k.b.clone(), ck(k));
    let norm = dot(&bk, &bk) * dot(&ckv, &ckv);
    if norm <= 0.0 || !norm.is_finite() {
        return Err(LikelihoodError::InvalidModel(format!(
            "mode {id} has zero influence coefficients"
        )));
    }
    Ok(truth
        .modes
        .iter()
        .map(|m| (m.id, dot(&bk, &m.b) * dot(&ckv, &ck(m)) / norm))
        .collect())
}

/// The identification model with mode `id` set to (ω, ζ).
pub fn with_mode(model: &ModalModel, id: u32, omega: f64, zeta: f64) -> ModalModel {
    let mut m = model.clone();
    for mode in &mut m.modes {
        if mode.id == id {
            mode.omega_rad_per_s = omega;
            mode.zeta = zeta;
        }
    }
    m
}

/// Evaluates $I^*$ on the grid `omega × zeta` for mode `id` of `model`; `progress(k)` is
/// called after each of the `omega.len()` rows (from any thread).
pub fn sweep(
    lik: &KalmanLikelihood,
    model: &ModalModel,
    id: u32,
    omega: &[f64],
    zeta: &[f64],
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Surface, LikelihoodError> {
    if model.mode(id).is_none() {
        return Err(LikelihoodError::InvalidModel(format!(
            "the identification model has no mode {id}"
        )));
    }
    let done = std::sync::atomic::AtomicUsize::new(0);
    let rows: Vec<Result<Vec<f64>, LikelihoodError>> = omega
        .par_iter()
        .map(|&w| {
            let row = zeta
                .iter()
                .map(|&z| lik.evaluate(&with_mode(model, id, w, z)).map(|e| e.i_star))
                .collect();
            progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
            row
        })
        .collect();
    let i_star = rows.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(Surface {
        mode: id,
        omega: omega.to_vec(),
        zeta: zeta.to_vec(),
        i_star,
    })
}

/// Value, gradient and Hessian of a function of two variables.
type Taylor2 = (f64, [f64; 2], [[f64; 2]; 2]);

/// A refined local minimum.
#[derive(Debug, Clone, Serialize)]
pub struct Minimum {
    /// ω at the minimum (rad/s).
    pub omega_rad_per_s: f64,
    /// ζ at the minimum.
    pub zeta: f64,
    /// $I^*$ there.
    pub i_star: f64,
    /// 100 (ω̂ − ω*)/ω* against the truth mode nearest in frequency.
    pub bias_omega_pct: f64,
    /// 100 (ζ̂ − ζ*)/ζ*.
    pub bias_zeta_pct: f64,
    /// The truth mode compared with.
    pub truth_mode: u32,
    /// Predicted 1σ errors after $T_{ID}$ from the curvature: (σ_ω, σ_ζ).
    pub sigma_omega_rad_per_s: f64,
    /// See `sigma_omega_rad_per_s`.
    pub sigma_zeta: f64,
    /// Newton–Raphson iterations.
    pub iterations: usize,
}

/// Refines a minimum from `(omega0, zeta0)` and compares it with the nearest truth mode.
pub fn refine(
    lik: &KalmanLikelihood,
    model: &ModalModel,
    truth: &ModalModel,
    id: u32,
    omega0: f64,
    zeta0: f64,
) -> Result<Minimum, LikelihoodError> {
    let f = |x: [f64; 2]| {
        lik.evaluate(&with_mode(model, id, x[0].exp(), x[1].exp()))
            .map(|e| e.i_star)
    };
    let h = [1e-5, 1e-4];
    let derivs = |x: [f64; 2]| -> Result<Taylor2, LikelihoodError> {
        let f0 = f(x)?;
        let mut g = [0.0; 2];
        let mut hh = [[0.0; 2]; 2];
        for k in 0..2 {
            let mut xp = x;
            let mut xm = x;
            xp[k] += h[k];
            xm[k] -= h[k];
            let (fp, fm) = (f(xp)?, f(xm)?);
            g[k] = (fp - fm) / (2.0 * h[k]);
            hh[k][k] = (fp - 2.0 * f0 + fm) / (h[k] * h[k]);
        }
        let mut pp = x;
        let mut pm = x;
        let mut mp = x;
        let mut mm = x;
        pp[0] += h[0];
        pp[1] += h[1];
        pm[0] += h[0];
        pm[1] -= h[1];
        mp[0] -= h[0];
        mp[1] += h[1];
        mm[0] -= h[0];
        mm[1] -= h[1];
        let cross = (f(pp)? - f(pm)? - f(mp)? + f(mm)?) / (4.0 * h[0] * h[1]);
        hh[0][1] = cross;
        hh[1][0] = cross;
        Ok((f0, g, hh))
    };
    let mut x = [omega0.ln(), zeta0.ln()];
    let mut iterations = 0;
    let mut stalls = 0;
    let mut last = derivs(x)?;
    for it in 0..60 {
        iterations = it + 1;
        let (f0, g, hh) = last;
        let det = hh[0][0] * hh[1][1] - hh[0][1] * hh[1][0];
        // Newton step if the Hessian is positive definite, else a scaled gradient step.
        let step = if hh[0][0] > 0.0 && det > 0.0 {
            [
                -(hh[1][1] * g[0] - hh[0][1] * g[1]) / det,
                -(-hh[1][0] * g[0] + hh[0][0] * g[1]) / det,
            ]
        } else {
            [
                -g[0] / hh[0][0].abs().max(1e-300) * 0.1,
                -g[1] / hh[1][1].abs().max(1e-300) * 0.1,
            ]
        };
        let size = step[0].abs().max(step[1].abs());
        if size < 1e-10 {
            break;
        }
        // Backtracking (I* must not increase), steps capped at 10 % in log coordinates. At
        // the rounding floor of I* the FD gradient is noise and steps are accepted with no
        // decrease: three such steps in a row end the iteration.
        let cap = (0.1 / size).min(1.0);
        let mut t = cap;
        let mut moved = None;
        for _ in 0..40 {
            let trial = [x[0] + t * step[0], x[1] + t * step[1]];
            let ft = f(trial)?;
            if ft <= f0 {
                x = trial;
                moved = Some(ft);
                break;
            }
            t *= 0.5;
        }
        match moved {
            None => break,
            Some(ft) if ft == f0 => {
                stalls += 1;
                if stalls >= 3 {
                    break;
                }
            }
            Some(_) => stalls = 0,
        }
        last = derivs(x)?;
    }
    let (f0, _, hh) = last;
    let (w, z) = (x[0].exp(), x[1].exp());
    // Hessian in (ω, ζ): ∂²f/∂ω² = (f_uu − f_u)/ω² with u = ln ω; the gradient term vanishes
    // at the minimum, so H_ωω = f_uu/ω², H_ωζ = f_uv/(ωζ), H_ζζ = f_vv/ζ².
    let hw = [
        [hh[0][0] / (w * w), hh[0][1] / (w * z)],
        [hh[1][0] / (w * z), hh[1][1] / (z * z)],
    ];
    let det = hw[0][0] * hw[1][1] - hw[0][1] * hw[1][0];
    let samples = lik.setup().t_id_s / lik.setup().sample_time_s;
    let (sw, sz) = if det > 0.0 && hw[0][0] > 0.0 {
        ((hw[1][1] / det / samples).sqrt(), (hw[0][0] / det / samples).sqrt())
    } else {
        (f64::NAN, f64::NAN)
    };
    let nearest = truth
        .modes
        .iter()
        .min_by(|a, b| (a.omega_rad_per_s - w).abs().total_cmp(&(b.omega_rad_per_s - w).abs()))
        .ok_or_else(|| LikelihoodError::InvalidModel("truth has no modes".into()))?;
    Ok(Minimum {
        omega_rad_per_s: w,
        zeta: z,
        i_star: f0,
        bias_omega_pct: 100.0 * (w - nearest.omega_rad_per_s) / nearest.omega_rad_per_s,
        bias_zeta_pct: 100.0 * (z - nearest.zeta) / nearest.zeta,
        truth_mode: nearest.id,
        sigma_omega_rad_per_s: sw,
        sigma_zeta: sz,
        iterations,
    })
}

/// Refines the grid's local minima (at most `max` of them, lowest first) and orders the
/// result with the minimum nearest to `(omega_t, zeta_t)` first.
///
/// A refinement that leaves the swept frequency range, or the damping range widened by a
/// factor 2 each way, is dropped: such grid minima sit on the edge of a valley that runs out of
/// the grid (typically towards large ζ on a plateau far from every truth mode) and have no
/// minimum the sweep can vouch for.
pub fn minima(
    lik: &KalmanLikelihood,
    model: &ModalModel,
    truth: &ModalModel,
    surface: &Surface,
    omega_t: f64,
    zeta_t: f64,
    max: usize,
) -> Result<Vec<Minimum>, LikelihoodError> {
    let mut found: Vec<Minimum> = Vec::new();
    for (i, j) in surface.local_minima().into_iter().take(max) {
        let m = refine(lik, model, truth, surface.mode, surface.omega[i], surface.zeta[j])?;
        let (w_lo, w_hi) = (surface.omega[0], surface.omega[surface.omega.len() - 1]);
        let (z_lo, z_hi) = (surface.zeta[0], surface.zeta[surface.zeta.len() - 1]);
        if m.omega_rad_per_s < w_lo || m.omega_rad_per_s > w_hi || m.zeta < 0.5 * z_lo || m.zeta > 2.0 * z_hi {
            continue;
        }
        // Several grid minima can refine to the same point.
        if !found
            .iter()
            .any(|f| (f.omega_rad_per_s / m.omega_rad_per_s - 1.0).abs() < 1e-6 && (f.zeta / m.zeta - 1.0).abs() < 1e-4)
        {
            found.push(m);
        }
    }
    let d = |m: &Minimum| ((m.omega_rad_per_s / omega_t).ln().powi(2) + (m.zeta / zeta_t).ln().powi(2)).sqrt();
    found.sort_by(|a, b| d(a).total_cmp(&d(b)));
    Ok(found)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic row: gently sloping background with two Gaussian dips in ln ω (depths 1e-3
    /// and 1e-6, width 0.01) and rounding-level wiggles (1e-13) that must not count.
    #[test]
    fn frequency_dips_find_prominent_dips_only() {
        let omega: Vec<f64> = (0..2001).map(|k| 1.0 * 100f64.powf(k as f64 / 2000.0)).collect();
        let row = |w: f64| {
            let g = |c: f64, d: f64| d * (-((w / c).ln() / 0.01).powi(2)).exp();
            -1e-5 * w.ln() - g(3.0, 1e-3) - g(30.0, 1e-6) + 1e-13 * (w * 1e4).sin()
        };
        let s = Surface {
            mode: 1,
            omega: omega.clone(),
            zeta: vec![0.01],
            i_star: omega.iter().map(|&w| vec![row(w)]).collect(),
        };
        let dips = s.frequency_dips(0, 1e-9);
        assert_eq!(dips.len(), 2, "{dips:?}");
        // Parabolic vertex: within a tenth of the grid step (0.23 % in ω) of the minimum. The
        // slope moves the shallow dip's minimum by slope·σ²/(2·depth) = 5e-4 in ln ω.
        assert!((dips[0].omega_rad_per_s / 3.0 - 1.0).abs() < 2.3e-4, "{dips:?}");
        assert!(
            ((dips[1].omega_rad_per_s / 30.0).ln() - 5e-4).abs() < 2.3e-4,
            "{dips:?}"
        );
        // Prominence: the depth less the background's drop over the few half-widths the walk
        // climbs (slope 1e-5 per unit ln ω over ≈ 2σ = 0.02: 2e-7): within 1 % for the deep
        // dip, within (0.7e-6, 1e-6) for the shallow one.
        assert!((dips[0].prominence / 1e-3 - 1.0).abs() < 0.01, "{dips:?}");
        assert!(dips[1].prominence > 0.7e-6 && dips[1].prominence < 1e-6, "{dips:?}");
    }

    #[test]
    fn coupling_is_one_for_itself_and_zero_for_orthogonal_coefficients() {
        let text = "name = \"k\"\n[[inputs]]\nname = \"u1\"\nunit = \"N\"\n[[inputs]]\nname = \"u2\"\nunit = \"N\"\n\
            [[outputs]]\nname = \"y1\"\nunit = \"m\"\nkind = \"position\"\n[[outputs]]\nname = \"y2\"\nunit = \"m\"\nkind = \"position\"\n\
            [[modes]]\nid = 1\nomega_rad_per_s = 1.0\nzeta = 0.01\nb = [2.0, 0.0]\nc = [1.0, 1.0]\n\
            [[modes]]\nid = 2\nomega_rad_per_s = 2.0\nzeta = 0.01\nb = [0.0, 3.0]\nc = [1.0, 1.0]\n\
            [[modes]]\nid = 3\nomega_rad_per_s = 3.0\nzeta = 0.01\nb = [1.0, 5.0]\nc = [1.0, -3.0]\n";
        let m = ModalModel::from_toml_str(text).unwrap();
        let k = coupling(&m, 1).unwrap();
        assert_eq!(k[0], (1, 1.0));
        assert_eq!(k[1], (2, 0.0));
        // (b₁·b₃)(c₁·c₃)/(|b₁|²|c₁|²) = (2)(−2)/(4·2) = −0.5.
        assert!((k[2].1 + 0.5).abs() < 1e-15);
        assert!(coupling(&m, 7).is_err());
    }
}
