//! `mmp.dagger` and `mmp.coactive`: the library's interactive loops with the simulated
//! expert (grid maps and road networks), the GIL released, each round passed to an optional Python callback (which stops
//! the run by returning `False`), Ctrl-C honoured between rounds.

use crate::{dataset_of, value_error, PyConfig, PyModel};
use mmp::learn::Control;
use mmp::nav::interactive::{
    coactive_dataset, dagger_dataset, CoactiveConfig, DaggerConfig, DaggerQueries, InteractiveError,
};
use mmp::train::Dataset;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;

/// The grid or graph datasets behind `dataset` and `test` (a `ValueError` for tabular data
/// and other objects; a test set of another kind is refused by the library).
fn interactive_data(
    dataset: &Bound<'_, PyAny>,
    test: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Arc<Dataset>, Option<Arc<Dataset>>)> {
    let of = |obj: &Bound<'_, PyAny>, what: &str| -> PyResult<Arc<Dataset>> {
        let d = dataset_of(obj)?;
        if matches!(*d, Dataset::Tabular(_)) {
            return Err(value_error(format!(
                "{what}: interactive learning takes grid or graph datasets"
            )));
        }
        Ok(d)
    };
    let train = of(dataset, "dataset")?;
    let test = test.map(|t| of(t, "test")).transpose()?;
    Ok((train, test))
}

fn interactive_error(e: InteractiveError) -> PyErr {
    match e {
        InteractiveError::Train(t) => crate::train_error(t),
        e => value_error(e),
    }
}

/// Calls `callback(round as a dict)` with the GIL; `Stop` on a falsy return other than
/// `None` (`False`, `np.False_`), an exception or Ctrl-C
/// (the error is kept for the caller to raise).
fn report<T: serde::Serialize>(
    callback: &Option<Py<PyAny>>,
    round: &T,
    error: &mut Option<PyErr>,
) -> Control {
    let result = Python::attach(|py| -> PyResult<bool> {
        py.check_signals()?;
        let Some(cb) = callback else {
            return Ok(true);
        };
        let text = serde_json::to_string(round).map_err(value_error)?;
        let d = py.import("json")?.call_method1("loads", (text,))?;
        let d: Bound<'_, PyDict> = d.cast_into()?;
        let out = cb.bind(py).call1((d,))?;
        crate::continues(&out)
    });
    match result {
        Ok(true) => Control::Continue,
        Ok(false) => Control::Stop,
        Err(e) => {
            *error = Some(e);
            Control::Stop
        }
    }
}

fn rounds_list<T: serde::Serialize>(py: Python<'_>, rounds: &[T]) -> PyResult<Py<PyAny>> {
    let text = serde_json::to_string(rounds).map_err(value_error)?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

/// DAgger (see `mmp.dagger`): returns (model, rounds).
#[pyfunction]
#[pyo3(signature = (dataset, test=None, rounds=5, every=8, config=None, baseline=true, seed=1, callback=None, queries="fresh", candidates=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn dagger_py(
    py: Python<'_>,
    dataset: &Bound<'_, PyAny>,
    test: Option<&Bound<'_, PyAny>>,
    rounds: usize,
    every: usize,
    config: Option<&PyConfig>,
    baseline: bool,
    seed: u64,
    callback: Option<Py<PyAny>>,
    queries: &str,
    candidates: Option<usize>,
) -> PyResult<(PyModel, Py<PyAny>)> {
    let queries: DaggerQueries = queries.parse().map_err(|e: mmp::names::UnknownName| {
        pyo3::exceptions::PyValueError::new_err(e.to_string())
    })?;
    let (train, test) = interactive_data(dataset, test)?;
    let c = DaggerConfig {
        rounds,
        every,
        train: config.map(|c| c.inner.clone()).unwrap_or_default(),
        baseline,
        seed,
        queries,
        candidates,
    };
    c.train
        .validate_for_kind(train.kind())
        .map_err(crate::train_error)?;
    let mut error = None;
    let out = py.detach(|| {
        let mut progress =
            |r: &mmp::nav::interactive::DaggerRound| report(&callback, r, &mut error);
        dagger_dataset(&train, test.as_deref(), &c, &mut progress)
    });
    if let Some(e) = error {
        return Err(e);
    }
    let out = out.map_err(interactive_error)?;
    Ok((PyModel { inner: out.model }, rounds_list(py, &out.rounds)?))
}

/// Coactive learning (see `mmp.coactive`): returns (model, rounds).
#[pyfunction]
#[pyo3(signature = (dataset, rounds=200, window=16, step=0.1, seed=1, callback=None, test=None, normalized=false, averaged=true, signed_weights=false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn coactive_py(
    py: Python<'_>,
    dataset: &Bound<'_, PyAny>,
    rounds: usize,
    window: usize,
    step: f64,
    seed: u64,
    callback: Option<Py<PyAny>>,
    test: Option<&Bound<'_, PyAny>>,
    normalized: bool,
    averaged: bool,
    signed_weights: bool,
) -> PyResult<(PyModel, Py<PyAny>)> {
    let (train, test) = interactive_data(dataset, test)?;
    let c = CoactiveConfig {
        rounds,
        window,
        step,
        normalized,
        averaged,
        seed,
        signed_weights,
        ..CoactiveConfig::default()
    };
    let mut error = None;
    let out = py.detach(|| {
        let mut progress =
            |r: &mmp::nav::interactive::CoactiveRound| report(&callback, r, &mut error);
        coactive_dataset(&train, test.as_deref(), &c, &mut progress)
    });
    if let Some(e) = error {
        return Err(e);
    }
    let out = out.map_err(interactive_error)?;
    Ok((PyModel { inner: out.model }, rounds_list(py, &out.rounds)?))
}
