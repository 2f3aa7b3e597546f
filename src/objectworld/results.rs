//! The benchmark's results: per-cell summaries (mean ± standard deviation over restarts), the
//! printed table, the JSON record and the EVD chart.

use super::{mean_std, BenchConfig, BenchScore};
use serde_json::json;
use std::fmt::Write as _;

/// Every score of a run: `scores[learner][count][restart]`, with the configuration that
/// produced them.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchResults {
    /// The configuration of the run.
    pub config: BenchConfig,
    /// `scores[learner][count][restart]`.
    pub scores: Vec<Vec<Vec<BenchScore>>>,
}

/// One learner at one number of demonstrations, summarised over the restarts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchCell {
    /// Mean and (population) standard deviation of the EVD on the training worlds.
    pub evd: f64,
    /// Its standard deviation.
    pub evd_std: f64,
    /// Mean EVD on the transfer worlds.
    pub transfer_evd: f64,
    /// Mean fraction of mispredicted states.
    pub misprediction: f64,
    /// Mean seconds per fit.
    pub seconds: f64,
}

impl BenchResults {
    /// The summary of learner `li` at demonstration count index `ci`.
    pub fn cell(&self, li: usize, ci: usize) -> BenchCell {
        let scores = &self.scores[li][ci];
        let column =
            |f: fn(&BenchScore) -> f64| mean_std(&scores.iter().map(f).collect::<Vec<_>>());
        let (evd, evd_std) = column(|x| x.evd);
        BenchCell {
            evd,
            evd_std,
            transfer_evd: column(|x| x.transfer_evd).0,
            misprediction: column(|x| x.misprediction).0,
            seconds: column(|x| x.seconds).0,
        }
    }

    /// The table as printed by `mmp bench objectworld`: one row per demonstration count, one
    /// column per learner with EVD mean ± std (transfer EVD), misprediction and seconds per fit.
    pub fn text(&self) -> String {
        let c = &self.config;
        let mut out = format!(
            "objectworld {0}×{0}, {1} features, {2} restarts, 8-step demonstrations; EVD mean ± std (transfer EVD), misprediction, seconds per fit\n{3:>6}",
            c.size,
            c.features.name(),
            c.restarts,
            "demos"
        );
        for l in &c.learners {
            let _ = write!(out, " | {:^44}", l.name());
        }
        out.push('\n');
        for (ci, &k) in c.demos.iter().enumerate() {
            let _ = write!(out, "{k:>6}");
            for li in 0..c.learners.len() {
                let b = self.cell(li, ci);
                let _ = write!(
                    out,
                    " | {:>7.2} ± {:>5.2} ({:>7.2}) {:>5.1}% {:>7.3}s",
                    b.evd,
                    b.evd_std,
                    b.transfer_evd,
                    100.0 * b.misprediction,
                    b.seconds
                );
            }
            out.push('\n');
        }
        out
    }

    /// The record written to `objectworld.json`: the settings and one row per demonstration
    /// count with each learner's summary.
    pub fn json(&self) -> serde_json::Value {
        let c = &self.config;
        let table: Vec<serde_json::Value> = c
            .demos
            .iter()
            .enumerate()
            .map(|(ci, &k)| {
                let mut row = json!({ "demos": k });
                for (li, l) in c.learners.iter().enumerate() {
                    let b = self.cell(li, ci);
                    row[l.name()] = json!({"evd": b.evd, "evd_std": b.evd_std,
                        "transfer_evd": b.transfer_evd, "misprediction": b.misprediction,
                        "seconds": b.seconds});
                }
                row
            })
            .collect();
        json!({"size": c.size, "features": c.features.name(), "restarts": c.restarts,
            "lambda": c.lambda, "iterations": c.iterations, "table": table})
    }

    /// Mean EVD against the number of demonstrations (log₂ axis), one line per learner.
    #[cfg(feature = "plots")]
    pub fn chart(&self) -> Result<crate::render::Canvas, crate::render::figure::RenderError> {
        use crate::render::figure::{LegendPosition, LineChart, Series, TickLabels};
        use crate::render::SERIES_COLOURS as COLOURS;
        let c = &self.config;
        let points: Vec<Vec<(f64, f64)>> = (0..c.learners.len())
            .map(|li| {
                c.demos
                    .iter()
                    .enumerate()
                    .map(|(ci, &k)| ((k as f64).log2(), self.cell(li, ci).evd))
                    .collect()
            })
            .collect();
        let series = c
            .learners
            .iter()
            .zip(&points)
            .enumerate()
            .map(|(li, (l, pts))| Series::new(l.name(), COLOURS[li % COLOURS.len()], pts, false))
            .collect();
        LineChart {
            title: "objectworld: expected value difference against demonstrations",
            x_label: "demonstrations (log scale)",
            y_label: "EVD (value of the optimal policy − of the learned one)",
            series,
            notes: vec![format!(
                "Mean over {} restart{} on a {2}×{2} objectworld; lower is better, 0 = as good \
                 as the true reward.",
                c.restarts,
                if c.restarts == 1 { "" } else { "s" },
                c.size
            )],
            width: 960,
            height: 540,
            legend_at: LegendPosition::UpperRight,
            x_ticks: TickLabels::PowersOfTwo,
        }
        .render()
    }
}
