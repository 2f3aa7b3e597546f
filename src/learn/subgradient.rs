//! The subgradient learner of Ratliff, Bagnell & Zinkevich (2006).
//!
//! Batch mode: g_t = λ w_t + (1/n) Σ_{active i} β_i F_iᵀ(μ*_i − μ_i) and
//! w_{t+1} = P_W(w_t − α_t g_t). Online mode: one example per step in a seeded shuffled
//! order; one *iteration* is then one pass (epoch) over the examples, after which the full
//! objective is evaluated.
//!
//! Step rules: constant α ≤ 1/λ (linear convergence to a ball of radius √(αG²/λ) around
//! w*), α_t = 1/(λt) (convergence to w*), α_t = c/√t.
//!
//! Iterates are projected onto W ∩ {‖w‖ ≤ R} with R = √(2 c(w_0)/λ): since
//! λ/2‖w*‖² ≤ c(w*) ≤ c(w_0), that ball contains the optimum, so the problem is unchanged,
//! but the large early steps of the 1/(λt) rule can no longer throw the iterate far away
//! (the device of Pegasos, Shalev-Shwartz et al. 2007).
//!
//! Certificate: for any w and subgradient g at w, strong convexity gives
//! c(w*) ≥ c(w) + gᵀ(u − w) + λ/2‖u − w‖² with u = P_W(w − g/λ) (the minimiser of that
//! quadratic model over the box). The best such bound seen is the reported lower bound, and
//! `gap = best objective − lower bound` certifies the suboptimality of the best iterate.

use super::objective::{evaluate, example_subgradient};
pub use super::observe::{Control, IterationRecord, Observer, Silent, Snapshot, StopReason};
pub use super::state::{Incumbent, LearnerState};
use super::{dot, Bounds, LearnError, MaxOracle};
use serde::{Deserialize, Serialize};

/// Step-size rule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", content = "value", rename_all = "kebab-case")]
pub enum StepRule {
    /// α_t = α (must satisfy 0 < α ≤ 1/λ).
    Constant(f64),
    /// α_t = 1/(λ t).
    InverseT,
    /// α_t = c/√t.
    InverseSqrt(f64),
}

impl StepRule {
    /// α_t for step t ≥ 1.
    pub fn at(self, t: u64, lambda: f64) -> f64 {
        match self {
            StepRule::Constant(a) => a,
            StepRule::InverseT => 1.0 / (lambda * t as f64),
            StepRule::InverseSqrt(c) => c / (t as f64).sqrt(),
        }
    }
}

impl std::str::FromStr for StepRule {
    type Err = String;
    /// `1/t`, `const:0.01`, `sqrt:0.5` (c/√t).
    fn from_str(s: &str) -> Result<Self, String> {
        let parse = |v: &str| v.parse::<f64>().map_err(|e| format!("step {s:?}: {e}"));
        if s == "1/t" || s == "inverse-t" {
            Ok(StepRule::InverseT)
        } else if let Some(v) = s.strip_prefix("const:") {
            Ok(StepRule::Constant(parse(v)?))
        } else if let Some(v) = s.strip_prefix("sqrt:") {
            Ok(StepRule::InverseSqrt(parse(v)?))
        } else {
            Err(format!(
                "unknown step rule {s:?} (expected 1/t, const:ALPHA or sqrt:C)"
            ))
        }
    }
}

impl std::fmt::Display for StepRule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepRule::Constant(a) => write!(f, "const:{a}"),
            StepRule::InverseT => write!(f, "1/t"),
            StepRule::InverseSqrt(c) => write!(f, "sqrt:{c}"),
        }
    }
}

/// Batch (all examples per step) or online (one example per step).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// Every example each step.
    Batch,
    /// One example each step, in an order shuffled every epoch.
    Online,
}

crate::names::named_enum!(Mode, "mode", { Batch => "batch", Online => "online" });

/// Hyper-parameters of the subgradient learner (validate with [`SubgradientParams::validate`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SubgradientParams {
    /// Regularisation λ > 0.
    pub lambda: f64,
    /// Iteration budget (epochs in online mode).
    pub iterations: usize,
    /// The step rule α_t.
    pub step: StepRule,
    /// Batch or online.
    pub mode: Mode,
    /// Seed of the online shuffling.
    pub seed: u64,
    /// Stop when gap ≤ tolerance · max(1, |objective|); 0 disables.
    pub tolerance: f64,
}

impl Default for SubgradientParams {
    fn default() -> Self {
        SubgradientParams {
            lambda: 0.01,
            iterations: 500,
            step: StepRule::InverseT,
            mode: Mode::Batch,
            seed: 0,
            tolerance: 1e-6,
        }
    }
}

/// Validated parameters: the learner.
#[derive(Debug, Clone, PartialEq)]
pub struct SubgradientLearner {
    params: SubgradientParams,
}

