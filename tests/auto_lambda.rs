//! λ chosen by default: cross-validation when no λ is given and the data allows it (and the
//! same model as asking for selection), the fixed default with the reason otherwise, a given
//! λ as it is; and on gymnasium's FrozenLake 8×8 (third-party data, written by
//! `bench/frozenlake/make_dataset.py`) the default model is close to the expert's policy.

mod common;

use mmp::data::TabularDataset;
use mmp::learn::Silent;
use mmp::mdp::Mdp;
use mmp::nav::{generate_split, NavSynth};
use mmp::plan::Planner;
use mmp::plan::ValueIteration;
use mmp::train::{
    read_dataset, selection_seconds, train, AutoSkip, Dataset, LambdaChoice, SelectConfig,
    TrainConfig, AUTO_BUDGET_SECONDS, DEFAULT_LAMBDA,
};

fn frozenlake() -> Dataset {
    read_dataset("tests/data/frozenlake8x8.json".as_ref()).unwrap()
}

/// V^π(0) under `reward` (state 0 is FrozenLake's start, where every demonstration
/// begins) for the stochastic policy `pi(x)` = probabilities over x's rows, by fixed-point
/// iteration to 1e-13.
fn policy_value(mdp: &Mdp, reward: &[f64], pi: impl Fn(usize) -> Vec<f64>) -> f64 {
    let n = mdp.n_states();
    let probs: Vec<Vec<f64>> = (0..n).map(&pi).collect();
    let v = common::fixed_point(n, 1e-13, |v| {
        (0..n)
            .map(|x| {
                mdp.rows(x)
                    .zip(&probs[x])
                    .map(|(row, p)| {
                        let next: f64 = mdp.successors(row).map(|(y, q)| q * v[y]).sum();
                        p * (reward[row] + mdp.discount() * next)
                    })
                    .sum()
            })
            .collect()
    });
    v[0]
}

/// The greedy policy of `reward` as per-state probabilities (1 on the chosen row).
fn greedy(mdp: &Mdp, reward: &[f64]) -> impl Fn(usize) -> Vec<f64> {
    let plan = ValueIteration::default().plan(mdp, reward).unwrap();
    let (policy, starts): (Vec<_>, Vec<_>) = (0..mdp.n_states())
        .map(|x| (plan.policy[x], mdp.rows(x).start))
        .unzip();
    let lens: Vec<usize> = (0..mdp.n_states()).map(|x| mdp.rows(x).len()).collect();
    move |x| {
        let mut p = vec![0.0; lens[x]];
        if let Some(row) = policy[x] {
            p[row - starts[x]] = 1.0;
        }
        p
    }
}

/// How far the learned reward's greedy policy gets from the uniformly random policy to the
/// optimal one, in true discounted return from the start (1 = optimal, 0 = random).
fn frozenlake_score(t: &TabularDataset, model: &mmp::model::Model) -> f64 {
    let r = &t.examples[0];
    // the true reward: 1 on reaching the goal = the expected one-hot of reward 1 (feature 1)
    let truth: Vec<f64> = (0..r.mdp.n_rows())
        .map(|row| r.features.row(row)[1])
        .collect();
    let learned = model.tabular_reward(&r.features);
    let optimal = policy_value(&r.mdp, &truth, greedy(&r.mdp, &truth));
    let random = policy_value(&r.mdp, &truth, |x| {
        let k = r.mdp.rows(x).len();
        vec![1.0 / k as f64; k]
    });
    let ours = policy_value(&r.mdp, &truth, greedy(&r.mdp, &learned));
    // the optimal start value, as make_dataset.py prints it
    assert!((optimal - 0.41464).abs() < 1e-5, "{optimal}");
    (ours - random) / (optimal - random)
}

#[test]
fn frozenlake_default_and_select_learn_the_expert_policy() {
    let data = frozenlake();
    let Dataset::Tabular(t) = &data else {
        unreachable!()
    };
    let default = train(&data, &TrainConfig::default(), &mut Silent).unwrap();
    assert_eq!(
        default.lambda_choice,
        LambdaChoice::Selected { automatic: true }
    );
    assert_eq!(
        default.model.training.lambda_choice.as_deref(),
        Some("automatic cross-validation")
    );
    let selected = train(
        &data,
        &TrainConfig {
            select: Some(SelectConfig::default()),
            ..Default::default()
        },
        &mut Silent,
    )
    .unwrap();
    assert_eq!(
        selected.lambda_choice,
        LambdaChoice::Selected { automatic: false }
    );
    // the automatic choice is the explicit selection, model for model
    assert_eq!(default.model.lambda, selected.model.lambda);
    assert_eq!(default.model.theta(), selected.model.theta());
    let score = frozenlake_score(t, &default.model);
    assert!(score >= 0.85, "default model scores {score}");
    // what the fixed old default learned: a policy no better than random
    let fixed = train(
        &data,
        &TrainConfig {
            learner: mmp::train::FlatOptions {
                lambda: Some(DEFAULT_LAMBDA),
                ..Default::default()
            }
            .learner()
            .unwrap(),
            ..Default::default()
        },
        &mut Silent,
    )
    .unwrap();
    assert_eq!(fixed.lambda_choice, LambdaChoice::Given);
    assert_eq!(fixed.model.lambda, DEFAULT_LAMBDA);
    let fixed_score = frozenlake_score(t, &fixed.model);
    assert!(fixed_score < 0.2, "λ = 0.01 scores {fixed_score}");
}

