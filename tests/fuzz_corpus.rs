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

/// Reading features in place from the mapped file (`read_f32_in_place`, what `mmp plan`
/// uses) gives what `read_f32` gives — the same shape and values, or the same error — on
/// every file of the npy corpus (malformed ones included), and on hand-made files: an
/// aligned little-endian float32 file (read in place), a float64 one, a big-endian float32
/// one and one whose data start off a 4-byte boundary (the last three copied).
#[test]
fn npy_read_in_place_equals_read() {
    use mmp::io::npy::{read_f32, read_f32_in_place};
    let dir = tempfile::tempdir().unwrap();
    let same = |path: &Path| -> Option<bool> {
        match (read_f32(path, 3), read_f32_in_place(path, 3)) {
            (Ok(a), Ok((shape, data))) => {
                assert_eq!(a.shape, shape, "{}", path.display());
                assert!(
                    a.data
                        .iter()
                        .zip(data.iter())
                        .all(|(x, y)| x.to_bits() == y.to_bits())
                        && a.data.len() == data.len(),
                    "{}",
                    path.display()
                );
                Some(data.is_mapped())
            }
            (Err(a), Err(b)) => {
                assert_eq!(a.to_string(), b.to_string());
                None
            }
            (a, b) => panic!(
                "{}: read {:?} vs in place {:?}",
                path.display(),
                a.map(|a| a.shape),
                b.map(|b| b.0)
            ),
        }
    };
    let mut read = 0;
    for (k, (_, bytes)) in corpus("npy").into_iter().enumerate() {
        let p = dir.path().join(format!("corpus{k}.npy"));
        std::fs::write(&p, bytes).unwrap();
        read += same(&p).is_some() as usize;
    }
    assert!(read > 0, "no corpus file read");
    let values: Vec<f32> = (0..5 * 3 * 2).map(|i| i as f32 * 0.25).collect();
    let le = dir.path().join("le.npy");
    mmp::io::npy::write_f32(&le, &[5, 3, 2], &values).unwrap();
    assert_eq!(
        same(&le),
        Some(true),
        "an aligned float32 file is read in place"
    );
    let wide = dir.path().join("f8.npy");
    let v64: Vec<f64> = values.iter().map(|&v| v as f64).collect();
    mmp::io::npy::write_f64(&wide, &[5, 3, 2], &v64).unwrap();
    assert_eq!(same(&wide), Some(false));
    // the same file, big-endian: the header's dtype and every value's bytes swapped
    let bytes = std::fs::read(&le).unwrap();
    let start = 10 + u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let mut big = bytes.clone();
    let at = big.windows(3).position(|w| w == b"<f4").unwrap();
    big[at] = b'>';
    for v in big[start..].chunks_exact_mut(4) {
        v.reverse();
    }
    let bp = dir.path().join("be.npy");
    std::fs::write(&bp, &big).unwrap();
    assert_eq!(same(&bp), Some(false));
    assert_eq!(read_f32(&bp, 3).unwrap().data, values);
    // the header one byte longer (a space before its newline): the data start at an odd byte
    let mut odd = bytes[..start - 1].to_vec();
    odd.extend_from_slice(b" \n");
    odd.extend_from_slice(&bytes[start..]);
    let hlen = (start - 10 + 1) as u16;
    odd[8..10].copy_from_slice(&hlen.to_le_bytes());
    let op = dir.path().join("odd.npy");
    std::fs::write(&op, &odd).unwrap();
    assert_eq!(same(&op), Some(false));
    assert_eq!(read_f32(&op, 3).unwrap().data, values);
}
