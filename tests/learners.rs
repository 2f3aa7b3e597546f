#![allow(clippy::needless_range_loop)]
//! Learner correctness: QP optimum = subgradient limit, c(w) evaluated independently,
//! realizable problems, finite differences, the constant-step ball, determinism.

use mmp::learn::qp::QpParams;
use mmp::learn::subgradient::{Mode, StepRule, SubgradientParams};
use mmp::learn::{evaluate, Bounds, GridExample, GridLoss, GridMap, LossKind, TabularExample};
use mmp::learn::{Control, IterationRecord, Silent};
use mmp::mdp::Features;
use mmp::plan::{visitation, GridPlanner, Planner, Policy, ValueIteration, VisitationOptions};
use mmp::rng::Rng;
use mmp::synth::{tabular_gridworlds, TabularSynth};
use std::sync::Arc;

fn tabular(seed: u64) -> Vec<TabularExample> {
    let (ds, _) = tabular_gridworlds(&TabularSynth {
        seed,
        size: 4,
        ..Default::default()
    });
    ds.examples(None, None).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-12)
}

#[test]
fn qp_optimum_equals_subgradient_limit_and_independent_objective() {
    for seed in [1, 2, 3] {
        let ex = tabular(seed);
        let b = Bounds::free(ex[0].features().dim());
        let lambda = 1.0;
        let qp = QpParams {
            lambda,
            ..Default::default()
        }
        .fit(&ex, &b)
        .unwrap();
        // c(w) evaluated independently by value iteration on the loss-augmented reward
        let c = evaluate(&ex, &qp.weights, lambda).unwrap().objective;
        assert!(
            rel(c, qp.objective) < 1e-6,
            "seed {seed}: c(w_qp) {c} vs QP {}",
            qp.objective
        );
        let fit = SubgradientParams {
            lambda,
            iterations: 3000,
            tolerance: 0.0,
            ..Default::default()
        }
        .validate()
        .unwrap()
        .fit(&ex, &b, &mut Silent)
        .unwrap();
        assert!(
            rel(fit.objective, qp.objective) < 1e-4,
            "seed {seed}: subgradient {} vs QP {}",
            fit.objective,
            qp.objective
        );
        // the QP is optimal: no iterate beats it (up to solver tolerance)
        assert!(fit.objective >= qp.objective * (1.0 - 1e-7));
        // and the certificate is valid
        assert!(fit.lower_bound <= qp.objective * (1.0 + 1e-7));
    }
}

/// A 6×6 grid map with two features; QP (on the explicit MDP) and subgradient (on the
/// implicit grid planner) optimise the same positivity box and reach the same optimum.
#[test]
fn grid_qp_and_subgradient_agree_under_positivity() {
    let mut rng = Rng(5);
    let (h, w, d) = (6, 6, 2);
    let feats: Vec<f32> = (0..h * w * d).map(|_| rng.uniform() as f32).collect();
    let map = Arc::new(GridMap::new(h, w, d, feats, None).unwrap());
    let planner = GridPlanner::new(h, w);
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
    let bounds = Bounds::positive_costs(d + 1, 1.0, 0.01);
    let lambda = 0.5;
    let tab: Vec<TabularExample> = ex.iter().map(|e| e.to_tabular().unwrap()).collect();
    let qp = QpParams {
        lambda,
        ..Default::default()
    }
    .fit(&tab, &bounds)
    .unwrap();
    for (j, wj) in qp.weights.iter().enumerate() {
        assert!(
            *wj >= bounds.lower[j] - 1e-7,
            "QP weight {j} = {wj} violates the box"
        );
    }
    let c_grid = evaluate(&ex, &qp.weights, lambda).unwrap().objective;
    assert!(
        rel(c_grid, qp.objective) < 1e-5,
        "grid c(w_qp) {c_grid} vs QP {}",
        qp.objective
    );
    let fit = SubgradientParams {
        lambda,
        iterations: 3000,
        tolerance: 0.0,
        ..Default::default()
    }
    .validate()
    .unwrap()
    .fit(&ex, &bounds, &mut Silent)
    .unwrap();
    assert!(
        rel(fit.objective, qp.objective) < 1e-4,
        "{} vs {}",
        fit.objective,
        qp.objective
    );
}

