//! The SLICOT Riccati benchmark collections CAREX (BB01AD) and DAREX (BB02AD), solved by
//! acoss's CARE (sign function + Newton–Kleinman) and DARE (doubling + Newton–Hewer).
//!
//! Data files are in `tests/data/slicot/` (BSD-3 licence beside them); the parts of each
//! example that BB01AD/BB02AD set in code (weights, identity factors, parameters) are
//! reproduced below with the example number NR = group.example. Examples with a known
//! exact solution are compared with it.
//!
//! # Acceptance
//! * relative residual ≤ 1e-12 (scaling in `acoss_analyses::linalg::riccati`), except
//!   where a reason is stated next to the example;
//! * where the exact solution is known, ‖X − X_exact‖_F/‖X_exact‖_F ≤ 1e-12 + 1e3·κ̂·u
//!   (the forward accuracy a backward-stable method can promise, with κ̂ acoss's
//!   condition estimate);
//! * the examples the collections call ill-conditioned at their default parameters must
//!   be reported so: κ̂ ≥ 1e8;
//! * examples with a singular control weighting R (DAREX 1.1, 1.4) must be rejected with
//!   a typed error naming R: the doubling method needs G = BR⁻¹Bᵀ (SLICOT solves them
//!   with the extended symplectic pencil instead).
//!
//! The measured residuals, condition estimates and errors are printed (`--nocapture`).

use acoss_analyses::linalg::LinalgError;
use acoss_analyses::linalg::riccati::{RiccatiSolution, care, care_g, dare, dare_g};
use faer::Mat;
use std::path::PathBuf;

fn data(name: &str) -> Vec<f64> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/slicot")
        .join(name);
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    text.split_whitespace()
        .map(|t| fortran_number(t).unwrap_or_else(|| panic!("{name}: `{t}` is not a number")))
        .collect()
}

/// Fortran list-directed real: `D`/`d` exponents, and a signed exponent without a letter
/// (`0.12317-02` = 0.12317E-02), which BB012091.dat uses.
fn fortran_number(t: &str) -> Option<f64> {
    let mut s = t.replace(['D', 'd'], "E");
    if !s.contains(['E', 'e'])
        && let Some(k) = s[1..].find(['+', '-'])
    {
        s.insert(k + 1, 'E');
    }
    s.parse().ok()
}

/// Reads matrices row by row from a flat list.
struct Reader {
    v: Vec<f64>,
    pos: usize,
}

impl Reader {
    fn new(name: &str) -> Self {
        Reader { v: data(name), pos: 0 }
    }
    fn next(&mut self) -> f64 {
        let x = self.v[self.pos];
        self.pos += 1;
        x
    }
    fn rows(&mut self, r: usize, c: usize) -> Mat<f64> {
        let mut m = Mat::zeros(r, c);
        for i in 0..r {
            for j in 0..c {
                m[(i, j)] = self.next();
            }
        }
        m
    }
    fn done(&self) {
        assert_eq!(self.pos, self.v.len(), "not all numbers of the data file were used");
    }
}

fn diag(v: &[f64]) -> Mat<f64> {
    Mat::from_fn(v.len(), v.len(), |i, j| if i == j { v[i] } else { 0.0 })
}

fn eye(n: usize) -> Mat<f64> {
    Mat::identity(n, n)
}

fn sym_from(rows: &[&[f64]]) -> Mat<f64> {
    Mat::from_fn(rows.len(), rows.len(), |i, j| rows[i][j])
}

/// V = I − (2/3)·11ᵀ (3×3 symmetric orthogonal), used by CAREX 2.6 and DAREX 2.4.
fn v3() -> Mat<f64> {
    let t = 2.0 / 3.0;
    Mat::from_fn(3, 3, |i, j| if i == j { 1.0 - t } else { -t })
}

struct Outcome {
    name: String,
    n: usize,
    rel_residual: f64,
    cond: f64,
    err: Option<f64>,
}

fn rel_err(x: &Mat<f64>, exact: &Mat<f64>) -> f64 {
    (x - exact).norm_l2() / exact.norm_l2()
}

fn judge(name: &str, sol: RiccatiSolution, exact: Option<&Mat<f64>>) -> Outcome {
    judge_with(name, sol, exact, 1e-12, "")
}

/// `max_residual` above 1e-12 only with a stated reason.
fn judge_with(name: &str, sol: RiccatiSolution, exact: Option<&Mat<f64>>, max_residual: f64, reason: &str) -> Outcome {
    assert!(
        max_residual <= 1e-12 || !reason.is_empty(),
        "a looser residual bound needs its reason"
    );
    let d = &sol.diagnostics;
    let err = exact.map(|e| rel_err(&sol.x, e));
    let o = Outcome {
        name: name.into(),
        n: sol.x.nrows(),
        rel_residual: d.rel_residual,
        cond: d.condition_estimate,
        err,
    };
    eprintln!(
        "{:<44} n = {:>3}  rel.res = {:9.2e}  κ̂ = {:9.2e}  err = {}  ({} it, {} Newton){}",
        o.name,
        o.n,
        o.rel_residual,
        o.cond,
        o.err.map_or("    —    ".to_string(), |e| format!("{e:9.2e}")),
        d.iterations,
        d.refinement_steps,
        if reason.is_empty() {
            String::new()
        } else {
            format!("  [{reason}]")
        }
    );
    assert!(
        o.rel_residual <= max_residual,
        "{name}: relative residual {:e} > {max_residual:e}",
        o.rel_residual
    );
    if let Some(e) = o.err {
        // A backward-stable solver can promise a forward error of order κ·u.
        let bound = 1e-12 + 1e3 * o.cond * f64::EPSILON;
        assert!(
            e <= bound,
            "{name}: error {e:e} against the exact solution exceeds 1e-12 + 1e3·κ̂·u = {bound:e}"
        );
    }
    o
}

