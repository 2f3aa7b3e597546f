//! The pieces `mmp.distributed` runs on Dask: the dataset header the driver reads, the
//! shards the workers build and plan (GIL released), and the driver's training loop, which
//! is the library's `train_remote` with a Python function as its transport.

use crate::{
    dataset_of, io_error, train_error, value_error, PyConfig, PyGridData, PyModel, PyObserver,
    PyTabularData,
};
use mmp::data::GridDataset;
use mmp::learn::{Augmented, PolicyGap};
use mmp::model::Model;
use mmp::train::remote::{
    graph_part, tabular_part, train_remote, DatasetHeader, RemoteExamples, RemoteOracle, Shard,
};
use mmp::train::{Dataset, TrainError};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use std::ops::Range;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::Mutex;

/// What the driver knows of a dataset without its maps.
#[pyclass(name = "Header", module = "mmp._mmp", frozen)]
pub(crate) struct PyHeader {
    inner: DatasetHeader,
}

#[pymethods]
impl PyHeader {
    /// The header of a dataset file (a grid manifest's JSON only).
    #[staticmethod]
    fn read(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let inner = py.detach(|| DatasetHeader::read(&path)).map_err(io_error)?;
        Ok(PyHeader { inner })
    }

    /// The header of a dataset in memory.
    #[staticmethod]
    fn of(dataset: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(PyHeader {
            inner: DatasetHeader::of(&*dataset_of(dataset)?),
        })
    }

    /// "grid", "tabular" or "graph".
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind.name()
    }

    /// What the parts are: "maps" (grid), "examples" (tabular) or "routes" (graph: one
    /// large graph splits over shards by its routes).
    #[getter]
    fn part_noun(&self) -> &'static str {
        self.inner.part_noun()
    }

    /// Examples in each part (paths per grid map, 1 per tabular example, 1 per route).
    #[getter]
    fn examples_per_part(&self) -> Vec<usize> {
        self.inner.examples_per_part.clone()
    }

    /// Up to `n` contiguous (start, end) ranges of parts with about equal numbers of examples.
    fn split(&self, n: usize) -> Vec<(usize, usize)> {
        self.inner
            .split(n)
            .into_iter()
            .map(|r| (r.start, r.end))
            .collect()
    }

    /// Raises `ValueError` unless `config` can be trained on this data remotely.
    fn check(&self, config: &PyConfig) -> PyResult<()> {
        self.inner.check(&config.inner).map_err(train_error)
    }
}

/// Parts `start..end` of a dataset in memory (maps share their arrays).
#[pyfunction]
pub(crate) fn dataset_part(
    dataset: &Bound<'_, PyAny>,
    start: usize,
    end: usize,
) -> PyResult<Py<PyAny>> {
    let py = dataset.py();
    let part = match &*dataset_of(dataset)? {
        Dataset::Grid(g) => {
            if start >= end || end > g.maps.len() {
                return Err(value_error(format!(
                    "part {start}..{end}: not a non-empty range of the {} maps",
                    g.maps.len()
                )));
            }
            let maps = g.maps[start..end].to_vec();
            let ds = GridDataset::new_part(start, g.feature_names.clone(), g.connectivity, maps)
                .map_err(value_error)?;
            return Ok(PyGridData {
                inner: Arc::new(Dataset::Grid(ds)),
            }
            .into_pyobject(py)?
            .into_any()
            .unbind());
        }
        Dataset::Tabular(t) => tabular_part(t.clone(), start..end).map_err(value_error)?,
        Dataset::Graph(g) => {
            let ds = graph_part(g.clone(), start..end).map_err(value_error)?;
            return Ok(crate::data::PyGraphData {
                inner: Arc::new(Dataset::Graph(ds)),
            }
            .into_pyobject(py)?
            .into_any()
            .unbind());
        }
    };
    Ok(PyTabularData {
        inner: Arc::new(Dataset::Tabular(part)),
    }
    .into_pyobject(py)?
    .into_any()
    .unbind())
}

