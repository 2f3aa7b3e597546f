//! Apprenticeship learning by the projection method (Abbeel & Ng, ICML 2004).
//!
//! Feature expectations are averaged over the examples: μ(π) = (1/n) Σ_i F_iᵀ μ_π,i, and
//! μ_E the same for the experts. From π_0 (optimal for w = 0, i.e. the first action
//! everywhere), iterate
//!
//! ```text
//! w_i  = μ_E − μ̄_{i−1},  t_i = ‖w_i‖         (stop when t_i ≤ ε)
//! π_i  = optimal policy for reward w_i·f,  μ_i = μ(π_i)
//! μ̄_i  = μ̄_{i−1} + [(μ_i − μ̄_{i−1})·(μ_E − μ̄_{i−1}) / ‖μ_i − μ̄_{i−1}‖²] (μ_i − μ̄_{i−1})
//! ```
//!
//! t_i never increases. The result is the mixture of the π_i whose feature expectations are
//! closest to μ_E (weights on the simplex, solved as a small QP with Clarabel) and the best
//! single reward (the w_i whose policy's μ_i is closest to μ_E).

use super::{dot, LearnError, MarginExample, TabularExample};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
use rayon::prelude::*;

/// Parameters of the projection method.
#[derive(Debug, Clone, PartialEq)]
pub struct ProjectionParams {
    /// Stop when t = ‖μ_E − μ̄‖ ≤ epsilon.
    pub epsilon: f64,
    /// Rounds at most.
    pub max_iterations: usize,
}

impl Default for ProjectionParams {
    fn default() -> Self {
        ProjectionParams {
            epsilon: 1e-3,
            max_iterations: 100,
        }
    }
}

/// The outcome of the projection method.
#[derive(Debug, Clone, PartialEq)]
pub struct ProjectionFit {
    /// The rewards w_1, w_2, … tried (w_0 = 0 is not listed).
    pub rewards: Vec<Vec<f64>>,
    /// μ(π_i) for π_0 (w = 0) and each listed reward.
    pub feature_expectations: Vec<Vec<f64>>,
    /// t_i per iteration (non-increasing).
    pub margins: Vec<f64>,
    /// Mixture weights over `feature_expectations` (on the simplex).
    pub mixture: Vec<f64>,
    /// ‖μ_E − Σ_j mixture_j μ_j‖.
    pub mixture_distance: f64,
    /// The best single reward and its distance ‖μ_E − μ(π)‖.
    pub best_reward: Vec<f64>,
    /// The best single reward's distance to the expert's feature expectations.
    pub best_distance: f64,
    /// Whether the margin fell below ε.
    pub converged: bool,
}