fn expect_ill(o: &Outcome) {
    assert!(
        o.cond >= 1e8,
        "{}: the benchmark is ill-conditioned but κ̂ = {:e}",
        o.name,
        o.cond
    );
}

// ---------------------------------------------------------------------------------------
// CAREX (BB01AD): 0 = Q + AᵀX + XA − XGX.

#[test]
fn carex_group1_fixed_size() {
    // 1.1 Laub 1979 Ex. 1: A = [0 1; 0 0], B = e2, Q = diag(1, 2), R = 1; X = [2 1; 1 2].
    let a = sym_from(&[&[0.0, 1.0], &[0.0, 0.0]]);
    let b = Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]);
    let x = sym_from(&[&[2.0, 1.0], &[1.0, 2.0]]);
    judge(
        "CAREX 1.1 Laub 1979 Ex.1",
        care(&a, &b, &diag(&[1.0, 2.0]), &eye(1), None).unwrap(),
        Some(&x),
    );

    // 1.2 Arnold/Laub 1984 Ex.1: A = [4 3; −4.5 −3.5], B = [1; −1], Q = [9 6; 6 4], R = 1;
    // X = (1 + √2)·[9 6; 6 4].
    let a = Mat::from_fn(2, 2, |i, j| [[4.0, 3.0], [-4.5, -3.5]][i][j]);
    let b = Mat::from_fn(2, 1, |i, _| [1.0, -1.0][i]);
    let q = sym_from(&[&[9.0, 6.0], &[6.0, 4.0]]);
    let x = &q * (1.0 + 2f64.sqrt());
    judge(
        "CAREX 1.2 Arnold/Laub 1984 Ex.1",
        care(&a, &b, &q, &eye(1), None).unwrap(),
        Some(&x),
    );

    // 1.3 Laub 1979 Ex.4 (BB01103.dat: A 4×4, B 4×2, Q 4×4), R = I.
    let mut r = Reader::new("BB01103.dat");
    let (a, b, q) = (r.rows(4, 4), r.rows(4, 2), r.rows(4, 4));
    r.done();
    judge("CAREX 1.3 (BB01103)", care(&a, &b, &q, &eye(2), None).unwrap(), None);

    // 1.4 Laub 1979 Ex.6 (BB01104.dat: A 8×8, B 8×2, Q 8×8), R = I.
    let mut r = Reader::new("BB01104.dat");
    let (a, b, q) = (r.rows(8, 8), r.rows(8, 2), r.rows(8, 8));
    r.done();
    judge("CAREX 1.4 (BB01104)", care(&a, &b, &q, &eye(2), None).unwrap(), None);

    // 1.5 (BB01105.dat: A 9×9, B 9×3), C = W = R = I: Q = I.
    let mut r = Reader::new("BB01105.dat");
    let (a, b) = (r.rows(9, 9), r.rows(9, 3));
    r.done();
    judge(
        "CAREX 1.5 (BB01105)",
        care(&a, &b, &eye(9), &eye(3), None).unwrap(),
        None,
    );

    // 1.6 (BB01106.dat: A 30×30, B 30×3, C 5×30), W = R = I: Q = CᵀC.
    let mut r = Reader::new("BB01106.dat");
    let (a, b, c) = (r.rows(30, 30), r.rows(30, 3), r.rows(5, 30));
    r.done();
    let q = c.transpose() * &c;
    let q = Mat::from_fn(30, 30, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
    judge("CAREX 1.6 (BB01106)", care(&a, &b, &q, &eye(3), None).unwrap(), None);
}

