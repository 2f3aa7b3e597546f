//! `mmp interactive DATASET --mode dagger|coactive --rounds N -o MODEL.json`.

use crate::cli::log::JsonLines;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use mmp::learn::Control;
use mmp::nav::interactive::{coactive_chart, coactive_dataset, dagger_chart, dagger_dataset};
use mmp::nav::interactive::{
    CoactiveConfig, DaggerConfig, DaggerQueries, InteractiveMode, Outcome,
};
use mmp::train::{read_dataset, Algorithm, Dataset, FlatOptions, TrainConfig};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug, Clone)]
pub struct InteractiveArgs {
    /// A grid or graph dataset with true costs (the simulated expert plans under them),
    /// e.g. from `mmp gen nav` or `mmp gen graph`; its paths (routes) give the queries
    /// (start, goal).
    pub dataset: PathBuf,
    /// dagger: label the learner's own plans and retrain; coactive: the user improves a
    /// window of each proposal, the preference perceptron updates.
    #[arg(long, value_enum)]
    pub mode: InteractiveMode,
    /// Rounds (DAgger: after the first fit; coactive: one proposal each).
    #[arg(long)]
    pub rounds: usize,
    /// Where to write the model (atomically).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The learning-curve picture [default: OUTPUT with .png].
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write one JSON line per round to this file as it ends (DAgger: round, expert paths,
    /// aggregate, held-out ratios, λ; coactive: round, regret, average regret, improved,
    /// weights).
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// A held-out dataset of the same kind with true costs to score on (DAgger: each round; coactive:
    /// every 10 rounds and the last).
    #[arg(long)]
    pub test: Option<PathBuf>,
    /// DAgger: ask the expert from every K-th cell (node) of the learner's plan [default: 8].
    #[arg(long)]
    pub every: Option<usize>,
    /// DAgger: the queries the learner plans in rounds ≥ 1: fresh random ones (as many as
    /// the demonstrations, labelled from the start on) or the original ones (labelled after
    /// the start) [default: fresh].
    #[arg(long, value_enum)]
    pub queries: Option<DaggerQueries>,
    /// DAgger with fresh queries: plan N random queries for each one asked; ask the expert
    /// about the first half as they come and about the plans of the rest the model doubts
    /// most (the largest hinge each plan would pay as a demonstration, relative to its
    /// cost); 1 asks about random queries as they come [default: 16; 1 with --queries
    /// original].
    #[arg(long, value_name = "N")]
    pub candidates: Option<usize>,
    /// DAgger: skip the batch baseline (as many expert paths for random queries).
    #[arg(long)]
    pub no_baseline: bool,
    /// DAgger: the learner retrained each round [default: bundle].
    #[arg(long, value_enum)]
    pub algo: Option<Algorithm>,
    /// DAgger: regularisation λ₀ of the first fit, kept per original demonstration in later
    /// rounds (λ_r = λ₀·n₀/n_r) [default: chosen by cross-validation, as `mmp train`].
    #[arg(long, allow_negative_numbers = true)]
    pub lambda: Option<f64>,
    /// Coactive: moves (edges) of the proposal the user improves [default: 16].
    #[arg(long)]
    pub window: Option<usize>,
    /// Coactive: perceptron step η of θ ← Π(θ + η Δ), Δ the feature difference of the
    /// proposal and its improvement [default: 0.1].
    #[arg(long, allow_negative_numbers = true)]
    pub step: Option<f64>,
    /// Coactive: normalise each update, θ ← Π(θ + η Δ/‖Δ‖): every update moves θ by η (η is
    /// then in θ's units).
    #[arg(long)]
    pub normalized_step: bool,
    /// Coactive: return the last iterate θ_T instead of the averaged θ̄_T.
    #[arg(long)]
    pub last_iterate: bool,
    /// Weights of either sign, the cost kept ≥ ε over the training features' range (as
    /// `mmp train --signed-weights`). DAgger: its fits and batch baseline alike [default:
    /// chosen with λ at round 0, as `mmp train` does, and kept]; coactive: the perceptron
    /// on each feature and its complement [default: nonnegative].
    #[arg(long, conflicts_with = "nonnegative_weights")]
    pub signed_weights: bool,
    /// Nonnegative weights (DAgger: without cross-validating the choice; coactive: the
    /// default).
    #[arg(long)]
    pub nonnegative_weights: bool,
    /// Seed (coactive query order and windows; DAgger's fresh and baseline queries).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

/// A grid or graph dataset (tabular data have no simulated expert).
fn read(path: &Path) -> Result<Dataset> {
    match read_dataset(path)? {
        Dataset::Tabular(_) => anyhow::bail!(
            "{}: interactive learning takes grid (mmp-grid/1) or graph (mmp-graph/1) datasets",
            path.display()
        ),
        d => Ok(d),
    }
}

fn bar(len: usize, quiet: bool) -> ProgressBar {
    let bar = if quiet || !std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::hidden())
    } else {
        ProgressBar::new(len as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} [{elapsed_precise}] {msg}")
            .expect("a valid template"),
    );
    bar
}

