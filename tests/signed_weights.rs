//! Weights of either sign (`TrainConfig::signed_weights`): on terrain whose true cost falls
//! with a feature (tracks cheaper than open ground), the signed model learns the negative
//! weight and plans better than the positive-cost box can; its cost stays ≥ its floor on
//! every training cell without clamping; the QP and the bundle method reach the same
//! optimum; the floor keeps plans valid on maps outside the training range; a checkpointed
//! run resumes to the same model; and the options it does not apply to are refused.

mod common;

use mmp::data::{Dataset, GridDataset, GridRecord};
use mmp::eval::{evaluate_with, summarise};
use mmp::learn::{GridMap, Silent, POSITIVITY_EPSILON};
use mmp::model::{CostModel, Model};
use mmp::plan::grid::Connectivity;
use mmp::plan::{GridPlanner, GridSearch};
use mmp::train::signed::Complements;
use mmp::train::{
    train, train_from, BundleOptions, Checkpointing, LearnerParams, QpOptions, TrainConfig,
    TrainError, Training,
};
use std::sync::Arc;

const SIDE: usize = 24;

/// True cell cost: rough ground costs more, tracks less than open ground.
fn true_cost(phi: &[f32]) -> f64 {
    1.0 + 4.0 * phi[0] as f64 - 0.8 * phi[1] as f64
}

/// A map with a smooth-ish roughness layer in [0, 1] and a few straight tracks (1 on the
/// track, 0 off it), and `paths` expert paths between random far-apart cells, planned under
/// the true cost.
fn terrain(seed: u64, paths: usize) -> GridRecord {
    let mut rng = common::Rng(seed);
    let mut features = vec![0f32; SIDE * SIDE * 2];
    let bumps: Vec<(f64, f64, f64)> = (0..6)
        .map(|_| {
            (
                rng.uniform() * SIDE as f64,
                rng.uniform() * SIDE as f64,
                2.0 + 4.0 * rng.uniform(),
            )
        })
        .collect();
    for r in 0..SIDE {
        for c in 0..SIDE {
            let rough: f64 = bumps
                .iter()
                .map(|(br, bc, s)| {
                    let d2 = (r as f64 - br).powi(2) + (c as f64 - bc).powi(2);
                    (-d2 / (2.0 * s * s)).exp()
                })
                .sum::<f64>()
                .min(1.0);
            features[(r * SIDE + c) * 2] = rough as f32;
        }
    }
    for _ in 0..3 {
        let at = 2 + rng.below(SIDE - 4);
        let horizontal = rng.below(2) == 0;
        for i in 0..SIDE {
            let (r, c) = if horizontal { (at, i) } else { (i, at) };
            features[(r * SIDE + c) * 2 + 1] = 1.0;
        }
    }
    let map = GridMap::new(SIDE, SIDE, 2, features, None).unwrap();
    let truth: Vec<f64> = (0..SIDE * SIDE).map(|x| true_cost(map.cell(x))).collect();
    let planner = GridPlanner {
        connectivity: Connectivity::Eight,
        ..GridPlanner::new(SIDE, SIDE)
    };
    let mut ws = GridSearch::default();
    let mut demos = Vec::new();
    while demos.len() < paths {
        let a = (rng.below(SIDE), rng.below(SIDE));
        let b = (rng.below(SIDE), rng.below(SIDE));
        if a.0.abs_diff(b.0) + a.1.abs_diff(b.1) < SIDE / 2 {
            continue;
        }
        demos.push(planner.shortest_path(&truth, a, b, &mut ws).unwrap().cells);
    }
    GridRecord {
        map: Arc::new(map),
        paths: demos,
        waypoints: Vec::new(),
        weight: 1.0,
        true_cost: Some(truth),
    }
}

fn dataset(seeds: std::ops::Range<u64>, paths: usize) -> GridDataset {
    GridDataset::new(
        vec!["rough".into(), "track".into()],
        Connectivity::Eight,
        seeds.map(|s| terrain(s, paths)).collect(),
    )
    .unwrap()
}

