//! The `mmp` binary from integration tests: run it, expect success or a clean error, and
//! small file helpers.

use mmp::train::{read_dataset, Dataset};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `mmp` in the crate's folder.
pub fn mmp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mmp"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run mmp")
}

/// Runs `mmp` expecting success; returns stdout.
pub fn ok(args: &[&str]) -> String {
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
pub fn fails(args: &[&str]) -> String {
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
pub fn check_planned_cost(model: &Path, planned: &serde_json::Value) {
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

/// A temporary folder.
pub fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

/// A path as `&str`.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A JSON file's value.
pub fn json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

/// Writes `text` to `dir/name`.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}
