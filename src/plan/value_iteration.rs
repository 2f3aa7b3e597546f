//! Value iteration for stochastic MDPs (discounted, or undiscounted with absorbing terminals).

use super::{check_reward, visitation, Plan, PlanError, Planner, Policy, VisitationOptions};
use crate::mdp::Mdp;
use rayon::prelude::*;

/// Value iteration `V ← max_a r(x,a) + γ Σ_x' p(x'|x,a) V(x')`.
///
/// Stopping: with γ < 1 it stops once the sup-norm change δ of one sweep satisfies
/// δ ≤ ε(1 − γ)/(2γ); the greedy policy is then ε-optimal (Williams & Baird 1993) and the
/// reported bound is 2γδ/(1 − γ) ≤ ε. With γ = 1 (absorbing terminals) it stops once δ ≤ ε·(1−γ̃)
/// with γ̃ = 0 (i.e. δ ≤ ε/2) and reports no bound, since none holds in general.
///
/// With γ < 1 the default is modified policy iteration (see `evaluation_sweeps`): Bellman
/// sweeps that fix the greedy policy, each followed by cheaper policy-evaluation sweeps; the
/// stopping test is always the Bellman residual of a full Jacobi sweep, so the guarantee is
/// the same as plain value iteration's. Bellman sweeps are Jacobi (each reads only the
/// previous sweep) and evaluation sweeps are block Gauss–Seidel over fixed blocks of 4096
/// states, so the result does not depend on the number of threads; states are split across
/// rayon threads once the MDP has at least `parallel_min_states` states.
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
    /// Modified policy iteration: after 16 plain sweeps, each Bellman sweep (which also fixes
    /// the greedy policy π) is followed by this many policy-evaluation sweeps
    /// `V ← r_π + γ P_π V` (block Gauss–Seidel; one row per state, so ≈ 1/|A| of a Bellman
    /// sweep each). 0: plain value iteration.
    /// Used when γ < 1, starting from V₀ = min(0, min r)/(1 − γ) (so that T V₀ ≥ V₀ and the
    /// iterates rise monotonically to V*, Puterman 1994 §6.5); the stopping test is the same
    /// Bellman-residual test.
    pub evaluation_sweeps: usize,
}

impl Default for ValueIteration {
    fn default() -> Self {
        ValueIteration {
            tolerance: 1e-9,
            max_sweeps: 1_000_000,
            parallel_min_states: 16_384,
            visitation: VisitationOptions::default(),
            evaluation_sweeps: 8,
        }
    }
}

/// Σ_k prob[k]·v[succ[k]] over the transitions `k` of one state-action row. Walks the CSR
/// arrays without bounds checks: the sweeps check that `v` has one entry per state, and the
/// builder guarantees every successor index is a state.
#[inline(always)]
fn expectation(mdp: &Mdp, v: &[f64], transitions: std::ops::Range<usize>) -> f64 {
    let mut e = 0.0;
    for k in transitions {
        // SAFETY: k < sa_ptr[n_rows] = succ.len() = prob.len(), and succ[k] < n_states
        // = v.len() (MdpBuilder invariant; v's length asserted by the sweeps).
        unsafe {
            e += *mdp.prob.get_unchecked(k) * *v.get_unchecked(*mdp.succ.get_unchecked(k) as usize);
        }
    }
    e
}

/// One Bellman backup of state `x` (0 for a terminal).
#[inline]
fn backup(mdp: &Mdp, reward: &[f64], v: &[f64], x: usize) -> f64 {
    let (lo, hi) = (mdp.state_ptr[x], mdp.state_ptr[x + 1]);
    if lo == hi {
        return 0.0; // terminal
    }
    let mut best = f64::NEG_INFINITY;
    for (sa, &r) in reward.iter().enumerate().take(hi).skip(lo) {
        let q = r + mdp.discount * expectation(mdp, v, mdp.sa_ptr[sa]..mdp.sa_ptr[sa + 1]);
        if q > best {
            best = q;
        }
    }
    best
}

/// [`backup`] and the first row attaining the maximum (`u32::MAX` for a terminal).
#[inline]
fn backup_argmax(mdp: &Mdp, reward: &[f64], v: &[f64], x: usize) -> (f64, u32) {
    let (lo, hi) = (mdp.state_ptr[x], mdp.state_ptr[x + 1]);
    if lo == hi {
        return (0.0, u32::MAX); // terminal
    }
    let mut best = f64::NEG_INFINITY;
    let mut arg = lo as u32;
    for (sa, &r) in reward.iter().enumerate().take(hi).skip(lo) {
        let q = r + mdp.discount * expectation(mdp, v, mdp.sa_ptr[sa]..mdp.sa_ptr[sa + 1]);
        if q > best {
            best = q;
            arg = sa as u32;
        }
    }
    (best, arg)
}