fn bundle(lambda: f64) -> TrainConfig {
    TrainConfig {
        learner: LearnerParams::Bundle(BundleOptions {
            lambda: Some(lambda),
            tolerance: 1e-9,
            ..Default::default()
        }),
        ..Default::default()
    }
}

fn signed(c: TrainConfig) -> TrainConfig {
    TrainConfig {
        signed_weights: Some(true),
        ..c
    }
}

fn held_out_ratio(model: &Model, test: &GridDataset) -> f64 {
    let evals = evaluate_with(test, &|m| model.grid_cost_map(m)).unwrap();
    summarise(&evals).mean_cost_ratio.unwrap()
}

#[test]
fn signed_weights_learn_a_cost_that_falls_with_a_feature() {
    let data = Dataset::Grid(dataset(1..4, 6));
    let test = dataset(10..13, 6);
    let box_model = train(&data, &bundle(1e-3), &mut Silent).unwrap().model;
    let signed_model = train(&data, &signed(bundle(1e-3)), &mut Silent)
        .unwrap()
        .model;
    assert_eq!(signed_model.feature_names, ["rough", "track"]);
    // the box cannot give tracks a negative weight; the signed model does, and the
    // ratio of its weights approaches the truth's (4 : −0.8)
    assert!(box_model.weights()[1] >= 0.0);
    let w = signed_model.weights();
    assert!(w[1] < 0.0, "track weight {w:?}");
    assert!(w[0] > 0.0);
    let (on_box, on_signed) = (
        held_out_ratio(&box_model, &test),
        held_out_ratio(&signed_model, &test),
    );
    assert!(
        on_signed < on_box && on_signed < 1.01,
        "held-out cost ratio: signed {on_signed}, positive box {on_box}"
    );
}

#[test]
fn the_cost_is_at_least_its_floor_on_every_training_cell_without_clamping() {
    let ds = dataset(1..3, 5);
    let data = Dataset::Grid(ds.clone());
    let model = train(&data, &signed(bundle(1e-3)), &mut Silent)
        .unwrap()
        .model;
    let CostModel::Linear {
        bias,
        ref weights,
        floor: Some(floor),
    } = model.cost
    else {
        panic!("a signed linear model has a floor: {:?}", model.cost)
    };
    // MMP's box: floor = b of the complement problem ≥ ℓ + ε (ℓ = 1 by default)
    assert!(floor >= 1.0 + POSITIVITY_EPSILON - 1e-12, "floor {floor}");
    let mut least = f64::INFINITY;
    for rec in &ds.maps {
        for x in 0..rec.map.rows() * rec.map.cols() {
            let raw: f64 = bias
                + weights
                    .iter()
                    .zip(rec.map.cell(x))
                    .map(|(w, f)| w * *f as f64)
                    .sum::<f64>();
            least = least.min(raw);
        }
    }
    assert!(
        least >= floor - 1e-6 * floor,
        "least raw cost {least} < floor {floor}"
    );
    // the complements the model records are the training maxima
    let upper = model.training.signed_weights.clone().unwrap();
    assert_eq!(upper, Complements::of_grid(&ds).upper);
    assert_eq!(upper, [1.0, 1.0]);
}

#[test]
fn qp_and_bundle_reach_the_same_signed_optimum() {
    let data = Dataset::Grid(dataset(1..3, 4));
    let qp = TrainConfig {
        learner: LearnerParams::Qp(QpOptions {
            lambda: Some(0.01),
            ..Default::default()
        }),
        ..Default::default()
    };
    let a = train(&data, &signed(bundle(0.01)), &mut Silent)
        .unwrap()
        .model;
    let b = train(&data, &signed(qp), &mut Silent).unwrap().model;
    assert!(
        (a.objective - b.objective).abs() <= 1e-5 * a.objective.abs().max(1.0),
        "bundle {} qp {}",
        a.objective,
        b.objective
    );
    // the same objective as the box learners minimise over the complement features, and a
    // signed run's objective is never above the box run's (its set contains the box)
    let boxed = train(&data, &bundle(0.01), &mut Silent).unwrap().model;
    assert!(a.objective <= boxed.objective + 1e-6 * boxed.objective);
}

