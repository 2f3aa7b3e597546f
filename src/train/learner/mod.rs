//! The seam between the pipeline and the learners: each learner's own options, checked
//! ([`LearnerParams`], one arm per learner, so that an option a learner does not read cannot
//! be written), and one [`Fit`] that every run goes through — [`super::train`], the
//! distributed trainer ([`super::remote`]), DAgger and the objectworld benchmark.
//!
//! **Adding a learner**: a file here with its options (`Default`, `validate`) and its
//! `impl Fit`, one arm of [`LearnerParams`] (and of [`Algorithm`]), and its detail in
//! [`FitDetail`]. The pipeline prepares the examples ([`Examples`]) and builds the model from
//! the [`Fitted`] result; nothing else changes.

mod bundle;
mod flat;
mod learch;
mod maxent;
mod projection;
mod qp;
mod subgradient;

pub use bundle::BundleOptions;
pub use flat::FlatOptions;
pub use learch::LearchOptions;
pub use maxent::MaxEntOptions;
pub use projection::ProjectionOptions;
pub use qp::QpOptions;
pub use subgradient::SubgradientOptions;

use super::TrainError;
use crate::learn::bundle::BundleState;
use crate::learn::learch::LearchModel;
use crate::learn::maxent_grid::GridHorizon;
use crate::learn::qp::QpStatus;
use crate::learn::subgradient::{Mode, StepRule};
use crate::learn::{
    Algorithm, Bounds, GridExample, LearnerState, MaxOracle, Observer, StopReason, TabularExample,
};
use crate::report::{finite_value, HorizonReport, Step, TrainingReport};
use serde::{Deserialize, Serialize};

/// The learner of a run with its own options (linfa's parameters; Clarabel's one settings
/// type per solver). `Default`: the bundle method with `mmp train`'s defaults.
///
/// ```
/// use mmp::train::{LearnerParams, SubgradientOptions};
/// use mmp::learn::subgradient::Mode;
///
/// let params = LearnerParams::Subgradient(SubgradientOptions {
///     lambda: Some(0.1),
///     mode: Mode::Online,
///     ..Default::default()
/// });
/// params.validate()?;
/// assert_eq!(params.algorithm().name(), "subgradient");
/// # Ok::<(), mmp::train::TrainError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "learner", content = "params", rename_all = "kebab-case")]
#[non_exhaustive]
pub enum LearnerParams {
    Bundle(BundleOptions),
    Subgradient(SubgradientOptions),
    Qp(QpOptions),
    #[serde(rename = "maxent")]
    MaxEnt(MaxEntOptions),
    Projection(ProjectionOptions),
    Learch(LearchOptions),
}

impl Default for LearnerParams {
    fn default() -> Self {
        LearnerParams::Bundle(BundleOptions::default())
    }
}

impl From<Algorithm> for LearnerParams {
    /// The learner with its default options.
    fn from(a: Algorithm) -> Self {
        match a {
            Algorithm::Bundle => LearnerParams::Bundle(Default::default()),
            Algorithm::Subgradient => LearnerParams::Subgradient(Default::default()),
            Algorithm::Qp => LearnerParams::Qp(Default::default()),
            Algorithm::MaxEnt => LearnerParams::MaxEnt(Default::default()),
            Algorithm::Projection => LearnerParams::Projection(Default::default()),
            Algorithm::Learch => LearnerParams::Learch(Default::default()),
        }
    }
}

impl LearnerParams {
    /// Which learner.
    pub fn algorithm(&self) -> Algorithm {
        match self {
            LearnerParams::Bundle(_) => Algorithm::Bundle,
            LearnerParams::Subgradient(_) => Algorithm::Subgradient,
            LearnerParams::Qp(_) => Algorithm::Qp,
            LearnerParams::MaxEnt(_) => Algorithm::MaxEnt,
            LearnerParams::Projection(_) => Algorithm::Projection,
            LearnerParams::Learch(_) => Algorithm::Learch,
        }
    }

    /// The λ given (`None`: chosen by the run, or a learner without λ).
    pub fn lambda(&self) -> Option<f64> {
        match self {
            LearnerParams::Bundle(o) => o.lambda,
            LearnerParams::Subgradient(o) => o.lambda,
            LearnerParams::Qp(o) => o.lambda,
            LearnerParams::MaxEnt(o) => o.lambda,
            LearnerParams::Projection(_) | LearnerParams::Learch(_) => None,
        }
    }

