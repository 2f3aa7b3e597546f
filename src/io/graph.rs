//! The graph dataset `mmp-graph/1`: a JSON manifest with `.npy` arrays beside it (DESIGN
//! §3, docs/DESIGN.md):
//!
//! ```json
//! {"format": "mmp-graph/1", "feature_names": ["length_km", "primary"],
//!  "graphs": [{"edges": "g0_edges.npy", "features": "g0_features.npy", "n_nodes": 100,
//!              "coords": "g0_coords.npy", "true_cost": "g0_true.npy",
//!              "routes": [[0, 5, 9]], "route_edges": [[3, 17]],
//!              "waypoints": [[0, 40, 99]], "weight": 1.0}]}
//! ```
//!
//! `edges`: int32/int64 (E, 2), from-node and to-node; `features`: float (E, d), ≥ 0;
//! `n_nodes` (default: the largest node id + 1); `coords`: float (N, 2); `true_cost`: float
//! (E,), > 0; `routes`: node sequences, consecutive nodes joined by exactly one edge;
//! `route_edges`: routes as edge indices (where parallel edges make a node sequence
//! ambiguous); `waypoints`: sparse node sequences; `weight` (default 1). Errors name the
//! file and the field (`graphs[0].routes[2][4]`); sizes are checked before anything is
//! allocated from them; unknown keys are refused.

use super::feature_names;
use super::json::Located;
use super::npy::{read_f64, read_indices, write_f64, write_indices};
use super::tabular::check_format;
use super::{write_json, IoError};
use crate::data::{GraphDataset, GraphRecord};
use crate::learn::GraphMap;
use crate::plan::Graph;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The format tag.
pub const GRAPH_FORMAT: &str = "mmp-graph/1";

/// The keys a graph entry may have.
const GRAPH_KEYS: [&str; 9] = [
    "edges",
    "features",
    "n_nodes",
    "coords",
    "true_cost",
    "routes",
    "route_edges",
    "waypoints",
    "weight",
];

fn beside(manifest: &Path, rel: &str) -> PathBuf {
    manifest.parent().unwrap_or(Path::new(".")).join(rel)
}

/// Reads and validates a graph dataset, every route against its graph.
pub fn read_graph_dataset(path: &Path) -> Result<GraphDataset, IoError> {
    parse_graph_dataset(&super::read_bytes(path)?, path)
}

/// [`read_graph_dataset`] on manifest bytes in memory; arrays are read relative to `path`.
pub fn parse_graph_dataset(bytes: &[u8], path: &Path) -> Result<GraphDataset, IoError> {
    let value: Value = super::parse_json(bytes, path)?;
    let root = Located::root(&value, path);
    check_format(&root, GRAPH_FORMAT)?;
    let feature_names = feature_names(&root)?;
    let graphs_node = root.get("graphs")?;
    let items = graphs_node.items()?;
    if items.is_empty() {
        return Err(graphs_node.err("the dataset has no graphs"));
    }
    let mut graphs = Vec::with_capacity(items.len());
    for g in &items {
        graphs.push(read_graph(path, g, feature_names.len())?);
    }
    GraphDataset::new(feature_names, graphs).map_err(|e| IoError::invalid(path, e.field, e.message))
}

