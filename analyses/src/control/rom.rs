//! Steps 2–3 of the LQG procedure of ACOSS-16 Section 6: a reduced-order model by
//! truncation and the multiplicative perturbation it implies (Figs 6-6, 6-7).
//!
//! # Purpose
//! "The ROM was obtained by truncating the full-order model past 100 r/s and some of the
//! nearly uncontrollable/unobservable modes below 100 r/s. No optimal model reduction
//! procedure was attempted." Step 3: "Compute magnitude of the multiplicative perturbation
//! for this ROM, that is, $\bar\sigma[L] = \bar\sigma[\hat G^{-1}G - I]$. If
//! $\bar\sigma[L] > 1$ for ω less than desired bandwidth, go back to step 2."
//!
//! # Method
//! Modes are ranked by their peak gain $\|c_i\|\|b_i\|\,\omega_i^k/(2\zeta_i\omega_i^2
//! \sqrt{1-\zeta_i^2})$ (the $H_\infty$ norm of the mode for $\zeta_i < 1/\sqrt2$; $k$ the
//! derivative order of the outputs; the static gain $\|c_i\|\|b_i\|/\omega_i^2$ for heavier
//! damping) relative to the largest. A mode is kept when $\omega_i \le$ `cutoff` and its
//! relative peak gain is at least `rel_tol`; rigid-body modes ($\omega_i = 0$) are kept
//! when $b_i \ne 0$ and $c_i \ne 0$ (the report eliminated the uncontrollable and
//! unobservable ones before design).

use super::ControlError;
use super::transfer::{Transfer, inverse, matmul};
use crate::linalg::c64;
use crate::linalg::svd_small::singular_values;
use crate::model::ModalModel;
use serde::Serialize;

/// One truth mode in the ranking.
#[derive(Debug, Clone, Serialize)]
pub struct ModeRank {
    /// Mode id.
    pub id: u32,
    /// ω (rad/s).
    pub omega_rad_per_s: f64,
    /// ζ.
    pub zeta: f64,
    /// Peak gain (output units per input unit).
    pub peak_gain: f64,
    /// Peak gain over the largest flexible-mode peak gain.
    pub relative: f64,
    /// Kept in the ROM.
    pub kept: bool,
    /// Why it was dropped (empty when kept).
    pub reason: String,
}

/// A truncation of a truth model.
#[derive(Debug, Clone, Serialize)]
pub struct RomSelection {
    /// Frequency cutoff (rad/s).
    pub cutoff_rad_per_s: f64,
    /// Relative peak-gain threshold.
    pub rel_tol: f64,
    /// Every truth mode, in the truth's order.
    pub ranking: Vec<ModeRank>,
    /// Ids of the kept modes.
    pub kept: Vec<u32>,
}

/// Ranks and truncates (see the module documentation).
pub fn select_rom(truth: &ModalModel, cutoff_rad_per_s: f64, rel_tol: f64) -> Result<RomSelection, ControlError> {
    if !(cutoff_rad_per_s.is_finite() && cutoff_rad_per_s > 0.0) {
        return Err(ControlError::InvalidOption {
            field: "rom_cutoff_rad_per_s",
            value: format!("{cutoff_rad_per_s}"),
            reason: "must be finite and > 0 (rad/s)".into(),
        });
    }
    if !(rel_tol.is_finite() && (0.0..1.0).contains(&rel_tol)) {
        return Err(ControlError::InvalidOption {
            field: "rom_tol",
            value: format!("{rel_tol}"),
            reason: "must be in [0, 1)".into(),
        });
    }
    let k = truth
        .outputs
        .iter()
        .map(|o| o.kind.derivative_order())
        .max()
        .unwrap_or(0) as i32;
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let peak = |m: &crate::model::Mode| {
        let bc = norm(&m.b) * if truth.ilas { norm(&m.b) } else { norm(&m.c) };
        let (w, z) = (m.omega_rad_per_s, m.zeta);
        if w == 0.0 {
            f64::INFINITY
        } else if z < std::f64::consts::FRAC_1_SQRT_2 {
            bc * w.powi(k) / (2.0 * z.max(f64::MIN_POSITIVE) * w * w * (1.0 - z * z).sqrt())
        } else {
            bc * w.powi(k) / (w * w)
        }
    };
    let gains: Vec<f64> = truth.modes.iter().map(peak).collect();
    let max = gains.iter().cloned().filter(|g| g.is_finite()).fold(0.0, f64::max);
    if max <= 0.0 {
        let flexible = truth.modes.iter().filter(|m| m.omega_rad_per_s > 0.0).count();
        return Err(ControlError::InvalidModel(if flexible == 0 {
            format!(
                "all {} modes are rigid-body modes (ω = 0): the reduced-order model of Section 6 needs at least one flexible mode",
                truth.modes.len()
            )
        } else {
            format!(
                "every flexible mode ({flexible} of {}) has zero influence coefficients (b or c = 0)",
                truth.modes.len()
            )
        }));
    }
    let mut ranking = Vec::new();
    for (m, &g) in truth.modes.iter().zip(&gains) {
        let rel = g / max;
        let c = if truth.ilas { &m.b } else { &m.c };
        let reason = if m.omega_rad_per_s == 0.0 {
            if norm(&m.b) == 0.0 || norm(c) == 0.0 {
                "rigid-body mode uncontrollable or unobservable".to_string()
            } else {
                String::new()
            }
        } else if m.omega_rad_per_s > cutoff_rad_per_s {
            format!("above the cutoff {cutoff_rad_per_s} rad/s")
        } else if rel < rel_tol {
            format!("relative peak gain {rel:.2e} < {rel_tol:e}")
        } else {
            String::new()
        };
        let kept = reason.is_empty();
        ranking.push(ModeRank {
            id: m.id,
            omega_rad_per_s: m.omega_rad_per_s,
            zeta: m.zeta,
            peak_gain: g,
            relative: rel,
            kept,
            reason,
        });
    }
    let kept: Vec<u32> = ranking.iter().filter(|r| r.kept).map(|r| r.id).collect();
    if kept.is_empty() {
        let lowest = truth
            .modes
            .iter()
            .map(|m| m.omega_rad_per_s)
            .fold(f64::INFINITY, f64::min);
        // Name the setting that removed the modes: the cutoff if every mode is above it.
        return Err(if lowest > cutoff_rad_per_s {
            ControlError::InvalidOption {
                field: "rom_cutoff_rad_per_s",
                value: crate::fmt::short(cutoff_rad_per_s, 6),
                reason: format!(
                    "every mode is above the cutoff (the lowest is at {} rad/s): no mode is left in the reduced-order model",
                    crate::fmt::short(lowest, 6)
                ),
            }
        } else {
            ControlError::InvalidOption {
                field: "rom_tol",
                value: crate::fmt::short(rel_tol, 6),
                reason: "no mode below the cutoff has a relative peak gain above it: no mode is left in the reduced-order model".into(),
            }
        });
    }
    Ok(RomSelection {
        cutoff_rad_per_s,
        rel_tol,
        ranking,
        kept,
    })
}

