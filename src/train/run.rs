//! A training run: λ chosen or fixed, the examples prepared, the learner fitted through its
//! [`Fit`](super::Fit), the model built.

use super::auto::{self, AutoSkip, LambdaChoice};
use super::model_of::*;
use super::{
    config_error, latent, Checkpoint, Dataset, Examples, Problem, TrainConfig, TrainError,
};
use crate::learn::maxent_grid::GridHorizon;
use crate::learn::POSITIVITY_EPSILON;
use crate::learn::{
    Algorithm, Control, Demo, IterationRecord, Observer, StopReason, TabularExample,
};
use crate::model::{LossSpec, Model, ModelKind};
use crate::report::HorizonReport;
use std::time::Instant;

/// One point of the convergence history: iteration, objective at w_t, best objective so
/// far, the certified lower bound, mean loss-augmented loss at w_t and the planning calls
/// made so far.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct HistoryPoint {
    /// Iteration t (from 1).
    pub iteration: usize,
    /// c(w_t).
    pub objective: f64,
    /// The best objective so far.
    pub best_objective: f64,
    /// The certified lower bound so far (−∞ before one).
    pub lower_bound: f64,
    /// Mean loss of the loss-augmented plans at w_t.
    pub mean_loss: f64,
    /// Loss-augmented planning calls so far.
    pub oracle_calls: u64,
}

/// The outcome of [`train`].
#[derive(Debug, Clone)]
pub struct Trained {
    /// The trained model.
    pub model: Model,
    /// Per-iteration history of the iterative learners (empty for the others).
    pub history: Vec<HistoryPoint>,
    /// Why the learner stopped (`Iterations` for learners without a stopping rule).
    pub stop: StopReason,
    /// The cross-validation table when λ was selected.
    pub selection: Option<crate::select::Selection>,
    /// Where the model's λ came from.
    pub lambda_choice: LambdaChoice,
    /// LEARCH: where the number of trees came from (`None` for the other learners).
    pub trees_choice: Option<super::TreesChoice>,
    /// How cross-validation chose the weights' signs, when it did.
    pub signs: Option<SignSelection>,
    /// Wall-clock seconds of the run.
    pub seconds: f64,
}

/// Records the history (and whether the caller asked to stop) and forwards to the caller's
/// observer.
pub(crate) struct Recording<'a> {
    pub(crate) inner: &'a mut dyn Observer,
    pub(crate) history: Vec<HistoryPoint>,
    pub(crate) stopped: bool,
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
    if config.signed_weights == Some(true) {
        return super::signed::train_signed(dataset, config, |d, c| {
            train_validated(d, c, checkpoint, observer)
        });
    }
    train_validated(dataset, config, checkpoint, observer)
}

/// [`train_from`] after its checks, the weights' signs not given as signed: nonnegative, or
/// chosen with λ by cross-validation.
fn train_validated(
    dataset: &Dataset,
    config: &TrainConfig,
    checkpoint: Option<Checkpoint>,
    observer: &mut dyn Observer,
) -> Result<Trained, TrainError> {
    let run = move || -> Result<Trained, TrainError> {
        if dataset.has_waypoints() {
            if checkpoint.is_some() {
                return Err(config_error(
                    "resume",
                    "waypoint demonstrations are completed anew each round; checkpoints of them cannot be resumed",
                ));
            }
            let mut t = latent::train_latent(dataset, config, observer)?;
            t.set_lambda_choice(match (config.learner.lambda(), config.algorithm()) {
                (Some(_), _) => LambdaChoice::Given,
                (None, a @ Algorithm::MaxEnt) => LambdaChoice::Default(AutoSkip::Learner(a)),
                (None, _) => LambdaChoice::Default(AutoSkip::Waypoints),
            });
            return Ok(t);
        }
        if let crate::train::LearnerParams::Learch(o) = &config.learner {
            return train_learch(dataset, config, o, checkpoint, observer);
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
        let automatic = matches!(choice, LambdaChoice::Selected { automatic: true });
        let mut selection = select_on(&params, dataset, config, observer)?;
        // the weights' signs too, when not given: the same cross-validation (the same
        // folds) on the complement features; signed weights are kept when their score is
        // lower by more than one standard error of the folds' paired differences (the
        // one-standard-error rule, for the model with twice the weights)
        let mut signs = None;
        let mut expansion = None;
        if auto::chooses_signs(dataset, config, &select, automatic) {
            let (expanded, complements) = super::signed::expand(dataset)?;
            let signed = select_on(&params, &expanded, config, observer)?;
            let choice = SignSelection::of(selection.chosen(), signed.chosen());
            if choice.signed {
                selection = signed;
                expansion = Some((expanded, complements));
            }
            signs = Some(choice);
        }
        let chosen = selection.chosen();
        let final_config = TrainConfig {
            learner: config.learner.with_lambda(chosen.lambda),
            loss_scale: Some(chosen.loss_scale),
            select: None,
            signed_weights: signs.map(|s| s.signed).or(config.signed_weights),
            ..config.clone()
        };
        let mut t = match &expansion {
            Some((expanded, complements)) => super::signed::train_expanded(
                dataset,
                expanded,
                complements,
                &final_config,
                |d, c| train_checked(d, c, checkpoint, observer),
            )?,
            None => train_checked(dataset, &final_config, checkpoint, observer)?,
        };
        t.model.training.selection = serde_json::to_value(&selection).ok();
        t.model.training.sign_selection = signs.and_then(|s| serde_json::to_value(s).ok());
        t.selection = Some(selection);
        t.signs = signs;
        t.set_lambda_choice(choice);
        Ok(t)
    };
    let result = match config.threads {
        // a pool of this call's own: the thread count holds for this run only, and
        // `threads` may differ from call to call in one process
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| config_error("threads", format!("{n}: {e}")))?
            .install(run),
        None => run(),
    };
    if let Dataset::Graph(_) = dataset {
        // the planning threads' per-graph costs and landmarks (~0.3 GB on a 1 M-node
        // network) are not kept past the run
        crate::learn::release_route_caches();
    }
    result
}

