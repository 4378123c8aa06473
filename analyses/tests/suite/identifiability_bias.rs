//! Biases of MLE identification without a Kalman filter: Table 5-2 (correlated process
//! noise), (5-35a,b) (model-order mismatch), truncation of the published advanced model,
//! and the Fig. 6-3 order sweep.

use acoss_analyses::ident::bias::{
    order_mismatch_b2_bias, order_mismatch_w2_bias, order_mismatch_w2_bias_as_printed, order_sweep, truncation_bias,
};
use acoss_analyses::ident::exact::{ExactOptions, ExpectedLikelihood, FreeKind};
use acoss_analyses::ident::minimize::{MinimizeOptions, two_step};
use acoss_analyses::ident::{NoiseSetup, ParamKind};
use acoss_analyses::model::{ModalModel, OutputKind};
use acoss_analyses::section3::TestSignal;

/// A SISO model from (ω, ζ, b, c) tuples (ILAS when `ilas`, with c = b).
fn siso(modes: &[(f64, f64, f64, f64)], ilas: bool) -> ModalModel {
    let mut text = format!(
        "name = \"t\"\ntitle = \"t\"\nilas = {ilas}\n[provenance]\ndocument = \"test\"\nseed = \"none\"\n\
         [[inputs]]\nname = \"u\"\nunit = \"N m\"\n[[outputs]]\nname = \"y\"\nunit = \"rad\"\nkind = \"position\"\n"
    );
    for (k, (w, z, b, c)) in modes.iter().enumerate() {
        let c = if ilas { "\"b\"".to_string() } else { format!("[{c:e}]") };
        text += &format!(
            "[[modes]]\nid = {}\nomega_rad_per_s = {w:e}\nzeta = {z:e}\nb = [{b:e}]\nc = {c}\n",
            k + 1
        );
    }
    ModalModel::from_toml_str(&text).unwrap()
}

fn minimum(truth: &ModalModel, model: &ModalModel, opts: &ExactOptions) -> (Vec<f64>, ExpectedLikelihood) {
    let lik = ExpectedLikelihood::new(truth, model, opts).unwrap();
    let m = two_step(&lik, &lik.initial_alpha(), &MinimizeOptions::default()).unwrap();
    (m.alpha, lik)
}

/// Table 5-2 (5-34): SISO one mode, process noise correlated with the test signal,
/// E[uw] = εE[u²], MLE without the Kalman filter.
#[test]
fn table_5_2_correlated_process_noise() {
    let (w, z, b) = (2.0, 0.005, 0.3);
    let truth = siso(&[(w, z, b, b)], false);
    for eps in [0.01, 0.05, -0.05] {
        let base = ExactOptions {
            test_correlation: eps,
            ..ExactOptions::position(1.0, 1.0)
        };
        // ζ alone: ζ̂ = (1 − ε)ζ* for |ε| ≪ 1 — the exact minimiser is 1/(1+ε) to O(ζ), so
        // the printed first-order form is off by O(ε²): tolerance 1.5ε².
        let (a, _) = minimum(
            &truth,
            &truth,
            &ExactOptions {
                free: Some(vec![FreeKind::TwoZetaOmega]),
                ..base.clone()
            },
        );
        let zhat = a[0] / (2.0 * w);
        assert!(
            (zhat / z - (1.0 - eps)).abs() <= 1.5 * eps * eps,
            "ε={eps}: ζ̂/ζ* = {}",
            zhat / z
        );
        // b alone: linear least squares, the product cb scales by (1+ε) exactly.
        let (a, _) = minimum(
            &truth,
            &truth,
            &ExactOptions {
                free: Some(vec![FreeKind::Influence]),
                ..base.clone()
            },
        );
        assert!(
            (a[0] / (b * b) - (1.0 + eps)).abs() < 1e-10,
            "ε={eps}: b̂²/b*² = {}",
            a[0] / (b * b)
        );
        // ω alone (damping ratio known): |ω̂ − ω*| < 3ζ*²ω*.
        let (a, _) = minimum(
            &truth,
            &truth,
            &ExactOptions {
                free: Some(vec![FreeKind::Omega2]),
                fixed_damping_ratio: true,
                ..base.clone()
            },
        );
        let what = a[0].sqrt();
        assert!(
            (what - w).abs() < 3.0 * z * z * w,
            "ε={eps}: |ω̂ − ω*| = {:e}",
            (what - w).abs()
        );
        // All three: only b is biased; ζ̂ = ζ*, ω̂ = ω*, b̂ = √(1+ε) b* (the truth is in the
        // model set, so the minimum is exact to rounding).
        let (a, _) = minimum(&truth, &truth, &base);
        assert!((a[0] / (w * w) - 1.0).abs() < 1e-9);
        assert!((a[1] / (2.0 * z * w) - 1.0).abs() < 1e-9);
        assert!((a[2] / (b * b) - (1.0 + eps)).abs() < 1e-9);
    }
}

