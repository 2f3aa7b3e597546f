//! DAgger with the simulated expert (see the module above).

use super::*;
use crate::data::GridDataset;
use crate::learn::{Control, Silent};
use crate::model::Model;
use crate::plan::GridSearch;
use crate::train::{Dataset, TrainConfig, TrainError};
use serde_json::json;

/// Settings of [`dagger`].
#[derive(Debug, Clone, PartialEq)]
pub struct DaggerConfig {
    /// Rounds after the first fit on the expert's paths for the original queries.
    pub rounds: usize,
    /// Ask the expert from every `every`-th cell of the learner's plan.
    pub every: usize,
    /// The learner retrained each round (bundle by default). Every round uses one λ: the
    /// learner's, or [`crate::train::DEFAULT_LAMBDA`] when it gives none (an automatic
    /// choice would not apply to the warm-started rounds).
    pub train: TrainConfig,
    /// Compute the batch baseline: the same learner on as many expert paths for random
    /// queries (the original queries first), one fit per round.
    pub baseline: bool,
    /// Seed of the baseline's random queries.
    pub seed: u64,
}

impl Default for DaggerConfig {
    fn default() -> Self {
        DaggerConfig {
            rounds: 5,
            every: 8,
            train: TrainConfig::default(),
            baseline: true,
            seed: 1,
        }
    }
}

/// One round of [`dagger`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DaggerRound {
    /// 0: the first fit, on the original queries.
    pub round: usize,
    /// Expert-labelled paths in the aggregate so far.
    pub expert_paths: usize,
    /// Held-out mean cost ratio of this round's model (with a test set).
    pub held_out: Option<f64>,
    /// The batch baseline's held-out ratio with as many expert paths.
    pub batch_held_out: Option<f64>,
}

/// The outcome of [`dagger`].
pub type DaggerOutcome = Outcome<DaggerRound>;
impl DaggerOutcome {
    /// The rounds as a table: round, expert paths, held-out ratio, batch ratio.
    pub fn table(&self) -> String {
        let f = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.4}"));
        let mut out = String::from("round  expert paths  held-out ratio  batch ratio\n");
        for r in &self.rounds {
            out += &format!(
                "{:>5}  {:>12}  {:>14}  {:>11}\n",
                r.round,
                r.expert_paths,
                f(r.held_out),
                f(r.batch_held_out)
            );
        }
        out
    }
}

fn fit(ds: GridDataset, c: &TrainConfig) -> Result<Model, InteractiveError> {
    Ok(crate::train::train(&Dataset::Grid(ds), c, &mut Silent)?.model)
}

/// DAgger with the simulated expert on the training queries of `ds`, scored on `test`
/// when given; `progress` sees every round and stops the run by returning `Stop`.
pub fn dagger(
    ds: &GridDataset,
    test: Option<&GridDataset>,
    c: &DaggerConfig,
    progress: &mut dyn FnMut(&DaggerRound) -> Control,
) -> Result<DaggerOutcome, InteractiveError> {
    if c.every == 0 {
        return Err(setting("every", 0, "must be at least 1"));
    }
    if c.train.select.is_some() || c.train.latent_rounds.is_some() {
        return Err(setting(
            "select",
            "",
            "does not apply to interactive learning",
        ));
    }
    // one λ for every round (`with_lambda` leaves a learner without λ as it is)
    let mut c = c.clone();
    if c.train.learner.lambda().is_none() {
        c.train.learner = c.train.learner.with_lambda(crate::train::DEFAULT_LAMBDA);
    }
    let c = &c;
    let expert = Expert::new(ds)?;
    if let Some(t) = test {
        Expert::new(t)?;
    }
    let qs = queries(ds);
    if qs.is_empty() {
        return Err(TrainError::Learn(crate::learn::LearnError::NoExamples).into());
    }
    let mut ws = GridSearch::default();
    let mut aggregate = Vec::new();
    for q in &qs {
        aggregate.push((q.map, expert.path(q.map, q.start, q.goal, &mut ws)?.cells));
    }
    // the batch baseline's expert paths: the original queries', then random queries'
    let mut batch = aggregate.clone();
    let mut rounds = Vec::new();
    let mut model;
    let mut round = 0;
    let warm = c.train.learner.resumable();
    let mut start: Option<Vec<f64>> = None;
    loop {
        // retrain on the aggregate, warm-started at the previous round's weights
        let config = TrainConfig {
            learner: c.train.learner.with_start(start.clone()),
            ..c.train.clone()
        };
        model = fit(with_paths(ds, &aggregate), &config)?;
        if warm {
            start = Some(model.theta());
        }
        let score = |m: &Model| test.map(|t| held_out_ratio(m, t)).transpose();
        let batch_held_out = if c.baseline && test.is_some() {
            // random_queries(n) is a prefix of random_queries(m) for n < m
            let extra = random_queries(ds, aggregate.len() - qs.len(), c.seed);
            for q in &extra[batch.len() - qs.len()..] {
                batch.push((q.map, expert.path(q.map, q.start, q.goal, &mut ws)?.cells));
            }
            score(&fit(with_paths(ds, &batch), &c.train)?)?
        } else {
            None
        };
        let r = DaggerRound {
            round,
            expert_paths: aggregate.len(),
            held_out: score(&model)?,
            batch_held_out,
        };
        let stop = progress(&r) == Control::Stop;
        rounds.push(r);
        if stop || round == c.rounds {
            model.algorithm = crate::model::Origin::Dagger(c.train.algorithm());
            model.training.dagger = Some(json!({"rounds": rounds, "every": c.every}));
            return Ok(DaggerOutcome {
                model,
                interrupted: stop && round < c.rounds,
                rounds,
            });
        }
        // the learner's own plans, labelled by the expert from every k-th state
        round += 1;
        for q in &qs {
            let plan = model
                .plan(&ds.maps[q.map].map, q.start, q.goal)
                .map_err(|source| InteractiveError::Model { map: q.map, source })?;
            for &cell in plan.cells.iter().step_by(c.every).skip(1) {
                if cell != q.goal {
                    aggregate.push((q.map, expert.path(q.map, cell, q.goal, &mut ws)?.cells));
                }
            }
        }
    }
}
