//! Route examples on directed graphs (DESIGN §2b): a [`GraphMap`] (a [`Graph`] with
//! nonnegative edge features) and a [`GraphExample`] (one demonstrated route) that the MMP
//! learners fit like grid paths. Edge cost c(e) = θ₀ + Σ_j θ_j·φ_j(e) (the bias counts
//! edges); the loss is Hamming over edges, l(e) = ℓ off the expert's route; loss-augmented
//! planning is the cheapest route under c − ℓ·m. Positivity as for grids: θ₀ ≥ ℓ + ε, θ ≥ 0
//! (`Bounds::positive_costs`), so every augmented cost is ≥ ε.

use super::{dot, Augmented, FieldError, LearnError, MarginExample, TabularExample};
use crate::mdp::{Features, MdpBuilder};
use crate::plan::{BidirectionalSearch, Graph, GraphPlanner, GraphSearch, Landmarks, RowCosts};
use std::cell::RefCell;
use std::sync::Arc;

/// A graph with `dim` nonnegative features per edge (row-major `E × dim`).
#[derive(Debug, Clone, PartialEq)]
pub struct GraphMap {
    graph: Graph,
    dim: usize,
    features: Vec<f64>,
}

impl GraphMap {
    /// Checks that there are `dim` features per edge, each finite and ≥ 0 (so that learned
    /// costs stay positive); errors name `features[e][j]`.
    pub fn new(graph: Graph, dim: usize, features: Vec<f64>) -> Result<Self, FieldError> {
        if features.len() != graph.n_edges() * dim {
            return Err(FieldError::new(
                "features",
                format!(
                    "{} values, expected {} edges × {dim} features",
                    features.len(),
                    graph.n_edges()
                ),
            ));
        }
        if let Some(i) = features.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
            return Err(FieldError::new(
                format!("features[{}][{}]", i / dim.max(1), i % dim.max(1)),
                format!(
                    "{}: edge features must be finite and ≥ 0 so that learned costs stay positive",
                    features[i]
                ),
            ));
        }
        Ok(GraphMap {
            graph,
            dim,
            features,
        })
    }

    /// The graph.
    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// Features per edge.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Edge `e`'s features.
    pub fn edge_features(&self, e: usize) -> &[f64] {
        &self.features[e * self.dim..(e + 1) * self.dim]
    }

    /// c(e) = θ₀ + Σ_j θ_j·φ_j(e).
    pub fn edge_cost(&self, theta: &[f64], e: usize) -> f64 {
        theta[0] + dot(&theta[1..], self.edge_features(e))
    }

    /// [`GraphMap::edge_cost`] of every edge.
    pub fn edge_costs(&self, theta: &[f64]) -> Vec<f64> {
        let mut out = Vec::new();
        self.edge_costs_into(theta, &mut out);
        out
    }

    /// [`GraphMap::edge_cost`] of every edge, into `out`.
    pub fn edge_costs_into(&self, theta: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend((0..self.graph.n_edges()).map(|e| self.edge_cost(theta, e)));
    }

    /// The edges of a route given as its nodes: each consecutive pair must be joined by
    /// exactly one edge (parallel edges make a node sequence ambiguous: give the edges).
    /// Errors: (index of the offending node in `nodes`, message).
    pub fn edges_of_nodes(&self, nodes: &[usize]) -> Result<Vec<usize>, (usize, String)> {
        let g = &self.graph;
        if nodes.len() < 2 {
            return Err((
                0,
                format!(
                    "{} nodes: a route needs the start and the goal at least",
                    nodes.len()
                ),
            ));
        }
        let mut edges = Vec::with_capacity(nodes.len() - 1);
        for (k, w) in nodes.windows(2).enumerate() {
            let (u, v) = (w[0], w[1]);
            let at = |m: String| (k + 1, m);
            if u >= g.n_nodes() || v >= g.n_nodes() {
                return Err(at(format!(
                    "node {} is out of range (the graph has {} nodes)",
                    if u >= g.n_nodes() { u } else { v },
                    g.n_nodes()
                )));
            }
            let mut joined = g
                .out_edges(u)
                .iter()
                .copied()
                .filter(|&e| g.edge(e as usize).1 == v);
            match (joined.next(), joined.next()) {
                (Some(e), None) => edges.push(e as usize),
                (None, _) => return Err(at(format!("no edge from node {u} to node {v}"))),
                (Some(a), Some(b)) => {
                    return Err(at(format!(
                        "edges {a} and {b} both lead from node {u} to node {v}: give the route as edges"
                    )))
                }
            }
        }
        Ok(edges)
    }

    /// Φ(route) = Σ_e (1, φ(e)): the bias counts edges.
    pub fn route_features(&self, edges: &[usize]) -> Vec<f64> {
        let mut f = vec![0.0; self.dim + 1];
        for &e in edges {
            f[0] += 1.0;
            for (a, b) in f[1..].iter_mut().zip(self.edge_features(e)) {
                *a += b;
            }
        }
        f
    }
}

