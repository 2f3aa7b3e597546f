//! MaxEnt on graphs (the PROCAB model): the soft plan equals brute-force enumeration of every
//! route (parallel edges, cycles, an unreachable node), the checkpointed forward pass equals
//! the stored one, the gradient matches finite differences, and `train` with `maxent` on a
//! road network learns costs whose routes beat shortest-distance routing on held-out trips.

mod common;

use common::Rng;
use mmp::eval::{evaluate_routes, summarise_routes};
use mmp::learn::maxent_graph::{objective_at, soft_plan};
use mmp::learn::maxent_grid::GridHorizon;
use mmp::learn::{GraphExample, GraphMap, LearnError, Silent};
use mmp::plan::Graph;
use mmp::roads::RoadSynth;
use mmp::train::{train, Dataset, FlatOptions, TrainConfig};
use std::sync::Arc;

/// Six nodes with parallel edges, a two-cycle, a self-loop, an edge out of the goal and a
/// node (5) that cannot reach the goal; two features per edge.
fn small_map(seed: u64) -> Arc<GraphMap> {
    let edges = [
        (0, 1),
        (0, 1), // parallel
        (1, 0), // two-cycle
        (0, 2),
        (1, 3),
        (2, 3),
        (2, 2), // self-loop
        (3, 4),
        (1, 4),
        (4, 2), // out of the goal: never taken
        (2, 5),
        (5, 5),
    ];
    let mut rng = Rng(seed);
    let features: Vec<f64> = (0..edges.len() * 2).map(|_| rng.uniform()).collect();
    Arc::new(GraphMap::new(Graph::new(6, &edges).unwrap(), 2, features).unwrap())
}

/// Every route from `start` that first reaches `goal` within `h` edges, as edge lists.
fn enumerate(map: &GraphMap, start: usize, goal: usize, h: usize) -> Vec<Vec<usize>> {
    let g = map.graph();
    let mut out = Vec::new();
    let mut stack = vec![(start, Vec::new())];
    while let Some((u, route)) = stack.pop() {
        if u == goal && !route.is_empty() {
            out.push(route);
            continue;
        }
        if route.len() == h {
            continue;
        }
        for &e in g.out_edges(u) {
            let mut r = route.clone();
            r.push(e as usize);
            stack.push((g.edge(e as usize).1, r));
        }
    }
    out
}

fn cost(map: &GraphMap, theta: &[f64], route: &[usize]) -> f64 {
    route.iter().map(|&e| map.edge_cost(theta, e)).sum()
}

#[test]
fn soft_plan_equals_brute_force_enumeration_of_routes() {
    for seed in 1..6 {
        let map = small_map(seed);
        let example = GraphExample::new(map.clone(), vec![0, 4, 7], 1.0, 1.0).unwrap();
        let theta = [0.3, 0.7, 0.2 * seed as f64];
        for h in [3, 4, 7] {
            let routes = enumerate(&map, 0, 4, h);
            let z: Vec<f64> = routes
                .iter()
                .map(|r| (-cost(&map, &theta, r)).exp())
                .collect();
            let total: f64 = z.iter().sum();
            let mut flows = vec![0.0; map.graph().n_edges()];
            for (r, w) in routes.iter().zip(&z) {
                for &e in r {
                    flows[e] += w / total;
                }
            }
            let plan = soft_plan(&example, &theta, h, usize::MAX).unwrap();
            assert!(
                (plan.log_partition - total.ln()).abs() < 1e-12,
                "seed {seed}, h {h}: log Z {} vs {}",
                plan.log_partition,
                total.ln()
            );
            for (e, (a, b)) in plan.edge_flows.iter().zip(&flows).enumerate() {
                assert!(
                    (a - b).abs() < 1e-12,
                    "seed {seed}, h {h}, edge {e}: {a} vs {b}"
                );
            }
            // edges out of the goal or into the dead end carry no flow
            assert_eq!(plan.edge_flows[9], 0.0);
            assert_eq!(plan.edge_flows[10], 0.0);
            // flow conservation: one unit leaves the start net and arrives at the goal
            let g = map.graph();
            let into_goal: f64 = (0..g.n_edges())
                .filter(|&e| g.edge(e).1 == 4)
                .map(|e| plan.edge_flows[e])
                .sum();
            assert!((into_goal - 1.0).abs() < 1e-12, "{into_goal}");
            // checkpointed layers (a budget of a few layers) give the same plan
            let small = soft_plan(&example, &theta, h, 3 * 6 * 8).unwrap();
            assert!((small.log_partition - plan.log_partition).abs() < 1e-14);
            for (a, b) in small.edge_flows.iter().zip(&plan.edge_flows) {
                assert!((a - b).abs() < 1e-14);
            }
        }
    }
}

