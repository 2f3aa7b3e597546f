//! `mmp._mmp`: the Python extension. A thin shell over the `mmp` library: NumPy arrays in
//! and out, library errors turned into `ValueError` (bad input) or `OSError` (files), the GIL
//! released while training and planning. The public Python API is `python/mmp/__init__.py`.

use mmp::data::{GridDataset, GridRecord};
use mmp::io::IoError;
use mmp::learn::subgradient::StepRule;
use mmp::learn::GridMap;
use mmp::learn::{Control, IterationRecord, Observer};
use mmp::mdp::{Features, MdpBuilder};
use mmp::model::{Model, ModelKind};
use mmp::plan::{Connectivity, GridPlanner, GridSearch, Planner, ValueIteration};
use mmp::train::{Algorithm, Dataset, LossChoice, TrainConfig, TrainError};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArrayDyn};
use numpy::{PyUntypedArrayMethods, ToPyArray};
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

mod distributed;
mod interactive;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn io_error(e: IoError) -> PyErr {
    match e {
        IoError::Read { .. } | IoError::Write { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// The keyword argument of `mmp.train` that sets the library option `name`.
fn kwarg(name: &str) -> &str {
    match name {
        "lambda" => "lam",
        "algorithm" => "algo",
        n => n,
    }
}

/// A training error in Python's words: options named by their keyword argument.
fn train_error(e: TrainError) -> PyErr {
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

/// The features of one map, `(H, W, d)` float32 or float64, copied once into the library's
/// cell-major `f32` block.
fn feature_block(a: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<usize>, Vec<f32>)> {
    if let Ok(a) = a.extract::<PyReadonlyArrayDyn<'_, f32>>() {
        let shape = a.shape().to_vec();
        let data = match a.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => a.as_array().iter().copied().collect(),
        };
        return Ok((shape, data));
    }
    if let Ok(a) = a.extract::<PyReadonlyArrayDyn<'_, f64>>() {
        let shape = a.shape().to_vec();
        let data = a.as_array().iter().map(|&v| v as f32).collect();
        return Ok((shape, data));
    }
    Err(PyValueError::new_err(format!(
        "{what}: expected a float32 or float64 NumPy array"
    )))
}

fn grid_map(
    features: &Bound<'_, PyAny>,
    blocked: Option<PyReadonlyArrayDyn<'_, bool>>,
    what: &str,
) -> PyResult<GridMap> {
    let (shape, data) = feature_block(features, &format!("{what}.features"))?;
    if shape.len() != 3 {
        return Err(PyValueError::new_err(format!(
            "{what}.features: expected an array of shape (H, W, d), got {} dimensions {shape:?}",
            shape.len()
        )));
    }
    let mask = match blocked {
        Some(b) => {
            if b.shape() != [shape[0], shape[1]] {
                return Err(PyValueError::new_err(format!(
                    "{what}.blocked: shape {:?} differs from the map's ({}, {})",
                    b.shape(),
                    shape[0],
                    shape[1]
                )));
            }
            Some(b.as_array().iter().copied().collect())
        }
        None => None,
    };
    GridMap::new(shape[0], shape[1], shape[2], data, mask)
        .map_err(|e| PyValueError::new_err(format!("{what}.features: {e}")))
}

fn connectivity(k: u32) -> PyResult<Connectivity> {
    Connectivity::from_count(k)
        .ok_or_else(|| PyValueError::new_err(format!("connectivity {k}: must be 4 or 8")))
}

/// `maps[k].{field}`: lists of N×2 (row, col) cells, checked for shape and sign (the
/// library checks the rest).
fn cell_lists(
    what: &str,
    field: &str,
    lists: &[PyReadonlyArray2<'_, i64>],
    map: &GridMap,
) -> PyResult<Vec<Vec<(usize, usize)>>> {
    let mut out = Vec::with_capacity(lists.len());
    for (p, list) in lists.iter().enumerate() {
        let a = list.as_array();
        if a.ncols() != 2 {
            return Err(PyValueError::new_err(format!(
                "{what}.{field}[{p}]: expected N×2 (row, col) cells, got shape {:?}",
                a.shape()
            )));
        }
        let mut cells = Vec::with_capacity(a.nrows());
        for (i, rc) in a.rows().into_iter().enumerate() {
            if rc[0] < 0 || rc[1] < 0 {
                return Err(PyValueError::new_err(format!(
                    "{what}.{field}[{p}][{i}]: cell ({}, {}) is outside the {}×{} map",
                    rc[0],
                    rc[1],
                    map.rows(),
                    map.cols()
                )));
            }
            cells.push((rc[0] as usize, rc[1] as usize));
        }
        out.push(cells);
    }
    Ok(out)
}

/// A grid dataset (`mmp-grid/1`) in memory.
#[pyclass(name = "GridData", module = "mmp._mmp", frozen)]
struct PyGridData {
    inner: Arc<Dataset>,
}

/// A tabular dataset (`mmp-tabular/1`) in memory.
#[pyclass(name = "TabularData", module = "mmp._mmp", frozen)]
struct PyTabularData {
    inner: Arc<Dataset>,
}

#[pymethods]
impl PyGridData {
    /// Builds a checked dataset from per-map arrays (see `mmp.GridDataset`).
    #[new]
    #[pyo3(signature = (feature_names, connectivity, features, paths, blocked, weights, true_costs, waypoints=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        feature_names: Vec<String>,
        connectivity: u32,
        features: Vec<Bound<'_, PyAny>>,
        paths: Vec<Vec<PyReadonlyArray2<'_, i64>>>,
        blocked: Vec<Option<PyReadonlyArrayDyn<'_, bool>>>,
        weights: Vec<f64>,
        true_costs: Vec<Option<PyReadonlyArray2<'_, f64>>>,
        waypoints: Option<Vec<Vec<PyReadonlyArray2<'_, i64>>>>,
    ) -> PyResult<Self> {
        let conn = self::connectivity(connectivity)?;
        let n = features.len();
        let wps = waypoints;
        if [paths.len(), blocked.len(), weights.len(), true_costs.len()] != [n; 4]
            || wps.as_ref().is_some_and(|w| w.len() != n)
        {
            return Err(value_error("one entry per map is needed in every list"));
        }
        let mut maps = Vec::with_capacity(n);
        let parts = features
            .iter()
            .zip(paths)
            .zip(blocked)
            .zip(weights)
            .zip(true_costs);
        for (k, ((((f, ps), b), weight), tc)) in parts.enumerate() {
            let what = format!("maps[{k}]");
            let map = Arc::new(grid_map(f, b, &what)?);
            let cells_of = cell_lists(&what, "paths", &ps, &map)?;
            let waypoints = match &wps {
                Some(w) => cell_lists(&what, "waypoints", &w[k], &map)?,
                None => Vec::new(),
            };
            let true_cost = match tc {
                Some(t) => {
                    if t.shape() != [map.rows(), map.cols()] {
                        return Err(PyValueError::new_err(format!(
                            "{what}.true_cost: shape {:?} differs from the map's ({}, {})",
                            t.shape(),
                            map.rows(),
                            map.cols()
                        )));
                    }
                    Some(t.as_array().iter().copied().collect())
                }
                None => None,
            };
            maps.push(GridRecord {
                map,
                paths: cells_of,
                waypoints,
                weight,
                true_cost,
            });
        }
        let ds = GridDataset::new(feature_names, conn, maps).map_err(value_error)?;
        Ok(PyGridData {
            inner: Arc::new(Dataset::Grid(ds)),
        })
    }

    /// Pickles as its constructor's arguments (the arrays exactly as held: float32 features).
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, pyo3::types::PyTuple>)> {
        let g = self.grid();
        let mut feats = Vec::new();
        let mut paths = Vec::new();
        let mut blocked = Vec::new();
        let mut weights = Vec::new();
        let mut costs = Vec::new();
        let mut waypoints = Vec::new();
        for k in 0..g.maps.len() {
            let rec = &g.maps[k];
            feats.push(self.features(py, k)?);
            paths.push(self.paths(py, k)?);
            let m = &rec.map;
            blocked.push(match m.blocked() {
                Some(b) => Some(
                    Array2::from_shape_vec((m.rows(), m.cols()), b.to_vec())
                        .map_err(value_error)?
                        .into_pyarray(py)
                        .into_any(),
                ),
                None => None,
            });
            weights.push(rec.weight);
            waypoints.push(
                rec.waypoints
                    .iter()
                    .map(|p| cells_array(py, p))
                    .collect::<Vec<_>>(),
            );
            costs.push(match &rec.true_cost {
                Some(c) => Some(
                    Array2::from_shape_vec((m.rows(), m.cols()), c.clone())
                        .map_err(value_error)?
                        .into_pyarray(py)
                        .into_any(),
                ),
                None => None,
            });
        }
        let args = (
            g.feature_names.clone(),
            g.connectivity.count(),
            feats,
            paths,
            blocked,
            weights,
            costs,
            waypoints,
        )
            .into_pyobject(py)?;
        Ok((py.get_type::<PyGridData>().into_any(), args))
    }

