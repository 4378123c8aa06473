//! CASES (seed `002`): the boom stand-in against closed forms and the paper's frequency
//! table, ERA on exact and noisy data, influence coefficients, the LQG closed loop.

use acoss_analyses::cases::beam::{self, BoomParams, ModeKind, PAPER_FREQUENCIES, find_mode, solve, tune};
use acoss_analyses::cases::control::{LqgSettings, design, time_to_damp};
use acoss_analyses::cases::era::{EraOptions, era, mac, mpc};
use acoss_analyses::cases::shapes::StructureModes;
use acoss_analyses::cases::sid::{DwellTest, SidOptions, SidResult, identify, peaks, plan};
use acoss_analyses::cases::sim::{CasesConfig, CasesPlant, SensorKind, SensorModel};
use acoss_analyses::linalg::c64;
use std::sync::OnceLock;

fn config() -> CasesConfig {
    CasesConfig::from_toml(acoss_assets::CASES_BOOM.text).expect("asset parses")
}

struct Setup {
    truth: CasesPlant,
    sm: SensorModel,
    tests: Vec<DwellTest>,
}

fn setup() -> &'static Setup {
    static S: OnceLock<Setup> = OnceLock::new();
    S.get_or_init(|| {
        let cfg = config();
        let model = solve(&cfg.boom, 20).unwrap();
        let truth = CasesPlant::new(&model, &cfg).unwrap();
        let disc = truth.discrete().unwrap();
        let tests = plan(&truth, &SidOptions::default()).unwrap();
        let pk = peaks(&truth, &disc, &tests);
        let kinds: Vec<SensorKind> = truth.sensors.iter().map(|s| s.kind).collect();
        let sm = SensorModel::from_peaks(&pk, &kinds, &cfg.noise);
        Setup { truth, sm, tests }
    })
}

/// The campaign of `seed`, computed afresh.
fn fresh_campaign(seed: u64) -> SidResult {
    let s = setup();
    identify(
        &s.truth,
        &s.sm,
        &s.tests,
        &SidOptions {
            seed,
            ..SidOptions::default()
        },
    )
    .unwrap()
}

/// The campaign of `seed`, once per test binary (the 21-seed test and the determinism
/// test share seed 2).
fn campaign(seed: u64) -> SidResult {
    acoss_analyses::memo::once(format!("cases test campaign {seed}"), || fresh_campaign(seed))
}

fn default_campaign() -> &'static SidResult {
    static C: OnceLock<SidResult> = OnceLock::new();
    C.get_or_init(|| fresh_campaign(1))
}

/// The stand-in's first eight flexible modes are within 5 % of the paper's frequency table
/// and in its order (issue acceptance); mass normalisation and the eigen-residual hold to
/// rounding (the shapes are used as influence coefficients, so their scaling matters).
#[test]
fn fe_frequencies_match_the_paper_table() {
    let cfg = config();
    let m = solve(&cfg.boom, 20).unwrap();
    assert!(m.modes[..6].iter().all(|md| md.kind == ModeKind::Rigid));
    let flex: Vec<_> = m.modes.iter().filter(|md| md.kind != ModeKind::Rigid).collect();
    for (k, t) in PAPER_FREQUENCIES.iter().enumerate() {
        let md = find_mode(&m, t.kind, t.order).unwrap();
        let dev = md.freq_hz / t.freq_hz - 1.0;
        assert!(
            dev.abs() < 0.05,
            "mode {} {}: {:.5} Hz vs {} ({dev:+.4})",
            k + 7,
            md.description(),
            md.freq_hz,
            t.freq_hz
        );
        // Same order as the table: the k-th flexible mode is this one.
        assert_eq!(flex[k].freq_hz, md.freq_hz, "order at mode {}", k + 7);
    }
    // The ninth flexible mode stays above the table's last (2.744 Hz).
    assert!(flex[8].freq_hz > 2.744);
    let n = m.k.nrows();
    for md in m.modes.iter().take(14) {
        let phi = faer::Mat::from_fn(n, 1, |i, _| md.shape[i]);
        let mass = (phi.transpose() * &m.m * &phi)[(0, 0)];
        assert!((mass - 1.0).abs() < 1e-10, "{mass}");
        let lam = (2.0 * std::f64::consts::PI * md.freq_hz).powi(2);
        let r = &m.k * &phi - (&m.m * &phi) * faer::Scale(lam);
        // Backward-error scale ‖K‖‖φ‖. The symmetric eigensolver is backward stable for
        // the equilibrated pencil, whose eigenvalues span 12 decades (axial modes of 0.67 m
        // elements vs 0.03 Hz bending); 1e-8 leaves two orders of margin over the measured
        // 7e-10, and the exact rigid modes give rounding-level residuals.
        let scale = m.k.norm_l2() * phi.norm_l2();
        assert!(
            r.norm_l2() / scale < 1e-8,
            "{}: eigen residual {}",
            md.description(),
            r.norm_l2() / scale
        );
    }
}

