//! `mmp train DATASET --output MODEL.json`.

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use mmp::data::{GridDataset, TabularDataset};
use mmp::learn::bundle::{BundleParams, BundleState};
use mmp::learn::learch::LearchParams;
use mmp::learn::maxent::{Horizon, MaxEntParams};
use mmp::learn::maxent_grid::{GridHorizon, GridMaxEntParams};
use mmp::learn::projection::ProjectionParams;
use mmp::learn::qp::QpParams;
use mmp::learn::subgradient::{
    Control, IterationRecord, LearnerState, Mode, Observer, Snapshot, StepRule, StopReason,
    SubgradientParams,
};
use mmp::learn::{Bounds, GridLoss, LossKind, MarginExample, TabularExample};
use mmp::model::{LossSpec, Model, ModelKind, MODEL_FORMAT};
use serde_json::json;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use mmp::learn::POSITIVITY_EPSILON;

#[derive(clap::Args, Debug, Clone)]
pub struct TrainArgs {
    /// Dataset: a grid manifest (mmp-grid/1) or a tabular JSON file (mmp-tabular/1).
    pub dataset: PathBuf,
    /// Where to write the model JSON (written atomically).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Learner (every one takes grid and tabular datasets except projection, tabular only):
    /// the MMP bundle method (cutting planes with a certified optimality gap; the default),
    /// the MMP subgradient method (the paper's), the MMP problem-specific QP (Clarabel), maximum
    /// causal entropy IRL (L-BFGS on tabular data; goal-conditioned path distributions and
    /// projected L-BFGS over the positive-cost box on grid data), Abbeel & Ng's projection method (tabular) or
    /// LEARCH/MMPBoost (nonlinear exponentiated functional gradient with regression trees).
    #[arg(long, default_value = "bundle", value_parser = ["bundle", "subgradient", "qp", "maxent", "projection", "learch"])]
    pub algo: String,
    /// Horizon T in steps. Tabular data: every learner but MaxEnt trains on the T-step
    /// time-unrolled MDP (for demonstrations of T steps; default: none, the MDP as given);
    /// MaxEnt runs T-step soft backups (default infinite, discounted; needed when the discount
    /// is 1). Grid data, MaxEnt only: the most moves a path may take (default: twice each
    /// expert path's moves).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// LEARCH: regression-tree depth (0: the log-linear variant).
    #[arg(long, default_value_t = 3)]
    pub learch_depth: usize,
    /// LEARCH: step η of η_t = η/√t.
    #[arg(long, default_value_t = 0.5)]
    pub learch_step: f64,
    /// LEARCH: multiplicative margin α, loss-augmented cost c·(1 − α·m) (grid data; tabular
    /// data add the loss to the reward instead).
    #[arg(long, default_value_t = 0.5)]
    pub learch_margin: f64,
    /// Regularisation λ of λ/2‖w‖².
    #[arg(long, default_value_t = 0.01)]
    pub lambda: f64,
    /// Loss: state | action (tabular) | smoothed (grid; grows with distance from the path).
    /// Default: the dataset's own (tabular), state (grid).
    #[arg(long)]
    pub loss: Option<String>,
    /// Loss scale ℓ. Default: the dataset's own (tabular), 1 (grid).
    #[arg(long)]
    pub loss_scale: Option<f64>,
    /// Width σ (cells) of the smoothed grid loss.
    #[arg(long, default_value_t = 2.0)]
    pub loss_sigma: f64,
    /// Iterations: bundle rounds (one loss-augmented plan per example each), subgradient
    /// steps (epochs in online mode), MaxEnt L-BFGS iterations, LEARCH trees,
    /// projection-method rounds.
    #[arg(long, default_value_t = 500)]
    pub iterations: usize,
    /// Subgradient step rule: 1/t (α_t = 1/(λt)), const:ALPHA (α ≤ 1/λ), sqrt:C (α_t = C/√t).
    /// [default: 1/t]
    #[arg(long)]
    pub step: Option<String>,
    /// Subgradient mode. batch: all examples per step; online: one example per step, shuffled
    /// by --seed. [default: batch]
    #[arg(long)]
    pub mode: Option<String>,
    /// Seed of the online order.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Stop once the certified relative gap (upper − lower bound) / |upper| falls below this
    /// (0: run all iterations); bundle and subgradient.
    #[arg(long, default_value_t = 1e-6)]
    pub tolerance: f64,
    /// Worker threads for per-example planning (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write one JSON line per iteration to this file (appended to when resuming).
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Save the learner's state to this file (atomically) every --checkpoint-every
    /// iterations, so that a killed run can be continued with --resume.
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Iterations between checkpoints.
    #[arg(long, default_value_t = 10)]
    pub checkpoint_every: usize,
    /// Continue from a checkpoint written by --checkpoint (same dataset and parameters; the
    /// result equals that of an uninterrupted run).
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Choose λ and the loss scale by k-fold cross-validation on held-out demonstrations
    /// (examples, or the demonstrations of a single tabular example), print the validation
    /// table, then train the final model with the chosen pair (bundle, subgradient or qp).
    #[arg(long, conflicts_with_all = ["lambda", "loss_scale"])]
    pub select: bool,
    /// --select: the λ values to try.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.00001,0.0001,0.001,0.01,0.1,1,10"
    )]
    pub select_lambdas: Vec<f64>,
    /// --select: the loss scales to try (default: the dataset's own, 1 on grids; the
    /// objective depends on λ and the loss scale only through their product).
    #[arg(long, value_delimiter = ',')]
    pub select_loss_scales: Option<Vec<f64>>,
    /// --select: number of folds.
    #[arg(long, default_value_t = 5)]
    pub folds: usize,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

