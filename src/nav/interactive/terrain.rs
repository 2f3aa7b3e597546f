//! What the interactive loops need of a kind of data, so that DAgger and coactive learning
//! are written once: queries, the simulated expert's optimal paths under the hidden true
//! cost, the learner's plans, a path's cost features, a dataset of chosen paths to retrain
//! on, and the held-out score. [`GridTerrain`] (grid maps, paths as cells) and
//! [`GraphTerrain`] (road networks, routes as edges) implement it.

use super::{InteractiveError, Query};
use crate::data::{GraphDataset, GraphRecord, GridDataset};
use crate::learn::{GraphMap, GridMap};
use crate::model::{Model, ModelKind};
use crate::plan::{GraphPlanner, GraphSearch, GridSearch};
use crate::rng::Rng;
use crate::train::Dataset;
use std::hash::Hash;
use std::sync::Arc;

/// A kind of data the interactive loops run on, with its simulated expert (every map or
/// graph has a true cost).
pub trait Terrain: Sync {
    /// A place: a grid cell (row, column) or a graph node.
    type Node: Copy + Eq + Hash;
    /// A path: its cells (grids) or its edges (graphs).
    type Path: Clone + Eq + Hash;
    /// Reusable search buffers.
    type Search: Default;

    /// The model kind learned on this data.
    fn kind(&self) -> ModelKind;
    /// What its demonstrations are called ("paths", "routes").
    fn demonstrations(&self) -> &'static str {
        match self.kind() {
            ModelKind::Graph => "routes",
            _ => "paths",
        }
    }
    /// Features per cell or edge, d (θ has d + 1 weights, the bias first).
    fn dim(&self) -> usize;
    /// The feature names.
    fn feature_names(&self) -> Vec<String>;
    /// The grid's connectivity, for grid models.
    fn connectivity(&self) -> Option<u32>;
    /// The start and goal of every demonstration, in dataset order.
    fn queries(&self) -> Vec<Query<Self::Node>>;
    /// `count` seeded random queries between places joined by some path, far apart.
    fn random_queries(&self, count: usize, seed: u64) -> Vec<Query<Self::Node>>;
    /// The expert's optimal path from `from` to `to` on map `k`, and its true cost.
    fn expert(
        &self,
        k: usize,
        from: Self::Node,
        to: Self::Node,
        ws: &mut Self::Search,
    ) -> Result<(Self::Path, f64), InteractiveError>;
    /// The expert's labels toward one goal: for each of `starts` in turn (the goal itself
    /// and places on an earlier label skipped: their optimal continuation is that label's
    /// suffix), the expert's optimal path from it to `to` on map `k`. The default asks
    /// [`Terrain::expert`] once per label; grids share one backward search among them.
    fn expert_labels(
        &self,
        k: usize,
        starts: &[Self::Node],
        to: Self::Node,
        ws: &mut Self::Search,
    ) -> Result<Vec<Self::Path>, InteractiveError> {
        labels_along(self, k, starts, to, |from| {
            Ok(self.expert(k, from, to, ws)?.0)
        })
    }
    /// The true cost of a path on map `k`.
    fn true_cost(&self, k: usize, path: &Self::Path) -> f64;
    /// The places a path visits, in order (one more than its moves).
    fn places(&self, k: usize, path: &Self::Path) -> Vec<Self::Node>;
    /// `path` with its moves between places `i` and `j` (indices into
    /// [`Terrain::places`], i < j) replaced by `fix`, a path from place i to place j.
    fn splice(&self, path: &Self::Path, i: usize, j: usize, fix: &Self::Path) -> Self::Path;
    /// The model's plan on map `k`.
    fn plan_model(
        &self,
        model: &Model,
        k: usize,
        start: Self::Node,
        goal: Self::Node,
    ) -> Result<Self::Path, InteractiveError>;
    /// The cheapest path under the linear cost θ·(1, φ) on map `k`.
    fn plan_linear(
        &self,
        theta: &[f64],
        k: usize,
        start: Self::Node,
        goal: Self::Node,
        ws: &mut Self::Search,
    ) -> Result<Self::Path, InteractiveError>;
    /// Cost-form features Φ of a path (its cost under θ is θ·Φ).
    fn features(&self, k: usize, path: &Self::Path) -> Vec<f64>;
    /// The same maps with `paths` as their demonstrations, as a dataset to train on.
    fn with_paths(&self, paths: &[(usize, Self::Path)]) -> Dataset;
    /// Mean true-cost ratio (planned / expert) over the demonstrations under the costs the
    /// model gives (`None` where a ratio is missing).
    fn held_out_model(&self, model: &Model) -> Result<Option<f64>, InteractiveError>;
    /// The same under the linear cost θ·(1, φ).
    fn held_out_linear(&self, theta: &[f64]) -> Result<Option<f64>, InteractiveError>;
    /// Each feature's largest value on this data (signed weights' complements).
    fn complements(&self) -> crate::train::signed::Complements;
    /// How unsure `model` is of its own `plan` on map `k` (a path from its first place to
    /// its last): the hinge the plan would pay as a demonstration, relative to its cost,
    ///
    /// doubt = (c(p) − min_ξ c̃(ξ)) / c(p) ∈ [0, 1),  c̃ = c − ℓ off the plan,
    ///
    /// with c the model's costs (cells or edges) and c̃ the loss-augmented costs the MMP
    /// learners search (ℓ = `loss` on every cell or edge the plan does not use, floored at
    /// [`crate::learn::POSITIVITY_EPSILON`]). 0 when every other path is costlier than the
    /// plan by at least its loss — the plan already has the margin a demonstration asks
    /// for; near 1 when a rival that shares little with the plan costs about as much.
    fn doubt(
        &self,
        model: &Model,
        k: usize,
        plan: &Self::Path,
        loss: f64,
    ) -> Result<f64, InteractiveError>;
}