    /// The λ a fixed-λ run uses: the given one, else [`super::DEFAULT_LAMBDA`].
    pub fn lambda_value(&self) -> f64 {
        self.lambda().unwrap_or(super::DEFAULT_LAMBDA)
    }

    /// Whether the learner has a λ (the MMP learners and MaxEnt).
    pub fn has_lambda(&self) -> bool {
        !matches!(
            self,
            LearnerParams::Projection(_) | LearnerParams::Learch(_)
        )
    }

    /// These options with λ fixed to `lambda` (unchanged for a learner without λ).
    pub fn with_lambda(&self, lambda: f64) -> Self {
        let mut p = self.clone();
        match &mut p {
            LearnerParams::Bundle(o) => o.lambda = Some(lambda),
            LearnerParams::Subgradient(o) => o.lambda = Some(lambda),
            LearnerParams::Qp(o) => o.lambda = Some(lambda),
            LearnerParams::MaxEnt(o) => o.lambda = Some(lambda),
            LearnerParams::Projection(_) | LearnerParams::Learch(_) => {}
        }
        p
    }

    /// The iteration budget: bundle rounds, subgradient steps (epochs online), the QP's
    /// interior-point iteration limit, MaxEnt L-BFGS iterations, projection rounds, LEARCH
    /// trees.
    pub fn iterations(&self) -> usize {
        match self {
            LearnerParams::Bundle(o) => o.iterations,
            LearnerParams::Subgradient(o) => o.iterations,
            LearnerParams::Qp(o) => o.iterations,
            LearnerParams::MaxEnt(o) => o.iterations,
            LearnerParams::Projection(o) => o.iterations,
            LearnerParams::Learch(o) => o.iterations,
        }
    }

    /// These options with another iteration budget.
    pub fn with_iterations(&self, iterations: usize) -> Self {
        let mut p = self.clone();
        match &mut p {
            LearnerParams::Bundle(o) => o.iterations = iterations,
            LearnerParams::Subgradient(o) => o.iterations = iterations,
            LearnerParams::Qp(o) => o.iterations = iterations,
            LearnerParams::MaxEnt(o) => o.iterations = iterations,
            LearnerParams::Projection(o) => o.iterations = iterations,
            LearnerParams::Learch(o) => o.iterations = iterations,
        }
        p
    }

    /// The warm start θ₀ (bundle and subgradient).
    pub fn start(&self) -> Option<&[f64]> {
        match self {
            LearnerParams::Bundle(o) => o.start.as_deref(),
            LearnerParams::Subgradient(o) => o.start.as_deref(),
            _ => None,
        }
    }

    /// Whether the learner can start from given weights and resume from a checkpoint
    /// (bundle and subgradient).
    pub fn resumable(&self) -> bool {
        matches!(
            self,
            LearnerParams::Bundle(_) | LearnerParams::Subgradient(_)
        )
    }

    /// These options warm-started at `start` (`None`: the box's origin); unchanged for a
    /// learner that cannot start from given weights ([`LearnerParams::resumable`]).
    pub fn with_start(&self, start: Option<Vec<f64>>) -> Self {
        let mut p = self.clone();
        match &mut p {
            LearnerParams::Bundle(o) => o.start = start,
            LearnerParams::Subgradient(o) => o.start = start,
            _ => {}
        }
        p
    }

    /// Checks every option against its range, before any work; errors name the field.
    pub fn validate(&self) -> Result<(), TrainError> {
        self.as_fit().validate()
    }

    /// The learner behind these options.
    pub fn as_fit(&self) -> &dyn Fit {
        match self {
            LearnerParams::Bundle(o) => o,
            LearnerParams::Subgradient(o) => o,
            LearnerParams::Qp(o) => o,
            LearnerParams::MaxEnt(o) => o,
            LearnerParams::Projection(o) => o,
            LearnerParams::Learch(o) => o,
        }
    }
}

