//! Expected-likelihood sweeps (issue targets on this 2-core machine): a 201×201 (ω, ζ) grid
//! with the Kalman filter, one-mode model, against the 7-mode roll truth (≤ 2 s) and the
//! 21-mode 3×3 advanced truth (≤ 10 s). Uses all cores (rayon).

use acoss_analyses::likelihood::expected::KalmanLikelihood;
use acoss_analyses::likelihood::{KalmanSetup, sweep};
use acoss_analyses::model::ModalModel;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;

fn grid(truth: &ModalModel, id: u32) -> (Vec<f64>, Vec<f64>) {
    let m = truth.mode(id).unwrap();
    let w = (0..201)
        .map(|k| m.omega_rad_per_s * (0.97 + 0.06 * k as f64 / 200.0))
        .collect();
    let z = (0..201).map(|k| m.zeta * (0.5 + 1.5 * k as f64 / 200.0)).collect();
    (w, z)
}

fn bench(c: &mut Criterion) {
    let base = ModalModel::from_toml_str(acoss_assets::ACOSS2_BASELINE.text).unwrap();
    let ids = base.group("roll").unwrap().modes.clone();
    let roll = base.with_modes(&ids).siso(0, 0);
    let adv = ModalModel::from_toml_str(acoss_assets::ACOSS2_ADVANCED.text).unwrap();
    let setup = KalmanSetup::report();
    let mut g = c.benchmark_group("likelihood_sweep_201x201");
    g.sample_size(10).measurement_time(Duration::from_secs(40));
    for (name, truth) in [("roll_7_modes_siso", &roll), ("advanced_21_modes_3x3", &adv)] {
        let lik = KalmanLikelihood::new(truth, &setup).unwrap();
        let model = truth.with_modes(&[9]);
        let (w, z) = grid(truth, 9);
        g.bench_function(name, |b| {
            b.iter(|| black_box(sweep::sweep(&lik, &model, 9, &w, &z, &|_| {}).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
