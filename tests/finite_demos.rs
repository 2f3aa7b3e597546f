//! Finite demonstrations and model selection: `--horizon` trains on an MDP equal to a
//! hand-built time-unrolled one, MaxEnt refuses an unbounded objective, truncated demos are
//! reported, and cross-validation picks the better of two settings.

use mmp::data::{TabularDataset, TabularRecord};
use mmp::learn::bundle::BundleParams;
use mmp::learn::maxent::{Horizon, MaxEntParams};
use mmp::learn::qp::QpParams;
use mmp::learn::Silent;
use mmp::learn::{Bounds, GridLoss, LearnError, LossKind, MarginExample, TabularExample};
use mmp::mdp::{Features, Mdp, MdpBuilder};
use mmp::nav::{generate_dataset, NavSynth};
use mmp::select::SelectParams;
use mmp::synth::{tabular_gridworlds, TabularSynth};

fn short_demos(discount: f64, demo_len: usize) -> TabularDataset {
    tabular_gridworlds(&TabularSynth {
        size: 4,
        examples: 2,
        discount,
        demos_per_example: 6,
        demo_len,
        seed: 11,
        ..Default::default()
    })
    .0
}

/// The T-step unrolling built by hand with another numbering: state (x, t) is `x·(T+1) + t`.
fn hand_unrolled(r: &TabularRecord, horizon: usize, kind: LossKind, scale: f64) -> TabularExample {
    let m: &Mdp = &r.mdp;
    let s = m.n_states();
    let id = |x: usize, t: usize| x * (horizon + 1) + t;
    let mut start = vec![0.0; s * (horizon + 1)];
    for d in &r.demos {
        start[id(d[0].0, 0)] += 1.0 / r.demos.len() as f64;
    }
    let mut b = MdpBuilder::new(s * (horizon + 1))
        .discount(m.discount())
        .start(start);
    for x in 0..s {
        b = b.terminal(id(x, horizon));
    }
    // features and losses per row, in the builder's row order (state id, then action)
    let mut rows: Vec<(usize, u32, usize)> = Vec::new(); // (new state, action, old row)
    for x in 0..s {
        for t in 0..horizon {
            for sa in m.rows(x) {
                for (y, p) in m.successors(sa) {
                    b.push_transition(id(x, t), m.action_of_row(sa), id(y, t + 1), p);
                }
                rows.push((id(x, t), m.action_of_row(sa), sa));
            }
        }
    }
    let mdp = b.build().unwrap();
    rows.sort_by_key(|&(st, a, _)| (st, a));
    let orig = TabularExample::from_demos(
        m.clone(),
        r.features.clone(),
        &r.demos,
        None,
        kind,
        scale,
        1.0,
    )
    .unwrap();
    let mut data = Vec::new();
    let mut loss = Vec::new();
    for &(st, a, sa) in &rows {
        assert_eq!(mdp.row_of(st, a), Some(data.len() / r.features.dim()));
        data.extend_from_slice(r.features.row(sa));
        loss.push(orig.loss()[sa]);
    }
    let features = Features::new(mdp.n_rows(), r.features.dim(), data).unwrap();
    let mut mu = vec![0.0; mdp.n_rows()];
    for d in &r.demos {
        let mut g = 1.0;
        for (t, &(x, a)) in d.iter().take(horizon).enumerate() {
            mu[mdp.row_of(id(x, t), a).unwrap()] += g / r.demos.len() as f64;
            g *= m.discount();
        }
    }
    TabularExample::new(mdp, features, mu, loss, 1.0).unwrap()
}

#[test]
fn horizon_training_equals_the_hand_built_unrolled_mdp() {
    for (discount, len, horizon, kind) in [
        (0.9, 6, 6, LossKind::State),
        (0.95, 10, 4, LossKind::Action),
    ] {
        let ds = short_demos(discount, len);
        let lib = ds
            .unrolled_examples(Some(kind), Some(1.0), horizon)
            .unwrap();
        let hand: Vec<TabularExample> = ds
            .examples
            .iter()
            .map(|r| hand_unrolled(r, horizon, kind, 1.0))
            .collect();
        for (a, b) in lib.iter().zip(&hand) {
            assert_eq!(a.mdp().n_states(), b.mdp().n_states());
            assert_eq!(a.mdp().n_rows(), b.mdp().n_rows());
            let (ca, cb) = (a.expert_feature_counts(), b.expert_feature_counts());
            for (x, y) in ca.iter().zip(cb) {
                assert!((x - y).abs() < 1e-12, "expert counts {ca:?} vs {cb:?}");
            }
        }
        let bounds = Bounds::free(lib[0].features().dim());
        let lambda = 0.05;
        let bundle = BundleParams {
            lambda,
            tolerance: 1e-9,
            ..Default::default()
        }
        .validate()
        .unwrap()
        .fit(&lib, &bounds, &mut Silent)
        .unwrap();
        let qp = QpParams {
            lambda,
            ..Default::default()
        }
        .fit(&hand, &bounds)
        .unwrap();
        let rel = (bundle.objective - qp.objective).abs() / qp.objective.abs();
        assert!(
            rel < 1e-6,
            "γ {discount}, T {horizon}: library unrolling {} vs hand-built {}",
            bundle.objective,
            qp.objective
        );
    }
}

