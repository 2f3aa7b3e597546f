//! Choosing λ and the loss scale ℓ by k-fold cross-validation on held-out demonstrations.
//!
//! The units held out are the examples when there are at least two (grid paths, tabular
//! examples), otherwise the demonstrations of the one tabular example. Unit u belongs to
//! fold `u mod k`. For every (λ, ℓ) of the grid and every fold, the bundle learner fits the
//! other folds to its certified tolerance and the held-out units are scored by a measure
//! that depends on neither λ nor ℓ (lower is better):
//!
//! * grid data: 1 − the Jaccard cell overlap of the path planned under the learned cost with
//!   the held-out expert path, averaged over held-out paths;
//! * graph data: 1 − the length-weighted edge overlap of the planned route with the held-out
//!   route (DESIGN §2b), averaged over held-out routes;
//! * tabular data: the expected action loss (DESIGN §1, scale 1, computed from the held-out
//!   demonstrations) per step of the greedy policy of the learned reward from the held-out
//!   demonstrations' start, l·μ_π / Σμ_π: the share of its steps that take an action the
//!   demonstrations do not take there (or visit a state they never visit).
//!
//! The objective depends on λ and ℓ only through λ·ℓ: with w = ℓ·u,
//! c(w) = ℓ·[λℓ/2 ‖u‖² + (1/n) Σ β_i max(0, max_μ (F_i u + l_i)·μ − (F_i u)·μ_i)] for unit-scale
//! losses l_i, and planning is invariant to the scale of u. (The positivity margin ε of grid
//! costs, bias ≥ ℓ + ε, is the one exception.) So by default only λ is searched, over a
//! wide range, at the dataset's loss scale; give `loss_scales` to search both.
//!
//! The selected setting has the lowest mean score; ties go to the larger λ, then the larger ℓ
//! (the simpler model), so the choice is deterministic.

use crate::data::{Demo, GraphDataset, GridDataset, TabularDataset};
use crate::learn::bundle::BundleParams;
use crate::learn::{Control, IterationRecord, Observer, Silent, StopReason};
use crate::learn::{
    GraphMap, GridLoss, GridMap, LearnError, LossKind, TabularExample, POSITIVITY_EPSILON,
};
use crate::plan::Planner;

/// The settings to try and how to split the data.
#[derive(Debug, Clone, PartialEq)]
pub struct SelectParams {
    /// Candidate λ (each finite and > 0).
    pub lambdas: Vec<f64>,
    /// Candidate loss scales ℓ (each finite and ≥ 0); `None`: the dataset's scale (1 on
    /// grids) alone, since only λ·ℓ matters (see the module documentation).
    pub loss_scales: Option<Vec<f64>>,
    /// Folds k ≥ 2 (fewer when there are fewer units).
    pub folds: usize,
    /// The learner fitted per fold (its λ is replaced by each candidate).
    pub learner: BundleParams,
}

impl Default for SelectParams {
    fn default() -> Self {
        SelectParams {
            lambdas: vec![1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0],
            loss_scales: None,
            folds: 5,
            learner: BundleParams::default(),
        }
    }
}

/// One candidate setting and its validation scores.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Trial {
    /// λ.
    pub lambda: f64,
    /// The loss scale ℓ.
    pub loss_scale: f64,
    /// Mean over folds of the held-out score (lower is better).
    pub score: f64,
    /// The held-out score of each fold.
    pub fold_scores: Vec<f64>,
}

/// What was held out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum HeldOut {
    /// Whole examples (paths, tabular examples).
    Examples,
    /// Demonstrations of a single tabular example.
    Demonstrations,
}

/// The validation table and the chosen setting.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Selection {
    /// Every candidate, in order.
    pub trials: Vec<Trial>,
    /// Index of the selected trial.
    pub best: usize,
    /// Folds.
    pub folds: usize,
    /// What was held out.
    pub held_out: HeldOut,
    /// What the score measures.
    pub metric: &'static str,
}

