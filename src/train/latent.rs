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
//! learner solves its problem and the loss does not depend on h; here the loss is defined on
//! the completed path, so a round can raise the objective: a run then ends and keeps its best
//! round). Round 0 completes under each of several starting costs ([`latent_starts`]: the
//! box's origin and one per feature) and the run with the lowest final objective is kept:
//! from the origin alone (uniform cost: the shortest paths through the waypoints), waypoints
//! far apart complete to straight lines that the uniform cost learned from them completes
//! to again, a fixed point (held-out 1.69 at 64 cells apart, 1.04 with the starts). With
//! waypoints on every cell the completion is the path itself under any cost (one run) and
//! the result equals ordinary training.

use super::{train_checked, Dataset, TrainConfig, TrainError, Trained};
use crate::data::{GraphDataset, GridDataset};
use crate::learn::maxent_grid::GridHorizon;
use crate::learn::maxent_waypoints::WaypointExample;
use crate::learn::POSITIVITY_EPSILON;
use crate::learn::{Algorithm, Observer, StopReason};
use crate::plan::{GraphPlanner, GraphSearch, GridSearch};
use crate::report::{LatentReport, LatentRound};

/// Completion rounds when the config does not say.
pub const DEFAULT_LATENT_ROUNDS: usize = 20;

/// The first item, every `k`-th one and the last: waypoints from a full demonstration.
fn every_kth<T: Copy>(items: &[T], k: usize) -> Vec<T> {
    let last = items.len().saturating_sub(1);
    items
        .iter()
        .enumerate()
        .filter(|(i, _)| i % k == 0 || *i == last)
        .map(|(_, &x)| x)
        .collect()
}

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
                rec.waypoints.push(every_kth(&path, spacing));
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

/// Where a latent MaxEnt example came from: `maps[map].paths[index]` or
/// `maps[map].waypoints[index]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum DemoOrigin {
    Path(usize, usize),
    Waypoints(usize, usize),
}

impl DemoOrigin {
    /// `message` located at this demonstration.
    pub(crate) fn error(self, message: String) -> TrainError {
        match self {
            DemoOrigin::Path(map, path) => TrainError::Path { map, path, message },
            DemoOrigin::Waypoints(map, demo) => TrainError::Waypoints { map, demo, message },
        }
    }
}

impl GridDataset {
    /// Every demonstration as latent MaxEnt reads it (a path: waypoints on every cell), with
    /// its origin; demonstrations that say nothing about the cost (two waypoints apart, no
    /// interior one) are left out. Errors name `maps[k].paths[p]` or `maps[k].waypoints[p]`;
    /// no demonstration left is an error naming `algorithm`.
    pub(crate) fn waypoint_examples(
        &self,
        horizon: GridHorizon,
    ) -> Result<(Vec<WaypointExample>, Vec<DemoOrigin>), TrainError> {
        let mut out = Vec::new();
        let mut origins = Vec::new();
        for (k, rec) in self.maps.iter().enumerate() {
            let demos = rec
                .paths
                .iter()
                .enumerate()
                .map(|(p, w)| (DemoOrigin::Path(k, p), w))
                .chain(
                    rec.waypoints
                        .iter()
                        .enumerate()
                        .map(|(p, w)| (DemoOrigin::Waypoints(k, p), w)),
                );
            for (origin, w) in demos {
                let e =
                    WaypointExample::new(rec.map.clone(), w, self.planner(k), rec.weight, horizon)
                        .map_err(|m| origin.error(m))?;
                if let Some(e) = e {
                    out.push(e);
                    origins.push(origin);
                }
            }
        }
        if out.is_empty() {
            return Err(super::config_error(
                "algorithm",
                "maxent: no demonstration has an interior waypoint (or a start next to its goal), so none says anything about the cost (any cost has an optimal path between two cells); add waypoints or paths",
            ));
        }
        Ok((out, origins))
    }
}

