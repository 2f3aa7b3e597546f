//! A bundle (cutting-plane) learner for the MMP objective: BMRM (Teo, Vishwanathan, Smola &
//! Le, JMLR 2010) with one cutting plane per example and iteration (the "multi-cut" variant,
//! the n-slack form of Joachims, Finley & Yu 2009), planes cached across iterations as in the
//! multi-plane block-coordinate Frank–Wolfe of Shah, Kolmogorov & Lampert (CVPR 2015), since
//! every plane costs a full planning problem.
//!
//! Each example's hinge is a maximum of linear functions of w, one per feasible flow μ:
//!
//! ```text
//! H_i(w) = max_{μ∈G_i} (F_i w + l_i)·μ − (F_i w)·μ_i ≥ a·w + b,   a = F_iᵀ(μ − μ_i),  b = l_i·μ
//! ```
//!
//! for every μ ∈ G_i, with equality at the w where μ is the loss-augmented plan. One
//! iteration plans every example at the current w_t (the "max oracle"), keeps the resulting
//! planes P_i, and minimises the model
//!
//! ```text
//! m_t(w) = λ/2 ‖w‖² + (1/n) Σ_i β_i max(0, max_{(a,b)∈P_i} a·w + b)   over the box W
//! ```
//!
//! as a small QP in (w, ξ) solved by Clarabel; its minimiser is w_{t+1}. Since m_t ≤ c on W,
//! min m_t ≤ min_W c.
//!
//! **Certificate.** The upper bound U is the best c(w_t) evaluated. The lower bound is the
//! master QP's dual value, recomputed exactly from Clarabel's multipliers α ≥ 0 (clipped and
//! scaled so that Σ_{k} α_ik ≤ β_i/n, which makes them dual feasible whatever the solver's
//! accuracy):
//!
//! ```text
//! D(α) = Σ α_ik b_ik + min_{w∈W} λ/2‖w‖² + (Σ α_ik a_ik)·w,   minimiser clip(−Σ α_ik a_ik / λ)
//! ```
//!
//! By weak duality D(α) ≤ min m_t ≤ min_W c, so `gap = U − L` is a proof that the returned
//! weights are within `gap` of the optimum. The learner stops when
//! `gap ≤ tolerance · max(|U|, 1e-12)`.
//!
//! **Bookkeeping.** A plane identical to a cached plane of the same example is not added
//! again; a plane whose multiplier has been zero for `max_idle` consecutive iterations is
//! dropped, which bounds the master QP (the dual bound stays valid: it is computed for the
//! QP actually solved).

use super::observe::{Control, IterationRecord, Observer, Snapshot, StopReason};
use super::qp::{clarabel_settings, status_error};
pub use super::state::{BundleState, Plane};
use super::{check_shapes, dot, Bounds, LearnError, MaxOracle};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSolver, IPSolver, SupportedConeT};
use serde::{Deserialize, Serialize};

/// Hyper-parameters of the bundle learner (validate with [`BundleParams::validate`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BundleParams {
    /// Regularisation λ > 0.
    pub lambda: f64,
    /// Iteration budget: each iteration plans every example once.
    pub iterations: usize,
    /// Stop when gap ≤ tolerance · max(|U|, 1e-12); 0 runs the whole budget.
    pub tolerance: f64,
    /// Drop a cached plane once its multiplier has been zero this many iterations in a row.
    pub max_idle: usize,
}

impl Default for BundleParams {
    fn default() -> Self {
        BundleParams {
            lambda: 0.01,
            iterations: 500,
            tolerance: 1e-6,
            max_idle: 50,
        }
    }
}

/// Validated parameters: the learner.
#[derive(Debug, Clone, PartialEq)]
pub struct BundleLearner {
    params: BundleParams,
}

impl BundleParams {
    /// Checks λ > 0 and finite, iterations ≥ 1, tolerance ≥ 0, max_idle ≥ 1.
    pub fn validate(self) -> Result<BundleLearner, LearnError> {
        super::check_common(self.lambda, self.iterations, self.tolerance)?;
        if self.max_idle == 0 {
            return Err(LearnError::Param {
                name: "max_idle",
                message: "must be at least 1".into(),
            });
        }
        Ok(BundleLearner { params: self })
    }
}

/// The outcome of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct BundleFit {
    /// The best evaluated weights.
    pub weights: Vec<f64>,
    /// c(weights) = U.
    pub objective: f64,
    /// L, a proven lower bound on min_W c.
    pub lower_bound: f64,
    /// objective − lower bound (≥ the true suboptimality of `weights`).
    pub gap: f64,
    /// Rounds run.
    pub iterations: usize,
    /// Loss-augmented planning calls made.
    pub oracle_calls: u64,
    /// Why the method stopped.
    pub stop: StopReason,
    /// The state to resume from.
    pub state: BundleState,
}

