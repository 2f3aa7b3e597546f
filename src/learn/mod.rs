//! Maximum Margin Planning learners (DESIGN §1).
//!
//! The objective over reward weights w ∈ W (a box, see [`Bounds`]) is
//!
//! ```text
//! c(w) = λ/2 ‖w‖² + (1/n) Σ_i β_i · max(0, max_{μ∈G_i} (F_i w + l_i)·μ − (F_i w)·μ_i)
//! ```
//!
//! Every example exposes only loss-augmented planning ([`MarginExample`]), so the same
//! learners run on tabular MDPs ([`TabularExample`]) and on grid maps ([`GridExample`]).
//! The bias of grid costs is the first weight and is regularised like the others.
//!
//! [`subgradient`] and [`qp`] are the paper's two solvers; [`maxent`] (maximum causal entropy
//! IRL) and [`projection`] (apprenticeship learning) work on the same tabular examples so that
//! methods can be compared on the same data.

/// `params()` and `fit()` of an iterative learner with a `resume(examples, bounds, state,
/// observer)`: `fit` resumes from the fresh state `$fresh`, built from the learner, the box
/// and the number of examples (the start of the box, [`Bounds::origin`]).
macro_rules! iterative_learner {
    ($learner:ty, $params:ty, $fitted:ty, |$s:ident, $b:ident, $n:ident| $fresh:expr) => {
        impl $learner {
            /// The parameters.
            pub fn params(&self) -> &$params {
                &self.params
            }

            /// Fits from the start of the box ([`Bounds::origin`]).
            pub fn fit<O: $crate::learn::MaxOracle + ?Sized>(
                &self,
                examples: &O,
                bounds: &$crate::learn::Bounds,
                observer: &mut dyn $crate::learn::Observer,
            ) -> Result<$fitted, $crate::learn::LearnError> {
                let ($s, $b, $n) = (self, bounds, examples.n_examples());
                let state = $fresh;
                self.resume(examples, bounds, state, observer)
            }
        }
    };
}
pub(crate) use iterative_learner;

mod algorithm;
mod bounds;
pub mod bundle;
mod example;
mod graph;
mod grid;
mod lbfgs;
pub mod learch;
mod loss;
pub mod maxent;
pub mod maxent_graph;
pub mod maxent_grid;
pub mod maxent_waypoints;
mod objective;
pub mod observe;
pub mod projection;
pub mod qp;
mod soft_paths;
pub mod state;
pub mod subgradient;
pub mod tree;

pub use algorithm::Algorithm;
pub use bounds::{Bounds, POSITIVITY_EPSILON};
pub use example::{
    demo_rows, empirical_start, expert_visitation, loss_vector, Demo, LossKind, PolicyGap,
    TabularExample,
};

pub use graph::{release_route_caches, GraphExample, GraphMap};
pub(crate) use grid::check_cell;
pub use grid::{check_path, GridExample, GridLoss, GridMap, GridMapError, PathError};
pub use loss::{Loss, DEFAULT_LOSS_SIGMA, LOSS_NAMES};
pub use objective::{evaluate, Evaluation, MaxOracle};
pub use observe::{Control, IterationRecord, Observer, Silent, Snapshot, StopReason};
pub use soft_paths::SoftPathFit;
pub use state::{BundleState, Incumbent, LearnerState, Plane};

use crate::mdp::MdpError;
use crate::plan::PlanError;
use thiserror::Error;

/// The result of loss-augmented planning for one example at weights w.
#[derive(Debug, Clone, PartialEq)]
pub struct Augmented {
    /// max_{μ∈G} (F w + l)·μ.
    pub value: f64,
    /// Fᵀμ* of the maximiser μ*.
    pub feature_counts: Vec<f64>,
    /// l·μ*, the loss of the loss-augmented solution.
    pub loss: f64,
}

/// One training example as the learners see it.
pub trait MarginExample: Sync {
    /// Weight dimension d.
    fn dim(&self) -> usize;
    /// Example weight β_i.
    fn weight(&self) -> f64;
    /// The expert's feature counts F_iᵀμ_i.
    fn expert_feature_counts(&self) -> &[f64];
    /// Loss-augmented planning at `w` (set `with_loss = false` for plain planning).
    fn plan(&self, w: &[f64], with_loss: bool) -> Result<Augmented, LearnError>;
}

