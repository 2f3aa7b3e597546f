//! What the demo measured — `metrics.json`, typed; the report is written from it.

use crate::eval::{EvalSummary, PathEval};
use crate::nav::experiments::CurvePoint;
use crate::train::Trained;
use serde::Serialize;
use std::collections::BTreeMap;

/// Everything the demo measured (`metrics.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DemoMetrics {
    /// The generated data.
    pub dataset: DatasetMetrics,
    /// The main model's training and the subgradient comparison.
    pub training: TrainingMetrics,
    /// The main model on its training paths.
    pub train: EvalSummary,
    /// The main model on the held-out maps.
    pub heldout: EvalSummary,
    /// Every held-out path.
    pub heldout_paths: Vec<PathEval>,
    /// Held-out quality against the number of training paths.
    pub learning_curve: Vec<CurvePoint>,
    /// The two behaviours learned from one map.
    pub behaviours: Vec<BehaviourMetrics>,
    /// The held-out quality of the main learner's iterates along the way.
    pub heldout_history: Vec<HeldOutPoint>,
    /// Wall-clock seconds of the demo.
    pub seconds: f64,
}

/// The generated data.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DatasetMetrics {
    /// Map side in cells.
    pub map_size: usize,
    /// Training maps.
    pub train_maps: usize,
    /// Training paths, over all maps.
    pub train_paths: usize,
    /// Held-out maps.
    pub test_maps: usize,
    /// Held-out paths.
    pub test_paths: usize,
    /// The expert's behaviour.
    pub expert: &'static str,
    /// The feature names.
    pub features: Vec<String>,
}

/// The main model's training (its learner's numbers at the top level) and the
/// subgradient method's on the same objective.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrainingMetrics {
    /// The main model's learner.
    pub algorithm: String,
    /// Its λ (chosen by cross-validation).
    pub lambda: f64,
    /// The main learner's run.
    #[serde(flatten)]
    pub main: LearnerMetrics,
    /// The subgradient method's run at the same λ and loss scale.
    pub subgradient: LearnerMetrics,
}

/// One learner's run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LearnerMetrics {
    /// Iterations run.
    pub iterations: usize,
    /// The objective reached.
    pub objective: f64,
    /// Its certified gap (objective − lower bound).
    pub certified_gap: Option<f64>,
    /// Loss-augmented planning calls.
    pub oracle_calls: Option<u64>,
    /// Wall-clock seconds.
    pub seconds: f64,
}

impl LearnerMetrics {
    /// The numbers of a training run.
    pub fn of(t: &Trained) -> Self {
        LearnerMetrics {
            iterations: t.model.iterations,
            objective: t.model.objective,
            certified_gap: t.model.training.gap,
            oracle_calls: t.model.training.oracle_calls,
            seconds: t.seconds,
        }
    }
}

/// One behaviour learned from one demonstration and planned on a new map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BehaviourMetrics {
    /// Which expert.
    pub expert: &'static str,
    /// The learned bias.
    pub learned_bias: f64,
    /// The learned weight of each feature, by name.
    pub learned_weights: BTreeMap<String, f64>,
    /// True cost of the planned path / the expert's, on the new map.
    pub heldout_cost_ratio: f64,
    /// Fraction of the planned cells on road.
    pub heldout_fraction_on_road: f64,
    /// Fraction of the planned cells in trees.
    pub heldout_fraction_in_trees: f64,
}

/// The held-out quality of one iterate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HeldOutPoint {
    /// The iteration.
    pub iteration: usize,
    /// Held-out mean loss.
    pub mean_loss: f64,
    /// Held-out mean cost ratio.
    pub mean_cost_ratio: Option<f64>,
}