/// Realizable: exact expert visitation of the optimal policy for a reward in the span of the
/// features, with an action loss. The problem is separable, so a small λ gives zero slack
/// and the expert's policy is optimal under the learned reward in every state.
#[test]
fn realizable_problem_makes_the_expert_optimal() {
    let (ds, w_true) = tabular_gridworlds(&TabularSynth {
        size: 4,
        examples: 2,
        ..Default::default()
    });
    let mut ex = Vec::new();
    let mut demos = Vec::new();
    for r in &ds.examples {
        let n = r.mdp.n_states();
        let mdp = r.mdp.with_start(vec![1.0 / n as f64; n]).unwrap();
        let reward = r.features.dot(&w_true);
        let plan = ValueIteration::default().plan(&mdp, &reward).unwrap();
        let mu = visitation(
            &mdp,
            &Policy::Deterministic(plan.policy.clone()),
            &VisitationOptions::default(),
        )
        .unwrap();
        // loss 1 on every action that is worse than optimal under the true reward (actions
        // with identical dynamics, e.g. "up" and "left" in a corner, tie and cost nothing)
        let q = mmp::plan::q_values(&mdp, &reward, &plan.values);
        let loss: Vec<f64> = (0..mdp.n_rows())
            .map(|sa| {
                if q[sa] < plan.values[mdp.state_of_row(sa)] - 1e-9 {
                    1.0
                } else {
                    0.0
                }
            })
            .collect();
        demos.push(
            (0..n)
                .map(|x| (x, mdp.action_of_row(plan.policy[x].unwrap())))
                .map(|p| vec![p])
                .collect::<Vec<_>>(),
        );
        ex.push(TabularExample::new(mdp, r.features.clone(), mu, loss, 1.0).unwrap());
    }
    let qp = QpParams {
        lambda: 1e-4,
        ..Default::default()
    }
    .fit(&ex, &Bounds::free(w_true.len()))
    .unwrap();
    assert!(
        qp.slacks.iter().all(|&s| s < 1e-6),
        "slacks {:?}",
        qp.slacks
    );
    for (e, d) in ex.iter().zip(&demos) {
        let gap = e.policy_gap(&qp.weights, d).unwrap();
        assert_eq!(gap.agreement, 1.0, "max gap {}", gap.max_gap);
        assert!(gap.max_gap < 1e-9);
    }
    // and a reward unrelated to the expert (w = −w_true) reports a positive gap
    let neg: Vec<f64> = w_true.iter().map(|x| -x).collect();
    let gap = ex[0].policy_gap(&neg, &demos[0]).unwrap();
    assert!(gap.agreement < 1.0 && gap.max_gap > 0.0);
}

#[test]
fn subgradient_matches_finite_differences() {
    let ex: Vec<_> = tabular(4)
        .into_iter()
        .map(|e| {
            let planner = ValueIteration {
                tolerance: 1e-12,
                ..e.planner()
            };
            e.with_planner(planner)
        })
        .collect();
    let lambda = 0.3;
    let mut rng = Rng(9);
    for _ in 0..5 {
        let w: Vec<f64> = (0..ex[0].features().dim()).map(|_| rng.normal()).collect();
        let ev = evaluate(&ex, &w, lambda).unwrap();
        let h = 1e-5;
        for j in 0..w.len() {
            let mut wp = w.clone();
            let mut wm = w.clone();
            wp[j] += h;
            wm[j] -= h;
            let fd = (evaluate(&ex, &wp, lambda).unwrap().objective
                - evaluate(&ex, &wm, lambda).unwrap().objective)
                / (2.0 * h);
            assert!(
                (fd - ev.subgradient[j]).abs() < 1e-5 * (1.0 + fd.abs()),
                "coordinate {j}: fd {fd} vs g {}",
                ev.subgradient[j]
            );
        }
    }
}

