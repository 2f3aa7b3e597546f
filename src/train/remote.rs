//! Training whose planning is done elsewhere: a dataset split into [`Shard`]s (contiguous
//! maps of a grid dataset, or examples of a tabular one) that plan their examples where
//! they are held, and a driver, [`train_remote`], that runs the bundle or the batch
//! subgradient learner on the shards' per-example results.
//!
//! Every MMP round needs of the data only the loss-augmented plan of each example at the
//! current weights w (value, feature counts Fᵀμ*, loss) and, once, each example's weight β_i
//! and expert feature counts F_iᵀμ_i. A shard builds its examples exactly as [`super::train`]
//! builds them (same loss, scale, planner, horizon), so its plans are the same numbers bit
//! for bit; the driver reduces them in dataset example order, as the single-machine learners
//! do. Hence `train_remote` on any split gives the model `train` gives, to the last bit
//! (`python/tests/test_distributed.py` checks it through Dask).
//!
//! The transport (a cluster scheduler, threads, a test double) is the caller's: it
//! implements [`RemoteOracle`]. The driver never sees a map.

use super::model_of::{
    grid_spec, locate_with, policy_gaps, resume_state, tabular_feature_names, tabular_spec,
};
use super::{
    fitted_model, grid_loss, read_tagged, tabular_loss, Checkpoint, Dataset, Examples,
    LearnerParams, Problem, Recording, TrainConfig, TrainError, Trained,
};
pub use crate::data::DatasetHeader;
use crate::data::{GraphDataset, GridDataset, TabularDataset};
use crate::io::IoError;
use crate::learn::subgradient::Mode;
use crate::learn::{
    Augmented, Bounds, Demo, GraphExample, GridExample, LearnError, LossKind, MarginExample,
    MaxOracle, PolicyGap, TabularExample, POSITIVITY_EPSILON,
};
use crate::learn::{Observer, StopReason};
use crate::model::LossSpec;
use crate::model::{Model, ModelKind};
use std::cell::RefCell;
use std::ops::Range;
use std::path::Path;
use std::time::Instant;

impl DatasetHeader {
    /// The header of a dataset in memory.
    pub fn of(data: &Dataset) -> Self {
        match data {
            Dataset::Grid(g) => DatasetHeader {
                kind: ModelKind::Grid,
                feature_names: g.feature_names.clone(),
                connectivity: Some(g.connectivity.count()),
                examples_per_part: g.maps.iter().map(|m| m.paths.len()).collect(),
                routes_per_graph: Vec::new(),
                tabular_loss: None,
                waypoints: g.has_waypoints(),
            },
            Dataset::Tabular(t) => DatasetHeader {
                kind: ModelKind::Tabular,
                feature_names: tabular_feature_names(t.bounds().dim()),
                connectivity: None,
                examples_per_part: vec![1; t.examples.len()],
                routes_per_graph: Vec::new(),
                tabular_loss: Some((t.loss, t.loss_scale)),
                waypoints: false,
            },
            Dataset::Graph(g) => DatasetHeader {
                kind: ModelKind::Graph,
                feature_names: g.feature_names.clone(),
                connectivity: None,
                examples_per_part: vec![1; g.n_routes()],
                routes_per_graph: g.graphs.iter().map(|r| r.routes.len()).collect(),
                tabular_loss: None,
                waypoints: g.has_waypoints(),
            },
        }
    }

    /// The header of a dataset file: a grid manifest's JSON alone (its arrays are left to
    /// the shards), or a whole tabular file or graph dataset (its arrays read and checked).
    pub fn read(path: &Path) -> Result<Self, IoError> {
        let (bytes, format) = read_tagged(path)?;
        Ok(match format {
            ModelKind::Grid => crate::io::grid::parse_grid_header(&bytes, path)?,
            ModelKind::Tabular => Self::of(&Dataset::Tabular(crate::io::tabular::parse_tabular(
                &bytes, path,
            )?)),
            ModelKind::Graph => Self::of(&Dataset::Graph(crate::io::graph::parse_graph_dataset(
                &bytes, path,
            )?)),
        })
    }

    /// [`TrainConfig::validate_remote`] for this data, and no waypoint demonstrations.
    pub fn check(&self, config: &TrainConfig) -> Result<(), TrainError> {
        config.validate_remote(self.kind)?;
        if self.waypoints {
            return Err(waypoints_refused());
        }
        Ok(())
    }
}

/// Waypoint demonstrations are completed anew each CCCP round, which a shard cannot do.
fn waypoints_refused() -> TrainError {
    super::config_error(
        "waypoints",
        "waypoint demonstrations are completed anew each round: train them on one machine",
    )
}

