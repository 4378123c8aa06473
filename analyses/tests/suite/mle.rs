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
        (
            OutputKind::Position,
            false,
            Filter::Kalman {
                w0: 4e-4,
                from_rest: false,
            },
        ),
        (
            OutputKind::Rate,
            true,
            Filter::Kalman {
                w0: 4e-4,
                from_rest: false,
            },
        ),
        (
            OutputKind::Position,
            false,
            Filter::Kalman {
                w0: 4e-4,
                from_rest: true,
            },
        ),
        (
            OutputKind::Rate,
            true,
            Filter::Kalman {
                w0: 4e-4,
                from_rest: true,
            },
        ),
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
    let kf = DataCriterion::new(
        lay,
        &exp,
        r,
        Filter::Kalman {
            w0: 0.0,
            from_rest: true,
        },
    )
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
    for (filter, r0) in [
        (Filter::None, None),
        (
            Filter::Kalman {
                w0: 4e-14,
                from_rest: false,
            },
            Some(1e-20),
        ),
        (
            Filter::Kalman {
                w0: 4e-14,
                from_rest: true,
            },
            Some(1e-20),
        ),
    ] {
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

/// The segment composition of `covariance_sum` equals the plain recursion
/// $P_{k+1} = FP_kF^T + Q$ summed over $k < N$: a stable 5×5 system and a double
/// integrator (the rigid-body case, entries growing like $N^3$), for N = 1 … 1023.
/// Rounding: each of the ≈ 2 log₂N compositions adds a few ε relative (all terms PSD),
/// the recursion N ε; bound 1e-12 relative to the largest entry.
#[test]
fn covariance_sums_compose_exactly() {
    use acoss_analyses::mle::predict::covariance_sum;
    use faer::Mat;
    let stable = Mat::<f64>::from_fn(5, 5, |i, j| 0.15 * ((1 + 5 * i + 3 * j) as f64).sin());
    let rigid = Mat::<f64>::from_fn(2, 2, |i, j| [[1.0, 0.005], [0.0, 1.0]][i][j]);
    for f in [stable, rigid] {
        let n = f.nrows();
        let g = Mat::<f64>::from_fn(n, 1, |i, _| 1.0 / (1.0 + i as f64));
        let q = &g * g.transpose();
        for steps in [1usize, 2, 7, 64, 1000, 1023] {
            let fast = covariance_sum(&f, &q, steps);
            let (mut p, mut s) = (Mat::<f64>::zeros(n, n), Mat::<f64>::zeros(n, n));
            for _ in 0..steps {
                s += &p;
                p = &f * &p * f.transpose() + &q;
            }
            let scale = (0..n * n)
                .map(|k| s[(k / n, k % n)].abs())
                .fold(0.0, f64::max)
                .max(1e-300);
            let err = (0..n * n)
                .map(|k| (fast[(k / n, k % n)] - s[(k / n, k % n)]).abs())
                .fold(0.0, f64::max);
            assert!(err <= 1e-12 * scale, "N = {steps}: {err:e} of {scale:e}");
        }
    }
}

fn advanced_model() -> ModalModel {
    ModalModel::from_toml_str(acoss_assets::ACOSS2_ADVANCED.text).unwrap()
}

/// The finite-record prediction against the stationary one ([`predict`], spectral
/// quadrature) for the first 10 advanced modes (TS2, rate): the covariance of a record
/// that starts at rest grows monotonically to the stationary one (P_{k+1} − P_k =
/// F^kQF^kᵀ ⪰ 0), so the finite record is never more informative, σ_record ≥ σ_stationary
/// (to the quadrature's 1e-3), and tends to it as the record outgrows the 100 s time
/// constants: within 1 % at 20 000 s (transient share ≈ τ/2T ≈ 0.3 %).
#[test]
fn the_finite_record_prediction_tends_to_the_stationary_one() {
    use acoss_analyses::mle::predict::{predict, predict_record};
    use acoss_analyses::studies::records::{advanced_design, advanced_first};
    let truth = advanced_first(&advanced_model(), 10, OutputKind::Rate);
    for (seconds, lo, hi) in [(300.0, 0.999, 3.0), (20_000.0, 0.999, 1.01)] {
        let design = Design {
            duration_s: seconds,
            ..advanced_design()
        };
        let st = predict(&truth, &design).unwrap();
        let rec = predict_record(&truth, &design).unwrap();
        assert_eq!(st.layout.ids, rec.layout.ids);
        let mut worst: (f64, f64) = (f64::INFINITY, 0.0);
        for (a, b) in rec.sigma_r.iter().zip(&st.sigma_r) {
            let r = a / b;
            worst = (worst.0.min(r), worst.1.max(r));
            assert!((lo..=hi).contains(&r), "{seconds} s: σ_record/σ_stationary = {r}");
        }
        eprintln!("{seconds} s: σ_record/σ_stationary in [{}, {}]", worst.0, worst.1);
    }
}

/// A rigid-body mode's information grows with the record length by the power the
/// sensor and test signal give its sensitivity (ψ = c·z, z the rigid response to the
/// input): TS2 at rate level is the white test sample itself (∝ N), TS2 at position and
/// TS1 at rate are random walks (∝ N²), TS1 at position an integrated random walk
/// (∝ N⁴). Doubling 150 s → 300 s multiplies the diagonal information by 2, 4, 4, 16
/// (to 1 %: the lower-order terms of the exact sums are O(1/N)).
#[test]
fn rigid_body_information_grows_with_the_record_as_its_sensitivity_does() {
    use acoss_analyses::mle::predict::predict_record;
    use acoss_analyses::studies::records::advanced_with_rigid;
    let m = advanced_with_rigid(&advanced_model()).siso(0, 1).with_modes(&[1, 9]);
    assert_eq!(m.modes[0].omega_rad_per_s, 0.0);
    for (ts, out, factor) in [
        (TestSignal::Ts2, OutputKind::Rate, 2.0),
        (TestSignal::Ts2, OutputKind::Position, 4.0),
        (TestSignal::Ts1, OutputKind::Rate, 4.0),
        (TestSignal::Ts1, OutputKind::Position, 16.0),
    ] {
        let info = |seconds: f64| {
            let d = Design {
                duration_s: seconds,
                ..Design::report(ts, out)
            };
            let p = predict_record(&m.with_output_kind(out), &d).unwrap();
            // The rigid mode (id 1) has only its product cb free: parameter 0.
            assert_eq!(p.layout.ids[0].mode, 1);
            assert_eq!(p.layout.ids.iter().filter(|i| i.mode == 1).count(), 1);
            p.information[(0, 0)]
        };
        let r = info(300.0) / info(150.0);
        assert!(
            (r / factor - 1.0).abs() < 0.01,
            "{ts:?}/{out:?}: ×{r}, expected ×{factor}"
        );
    }
}

/// Rigid-body modes in the identification model: ω = ζ = 0 held, b and c identified;
/// a noise-free record of a rigid body and two flexible modes (advanced, 3×3, TS1 and
/// position — information ∝ N⁴ — and TS2 and rate) gives the truth to 1e-6 from b, c 20 %
/// off, without the filter and with it at position level (the filter of a rigid body needs
/// its position observed: at rate level it refuses with a message).
#[test]
fn rigid_body_coefficients_from_a_noise_free_record() {
    use acoss_analyses::studies::records::advanced_with_rigid;
    let truth = advanced_with_rigid(&advanced_model()).with_modes(&[1, 2, 9, 10]);
    for (ts, out) in [
        (TestSignal::Ts1, OutputKind::Position),
        (TestSignal::Ts2, OutputKind::Rate),
    ] {
        let t = truth.with_output_kind(out);
        let design = Design {
            duration_s: 60.0,
            r0: 0.0,
            w0: 0.0,
            ..Design::report(ts, out)
        };
        let exp = simulate(&t, &design).unwrap();
        let start = perturbed(&t, 0.002, 0.05, 0.2);
        let lay = Layout::new(&start, None, None).unwrap();
        assert!(
            lay.ids
                .iter()
                .filter(|i| i.mode == 1)
                .all(|i| matches!(i.kind, ParamKind::B(_) | ParamKind::C(_))),
            "rigid-body mode: influence coefficients only"
        );
        let tv = truth_values(&t, &lay);
        // Errors relative to the parameter, or for an influence coefficient to the mode's
        // largest free coefficient (the rigid rotations have exact zeros, modes 9 and 10
        // elements 1e-7 of their vectors' size).
        let size: Vec<f64> = lay
            .ids
            .iter()
            .zip(&tv)
            .map(|(id, v)| match id.kind {
                ParamKind::B(_) | ParamKind::C(_) => lay
                    .ids
                    .iter()
                    .zip(&tv)
                    .filter(|(j, _)| j.mode == id.mode && matches!(j.kind, ParamKind::B(_) | ParamKind::C(_)))
                    .map(|(_, w)| w.unwrap().abs())
                    .fold(0.0, f64::max),
                _ => v.unwrap().abs(),
            })
            .collect();
        let max_rel_error = |est: &[f64], tv: &[Option<f64>]| {
            est.iter()
                .zip(tv)
                .zip(&size)
                .map(|((e, t), s)| (e - t.unwrap()).abs() / s)
                .fold(0.0, f64::max)
        };
        let oe = identify(&exp, &start, &IdentifyOptions::output_error()).unwrap();
        let e = max_rel_error(&oe.estimate, &tv);
        assert!(e < 1e-6, "{ts:?}/{out:?} output error: {e:e}");
        let kal = IdentifyOptions {
            filter: Filter::Kalman {
                w0: 1e-12 * design.u0,
                from_rest: true,
            },
            r0: Some(1e-20),
            ..IdentifyOptions::output_error()
        };
        match (out, identify(&exp, &start, &kal)) {
            (OutputKind::Position, Ok(k)) => {
                let e = max_rel_error(&k.estimate, &tv);
                assert!(e < 1e-6, "{ts:?}/{out:?} Kalman: {e:e}");
            }
            (OutputKind::Rate, Err(err)) => {
                let msg = err.to_string();
                assert!(msg.contains("rigid"), "{msg}");
            }
            (o, r) => panic!("{o:?}: unexpected {:?}", r.map(|k| k.estimate)),
        }
    }
}

/// The finite-record information is the expectation of a record's own information: the
/// mean of 40 records' Gauss–Newton information at the truth (`information_spread`)
/// against `predict_record`, diagonal by diagonal, within 4 standard errors of the mean
/// (from the records' own spread). Two rigid-body modes and the close pair 9/10 of the
/// advanced concept, TS2 and rate, 120 s. The spread prediction is never below the
/// expected-information bound by more than sampling (Jensen: E[F⁻¹] ⪰ E[F]⁻¹).
#[test]
fn the_finite_record_information_is_the_mean_record_information() {
    use acoss_analyses::mle::predict::{information_spread, predict_record};
    use acoss_analyses::studies::records::{advanced_design, advanced_with_rigid};
    let truth = advanced_with_rigid(&advanced_model()).with_modes(&[1, 2, 9, 10]);
    let design = Design {
        duration_s: 120.0,
        ..advanced_design()
    };
    let pr = predict_record(&truth, &design).unwrap();
    let sp = information_spread(&truth, &design, 40, 7).unwrap();
    assert_eq!(pr.layout.ids, sp.layout.ids);
    let m = sp.records as f64;
    let mut worst = 0.0f64;
    for p in 0..pr.layout.n_params() {
        let xs: Vec<f64> = sp.diagonals.iter().map(|d| d[p]).collect();
        let mean = xs.iter().sum::<f64>() / m;
        let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m - 1.0)).sqrt();
        let z = (mean - pr.information[(p, p)]) / (sd / m.sqrt()).max(1e-12 * mean);
        worst = worst.max(z.abs());
        assert!(
            z.abs() < 4.0,
            "{:?}: mean {mean:e}, predicted {:e}, {z} SE",
            pr.layout.ids[p],
            pr.information[(p, p)]
        );
        assert!(
            sp.sigma[p] >= 0.9 * pr.sigma_r[p],
            "{:?}: spread σ below the bound",
            pr.layout.ids[p]
        );
    }
    eprintln!("largest deviation {worst:.2} SE");
}