/// The examples of a run, prepared from the data by the pipeline.
#[derive(Clone, Copy)]
pub enum Examples<'a> {
    /// Grid paths (weights: bias first), over the positive-cost box.
    Grid(&'a [GridExample]),
    /// Tabular examples (weights: the reward's), over all weights.
    Tabular(&'a [TabularExample]),
    /// Examples planned elsewhere (the distributed trainer's shards): the learners whose
    /// data enter only through loss-augmented planning (bundle, batch subgradient).
    Planned(&'a dyn MaxOracle),
}

impl<'a> Examples<'a> {
    /// The examples as the MMP learners see them.
    pub fn oracle(&self) -> &dyn MaxOracle {
        match self {
            Examples::Grid(e) => e,
            Examples::Tabular(e) => e,
            Examples::Planned(o) => *o,
        }
    }

    /// Number of examples.
    pub fn len(&self) -> usize {
        self.oracle().n_examples()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What a learner fits: the examples, the box of weights and the horizon.
#[derive(Clone, Copy)]
pub struct Problem<'a> {
    pub examples: Examples<'a>,
    /// The pipeline's box: the positive-cost box for grids (at the run's loss scale), all
    /// weights for tabular data.
    pub bounds: &'a Bounds,
    /// The run's horizon in steps: tabular examples are time-unrolled to it already unless
    /// the learner plans over it itself ([`Fit::own_horizon`]); grid MaxEnt's path length.
    pub horizon: Option<usize>,
}

/// A resumable learner's state, as a checkpoint holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum LearnerSnapshot {
    Bundle(BundleState),
    Subgradient(LearnerState),
}

impl LearnerSnapshot {
    /// The weights of the state.
    pub fn weights(&self) -> &[f64] {
        match self {
            LearnerSnapshot::Bundle(s) => &s.weights,
            LearnerSnapshot::Subgradient(s) => &s.weights,
        }
    }
    /// The iteration the state was taken after.
    pub fn iteration(&self) -> usize {
        match self {
            LearnerSnapshot::Bundle(s) => s.iteration,
            LearnerSnapshot::Subgradient(s) => s.iteration,
        }
    }
}

/// What every learner does for the pipeline.
pub trait Fit: Send + Sync {
    /// Checks the options against their ranges (errors name the field).
    fn validate(&self) -> Result<(), TrainError>;

    /// Fits the problem's examples over its box, continuing from `resume` when given
    /// (resumable learners only), reporting every iteration to `observer`, which may stop
    /// the fit.
    fn fit(
        &self,
        problem: Problem<'_>,
        resume: Option<LearnerSnapshot>,
        observer: &mut dyn Observer,
    ) -> Result<Fitted, TrainError>;

    /// Whether the learner plans over the run's horizon itself (MaxEnt's finite-horizon
    /// soft backups); for every other learner the pipeline time-unrolls tabular MDPs to it.
    fn own_horizon(&self) -> bool {
        false
    }

    /// Whether the model records the training loss (grid MaxEnt has none).
    fn records_loss(&self, _examples: Examples<'_>) -> bool {
        true
    }
}

/// A learner's result: the cost model and how the fit went.
#[derive(Debug, Clone)]
pub struct Fitted {
    pub cost: FittedCost,
    pub report: FitReport,
}

/// The learned cost (grid) or reward (tabular) model.
#[derive(Debug, Clone)]
pub enum FittedCost {
    /// Linear weights (grid: bias first).
    Linear(Vec<f64>),
    /// LEARCH's log-linear part and its trees.
    Learch(LearchModel),
}

impl FittedCost {
    /// The linear weights (LEARCH: the log-linear part θ).
    pub fn weights(&self) -> &[f64] {
        match self {
            FittedCost::Linear(w) => w,
            FittedCost::Learch(m) => &m.theta,
        }
    }
}

/// How a fit went, for every learner alike, with what is the learner's own in `detail`.
#[derive(Debug, Clone, PartialEq)]
pub struct FitReport {
    /// The objective at the returned weights (see [`FitDetail`] for what it is for the
    /// learners that do not minimise the MMP objective).
    pub objective: f64,
    pub iterations: usize,
    /// Why the learner stopped (`Iterations` for learners without a stopping rule).
    pub stop: StopReason,
    /// Loss-augmented planning calls (the MMP iterative learners).
    pub oracle_calls: Option<u64>,
    /// The optimality certificate of the bundle and subgradient methods.
    pub certificate: Option<Certificate>,
    pub detail: FitDetail,
}

/// A proven bound on the optimum: `objective − gap ≤ min ≤ objective`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Certificate {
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
    Bundle {
        /// Cached cutting planes at the end.
        planes: usize,
    },
    Subgradient {
        step: StepRule,
        mode: Mode,
        seed: u64,
        /// c(best iterate), c(averaged iterate).
        best_objective: f64,
        averaged_objective: f64,
    },
    Qp {
        status: QpStatus,
        variables: usize,
        constraints: usize,
    },
    /// Tabular MaxEnt.
    MaxEnt { gradient_norm: f64 },
    /// Grid MaxEnt: the objective is the mean negative log-likelihood + λ/2‖θ‖².
    GridMaxEnt {
        projected_gradient: f64,
        history: Vec<f64>,
        horizon: GridHorizon,
    },
    /// The projection method: the objective is the best reward's distance to the expert's
    /// feature expectations.
    Projection {
        converged: bool,
        margins: Vec<f64>,
        mixture: Vec<f64>,
        mixture_distance: f64,
        rewards: Vec<Vec<f64>>,
    },
    /// LEARCH: the objective is the last iteration's mean margin violation.
    Learch {
        depth: usize,
        step: f64,
        /// Grid data: the multiplicative margin α.
        margin: Option<f64>,
        trees: usize,
    },
}

impl FitReport {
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
            FitDetail::GridMaxEnt {
                projected_gradient,
                history,
                horizon,
            } => {
                r.objective_is =
                    Some("mean negative log-likelihood of the expert paths + λ/2‖θ‖²".into());
                r.projected_gradient = finite_value(*projected_gradient);
                r.history = Some(history.clone());
                r.horizon = Some(match horizon {
                    GridHorizon::Steps(h) => HorizonReport::Steps(*h),
                    GridHorizon::Factor(f) => HorizonReport::Rule(format!("{f} × expert moves")),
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

/// `Err` naming `field` unless `ok`.
pub(crate) fn check(ok: bool, field: &'static str, message: String) -> Result<(), TrainError> {
    if ok {
        Ok(())
    } else {
        Err(super::config_error(field, message))
    }
}

/// λ of a learner that needs λ > 0.
pub(crate) fn check_positive_lambda(lambda: Option<f64>, learner: &str) -> Result<(), TrainError> {
    match lambda {
        Some(l) => check(
            l.is_finite() && l > 0.0,
            "lambda",
            format!("{l} must be finite and > 0 for algorithm {learner}"),
        ),
        None => Ok(()),
    }
}

/// An iteration budget of at least 1.
pub(crate) fn check_iterations(iterations: usize) -> Result<(), TrainError> {
    check(iterations > 0, "iterations", "0: give at least 1".into())
}

/// A tolerance that is finite and ≥ 0.
pub(crate) fn check_tolerance(tolerance: f64) -> Result<(), TrainError> {
    check(
        tolerance.is_finite() && tolerance >= 0.0,
        "tolerance",
        format!("{tolerance} must be finite and ≥ 0"),
    )
}

/// A warm start of finite weights.
pub(crate) fn check_start(start: &Option<Vec<f64>>) -> Result<(), TrainError> {
    match start
        .as_ref()
        .and_then(|w| w.iter().find(|x| !x.is_finite()))
    {
        Some(x) => Err(super::config_error(
            "start",
            format!("{x}: weights must be finite"),
        )),
        None => Ok(()),
    }
}

/// Learners without a box (tabular MaxEnt, projection, LEARCH) refuse any box but
/// [`Bounds::free`] rather than ignore it.
pub(crate) fn require_free(bounds: &Bounds, learner: &str) -> Result<(), TrainError> {
    let free = bounds.lower.iter().all(|l| *l == f64::NEG_INFINITY)
        && bounds.upper.iter().all(|u| *u == f64::INFINITY);
    check(
        free,
        "bounds",
        format!("{learner} optimises over all weights: give Bounds::free"),
    )
}

/// The refusal of a checkpoint by a learner that cannot resume.
pub(crate) fn not_resumable(name: &str) -> TrainError {
    super::config_error(
        "resume",
        format!("algorithm {name} cannot continue from a checkpoint"),
    )
}

/// The refusal of examples planned elsewhere by a learner that needs them here.
pub(crate) fn not_planned(name: &str) -> TrainError {
    super::config_error(
        "algorithm",
        format!("{name}: distributed training runs bundle or subgradient (the learners whose data enter only through per-example planning)"),
    )
}