/// The master QP's solution.
struct Master {
    /// argmin of the model (clipped into the box).
    weights: Vec<f64>,
    /// D(α), a proven lower bound on the model's minimum.
    dual_value: f64,
    /// α per cached plane, in `planes` order.
    multipliers: Vec<Vec<f64>>,
}

super::iterative_learner!(BundleLearner, BundleParams, BundleFit, |_s, b, n| {
    BundleState::new(b.origin(), n)
});

impl BundleLearner {
    /// Continues from `state` (a checkpoint) to the iteration budget; the result is the same
    /// as an uninterrupted run.
    pub fn resume<O: MaxOracle + ?Sized>(
        &self,
        examples: &O,
        bounds: &Bounds,
        st: BundleState,
        observer: &mut dyn Observer,
    ) -> Result<BundleFit, LearnError> {
        self.resume_with(examples, bounds, st, observer, MASTER_SCHEDULE)
    }

    /// [`BundleLearner::resume`] with the master QP's solver settings given.
    fn resume_with<O: MaxOracle + ?Sized>(
        &self,
        examples: &O,
        bounds: &Bounds,
        mut st: BundleState,
        observer: &mut dyn Observer,
        schedule: &[(u32, f64)],
    ) -> Result<BundleFit, LearnError> {
        let p = &self.params;
        let d = check_shapes(examples, bounds)?;
        let n = examples.n_examples();
        if st.weights.len() != d || st.planes.len() != n {
            return Err(LearnError::Param {
                name: "state",
                message: format!(
                    "the state has {} weights and {} examples, the data {d} and {}",
                    st.weights.len(),
                    st.planes.len(),
                    n
                ),
            });
        }
        // q_i = β_i / n, the weight of example i's hinge in the objective
        let q: Vec<f64> = (0..n)
            .map(|i| examples.example_weight(i) / n as f64)
            .collect();
        let lambda = p.lambda;
        let mut stop = StopReason::Iterations;
        while st.iteration < p.iterations {
            // the max oracle at w_t, in parallel, reduced in example order
            let w = st.weights.clone();
            let plans = examples.plan_all(&w, true)?;
            st.oracle_calls += n as u64;
            let mut objective = 0.5 * lambda * dot(&w, &w);
            let mut subgradient: Vec<f64> = w.iter().map(|x| lambda * x).collect();
            let mut loss_sum = 0.0;
            for (i, plan) in plans.iter().enumerate() {
                let expert = examples.expert_counts(i);
                let slope: Vec<f64> = plan
                    .feature_counts
                    .iter()
                    .zip(expert)
                    .map(|(a, b)| a - b)
                    .collect();
                let margin = plan.value - dot(&w, expert);
                loss_sum += plan.loss;
                if margin > 0.0 {
                    let s = q[i];
                    objective += s * margin;
                    for (g, a) in subgradient.iter_mut().zip(&slope) {
                        *g += s * a;
                    }
                }
                let cached = &mut st.planes[i];
                if !cached
                    .iter()
                    .any(|c| c.offset == plan.loss && c.slope == slope)
                {
                    cached.push(Plane {
                        slope,
                        offset: plan.loss,
                        idle: 0,
                    });
                }
            }
            st.incumbent.offer(&w, objective);
            let master = solve_master(&q, &st.planes, bounds, lambda, schedule)?;
            st.incumbent.raise(master.dual_value);
            // forget planes that have not been active for max_idle iterations
            let threshold = 1e-12;
            for (i, (planes, alphas)) in st.planes.iter_mut().zip(&master.multipliers).enumerate() {
                for (plane, &a) in planes.iter_mut().zip(alphas) {
                    plane.idle = if a > threshold * q[i].max(1e-300) {
                        0
                    } else {
                        plane.idle + 1
                    };
                }
                planes.retain(|pl| pl.idle < p.max_idle);
            }
            let step: f64 = master
                .weights
                .iter()
                .zip(&w)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            st.weights = master.weights;
            st.iteration += 1;
            if !st.weights.iter().all(|x| x.is_finite()) {
                return Err(LearnError::Diverged {
                    iteration: st.iteration,
                    norm: f64::INFINITY,
                });
            }
            let gap = st.incumbent.gap();
            let record = IterationRecord {
                iteration: st.iteration,
                objective,
                best_objective: st.incumbent.best_objective,
                lower_bound: st.incumbent.lower_bound,
                gap,
                mean_loss: loss_sum / n as f64,
                step_size: step,
                subgradient_norm: dot(&subgradient, &subgradient).sqrt(),
                oracle_calls: st.oracle_calls,
                weights: &w,
                state: Snapshot::Bundle(&st),
            };
            if observer.observe(&record) == Control::Stop {
                stop = StopReason::Interrupted;
                break;
            }
            if gap <= p.tolerance * st.incumbent.best_objective.abs().max(1e-12) {
                stop = StopReason::Converged;
                break;
            }
        }
        Ok(BundleFit {
            weights: st.incumbent.best_weights.clone(),
            objective: st.incumbent.best_objective,
            lower_bound: st.incumbent.lower_bound,
            gap: st.incumbent.gap(),
            iterations: st.iteration,
            oracle_calls: st.oracle_calls,
            stop,
            state: st,
        })
    }
}

