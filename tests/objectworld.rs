//! Objectworld: dynamics and features as specified, EVD 0 for the true reward, the unrolled
//! MDP holds the demonstrations' flow, and the benchmark command runs.

mod common;

use mmp::learn::{LossKind, MarginExample};
use mmp::objectworld::{generate, FeatureKind};
use mmp::rng::Rng;

#[test]
fn dynamics_features_and_true_reward_follow_the_protocol() {
    let w = generate(16, FeatureKind::Continuous, 3);
    let m = &w.mdp;
    assert_eq!(m.n_states(), 256);
    assert_eq!(m.n_rows(), 256 * 5);
    assert_eq!(m.discount(), 0.9);
    // centre cell, action "up" (1): 0.7 up, 0.075 to each other outcome
    let x = 8 * 16 + 8;
    let sa = m.row_of(x, 1).unwrap();
    let p_up: f64 = m
        .successors(sa)
        .filter(|&(y, _)| y == x - 16)
        .map(|s| s.1)
        .sum();
    let p_stay: f64 = m.successors(sa).filter(|&(y, _)| y == x).map(|s| s.1).sum();
    assert!((p_up - 0.7).abs() < 1e-12 && (p_stay - 0.075).abs() < 1e-12);
    assert_eq!(w.features.dim(), 4);
    let d = generate(16, FeatureKind::Discrete, 3);
    assert_eq!(d.features.dim(), 4 * 15);
    // rewards take the three specified values
    assert!(w.reward.iter().all(|r| [0.0, 5.0, -10.0].contains(r)));
    // the stored optimum is the true reward's, computed independently
    let (v_star, _) = common::brute_optimal(m, &w.reward);
    for (a, b) in v_star.iter().zip(&w.values) {
        assert!((a - b).abs() < 1e-8, "{a} vs {b}");
    }
    // EVD and misprediction of random learned rewards against an independent computation:
    // s·V*_true − s·V^π_true for π greedy under the learned reward
    let mut rng = Rng(17);
    for _ in 0..3 {
        let learned: Vec<f64> = (0..m.n_rows()).map(|_| rng.uniform() - 0.5).collect();
        let (_, pi) = common::brute_optimal(m, &learned);
        let v_pi = common::policy_value(m, &w.reward, &pi);
        let s = m.start();
        let evd: f64 = (0..m.n_states())
            .map(|x| s[x] * (v_star[x] - v_pi[x]))
            .sum();
        let q = |x: usize, sa: usize| {
            w.reward[sa] + 0.9 * m.successors(sa).map(|(y, p)| p * v_star[y]).sum::<f64>()
                - v_star[x]
        };
        let wrong = (0..m.n_states())
            .filter(|&x| pi[x].is_some_and(|sa| q(x, sa) < -1e-9 * (1.0 + v_star[x].abs())))
            .count() as f64
            / m.n_states() as f64;
        let (got_evd, got_mis) = w.score(&learned);
        assert!(evd > 0.0);
        assert!((got_evd - evd).abs() < 1e-7, "EVD {got_evd} vs {evd}");
        assert_eq!(got_mis, wrong);
    }
    // about 5% of cells hold objects
    let big = generate(64, FeatureKind::Continuous, 9);
    let frac = big.objects.len() as f64 / (64.0 * 64.0);
    assert!((0.03..0.07).contains(&frac), "{frac}");
}

#[test]
fn unrolled_example_holds_the_demonstration_flow() {
    let w = generate(12, FeatureKind::Continuous, 4);
    let demos = w.demos(5, 8, &mut Rng(2));
    let ex = w.unrolled_example(&demos, LossKind::State, 1.0, 8);
    let mass: f64 = ex.expert_visitation().iter().sum();
    let expect: f64 = (0..8).map(|t| 0.9f64.powi(t)).sum();
    assert!((mass - expect).abs() < 1e-12);
    // any policy's flow on the unrolled MDP has the same mass
    let p = ex.plan(&[1.0, -1.0, 0.5, 0.0], false).unwrap();
    let plan = mmp::plan::Planner::plan(
        &ex.planner(),
        ex.mdp(),
        &ex.reward(&[1.0, -1.0, 0.5, 0.0], false),
    )
    .unwrap();
    assert!((plan.visitation.iter().sum::<f64>() - expect).abs() < 1e-9);
    // the example's feature counts are Fᵀμ of that plan, summed here row by row
    let mut counts = [0.0; 4];
    for (row, m) in plan.visitation.iter().enumerate() {
        for (c, f) in counts.iter_mut().zip(ex.features().row(row)) {
            *c += m * f;
        }
    }
    for (a, b) in p.feature_counts.iter().zip(&counts) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
}

