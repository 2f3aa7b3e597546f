//! Value iteration for stochastic MDPs (discounted, or undiscounted with absorbing terminals).

use super::{check_reward, visitation, Plan, PlanError, Planner, Policy, VisitationOptions};
use crate::mdp::Mdp;
use rayon::prelude::*;

/// Jacobi value iteration `V ← max_a r(x,a) + γ Σ_x' p(x'|x,a) V(x')`.
///
/// Stopping: with γ < 1 it stops once the sup-norm change δ of one sweep satisfies
/// δ ≤ ε(1 − γ)/(2γ); the greedy policy is then ε-optimal (Williams & Baird 1993) and the
/// reported bound is 2γδ/(1 − γ) ≤ ε. With γ = 1 (absorbing terminals) it stops once δ ≤ ε·(1−γ̃)
/// with γ̃ = 0 (i.e. δ ≤ ε/2) and reports no bound, since none holds in general.
///
/// Sweeps are Jacobi (each reads only the previous sweep), so the result does not depend on
/// the number of threads; states are split across rayon threads once the MDP has at least
/// `parallel_min_states` states.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueIteration {
    /// Target suboptimality ε of the greedy policy, in reward units.
    pub tolerance: f64,
    /// Sweep budget; exceeding it is [`PlanError::NotConverged`].
    pub max_sweeps: usize,
    /// Parallelise sweeps from this many states on.
    pub parallel_min_states: usize,
    /// Options for the visitation solve that follows.
    pub visitation: VisitationOptions,
}

impl Default for ValueIteration {
    fn default() -> Self {
        ValueIteration {
            tolerance: 1e-9,
            max_sweeps: 1_000_000,
            parallel_min_states: 16_384,
            visitation: VisitationOptions::default(),
        }
    }
}

/// One Bellman backup of state `x`. Walks the CSR arrays directly; `sweep` has checked that
/// `v` has one entry per state, and the builder guarantees every successor index is a state.
#[inline]
fn backup(mdp: &Mdp, reward: &[f64], v: &[f64], x: usize) -> f64 {
    let (lo, hi) = (mdp.state_ptr[x], mdp.state_ptr[x + 1]);
    if lo == hi {
        return 0.0; // terminal
    }
    let g = mdp.discount;
    let mut best = f64::NEG_INFINITY;
    let mut k = mdp.sa_ptr[lo];
    for (sa, &r) in reward.iter().enumerate().take(hi).skip(lo) {
        let end = mdp.sa_ptr[sa + 1];
        let mut e = 0.0;
        while k < end {
            // SAFETY: k < sa_ptr[n_rows] = succ.len() = prob.len(), and succ[k] < n_states
            // = v.len() (MdpBuilder invariant, v's length asserted by `sweep`).
            unsafe {
                e += *mdp.prob.get_unchecked(k)
                    * *v.get_unchecked(*mdp.succ.get_unchecked(k) as usize);
            }
            k += 1;
        }
        let q = r + g * e;
        if q > best {
            best = q;
        }
    }
    best
}

impl ValueIteration {
    /// One Jacobi sweep from `v` into `out`; returns the sup-norm change.
    ///
    /// # Panics
    /// If `v` or `out` does not have one entry per state or `reward` one per row.
    pub fn sweep(&self, mdp: &Mdp, reward: &[f64], v: &[f64], out: &mut [f64]) -> f64 {
        assert!(
            v.len() == mdp.n_states && out.len() == mdp.n_states && reward.len() == mdp.n_rows()
        );
        const CHUNK: usize = 4096;
        if mdp.n_states >= self.parallel_min_states && rayon::current_num_threads() > 1 {
            out.par_chunks_mut(CHUNK)
                .enumerate()
                .map(|(c, chunk)| {
                    let mut d: f64 = 0.0;
                    for (k, o) in chunk.iter_mut().enumerate() {
                        let x = c * CHUNK + k;
                        *o = backup(mdp, reward, v, x);
                        d = d.max((*o - v[x]).abs());
                    }
                    d
                })
                .reduce(|| 0.0, f64::max)
        } else {
            let mut d: f64 = 0.0;
            for (x, o) in out.iter_mut().enumerate() {
                *o = backup(mdp, reward, v, x);
                d = d.max((*o - v[x]).abs());
            }
            d
        }
    }

    /// Optimal values only; returns (values, last change δ, sweeps).
    pub fn values(&self, mdp: &Mdp, reward: &[f64]) -> Result<(Vec<f64>, f64, usize), PlanError> {
        check_reward(mdp, reward)?;
        let g = mdp.discount;
        let threshold = if g < 1.0 {
            self.tolerance * (1.0 - g) / (2.0 * g)
        } else {
            self.tolerance / 2.0
        };
        let mut v = vec![0.0; mdp.n_states];
        let mut next = vec![0.0; mdp.n_states];
        let mut delta = f64::INFINITY;
        for sweep in 1..=self.max_sweeps {
            delta = self.sweep(mdp, reward, &v, &mut next);
            std::mem::swap(&mut v, &mut next);
            if !delta.is_finite() {
                break;
            }
            if delta <= threshold {
                return Ok((v, delta, sweep));
            }
        }
        Err(PlanError::NotConverged {
            sweeps: self.max_sweeps,
            residual: delta,
        })
    }
}

/// The greedy policy with respect to `v`: the first row attaining the maximum Q-value.
pub(crate) fn greedy(mdp: &Mdp, reward: &[f64], v: &[f64]) -> Vec<Option<usize>> {
    (0..mdp.n_states)
        .map(|x| {
            let mut best = None;
            let mut bq = f64::NEG_INFINITY;
            for sa in mdp.rows(x) {
                let q = reward[sa] + mdp.discount * mdp.expect(sa, v);
                if q > bq {
                    bq = q;
                    best = Some(sa);
                }
            }
            best
        })
        .collect()
}

impl Planner for ValueIteration {
    fn plan(&self, mdp: &Mdp, reward: &[f64]) -> Result<Plan, PlanError> {
        let (values, delta, _) = self.values(mdp, reward)?;
        let policy = greedy(mdp, reward, &values);
        let mu = visitation(
            mdp,
            &Policy::Deterministic(policy.clone()),
            &self.visitation,
        )?;
        let objective = reward.iter().zip(&mu).map(|(r, m)| r * m).sum();
        let g = mdp.discount;
        let bound = (g < 1.0).then(|| 2.0 * g * delta / (1.0 - g));
        Ok(Plan {
            values,
            policy,
            visitation: mu,
            objective,
            suboptimality_bound: bound,
        })
    }
}
