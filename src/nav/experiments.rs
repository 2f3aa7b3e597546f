//! The navigation experiments of `mmp demo`, as library calls: held-out quality against the
//! number of demonstrations, and two behaviours learned from one demonstration each.

use super::terrain::{generate, layer, Terrain};
use super::{evaluate, summarise, true_cost, Behaviour};
use crate::data::GridDataset;
use crate::learn::bundle::BundleParams;
use crate::learn::Silent;
use crate::learn::{Bounds, GridExample, GridLoss, GridMap, LearnError, POSITIVITY_EPSILON};
use crate::plan::{GridPlanner, GridSearch, PlanError};
use std::sync::Arc;
use thiserror::Error;

/// Why an experiment failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ExperimentError {
    #[error(transparent)]
    /// A learner failed.
    Learn(#[from] LearnError),
    #[error(transparent)]
    /// Planning failed.
    Plan(#[from] PlanError),
    #[error("held-out maps[{map}].paths[{path}]: {source}")]
    /// A held-out path could not be planned.
    Evaluate {
        /// The map.
        map: usize,
        /// The path of that map.
        path: usize,
        /// The planner's error.
        source: PlanError,
    },
}

/// The free (unblocked) cell nearest to `cell` in Chebyshev rings (row-major within a ring),
/// or `None` when every cell is blocked.
pub fn nearest_free_cell(map: &GridMap, cell: (usize, usize)) -> Option<(usize, usize)> {
    let (r0, c0) = (cell.0 as isize, cell.1 as isize);
    let free = |r: isize, c: isize| {
        r >= 0
            && c >= 0
            && (r as usize) < map.rows()
            && (c as usize) < map.cols()
            && !map.is_blocked(r as usize * map.cols() + c as usize)
    };
    for ring in 0..map.rows().max(map.cols()) as isize {
        for dr in -ring..=ring {
            for dc in -ring..=ring {
                if dr.abs().max(dc.abs()) == ring && free(r0 + dr, c0 + dc) {
                    return Some(((r0 + dr) as usize, (c0 + dc) as usize));
                }
            }
        }
    }
    None
}

/// One point of the learning curve.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CurvePoint {
    /// Training paths used.
    pub demonstrations: usize,
    /// The λ used: chosen by cross-validation from two demonstrations on.
    pub lambda: f64,
    /// Held-out mean cost ratio.
    pub mean_cost_ratio: Option<f64>,
    /// Held-out mean loss.
    pub mean_loss: f64,
}

/// The first `k` expert paths of `ds` (maps in order), for each `k` of `counts`: trains the
/// bundle learner (λ by [`crate::select`] cross-validation when k ≥ 2, `single_lambda` for
/// one demonstration) and scores it on `test`.
pub fn learning_curve(
    ds: &GridDataset,
    test: &GridDataset,
    counts: &[usize],
    single_lambda: f64,
) -> Result<Vec<CurvePoint>, ExperimentError> {
    let mut out = Vec::with_capacity(counts.len());
    for &k in counts {
        let mut sub = ds.clone();
        let mut left = k;
        for m in &mut sub.maps {
            let take = left.min(m.paths.len());
            m.paths.truncate(take);
            left -= take;
        }
        sub.maps.retain(|m| !m.paths.is_empty());
        let lambda = if k >= 2 {
            crate::select::SelectParams::default()
                .select_grid(&sub, GridLoss::State)?
                .chosen()
                .lambda
        } else {
            single_lambda
        };
        let ex = sub.examples(GridLoss::State, 1.0)?;
        let fit = BundleParams {
            lambda,
            ..Default::default()
        }
        .validate()?
        .fit(&ex, &sub.bounds(1.0, POSITIVITY_EPSILON), &mut Silent)?;
        let e = evaluate(test, &fit.weights).map_err(|e| ExperimentError::Evaluate {
            map: e.map,
            path: e.path,
            source: e.source,
        })?;
        let s = summarise(&e);
        out.push(CurvePoint {
            demonstrations: sub.maps.iter().map(|m| m.paths.len()).sum(),
            lambda,
            mean_cost_ratio: s.mean_cost_ratio,
            mean_loss: s.mean_loss,
        });
    }
    Ok(out)
}