/// A value that is not valid, located by its field path (`demos[2][5]`, `loss[3]`,
/// `trees[0].nodes[4]`): readers prefix it with where the value came from.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field}: {message}")]
#[non_exhaustive]
pub struct FieldError {
    /// The field at fault, as a path into the input (`demos[2][5]`).
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

impl FieldError {
    /// An error of `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        FieldError {
            field: field.into(),
            message: message.into(),
        }
    }
    /// As a learner error of example `example`.
    pub fn at(self, example: usize) -> LearnError {
        LearnError::Example {
            example,
            message: self.to_string(),
        }
    }
    /// The same error one level down: `prefix.field` (or `prefix[..]` for an index).
    pub fn within(self, prefix: &str) -> Self {
        let sep = if self.field.starts_with('[') { "" } else { "." };
        FieldError {
            field: format!("{prefix}{sep}{}", self.field),
            message: self.message,
        }
    }
}

/// Why learning failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LearnError {
    #[error("invalid parameter {name}: {message}")]
    /// A parameter out of range.
    Param {
        /// The parameter, by field name.
        name: &'static str,
        /// What is wrong with it.
        message: String,
    },
    #[error("the dataset has no examples")]
    /// No examples to learn from.
    NoExamples,
    #[error("example {example}: {message}")]
    /// One example cannot be learned from.
    Example {
        /// The example, in input order.
        example: usize,
        /// What is wrong with it.
        message: String,
    },
    #[error("example {example}: planning failed: {source}")]
    /// Planning an example failed.
    Plan {
        /// The example, in input order.
        example: usize,
        /// The planner's error.
        source: PlanError,
    },
    #[error("example {example}: {source}")]
    /// An example's MDP is not valid.
    Mdp {
        /// The example, in input order.
        example: usize,
        /// The MDP's error.
        source: MdpError,
    },
    #[error("weights diverged at iteration {iteration} (‖w‖ = {norm:e}); lower the step size")]
    /// The iterates grew without bound (a step too large).
    Diverged {
        /// The iteration at which it was detected.
        iteration: usize,
        /// ‖w‖ then.
        norm: f64,
    },
    #[error("QP solver: {status}; {advice}")]
    /// The QP solver did not solve the problem.
    Qp {
        /// Clarabel's status.
        status: String,
        /// What to do about it.
        advice: String,
    },
    #[error("{message}")]
    /// The objective is unbounded below on an example (e.g. a cost that can be driven to −∞).
    Unbounded {
        /// The example, in input order.
        example: usize,
        /// Why.
        message: String,
    },
    #[error("stopped by the caller after iteration {0}")]
    /// The observer stopped the run after this many iterations.
    Interrupted(usize),
}

impl LearnError {
    /// Attaches the example index to per-example errors.
    pub fn at(self, i: usize) -> Self {
        match self {
            LearnError::Plan { source, .. } => LearnError::Plan { example: i, source },
            LearnError::Example { message, .. } => LearnError::Example {
                example: i,
                message,
            },
            LearnError::Mdp { source, .. } => LearnError::Mdp { example: i, source },
            LearnError::Unbounded { message, .. } => LearnError::Unbounded {
                example: i,
                message,
            },
            e => e,
        }
    }
}

/// The checks shared by the iterative MMP learners: λ finite and > 0, at least one
/// iteration, a finite tolerance ≥ 0.
pub(crate) fn check_common(
    lambda: f64,
    iterations: usize,
    tolerance: f64,
) -> Result<(), LearnError> {
    let bad = |name, message: String| Err(LearnError::Param { name, message });
    if !(lambda.is_finite() && lambda > 0.0) {
        return bad("lambda", format!("{lambda} must be finite and > 0"));
    }
    if iterations == 0 {
        return bad("iterations", "must be at least 1".into());
    }
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return bad("tolerance", format!("{tolerance} must be finite and ≥ 0"));
    }
    Ok(())
}

/// Checks that there are examples, all of one dimension, matching a valid box of that
/// dimension; returns the dimension d.
pub(crate) fn check_shapes<O: MaxOracle + ?Sized>(
    examples: &O,
    bounds: &Bounds,
) -> Result<usize, LearnError> {
    let n = examples.n_examples();
    if n == 0 {
        return Err(LearnError::NoExamples);
    }
    bounds.validate()?;
    let d = examples.example_dim(0);
    if let Some(i) = (0..n).find(|&i| examples.example_dim(i) != d) {
        return Err(LearnError::Example {
            example: i,
            message: format!(
                "has {} features, example 0 has {d}",
                examples.example_dim(i)
            ),
        });
    }
    if bounds.dim() != d {
        return Err(LearnError::Param {
            name: "bounds",
            message: format!("dimension {} ≠ feature dimension {d}", bounds.dim()),
        });
    }
    Ok(d)
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
