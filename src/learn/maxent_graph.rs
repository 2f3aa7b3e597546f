//! Maximum entropy IRL on road networks and other directed graphs (Ziebart, Maas, Bagnell &
//! Dey 2008, the PROCAB model): a distribution over the routes from an example's start to
//! its goal,
//!
//! ```text
//! P(ξ) = exp(−cost_θ(ξ)) / Z,   cost_θ(ξ) = Σ_{e∈ξ} c(e),   c(e) = θ·(1, φ(e))
//! ```
//!
//! over the routes that reach the goal (first arrival; the goal absorbs) within H edges. The
//! cost model is exactly that of the graph planner and the MMP learners (DESIGN §2b), so a
//! learned model plans with `mmp plan --graph` and is scored by `mmp eval` like any other.
//! Edges are deterministic moves, so maximum causal entropy and maximum entropy over routes
//! are the same model here.
//!
//! **Soft values**, with k = edges left: `V_0 = 0` at the goal and −∞ elsewhere,
//! `V_k(goal) = 0`, `V_k(u) = log Σ_{e=(u,v)} exp(−c(e) + V_{k−1}(v))`, `log Z = V_H(start)`;
//! the forward pass from the start gives the expected number of traversals of every edge and
//! so the expected features E[Σ_e (1, φ(e))]. The recursion, its memory checkpoints and the
//! learner (projected L-BFGS on the convex negative log-likelihood over the positive-cost
//! box) are those of grid MaxEnt ([`super::maxent_grid`]), with the same parameters
//! ([`GridMaxEntParams`]; the horizon counts edges).
//!
//! **Work is confined to the routes that fit the horizon**: a node x can lie on such a route
//! only if hops(start, x) + hops(x, goal) ≤ H (breadth-first hop counts, computed once per
//! example), so each example keeps the subgraph of those nodes and of the edges (u, v) with
//! hops(start, u) + 1 + hops(v, goal) ≤ H, numbered in breadth-first order from the start.
//! Layer k then visits only the nodes within H − k hops of the start. Cost per evaluation
//! and example: O(H · edges of that subgraph) exp/log operations (examples in parallel, the
//! nodes of one layer in parallel on large subgraphs).

use super::maxent_grid::{GridHorizon, GridMaxEntParams};
use super::soft_paths::{combine, layered, relative_change, SoftPathFit, NEGLIGIBLE_MASS};
use super::{dot, Bounds, GraphExample, GraphMap, LearnError, MarginExample};
use rayon::prelude::*;
use std::collections::VecDeque;
use std::sync::Arc;

/// Subgraphs with at least this many nodes compute each soft-value layer in parallel.
const PARALLEL_NODES: usize = 1 << 14;
const FAR: u32 = u32::MAX;

/// The outcome of a graph MaxEnt fit (θ = (bias, w)).
pub type GraphMaxEntFit = SoftPathFit;

/// The incoming edges of every node of one graph (compressed rows), for the hop counts to
/// the goal.
struct Incoming {
    offsets: Vec<u32>,
    edges: Vec<u32>,
}

impl Incoming {
    fn of(map: &GraphMap) -> Incoming {
        let g = map.graph();
        let n = g.n_nodes();
        let mut offsets = vec![0u32; n + 1];
        for e in 0..g.n_edges() {
            offsets[g.edge(e).1 + 1] += 1;
        }
        for v in 0..n {
            offsets[v + 1] += offsets[v];
        }
        let mut next = offsets[..n].to_vec();
        let mut edges = vec![0u32; g.n_edges()];
        for e in 0..g.n_edges() {
            let v = g.edge(e).1;
            edges[next[v] as usize] = e as u32;
            next[v] += 1;
        }
        Incoming { offsets, edges }
    }

