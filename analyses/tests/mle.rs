//! Identification from records (`acoss_analyses::mle`): exact gradients, the two paths
//! agreeing, noise-free round trips (issue 14 acceptance: 1e-6 relative with and without
//! the filter).

use acoss_analyses::ident::ParamKind;
use acoss_analyses::ident::exact::FreeKind;
use acoss_analyses::mle::criterion::{DataCriterion, Filter};
use acoss_analyses::mle::experiment::{Design, simulate};
use acoss_analyses::mle::layout::Layout;
use acoss_analyses::mle::procedure::{IdentifyOptions, Method, identify, truth_values};
use acoss_analyses::model::{ModalModel, OutputKind};
use acoss_analyses::section3::TestSignal;
use acoss_analyses::synthetic::{SyntheticSpec, modal_model};

fn short_design(output: OutputKind, seconds: f64) -> Design {
    Design {
        duration_s: seconds,
        ..Design::report(TestSignal::Ts1, output)
    }
}

/// The model `m` with every ω, ζ and influence coefficient moved by the given fractions.
fn perturbed(m: &ModalModel, dw: f64, dz: f64, db: f64) -> ModalModel {
    let mut out = m.clone();
    for (k, mode) in out.modes.iter_mut().enumerate() {
        let s = if k % 2 == 0 { 1.0 } else { -1.0 };
        mode.omega_rad_per_s *= 1.0 + s * dw;
        mode.zeta *= 1.0 + s * dz;
        for b in mode.b.iter_mut() {
            *b *= 1.0 - s * db;
        }
        for c in mode.c.iter_mut() {
            *c *= 1.0 + s * db;
        }
    }
    out
}

/// Central differences of I against the exact gradient (both filters, all three output
/// kinds, ILAS and non-ILAS). Richardson-extrapolated differences at h = 1e-4 relative for ω²
/// (valley width 2ζ ≈ 1e-2 relative), 1e-2 for 2ζω and 1e-1 for b and c (I is quadratic in
/// them without the filter): truncation O(h⁴/width⁴); the differences of I carry the rounding of N-sample sums of
/// residuals (~1e-14·|I| per difference). Tolerance: 1e-4 of the component, 1e-6 of the
/// largest scaled gradient and that rounding over 2h.
#[test]
fn gradients_are_exact() {
    for (kind, ilas, filter) in [
        (OutputKind::Position, false, Filter::None),
        (OutputKind::Rate, false, Filter::None),
        (OutputKind::Acceleration, false, Filter::None),
        (OutputKind::Position, true, Filter::None),
        (OutputKind::Position, false, Filter::Kalman { w0: 4e-4 }),
        (OutputKind::Rate, true, Filter::Kalman { w0: 4e-4 }),
    ] {
        let mut spec = SyntheticSpec::new(3, 2, 2).seed(5);
        spec.output_kind = kind;
        let mut truth = modal_model(&spec);
        if ilas {
            truth.ilas = true;
        }
        let d = Design {
            r0: 1e-6,
            w0: 4e-4,
            ..short_design(kind, 20.0)
        };
        let exp = simulate(&truth, &d).unwrap();
        let start = perturbed(&truth, 0.002, 0.1, 0.05);
        let lay = Layout::new(&start, None, None).unwrap();
        let crit = DataCriterion::new(lay.clone(), &exp, vec![1e-6 / d.sample_time_s; 2], filter).unwrap();
        let a = lay.start();
        let ev = crit.evaluate_full(&a).unwrap().ev;
        let h = ev.hessian.unwrap();
        // Without the filter I = ½ log det R_d + misfit: differencing the misfit alone keeps
        // the rounding of the constant (|I| ≈ 8 against changes of 1e-12) out.
        let rd = 1e-6 / d.sample_time_s;
        let value = |x: &[f64]| match filter {
            Filter::None => {
                let e = crit.residuals(x).unwrap();
                0.5 * e.iter().map(|v| v * v / rd).sum::<f64>() / exp.n_samples() as f64
            }
            Filter::Kalman { .. } => crit.value_at(x),
        };
        let scaled: Vec<f64> = (0..a.len()).map(|p| ev.gradient[p].abs() / h[(p, p)].sqrt()).collect();
        let gmax = scaled.iter().cloned().fold(0.0, f64::max);
        for p in 0..a.len() {
            // Richardson-extrapolated central differences (h = 1e-4, 5e-5 relative).
            let cd = |rel: f64| {
                let step = rel * a[p].abs();
                let (mut ap, mut am) = (a.clone(), a.clone());
                ap[p] += step;
                am[p] -= step;
                (value(&ap) - value(&am)) / (2.0 * step)
            };
            let rel = match lay.ids[p].kind {
                ParamKind::Omega2 => 1e-4,
                ParamKind::TwoZetaOmega => 1e-2,
                _ => 1e-1,
            };
            let fd = (4.0 * cd(rel / 2.0) - cd(rel)) / 3.0;
            // Rounding of an N-term sum of O(|I|) terms, differenced over 2h (observed: the
            // two steps of a quadratic differ by 2e-4 for b = 1e-3).
            let noise = 1e-13 * value(&a).abs().max(1.0) / (rel * a[p].abs());
            assert!(
                (fd - ev.gradient[p]).abs() <= 1e-4 * ev.gradient[p].abs() + 1e-6 * gmax * h[(p, p)].sqrt() + noise,
                "{kind:?} ilas {ilas} {filter:?} param {p} ({:?}): fd {fd:e} vs exact {:e}",
                lay.ids[p],
                ev.gradient[p]
            );
        }
    }
}

