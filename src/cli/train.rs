//! `mmp train DATASET --output MODEL.json`.

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use mmp::learn::subgradient::{Mode, StepRule};
use mmp::learn::{Control, IterationRecord, Observer, StopReason};
use mmp::train::{
    Algorithm, Checkpoint, Checkpointing, Dataset, FlatOptions, SelectConfig, TrainConfig, Training,
};
use serde_json::json;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    /// projected L-BFGS over the positive-cost box on grid data, where waypoint demonstrations
    /// are learned by their likelihood, latent MaxEnt), Abbeel & Ng's projection method (tabular) or
    /// LEARCH/MMPBoost (nonlinear exponentiated functional gradient with regression trees).
    /// [default: bundle; maxent for grid datasets with waypoint demonstrations]
    #[arg(long, value_enum)]
    pub algo: Option<Algorithm>,
    /// Horizon T in steps. Tabular data: every learner but MaxEnt trains on the T-step
    /// time-unrolled MDP (for demonstrations of T steps; default: none, the MDP as given);
    /// MaxEnt runs T-step soft backups (default infinite, discounted; needed when the discount
    /// is 1). Grid (graph) data, MaxEnt only: the most moves (edges) a path (route) may take
    /// (default: twice each expert path's).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// LEARCH: regression-tree depth (0: the log-linear variant). [default: 3]
    #[arg(long)]
    pub learch_depth: Option<usize>,
    /// LEARCH: step η of η_t = η/√t. [default: 0.5; on graphs 0.02, where the trees
    /// correct the linear model]
    #[arg(long, allow_negative_numbers = true)]
    pub learch_step: Option<f64>,
    /// LEARCH: multiplicative margin α, loss-augmented cost c·(1 − α·m) (grid and graph
    /// data; tabular data add the loss to the reward instead). [default: 0.5; on graphs 0,
    /// where the linear model the trees multiply carries the margin]
    #[arg(long, allow_negative_numbers = true)]
    pub learch_margin: Option<f64>,
    /// Regularisation λ of λ/2‖w‖², fixed. Default: bundle, subgradient and qp choose it by
    /// 5-fold cross-validation (as --select does) when the data has at least 5 paths,
    /// examples or demonstrations to hold out and the choice is estimated to take at most
    /// 60 s on one core, and use 0.01 otherwise (the run says which); the other learners
    /// use 0.01.
    #[arg(long, allow_negative_numbers = true)]
    pub lambda: Option<f64>,
    /// Loss: state | action (tabular) | smoothed (grid; grows with distance from the path).
    /// Default: the dataset's own (tabular), state (grid).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(mmp::learn::LOSS_NAMES))]
    pub loss: Option<String>,
    /// Loss scale ℓ. Default: the dataset's own (tabular), 1 (grid).
    #[arg(long, allow_negative_numbers = true)]
    pub loss_scale: Option<f64>,
    /// Width σ (cells) of the smoothed grid loss (--loss smoothed). [default: 2]
    #[arg(long, allow_negative_numbers = true)]
    pub loss_sigma: Option<f64>,
    /// Iterations: bundle rounds (one loss-augmented plan per example each), subgradient
    /// steps (epochs in online mode), the QP's interior-point iteration limit, MaxEnt L-BFGS
    /// iterations, LEARCH trees, projection-method rounds. [default: 500]
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Subgradient step rule: 1/t (α_t = 1/(λt)), const:ALPHA (α ≤ 1/λ), sqrt:C (α_t = C/√t).
    /// [default: 1/t]
    #[arg(long)]
    pub step: Option<StepRule>,
    /// Subgradient mode. batch: all examples per step; online: one example per step, shuffled
    /// by --seed. [default: batch]
    #[arg(long, value_enum)]
    pub mode: Option<Mode>,
    /// Subgradient: seed of the online order. [default: 0]
    #[arg(long)]
    pub seed: Option<u64>,
    /// Stop once the certified relative gap (upper − lower bound) / |upper| falls below this
    /// (0: run all iterations); bundle and subgradient; the projection method's ε.
    /// [default: 1e-6]
    #[arg(long, allow_negative_numbers = true)]
    pub tolerance: Option<f64>,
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
    /// table, then train the final model with the chosen pair (bundle, subgradient or qp);
    /// on grid and graph data the weights' signs are chosen too unless given.
    #[arg(long, conflicts_with_all = ["lambda", "loss_scale"])]
    pub select: bool,
    /// --select: the λ values to try.
    #[arg(
        long,
        requires = "select",
        allow_negative_numbers = true,
        value_delimiter = ',',
        default_value = "0.00001,0.0001,0.001,0.01,0.1,1,10"
    )]
    pub select_lambdas: Vec<f64>,
    /// --select: the loss scales to try (default: the dataset's own, 1 on grids; the
    /// objective depends on λ and the loss scale only through their product).
    #[arg(
        long,
        requires = "select",
        value_delimiter = ',',
        allow_negative_numbers = true
    )]
    pub select_loss_scales: Option<Vec<f64>>,
    /// --select: number of folds.
    #[arg(long, requires = "select", default_value_t = 5)]
    pub folds: usize,
    /// Grid datasets with waypoint demonstrations: at most this many rounds of completing
    /// the demonstrations under the learned cost and retraining [default: 20] (from each of several starting costs, the best kept;
    /// not maxent, which learns the waypoints by their likelihood without completions).
    #[arg(long)]
    pub latent_rounds: Option<usize>,
    /// Grid and graph data: weights of either sign (a cost that falls with a feature, such
    /// as a track cheaper than open ground), the cost kept ≥ ε over the range of the
    /// training features (complement features, folded back: the model stores signed
    /// weights and a cost floor for maps outside that range). Not with learch, whose cost
    /// takes either sign already. [default: chosen with λ by cross-validation when λ is
    /// chosen so (the lower held-out score; the run says which), else nonnegative]
    #[arg(long, conflicts_with = "nonnegative_weights")]
    pub signed_weights: bool,
    /// Grid and graph data: nonnegative weights (every feature can only raise the cost),
    /// without cross-validating the choice.
    #[arg(long)]
    pub nonnegative_weights: bool,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