#[test]
fn fold_and_unfold_are_inverse_and_unfold_lands_in_the_box() {
    let k = Complements {
        upper: vec![1.0, 2.5, 0.0],
    };
    let theta = [3.0, 1.5, -0.4, 0.0];
    let unfolded = k.unfold(&theta);
    assert_eq!(unfolded.len(), 7);
    assert!(unfolded[1..].iter().all(|&x| x >= 0.0));
    let (back, floor) = k.fold(&unfolded);
    for (a, b) in back.iter().zip(&theta) {
        assert!((a - b).abs() < 1e-12, "{back:?} vs {theta:?}");
    }
    // the floor is the complement problem's bias: b' + Σ min(0, w_j)·u_j
    assert!((floor - (3.0 - 0.4 * 2.5)).abs() < 1e-12);
}

#[test]
fn the_floor_keeps_plans_valid_off_the_training_range() {
    let data = Dataset::Grid(dataset(1..3, 5));
    let model = train(&data, &signed(bundle(1e-3)), &mut Silent)
        .unwrap()
        .model;
    let floor = match model.cost {
        CostModel::Linear { floor: Some(f), .. } => f,
        _ => unreachable!(),
    };
    // a map whose track value (10) is ten times the training maximum: b + w·φ < 0 there
    let mut features = vec![0f32; 5 * 5 * 2];
    for c in 0..5 {
        features[(2 * 5 + c) * 2 + 1] = 10.0;
    }
    let map = GridMap::new(5, 5, 2, features, None).unwrap();
    assert!(model.bias() + 10.0 * model.weights()[1] < 0.0);
    let cost = model.grid_cost_map(&map);
    assert!(cost.iter().all(|&c| c >= floor));
    assert_eq!(cost[2 * 5 + 1], floor);
    let path = model.plan(&map, (2, 0), (2, 4)).unwrap();
    assert_eq!(path.cells, [(2, 0), (2, 1), (2, 2), (2, 3), (2, 4)]);
    // the file keeps the floor
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("m.json");
    model.write(&file).unwrap();
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.contains("\"cost_floor\""));
    assert_eq!(Model::read(&file).unwrap(), model);
}

#[test]
fn cost_floors_that_make_no_sense_are_refused() {
    let parse = |floor: &str, kind: &str| {
        let text = format!(
            r#"{{"format": "mmp-model/1", "kind": "{kind}", "feature_names": ["a"], "weights": [-1], "bias": 2, "cost_floor": {floor}}}"#
        );
        Model::parse(text.as_bytes(), "m.json".as_ref()).map(|_| ())
    };
    assert!(parse("0.5", "grid").is_ok());
    for (floor, kind, says) in [
        ("0", "grid", "cost_floor: 0 must be finite and > 0"),
        ("-1", "graph", "cost_floor: -1 must be finite and > 0"),
        (
            "0.5",
            "tabular",
            "cost_floor: applies to linear grid and graph models only",
        ),
    ] {
        let e = parse(floor, kind).unwrap_err().to_string();
        assert!(e.contains(says), "{e}");
    }
}

#[test]
fn a_checkpointed_signed_run_resumes_to_the_same_model() {
    let data = Dataset::Grid(dataset(1..3, 4));
    let config = signed(TrainConfig {
        learner: LearnerParams::Bundle(BundleOptions {
            lambda: Some(0.01),
            tolerance: 0.0,
            iterations: 30,
            ..Default::default()
        }),
        ..Default::default()
    });
    let whole = train(&data, &config, &mut Silent).unwrap().model;
    let dir = tempfile::tempdir().unwrap();
    let ck = dir.path().join("ck.json");
    let short = TrainConfig {
        learner: config.learner.with_iterations(12),
        ..config.clone()
    };
    Training::new(&data, &short)
        .checkpoints(Checkpointing::new(Some(&ck), 12, None).unwrap())
        .run(&mut Silent)
        .unwrap();
    let checkpoint = mmp::train::Checkpoint::read(&ck).unwrap();
    assert_eq!(checkpoint.signed_weights, Some(true));
    let resumed = train_from(&data, &config, Some(checkpoint.clone()), &mut Silent)
        .unwrap()
        .model;
    assert_eq!(resumed.theta(), whole.theta());
    // resuming it without signed weights is refused, naming the difference
    let plain = TrainConfig {
        signed_weights: Some(false),
        ..config
    };
    let e = train_from(&data, &plain, Some(checkpoint), &mut Silent).unwrap_err();
    assert!(e.to_string().contains("weights of either sign"), "{e}");
}

