//! Numerical-core benchmarks on seeded random stable systems (one core): continuous
//! Lyapunov at n = 168 (84-mode truth), discrete Lyapunov at n = 60 ×1000 calls (a
//! likelihood sweep), CARE and DARE at n = 48 (the ACOSS LQG compensator size), zeros
//! of a 48-state 3×3 system. scipy on this machine (median of 5): CARE 9.6 ms, DARE
//! 14 ms, Lyapunov n = 168 24 ms.

use acoss_analyses::linalg::lyapunov::{dlyap, lyap};
use acoss_analyses::linalg::riccati::{care, dare};
use acoss_analyses::lti::zeros::invariant_zeros;
use criterion::{Criterion, criterion_group, criterion_main};
use faer::Mat;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn random(rng: &mut ChaCha8Rng, m: usize, n: usize) -> Mat<f64> {
    Mat::from_fn(m, n, |_, _| rng.random::<f64>() - 0.5)
}

fn stable(rng: &mut ChaCha8Rng, n: usize) -> Mat<f64> {
    let r = random(rng, n, n);
    let shift = r
        .eigenvalues()
        .unwrap()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
        + 0.5;
    &r - Mat::<f64>::identity(n, n) * shift
}

fn schur_stable(rng: &mut ChaCha8Rng, n: usize) -> Mat<f64> {
    let r = random(rng, n, n);
    let rho = r.eigenvalues().unwrap().iter().map(|z| z.norm()).fold(0.0, f64::max);
    &r * (0.9 / rho)
}

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let a168 = stable(&mut rng, 168);
    let g = random(&mut rng, 168, 168);
    let q168 = &g * g.transpose();
    c.bench_function("lyap_n168", |b| {
        b.iter(|| black_box(lyap(black_box(&a168), black_box(&q168)).unwrap()))
    });
    c.bench_function("schur_n168", |b| {
        b.iter(|| black_box(acoss_analyses::linalg::schur::real_schur(black_box(a168.as_ref())).unwrap()))
    });
    let a1000 = stable(&mut rng, 1000);
    let g = random(&mut rng, 1000, 1000);
    let q1000 = &g * g.transpose();
    let mut big = c.benchmark_group("n1000");
    big.sample_size(10);
    big.bench_function("schur_n1000", |b| {
        b.iter(|| black_box(acoss_analyses::linalg::schur::real_schur(black_box(a1000.as_ref())).unwrap()))
    });
    big.bench_function("lyap_n1000", |b| {
        b.iter(|| black_box(lyap(black_box(&a1000), black_box(&q1000)).unwrap()))
    });
    big.finish();
    let a48 = stable(&mut rng, 48);
    let b48 = random(&mut rng, 48, 3);
    let g = random(&mut rng, 48, 48);
    let q48 = &g * g.transpose();
    let r3 = Mat::<f64>::identity(3, 3);
    c.bench_function("care_n48_m3", |b| {
        b.iter(|| black_box(care(&a48, &b48, &q48, &r3, None).unwrap()))
    });
    let ad48 = schur_stable(&mut rng, 48);
    c.bench_function("dare_n48_m3", |b| {
        b.iter(|| black_box(dare(&ad48, &b48, &q48, &r3, None).unwrap()))
    });
    let (bz, cz, dz) = (
        random(&mut rng, 48, 3),
        random(&mut rng, 3, 48),
        Mat::<f64>::zeros(3, 3),
    );
    c.bench_function("zeros_n48_3x3", |b| {
        b.iter(|| black_box(invariant_zeros(&a48, &bz, &cz, &dz).unwrap()))
    });
    let a60 = schur_stable(&mut rng, 60);
    let g = random(&mut rng, 60, 60);
    let q60 = &g * g.transpose();
    let mut group = c.benchmark_group("dlyap");
    group.sample_size(10);
    group.bench_function("dlyap_n60_x1000", |b| {
        b.iter(|| {
            for _ in 0..1000 {
                black_box(dlyap(black_box(&a60), black_box(&q60)).unwrap());
            }
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