/// The cross-validation of `params` on `dataset` (errors located in it).
fn select_on(
    params: &crate::select::SelectParams,
    dataset: &Dataset,
    config: &TrainConfig,
    observer: &mut dyn Observer,
) -> Result<crate::select::Selection, TrainError> {
    Ok(match dataset {
        Dataset::Grid(ds) => params
            .select_grid_observed(ds, grid_loss(config), observer)
            .map_err(|e| locate(ds, e))?,
        Dataset::Tabular(ds) => {
            params.select_tabular_observed(ds, tabular_loss(config), config.horizon, observer)?
        }
        Dataset::Graph(ds) => params
            .select_graph_observed(ds, observer)
            .map_err(|e| locate_route(ds, e))?,
    })
}

/// How cross-validation chose the weights' signs (grid and graph data, when
/// [`TrainConfig::signed_weights`] is `None` and λ is chosen by cross-validation): the
/// best mean held-out score with weights of either sign and with nonnegative ones, on the
/// same folds, and the standard error of their paired per-fold difference.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SignSelection {
    /// Whether weights of either sign were chosen: their score is lower than the box's by
    /// more than `difference_se`.
    pub signed: bool,
    /// The best score with weights of either sign.
    pub signed_score: f64,
    /// The best score with nonnegative weights.
    pub nonnegative_score: f64,
    /// The standard error of the mean of d_k = nonnegative_k − signed_k over the folds k,
    /// s_d/√K.
    pub difference_se: f64,
}

impl SignSelection {
    /// The choice between the best trials of the two selections (the one-standard-error
    /// rule: the box unless signed weights are better by more than the standard error).
    pub fn of(nonnegative: &crate::select::Trial, signed: &crate::select::Trial) -> Self {
        let d: Vec<f64> = nonnegative
            .fold_scores
            .iter()
            .zip(&signed.fold_scores)
            .map(|(n, s)| n - s)
            .collect();
        let k = d.len() as f64;
        let mean = d.iter().sum::<f64>() / k.max(1.0);
        let se = if d.len() > 1 {
            (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (k - 1.0)).sqrt() / k.sqrt()
        } else {
            0.0
        };
        SignSelection {
            // strictly more, beyond rounding: one fold better alone (d = (δ, 0, …, 0))
            // has mean = s_d/√K = δ/K exactly
            signed: mean > se * (1.0 + 1e-9) + 1e-12,
            signed_score: signed.score,
            nonnegative_score: nonnegative.score,
            difference_se: se,
        }
    }
}

