#![allow(clippy::needless_range_loop)]
//! Planner correctness: value iteration vs brute force, flows, Dijkstra/A* vs value
//! iteration, the grid planner vs generic graph Dijkstra, MovingAI optimal lengths.

mod common;
use common::*;
use mmp::mdp::gridworld::GridWorld;
use mmp::mdp::MdpBuilder;
use mmp::plan::{
    astar, visitation, Connectivity, DeterministicPlanner, GridPlanner, GridSearch, PlanError,
    Planner, Policy, ValueIteration, VisitationOptions,
};
use proptest::prelude::*;

fn check_flow(mdp: &mmp::mdp::Mdp, mu: &[f64], tol: f64) {
    let n = mdp.n_states();
    let mut inflow = mdp.start().to_vec();
    for x in 0..n {
        for sa in mdp.rows(x) {
            for (y, p) in mdp.successors(sa) {
                inflow[y] += mdp.discount() * p * mu[sa];
            }
        }
    }
    for x in (0..n).filter(|&x| !mdp.is_terminal(x)) {
        let out: f64 = mdp.rows(x).map(|sa| mu[sa]).sum();
        assert!(
            (out - inflow[x]).abs() <= tol,
            "flow at state {x}: out {out} in {}",
            inflow[x]
        );
    }
    assert!(mu.iter().all(|&m| m >= 0.0));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn value_iteration_matches_brute_force(seed in any::<u64>(), n in 2usize..6, gamma in 0.5f64..0.95) {
        let mut rng = Rng(seed);
        let mdp = random_mdp(&mut rng, n, 3, gamma);
        let reward: Vec<f64> = (0..mdp.n_rows()).map(|_| rng.uniform() * 2.0 - 1.0).collect();
        let plan = ValueIteration::default().plan(&mdp, &reward).unwrap();
        let best = brute_force_values(&mdp, &reward);
        for x in 0..n {
            prop_assert!((plan.values[x] - best[x]).abs() < 1e-7, "state {x}: {} vs {}", plan.values[x], best[x]);
        }
        // the greedy policy is optimal: its exact value equals the optimum
        let v = policy_value(&mdp, &reward, &plan.policy);
        for x in 0..n {
            prop_assert!((v[x] - best[x]).abs() < 1e-7);
        }
        check_flow(&mdp, &plan.visitation, 1e-9);
        let sv: f64 = mdp.start().iter().zip(&plan.values).map(|(s, v)| s * v).sum();
        prop_assert!((sv - plan.objective).abs() < 1e-7);
        prop_assert!(plan.suboptimality_bound.unwrap() <= 1e-9);
    }

    #[test]
    fn stochastic_policy_flows_conserve(seed in any::<u64>(), n in 2usize..40, gamma in 0.3f64..0.99) {
        let mut rng = Rng(seed);
        let mdp = random_mdp(&mut rng, n, 4, gamma);
        let mut pi = vec![0.0; mdp.n_rows()];
        for x in 0..n {
            let r = mdp.rows(x);
            let ws: Vec<f64> = r.clone().map(|_| rng.uniform() + 0.01).collect();
            let s: f64 = ws.iter().sum();
            for (sa, w) in r.zip(ws) { pi[sa] = w / s; }
        }
        let mu = visitation(&mdp, &Policy::Stochastic(pi), &VisitationOptions::default()).unwrap();
        check_flow(&mdp, &mu, 1e-9);
        let total: f64 = mu.iter().sum();
        prop_assert!((total - 1.0 / (1.0 - gamma)).abs() < 1e-8 * total);
    }

    #[test]
    fn grid_planner_matches_generic_dijkstra(seed in any::<u64>(), rows in 2usize..12, cols in 2usize..12,
                                             eight in any::<bool>(), cut in any::<bool>(), range in 0usize..3) {
        let mut rng = Rng(seed);
        // narrow cost ranges take the A* branch one-to-one, wider ones the bucketed Dijkstra;
        // costs spanning 1–10⁶ overflow the buckets and take the radix heap without heuristic
        let draw = |rng: &mut mmp::rng::Rng| match range {
            0 => 0.5 + 0.5 * rng.uniform(),
            1 => 0.5 + 4.0 * rng.uniform(),
            _ => 10f64.powf(6.0 * rng.uniform()),
        };
        let cost: Vec<f64> = (0..rows * cols)
            .map(|_| if rng.uniform() < 0.2 { f64::INFINITY } else { draw(&mut rng) })
            .collect();
        let mut gp = GridPlanner::new(rows, cols);
        gp.connectivity = if eight { Connectivity::Eight } else { Connectivity::Four };
        gp.corner_cutting = cut;
        let open: Vec<usize> = (0..rows * cols).filter(|&i| cost[i].is_finite()).collect();
        prop_assume!(open.len() >= 2);
        let s = open[rng.below(open.len())];
        let t = open[rng.below(open.len())];
        let (sc, tc) = ((s / cols, s % cols), (t / cols, t % cols));
        let mut ws = GridSearch::default();
        let to_go = gp.cost_to_go(&cost, tc, &mut ws).unwrap();
        // Bellman–Ford over the moves `move_cost` defines: the reference on every map,
        // disconnected ones included (unreachable cells: +∞ in both)
        let mut reference = vec![f64::INFINITY; rows * cols];
        reference[t] = 0.0;
        for _ in 0..rows * cols {
            let mut changed = false;
            for &a in &open {
                for (dr, dc) in [(-1isize, -1isize), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)] {
                    let (r, c) = (a / cols, a % cols);
                    let (br, bc) = (r as isize + dr, c as isize + dc);
                    if br < 0 || bc < 0 || br as usize >= rows || bc as usize >= cols {
                        continue;
                    }
                    let b = br as usize * cols + bc as usize;
                    let m = gp.move_cost(&cost, (r, c), (br as usize, bc as usize));
                    if m.is_finite() && m + reference[b] < reference[a] - 1e-15 {
                        reference[a] = m + reference[b];
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        for &i in &open {
            prop_assert!(
                to_go[i] == reference[i] || (to_go[i] - reference[i]).abs() < 1e-9 * (1.0 + reference[i]),
                "cell {}: {} vs {}", i, to_go[i], reference[i]
            );
        }
        // generic graph Dijkstra on the explicit MDP, which needs every open cell to reach t
        let connected = open.iter().all(|&i| to_go[i].is_finite());
        if connected {
            let (mdp, reward) = gp.to_mdp(&cost, sc, tc).unwrap();
            let plan = DeterministicPlanner.plan(&mdp, &reward).unwrap();
            for &i in &open {
                prop_assert!((plan.values[i] + to_go[i]).abs() < 1e-9 * (1.0 + to_go[i]));
            }
            // and value iteration agrees with both
            let vi = ValueIteration::default().plan(&mdp, &reward).unwrap();
            for &i in &open {
                prop_assert!((vi.values[i] - plan.values[i]).abs() < 1e-6);
            }
            check_flow(&mdp, &plan.visitation, 1e-12);
            // A* on the MDP with the zero heuristic
            let (_, c) = astar(&mdp, &reward, s, |_| 0.0).unwrap();
            prop_assert!((c - to_go[s]).abs() < 1e-9 * (1.0 + c));
        }
        match gp.shortest_path(&cost, sc, tc, &mut ws) {
            Ok(p) => {
                prop_assert!((p.cost - to_go[s]).abs() < 1e-9 * (1.0 + p.cost));
                prop_assert!((gp.path_cost(&cost, &p.cells) - p.cost).abs() < 1e-9 * (1.0 + p.cost));
                prop_assert_eq!(p.cells[0], sc);
                prop_assert_eq!(*p.cells.last().unwrap(), tc);
                let d = gp.descend(&cost, &to_go, sc).unwrap();
                prop_assert!((d.cost - p.cost).abs() < 1e-9 * (1.0 + p.cost));
            }
            Err(PlanError::NoPath { .. }) => prop_assert!(!to_go[s].is_finite()),
            Err(e) => prop_assert!(false, "unexpected {e}"),
        }
    }
}

#[test]
fn dijkstra_matches_value_iteration_on_deterministic_grid() {
    let mut rng = Rng(7);
    let (rows, cols) = (20, 30);
    let cost: Vec<f64> = (0..rows * cols)
        .map(|_| 1.0 + 9.0 * rng.uniform())
        .collect();
    let gp = GridPlanner::new(rows, cols);
    let (mdp, reward) = gp.to_mdp(&cost, (0, 0), (rows - 1, cols - 1)).unwrap();
    let d = DeterministicPlanner.plan(&mdp, &reward).unwrap();
    let v = ValueIteration::default().plan(&mdp, &reward).unwrap();
    for x in 0..mdp.n_states() {
        assert!((d.values[x] - v.values[x]).abs() < 1e-6);
    }
    assert!((d.objective - v.objective).abs() < 1e-6);
    for (a, b) in d.visitation.iter().zip(&v.visitation) {
        assert!((a - b).abs() < 1e-9);
    }
}

#[test]
fn astar_with_admissible_heuristic_is_optimal() {
    let mut rng = Rng(11);
    let (rows, cols) = (25, 25);
    let cost: Vec<f64> = (0..rows * cols)
        .map(|_| 1.0 + 3.0 * rng.uniform())
        .collect();
    let gp = GridPlanner::new(rows, cols);
    let goal = (3, 20);
    let (mdp, reward) = gp.to_mdp(&cost, (22, 1), goal).unwrap();
    let octile = |x: usize| {
        let (dr, dc) = (
            (x / cols).abs_diff(goal.0) as f64,
            (x % cols).abs_diff(goal.1) as f64,
        );
        dr.max(dc) + (2f64.sqrt() - 1.0) * dr.min(dc)
    };
    let (path, c) = astar(&mdp, &reward, 22 * cols + 1, octile).unwrap();
    let plan = DeterministicPlanner.plan(&mdp, &reward).unwrap();
    assert!((c + plan.values[22 * cols + 1]).abs() < 1e-9);
    assert_eq!(*path.last().unwrap(), goal.0 * cols + goal.1);
}

#[test]
fn shortest_path_planners_reject_bad_costs() {
    let gp = GridPlanner::new(3, 3);
    let mut ws = GridSearch::default();
    let mut cost = vec![1.0; 9];
    cost[4] = 0.0;
    assert!(matches!(
        gp.shortest_path(&cost, (0, 0), (2, 2), &mut ws),
        Err(PlanError::NonPositiveCellCost { row: 1, col: 1, .. })
    ));
    cost[4] = -2.0;
    assert!(matches!(
        gp.cost_to_go(&cost, (0, 0), &mut ws),
        Err(PlanError::NonPositiveCellCost { row: 1, col: 1, .. })
    ));
    cost[4] = f64::NAN;
    let err = gp
        .shortest_path(&cost, (0, 0), (2, 2), &mut ws)
        .unwrap_err();
    assert!(
        matches!(err, PlanError::NonPositiveCellCost { row: 1, col: 1, .. }),
        "{err:?}"
    );
    cost[4] = f64::INFINITY;
    assert!(matches!(
        gp.shortest_path(&cost, (1, 1), (2, 2), &mut ws),
        Err(PlanError::CellBlocked { row: 1, col: 1 })
    ));
    assert!(matches!(
        gp.shortest_path(&cost, (0, 0), (5, 2), &mut ws),
        Err(PlanError::CellOutOfMap { row: 5, .. })
    ));
    // walled-off goal
    let mut wall = vec![1.0; 9];
    wall[1] = f64::INFINITY;
    wall[3] = f64::INFINITY;
    wall[4] = f64::INFINITY;
    assert!(matches!(
        gp.shortest_path(&wall, (0, 0), (2, 2), &mut ws),
        Err(PlanError::NoPath { .. })
    ));
    // Dijkstra on an MDP with a zero-cost action
    let mdp = MdpBuilder::new(2)
        .terminal(1)
        .transition(0, 0, 1, 1.0)
        .build()
        .unwrap();
    assert!(matches!(
        DeterministicPlanner.plan(&mdp, &[0.0]),
        Err(PlanError::NonPositiveCost {
            state: 0,
            action: 0,
            ..
        })
    ));
    assert!(matches!(
        DeterministicPlanner.plan(&mdp, &[1.0, 2.0]),
        Err(PlanError::RewardLength {
            got: 2,
            expected: 1
        })
    ));
    let stoch = MdpBuilder::new(2)
        .terminal(1)
        .transition(0, 0, 1, 0.5)
        .transition(0, 0, 0, 0.5)
        .build()
        .unwrap();
    assert!(matches!(
        DeterministicPlanner.plan(&stoch, &[-1.0]),
        Err(PlanError::NotDeterministic { state: 0, .. })
    ));
    let disc = MdpBuilder::new(1)
        .discount(0.9)
        .transition(0, 0, 0, 1.0)
        .build()
        .unwrap();
    assert!(matches!(
        DeterministicPlanner.plan(&disc, &[-1.0]),
        Err(PlanError::Discounted(_))
    ));
    assert!(matches!(
        ValueIteration::default().plan(&disc, &[f64::NAN]),
        Err(PlanError::RewardNotFinite { state: 0, .. })
    ));
}

#[test]
fn value_iteration_reports_non_convergence() {
    let mdp = MdpBuilder::new(1)
        .discount(0.999)
        .transition(0, 0, 0, 1.0)
        .build()
        .unwrap();
    let vi = ValueIteration {
        max_sweeps: 10,
        ..Default::default()
    };
    assert!(matches!(
        vi.plan(&mdp, &[1.0]),
        Err(PlanError::NotConverged { sweeps: 10, .. })
    ));
}

#[test]
fn parallel_sweeps_equal_serial_sweeps() {
    let mut rng = Rng(3);
    let mdp = random_mdp(&mut rng, 3000, 4, 0.95);
    let reward: Vec<f64> = (0..mdp.n_rows()).map(|_| rng.uniform()).collect();
    let serial = ValueIteration {
        parallel_min_states: usize::MAX,
        ..Default::default()
    };
    let par = ValueIteration {
        parallel_min_states: 1,
        ..Default::default()
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let a = serial.plan(&mdp, &reward).unwrap();
    let b = pool.install(|| par.plan(&mdp, &reward)).unwrap();
    assert_eq!(a, b);
}

/// The slides' 5×5 activity: −1 per step, +100 goal top-right, −50 and −80 pits (terminal).
#[test]
fn activity_policy_is_optimal_and_matches_slides() {
    let world = mmp::io::gridworld::read_gridworld("examples/activity.json".as_ref()).unwrap();
    let (mdp, reward) = world.to_mdp().unwrap();
    let plan = ValueIteration::default().plan(&mdp, &reward).unwrap();
    // exact values: 100 − (steps − 1) to the goal
    let expected = [
        [97, 98, 99, 100, 0],
        [96, 97, 98, 99, 100],
        [95, 96, 0, 98, 99],
        [94, 95, 96, 97, 0],
        [93, 94, 95, 96, 95],
    ];
    for r in 0..5 {
        for c in 0..5 {
            assert_eq!(
                plan.values[r * 5 + c],
                expected[r][c] as f64,
                "value at ({r}, {c})"
            );
        }
    }
    // The slides' solution (u d l r; '.' terminal).
    let slides = ["rrrr.", "uuuuu", "uu.uu", "urru.", "urrul"];
    let q = mmp::plan::q_values(&mdp, &reward, &plan.values);
    let code = |a: u32| b"udlr"[a as usize];
    for x in 0..25 {
        let s = slides[x / 5].as_bytes()[x % 5];
        if mdp.is_terminal(x) {
            assert_eq!(s, b'.');
            continue;
        }
        let best = mdp
            .rows(x)
            .map(|sa| q[sa])
            .fold(f64::NEG_INFINITY, f64::max);
        let optimal: Vec<u8> = mdp
            .rows(x)
            .filter(|&sa| q[sa] == best)
            .map(|sa| code(mdp.action_of_row(sa)))
            .collect();
        // our greedy action is optimal
        let ours = code(mdp.action_of_row(plan.policy[x].unwrap()));
        assert!(optimal.contains(&ours));
        // the slides' action is optimal too, and where the optimum is unique they agree
        assert!(optimal.contains(&s), "slides' action at {x} is not optimal");
        if optimal.len() == 1 {
            assert_eq!(ours, s, "cell {x}");
        }
    }
}

#[test]
fn slip_distributes_probability_as_in_the_slides() {
    let world = GridWorld::new(vec![vec![0.0; 3]; 3], &[], 0.9, 0.3).unwrap();
    let (mdp, _) = world.to_mdp().unwrap();
    // centre cell, action "up": 0.7 up, 0.1 each other way
    let sa = mdp.row_of(4, 0).unwrap();
    let mut succ: Vec<(usize, f64)> = mdp.successors(sa).collect();
    succ.sort_by_key(|s| s.0);
    let expect = [(1, 0.7), (3, 0.1), (5, 0.1), (7, 0.1)];
    for ((y, p), (ey, ep)) in succ.iter().zip(expect) {
        assert_eq!(*y, ey);
        assert!((p - ep).abs() < 1e-12);
    }
    // corner (0,0), action "up": off-grid → stays, with 0.7 + the 0.1 of "left"
    let sa = mdp.row_of(0, 0).unwrap();
    let stay: f64 = mdp.successors(sa).filter(|s| s.0 == 0).map(|s| s.1).sum();
    assert!((stay - 0.8).abs() < 1e-12);
}

/// Every optimal length of the MovingAI `arena` scenarios (octile, no corner cutting).
#[test]
fn movingai_arena_optimal_lengths() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/movingai");
    let map =
        std::fs::read_to_string(dir.join("arena.map")).expect("tests/data/movingai/arena.map");
    let mut lines = map.lines();
    let mut h = 0;
    let mut w = 0;
    for l in lines.by_ref() {
        if let Some(v) = l.strip_prefix("height ") {
            h = v.trim().parse().unwrap();
        }
        if let Some(v) = l.strip_prefix("width ") {
            w = v.trim().parse().unwrap();
        }
        if l.trim() == "map" {
            break;
        }
    }
    let mut cost = Vec::with_capacity(h * w);
    for l in lines.take(h) {
        for ch in l.chars().take(w) {
            cost.push(if matches!(ch, '.' | 'G' | 'S') {
                1.0
            } else {
                f64::INFINITY
            });
        }
    }
    assert_eq!(cost.len(), h * w);
    let gp = GridPlanner::new(h, w);
    let mut ws = GridSearch::default();
    let scen = std::fs::read_to_string(dir.join("arena.map.scen")).unwrap();
    let mut n = 0;
    for l in scen.lines().skip(1) {
        let f: Vec<&str> = l.split('\t').collect();
        if f.len() < 9 {
            continue;
        }
        let (sx, sy, gx, gy): (usize, usize, usize, usize) = (
            f[4].parse().unwrap(),
            f[5].parse().unwrap(),
            f[6].parse().unwrap(),
            f[7].parse().unwrap(),
        );
        let opt: f64 = f[8].parse().unwrap();
        let p = gp
            .shortest_path(&cost, (sy, sx), (gy, gx), &mut ws)
            .unwrap();
        assert!(
            (p.cost - opt).abs() < 1e-4,
            "scenario {l}: {} vs {opt}",
            p.cost
        );
        n += 1;
    }
    assert!(n > 50, "read {n} scenarios");
}

#[test]
fn modified_policy_iteration_agrees_with_value_iteration_and_ignores_threads() {
    let mut rng = Rng(11);
    // several 4096-state blocks, so the block Gauss–Seidel evaluation crosses blocks
    let mdp = random_mdp(&mut rng, 10_000, 3, 0.9);
    let reward: Vec<f64> = (0..mdp.n_rows()).map(|_| rng.normal()).collect();
    let tol = 1e-8;
    let vi = ValueIteration {
        tolerance: tol,
        evaluation_sweeps: 0,
        ..Default::default()
    };
    let mpi = ValueIteration {
        tolerance: tol,
        ..Default::default()
    };
    assert!(mpi.evaluation_sweeps > 0, "MPI is the default");
    let a = vi.plan(&mdp, &reward).unwrap();
    let b = mpi.plan(&mdp, &reward).unwrap();
    // both are within ε/2 of V*, so within ε of each other, and both policies ε-optimal
    for (x, y) in a.values.iter().zip(&b.values) {
        assert!((x - y).abs() <= tol, "{x} vs {y}");
    }
    assert!((a.objective - b.objective).abs() <= 2.0 * tol);
    assert!(b.suboptimality_bound.unwrap() <= tol);
    let (_, _, sweeps_vi) = vi.values(&mdp, &reward).unwrap();
    let (_, _, sweeps_mpi) = mpi.values(&mdp, &reward).unwrap();
    assert!(sweeps_mpi <= sweeps_vi, "{sweeps_mpi} vs {sweeps_vi}");
    // thread-count independence with several blocks
    let serial = ValueIteration {
        parallel_min_states: usize::MAX,
        ..mpi
    };
    let par = ValueIteration {
        parallel_min_states: 1,
        ..mpi
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let s = serial.plan(&mdp, &reward).unwrap();
    let p = pool.install(|| par.plan(&mdp, &reward)).unwrap();
    assert_eq!(s, p);
}

/// The grid's moves as a graph: an edge wherever `move_cost` is finite, at that cost.
fn moves_as_graph(gp: &GridPlanner, cost: &[f64]) -> (mmp::plan::Graph, Vec<f64>) {
    let (rows, cols) = (gp.rows, gp.cols);
    let (mut edges, mut costs) = (Vec::new(), Vec::new());
    for a in (0..rows * cols).filter(|&i| cost[i].is_finite()) {
        let (r, c) = (a / cols, a % cols);
        for (dr, dc) in [
            (-1isize, -1isize),
            (-1, 0),
            (-1, 1),
            (0, -1),
            (0, 1),
            (1, -1),
            (1, 0),
            (1, 1),
        ] {
            let (br, bc) = (r as isize + dr, c as isize + dc);
            if br < 0 || bc < 0 || br as usize >= rows || bc as usize >= cols {
                continue;
            }
            let m = gp.move_cost(cost, (r, c), (br as usize, bc as usize));
            if m.is_finite() {
                edges.push((a, br as usize * cols + bc as usize));
                costs.push(m);
            }
        }
    }
    (mmp::plan::Graph::new(rows * cols, &edges).unwrap(), costs)
}

/// The bucketed search in its two extremes, on maps large enough to matter: a near-uniform
/// cost (a whole wavefront of several hundred cells in one bucket, each able to push eight)
/// and costs spanning 1–20 000 (a ring of 2¹⁵ buckets, most of them empty at any time —
/// where a search that walks the whole ring per bucket, or lays it out at a fixed stride,
/// costs quadratic time or gigabytes), and a map without blocked cells (costs in [1, 10]:
/// the loop then runs without corner tests). The one-to-all distances stay a graph
/// Dijkstra's bit for bit, both connectivities, corner cutting on and off.
#[test]
fn bucketed_search_equals_dijkstra_with_crowded_buckets_and_a_long_ring() {
    use mmp::plan::{GraphPlanner, GraphSearch};
    let mut rng = Rng(29);
    let (rows, cols) = (211, 257);
    let crowded = |u: f64| 1.0 + 1e-3 * u;
    let spread = |u: f64| 1.0 + 19_999.0 * u * u * u;
    let random = |u: f64| 1.0 + 9.0 * u;
    let mut ws = GridSearch::default();
    // (name, costs, share of blocked cells): the open map runs the loop without corner tests
    for (regime, draw, blocked) in [
        ("crowded", &crowded as &dyn Fn(f64) -> f64, 0.05),
        ("spread", &spread, 0.05),
        ("open", &random, 0.0),
    ] {
        let cost: Vec<f64> = (0..rows * cols)
            .map(|_| {
                if rng.uniform() < blocked {
                    f64::INFINITY
                } else {
                    draw(rng.uniform())
                }
            })
            .collect();
        for (eight, cut) in [(true, true), (true, false), (false, false)] {
            let mut gp = GridPlanner::new(rows, cols);
            gp.connectivity = if eight {
                Connectivity::Eight
            } else {
                Connectivity::Four
            };
            gp.corner_cutting = cut;
            let (graph, costs) = moves_as_graph(&gp, &cost);
            let goal = (0..rows * cols).find(|&i| cost[i].is_finite()).unwrap();
            let to_go = gp
                .cost_to_go(&cost, (goal / cols, goal % cols), &mut ws)
                .unwrap();
            let want = GraphPlanner::new(&graph)
                .distances(&costs, goal, &mut GraphSearch::default())
                .unwrap();
            let reached = to_go.iter().filter(|d| d.is_finite()).count();
            assert!(
                reached > rows * cols / 2,
                "{regime}: {reached} cells reached"
            );
            for x in 0..rows * cols {
                let want = if cost[x].is_finite() {
                    want[x]
                } else {
                    f64::INFINITY
                };
                assert_eq!(
                    to_go[x].to_bits(),
                    want.to_bits(),
                    "{regime}: cell {x} ({eight}, {cut})"
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(160))]

    /// The grid planner's searches (the grid-specialised bucketed Dijkstra for narrow cost
    /// ranges, the radix heap for wide ones, A* one-to-one) equal a plain graph Dijkstra on
    /// the same moves: distances bit for bit, path costs exactly, on maps from one cell wide
    /// to 39², with blocked cells (15 %) or none (the bucketed search then skips the corner
    /// tests), both connectivities and corner cutting on and off.
    #[test]
    fn grid_searches_equal_graph_dijkstra_bit_for_bit(seed in any::<u64>(), rows in 1usize..40,
                                                      cols in 1usize..40, eight in any::<bool>(),
                                                      cut in any::<bool>(), range in 0usize..3,
                                                      open_map in any::<bool>()) {
        use mmp::plan::{GraphPlanner, GraphSearch};
        let mut rng = Rng(seed);
        let draw = |rng: &mut mmp::rng::Rng| match range {
            0 => 1.0 + 9.0 * rng.uniform(),
            1 => 0.5 + 0.6 * rng.uniform(),
            _ => 10f64.powf(6.0 * rng.uniform()),
        };
        let blocked = if open_map { 0.0 } else { 0.15 };
        let cost: Vec<f64> = (0..rows * cols)
            .map(|_| if rng.uniform() < blocked { f64::INFINITY } else { draw(&mut rng) })
            .collect();
        let mut gp = GridPlanner::new(rows, cols);
        gp.connectivity = if eight { Connectivity::Eight } else { Connectivity::Four };
        gp.corner_cutting = cut;
        let open: Vec<usize> = (0..rows * cols).filter(|&i| cost[i].is_finite()).collect();
        prop_assume!(open.len() >= 2);
        let (graph, costs) = moves_as_graph(&gp, &cost);
        let (mut ws, mut gws) = (GridSearch::default(), GraphSearch::default());
        for _ in 0..3 {
            let t = open[rng.below(open.len())];
            let s = open[rng.below(open.len())];
            let to_go = gp.cost_to_go(&cost, (t / cols, t % cols), &mut ws).unwrap();
            let reference = GraphPlanner::new(&graph).distances(&costs, t, &mut gws).unwrap();
            for x in 0..rows * cols {
                let want = if cost[x].is_finite() { reference[x] } else { f64::INFINITY };
                prop_assert_eq!(to_go[x].to_bits(), want.to_bits(), "cell {}", x);
            }
            // one-to-one (early exit, and A* on the narrow range): the optimal cost exactly
            match gp.shortest_path(&cost, (s / cols, s % cols), (t / cols, t % cols), &mut ws) {
                Ok(p) => {
                    prop_assert!((p.cost - reference[s]).abs() <= 1e-12 * reference[s].max(1.0));
                    prop_assert!((gp.path_cost(&cost, &p.cells) - p.cost).abs() <= 1e-9 * p.cost.max(1.0));
                }
                Err(PlanError::NoPath { .. }) => prop_assert!(!reference[s].is_finite()),
                Err(e) => prop_assert!(false, "unexpected {}", e),
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Paths to one goal sharing a backward search (`GoalPaths`) are optimal: every query's
    /// cost equals the one-to-one search's to 1e-12 relative, the path is legal, starts at
    /// the start and ends at the goal, its moves sum to its cost; unreachable starts give
    /// `NoPath`, blocked or off-map ones their own errors — on the first query (the
    /// one-to-one search) and on the later ones (the shared field) alike.
    #[test]
    fn goal_paths_equal_one_to_one_searches(seed in any::<u64>(), rows in 1usize..30,
                                            cols in 1usize..30, eight in any::<bool>(),
                                            cut in any::<bool>()) {
        let mut rng = Rng(seed);
        let cost: Vec<f64> = (0..rows * cols)
            .map(|_| if rng.uniform() < 0.2 { f64::INFINITY } else { 1.0 + 9.0 * rng.uniform() })
            .collect();
        let mut gp = GridPlanner::new(rows, cols);
        gp.connectivity = if eight { Connectivity::Eight } else { Connectivity::Four };
        gp.corner_cutting = cut;
        let open: Vec<usize> = (0..rows * cols).filter(|&i| cost[i].is_finite()).collect();
        prop_assume!(!open.is_empty());
        let cell = |i: usize| (i / cols, i % cols);
        let goal = cell(open[rng.below(open.len())]);
        let mut shared = mmp::plan::GoalPaths::new(&gp, &cost, goal).unwrap();
        let (mut ws, mut ws1) = (GridSearch::default(), GridSearch::default());
        for q in 0..6 {
            let start = cell(rng.below(rows * cols));
            let got = shared.path_from(start, &mut ws);
            prop_assert_eq!(shared.shares_a_search(), q > 0);
            match (got, gp.shortest_path(&cost, start, goal, &mut ws1)) {
                (Ok(p), Ok(want)) => {
                    prop_assert!((p.cost - want.cost).abs() <= 1e-12 * want.cost.max(1.0));
                    prop_assert_eq!(p.cells[0], start);
                    prop_assert_eq!(*p.cells.last().unwrap(), goal);
                    prop_assert!((gp.path_cost(&cost, &p.cells) - p.cost).abs() <= 1e-9 * p.cost.max(1.0));
                }
                (Err(a), Err(b)) => prop_assert_eq!(a.to_string(), b.to_string()),
                (a, b) => prop_assert!(false, "shared {:?} vs one-to-one {:?}", a, b),
            }
        }
    }
}

/// `GoalPaths` checks the map and the goal before any search.
#[test]
fn goal_paths_check_their_goal() {
    let gp = GridPlanner::new(3, 3);
    let mut cost = vec![1.0; 9];
    cost[4] = f64::INFINITY;
    let err = mmp::plan::GoalPaths::new(&gp, &cost, (1, 1)).unwrap_err();
    assert!(
        matches!(err, PlanError::CellBlocked { row: 1, col: 1 }),
        "{err}"
    );
    let err = mmp::plan::GoalPaths::new(&gp, &cost, (3, 0)).unwrap_err();
    assert!(
        matches!(err, PlanError::CellOutOfMap { row: 3, .. }),
        "{err}"
    );
    cost[0] = -1.0;
    let err = mmp::plan::GoalPaths::new(&gp, &cost, (2, 2)).unwrap_err();
    assert!(
        matches!(err, PlanError::NonPositiveCellCost { row: 0, col: 0, .. }),
        "{err}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// `shortest_path_by_rows` (the costs written row by row into the bucketed search's own
    /// copy of the map) is `shortest_path` on the same map: the same path cell for cell and
    /// the same cost bit for bit, or the same error — on each search the planner picks (the
    /// bucketed Dijkstra for costs in [1, 10], A* for near-uniform ones, the radix heap for
    /// costs spanning 1–10⁶), with blocked cells, both connectivities, corner cutting on
    /// and off, starts and goals blocked, off the map or unreachable, and maps holding a
    /// NaN, zero or negative cost.
    #[test]
    fn shortest_path_by_rows_equals_shortest_path(seed in any::<u64>(), rows in 1usize..30,
                                                  cols in 1usize..30, eight in any::<bool>(),
                                                  cut in any::<bool>(), range in 0usize..3,
                                                  poison in 0usize..8) {
        let mut rng = Rng(seed);
        let draw = |rng: &mut mmp::rng::Rng| match range {
            0 => 1.0 + 9.0 * rng.uniform(),
            1 => 0.5 + 0.6 * rng.uniform(),
            _ => 10f64.powf(6.0 * rng.uniform()),
        };
        let mut cost: Vec<f64> = (0..rows * cols)
            .map(|_| if rng.uniform() < 0.2 { f64::INFINITY } else { draw(&mut rng) })
            .collect();
        // one map in eight of the poisoned kinds holds a cost the planner must refuse
        if poison < 3 {
            cost[rng.below(rows * cols)] = [f64::NAN, 0.0, -1.0][poison];
        }
        let mut gp = GridPlanner::new(rows, cols);
        gp.connectivity = if eight { Connectivity::Eight } else { Connectivity::Four };
        gp.corner_cutting = cut;
        let (mut ws, mut ws_rows) = (GridSearch::default(), GridSearch::default());
        for _ in 0..4 {
            // a cell up to one past either edge: some queries ask for a cell off the map
            let cell = |rng: &mut mmp::rng::Rng| (rng.below(rows + 1), rng.below(cols + 1));
            let (start, goal) = (cell(&mut rng), cell(&mut rng));
            let want = gp.shortest_path(&cost, start, goal, &mut ws);
            let got = gp.shortest_path_by_rows(
                |r, row| row.copy_from_slice(&cost[r * cols..(r + 1) * cols]),
                start,
                goal,
                &mut ws_rows,
            );
            match (got, want) {
                (Ok(a), Ok(b)) => {
                    prop_assert_eq!(a.cost.to_bits(), b.cost.to_bits());
                    prop_assert_eq!(a.cells, b.cells);
                }
                (Err(a), Err(b)) => prop_assert_eq!(a.to_string(), b.to_string()),
                (a, b) => prop_assert!(false, "by rows {:?} vs shortest_path {:?}", a, b),
            }
        }
    }

    /// The cost range the planner checks every map with (four lanes of selects) is the
    /// plain scalar minimum and maximum: the cheapest cost and the dearest finite one, and
    /// the first NaN, zero or negative cell named in the error.
    #[test]
    fn cost_range_equals_a_scalar_scan(seed in any::<u64>(), n in 1usize..70, bad in 0usize..5) {
        let mut rng = Rng(seed);
        let mut cost: Vec<f64> = (0..n)
            .map(|_| if rng.uniform() < 0.2 { f64::INFINITY } else { 0.01 + 100.0 * rng.uniform() })
            .collect();
        if bad < 3 {
            for _ in 0..1 + rng.below(3) {
                cost[rng.below(n)] = [f64::NAN, 0.0, -2.5][bad];
            }
        }
        let gp = GridPlanner::new(1, n);
        match gp.cost_range(&cost) {
            Ok((lo, hi)) => {
                let want_lo = cost.iter().copied().fold(f64::INFINITY, f64::min);
                let want_hi = cost.iter().copied().filter(|c| c.is_finite()).fold(0.0, f64::max);
                prop_assert_eq!(lo.to_bits(), want_lo.to_bits());
                prop_assert_eq!(hi.to_bits(), want_hi.to_bits());
                prop_assert!(cost.iter().all(|&c| c > 0.0));
            }
            Err(PlanError::NonPositiveCellCost { row, col, .. }) => {
                let first = cost.iter().position(|&c| c.is_nan() || c <= 0.0).unwrap();
                prop_assert_eq!((row, col), (0, first));
            }
            Err(e) => prop_assert!(false, "unexpected {}", e),
        }
    }
}
