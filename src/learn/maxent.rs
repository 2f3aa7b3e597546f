//! Maximum (causal) entropy IRL (Ziebart et al. 2008, 2010) on tabular MDPs.
//!
//! Soft value iteration: Q(x,a) = r(x,a) + γ Σ_x' p(x'|x,a) V(x'), V(x) = log Σ_a exp Q(x,a)
//! (a numerically stable log-sum-exp), π(a|x) = exp(Q(x,a) − V(x)). With γ < 1 the soft
//! backup is a γ-contraction; with a finite horizon H the values are non-stationary
//! (V_H = 0) and the policy depends on the time step.
//!
//! The learner minimises the convex dual of the maximum causal entropy problem,
//!
//! ```text
//! J(w) = λ/2 ‖w‖² + (1/n) Σ_i β_i [ s_iᵀ V_soft,i(w) − w·F_iᵀ μ_i ]
//! ```
//!
//! (the negative log-likelihood of complete demonstrations), whose gradient is exactly
//! λ w + (1/n) Σ_i β_i F_iᵀ(μ_π,i − μ_i): expected minus expert feature counts. It is smooth
//! and convex; L-BFGS with a backtracking (Armijo) line search minimises it.
#![allow(clippy::needless_range_loop)] // state-indexed recursions read clearer with indices

use super::{dot, LearnError, TabularExample};
use crate::mdp::Mdp;
use crate::plan::Planner;
use crate::plan::{visitation, Policy, VisitationOptions};
use rayon::prelude::*;

/// Planning horizon of the soft Bellman backups.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Horizon {
    /// Infinite horizon with the MDP's discount (< 1), solved to this sup-norm tolerance.
    Discounted {
        /// The sup-norm tolerance of the soft value iteration.
        tolerance: f64,
    },
    /// H steps (any discount, including 1).
    Finite(usize),
}

/// Soft values and the soft-optimal (stochastic) policy.
#[derive(Debug, Clone, PartialEq)]
pub struct SoftPlan {
    /// s·V_soft (at time 0 for finite horizons).
    pub value: f64,
    /// Expected discounted visitation μ_π per state-action row (summed over time).
    pub visitation: Vec<f64>,
}

#[inline]
fn logsumexp(q: impl Iterator<Item = f64> + Clone) -> f64 {
    let m = q.clone().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + q.map(|v| (v - m).exp()).sum::<f64>().ln()
}

