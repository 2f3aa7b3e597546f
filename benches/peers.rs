//! Peer comparison harness: the same work done by mmp, the `pathfinding` crate and the
//! Python peers in `bench/peers/peers.py` (SciPy, NumPy, CVXPY + Clarabel, edsger,
//! mdpsolver), side by side on
//! the same data, with the results checked for agreement. Prints ratios and writes
//! `target/peers/results.json`. Every row alternates the two sides for [`ROUNDS`] rounds
//! (mmp's runs, then one peer process) and keeps each side's minimum, so that a slow
//! stretch of a shared machine slows both.
//!
//! Run: `bash bench/peers/setup.sh && cargo bench --bench peers` (without the virtual
//! environment only the Rust-side comparisons run). mmp runs on one thread unless noted.

use mmp::learn::qp::QpParams;
use mmp::learn::subgradient::SubgradientParams;
use mmp::learn::Silent;
use mmp::learn::{GridLoss, MarginExample};
use mmp::mdp::gridworld::GridWorld;
use mmp::nav::{generate_dataset, NavSynth};
use mmp::plan::{GridPlanner, GridSearch, ValueIteration};
use ordered_float::OrderedFloat;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn best_of<T>(n: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..n {
        let t = Instant::now();
        let v = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(v);
    }
    (best, out.unwrap())
}

fn python(root: &Path) -> Option<PathBuf> {
    let p = root.join("bench/peers/.venv/bin/python");
    p.exists().then_some(p)
}

