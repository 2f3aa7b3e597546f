//! Bad input from the shell: clear errors naming the file, field or flag, a non-zero exit,
//! nothing written, and options that do not apply refused before any work (table-driven).

mod common;

use common::cli::*;
use std::path::Path;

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
            vec!["train", tab, "-o", o, "--signed-weights"],
            "--signed-weights applies to grid and graph data",
        ),
        (
            vec![
                "train",
                grid,
                "-o",
                o,
                "--algo",
                "learch",
                "--signed-weights",
            ],
            "--signed-weights applies to the linear learners, not algorithm learch",
        ),
        (
            vec![
                "interactive",
                grid,
                "-o",
                o,
                "--mode",
                "dagger",
                "--rounds",
                "2",
                "--signed-weights",
                "--nonnegative-weights",
            ],
            "cannot be used with",
        ),
        (
            vec![
                "interactive",
                grid,
                "-o",
                o,
                "--mode",
                "dagger",
                "--rounds",
                "1",
                "--candidates",
                "0",
            ],
            "--candidates 0: must be at least 1",
        ),
        (
            vec![
                "interactive",
                grid,
                "-o",
                o,
                "--mode",
                "dagger",
                "--queries",
                "original",
                "--rounds",
                "1",
                "--candidates",
                "4",
            ],
            "--candidates 4: applies to fresh queries only",
        ),
        (
            vec![
                "interactive",
                grid,
                "-o",
                o,
                "--mode",
                "coactive",
                "--rounds",
                "1",
                "--candidates",
                "4",
            ],
            "--candidates: applies to --mode dagger only",
        ),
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
