//! Learning from feedback cheaper than full demonstrations, with a simulated expert that
//! plans optimally under each map's hidden true cost (grid datasets with `true_cost`).
//!
//! * **DAgger** (Ross, Gordon & Bagnell, AISTATS 2011): each round plans fresh queries (or
//!   the training queries again) with the current model, asks the expert for the optimal
//!   path to the goal from states on the learner's own plan (its start and every k cells),
//!   adds those paths to the aggregate dataset and retrains on all of it, warm-started at the
//!   previous round's weights (bundle and subgradient), with the regularisation per original
//!   demonstration kept (λ_r = λ₀·n₀/n_r; see [`dagger`] for why). Retraining the
//!   λ-regularised MMP objective on the aggregate is follow-the-leader on strongly convex
//!   losses, a no-regret online learner.
//! * **Coactive learning** (Shivaswamy & Joachims 2012; Jain, Wojcik, Joachims & Saxena,
//!   NIPS 2013): each round proposes the plan y_t = argmin θ_t·Φ(y) for one query; the user
//!   improves a window of it (the true-cost optimal sub-path between two of its cells), ȳ_t;
//!   the preference perceptron steps θ_{t+1} = Π_W(θ_t + η (Φ(y_t) − Φ(ȳ_t))) (costs: the
//!   improvement should become cheaper), projected onto the positive-cost box W. The
//!   regret of round t is true cost(y_t) / true cost(optimal) − 1.
//!
//! Both loops are deterministic for their seed; they report each round to a caller's
//! function, which may stop them (the model so far is returned).

use crate::data::{GridDataset, GridRecord};
use crate::learn::GridMap;
use crate::model::Model;
use crate::plan::{GridPath, GridSearch, PlanError};
use crate::rng::Rng;
use crate::train::TrainError;
use std::sync::Arc;

#[cfg(feature = "plots")]
mod charts;
mod coactive;
mod dagger;
mod terrain;

#[cfg(feature = "plots")]
pub use charts::{coactive_chart, dagger_chart};
pub use coactive::{
    coactive, coactive_graph, coactive_on, CoactiveConfig, CoactiveOutcome, CoactiveRound,
};
pub use dagger::{
    dagger, dagger_graph, dagger_on, doubtful_queries, DaggerConfig, DaggerOutcome, DaggerQueries,
    DaggerRound, DEFAULT_CANDIDATES,
};
pub use terrain::{GraphTerrain, GridTerrain, Terrain};

/// Why an interactive run failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum InteractiveError {
    #[error(
        "{list}[{map}]: no true_cost, so there is no expert to ask (generate data with `mmp gen nav` or `mmp gen graph`)"
    )]
    /// A map (graph) without a true cost: no simulated expert to ask.
    NoTrueCost {
        /// `maps` or `graphs`: where the dataset lists it.
        list: &'static str,
        /// The map or graph, in dataset order.
        map: usize,
    },
    #[error("the dataset has no full {0} to take queries from (waypoint demonstrations are not queries: give full paths or routes)")]
    /// No demonstration to take a query (start, goal) from.
    NoQueries(&'static str),
    #[error("{0}")]
    /// Data of a kind the loops do not take (tabular), or a test set of another kind than
    /// the training data.
    DataKind(String),
    #[error("{option} {value}: {message}")]
    /// A setting out of range.
    Setting {
        /// The setting, by field name.
        option: &'static str,
        /// Its value.
        value: String,
        /// What is wrong with it.
        message: &'static str,
    },
    #[error("{list}[{map}]: planning failed: {source}")]
    /// Planning on a map failed.
    Plan {
        /// `maps` or `graphs`.
        list: &'static str,
        /// The map.
        map: usize,
        /// The planner's error.
        source: PlanError,
    },
    #[error("{list}[{map}]: {source}")]
    /// A model could not be applied to a map.
    Model {
        /// `maps` or `graphs`.
        list: &'static str,
        /// The map.
        map: usize,
        /// The model's error.
        source: crate::model::ModelError,
    },
    #[error(transparent)]
    /// Training failed.
    Train(#[from] TrainError),
}

/// Checks that `train` is grid or graph data and `test`, when given, of the same kind.
fn check_kinds(
    train: &crate::train::Dataset,
    test: Option<&crate::train::Dataset>,
) -> Result<(), InteractiveError> {
    if let crate::train::Dataset::Tabular(_) = train {
        return Err(InteractiveError::DataKind(
            "interactive learning takes grid or graph datasets, not tabular ones".into(),
        ));
    }
    match test {
        Some(t) if t.kind() != train.kind() => Err(InteractiveError::DataKind(format!(
            "test: a {} dataset, but the training data is {}",
            t.kind().name(),
            train.kind().name()
        ))),
        _ => Ok(()),
    }
}

/// [`dagger`] or [`dagger_graph`], as the data is (`test` of the same kind).
pub fn dagger_dataset(
    train: &crate::train::Dataset,
    test: Option<&crate::train::Dataset>,
    c: &DaggerConfig,
    progress: &mut dyn FnMut(&DaggerRound) -> crate::learn::Control,
) -> Result<DaggerOutcome, InteractiveError> {
    use crate::train::Dataset;
    check_kinds(train, test)?;
    match (train, test) {
        (Dataset::Grid(g), None) => dagger(g, None, c, progress),
        (Dataset::Grid(g), Some(Dataset::Grid(t))) => dagger(g, Some(t), c, progress),
        (Dataset::Graph(g), None) => dagger_graph(g, None, c, progress),
        (Dataset::Graph(g), Some(Dataset::Graph(t))) => dagger_graph(g, Some(t), c, progress),
        _ => unreachable!("refused by check_kinds"),
    }
}

/// [`coactive`] or [`coactive_graph`], as the data is (`test` of the same kind).
pub fn coactive_dataset(
    train: &crate::train::Dataset,
    test: Option<&crate::train::Dataset>,
    c: &CoactiveConfig,
    progress: &mut dyn FnMut(&CoactiveRound) -> crate::learn::Control,
) -> Result<CoactiveOutcome, InteractiveError> {
    use crate::train::Dataset;
    check_kinds(train, test)?;
    match (train, test) {
        (Dataset::Grid(g), None) => coactive(g, None, c, progress),
        (Dataset::Grid(g), Some(Dataset::Grid(t))) => coactive(g, Some(t), c, progress),
        (Dataset::Graph(g), None) => coactive_graph(g, None, c, progress),
        (Dataset::Graph(g), Some(Dataset::Graph(t))) => coactive_graph(g, Some(t), c, progress),
        _ => unreachable!("refused by check_kinds"),
    }
}

/// Which interactive loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InteractiveMode {
    /// [`dagger`].
    Dagger,
    /// [`coactive`].
    Coactive,
}

