//! The typed training configuration and its checks.

use super::{config_error, Dataset, TrainError};
use crate::learn::bundle::BundleParams;
use crate::learn::subgradient::{Mode, StepRule, SubgradientParams};
use serde::{Deserialize, Serialize};

pub use crate::learn::Algorithm;

/// The loss (DESIGN §1): `state` and `action` for tabular data, `state` and `smoothed` for
/// grids.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LossChoice {
    State,
    Action,
    Smoothed,
}

crate::names::named_enum!(LossChoice, "loss", {
    State => "state",
    Action => "action",
    Smoothed => "smoothed",
});

/// λ (and loss-scale) selection by cross-validation ([`crate::select`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SelectConfig {
    pub lambdas: Vec<f64>,
    /// `None`: the dataset's loss scale alone.
    pub loss_scales: Option<Vec<f64>>,
    pub folds: usize,
}

impl Default for SelectConfig {
    fn default() -> Self {
        let p = crate::select::SelectParams::default();
        SelectConfig {
            lambdas: p.lambdas,
            loss_scales: p.loss_scales,
            folds: p.folds,
        }
    }
}

/// Everything that decides a training run. `Default` gives `mmp train`'s defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainConfig {
    pub algorithm: Algorithm,
    /// Regularisation λ of λ/2‖w‖². `None` (the default): MMP learners choose it by
    /// cross-validation when the data allows ([`super::LambdaChoice`], `train::auto`), the
    /// others use [`super::DEFAULT_LAMBDA`].
    pub lambda: Option<f64>,
    /// Default: the dataset's own (tabular), `State` (grid).
    pub loss: Option<LossChoice>,
    /// Loss scale ℓ; default: the dataset's own (tabular), 1 (grid).
    pub loss_scale: Option<f64>,
    /// Width σ (cells) of the smoothed grid loss.
    pub loss_sigma: f64,
    /// Bundle rounds, subgradient steps (epochs online), the QP's interior-point iteration
    /// limit, MaxEnt L-BFGS iterations, LEARCH trees, projection rounds.
    pub iterations: usize,
    /// Subgradient only (default 1/t).
    pub step: Option<StepRule>,
    /// Subgradient only (default batch).
    pub mode: Option<Mode>,
    /// Seed of the subgradient method's online order.
    pub seed: u64,
    /// Relative certified gap at which bundle and subgradient stop; projection's ε.
    pub tolerance: f64,
    /// Tabular data: train on the T-step time-unrolled MDP (MaxEnt: T-step soft backups).
    /// Grid data, MaxEnt only: the most moves a path may take.
    pub horizon: Option<usize>,
    pub learch_depth: usize,
    pub learch_step: f64,
    pub learch_margin: f64,
    /// Worker threads for per-example planning, in a pool of the run's own (default: rayon's
    /// global pool, all cores).
    pub threads: Option<usize>,
    /// Choose λ by cross-validation first (MMP learners), whatever it costs; excludes a
    /// given `lambda`.
    pub select: Option<SelectConfig>,
    /// Grid data with waypoint demonstrations: at most this many completion rounds
    /// (default [`super::latent::DEFAULT_LATENT_ROUNDS`]).
    pub latent_rounds: Option<usize>,
    /// Bundle and subgradient: start from these weights θ₀ (grid: bias first), projected
    /// onto the box, instead of the box's origin (warm starts; the optimum is the same).
    pub start: Option<Vec<f64>>,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            algorithm: Algorithm::Bundle,
            lambda: None,
            loss: None,
            loss_scale: None,
            loss_sigma: 2.0,
            iterations: 500,
            step: None,
            mode: None,
            seed: 0,
            tolerance: 1e-6,
            horizon: None,
            learch_depth: 3,
            learch_step: 0.5,
            learch_margin: 0.5,
            threads: None,
            select: None,
            latent_rounds: None,
            start: None,
        }
    }
}

impl TrainConfig {
    /// The λ a fixed-λ run uses: the given one, else [`super::DEFAULT_LAMBDA`].
    pub fn lambda_value(&self) -> f64 {
        self.lambda.unwrap_or(super::DEFAULT_LAMBDA)
    }

    /// The bundle learner's parameters.
    pub fn bundle_params(&self) -> BundleParams {
        BundleParams {
            lambda: self.lambda_value(),
            iterations: self.iterations,
            tolerance: self.tolerance,
            ..Default::default()
        }
    }

    /// The QP learner's parameters: `iterations` is Clarabel's interior-point iteration
    /// limit (it needs ~20–60).
    pub fn qp_params(&self) -> crate::learn::qp::QpParams {
        crate::learn::qp::QpParams {
            lambda: self.lambda_value(),
            max_iterations: u32::try_from(self.iterations).unwrap_or(u32::MAX),
            ..Default::default()
        }
    }

    /// The subgradient learner's parameters.
    pub fn subgradient_params(&self) -> SubgradientParams {
        SubgradientParams {
            lambda: self.lambda_value(),
            iterations: self.iterations,
            step: self.step.unwrap_or(StepRule::InverseT),
            mode: self.mode.unwrap_or(Mode::Batch),
            seed: self.seed,
            tolerance: self.tolerance,
        }
    }

