//! Abbeel & Ng's projection method, tabular data ([`crate::learn::projection`]).

use super::{
    check_iterations, check_tolerance, not_planned, require_free, Examples, Fit, FitDetail,
    FitReport, Fitted, FittedCost, Problem,
};
use crate::learn::projection::ProjectionParams;
use crate::learn::{Observer, StopReason};
use crate::train::TrainError;
use serde::{Deserialize, Serialize};

/// The projection method's options.
///
/// ```
/// use mmp::learn::Silent;
/// use mmp::train::{read_dataset, train, LearnerParams, ProjectionOptions, TrainConfig};
///
/// let data = read_dataset("examples/tabular.json".as_ref())?;
/// let params = LearnerParams::Projection(ProjectionOptions { iterations: 20, tolerance: 1e-3 });
/// let t = train(&data, &TrainConfig::from(params), &mut Silent)?;
/// let mixture = t.model.training.mixture.unwrap();
/// assert!((mixture.iter().sum::<f64>() - 1.0).abs() < 1e-9);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ProjectionOptions {
    /// Rounds (one optimal policy each).
    pub iterations: usize,
    /// ε: stop once the margin falls below it (floored at 1e-12).
    pub tolerance: f64,
}

impl Default for ProjectionOptions {
    fn default() -> Self {
        ProjectionOptions {
            iterations: 500,
            tolerance: 1e-6,
        }
    }
}

impl Fit for ProjectionOptions {
    fn validate(&self) -> Result<(), TrainError> {
        check_iterations(self.iterations)?;
        check_tolerance(self.tolerance)
    }

    fn fit(&self, problem: Problem<'_>, observer: &mut dyn Observer) -> Result<Fitted, TrainError> {
        let examples = match problem.examples {
            Examples::Tabular(e) => e,
            Examples::Grid(_) => return Err(crate::train::config_error(
                "algorithm",
                "projection: grid datasets train with bundle, subgradient, qp, maxent or learch (the projection method takes tabular datasets)",
            )),
            Examples::Graph(_) => return Err(crate::train::config_error(
                "algorithm",
                "projection: graph datasets train with bundle, subgradient, qp or learch (the projection method takes tabular datasets)",
            )),
            Examples::Planned(_) => return Err(not_planned("projection")),
            Examples::Waypoints(_) => return Err(super::waypoints_need_maxent()),
        };
        require_free(problem.bounds, "the projection method")?;
        let fit = ProjectionParams {
            epsilon: self.tolerance.max(1e-12),
            max_iterations: self.iterations,
        }
        .fit_observed(examples, observer)?;
        Ok(Fitted {
            report: FitReport::plain(
                fit.best_distance,
                fit.margins.len(),
                StopReason::Iterations,
                FitDetail::Projection {
                    converged: fit.converged,
                    margins: fit.margins,
                    mixture: fit.mixture,
                    mixture_distance: fit.mixture_distance,
                    rewards: fit.rewards,
                },
            ),
            cost: FittedCost::Linear(fit.best_reward),
        })
    }
}
