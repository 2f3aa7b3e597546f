//! Graph datasets through the whole pipeline (DESIGN §2b): `train` on `Dataset::Graph` with
//! every learner that takes graphs, bundle = QP through the pipeline, λ chosen by
//! cross-validation on held-out routes, LEARCH's trees on edge features (its edge costs
//! equal an independent walk of its trees), route evaluation against hand-computed
//! overlaps, the model's A* route equal to Dijkstra's, and the refusals (learners and
//! options that do not take graphs, errors located as `graphs[k].routes[p]`).

mod common;

use common::Rng;
use mmp::data::{GraphDataset, GraphRecord};
use mmp::eval::{evaluate_routes, summarise_routes};
use mmp::learn::{GraphMap, Silent};
use mmp::model::{CostModel, ModelKind};
use mmp::plan::{Graph, GraphPlanner, GraphSearch};
use mmp::roads::{RoadSynth, ROAD_FEATURES};
use mmp::train::{
    train, Dataset, FlatOptions, LambdaChoice, LearnerParams, TrainConfig, TrainError,
};
use std::sync::Arc;

fn config(algo: &str, lambda: Option<f64>) -> TrainConfig {
    TrainConfig {
        learner: FlatOptions {
            algorithm: Some(algo.parse().unwrap()),
            lambda,
            ..Default::default()
        }
        .learner()
        .unwrap(),
        ..Default::default()
    }
}

fn roads(nodes: usize, routes: usize, seed: u64) -> (Dataset, Dataset) {
    let (a, b) = RoadSynth {
        nodes,
        routes,
        test_routes: routes,
        seed,
    }
    .generate()
    .unwrap();
    (Dataset::Graph(a), Dataset::Graph(b))
}

#[test]
fn bundle_equals_the_qp_through_the_pipeline_and_plans_the_drivers_routes() {
    let (data, test) = roads(64, 6, 3);
    let bundle = train(&data, &config("bundle", Some(0.05)), &mut Silent).unwrap();
    let qp = train(&data, &config("qp", Some(0.05)), &mut Silent).unwrap();
    let (b, q) = (bundle.model.objective, qp.model.objective);
    assert!(
        (b - q).abs() <= 1e-6 * q.abs().max(1.0),
        "bundle {b} vs QP {q}"
    );
    assert_eq!(bundle.model.kind, ModelKind::Graph);
    assert_eq!(bundle.model.feature_names, ROAD_FEATURES.to_vec());
    assert_eq!(bundle.model.training.graphs, Some(1));
    assert_eq!(bundle.model.training.examples, Some(6));
    // the bias counts edges, the box keeps every cost ≥ ε: costs positive on the network
    let Dataset::Graph(g) = &test else {
        unreachable!()
    };
    let costs = bundle.model.graph_edge_costs(&g.graphs[0].map);
    assert!(costs.iter().all(|&c| c > 0.0));
    let evals = evaluate_routes(g, &|m| bundle.model.graph_edge_costs(m)).unwrap();
    let s = summarise_routes(&evals);
    assert_eq!(s.routes, 6);
    let ratio = s.mean_cost_ratio.unwrap();
    assert!((1.0..1.2).contains(&ratio), "held-out cost ratio {ratio}");
}

#[test]
fn lambda_is_chosen_on_held_out_routes_when_none_is_given() {
    let (data, _) = roads(100, 10, 5);
    let t = train(&data, &config("bundle", None), &mut Silent).unwrap();
    assert_eq!(t.lambda_choice, LambdaChoice::Selected { automatic: true });
    let sel = t.selection.as_ref().unwrap();
    assert!(sel.metric.contains("edge overlap"), "{}", sel.metric);
    assert_eq!(sel.folds, 5);
    assert_eq!(t.model.lambda, sel.chosen().lambda);
    // every score is a mean of 1 − overlap: in [0, 1]
    for trial in &sel.trials {
        assert!((0.0..=1.0).contains(&trial.score), "{trial:?}");
    }
    // with four routes there is not enough to hold out: the default, said why
    let (few, _) = roads(64, 4, 5);
    let t = train(&few, &config("bundle", None), &mut Silent).unwrap();
    assert!(
        matches!(t.lambda_choice, LambdaChoice::Default(_)),
        "{:?}",
        t.lambda_choice
    );
}

