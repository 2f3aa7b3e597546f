//! What `mmp train` prints stays readable on many examples and features: up to
//! `SUMMARY_ROWS` examples one line each, beyond that their mean and the worst ones (which
//! match the model file's per-example agreement); up to `SUMMARY_FEATURES` weights all,
//! beyond that the largest in magnitude.

use mmp::train::summary::{SUMMARY_FEATURES, SUMMARY_ROWS};
use std::process::Command;

fn mmp(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_mmp"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap() + &String::from_utf8(o.stderr).unwrap()
}

#[test]
fn many_examples_and_features_are_summarised() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("tab.json");
    let model = dir.path().join("m.json");
    let (d, m) = (data.to_str().unwrap(), model.to_str().unwrap());
    let examples = 3 * SUMMARY_ROWS;
    let dim = SUMMARY_FEATURES + 6;
    mmp(&[
        "gen",
        "tabular",
        "--out",
        d,
        "--examples",
        &examples.to_string(),
        "--dim",
        &dim.to_string(),
        "--size",
        "4",
    ]);
    let out = mmp(&[
        "train",
        d,
        "-o",
        m,
        "--lambda",
        "0.01",
        "--iterations",
        "30",
    ]);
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
    mmp(&[
        "gen",
        "tabular",
        "--out",
        d,
        "--examples",
        "2",
        "--dim",
        "3",
        "--size",
        "4",
    ]);
    let out = mmp(&[
        "train",
        d,
        "-o",
        m,
        "--lambda",
        "0.01",
        "--iterations",
        "30",
    ]);
    assert_eq!(
        out.lines().filter(|l| l.starts_with("example ")).count(),
        2,
        "{out}"
    );
}