/// c − ℓ on every finite entry whose `used` is false, floored at the positivity ε.
fn loss_augmented(cost: &[f64], loss: f64, used: impl Fn(usize) -> bool) -> Vec<f64> {
    cost.iter()
        .enumerate()
        .map(|(i, &c)| {
            if c.is_finite() && !used(i) {
                (c - loss).max(crate::learn::POSITIVITY_EPSILON)
            } else {
                c
            }
        })
        .collect()
}

/// (c(p) − c̃*) / c(p), 0 for a plan of cost 0 (start = goal).
fn relative_hinge(plan_cost: f64, rival_cost: f64) -> f64 {
    if plan_cost > 0.0 {
        ((plan_cost - rival_cost) / plan_cost).max(0.0)
    } else {
        0.0
    }
}

/// Grid datasets with `true_cost` ([`super::Expert`] plans under it).
pub struct GridTerrain<'a> {
    ds: &'a GridDataset,
    expert: super::Expert<'a>,
}

/// [`Terrain::expert_labels`] with the expert's path from a place given by `expert`.
fn labels_along<T: Terrain + ?Sized>(
    terrain: &T,
    k: usize,
    starts: &[T::Node],
    to: T::Node,
    mut expert: impl FnMut(T::Node) -> Result<T::Path, InteractiveError>,
) -> Result<Vec<T::Path>, InteractiveError> {
    let mut known: std::collections::HashSet<T::Node> = Default::default();
    let mut labels = Vec::new();
    for &from in starts {
        if from != to && !known.contains(&from) {
            let label = expert(from)?;
            known.extend(terrain.places(k, &label));
            labels.push(label);
        }
    }
    Ok(labels)
}

impl<'a> GridTerrain<'a> {
    /// The terrain of `ds`; every map needs a true cost.
    pub fn new(ds: &'a GridDataset) -> Result<Self, InteractiveError> {
        Ok(GridTerrain {
            ds,
            expert: super::Expert::new(ds)?,
        })
    }
}

