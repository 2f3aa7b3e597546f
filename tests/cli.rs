//! End-to-end tests of the `mmp` binary: the README's commands, both learners on the shipped
//! datasets of each format, planning, evaluation, the demo, and clear errors on bad input.

use mmp::train::{read_dataset, Dataset};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mmp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mmp"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run mmp")
}

fn ok(args: &[&str]) -> String {
    let o = mmp(args);
    assert!(
        o.status.success(),
        "mmp {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// Runs mmp expecting failure; returns stderr after checking it is a clean error.
fn fails(args: &[&str]) -> String {
    let o = mmp(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "mmp {args:?} should have failed");
    assert!(!err.contains("panicked"), "mmp {args:?} panicked: {err}");
    assert!(
        err.starts_with("error:") || err.contains("error:"),
        "no error line: {err}"
    );
    err
}

/// `mmp plan`'s JSON `planned` on held-out map 0 of the shipped grid dataset, under the
/// model file `model`: its cost is the sum of the printed path's moves, len·(c(x)+c(x'))/2
/// under the model's cost map, and the optimum the library's planner finds.
fn check_planned_cost(model: &Path, planned: &serde_json::Value) {
    let Dataset::Grid(test) = read_dataset("examples/nav/test/manifest.json".as_ref()).unwrap()
    else {
        unreachable!()
    };
    let model = mmp::model::Model::read(model).unwrap();
    let map = &test.maps[0].map;
    let costs = model.grid_cost_map(map);
    let cells: Vec<(usize, usize)> = planned["path"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c[0].as_u64().unwrap() as usize,
                c[1].as_u64().unwrap() as usize,
            )
        })
        .collect();
    let by_hand: f64 = cells
        .windows(2)
        .map(|m| {
            let (a, b) = (m[0], m[1]);
            let (dr, dc) = (a.0.abs_diff(b.0), a.1.abs_diff(b.1));
            assert!(
                dr <= 1 && dc <= 1 && dr + dc > 0,
                "not a move: {a:?} → {b:?}"
            );
            let len = if dr + dc == 2 { 2f64.sqrt() } else { 1.0 };
            len * (costs[a.0 * map.cols() + a.1] + costs[b.0 * map.cols() + b.1]) / 2.0
        })
        .sum();
    let cost = planned["cost"].as_f64().unwrap();
    assert!(
        (cost - by_hand).abs() < 1e-9 * by_hand,
        "{cost} vs {by_hand}"
    );
    let lib = model.plan(map, cells[0], *cells.last().unwrap()).unwrap();
    assert!(
        (lib.cost - cost).abs() < 1e-9 * cost,
        "{} vs {cost}",
        lib.cost
    );
}

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

#[test]
fn solve_prints_the_activity_policy_and_values() {
    let out = ok(&["solve", "examples/activity.json"]);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "policy:");
    let row0: Vec<&str> = lines[1].split_whitespace().collect();
    assert_eq!(row0, ["→", "→", "→", "→", "100"]);
    let row4: Vec<&str> = lines[5].split_whitespace().collect();
    assert_eq!(row4.last(), Some(&"←"));
    assert!(out.contains("values:"));
    let j: serde_json::Value =
        serde_json::from_str(&ok(&["solve", "examples/activity.json", "--json"])).unwrap();
    assert_eq!(j["values"][0][3], 100.0);
    assert_eq!(j["values"][4][0], 93.0);
    assert_eq!(j["policy"][0][4], serde_json::Value::Null);
    assert_eq!(j["policy"][4][4], "left");
}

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
fn plan_rejects_bad_endpoints() {
    let d = tmp();
    let m = d.path().join("m.json");
    ok(&[
        "train",
        "examples/nav/train/manifest.json",
        "-o",
        s(&m),
        "--iterations",
        "5",
        "-q",
    ]);
    let base = [
        "plan",
        "--model",
        s(&m),
        "--features",
        "examples/nav/test/map0.npy",
    ];
    let mut a = base.to_vec();
    a.extend(["--start", "0,0", "--goal", "40,3"]);
    assert!(fails(&a).contains("outside the 32×32 map"));
    let mut a = base.to_vec();
    a.extend(["--start", "0;0", "--goal", "1,1"]);
    let err = fails(&a);
    assert!(err.contains("--start") && err.contains("0;0"), "{err}");
    // a blocked goal: the mask's first blocked cell (the example map has some)
    let mask = std::fs::read("examples/nav/test/map0_blocked.npy").unwrap();
    let hdr = mask.iter().position(|&b| b == b'\n').unwrap() + 1;
    let i = mask[hdr..]
        .iter()
        .position(|&b| b == 1)
        .expect("the example mask has a blocked cell");
    {
        let goal = format!("{},{}", i / 32, i % 32);
        let mut a = base.to_vec();
        a.extend([
            "--blocked",
            "examples/nav/test/map0_blocked.npy",
            "--start",
            "0,0",
            "--goal",
            &goal,
        ]);
        let err = fails(&a);
        assert!(err.contains("blocked"), "{err}");
    }
}

