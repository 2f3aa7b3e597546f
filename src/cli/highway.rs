//! `mmp highway`: learn a good and a bad driver from demonstrations and drive with each.

use anyhow::Result;
use mmp::highway::{Driver, Highway, FEATURES};
use mmp::learn::qp::QpParams;
use mmp::learn::Bounds;

#[derive(clap::Args, Debug, Clone)]
pub struct HighwayArgs {
    /// Rows in the repeating traffic pattern.
    #[arg(long, default_value_t = 20)]
    pub period: usize,
    /// Probability that a lane change fails.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.1)]
    pub slip: f64,
    /// Demonstrations per driver.
    #[arg(long, default_value_t = 8)]
    pub demos: usize,
    /// Steps per demonstration.
    #[arg(long, default_value_t = 60)]
    pub demo_len: usize,
    /// Steps of driving to render.
    #[arg(long, default_value_t = 16)]
    pub steps: usize,
    /// Regularisation λ of the MMP QP.
    #[arg(long, default_value_t = 0.01)]
    pub lambda: f64,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Relative distance of the learned policy's feature expectations to the expert's.
pub fn feature_gap(learned: &[f64], expert: &[f64]) -> f64 {
    let d: f64 = learned
        .iter()
        .zip(expert)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    d / expert.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-12)
}

pub fn run(a: &HighwayArgs) -> Result<()> {
    // the road checks --period and --slip; errors name the option and its value
    let road = Highway::new(a.period, a.slip, a.seed).map_err(|e| anyhow::anyhow!("--{e}"))?;
    anyhow::ensure!(
        a.demos >= 1 && a.demo_len >= 1,
        "--demos {} and --demo-len {}: both must be ≥ 1",
        a.demos,
        a.demo_len
    );
    let mut renders = Vec::new();
    println!("highway: 3 lanes + 2 shoulders, traffic period {}, slip {}, {} demonstrations × {} steps per driver; MMP (QP, λ {})", a.period, a.slip, a.demos, a.demo_len, a.lambda);
    println!(
        "{:>8} {:>12} {}",
        "driver",
        "feature gap",
        FEATURES
            .iter()
            .map(|f| format!("{f:>11}"))
            .collect::<String>()
    );
    for driver in [Driver::Good, Driver::Bad] {
        let demos = road.demos(driver, a.demos, a.demo_len, a.seed ^ 77);
        let ex = road.example(&demos);
        let fit = QpParams {
            lambda: a.lambda,
            ..Default::default()
        }
        .fit(std::slice::from_ref(&ex), &Bounds::free(FEATURES.len()))?;
        let (policy, mu_learned) = road.drive(&fit.weights);
        let (_, mu_expert) = road.drive(&driver.weights());
        let gap = feature_gap(&mu_learned, &mu_expert);
        let row = |label: String, gap: String, values: &[f64]| {
            let cells: String = values.iter().map(|v| format!("{v:>11.3}")).collect();
            println!("{label:>8} {gap:>12} {cells}");
        };
        row(format!("{} exp", driver.name()), String::new(), &mu_expert);
        row(
            format!("{} mmp", driver.name()),
            format!("{gap:.4}"),
            &mu_learned,
        );
        row("weights".into(), String::new(), &fit.weights);
        renders.push((driver, road.render(&policy, a.steps, a.seed)));
    }
    println!(
        "\n{} steps under each learned reward (A ego, # slower car, X collision, : shoulder):",
        a.steps
    );
    println!("{:<12}   {:<12}", "good driver", "bad driver");
    let (g, b) = (&renders[0].1, &renders[1].1);
    for (l, r) in g.lines().zip(b.lines()) {
        println!("{l:<12}   {r:<12}");
    }
    Ok(())
}
