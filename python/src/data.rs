//! Datasets between NumPy and the library: grid maps from arrays, `GridData`, `TabularData`,
//! `GraphData`, reading files.

use crate::errors::io_error;
use crate::errors::value_error;
use mmp::data::{GridDataset, GridRecord};
use mmp::learn::GridMap;
use mmp::plan::Connectivity;
use mmp::train::Dataset;
use numpy::ndarray::Array2;
use numpy::PyUntypedArrayMethods;
use numpy::{IntoPyArray, PyReadonlyArray2, PyReadonlyArrayDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// The features of one map, `(H, W, d)` float32 or float64, copied once into the library's
/// cell-major `f32` block.
pub(crate) fn feature_block(a: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<usize>, Vec<f32>)> {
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

pub(crate) fn grid_map(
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

pub(crate) fn connectivity(k: u32) -> PyResult<Connectivity> {
    Connectivity::from_count(k)
        .ok_or_else(|| PyValueError::new_err(format!("connectivity {k}: must be 4 or 8")))
}

/// `maps[k].{field}`: lists of N×2 (row, col) cells, checked for shape and sign (the
/// library checks the rest).
pub(crate) fn cell_lists(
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
pub(crate) struct PyGridData {
    pub(crate) inner: Arc<Dataset>,
}

/// A tabular dataset (`mmp-tabular/1`) in memory.
#[pyclass(name = "TabularData", module = "mmp._mmp", frozen)]
pub(crate) struct PyTabularData {
    pub(crate) inner: Arc<Dataset>,
}

#[pymethods]
impl PyGridData {
    /// Builds a checked dataset from per-map arrays (see `mmp.GridDataset`).
    #[new]
    #[pyo3(signature = (feature_names, connectivity, features, paths, blocked, weights, true_costs, waypoints=None))]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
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
    pub(crate) fn __reduce__<'py>(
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
    pub(crate) fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| mmp::io::grid::write_grid(&path, self.grid()))
            .map_err(io_error)
    }

    #[getter]
    pub(crate) fn feature_names(&self) -> Vec<String> {
        self.grid().feature_names.clone()
    }

    #[getter]
    pub(crate) fn n_maps(&self) -> usize {
        self.grid().maps.len()
    }

    #[getter]
    pub(crate) fn n_examples(&self) -> usize {
        self.inner.n_examples()
    }

    /// The features of map `k` as an (H, W, d) float32 array (a copy).
    pub(crate) fn features<'py>(&self, py: Python<'py>, k: usize) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.record(k)?.map;
        let a = numpy::ndarray::Array3::from_shape_vec(
            (m.rows(), m.cols(), m.dim()),
            m.features().to_vec(),
        )
        .map_err(value_error)?;
        Ok(a.into_pyarray(py).into_any())
    }

    /// The expert paths of map `k`, each an (N, 2) int64 array of (row, col).
    pub(crate) fn paths<'py>(&self, py: Python<'py>, k: usize) -> PyResult<Vec<Bound<'py, PyAny>>> {
        Ok(self
            .record(k)?
            .paths
            .iter()
            .map(|p| cells_array(py, p))
            .collect())
    }
}

impl PyGridData {
    pub(crate) fn grid(&self) -> &GridDataset {
        match &*self.inner {
            Dataset::Grid(g) => g,
            _ => unreachable!("GridData is built from grid data only"),
        }
    }

    pub(crate) fn record(&self, k: usize) -> PyResult<&GridRecord> {
        let g = self.grid();
        g.maps
            .get(k)
            .ok_or_else(|| value_error(format!("map {k}: the dataset has {}", g.maps.len())))
    }
}

impl PyTabularData {
    pub(crate) fn tabular(&self) -> &mmp::data::TabularDataset {
        match &*self.inner {
            Dataset::Tabular(t) => t,
            _ => unreachable!("TabularData is built from tabular data only"),
        }
    }
}

