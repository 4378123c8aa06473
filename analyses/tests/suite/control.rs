//! ACOSS-16 Section 6 loop analysis: ILAS phase properties (Fig. 6-1), transmission zeros
//! of the advanced ROM (Fig. 6-13) against the Rosenbrock matrix, the LQG recovery
//! iteration (Figs 6-9..6-11, 6-15) and the certified Nyquist count (Fig. 6-16) against
//! closed-loop eigenvalues on seeded random loops and on the designed loop.

use acoss_analyses::control::ilas::{lead_lag, siso_loop, static_gain};
use acoss_analyses::control::lqg::{LqgOptions, design, loop_sigmas, lq_loop};
use acoss_analyses::control::nyquist::{NyquistOptions, closed_loop_eigen, nyquist};
use acoss_analyses::control::rom::{multiplicative_perturbation, select_rom};
use acoss_analyses::control::transfer::{ModalPlant, SsTransfer, Transfer, plus_identity};
use acoss_analyses::freq::log_grid;
use acoss_analyses::linalg::c64;
use acoss_analyses::linalg::svd_small::singular_values;
use acoss_analyses::lti::ss::StateSpace;
use acoss_analyses::lti::zeros::rosenbrock_rank_defect;
use acoss_analyses::model::{ModalModel, OutputKind};
use faer::Mat;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn baseline() -> ModalModel {
    ModalModel::from_toml_str(acoss_assets::ACOSS2_BASELINE.text).unwrap()
}

fn advanced() -> ModalModel {
    ModalModel::from_toml_str(acoss_assets::ACOSS2_ADVANCED.text).unwrap()
}

/// The baseline axis loop of Fig. 6-1: SISO torque → rotation about the axis, isolator
/// damping 0.005 as the report assumed for this design.
fn axis(group: &str, k: usize) -> ModalModel {
    let b = baseline();
    let ids = b.group(group).unwrap().modes.clone();
    let mut m = b.with_modes(&ids).siso(k, k);
    for mode in &mut m.modes {
        if mode.zeta > 0.5 {
            mode.zeta = 0.005;
        }
    }
    m
}

/// ILAS: G_position has phase in [−180°, 0°] and the rate loop in [−90°, 90°] at every
/// frequency (positive real), so the rate design has no phase crossover (infinite gain
/// margin) and a phase margin of at least 90° (Section 6: "±∞ dB gain margin and ±90 deg
/// phase margin"). The tolerance 1e-6° is rounding of atan2 near the resonances.
#[test]
fn ilas_loops_are_positive_real() {
    let omega = log_grid(0.1, 1000.0, 4000);
    for (k, group) in ["roll", "pitch", "yaw"].iter().enumerate() {
        let pos = axis(group, k);
        let mut rate = pos.clone();
        rate.outputs[0].kind = OutputKind::Rate;
        let one = SsTransfer::new(&static_gain(1.0, 1)).unwrap();
        let g = siso_loop(&ModalPlant::new(&pos), &one, &omega).unwrap();
        assert!(
            g.phase_range_deg.0 >= -180.0 - 1e-6 && g.phase_range_deg.1 <= 1e-6,
            "{group}: {:?}",
            g.phase_range_deg
        );
        let k5 = SsTransfer::new(&static_gain(1e5, 1)).unwrap();
        let r = siso_loop(&ModalPlant::new(&rate), &k5, &omega).unwrap();
        assert!(
            r.phase_range_deg.0 >= -90.0 - 1e-6 && r.phase_range_deg.1 <= 90.0 + 1e-6,
            "{group}: {:?}",
            r.phase_range_deg
        );
        assert!(r.gain_margin_db.is_none(), "{group}");
        assert!(
            !r.gain_crossovers.is_empty() && r.phase_margin_deg.unwrap() >= 90.0 - 1e-6,
            "{group}: {:?}",
            r.phase_margin_deg
        );
        // The lead–lag loop on attitude equals the rate loop to within the lead–lag's
        // departure from 1e5·s: |K_ll/(1e5 s)| = |1 + 1/s|/|1 + s/100| ∈ [0.5, 2] (±6 dB)
        // over 1.2..80 rad/s.
        let ll = SsTransfer::new(&lead_lag(1e7, 1.0, 100.0, 1).unwrap()).unwrap();
        let l = siso_loop(&ModalPlant::new(&pos), &ll, &omega).unwrap();
        for (i, &w) in omega.iter().enumerate() {
            if (1.2..=80.0).contains(&w) {
                assert!((l.magnitude_db[i] - r.magnitude_db[i]).abs() <= 6.03, "{group} at {w}");
            }
        }
    }
}

