//! The "problem specific" QP of MMP (DESIGN §1): the inner max replaced by its LP dual,
//! with value variables v_i per non-terminal state, solved by Clarabel.
//!
//! ```text
//! min_{w, ξ, v}  λ/2 ‖w‖² + (1/n) Σ_i β_i ξ_i
//! s.t.  ξ_i ≥ 0,   ξ_i ≥ s_iᵀ v_i − (F_iᵀ μ_i)·w
//!       v_i(x) ≥ f_i(x,a)·w + l_i(x,a) + γ Σ_x' p_i(x'|x,a) v_i(x')   ∀ non-terminal x, a
//!       (v_i(x) = 0 for terminal x: those variables are eliminated)
//!       lower_j ≤ w_j ≤ upper_j                                          (the same box W)
//! ```
//!
//! Variables are laid out `[w (d) | ξ (n) | v_1 | … | v_n]`; every constraint is a row of a
//! sparse (CSC) matrix A in `A x + s = b, s ≥ 0`.

use super::{Bounds, LearnError, MarginExample, TabularExample};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// Parameters of the QP learner.
#[derive(Debug, Clone, PartialEq)]
pub struct QpParams {
    /// λ of λ/2‖w‖² (> 0).
    pub lambda: f64,
    /// Interior-point iteration limit.
    pub max_iterations: u32,
    /// Feasibility and duality-gap tolerance passed to Clarabel.
    pub tolerance: f64,
}

impl Default for QpParams {
    fn default() -> Self {
        QpParams {
            lambda: 0.01,
            max_iterations: 200,
            tolerance: 1e-9,
        }
    }
}

/// The solved QP.
#[derive(Debug, Clone, PartialEq)]
pub struct QpFit {
    /// The optimal weights.
    pub weights: Vec<f64>,
    /// The optimal value of the QP (= c(w) at the optimum).
    pub objective: f64,
    /// Slack ξ_i per example.
    pub slacks: Vec<f64>,
    /// How well Clarabel solved it (other statuses are errors).
    pub status: QpStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Seconds in the solver.
    pub solve_seconds: f64,
    /// Variables of the compact QP.
    pub n_variables: usize,
    /// Its constraints.
    pub n_constraints: usize,
}

/// The status of a solved QP: solved to the tolerance, or at reduced accuracy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpStatus {
    /// Solved to the tolerance.
    Solved,
    /// Solved at reduced accuracy.
    AlmostSolved,
}

impl QpStatus {
    /// Clarabel's name for it (as stored in a model's report).
    pub fn name(self) -> &'static str {
        match self {
            QpStatus::Solved => "Solved",
            QpStatus::AlmostSolved => "AlmostSolved",
        }
    }
}

/// The assembled problem, for inspection and benchmarks.
pub struct QpProblem {
    /// P of ½xᵀPx + qᵀx (upper triangle, CSC).
    pub p: CscMatrix<f64>,
    /// q.
    pub q: Vec<f64>,
    /// A of Ax + s = b, s in the cones.
    pub a: CscMatrix<f64>,
    /// b.
    pub b: Vec<f64>,
    /// Variables.
    pub n_vars: usize,
}

/// Sparse matrix entries in triplet form (zeros skipped).
#[derive(Default)]
struct Triplets {
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
}

impl Triplets {
    fn put(&mut self, r: usize, c: usize, v: f64) {
        if v != 0.0 {
            self.rows.push(r);
            self.cols.push(c);
            self.vals.push(v);
        }
    }
}

impl QpParams {
    fn check(&self) -> Result<(), LearnError> {
        if !(self.lambda.is_finite() && self.lambda > 0.0) {
            return Err(LearnError::Param {
                name: "lambda",
                message: format!("{} must be finite and > 0", self.lambda),
            });
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(LearnError::Param {
                name: "tolerance",
                message: format!("{} must lie in (0, 1)", self.tolerance),
            });
        }
        Ok(())
    }