    /// Checks every option against its range and against the learner and the data, before
    /// any work. An option that the chosen learner or data would ignore is an error.
    pub fn validate(&self, data: &Dataset) -> Result<(), TrainError> {
        self.validate_for_kind(matches!(data, Dataset::Grid(_)))?;
        let waypoints = matches!(data, Dataset::Grid(g) if g.has_waypoints());
        match (self.latent_rounds, waypoints) {
            (Some(0), _) => return Err(config_error("latent_rounds", "0: give at least 1")),
            (Some(_), false) => {
                return Err(config_error(
                    "latent_rounds",
                    "applies to grid datasets with waypoint demonstrations only",
                ))
            }
            _ => {}
        }
        if waypoints && self.select.is_some() {
            return Err(config_error(
                "select",
                "cross-validation does not complete waypoint demonstrations; choose λ on data with full paths",
            ));
        }
        if self.algorithm == Algorithm::MaxEnt && self.horizon.is_none() {
            if let Dataset::Tabular(t) = data {
                if let Some(i) = t.examples.iter().position(|e| e.mdp.discount() >= 1.0) {
                    return Err(config_error(
                        "horizon",
                        format!("required: example {i} has discount 1, so MaxEnt needs a finite horizon H (steps)"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The checks of [`TrainConfig::validate`] that need only the kind of data (grid or
    /// tabular), not the data itself.
    pub fn validate_for_kind(&self, grid: bool) -> Result<(), TrainError> {
        let algo = self.algorithm;
        let name = algo.name();
        // λ: MaxEnt accepts 0 (no regularisation), the others need > 0
        if let Some(lambda) = self.lambda {
            let ok = if algo == Algorithm::MaxEnt {
                lambda.is_finite() && lambda >= 0.0
            } else {
                lambda.is_finite() && lambda > 0.0
            };
            if !ok {
                return Err(config_error(
                    "lambda",
                    format!(
                        "{lambda} must be finite and {} for algorithm {name}",
                        if algo == Algorithm::MaxEnt {
                            "≥ 0"
                        } else {
                            "> 0"
                        }
                    ),
                ));
            }
            if self.select.is_some() {
                return Err(config_error(
                    "lambda",
                    format!("{lambda} fixes λ, which selection would choose: give one of them"),
                ));
            }
        }
        if self.iterations == 0 {
            return Err(config_error("iterations", "0: give at least 1"));
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(config_error(
                "tolerance",
                format!("{} must be finite and ≥ 0", self.tolerance),
            ));
        }
        if let Some(s) = self.loss_scale {
            if !(s.is_finite() && s >= 0.0) {
                return Err(config_error(
                    "loss_scale",
                    format!("{s} must be finite and ≥ 0"),
                ));
            }
        }
        if !(self.loss_sigma.is_finite() && self.loss_sigma > 0.0) {
            return Err(config_error(
                "loss_sigma",
                format!("{} must be finite and > 0", self.loss_sigma),
            ));
        }
        for (given, option) in [(self.step.is_some(), "step"), (self.mode.is_some(), "mode")] {
            if given && algo != Algorithm::Subgradient {
                return Err(config_error(
                    option,
                    format!("applies to algorithm subgradient only, not algorithm {name}"),
                ));
            }
        }
        if self.horizon == Some(0) {
            return Err(config_error(
                "horizon",
                "0: the horizon must be at least 1 step",
            ));
        }
        if grid && self.horizon.is_some() && algo != Algorithm::MaxEnt {
            return Err(config_error(
                "horizon",
                format!("applies to grid datasets with algorithm maxent only (grid paths end at their goal), not algorithm {name}"),
            ));
        }
        if self.threads == Some(0) {
            return Err(config_error("threads", "0: give at least 1 worker thread"));
        }
        match (grid, self.loss) {
            (true, Some(super::LossChoice::Action)) => {
                return Err(config_error(
                    "loss",
                    "action: grid datasets take state or smoothed",
                ))
            }
            (false, Some(super::LossChoice::Smoothed)) => {
                return Err(config_error(
                    "loss",
                    "smoothed: unknown loss \"smoothed\" for tabular datasets (expected state or action)",
                ))
            }
            _ => {}
        }
        if grid && algo == Algorithm::Projection {
            return Err(config_error(
                "algorithm",
                "projection: grid datasets train with bundle, subgradient, qp, maxent or learch (the projection method takes tabular datasets)",
            ));
        }
        if let Some(w) = &self.start {
            if !matches!(algo, Algorithm::Bundle | Algorithm::Subgradient) {
                return Err(config_error(
                    "start",
                    format!(
                        "warm starts apply to algorithm bundle and subgradient, not algorithm {name}"
                    ),
                ));
            }
            if let Some(x) = w.iter().find(|x| !x.is_finite()) {
                return Err(config_error(
                    "start",
                    format!("{x}: weights must be finite"),
                ));
            }
        }
        if let Some(s) = &self.select {
            if !algo.is_mmp() {
                return Err(config_error(
                    "select",
                    format!("chooses λ and the loss scale of the MMP objective: use it with algorithm bundle, subgradient or qp, not algorithm {name}"),
                ));
            }
            if s.folds < 2 {
                return Err(config_error(
                    "folds",
                    format!("{} must be at least 2", s.folds),
                ));
            }
            if let Some(l) = s.lambdas.iter().find(|l| !(l.is_finite() && **l > 0.0)) {
                return Err(config_error(
                    "select_lambdas",
                    format!("λ = {l} must be finite and > 0"),
                ));
            }
        }
        if algo == Algorithm::Subgradient {
            self.subgradient_params().validate()?;
        }
        if algo == Algorithm::Learch {
            if !(self.learch_step.is_finite() && self.learch_step > 0.0) {
                return Err(config_error(
                    "learch_step",
                    format!("{} must be finite and > 0", self.learch_step),
                ));
            }
            if !(self.learch_margin.is_finite() && (0.0..1.0).contains(&self.learch_margin)) {
                return Err(config_error(
                    "learch_margin",
                    format!("{} must lie in [0, 1)", self.learch_margin),
                ));
            }
        }
        Ok(())
    }
}