impl GraphDataset {
    /// Number of waypoint routes.
    pub fn n_waypoint_demos(&self) -> usize {
        self.graphs.iter().map(|g| g.waypoints.len()).sum()
    }

    /// The dataset with every route replaced by waypoints every `spacing` nodes along it
    /// (its start, every `spacing`-th node, its goal); `spacing` 1 keeps every node.
    pub fn sparsified(&self, spacing: usize) -> GraphDataset {
        let spacing = spacing.max(1);
        let mut out = self.clone();
        for rec in &mut out.graphs {
            let g = rec.map.graph();
            for route in rec.routes.drain(..) {
                let nodes: Vec<usize> = std::iter::once(g.edge(route[0]).0)
                    .chain(route.iter().map(|&e| g.edge(e).1))
                    .collect();
                rec.waypoints.push(every_kth(&nodes, spacing));
            }
        }
        out
    }

    /// The dataset with each waypoint route completed into the cheapest route through its
    /// waypoints under `cost(k)` (the edge costs of graph k), appended after the graph's own
    /// routes; the waypoints are dropped. A leg between waypoints joined by an edge is that
    /// edge (the cheapest of parallel ones: the demonstration shows the move), so waypoints
    /// on every node complete to the route itself; a repeated waypoint adds nothing; no leg
    /// but the last passes through the goal (it is absorbing). Errors name
    /// `graphs[k].waypoints[p]` (an unreachable waypoint, the goal among the earlier
    /// waypoints).
    pub fn complete_waypoints(
        &self,
        cost: impl Fn(usize) -> Vec<f64>,
    ) -> Result<GraphDataset, TrainError> {
        let mut out = self.clone();
        let mut ws = GraphSearch::default();
        for (k, rec) in out.graphs.iter_mut().enumerate() {
            if rec.waypoints.is_empty() {
                continue;
            }
            let c = cost(k);
            let g = rec.map.graph();
            let planner = GraphPlanner::new(g);
            for (p, w) in rec.waypoints.iter().enumerate() {
                let fail = |message: String| TrainError::GraphWaypoints {
                    graph: k,
                    demo: p,
                    message,
                };
                // the goal is absorbing: no leg but the last may pass through it
                let goal = w[w.len() - 1];
                if let Some(i) = w[..w.len() - 1].iter().position(|&v| v == goal) {
                    return Err(fail(format!(
                        "waypoint {i} is the goal {goal}: a route ends at its goal (split the demonstration there)"
                    )));
                }
                let avoiding: Vec<f64> = c
                    .iter()
                    .enumerate()
                    .map(|(e, &x)| {
                        if g.edge(e).1 == goal {
                            f64::INFINITY
                        } else {
                            x
                        }
                    })
                    .collect();
                let mut edges = Vec::new();
                let legs = w.len() - 1;
                for (l, leg) in w.windows(2).enumerate() {
                    let (u, v) = (leg[0], leg[1]);
                    if u == v {
                        continue;
                    }
                    let cost = if l + 1 == legs { &c } else { &avoiding };
                    let direct = g
                        .out_edges(u)
                        .iter()
                        .map(|&e| e as usize)
                        .filter(|&e| g.edge(e).1 == v)
                        .min_by(|&a, &b| c[a].total_cmp(&c[b]));
                    match direct {
                        Some(e) => edges.push(e),
                        None => {
                            let part = planner
                                .shortest_path(cost, u, v, &mut ws)
                                .map_err(|e| fail(e.to_string()))?;
                            edges.extend_from_slice(&part.edges);
                        }
                    }
                }
                if edges.is_empty() {
                    return Err(fail("its waypoints are all one node: no route".into()));
                }
                rec.routes.push(edges);
            }
            rec.waypoints.clear();
        }
        Ok(out)
    }
}

