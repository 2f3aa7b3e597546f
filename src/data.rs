//! In-memory datasets, as read from (and written to) the files of DESIGN §3, and their
//! conversion into learner examples.

use crate::learn::{
    demo_rows, empirical_start, expert_visitation, loss_vector, Bounds, FieldError, GridExample,
    GridLoss, GridMap, LearnError, LossKind, TabularExample,
};
use crate::mdp::{unroll, unroll_rows, Features, Mdp};
use crate::plan::{Connectivity, GridPlanner};
use std::sync::Arc;

pub use crate::learn::Demo;

/// One tabular example as stored: dynamics, features per state-action row, demos.
#[derive(Debug, Clone, PartialEq)]
pub struct TabularRecord {
    /// The dynamics.
    pub mdp: Mdp,
    /// Number of actions A of the file's `s·A + a` feature indexing.
    pub n_actions: usize,
    /// One row per state-action row of `mdp`.
    pub features: Features,
    /// The demonstrations.
    pub demos: Vec<Demo>,
    /// The start distribution (`None`: the demonstrations' first states).
    pub start: Option<Vec<f64>>,
    /// The example's weight β_i in the objective.
    pub weight: f64,
}

/// A tabular dataset (`mmp-tabular/1`).
#[derive(Debug, Clone, PartialEq)]
pub struct TabularDataset {
    /// The dataset's loss.
    pub loss: LossKind,
    /// The dataset's loss scale ℓ.
    pub loss_scale: f64,
    /// The examples, in file order.
    pub examples: Vec<TabularRecord>,
}

impl TabularDataset {
    /// Learner examples with the dataset's loss, or the given override. Errors name the
    /// example index and the demo step.
    pub fn examples(
        &self,
        loss: Option<LossKind>,
        loss_scale: Option<f64>,
    ) -> Result<Vec<TabularExample>, LearnError> {
        if self.examples.is_empty() {
            return Err(LearnError::NoExamples);
        }
        let kind = loss.unwrap_or(self.loss);
        let scale = loss_scale.unwrap_or(self.loss_scale);
        self.examples
            .iter()
            .enumerate()
            .map(|(i, r)| {
                TabularExample::from_demos(
                    r.mdp.clone(),
                    r.features.clone(),
                    &r.demos,
                    r.start.clone(),
                    kind,
                    scale,
                    r.weight,
                )
                .map_err(|e| e.at(i))
            })
            .collect()
    }