#[test]
fn bench_command_prints_a_table_and_writes_results() {
    let d = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mmp"))
        .args([
            "bench",
            "objectworld",
            "--size",
            "8",
            "--demos",
            "2,4",
            "--restarts",
            "2",
            "--iterations",
            "20",
            "--out",
        ])
        .arg(d.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    for l in ["mmp", "qp", "maxent", "learch", "projection"] {
        assert!(text.contains(l), "{l} missing from\n{text}");
    }
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.path().join("objectworld.json")).unwrap()).unwrap();
    let t = j["table"].as_array().unwrap();
    assert_eq!(t.len(), 2);
    // the command's table is the library's benchmark on the same settings, number for number
    // (EVD, transfer EVD, misprediction; seconds differ run to run)
    use mmp::objectworld::{BenchConfig, BenchLearner};
    let lib = BenchConfig {
        demos: vec![2, 4],
        restarts: 2,
        size: 8,
        features: FeatureKind::Continuous,
        // the command's default learners: all but learch-auto
        learners: BenchLearner::ALL
            .iter()
            .copied()
            .filter(|&l| l != BenchLearner::LearchAuto)
            .collect(),
        loss: LossKind::State,
        loss_scale: 1.0,
        lambda: 0.01,
        iterations: 20,
        seed: 1,
    }
    .run(&mut |_, _| true)
    .unwrap();
    for (ci, row) in t.iter().enumerate() {
        for (li, l) in lib.config.learners.iter().enumerate() {
            let cell = lib.cell(li, ci);
            let got = &row[l.name()];
            for (key, want) in [
                ("evd", cell.evd),
                ("transfer_evd", cell.transfer_evd),
                ("misprediction", cell.misprediction),
            ] {
                let v = got[key].as_f64().unwrap();
                assert!(
                    (v - want).abs() <= 1e-12 * want.abs().max(1.0),
                    "{l:?} {key}: {v} vs {want}"
                );
            }
            assert!(cell.evd >= -1e-9 && (0.0..=1.0).contains(&cell.misprediction));
        }
    }
    assert!(std::fs::read(d.path().join("objectworld.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
}

#[test]
fn learch_learns_positive_costs_that_beat_an_uninformed_policy() {
    let w = generate(16, FeatureKind::Continuous, 21);
    let demos = w.demos(32, 8, &mut Rng(5));
    let ex = w.unrolled_example(&demos, LossKind::State, 1.0, 8);
    let fit = mmp::learn::learch::LearchParams {
        iterations: 100,
        ..Default::default()
    }
    .fit_tabular_observed(std::slice::from_ref(&ex), &mut mmp::learn::Silent)
    .unwrap();
    let r = fit.model.tabular_reward(&w.features);
    assert!(
        r.iter().all(|v| v.is_finite() && *v < 0.0),
        "costs stay positive"
    );
    let (evd, _) = w.score(&r);
    let (evd0, _) = w.score(&vec![0.0; w.mdp.n_rows()]);
    assert!(evd < 0.5 * evd0, "LEARCH EVD {evd} vs uninformed {evd0}");
    // the hinge at the end is below the hinge at the start
    assert!(fit.history.last().unwrap() < &fit.history[0]);
}

#[test]
fn qp_and_subgradient_reach_the_same_optimum_on_objectworld() {
    use mmp::learn::subgradient::SubgradientParams;
    use mmp::learn::Silent;
    let w = generate(8, FeatureKind::Continuous, 2);
    let demos = w.demos(16, 8, &mut Rng(9));
    let ex = w.unrolled_example(&demos, LossKind::State, 1.0, 8);
    let free = mmp::learn::Bounds::free(4);
    let qp = mmp::learn::qp::QpParams {
        lambda: 0.1,
        ..Default::default()
    }
    .fit(std::slice::from_ref(&ex), &free)
    .unwrap();
    let sg = SubgradientParams {
        lambda: 0.1,
        iterations: 4000,
        tolerance: 0.0,
        ..Default::default()
    }
    .validate()
    .unwrap()
    .fit(std::slice::from_ref(&ex), &free, &mut Silent)
    .unwrap();
    let c_qp = mmp::learn::evaluate(std::slice::from_ref(&ex), &qp.weights, 0.1)
        .unwrap()
        .objective;
    assert!((qp.objective - c_qp).abs() < 1e-6 * (1.0 + c_qp.abs()));
    assert!(
        sg.best_objective >= c_qp - 1e-7 && sg.best_objective - c_qp < 2e-3 * (1.0 + c_qp),
        "subgradient {} vs QP {c_qp}",
        sg.best_objective
    );
}

#[test]
fn the_default_planner_needs_no_more_sweeps_than_value_iteration_on_the_unrolled_mdp() {
    // an 8-step unrolled MDP is acyclic: plain value iteration is exact after 9 sweeps, and
    // modified policy iteration must not add evaluation rounds on top (it once doubled the
    // learners' time here)
    let w = generate(8, FeatureKind::Continuous, 6);
    let ex = w.unrolled_example(&w.demos(4, 8, &mut Rng(1)), LossKind::State, 1.0, 8);
    let r = ex.reward(&[1.0, -2.0, 0.5, 0.3], true);
    let plain = mmp::plan::ValueIteration {
        evaluation_sweeps: 0,
        ..Default::default()
    };
    let (v0, _, s0) = plain.values(ex.mdp(), &r).unwrap();
    let (v1, _, s1) = mmp::plan::ValueIteration::default()
        .values(ex.mdp(), &r)
        .unwrap();
    assert!(s1 <= s0 + 1, "default {s1} sweeps vs plain {s0}");
    assert!(s0 <= 10, "{s0}");
    for (a, b) in v0.iter().zip(&v1) {
        assert!((a - b).abs() < 1e-9);
    }
}
