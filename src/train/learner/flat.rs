//! Every learner's options side by side, as a command line or keyword arguments give them,
//! mapped into [`LearnerParams`] once — the one place that knows which learner reads which
//! option, so that the CLI and Python refuse alike an option the chosen learner ignores.

use super::{
    BundleOptions, LearchOptions, LearnerParams, MaxEntOptions, ProjectionOptions, QpOptions,
    SubgradientOptions,
};
use crate::learn::subgradient::{Mode, StepRule};
use crate::learn::Algorithm;
use crate::train::{Dataset, TrainError};

/// Options as a flat list gives them; `None`: not given (the learner's default).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FlatOptions {
    /// The learner; `None`: the default for the data ([`default_algorithm`]), the bundle
    /// method where the data are not known yet ([`FlatOptions::learner`]).
    pub algorithm: Option<Algorithm>,
    /// λ (bundle, subgradient, qp, maxent).
    pub lambda: Option<f64>,
    /// The iteration budget (every learner).
    pub iterations: Option<usize>,
    /// The relative-gap tolerance (bundle, subgradient) or ε (projection).
    pub tolerance: Option<f64>,
    /// The step rule (subgradient).
    pub step: Option<StepRule>,
    /// Batch or online (subgradient).
    pub mode: Option<Mode>,
    /// The online order's seed (subgradient).
    pub seed: Option<u64>,
    /// Tree depth (learch).
    pub learch_depth: Option<usize>,
    /// Step η (learch).
    pub learch_step: Option<f64>,
    /// Multiplicative margin α (learch).
    pub learch_margin: Option<f64>,
}

/// Which learners read each option (`iterations`: every one).
const LAMBDA_READERS: &[Algorithm] = &[
    Algorithm::Bundle,
    Algorithm::Subgradient,
    Algorithm::Qp,
    Algorithm::MaxEnt,
];
const TOLERANCE_READERS: &[Algorithm] = &[
    Algorithm::Bundle,
    Algorithm::Subgradient,
    Algorithm::Projection,
];
const SUBGRADIENT: &[Algorithm] = &[Algorithm::Subgradient];
const LEARCH: &[Algorithm] = &[Algorithm::Learch];

/// "a, b and c".
fn names(learners: &[Algorithm]) -> String {
    let names: Vec<&str> = learners.iter().map(|a| a.name()).collect();
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
        _ => names.join(""),
    }
}

/// The learner a run uses on `data` when none is given: latent MaxEnt for grid datasets with
/// waypoint demonstrations (it learns them by their likelihood, where the MMP learners
/// complete them by CCCP; better held out at every spacing measured, and slower:
/// BENCHMARKS.md), the bundle method otherwise.
pub fn default_algorithm(data: &Dataset) -> Algorithm {
    match data {
        Dataset::Grid(g) if g.has_waypoints() => Algorithm::MaxEnt,
        _ => Algorithm::Bundle,
    }
}

impl FlatOptions {
    /// The chosen learner's options (no learner given: the bundle method); an option it does
    /// not read is an error naming the option (ranges are checked by
    /// [`LearnerParams::validate`]).
    pub fn learner(&self) -> Result<LearnerParams, TrainError> {
        self.learner_as(self.algorithm.unwrap_or_default(), "")
    }

    /// [`FlatOptions::learner`] for `data`: no learner given, the data's default
    /// ([`default_algorithm`]).
    pub fn learner_for(&self, data: &Dataset) -> Result<LearnerParams, TrainError> {
        match self.algorithm {
            Some(a) => self.learner_as(a, ""),
            None => {
                let a = default_algorithm(data);
                let why = if a == Algorithm::Bundle {
                    ""
                } else {
                    " (the default for grid waypoint demonstrations; algorithm bundle completes them by CCCP instead)"
                };
                self.learner_as(a, why)
            }
        }
    }

    fn learner_as(&self, a: Algorithm, why: &str) -> Result<LearnerParams, TrainError> {
        let given: [(&str, bool, &[Algorithm]); 8] = [
            ("lambda", self.lambda.is_some(), LAMBDA_READERS),
            ("tolerance", self.tolerance.is_some(), TOLERANCE_READERS),
            ("step", self.step.is_some(), SUBGRADIENT),
            ("mode", self.mode.is_some(), SUBGRADIENT),
            ("seed", self.seed.is_some(), SUBGRADIENT),
            ("learch_depth", self.learch_depth.is_some(), LEARCH),
            ("learch_step", self.learch_step.is_some(), LEARCH),
            ("learch_margin", self.learch_margin.is_some(), LEARCH),
        ];
        for (option, is_given, readers) in given {
            if is_given && !readers.contains(&a) {
                return Err(crate::train::config_error(
                    option,
                    format!(
                        "applies to algorithm {} only, not algorithm {}{why}",
                        names(readers),
                        a.name()
                    ),
                ));
            }
        }
        let mut p = LearnerParams::from(a);
        if let Some(n) = self.iterations {
            p = p.with_iterations(n);
        }
        match &mut p {
            LearnerParams::Bundle(o) => {
                *o = BundleOptions {
                    lambda: self.lambda,
                    tolerance: self.tolerance.unwrap_or(o.tolerance),
                    ..o.clone()
                }
            }
            LearnerParams::Subgradient(o) => {
                *o = SubgradientOptions {
                    lambda: self.lambda,
                    tolerance: self.tolerance.unwrap_or(o.tolerance),
                    step: self.step.unwrap_or(o.step),
                    mode: self.mode.unwrap_or(o.mode),
                    seed: self.seed.unwrap_or(o.seed),
                    ..o.clone()
                }
            }
            LearnerParams::Qp(o) => {
                *o = QpOptions {
                    lambda: self.lambda,
                    ..o.clone()
                }
            }
            LearnerParams::MaxEnt(o) => {
                *o = MaxEntOptions {
                    lambda: self.lambda,
                    ..o.clone()
                }
            }
            LearnerParams::Projection(o) => {
                *o = ProjectionOptions {
                    tolerance: self.tolerance.unwrap_or(o.tolerance),
                    ..o.clone()
                }
            }
            LearnerParams::Learch(o) => {
                *o = LearchOptions {
                    depth: self.learch_depth.unwrap_or(o.depth),
                    step: self.learch_step.or(o.step),
                    margin: self.learch_margin.or(o.margin),
                    ..o.clone()
                }
            }
        }
        Ok(p)
    }
}
