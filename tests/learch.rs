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