/// Clarabel settings tried in turn on the master QP, as (interior-point iteration limit,
/// tolerance), until one solves it: the first is what a well-scaled master needs; the others
/// give a badly scaled one (tiny λ against large plane offsets) more iterations at looser
/// tolerances.
const MASTER_SCHEDULE: &[(u32, f64)] = &[(200, 1e-10), (1000, 1e-8), (4000, 1e-6)];

/// Minimises the cutting-plane model over the box:
///
/// ```text
/// min_{w, ξ} λ/2‖w‖² + Σ_i q_i ξ_i   s.t.  ξ_i ≥ 0,  a_ik·w + b_ik ≤ ξ_i,  lower ≤ w ≤ upper
/// ```
///
/// with q_i = β_i/n, variables `[w (d) | ξ (n)]`, and returns its minimiser and the exact dual
/// value of (repaired) multipliers.
///
/// A solvable master never fails: Clarabel's answer is tried with each setting of `schedule`
/// in turn, and when none reaches `Solved` the last finite answer is used anyway. That is
/// safe because the answer is only (a) the next point to evaluate, whose objective is then
/// computed exactly, and (b) multipliers that are repaired into the dual feasible set before
/// D(α) is evaluated, so the lower bound is a proof whatever the solver's accuracy. With no
/// finite answer at all, α = 0 (D(0) = min_W λ/2‖w‖², still a bound) and the trial point
/// is the Lagrangian minimiser clip(−Σ α a / λ).
fn solve_master(
    q_of: &[f64],
    planes: &[Vec<Plane>],
    bounds: &Bounds,
    lambda: f64,
    schedule: &[(u32, f64)],
) -> Result<Master, LearnError> {
    let d = bounds.dim();
    let n = q_of.len();
    let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::new();
    let mut r = 0usize;
    for (i, ps) in planes.iter().enumerate() {
        for pl in ps {
            for (j, &a) in pl.slope.iter().enumerate() {
                if a != 0.0 {
                    rows.push(r);
                    cols.push(j);
                    vals.push(a);
                }
            }
            rows.push(r);
            cols.push(d + i);
            vals.push(-1.0);
            b.push(-pl.offset);
            r += 1;
        }
    }
    let n_plane_rows = r;
    for i in 0..n {
        rows.push(r);
        cols.push(d + i);
        vals.push(-1.0);
        b.push(0.0);
        r += 1;
    }
    for j in 0..d {
        if bounds.lower[j].is_finite() {
            rows.push(r);
            cols.push(j);
            vals.push(-1.0);
            b.push(-bounds.lower[j]);
            r += 1;
        }
        if bounds.upper[j].is_finite() {
            rows.push(r);
            cols.push(j);
            vals.push(1.0);
            b.push(bounds.upper[j]);
            r += 1;
        }
    }
    let n_vars = d + n;
    let a = CscMatrix::new_from_triplets(r, n_vars, rows, cols, vals);
    let diag: Vec<usize> = (0..d).collect();
    let pm = CscMatrix::new_from_triplets(n_vars, n_vars, diag.clone(), diag, vec![lambda; d]);
    let mut q = vec![0.0; n_vars];
    for (i, qi) in q[d..].iter_mut().enumerate() {
        *qi = q_of[i];
    }
    let cones = [SupportedConeT::NonnegativeConeT(r)];
    // Clarabel's answer is used only as a trial point and as multipliers that are repaired
    // below, so any finite answer is usable: a status short of solved is retried with more
    // iterations and looser tolerances, and the last answer is kept if none solves.
    let mut answer: Option<(Vec<f64>, Vec<f64>)> = None;
    for &(max_iter, tolerance) in schedule {
        let settings = clarabel_settings(max_iter, tolerance)?;
        let mut solver =
            DefaultSolver::new(&pm, &q, &a, &b, &cones, settings).map_err(|e| LearnError::Qp {
                status: format!("bundle master setup failed: {e}"),
                advice: "this is a bug in the master assembly; please report it".into(),
            })?;
        solver.solve();
        let sol = &solver.solution;
        let finite = sol.x.iter().chain(&sol.z).all(|v| v.is_finite());
        if finite {
            answer = Some((sol.x.clone(), sol.z.clone()));
        }
        if finite && status_error(sol.status).is_none() {
            break;
        }
    }
    // no finite answer at all: zero multipliers (D(0) is still a valid bound) and their
    // Lagrangian minimiser as the trial point
    let solved = answer.is_some();
    let (x, z) = answer.unwrap_or_else(|| (vec![0.0; n_vars], vec![0.0; r]));
    // repair the multipliers into the dual feasible set and evaluate D(α) exactly
    let mut multipliers = Vec::with_capacity(n);
    let mut k = 0;
    let mut s = vec![0.0; d];
    let mut dual_value = 0.0;
    for (i, ps) in planes.iter().enumerate() {
        let mut alpha: Vec<f64> = z[k..k + ps.len()].iter().map(|z| z.max(0.0)).collect();
        k += ps.len();
        let total: f64 = alpha.iter().sum();
        let qi = q_of[i];
        if total > qi {
            let f = qi / total;
            alpha.iter_mut().for_each(|x| *x *= f);
        }
        for (pl, &al) in ps.iter().zip(&alpha) {
            dual_value += al * pl.offset;
            for (sj, aj) in s.iter_mut().zip(&pl.slope) {
                *sj += al * aj;
            }
        }
        multipliers.push(alpha);
    }
    debug_assert_eq!(k, n_plane_rows);
    let mut w_dual: Vec<f64> = s.iter().map(|sj| -sj / lambda).collect();
    bounds.project(&mut w_dual);
    dual_value += 0.5 * lambda * dot(&w_dual, &w_dual) + dot(&s, &w_dual);
    let mut weights = if solved {
        x[..d].to_vec()
    } else {
        w_dual.clone()
    };
    bounds.project(&mut weights);
    Ok(Master {
        weights,
        dual_value,
        multipliers,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::qp::QpParams;
    use crate::learn::Silent;
    use crate::synth::{tabular_gridworlds, TabularSynth};

    fn data() -> (Vec<crate::learn::TabularExample>, Bounds) {
        let (ds, _) = tabular_gridworlds(&TabularSynth {
            seed: 3,
            size: 5,
            ..Default::default()
        });
        let ex = ds.examples(None, None).unwrap();
        let d = ex[0].features().dim();
        (ex, Bounds::free(d))
    }

    /// A master solve cut short (one interior-point iteration, `MaxIterations`) is not an
    /// error: the learner goes on, and every bound it reports is still ≤ the QP optimum.
    #[test]
    fn master_cut_short_keeps_a_valid_certificate() {
        let (ex, bounds) = data();
        let lambda = 0.01;
        let optimum = QpParams {
            lambda,
            ..Default::default()
        }
        .fit(&ex, &bounds)
        .unwrap()
        .objective;
        let learner = BundleParams {
            lambda,
            iterations: 60,
            tolerance: 0.0,
            ..Default::default()
        }
        .validate()
        .unwrap();
        let mut lower = Vec::new();
        let mut obs = |r: &IterationRecord| {
            lower.push(r.lower_bound);
            Control::Continue
        };
        let st = BundleState::new(bounds.origin(), ex.len());
        let fit = learner
            .resume_with(&ex[..], &bounds, st, &mut obs, &[(1, 1e-10)])
            .unwrap();
        assert!(fit.objective >= optimum - 1e-9 * optimum.abs());
        for l in &lower {
            assert!(
                *l <= optimum + 1e-9 * optimum.abs(),
                "bound {l} > optimum {optimum}"
            );
        }
        assert!(fit.weights.iter().all(|w| w.is_finite()));
    }

    /// A schedule whose first setting fails and whose second solves gives exactly the
    /// ordinary run (the retry is taken, and the failed attempt leaves no trace).
    #[test]
    fn master_retry_equals_the_ordinary_run() {
        let (ex, bounds) = data();
        let learner = BundleParams::default().validate().unwrap();
        let plain = learner.fit(&ex[..], &bounds, &mut Silent).unwrap();
        let st = BundleState::new(bounds.origin(), ex.len());
        let retried = learner
            .resume_with(
                &ex[..],
                &bounds,
                st,
                &mut Silent,
                &[(1, 1e-10), (200, 1e-10)],
            )
            .unwrap();
        assert_eq!(plain.weights, retried.weights);
        assert_eq!(plain.iterations, retried.iterations);
        assert_eq!(plain.stop, StopReason::Converged);
    }
}
