//! Maximum (causal) entropy IRL: L-BFGS on tabular data ([`crate::learn::maxent`]),
//! goal-conditioned path distributions with projected L-BFGS over the positive-cost box on
//! grid data ([`crate::learn::maxent_grid`]) and on graph data
//! ([`crate::learn::maxent_graph`]).

use super::{
    check, check_iterations, not_planned, require_free, Examples, Fit, FitDetail, FitReport,
    Fitted, FittedCost, Problem,
};
use crate::learn::maxent::{Horizon, MaxEntParams};
use crate::learn::maxent_grid::{GridHorizon, GridMaxEntParams};
use crate::learn::{Bounds, LearnError, Observer, SoftPathFit, StopReason, POSITIVITY_EPSILON};
use crate::train::TrainError;
use serde::{Deserialize, Serialize};

/// MaxEnt's options (the horizon is the run's, [`crate::train::TrainConfig::horizon`]).
///
/// ```
/// use mmp::learn::Silent;
/// use mmp::train::{read_dataset, train, LearnerParams, MaxEntOptions, TrainConfig};
///
/// let data = read_dataset("examples/tabular.json".as_ref())?;
/// let params = LearnerParams::MaxEnt(MaxEntOptions { lambda: Some(0.0), iterations: 50 });
/// let t = train(&data, &TrainConfig::from(params), &mut Silent)?;
/// assert!(t.model.objective.is_finite()); // mean negative log-likelihood
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MaxEntOptions {
    /// λ of λ/2‖θ‖² (≥ 0; 0: no regularisation). `None`: [`crate::train::DEFAULT_LAMBDA`].
    pub lambda: Option<f64>,
    /// L-BFGS iterations.
    pub iterations: usize,
}

impl Default for MaxEntOptions {
    fn default() -> Self {
        MaxEntOptions {
            lambda: None,
            iterations: 500,
        }
    }
}

impl MaxEntOptions {
    fn lambda_value(&self) -> f64 {
        self.lambda.unwrap_or(crate::train::DEFAULT_LAMBDA)
    }
}

impl MaxEntOptions {
    /// Goal-conditioned MaxEnt over paths (grids) or routes (graphs), whose horizon counts
    /// `unit`: the run's horizon, or twice the expert's; no loss to augment, so the box is the
    /// positive-cost box at loss scale 0.
    fn fit_paths(
        &self,
        problem: Problem<'_>,
        unit: &'static str,
        fit: impl FnOnce(&GridMaxEntParams, &Bounds) -> Result<SoftPathFit, LearnError>,
    ) -> Result<Fitted, TrainError> {
        let horizon = match problem.horizon {
            Some(h) => GridHorizon::Steps(h),
            None => GridHorizon::Factor(2.0),
        };
        let bounds = Bounds::positive_costs(problem.bounds.dim(), 0.0, POSITIVITY_EPSILON);
        let params = GridMaxEntParams {
            lambda: self.lambda_value(),
            iterations: self.iterations,
            horizon,
            ..Default::default()
        };
        let fit = fit(&params, &bounds)?;
        Ok(Fitted {
            report: FitReport::plain(
                fit.objective,
                fit.iterations,
                StopReason::Iterations,
                FitDetail::PathMaxEnt {
                    projected_gradient: fit.projected_gradient,
                    history: fit.history,
                    horizon,
                    unit,
                },
            ),
            cost: FittedCost::Linear(fit.weights),
        })
    }
}

impl Fit for MaxEntOptions {
    fn validate(&self) -> Result<(), TrainError> {
        if let Some(l) = self.lambda {
            check(
                l.is_finite() && l >= 0.0,
                "lambda",
                format!("{l} must be finite and ≥ 0 for algorithm maxent"),
            )?;
        }
        check_iterations(self.iterations)
    }

    fn fit(&self, problem: Problem<'_>, observer: &mut dyn Observer) -> Result<Fitted, TrainError> {
        match problem.examples {
            Examples::Tabular(examples) => {
                require_free(problem.bounds, "tabular MaxEnt")?;
                let horizon = match problem.horizon {
                    Some(h) => Horizon::Finite(h),
                    None => Horizon::Discounted { tolerance: 1e-10 },
                };
                let fit = MaxEntParams {
                    lambda: self.lambda_value(),
                    iterations: self.iterations,
                    horizon,
                    ..Default::default()
                }
                .fit_observed(examples, observer)?;
                Ok(Fitted {
                    report: FitReport::plain(
                        fit.objective,
                        fit.iterations,
                        fit.stop,
                        FitDetail::MaxEnt {
                            gradient_norm: fit.gradient_norm,
                        },
                    ),
                    cost: FittedCost::Linear(fit.weights),
                })
            }
            Examples::Grid(examples) => self.fit_paths(problem, "moves", |params, bounds| {
                params.fit_observed(examples, bounds, observer)
            }),
            Examples::Graph(examples) => self.fit_paths(problem, "edges", |params, bounds| {
                params.fit_graph_observed(examples, bounds, observer)
            }),
            Examples::Waypoints(demos) => self.fit_paths(problem, "moves", |params, bounds| {
                params.fit_waypoints(demos, bounds, observer)
            }),
            Examples::Planned(_) => Err(not_planned("maxent")),
        }
    }

    fn own_horizon(&self) -> bool {
        true
    }

    fn records_loss(&self, examples: Examples<'_>) -> bool {
        !matches!(
            examples,
            Examples::Grid(_) | Examples::Graph(_) | Examples::Waypoints(_)
        )
    }
}