/// The modal realisation in normalised coordinates (ωq, q̇) per mode, with B and C scaled to
/// unit largest entry: a similarity and input/output scalings, so the zeros are the same,
/// but the Rosenbrock matrix is well scaled (entries ≲ ω instead of ω² against 1e-3).
fn balanced(ss: &StateSpace) -> StateSpace {
    let n = ss.n_states();
    let t: Vec<f64> = (0..n)
        .map(|i| {
            if i % 2 == 0 {
                (-ss.a[(i + 1, i)]).sqrt().max(1e-300)
            } else {
                1.0
            }
        })
        .collect();
    let a = Mat::from_fn(n, n, |i, j| t[i] * ss.a[(i, j)] / t[j]);
    let b = Mat::from_fn(n, ss.n_inputs(), |i, j| t[i] * ss.b[(i, j)]);
    let c = Mat::from_fn(ss.n_outputs(), n, |i, j| ss.c[(i, j)] / t[j]);
    let (bn, cn) = (b.norm_max(), c.norm_max());
    StateSpace {
        a,
        b: b * (1.0 / bn),
        c: c * (1.0 / cn),
        d: ss.d.clone(),
    }
}

fn rom_and_design() -> (ModalModel, ModalModel, acoss_analyses::control::lqg::LqgDesign) {
    let truth = advanced();
    let sel = select_rom(&truth, 100.0, 2e-4).unwrap();
    let rom = truth.with_modes(&sel.kept);
    let d = design(&rom, &LqgOptions::report()).unwrap();
    (truth, rom, d)
}

/// Every finite transmission zero of the advanced ROM makes the Rosenbrock system matrix
/// rank deficient: σ_min/σ_max ≤ 1e-8 (the zeros come from a QZ of a reduced pencil, so
/// this is an independent check). Away from the zeros the matrix has full rank.
#[test]
fn rom_zeros_satisfy_the_rosenbrock_condition() {
    let (_, _, d) = rom_and_design();
    let r = balanced(&d.rom);
    assert!(d.rom_zeros.len() >= 10, "{} zeros", d.rom_zeros.len());
    for z in &d.rom_zeros {
        let defect = rosenbrock_rank_defect(&r.a, &r.b, &r.c, &r.d, *z);
        assert!(defect <= 1e-8, "zero {z}: σ_min/σ_max = {defect:e}");
    }
    let away = rosenbrock_rank_defect(&r.a, &r.b, &r.c, &r.d, c64::new(-1.0, 5.0));
    assert!(away > 1e-6, "{away:e}");
    // The report found right-half-plane zeros near 10 and 30 r/s; the ROM of the published
    // modes has them too.
    assert!(d.rom_zeros.iter().any(|z| z.re > 0.0 && z.norm() < 40.0));
}

