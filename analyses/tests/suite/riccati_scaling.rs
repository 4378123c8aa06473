//! Badly scaled and singular Riccati problems: a 12-state, 2-input random system in
//! coordinates scaled by 2^±20 (entries spanning ~1e-12..1e12) is solved after symplectic
//! balancing and agrees with the solution of the unscaled problem; a mode on the
//! stability boundary that the input cannot move is refused with that reason.

use acoss_analyses::linalg::LinalgError;
use acoss_analyses::linalg::riccati::{care, dare};
use faer::Mat;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

struct Problem {
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
}

fn random(rng: &mut ChaCha8Rng, m: usize, n: usize) -> Mat<f64> {
    Mat::from_fn(m, n, |_, _| rng.random::<f64>() - 0.5)
}

/// The problem in coordinates x = D x̃ with D = diag(2^k), k ∈ −20..=20: A = D A₀ D⁻¹,
/// B = D B₀, Q = D⁻¹ Q₀ D⁻¹, whose solution is X = D⁻¹ X₀ D⁻¹.
fn scaled(p: &Problem, d: &[f64]) -> Problem {
    let n = d.len();
    Problem {
        a: Mat::from_fn(n, n, |i, j| p.a[(i, j)] * d[i] / d[j]),
        b: Mat::from_fn(n, p.b.ncols(), |i, j| p.b[(i, j)] * d[i]),
        q: Mat::from_fn(n, n, |i, j| p.q[(i, j)] / (d[i] * d[j])),
        r: p.r.clone(),
    }
}

fn problem(seed: u64, discrete: bool) -> (Problem, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = 12;
    let mut a = random(&mut rng, n, n);
    if discrete {
        let rho = a.eigenvalues().unwrap().iter().map(|z| z.norm()).fold(0.0, f64::max);
        a = &a * (1.2 / rho);
    }
    let b = random(&mut rng, n, 2);
    let c = random(&mut rng, 3, n);
    let q = c.transpose() * &c + Mat::<f64>::identity(n, n) * 1e-2;
    let d: Vec<f64> = (0..n)
        .map(|_| 2f64.powi((rng.random::<f64>() * 41.0).floor() as i32 - 20))
        .collect();
    (
        Problem {
            a,
            b,
            q,
            r: Mat::identity(2, 2),
        },
        d,
    )
}

/// max |D X D − X₀| / ‖X₀‖.
fn mismatch(x: &Mat<f64>, x0: &Mat<f64>, d: &[f64]) -> f64 {
    let n = d.len();
    let mut e = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            e = e.max((x[(i, j)] * d[i] * d[j] - x0[(i, j)]).abs());
        }
    }
    e / x0.norm_l2()
}

/// The balanced solve reproduces the unscaled solution to 1e-9 relative: the problem is
/// well conditioned (Byers estimate in the diagnostics, below 1e4 here), so the only loss
/// is the rounding of the scaled data, about κ·u.
#[test]
fn care_and_dare_on_2_pow_20_scaled_systems() {
    for seed in [1, 2, 3] {
        let (p0, d) = problem(seed, false);
        let span = d.iter().copied().fold(0.0, f64::max) / d.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(span >= 2f64.powi(30), "seed {seed}: scales span only {span:e}");
        let s0 = care(&p0.a, &p0.b, &p0.q, &p0.r, None).unwrap();
        let ps = scaled(&p0, &d);
        let s = care(&ps.a, &ps.b, &ps.q, &ps.r, None).unwrap_or_else(|e| panic!("seed {seed}: CARE {e}"));
        assert!(s.diagnostics.balancing.1 / s.diagnostics.balancing.0 > 2f64.powi(20));
        let e = mismatch(&s.x, &s0.x, &d);
        assert!(
            e < 1e-9,
            "seed {seed}: CARE mismatch {e:e} (cond {:e})",
            s0.diagnostics.condition_estimate
        );
        assert!(s.diagnostics.closed_loop_stability < 0.0);
        assert!(s.diagnostics.abs_residual.is_finite());

        let (p0, d) = problem(seed, true);
        let s0 = dare(&p0.a, &p0.b, &p0.q, &p0.r, None).unwrap();
        let ps = scaled(&p0, &d);
        let s = dare(&ps.a, &ps.b, &ps.q, &ps.r, None).unwrap_or_else(|e| panic!("seed {seed}: DARE {e}"));
        let e = mismatch(&s.x, &s0.x, &d);
        assert!(e < 1e-9, "seed {seed}: DARE mismatch {e:e}");
        assert!(s.diagnostics.closed_loop_stability < 1.0);
    }
}

/// An undamped mode the input cannot reach: the CARE is refused as "not stabilisable …
/// on the imaginary axis", not as an unstable mode; the DARE analogue (a rotation) on the
/// unit circle.
#[test]
fn boundary_modes_are_refused_with_the_reason() {
    // Mode 1: undamped oscillator, uncontrollable (B has no component on it). Mode 2: a
    // stable controllable first-order state.
    let a = Mat::from_fn(3, 3, |i, j| [[0.0, 1.0, 0.0], [-4.0, 0.0, 0.0], [0.0, 0.0, -1.0]][i][j]);
    let b = Mat::from_fn(3, 1, |i, _| if i == 2 { 1.0 } else { 0.0 });
    let q = Mat::<f64>::identity(3, 3);
    let r = Mat::<f64>::identity(1, 1);
    match care(&a, &b, &q, &r, None) {
        Err(LinalgError::NoStabilizingSolution { reason }) => {
            assert!(reason.contains("imaginary axis"), "{reason}");
            assert!(!reason.contains("unstable mode"), "{reason}");
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    let (c, s) = (0.4f64.cos(), 0.4f64.sin());
    let ad = Mat::from_fn(3, 3, |i, j| [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 0.5]][i][j]);
    match dare(&ad, &b, &q, &r, None) {
        Err(LinalgError::NoStabilizingSolution { reason }) => {
            assert!(reason.contains("unit circle"), "{reason}");
            assert!(!reason.contains("0 iterations"), "{reason}");
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}
