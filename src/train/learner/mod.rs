//! The seam between the pipeline and the learners: each learner's own options, checked
//! ([`LearnerParams`], one arm per learner, so that an option a learner does not read cannot
//! be written), and one [`Fit`] that every run goes through — [`super::train`], the
//! distributed trainer ([`super::remote`]), DAgger and the objectworld benchmark.
//!
//! **Adding a learner**: a file here with its options (`Default`, `validate`) and its
//! `impl Fit`, one arm of [`LearnerParams`] (and of [`Algorithm`]), its detail in
//! [`FitDetail`], and its rows in [`FlatOptions`]' table of which learner reads which option. The pipeline prepares the examples ([`Examples`]) and builds the model from
//! the [`Fitted`] result; nothing else changes.

mod bundle;
mod checks;
mod flat;
mod learch;
mod maxent;
mod projection;
mod qp;
mod report;
mod subgradient;

pub(crate) use checks::*;
pub use report::{Certificate, FitDetail, FitReport};

pub use bundle::BundleOptions;
pub use flat::{default_algorithm, FlatOptions};
pub use learch::{
    LearchOptions, GRAPH_LEARCH_MARGIN, GRAPH_LEARCH_STEP, LEARCH_MARGIN, LEARCH_STEP,
};
pub use maxent::MaxEntOptions;
pub use projection::ProjectionOptions;
pub use qp::QpOptions;
pub use subgradient::SubgradientOptions;

use super::TrainError;
use crate::learn::bundle::BundleState;
use crate::learn::learch::LearchModel;
use crate::learn::maxent_waypoints::WaypointExample;
use crate::learn::{
    Algorithm, Bounds, GraphExample, GridExample, LearnerState, MaxOracle, Observer, TabularExample,
};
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
    /// The MMP bundle method (the default).
    Bundle(BundleOptions),
    /// The MMP subgradient method.
    Subgradient(SubgradientOptions),
    /// The MMP compact QP (Clarabel).
    Qp(QpOptions),
    #[serde(rename = "maxent")]
    /// Maximum causal entropy IRL.
    MaxEnt(MaxEntOptions),
    /// Abbeel & Ng's projection method (tabular data).
    Projection(ProjectionOptions),
    /// LEARCH with regression trees.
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

    /// Whether the learner has a regularisation weight λ (every learner but projection and
    /// LEARCH).
    pub fn has_lambda(&self) -> bool {
        !matches!(
            self,
            LearnerParams::Projection(_) | LearnerParams::Learch(_)
        )
    }

    /// The λ a fixed-λ run uses: the given one, else [`super::DEFAULT_LAMBDA`].
    pub fn lambda_value(&self) -> f64 {
        self.lambda().unwrap_or(super::DEFAULT_LAMBDA)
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
            LearnerParams::Learch(o) => o.iterations.unwrap_or(crate::train::DEFAULT_LEARCH_TREES),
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
            LearnerParams::Learch(o) => o.iterations = Some(iterations),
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
    /// Routes on graphs (weights: bias first), over the positive-cost box.
    Graph(&'a [GraphExample]),
    /// Examples planned elsewhere (the distributed trainer's shards): the learners whose
    /// data enter only through loss-augmented planning (bundle, batch subgradient).
    Planned(&'a dyn MaxOracle),
    /// Grid demonstrations as waypoints (a full path: waypoints on every cell), for latent
    /// MaxEnt ([`crate::learn::maxent_waypoints`]); over the positive-cost box.
    Waypoints(&'a [WaypointExample]),
}

impl<'a> Examples<'a> {
    /// The examples as the MMP learners see them: every kind but waypoints, which only
    /// latent MaxEnt reads (the MMP learners train on their completions instead).
    pub fn oracle(&self) -> Result<&dyn MaxOracle, TrainError> {
        match self {
            Examples::Grid(e) => Ok(e),
            Examples::Tabular(e) => Ok(e),
            Examples::Graph(e) => Ok(e),
            Examples::Planned(o) => Ok(*o),
            Examples::Waypoints(_) => Err(waypoints_need_maxent()),
        }
    }

    /// Number of examples.
    pub fn len(&self) -> usize {
        match self {
            Examples::Waypoints(e) => e.len(),
            _ => self.oracle().map_or(0, |o| o.n_examples()),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What a learner fits: the examples, the box of weights and the horizon.
#[derive(Clone, Copy)]
pub struct Problem<'a> {
    /// The examples.
    pub examples: Examples<'a>,
    /// The pipeline's box: the positive-cost box for grids (at the run's loss scale), all
    /// weights for tabular data.
    pub bounds: &'a Bounds,
    /// The run's horizon in steps: tabular examples are time-unrolled to it already unless
    /// the learner plans over it itself ([`Fit::own_horizon`]); grid MaxEnt's path length.
    pub horizon: Option<usize>,
}

/// A resumable learner's state, as a checkpoint holds it (serialised as the state itself;
/// read back by the checkpoint's learner, [`super::Checkpoint`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum LearnerSnapshot {
    /// The bundle method's state.
    Bundle(BundleState),
    /// The subgradient method's state.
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

    /// Fits the problem's examples over its box from the learner's start, reporting every
    /// iteration to `observer`, which may stop the fit.
    fn fit(&self, problem: Problem<'_>, observer: &mut dyn Observer) -> Result<Fitted, TrainError>;

    /// Continues a fit from `state` (a checkpoint's); the result equals an uninterrupted
    /// fit's. Learners that cannot resume (all but bundle and subgradient) refuse.
    fn resume(
        &self,
        _problem: Problem<'_>,
        _state: LearnerSnapshot,
        _observer: &mut dyn Observer,
    ) -> Result<Fitted, TrainError> {
        Err(not_resumable())
    }

    /// [`Fit::resume`] from `state` when given, else [`Fit::fit`].
    fn fit_from(
        &self,
        problem: Problem<'_>,
        state: Option<LearnerSnapshot>,
        observer: &mut dyn Observer,
    ) -> Result<Fitted, TrainError> {
        match state {
            Some(s) => self.resume(problem, s, observer),
            None => self.fit(problem, observer),
        }
    }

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
    /// The learned cost or reward model.
    pub cost: FittedCost,
    /// How the fit went.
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