impl TrainArgs {
    /// The library's configuration for these arguments on `data` (`None`: not read yet, the
    /// learner not given is then the bundle method's): the flat flags mapped into the chosen
    /// learner's options once ([`FlatOptions::learner_for`] refuses a flag it does not read);
    /// the library checks ranges and applicability.
    pub fn config(&self, data: Option<&Dataset>) -> Result<TrainConfig, mmp::train::TrainError> {
        let flat = FlatOptions {
            algorithm: self.algo,
            lambda: self.lambda,
            iterations: self.iterations,
            tolerance: self.tolerance,
            step: self.step,
            mode: self.mode,
            seed: self.seed,
            learch_depth: self.learch_depth,
            learch_step: self.learch_step,
            learch_margin: self.learch_margin,
        };
        let learner = match data {
            Some(d) => flat.learner_for(d)?,
            None => flat.learner()?,
        };
        Ok(TrainConfig {
            learner,
            loss: TrainConfig::loss_named(self.loss.as_deref(), self.loss_sigma)?,
            loss_scale: self.loss_scale,
            horizon: self.horizon,
            threads: self.threads,
            select: self.select.then(|| SelectConfig {
                lambdas: self.select_lambdas.clone(),
                loss_scales: self.select_loss_scales.clone(),
                folds: self.folds,
            }),
            latent_rounds: self.latent_rounds,
            signed_weights: signs(self.signed_weights, self.nonnegative_weights),
        })
    }
}

/// The weights' signs of `--signed-weights` / `--nonnegative-weights` (`None`: neither,
/// the library decides).
pub fn signs(signed: bool, nonnegative: bool) -> Option<bool> {
    match (signed, nonnegative) {
        (true, _) => Some(true),
        (_, true) => Some(false),
        _ => None,
    }
}

/// Progress bar, JSON-lines log and Ctrl-C, kept apart from the learner.
pub struct TrainObserver {
    bar: ProgressBar,
    log: Option<crate::cli::log::JsonLines>,
    start: Instant,
}

impl TrainObserver {
    pub fn new(iterations: usize, log: Option<&Path>, append: bool, quiet: bool) -> Result<Self> {
        let bar = if quiet || !std::io::stderr().is_terminal() {
            ProgressBar::with_draw_target(Some(iterations as u64), ProgressDrawTarget::hidden())
        } else {
            ProgressBar::new(iterations as u64)
        };
        bar.set_style(
            ProgressStyle::with_template(
                "{bar:30} {pos}/{len} [{elapsed_precise}] {per_sec} {msg}",
            )
            .expect("a valid template"),
        );
        let log = log
            .map(|p| crate::cli::log::JsonLines::open(p, append))
            .transpose()?;
        Ok(TrainObserver {
            bar,
            log,
            start: Instant::now(),
        })
    }
    pub fn finish(&mut self) -> Result<()> {
        self.bar.finish_and_clear();
        match &mut self.log {
            Some(log) => log.finish(),
            None => Ok(()),
        }
    }
}

