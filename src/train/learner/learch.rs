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
    /// η of the step η_t = η/√t (> 0).
    pub step: f64,
    /// Grid data: the multiplicative margin α ∈ [0, 1) of the loss-augmented cost
    /// c·(1 − α·m) (tabular data add the loss to the reward instead).
    pub margin: f64,
    /// Graph data: the linear cost θ_b = (bias, w…) the trees multiply, c = (θ_b·(1, φ))·
    /// exp(s(φ)). `None`: the pipeline fits the default linear learner first and boosts on
    /// its model (`train`); a fit through [`Fit`] alone then boosts from c = exp(s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<Vec<f64>>,
}

impl Default for LearchOptions {
    fn default() -> Self {
        LearchOptions {
            iterations: None,
            depth: 3,
            step: 0.5,
            margin: 0.5,
            base: None,
        }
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
        check(
            self.step.is_finite() && self.step > 0.0,
            "learch_step",
            format!("{} must be finite and > 0", self.step),
        )?;
        check(
            self.margin.is_finite() && (0.0..1.0).contains(&self.margin),
            "learch_margin",
            format!("{} must lie in [0, 1)", self.margin),
        )
    }

    fn fit(&self, problem: Problem<'_>, observer: &mut dyn Observer) -> Result<Fitted, TrainError> {
        let params = |margin| LearchParams {
            iterations: self
                .iterations
                .unwrap_or(crate::train::DEFAULT_LEARCH_TREES),
            step: self.step,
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
                params(self.margin).fit_observed(e, observer)?,
                Some(self.margin),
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
                params(self.margin).fit_graph_observed(e, self.base.as_deref(), observer)?,
                Some(self.margin),
            ),
            Examples::Planned(_) => return Err(not_planned("learch")),
        };
        Ok(Fitted {
            report: FitReport::plain(
                fit.history.last().copied().unwrap_or(f64::NAN),
                fit.history.len(),
                StopReason::Iterations,
                FitDetail::Learch {
                    depth: self.depth,
                    step: self.step,
                    margin,
                    trees: fit.model.trees.len(),
                },
            ),
            cost: FittedCost::Learch(fit.model),
        })
    }
}