    fn of_node(&self, v: usize) -> &[u32] {
        &self.edges[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }
}

/// Breadth-first hop counts from `source` up to `limit` hops, over the out-edges (`forward`)
/// or the in-edges (`absorbing` is reached but not left by the forward search).
fn hops(
    map: &GraphMap,
    incoming: &Incoming,
    source: usize,
    absorbing: usize,
    limit: usize,
    forward: bool,
) -> Vec<u32> {
    let g = map.graph();
    let mut dist = vec![FAR; g.n_nodes()];
    dist[source] = 0;
    let mut queue = VecDeque::from([source]);
    while let Some(u) = queue.pop_front() {
        let d = dist[u] as usize;
        if d == limit || (forward && u == absorbing) {
            continue;
        }
        let next = |e: u32| {
            let (a, b) = g.edge(e as usize);
            if forward {
                b
            } else {
                a
            }
        };
        let edges = if forward {
            g.out_edges(u)
        } else {
            incoming.of_node(u)
        };
        for &e in edges {
            let v = next(e);
            if dist[v] == FAR {
                dist[v] = d as u32 + 1;
                queue.push_back(v);
            }
        }
    }
    dist
}

/// One example's subgraph of the nodes and edges that lie on some route of at most H edges
/// from its start to its goal, nodes numbered by hops from the start (nondecreasing).
struct Subgraph {
    /// Hops from the start, per local node (nondecreasing).
    from_start: Vec<u32>,
    /// Hops to the goal, per local node.
    to_goal: Vec<u32>,
    /// Out-edges of each local node: `offsets[u]..offsets[u + 1]` index `heads` and `edges`.
    offsets: Vec<u32>,
    /// Local head of each local edge.
    heads: Vec<u32>,
    /// Global edge id of each local edge.
    edges: Vec<u32>,
    /// The local goal (the start is local node 0).
    goal: usize,
    /// Local nodes within t hops of the start: `within[t]` (t = 0..=H).
    within: Vec<usize>,
}

impl Subgraph {
    fn of(example: &GraphExample, incoming: &Incoming, h: usize) -> Subgraph {
        let map = example.map();
        let g = map.graph();
        let (start, goal) = (example.start(), example.goal());
        let hs = hops(map, incoming, start, goal, h, true);
        let hg = hops(map, incoming, goal, goal, h, false);
        let inside = |x: usize| hs[x] != FAR && hg[x] != FAR && (hs[x] + hg[x]) as usize <= h;
        let mut nodes: Vec<usize> = (0..g.n_nodes()).filter(|&x| inside(x)).collect();
        nodes.sort_by_key(|&x| (hs[x], x));
        let mut local = vec![FAR; g.n_nodes()];
        for (i, &x) in nodes.iter().enumerate() {
            local[x] = i as u32;
        }
        let mut offsets = vec![0u32];
        let (mut heads, mut edges) = (Vec::new(), Vec::new());
        for &u in &nodes {
            if u != goal {
                for &e in g.out_edges(u) {
                    let v = g.edge(e as usize).1;
                    if local[v] != FAR && (hs[u] + 1 + hg[v]) as usize <= h {
                        heads.push(local[v]);
                        edges.push(e);
                    }
                }
            }
            offsets.push(heads.len() as u32);
        }
        let from_start: Vec<u32> = nodes.iter().map(|&x| hs[x]).collect();
        let within = (0..=h)
            .map(|t| from_start.partition_point(|&d| d as usize <= t))
            .collect();
        Subgraph {
            to_goal: nodes.iter().map(|&x| hg[x]).collect(),
            from_start,
            offsets,
            heads,
            edges,
            goal: local[goal] as usize,
            within,
        }
    }

    fn n_nodes(&self) -> usize {
        self.from_start.len()
    }

    fn out(&self, u: usize) -> std::ops::Range<usize> {
        self.offsets[u] as usize..self.offsets[u + 1] as usize
    }
}

/// Soft planning result for one route example.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphSoftPlan {
    /// log Z = V_H(start).
    pub log_partition: f64,
    /// Expected traversals of every edge of the graph (0 off the example's subgraph).
    pub edge_flows: Vec<f64>,
}