/// The sparse demonstrations of a dataset of either kind that has them.
#[derive(Clone, Copy)]
enum Sparse<'a> {
    Grid(&'a GridDataset),
    Graph(&'a GraphDataset),
}

impl Sparse<'_> {
    /// Completions under the linear cost θ.
    fn complete_linear(&self, theta: &[f64]) -> Result<Dataset, TrainError> {
        Ok(match self {
            Sparse::Grid(g) => {
                Dataset::Grid(g.complete_waypoints(|m| g.maps[m].map.cost_map(theta))?)
            }
            Sparse::Graph(g) => {
                Dataset::Graph(g.complete_waypoints(|k| g.graphs[k].map.edge_costs(theta))?)
            }
        })
    }

    /// Completions under a trained model's cost.
    fn complete_model(&self, model: &crate::model::Model) -> Result<Dataset, TrainError> {
        Ok(match self {
            Sparse::Grid(g) => {
                Dataset::Grid(g.complete_waypoints(|k| model.grid_cost_map(&g.maps[k].map))?)
            }
            Sparse::Graph(g) => {
                Dataset::Graph(g.complete_waypoints(|k| model.graph_edge_costs(&g.graphs[k].map))?)
            }
        })
    }

    fn origin(&self, loss_scale: f64) -> Vec<f64> {
        match self {
            Sparse::Grid(g) => g.bounds(loss_scale, POSITIVITY_EPSILON).origin(),
            Sparse::Graph(g) => g.bounds(loss_scale, POSITIVITY_EPSILON).origin(),
        }
    }

    fn n_waypoint_demos(&self) -> usize {
        match self {
            Sparse::Grid(g) => g.n_waypoint_demos(),
            Sparse::Graph(g) => g.n_waypoint_demos(),
        }
    }
}

/// The demonstrations (grid paths, graph routes) of a completed dataset, part by part.
fn demos_of(d: &Dataset) -> Vec<Vec<u64>> {
    use std::hash::{Hash, Hasher};
    let hash = |x: &dyn Fn(&mut std::collections::hash_map::DefaultHasher)| {
        let mut h = std::collections::hash_map::DefaultHasher::new();
        x(&mut h);
        h.finish()
    };
    match d {
        Dataset::Grid(g) => g
            .maps
            .iter()
            .map(|m| m.paths.iter().map(|p| hash(&|h| p.hash(h))).collect())
            .collect(),
        Dataset::Graph(g) => g
            .graphs
            .iter()
            .map(|r| r.routes.iter().map(|p| hash(&|h| p.hash(h))).collect())
            .collect(),
        Dataset::Tabular(_) => Vec::new(),
    }
}

/// Trains on a grid or graph dataset with waypoint demonstrations by CCCP (see the module
/// docs), from every start of [`latent_starts`], keeping the run with the lowest final
/// objective.
pub(super) fn train_latent(
    ds: &Dataset,
    c: &TrainConfig,
    observer: &mut dyn Observer,
) -> Result<Trained, TrainError> {
    let sparse = match ds {
        Dataset::Grid(g) => Sparse::Grid(g),
        Dataset::Graph(g) => Sparse::Graph(g),
        Dataset::Tabular(_) => unreachable!("tabular data have no waypoints"),
    };
    if let (Sparse::Grid(g), Algorithm::MaxEnt) = (sparse, c.algorithm()) {
        // latent MaxEnt: the waypoints' likelihood itself, no completions
        let mut t = train_checked(ds, c, None, observer)?;
        t.model.training.latent = Some(LatentReport {
            waypoint_demos: g.n_waypoint_demos(),
            rounds: Vec::new(),
            converged: t.stop != StopReason::Interrupted,
            stopped: "latent MaxEnt: no completions".into(),
            best_round: 0,
            start: None,
            starts: None,
        });
        return Ok(t);
    }
    let origin = sparse.origin(c.loss_scale.unwrap_or(1.0));
    let mut best: Option<Trained> = None;
    let starts = latent_starts(&origin);
    let n_starts = starts.len();
    // a start whose first completions equal an earlier start's would repeat its run
    // (CCCP is deterministic): waypoints on every cell complete alike under every cost
    let mut seen = Vec::new();
    for (k, theta0) in starts.into_iter().enumerate() {
        let first = sparse.complete_linear(&theta0)?;
        let key = completions_key(&first);
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        let t = cccp(sparse, c, first, key, observer)?;
        let interrupted = t.stop == StopReason::Interrupted;
        let better = best
            .as_ref()
            .is_none_or(|b| t.model.objective < b.model.objective);
        if better {
            let mut t = t;
            if let Some(latent) = t.model.training.latent.as_mut() {
                latent.start = Some(k);
                latent.starts = Some(n_starts);
            }
            best = Some(t);
        }
        if interrupted {
            break;
        }
    }
    Ok(best.expect("at least one start"))
}