crate::names::named_enum!(InteractiveMode, "mode", {
    Dagger => "dagger",
    Coactive => "coactive",
});

/// One planning problem: a start and a goal on one map (graph) of the dataset; places are
/// grid cells (row, column) by default, graph nodes on graphs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Query<N = (usize, usize)> {
    /// The map, in dataset order.
    pub map: usize,
    /// The start.
    pub start: N,
    /// The goal.
    pub goal: N,
}

/// The simulated expert: the optimal planner under each map's true cost.
pub struct Expert<'a> {
    ds: &'a GridDataset,
    /// True cost per map, +∞ on blocked cells.
    costs: Vec<Vec<f64>>,
}

impl<'a> Expert<'a> {
    /// The expert of `ds`; every map needs a true cost.
    pub fn new(ds: &'a GridDataset) -> Result<Self, InteractiveError> {
        let costs = ds
            .maps
            .iter()
            .enumerate()
            .map(|(k, r)| {
                r.true_cost_map().ok_or(InteractiveError::NoTrueCost {
                    list: "maps",
                    map: k,
                })
            })
            .collect::<Result<_, InteractiveError>>()?;
        Ok(Expert { ds, costs })
    }

    /// The optimal path from `from` to `to` on map `k`.
    pub fn path(
        &self,
        k: usize,
        from: (usize, usize),
        to: (usize, usize),
        ws: &mut GridSearch,
    ) -> Result<GridPath, InteractiveError> {
        self.ds
            .planner(k)
            .shortest_path(&self.costs[k], from, to, ws)
            .map_err(|source| InteractiveError::Plan {
                list: "maps",
                map: k,
                source,
            })
    }

    /// The expert's optimal paths to `goal` on map `k`, sharing one backward search.
    pub fn paths_to(
        &self,
        k: usize,
        goal: (usize, usize),
    ) -> Result<crate::plan::GoalPaths<'_>, InteractiveError> {
        crate::plan::GoalPaths::new(&self.ds.planner(k), &self.costs[k], goal).map_err(|source| {
            InteractiveError::Plan {
                list: "maps",
                map: k,
                source,
            }
        })
    }

    /// The true cost of a path on map `k`.
    pub fn cost(&self, k: usize, path: &[(usize, usize)]) -> f64 {
        self.ds.planner(k).path_cost(&self.costs[k], path)
    }
}

/// The queries of a dataset: the start and goal of every expert path, in order.
pub fn queries(ds: &GridDataset) -> Vec<Query> {
    ds.maps
        .iter()
        .enumerate()
        .flat_map(|(k, r)| {
            r.paths.iter().filter(|p| p.len() >= 2).map(move |p| Query {
                map: k,
                start: p[0],
                goal: *p.last().expect("two cells"),
            })
        })
        .collect()
}

