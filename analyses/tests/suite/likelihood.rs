//! Expected likelihood with a Kalman filter (ACOSS-16 Section 4, Figs 4-4..4-6): fast path
//! against the dense augmented equation, unbiased minima without the filter, the filter's
//! bias and its vanishing as W → 0, and a Monte-Carlo check of I*.

use acoss_analyses::ident::exact::{ExactOptions, ExpectedLikelihood, FreeKind};
use acoss_analyses::ident::minimize::{MinimizeOptions, two_step};
use acoss_analyses::likelihood::expected::KalmanLikelihood;
use acoss_analyses::likelihood::simulate::mean_nll;
use acoss_analyses::likelihood::sweep::{refine, with_mode};
use acoss_analyses::likelihood::{Discretization, KalmanSetup};
use acoss_analyses::model::ModalModel;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn roll() -> ModalModel {
    let base = ModalModel::from_toml_str(acoss_assets::ACOSS2_BASELINE.text).unwrap();
    let ids = base.group("roll").unwrap().modes.clone();
    base.with_modes(&ids).siso(0, 0)
}

fn advanced() -> ModalModel {
    ModalModel::from_toml_str(acoss_assets::ACOSS2_ADVANCED.text).unwrap()
}

fn no_filter() -> KalmanSetup {
    KalmanSetup {
        w0_filter: 0.0,
        ..KalmanSetup::report()
    }
}

/// The fast block path equals the dense augmented Lyapunov equation (4-12c)′ to 1e-10
/// relative at random grid points (both are backward stable; their difference is rounding
/// of O(κ u) with κ ≲ 1e3 for these lightly damped 200-Hz systems).
#[test]
fn fast_path_matches_dense() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let cases: Vec<(ModalModel, Vec<u32>)> = vec![
        (roll(), vec![9]),
        (roll(), vec![9, 22]),
        (advanced(), vec![9]),
        (advanced(), vec![29, 30]),
    ];
    // The small-T forms (4-5a,b) are stable only for ωT < 2ζ: 20 kHz for modes up to 101 rad/s.
    let small_t = KalmanSetup {
        discretization: Discretization::SmallT,
        sample_time_s: 5e-5,
        ..KalmanSetup::report()
    };
    for (truth, ids) in cases {
        for setup in [KalmanSetup::report(), no_filter(), small_t] {
            let lik = KalmanLikelihood::new(&truth, &setup).unwrap();
            for _ in 0..4 {
                let mut model = truth.with_modes(&ids);
                for m in &mut model.modes {
                    m.omega_rad_per_s *= 0.9 + 0.2 * rng.random::<f64>();
                    m.zeta *= 0.5 + 2.0 * rng.random::<f64>();
                }
                let f = lik.evaluate(&model).unwrap().i_star;
                let d = lik.evaluate_dense(&model).unwrap().i_star;
                assert!((f - d).abs() <= 1e-10 * d.abs(), "{ids:?}: fast {f:e} dense {d:e}");
            }
        }
    }
}

/// The report's small-T forms at 200 Hz are unstable for the ACOSS modes above 2 rad/s
/// (ωT > 2ζ): a typed error naming the mode, never a silent wrong I*.
#[test]
fn small_t_instability_is_an_error() {
    let setup = KalmanSetup {
        discretization: Discretization::SmallT,
        ..KalmanSetup::report()
    };
    let e = KalmanLikelihood::new(&roll(), &setup).unwrap_err().to_string();
    assert!(e.contains("unstable") && e.contains("mode"), "{e}");
}

/// Without the filter and with every truth mode in the model (n = n*, the report's Case 1),
/// the refined minimum is the truth to 1e-6 relative in ω and ζ — SISO and 3×3.
#[test]
fn no_filter_full_model_minimum_is_the_truth() {
    for (truth, id) in [(roll(), 9u32), (advanced(), 9u32), (advanced(), 30u32)] {
        let lik = KalmanLikelihood::new(&truth, &no_filter()).unwrap();
        let m = truth.mode(id).unwrap();
        let min = refine(&lik, &truth, &truth, id, m.omega_rad_per_s * 1.004, m.zeta * 1.3).unwrap();
        assert!(
            (min.omega_rad_per_s / m.omega_rad_per_s - 1.0).abs() < 1e-6,
            "mode {id}: ω {}",
            min.omega_rad_per_s
        );
        assert!((min.zeta / m.zeta - 1.0).abs() < 1e-6, "mode {id}: ζ {}", min.zeta);
    }
}

