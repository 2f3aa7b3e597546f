//! The MMP subgradient method, the paper's ([`crate::learn::subgradient`]).

use super::bundle::start_weights;
use super::{
    check_iterations, check_positive_lambda, check_start, check_tolerance, Certificate, Fit,
    FitDetail, FitReport, Fitted, FittedCost, LearnerSnapshot, Problem,
};
use crate::learn::subgradient::{Mode, StepRule, SubgradientParams};
use crate::learn::{LearnerState, Observer};
use crate::train::TrainError;
use serde::{Deserialize, Serialize};

/// The subgradient method's options.
///
/// ```
/// use mmp::learn::subgradient::{Mode, StepRule};
/// use mmp::train::{LearnerParams, SubgradientOptions};
///
/// let params = LearnerParams::Subgradient(SubgradientOptions {
///     lambda: Some(0.1),
///     step: StepRule::Constant(1.0),
///     mode: Mode::Online,
///     seed: 7,
///     ..Default::default()
/// });
/// params.validate()?; // α = 1 ≤ 1/λ = 10
/// // a constant step above 1/λ is refused before any work
/// let too_long = LearnerParams::Subgradient(SubgradientOptions {
///     lambda: Some(0.1),
///     step: StepRule::Constant(20.0),
///     ..Default::default()
/// });
/// assert!(too_long.validate().is_err());
/// # Ok::<(), mmp::train::TrainError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SubgradientOptions {
    /// λ of λ/2‖w‖² (> 0); `None` as for [`super::BundleOptions::lambda`].
    pub lambda: Option<f64>,
    /// Steps (epochs in online mode).
    pub iterations: usize,
    /// The step rule α_t.
    pub step: StepRule,
    /// Batch (every example per step) or online (one, shuffled by `seed`).
    pub mode: Mode,
    /// Seed of the online order.
    pub seed: u64,
    /// Stop once the certified relative gap falls below this (0: run every step).
    pub tolerance: f64,
    /// A warm start, as for [`super::BundleOptions::start`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<Vec<f64>>,
}

impl Default for SubgradientOptions {
    fn default() -> Self {
        SubgradientOptions {
            lambda: None,
            iterations: 500,
            step: StepRule::InverseT,
            mode: Mode::Batch,
            seed: 0,
            tolerance: 1e-6,
            start: None,
        }
    }
}

impl SubgradientOptions {
    /// The learner's own parameters at the λ of a fixed-λ run.
    pub fn params(&self) -> SubgradientParams {
        SubgradientParams {
            lambda: self.lambda.unwrap_or(crate::train::DEFAULT_LAMBDA),
            iterations: self.iterations,
            step: self.step,
            mode: self.mode,
            seed: self.seed,
            tolerance: self.tolerance,
        }
    }
}

impl Fit for SubgradientOptions {
    fn validate(&self) -> Result<(), TrainError> {
        check_positive_lambda(self.lambda, "subgradient")?;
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

impl SubgradientOptions {
    /// Fits from `resume`, else from the start.
    fn run(
        &self,
        problem: Problem<'_>,
        resume: Option<LearnerSnapshot>,
        observer: &mut dyn Observer,
    ) -> Result<Fitted, TrainError> {
        let params = self.params();
        let learner = params.clone().validate()?;
        let (oracle, bounds) = (problem.examples.oracle()?, problem.bounds);
        let state = match resume {
            Some(LearnerSnapshot::Subgradient(s)) => s,
            Some(LearnerSnapshot::Bundle(_)) => {
                return Err(TrainError::Checkpoint {
                    field: "state",
                    message: "a bundle state, not the subgradient method's".into(),
                })
            }
            None => LearnerState::new(start_weights(&self.start, bounds)?, params.seed),
        };
        let n = oracle.n_examples();
        let fit = learner.resume(oracle, bounds, state, observer)?;
        Ok(Fitted {
            report: FitReport {
                objective: fit.objective,
                iterations: fit.iterations,
                stop: fit.stop,
                oracle_calls: Some(fit.state.oracle_calls(n, params.mode) + n as u64),
                certificate: Some(Certificate {
                    lower_bound: fit.lower_bound,
                    gap: fit.gap,
                    tolerance: self.tolerance,
                }),
                detail: FitDetail::Subgradient {
                    step: params.step,
                    mode: params.mode,
                    seed: params.seed,
                    best_objective: fit.best_objective,
                    averaged_objective: fit.averaged_objective,
                },
            },
            cost: FittedCost::Linear(fit.weights),
        })
    }
}
