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

mod auto;
mod checkpoint;
mod config;
mod latent;
pub mod learner;
pub mod remote;
pub mod summary;

pub use auto::{
    held_out_units, selection_seconds, AutoSkip, LambdaChoice, AUTO_BUDGET_SECONDS, DEFAULT_LAMBDA,
    MIN_HELD_OUT_UNITS,
};
pub use checkpoint::{Checkpoint, CheckpointWriter, Checkpointing, Training, CHECKPOINT_FORMAT};
pub use config::{Algorithm, LossChoice, SelectConfig, TrainConfig, DEFAULT_LOSS_SIGMA};
pub use latent::DEFAULT_LATENT_ROUNDS;
pub use learner::{
    BundleOptions, Certificate, Examples, Fit, FitDetail, FitReport, Fitted, FittedCost,
    FlatOptions, LearchOptions, LearnerParams, LearnerSnapshot, MaxEntOptions, Problem,
    ProjectionOptions, QpOptions, SubgradientOptions,
};

use crate::data::GridDataset;
use crate::io::IoError;
use crate::learn::{Control, IterationRecord, Observer, StopReason};
use crate::learn::{
    Demo, GridLoss, LearnError, LossKind, PolicyGap, TabularExample, POSITIVITY_EPSILON,
};
use crate::model::{CostModel, LossSpec, Model, ModelKind, Origin};
use crate::report::HorizonReport;
use serde_json::json;
use std::path::Path;
use std::time::Instant;
use thiserror::Error;

/// Something worth saying before a run ([`Dataset::advice`]).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Advice {
    #[error("example {example}: the demonstrations stop after at most {steps} steps without reaching a terminal, but the discount gives the later steps {:.0}% of the flow, so the expert's visitation is under-counted; train with horizon {steps} (steps) on the {steps}-step time-unrolled MDP", 100.0 * tail)]
    TruncatedDemos {
        example: usize,
        steps: usize,
        /// γ^T, the share of the discounted flow after the demonstrations end.
        tail: f64,
    },
    #[error("the QP has about {variables} variables (one per state of every example) and may take minutes and gigabytes; algorithm bundle reaches the same optimum, with a certified gap, in seconds (Ctrl-C stops the solve)")]
    LargeQp { variables: usize },
    /// After training: the learned reward's greedy policy disagrees with most demonstrated
    /// actions of an example ([`Trained::advice`]).
    #[error("example {example}: only {:.1}% of the demonstrated actions are optimal under the learned reward, so the model disagrees with most of the demonstrations; {}", 100.0 * agreement, if *selected { "λ was already chosen by cross-validation: try the action loss, other features, or the maxent learner" } else { "try choosing λ by cross-validation (select), a smaller λ, or the action loss" })]
    PolicyDisagrees {
        example: usize,
        agreement: f64,
        /// Whether λ was chosen by cross-validation already.
        selected: bool,
    },
}

/// Below this share of optimal demonstrated actions [`Trained::advice`] warns.
pub const POLICY_AGREEMENT_WARNING: f64 = 0.5;

impl Trained {
    /// Records where λ came from, here and in the model's `training.lambda_choice`.
    pub(crate) fn set_lambda_choice(&mut self, choice: LambdaChoice) {
        self.model.training.lambda_choice = Some(choice.tag().to_string());
        self.lambda_choice = choice;
    }

    /// What a user should know about the trained model: tabular examples whose demonstrated
    /// actions are mostly not optimal under the learned reward (agreement below
    /// [`POLICY_AGREEMENT_WARNING`]).
    pub fn advice(&self) -> Vec<Advice> {
        let selected = matches!(self.lambda_choice, LambdaChoice::Selected { .. });
        let gaps = self.model.training.expert_policy_gap.as_deref();
        gaps.into_iter()
            .flatten()
            .enumerate()
            .filter_map(|(example, g)| {
                let agreement = g.agreement;
                (agreement < POLICY_AGREEMENT_WARNING).then_some(Advice::PolicyDisagrees {
                    example,
                    agreement,
                    selected,
                })
            })
            .collect()
    }
}

pub use crate::data::Dataset;