#[test]
fn the_gradient_matches_finite_differences() {
    let map = small_map(9);
    let examples = vec![
        GraphExample::new(map.clone(), vec![0, 4, 7], 1.0, 1.0).unwrap(),
        GraphExample::new(map.clone(), vec![3, 5], 1.0, 2.0).unwrap(),
        GraphExample::new(map, vec![1, 2, 3, 5, 7], 1.0, 0.5).unwrap(),
    ];
    let theta = [0.4, 0.3, 0.9];
    let horizon = GridHorizon::Factor(2.0);
    let (j, g) = objective_at(&examples, &theta, 0.1, horizon).unwrap();
    for k in 0..3 {
        let h = 1e-6;
        let mut up = theta;
        up[k] += h;
        let mut down = theta;
        down[k] -= h;
        let numeric = (objective_at(&examples, &up, 0.1, horizon).unwrap().0
            - objective_at(&examples, &down, 0.1, horizon).unwrap().0)
            / (2.0 * h);
        assert!(
            (numeric - g[k]).abs() < 1e-6 * (1.0 + g[k].abs()),
            "coordinate {k}: {numeric} vs {}",
            g[k]
        );
    }
    assert!(j.is_finite() && j > 0.0);
}

#[test]
fn a_horizon_shorter_than_the_route_is_refused_with_the_example() {
    let map = small_map(2);
    let examples = vec![
        GraphExample::new(map.clone(), vec![0, 4, 7], 1.0, 1.0).unwrap(),
        GraphExample::new(map, vec![1, 2, 3, 5, 7], 1.0, 1.0).unwrap(),
    ];
    let err = objective_at(&examples, &[1.0, 0.0, 0.0], 0.0, GridHorizon::Steps(4)).unwrap_err();
    match err {
        LearnError::Example { example, message } => {
            assert_eq!(example, 1);
            assert!(
                message.contains("5 edges, more than the horizon of 4"),
                "{message}"
            );
        }
        other => panic!("{other:?}"),
    }
}

fn config(algo: &str, horizon: Option<usize>) -> TrainConfig {
    TrainConfig {
        learner: FlatOptions {
            algorithm: Some(algo.parse().unwrap()),
            ..Default::default()
        }
        .learner()
        .unwrap(),
        horizon,
        ..Default::default()
    }
}

#[test]
fn maxent_trains_on_road_networks_and_beats_shortest_distance() {
    let (data, test) = RoadSynth {
        nodes: 400,
        routes: 20,
        test_routes: 20,
        seed: 17,
    }
    .generate()
    .unwrap();
    let data = Dataset::Graph(data);
    let t = train(&data, &config("maxent", None), &mut Silent).unwrap();
    let report = serde_json::to_value(&t.model.training).unwrap();
    assert!(
        report["objective_is"]
            .as_str()
            .unwrap()
            .contains("negative log-likelihood"),
        "{report}"
    );
    assert_eq!(report["horizon"], "2 × expert edges", "{report}");
    let theta = t.model.theta();
    assert!(
        theta[0] > 0.0 && theta[1..].iter().all(|w| *w >= 0.0),
        "{theta:?}"
    );
    let learned =
        summarise_routes(&evaluate_routes(&test, &|m| t.model.graph_edge_costs(m)).unwrap());
    // shortest distance: the length feature alone
    let length = test.length_feature().unwrap();
    let shortest = summarise_routes(
        &evaluate_routes(&test, &|m| {
            (0..m.graph().n_edges())
                .map(|e| m.edge_features(e)[length])
                .collect()
        })
        .unwrap(),
    );
    let (l, s) = (
        learned.mean_cost_ratio.unwrap(),
        shortest.mean_cost_ratio.unwrap(),
    );
    assert!(l < s && l < 1.05, "MaxEnt {l} vs shortest distance {s}");
    assert!(
        learned.mean_overlap > shortest.mean_overlap,
        "{learned:?} vs {shortest:?}"
    );
    // a horizon given: refused when shorter than a route, named by its route
    let err = train(&data, &config("maxent", Some(2)), &mut Silent)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("graphs[0].routes[") && err.contains("horizon of 2"),
        "{err}"
    );
    // the horizon applies to maxent only
    let err = train(&data, &config("bundle", Some(50)), &mut Silent)
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("horizon: applies to graph datasets with algorithm maxent"),
        "{err}"
    );
}