/// `count` seeded random queries on the maps of `ds` (cycling through the maps), between
/// free cells joined by legal moves (one connected component under the dataset's move
/// rules) and at least half the map's side apart when such pairs are found.
pub fn random_queries(ds: &GridDataset, count: usize, seed: u64) -> Vec<Query> {
    let maps_used = count.min(ds.maps.len());
    let components: Vec<Vec<u32>> = (0..maps_used).map(|k| components(ds, k)).collect();
    let mut rng = Rng(seed ^ 0xD1B5_4A32_D192_ED03);
    (0..count)
        .map(|i| {
            let k = i % ds.maps.len();
            let m = &ds.maps[k].map;
            let component = &components[k];
            let joined = |a: usize, b: usize| component[a] == component[b];
            let best = super::far_pair(m.rows(), m.cols(), &|x| m.is_blocked(x), &joined, &mut rng);
            Query {
                map: k,
                start: best.0,
                goal: best.1,
            }
        })
        .collect()
}

/// Connected components of map `k`'s free cells under the dataset's move rules (a label
/// per cell, `u32::MAX` on blocked cells), by breadth-first search.
fn components(ds: &GridDataset, k: usize) -> Vec<u32> {
    let map = &ds.maps[k].map;
    let planner = ds.planner(k);
    let (rows, cols) = (map.rows(), map.cols());
    let mut label = vec![u32::MAX; rows * cols];
    let mut queue = std::collections::VecDeque::new();
    let mut next = 0u32;
    for s in 0..rows * cols {
        if map.is_blocked(s) || label[s] != u32::MAX {
            continue;
        }
        label[s] = next;
        queue.push_back(s);
        while let Some(x) = queue.pop_front() {
            let (r, c) = (x / cols, x % cols);
            for (dr, dc, _) in crate::plan::grid::MOVES {
                let (r2, c2) = (r as isize + dr, c as isize + dc);
                if r2 < 0 || c2 < 0 {
                    continue;
                }
                let b = (r2 as usize, c2 as usize);
                if planner.is_legal_move(|i| map.is_blocked(i), (r, c), b) {
                    let y = b.0 * cols + b.1;
                    if label[y] == u32::MAX {
                        label[y] = next;
                        queue.push_back(y);
                    }
                }
            }
        }
        next += 1;
    }
    label
}

/// The dataset's maps with `paths` as their expert paths (maps are shared, not copied).
pub fn with_paths(ds: &GridDataset, paths: &[(usize, Vec<(usize, usize)>)]) -> GridDataset {
    let mut maps: Vec<GridRecord> = ds
        .maps
        .iter()
        .map(|r| GridRecord {
            map: Arc::clone(&r.map),
            paths: Vec::new(),
            waypoints: Vec::new(),
            weight: r.weight,
            true_cost: r.true_cost.clone(),
        })
        .collect();
    for (k, p) in paths {
        maps[*k].paths.push(p.clone());
    }
    GridDataset {
        feature_names: ds.feature_names.clone(),
        connectivity: ds.connectivity,
        maps,
    }
}

/// Mean true-cost ratio (planned / expert) of `model` on the paths of `test`.
pub fn held_out_ratio(model: &Model, test: &GridDataset) -> Result<f64, InteractiveError> {
    mean_ratio(test, &|m: &GridMap| model.grid_cost_map(m))?.ok_or(InteractiveError::NoTrueCost {
        list: "maps",
        map: 0,
    })
}

/// The mean cost ratio on `test` under `cost_of` (`None` without true costs).
fn mean_ratio(
    test: &GridDataset,
    cost_of: &(dyn Fn(&GridMap) -> Vec<f64> + Sync),
) -> Result<Option<f64>, InteractiveError> {
    let evals = super::evaluate_with(test, cost_of).map_err(|e| InteractiveError::Plan {
        list: "maps",
        map: e.map,
        source: e.source,
    })?;
    Ok(super::summarise(&evals).mean_cost_ratio)
}

/// The outcome of an interactive run: the last model and every round.
#[derive(Debug, Clone)]
pub struct Outcome<R> {
    /// The last model.
    pub model: Model,
    /// Every round, in order.
    pub rounds: Vec<R>,
    /// Stopped by the caller before the last round.
    pub interrupted: bool,
}

pub(super) fn setting(
    option: &'static str,
    value: impl ToString,
    message: &'static str,
) -> InteractiveError {
    InteractiveError::Setting {
        option,
        value: value.to_string(),
        message,
    }
}