#[test]
fn signed_weights_are_refused_where_they_do_not_apply() {
    let tabular = mmp::train::read_dataset("examples/tabular.json".as_ref()).unwrap();
    let e = train(&tabular, &signed(TrainConfig::default()), &mut Silent).unwrap_err();
    assert!(
        matches!(&e, TrainError::Config { option, .. } if *option == "signed_weights"),
        "{e}"
    );
    assert!(e
        .to_string()
        .contains("tabular rewards already take weights of either sign"));
    let grid = Dataset::Grid(dataset(1..2, 2));
    let learch = TrainConfig {
        learner: LearnerParams::Learch(Default::default()),
        signed_weights: Some(true),
        ..Default::default()
    };
    let e = train(&grid, &learch, &mut Silent).unwrap_err().to_string();
    assert!(
        e.contains("signed_weights: applies to the linear learners, not algorithm learch"),
        "{e}"
    );
}

#[test]
fn graph_routes_take_signed_weights_too() {
    let (ds, test) = mmp::roads::RoadSynth {
        nodes: 64,
        routes: 6,
        test_routes: 6,
        seed: 3,
    }
    .generate()
    .unwrap();
    let data = Dataset::Graph(ds.clone());
    let qp = TrainConfig {
        learner: LearnerParams::Qp(QpOptions {
            lambda: Some(0.05),
            ..Default::default()
        }),
        ..Default::default()
    };
    let a = train(&data, &signed(bundle(0.05)), &mut Silent)
        .unwrap()
        .model;
    let b = train(&data, &signed(qp), &mut Silent).unwrap().model;
    assert!((a.objective - b.objective).abs() <= 1e-5 * a.objective.abs().max(1.0));
    assert_eq!(a.feature_names, ds.feature_names);
    let floor = match a.cost {
        CostModel::Linear { floor: Some(f), .. } => f,
        _ => panic!("no floor: {:?}", a.cost),
    };
    let k = Complements::of_graph(&ds);
    assert_eq!(a.training.signed_weights.as_deref(), Some(&k.upper[..]));
    for rec in &ds.graphs {
        for e in 0..rec.map.graph().n_edges() {
            let raw = rec.map.edge_cost(&a.theta(), e);
            assert!(raw >= floor - 1e-6 * floor, "edge {e}: {raw} < {floor}");
        }
    }
    let boxed = train(&data, &bundle(0.05), &mut Silent).unwrap().model;
    assert!(a.objective <= boxed.objective + 1e-6 * boxed.objective);
    // the model plans held-out routes under its floored costs
    let g = &test.graphs[0];
    let route = test.graphs[0].routes[0].clone();
    let (start, goal) = (
        g.map.graph().edge(route[0]).0,
        g.map.graph().edge(*route.last().unwrap()).1,
    );
    let planned = a.plan_route(&g.map, start, goal).unwrap();
    assert!(planned.cost.is_finite() && planned.cost > 0.0);
}