/// Constant step α ≤ 1/λ: ‖w_t − w*‖² ≤ (1 − αλ)^t ‖w_0 − w*‖² + αG²/λ (the slides' theorem).
#[test]
fn constant_step_stays_in_the_theorems_ball() {
    let ex = tabular(6);
    let d = ex[0].features().dim();
    let b = Bounds::free(d);
    let lambda = 0.5;
    let w_star = QpParams {
        lambda,
        ..Default::default()
    }
    .fit(&ex, &b)
    .unwrap()
    .weights;
    for alpha in [0.05, 0.5, 1.0 / lambda] {
        let mut dists = Vec::new();
        let mut g_max: f64 = 0.0;
        let mut obs = |r: &IterationRecord| {
            // the record's weights are w_{t+1}; its subgradient was taken at w_t
            dists.push(
                r.weights
                    .iter()
                    .zip(&w_star)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>(),
            );
            g_max = g_max.max(r.subgradient_norm);
            Control::Continue
        };
        SubgradientParams {
            lambda,
            iterations: 300,
            step: StepRule::Constant(alpha),
            tolerance: 0.0,
            ..Default::default()
        }
        .validate()
        .unwrap()
        .fit(&ex, &b, &mut obs)
        .unwrap();
        let d0: f64 = w_star.iter().map(|x| x * x).sum();
        let kappa = 1.0 - alpha * lambda;
        let radius = alpha * g_max * g_max / lambda;
        for (t, dist) in dists.iter().enumerate() {
            let bound = kappa.powi(t as i32 + 1) * d0 + radius;
            assert!(
                *dist <= bound * (1.0 + 1e-9),
                "α {alpha}, t {t}: {dist} > {bound}"
            );
        }
        // and the tail really is inside the ball
        assert!(dists[dists.len() - 1] <= radius * 1.0001 + kappa.powi(300) * d0);
    }
    // a constant step above 1/λ is refused
    assert!(SubgradientParams {
        lambda,
        step: StepRule::Constant(2.5),
        ..Default::default()
    }
    .validate()
    .is_err());
}

#[test]
fn online_mode_converges_and_is_seeded() {
    let ex = tabular(2);
    let b = Bounds::free(ex[0].features().dim());
    let lambda = 1.0;
    let qp = QpParams {
        lambda,
        ..Default::default()
    }
    .fit(&ex, &b)
    .unwrap();
    let p = SubgradientParams {
        lambda,
        iterations: 1000,
        mode: Mode::Online,
        seed: 3,
        tolerance: 0.0,
        ..Default::default()
    };
    let a = p
        .clone()
        .validate()
        .unwrap()
        .fit(&ex, &b, &mut Silent)
        .unwrap();
    let a2 = p
        .clone()
        .validate()
        .unwrap()
        .fit(&ex, &b, &mut Silent)
        .unwrap();
    assert_eq!(a.weights, a2.weights, "same seed, same result");
    assert!(
        rel(a.objective, qp.objective) < 1e-3,
        "{} vs {}",
        a.objective,
        qp.objective
    );
    let c = SubgradientParams { seed: 4, ..p }
        .validate()
        .unwrap()
        .fit(&ex, &b, &mut Silent)
        .unwrap();
    assert_ne!(a.state.rng, c.state.rng);
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let ex = tabular(7);
    let b = Bounds::free(ex[0].features().dim());
    let p = SubgradientParams {
        lambda: 0.5,
        iterations: 50,
        ..Default::default()
    }
    .validate()
    .unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let a = one.install(|| p.fit(&ex, &b, &mut Silent).unwrap());
    let c = two.install(|| p.fit(&ex, &b, &mut Silent).unwrap());
    assert_eq!(a.weights, c.weights);
    assert_eq!(a.objective.to_bits(), c.objective.to_bits());
}

