//! The learning curves of DAgger and coactive runs (feature `plots`).

use super::*;
#[cfg(feature = "plots")]
use crate::render::{
    figure::{LegendPosition, RenderError, Series},
    Canvas, SERIES_COLOURS,
};

/// A 960×540 learning curve with plain x ticks.
#[cfg(feature = "plots")]
fn curve(
    title: &str,
    (x_label, y_label): (&str, &str),
    series: Vec<Series<'_>>,
    note: &str,
    legend_at: LegendPosition,
) -> Result<Canvas, RenderError> {
    crate::render::figure::LineChart {
        title,
        x_label,
        y_label,
        series,
        notes: vec![note.into()],
        width: 960,
        height: 540,
        legend_at,
        x_ticks: crate::render::figure::TickLabels::Plain,
    }
    .render()
}

/// DAgger's learning curve: held-out mean cost ratio against expert-labelled paths, with
/// the batch baseline when it was computed.
#[cfg(feature = "plots")]
pub fn dagger_chart(rounds: &[DaggerRound]) -> Result<Canvas, RenderError> {
    let dagger: Vec<(f64, f64)> = rounds
        .iter()
        .filter_map(|r| r.held_out.map(|h| (r.expert_paths as f64, h)))
        .collect();
    let batch: Vec<(f64, f64)> = rounds
        .iter()
        .filter_map(|r| r.batch_held_out.map(|h| (r.expert_paths as f64, h)))
        .collect();
    let mut series = vec![Series::new(
        "DAgger (expert labels on the learner's own plans)",
        SERIES_COLOURS[0],
        &dagger,
        false,
    )];
    if !batch.is_empty() {
        series.push(Series::new(
            "batch (expert paths for random queries)",
            SERIES_COLOURS[2],
            &batch,
            true,
        ));
    }
    curve(
        "DAgger: held-out cost ratio against expert-labelled paths",
        ("expert-labelled paths", "held-out mean cost ratio (1 = optimal)"),
        series,
        "Cost ratio = true cost of the planned path / true cost of the expert's, on held-out maps; lower is better.",
        // the curves fall toward 1 as labels accumulate: the upper right stays clear
        LegendPosition::UpperRight,
    )
}

/// Coactive learning's average regret against rounds, with the C/√T reference through the
/// first round.
#[cfg(feature = "plots")]
pub fn coactive_chart(rounds: &[CoactiveRound]) -> Result<Canvas, RenderError> {
    let avg: Vec<(f64, f64)> = rounds
        .iter()
        .map(|r| (r.round as f64, r.average_regret))
        .collect();
    let c = rounds.first().map_or(0.0, |r| r.average_regret);
    let reference: Vec<(f64, f64)> = rounds
        .iter()
        .map(|r| (r.round as f64, c / (r.round as f64).sqrt()))
        .collect();
    curve(
        "Coactive learning: average regret against rounds",
        ("rounds T", "average regret (true cost of proposal / optimal − 1)"),
        vec![
            Series::new("preference perceptron", SERIES_COLOURS[0], &avg, false),
            Series::new(
                "C/√T reference (through round 1)",
                SERIES_COLOURS[2],
                &reference,
                true,
            ),
        ],
        "Each round the simulated user replaces a window of the proposed path by its true-cost optimal sub-path.",
        LegendPosition::UpperRight,
    )
}
