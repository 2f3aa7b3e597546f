//! The learned model (`mmp-model/1`, DESIGN §3): a typed cost model and how it was obtained.
//!
//! In memory the cost is a [`CostModel`] (a linear model or LEARCH's log-linear model with
//! trees); on disk it is the flat record DESIGN §3 describes (`bias`, `weights` and, for
//! LEARCH, a `learch` object), so files written by earlier versions still read.

use crate::io::{write_json, IoError};
use crate::learn::learch::LearchModel;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The format tag.
pub const MODEL_FORMAT: &str = "mmp-model/1";

pub use crate::data::ModelKind;
use crate::learn::Algorithm;
use crate::report::finite_value;
pub use crate::report::TrainingReport;

/// How features become a cost (grid) or a reward (tabular).
#[derive(Debug, Clone, PartialEq)]
pub enum CostModel {
    /// Grid: cell cost c(x) = bias + Σ_j weights[j]·φ_j(x), or max(floor, bias + w·φ(x))
    /// with a floor (graph: the same per edge). Tabular: reward r(s,a) = Σ_j
    /// weights[j]·f_j(s,a) (bias 0, no floor).
    Linear {
        /// The bias b (grid; 0 for tabular models).
        bias: f64,
        /// The weights, one per feature.
        weights: Vec<f64>,
        /// The least cost of a cell (edge), in cost units: set for models trained with
        /// weights of either sign ([`crate::train::TrainConfig::signed_weights`]), whose
        /// b + w·φ stays ≥ floor on the training features' range but could fall below it
        /// (even below 0) on a map with features outside that range. `None`: b + w·φ as
        /// it is (nonnegative weights keep it ≥ b > 0).
        floor: Option<f64>,
    },
    /// LEARCH: log c(x) = θ₀ + Σ_j θ_j·φ_j(x) + Σ_k η_k·tree_k(φ(x)); tabular reward −c per
    /// state-action row.
    Learch(LearchModel),
}

impl CostModel {
    /// The bias of the (log-)linear part.
    pub fn bias(&self) -> f64 {
        match self {
            CostModel::Linear { bias, .. } => *bias,
            CostModel::Learch(l) => l.theta[0],
        }
    }

    /// The weights of the (log-)linear part, one per feature.
    pub fn weights(&self) -> &[f64] {
        match self {
            CostModel::Linear { weights, .. } => weights,
            CostModel::Learch(l) => &l.theta[1..],
        }
    }
}

/// A trained model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ModelFile", into = "ModelFile")]
pub struct Model {
    /// `mmp-model/1`.
    pub format: String,
    /// Optional in files (DESIGN §3 lists the minimum): default `grid`.
    pub kind: ModelKind,
    /// The feature names, in the order of `weights`.
    pub feature_names: Vec<String>,
    /// The cost (grid) or reward (tabular) as a function of the features.
    pub cost: CostModel,
    /// What made it ([`Origin::Untrained`] for a hand-written model).
    pub algorithm: Origin,
    /// λ of the training objective; NaN when unknown (a hand-written model).
    pub lambda: f64,
    /// c(w) of the stored weights on the training set; NaN when unknown.
    pub objective: f64,
    /// 0 for a hand-written model.
    pub iterations: usize,
    /// Grid models: 4 or 8.
    pub connectivity: Option<u32>,
    /// Optional in files: default `{"kind": "none", "scale": 0}`.
    pub loss: LossSpec,
    /// The training report: everything else about the run (step rule, mode, seed, gap,
    /// timings, dataset sizes, selection table), as stored in the file's `training` object.
    pub training: TrainingReport,
}

/// The `algorithm` of a model that no learner made (a hand-written file without one).
pub const UNTRAINED: &str = "untrained";

/// What made a model — its file's `algorithm`: a learner (`"bundle"`), DAgger around one
/// (`"dagger+bundle"`), coactive learning (`"coactive"`), or nothing (`"untrained"`, a
/// hand-written model). A name this version does not know is kept as it is.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Origin {
    /// A learner of [`crate::train`].
    Learner(Algorithm),
    /// DAgger retraining this learner.
    Dagger(Algorithm),
    /// Coactive learning.
    Coactive,
    #[default]
    /// Nothing: a hand-written model.
    Untrained,
    /// A name this version does not know, kept as it is.
    Other(String),
}

