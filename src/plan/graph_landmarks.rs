//! A* with landmarks (ALT: Goldberg & Harrelson 2005) for the learners' many searches on one
//! graph under one set of costs: the exact distances from and to a few landmark nodes give,
//! by the triangle inequality, lower bounds on the distance to any goal,
//!
//! ```text
//! d(v, t) ≥ d(L, t) − d(L, v)   and   d(v, t) ≥ d(v, L) − d(t, L)   for every landmark L,
//! ```
//!
//! and their maximum h(v) is a consistent heuristic for those costs and for any costs that
//! are nowhere lower (the loss-augmented costs of a route: c − ℓ everywhere, c on the
//! route's own edges). Landmarks are chosen farthest-first: the first is node 0's farthest
//! node, each next one the node whose nearest landmark (by distance from it) is farthest.
//! A node that a landmark's distances prove cannot reach the goal is never queued.

#![allow(clippy::needless_range_loop)] // row-indexed relaxations read clearer with indices

use super::graph::{Graph, GraphPath, GraphPlanner, GraphSearch, Label, NONE};
use super::graph_bidir::RowCosts;
use super::graph_dial::settle_all;
use super::PlanError;

/// Distances from and to `count` landmark nodes under one set of edge costs, node-major
/// (`from[v·count + i]` = d(L_i, v), `to[v·count + i]` = d(v, L_i); +∞ where no route).
#[derive(Debug, Clone, Default)]
pub struct Landmarks {
    count: usize,
    nodes: Vec<usize>,
    from: Vec<f64>,
    to: Vec<f64>,
}

impl Landmarks {
    /// `count` (≥ 1) landmarks of `graph` under `costs`, chosen farthest-first; 2·count
    /// one-to-all searches.
    pub fn new(graph: &Graph, costs: &RowCosts, count: usize) -> Landmarks {
        let n = graph.n_nodes();
        if n == 0 {
            return Landmarks::default();
        }
        let count = count.max(1).min(n);
        let range = costs.range();
        let mut nodes = Vec::with_capacity(count);
        let mut from = vec![0.0; n * count];
        let mut to = vec![0.0; n * count];
        // the first landmark: node 0's farthest reachable node
        let mut ring = Vec::new();
        let forward = graph.out_rows(costs.forward_rows());
        let backward = graph.in_rows(costs.backward_rows());
        let seed = settle_all(forward, 0, range, &mut ring);
        let farthest = |d: &dyn Fn(usize) -> f64| {
            (0..n)
                .filter(|&v| d(v).is_finite())
                .max_by(|&a, &b| d(a).total_cmp(&d(b)))
                .unwrap_or(0)
        };
        let mut next = farthest(&|v| seed[v]);
        drop(seed);
        let mut nearest = vec![f64::INFINITY; n];
        for i in 0..count {
            nodes.push(next);
            let out = settle_all(forward, next, range, &mut ring);
            for (v, &d) in out.iter().enumerate() {
                from[v * count + i] = d;
                nearest[v] = nearest[v].min(d);
            }
            drop(out);
            let back = settle_all(backward, next, range, &mut ring);
            for (v, &d) in back.iter().enumerate() {
                to[v * count + i] = d;
            }
            next = farthest(&|v| nearest[v]);
        }
        Landmarks {
            count,
            from,
            to,
            nodes,
        }
    }

    /// The landmark nodes.
    pub fn nodes(&self) -> &[usize] {
        &self.nodes
    }

    /// The lower bound h(v) on d(v, t) (+∞: v cannot reach t), t's distances given.
    #[inline]
    fn bound(&self, v: usize, t_from: &[f64], t_to: &[f64]) -> f64 {
        let k = self.count;
        let (from, to) = (&self.from[v * k..(v + 1) * k], &self.to[v * k..(v + 1) * k]);
        let mut h: f64 = 0.0;
        for i in 0..k {
            // L reaches v but not t: neither can v (else L → v → t); likewise when v cannot
            // reach L but t can
            if from[i].is_finite() {
                if !t_from[i].is_finite() {
                    return f64::INFINITY;
                }
                h = h.max(t_from[i] - from[i]);
            }
            if t_to[i].is_finite() {
                if !to[i].is_finite() {
                    return f64::INFINITY;
                }
                h = h.max(to[i] - t_to[i]);
            }
        }
        h
    }
}

impl GraphPlanner<'_> {
    /// The cheapest route from `start` to `goal` under `costs` by A* with the landmarks'
    /// bound, which must have been computed for these costs or for costs nowhere higher (a
    /// heuristic from higher costs is not a lower bound). Keys never decrease below the last
    /// popped one, so rounding in the bound cannot unsettle a node; the route's cost equals
    /// Dijkstra's up to that rounding. Errors as [`GraphPlanner::shortest_path_bidirectional`].
    pub fn shortest_path_landmarks(
        &self,
        costs: &RowCosts,
        landmarks: &Landmarks,
        start: usize,
        goal: usize,
        ws: &mut GraphSearch,
    ) -> Result<GraphPath, PlanError> {
        let g = self.graph;
        costs.check_for(g, &[start, goal])?;
        if landmarks.from.len() != g.n_nodes() * landmarks.count {
            return Err(PlanError::EdgeCostLength {
                got: landmarks.from.len() / landmarks.count.max(1),
                expected: g.n_nodes(),
            });
        }
        let k = landmarks.count;
        let t_from = landmarks.from[goal * k..(goal + 1) * k].to_vec();
        let t_to = landmarks.to[goal * k..(goal + 1) * k].to_vec();
        ws.reset(g.n_nodes());
        let (reached, settled) = (ws.generation, ws.generation + 1);
        let mut q = std::mem::take(&mut ws.heap);
        q.clear();
        ws.labels[start] = Label {
            dist: 0.0,
            parent: NONE,
            stamp: reached,
        };
        let h0 = landmarks.bound(start, &t_from, &t_to);
        let mut found = false;
        if h0.is_finite() {
            q.push(h0.to_bits(), start as u32);
        }
        let rows = costs.forward_rows();
        let mut last = 0u64;
        while let Some((key, u)) = q.pop() {
            last = last.max(key);
            let u = u as usize;
            let label = &mut ws.labels[u];
            if label.stamp == settled {
                continue;
            }
            label.stamp = settled;
            let du = label.dist;
            if u == goal {
                found = true;
                break;
            }
            let (lo, hi) = (g.offsets[u] as usize, g.offsets[u + 1] as usize);
            for i in lo..hi {
                let v = g.out_heads[i] as usize;
                let dv = du + rows[i];
                let l = &mut ws.labels[v];
                let known = l.stamp == reached;
                if (known && dv < l.dist) || (!known && l.stamp != settled && dv < f64::INFINITY) {
                    let h = landmarks.bound(v, &t_from, &t_to);
                    if h == f64::INFINITY {
                        continue;
                    }
                    *l = Label {
                        dist: dv,
                        parent: g.out[i],
                        stamp: reached,
                    };
                    q.push((dv + h).to_bits().max(last), v as u32);
                }
            }
        }
        ws.heap = q;
        if !found {
            return Err(PlanError::NoRoute {
                from: start,
                to: goal,
            });
        }
        let mut edges = self.edges_back(ws, start, goal);
        edges.reverse();
        Ok(self.path_of(start, edges, |e| costs.cost(g, e)))
    }
}