    /// Builds the sparse QP.
    pub fn build(
        &self,
        examples: &[TabularExample],
        bounds: &Bounds,
    ) -> Result<QpProblem, LearnError> {
        self.check()?;
        let d = super::check_shapes(examples, bounds)?;
        let n = examples.len();
        // variable offsets
        let mut var_of: Vec<Vec<Option<usize>>> = Vec::with_capacity(n);
        let mut next = d + n;
        for e in examples {
            let m = &e.mdp();
            let vars = (0..m.n_states())
                .map(|x| {
                    (!m.is_terminal(x)).then(|| {
                        next += 1;
                        next - 1
                    })
                })
                .collect();
            var_of.push(vars);
        }
        let n_vars = next;
        let mut t = Triplets::default();
        let mut b = Vec::new();
        let mut row = 0usize;
        for (i, e) in examples.iter().enumerate() {
            let m = &e.mdp();
            let vars = &var_of[i];
            // −ξ_i ≤ 0
            t.put(row, d + i, -1.0);
            b.push(0.0);
            row += 1;
            // s_iᵀ v_i − c_i·w − ξ_i ≤ 0
            for (x, &s) in m.start().iter().enumerate() {
                if let Some(v) = vars[x] {
                    t.put(row, v, s);
                }
            }
            for (j, &c) in e.expert_feature_counts().iter().enumerate() {
                t.put(row, j, -c);
            }
            t.put(row, d + i, -1.0);
            b.push(0.0);
            row += 1;
            // f·w + γ Σ p v(x') − v(x) ≤ −l
            let g = m.discount();
            for x in 0..m.n_states() {
                let Some(vx) = vars[x] else { continue };
                for sa in m.rows(x) {
                    for (j, &f) in e.features().row(sa).iter().enumerate() {
                        t.put(row, j, f);
                    }
                    let mut self_coef = -1.0;
                    for (y, p) in m.successors(sa) {
                        if y == x {
                            self_coef += g * p;
                        } else if let Some(vy) = vars[y] {
                            t.put(row, vy, g * p);
                        }
                    }
                    t.put(row, vx, self_coef);
                    b.push(-e.loss()[sa]);
                    row += 1;
                }
            }
        }
        for j in 0..d {
            if bounds.lower[j].is_finite() {
                t.put(row, j, -1.0);
                b.push(-bounds.lower[j]);
                row += 1;
            }
            if bounds.upper[j].is_finite() {
                t.put(row, j, 1.0);
                b.push(bounds.upper[j]);
                row += 1;
            }
        }
        let a = CscMatrix::new_from_triplets(row, n_vars, t.rows, t.cols, t.vals);
        let diag: Vec<usize> = (0..d).collect();
        let p =
            CscMatrix::new_from_triplets(n_vars, n_vars, diag.clone(), diag, vec![self.lambda; d]);
        let mut q = vec![0.0; n_vars];
        for (i, e) in examples.iter().enumerate() {
            q[d + i] = e.weight() / n as f64;
        }
        Ok(QpProblem { p, q, a, b, n_vars })
    }

    /// Builds and solves the QP; statuses other than solved become typed errors with advice.
    pub fn fit(&self, examples: &[TabularExample], bounds: &Bounds) -> Result<QpFit, LearnError> {
        self.fit_observed(examples, bounds, &mut super::Silent)
    }

    /// [`QpParams::fit`], asking `observer.poll()` once before the solve and every 50 ms
    /// while Clarabel solves (on a thread of its own); [`Control::Stop`](super::Control::Stop) ends the solve
    /// after its current interior-point iteration with [`LearnError::Interrupted`].
    pub fn fit_observed(
        &self,
        examples: &[TabularExample],
        bounds: &Bounds,
        observer: &mut dyn super::Observer,
    ) -> Result<QpFit, LearnError> {
        use std::sync::atomic::{AtomicBool, Ordering};
        use std::sync::Arc;
        let prob = self.build(examples, bounds)?;
        let (n, d) = (examples.len(), examples[0].dim());
        // asked once before the solve starts, so a caller that stops at once (or a Ctrl-C
        // already pressed) is heard even when the solve would end before the first 50 ms
        if observer.poll() == super::Control::Stop {
            return Err(LearnError::Interrupted(0));
        }
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        std::thread::scope(|scope| {
            let flag = stop.clone();
            let worker = scope.spawn(move || {
                let r = solve_until(self, &prob, n, d, flag);
                let _ = tx.send(());
                r
            });
            // returns as soon as the solve ends; asks the observer every 50 ms until then
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
                rx.recv_timeout(std::time::Duration::from_millis(50))
            {
                if observer.poll() == super::Control::Stop {
                    stop.store(true, Ordering::SeqCst);
                }
            }
            worker.join().unwrap_or_else(|_| {
                Err(LearnError::Qp {
                    status: "the solver thread panicked".into(),
                    advice: "this is a bug; please report it".into(),
                })
            })
        })
    }
}

