//! The observer protocol every learner speaks: after each iteration a learner hands an
//! [`IterationRecord`] to an [`Observer`], which answers [`Control::Continue`] or
//! [`Control::Stop`]; progress bars, logs, checkpoints and Ctrl-C are observers, kept apart
//! from the steps (as in argmin). Below every learner; depends only on their states.

use super::state::{BundleState, LearnerState};
use serde::{Deserialize, Serialize};

/// What an observer sees after every iteration. Serialised (without the weights and the
/// state) it is what every front end shows of an iteration: the CLI's `--log` line and the
/// Python callback's dict (a non-finite number — no lower bound yet, no gap, no mean loss —
/// becomes `null`, `None` in Python).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationRecord<'a> {
    /// Iteration t (from 1).
    pub iteration: usize,
    /// c(w_t) at the current iterate.
    pub objective: f64,
    /// The best objective so far.
    pub best_objective: f64,
    /// The certified lower bound so far (−∞ before one).
    pub lower_bound: f64,
    /// objective − lower bound (+∞ before a bound).
    pub gap: f64,
    /// Mean loss l_i·μ*_i of the loss-augmented solutions at w_t.
    pub mean_loss: f64,
    /// The step α_t taken (subgradient; 0 for the others).
    pub step_size: f64,
    /// ‖g_t‖ of the subgradient (0 where there is none).
    pub subgradient_norm: f64,
    /// Loss-augmented planning calls so far (the expensive "max oracle").
    pub oracle_calls: u64,
    /// The point w_t the objective was evaluated at.
    #[serde(skip)]
    pub weights: &'a [f64],
    /// The learner's resumable state after this iteration.
    #[serde(skip)]
    pub state: Snapshot<'a>,
}

/// A learner's resumable state, as an observer sees it (for checkpoints; serialised as the
/// state itself, `null` for none).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Snapshot<'a> {
    /// The subgradient method's state.
    Subgradient(&'a LearnerState),
    /// The bundle method's state.
    Bundle(&'a BundleState),
    /// Learners that cannot resume (MaxEnt, LEARCH, projection).
    None,
}

impl<'a> IterationRecord<'a> {
    /// The record of a learner without a certificate or resumable state: no lower bound
    /// (−∞), no gap (+∞), no mean loss (NaN).
    pub fn plain(
        iteration: usize,
        objective: f64,
        best_objective: f64,
        oracle_calls: u64,
        weights: &'a [f64],
    ) -> Self {
        IterationRecord {
            iteration,
            objective,
            best_objective,
            lower_bound: f64::NEG_INFINITY,
            gap: f64::INFINITY,
            mean_loss: f64::NAN,
            step_size: f64::NAN,
            subgradient_norm: f64::NAN,
            oracle_calls,
            weights,
            state: Snapshot::None,
        }
    }
}

/// Whether to go on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Go on.
    Continue,
    /// Stop after this iteration (the result so far is kept).
    Stop,
}

/// Receives progress; kept apart from the step (progress bars, logs, checkpoints, Ctrl-C).
/// Every learner calls [`Observer::observe`] after each of its iterations; solves without
/// iterations of ours (the QP) call [`Observer::poll`] every 50 ms instead. Either may
/// return [`Control::Stop`]: the learner then stops and returns what it has. Observers are
/// `Send`: a run with its own thread pool (`TrainConfig::threads`) calls them from that pool.
pub trait Observer: Send {
    /// Called after every iteration; `Stop` ends the run.
    fn observe(&mut self, record: &IterationRecord) -> Control;
    /// Asked periodically during long solves that have no iterations to report.
    fn poll(&mut self) -> Control {
        Control::Continue
    }
}

/// An observer that does nothing.
pub struct Silent;
impl Observer for Silent {
    fn observe(&mut self, _: &IterationRecord) -> Control {
        Control::Continue
    }
}

impl<F: FnMut(&IterationRecord) -> Control + Send> Observer for F {
    fn observe(&mut self, record: &IterationRecord) -> Control {
        self(record)
    }
}

/// Why a fit stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopReason {
    /// The iteration budget ran out.
    Iterations,
    /// The certified relative gap fell below the tolerance (or the learner's own criterion held).
    Converged,
    /// The observer asked to stop.
    Interrupted,
}