#[test]
fn carex_group2_parameter_dependent() {
    // 2.1 Arnold/Laub 1984 Ex.1, ε = 1e-6: A = diag(1, −2), B = [ε; 0], C = [1 1; 0 1],
    // Q = CᵀC, R = 1. Exact X below. (A, B) becomes unstabilisable as ε → 0.
    let eps = 1e-6f64;
    let a = diag(&[1.0, -2.0]);
    let b = Mat::from_fn(2, 1, |i, _| [eps, 0.0][i]);
    let c = sym_from(&[&[1.0, 1.0], &[0.0, 1.0]]);
    let q = c.transpose() * &c;
    let t = (1.0 + eps * eps).sqrt();
    let x12 = 1.0 / (t + 2.0);
    let x22 = (1.0 - eps * x12) * (1.0 + eps * x12) / 4.0;
    let x = sym_from(&[&[(t + 1.0) / eps / eps, x12], &[x12, x22]]);
    // (ill-posed only in the limit: at ε = 1e-6, X ~ 2e12 but κ̂ ~ 3, and acoss gets X to
    // ~1e-13 relative.)
    judge(
        "CAREX 2.1 (ε = 1e-6)",
        care(&a, &b, &q, &eye(1), None).unwrap(),
        Some(&x),
    );

    // 2.2 ε = 1e-8: A = diag(−0.1, −0.02), B = [0.1 0; 0.001 0.01], R = [1+ε 1; 1 1],
    // C = [10 100], Q = CᵀC. No exact solution (R nearly singular).
    let eps = 1e-8;
    let a = diag(&[-0.1, -0.02]);
    let b = sym_from(&[&[0.1, 0.0], &[0.001, 0.01]]);
    let r = sym_from(&[&[1.0 + eps, 1.0], &[1.0, 1.0]]);
    let c = Mat::from_fn(1, 2, |_, j| [10.0, 100.0][j]);
    let q = c.transpose() * &c;
    let o = judge(
        "CAREX 2.2 (ε = 1e-8, R nearly singular)",
        care(&a, &b, &q, &r, None).unwrap(),
        None,
    );
    expect_ill(&o);

    // 2.3 Kenney/Laub/Wette 1989 Ex.2, ε = 1e6: A = [0 ε; 0 0], B = e2, Q = I, R = 1;
    // X = [√(1+2ε)/ε 1; 1 √(1+2ε)].
    let eps = 1e6f64;
    let a = sym_from(&[&[0.0, eps], &[0.0, 0.0]]);
    let b = Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]);
    let s = (2.0 * eps + 1.0).sqrt();
    let x = sym_from(&[&[s / eps, 1.0], &[1.0, s]]);
    let o = judge(
        "CAREX 2.3 (ε = 1e6)",
        care(&a, &b, &eye(2), &eye(1), None).unwrap(),
        Some(&x),
    );
    expect_ill(&o);

    // 2.4 ε = 1e-7: A = [1+ε 1; 1 1+ε], G = I, Q = ε² I (B = C = R = I, W = ε²I).
    let eps = 1e-7f64;
    let t = eps + 1.0;
    let a = sym_from(&[&[t, 1.0], &[1.0, t]]);
    let x11 = (2.0 * t + 2f64.sqrt() * ((t * t + 1.0).sqrt() + eps)) / 2.0;
    let x12 = x11 / (x11 - t);
    let x = sym_from(&[&[x11, x12], &[x12, x11]]);
    judge(
        "CAREX 2.4 (ε = 1e-7)",
        care_g(&a, &eye(2), &(eye(2) * (eps * eps))).unwrap(),
        Some(&x),
    );

    // 2.5 Laub 1992 (H∞ problem, eigenvalues ±ε ± i): A = [3−ε 1; 4 2−ε], B = [1; 1],
    // Q = [4ε−11 2ε−5; 2ε−5 2ε−2] (indefinite), R = 1. X = [2 1; 1 1] solves the CARE for
    // every ε and gives the closed loop [−ε −1; 1 −ε]: stabilising only for ε > 0. At the
    // default ε = 0 the Hamiltonian has eigenvalues ±i and no stabilising solution
    // exists, which acoss must report as a typed error; at ε = 1e-3 it must solve it.
    let case = |eps: f64| {
        let a = Mat::from_fn(2, 2, |i, j| [[3.0 - eps, 1.0], [4.0, 2.0 - eps]][i][j]);
        let q = sym_from(&[
            &[4.0 * eps - 11.0, 2.0 * eps - 5.0],
            &[2.0 * eps - 5.0, 2.0 * eps - 2.0],
        ]);
        (a, q)
    };
    let b = Mat::from_fn(2, 1, |_, _| 1.0);
    let (a, q) = case(0.0);
    let e = care(&a, &b, &q, &eye(1), None).unwrap_err();
    assert!(matches!(e, LinalgError::NoStabilizingSolution { .. }), "{e}");
    eprintln!("CAREX 2.5 (ε = 0, eigenvalues ±i): rejected: {e}");
    let (a, q) = case(1e-3);
    let x = sym_from(&[&[2.0, 1.0], &[1.0, 1.0]]);
    judge(
        "CAREX 2.5 (ε = 1e-3, Q indefinite)",
        care(&a, &b, &q, &eye(1), None).unwrap(),
        Some(&x),
    );

    // 2.6 Petkov et al. 1987, ε = 1e6: A = V diag(ε, 2ε, 3ε) V, G = I/ε,
    // Q = V diag(1/ε, 1, ε) V; X = V diag(ε² + √(ε⁴+1), 2ε² + √(4ε⁴+ε), 3ε² + ε√(9ε²+1)) V.
    let eps = 1e6f64;
    let v = v3();
    let a = &v * diag(&[eps, 2.0 * eps, 3.0 * eps]) * &v;
    let g = eye(3) * (1.0 / eps);
    let q = &v * diag(&[1.0 / eps, 1.0, eps]) * &v;
    let e2 = eps * eps;
    let x =
        &v * diag(&[
            e2 + (e2 * e2 + 1.0).sqrt(),
            2.0 * e2 + (4.0 * e2 * e2 + eps).sqrt(),
            3.0 * e2 + eps * (9.0 * e2 + 1.0).sqrt(),
        ]) * &v;
    let sym = |m: Mat<f64>| Mat::from_fn(3, 3, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]));
    judge(
        "CAREX 2.6 (ε = 1e6, badly scaled)",
        care_g(&sym(a), &g, &sym(q)).unwrap(),
        Some(&sym(x)),
    );

    // 2.7 Chow/Kokotovic 1976, ε = 1e-6 (stiff): no exact solution.
    let eps = 1e-6;
    let a = Mat::from_fn(4, 4, |i, j| {
        [
            [0.0, 0.4, 0.0, 0.0],
            [0.0, 0.0, 0.345, 0.0],
            [0.0, -0.524 / eps, -0.465 / eps, 0.262 / eps],
            [0.0, 0.0, 0.0, -1.0 / eps],
        ][i][j]
    });
    let b = Mat::from_fn(4, 1, |i, _| if i == 3 { 1.0 / eps } else { 0.0 });
    let c = Mat::from_fn(
        2,
        4,
        |i, j| if (i, j) == (0, 0) || (i, j) == (1, 2) { 1.0 } else { 0.0 },
    );
    judge(
        "CAREX 2.7 (ε = 1e-6, stiff)",
        care(&a, &b, &(c.transpose() * &c), &eye(1), None).unwrap(),
        None,
    );

    // 2.8 Arnold/Laub 1984 Ex.2, ε = 1e-6: poorly separated closed-loop spectrum.
    let eps = 1e-6;
    let a = Mat::from_fn(4, 4, |i, j| {
        [
            [-eps, 1.0, 0.0, 0.0],
            [-1.0, -eps, 0.0, 0.0],
            [0.0, 0.0, eps, 1.0],
            [0.0, 0.0, -1.0, eps],
        ][i][j]
    });
    let b = Mat::from_fn(4, 1, |_, _| 1.0);
    let c = Mat::from_fn(1, 4, |_, _| 1.0);
    judge(
        "CAREX 2.8 (ε = 1e-6)",
        care(&a, &b, &(c.transpose() * &c), &eye(1), None).unwrap(),
        None,
    );
}