/// What training needs to know of a dataset beyond its contents.
impl Dataset {
    /// What a user should know before training `config` on this data (the run goes ahead
    /// either way): demonstrations cut short where `--horizon` is the right model, and a QP
    /// that will take minutes.
    pub fn advice(&self, config: &TrainConfig) -> Vec<Advice> {
        let mut out = Vec::new();
        if let (Dataset::Tabular(t), None) = (self, config.horizon) {
            for (example, steps, tail) in t.truncated_demos() {
                out.push(Advice::TruncatedDemos {
                    example,
                    steps,
                    tail,
                });
            }
        }
        if config.algorithm() == Algorithm::Qp {
            let variables = self.qp_variables();
            if variables > 50_000 {
                out.push(Advice::LargeQp { variables });
            }
        }
        out
    }
}

/// The two dataset formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum DatasetFormat {
    Grid,
    Tabular,
}

/// Reads a dataset file once: its bytes and the format its `format` field names.
pub(crate) fn read_tagged(path: &Path) -> Result<(Vec<u8>, DatasetFormat), IoError> {
    let bytes = crate::io::read_bytes(path)?;
    let v: serde_json::Value = crate::io::parse_json(&bytes, path)?;
    let invalid = |message: String| IoError::Invalid {
        path: path.to_path_buf(),
        field: "format".into(),
        message,
    };
    let format = match v.get("format").and_then(|f| f.as_str()) {
        Some("mmp-grid/1") => DatasetFormat::Grid,
        Some("mmp-tabular/1") => DatasetFormat::Tabular,
        Some(other) => {
            return Err(invalid(format!(
                "unknown format \"{other}\" (expected \"mmp-grid/1\" or \"mmp-tabular/1\")"
            )))
        }
        None => {
            return Err(invalid(
                "missing field \"format\" (expected \"mmp-grid/1\" or \"mmp-tabular/1\")".into(),
            ))
        }
    };
    Ok((bytes, format))
}

/// Reads a grid manifest (`mmp-grid/1`) or a tabular dataset (`mmp-tabular/1`), told apart
/// by their `format` field.
pub fn read_dataset(path: &Path) -> Result<Dataset, IoError> {
    let (bytes, format) = read_tagged(path)?;
    Ok(match format {
        DatasetFormat::Grid => Dataset::Grid(crate::io::grid::parse_grid(&bytes, path)?),
        DatasetFormat::Tabular => {
            Dataset::Tabular(crate::io::tabular::parse_tabular(&bytes, path)?)
        }
    })
}

/// Why training failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum TrainError {
    /// An option out of range, or one the chosen learner or data would ignore.
    #[error("{option}: {message}")]
    Config {
        option: &'static str,
        message: String,
    },
    /// A learner's failure on one grid path, located in the dataset.
    #[error("maps[{map}].paths[{path}]: {message}")]
    Path {
        map: usize,
        path: usize,
        message: String,
    },
    #[error(transparent)]
    Learn(#[from] LearnError),
    /// A checkpoint that does not fit this dataset or configuration.
    #[error("checkpoint: {field}: {message}")]
    Checkpoint {
        field: &'static str,
        message: String,
    },
    #[error(transparent)]
    Io(#[from] IoError),
    /// A waypoint demonstration that cannot be completed (e.g. an unreachable waypoint).
    #[error("maps[{map}].waypoints[{demo}]: {message}")]
    Waypoints {
        map: usize,
        demo: usize,
        message: String,
    },
}

fn config_error(option: &'static str, message: impl Into<String>) -> TrainError {
    TrainError::Config {
        option,
        message: message.into(),
    }
}

/// One point of the convergence history: iteration, objective at w_t, best objective so
/// far, the certified lower bound, mean loss-augmented loss at w_t and the planning calls
/// made so far.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct HistoryPoint {
    pub iteration: usize,
    pub objective: f64,
    pub best_objective: f64,
    pub lower_bound: f64,
    pub mean_loss: f64,
    pub oracle_calls: u64,
}