/// The checkpoint file: the learner, its parameters and its state.
#[derive(serde::Serialize, serde::Deserialize)]
struct Checkpoint {
    format: String,
    dataset: String,
    /// `subgradient` (the only learner of the first checkpoints, hence the default) or
    /// `bundle`.
    #[serde(default = "subgradient_name")]
    learner: String,
    params: serde_json::Value,
    loss: Option<String>,
    loss_scale: Option<f64>,
    state: serde_json::Value,
}

fn subgradient_name() -> String {
    "subgradient".into()
}

const CHECKPOINT_FORMAT: &str = "mmp-checkpoint/1";

/// The dataset's format tag, read cheaply.
pub fn sniff_format(path: &Path) -> Result<String> {
    let v: serde_json::Value = mmp::io::read_json(path)?;
    match v.get("format").and_then(|f| f.as_str()) {
        Some(f) => Ok(f.to_string()),
        None => bail!(
            "{}: format: missing field \"format\" (expected \"mmp-grid/1\" or \"mmp-tabular/1\")",
            path.display()
        ),
    }
}

/// One point of the convergence history: iteration, objective at w_t, best objective so
/// far, the certified lower bound, mean loss-augmented loss at w_t and the planning calls
/// made so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HistoryPoint {
    pub iteration: usize,
    pub objective: f64,
    pub best_objective: f64,
    pub lower_bound: f64,
    pub mean_loss: f64,
    pub oracle_calls: u64,
}

/// Called after every iteration with (iteration, weights θ).
pub type Hook<'a> = &'a mut dyn FnMut(usize, &[f64]);

/// Progress bar, JSON-lines log and early stop, kept apart from the learner.
pub struct TrainObserver<'a> {
    hook: Option<Hook<'a>>,
    checkpoint: Option<(PathBuf, usize, Checkpoint)>,
    checkpoint_error: Option<anyhow::Error>,
    bar: ProgressBar,
    log: Option<(PathBuf, std::io::BufWriter<std::fs::File>)>,
    start: Instant,
    pub history: Vec<HistoryPoint>,
}

impl<'a> TrainObserver<'a> {
    pub fn new(
        iterations: usize,
        log: Option<&Path>,
        append: bool,
        quiet: bool,
        hook: Option<Hook<'a>>,
    ) -> Result<Self> {
        let bar = if quiet || !std::io::stderr().is_terminal() {
            ProgressBar::with_draw_target(Some(iterations as u64), ProgressDrawTarget::hidden())
        } else {
            ProgressBar::new(iterations as u64)
        };
        bar.set_style(
            ProgressStyle::with_template(
                "{bar:30} {pos}/{len} [{elapsed_precise}] {per_sec} {msg}",
            )
            .unwrap(),
        );
        let log = match log {
            Some(p) => {
                let f = std::fs::OpenOptions::new()
                    .create(true)
                    .write(true)
                    .append(append)
                    .truncate(!append)
                    .open(p)
                    .with_context(|| format!("{}: cannot create the log file", p.display()))?;
                Some((p.to_path_buf(), std::io::BufWriter::new(f)))
            }
            None => None,
        };
        Ok(TrainObserver {
            hook,
            checkpoint: None,
            checkpoint_error: None,
            bar,
            log,
            start: Instant::now(),
            history: Vec::new(),
        })
    }
    pub fn finish(&mut self) -> Result<()> {
        self.bar.finish_and_clear();
        if let Some((p, w)) = &mut self.log {
            w.flush()
                .with_context(|| format!("{}: cannot write the log", p.display()))?;
        }
        Ok(())
    }
}