impl Origin {
    /// The name in files.
    pub fn name(&self) -> String {
        match self {
            Origin::Learner(a) => a.name().to_string(),
            Origin::Dagger(a) => format!("dagger+{}", a.name()),
            Origin::Coactive => "coactive".into(),
            Origin::Untrained => UNTRAINED.into(),
            Origin::Other(s) => s.clone(),
        }
    }
    /// The origin a file's `algorithm` names.
    pub fn parse(name: &str) -> Origin {
        if let Ok(a) = name.parse() {
            return Origin::Learner(a);
        }
        if let Some(a) = name.strip_prefix("dagger+").and_then(|a| a.parse().ok()) {
            return Origin::Dagger(a);
        }
        match name {
            "coactive" => Origin::Coactive,
            UNTRAINED => Origin::Untrained,
            other => Origin::Other(other.to_string()),
        }
    }
    /// The learner that fitted the weights, if one did directly.
    pub fn learner(&self) -> Option<Algorithm> {
        match self {
            Origin::Learner(a) => Some(*a),
            _ => None,
        }
    }
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

impl Serialize for Origin {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
    }
}

impl<'de> Deserialize<'de> for Origin {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Origin, D::Error> {
        Ok(Origin::parse(&String::deserialize(d)?))
    }
}

/// The model as stored on disk (DESIGN §3).
#[derive(Serialize, Deserialize)]
struct ModelFile {
    format: String,
    #[serde(default)]
    kind: ModelKind,
    feature_names: Vec<String>,
    weights: Vec<f64>,
    bias: f64,
    /// Optional (a hand-written model has none): default [`UNTRAINED`].
    #[serde(default)]
    algorithm: Origin,
    /// Optional: unknown (NaN in memory) when absent, and then not written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    lambda: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    objective: Option<f64>,
    #[serde(default)]
    iterations: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    connectivity: Option<u32>,
    #[serde(default)]
    loss: LossSpec,
    #[serde(default, deserialize_with = "crate::report::lenient")]
    training: TrainingReport,
    /// LEARCH models: θ = (bias, weights…) and the trees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    learch: Option<LearchModel>,
    /// Linear grid and graph models with weights of either sign: the least cost.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    cost_floor: Option<f64>,
}

impl TryFrom<ModelFile> for Model {
    type Error = String;
    fn try_from(f: ModelFile) -> Result<Model, String> {
        if let Some(floor) = f.cost_floor {
            if !(floor.is_finite() && floor > 0.0) {
                return Err(format!("cost_floor: {floor} must be finite and > 0"));
            }
            if f.kind == ModelKind::Tabular || f.learch.is_some() {
                return Err("cost_floor: applies to linear grid and graph models only".to_string());
            }
        }
        let cost = match f.learch {
            Some(l) => {
                if l.theta.len() != f.weights.len() + 1 {
                    return Err(format!(
                        "learch.theta has {} entries, expected bias + {} weights",
                        l.theta.len(),
                        f.weights.len()
                    ));
                }
                CostModel::Learch(l)
            }
            None => CostModel::Linear {
                bias: f.bias,
                weights: f.weights,
                floor: f.cost_floor,
            },
        };
        Ok(Model {
            format: f.format,
            kind: f.kind,
            feature_names: f.feature_names,
            cost,
            algorithm: f.algorithm,
            lambda: f.lambda.unwrap_or(f64::NAN),
            objective: f.objective.unwrap_or(f64::NAN),
            iterations: f.iterations,
            connectivity: f.connectivity,
            loss: f.loss,
            training: f.training,
        })
    }
}

impl From<Model> for ModelFile {
    fn from(m: Model) -> ModelFile {
        let (bias, weights, learch, cost_floor) = match m.cost {
            CostModel::Linear {
                bias,
                weights,
                floor,
            } => (bias, weights, None, floor),
            CostModel::Learch(l) => (l.theta[0], l.theta[1..].to_vec(), Some(l), None),
        };
        ModelFile {
            format: m.format,
            kind: m.kind,
            feature_names: m.feature_names,
            weights,
            bias,
            algorithm: m.algorithm,
            lambda: finite_value(m.lambda),
            objective: finite_value(m.objective),
            iterations: m.iterations,
            connectivity: m.connectivity,
            loss: m.loss,
            training: m.training,
            learch,
            cost_floor,
        }
    }
}

