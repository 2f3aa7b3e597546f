//! MaxEnt on grid maps: the soft plan equals brute-force enumeration of every path, the
//! checkpointed forward pass equals the stored one, the gradient matches finite differences,
//! and learning on generated terrain gives plannable costs that transfer to held-out maps.

use mmp::learn::maxent_grid::{
    objective_at, path_features, soft_plan, soft_plan_budget, GridHorizon, GridMaxEntParams,
};
use mmp::learn::{Bounds, GridExample, GridLoss, GridMap};
use mmp::nav::{evaluate, generate_dataset, summarise, Behaviour, NavSynth};
use mmp::plan::grid::Connectivity;
use mmp::plan::GridPlanner;
use mmp::rng::Rng;
use std::sync::Arc;

fn small_example(connectivity: Connectivity, seed: u64) -> GridExample {
    let (rows, cols, dim) = (3, 4, 2);
    let mut rng = Rng(seed);
    let features: Vec<f32> = (0..rows * cols * dim)
        .map(|_| rng.uniform() as f32)
        .collect();
    let mut blocked = vec![false; rows * cols];
    blocked[5] = true; // (1, 1)
    let map = GridMap::new(rows, cols, dim, features, Some(blocked)).unwrap();
    let planner = GridPlanner {
        connectivity,
        ..GridPlanner::new(rows, cols)
    };
    let path = vec![(0, 0), (0, 1), (0, 2), (1, 2), (2, 3)];
    let path = if connectivity == Connectivity::Four {
        vec![(0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 3)]
    } else {
        path
    };
    GridExample::new(Arc::new(map), path, planner, GridLoss::State, 1.0, 1.0).unwrap()
}

/// Every path from the start that first reaches the goal within `h` moves.
fn enumerate(e: &GridExample, h: usize) -> Vec<Vec<(usize, usize)>> {
    let cost: Vec<f64> = (0..e.map().rows() * e.map().cols())
        .map(|x| {
            if e.map().is_blocked(x) {
                f64::INFINITY
            } else {
                1.0
            }
        })
        .collect();
    let mut out = Vec::new();
    let mut stack = vec![vec![e.start()]];
    while let Some(p) = stack.pop() {
        let last = *p.last().unwrap();
        if last == e.goal() {
            out.push(p);
            continue;
        }
        if p.len() > h {
            continue;
        }
        for dr in -1isize..=1 {
            for dc in -1isize..=1 {
                let (r, c) = (last.0 as isize + dr, last.1 as isize + dc);
                if r < 0 || c < 0 {
                    continue;
                }
                let b = (r as usize, c as usize);
                if e.planner().move_cost(&cost, last, b).is_finite() {
                    let mut q = p.clone();
                    q.push(b);
                    stack.push(q);
                }
            }
        }
    }
    out
}

fn expected_from_weights(e: &GridExample, h: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; e.map().dim() + 1];
    for (x, w) in h.iter().enumerate() {
        out[0] += w;
        for j in 0..e.map().dim() {
            out[j + 1] += w * e.map().cell(x)[j] as f64;
        }
    }
    out
}

