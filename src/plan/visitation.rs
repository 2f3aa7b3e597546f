//! Visitation frequencies: the solution μ of the Bellman-flow equations for a fixed policy,
//! μ(x,a) = π(a|x) ρ(x) with ρ(x') = s(x') + γ Σ_{x,a} p(x'|x,a) μ(x,a) for non-terminal x'.

use super::PlanError;
use crate::mdp::Mdp;

/// A policy over the state-action rows of an MDP.
#[derive(Debug, Clone, PartialEq)]
pub enum Policy {
    /// The chosen row per state (`None` at terminals).
    Deterministic(Vec<Option<usize>>),
    /// π(a|x) per state-action row; each non-terminal state's rows sum to 1.
    Stochastic(Vec<f64>),
}

/// Stopping rule of the fixed-point iteration ρ ← s + γ P_πᵀ ρ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VisitationOptions {
    /// Stop when the L1 change of ρ in one iteration is at most this (the mass is 1/(1−γ)
    /// at most, or the expected path length when γ = 1).
    pub tolerance: f64,
    /// Iteration budget; exceeding it is [`PlanError::VisitationNotConverged`].
    pub max_iterations: usize,
}

impl Default for VisitationOptions {
    fn default() -> Self {
        VisitationOptions {
            tolerance: 1e-13,
            max_iterations: 10_000_000,
        }
    }
}

/// Computes μ for `policy` from the MDP's start distribution.
///
/// Deterministic policies on undiscounted MDPs whose policy graph is acyclic are solved
/// exactly in one topological pass; everything else iterates ρ_{k+1} = s + γ P_πᵀ ρ_k
/// (pushing mass along stored transitions in a fixed order, so it is deterministic) until
/// the L1 change falls below the tolerance. With γ < 1 the remaining error is at most
/// tolerance·γ/(1−γ) in L1.
pub fn visitation(
    mdp: &Mdp,
    policy: &Policy,
    opts: &VisitationOptions,
) -> Result<Vec<f64>, PlanError> {
    let n = mdp.n_states();
    if let Policy::Deterministic(p) = policy {
        if let Some(order) = topological_order(mdp, p) {
            return Ok(exact_acyclic(mdp, p, &order));
        }
    }
    let g = mdp.discount();
    let mut rho = mdp.start().to_vec();
    let mut next = vec![0.0; n];
    let mut residual = f64::INFINITY;
    for _ in 0..opts.max_iterations {
        next.copy_from_slice(mdp.start());
        for x in 0..n {
            let mass = rho[x];
            if mass == 0.0 || mdp.is_terminal(x) {
                continue;
            }
            match policy {
                Policy::Deterministic(p) => {
                    if let Some(sa) = p[x] {
                        push(mdp, sa, g * mass, &mut next);
                    }
                }
                Policy::Stochastic(pi) => {
                    for sa in mdp.rows(x) {
                        if pi[sa] != 0.0 {
                            push(mdp, sa, g * mass * pi[sa], &mut next);
                        }
                    }
                }
            }
        }
        for (x, v) in next.iter_mut().enumerate() {
            if mdp.is_terminal(x) {
                *v = 0.0;
            }
        }
        residual = rho.iter().zip(&next).map(|(a, b)| (a - b).abs()).sum();
        std::mem::swap(&mut rho, &mut next);
        if !residual.is_finite() {
            break;
        }
        if residual <= opts.tolerance {
            return Ok(to_rows(mdp, policy, &rho));
        }
    }
    Err(PlanError::VisitationNotConverged {
        iterations: opts.max_iterations,
        residual,
    })
}

#[inline]
fn push(mdp: &Mdp, sa: usize, mass: f64, next: &mut [f64]) {
    let (s, p) = mdp.succ_slices(sa);
    for (&y, &q) in s.iter().zip(p) {
        next[y as usize] += mass * q;
    }
}

fn to_rows(mdp: &Mdp, policy: &Policy, rho: &[f64]) -> Vec<f64> {
    let mut mu = vec![0.0; mdp.n_rows()];
    for x in 0..mdp.n_states() {
        if mdp.is_terminal(x) {
            continue;
        }
        match policy {
            Policy::Deterministic(p) => {
                if let Some(sa) = p[x] {
                    mu[sa] = rho[x];
                }
            }
            Policy::Stochastic(pi) => {
                for sa in mdp.rows(x) {
                    mu[sa] = rho[x] * pi[sa];
                }
            }
        }
    }
    mu
}

/// Kahn's algorithm on the policy graph restricted to states reachable from the start;
/// `None` if it has a cycle (then the iterative solve is used).
fn topological_order(mdp: &Mdp, policy: &[Option<usize>]) -> Option<Vec<usize>> {
    let n = mdp.n_states();
    // reachable set from start
    let mut reach = vec![false; n];
    let mut stack: Vec<usize> = (0..n).filter(|&x| mdp.start()[x] > 0.0).collect();
    for &x in &stack {
        reach[x] = true;
    }
    while let Some(x) = stack.pop() {
        if let Some(sa) = policy[x] {
            for (y, _) in mdp.successors(sa) {
                if !reach[y] {
                    reach[y] = true;
                    stack.push(y);
                }
            }
        }
    }
    let mut indeg = vec![0u32; n];
    for x in (0..n).filter(|&x| reach[x]) {
        if let Some(sa) = policy[x] {
            for (y, _) in mdp.successors(sa) {
                indeg[y] += 1;
            }
        }
    }
    let mut queue: Vec<usize> = (0..n).filter(|&x| reach[x] && indeg[x] == 0).collect();
    let mut order = Vec::with_capacity(queue.len());
    while let Some(x) = queue.pop() {
        order.push(x);
        if let Some(sa) = policy[x] {
            for (y, _) in mdp.successors(sa) {
                indeg[y] -= 1;
                if indeg[y] == 0 {
                    queue.push(y);
                }
            }
        }
    }
    let n_reach = reach.iter().filter(|&&r| r).count();
    (order.len() == n_reach).then_some(order)
}

fn exact_acyclic(mdp: &Mdp, policy: &[Option<usize>], order: &[usize]) -> Vec<f64> {
    let g = mdp.discount();
    let mut rho = mdp.start().to_vec();
    let mut mu = vec![0.0; mdp.n_rows()];
    for &x in order {
        if mdp.is_terminal(x) {
            continue;
        }
        if let Some(sa) = policy[x] {
            mu[sa] = rho[x];
            let m = g * rho[x];
            let (s, p) = mdp.succ_slices(sa);
            for (&y, &q) in s.iter().zip(p) {
                rho[y as usize] += m * q;
            }
        }
    }
    mu
}