/// The filter from rest (`Filter::Kalman { from_rest: true }`) is the time-varying Kalman
/// filter from x̂₀ = 0, P₀ = 0 for the whole record: equal to a plain scalar recursion
/// written here independently (SISO, one mode, position: S_k = c²P₁₁ + R_d,
/// K_k = AP_kcᵀ/S_k, P_{k+1} = AP_kAᵀ + BW_dBᵀ − K_kS_kK_kᵀ) to 1e-13 of |I| (rounding of a
/// 60 000-term sum), at the truth and off it. It differs from the steady-state filter's
/// value (the record, the roll axis with W = 0.01 U₁, 300 s, has a covariance still
/// 1.4e-4 from its steady state at the end). Its gradient is checked in
/// `gradients_are_exact`.
#[test]
fn the_filter_from_rest_is_the_time_varying_filter() {
    use acoss_analyses::mle::criterion::sample_with_sensitivities;
    use acoss_analyses::studies::records::roll_axis;
    let base = ModalModel::from_toml_str(acoss_assets::ACOSS2_BASELINE.text).unwrap();
    let truth = roll_axis(&base);
    let start = truth.with_modes(&[9]);
    let (b, c) = (start.modes[0].b[0], start.modes[0].c[0]);
    let design = Design::report(TestSignal::Ts1, OutputKind::Position);
    let exp = simulate(&truth, &design).unwrap();
    let (w0, dt) = (0.01 * design.u0, exp.sample_time_s);
    let (wd, rd) = (w0 / dt, design.r0 / dt);
    let plain = |w: f64, z: f64| {
        let s = sample_with_sensitivities(w * w, 2.0 * z * w, dt).unwrap();
        let (a, bb) = (s.a, [s.b[0] * b, s.b[1] * b]);
        let (mut p, mut x, mut sum) = ([[0.0f64; 2]; 2], [0.0f64; 2], 0.0);
        for k in 0..exp.n_samples() {
            let e = exp.y[k] - c * x[0];
            let sk = c * c * p[0][0] + rd;
            let kk = [
                (a[0][0] * p[0][0] + a[0][1] * p[1][0]) * c / sk,
                (a[1][0] * p[0][0] + a[1][1] * p[1][0]) * c / sk,
            ];
            sum += 0.5 * sk.ln() + 0.5 * e * e / sk;
            let u = exp.u[k];
            x = [
                a[0][0] * x[0] + a[0][1] * x[1] + bb[0] * u + kk[0] * e,
                a[1][0] * x[0] + a[1][1] * x[1] + bb[1] * u + kk[1] * e,
            ];
            let mut pn = [[0.0; 2]; 2];
            for i in 0..2 {
                for j in 0..2 {
                    let apa: f64 = (0..2)
                        .map(|l| (0..2).map(|m| a[i][l] * p[l][m] * a[j][m]).sum::<f64>())
                        .sum();
                    pn[i][j] = apa + bb[i] * bb[j] * wd - kk[i] * sk * kk[j];
                }
            }
            p = pn;
        }
        sum / exp.n_samples() as f64
    };
    let free = [FreeKind::Omega2, FreeKind::TwoZetaOmega];
    let lay = Layout::new(&start, Some(&free), None).unwrap();
    let crit = |from_rest| DataCriterion::new(lay.clone(), &exp, vec![rd], Filter::Kalman { w0, from_rest }).unwrap();
    let (rest, steady) = (crit(true), crit(false));
    for (w, z) in [(1.9936, 0.005), (1.99, 0.008), (2.0, 0.002)] {
        let a = [w * w, 2.0 * z * w];
        let (x, y) = (rest.value_at(&a), plain(w, z));
        assert!((x - y).abs() <= 1e-13 * y.abs(), "ω {w}, ζ {z}: {x} against {y}");
        let s = steady.value_at(&a);
        assert!(
            (x - s).abs() > 1e-6 * y.abs(),
            "ω {w}, ζ {z}: from rest {x}, steady {s}"
        );
    }
}