    /// Writes `mmp-grid/1`: the manifest at `path` and one `.npy` per array beside it.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| mmp::io::grid::write_grid(&path, self.grid()))
            .map_err(io_error)
    }

    #[getter]
    fn feature_names(&self) -> Vec<String> {
        self.grid().feature_names.clone()
    }

    #[getter]
    fn n_maps(&self) -> usize {
        self.grid().maps.len()
    }

    #[getter]
    fn n_examples(&self) -> usize {
        self.inner.n_examples()
    }

    /// The features of map `k` as an (H, W, d) float32 array (a copy).
    fn features<'py>(&self, py: Python<'py>, k: usize) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.record(k)?.map;
        let a = numpy::ndarray::Array3::from_shape_vec(
            (m.rows(), m.cols(), m.dim()),
            m.features().to_vec(),
        )
        .map_err(value_error)?;
        Ok(a.into_pyarray(py).into_any())
    }

    /// The expert paths of map `k`, each an (N, 2) int64 array of (row, col).
    fn paths<'py>(&self, py: Python<'py>, k: usize) -> PyResult<Vec<Bound<'py, PyAny>>> {
        Ok(self
            .record(k)?
            .paths
            .iter()
            .map(|p| cells_array(py, p))
            .collect())
    }
}

impl PyGridData {
    fn grid(&self) -> &GridDataset {
        match &*self.inner {
            Dataset::Grid(g) => g,
            Dataset::Tabular(_) => unreachable!("GridData is built from grid data only"),
        }
    }