/// LQ design invariants: the regulator Riccati residual is at rounding level, the LQ loop
/// satisfies Kalman's inequality σ_min[I + K_cΦB] ≥ 1 at every frequency (tolerance 1e-6:
/// the identity holds to the Riccati residual times the conditioning), and the recovery
/// sweep closes the σ̄ gap monotonically while the estimator poles approach the ROM's
/// zeros or their mirror images.
#[test]
fn lqg_recovery_approaches_the_lq_loop() {
    let (truth, rom, d) = rom_and_design();
    assert!(
        d.regulator_diagnostics.rel_residual < 1e-10,
        "{:?}",
        d.regulator_diagnostics
    );
    assert!(d.regulator_poles.iter().all(|l| l.re < 0.0));
    let lq = SsTransfer::new(&lq_loop(&d.rom, &d.kc).unwrap()).unwrap();
    for w in log_grid(0.01, 1e4, 2000) {
        let rd = plus_identity(&lq.eval(c64::new(0.0, w)), 3);
        let s = singular_values(&rd, 3, 3);
        assert!(s[2] >= 1.0 - 1e-6, "σ_min(I + K_cΦB) = {} at {w}", s[2]);
    }
    // The report reached q = 1e9; the sweep must get at least that far.
    let last = d.steps.last().unwrap();
    assert!(last.q >= 1e9, "stopped at {:e}: {}", last.q, d.stopped);
    // The gap falls with q until it saturates at the limit the nonminimum-phase zeros set
    // (about 12.5 dB here); there it may stagnate within rounding (0.05 dB), the sweep
    // going on as long as the filter Riccati equation is solved accurately.
    for w in d.steps.windows(2) {
        assert!(
            w[1].gap_sigma_max_db < w[0].gap_sigma_max_db + 0.05,
            "gap rose from {} to {} dB at q = {:e}",
            w[0].gap_sigma_max_db,
            w[1].gap_sigma_max_db,
            w[1].q
        );
    }
    assert!(last.gap_sigma_max_db < 0.1 * d.steps[0].gap_sigma_max_db);
    // Estimator poles → zeros (mirrored): from > 50 % off at q = 1 to < 5 % at the end.
    assert!(
        d.steps[0].zero_match_rel > 0.5 && last.zero_match_rel < 0.05,
        "{} → {}",
        d.steps[0].zero_match_rel,
        last.zero_match_rel
    );
    for s in &d.steps {
        assert!(s.rel_residual <= 1e-8);
    }
    // Fig. 6-7: the truncation error stays below 1 below the 30 r/s bandwidth.
    let omega = log_grid(0.5, 30.0, 400);
    let l = multiplicative_perturbation(&ModalPlant::new(&truth), &ModalPlant::new(&rom), &omega).unwrap();
    let worst = l.iter().map(|s| s[0]).fold(0.0, f64::max);
    assert!(worst < 1.0, "σ̄(L) = {worst} below the bandwidth");
    // Figs 6-17..6-19 evaluate: the return difference is finite and positive.
    let ls = loop_sigmas(&d, &rom, &truth, &log_grid(0.1, 1000.0, 50)).unwrap();
    assert!(ls.return_difference.iter().flatten().all(|v| v.is_finite() && *v > 0.0));
}

/// The designed loop (q = 1e9) is stable with the 21-mode truth by both the Nyquist count
/// and the eigenvalues; raising q to 1e10 destabilises it (spillover of the truncated
/// modes) and both see the same number of unstable closed-loop poles.
#[test]
fn designed_loop_nyquist_agrees_with_eigenvalues() {
    let (truth, _, d) = rom_and_design();
    let plant = ModalPlant::new(&truth);
    let tss = StateSpace::from_modal(&truth);
    let at = |q: f64| d.steps.iter().position(|s| (s.q / q - 1.0).abs() < 1e-9).unwrap();
    for (k, stable) in [(d.design_index, true), (at(1e10), false)] {
        let comp = d.compensator_at(k).unwrap();
        let r = nyquist(&plant, &SsTransfer::new(&comp).unwrap(), &NyquistOptions::default()).unwrap();
        let e = closed_loop_eigen(&tss, &comp).unwrap();
        assert_eq!(e.n_states, 42 + comp.n_states());
        assert_eq!(r.stable, stable, "q = {:e}: {r:?}", d.steps[k].q);
        assert_eq!(e.stable, stable);
        assert_eq!(
            r.closed_loop_unstable_poles, e.unstable as i64,
            "q = {:e}",
            d.steps[k].q
        );
    }
}