/// Raises every cost below `floor` to it (+∞, a blocked cell, stays).
fn apply_floor(floor: Option<f64>, cost: &mut [f64]) {
    if let Some(floor) = floor {
        for c in cost {
            *c = c.max(floor);
        }
    }
}

/// Why a model cannot be used as asked.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    #[error("kind: a {model} model cannot plan on a {asked}")]
    /// A model asked to plan on another kind of world (a tabular model on a grid map, a
    /// grid model on a graph…).
    Kind {
        /// The model's kind.
        model: &'static str,
        /// What it was asked to plan on (`grid map`, `graph`).
        asked: &'static str,
    },
    #[error("the map has {map} feature layers, the model {model} ({names:?})")]
    /// A map with another number of feature layers than the model.
    Dimension {
        /// Feature layers of the map.
        map: usize,
        /// Features of the model.
        model: usize,
        /// The model's feature names.
        names: Vec<String>,
    },
    #[error(transparent)]
    /// Planning failed.
    Plan(#[from] crate::plan::PlanError),
    #[error("kind: this is a {model} model, the dataset is {data} data")]
    /// A model of one kind of data applied to the other.
    DataKind {
        /// The model's kind.
        model: &'static str,
        /// The data's kind.
        data: &'static str,
    },
    #[error("the dataset has {data} features, the model {model} ({names:?})")]
    /// A dataset with another number of features than the model.
    Features {
        /// Features of the dataset.
        data: usize,
        /// Features of the model.
        model: usize,
        /// The model's feature names.
        names: Vec<String>,
    },
}

/// What a model assigns to one example or map of a dataset ([`Model::reward_of`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RewardArray {
    /// `[n_states·n_actions]` for a tabular example, `[H, W]` for a grid map.
    pub shape: Vec<usize>,
    /// The values, row-major.
    pub values: Vec<f64>,
}

/// The loss used in training, with its scale ℓ (DESIGN §3: `{"kind", "scale"}`, `kind`
/// `"none"` for a model trained without one, `sigma` beside the smoothed loss's kind).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "LossFile", into = "LossFile")]
pub struct LossSpec {
    /// `None`: trained without a loss (grid MaxEnt, coactive learning).
    pub loss: Option<crate::learn::Loss>,
    /// The loss scale ℓ.
    pub scale: f64,
}

impl Default for LossSpec {
    fn default() -> Self {
        LossSpec {
            loss: None,
            scale: 0.0,
        }
    }
}

/// The `loss` object of a model file.
#[derive(Serialize, Deserialize)]
struct LossFile {
    kind: String,
    scale: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sigma: Option<f64>,
}

impl From<LossSpec> for LossFile {
    fn from(s: LossSpec) -> Self {
        LossFile {
            kind: s.loss.map_or("none", |l| l.name()).into(),
            scale: s.scale,
            sigma: s.loss.and_then(|l| l.sigma()),
        }
    }
}

impl TryFrom<LossFile> for LossSpec {
    type Error = String;
    fn try_from(f: LossFile) -> Result<Self, String> {
        let loss = match f.kind.as_str() {
            "none" => None,
            // the smoothed loss of files written before σ was recorded: the default σ
            name => Some(
                crate::learn::Loss::named(name, f.sigma)
                    .map_err(|e| format!("{}: {}", e.field, e.message))?,
            ),
        };
        Ok(LossSpec {
            loss,
            scale: f.scale,
        })
    }
}

impl Model {
    /// A linear model of θ (grid: bias first, then the weights; tabular: the weights) with
    /// nothing measured yet: objective NaN, 0 iterations, empty `training`.
    pub fn linear(
        kind: ModelKind,
        feature_names: Vec<String>,
        theta: &[f64],
        algorithm: Origin,
        lambda: f64,
        connectivity: Option<u32>,
        loss: LossSpec,
    ) -> Model {
        let (bias, weights) = match kind {
            ModelKind::Grid | ModelKind::Graph => (theta[0], theta[1..].to_vec()),
            ModelKind::Tabular => (0.0, theta.to_vec()),
        };
        Model {
            format: MODEL_FORMAT.into(),
            kind,
            feature_names,
            cost: CostModel::Linear {
                bias,
                weights,
                floor: None,
            },
            algorithm,
            lambda,
            objective: f64::NAN,
            iterations: 0,
            connectivity,
            loss,
            training: TrainingReport::default(),
        }
    }