    fn record(&self, k: usize) -> PyResult<&GridRecord> {
        let g = self.grid();
        g.maps
            .get(k)
            .ok_or_else(|| value_error(format!("map {k}: the dataset has {}", g.maps.len())))
    }
}

impl PyTabularData {
    fn tabular(&self) -> &mmp::data::TabularDataset {
        match &*self.inner {
            Dataset::Tabular(t) => t,
            Dataset::Grid(_) => unreachable!("TabularData is built from tabular data only"),
        }
    }
}

fn cells_array<'py>(py: Python<'py>, cells: &[(usize, usize)]) -> Bound<'py, PyAny> {
    let flat: Vec<i64> = cells
        .iter()
        .flat_map(|&(r, c)| [r as i64, c as i64])
        .collect();
    Array2::from_shape_vec((cells.len(), 2), flat)
        .expect("two columns")
        .into_pyarray(py)
        .into_any()
}

#[pymethods]
impl PyTabularData {
    /// Parses a `mmp-tabular/1` document given as a JSON string (`origin` is named in errors).
    #[staticmethod]
    fn from_json(json: &str, origin: &str) -> PyResult<Self> {
        let ds =
            mmp::io::tabular::parse_tabular(json.as_bytes(), origin.as_ref()).map_err(io_error)?;
        Ok(PyTabularData {
            inner: Arc::new(Dataset::Tabular(ds)),
        })
    }

    /// Pickles as its `mmp-tabular/1` JSON text (numbers round-trip exactly).
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (String, &'static str))> {
        let json = mmp::io::tabular::tabular_json(self.tabular()).to_string();
        Ok((
            py.get_type::<PyTabularData>().getattr("from_json")?,
            (json, "<pickle>"),
        ))
    }

    /// Writes `mmp-tabular/1` to `path`.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| mmp::io::tabular::write_tabular(&path, self.tabular()))
            .map_err(io_error)
    }

    #[getter]
    fn n_examples(&self) -> usize {
        self.inner.n_examples()
    }

    /// (states, actions, feature dimension) of example `k`.
    fn shape(&self, k: usize) -> PyResult<(usize, usize, usize)> {
        let t = self.tabular();
        let r = t.examples.get(k).ok_or_else(|| {
            value_error(format!("example {k}: the dataset has {}", t.examples.len()))
        })?;
        Ok((r.mdp.n_states(), r.n_actions, r.features.dim()))
    }
}

/// Reads a grid manifest or a tabular dataset; returns `GridData` or `TabularData`.
#[pyfunction]
fn read_dataset(py: Python<'_>, path: PathBuf) -> PyResult<Py<PyAny>> {
    let ds = py
        .detach(|| mmp::train::read_dataset(&path))
        .map_err(io_error)?;
    Ok(match ds {
        Dataset::Grid(_) => Py::new(
            py,
            PyGridData {
                inner: Arc::new(ds),
            },
        )?
        .into_any(),
        Dataset::Tabular(_) => Py::new(
            py,
            PyTabularData {
                inner: Arc::new(ds),
            },
        )?
        .into_any(),
    })
}

fn dataset_of(obj: &Bound<'_, PyAny>) -> PyResult<Arc<Dataset>> {
    if let Ok(g) = obj.cast::<PyGridData>() {
        return Ok(g.get().inner.clone());
    }
    if let Ok(t) = obj.cast::<PyTabularData>() {
        return Ok(t.get().inner.clone());
    }
    Err(value_error(
        "dataset: expected an mmp.GridDataset or mmp.TabularDataset",
    ))
}