/// s(φ) = θ·(1, φ) + Σ_k η_k tree_k(φ), walking each tree by hand from its JSON (φ read as
/// f32, as DESIGN §3 says).
fn walk(model: &serde_json::Value, phi: &[f64]) -> f64 {
    let theta: Vec<f64> = serde_json::from_value(model["theta"].clone()).unwrap();
    let mut s = theta[0]
        + theta[1..]
            .iter()
            .zip(phi)
            .map(|(w, f)| w * (*f as f32) as f64)
            .sum::<f64>();
    let steps: Vec<f64> = serde_json::from_value(model["steps"].clone()).unwrap();
    for (tree, eta) in model["trees"].as_array().unwrap().iter().zip(steps) {
        let nodes = tree["nodes"].as_array().unwrap();
        let mut k = 0;
        loop {
            let n = &nodes[k];
            if let Some(v) = n
                .as_f64()
                .or_else(|| n.get("value").and_then(|v| v.as_f64()))
            {
                s += eta * v;
                break;
            }
            let (f, t) = (
                n["feature"].as_u64().unwrap() as usize,
                n["threshold"].as_f64().unwrap(),
            );
            k = if ((phi[f] as f32) as f64) < t {
                n["left"].as_u64().unwrap() as usize
            } else {
                n["right"].as_u64().unwrap() as usize
            };
        }
    }
    s
}

#[test]
fn learch_fits_trees_on_edge_features() {
    let (data, _) = roads(100, 8, 7);
    let mut c = config("learch", None);
    if let LearnerParams::Learch(o) = &mut c.learner {
        o.iterations = Some(30);
    }
    let t = train(&data, &c, &mut Silent).unwrap();
    let CostModel::Learch(l) = &t.model.cost else {
        panic!("not a LEARCH model")
    };
    assert!(!l.trees.is_empty());
    // on graphs the trees multiply the default linear model's cost
    let linear = train(&data, &config("bundle", None), &mut Silent).unwrap();
    assert_eq!(l.base.as_deref(), Some(linear.model.theta().as_slice()));
    // the edge costs are exp of an independent walk of the file's trees
    let file = serde_json::to_value(&t.model).unwrap();
    let Dataset::Graph(g) = &data else {
        unreachable!()
    };
    let map = &g.graphs[0].map;
    let costs = t.model.graph_edge_costs(map);
    for e in (0..map.graph().n_edges()).step_by(7) {
        // c = (θ_b·(1, φ))·exp(s(φ)): the base is the linear model the trees boost on
        let phi = map.edge_features(e);
        let b: Vec<f64> = serde_json::from_value(file["learch"]["base"].clone()).unwrap();
        let lin = b[0]
            + b[1..]
                .iter()
                .zip(phi)
                .map(|(w, f)| w * (*f as f32) as f64)
                .sum::<f64>();
        let expect = lin * walk(&file["learch"], phi).exp();
        assert!(
            (costs[e] - expect).abs() <= 1e-9 * expect,
            "edge {e}: {} vs {expect}",
            costs[e]
        );
    }
    // the rounds lower the objective Σ [cost(expert) − cost_aug(plan)] / n
    let h = &t.history;
    assert!(h.len() >= 2);
    assert!(
        h.last().unwrap().objective < h[0].objective,
        "{} → {}",
        h[0].objective,
        h.last().unwrap().objective
    );
}

/// A 2 × 3 street grid, both directions, features (length, busy).
fn ladder() -> Arc<GraphMap> {
    let pairs = [(0, 1), (1, 2), (3, 4), (4, 5), (0, 3), (1, 4), (2, 5)];
    let mut edges = Vec::new();
    for &(u, v) in &pairs {
        edges.push((u, v));
        edges.push((v, u));
    }
    let mut features = Vec::new();
    for (k, _) in edges.iter().enumerate() {
        let length = 1.0 + (k / 2) as f64; // edges of pair p have length p + 1
        features.extend([length, if k / 2 == 1 { 1.0 } else { 0.0 }]);
    }
    let graph = Graph::new(6, &edges).unwrap();
    Arc::new(GraphMap::new(graph, 2, features).unwrap())
}

#[test]
fn route_overlap_is_length_weighted_and_matches_at_ninety_percent() {
    let map = ladder();
    // expert 0 → 1 → 2 (edges 0, 2: lengths 1, 2); a model that prices "busy" (edge pair
    // 1 → 2) high goes 0 → 1 → 4 → 5 → 2 instead
    let rec = GraphRecord {
        map: map.clone(),
        routes: vec![vec![0, 2]],
        waypoints: vec![],
        weight: 1.0,
        true_cost: Some((0..14).map(|e| 1.0 + (e / 2) as f64).collect()),
    };
    let names = vec!["length_km".to_string(), "busy".to_string()];
    let ds = GraphDataset::new(names, vec![rec]).unwrap();
    let evals = evaluate_routes(&ds, &|m: &GraphMap| {
        (0..m.graph().n_edges())
            .map(|e| 0.1 + m.edge_features(e)[0] + 100.0 * m.edge_features(e)[1])
            .collect()
    })
    .unwrap();
    let e = &evals[0];
    // planned: 0→1 (edge 0, length 1), 1→4 (edge 10, length 6), 4→5 (edge 6, length 4),
    // 5→2 (edge 13, length 7); shared: edge 0 (length 1) of the expert's 1 + 2
    assert_eq!(e.planned_edges, 4);
    let union = 1.0 + 2.0 + 6.0 + 4.0 + 7.0;
    assert!((e.overlap - 1.0 / union).abs() < 1e-12, "{}", e.overlap);
    assert!((e.loss - 2.0 / 3.0).abs() < 1e-12, "{}", e.loss);
    assert!(!e.matched);
    assert!((e.cost_ratio.unwrap() - 18.0 / 3.0).abs() < 1e-12);
    // the true cost plans the expert's route: overlap 1, a match
    let truth = evaluate_routes(&ds, &|m: &GraphMap| {
        (0..m.graph().n_edges())
            .map(|e| m.edge_features(e)[0])
            .collect()
    })
    .unwrap();
    assert_eq!((truth[0].overlap, truth[0].matched), (1.0, true));
    assert_eq!(summarise_routes(&truth).match_rate, 1.0);
}

