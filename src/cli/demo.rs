//! `mmp demo [--out DIR]`: the paper's 2-D navigation experiment end to end on built-in
//! defaults ([`mmp::nav::demo`]); this shell prints its progress and what it wrote.

use super::train::TrainObserver;
use anyhow::Result;
use mmp::nav::demo::{run_demo, DemoConfig};
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct DemoArgs {
    /// Output folder (created if needed).
    #[arg(long, default_value = "mmp-demo")]
    pub out: PathBuf,
    /// Map side in cells.
    #[arg(long, default_value_t = 128)]
    pub size: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

pub fn run(a: &DemoArgs) -> Result<()> {
    let config = DemoConfig {
        size: a.size,
        seed: a.seed,
    };
    // quiet: no progress bar, but Ctrl-C still stops training
    let mut observer = TrainObserver::new(0, None, false, true)?;
    let outcome = run_demo(&config, &a.out, &mut observer, &mut |s| eprintln!("{s}"))?;
    let h = &outcome.heldout;
    println!(
        "mmp demo: held-out mean cost ratio {:.4} over {} paths (1.0 = as good as the expert), mean loss {:.3}, overlap {:.3}; {:.1} s",
        h.mean_cost_ratio.unwrap_or(f64::NAN),
        h.paths,
        h.mean_loss,
        h.mean_overlap,
        outcome.seconds
    );
    println!("wrote:");
    for w in &outcome.files {
        println!("  {}", w.display());
    }
    println!("  {} (datasets)", outcome.data.display());
    Ok(())
}