/// One demonstrated route on a graph, ready for the learners.
#[derive(Debug, Clone)]
pub struct GraphExample {
    map: Arc<GraphMap>,
    route: Vec<usize>,
    start: usize,
    goal: usize,
    /// The route's distinct edges, sorted: m(e) = 0 on them, 1 elsewhere (a set of the
    /// route's size rather than a mask of the graph's, which every route of a large network
    /// would hold).
    on_route: Vec<usize>,
    loss_scale: f64,
    weight: f64,
    expert_counts: Vec<f64>,
}

thread_local! {
    static SCRATCH: RefCell<(Vec<f64>, GraphSearch, BidirectionalSearch)> = RefCell::new(Default::default());
    /// The edge costs c = θ·(1, φ) of the last (graph, θ) this thread planned on, and those
    /// costs less the last loss scale laid out for bidirectional searches: the examples of
    /// one learner iteration share them (passes over the edges per graph, θ and thread
    /// rather than per route; a route then changes only its own edges' costs).
    static BASE: RefCell<BaseCosts> = RefCell::new(BaseCosts::default());
}

#[derive(Default)]
struct BaseCosts {
    /// The graph (weakly: the cache does not keep a graph's data alive, and while the weak
    /// reference lives its allocation cannot be reused by another graph).
    map: std::sync::Weak<GraphMap>,
    theta: Vec<f64>,
    costs: Vec<f64>,
    /// c − `offset` on every edge, when `rows_valid`.
    rows: RowCosts,
    offset: Option<f64>,
    /// Whether every c − offset was > 0 (else routes are planned on a full cost vector).
    rows_valid: bool,
    /// Searches on these rows so far, and the landmarks built for them once that many
    /// searches showed that they pay (large graphs only).
    searches: usize,
    landmarks: Option<Landmarks>,
}

/// Drops the route planners' per-thread caches (edge costs, rows, landmarks, search buffers) on every thread
/// of the current rayon pool and on this thread.
pub fn release_route_caches() {
    let clear = || {
        BASE.with(|b| *b.borrow_mut() = BaseCosts::default());
        SCRATCH.with(|s| *s.borrow_mut() = Default::default());
    };
    rayon::broadcast(|_| clear());
    clear();
}

/// Graphs with at least this many nodes plan by A* with landmarks once a thread has made
/// [`LANDMARK_AFTER`] searches on one set of costs (the landmarks cost 2·[`LANDMARKS`]
/// one-to-all searches, which many point-to-point searches repay; few do not, so they wait).
const LANDMARK_NODES: usize = 1 << 15;
/// Landmarks per graph and set of costs.
const LANDMARKS: usize = 8;
/// Searches on one set of costs before landmarks are built for them.
const LANDMARK_AFTER: usize = 2 * LANDMARKS;

