//! `mmp reward --model M.json DATASET -o OUT`: what a model learned, as `.npy` arrays.

use anyhow::{Context, Result};
use mmp::model::Model;
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct RewardArgs {
    /// Model JSON written by `mmp train` (linear or LEARCH).
    #[arg(long)]
    pub model: PathBuf,
    /// The dataset whose features the reward is evaluated on (mmp-tabular/1, mmp-grid/1 or
    /// mmp-graph/1).
    pub dataset: PathBuf,
    /// Where to write: one float64 .npy for a dataset of one example or map (tabular: the
    /// reward of row s·A + a, shape (n_states·n_actions,), terminal rows 0; grid: the (H, W)
    /// cell cost map, inf on blocked cells; graph: the (E,) edge costs in the order of the
    /// graph's edges), else a folder of example{k}.npy / map{k}.npy / graph{k}.npy.
    #[arg(short, long)]
    pub output: PathBuf,
}

pub fn run(a: &RewardArgs) -> Result<()> {
    let model = Model::read(&a.model)?;
    let data = mmp::train::read_dataset(&a.dataset)?;
    let arrays = model
        .reward_of(&data)
        .with_context(|| format!("{} on {}", a.model.display(), a.dataset.display()))?;
    let prefix = match data {
        mmp::train::Dataset::Grid(_) => "map",
        mmp::train::Dataset::Tabular(_) => "example",
        mmp::train::Dataset::Graph(_) => "graph",
    };
    if let [one] = arrays.as_slice() {
        mmp::io::check_writable(&a.output)?;
        mmp::io::npy::write_f64(&a.output, &one.shape, &one.values)?;
        println!(
            "wrote {} ({prefix} 0, shape {:?})",
            a.output.display(),
            one.shape
        );
        return Ok(());
    }
    std::fs::create_dir_all(&a.output)
        .with_context(|| format!("{}: cannot create the folder", a.output.display()))?;
    for (k, r) in arrays.iter().enumerate() {
        let path = a.output.join(format!("{prefix}{k}.npy"));
        mmp::io::npy::write_f64(&path, &r.shape, &r.values)?;
    }
    println!(
        "wrote {} arrays ({prefix}0.npy … {prefix}{}.npy) to {}",
        arrays.len(),
        arrays.len() - 1,
        a.output.display()
    );
    Ok(())
}