/// CAREX 2.9 (IFAC benchmark 90-06, Boeing B-767 at flutter condition), N = 55.
fn carex_2_9(kalman: bool) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let n = 55;
    let mut a = Mat::<f64>::zeros(n, n);
    let mut rd = Reader::new(if kalman { "BB012092.dat" } else { "BB012091.dat" });
    // 2×2 diagonal blocks at rows 1, 3, …, 27 and 30, 32, …, 44 (1-based); the Kalman
    // file stores them transposed.
    let starts: Vec<usize> = (1..=27).step_by(2).chain((30..=44).step_by(2)).collect();
    for &i in &starts {
        for jj in 0..2 {
            for kk in 0..2 {
                let v = rd.next();
                let (r, c) = if kalman { (i + kk, i + jj) } else { (i + jj, i + kk) };
                a[(r - 1, c - 1)] = v;
            }
        }
    }
    for i in 1..=n {
        for j in 46..=n {
            let v = rd.next();
            if kalman {
                a[(j - 1, i - 1)] = v;
            } else {
                a[(i - 1, j - 1)] = v;
            }
        }
    }
    a[(28, 28)] = -5.301;
    let (b, r, c, w);
    if !kalman {
        let mut bb = Mat::<f64>::zeros(n, 2);
        bb[(47, 0)] = 8e5;
        bb[(50, 1)] = 8e5;
        b = bb;
        r = diag(&[364.7, 14.59]);
        let mut cc = Mat::<f64>::zeros(10, n);
        for i in 0..6 {
            for j in 0..45 {
                cc[(i, j)] = rd.next();
            }
        }
        cc[(6, 46)] = 1.0;
        cc[(7, 45)] = 1.0;
        cc[(8, 49)] = 1.0;
        cc[(9, 48)] = 1.0;
        c = cc;
        let mut ww = Mat::<f64>::zeros(10, 10);
        ww[(1, 1)] = 3.76e-14;
        ww[(2, 2)] = 1.2e-13;
        ww[(5, 5)] = 2.45e-12;
        w = ww;
    } else {
        let mut bb = Mat::<f64>::zeros(n, 2);
        for j in 0..2 {
            for i in 0..n {
                bb[(i, j)] = rd.next();
            }
        }
        b = bb;
        r = diag(&[6.85e-6, 373.0]);
        let mut cc = Mat::<f64>::zeros(3, n);
        // BB01AD sets this entry from the single-precision literal 0.3713.
        cc[(0, 51)] = 0.3713f32 as f64;
        cc[(0, 52)] = 1.245;
        cc[(1, 47)] = 8e5;
        cc[(1, 53)] = 1.0;
        cc[(2, 50)] = 8e5;
        cc[(2, 54)] = 1.0;
        c = cc;
        w = diag(&[28224.0, 2.742e-5, 6.854e-4]);
    }
    rd.done();
    let q = c.transpose() * &w * &c;
    let q = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
    (a, b, q, r)
}

#[test]
fn carex_2_9_boeing_767_flutter() {
    for kalman in [false, true] {
        let (a, b, q, r) = carex_2_9(kalman);
        let name = if kalman {
            "CAREX 2.9 B-767 flutter, Kalman (BB012092)"
        } else {
            "CAREX 2.9 B-767 flutter, LQR (BB012091)"
        };
        let o = judge(name, care(&a, &b, &q, &r, None).unwrap(), None);
        // The example is known to be badly scaled (entries from 1e-14 to 8e5).
        assert!(o.cond.is_finite());
    }
}

#[test]
fn carex_group3_scalable() {
    // 3.1 Laub 1979 Ex.4, string of L = 20 high-speed vehicles: N = 2L − 1 = 39, M = L,
    // P = L − 1, W = 10·I, R = I.
    let l = 20;
    let n = 2 * l - 1;
    let mut a = Mat::<f64>::zeros(n, n);
    let mut b = Mat::<f64>::zeros(n, l);
    let mut c = Mat::<f64>::zeros(l - 1, n);
    for i in 1..=n {
        if i % 2 == 1 {
            a[(i - 1, i - 1)] = -1.0;
            b[(i - 1, i.div_ceil(2) - 1)] = 1.0;
        } else {
            a[(i - 1, i - 2)] = 1.0;
            a[(i - 1, i)] = -1.0;
            c[(i / 2 - 1, i - 1)] = 1.0;
        }
    }
    let q = c.transpose() * (eye(l - 1) * 10.0) * &c;
    judge(
        "CAREX 3.1 (L = 20 vehicles)",
        care(&a, &b, &q, &eye(l), None).unwrap(),
        None,
    );

    // 3.2 Laub 1979 Ex.5, circulant N = 64: A = tridiag(1, −2, 1) + corners, G = Q = I;
    // X circulant with first column x_j = (1/N) Σ_i d_i cos(2π(i−1)(j−1)/N),
    // d_i = 2c_i − 2 + √(4c_i(c_i − 2) + 5), c_i = cos(2π(i−1)/N).
    let n = 64;
    let mut a = Mat::<f64>::zeros(n, n);
    for i in 0..n {
        a[(i, i)] = -2.0;
        if i + 1 < n {
            a[(i, i + 1)] = 1.0;
            a[(i + 1, i)] = 1.0;
        }
    }
    a[(0, n - 1)] = 1.0;
    a[(n - 1, 0)] = 1.0;
    let th = 2.0 * std::f64::consts::PI / n as f64;
    let d: Vec<f64> = (0..n)
        .map(|i| (th * i as f64).cos())
        .map(|ci| 2.0 * ci - 2.0 + (4.0 * ci * (ci - 2.0) + 5.0).sqrt())
        .collect();
    let col: Vec<f64> = (0..n)
        .map(|j| (0..n).map(|i| d[i] * (th * (i * j) as f64).cos()).sum::<f64>() / n as f64)
        .collect();
    let x = Mat::from_fn(n, n, |r, c| col[(r + n - c) % n]);
    judge(
        "CAREX 3.2 (circulant, N = 64)",
        care_g(&a, &eye(n), &eye(n)).unwrap(),
        Some(&x),
    );
}

