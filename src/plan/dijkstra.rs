//! Dijkstra and A* on deterministic, undiscounted MDPs with positive costs (cost = −reward).

use super::{check_reward, Plan, PlanError, Planner};
use crate::mdp::Mdp;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Exact planner for deterministic MDPs with γ = 1 and every reward < 0: a backward Dijkstra
/// from all terminals computes the cost-to-go d(x) = min_a [−r(x,a) + d(next(x,a))], so
/// V*(x) = −d(x). Visitation is exact (one pass in decreasing d, a topological order since
/// every cost is positive). Zero or positive rewards are [`PlanError::NonPositiveCost`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DeterministicPlanner;

/// Checks the preconditions and returns the single successor of every row.
fn successor_table(mdp: &Mdp, reward: &[f64]) -> Result<Vec<u32>, PlanError> {
    check_reward(mdp, reward)?;
    if mdp.discount() != 1.0 {
        return Err(PlanError::Discounted(mdp.discount()));
    }
    let mut next = Vec::with_capacity(mdp.n_rows());
    for x in 0..mdp.n_states() {
        for sa in mdp.rows(x) {
            let (s, _) = mdp.succ_slices(sa);
            if s.len() != 1 {
                return Err(PlanError::NotDeterministic {
                    state: x,
                    action: mdp.action_of_row(sa),
                    successors: s.len(),
                });
            }
            if reward[sa] >= 0.0 {
                return Err(PlanError::NonPositiveCost {
                    state: x,
                    action: mdp.action_of_row(sa),
                    cost: -reward[sa],
                });
            }
            next.push(s[0]);
        }
    }
    Ok(next)
}

impl Planner for DeterministicPlanner {
    fn plan(&self, mdp: &Mdp, reward: &[f64]) -> Result<Plan, PlanError> {
        let next = successor_table(mdp, reward)?;
        let n = mdp.n_states();
        // reverse edges: for each state y, the rows sa with next(sa) = y
        let mut ptr = vec![0usize; n + 1];
        for &y in &next {
            ptr[y as usize + 1] += 1;
        }
        for i in 0..n {
            ptr[i + 1] += ptr[i];
        }
        let mut fill = ptr.clone();
        let mut rows_into = vec![0u32; next.len()];
        let mut owner = vec![0u32; next.len()];
        for x in 0..n {
            for sa in mdp.rows(x) {
                let y = next[sa] as usize;
                rows_into[fill[y]] = sa as u32;
                owner[sa] = x as u32;
                fill[y] += 1;
            }
        }
        let mut dist = vec![f64::INFINITY; n];
        let mut choice: Vec<Option<usize>> = vec![None; n];
        let mut done = vec![false; n];
        let mut heap = BinaryHeap::new();
        for x in (0..n).filter(|&x| mdp.is_terminal(x)) {
            dist[x] = 0.0;
            heap.push(Reverse((0u64, x as u32)));
        }
        let mut order = Vec::with_capacity(n);
        while let Some(Reverse((_, y))) = heap.pop() {
            let y = y as usize;
            if done[y] {
                continue;
            }
            done[y] = true;
            order.push(y);
            for &sa in &rows_into[ptr[y]..ptr[y + 1]] {
                let sa = sa as usize;
                let x = owner[sa] as usize;
                if done[x] {
                    continue;
                }
                let d = dist[y] - reward[sa];
                let better = d < dist[x] || (d == dist[x] && choice[x].is_some_and(|c| sa < c));
                if better {
                    dist[x] = d;
                    choice[x] = Some(sa);
                    heap.push(Reverse((d.to_bits(), x as u32)));
                }
            }
        }
        if let Some(state) = (0..n).find(|&x| !dist[x].is_finite()) {
            return Err(PlanError::Unreachable { state });
        }
        // visitation: states in decreasing cost-to-go are a topological order
        let mut rho = mdp.start().to_vec();
        let mut mu = vec![0.0; mdp.n_rows()];
        for &x in order.iter().rev() {
            if let Some(sa) = choice[x] {
                mu[sa] = rho[x];
                rho[next[sa] as usize] += rho[x];
            }
        }
        let objective = reward.iter().zip(&mu).map(|(r, m)| r * m).sum();
        Ok(Plan {
            values: dist.iter().map(|d| -d).collect(),
            policy: choice,
            visitation: mu,
            objective,
            suboptimality_bound: Some(0.0),
        })
    }
}

/// A* from `start` to the nearest terminal on a deterministic, undiscounted MDP with positive
/// costs; `heuristic(x)` must never overestimate the remaining cost (admissible) for the
/// result to be optimal. Returns the visited states (start … terminal) and the path cost.
pub fn astar(
    mdp: &Mdp,
    reward: &[f64],
    start: usize,
    heuristic: impl Fn(usize) -> f64,
) -> Result<(Vec<usize>, f64), PlanError> {
    let next = successor_table(mdp, reward)?;
    let n = mdp.n_states();
    if start >= n {
        return Err(PlanError::Unreachable { state: start });
    }
    let mut g = vec![f64::INFINITY; n];
    let mut parent = vec![u32::MAX; n];
    let mut closed = vec![false; n];
    g[start] = 0.0;
    let mut heap = BinaryHeap::new();
    heap.push(Reverse((heuristic(start).max(0.0).to_bits(), start as u32)));
    while let Some(Reverse((_, x))) = heap.pop() {
        let x = x as usize;
        if closed[x] {
            continue;
        }
        closed[x] = true;
        if mdp.is_terminal(x) {
            let mut path = vec![x];
            let mut c = x;
            while parent[c] != u32::MAX {
                c = parent[c] as usize;
                path.push(c);
            }
            path.reverse();
            return Ok((path, g[x]));
        }
        for sa in mdp.rows(x) {
            let y = next[sa] as usize;
            let d = g[x] - reward[sa];
            if d < g[y] {
                g[y] = d;
                parent[y] = x as u32;
                heap.push(Reverse(((d + heuristic(y).max(0.0)).to_bits(), y as u32)));
            }
        }
    }
    Err(PlanError::Unreachable { state: start })
}
