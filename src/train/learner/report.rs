//! How a fit went ([`FitReport`]), typed, and the model file's `training` fields it becomes.

use crate::learn::maxent_grid::GridHorizon;
use crate::learn::qp::QpStatus;
use crate::learn::subgradient::{Mode, StepRule};
use crate::learn::StopReason;
use crate::report::{finite_value, HorizonReport, Step, TrainingReport};

/// How a fit went, for every learner alike, with what is the learner's own in `detail`.
#[derive(Debug, Clone, PartialEq)]
pub struct FitReport {
    /// The objective at the returned weights (see [`FitDetail`] for what it is for the
    /// learners that do not minimise the MMP objective).
    pub objective: f64,
    /// Iterations run.
    pub iterations: usize,
    /// Why the learner stopped (`Iterations` for learners without a stopping rule).
    pub stop: StopReason,
    /// Loss-augmented planning calls (the MMP iterative learners).
    pub oracle_calls: Option<u64>,
    /// The optimality certificate of the bundle and subgradient methods.
    pub certificate: Option<Certificate>,
    /// What only this learner reports.
    pub detail: FitDetail,
}

/// A proven bound on the optimum: `objective − gap ≤ min ≤ objective`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Certificate {
    /// A proven lower bound on the optimum.
    pub lower_bound: f64,
    /// objective − lower bound (≥ the true suboptimality).
    pub gap: f64,
    /// The relative gap asked for.
    pub tolerance: f64,
}

/// What only one learner reports.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum FitDetail {
    /// The bundle method.
    Bundle {
        /// Cached cutting planes at the end.
        planes: usize,
    },
    /// The subgradient method.
    Subgradient {
        /// The step rule used.
        step: StepRule,
        /// Batch or online.
        mode: Mode,
        /// The online order's seed.
        seed: u64,
        /// c(best iterate), c(averaged iterate).
        best_objective: f64,
        /// c(averaged iterate).
        averaged_objective: f64,
    },
    /// The QP.
    Qp {
        /// Clarabel's status.
        status: QpStatus,
        /// Variables of the compact QP.
        variables: usize,
        /// Its constraints.
        constraints: usize,
    },
    /// Tabular MaxEnt.
    MaxEnt {
        /// The gradient norm at the end.
        gradient_norm: f64,
    },
    /// Goal-conditioned MaxEnt (grids, graphs): the objective is the mean negative
    /// log-likelihood + λ/2‖θ‖².
    PathMaxEnt {
        /// The projected gradient's norm at the end.
        projected_gradient: f64,
        /// The objective per iteration.
        history: Vec<f64>,
        /// The path-length horizon used.
        horizon: GridHorizon,
        /// What the horizon counts ("moves" on grids, "edges" on graphs).
        unit: &'static str,
    },
    /// The projection method: the objective is the best reward's distance to the expert's
    /// feature expectations.
    Projection {
        /// Whether the margin fell below ε.
        converged: bool,
        /// The margin of each round.
        margins: Vec<f64>,
        /// The weights of the mixture of policies found.
        mixture: Vec<f64>,
        /// The mixture's distance to the expert's feature expectations.
        mixture_distance: f64,
        /// The reward of each round.
        rewards: Vec<Vec<f64>>,
    },
    /// LEARCH: the objective is the last iteration's mean margin violation.
    Learch {
        /// Tree depth.
        depth: usize,
        /// Step η of η_t = η/√t.
        step: f64,
        /// Grid data: the multiplicative margin α.
        margin: Option<f64>,
        /// Trees fitted.
        trees: usize,
    },
}

impl FitReport {
    /// The report of a learner without a certificate or planning-call count.
    pub fn plain(objective: f64, iterations: usize, stop: StopReason, detail: FitDetail) -> Self {
        FitReport {
            objective,
            iterations,
            stop,
            oracle_calls: None,
            certificate: None,
            detail,
        }
    }

    /// The model file's `training` fields of this fit (DESIGN §3).
    pub fn training_report(&self) -> TrainingReport {
        let mut r = TrainingReport {
            stop: self.certificate.map(|_| self.stop),
            oracle_calls: self.oracle_calls,
            ..Default::default()
        };
        if let Some(c) = self.certificate {
            r.tolerance = Some(c.tolerance);
            r.lower_bound = finite_value(c.lower_bound);
            r.gap = finite_value(c.gap);
            r.relative_gap = finite_value(c.gap / self.objective.abs().max(1e-12));
        }
        match &self.detail {
            FitDetail::Bundle { planes } => r.planes = Some(*planes),
            FitDetail::Subgradient {
                step,
                mode,
                seed,
                best_objective,
                averaged_objective,
            } => {
                r.step = Some(Step::Rule(step.to_string()));
                r.mode = Some(*mode);
                r.seed = Some(*seed);
                r.best_objective = finite_value(*best_objective);
                r.averaged_objective = finite_value(*averaged_objective);
            }
            FitDetail::Qp {
                status,
                variables,
                constraints,
            } => {
                r.status = Some(status.name().to_string());
                r.variables = Some(*variables);
                r.constraints = Some(*constraints);
            }
            FitDetail::MaxEnt { gradient_norm } => r.gradient_norm = finite_value(*gradient_norm),
            FitDetail::PathMaxEnt {
                projected_gradient,
                history,
                horizon,
                unit,
            } => {
                r.objective_is =
                    Some("mean negative log-likelihood of the expert paths + λ/2‖θ‖²".into());
                r.projected_gradient = finite_value(*projected_gradient);
                r.history = Some(history.clone());
                r.horizon = Some(match horizon {
                    GridHorizon::Steps(h) => HorizonReport::Steps(*h),
                    GridHorizon::Factor(f) => HorizonReport::Rule(format!("{f} × expert {unit}")),
                });
            }
            FitDetail::Projection {
                converged,
                margins,
                mixture,
                mixture_distance,
                rewards,
            } => {
                r.objective_is = Some(
                    "distance of the best single reward's feature expectations to the expert's"
                        .into(),
                );
                r.converged = Some(*converged);
                r.margins = Some(margins.clone());
                r.mixture = Some(mixture.clone());
                r.mixture_distance = finite_value(*mixture_distance);
                r.rewards = Some(rewards.clone());
            }
            FitDetail::Learch {
                depth,
                step,
                margin,
                trees,
            } => {
                r.objective_is = Some("mean of cost(expert) − cost of the loss-augmented plan at the last iteration; cost = exp(log-cost), tabular reward = −cost".into());
                r.depth = Some(*depth);
                r.step = Some(Step::Size(*step));
                r.margin = *margin;
                r.trees = Some(*trees);
            }
        }
        r
    }
}
