//! DAgger's choice of queries: the model's doubt about a plan (the hinge the plan would pay
//! as a demonstration, relative to its cost) against a hand computation and an independent
//! search, and a round's queries: half random, half the most doubted of their candidates.

mod common;

use mmp::data::{GridDataset, GridRecord};
use mmp::learn::{Control, GridMap};
use mmp::model::{LossSpec, Model, ModelKind, Origin};
use mmp::nav::interactive::{
    dagger, doubtful_queries, DaggerConfig, DaggerQueries, GridTerrain, Terrain,
};
use mmp::nav::{generate_split, NavSynth};
use mmp::plan::Connectivity;
use std::sync::Arc;

/// A one-map dataset of `rows` × `cols` with one feature (0 everywhere), `blocked` cells,
/// a true cost of 1, and one demonstration from `start` to `goal` along `path`.
fn one_map(
    rows: usize,
    cols: usize,
    blocked: &[(usize, usize)],
    path: Vec<(usize, usize)>,
) -> GridDataset {
    let mut b = vec![false; rows * cols];
    for &(r, c) in blocked {
        b[r * cols + c] = true;
    }
    let map = GridMap::new(rows, cols, 1, vec![0.0; rows * cols], Some(b)).unwrap();
    GridDataset::new(
        vec!["zero".into()],
        Connectivity::Eight,
        vec![GridRecord {
            map: Arc::new(map),
            paths: vec![path],
            waypoints: Vec::new(),
            weight: 1.0,
            true_cost: Some(vec![1.0; rows * cols]),
        }],
    )
    .unwrap()
}

/// A grid model of cost `bias` on every cell.
fn uniform(bias: f64) -> Model {
    Model::linear(
        ModelKind::Grid,
        vec!["zero".into()],
        &[bias, 0.0],
        Origin::parse("bundle"),
        0.01,
        Some(8),
        LossSpec::default(),
    )
}

#[test]
fn doubt_of_a_straight_plan_on_open_ground_by_hand() {
    // 3 × 5, cost 2 everywhere; the plan runs along row 0 from (0,0) to (0,4): 4 moves of
    // cost 2, c(p) = 8. Off the plan the loss-augmented cost is 2 − 1 = 1, and the cheapest
    // rival dips into row 1: two diagonals (2+1)/2·√2 and two straight moves of 1, so
    // c̃* = 3√2 + 2 and doubt = (8 − 3√2 − 2)/8.
    let plan: Vec<(usize, usize)> = (0..5).map(|c| (0, c)).collect();
    let ds = one_map(3, 5, &[], plan.clone());
    let terrain = GridTerrain::new(&ds).unwrap();
    let doubt = terrain.doubt(&uniform(2.0), 0, &plan, 1.0).unwrap();
    let expected = (8.0 - 3.0 * 2f64.sqrt() - 2.0) / 8.0;
    assert!((doubt - expected).abs() < 1e-12, "{doubt} vs {expected}");
    // a larger loss makes every rival cheaper: more doubt; no loss, no rival is cheaper
    assert!(terrain.doubt(&uniform(2.0), 0, &plan, 1.5).unwrap() > doubt);
    assert_eq!(terrain.doubt(&uniform(2.0), 0, &plan, 0.0).unwrap(), 0.0);
}

#[test]
fn a_plan_with_no_rival_has_no_doubt() {
    // a corridor one cell wide: row 1 of 3 × 6 is open, rows 0 and 2 blocked — the plan
    // is the only path, whatever the loss
    let blocked: Vec<(usize, usize)> = (0..6).flat_map(|c| [(0, c), (2, c)]).collect();
    let plan: Vec<(usize, usize)> = (0..6).map(|c| (1, c)).collect();
    let ds = one_map(3, 6, &blocked, plan.clone());
    let terrain = GridTerrain::new(&ds).unwrap();
    for loss in [0.5, 1.0, 1.9] {
        assert_eq!(terrain.doubt(&uniform(2.0), 0, &plan, loss).unwrap(), 0.0);
    }
}

fn nav(seed: u64) -> (GridDataset, GridDataset) {
    let s = NavSynth {
        size: 32,
        maps: 2,
        paths: 3,
        seed,
        ..Default::default()
    };
    generate_split(&s, 2).unwrap()
}

