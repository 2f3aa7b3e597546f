//! What the pipeline makes of a fit: the losses of the configuration, the model record
//! (weights, loss, report) and errors located in the dataset.

use super::{Checkpoint, Fitted, FittedCost, LearnerSnapshot, TrainConfig, TrainError};
use crate::data::{Dataset, GraphDataset, GridDataset};
use crate::learn::{Demo, GridLoss, LearnError, Loss, LossKind, PolicyGap, TabularExample};
use crate::model::{CostModel, LossSpec, Model, ModelKind, Origin};

pub(crate) fn grid_loss(c: &TrainConfig) -> GridLoss {
    c.loss.and_then(|l| l.grid()).unwrap_or(GridLoss::State)
}

/// The tabular loss the configuration asks for (`None`: the dataset's own).
pub(crate) fn tabular_loss(c: &TrainConfig) -> Option<LossKind> {
    c.loss.and_then(|l| l.tabular())
}

/// How far the demonstrated actions of each example are from optimal under the model's
/// reward, on the original (not unrolled) MDPs; errors name example `first + i`.
pub(crate) fn policy_gaps(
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
pub(crate) fn grid_spec(c: &TrainConfig) -> LossSpec {
    LossSpec {
        loss: Some(c.loss.unwrap_or(Loss::State)),
        scale: c.loss_scale.unwrap_or(1.0),
    }
}

/// The loss recorded in a tabular model (the dataset's unless the config overrides it).
pub(crate) fn tabular_spec(c: &TrainConfig, loss: LossKind, loss_scale: f64) -> LossSpec {
    LossSpec {
        loss: Some(tabular_loss(c).unwrap_or(loss).into()),
        scale: c.loss_scale.unwrap_or(loss_scale),
    }
}

/// Tabular features have no names in the file: f0, f1, …
pub(crate) fn tabular_feature_names(d: usize) -> Vec<String> {
    (0..d).map(|j| format!("f{j}")).collect()
}

/// A learner's per-example error on a grid dataset, located as `maps[k].paths[p]`.
pub(crate) fn locate(ds: &GridDataset, e: LearnError) -> TrainError {
    locate_with(e, |i| ds.example_origin(i))
}

/// A learner's per-example error on a graph dataset, located as `graphs[k].routes[p]`.
pub(crate) fn locate_route(ds: &GraphDataset, e: LearnError) -> TrainError {
    let (example, message) = match &e {
        LearnError::Example { example, message } => (*example, message.clone()),
        LearnError::Plan { example, source } => (*example, format!("planning failed: {source}")),
        _ => return e.into(),
    };
    match ds.example_origin(example) {
        // construction errors already name their route
        Some(_) if message.starts_with("graphs[") => e.into(),
        Some((graph, route)) => TrainError::Route {
            graph,
            route,
            message,
        },
        None => e.into(),
    }
}

/// A learner's error located in `dataset` where it is to blame on one example.
pub(crate) fn locate_in(dataset: &Dataset, e: LearnError) -> TrainError {
    match dataset {
        Dataset::Grid(ds) => locate(ds, e),
        Dataset::Graph(ds) => locate_route(ds, e),
        Dataset::Tabular(_) => e.into(),
    }
}

/// A per-example learner error as `maps[k].paths[p]` where `origin(example)` knows the map
/// and path; other errors (and examples it does not know) as they are.
pub(crate) fn locate_with(
    e: LearnError,
    origin: impl Fn(usize) -> Option<(usize, usize)>,
) -> TrainError {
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

/// The learner state to continue from: the checkpoint's, checked against data with `dim`
/// weights and `n` examples.
pub(crate) fn resume_state(
    checkpoint: Option<Checkpoint>,
    dim: usize,
    n: usize,
) -> Result<Option<LearnerSnapshot>, TrainError> {
    checkpoint.map(|ck| ck.state_for(dim, n)).transpose()
}
