//! The typed model: a LEARCH model and a linear model survive a write and a read unchanged,
//! the file keeps DESIGN §3's flat fields, and a file whose LEARCH part disagrees with its
//! weights is refused naming the field.

use mmp::learn::Silent;
use mmp::model::{CostModel, Model};
use mmp::train::{read_dataset, train, Algorithm, TrainConfig};

fn trained(algorithm: Algorithm, iterations: usize) -> Model {
    let data = read_dataset("examples/nav/train/manifest.json".as_ref()).unwrap();
    let config = TrainConfig {
        algorithm,
        iterations,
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