/// The outcome of [`train`].
#[derive(Debug, Clone)]
pub struct Trained {
    pub model: Model,
    /// Per-iteration history of the iterative learners (empty for the others).
    pub history: Vec<HistoryPoint>,
    /// Why the learner stopped (`Iterations` for learners without a stopping rule).
    pub stop: StopReason,
    /// The cross-validation table when λ was selected.
    pub selection: Option<crate::select::Selection>,
    /// Where the model's λ came from.
    pub lambda_choice: LambdaChoice,
    pub seconds: f64,
}

/// Records the history (and whether the caller asked to stop) and forwards to the caller's
/// observer.
struct Recording<'a> {
    inner: &'a mut dyn Observer,
    history: Vec<HistoryPoint>,
    stopped: bool,
}

impl Observer for Recording<'_> {
    fn observe(&mut self, r: &IterationRecord) -> Control {
        self.history.push(HistoryPoint {
            iteration: r.iteration,
            objective: r.objective,
            best_objective: r.best_objective,
            lower_bound: r.lower_bound,
            mean_loss: r.mean_loss,
            oracle_calls: r.oracle_calls,
        });
        let c = self.inner.observe(r);
        self.stopped |= c == Control::Stop;
        c
    }
    fn poll(&mut self) -> Control {
        let c = self.inner.poll();
        self.stopped |= c == Control::Stop;
        c
    }
}

/// Trains a model on `dataset` with `config` (validated first); `observer` sees every
/// iteration of the iterative learners and may stop them.
pub fn train(
    dataset: &Dataset,
    config: &TrainConfig,
    observer: &mut dyn Observer,
) -> Result<Trained, TrainError> {
    train_from(dataset, config, None, observer)
}

/// [`train`], continuing from `checkpoint` when given (written by [`CheckpointWriter`] with
/// the same dataset and configuration, except the iteration budget): the result equals that
/// of an uninterrupted run.
pub fn train_from(
    dataset: &Dataset,
    config: &TrainConfig,
    checkpoint: Option<Checkpoint>,
    observer: &mut dyn Observer,
) -> Result<Trained, TrainError> {
    config.validate(dataset)?;
    if let Some(ck) = &checkpoint {
        ck.check_config(config)?;
    }
    let run = move || -> Result<Trained, TrainError> {
        if let Dataset::Grid(g) = dataset {
            if g.has_waypoints() {
                if checkpoint.is_some() {
                    return Err(config_error(
                        "resume",
                        "waypoint demonstrations are completed anew each round; checkpoints of them cannot be resumed",
                    ));
                }
                let mut t = latent::train_latent(g, config, observer)?;
                t.set_lambda_choice(match config.learner.lambda() {
                    Some(_) => LambdaChoice::Given,
                    None => LambdaChoice::Default(AutoSkip::Waypoints),
                });
                return Ok(t);
            }
        }
        let (select, choice) = match auto::plan(dataset, config) {
            auto::LambdaPlan::Fixed(lambda, choice) => {
                let fixed = TrainConfig {
                    learner: config.learner.with_lambda(lambda),
                    ..config.clone()
                };
                let mut t = train_checked(dataset, &fixed, checkpoint, observer)?;
                t.set_lambda_choice(choice);
                return Ok(t);
            }
            auto::LambdaPlan::Select(select, choice) => (select, choice),
        };
        let params = crate::select::SelectParams {
            lambdas: select.lambdas.clone(),
            // a given loss scale is kept (only λ·ℓ matters)
            loss_scales: select
                .loss_scales
                .clone()
                .or_else(|| config.loss_scale.map(|s| vec![s])),
            folds: select.folds,
            learner: config.selection_learner(),
        };
        let selection = match dataset {
            Dataset::Grid(ds) => params
                .select_grid_observed(ds, grid_loss(config), observer)
                .map_err(|e| locate(ds, e))?,
            Dataset::Tabular(ds) => params.select_tabular_observed(
                ds,
                tabular_loss(config),
                config.horizon,
                observer,
            )?,
        };
        let chosen = selection.chosen();
        let final_config = TrainConfig {
            learner: config.learner.with_lambda(chosen.lambda),
            loss_scale: Some(chosen.loss_scale),
            select: None,
            ..config.clone()
        };
        let mut t = train_checked(dataset, &final_config, checkpoint, observer)?;
        t.model.training.selection = serde_json::to_value(&selection).ok();
        t.selection = Some(selection);
        t.set_lambda_choice(choice);
        Ok(t)
    };
    match config.threads {
        // a pool of this call's own: the thread count holds for this run only, and
        // `threads` may differ from call to call in one process
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| config_error("threads", format!("{n}: {e}")))?
            .install(run),
        None => run(),
    }
}

