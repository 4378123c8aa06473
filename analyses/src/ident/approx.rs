//! Approximate (one-mode-at-a-time) identification accuracy: Tables 5-4a and 5-4b.
//!
//! # Purpose
//! For lightly damped, well separated modes ((5-39), (5-40)) the Hessian of the expected
//! likelihood is block diagonal, one block per mode (Figs 5-6a, 5-6b); inverting each block
//! gives each parameter's stochastic error after an identification time $T_{ID}$.
//!
//! # Equations
//! With $U = U_0I$, $R = R_0I$, $W = W_0I$ and
//! $$\mathrm{SNR}_R = \frac{|c_i|^2|b_i|^2}{4\zeta_i\omega_i^3}\frac{U_0}{R_0},\qquad
//! \mathrm{SNR}_W = \zeta_i\omega_i\frac{U_0}{W_0},\qquad
//! \mathrm{SNR}_T^{-1} = \mathrm{SNR}_R^{-1} + \mathrm{SNR}_W^{-1}\quad(5\text{-}44..5\text{-}48)$$
//! the error variances are $\sigma^2 = v/(\mathrm{SNR}\,T_{ID})$ with
//!
//! | parameter | $v$ (ILAS, Table 5-4a) | $v$ (non-ILAS, Table 5-4b) |
//! |---|---|---|
//! | $\omega_i^2$ | $8\zeta_i^2\omega_i^4$ | $8\zeta_i^2\omega_i^4$ |
//! | $2\zeta_i\omega_i$ | $16\zeta_i^2\omega_i^2(1+2\zeta_i^2)$ | same |
//! | $b_{il}$ | $\tfrac12(\lvert b_i\rvert^2 + 4\zeta_i^2 b_{il}^2)$ | $\lvert b_i\rvert^2 + [\rho^{-1} + (1-\delta)4\zeta_i^2]\,b_{il}^2$ |
//! | $c_{im}$ | — | $\lvert c_i\rvert^2 + [\rho^{-1} + (1+\delta)4\zeta_i^2]\,c_{im}^2$ |
//! | $c_ib_i$ (SISO) | $2(c_ib_i)^2(1+4\zeta_i^2)$ | |
//!
//! where the eliminated element ($b_{iL}$, $\delta = +1$, or $c_{iM}$, $\delta = -1$) has
//! zero error and is chosen to maximise $\rho = \max\{b_{iL}^2/|b_i|^2, c_{iM}^2/|c_i|^2\}$
//! (5-41); the scaled lower block then has condition number
//! $K = (1+\sqrt{1-\rho})/(1-\sqrt{1-\rho})$ (5-42).
//!
//! The printed non-ILAS $b$, $c$ rows of Table 5-4b are garbled in the OCR. The formulas
//! above were derived by inverting the one-mode Hessian of Fig. 5-6b symbolically (its
//! entries are the exact $H_2$ inner products $\lVert 1/D^2\rVert^2 = (1+4\zeta^2)/(32\zeta^3\omega^7)$,
//! $\lVert s/D^2\rVert^2 = 1/(32\zeta^3\omega^5)$, $\langle 1/D^2, 1/D\rangle = 1/(8\zeta\omega^5)$,
//! $\langle s/D^2,1/D\rangle = 1/(16\zeta^2\omega^4)$, $\lVert 1/D\rVert^2 = 1/(4\zeta\omega^3)$,
//! $D = s^2+2\zeta\omega s+\omega^2$), which also reproduces Table 5-4a exactly; they match
//! Table 6-3 (tests in `tests/identifiability_tables.rs`). They are exact for one mode with
//! position output and Test Signal 1; rate/acceleration outputs and Test Signal 2 use the
//! per-mode substitutions of [`NoiseSetup`](super::NoiseSetup).
//!
//! The relative error of $b_{il}$ ($c_{im}$) is normalised by $|b_i|$ ($|c_i|$), as in
//! Table 5-4a and Section 6, to avoid division by a near-zero element.
//!
//! # Errors
//! [`IdentError::InvalidOption`] for a bad setup, [`IdentError::InvalidMode`] for a mode
//! with $\zeta\omega \le 0$ or $|b| = 0$ / $|c| = 0$.