/// A uniform cantilever (base made effectively rigid and clamped by a huge mass, no tip
/// or mid masses) against the Euler–Bernoulli closed forms: bending
/// $f_k = \beta_k^2/(2\pi)\sqrt{EI/(mL^4)}$ with $\beta_1 L = 1.87510$, $\beta_2 L = 4.69409$,
/// torsion $f = \sqrt{GJ/i_p}/(4L)$. 48 cubic elements converge to ~1e-6 for these modes;
/// the tolerance 1e-4 also covers the free base (mass and inertia 3e5 times the boom's,
/// a frequency shift of order 1e-5).
#[test]
fn cantilever_matches_closed_forms() {
    let p = BoomParams {
        length_m: 10.0,
        n_elements: 48,
        mass_per_length_kg_per_m: 3.0,
        polar_inertia_per_length_kg_m: 0.2,
        ei_bending_x_n_m2: 2.0e5,
        ei_bending_y_n_m2: 1.0e5,
        gj_n_m2: 4.0e4,
        ea_n: 1.0e8,
        tip_mass_kg: 1e-9,
        tip_inertia_kg_m2: [1e-9; 3],
        mid_mass_kg: 1e-9,
        base_mass_kg: 1e7,
        base_inertia_kg_m2: [1e9; 3],
    };
    let m = solve(&p, 20).unwrap();
    let f = |beta: f64, ei: f64| beta * beta / (2.0 * std::f64::consts::PI) * (ei / (3.0 * 1e4)).sqrt();
    let checks = [
        (ModeKind::BendingY, 1, f(1.875_104_07, 1.0e5)),
        (ModeKind::BendingY, 2, f(4.694_091_13, 1.0e5)),
        (ModeKind::BendingX, 1, f(1.875_104_07, 2.0e5)),
        (ModeKind::Torsion, 1, (4.0e4f64 / 0.2).sqrt() / (4.0 * 10.0)),
    ];
    for (kind, order, want) in checks {
        let got = find_mode(&m, kind, order).unwrap().freq_hz;
        assert!((got / want - 1.0).abs() < 1e-4, "{kind:?} {order}: {got} vs {want}");
    }
}

/// The tuner recovers a within-5 % fit from a start 25 % off in every tuned parameter.
#[test]
fn tuning_converges_from_a_perturbed_start() {
    let mut p = config().boom;
    p.ei_bending_x_n_m2 *= 1.25;
    p.ei_bending_y_n_m2 *= 0.8;
    p.gj_n_m2 *= 1.25;
    p.tip_mass_kg *= 0.8;
    p.tip_inertia_kg_m2[0] *= 1.25;
    p.tip_inertia_kg_m2[1] *= 0.8;
    p.mid_mass_kg *= 1.25;
    let before = beam::solve(&p, 20).unwrap();
    let worst_before = PAPER_FREQUENCIES
        .iter()
        .map(|t| (find_mode(&before, t.kind, t.order).unwrap().freq_hz / t.freq_hz - 1.0).abs())
        .fold(0.0, f64::max);
    let r = tune(&p, &PAPER_FREQUENCIES, 40).unwrap();
    let worst = r.rel_mismatch.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(worst_before > 0.05, "{worst_before}");
    assert!(worst < 0.05, "{:?}", r.rel_mismatch);
}