fn peer(py: &Option<PathBuf>, root: &Path, cmd: &str, dir: &Path) -> Option<Value> {
    let py = py.as_ref()?;
    let out = Command::new(py)
        .arg(root.join("bench/peers/peers.py"))
        .arg(cmd)
        .arg(dir)
        .env_remove("OPENBLAS_CORETYPE")
        .env_remove("OPENBLAS_L2_SIZE")
        .output()
        .expect("run python");
    if !out.status.success() {
        eprintln!(
            "peer {cmd} failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        return None;
    }
    serde_json::from_slice(&out.stdout).ok()
}

/// How many rounds every row alternates mmp's measurement with one peer process.
const ROUNDS: usize = 3;

/// The peers' answer over rounds so far, `acc`, with one more round's `next` taken in: every
/// timing (a number under a key ending in `_s`) kept at its minimum, every other field as
/// the latest answer has it (the results checked against mmp's).
fn keep_fastest(acc: Option<Value>, next: Option<Value>) -> Option<Value> {
    let (Some(Value::Object(mut acc)), Some(Value::Object(next))) = (acc.clone(), next.clone())
    else {
        return next.or(acc);
    };
    for (k, v) in next {
        let faster = match (acc.get(&k).and_then(Value::as_f64), v.as_f64()) {
            (Some(old), Some(new)) if k.ends_with("_s") => json!(old.min(new)),
            _ => v,
        };
        acc.insert(k, faster);
    }
    Some(Value::Object(acc))
}

fn random_costs(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = mmp::rng::Rng(seed);
    (0..n * n).map(|_| 1.0 + 9.0 * rng.uniform()).collect()
}

fn ratio(peer: Option<f64>, ours: f64) -> Value {
    peer.map_or(Value::Null, |p| json!(p / ours))
}

fn grid(dir: &Path, py: &Option<PathBuf>, root: &Path, n: usize) -> Value {
    let cost = random_costs(n, 42);
    mmp::io::npy::write_f64(&dir.join("costs.npy"), &[n, n], &cost).unwrap();
    let (s, t) = (0usize, n * n - 1);
    std::fs::write(
        dir.join("grid.json"),
        json!({"source": s, "target": t, "repeat": 3}).to_string(),
    )
    .unwrap();
    let gp = GridPlanner::new(n, n);
    let mut ws = GridSearch::new(n * n);
    let (ours_single, path) = best_of(5, || {
        gp.shortest_path(&cost, (0, 0), (n - 1, n - 1), &mut ws)
            .unwrap()
    });
    // mmp's one-to-all and the Python peers' in alternation, ROUNDS rounds, each side's
    // minimum kept: a slow stretch of a shared machine then slows both (the peers' process
    // takes its own best of `repeat` each round)
    let (mut ours_full, mut to_go) = (f64::INFINITY, Vec::new());
    let mut sp = None;
    for _ in 0..ROUNDS {
        let (t, d) = best_of(1, || gp.cost_to_go(&cost, (0, 0), &mut ws).unwrap());
        (ours_full, to_go) = (ours_full.min(t), d);
        sp = keep_fastest(sp, peer(py, root, "grid", dir));
    }
    let timing = |k: &str| sp.as_ref().and_then(|v| v[k].as_f64());
    let (scipy, edsger) = (
        timing("scipy_dijkstra_full_s"),
        timing("edsger_dijkstra_full_s"),
    );
    // the pathfinding crate on the same implicit grid (OrderedFloat costs)
    let succ = |&x: &usize| {
        let (r, c) = ((x / n) as isize, (x % n) as isize);
        let mut v = Vec::with_capacity(8);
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
            let (rr, cc) = (r + dr, c + dc);
            if rr >= 0 && cc >= 0 && rr < n as isize && cc < n as isize {
                let y = rr as usize * n + cc as usize;
                let len = if dr != 0 && dc != 0 {
                    std::f64::consts::SQRT_2
                } else {
                    1.0
                };
                v.push((y, OrderedFloat(len * 0.5 * (cost[x] + cost[y]))));
            }
        }
        v
    };
    let (pf_dijkstra, pd) = best_of(3, || {
        pathfinding::prelude::dijkstra(&s, succ, |&x| x == t).unwrap()
    });
    let floor = 1.0;
    let h = |&x: &usize| {
        let (dr, dc) = (
            (x / n).abs_diff(n - 1) as f64,
            (x % n).abs_diff(n - 1) as f64,
        );
        OrderedFloat(floor * (dr.max(dc) + (std::f64::consts::SQRT_2 - 1.0) * dr.min(dc)))
    };
    let (pf_astar, pa) = best_of(3, || {
        pathfinding::prelude::astar(&s, succ, h, |&x| x == t).unwrap()
    });
    let rel = |a: f64| (a - path.cost).abs() / path.cost;
    assert!(
        rel(pd.1 .0) < 1e-9 && rel(pa.1 .0) < 1e-9 && rel(to_go[t]) < 1e-9,
        "path costs disagree"
    );
    if let Some(v) = &sp {
        assert!(
            (v["dist_to_target"].as_f64().unwrap() - path.cost).abs() / path.cost < 1e-9,
            "scipy disagrees"
        );
        if let Some(d) = v["edsger_dist_to_target"].as_f64() {
            assert!((d - path.cost).abs() / path.cost < 1e-9, "edsger disagrees");
        }
    }
    let fastest = [scipy, edsger]
        .into_iter()
        .flatten()
        .fold(f64::INFINITY, f64::min);
    let fastest = fastest.is_finite().then_some(fastest);
    json!({
        "map": format!("{n}x{n}, 8-connected, random costs in [1, 10]"),
        "path_cost": path.cost,
        "mmp_single_query_s": ours_single,
        "mmp_full_dijkstra_s": ours_full,
        "pathfinding_dijkstra_s": pf_dijkstra,
        "pathfinding_astar_s": pf_astar,
        "scipy_dijkstra_full_s": scipy,
        "ratio_pathfinding_dijkstra_vs_mmp_single": pf_dijkstra / ours_single,
        "ratio_pathfinding_astar_vs_mmp_single": pf_astar / ours_single,
        "edsger_dijkstra_full_s": edsger,
        "ratio_scipy_full_vs_mmp_full": ratio(scipy, ours_full),
        "ratio_edsger_full_vs_mmp_full": ratio(edsger, ours_full),
        "ratio_fastest_peer_full_vs_mmp_full": ratio(fastest, ours_full),
        "ratio_scipy_full_vs_mmp_single": ratio(scipy, ours_single),
    })
}

