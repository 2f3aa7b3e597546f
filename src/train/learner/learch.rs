//! LEARCH / MMPBoost: exponentiated functional gradient with regression trees
//! ([`crate::learn::learch`]).

use super::{
    check, check_iterations, not_planned, require_free, Examples, Fit, FitDetail, FitReport,
    Fitted, FittedCost, Problem,
};
use crate::learn::learch::LearchParams;
use crate::learn::{Observer, StopReason};
use crate::train::TrainError;
use serde::{Deserialize, Serialize};

/// LEARCH's options.
///
/// ```
/// use mmp::learn::Silent;
/// use mmp::train::{read_dataset, train, LearchOptions, LearnerParams, TrainConfig};
///
/// let data = read_dataset("examples/nav/train/manifest.json".as_ref())?;
/// let params = LearnerParams::Learch(LearchOptions { iterations: Some(10), depth: 2, ..Default::default() });
/// let t = train(&data, &TrainConfig::from(params), &mut Silent)?;
/// assert_eq!(t.model.training.trees, Some(10));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LearchOptions {
    /// Trees (iterations); `None`: chosen by cross-validation when the data allow it, else
    /// [`crate::train::DEFAULT_LEARCH_TREES`] ([`crate::train::trees`]).
    pub iterations: Option<usize>,
    /// Regression-tree depth (0: the log-linear variant).
    pub depth: usize,
    /// η of the step η_t = η/√t (> 0); `None`: [`LEARCH_STEP`] on grid and tabular data,
    /// [`GRAPH_LEARCH_STEP`] on graphs ([`LearchOptions::step_for`]).
    pub step: Option<f64>,
    /// Grid and graph data: the multiplicative margin α ∈ [0, 1) of the loss-augmented cost
    /// c·(1 − α·m) (tabular data add the loss to the reward instead); `None`:
    /// [`LEARCH_MARGIN`] on grids, [`GRAPH_LEARCH_MARGIN`] on graphs.
    pub margin: Option<f64>,
    /// Graph data: the linear cost θ_b = (bias, w…) the trees multiply, c = (θ_b·(1, φ))·
    /// exp(s(φ)). `None`: the pipeline fits the default linear learner first and boosts on
    /// its model (`train`); a fit through [`Fit`] alone then boosts from c = exp(s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<Vec<f64>>,
}

/// LEARCH's step η on grid and tabular data, where the trees build the whole cost from
/// c = exp(0) = 1.
pub const LEARCH_STEP: f64 = 0.5;

/// LEARCH's multiplicative margin on grids.
pub const LEARCH_MARGIN: f64 = 0.5;

/// LEARCH's step η on graphs, where the trees multiply the linear model's cost: each tree
/// rescales every edge of a feature region by e^{±η/√t}, and corrections to a model within
/// a fraction of a percent of the driver must be small (BENCHMARKS.md, route quality: η 0.5
/// made the routes 3–4 % costlier than the base alone; 0.02 made them closer).
pub const GRAPH_LEARCH_STEP: f64 = 0.02;

/// LEARCH's margin on graphs: none, since the linear base already carries the Hamming
/// margin (its own loss-augmented fit) and a multiplicative one on top asks every route to
/// beat the others by a share of their cost no model can give (0.5: 2–3 % costlier routes
/// than the base alone).
pub const GRAPH_LEARCH_MARGIN: f64 = 0.0;

impl Default for LearchOptions {
    fn default() -> Self {
        LearchOptions {
            iterations: None,
            depth: 3,
            step: None,
            margin: None,
            base: None,
        }
    }
}

impl LearchOptions {
    /// The step η on graph data (`graph`) or the other kinds: the given one or the kind's
    /// default.
    pub fn step_for(&self, graph: bool) -> f64 {
        self.step.unwrap_or(if graph {
            GRAPH_LEARCH_STEP
        } else {
            LEARCH_STEP
        })
    }
    /// The margin α on graph data (`graph`) or grids: the given one or the kind's default.
    pub fn margin_for(&self, graph: bool) -> f64 {
        self.margin.unwrap_or(if graph {
            GRAPH_LEARCH_MARGIN
        } else {
            LEARCH_MARGIN
        })
    }
}

impl Fit for LearchOptions {
    fn validate(&self) -> Result<(), TrainError> {
        if let Some(n) = self.iterations {
            // 0 trees: the base cost alone, what the trees' choice may pick on graphs
            if !(n == 0 && self.base.is_some()) {
                check_iterations(n)?;
            }
        }
        if let Some(step) = self.step {
            check(
                step.is_finite() && step > 0.0,
                "learch_step",
                format!("{step} must be finite and > 0"),
            )?;
        }
        match self.margin {
            Some(m) => check(
                m.is_finite() && (0.0..1.0).contains(&m),
                "learch_margin",
                format!("{m} must lie in [0, 1)"),
            ),
            None => Ok(()),
        }
    }

    fn fit(&self, problem: Problem<'_>, observer: &mut dyn Observer) -> Result<Fitted, TrainError> {
        let graph = matches!(problem.examples, Examples::Graph(_));
        let step = self.step_for(graph);
        let params = |margin| LearchParams {
            iterations: self
                .iterations
                .unwrap_or(crate::train::default_trees(graph)),
            step,
            depth: self.depth,
            min_leaf: 5,
            margin,
        };
        if self.base.is_some() && !matches!(problem.examples, Examples::Graph(_)) {
            return Err(crate::train::config_error(
                "learch_base",
                "a linear base cost applies to graph datasets only",
            ));
        }
        let (fit, margin) = match problem.examples {
            Examples::Grid(e) => (
                params(self.margin_for(false)).fit_observed(e, observer)?,
                Some(self.margin_for(false)),
            ),
            // tabular LEARCH adds the loss to the reward: no multiplicative margin
            Examples::Tabular(e) => {
                require_free(
                    problem.bounds,
                    "LEARCH (costs are positive by construction)",
                )?;
                (params(0.0).fit_tabular_observed(e, observer)?, None)
            }
            Examples::Graph(e) => (
                params(self.margin_for(true)).fit_graph_observed(
                    e,
                    self.base.as_deref(),
                    observer,
                )?,
                Some(self.margin_for(true)),
            ),
            Examples::Planned(_) => return Err(not_planned("learch")),
            Examples::Waypoints(_) => return Err(super::waypoints_need_maxent()),
        };
        Ok(Fitted {
            report: FitReport::plain(
                fit.history.last().copied().unwrap_or(f64::NAN),
                fit.history.len(),
                StopReason::Iterations,
                FitDetail::Learch {
                    depth: self.depth,
                    step,
                    margin,
                    trees: fit.model.trees.len(),
                },
            ),
            cost: FittedCost::Learch(fit.model),
        })
    }
}
