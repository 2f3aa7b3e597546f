//! Reliability: interrupted runs lose nothing, results are deterministic across thread
//! counts, divergence and positivity are handled, and bad arrays are reported clearly.

use mmp::learn::subgradient::{StepRule, SubgradientParams};
use mmp::learn::{Bounds, GridExample, GridLoss, GridMap, LearnError};
use mmp::learn::{Control, IterationRecord};
use mmp::plan::GridPlanner;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mmp"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn run(args: &[&str]) -> std::process::Output {
    bin().args(args).output().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

/// A dataset slow enough (~3 ms per iteration) to interrupt mid-run.
fn dataset(dir: &Path) -> std::path::PathBuf {
    let out = run(&[
        "gen",
        "nav",
        "--out",
        s(&dir.join("nav")),
        "--size",
        "96",
        "--maps",
        "2",
        "--paths",
        "4",
    ]);
    assert!(out.status.success());
    dir.join("nav/train/manifest.json")
}

fn wait_for_checkpoint(ck: &Path, at_least: u64) {
    let t0 = Instant::now();
    loop {
        if let Ok(bytes) = std::fs::read(ck) {
            if let Ok(v) = serde_json::from_slice::<serde_json::Value>(&bytes) {
                if v["state"]["iteration"].as_u64().unwrap_or(0) >= at_least {
                    return;
                }
            }
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no checkpoint appeared"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn kill_9_then_resume_gives_the_uninterrupted_model() {
    for algo in ["subgradient", "bundle"] {
        kill_9_then_resume(algo);
    }
}

fn kill_9_then_resume(algo: &str) {
    let d = tempfile::tempdir().unwrap();
    let data = dataset(d.path());
    let (full, resumed, ck) = (
        d.path().join("full.json"),
        d.path().join("resumed.json"),
        d.path().join("ck.json"),
    );
    let common = [
        "--algo",
        algo,
        "--iterations",
        "400",
        "--tolerance",
        "0",
        "-q",
    ];
    let mut a = vec!["train", s(&data), "-o", s(&full)];
    a.extend(common);
    assert!(run(&a).status.success());
    let mut a = vec![
        "train",
        s(&data),
        "-o",
        s(&resumed),
        "--checkpoint",
        s(&ck),
        "--checkpoint-every",
        "7",
    ];
    a.extend(common);
    let mut child = bin()
        .args(&a)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_checkpoint(&ck, 50);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(
        !resumed.exists(),
        "a killed run must not leave a model behind"
    );
    let it = json(&ck)["state"]["iteration"].as_u64().unwrap();
    assert!(it < 400, "the run finished before it was killed");
    let mut a = vec!["train", s(&data), "-o", s(&resumed), "--resume", s(&ck)];
    a.extend(common);
    let o = run(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (x, y) = (json(&full), json(&resumed));
    assert_eq!(x["weights"], y["weights"]);
    assert_eq!(x["bias"], y["bias"]);
    assert_eq!(x["objective"], y["objective"]);
    assert_eq!(y["iterations"], 400);
    // resuming with other parameters is refused
    let o = run(&[
        "train",
        s(&data),
        "-o",
        s(&resumed),
        "--resume",
        s(&ck),
        "--algo",
        algo,
        "--lambda",
        "0.5",
        "-q",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("same parameters"));
    // and so is resuming with another learner
    let other = if algo == "bundle" {
        "subgradient"
    } else {
        "bundle"
    };
    let o = run(&[
        "train",
        s(&data),
        "-o",
        s(&resumed),
        "--resume",
        s(&ck),
        "--algo",
        other,
        "-q",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("the checkpoint is of algorithm {algo}")),
        "{err}"
    );
}

#[test]
fn sigint_stops_after_the_iteration_and_writes_the_best_model() {
    for algo in ["subgradient", "bundle"] {
        sigint_stops(algo);
    }
}

fn sigint_stops(algo: &str) {
    let d = tempfile::tempdir().unwrap();
    let data = dataset(d.path());
    let (m, ck) = (d.path().join("m.json"), d.path().join("ck.json"));
    let child = bin()
        .args([
            "train",
            s(&data),
            "-o",
            s(&m),
            "--algo",
            algo,
            "--iterations",
            "100000",
            "--tolerance",
            "0",
            "-q",
            "--checkpoint",
            s(&ck),
            "--checkpoint-every",
            "5",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_checkpoint(&ck, 10);
    let k = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("best model so far"), "{err}");
    let model = json(&m);
    assert_eq!(model["training"]["stop"], "interrupted");
    assert!(model["iterations"].as_u64().unwrap() >= 10);
}

/// Generates a 96² map with `paths` expert paths under `dir`, starts `mmp train` on it with
/// `extra` arguments, sends SIGINT once `ready` holds and returns the output and how long the
/// run took to stop after the signal.
fn train_then_sigint(
    dir: &Path,
    paths: &str,
    model: &Path,
    extra: &[&str],
    ready: Ready,
) -> (Output, Duration) {
    let data = dir.join("nav");
    let o = run(&[
        "gen",
        "nav",
        "--out",
        s(&data),
        "--size",
        "96",
        "--maps",
        "1",
        "--paths",
        paths,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let manifest = data.join("train/manifest.json");
    let mut args = vec!["train", s(&manifest), "-o", s(model)];
    args.extend_from_slice(extra);
    sigint_when(&args, ready)
}

/// What a run shows once its work has begun (and its Ctrl-C handler is installed).
enum Ready<'a> {
    /// A line in this log file (`--log`: written after each iteration or round).
    LogLine(&'a Path),
    /// This text on stderr.
    Stderr(&'static str),
}

/// Runs `mmp ARGS`, sends SIGINT as soon as `ready` is observed (at most 120 s) and
/// returns the output and how long the run took to stop after the signal.
fn sigint_when(args: &[&str], ready: Ready) -> (Output, Duration) {
    use std::io::Read;
    let mut child = bin()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut pipe = child.stderr.take().unwrap();
    let stderr = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let sink = stderr.clone();
    let reader = std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        while let Ok(n) = pipe.read(&mut buf) {
            if n == 0 {
                break;
            }
            sink.lock().unwrap().extend_from_slice(&buf[..n]);
        }
    });
    let t0 = Instant::now();
    loop {
        let seen = match &ready {
            Ready::LogLine(p) => std::fs::read(p).is_ok_and(|b| b.contains(&b'\n')),
            Ready::Stderr(text) => String::from_utf8_lossy(&stderr.lock().unwrap()).contains(text),
        };
        if seen {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!(
                "mmp {args:?} ended ({status}) before it was ready: {}",
                String::from_utf8_lossy(&stderr.lock().unwrap())
            );
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "mmp {args:?} never got ready"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let t1 = Instant::now();
    let k = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let status = child.wait().unwrap();
    let took = t1.elapsed();
    reader.join().unwrap();
    let stderr = stderr.lock().unwrap().clone();
    (
        Output {
            status,
            stdout: Vec::new(),
            stderr,
        },
        took,
    )
}

#[test]
fn sigint_stops_maxent_on_grids_and_writes_the_latest_model() {
    let d = tempfile::tempdir().unwrap();
    let m = d.path().join("m.json");
    let log = d.path().join("log.jsonl");
    let (out, _) = train_then_sigint(
        d.path(),
        "4",
        &m,
        &[
            "--algo",
            "maxent",
            "--iterations",
            "100000",
            "-q",
            "--log",
            s(&log),
        ],
        Ready::LogLine(&log),
    );
    assert_eq!(out.status.code(), Some(130));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("latest model so far"), "{err}");
    let model = json(&m);
    assert_eq!(model["algorithm"], "maxent");
    assert!(model["bias"].as_f64().unwrap() > 0.0);
}

#[test]
fn models_are_identical_for_any_thread_count() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("a.json"), d.path().join("b.json"));
    for (t, m) in [("1", &a), ("2", &b)] {
        let o = run(&[
            "train",
            "examples/nav/train/manifest.json",
            "-o",
            s(m),
            "--iterations",
            "300",
            "--threads",
            t,
            "-q",
        ]);
        assert!(o.status.success());
    }
    let (x, y) = (json(&a), json(&b));
    assert_eq!(x["weights"], y["weights"]);
    assert_eq!(x["bias"], y["bias"]);
    assert_eq!(x["objective"], y["objective"]);
    for (t, m) in [("1", &a), ("2", &b)] {
        let o = run(&[
            "train",
            "examples/tabular.json",
            "-o",
            s(m),
            "--algo",
            "subgradient",
            "--iterations",
            "50",
            "--mode",
            "online",
            "--seed",
            "9",
            "--threads",
            t,
            "-q",
        ]);
        assert!(o.status.success());
    }
    assert_eq!(json(&a)["weights"], json(&b)["weights"]);
}

fn adversarial() -> (Arc<GridMap>, Vec<GridExample>) {
    // mostly-zero features with a few huge spikes, and a large loss scale
    let (h, w, d) = (12, 12, 3);
    let mut f = vec![0f32; h * w * d];
    for i in (0..h * w).step_by(7) {
        f[i * d + i % d] = 1e4;
    }
    let map = Arc::new(GridMap::new(h, w, d, f, None).unwrap());
    let planner = GridPlanner::new(h, w);
    let path: Vec<(usize, usize)> = (0..h).map(|i| (i, i)).collect();
    let ex =
        vec![GridExample::new(map.clone(), path, planner, GridLoss::State, 50.0, 1.0).unwrap()];
    (map, ex)
}

#[test]
fn projection_keeps_loss_augmented_costs_positive_on_adversarial_features() {
    let (map, ex) = adversarial();
    let eps = 0.01;
    let bounds = Bounds::positive_costs(4, 50.0, eps);
    let mut worst = f64::INFINITY;
    let mut obs = |r: &IterationRecord| {
        let cost = map.cost_map(r.weights);
        let margin = ex[0].margin_map();
        let min = cost
            .iter()
            .zip(margin)
            .map(|(c, m)| c - 50.0 * *m as f64)
            .fold(f64::INFINITY, f64::min);
        worst = worst.min(min);
        Control::Continue
    };
    for step in [
        StepRule::InverseT,
        StepRule::InverseSqrt(100.0),
        StepRule::Constant(1.0),
    ] {
        SubgradientParams {
            lambda: 0.5,
            iterations: 100,
            step,
            tolerance: 0.0,
            ..Default::default()
        }
        .validate()
        .unwrap()
        .fit(&ex, &bounds, &mut obs)
        .unwrap();
    }
    assert!(worst >= eps - 1e-9, "a loss-augmented cost reached {worst}");
    // negative features, which would break positivity, are refused up front
    let e = GridMap::new(1, 2, 1, vec![0.5, -0.1], None).unwrap_err();
    assert_eq!(
        e,
        mmp::learn::GridMapError::Feature {
            layer: 0,
            row: 0,
            col: 1,
            value: -0.1
        }
    );
    assert!(e.to_string().contains("≥ 0"), "{e}");
}

#[test]
fn divergence_is_detected() {
    let (_, ex) = adversarial();
    let bounds = Bounds::positive_costs(4, 50.0, 0.01);
    let r = SubgradientParams {
        lambda: 0.5,
        iterations: 10,
        step: StepRule::InverseSqrt(1e307),
        tolerance: 0.0,
        ..Default::default()
    }
    .validate()
    .unwrap()
    .fit(&ex, &bounds, &mut mmp::learn::Silent);
    match r {
        Err(LearnError::Diverged { .. }) => {}
        other => panic!("expected divergence, got {other:?}"),
    }
}

fn npy_header(descr: &str, shape: &str) -> Vec<u8> {
    let mut h = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    while (h.len() + 11) % 64 != 0 {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((h.len() as u16).to_le_bytes());
    out.extend(h.as_bytes());
    out
}

#[test]
fn bad_arrays_are_reported_with_file_and_cause() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let manifest = |name: &str, features: &str, blocked: Option<&str>, paths: &str| {
        let b = blocked.map_or(String::new(), |b| format!(r#", "blocked": "{b}""#));
        let p = dir.join(name);
        std::fs::write(&p, format!(r#"{{"format": "mmp-grid/1", "feature_names": ["a", "b"], "maps": [{{"features": "{features}"{b}, "paths": {paths}}}]}}"#)).unwrap();
        p
    };
    let check = |p: &Path, needle: &str| {
        let o = run(&["train", s(p), "-o", s(&dir.join("m.json"))]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && !err.contains("panicked"), "{err}");
        assert!(err.contains(needle), "expected {needle:?} in {err}");
    };
    // NaN feature
    let mut f = vec![0.5f32; 4 * 4 * 2];
    f[2 * 2 + 1] = f32::NAN;
    mmp::io::npy::write_f32(&dir.join("nan.npy"), &[4, 4, 2], &f).unwrap();
    check(
        &manifest("m1.json", "nan.npy", None, "[[[0,0],[0,1]]]"),
        "feature 1 at cell (0, 2) is NaN",
    );
    // infinite and negative features
    f[2 * 2 + 1] = f32::INFINITY;
    mmp::io::npy::write_f32(&dir.join("inf.npy"), &[4, 4, 2], &f).unwrap();
    check(
        &manifest("m2.json", "inf.npy", None, "[[[0,0],[0,1]]]"),
        "is inf",
    );
    f[2 * 2 + 1] = -1.0;
    mmp::io::npy::write_f32(&dir.join("neg.npy"), &[4, 4, 2], &f).unwrap();
    check(
        &manifest("m3.json", "neg.npy", None, "[[[0,0],[0,1]]]"),
        "must be finite and ≥ 0",
    );
    // wrong dtype
    let mut int = npy_header("<i8", "(4, 4, 2)");
    int.extend(vec![0u8; 4 * 4 * 2 * 8]);
    std::fs::write(dir.join("int.npy"), int).unwrap();
    check(
        &manifest("m4.json", "int.npy", None, "[[[0,0],[0,1]]]"),
        "dtype <i8 is not supported",
    );
    // truncated data
    let mut short = npy_header("<f4", "(4, 4, 2)");
    short.extend(vec![0u8; 10]);
    std::fs::write(dir.join("short.npy"), short).unwrap();
    check(
        &manifest("m5.json", "short.npy", None, "[[[0,0],[0,1]]]"),
        "short.npy",
    );
    // not an npy at all
    std::fs::write(dir.join("junk.npy"), b"hello").unwrap();
    check(
        &manifest("m6.json", "junk.npy", None, "[[[0,0],[0,1]]]"),
        "not a valid .npy file",
    );
    // blocked cell on the path, and a mask of the wrong shape
    let good = vec![0.5f32; 4 * 4 * 2];
    mmp::io::npy::write_f32(&dir.join("good.npy"), &[4, 4, 2], &good).unwrap();
    let mut mask = vec![false; 16];
    mask[1] = true;
    mmp::io::npy::write_mask(&dir.join("mask.npy"), &[4, 4], &mask).unwrap();
    check(
        &manifest(
            "m7.json",
            "good.npy",
            Some("mask.npy"),
            "[[[0,0],[0,1],[0,2]]]",
        ),
        "maps[0].paths[0][1]",
    );
    mmp::io::npy::write_mask(&dir.join("mask3.npy"), &[3, 4], &[false; 12]).unwrap();
    check(
        &manifest("m8.json", "good.npy", Some("mask3.npy"), "[[[0,0],[0,1]]]"),
        "differs from the map's 4×4",
    );
    // non-adjacent step, and a path entry that is not a pair
    check(
        &manifest("m9.json", "good.npy", None, "[[[0,0],[2,2]]]"),
        "not a legal 8-connected move",
    );
    check(
        &manifest("m10.json", "good.npy", None, "[[[0,0],\"x\"]]"),
        "maps[0].paths[0][1]",
    );
    // a manifest that is not JSON
    let p = dir.join("m11.json");
    std::fs::write(&p, "maps: none").unwrap();
    check(&p, "not valid JSON");
}

#[test]
fn plan_reports_an_unreachable_goal() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let f = vec![0.5f32; 5 * 5 * 8];
    mmp::io::npy::write_f32(&dir.join("f.npy"), &[5, 5, 8], &f).unwrap();
    // a wall across column 2
    let mask: Vec<bool> = (0..25).map(|i| i % 5 == 2).collect();
    mmp::io::npy::write_mask(&dir.join("b.npy"), &[5, 5], &mask).unwrap();
    let m = dir.join("m.json");
    assert!(run(&[
        "train",
        "examples/nav/train/manifest.json",
        "-o",
        s(&m),
        "--iterations",
        "3",
        "-q"
    ])
    .status
    .success());
    let o = run(&[
        "plan",
        "--model",
        s(&m),
        "--features",
        s(&dir.join("f.npy")),
        "--blocked",
        s(&dir.join("b.npy")),
        "--start",
        "0,0",
        "--goal",
        "4,4",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && !err.contains("panicked"));
    assert!(err.contains("no path from (0, 0) to (4, 4)"), "{err}");
    // a feature map with the wrong number of layers
    mmp::io::npy::write_f32(&dir.join("g.npy"), &[5, 5, 3], &vec![0.5; 75]).unwrap();
    let o = run(&[
        "plan",
        "--model",
        s(&m),
        "--features",
        s(&dir.join("g.npy")),
        "--start",
        "0,0",
        "--goal",
        "4,4",
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("3 feature layers"));
}

#[test]
fn sigint_stops_a_qp_solve_promptly() {
    let d = tempfile::tempdir().unwrap();
    let m = d.path().join("m.json");
    let (out, took) = train_then_sigint(
        d.path(),
        "6",
        &m,
        &["--algo", "qp", "--lambda", "0.01"],
        Ready::Stderr("may take minutes"),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    // Clarabel checks the callback once per interior-point iteration, each of which takes
    // seconds on this 55 000-variable QP when the machine is loaded; a solve that ran on
    // would take minutes
    assert!(
        took < Duration::from_secs(30),
        "the solve took {took:?} to stop"
    );
    assert!(err.contains("may take minutes"), "no size warning: {err}");
    assert!(err.contains("the QP solve was stopped"), "{err}");
    assert!(!m.exists(), "an interrupted QP must not write a model");
}

#[test]
fn sigint_stops_interactive_learning_and_writes_the_model_so_far() {
    let d = tempfile::tempdir().unwrap();
    let data = d.path().join("nav");
    let o = run(&[
        "gen",
        "nav",
        "--out",
        s(&data),
        "--size",
        "64",
        "--maps",
        "1",
        "--paths",
        "3",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let log = d.path().join("rounds.jsonl");
    let m = d.path().join("co.json");
    let manifest = data.join("train/manifest.json");
    let args = [
        "interactive",
        s(&manifest),
        "--mode",
        "coactive",
        "--rounds",
        "100000000",
        "-o",
        s(&m),
        "-q",
        "--log",
        s(&log),
    ];
    let (out, _) = sigint_when(&args, Ready::LogLine(&log));
    assert_eq!(out.status.code(), Some(130));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("model so far"), "{err}");
    let model = json(&m);
    assert_eq!(model["algorithm"], "coactive");
    let rounds = model["iterations"].as_u64().unwrap();
    assert!(rounds > 0 && rounds < 100_000_000, "{rounds}");
    assert!(d.path().join("co.png").exists());
}
