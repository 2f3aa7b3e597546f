//! Sparse demonstrations: waypoints (keyframes, a GPS track) whose cells in between are
//! latent, learned by the concave–convex procedure of the latent structural SVM (Yu &
//! Joachims, ICML 2009).
//!
//! The latent MMP objective replaces the expert's path by the best completion h of its
//! waypoints under the learned cost: c(w) = λ/2‖w‖² + (1/n) Σ_i β_i [max_μ (F_i w + l_i)·μ −
//! min_h (F_i w)·μ_h], a difference of convex functions. CCCP alternates
//!
//! 1. *completion*: h_i = the cheapest path through the waypoints of demonstration i under
//!    the current cost (the concave part linearised at w_t;
//!    the optimal leg between consecutive waypoints, as
//!    [`crate::plan::GridPlanner::path_through`] joins them, except that a leg between
//!    adjacent waypoints is the demonstrated move);
//! 2. *learning*: the ordinary (convex) problem with the completed paths as expert paths and
//!    the loss defined on them, solved by the configured learner.
//!
//! until no completion changes (each round does not increase the latent objective when the
//! learner solves its problem). Round 0 completes under the box's start (uniform cost: the
//! shortest paths through the waypoints). With waypoints on every cell the completion is
//! the path itself and the result equals ordinary training.

use super::{train_checked, Dataset, TrainConfig, TrainError, Trained};
use crate::data::GridDataset;
use crate::learn::subgradient::{Observer, StopReason};
use crate::learn::POSITIVITY_EPSILON;
use crate::plan::GridSearch;
use serde_json::json;

/// Completion rounds when the config does not say.
pub const DEFAULT_LATENT_ROUNDS: usize = 10;

impl GridDataset {
    /// Whether any map carries waypoint demonstrations.
    pub fn has_waypoints(&self) -> bool {
        self.maps.iter().any(|m| !m.waypoints.is_empty())
    }

    /// Number of waypoint demonstrations.
    pub fn n_waypoint_demos(&self) -> usize {
        self.maps.iter().map(|m| m.waypoints.len()).sum()
    }

    /// The dataset with every expert path replaced by waypoints every `spacing` cells along
    /// it (its start, every `spacing`-th cell, its goal): sparse demonstrations made from
    /// full ones, e.g. to measure what sparser data costs. `spacing` 1 keeps every cell.
    pub fn sparsified(&self, spacing: usize) -> GridDataset {
        let spacing = spacing.max(1);
        let mut out = self.clone();
        for rec in &mut out.maps {
            for path in rec.paths.drain(..) {
                let last = path.len() - 1;
                let w: Vec<(usize, usize)> = path
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| i % spacing == 0 || *i == last)
                    .map(|(_, &c)| c)
                    .collect();
                rec.waypoints.push(w);
            }
        }
        out
    }

    /// The dataset with each waypoint demonstration completed into the cheapest path
    /// through its waypoints under `cost(k)` (the cost map of map k), appended after the
    /// map's own paths; the waypoints are dropped. A leg between adjacent waypoints is the
    /// move itself (the demonstration shows it), so waypoints on every cell complete to
    /// that path. Errors name `maps[k].waypoints[p]`.
    pub fn complete_waypoints(
        &self,
        cost: impl Fn(usize) -> Vec<f64>,
    ) -> Result<GridDataset, TrainError> {
        let mut out = self.clone();
        let mut ws = GridSearch::default();
        for (k, rec) in out.maps.iter_mut().enumerate() {
            if rec.waypoints.is_empty() {
                continue;
            }
            let c = cost(k);
            let planner = self.planner(k);
            let map = &rec.map;
            for (p, w) in rec.waypoints.iter().enumerate() {
                let fail = |message: String| TrainError::Waypoints {
                    map: k,
                    demo: p,
                    message,
                };
                // a leg between adjacent waypoints is the move the demonstration shows;
                // the others are latent: the cheapest path between the two waypoints
                let mut cells = vec![w[0]];
                for leg in w.windows(2) {
                    if planner.is_legal_move(|x| map.is_blocked(x), leg[0], leg[1]) {
                        cells.push(leg[1]);
                    } else {
                        let part = planner
                            .shortest_path(&c, leg[0], leg[1], &mut ws)
                            .map_err(|e| fail(e.to_string()))?;
                        cells.extend_from_slice(&part.cells[1..]);
                    }
                }
                rec.paths.push(cells);
            }
            rec.waypoints.clear();
        }
        Ok(out)
    }
}

/// Trains on a grid dataset with waypoint demonstrations by CCCP (see the module docs).
pub(super) fn train_latent(
    ds: &GridDataset,
    c: &TrainConfig,
    observer: &mut dyn Observer,
) -> Result<Trained, TrainError> {
    let rounds = c.latent_rounds.unwrap_or(DEFAULT_LATENT_ROUNDS);
    let origin = ds
        .bounds(c.loss_scale.unwrap_or(1.0), POSITIVITY_EPSILON)
        .origin();
    let mut completed = Dataset::Grid(ds.complete_waypoints(|k| ds.maps[k].map.cost_map(&origin))?);
    let mut history = Vec::new();
    let mut seconds = 0.0;
    let mut round = 0;
    loop {
        round += 1;
        let mut t = train_checked(&completed, c, None, observer)?;
        seconds += t.seconds;
        let next = ds.complete_waypoints(|k| t.model.grid_cost_map(&ds.maps[k].map))?;
        let Dataset::Grid(previous) = &completed else {
            unreachable!("completions are grid data")
        };
        let changed = previous
            .maps
            .iter()
            .zip(&next.maps)
            .map(|(a, b)| a.paths.iter().zip(&b.paths).filter(|(x, y)| x != y).count())
            .sum::<usize>();
        history.push(json!({"round": round, "objective": t.model.objective, "changed": changed}));
        let converged = changed == 0;
        if converged || round >= rounds || t.stop == StopReason::Interrupted {
            t.model.training["latent"] = json!({
                "waypoint_demos": ds.n_waypoint_demos(),
                "rounds": history,
                "converged": converged,
            });
            t.seconds = seconds;
            t.model.training["seconds"] = json!(seconds);
            return Ok(t);
        }
        completed = Dataset::Grid(next);
    }
}