    /// Learner examples on the `horizon`-step time-unrolled MDPs (DESIGN §1, finite-length
    /// demonstrations; [`crate::mdp::unroll`]): the demos' first `horizon` steps are counted
    /// at their time layer, the start distribution (the record's, or the demos' first
    /// states) sits on layer 0, and the features and loss of (x, t, a) are those of (x, a),
    /// the loss computed from the demos on the original MDP. Refuses `horizon = 0` and
    /// unrollings that would not fit in the available memory.
    pub fn unrolled_examples(
        &self,
        loss: Option<LossKind>,
        loss_scale: Option<f64>,
        horizon: usize,
    ) -> Result<Vec<TabularExample>, LearnError> {
        if self.examples.is_empty() {
            return Err(LearnError::NoExamples);
        }
        if horizon == 0 {
            return Err(LearnError::Param {
                name: "horizon",
                message: "0 steps: the horizon must be at least 1".into(),
            });
        }
        let kind = loss.unwrap_or(self.loss);
        let scale = loss_scale.unwrap_or(self.loss_scale);
        let bytes: u64 = self
            .examples
            .iter()
            .map(|r| {
                let m = &r.mdp;
                let per_layer = m.n_transitions() * 12
                    + m.n_rows() * (8 * r.features.dim() + 8 * 6)
                    + m.n_states() * 32;
                per_layer as u64 * (horizon as u64 + 1)
            })
            .sum();
        crate::resources::check_request("horizon", horizon, bytes).map_err(|e| {
            LearnError::Param {
                name: "horizon",
                message: e.to_string(),
            }
        })?;
        self.examples
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let at = |e: FieldError| e.at(i);
                let rows = demo_rows(&r.mdp, &r.demos).map_err(at)?;
                let loss = loss_vector(&r.mdp, &rows, kind, scale);
                let start = r
                    .start
                    .clone()
                    .unwrap_or_else(|| empirical_start(r.mdp.n_states(), &r.demos));
                let mdp = r
                    .mdp
                    .with_start(start)
                    .map_err(|e| at(FieldError::new("start", e.to_string())))?;
                let (unrolled, features) = unroll(&mdp, &r.features, horizon)
                    .map_err(|source| LearnError::Mdp { example: i, source })?;
                let s = mdp.n_states();
                let demos: Vec<Demo> = r
                    .demos
                    .iter()
                    .map(|d| {
                        d.iter()
                            .take(horizon)
                            .enumerate()
                            .map(|(t, &(x, a))| (t * s + x, a))
                            .collect()
                    })
                    .collect();
                let rows = demo_rows(&unrolled, &demos).map_err(at)?;
                let mu = expert_visitation(&unrolled, &rows);
                let loss = unroll_rows(&mdp, &loss, horizon);
                TabularExample::new(unrolled, features, mu, loss, r.weight).map_err(at)
            })
            .collect()
    }

    /// Examples whose demonstrations stop short of a terminal state while the discount still
    /// weighs the steps after them: their expert visitation is under-counted and the
    /// time-unrolled MDP (`--horizon`) is the right model. Returns (example, longest demo,
    /// γ^T — the share of the discounted flow after T steps).
    pub fn truncated_demos(&self) -> Vec<(usize, usize, f64)> {
        let mut out = Vec::new();
        for (i, r) in self.examples.iter().enumerate() {
            let m = &r.mdp;
            // a demo may have ended in a terminal when its last action can lead to one
            let ends_at_terminal = |d: &Demo| {
                d.last()
                    .and_then(|&(x, a)| m.row_of(x, a))
                    .is_some_and(|sa| m.successors(sa).any(|(y, p)| p > 0.0 && m.is_terminal(y)))
            };
            if r.demos.iter().all(ends_at_terminal) {
                continue;
            }
            let longest = r.demos.iter().map(Vec::len).max().unwrap_or(0);
            let tail = m.discount().powi(longest as i32);
            if tail > 0.05 {
                out.push((i, longest, tail));
            }
        }
        out
    }

    /// Tabular problems have no sign constraint on rewards.
    pub fn bounds(&self) -> Bounds {
        Bounds::free(self.examples.first().map_or(0, |e| e.features.dim()))
    }
}

/// One map of a grid dataset.
#[derive(Debug, Clone, PartialEq)]
pub struct GridRecord {
    /// The map: features, blocked cells.
    pub map: Arc<GridMap>,
    /// The demonstrated paths, each from start to goal.
    pub paths: Vec<Vec<(usize, usize)>>,
    /// Sparse demonstrations: ordered cells, start first and goal last, consecutive ones
    /// not necessarily adjacent; training completes each into the cheapest path through
    /// them under the current cost ([`crate::train`], latent completion).
    pub waypoints: Vec<Vec<(usize, usize)>>,
    /// The map's weight β in the objective (each of its paths counts this much).
    pub weight: f64,
    /// Hidden true cost per cell, when the dataset provides one (for evaluation).
    pub true_cost: Option<Vec<f64>>,
}

impl GridRecord {
    /// The true cost per cell with +∞ on blocked cells (what a planner under the true cost
    /// sees), when the record has a true cost.
    pub fn true_cost_map(&self) -> Option<Vec<f64>> {
        self.true_cost.as_ref().map(|t| {
            t.iter()
                .enumerate()
                .map(|(x, &c)| {
                    if self.map.is_blocked(x) {
                        f64::INFINITY
                    } else {
                        c
                    }
                })
                .collect()
        })
    }
}

/// A grid dataset (`mmp-grid/1`).
#[derive(Debug, Clone, PartialEq)]
pub struct GridDataset {
    /// Names of the feature layers, in order.
    pub feature_names: Vec<String>,
    /// The moves planners may make.
    pub connectivity: Connectivity,
    /// The maps, in manifest order.
    pub maps: Vec<GridRecord>,
}

