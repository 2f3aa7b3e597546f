//! How LEARCH's number of trees is decided when the configuration does not fix it.
//!
//! Boosting regularises by stopping: every tree fits the functional gradient of the training
//! demonstrations, so given enough trees LEARCH reproduces them and generalises worse (on
//! Levine's objectworld with 16 demonstrations, BENCHMARKS.md: mean EVD 11.3 after 25
//! trees, 13.9 after 200, above 20 after 500). So a LEARCH learner with no iteration count
//! ([`LearchOptions::iterations`] `None`) chooses it by k-fold cross-validation on held-out
//! demonstrations, among [`TREE_CANDIDATES`], under the same conditions as λ for the MMP
//! learners ([`crate::train::MIN_HELD_OUT_UNITS`] units to hold out, an estimated
//! [`crate::train::AUTO_BUDGET_SECONDS`] on one core), and otherwise uses
//! [`DEFAULT_LEARCH_TREES`] and says why.
//!
//! The step η is searched too, at the options' η and η/5 (boosting's regularisation is
//! step × trees: a smaller step needs more trees and overfits less abruptly). One fit per
//! fold and step scores every number of trees: with trees (depth ≥ 1) the log-linear part stays
//! at 0 and η_t = η/√t does not depend on the total, so the first t trees of a fit *are* the
//! fit of t iterations. The folds and the held-out score are those of λ's selection
//! ([`crate::select`]: 1 − cell overlap on grids, the action loss per step on tabular data);
//! the lowest mean score wins, ties going to fewer trees — on tabular data, whose score is
//! coarse, by the one-standard-error rule ([`pick`]).
//!
//! On graphs the trees multiply a linear base cost (the default linear learner's model):
//! the candidates are [`GRAPH_TREE_CANDIDATES`] and "no trees" (the base alone), the step
//! defaults are smaller ([`crate::train::learner::GRAPH_LEARCH_STEP`]), and when the
//! pipeline fitted the base, each fold boosts on a base refitted to that fold's training
//! routes at the λ chosen on all of them (a base that has seen the held-out routes scores
//! them too well, and the choice then always fell on no trees).

use super::{AutoSkip, Dataset, LearchOptions, TrainConfig, TrainError, MIN_HELD_OUT_UNITS};
use crate::learn::learch::{LearchModel, LearchParams};
use crate::learn::{GridMap, LearnError, Observer, TabularExample};
use crate::select::{self, HeldOut, PollOnly};
use std::fmt;

/// The numbers of trees cross-validation chooses from (grid and tabular data).
pub const TREE_CANDIDATES: [usize; 6] = [10, 25, 50, 100, 200, 500];

/// The same on graphs, where the trees make small corrections to the linear base (and no
/// trees, the base alone, is a candidate too): on `mmp gen graph` networks the held-out
/// routes stop improving by 50 trees at η 0.02 (BENCHMARKS.md, route quality).
pub const GRAPH_TREE_CANDIDATES: [usize; 5] = [10, 25, 50, 100, 200];

/// LEARCH's trees when none are given and the automatic choice does not apply (grid and
/// tabular data).
pub const DEFAULT_LEARCH_TREES: usize = 500;

/// The same on graphs.
pub const DEFAULT_GRAPH_LEARCH_TREES: usize = 50;

/// LEARCH's trees when none are given and the automatic choice does not apply, on graph
/// data (`graph`) or the other kinds.
pub fn default_trees(graph: bool) -> usize {
    if graph {
        DEFAULT_GRAPH_LEARCH_TREES
    } else {
        DEFAULT_LEARCH_TREES
    }
}

/// The numbers of trees cross-validation chooses from on graph data (`graph`) or the
/// other kinds.
pub fn tree_candidates(graph: bool) -> &'static [usize] {
    if graph {
        &GRAPH_TREE_CANDIDATES
    } else {
        &TREE_CANDIDATES
    }
}

/// A LEARCH iteration in units of one planning pass (the plans, the cost maps' exponentials,
/// the new tree at every cell and its fit; measured on 128² nav maps: about 4).
const SECONDS_PER_ITERATION_PER_PLAN: f64 = 4.0;