    /// The weights of the (log-)linear part, one per feature name.
    pub fn weights(&self) -> &[f64] {
        self.cost.weights()
    }

    /// The bias of the (log-)linear part (0 for linear tabular models).
    pub fn bias(&self) -> f64 {
        self.cost.bias()
    }

    /// θ = (bias, weights…) for grid and graph models, the weights for tabular ones.
    pub fn theta(&self) -> Vec<f64> {
        match self.kind {
            ModelKind::Grid | ModelKind::Graph => std::iter::once(self.bias())
                .chain(self.weights().iter().copied())
                .collect(),
            ModelKind::Tabular => self.weights().to_vec(),
        }
    }

    /// The cost map of a grid model on `map` (+∞ on blocked cells).
    pub fn grid_cost_map(&self, map: &crate::learn::GridMap) -> Vec<f64> {
        match &self.cost {
            CostModel::Learch(l) => l.cost_map(map),
            CostModel::Linear { floor, .. } => {
                let mut cost = map.cost_map(&self.theta());
                apply_floor(*floor, &mut cost);
                cost
            }
        }
    }

    /// The cost of every edge of `graph` under this graph model: bias + w·φ(e), or for
    /// LEARCH models exp(log-linear part + Σ trees) of the edge's features.
    pub fn graph_edge_costs(&self, graph: &crate::learn::GraphMap) -> Vec<f64> {
        match &self.cost {
            CostModel::Learch(l) => l.edge_costs(graph),
            CostModel::Linear { floor, .. } => {
                let mut cost = graph.edge_costs(&self.theta());
                apply_floor(*floor, &mut cost);
                cost
            }
        }
    }

    /// Plans the cheapest route from node `start` to node `goal` of `graph` under this graph
    /// model's edge costs: A* when the graph has coordinates (the heuristic k·‖v − goal‖,
    /// k the least cost per unit of straight-line length over the edges, consistent by
    /// construction, so the route is optimal), Dijkstra otherwise. Errors: a model of
    /// another kind, a graph with another number of edge features, and every
    /// [`PlanError`](crate::plan::PlanError) (a node out of range, no route, a cost ≤ 0).
    pub fn plan_route(
        &self,
        graph: &crate::learn::GraphMap,
        start: usize,
        goal: usize,
    ) -> Result<crate::plan::GraphPath, ModelError> {
        if self.kind != ModelKind::Graph {
            return Err(ModelError::Kind {
                model: self.kind.name(),
                asked: "graph",
            });
        }
        if self.weights().len() != graph.dim() {
            return Err(ModelError::Dimension {
                map: graph.dim(),
                model: self.weights().len(),
                names: self.feature_names.clone(),
            });
        }
        let cost = self.graph_edge_costs(graph);
        Ok(
            crate::plan::GraphPlanner::new(graph.graph()).shortest_path_guided(
                &cost,
                start,
                goal,
                &mut crate::plan::GraphSearch::default(),
            )?,
        )
    }