/// Soft value iteration and the visitation of its policy from the MDP's start distribution.
/// Errors: `Param { name: "horizon" }` for a discounted backup at discount 1; `Example` and
/// `Plan` (with example 0, for the caller to locate) when the values diverge or the
/// visitation cannot be computed.
pub fn soft_plan(mdp: &Mdp, reward: &[f64], horizon: Horizon) -> Result<SoftPlan, LearnError> {
    let n = mdp.n_states();
    let g = mdp.discount();
    let q_of = |v: &[f64], sa: usize| reward[sa] + g * mdp.expect(sa, v);
    match horizon {
        Horizon::Discounted { tolerance } => {
            if g >= 1.0 {
                return Err(LearnError::Param {
                    name: "horizon",
                    message:
                        "the discounted soft backup needs a discount below 1; use a finite horizon"
                            .into(),
                });
            }
            let mut v = vec![0.0; n];
            let mut next = vec![0.0; n];
            let mut k = 0usize;
            loop {
                let mut delta: f64 = 0.0;
                for x in 0..n {
                    let r = mdp.rows(x);
                    next[x] = if r.is_empty() {
                        0.0
                    } else {
                        logsumexp(r.map(|sa| q_of(&v, sa)))
                    };
                    delta = delta.max((next[x] - v[x]).abs());
                }
                std::mem::swap(&mut v, &mut next);
                k += 1;
                if !delta.is_finite() {
                    return Err(LearnError::Example {
                        example: 0,
                        message: "soft values diverged".into(),
                    });
                }
                if delta <= tolerance * (1.0 - g) {
                    break;
                }
                if k > 10_000_000 {
                    return Err(LearnError::Example {
                        example: 0,
                        message: "soft value iteration did not converge".into(),
                    });
                }
            }
            let mut pi = vec![0.0; mdp.n_rows()];
            for x in 0..n {
                for sa in mdp.rows(x) {
                    pi[sa] = (q_of(&v, sa) - v[x]).exp();
                }
                // renormalise away the rounding of the fixed point
                let s: f64 = mdp.rows(x).map(|sa| pi[sa]).sum();
                for sa in mdp.rows(x) {
                    pi[sa] /= s;
                }
            }
            let opts = VisitationOptions {
                tolerance: 1e-12,
                ..Default::default()
            };
            let mu = visitation(mdp, &Policy::Stochastic(pi), &opts)
                .map_err(|source| LearnError::Plan { example: 0, source })?;
            // s·V of the renormalised policy: r·μ + entropy terms; use the fixed point value
            let value = dot(mdp.start(), &v);
            Ok(SoftPlan {
                value,
                visitation: mu,
            })
        }
        Horizon::Finite(h) => {
            // backward: V_t for t = h..0, keep the per-step policies
            let mut v = vec![0.0; n];
            let mut policies: Vec<Vec<f64>> = Vec::with_capacity(h);
            for _ in 0..h {
                let mut nv = vec![0.0; n];
                let mut pi = vec![0.0; mdp.n_rows()];
                for x in 0..n {
                    let r = mdp.rows(x);
                    if r.is_empty() {
                        continue;
                    }
                    nv[x] = logsumexp(r.clone().map(|sa| q_of(&v, sa)));
                    for sa in r {
                        pi[sa] = (q_of(&v, sa) - nv[x]).exp();
                    }
                }
                policies.push(pi);
                v = nv;
            }
            policies.reverse(); // policies[t] acts at time t
            let value = dot(mdp.start(), &v);
            // forward: state distribution at each time, discounted
            let mut rho = mdp.start().to_vec();
            let mut mu = vec![0.0; mdp.n_rows()];
            let mut disc = 1.0;
            for pi in &policies {
                let mut next = vec![0.0; n];
                for x in 0..n {
                    if rho[x] == 0.0 {
                        continue;
                    }
                    for sa in mdp.rows(x) {
                        let m = rho[x] * pi[sa];
                        mu[sa] += disc * m;
                        for (y, p) in mdp.successors(sa) {
                            next[y] += m * p;
                        }
                    }
                }
                rho = next;
                disc *= g;
            }
            Ok(SoftPlan {
                value,
                visitation: mu,
            })
        }
    }
}

/// Hyper-parameters of the MaxEnt learner.
#[derive(Debug, Clone, PartialEq)]
pub struct MaxEntParams {
    /// λ of λ/2‖θ‖² (≥ 0).
    pub lambda: f64,
    /// L-BFGS iterations.
    pub iterations: usize,
    /// The soft backups' horizon.
    pub horizon: Horizon,
    /// Stop when ‖∇J‖ falls below this.
    pub gradient_tolerance: f64,
    /// L-BFGS memory.
    pub memory: usize,
}

impl Default for MaxEntParams {
    fn default() -> Self {
        MaxEntParams {
            lambda: 0.01,
            iterations: 100,
            horizon: Horizon::Discounted { tolerance: 1e-10 },
            gradient_tolerance: 1e-6,
            memory: 10,
        }
    }
}

/// The outcome of a MaxEnt fit.
#[derive(Debug, Clone, PartialEq)]
pub struct MaxEntFit {
    /// The learned reward weights θ.
    pub weights: Vec<f64>,
    /// The objective at θ: mean negative log-likelihood + λ/2‖θ‖².
    pub objective: f64,
    /// ‖∇‖ at θ.
    pub gradient_norm: f64,
    /// L-BFGS iterations run.
    pub iterations: usize,
    /// Why L-BFGS stopped.
    pub stop: super::StopReason,
}