/// The examples a shard plans.
#[derive(Debug)]
enum ShardExamples {
    Grid(Vec<GridExample>),
    Graph(Vec<GraphExample>),
    Tabular {
        /// What the learner trains on (the unrolled MDPs when the config has a horizon).
        train: Vec<TabularExample>,
        /// The MDPs as given, for the policy gaps.
        original: Vec<TabularExample>,
        demos: Vec<Vec<Demo>>,
    },
}

/// Parts `parts` of a dataset with their examples built as [`super::train`] builds them
/// for `config`: they plan to the same numbers.
#[derive(Debug)]
pub struct Shard {
    /// Grid: (map, path) of each example, maps numbered in the whole dataset; graph: (graph,
    /// route).
    origins: Vec<(usize, usize)>,
    /// Index of the shard's first example in the whole dataset.
    first_example: usize,
    examples: ShardExamples,
}

impl Shard {
    /// The shard of `part`, which holds parts `parts` of a larger dataset whose first
    /// example in that dataset is `first_example` (the parts of a graph dataset are its
    /// routes: see [`graph_part`]).
    pub fn new(
        part: &Dataset,
        parts: Range<usize>,
        first_example: usize,
        config: &TrainConfig,
    ) -> Result<Self, TrainError> {
        let parts_held = match part {
            Dataset::Grid(g) => g.maps.len(),
            Dataset::Tabular(t) => t.examples.len(),
            Dataset::Graph(g) => g.n_routes(),
        };
        if parts.len() != parts_held {
            return Err(super::config_error(
                "shard",
                format!(
                    "parts {}..{} name {} parts, the data holds {parts_held}",
                    parts.start,
                    parts.end,
                    parts.len()
                ),
            ));
        }
        if part.has_waypoints() {
            return Err(waypoints_refused());
        }
        let (origins, examples) = match part {
            Dataset::Grid(g) => (
                grid_origins(g, parts.start),
                ShardExamples::Grid(grid_examples(g, parts.start, config)?),
            ),
            Dataset::Graph(g) => (
                g.graphs
                    .iter()
                    .enumerate()
                    .flat_map(|(k, r)| (0..r.routes.len()).map(move |p| g.origin().locate(k, p)))
                    .collect(),
                ShardExamples::Graph(match g.examples(config.loss_scale.unwrap_or(1.0)) {
                    Ok(e) => e,
                    Err(LearnError::NoExamples) => Vec::new(),
                    Err(e) => return Err(shift_example(e, first_example).into()),
                }),
            ),
            Dataset::Tabular(t) => {
                let shift = |e: LearnError| shift_example(e, first_example);
                let kind = tabular_loss(config);
                let original = t.examples(kind, config.loss_scale).map_err(shift)?;
                let train = match config.horizon {
                    Some(h) => t
                        .unrolled_examples(kind, config.loss_scale, h)
                        .map_err(shift)?,
                    None => original.clone(),
                };
                let demos = t.examples.iter().map(|r| r.demos.clone()).collect();
                (
                    Vec::new(),
                    ShardExamples::Tabular {
                        train,
                        original,
                        demos,
                    },
                )
            }
        };
        Ok(Shard {
            origins,
            first_example,
            examples,
        })
    }

    /// Reads parts `parts` of the dataset file at `path` (for a grid manifest only those
    /// maps' arrays) and builds their shard; `first_example` is the index of the first
    /// example of part `parts.start` in the whole dataset. Errors name the file and the map.
    pub fn read(
        path: &Path,
        parts: Range<usize>,
        first_example: usize,
        config: &TrainConfig,
    ) -> Result<Self, TrainError> {
        let (bytes, format) = read_tagged(path)?;
        let part = match format {
            ModelKind::Grid => Dataset::Grid(crate::io::grid::parse_grid_part(
                &bytes,
                path,
                Some(parts.clone()),
            )?),
            ModelKind::Tabular => {
                let t = crate::io::tabular::parse_tabular(&bytes, path)?;
                Dataset::Tabular(
                    tabular_part(t, parts.clone())
                        .map_err(|e| IoError::invalid(path, "examples", e.to_string()))?,
                )
            }
            ModelKind::Graph => Dataset::Graph(graph_part(
                crate::io::graph::parse_graph_dataset(&bytes, path)?,
                parts.clone(),
            )?),
        };
        Self::new(&part, parts, first_example, config)
    }

    /// Number of examples.
    pub fn n_examples(&self) -> usize {
        match &self.examples {
            ShardExamples::Grid(e) => e.len(),
            ShardExamples::Graph(e) => e.len(),
            ShardExamples::Tabular { train, .. } => train.len(),
        }
    }