#[test]
fn losses_and_expert_visitation_follow_the_definitions() {
    use mmp::learn::{demo_rows, expert_visitation, loss_vector};
    use mmp::mdp::MdpBuilder;
    // 3 states in a line, 2 actions (0: stay, 1: right), γ = 0.5
    let mdp = MdpBuilder::new(3)
        .discount(0.5)
        .transition(0, 0, 0, 1.0)
        .transition(0, 1, 1, 1.0)
        .transition(1, 0, 1, 1.0)
        .transition(1, 1, 2, 1.0)
        .transition(2, 0, 2, 1.0)
        .transition(2, 1, 2, 1.0)
        .build()
        .unwrap();
    let demos = vec![vec![(0, 1), (1, 1)], vec![(0, 0), (0, 1)]];
    let rows = demo_rows(&mdp, &demos).unwrap();
    let mu = expert_visitation(&mdp, &rows);
    // rows: (0,0)=0 (0,1)=1 (1,0)=2 (1,1)=3 (2,0)=4 (2,1)=5
    let expect = [0.5, 0.5 + 0.25, 0.0, 0.25, 0.0, 0.0];
    for (a, b) in mu.iter().zip(expect) {
        assert!((a - b).abs() < 1e-15);
    }
    let state = loss_vector(&mdp, &rows, LossKind::State, 2.0);
    assert_eq!(state, vec![0.0, 0.0, 0.0, 0.0, 2.0, 2.0]);
    let action = loss_vector(&mdp, &rows, LossKind::Action, 2.0);
    // state 0 visited 3 times: action 0 once, action 1 twice
    let expect = [2.0 * 2.0 / 3.0, 2.0 / 3.0, 2.0, 0.0, 2.0, 2.0];
    for (a, b) in action.iter().zip(expect) {
        assert!((a - b).abs() < 1e-12);
    }
    // demo errors name the demo and step
    assert_eq!(
        demo_rows(&mdp, &[vec![(0, 1), (0, 0)]]).unwrap_err().field,
        "demos[0][1]"
    );
    let e = demo_rows(&mdp, &[vec![(0, 7)]]).unwrap_err();
    assert_eq!(e.field, "demos[0][0]");
    assert!(e.message.contains("action 7 does not exist"), "{e}");
    assert!(demo_rows(&mdp, &[vec![]]).is_err());
    let f = Features::new(6, 1, vec![1.0; 6]).unwrap();
    assert!(TabularExample::new(mdp.clone(), f.clone(), mu.clone(), vec![-1.0; 6], 1.0).is_err());
    assert!(TabularExample::new(mdp, f, mu, vec![0.0; 6], f64::NAN).is_err());
}

/// The name of the parameter a validation refused.
fn refused<T: std::fmt::Debug>(r: Result<T, mmp::learn::LearnError>) -> &'static str {
    match r {
        Err(mmp::learn::LearnError::Param { name, .. }) => name,
        other => panic!("expected a parameter error, got {other:?}"),
    }
}

#[test]
fn parameter_validation() {
    let ok = SubgradientParams::default();
    assert!(ok.clone().validate().is_ok());
    let cases = [
        (
            SubgradientParams {
                lambda: 0.0,
                ..ok.clone()
            },
            "lambda",
        ),
        (
            SubgradientParams {
                lambda: f64::NAN,
                ..ok.clone()
            },
            "lambda",
        ),
        (
            SubgradientParams {
                iterations: 0,
                ..ok.clone()
            },
            "iterations",
        ),
        (
            SubgradientParams {
                step: StepRule::InverseSqrt(-1.0),
                ..ok.clone()
            },
            "step",
        ),
        (
            SubgradientParams {
                lambda: 1.0,
                step: StepRule::Constant(5.0),
                ..ok.clone()
            },
            "step",
        ),
        (
            SubgradientParams {
                tolerance: -1.0,
                ..ok.clone()
            },
            "tolerance",
        ),
    ];
    for (params, name) in cases {
        assert_eq!(refused(params.clone().validate()), name, "{params:?}");
    }
    assert_eq!("const:0.1".parse::<StepRule>(), Ok(StepRule::Constant(0.1)));
    assert_eq!("sqrt:2".parse::<StepRule>(), Ok(StepRule::InverseSqrt(2.0)));
    assert_eq!("1/t".parse::<StepRule>(), Ok(StepRule::InverseT));
    let err = "fast".parse::<StepRule>().unwrap_err();
    assert!(
        err.contains("\"fast\"") && err.contains("const:ALPHA"),
        "{err}"
    );
    let ex = tabular(1);
    let neg = QpParams {
        lambda: -1.0,
        ..Default::default()
    };
    assert_eq!(refused(neg.fit(&ex, &Bounds::free(4))), "lambda");
    // a box of the wrong dimension
    match QpParams::default().fit(&ex, &Bounds::free(3)) {
        Err(e) => assert!(
            e.to_string().contains('3') && e.to_string().contains('4'),
            "{e}"
        ),
        Ok(_) => panic!("a 3-dimensional box for 4 features was accepted"),
    }
}