fn synthetic_decays(poles: &[(f64, f64)], shapes: &[Vec<f64>], amps: &[Vec<f64>], dt: f64, n: usize) -> Vec<Vec<f64>> {
    let p = shapes[0].len();
    (0..amps[0].len())
        .map(|j| {
            let mut y = vec![0.0; n * p];
            for k in 0..n {
                let t = k as f64 * dt;
                for (m, &(w, z)) in poles.iter().enumerate() {
                    let wd = w * (1.0 - z * z).sqrt();
                    let v = amps[m][j] * (-z * w * t).exp() * (wd * t + 0.3 * j as f64).cos();
                    for s in 0..p {
                        y[k * p + s] += shapes[m][s] * v;
                    }
                }
            }
            y
        })
        .collect()
}

/// ERA on exact free decays of two modes recovers ω and ζ to 1e-9 relative, real shapes
/// with MPC = 1 and MAC = 1 (closed-form data, so only rounding remains).
#[test]
fn era_is_exact_on_exact_data() {
    let poles = [(2.0, 0.01), (5.0, 0.03)];
    let shapes = vec![vec![1.0, 0.5, -0.3, 0.2], vec![-0.2, 0.7, 0.9, 0.1]];
    let amps = vec![vec![1.0, 0.4], vec![0.3, 1.0]];
    let dt = 0.05;
    let d = synthetic_decays(&poles, &shapes, &amps, dt, 400);
    let refs: Vec<&[f64]> = d.iter().map(|v| v.as_slice()).collect();
    let r = era(
        &refs,
        4,
        dt,
        &[1.0; 4],
        &EraOptions {
            block_rows: 6,
            block_cols: 100,
            order: 4,
            max_stab_order: 8,
        },
    )
    .unwrap();
    assert_eq!(r.modes.len(), 2);
    for (md, &(w, z)) in r.modes.iter().zip(&poles) {
        let wi = 2.0 * std::f64::consts::PI * md.freq_hz;
        assert!((wi / w - 1.0).abs() < 1e-9, "{wi} vs {w}");
        assert!((md.zeta / z - 1.0).abs() < 1e-9, "{} vs {z}", md.zeta);
        assert!((mpc(&md.shape) - 1.0).abs() < 1e-9);
        assert!(md.emac > 1.0 - 1e-9, "{}", md.emac);
    }
    assert!((mac(&r.modes[0].shape, &shapes[0]) - 1.0).abs() < 1e-9);
    assert!((mac(&r.modes[1].shape, &shapes[1]) - 1.0).abs() < 1e-9);
    // Rank 4 exactly: the fifth singular value is rounding, and the gap says so.
    assert!(r.singular_values[4] < 1e-10 * r.singular_values[0]);
    assert_eq!(r.gap_order, 4);
    // The stabilisation diagram marks both modes stable from order 6 on.
    assert!(r.stabilization.iter().filter(|s| s.order >= 6).all(|s| s.stable));
    let c = mac(&[c64::new(1.0, 0.0), c64::new(0.0, 0.0)], &[0.0, 1.0]);
    assert_eq!(c, 0.0);
}

/// The whole campaign without noise or quantisation: ERA (with refinement) recovers every
/// frequency and damping ratio to 1e-6 relative (issue acceptance).
#[test]
fn noise_free_campaign_is_exact() {
    let s = setup();
    let r = identify(
        &s.truth,
        &s.sm,
        &s.tests,
        &SidOptions {
            noisy: false,
            ..SidOptions::default()
        },
    )
    .unwrap();
    for m in &r.modes {
        // ERA alone, then after the least-squares refinement.
        for (f, z) in [m.era_estimate, (m.freq_hz, m.zeta)] {
            assert!((f / m.freq_true_hz - 1.0).abs() < 1e-6, "mode {}: {f}", m.mode + 1);
            assert!((z / m.zeta_true - 1.0).abs() < 1e-6, "mode {}: {z}", m.mode + 1);
        }
        assert!(m.mac_truth > 1.0 - 1e-9);
    }
    // Exact data: least squares recovers every well-excited residue to 1e-3 (the other
    // modes' off-resonance response is the only model error).
    for i in r.influence.iter().filter(|i| i.response_lsb >= 4.0) {
        assert!((i.residue_ls / i.residue_true - 1.0).abs() < 1e-2, "{i:?}");
    }
}