impl Terrain for GridTerrain<'_> {
    type Node = (usize, usize);
    type Path = Vec<(usize, usize)>;
    type Search = GridSearch;

    fn kind(&self) -> ModelKind {
        ModelKind::Grid
    }
    fn complements(&self) -> crate::train::signed::Complements {
        crate::train::signed::Complements::of_grid(self.ds)
    }
    fn dim(&self) -> usize {
        self.ds.dim()
    }
    fn feature_names(&self) -> Vec<String> {
        self.ds.feature_names.clone()
    }
    fn connectivity(&self) -> Option<u32> {
        Some(self.ds.connectivity.count())
    }
    fn queries(&self) -> Vec<Query> {
        super::queries(self.ds)
    }
    fn random_queries(&self, count: usize, seed: u64) -> Vec<Query> {
        super::random_queries(self.ds, count, seed)
    }
    fn expert(
        &self,
        k: usize,
        from: (usize, usize),
        to: (usize, usize),
        ws: &mut GridSearch,
    ) -> Result<(Self::Path, f64), InteractiveError> {
        let p = self.expert.path(k, from, to, ws)?;
        Ok((p.cells, p.cost))
    }
    fn expert_labels(
        &self,
        k: usize,
        starts: &[(usize, usize)],
        to: (usize, usize),
        ws: &mut GridSearch,
    ) -> Result<Vec<Self::Path>, InteractiveError> {
        let mut paths = self.expert.paths_to(k, to)?;
        labels_along(self, k, starts, to, |from| {
            Ok(paths
                .path_from(from, ws)
                .map_err(|source| InteractiveError::Plan {
                    list: "maps",
                    map: k,
                    source,
                })?
                .cells)
        })
    }
    fn true_cost(&self, k: usize, path: &Self::Path) -> f64 {
        self.expert.cost(k, path)
    }
    fn places(&self, _k: usize, path: &Self::Path) -> Vec<(usize, usize)> {
        path.clone()
    }
    fn splice(&self, path: &Self::Path, i: usize, j: usize, fix: &Self::Path) -> Self::Path {
        let mut out = path[..i].to_vec();
        out.extend_from_slice(fix);
        out.extend_from_slice(&path[j + 1..]);
        out
    }
    fn plan_model(
        &self,
        model: &Model,
        k: usize,
        start: (usize, usize),
        goal: (usize, usize),
    ) -> Result<Self::Path, InteractiveError> {
        model
            .plan(&self.ds.maps[k].map, start, goal)
            .map(|p| p.cells)
            .map_err(|source| InteractiveError::Model {
                list: "maps",
                map: k,
                source,
            })
    }
    fn plan_linear(
        &self,
        theta: &[f64],
        k: usize,
        start: (usize, usize),
        goal: (usize, usize),
        ws: &mut GridSearch,
    ) -> Result<Self::Path, InteractiveError> {
        let cost = self.ds.maps[k].map.cost_map(theta);
        self.ds
            .planner(k)
            .shortest_path(&cost, start, goal, ws)
            .map(|p| p.cells)
            .map_err(|source| InteractiveError::Plan {
                list: "maps",
                map: k,
                source,
            })
    }
    fn features(&self, k: usize, path: &Self::Path) -> Vec<f64> {
        self.ds.maps[k].map.path_features(path)
    }
    fn with_paths(&self, paths: &[(usize, Self::Path)]) -> Dataset {
        Dataset::Grid(super::with_paths(self.ds, paths))
    }
    fn held_out_model(&self, model: &Model) -> Result<Option<f64>, InteractiveError> {
        super::mean_ratio(self.ds, &|m: &GridMap| model.grid_cost_map(m))
    }
    fn held_out_linear(&self, theta: &[f64]) -> Result<Option<f64>, InteractiveError> {
        super::mean_ratio(self.ds, &|m: &GridMap| m.cost_map(theta))
    }
    fn doubt(
        &self,
        model: &Model,
        k: usize,
        plan: &Self::Path,
        loss: f64,
    ) -> Result<f64, InteractiveError> {
        let (Some(&start), Some(&goal)) = (plan.first(), plan.last()) else {
            return Ok(0.0);
        };
        let map = &self.ds.maps[k].map;
        let planner = self.ds.planner(k);
        let cost = model.grid_cost_map(map);
        let cols = map.cols();
        let on: std::collections::HashSet<usize> =
            plan.iter().map(|&(r, c)| r * cols + c).collect();
        let augmented = loss_augmented(&cost, loss, |i| on.contains(&i));
        let rival = planner
            .shortest_path(&augmented, start, goal, &mut GridSearch::default())
            .map_err(|source| InteractiveError::Plan {
                list: "maps",
                map: k,
                source,
            })?;
        Ok(relative_hinge(planner.path_cost(&cost, plan), rival.cost))
    }
}

/// Graph datasets with `true_cost` on every graph: the expert drives the cheapest route
/// under it.
pub struct GraphTerrain<'a> {
    ds: &'a GraphDataset,
}

impl<'a> GraphTerrain<'a> {
    /// The terrain of `ds`; every graph needs a true cost.
    pub fn new(ds: &'a GraphDataset) -> Result<Self, InteractiveError> {
        if let Some(k) = ds.graphs.iter().position(|g| g.true_cost.is_none()) {
            return Err(InteractiveError::NoTrueCost {
                list: "graphs",
                map: k,
            });
        }
        Ok(GraphTerrain { ds })
    }

