//! `mmp eval --model M.json DATASET`: per-path (per-route) and mean cost ratio, loss and
//! overlap (and, on graphs, the match rate).

use anyhow::{bail, Context, Result};
use mmp::eval::{
    evaluate_routes, evaluate_with, summarise, summarise_routes, EvalSummary, PathEval, RouteEval,
    RouteSummary,
};
use mmp::model::{Model, ModelKind};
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

/// Loads a grid model and checks it against the dataset's features.
pub fn load_grid_model(path: &Path, feature_names: &[String]) -> Result<Model> {
    let model = Model::read(path)?;
    if model.kind != ModelKind::Grid {
        bail!(
            "{}: kind: this is a tabular model; grid evaluation needs a grid model",
            path.display()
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

/// Evaluates a model on a grid dataset.
pub fn eval(model_path: &Path, dataset: &Path) -> Result<(Vec<PathEval>, EvalSummary)> {
    let ds = mmp::io::grid::read_grid(dataset)?;
    let model = load_grid_model(model_path, &ds.feature_names)?;
    let evals = evaluate_with(&ds, &|m| model.grid_cost_map(m))
        .with_context(|| dataset.display().to_string())?;
    let summary = summarise(&evals);
    Ok((evals, summary))
}

/// Evaluates a graph model on a graph dataset's routes.
pub fn eval_routes(model_path: &Path, dataset: &Path) -> Result<(Vec<RouteEval>, RouteSummary)> {
    let ds = mmp::io::graph::read_graph_dataset(dataset)?;
    let model = Model::read(model_path)?;
    if model.kind != ModelKind::Graph {
        bail!(
            "{}: kind: this is a {} model; route evaluation needs a graph model",
            model_path.display(),
            model.kind.name()
        );
    }
    if model.feature_names != ds.feature_names {
        bail!(
            "{}: feature_names: the model was trained on {:?}, the data has {:?}",
            model_path.display(),
            model.feature_names,
            ds.feature_names
        );
    }
    let evals = evaluate_routes(&ds, &|g| model.graph_edge_costs(g))
        .with_context(|| dataset.display().to_string())?;
    let summary = summarise_routes(&evals);
    Ok((evals, summary))
}

fn run_routes(a: &EvalArgs) -> Result<()> {
    let (evals, summary) = eval_routes(&a.model, &a.dataset).context("evaluation failed")?;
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
    let (_, kind) = mmp::train::read_format(&a.dataset)?;
    if kind == ModelKind::Graph {
        return run_routes(a);
    }
    let (evals, summary) = eval(&a.model, &a.dataset).context("evaluation failed")?;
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
