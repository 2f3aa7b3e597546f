//! Learn a reward for stochastic MDPs from demonstrations, with λ chosen by
//! cross-validation, and check the demonstrated actions against it.
//!
//! `cargo run --release --example train_tabular`

use mmp::learn::{Control, IterationRecord};
use mmp::train::{read_dataset, train, SelectConfig, TrainConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let data = read_dataset("examples/tabular.json".as_ref())?;
    let config = TrainConfig {
        select: Some(SelectConfig::default()),
        ..Default::default()
    };
    // an observer sees every iteration and could stop the run by returning Control::Stop
    let mut last_gap = f64::NAN;
    let mut observer = |r: &IterationRecord| {
        last_gap = r.gap;
        Control::Continue
    };
    let trained = train(&data, &config, &mut observer)?;
    let selection = trained.selection.as_ref().expect("selection was asked for");
    for t in &selection.trials {
        println!("λ {:>8}: validation score {:.4}", t.lambda, t.score);
    }
    let m = &trained.model;
    println!(
        "chosen λ {}: objective {:.6}, certified gap {last_gap:.1e} after {} iterations",
        m.lambda, m.objective, m.iterations
    );
    println!("reward weights {:?}", m.weights());
    for (i, g) in m.training.expert_policy_gap.iter().flatten().enumerate() {
        println!(
            "example {i}: {:.1}% of the demonstrated actions are optimal under the learned reward",
            100.0 * g.agreement
        );
    }
    Ok(())
}
