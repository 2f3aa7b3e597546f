//! Point-to-point routes by bidirectional Dijkstra, for the many searches a learner makes on
//! one graph under one set of costs that differ from route to route in a few edges (the
//! loss-augmented costs c − ℓ off the demonstrated route): [`RowCosts`] lays the costs out
//! once in the order both searches read them (out-rows and in-rows) and takes a few edges'
//! changes in O(1) each, and [`GraphPlanner::shortest_path_bidirectional`] searches from the
//! start and from the goal at once.
//!
//! **Exactness.** Each direction is a label-setting Dijkstra (Dial's bucket ring when the
//! costs' range allows, as in [`GraphPlanner::shortest_path`], else the radix heap). μ, the
//! cost of the best start–goal route seen, is updated whenever either search relaxes an edge
//! whose far end the other search has labelled; the searches stop once the smallest keys
//! left in the two queues add up to at least μ (a lower bound of each, so possibly later
//! than needed, never earlier). Then μ is optimal: on a cheaper route take the last node u
//! settled by the forward search and its successor v; if v were settled backward, relaxing
//! u → v (from whichever side came second) would have set μ to at most that route's cost;
//! otherwise its cost is ≥ d(start, v) + d(v, goal) ≥ the two queues' minima ≥ μ. The goal
//! absorbs: the forward search does not leave it.

use super::graph::{Graph, GraphPath, GraphPlanner, GraphSearch, Label, NONE};
use super::graph_dial::dial_ring;
use super::radix_heap::MonotoneQueue;
use super::PlanError;

/// Edge costs laid out for searches in both directions: `forward[i]` is the cost of edge
/// `out[i]` (out-row order), `backward[j]` that of edge `in_edges[j]`, with the cheapest and
/// dearest finite cost seen (bounds that only widen as edges change, which keeps Dial's
/// ring exact).
#[derive(Debug, Clone, Default)]
pub struct RowCosts {
    forward: Vec<f64>,
    backward: Vec<f64>,
    floor: f64,
    ceiling: f64,
}

impl RowCosts {
    /// The costs of `graph`'s edges (one per edge, each > 0 or +∞; errors as
    /// [`GraphPlanner::shortest_path`]'s), reusing this value's allocations.
    pub fn fill(&mut self, graph: &Graph, costs: &[f64]) -> Result<(), PlanError> {
        let (floor, ceiling) = GraphPlanner::new(graph).check(costs, &[])?;
        self.forward.clear();
        self.forward
            .extend(graph.out.iter().map(|&e| costs[e as usize]));
        self.backward.clear();
        self.backward
            .extend(graph.in_edges.iter().map(|&e| costs[e as usize]));
        self.floor = floor;
        self.ceiling = ceiling;
        Ok(())
    }

    /// The costs of `graph`'s edges, checked.
    pub fn new(graph: &Graph, costs: &[f64]) -> Result<Self, PlanError> {
        let mut rows = RowCosts::default();
        rows.fill(graph, costs)?;
        Ok(rows)
    }

    /// The cost of edge `e`.
    pub fn cost(&self, graph: &Graph, e: usize) -> f64 {
        self.forward[graph.out_pos[e] as usize]
    }

    /// Sets the cost of edge `e` (> 0 or +∞, else [`PlanError::NonPositiveEdgeCost`]).
    pub fn set(&mut self, graph: &Graph, e: usize, cost: f64) -> Result<(), PlanError> {
        if cost.is_nan() || cost <= 0.0 {
            return Err(PlanError::NonPositiveEdgeCost { edge: e, cost });
        }
        self.forward[graph.out_pos[e] as usize] = cost;
        self.backward[graph.in_pos[e] as usize] = cost;
        if cost < f64::INFINITY {
            self.floor = self.floor.min(cost);
            self.ceiling = self.ceiling.max(cost);
        }
        Ok(())
    }