#[test]
fn qp_statuses_other_than_solved_are_errors_with_advice() {
    let ex = tabular(1);
    let r = QpParams {
        lambda: 1.0,
        max_iterations: 1,
        ..Default::default()
    }
    .fit(&ex, &Bounds::free(4));
    match r {
        Err(mmp::learn::LearnError::Qp { status, advice }) => {
            assert!(status.contains("MaxIterations"), "{status}");
            assert!(advice.contains("iteration limit"), "{advice}");
        }
        other => panic!("expected a QP error, got {other:?}"),
    }
    // an empty box is refused before the solver runs
    let mut b = Bounds::free(4);
    b.lower[0] = 1.0;
    b.upper[0] = 0.0;
    assert!(QpParams::default().fit(&ex, &b).is_err());
}

#[test]
fn box_and_ball_projection_is_the_euclidean_projection() {
    let mut rng = Rng(21);
    for _ in 0..200 {
        let d = 4;
        let mut b = Bounds::free(d);
        for j in 0..d {
            if rng.uniform() < 0.5 {
                b.lower[j] = rng.normal() * 0.3;
            }
        }
        let radius = 0.5 + 2.0 * rng.uniform();
        // keep the feasible set non-empty: the box's nearest point to 0 inside the ball
        let origin = b.origin();
        if origin.iter().map(|x| x * x).sum::<f64>().sqrt() > radius {
            continue;
        }
        let y: Vec<f64> = (0..d).map(|_| 3.0 * rng.normal()).collect();
        let mut u = y.clone();
        b.project_ball(&mut u, radius);
        assert!(u.iter().zip(&b.lower).all(|(x, lo)| *x >= lo - 1e-12));
        assert!(u.iter().map(|x| x * x).sum::<f64>().sqrt() <= radius + 1e-9);
        // variational inequality: (y − u)·(z − u) ≤ 0 for feasible z
        for _ in 0..50 {
            let mut z: Vec<f64> = (0..d).map(|_| 2.0 * rng.normal()).collect();
            b.project(&mut z);
            let nz = z.iter().map(|x| x * x).sum::<f64>().sqrt();
            if nz > radius {
                continue;
            }
            let ip: f64 = y
                .iter()
                .zip(&u)
                .zip(&z)
                .map(|((yi, ui), zi)| (yi - ui) * (zi - ui))
                .sum();
            assert!(ip <= 1e-7, "not the projection: {ip}");
        }
    }
}

/// `iterations` is the QP's interior-point iteration limit in a training run (it used to be
/// accepted and ignored for `--algo qp`).
#[test]
fn the_qp_honours_the_iteration_budget() {
    use mmp::train::{read_dataset, train, Algorithm, TrainConfig, TrainError};
    let data = read_dataset("examples/tabular.json".as_ref()).unwrap();
    let c = |iterations| TrainConfig {
        learner: mmp::train::FlatOptions {
            algorithm: Some(Algorithm::Qp),
            lambda: Some(0.01),
            iterations: Some(iterations),
            ..Default::default()
        }
        .learner()
        .unwrap(),
        ..Default::default()
    };
    match train(&data, &c(2), &mut mmp::learn::Silent) {
        Err(TrainError::Learn(mmp::learn::LearnError::Qp { status, .. })) => {
            assert_eq!(status, "MaxIterations")
        }
        other => panic!("expected the iteration limit, got {other:?}"),
    }
    let t = train(&data, &c(500), &mut mmp::learn::Silent).unwrap();
    assert!(t.model.iterations > 2 && t.model.iterations < 500);
}