    /// Plans the cheapest path from `start` to `goal` (row, column) on `map` under this grid
    /// model's cost (the model's connectivity, no corner cutting): the one call from a model
    /// to a plan. Errors: a tabular model, a map with another number of feature layers, and
    /// every [`PlanError`](crate::plan::PlanError) (blocked or out-of-map endpoints, an
    /// unreachable goal, non-positive costs).
    ///
    /// ```
    /// use mmp::learn::GridMap;
    /// use mmp::model::Model;
    ///
    /// // a hand-written model: cost 1 + 10 · φ₀; the middle column is costly, but for its
    /// // bottom cell
    /// let model = Model::parse(
    ///     br#"{"format": "mmp-model/1", "feature_names": ["rough"], "weights": [10], "bias": 1}"#,
    ///     "model.json".as_ref(),
    /// )?;
    /// let rough = vec![0., 1., 0., 0., 1., 0., 0., 0., 0.]; // 3 × 3, one feature per cell
    /// let map = GridMap::new(3, 3, 1, rough, None)?;
    /// let path = model.plan(&map, (0, 0), (0, 2))?;
    /// assert!(path.cells.contains(&(2, 1))); // around, through the smooth cell
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn plan(
        &self,
        map: &crate::learn::GridMap,
        start: (usize, usize),
        goal: (usize, usize),
    ) -> Result<crate::plan::GridPath, ModelError> {
        let planner = self.grid_planner(map)?;
        let mut ws = crate::plan::GridSearch::default();
        Ok(match &self.cost {
            // a linear model's costs go row by row straight into the search's own copy of
            // the map: no cost map, no pass to check it (`GridPlanner::shortest_path_by_rows`)
            CostModel::Linear { floor, .. } => {
                let theta = self.theta();
                planner.shortest_path_by_rows(
                    |r, row| {
                        map.cost_row_into(&theta, r, row);
                        apply_floor(*floor, row);
                    },
                    start,
                    goal,
                    &mut ws,
                )?
            }
            CostModel::Learch(l) => {
                planner.shortest_path(&l.cost_map(map), start, goal, &mut ws)?
            }
        })
    }

    /// [`Model::plan`], returning also the cost map it planned on (computed once, for a
    /// caller that shows or saves it).
    pub fn plan_with_costs(
        &self,
        map: &crate::learn::GridMap,
        start: (usize, usize),
        goal: (usize, usize),
    ) -> Result<(crate::plan::GridPath, Vec<f64>), ModelError> {
        let planner = self.grid_planner(map)?;
        let cost = self.grid_cost_map(map);
        let path =
            planner.shortest_path(&cost, start, goal, &mut crate::plan::GridSearch::default())?;
        Ok((path, cost))
    }

    /// The planner of [`Model::plan`] for `map` (the model's connectivity, no corner
    /// cutting), after checking that this is a grid model with the map's feature count.
    fn grid_planner(
        &self,
        map: &crate::learn::GridMap,
    ) -> Result<crate::plan::GridPlanner, ModelError> {
        use crate::plan::{Connectivity, GridPlanner};
        if self.kind != ModelKind::Grid {
            return Err(ModelError::Kind {
                model: self.kind.name(),
                asked: "grid map",
            });
        }
        if self.weights().len() != map.dim() {
            return Err(ModelError::Dimension {
                map: map.dim(),
                model: self.weights().len(),
                names: self.feature_names.clone(),
            });
        }
        Ok(GridPlanner {
            rows: map.rows(),
            cols: map.cols(),
            connectivity: Connectivity::from_count(self.connectivity.unwrap_or(8))
                .unwrap_or(Connectivity::Eight),
            corner_cutting: false,
        })
    }

