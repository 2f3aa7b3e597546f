//! `mmp train`, `plan` and `eval` end to end: every learner on the shipped datasets of each
//! format, the command's model equal to the library's, planning and evaluation, selection
//! and horizons, LEARCH models and a minimal hand-written model.

mod common;

use common::cli::*;
use mmp::train::read_dataset;
use std::path::Path;

#[test]
fn train_both_algorithms_on_the_shipped_tabular_dataset() {
    let d = tmp();
    let (sg, qp) = (d.path().join("sg.json"), d.path().join("qp.json"));
    ok(&[
        "train",
        "examples/tabular.json",
        "-o",
        s(&sg),
        "--algo",
        "subgradient",
        "--lambda",
        "1",
        "--iterations",
        "3000",
        "--tolerance",
        "0",
        "-q",
    ]);
    ok(&[
        "train",
        "examples/tabular.json",
        "-o",
        s(&qp),
        "--lambda",
        "1",
        "--algo",
        "qp",
        "-q",
    ]);
    let (a, b) = (json(&sg), json(&qp));
    assert_eq!(a["format"], "mmp-model/1");
    assert_eq!(a["kind"], "tabular");
    let (oa, ob) = (
        a["objective"].as_f64().unwrap(),
        b["objective"].as_f64().unwrap(),
    );
    assert!((oa - ob).abs() / ob < 1e-4, "{oa} vs {ob}");
    assert_eq!(a["iterations"], 3000);
    assert_eq!(a["lambda"], 1.0);
    assert!(a["training"]["expert_policy_gap"].as_array().unwrap().len() == 3);
    // online mode and a log file
    let log = d.path().join("log.jsonl");
    ok(&[
        "train",
        "examples/tabular.json",
        "-o",
        s(&sg),
        "--algo",
        "subgradient",
        "--mode",
        "online",
        "--iterations",
        "20",
        "--log",
        s(&log),
        "-q",
    ]);
    let lines = std::fs::read_to_string(&log).unwrap();
    assert_eq!(lines.lines().count(), 20);
    let first: serde_json::Value = serde_json::from_str(lines.lines().next().unwrap()).unwrap();
    assert!(first["objective"].is_number() && first["iteration"] == 1);
}

#[test]
fn train_plan_and_eval_on_the_shipped_grid_dataset() {
    let d = tmp();
    let (sg, qp) = (d.path().join("sg.json"), d.path().join("qp.json"));
    let train = "examples/nav/train/manifest.json";
    ok(&[
        "train",
        train,
        "-o",
        s(&sg),
        "--algo",
        "subgradient",
        "--iterations",
        "3000",
        "--tolerance",
        "0",
        "-q",
    ]);
    ok(&["train", train, "-o", s(&qp), "--algo", "qp", "-q"]);
    let (a, b) = (json(&sg), json(&qp));
    assert_eq!(a["kind"], "grid");
    let (oa, ob) = (
        a["objective"].as_f64().unwrap(),
        b["objective"].as_f64().unwrap(),
    );
    assert!((oa - ob).abs() / ob < 1e-3, "{oa} vs {ob}");
    assert!(
        a["bias"].as_f64().unwrap() >= 1.01 - 1e-9,
        "positivity: bias ≥ ℓ + ε"
    );
    assert!(a["weights"]
        .as_array()
        .unwrap()
        .iter()
        .all(|w| w.as_f64().unwrap() >= 0.0));
    // eval
    let e: serde_json::Value = serde_json::from_str(&ok(&[
        "eval",
        "--model",
        s(&sg),
        "examples/nav/test/manifest.json",
        "--json",
    ]))
    .unwrap();
    let r = e["mean"]["mean_cost_ratio"].as_f64().unwrap();
    assert!(
        r >= 0.999,
        "an optimal expert cannot be beaten under its own cost: {r}"
    );
    assert_eq!(e["paths"].as_array().unwrap().len(), 3);
    let table = ok(&["eval", "--model", s(&sg), "examples/nav/test/manifest.json"]);
    assert!(table.contains("mean over 3 paths"));
    // plan, with a picture, between the endpoints of the held-out expert path (free cells)
    let manifest = json(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples/nav/test/manifest.json")
            .as_path(),
    );
    let path = manifest["maps"][0]["paths"][0].as_array().unwrap().clone();
    let cell = |v: &serde_json::Value| format!("{},{}", v[0], v[1]);
    let (start, goal) = (cell(&path[0]), cell(path.last().unwrap()));
    let png = d.path().join("p.png");
    let p: serde_json::Value = serde_json::from_str(&ok(&[
        "plan",
        "--model",
        s(&sg),
        "--features",
        "examples/nav/test/map0.npy",
        "--blocked",
        "examples/nav/test/map0_blocked.npy",
        "--start",
        &start,
        "--goal",
        &goal,
        "--png",
        s(&png),
    ]))
    .unwrap();
    assert_eq!(p["path"][0], path[0]);
    assert_eq!(p["path"].as_array().unwrap().last(), path.last());
    check_planned_cost(&sg, &p);
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
}