impl SubgradientParams {
    /// Checks λ > 0, iterations ≥ 1, a positive step with α ≤ 1/λ for constant steps, and
    /// tolerance ≥ 0.
    pub fn validate(self) -> Result<SubgradientLearner, LearnError> {
        super::check_common(self.lambda, self.iterations, self.tolerance)?;
        let bad = |name, message: String| Err(LearnError::Param { name, message });
        match self.step {
            StepRule::Constant(a) if !(a > 0.0 && a <= 1.0 / self.lambda) => {
                return bad(
                    "step",
                    format!(
                        "constant step {a} must lie in (0, 1/λ] = (0, {}] for the convergence guarantee",
                        1.0 / self.lambda
                    ),
                )
            }
            StepRule::InverseSqrt(c) if !(c.is_finite() && c > 0.0) => {
                return bad("step", format!("c/√t needs c > 0, got {c}"))
            }
            _ => {}
        }
        Ok(SubgradientLearner { params: self })
    }
}

impl LearnerState {
    /// A fresh state at `w0`.
    pub fn new(w0: Vec<f64>, seed: u64) -> Self {
        LearnerState {
            iteration: 0,
            steps: 0,
            incumbent: Incumbent::new(w0.clone()),
            weighted_sum: vec![0.0; w0.len()],
            weights: w0,
            weight_total: 0.0,
            rng: seed ^ 0x9E37_79B9_7F4A_7C15,
            radius: f64::INFINITY,
        }
    }
    /// Loss-augmented planning calls after the completed iterations: n per batch step, 2n
    /// per online epoch (n steps and the evaluation), plus the initial evaluation of c(w_0).
    pub fn oracle_calls(&self, n: usize, mode: Mode) -> u64 {
        let per = match mode {
            Mode::Batch => n,
            Mode::Online => 2 * n,
        };
        (n + per * self.iteration) as u64
    }
    /// The averaged iterate (or the current one before any step).
    pub fn averaged(&self) -> Vec<f64> {
        if self.weight_total == 0.0 {
            self.weights.clone()
        } else {
            self.weighted_sum
                .iter()
                .map(|s| s / self.weight_total)
                .collect()
        }
    }
}

/// The outcome of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct SubgradientFit {
    /// The better of the best and the averaged iterate.
    pub weights: Vec<f64>,
    /// c(w) at the last iterate.
    pub objective: f64,
    /// The iterate with the lowest objective.
    pub best_weights: Vec<f64>,
    /// Its objective.
    pub best_objective: f64,
    /// The t-weighted average iterate.
    pub averaged_weights: Vec<f64>,
    /// Its objective.
    pub averaged_objective: f64,
    /// The certified lower bound.
    pub lower_bound: f64,
    /// objective − lower bound (≥ the true suboptimality of `weights`).
    pub gap: f64,
    /// Iterations run.
    pub iterations: usize,
    /// Why the method stopped.
    pub stop: StopReason,
    /// The state to resume from.
    pub state: LearnerState,
}

fn norm(v: &[f64]) -> f64 {
    dot(v, v).sqrt()
}

/// The strong-convexity lower bound at `w` with subgradient `g` over the box.
pub fn lower_bound(objective: f64, w: &[f64], g: &[f64], lambda: f64, bounds: &Bounds) -> f64 {
    let mut u: Vec<f64> = w.iter().zip(g).map(|(x, gj)| x - gj / lambda).collect();
    bounds.project(&mut u);
    let mut lb = objective;
    for ((uj, wj), gj) in u.iter().zip(w).zip(g) {
        let d = uj - wj;
        lb += gj * d + 0.5 * lambda * d * d;
    }
    lb
}

super::iterative_learner!(
    SubgradientLearner,
    SubgradientParams,
    SubgradientFit,
    |s, b, _n| { LearnerState::new(b.origin(), s.params.seed) }
);