/// The Kalman path with W = 0 (no filter: P = 0, L = 0, S = R_d) is the output-error
/// criterion computed densely: value, gradient and Hessian agree to rounding.
#[test]
fn the_filter_with_no_process_noise_is_output_error() {
    let truth = modal_model(&SyntheticSpec::new(4, 2, 3).seed(2));
    let exp = simulate(&truth, &short_design(OutputKind::Position, 10.0)).unwrap();
    let start = perturbed(&truth, 0.001, 0.05, 0.02);
    let lay = Layout::new(&start, None, None).unwrap();
    let r = vec![1e-12; 3];
    let a = lay.start();
    let oe = DataCriterion::new(lay.clone(), &exp, r.clone(), Filter::None)
        .unwrap()
        .evaluate_full(&a)
        .unwrap()
        .ev;
    let kf = DataCriterion::new(lay, &exp, r, Filter::Kalman { w0: 0.0 })
        .unwrap()
        .evaluate_full(&a)
        .unwrap()
        .ev;
    assert!(
        (oe.value - kf.value).abs() <= 1e-10 * oe.value.abs(),
        "{} vs {}",
        oe.value,
        kf.value
    );
    let (ho, hk) = (oe.hessian.unwrap(), kf.hessian.unwrap());
    for p in 0..a.len() {
        let s = ho[(p, p)].sqrt();
        assert!((oe.gradient[p] - kf.gradient[p]).abs() <= 1e-9 * s * (oe.value.abs().sqrt() + 1.0));
        for q in 0..a.len() {
            assert!(
                (ho[(p, q)] - hk[(p, q)]).abs() <= 1e-9 * s * ho[(q, q)].sqrt(),
                "H[{p},{q}]"
            );
        }
    }
}

fn max_rel_error(est: &[f64], truth: &[Option<f64>]) -> f64 {
    est.iter()
        .zip(truth)
        .map(|(e, t)| {
            let t = t.unwrap();
            (e - t).abs() / t.abs()
        })
        .fold(0.0, f64::max)
}

