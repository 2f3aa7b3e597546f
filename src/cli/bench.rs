//! `mmp bench objectworld`: EVD against the number of demonstrations for every learner.

use anyhow::{Context, Result};
use mmp::objectworld::BenchConfig;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Subcommand, Debug, Clone)]
pub enum BenchCommand {
    /// The objectworld benchmark (Levine et al. 2011): expected value difference (EVD) and
    /// misprediction rate against the number of 8-step demonstrations, on the training world
    /// and on freshly generated transfer worlds, for each learner, with time per fit. Learners
    /// train on the 8-step time-unrolled MDP (so the demonstrations' flow is feasible) and
    /// are scored with the infinite-horizon optimal policy of the learned reward.
    Objectworld {
        /// Comma-separated numbers of demonstrations.
        #[arg(long, value_delimiter = ',', default_value = "4,8,16,32,64,128")]
        demos: Vec<usize>,
        /// Worlds per setting (mean and standard deviation are reported).
        #[arg(long, default_value_t = 8)]
        restarts: usize,
        /// Grid side.
        #[arg(long, default_value_t = 32)]
        size: usize,
        /// continuous or discrete features.
        #[arg(long, value_enum, default_value = "continuous")]
        features: mmp::objectworld::FeatureKind,
        /// Comma-separated learners: mmp (subgradient, --loss), qp (the same MMP problem solved
        /// exactly by Clarabel), maxent, learch (regression trees, exponentiated costs),
        /// learch-auto (LEARCH as `mmp train` runs it: trees and step chosen by
        /// cross-validation; not in the default list, its choice takes 10–20 s per fit),
        /// projection.
        #[arg(
            long,
            value_enum,
            value_delimiter = ',',
            default_value = "mmp,qp,maxent,learch,projection"
        )]
        learners: Vec<mmp::objectworld::BenchLearner>,
        /// MMP loss: state (default) or action. (With the action loss the max-margin optimum
        /// on this protocol is w ≈ 0, whose policy is arbitrary: EVD ≈ 37, as the reference's
        /// ≈ 38.)
        #[arg(long, value_enum, default_value = "state")]
        loss: mmp::learn::LossKind,
        /// MMP loss scale ℓ.
        #[arg(long, default_value_t = 1.0)]
        loss_scale: f64,
        /// Regularisation λ for mmp and maxent.
        #[arg(long, default_value_t = 0.01)]
        lambda: f64,
        /// Iterations for mmp (subgradient), maxent (L-BFGS) and learch (trees).
        #[arg(long, default_value_t = 200)]
        iterations: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Folder for objectworld.json and objectworld.png.
        #[arg(long, default_value = "mmp-bench")]
        out: PathBuf,
    },
}

pub fn run(cmd: &BenchCommand) -> Result<()> {
    let BenchCommand::Objectworld {
        demos,
        restarts,
        size,
        features,
        learners,
        loss,
        loss_scale,
        lambda,
        iterations,
        seed,
        out,
    } = cmd;
    let config = BenchConfig {
        demos: demos.clone(),
        restarts: *restarts,
        size: *size,
        features: *features,
        learners: learners.clone(),
        loss: *loss,
        loss_scale: *loss_scale,
        lambda: *lambda,
        iterations: *iterations,
        seed: *seed,
    };
    config.check()?;
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let t0 = Instant::now();
    let results = config.run(&mut |r, c| {
        if c + 1 == demos.len() {
            eprintln!(
                "[{:6.1} s] restart {}/{} done",
                t0.elapsed().as_secs_f64(),
                r + 1,
                restarts
            );
        }
        !crate::cli::interrupted()
    })?;
    print!("{}", results.text());
    let png = out.join("objectworld.png");
    mmp::io::png::write_png(&png, &results.chart()?)?;
    let js = out.join("objectworld.json");
    mmp::io::write_json(&js, &results.json())?;
    println!(
        "wrote {} and {} ({:.1} s)",
        js.display(),
        png.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