#[test]
fn soft_plan_equals_brute_force_enumeration() {
    for conn in [Connectivity::Four, Connectivity::Eight] {
        let e = small_example(conn, 7);
        let theta = [0.4, 0.9, 0.2];
        for h in [e.path().len() - 1, 7, 9] {
            let paths = enumerate(&e, h);
            assert!(paths.len() >= 2, "{conn:?} h={h}: {} paths", paths.len());
            let costs: Vec<f64> = paths
                .iter()
                .map(|p| mmp::learn::maxent_grid::path_features(&e, p))
                .map(|psi| psi.iter().zip(&theta).map(|(a, b)| a * b).sum::<f64>())
                .collect();
            let z: f64 = costs.iter().map(|c| (-c).exp()).sum();
            let mut expect = [0.0; 3];
            for (p, c) in paths.iter().zip(&costs) {
                let psi = path_features(&e, p);
                for j in 0..3 {
                    expect[j] += (-c).exp() / z * psi[j];
                }
            }
            let plan = soft_plan(&e, &theta, h).unwrap();
            assert!(
                (plan.log_partition - z.ln()).abs() < 1e-10,
                "{conn:?} h={h}: log Z {} vs brute force {}",
                plan.log_partition,
                z.ln()
            );
            let got = expected_from_weights(&e, &plan.cell_weights);
            for j in 0..3 {
                assert!(
                    (got[j] - expect[j]).abs() < 1e-9,
                    "{conn:?} h={h} feature {j}: {} vs {}",
                    got[j],
                    expect[j]
                );
            }
            // checkpointing (a budget of a few layers) gives the same numbers
            let cp = soft_plan_budget(&e, &theta, h, 3 * 12 * 8).unwrap();
            assert!((cp.log_partition - plan.log_partition).abs() < 1e-12);
            for (a, b) in cp.cell_weights.iter().zip(&plan.cell_weights) {
                assert!((a - b).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn checkpointed_pass_equals_stored_pass_on_a_generated_map() {
    let ds = generate_dataset(&NavSynth {
        size: 40,
        maps: 1,
        paths: 1,
        seed: 5,
        behaviour: Behaviour::Roads,
        noise: 0.0,
    })
    .unwrap();
    let ex = ds.examples(GridLoss::State, 1.0).unwrap();
    let e = &ex[0];
    let theta: Vec<f64> = (0..e.map().dim() + 1)
        .map(|j| 0.3 + 0.1 * j as f64)
        .collect();
    let h = 2 * (e.path().len() - 1) + 3;
    let full = soft_plan(e, &theta, h).unwrap();
    let cp = soft_plan_budget(e, &theta, h, 1).unwrap();
    assert!((full.log_partition - cp.log_partition).abs() < 1e-9);
    let total: f64 = full.cell_weights.iter().sum();
    assert!(total > 0.0);
    for (a, b) in full.cell_weights.iter().zip(&cp.cell_weights) {
        assert!((a - b).abs() < 1e-9 * (1.0 + a.abs()));
    }
}

#[test]
fn gradient_matches_finite_differences() {
    let ex = vec![
        small_example(Connectivity::Eight, 1),
        small_example(Connectivity::Eight, 2),
    ];
    for theta in [[0.5, 0.3, 0.8], [1.5, 0.0, 2.0]] {
        let hz = GridHorizon::Factor(2.0);
        let (_, g) = objective_at(&ex, &theta, 0.1, hz).unwrap();
        for j in 0..3 {
            let d = 1e-6;
            let (mut a, mut b) = (theta, theta);
            a[j] += d;
            b[j] -= d;
            let fd = (objective_at(&ex, &a, 0.1, hz).unwrap().0
                - objective_at(&ex, &b, 0.1, hz).unwrap().0)
                / (2.0 * d);
            assert!(
                (fd - g[j]).abs() < 1e-6 * (1.0 + fd.abs()),
                "coordinate {j}: fd {fd} vs {}",
                g[j]
            );
        }
    }
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let e = small_example(Connectivity::Eight, 3);
    // horizon shorter than the expert path
    let err = GridMaxEntParams {
        horizon: GridHorizon::Steps(2),
        ..Default::default()
    }
    .fit(
        std::slice::from_ref(&e),
        &Bounds::positive_costs(3, 0.0, 0.01),
    )
    .unwrap_err();
    assert!(err.to_string().contains("horizon"), "{err}");
    // a box that allows non-positive costs
    let err = GridMaxEntParams::default()
        .fit(std::slice::from_ref(&e), &Bounds::free(3))
        .unwrap_err();
    assert!(err.to_string().contains("positive"), "{err}");
    // a path through its goal before its end
    let map = e.map().clone();
    let looped = GridExample::new(
        map,
        vec![(0, 0), (0, 1), (0, 0), (0, 1)],
        e.planner(),
        GridLoss::State,
        1.0,
        1.0,
    )
    .unwrap();
    let err = GridMaxEntParams::default()
        .fit(&[looped], &Bounds::positive_costs(3, 0.0, 0.01))
        .unwrap_err();
    assert!(err.to_string().contains("goal"), "{err}");
}

#[test]
fn learns_plannable_costs_that_transfer_to_held_out_maps() {
    let synth = |seed, maps| NavSynth {
        size: 48,
        maps,
        paths: 4,
        seed,
        behaviour: Behaviour::Roads,
        noise: 0.0,
    };
    let train = generate_dataset(&synth(11, 2)).unwrap();
    let test = generate_dataset(&synth(12, 2)).unwrap();
    let ex = train.examples(GridLoss::State, 1.0).unwrap();
    let bounds = train.bounds(0.0, 0.01);
    let fit = GridMaxEntParams {
        iterations: 60,
        ..Default::default()
    }
    .fit(&ex, &bounds)
    .unwrap();
    // the objective decreased, the result is in the box, and it is (near) stationary
    assert!(fit.objective < fit.history[0]);
    for (j, w) in fit.weights.iter().enumerate() {
        assert!(*w >= bounds.lower[j] - 1e-12);
    }
    let start_pg = {
        let mut t = vec![0.0; fit.weights.len()];
        t[0] = 1.0;
        let (_, g) = objective_at(&ex, &t, 0.01, GridHorizon::Factor(2.0)).unwrap();
        g.iter().map(|v| v.abs()).fold(0.0, f64::max)
    };
    assert!(
        fit.projected_gradient < 0.05 * start_pg,
        "projected gradient {} (start {start_pg})",
        fit.projected_gradient
    );
    let s = summarise(&evaluate(&test, &fit.weights).unwrap());
    let ratio = s.mean_cost_ratio.unwrap();
    eprintln!(
        "held-out mean cost ratio {ratio}, weights {:?}",
        fit.weights
    );
    assert!(ratio < 1.15, "held-out mean cost ratio {ratio}");
}

#[test]
fn long_horizons_converge_to_the_infinite_horizon_distribution() {
    // costs high enough that paths longer than 9 moves carry < 1e-12 of the mass: the soft
    // values become stationary and the rest of a long horizon reuses them
    for conn in [Connectivity::Four, Connectivity::Eight] {
        let e = small_example(conn, 4);
        let theta = [8.0, 1.0, 0.5];
        let short = soft_plan(&e, &theta, 9).unwrap();
        for h in [200, 257] {
            let long = soft_plan(&e, &theta, h).unwrap();
            assert!(
                (long.log_partition - short.log_partition).abs() < 1e-9,
                "{conn:?} h={h}: {} vs {}",
                long.log_partition,
                short.log_partition
            );
            let (a, b) = (
                expected_from_weights(&e, &long.cell_weights),
                expected_from_weights(&e, &short.cell_weights),
            );
            for j in 0..3 {
                assert!((a[j] - b[j]).abs() < 1e-9, "{conn:?} h={h}: {a:?} vs {b:?}");
            }
            // and checkpointing agrees with storing every layer
            let cp = soft_plan_budget(&e, &theta, h, 5 * 12 * 8).unwrap();
            assert!((cp.log_partition - long.log_partition).abs() < 1e-12);
            for (x, y) in cp.cell_weights.iter().zip(&long.cell_weights) {
                assert!((x - y).abs() < 1e-12);
            }
        }
    }
}
