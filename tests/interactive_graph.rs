//! Interactive learning on road networks (`mmp::nav::interactive` on graph datasets): DAgger
//! labels are the expert's cheapest routes under the hidden true cost, the aggregate grows
//! and is deterministic, labels equal to the demonstrations leave the model unchanged;
//! coactive rounds' regrets are the true cost of the cheapest route under the previous
//! weights over the optimum; graphs without true costs and datasets of another kind are
//! refused by name.

mod common;

use mmp::data::GraphDataset;
use mmp::learn::Control;
use mmp::nav::interactive::{
    coactive_graph, dagger_graph, CoactiveConfig, DaggerConfig, DaggerQueries, GraphTerrain,
    Terrain,
};
use mmp::plan::{GraphPlanner, GraphSearch};
use mmp::roads::RoadSynth;
use mmp::train::{LearnerParams, TrainConfig};

fn roads(nodes: usize, routes: usize, seed: u64) -> (GraphDataset, GraphDataset) {
    RoadSynth {
        nodes,
        routes,
        test_routes: routes,
        seed,
    }
    .generate()
    .unwrap()
}

/// The cheapest route's true cost from `a` to `b` on graph `k`, by the planner directly.
fn optimum(ds: &GraphDataset, k: usize, a: usize, b: usize) -> f64 {
    let g = &ds.graphs[k];
    GraphPlanner::new(g.map.graph())
        .shortest_path(
            g.true_cost.as_ref().unwrap(),
            a,
            b,
            &mut GraphSearch::default(),
        )
        .unwrap()
        .cost
}

#[test]
fn dagger_on_graphs_labels_the_learners_routes_with_the_experts() {
    let (train_ds, test) = roads(900, 6, 4);
    let c = DaggerConfig {
        rounds: 2,
        every: 5,
        ..Default::default()
    };
    let run = || dagger_graph(&train_ds, Some(&test), &c, &mut |_| Control::Continue).unwrap();
    let (a, b) = (run(), run());
    assert_eq!(a.rounds, b.rounds);
    assert_eq!(a.model.theta(), b.model.theta());
    assert_eq!(a.model.kind, mmp::model::ModelKind::Graph);
    assert_eq!(a.rounds.len(), 3);
    assert_eq!(a.rounds[0].expert_paths, 6);
    assert!(a.rounds.windows(2).all(|w| w[1].aggregate > w[0].aggregate));
    assert!(a.rounds.iter().all(|r| r.held_out.unwrap() >= 1.0 - 1e-9));
    assert_eq!(a.rounds[0].held_out, a.rounds[0].batch_held_out);
    // the expert's labels are the cheapest routes under the true cost
    let terrain = GraphTerrain::new(&train_ds).unwrap();
    let mut ws = GraphSearch::default();
    for q in terrain.random_queries(5, 9) {
        assert_ne!(q.start, q.goal);
        let (route, cost) = terrain.expert(q.map, q.start, q.goal, &mut ws).unwrap();
        let places = terrain.places(q.map, &route);
        assert_eq!((places[0], *places.last().unwrap()), (q.start, q.goal));
        assert!((terrain.true_cost(q.map, &route) - cost).abs() <= 1e-12 * cost);
        assert!((cost - optimum(&train_ds, q.map, q.start, q.goal)).abs() <= 1e-12 * cost);
    }
}

#[test]
fn dagger_labels_equal_to_the_demonstrations_leave_the_route_model_unchanged() {
    // the demonstrations are the expert's routes, so asking from each start again adds
    // nothing and the model stays the first fit's
    let (train_ds, _) = roads(400, 5, 2);
    let c = DaggerConfig {
        rounds: 2,
        every: 100_000,
        queries: DaggerQueries::Original,
        baseline: false,
        train: TrainConfig::from(LearnerParams::default().with_lambda(0.05)),
        ..Default::default()
    };
    let out = dagger_graph(&train_ds, None, &c, &mut |_| Control::Continue).unwrap();
    let first = dagger_graph(&train_ds, None, &c, &mut |_| Control::Stop).unwrap();
    for r in &out.rounds {
        assert_eq!(r.aggregate, 5, "{r:?}");
    }
    assert_eq!(out.rounds.last().unwrap().expert_paths, 15);
    common::assert_same_weights(&first.model.theta(), &out.model.theta(), 1e-6);
}

#[test]
fn coactive_on_graphs_regret_is_the_previous_weights_route_over_the_optimum() {
    let (train_ds, test) = roads(900, 8, 6);
    let c = CoactiveConfig {
        rounds: 40,
        window: 6,
        averaged: false,
        ..Default::default()
    };
    let out = coactive_graph(&train_ds, Some(&test), &c, &mut |_| Control::Continue).unwrap();
    let again = coactive_graph(&train_ds, Some(&test), &c, &mut |_| Control::Continue).unwrap();
    assert_eq!(out.rounds, again.rounds);
    assert_eq!(out.model.kind, mmp::model::ModelKind::Graph);
    assert!(out.rounds.iter().any(|r| r.improved));
    // replay: each round's proposal is the cheapest route under the previous round's
    // weights; its regret is its true cost over the optimum, minus 1; an unimproved round
    // leaves θ as it was
    let terrain = GraphTerrain::new(&train_ds).unwrap();
    let queries = terrain.queries();
    let mut ws = GraphSearch::default();
    let mut theta = vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    mmp::learn::Bounds::positive_costs(7, 0.0, mmp::learn::POSITIVITY_EPSILON).project(&mut theta);
    let mut matched = 0;
    for r in &out.rounds {
        let explained = queries.iter().any(|q| {
            let route = terrain
                .plan_linear(&theta, q.map, q.start, q.goal, &mut ws)
                .unwrap();
            let regret =
                terrain.true_cost(q.map, &route) / optimum(&train_ds, q.map, q.start, q.goal) - 1.0;
            (regret.max(0.0) - r.regret).abs() <= 1e-12
        });
        matched += explained as usize;
        if !r.improved {
            assert_eq!(r.weights, theta, "round {}", r.round);
        }
        theta = r.weights.clone();
    }
    assert_eq!(matched, out.rounds.len());
    assert!(out.rounds.last().unwrap().held_out.unwrap() >= 1.0 - 1e-9);
    assert!(out.rounds.iter().all(|r| r.regret >= 0.0));
}

#[test]
fn graphs_without_true_costs_are_refused_by_name() {
    let (mut train_ds, _) = roads(100, 2, 1);
    train_ds.graphs[0].true_cost = None;
    let err = dagger_graph(&train_ds, None, &DaggerConfig::default(), &mut |_| {
        Control::Continue
    })
    .err()
    .unwrap()
    .to_string();
    assert!(err.starts_with("graphs[0]: no true_cost"), "{err}");
    let err = coactive_graph(&train_ds, None, &CoactiveConfig::default(), &mut |_| {
        Control::Continue
    })
    .err()
    .unwrap()
    .to_string();
    assert!(err.starts_with("graphs[0]: no true_cost"), "{err}");
}

#[test]
fn waypoint_routes_give_no_queries_and_say_so() {
    let (mut train_ds, _) = roads(100, 2, 3);
    let g = &mut train_ds.graphs[0];
    let graph = g.map.graph().clone();
    g.waypoints = g
        .routes
        .drain(..)
        .map(|r| vec![graph.edge(r[0]).0, graph.edge(r[r.len() - 1]).1])
        .collect();
    let err = dagger_graph(&train_ds, None, &DaggerConfig::default(), &mut |_| {
        Control::Continue
    })
    .err()
    .unwrap()
    .to_string();
    assert!(err.contains("no full routes to take queries from"), "{err}");
}
