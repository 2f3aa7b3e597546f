//! Files: grid-world specs, datasets (tabular JSON, grid manifest + `.npy`), models, PNGs.
//! Every reader validates what it reads and reports the file, the field and the index.
//! Every writer writes atomically (temporary file in the same folder, then rename).

pub mod graph;
pub mod grid;
pub mod gridworld;
pub mod json;
pub mod npy;
#[cfg(feature = "plots")]
pub mod png;
pub mod tabular;

use std::path::{Path, PathBuf};
use thiserror::Error;

/// A manifest's `feature_names`: a non-empty list of strings (grid and graph datasets).
pub(crate) fn feature_names(root: &json::Located<'_>) -> Result<Vec<String>, IoError> {
    let node = root.get("feature_names")?;
    let names: Vec<String> = node
        .items()?
        .iter()
        .map(|n| n.str().map(str::to_string))
        .collect::<Result<_, _>>()?;
    if names.is_empty() {
        return Err(node.err("at least one feature is needed"));
    }
    Ok(names)
}

/// An input or output problem, always naming the file.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum IoError {
    #[error("{}: cannot read: {cause}", path.display())]
    /// A file could not be read.
    Read {
        /// The file.
        path: PathBuf,
        /// (Not a `source`: the message already says it, and chains would say it twice.)
        cause: std::io::Error,
    },
    #[error("{}: cannot write: {cause}", path.display())]
    /// A file could not be written.
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        cause: std::io::Error,
    },
    #[error("{}: not valid JSON for this format: {cause}", path.display())]
    /// A file is not JSON of the expected shape.
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's error.
        cause: serde_json::Error,
    },
    #[error("{}: {field}: {message}", path.display())]
    /// A field of a file holds a value that is not allowed.
    Invalid {
        /// The file.
        path: PathBuf,
        /// The field, as a path inside the file.
        field: String,
        /// What is wrong with it.
        message: String,
    },
}

impl IoError {
    /// A validation failure at `field` (e.g. `maps[2].paths[0][5]`).
    pub fn invalid(path: &Path, field: impl Into<String>, message: impl Into<String>) -> Self {
        IoError::Invalid {
            path: path.to_path_buf(),
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Reads a whole file.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, IoError> {
    std::fs::read(path).map_err(|cause| IoError::Read {
        path: path.to_path_buf(),
        cause,
    })
}

/// Parses JSON with the file named in the error.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, IoError> {
    parse_json(&read_bytes(path)?, path)
}

/// Parses JSON bytes said to come from `path` (named in errors).
pub fn parse_json<T: serde::de::DeserializeOwned>(bytes: &[u8], path: &Path) -> Result<T, IoError> {
    serde_json::from_slice(bytes).map_err(|cause| IoError::Json {
        path: path.to_path_buf(),
        cause,
    })
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, flushed, then renamed
/// over the target, so a reader never sees a half-written file and a killed writer leaves
/// the old file intact.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    use std::io::Write;
    let err = |cause| IoError::Write {
        path: path.to_path_buf(),
        cause,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let mut f = std::fs::File::create(&tmp).map_err(err)?;
    f.write_all(bytes).map_err(err)?;
    f.sync_all().map_err(err)?;
    drop(f);
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        err(e)
    })
}

/// Checks, before any work, that [`write_atomic`] will be able to write `path`: its folder
/// exists and a file can be created in it (a probe file is created and removed), and `path`
/// is not a folder. The error is the one the write itself would give.
pub fn check_writable(path: &Path) -> Result<(), IoError> {
    let err = |cause| IoError::Write {
        path: path.to_path_buf(),
        cause,
    };
    if path.is_dir() {
        return Err(err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "is a folder",
        )));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let probe = dir.join(format!(".mmp-write-check.{}.tmp", std::process::id()));
    std::fs::File::create(&probe).map_err(err)?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Serialises `value` as pretty JSON and writes it atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), IoError> {
    let mut bytes = serde_json::to_vec_pretty(value).expect("serialising to memory cannot fail");
    bytes.push(b'\n');
    write_atomic(path, &bytes)
}