/// Singular values of $L(j\omega) = \hat G^{-1}(j\omega)G(j\omega) - I$ (decreasing), per
/// frequency; NaN where $\hat G$ is singular to working precision. Square plants only.
pub fn multiplicative_perturbation(
    truth: &dyn Transfer,
    rom: &dyn Transfer,
    omega: &[f64],
) -> Result<Vec<Vec<f64>>, ControlError> {
    let (p, m) = (truth.n_outputs(), truth.n_inputs());
    if p != m || rom.n_outputs() != p || rom.n_inputs() != m {
        return Err(ControlError::InvalidModel(format!(
            "the multiplicative perturbation needs square plants of equal size (truth {p}×{m}, ROM {}×{})",
            rom.n_outputs(),
            rom.n_inputs()
        )));
    }
    let out: Vec<Vec<f64>> = omega
        .iter()
        .map(|&w| {
            let s = c64::new(0.0, w);
            match inverse(&rom.eval(s), m) {
                Some(ginv) => {
                    let mut l = matmul(&ginv, &truth.eval(s), m, m, m);
                    for i in 0..m {
                        l[i * m + i] -= c64::new(1.0, 0.0);
                    }
                    singular_values(&l, m, m)
                }
                None => vec![f64::NAN; m],
            }
        })
        .collect();
    if !out.is_empty() && out.iter().all(|s| s.iter().all(|v| v.is_nan())) {
        return Err(ControlError::InvalidModel(format!(
            "Ĝ⁻¹G − I needs the ROM Ĝ(jω) invertible, and the ROM is singular at every frequency: its rank is below {m} (a {m}×{m} ROM needs at least {} modes with independent b and c)",
            m.div_ceil(2)
        )));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::transfer::ModalPlant;

    fn model() -> ModalModel {
        let text = "name = \"r\"\n[[inputs]]\nname = \"u\"\nunit = \"N\"\n[[outputs]]\nname = \"y\"\nunit = \"m\"\nkind = \"position\"\n\
            [[modes]]\nid = 1\nomega_rad_per_s = 1.0\nzeta = 0.01\nb = [1.0]\nc = [1.0]\n\
            [[modes]]\nid = 2\nomega_rad_per_s = 10.0\nzeta = 0.01\nb = [1.0]\nc = [1.0]\n\
            [[modes]]\nid = 3\nomega_rad_per_s = 5.0\nzeta = 0.01\nb = [1e-3]\nc = [1.0]\n\
            [[modes]]\nid = 4\nomega_rad_per_s = 200.0\nzeta = 0.01\nb = [1.0]\nc = [1.0]\n";
        ModalModel::from_toml_str(text).unwrap()
    }

    #[test]
    fn truncation_keeps_strong_modes_below_the_cutoff() {
        let sel = select_rom(&model(), 100.0, 1e-3).unwrap();
        assert_eq!(sel.kept, vec![1, 2]);
        // Mode 2's peak is (1/10)² of mode 1's.
        let r2 = &sel.ranking[1];
        assert!((r2.relative - 0.01).abs() < 1e-12);
        assert!(sel.ranking[2].reason.contains("relative peak gain"));
        assert!(sel.ranking[3].reason.contains("cutoff"));
        assert!(select_rom(&model(), -1.0, 1e-3).is_err());
        assert!(select_rom(&model(), 100.0, 2.0).is_err());
    }

    /// With every mode kept L = 0; dropping a mode gives σ(L) = |G − Ĝ|/|Ĝ| (SISO).
    #[test]
    fn perturbation_is_the_relative_error_for_siso() {
        let m = model();
        let truth = ModalPlant::new(&m);
        let full = multiplicative_perturbation(&truth, &truth, &[0.5, 3.0]).unwrap();
        assert!(full.iter().all(|s| s[0] < 1e-12));
        let rom = ModalPlant::new(&m.with_modes(&[1, 2]));
        let w = 3.0;
        let s = multiplicative_perturbation(&truth, &rom, &[w]).unwrap()[0][0];
        let (g, gh) = (truth.eval(c64::new(0.0, w))[0], rom.eval(c64::new(0.0, w))[0]);
        assert!((s - ((g - gh) / gh).norm()).abs() < 1e-12);
    }
}
