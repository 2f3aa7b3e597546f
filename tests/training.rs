//! The run builder every front end uses (`train::Training` with `train::Checkpointing`):
//! without options it is `train`; with checkpoints it writes them and a run resumed from one
//! equals the uninterrupted run; what cannot be checkpointed is refused before any work.

use mmp::learn::Silent;
use mmp::nav::{generate_split, NavSynth};
use mmp::train::{
    read_dataset, train, Algorithm, Checkpoint, Checkpointing, Dataset, TrainConfig, TrainError,
    Training,
};

fn config(iterations: usize) -> TrainConfig {
    TrainConfig {
        learner: mmp::train::FlatOptions {
            algorithm: Some(Algorithm::Subgradient),
            lambda: Some(0.01),
            iterations: Some(iterations),
            tolerance: Some(0.0),
            ..Default::default()
        }
        .learner()
        .unwrap(),
        ..Default::default()
    }
}

#[test]
fn training_is_train_and_checkpoints_resume_exactly() {
    let data = read_dataset("examples/nav/train/manifest.json".as_ref()).unwrap();
    let plain = train(&data, &config(12), &mut Silent).unwrap().model;
    let built = Training::new(&data, &config(12))
        .run(&mut Silent)
        .unwrap()
        .model;
    assert_eq!(built.theta(), plain.theta());
    assert_eq!(built.objective.to_bits(), plain.objective.to_bits());

    let dir = tempfile::tempdir().unwrap();
    let ck = dir.path().join("run.ckpt");
    let checkpoints = Checkpointing::new(Some(&ck), 4, None).unwrap();
    let first = Training::new(&data, &config(8))
        .checkpoints(checkpoints)
        .label("examples/nav/train/manifest.json")
        .run(&mut Silent)
        .unwrap();
    assert_eq!(first.model.iterations, 8);
    let resume = Checkpoint::read(&ck).unwrap();
    let checkpoints = Checkpointing::new(None, 4, Some(resume)).unwrap();
    assert!(checkpoints.resume().is_some());
    let resumed = Training::new(&data, &config(12))
        .checkpoints(checkpoints)
        .run(&mut Silent)
        .unwrap()
        .model;
    assert_eq!(resumed.theta(), plain.theta());
    assert_eq!(resumed.objective.to_bits(), plain.objective.to_bits());
}

#[test]
fn graph_checkpoints_resume_exactly() {
    let (g, _) = mmp::roads::RoadSynth {
        nodes: 400,
        routes: 8,
        test_routes: 1,
        seed: 2,
    }
    .generate()
    .unwrap();
    let data = Dataset::Graph(g);
    // the subgradient method runs its whole budget: a checkpoint mid-run, then the rest
    let plain = train(&data, &config(40), &mut Silent).unwrap().model;
    let dir = tempfile::tempdir().unwrap();
    let ck = dir.path().join("graph.ckpt");
    Training::new(&data, &config(20))
        .checkpoints(Checkpointing::new(Some(&ck), 5, None).unwrap())
        .label("roads")
        .run(&mut Silent)
        .unwrap();
    let resume = Checkpoint::read(&ck).unwrap();
    let resumed = Training::new(&data, &config(40))
        .checkpoints(Checkpointing::new(None, 5, Some(resume)).unwrap())
        .run(&mut Silent)
        .unwrap()
        .model;
    assert_eq!(resumed.theta(), plain.theta());
    assert_eq!(resumed.objective.to_bits(), plain.objective.to_bits());
    assert_eq!(resumed.kind, mmp::model::ModelKind::Graph);
}

#[test]
fn what_cannot_be_checkpointed_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let ck = dir.path().join("run.ckpt");
    match Checkpointing::new(Some(&ck), 0, None) {
        Err(TrainError::Config { option, .. }) => assert_eq!(option, "checkpoint_every"),
        other => panic!("{other:?}"),
    }
    let unwritable = dir.path().join("no/such/dir/run.ckpt");
    assert!(matches!(
        Checkpointing::new(Some(&unwritable), 5, None),
        Err(TrainError::Io(_))
    ));
    // waypoint demonstrations are completed anew each round: no checkpoints
    let (full, _) = generate_split(
        &NavSynth {
            size: 32,
            maps: 1,
            paths: 2,
            seed: 4,
            ..Default::default()
        },
        1,
    )
    .unwrap();
    let sparse = Dataset::Grid(full.sparsified(8));
    let checkpoints = Checkpointing::new(Some(&ck), 2, None).unwrap();
    match Training::new(&sparse, &TrainConfig::default())
        .checkpoints(checkpoints)
        .run(&mut Silent)
    {
        Err(TrainError::Config { option, message }) => {
            assert_eq!(option, "checkpoint");
            assert!(message.contains("waypoint"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    assert!(!ck.exists(), "nothing is written");
}

/// Checkpoints written before checkpoints were typed (`tests/data/checkpoints_2026_12`,
/// see its README) resume to the model of the uninterrupted run, weights bit for bit.
#[test]
fn checkpoints_written_before_load_and_resume_to_the_uninterrupted_model() {
    let dir = "tests/data/checkpoints_2026_12";
    for (data, checkpoint, config) in [
        (
            "examples/tabular.json",
            "subgradient_tabular",
            TrainConfig {
                learner: mmp::train::FlatOptions {
                    algorithm: Some(Algorithm::Subgradient),
                    lambda: Some(0.1),
                    iterations: Some(40),
                    ..Default::default()
                }
                .learner()
                .unwrap(),
                ..Default::default()
            },
        ),
        (
            "examples/nav/train/manifest.json",
            "bundle_grid",
            TrainConfig {
                learner: mmp::train::FlatOptions {
                    algorithm: Some(Algorithm::Bundle),
                    lambda: Some(0.01),
                    iterations: Some(200),
                    ..Default::default()
                }
                .learner()
                .unwrap(),
                ..Default::default()
            },
        ),
    ] {
        let data = read_dataset(data.as_ref()).unwrap();
        let ck = Checkpoint::read(format!("{dir}/{checkpoint}.json").as_ref()).unwrap();
        let resumed = Training::new(&data, &config)
            .checkpoints(Checkpointing::new(None, 10, Some(ck)).unwrap())
            .run(&mut Silent)
            .unwrap()
            .model;
        let reference =
            mmp::model::Model::read(format!("{dir}/{checkpoint}.model.json").as_ref()).unwrap();
        assert_eq!(resumed.theta(), reference.theta(), "{checkpoint}");
        assert_eq!(resumed.iterations, reference.iterations, "{checkpoint}");
        assert_eq!(
            resumed.objective.to_bits(),
            reference.objective.to_bits(),
            "{checkpoint}"
        );
    }
}