pub(crate) fn cells_array<'py>(py: Python<'py>, cells: &[(usize, usize)]) -> Bound<'py, PyAny> {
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
    pub(crate) fn from_json(json: &str, origin: &str) -> PyResult<Self> {
        let ds =
            mmp::io::tabular::parse_tabular(json.as_bytes(), origin.as_ref()).map_err(io_error)?;
        Ok(PyTabularData {
            inner: Arc::new(Dataset::Tabular(ds)),
        })
    }

    /// Pickles as its `mmp-tabular/1` JSON text (numbers round-trip exactly).
    pub(crate) fn __reduce__<'py>(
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
    pub(crate) fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| mmp::io::tabular::write_tabular(&path, self.tabular()))
            .map_err(io_error)
    }

    #[getter]
    pub(crate) fn n_examples(&self) -> usize {
        self.inner.n_examples()
    }

    /// (states, actions, feature dimension) of example `k`.
    pub(crate) fn shape(&self, k: usize) -> PyResult<(usize, usize, usize)> {
        let t = self.tabular();
        let r = t.examples.get(k).ok_or_else(|| {
            value_error(format!("example {k}: the dataset has {}", t.examples.len()))
        })?;
        Ok((r.mdp.n_states(), r.n_actions, r.features.dim()))
    }
}

/// Reads a grid manifest, a tabular dataset or a graph manifest; returns `GridData`,
/// `TabularData` or `GraphData`.
#[pyfunction]
pub(crate) fn read_dataset(py: Python<'_>, path: PathBuf) -> PyResult<Py<PyAny>> {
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
        Dataset::Graph(_) => Py::new(
            py,
            PyGraphData {
                inner: Arc::new(ds),
            },
        )?
        .into_any(),
    })
}

pub(crate) fn dataset_of(obj: &Bound<'_, PyAny>) -> PyResult<Arc<Dataset>> {
    if let Ok(g) = obj.cast::<PyGridData>() {
        return Ok(g.get().inner.clone());
    }
    if let Ok(t) = obj.cast::<PyTabularData>() {
        return Ok(t.get().inner.clone());
    }
    if let Ok(t) = obj.cast::<PyGraphData>() {
        return Ok(t.get().inner.clone());
    }
    Err(value_error(
        "dataset: expected an mmp.GridDataset, mmp.TabularDataset or mmp.GraphDataset",
    ))
}

/// A graph dataset (`mmp-graph/1`) in memory.
#[pyclass(name = "GraphData", module = "mmp._mmp", frozen)]
pub(crate) struct PyGraphData {
    pub(crate) inner: Arc<Dataset>,
}

impl PyGraphData {
    pub(crate) fn graphs(&self) -> &mmp::data::GraphDataset {
        match &*self.inner {
            Dataset::Graph(g) => g,
            _ => unreachable!("GraphData is built from graph data only"),
        }
    }

    pub(crate) fn record(&self, k: usize) -> PyResult<&mmp::data::GraphRecord> {
        let g = self.graphs();
        g.graphs
            .get(k)
            .ok_or_else(|| value_error(format!("graph {k}: the dataset has {}", g.graphs.len())))
    }
}

