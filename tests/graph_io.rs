//! The graph dataset file `mmp-graph/1` (DESIGN §3): written and read back exactly; routes
//! as nodes or edges; every bad input named by file and field; the examples it gives train.

use mmp::data::{GraphDataset, GraphRecord};
use mmp::io::graph::{read_graph_dataset, write_graph_dataset};
use mmp::io::npy::{write_f64, write_indices};
use mmp::learn::{GraphMap, Silent, POSITIVITY_EPSILON};
use mmp::plan::Graph;
use mmp::train::{BundleOptions, Examples, Fit, Problem};
use std::path::Path;
use std::sync::Arc;

/// A square 0 → 1 → 2 → 3 → 0 with a diagonal 0 → 2 and a parallel 1 → 2; features
/// (length, busy).
fn square() -> GraphDataset {
    let edges = [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 2)];
    let features = vec![1.0, 0.0, 1.0, 1.0, 1.0, 0.0, 1.0, 0.0, 1.5, 1.0, 1.25, 0.0];
    let graph = Graph::new(4, &edges)
        .unwrap()
        .with_coordinates(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
        .unwrap();
    let map = Arc::new(GraphMap::new(graph, 2, features).unwrap());
    GraphDataset::new(
        vec!["length".into(), "busy".into()],
        vec![GraphRecord {
            map,
            routes: vec![vec![0, 5, 2], vec![4]],
            waypoints: vec![vec![0, 3]],
            weight: 2.0,
            true_cost: Some(vec![1.0, 2.0, 1.0, 1.0, 1.6, 1.3]),
        }],
    )
    .unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_dataset_is_written_and_read_back_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = dir.path().join("graphs.json");
    let ds = square();
    write_graph_dataset(&manifest, &ds).unwrap();
    assert_eq!(read_graph_dataset(&manifest).unwrap(), ds);
    // and the routes train: the bundle method fits them to a certified gap
    let examples = ds.examples(1.0).unwrap();
    assert_eq!(examples.len(), 2);
    let bounds = ds.bounds(1.0, POSITIVITY_EPSILON);
    let fit = BundleOptions {
        lambda: Some(0.1),
        ..Default::default()
    }
    .fit(
        Problem {
            examples: Examples::Planned(&examples),
            bounds: &bounds,
            horizon: None,
        },
        &mut Silent,
    )
    .unwrap();
    assert!(fit.report.certificate.unwrap().gap <= 1e-6 * fit.report.objective.abs().max(1.0));
}

#[test]
fn routes_as_nodes_resolve_to_their_edges_and_ambiguity_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_indices(
        &d.join("e.npy"),
        &[6, 2],
        &[0, 1, 1, 2, 2, 3, 3, 0, 0, 2, 1, 2],
    )
    .unwrap();
    write_f64(&d.join("f.npy"), &[6, 1], &[1.0; 6]).unwrap();
    let manifest = |routes: &str| {
        write(
            d,
            "m.json",
            &format!(
                r#"{{"format": "mmp-graph/1", "feature_names": ["length"],
                    "graphs": [{{"edges": "e.npy", "features": "f.npy", {routes}}}]}}"#
            ),
        )
    };
    let ds = read_graph_dataset(&manifest(r#""routes": [[2, 3, 0, 2]]"#)).unwrap();
    assert_eq!(ds.graphs[0].routes, [vec![2, 3, 4]]);
    assert_eq!(ds.graphs[0].map.graph().n_nodes(), 4); // default: the largest id + 1
    let err = |routes: &str| {
        read_graph_dataset(&manifest(routes))
            .unwrap_err()
            .to_string()
    };
    let e = err(r#""routes": [[0, 1, 2]]"#);
    assert!(
        e.contains("graphs[0].routes[0][2]: edges 1 and 5 both lead from node 1 to node 2"),
        "{e}"
    );
    assert!(err(r#""routes": [[0, 3]]"#).contains("routes[0][1]: no edge from node 0 to node 3"));
    assert!(err(r#""routes": [[0, 9]]"#).contains("node 9 is out of range"));
    assert!(err(r#""route_edges": [[0, 2]]"#)
        .contains("graphs[0].routes[0][1]: edge 2 starts at node 2, the route is at node 1"));
    assert!(err(r#""route_edges": [[0, 1, 2]], "colour": 1"#).contains("unknown key \"colour\""));
    assert!(err(r#""weight": 1"#).contains("no routes"));
    assert!(err(r#""route_edges": [[0]], "weight": -1"#).contains("graphs[0].weight: -1"));
}

#[test]
fn bad_arrays_are_named_by_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let manifest = write(
        d,
        "m.json",
        r#"{"format": "mmp-graph/1", "feature_names": ["length"],
            "graphs": [{"edges": "e.npy", "features": "f.npy", "n_nodes": 3,
                        "true_cost": "t.npy", "route_edges": [[0, 1]]}]}"#,
    );
    let err = || read_graph_dataset(&manifest).unwrap_err().to_string();
    write_indices(&d.join("e.npy"), &[2, 2], &[0, 1, 1, 3]).unwrap();
    write_f64(&d.join("f.npy"), &[2, 1], &[1.0, 1.0]).unwrap();
    write_f64(&d.join("t.npy"), &[2], &[1.0, 1.0]).unwrap();
    let e = err();
    assert!(
        e.contains("e.npy") && e.contains("edges[1]: node 3 is out of range"),
        "{e}"
    );
    write_indices(&d.join("e.npy"), &[2, 2], &[0, 1, 1, 2]).unwrap();
    write_f64(&d.join("f.npy"), &[2, 1], &[1.0, -0.5]).unwrap();
    let e = err();
    assert!(
        e.contains("f.npy") && e.contains("features[1][0]: -0.5"),
        "{e}"
    );
    write_f64(&d.join("f.npy"), &[3, 1], &[1.0, 1.0, 1.0]).unwrap();
    assert!(err().contains("expected (2, 1)"));
    write_f64(&d.join("f.npy"), &[2, 1], &[1.0, 1.0]).unwrap();
    write_f64(&d.join("t.npy"), &[2], &[1.0, 0.0]).unwrap();
    assert!(err().contains("graphs[0].true_cost[1]: 0 must be finite and > 0"));
    write_f64(&d.join("t.npy"), &[2], &[1.0, 2.0]).unwrap();
    assert!(read_graph_dataset(&manifest).is_ok());
    write_f64(&d.join("e.npy"), &[2, 2], &[0.0, 1.0, 1.0, 2.0]).unwrap();
    assert!(err().contains("use int32 or int64"));
}
