//! `mmp gen tabular|nav`: synthetic datasets with known answers.

use anyhow::Result;
use mmp::synth::{tabular_gridworlds, TabularSynth};
use std::path::PathBuf;

#[derive(clap::Subcommand, Debug, Clone)]
pub enum GenCommand {
    /// Stochastic grid worlds with demos of the optimal policy for a hidden linear reward
    /// (written as one mmp-tabular/1 file; the hidden weights go to FILE.truth.json).
    Tabular {
        /// Output dataset file.
        #[arg(long)]
        out: PathBuf,
        /// Grid side (states = size²).
        #[arg(long, default_value_t = 5)]
        size: usize,
        /// Number of examples (each its own random feature map).
        #[arg(long, default_value_t = 3)]
        examples: usize,
        /// Feature dimension.
        #[arg(long, default_value_t = 4)]
        dim: usize,
        /// Slip probability.
        #[arg(long, default_value_t = 0.3)]
        slip: f64,
        /// Discount.
        #[arg(long, default_value_t = 0.9)]
        discount: f64,
        /// Demonstrations per example.
        #[arg(long, default_value_t = 8)]
        demos: usize,
        /// Steps per demonstration (keep γ^len small: truncated demos bias μ).
        #[arg(long, default_value_t = 60)]
        demo_len: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
}

pub fn run(cmd: &GenCommand) -> Result<()> {
    match cmd {
        GenCommand::Tabular {
            out,
            size,
            examples,
            dim,
            slip,
            discount,
            demos,
            demo_len,
            seed,
        } => {
            anyhow::ensure!(
                *size >= 2 && *examples >= 1 && *dim >= 1 && *demos >= 1 && *demo_len >= 1,
                "size ≥ 2, examples ≥ 1, dim ≥ 1, demos ≥ 1 and demo-len ≥ 1 are required"
            );
            anyhow::ensure!(
                (0.0..=1.0).contains(slip),
                "--slip {slip} is outside [0, 1]"
            );
            anyhow::ensure!(
                *discount > 0.0 && *discount < 1.0,
                "--discount {discount} must lie in (0, 1) (these worlds have no terminals)"
            );
            let (ds, w) = tabular_gridworlds(&TabularSynth {
                size: *size,
                examples: *examples,
                dim: *dim,
                slip: *slip,
                discount: *discount,
                demos_per_example: *demos,
                demo_len: *demo_len,
                seed: *seed,
            });
            mmp::io::tabular::write_tabular(out, &ds)?;
            let truth = out.with_extension("truth.json");
            mmp::io::write_json(&truth, &serde_json::json!({"true_weights": w}))?;
            println!(
                "wrote {} ({} examples) and {}",
                out.display(),
                examples,
                truth.display()
            );
            Ok(())
        }
    }
}