use super::{IdentError, NoiseSetup, ParamKind, Structure, require_identifiable};
use crate::model::{ModalModel, Mode};
use serde::Serialize;

/// Errors of one parameter for the three sources.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BySource {
    /// Measurement noise.
    pub r: f64,
    /// Process noise.
    pub w: f64,
    /// Total (root-sum-square).
    pub t: f64,
}

impl BySource {
    /// The value for a source.
    pub fn get(&self, s: super::Source) -> f64 {
        match s {
            super::Source::R => self.r,
            super::Source::W => self.w,
            super::Source::T => self.t,
        }
    }
}

/// Stochastic error of one parameter (1σ).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamError {
    /// Parameter.
    pub kind: ParamKind,
    /// Nominal (truth) value.
    pub nominal: f64,
    /// Normaliser of the relative error: $\omega^2$, $2\zeta\omega$, $|b|$, $|c|$ or $|cb|$.
    pub normaliser: f64,
    /// Whether this element was eliminated (fixed) — its errors are zero.
    pub eliminated: bool,
    /// Absolute 1σ errors.
    pub abs: BySource,
    /// Relative 1σ errors (abs / normaliser).
    pub rel: BySource,
}

/// The redundant element eliminated in the non-ILAS case (5-41).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Elimination {
    /// Which element is fixed at its nominal value.
    pub kind: ParamKind,
    /// $\rho$ of (5-41).
    pub rho: f64,
    /// $\delta = +1$ ($b$ element) or $-1$ ($c$ element).
    pub delta: i8,
    /// Condition number (5-42) of the scaled lower Hessian block.
    pub condition: f64,
}

/// One mode's approximate accuracy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeAccuracy {
    /// Mode id.
    pub mode: u32,
    /// $\omega_i$ (rad/s).
    pub omega_rad_per_s: f64,
    /// $\zeta_i$.
    pub zeta: f64,
    /// $\mathrm{SNR}_R$ per second of identification time (with the Section 5 substitutions).
    pub snr_r_per_s: f64,
    /// $\mathrm{SNR}_W$ per second ((5-47), upper bound of process-noise error).
    pub snr_w_per_s: f64,
    /// $\mathrm{SNR}_T$ per second (5-48).
    pub snr_t_per_s: f64,
    /// Eliminated element (non-ILAS only).
    pub elimination: Option<Elimination>,
    /// Errors per parameter, in the order $\omega^2$, $2\zeta\omega$, $b$, $c$.
    pub params: Vec<ParamError>,
}

impl ModeAccuracy {
    /// The error row of a parameter.
    pub fn param(&self, kind: ParamKind) -> Option<&ParamError> {
        self.params.iter().find(|p| p.kind == kind)
    }
}

/// The element to eliminate and its $\rho$, $\delta$, $K$ (5-41..5-43): the element of
/// $b_i$ or $c_i$ with the largest share of its vector's squared norm (ties go to $b$).
pub fn choose_elimination(b: &[f64], c: &[f64]) -> Elimination {
    let share = |v: &[f64]| {
        let n2: f64 = v.iter().map(|x| x * x).sum();
        v.iter()
            .enumerate()
            .map(|(k, x)| (k, x * x / n2))
            .fold((0usize, -1.0f64), |acc, (k, r)| if r > acc.1 { (k, r) } else { acc })
    };
    let (lb, rb) = share(b);
    let (mc, rc) = share(c);
    let (kind, rho, delta) = if rb >= rc {
        (ParamKind::B(lb), rb, 1)
    } else {
        (ParamKind::C(mc), rc, -1)
    };
    let s = (1.0 - rho).max(0.0).sqrt();
    let condition = if s >= 1.0 { f64::INFINITY } else { (1.0 + s) / (1.0 - s) };
    Elimination {
        kind,
        rho,
        delta,
        condition,
    }
}

