//! Frequency-domain interpretation of identification accuracy (5-49..5-64, (6-2)).
//!
//! # Equations
//! Relative transfer-function error of mode $i$ from independent 1σ parameter errors (5-50):
//! $$TF_{re}^2 = \frac{1}{(2\zeta_i)^2}\frac{\sigma_{\omega^2}^2}{\omega_i^4} + \frac{\sigma_{2\zeta\omega}^2}{(2\zeta_i\omega_i)^2} +
//! \frac{\sum_l\sigma_{b_l}^2}{|b_i|^2} + \frac{\sum_m\sigma_{c_m}^2}{|c_i|^2},$$
//! with $c_i = b_i$ counted twice in the ILAS case ((6-2): $2(\sigma_b/|b|)^2$). Since
//! $TF_{re}\propto T_{ID}^{-1/2}$, the time for $TF_{re} < \tau$ is $T_{ID}\,(TF_{re}/\tau)^2$.
//! Approximately (5-56..5-58) $TF_{re} \approx \sqrt{c/(\mathrm{SNR}_T T_{ID})}$ with
//! $c = 6 + n_i$ (ILAS) or $c = 4 + n_i + n_o + 2\rho^{-1}$ (non-ILAS), at most 9 (baseline,
//! $n_i = 3$), 7 (one axis) and 16 (advanced) (5-60).
//!
//! The bounds drawn over $\bar\sigma(G(j\omega))$ in Figs 5-8..5-13 (5-61..5-64), with the
//! Section 5 substitutions for rate/acceleration sensors and Test Signal 2:
//! $$\ell_a^\circ(\omega) = \sqrt{\frac{c\,R_0(\omega)}{U_0(\omega)\,\zeta\omega\,T_{ID}}},\qquad
//! \sqrt{R_0(\omega)/W_0(\omega)},\qquad \ell_r^\circ(\omega) = \sqrt{\frac{c\,W_0}{U_0\,\zeta\omega\,T_{ID}}}.$$
//! A mode peak above $\ell_a^\circ$ has $TF_{re} < 1$; above $\sqrt{R_0/W_0}$ its relative error
//! approaches the floor $\ell_r^\circ$.

use super::approx::ModeAccuracy;
use super::{NoiseSetup, ParamKind, Structure};
use serde::Serialize;

/// Relative transfer-function error (5-50) of one mode for one error source column
/// (`rel` errors at $T_{ID}$ of the accuracy record), given as a closure selecting R/W/T.
pub fn tf_relative_error(
    acc: &ModeAccuracy,
    structure: Structure,
    pick: impl Fn(&super::approx::BySource) -> f64,
) -> f64 {
    let mut s = 0.0;
    for p in &acc.params {
        let r = pick(&p.rel);
        s += match p.kind {
            ParamKind::Omega2 => (r / (2.0 * acc.zeta)).powi(2),
            ParamKind::TwoZetaOmega => r * r,
            ParamKind::B(_) if structure == Structure::Ilas => 2.0 * r * r,
            ParamKind::B(_) | ParamKind::C(_) => r * r,
            ParamKind::Cb => r * r,
        };
    }
    s.sqrt()
}

/// Identification time for $TF_{re} < \tau$ given $TF_{re}$ at `t_id_s`.
pub fn time_for(tf_re: f64, t_id_s: f64, tau: f64) -> f64 {
    t_id_s * (tf_re / tau).powi(2)
}

/// The coefficient $c$ of (5-58a) for a mode (non-ILAS uses its $\rho$).
pub fn coefficient(structure: Structure, n_in: usize, n_out: usize, rho: Option<f64>) -> f64 {
    match structure {
        Structure::Ilas | Structure::Siso => 6.0 + n_in as f64,
        Structure::NonIlas => 4.0 + (n_in + n_out) as f64 + 2.0 / rho.unwrap_or(1.0 / (n_in.max(n_out) as f64)),
    }
}

/// Bounds of Figs 5-8..5-13 on a frequency grid.
#[derive(Debug, Clone, Serialize)]
pub struct Bounds {
    /// $\ell_a^\circ(\omega)$ at the position level.
    pub l_a: Vec<f64>,
    /// $\sqrt{R_0(\omega)/W_0(\omega)}$.
    pub r_over_w: Vec<f64>,
    /// $\ell_r^\circ(\omega)$.
    pub l_r: Vec<f64>,
}

/// (5-61..5-64) on `omega` for a nominal damping `zeta0` and coefficient `c`.
pub fn bounds(setup: &NoiseSetup, zeta0: f64, c: f64, omega: &[f64]) -> Bounds {
    let mut l_a = Vec::with_capacity(omega.len());
    let mut r_over_w = Vec::with_capacity(omega.len());
    let mut l_r = Vec::with_capacity(omega.len());
    for &w in omega {
        let (u, r, wn) = (setup.u_eff(w), setup.r_eff(w), setup.w_eff(w));
        l_a.push((c * r / (u * zeta0 * w * setup.t_id_s)).sqrt());
        r_over_w.push(if wn > 0.0 { (r / wn).sqrt() } else { f64::INFINITY });
        l_r.push((c * wn / (u * zeta0 * w * setup.t_id_s)).sqrt());
    }
    Bounds { l_a, r_over_w, l_r }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::OutputKind;
    use crate::section3::TestSignal;

    #[test]
    fn floor_is_22_percent_at_1_rad_s_for_one_axis() {
        // Section 5: "The relative error ℓ_r in each case is limited to ~22% at ω = 1 r/s and
        // ~2.2% at ω = 100 r/s" (baseline, T_ID = 300 s, W0 = 0.01 U0, c = 7).
        let mut s = NoiseSetup::report(TestSignal::Ts1, OutputKind::Position);
        s.t_id_s = 300.0;
        let b = bounds(&s, 0.005, coefficient(Structure::Ilas, 1, 1, None), &[1.0, 100.0]);
        assert!((b.l_r[0] - 0.22).abs() < 0.005, "{}", b.l_r[0]);
        assert!((b.l_r[1] - 0.022).abs() < 0.0005, "{}", b.l_r[1]);
        // Independent of test signal (W ∝ U).
        let mut s2 = NoiseSetup::report(TestSignal::Ts2, OutputKind::Rate);
        s2.t_id_s = 300.0;
        let b2 = bounds(&s2, 0.005, 7.0, &[1.0, 100.0]);
        assert!((b2.l_r[0] - b.l_r[0]).abs() < 1e-12 && (b2.l_r[1] - b.l_r[1]).abs() < 1e-12);
        assert_eq!(coefficient(Structure::Ilas, 3, 3, None), 9.0);
        assert_eq!(coefficient(Structure::NonIlas, 3, 3, Some(1.0 / 3.0)), 16.0);
    }
}
