//! The MMP bundle method (cutting planes with a certified gap; [`crate::learn::bundle`]).

use super::{
    check_iterations, check_positive_lambda, check_start, check_tolerance, Certificate, Fit,
    FitDetail, FitReport, Fitted, FittedCost, LearnerSnapshot, Problem,
};
use crate::learn::bundle::{BundleParams, BundleState};
use crate::learn::{Bounds, Observer};
use crate::train::TrainError;
use serde::{Deserialize, Serialize};

/// The bundle method's options.
///
/// ```
/// use mmp::learn::Silent;
/// use mmp::train::{read_dataset, train, BundleOptions, LearnerParams, TrainConfig};
///
/// let data = read_dataset("examples/tabular.json".as_ref())?;
/// let params = LearnerParams::Bundle(BundleOptions { lambda: Some(0.1), ..Default::default() });
/// let t = train(&data, &TrainConfig::from(params), &mut Silent)?;
/// assert!(t.model.training.relative_gap.unwrap() <= 1e-6); // certified
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BundleOptions {
    /// λ of λ/2‖w‖² (> 0). `None`: chosen by cross-validation when the data allows
    /// ([`crate::train::LambdaChoice`]), else [`crate::train::DEFAULT_LAMBDA`].
    pub lambda: Option<f64>,
    /// Rounds, one loss-augmented plan per example each.
    pub iterations: usize,
    /// Stop once the certified relative gap falls below this (0: run every round).
    pub tolerance: f64,
    /// Start from these weights θ₀ (grid: bias first), projected onto the box, instead of
    /// the box's origin (a warm start; the optimum is the same).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<Vec<f64>>,
}

impl Default for BundleOptions {
    fn default() -> Self {
        BundleOptions {
            lambda: None,
            iterations: 500,
            tolerance: 1e-6,
            start: None,
        }
    }
}

impl BundleOptions {
    /// The learner's own parameters at the λ of a fixed-λ run.
    pub fn params(&self) -> BundleParams {
        BundleParams {
            lambda: self.lambda.unwrap_or(crate::train::DEFAULT_LAMBDA),
            iterations: self.iterations,
            tolerance: self.tolerance,
            ..Default::default()
        }
    }
}

/// The start of a resumable learner: a warm start θ₀ (checked against the data's
/// dimension) projected onto the box, or the box's origin.
pub(super) fn start_weights(
    start: &Option<Vec<f64>>,
    bounds: &Bounds,
) -> Result<Vec<f64>, TrainError> {
    match start {
        Some(w) if w.len() != bounds.dim() => Err(crate::train::config_error(
            "start",
            format!("{} weights, the data has {}", w.len(), bounds.dim()),
        )),
        Some(w) => {
            let mut w = w.clone();
            bounds.project(&mut w);
            Ok(w)
        }
        None => Ok(bounds.origin()),
    }
}

impl Fit for BundleOptions {
    fn validate(&self) -> Result<(), TrainError> {
        check_positive_lambda(self.lambda, "bundle")?;
        check_iterations(self.iterations)?;
        check_tolerance(self.tolerance)?;
        check_start(&self.start)?;
        self.params().validate()?;
        Ok(())
    }

    fn fit(&self, problem: Problem<'_>, observer: &mut dyn Observer) -> Result<Fitted, TrainError> {
        self.run(problem, None, observer)
    }

    fn resume(
        &self,
        problem: Problem<'_>,
        state: LearnerSnapshot,
        observer: &mut dyn Observer,
    ) -> Result<Fitted, TrainError> {
        self.run(problem, Some(state), observer)
    }
}

impl BundleOptions {
    /// Fits from `resume`, else from the start.
    fn run(
        &self,
        problem: Problem<'_>,
        resume: Option<LearnerSnapshot>,
        observer: &mut dyn Observer,
    ) -> Result<Fitted, TrainError> {
        let learner = self.params().validate()?;
        let (oracle, bounds) = (problem.examples.oracle()?, problem.bounds);
        let state = match resume {
            Some(LearnerSnapshot::Bundle(s)) => s,
            Some(LearnerSnapshot::Subgradient(_)) => {
                return Err(TrainError::Checkpoint {
                    field: "state",
                    message: "a subgradient state, not the bundle method's".into(),
                })
            }
            None => BundleState::new(start_weights(&self.start, bounds)?, oracle.n_examples()),
        };
        let fit = learner.resume(oracle, bounds, state, observer)?;
        Ok(Fitted {
            report: FitReport {
                objective: fit.objective,
                iterations: fit.iterations,
                stop: fit.stop,
                oracle_calls: Some(fit.oracle_calls),
                certificate: Some(Certificate {
                    lower_bound: fit.lower_bound,
                    gap: fit.gap,
                    tolerance: self.tolerance,
                }),
                detail: FitDetail::Bundle {
                    planes: fit.state.n_planes(),
                },
            },
            cost: FittedCost::Linear(fit.weights),
        })
    }
}