/// A problem with a dataset built in memory, at `field` (e.g. `maps[2].paths[0][5]`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
#[non_exhaustive]
pub struct DatasetError {
    /// The field at fault, as a path.
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

/// A hidden true cost map (row-major, `cols` wide) must be > 0 everywhere.
pub(crate) fn check_true_cost(cost: &[f64], cols: usize) -> Result<(), String> {
    match cost.iter().position(|&c| c.is_nan() || c <= 0.0) {
        Some(i) => Err(format!(
            "true cost at cell ({}, {}) is {}: must be > 0",
            i / cols,
            i % cols,
            cost[i]
        )),
        None => Ok(()),
    }
}

fn dataset_err(field: impl Into<String>, message: impl Into<String>) -> DatasetError {
    DatasetError {
        field: field.into(),
        message: message.into(),
    }
}

/// Waypoints need at least 2 cells, each in the map and free, consecutive ones different;
/// the error gives the index of the offending cell.
fn check_waypoints(map: &GridMap, cells: &[(usize, usize)]) -> Result<(), (usize, String)> {
    if cells.len() < 2 {
        return Err((
            cells.len().saturating_sub(1),
            format!(
                "waypoints need at least 2 cells (start and goal), these have {}",
                cells.len()
            ),
        ));
    }
    for (i, &(r, c)) in cells.iter().enumerate() {
        crate::learn::check_cell(map, (r, c)).map_err(|m| (i, m))?;
        if i > 0 && cells[i - 1] == (r, c) {
            return Err((i, format!("[{r}, {c}] repeats the previous waypoint")));
        }
    }
    Ok(())
}

impl GridDataset {
    /// A checked dataset: at least one feature name and one map, every map with as many
    /// layers as names, weights ≥ 0, every path a valid expert path on its map (in the map,
    /// unblocked, consecutive cells adjacent under `connectivity`), true costs > 0 and of the
    /// map's size. Errors name the field: `maps[k].paths[p][i]`, `maps[k].true_cost`…
    pub fn new(
        feature_names: Vec<String>,
        connectivity: Connectivity,
        maps: Vec<GridRecord>,
    ) -> Result<GridDataset, DatasetError> {
        Self::new_part(0, feature_names, connectivity, maps)
    }

    /// [`GridDataset::new`] for maps `first_map..` of a larger dataset (a shard): errors name
    /// the maps by their index in that dataset.
    pub fn new_part(
        first_map: usize,
        feature_names: Vec<String>,
        connectivity: Connectivity,
        maps: Vec<GridRecord>,
    ) -> Result<GridDataset, DatasetError> {
        if feature_names.is_empty() {
            return Err(dataset_err(
                "feature_names",
                "at least one feature is needed",
            ));
        }
        if maps.is_empty() {
            return Err(dataset_err("maps", "the dataset has no maps"));
        }
        for (k, m) in maps.iter().enumerate() {
            let field = |f: &str| format!("maps[{}].{f}", first_map + k);
            if m.map.dim() != feature_names.len() {
                return Err(dataset_err(
                    field("features"),
                    format!(
                        "{} feature layers, but {} feature names",
                        m.map.dim(),
                        feature_names.len()
                    ),
                ));
            }
            if !(m.weight >= 0.0 && m.weight.is_finite()) {
                return Err(dataset_err(
                    field("weight"),
                    format!("{} must be finite and ≥ 0", m.weight),
                ));
            }
            let planner = GridPlanner {
                rows: m.map.rows(),
                cols: m.map.cols(),
                connectivity,
                corner_cutting: false,
            };
            for (p, cells) in m.paths.iter().enumerate() {
                crate::learn::check_path(&m.map, cells, &planner).map_err(|e| match e.cell {
                    Some(i) => dataset_err(field(&format!("paths[{p}][{i}]")), e.message),
                    None => dataset_err(field(&format!("paths[{p}]")), e.message),
                })?;
            }
            for (p, cells) in m.waypoints.iter().enumerate() {
                check_waypoints(&m.map, cells)
                    .map_err(|(i, e)| dataset_err(field(&format!("waypoints[{p}][{i}]")), e))?;
            }
            if let Some(tc) = &m.true_cost {
                if tc.len() != m.map.cells() {
                    return Err(dataset_err(
                        field("true_cost"),
                        format!(
                            "{} values, expected the map's {}×{}",
                            tc.len(),
                            m.map.rows(),
                            m.map.cols()
                        ),
                    ));
                }
                check_true_cost(tc, m.map.cols())
                    .map_err(|e| dataset_err(field("true_cost"), e))?;
            }
        }
        Ok(GridDataset {
            feature_names,
            connectivity,
            maps,
        })
    }

