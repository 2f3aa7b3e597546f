//! The graph planner (`plan::GraphPlanner`) against independent answers: Bellman–Ford on
//! random directed graphs with parallel edges, one-way edges, closed (+∞) edges and
//! unreachable nodes; bidirectional Dijkstra on the same graphs, before and after edges'
//! costs change in place; A* with landmarks computed before some costs rose; A* with a
//! consistent straight-line heuristic equal to Dijkstra; a grid
//! map written as a graph equal to the grid planner; bad input refused by name.

mod common;

use common::Rng;
use mmp::plan::{
    BidirectionalSearch, Connectivity, Graph, GraphPlanner, GraphSearch, GridPlanner, GridSearch,
    Landmarks, PlanError, RowCosts,
};

/// Distances by Bellman–Ford (n − 1 rounds of relaxing every edge): slow, simple and
/// independent of any queue.
fn bellman_ford(n: usize, edges: &[(usize, usize)], costs: &[f64], start: usize) -> Vec<f64> {
    let mut d = vec![f64::INFINITY; n];
    d[start] = 0.0;
    for _ in 0..n {
        let mut changed = false;
        for (e, &(u, v)) in edges.iter().enumerate() {
            if d[u] + costs[e] < d[v] {
                d[v] = d[u] + costs[e];
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    d
}

/// A random directed graph: parallel edges, self-loops, one-ways, some closed edges, costs
/// spanning 1e-3 to 1e3 (the radix heap) or 1 to 10 (Dial's buckets), some nodes
/// unreachable.
fn random_graph(rng: &mut Rng) -> (usize, Vec<(usize, usize)>, Vec<f64>) {
    let n = 1 + rng.below(40);
    let m = rng.below(4 * n + 1);
    let edges: Vec<(usize, usize)> = (0..m).map(|_| (rng.below(n), rng.below(n))).collect();
    let decades = if rng.below(2) == 0 { 6.0 } else { 1.0 };
    let costs = edges
        .iter()
        .map(|_| {
            if rng.below(10) == 0 {
                f64::INFINITY
            } else {
                10f64.powf(decades * rng.uniform() - decades / 2.0)
            }
        })
        .collect();
    (n, edges, costs)
}

#[test]
fn dijkstra_equals_bellman_ford_on_random_graphs() {
    let mut rng = Rng(11);
    let mut ws = GraphSearch::default();
    let mut routes = 0;
    for _ in 0..400 {
        let (n, edges, costs) = random_graph(&mut rng);
        let g = Graph::new(n, &edges).unwrap();
        let planner = GraphPlanner::new(&g);
        let start = rng.below(n);
        let want = bellman_ford(n, &edges, &costs, start);
        let got = planner.distances(&costs, start, &mut ws).unwrap();
        // the same graph with its edges sorted by tail (costs already in row order: no
        // layout pass) has the same distances, to the bit
        let mut order: Vec<usize> = (0..edges.len()).collect();
        order.sort_by_key(|&e| edges[e].0);
        let sorted: Vec<(usize, usize)> = order.iter().map(|&e| edges[e]).collect();
        let sorted_costs: Vec<f64> = order.iter().map(|&e| costs[e]).collect();
        let gs = Graph::new(n, &sorted).unwrap();
        let again = GraphPlanner::new(&gs)
            .distances(&sorted_costs, start, &mut GraphSearch::default())
            .unwrap();
        let bits = |d: &[f64]| d.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&again), bits(&got));
        for v in 0..n {
            assert!(
                got[v] == want[v] || (got[v] - want[v]).abs() <= 1e-12 * want[v],
                "node {v}: {} vs {}",
                got[v],
                want[v]
            );
        }
        let goal = rng.below(n);
        match planner.shortest_path(&costs, start, goal, &mut ws) {
            Ok(p) => {
                routes += 1;
                assert!(want[goal].is_finite());
                assert_eq!(p.nodes.first(), Some(&start));
                assert_eq!(p.nodes.last(), Some(&goal));
                assert_eq!(p.edges.len() + 1, p.nodes.len());
                for (k, &e) in p.edges.iter().enumerate() {
                    assert_eq!(
                        edges[e],
                        (p.nodes[k], p.nodes[k + 1]),
                        "edge {e} leaves the route"
                    );
                }
                let sum: f64 = p.edges.iter().map(|&e| costs[e]).sum();
                assert_eq!(p.cost, sum);
                assert!((p.cost - want[goal]).abs() <= 1e-12 * want[goal].max(1e-300));
                // the one-to-all search (Dial's buckets over distance words when the range
                // allows) and the route search agree to the bit: both take the least
                // left-to-right sum over routes (`==`: exact, but an empty route's sum is −0)
                assert_eq!(p.cost, got[goal], "node {goal}");
            }
            Err(PlanError::NoRoute { from, to }) => {
                assert_eq!((from, to), (start, goal));
                assert!(want[goal].is_infinite(), "a route exists: {}", want[goal]);
            }
            Err(e) => panic!("{e}"),
        }
    }
    assert!(
        routes > 100,
        "only {routes} routes: the test would prove little"
    );
}

/// Checks that `p` is a route of `edges` from `start` to `goal` costing `want` under `costs`.
fn assert_route(
    p: &mmp::plan::GraphPath,
    edges: &[(usize, usize)],
    costs: &[f64],
    (start, goal): (usize, usize),
    want: f64,
) {
    assert_eq!(p.nodes.first(), Some(&start));
    assert_eq!(p.nodes.last(), Some(&goal));
    assert_eq!(p.edges.len() + 1, p.nodes.len());
    for (k, &e) in p.edges.iter().enumerate() {
        assert_eq!(
            edges[e],
            (p.nodes[k], p.nodes[k + 1]),
            "edge {e} leaves the route"
        );
    }
    let sum: f64 = p.edges.iter().map(|&e| costs[e]).sum();
    assert!((p.cost - sum).abs() <= 1e-12 * sum.max(1e-300));
    assert!(
        (p.cost - want).abs() <= 1e-12 * want.max(1e-300),
        "{} vs {want}",
        p.cost
    );
}

#[test]
fn bidirectional_dijkstra_equals_bellman_ford_before_and_after_costs_change() {
    let mut rng = Rng(23);
    let mut ws = BidirectionalSearch::default();
    let (mut routes, mut refused) = (0, 0);
    for _ in 0..600 {
        let (n, edges, mut costs) = random_graph(&mut rng);
        let g = Graph::new(n, &edges).unwrap();
        let planner = GraphPlanner::new(&g);
        let mut rows = RowCosts::new(&g, &costs).unwrap();
        for round in 0..3 {
            if round > 0 && !edges.is_empty() {
                // a few edges change in place, as loss augmentation changes a route's edges
                for _ in 0..3 {
                    let e = rng.below(edges.len());
                    costs[e] = 0.5 + rng.uniform();
                    rows.set(&g, e, costs[e]).unwrap();
                }
            }
            let (start, goal) = (rng.below(n), rng.below(n));
            let want = bellman_ford(n, &edges, &costs, start)[goal];
            match planner.shortest_path_bidirectional(&rows, start, goal, &mut ws) {
                Ok(p) => {
                    routes += 1;
                    assert_route(&p, &edges, &costs, (start, goal), want);
                }
                Err(PlanError::NoRoute { from, to }) => {
                    refused += 1;
                    assert_eq!((from, to), (start, goal));
                    assert!(want.is_infinite(), "a route exists: {want}");
                }
                Err(e) => panic!("{e}"),
            }
        }
    }
    assert!(
        routes > 400 && refused > 50,
        "{routes} routes, {refused} refused"
    );
    // refusals: a cost ≤ 0, a node out of range, costs of another graph
    let g = Graph::new(3, &[(0, 1), (1, 2)]).unwrap();
    let mut rows = RowCosts::new(&g, &[1.0, 1.0]).unwrap();
    assert!(matches!(
        rows.set(&g, 1, 0.0),
        Err(PlanError::NonPositiveEdgeCost { edge: 1, .. })
    ));
    assert!(matches!(
        RowCosts::new(&g, &[1.0, -1.0]),
        Err(PlanError::NonPositiveEdgeCost { edge: 1, .. })
    ));
    let p = GraphPlanner::new(&g);
    assert!(matches!(
        p.shortest_path_bidirectional(&rows, 0, 3, &mut ws),
        Err(PlanError::NodeOutOfRange { node: 3, .. })
    ));
    let other = Graph::new(2, &[(0, 1)]).unwrap();
    assert!(matches!(
        GraphPlanner::new(&other).shortest_path_bidirectional(&rows, 0, 1, &mut ws),
        Err(PlanError::EdgeCostLength { .. })
    ));
}

#[test]
fn astar_with_landmarks_equals_bellman_ford_after_costs_rise() {
    let mut rng = Rng(31);
    let mut ws = GraphSearch::default();
    let (mut routes, mut refused) = (0, 0);
    for _ in 0..600 {
        let (n, edges, mut costs) = random_graph(&mut rng);
        let g = Graph::new(n, &edges).unwrap();
        let planner = GraphPlanner::new(&g);
        let mut rows = RowCosts::new(&g, &costs).unwrap();
        let landmarks = Landmarks::new(&g, &rows, 1 + rng.below(4));
        assert!(landmarks.nodes().iter().all(|&l| l < n));
        for round in 0..3 {
            if round > 0 && !edges.is_empty() {
                // costs rise on a few edges (a route's own edges back to c from c − ℓ): the
                // landmarks' bound stays a lower bound
                for _ in 0..3 {
                    let e = rng.below(edges.len());
                    costs[e] *= 1.0 + 3.0 * rng.uniform();
                    rows.set(&g, e, costs[e]).unwrap();
                }
            }
            let (start, goal) = (rng.below(n), rng.below(n));
            let want = bellman_ford(n, &edges, &costs, start)[goal];
            match planner.shortest_path_landmarks(&rows, &landmarks, start, goal, &mut ws) {
                Ok(p) => {
                    routes += 1;
                    assert_route(&p, &edges, &costs, (start, goal), want);
                }
                Err(PlanError::NoRoute { .. }) => {
                    refused += 1;
                    assert!(want.is_infinite(), "a route exists: {want}");
                }
                Err(e) => panic!("{e}"),
            }
        }
    }
    assert!(
        routes > 400 && refused > 50,
        "{routes} routes, {refused} refused"
    );
}

#[test]
fn astar_with_a_consistent_heuristic_finds_dijkstras_cost() {
    let mut rng = Rng(5);
    let mut ws = GraphSearch::default();
    for _ in 0..100 {
        // nodes in the unit square, edges to random others; cost ≥ the straight-line
        // distance, so h(v) = |v − goal| is consistent
        let n = 2 + rng.below(60);
        let xy: Vec<[f64; 2]> = (0..n).map(|_| [rng.uniform(), rng.uniform()]).collect();
        let edges: Vec<(usize, usize)> = (0..5 * n).map(|_| (rng.below(n), rng.below(n))).collect();
        let dist = |a: usize, b: usize| {
            ((xy[a][0] - xy[b][0]).powi(2) + (xy[a][1] - xy[b][1]).powi(2)).sqrt()
        };
        let costs: Vec<f64> = edges
            .iter()
            .map(|&(u, v)| dist(u, v) * (1.0 + 3.0 * rng.uniform()) + 1e-9)
            .collect();
        let g = Graph::new(n, &edges)
            .unwrap()
            .with_coordinates(xy.clone())
            .unwrap();
        let planner = GraphPlanner::new(&g);
        let (s, t) = (rng.below(n), rng.below(n));
        let plain = planner.shortest_path(&costs, s, t, &mut ws);
        let astar = planner.shortest_path_with(&costs, s, t, &|v| dist(v, t), &mut ws);
        match (plain, astar) {
            (Ok(a), Ok(b)) => assert!((a.cost - b.cost).abs() <= 1e-12 * a.cost.max(1e-300)),
            (Err(_), Err(_)) => {}
            (a, b) => panic!("{a:?} vs {b:?}"),
        }
    }
}

#[test]
fn a_grid_map_as_a_graph_plans_the_grid_planners_costs() {
    let mut rng = Rng(3);
    let (rows, cols) = (17, 23);
    let cell_cost: Vec<f64> = (0..rows * cols)
        .map(|_| 0.5 + 10.0 * rng.uniform())
        .collect();
    for connectivity in [Connectivity::Four, Connectivity::Eight] {
        let moves: &[(isize, isize)] = match connectivity {
            Connectivity::Four => &[(-1, 0), (1, 0), (0, -1), (0, 1)],
            Connectivity::Eight => &[
                (-1, 0),
                (1, 0),
                (0, -1),
                (0, 1),
                (-1, -1),
                (-1, 1),
                (1, -1),
                (1, 1),
            ],
        };
        let mut edges = Vec::new();
        let mut costs = Vec::new();
        for r in 0..rows {
            for c in 0..cols {
                for &(dr, dc) in moves {
                    let (r2, c2) = (r as isize + dr, c as isize + dc);
                    if r2 < 0 || c2 < 0 || r2 >= rows as isize || c2 >= cols as isize {
                        continue;
                    }
                    let (x, y) = (r * cols + c, r2 as usize * cols + c2 as usize);
                    let len = if dr != 0 && dc != 0 { 2f64.sqrt() } else { 1.0 };
                    edges.push((x, y));
                    costs.push(len * (cell_cost[x] + cell_cost[y]) / 2.0);
                }
            }
        }
        let g = Graph::new(rows * cols, &edges).unwrap();
        let grid = GridPlanner {
            connectivity,
            ..GridPlanner::new(rows, cols)
        };
        let (mut gws, mut ws) = (GridSearch::default(), GraphSearch::default());
        for _ in 0..20 {
            let (s, t) = (
                (rng.below(rows), rng.below(cols)),
                (rng.below(rows), rng.below(cols)),
            );
            let want = grid.shortest_path(&cell_cost, s, t, &mut gws).unwrap().cost;
            let got = GraphPlanner::new(&g)
                .shortest_path(&costs, s.0 * cols + s.1, t.0 * cols + t.1, &mut ws)
                .unwrap()
                .cost;
            assert!(
                (got - want).abs() <= 1e-9 * want.max(1.0),
                "{connectivity:?} {s:?} → {t:?}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn bad_input_is_refused_by_name() {
    let g = Graph::new(3, &[(0, 1), (1, 2)]).unwrap();
    let p = GraphPlanner::new(&g);
    let mut ws = GraphSearch::default();
    let err = |costs: &[f64], s, t| {
        p.shortest_path(costs, s, t, &mut GraphSearch::default())
            .unwrap_err()
            .to_string()
    };
    assert_eq!(
        err(&[1.0], 0, 2),
        "edge costs: 1 given, the graph has 2 edges"
    );
    assert!(err(&[1.0, 0.0], 0, 2).starts_with("cost of edge 1 is 0"));
    assert!(err(&[f64::NAN, 1.0], 0, 2).starts_with("cost of edge 0 is NaN"));
    assert!(err(&[1.0, -2.0], 0, 2).starts_with("cost of edge 1 is -2"));
    assert_eq!(
        err(&[1.0, 1.0], 0, 7),
        "node 7 is out of range (the graph has 3 nodes)"
    );
    assert_eq!(err(&[1.0, 1.0], 2, 0), "no route from node 2 to node 0");
    // a closed edge (+∞) is not used, and with it closed there is no route
    assert_eq!(
        err(&[1.0, f64::INFINITY], 0, 2),
        "no route from node 0 to node 2"
    );
    assert!(p
        .shortest_path(&[1.0, 1.0], 1, 1, &mut ws)
        .unwrap()
        .edges
        .is_empty());
    assert!(Graph::new(2, &[(0, 3)])
        .unwrap_err()
        .to_string()
        .contains("edges[0]: node 3"));
}

#[test]
fn routes_to_one_goal_share_a_backward_search_and_stay_optimal() {
    use mmp::plan::GraphGoalPaths;
    let mut rng = Rng(29);
    let mut ws = GraphSearch::default();
    let (mut shared, mut refused) = (0, 0);
    for _ in 0..300 {
        let (n, edges, costs) = random_graph(&mut rng);
        let g = Graph::new(n, &edges).unwrap();
        let planner = GraphPlanner::new(&g);
        let goal = rng.below(n);
        // distances to the goal: Bellman–Ford on the reversed edges
        let reversed: Vec<(usize, usize)> = edges.iter().map(|&(u, v)| (v, u)).collect();
        let want = bellman_ford(n, &reversed, &costs, goal);
        let to_go = planner.distances_to(&costs, goal, &mut ws).unwrap();
        for v in 0..n {
            assert!(
                to_go[v] == want[v] || (to_go[v] - want[v]).abs() <= 1e-12 * want[v],
                "node {v}: {} vs {}",
                to_go[v],
                want[v]
            );
        }
        let mut paths = GraphGoalPaths::new(&planner, &costs, goal).unwrap();
        for _ in 0..4 {
            let start = rng.below(n);
            match paths.path_from(start, &mut ws) {
                Ok(p) => {
                    assert_eq!(p.nodes.first(), Some(&start));
                    assert_eq!(p.nodes.last(), Some(&goal));
                    for (k, &e) in p.edges.iter().enumerate() {
                        assert_eq!(edges[e], (p.nodes[k], p.nodes[k + 1]));
                    }
                    let sum: f64 = p.edges.iter().map(|&e| costs[e]).sum();
                    assert_eq!(p.cost, sum);
                    assert!(
                        (p.cost - want[start]).abs() <= 1e-12 * want[start].max(1e-300),
                        "{} vs {}",
                        p.cost,
                        want[start]
                    );
                }
                Err(PlanError::NoRoute { from, to }) => {
                    assert_eq!((from, to), (start, goal));
                    assert!(want[start].is_infinite());
                    refused += 1;
                }
                Err(e) => panic!("{e}"),
            }
        }
        shared += paths.shares_a_search() as usize;
        // a start out of range is named, before or after the field exists
        assert_eq!(
            paths.path_from(n, &mut ws).unwrap_err(),
            PlanError::NodeOutOfRange {
                node: n,
                n_nodes: n
            }
        );
    }
    assert_eq!(
        shared, 300,
        "from the second query on, the backward search is shared"
    );
    assert!(refused > 0, "some starts cannot reach their goal");
    // the goal and the costs are checked before any search
    let g = Graph::new(2, &[(0, 1)]).unwrap();
    let planner = GraphPlanner::new(&g);
    assert!(matches!(
        GraphGoalPaths::new(&planner, &[1.0], 2),
        Err(PlanError::NodeOutOfRange { node: 2, .. })
    ));
    assert!(matches!(
        GraphGoalPaths::new(&planner, &[0.0], 1),
        Err(PlanError::NonPositiveEdgeCost { edge: 0, .. })
    ));
}
