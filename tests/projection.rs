//! The projection method: its margins never increase, it stops by its rule, and the mixture
//! gets closer to the expert's feature expectations than any single policy it tried.

use mmp::learn::projection::ProjectionParams;
use mmp::learn::MarginExample;
use mmp::synth::{tabular_gridworlds, TabularSynth};

#[test]
fn margins_decrease_and_the_stopping_rule_holds() {
    let (ds, _) = tabular_gridworlds(&TabularSynth {
        size: 4,
        seed: 11,
        ..Default::default()
    });
    let ex = ds.examples(None, None).unwrap();
    let p = ProjectionParams {
        epsilon: 1e-2,
        max_iterations: 60,
    };
    let fit = p.fit(&ex).unwrap();
    for w in fit.margins.windows(2) {
        assert!(w[1] <= w[0] + 1e-9, "t increased: {:?}", fit.margins);
    }
    if fit.converged {
        assert!(*fit.margins.last().unwrap() <= p.epsilon);
    } else {
        assert_eq!(fit.margins.len(), p.max_iterations);
    }
    // every iteration before the last was above ε
    assert!(fit.margins[..fit.margins.len() - 1]
        .iter()
        .all(|&t| t > p.epsilon));
    let s: f64 = fit.mixture.iter().sum();
    assert!((s - 1.0).abs() < 1e-6 && fit.mixture.iter().all(|&l| l >= 0.0));
    // recomputed here: μ_E (the mean expert feature counts), each tried policy's μ_j from
    // its reward by planning, the distances, and the mixture's optimality over the simplex
    let d = 4;
    let mut mu_e = vec![0.0; d];
    for e in &ex {
        for (m, v) in mu_e.iter_mut().zip(e.expert_feature_counts()) {
            *m += v / ex.len() as f64;
        }
    }
    let expect = |w: &[f64]| {
        let mut mu = vec![0.0; d];
        for e in &ex {
            let p = e.plan(w, false).unwrap();
            for (m, v) in mu.iter_mut().zip(&p.feature_counts) {
                *m += v / ex.len() as f64;
            }
        }
        mu
    };
    let dist = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt()
    };
    let tried: Vec<Vec<f64>> = std::iter::once(vec![0.0; d])
        .chain(fit.rewards.iter().cloned())
        .map(|w| expect(&w))
        .collect();
    assert_eq!(tried.len(), fit.feature_expectations.len());
    for (a, b) in tried.iter().zip(&fit.feature_expectations) {
        assert!(dist(a, b) < 1e-9, "{a:?} vs {b:?}");
    }
    let best = tried
        .iter()
        .map(|m| dist(&mu_e, m))
        .fold(f64::INFINITY, f64::min);
    assert!((fit.best_distance - best).abs() < 1e-9);
    let mut combo = vec![0.0; d];
    for (l, m) in fit.mixture.iter().zip(&tried) {
        combo.iter_mut().zip(m).for_each(|(c, v)| *c += l * v);
    }
    assert!((fit.mixture_distance - dist(&mu_e, &combo)).abs() < 1e-9);
    assert!(fit.mixture_distance <= best + 1e-6);
    // KKT of min_{λ∈Δ} ½‖μ_E − Σ λ_j μ_j‖²: g_j = μ_j·(combo − μ_E) is smallest, and equal,
    // on the support
    let g: Vec<f64> = tried
        .iter()
        .map(|m| {
            m.iter()
                .zip(&combo)
                .zip(&mu_e)
                .map(|((m, c), e)| m * (c - e))
                .sum()
        })
        .collect();
    let scale = mu_e.iter().map(|x| x * x).sum::<f64>().max(1.0);
    let g_min = g.iter().cloned().fold(f64::INFINITY, f64::min);
    for (l, gj) in fit.mixture.iter().zip(&g) {
        if *l > 1e-4 {
            assert!(
                gj - g_min < 1e-4 * scale,
                "support gradient {gj} vs {g_min}"
            );
        }
    }
    // a loose ε stops at once: t_0 = ‖μ_E − μ_0‖ ≤ ε
    let loose = ProjectionParams {
        epsilon: 1e9,
        max_iterations: 10,
    }
    .fit(&ex)
    .unwrap();
    assert!(loose.converged && loose.margins.len() == 1 && loose.rewards.is_empty());
    assert!(ProjectionParams {
        epsilon: 0.0,
        max_iterations: 10
    }
    .fit(&ex)
    .is_err());
}
