//! Identifiability benchmarks (issue targets): the exact Fisher matrix of `acoss2-advanced`
//! (147 parameters) with its inverse, ≤ 5 ms; Newton–Raphson bias minimisation of a 10-mode
//! model against the 21-mode truth, ≤ 100 ms.

use acoss_analyses::ident::bias::truncation_bias;
use acoss_analyses::ident::exact::{ExactOptions, ExpectedLikelihood, spd_inverse};
use acoss_analyses::ident::minimize::MinimizeOptions;
use acoss_analyses::model::ModalModel;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let adv = ModalModel::from_toml_str(acoss_assets::ACOSS2_ADVANCED.text).unwrap();
    let opts = ExactOptions::position(4e-2, 1e-14);
    let lik = ExpectedLikelihood::new(&adv, &adv, &opts).unwrap();
    let alpha = lik.initial_alpha();
    assert_eq!(alpha.len(), 147);
    c.bench_function("fisher_147_and_inverse", |b| {
        b.iter(|| {
            let h = lik.evaluate(black_box(&alpha), true).hessian.unwrap();
            black_box(spd_inverse(&h).unwrap())
        })
    });
    let lowest: Vec<u32> = adv.sorted_by_frequency().modes.iter().take(10).map(|m| m.id).collect();
    c.bench_function("nr_bias_10_of_21", |b| {
        b.iter(|| {
            black_box(truncation_bias(&adv, black_box(&lowest), &opts, 300.0, &MinimizeOptions::default()).unwrap())
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