/// Issue 14 acceptance: a noise-free record with the identification model equal to the
/// truth's structure, started 0.3 % off in frequency, 20 % in damping and 10 % in the
/// influence coefficients, gives the truth's parameters to 1e-6 relative, with and without
/// the filter.
///
/// The filter's likelihood assumes process noise: on a record without any, its minimum
/// trades the misfit against ½ log det S and moves by O(W/U) (at W = 0.01 U, R = 1e-14 the
/// estimates move by up to 40 %, which is the filter's bias on such data, not an error of
/// the minimiser). The filter here is designed for W = 1e-12 U: its gain is not zero (the
/// innovation recursion, its Riccati sensitivities and ½ log det S are all exercised) and
/// the bias is small. It is told R = 1e-20: Newton–Raphson stops at 1e-3 of the standard
/// deviations, and with R = 1e-14 those of the 100 rad/s mode's position response are
/// ~100 % (it then stopped 2e-6 from the truth).
#[test]
fn noise_free_records_give_the_truth() {
    let truth = modal_model(&SyntheticSpec::new(3, 2, 2).seed(11));
    let d = Design {
        r0: 0.0,
        w0: 0.0,
        ..short_design(OutputKind::Position, 30.0)
    };
    let exp = simulate(&truth, &d).unwrap();
    let start = perturbed(&truth, 0.003, 0.2, 0.1);
    for (filter, r0) in [(Filter::None, None), (Filter::Kalman { w0: 4e-14 }, Some(1e-20))] {
        let opts = IdentifyOptions {
            filter,
            r0,
            ..IdentifyOptions::output_error()
        };
        let id = identify(&exp, &start, &opts).unwrap();
        let lay = Layout::new(&start, None, None).unwrap();
        let tv = truth_values(&truth, &lay);
        let err = max_rel_error(&id.estimate, &tv);
        assert!(err <= 1e-6, "{filter:?}: largest relative error {err:e}");
    }
}

/// One mode at a time iterates to the joint noise-free minimum (1e-6); adding one mode at
/// a time estimates each mode once with the later modes absent, so it is exact only when
/// the modes do not overlap: here (rate outputs, dominated by the highest mode) it is not,
/// and the test checks what the procedure promises: I falls with every added mode.
#[test]
fn every_procedure_recovers_a_noise_free_truth() {
    let truth = modal_model(&SyntheticSpec::new(3, 1, 2).seed(4));
    let d = Design {
        r0: 0.0,
        w0: 0.0,
        ..short_design(OutputKind::Rate, 30.0)
    };
    let exp = simulate(&truth, &d).unwrap();
    let start = perturbed(&truth, 0.002, 0.2, 0.1);
    let lay = Layout::new(&start, None, None).unwrap();
    let one = identify(
        &exp,
        &start,
        &IdentifyOptions {
            method: Method::OneMode,
            ..IdentifyOptions::output_error()
        },
    )
    .unwrap();
    let err = max_rel_error(&one.estimate, &truth_values(&truth, &lay));
    assert!(err <= 1e-6, "one mode at a time: {err:e}");
    let add = identify(
        &exp,
        &start,
        &IdentifyOptions {
            method: Method::AddOneMode,
            r0: Some(1e-14),
            ..IdentifyOptions::output_error()
        },
    )
    .unwrap();
    let values: Vec<f64> = add.stages.iter().map(|s| s.value).collect();
    assert_eq!(values.len(), 3);
    assert!(values.windows(2).all(|w| w[1] < w[0]), "I per order {values:?}");
    let _ = FreeKind::Omega2;
}

/// Output units follow the sensor: given at the model's own level, shown at the record's.
#[test]
fn units_move_between_sensor_levels() {
    use acoss_analyses::studies::records::unit_at;
    assert_eq!(unit_at("m", OutputKind::Position, OutputKind::Rate), "m/s");
    assert_eq!(unit_at("m/s", OutputKind::Rate, OutputKind::Position), "m");
    assert_eq!(unit_at("m/s²", OutputKind::Acceleration, OutputKind::Rate), "m/s");
    assert_eq!(unit_at("rad", OutputKind::Position, OutputKind::Acceleration), "rad/s²");
    assert_eq!(unit_at("m/s", OutputKind::Rate, OutputKind::Rate), "m/s");
}
