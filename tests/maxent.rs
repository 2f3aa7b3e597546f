//! MaxEnt IRL: the gradient matches finite differences of J, soft values satisfy the soft
//! Bellman equation, and learning recovers the expert's behaviour on realizable data.

mod common;

use mmp::learn::maxent::{objective, soft_plan, Horizon, MaxEntParams};
use mmp::learn::TabularExample;
use mmp::rng::Rng;
use mmp::synth::{tabular_gridworlds, TabularSynth};

fn examples(seed: u64) -> Vec<TabularExample> {
    let (ds, _) = tabular_gridworlds(&TabularSynth {
        seed,
        size: 4,
        ..Default::default()
    });
    ds.examples(None, None).unwrap()
}

#[test]
fn gradient_matches_finite_differences() {
    let ex = examples(3);
    let mut rng = Rng(1);
    for horizon in [
        Horizon::Discounted { tolerance: 1e-13 },
        Horizon::Finite(15),
    ] {
        for _ in 0..3 {
            let w: Vec<f64> = (0..4).map(|_| rng.normal()).collect();
            let (_, g) = objective(&ex, &w, 0.1, horizon).unwrap();
            for j in 0..w.len() {
                let h = 1e-5;
                let (mut a, mut b) = (w.clone(), w.clone());
                a[j] += h;
                b[j] -= h;
                let fd = (objective(&ex, &a, 0.1, horizon).unwrap().0
                    - objective(&ex, &b, 0.1, horizon).unwrap().0)
                    / (2.0 * h);
                assert!(
                    (fd - g[j]).abs() < 1e-5 * (1.0 + fd.abs()),
                    "{horizon:?} coordinate {j}: fd {fd} vs {}",
                    g[j]
                );
            }
        }
    }
}

/// The soft value is the fixed point V(x) = log Σ_a exp(r(x,a) + γ Σ p(x'|x,a) V(x')),
/// computed here independently; the visitation is the soft policy's π(a|x) = exp(Q − V)
/// flow, Σ_a μ(x,a) = s(x) + γ Σ p μ, with total mass 1/(1−γ) (Σ_{t<H} γ^t finite).
#[test]
fn soft_values_are_a_fixed_point_and_visitation_has_the_right_mass() {
    let ex = examples(5);
    let e = &ex[0];
    let mdp = e.mdp();
    let r = e.reward(&[0.3, -1.0, 0.5, 0.2], false);
    let p = soft_plan(mdp, &r, Horizon::Discounted { tolerance: 1e-12 }).unwrap();
    let g = mdp.discount();
    let n = mdp.n_states();
    let q =
        |v: &[f64], sa: usize| r[sa] + g * mdp.successors(sa).map(|(y, p)| p * v[y]).sum::<f64>();
    let v = common::fixed_point(n, 1e-14, |v| {
        (0..n)
            .map(|x| {
                if mdp.is_terminal(x) {
                    return 0.0;
                }
                let qs: Vec<f64> = mdp.rows(x).map(|sa| q(v, sa)).collect();
                let m = qs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                m + qs.iter().map(|q| (q - m).exp()).sum::<f64>().ln()
            })
            .collect()
    });
    let sv: f64 = mdp.start().iter().zip(&v).map(|(s, v)| s * v).sum();
    assert!((p.value - sv).abs() < 1e-10, "{} vs {sv}", p.value);
    // μ is the soft policy's flow
    let mut inflow: Vec<f64> = mdp.start().to_vec();
    for sa in 0..mdp.n_rows() {
        for (y, pr) in mdp.successors(sa) {
            inflow[y] += g * pr * p.visitation[sa];
        }
    }
    for x in (0..n).filter(|&x| !mdp.is_terminal(x)) {
        for sa in mdp.rows(x) {
            let pi = (q(&v, sa) - v[x]).exp();
            assert!(
                (p.visitation[sa] - pi * inflow[x]).abs() < 1e-8,
                "state {x} row {sa}: μ {} vs π·inflow {}",
                p.visitation[sa],
                pi * inflow[x]
            );
        }
    }
    let total: f64 = p.visitation.iter().sum();
    assert!((total - 1.0 / (1.0 - g)).abs() < 1e-8);
    // finite horizon H: total mass Σ_{t<H} γ^t
    let h = 7;
    let q = soft_plan(mdp, &r, Horizon::Finite(h)).unwrap();
    let expect: f64 = (0..h).map(|t| g.powi(t as i32)).sum();
    assert!((q.visitation.iter().sum::<f64>() - expect).abs() < 1e-9);
}

#[test]
fn maxent_learns_a_reward_whose_policy_matches_the_demonstrations() {
    let ex = examples(7);
    let fit = MaxEntParams {
        lambda: 0.01,
        iterations: 200,
        ..Default::default()
    }
    .fit(&ex)
    .unwrap();
    assert!(fit.gradient_norm < 1e-4, "gradient {}", fit.gradient_norm);
    // at the optimum the expected features match the expert's (up to λ w)
    let (_, g) = objective(
        &ex,
        &fit.weights,
        0.01,
        Horizon::Discounted { tolerance: 1e-10 },
    )
    .unwrap();
    assert!(g.iter().all(|x| x.abs() < 1e-4));
    let (ds, _) = tabular_gridworlds(&TabularSynth {
        seed: 7,
        size: 4,
        ..Default::default()
    });
    let mut agree = 0.0;
    for (e, r) in ex.iter().zip(&ds.examples) {
        agree += e.policy_gap(&fit.weights, &r.demos).unwrap().agreement;
    }
    agree /= ex.len() as f64;
    assert!(
        agree > 0.8,
        "demonstrated actions optimal under the MaxEnt reward: {agree}"
    );
}
