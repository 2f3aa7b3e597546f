//! The bundle learner: its optimum equals the QP's (tabular and grid, with and without the
//! positivity box), its lower bound never exceeds the true optimum, it beats the
//! subgradient method and never stays at its start on generated terrain, resume equals an
//! uninterrupted run, and the thread count does not change the result.

use mmp::learn::bundle::{BundleParams, BundleState};
use mmp::learn::qp::QpParams;
use mmp::learn::subgradient::SubgradientParams;
use mmp::learn::{evaluate, Bounds, GridExample, GridLoss, GridMap, TabularExample};
use mmp::learn::{Control, IterationRecord, Silent, Snapshot};
use mmp::nav::{generate_dataset, NavSynth};
use mmp::rng::Rng;
use mmp::synth::{tabular_gridworlds, TabularSynth};
use std::sync::Arc;

fn tabular(seed: u64, size: usize) -> Vec<TabularExample> {
    let (ds, _) = tabular_gridworlds(&TabularSynth {
        seed,
        size,
        ..Default::default()
    });
    ds.examples(None, None).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-12)
}

fn bundle(lambda: f64, tolerance: f64) -> BundleParams {
    BundleParams {
        lambda,
        iterations: 500,
        tolerance,
        ..Default::default()
    }
}

/// Bundle optimum = QP optimum, and every lower bound it reports is ≤ the QP optimum.
fn agrees_with_qp<E: mmp::learn::MarginExample>(
    what: &str,
    ex: &[E],
    tab: &[TabularExample],
    bounds: &Bounds,
    lambda: f64,
) {
    let qp = QpParams {
        lambda,
        ..Default::default()
    }
    .fit(tab, bounds)
    .unwrap();
    let mut bounds_seen = Vec::new();
    let mut obs = |r: &IterationRecord| {
        bounds_seen.push(r.lower_bound);
        Control::Continue
    };
    let fit = bundle(lambda, 1e-8)
        .validate()
        .unwrap()
        .fit(ex, bounds, &mut obs)
        .unwrap();
    assert!(
        rel(fit.objective, qp.objective) < 1e-6,
        "{what}: bundle {} vs QP {}",
        fit.objective,
        qp.objective
    );
    // the certificate: U − L ≥ U − c* ≥ 0, so L ≤ c* (up to the QP's own accuracy)
    let slack = 1e-7 * qp.objective.abs().max(1.0);
    for (t, lb) in bounds_seen.iter().enumerate() {
        assert!(
            *lb <= qp.objective + slack,
            "{what}: lower bound {lb} at iteration {} exceeds the optimum {}",
            t + 1,
            qp.objective
        );
    }
    assert!(
        fit.gap <= 1e-8 * fit.objective.abs() + 1e-12,
        "{what}: gap {}",
        fit.gap
    );
    // the reported objective is c(w) evaluated independently
    let c = evaluate(ex, &fit.weights, lambda).unwrap().objective;
    assert!(
        rel(c, fit.objective) < 1e-12,
        "{what}: c(w) {c} vs {}",
        fit.objective
    );
    for (j, w) in fit.weights.iter().enumerate() {
        assert!(
            *w >= bounds.lower[j] && *w <= bounds.upper[j],
            "{what}: weight {j} = {w} leaves the box"
        );
    }
}

#[test]
fn tabular_bundle_optimum_equals_qp_with_and_without_positivity() {
    for seed in [1, 2, 3] {
        for lambda in [1.0, 0.01] {
            let ex = tabular(seed, 4);
            let d = ex[0].features().dim();
            agrees_with_qp(
                &format!("seed {seed} λ {lambda} free"),
                &ex,
                &ex,
                &Bounds::free(d),
                lambda,
            );
            // rewards ≤ 0 componentwise: an upper box, so the bound constraints are active
            let boxed = Bounds {
                lower: vec![f64::NEG_INFINITY; d],
                upper: vec![0.0; d],
            };
            agrees_with_qp(
                &format!("seed {seed} λ {lambda} boxed"),
                &ex,
                &ex,
                &boxed,
                lambda,
            );
        }
    }
}

#[test]
fn grid_bundle_optimum_equals_qp_under_positivity() {
    // a random 6×6 map with two features and two crossing paths
    let mut rng = Rng(5);
    let (h, w, d) = (6, 6, 2);
    let feats: Vec<f32> = (0..h * w * d).map(|_| rng.uniform() as f32).collect();
    let map = Arc::new(GridMap::new(h, w, d, feats, None).unwrap());
    let planner = mmp::plan::GridPlanner::new(h, w);
    let paths = [
        vec![(0, 0), (1, 1), (2, 2), (3, 3), (4, 4), (5, 5)],
        vec![(5, 0), (4, 0), (3, 1), (2, 2), (1, 3), (0, 4), (0, 5)],
    ];
    let ex: Vec<GridExample> = paths
        .iter()
        .map(|p| {
            GridExample::new(map.clone(), p.clone(), planner, GridLoss::State, 1.0, 1.0).unwrap()
        })
        .collect();
    let tab: Vec<TabularExample> = ex.iter().map(|e| e.to_tabular().unwrap()).collect();
    for lambda in [0.5, 0.01] {
        agrees_with_qp(
            &format!("6×6 λ {lambda}"),
            &ex,
            &tab,
            &Bounds::positive_costs(d + 1, 1.0, 0.01),
            lambda,
        );
    }
    // generated terrain: 24² with 8 features, 2 maps × 2 paths
    let ds = generate_dataset(&NavSynth {
        size: 24,
        maps: 2,
        paths: 2,
        seed: 3,
        ..Default::default()
    })
    .unwrap();
    let ex = ds.examples(GridLoss::State, 1.0).unwrap();
    let tab: Vec<TabularExample> = ex.iter().map(|e| e.to_tabular().unwrap()).collect();
    agrees_with_qp("terrain 24²", &ex, &tab, &ds.bounds(1.0, 0.01), 0.01);
}

