//! `mmp eval --model M.json DATASET`: per-path (per-route) and mean cost ratio, loss and
//! overlap (and, on graphs, the match rate).

use anyhow::{bail, Context, Result};
use mmp::data::{GraphDataset, GridDataset};
use mmp::eval::{
    evaluate_routes, evaluate_with, summarise, summarise_routes, EvalSummary, PathEval, RouteEval,
    RouteSummary,
};
use mmp::model::{Model, ModelKind};
use mmp::train::Dataset;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug, Clone)]
pub struct EvalArgs {
    /// Model JSON written by `mmp train`.
    #[arg(long)]
    pub model: PathBuf,
    /// Grid (mmp-grid/1) or graph (mmp-graph/1) dataset manifest; a per-map or per-graph
    /// "true_cost" enables the cost ratio.
    pub dataset: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Loads a model of `kind` for `what` (e.g. "grid evaluation") and checks it against the
/// dataset's features.
pub fn load_model(
    path: &Path,
    kind: ModelKind,
    feature_names: &[String],
    what: &str,
) -> Result<Model> {
    let model = Model::read(path)?;
    if model.kind != kind {
        bail!(
            "{}: kind: this is a {} model; {what} needs a {} model",
            path.display(),
            model.kind.name(),
            kind.name()
        );
    }
    if model.feature_names != feature_names {
        bail!(
            "{}: feature_names: the model was trained on {:?}, the data has {:?}",
            path.display(),
            model.feature_names,
            feature_names
        );
    }
    Ok(model)
}

/// Evaluates a model on a grid dataset read from `dataset`.
pub fn eval(
    model_path: &Path,
    ds: &GridDataset,
    dataset: &Path,
) -> Result<(Vec<PathEval>, EvalSummary)> {
    let model = load_model(
        model_path,
        ModelKind::Grid,
        &ds.feature_names,
        "grid evaluation",
    )?;
    let evals = evaluate_with(ds, &|m| model.grid_cost_map(m))
        .with_context(|| dataset.display().to_string())?;
    let summary = summarise(&evals);
    Ok((evals, summary))
}

/// Evaluates a graph model on the routes of a graph dataset read from `dataset`.
pub fn eval_routes(
    model_path: &Path,
    ds: &GraphDataset,
    dataset: &Path,
) -> Result<(Vec<RouteEval>, RouteSummary)> {
    let model = load_model(
        model_path,
        ModelKind::Graph,
        &ds.feature_names,
        "route evaluation",
    )?;
    let evals = evaluate_routes(ds, &|g| model.graph_edge_costs(g))
        .with_context(|| dataset.display().to_string())?;
    let summary = summarise_routes(&evals);
    Ok((evals, summary))
}

fn run_routes(a: &EvalArgs, ds: &GraphDataset) -> Result<()> {
    let (evals, summary) = eval_routes(&a.model, ds, &a.dataset).context("evaluation failed")?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({"routes": evals, "mean": summary}))?
        );
        return Ok(());
    }
    println!(
        "{:>5} {:>5} {:>11} {:>8} {:>8} {:>7} {:>8} {:>8}",
        "graph", "route", "cost_ratio", "loss", "overlap", "match", "planned", "expert"
    );
    for e in &evals {
        println!(
            "{:>5} {:>5} {:>11} {:>8.3} {:>8.3} {:>7} {:>8} {:>8}",
            e.graph,
            e.route,
            e.cost_ratio.map_or("-".into(), |r| format!("{r:.4}")),
            e.loss,
            e.overlap,
            if e.matched { "yes" } else { "no" },
            e.planned_edges,
            e.expert_edges
        );
    }
    println!(
        "mean over {} routes: cost ratio {}, loss {:.3}, overlap {:.3}, match rate {:.3} (overlap ≥ {})",
        summary.routes,
        summary
            .mean_cost_ratio
            .map_or("- (no true_cost in the dataset)".into(), |r| format!(
                "{r:.4}"
            )),
        summary.mean_loss,
        summary.mean_overlap,
        summary.match_rate,
        mmp::eval::MATCH_OVERLAP
    );
    Ok(())
}

pub fn run(a: &EvalArgs) -> Result<()> {
    let ds = match mmp::train::read_dataset(&a.dataset)? {
        Dataset::Grid(g) => g,
        Dataset::Graph(g) => return run_routes(a, &g),
        Dataset::Tabular(_) => bail!(
            "{}: mmp eval takes grid (mmp-grid/1) or graph (mmp-graph/1) datasets; a tabular model's reward: mmp reward",
            a.dataset.display()
        ),
    };
    let (evals, summary) = eval(&a.model, &ds, &a.dataset).context("evaluation failed")?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({"paths": evals, "mean": summary}))?
        );
        return Ok(());
    }
    println!(
        "{:>4} {:>5} {:>11} {:>8} {:>8} {:>8} {:>8}",
        "map", "path", "cost_ratio", "loss", "overlap", "planned", "expert"
    );
    for e in &evals {
        println!(
            "{:>4} {:>5} {:>11} {:>8.3} {:>8.3} {:>8} {:>8}",
            e.map,
            e.path,
            e.cost_ratio.map_or("-".into(), |r| format!("{r:.4}")),
            e.loss,
            e.overlap,
            e.planned_cells,
            e.expert_cells
        );
    }
    println!(
        "mean over {} paths: cost ratio {}, loss {:.3}, overlap {:.3}",
        summary.paths,
        summary
            .mean_cost_ratio
            .map_or("- (no true_cost in the dataset)".into(), |r| format!(
                "{r:.4}"
            )),
        summary.mean_loss,
        summary.mean_overlap
    );
    Ok(())
}