impl Observer for TrainObserver<'_> {
    fn observe(&mut self, r: &IterationRecord) -> Control {
        if let Some(h) = &mut self.hook {
            h(r.iteration, r.weights);
        }
        self.bar.set_position(r.iteration as u64);
        self.bar.set_message(format!(
            "objective {:.6} gap {:.2e}",
            r.best_objective, r.gap
        ));
        self.history.push(HistoryPoint {
            iteration: r.iteration,
            objective: r.objective,
            best_objective: r.best_objective,
            lower_bound: r.lower_bound,
            mean_loss: r.mean_loss,
            oracle_calls: r.oracle_calls,
        });
        if let Some((_, w)) = &mut self.log {
            let line = json!({
                "iteration": r.iteration,
                "objective": r.objective,
                "best_objective": r.best_objective,
                "lower_bound": finite_or_null(r.lower_bound),
                "gap": finite_or_null(r.gap),
                "mean_loss": r.mean_loss,
                "step_size": r.step_size,
                "subgradient_norm": r.subgradient_norm,
                "oracle_calls": r.oracle_calls,
                "elapsed_s": self.start.elapsed().as_secs_f64(),
            });
            if writeln!(w, "{line}").is_err() {
                return Control::Stop;
            }
        }
        if let Some((path, every, ck)) = &mut self.checkpoint {
            if r.iteration % (*every).max(1) == 0 {
                let state = match r.state {
                    Snapshot::Subgradient(s) => serde_json::to_value(s),
                    Snapshot::Bundle(s) => serde_json::to_value(s),
                };
                ck.state = state.unwrap_or(serde_json::Value::Null);
                if let Err(e) = mmp::io::write_json(path, ck) {
                    self.checkpoint_error = Some(e.into());
                    return Control::Stop;
                }
            }
        }
        if crate::cli::interrupted() {
            return Control::Stop;
        }
        Control::Continue
    }
}