pub(crate) fn grid_loss(c: &TrainConfig) -> GridLoss {
    match c.loss {
        Some(LossChoice::Smoothed) => GridLoss::Smoothed {
            sigma: c.loss_sigma_value(),
        },
        _ => GridLoss::State,
    }
}

pub(crate) fn tabular_loss(c: &TrainConfig) -> Option<LossKind> {
    match c.loss {
        Some(LossChoice::State) => Some(LossKind::State),
        Some(LossChoice::Action) => Some(LossKind::Action),
        _ => None,
    }
}

/// How far the demonstrated actions of each example are from optimal under the model's
/// reward, on the original (not unrolled) MDPs; errors name example `first + i`.
fn policy_gaps(
    model: &Model,
    original: &[TabularExample],
    demos: &[&[Demo]],
    first: usize,
) -> Result<Vec<PolicyGap>, TrainError> {
    original
        .iter()
        .zip(demos)
        .enumerate()
        .map(|(i, (e, d))| {
            let reward = model.tabular_reward(e.features());
            Ok(e.policy_gap_for(&reward, d)
                .map_err(|err| err.at(first + i))?)
        })
        .collect()
}

/// The loss recorded in a grid model.
fn grid_spec(c: &TrainConfig) -> LossSpec {
    LossSpec {
        kind: c.loss.map_or("state", LossChoice::name).into(),
        scale: c.loss_scale.unwrap_or(1.0),
    }
}

/// The loss recorded in a tabular model (the dataset's unless the config overrides it).
fn tabular_spec(c: &TrainConfig, loss: LossKind, loss_scale: f64) -> LossSpec {
    LossSpec {
        kind: tabular_loss(c).unwrap_or(loss).name().into(),
        scale: c.loss_scale.unwrap_or(loss_scale),
    }
}

/// Tabular features have no names in the file: f0, f1, …
fn tabular_feature_names(d: usize) -> Vec<String> {
    (0..d).map(|j| format!("f{j}")).collect()
}

/// A learner's per-example error on a grid dataset, located as `maps[k].paths[p]`.
fn locate(ds: &GridDataset, e: LearnError) -> TrainError {
    locate_with(e, |i| ds.example_origin(i))
}

/// A per-example learner error as `maps[k].paths[p]` where `origin(example)` knows the map
/// and path; other errors (and examples it does not know) as they are.
fn locate_with(e: LearnError, origin: impl Fn(usize) -> Option<(usize, usize)>) -> TrainError {
    let (example, message) = match &e {
        LearnError::Example { example, message } => (*example, message.clone()),
        LearnError::Plan { example, source } => (*example, format!("planning failed: {source}")),
        _ => return e.into(),
    };
    match origin(example) {
        Some((map, path)) => TrainError::Path { map, path, message },
        None => e.into(),
    }
}

/// The model of a fit: the learner's cost model, its objective, iterations and report.
pub(crate) fn fitted_model(
    c: &TrainConfig,
    kind: ModelKind,
    feature_names: Vec<String>,
    fitted: Fitted,
    loss: LossSpec,
    connectivity: Option<u32>,
) -> Model {
    let mut model = Model::linear(
        kind,
        feature_names,
        fitted.cost.weights(),
        Origin::Learner(c.algorithm()),
        c.lambda_value(),
        connectivity,
        loss,
    );
    model.objective = fitted.report.objective;
    model.iterations = fitted.report.iterations;
    model.training = fitted.report.training_report();
    if let FittedCost::Learch(m) = fitted.cost {
        model.cost = CostModel::Learch(m);
    }
    model
}

