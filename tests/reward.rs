//! `mmp reward` writes what a model learned, and it equals an independent evaluation of the
//! model file: linear models by hand (F w; grid: bias + w·φ), LEARCH models by walking the
//! trees of the JSON as DESIGN §3 specifies (features rounded to float32, `x[f] < t` left).

mod common;

use std::path::Path;
use std::process::Command;

fn mmp(args: &[&str]) -> String {
    common::mmp_ok(args).0
}

/// A JSON array of numbers.
fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

/// A little-endian float64 .npy read by hand: (shape, values).
fn npy_f64(p: &Path) -> (Vec<usize>, Vec<f64>) {
    let b = std::fs::read(p).unwrap();
    assert_eq!(&b[..6], b"\x93NUMPY");
    let len = u16::from_le_bytes([b[8], b[9]]) as usize;
    let header = std::str::from_utf8(&b[10..10 + len]).unwrap();
    assert!(header.contains("'descr': '<f8'"), "{header}");
    let shape = header[header.find('(').unwrap() + 1..header.find(')').unwrap()]
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| s.trim().parse().unwrap())
        .collect();
    let values = b[10 + len..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    (shape, values)
}

/// log-cost of a LEARCH model at features `x`, from the model file alone.
fn learch_log_cost(m: &serde_json::Value, x: &[f64]) -> f64 {
    let l = &m["learch"];
    let theta = floats(&l["theta"]);
    let x32: Vec<f64> = x.iter().map(|v| *v as f32 as f64).collect();
    let mut s = theta[0] + theta[1..].iter().zip(&x32).map(|(w, f)| w * f).sum::<f64>();
    for (tree, step) in l["trees"]
        .as_array()
        .unwrap()
        .iter()
        .zip(l["steps"].as_array().unwrap())
    {
        let nodes = tree["nodes"].as_array().unwrap();
        let mut i = 0;
        let leaf = loop {
            let n = &nodes[i];
            if let Some(v) = n.get("value") {
                break v.as_f64().unwrap();
            }
            let f = n["feature"].as_u64().unwrap() as usize;
            let t = n["threshold"].as_f64().unwrap();
            i = if x32[f] < t {
                n["left"].as_u64().unwrap()
            } else {
                n["right"].as_u64().unwrap()
            } as usize;
        };
        s += step.as_f64().unwrap() * leaf;
    }
    s
}

/// The tabular reward of row s·A + a by hand: F w (linear) or −exp(log-cost) (LEARCH); rows
/// of terminal states 0.
fn tabular_by_hand(model: &serde_json::Value, example: &serde_json::Value) -> Vec<f64> {
    let (s, a) = (
        example["n_states"].as_u64().unwrap() as usize,
        example["n_actions"].as_u64().unwrap() as usize,
    );
    let rows: Vec<Vec<f64>> = match example.get("features") {
        Some(f) => f.as_array().unwrap().iter().map(floats).collect(),
        None => {
            let sf = example["state_features"].as_array().unwrap();
            (0..s * a).map(|i| floats(&sf[i / a])).collect()
        }
    };
    let terminal: Vec<usize> = example["terminals"].as_array().map_or(vec![], |t| {
        t.iter().map(|v| v.as_u64().unwrap() as usize).collect()
    });
    let w = floats(&model["weights"]);
    (0..s * a)
        .map(|i| {
            if terminal.contains(&(i / a)) {
                0.0
            } else if model["algorithm"] == "learch" {
                -learch_log_cost(model, &rows[i]).exp()
            } else {
                rows[i].iter().zip(&w).map(|(f, w)| f * w).sum()
            }
        })
        .collect()
}

fn close(a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
            "entry {i}: {x} vs {y}"
        );
    }
}

