//! Planning and solving without a model file, and the generated terrain.

use crate::data::cells_array;
use crate::data::connectivity;
use crate::data::PyGridData;
use crate::errors::value_error;
use crate::observe::abandonable;
use mmp::mdp::MdpBuilder;
use mmp::plan::{GridPlanner, GridSearch, Planner, ValueIteration};
use mmp::train::Dataset;
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use std::sync::Arc;

/// The cheapest path on an (H, W) cost map (costs > 0; +inf or `blocked` cells are
/// impassable): (path as (N, 2) int64 of (row, col), cost).
#[pyfunction]
#[pyo3(signature = (cost_map, start, goal, blocked=None, connectivity=8))]
pub(crate) fn plan<'py>(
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

/// A directed graph from `(E, 2)` int64 `edges` (from-node, to-node) on `n_nodes` nodes
/// (default: the largest id + 1), its compressed rows built once.
fn graph_from_edges(
    edges: &PyReadonlyArray2<'_, i64>,
    n_nodes: Option<usize>,
) -> PyResult<mmp::plan::Graph> {
    let e = edges.as_array();
    if e.ncols() != 2 {
        return Err(value_error(format!(
            "edges: expected shape (E, 2), got {:?}",
            e.shape()
        )));
    }
    let mut pairs = Vec::with_capacity(e.nrows());
    for (i, r) in e.rows().into_iter().enumerate() {
        if r[0] < 0 || r[1] < 0 {
            return Err(value_error(format!(
                "edges[{i}]: node ids must be ≥ 0, got ({}, {})",
                r[0], r[1]
            )));
        }
        pairs.push((r[0] as usize, r[1] as usize));
    }
    let n = n_nodes.unwrap_or_else(|| pairs.iter().map(|&(u, v)| u.max(v) + 1).max().unwrap_or(0));
    mmp::plan::Graph::new(n, &pairs).map_err(|e| value_error(format!("edges: {e}")))
}

/// The cheapest route on a directed graph of `n_nodes` nodes (default: the largest id + 1)
/// with (E, 2) `edges` and their `costs` (> 0, +inf impassable), from node `start` to node
/// `goal`: (nodes, edges, cost), Dijkstra.
#[pyfunction]
#[pyo3(signature = (edges, costs, start, goal, n_nodes=None))]
pub(crate) fn shortest_route<'py>(
    py: Python<'py>,
    edges: PyReadonlyArray2<'py, i64>,
    costs: PyReadonlyArray1<'py, f64>,
    start: usize,
    goal: usize,
    n_nodes: Option<usize>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, f64)> {
    let graph = graph_from_edges(&edges, n_nodes)?;
    PyGraph::from(graph).shortest_route(py, costs, start, goal)
}

/// A directed graph built once for many searches (`mmp.Graph`): one-to-all and all-to-one
/// distances and routes under costs given per call, with the search's buffers kept
/// between calls.
#[pyclass(name = "Graph", module = "mmp._mmp", frozen)]
pub(crate) struct PyGraph {
    graph: mmp::plan::Graph,
    search: std::sync::Mutex<mmp::plan::GraphSearch>,
}

impl From<mmp::plan::Graph> for PyGraph {
    fn from(graph: mmp::plan::Graph) -> Self {
        PyGraph {
            search: std::sync::Mutex::new(mmp::plan::GraphSearch::default()),
            graph,
        }
    }
}

impl PyGraph {
    /// Runs `f` on the graph with the kept search buffers (fresh ones while another thread
    /// holds them), without the GIL.
    fn search<T: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(
                mmp::plan::GraphPlanner<'_>,
                &mut mmp::plan::GraphSearch,
            ) -> Result<T, mmp::plan::PlanError>
            + Send,
    ) -> PyResult<T> {
        py.detach(|| {
            let planner = mmp::plan::GraphPlanner::new(&self.graph);
            match self.search.try_lock() {
                Ok(mut ws) => f(planner, &mut ws),
                Err(_) => f(planner, &mut mmp::plan::GraphSearch::default()),
            }
        })
        .map_err(value_error)
    }
}

