//! Why training failed: [`TrainError`], in the library's own words (options by field).

use crate::io::IoError;
use crate::learn::LearnError;
use thiserror::Error;

/// Why training failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum TrainError {
    /// An option out of range, or one the chosen learner or data would ignore.
    #[error("{option}: {message}")]
    Config {
        option: &'static str,
        message: String,
    },
    /// A learner's failure on one grid path, located in the dataset.
    #[error("maps[{map}].paths[{path}]: {message}")]
    Path {
        map: usize,
        path: usize,
        message: String,
    },
    #[error(transparent)]
    Learn(#[from] LearnError),
    /// A checkpoint that does not fit this dataset or configuration.
    #[error("checkpoint: {field}: {message}")]
    Checkpoint {
        field: &'static str,
        message: String,
    },
    #[error(transparent)]
    Io(#[from] IoError),
    /// A waypoint demonstration that cannot be completed (e.g. an unreachable waypoint).
    #[error("maps[{map}].waypoints[{demo}]: {message}")]
    Waypoints {
        map: usize,
        demo: usize,
        message: String,
    },
}

pub(crate) fn config_error(option: &'static str, message: impl Into<String>) -> TrainError {
    TrainError::Config {
        option,
        message: message.into(),
    }
}