/// J(w) and ∇J(w) over the examples (planned in parallel, reduced in order).
pub fn objective(
    examples: &[TabularExample],
    w: &[f64],
    lambda: f64,
    horizon: Horizon,
) -> Result<(f64, Vec<f64>), LearnError> {
    if examples.is_empty() {
        return Err(LearnError::NoExamples);
    }
    let plans: Vec<Result<SoftPlan, LearnError>> = examples
        .par_iter()
        .enumerate()
        .map(|(i, e)| {
            soft_plan(e.mdp(), &e.reward(w, false), horizon).map_err(|e| match e {
                LearnError::Param { message, .. } | LearnError::Example { message, .. } => {
                    LearnError::Example {
                        example: i,
                        message,
                    }
                }
                LearnError::Plan { source, .. } => LearnError::Plan { example: i, source },
                e => e,
            })
        })
        .collect();
    let n = examples.len() as f64;
    let mut j = 0.5 * lambda * dot(w, w);
    let mut g: Vec<f64> = w.iter().map(|x| lambda * x).collect();
    for (e, p) in examples.iter().zip(plans) {
        let p = p?;
        let expert = super::MarginExample::expert_feature_counts(e);
        let expected = e.features().weighted_sum(&p.visitation);
        let s = e.weight() / n;
        let nll = p.value - dot(w, expert);
        j += s * nll;
        for ((gj, a), b) in g.iter_mut().zip(&expected).zip(expert) {
            *gj += s * (a - b);
        }
    }
    Ok((j, g))
}

/// Fails when direction `d` proves the data term of J unbounded below *because the
/// demonstrations were cut short*.
///
/// Along w = t·d the soft values tend to the hard ones, so the data term
/// (1/n) Σ β_i [s_iᵀ V_soft,i(t d) − t d·F_iᵀμ_i] behaves like t · R(d) with
/// R(d) = (1/n) Σ β_i [max_{μ∈G_i} (F_i d)·μ − (F_i d)·μ_i], the MMP margin without loss.
/// R(d) < 0 means the demonstrations score better under d than every policy of the MDP can,
/// so J → −∞ as λ → 0 and its minimiser runs away for small λ. Sampled transitions of a
/// stochastic MDP can do this mildly (λ then keeps J bounded, and the fit goes on); the
/// error is reserved for the case with a known remedy: an example whose expert flow has
/// less mass Σμ_i than every policy's (min_π Σ μ_π, by value iteration with reward −1),
/// which happens exactly when demonstrations stop before a terminal in a discounted MDP.
fn check_bounded(examples: &[TabularExample], d: &[f64]) -> Result<(), LearnError> {
    let n = examples.len() as f64;
    let (mut r, mut scale) = (0.0, 0.0);
    for (i, e) in examples.iter().enumerate() {
        let best = super::MarginExample::plan(e, d, false).map_err(|err| err.at(i))?;
        let expert = dot(d, super::MarginExample::expert_feature_counts(e));
        r += e.weight() / n * (best.value - expert);
        scale += e.weight() / n * (best.value.abs() + expert.abs());
    }
    if r >= -1e-9 * scale.max(1e-300) {
        return Ok(());
    }
    for (i, e) in examples.iter().enumerate() {
        let least = e
            .planner()
            .plan(e.mdp(), &vec![-1.0; e.mdp().n_rows()])
            .map_err(|source| LearnError::Plan { example: i, source })?;
        let min_mass = -least.objective;
        let mass: f64 = e.expert_visitation().iter().sum();
        if mass < min_mass * (1.0 - 1e-6) {
            return Err(LearnError::Unbounded {
                example: i,
                message: format!(
                    "example {i}: the MaxEnt objective is unbounded below: the demonstrations' discounted visitation has mass {mass:.4}, less than any policy's ({min_mass:.4}), so they stop before a terminal and under-count the expert's visitation, and along the current weights they score {:.3e} (mean per example) above the best policy of the MDP; train on the time-unrolled MDP with horizon T, T = the demonstrations' length",
                    -r
                ),
            });
        }
    }
    Ok(())
}

impl MaxEntParams {
    /// Minimises J by L-BFGS from w = 0. Fails with [`LearnError::Unbounded`] when the
    /// objective is proved unbounded below (see `check_bounded`).
    pub fn fit(&self, examples: &[TabularExample]) -> Result<MaxEntFit, LearnError> {
        self.fit_observed(examples, &mut super::Silent)
    }

