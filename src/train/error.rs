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
        /// The option, by field name (`lambda`, `latent_rounds`).
        option: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// A learner's failure on one grid path, located in the dataset.
    #[error("maps[{map}].paths[{path}]: {message}")]
    Path {
        /// The map, in manifest order.
        map: usize,
        /// The path of that map.
        path: usize,
        /// What went wrong.
        message: String,
    },
    /// A learner's failure on one route of a graph dataset.
    #[error("graphs[{graph}].routes[{route}]: {message}")]
    Route {
        /// The graph, in manifest order.
        graph: usize,
        /// The route of that graph.
        route: usize,
        /// What went wrong.
        message: String,
    },
    #[error(transparent)]
    /// A learner's failure that no example of the dataset is to blame for.
    Learn(#[from] LearnError),
    /// A checkpoint that does not fit this dataset or configuration.
    #[error("checkpoint: {field}: {message}")]
    Checkpoint {
        /// The checkpoint field at fault.
        field: &'static str,
        /// What is wrong with it.
        message: String,
    },
    #[error(transparent)]
    /// A dataset or output file could not be read or written.
    Io(#[from] IoError),
    /// A waypoint route on a graph that cannot be completed (an unreachable waypoint, a
    /// completion through its goal).
    #[error("graphs[{graph}].waypoints[{demo}]: {message}")]
    GraphWaypoints {
        /// The graph, in manifest order.
        graph: usize,
        /// The waypoint route of that graph.
        demo: usize,
        /// What went wrong.
        message: String,
    },
    /// A waypoint demonstration that cannot be completed (e.g. an unreachable waypoint).
    #[error("maps[{map}].waypoints[{demo}]: {message}")]
    Waypoints {
        /// The map, in manifest order.
        map: usize,
        /// The waypoint demonstration of that map.
        demo: usize,
        /// What went wrong.
        message: String,
    },
}

pub(crate) fn config_error(option: &'static str, message: impl Into<String>) -> TrainError {
    TrainError::Config {
        option,
        message: message.into(),
    }
}