/// Passes each iteration to the Python callback (with the GIL) and honours Ctrl-C: the run
/// happens on a thread of its own ([`wait_on`]), the waiting main thread checks for signals
/// and sets `interrupt`, which stops the learner at its next iteration or poll.
pub(crate) struct PyObserver {
    pub(crate) callback: Option<Py<PyAny>>,
    pub(crate) error: Option<PyErr>,
    pub(crate) interrupt: Arc<AtomicBool>,
    pub(crate) started: std::time::Instant,
}

impl PyObserver {
    pub(crate) fn new(callback: Option<Py<PyAny>>) -> Self {
        PyObserver {
            callback,
            error: None,
            interrupt: Arc::new(AtomicBool::new(false)),
            started: std::time::Instant::now(),
        }
    }

    /// Calls the callback with `record` (built under the GIL); an exception is kept and stops.
    fn call(&mut self, record: impl FnOnce(Python<'_>) -> PyResult<Bound<'_, PyDict>>) -> Control {
        let Some(cb) = &self.callback else {
            return Control::Continue;
        };
        let result = Python::attach(|py| -> PyResult<bool> {
            let d = record(py)?;
            continues(&cb.bind(py).call1((d,))?)
        });
        match result {
            Ok(true) => Control::Continue,
            Ok(false) => Control::Stop,
            Err(e) => {
                self.error = Some(e);
                Control::Stop
            }
        }
    }

    fn stopped(&mut self) -> Control {
        if self.error.is_some() || self.interrupt.load(Ordering::SeqCst) {
            return Control::Stop;
        }
        // on the main thread (the distributed driver) signals are checked here too
        match Python::attach(|py| py.check_signals()) {
            Ok(()) => Control::Continue,
            Err(e) => {
                self.error = Some(e);
                Control::Stop
            }
        }
    }
}

/// Whether a callback's return value lets the run go on: `None` (no return) or anything
/// truthy; `False` and every falsy value (NumPy's `np.False_`, 0) stop it.
pub(crate) fn continues(out: &Bound<'_, PyAny>) -> PyResult<bool> {
    Ok(out.is_none() || out.is_truthy()?)
}

impl Observer for PyObserver {
    fn observe(&mut self, r: &IterationRecord) -> Control {
        let c = self.call(|py| {
            let d = PyDict::new(py);
            d.set_item("phase", "iteration")?;
            d.set_item("iteration", r.iteration)?;
            d.set_item("objective", r.objective)?;
            d.set_item("best_objective", r.best_objective)?;
            d.set_item("lower_bound", r.lower_bound)?;
            d.set_item("gap", r.gap)?;
            d.set_item("mean_loss", r.mean_loss)?;
            d.set_item("oracle_calls", r.oracle_calls)?;
            d.set_item("weights", r.weights.to_pyarray(py))?;
            Ok(d)
        });
        if c == Control::Stop {
            return c;
        }
        self.stopped()
    }

    /// Asked during solves without iterations of ours (the QP, every 50 ms) and by λ
    /// selection's folds: the callback gets `{"phase": "waiting", "elapsed_s": …}`.
    fn poll(&mut self) -> Control {
        let elapsed = self.started.elapsed().as_secs_f64();
        let c = self.call(|py| {
            let d = PyDict::new(py);
            d.set_item("phase", "waiting")?;
            d.set_item("elapsed_s", elapsed)?;
            Ok(d)
        });
        if c == Control::Stop {
            return c;
        }
        self.stopped()
    }
}

/// Runs `work` on a thread of its own while the calling (main) thread waits with the GIL
/// released, checking for Ctrl-C every 20 ms; Ctrl-C sets `interrupt` (an observer reading it
/// stops the work at its next iteration) and is returned beside `work`'s result once `work`
/// has stopped.
fn wait_on<T: Send>(
    py: Python<'_>,
    interrupt: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> (T, Option<PyErr>) {
    let mut signal = None;
    let out = std::thread::scope(|scope| {
        let handle = scope.spawn(work);
        while !handle.is_finished() {
            py.detach(|| std::thread::sleep(std::time::Duration::from_millis(20)));
            if signal.is_none() {
                if let Err(e) = py.check_signals() {
                    signal = Some(e);
                    interrupt.store(true, Ordering::SeqCst);
                }
            }
        }
        handle.join()
    });
    match out {
        Ok(v) => (v, signal),
        Err(panic) => std::panic::resume_unwind(panic),
    }
}

/// Runs `work`, which cannot be stopped midway, on a thread of its own while the calling
/// thread waits, checking for Ctrl-C every 20 ms: Ctrl-C returns `KeyboardInterrupt` at once
/// (the abandoned computation finishes in the background and its result is dropped).
fn abandonable<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(work());
    });
    // the receiver stays on this thread: sleep without the GIL, then look
    loop {
        match rx.try_recv() {
            Ok(v) => return Ok(v),
            Err(std::sync::mpsc::TryRecvError::Empty) => {
                py.detach(|| std::thread::sleep(std::time::Duration::from_millis(20)));
                py.check_signals()?;
            }
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                return Err(PyValueError::new_err(
                    "the computation failed (its thread panicked)",
                ))
            }
        }
    }
}

