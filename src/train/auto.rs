//! How λ is decided when the configuration does not fix it.
//!
//! A fixed λ is the wrong answer on most data: the MMP objective's λ trades the margin
//! against ‖w‖², and the scale at which that trade is right depends on the features, the
//! loss and the number of demonstrations (on gymnasium's FrozenLake 8×8 the default 0.01
//! learns a policy no better than random; 10⁻⁵ the expert's). So an MMP learner (bundle,
//! subgradient, QP) with no λ given chooses it by the cross-validation of
//! [`crate::select`] whenever
//!
//! * there are at least [`MIN_HELD_OUT_UNITS`] units to hold out (grid paths, tabular
//!   examples, or the demonstrations of a single tabular example), and
//! * the estimated time of the selection ([`selection_seconds`]) is at most
//!   [`AUTO_BUDGET_SECONDS`] on one core;
//!
//! and otherwise uses [`DEFAULT_LAMBDA`] and says why ([`LambdaChoice::Default`]). A given λ
//! is used as it is; asking for selection explicitly runs it whatever it costs.

use super::{Algorithm, Dataset, SelectConfig, TrainConfig};
use std::fmt;

/// λ when none is given and the automatic choice does not apply.
pub const DEFAULT_LAMBDA: f64 = 0.01;

/// The fewest held-out units (paths, examples or demonstrations) for an automatic choice:
/// one per fold of the default 5-fold split.
pub const MIN_HELD_OUT_UNITS: usize = 5;

/// The most estimated one-core seconds an automatic choice may take ([`selection_seconds`]).
pub const AUTO_BUDGET_SECONDS: f64 = 60.0;

/// Bundle iterations assumed per fold and candidate by [`selection_seconds`] (typical to the
/// default tolerance on the project's and gymnasium's data: 6–40).
const ITERATIONS_PER_FIT: f64 = 30.0;

/// One-core seconds per grid cell of one loss-augmented plan, with the rest of a bundle
/// iteration (about twice what `mmp train --select` measured on `mmp gen nav` data: 8 paths
/// on two 256² maps chose λ in 6.5 s, on two 512² maps in 27.6 s, 1.5·10⁻⁸ s per cell at
/// the iterations those fits took; the grid planner searches 1024² cells one-to-all in
/// about 0.025 s).
const SECONDS_PER_CELL: f64 = 3e-8;

/// One-core seconds per edge of one loss-augmented route search (bidirectional, or A* with
/// landmarks on large graphs; a route search stops when its route is known): measured 6e-9
/// on the 10 000-node networks of `mmp gen graph` (35 000 edges, 0.2 ms a route), 7.4e-9 on
/// 100 000 nodes, 3.9e-9 on 1 M nodes (landmarks; 2.1e-8 on 10 000 nodes before the searches
/// were bidirectional).
const SECONDS_PER_EDGE: f64 = 7e-9;

/// One-core seconds per transition and sweep of value iteration.
const SECONDS_PER_TRANSITION_SWEEP: f64 = 4e-9;

/// Where the λ of a run came from.
#[derive(Debug, Clone, PartialEq)]
pub enum LambdaChoice {
    /// The configuration fixed it.
    Given,
    /// Cross-validation chose it; `automatic`: because no λ was given (rather than asked
    /// for explicitly).
    Selected {
        /// Whether because no λ was given (rather than asked for explicitly).
        automatic: bool,
    },
    /// [`DEFAULT_LAMBDA`], since the automatic choice did not apply.
    Default(AutoSkip),
}

/// Why λ was not chosen automatically.
#[derive(Debug, Clone, PartialEq)]
pub enum AutoSkip {
    /// The learner does not minimise the MMP objective (MaxEnt, projection, LEARCH).
    Learner(Algorithm),
    /// Too few units to hold out.
    FewUnits {
        /// Units (paths, examples or demonstrations) there are to hold out.
        units: usize,
        /// What the units are (`paths`, `examples`, `demonstrations`).
        what: &'static str,
    },
    /// The selection would take longer than [`AUTO_BUDGET_SECONDS`].
    Budget {
        /// The estimated seconds of the selection.
        seconds: f64,
    },
    /// Waypoint demonstrations (completed during training; cross-validation needs paths).
    Waypoints,
    /// A warm start was given (its λ is the caller's business).
    WarmStart,
    /// Training whose planning runs elsewhere (shards) does not cross-validate.
    Remote,
}