/// One-mode model (mode 9) against the 7-mode roll truth, no filter: a small bias from the
/// order mismatch (mode 10 sits 5 % away). It equals the continuous exact analysis of the
/// same problem (ω², 2ζω free, b fixed; [`ExpectedLikelihood`]) to within the sampling
/// effects (2 % of the bias), and is far below the filter's bias.
#[test]
fn no_filter_one_mode_bias_matches_the_continuous_analysis() {
    let truth = roll();
    let model = truth.with_modes(&[9]);
    let m9 = truth.mode(9).unwrap();
    let lik = KalmanLikelihood::new(&truth, &no_filter()).unwrap();
    let kf = refine(&lik, &model, &truth, 9, m9.omega_rad_per_s, m9.zeta).unwrap();
    let s = KalmanSetup::report();
    let opts = ExactOptions {
        free: Some(vec![FreeKind::Omega2, FreeKind::TwoZetaOmega]),
        ..ExactOptions::position(s.u0, s.r0)
    };
    let ex = ExpectedLikelihood::new(&truth, &model, &opts).unwrap();
    let min = two_step(&ex, &ex.initial_alpha(), &MinimizeOptions::default()).unwrap();
    let (w, z) = (min.alpha[0].sqrt(), min.alpha[1] / (2.0 * min.alpha[0].sqrt()));
    let bw = 100.0 * (w / m9.omega_rad_per_s - 1.0);
    let bz = 100.0 * (z / m9.zeta - 1.0);
    eprintln!(
        "no filter: KF bias ω {:.5} %, ζ {:.4} %; continuous ω {bw:.5} %, ζ {bz:.4} %",
        kf.bias_omega_pct, kf.bias_zeta_pct
    );
    assert!(
        kf.bias_zeta_pct.abs() > 0.1 && kf.bias_zeta_pct.abs() < 2.0,
        "small but not zero: {}",
        kf.bias_zeta_pct
    );
    assert!(
        (kf.bias_zeta_pct - bz).abs() <= 0.02 * bz.abs(),
        "ζ bias {} vs {bz}",
        kf.bias_zeta_pct
    );
    assert!(
        (kf.bias_omega_pct - bw).abs() <= 0.02 * bw.abs() + 2e-5,
        "ω bias {} vs {bw}",
        kf.bias_omega_pct
    );
}

/// With the filter (W* = W = 0.01 U, 200 Hz, Table 3-2) the minimum is biased further
/// (pinned: ω −0.103 %, ζ −7.51 %); the filter's extra bias vanishes as W → 0.
#[test]
fn filter_bias_and_its_vanishing() {
    let truth = roll();
    let model = truth.with_modes(&[9]);
    let m9 = truth.mode(9).unwrap();
    let lik0 = KalmanLikelihood::new(&truth, &no_filter()).unwrap();
    let base = refine(&lik0, &model, &truth, 9, m9.omega_rad_per_s, m9.zeta).unwrap();
    let mut extra = Vec::new();
    for scale in [1e-2, 1e-3, 1e-4, 1e-5] {
        let mut s = KalmanSetup::report();
        s.w0_truth = scale * s.u0;
        s.w0_filter = scale * s.u0;
        let lik = KalmanLikelihood::new(&truth, &s).unwrap();
        let m = refine(&lik, &model, &truth, 9, m9.omega_rad_per_s, m9.zeta).unwrap();
        if scale == 1e-2 {
            // Regression pin of the report's setting (grid-independent refined values).
            assert!((m.bias_omega_pct - (-0.1031)).abs() < 5e-4, "{}", m.bias_omega_pct);
            assert!((m.bias_zeta_pct - (-7.515)).abs() < 5e-3, "{}", m.bias_zeta_pct);
            assert!(m.bias_zeta_pct.abs() > 5.0 * base.bias_zeta_pct.abs());
        }
        // The no-filter limit uses the same truth noise: compare with W* = scale·U and no filter.
        let s0 = KalmanSetup { w0_filter: 0.0, ..s };
        let l0 = KalmanLikelihood::new(&truth, &s0).unwrap();
        let m0 = refine(&l0, &model, &truth, 9, m9.omega_rad_per_s, m9.zeta).unwrap();
        extra.push((
            (m.bias_omega_pct - m0.bias_omega_pct).abs(),
            (m.bias_zeta_pct - m0.bias_zeta_pct).abs(),
        ));
    }
    for w in extra.windows(2) {
        assert!(w[1].1 < w[0].1, "ζ filter bias must shrink with W: {extra:?}");
    }
    assert!(
        extra[3].1 < 0.05 * extra[0].1 && extra[3].0 < 0.05 * extra[0].0,
        "{extra:?}"
    );
}

/// Monte Carlo: the sample mean of (4-6b) over simulated data converges to I* within 3
/// standard errors (batch means), with and without the filter, at the truth and off it.
#[test]
fn monte_carlo_mean_nll_matches_i_star() {
    let text = "name = \"mc\"\ntitle = \"two modes\"\n[provenance]\ndocument = \"test\"\nseed = \"none\"\n\
        [[inputs]]\nname = \"u\"\nunit = \"N\"\n[[outputs]]\nname = \"y\"\nunit = \"m\"\nkind = \"position\"\n\
        [[modes]]\nid = 1\nomega_rad_per_s = 3.0\nzeta = 0.05\nb = [1.0]\nc = [1.0]\n\
        [[modes]]\nid = 2\nomega_rad_per_s = 7.0\nzeta = 0.03\nb = [0.8]\nc = [-0.6]\n";
    let truth = ModalModel::from_toml_str(text).unwrap();
    let one = truth.with_modes(&[1]);
    let base = KalmanSetup {
        sample_time_s: 0.01,
        u0: 1.0,
        r0: 1e-4,
        w0_truth: 0.05,
        w0_filter: 0.05,
        t_id_s: 100.0,
        discretization: Discretization::Exact,
    };
    for (setup, model, seed) in [
        (base, with_mode(&one, 1, 3.0, 0.05), 1u64),
        (base, with_mode(&one, 1, 3.1, 0.08), 2),
        (
            KalmanSetup { w0_filter: 0.0, ..base },
            with_mode(&truth, 1, 2.9, 0.04),
            3,
        ),
    ] {
        let lik = KalmanLikelihood::new(&truth, &setup).unwrap();
        let i_star = lik.evaluate(&model).unwrap().i_star;
        let (mean, se) = mean_nll(&truth, &model, &setup, 1_000_000, 5_000, seed).unwrap();
        eprintln!("I* {i_star:.6} MC {mean:.6} ± {se:.2e}");
        assert!((mean - i_star).abs() <= 3.0 * se, "I* {i_star} vs MC {mean} ± {se}");
    }
}