/// One graph's map from its arrays: `edges` (E, 2) node ids, `features` (E, d), optional
/// `n_nodes` and `coords` (N, 2); errors name `graphs[k].<field>`.
pub(crate) fn graph_map(
    what: &str,
    edges: &PyReadonlyArray2<'_, i64>,
    features: &PyReadonlyArray2<'_, f64>,
    dim: usize,
    n_nodes: Option<usize>,
    coords: Option<&PyReadonlyArray2<'_, f64>>,
) -> PyResult<mmp::learn::GraphMap> {
    let e = edges.as_array();
    if e.ncols() != 2 {
        return Err(value_error(format!(
            "{what}.edges: expected shape (E, 2), from-node and to-node; got ({}, {})",
            e.nrows(),
            e.ncols()
        )));
    }
    let mut pairs = Vec::with_capacity(e.nrows());
    for (i, row) in e.rows().into_iter().enumerate() {
        if row[0] < 0 || row[1] < 0 {
            return Err(value_error(format!(
                "{what}.edges[{i}]: node ids must be ≥ 0, got ({}, {})",
                row[0], row[1]
            )));
        }
        pairs.push((row[0] as usize, row[1] as usize));
    }
    let n = n_nodes.unwrap_or_else(|| pairs.iter().map(|&(u, v)| u.max(v) + 1).max().unwrap_or(0));
    let mut graph = mmp::plan::Graph::new(n, &pairs)
        .map_err(|err| value_error(format!("{what}.edges: {err}")))?;
    if let Some(c) = coords {
        let c = c.as_array();
        if c.shape() != [n, 2] {
            return Err(value_error(format!(
                "{what}.coords: shape ({}, {}), expected ({n}, 2): one (x, y) per node",
                c.nrows(),
                c.ncols()
            )));
        }
        let xy = c.rows().into_iter().map(|r| [r[0], r[1]]).collect();
        graph = graph
            .with_coordinates(xy)
            .map_err(|err| value_error(format!("{what}.coords: {err}")))?;
    }
    let f = features.as_array();
    if f.shape() != [pairs.len(), dim] {
        return Err(value_error(format!(
            "{what}.features: shape ({}, {}), expected ({}, {dim}): one row of the {dim} features per edge",
            f.nrows(),
            f.ncols(),
            pairs.len()
        )));
    }
    mmp::learn::GraphMap::new(graph, dim, f.iter().copied().collect())
        .map_err(|err| value_error(format!("{what}.{}: {}", err.field, err.message)))
}

/// One list per graph of what [`PyGraphData`]'s constructors take.
pub(crate) struct GraphArrays<'py> {
    edges: Vec<PyReadonlyArray2<'py, i64>>,
    features: Vec<PyReadonlyArray2<'py, f64>>,
    n_nodes: Vec<Option<usize>>,
    coords: Vec<Option<PyReadonlyArray2<'py, f64>>>,
    routes: Vec<Vec<Vec<usize>>>,
    route_edges: Vec<Vec<Vec<usize>>>,
    waypoints: Vec<Vec<Vec<usize>>>,
    weights: Vec<f64>,
    true_costs: Vec<Option<numpy::PyReadonlyArray1<'py, f64>>>,
}

/// A checked graph dataset from per-graph arrays: a whole one (every graph needs a route),
/// or the part at `origin` of a larger one.
fn build_graph_data(
    py: Python<'_>,
    origin: Option<mmp::data::GraphPartOrigin>,
    feature_names: Vec<String>,
    arrays: GraphArrays<'_>,
) -> PyResult<PyGraphData> {
    let GraphArrays {
        edges,
        features,
        n_nodes,
        coords,
        routes,
        route_edges,
        waypoints,
        weights,
        true_costs,
    } = arrays;
    let n = edges.len();
    let lens = [
        features.len(),
        n_nodes.len(),
        coords.len(),
        routes.len(),
        route_edges.len(),
        weights.len(),
        true_costs.len(),
        waypoints.len(),
    ];
    if lens != [n; 8] {
        return Err(value_error("one entry per graph is needed in every list"));
    }
    if n == 0 {
        return Err(value_error("graphs: the dataset has no graphs"));
    }
    let dim = feature_names.len();
    let mut graphs = Vec::with_capacity(n);
    for k in 0..n {
        let what = format!("graphs[{k}]");
        let map = Arc::new(graph_map(
            &what,
            &edges[k],
            &features[k],
            dim,
            n_nodes[k],
            coords[k].as_ref(),
        )?);
        let mut rs = Vec::with_capacity(routes[k].len() + route_edges[k].len());
        for (p, nodes) in routes[k].iter().enumerate() {
            rs.push(
                map.edges_of_nodes(nodes)
                    .map_err(|(i, m)| value_error(format!("{what}.routes[{p}][{i}]: {m}")))?,
            );
        }
        rs.extend(route_edges[k].iter().cloned());
        if rs.is_empty() && origin.is_none() {
            return Err(value_error(format!(
                "{what}: no routes: give routes (node lists) or route_edges (edge lists)"
            )));
        }
        graphs.push(mmp::data::GraphRecord {
            map,
            routes: rs,
            waypoints: waypoints[k].clone(),
            weight: weights[k],
            true_cost: true_costs[k].as_ref().map(|t| t.as_array().to_vec()),
        });
    }
    let ds = py
        .detach(|| {
            mmp::data::GraphDataset::new_part(origin.unwrap_or_default(), feature_names, graphs)
        })
        .map_err(value_error)?;
    Ok(PyGraphData {
        inner: Arc::new(Dataset::Graph(ds)),
    })
}