fn expectations(examples: &[TabularExample], w: &[f64]) -> Result<Vec<f64>, LearnError> {
    let per: Vec<Result<Vec<f64>, LearnError>> = examples
        .par_iter()
        .enumerate()
        .map(|(i, e)| {
            e.plan(w, false)
                .map(|p| p.feature_counts)
                .map_err(|err| err.at(i))
        })
        .collect();
    let mut mu = vec![0.0; examples[0].features().dim()];
    for p in per {
        for (m, v) in mu.iter_mut().zip(p?) {
            *m += v / examples.len() as f64;
        }
    }
    Ok(mu)
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// min_{λ ∈ simplex} ‖μ_E − Σ_j λ_j μ_j‖² as a QP: ½ λᵀ(MᵀM)λ − (Mᵀμ_E)ᵀλ.
fn mixture(mu_e: &[f64], mus: &[Vec<f64>]) -> Vec<f64> {
    let k = mus.len();
    let (mut pi, mut pj, mut pv) = (vec![], vec![], vec![]);
    for a in 0..k {
        for b in a..k {
            pi.push(a);
            pj.push(b);
            pv.push(dot(&mus[a], &mus[b]));
        }
    }
    let p = CscMatrix::new_from_triplets(k, k, pi, pj, pv);
    let q: Vec<f64> = mus.iter().map(|m| -dot(m, mu_e)).collect();
    // Σλ = 1 (zero cone), −λ ≤ 0 (nonnegative cone)
    let (mut ai, mut aj, mut av) = (vec![], vec![], vec![]);
    for j in 0..k {
        ai.push(0);
        aj.push(j);
        av.push(1.0);
        ai.push(1 + j);
        aj.push(j);
        av.push(-1.0);
    }
    let a = CscMatrix::new_from_triplets(k + 1, k, ai, aj, av);
    let mut b = vec![0.0; k + 1];
    b[0] = 1.0;
    let cones = [
        SupportedConeT::ZeroConeT(1),
        SupportedConeT::NonnegativeConeT(k),
    ];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .unwrap();
    match DefaultSolver::new(&p, &q, &a, &b, &cones, settings) {
        Ok(mut s) => {
            s.solve();
            let x: Vec<f64> = s.solution.x.iter().map(|v| v.max(0.0)).collect();
            let t: f64 = x.iter().sum();
            if t > 0.0 && t.is_finite() {
                return x.iter().map(|v| v / t).collect();
            }
            let mut e = vec![0.0; k];
            e[k - 1] = 1.0;
            e
        }
        Err(_) => {
            let mut e = vec![0.0; k];
            e[k - 1] = 1.0;
            e
        }
    }
}

impl ProjectionParams {
    /// Runs the projection method on tabular examples.
    pub fn fit(&self, examples: &[TabularExample]) -> Result<ProjectionFit, LearnError> {
        self.fit_observed(examples, &mut crate::learn::Silent)
    }

    /// [`ProjectionParams::fit`], reporting every round to `observer` (its objective is the
    /// distance t of the mixture's feature expectations to the expert's).
    pub fn fit_observed(
        &self,
        examples: &[TabularExample],
        observer: &mut dyn crate::learn::Observer,
    ) -> Result<ProjectionFit, LearnError> {
        if examples.is_empty() {
            return Err(LearnError::NoExamples);
        }
        if self.epsilon.is_nan() || self.epsilon <= 0.0 || self.max_iterations == 0 {
            return Err(LearnError::Param {
                name: "epsilon",
                message: "epsilon must be > 0 and max_iterations ≥ 1".into(),
            });
        }
        let d = examples[0].features().dim();
        let n = examples.len() as f64;
        let mut mu_e = vec![0.0; d];
        for e in examples {
            for (m, v) in mu_e.iter_mut().zip(e.expert_feature_counts()) {
                *m += v / n;
            }
        }
        let mu0 = expectations(examples, &vec![0.0; d])?;
        let mut bar = mu0.clone();
        let mut mus = vec![mu0];
        let (mut rewards, mut margins) = (Vec::new(), Vec::new());
        let mut converged = false;
        for round in 1..=self.max_iterations {
            let w: Vec<f64> = mu_e.iter().zip(&bar).map(|(a, b)| a - b).collect();
            let t = dot(&w, &w).sqrt();
            margins.push(t);
            if t <= self.epsilon {
                converged = true;
                break;
            }
            let mu = expectations(examples, &w)?;
            let step: Vec<f64> = mu.iter().zip(&bar).map(|(a, b)| a - b).collect();
            let denom = dot(&step, &step);
            rewards.push(w.clone());
            mus.push(mu);
            if denom <= 1e-300 {
                break; // no new policy: μ̄ cannot move
            }
            let c = (dot(&step, &w) / denom).clamp(0.0, 1.0);
            bar.iter_mut().zip(&step).for_each(|(b, s)| *b += c * s);
            let best = margins.iter().copied().fold(f64::INFINITY, f64::min);
            let record = crate::learn::IterationRecord::plain(
                round,
                t,
                best,
                ((round + 1) * examples.len()) as u64,
                &w,
            );
            if observer.observe(&record) == crate::learn::Control::Stop {
                break;
            }
        }
        let mix = mixture(&mu_e, &mus);
        let mut combo = vec![0.0; d];
        for (l, m) in mix.iter().zip(&mus) {
            combo.iter_mut().zip(m).for_each(|(c, v)| *c += l * v);
        }
        let (best_idx, best_distance) = mus
            .iter()
            .enumerate()
            .skip(1)
            .map(|(j, m)| (j, dist(&mu_e, m)))
            .fold(
                (0, dist(&mu_e, &mus[0])),
                |a, b| if b.1 < a.1 { b } else { a },
            );
        let best_reward = if best_idx == 0 {
            vec![0.0; d]
        } else {
            rewards[best_idx - 1].clone()
        };
        Ok(ProjectionFit {
            rewards,
            feature_expectations: mus,
            margins,
            mixture_distance: dist(&mu_e, &combo),
            mixture: mix,
            best_reward,
            best_distance,
            converged,
        })
    }
}