#[test]
fn cross_validation_chooses_the_signs_with_lambda_when_neither_is_given() {
    // 18 paths: λ is cross-validated, and the signs with it
    let data = Dataset::Grid(dataset(1..4, 6));
    let auto = train(&data, &TrainConfig::default(), &mut Silent).unwrap();
    let signs = auto.signs.expect("the signs were chosen");
    let fixed = |s: bool| {
        let c = TrainConfig {
            signed_weights: Some(s),
            ..Default::default()
        };
        train(&data, &c, &mut Silent).unwrap()
    };
    let (signed, boxed) = (fixed(true), fixed(false));
    // each score is that of the selection with those signs, and the lower one won: here
    // the signed one, on terrain whose true cost falls on tracks
    assert_eq!(signs.signed_score, signed.selection.unwrap().chosen().score);
    assert_eq!(
        signs.nonnegative_score,
        boxed.selection.unwrap().chosen().score
    );
    assert!(signs.signed && signs.signed_score < signs.nonnegative_score);
    // and the model is the one trained with those signs fixed
    assert_eq!(auto.model.theta(), signed.model.theta());
    assert_eq!(auto.model.lambda, signed.model.lambda);
    assert!(auto.model.training.sign_selection.is_some());
    assert!(signed.signs.is_none() && boxed.signs.is_none());
    // a given λ is not cross-validated, and neither are the signs: the box
    let given = train(&data, &bundle(1e-3), &mut Silent).unwrap();
    assert!(given.signs.is_none());
    assert!(matches!(
        given.model.cost,
        CostModel::Linear { floor: None, .. }
    ));
}

#[test]
fn coactive_learning_takes_signed_weights_and_reports_them_folded() {
    use mmp::nav::interactive::{coactive, CoactiveConfig};
    let ds = dataset(1..4, 6);
    let test = dataset(10..13, 6);
    let run = |signed_weights| {
        let c = CoactiveConfig {
            rounds: 150,
            window: 12,
            signed_weights,
            ..Default::default()
        };
        coactive(&ds, Some(&test), &c, &mut |_| mmp::learn::Control::Continue).unwrap()
    };
    let (signed, boxed) = (run(true), run(false));
    // the model is the last round's averaged iterate, folded onto the two features, with
    // its floor; the box's has none
    let last = signed.rounds.last().unwrap();
    assert_eq!(last.averaged, signed.model.theta());
    assert_eq!(last.averaged.len(), 3);
    assert!(matches!(
        signed.model.cost,
        CostModel::Linear { floor: Some(_), .. }
    ));
    assert!(matches!(
        boxed.model.cost,
        CostModel::Linear { floor: None, .. }
    ));
    // tracks learned as a bonus, and the held-out plans better for it
    assert!(
        signed.model.weights()[1] < 0.0,
        "{:?}",
        signed.model.weights()
    );
    let (s, b) = (
        last.held_out.unwrap(),
        boxed.rounds.last().unwrap().held_out.unwrap(),
    );
    assert!(s < b, "held out: signed {s}, box {b}");
    assert_eq!(s, held_out_ratio(&signed.model, &test));
}

#[test]
fn signed_weights_must_win_by_more_than_one_standard_error_of_the_folds() {
    use mmp::select::Trial;
    use mmp::train::SignSelection;
    let trial = |folds: &[f64]| Trial {
        lambda: 0.01,
        loss_scale: 1.0,
        score: folds.iter().sum::<f64>() / folds.len() as f64,
        fold_scores: folds.to_vec(),
    };
    let boxed = trial(&[0.3, 0.2, 0.4, 0.1, 0.2]);
    for (signed, chosen) in [
        // better on every fold by the same amount: no spread, chosen
        (vec![0.2, 0.1, 0.3, 0.0, 0.1], true),
        // better on one fold alone: mean δ/5 = its standard error exactly, not more
        (vec![0.3, 0.2, 0.4, 0.0, 0.2], false),
        // better on average, but by less than the folds' spread
        (vec![0.1, 0.3, 0.2, 0.2, 0.25], false),
        // worse
        (vec![0.4, 0.3, 0.5, 0.2, 0.3], false),
    ] {
        let s = SignSelection::of(&boxed, &trial(&signed));
        assert_eq!(s.signed, chosen, "{signed:?}: {s:?}");
        assert_eq!(s.nonnegative_score, boxed.score);
    }
}