/// On generated terrain of several sizes, map counts and seeds the default learner leaves
/// its start, certifies its gap, and is never worse than the subgradient method.
#[test]
fn bundle_never_stays_at_its_start_on_generated_terrain() {
    for (size, maps, paths, seed) in [(48, 4, 3, 1), (64, 3, 2, 2), (96, 8, 3, 3)] {
        let ds = generate_dataset(&NavSynth {
            size,
            maps,
            paths,
            seed,
            ..Default::default()
        })
        .unwrap();
        let ex = ds.examples(GridLoss::State, 1.0).unwrap();
        let b = ds.bounds(1.0, 0.01);
        let p = BundleParams::default();
        let what = format!("{size}² × {maps} maps × {paths} paths, seed {seed}");
        let fit = p
            .clone()
            .validate()
            .unwrap()
            .fit(&ex, &b, &mut Silent)
            .unwrap();
        let c0 = evaluate(&ex, &b.origin(), p.lambda).unwrap().objective;
        assert!(
            fit.objective < 0.9 * c0,
            "{what}: objective {} vs start {c0}",
            fit.objective
        );
        assert!(
            fit.weights[1..].iter().any(|w| *w > 1e-6),
            "{what}: bias-only model"
        );
        assert!(
            fit.gap <= p.tolerance * fit.objective.abs(),
            "{what}: gap {} not certified",
            fit.gap
        );
        let sg = SubgradientParams::default()
            .validate()
            .unwrap()
            .fit(&ex, &b, &mut Silent)
            .unwrap();
        assert!(
            fit.objective <= sg.objective + 1e-9,
            "{what}: bundle {} vs subgradient {}",
            fit.objective,
            sg.objective
        );
        // and the subgradient method's own certificate agrees with the bundle optimum
        assert!(sg.lower_bound <= fit.objective + 1e-9);
        assert!(fit.lower_bound <= sg.objective + 1e-9);
    }
}

#[test]
fn resume_from_a_serialised_state_equals_an_uninterrupted_run() {
    let ex = tabular(4, 5);
    let b = Bounds::free(ex[0].features().dim());
    let learner = bundle(0.01, 0.0).validate().unwrap();
    let full = {
        let mut p = learner.params().clone();
        p.iterations = 12;
        p.validate().unwrap().fit(&ex, &b, &mut Silent).unwrap()
    };
    // stop after 5 iterations, keep the state as a checkpoint file would
    let mut saved: Option<String> = None;
    let mut obs = |r: &IterationRecord| {
        if r.iteration == 5 {
            if let Snapshot::Bundle(s) = r.state {
                saved = Some(serde_json::to_string(s).unwrap());
            }
            return Control::Stop;
        }
        Control::Continue
    };
    let mut p = learner.params().clone();
    p.iterations = 12;
    let part = p
        .clone()
        .validate()
        .unwrap()
        .fit(&ex, &b, &mut obs)
        .unwrap();
    assert_eq!(part.iterations, 5);
    let state: BundleState = serde_json::from_str(&saved.unwrap()).unwrap();
    let resumed = p
        .validate()
        .unwrap()
        .resume(&ex, &b, state, &mut Silent)
        .unwrap();
    assert_eq!(resumed.iterations, full.iterations);
    assert_eq!(resumed.weights, full.weights);
    assert_eq!(resumed.objective.to_bits(), full.objective.to_bits());
    assert_eq!(resumed.lower_bound.to_bits(), full.lower_bound.to_bits());
}

#[test]
fn bundle_results_do_not_depend_on_thread_count() {
    let ds = generate_dataset(&NavSynth {
        size: 32,
        maps: 2,
        paths: 3,
        seed: 9,
        ..Default::default()
    })
    .unwrap();
    let ex = ds.examples(GridLoss::State, 1.0).unwrap();
    let b = ds.bounds(1.0, 0.01);
    let p = BundleParams::default().validate().unwrap();
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| p.fit(&ex, &b, &mut Silent).unwrap())
    };
    let (a, c) = (run(1), run(2));
    assert_eq!(a.weights, c.weights);
    assert_eq!(a.objective.to_bits(), c.objective.to_bits());
    assert_eq!(a.iterations, c.iterations);
}

#[test]
fn bundle_parameter_validation() {
    let bad = |p: BundleParams, name: &str| {
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    };
    bad(
        BundleParams {
            lambda: -1.0,
            ..Default::default()
        },
        "lambda",
    );
    bad(
        BundleParams {
            iterations: 0,
            ..Default::default()
        },
        "iterations",
    );
    bad(
        BundleParams {
            tolerance: f64::NAN,
            ..Default::default()
        },
        "tolerance",
    );
}
