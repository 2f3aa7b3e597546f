//! `--log FILE`: one JSON line per iteration (`mmp train`) or round (`mmp interactive`).

use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A JSON-lines log, flushed line by line so that it can be followed while the run goes on;
/// a failed write is kept and reported by [`JsonLines::finish`].
pub struct JsonLines {
    path: PathBuf,
    writer: std::io::BufWriter<std::fs::File>,
    failed: bool,
}

impl JsonLines {
    /// Creates the file, or appends to it (a resumed run).
    pub fn open(path: &Path, append: bool) -> Result<Self> {
        let f = std::fs::OpenOptions::new()
            .create(true)
            .write(true)
            .append(append)
            .truncate(!append)
            .open(path)
            .with_context(|| format!("{}: cannot create the log file", path.display()))?;
        Ok(JsonLines {
            path: path.to_path_buf(),
            writer: std::io::BufWriter::new(f),
            failed: false,
        })
    }

    /// Writes one line; `false` once a write has failed (nothing more is written).
    pub fn write(&mut self, record: &impl serde::Serialize) -> bool {
        if !self.failed {
            let line = serde_json::to_string(record).unwrap_or_default();
            self.failed = writeln!(self.writer, "{line}")
                .and_then(|_| self.writer.flush())
                .is_err();
        }
        !self.failed
    }

    /// The error of a failed write, if any.
    pub fn finish(&mut self) -> Result<()> {
        if self.failed {
            anyhow::bail!("{}: cannot write the log", self.path.display());
        }
        self.writer
            .flush()
            .with_context(|| format!("{}: cannot write the log", self.path.display()))
    }
}