#[test]
fn doubt_equals_the_relative_hinge_by_an_independent_search() {
    let (ds, _) = nav(5);
    let model = mmp::train::train(
        &mmp::train::Dataset::Grid(ds.clone()),
        &mmp::train::TrainConfig::from(mmp::train::LearnerParams::default().with_lambda(0.01)),
        &mut mmp::learn::Silent,
    )
    .unwrap()
    .model;
    let terrain = GridTerrain::new(&ds).unwrap();
    let mut positive = 0;
    for q in terrain.random_queries(12, 3) {
        let plan = terrain.plan_model(&model, q.map, q.start, q.goal).unwrap();
        let map = &ds.maps[q.map].map;
        let p = ds.planner(q.map);
        let cost = model.grid_cost_map(map);
        // c̃: the loss-augmented costs, 1 less off the plan (the learners' state loss)
        let augmented: Vec<f64> = (0..cost.len())
            .map(|i| {
                let cell = (i / map.cols(), i % map.cols());
                if cost[i].is_finite() && !plan.contains(&cell) {
                    (cost[i] - 1.0).max(mmp::learn::POSITIVITY_EPSILON)
                } else {
                    cost[i]
                }
            })
            .collect();
        let plan_cost = p.path_cost(&cost, &plan);
        let expected =
            (plan_cost - common::grid_distance(&p, &augmented, q.start, q.goal)) / plan_cost;
        let doubt = terrain.doubt(&model, q.map, &plan, 1.0).unwrap();
        assert!(
            (doubt - expected).abs() < 1e-9,
            "{q:?}: {doubt} vs {expected}"
        );
        assert!((0.0..1.0).contains(&doubt));
        positive += usize::from(doubt > 1e-6);
    }
    // on open terrain most plans have rivals within their loss
    assert!(positive > 0);
}

#[test]
fn a_rounds_queries_are_half_random_half_the_most_doubted() {
    let (ds, _) = nav(7);
    let terrain = GridTerrain::new(&ds).unwrap();
    // a strongly regularised model: its plans range from sure to doubtful
    let model = mmp::train::train(
        &mmp::train::Dataset::Grid(ds.clone()),
        &mmp::train::TrainConfig::from(mmp::train::LearnerParams::default().with_lambda(1.0)),
        &mut mmp::learn::Silent,
    )
    .unwrap()
    .model;
    let (count, m, seed) = (6, 4, 11);
    let pool = terrain.random_queries(count * m, seed);
    let doubt_of = |q: &mmp::nav::interactive::Query| {
        let plan = terrain.plan_model(&model, q.map, q.start, q.goal).unwrap();
        terrain.doubt(&model, q.map, &plan, 1.0).unwrap()
    };
    let chosen = doubtful_queries(&terrain, &model, count, m, seed, 1.0).unwrap();
    assert_eq!(chosen.len(), count);
    // each chosen query comes with the model's plan for it
    for (q, plan) in &chosen {
        assert_eq!(
            plan,
            &terrain.plan_model(&model, q.map, q.start, q.goal).unwrap()
        );
    }
    // the first half: the first random queries, as they come
    let queries: Vec<_> = chosen.iter().map(|(q, _)| *q).collect();
    assert_eq!(queries[..count / 2], pool[..count / 2]);
    // the other half: the most doubted of the rest, most doubtful first
    let doubts: Vec<f64> = queries[count / 2..].iter().map(doubt_of).collect();
    assert!(doubts.windows(2).all(|w| w[0] >= w[1]), "{doubts:?}");
    let least = doubts[doubts.len() - 1];
    let rest: Vec<f64> = pool[count / 2..].iter().map(doubt_of).collect();
    let mut sorted = rest.clone();
    sorted.sort_by(|a, b| b.total_cmp(a));
    assert_eq!(doubts, sorted[..count - count / 2]);
    // the doubted half is not what random order would give
    assert_ne!(queries[count / 2..], pool[count / 2..count]);
    assert!(rest.iter().filter(|&&d| d > least).count() < count - count / 2);
    // one candidate per query: the random queries as they come
    let plain = doubtful_queries(&terrain, &model, count, 1, seed, 1.0).unwrap();
    let first: Vec<_> = terrain.random_queries(count, seed);
    assert_eq!(plain.iter().map(|(q, _)| *q).collect::<Vec<_>>(), first);
}

#[test]
fn candidates_are_checked_before_the_work_starts() {
    let (ds, test) = nav(3);
    let run = |c: DaggerConfig| {
        dagger(&ds, Some(&test), &c, &mut |_| Control::Continue)
            .unwrap_err()
            .to_string()
    };
    let none = run(DaggerConfig {
        candidates: Some(0),
        ..Default::default()
    });
    assert!(none.contains("candidates") && none.contains('0'), "{none}");
    let original = run(DaggerConfig {
        candidates: Some(4),
        queries: DaggerQueries::Original,
        ..Default::default()
    });
    assert!(
        original.contains("candidates") && original.contains("fresh queries only"),
        "{original}"
    );
    // the run records how many candidates it planned per query
    let out = dagger(
        &ds,
        None,
        &DaggerConfig {
            rounds: 1,
            candidates: Some(3),
            ..Default::default()
        },
        &mut |_| Control::Continue,
    )
    .unwrap();
    assert_eq!(out.model.training.dagger.unwrap()["candidates"], 3);
}
