//! Learner benchmarks: one batch subgradient iteration on a generated navigation dataset and
//! the QP build + solve on the shipped tabular dataset.
//! Run: `cargo bench --bench learners`.

use criterion::{criterion_group, criterion_main, Criterion};
use mmp::learn::qp::QpParams;
use mmp::learn::subgradient::{Silent, SubgradientParams};
use mmp::learn::{evaluate, GridLoss};
use mmp::nav::{generate_dataset, NavSynth};
use std::hint::black_box;

fn subgradient_iteration(c: &mut Criterion) {
    let mut g = c.benchmark_group("subgradient_iteration");
    g.sample_size(10);
    for size in [128usize, 512] {
        let ds = generate_dataset(&NavSynth {
            size,
            maps: 2,
            paths: 4,
            ..Default::default()
        })
        .unwrap();
        let ex = ds.examples(GridLoss::State, 1.0).unwrap();
        let w = ds.bounds(1.0, 0.01).origin();
        g.bench_function(format!("nav_{size}x{size}_8_paths"), |b| {
            b.iter(|| black_box(evaluate(&ex, &w, 0.01).unwrap().objective))
        });
    }
    g.finish();
}

fn qp(c: &mut Criterion) {
    let ds = mmp::io::tabular::read_tabular("examples/tabular.json".as_ref()).unwrap();
    let ex = ds.examples(None, None).unwrap();
    let b = ds.bounds();
    let mut g = c.benchmark_group("qp");
    g.sample_size(10);
    let p = QpParams {
        lambda: 1.0,
        ..Default::default()
    };
    g.bench_function("tabular_example_build", |bch| {
        bch.iter(|| black_box(p.build(&ex, &b).unwrap().n_vars))
    });
    g.bench_function("tabular_example_build_and_solve", |bch| {
        bch.iter(|| black_box(p.fit(&ex, &b).unwrap().objective))
    });
    let sg = SubgradientParams {
        lambda: 1.0,
        iterations: 100,
        tolerance: 0.0,
        ..Default::default()
    }
    .validate()
    .unwrap();
    g.bench_function("tabular_example_subgradient_100_iterations", |bch| {
        bch.iter(|| black_box(sg.fit(&ex, &b, &mut Silent).unwrap().objective))
    });
    g.finish();
}

criterion_group!(benches, subgradient_iteration, qp);
criterion_main!(benches);
