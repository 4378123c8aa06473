//! The optimal-control model of seed 001 (issue: "one model evaluation (covariance +
//! describing function at 10 frequencies) and one full identification, each with its
//! time"). Pursuit tasks at the printed frequency-match parameters (Tables 1, 2).

use acoss_analyses::ocm::freq::describing_function;
use acoss_analyses::ocm::ident::{Match, Problem, exact_statistics};
use acoss_analyses::ocm::model::{Conventions, Params, solve};
use acoss_analyses::ocm::tasks::{Plant, input_frequencies, pursuit};
use acoss_analyses::studies::ocm::{OcmPrinted, Which, free_params, offset_start, printed_params};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn printed(plant: Plant) -> Params {
    let pr = OcmPrinted::from_toml_str(acoss_assets::OCM_PRINTED.text).unwrap();
    printed_params(&pr, plant, Which::Frequency).0
}

fn bench(c: &mut Criterion) {
    let conv = Conventions::default();
    let om = input_frequencies(100.0);
    let mut g = c.benchmark_group("ocm");
    for (plant, tag) in [(Plant::Integrator, "k_s"), (Plant::DoubleIntegrator, "k_s2")] {
        let task = pursuit(plant, 1.0);
        let p = printed(plant);
        g.bench_function(format!("model_covariance_and_df_10_freqs_{tag}"), |b| {
            b.iter(|| {
                let sol = solve(&task, &p, &conv).unwrap();
                black_box((sol.x[(0, 2)], describing_function(&task, &sol, &om)[9].remnant))
            })
        });
        let (cov, fr) = exact_statistics(&task, &p, &conv, &om, (0.05, 0.05, 5.0, 0.1)).unwrap();
        let free = free_params(plant, &p);
        let start = offset_start(&p, &free);
        g.sample_size(10);
        g.bench_function(format!("identify_8_params_mt_mf_from_25pc_off_{tag}"), |b| {
            b.iter(|| {
                let pr = Problem {
                    task: &task,
                    conv: &conv,
                    base: start.clone(),
                    free: free.clone(),
                    cov: Some(&cov),
                    freq: Some(&fr),
                    what: Match::Both,
                };
                black_box(pr.fit().unwrap().cost)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