impl SubgradientLearner {
    /// Continues from `state` (a checkpoint) to the iteration budget; the result is the same
    /// as an uninterrupted run.
    pub fn resume<O: MaxOracle + ?Sized>(
        &self,
        examples: &O,
        bounds: &Bounds,
        mut st: LearnerState,
        observer: &mut dyn Observer,
    ) -> Result<SubgradientFit, LearnError> {
        let p = &self.params;
        let d = super::check_shapes(examples, bounds)?;
        if st.weights.len() != d {
            return Err(LearnError::Param {
                name: "state",
                message: format!("{} weights, the data has {d} features", st.weights.len()),
            });
        }
        let lambda = p.lambda;
        let n = examples.n_examples();
        let mut stop = StopReason::Iterations;
        if !st.radius.is_finite() {
            let c0 = evaluate(examples, &st.weights, lambda)?.objective;
            st.radius = (2.0 * c0 / lambda).sqrt();
        }
        // the point the iteration's objective is evaluated at (batch: before the step)
        let mut evaluated = st.weights.clone();
        while st.iteration < p.iterations {
            let mut step_size = 0.0;
            let eval = match p.mode {
                Mode::Batch => {
                    evaluated.clone_from(&st.weights);
                    let ev = evaluate(examples, &st.weights, lambda)?;
                    self.account(&mut st, &ev.subgradient, ev.objective, bounds);
                    st.steps += 1;
                    step_size = p.step.at(st.steps, lambda);
                    for (w, g) in st.weights.iter_mut().zip(&ev.subgradient) {
                        *w -= step_size * g;
                    }
                    bounds.project_ball(&mut st.weights, st.radius);
                    ev
                }
                Mode::Online => {
                    let mut order: Vec<usize> = (0..n).collect();
                    // the crate's one seeded generator (SplitMix64), its state kept in `st.rng`
                    let mut rng = crate::rng::Rng(st.rng);
                    for i in (1..n).rev() {
                        order.swap(i, rng.below(i + 1));
                    }
                    st.rng = rng.0;
                    for &i in &order {
                        let g = example_subgradient(examples, i, &st.weights, lambda)?;
                        st.steps += 1;
                        step_size = p.step.at(st.steps, lambda);
                        for (w, gj) in st.weights.iter_mut().zip(&g) {
                            *w -= step_size * gj;
                        }
                        bounds.project_ball(&mut st.weights, st.radius);
                        self.accumulate(&mut st);
                        self.check_divergence(&st)?;
                    }
                    let ev = evaluate(examples, &st.weights, lambda)?;
                    self.account(&mut st, &ev.subgradient, ev.objective, bounds);
                    evaluated.clone_from(&st.weights);
                    ev
                }
            };
            if p.mode == Mode::Batch {
                self.accumulate(&mut st);
            }
            self.check_divergence(&st)?;
            st.iteration += 1;
            let gap = st.incumbent.gap();
            let record = IterationRecord {
                iteration: st.iteration,
                objective: eval.objective,
                best_objective: st.incumbent.best_objective,
                lower_bound: st.incumbent.lower_bound,
                gap,
                mean_loss: eval.losses.iter().sum::<f64>() / n as f64,
                step_size,
                subgradient_norm: norm(&eval.subgradient),
                oracle_calls: st.oracle_calls(n, p.mode),
                weights: &evaluated,
                state: Snapshot::Subgradient(&st),
            };
            if observer.observe(&record) == Control::Stop {
                stop = StopReason::Interrupted;
                break;
            }
            if p.tolerance > 0.0 && gap <= p.tolerance * st.incumbent.best_objective.abs().max(1.0)
            {
                stop = StopReason::Converged;
                break;
            }
        }
        let averaged = st.averaged();
        let av = evaluate(examples, &averaged, lambda)?;
        self.account_at(&mut st, &averaged, &av.subgradient, av.objective, bounds);
        let (weights, objective) = if av.objective < st.incumbent.best_objective {
            (averaged.clone(), av.objective)
        } else {
            (
                st.incumbent.best_weights.clone(),
                st.incumbent.best_objective,
            )
        };
        Ok(SubgradientFit {
            weights,
            objective,
            best_weights: st.incumbent.best_weights.clone(),
            best_objective: st.incumbent.best_objective,
            averaged_weights: averaged,
            averaged_objective: av.objective,
            lower_bound: st.incumbent.lower_bound,
            gap: objective - st.incumbent.lower_bound,
            iterations: st.iteration,
            stop,
            state: st,
        })
    }

    /// Records c(w_t) and its bound for the current iterate (batch step).
    fn account(&self, st: &mut LearnerState, g: &[f64], objective: f64, bounds: &Bounds) {
        let w = st.weights.clone();
        self.account_at(st, &w, g, objective, bounds);
    }

    fn account_at(
        &self,
        st: &mut LearnerState,
        w: &[f64],
        g: &[f64],
        objective: f64,
        bounds: &Bounds,
    ) {
        st.incumbent.offer(w, objective);
        st.incumbent
            .raise(lower_bound(objective, w, g, self.params.lambda, bounds));
    }

    fn accumulate(&self, st: &mut LearnerState) {
        let t = st.steps as f64;
        for (s, w) in st.weighted_sum.iter_mut().zip(&st.weights) {
            *s += t * w;
        }
        st.weight_total += t;
    }

    fn check_divergence(&self, st: &LearnerState) -> Result<(), LearnError> {
        let nrm = norm(&st.weights);
        if !nrm.is_finite() || nrm > 1e12 {
            return Err(LearnError::Diverged {
                iteration: st.iteration + 1,
                norm: nrm,
            });
        }
        Ok(())
    }
}