/// `mmp._convert.NAME(*args)`: the Python API's one argument-conversion layer, used by the
/// extension's methods too.
fn convert<'py>(
    py: Python<'py>,
    name: &str,
    args: impl pyo3::call::PyCallArgs<'py>,
) -> PyResult<Bound<'py, PyAny>> {
    py.import("mmp._convert")?.getattr(name)?.call1(args)
}

/// A (row, col) argument through `mmp._convert.cell`.
fn cell_arg(py: Python<'_>, value: &Bound<'_, PyAny>, name: &str) -> PyResult<(usize, usize)> {
    let (r, c): (i64, i64) = convert(py, "cell", (value, name))?.extract()?;
    Ok((r as usize, c as usize))
}

/// A training configuration (see `mmp.train` for the parameters; `None` keeps `mmp train`'s
/// default). Checked against the data when training starts.
#[pyclass(name = "Config", module = "mmp._mmp", frozen)]
#[derive(Clone)]
struct PyConfig {
    inner: TrainConfig,
}

#[pymethods]
impl PyConfig {
    #[new]
    #[pyo3(signature = (algo="bundle", lam=None, loss=None, loss_scale=None, iterations=None, horizon=None, tolerance=None, threads=None, seed=None, step=None, mode=None, select=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        algo: &str,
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
    ) -> PyResult<Self> {
        let d = TrainConfig::default();
        let inner = TrainConfig {
            algorithm: algo
                .parse::<Algorithm>()
                .map_err(|e| value_error(format!("algo: {e}")))?,
            lambda: lam,
            loss: loss
                .map(|l| l.parse::<LossChoice>())
                .transpose()
                .map_err(|e| value_error(format!("loss: {e}")))?,
            loss_scale,
            iterations: iterations.unwrap_or(d.iterations),
            horizon,
            tolerance: tolerance.unwrap_or(d.tolerance),
            threads,
            seed: seed.unwrap_or(d.seed),
            step: step
                .map(|s| s.parse::<StepRule>())
                .transpose()
                .map_err(|e| value_error(format!("step: {e}")))?,
            mode: mode
                .map(|m| m.parse())
                .transpose()
                .map_err(|e| value_error(format!("mode: {e}")))?,
            select: select.then(mmp::train::SelectConfig::default),
            ..d
        };
        Ok(PyConfig { inner })
    }

    #[getter]
    fn iterations(&self) -> usize {
        self.inner.iterations
    }
}

/// Where a run keeps its checkpoints: written every `every` iterations to `path`, and the
/// checkpoint to continue from.
struct Checkpoints {
    path: Option<PathBuf>,
    every: usize,
    resume: Option<mmp::train::Checkpoint>,
}

impl Checkpoints {
    fn new(path: Option<PathBuf>, every: usize, resume: Option<PathBuf>) -> PyResult<Self> {
        if every == 0 {
            return Err(value_error("checkpoint_every: 0: give at least 1"));
        }
        if let Some(p) = &path {
            mmp::io::check_writable(p).map_err(io_error)?;
        }
        let resume = match resume {
            Some(p) => Some(mmp::train::Checkpoint::read(&p).map_err(|e| match e {
                TrainError::Io(io) => io_error(io),
                e => value_error(format!("{}: {e}", p.display())),
            })?),
            None => None,
        };
        Ok(Checkpoints {
            path,
            every,
            resume,
        })
    }

    /// Runs `fit(resume, observer)` with a checkpoint writer around `observer` when asked.
    fn run(
        self,
        config: &TrainConfig,
        label: &str,
        observer: &mut dyn Observer,
        fit: impl FnOnce(
            Option<mmp::train::Checkpoint>,
            &mut dyn Observer,
        ) -> Result<mmp::train::Trained, TrainError>,
    ) -> Result<mmp::train::Trained, TrainError> {
        match &self.path {
            Some(path) => {
                let template = mmp::train::Checkpoint::template(config, label)?;
                let mut writer =
                    mmp::train::CheckpointWriter::new(path, self.every, template, observer);
                let t = fit(self.resume, &mut writer);
                if let Some(e) = writer.error() {
                    return Err(e.into());
                }
                t
            }
            None => fit(self.resume, observer),
        }
    }
}

