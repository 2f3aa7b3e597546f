//! `mmp plan --model M.json --graph DATASET.json [--graph-index K] --start NODE --goal NODE`:
//! the cheapest route under a graph model, printed as JSON `{"nodes", "edges", "cost"}`.

use super::plan::{parse_node, PlanArgs};
use anyhow::{bail, Context, Result};
use mmp::render::figure::{graph_panel, Figure, Key};
use mmp::render::{EXPERT, PLANNED};
use serde_json::json;
use std::path::Path;

pub fn run(a: &PlanArgs, dataset: &Path) -> Result<()> {
    let (start, goal) = (
        parse_node("--start", &a.start)?,
        parse_node("--goal", &a.goal)?,
    );
    let ds = mmp::io::graph::read_graph_dataset(dataset)?;
    let model = super::eval::load_model(
        &a.model,
        mmp::model::ModelKind::Graph,
        &ds.feature_names,
        "planning on a graph",
    )?;
    let Some(rec) = ds.graphs.get(a.graph_index) else {
        bail!(
            "--graph-index {}: {} has {} graph(s)",
            a.graph_index,
            dataset.display(),
            ds.graphs.len()
        );
    };
    let route = model.plan_route(&rec.map, start, goal).with_context(|| {
        format!(
            "{}: graphs[{}]: planning from node {start} to node {goal}",
            dataset.display(),
            a.graph_index
        )
    })?;
    if let Some(png) = &a.png {
        let g = rec.map.graph();
        let Some(coords) = g.coordinates() else {
            bail!(
                "--png: {}: graphs[{}] has no coordinates to draw it from (give \"coords\" in the manifest)",
                dataset.display(),
                a.graph_index
            );
        };
        let edges: Vec<(usize, usize)> = (0..g.n_edges()).map(|e| g.edge(e)).collect();
        let cost = model.graph_edge_costs(&rec.map);
        // a demonstrated route between the same nodes, when the dataset has one
        let demo: Option<Vec<usize>> = rec.routes.iter().find_map(|r| {
            let nodes: Vec<usize> = std::iter::once(g.edge(r[0]).0)
                .chain(r.iter().map(|&e| g.edge(e).1))
                .collect();
            (nodes[0] == start && nodes[nodes.len() - 1] == goal).then_some(nodes)
        });
        let mut routes: Vec<(&[usize], mmp::render::Rgb)> = vec![(&route.nodes, PLANNED)];
        let mut legend = vec![Key::Line(PLANNED, "planned route".into())];
        if let Some(d) = &demo {
            routes.push((d, EXPERT));
            legend.push(Key::Line(EXPERT, "demonstrated route".into()));
        }
        legend.extend([Key::Start, Key::Goal]);
        let panel = graph_panel(
            &format!(
                "graphs[{}]: node {start} → node {goal}, cost {:.4}, {} edges",
                a.graph_index,
                route.cost,
                route.edges.len()
            ),
            coords,
            &edges,
            &cost,
            "learned cost per edge (model units, log scale)",
            &routes,
            900,
        );
        let figure = Figure {
            title: format!("planned with {} on {}", a.model.display(), dataset.display()),
            panels: vec![panel],
            columns: 1,
            legend,
            notes: vec![format!(
                "Edges coloured by the model's cost on a logarithmic scale between the 2nd and 98th percentile; {} nodes, {} edges.",
                g.n_nodes(),
                g.n_edges()
            )],
        };
        mmp::io::png::write_png(png, &figure.render()?)?;
    }
    println!(
        "{}",
        serde_json::to_string(&json!({
            "start": start,
            "goal": goal,
            "cost": route.cost,
            "nodes": route.nodes,
            "edges": route.edges,
        }))?
    );
    Ok(())
}