#[test]
fn the_models_a_star_route_costs_what_dijkstra_finds() {
    let mut rng = Rng(11);
    for trial in 0..20 {
        let n = 30 + rng.below(40);
        let coords: Vec<[f64; 2]> = (0..n)
            .map(|_| [10.0 * rng.uniform(), 10.0 * rng.uniform()])
            .collect();
        let mut edges = Vec::new();
        for _ in 0..4 * n {
            let (u, v) = (rng.below(n), rng.below(n));
            if u != v {
                edges.push((u, v));
            }
        }
        let graph = Graph::new(n, &edges)
            .unwrap()
            .with_coordinates(coords.clone())
            .unwrap();
        // costs unrelated to the coordinates (any positive cost; the heuristic adapts)
        let costs: Vec<f64> = (0..edges.len()).map(|_| 0.01 + rng.uniform()).collect();
        let p = GraphPlanner::new(&graph);
        let mut ws = GraphSearch::default();
        for _ in 0..10 {
            let (s, t) = (rng.below(n), rng.below(n));
            match (
                p.shortest_path(&costs, s, t, &mut ws),
                p.shortest_path_guided(&costs, s, t, &mut ws),
            ) {
                (Ok(a), Ok(b)) => assert!(
                    (a.cost - b.cost).abs() <= 1e-12 * a.cost.max(1.0),
                    "trial {trial} {s}→{t}: Dijkstra {} vs A* {}",
                    a.cost,
                    b.cost
                ),
                (Err(_), Err(_)) => {}
                (a, b) => panic!("trial {trial}: {a:?} vs {b:?}"),
            }
        }
    }
}

#[test]
fn learners_and_options_that_do_not_take_graphs_are_refused_by_name() {
    let (data, _) = roads(64, 3, 1);
    let err = |c: TrainConfig| train(&data, &c, &mut Silent).unwrap_err().to_string();
    assert!(err(config("projection", None)).starts_with("algorithm: projection"));
    let mut c = config("bundle", Some(0.1));
    c.horizon = Some(5);
    assert!(err(c).starts_with("horizon:"));
    let mut c = config("bundle", Some(0.1));
    c.loss = Some(mmp::learn::Loss::Action);
    assert!(err(c).starts_with("loss:"));
}

#[test]
fn route_errors_name_the_graph_route_and_step() {
    let map = ladder();
    let rec = |routes| GraphRecord {
        map: map.clone(),
        routes,
        waypoints: vec![],
        weight: 1.0,
        true_cost: None,
    };
    let names = vec!["length".to_string(), "busy".to_string()];
    let err = GraphDataset::new(
        names,
        vec![rec(vec![vec![0]]), rec(vec![vec![0], vec![0, 4]])],
    )
    .unwrap_err();
    assert_eq!(err.field, "graphs[1].routes[1][1]");
    assert!(err.message.contains("starts at node"), "{}", err.message);
    let e = TrainError::Route {
        graph: 1,
        route: 2,
        message: "planning failed".into(),
    };
    assert_eq!(e.to_string(), "graphs[1].routes[2]: planning failed");
}