impl Observer for TrainObserver {
    fn observe(&mut self, r: &IterationRecord) -> Control {
        self.bar.set_position(r.iteration as u64);
        self.bar.set_message(format!(
            "objective {:.6} gap {:.2e}",
            r.best_objective, r.gap
        ));
        if let Some(log) = &mut self.log {
            let mut line = serde_json::to_value(r).unwrap_or_default();
            line["elapsed_s"] = json!(self.start.elapsed().as_secs_f64());
            if !log.write(&line) {
                return Control::Stop;
            }
        }
        self.poll()
    }
    fn poll(&mut self) -> Control {
        if crate::cli::interrupted() {
            return Control::Stop;
        }
        Control::Continue
    }
}

/// Trains on an already-read dataset (nothing is written but the log and checkpoints).
pub fn train_on(
    a: &TrainArgs,
    config: &TrainConfig,
    data: &Dataset,
) -> Result<mmp::train::Trained> {
    let file = a.dataset.display().to_string();
    let at = |e: mmp::train::TrainError| anyhow::Error::new(e).context(file.clone());
    config.validate(data).map_err(at)?;
    if !a.quiet {
        for advice in data.advice(config) {
            eprintln!("warning: {file}: {}", super::words::advice(&advice));
        }
    }
    let resume = match &a.resume {
        Some(p) => Some(Checkpoint::read(p)?),
        None => None,
    };
    let mut obs = TrainObserver::new(
        config.learner.iterations(),
        a.log.as_deref(),
        a.resume.is_some(),
        a.quiet,
    )?;
    if let Some(ck) = &resume {
        obs.bar.set_position(ck.iteration() as u64);
    }
    let resume_at = |e: mmp::train::TrainError| match (&e, &a.resume) {
        (mmp::train::TrainError::Checkpoint { .. }, Some(p)) => {
            anyhow::Error::new(e).context(p.display().to_string())
        }
        _ => at(e),
    };
    let checkpoints =
        Checkpointing::new(a.checkpoint.as_deref(), a.checkpoint_every, resume).map_err(at)?;
    let trained = Training::new(data, config)
        .checkpoints(checkpoints)
        .label(file.clone())
        .run(&mut obs)
        .map_err(resume_at);
    obs.finish()?;
    if trained.is_err() && crate::cli::interrupted() {
        if config.algorithm() == mmp::train::Algorithm::Qp {
            eprintln!("interrupted: the QP solve was stopped; no model was written");
        } else {
            eprintln!("interrupted while choosing λ by cross-validation; no model was written");
        }
        std::process::exit(130);
    }
    let mut trained = trained?;
    trained.model.training.dataset = Some(file);
    Ok(trained)
}

pub fn run(a: &TrainArgs) -> Result<()> {
    // every output must be writable before any work
    mmp::io::check_writable(&a.output)?;
    if let Some(p) = &a.checkpoint {
        mmp::io::check_writable(p)?;
    }
    // the flags' own checks before the data are read (a flag the bundle method does not
    // read, no other default learner reads either), then the learner the data default to
    a.config(None)
        .with_context(|| a.dataset.display().to_string())?;
    let data = mmp::train::read_dataset(&a.dataset)?;
    let config = a
        .config(Some(&data))
        .with_context(|| a.dataset.display().to_string())?;
    let t = train_on(a, &config, &data)?;
    if let (Some(sel), false) = (&t.selection, a.quiet) {
        print!("{sel}");
    }
    if !a.quiet {
        for advice in t.advice() {
            eprintln!(
                "warning: {}: {}",
                a.dataset.display(),
                super::words::advice(&advice)
            );
        }
    }
    t.model.write(&a.output)?;
    let interrupted = t.stop == StopReason::Interrupted || crate::cli::interrupted();
    if !a.quiet {
        print!("{}", t.summary(&a.dataset.display().to_string()));
        println!("model written to {}", a.output.display());
    }
    if interrupted {
        eprintln!(
            "interrupted after {} iterations: the {} model so far was written to {}",
            t.model.iterations,
            if matches!(
                t.model.algorithm.learner(),
                Some(Algorithm::Subgradient | Algorithm::Bundle)
            ) {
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