fn random_loop(rng: &mut ChaCha8Rng) -> (ModalModel, StateSpace) {
    let (m, p) = (rng.random_range(1..=3usize), rng.random_range(1..=3usize));
    let n_modes = rng.random_range(1..=5usize);
    let mut text = String::from("name = \"random\"\n");
    for i in 0..m {
        text.push_str(&format!("[[inputs]]\nname = \"u{i}\"\nunit = \"N\"\n"));
    }
    for i in 0..p {
        text.push_str(&format!(
            "[[outputs]]\nname = \"y{i}\"\nunit = \"m\"\nkind = \"position\"\n"
        ));
    }
    let rigid = rng.random_range(0..3) == 0;
    let undamped = rng.random_range(0..5) == 0;
    for k in 0..n_modes {
        let (w, z) = if rigid && k == 0 {
            (0.0, 0.0)
        } else if undamped && k == 1 {
            (rng.random_range(1.0..10.0), 0.0)
        } else {
            (
                10f64.powf(rng.random_range(-0.5..1.5)),
                10f64.powf(rng.random_range(-2.5..-0.5)),
            )
        };
        let v = |rng: &mut ChaCha8Rng, n: usize| {
            (0..n)
                .map(|_| format!("{:.6}", rng.random_range(-1.0..1.0)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let (b, c) = (v(rng, m), v(rng, p));
        text.push_str(&format!(
            "[[modes]]\nid = {}\nomega_rad_per_s = {w}\nzeta = {z}\nb = [{b}]\nc = [{c}]\n",
            k + 1
        ));
    }
    let model = ModalModel::from_toml_str(&text).unwrap();
    let nk = rng.random_range(0..=4usize);
    let gain = 10f64.powf(rng.random_range(-1.5..2.0));
    let mut r = |rows: usize, cols: usize, s: f64| Mat::from_fn(rows, cols, |_, _| s * rng.random_range(-1.0..1.0));
    let a = &r(nk, nk, 3.0) - &(Mat::<f64>::identity(nk, nk) * 1.0);
    let comp = StateSpace::new(a, r(nk, p, 1.0), r(m, nk, gain), r(m, p, gain)).unwrap();
    (model, comp)
}

/// ≥ 50 seeded random loops (1–3 inputs/outputs, 1–5 modes, a third with a rigid-body
/// mode, a fifth with an undamped mode, compensators of 0–4 states that may themselves be
/// unstable): the Nyquist count of closed-loop unstable poles equals the eigenvalue count.
/// Loops with a closed-loop eigenvalue within 1e-7 of the imaginary axis are skipped (the
/// verdict is then a matter of rounding); at least 50 are compared, stable and unstable.
#[test]
fn nyquist_count_equals_eigenvalue_count_on_random_loops() {
    let mut rng = ChaCha8Rng::seed_from_u64(20261213);
    let (mut compared, mut stable, mut unstable, mut with_p, mut indented) = (0, 0, 0, 0, 0);
    let mut tried = 0;
    while compared < 60 {
        tried += 1;
        assert!(tried < 400, "too many skipped loops");
        let (model, comp) = random_loop(&mut rng);
        let plant_ss = StateSpace::from_modal(&model);
        let e = closed_loop_eigen(&plant_ss, &comp).unwrap();
        let near_axis = e
            .eigenvalues
            .iter()
            .map(|l| l.re.abs() / l.norm().max(1.0))
            .fold(f64::INFINITY, f64::min);
        // A closed-loop pole inside an indentation (radius 1e-3 of the pole scale, see
        // NyquistOptions) is not counted by construction: such loops are skipped too.
        let open: Vec<c64> = ModalPlant::new(&model)
            .poles()
            .iter()
            .chain(SsTransfer::new(&comp).unwrap().poles())
            .copied()
            .collect();
        let w_ref = open
            .iter()
            .map(|l| l.norm())
            .filter(|r| *r > 1e-9)
            .fold(f64::INFINITY, f64::min);
        let inside = e.eigenvalues.iter().any(|l| {
            open.iter()
                .filter(|p| p.re.abs() < 1e-12)
                .any(|p| (l - p).norm() < 2e-3 * if p.norm() > 0.0 { p.norm() } else { w_ref })
        });
        if near_axis < 1e-7 || inside {
            continue;
        }
        let r = nyquist(
            &ModalPlant::new(&model),
            &SsTransfer::new(&comp).unwrap(),
            &NyquistOptions::default(),
        )
        .unwrap_or_else(|err| {
            panic!(
                "loop {tried}: {err}\n{:?}",
                e.eigenvalues.iter().filter(|l| l.norm() < 1.0).collect::<Vec<_>>()
            )
        });
        assert_eq!(
            r.closed_loop_unstable_poles, e.unstable as i64,
            "loop {tried}: Nyquist {r:?} vs eigenvalues {:?}",
            e.eigenvalues
        );
        assert_eq!(r.stable, e.stable);
        compared += 1;
        if e.stable {
            stable += 1;
        } else {
            unstable += 1;
        }
        if r.open_loop_unstable_poles > 0 {
            with_p += 1;
        }
        if !r.indentations.is_empty() {
            indented += 1;
        }
    }
    eprintln!(
        "random loops: {tried} drawn, {compared} compared: {stable} stable, {unstable} unstable, {with_p} with open-loop unstable poles, {indented} with imaginary-axis poles"
    );
    assert!(
        stable >= 10 && unstable >= 10 && with_p >= 5 && indented >= 10,
        "stable {stable}, unstable {unstable}, with unstable K {with_p}, indented {indented}"
    );
}