/// (5-35a,b): SISO ILAS truth with four modes of equal damping, one-mode model of mode k
/// with ζ known; parameters ω² and b.
#[test]
fn order_mismatch_bias_matches_5_35() {
    for zeta in [0.005f64, 0.01] {
        // (φ_i, β_i) of the other modes relative to mode k (ω_k = 1, b_k = 1).
        let others = [(0.5, 0.8), (1.6, 1.0), (2.5, 3.0)];
        let mut modes = vec![(1.0, zeta, 1.0, 1.0)];
        for &(phi, beta) in &others {
            modes.push((phi, zeta, f64::sqrt(beta), f64::sqrt(beta)));
        }
        let truth = siso(&modes, true);
        let model = truth.with_modes(&[1]);
        let opts = ExactOptions {
            fixed_damping_ratio: true,
            ..ExactOptions::position(1.0, 1.0)
        };
        let (a, lik) = minimum(&truth, &model, &opts);
        let kinds: Vec<ParamKind> = lik.params().iter().map(|p| p.kind).collect();
        assert_eq!(kinds, vec![ParamKind::Omega2, ParamKind::B(0)]);
        let rel_w2 = a[0] - 1.0;
        let rel_b2 = a[1] * a[1] - 1.0;
        let bp: Vec<(f64, f64)> = others.iter().map(|&(p, b)| (b, p)).collect();
        let want_b2 = order_mismatch_b2_bias(zeta, &bp);
        let want_w2 = order_mismatch_w2_bias(zeta, &bp);
        eprintln!("ζ={zeta}: b² bias {rel_b2:.4e} (5-35a {want_b2:.4e}), ω² bias {rel_w2:.4e} (5-35b {want_w2:.4e})");
        // (5-35a) is first order in ζ²: agreement to 10 % of the bias.
        assert!(
            (rel_b2 - want_b2).abs() <= 0.1 * want_b2.abs(),
            "ζ={zeta}: b² bias {rel_b2:e} vs {want_b2:e}"
        );
        // (5-35b), derived form: first order in β_i and leading order in ζ; the three
        // modes' β up to 3 add O(β²ζ⁶) terms: 3 % of the bias.
        assert!(
            (rel_w2 - want_w2).abs() <= 0.03 * want_w2.abs(),
            "ζ={zeta}: ω² bias {rel_w2:e} vs {want_w2:e}"
        );
        // The OCR'd form is off by a large factor (and sign for φ > 1).
        let printed = order_mismatch_w2_bias_as_printed(zeta, &bp);
        assert!((rel_w2 - printed).abs() > 0.5 * rel_w2.abs());
    }
}

fn advanced() -> ModalModel {
    ModalModel::from_toml_str(acoss_assets::ACOSS2_ADVANCED.text).unwrap()
}

/// Truncation in kind (Tables 6-8/6-9 used a 78-mode truth that is not public): the
/// published 21 modes as truth, the 10 lowest as identification model. No bias at n = n*,
/// a bias that vanishes for a mode far from the dropped ones, and the report's finding that
/// frequency biases are far below the damping and influence-coefficient biases.
#[test]
fn truncation_bias_published_modes() {
    let truth = advanced();
    let s = NoiseSetup::report(TestSignal::Ts1, OutputKind::Position);
    let opts = ExactOptions::position(s.u0, s.r0);
    let lowest: Vec<u32> = truth
        .sorted_by_frequency()
        .modes
        .iter()
        .take(10)
        .map(|m| m.id)
        .collect();
    let study = truncation_bias(&truth, &lowest, &opts, 300.0, &MinimizeOptions::default()).unwrap();
    assert!(study.j_min < study.j_start && study.j_start < study.j_empty);
    // The report: three NR iterations from the truth sufficed (single precision); allow 10.
    assert!(study.nr_iterations <= 10, "{} NR iterations", study.nr_iterations);
    let max_rel = |k: fn(ParamKind) -> bool| {
        study
            .params
            .iter()
            .filter(|p| k(p.id.kind))
            .map(|p| p.rel_bias.unwrap().abs())
            .fold(0.0, f64::max)
    };
    let w2 = max_rel(|k| k == ParamKind::Omega2);
    let zw = max_rel(|k| k == ParamKind::TwoZetaOmega);
    assert!(w2 < 1e-4 && w2 < zw, "ω² bias {w2:e}, 2ζω bias {zw:e}");
    // n = n*: bias exactly zero (to rounding).
    let all: Vec<u32> = truth.modes.iter().map(|m| m.id).collect();
    let full = truncation_bias(&truth, &all, &opts, 300.0, &MinimizeOptions::default()).unwrap();
    for p in &full.params {
        assert!(
            p.rel_bias.unwrap().abs() < 1e-9,
            "{:?}: bias {}",
            p.id,
            p.rel_bias.unwrap()
        );
    }
}

/// Fig. 6-3: J decreases as modes are added (10 lowest, low to high frequency), and
/// adding one mode at a time gives essentially the same J as re-estimating everything.
#[test]
fn order_sweep_decreases_and_add_one_matches() {
    let truth = advanced();
    let s = NoiseSetup::report(TestSignal::Ts1, OutputKind::Position);
    let opts = ExactOptions::position(s.u0, s.r0);
    let order: Vec<u32> = truth
        .sorted_by_frequency()
        .modes
        .iter()
        .take(10)
        .map(|m| m.id)
        .collect();
    let pts = order_sweep(&truth, &order, &opts, &MinimizeOptions::default()).unwrap();
    assert_eq!(pts.len(), 10);
    for w in pts.windows(2) {
        assert!(
            w[1].j_all < w[0].j_all,
            "J must decrease: {} -> {}",
            w[0].j_all,
            w[1].j_all
        );
    }
    for p in &pts {
        // "essentially the same results": within 1 % of the J reduction achieved.
        let scale = pts[0].j_all;
        assert!(
            (p.j_add_one - p.j_all).abs() <= 1e-2 * scale,
            "n={}: add-one {} vs all {}",
            p.n_modes,
            p.j_add_one,
            p.j_all
        );
        assert!(p.j_add_one >= p.j_all * (1.0 - 1e-12));
    }
}