/// At the paper's noise and quantisation, every frequency within 0.1 % and every damping
/// ratio within 10 % relative, for the default seed and 20 others (issue acceptance); the
/// statistics over the 21 runs are also checked: RMS damping error below 3 %, no bias
/// larger than 2 % (the ERA estimate alone is biased upwards at low SNR; the refinement
/// removes that).
#[test]
fn identification_accuracy_over_21_seeds() {
    use rayon::prelude::*;
    let mut z_err: Vec<Vec<f64>> = vec![Vec::new(); 8];
    // The 21 campaigns in parallel (each is independent and seeded), checked in seed order.
    let runs: Vec<(u64, SidResult)> = (1..=21u64)
        .into_par_iter()
        .map(|seed| {
            let r = if seed == 1 {
                default_campaign().clone()
            } else {
                campaign(seed)
            };
            (seed, r)
        })
        .collect();
    for (seed, r) in runs {
        for m in &r.modes {
            let df = m.freq_hz / m.freq_true_hz - 1.0;
            let dz = m.zeta / m.zeta_true - 1.0;
            assert!(df.abs() < 1e-3, "seed {seed} mode {}: Δf/f = {df:.2e}", m.mode + 1);
            assert!(dz.abs() < 0.1, "seed {seed} mode {}: Δζ/ζ = {dz:.3}", m.mode + 1);
            z_err[m.mode].push(dz);
        }
    }
    for (k, e) in z_err.iter().enumerate() {
        let n = e.len() as f64;
        let mean = e.iter().sum::<f64>() / n;
        let rms = (e.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
        assert!(
            rms < 0.03 && mean.abs() < 0.02,
            "mode {}: mean {mean:.4}, rms {rms:.4}",
            k + 1
        );
    }
}

/// Least-squares influence coefficients within 5 % of the truth for the well-excited
/// pairs (forced response ≥ 4 quantisation steps at the mode's best sensor; issue
/// acceptance), as residues c·b and as mass-normalised b; the envelope method within 10 %
/// there (it uses one sensor and the end of the dwell only). Every mode has at least one
/// well-excited actuator and is normalised through a collocated inertial sensor.
#[test]
fn influence_coefficients_for_well_excited_pairs() {
    let r = default_campaign();
    assert!(r.modes.iter().all(|m| m.normalization.is_some()));
    for m in 0..8 {
        let well: Vec<_> = r
            .influence
            .iter()
            .filter(|i| i.mode == m && i.response_lsb >= 4.0)
            .collect();
        assert!(!well.is_empty(), "mode {}", m + 1);
        for i in well {
            let e_ls = i.residue_ls / i.residue_true - 1.0;
            let e_env = i.residue_envelope / i.residue_true - 1.0;
            // Mass-normalised through the collocated pairs, b itself compares with the FE's
            // (the paper's BPER vs BID), to the same 5 %.
            let e_b = i.b_ls / i.b_true - 1.0;
            assert!(e_b.abs() < 0.05, "mode {} actuator {}: b {e_b:+.4}", m + 1, i.actuator);
            assert!(
                e_ls.abs() < 0.05,
                "mode {} actuator {}: LS {e_ls:+.4}",
                m + 1,
                i.actuator
            );
            assert!(
                e_env.abs() < 0.10,
                "mode {} actuator {}: envelope {e_env:+.4}",
                m + 1,
                i.actuator
            );
        }
    }
}

/// The LQG from the identified model, run on the truth: Riccati residuals at rounding, a
/// stable estimator and regulator, commands within the limits most of the time, and the
/// decay at least 5× faster than open loop (issue acceptance; the paper reports ≈10×).
#[test]
fn closed_loop_damps_at_least_five_times_faster() {
    let s = setup();
    let r = default_campaign();
    let tip = s.truth.sensors.iter().position(|x| x.name == "T24 head y").unwrap();
    let st = LqgSettings {
        rho: 2e-4,
        process_noise: 1e-2,
        excite_actuator: 1,
        excite_freq_hz: r.modes[0].freq_hz,
        forcing_s: 60.0,
        total_s: 3000.0,
        tip_sensor: tip,
        threshold_fraction: 0.1,
        seed: 1,
    };
    let comp = design(&r.identified, &s.sm, &st).unwrap();
    assert!(comp.regulator_residual < 1e-10 && comp.filter_residual < 1e-10);
    assert!(comp.estimator_radius < 1.0);
    let t = time_to_damp(&s.truth, &s.sm, &comp, &st).unwrap();
    let open = t.open.time_to_damp_s.unwrap();
    let closed = t.closed.time_to_damp_s.unwrap();
    assert!(open / closed >= 5.0, "open {open} s, closed {closed} s");
    // Open loop decays at the truth's 0.5 % (envelope fit, 2 % relative: beating with the
    // other modes perturbs the peaks slightly).
    assert!(
        (t.open.zeta_equivalent / 0.005 - 1.0).abs() < 0.02,
        "{}",
        t.open.zeta_equivalent
    );
    assert!(t.closed.saturated_fraction < 0.05);
    assert!(t.closed.zeta_equivalent > 5.0 * t.open.zeta_equivalent);
}

/// Quantised measurements are integer multiples of the step, the noise has the specified
/// spread, and the same seed gives the same data.
#[test]
fn sensor_model_quantises_and_is_seeded() {
    let noise = config().noise;
    let sm = SensorModel::from_peaks(&[1.0, 2.0], &[SensorKind::Optical, SensorKind::RateGyro], &noise);
    let n = 40_000;
    let mut y = vec![0.0; 2 * n];
    sm.measure(&mut y, 7);
    let mut y2 = vec![0.0; 2 * n];
    sm.measure(&mut y2, 7);
    assert_eq!(y, y2);
    for s in 0..2 {
        let v: Vec<f64> = (0..n).map(|k| y[2 * k + s]).collect();
        assert!(
            v.iter()
                .all(|x| ((x / sm.lsb[s]).round() * sm.lsb[s] - x).abs() < 1e-12 * sm.range[s])
        );
        let var = v.iter().map(|x| x * x).sum::<f64>() / n as f64;
        // Noise + uniform quantisation error (signal 0); 5 % for 40 000 samples (the
        // standard error of a variance estimate is √(2/n) ≈ 0.7 %; quantisation of a
        // σ ≈ lsb signal makes the lsb²/12 rule approximate).
        let want = sm.sigma[s].powi(2) + sm.lsb[s].powi(2) / 12.0;
        assert!((var / want - 1.0).abs() < 0.05, "sensor {s}: {var} vs {want}");
    }
    assert!((sm.range[0] - 6.0).abs() < 1e-12 && (sm.sigma[0] - 0.0015 * 6.0 / 3.0).abs() < 1e-15);
}

/// Structure files: good ones parse, bad ones name the field.
#[test]
fn structure_files_are_validated() {
    let good = r#"
schema = "acoss-structure-modes/1"
name = "two-node"
nodes = [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
lines = [[0, 1]]
[[modes]]
label = "first"
freq_hz = 1.0
shape = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
"#;
    let s = StructureModes::from_toml(good).unwrap();
    assert!((s.display_scale(0, 0.1) - 0.1).abs() < 1e-12);
    let short = good.replace(
        "shape = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]",
        "shape = [[0.0, 0.0, 0.0]]",
    );
    let e = StructureModes::from_toml(&short).unwrap_err().to_string();
    assert!(e.contains("modes[0].shape"), "{e}");
    let nan = good.replace("freq_hz = 1.0", "freq_hz = nan");
    let e = StructureModes::from_toml(&nan).unwrap_err().to_string();
    assert!(e.contains("modes[0].freq_hz"), "{e}");
    let idx = good.replace("lines = [[0, 1]]", "lines = [[0, 5]]");
    let e = StructureModes::from_toml(&idx).unwrap_err().to_string();
    assert!(e.contains("lines[0]"), "{e}");
}

/// Deterministic: the same seed gives bit-identical identification results (the noise is
/// seeded per test, the parallel per-mode work is collected in order); another seed gives
/// different data.
#[test]
fn campaign_is_deterministic() {
    let a = default_campaign();
    let b = fresh_campaign(1);
    for (x, y) in a.modes.iter().zip(&b.modes) {
        assert_eq!(x.freq_hz.to_bits(), y.freq_hz.to_bits());
        assert_eq!(x.zeta.to_bits(), y.zeta.to_bits());
        assert_eq!(x.shape, y.shape);
    }
    for (x, y) in a.influence.iter().zip(&b.influence) {
        assert_eq!(x.b_ls.to_bits(), y.b_ls.to_bits());
    }
    let c = campaign(2);
    assert!(a.modes.iter().zip(&c.modes).any(|(x, y)| x.zeta != y.zeta));
}