impl Selection {
    /// The selected trial.
    pub fn chosen(&self) -> &Trial {
        &self.trials[self.best]
    }
}

/// Passes the caller's stop requests (`poll`) to every fold's fit, and nothing else: the
/// folds' iterations are not the caller's training run.
pub(crate) struct PollOnly<'a>(pub(crate) &'a mut dyn Observer);

impl Observer for PollOnly<'_> {
    fn observe(&mut self, _: &IterationRecord) -> Control {
        self.0.poll()
    }
    fn poll(&mut self) -> Control {
        self.0.poll()
    }
}

/// A fold's fit stopped by the caller ends the selection.
pub(crate) fn check_stopped(stop: StopReason, iterations: usize) -> Result<(), LearnError> {
    match stop {
        StopReason::Interrupted => Err(LearnError::Interrupted(iterations)),
        _ => Ok(()),
    }
}

fn bad(name: &'static str, message: String) -> LearnError {
    LearnError::Param { name, message }
}

impl SelectParams {
    fn check(&self, base_scale: f64) -> Result<Vec<f64>, LearnError> {
        if self.lambdas.is_empty() {
            return Err(bad("select lambdas", "give at least one λ".into()));
        }
        if let Some(l) = self.lambdas.iter().find(|l| !(l.is_finite() && **l > 0.0)) {
            return Err(bad(
                "select lambdas",
                format!("λ = {l} must be finite and > 0"),
            ));
        }
        let scales = self.loss_scales.clone().unwrap_or_else(|| vec![base_scale]);
        if scales.is_empty() {
            return Err(bad(
                "select loss scales",
                "give at least one loss scale".into(),
            ));
        }
        if let Some(s) = scales.iter().find(|s| !(s.is_finite() && **s >= 0.0)) {
            return Err(bad(
                "select loss scales",
                format!("loss scale {s} must be finite and ≥ 0"),
            ));
        }
        if self.folds < 2 {
            return Err(bad("folds", format!("{} must be at least 2", self.folds)));
        }
        // the learner's own parameters are checked once, before any work
        self.learner.clone().validate()?;
        Ok(scales)
    }

    /// The selection's bundle learner at `lambda` fitted to one fold's training examples
    /// (a stop asked through `poll` ends the selection): the weights.
    fn fold_fit<E: crate::learn::MarginExample>(
        &self,
        examples: &[E],
        bounds: &crate::learn::Bounds,
        lambda: f64,
        poll: &mut PollOnly<'_>,
    ) -> Result<Vec<f64>, LearnError> {
        let fit = BundleParams {
            lambda,
            ..self.learner.clone()
        }
        .validate()?
        .fit(examples, bounds, poll)?;
        check_stopped(fit.stop, fit.iterations)?;
        Ok(fit.weights)
    }

    /// Runs the grid of settings on every fold and picks the best. Each fold's data is
    /// prepared once (`prepare` of its held-out mask), then every setting is scored on it.
    fn run<F>(
        &self,
        units: usize,
        scales: &[f64],
        held_out: HeldOut,
        metric: &'static str,
        prepare: impl Fn(&[bool]) -> Result<F, LearnError>,
        mut score: impl FnMut(&F, f64, f64) -> Result<f64, LearnError>,
    ) -> Result<Selection, LearnError> {
        if units < 2 {
            return Err(bad(
                "select",
                format!(
                    "{units} demonstration(s): cross-validation needs at least 2 to hold one out"
                ),
            ));
        }
        let folds = self.folds.min(units);
        let settings: Vec<(f64, f64)> = self
            .lambdas
            .iter()
            .flat_map(|&l| scales.iter().map(move |&s| (l, s)))
            .collect();
        let mut fold_scores = vec![Vec::with_capacity(folds); settings.len()];
        for f in 0..folds {
            // mask[u]: unit u is validation data in this fold
            let mask: Vec<bool> = (0..units).map(|u| u % folds == f).collect();
            let fold = prepare(&mask)?;
            for (scores, &(lambda, loss_scale)) in fold_scores.iter_mut().zip(&settings) {
                scores.push(score(&fold, lambda, loss_scale)?);
            }
        }
        let trials: Vec<Trial> = settings
            .iter()
            .zip(fold_scores)
            .map(|(&(lambda, loss_scale), fold_scores)| Trial {
                lambda,
                loss_scale,
                score: fold_scores.iter().sum::<f64>() / folds as f64,
                fold_scores,
            })
            .collect();
        let mut best = 0;
        for (i, t) in trials.iter().enumerate() {
            let b = &trials[best];
            let better = t.score < b.score
                || (t.score == b.score
                    && (t.lambda > b.lambda
                        || (t.lambda == b.lambda && t.loss_scale > b.loss_scale)));
            if better {
                best = i;
            }
        }
        Ok(Selection {
            trials,
            best,
            folds,
            held_out,
            metric,
        })
    }

