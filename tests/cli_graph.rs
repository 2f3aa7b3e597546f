//! Graphs from the command line: `mmp gen graph` → `train` → `eval` → `plan` (JSON and a
//! picture) → `reward`, each output checked against the library, and the refusals named.

mod common;

use common::cli::*;
use mmp::train::{read_dataset, Dataset};

#[test]
fn gen_train_eval_plan_and_reward_on_a_road_network() {
    let d = tmp();
    let p = |f: &str| d.path().join(f);
    let out = ok(&[
        "gen",
        "graph",
        "--out",
        s(&p("roads")),
        "--nodes",
        "400",
        "--routes",
        "12",
        "--seed",
        "4",
    ]);
    assert!(out.contains("400 nodes"), "{out}");
    let (train, test) = (
        p("roads/train/manifest.json"),
        p("roads/test/manifest.json"),
    );
    let Dataset::Graph(g) = read_dataset(&train).unwrap() else {
        panic!("not a graph dataset")
    };
    assert_eq!(g.graphs[0].routes.len(), 12);
    assert!(g.graphs[0].true_cost.is_some());
    let model = p("model.json");
    let log = ok(&["train", s(&train), "-o", s(&model)]);
    assert!(log.contains("trained bundle (graph)"), "{log}");
    assert!(log.contains("edge overlap"), "λ chosen on routes: {log}");
    let m = json(&model);
    assert_eq!(m["kind"], "graph");
    assert_eq!(m["training"]["graphs"], 1);
    // eval: a table with the match rate, and JSON equal to the library's evaluation
    let table = ok(&["eval", "--model", s(&model), s(&test)]);
    assert!(table.contains("match rate"), "{table}");
    let ev: serde_json::Value =
        serde_json::from_str(&ok(&["eval", "--model", s(&model), s(&test), "--json"])).unwrap();
    let Dataset::Graph(t) = read_dataset(&test).unwrap() else {
        unreachable!()
    };
    let lib = mmp::model::Model::read(&model).unwrap();
    let evals = mmp::eval::evaluate_routes(&t, &|g| lib.graph_edge_costs(g)).unwrap();
    let summary = mmp::eval::summarise_routes(&evals);
    assert_eq!(
        ev["mean"]["match_rate"].as_f64().unwrap(),
        summary.match_rate
    );
    assert_eq!(ev["routes"].as_array().unwrap().len(), 12);
    // plan: the route of a held-out trip, its cost the sum of its edges' learned costs
    let r = &t.graphs[0].routes[0];
    let gr = t.graphs[0].map.graph();
    let (start, goal) = (gr.edge(r[0]).0, gr.edge(r[r.len() - 1]).1);
    let planned: serde_json::Value = serde_json::from_str(&ok(&[
        "plan",
        "--model",
        s(&model),
        "--graph",
        s(&test),
        "--start",
        &start.to_string(),
        "--goal",
        &goal.to_string(),
        "--png",
        s(&p("route.png")),
    ]))
    .unwrap();
    let costs = lib.graph_edge_costs(&t.graphs[0].map);
    let edges: Vec<usize> = planned["edges"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_u64().unwrap() as usize)
        .collect();
    let nodes = planned["nodes"].as_array().unwrap();
    assert_eq!(nodes.len(), edges.len() + 1);
    assert_eq!(nodes[0].as_u64().unwrap() as usize, start);
    let sum: f64 = edges.iter().map(|&e| costs[e]).sum();
    assert!((planned["cost"].as_f64().unwrap() - sum).abs() <= 1e-9 * sum);
    let optimal = mmp::plan::GraphPlanner::new(gr)
        .shortest_path(&costs, start, goal, &mut Default::default())
        .unwrap();
    assert!((optimal.cost - sum).abs() <= 1e-9 * sum);
    let png = image::open(p("route.png")).unwrap();
    assert!(png.width() >= 800 && png.height() >= 800);
    // reward: the edge costs of the one graph, as a (E,) array
    ok(&[
        "reward",
        "--model",
        s(&model),
        s(&test),
        "-o",
        s(&p("costs.npy")),
    ]);
    let arr = mmp::io::npy::read_f64(&p("costs.npy"), 1).unwrap();
    assert_eq!(arr.shape, vec![gr.n_edges()]);
    assert_eq!(arr.data, costs);
}