/// One parameter's Table 5-4 coefficient.
struct Coefficient {
    kind: ParamKind,
    nominal: f64,
    normaliser: f64,
    /// Error variance × SNR × $T_{ID}$.
    v: f64,
    eliminated: bool,
}

fn coef(kind: ParamKind, nominal: f64, normaliser: f64, v: f64, eliminated: bool) -> Coefficient {
    Coefficient {
        kind,
        nominal,
        normaliser,
        v,
        eliminated,
    }
}

/// Table 5-4 variance coefficients $v$ (error variance × SNR × $T_{ID}$) of one mode.
fn variance_coefficients(mode: &Mode, structure: Structure) -> (Vec<Coefficient>, Option<Elimination>) {
    let w = mode.omega_rad_per_s;
    let z = mode.zeta;
    let z2 = z * z;
    let mut out = vec![
        coef(ParamKind::Omega2, w * w, w * w, 8.0 * z2 * w.powi(4), false),
        coef(
            ParamKind::TwoZetaOmega,
            2.0 * z * w,
            2.0 * z * w,
            16.0 * z2 * w * w * (1.0 + 2.0 * z2),
            false,
        ),
    ];
    let bn = mode.b_norm();
    match structure {
        Structure::Siso => {
            let p = mode.c[0] * mode.b[0];
            out.push(coef(ParamKind::Cb, p, p.abs(), 2.0 * p * p * (1.0 + 4.0 * z2), false));
            (out, None)
        }
        Structure::Ilas => {
            for (l, &bl) in mode.b.iter().enumerate() {
                out.push(coef(
                    ParamKind::B(l),
                    bl,
                    bn,
                    0.5 * (bn * bn + 4.0 * z2 * bl * bl),
                    false,
                ));
            }
            (out, None)
        }
        Structure::NonIlas => {
            let cn = mode.c_norm();
            let e = choose_elimination(&mode.b, &mode.c);
            let d = e.delta as f64;
            for (l, &bl) in mode.b.iter().enumerate() {
                let elim = e.kind == ParamKind::B(l);
                let v = if elim {
                    0.0
                } else {
                    bn * bn + (1.0 / e.rho + (1.0 - d) * 4.0 * z2) * bl * bl
                };
                out.push(coef(ParamKind::B(l), bl, bn, v, elim));
            }
            for (m, &cm) in mode.c.iter().enumerate() {
                let elim = e.kind == ParamKind::C(m);
                let v = if elim {
                    0.0
                } else {
                    cn * cn + (1.0 / e.rho + (1.0 + d) * 4.0 * z2) * cm * cm
                };
                out.push(coef(ParamKind::C(m), cm, cn, v, elim));
            }
            (out, Some(e))
        }
    }
}

