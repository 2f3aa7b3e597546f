//! Latent MaxEnt for waypoint demonstrations: the likelihood equals the exact probability
//! that a MaxEnt path visits the waypoints in order (computed here by a fixed point over the
//! cells, independently of the soft-value recursion), waypoints on every cell give grid
//! MaxEnt's objective and model, the gradient matches finite differences, and bad
//! demonstrations are errors naming what is wrong.

mod common;

use common::{assert_gradient, fixed_point};
use mmp::data::{Dataset, GridDataset};
use mmp::learn::maxent_grid::{objective_at, GridHorizon};
use mmp::learn::maxent_waypoints::{latent_objective, WaypointExample};
use mmp::learn::{GridExample, GridLoss, GridMap, Silent};
use mmp::nav::{generate_dataset, Behaviour, NavSynth};
use mmp::plan::grid::Connectivity;
use mmp::plan::GridPlanner;
use mmp::train::{train, LearnerParams, MaxEntOptions, TrainConfig, TrainError};
use std::sync::Arc;

const ROWS: usize = 3;
const COLS: usize = 4;

fn small_map(seed: u64) -> (Arc<GridMap>, GridPlanner) {
    let dim = 2;
    let mut rng = common::Rng(seed);
    let features: Vec<f32> = (0..ROWS * COLS * dim)
        .map(|_| rng.uniform() as f32)
        .collect();
    let mut blocked = vec![false; ROWS * COLS];
    blocked[5] = true; // (1, 1)
    let map = GridMap::new(ROWS, COLS, dim, features, Some(blocked)).unwrap();
    let planner = GridPlanner {
        connectivity: Connectivity::Eight,
        ..GridPlanner::new(ROWS, COLS)
    };
    (Arc::new(map), planner)
}

