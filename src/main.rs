//! The `mmp` command-line tool. Library errors are typed; `anyhow` is used only here.

mod cli;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Maximum Margin Planning: learn a planner's cost function from expert demonstrations,
/// then plan with it in environments it has never seen.
#[derive(Parser)]
#[command(name = "mmp", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the 2-D navigation experiment end to end on built-in defaults: generate data,
    /// train, evaluate on held-out maps, and write pictures and a report.
    Demo(cli::demo::DemoArgs),
    /// Plan optimally in a grid world: prints the policy as arrows and the values.
    Solve {
        /// Grid-world JSON: {"rewards": [[...]], "terminals": [[r, c], ...], "discount": 1.0, "slip": 0.0}
        file: PathBuf,
        /// Print {"values": [[...]], "policy": [["up"|"down"|"left"|"right"|null]]} instead.
        #[arg(long)]
        json: bool,
    },
    /// Learn cost/reward weights from demonstrations by Maximum Margin Planning.
    Train(Box<cli::train::TrainArgs>),
    /// Plan a path on a feature map with a learned grid model.
    Plan(cli::plan::PlanArgs),
    /// Score a grid model on a dataset: cost ratio under the true cost, loss, overlap.
    Eval(cli::eval::EvalArgs),
    /// Write what a model learned on a dataset as .npy: the reward of every state-action row
    /// (tabular) or the cost of every cell (grid), for linear and LEARCH models alike.
    Reward(cli::reward::RewardArgs),
    /// Benchmarks that compare learners on standard problems.
    #[command(subcommand)]
    Bench(cli::bench::BenchCommand),
    /// Highway driving: learn a good and a bad driver from demonstrations (MMP) and show a
    /// few seconds of driving under each learned reward.
    Highway(cli::highway::HighwayArgs),
    /// Learn from a simulated expert's feedback instead of full demonstrations: DAgger
    /// (expert labels on the learner's own plans) or coactive learning (the user improves
    /// part of each proposal).
    Interactive(Box<cli::interactive::InteractiveArgs>),
    /// Generate synthetic datasets.
    #[command(subcommand)]
    Gen(cli::gen::GenCommand),
}

/// Every option of every subcommand takes negative numbers as values, so that a value out
/// of range (`--iterations -5`) reaches the option's own check and is named there, instead of
/// being taken for an unknown flag.
fn negative_numbers(c: clap::Command) -> clap::Command {
    c.mut_args(|a| {
        if a.get_action().takes_values() {
            a.allow_negative_numbers(true)
        } else {
            a
        }
    })
    .mut_subcommands(negative_numbers)
}

fn main() -> ExitCode {
    // Die quietly on a closed pipe (`mmp eval … | head`), as command-line tools do.
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::from_arg_matches(&negative_numbers(Cli::command()).get_matches())
        .unwrap_or_else(|e| e.exit());
    cli::install_interrupt_handler();
    let result = match cli.command {
        Command::Demo(args) => cli::demo::run(&args),
        Command::Solve { file, json } => cli::solve::run(&file, json),
        Command::Train(args) => cli::train::run(&args),
        Command::Gen(cmd) => cli::gen::run(&cmd),
        Command::Bench(cmd) => cli::bench::run(&cmd),
        Command::Highway(args) => cli::highway::run(&args),
        Command::Eval(args) => cli::eval::run(&args),
        Command::Reward(args) => cli::reward::run(&args),
        Command::Plan(args) => cli::plan::run(&args),
        Command::Interactive(args) => cli::interactive::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", cli::words::render(&e));
            ExitCode::FAILURE
        }
    }
}
