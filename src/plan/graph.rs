//! Shortest routes on directed graphs (road networks, DESIGN §2b): a [`Graph`] in compressed
//! sparse rows, built once and checked; a [`GraphPlanner`] running Dijkstra (or A* with a
//! consistent heuristic) with the radix heap the grid planner uses, into reusable
//! [`GraphSearch`] buffers. The cost of a route is the sum of its edges' costs; every cost
//! must be > 0 (positivity, DESIGN §1) or +∞ (an edge that may not be used). Parallel edges
//! are allowed: a route is reported by its edges as well as its nodes. No I/O, no panic on
//! user data.

use super::graph_dial::{dial_ring, settle_all, Rows};
use super::radix_heap::{BucketQueue, MonotoneQueue, RadixHeap};
use super::PlanError;
use thiserror::Error;

/// Why a graph cannot be built.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum GraphError {
    /// More nodes or edges than 32-bit ids can index.
    #[error("{what}: {count} is more than the {max} a graph may have")]
    TooLarge {
        /// `nodes` or `edges`.
        what: &'static str,
        /// How many were given.
        count: usize,
        /// The most allowed.
        max: usize,
    },
    /// An edge naming a node that does not exist.
    #[error("edges[{edge}]: node {node} is out of range (the graph has {n_nodes} nodes)")]
    NodeOutOfRange {
        /// The edge, in input order.
        edge: usize,
        /// The node it names.
        node: usize,
        /// Nodes of the graph.
        n_nodes: usize,
    },
    /// Coordinates of another length than the nodes, or not finite.
    #[error("coords[{node}]: {message}")]
    Coordinates {
        /// The node at fault (0 for a length mismatch).
        node: usize,
        /// What is wrong.
        message: String,
    },
}

/// A directed graph: `n_nodes` nodes, edges `e = (tail, head)` in input order, the out-edges
/// of each node in compressed sparse rows (ascending edge id), optional node coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Graph {
    n_nodes: usize,
    pub(super) tails: Vec<u32>,
    pub(super) heads: Vec<u32>,
    /// `out[offsets[u]..offsets[u + 1]]` are node u's out-edges.
    pub(super) offsets: Vec<u32>,
    pub(super) out: Vec<u32>,
    /// `out_heads[i]` = the head of edge `out[i]`: the search reads heads in row order.
    pub(super) out_heads: Vec<u32>,
    /// The incoming edges in rows by head, for backward searches: `in_edges[in_offsets[v]..
    /// in_offsets[v + 1]]` (ascending edge id) and their tails `in_tails`.
    pub(super) in_offsets: Vec<u32>,
    pub(super) in_edges: Vec<u32>,
    pub(super) in_tails: Vec<u32>,
    /// Where each edge sits in the out-rows (`out[out_pos[e]] = e`) and the in-rows.
    pub(super) out_pos: Vec<u32>,
    pub(super) in_pos: Vec<u32>,
    /// Whether the edges were given in row order (`out[i] = i`: sorted by tail, as road
    /// networks usually are), so that costs in edge order are already in row order.
    pub(super) edges_in_row_order: bool,
    coords: Option<Vec<[f64; 2]>>,
}

