//! The embedded ACOSS-16 models: parsing, OCR cross-checks against the printed
//! magnitudes, and the singular values at each resonance against the one-mode peak.

use acoss_analyses::freq::ModalResponse;
use acoss_analyses::model::{ModalModel, Mode};

fn model(id: &str) -> ModalModel {
    let a = acoss_assets::model(id).expect("embedded model");
    ModalModel::from_toml_str(a.text).unwrap_or_else(|e| panic!("{}: {e}", a.path))
}

/// One unit in the last printed digit of a 5-significant-digit number.
fn last_digit_unit(printed: f64) -> f64 {
    10f64.powf(printed.abs().log10().floor() - 4.0)
}

#[test]
fn embedded_models_have_the_published_sizes() {
    let adv = model("acoss2-advanced");
    assert_eq!(
        (adv.n_modes(), adv.n_inputs(), adv.n_outputs()),
        (21, 3, 3),
        "Tables 6-3/6-4: 21 modes, 3x3"
    );
    assert!(!adv.ilas);
    assert!(adv.modes.iter().all(|m| m.zeta == 0.005));
    let base = model("acoss2-baseline");
    assert_eq!(base.n_modes(), 14, "Tables 6-1a/b/c: 7 + 4 + 3 modes");
    assert!(base.ilas && base.modes.iter().all(|m| m.c == m.b));
    let iso: Vec<u32> = base.modes.iter().filter(|m| m.isolator).map(|m| m.id).collect();
    assert_eq!(iso, vec![7, 11, 16], "isolator modes of the baseline tables");
    assert!(base.modes.iter().filter(|m| m.isolator).all(|m| m.zeta == 0.7));
    let groups: usize = base.groups.iter().map(|g| g.modes.len()).sum();
    assert_eq!(groups, 14, "every baseline mode belongs to exactly one axis group");
}

#[test]
fn advanced_model_matches_printed_magnitudes() {
    // Cross-check of the OCR transcription: |b| and |c| recomputed from the three printed
    // elements must equal the printed BMAG/CMAG (Tables 6-4, 6-8). Elements and
    // magnitudes are printed to 5 significant digits; the rounding of three elements plus
    // that of the magnitude can move the last digit by up to ~1.4 units, so the tolerance
    // is 1.5 units in the last printed digit. Mode 9's CMAG is the one documented
    // exception (see its `note` in the asset): 5 units off, explained by a c_11y digit the
    // tables disagree on.
    let adv = model("acoss2-advanced");
    let mut checked = 0;
    for m in &adv.modes {
        for (what, computed, printed) in [
            ("|b|", m.b_norm(), m.printed_b_mag),
            ("|c|", m.c_norm(), m.printed_c_mag),
        ] {
            let Some(p) = printed else { continue };
            let dev_units = (computed - p).abs() / last_digit_unit(p);
            if m.id == 9 && what == "|c|" {
                assert!(
                    dev_units > 1.5 && m.note.as_deref().unwrap_or("").contains("Open question"),
                    "mode 9 CMAG exception must stay documented"
                );
                continue;
            }
            assert!(
                dev_units <= 1.5,
                "mode {} {what}: computed {computed:.5e}, printed {p:.4e} ({dev_units:.2} units)",
                m.id
            );
            checked += 1;
        }
    }
    assert!(checked >= 35, "only {checked} magnitudes checked");
}

/// Upper bound on the contribution of all other modes at ω_i:
/// Σ_{j≠i} σ̄(G_j(jω_i)) = Σ |c_j||b_j| / |ω_j² − ω_i² + j2ζ_jω_jω_i|.
fn others_bound(modes: &[Mode], i: usize) -> f64 {
    let w = modes[i].omega_rad_per_s;
    modes
        .iter()
        .enumerate()
        .filter(|(j, _)| *j != i)
        .map(|(_, m)| {
            let re = m.omega_rad_per_s.powi(2) - w * w;
            let im = m.two_zeta_omega() * w;
            m.c_norm() * m.b_norm() / (re * re + im * im).sqrt()
        })
        .sum()
}

fn check_peaks(m: &ModalModel, min_checked: usize) {
    // Weyl's inequality: |σ₁(G_i + E) − σ₁(G_i)| ≤ ‖E‖₂ ≤ Σ_{j≠i} σ̄(G_j). At ω = ω_i the
    // rank-one G_i(jω_i) has σ₁ = |c_i||b_i|/(2ζ_iω_i²) exactly, so σ₁(G(jω_i)) must lie
    // within that bound of the one-mode peak. The test is meaningful where the bound is
    // below 25 % of the peak ("well separated": the other modes' total gain at ω_i is a
    // quarter of the resonance); at least `min_checked` modes qualify (advanced: 9, 10,
    // 15, 17, 21, 22, 23; baseline: 14, 15, 22, 24, 29, 33, 36).
    let resp = ModalResponse::new(m);
    let mut checked = 0;
    for (i, mode) in m.modes.iter().enumerate() {
        let peak = mode.peak_gain();
        let bound = others_bound(&m.modes, i);
        if bound > 0.25 * peak {
            continue;
        }
        let s = resp.singular_values(&[mode.omega_rad_per_s]);
        let s1 = s.at(0)[0];
        assert!(
            (s1 - peak).abs() <= bound * (1.0 + 1e-12) + 1e-15 * peak,
            "mode {}: σ₁ = {s1:e}, one-mode peak {peak:e}, bound {bound:e}",
            mode.id
        );
        checked += 1;
    }
    assert!(
        checked >= min_checked,
        "{}: only {checked} well-separated modes",
        m.name
    );
}

#[test]
fn sigma_at_resonances_matches_one_mode_peak_advanced() {
    check_peaks(&model("acoss2-advanced"), 7);
}

#[test]
fn sigma_at_resonances_matches_one_mode_peak_baseline() {
    check_peaks(&model("acoss2-baseline"), 7);
}