/// `x` as JSON, or `null` when it is not finite (JSON has no infinities).
pub fn finite_or_null(x: f64) -> serde_json::Value {
    if x.is_finite() {
        json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// The learner state to continue from: the checkpoint's, checked against data with `dim`
/// weights and `n` examples.
fn resume_state(
    checkpoint: Option<Checkpoint>,
    dim: usize,
    n: usize,
) -> Result<Option<LearnerSnapshot>, TrainError> {
    checkpoint.map(|ck| ck.state_for(dim, n)).transpose()
}

/// Trains with a validated configuration and fixed λ and loss (no selection): prepares the
/// examples, fits them through the learner's [`Fit`] and builds the model.
fn train_checked(
    dataset: &Dataset,
    c: &TrainConfig,
    checkpoint: Option<Checkpoint>,
    observer: &mut dyn Observer,
) -> Result<Trained, TrainError> {
    let start = Instant::now();
    let mut rec = Recording {
        inner: observer,
        history: Vec::new(),
        stopped: false,
    };
    let learner = c.learner.as_fit();
    let (model, stop) = match dataset {
        Dataset::Grid(ds) => {
            let scale = c.loss_scale.unwrap_or(1.0);
            let examples = ds
                .examples(grid_loss(c), scale)
                .map_err(|e| locate(ds, e))?;
            let bounds = ds.bounds(scale, POSITIVITY_EPSILON);
            let problem = Problem {
                examples: Examples::Grid(&examples),
                bounds: &bounds,
                horizon: c.horizon,
            };
            let resume = resume_state(checkpoint, bounds.dim(), examples.len())?;
            let fitted = learner
                .fit(problem, resume, &mut rec)
                .map_err(|e| match e {
                    TrainError::Learn(l) => locate(ds, l),
                    e => e,
                })?;
            let spec = if learner.records_loss(problem.examples) {
                grid_spec(c)
            } else {
                LossSpec {
                    kind: "none".into(),
                    scale: 0.0,
                }
            };
            let stop = fitted.report.stop;
            let conn = Some(ds.connectivity.count());
            let mut model = fitted_model(
                c,
                ModelKind::Grid,
                ds.feature_names.clone(),
                fitted,
                spec,
                conn,
            );
            model.training.examples = Some(examples.len());
            model.training.maps = Some(ds.maps.len());
            (model, stop)
        }
        Dataset::Tabular(ds) => {
            let kind = tabular_loss(c);
            let original = ds.examples(kind, c.loss_scale)?;
            // every learner but one that plans over the horizon itself (MaxEnt) trains on
            // the time-unrolled MDP
            let unrolled = match c.horizon {
                Some(h) if !learner.own_horizon() => {
                    Some(ds.unrolled_examples(kind, c.loss_scale, h)?)
                }
                _ => None,
            };
            let examples: &[TabularExample] = unrolled.as_deref().unwrap_or(&original);
            let bounds = ds.bounds();
            let problem = Problem {
                examples: Examples::Tabular(examples),
                bounds: &bounds,
                horizon: c.horizon,
            };
            let resume = resume_state(checkpoint, bounds.dim(), examples.len())?;
            let fitted = learner.fit(problem, resume, &mut rec)?;
            let stop = fitted.report.stop;
            let spec = tabular_spec(c, ds.loss, ds.loss_scale);
            let names = tabular_feature_names(bounds.dim());
            let mut model = fitted_model(c, ModelKind::Tabular, names, fitted, spec, None);
            model.training.examples = Some(examples.len());
            model.training.horizon = c.horizon.map(HorizonReport::Steps);
            // how far the demonstrated actions are from optimal under the learned reward
            // (on the original MDP: the reward is stationary)
            let demos: Vec<&[Demo]> = ds.examples.iter().map(|r| r.demos.as_slice()).collect();
            let gaps = policy_gaps(&model, &original, &demos, 0)?;
            model.training.expert_policy_gap = Some(gaps);
            (model, stop)
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    let stop = if rec.stopped {
        StopReason::Interrupted
    } else {
        stop
    };
    let mut model = model;
    model.training.seconds = Some(seconds);
    Ok(Trained {
        model,
        history: rec.history,
        stop,
        selection: None,
        lambda_choice: LambdaChoice::Given,
        seconds,
    })
}