    /// Feature dimension d (the learned weights have d + 1 entries: bias first).
    pub fn dim(&self) -> usize {
        self.feature_names.len()
    }
    /// The planner for map `k`.
    pub fn planner(&self, k: usize) -> GridPlanner {
        let m = &self.maps[k].map;
        GridPlanner {
            rows: m.rows(),
            cols: m.cols(),
            connectivity: self.connectivity,
            corner_cutting: false,
        }
    }
    /// One learner example per path. Errors name `maps[k].paths[p]` and the cell index.
    pub fn examples(
        &self,
        loss: GridLoss,
        loss_scale: f64,
    ) -> Result<Vec<GridExample>, LearnError> {
        self.examples_part(0, loss, loss_scale)
    }

    /// [`GridDataset::examples`] of a dataset that holds maps `first_map..` of a larger one:
    /// messages name the maps by their index there.
    pub(crate) fn examples_part(
        &self,
        first_map: usize,
        loss: GridLoss,
        loss_scale: f64,
    ) -> Result<Vec<GridExample>, LearnError> {
        let mut out = Vec::new();
        for (k, rec) in self.maps.iter().enumerate() {
            for (p, path) in rec.paths.iter().enumerate() {
                let e = GridExample::new(
                    rec.map.clone(),
                    path.clone(),
                    self.planner(k),
                    loss,
                    loss_scale,
                    rec.weight,
                )
                .map_err(|e| LearnError::Example {
                    example: out.len(),
                    message: format!("maps[{}].paths[{p}]: {e}", first_map + k),
                })?;
                out.push(e);
            }
        }
        if out.is_empty() {
            return Err(LearnError::NoExamples);
        }
        Ok(out)
    }
    /// `(map, path)` of learner example `i` (examples run over maps, then their paths).
    pub fn example_origin(&self, mut i: usize) -> Option<(usize, usize)> {
        for (k, rec) in self.maps.iter().enumerate() {
            if i < rec.paths.len() {
                return Some((k, i));
            }
            i -= rec.paths.len();
        }
        None
    }
    /// The positivity box of DESIGN "Positivity" with margin `epsilon`.
    pub fn bounds(&self, loss_scale: f64, epsilon: f64) -> Bounds {
        Bounds::positive_costs(self.dim() + 1, loss_scale, epsilon)
    }
}

/// What the driver knows of the whole dataset without its maps: the kind, the feature
/// names, the connectivity (grid), the default loss (tabular) and how many examples each
/// part holds. The parts a dataset is split into for distributed training are its grid
/// maps, its tabular examples, and a graph dataset's *routes* (so that one large graph
/// splits over shards: each shard holding routes of a graph holds that graph).
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetHeader {
    /// Grid, tabular or graph.
    pub kind: ModelKind,
    /// Grid and graph: the dataset's names; tabular: f0, f1, … (d of them).
    pub feature_names: Vec<String>,
    /// Grid only: 4 or 8.
    pub connectivity: Option<u32>,
    /// Examples in each part: expert paths per grid map, 1 per tabular example, 1 per
    /// graph route.
    pub examples_per_part: Vec<usize>,
    /// Graph only: routes per graph, in order (empty for the other kinds).
    pub routes_per_graph: Vec<usize>,
    /// Tabular only: the dataset's loss and loss scale (the defaults of the config).
    pub tabular_loss: Option<(crate::learn::LossKind, f64)>,
    /// Grid and graph: whether any map or graph has waypoint demonstrations (not
    /// distributed).
    pub waypoints: bool,
}

impl DatasetHeader {
    /// What the parts are, as error messages name them: "maps", "examples" or "routes".
    pub fn part_noun(&self) -> &'static str {
        match self.kind {
            ModelKind::Grid => "maps",
            ModelKind::Tabular => "examples",
            ModelKind::Graph => "routes",
        }
    }