impl Graph {
    /// The graph of `edges` (tail, head) on `n_nodes` nodes; every node id is checked.
    pub fn new(n_nodes: usize, edges: &[(usize, usize)]) -> Result<Self, GraphError> {
        let max = u32::MAX as usize - 1;
        for (what, count) in [("nodes", n_nodes), ("edges", edges.len())] {
            if count > max {
                return Err(GraphError::TooLarge { what, count, max });
            }
        }
        let mut degree = vec![0u32; n_nodes + 1];
        for (edge, &(u, v)) in edges.iter().enumerate() {
            for node in [u, v] {
                if node >= n_nodes {
                    return Err(GraphError::NodeOutOfRange {
                        edge,
                        node,
                        n_nodes,
                    });
                }
            }
            degree[u + 1] += 1;
        }
        let mut offsets = degree;
        for u in 0..n_nodes {
            offsets[u + 1] += offsets[u];
        }
        let mut next: Vec<u32> = offsets[..n_nodes].to_vec();
        let mut out = vec![0u32; edges.len()];
        for (e, &(u, _)) in edges.iter().enumerate() {
            out[next[u] as usize] = e as u32;
            next[u] += 1;
        }
        let out_heads = out.iter().map(|&e| edges[e as usize].1 as u32).collect();
        let mut in_offsets = vec![0u32; n_nodes + 1];
        for &(_, v) in edges {
            in_offsets[v + 1] += 1;
        }
        for v in 0..n_nodes {
            in_offsets[v + 1] += in_offsets[v];
        }
        let mut next: Vec<u32> = in_offsets[..n_nodes].to_vec();
        let mut in_edges = vec![0u32; edges.len()];
        let mut in_pos = vec![0u32; edges.len()];
        for (e, &(_, v)) in edges.iter().enumerate() {
            in_edges[next[v] as usize] = e as u32;
            in_pos[e] = next[v];
            next[v] += 1;
        }
        let in_tails = in_edges
            .iter()
            .map(|&e| edges[e as usize].0 as u32)
            .collect();
        let mut out_pos = vec![0u32; edges.len()];
        for (i, &e) in out.iter().enumerate() {
            out_pos[e as usize] = i as u32;
        }
        let edges_in_row_order = out.iter().enumerate().all(|(i, &e)| e as usize == i);
        Ok(Graph {
            n_nodes,
            edges_in_row_order,
            tails: edges.iter().map(|&(u, _)| u as u32).collect(),
            heads: edges.iter().map(|&(_, v)| v as u32).collect(),
            offsets,
            out,
            out_heads,
            in_offsets,
            in_edges,
            in_tails,
            out_pos,
            in_pos,
            coords: None,
        })
    }

    /// The same graph with node coordinates (one finite `[x, y]` per node).
    pub fn with_coordinates(mut self, coords: Vec<[f64; 2]>) -> Result<Self, GraphError> {
        if coords.len() != self.n_nodes {
            return Err(GraphError::Coordinates {
                node: 0,
                message: format!("{} coordinates for {} nodes", coords.len(), self.n_nodes),
            });
        }
        if let Some(node) = coords
            .iter()
            .position(|c| !(c[0].is_finite() && c[1].is_finite()))
        {
            return Err(GraphError::Coordinates {
                node,
                message: format!("{:?} is not finite", coords[node]),
            });
        }
        self.coords = Some(coords);
        Ok(self)
    }

    /// Nodes.
    pub fn n_nodes(&self) -> usize {
        self.n_nodes
    }

    /// Edges.
    pub fn n_edges(&self) -> usize {
        self.heads.len()
    }

    /// Edge `e` as (tail, head).
    pub fn edge(&self, e: usize) -> (usize, usize) {
        (self.tails[e] as usize, self.heads[e] as usize)
    }

    /// The out-rows under `costs` laid out in out-row order (`costs[i]` = the cost of edge
    /// `out[i]`): what a forward one-to-all search reads.
    pub(super) fn out_rows<'a>(&'a self, costs: &'a [f64]) -> Rows<'a> {
        Rows {
            offsets: &self.offsets,
            ends: &self.out_heads,
            costs,
        }
    }

    /// The in-rows under `costs` laid out in in-row order: what a backward search reads.
    pub(super) fn in_rows<'a>(&'a self, costs: &'a [f64]) -> Rows<'a> {
        Rows {
            offsets: &self.in_offsets,
            ends: &self.in_tails,
            costs,
        }
    }

    /// The out-edges of node `u`, ascending edge ids.
    pub fn out_edges(&self, u: usize) -> &[u32] {
        &self.out[self.offsets[u] as usize..self.offsets[u + 1] as usize]
    }

    /// The node coordinates, when given.
    pub fn coordinates(&self) -> Option<&[[f64; 2]]> {
        self.coords.as_deref()
    }
}

/// A route: its nodes (start first, goal last), its edges and its cost.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphPath {
    /// The nodes, start first and goal last.
    pub nodes: Vec<usize>,
    /// The edges, in order (one fewer than the nodes).
    pub edges: Vec<usize>,
    /// The sum of the edges' costs.
    pub cost: f64,
}

