//! Training as one library call: dataset → examples → learner → [`Model`].
//!
//! ```no_run
//! use mmp::train::{read_dataset, train, TrainConfig};
//! use mmp::learn::Silent;
//!
//! let data = read_dataset("examples/tabular.json".as_ref())?;
//! let trained = train(&data, &TrainConfig::default(), &mut Silent)?;
//! trained.model.write("model.json".as_ref())?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! [`TrainConfig`] is typed and has the command line's defaults; [`TrainConfig::validate`]
//! checks every option against its range *and against the chosen learner and data* before
//! any work (an option the learner would ignore is an error). Iterative learners (bundle,
//! subgradient) report every iteration to the caller's [`Observer`], which may stop the run;
//! checkpoints are an observer too ([`CheckpointWriter`]), and [`train_from`] resumes one.

mod advice;
mod auto;
mod checkpoint;
mod config;
mod dataset;
mod error;
mod latent;
pub mod learner;
mod model_of;
pub mod remote;
mod run;
pub mod signed;
pub mod summary;
pub mod trees;

pub use advice::{Advice, POLICY_AGREEMENT_WARNING};
pub use dataset::read_dataset;
pub(crate) use dataset::read_tagged;
pub(crate) use error::config_error;
pub use error::TrainError;
pub(crate) use model_of::{fitted_model, grid_loss, tabular_loss};
pub use run::{train, train_from, HistoryPoint, SignSelection, Trained};
pub(crate) use run::{train_checked, Recording};

pub use crate::learn::Loss;
pub use auto::{
    held_out_units, selection_seconds, AutoSkip, LambdaChoice, AUTO_BUDGET_SECONDS, DEFAULT_LAMBDA,
    MIN_HELD_OUT_UNITS,
};
pub use checkpoint::{Checkpoint, CheckpointWriter, Checkpointing, Training, CHECKPOINT_FORMAT};
pub use config::{Algorithm, SelectConfig, TrainConfig};
pub use latent::DEFAULT_LATENT_ROUNDS;
pub use learner::{
    default_algorithm, BundleOptions, Certificate, Examples, Fit, FitDetail, FitReport, Fitted,
    FittedCost, FlatOptions, LearchOptions, LearnerParams, LearnerSnapshot, MaxEntOptions, Problem,
    ProjectionOptions, QpOptions, SubgradientOptions,
};
pub use trees::{default_trees, TreesChoice, DEFAULT_GRAPH_LEARCH_TREES, DEFAULT_LEARCH_TREES};

pub use crate::data::Dataset;
