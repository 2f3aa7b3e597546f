//! Library errors as Python exceptions, in Python's words (keyword arguments, not flags).

use mmp::io::IoError;
use mmp::train::TrainError;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;

pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

pub(crate) fn io_error(e: IoError) -> PyErr {
    match e {
        IoError::Read { .. } | IoError::Write { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// The keyword argument of `mmp.train` that sets the library option `name`.
pub(crate) fn kwarg(name: &str) -> &str {
    match name {
        "lambda" => "lam",
        "algorithm" => "algo",
        n => n,
    }
}

/// A training error in Python's words: options named by their keyword argument.
pub(crate) fn train_error(e: TrainError) -> PyErr {
    match e {
        TrainError::Io(io) => io_error(io),
        TrainError::Config { option, message } => {
            value_error(format!("{}: {message}", kwarg(option)))
        }
        TrainError::Learn(mmp::learn::LearnError::Param { name, message }) => {
            value_error(format!("{}: {message}", kwarg(name)))
        }
        e => value_error(e),
    }
}