/// The same on graphs, where the plans dominate (measured on `mmp gen graph` networks of
/// 2 500 nodes: about 1).
const SECONDS_PER_ITERATION_PER_ROUTE_PASS: f64 = 1.0;

/// Folds of the automatic choice.
const FOLDS: usize = 5;

/// The shrinkage factors of the step cross-validation tries: η and η/5 for the options' η.
pub const STEP_FACTORS: [f64; 2] = [1.0, 0.2];

/// One candidate (step, number of trees) and its validation scores.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TreeTrial {
    /// η of η_t = η/√t.
    pub step: f64,
    /// Trees.
    pub trees: usize,
    /// Mean over folds of the held-out score (lower is better).
    pub score: f64,
    /// The held-out score of each fold.
    pub fold_scores: Vec<f64>,
}

/// The validation table of the number of trees and the choice.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TreeSelection {
    /// Every candidate, in increasing order.
    pub trials: Vec<TreeTrial>,
    /// Index of the chosen trial.
    pub best: usize,
    /// Folds.
    pub folds: usize,
    /// What was held out.
    pub held_out: HeldOut,
    /// What the score measures.
    pub metric: &'static str,
}

impl fmt::Display for TreeSelection {
    /// The validation table, one line per candidate, the chosen one marked.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "      step      trees      score   (held-out {:?}: {})",
            self.held_out, self.metric
        )?;
        for (i, t) in self.trials.iter().enumerate() {
            let mark = if i == self.best { "  ← chosen" } else { "" };
            writeln!(f, "{:>10} {:>10} {:>10.4}{mark}", t.step, t.trees, t.score)?;
        }
        Ok(())
    }
}

impl TreeSelection {
    /// The chosen number of trees.
    pub fn chosen(&self) -> usize {
        self.trials[self.best].trees
    }
    /// The numbers of trees tried.
    pub fn candidates(&self) -> Vec<usize> {
        let mut t: Vec<usize> = self.trials.iter().map(|t| t.trees).collect();
        t.sort_unstable();
        t.dedup();
        t
    }
    /// The chosen step η.
    pub fn chosen_step(&self) -> f64 {
        self.trials[self.best].step
    }
}

/// Where a LEARCH model's number of trees came from.
#[derive(Debug, Clone, PartialEq)]
pub enum TreesChoice {
    /// The configuration fixed it.
    Given,
    /// Cross-validation chose it.
    Selected(TreeSelection),
    /// [`DEFAULT_LEARCH_TREES`], since the automatic choice did not apply.
    Default(AutoSkip),
}

impl TreesChoice {
    /// A short tag for model files: `given`, `automatic cross-validation` or `default`.
    pub fn tag(&self) -> &'static str {
        match self {
            TreesChoice::Given => "given",
            TreesChoice::Selected(_) => "automatic cross-validation",
            TreesChoice::Default(_) => "default",
        }
    }
}

impl fmt::Display for TreesChoice {
    /// A phrase that follows "trees = t ".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TreesChoice::Given => write!(f, "(given)"),
            TreesChoice::Selected(s) => write!(
                f,
                "at step η = {} (chosen by {}-fold cross-validation among {:?} trees at η and η/5 since none was given; a given iteration count is used as it is, with the given η)",
                s.chosen_step(), s.folds, s.candidates()
            ),
            TreesChoice::Default(why) => write!(
                f,
                "(the default: not chosen automatically because {why}; give the iteration count)"
            ),
        }
    }
}

/// Why the automatic choice does not apply, if it does not.
fn skip(dataset: &Dataset, config: &TrainConfig, o: &LearchOptions) -> Option<AutoSkip> {
    if o.depth == 0 {
        // the log-linear variant moves θ every iteration: its prefixes are not its fits
        return Some(AutoSkip::Learner(crate::train::Algorithm::Learch));
    }
    if dataset.has_waypoints() {
        return Some(AutoSkip::Waypoints);
    }
    let (units, what) = super::held_out_units(dataset);
    if units < MIN_HELD_OUT_UNITS {
        return Some(AutoSkip::FewUnits { units, what });
    }
    let seconds = selection_seconds(dataset, config.horizon);
    if seconds > super::AUTO_BUDGET_SECONDS {
        return Some(AutoSkip::Budget { seconds });
    }
    None
}