fn vi(dir: &Path, py: &Option<PathBuf>, root: &Path, n: usize) -> Value {
    let mut rng = mmp::rng::Rng(5);
    let rewards: Vec<Vec<f64>> = (0..n)
        .map(|_| (0..n).map(|_| -rng.uniform()).collect())
        .collect();
    let world = GridWorld::new(rewards, &[], 0.95, 0.3).unwrap();
    let (mdp, reward) = world.to_mdp().unwrap();
    let (mut rows, mut succ, mut prob) = (Vec::new(), Vec::new(), Vec::new());
    for sa in 0..mdp.n_rows() {
        for (y, p) in mdp.successors(sa) {
            rows.push(sa as f64);
            succ.push(y as f64);
            prob.push(p);
        }
    }
    let m = rows.len();
    mmp::io::npy::write_f64(&dir.join("vi_rows.npy"), &[m], &rows).unwrap();
    mmp::io::npy::write_f64(&dir.join("vi_succ.npy"), &[m], &succ).unwrap();
    mmp::io::npy::write_f64(&dir.join("vi_prob.npy"), &[m], &prob).unwrap();
    mmp::io::npy::write_f64(&dir.join("vi_reward.npy"), &[mdp.n_rows()], &reward).unwrap();
    let tol = 1e-6;
    std::fs::write(
        dir.join("vi.json"),
        json!({"states": mdp.n_states(), "actions": 4, "discount": 0.95, "tolerance": tol, "repeat": 3}).to_string(),
    )
    .unwrap();
    // the same algorithm as the peer (Jacobi value iteration), and our default (modified
    // policy iteration, same stopping test)
    let vi = ValueIteration {
        tolerance: tol,
        evaluation_sweeps: 0,
        ..Default::default()
    };
    let mpi = ValueIteration {
        tolerance: tol,
        ..Default::default()
    };
    let v0 = vec![0.0; mdp.n_states()];
    let mut out = vec![0.0; mdp.n_states()];
    let pool2 = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    // ROUNDS rounds, each mmp's runs and then one peer process, each side's minima kept
    let (mut sweep, mut solve, mut solve_mpi, mut solve_mpi_2) =
        (f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let (mut values, mut sweeps, mut values_mpi, mut sweeps_mpi) = (Vec::new(), 0, Vec::new(), 0);
    let mut np = None;
    for _ in 0..ROUNDS {
        sweep = sweep.min(best_of(7, || vi.sweep(&mdp, &reward, &v0, &mut out)).0);
        let (t, (v, _, k)) = best_of(1, || vi.values(&mdp, &reward).unwrap());
        (solve, values, sweeps) = (solve.min(t), v, k);
        let (t, (v, _, k)) = best_of(1, || mpi.values(&mdp, &reward).unwrap());
        (solve_mpi, values_mpi, sweeps_mpi) = (solve_mpi.min(t), v, k);
        let (t, _) = pool2.install(|| best_of(1, || mpi.values(&mdp, &reward).unwrap()));
        solve_mpi_2 = solve_mpi_2.min(t);
        np = keep_fastest(np, peer(py, root, "vi", dir));
    }
    if let Some(v) = &np {
        let theirs = v["value_sum"].as_f64().unwrap();
        for vals in [&values, &values_mpi] {
            let sum: f64 = vals.iter().sum();
            assert!(
                (sum - theirs).abs() <= 1e-6 * sum.abs(),
                "value iteration disagrees: {sum} vs {theirs}"
            );
        }
        assert_eq!(v["sweeps"].as_u64().unwrap() as usize, sweeps);
        if let Some(theirs) = v["mdpsolver_value_sum"].as_f64() {
            // both stop within their tolerance of V*: the same values to ~1e-6 per state
            let sum: f64 = values_mpi.iter().sum();
            let per_state = (sum - theirs).abs() / mdp.n_states() as f64;
            assert!(per_state <= 1e-5, "mdpsolver disagrees: {sum} vs {theirs}");
        }
    }
    let f = |k: &str| np.as_ref().and_then(|v| v[k].as_f64());
    let fastest_solve = [f("numpy_solve_s"), f("mdpsolver_mpi_solve_s")]
        .into_iter()
        .flatten()
        .fold(f64::INFINITY, f64::min);
    let fastest_solve = fastest_solve.is_finite().then_some(fastest_solve);
    json!({
        "world": format!("{n}x{n}, slip 0.3, discount 0.95, {} transitions", mdp.n_transitions()),
        "mmp_sweep_s": sweep,
        "mmp_solve_s": solve,
        "sweeps": sweeps,
        "numpy_sweep_s": f("numpy_sweep_s"),
        "numpy_solve_s": f("numpy_solve_s"),
        "ratio_numpy_vs_mmp_sweep": ratio(f("numpy_sweep_s"), sweep),
        "ratio_numpy_vs_mmp_solve": ratio(f("numpy_solve_s"), solve),
        "mmp_mpi_solve_s": solve_mpi,
        "mmp_mpi_sweeps": sweeps_mpi,
        "mmp_mpi_solve_2_threads_s": solve_mpi_2,
        "ratio_numpy_vs_mmp_mpi_solve": ratio(f("numpy_solve_s"), solve_mpi),
        "ratio_numpy_vs_mmp_mpi_solve_2_threads": ratio(f("numpy_solve_s"), solve_mpi_2),
        "mdpsolver_mpi_solve_s": f("mdpsolver_mpi_solve_s"),
        "mdpsolver_runtime_s": f("mdpsolver_runtime_s"),
        "ratio_mdpsolver_vs_mmp_mpi_solve": ratio(f("mdpsolver_mpi_solve_s"), solve_mpi),
        "ratio_fastest_peer_vs_mmp_mpi_solve": ratio(fastest_solve, solve_mpi),
    })
}

fn mmp_training(dir: &Path, py: &Option<PathBuf>, root: &Path) -> Value {
    let (size, iterations, lambda) = (96usize, 30usize, 0.01);
    let ds = generate_dataset(&NavSynth {
        size,
        maps: 2,
        paths: 2,
        seed: 4,
        ..Default::default()
    })
    .unwrap();
    let manifest = dir.join("nav.json");
    mmp::io::grid::write_grid(&manifest, &ds).unwrap();
    let m: Value = serde_json::from_slice(&std::fs::read(&manifest).unwrap()).unwrap();
    std::fs::write(
        dir.join("mmp.json"),
        json!({"lambda": lambda, "iterations": iterations, "loss_scale": 1.0, "epsilon": 0.01, "maps": m["maps"]}).to_string(),
    )
    .unwrap();
    let ex = ds.examples(GridLoss::State, 1.0).unwrap();
    let bounds = ds.bounds(1.0, 0.01);
    let learner = SubgradientParams {
        lambda,
        iterations,
        tolerance: 0.0,
        ..Default::default()
    }
    .validate()
    .unwrap();
    let (mut secs, mut fit, mut np) = (f64::INFINITY, None, None);
    for _ in 0..ROUNDS {
        let (t, f) = best_of(1, || learner.fit(&ex, &bounds, &mut Silent).unwrap());
        (secs, fit) = (secs.min(t), Some(f));
        np = keep_fastest(np, peer(py, root, "mmp", dir));
    }
    let fit = fit.expect("ROUNDS > 0");
    let mut agree = Value::Null;
    if let Some(v) = &np {
        let theirs: Vec<f64> = v["best_weights"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let diff = theirs
            .iter()
            .zip(&fit.best_weights)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let scale = fit.best_weights.iter().map(|x| x.abs()).fold(0.0, f64::max);
        agree = json!(diff / scale);
        assert!(
            diff / scale < 1e-6,
            "learners disagree: relative weight difference {}",
            diff / scale
        );
        assert!(
            (v["best_objective"].as_f64().unwrap() - fit.best_objective).abs()
                < 1e-6 * fit.best_objective
        );
    }
    let theirs = np.as_ref().map(|v| v["numpy_train_s"].as_f64().unwrap());
    json!({
        "dataset": format!("2 maps {size}x{size}, 2 paths each, {} features", ds.dim()),
        "iterations": iterations,
        "mmp_train_s": secs,
        "mmp_per_iteration_s": secs / (iterations + 2) as f64,
        "numpy_train_s": theirs,
        "relative_weight_difference": agree,
        "ratio_numpy_vs_mmp": ratio(theirs, secs),
        "examples": ex.len(),
        "dim": ex[0].dim(),
    })
}

fn qp(dir: &Path, py: &Option<PathBuf>, root: &Path) -> Value {
    let ds = mmp::io::tabular::read_tabular(&root.join("examples/tabular.json")).unwrap();
    let ex = ds.examples(None, None).unwrap();
    let b = ds.bounds();
    let lambda = 1.0;
    let mut exported = Vec::new();
    for e in &ex {
        let m = &e.mdp();
        let (mut t_row, mut t_next, mut t_prob, mut owner, mut feats) =
            (vec![], vec![], vec![], vec![], vec![]);
        for x in 0..m.n_states() {
            for sa in m.rows(x) {
                owner.push(x);
                feats.push(e.features().row(sa).to_vec());
                for (y, p) in m.successors(sa) {
                    t_row.push(sa);
                    t_next.push(y);
                    t_prob.push(p);
                }
            }
        }
        exported.push(json!({
            "n_states": m.n_states(), "discount": m.discount(), "features": feats, "owner": owner,
            "t_row": t_row, "t_next": t_next, "t_prob": t_prob, "loss": e.loss(),
            "terminals": (0..m.n_states()).filter(|&x| m.is_terminal(x)).collect::<Vec<_>>(),
            "start": m.start(), "expert_counts": e.expert_feature_counts(),
        }));
    }
    std::fs::write(
        dir.join("qp.json"),
        json!({"lambda": lambda, "dim": ex[0].dim(), "examples": exported, "repeat": 1})
            .to_string(),
    )
    .unwrap();
    let p = QpParams {
        lambda,
        ..Default::default()
    };
    let (mut total, mut fit, mut cv) = (f64::INFINITY, None, None);
    for _ in 0..ROUNDS {
        let (t, f) = best_of(2, || p.fit(&ex, &b).unwrap());
        (total, fit) = (total.min(t), Some(f));
        cv = keep_fastest(cv, peer(py, root, "qp", dir));
    }
    let fit = fit.expect("ROUNDS > 0");
    if let Some(v) = &cv {
        let o = v["objective"].as_f64().unwrap();
        assert!(
            (o - fit.objective).abs() < 1e-6 * fit.objective.abs(),
            "QP optima differ: {o} vs {}",
            fit.objective
        );
    }
    let f = |k: &str| cv.as_ref().map(|v| v[k].as_f64().unwrap());
    json!({
        "problem": format!("examples/tabular.json: {} variables, {} constraints", fit.n_variables, fit.n_constraints),
        "objective": fit.objective,
        "mmp_total_s": total,
        "mmp_solve_s": fit.solve_seconds,
        "cvxpy_total_s": f("cvxpy_total_s"),
        "cvxpy_clarabel_solve_s": f("clarabel_solve_s"),
        "ratio_cvxpy_vs_mmp_total": ratio(f("cvxpy_total_s"), total),
        "ratio_cvxpy_vs_mmp_solve": ratio(f("clarabel_solve_s"), fit.solve_seconds),
    })
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return; // cargo bench --list
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("target/peers");
    std::fs::create_dir_all(&dir).unwrap();
    let py = python(&root);
    if py.is_none() {
        eprintln!("no bench/peers/.venv: run `bash bench/peers/setup.sh` for the Python peers; running the Rust-side comparisons only");
    }
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let n_grid: usize = std::env::var("MMP_PEERS_GRID")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1024);
    let results = one.install(|| {
        json!({
            "grid_shortest_path": grid(&dir, &py, &root, n_grid),
            "value_iteration_128": vi(&dir, &py, &root, 128),
            "value_iteration_256": vi(&dir, &py, &root, 256),
            "mmp_training": mmp_training(&dir, &py, &root),
            "qp": qp(&dir, &py, &root),
        })
    });
    let text = serde_json::to_string_pretty(&results).unwrap();
    println!("{text}");
    std::fs::write(dir.join("results.json"), text).unwrap();
}