    /// Cross-validates on a grid dataset with the given loss kind (the scale is searched).
    pub fn select_grid(&self, ds: &GridDataset, loss: GridLoss) -> Result<Selection, LearnError> {
        self.select_grid_observed(ds, loss, &mut Silent)
    }

    /// [`SelectParams::select_grid`], stopped with [`LearnError::Interrupted`] when
    /// `observer` asks (its `poll` is asked after every iteration of every fold's fit).
    pub fn select_grid_observed(
        &self,
        ds: &GridDataset,
        loss: GridLoss,
        observer: &mut dyn Observer,
    ) -> Result<Selection, LearnError> {
        let mut poll = PollOnly(observer);
        let scales = self.check(1.0)?;
        self.run(
            grid_units(ds),
            &scales,
            HeldOut::Examples,
            GRID_METRIC,
            |mask| Ok(grid_fold(ds, mask)),
            |(train, test), lambda, scale| {
                let ex = train.examples(loss, scale)?;
                let w = self.fold_fit(
                    &ex,
                    &train.bounds(scale, POSITIVITY_EPSILON),
                    lambda,
                    &mut poll,
                )?;
                grid_score(test, &|m: &GridMap| m.cost_map(&w))
            },
        )
    }

    /// Cross-validates on a graph dataset (routes held out; the Hamming loss over edges).
    pub fn select_graph(&self, ds: &GraphDataset) -> Result<Selection, LearnError> {
        self.select_graph_observed(ds, &mut Silent)
    }

    /// [`SelectParams::select_graph`], stopped with [`LearnError::Interrupted`] when
    /// `observer` asks (its `poll` is asked after every iteration of every fold's fit).
    pub fn select_graph_observed(
        &self,
        ds: &GraphDataset,
        observer: &mut dyn Observer,
    ) -> Result<Selection, LearnError> {
        let mut poll = PollOnly(observer);
        let scales = self.check(1.0)?;
        self.run(
            graph_units(ds),
            &scales,
            HeldOut::Examples,
            GRAPH_METRIC,
            |mask| Ok(graph_fold(ds, mask)),
            |(train, test), lambda, scale| {
                let ex = train.examples(scale)?;
                let w = self.fold_fit(
                    &ex,
                    &train.bounds(scale, POSITIVITY_EPSILON),
                    lambda,
                    &mut poll,
                )?;
                graph_score(test, &|g: &GraphMap| g.edge_costs(&w))
            },
        )
    }

    /// Cross-validates on a tabular dataset with the given loss kind (default: the
    /// dataset's), training on the `horizon`-step unrolled MDPs when given.
    pub fn select_tabular(
        &self,
        ds: &TabularDataset,
        loss: Option<LossKind>,
        horizon: Option<usize>,
    ) -> Result<Selection, LearnError> {
        self.select_tabular_observed(ds, loss, horizon, &mut Silent)
    }