/// Reusable search buffers (distances, predecessor edges, the queue) for graphs of up to
/// the size they were last used with; reallocated only when a larger graph comes.
#[derive(Debug, Clone, Default)]
pub struct GraphSearch {
    pub(super) labels: Vec<Label>,
    /// Twice the search's number: a label stamped `generation` has a distance in this search,
    /// one stamped `generation + 1` is settled (its distance final).
    pub(super) generation: u32,
    pub(super) heap: RadixHeap,
    pub(super) buckets: BucketQueue,
    /// The search's edge costs in row order (`row_cost[i]` = cost of edge `out[i]`), so that
    /// relaxing a node's out-edges reads two sequential runs.
    row_cost: Vec<f64>,
    /// The bucket ring of the one-to-all search ([`super::graph_dial`]).
    ring: Vec<Vec<u32>>,
}

/// A node's label in one search (16 bytes: one cache access per node).
#[derive(Debug, Clone, Copy)]
pub(super) struct Label {
    pub(super) dist: f64,
    pub(super) parent: u32,
    pub(super) stamp: u32,
}

pub(super) const NONE: u32 = u32::MAX;

impl GraphSearch {
    /// Buffers for graphs of `n_nodes` nodes.
    pub fn new(n_nodes: usize) -> Self {
        let mut s = GraphSearch::default();
        s.reset(n_nodes);
        s
    }

    /// Starts a new search over `n` nodes: every distance +∞ (lazily, by generation stamp;
    /// the queue is the caller's to empty).
    pub(super) fn reset(&mut self, n: usize) {
        if self.labels.len() < n {
            self.labels.resize(
                n,
                Label {
                    dist: f64::INFINITY,
                    parent: NONE,
                    stamp: 0,
                },
            );
        }
        self.generation = self.generation.wrapping_add(2);
        if self.generation < 2 {
            self.labels.iter_mut().for_each(|l| l.stamp = 0);
            self.generation = 2;
        }
    }

    #[inline]
    fn dist(&self, v: usize) -> f64 {
        let l = &self.labels[v];
        if l.stamp >= self.generation && l.stamp - self.generation < 2 {
            l.dist
        } else {
            f64::INFINITY
        }
    }

    #[inline]
    pub(super) fn parent(&self, v: usize) -> usize {
        self.labels[v].parent as usize
    }
}

/// Dijkstra and A* on a [`Graph`] under per-edge costs.
#[derive(Debug, Clone, Copy)]
pub struct GraphPlanner<'g> {
    pub(super) graph: &'g Graph,
}

impl<'g> GraphPlanner<'g> {
    /// A planner on `graph`.
    pub fn new(graph: &'g Graph) -> Self {
        GraphPlanner { graph }
    }

    /// Checks `costs` (one per edge, each > 0 or +∞) and the node ids; returns the cheapest
    /// and the dearest finite cost (+∞, 0 when none is finite).
    pub(super) fn check(&self, costs: &[f64], nodes: &[usize]) -> Result<(f64, f64), PlanError> {
        let g = self.graph;
        if costs.len() != g.n_edges() {
            return Err(PlanError::EdgeCostLength {
                got: costs.len(),
                expected: g.n_edges(),
            });
        }
        let (mut floor, mut ceiling) = (f64::INFINITY, 0.0f64);
        for (edge, &c) in costs.iter().enumerate() {
            if c.is_nan() || c <= 0.0 {
                return Err(PlanError::NonPositiveEdgeCost { edge, cost: c });
            }
            if c < f64::INFINITY {
                floor = floor.min(c);
                ceiling = ceiling.max(c);
            }
        }
        self.check_nodes(nodes)?;
        Ok((floor, ceiling))
    }

    /// [`PlanError::NodeOutOfRange`] for the first of `nodes` that is not a node.
    pub(super) fn check_nodes(&self, nodes: &[usize]) -> Result<(), PlanError> {
        let n_nodes = self.graph.n_nodes();
        match nodes.iter().find(|&&node| node >= n_nodes) {
            Some(&node) => Err(PlanError::NodeOutOfRange { node, n_nodes }),
            None => Ok(()),
        }
    }

