//! The projection method: its margins never increase, it stops by its rule, and the mixture
//! gets closer to the expert's feature expectations than any single policy it tried.

use mmp::learn::projection::ProjectionParams;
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
    assert!(fit.mixture_distance <= fit.best_distance + 1e-6);
    assert!(fit.mixture_distance <= fit.margins[0]);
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