#[test]
fn waypoint_routes_are_completed_by_cccp() {
    let (data, test) = roads(400, 8, 9);
    let Dataset::Graph(g) = &data else {
        unreachable!()
    };
    let c = config("bundle", Some(0.001));
    let full = train(&data, &c, &mut Silent).unwrap();
    // waypoints on every node complete to the routes themselves: ordinary training
    let every = Dataset::Graph(g.sparsified(1));
    let t = train(&every, &c, &mut Silent).unwrap();
    assert_eq!(t.model.theta(), full.model.theta());
    assert!(t.model.training.latent.is_some());
    // sparse waypoints: CCCP completes them; every completion is a valid route through
    // its waypoints that does not pass its goal before the end
    let sparse = g.sparsified(5);
    let t = train(&Dataset::Graph(sparse.clone()), &c, &mut Silent).unwrap();
    let latent = t.model.training.latent.as_ref().unwrap();
    assert_eq!(latent.waypoint_demos, 8);
    assert!(!latent.rounds.is_empty());
    let done = sparse
        .complete_waypoints(|k| t.model.graph_edge_costs(&sparse.graphs[k].map))
        .unwrap();
    let gr = done.graphs[0].map.graph();
    for (route, w) in done.graphs[0]
        .routes
        .iter()
        .zip(&sparse.graphs[0].waypoints)
    {
        let nodes: Vec<usize> = std::iter::once(gr.edge(route[0]).0)
            .chain(route.iter().map(|&e| gr.edge(e).1))
            .collect();
        let mut at = 0;
        for v in w {
            at += nodes[at..]
                .iter()
                .position(|x| x == v)
                .expect("waypoint on the route");
        }
        assert_eq!(
            nodes.iter().filter(|&&v| v == *w.last().unwrap()).count(),
            1
        );
    }
    let Dataset::Graph(held) = &test else {
        unreachable!()
    };
    let s = summarise_routes(&evaluate_routes(held, &|m| t.model.graph_edge_costs(m)).unwrap());
    assert!(s.mean_cost_ratio.unwrap() < 1.1, "{s:?}");
    // the goal among the earlier waypoints is refused, by graph and demonstration
    let mut bad = sparse.clone();
    let w = &mut bad.graphs[0].waypoints[2];
    let goal = *w.last().unwrap();
    w.insert(1, goal);
    let e = train(&Dataset::Graph(bad), &c, &mut Silent).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("graphs[0].waypoints[2]: waypoint 1 is the goal"),
        "{e}"
    );
}

#[test]
fn learchs_choice_on_graphs_includes_the_linear_model_alone() {
    let (data, _) = roads(100, 10, 13);
    let t = train(&data, &config("learch", None), &mut Silent).unwrap();
    let Some(mmp::train::TreesChoice::Selected(s)) = &t.trees_choice else {
        panic!("the trees were not chosen: {:?}", t.trees_choice)
    };
    assert_eq!(s.candidates()[0], 0);
    // the chosen setting scores no worse than no trees at all (the base alone)
    let base = s.trials.iter().find(|x| x.trees == 0).unwrap().score;
    assert!(s.trials[s.best].score <= base);
    let CostModel::Learch(l) = &t.model.cost else {
        panic!("not a LEARCH model")
    };
    assert_eq!(l.trees.len(), s.chosen());
}

#[test]
fn learch_on_graphs_plans_under_its_base_cost_from_the_first_round() {
    // routes optimal under a linear cost: LEARCH boosting on that cost, without a margin,
    // starts at a zero objective (its first plans cost what the routes cost). Boosting from
    // c = exp(s) alone instead of base·exp(s) (a defect until 22 December 2026) plans the
    // first round on uniform costs, whose fewest-edge routes differ.
    let (data, _) = roads(400, 12, 5);
    let Dataset::Graph(g) = &data else {
        unreachable!()
    };
    let linear = train(&data, &config("bundle", None), &mut Silent).unwrap();
    let base = linear.model.theta();
    let map = g.graphs[0].map.clone();
    // the base cost as LEARCH evaluates it (features as f32)
    let costs: Vec<f64> = (0..map.graph().n_edges())
        .map(|e| {
            base[0]
                + base[1..]
                    .iter()
                    .zip(map.edge_features(e))
                    .map(|(w, f)| w * (*f as f32) as f64)
                    .sum::<f64>()
        })
        .collect();
    let planner = GraphPlanner::new(map.graph());
    let mut ws = GraphSearch::default();
    let routes: Vec<Vec<usize>> = g.graphs[0]
        .routes
        .iter()
        .map(|r| {
            let (s, t) = (
                map.graph().edge(r[0]).0,
                map.graph().edge(*r.last().unwrap()).1,
            );
            planner.shortest_path(&costs, s, t, &mut ws).unwrap().edges
        })
        .collect();
    let total: f64 = routes.iter().flatten().map(|&e| costs[e]).sum();
    let optimal = GraphDataset::new(
        g.feature_names.clone(),
        vec![GraphRecord {
            map,
            routes,
            waypoints: Vec::new(),
            weight: 1.0,
            true_cost: None,
        }],
    )
    .unwrap();
    let examples = optimal.examples(1.0).unwrap();
    let fit = mmp::learn::learch::LearchParams {
        iterations: 3,
        step: 0.02,
        margin: 0.0,
        ..Default::default()
    }
    .fit_graph_observed(&examples, Some(&base), &mut Silent)
    .unwrap();
    assert!(
        fit.history[0].abs() <= 1e-9 * total,
        "first round's objective {} (routes cost {total})",
        fit.history[0]
    );
}
