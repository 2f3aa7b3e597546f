//! Route examples on graphs (`learn::GraphExample`, DESIGN §2b) through the learner seam: the
//! bundle method on the routes reaches the optimum of the exact QP on the same examples
//! written as tabular MDPs (to 1e-6); a route is checked edge by edge, errors named.

mod common;

use common::Rng;
use mmp::learn::{Bounds, GraphExample, GraphMap, Silent, POSITIVITY_EPSILON};
use mmp::plan::{Graph, GraphPlanner, GraphSearch};
use mmp::train::{BundleOptions, Examples, Fit, Problem, QpOptions};
use std::sync::Arc;

/// A small road-like network: a `k × k` street grid, two-way streets but a few one-way ones,
/// some parallel edges (a street and a faster road beside it); features per edge: length
/// and a "busy" indicator, both ≥ 0.
fn network(k: usize, rng: &mut Rng) -> GraphMap {
    let id = |r: usize, c: usize| r * k + c;
    let mut edges = Vec::new();
    let mut features = Vec::new();
    let mut add = |u: usize, v: usize, rng: &mut Rng| {
        edges.push((u, v));
        features.push(0.5 + rng.uniform());
        features.push(if rng.below(3) == 0 { 1.0 } else { 0.0 });
    };
    for r in 0..k {
        for c in 0..k {
            for (r2, c2) in [(r + 1, c), (r, c + 1)] {
                if r2 < k && c2 < k {
                    let (u, v) = (id(r, c), id(r2, c2));
                    add(u, v, rng);
                    if rng.below(5) != 0 {
                        add(v, u, rng); // two-way
                    }
                    if rng.below(6) == 0 {
                        add(u, v, rng); // a parallel road
                    }
                }
            }
        }
    }
    let graph = Graph::new(k * k, &edges).unwrap();
    GraphMap::new(graph, 2, features).unwrap()
}

/// Expert routes: the cheapest under a hidden cost 1 + 2·length + 3·busy, between random
/// nodes that are joined.
fn routes(map: &Arc<GraphMap>, n: usize, rng: &mut Rng) -> Vec<GraphExample> {
    let mut costs = Vec::new();
    map.edge_costs_into(&[1.0, 2.0, 3.0], &mut costs);
    let planner = GraphPlanner::new(map.graph());
    let mut ws = GraphSearch::default();
    let mut out = Vec::new();
    while out.len() < n {
        let (s, t) = (
            rng.below(map.graph().n_nodes()),
            rng.below(map.graph().n_nodes()),
        );
        if s == t {
            continue;
        }
        if let Ok(p) = planner.shortest_path(&costs, s, t, &mut ws) {
            out.push(GraphExample::new(map.clone(), p.edges, 1.0, 1.0).unwrap());
        }
    }
    out
}

#[test]
fn bundle_on_routes_reaches_the_exact_qp_optimum() {
    let mut rng = Rng(7);
    for trial in 0..4 {
        let map = Arc::new(network(4 + trial % 2, &mut rng));
        let examples = routes(&map, 5, &mut rng);
        let bounds = Bounds::positive_costs(3, 1.0, POSITIVITY_EPSILON);
        let lambda = Some(0.05);
        let bundle = BundleOptions {
            lambda,
            iterations: 5000,
            tolerance: 1e-10,
            ..Default::default()
        }
        .fit(
            Problem {
                examples: Examples::Planned(&examples),
                bounds: &bounds,
                horizon: None,
            },
            &mut Silent,
        )
        .unwrap();
        let tabular: Vec<_> = examples.iter().map(|e| e.to_tabular().unwrap()).collect();
        let qp = QpOptions {
            lambda,
            ..Default::default()
        }
        .fit(
            Problem {
                examples: Examples::Tabular(&tabular),
                bounds: &bounds,
                horizon: None,
            },
            &mut Silent,
        )
        .unwrap();
        let (b, q) = (bundle.report.objective, qp.report.objective);
        assert!(
            (b - q).abs() <= 1e-6 * q.abs().max(1.0),
            "trial {trial}: bundle {b} vs QP {q}"
        );
        let gap = bundle.report.certificate.unwrap().gap;
        assert!(gap <= 1e-6 * b.abs().max(1.0), "gap {gap}");
    }
}

#[test]
fn routes_are_checked_edge_by_edge() {
    let g = Graph::new(4, &[(0, 1), (1, 2), (2, 3), (3, 0), (1, 3)]).unwrap();
    let map = Arc::new(GraphMap::new(g, 1, vec![1.0; 5]).unwrap());
    let err = |route: Vec<usize>| {
        GraphExample::new(map.clone(), route, 1.0, 1.0)
            .unwrap_err()
            .to_string()
    };
    assert_eq!(err(vec![]), "route: a route needs at least one edge");
    assert_eq!(
        err(vec![0, 9]),
        "route[1]: edge 9 is out of range (the graph has 5 edges)"
    );
    assert_eq!(
        err(vec![0, 2]),
        "route[1]: edge 2 starts at node 2, the route is at node 1"
    );
    // 0 → 1 → 2 → 3 is a route to 3; 1 → 3 → 0 → 1 → 3 passes its goal 3 before it ends
    assert!(GraphExample::new(map.clone(), vec![0, 1, 2], 1.0, 1.0).is_ok());
    assert_eq!(
        err(vec![4, 3, 0, 4]),
        "route[0]: reaches the goal 3 before the route ends (the goal is absorbing)"
    );
    assert!(
        GraphMap::new(Graph::new(2, &[(0, 1)]).unwrap(), 2, vec![1.0, -1.0])
            .unwrap_err()
            .to_string()
            .starts_with("features[0][1]: -1")
    );
    assert!(GraphExample::new(map.clone(), vec![0], -1.0, 1.0)
        .unwrap_err()
        .to_string()
        .starts_with("loss_scale: -1"));
}

#[test]
fn loss_augmented_routes_on_a_large_network_are_the_cheapest_under_the_augmented_costs() {
    // 40 000 nodes: past the size at which a thread plans by A* with landmarks once it has
    // made 16 searches on one set of costs; every route, before and after, costs what
    // Dijkstra finds on the augmented costs written out edge by edge
    let (train, _) = mmp::roads::RoadSynth {
        nodes: 40_000,
        routes: 40,
        test_routes: 1,
        seed: 8,
    }
    .generate()
    .unwrap();
    let examples = train.examples(1.0).unwrap();
    let theta = [1.2, 0.5, 0.8, 0.0, 0.1, 0.3, 0.05];
    let map = examples[0].map();
    let planner = GraphPlanner::new(map.graph());
    let mut ws = GraphSearch::default();
    use mmp::learn::MarginExample;
    for (i, e) in examples.iter().enumerate() {
        let augmented: Vec<f64> = (0..map.graph().n_edges())
            .map(|k| map.edge_cost(&theta, k) - if e.is_on_route(k) { 0.0 } else { 1.0 })
            .collect();
        let want = planner
            .shortest_path(&augmented, e.start(), e.goal(), &mut ws)
            .unwrap();
        let got = e.plan_route(&theta, true).unwrap();
        let cost: f64 = got.iter().map(|&k| augmented[k]).sum();
        assert!(
            (cost - want.cost).abs() <= 1e-9 * want.cost,
            "route {i}: {cost} vs {}",
            want.cost
        );
        let plan = e.plan(&theta, true).unwrap();
        assert!((plan.loss - e.route_loss(&got)).abs() < 1e-12);
    }
    mmp::learn::release_route_caches();
}
