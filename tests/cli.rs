//! End-to-end workflows of the `mmp` binary: the README's commands (`solve`, `gen`, `demo`),
//! waypoints and interactive learning. Training and refusals: `cli_train.rs`,
//! `cli_refusals.rs`.

mod common;

use common::cli::*;
use mmp::train::{read_dataset, Dataset};
use std::path::Path;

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
        "--algo",
        "bundle",
        "--latent-rounds",
        "4",
    ]);
    assert!(out.contains("model written"), "{out}");
    let latent = &json(&p("w.json"))["training"]["latent"];
    assert!(latent["rounds"].as_array().unwrap().len() <= 4);
    // the default learner for waypoints is latent MaxEnt: no completion rounds
    let out = ok(&["train", s(&train), "-o", s(&p("wm.json"))]);
    assert!(out.contains("trained maxent"), "{out}");
    let m = json(&p("wm.json"));
    assert_eq!(m["algorithm"], "maxent");
    assert_eq!(
        m["training"]["latent"]["rounds"].as_array().unwrap().len(),
        0
    );
    let err = fails(&[
        "train",
        s(&train),
        "-o",
        s(&p("wx.json")),
        "--latent-rounds",
        "4",
    ]);
    assert!(
        err.contains("latent-rounds") && err.contains("bundle"),
        "{err}"
    );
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
        _ => unreachable!(),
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
            "grid (mmp-grid/1) or graph (mmp-graph/1) datasets",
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