/// The model of a training run, or its Python exception: the observer's own error (a
/// callback's exception, Ctrl-C) first, then the library's.
fn trained_model(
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
fn train(
    py: Python<'_>,
    dataset: &Bound<'_, PyAny>,
    config: &PyConfig,
    callback: Option<Py<PyAny>>,
    checkpoint: Option<PathBuf>,
    checkpoint_every: usize,
    resume: Option<PathBuf>,
) -> PyResult<PyModel> {
    let data = dataset_of(dataset)?;
    let config = &config.inner;
    let checkpoints = Checkpoints::new(checkpoint, checkpoint_every, resume)?;
    let mut observer = PyObserver::new(callback);
    let interrupt = observer.interrupt.clone();
    let (result, signal) = wait_on(py, &interrupt, || {
        checkpoints.run(config, "<python>", &mut observer, |resume, obs| {
            mmp::train::train_from(&data, config, resume, obs)
        })
    });
    if let Some(e) = signal {
        return Err(e);
    }
    trained_model(result, observer)
}

/// A learned cost (grid) or reward (tabular) model.
#[pyclass(name = "Model", module = "mmp._mmp", frozen)]
struct PyModel {
    inner: Model,
}

fn grid_only(m: &Model) -> PyResult<()> {
    if m.kind != ModelKind::Grid {
        return Err(value_error("this is a tabular model: it has no cost map"));
    }
    Ok(())
}

#[pymethods]
impl PyModel {
    /// A model from its `mmp-model/1` JSON text.
    #[staticmethod]
    fn _from_json(json: &str) -> PyResult<Self> {
        let m = Model::parse(json.as_bytes(), "<model>".as_ref()).map_err(io_error)?;
        Ok(PyModel { inner: m })
    }

    /// Pickles as its JSON text (numbers round-trip exactly).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let json = serde_json::to_string(&self.inner).map_err(value_error)?;
        Ok((py.get_type::<PyModel>().getattr("_from_json")?, (json,)))
    }

    /// Reads a model file (`mmp-model/1`).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let m = py.detach(|| Model::read(&path)).map_err(io_error)?;
        Ok(PyModel { inner: m })
    }

    /// Writes the model atomically; `mmp plan` and `mmp eval` read the same file.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| self.inner.write(&path)).map_err(io_error)
    }

    /// The weights of the (log-)linear part, one per feature name.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.inner.weights().to_pyarray(py).into_any()
    }

    #[getter]
    fn bias(&self) -> f64 {
        self.inner.bias()
    }

    #[getter]
    fn feature_names(&self) -> Vec<String> {
        self.inner.feature_names.clone()
    }

    /// "grid" or "tabular".
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind.name()
    }

    #[getter]
    fn algorithm(&self) -> String {
        self.inner.algorithm.clone()
    }

    #[getter]
    fn lam(&self) -> f64 {
        self.inner.lambda
    }

    /// Where λ came from: "given", "cross-validation", "automatic cross-validation" or
    /// "default" (None for models written before this was recorded).
    #[getter]
    fn lambda_choice(&self) -> Option<String> {
        self.inner.training.lambda_choice.clone()
    }

    #[getter]
    fn objective(&self) -> f64 {
        self.inner.objective
    }

    #[getter]
    fn iterations(&self) -> usize {
        self.inner.iterations
    }

    /// Whether the cost has LEARCH's trees (then `weights`/`bias` are its log-linear part).
    #[getter]
    fn is_learch(&self) -> bool {
        matches!(self.inner.cost, mmp::model::CostModel::Learch(_))
    }

    /// The training report (step rule, certified gap, planning calls, timings, selection
    /// table…) as a dict, as stored in the model file's `training` object.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.inner.training).map_err(value_error)?;
        py.import("json")?.call_method1("loads", (text,))
    }

    /// The cost per cell of an (H, W, d) feature map: an (H, W) float64 array, +inf on
    /// blocked cells. `features`: any array-like of numbers (float32 is used as is);
    /// `blocked`: an (H, W) mask (bool or 0/1).
    #[pyo3(signature = (features, blocked=None))]
    fn cost_map<'py>(
        &self,
        py: Python<'py>,
        features: &Bound<'py, PyAny>,
        blocked: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        grid_only(&self.inner)?;
        let map = self.checked_map(py, features, blocked)?;
        let cost = py.detach(|| self.inner.grid_cost_map(&map));
        Ok(Array2::from_shape_vec((map.rows(), map.cols()), cost)
            .map_err(value_error)?
            .into_pyarray(py)
            .into_any())
    }

    /// The reward of each row of an (n, d) feature array: tabular models F w (LEARCH:
    /// −exp(log-cost)); grid models minus their cost, −(bias + F w) (LEARCH: −exp(log-cost)),
    /// so that the reward of a grid model's row is what planning maximises.
    ///
    /// Given a dataset (an `mmp.GridDataset`/`mmp.TabularDataset`) instead: a list with one
    /// array per example or map, as `mmp reward` writes them (tabular: the reward of row
    /// s·A + a, terminal rows 0; grid: the (H, W) cost map).
    fn reward<'py>(
        &self,
        py: Python<'py>,
        features: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let inner = features.getattr("_inner").ok();
        if let Some(data) = inner.as_ref().and_then(|d| dataset_of(d).ok()) {
            let arrays = self.inner.reward_of(&data).map_err(value_error)?;
            let list = pyo3::types::PyList::empty(py);
            for a in arrays {
                let arr = numpy::ndarray::ArrayD::from_shape_vec(a.shape, a.values)
                    .map_err(value_error)?;
                list.append(arr.into_pyarray(py))?;
            }
            return Ok(list.into_any());
        }
        let features = convert(
            py,
            "array",
            (
                features,
                "features",
                "float64",
                (2,),
                "(n, d) rows of features",
            ),
        )?;
        let features: PyReadonlyArray2<'py, f64> = features.extract()?;
        let a = features.as_array();
        let (n, d) = (a.nrows(), a.ncols());
        if d != self.inner.weights().len() {
            return Err(value_error(format!(
                "features: {d} columns, the model has {} features",
                self.inner.weights().len()
            )));
        }
        let f = Features::new(n, d, a.iter().copied().collect()).map_err(value_error)?;
        let mut reward = self.inner.tabular_reward(&f);
        if self.inner.kind == ModelKind::Grid
            && matches!(self.inner.cost, mmp::model::CostModel::Linear { .. })
        {
            let b = self.inner.bias();
            reward.iter_mut().for_each(|r| *r = -(b + *r));
        }
        Ok(reward.into_pyarray(py).into_any())
    }

    /// Plans from `start` to `goal` ((row, col) pairs: tuples, lists or arrays) on an
    /// (H, W, d) feature map under this model's cost: (path as (N, 2) int64, cost).
    #[pyo3(signature = (features, start, goal, blocked=None))]
    fn plan<'py>(
        &self,
        py: Python<'py>,
        features: &Bound<'py, PyAny>,
        start: &Bound<'py, PyAny>,
        goal: &Bound<'py, PyAny>,
        blocked: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyAny>, f64)> {
        grid_only(&self.inner)?;
        let (start, goal) = (cell_arg(py, start, "start")?, cell_arg(py, goal, "goal")?);
        let map = self.checked_map(py, features, blocked)?;
        let path = py
            .detach(|| self.inner.plan(&map, start, goal))
            .map_err(value_error)?;
        Ok((cells_array(py, &path.cells), path.cost))
    }

    fn __repr__(&self) -> String {
        format!(
            "mmp.Model(kind={:?}, algorithm={:?}, features={:?}, bias={:.4}, weights={:?})",
            self.kind(),
            self.inner.algorithm,
            self.inner.feature_names,
            self.inner.bias(),
            self.inner.weights()
        )
    }
}

