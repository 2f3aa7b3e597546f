//! Learning from less than a perfect demonstration: waypoint completion against an
//! independent shortest-path search, the latent learner with waypoints on every cell = the
//! ordinary learner, CCCP rounds, DAgger and coactive learning deterministic for a seed, and
//! the coactive update with an always-optimal user as a perceptron that stops changing.

mod common;

use mmp::data::GridDataset;
use mmp::learn::{Control, Silent};
use mmp::nav::interactive::{coactive, dagger, CoactiveConfig, DaggerConfig};
use mmp::nav::{generate_split, NavSynth};
use mmp::plan::{GridPlanner, GridSearch};
use mmp::rng::Rng;
use mmp::train::{train, Dataset, TrainConfig, TrainError};

#[test]
fn waypoint_completion_is_the_optimal_path_through_the_waypoints() {
    let mut rng = Rng(11);
    for trial in 0..20 {
        let (rows, cols) = (12 + trial % 5, 10 + trial % 7);
        let p = GridPlanner::new(rows, cols);
        let cost: Vec<f64> = (0..rows * cols)
            .map(|_| {
                if rng.uniform() < 0.1 {
                    f64::INFINITY
                } else {
                    1.0 + 9.0 * rng.uniform()
                }
            })
            .collect();
        let free: Vec<(usize, usize)> = (0..rows * cols)
            .filter(|&x| cost[x].is_finite())
            .map(|x| (x / cols, x % cols))
            .collect();
        let waypoints: Vec<(usize, usize)> = (0..2 + trial % 4)
            .map(|_| free[rng.below(free.len())])
            .collect();
        let expected: f64 = waypoints
            .windows(2)
            .map(|l| common::grid_distance(&p, &cost, l[0], l[1]))
            .sum();
        match p.path_through(&cost, &waypoints, &mut GridSearch::default()) {
            Ok(path) => {
                assert!(
                    (path.cost - expected).abs() <= 1e-9 * expected.max(1.0),
                    "{trial}"
                );
                assert!(
                    (p.path_cost(&cost, &path.cells) - path.cost).abs() <= 1e-9 * expected.max(1.0)
                );
                // visits the waypoints in order
                let mut next = 0;
                for c in &path.cells {
                    if next < waypoints.len() && *c == waypoints[next] {
                        next += 1;
                    }
                }
                assert_eq!(
                    next,
                    waypoints.len(),
                    "{trial}: waypoints not visited in order"
                );
            }
            Err(_) => assert!(expected.is_infinite(), "{trial}: a path exists"),
        }
    }
}

fn nav(size: usize, maps: usize, paths: usize, seed: u64) -> (GridDataset, GridDataset) {
    let s = NavSynth {
        size,
        maps,
        paths,
        seed,
        ..Default::default()
    };
    generate_split(&s, 2).unwrap()
}

#[test]
fn waypoints_on_every_cell_train_the_ordinary_model() {
    let (full, _) = nav(32, 2, 3, 4);
    let sparse = full.sparsified(1);
    assert!(sparse.has_waypoints() && sparse.maps.iter().all(|m| m.paths.is_empty()));
    for algorithm in [
        mmp::train::Algorithm::Bundle,
        mmp::train::Algorithm::Subgradient,
        mmp::train::Algorithm::MaxEnt,
    ] {
        // a given λ (waypoint data are not cross-validated, full paths would be)
        let c = TrainConfig {
            learner: mmp::train::FlatOptions {
                algorithm: Some(algorithm),
                lambda: Some(0.01),
                iterations: Some(30),
                ..Default::default()
            }
            .learner()
            .unwrap(),
            ..Default::default()
        };
        let a = train(&Dataset::Grid(full.clone()), &c, &mut Silent)
            .unwrap()
            .model;
        let b = train(&Dataset::Grid(sparse.clone()), &c, &mut Silent)
            .unwrap()
            .model;
        assert_eq!(a.theta(), b.theta(), "{algorithm:?}");
        let latent = b.training.latent.as_ref().unwrap();
        // CCCP completes once; latent MaxEnt learns the likelihood without completions
        let rounds = usize::from(algorithm != mmp::train::Algorithm::MaxEnt);
        assert_eq!(latent.rounds.len(), rounds, "{algorithm:?}");
        assert!(latent.converged);
    }
}

