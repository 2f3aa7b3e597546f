//! How well a cost model reproduces demonstrations on grid maps (DESIGN §4; routes on graphs:
//! [`evaluate_routes`]): each
//! expert path's start → goal is planned under the model's cost map and compared with the
//! expert's path — the true-cost ratio (1 is perfect), the fraction of expert cells missed,
//! the cell overlap. Below model selection ([`crate::select`]) and every application.

mod graph;

pub use graph::{
    evaluate_routes, summarise_routes, RouteEval, RouteEvalError, RouteSummary, MATCH_OVERLAP,
};

use crate::data::GridDataset;
use crate::learn::GridMap;
use crate::plan::{GoalPaths, GridPath, GridPlanner, GridSearch, PlanError};
use rayon::prelude::*;

/// A path that could not be planned while evaluating: `maps[map].paths[path]`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("maps[{map}].paths[{path}]: {source}")]
#[non_exhaustive]
pub struct EvalError {
    /// The map, in dataset order.
    pub map: usize,
    /// The path of that map.
    pub path: usize,
    #[source]
    /// The planner's error.
    pub source: PlanError,
}

/// Metrics of one planned path against the expert's.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PathEval {
    /// The map, in dataset order.
    pub map: usize,
    /// The path of that map.
    pub path: usize,
    /// True cost of the planned path / true cost of the expert's path (1 is perfect;
    /// below 1 when a noisy expert was itself suboptimal). `None` without a true cost.
    pub cost_ratio: Option<f64>,
    /// Fraction of the expert's cells that the planned path misses.
    pub loss: f64,
    /// |planned ∩ expert| / |planned ∪ expert| over cells (Jaccard overlap).
    pub overlap: f64,
    /// Cells of the planned path.
    pub planned_cells: usize,
    /// Cells of the expert's path.
    pub expert_cells: usize,
}

/// Mean metrics over paths.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EvalSummary {
    /// Paths evaluated.
    pub paths: usize,
    /// Mean cost ratio (`None` without true costs).
    pub mean_cost_ratio: Option<f64>,
    /// Mean loss.
    pub mean_loss: f64,
    /// Mean overlap.
    pub mean_overlap: f64,
}

/// Summarises per-path metrics.
pub fn summarise(evals: &[PathEval]) -> EvalSummary {
    let n = evals.len().max(1) as f64;
    let ratios: Vec<f64> = evals.iter().filter_map(|e| e.cost_ratio).collect();
    EvalSummary {
        paths: evals.len(),
        mean_cost_ratio: (!ratios.is_empty() && ratios.len() == evals.len())
            .then(|| ratios.iter().sum::<f64>() / ratios.len() as f64),
        mean_loss: evals.iter().map(|e| e.loss).sum::<f64>() / n,
        mean_overlap: evals.iter().map(|e| e.overlap).sum::<f64>() / n,
    }
}

/// Plans every path's start → goal on the linear cost map `θ` and compares with the
/// expert. Errors name the map and path.
pub fn evaluate(ds: &GridDataset, theta: &[f64]) -> Result<Vec<PathEval>, EvalError> {
    evaluate_with(ds, &|m: &GridMap| m.cost_map(theta))
}

/// [`evaluate`] for any cost model, given as the map → cost-map function. Paths on one map
/// with the same goal share one backward search ([`crate::plan::GoalPaths`]).
pub fn evaluate_with(
    ds: &GridDataset,
    cost_of: &(dyn Fn(&GridMap) -> Vec<f64> + Sync),
) -> Result<Vec<PathEval>, EvalError> {
    // the paths grouped by (map, goal), in dataset order within each group
    type Goal = (usize, (usize, usize));
    let mut groups: std::collections::BTreeMap<Goal, Vec<usize>> = Default::default();
    for (k, m) in ds.maps.iter().enumerate() {
        for (p, path) in m.paths.iter().enumerate() {
            groups
                .entry((k, *path.last().unwrap()))
                .or_default()
                .push(p);
        }
    }
    let groups: Vec<(Goal, Vec<usize>)> = groups.into_iter().collect();
    let costs: Vec<Vec<f64>> = ds.maps.iter().map(|m| cost_of(&m.map)).collect();
    let truths: Vec<Option<Vec<f64>>> = ds.maps.iter().map(|m| m.true_cost_map()).collect();
    let per_group: Vec<Vec<PathEval>> = groups
        .par_iter()
        .map_init(GridSearch::default, |ws, &((k, goal), ref paths)| {
            let rec = &ds.maps[k];
            let planner = ds.planner(k);
            let error = |p: usize| {
                move |source| EvalError {
                    map: k,
                    path: p,
                    source,
                }
            };
            let mut shared = GoalPaths::new(&planner, &costs[k], goal).map_err(error(paths[0]))?;
            paths
                .iter()
                .map(|&p| {
                    let expert = &rec.paths[p];
                    let planned = shared.path_from(expert[0], ws).map_err(error(p))?;
                    Ok(compare(
                        &planner,
                        truths[k].as_deref(),
                        k,
                        p,
                        &planned,
                        expert,
                    ))
                })
                .collect::<Result<Vec<_>, EvalError>>()
        })
        .collect::<Result<_, EvalError>>()?;
    // back in dataset order
    let mut evals: Vec<PathEval> = per_group.into_iter().flatten().collect();
    evals.sort_by_key(|e| (e.map, e.path));
    Ok(evals)
}

/// Compares a planned path with the expert's; `truth` is the true cost map with +∞ on
/// blocked cells.
fn compare(
    planner: &GridPlanner,
    truth: Option<&[f64]>,
    k: usize,
    p: usize,
    planned: &GridPath,
    expert: &[(usize, usize)],
) -> PathEval {
    use std::collections::HashSet;
    let e: HashSet<(usize, usize)> = expert.iter().copied().collect();
    let q: HashSet<(usize, usize)> = planned.cells.iter().copied().collect();
    let inter = e.intersection(&q).count();
    let union = e.union(&q).count();
    let cost_ratio =
        truth.map(|t| planner.path_cost(t, &planned.cells) / planner.path_cost(t, expert));
    PathEval {
        map: k,
        path: p,
        cost_ratio,
        loss: 1.0 - inter as f64 / e.len() as f64,
        overlap: inter as f64 / union as f64,
        planned_cells: planned.cells.len(),
        expert_cells: expert.len(),
    }
}