/// Estimated one-core seconds of the choice: [`FOLDS`] × [`STEP_FACTORS`] fits of the
/// largest candidate, each iteration costing [`SECONDS_PER_ITERATION_PER_PLAN`] plans of
/// (k−1)/k of the data (the per-plan costs of [`super::selection_seconds`]).
pub fn selection_seconds(dataset: &Dataset, horizon: Option<usize>) -> f64 {
    let candidates = tree_candidates(matches!(dataset, Dataset::Graph(_)));
    let max = candidates[candidates.len() - 1] as f64;
    let k = FOLDS as f64;
    let pass = super::auto::pass_seconds(dataset, horizon) * (k - 1.0) / k;
    let per_plan = match dataset {
        Dataset::Graph(_) => SECONDS_PER_ITERATION_PER_ROUTE_PASS,
        _ => SECONDS_PER_ITERATION_PER_PLAN,
    };
    k * STEP_FACTORS.len() as f64 * max * pass * per_plan
}

/// The number of trees and the step η of a LEARCH run with options `o` whose iteration
/// count is not given, and where they came from; `observer` may stop the choice (its
/// `poll` is asked every iteration of every fold).
///
/// `refit_base`: how the options' base cost was fitted to the whole dataset (graphs, when
/// the pipeline fitted it), applied to each fold's training routes so that every fold
/// boosts on a base fitted to them — a base that has seen the held-out routes would favour
/// "no trees". `None`: the options' base (or none) in every fold.
pub(crate) fn choose(
    dataset: &Dataset,
    config: &TrainConfig,
    o: &LearchOptions,
    refit_base: Option<&BaseFit<'_>>,
    observer: &mut dyn Observer,
) -> Result<(usize, f64, TreesChoice), TrainError> {
    let graph = matches!(dataset, Dataset::Graph(_));
    let (eta, margin) = (o.step_for(graph), o.margin_for(graph));
    if let Some(why) = skip(dataset, config, o) {
        return Ok((default_trees(graph), eta, TreesChoice::Default(why)));
    }
    let listed = tree_candidates(graph);
    let max = listed[listed.len() - 1];
    // with a base cost (graphs) no trees at all is a candidate too: the base alone, so the
    // choice is never worse than the linear model on held-out routes
    let candidates: Vec<usize> = match o.base {
        Some(_) => std::iter::once(0).chain(listed.iter().copied()).collect(),
        None => listed.to_vec(),
    };
    let settings: Vec<(f64, usize)> = STEP_FACTORS
        .iter()
        .flat_map(|f| candidates.iter().map(move |&t| (eta * f, t)))
        .collect();
    let params = |margin, step| LearchParams {
        iterations: max,
        step,
        depth: o.depth,
        min_leaf: 5,
        margin,
    };
    let mut poll = PollOnly(observer);
    let (units, held_out, metric) = match dataset {
        Dataset::Grid(g) => (
            select::grid_units(g),
            HeldOut::Examples,
            select::GRID_METRIC,
        ),
        Dataset::Tabular(t) => {
            let (u, h) = select::tabular_units(t);
            (u, h, TABULAR_TREES_METRIC)
        }
        Dataset::Graph(g) => (
            select::graph_units(g),
            HeldOut::Examples,
            select::GRAPH_METRIC,
        ),
    };
    let folds = FOLDS.min(units);
    let mut fold_scores = vec![Vec::with_capacity(folds); settings.len()];
    for f in 0..folds {
        let mask: Vec<bool> = (0..units).map(|u| u % folds == f).collect();
        let mut scores: Vec<f64> = Vec::with_capacity(settings.len());
        // a graph fold once: its base (refitted or given), routes and held-out routes serve
        // both steps
        let graph_fold = match dataset {
            Dataset::Graph(g) => {
                let (train, test) = select::graph_fold(g, &mask);
                let ex = train.examples(config.loss_scale.unwrap_or(1.0))?;
                let base = match refit_base {
                    Some(fit) => Some(fit(&Dataset::Graph(train), &mut poll)?),
                    None => o.base.clone(),
                };
                Some((ex, test, base))
            }
            _ => None,
        };
        for factor in STEP_FACTORS {
            let step = eta * factor;
            let part: Vec<f64> = match dataset {
                Dataset::Grid(g) => {
                    let (train, test) = select::grid_fold(g, &mask);
                    let loss = super::model_of::grid_loss(config);
                    let ex = train.examples(loss, config.loss_scale.unwrap_or(1.0))?;
                    let fit = params(margin, step).fit_observed(&ex, &mut poll)?;
                    stopped(&fit.history, max, &mut poll)?;
                    candidates
                        .iter()
                        .map(|&t| {
                            let m = prefix(&fit.model, t);
                            select::grid_score(&test, &|map: &GridMap| m.cost_map(map))
                        })
                        .collect::<Result<_, _>>()?
                }
                Dataset::Graph(_) => {
                    let (ex, test, base) = graph_fold.as_ref().expect("a graph fold");
                    let fit =
                        params(margin, step).fit_graph_observed(ex, base.as_deref(), &mut poll)?;
                    stopped(&fit.history, max, &mut poll)?;
                    candidates
                        .iter()
                        .map(|&t| {
                            let m = prefix(&fit.model, t);
                            select::graph_score(test, &|g: &crate::learn::GraphMap| m.edge_costs(g))
                        })
                        .collect::<Result<_, _>>()?
                }
                Dataset::Tabular(t) => {
                    let (train, held) = select::tabular_fold(t, &mask)?;
                    let kind = super::model_of::tabular_loss(config);
                    let ex = match config.horizon {
                        Some(h) => train.unrolled_examples(kind, config.loss_scale, h)?,
                        None => train.examples(kind, config.loss_scale)?,
                    };
                    let fit = params(0.0, step).fit_tabular_observed(&ex, &mut poll)?;
                    stopped(&fit.history, max, &mut poll)?;
                    candidates
                        .iter()
                        .map(|&t| {
                            let m = prefix(&fit.model, t);
                            disagreement(&held, &|e: &TabularExample| {
                                m.tabular_reward(e.features())
                            })
                        })
                        .collect::<Result<_, _>>()?
                }
            };
            scores.extend(part);
        }
        for (all, s) in fold_scores.iter_mut().zip(scores) {
            all.push(s);
        }
    }
    let trials: Vec<TreeTrial> = settings
        .iter()
        .zip(fold_scores)
        .map(|(&(step, trees), fold_scores)| TreeTrial {
            step,
            trees,
            score: fold_scores.iter().sum::<f64>() / folds as f64,
            fold_scores,
        })
        .collect();
    let best = pick(&trials, matches!(dataset, Dataset::Tabular(_)));
    let selection = TreeSelection {
        trials,
        best,
        folds,
        held_out,
        metric,
    };
    Ok((
        selection.chosen(),
        selection.chosen_step(),
        TreesChoice::Selected(selection),
    ))
}