/// V_k from V_{k−1} over the local nodes within `reach` hops of the start and `k` of the
/// goal; returns the layer and its largest relative change.
fn backward_layer(
    sub: &Subgraph,
    cost: &[f64],
    k: usize,
    reach: usize,
    prev: &[f64],
) -> (Vec<f64>, f64) {
    let mut next = prev.to_vec();
    let node = |u: usize| -> f64 {
        if u == sub.goal {
            return 0.0;
        }
        if sub.to_goal[u] as usize > k {
            return f64::NEG_INFINITY;
        }
        // log Σ exp(V_{k−1}(v) − c(e)) over the out-edges, stable: the largest term first;
        // terms below e^-40 of it cannot change the sum of a few
        let term = |i: usize| prev[sub.heads[i] as usize] - cost[i];
        let m = sub.out(u).map(term).fold(f64::NEG_INFINITY, f64::max);
        if m == f64::NEG_INFINITY {
            return m;
        }
        let sum: f64 = sub
            .out(u)
            .map(term)
            .filter(|v| v - m > -40.0)
            .map(|v| (v - m).exp())
            .sum();
        m + sum.ln()
    };
    let count = sub.within[reach];
    let run = |(offset, out): (usize, &mut [f64])| -> f64 {
        let mut change: f64 = 0.0;
        for (i, slot) in out.iter_mut().enumerate() {
            let u = offset + i;
            let v = node(u);
            change = change.max(relative_change(v, prev[u]));
            *slot = v;
        }
        change
    };
    let change = if count >= PARALLEL_NODES {
        next[..count]
            .par_chunks_mut(4096)
            .enumerate()
            .map(|(c, out)| run((c * 4096, out)))
            .reduce(|| 0.0, f64::max)
    } else {
        run((0, &mut next[..count]))
    };
    (next, change)
}

/// Soft planning on one example's subgraph with local edge costs `cost`, horizon `h`;
/// returns log Z and the expected traversals of each local edge.
fn soft_plan_local(
    sub: &Subgraph,
    cost: &[f64],
    h: usize,
    memory_budget: usize,
) -> Result<(f64, Vec<f64>), String> {
    let n = sub.n_nodes();
    let layer = |k: usize, prev: &[f64]| backward_layer(sub, cost, k, h - k, prev);
    let mut next = vec![0.0; n]; // zero between steps
    let mut flows = vec![0.0; cost.len()];
    let step = |vk: &[f64], vkm: &[f64], t: usize, rho: &mut Vec<f64>| {
        let count = sub.within[t.min(h)];
        for x in 0..count {
            let mass = rho[x];
            if mass <= NEGLIGIBLE_MASS || x == sub.goal {
                continue;
            }
            for i in sub.out(x) {
                let y = sub.heads[i] as usize;
                let p = (vkm[y] - cost[i] - vk[x]).exp();
                if p > 0.0 {
                    let f = mass * p;
                    next[y] += f;
                    flows[i] += f;
                }
            }
        }
        next[sub.goal] = 0.0; // absorbed
        rho[..count].fill(0.0);
        std::mem::swap(rho, &mut next);
    };
    let log_partition = layered(n, (0, sub.goal), h, memory_budget, layer, step)?;
    Ok((log_partition, flows))
}

/// An example prepared for soft planning.
struct Prepared<'a> {
    example: &'a GraphExample,
    sub: Subgraph,
    horizon: usize,
    /// Cost-form expert features ψ(ξ) = Σ_{e∈ξ} (1, φ(e)).
    expert: Vec<f64>,
}

fn prepare(
    examples: &[GraphExample],
    horizon: GridHorizon,
) -> Result<Vec<Prepared<'_>>, LearnError> {
    // one table of incoming edges per distinct graph
    let mut tables: Vec<(Arc<GraphMap>, Arc<Incoming>)> = Vec::new();
    let mut incoming_of = |e: &GraphExample| -> Arc<Incoming> {
        if let Some((_, t)) = tables.iter().find(|(m, _)| Arc::ptr_eq(m, e.shared_map())) {
            return t.clone();
        }
        let t = Arc::new(Incoming::of(e.map()));
        tables.push((e.shared_map().clone(), t.clone()));
        t
    };
    let jobs: Vec<(usize, Arc<Incoming>)> = examples
        .iter()
        .enumerate()
        .map(|(i, e)| {
            Ok((
                horizon.steps(e.route().len(), i, "the route", "edges")?,
                incoming_of(e),
            ))
        })
        .collect::<Result<_, LearnError>>()?;
    Ok(examples
        .par_iter()
        .zip(jobs)
        .map(|(e, (h, incoming))| Prepared {
            example: e,
            sub: Subgraph::of(e, &incoming, h),
            horizon: h,
            expert: e.expert_feature_counts().iter().map(|v| -v).collect(),
        })
        .collect())
}