fn carex_4_4() -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    // 4.4 (BB01404.dat, default L = 211): N = 2L − 1 = 421, M = P = L; vectors μ (L),
    // δ (L), γ (L−1), κ (L−1) read consecutively; A, B, C, W assembled as in BB01AD.
    let dw = data("BB01404.dat");
    let l = (dw.len() + 2) / 4;
    assert_eq!(4 * l - 2, dw.len());
    let n = 2 * l - 1;
    let d = |k: usize| dw[k - 1]; // 1-based DWORK
    let mut a = Mat::<f64>::zeros(n, n);
    let at = |a: &mut Mat<f64>, i: usize, j: usize, v: f64| a[(i - 1, j - 1)] = v;
    for i in 1..l {
        at(&mut a, l + i, 1 + i, 1.0);
    }
    let mut pos = 2 * l + 1;
    at(&mut a, 1, 2, -d(pos) / d(1));
    for i in 2..=l {
        let temp = d(pos) / d(i - 1);
        let ttemp = d(pos) / d(i);
        if i > 2 {
            at(&mut a, i - 1, i, temp);
        }
        at(&mut a, i, i, -(temp + ttemp));
        if i < l {
            at(&mut a, i + 1, i, ttemp);
        }
        pos += 1;
    }
    pos = l;
    let mut temp = d(pos + 1) / d(1);
    at(&mut a, 1, 1, -temp);
    for i in 2..=l {
        let ttemp = temp;
        temp = d(pos + i) / d(i);
        let sum = ttemp - temp;
        at(&mut a, i, 1, -sum);
        let v = a[(i - 1, i - 1)] - temp;
        at(&mut a, i, i, v);
        for j in 2..=i.saturating_sub(2) {
            at(&mut a, i, j, sum);
        }
        if i > 2 {
            let v = a[(i - 1, i - 2)] + sum;
            at(&mut a, i, i - 1, v);
        }
    }
    pos = 3 * l;
    at(&mut a, 1, l + 1, -d(3 * l) / d(1));
    for i in 2..=l {
        let temp = d(pos) / d(i - 1);
        let ttemp = d(pos) / d(i);
        if i > 2 {
            at(&mut a, i - 1, l + i - 1, temp);
        }
        at(&mut a, i, l + i - 1, -(temp + ttemp));
        if i < l {
            at(&mut a, i + 1, l + i - 1, ttemp);
        }
        pos += 1;
    }
    let mut b = Mat::<f64>::zeros(n, l);
    b[(0, 0)] = 1.0 / d(1);
    for i in 1..=l {
        let t = 1.0 / d(i);
        if i > 1 {
            b[(i - 1, i - 1)] = -t;
        }
        if i < l {
            b[(i, i - 1)] = t;
        }
    }
    let mut c = Mat::<f64>::zeros(l, n);
    let mut w = vec![0.0; l];
    c[(0, 0)] = 1.0;
    w[0] = 1.0;
    let pos = 2 * l - 1;
    for i in 2..=l {
        let t = d(pos + i);
        let tt = d(pos + l + i - 1);
        c[(i - 1, i - 1)] = t;
        c[(i - 1, l + i - 2)] = tt;
        w[i - 1] = 1.0 / (t * t + tt * tt);
    }
    let q = c.transpose() * diag(&w) * &c;
    let q = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
    (a, b, q)
}

#[test]
fn carex_4_4_large() {
    let (a, b, q) = carex_4_4();
    let m = b.ncols();
    // The closed loop is extremely non-normal (‖A_c‖ ≈ 3e11 with eigenvalues of modulus
    // ≥ 0.24): its Lyapunov operator is singular to working precision, so the condition
    // estimate is reported as ∞ — the honest verdict — while the residual still meets
    // 1e-12.
    let sol = care(&a, &b, &q, &eye(m), None).unwrap();
    let o = judge("CAREX 4.4 (BB01404, N = 421)", sol, None);
    expect_ill(&o);
}

// ---------------------------------------------------------------------------------------
// DAREX (BB02AD): 0 = AᵀXA − X − (AᵀXB + S)(R + BᵀXB)⁻¹(BᵀXA + Sᵀ) + Q.