/// Approximate stochastic errors of every mode of `model` (Tables 5-4a/b, 6-1..6-3).
///
/// The structure (SISO / ILAS / non-ILAS) follows the model ([`Structure::of`]).
pub fn approximate_errors(model: &ModalModel, setup: &NoiseSetup) -> Result<Vec<ModeAccuracy>, IdentError> {
    setup.validate()?;
    require_identifiable(model)?;
    let structure = Structure::of(model);
    let mut out = Vec::with_capacity(model.modes.len());
    for mode in &model.modes {
        let bn = mode.b_norm();
        let cn = if structure == Structure::Ilas {
            bn
        } else {
            mode.c_norm()
        };
        if !(bn > 0.0 && cn > 0.0) {
            return Err(IdentError::InvalidMode {
                mode: mode.id,
                reason: format!(
                    "|b| = {bn}, |c| = {cn}: a mode with no input or no output coupling is not identifiable"
                ),
            });
        }
        let w = mode.omega_rad_per_s;
        let z = mode.zeta;
        let u = setup.u_eff(w);
        let r = setup.r_eff(w);
        let wn = setup.w_eff(w);
        let snr_r = cn * cn * bn * bn / (4.0 * z * w.powi(3)) * u / r;
        let snr_w = if wn > 0.0 { z * w * u / wn } else { f64::INFINITY };
        let snr_t = 1.0 / (1.0 / snr_r + 1.0 / snr_w);
        let (coeffs, elimination) = variance_coefficients(mode, structure);
        let t = setup.t_id_s;
        let params = coeffs
            .into_iter()
            .map(
                |Coefficient {
                     kind,
                     nominal,
                     normaliser,
                     v,
                     eliminated,
                 }| {
                    let sr = (v / (snr_r * t)).sqrt();
                    let sw = (v / (snr_w * t)).sqrt();
                    let st = (v / (snr_t * t)).sqrt();
                    let abs = BySource { r: sr, w: sw, t: st };
                    let rel = BySource {
                        r: sr / normaliser,
                        w: sw / normaliser,
                        t: st / normaliser,
                    };
                    ParamError {
                        kind,
                        nominal,
                        normaliser,
                        eliminated,
                        abs,
                        rel,
                    }
                },
            )
            .collect();
        out.push(ModeAccuracy {
            mode: mode.id,
            omega_rad_per_s: w,
            zeta: z,
            snr_r_per_s: snr_r,
            snr_w_per_s: snr_w,
            snr_t_per_s: snr_t,
            elimination,
            params,
        });
    }
    Ok(out)
}

/// LHS/RHS of condition (6-1) for every mode, in frequency order:
/// $\frac{|c_i||b_i|}{2\zeta_i} \big/ \underline\sigma\big(\sum_{j<i} c_jb_j^T\big)$ over the
/// modes of `model` below mode $i$ (infinite for the lowest mode).
///
/// The report's RATIO column also counts the unpublished lower (rigid-body and isolator)
/// modes of the 84-mode model, so values from the published modes are not comparable.
pub fn separation_ratio(model: &ModalModel) -> Vec<(u32, f64)> {
    let sorted = model.sorted_by_frequency();
    let (no, ni) = (model.n_outputs(), model.n_inputs());
    // Column-major no × ni sum of residues.
    let mut sum = vec![faer::c64::new(0.0, 0.0); no * ni];
    let mut out = Vec::new();
    for mode in &sorted.modes {
        let c = if model.ilas { &mode.b } else { &mode.c };
        let lhs = c.iter().map(|x| x * x).sum::<f64>().sqrt() * mode.b_norm() / (2.0 * mode.zeta);
        let smin = crate::linalg::svd_small::singular_values(&sum, no, ni)
            .last()
            .copied()
            .unwrap_or(0.0);
        out.push((mode.id, if smin > 0.0 { lhs / smin } else { f64::INFINITY }));
        for i in 0..no {
            for j in 0..ni {
                sum[j * no + i].re += c[i] * mode.b[j];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elimination_rho_and_condition() {
        // b dominated by one element: ρ → 1, K → 1 (5-42).
        let e = choose_elimination(&[1.0, 1e-6, 0.0], &[0.6, 0.8, 0.0]);
        assert_eq!(e.kind, ParamKind::B(0));
        assert!((e.rho - 1.0).abs() < 1e-11 && (e.condition - 1.0).abs() < 1e-5);
        // Equal elements in both: ρ = 1/3 and K = (1+√(2/3))/(1-√(2/3)) (5-43b).
        let e = choose_elimination(&[1.0, 1.0, 1.0], &[1.0, -1.0, 1.0]);
        let s = (2.0f64 / 3.0).sqrt();
        assert!((e.rho - 1.0 / 3.0).abs() < 1e-15);
        assert!((e.condition - (1.0 + s) / (1.0 - s)).abs() < 1e-12);
        // c wins when its share is larger.
        let e = choose_elimination(&[0.6, 0.8], &[0.1, 0.99]);
        assert_eq!((e.kind, e.delta), (ParamKind::C(1), -1));
    }
}
