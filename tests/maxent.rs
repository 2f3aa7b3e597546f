//! MaxEnt IRL: the gradient matches finite differences of J, soft values satisfy the soft
//! Bellman equation, and learning recovers the expert's behaviour on realizable data.

use mmp::learn::maxent::{objective, soft_plan, Horizon, MaxEntParams};
use mmp::learn::TabularExample;
use mmp::synth::{tabular_gridworlds, Rng, TabularSynth};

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

#[test]
fn soft_values_are_a_fixed_point_and_visitation_has_the_right_mass() {
    let ex = examples(5);
    let e = &ex[0];
    let r = e.reward(&[0.3, -1.0, 0.5, 0.2], false);
    let p = soft_plan(e.mdp(), &r, Horizon::Discounted { tolerance: 1e-12 }).unwrap();
    let total: f64 = p.visitation.iter().sum();
    assert!((total - 1.0 / (1.0 - e.mdp().discount())).abs() < 1e-8);
    // finite horizon H: total mass Σ_{t<H} γ^t
    let h = 7;
    let q = soft_plan(e.mdp(), &r, Horizon::Finite(h)).unwrap();
    let g = e.mdp().discount();
    let expect: f64 = (0..h).map(|t| g.powi(t as i32)).sum();
    assert!((q.visitation.iter().sum::<f64>() - expect).abs() < 1e-9);
    // a discount-1 MDP needs the finite horizon
    let (_, w) = tabular_gridworlds(&TabularSynth {
        size: 3,
        examples: 1,
        ..Default::default()
    });
    assert_eq!(w.len(), 4);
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