    /// Number of parts (grid maps, tabular examples, graph routes).
    pub fn n_parts(&self) -> usize {
        self.examples_per_part.len()
    }

    /// Number of learner examples.
    pub fn n_examples(&self) -> usize {
        self.examples_per_part.iter().sum()
    }

    /// Up to `n` contiguous, non-empty ranges of parts with about equal numbers of examples
    /// (parts without examples ride along with their neighbours).
    pub fn split(&self, n: usize) -> Vec<std::ops::Range<usize>> {
        let parts = self.n_parts();
        let n = n.clamp(1, parts.max(1));
        let total = self.n_examples().max(1);
        let e = &self.examples_per_part;
        let mut out = Vec::with_capacity(n);
        let (mut start, mut seen) = (0, 0);
        for j in 0..n {
            let later = n - j - 1;
            let mut end = parts;
            if later > 0 {
                // at least one part, then more while short of the share and parts remain
                // for every later shard
                end = start + 1;
                seen += e[start];
                while end < parts - later && seen * n < total * (j + 1) {
                    seen += e[end];
                    end += 1;
                }
            }
            out.push(start..end);
            start = end;
        }
        out
    }
}

/// What the weights apply to (`grid` when a file does not say).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    #[default]
    /// Cell cost `bias + Σ_j weights[j]·φ_j` on grid maps.
    Grid,
    /// Reward `Σ_j weights[j]·f_j` of a tabular state-action.
    Tabular,
    /// Edge cost `bias + Σ_j weights[j]·φ_j(e)` on directed graphs (DESIGN §2b).
    Graph,
}

crate::names::named_enum!(ModelKind, "model kind", {
    Grid => "grid",
    Tabular => "tabular",
    Graph => "graph",
});

impl ModelKind {
    /// Whether the model is a positive cost with a bias (grid and graph), rather than a
    /// free reward (tabular).
    pub fn is_cost(self) -> bool {
        !matches!(self, ModelKind::Tabular)
    }
}

/// A dataset of either kind, as read by [`crate::train::read_dataset`].
#[derive(Debug, Clone, PartialEq)]
pub enum Dataset {
    /// A grid dataset.
    Grid(GridDataset),
    /// A tabular dataset.
    Tabular(TabularDataset),
    /// A graph dataset (routes on road networks and other directed graphs).
    Graph(GraphDataset),
}

impl Dataset {
    /// About how many variables the compact QP (`Algorithm::Qp`) has: one value variable per
    /// state (grid cell) of every example. Its solve grows superlinearly with it: 3 000
    /// variables take under a second, the demo's 131 000 two minutes.
    pub fn qp_variables(&self) -> usize {
        match self {
            Dataset::Grid(g) => g
                .maps
                .iter()
                .map(|m| m.map.rows() * m.map.cols() * (m.paths.len() + m.waypoints.len()))
                .sum(),
            Dataset::Tabular(t) => t.examples.iter().map(|r| r.mdp.n_states()).sum(),
            Dataset::Graph(g) => g
                .graphs
                .iter()
                .map(|r| r.map.graph().n_nodes() * (r.routes.len() + r.waypoints.len()))
                .sum(),
        }
    }

    /// The kind of model this dataset trains.
    pub fn kind(&self) -> ModelKind {
        match self {
            Dataset::Grid(_) => ModelKind::Grid,
            Dataset::Tabular(_) => ModelKind::Tabular,
            Dataset::Graph(_) => ModelKind::Graph,
        }
    }

    /// Whether any demonstration is given as waypoints (completed during training).
    pub fn has_waypoints(&self) -> bool {
        match self {
            Dataset::Grid(g) => g.has_waypoints(),
            Dataset::Graph(g) => g.has_waypoints(),
            Dataset::Tabular(_) => false,
        }
    }

    /// Number of learner examples (grid paths, tabular examples).
    pub fn n_examples(&self) -> usize {
        match self {
            Dataset::Grid(g) => g
                .maps
                .iter()
                .map(|m| m.paths.len() + m.waypoints.len())
                .sum(),
            Dataset::Tabular(t) => t.examples.len(),
            Dataset::Graph(g) => g
                .graphs
                .iter()
                .map(|r| r.routes.len() + r.waypoints.len())
                .sum(),
        }
    }
}

