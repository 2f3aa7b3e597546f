//! Learning from feedback cheaper than full demonstrations, with a simulated expert that
//! plans optimally under each map's hidden true cost (grid datasets with `true_cost`).
//!
//! * **DAgger** (Ross, Gordon & Bagnell, AISTATS 2011): each round plans every training
//!   query with the current model, asks the expert for the optimal path to the goal from
//!   states on the learner's own plan (every k cells), adds those paths to the aggregate
//!   dataset and retrains on all of it, warm-started at the previous round's weights (bundle
//!   and subgradient). Retraining the λ-regularised MMP objective on the aggregate is
//!   follow-the-leader on strongly convex losses, a no-regret online learner.
//! * **Coactive learning** (Shivaswamy & Joachims 2012; Jain, Wojcik, Joachims & Saxena,
//!   NIPS 2013): each round proposes the plan y_t = argmin θ_t·Φ(y) for one query; the user
//!   improves a window of it (the true-cost optimal sub-path between two of its cells), ȳ_t;
//!   the preference perceptron steps θ_{t+1} = Π_W(θ_t + η (Φ(y_t) − Φ(ȳ_t))) (costs: the
//!   improvement should become cheaper), projected onto the positive-cost box W. The
//!   regret of round t is true cost(y_t) / true cost(optimal) − 1.
//!
//! Both loops are deterministic for their seed; they report each round to a caller's
//! function, which may stop them (the model so far is returned).

use crate::data::{GridDataset, GridRecord};
use crate::learn::{Bounds, GridMap, POSITIVITY_EPSILON};
use crate::learn::{Control, Silent};
use crate::model::{LossSpec, Model, ModelKind};
use crate::plan::{GridPath, GridSearch, PlanError};
#[cfg(feature = "plots")]
use crate::render::{
    figure::{LegendPosition, RenderError, Series},
    Canvas, SERIES_COLOURS,
};
use crate::report::{Step, TrainingReport};
use crate::rng::Rng;
use crate::train::{Dataset, TrainConfig, TrainError};
use serde_json::json;
use std::sync::Arc;

/// Why an interactive run failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum InteractiveError {
    #[error(
        "maps[{0}]: no true_cost, so there is no expert to ask (generate data with `mmp gen nav`)"
    )]
    NoTrueCost(usize),
    #[error("{option} {value}: {message}")]
    Setting {
        option: &'static str,
        value: String,
        message: &'static str,
    },
    #[error("maps[{map}]: planning failed: {source}")]
    Plan { map: usize, source: PlanError },
    #[error("maps[{map}]: {source}")]
    Model {
        map: usize,
        source: crate::model::ModelError,
    },
    #[error(transparent)]
    Train(#[from] TrainError),
}

/// Which interactive loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InteractiveMode {
    /// [`dagger`].
    Dagger,
    /// [`coactive`].
    Coactive,
}

crate::names::named_enum!(InteractiveMode, "mode", {
    Dagger => "dagger",
    Coactive => "coactive",
});

/// One planning problem: a start and a goal on one map of the dataset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Query {
    pub map: usize,
    pub start: (usize, usize),
    pub goal: (usize, usize),
}

/// The simulated expert: the optimal planner under each map's true cost.
pub struct Expert<'a> {
    ds: &'a GridDataset,
    /// True cost per map, +∞ on blocked cells.
    costs: Vec<Vec<f64>>,
}

impl<'a> Expert<'a> {
    /// The expert of `ds`; every map needs a true cost.
    pub fn new(ds: &'a GridDataset) -> Result<Self, InteractiveError> {
        let costs = ds
            .maps
            .iter()
            .enumerate()
            .map(|(k, r)| r.true_cost_map().ok_or(InteractiveError::NoTrueCost(k)))
            .collect::<Result<_, InteractiveError>>()?;
        Ok(Expert { ds, costs })
    }

    /// The optimal path from `from` to `to` on map `k`.
    pub fn path(
        &self,
        k: usize,
        from: (usize, usize),
        to: (usize, usize),
        ws: &mut GridSearch,
    ) -> Result<GridPath, InteractiveError> {
        self.ds
            .planner(k)
            .shortest_path(&self.costs[k], from, to, ws)
            .map_err(|source| InteractiveError::Plan { map: k, source })
    }