fn step(bar: &ProgressBar, pos: usize, msg: String) -> Control {
    bar.set_position(pos as u64);
    bar.set_message(msg);
    if crate::cli::interrupted() {
        Control::Stop
    } else {
        Control::Continue
    }
}

pub fn run(a: &InteractiveArgs) -> Result<()> {
    let plot = a
        .plot
        .clone()
        .unwrap_or_else(|| a.output.with_extension("png"));
    mmp::io::check_writable(&a.output)?;
    mmp::io::check_writable(&plot)?;
    if let Some(log) = &a.log {
        mmp::io::check_writable(log)?;
    }
    if a.rounds == 0 {
        anyhow::bail!("--rounds 0: give at least 1");
    }
    let data = read(&a.dataset)?;
    let test = a.test.as_deref().map(read).transpose()?;
    let file = a.dataset.display().to_string();
    if a.mode == InteractiveMode::Dagger {
        for (given, option) in [
            (a.window.is_some(), "--window"),
            (a.step.is_some(), "--step"),
            (a.normalized_step, "--normalized-step"),
            (a.last_iterate, "--last-iterate"),
        ] {
            if given {
                anyhow::bail!("{option}: applies to --mode coactive only");
            }
        }
        let defaults = DaggerConfig::default();
        let train = defaults.train.clone();
        let learner = FlatOptions {
            algorithm: Some(a.algo.unwrap_or(train.algorithm())),
            lambda: a.lambda,
            ..Default::default()
        }
        .learner()
        .with_context(|| file.clone())?;
        let config = DaggerConfig {
            rounds: a.rounds,
            every: a.every.unwrap_or(defaults.every),
            train: TrainConfig {
                learner,
                signed_weights: crate::cli::train::signs(a.signed_weights, a.nonnegative_weights),
                ..train
            },
            baseline: !a.no_baseline,
            seed: a.seed,
            queries: a.queries.unwrap_or_default(),
            candidates: a.candidates,
        };
        // the learner trains on full expert paths of grid maps (routes of graphs)
        config
            .train
            .validate_for_kind(data.kind())
            .with_context(|| file.clone())?;
        let b = bar(a.rounds + 1, a.quiet);
        let mut log = round_log(a)?;
        let mut progress = |r: &mmp::nav::interactive::DaggerRound| {
            log.iter_mut().for_each(|l| {
                l.write(r);
            });
            step(&b, r.round + 1, format!("{} expert paths", r.expert_paths))
        };
        let out = dagger_dataset(&data, test.as_ref(), &config, &mut progress)
            .with_context(|| file.clone())?;
        b.finish_and_clear();
        log.iter_mut().try_for_each(JsonLines::finish)?;
        finish(a, &plot, out.table(), dagger_chart(&out.rounds)?, out)
    } else {
        for (given, option) in [
            (a.every.is_some(), "--every"),
            (a.queries.is_some(), "--queries"),
            (a.candidates.is_some(), "--candidates"),
            (a.no_baseline, "--no-baseline"),
            (a.algo.is_some(), "--algo"),
            (a.lambda.is_some(), "--lambda"),
        ] {
            if given {
                anyhow::bail!("{option}: applies to --mode dagger only");
            }
        }
        let defaults = CoactiveConfig::default();
        let config = CoactiveConfig {
            rounds: a.rounds,
            window: a.window.unwrap_or(defaults.window),
            step: a.step.unwrap_or(defaults.step),
            normalized: a.normalized_step,
            averaged: !a.last_iterate,
            seed: a.seed,
            signed_weights: a.signed_weights,
            ..defaults
        };
        let b = bar(a.rounds, a.quiet);
        let mut log = round_log(a)?;
        let mut progress = |r: &mmp::nav::interactive::CoactiveRound| {
            log.iter_mut().for_each(|l| {
                l.write(r);
            });
            step(
                &b,
                r.round,
                format!("average regret {:.4}", r.average_regret),
            )
        };
        let out = coactive_dataset(&data, test.as_ref(), &config, &mut progress)
            .with_context(|| file.clone())?;
        b.finish_and_clear();
        log.iter_mut().try_for_each(JsonLines::finish)?;
        finish(a, &plot, out.summary(), coactive_chart(&out.rounds)?, out)
    }
}

/// `--log`: one JSON line per round as it ends (a failed write is reported when the run
/// ends, not mid-round).
fn round_log(a: &InteractiveArgs) -> Result<Option<JsonLines>> {
    a.log
        .as_deref()
        .map(|p| JsonLines::open(p, false))
        .transpose()
}

/// Writes the model and the picture, prints the summary, exits 130 when interrupted.
fn finish<R>(
    a: &InteractiveArgs,
    plot: &Path,
    summary: String,
    img: mmp::render::Canvas,
    out: Outcome<R>,
) -> Result<()> {
    let (model, interrupted) = (out.model, out.interrupted);
    model.write(&a.output)?;
    mmp::io::png::write_png(plot, &img)?;
    if !a.quiet {
        print!("{summary}");
        println!(
            "model written to {}, learning curve to {}",
            a.output.display(),
            plot.display()
        );
    }
    if interrupted || crate::cli::interrupted() {
        eprintln!(
            "interrupted: the model so far was written to {}",
            a.output.display()
        );
        std::process::exit(130);
    }
    Ok(())
}
