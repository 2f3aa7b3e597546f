//! `mmp plan --model M.json --features MAP.npy --start R,C --goal R,C`.

use anyhow::Result;
use mmp::render::figure::{cost_panel, Figure, Key};
use mmp::render::{cell_scale, draw_path, PLANNED};
use serde_json::json;
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct PlanArgs {
    /// Grid model JSON written by `mmp train`.
    #[arg(long)]
    pub model: PathBuf,
    /// Feature map: .npy of shape (H, W, d), float32 or float64, d as in the model.
    #[arg(long)]
    pub features: PathBuf,
    /// Optional blocked mask: .npy bool of shape (H, W).
    #[arg(long)]
    pub blocked: Option<PathBuf>,
    /// Start cell "row,col".
    #[arg(long, value_parser = parse_cell)]
    pub start: (usize, usize),
    /// Goal cell "row,col".
    #[arg(long, value_parser = parse_cell)]
    pub goal: (usize, usize),
    /// Draw the path over the learned cost map into this PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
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
    let map = mmp::io::grid::read_map(&a.features, a.blocked.as_deref(), None)?;
    let model = mmp::model::Model::read(&a.model)?;
    let path = model.plan(&map, a.start, a.goal).map_err(|e| match e {
        mmp::model::ModelError::Kind => anyhow::anyhow!("{}: {e}", a.model.display()),
        mmp::model::ModelError::Dimension { .. } => {
            anyhow::anyhow!("{}: {e}", a.features.display())
        }
        e => anyhow::Error::new(e).context(format!("planning from {:?} to {:?}", a.start, a.goal)),
    })?;
    let cost = model.grid_cost_map(&map);
    if let Some(png) = &a.png {
        let s = cell_scale(map.rows().max(map.cols()), 768);
        let mut panel = cost_panel(
            &format!(
                "{}: cost {:.4}, {} cells",
                a.features.display(),
                path.cost,
                path.cells.len()
            ),
            map.rows(),
            map.cols(),
            &cost,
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
            "start": [a.start.0, a.start.1],
            "goal": [a.goal.0, a.goal.1],
            "cost": path.cost,
            "cells": path.cells.len(),
            "path": path.cells.iter().map(|&(r, c)| [r, c]).collect::<Vec<_>>(),
        }))?
    );
    Ok(())
}