#[test]
fn gen_writes_datasets_that_load() {
    let d = tmp();
    let t = d.path().join("t.json");
    ok(&[
        "gen",
        "tabular",
        "--out",
        s(&t),
        "--size",
        "3",
        "--examples",
        "2",
        "--demos",
        "2",
        "--demo-len",
        "5",
    ]);
    assert_eq!(json(&t)["examples"].as_array().unwrap().len(), 2);
    let nav = d.path().join("nav");
    ok(&[
        "gen",
        "nav",
        "--out",
        s(&nav),
        "--size",
        "24",
        "--maps",
        "2",
        "--paths",
        "2",
        "--expert",
        "trees",
        "--noise",
        "0.3",
    ]);
    let m = json(&nav.join("train/manifest.json"));
    assert_eq!(m["format"], "mmp-grid/1");
    assert_eq!(m["maps"].as_array().unwrap().len(), 2);
    let model = d.path().join("m.json");
    ok(&[
        "train",
        s(&nav.join("train/manifest.json")),
        "-o",
        s(&model),
        "--iterations",
        "10",
        "--loss",
        "smoothed",
        "-q",
    ]);
    let e: serde_json::Value = serde_json::from_str(&ok(&[
        "eval",
        "--model",
        s(&model),
        s(&nav.join("test/manifest.json")),
        "--json",
    ]))
    .unwrap();
    // 2 held-out maps × 2 paths, each scored; a trained model cannot beat the expert's
    // optimal paths under the expert's own cost
    assert_eq!(e["paths"].as_array().unwrap().len(), 4);
    assert!(e["mean"]["mean_cost_ratio"].as_f64().unwrap() >= 1.0 - 1e-9);
    let err = fails(&["gen", "nav", "--out", s(&nav), "--size", "4"]);
    assert!(err.contains("--size") && err.contains('4'), "{err}");
    let err = fails(&["gen", "nav", "--out", s(&nav), "--expert", "pirate"]);
    assert!(err.contains("pirate") && err.contains("roads"), "{err}");
}

