//! ERA on a CASES-size block Hankel matrix (issue benchmark): 52 outputs × 7 inputs
//! (free decays), 100 block rows × 100 block columns (H(0) is 5200 × 700), order 16, on
//! synthetic free decays of 8 lightly damped modes with noise. Also the boom stand-in's
//! assembly + generalized eigenproblem (294 DOFs) and one full noisy identification
//! campaign (56 sine-dwell tests, ERA + refinement + influence coefficients; the plan and
//! the sensor ranges are computed once, outside the timed loop).

use acoss_analyses::cases::beam::solve;
use acoss_analyses::cases::era::{EraOptions, era};
use acoss_analyses::cases::sid::{SidOptions, identify, peaks, plan};
use acoss_analyses::cases::sim::{CasesConfig, CasesPlant, SensorKind, SensorModel};
use acoss_analyses::random::normal_pair;
use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn decays(p: usize, r: usize, n: usize, dt: f64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let modes: Vec<(f64, f64)> = (0..8).map(|k| (0.2 + 0.7 * k as f64, 0.005)).collect();
    (0..r)
        .map(|j| {
            let mut y = vec![0.0; n * p];
            for k in 0..n {
                let t = k as f64 * dt;
                for (m, &(w, z)) in modes.iter().enumerate() {
                    let v = (-z * w * t).exp() * (w * t + 0.7 * (j + m) as f64).cos();
                    for s in 0..p {
                        y[k * p + s] += ((s * (m + 1)) as f64 * 0.37).sin() * v;
                    }
                }
                for s in 0..p {
                    y[k * p + s] += 1e-3 * normal_pair(&mut rng).0;
                }
            }
            y
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let (p, r) = (52, 7);
    let d = decays(p, r, 220, 0.1);
    let refs: Vec<&[f64]> = d.iter().map(|v| v.as_slice()).collect();
    let w = vec![1.0; p];
    let mut g = c.benchmark_group("cases");
    g.sample_size(10);
    g.bench_function("era_52_outputs_7_inputs_100_block_rows", |b| {
        b.iter(|| {
            let opts = EraOptions {
                block_rows: 100,
                block_cols: 100,
                order: 16,
                max_stab_order: 0,
            };
            black_box(era(&refs, p, 0.1, &w, &opts).unwrap().modes.len())
        })
    });
    let cfg = CasesConfig::from_toml(acoss_assets::CASES_BOOM.text).unwrap();
    g.bench_function("boom_fe_assembly_and_eigen_294_dofs", |b| {
        b.iter(|| black_box(solve(&cfg.boom, 20).unwrap().modes.len()))
    });
    let model = solve(&cfg.boom, 20).unwrap();
    let truth = CasesPlant::new(&model, &cfg).unwrap();
    let disc = truth.discrete().unwrap();
    let opts = SidOptions::default();
    let tests = plan(&truth, &opts).unwrap();
    let pk = peaks(&truth, &disc, &tests);
    let kinds: Vec<SensorKind> = truth.sensors.iter().map(|s| s.kind).collect();
    let sm = SensorModel::from_peaks(&pk, &kinds, &cfg.noise);
    g.bench_function("identification_campaign_56_tests", |b| {
        b.iter(|| black_box(identify(&truth, &sm, &tests, &opts).unwrap().modes.len()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