/// The starting costs of the CCCP runs: the box's origin (uniform cost: shortest paths
/// through the waypoints) and, per feature j, the origin with weight 1 on j (an expert who
/// avoids feature j): sparse waypoints leave the uniform start at its straight-line
/// completions, a fixed point, where another start finds the terrain the expert keeps to.
fn latent_starts(origin: &[f64]) -> Vec<Vec<f64>> {
    let mut out = vec![origin.to_vec()];
    for j in 1..origin.len() {
        let mut t = origin.to_vec();
        t[j] += 1.0;
        out.push(t);
    }
    out
}

/// A fingerprint of a dataset's completed demonstrations (to recognise completions seen
/// before).
fn completions_key(d: &Dataset) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    demos_of(d).hash(&mut h);
    h.finish()
}

/// One CCCP run from the completions `first` (whose [`completions_key`] is `first_key`).
fn cccp(
    ds: Sparse<'_>,
    c: &TrainConfig,
    first: Dataset,
    first_key: u64,
    observer: &mut dyn Observer,
) -> Result<Trained, TrainError> {
    let rounds = c.latent_rounds.unwrap_or(DEFAULT_LATENT_ROUNDS);
    let mut completed = first;
    let mut history = Vec::new();
    let mut seconds = 0.0;
    let mut round = 0;
    // the round with the lowest objective so far
    let mut best: Option<Trained> = None;
    let mut best_round = 0;
    let mut seen = vec![first_key];
    loop {
        round += 1;
        let t = train_checked(&completed, c, None, observer)?;
        seconds += t.seconds;
        let next = ds.complete_model(&t.model)?;
        let changed = demos_of(&completed)
            .iter()
            .zip(&demos_of(&next))
            .map(|(a, b)| a.iter().zip(b).filter(|(x, y)| x != y).count())
            .sum::<usize>();
        history.push(LatentRound {
            round,
            objective: t.model.objective,
            changed,
        });
        let converged = changed == 0;
        // the loss is defined on the completed paths, so a round can raise the objective
        // and completions can come back: the run keeps its best round, and ends when the
        // completions settle, repeat an earlier round's (a cycle) or the rounds run out
        let key = completions_key(&next);
        let cycle = !converged && seen.contains(&key);
        seen.push(key);
        let interrupted = t.stop == StopReason::Interrupted;
        let improves = best
            .as_ref()
            .is_none_or(|b| t.model.objective < b.model.objective);
        if improves {
            best = Some(t);
            best_round = round;
        }
        if converged || cycle || round >= rounds || interrupted {
            let mut t = best.expect("the first round is kept");
            t.model.training.latent = Some(LatentReport {
                waypoint_demos: ds.n_waypoint_demos(),
                rounds: history,
                converged: converged && best_round == round,
                stopped: if converged {
                    "completions settled"
                } else if cycle {
                    "completions repeat an earlier round's"
                } else if interrupted {
                    "interrupted"
                } else {
                    "round limit"
                }
                .into(),
                best_round,
                start: None,
                starts: None,
            });
            if interrupted {
                t.stop = StopReason::Interrupted;
            }
            t.seconds = seconds;
            t.model.training.seconds = Some(seconds);
            return Ok(t);
        }
        completed = next;
    }
}
