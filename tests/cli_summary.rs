//! What `mmp train` prints stays readable on many examples and features: up to
//! `SUMMARY_ROWS` examples one line each, beyond that their mean and the worst ones (which
//! match the model file's per-example agreement); up to `SUMMARY_FEATURES` weights all,
//! beyond that the largest in magnitude.

use mmp::train::summary::{SUMMARY_FEATURES, SUMMARY_ROWS};

mod common;

/// Everything `mmp` printed, stdout then stderr.
fn mmp(args: &[&str]) -> String {
    let (out, err) = common::mmp_ok(args);
    out + &err
}

/// Generates a tabular dataset of `examples` examples with `dim` features at `data`,
/// trains on it into `model` and returns what `mmp train` printed.
fn gen_and_train(data: &str, model: &str, examples: usize, dim: usize) -> String {
    let (examples, dim) = (examples.to_string(), dim.to_string());
    mmp(&[
        "gen",
        "tabular",
        "--out",
        data,
        "--examples",
        &examples,
        "--dim",
        &dim,
        "--size",
        "4",
    ]);
    mmp(&[
        "train",
        data,
        "-o",
        model,
        "--lambda",
        "0.01",
        "--iterations",
        "30",
    ])
}

#[test]
fn many_examples_and_features_are_summarised() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("tab.json");
    let model = dir.path().join("m.json");
    let (d, m) = (data.to_str().unwrap(), model.to_str().unwrap());
    let examples = 3 * SUMMARY_ROWS;
    let dim = SUMMARY_FEATURES + 6;
    let out = gen_and_train(d, m, examples, dim);
    let per_example: Vec<&str> = out.lines().filter(|l| l.contains("example ")).collect();
    assert_eq!(per_example.len(), SUMMARY_ROWS, "{out}");
    // the worst ones, worst first, as the model file has them
    let file: serde_json::Value = serde_json::from_slice(&std::fs::read(&model).unwrap()).unwrap();
    let gaps = file["training"]["expert_policy_gap"].as_array().unwrap();
    assert_eq!(gaps.len(), examples);
    let mut agreement: Vec<(f64, usize)> = gaps
        .iter()
        .enumerate()
        .map(|(i, g)| (g["agreement"].as_f64().unwrap(), i))
        .collect();
    // the mean in example order, as the summary sums it
    let mean = agreement.iter().map(|a| a.0).sum::<f64>() / examples as f64;
    agreement.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    for (line, (_, i)) in per_example.iter().zip(&agreement) {
        assert!(
            line.trim_start().starts_with(&format!("example {i}:")),
            "{line} vs {i}"
        );
    }
    assert!(out.contains(&format!("{examples} examples: demonstrated actions optimal under the learned reward: {:.1}% on average", 100.0 * mean)), "{out}");
    // weights: the largest in magnitude only
    assert!(
        out.contains(&format!(
            "{dim} weights; the {SUMMARY_ROWS} largest in magnitude"
        )),
        "{out}"
    );
    let weights: Vec<f64> = file["weights"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_f64().unwrap())
        .collect();
    let largest = weights.iter().fold(0.0f64, |a, w| a.max(w.abs()));
    assert!(
        out.contains(&format!(
            "{:.4}",
            weights.iter().find(|w| w.abs() == largest).unwrap()
        )),
        "{out}"
    );
    // and few examples are listed one by one
    let out = gen_and_train(d, m, 2, 3);
    assert_eq!(
        out.lines().filter(|l| l.starts_with("example ")).count(),
        2,
        "{out}"
    );
}

/// `--signed-weights` says so, with the cost floor the model file carries, and the
/// model plans (`mmp eval`) through its floor.
#[test]
fn signed_weights_print_and_store_the_cost_floor() {
    let d = common::cli::tmp();
    let model = d.path().join("m.json");
    let m = model.to_str().unwrap();
    let grid = "examples/nav/train/manifest.json";
    let printed = mmp(&[
        "train",
        grid,
        "--signed-weights",
        "--lambda",
        "0.01",
        "-o",
        m,
    ]);
    let file = common::cli::json(&model);
    let floor = file["cost_floor"].as_f64().expect("a cost floor");
    assert!(floor >= 1.01 - 1e-9, "{floor}");
    assert_eq!(
        file["training"]["signed_weights"].as_array().unwrap().len(),
        file["weights"].as_array().unwrap().len()
    );
    assert!(
        printed.contains(&format!(
            "weights of either sign: cost = max({floor:.4}, bias + w·φ)"
        )),
        "{printed}"
    );
    let eval = mmp(&["eval", "examples/nav/test/manifest.json", "--model", m]);
    assert!(eval.contains("cost ratio"), "{eval}");
}