/// One graph of a graph dataset (`mmp-graph/1`, DESIGN §2b): the graph with its edge
/// features, the demonstrated routes (as edges), sparse waypoint routes (as nodes), the
/// graph's weight β and its hidden true edge costs when given.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphRecord {
    /// The graph and its edge features.
    pub map: Arc<crate::learn::GraphMap>,
    /// Demonstrated routes, each as its edges in order.
    pub routes: Vec<Vec<usize>>,
    /// Sparse demonstrations: ordered nodes, start first and goal last, consecutive ones
    /// not necessarily joined by an edge.
    pub waypoints: Vec<Vec<usize>>,
    /// The graph's weight β in the objective (each of its routes counts this much).
    pub weight: f64,
    /// True cost per edge (> 0), for evaluation and simulated experts.
    pub true_cost: Option<Vec<f64>>,
}

/// Where a part of a larger graph dataset sits in it (a shard of its routes, for
/// distributed training, which may cut one graph's routes between shards): graph k of the
/// part is graph `graph + k` of the whole, and route p of the part's first graph is route
/// `route + p` of that graph (its later graphs hold their routes from the first). A whole
/// dataset is its own part at (0, 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GraphPartOrigin {
    /// Index of the part's first graph in the whole dataset.
    pub graph: usize,
    /// Index, in that graph, of the part's first route.
    pub route: usize,
}

impl GraphPartOrigin {
    /// `(graph, route)` in the whole dataset of route `p` of the part's graph `k`.
    pub fn locate(&self, k: usize, p: usize) -> (usize, usize) {
        (self.graph + k, if k == 0 { self.route + p } else { p })
    }
}

/// A graph dataset (`mmp-graph/1`): graphs sharing one list of edge features.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphDataset {
    /// Names of the edge features, in order.
    pub feature_names: Vec<String>,
    /// The graphs, in manifest order.
    pub graphs: Vec<GraphRecord>,
    /// Where these graphs and routes sit in the dataset they were cut from (errors name
    /// them there); (0, 0) for a whole dataset.
    pub(crate) origin: GraphPartOrigin,
}

impl GraphDataset {
    /// Checks every graph against the feature names, every weight, true cost, route and
    /// waypoint list; errors name `graphs[k].…`.
    pub fn new(feature_names: Vec<String>, graphs: Vec<GraphRecord>) -> Result<Self, DatasetError> {
        Self::new_part(GraphPartOrigin::default(), feature_names, graphs)
    }

    /// [`GraphDataset::new`] for a part of a larger dataset that starts at `origin` (a shard
    /// of its routes): errors name the graphs and routes by their indices in that dataset.
    pub fn new_part(
        origin: GraphPartOrigin,
        feature_names: Vec<String>,
        graphs: Vec<GraphRecord>,
    ) -> Result<Self, DatasetError> {
        let err = |field: String, message: String| DatasetError { field, message };
        for (k0, g) in graphs.iter().enumerate() {
            let k = origin.graph + k0;
            let at = |f: &str| format!("graphs[{k}].{f}");
            if g.map.dim() != feature_names.len() {
                return Err(err(
                    at("features"),
                    format!(
                        "{} features per edge, feature_names lists {}",
                        g.map.dim(),
                        feature_names.len()
                    ),
                ));
            }
            if !(g.weight.is_finite() && g.weight >= 0.0) {
                return Err(err(
                    at("weight"),
                    format!("{} must be finite and ≥ 0", g.weight),
                ));
            }
            if let Some(tc) = &g.true_cost {
                if tc.len() != g.map.graph().n_edges() {
                    return Err(err(
                        at("true_cost"),
                        format!("{} costs for {} edges", tc.len(), g.map.graph().n_edges()),
                    ));
                }
                if let Some(e) = tc.iter().position(|c| !(c.is_finite() && *c > 0.0)) {
                    return Err(err(
                        format!("graphs[{k}].true_cost[{e}]"),
                        format!("{} must be finite and > 0", tc[e]),
                    ));
                }
            }
            for (p, route) in g.routes.iter().enumerate() {
                let p = origin.locate(k0, p).1;
                crate::learn::GraphExample::new(g.map.clone(), route.clone(), 1.0, 1.0).map_err(
                    |e| {
                        err(
                            format!("graphs[{k}].routes[{p}]{}", field_suffix(&e.field)),
                            e.message,
                        )
                    },
                )?;
            }
            let n = g.map.graph().n_nodes();
            for (p, w) in g.waypoints.iter().enumerate() {
                if w.len() < 2 {
                    return Err(err(
                        format!("graphs[{k}].waypoints[{p}]"),
                        format!("{} nodes: give the start and the goal at least", w.len()),
                    ));
                }
                if let Some(i) = w.iter().position(|&v| v >= n) {
                    return Err(err(
                        format!("graphs[{k}].waypoints[{p}][{i}]"),
                        format!("node {} is out of range (the graph has {n} nodes)", w[i]),
                    ));
                }
            }
        }
        Ok(GraphDataset {
            feature_names,
            graphs,
            origin,
        })
    }