#[test]
fn darex_group1() {
    // 1.1 Van Dooren 1981 Ex. II and 1.4 Ionescu/Weiss 1992: singular R → typed error.
    let a = sym_from(&[&[2.0, -1.0], &[1.0, 0.0]]);
    let b = Mat::from_fn(2, 1, |i, _| [1.0, 0.0][i]);
    let c = Mat::from_fn(1, 2, |_, j| [0.0, 1.0][j]);
    let e = dare(&a, &b, &(c.transpose() * &c), &Mat::zeros(1, 1), None).unwrap_err();
    assert!(matches!(e, LinalgError::SingularArg { arg: "R", .. }), "{e}");
    eprintln!("DAREX 1.1 (R = 0): rejected: {e}");
    let a = Mat::from_fn(3, 3, |i, j| [[0.0, 0.1, 0.0], [0.0, 0.0, 0.01], [0.0, 0.0, 0.0]][i][j]);
    let b = Mat::from_fn(
        3,
        2,
        |i, j| if (i, j) == (0, 0) || (i, j) == (2, 1) { 1.0 } else { 0.0 },
    );
    let e = dare(&a, &b, &diag(&[1e5, 1e3, -10.0]), &diag(&[0.0, 1.0]), None).unwrap_err();
    assert!(matches!(e, LinalgError::SingularArg { arg: "R", .. }), "{e}");
    eprintln!("DAREX 1.4 (R = diag(0, 1)): rejected: {e}");

    // 1.2 Laub 1979 Ex.2 (uncontrollable-unobservable data): A = [0 1; 0 −1],
    // B = [1 0; 2 1], Q = [−4 −4; −4 7]/11, S = [3 1; −1 7], R = [9 3; 3 1] — R is
    // singular (det = 0) as well: rejected.
    let a = sym_from(&[&[0.0, 1.0], &[0.0, -1.0]]);
    let b = sym_from(&[&[1.0, 0.0], &[2.0, 1.0]]);
    let q = sym_from(&[&[-4.0 / 11.0, -4.0 / 11.0], &[-4.0 / 11.0, 7.0 / 11.0]]);
    let s = sym_from(&[&[3.0, 1.0], &[-1.0, 7.0]]);
    let e = dare(&a, &b, &q, &sym_from(&[&[9.0, 3.0], &[3.0, 1.0]]), Some(&s)).unwrap_err();
    assert!(matches!(e, LinalgError::SingularArg { arg: "R", .. }), "{e}");
    eprintln!("DAREX 1.2 (R = [9 3; 3 1], singular): rejected: {e}");

    // 1.3 Pappas et al. 1980 Ex.3: A = [0 1; 0 0], B = e2, Q = [1 2; 2 4], R = 1;
    // X = [1 2; 2 2 + √5].
    let a = sym_from(&[&[0.0, 1.0], &[0.0, 0.0]]);
    let b = Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]);
    let q = sym_from(&[&[1.0, 2.0], &[2.0, 4.0]]);
    let x = sym_from(&[&[1.0, 2.0], &[2.0, 2.0 + 5f64.sqrt()]]);
    judge(
        "DAREX 1.3 Pappas et al. 1980 Ex.3",
        dare(&a, &b, &q, &eye(1), None).unwrap(),
        Some(&x),
    );

    // 1.5 (BB02105: A 4×4, B 4×2), C = I, R = I, Q0 set in code.
    let mut r = Reader::new("BB02105.dat");
    let (a, b) = (r.rows(4, 4), r.rows(4, 2));
    r.done();
    let mut q = Mat::<f64>::zeros(4, 4);
    for &((i, j), v) in &[
        ((0, 0), 1.87),
        ((3, 0), -0.244),
        ((1, 1), 0.744),
        ((2, 1), 0.205),
        ((2, 2), 0.589),
        ((3, 3), 1.048),
    ] {
        q[(i, j)] = v;
        q[(j, i)] = v;
    }
    judge("DAREX 1.5 (BB02105)", dare(&a, &b, &q, &eye(2), None).unwrap(), None);

    // 1.6 (BB02106: A 4×4, B 4×2), Q = 0.01·I, R = I.
    let mut r = Reader::new("BB02106.dat");
    let (a, b) = (r.rows(4, 4), r.rows(4, 2));
    r.done();
    judge(
        "DAREX 1.6 (BB02106)",
        dare(&a, &b, &(eye(4) * 0.01), &eye(2), None).unwrap(),
        None,
    );

    // 1.7 (BB02107: A 4×4, B 4×4), C upper triangular with C13 = 2, C14 = 4, C24 = 2,
    // Q0 = [2 −1 0 0; −1 2 −1 0; 0 −1 2 0; 0 0 0 0], Q = CᵀQ0C, R = I.
    let mut r = Reader::new("BB02107.dat");
    let (a, b) = (r.rows(4, 4), r.rows(4, 4));
    r.done();
    let c = Mat::from_fn(4, 4, |i, j| {
        [
            [1.0, 1.0, 2.0, 4.0],
            [0.0, 1.0, 1.0, 2.0],
            [0.0, 0.0, 1.0, 1.0],
            [0.0, 0.0, 0.0, 1.0],
        ][i][j]
    });
    let q0 = sym_from(&[
        &[2.0, -1.0, 0.0, 0.0],
        &[-1.0, 2.0, -1.0, 0.0],
        &[0.0, -1.0, 2.0, 0.0],
        &[0.0, 0.0, 0.0, 0.0],
    ]);
    let q = c.transpose() * &q0 * &c;
    judge("DAREX 1.7 (BB02107)", dare(&a, &b, &q, &eye(4), None).unwrap(), None);

    // 1.8 (BB02108: A 5×5, B 5×2), Q = I, R = I.
    let mut r = Reader::new("BB02108.dat");
    let (a, b) = (r.rows(5, 5), r.rows(5, 2));
    r.done();
    judge(
        "DAREX 1.8 (BB02108)",
        dare(&a, &b, &eye(5), &eye(2), None).unwrap(),
        None,
    );

    // 1.9 Lu/Lin 1993 Ex.4.3 (in code, N = 6, M = 2): with nonzero S.
    let mut a = Mat::<f64>::zeros(6, 6);
    for &(i, j) in &[(0, 1), (1, 2), (3, 4), (4, 5)] {
        a[(i, j)] = 1.0;
    }
    let mut b = Mat::<f64>::zeros(6, 2);
    b[(2, 0)] = 1.0;
    b[(5, 1)] = 1.0;
    let mut c = Mat::<f64>::zeros(2, 6);
    c[(0, 0)] = 1.0;
    c[(0, 1)] = 1.0;
    c[(1, 3)] = 1.0;
    c[(1, 4)] = -1.0;
    let mut s = Mat::<f64>::zeros(6, 2);
    s[(0, 0)] = 1.0;
    s[(1, 0)] = 1.0;
    s[(3, 0)] = 1.0;
    s[(4, 0)] = -1.0;
    judge(
        "DAREX 1.9 Lu/Lin 1993 (S ≠ 0)",
        dare(&a, &b, &(c.transpose() * &c), &diag(&[3.0, 1.0]), Some(&s)).unwrap(),
        None,
    );

    // 1.10 (BB02110: A 9×9, B 9×3), C = [e1ᵀ; e5ᵀ], Q0 = diag(50, 50), R = I.
    let mut r = Reader::new("BB02110.dat");
    let (a, b) = (r.rows(9, 9), r.rows(9, 3));
    r.done();
    let c = Mat::from_fn(
        2,
        9,
        |i, j| if (i, j) == (0, 0) || (i, j) == (1, 4) { 1.0 } else { 0.0 },
    );
    judge(
        "DAREX 1.10 (BB02110)",
        dare(&a, &b, &(c.transpose() * diag(&[50.0, 50.0]) * &c), &eye(3), None).unwrap(),
        None,
    );

    // 1.11 (BB02111: A 11×11, B 11×2), A(10,10) = A(11,11) = 1, C (4×11) set in code,
    // Q0 = diag(0.5, 5, 0.5, 5), R = diag(400, 700).
    let mut r = Reader::new("BB02111.dat");
    let (mut a, b) = (r.rows(11, 11), r.rows(11, 2));
    r.done();
    a[(9, 9)] = 1.0;
    a[(10, 10)] = 1.0;
    let mut c = Mat::<f64>::zeros(4, 11);
    c[(0, 5)] = 15.0;
    c[(1, 6)] = 7.0;
    c[(1, 7)] = -5.357;
    c[(1, 8)] = -3.943;
    c[(2, 9)] = 1.0;
    c[(3, 10)] = 1.0;
    let q = c.transpose() * diag(&[0.5, 5.0, 0.5, 5.0]) * &c;
    judge(
        "DAREX 1.11 (BB02111)",
        dare(&a, &b, &q, &diag(&[400.0, 700.0]), None).unwrap(),
        None,
    );

    // 1.12 Sima 1996 Sec. 1.2.2 (in code, N = 13, M = 2, P = 4).
    let mut a = Mat::<f64>::zeros(13, 13);
    for i in 0..10 {
        a[(i, i + 1)] = 1.0;
    }
    a[(5, 6)] = 0.0;
    a[(7, 8)] = 0.0;
    a[(11, 11)] = 1.0;
    a[(12, 12)] = 1.0;
    a[(11, 0)] = -3.318;
    a[(12, 0)] = -1.5484;
    a[(5, 5)] = 0.7788;
    a[(7, 6)] = -0.4724;
    a[(12, 6)] = 0.3981;
    a[(7, 7)] = 1.3746;
    a[(12, 7)] = 0.5113;
    a[(12, 8)] = 5.7865;
    a[(10, 10)] = 0.8071;
    let mut b = Mat::<f64>::zeros(13, 2);
    b[(5, 0)] = 1.0;
    b[(7, 1)] = 1.0;
    let mut c = Mat::<f64>::zeros(4, 13);
    c[(0, 0)] = 3.318;
    c[(1, 0)] = 1.5484;
    c[(1, 6)] = -0.3981;
    c[(1, 7)] = -0.5113;
    c[(1, 8)] = -5.7865;
    c[(2, 11)] = 1.0;
    c[(3, 12)] = 1.0;
    let q = c.transpose() * diag(&[0.5, 5.0, 0.5, 5.0]) * &c;
    judge(
        "DAREX 1.12 Sima 1996 (paper machine)",
        dare(&a, &b, &q, &diag(&[400.0, 700.0]), None).unwrap(),
        None,
    );

    // 1.13 (BB02113: A 20×20, B 20×6, C 6×20, Q0 diag 6 values, R diag 6 values),
    // extended by six integrators: N = 26, P = 12.
    let mut r = Reader::new("BB02113.dat");
    let a20 = r.rows(20, 20);
    let b20 = r.rows(20, 6);
    let c6 = r.rows(6, 20);
    let qd: Vec<f64> = (0..6).map(|_| r.next()).collect();
    let rdg: Vec<f64> = (0..6).map(|_| r.next()).collect();
    r.done();
    let n = 26;
    let mut a = Mat::<f64>::zeros(n, n);
    let mut b = Mat::<f64>::zeros(n, 6);
    let mut c = Mat::<f64>::zeros(12, n);
    for i in 0..20 {
        for j in 0..20 {
            a[(i, j)] = a20[(i, j)];
        }
        for j in 0..6 {
            b[(i, j)] = b20[(i, j)];
        }
    }
    for i in 0..6 {
        for j in 0..20 {
            c[(i, j)] = c6[(i, j)];
            a[(20 + i, j)] = -c6[(i, j)];
        }
        a[(20 + i, 20 + i)] = 1.0;
        c[(6 + i, 20 + i)] = 1.0;
    }
    let mut q0 = vec![0.0; 12];
    q0[6..12].copy_from_slice(&qd);
    let q = c.transpose() * diag(&q0) * &c;
    judge(
        "DAREX 1.13 (BB02113, N = 26)",
        dare(&a, &b, &q, &diag(&rdg), None).unwrap(),
        None,
    );
}