/// The local edge costs of a prepared example at θ (an error names a non-positive one).
fn local_costs(p: &Prepared, theta: &[f64], example: usize) -> Result<Vec<f64>, LearnError> {
    let map = p.example.map();
    let cost: Vec<f64> = p
        .sub
        .edges
        .iter()
        .map(|&e| map.edge_cost(theta, e as usize))
        .collect();
    if let Some(i) = cost.iter().position(|c| c.is_nan() || *c <= 0.0) {
        return Err(LearnError::Example {
            example,
            message: format!(
                "edge {} has cost {}: MaxEnt on graphs needs positive costs",
                p.sub.edges[i], cost[i]
            ),
        });
    }
    Ok(cost)
}

/// Expected cost-form features Σ_e flow(e)·(1, φ(e)) over the local edges.
fn expected_features(p: &Prepared, flows: &[f64]) -> Vec<f64> {
    let map = p.example.map();
    let mut out = vec![0.0; map.dim() + 1];
    for (&e, &w) in p.sub.edges.iter().zip(flows) {
        if w != 0.0 {
            out[0] += w;
            for (o, f) in out[1..].iter_mut().zip(map.edge_features(e as usize)) {
                *o += w * f;
            }
        }
    }
    out
}

fn plan_prepared(
    p: &Prepared,
    theta: &[f64],
    budget: usize,
    example: usize,
) -> Result<(f64, Vec<f64>), LearnError> {
    let cost = local_costs(p, theta, example)?;
    soft_plan_local(&p.sub, &cost, p.horizon, budget)
        .map_err(|message| LearnError::Example { example, message })
}

fn objective(
    prepared: &[Prepared],
    theta: &[f64],
    lambda: f64,
    budget: usize,
) -> Result<(f64, Vec<f64>), LearnError> {
    type PerExample = (f64, Vec<f64>, f64);
    let per: Vec<Result<PerExample, LearnError>> = prepared
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let (log_partition, flows) = plan_prepared(p, theta, budget, i)?;
            let nll = dot(theta, &p.expert) + log_partition;
            Ok((nll, expected_features(p, &flows), p.example.weight()))
        })
        .collect();
    combine(
        theta,
        lambda,
        per.into_iter()
            .zip(prepared)
            .map(|(r, p)| r.map(|v| (v, &p.expert[..]))),
    )
}

/// Soft planning for one route example at θ with a horizon of `horizon` edges, keeping at
/// most `memory_budget` bytes of soft values (public for tests and diagnostics).
pub fn soft_plan(
    example: &GraphExample,
    theta: &[f64],
    horizon: usize,
    memory_budget: usize,
) -> Result<GraphSoftPlan, LearnError> {
    let prepared = prepare(std::slice::from_ref(example), GridHorizon::Steps(horizon))?;
    let p = &prepared[0];
    let (log_partition, flows) = plan_prepared(p, theta, memory_budget, 0)?;
    let mut edge_flows = vec![0.0; example.map().graph().n_edges()];
    for (&e, f) in p.sub.edges.iter().zip(flows) {
        edge_flows[e as usize] += f;
    }
    Ok(GraphSoftPlan {
        log_partition,
        edge_flows,
    })
}

/// The NLL objective and its gradient at θ (cost form; public for tests).
pub fn objective_at(
    examples: &[GraphExample],
    theta: &[f64],
    lambda: f64,
    horizon: GridHorizon,
) -> Result<(f64, Vec<f64>), LearnError> {
    objective(&prepare(examples, horizon)?, theta, lambda, usize::MAX)
}

impl GridMaxEntParams {
    /// MaxEnt on route examples: minimises J over `bounds` (normally the positivity box with
    /// margin ε) from the point of the box nearest to (1, 0, …, 0), reporting every projected
    /// L-BFGS iteration to `observer` (which may stop it; the fit then returns the latest
    /// iterate). The horizon counts edges.
    pub fn fit_graph_observed(
        &self,
        examples: &[GraphExample],
        bounds: &Bounds,
        observer: &mut dyn super::Observer,
    ) -> Result<GraphMaxEntFit, LearnError> {
        let dim = examples.first().map(|e| e.dim());
        self.fit_prepared(
            dim,
            examples.len(),
            bounds,
            || prepare(examples, self.horizon),
            |prepared, theta| objective(prepared, theta, self.lambda, self.memory_budget),
            observer,
        )
    }
}
