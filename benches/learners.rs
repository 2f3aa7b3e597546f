//! Learner benchmarks: one batch subgradient iteration on a generated navigation dataset, the
//! QP build + solve on the shipped tabular dataset, and full bundle fits (to the default
//! certified relative gap of 1e-6) on both.
//! Run: `cargo bench --bench learners`.

use criterion::{criterion_group, criterion_main, Criterion};
use mmp::learn::bundle::BundleParams;
use mmp::learn::qp::QpParams;
use mmp::learn::subgradient::SubgradientParams;
use mmp::learn::Silent;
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

fn bundle_fit(c: &mut Criterion) {
    let mut g = c.benchmark_group("bundle_fit");
    g.sample_size(10);
    let ds = generate_dataset(&NavSynth::default()).unwrap();
    let ex = ds.examples(GridLoss::State, 1.0).unwrap();
    let bounds = ds.bounds(1.0, 0.01);
    let learner = BundleParams::default().validate().unwrap();
    g.bench_function("nav_128x128_8_paths_to_1e-6", |b| {
        b.iter(|| black_box(learner.fit(&ex, &bounds, &mut Silent).unwrap().objective))
    });
    let tab = mmp::io::tabular::read_tabular("examples/tabular.json".as_ref()).unwrap();
    let tex = tab.examples(None, None).unwrap();
    let tb = tab.bounds();
    g.bench_function("tabular_example_to_1e-6", |b| {
        b.iter(|| black_box(learner.fit(&tex, &tb, &mut Silent).unwrap().objective))
    });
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

criterion_group!(benches, subgradient_iteration, qp, bundle_fit);
criterion_main!(benches);