#[pymethods]
impl PyGraphData {
    /// Builds a checked dataset from per-graph arrays (see `mmp.GraphDataset`).
    #[new]
    #[pyo3(signature = (feature_names, edges, features, n_nodes, coords, routes, route_edges, weights, true_costs))]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        py: Python<'_>,
        feature_names: Vec<String>,
        edges: Vec<PyReadonlyArray2<'_, i64>>,
        features: Vec<PyReadonlyArray2<'_, f64>>,
        n_nodes: Vec<Option<usize>>,
        coords: Vec<Option<PyReadonlyArray2<'_, f64>>>,
        routes: Vec<Vec<Vec<usize>>>,
        route_edges: Vec<Vec<Vec<usize>>>,
        weights: Vec<f64>,
        true_costs: Vec<Option<numpy::PyReadonlyArray1<'_, f64>>>,
    ) -> PyResult<Self> {
        let waypoints = vec![Vec::new(); edges.len()];
        let arrays = GraphArrays {
            edges,
            features,
            n_nodes,
            coords,
            routes,
            route_edges,
            waypoints,
            weights,
            true_costs,
        };
        build_graph_data(py, None, feature_names, arrays)
    }

    /// What unpickling calls: [`PyGraphData::new`] with waypoint routes, for a part of a
    /// larger dataset at `origin` (graph, route), whose graphs may hold no routes.
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn _restore(
        py: Python<'_>,
        origin: (usize, usize),
        feature_names: Vec<String>,
        edges: Vec<PyReadonlyArray2<'_, i64>>,
        features: Vec<PyReadonlyArray2<'_, f64>>,
        n_nodes: Vec<Option<usize>>,
        coords: Vec<Option<PyReadonlyArray2<'_, f64>>>,
        route_edges: Vec<Vec<Vec<usize>>>,
        waypoints: Vec<Vec<Vec<usize>>>,
        weights: Vec<f64>,
        true_costs: Vec<Option<numpy::PyReadonlyArray1<'_, f64>>>,
    ) -> PyResult<Self> {
        let routes = vec![Vec::new(); edges.len()];
        let arrays = GraphArrays {
            edges,
            features,
            n_nodes,
            coords,
            routes,
            route_edges,
            waypoints,
            weights,
            true_costs,
        };
        let origin = mmp::data::GraphPartOrigin {
            graph: origin.0,
            route: origin.1,
        };
        build_graph_data(py, Some(origin), feature_names, arrays)
    }

    /// For pickling: a graph dataset pickles as its arrays, its routes and waypoint routes
    /// and, for a part of a larger dataset (a route shard), where it sits in that one.
    #[allow(clippy::type_complexity)]
    pub(crate) fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, pyo3::types::PyTuple>)> {
        let g = self.graphs();
        let (mut edges, mut feats, mut nodes, mut coords) = (vec![], vec![], vec![], vec![]);
        let (mut route_edges, mut waypoints, mut weights, mut costs) =
            (vec![], vec![], vec![], vec![]);
        for k in 0..g.graphs.len() {
            let rec = &g.graphs[k];
            edges.push(self.edges(py, k)?);
            feats.push(self.features(py, k)?);
            nodes.push(Some(rec.map.graph().n_nodes()));
            coords.push(self.coords(py, k)?);
            route_edges.push(rec.routes.clone());
            waypoints.push(rec.waypoints.clone());
            weights.push(rec.weight);
            costs.push(rec.true_cost.clone().map(|c| c.into_pyarray(py).into_any()));
        }
        let origin = g.origin();
        let args = (
            (origin.graph, origin.route),
            g.feature_names.clone(),
            edges,
            feats,
            nodes,
            coords,
            route_edges,
            waypoints,
            weights,
            costs,
        )
            .into_pyobject(py)?;
        Ok((py.get_type::<PyGraphData>().getattr("_restore")?, args))
    }

    /// Writes `mmp-graph/1`: the manifest at `path` and the `.npy` arrays beside it.
    pub(crate) fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| mmp::io::graph::write_graph_dataset(&path, self.graphs()))
            .map_err(io_error)
    }

    #[getter]
    pub(crate) fn feature_names(&self) -> Vec<String> {
        self.graphs().feature_names.clone()
    }

    #[getter]
    pub(crate) fn n_graphs(&self) -> usize {
        self.graphs().graphs.len()
    }

    #[getter]
    pub(crate) fn n_examples(&self) -> usize {
        self.inner.n_examples()
    }

    /// (nodes, edges) of graph `k`.
    pub(crate) fn shape(&self, k: usize) -> PyResult<(usize, usize)> {
        let g = self.record(k)?.map.graph();
        Ok((g.n_nodes(), g.n_edges()))
    }

    /// The edges of graph `k` as an (E, 2) int64 array of (from-node, to-node).
    pub(crate) fn edges<'py>(&self, py: Python<'py>, k: usize) -> PyResult<Bound<'py, PyAny>> {
        let g = self.record(k)?.map.graph();
        let flat: Vec<i64> = (0..g.n_edges())
            .flat_map(|e| {
                let (u, v) = g.edge(e);
                [u as i64, v as i64]
            })
            .collect();
        Ok(Array2::from_shape_vec((g.n_edges(), 2), flat)
            .map_err(value_error)?
            .into_pyarray(py)
            .into_any())
    }

    /// The edge features of graph `k`, (E, d) float64 (a copy).
    pub(crate) fn features<'py>(&self, py: Python<'py>, k: usize) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.record(k)?.map;
        let e = m.graph().n_edges();
        let flat: Vec<f64> = (0..e).flat_map(|i| m.edge_features(i).to_vec()).collect();
        Ok(Array2::from_shape_vec((e, m.dim()), flat)
            .map_err(value_error)?
            .into_pyarray(py)
            .into_any())
    }

    /// The node coordinates of graph `k`, (N, 2) float64, or None.
    pub(crate) fn coords<'py>(
        &self,
        py: Python<'py>,
        k: usize,
    ) -> PyResult<Option<Bound<'py, PyAny>>> {
        let g = self.record(k)?.map.graph();
        match g.coordinates() {
            Some(c) => {
                let flat: Vec<f64> = c.iter().flat_map(|p| *p).collect();
                Ok(Some(
                    Array2::from_shape_vec((c.len(), 2), flat)
                        .map_err(value_error)?
                        .into_pyarray(py)
                        .into_any(),
                ))
            }
            None => Ok(None),
        }
    }

    /// The demonstrated routes of graph `k`, each as its list of edges.
    pub(crate) fn route_edges(&self, k: usize) -> PyResult<Vec<Vec<usize>>> {
        Ok(self.record(k)?.routes.clone())
    }

    /// The demonstrated routes of graph `k`, each as its list of nodes.
    pub(crate) fn routes(&self, k: usize) -> PyResult<Vec<Vec<usize>>> {
        let rec = self.record(k)?;
        let g = rec.map.graph();
        Ok(rec
            .routes
            .iter()
            .map(|r| {
                std::iter::once(g.edge(r[0]).0)
                    .chain(r.iter().map(|&e| g.edge(e).1))
                    .collect()
            })
            .collect())
    }
}