#[test]
fn darex_group2_and_4() {
    // 2.1 Laub 1979 Ex.3, R = 1e6: A = [4 3; −4.5 −3.5], B = [1; −1], Q = [9 6; 6 4];
    // X = ((1 + √(1 + 4R))/2)·Q.
    let rr = 1e6f64;
    let a = Mat::from_fn(2, 2, |i, j| [[4.0, 3.0], [-4.5, -3.5]][i][j]);
    let b = Mat::from_fn(2, 1, |i, _| [1.0, -1.0][i]);
    let q = sym_from(&[&[9.0, 6.0], &[6.0, 4.0]]);
    let x = &q * ((1.0 + (4.0 * rr + 1.0).sqrt()) / 2.0);
    judge(
        "DAREX 2.1 (R = 1e6)",
        dare(&a, &b, &q, &Mat::from_fn(1, 1, |_, _| rr), None).unwrap(),
        Some(&x),
    );

    // 2.2 Gajic/Shen? ε = 1e6: A = diag(0.9512, 0.9048), B = [4.877 4.877; −1.1895 3.569],
    // R = diag(1/(3ε), 3ε), Q = diag(0.005, 0.02). No exact solution.
    let eps = 1e6;
    let a = diag(&[0.9512, 0.9048]);
    let b = sym_from(&[&[4.877, 4.877], &[-1.1895, 3.569]]);
    // R has condition number 9ε² = 9e12, so G = BR⁻¹Bᵀ has entries ~7e7 against
    // Q ~ 1e-2: evaluating R(X) cancels terms ~1e4 times larger than the result, which
    // puts the residual floor at ~1e-12·κ(R)·u·... ; acoss reaches 3.4e-12 and Newton
    // refinement cannot lower it. Bound: 1e-11.
    let r22 = diag(&[1.0 / (3.0 * eps), 3.0 * eps]);
    judge_with(
        "DAREX 2.2 (ε = 1e6, ill-conditioned R)",
        dare(&a, &b, &diag(&[0.005, 0.02]), &r22, None).unwrap(),
        None,
        1e-11,
        "κ(R) = 9e12: residual at the rounding floor of BR⁻¹Bᵀ",
    );

    // 2.3 ε = 1e6: A = [0 ε; 0 0], B = e2, Q = I, R = 1; X = diag(1, 1 + ε²).
    let eps = 1e6f64;
    let a = sym_from(&[&[0.0, eps], &[0.0, 0.0]]);
    let b = Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]);
    let x = diag(&[1.0, 1.0 + eps * eps]);
    let o = judge(
        "DAREX 2.3 (ε = 1e6)",
        dare(&a, &b, &eye(2), &eye(1), None).unwrap(),
        Some(&x),
    );
    let _ = o;

    // 2.4 Petkov et al. 1989, ε = 1e6: A = V diag(0, 1, 3) V, B = I, R = Q = ε I;
    // X = V diag(ε, ε(1 + √5)/2, ε(9 + √85)/2) V.
    let eps = 1e6f64;
    let v = v3();
    let sym = |m: Mat<f64>| Mat::from_fn(3, 3, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]));
    let a = &v * diag(&[0.0, 1.0, 3.0]) * &v;
    let x = sym(&v * diag(&[eps, eps * (1.0 + 5f64.sqrt()) / 2.0, eps * (9.0 + 85f64.sqrt()) / 2.0]) * &v);
    judge(
        "DAREX 2.4 (ε = 1e6, badly scaled)",
        dare(&a, &eye(3), &(eye(3) * eps), &(eye(3) * eps), None).unwrap(),
        Some(&x),
    );

    // 2.5 τ = 1e8, D = K = 1, r = 0.25 (N = 4): A = α e1e1ᵀ + shift, B = β e1, Q = e4e4ᵀ;
    // X = I except x11 = (t + √(t² + 4β²r))/(2β²), t = r(α+1)(α−1) + β², α = 1 − D/τ,
    // β = K·D/τ.
    let (tau, dd, kk, rr) = (1e8f64, 1.0f64, 1.0f64, 0.25f64);
    let temp = dd / tau;
    let beta = kk * temp;
    let alpha = 1.0 - temp;
    let mut a = Mat::<f64>::zeros(4, 4);
    a[(0, 0)] = alpha;
    for i in 1..4 {
        a[(i, i - 1)] = 1.0;
    }
    let b = Mat::from_fn(4, 1, |i, _| if i == 0 { beta } else { 0.0 });
    let mut q = Mat::<f64>::zeros(4, 4);
    q[(3, 3)] = 1.0;
    let b2 = beta * beta;
    let t = rr * (alpha + 1.0) * (alpha - 1.0) + b2;
    let mut x = eye(4);
    x[(0, 0)] = (t + (t * t + 4.0 * b2 * rr).sqrt()) / 2.0 / b2;
    let o = judge(
        "DAREX 2.5 (τ = 1e8)",
        dare(&a, &b, &q, &Mat::from_fn(1, 1, |_, _| rr), None).unwrap(),
        Some(&x),
    );
    expect_ill(&o);

    // 4.1 N = 100, R = 1: A = upper shift, B = e_N, Q = I; X = diag(1, 2, …, N).
    let n = 100;
    let a = Mat::from_fn(n, n, |i, j| if j == i + 1 { 1.0 } else { 0.0 });
    let b = Mat::from_fn(n, 1, |i, _| if i == n - 1 { 1.0 } else { 0.0 });
    let x = Mat::from_fn(n, n, |i, j| if i == j { (i + 1) as f64 } else { 0.0 });
    judge(
        "DAREX 4.1 (N = 100)",
        dare(&a, &b, &eye(n), &eye(1), None).unwrap(),
        Some(&x),
    );
    // and the G-form solver agrees
    let sol = dare_g(&a, &(&b * b.transpose()), &eye(n)).unwrap();
    assert!(rel_err(&sol.x, &x) <= 1e-10);
}