impl GraphExample {
    /// The route given by its edges (each starting where the previous one ends; at least
    /// one; the goal only at the end), with loss scale ℓ ≥ 0 and weight β ≥ 0. Errors name
    /// the offending `route[k]`.
    pub fn new(
        map: Arc<GraphMap>,
        route: Vec<usize>,
        loss_scale: f64,
        weight: f64,
    ) -> Result<Self, FieldError> {
        let g = &map.graph;
        if route.is_empty() {
            return Err(FieldError::new("route", "a route needs at least one edge"));
        }
        for (k, &e) in route.iter().enumerate() {
            if e >= g.n_edges() {
                return Err(FieldError::new(
                    format!("route[{k}]"),
                    format!(
                        "edge {e} is out of range (the graph has {} edges)",
                        g.n_edges()
                    ),
                ));
            }
            if k > 0 {
                let (prev_head, tail) = (g.edge(route[k - 1]).1, g.edge(e).0);
                if prev_head != tail {
                    return Err(FieldError::new(
                        format!("route[{k}]"),
                        format!("edge {e} starts at node {tail}, the route is at node {prev_head}"),
                    ));
                }
            }
        }
        let (start, goal) = (g.edge(route[0]).0, g.edge(route[route.len() - 1]).1);
        if let Some(k) = route[..route.len() - 1]
            .iter()
            .position(|&e| g.edge(e).1 == goal)
        {
            return Err(FieldError::new(
                format!("route[{k}]"),
                format!("reaches the goal {goal} before the route ends (the goal is absorbing)"),
            ));
        }
        for (what, x) in [("loss_scale", loss_scale), ("weight", weight)] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(FieldError::new(what, format!("{x} must be finite and ≥ 0")));
            }
        }
        let mut on_route = route.clone();
        on_route.sort_unstable();
        on_route.dedup();
        let expert_counts = map.route_features(&route).iter().map(|x| -x).collect();
        Ok(GraphExample {
            map,
            route,
            start,
            goal,
            on_route,
            loss_scale,
            weight,
            expert_counts,
        })
    }

    /// The demonstrated route's edges.
    pub fn route(&self) -> &[usize] {
        &self.route
    }

    /// The route's first node.
    pub fn start(&self) -> usize {
        self.start
    }

    /// The route's last node (absorbing).
    pub fn goal(&self) -> usize {
        self.goal
    }

    /// Whether edge `e` is on the demonstrated route (margin m(e) = 0 there, 1 elsewhere).
    pub fn is_on_route(&self, e: usize) -> bool {
        self.on_route.binary_search(&e).is_ok()
    }

    /// The graph and its features, shared.
    pub fn shared_map(&self) -> &Arc<GraphMap> {
        &self.map
    }

    /// The graph and its features.
    pub fn map(&self) -> &GraphMap {
        &self.map
    }

    /// Loss of a route: ℓ per edge off the expert's.
    pub fn route_loss(&self, edges: &[usize]) -> f64 {
        let off = edges
            .iter()
            .filter(|e| self.on_route.binary_search(e).is_err())
            .count();
        self.loss_scale * off as f64
    }

    /// The planned route (loss-augmented or not) at weights θ, as edges: bidirectional
    /// Dijkstra on costs c − ℓ laid out once per graph, θ and thread, the route's own edges
    /// set back to c for the search.
    pub fn plan_route(&self, theta: &[f64], with_loss: bool) -> Result<Vec<usize>, LearnError> {
        let offset = if with_loss { self.loss_scale } else { 0.0 };
        let graph = &self.map.graph;
        let planner = GraphPlanner::new(graph);
        let located = |source| LearnError::Plan { example: 0, source };
        SCRATCH.with(|s| {
            let (cost, ws, bidir) = &mut *s.borrow_mut();
            BASE.with(|b| {
                let b = &mut *b.borrow_mut();
                let same = b.map.upgrade().is_some_and(|m| Arc::ptr_eq(&m, &self.map));
                if !same || b.theta != theta {
                    self.map.edge_costs_into(theta, &mut b.costs);
                    b.map = Arc::downgrade(&self.map);
                    b.theta.clear();
                    b.theta.extend_from_slice(theta);
                    b.offset = None;
                }
                if b.offset != Some(offset) {
                    cost.clear();
                    cost.extend(b.costs.iter().map(|c| c - offset));
                    b.rows_valid = b.rows.fill(graph, cost).is_ok();
                    b.offset = Some(offset);
                    b.searches = 0;
                    b.landmarks = None;
                }
                if !b.rows_valid {
                    // some c − ℓ ≤ 0: the checked search on the full vector names the edge
                    cost.clear();
                    cost.extend(b.costs.iter().map(|c| c - offset));
                    for &e in &self.on_route {
                        cost[e] = b.costs[e];
                    }
                    return planner
                        .shortest_path(cost, self.start, self.goal, ws)
                        .map(|p| p.edges)
                        .map_err(located);
                }
                let set = |rows: &mut RowCosts, less: f64| -> Result<(), LearnError> {
                    for &e in &self.on_route {
                        rows.set(graph, e, b.costs[e] - less).map_err(located)?;
                    }
                    Ok(())
                };
                b.searches += 1;
                if b.landmarks.is_none()
                    && b.searches > LANDMARK_AFTER
                    && graph.n_nodes() >= LANDMARK_NODES
                {
                    // on c − ℓ everywhere: a lower bound of every route's augmented costs
                    b.landmarks = Some(Landmarks::new(graph, &b.rows, LANDMARKS));
                }
                if offset > 0.0 {
                    set(&mut b.rows, 0.0)?;
                }
                let route = match &b.landmarks {
                    Some(lm) => {
                        planner.shortest_path_landmarks(&b.rows, lm, self.start, self.goal, ws)
                    }
                    None => {
                        planner.shortest_path_bidirectional(&b.rows, self.start, self.goal, bidir)
                    }
                };
                if offset > 0.0 {
                    set(&mut b.rows, offset)?;
                }
                route.map(|p| p.edges).map_err(located)
            })
        })
    }

    /// The same example as an explicit tabular MDP: one state per node that can reach the
    /// goal, one action per out-edge into such a node, the goal terminal, discount 1; for
    /// the QP learner on small graphs.
    pub fn to_tabular(&self) -> Result<TabularExample, FieldError> {
        let g = &self.map.graph;
        let n = g.n_nodes();
        // nodes that can reach the goal (backward search over the edges)
        let mut incoming: Vec<Vec<usize>> = vec![Vec::new(); n];
        for e in 0..g.n_edges() {
            incoming[g.edge(e).1].push(e);
        }
        let mut reaches = vec![false; n];
        reaches[self.goal] = true;
        let mut stack = vec![self.goal];
        while let Some(v) = stack.pop() {
            for &e in &incoming[v] {
                let u = g.edge(e).0;
                if !reaches[u] {
                    reaches[u] = true;
                    stack.push(u);
                }
            }
        }
        let mut state = vec![usize::MAX; n];
        let nodes: Vec<usize> = (0..n).filter(|&v| reaches[v]).collect();
        for (s, &v) in nodes.iter().enumerate() {
            state[v] = s;
        }
        let mut b = MdpBuilder::new(nodes.len())
            .discount(1.0)
            .terminal(state[self.goal]);
        let mut start = vec![0.0; nodes.len()];
        start[state[self.start]] = 1.0;
        let mut actions = Vec::new(); // (state, action, edge)
        for (s, &v) in nodes.iter().enumerate() {
            if v == self.goal {
                continue;
            }
            let mut a = 0u32;
            for &e in g.out_edges(v) {
                let head = g.edge(e as usize).1;
                if reaches[head] {
                    b.push_transition(s, a, state[head], 1.0);
                    actions.push((s, a, e as usize));
                    a += 1;
                }
            }
        }
        let mdp = b
            .start(start)
            .build()
            .map_err(|e| FieldError::new("graph", e.to_string()))?;
        let d = self.map.dim + 1;
        let n_rows = mdp.n_rows();
        let mut data = vec![0.0; n_rows * d];
        let mut loss = vec![0.0; n_rows];
        let mut mu = vec![0.0; n_rows];
        for &(s, a, e) in &actions {
            let row = mdp
                .row_of(s, a)
                .ok_or_else(|| FieldError::new("graph", "an edge without its row"))?;
            for (x, f) in data[row * d..(row + 1) * d]
                .iter_mut()
                .zip(self.map.route_features(&[e]))
            {
                *x = -f;
            }
            loss[row] = self.route_loss(&[e]);
            mu[row] = self.route.iter().filter(|&&r| r == e).count() as f64;
        }
        let features = Features::new(n_rows, d, data)
            .map_err(|e| FieldError::new("features", e.to_string()))?;
        TabularExample::new(mdp, features, mu, loss, self.weight)
    }
}

impl MarginExample for GraphExample {
    fn dim(&self) -> usize {
        self.map.dim + 1
    }
    fn weight(&self) -> f64 {
        self.weight
    }
    fn expert_feature_counts(&self) -> &[f64] {
        &self.expert_counts
    }
    fn plan(&self, theta: &[f64], with_loss: bool) -> Result<Augmented, LearnError> {
        let route = self.plan_route(theta, with_loss)?;
        let feature_counts: Vec<f64> = self.map.route_features(&route).iter().map(|x| -x).collect();
        let loss = if with_loss {
            self.route_loss(&route)
        } else {
            0.0
        };
        Ok(Augmented {
            value: dot(theta, &feature_counts) + loss,
            feature_counts,
            loss,
        })
    }
}