    /// [`SelectParams::select_tabular`], stopped with [`LearnError::Interrupted`] when
    /// `observer` asks (its `poll` is asked after every iteration of every fold's fit).
    pub fn select_tabular_observed(
        &self,
        ds: &TabularDataset,
        loss: Option<LossKind>,
        horizon: Option<usize>,
        observer: &mut dyn Observer,
    ) -> Result<Selection, LearnError> {
        let mut poll = PollOnly(observer);
        let scales = self.check(ds.loss_scale)?;
        let kind = loss.unwrap_or(ds.loss);
        let (units, held_out) = tabular_units(ds);
        self.run(
            units,
            &scales,
            held_out,
            TABULAR_METRIC,
            |mask| tabular_fold(ds, mask),
            |(train, held), lambda, scale| {
                let ex = match horizon {
                    Some(h) => train.unrolled_examples(Some(kind), Some(scale), h)?,
                    None => train.examples(Some(kind), Some(scale))?,
                };
                let w = self.fold_fit(&ex, &train.bounds(), lambda, &mut poll)?;
                tabular_score(held, &|e: &TabularExample| e.reward(&w, false))
            },
        )
    }
}

/// What the grid score measures.
pub(crate) const GRID_METRIC: &str =
    "1 − cell overlap of the planned path with the held-out expert path";

/// What the graph score measures.
pub(crate) const GRAPH_METRIC: &str =
    "1 − length-weighted edge overlap of the planned route with the held-out expert route";

/// What the tabular score measures.
pub(crate) const TABULAR_METRIC: &str =
    "action loss per step of the learned greedy policy against the held-out demonstrations";

/// The held-out units of a grid dataset: its paths.
pub(crate) fn grid_units(ds: &GridDataset) -> usize {
    ds.maps.iter().map(|m| m.paths.len()).sum()
}

/// A grid fold: (training part, held-out part) for `mask[u]` = path u is held out (paths
/// numbered map by map); maps left without paths are dropped.
pub(crate) fn grid_fold(ds: &GridDataset, mask: &[bool]) -> (GridDataset, GridDataset) {
    let subset = |keep: bool| {
        let mut sub = ds.clone();
        keep_masked(&mut sub.maps, |m| &mut m.paths, mask, keep);
        sub
    };
    (subset(false), subset(true))
}

/// Keeps the demonstrations `u` (numbered part by part) with `mask[u] == keep` in every
/// part (map, graph) and drops the parts left without any.
fn keep_masked<P, T>(
    parts: &mut Vec<P>,
    demos: impl Fn(&mut P) -> &mut Vec<T>,
    mask: &[bool],
    keep: bool,
) {
    let mut u = 0;
    for part in parts.iter_mut() {
        let d = demos(part);
        for x in std::mem::take(d) {
            if mask[u] == keep {
                d.push(x);
            }
            u += 1;
        }
    }
    parts.retain_mut(|p| !demos(p).is_empty());
}

/// The grid score of a cost model on held-out paths: mean of 1 − cell overlap.
pub(crate) fn grid_score(
    test: &GridDataset,
    cost_of: &(dyn Fn(&GridMap) -> Vec<f64> + Sync),
) -> Result<f64, LearnError> {
    let evals = crate::eval::evaluate_with(test, cost_of).map_err(|e| LearnError::Example {
        example: 0,
        message: format!("held-out {e}"),
    })?;
    Ok(evals.iter().map(|e| 1.0 - e.overlap).sum::<f64>() / evals.len() as f64)
}

/// The held-out units of a graph dataset: its routes.
pub(crate) fn graph_units(ds: &GraphDataset) -> usize {
    ds.graphs.iter().map(|g| g.routes.len()).sum()
}

/// A graph fold: (training part, held-out part) for `mask[u]` = route u is held out
/// (routes numbered graph by graph); graphs left without routes are dropped.
pub(crate) fn graph_fold(ds: &GraphDataset, mask: &[bool]) -> (GraphDataset, GraphDataset) {
    let subset = |keep: bool| {
        let mut sub = ds.clone();
        sub.graphs.iter_mut().for_each(|g| g.waypoints.clear());
        keep_masked(&mut sub.graphs, |g| &mut g.routes, mask, keep);
        sub
    };
    (subset(false), subset(true))
}