/// One behaviour learned from one demonstration and tried on a new map.
#[derive(Debug, Clone, PartialEq)]
pub struct BehaviourRun {
    /// Which expert.
    pub behaviour: Behaviour,
    /// The expert's demonstration on the training map.
    pub demonstration: Vec<(usize, usize)>,
    /// θ = (bias, weights…) learned from it.
    pub theta: Vec<f64>,
    /// The expert's path and the learned planner's path on the new map.
    pub heldout_expert: Vec<(usize, usize)>,
    /// The learned planner's path on the new map.
    pub heldout_planned: Vec<(usize, usize)>,
    /// True cost of the planned path / the expert's, on the new map.
    pub heldout_cost_ratio: f64,
    /// Fraction of the planned cells on road and in trees.
    pub heldout_on_road: f64,
    /// Fraction of the planned cells in trees.
    pub heldout_in_trees: f64,
}

/// The two-behaviours experiment: on one generated `size`² map, an expert who keeps to roads
/// and one who hides in the trees each demonstrate one path (corner to corner); a model is
/// learned from each (bundle learner at `lambda`) and plans on a second map.
pub struct TwoBehaviours {
    /// The training map's terrain.
    pub train: Terrain,
    /// The training map.
    pub train_map: Arc<GridMap>,
    /// The new map's terrain.
    pub heldout: Terrain,
    /// The new map.
    pub heldout_map: Arc<GridMap>,
    /// One run per behaviour.
    pub runs: Vec<BehaviourRun>,
}

/// Runs [`TwoBehaviours`] (terrain seeds derived from `seed` as `mmp demo` does).
pub fn two_behaviours(
    size: usize,
    seed: u64,
    lambda: f64,
) -> Result<TwoBehaviours, ExperimentError> {
    let train = generate(size, seed.wrapping_mul(1000));
    let train_map = Arc::new(train.to_map());
    let heldout = generate(size, seed.wrapping_mul(1000).wrapping_add(999_331));
    let heldout_map = Arc::new(heldout.to_map());
    let planner = GridPlanner::new(size, size);
    let at = |m: &GridMap, c: (usize, usize)| nearest_free_cell(m, c).unwrap_or(c);
    let (st, gl) = (
        at(&train_map, (size / 10, size / 10)),
        at(&train_map, (size - 1 - size / 10, size - 1 - size / 8)),
    );
    let (hst, hgl) = (
        at(&heldout_map, (size - 1 - size / 10, size / 10)),
        at(&heldout_map, (size / 10, size - 1 - size / 10)),
    );
    let mut ws = GridSearch::default();
    let mut runs = Vec::new();
    for behaviour in [Behaviour::Roads, Behaviour::Trees] {
        let demonstration = planner
            .shortest_path(&true_cost(&train, behaviour), st, gl, &mut ws)?
            .cells;
        let ex = GridExample::new(
            train_map.clone(),
            demonstration.clone(),
            planner,
            GridLoss::State,
            1.0,
            1.0,
        )
        .map_err(|e| LearnError::Example {
            example: 0,
            message: e.to_string(),
        })?;
        let bounds = Bounds::positive_costs(train_map.dim() + 1, 1.0, POSITIVITY_EPSILON);
        let theta = BundleParams {
            lambda,
            ..Default::default()
        }
        .validate()?
        .fit(std::slice::from_ref(&ex), &bounds, &mut Silent)?
        .weights;
        let htruth = true_cost(&heldout, behaviour);
        let hexpert = planner.shortest_path(&htruth, hst, hgl, &mut ws)?;
        let hplan = planner.shortest_path(&heldout_map.cost_map(&theta), hst, hgl, &mut ws)?;
        let ratio = planner.path_cost(&htruth, &hplan.cells) / hexpert.cost;
        let share = |cells: &[(usize, usize)], l: usize| {
            cells
                .iter()
                .filter(|&&(r, c)| heldout_map.cell(r * heldout_map.cols() + c)[l] > 0.5)
                .count() as f64
                / cells.len() as f64
        };
        runs.push(BehaviourRun {
            behaviour,
            heldout_on_road: share(&hplan.cells, layer::ROAD),
            heldout_in_trees: share(&hplan.cells, layer::TREES),
            demonstration,
            theta,
            heldout_expert: hexpert.cells,
            heldout_planned: hplan.cells,
            heldout_cost_ratio: ratio,
        });
    }
    Ok(TwoBehaviours {
        train,
        train_map,
        heldout,
        heldout_map,
        runs,
    })
}
