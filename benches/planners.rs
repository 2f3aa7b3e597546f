//! Kernel benchmarks: single-query grid shortest path (8-connected, random positive costs),
//! one-to-all on a graph (the 1024² grid written as one) beside the grid planner, and one
//! value-iteration sweep / full solve on a stochastic grid world.
//! Run: `cargo bench --bench planners`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use mmp::mdp::gridworld::GridWorld;
use mmp::plan::{
    visitation, Graph, GraphPlanner, GraphSearch, GridPlanner, GridSearch, Planner, Policy,
    ValueIteration, VisitationOptions,
};
use std::hint::black_box;

#[path = "common/grid_maps.rs"]
mod grid_maps;
use grid_maps::random_costs;

fn grid_shortest_path(c: &mut Criterion) {
    let mut g = c.benchmark_group("grid_shortest_path");
    g.sample_size(10);
    for n in [256usize, 1024, 4096] {
        let cost = random_costs(n, 42);
        let gp = GridPlanner::new(n, n);
        let mut ws = GridSearch::new(n * n);
        g.throughput(Throughput::Elements((n * n) as u64));
        g.bench_with_input(BenchmarkId::new("corner_to_corner", n), &n, |b, &n| {
            b.iter(|| {
                black_box(
                    gp.shortest_path(&cost, (0, 0), (n - 1, n - 1), &mut ws)
                        .unwrap()
                        .cost,
                )
            })
        });
    }
    g.finish();
}

/// One-to-one searches with early exit on [`grid_maps::grid_cases`]' maps, each the kind
/// one of the grid planner's searches is for.
fn grid_cases(c: &mut Criterion) {
    let mut g = c.benchmark_group("grid_cases");
    g.sample_size(10);
    for (name, rows, cols, cost) in grid_maps::grid_cases() {
        let gp = GridPlanner::new(rows, cols);
        let free = |i: usize| cost[i].is_finite();
        let s = (0..rows * cols).find(|&i| free(i)).unwrap();
        let t = (0..rows * cols).rev().find(|&i| free(i)).unwrap();
        let (s, t) = ((s / cols, s % cols), (t / cols, t % cols));
        let mut ws = GridSearch::new(rows * cols);
        g.bench_function(name, |b| {
            b.iter(|| black_box(gp.shortest_path(&cost, s, t, &mut ws).unwrap().cost))
        });
    }
    g.finish();
}

/// DAgger's expert labels on the demo's data (`NavSynth::default()`: 128² maps, the
/// `mmp demo` terrain): for 16 random queries, the learner's plan is the path under the
/// features' unweighted sum, and the expert labels it from every `every`-th cell to the
/// query's goal, skipping cells on earlier labels — once with one one-to-one search per
/// label (`per_label`), once sharing one backward search per goal (`shared`, what
/// `mmp interactive` does).
fn dagger_labels(c: &mut Criterion) {
    use mmp::nav::interactive::{random_queries, GridTerrain, Terrain};
    let mut g = c.benchmark_group("dagger_labels");
    g.sample_size(10);
    let (train, _) = mmp::nav::generate_split(&mmp::nav::NavSynth::default(), 1).unwrap();
    let terrain = GridTerrain::new(&train).unwrap();
    let queries = random_queries(&train, 16, 1);
    let mut ws = GridSearch::default();
    let plans: Vec<Vec<(usize, usize)>> = queries
        .iter()
        .map(|q| {
            let m = &train.maps[q.map].map;
            let theta = vec![1.0; m.dim() + 1];
            train
                .planner(q.map)
                .shortest_path(&m.cost_map(&theta), q.start, q.goal, &mut ws)
                .unwrap()
                .cells
        })
        .collect();
    for every in [1usize, 8] {
        g.bench_function(format!("per_label_every_{every}"), |b| {
            b.iter(|| {
                let mut n = 0;
                for (q, plan) in queries.iter().zip(&plans) {
                    let mut known = std::collections::HashSet::new();
                    for &cell in plan.iter().step_by(every) {
                        if cell != q.goal && !known.contains(&cell) {
                            let (label, _) = terrain.expert(q.map, cell, q.goal, &mut ws).unwrap();
                            known.extend(label);
                            n += 1;
                        }
                    }
                }
                black_box(n)
            })
        });
        g.bench_function(format!("shared_every_{every}"), |b| {
            b.iter(|| {
                let mut n = 0;
                for (q, plan) in queries.iter().zip(&plans) {
                    let starts: Vec<_> = plan.iter().copied().step_by(every).collect();
                    n += terrain
                        .expert_labels(q.map, &starts, q.goal, &mut ws)
                        .unwrap()
                        .len();
                }
                black_box(n)
            })
        });
    }
    g.finish();
}