    /// The true cost of a path on map `k`.
    pub fn cost(&self, k: usize, path: &[(usize, usize)]) -> f64 {
        self.ds.planner(k).path_cost(&self.costs[k], path)
    }
}

/// The queries of a dataset: the start and goal of every expert path, in order.
pub fn queries(ds: &GridDataset) -> Vec<Query> {
    ds.maps
        .iter()
        .enumerate()
        .flat_map(|(k, r)| {
            r.paths.iter().filter(|p| p.len() >= 2).map(move |p| Query {
                map: k,
                start: p[0],
                goal: *p.last().expect("two cells"),
            })
        })
        .collect()
}

/// `count` seeded random queries on the maps of `ds` (cycling through the maps), between
/// free cells at least half the map's side apart when such pairs are found.
pub fn random_queries(ds: &GridDataset, count: usize, seed: u64) -> Vec<Query> {
    let mut rng = Rng(seed ^ 0xD1B5_4A32_D192_ED03);
    (0..count)
        .map(|i| {
            let k = i % ds.maps.len();
            let m = &ds.maps[k].map;
            let best = super::far_pair(m.rows(), m.cols(), &|x| m.is_blocked(x), &mut rng);
            Query {
                map: k,
                start: best.0,
                goal: best.1,
            }
        })
        .collect()
}

/// The dataset's maps with `paths` as their expert paths (maps are shared, not copied).
pub fn with_paths(ds: &GridDataset, paths: &[(usize, Vec<(usize, usize)>)]) -> GridDataset {
    let mut maps: Vec<GridRecord> = ds
        .maps
        .iter()
        .map(|r| GridRecord {
            map: Arc::clone(&r.map),
            paths: Vec::new(),
            waypoints: Vec::new(),
            weight: r.weight,
            true_cost: r.true_cost.clone(),
        })
        .collect();
    for (k, p) in paths {
        maps[*k].paths.push(p.clone());
    }
    GridDataset {
        feature_names: ds.feature_names.clone(),
        connectivity: ds.connectivity,
        maps,
    }
}

/// Mean true-cost ratio (planned / expert) of `model` on the paths of `test`.
pub fn held_out_ratio(model: &Model, test: &GridDataset) -> Result<f64, InteractiveError> {
    mean_ratio(test, &|m: &GridMap| model.grid_cost_map(m))?.ok_or(InteractiveError::NoTrueCost(0))
}

/// The mean cost ratio on `test` under `cost_of` (`None` without true costs).
fn mean_ratio(
    test: &GridDataset,
    cost_of: &(dyn Fn(&GridMap) -> Vec<f64> + Sync),
) -> Result<Option<f64>, InteractiveError> {
    let evals = super::evaluate_with(test, cost_of).map_err(|e| InteractiveError::Plan {
        map: e.map,
        source: e.source,
    })?;
    Ok(super::summarise(&evals).mean_cost_ratio)
}

