//! In-memory datasets, as read from (and written to) the files of DESIGN §3, and their
//! conversion into learner examples.

use crate::learn::{Bounds, GridExample, GridLoss, GridMap, LearnError, LossKind, TabularExample};
use crate::mdp::{Features, Mdp};
use crate::plan::{Connectivity, GridPlanner};
use std::sync::Arc;

pub use crate::learn::Demo;

/// One tabular example as stored: dynamics, features per state-action row, demos.
#[derive(Debug, Clone, PartialEq)]
pub struct TabularRecord {
    pub mdp: Mdp,
    /// Number of actions A of the file's `s·A + a` feature indexing.
    pub n_actions: usize,
    /// One row per state-action row of `mdp`.
    pub features: Features,
    pub demos: Vec<Demo>,
    pub start: Option<Vec<f64>>,
    pub weight: f64,
}

/// A tabular dataset (`mmp-tabular/1`).
#[derive(Debug, Clone, PartialEq)]
pub struct TabularDataset {
    pub loss: LossKind,
    pub loss_scale: f64,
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
                .map_err(|message| LearnError::Example {
                    example: i,
                    message,
                })
            })
            .collect()
    }

    /// Tabular problems have no sign constraint on rewards.
    pub fn bounds(&self) -> Bounds {
        Bounds::free(self.examples.first().map_or(0, |e| e.features.dim()))
    }
}

/// One map of a grid dataset.
#[derive(Debug, Clone, PartialEq)]
pub struct GridRecord {
    pub map: Arc<GridMap>,
    pub paths: Vec<Vec<(usize, usize)>>,
    pub weight: f64,
    /// Hidden true cost per cell, when the dataset provides one (for evaluation).
    pub true_cost: Option<Vec<f64>>,
}

/// A grid dataset (`mmp-grid/1`).
#[derive(Debug, Clone, PartialEq)]
pub struct GridDataset {
    pub feature_names: Vec<String>,
    pub connectivity: Connectivity,
    pub maps: Vec<GridRecord>,
}

impl GridDataset {
    /// Feature dimension d (the learned weights have d + 1 entries: bias first).
    pub fn dim(&self) -> usize {
        self.feature_names.len()
    }
    /// The planner for map `k`.
    pub fn planner(&self, k: usize) -> GridPlanner {
        let m = &self.maps[k].map;
        GridPlanner {
            rows: m.rows,
            cols: m.cols,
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
                    message: format!("maps[{k}].paths[{p}]: {e}"),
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