fn finite_or_null(x: f64) -> serde_json::Value {
    if x.is_finite() {
        json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// The outcome of training, independent of the dataset kind.
pub struct Trained {
    pub model: Model,
    pub history: Vec<HistoryPoint>,
    pub seconds: f64,
}

fn subgradient_params(a: &TrainArgs) -> Result<SubgradientParams> {
    Ok(SubgradientParams {
        lambda: a.lambda,
        iterations: a.iterations,
        step: a
            .step
            .as_deref()
            .unwrap_or("1/t")
            .parse::<StepRule>()
            .map_err(anyhow::Error::msg)?,
        mode: a
            .mode
            .as_deref()
            .unwrap_or("batch")
            .parse::<Mode>()
            .map_err(anyhow::Error::msg)?,
        seed: a.seed,
        tolerance: a.tolerance,
    })
}

fn bundle_params(a: &TrainArgs) -> BundleParams {
    BundleParams {
        lambda: a.lambda,
        iterations: a.iterations,
        tolerance: a.tolerance,
        ..Default::default()
    }
}

/// The outcome of an iterative MMP learner (bundle or subgradient).
pub struct MarginFit {
    pub weights: Vec<f64>,
    pub objective: f64,
    pub lower_bound: f64,
    pub gap: f64,
    pub iterations: usize,
    pub oracle_calls: u64,
    pub stop: StopReason,
    /// Learner-specific fields for the model's `training` record.
    pub extra: serde_json::Value,
}

/// Runs the bundle (`a.algo == "bundle"`) or subgradient learner with progress, log,
/// checkpoints and resume.
fn run_margin<E: MarginExample>(
    a: &TrainArgs,
    examples: &[E],
    bounds: &Bounds,
    hook: Option<Hook>,
) -> Result<(MarginFit, Vec<HistoryPoint>)> {
    let learner_name = a.algo.as_str();
    let params = match learner_name {
        "bundle" => serde_json::to_value(bundle_params(a))?,
        _ => serde_json::to_value(subgradient_params(a)?)?,
    };
    // only the iteration budget may change on resume
    let comparable = |mut v: serde_json::Value| {
        if let Some(o) = v.as_object_mut() {
            o.remove("iterations");
        }
        v
    };
    let mut obs = TrainObserver::new(
        a.iterations,
        a.log.as_deref(),
        a.resume.is_some(),
        a.quiet,
        hook,
    )?;
    let dataset = a.dataset.display().to_string();
    let resumed: Option<serde_json::Value> = match &a.resume {
        Some(p) => {
            let ck: Checkpoint = mmp::io::read_json(p)?;
            let bad = |field: &str, msg: String| anyhow::anyhow!("{}: {field}: {msg}", p.display());
            if ck.format != CHECKPOINT_FORMAT {
                return Err(bad(
                    "format",
                    format!("expected \"{CHECKPOINT_FORMAT}\", found \"{}\"", ck.format),
                ));
            }
            if ck.learner != learner_name {
                return Err(bad(
                    "learner",
                    format!(
                        "the checkpoint is of --algo {}, not --algo {learner_name}",
                        ck.learner
                    ),
                ));
            }
            if comparable(ck.params.clone()) != comparable(params.clone())
                || ck.loss != a.loss
                || ck.loss_scale != a.loss_scale
            {
                return Err(bad(
                    "params",
                    format!("the checkpoint was written with {} (loss {:?}, scale {:?}); resume with the same parameters (only --iterations may change)", ck.params, ck.loss, ck.loss_scale),
                ));
            }
            let n_weights = ck
                .state
                .get("weights")
                .and_then(|w| w.as_array())
                .map(|w| w.len());
            if n_weights != Some(bounds.dim()) {
                return Err(bad(
                    "state.weights",
                    format!(
                        "{} weights, the dataset needs {}",
                        n_weights.unwrap_or(0),
                        bounds.dim()
                    ),
                ));
            }
            if let Some(it) = ck.state.get("iteration").and_then(|i| i.as_u64()) {
                obs.bar.set_position(it);
            }
            Some(ck.state)
        }
        None => None,
    };
    if let Some(p) = &a.checkpoint {
        obs.checkpoint = Some((
            p.clone(),
            a.checkpoint_every,
            Checkpoint {
                format: CHECKPOINT_FORMAT.into(),
                dataset,
                learner: learner_name.into(),
                params: params.clone(),
                loss: a.loss.clone(),
                loss_scale: a.loss_scale,
                state: serde_json::Value::Null,
            },
        ));
    }
    let bad_state = |e: serde_json::Error| {
        anyhow::anyhow!(
            "{}: state: {e}",
            a.resume.as_deref().unwrap_or(Path::new("")).display()
        )
    };
    let fit = match learner_name {
        "bundle" => {
            let learner = bundle_params(a).validate()?;
            let fit = match resumed {
                Some(v) => {
                    let st: BundleState = serde_json::from_value(v).map_err(bad_state)?;
                    if st.planes.len() != examples.len() {
                        bail!(
                            "{}: state.planes: {} examples, the dataset has {}",
                            a.resume.as_deref().unwrap_or(Path::new("")).display(),
                            st.planes.len(),
                            examples.len()
                        );
                    }
                    learner.resume(examples, bounds, st, &mut obs)
                }
                None => learner.fit(examples, bounds, &mut obs),
            };
            fit.map(|f| MarginFit {
                extra: json!({"planes": f.state.n_planes()}),
                weights: f.weights,
                objective: f.objective,
                lower_bound: f.lower_bound,
                gap: f.gap,
                iterations: f.iterations,
                oracle_calls: f.oracle_calls,
                stop: f.stop,
            })
        }
        _ => {
            let learner = subgradient_params(a)?.validate()?;
            let fit = match resumed {
                Some(v) => {
                    let st: LearnerState = serde_json::from_value(v).map_err(bad_state)?;
                    learner.resume(examples, bounds, st, &mut obs)
                }
                None => learner.fit(examples, bounds, &mut obs),
            };
            fit.map(|f| MarginFit {
                oracle_calls: f.state.oracle_calls(examples.len(), learner.params().mode)
                    + examples.len() as u64,
                extra: json!({
                    "step": learner.params().step.to_string(),
                    "mode": learner.params().mode,
                    "seed": a.seed,
                    "best_objective": f.best_objective,
                    "averaged_objective": f.averaged_objective,
                }),
                weights: f.weights,
                objective: f.objective,
                lower_bound: f.lower_bound,
                gap: f.gap,
                iterations: f.iterations,
                stop: f.stop,
            })
        }
    };
    obs.finish()?;
    if let Some(e) = obs.checkpoint_error.take() {
        return Err(e.context("writing the checkpoint"));
    }
    Ok((fit?, std::mem::take(&mut obs.history)))
}

/// A learner's per-example error on a grid dataset, located as `FILE: maps[k].paths[p]: …`.
fn locate(path: &Path, ds: &GridDataset, e: mmp::learn::LearnError) -> anyhow::Error {
    use mmp::learn::LearnError;
    let (example, what) = match &e {
        LearnError::Example { example, message } => (*example, message.clone()),
        LearnError::Plan { example, source } => (*example, format!("planning failed: {source}")),
        _ => return e.into(),
    };
    match ds.example_origin(example) {
        Some((k, p)) => anyhow::anyhow!("{}: maps[{k}].paths[{p}]: {what}", path.display()),
        None => e.into(),
    }
}

fn learch_params(a: &TrainArgs, margin: f64) -> LearchParams {
    LearchParams {
        iterations: a.iterations,
        step: a.learch_step,
        depth: a.learch_depth,
        min_leaf: 5,
        margin,
    }
}

/// A LEARCH model file: `bias` and `weights` are the log-linear part θ, the trees ride along.
fn learch_model(
    a: &TrainArgs,
    kind: ModelKind,
    feature_names: Vec<String>,
    fit: mmp::learn::learch::LearchFit,
    loss: LossSpec,
    connectivity: Option<u32>,
) -> Model {
    let theta = &fit.model.theta;
    let mut model = fill_model(a, kind, feature_names, theta, loss, connectivity);
    model.bias = theta[0];
    model.weights = theta[1..].to_vec();
    model.objective = fit.history.last().copied().unwrap_or(f64::NAN);
    model.iterations = fit.history.len();
    model.training = json!({
        "objective_is": "mean of cost(expert) − cost of the loss-augmented plan at the last iteration; cost = exp(log-cost), tabular reward = −cost",
        "depth": a.learch_depth, "step": a.learch_step,
        "margin": (kind == ModelKind::Grid).then_some(a.learch_margin),
        "trees": fit.model.trees.len(),
    });
    model.learch = Some(fit.model);
    model
}

fn fill_model(
    a: &TrainArgs,
    kind: ModelKind,
    feature_names: Vec<String>,
    theta: &[f64],
    loss: LossSpec,
    connectivity: Option<u32>,
) -> Model {
    let (bias, weights) = match kind {
        ModelKind::Grid => (theta[0], theta[1..].to_vec()),
        ModelKind::Tabular => (0.0, theta.to_vec()),
    };
    Model {
        format: MODEL_FORMAT.into(),
        kind,
        feature_names,
        weights,
        bias,
        algorithm: a.algo.clone(),
        lambda: a.lambda,
        objective: f64::NAN,
        iterations: 0,
        connectivity,
        loss,
        training: json!({}),
        learch: None,
    }
}

/// Trains on a dataset of either format; does not write anything. `hook` sees the
/// weights after every subgradient iteration.
pub fn train(a: &TrainArgs, hook: Option<Hook>) -> Result<Trained> {
    check_applicable(a)?;
    if !a.select {
        return train_with(a, hook);
    }
    let t0 = Instant::now();
    let params = mmp::select::SelectParams {
        lambdas: a.select_lambdas.clone(),
        loss_scales: a.select_loss_scales.clone(),
        folds: a.folds,
        learner: BundleParams {
            tolerance: a.tolerance.max(1e-6),
            ..bundle_params(a)
        },
    };
    let selection = match sniff_format(&a.dataset)?.as_str() {
        "mmp-grid/1" => {
            let ds: GridDataset = mmp::io::grid::read_grid(&a.dataset)?;
            params
                .select_grid(&ds, grid_loss(a)?)
                .map_err(|e| locate(&a.dataset, &ds, e))?
        }
        "mmp-tabular/1" => {
            let ds: TabularDataset = mmp::io::tabular::read_tabular(&a.dataset)?;
            params
                .select_tabular(&ds, tabular_loss(a)?, a.horizon)
                .with_context(|| format!("{}", a.dataset.display()))?
        }
        _ => return train_with(a, hook), // the unknown format is reported there
    };
    let chosen = selection.chosen().clone();
    if !a.quiet {
        println!(
            "selection by {}-fold cross-validation over held-out {} ({:.1} s); score: {} (lower is better)",
            selection.folds,
            match selection.held_out {
                mmp::select::HeldOut::Examples => "examples",
                mmp::select::HeldOut::Demonstrations => "demonstrations",
            },
            t0.elapsed().as_secs_f64(),
            selection.metric
        );
        println!("{:>10} {:>10} {:>10}", "lambda", "loss scale", "score");
        for (i, t) in selection.trials.iter().enumerate() {
            println!(
                "{:>10} {:>10} {:>10.4}{}",
                t.lambda,
                t.loss_scale,
                t.score,
                if i == selection.best {
                    "  ← chosen"
                } else {
                    ""
                }
            );
        }
    }
    let final_args = TrainArgs {
        lambda: chosen.lambda,
        loss_scale: Some(chosen.loss_scale),
        select: false,
        ..a.clone()
    };
    let mut t = train_with(&final_args, hook)?;
    t.model.training["selection"] = serde_json::to_value(&selection)?;
    Ok(t)
}

fn grid_loss(a: &TrainArgs) -> Result<GridLoss> {
    Ok(match a.loss.as_deref().unwrap_or("state") {
        "state" => GridLoss::State,
        "smoothed" => GridLoss::Smoothed {
            sigma: a.loss_sigma,
        },
        other => bail!("--loss {other}: grid datasets take state or smoothed"),
    })
}

fn tabular_loss(a: &TrainArgs) -> Result<Option<LossKind>> {
    a.loss
        .as_deref()
        .map(|s| s.parse::<LossKind>().map_err(anyhow::Error::msg))
        .transpose()
}

/// Trains with the given λ and loss (no selection).
fn train_with(a: &TrainArgs, mut hook: Option<Hook>) -> Result<Trained> {
    let start = Instant::now();
    let format = sniff_format(&a.dataset)?;
    let mut history = Vec::new();
    let mut model;
    match format.as_str() {
        "mmp-grid/1" => {
            if a.horizon.is_some() && a.algo != "maxent" {
                bail!(
                    "--horizon applies to grid datasets with --algo maxent only (grid paths end at their goal), not --algo {}",
                    a.algo
                );
            }
            let ds: GridDataset = mmp::io::grid::read_grid(&a.dataset)?;
            let scale = a.loss_scale.unwrap_or(1.0);
            let loss = grid_loss(a)?;
            let examples = ds
                .examples(loss, scale)
                .with_context(|| format!("{}", a.dataset.display()))?;
            let bounds = ds.bounds(scale, POSITIVITY_EPSILON);
            let spec = LossSpec {
                kind: a.loss.clone().unwrap_or_else(|| "state".into()),
                scale,
            };
            let conn = Some(ds.connectivity.count());
            match a.algo.as_str() {
                "learch" => {
                    let fit = learch_params(a, a.learch_margin)
                        .fit(&examples)
                        .map_err(|e| locate(&a.dataset, &ds, e))?;
                    model = learch_model(
                        a,
                        ModelKind::Grid,
                        ds.feature_names.clone(),
                        fit,
                        spec,
                        conn,
                    );
                }
                "maxent" => {
                    let horizon = match a.horizon {
                        Some(h) => GridHorizon::Steps(h),
                        None => GridHorizon::Factor(2.0),
                    };
                    let fit = GridMaxEntParams {
                        lambda: a.lambda,
                        iterations: a.iterations,
                        horizon,
                        ..Default::default()
                    }
                    .fit(&examples, &ds.bounds(0.0, POSITIVITY_EPSILON))
                    .map_err(|e| locate(&a.dataset, &ds, e))?;
                    let spec = LossSpec {
                        kind: "none".into(),
                        scale: 0.0,
                    };
                    model = fill_model(
                        a,
                        ModelKind::Grid,
                        ds.feature_names.clone(),
                        &fit.weights,
                        spec,
                        conn,
                    );
                    model.objective = fit.objective;
                    model.iterations = fit.iterations;
                    model.training = json!({
                        "objective_is": "mean negative log-likelihood of the expert paths + λ/2‖θ‖²",
                        "projected_gradient": fit.projected_gradient,
                        "history": fit.history,
                        "horizon": match horizon {
                            GridHorizon::Steps(h) => json!(h),
                            GridHorizon::Factor(f) => json!(format!("{f} × expert moves")),
                        },
                    });
                }
                "projection" => bail!(
                    "--algo projection: grid datasets train with subgradient, qp, maxent or learch (the projection method takes tabular datasets)"
                ),
                "qp" => {
                    let tab: Vec<TabularExample> = examples
                        .iter()
                        .enumerate()
                        .map(|(i, e)| {
                            e.to_tabular()
                                .map_err(|m| anyhow::anyhow!("example {i}: {m}"))
                        })
                        .collect::<Result<_>>()?;
                    let fit = QpParams {
                        lambda: a.lambda,
                        ..Default::default()
                    }
                    .fit(&tab, &bounds)?;
                    model = fill_model(
                        a,
                        ModelKind::Grid,
                        ds.feature_names.clone(),
                        &fit.weights,
                        spec,
                        conn,
                    );
                    model.objective = fit.objective;
                    model.iterations = fit.iterations as usize;
                    model.training = json!({"status": fit.status, "variables": fit.n_variables, "constraints": fit.n_constraints});
                }
                "subgradient" | "bundle" => {
                    let (fit, h) = run_margin(a, &examples, &bounds, hook.take())?;
                    history = h;
                    model = fill_model(
                        a,
                        ModelKind::Grid,
                        ds.feature_names.clone(),
                        &fit.weights,
                        spec,
                        conn,
                    );
                    record_fit(a, &mut model, &fit);
                }
                other => bail!("--algo {other}: unknown learner"),
            }
            model.training["examples"] = json!(examples.len());
            model.training["maps"] = json!(ds.maps.len());
        }
        "mmp-tabular/1" => {
            let ds: TabularDataset = mmp::io::tabular::read_tabular(&a.dataset)?;
            let kind = tabular_loss(a)?;
            let original = ds
                .examples(kind, a.loss_scale)
                .with_context(|| format!("{}", a.dataset.display()))?;
            // MaxEnt runs its own finite-horizon soft backups; every other learner trains on
            // the time-unrolled MDP
            let unrolled = match a.horizon {
                Some(h) if a.algo != "maxent" => Some(
                    ds.unrolled_examples(kind, a.loss_scale, h)
                        .with_context(|| format!("{}", a.dataset.display()))?,
                ),
                _ => None,
            };
            let examples: &[TabularExample] = unrolled.as_deref().unwrap_or(&original);
            if a.horizon.is_none() && !a.quiet {
                for (i, t, tail) in ds.truncated_demos() {
                    eprintln!(
                        "warning: {}: example {i}: the demonstrations stop after at most {t} steps without reaching a terminal, but the discount gives the later steps {:.0}% of the flow, so the expert's visitation is under-counted; pass --horizon {t} to train on the {t}-step time-unrolled MDP",
                        a.dataset.display(),
                        100.0 * tail
                    );
                }
            }
            let bounds = ds.bounds();
            let spec = LossSpec {
                kind: kind.unwrap_or(ds.loss).name().into(),
                scale: a.loss_scale.unwrap_or(ds.loss_scale),
            };
            let names: Vec<String> = (0..bounds.dim()).map(|j| format!("f{j}")).collect();
            match a.algo.as_str() {
                "learch" => {
                    // tabular LEARCH adds the loss to the reward: no multiplicative margin
                    let fit = learch_params(a, 0.0).fit_tabular(examples)?;
                    model = learch_model(a, ModelKind::Tabular, names, fit, spec, None);
                }
                "maxent" => {
                    let horizon = match a.horizon {
                        Some(h) => Horizon::Finite(h),
                        None => {
                            if let Some(i) = examples.iter().position(|e| e.mdp.discount() >= 1.0) {
                                bail!(
                                    "example {i} has discount 1: MaxEnt needs --horizon H (steps)"
                                );
                            }
                            Horizon::Discounted { tolerance: 1e-10 }
                        }
                    };
                    let fit = MaxEntParams {
                        lambda: a.lambda,
                        iterations: a.iterations,
                        horizon,
                        ..Default::default()
                    }
                    .fit(examples)?;
                    model = fill_model(a, ModelKind::Tabular, names, &fit.weights, spec, None);
                    model.objective = fit.objective;
                    model.iterations = fit.iterations;
                    model.training =
                        json!({"gradient_norm": fit.gradient_norm, "horizon": a.horizon});
                }
                "projection" => {
                    let fit = ProjectionParams {
                        epsilon: a.tolerance.max(1e-12),
                        max_iterations: a.iterations,
                    }
                    .fit(examples)?;
                    model = fill_model(a, ModelKind::Tabular, names, &fit.best_reward, spec, None);
                    model.objective = fit.best_distance;
                    model.iterations = fit.margins.len();
                    model.training = json!({
                        "objective_is": "distance of the best single reward's feature expectations to the expert's",
                        "converged": fit.converged,
                        "margins": fit.margins,
                        "mixture": fit.mixture,
                        "mixture_distance": fit.mixture_distance,
                        "rewards": fit.rewards,
                    });
                }
                "qp" => {
                    let fit = QpParams {
                        lambda: a.lambda,
                        ..Default::default()
                    }
                    .fit(examples, &bounds)?;
                    model = fill_model(a, ModelKind::Tabular, names, &fit.weights, spec, None);
                    model.objective = fit.objective;
                    model.iterations = fit.iterations as usize;
                    model.training = json!({"status": fit.status, "variables": fit.n_variables, "constraints": fit.n_constraints});
                }
                "subgradient" | "bundle" => {
                    let (fit, h) = run_margin(a, examples, &bounds, hook.take())?;
                    history = h;
                    model = fill_model(a, ModelKind::Tabular, names, &fit.weights, spec, None);
                    record_fit(a, &mut model, &fit);
                }
                other => bail!("--algo {other}: unknown learner"),
            }
            model.training["examples"] = json!(examples.len());
            model.training["horizon"] = json!(a.horizon);
            // how far the demonstrated actions are from optimal under the learned reward
            // (on the original MDP: the reward is stationary)
            let mut gaps = Vec::new();
            for (i, (e, r)) in original.iter().zip(&ds.examples).enumerate() {
                let reward = model.tabular_reward(&e.features);
                let g = e
                    .policy_gap_for(&reward, &r.demos)
                    .map_err(|err| err.at(i))?;
                gaps.push(
                    json!({"agreement": g.agreement, "max_gap": g.max_gap, "mean_gap": g.mean_gap}),
                );
            }
            model.training["expert_policy_gap"] = json!(gaps);
        }
        other => bail!(
            "{}: format: unknown format \"{other}\" (expected \"mmp-grid/1\" or \"mmp-tabular/1\")",
            a.dataset.display()
        ),
    }
    let seconds = start.elapsed().as_secs_f64();
    model.training["seconds"] = json!(seconds);
    model.training["dataset"] = json!(a.dataset.display().to_string());
    Ok(Trained {
        model,
        history,
        seconds,
    })
}

/// Options that only some learners read are refused with the others, never ignored.
fn check_applicable(a: &TrainArgs) -> Result<()> {
    let algo = a.algo.as_str();
    for (given, option) in [(a.step.is_some(), "--step"), (a.mode.is_some(), "--mode")] {
        if given && algo != "subgradient" {
            bail!("{option} applies to --algo subgradient only, not --algo {algo}");
        }
    }
    if a.horizon == Some(0) {
        bail!("--horizon 0: the horizon must be at least 1 step");
    }
    if a.threads == Some(0) {
        bail!("--threads 0: give at least 1 worker thread");
    }
    if a.select && !matches!(algo, "bundle" | "subgradient" | "qp") {
        bail!("--select chooses λ and the loss scale of the MMP objective: use it with --algo bundle, subgradient or qp, not --algo {algo}");
    }
    Ok(())
}

fn record_fit(a: &TrainArgs, model: &mut Model, fit: &MarginFit) {
    model.objective = fit.objective;
    model.iterations = fit.iterations;
    let mut t = json!({
        "tolerance": a.tolerance,
        "stop": fit.stop,
        "lower_bound": finite_or_null(fit.lower_bound),
        "gap": finite_or_null(fit.gap),
        "relative_gap": finite_or_null(fit.gap / fit.objective.abs().max(1e-12)),
        "oracle_calls": fit.oracle_calls,
    });
    if let (Some(t), Some(e)) = (t.as_object_mut(), fit.extra.as_object()) {
        t.extend(e.clone());
    }
    model.training = t;
}

pub fn run(a: &TrainArgs) -> Result<()> {
    if let Some(n) = a.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .ok();
    }
    let t = train(a, None)?;
    t.model.write(&a.output)?;
    // the subgradient learner records the stop; the others poll the same flag between
    // iterations and return what they have
    let interrupted = t.model.training.get("stop") == Some(&json!(StopReason::Interrupted))
        || crate::cli::interrupted();
    if !a.quiet {
        let m = &t.model;
        println!(
            "trained {} ({}) on {}: objective {:.6} after {} iterations in {:.2} s",
            m.algorithm,
            match m.kind {
                ModelKind::Grid => "grid",
                ModelKind::Tabular => "tabular",
            },
            a.dataset.display(),
            m.objective,
            m.iterations,
            t.seconds
        );
        if let Some(g) = m.training.get("gap").and_then(|g| g.as_f64()) {
            let rel = m.training["relative_gap"].as_f64().unwrap_or(f64::NAN);
            println!(
                "certified gap {g:.3e} (relative {rel:.1e}): the optimum of the objective is ≥ {:.6}",
                m.objective - g
            );
        }
        if m.learch.is_some() {
            println!(
                "log-cost bias {:.4} (LEARCH: log c = bias + w·φ + trees)",
                m.bias
            );
        } else if m.kind == ModelKind::Grid {
            println!("bias {:.4}", m.bias);
        }
        if let Some(gaps) = m
            .training
            .get("expert_policy_gap")
            .and_then(|g| g.as_array())
        {
            for (i, g) in gaps.iter().enumerate() {
                println!(
                    "example {i}: demonstrated actions optimal under the learned reward: {:.1}% (max Q-gap {:.3e})",
                    100.0 * g["agreement"].as_f64().unwrap_or(0.0),
                    g["max_gap"].as_f64().unwrap_or(0.0)
                );
            }
        }
        for (n, w) in m.feature_names.iter().zip(&m.weights) {
            println!("  {n:>12} {w:>10.4}");
        }
        println!("model written to {}", a.output.display());
    }
    if interrupted {
        eprintln!(
            "interrupted after {} iterations: the {} model so far was written to {}",
            t.model.iterations,
            if matches!(t.model.algorithm.as_str(), "subgradient" | "bundle") {
                "best"
            } else {
                "latest"
            },
            a.output.display()
        );
        std::process::exit(130);
    }
    Ok(())
}