/// LEARCH: its number of trees and step as given, or chosen first ([`super::trees`]); the
/// choice's time is included in the run's.
fn train_learch(
    dataset: &Dataset,
    config: &TrainConfig,
    o: &crate::train::LearchOptions,
    checkpoint: Option<Checkpoint>,
    observer: &mut dyn Observer,
) -> Result<Trained, TrainError> {
    let started = std::time::Instant::now();
    let mut o = o.clone();
    // the linear learner that made the base, for the trees' choice to refit it per fold
    let mut base_learner = None;
    if let (Dataset::Graph(_), None) = (dataset, &o.base) {
        // on graphs the trees boost on the default linear model (λ as `train` decides it)
        // nonnegative: the base multiplies the trees' exp(·), so it must stay positive
        // everywhere, not only on the training range
        let linear = TrainConfig {
            learner: crate::train::LearnerParams::default(),
            signed_weights: Some(false),
            ..config.clone()
        };
        let lin = train_from(
            dataset,
            &linear,
            None,
            &mut crate::select::PollOnly(observer),
        )?;
        o.base = Some(lin.model.theta());
        base_learner = Some(TrainConfig {
            learner: crate::train::LearnerParams::Bundle(crate::train::BundleOptions {
                lambda: Some(lin.model.lambda),
                ..Default::default()
            }),
            ..config.clone()
        });
    }
    let o = &o;
    let (trees, step, choice) = match o.iterations {
        Some(n) => (
            n,
            o.step_for(matches!(dataset, Dataset::Graph(_))),
            super::TreesChoice::Given,
        ),
        None => {
            let refit = base_learner.as_ref().map(|linear: &TrainConfig| {
                move |data: &Dataset, obs: &mut dyn Observer| {
                    train_from(data, linear, None, obs).map(|t| t.model.theta())
                }
            });
            let refit = refit.as_ref().map(|f| f as &super::trees::BaseFit<'_>);
            super::trees::choose(dataset, config, o, refit, observer).map_err(|e| match e {
                TrainError::Learn(e) => locate_in(dataset, e),
                e => e,
            })?
        }
    };
    let mut chosen = o.clone();
    chosen.iterations = Some(trees);
    chosen.step = Some(step);
    let fixed = TrainConfig {
        learner: crate::train::LearnerParams::Learch(chosen),
        ..config.clone()
    };
    let mut t = train_checked(dataset, &fixed, checkpoint, observer)?;
    // the choice's time included
    t.seconds = started.elapsed().as_secs_f64();
    t.set_lambda_choice(LambdaChoice::Default(AutoSkip::Learner(config.algorithm())));
    t.model.training.trees_choice = Some(choice.tag().to_string());
    if let super::TreesChoice::Selected(s) = &choice {
        t.model.training.tree_selection = serde_json::to_value(s).ok();
    }
    t.trees_choice = Some(choice);
    Ok(t)
}

/// Trains with a validated configuration and fixed λ and loss (no selection): prepares the
/// examples, fits them through the learner's [`Fit`] and builds the model.
pub(crate) fn train_checked(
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
        Dataset::Grid(ds) if ds.has_waypoints() => {
            // latent MaxEnt (train_latent sends only MaxEnt here): paths and waypoints alike
            let horizon = match c.horizon {
                Some(h) => GridHorizon::Steps(h),
                None => GridHorizon::Factor(2.0),
            };
            let (examples, origins) = ds.waypoint_examples(horizon)?;
            let bounds = ds.bounds(0.0, POSITIVITY_EPSILON);
            let problem = Problem {
                examples: Examples::Waypoints(&examples),
                bounds: &bounds,
                horizon: c.horizon,
            };
            if checkpoint.is_some() {
                return Err(config_error("resume", "latent MaxEnt cannot resume"));
            }
            let fitted = learner.fit(problem, &mut rec).map_err(|e| match e {
                TrainError::Learn(crate::learn::LearnError::Example { example, message }) => {
                    match origins.get(example) {
                        Some(o) => o.error(message),
                        None => crate::learn::LearnError::Example { example, message }.into(),
                    }
                }
                e => e,
            })?;
            grid_model(c, ds, fitted, LossSpec::default(), examples.len())
        }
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
            let fitted = fit_located(learner, dataset, problem, checkpoint, &mut rec)?;
            let spec = if learner.records_loss(problem.examples) {
                grid_spec(c)
            } else {
                LossSpec::default()
            };
            grid_model(c, ds, fitted, spec, examples.len())
        }
        Dataset::Graph(ds) => {
            let scale = c.loss_scale.unwrap_or(1.0);
            let examples = ds.examples(scale).map_err(|e| locate_route(ds, e))?;
            let bounds = ds.bounds(scale, POSITIVITY_EPSILON);
            let problem = Problem {
                examples: Examples::Graph(&examples),
                bounds: &bounds,
                horizon: c.horizon,
            };
            let fitted = fit_located(learner, dataset, problem, checkpoint, &mut rec)?;
            let spec = LossSpec {
                loss: Some(crate::learn::Loss::State),
                scale,
            };
            let stop = fitted.report.stop;
            let mut model = fitted_model(
                c,
                ModelKind::Graph,
                ds.feature_names.clone(),
                fitted,
                spec,
                None,
            );
            model.training.examples = Some(examples.len());
            model.training.graphs = Some(ds.graphs.len());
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
            let fitted = fit_located(learner, dataset, problem, checkpoint, &mut rec)?;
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
        trees_choice: None,
        signs: None,
        seconds,
    })
}

/// The grid model of a fit on `ds` (its `n_examples` examples), and why the fit stopped.
fn grid_model(
    c: &TrainConfig,
    ds: &crate::data::GridDataset,
    fitted: super::Fitted,
    spec: LossSpec,
    n_examples: usize,
) -> (Model, StopReason) {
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
    model.training.examples = Some(n_examples);
    model.training.maps = Some(ds.maps.len());
    (model, stop)
}

/// Fits `problem` (from the checkpoint's learner state when given), a learner's per-example
/// errors located in `dataset` (`maps[k].paths[p]`, `graphs[k].routes[p]`).
fn fit_located(
    learner: &dyn super::Fit,
    dataset: &Dataset,
    problem: Problem<'_>,
    checkpoint: Option<Checkpoint>,
    observer: &mut dyn Observer,
) -> Result<super::Fitted, TrainError> {
    let resume = resume_state(checkpoint, problem.bounds.dim(), problem.examples.len())?;
    learner
        .fit_from(problem, resume, observer)
        .map_err(|e| match e {
            TrainError::Learn(l) => locate_in(dataset, l),
            e => e,
        })
}