#[test]
fn learch_models_train_plan_and_evaluate() {
    let d = tmp();
    let m = d.path().join("l.json");
    ok(&[
        "train",
        "examples/nav/train/manifest.json",
        "-o",
        s(&m),
        "--algo",
        "learch",
        "--iterations",
        "30",
        "-q",
    ]);
    let j = json(&m);
    assert_eq!(j["algorithm"], "learch");
    assert!(!j["learch"]["trees"].as_array().unwrap().is_empty());
    let e: serde_json::Value = serde_json::from_str(&ok(&[
        "eval",
        "--model",
        s(&m),
        "examples/nav/test/manifest.json",
        "--json",
    ]))
    .unwrap();
    assert!(e["mean"]["mean_cost_ratio"].as_f64().unwrap() >= 0.999);
    // a corrupted tree is refused on load
    let mut bad = j.clone();
    bad["learch"]["trees"][0]["nodes"][0] =
        serde_json::json!({"feature": 99, "threshold": 0.5, "left": 1, "right": 2});
    let p = d.path().join("bad.json");
    std::fs::write(&p, bad.to_string()).unwrap();
    assert!(
        fails(&["eval", "--model", s(&p), "examples/nav/test/manifest.json"]).contains("learch")
    );
    // LEARCH on tabular data: reward −exp(log-cost), stored with its trees
    let tl = d.path().join("tl.json");
    ok(&[
        "train",
        "examples/tabular.json",
        "-o",
        s(&tl),
        "--algo",
        "learch",
        "--iterations",
        "20",
        "-q",
    ]);
    let j = json(&tl);
    assert_eq!(j["kind"], "tabular");
    assert!(!j["learch"]["trees"].as_array().unwrap().is_empty());
    assert!(
        j["training"]["expert_policy_gap"][0]["agreement"]
            .as_f64()
            .unwrap()
            > 0.3
    );
    // MaxEnt on grid data: positive costs that plan and evaluate
    let gm = d.path().join("gm.json");
    ok(&[
        "train",
        "examples/nav/train/manifest.json",
        "-o",
        s(&gm),
        "--algo",
        "maxent",
        "-q",
    ]);
    let j = json(&gm);
    assert_eq!(j["algorithm"], "maxent");
    assert!(j["bias"].as_f64().unwrap() > 0.0);
    let e: serde_json::Value = serde_json::from_str(&ok(&[
        "eval",
        "--model",
        s(&gm),
        "examples/nav/test/manifest.json",
        "--json",
    ]))
    .unwrap();
    assert!(e["mean"]["mean_cost_ratio"].as_f64().unwrap() >= 0.999);
    let err = fails(&[
        "train",
        "examples/nav/train/manifest.json",
        "-o",
        s(&gm),
        "--algo",
        "maxent",
        "--horizon",
        "3",
    ]);
    assert!(err.contains("horizon"), "{err}");
    // the projection method is for tabular data
    assert!(fails(&[
        "train",
        "examples/nav/train/manifest.json",
        "-o",
        s(&gm),
        "--algo",
        "projection"
    ])
    .contains("tabular"));
    let me = d.path().join("me.json");
    ok(&[
        "train",
        "examples/tabular.json",
        "-o",
        s(&me),
        "--algo",
        "maxent",
        "-q",
    ]);
    // the command's model is the library's, weight for weight
    let tabular = read_dataset("examples/tabular.json".as_ref()).unwrap();
    let lib = |algorithm, iterations, tolerance: Option<f64>| {
        mmp::train::train(
            &tabular,
            &mmp::train::TrainConfig {
                learner: mmp::train::FlatOptions {
                    algorithm: Some(algorithm),
                    iterations: Some(iterations),
                    tolerance,
                    ..Default::default()
                }
                .learner()
                .unwrap(),
                ..Default::default()
            },
            &mut mmp::learn::Silent,
        )
        .unwrap()
        .model
    };
    let maxent = lib(mmp::train::Algorithm::MaxEnt, 500, None);
    assert_eq!(json(&me)["algorithm"], "maxent");
    assert_eq!(json(&me)["weights"], serde_json::json!(maxent.weights()));
    ok(&[
        "train",
        "examples/tabular.json",
        "-o",
        s(&me),
        "--algo",
        "projection",
        "--tolerance",
        "0.01",
        "--iterations",
        "40",
        "-q",
    ]);
    let projection = lib(mmp::train::Algorithm::Projection, 40, Some(0.01));
    let mixture: Vec<f64> = json(&me)["training"]["mixture"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_f64().unwrap())
        .collect();
    assert!((mixture.iter().sum::<f64>() - 1.0).abs() < 1e-6 && mixture.iter().all(|&m| m >= 0.0));
    assert_eq!(
        json(&me)["weights"],
        serde_json::json!(projection.weights())
    );
    assert_eq!(
        json(&me)["training"]["mixture"],
        serde_json::json!(projection.training.mixture)
    );
}