    fn truth(&self, k: usize) -> &[f64] {
        self.ds.graphs[k]
            .true_cost
            .as_deref()
            .expect("checked by GraphTerrain::new")
    }

    fn map(&self, k: usize) -> &GraphMap {
        &self.ds.graphs[k].map
    }

    fn route(
        &self,
        k: usize,
        costs: &[f64],
        (from, to): (usize, usize),
        ws: &mut GraphSearch,
    ) -> Result<crate::plan::GraphPath, InteractiveError> {
        GraphPlanner::new(self.map(k).graph())
            .shortest_path(costs, from, to, ws)
            .map_err(|source| InteractiveError::Plan {
                list: "graphs",
                map: k,
                source,
            })
    }
}

impl Terrain for GraphTerrain<'_> {
    type Node = usize;
    type Path = Vec<usize>;
    type Search = GraphSearch;

    fn kind(&self) -> ModelKind {
        ModelKind::Graph
    }
    fn complements(&self) -> crate::train::signed::Complements {
        crate::train::signed::Complements::of_graph(self.ds)
    }
    fn dim(&self) -> usize {
        self.ds.dim()
    }
    fn feature_names(&self) -> Vec<String> {
        self.ds.feature_names.clone()
    }
    fn connectivity(&self) -> Option<u32> {
        None
    }
    fn queries(&self) -> Vec<Query<usize>> {
        self.ds
            .graphs
            .iter()
            .enumerate()
            .flat_map(|(k, g)| {
                let graph = g.map.graph();
                g.routes.iter().map(move |r| Query {
                    map: k,
                    start: graph.edge(r[0]).0,
                    goal: graph.edge(r[r.len() - 1]).1,
                })
            })
            .collect()
    }
    /// Cycling through the graphs: a seeded random start, and a goal drawn among the nodes
    /// it reaches that are at least half as many edges away as the farthest (breadth-first
    /// hops); a start that reaches no other node is drawn again (up to 100 times).
    fn random_queries(&self, count: usize, seed: u64) -> Vec<Query<usize>> {
        let mut rng = Rng(seed ^ 0x6A09_E667_F3BC_C908);
        let mut out = Vec::with_capacity(count);
        for i in 0..count {
            let k = i % self.ds.graphs.len();
            let graph = self.map(k).graph();
            let n = graph.n_nodes();
            let mut query = None;
            for _ in 0..100 {
                let start = rng.below(n);
                let mut hops = vec![u32::MAX; n];
                hops[start] = 0;
                let mut queue = std::collections::VecDeque::from([start]);
                let mut far = 0;
                while let Some(u) = queue.pop_front() {
                    far = far.max(hops[u]);
                    for &e in graph.out_edges(u) {
                        let v = graph.edge(e as usize).1;
                        if hops[v] == u32::MAX {
                            hops[v] = hops[u] + 1;
                            queue.push_back(v);
                        }
                    }
                }
                if far == 0 {
                    continue;
                }
                let goals: Vec<usize> = (0..n)
                    .filter(|&v| hops[v] != u32::MAX && 2 * hops[v] >= far && hops[v] > 0)
                    .collect();
                query = Some(Query {
                    map: k,
                    start,
                    goal: goals[rng.below(goals.len())],
                });
                break;
            }
            // no start drawn reaches another node: any edge between two nodes
            out.push(query.unwrap_or_else(|| {
                let (start, goal) = (0..graph.n_edges())
                    .map(|e| graph.edge(e))
                    .find(|(u, v)| u != v)
                    .unwrap_or((0, 0));
                Query {
                    map: k,
                    start,
                    goal,
                }
            }));
        }
        out
    }
    fn expert(
        &self,
        k: usize,
        from: usize,
        to: usize,
        ws: &mut GraphSearch,
    ) -> Result<(Self::Path, f64), InteractiveError> {
        let p = self.route(k, self.truth(k), (from, to), ws)?;
        Ok((p.edges, p.cost))
    }
    /// Labels toward one goal share one backward search from the second on
    /// ([`crate::plan::GraphGoalPaths`]).
    fn expert_labels(
        &self,
        k: usize,
        starts: &[usize],
        to: usize,
        ws: &mut GraphSearch,
    ) -> Result<Vec<Self::Path>, InteractiveError> {
        let planner = GraphPlanner::new(self.map(k).graph());
        let plan_error = |source| InteractiveError::Plan {
            list: "graphs",
            map: k,
            source,
        };
        let mut paths =
            crate::plan::GraphGoalPaths::new(&planner, self.truth(k), to).map_err(plan_error)?;
        labels_along(self, k, starts, to, |from| {
            Ok(paths.path_from(from, ws).map_err(plan_error)?.edges)
        })
    }
    fn true_cost(&self, k: usize, path: &Self::Path) -> f64 {
        let truth = self.truth(k);
        path.iter().map(|&e| truth[e]).sum()
    }
    fn places(&self, k: usize, path: &Self::Path) -> Vec<usize> {
        let graph = self.map(k).graph();
        let mut nodes = Vec::with_capacity(path.len() + 1);
        if let Some(&e) = path.first() {
            nodes.push(graph.edge(e).0);
        }
        nodes.extend(path.iter().map(|&e| graph.edge(e).1));
        nodes
    }
    fn splice(&self, path: &Self::Path, i: usize, j: usize, fix: &Self::Path) -> Self::Path {
        let mut out = path[..i].to_vec();
        out.extend_from_slice(fix);
        out.extend_from_slice(&path[j..]);
        out
    }
    fn plan_model(
        &self,
        model: &Model,
        k: usize,
        start: usize,
        goal: usize,
    ) -> Result<Self::Path, InteractiveError> {
        model
            .plan_route(self.map(k), start, goal)
            .map(|p| p.edges)
            .map_err(|source| InteractiveError::Model {
                list: "graphs",
                map: k,
                source,
            })
    }
    fn plan_linear(
        &self,
        theta: &[f64],
        k: usize,
        start: usize,
        goal: usize,
        ws: &mut GraphSearch,
    ) -> Result<Self::Path, InteractiveError> {
        let costs = self.map(k).edge_costs(theta);
        Ok(self.route(k, &costs, (start, goal), ws)?.edges)
    }
    fn doubt(
        &self,
        model: &Model,
        k: usize,
        plan: &Self::Path,
        loss: f64,
    ) -> Result<f64, InteractiveError> {
        let places = self.places(k, plan);
        let (Some(&start), Some(&goal)) = (places.first(), places.last()) else {
            return Ok(0.0);
        };
        let cost = model.graph_edge_costs(self.map(k));
        let on: std::collections::HashSet<usize> = plan.iter().copied().collect();
        let augmented = loss_augmented(&cost, loss, |e| on.contains(&e));
        let rival = self.route(k, &augmented, (start, goal), &mut GraphSearch::default())?;
        Ok(relative_hinge(
            plan.iter().map(|&e| cost[e]).sum(),
            rival.cost,
        ))
    }
    fn features(&self, k: usize, path: &Self::Path) -> Vec<f64> {
        self.map(k).route_features(path)
    }
    fn with_paths(&self, paths: &[(usize, Self::Path)]) -> Dataset {
        let mut graphs: Vec<GraphRecord> = self
            .ds
            .graphs
            .iter()
            .map(|g| GraphRecord {
                map: Arc::clone(&g.map),
                routes: Vec::new(),
                waypoints: Vec::new(),
                weight: g.weight,
                true_cost: g.true_cost.clone(),
            })
            .collect();
        for (k, p) in paths {
            graphs[*k].routes.push(p.clone());
        }
        Dataset::Graph(GraphDataset {
            feature_names: self.ds.feature_names.clone(),
            graphs,
            origin: Default::default(),
        })
    }
    fn held_out_model(&self, model: &Model) -> Result<Option<f64>, InteractiveError> {
        self.route_ratio(&|m: &GraphMap| model.graph_edge_costs(m))
    }
    fn held_out_linear(&self, theta: &[f64]) -> Result<Option<f64>, InteractiveError> {
        self.route_ratio(&|m: &GraphMap| m.edge_costs(theta))
    }
}

impl GraphTerrain<'_> {
    fn route_ratio(
        &self,
        cost_of: &(dyn Fn(&GraphMap) -> Vec<f64> + Sync),
    ) -> Result<Option<f64>, InteractiveError> {
        let evals =
            crate::eval::evaluate_routes(self.ds, cost_of).map_err(|e| InteractiveError::Plan {
                list: "graphs",
                map: e.graph,
                source: e.source,
            })?;
        Ok(crate::eval::summarise_routes(&evals).mean_cost_ratio)
    }
}