/// The costs as a slice, copied only when the array is not contiguous.
fn cost_slice<'a>(costs: &'a PyReadonlyArray1<'_, f64>) -> std::borrow::Cow<'a, [f64]> {
    match costs.as_slice() {
        Ok(s) => std::borrow::Cow::Borrowed(s),
        Err(_) => std::borrow::Cow::Owned(costs.as_array().to_vec()),
    }
}

#[pymethods]
impl PyGraph {
    #[new]
    #[pyo3(signature = (edges, n_nodes=None))]
    fn new(edges: PyReadonlyArray2<'_, i64>, n_nodes: Option<usize>) -> PyResult<Self> {
        graph_from_edges(&edges, n_nodes).map(PyGraph::from)
    }

    #[getter]
    fn n_nodes(&self) -> usize {
        self.graph.n_nodes()
    }

    #[getter]
    fn n_edges(&self) -> usize {
        self.graph.n_edges()
    }

    /// The cheapest cost from `source` to every node (+inf where no route leads).
    fn distances<'py>(
        &self,
        py: Python<'py>,
        costs: PyReadonlyArray1<'py, f64>,
        source: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = cost_slice(&costs);
        let d = self.search(py, |p, ws| p.distances(&c, source, ws))?;
        Ok(d.into_pyarray(py).into_any())
    }

    /// The cheapest cost from every node to `target` (+inf where no route leads).
    fn distances_to<'py>(
        &self,
        py: Python<'py>,
        costs: PyReadonlyArray1<'py, f64>,
        target: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = cost_slice(&costs);
        let d = self.search(py, |p, ws| p.distances_to(&c, target, ws))?;
        Ok(d.into_pyarray(py).into_any())
    }

    /// The cheapest route from `start` to `goal`: (nodes, edges, cost).
    fn shortest_route<'py>(
        &self,
        py: Python<'py>,
        costs: PyReadonlyArray1<'py, f64>,
        start: usize,
        goal: usize,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, f64)> {
        let c = cost_slice(&costs);
        let route = self.search(py, |p, ws| p.shortest_path(&c, start, goal, ws))?;
        Ok(route_tuple(py, &route))
    }
}

/// A route as Python's `(nodes, edges, cost)`: int64 arrays and a float.
pub(crate) fn route_tuple<'py>(
    py: Python<'py>,
    route: &mmp::plan::GraphPath,
) -> (Bound<'py, PyAny>, Bound<'py, PyAny>, f64) {
    let as_i64 = |v: &[usize]| v.iter().map(|&x| x as i64).collect::<Vec<_>>();
    (
        as_i64(&route.nodes).into_pyarray(py).into_any(),
        as_i64(&route.edges).into_pyarray(py).into_any(),
        route.cost,
    )
}

/// Optimal values and a greedy policy of a tabular MDP by value iteration. `transitions`
/// are (s, a, s', p) rows; `reward` has one entry per (s, a) in an (S, A) array; terminal
/// states have value 0 and policy −1.
#[pyfunction]
#[pyo3(signature = (transitions, reward, discount, terminals=None))]
pub(crate) fn solve<'py>(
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
pub(crate) fn generate_nav(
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

/// A synthetic road network with a hidden driver's routes (`mmp gen graph`): (training,
/// held-out) datasets on the same network.
#[pyfunction]
#[pyo3(signature = (nodes, routes, test_routes, seed))]
pub(crate) fn generate_graph(
    py: Python<'_>,
    nodes: usize,
    routes: usize,
    test_routes: usize,
    seed: u64,
) -> PyResult<(crate::data::PyGraphData, crate::data::PyGraphData)> {
    let synth = mmp::roads::RoadSynth {
        nodes,
        routes,
        test_routes,
        seed,
    };
    synth.check().map_err(value_error)?;
    let (train, test) = abandonable(py, move || synth.generate())?.map_err(value_error)?;
    let wrap = |d| crate::data::PyGraphData {
        inner: Arc::new(Dataset::Graph(d)),
    };
    Ok((wrap(train), wrap(test)))
}