/// Fits a linear base cost θ_b = (bias, w…) to a dataset (what the pipeline fitted to the
/// whole dataset, for each fold of the choice).
pub(crate) type BaseFit<'a> =
    dyn Fn(&Dataset, &mut dyn Observer) -> Result<Vec<f64>, TrainError> + 'a;

/// The chosen trial: the lowest mean score (ties to the larger step and fewer trees, the
/// first); with `one_se`, the one-standard-error rule (Breiman et al. 1984, as glmnet's
/// `lambda.1se`): among the trials whose mean score is within one standard error (over the
/// folds) of the lowest, the least complex, complexity η·√trees (the trees' total step
/// Σ_t η/√t ≈ 2η√T). Used on tabular data, whose score — a share of a few held-out
/// demonstrations' steps — is too coarse for the lowest mean alone (objectworld, 16
/// demonstrations, 8 worlds of seed 1: unseen-world EVD 12.39 → 11.89; 8 fresh worlds of
/// seed 2: 9.45 → 9.46, training-world EVD 7.88 → 7.10; on grids, where it chose 10 trees
/// of the nonlinear expert's 500, 1.18 → 1.26, so not there).
fn pick(trials: &[TreeTrial], one_se: bool) -> usize {
    let lowest = (0..trials.len()).fold(0, |b, i| {
        if trials[i].score < trials[b].score {
            i
        } else {
            b
        }
    });
    if !one_se {
        return lowest;
    }
    let t = &trials[lowest];
    let n = t.fold_scores.len() as f64;
    let var = t
        .fold_scores
        .iter()
        .map(|x| (x - t.score).powi(2))
        .sum::<f64>()
        / (n - 1.0).max(1.0);
    let limit = t.score + (var / n).sqrt();
    let complexity = |t: &TreeTrial| t.step * (t.trees as f64).sqrt();
    // the first of equally complex ones (the listing order: larger step, fewer trees)
    (0..trials.len())
        .filter(|&i| trials[i].score <= limit)
        .fold(lowest, |b, i| {
            if complexity(&trials[i]) < complexity(&trials[b]) {
                i
            } else {
                b
            }
        })
}