    /// β_i of each example.
    pub fn example_weights(&self) -> Vec<f64> {
        self.map_examples(|e| e.weight())
    }

    /// F_iᵀμ_i of each example.
    pub fn expert_counts(&self) -> Vec<Vec<f64>> {
        self.map_examples(|e| e.expert_feature_counts().to_vec())
    }

    fn map_examples<T>(&self, f: impl Fn(&dyn MarginExample) -> T) -> Vec<T> {
        match &self.examples {
            ShardExamples::Grid(e) => e.iter().map(|x| f(x)).collect(),
            ShardExamples::Graph(e) => e.iter().map(|x| f(x)).collect(),
            ShardExamples::Tabular { train, .. } => train.iter().map(|x| f(x)).collect(),
        }
    }

    /// Loss-augmented planning of every example at `w` (in parallel on this machine), in
    /// example order. Errors name the map and path (grid) or the example in the whole
    /// dataset.
    pub fn plan(&self, w: &[f64]) -> Result<Vec<Augmented>, TrainError> {
        let result = match &self.examples {
            ShardExamples::Grid(e) => e.as_slice().plan_all(w, true),
            ShardExamples::Graph(e) => e.as_slice().plan_all(w, true),
            ShardExamples::Tabular { train, .. } => train.as_slice().plan_all(w, true),
        };
        result.map_err(|e| self.locate(e))
    }

    /// Tabular shards: how far the demonstrated actions of each example are from optimal
    /// under `model` (an empty list for grid shards).
    pub fn policy_gaps(&self, model: &Model) -> Result<Vec<PolicyGap>, TrainError> {
        match &self.examples {
            ShardExamples::Grid(_) | ShardExamples::Graph(_) => Ok(Vec::new()),
            ShardExamples::Tabular {
                original, demos, ..
            } => {
                let demos: Vec<&[Demo]> = demos.iter().map(Vec::as_slice).collect();
                policy_gaps(model, original, &demos, self.first_example)
            }
        }
    }

    /// Per-example errors as `maps[k].paths[p]` (grid), else renumbered into the whole
    /// dataset.
    fn locate(&self, e: LearnError) -> TrainError {
        if !matches!(e, LearnError::Example { .. } | LearnError::Plan { .. }) {
            return e.into();
        }
        match locate_with(e, |i| self.origins.get(i).copied()) {
            TrainError::Learn(e) => shift_example(e, self.first_example).into(),
            TrainError::Path { map, path, message }
                if matches!(self.examples, ShardExamples::Graph(_)) =>
            {
                TrainError::Route {
                    graph: map,
                    route: path,
                    message,
                }
            }
            located => located,
        }
    }
}

fn grid_origins(g: &GridDataset, first_map: usize) -> Vec<(usize, usize)> {
    g.maps
        .iter()
        .enumerate()
        .flat_map(|(k, m)| (0..m.paths.len()).map(move |p| (first_map + k, p)))
        .collect()
}

fn grid_examples(
    g: &GridDataset,
    first_map: usize,
    c: &TrainConfig,
) -> Result<Vec<GridExample>, TrainError> {
    match g.examples_part(first_map, grid_loss(c), c.loss_scale.unwrap_or(1.0)) {
        Ok(e) => Ok(e),
        // a shard of maps without paths holds no examples, which is fine
        Err(LearnError::NoExamples) => Ok(Vec::new()),
        Err(e) => Err(e.into()),
    }
}

/// Examples `parts` of a tabular dataset.
pub fn tabular_part(
    mut t: TabularDataset,
    parts: Range<usize>,
) -> Result<TabularDataset, TrainError> {
    if parts.start >= parts.end || parts.end > t.examples.len() {
        return Err(super::config_error(
            "parts",
            format!(
                "{}..{} is not a non-empty range of the {} examples",
                parts.start,
                parts.end,
                t.examples.len()
            ),
        ));
    }
    t.examples.truncate(parts.end);
    t.examples.drain(..parts.start);
    Ok(t)
}

