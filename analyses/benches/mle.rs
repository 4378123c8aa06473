//! Identification from records (issue 14): "identify 10 modes of a 3×3 model from 60,000
//! samples ≤ 5 s", timed beside scipy's `least_squares` on the same output-error fit
//! (`tools/peers/mle_peer.py`, run right after with one thread; ratio in the README).
//! Run with `RAYON_NUM_THREADS=1 cargo bench -p acoss-analyses --bench mle`.

use acoss_analyses::mle::experiment::simulate;
use acoss_analyses::mle::procedure::{IdentifyOptions, identify};
use acoss_analyses::model::{ModalModel, OutputKind};
use acoss_analyses::studies::records::{advanced_design, advanced_first};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

/// The start of the benchmark and of the peer: ω 0.2 % off (alternating sign), ζ +10 %,
/// b −5 %, c +5 % — inside the frequency valleys (2ζ = 1 %), as after a ground test.
pub fn offset_start(truth: &ModalModel) -> ModalModel {
    let mut s = truth.clone();
    for (k, m) in s.modes.iter_mut().enumerate() {
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        m.omega_rad_per_s *= 1.0 + sign * 0.002;
        m.zeta *= 1.1;
        m.b.iter_mut().for_each(|x| *x *= 0.95);
        m.c.iter_mut().for_each(|x| *x *= 1.05);
    }
    s
}

fn bench(c: &mut Criterion) {
    let adv = ModalModel::from_toml_str(acoss_assets::ACOSS2_ADVANCED.text).unwrap();
    let truth = advanced_first(&adv, 10, OutputKind::Rate);
    let design = advanced_design();
    let exp = simulate(&truth, &design).unwrap();
    let start = offset_start(&truth);
    let opts = IdentifyOptions {
        r0: Some(design.r0),
        ..IdentifyOptions::output_error()
    };
    let mut g = c.benchmark_group("mle");
    g.sample_size(10);
    g.bench_function("simulate_10_modes_3x3_60000_samples", |b| {
        b.iter(|| black_box(simulate(&truth, &design).unwrap().y[1000]))
    });
    g.bench_function("identify_10_modes_3x3_60000_samples_output_error", |b| {
        b.iter(|| black_box(identify(&exp, &start, &opts).unwrap().value))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