/// A `n`² 8-connected grid of cell costs written as a directed graph: edge costs
/// len·(c(x)+c(x'))/2, as the grid planner moves.
fn grid_as_graph(n: usize, cell: &[f64]) -> (Graph, Vec<f64>) {
    let mut edges = Vec::new();
    let mut costs = Vec::new();
    for r in 0..n as isize {
        for c in 0..n as isize {
            for (dr, dc) in [
                (-1, 0),
                (1, 0),
                (0, -1),
                (0, 1),
                (-1, -1),
                (-1, 1),
                (1, -1),
                (1, 1),
            ] {
                let (r2, c2) = (r + dr, c + dc);
                if r2 < 0 || c2 < 0 || r2 >= n as isize || c2 >= n as isize {
                    continue;
                }
                let (x, y) = (
                    (r * n as isize + c) as usize,
                    (r2 * n as isize + c2) as usize,
                );
                let len = if dr != 0 && dc != 0 { 2f64.sqrt() } else { 1.0 };
                edges.push((x, y));
                costs.push(len * (cell[x] + cell[y]) / 2.0);
            }
        }
    }
    (Graph::new(n * n, &edges).unwrap(), costs)
}

/// One-to-all on a road-network-like graph: the 1024² grid as an explicit graph (8.4 M
/// edges) against the grid planner's implicit search of the same problem.
fn graph_one_to_all(c: &mut Criterion) {
    let mut g = c.benchmark_group("graph_one_to_all");
    g.sample_size(10);
    let n = 1024;
    let cell = random_costs(n, 42);
    let (graph, costs) = grid_as_graph(n, &cell);
    let planner = GraphPlanner::new(&graph);
    let mut ws = GraphSearch::new(n * n);
    g.throughput(Throughput::Elements(graph.n_edges() as u64));
    g.bench_function("graph_1024x1024_8conn", |b| {
        b.iter(|| black_box(planner.distances(&costs, 0, &mut ws).unwrap()[n * n - 1]))
    });
    let gp = GridPlanner::new(n, n);
    let mut gws = GridSearch::new(n * n);
    g.bench_function("grid_1024x1024_8conn", |b| {
        b.iter(|| black_box(gp.cost_to_go(&cell, (0, 0), &mut gws).unwrap()[n * n - 1]))
    });
    g.finish();
}