    /// [`GraphPlanner::check`] and the costs laid out in the rows' edge order `order`
    /// (`rows[i]` = the cost of edge `order[i]`: `out` or `in_edges`) into `rows`, in one
    /// pass; the same errors.
    fn check_into_rows(
        &self,
        costs: &[f64],
        nodes: &[usize],
        order: &[u32],
        rows: &mut Vec<f64>,
    ) -> Result<(f64, f64), PlanError> {
        if costs.len() != self.graph.n_edges() {
            return self.check(costs, nodes);
        }
        rows.clear();
        crate::mem::reserve_huge(rows, costs.len());
        let (mut floor, mut ceiling, mut bad) = (f64::INFINITY, 0.0f64, false);
        for &e in order {
            let c = costs[e as usize];
            bad |= c.is_nan() || c <= 0.0;
            if c < f64::INFINITY {
                floor = floor.min(c);
                ceiling = ceiling.max(c);
            }
            rows.push(c);
        }
        if bad {
            return self.check(costs, nodes); // names the first bad edge by its id
        }
        self.check_nodes(nodes)?;
        Ok((floor, ceiling))
    }

    /// The cheapest route from `start` to `goal` under `costs` (Dijkstra, stopping when the
    /// goal is settled). Errors: wrong cost length, a cost ≤ 0 or NaN, a node out of range,
    /// no route.
    pub fn shortest_path(
        &self,
        costs: &[f64],
        start: usize,
        goal: usize,
        ws: &mut GraphSearch,
    ) -> Result<GraphPath, PlanError> {
        let range = self.check(costs, &[start, goal])?;
        self.dijkstra(costs, start, Some(goal), range, ws);
        self.route(costs, start, goal, ws)
    }

    /// [`GraphPlanner::shortest_path`] by A* with `heuristic(v)`, a lower bound on the cost
    /// from v to the goal that is consistent (h(u) ≤ c(u→v) + h(v), h(goal) = 0), such as
    /// the straight-line distance times the cheapest cost per unit of distance. The route is
    /// optimal under that condition; an inconsistent heuristic may give a longer one.
    pub fn shortest_path_with(
        &self,
        costs: &[f64],
        start: usize,
        goal: usize,
        heuristic: &dyn Fn(usize) -> f64,
        ws: &mut GraphSearch,
    ) -> Result<GraphPath, PlanError> {
        self.check(costs, &[start, goal])?;
        self.astar(costs, start, goal, heuristic, ws)
    }

    /// A* on costs already checked.
    fn astar(
        &self,
        costs: &[f64],
        start: usize,
        goal: usize,
        heuristic: &dyn Fn(usize) -> f64,
        ws: &mut GraphSearch,
    ) -> Result<GraphPath, PlanError> {
        let mut q = std::mem::take(&mut ws.heap);
        q.clear();
        self.search_with(
            costs,
            start,
            Some(goal),
            &mut q,
            |d, v| (d + heuristic(v).max(0.0)).to_bits(),
            ws,
        );
        ws.heap = q;
        self.route(costs, start, goal, ws)
    }

    /// The cheapest route from `start` to `goal`: by A* when the graph has coordinates, with
    /// h(v) = k·‖x_v − x_goal‖ and k = min over edges u → v with x_u ≠ x_v of c(e)/‖x_u − x_v‖
    /// (the least cost per unit of straight-line length; consistent by construction, since
    /// h(u) ≤ k‖x_u − x_v‖ + h(v) ≤ c(u → v) + h(v), so the route is optimal whatever the
    /// coordinates' units); by Dijkstra ([`GraphPlanner::shortest_path`]) otherwise. Same
    /// errors.
    pub fn shortest_path_guided(
        &self,
        costs: &[f64],
        start: usize,
        goal: usize,
        ws: &mut GraphSearch,
    ) -> Result<GraphPath, PlanError> {
        let Some(xy) = self.graph.coordinates() else {
            return self.shortest_path(costs, start, goal, ws);
        };
        let range = self.check(costs, &[start, goal])?;
        let dist = |a: usize, b: usize| {
            let (p, q) = (xy[a], xy[b]);
            (p[0] - q[0]).hypot(p[1] - q[1])
        };
        let mut k = f64::INFINITY;
        for (e, &c) in costs.iter().enumerate() {
            let d = dist(self.graph.tails[e] as usize, self.graph.heads[e] as usize);
            if d > 0.0 && c.is_finite() {
                k = k.min(c / d);
            }
        }
        if !(k.is_finite() && k > 0.0) {
            self.dijkstra(costs, start, Some(goal), range, ws);
            return self.route(costs, start, goal, ws);
        }
        // a hair under k: rounding in the distances must not make h inconsistent
        let k = k * (1.0 - 1e-9);
        self.astar(costs, start, goal, &|v| k * dist(v, goal), ws)
    }

