//! (5-69..5-79): transfer-function error from parameter covariances and the closed-loop
//! tests.

use acoss_analyses::freq::ModalResponse;
use acoss_analyses::ident::exact::{ExactOptions, ExpectedLikelihood, spd_inverse};
use acoss_analyses::ident::stability::{rms_sigma, sensitivities, stability_tests};
use acoss_analyses::ident::{NoiseSetup, ParamKind};
use acoss_analyses::model::{ModalModel, OutputKind};
use acoss_analyses::section3::TestSignal;
use faer::{Mat, c64};

fn advanced() -> ModalModel {
    ModalModel::from_toml_str(acoss_assets::ACOSS2_ADVANCED.text).unwrap()
}

/// ∂G/∂α from [`sensitivities`] equals central differences of G(jω) (ModalResponse).
#[test]
fn sensitivities_match_finite_differences() {
    let m = advanced().with_modes(&[14, 15]);
    let lik = ExpectedLikelihood::new(&m, &m, &ExactOptions::position(1.0, 1.0)).unwrap();
    let params = lik.params().to_vec();
    for &w in &[3.0, 7.9, 8.2, 20.0] {
        let sens = sensitivities(&m, &params, w).unwrap();
        for (p, id) in params.iter().enumerate() {
            let perturb = |h: f64| {
                let mut mm = m.clone();
                let mode = mm.modes.iter_mut().find(|x| x.id == id.mode).unwrap();
                match id.kind {
                    ParamKind::Omega2 => {
                        let a1 = 2.0 * mode.zeta * mode.omega_rad_per_s;
                        mode.omega_rad_per_s = (mode.omega_rad_per_s.powi(2) + h).sqrt();
                        mode.zeta = a1 / (2.0 * mode.omega_rad_per_s);
                    }
                    ParamKind::TwoZetaOmega => mode.zeta += h / (2.0 * mode.omega_rad_per_s),
                    ParamKind::B(l) => mode.b[l] += h,
                    ParamKind::C(k) => mode.c[k] += h,
                    ParamKind::Cb => unreachable!(),
                }
                ModalResponse::new(&mm).eval(w)
            };
            let nominal = lik.initial_alpha()[p].abs().max(1e-6);
            let h = 1e-6 * nominal;
            let (gp, gm) = (perturb(h), perturb(-h));
            let scale = sens[p].norm_max().max(1e-300);
            for i in 0..3 {
                for j in 0..3 {
                    let fd = (gp[j * 3 + i] - gm[j * 3 + i]) / (2.0 * h);
                    // Central differences: O(h²) truncation, rounding O(u|G|/h): 1e-5 of the scale.
                    assert!(
                        (sens[p][(i, j)] - fd).norm() <= 1e-5 * scale,
                        "ω={w} {:?} [{i},{j}]",
                        id
                    );
                }
            }
        }
    }
}

/// (5-75): at a well-separated mode's resonance σ_rms(ΔG_i) ≤ √(2+n_i+n_o) σ̄(G_i)/√(SNR_T T_ID),
/// and is at most √min(n_o, n_i) smaller ("could be as much as a factor √min(n_o, n_i)
/// smaller yet"). Exact covariance of a one-mode 3×3 non-ILAS model, measurement noise only.
#[test]
fn rms_error_bound_5_75() {
    let adv = advanced();
    let s = NoiseSetup::report(TestSignal::Ts1, OutputKind::Position);
    for id in [9u32, 22, 36] {
        let m = adv.with_modes(&[id]);
        let lik = ExpectedLikelihood::new(&m, &m, &ExactOptions::position(s.u0, s.r0)).unwrap();
        let a = lik.initial_alpha();
        let h = lik.evaluate(&a, true).hessian.unwrap();
        let t_id = 300.0;
        let (inv, _) = spd_inverse(&h).unwrap();
        let cov = Mat::<f64>::from_fn(inv.nrows(), inv.ncols(), |i, j| inv[(i, j)] / t_id);
        let mode = m.mode(id).unwrap();
        let w = mode.omega_rad_per_s;
        let sens = sensitivities(&m, lik.params(), w).unwrap();
        let rms = rms_sigma(&sens, &cov, None);
        let peak = mode.c_norm() * mode.b_norm() / (2.0 * mode.zeta * w * w);
        let snr = mode.c_norm().powi(2) * mode.b_norm().powi(2) / (4.0 * mode.zeta * w.powi(3)) * s.u0 / s.r0;
        let bound = (2.0 + 3.0 + 3.0f64).sqrt() * peak / (snr * t_id).sqrt();
        // The exact covariance includes the O(ζ) terms the bound drops: 1 % slack.
        assert!(rms <= 1.01 * bound, "mode {id}: rms {rms:e} > bound {bound:e}");
        assert!(
            rms >= bound / 3f64.sqrt() * 0.99,
            "mode {id}: rms {rms:e} < bound/√3 {:e}",
            bound / 3f64.sqrt()
        );
    }
}

/// (5-79a,b) with a trivial compensator K = 0: I + KG = I, both additive errors vanish, the
/// additive test holds everywhere and the multiplicative one is undefined (KG singular).
/// With K = k·I the additive loop error is k·σ_rms(ΔG).
#[test]
fn stability_tests_limits() {
    let m = advanced().with_modes(&[9, 10]);
    let lik = ExpectedLikelihood::new(&m, &m, &ExactOptions::position(4e-2, 1e-14)).unwrap();
    let h = lik.evaluate(&lik.initial_alpha(), true).hessian.unwrap();
    let (cov, _) = spd_inverse(&h).unwrap();
    let omega = [0.5, 1.99, 2.09, 5.0];
    let zero = |_: f64| Mat::<c64>::zeros(3, 3);
    let pts = stability_tests(&m, lik.params(), &cov, &zero, &omega).unwrap();
    for p in &pts {
        assert_eq!(p.rms_k_dg, 0.0);
        assert!((p.min_i_kg - 1.0).abs() < 1e-12 && p.additive_ok);
        assert!(p.rms_mult.is_nan() && !p.multiplicative_ok);
    }
    let k = 3.5;
    let kk = move |_: f64| Mat::<c64>::from_fn(3, 3, |i, j| if i == j { c64::new(k, 0.0) } else { c64::new(0.0, 0.0) });
    let pts = stability_tests(&m, lik.params(), &cov, &kk, &omega).unwrap();
    for p in &pts {
        assert!((p.rms_k_dg - k * p.rms_dg).abs() <= 1e-12 * p.rms_k_dg);
    }
}