#[test]
fn graph_refusals_name_the_option_and_value() {
    let d = tmp();
    let p = |f: &str| d.path().join(f);
    ok(&[
        "gen",
        "graph",
        "--out",
        s(&p("r")),
        "--nodes",
        "100",
        "--routes",
        "3",
    ]);
    let train = p("r/train/manifest.json");
    let model = p("m.json");
    ok(&["train", s(&train), "-o", s(&model), "--lambda", "0.1", "-q"]);
    let e = fails(&[
        "train",
        s(&train),
        "-o",
        s(&p("x.json")),
        "--algo",
        "projection",
    ]);
    assert!(e.contains("graph datasets train with bundle"), "{e}");
    let e = fails(&["train", s(&train), "-o", s(&p("x.json")), "--horizon", "4"]);
    assert!(
        e.contains("--horizon") && e.contains("algorithm maxent only"),
        "{e}"
    );
    let e = fails(&[
        "train",
        s(&train),
        "-o",
        s(&p("x.json")),
        "--algo",
        "maxent",
        "--horizon",
        "1",
    ]);
    assert!(e.contains("more than the horizon of 1"), "{e}");
    let plan = |start: &str, goal: &str, extra: &[&str]| {
        let mut a = vec![
            "plan",
            "--model",
            s(&model),
            "--graph",
            s(&train),
            "--start",
            start,
            "--goal",
            goal,
        ];
        a.extend_from_slice(extra);
        fails(&a)
    };
    assert!(plan("0", "100000", &[]).contains("node 100000 is out of range"));
    assert!(plan("x", "1", &[]).contains("--start \"x\": expected a node id"));
    assert!(plan("0", "1", &["--graph-index", "2"]).contains("--graph-index 2"));
    // a grid model on a graph, a graph model on a grid map
    let grid = write(
        d.path(),
        "grid.json",
        r#"{"format": "mmp-model/1", "feature_names": ["a"], "weights": [1], "bias": 1}"#,
    );
    let e = fails(&[
        "plan",
        "--model",
        s(&grid),
        "--graph",
        s(&train),
        "--start",
        "0",
        "--goal",
        "1",
    ]);
    assert!(e.contains("this is a grid model"), "{e}");
    let e = fails(&[
        "plan",
        "--model",
        s(&model),
        "--features",
        "examples/nav/test/map0.npy",
        "--start",
        "1,1",
        "--goal",
        "2,2",
    ]);
    assert!(
        e.contains("kind: a graph model cannot plan on a grid map"),
        "{e}"
    );
    let e = fails(&["eval", "--model", s(&grid), s(&train)]);
    assert!(e.contains("route evaluation needs a graph model"), "{e}");
    let e = fails(&["gen", "graph", "--out", s(&p("q")), "--nodes", "3"]);
    assert!(e.contains("nodes") && e.contains("at least 16"), "{e}");
}

#[test]
fn interactive_learning_on_a_road_network_from_the_shell() {
    let d = tmp();
    let p = |f: &str| d.path().join(f);
    ok(&[
        "gen",
        "graph",
        "--out",
        s(&p("r")),
        "--nodes",
        "400",
        "--routes",
        "8",
        "--seed",
        "2",
    ]);
    let (train, test) = (p("r/train/manifest.json"), p("r/test/manifest.json"));
    let model = p("dagger.json");
    let out = ok(&[
        "interactive",
        s(&train),
        "--mode",
        "dagger",
        "--rounds",
        "1",
        "--test",
        s(&test),
        "--log",
        s(&p("rounds.jsonl")),
        "-o",
        s(&model),
    ]);
    assert!(out.contains("round  expert paths"), "{out}");
    let m = json(&model);
    assert_eq!(m["kind"], "graph");
    assert_eq!(
        m["training"]["dagger"]["rounds"].as_array().unwrap().len(),
        2
    );
    assert!(p("dagger.png").exists());
    let lines = std::fs::read_to_string(p("rounds.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 2);
    // the model plans routes with `mmp plan` like any graph model
    let planned = ok(&[
        "plan",
        "--model",
        s(&model),
        "--graph",
        s(&test),
        "--start",
        "0",
        "--goal",
        "399",
    ]);
    assert!(planned.contains("\"edges\""), "{planned}");
    let out = ok(&[
        "interactive",
        s(&train),
        "--mode",
        "coactive",
        "--rounds",
        "30",
        "--window",
        "5",
        "-o",
        s(&p("co.json")),
    ]);
    assert!(out.contains("30 rounds: average regret"), "{out}");
    assert_eq!(json(&p("co.json"))["kind"], "graph");
    // a held-out dataset of another kind is refused before any work
    ok(&[
        "gen",
        "nav",
        "--out",
        s(&p("nav")),
        "--size",
        "16",
        "--maps",
        "1",
        "--paths",
        "1",
    ]);
    let e = fails(&[
        "interactive",
        s(&train),
        "--mode",
        "coactive",
        "--rounds",
        "3",
        "--test",
        s(&p("nav/test/manifest.json")),
        "-o",
        s(&p("x.json")),
    ]);
    assert!(
        e.contains("a grid dataset, but the training data is graph"),
        "{e}"
    );
    assert!(!p("x.json").exists());
}
