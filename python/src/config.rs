//! The training configuration, checkpoints, and `train`.

use crate::data::dataset_of;
use crate::errors::io_error;
use crate::errors::train_error;
use crate::errors::value_error;
use crate::model::PyModel;
use crate::observe::wait_on;
use crate::observe::PyObserver;
use mmp::learn::subgradient::StepRule;
use mmp::train::{Algorithm, FlatOptions, TrainConfig, TrainError};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use std::path::PathBuf;

/// `mmp._convert.NAME(*args)`: the Python API's one argument-conversion layer, used by the
/// extension's methods too.
pub(crate) fn convert<'py>(
    py: Python<'py>,
    name: &str,
    args: impl pyo3::call::PyCallArgs<'py>,
) -> PyResult<Bound<'py, PyAny>> {
    py.import("mmp._convert")?.getattr(name)?.call1(args)
}

/// A (row, col) argument through `mmp._convert.cell`.
pub(crate) fn cell_arg(
    py: Python<'_>,
    value: &Bound<'_, PyAny>,
    name: &str,
) -> PyResult<(usize, usize)> {
    let (r, c): (i64, i64) = convert(py, "cell", (value, name))?.extract()?;
    Ok((r as usize, c as usize))
}

/// A training configuration (see `mmp.train` for the parameters; `None` keeps `mmp train`'s
/// default). Checked against the data when training starts.
#[pyclass(name = "Config", module = "mmp._mmp", frozen)]
#[derive(Clone)]
pub(crate) struct PyConfig {
    /// The configuration, its learner the given one or (none given) the bundle method.
    pub(crate) inner: TrainConfig,
    /// The learner's options as given, for [`PyConfig::for_data`].
    flat: FlatOptions,
}

impl PyConfig {
    /// The configuration for `data`: no learner given, the data's default
    /// ([`mmp::train::default_algorithm`]).
    pub(crate) fn for_data(&self, data: &mmp::train::Dataset) -> PyResult<TrainConfig> {
        Ok(TrainConfig {
            learner: self.flat.learner_for(data).map_err(train_error)?,
            ..self.inner.clone()
        })
    }
}

#[pymethods]
impl PyConfig {
    #[new]
    #[pyo3(signature = (algo=None, lam=None, loss=None, loss_scale=None, iterations=None, horizon=None, tolerance=None, threads=None, seed=None, step=None, mode=None, select=false, signed_weights=None))]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        algo: Option<&str>,
        lam: Option<f64>,
        loss: Option<&str>,
        loss_scale: Option<f64>,
        iterations: Option<usize>,
        horizon: Option<usize>,
        tolerance: Option<f64>,
        threads: Option<usize>,
        seed: Option<u64>,
        step: Option<&str>,
        mode: Option<&str>,
        select: bool,
        signed_weights: Option<bool>,
    ) -> PyResult<Self> {
        let parsed = |option: &str, e: String| value_error(format!("{option}: {e}"));
        let flat = FlatOptions {
            algorithm: algo
                .map(|a| a.parse::<Algorithm>())
                .transpose()
                .map_err(|e| parsed("algo", e.to_string()))?,
            lambda: lam,
            iterations,
            tolerance,
            step: step
                .map(|s| s.parse::<StepRule>())
                .transpose()
                .map_err(|e| parsed("step", e.to_string()))?,
            mode: mode
                .map(|m| m.parse::<mmp::learn::subgradient::Mode>())
                .transpose()
                .map_err(|e| parsed("mode", e.to_string()))?,
            seed,
            ..Default::default()
        };
        let learner = flat.learner().map_err(train_error)?;
        let inner = TrainConfig {
            learner,
            loss: TrainConfig::loss_named(loss, None).map_err(train_error)?,
            loss_scale,
            horizon,
            threads,
            select: select.then(mmp::train::SelectConfig::default),
            signed_weights,
            ..Default::default()
        };
        Ok(PyConfig { inner, flat })
    }

    #[getter]
    pub(crate) fn iterations(&self) -> usize {
        self.inner.learner.iterations()
    }
}

/// The library's checkpointing for a Python call: `checkpoint_every` ≥ 1 and the file
/// writable (both checked before any work), `resume` read (file errors as `OSError`).
pub(crate) fn checkpointing(
    path: Option<PathBuf>,
    every: usize,
    resume: Option<PathBuf>,
) -> PyResult<mmp::train::Checkpointing> {
    let resume = match resume {
        Some(p) => Some(mmp::train::Checkpoint::read(&p).map_err(|e| match e {
            TrainError::Io(io) => io_error(io),
            e => value_error(format!("{}: {e}", p.display())),
        })?),
        None => None,
    };
    mmp::train::Checkpointing::new(path.as_deref(), every, resume).map_err(train_error)
}

/// The model of a training run, or its Python exception: the observer's own error (a
/// callback's exception, Ctrl-C) first, then the library's.
pub(crate) fn trained_model(
    result: Result<mmp::train::Trained, TrainError>,
    observer: PyObserver,
) -> PyResult<PyModel> {
    if let Some(e) = observer.error {
        return Err(e);
    }
    match result {
        Ok(t) => {
            // the library's advice about the model, as Python warnings
            Python::attach(|py| -> PyResult<()> {
                let warnings = py.import("warnings")?;
                for advice in t.advice() {
                    warnings.call_method1(
                        "warn",
                        (
                            advice.to_string(),
                            py.get_type::<pyo3::exceptions::PyUserWarning>(),
                            3,
                        ),
                    )?;
                }
                Ok(())
            })?;
            Ok(PyModel { inner: t.model })
        }
        Err(TrainError::Learn(mmp::learn::LearnError::Interrupted(_))) => {
            Err(PyKeyboardInterrupt::new_err("training interrupted"))
        }
        Err(e) => Err(train_error(e)),
    }
}

/// Trains a model on one machine.
#[pyfunction]
#[pyo3(signature = (dataset, config, callback=None, checkpoint=None, checkpoint_every=10, resume=None))]
pub(crate) fn train(
    py: Python<'_>,
    dataset: &Bound<'_, PyAny>,
    config: &PyConfig,
    callback: Option<Py<PyAny>>,
    checkpoint: Option<PathBuf>,
    checkpoint_every: usize,
    resume: Option<PathBuf>,
) -> PyResult<PyModel> {
    let data = dataset_of(dataset)?;
    let config = &config.for_data(&data)?;
    let checkpoints = checkpointing(checkpoint, checkpoint_every, resume)?;
    let mut observer = PyObserver::new(callback);
    let interrupt = observer.interrupt.clone();
    let (result, signal) = wait_on(py, &interrupt, || {
        mmp::train::Training::new(&data, config)
            .checkpoints(checkpoints)
            .label("<python>")
            .run(&mut observer)
    });
    if let Some(e) = signal {
        return Err(e);
    }
    trained_model(result, observer)
}