#[test]
fn demo_runs_end_to_end_and_meets_the_quality_bar() {
    let d = tmp();
    let out = d.path().join("demo");
    let stdout = ok(&["demo", "--out", s(&out)]);
    assert!(stdout.contains("held-out mean cost ratio"));
    for f in [
        "model.json",
        "features.png",
        "expert_demo.png",
        "learned_cost.png",
        "loss_augmented.png",
        "triptych.png",
        "behaviours.png",
        "convergence.png",
        "metrics.json",
        "report.md",
        "index.html",
    ] {
        let p = out.join(f);
        assert!(p.exists(), "{f} missing");
        assert!(stdout.contains(s(&p)), "demo does not say where {f} went");
    }
    let m = json(&out.join("metrics.json"));
    let r = m["heldout"]["mean_cost_ratio"].as_f64().unwrap();
    assert!((0.999..=1.03).contains(&r), "held-out mean cost ratio {r}");
    // more demonstrations do not make it worse
    let curve: Vec<f64> = m["learning_curve"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["mean_cost_ratio"].as_f64().unwrap())
        .collect();
    assert!(curve.last().unwrap() <= &(curve[0] + 1e-9), "{curve:?}");
    // two behaviours: the road expert's plan uses roads more, the tree expert's trees more
    let b = m["behaviours"].as_array().unwrap();
    assert!(b[0]["heldout_fraction_on_road"].as_f64() > b[1]["heldout_fraction_on_road"].as_f64());
    assert!(
        b[1]["heldout_fraction_in_trees"].as_f64() > b[0]["heldout_fraction_in_trees"].as_f64()
    );
    let w0 = &b[0]["learned_weights"];
    let w1 = &b[1]["learned_weights"];
    assert!(w0["road"].as_f64().unwrap() < w1["road"].as_f64().unwrap());
    assert!(w0["trees"].as_f64().unwrap() > w1["trees"].as_f64().unwrap());
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn bad_inputs_give_clear_errors() {
    let d = tmp();
    let dir = d.path();
    let out = dir.join("m.json");
    let o = s(&out);
    let train = |p: &Path| fails(&["train", s(p), "-o", o]);
    // missing file
    assert!(train(&dir.join("nope.json")).contains("cannot read"));
    // truncated JSON
    let p = write(dir, "trunc.json", r#"{"format": "mmp-grid/1", "maps": ["#);
    assert!(train(&p).contains("trunc.json"));
    // missing / wrong format tag
    let p = write(dir, "nofmt.json", r#"{"maps": []}"#);
    assert!(train(&p).contains("format"));
    let p = write(dir, "badfmt.json", r#"{"format": "mmp-grid/9"}"#);
    assert!(train(&p).contains("unknown format"));
    // empty dataset
    let p = write(
        dir,
        "empty.json",
        r#"{"format": "mmp-tabular/1", "examples": []}"#,
    );
    assert!(train(&p).contains("no examples"));
    let tab = |ex: &str| format!(r#"{{"format": "mmp-tabular/1", "examples": [{ex}]}}"#);
    let good = r#"{"n_states": 2, "n_actions": 1, "discount": 0.9, "transitions": [[0, 0, 1, 1.0], [1, 0, 0, 1.0]], "state_features": [[1.0], [0.0]], "demos": [[[0, 0], [1, 0]]]}"#;
    let p = write(dir, "good.json", &tab(good));
    ok(&["train", s(&p), "-o", o, "--iterations", "3", "-q"]);
    let cases = [
        (
            good.replace("[0, 0, 1, 1.0]", "[0, 0, 5, 1.0]"),
            "examples[0].transitions[0][2]",
        ),
        (
            good.replace("[0, 0, 1, 1.0]", "[0, 3, 1, 1.0]"),
            "examples[0].transitions[0][1]",
        ),
        (
            good.replace("[0, 0, 1, 1.0]", "[0, 0, 1, -1.0]"),
            "negative",
        ),
        (
            good.replace("[0, 0, 1, 1.0]", "[0, 0, 1, 0.5]"),
            "sum to 0.5",
        ),
        (
            good.replace("\"discount\": 0.9", "\"discount\": 1.5"),
            "examples[0].discount",
        ),
        (
            good.replace("\"discount\": 0.9", "\"discount\": 1.0"),
            "terminal",
        ),
        (
            good.replace("[[[0, 0], [1, 0]]]", "[[[0, 2]]]"),
            "action 2 does not exist",
        ),
        (
            good.replace("[[[0, 0], [1, 0]]]", "[[[0, 0], [0, 0]]]"),
            "demos[0][1]",
        ),
        (
            good.replace("[[[0, 0], [1, 0]]]", "[[[0]]]"),
            "examples[0].demos[0][0]",
        ),
        (
            good.replace("[[1.0], [0.0]]", "[[1.0]]"),
            "examples[0].state_features",
        ),
        (
            good.replace("[[1.0], [0.0]]", "[[1.0], [1.0, 2.0]]"),
            "examples[0].state_features[1]",
        ),
        (
            good.replace("\"n_states\": 2", "\"n_states\": -2"),
            "examples[0].n_states",
        ),
    ];
    for (i, (ex, needle)) in cases.iter().enumerate() {
        let p = write(dir, &format!("bad{i}.json"), &tab(ex));
        let err = train(&p);
        assert!(
            err.contains(needle),
            "case {i}: expected {needle:?} in {err}"
        );
        assert!(
            err.contains(&format!("bad{i}.json")),
            "case {i}: file not named: {err}"
        );
    }
    // grid datasets: bad paths and arrays
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/nav/train");
    for f in ["map0.npy", "map0_blocked.npy", "map0_cost.npy"] {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    let grid = |paths: &str, features: &str| {
        format!(
            r#"{{"format": "mmp-grid/1", "feature_names": ["road","trees","water","grass","slope","near_road","near_trees","near_water"], "maps": [{{"features": "{features}", "paths": {paths}}}]}}"#
        )
    };
    let cases = [
        (grid("[[[0,0],[5,5]]]", "map0.npy"), "maps[0].paths[0][1]"),
        (grid("[[[0,0]]]", "map0.npy"), "at least 2 cells"),
        (
            grid("[[[0,0],[40,0]]]", "map0.npy"),
            "outside the 32×32 map",
        ),
        (grid("[[[0,0,1],[0,1]]]", "map0.npy"), "maps[0].paths[0][0]"),
        (grid("[[[0,0],[0,1]]]", "missing.npy"), "missing.npy"),
        (
            grid("[[[0,0],[0,1]]]", "map0_cost.npy"),
            "expected 3 dimensions",
        ),
        (
            grid("[]", "map0.npy").replace("\"road\",", ""),
            "feature_names lists 7",
        ),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let p = write(dir, &format!("grid{i}.json"), text);
        let err = train(&p);
        assert!(
            err.contains(needle),
            "grid case {i}: expected {needle:?} in {err}"
        );
    }
    // not a model
    let err = fails(&[
        "eval",
        "--model",
        s(&dir.join("grid0.json")),
        "examples/nav/test/manifest.json",
    ]);
    assert!(
        err.contains("grid0.json") && err.contains("format"),
        "{err}"
    );
    // bad parameters
    let p = write(dir, "good2.json", &tab(good));
    let before = std::fs::read(&out).unwrap();
    assert!(fails(&["train", s(&p), "-o", o, "--lambda", "0"]).contains("lambda"));
    assert!(fails(&[
        "train",
        s(&p),
        "-o",
        o,
        "--algo",
        "subgradient",
        "--lambda",
        "1",
        "--step",
        "const:5"
    ])
    .contains("1/λ"));
    // an option of another learner is refused, not ignored
    assert!(fails(&["train", s(&p), "-o", o, "--step", "const:5"])
        .contains("--step applies to algorithm subgradient only, not algorithm bundle"));
    assert!(fails(&["train", s(&p), "-o", o, "--loss", "smoothed"]).contains("unknown loss"));
    // nothing half-written: the failed runs left the model written before as it was
    assert_eq!(std::fs::read(&out).unwrap(), before);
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
                    algorithm,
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
fn options_that_do_not_apply_are_refused_before_any_work() {
    let d = tmp();
    let out = d.path().join("m.json");
    let o = s(&out);
    let grid = "examples/nav/train/manifest.json";
    let tab = "examples/tabular.json";
    for (args, says) in [
        (
            vec!["train", grid, "-o", o, "--horizon", "5"],
            "--horizon applies to grid datasets with algorithm maxent only",
        ),
        (
            vec!["train", tab, "-o", o, "--algo", "maxent", "--horizon", "0"],
            "--horizon 0",
        ),
        (vec!["train", tab, "-o", o, "--horizon", "0"], "--horizon 0"),
        (vec!["train", tab, "-o", o, "--threads", "0"], "--threads 0"),
        (
            vec!["train", tab, "-o", o, "--mode", "online"],
            "--mode applies to algorithm subgradient only",
        ),
        (
            vec!["train", tab, "-o", o, "--select", "--algo", "maxent"],
            "--select chooses λ",
        ),
        (
            vec!["train", tab, "-o", o, "--select", "--folds", "1"],
            "folds",
        ),
        (
            vec![
                "train",
                tab,
                "-o",
                o,
                "--select",
                "--select-lambdas",
                "0.1,-2",
            ],
            "-2",
        ),
    ] {
        let err = fails(&args);
        assert!(err.contains(says), "mmp {args:?}: {err}");
        assert!(!out.exists(), "mmp {args:?} left a model behind");
    }
    // --select and an explicit --lambda contradict each other
    let err = fails(&["train", tab, "-o", o, "--select", "--lambda", "0.1"]);
    assert!(err.contains("--lambda"), "{err}");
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

/// Requests that cannot fit, values out of range and unwritable outputs are refused before
/// any work: non-zero exit, the option and value named, no panic, nothing left behind.
#[test]
fn impossible_requests_are_refused_up_front_and_leave_nothing_behind() {
    let d = tmp();
    let p = |n: &str| d.path().join(n);
    let (nav, demo, tab, bench, ow, m) = (
        p("nav"),
        p("demo"),
        p("tab.json"),
        p("bench"),
        p("ow.json"),
        p("m.json"),
    );
    let train_tab = |extra: &[&'static str]| -> Vec<&str> {
        let mut args = vec!["train", "examples/tabular.json", "-o", s(&m)];
        args.extend_from_slice(extra);
        args
    };
    let cases: Vec<(Vec<&str>, &str, &Path)> = vec![
        (
            vec!["gen", "nav", "--out", s(&nav), "--size", "100000"],
            "--size 100000",
            &nav,
        ),
        (
            vec!["demo", "--out", s(&demo), "--size", "100000"],
            "--size 100000",
            &demo,
        ),
        (
            vec!["gen", "tabular", "--out", s(&tab), "--size", "100000"],
            "--size 100000",
            &tab,
        ),
        (
            vec![
                "bench",
                "objectworld",
                "--size",
                "100000",
                "--out",
                s(&bench),
            ],
            "--size 100000",
            &bench,
        ),
        (
            vec![
                "gen",
                "objectworld",
                "--out",
                s(&ow),
                "--size",
                "2000",
                "--features",
                "discrete",
            ],
            "--size 2000",
            &ow,
        ),
        (
            vec!["gen", "nav", "--out", s(&nav), "--noise", "-1"],
            "--noise -1",
            &nav,
        ),
        (
            vec!["gen", "tabular", "--out", s(&tab), "--slip", "1.5"],
            "--slip 1.5",
            &tab,
        ),
        (
            vec!["gen", "tabular", "--out", s(&tab), "--discount", "1"],
            "--discount 1",
            &tab,
        ),
        (
            vec!["gen", "tabular", "--out", s(&tab), "--examples", "0"],
            "--examples 0",
            &tab,
        ),
        (
            vec!["gen", "objectworld", "--out", s(&ow), "--size", "1"],
            "--size 1",
            &ow,
        ),
        (
            vec!["gen", "objectworld", "--out", s(&ow), "--demo-len", "0"],
            "--demo-len 0",
            &ow,
        ),
        (
            train_tab(&["--algo", "bundle", "--lambda", "-1"]),
            "--lambda -1",
            &m,
        ),
        (
            train_tab(&["--algo", "projection", "--lambda", "0.1"]),
            "--lambda applies to algorithm bundle, subgradient, qp and maxent only, not algorithm projection",
            &m,
        ),
        (
            train_tab(&["--algo", "learch", "--learch-depth", "2", "--seed", "3"]),
            "--seed applies to algorithm subgradient only, not algorithm learch",
            &m,
        ),
        (
            train_tab(&["--algo", "bundle", "--learch-depth", "2"]),
            "--learch-depth applies to algorithm learch only, not algorithm bundle",
            &m,
        ),
        (
            train_tab(&["--algo", "qp", "--tolerance", "0.1"]),
            "--tolerance applies to algorithm bundle, subgradient and projection only, not algorithm qp",
            &m,
        ),
        (
            train_tab(&["--loss-sigma", "3"]),
            "--loss-sigma 3: applies to the smoothed grid loss only (loss smoothed)",
            &m,
        ),
        (
            train_tab(&["--algo", "learch", "--learch-margin=-1"]),
            "--learch-margin -1",
            &m,
        ),
        (train_tab(&["--iterations", "0"]), "--iterations 0", &m),
        (train_tab(&["--loss-scale", "-2"]), "--loss-scale -2", &m),
    ];
    let log = d.path().join("iterations.jsonl");
    for (args, says, output) in &cases {
        // a training run writes its first iteration to --log: refused before any work, it
        // writes none
        let mut args = args.clone();
        if args[0] == "train" {
            args.extend(["--log", s(&log)]);
        }
        let args = &args;
        let err = fails(args);
        assert!(err.contains(says), "mmp {args:?}: {err}");
        assert!(
            !err.contains("-- -1"),
            "mmp {args:?}: clap's hint is wrong here: {err}"
        );
        assert!(
            !output.exists(),
            "mmp {args:?} left {} behind",
            output.display()
        );
        assert!(!log.exists(), "mmp {args:?} trained before refusing");
    }
    // an output that cannot be written is reported before training, in the write's words
    for (out, says) in [
        (
            "/nonexistent-dir/m.json",
            "/nonexistent-dir/m.json: cannot write",
        ),
        (d.path().to_str().unwrap(), "cannot write: is a folder"),
    ] {
        let err = fails(&[
            "train",
            "examples/tabular.json",
            "-o",
            out,
            "--log",
            s(&p("log.jsonl")),
        ]);
        assert!(err.contains(says), "{err}");
        assert!(
            !p("log.jsonl").exists(),
            "training started before the output was checked"
        );
    }
    let err = fails(&[
        "plan",
        "--model",
        "examples/tabular.json",
        "--features",
        "examples/nav/test/map0.npy",
        "--start",
        "1,1",
        "--goal",
        "2,2",
        "--png",
        "/nonexistent-dir/p.png",
    ]);
    assert!(
        err.contains("/nonexistent-dir/p.png: cannot write"),
        "{err}"
    );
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

#[test]
fn waypoints_and_interactive_learning_from_the_shell() {
    let d = tmp();
    let p = |n: &str| d.path().join(n);
    let nav = p("nav");
    ok(&[
        "gen",
        "nav",
        "--out",
        s(&nav),
        "--size",
        "32",
        "--maps",
        "2",
        "--paths",
        "2",
        "--test-maps",
        "1",
        "--waypoints",
        "5",
    ]);
    let train = nav.join("train/manifest.json");
    let test = nav.join("test/manifest.json");
    assert!(
        json(&train)["maps"][0]["waypoints"]
            .as_array()
            .unwrap()
            .len()
            == 2
    );
    let out = ok(&[
        "train",
        s(&train),
        "-o",
        s(&p("w.json")),
        "--latent-rounds",
        "4",
    ]);
    assert!(out.contains("model written"), "{out}");
    let latent = &json(&p("w.json"))["training"]["latent"];
    assert!(latent["rounds"].as_array().unwrap().len() <= 4);
    // coactive and DAgger write a model and a learning curve
    ok(&[
        "interactive",
        s(&test),
        "--mode",
        "coactive",
        "--rounds",
        "30",
        "-o",
        s(&p("c.json")),
    ]);
    assert!(p("c.png").exists() && json(&p("c.json"))["algorithm"] == "coactive");
    // the command's models are the library's (same defaults, same seed)
    let grid = |path: &Path| match read_dataset(path).unwrap() {
        Dataset::Grid(g) => g,
        Dataset::Tabular(_) => unreachable!(),
    };
    use mmp::nav::interactive::{coactive, dagger, CoactiveConfig, DaggerConfig};
    let lib = coactive(
        &grid(&test),
        None,
        &CoactiveConfig {
            rounds: 30,
            ..Default::default()
        },
        &mut |_| mmp::learn::Control::Continue,
    )
    .unwrap();
    assert_eq!(
        json(&p("c.json"))["weights"],
        serde_json::json!(lib.model.weights())
    );
    assert_eq!(
        json(&p("c.json"))["bias"],
        serde_json::json!(lib.model.bias())
    );
    let out = ok(&[
        "interactive",
        "examples/nav/train/manifest.json",
        "--mode",
        "dagger",
        "--rounds",
        "1",
        "--test",
        "examples/nav/test/manifest.json",
        "-o",
        s(&p("d.json")),
        "--plot",
        s(&p("curve.png")),
    ]);
    assert!(
        out.contains("held-out ratio") && p("curve.png").exists(),
        "{out}"
    );
    let lib = dagger(
        &grid(Path::new("examples/nav/train/manifest.json")),
        Some(&grid(Path::new("examples/nav/test/manifest.json"))),
        &DaggerConfig {
            rounds: 1,
            ..Default::default()
        },
        &mut |_| mmp::learn::Control::Continue,
    )
    .unwrap();
    assert_eq!(
        json(&p("d.json"))["weights"],
        serde_json::json!(lib.model.weights())
    );
    // the printed held-out ratio of the last round is the library's
    let last = lib.rounds.last().unwrap().held_out.unwrap();
    assert!(
        out.contains(&format!("{last:.4}")),
        "{last:.4} not in {out}"
    );
    // refusals, before any work
    for (args, needle) in [
        (
            vec![
                "interactive",
                s(&test),
                "--mode",
                "dagger",
                "--rounds",
                "1",
                "--window",
                "3",
                "-o",
                s(&p("x.json")),
            ],
            "--window",
        ),
        (
            vec![
                "interactive",
                s(&test),
                "--mode",
                "coactive",
                "--rounds",
                "1",
                "--every",
                "3",
                "-o",
                s(&p("x.json")),
            ],
            "--every",
        ),
        (
            vec![
                "interactive",
                "examples/tabular.json",
                "--mode",
                "coactive",
                "--rounds",
                "1",
                "-o",
                s(&p("x.json")),
            ],
            "grid datasets",
        ),
        (
            vec![
                "interactive",
                s(&test),
                "--mode",
                "coactive",
                "--rounds",
                "0",
                "-o",
                s(&p("x.json")),
            ],
            "--rounds 0",
        ),
        (
            vec![
                "interactive",
                s(&test),
                "--mode",
                "coactive",
                "--rounds",
                "5",
                "--step",
                "-1",
                "-o",
                s(&p("x.json")),
            ],
            "--step -1",
        ),
        (
            vec![
                "train",
                s(&test),
                "-o",
                s(&p("x.json")),
                "--latent-rounds",
                "3",
            ],
            "--latent-rounds",
        ),
        (
            vec![
                "train",
                s(&train),
                "-o",
                s(&p("x.json")),
                "--checkpoint",
                s(&p("ck")),
            ],
            "--checkpoint",
        ),
        (
            vec!["gen", "nav", "--out", s(&p("g")), "--waypoints", "0"],
            "--waypoints 0",
        ),
    ] {
        let err = fails(&args);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!p("x.json").exists(), "{args:?} wrote a model");
    }
}
