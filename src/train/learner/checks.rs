//! The range checks the learners' options share, and the refusals of what a learner cannot
//! do; errors name the field.

use crate::learn::Bounds;
use crate::train::TrainError;

/// `Err` naming `field` unless `ok`.
pub(crate) fn check(ok: bool, field: &'static str, message: String) -> Result<(), TrainError> {
    if ok {
        Ok(())
    } else {
        Err(crate::train::config_error(field, message))
    }
}

/// λ of a learner that needs λ > 0.
pub(crate) fn check_positive_lambda(lambda: Option<f64>, learner: &str) -> Result<(), TrainError> {
    match lambda {
        Some(l) => check(
            l.is_finite() && l > 0.0,
            "lambda",
            format!("{l} must be finite and > 0 for algorithm {learner}"),
        ),
        None => Ok(()),
    }
}

/// An iteration budget of at least 1.
pub(crate) fn check_iterations(iterations: usize) -> Result<(), TrainError> {
    check(iterations > 0, "iterations", "0: give at least 1".into())
}

/// A tolerance that is finite and ≥ 0.
pub(crate) fn check_tolerance(tolerance: f64) -> Result<(), TrainError> {
    check(
        tolerance.is_finite() && tolerance >= 0.0,
        "tolerance",
        format!("{tolerance} must be finite and ≥ 0"),
    )
}

/// A warm start of finite weights.
pub(crate) fn check_start(start: &Option<Vec<f64>>) -> Result<(), TrainError> {
    match start
        .as_ref()
        .and_then(|w| w.iter().find(|x| !x.is_finite()))
    {
        Some(x) => Err(crate::train::config_error(
            "start",
            format!("{x}: weights must be finite"),
        )),
        None => Ok(()),
    }
}

/// Learners without a box (tabular MaxEnt, projection, LEARCH) refuse any box but
/// [`Bounds::free`] rather than ignore it.
pub(crate) fn require_free(bounds: &Bounds, learner: &str) -> Result<(), TrainError> {
    let free = bounds.lower.iter().all(|l| *l == f64::NEG_INFINITY)
        && bounds.upper.iter().all(|u| *u == f64::INFINITY);
    check(
        free,
        "bounds",
        format!("{learner} optimises over all weights: give Bounds::free"),
    )
}

/// The refusal of a checkpoint by a learner that cannot resume.
pub(crate) fn not_resumable() -> TrainError {
    crate::train::config_error(
        "resume",
        "this learner cannot continue from a checkpoint (algorithm bundle and subgradient can)",
    )
}

/// The refusal of examples planned elsewhere by a learner that needs them here.
/// A learner other than MaxEnt given waypoint demonstrations as they are.
pub(crate) fn waypoints_need_maxent() -> TrainError {
    crate::train::config_error(
        "algorithm",
        "waypoint demonstrations as they are train with maxent (latent MaxEnt); the other learners train on their completions (CCCP)",
    )
}

pub(crate) fn not_planned(name: &str) -> TrainError {
    crate::train::config_error(
        "algorithm",
        format!("{name}: distributed training runs bundle or subgradient (the learners whose data enter only through per-example planning)"),
    )
}
