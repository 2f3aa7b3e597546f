//! The `Model` class: planning, costs and rewards of a learned model.

use crate::config::cell_arg;
use crate::config::convert;
use crate::data::cells_array;
use crate::data::dataset_of;
use crate::data::grid_map;
use crate::errors::io_error;
use crate::errors::value_error;
use mmp::learn::GridMap;
use mmp::mdp::Features;
use mmp::model::{Model, ModelKind};
use numpy::ndarray::Array2;
use numpy::ToPyArray;
use numpy::{IntoPyArray, PyReadonlyArray2, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use std::path::PathBuf;

/// A learned cost (grid) or reward (tabular) model.
#[pyclass(name = "Model", module = "mmp._mmp", frozen)]
pub(crate) struct PyModel {
    pub(crate) inner: Model,
}

pub(crate) fn grid_only(m: &Model) -> PyResult<()> {
    if m.kind != ModelKind::Grid {
        return Err(value_error(format!(
            "this is a {} model: it has no cost map of grid cells",
            m.kind.name()
        )));
    }
    Ok(())
}

/// `graph_index` through `mmp._convert.integer` (default 0).
fn index_arg(py: Python<'_>, v: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
    match v {
        Some(v) if !v.is_none() => convert(py, "integer", (v, "graph_index", 0))?.extract(),
        _ => Ok(0),
    }
}

#[pymethods]
impl PyModel {
    /// A model from its `mmp-model/1` JSON text.
    #[staticmethod]
    fn _from_json(json: &str) -> PyResult<Self> {
        let m = Model::parse(json.as_bytes(), "<model>".as_ref()).map_err(io_error)?;
        Ok(PyModel { inner: m })
    }

    /// A hand-written linear model (DESIGN §3's minimum): `kind` "grid" or "graph" (cost
    /// bias + weights·φ) or "tabular" (reward weights·f, bias 0), one weight per name.
    #[staticmethod]
    #[pyo3(signature = (kind, feature_names, weights, bias=0.0))]
    fn linear(
        kind: &str,
        feature_names: Vec<String>,
        weights: Vec<f64>,
        bias: f64,
    ) -> PyResult<Self> {
        let kind: ModelKind = kind
            .parse()
            .map_err(|e| value_error(format!("kind: {e}")))?;
        if weights.len() != feature_names.len() {
            return Err(value_error(format!(
                "weights: {} weights for {} feature names",
                weights.len(),
                feature_names.len()
            )));
        }
        if let Some(i) = weights.iter().position(|w| !w.is_finite()) {
            return Err(value_error(format!(
                "weights[{i}]: {} is not finite",
                weights[i]
            )));
        }
        if !bias.is_finite() || (kind == ModelKind::Tabular && bias != 0.0) {
            return Err(value_error(format!(
                "bias: {bias}: must be finite (and 0 for a tabular model)"
            )));
        }
        let theta: Vec<f64> = match kind {
            ModelKind::Tabular => weights,
            _ => std::iter::once(bias).chain(weights).collect(),
        };
        Ok(PyModel {
            inner: Model::linear(
                kind,
                feature_names,
                &theta,
                mmp::model::Origin::Untrained,
                f64::NAN,
                None,
                Default::default(),
            ),
        })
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

    /// Linear grid and graph models trained with `signed_weights=True`: the least cost of a
    /// cell or edge, c = max(cost_floor, b + w·φ); None otherwise.
    #[getter]
    fn cost_floor(&self) -> Option<f64> {
        match self.inner.cost {
            mmp::model::CostModel::Linear { floor, .. } => floor,
            mmp::model::CostModel::Learch(_) => None,
        }
    }

    #[getter]
    fn feature_names(&self) -> Vec<String> {
        self.inner.feature_names.clone()
    }

    /// "grid", "tabular" or "graph".
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind.name()
    }

    #[getter]
    fn algorithm(&self) -> String {
        self.inner.algorithm.name()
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
        Ok(self.inner.feature_rewards(&f).into_pyarray(py).into_any())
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

    /// The cost of every edge of graph `graph_index` of a graph dataset (an
    /// `mmp.GraphDataset`): an (E,) float64 array in the order of the graph's edges.
    #[pyo3(signature = (dataset, graph_index=None))]
    fn edge_costs<'py>(
        &self,
        py: Python<'py>,
        dataset: &Bound<'py, PyAny>,
        graph_index: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let map = self.graph_of(dataset, index_arg(py, graph_index)?)?;
        let cost = py.detach(|| self.inner.graph_edge_costs(&map));
        Ok(cost.into_pyarray(py).into_any())
    }

    /// Plans the cheapest route from node `start` to node `goal` of graph `graph_index` of a
    /// graph dataset under this graph model (A* from the graph's coordinates when it has
    /// them, Dijkstra otherwise; optimal either way): `(nodes, edges, cost)`, the nodes and
    /// edges as int64 arrays.
    #[pyo3(signature = (dataset, start, goal, graph_index=None))]
    fn plan_route<'py>(
        &self,
        py: Python<'py>,
        dataset: &Bound<'py, PyAny>,
        start: &Bound<'py, PyAny>,
        goal: &Bound<'py, PyAny>,
        graph_index: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, f64)> {
        let node = |v: &Bound<'py, PyAny>, what: &str| -> PyResult<usize> {
            convert(py, "integer", (v, what, 0))?.extract::<usize>()
        };
        let (start, goal) = (node(start, "start")?, node(goal, "goal")?);
        let map = self.graph_of(dataset, index_arg(py, graph_index)?)?;
        let route = py
            .detach(|| self.inner.plan_route(&map, start, goal))
            .map_err(value_error)?;
        Ok(crate::planning::route_tuple(py, &route))
    }

    /// Plans every demonstrated route of a graph dataset under this model and compares it
    /// with the demonstration (DESIGN §2b): a dict with `routes` (per route: graph, route,
    /// cost_ratio — None without true costs —, loss, overlap, matched, planned_edges,
    /// expert_edges) and `mean` (routes, mean_cost_ratio, mean_loss, mean_overlap,
    /// match_rate).
    fn evaluate_routes<'py>(
        &self,
        py: Python<'py>,
        dataset: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let data = self.graph_dataset(dataset)?;
        let mmp::train::Dataset::Graph(ds) = &*data else {
            unreachable!("checked by graph_dataset")
        };
        let evals = py
            .detach(|| mmp::eval::evaluate_routes(ds, &|g| self.inner.graph_edge_costs(g)))
            .map_err(value_error)?;
        let summary = mmp::eval::summarise_routes(&evals);
        let text = serde_json::to_string(&serde_json::json!({"routes": evals, "mean": summary}))
            .map_err(value_error)?;
        py.import("json")?.call_method1("loads", (text,))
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
    /// The graph dataset behind `dataset` (an `mmp.GraphDataset` or its `GraphData`),
    /// checked against this graph model's features.
    fn graph_dataset(
        &self,
        dataset: &Bound<'_, PyAny>,
    ) -> PyResult<std::sync::Arc<mmp::train::Dataset>> {
        if self.inner.kind != ModelKind::Graph {
            return Err(value_error(format!(
                "this is a {} model: routes need a graph model (trained on an mmp.GraphDataset)",
                self.inner.kind.name()
            )));
        }
        let inner = dataset
            .getattr("_inner")
            .unwrap_or_else(|_| dataset.clone());
        let data = dataset_of(&inner)?;
        let mmp::train::Dataset::Graph(g) = &*data else {
            return Err(value_error("dataset: expected an mmp.GraphDataset"));
        };
        if g.feature_names != self.inner.feature_names {
            return Err(value_error(format!(
                "dataset: feature_names {:?}, the model was trained on {:?}",
                g.feature_names, self.inner.feature_names
            )));
        }
        Ok(data)
    }

    /// Graph `k` of a graph dataset (its map is shared, not copied).
    fn graph_of(
        &self,
        dataset: &Bound<'_, PyAny>,
        k: usize,
    ) -> PyResult<std::sync::Arc<mmp::learn::GraphMap>> {
        let data = self.graph_dataset(dataset)?;
        let mmp::train::Dataset::Graph(g) = &*data else {
            unreachable!("checked by graph_dataset")
        };
        g.graphs.get(k).map(|r| r.map.clone()).ok_or_else(|| {
            value_error(format!(
                "graph_index {k}: the dataset has {} graph(s)",
                g.graphs.len()
            ))
        })
    }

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