/// Parts of a dataset with their examples, built on a worker.
#[pyclass(name = "Shard", module = "mmp._mmp", frozen)]
pub(crate) struct PyShard {
    inner: Shard,
}

fn range(start: usize, end: usize) -> PyResult<Range<usize>> {
    if start >= end {
        return Err(value_error(format!("part {start}..{end} is empty")));
    }
    Ok(start..end)
}

#[pymethods]
impl PyShard {
    /// Reads parts `start..end` of the dataset file at `path` (only those maps' arrays) and
    /// builds their examples for `config`; `first_example` is the index of the first one in
    /// the whole dataset.
    #[staticmethod]
    fn read(
        py: Python<'_>,
        path: PathBuf,
        start: usize,
        end: usize,
        first_example: usize,
        config: &PyConfig,
    ) -> PyResult<Self> {
        let parts = range(start, end)?;
        let inner = py
            .detach(|| Shard::read(&path, parts, first_example, &config.inner))
            .map_err(train_error)?;
        Ok(PyShard { inner })
    }

    /// The shard of `part` (parts `start..end` of a larger dataset, from `dataset_part`).
    #[staticmethod]
    fn of(
        py: Python<'_>,
        part: &Bound<'_, PyAny>,
        start: usize,
        end: usize,
        first_example: usize,
        config: &PyConfig,
    ) -> PyResult<Self> {
        let data = dataset_of(part)?;
        let parts = range(start, end)?;
        let inner = py
            .detach(|| Shard::new(&data, parts, first_example, &config.inner))
            .map_err(train_error)?;
        Ok(PyShard { inner })
    }

    #[getter]
    fn n_examples(&self) -> usize {
        self.inner.n_examples()
    }

    /// (β per example, expert feature counts n×d).
    fn constants<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let counts = self.inner.expert_counts();
        let d = counts.first().map_or(0, Vec::len);
        let flat: Vec<f64> = counts.into_iter().flatten().collect();
        let counts =
            Array2::from_shape_vec((flat.len() / d.max(1), d), flat).map_err(value_error)?;
        Ok((
            self.inner.example_weights().into_pyarray(py).into_any(),
            counts.into_pyarray(py).into_any(),
        ))
    }

    /// Loss-augmented plans at `w`: (values n, losses n, feature counts n×d), GIL released.
    #[allow(clippy::type_complexity)]
    fn plan<'py>(
        &self,
        py: Python<'py>,
        w: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let w = w.as_array().to_vec();
        let plans = py.detach(|| self.inner.plan(&w)).map_err(train_error)?;
        let d = w.len();
        let values: Vec<f64> = plans.iter().map(|p| p.value).collect();
        let losses: Vec<f64> = plans.iter().map(|p| p.loss).collect();
        let mut counts = Vec::with_capacity(plans.len() * d);
        for p in &plans {
            if p.feature_counts.len() != d {
                return Err(value_error("plan: feature counts of another dimension"));
            }
            counts.extend_from_slice(&p.feature_counts);
        }
        let counts = Array2::from_shape_vec((plans.len(), d), counts).map_err(value_error)?;
        Ok((
            values.into_pyarray(py).into_any(),
            losses.into_pyarray(py).into_any(),
            counts.into_pyarray(py).into_any(),
        ))
    }

    /// Tabular shards: (agreement, max_gap, mean_gap) per example under `model`.
    fn policy_gaps(&self, py: Python<'_>, model: &PyModel) -> PyResult<Vec<(f64, f64, f64)>> {
        let gaps = py
            .detach(|| self.inner.policy_gaps(&model.inner))
            .map_err(train_error)?;
        Ok(gaps
            .into_iter()
            .map(|g| (g.agreement, g.max_gap, g.mean_gap))
            .collect())
    }
}

/// The driver's transport: `plan(w)` and `gaps(model)` are Python functions (Dask rounds).
struct PyRemote {
    plan: Py<PyAny>,
    gaps: Py<PyAny>,
    n: usize,
    error: Mutex<Option<PyErr>>,
}

