//! Maximum (causal) entropy IRL: L-BFGS on tabular data ([`crate::learn::maxent`]),
//! goal-conditioned path distributions with projected L-BFGS over the positive-cost box on
//! grid data ([`crate::learn::maxent_grid`]).

use super::{
    check, check_iterations, not_planned, require_free, Examples, Fit, FitDetail, FitReport,
    Fitted, FittedCost, Problem,
};
use crate::learn::maxent::{Horizon, MaxEntParams};
use crate::learn::maxent_grid::{GridHorizon, GridMaxEntParams};
use crate::learn::{Bounds, Observer, StopReason, POSITIVITY_EPSILON};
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
            Examples::Grid(examples) => {
                let horizon = match problem.horizon {
                    Some(h) => GridHorizon::Steps(h),
                    None => GridHorizon::Factor(2.0),
                };
                // no loss to augment: the positive-cost box at loss scale 0
                let bounds = Bounds::positive_costs(problem.bounds.dim(), 0.0, POSITIVITY_EPSILON);
                let fit = GridMaxEntParams {
                    lambda: self.lambda_value(),
                    iterations: self.iterations,
                    horizon,
                    ..Default::default()
                }
                .fit_observed(examples, &bounds, observer)?;
                Ok(Fitted {
                    report: FitReport::plain(
                        fit.objective,
                        fit.iterations,
                        StopReason::Iterations,
                        FitDetail::GridMaxEnt {
                            projected_gradient: fit.projected_gradient,
                            history: fit.history,
                            horizon,
                        },
                    ),
                    cost: FittedCost::Linear(fit.weights),
                })
            }
            Examples::Graph(_) => Err(crate::train::config_error(
                "algorithm",
                "maxent: graph datasets train with bundle, subgradient, qp or learch (MaxEnt on graphs is not built yet)",
            )),
            Examples::Planned(_) => Err(not_planned("maxent")),
        }
    }

    fn own_horizon(&self) -> bool {
        true
    }

    fn records_loss(&self, examples: Examples<'_>) -> bool {
        !matches!(examples, Examples::Grid(_))
    }
}
