//! The certified Nyquist count on loops the flexible-structure cases do not exercise:
//! open-loop poles on the imaginary axis as realisations give them (rounded off the axis,
//! split double poles), rigid bodies in physical coordinates, and closed-loop poles
//! within the old indentation radius of open-loop axis poles. Each loop is either counted
//! right — the verdict of the closed-loop eigenvalues — or refused ("not certified");
//! none is miscounted.

use acoss_analyses::control::ControlError;
use acoss_analyses::control::ilas::{lead_lag, static_gain};
use acoss_analyses::control::nyquist::{NyquistOptions, closed_loop_eigen, nyquist};
use acoss_analyses::control::transfer::SsTransfer;
use acoss_analyses::lti::ss::StateSpace;
use faer::Mat;
use faer::linalg::solvers::DenseSolveCore;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn mat(rows: &[&[f64]]) -> Mat<f64> {
    Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

/// $x = T\xi$: $(TAT^{-1}, TB, CT^{-1}, D)$, the same transfer function in other
/// coordinates.
fn similar(g: &StateSpace, t: &Mat<f64>) -> StateSpace {
    let ti = t.partial_piv_lu().inverse();
    StateSpace::new(t * &g.a * &ti, t * &g.b, &g.c * &ti, g.d.clone()).unwrap()
}

fn random_t(rng: &mut ChaCha8Rng, n: usize) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| if i == j { 2.0 } else { 0.0 } + rng.random::<f64>() - 0.5)
}

/// The verdict of the count, which must agree with the eigenvalues, or `None` when the
/// count is refused. Marginal closed loops (eigenvalues on the axis) are not compared.
fn check(g: &StateSpace, k: &StateSpace, what: &str) -> Option<bool> {
    let (gt, kt) = (SsTransfer::new(g).unwrap(), SsTransfer::new(k).unwrap());
    let e = closed_loop_eigen(g, k).unwrap();
    match nyquist(&gt, &kt, &NyquistOptions::default()) {
        Ok(r) => {
            if e.marginal == 0 {
                assert_eq!(
                    r.closed_loop_unstable_poles, e.unstable as i64,
                    "{what}: Nyquist Z = {} but {} closed-loop eigenvalues are unstable (max Re {:e})",
                    r.closed_loop_unstable_poles, e.unstable, e.max_real_part
                );
                assert_eq!(r.stable, e.stable, "{what}");
            }
            Some(r.stable)
        }
        Err(ControlError::NotCertified(msg)) => {
            assert!(!msg.is_empty());
            None
        }
        Err(other) => panic!("{what}: {other}"),
    }
}