#[test]
fn tabular_rewards_equal_the_model_evaluated_by_hand() {
    let d = tempfile::tempdir().unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    // one example (FrozenLake, with a terminal state): one .npy
    let fl = "tests/data/frozenlake8x8.json";
    let m = d.path().join("fl.json");
    mmp(&["train", fl, "-o", &s(&m), "-q"]);
    let out = d.path().join("fl.npy");
    mmp(&["reward", "--model", &s(&m), fl, "-o", &s(&out)]);
    let (shape, values) = npy_f64(&out);
    let example = &json(Path::new(fl))["examples"][0];
    assert_eq!(shape, vec![65 * 4]);
    close(&values, &tabular_by_hand(&json(&m), example));
    assert!(
        values[64 * 4..].iter().all(|v| *v == 0.0),
        "the terminal's rows are 0"
    );
    // several examples, a LEARCH model: a folder of example{k}.npy
    let tab = "examples/tabular.json";
    let l = d.path().join("l.json");
    mmp(&[
        "train",
        tab,
        "-o",
        &s(&l),
        "--algo",
        "learch",
        "--iterations",
        "8",
        "-q",
    ]);
    let dir = d.path().join("rewards");
    mmp(&["reward", "--model", &s(&l), tab, "-o", &s(&dir)]);
    let examples = json(Path::new(tab))["examples"].as_array().unwrap().clone();
    assert_eq!(examples.len(), 3);
    for (k, e) in examples.iter().enumerate() {
        let (_, values) = npy_f64(&dir.join(format!("example{k}.npy")));
        close(&values, &tabular_by_hand(&json(&l), e));
        assert!(values.iter().any(|v| *v < 0.0));
    }
}

#[test]
fn grid_costs_equal_the_model_evaluated_by_hand() {
    let d = tempfile::tempdir().unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let train = "examples/nav/train/manifest.json";
    let test = "examples/nav/test/manifest.json";
    let features = mmp::io::npy::read_f32("examples/nav/test/map0.npy".as_ref(), 3).unwrap();
    let blocked = mmp::io::npy::read_mask("examples/nav/test/map0_blocked.npy".as_ref()).unwrap();
    let dim = features.shape[2];
    for algo in ["bundle", "learch"] {
        let m = d.path().join(format!("{algo}.json"));
        mmp(&[
            "train",
            train,
            "-o",
            &s(&m),
            "--algo",
            algo,
            "--iterations",
            "8",
            "-q",
        ]);
        let out = d.path().join(format!("{algo}.npy"));
        mmp(&["reward", "--model", &s(&m), test, "-o", &s(&out)]);
        let (shape, values) = npy_f64(&out);
        assert_eq!(shape, features.shape[..2].to_vec());
        let model = json(&m);
        let w = floats(&model["weights"]);
        let b = model["bias"].as_f64().unwrap();
        let by_hand: Vec<f64> = (0..shape[0] * shape[1])
            .map(|x| {
                let phi: Vec<f64> = features.data[x * dim..(x + 1) * dim]
                    .iter()
                    .map(|v| *v as f64)
                    .collect();
                if blocked.data[x] {
                    f64::INFINITY
                } else if algo == "learch" {
                    learch_log_cost(&model, &phi).exp()
                } else {
                    b + phi.iter().zip(&w).map(|(f, w)| f * w).sum::<f64>()
                }
            })
            .collect();
        for (x, (v, h)) in values.iter().zip(&by_hand).enumerate() {
            assert!(
                v == h || (v - h).abs() <= 1e-9 * h.abs(),
                "{algo} cell {x}: {v} vs {h}"
            );
        }
    }
}

#[test]
fn a_model_of_the_other_kind_or_size_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let m = d.path().join("fl.json");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    mmp(&[
        "train",
        "tests/data/frozenlake8x8.json",
        "-o",
        &s(&m),
        "-q",
        "--lambda",
        "0.01",
    ]);
    for (data, says) in [
        (
            "examples/nav/test/manifest.json",
            "kind: this is a tabular model, the dataset is grid data",
        ),
        (
            "examples/tabular.json",
            "the dataset has 4 features, the model 2",
        ),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_mmp"))
            .args([
                "reward",
                "--model",
                &s(&m),
                data,
                "-o",
                &s(&d.path().join("x.npy")),
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains(says), "{err}");
        assert!(!d.path().join("x.npy").exists());
    }
}