/// What the tabular score of the number of trees measures.
const TABULAR_TREES_METRIC: &str =
    "share of held-out demonstrated actions that are not optimal under the learned reward";

/// The share of held-out demonstrated (state, action) steps whose action is not optimal
/// under the reward `reward_of` gives each held-out example (on its original MDP), over all
/// held-out steps. Unlike the greedy policy's action loss it asks only about the states the
/// demonstrations visit, so it does not depend on where a wrong policy wanders.
fn disagreement(
    held: &[select::HeldOutExample],
    reward_of: &dyn Fn(&TabularExample) -> Vec<f64>,
) -> Result<f64, LearnError> {
    let (mut wrong, mut steps) = (0.0, 0.0);
    for (i, e, demos) in held {
        let n: f64 = demos.iter().map(|d| d.len() as f64).sum();
        let gap = e
            .policy_gap_for(&reward_of(e), demos)
            .map_err(|err| err.at(*i))?;
        wrong += (1.0 - gap.agreement) * n;
        steps += n;
    }
    Ok(wrong / steps.max(1.0))
}

/// The first `trees` trees of `model` (all of them when it has fewer: a fit that stopped
/// early because its gradient vanished is its own continuation).
fn prefix(model: &LearchModel, trees: usize) -> LearchModel {
    let t = trees.min(model.trees.len());
    LearchModel {
        theta: model.theta.clone(),
        trees: model.trees[..t].to_vec(),
        steps: model.steps[..t].to_vec(),
        base: model.base.clone(),
    }
}

/// A fold's fit that ended before its budget because the caller asked ends the choice.
fn stopped(history: &[f64], max: usize, poll: &mut PollOnly<'_>) -> Result<(), LearnError> {
    if history.len() < max && poll.0.poll() == crate::learn::Control::Stop {
        return Err(LearnError::Interrupted(history.len()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial(step: f64, trees: usize, folds: &[f64]) -> TreeTrial {
        TreeTrial {
            step,
            trees,
            score: folds.iter().sum::<f64>() / folds.len() as f64,
            fold_scores: folds.to_vec(),
        }
    }

    #[test]
    fn the_one_standard_error_rule_takes_the_least_complex_trial_within_one_error() {
        let trials = vec![
            trial(0.5, 10, &[0.30, 0.34, 0.32]), // mean 0.32, complexity 1.58
            trial(0.5, 200, &[0.20, 0.30, 0.25]), // the lowest: 0.25 ± 0.0289
            trial(0.1, 50, &[0.26, 0.28, 0.27]), // 0.27 ≤ 0.279: within; complexity 0.71
            trial(0.1, 10, &[0.27, 0.31, 0.29]), // 0.29: outside
        ];
        assert_eq!(pick(&trials, false), 1);
        assert_eq!(pick(&trials, true), 2);
        // no other trial within one error: the lowest
        let tight = vec![
            trial(0.5, 200, &[0.25, 0.25, 0.25]),
            trial(0.1, 10, &[0.26; 3]),
        ];
        assert_eq!(pick(&tight, true), 0);
    }
}
