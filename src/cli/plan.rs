//! `mmp plan --model M.json --features MAP.npy --start R,C --goal R,C` on a grid map, or
//! `mmp plan --model M.json --graph DATASET.json [--graph-index K] --start NODE --goal NODE`
//! on a graph of a graph dataset.

use anyhow::Result;
use mmp::render::figure::{cost_panel, Figure, Key};
use mmp::render::{cell_scale, draw_path, PLANNED};
use serde_json::json;
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
#[command(group(clap::ArgGroup::new("world").required(true).args(["features", "graph"])))]
pub struct PlanArgs {
    /// Model JSON written by `mmp train` (a grid model with --features, a graph model with
    /// --graph).
    #[arg(long)]
    pub model: PathBuf,
    /// Feature map: .npy of shape (H, W, d), float32 or float64, d as in the model.
    #[arg(long)]
    pub features: Option<PathBuf>,
    /// Optional blocked mask: .npy bool of shape (H, W) (with --features).
    #[arg(long, requires = "features")]
    pub blocked: Option<PathBuf>,
    /// Graph dataset manifest (mmp-graph/1) whose graph to plan on.
    #[arg(long)]
    pub graph: Option<PathBuf>,
    /// Which graph of the dataset (with --graph).
    #[arg(long, requires = "graph", default_value_t = 0)]
    pub graph_index: usize,
    /// Start: cell "row,col" on a grid map, node id on a graph.
    #[arg(long)]
    pub start: String,
    /// Goal: cell "row,col" on a grid map, node id on a graph.
    #[arg(long)]
    pub goal: String,
    /// Draw the path over the learned cost map (the route over the graph's edges coloured
    /// by learned cost; the graph needs coordinates) into this PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
}

pub(crate) fn parse_node(option: &str, s: &str) -> Result<usize> {
    s.trim().parse::<usize>().map_err(|e| {
        anyhow::anyhow!("{option} {s:?}: expected a node id (a nonnegative integer): {e}")
    })
}

fn parse_cell(s: &str) -> Result<(usize, usize), String> {
    let (r, c) = s
        .split_once(',')
        .ok_or_else(|| format!("{s:?}: expected ROW,COL"))?;
    let p = |v: &str| v.trim().parse::<usize>().map_err(|e| format!("{s:?}: {e}"));
    Ok((p(r)?, p(c)?))
}

pub fn run(a: &PlanArgs) -> Result<()> {
    if let Some(png) = &a.png {
        mmp::io::check_writable(png)?;
    }
    match (&a.features, &a.graph) {
        (Some(features), None) => run_grid(a, features),
        (None, Some(graph)) => super::plan_graph::run(a, graph),
        _ => anyhow::bail!("give --features (a grid map) or --graph (a graph dataset), not both"),
    }
}

fn run_grid(a: &PlanArgs, features: &std::path::Path) -> Result<()> {
    let cell = |option: &str, s: &str| {
        parse_cell(s).map_err(|e| anyhow::anyhow!("{option} {e} (a cell ROW,COL on a grid map)"))
    };
    let (start, goal) = (cell("--start", &a.start)?, cell("--goal", &a.goal)?);
    // read in place: one query, the file mapped for the short life of this process
    let map = mmp::io::grid::read_map_in_place(features, a.blocked.as_deref(), None)?;
    let model = mmp::model::Model::read(&a.model)?;
    // the cost map is only needed for the picture; without one the model's costs go
    // straight into the search (`Model::plan`)
    let planned = if a.png.is_some() {
        model
            .plan_with_costs(&map, start, goal)
            .map(|(path, cost)| (path, Some(cost)))
    } else {
        model.plan(&map, start, goal).map(|path| (path, None))
    };
    let (path, cost) = planned.map_err(|e| match e {
        mmp::model::ModelError::Kind { .. } => anyhow::anyhow!("{}: {e}", a.model.display()),
        mmp::model::ModelError::Dimension { .. } => {
            anyhow::anyhow!("{}: {e}", features.display())
        }
        e => anyhow::Error::new(e).context(format!("planning from {start:?} to {goal:?}")),
    })?;
    if let (Some(png), Some(cost)) = (&a.png, &cost) {
        let s = cell_scale(map.rows().max(map.cols()), 768);
        let mut panel = cost_panel(
            &format!(
                "{}: cost {:.4}, {} cells",
                features.display(),
                path.cost,
                path.cells.len()
            ),
            map.rows(),
            map.cols(),
            cost,
            s,
        );
        draw_path(
            &mut panel.image,
            &path.cells,
            s,
            PLANNED,
            (s as f64 * 0.6).max(2.0),
        );
        let figure = Figure {
            title: format!("planned with {}", a.model.display()),
            panels: vec![panel],
            columns: 1,
            legend: vec![Key::Line(PLANNED, "planned path".into()), Key::Start, Key::Goal],
            notes: vec!["Colour: the model's cost per cell on a logarithmic scale between the 2nd and 98th percentile; blocked cells black.".into()],
        };
        mmp::io::png::write_png(png, &figure.render()?)?;
    }
    println!(
        "{}",
        serde_json::to_string(&json!({
            "start": [start.0, start.1],
            "goal": [goal.0, goal.1],
            "cost": path.cost,
            "cells": path.cells.len(),
            "path": path.cells.iter().map(|&(r, c)| [r, c]).collect::<Vec<_>>(),
        }))?
    );
    Ok(())
}