    /// The costs in out-row order (`forward[i]` = the cost of edge `out[i]`).
    pub(super) fn forward_rows(&self) -> &[f64] {
        &self.forward
    }

    /// The costs in in-row order.
    pub(super) fn backward_rows(&self) -> &[f64] {
        &self.backward
    }

    /// The cheapest and dearest finite cost (bounds: they only widen as edges change).
    pub(super) fn range(&self) -> (f64, f64) {
        (self.floor, self.ceiling)
    }

    /// Checks that these rows were laid out for a graph of `graph`'s size and that `nodes`
    /// are its nodes.
    pub(super) fn check_for(&self, graph: &Graph, nodes: &[usize]) -> Result<(), PlanError> {
        if self.forward.len() != graph.n_edges() || self.backward.len() != graph.n_edges() {
            return Err(PlanError::EdgeCostLength {
                got: self.forward.len(),
                expected: graph.n_edges(),
            });
        }
        for &node in nodes {
            if node >= graph.n_nodes() {
                return Err(PlanError::NodeOutOfRange {
                    node,
                    n_nodes: graph.n_nodes(),
                });
            }
        }
        Ok(())
    }
}

/// Reusable buffers for [`GraphPlanner::shortest_path_bidirectional`]: one search from the
/// start, one from the goal.
#[derive(Debug, Clone, Default)]
pub struct BidirectionalSearch {
    forward: GraphSearch,
    backward: GraphSearch,
}

/// One direction's state: labels, the stamps of this search, the smallest key left.
struct Side<'a> {
    ws: &'a mut GraphSearch,
    reached: u32,
    settled: u32,
    bound: f64,
    /// Whether the queue may still hold labels.
    open: bool,
}

impl Side<'_> {
    fn new(ws: &mut GraphSearch, n: usize, source: usize) -> Side<'_> {
        ws.reset(n);
        let (reached, settled) = (ws.generation, ws.generation + 1);
        ws.labels[source] = Label {
            dist: 0.0,
            parent: NONE,
            stamp: reached,
        };
        Side {
            ws,
            reached,
            settled,
            bound: 0.0,
            open: true,
        }
    }

    /// The label's distance when this search has labelled `v` (reached or settled).
    #[inline]
    fn labelled(&self, v: usize) -> Option<f64> {
        let l = &self.ws.labels[v];
        (l.stamp == self.reached || l.stamp == self.settled).then_some(l.dist)
    }
}