/// 1/s² in coordinates where the double pole at the origin comes out of the eigenvalue
/// routine as a pair split by rounding (±1e-8 or ±1e-8j): clustered at the origin and
/// counted, for a stabilising lead (s³ + 10s² + 4s + 4 is Hurwitz) and its negative.
#[test]
fn double_integrator_in_non_modal_coordinates() {
    let g0 = StateSpace::new(
        mat(&[&[0.0, 1.0], &[0.0, 0.0]]),
        mat(&[&[0.0], &[1.0]]),
        mat(&[&[1.0, 0.0]]),
        Mat::zeros(1, 1),
    )
    .unwrap();
    let k = lead_lag(4.0, 1.0, 10.0, 1).unwrap();
    let kneg = StateSpace {
        c: -&k.c,
        d: -&k.d,
        ..k.clone()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut split = 0;
    for trial in 0..20 {
        let g = similar(&g0, &random_t(&mut rng, 2));
        let p = acoss_analyses::lti::zeros::poles(&g.a).unwrap();
        if p.iter().any(|z| z.norm() > 0.0) {
            split += 1;
        }
        assert_eq!(
            check(&g, &k, &format!("trial {trial}, lead")),
            Some(true),
            "trial {trial}: poles {p:?}"
        );
        assert_eq!(check(&g, &kneg, &format!("trial {trial}, −lead")), Some(false));
    }
    assert!(split > 0, "no trial split the double pole: the test would not test it");
}

/// A free–free three-mass chain in physical coordinates (x, ẋ): a rigid-body double pole
/// at the origin split by rounding, and undamped modes at ±j√k, ±j√(3k). A force on mass
/// 1 with a lead on the position of mass 3 (non-collocated), at several gains and signs:
/// every count agrees with the eigenvalues or is refused.
#[test]
fn rigid_body_in_physical_coordinates() {
    let kk = 4.0;
    let kmat = [[kk, -kk, 0.0], [-kk, 2.0 * kk, -kk], [0.0, -kk, kk]];
    // ẋ = v, v̇ = −K x: the identity block couples x_i with v_i.
    let a = Mat::from_fn(6, 6, |i, j| match (i < 3, j < 3) {
        (true, false) if i == j - 3 => 1.0,
        (false, true) => -kmat[i - 3][j],
        _ => 0.0,
    });
    let b = Mat::from_fn(6, 1, |i, _| if i == 3 { 1.0 } else { 0.0 });
    let c = Mat::from_fn(1, 6, |_, j| if j == 2 { 1.0 } else { 0.0 });
    let g0 = StateSpace::new(a, b, c, Mat::zeros(1, 1)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut counted = 0;
    for gain in [0.01f64, 0.1, 1.0, -0.1] {
        for trial in 0..3 {
            let g = similar(&g0, &random_t(&mut rng, 6));
            // Lead with light damping of its own so the loop is strictly proper.
            let k = lead_lag(gain.abs(), 0.2, 20.0, 1).unwrap();
            let k = if gain < 0.0 {
                StateSpace {
                    c: -&k.c,
                    d: -&k.d,
                    ..k
                }
            } else {
                k
            };
            if check(&g, &k, &format!("gain {gain}, trial {trial}")).is_some() {
                counted += 1;
            }
        }
    }
    assert!(counted >= 6, "only {counted} of 12 loops were counted");
}

/// Undamped modes under a weak rate feedback: the closed-loop poles move by about
/// κ c b / 2 off the axis — within 1e-3 ω, the old fixed indentation radius — to the
/// right for positive feedback (unstable) and to the left for negative feedback (stable).
/// The count sees them (after shrinking the indentation) or refuses; it never calls the
/// destabilised loop stable.
#[test]
fn closed_loop_poles_next_to_open_loop_axis_poles() {
    // Two undamped modes at 1 and 2 rad/s and a rigid body, 2×2, rate outputs.
    let w = [0.0f64, 1.0, 2.0];
    let bm = [[1.0, 0.3], [0.5, -0.8], [0.2, 0.9]];
    let cm = [[0.7, 0.4], [0.6, -0.5], [-0.3, 0.8]];
    let n = 2 * w.len();
    let a = Mat::from_fn(n, n, |i, j| {
        let (k, r, c) = (i / 2, i % 2, j % 2);
        if j / 2 != k {
            0.0
        } else {
            match (r, c) {
                (0, 1) => 1.0,
                (1, 0) => -w[k] * w[k],
                _ => 0.0,
            }
        }
    });
    let b = Mat::from_fn(n, 2, |i, q| if i % 2 == 1 { bm[i / 2][q] } else { 0.0 });
    let c = Mat::from_fn(2, n, |p, j| if j % 2 == 1 { cm[j / 2][p] } else { 0.0 });
    let g = StateSpace::new(a, b, c, Mat::zeros(2, 2)).unwrap();
    for kappa in [1e-5, 1e-4] {
        // u = −Ky with K = −κI: positive rate feedback, negative damping.
        let destab = static_gain(-kappa, 2);
        let verdict = check(&g, &destab, &format!("κ = −{kappa}"));
        assert_ne!(verdict, Some(true), "κ = −{kappa}: a destabilised loop counted stable");
        let e = closed_loop_eigen(&g, &destab).unwrap();
        assert!(e.unstable > 0, "the test loop must be unstable");
        let stab = static_gain(kappa, 2);
        check(&g, &stab, &format!("κ = {kappa}"));
    }
    // The same plant under an 8-state observer-based compensator designed on a damped
    // copy of it: whatever the closed loop is, the count agrees or refuses.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..5 {
        let ak = Mat::from_fn(8, 8, |i, j| {
            if i == j {
                -0.5 - rng.random::<f64>()
            } else {
                0.2 * (rng.random::<f64>() - 0.5)
            }
        });
        let bk = Mat::from_fn(8, 2, |_, _| rng.random::<f64>() - 0.5);
        let ck = Mat::from_fn(2, 8, |_, _| 0.05 * (rng.random::<f64>() - 0.5));
        let k = StateSpace::new(ak, bk, ck, Mat::zeros(2, 2)).unwrap();
        check(&g, &k, "8-state compensator");
    }
}
