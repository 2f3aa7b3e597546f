//! The learned model (`mmp-model/1`, DESIGN §3): weights, bias and how they were obtained.

use crate::io::{write_json, IoError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The format tag.
pub const MODEL_FORMAT: &str = "mmp-model/1";

/// What the weights apply to (`grid` when a file does not say).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    #[default]
    /// Cell cost `bias + Σ_j weights[j]·φ_j` on grid maps.
    Grid,
    /// Reward `Σ_j weights[j]·f_j` of a tabular state-action.
    Tabular,
}

/// A trained model as stored on disk.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Model {
    pub format: String,
    /// Optional in files (DESIGN §3 lists the minimum): default `grid`.
    #[serde(default)]
    pub kind: ModelKind,
    pub feature_names: Vec<String>,
    pub weights: Vec<f64>,
    pub bias: f64,
    pub algorithm: String,
    pub lambda: f64,
    /// c(w) of the stored weights on the training set.
    pub objective: f64,
    pub iterations: usize,
    /// Grid models: 4 or 8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub connectivity: Option<u32>,
    /// Optional in files: default `{"kind": "none", "scale": 0}`.
    #[serde(default)]
    pub loss: LossSpec,
    /// Everything else about the run (step rule, mode, seed, gap, timings, dataset sizes).
    #[serde(default)]
    pub training: serde_json::Value,
    /// LEARCH models: the log-cost trees. For them `bias` and `weights` are the log-linear part,
    /// log c(x) = bias + Σ_j weights[j]·φ_j + Σ_k steps[k]·tree_k(φ); tabular LEARCH models
    /// have reward −c per state-action row.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub learch: Option<crate::learn::learch::LearchModel>,
}

/// Why a model cannot be used as asked.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("kind: a tabular model cannot plan on a grid map")]
    Kind,
    #[error("the map has {map} feature layers, the model {model} ({names:?})")]
    Dimension {
        map: usize,
        model: usize,
        names: Vec<String>,
    },
    #[error(transparent)]
    Plan(#[from] crate::plan::PlanError),
}

/// The loss used in training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LossSpec {
    pub kind: String,
    pub scale: f64,
}

impl Default for LossSpec {
    fn default() -> Self {
        LossSpec {
            kind: "none".into(),
            scale: 0.0,
        }
    }
}

impl Model {
    /// θ = (bias, weights…) for grid models, the weights for tabular ones.
    pub fn theta(&self) -> Vec<f64> {
        match self.kind {
            ModelKind::Grid => std::iter::once(self.bias)
                .chain(self.weights.iter().copied())
                .collect(),
            ModelKind::Tabular => self.weights.clone(),
        }
    }

    /// The cost map of a grid model on `map` (+∞ on blocked cells).
    pub fn grid_cost_map(&self, map: &crate::learn::GridMap) -> Vec<f64> {
        match &self.learch {
            Some(l) => l.cost_map(map),
            None => map.cost_map(&self.theta()),
        }
    }

    /// Plans the cheapest path from `start` to `goal` (row, column) on `map` under this grid
    /// model's cost (the model's connectivity, no corner cutting): the one call from a model
    /// to a plan. Errors: a tabular model, a map with another number of feature layers, and
    /// every [`PlanError`](crate::plan::PlanError) (blocked or out-of-map endpoints, an
    /// unreachable goal, non-positive costs).
    pub fn plan(
        &self,
        map: &crate::learn::GridMap,
        start: (usize, usize),
        goal: (usize, usize),
    ) -> Result<crate::plan::GridPath, ModelError> {
        use crate::plan::{Connectivity, GridPlanner, GridSearch};
        if self.kind != ModelKind::Grid {
            return Err(ModelError::Kind);
        }
        if self.weights.len() != map.dim {
            return Err(ModelError::Dimension {
                map: map.dim,
                model: self.weights.len(),
                names: self.feature_names.clone(),
            });
        }
        let cost = self.grid_cost_map(map);
        let planner = GridPlanner {
            rows: map.rows,
            cols: map.cols,
            connectivity: Connectivity::from_count(self.connectivity.unwrap_or(8))
                .unwrap_or(Connectivity::Eight),
            corner_cutting: false,
        };
        Ok(planner.shortest_path(&cost, start, goal, &mut GridSearch::default())?)
    }

    /// The reward per state-action row of a tabular model on `features`: F w, or for LEARCH
    /// models −exp(bias + F w + Σ trees).
    pub fn tabular_reward(&self, features: &crate::mdp::Features) -> Vec<f64> {
        match &self.learch {
            Some(l) => l.tabular_reward(features),
            None => features.dot(&self.weights),
        }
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
        if m.weights.len() != m.feature_names.len() {
            return Err(bad(
                "weights",
                format!(
                    "{} weights for {} feature names",
                    m.weights.len(),
                    m.feature_names.len()
                ),
            ));
        }
        if let Some(i) = m.weights.iter().position(|w| !w.is_finite()) {
            return Err(bad(&format!("weights[{i}]"), "not a finite number".into()));
        }
        if !m.bias.is_finite() {
            return Err(bad("bias", "not a finite number".into()));
        }
        if let Some(l) = &m.learch {
            l.validate(m.feature_names.len())
                .map_err(|msg| bad("learch", msg))?;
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