impl PyRemote {
    fn fail(&self, e: PyErr) -> TrainError {
        let message = Python::attach(|py| e.value(py).to_string());
        if let Ok(mut slot) = self.error.lock() {
            slot.get_or_insert(e);
        }
        TrainError::Config {
            option: "remote",
            message,
        }
    }
}

impl RemoteOracle for PyRemote {
    fn plan(&self, w: &[f64]) -> Result<Vec<Augmented>, TrainError> {
        let result = Python::attach(|py| -> PyResult<Vec<Augmented>> {
            let out = self.plan.bind(py).call1((w.to_vec().into_pyarray(py),))?;
            let (values, losses, counts): (
                PyReadonlyArray1<'_, f64>,
                PyReadonlyArray1<'_, f64>,
                PyReadonlyArray2<'_, f64>,
            ) = out.extract()?;
            let (values, losses, counts) =
                (values.as_array(), losses.as_array(), counts.as_array());
            if values.len() != self.n
                || losses.len() != self.n
                || counts.shape() != [self.n, w.len()]
            {
                return Err(value_error(format!(
                    "plan: expected {} values, losses and {}×{} counts, got {}, {} and {:?}",
                    self.n,
                    self.n,
                    w.len(),
                    values.len(),
                    losses.len(),
                    counts.shape()
                )));
            }
            Ok((0..self.n)
                .map(|i| Augmented {
                    value: values[i],
                    loss: losses[i],
                    feature_counts: counts.row(i).to_vec(),
                })
                .collect())
        });
        result.map_err(|e| self.fail(e))
    }

    fn policy_gaps(&self, model: &Model) -> Result<Vec<PolicyGap>, TrainError> {
        let result = Python::attach(|py| -> PyResult<Vec<PolicyGap>> {
            let m = PyModel {
                inner: model.clone(),
            };
            let out: Vec<(f64, f64, f64)> = self.gaps.bind(py).call1((m,))?.extract()?;
            Ok(out
                .into_iter()
                .map(|(agreement, max_gap, mean_gap)| PolicyGap {
                    agreement,
                    max_gap,
                    mean_gap,
                })
                .collect())
        });
        result.map_err(|e| self.fail(e))
    }
}

/// Trains on data planned by `plan(w)` (see `mmp.distributed`): `weights` and `counts` are
/// every example's β and expert feature counts, in dataset order.
#[pyfunction]
#[pyo3(signature = (header, weights, counts, config, plan, gaps, callback=None, checkpoint=None, checkpoint_every=10, resume=None, label="<distributed>"))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn train_remote_py(
    py: Python<'_>,
    header: &PyHeader,
    weights: PyReadonlyArray1<'_, f64>,
    counts: PyReadonlyArray2<'_, f64>,
    config: &PyConfig,
    plan: Py<PyAny>,
    gaps: Py<PyAny>,
    callback: Option<Py<PyAny>>,
    checkpoint: Option<PathBuf>,
    checkpoint_every: usize,
    resume: Option<PathBuf>,
    label: &str,
) -> PyResult<PyModel> {
    let examples = RemoteExamples {
        weights: weights.as_array().to_vec(),
        expert_counts: counts
            .as_array()
            .rows()
            .into_iter()
            .map(|r| r.to_vec())
            .collect(),
    };
    let checkpoints = crate::config::checkpointing(checkpoint, checkpoint_every, resume)?;
    let remote = PyRemote {
        plan,
        gaps,
        n: examples.weights.len(),
        error: Mutex::new(None),
    };
    let mut observer = PyObserver::new(callback);
    let config = &config.inner;
    let result = py.detach(|| {
        checkpoints.run(config, label, &mut observer, |resume, obs| {
            train_remote(&header.inner, &examples, config, resume, &remote, obs)
        })
    });
    if let Some(e) = remote.error.into_inner().ok().flatten() {
        return Err(e);
    }
    crate::trained_model(result, observer)
}