impl PyModel {
    fn checked_map(
        &self,
        py: Python<'_>,
        features: &Bound<'_, PyAny>,
        blocked: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<GridMap> {
        let features = convert(
            py,
            "array",
            (features, "features", "float", (3,), "(H, W, d)"),
        )?;
        let blocked = blocked
            .filter(|b| !b.is_none())
            .map(|b| convert(py, "array", (b, "blocked", "bool", (2,), "(H, W) mask")))
            .transpose()?;
        let mask: Option<PyReadonlyArrayDyn<'_, bool>> = match &blocked {
            Some(b) => Some(b.extract()?),
            None => None,
        };
        let map = grid_map(&features, mask, "map")?;
        if map.dim() != self.inner.weights().len() {
            return Err(value_error(format!(
                "features: {} layers, the model has {} ({:?})",
                map.dim(),
                self.inner.weights().len(),
                self.inner.feature_names
            )));
        }
        Ok(map)
    }
}

/// The cheapest path on an (H, W) cost map (costs > 0; +inf or `blocked` cells are
/// impassable): (path as (N, 2) int64 of (row, col), cost).
#[pyfunction]
#[pyo3(signature = (cost_map, start, goal, blocked=None, connectivity=8))]
fn plan<'py>(
    py: Python<'py>,
    cost_map: PyReadonlyArray2<'py, f64>,
    start: (usize, usize),
    goal: (usize, usize),
    blocked: Option<PyReadonlyArray2<'py, bool>>,
    connectivity: u32,
) -> PyResult<(Bound<'py, PyAny>, f64)> {
    let a = cost_map.as_array();
    let (rows, cols) = (a.nrows(), a.ncols());
    let mut cost: Vec<f64> = a.iter().copied().collect();
    if let Some(b) = blocked {
        let b = b.as_array();
        if b.shape() != [rows, cols] {
            return Err(value_error(format!(
                "blocked: shape {:?} differs from the cost map's ({rows}, {cols})",
                b.shape()
            )));
        }
        for (c, &blk) in cost.iter_mut().zip(b.iter()) {
            if blk {
                *c = f64::INFINITY;
            }
        }
    }
    let planner = GridPlanner {
        rows,
        cols,
        connectivity: self::connectivity(connectivity)?,
        corner_cutting: false,
    };
    let path = py
        .detach(|| planner.shortest_path(&cost, start, goal, &mut GridSearch::default()))
        .map_err(value_error)?;
    Ok((cells_array(py, &path.cells), path.cost))
}