/// One `graphs[k]` entry.
fn read_graph(path: &Path, g: &Located<'_>, dim: usize) -> Result<GraphRecord, IoError> {
    if let Some(obj) = g.value.as_object() {
        if let Some(k) = obj.keys().find(|k| !GRAPH_KEYS.contains(&k.as_str())) {
            return Err(g.err(format!(
                "unknown key \"{k}\" (allowed: {})",
                GRAPH_KEYS.join(", ")
            )));
        }
    }
    // edges (E, 2) and features (E, d)
    let ep = beside(path, g.get("edges")?.str()?);
    let edges = read_indices(&ep, 2)?;
    if edges.shape[1] != 2 {
        return Err(IoError::invalid(
            &ep,
            "(npy shape)",
            format!(
                "shape {:?}: expected (E, 2), from-node and to-node",
                edges.shape
            ),
        ));
    }
    let pairs: Vec<(usize, usize)> = edges.data.chunks(2).map(|p| (p[0], p[1])).collect();
    let n_nodes = match g.opt("n_nodes")? {
        Some(n) => n.usize()?,
        None => pairs.iter().map(|&(u, v)| u.max(v) + 1).max().unwrap_or(0),
    };
    let mut graph = Graph::new(n_nodes, &pairs)
        .map_err(|e| IoError::invalid(&ep, "(npy data)", e.to_string()))?;
    if let Some(c) = g.opt("coords")? {
        let cp = beside(path, c.str()?);
        let arr = read_f64(&cp, 2)?;
        if arr.shape != [n_nodes, 2] {
            return Err(IoError::invalid(
                &cp,
                "(npy shape)",
                format!(
                    "shape {:?}: expected ({n_nodes}, 2), one (x, y) per node",
                    arr.shape
                ),
            ));
        }
        let coords = arr.data.chunks(2).map(|p| [p[0], p[1]]).collect();
        graph = graph
            .with_coordinates(coords)
            .map_err(|e| IoError::invalid(&cp, "(npy data)", e.to_string()))?;
    }
    let fp = beside(path, g.get("features")?.str()?);
    let features = read_f64(&fp, 2)?;
    if features.shape != [graph.n_edges(), dim] {
        return Err(IoError::invalid(
            &fp,
            "(npy shape)",
            format!(
                "shape {:?}: expected ({}, {dim}), one row of the {dim} features per edge",
                features.shape,
                graph.n_edges()
            ),
        ));
    }
    let map = Arc::new(
        GraphMap::new(graph, dim, features.data)
            .map_err(|e| IoError::invalid(&fp, "(npy data)", e.to_string()))?,
    );
    let true_cost = match g.opt("true_cost")? {
        Some(t) => {
            let tp = beside(path, t.str()?);
            let arr = read_f64(&tp, 1)?;
            Some(arr.data) // length and values checked by GraphDataset::new
        }
        None => None,
    };
    let weight = match g.opt("weight")? {
        Some(w) => w.f64()?,
        None => 1.0,
    };
    let mut routes = Vec::new();
    if let Some(node) = g.opt("routes")? {
        for r in node.items()? {
            routes.push(route_of_nodes(&map, &r)?);
        }
    }
    if let Some(node) = g.opt("route_edges")? {
        for r in node.items()? {
            routes.push(r.usizes()?); // checked edge by edge by GraphDataset::new
        }
    }
    let waypoints = match g.opt("waypoints")? {
        Some(node) => node
            .items()?
            .iter()
            .map(|w| w.usizes())
            .collect::<Result<_, _>>()?,
        None => Vec::new(),
    };
    if routes.is_empty() && waypoints.is_empty() {
        return Err(g.err("no routes: give routes, route_edges or waypoints"));
    }
    Ok(GraphRecord {
        map,
        routes,
        waypoints,
        weight,
        true_cost,
    })
}

/// A route given as nodes, as its edges ([`GraphMap::edges_of_nodes`]); errors name the
/// step `routes[p][k]`.
fn route_of_nodes(map: &GraphMap, r: &Located<'_>) -> Result<Vec<usize>, IoError> {
    let nodes = r.usizes()?;
    map.edges_of_nodes(&nodes).map_err(|(k, m)| {
        let m = m.replace("give the route as edges", "give the route as route_edges");
        if nodes.len() < 2 {
            r.err(m)
        } else {
            IoError::invalid(r.file, format!("{}[{k}]", r.path()), m)
        }
    })
}

/// Writes a graph dataset: `g{k}_edges.npy` (int64), `g{k}_features.npy` (float64) and the
/// optional `g{k}_coords.npy`, `g{k}_true.npy` beside the manifest, then the manifest (each
/// atomically); routes are written as `route_edges`, exactly.
pub fn write_graph_dataset(manifest: &Path, ds: &GraphDataset) -> Result<(), IoError> {
    let mut graphs = Vec::new();
    for (k, rec) in ds.graphs.iter().enumerate() {
        let g = rec.map.graph();
        let (ename, fname) = (format!("g{k}_edges.npy"), format!("g{k}_features.npy"));
        let pairs: Vec<usize> = (0..g.n_edges())
            .flat_map(|e| {
                let (u, v) = g.edge(e);
                [u, v]
            })
            .collect();
        write_indices(&beside(manifest, &ename), &[g.n_edges(), 2], &pairs)?;
        let d = rec.map.dim();
        let features: Vec<f64> = (0..g.n_edges())
            .flat_map(|e| rec.map.edge_features(e).to_vec())
            .collect();
        write_f64(&beside(manifest, &fname), &[g.n_edges(), d], &features)?;
        let mut entry = json!({
            "edges": ename,
            "features": fname,
            "n_nodes": g.n_nodes(),
            "route_edges": rec.routes,
            "weight": rec.weight,
        });
        if !rec.waypoints.is_empty() {
            entry["waypoints"] = json!(rec.waypoints);
        }
        if let Some(c) = g.coordinates() {
            let cname = format!("g{k}_coords.npy");
            let flat: Vec<f64> = c.iter().flat_map(|p| *p).collect();
            write_f64(&beside(manifest, &cname), &[g.n_nodes(), 2], &flat)?;
            entry["coords"] = json!(cname);
        }
        if let Some(tc) = &rec.true_cost {
            let tname = format!("g{k}_true.npy");
            write_f64(&beside(manifest, &tname), &[tc.len()], tc)?;
            entry["true_cost"] = json!(tname);
        }
        graphs.push(entry);
    }
    write_json(
        manifest,
        &json!({
            "format": GRAPH_FORMAT,
            "feature_names": ds.feature_names,
            "graphs": graphs,
        }),
    )
}
