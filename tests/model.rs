//! The typed model: a LEARCH model and a linear model survive a write and a read unchanged,
//! the file keeps DESIGN §3's flat fields, and a file whose LEARCH part disagrees with its
//! weights is refused naming the field.

use mmp::learn::Silent;
use mmp::model::{CostModel, Model};
use mmp::train::{read_dataset, train, Algorithm, TrainConfig};

fn trained(algorithm: Algorithm, iterations: usize) -> Model {
    let data = read_dataset("examples/nav/train/manifest.json".as_ref()).unwrap();
    let config = TrainConfig {
        learner: mmp::train::FlatOptions {
            algorithm: Some(algorithm),
            iterations: Some(iterations),
            ..Default::default()
        }
        .learner()
        .unwrap(),
        ..Default::default()
    };
    train(&data, &config, &mut Silent).unwrap().model
}

fn round_trip(m: &Model) -> (Model, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.json");
    m.write(&p).unwrap();
    let raw: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
    (Model::read(&p).unwrap(), raw)
}

#[test]
fn learch_model_round_trips_with_flat_fields() {
    let m = trained(Algorithm::Learch, 3);
    let CostModel::Learch(l) = &m.cost else {
        panic!("LEARCH trained a {:?}", m.cost)
    };
    assert_eq!(l.trees.len(), 3);
    let (back, raw) = round_trip(&m);
    assert_eq!(back, m);
    // DESIGN §3: bias and weights at the top, the trees beside them
    assert_eq!(raw["bias"].as_f64().unwrap(), m.bias());
    assert_eq!(
        raw["weights"].as_array().unwrap().len(),
        m.feature_names.len()
    );
    assert_eq!(raw["learch"]["trees"].as_array().unwrap().len(), 3);
    assert_eq!(raw["learch"]["theta"][0].as_f64().unwrap(), m.bias());
}

#[test]
fn linear_model_round_trips_without_learch_field() {
    let m = trained(Algorithm::Bundle, 20);
    assert!(matches!(m.cost, CostModel::Linear { .. }));
    let (back, raw) = round_trip(&m);
    assert_eq!(back, m);
    assert!(raw.get("learch").is_none());
}

#[test]
fn learch_part_disagreeing_with_weights_is_refused() {
    let m = trained(Algorithm::Learch, 1);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.json");
    m.write(&p).unwrap();
    let mut raw: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
    raw["learch"]["theta"].as_array_mut().unwrap().pop();
    std::fs::write(&p, serde_json::to_vec(&raw).unwrap()).unwrap();
    let e = Model::read(&p).unwrap_err().to_string();
    assert!(e.contains("learch.theta") && e.contains("m.json"), "{e}");
}