impl fmt::Display for AutoSkip {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AutoSkip::Learner(a) => write!(f, "{} does not take λ selection", a.name()),
            AutoSkip::FewUnits { units, what } => write!(
                f,
                "{units} {what} to hold out, cross-validation needs at least {MIN_HELD_OUT_UNITS}"
            ),
            AutoSkip::Budget { seconds } => write!(
                f,
                "cross-validation would take about {seconds:.0} s (more than {AUTO_BUDGET_SECONDS:.0} s)"
            ),
            AutoSkip::Waypoints => write!(f, "waypoint demonstrations are not cross-validated"),
            AutoSkip::WarmStart => write!(f, "a warm start was given"),
            AutoSkip::Remote => write!(f, "distributed training does not cross-validate"),
        }
    }
}

impl fmt::Display for LambdaChoice {
    /// A phrase that follows "λ = x ": "(chosen by cross-validation, automatically)".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LambdaChoice::Given => write!(f, "(given)"),
            LambdaChoice::Selected { automatic: true } => write!(
                f,
                "(chosen by cross-validation since none was given; a given λ is used as it is)"
            ),
            LambdaChoice::Selected { automatic: false } => {
                write!(f, "(chosen by cross-validation)")
            }
            LambdaChoice::Default(AutoSkip::Learner(a)) => write!(
                f,
                "(the default; {} does not choose λ by cross-validation)",
                a.name()
            ),
            // selection refuses waypoint data
            LambdaChoice::Default(why @ AutoSkip::Waypoints) => write!(
                f,
                "(the default: not chosen automatically because {why}; give λ)"
            ),
            LambdaChoice::Default(why) => write!(
                f,
                "(the default: not chosen automatically because {why}; give λ, or ask for selection)"
            ),
        }
    }
}

impl LambdaChoice {
    /// A short tag for model files: `given`, `cross-validation`, `automatic
    /// cross-validation` or `default`.
    pub fn tag(&self) -> &'static str {
        match self {
            LambdaChoice::Given => "given",
            LambdaChoice::Selected { automatic: false } => "cross-validation",
            LambdaChoice::Selected { automatic: true } => "automatic cross-validation",
            LambdaChoice::Default(_) => "default",
        }
    }
}

/// What [`plan`] decided: train at a fixed λ, or select it first.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum LambdaPlan {
    Fixed(f64, LambdaChoice),
    Select(SelectConfig, LambdaChoice),
}

/// The held-out units of `dataset` and what they are.
pub fn held_out_units(dataset: &Dataset) -> (usize, &'static str) {
    match dataset {
        Dataset::Grid(g) => (g.maps.iter().map(|m| m.paths.len()).sum(), "paths"),
        Dataset::Graph(g) => (g.graphs.iter().map(|r| r.routes.len()).sum(), "routes"),
        Dataset::Tabular(t) if t.examples.len() >= 2 => (t.examples.len(), "examples"),
        Dataset::Tabular(t) => (
            t.examples.first().map_or(0, |r| r.demos.len()),
            "demonstrations",
        ),
    }
}