/// exp(−cost) of every legal move x → y (0 where there is none).
fn move_weights(map: &GridMap, planner: &GridPlanner, theta: &[f64]) -> Vec<Vec<f64>> {
    let cost = map.cost_map(theta);
    let n = ROWS * COLS;
    let cell = |x: usize| (x / COLS, x % COLS);
    (0..n)
        .map(|x| {
            (0..n)
                .map(|y| {
                    let c = planner.move_cost(&cost, cell(x), cell(y));
                    if x != y && c.is_finite() {
                        (-c).exp()
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect()
}

/// Z(x → t) for every x: the sum of exp(−cost) over the unbounded paths from x to their first
/// arrival at `t` that never enter `avoid`, by the fixed point z = A z + 1[x = t] (a
/// contraction: every row of A sums to < 1 at these costs).
fn first_arrival(a: &[Vec<f64>], t: usize, avoid: Option<usize>) -> Vec<f64> {
    let n = a.len();
    fixed_point(n, 1e-15, |z| {
        (0..n)
            .map(|x| match x {
                _ if Some(x) == avoid => 0.0,
                _ if x == t => 1.0,
                _ => (0..n).map(|y| a[x][y] * z[y]).sum(),
            })
            .collect()
    })
}

#[test]
fn likelihood_is_the_exact_probability_of_visiting_the_waypoints() {
    let (map, planner) = small_map(3);
    // costs of at least 3 per move: 8·e^-3 < 1, so the unbounded path sums converge and a
    // long horizon reaches them
    let theta = [3.0, 0.7, 0.4];
    let a = move_weights(&map, &planner, &theta);
    let idx = |c: (usize, usize)| c.0 * COLS + c.1;
    let (s, w, g) = ((0, 0), (2, 1), (0, 3));
    let demo = WaypointExample::new(
        map.clone(),
        &[s, w, g],
        planner,
        1.0,
        GridHorizon::Steps(300),
    )
    .unwrap()
    .expect("an interior waypoint");
    let (j, _) = latent_objective(std::slice::from_ref(&demo), &theta, 0.0, usize::MAX).unwrap();
    // P = Z(s → w, avoiding g) · Z(w → g) / Z(s → g)
    let exact = first_arrival(&a, idx(w), Some(idx(g)))[idx(s)]
        * first_arrival(&a, idx(g), None)[idx(w)]
        / first_arrival(&a, idx(g), None)[idx(s)];
    assert!(exact > 0.0 && exact < 1.0, "{exact}");
    assert!(
        ((-j).exp() - exact).abs() < 1e-9 * exact,
        "likelihood {} against the exact {exact}",
        (-j).exp()
    );
    // two interior waypoints, one of them adjacent to the goal (a demonstrated move)
    let demo = WaypointExample::new(
        map.clone(),
        &[s, (2, 0), (1, 3), g],
        planner,
        1.0,
        GridHorizon::Steps(300),
    )
    .unwrap()
    .unwrap();
    let (j, _) = latent_objective(std::slice::from_ref(&demo), &theta, 0.0, usize::MAX).unwrap();
    let z_g = first_arrival(&a, idx(g), None);
    let exact = first_arrival(&a, idx((2, 0)), Some(idx(g)))[idx(s)]
        * first_arrival(&a, idx((1, 3)), Some(idx(g)))[idx((2, 0))]
        * a[idx((1, 3))][idx(g)]
        / z_g[idx(s)];
    assert!(
        ((-j).exp() - exact).abs() < 1e-9 * exact,
        "likelihood {} against the exact {exact}",
        (-j).exp()
    );
}

#[test]
fn waypoints_on_every_cell_give_grid_maxent() {
    let (map, planner) = small_map(5);
    let path = vec![(0, 0), (0, 1), (0, 2), (1, 2), (2, 3)];
    let e = GridExample::new(
        map.clone(),
        path.clone(),
        planner,
        GridLoss::State,
        1.0,
        1.0,
    )
    .unwrap();
    let demo = WaypointExample::new(map, &path, planner, 1.0, GridHorizon::Factor(2.0))
        .unwrap()
        .unwrap();
    assert_eq!(demo.horizon(), 8); // ⌈2 · 4 moves⌉, as grid MaxEnt's
    for theta in [[0.5, 0.3, 0.8], [1.5, 0.0, 2.0]] {
        let (j1, g1) =
            latent_objective(std::slice::from_ref(&demo), &theta, 0.1, usize::MAX).unwrap();
        let (j2, g2) = objective_at(
            std::slice::from_ref(&e),
            &theta,
            0.1,
            GridHorizon::Factor(2.0),
        )
        .unwrap();
        assert!((j1 - j2).abs() < 1e-12 * (1.0 + j2.abs()), "{j1} vs {j2}");
        for (a, b) in g1.iter().zip(&g2) {
            assert!((a - b).abs() < 1e-12 * (1.0 + b.abs()), "{g1:?} vs {g2:?}");
        }
    }
}

#[test]
fn gradient_matches_finite_differences() {
    let (map, planner) = small_map(9);
    let demos: Vec<WaypointExample> = [
        vec![(0, 0), (2, 1), (0, 3)],
        vec![(2, 0), (0, 2), (2, 3)],
        vec![(0, 0), (1, 0), (2, 2), (0, 3)],
    ]
    .iter()
    .map(|w| {
        WaypointExample::new(map.clone(), w, planner, 1.0, GridHorizon::Factor(2.0))
            .unwrap()
            .unwrap()
    })
    .collect();
    for theta in [[0.5, 0.3, 0.8], [1.5, 0.0, 2.0]] {
        let (_, g) = latent_objective(&demos, &theta, 0.1, usize::MAX).unwrap();
        let j = |t: &[f64]| latent_objective(&demos, t, 0.1, usize::MAX).unwrap().0;
        assert_gradient(j, &theta, &g);
    }
}

#[test]
fn demonstrations_without_information_are_left_out_and_bad_ones_are_errors() {
    let (map, planner) = small_map(2);
    let make = |w: &[(usize, usize)]| {
        WaypointExample::new(map.clone(), w, planner, 1.0, GridHorizon::Factor(2.0))
    };
    // a start and a goal apart: likelihood 1 under every cost
    assert!(make(&[(0, 0), (2, 3)]).unwrap().is_none());
    // a start next to its goal: the demonstrated move has a probability below 1
    assert!(make(&[(0, 0), (0, 1)]).unwrap().is_some());
    let err = |w: &[(usize, usize)]| make(w).unwrap_err();
    assert!(
        err(&[(0, 0)]).contains("start and a goal"),
        "{}",
        err(&[(0, 0)])
    );
    let e = err(&[(0, 0), (0, 0), (2, 3)]);
    assert!(e.contains("waypoint 1") && e.contains("repeats"), "{e}");
    let e = err(&[(0, 0), (2, 3), (0, 2), (2, 3)]);
    assert!(e.contains("waypoint 1 is the goal"), "{e}");
    let e = err(&[(0, 0), (1, 1), (2, 3)]); // (1, 1) is blocked
    assert!(e.contains("waypoint 1"), "{e}");
    let e = err(&[(0, 0), (2, 3), (5, 0)]); // off the map
    assert!(e.contains("waypoint 2"), "{e}");
}

fn nav(seed: u64) -> GridDataset {
    generate_dataset(&NavSynth {
        size: 32,
        maps: 2,
        paths: 3,
        seed,
        behaviour: Behaviour::Roads,
        noise: 0.0,
    })
    .unwrap()
}

fn maxent(iterations: usize) -> TrainConfig {
    TrainConfig::from(LearnerParams::MaxEnt(MaxEntOptions {
        lambda: Some(0.01),
        iterations,
    }))
}

#[test]
fn training_on_waypoints_on_every_cell_equals_maxent_on_the_paths() {
    let full = nav(4);
    let every = Dataset::Grid(full.sparsified(1));
    let c = maxent(30);
    let a = train(&Dataset::Grid(full), &c, &mut Silent).unwrap();
    let b = train(&every, &c, &mut Silent).unwrap();
    assert_eq!(a.model.iterations, b.model.iterations);
    assert!((a.model.objective - b.model.objective).abs() < 1e-9 * a.model.objective.abs());
    for (x, y) in a.model.theta().iter().zip(b.model.theta()) {
        assert!(
            (x - y).abs() < 1e-7 * (1.0 + x.abs()),
            "{:?} vs {:?}",
            a.model.theta(),
            b.model.theta()
        );
    }
    let latent = b.model.training.latent.as_ref().expect("a latent report");
    assert_eq!(latent.waypoint_demos, 6);
    assert!(latent.rounds.is_empty());
}

#[test]
fn the_default_learner_of_grid_waypoints_is_latent_maxent() {
    use mmp::train::{default_algorithm, Algorithm, FlatOptions};
    let full = Dataset::Grid(nav(6));
    let sparse = Dataset::Grid(nav(6).sparsified(8));
    assert_eq!(default_algorithm(&full), Algorithm::Bundle);
    assert_eq!(default_algorithm(&sparse), Algorithm::MaxEnt);
    let none = FlatOptions::default();
    assert!(matches!(
        none.learner_for(&sparse),
        Ok(LearnerParams::MaxEnt(_))
    ));
    assert!(matches!(
        none.learner_for(&full),
        Ok(LearnerParams::Bundle(_))
    ));
    assert!(matches!(none.learner(), Ok(LearnerParams::Bundle(_))));
    // a given learner is kept
    let bundle = FlatOptions {
        algorithm: Some(Algorithm::Bundle),
        ..Default::default()
    };
    assert!(matches!(
        bundle.learner_for(&sparse),
        Ok(LearnerParams::Bundle(_))
    ));
    // an option the default learner does not read says why that learner
    let tol = FlatOptions {
        tolerance: Some(1e-4),
        ..Default::default()
    };
    let e = tol.learner_for(&sparse).unwrap_err().to_string();
    assert!(
        e.starts_with("tolerance") && e.contains("default for grid waypoint demonstrations"),
        "{e}"
    );
    assert!(tol.learner_for(&full).is_ok());
}

#[test]
fn sparse_waypoints_train_and_name_what_they_cannot_take() {
    let sparse = Dataset::Grid(nav(6).sparsified(8));
    let t = train(&sparse, &maxent(20), &mut Silent).unwrap();
    assert!(t.model.objective.is_finite());
    assert!(t.model.bias() > 0.0);
    // no completion rounds in latent MaxEnt
    let c = TrainConfig {
        latent_rounds: Some(3),
        ..maxent(20)
    };
    match train(&sparse, &c, &mut Silent) {
        Err(TrainError::Config { option, message }) => {
            assert_eq!(option, "latent_rounds", "{message}");
        }
        other => panic!("{:?}", other.map(|t| t.model.objective)),
    }
    // starts and goals alone say nothing about the cost
    match train(
        &Dataset::Grid(nav(6).sparsified(10_000)),
        &maxent(5),
        &mut Silent,
    ) {
        Err(e) => assert!(e.to_string().contains("interior waypoint"), "{e}"),
        Ok(_) => panic!("starts and goals alone trained"),
    }
    // a waypoint the start cannot reach is named by map and demonstration
    let mut bad = nav(6).sparsified(8);
    let blocked: Vec<bool> = (0..32 * 32).map(|x| x == 33).collect();
    let map = &bad.maps[1].map;
    let feats = map.features().to_vec();
    bad.maps[1].map = Arc::new(GridMap::new(32, 32, map.dim(), feats, Some(blocked)).unwrap());
    bad.maps[1].waypoints[2].insert(1, (1, 1));
    match train(&Dataset::Grid(bad), &maxent(5), &mut Silent) {
        Err(e) => assert!(e.to_string().starts_with("maps[1].waypoints[2]"), "{e}"),
        Ok(_) => panic!("a blocked waypoint trained"),
    }
}
