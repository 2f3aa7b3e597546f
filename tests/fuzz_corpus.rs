//! The fuzz targets' corpora (`fuzz/corpus/<target>/`) replayed as regression tests: every
//! file goes through the same call as its `cargo fuzz` target (`fuzz/fuzz_targets/`), which
//! must give a dataset or a clean error, never a panic. Inputs that once crashed a reader
//! (e.g. `npy/shape_overflow.npy`, `tabular/huge_n_states.json`) stay fixed this way.

use std::path::{Path, PathBuf};

fn corpus(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{}: empty corpus", dir.display());
    files
        .into_iter()
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect()
}

/// Each replayed file, and whether the reader accepted it: at least one of each target's
/// files is a valid input (the seeds), so the replay exercises the whole reader.
fn replay(target: &str, accepts: impl Fn(&[u8]) -> bool) {
    let mut accepted = 0;
    for (path, bytes) in corpus(target) {
        let ok = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| accepts(&bytes)))
            .unwrap_or_else(|_| panic!("{} panicked on {}", target, path.display()));
        accepted += ok as usize;
    }
    assert!(accepted > 0, "{target}: no corpus file was accepted");
}

#[test]
fn grid_manifest_corpus() {
    // the fuzz target runs from fuzz/, its arrays are the shipped example's
    let at = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/nav/train/fuzz.json");
    replay("grid_manifest", |b| {
        mmp::io::grid::parse_grid(b, &at).is_ok()
    });
}

#[test]
fn graph_manifest_corpus() {
    let at = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/graph/fuzz.json");
    replay("graph_manifest", |b| {
        mmp::io::graph::parse_graph_dataset(b, &at).is_ok()
    });
}

#[test]
fn model_corpus() {
    replay("model", |b| {
        match mmp::model::Model::parse(b, "fuzz.json".as_ref()) {
            Ok(m) => {
                let _ = m.theta();
                true
            }
            Err(_) => false,
        }
    });
}

#[test]
fn npy_corpus() {
    let p: &Path = "fuzz.npy".as_ref();
    replay("npy", |b| {
        let f = mmp::io::npy::parse_f32(b, p, 3).is_ok();
        let m = mmp::io::npy::parse_mask(b, p).is_ok();
        f || m
    });
}

#[test]
fn tabular_corpus() {
    replay("tabular", |b| {
        match mmp::io::tabular::parse_tabular(b, "fuzz.json".as_ref()) {
            Ok(ds) => {
                let _ = ds.examples(None, None);
                true
            }
            Err(_) => false,
        }
    });
}
