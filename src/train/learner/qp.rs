//! The MMP problem-specific QP, solved exactly by Clarabel ([`crate::learn::qp`]).

use super::{
    check_iterations, check_positive_lambda, not_planned, Examples, Fit, FitDetail, FitReport,
    Fitted, FittedCost, Problem,
};
use crate::learn::qp::QpParams;
use crate::learn::{Observer, StopReason, TabularExample};
use crate::train::TrainError;
use serde::{Deserialize, Serialize};

/// The QP's options.
///
/// ```
/// use mmp::learn::Silent;
/// use mmp::train::{read_dataset, train, BundleOptions, LearnerParams, QpOptions, TrainConfig};
///
/// let data = read_dataset("examples/tabular.json".as_ref())?;
/// let qp = LearnerParams::Qp(QpOptions { lambda: Some(0.1), ..Default::default() });
/// let bundle = LearnerParams::Bundle(BundleOptions { lambda: Some(0.1), ..Default::default() });
/// let exact = train(&data, &TrainConfig::from(qp), &mut Silent)?.model.objective;
/// let certified = train(&data, &TrainConfig::from(bundle), &mut Silent)?.model.objective;
/// assert!((exact - certified).abs() <= 1e-4 * exact.abs()); // the same optimum
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct QpOptions {
    /// λ of λ/2‖w‖² (> 0); `None` as for [`super::BundleOptions::lambda`].
    pub lambda: Option<f64>,
    /// Clarabel's interior-point iteration limit (it needs ~20–60).
    pub iterations: usize,
}

impl Default for QpOptions {
    fn default() -> Self {
        QpOptions {
            lambda: None,
            iterations: 500,
        }
    }
}

impl QpOptions {
    /// The learner's own parameters at the λ of a fixed-λ run.
    pub fn params(&self) -> QpParams {
        QpParams {
            lambda: self.lambda.unwrap_or(crate::train::DEFAULT_LAMBDA),
            max_iterations: u32::try_from(self.iterations).unwrap_or(u32::MAX),
            ..Default::default()
        }
    }
}

/// Examples converted one by one to tabular MDPs; an error names its example.
fn as_tabular(
    each: impl Iterator<Item = Result<TabularExample, crate::learn::FieldError>>,
) -> Result<Vec<TabularExample>, TrainError> {
    Ok(each
        .enumerate()
        .map(|(i, e)| e.map_err(|e| e.at(i)))
        .collect::<Result<_, _>>()?)
}

impl Fit for QpOptions {
    fn validate(&self) -> Result<(), TrainError> {
        check_positive_lambda(self.lambda, "qp")?;
        check_iterations(self.iterations)
    }

    fn fit(&self, problem: Problem<'_>, observer: &mut dyn Observer) -> Result<Fitted, TrainError> {
        // grid paths become the equivalent tabular examples (one state per cell)
        let converted: Vec<TabularExample>;
        let examples = match problem.examples {
            Examples::Tabular(e) => e,
            Examples::Grid(g) => {
                converted = as_tabular(g.iter().map(|e| e.to_tabular()))?;
                &converted
            }
            Examples::Graph(g) => {
                converted = as_tabular(g.iter().map(|e| e.to_tabular()))?;
                &converted
            }
            Examples::Planned(_) => return Err(not_planned("qp")),
            Examples::Waypoints(_) => return Err(super::waypoints_need_maxent()),
        };
        let fit = self
            .params()
            .fit_observed(examples, problem.bounds, observer)?;
        Ok(Fitted {
            report: FitReport::plain(
                fit.objective,
                fit.iterations as usize,
                StopReason::Iterations,
                FitDetail::Qp {
                    status: fit.status,
                    variables: fit.n_variables,
                    constraints: fit.n_constraints,
                },
            ),
            cost: FittedCost::Linear(fit.weights),
        })
    }
}