/// Solves an assembled problem with Clarabel.
pub fn solve(params: &QpParams, prob: &QpProblem, n: usize, d: usize) -> Result<QpFit, LearnError> {
    solve_until(
        params,
        prob,
        n,
        d,
        std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false)),
    )
}

/// [`solve`], ending after the interior-point iteration during which `stop` is set.
fn solve_until(
    params: &QpParams,
    prob: &QpProblem,
    n: usize,
    d: usize,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> Result<QpFit, LearnError> {
    let settings = clarabel_settings(params.max_iterations, params.tolerance)?;
    let cones = [SupportedConeT::NonnegativeConeT(prob.b.len())];
    let mut solver = DefaultSolver::new(&prob.p, &prob.q, &prob.a, &prob.b, &cones, settings)
        .map_err(|e| LearnError::Qp {
            status: format!("setup failed: {e}"),
            advice: "this is a bug in the problem assembly; please report it".into(),
        })?;
    solver.set_termination_callback(move |_| stop.load(std::sync::atomic::Ordering::SeqCst));
    solver.solve();
    let sol = &solver.solution;
    let status = sol.status;
    if status == SolverStatus::CallbackTerminated {
        return Err(LearnError::Interrupted(sol.iterations as usize));
    }
    if let Some(e) = status_error(status) {
        return Err(e);
    }
    Ok(QpFit {
        weights: sol.x[..d].to_vec(),
        objective: sol.obj_val,
        slacks: sol.x[d..d + n].iter().map(|x| x.max(0.0)).collect(),
        status: if status == SolverStatus::Solved {
            QpStatus::Solved
        } else {
            QpStatus::AlmostSolved
        },
        iterations: sol.iterations,
        solve_seconds: sol.solve_time,
        n_variables: prob.n_vars,
        n_constraints: prob.b.len(),
    })
}

/// Clarabel's settings for our QPs: `max_iter` interior-point iterations, feasibility and
/// gap tolerances `tolerance`.
pub(crate) fn clarabel_settings(
    max_iter: u32,
    tolerance: f64,
) -> Result<DefaultSettings<f64>, LearnError> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(max_iter)
        .tol_feas(tolerance)
        .tol_gap_abs(tolerance)
        .tol_gap_rel(tolerance)
        // Clarabel picks the LDL factorisation ("auto": QDLDL or faer's supernodal LDL, which
        // was 2.5× faster on the objectworld QP); faer runs sequentially: on 2 cores its
        // rayon-parallel factorisation was 3.6× slower than sequential (measured)
        .direct_solve_method("auto".into())
        .max_threads(1)
        .build()
        .map_err(|e| LearnError::Param {
            name: "qp settings",
            message: format!("{e:?}"),
        })
}

/// A solver status other than solved as a typed error with advice (`None` when solved).
pub(crate) fn status_error(status: SolverStatus) -> Option<LearnError> {
    let advice = match status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => return None,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            "the constraints are infeasible: check that the weight bounds are consistent and that every state can reach a terminal when the discount is 1"
        }
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
            "the problem is unbounded: with discount 1 some cycle may have non-negative reward; use a discount below 1 or positive costs"
        }
        SolverStatus::MaxIterations | SolverStatus::MaxTime => {
            "Clarabel stopped at its iteration limit (QpParams::max_iterations, the iterations of a training run); the bundle learner (the default) reaches the same optimum with a certified gap"
        }
        _ => {
            "numerical trouble: rescale the features to comparable magnitudes (e.g. into [0, 1]), raise λ, or use the bundle learner (the default) or the subgradient learner"
        }
    };
    Some(LearnError::Qp {
        status: format!("{status:?}"),
        advice: advice.into(),
    })
}