#[test]
fn sparse_waypoints_are_completed_and_cccp_stops_when_completions_settle() {
    let (full, _) = nav(48, 2, 3, 9);
    let sparse = full.sparsified(12);
    let t = train(
        &Dataset::Grid(sparse.clone()),
        &TrainConfig::default(),
        &mut Silent,
    )
    .unwrap();
    let latent = t.model.training.latent.as_ref().unwrap();
    let rounds = &latent.rounds;
    assert!(!rounds.is_empty() && rounds.len() <= mmp::train::DEFAULT_LATENT_ROUNDS);
    if latent.converged {
        assert_eq!(rounds.last().unwrap().changed, 0);
    }
    // the completions under the final model pass through every waypoint
    let done = sparse
        .complete_waypoints(|k| t.model.grid_cost_map(&sparse.maps[k].map))
        .unwrap();
    for (rec, comp) in sparse.maps.iter().zip(&done.maps) {
        for (w, path) in rec.waypoints.iter().zip(&comp.paths) {
            assert_eq!(path.first(), w.first());
            assert_eq!(path.last(), w.last());
            assert!(w.iter().all(|c| path.contains(c)));
        }
    }
    // options that do not apply are refused
    let c = TrainConfig {
        latent_rounds: Some(3),
        ..Default::default()
    };
    let err = train(&Dataset::Grid(full), &c, &mut Silent).unwrap_err();
    assert!(
        matches!(
            err,
            TrainError::Config {
                option: "latent_rounds",
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn an_unreachable_waypoint_is_named() {
    let (mut full, _) = nav(32, 1, 1, 2);
    // wall off a free cell completely and make it a waypoint
    let rec = &mut full.maps[0];
    let m = &rec.map;
    let (rows, cols) = (m.rows(), m.cols());
    let target = (16usize, 16usize);
    let mut blocked: Vec<bool> = (0..rows * cols).map(|x| m.is_blocked(x)).collect();
    for dr in -1i64..=1 {
        for dc in -1i64..=1 {
            if dr != 0 || dc != 0 {
                blocked[(16 + dr) as usize * cols + (16 + dc) as usize] = true;
            }
        }
    }
    blocked[target.0 * cols + target.1] = false;
    let map = mmp::learn::GridMap::new(
        rows,
        cols,
        m.dim(),
        m.features().to_vec(),
        Some(blocked.clone()),
    )
    .unwrap();
    let path = rec.paths[0].clone();
    let free = path
        .iter()
        .copied()
        .find(|&(r, c)| !blocked[r * cols + c])
        .unwrap();
    let ds = GridDataset::new(
        full.feature_names.clone(),
        full.connectivity,
        vec![mmp::data::GridRecord {
            map: std::sync::Arc::new(map),
            paths: Vec::new(),
            waypoints: vec![vec![free, target]],
            weight: 1.0,
            true_cost: None,
        }],
    )
    .unwrap();
    let err = train(&Dataset::Grid(ds), &TrainConfig::default(), &mut Silent)
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("maps[0].waypoints[0]: "), "{err}");
}

#[test]
fn dagger_is_deterministic_and_grows_the_aggregate() {
    let (train_ds, test) = nav(32, 2, 2, 5);
    let c = DaggerConfig {
        rounds: 2,
        every: 6,
        ..Default::default()
    };
    let run = || dagger(&train_ds, Some(&test), &c, &mut |_| Control::Continue).unwrap();
    let (a, b) = (run(), run());
    assert_eq!(a.rounds, b.rounds);
    assert_eq!(a.model.theta(), b.model.theta());
    assert_eq!(a.rounds.len(), 3);
    assert_eq!(a.rounds[0].expert_paths, 4);
    assert!(a
        .rounds
        .windows(2)
        .all(|w| w[1].expert_paths > w[0].expert_paths));
    assert!(a.rounds.iter().all(|r| r.held_out.unwrap() >= 1.0 - 1e-9));
    // the batch baseline with the same number of paths is the first fit at round 0
    assert_eq!(a.rounds[0].held_out, a.rounds[0].batch_held_out);
    // stopping after the first round returns that model
    let stopped = dagger(&train_ds, None, &c, &mut |_| Control::Stop).unwrap();
    assert!(stopped.interrupted && stopped.rounds.len() == 1);
    // round 0 fits as `train` would: with 4 paths there are too few to cross-validate λ,
    // so the default; a given λ is used as it is
    assert_eq!(stopped.model.lambda, mmp::train::DEFAULT_LAMBDA);
    assert_eq!(stopped.rounds[0].lambda, Some(mmp::train::DEFAULT_LAMBDA));
    // later rounds keep λ per original path: λ_r = λ₀·n₀/n_r
    for r in &a.rounds {
        let expected = mmp::train::DEFAULT_LAMBDA * 4.0 / r.aggregate as f64;
        assert!((r.lambda.unwrap() - expected).abs() <= 1e-15, "{r:?}");
    }
    let given = DaggerConfig {
        train: mmp::train::TrainConfig::from(mmp::train::LearnerParams::default().with_lambda(0.5)),
        ..c.clone()
    };
    let stopped = dagger(&train_ds, None, &given, &mut |_| Control::Stop).unwrap();
    assert_eq!(stopped.model.lambda, 0.5);
}

/// The simulated expert's labels for one DAgger round on the original queries, as the docs
/// of `dagger` describe them (an independent re-implementation): from the start and every
/// `every`-th cell of `model`'s plan that is not on a path to the goal already labelled,
/// without the ones already in the aggregate.
fn original_query_labels(
    ds: &GridDataset,
    model: &mmp::model::Model,
    every: usize,
) -> Vec<(usize, Vec<(usize, usize)>)> {
    let expert = mmp::nav::interactive::Expert::new(ds).unwrap();
    let mut ws = mmp::plan::GridSearch::default();
    let mut seen: Vec<(usize, Vec<(usize, usize)>)> = Vec::new();
    let mut labels = Vec::new();
    for q in mmp::nav::interactive::queries(ds) {
        seen.push((
            q.map,
            expert.path(q.map, q.start, q.goal, &mut ws).unwrap().cells,
        ));
    }
    for q in mmp::nav::interactive::queries(ds) {
        let plan = model.plan(&ds.maps[q.map].map, q.start, q.goal).unwrap();
        let mut known: Vec<(usize, usize)> = Vec::new();
        for &cell in plan.cells.iter().step_by(every) {
            if cell != q.goal && !known.contains(&cell) {
                let l = (
                    q.map,
                    expert.path(q.map, cell, q.goal, &mut ws).unwrap().cells,
                );
                known.extend(&l.1);
                if !seen.contains(&l) {
                    seen.push(l.clone());
                    labels.push(l);
                }
            }
        }
    }
    labels
}

/// (1/n₀) Σ β_i max(0, r_i(w)) + λ/2‖w‖² over the paths of `paths` (the state loss the
/// default learner trains with), by the public objective evaluator.
fn objective(
    ds: &GridDataset,
    paths: &[(usize, Vec<(usize, usize)>)],
    w: &[f64],
    lambda: f64,
    n0: f64,
) -> f64 {
    if paths.is_empty() {
        return lambda / 2.0 * w.iter().map(|v| v * v).sum::<f64>();
    }
    let examples = mmp::nav::interactive::with_paths(ds, paths)
        .examples(mmp::learn::GridLoss::State, 1.0)
        .unwrap();
    let hinge = mmp::learn::evaluate(&examples, w, 0.0).unwrap().objective;
    lambda / 2.0 * w.iter().map(|v| v * v).sum::<f64>() + hinge * paths.len() as f64 / n0
}

#[test]
fn dagger_labels_equal_to_the_demonstrations_leave_the_model_unchanged() {
    // the original queries, labelled from the start only (`every` beyond every path): each
    // label is the expert's path for a demonstrated query — the demonstration itself (were
    // it added again, λ_r = λ₀·n₀/n_r would count the demonstrations twice and move w)
    // with weights of either sign too: each round's warm start is unfolded from the signed
    // model and folded back (`train::signed`)
    for signed_weights in [false, true] {
        let (train_ds, test) = nav(32, 2, 3, 5);
        let c = DaggerConfig {
            rounds: 3,
            every: 10_000,
            queries: mmp::nav::interactive::DaggerQueries::Original,
            train: mmp::train::TrainConfig {
                signed_weights: Some(signed_weights),
                ..mmp::train::TrainConfig::from(
                    mmp::train::LearnerParams::default().with_lambda(0.01),
                )
            },
            ..Default::default()
        };
        let out = dagger(&train_ds, Some(&test), &c, &mut |_| Control::Continue).unwrap();
        let first = dagger(&train_ds, None, &c, &mut |_| Control::Stop).unwrap();
        let n0 = out.rounds[0].aggregate;
        assert_eq!(n0, 6);
        for r in &out.rounds {
            // the expert was asked, but nothing new entered the aggregate, and λ stayed
            assert_eq!(r.aggregate, n0, "{r:?}");
            assert_eq!(r.lambda, Some(0.01));
        }
        // the expert was asked once per query and round
        assert_eq!(out.rounds.last().unwrap().expert_paths, n0 * 4);
        common::assert_same_weights(&first.model.theta(), &out.model.theta(), 1e-6);
        assert_eq!(out.rounds[0].held_out, out.rounds.last().unwrap().held_out);
    }
}

#[test]
fn a_dagger_round_raises_the_previous_objective_by_at_most_its_labels_violation() {
    // C₀(w₁) − C₀(w₀) ≤ H₁(w₀): w₁ minimises C₁ = C₀ + H₁ (λ₁ = λ₀·n₀/n₁ has that minimiser)
    for seed in [3u64, 9, 21] {
        let (train_ds, _) = nav(32, 2, 3, seed);
        // a strong λ, so that the round-0 model's plans leave the demonstrations and the
        // expert has something to correct
        let lambda0 = 1.0;
        let c = DaggerConfig {
            rounds: 1,
            every: 3,
            queries: mmp::nav::interactive::DaggerQueries::Original,
            baseline: false,
            train: mmp::train::TrainConfig::from(
                mmp::train::LearnerParams::default().with_lambda(lambda0),
            ),
            ..Default::default()
        };
        let w0 = dagger(&train_ds, None, &c, &mut |_| Control::Stop)
            .unwrap()
            .model;
        let out = dagger(&train_ds, None, &c, &mut |_| Control::Continue).unwrap();
        let labels = original_query_labels(&train_ds, &w0, c.every);
        let originals: Vec<_> = {
            let expert = mmp::nav::interactive::Expert::new(&train_ds).unwrap();
            let mut ws = mmp::plan::GridSearch::default();
            mmp::nav::interactive::queries(&train_ds)
                .iter()
                .map(|q| {
                    (
                        q.map,
                        expert.path(q.map, q.start, q.goal, &mut ws).unwrap().cells,
                    )
                })
                .collect()
        };
        let n0 = originals.len() as f64;
        assert_eq!(out.rounds[1].aggregate, originals.len() + labels.len());
        assert!(!labels.is_empty());
        let (t0, t1) = (w0.theta(), out.model.theta());
        let c0 = |w: &[f64]| objective(&train_ds, &originals, w, lambda0, n0);
        let h1 = |w: &[f64]| objective(&train_ds, &labels, w, 0.0, n0);
        let rise = c0(&t1) - c0(&t0);
        let bound = h1(&t0);
        // the solver's tolerance: a relative gap of 1e-6 on C₁ (both fits certify it)
        let tol = 1e-5 * (c0(&t0) + bound);
        assert!(
            rise <= bound + tol,
            "seed {seed}: rise {rise} > bound {bound}"
        );
        // and the new model is at least as good on the aggregate as the old one
        assert!(c0(&t1) + h1(&t1) <= c0(&t0) + h1(&t0) + tol);
    }
}

#[test]
fn random_queries_join_their_start_and_goal() {
    // a 24×24 map cut in two by a wall (columns 12–13) with a gap, (5, 12) → (6, 13), that
    // only corner cutting would pass (not allowed): every query's start and goal must lie on
    // one side
    let n = 24;
    let blocked: Vec<bool> = (0..n * n)
        .map(|x| {
            let (r, c) = (x / n, x % n);
            (c == 12 && r != 5) || (c == 13 && r != 6)
        })
        .collect();
    let map = mmp::learn::GridMap::new(n, n, 1, vec![1.0; n * n], Some(blocked)).unwrap();
    let ds = GridDataset {
        feature_names: vec!["one".into()],
        connectivity: mmp::plan::Connectivity::Eight,
        maps: vec![mmp::data::GridRecord {
            map: std::sync::Arc::new(map),
            paths: vec![],
            waypoints: vec![],
            weight: 1.0,
            true_cost: Some(vec![1.0; n * n]),
        }],
    };
    let planner = ds.planner(0);
    let mut ws = mmp::plan::GridSearch::default();
    let cost: Vec<f64> = (0..n * n)
        .map(|x| {
            if ds.maps[0].map.is_blocked(x) {
                f64::INFINITY
            } else {
                1.0
            }
        })
        .collect();
    let queries = mmp::nav::interactive::random_queries(&ds, 60, 4);
    let mut sides = [0, 0];
    for q in &queries {
        assert!(
            planner
                .shortest_path(&cost, q.start, q.goal, &mut ws)
                .is_ok(),
            "{q:?} is not joined"
        );
        sides[usize::from(q.start.1 > 12)] += 1;
    }
    // both sides are drawn
    assert!(sides[0] > 0 && sides[1] > 0, "{sides:?}");
}

#[test]
fn coactive_is_deterministic_for_a_seed() {
    let (train_ds, _) = nav(32, 2, 3, 6);
    let c = CoactiveConfig {
        rounds: 60,
        ..Default::default()
    };
    let run = |seed| {
        coactive(
            &train_ds,
            None,
            &CoactiveConfig { seed, ..c.clone() },
            &mut |_| Control::Continue,
        )
        .unwrap()
    };
    let (a, b, other) = (run(1), run(1), run(2));
    assert_eq!(a.rounds, b.rounds);
    assert_ne!(a.rounds, other.rounds);
}

#[test]
fn coactive_with_an_always_optimal_user_is_a_perceptron_that_stops_changing() {
    let (train_ds, _) = nav(24, 1, 2, 8);
    // the classic perceptron: plain steps, the last iterate
    let c = CoactiveConfig {
        rounds: 400,
        window: usize::MAX,
        step: 0.05,
        normalized: false,
        averaged: false,
        seed: 3,
        ..Default::default()
    };
    let out = coactive(&train_ds, None, &c, &mut |_| Control::Continue).unwrap();
    assert!(
        out.rounds.iter().filter(|r| r.improved).count() >= 2,
        "the user never corrected"
    );
    let mut previous: Option<Vec<f64>> = None;
    for r in &out.rounds {
        if let Some(p) = &previous {
            if !r.improved {
                assert_eq!(
                    &r.weights, p,
                    "round {}: no improvement, no update",
                    r.round
                );
            }
        }
        // the user's answer is optimal: an optimal proposal is never "improved"
        if r.regret == 0.0 {
            assert!(!r.improved, "round {}", r.round);
        }
        previous = Some(r.weights.clone());
    }
    // a linear true cost (the roads expert) in the span of the features: the perceptron
    // makes finitely many mistakes, so the weights stop changing
    let tail = &out.rounds[out.rounds.len() - 50..];
    assert!(
        tail.iter().all(|r| !r.improved),
        "still updating at the end"
    );
    assert!(tail.iter().all(|r| r.weights == tail[0].weights));
    assert!(tail.iter().all(|r| r.regret < 1e-9));
}

/// Warm starts from points that are not optimal — outside the box (negative weights, a
/// bias below the positivity bound) and a 20-iteration model — reach the cold optimum
/// within the certified gaps; the first point evaluated is the start's projection onto the
/// box; and the bundle learner needs fewer iterations from the 20-iteration model.
#[test]
fn a_warm_start_reaches_the_same_optimum_sooner() {
    use mmp::learn::{Control, IterationRecord, Observer};
    struct First(Option<Vec<f64>>);
    impl Observer for First {
        fn observe(&mut self, r: &IterationRecord) -> Control {
            if r.iteration == 1 {
                self.0 = Some(r.weights.to_vec());
            }
            Control::Continue
        }
    }
    let (full, _) = nav(32, 2, 3, 12);
    let bounds = full.bounds(1.0, mmp::learn::POSITIVITY_EPSILON);
    let data = Dataset::Grid(full);
    for algorithm in [
        mmp::train::Algorithm::Bundle,
        mmp::train::Algorithm::Subgradient,
    ] {
        let c = TrainConfig {
            learner: mmp::train::FlatOptions {
                algorithm: Some(algorithm),
                lambda: Some(0.01),
                iterations: Some(if algorithm == mmp::train::Algorithm::Bundle {
                    500
                } else {
                    300
                }),
                ..Default::default()
            }
            .learner()
            .unwrap(),
            ..Default::default()
        };
        let cold = train(&data, &c, &mut Silent).unwrap();
        let early = train(
            &data,
            &TrainConfig {
                learner: mmp::train::FlatOptions {
                    iterations: Some(20),
                    tolerance: Some(0.0),
                    ..Default::default()
                }
                .learner()
                .unwrap(),
                ..c.clone()
            },
            &mut Silent,
        )
        .unwrap();
        let d = early.model.theta().len();
        let outside: Vec<f64> = (0..d)
            .map(|j| if j == 0 { -3.0 } else { -1.0 - j as f64 })
            .collect();
        for start in [outside, early.model.theta()] {
            let mut first = First(None);
            let warm = train(
                &data,
                &TrainConfig {
                    learner: c.learner.with_start(Some(start.clone())),
                    ..c.clone()
                },
                &mut first,
            )
            .unwrap();
            let mut projected = start.clone();
            bounds.project(&mut projected);
            assert_eq!(
                first.0.as_deref(),
                Some(&projected[..]),
                "{algorithm:?}: first iterate"
            );
            let gap = |t: &mmp::train::Trained| {
                let h = t.history.last().unwrap();
                h.best_objective - h.lower_bound
            };
            let (w, k) = (warm.model.objective, cold.model.objective);
            assert!(
                (w - k).abs() <= gap(&warm).max(gap(&cold)) + 1e-12,
                "{algorithm:?} from {start:?}: {w} vs {k} (gaps {} and {})",
                gap(&warm),
                gap(&cold)
            );
            if algorithm == mmp::train::Algorithm::Bundle {
                assert!(
                    gap(&warm) <= 1e-6 * w.abs(),
                    "not converged: {}",
                    gap(&warm)
                );
            }
        }
        if algorithm == mmp::train::Algorithm::Bundle {
            let warm = train(
                &data,
                &TrainConfig {
                    learner: c.learner.with_start(Some(early.model.theta())),
                    ..c.clone()
                },
                &mut Silent,
            )
            .unwrap();
            assert!(
                warm.model.iterations < cold.model.iterations,
                "{} vs {}",
                warm.model.iterations,
                cold.model.iterations
            );
        }
    }
}

/// The latent learner's guarantees (`src/train/latent.rs`): no CCCP round raises the
/// latent objective (beyond the learner's tolerance); the final model is ordinary training
/// on its own completions; completions visit the waypoints in order, move by legal moves and
/// cost what the planner's legs cost (`path_through` for latent legs, the move itself
/// between adjacent waypoints).
#[test]
fn cccp_keeps_its_guarantees() {
    let mut converged = 0;
    for (seed, spacing) in [(9, 12), (21, 6), (4, 20)] {
        let (full, _) = nav(48, 2, 3, seed);
        let sparse = full.sparsified(spacing);
        let c = TrainConfig {
            learner: mmp::train::FlatOptions {
                lambda: Some(0.01),
                ..Default::default()
            }
            .learner()
            .unwrap(),
            latent_rounds: Some(20),
            ..Default::default()
        };
        let t = train(&Dataset::Grid(sparse.clone()), &c, &mut Silent).unwrap();
        let latent = t.model.training.latent.as_ref().unwrap();
        let objectives: Vec<f64> = latent.rounds.iter().map(|r| r.objective).collect();
        // the loss follows the completions, so a round may raise the objective: the model
        // is the round with the lowest one (the first such), and the run ended for a reason
        let kept = latent.best_round;
        assert_eq!(t.model.objective, objectives[kept - 1]);
        assert!(
            objectives.iter().all(|o| *o >= t.model.objective),
            "{objectives:?}"
        );
        assert!(objectives[..kept - 1]
            .iter()
            .all(|o| *o > t.model.objective));
        let stopped = latent.stopped.as_str();
        assert!(
            [
                "completions settled",
                "completions repeat an earlier round's",
                "round limit"
            ]
            .contains(&stopped),
            "{stopped}"
        );
        assert_eq!(
            latent.converged,
            stopped == "completions settled" && kept == objectives.len()
        );
        // the completions under the final model, checked leg by leg
        let done = sparse
            .complete_waypoints(|k| t.model.grid_cost_map(&sparse.maps[k].map))
            .unwrap();
        for (k, (rec, comp)) in sparse.maps.iter().zip(&done.maps).enumerate() {
            let planner = sparse.planner(k);
            let cost = t.model.grid_cost_map(&rec.map);
            let mut ws = GridSearch::default();
            for (w, path) in rec.waypoints.iter().zip(&comp.paths) {
                // waypoints in order: a subsequence of the path
                let mut at = 0;
                for c in w {
                    at += path[at..]
                        .iter()
                        .position(|x| x == c)
                        .expect("waypoint missing");
                }
                for m in path.windows(2) {
                    assert!(planner.is_legal_move(|x| rec.map.is_blocked(x), m[0], m[1]));
                }
                let expected: f64 = w
                    .windows(2)
                    .map(|leg| {
                        if planner.is_legal_move(|x| rec.map.is_blocked(x), leg[0], leg[1]) {
                            planner.move_cost(&cost, leg[0], leg[1])
                        } else {
                            planner.path_through(&cost, leg, &mut ws).unwrap().cost
                        }
                    })
                    .sum();
                let got = planner.path_cost(&cost, path);
                assert!(
                    (got - expected).abs() < 1e-9 * expected,
                    "{got} vs {expected}"
                );
            }
        }
        // converged: the final model is ordinary training on its own completions
        if t.model.training.latent.as_ref().unwrap().converged {
            converged += 1;
            let plain = TrainConfig {
                latent_rounds: None,
                ..c.clone()
            };
            let ordinary = train(&Dataset::Grid(done), &plain, &mut Silent).unwrap();
            assert_eq!(ordinary.model.theta(), t.model.theta(), "seed {seed}");
        }
    }
    assert!(converged >= 2, "only {converged} of 3 runs settled");
}

/// The averaged coactive iterate is what the docs say: θ̄_t is the mean of θ_1..θ_t, the model
/// is θ̄_T (bias first); a normalised update moves θ by η before the projection (by at most
/// η after it); with a test set the model's held-out ratio is reported every `eval_every`
/// rounds and at the last, and equals `nav::evaluate` of θ̄ at that round.
#[test]
fn the_averaged_coactive_iterate_is_the_mean_of_the_rounds() {
    let (train_ds, test_ds) = nav(32, 2, 3, 6);
    let c = CoactiveConfig {
        rounds: 45,
        step: 0.2,
        eval_every: 20,
        normalized: true,
        ..Default::default()
    };
    assert!(c.averaged, "the default");
    let out = coactive(&train_ds, Some(&test_ds), &c, &mut |_| Control::Continue).unwrap();
    let d = out.rounds[0].weights.len();
    let mut sum = vec![0.0; d];
    let mut previous = {
        let mut t = vec![0.0; d];
        t[0] = 1.0;
        t
    };
    for r in &out.rounds {
        for (s, w) in sum.iter_mut().zip(&r.weights) {
            *s += w;
        }
        for (a, s) in r.averaged.iter().zip(&sum) {
            assert!((a - s / r.round as f64).abs() < 1e-12, "round {}", r.round);
        }
        let moved = r
            .weights
            .iter()
            .zip(&previous)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        assert!(moved <= c.step + 1e-12, "round {}: moved {moved}", r.round);
        if !r.improved {
            assert_eq!(moved, 0.0);
        }
        let scored = [20, 40, 45].contains(&r.round);
        assert_eq!(r.held_out.is_some(), scored, "round {}", r.round);
        if let Some(h) = r.held_out {
            let evals = mmp::nav::evaluate(&test_ds, &r.averaged).unwrap();
            assert_eq!(Some(h), mmp::nav::summarise(&evals).mean_cost_ratio);
        }
        previous = r.weights.clone();
    }
    assert!(out.rounds.iter().any(|r| r.improved));
    assert_eq!(out.model.theta(), out.rounds.last().unwrap().averaged);
    // the last iterate, when asked for
    let last = coactive(
        &train_ds,
        None,
        &CoactiveConfig {
            averaged: false,
            ..c
        },
        &mut |_| Control::Continue,
    )
    .unwrap();
    assert_eq!(last.model.theta(), last.rounds.last().unwrap().weights);
}

/// DAgger's labels toward one goal (one shared backward search on grids): one per start
/// not on an earlier label, each an optimal path under the true cost (= an independent
/// Dijkstra's distance), from its start to the goal; the goal itself is never a start.
#[test]
fn grid_expert_labels_toward_one_goal_are_optimal_and_skip_known_cells() {
    use mmp::nav::interactive::{GridTerrain, Terrain};
    let (train, _) = generate_split(
        &NavSynth {
            size: 24,
            maps: 1,
            paths: 1,
            seed: 5,
            ..Default::default()
        },
        1,
    )
    .unwrap();
    let truth = train.maps[0].true_cost_map().unwrap();
    let planner = train.planner(0);
    let terrain = GridTerrain::new(&train).unwrap();
    let goal = (20, 21);
    let mut rng = Rng(3);
    let mut starts: Vec<(usize, usize)> = (0..40)
        .map(|_| (rng.below(24), rng.below(24)))
        .filter(|&c| truth[c.0 * 24 + c.1].is_finite())
        .collect();
    starts.push(goal);
    let mut ws = GridSearch::default();
    let labels = terrain.expert_labels(0, &starts, goal, &mut ws).unwrap();
    let mut known = std::collections::HashSet::new();
    let mut asked = starts.iter().filter(|&&s| s != goal);
    for label in &labels {
        // the next start not on an earlier label is this label's start
        let start = *asked
            .find(|s| !known.contains(*s))
            .expect("a start per label");
        assert_eq!(label[0], start);
        assert_eq!(*label.last().unwrap(), goal);
        let cost = planner.path_cost(&truth, label);
        let best = common::grid_distance(&planner, &truth, start, goal);
        assert!(
            (cost - best).abs() <= 1e-9 * best,
            "{start:?}: {cost} vs {best}"
        );
        known.extend(label.iter().copied());
    }
    assert!(asked.all(|s| known.contains(s)), "a start left unlabelled");
    assert!(labels.len() >= 2, "the shared search was not exercised");
}

/// Evaluation with many paths to one goal (one shared backward search) scores each path as
/// the one-to-one search would: the same planned cost under the model (to 1e-12), the same
/// cost ratio when the optimum is unique, in dataset order.
#[test]
fn evaluation_of_paths_sharing_a_goal_equals_one_search_per_path() {
    let (mut train, _) = generate_split(
        &NavSynth {
            size: 32,
            maps: 2,
            paths: 1,
            seed: 9,
            ..Default::default()
        },
        1,
    )
    .unwrap();
    // six expert paths per map, all to one goal (and one to another goal)
    let mut ws = GridSearch::default();
    let mut rng = Rng(4);
    for rec in &mut train.maps {
        let truth = rec.true_cost_map().unwrap();
        let planner = GridPlanner::new(32, 32);
        let goal = *rec.paths[0].last().unwrap();
        let other = rec.paths[0][0];
        rec.paths.clear();
        while rec.paths.len() < 7 {
            let s = (rng.below(32), rng.below(32));
            let g = if rec.paths.len() == 3 { other } else { goal };
            if let Ok(p) = planner.shortest_path(&truth, s, g, &mut ws) {
                if p.cells.len() > 1 {
                    rec.paths.push(p.cells);
                }
            }
        }
    }
    let theta = vec![1.0; train.dim() + 1];
    let evals = mmp::eval::evaluate(&train, &theta).unwrap();
    assert_eq!(evals.len(), 14);
    for (i, e) in evals.iter().enumerate() {
        assert_eq!((e.map, e.path), (i / 7, i % 7), "dataset order");
        let rec = &train.maps[e.map];
        let expert = &rec.paths[e.path];
        let cost = rec.map.cost_map(&theta);
        let planner = GridPlanner::new(32, 32);
        let one = planner
            .shortest_path(&cost, expert[0], *expert.last().unwrap(), &mut ws)
            .unwrap();
        let truth = rec.true_cost_map().unwrap();
        let want = planner.path_cost(&truth, &one.cells) / planner.path_cost(&truth, expert);
        let got = e.cost_ratio.unwrap();
        // ties between optimal paths may differ in true cost; the model's cost may not
        assert!(got >= 1.0 - 1e-12, "{got}");
        if (got - want).abs() > 1e-9 {
            // only a tie under the model can make the two differ
            let shared = mmp::plan::GoalPaths::new(&planner, &cost, *expert.last().unwrap())
                .and_then(|mut g| {
                    g.path_from(expert[0], &mut ws)?;
                    g.path_from(expert[0], &mut ws)
                })
                .unwrap();
            assert!(
                (shared.cost - one.cost).abs() <= 1e-12 * one.cost,
                "{} vs {}",
                shared.cost,
                one.cost
            );
        }
    }
}

/// DAgger's labels on a road network toward one goal (one shared backward search from the
/// second label on): each starts where asked, ends at the goal, follows edges, costs the
/// optimum under the true cost (an independent one-to-one search), and places on an
/// earlier label are not asked again.
#[test]
fn graph_expert_labels_toward_one_goal_are_optimal_and_skip_known_nodes() {
    use mmp::nav::interactive::{GraphTerrain, Terrain};
    use mmp::plan::{GraphPlanner, GraphSearch};
    let (train, _) = mmp::roads::RoadSynth {
        nodes: 400,
        routes: 1,
        test_routes: 1,
        seed: 6,
    }
    .generate()
    .unwrap();
    let rec = &train.graphs[0];
    let truth = rec.true_cost.clone().unwrap();
    let graph = rec.map.graph();
    let terrain = GraphTerrain::new(&train).unwrap();
    let goal = 17;
    let mut rng = Rng(8);
    let mut starts: Vec<usize> = (0..30).map(|_| rng.below(graph.n_nodes())).collect();
    starts.push(goal);
    let mut ws = GraphSearch::default();
    let labels = terrain.expert_labels(0, &starts, goal, &mut ws).unwrap();
    let planner = GraphPlanner::new(graph);
    let mut known = std::collections::HashSet::new();
    let mut asked = starts.iter().filter(|&&s| s != goal);
    for label in &labels {
        let nodes = terrain.places(0, label);
        let start = *asked
            .find(|s| !known.contains(*s))
            .expect("a start per label");
        assert_eq!(nodes[0], start);
        assert_eq!(*nodes.last().unwrap(), goal);
        for (i, &e) in label.iter().enumerate() {
            assert_eq!(graph.edge(e), (nodes[i], nodes[i + 1]));
        }
        let cost = terrain.true_cost(0, label);
        let best = planner
            .shortest_path(&truth, start, goal, &mut GraphSearch::default())
            .unwrap()
            .cost;
        assert!(
            (cost - best).abs() <= 1e-9 * best,
            "{start}: {cost} vs {best}"
        );
        known.extend(nodes);
    }
    assert!(asked.all(|s| known.contains(s)), "a start left unlabelled");
    assert!(labels.len() >= 3, "the shared search was not exercised");
}