    /// Where this dataset sits in the one it was cut from ((0, 0) for a whole dataset).
    pub fn origin(&self) -> GraphPartOrigin {
        self.origin
    }

    /// Features per edge, d (the model has d + 1 weights: the bias first).
    pub fn dim(&self) -> usize {
        self.feature_names.len()
    }

    /// Number of demonstrated routes (waypoint routes not counted), over every graph.
    pub fn n_routes(&self) -> usize {
        self.graphs.iter().map(|g| g.routes.len()).sum()
    }

    /// Whether any graph has waypoint routes.
    pub fn has_waypoints(&self) -> bool {
        self.graphs.iter().any(|g| !g.waypoints.is_empty())
    }

    /// The feature that measures an edge's length (DESIGN §2b): the one named `length` or
    /// `length_<unit>` (`length_m`, `length_km`…), if any; the edge overlap of evaluation
    /// weighs edges by it (by 1 each otherwise).
    pub fn length_feature(&self) -> Option<usize> {
        self.feature_names
            .iter()
            .position(|n| n == "length" || n.starts_with("length_"))
    }

    /// `(graph, route)` of learner example `i` (examples run over graphs, then their
    /// routes), numbered in the whole dataset when this is a part of one.
    pub fn example_origin(&self, mut i: usize) -> Option<(usize, usize)> {
        for (k, rec) in self.graphs.iter().enumerate() {
            if i < rec.routes.len() {
                return Some(self.origin.locate(k, i));
            }
            i -= rec.routes.len();
        }
        None
    }

    /// One example per route, in dataset order, with loss scale ℓ; each has its graph's
    /// weight. Errors name `graphs[k].routes[p]`, in the whole dataset when this is a part
    /// of one ([`GraphDataset::origin`]).
    pub fn examples(&self, loss_scale: f64) -> Result<Vec<crate::learn::GraphExample>, LearnError> {
        let mut out = Vec::new();
        for (k0, g) in self.graphs.iter().enumerate() {
            for (p0, route) in g.routes.iter().enumerate() {
                let (k, p) = self.origin.locate(k0, p0);
                let e = crate::learn::GraphExample::new(
                    g.map.clone(),
                    route.clone(),
                    loss_scale,
                    g.weight,
                )
                .map_err(|e| LearnError::Example {
                    example: out.len(),
                    message: format!(
                        "graphs[{k}].routes[{p}]{}: {}",
                        field_suffix(&e.field),
                        e.message
                    ),
                })?;
                out.push(e);
            }
        }
        if out.is_empty() {
            return Err(LearnError::NoExamples);
        }
        Ok(out)
    }

    /// The positive-cost box for loss scale ℓ: bias ≥ ℓ + ε, weights ≥ 0.
    pub fn bounds(&self, loss_scale: f64, epsilon: f64) -> Bounds {
        Bounds::positive_costs(self.dim() + 1, loss_scale, epsilon)
    }
}

/// A route's error field (`route[3]`) as the suffix of its dataset field (`[3]`).
fn field_suffix(field: &str) -> &str {
    field.strip_prefix("route").unwrap_or("")
}