    /// The route to `goal` the last search found.
    fn route(
        &self,
        costs: &[f64],
        start: usize,
        goal: usize,
        ws: &GraphSearch,
    ) -> Result<GraphPath, PlanError> {
        if !ws.dist(goal).is_finite() {
            return Err(PlanError::NoRoute {
                from: start,
                to: goal,
            });
        }
        let mut edges = self.edges_back(ws, start, goal);
        edges.reverse();
        Ok(self.path_of(start, edges, |e| costs[e]))
    }

    /// The edges from `goal` back to `start` along the search's parent edges (goal first).
    pub(super) fn edges_back(&self, ws: &GraphSearch, start: usize, goal: usize) -> Vec<usize> {
        let mut edges = Vec::new();
        let mut v = goal;
        while v != start {
            let e = ws.parent(v);
            edges.push(e);
            v = self.graph.tails[e] as usize;
        }
        edges
    }

    /// The route of `edges` from `start`, its cost the sum of `cost(e)` along it in route
    /// order (what a user would add up).
    pub(super) fn path_of(
        &self,
        start: usize,
        edges: Vec<usize>,
        cost: impl Fn(usize) -> f64,
    ) -> GraphPath {
        let mut nodes = Vec::with_capacity(edges.len() + 1);
        nodes.push(start);
        nodes.extend(edges.iter().map(|&e| self.graph.heads[e] as usize));
        let cost = edges.iter().map(|&e| cost(e)).sum();
        GraphPath { nodes, edges, cost }
    }

    /// The cheapest cost from `start` to every node (+∞ where no route leads), one-to-all
    /// ([`super::graph_dial`]: Dial's buckets over one distance word per node when the
    /// costs' range allows, the radix heap otherwise).
    pub fn distances(
        &self,
        costs: &[f64],
        start: usize,
        ws: &mut GraphSearch,
    ) -> Result<Vec<f64>, PlanError> {
        let g = self.graph;
        if g.edges_in_row_order {
            // costs in edge order are already in row order: no layout pass
            let range = self.check(costs, &[start])?;
            return Ok(settle_all(g.out_rows(costs), start, range, &mut ws.ring));
        }
        let mut rows = std::mem::take(&mut ws.row_cost);
        let result = self
            .check_into_rows(costs, &[start], &g.out, &mut rows)
            .map(|range| settle_all(g.out_rows(&rows), start, range, &mut ws.ring));
        ws.row_cost = rows;
        result
    }

    /// The cheapest cost from every node to `goal` (+∞ where no route leads), all-to-one:
    /// the one-to-all search of [`GraphPlanner::distances`] over the incoming edges.
    /// Errors as [`GraphPlanner::distances`]'s.
    pub fn distances_to(
        &self,
        costs: &[f64],
        goal: usize,
        ws: &mut GraphSearch,
    ) -> Result<Vec<f64>, PlanError> {
        let g = self.graph;
        let mut rows = std::mem::take(&mut ws.row_cost);
        let result = self
            .check_into_rows(costs, &[goal], &g.in_edges, &mut rows)
            .map(|range| settle_all(g.in_rows(&rows), goal, range, &mut ws.ring));
        ws.row_cost = rows;
        result
    }