#[test]
fn too_few_units_use_the_default_and_say_why() {
    // three tabular examples: too few to hold out
    let data = read_dataset("examples/tabular.json".as_ref()).unwrap();
    let t = train(&data, &TrainConfig::default(), &mut Silent).unwrap();
    assert_eq!(t.model.lambda, DEFAULT_LAMBDA);
    assert_eq!(
        t.lambda_choice,
        LambdaChoice::Default(AutoSkip::FewUnits {
            units: 3,
            what: "examples"
        })
    );
    assert!(t.selection.is_none());
    assert!(
        t.summary("x").contains("3 examples to hold out"),
        "{}",
        t.summary("x")
    );
    // the other learners use the default
    let m = train(
        &data,
        &TrainConfig {
            learner: mmp::train::FlatOptions {
                algorithm: Some(mmp::train::Algorithm::MaxEnt),
                iterations: Some(5),
                ..Default::default()
            }
            .learner()
            .unwrap(),
            ..Default::default()
        },
        &mut Silent,
    )
    .unwrap();
    assert_eq!(m.model.lambda, DEFAULT_LAMBDA);
    assert_eq!(
        m.lambda_choice,
        LambdaChoice::Default(AutoSkip::Learner(mmp::train::Algorithm::MaxEnt))
    );
}

#[test]
fn a_given_lambda_is_used_and_selection_with_it_is_refused() {
    let data = frozenlake();
    let t = train(
        &data,
        &TrainConfig {
            learner: mmp::train::FlatOptions {
                lambda: Some(0.5),
                ..Default::default()
            }
            .learner()
            .unwrap(),
            ..Default::default()
        },
        &mut Silent,
    )
    .unwrap();
    assert_eq!(t.model.lambda, 0.5);
    assert!(t.selection.is_none());
    let err = train(
        &data,
        &TrainConfig {
            learner: mmp::train::FlatOptions {
                lambda: Some(0.5),
                ..Default::default()
            }
            .learner()
            .unwrap(),
            select: Some(SelectConfig::default()),
            ..Default::default()
        },
        &mut Silent,
    )
    .unwrap_err()
    .to_string();
    assert!(err.starts_with("lambda: ") && err.contains("0.5"), "{err}");
}

#[test]
fn the_budget_decides_on_large_grids() {
    let synth = |size| NavSynth {
        size,
        maps: 2,
        paths: 4,
        seed: 3,
        ..Default::default()
    };
    let (small, _) = generate_split(&synth(32), 1).unwrap();
    let (large, _) = generate_split(&synth(640), 1).unwrap();
    let (small, large) = (Dataset::Grid(small), Dataset::Grid(large));
    let s = SelectConfig::default();
    // 8 paths on 2 maps: 5 folds × 7 λ × 30 iterations × 4/5 of 8 plans of the map's cells
    let expected = |cells: f64| 5.0 * 7.0 * 30.0 * 0.8 * 8.0 * cells * 3e-8;
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    assert!(rel(selection_seconds(&small, &s, None), expected(32.0 * 32.0)) < 1e-12);
    assert!(rel(selection_seconds(&large, &s, None), expected(640.0 * 640.0)) < 1e-12);
    assert!(selection_seconds(&large, &s, None) > AUTO_BUDGET_SECONDS);
    let t = train(&small, &TrainConfig::default(), &mut Silent).unwrap();
    assert_eq!(t.lambda_choice, LambdaChoice::Selected { automatic: true });
    assert!(t.selection.is_some());
    let t = train(
        &large,
        &TrainConfig {
            learner: mmp::train::FlatOptions {
                iterations: Some(3),
                ..Default::default()
            }
            .learner()
            .unwrap(),
            ..Default::default()
        },
        &mut Silent,
    )
    .unwrap();
    match t.lambda_choice {
        LambdaChoice::Default(AutoSkip::Budget { seconds }) => {
            assert!(seconds > AUTO_BUDGET_SECONDS)
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(t.model.lambda, DEFAULT_LAMBDA);
}

/// A stop asked for while λ is being chosen ends the selection (its folds' fits poll the
/// caller's observer), instead of being heard only when the final fit starts.
#[test]
fn a_stop_during_the_automatic_choice_is_heard() {
    use mmp::learn::LearnError;
    use mmp::learn::{Control, IterationRecord, Observer};
    use mmp::train::TrainError;
    struct StopAtOnce {
        polls: usize,
        observed: usize,
    }
    impl Observer for StopAtOnce {
        fn observe(&mut self, _: &IterationRecord) -> Control {
            self.observed += 1;
            Control::Stop
        }
        fn poll(&mut self) -> Control {
            self.polls += 1;
            Control::Stop
        }
    }
    let mut o = StopAtOnce {
        polls: 0,
        observed: 0,
    };
    match train(&frozenlake(), &TrainConfig::default(), &mut o) {
        Err(TrainError::Learn(LearnError::Interrupted(_))) => {}
        other => panic!("expected an interrupted selection, got {other:?}"),
    }
    // the folds' iterations are not reported as the run's own
    assert_eq!((o.polls, o.observed), (1, 0));
}