/// The graph score of a cost model on held-out routes: mean of 1 − edge overlap.
pub(crate) fn graph_score(
    test: &GraphDataset,
    cost_of: &(dyn Fn(&GraphMap) -> Vec<f64> + Sync),
) -> Result<f64, LearnError> {
    let evals = crate::eval::evaluate_routes(test, cost_of).map_err(|e| LearnError::Example {
        example: 0,
        message: format!("held-out {e}"),
    })?;
    Ok(evals.iter().map(|e| 1.0 - e.overlap).sum::<f64>() / evals.len() as f64)
}

/// The held-out units of a tabular dataset: its examples when there are two or more, else
/// the demonstrations of its one example.
pub(crate) fn tabular_units(ds: &TabularDataset) -> (usize, HeldOut) {
    if ds.examples.len() >= 2 {
        (ds.examples.len(), HeldOut::Examples)
    } else {
        (
            ds.examples.first().map_or(0, |r| r.demos.len()),
            HeldOut::Demonstrations,
        )
    }
}

/// A held-out tabular example: its index in the dataset, the example (action loss) on its
/// original MDP, and its held-out demonstrations.
pub(crate) type HeldOutExample = (usize, TabularExample, Vec<Demo>);

/// A tabular fold: the training part and the held-out examples (with the action loss of
/// their demonstrations, on the original MDPs) for `mask[u]` = unit u is held out.
pub(crate) fn tabular_fold(
    ds: &TabularDataset,
    mask: &[bool],
) -> Result<(TabularDataset, Vec<HeldOutExample>), LearnError> {
    let mut train = ds.clone();
    let mut test: Vec<(usize, Vec<Demo>)> = Vec::new();
    if ds.examples.len() >= 2 {
        train.examples = ds
            .examples
            .iter()
            .zip(mask)
            .filter(|(_, &h)| !h)
            .map(|(r, _)| r.clone())
            .collect();
        for (i, r) in ds.examples.iter().enumerate() {
            if mask[i] {
                test.push((i, r.demos.clone()));
            }
        }
    } else {
        let r = &ds.examples[0];
        let (held, kept): (Vec<_>, Vec<_>) =
            r.demos.iter().cloned().zip(mask).partition(|(_, &h)| h);
        train.examples[0].demos = kept.into_iter().map(|(d, _)| d).collect();
        test.push((0, held.into_iter().map(|(d, _)| d).collect()));
    }
    let held = test
        .iter()
        .map(|(i, demos)| {
            let r = &ds.examples[*i];
            TabularExample::from_demos(
                r.mdp.clone(),
                r.features.clone(),
                demos,
                r.start.clone(),
                LossKind::Action,
                1.0,
                1.0,
            )
            .map(|e| (*i, e, demos.clone()))
            .map_err(|e| e.at(*i))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((train, held))
}

/// The tabular score of a reward model (`reward_of` a held-out example: its reward per
/// state-action row) on held-out examples: the action loss per step of its greedy policy.
pub(crate) fn tabular_score(
    held: &[HeldOutExample],
    reward_of: &dyn Fn(&TabularExample) -> Vec<f64>,
) -> Result<f64, LearnError> {
    let mut total = 0.0;
    for (i, e, _) in held {
        let plan = e
            .planner()
            .plan(e.mdp(), &reward_of(e))
            .map_err(|source| LearnError::Plan {
                example: *i,
                source,
            })?;
        let mass: f64 = plan.visitation.iter().sum();
        let wrong: f64 = plan
            .visitation
            .iter()
            .zip(e.loss())
            .map(|(m, l)| m * l)
            .sum();
        total += wrong / mass.max(1e-300);
    }
    Ok(total / held.len() as f64)
}