/// One policy-evaluation backup `r(x,π(x)) + γ Σ p V` of the single row `sa` (`u32::MAX`:
/// terminal), block Gauss–Seidel: successors inside the block `[lo, lo + local.len())` read
/// the block's in-place values `local`, all others the previous sweep's `v`.
#[inline]
fn evaluate_local(mdp: &Mdp, reward: &[f64], v: &[f64], local: &[f64], lo: usize, sa: u32) -> f64 {
    if sa == u32::MAX {
        return 0.0;
    }
    let sa = sa as usize;
    let n = local.len();
    let mut e = 0.0;
    for k in mdp.sa_ptr[sa]..mdp.sa_ptr[sa + 1] {
        // SAFETY: as in `backup`; the local index is checked against `n`.
        unsafe {
            let y = *mdp.succ.get_unchecked(k) as usize;
            let i = y.wrapping_sub(lo);
            let vy = if i < n {
                *local.get_unchecked(i)
            } else {
                *v.get_unchecked(y)
            };
            e += *mdp.prob.get_unchecked(k) * vy;
        }
    }
    reward[sa] + mdp.discount * e
}

/// Modified policy iteration starts with this many plain Bellman sweeps: an MDP of short
/// horizon (acyclic with depth < 16, like a time-unrolled one) is solved exactly by them,
/// where policy-evaluation rounds would only add sweeps (measured: 2× slower on the
/// 8-step unrolled objectworld MDP without them). From the pessimistic start the iterates
/// rise monotonically either way.
const PLAIN_SWEEPS_FIRST: usize = 16;

/// States per block of the block Gauss–Seidel evaluation sweeps and per parallel task.
const BLOCK: usize = 4096;

impl ValueIteration {
    /// A Jacobi sweep that also records the greedy row of every state in `policy`; returns
    /// the sup-norm change (the Bellman residual ‖TV − V‖∞).
    fn sweep_greedy(
        &self,
        mdp: &Mdp,
        reward: &[f64],
        v: &[f64],
        out: &mut [f64],
        policy: &mut [u32],
    ) -> f64 {
        let run = |c: usize, (o, p): (&mut [f64], &mut [u32])| -> f64 {
            let mut d: f64 = 0.0;
            for (k, (ov, pv)) in o.iter_mut().zip(p.iter_mut()).enumerate() {
                let x = c * BLOCK + k;
                (*ov, *pv) = backup_argmax(mdp, reward, v, x);
                d = d.max((*ov - v[x]).abs());
            }
            d
        };
        if mdp.n_states >= self.parallel_min_states && rayon::current_num_threads() > 1 {
            out.par_chunks_mut(BLOCK)
                .zip(policy.par_chunks_mut(BLOCK))
                .enumerate()
                .map(|(c, ch)| run(c, ch))
                .reduce(|| 0.0, f64::max)
        } else {
            out.chunks_mut(BLOCK)
                .zip(policy.chunks_mut(BLOCK))
                .enumerate()
                .map(|(c, ch)| run(c, ch))
                .fold(0.0, f64::max)
        }
    }

    /// One block Gauss–Seidel policy-evaluation sweep `V ← r_π + γ P_π V` (one row per
    /// state, so about 1/|A| of a Bellman sweep's work), in place in `v`; blocks read each
    /// other's values from `scratch` (a copy of `v` from before the sweep).
    fn sweep_evaluate(
        &self,
        mdp: &Mdp,
        reward: &[f64],
        policy: &[u32],
        v: &mut [f64],
        scratch: &mut [f64],
    ) {
        scratch.copy_from_slice(v);
        let old: &[f64] = scratch;
        let run = |c: usize, chunk: &mut [f64]| {
            let lo = c * BLOCK;
            for k in 0..chunk.len() {
                chunk[k] = evaluate_local(mdp, reward, old, chunk, lo, policy[lo + k]);
            }
        };
        if mdp.n_states >= self.parallel_min_states && rayon::current_num_threads() > 1 {
            v.par_chunks_mut(BLOCK)
                .enumerate()
                .for_each(|(c, ch)| run(c, ch));
        } else {
            v.chunks_mut(BLOCK)
                .enumerate()
                .for_each(|(c, ch)| run(c, ch));
        }
    }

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
        if g < 1.0 && self.evaluation_sweeps > 0 {
            return self.modified_policy_iteration(mdp, reward, threshold);
        }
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

impl ValueIteration {
    fn modified_policy_iteration(
        &self,
        mdp: &Mdp,
        reward: &[f64],
        threshold: f64,
    ) -> Result<(Vec<f64>, f64, usize), PlanError> {
        let g = mdp.discount;
        let low = reward.iter().copied().fold(0.0, f64::min) / (1.0 - g);
        let mut v: Vec<f64> = (0..mdp.n_states)
            .map(|x| if mdp.is_terminal(x) { 0.0 } else { low })
            .collect();
        let mut next = vec![0.0; mdp.n_states];
        let mut policy = vec![u32::MAX; mdp.n_states];
        let mut delta = f64::INFINITY;
        let mut sweeps = 0;
        while sweeps < self.max_sweeps {
            sweeps += 1;
            delta = self.sweep_greedy(mdp, reward, &v, &mut next, &mut policy);
            std::mem::swap(&mut v, &mut next);
            if !delta.is_finite() {
                break;
            }
            if delta <= threshold {
                return Ok((v, delta, sweeps));
            }
            if sweeps < PLAIN_SWEEPS_FIRST {
                continue; // plain value iteration first: short horizons finish here
            }
            for _ in 0..self.evaluation_sweeps.min(self.max_sweeps - sweeps) {
                sweeps += 1;
                self.sweep_evaluate(mdp, reward, &policy, &mut v, &mut next);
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