impl GraphPlanner<'_> {
    /// The cheapest route from `start` to `goal` under `costs` (laid out for this graph), by
    /// bidirectional Dijkstra; the same route cost as [`GraphPlanner::shortest_path`] (ties
    /// may be broken differently). Errors: costs of another graph, a node out of range, no
    /// route.
    pub fn shortest_path_bidirectional(
        &self,
        costs: &RowCosts,
        start: usize,
        goal: usize,
        ws: &mut BidirectionalSearch,
    ) -> Result<GraphPath, PlanError> {
        let g = self.graph;
        costs.check_for(g, &[start, goal])?;
        if start == goal {
            return Ok(GraphPath {
                nodes: vec![start],
                edges: Vec::new(),
                cost: 0.0,
            });
        }
        let meeting = if let Some((span, q)) = dial_ring(costs.floor, costs.ceiling) {
            let inv_q = 1.0 / q;
            let (mut qf, mut qb) = (
                std::mem::take(&mut ws.forward.buckets),
                std::mem::take(&mut ws.backward.buckets),
            );
            qf.reset(span);
            qb.reset(span);
            // a bucket's lower end, a hair low so that rounding never overstates it
            let bound = |key: u64| key as f64 * q * (1.0 - 1e-12);
            let m = self.meet(
                costs,
                start,
                goal,
                (&mut qf, &mut qb),
                |d| (d * inv_q) as u64,
                bound,
                ws,
            );
            ws.forward.buckets = qf;
            ws.backward.buckets = qb;
            m
        } else {
            let (mut qf, mut qb) = (
                std::mem::take(&mut ws.forward.heap),
                std::mem::take(&mut ws.backward.heap),
            );
            qf.clear();
            qb.clear();
            let m = self.meet(
                costs,
                start,
                goal,
                (&mut qf, &mut qb),
                f64::to_bits,
                f64::from_bits,
                ws,
            );
            ws.forward.heap = qf;
            ws.backward.heap = qb;
            m
        };
        let Some(edge) = meeting else {
            return Err(PlanError::NoRoute {
                from: start,
                to: goal,
            });
        };
        // the forward labels' parents back to the start, the meeting edge, the backward
        // labels' parents on to the goal
        let mut edges = self.edges_back(&ws.forward, start, g.tails[edge] as usize);
        edges.reverse();
        edges.push(edge);
        let mut y = g.heads[edge] as usize;
        while y != goal {
            let e = ws.backward.parent(y);
            edges.push(e);
            y = g.heads[e] as usize;
        }
        Ok(self.path_of(start, edges, |e| costs.cost(g, e)))
    }

    /// The two searches; returns the edge where the best route crosses from the forward
    /// search's labels to the backward search's (None: no route).
    #[allow(clippy::too_many_arguments)]
    fn meet<Q: MonotoneQueue>(
        &self,
        costs: &RowCosts,
        start: usize,
        goal: usize,
        (qf, qb): (&mut Q, &mut Q),
        key: impl Fn(f64) -> u64,
        bound: impl Fn(u64) -> f64,
        ws: &mut BidirectionalSearch,
    ) -> Option<usize> {
        let g = self.graph;
        let n = g.n_nodes();
        let mut fw = Side::new(&mut ws.forward, n, start);
        let mut bw = Side::new(&mut ws.backward, n, goal);
        qf.push(key(0.0), start as u32);
        qb.push(key(0.0), goal as u32);
        let mut best = f64::INFINITY;
        let mut meeting = None;
        loop {
            // one search run dry has settled every node it can reach, the other end among
            // them when a route exists: μ is final then too
            if fw.bound + bw.bound >= best || !(fw.open && bw.open) {
                break;
            }
            let forward = fw.bound <= bw.bound;
            let (side, other, queue) = if forward {
                (&mut fw, &bw, &mut *qf)
            } else {
                (&mut bw, &fw, &mut *qb)
            };
            let Some((k, u)) = queue.pop() else {
                side.open = false;
                continue;
            };
            side.bound = bound(k);
            let u = u as usize;
            let label = &mut side.ws.labels[u];
            if label.stamp == side.settled {
                continue; // stale
            }
            label.stamp = side.settled;
            let du = label.dist;
            if forward && u == goal {
                continue; // absorbing; μ already counts the route that reached it
            }
            let (offsets, rows, ends, edge_ids) = if forward {
                (&g.offsets, &costs.forward, &g.out_heads, &g.out)
            } else {
                (&g.in_offsets, &costs.backward, &g.in_tails, &g.in_edges)
            };
            let (lo, hi) = (offsets[u] as usize, offsets[u + 1] as usize);
            for i in lo..hi {
                let (c, v) = (rows[i], ends[i] as usize);
                let dv = du + c;
                if dv == f64::INFINITY {
                    continue;
                }
                if let Some(dw) = other.labelled(v) {
                    if dv + dw < best {
                        best = dv + dw;
                        meeting = Some(edge_ids[i] as usize);
                    }
                }
                let l = &mut side.ws.labels[v];
                let known = l.stamp == side.reached;
                if (known && dv < l.dist) || (!known && l.stamp != side.settled) {
                    *l = Label {
                        dist: dv,
                        parent: edge_ids[i],
                        stamp: side.reached,
                    };
                    queue.push(key(dv), v as u32);
                }
            }
        }
        meeting
    }
}