#[test]
fn select_and_horizon_from_the_command_line() {
    let d = tmp();
    let data = d.path().join("ow.json");
    ok(&[
        "gen",
        "objectworld",
        "--out",
        s(&data),
        "--size",
        "8",
        "--demos",
        "6",
        "--demo-len",
        "6",
    ]);
    // without --horizon the truncated demonstrations are pointed out
    let m = d.path().join("m.json");
    let o = mmp(&["train", s(&data), "-o", s(&m)]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning") && err.contains("--horizon 6"),
        "{err}"
    );
    // with it: the selection table, then the final model with the chosen λ
    let out = ok(&["train", s(&data), "-o", s(&m), "--horizon", "6", "--select"]);
    assert!(
        out.contains("cross-validation") && out.contains("← chosen"),
        "{out}"
    );
    let j = json(&m);
    assert_eq!(j["algorithm"], "bundle");
    assert_eq!(j["training"]["horizon"], 6);
    let sel = &j["training"]["selection"];
    let best = sel["best"].as_u64().unwrap() as usize;
    assert_eq!(j["lambda"], sel["trials"][best]["lambda"]);
    assert!(j["training"]["relative_gap"].as_f64().unwrap() <= 1e-6);
}

/// A model file with only the fields DESIGN §3 lists, written by hand with bias 0, plans;
/// one whose costs are not positive on the map is refused by the planner, with the cell.
#[test]
fn a_minimal_hand_written_model_plans() {
    let d = tmp();
    let names = r#"["road","trees","water","grass","slope","near_road","near_trees","near_water"]"#;
    let model = |w: &str| {
        format!(
            r#"{{"format": "mmp-model/1", "feature_names": {names}, "weights": {w}, "bias": 0, "algorithm": "by hand", "lambda": 0, "objective": 0, "iterations": 0}}"#
        )
    };
    let good = write(d.path(), "good.json", &model("[1,1,1,1,1,1,1,1]"));
    let out = ok(&[
        "plan",
        "--model",
        s(&good),
        "--features",
        "examples/nav/test/map0.npy",
        "--blocked",
        "examples/nav/test/map0_blocked.npy",
        "--start",
        "27,7",
        "--goal",
        "9,9",
    ]);
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["path"][0], serde_json::json!([27, 7]));
    // unit weights, bias 0: each cell costs the sum of its features
    check_planned_cost(&good, &j);
    let zero = write(d.path(), "zero.json", &model("[0,0,0,0,0,0,0,0]"));
    let err = fails(&[
        "plan",
        "--model",
        s(&zero),
        "--features",
        "examples/nav/test/map0.npy",
        "--start",
        "27,7",
        "--goal",
        "9,9",
    ]);
    assert!(err.contains("has cost 0: grid costs must be > 0"), "{err}");
}