/// One-to-all on road networks from node 0 under the edge costs `time_min + 0.01` (what
/// `bench/peers/graph_roads.py` gives SciPy and edsger): the 1 M-node network of
/// `mmp gen graph --nodes 1000000` (seed 1) and, when `MMP_GRAPH` names an mmp-graph/1
/// manifest with a `time_min` feature (the Helsinki extract the script writes), that graph.
fn graph_roads(c: &mut Criterion) {
    let mut g = c.benchmark_group("graph_roads");
    g.sample_size(10);
    let mut graphs = vec![(
        "gen_1M".to_string(),
        mmp::roads::RoadSynth {
            nodes: 1_000_000,
            ..Default::default()
        }
        .network()
        .0,
    )];
    if let Ok(path) = std::env::var("MMP_GRAPH") {
        let ds = mmp::io::graph::read_graph_dataset(path.as_ref()).expect("MMP_GRAPH");
        graphs.push(("file".to_string(), ds.graphs[0].map.clone()));
    }
    for (name, map) in graphs {
        let j = 1; // time_min
        let costs: Vec<f64> = (0..map.graph().n_edges())
            .map(|e| map.edge_features(e)[j] + 0.01)
            .collect();
        let planner = GraphPlanner::new(map.graph());
        let mut ws = GraphSearch::new(map.graph().n_nodes());
        g.throughput(Throughput::Elements(map.graph().n_edges() as u64));
        let d = planner.distances(&costs, 0, &mut ws).unwrap();
        let far = (0..d.len())
            .filter(|&v| d[v].is_finite())
            .max_by(|&a, &b| d[a].total_cmp(&d[b]))
            .unwrap();
        eprintln!(
            "{name}: {} nodes, {} edges, d[{far}] = {:.9}",
            map.graph().n_nodes(),
            map.graph().n_edges(),
            d[far]
        );
        g.bench_function(&name, |b| {
            b.iter(|| black_box(planner.distances(&costs, 0, &mut ws).unwrap()[far]))
        });
    }
    g.finish();
}

fn value_iteration(c: &mut Criterion) {
    let mut g = c.benchmark_group("value_iteration");
    g.sample_size(10);
    for n in [32usize, 64, 256, 512] {
        let rewards = vec![vec![-1.0; n]; n];
        let world = GridWorld::new(rewards, &[(0, n - 1)], 0.95, 0.3).unwrap();
        let (mdp, reward) = world.to_mdp().unwrap();
        let vi = ValueIteration::default();
        let v = vec![0.0; mdp.n_states()];
        let mut out = vec![0.0; mdp.n_states()];
        g.throughput(Throughput::Elements(mdp.n_transitions() as u64));
        g.bench_with_input(BenchmarkId::new("sweep", n), &n, |b, _| {
            b.iter(|| black_box(vi.sweep(&mdp, &reward, &v, &mut out)))
        });
        if n == 64 {
            g.bench_with_input(BenchmarkId::new("solve", n), &n, |b, _| {
                b.iter(|| black_box(vi.plan(&mdp, &reward).unwrap().objective))
            });
            // visitation frequencies of the optimal (deterministic) policy and of the
            // uniform stochastic policy
            let plan = vi.plan(&mdp, &reward).unwrap();
            let det = Policy::Deterministic(plan.policy.clone());
            let uni = Policy::Stochastic(vec![0.25; mdp.n_rows()]);
            let opts = VisitationOptions::default();
            g.bench_with_input(BenchmarkId::new("visitation_greedy", n), &n, |b, _| {
                b.iter(|| black_box(visitation(&mdp, &det, &opts).unwrap()[0]))
            });
            g.bench_with_input(BenchmarkId::new("visitation_uniform", n), &n, |b, _| {
                b.iter(|| black_box(visitation(&mdp, &uni, &opts).unwrap()[0]))
            });
        }
    }
    g.finish();
}

/// The machine's copy bandwidth, to put the kernels' memory traffic in proportion.
fn memcpy(c: &mut Criterion) {
    let mut g = c.benchmark_group("memcpy");
    g.sample_size(10);
    let n = 64 * 1024 * 1024 / 8;
    let src = vec![1.0f64; n];
    let mut dst = vec![0.0f64; n];
    g.throughput(Throughput::Bytes((2 * n * 8) as u64));
    g.bench_function("64MiB_read_plus_write", |b| {
        b.iter(|| {
            dst.copy_from_slice(black_box(&src));
            black_box(dst[n / 2])
        })
    });
    g.finish();
}

criterion_group!(
    benches,
    grid_shortest_path,
    grid_cases,
    dagger_labels,
    graph_one_to_all,
    graph_roads,
    value_iteration,
    memcpy
);
criterion_main!(benches);