/// Routes `routes` of a graph dataset (numbered over its graphs in order, then each
/// graph's routes): the graphs that hold them, each with only those routes, and the part's
/// [`crate::data::GraphPartOrigin`] in `g`, so that errors name graphs and routes as in `g`.
/// Graphs without routes inside the range ride along (they hold no examples). Each graph
/// stays as checked: a part needs no new checks. Waypoint demonstrations are refused (they
/// are completed anew each round, on one machine).
pub fn graph_part(g: GraphDataset, routes: Range<usize>) -> Result<GraphDataset, TrainError> {
    if g.has_waypoints() {
        return Err(waypoints_refused());
    }
    let total = g.n_routes();
    if routes.start >= routes.end || routes.end > total {
        return Err(super::config_error(
            "parts",
            format!(
                "{}..{} is not a non-empty range of the {total} routes",
                routes.start, routes.end
            ),
        ));
    }
    let GraphDataset {
        feature_names,
        graphs,
        ..
    } = g;
    let mut held = Vec::new();
    let mut origin = None;
    let mut first = 0; // the first route of graph k, numbered over the whole dataset
    for (k, mut rec) in graphs.into_iter().enumerate() {
        let n = rec.routes.len();
        let (lo, hi) = (routes.start.max(first), routes.end.min(first + n));
        if lo < hi {
            origin.get_or_insert(crate::data::GraphPartOrigin {
                graph: k,
                route: lo - first,
            });
            rec.routes.truncate(hi - first);
            rec.routes.drain(..lo - first);
            held.push(rec);
        } else if n == 0 && origin.is_some() && first < routes.end {
            held.push(rec);
        }
        first += n;
    }
    Ok(GraphDataset {
        feature_names,
        graphs: held,
        origin: origin.expect("a non-empty range of routes lies in some graph"),
    })
}

/// Renumbers a per-example error of a shard into the whole dataset.
fn shift_example(e: LearnError, first: usize) -> LearnError {
    match e {
        LearnError::Example { example, message } => LearnError::Example {
            example: first + example,
            message,
        },
        LearnError::Plan { example, source } => LearnError::Plan {
            example: first + example,
            source,
        },
        LearnError::Mdp { example, source } => LearnError::Mdp {
            example: first + example,
            source,
        },
        e => e,
    }
}

/// The planning of a whole dataset done elsewhere, e.g. by [`Shard`]s on a cluster.
pub trait RemoteOracle {
    /// The loss-augmented plans of every example at `w`, in dataset example order (each
    /// shard's [`Shard::plan`], concatenated in part order).
    fn plan(&self, w: &[f64]) -> Result<Vec<Augmented>, TrainError>;
    /// Tabular data: every example's [`Shard::policy_gaps`] under `model`, in order.
    fn policy_gaps(&self, model: &Model) -> Result<Vec<PolicyGap>, TrainError>;
}

/// The per-example constants the driver keeps: β_i and F_iᵀμ_i, in dataset example order
/// (the shards' [`Shard::example_weights`] and [`Shard::expert_counts`], concatenated).
#[derive(Debug, Clone, PartialEq)]
pub struct RemoteExamples {
    /// β_i, per example.
    pub weights: Vec<f64>,
    /// F_iᵀμ_i, per example.
    pub expert_counts: Vec<Vec<f64>>,
}

/// A [`RemoteOracle`] as the learners see it; the first transport error is kept aside (the
/// learner only learns that planning failed).
struct Remote<'a> {
    examples: &'a RemoteExamples,
    oracle: &'a dyn RemoteOracle,
    error: RefCell<Option<TrainError>>,
}

impl MaxOracle for Remote<'_> {
    fn n_examples(&self) -> usize {
        self.examples.weights.len()
    }
    fn example_dim(&self, i: usize) -> usize {
        self.examples.expert_counts[i].len()
    }
    fn example_weight(&self, i: usize) -> f64 {
        self.examples.weights[i]
    }
    fn expert_counts(&self, i: usize) -> &[f64] {
        &self.examples.expert_counts[i]
    }
    fn plan_all(&self, w: &[f64], with_loss: bool) -> Result<Vec<Augmented>, LearnError> {
        // shards plan loss-augmented, which is all the margin learners ask for
        debug_assert!(with_loss, "remote shards plan with the loss only");
        let n = self.n_examples();
        let fail = |message: String| LearnError::Param {
            name: "remote planning",
            message,
        };
        match self.oracle.plan(w) {
            Ok(plans) if plans.len() == n => Ok(plans),
            Ok(plans) => Err(fail(format!("{} plans for {n} examples", plans.len()))),
            Err(e) => {
                let message = e.to_string();
                self.error.borrow_mut().get_or_insert(e);
                Err(fail(message))
            }
        }
    }
    fn plan_example(&self, _i: usize, _w: &[f64]) -> Result<Augmented, LearnError> {
        Err(LearnError::Param {
            name: "mode",
            message: "online steps plan one example at a time; train on one machine".into(),
        })
    }
}