    /// [`MaxEntParams::fit`], reporting every L-BFGS iteration to `observer` (which may stop
    /// it).
    pub fn fit_observed(
        &self,
        examples: &[TabularExample],
        observer: &mut dyn super::Observer,
    ) -> Result<MaxEntFit, LearnError> {
        use super::{Control, IterationRecord, StopReason};
        let mut evaluations = 1u64;
        if !(self.lambda.is_finite() && self.lambda >= 0.0) {
            return Err(LearnError::Param {
                name: "lambda",
                message: format!("{} must be ≥ 0", self.lambda),
            });
        }
        if examples.is_empty() {
            return Err(LearnError::NoExamples);
        }
        let d = examples[0].features().dim();
        let mut w = vec![0.0; d];
        let (mut f, mut g) = objective(examples, &w, self.lambda, self.horizon)?;
        let mut s_hist: Vec<Vec<f64>> = Vec::new();
        let mut y_hist: Vec<Vec<f64>> = Vec::new();
        let mut it = 0;
        while it < self.iterations && dot(&g, &g).sqrt() > self.gradient_tolerance {
            it += 1;
            let mut dir = super::lbfgs::direction(&g, &s_hist, &y_hist, None);
            if s_hist.is_empty() || dot(&dir, &g) >= 0.0 {
                // first step, or not a descent direction: a unit-length steepest-descent step
                let gn = dot(&g, &g).sqrt();
                dir = g.iter().map(|v| -v / gn).collect();
                s_hist.clear();
                y_hist.clear();
            }
            // backtracking line search (Armijo)
            let slope = dot(&dir, &g);
            let mut step = 1.0;
            let (mut nw, nf, ng);
            loop {
                nw = w
                    .iter()
                    .zip(&dir)
                    .map(|(a, b)| a + step * b)
                    .collect::<Vec<f64>>();
                evaluations += 1;
                match objective(examples, &nw, self.lambda, self.horizon) {
                    Ok((fv, gv)) if fv.is_finite() && fv <= f + 1e-4 * step * slope => {
                        nf = fv;
                        ng = gv;
                        break;
                    }
                    _ => {}
                }
                step *= 0.5;
                if step < 1e-12 {
                    return Ok(MaxEntFit::at(w, f, &g, it, StopReason::Converged));
                }
            }
            let s: Vec<f64> = nw.iter().zip(&w).map(|(a, b)| a - b).collect();
            let y: Vec<f64> = ng.iter().zip(&g).map(|(a, b)| a - b).collect();
            if dot(&s, &y) > 1e-12 {
                s_hist.push(s);
                y_hist.push(y);
                if s_hist.len() > self.memory {
                    s_hist.remove(0);
                    y_hist.remove(0);
                }
            }
            // a negative data term (it is ≥ 0 for an exactly feasible expert flow) triggers
            // the recession test along the new point
            if nf - 0.5 * self.lambda * dot(&nw, &nw) < 0.0 {
                if let Horizon::Discounted { .. } = self.horizon {
                    check_bounded(examples, &nw)?;
                }
            }
            w = nw;
            f = nf;
            g = ng;
            let n = examples.len() as u64;
            if observer.observe(&IterationRecord::plain(it, f, f, n * evaluations, &w))
                == Control::Stop
            {
                return Ok(MaxEntFit::at(w, f, &g, it, StopReason::Interrupted));
            }
        }
        let stop = if it < self.iterations {
            StopReason::Converged
        } else {
            StopReason::Iterations
        };
        Ok(MaxEntFit {
            gradient_norm: dot(&g, &g).sqrt(),
            weights: w,
            objective: f,
            iterations: it,
            stop,
        })
    }
}

impl MaxEntFit {
    /// The fit at weights `w` with objective `f` and gradient `g` after `it` iterations.
    fn at(w: Vec<f64>, f: f64, g: &[f64], it: usize, stop: super::StopReason) -> MaxEntFit {
        MaxEntFit {
            gradient_norm: dot(g, g).sqrt(),
            weights: w,
            objective: f,
            iterations: it,
            stop,
        }
    }
}