/// Settings of [`dagger`].
#[derive(Debug, Clone, PartialEq)]
pub struct DaggerConfig {
    /// Rounds after the first fit on the expert's paths for the original queries.
    pub rounds: usize,
    /// Ask the expert from every `every`-th cell of the learner's plan.
    pub every: usize,
    /// The learner retrained each round (bundle by default).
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
            // one λ for every round: the automatic choice would not apply to the
            // warm-started rounds
            train: TrainConfig {
                lambda: Some(crate::train::DEFAULT_LAMBDA),
                ..TrainConfig::default()
            },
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

/// The outcome of an interactive run: the last model and every round.
#[derive(Debug, Clone)]
pub struct Outcome<R> {
    pub model: Model,
    pub rounds: Vec<R>,
    /// Stopped by the caller before the last round.
    pub interrupted: bool,
}

/// The outcome of [`dagger`].
pub type DaggerOutcome = Outcome<DaggerRound>;
/// The outcome of [`coactive`].
pub type CoactiveOutcome = Outcome<CoactiveRound>;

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

impl CoactiveOutcome {
    /// One line: rounds, average regret, the last round's regret.
    pub fn summary(&self) -> String {
        let last = self.rounds.last();
        format!(
            "{} rounds: average regret {:.4} (last round {:.4}){}\n",
            self.rounds.len(),
            last.map_or(f64::NAN, |r| r.average_regret),
            last.map_or(f64::NAN, |r| r.regret),
            last.and_then(|r| r.held_out)
                .map_or(String::new(), |h| format!(", held-out ratio {h:.4}"))
        )
    }
}

fn setting(option: &'static str, value: impl ToString, message: &'static str) -> InteractiveError {
    InteractiveError::Setting {
        option,
        value: value.to_string(),
        message,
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
    let warm = matches!(
        c.train.algorithm,
        crate::train::Algorithm::Bundle | crate::train::Algorithm::Subgradient
    );
    let mut start: Option<Vec<f64>> = None;
    loop {
        // retrain on the aggregate, warm-started at the previous round's weights
        let config = TrainConfig {
            start: start.clone(),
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
            model.algorithm = format!("dagger+{}", c.train.algorithm.name());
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

/// Settings of [`coactive`].
#[derive(Debug, Clone, PartialEq)]
pub struct CoactiveConfig {
    pub rounds: usize,
    /// The user improves `window` moves of the proposal (`usize::MAX`: the whole path, an
    /// always-optimal user). (The feature difference of the two paths is the window's alone:
    /// outside it they share their moves.)
    pub window: usize,
    /// Perceptron step η.
    pub step: f64,
    /// Normalise each update by the feature difference: θ ← Π(θ + η Δ/‖Δ‖), Δ = Φ(proposal) −
    /// Φ(improved), so every update moves θ by η whatever the paths' lengths (the plain
    /// perceptron's θ ← Π(θ + η Δ) otherwise).
    pub normalized: bool,
    /// The model returned is the averaged iterate θ̄_T = (1/T) Σ_t θ_t (the online-to-batch
    /// conversion of the perceptron's regret bound) rather than the last θ_T.
    pub averaged: bool,
    /// With a test set, score the returned model's iterate (averaged or last) every this many
    /// rounds (and at the last).
    pub eval_every: usize,
    pub seed: u64,
}

impl Default for CoactiveConfig {
    fn default() -> Self {
        CoactiveConfig {
            rounds: 200,
            window: 16,
            step: 0.1,
            normalized: false,
            averaged: true,
            eval_every: 10,
            seed: 1,
        }
    }
}

/// One round of [`coactive`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CoactiveRound {
    pub round: usize,
    /// True cost of the proposal / true cost of the optimal path − 1.
    pub regret: f64,
    /// Mean regret over rounds 1..=round.
    pub average_regret: f64,
    /// Whether the user's improvement changed the proposal (else no update).
    pub improved: bool,
    /// θ after the round's update.
    pub weights: Vec<f64>,
    /// θ̄ = the mean of θ over rounds 1..=round.
    pub averaged: Vec<f64>,
    /// Held-out mean cost ratio of the model's iterate (θ̄ when `averaged`, else θ) on the
    /// test set, on the rounds it was scored.
    pub held_out: Option<f64>,
}

/// Coactive learning with the simulated user on the queries of `ds` (cycled in a seeded
/// random order), from uniform cost θ = (1, 0, …); scored on `test` when given (every
/// `eval_every` rounds and at the last).
pub fn coactive(
    ds: &GridDataset,
    test: Option<&GridDataset>,
    c: &CoactiveConfig,
    progress: &mut dyn FnMut(&CoactiveRound) -> Control,
) -> Result<CoactiveOutcome, InteractiveError> {
    if !(c.step.is_finite() && c.step > 0.0) {
        return Err(setting("step", c.step, "must be finite and > 0"));
    }
    if c.window == 0 {
        return Err(setting("window", 0, "must be at least 1 move"));
    }
    if c.eval_every == 0 {
        return Err(setting("eval_every", 0, "must be at least 1 round"));
    }
    let expert = Expert::new(ds)?;
    let qs = queries(ds);
    if qs.is_empty() {
        return Err(TrainError::Learn(crate::learn::LearnError::NoExamples).into());
    }
    let bounds = Bounds::positive_costs(ds.dim() + 1, 0.0, POSITIVITY_EPSILON);
    let mut theta = vec![0.0; ds.dim() + 1];
    theta[0] = 1.0;
    bounds.project(&mut theta);
    let mut rng = Rng(c.seed);
    let mut ws = GridSearch::default();
    // the true optimum of each query, for the regret
    let optimum: Vec<f64> = qs
        .iter()
        .map(|q| Ok(expert.path(q.map, q.start, q.goal, &mut ws)?.cost))
        .collect::<Result<_, InteractiveError>>()?;
    let mut rounds: Vec<CoactiveRound> = Vec::new();
    let mut mean = theta.clone();
    let mut regret_sum = 0.0;
    let mut interrupted = false;
    for t in 1..=c.rounds {
        let qi = rng.below(qs.len());
        let q = qs[qi];
        let map = &ds.maps[q.map].map;
        let cost = map.cost_map(&theta);
        let proposal = ds
            .planner(q.map)
            .shortest_path(&cost, q.start, q.goal, &mut ws)
            .map_err(|source| InteractiveError::Plan { map: q.map, source })?
            .cells;
        let proposed_cost = expert.cost(q.map, &proposal);
        let regret = (proposed_cost / optimum[qi] - 1.0).max(0.0);
        // the user's improvement: the optimal sub-path over a window of the proposal
        let moves = proposal.len() - 1;
        let i = if c.window >= moves {
            0
        } else {
            rng.below(moves - c.window + 1)
        };
        let j = i.saturating_add(c.window).min(moves);
        let fix = expert.path(q.map, proposal[i], proposal[j], &mut ws)?;
        let mut improved_path = proposal[..i].to_vec();
        improved_path.extend_from_slice(&fix.cells);
        improved_path.extend_from_slice(&proposal[j + 1..]);
        let improved = expert.cost(q.map, &improved_path) < proposed_cost;
        if improved {
            let (fy, fi) = (
                map.path_features(&proposal),
                map.path_features(&improved_path),
            );
            let delta: Vec<f64> = fy.iter().zip(&fi).map(|(a, b)| a - b).collect();
            let norm = delta.iter().map(|d| d * d).sum::<f64>().sqrt();
            let eta = if c.normalized {
                c.step / norm.max(1e-300)
            } else {
                c.step
            };
            if norm > 0.0 {
                for (w, d) in theta.iter_mut().zip(&delta) {
                    *w += eta * d;
                }
                bounds.project(&mut theta);
            }
        }
        // θ̄_t = θ̄_{t−1} + (θ_t − θ̄_{t−1}) / t
        for (m, w) in mean.iter_mut().zip(&theta) {
            *m += (w - *m) / t as f64;
        }
        regret_sum += regret;
        let scored = if c.averaged { &mean } else { &theta };
        let held_out = match test {
            Some(test) if t % c.eval_every == 0 || t == c.rounds => {
                mean_ratio(test, &|m: &GridMap| m.cost_map(scored))?
            }
            _ => None,
        };
        let r = CoactiveRound {
            round: t,
            regret,
            average_regret: regret_sum / t as f64,
            improved,
            weights: theta.clone(),
            averaged: mean.clone(),
            held_out,
        };
        let stop = progress(&r) == Control::Stop;
        rounds.push(r);
        if stop {
            interrupted = t < c.rounds;
            break;
        }
    }
    let no_loss = LossSpec {
        kind: "none".into(),
        scale: 0.0,
    };
    let conn = Some(ds.connectivity.count());
    let names = ds.feature_names.clone();
    let returned = if c.averaged { &mean } else { &theta };
    let mut model = Model::linear(
        ModelKind::Grid,
        names,
        returned,
        "coactive",
        0.0,
        conn,
        no_loss,
    );
    model.iterations = rounds.len();
    model.objective = rounds.last().map_or(f64::NAN, |r| r.average_regret);
    model.training = TrainingReport {
        objective_is: Some(
            "average regret: true cost of the proposal / optimal − 1, over the rounds".into(),
        ),
        window: Some(c.window),
        step: Some(Step::Size(c.step)),
        seed: Some(c.seed),
        normalized: Some(c.normalized),
        averaged: Some(c.averaged),
        iterate: Some(
            if c.averaged {
                "averaged: the mean of θ over the rounds"
            } else {
                "last"
            }
            .into(),
        ),
        regret: Some(rounds.iter().map(|r| r.regret).collect()),
        ..Default::default()
    };
    Ok(CoactiveOutcome {
        model,
        rounds,
        interrupted,
    })
}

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
        LegendPosition::LowerRight,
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