#[test]
fn truncated_demos_are_reported_and_complete_ones_are_not() {
    let short = short_demos(0.9, 5);
    let t = short.truncated_demos();
    assert_eq!(t.len(), 2);
    assert_eq!(t[0].1, 5);
    assert!((t[0].2 - 0.9f64.powi(5)).abs() < 1e-12);
    // 60 steps at γ = 0.9 leave 0.2 % of the flow: nothing to report
    assert!(short_demos(0.9, 60).truncated_demos().is_empty());
    // horizon 0 is refused with the option's name
    let e = short.unrolled_examples(None, None, 0).unwrap_err();
    assert!(e.to_string().contains("horizon"), "{e}");
}

#[test]
fn maxent_refuses_an_unbounded_objective_and_trains_with_a_horizon() {
    let ds = short_demos(0.99, 5);
    let ex = ds.examples(None, None).unwrap();
    let fit = MaxEntParams {
        lambda: 0.01,
        iterations: 100,
        horizon: Horizon::Discounted { tolerance: 1e-10 },
        ..Default::default()
    }
    .fit(&ex);
    match fit {
        Err(LearnError::Unbounded { message, .. }) => {
            assert!(message.contains("with horizon T"), "{message}")
        }
        other => panic!("expected the unbounded error, got {other:?}"),
    }
    // the same demonstrations with their true horizon train (their data term may dip below
    // 0 by sampling noise of the stochastic transitions, but it is bounded)
    let fit = MaxEntParams {
        lambda: 0.01,
        iterations: 100,
        horizon: Horizon::Finite(5),
        ..Default::default()
    }
    .fit(&ex)
    .unwrap();
    assert!(fit.objective.is_finite());
    // and complete demonstrations (60 steps at γ = 0.9) are not refused
    let long = short_demos(0.9, 60).examples(None, None).unwrap();
    MaxEntParams {
        lambda: 0.01,
        iterations: 100,
        horizon: Horizon::Discounted { tolerance: 1e-10 },
        ..Default::default()
    }
    .fit(&long)
    .unwrap();
}

#[test]
fn selection_picks_the_clearly_better_lambda() {
    // tabular, several examples: loss scale 0 makes w = 0 optimal (every hinge is ≥ 0 and
    // vanishes there), whose greedy policy ignores the data
    let ds = tabular_gridworlds(&TabularSynth {
        size: 4,
        examples: 4,
        ..Default::default()
    })
    .0;
    let sel = SelectParams {
        lambdas: vec![1e-2],
        loss_scales: Some(vec![0.0, 1.0]),
        folds: 4,
        ..Default::default()
    }
    .select_tabular(&ds, None, None)
    .unwrap();
    assert_eq!(sel.trials.len(), 2);
    assert_eq!(sel.chosen().loss_scale, 1.0, "{:?}", sel.trials);
    assert!(sel.trials[1].score < sel.trials[0].score - 0.1);
    assert_eq!(sel.folds, 4);
    // one example: the demonstrations are held out instead
    let one = TabularDataset {
        examples: ds.examples[..1].to_vec(),
        ..ds.clone()
    };
    let sel = SelectParams {
        lambdas: vec![1e-2],
        loss_scales: Some(vec![0.0, 1.0]),
        folds: 3,
        ..Default::default()
    }
    .select_tabular(&one, None, None)
    .unwrap();
    assert_eq!(sel.held_out, mmp::select::HeldOut::Demonstrations);
    assert_eq!(sel.chosen().loss_scale, 1.0, "{:?}", sel.trials);

    // grid: λ = 1e4 leaves only the bias, i.e. straight lines that ignore the terrain
    let gd = generate_dataset(&NavSynth {
        size: 48,
        maps: 2,
        paths: 3,
        seed: 4,
        ..Default::default()
    })
    .unwrap();
    let sel = SelectParams {
        lambdas: vec![1e4, 1e-3],
        folds: 3,
        ..Default::default()
    }
    .select_grid(&gd, GridLoss::State)
    .unwrap();
    assert_eq!(sel.chosen().lambda, 1e-3, "{:?}", sel.trials);
    assert!(sel.trials[1].score < sel.trials[0].score);
}

#[test]
fn selection_refuses_bad_settings_before_any_work() {
    let ds = short_demos(0.9, 60);
    let err = |p: SelectParams| p.select_tabular(&ds, None, None).unwrap_err().to_string();
    assert!(err(SelectParams {
        folds: 1,
        ..Default::default()
    })
    .contains("folds"));
    assert!(err(SelectParams {
        lambdas: vec![],
        ..Default::default()
    })
    .contains("λ"));
    assert!(err(SelectParams {
        lambdas: vec![0.1, -1.0],
        ..Default::default()
    })
    .contains("-1"));
    // a single demonstration cannot be held out
    let mut one = ds.clone();
    one.examples.truncate(1);
    one.examples[0].demos.truncate(1);
    assert!(SelectParams::default()
        .select_tabular(&one, None, None)
        .unwrap_err()
        .to_string()
        .contains("at least 2"));
}