/// DESIGN §3's minimum: `format`, `feature_names`, `weights` and `bias`. Such a file loads
/// (algorithm "untrained", λ and objective unknown, 0 iterations), plans, and is written
/// back without the fields it never had; `mmp eval` scores it like the trained model with
/// the same weights.
#[test]
fn a_hand_written_model_of_the_four_fields_loads_plans_and_evaluates() {
    let dir = tempfile::tempdir().unwrap();
    let trained = trained(Algorithm::Bundle, 30);
    let minimal = serde_json::json!({
        "format": "mmp-model/1",
        "feature_names": trained.feature_names,
        "weights": trained.weights(),
        "bias": trained.bias(),
    });
    let p = dir.path().join("hand.json");
    std::fs::write(&p, serde_json::to_vec(&minimal).unwrap()).unwrap();
    let m = Model::read(&p).unwrap();
    assert_eq!(m.algorithm, mmp::model::Origin::Untrained);
    assert_eq!(m.algorithm.name(), mmp::model::UNTRAINED);
    assert!(m.lambda.is_nan() && m.objective.is_nan() && m.iterations == 0);
    assert_eq!((m.weights(), m.bias()), (trained.weights(), trained.bias()));
    let (back, raw) = round_trip(&m);
    assert_eq!(back.weights(), m.weights());
    for absent in ["lambda", "objective"] {
        assert!(raw.get(absent).is_none(), "{absent} written: {raw}");
    }
    // the CLI evaluates it exactly as the trained model
    let t = dir.path().join("trained.json");
    trained.write(&t).unwrap();
    let eval = |model: &std::path::Path| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_mmp"))
            .args(["eval", "--model"])
            .arg(model)
            .args(["examples/nav/test/manifest.json", "--json"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    assert_eq!(eval(&p), eval(&t));
}

/// Model files written before the report was typed (December 2026, one per learner and
/// data kind, in `tests/data/models_2026_12/`) load with every `training` key typed (none
/// left over in `other`), and are written back with the same report, less the `null`s.
#[test]
fn models_written_before_the_typed_report_load_typed_and_round_trip() {
    fn without_nulls(v: &serde_json::Value) -> serde_json::Value {
        match v {
            serde_json::Value::Object(m) => m
                .iter()
                .filter(|(_, x)| !x.is_null())
                .map(|(k, x)| (k.clone(), without_nulls(x)))
                .collect::<serde_json::Map<_, _>>()
                .into(),
            serde_json::Value::Array(a) => a.iter().map(without_nulls).collect(),
            x => x.clone(),
        }
    }
    let mut seen = 0;
    for entry in std::fs::read_dir("tests/data/models_2026_12").unwrap() {
        let path = entry.unwrap().path();
        let m = Model::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            m.training.other.is_empty(),
            "{}: untyped {:?}",
            path.display(),
            m.training.other.keys()
        );
        let before: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        let (back, raw) = round_trip(&m);
        assert_eq!(back, m, "{}", path.display());
        // latent rounds keep their objective even when it is not finite (null there)
        let (b, r) = (
            without_nulls(&before["training"]),
            without_nulls(&raw["training"]),
        );
        assert_eq!(b, r, "{}", path.display());
        seen += 1;
    }
    assert!(seen >= 9, "{seen} files");
}

/// A model's `algorithm` is typed: a learner, DAgger around one, coactive learning, a
/// hand-written model; a name from another version is kept as it is and written back.
#[test]
fn the_origin_of_a_model_is_typed_and_unknown_names_survive() {
    use mmp::model::Origin;
    use mmp::train::Algorithm;
    for (name, origin) in [
        ("bundle", Origin::Learner(Algorithm::Bundle)),
        ("maxent", Origin::Learner(Algorithm::MaxEnt)),
        ("dagger+qp", Origin::Dagger(Algorithm::Qp)),
        ("coactive", Origin::Coactive),
        ("untrained", Origin::Untrained),
        ("gpirl", Origin::Other("gpirl".into())),
        ("dagger+sgd", Origin::Other("dagger+sgd".into())),
    ] {
        assert_eq!(Origin::parse(name), origin);
        assert_eq!(origin.name(), name);
        let json = serde_json::to_value(&origin).unwrap();
        assert_eq!(json, name);
        assert_eq!(serde_json::from_value::<Origin>(json).unwrap(), origin);
    }
    let dagger = Model::read("tests/data/models_2026_12/dagger.json".as_ref()).unwrap();
    assert_eq!(dagger.algorithm, Origin::Dagger(Algorithm::Bundle));
    let coactive = Model::read("tests/data/models_2026_12/coactive.json".as_ref()).unwrap();
    assert_eq!(coactive.algorithm, Origin::Coactive);
    assert_eq!(
        trained(Algorithm::Learch, 2).algorithm.learner(),
        Some(Algorithm::Learch)
    );
}

/// `Model::plan` (a linear model's costs written row by row into the search, no cost map)
/// plans the path `plan_with_costs` plans on the model's cost map, cell for cell and cost
/// bit for bit, on maps with blocked cells and on both kinds of search (costs spanning a
/// factor 10: the bucketed Dijkstra; near-uniform costs: A*); each row `cost_row_into`
/// writes is that row of `cost_map`; LEARCH models plan as on their cost map too.
#[test]
fn planning_row_by_row_equals_planning_on_the_cost_map() {
    use mmp::learn::GridMap;
    let (h, w, d) = (37, 53, 3);
    let mut rng = mmp::rng::Rng(7);
    let feats: Vec<f32> = (0..h * w * d).map(|_| rng.uniform() as f32).collect();
    let blocked: Vec<bool> = (0..h * w).map(|_| rng.uniform() < 0.15).collect();
    let map = GridMap::new(h, w, d, feats, Some(blocked.clone())).unwrap();
    for (weights, bias) in [([9.0, 0.5, 2.0], 1.0), ([0.1, 0.05, 0.2], 1.0)] {
        let m = Model::parse(
            serde_json::to_vec(&serde_json::json!({
                "format": "mmp-model/1", "feature_names": ["a", "b", "c"],
                "weights": weights, "bias": bias,
            }))
            .unwrap()
            .as_slice(),
            "m.json".as_ref(),
        )
        .unwrap();
        let theta = m.theta();
        let full = map.cost_map(&theta);
        let mut row = vec![0.0; w];
        for r in 0..h {
            map.cost_row_into(&theta, r, &mut row);
            assert!(row
                .iter()
                .zip(&full[r * w..(r + 1) * w])
                .all(|(a, b)| a.to_bits() == b.to_bits()));
        }
        let open: Vec<usize> = (0..h * w).filter(|&x| !blocked[x]).collect();
        let mut compared = 0;
        for k in 0..12 {
            let (s, t) = (
                open[(k * 97) % open.len()],
                open[(k * 389 + 5) % open.len()],
            );
            let (start, goal) = ((s / w, s % w), (t / w, t % w));
            match (
                m.plan(&map, start, goal),
                m.plan_with_costs(&map, start, goal),
            ) {
                (Ok(a), Ok((b, cost))) => {
                    assert_eq!(a.cells, b.cells);
                    assert_eq!(a.cost.to_bits(), b.cost.to_bits());
                    assert_eq!(cost, full);
                    compared += 1;
                }
                (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
                (a, b) => panic!("plan {a:?} vs plan_with_costs {b:?}"),
            }
        }
        assert!(compared >= 8, "only {compared} reachable queries");
    }
    let learch = trained(Algorithm::Learch, 3);
    let map = mmp::io::grid::read_map(
        "examples/nav/train/map0.npy".as_ref(),
        Some("examples/nav/train/map0_blocked.npy".as_ref()),
        None,
    )
    .unwrap();
    let open: Vec<usize> = (0..map.rows() * map.cols())
        .filter(|&x| !map.is_blocked(x))
        .collect();
    let cell = |x: usize| (x / map.cols(), x % map.cols());
    let (start, goal) = (cell(open[0]), cell(*open.last().unwrap()));
    let (a, (b, _)) = (
        learch.plan(&map, start, goal).unwrap(),
        learch.plan_with_costs(&map, start, goal).unwrap(),
    );
    assert_eq!((a.cells, a.cost.to_bits()), (b.cells, b.cost.to_bits()));
}
