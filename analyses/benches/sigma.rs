//! σ(G(jω)) of the 21-mode, 3×3 `acoss2-advanced` model at 10⁴ log-spaced frequencies
//! (the foundation issue's target: ≤ 7.5 ms on one core; python-control's
//! `singular_values_response` on the same 42-state system takes ~150 ms here).

use acoss_analyses::freq::{ModalResponse, log_grid};
use acoss_analyses::model::ModalModel;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let m = ModalModel::from_toml_str(acoss_assets::ACOSS2_ADVANCED.text).expect("embedded model");
    let omega = log_grid(0.1, 1000.0, 10_000);
    let resp = ModalResponse::new(&m);
    c.bench_function("sigma_acoss2_advanced_1e4_freqs", |b| {
        b.iter(|| black_box(resp.singular_values(black_box(&omega))))
    });
    c.bench_function("sigma_acoss2_advanced_1e4_freqs_incl_setup", |b| {
        b.iter(|| black_box(ModalResponse::new(black_box(&m)).singular_values(black_box(&omega))))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