/// Estimated one-core seconds of cross-validating `select` on `dataset`: folds × candidates
/// × [`ITERATIONS_PER_FIT`] bundle iterations, each planning the training part of every
/// fold (about (k−1)/k of the data) once; a grid plan costs [`SECONDS_PER_CELL`] per cell of
/// its map, a route [`SECONDS_PER_EDGE`] per edge of its graph, a tabular plan [`SECONDS_PER_TRANSITION_SWEEP`] per transition and sweep, with
/// T sweeps on the T-step unrolled MDP and min(1/(1−γ), 1000) otherwise.
pub fn selection_seconds(dataset: &Dataset, select: &SelectConfig, horizon: Option<usize>) -> f64 {
    let candidates = select.lambdas.len() * select.loss_scales.as_ref().map_or(1, Vec::len);
    let folds = select.folds.max(2) as f64;
    folds * candidates as f64 * ITERATIONS_PER_FIT * pass_seconds(dataset, horizon) * (folds - 1.0)
        / folds
}

/// Estimated one-core seconds of planning every example of `dataset` once (see
/// [`selection_seconds`] for the per-plan costs).
pub(crate) fn pass_seconds(dataset: &Dataset, horizon: Option<usize>) -> f64 {
    match dataset {
        Dataset::Grid(g) => g
            .maps
            .iter()
            .map(|m| (m.map.rows() * m.map.cols() * m.paths.len()) as f64 * SECONDS_PER_CELL)
            .sum(),
        Dataset::Graph(g) => g
            .graphs
            .iter()
            .map(|r| (r.map.graph().n_edges() * r.routes.len()) as f64 * SECONDS_PER_EDGE)
            .sum(),
        Dataset::Tabular(t) => t
            .examples
            .iter()
            .map(|r| {
                let sweeps = match horizon {
                    Some(h) => h as f64,
                    None => (1.0 / (1.0 - r.mdp.discount()).max(1e-3)).min(1000.0),
                };
                r.mdp.n_transitions() as f64 * sweeps * SECONDS_PER_TRANSITION_SWEEP
            })
            .sum(),
    }
}

/// Decides how `config` gets its λ on `dataset` (the configuration is validated already).
pub(crate) fn plan(dataset: &Dataset, config: &TrainConfig) -> LambdaPlan {
    if let Some(select) = &config.select {
        return LambdaPlan::Select(select.clone(), LambdaChoice::Selected { automatic: false });
    }
    if let Some(l) = config.learner.lambda() {
        return LambdaPlan::Fixed(l, LambdaChoice::Given);
    }
    match auto_skip(dataset, config) {
        Some(why) => LambdaPlan::Fixed(DEFAULT_LAMBDA, LambdaChoice::Default(why)),
        None => LambdaPlan::Select(
            SelectConfig::default(),
            LambdaChoice::Selected { automatic: true },
        ),
    }
}

/// Whether the cross-validation of `select` chooses the weights' signs as well as λ: they
/// are not given, the data are grid or graph data (tabular rewards take either sign
/// already), and — for an automatic choice — the two selections together (one on the
/// complement features) are estimated within [`AUTO_BUDGET_SECONDS`].
pub(crate) fn chooses_signs(
    dataset: &Dataset,
    config: &TrainConfig,
    select: &SelectConfig,
    automatic: bool,
) -> bool {
    config.signed_weights.is_none()
        && matches!(dataset, Dataset::Grid(_) | Dataset::Graph(_))
        && (!automatic
            || 2.0 * selection_seconds(dataset, select, config.horizon) <= AUTO_BUDGET_SECONDS)
}

/// Why the automatic choice does not apply to `config` on `dataset`, if it does not.
fn auto_skip(dataset: &Dataset, config: &TrainConfig) -> Option<AutoSkip> {
    if !config.algorithm().is_mmp() {
        return Some(AutoSkip::Learner(config.algorithm()));
    }
    if dataset.has_waypoints() {
        return Some(AutoSkip::Waypoints);
    }
    if config.learner.start().is_some() {
        return Some(AutoSkip::WarmStart);
    }
    let (units, what) = held_out_units(dataset);
    if units < MIN_HELD_OUT_UNITS {
        return Some(AutoSkip::FewUnits { units, what });
    }
    let seconds = selection_seconds(dataset, &SelectConfig::default(), config.horizon);
    if seconds > AUTO_BUDGET_SECONDS {
        return Some(AutoSkip::Budget { seconds });
    }
    None
}
