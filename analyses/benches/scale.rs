//! A 500-mode 6×6 structure through every verb's numerics (the "your own structure"
//! issue's scale targets, on this 2-core machine, one thread: run with
//! `RAYON_NUM_THREADS=1 cargo bench --bench scale`), with the peers timed right after by
//! `OPENBLAS_NUM_THREADS=1 python3 tools/peers/scale.py` on the same model (it asks
//! `acoss model synthetic` for it):
//!
//! * sigma: σ(G(jω)) at 10⁴ frequencies (target ≤ 1 s);
//! * pzmap: transmission zeros of the 1000-state 6×6 system (≤ 5 s; peer python-control
//!   with Slycot AB08ND);
//! * nyquist: certified det[I + KG] count with the LQG compensator of the 101-mode ROM
//!   (≤ 10 s);
//! * lqg: the Section 6 design on a 101-mode ROM (modes below 2 rad/s; ≤ 10 s);
//! * exact identifiability: Table 6-4's errors of all 6500 parameters (≤ 5 s, ≤ 300 MB);
//! * likelihood: a 101 × 101 expected-likelihood sweep of mode 100 (≤ 30 s);
//! * CARE at n = 1000 (peer scipy `solve_continuous_are`).
//!
//! The model: `SyntheticSpec::new(500, 6, 6).omega_range(0.5, 500.0)`, seed 1, ζ = 0.005 —
//! `acoss model synthetic --modes 500 --inputs 6 --outputs 6 --omega-min 0.5 --omega-max 500`.

use acoss_analyses::control::nyquist::{NyquistOptions, nyquist};
use acoss_analyses::control::transfer::{ModalPlant, SsTransfer};
use acoss_analyses::freq::{ModalResponse, log_grid};
use acoss_analyses::ident::NoiseSetup;
use acoss_analyses::ident::tables::exact_mode_errors;
use acoss_analyses::likelihood::KalmanSetup;
use acoss_analyses::linalg::riccati::care;
use acoss_analyses::lti::ss::StateSpace;
use acoss_analyses::lti::zeros::invariant_zeros;
use acoss_analyses::model::OutputKind;
use acoss_analyses::section3::TestSignal;
use acoss_analyses::studies::SourcedModel;
use acoss_analyses::studies::control::{LqgSettings, advanced_design};
use acoss_analyses::studies::likelihood::{LikelihoodSettings, SweepGrid, likelihood_surface};
use acoss_analyses::synthetic::{SyntheticSpec, modal_model};
use criterion::{Criterion, criterion_group, criterion_main};
use faer::Mat;
use rand::{RngExt, SeedableRng};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let model = modal_model(&SyntheticSpec::new(500, 6, 6).omega_range(0.5, 500.0));
    let sm = SourcedModel {
        model: model.clone(),
        source: "synthetic".into(),
    };
    let mut g = c.benchmark_group("scale_500m_6x6");
    g.sample_size(10);
    g.warm_up_time(Duration::from_millis(500));
    g.measurement_time(Duration::from_secs(5));

    let omega = log_grid(0.05, 5000.0, 10_000);
    g.bench_function("sigma_1e4_freqs", |b| {
        b.iter(|| black_box(ModalResponse::new(black_box(&model)).singular_values(black_box(&omega))))
    });

    let ss = StateSpace::from_modal(&model);
    g.bench_function("pzmap_zeros_1000_states", |b| {
        b.iter(|| black_box(invariant_zeros(&ss.a, &ss.b, &ss.c, &ss.d).unwrap()))
    });

    let settings = LqgSettings {
        bandwidth_rad_per_s: 1.0,
        rom_cutoff_rad_per_s: 2.0,
        ..LqgSettings::default()
    };
    g.bench_function("lqg_rom_101_modes", |b| {
        b.iter(|| black_box(advanced_design(black_box(&sm), &settings).unwrap()))
    });
    let design = advanced_design(&sm, &settings).unwrap();
    assert_eq!(design.sel.kept.len(), 101, "ROM size");
    let k = design.d.compensator().unwrap();
    let plant = ModalPlant::new(&model);
    let kt = SsTransfer::new(&k).unwrap();
    let opts = NyquistOptions {
        max_phase_step_rad: std::f64::consts::PI / 32.0,
        ..NyquistOptions::default()
    };
    g.bench_function("nyquist_lqg_loop", |b| {
        b.iter(|| black_box(nyquist(&plant, &kt, &opts).unwrap()))
    });

    let setup = NoiseSetup::report(TestSignal::Ts1, OutputKind::Position);
    g.bench_function("exact_identifiability_6500_params", |b| {
        b.iter(|| black_box(exact_mode_errors(black_box(&model), &setup).unwrap()))
    });

    let ls = LikelihoodSettings {
        caption: String::new(),
        reproduces: String::new(),
        mode: 100,
        setup: KalmanSetup::report(),
        grid: SweepGrid {
            omega: (0.985, 1.015, 101),
            zeta: (0.6, 1.5, 101),
            log_omega: false,
        },
        comparison: String::new(),
    };
    g.bench_function("likelihood_101x101", |b| {
        b.iter(|| black_box(likelihood_surface(&sm, &ls, &|_| {}).unwrap()))
    });
    g.finish();

    // CARE at n = 1000 on the kernels bench's kind of random stable system.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let n = 1000;
    let r = Mat::from_fn(n, n, |_, _| rng.random::<f64>() - 0.5);
    let shift = r
        .eigenvalues()
        .unwrap()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
        + 0.5;
    let a = &r - Mat::<f64>::identity(n, n) * shift;
    let gq = Mat::from_fn(n, n, |_, _| rng.random::<f64>() - 0.5);
    let q = &gq * gq.transpose();
    let bm = Mat::from_fn(n, 3, |_, _| rng.random::<f64>() - 0.5);
    let rr = Mat::<f64>::identity(3, 3);
    let mut g = c.benchmark_group("n1000");
    g.sample_size(10);
    g.warm_up_time(Duration::from_millis(100));
    g.measurement_time(Duration::from_secs(30));
    g.bench_function("care_n1000", |b| {
        b.iter(|| black_box(care(&a, &bm, &q, &rr, None).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