    /// Dijkstra from `start` (to `goal` when given). When the finite costs lie within a
    /// factor 65 536 of each other the queue is Dial's bucket ring with keys d / (0.999 ·
    /// the cheapest edge): two labels of one bucket differ by less than any edge, so neither
    /// can improve the other and the search stays exact; otherwise the radix heap on the
    /// distances' bit patterns.
    fn dijkstra(
        &self,
        costs: &[f64],
        start: usize,
        goal: Option<usize>,
        (floor, ceiling): (f64, f64),
        ws: &mut GraphSearch,
    ) {
        if let Some((span, width)) = dial_ring(floor, ceiling) {
            let inv_q = 1.0 / width;
            let mut q = std::mem::take(&mut ws.buckets);
            q.reset(span);
            self.search_with(costs, start, goal, &mut q, |d, _| (d * inv_q) as u64, ws);
            ws.buckets = q;
        } else {
            let mut q = std::mem::take(&mut ws.heap);
            q.clear();
            self.search_with(costs, start, goal, &mut q, |d, _| d.to_bits(), ws);
            ws.heap = q;
        }
    }

    /// Label-setting search from `start` (to `goal` when given), a node v with distance d
    /// queued at `key(d, v)` (monotone along every edge: Dijkstra's d, A*'s d + h(v)).
    fn search_with<Q: MonotoneQueue>(
        &self,
        costs: &[f64],
        start: usize,
        goal: Option<usize>,
        queue: &mut Q,
        key: impl Fn(f64, usize) -> u64,
        ws: &mut GraphSearch,
    ) {
        let g = self.graph;
        ws.reset(g.n_nodes());
        let mut row_cost = std::mem::take(&mut ws.row_cost);
        row_cost.clear();
        row_cost.extend(g.out.iter().map(|&e| costs[e as usize]));
        let (reached, settled) = (ws.generation, ws.generation + 1);
        ws.labels[start] = Label {
            dist: 0.0,
            parent: NONE,
            stamp: reached,
        };
        queue.push(key(0.0, start), start as u32);
        while let Some((_, u)) = queue.pop() {
            let u = u as usize;
            let label = &mut ws.labels[u];
            // a stale entry: u was settled through a cheaper one already
            if label.stamp == settled {
                continue;
            }
            label.stamp = settled;
            let du = label.dist;
            if Some(u) == goal {
                ws.row_cost = row_cost;
                return;
            }
            let (lo, hi) = (g.offsets[u] as usize, g.offsets[u + 1] as usize);
            let row = row_cost[lo..hi].iter().zip(&g.out_heads[lo..hi]);
            for (i, (&c, &v)) in (lo..hi).zip(row) {
                let v = v as usize;
                let dv = du + c;
                let l = &mut ws.labels[v];
                let known = l.stamp == reached;
                // +∞ edges never improve; settled labels are final
                if (known && dv < l.dist) || (!known && l.stamp != settled && dv < f64::INFINITY) {
                    *l = Label {
                        dist: dv,
                        parent: g.out[i],
                        stamp: reached,
                    };
                    queue.push(key(dv, v), v as u32);
                }
            }
        }
        ws.row_cost = row_cost;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builds_rows_and_refuses_bad_ids() {
        let g = Graph::new(3, &[(0, 1), (1, 2), (0, 2), (0, 1)]).unwrap();
        assert_eq!(g.out_edges(0), &[0, 2, 3]);
        assert_eq!(g.out_edges(1), &[1]);
        assert!(g.out_edges(2).is_empty());
        assert_eq!(
            Graph::new(2, &[(0, 1), (1, 2)]),
            Err(GraphError::NodeOutOfRange {
                edge: 1,
                node: 2,
                n_nodes: 2
            })
        );
        assert!(g.clone().with_coordinates(vec![[0.0, 0.0]; 2]).is_err());
        assert!(g
            .with_coordinates(vec![[0.0, 0.0], [1.0, f64::NAN], [2.0, 0.0]])
            .is_err());
    }

    #[test]
    fn parallel_edges_pick_the_cheaper_and_routes_name_it() {
        let g = Graph::new(3, &[(0, 1), (0, 1), (1, 2)]).unwrap();
        let p = GraphPlanner::new(&g)
            .shortest_path(&[5.0, 2.0, 1.0], 0, 2, &mut GraphSearch::default())
            .unwrap();
        assert_eq!(p.nodes, [0, 1, 2]);
        assert_eq!(p.edges, [1, 2]);
        assert_eq!(p.cost, 3.0);
    }
}
