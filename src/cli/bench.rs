//! `mmp bench objectworld`: EVD against the number of demonstrations for every learner.

use anyhow::{Context, Result};
use mmp::objectworld::{mean_std, BenchConfig, BenchScore};
use mmp::render::figure::{LineChart, Series};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Subcommand, Debug, Clone)]
pub enum BenchCommand {
    /// The objectworld benchmark (Levine et al. 2011): expected value difference (EVD) and
    /// misprediction rate against the number of 8-step demonstrations, on the training world
    /// and on freshly generated transfer worlds, for each learner, with time per fit. Learners
    /// train on the 8-step time-unrolled MDP (so the demonstrations' flow is feasible) and
    /// are scored with the infinite-horizon optimal policy of the learned reward.
    Objectworld {
        /// Comma-separated numbers of demonstrations.
        #[arg(long, default_value = "4,8,16,32,64,128")]
        demos: String,
        /// Worlds per setting (mean and standard deviation are reported).
        #[arg(long, default_value_t = 8)]
        restarts: usize,
        /// Grid side.
        #[arg(long, default_value_t = 32)]
        size: usize,
        /// continuous or discrete features.
        #[arg(long, default_value = "continuous")]
        features: String,
        /// Comma-separated learners: mmp (subgradient, --loss), qp (the same MMP problem solved
        /// exactly by Clarabel), maxent, learch (regression trees, exponentiated costs),
        /// projection.
        #[arg(long, default_value = "mmp,qp,maxent,learch,projection")]
        learners: String,
        /// MMP loss: state (default) or action. (With the action loss the max-margin optimum
        /// on this protocol is w ≈ 0, whose policy is arbitrary: EVD ≈ 37, as the reference's
        /// ≈ 38.)
        #[arg(long, default_value = "state")]
        loss: String,
        /// MMP loss scale ℓ.
        #[arg(long, default_value_t = 1.0)]
        loss_scale: f64,
        /// Regularisation λ for mmp and maxent.
        #[arg(long, default_value_t = 0.01)]
        lambda: f64,
        /// Iterations for mmp (subgradient), maxent (L-BFGS) and learch (trees).
        #[arg(long, default_value_t = 200)]
        iterations: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Folder for objectworld.json and objectworld.png.
        #[arg(long, default_value = "mmp-bench")]
        out: PathBuf,
    },
}

pub fn run(cmd: &BenchCommand) -> Result<()> {
    let BenchCommand::Objectworld {
        demos,
        restarts,
        size,
        features,
        learners,
        loss,
        loss_scale,
        lambda,
        iterations,
        seed,
        out,
    } = cmd;
    let counts: Vec<usize> = demos
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<usize>()
                .with_context(|| format!("--demos: {s:?} is not a number"))
        })
        .collect::<Result<_>>()?;
    let names: Vec<String> = learners.split(',').map(|s| s.trim().to_string()).collect();
    let config = BenchConfig {
        demos: counts.clone(),
        restarts: *restarts,
        size: *size,
        features: features
            .parse()
            .map_err(|e| anyhow::anyhow!("--features: {e}"))?,
        learners: names
            .iter()
            .map(|n| n.parse().map_err(|e| anyhow::anyhow!("--learners: {e}")))
            .collect::<Result<_>>()?,
        loss: loss.parse().map_err(|e| anyhow::anyhow!("--loss: {e}"))?,
        loss_scale: *loss_scale,
        lambda: *lambda,
        iterations: *iterations,
        seed: *seed,
    };
    config.check()?;
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let t0 = Instant::now();
    let results = config.run(&mut |r, c| {
        if c + 1 == counts.len() {
            eprintln!(
                "[{:6.1} s] restart {}/{} done",
                t0.elapsed().as_secs_f64(),
                r + 1,
                restarts
            );
        }
        !crate::cli::interrupted()
    })?;
    let column = |li: usize, ci: usize, f: fn(&BenchScore) -> f64| {
        mean_std(&results[li][ci].iter().map(f).collect::<Vec<_>>())
    };
    // table
    println!(
        "objectworld {size}×{size}, {} features, {restarts} restarts, 8-step demonstrations; EVD mean ± std (transfer EVD), misprediction, seconds per fit",
        features
    );
    print!("{:>6}", "demos");
    for n in &names {
        print!(" | {:^44}", n);
    }
    println!();
    let mut table = Vec::new();
    for (ci, &k) in counts.iter().enumerate() {
        print!("{k:>6}");
        let mut row = json!({"demos": k});
        for (li, n) in names.iter().enumerate() {
            let (e, es) = column(li, ci, |x| x.evd);
            let (te, _) = column(li, ci, |x| x.transfer_evd);
            let (mi, _) = column(li, ci, |x| x.misprediction);
            let (s, _) = column(li, ci, |x| x.seconds);
            print!(
                " | {:>7.2} ± {:>5.2} ({:>7.2}) {:>5.1}% {:>7.3}s",
                e,
                es,
                te,
                100.0 * mi,
                s
            );
            row[n] = json!({"evd": e, "evd_std": es, "transfer_evd": te, "misprediction": mi, "seconds": s});
        }
        println!();
        table.push(row);
    }
    let colours = [
        [30, 90, 200],
        [120, 40, 160],
        [220, 60, 40],
        [230, 150, 20],
        [40, 160, 60],
    ];
    let pts: Vec<Vec<(f64, f64)>> = (0..names.len())
        .map(|li| {
            counts
                .iter()
                .enumerate()
                .map(|(ci, &k)| ((k as f64).log2(), column(li, ci, |x| x.evd).0))
                .collect()
        })
        .collect();
    let series: Vec<Series> = names
        .iter()
        .enumerate()
        .map(|(li, n)| Series {
            label: n.as_str(),
            color: colours[li % colours.len()],
            points: &pts[li],
            dashed: false,
        })
        .collect();
    let img = LineChart {
        title: "objectworld: expected value difference against demonstrations",
        x_label: "demonstrations (log scale)",
        y_label: "EVD (value of the optimal policy − of the learned one)",
        series,
        notes: vec![format!(
            "Mean over {restarts} restart{} on a {size}×{size} objectworld; lower is better, 0 = \
             as good as the true reward.",
            if *restarts == 1 { "" } else { "s" }
        )],
        width: 960,
        height: 540,
        legend_at: mmp::render::figure::LegendPosition::UpperRight,
        x_ticks: mmp::render::figure::TickLabels::PowersOfTwo,
    }
    .render()?;
    let png = out.join("objectworld.png");
    mmp::io::png::write_png(&png, &img)?;
    let js = out.join("objectworld.json");
    mmp::io::write_json(
        &js,
        &json!({"size": size, "features": features, "restarts": restarts, "lambda": lambda, "iterations": iterations, "table": table}),
    )?;
    println!(
        "wrote {} and {} ({:.1} s)",
        js.display(),
        png.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
