//! LEARCH: trees fit what they should, costs stay positive, and on a true cost outside the
//! span of the features LEARCH beats linear MMP on held-out maps.

use mmp::learn::learch::LearchParams;
use mmp::learn::subgradient::SubgradientParams;
use mmp::learn::tree::Tree;
use mmp::learn::GridLoss;
use mmp::learn::Silent;
use mmp::nav::{evaluate, evaluate_with, generate_dataset, summarise, Behaviour, NavSynth};

#[test]
fn regression_tree_recovers_a_step_function() {
    let xs: Vec<[f32; 2]> = (0..200)
        .map(|i| [(i % 20) as f32 / 20.0, (i / 20) as f32 / 10.0])
        .collect();
    let y: Vec<f64> = xs
        .iter()
        .map(|x| if x[1] > 0.45 { 2.0 } else { -1.0 })
        .collect();
    let refs: Vec<&[f32]> = xs.iter().map(|x| &x[..]).collect();
    let t = Tree::fit(&refs, &y, &vec![1.0; 200], 2, 5);
    for (x, want) in xs.iter().zip(&y) {
        assert!((t.predict(x) - want).abs() < 1e-9);
    }
    assert!(t.validate(2).is_ok());
    assert!(t.validate(1).is_err());
}

#[test]
fn learch_beats_linear_mmp_on_a_nonlinear_cost_and_keeps_costs_positive() {
    let synth = |seed, maps| NavSynth {
        size: 64,
        maps,
        paths: 4,
        seed,
        behaviour: Behaviour::Nonlinear,
        noise: 0.0,
    };
    let train = generate_dataset(&synth(3, 2)).unwrap();
    let test = generate_dataset(&synth(40, 3)).unwrap();
    let ex = train.examples(GridLoss::State, 1.0).unwrap();
    let fit = LearchParams {
        iterations: 60,
        ..Default::default()
    }
    .fit_observed(&ex, &mut Silent)
    .unwrap();
    for m in train.maps.iter().chain(&test.maps) {
        let c = fit.model.cost_map(&m.map);
        for (x, v) in c.iter().enumerate() {
            assert!(if m.map.is_blocked(x) {
                v.is_infinite()
            } else {
                v.is_finite() && *v > 0.0
            });
        }
    }
    let learch = summarise(&evaluate_with(&test, &|m| fit.model.cost_map(m)).unwrap());
    let lin = SubgradientParams {
        iterations: 1500,
        ..Default::default()
    }
    .validate()
    .unwrap()
    .fit(&ex, &train.bounds(1.0, 0.01), &mut Silent)
    .unwrap();
    let mmp = summarise(&evaluate(&test, &lin.weights).unwrap());
    let (l, m) = (
        learch.mean_cost_ratio.unwrap(),
        mmp.mean_cost_ratio.unwrap(),
    );
    assert!(l < m, "LEARCH {l} should beat linear MMP {m}");
    // the log-linear variant also trains and keeps costs positive
    let ll = LearchParams {
        iterations: 20,
        depth: 0,
        ..Default::default()
    }
    .fit_observed(&ex, &mut Silent)
    .unwrap();
    assert!(ll.model.trees.is_empty());
    assert!(ll
        .model
        .cost_map(&test.maps[0].map)
        .iter()
        .all(|c| *c > 0.0));
}

/// The assumption the choice of the number of trees rests on: with trees, the first t trees
/// of a longer fit are the fit of t iterations, bit for bit (grid and tabular data).
#[test]
fn the_first_trees_of_a_fit_are_the_shorter_fit() {
    let ds = generate_dataset(&NavSynth {
        size: 32,
        maps: 2,
        paths: 3,
        seed: 5,
        ..Default::default()
    })
    .unwrap();
    let ex = ds.examples(GridLoss::State, 1.0).unwrap();
    let fit = |iterations| {
        LearchParams {
            iterations,
            ..Default::default()
        }
        .fit_observed(&ex, &mut Silent)
        .unwrap()
        .model
    };
    let (long, short) = (fit(30), fit(12));
    assert_eq!(short.trees.len(), 12);
    assert_eq!(long.trees[..12], short.trees[..]);
    assert_eq!(long.steps[..12], short.steps[..]);
    // tabular: objectworld unrolled
    let world = mmp::objectworld::generate(10, mmp::objectworld::FeatureKind::Continuous, 2);
    let demos = world.demos(8, 6, &mut mmp::rng::Rng(3));
    let tex = world.unrolled_example(&demos, mmp::learn::LossKind::State, 1.0, 6);
    let fit = |iterations| {
        LearchParams {
            iterations,
            margin: 0.0,
            ..Default::default()
        }
        .fit_tabular_observed(std::slice::from_ref(&tex), &mut Silent)
        .unwrap()
        .model
    };
    let (long, short) = (fit(25), fit(10));
    assert_eq!(long.trees[..10], short.trees[..]);
    assert_eq!(long.steps[..10], short.steps[..]);
}

#[test]
fn learch_without_an_iteration_count_chooses_its_trees_and_step() {
    use mmp::train::{train, Dataset, LearchOptions, LearnerParams, TrainConfig, TreesChoice};
    let ds = generate_dataset(&NavSynth {
        size: 24,
        maps: 2,
        paths: 3,
        seed: 8,
        ..Default::default()
    })
    .unwrap();
    let data = Dataset::Grid(ds);
    let t = train(
        &data,
        &TrainConfig::from(LearnerParams::Learch(LearchOptions::default())),
        &mut Silent,
    )
    .unwrap();
    let Some(TreesChoice::Selected(s)) = &t.trees_choice else {
        panic!("{:?}", t.trees_choice)
    };
    // every (η, trees) candidate scored on every fold; the chosen one has the lowest mean
    assert_eq!(s.trials.len(), 2 * mmp::train::trees::TREE_CANDIDATES.len());
    assert!(s
        .trials
        .iter()
        .all(|r| r.fold_scores.len() == s.folds && s.folds == 5));
    assert!(s.trials.iter().all(|r| r.score >= s.trials[s.best].score));
    // the model is the full-data fit of the chosen setting, as the file records
    let m = &t.model;
    assert_eq!(m.training.trees, Some(s.chosen()));
    assert_eq!(
        m.training.trees_choice.as_deref(),
        Some("automatic cross-validation")
    );
    let given = train(
        &data,
        &TrainConfig::from(LearnerParams::Learch(LearchOptions {
            iterations: Some(s.chosen()),
            step: Some(s.chosen_step()),
            ..Default::default()
        })),
        &mut Silent,
    )
    .unwrap();
    assert_eq!(given.trees_choice, Some(TreesChoice::Given));
    assert_eq!(given.model.cost, m.cost);
}
