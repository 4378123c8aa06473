//! Certified Nyquist count of the advanced loop (issue target ≤ 50 ms on one core): the
//! 21-mode truth (42 states) with the 32-state LQG compensator of the 16-mode ROM at
//! q = 1e9, default certification (argument steps < π/8). Also the LQG design itself
//! (ROM selection excluded) and the closed-loop eigenvalue check it is compared with.

use acoss_analyses::control::lqg::{LqgOptions, design};
use acoss_analyses::control::nyquist::{NyquistOptions, closed_loop_eigen, nyquist};
use acoss_analyses::control::rom::select_rom;
use acoss_analyses::control::transfer::{ModalPlant, SsTransfer};
use acoss_analyses::lti::ss::StateSpace;
use acoss_analyses::model::ModalModel;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let truth = ModalModel::from_toml_str(acoss_assets::ACOSS2_ADVANCED.text).unwrap();
    let sel = select_rom(&truth, 100.0, 2e-4).unwrap();
    let rom = truth.with_modes(&sel.kept);
    let d = design(&rom, &LqgOptions::report()).unwrap();
    let comp = d.compensator().unwrap();
    let plant = ModalPlant::new(&truth);
    let mut g = c.benchmark_group("control");
    g.bench_function("nyquist_certified_advanced_42_plus_32_states", |b| {
        b.iter(|| {
            let k = SsTransfer::new(&comp).unwrap();
            black_box(nyquist(&plant, &k, &NyquistOptions::default()).unwrap().encirclements)
        })
    });
    let tss = StateSpace::from_modal(&truth);
    g.bench_function("closed_loop_eigenvalues_74_states", |b| {
        b.iter(|| black_box(closed_loop_eigen(&tss, &comp).unwrap().max_real_part))
    });
    g.sample_size(10);
    g.bench_function("lqg_design_with_recovery_sweep", |b| {
        b.iter(|| black_box(design(&rom, &LqgOptions::report()).unwrap().steps.len()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