    /// What the model learned, on every example (tabular) or map (grid) of `data`, for
    /// another tool to read:
    ///
    /// * tabular: the reward of row `s·A + a` (the dataset files' feature indexing), shape
    ///   `[n_states·n_actions]`: F w, or for LEARCH −exp(bias + F w + Σ trees); rows of
    ///   terminal states and of actions a state does not have are 0. Training on the T-step
    ///   unrolled MDP (`horizon`) learns the same reward for every copy (x, t, a) of a row,
    ///   so this is also that model's reward;
    /// * grid: the cost of every cell, shape `[H, W]`: bias + w·φ(x), or max(floor, bias +
    ///   w·φ(x)) for a model with a cost floor (LEARCH: exp(log-cost)), +∞ on blocked cells;
    /// * graph: the cost of every edge, shape `[E]`, in the order of the graph's `edges`:
    ///   bias + w·φ(e), floored alike (LEARCH: exp(log-cost)).
    ///
    /// Errors: a model of the other kind, or of another number of features.
    pub fn reward_of(&self, data: &crate::data::Dataset) -> Result<Vec<RewardArray>, ModelError> {
        use crate::data::Dataset;
        let (want, dim) = match data {
            Dataset::Grid(g) => (ModelKind::Grid, g.dim()),
            Dataset::Tabular(t) => (
                ModelKind::Tabular,
                t.examples.first().map_or(0, |r| r.features.dim()),
            ),
            Dataset::Graph(g) => (ModelKind::Graph, g.dim()),
        };
        if self.kind != want {
            return Err(ModelError::DataKind {
                model: self.kind.name(),
                data: want.name(),
            });
        }
        if dim != self.weights().len() {
            return Err(ModelError::Features {
                data: dim,
                model: self.weights().len(),
                names: self.feature_names.clone(),
            });
        }
        Ok(match data {
            Dataset::Grid(g) => g
                .maps
                .iter()
                .map(|m| RewardArray {
                    shape: vec![m.map.rows(), m.map.cols()],
                    values: self.grid_cost_map(&m.map),
                })
                .collect(),
            Dataset::Tabular(t) => t
                .examples
                .iter()
                .map(|r| {
                    let per_row = self.tabular_reward(&r.features);
                    let a = r.n_actions;
                    let mut values = vec![0.0; r.mdp.n_states() * a];
                    for (row, v) in per_row.iter().enumerate() {
                        let x = r.mdp.state_of_row(row);
                        values[x * a + r.mdp.action_of_row(row) as usize] = *v;
                    }
                    RewardArray {
                        shape: vec![values.len()],
                        values,
                    }
                })
                .collect(),
            Dataset::Graph(g) => g
                .graphs
                .iter()
                .map(|r| RewardArray {
                    shape: vec![r.map.graph().n_edges()],
                    values: self.graph_edge_costs(&r.map),
                })
                .collect(),
        })
    }

    /// The reward per state-action row of a tabular model on `features`: F w, or for LEARCH
    /// models −exp(bias + F w + Σ trees).
    pub fn tabular_reward(&self, features: &crate::mdp::Features) -> Vec<f64> {
        match &self.cost {
            CostModel::Learch(l) => l.tabular_reward(features),
            CostModel::Linear { weights, .. } => features.dot(weights),
        }
    }

    /// The reward of feature rows (an n × d array): a linear grid model's minus its cost,
    /// −max(floor, b + F w) (−(b + F w) without a floor); otherwise
    /// [`Model::tabular_reward`].
    pub fn feature_rewards(&self, features: &crate::mdp::Features) -> Vec<f64> {
        let mut reward = self.tabular_reward(features);
        if let (ModelKind::Grid, CostModel::Linear { bias, floor, .. }) = (self.kind, &self.cost) {
            let floor = floor.unwrap_or(f64::NEG_INFINITY);
            reward.iter_mut().for_each(|r| *r = -(bias + *r).max(floor));
        }
        reward
    }

    /// Reads and validates a model file.
    pub fn read(path: &Path) -> Result<Model, IoError> {
        Model::parse(&crate::io::read_bytes(path)?, path)
    }

    /// [`Model::read`] on bytes already in memory (`path` is only named in errors).
    pub fn parse(bytes: &[u8], path: &Path) -> Result<Model, IoError> {
        let m: Model = crate::io::parse_json(bytes, path)?;
        let bad = |field: &str, msg: String| IoError::invalid(path, field, msg);
        if m.format != MODEL_FORMAT {
            return Err(bad(
                "format",
                format!("expected \"{MODEL_FORMAT}\", found \"{}\"", m.format),
            ));
        }
        if m.weights().len() != m.feature_names.len() {
            return Err(bad(
                "weights",
                format!(
                    "{} weights for {} feature names",
                    m.weights().len(),
                    m.feature_names.len()
                ),
            ));
        }
        if let Some(i) = m.weights().iter().position(|w| !w.is_finite()) {
            return Err(bad(&format!("weights[{i}]"), "not a finite number".into()));
        }
        if !m.bias().is_finite() {
            return Err(bad("bias", "not a finite number".into()));
        }
        if let CostModel::Learch(l) = &m.cost {
            l.validate(m.feature_names.len())
                .map_err(|e| bad(&format!("learch.{}", e.field), e.message))?;
        }
        // a grid model's costs must be positive on the map it plans on; that is checked by
        // the planner there (a hand-written model with bias 0 and positive weights plans on
        // maps whose features are positive)
        Ok(m)
    }

    /// Writes the model atomically.
    pub fn write(&self, path: &Path) -> Result<(), IoError> {
        write_json(path, self)
    }
}
