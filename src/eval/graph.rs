//! How well a cost model reproduces demonstrated routes on graphs (DESIGN §2b): each route's
//! start → goal is planned under the model's edge costs and compared with the expert's —
//! the true-cost ratio (1 is perfect), the length-weighted edge overlap and whether the
//! route "matches" (overlap ≥ [`MATCH_OVERLAP`]).

use crate::data::GraphDataset;
use crate::learn::GraphMap;
use crate::plan::{GraphPlanner, GraphSearch, PlanError};
use rayon::prelude::*;

/// The overlap at or above which a planned route matches the expert's (DESIGN §2b).
pub const MATCH_OVERLAP: f64 = 0.9;

/// A route that could not be planned while evaluating: `graphs[graph].routes[route]`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("graphs[{graph}].routes[{route}]: {source}")]
#[non_exhaustive]
pub struct RouteEvalError {
    /// The graph, in dataset order.
    pub graph: usize,
    /// The route of that graph.
    pub route: usize,
    #[source]
    /// The planner's error.
    pub source: PlanError,
}

/// Metrics of one planned route against the expert's.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RouteEval {
    /// The graph, in dataset order.
    pub graph: usize,
    /// The route of that graph.
    pub route: usize,
    /// True cost of the planned route / true cost of the expert's (1 is perfect; below 1
    /// when the expert was itself suboptimal). `None` without a true cost.
    pub cost_ratio: Option<f64>,
    /// Length-weighted share of the expert's edges that the planned route misses.
    pub loss: f64,
    /// Length-weighted |planned ∩ expert| / |planned ∪ expert| over edges.
    pub overlap: f64,
    /// Whether `overlap` ≥ [`MATCH_OVERLAP`].
    pub matched: bool,
    /// Edges of the planned route.
    pub planned_edges: usize,
    /// Edges of the expert's route.
    pub expert_edges: usize,
}

/// Mean metrics over routes.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RouteSummary {
    /// Routes evaluated.
    pub routes: usize,
    /// Mean cost ratio (`None` unless every graph has true costs).
    pub mean_cost_ratio: Option<f64>,
    /// Mean loss.
    pub mean_loss: f64,
    /// Mean overlap.
    pub mean_overlap: f64,
    /// Share of routes that match.
    pub match_rate: f64,
}

/// Summarises per-route metrics.
pub fn summarise_routes(evals: &[RouteEval]) -> RouteSummary {
    let n = evals.len().max(1) as f64;
    let ratios: Vec<f64> = evals.iter().filter_map(|e| e.cost_ratio).collect();
    RouteSummary {
        routes: evals.len(),
        mean_cost_ratio: (!ratios.is_empty() && ratios.len() == evals.len())
            .then(|| ratios.iter().sum::<f64>() / ratios.len() as f64),
        mean_loss: evals.iter().map(|e| e.loss).sum::<f64>() / n,
        mean_overlap: evals.iter().map(|e| e.overlap).sum::<f64>() / n,
        match_rate: evals.iter().filter(|e| e.matched).count() as f64 / n,
    }
}

/// Plans every route's start → goal under `cost_of(graph)` (one cost per edge) and compares
/// it with the expert's; edges are weighed by the dataset's length feature
/// ([`GraphDataset::length_feature`]), 1 each without one. Errors name the graph and
/// route.
pub fn evaluate_routes(
    ds: &GraphDataset,
    cost_of: &(dyn Fn(&GraphMap) -> Vec<f64> + Sync),
) -> Result<Vec<RouteEval>, RouteEvalError> {
    let jobs: Vec<(usize, usize)> = ds
        .graphs
        .iter()
        .enumerate()
        .flat_map(|(k, g)| (0..g.routes.len()).map(move |p| (k, p)))
        .collect();
    let costs: Vec<Vec<f64>> = ds.graphs.iter().map(|g| cost_of(&g.map)).collect();
    let length = ds.length_feature();
    jobs.par_iter()
        .map_init(GraphSearch::default, |ws, &(k, p)| {
            let rec = &ds.graphs[k];
            let expert = &rec.routes[p];
            let g = rec.map.graph();
            let (start, goal) = (g.edge(expert[0]).0, g.edge(expert[expert.len() - 1]).1);
            let planned = GraphPlanner::new(g)
                .shortest_path(&costs[k], start, goal, ws)
                .map_err(|source| RouteEvalError {
                    graph: k,
                    route: p,
                    source,
                })?;
            let weight = |e: usize| length.map_or(1.0, |j| rec.map.edge_features(e)[j]);
            let (loss, overlap) = overlap(expert, &planned.edges, &weight);
            let cost_ratio = rec.true_cost.as_ref().map(|t| {
                planned.edges.iter().map(|&e| t[e]).sum::<f64>()
                    / expert.iter().map(|&e| t[e]).sum::<f64>()
            });
            Ok(RouteEval {
                graph: k,
                route: p,
                cost_ratio,
                loss,
                overlap,
                matched: overlap >= MATCH_OVERLAP,
                planned_edges: planned.edges.len(),
                expert_edges: expert.len(),
            })
        })
        .collect()
}

/// (share of the expert's weight missed, weighted Jaccard overlap) of two routes as edge
/// sets. Edges of weight 0 everywhere count 1 each, so that two routes of zero length are
/// compared by their edges.
pub(crate) fn overlap(
    expert: &[usize],
    planned: &[usize],
    weight: &dyn Fn(usize) -> f64,
) -> (f64, f64) {
    let set = |r: &[usize]| {
        let mut s = r.to_vec();
        s.sort_unstable();
        s.dedup();
        s
    };
    let (e, q) = (set(expert), set(planned));
    let total = |s: &[usize], w: &dyn Fn(usize) -> f64| s.iter().map(|&x| w(x)).sum::<f64>();
    let measure = |w: &dyn Fn(usize) -> f64| {
        let inter: f64 = e
            .iter()
            .filter(|x| q.binary_search(x).is_ok())
            .map(|&x| w(x))
            .sum();
        let (te, tq) = (total(&e, w), total(&q, w));
        (te, inter, te + tq - inter)
    };
    let (mut te, mut inter, mut union) = measure(weight);
    if union.is_nan() || union <= 0.0 {
        (te, inter, union) = measure(&|_| 1.0);
    }
    let missed = if te > 0.0 { 1.0 - inter / te } else { 0.0 };
    (missed, inter / union)
}