impl TrainConfig {
    /// The checks of [`TrainConfig::validate`] for data of `kind`, and the learners a remote
    /// run supports: bundle, or subgradient in batch mode; no selection.
    pub fn validate_remote(&self, kind: ModelKind) -> Result<(), TrainError> {
        self.validate_for_kind(kind)?;
        let bad = |option, message: String| Err(super::config_error(option, message));
        if !self.learner.resumable() {
            return Err(super::learner::not_planned(self.algorithm().name()));
        }
        if matches!(&self.learner, LearnerParams::Subgradient(o) if o.mode == Mode::Online) {
            return bad(
                "mode",
                "online: online steps plan one example at a time; distributed training runs batch mode".into(),
            );
        }
        if self.select.is_some() {
            return bad(
                "select",
                "cross-validation is not distributed; choose λ on one machine (or a sample) and pass it".into(),
            );
        }
        if self.signed_weights == Some(true) {
            return bad(
                "signed_weights",
                "not distributed yet: the complement features need every shard's feature range; train on one machine".into(),
            );
        }
        Ok(())
    }
}

/// Trains the bundle or batch subgradient learner on data planned by `oracle` (from
/// `checkpoint` when given): the result equals [`super::train_from`] on the whole dataset
/// with the same configuration, bit for bit, when the oracle's plans are the shards'.
pub fn train_remote(
    header: &DatasetHeader,
    examples: &RemoteExamples,
    config: &TrainConfig,
    checkpoint: Option<Checkpoint>,
    oracle: &dyn RemoteOracle,
    observer: &mut dyn Observer,
) -> Result<Trained, TrainError> {
    header.check(config)?;
    let n = header.n_examples();
    if examples.weights.len() != n || examples.expert_counts.len() != n {
        return Err(super::config_error(
            "shards",
            format!(
                "{} weights and {} expert counts for the dataset's {n} examples",
                examples.weights.len(),
                examples.expert_counts.len()
            ),
        ));
    }
    if n == 0 {
        return Err(LearnError::NoExamples.into());
    }
    let start = Instant::now();
    let (bounds, spec) = match header.kind {
        ModelKind::Graph => (
            Bounds::positive_costs(
                header.feature_names.len() + 1,
                config.loss_scale.unwrap_or(1.0),
                POSITIVITY_EPSILON,
            ),
            LossSpec {
                loss: Some(crate::learn::Loss::State),
                scale: config.loss_scale.unwrap_or(1.0),
            },
        ),
        ModelKind::Grid => (
            Bounds::positive_costs(
                header.feature_names.len() + 1,
                config.loss_scale.unwrap_or(1.0),
                POSITIVITY_EPSILON,
            ),
            grid_spec(config),
        ),
        ModelKind::Tabular => {
            let (loss, scale) = header.tabular_loss.unwrap_or((LossKind::State, 1.0));
            (
                Bounds::free(header.feature_names.len()),
                tabular_spec(config, loss, scale),
            )
        }
    };
    let mut rec = Recording {
        inner: observer,
        history: Vec::new(),
        stopped: false,
    };
    let remote = Remote {
        examples,
        oracle,
        error: RefCell::new(None),
    };
    if let Some(ck) = &checkpoint {
        ck.check_config(config)?;
    }
    let problem = Problem {
        examples: Examples::Planned(&remote),
        bounds: &bounds,
        horizon: config.horizon,
    };
    let fit = resume_state(checkpoint, bounds.dim(), n)
        .and_then(|resume| config.learner.as_fit().fit_from(problem, resume, &mut rec));
    if let Some(e) = remote.error.into_inner() {
        return Err(e);
    }
    let fit = fit?;
    let fit_stop = fit.report.stop;
    let mut model = fitted_model(
        config,
        header.kind,
        header.feature_names.clone(),
        fit,
        spec,
        header.connectivity,
    );
    model.training.examples = Some(n);
    match header.kind {
        ModelKind::Grid => model.training.maps = Some(header.n_parts()),
        ModelKind::Graph => model.training.graphs = Some(header.routes_per_graph.len()),
        ModelKind::Tabular => {
            model.training.horizon = config.horizon.map(crate::report::HorizonReport::Steps);
            model.training.expert_policy_gap = Some(oracle.policy_gaps(&model)?);
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    model.training.seconds = Some(seconds);
    let mut t = Trained {
        model,
        history: rec.history,
        stop: if rec.stopped {
            StopReason::Interrupted
        } else {
            fit_stop
        },
        selection: None,
        lambda_choice: super::LambdaChoice::Given,
        trees_choice: None,
        signs: None,
        seconds,
    };
    t.set_lambda_choice(match config.learner.lambda() {
        Some(_) => super::LambdaChoice::Given,
        None => super::LambdaChoice::Default(super::AutoSkip::Remote),
    });
    Ok(t)
}