/// Optimal values and a greedy policy of a tabular MDP by value iteration. `transitions`
/// are (s, a, s', p) rows; `reward` has one entry per (s, a) in an (S, A) array; terminal
/// states have value 0 and policy −1.
#[pyfunction]
#[pyo3(signature = (transitions, reward, discount, terminals=None))]
fn solve<'py>(
    py: Python<'py>,
    transitions: PyReadonlyArray2<'py, f64>,
    reward: PyReadonlyArray2<'py, f64>,
    discount: f64,
    terminals: Option<PyReadonlyArray1<'py, i64>>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let r = reward.as_array();
    let (s, na) = (r.nrows(), r.ncols());
    let t = transitions.as_array();
    if t.ncols() != 4 {
        return Err(value_error(format!(
            "transitions: expected rows (s, a, s', p), got shape {:?}",
            t.shape()
        )));
    }
    let mut b = MdpBuilder::new(s).n_actions(na).discount(discount);
    if let Some(term) = terminals {
        for (i, &x) in term.as_array().iter().enumerate() {
            if x < 0 {
                return Err(value_error(format!("terminals[{i}]: {x} is negative")));
            }
            b = b.terminal(x as usize);
        }
    }
    for (i, row) in t.rows().into_iter().enumerate() {
        let int = |v: f64, what: &str| -> PyResult<usize> {
            if v >= 0.0 && v.fract() == 0.0 {
                Ok(v as usize)
            } else {
                Err(value_error(format!(
                    "transitions[{i}]: {what} {v} is not a non-negative integer"
                )))
            }
        };
        b.push_transition(
            int(row[0], "state")?,
            int(row[1], "action")? as u32,
            int(row[2], "next state")?,
            row[3],
        );
    }
    let mdp = b.build().map_err(value_error)?;
    let mut row_reward = vec![0.0; mdp.n_rows()];
    for (sa, rr) in row_reward.iter_mut().enumerate() {
        *rr = r[[mdp.state_of_row(sa), mdp.action_of_row(sa) as usize]];
    }
    // Ctrl-C returns at once (the solve runs on a thread of its own)
    let (mdp, plan) = abandonable(py, move || {
        let plan = ValueIteration::default().plan(&mdp, &row_reward);
        (mdp, plan)
    })?;
    let plan = plan.map_err(value_error)?;
    let policy: Vec<i64> = plan
        .policy
        .iter()
        .map(|p| p.map_or(-1, |sa| mdp.action_of_row(sa) as i64))
        .collect();
    Ok((
        plan.values.into_pyarray(py).into_any(),
        policy.into_pyarray(py).into_any(),
    ))
}

/// Generated terrain with an expert's paths (`mmp gen nav`): (training, held-out) datasets.
#[pyfunction]
#[pyo3(signature = (size, maps, paths, test_maps, seed, expert, noise))]
#[allow(clippy::too_many_arguments)]
fn generate_nav(
    py: Python<'_>,
    size: usize,
    maps: usize,
    paths: usize,
    test_maps: usize,
    seed: u64,
    expert: &str,
    noise: f64,
) -> PyResult<(PyGridData, PyGridData)> {
    let synth = mmp::nav::NavSynth {
        size,
        maps,
        paths,
        seed,
        behaviour: expert
            .parse()
            .map_err(|e| value_error(format!("expert: {e}")))?,
        noise,
    };
    // Ctrl-C returns at once (the generator runs on a thread of its own)
    let (train, test) = abandonable(py, move || mmp::nav::generate_split(&synth, test_maps))?
        .map_err(value_error)?;
    let wrap = |d| PyGridData {
        inner: Arc::new(Dataset::Grid(d)),
    };
    Ok((wrap(train), wrap(test)))
}

#[pymodule]
fn _mmp(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGridData>()?;
    m.add_class::<PyTabularData>()?;
    m.add_class::<PyModel>()?;
    m.add_function(wrap_pyfunction!(read_dataset, m)?)?;
    m.add_function(wrap_pyfunction!(train, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(generate_nav, m)?)?;
    m.add_class::<PyConfig>()?;
    m.add_class::<distributed::PyHeader>()?;
    m.add_class::<distributed::PyShard>()?;
    m.add_function(wrap_pyfunction!(distributed::dataset_part, m)?)?;
    m.add_function(wrap_pyfunction!(distributed::train_remote_py, m)?)?;
    m.add_function(wrap_pyfunction!(interactive::dagger_py, m)?)?;
    m.add_function(wrap_pyfunction!(interactive::coactive_py, m)?)?;
    Ok(())
}
