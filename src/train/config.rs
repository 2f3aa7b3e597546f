//! The typed training configuration and its checks.

use super::{config_error, Dataset, LearnerParams, TrainError};
use crate::learn::bundle::BundleParams;
use crate::learn::Loss;
use crate::model::ModelKind;

pub use crate::learn::Algorithm;

/// λ (and loss-scale) selection by cross-validation ([`crate::select`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SelectConfig {
    /// The λ values to try (each > 0).
    pub lambdas: Vec<f64>,
    /// `None`: the dataset's loss scale alone.
    pub loss_scales: Option<Vec<f64>>,
    /// Folds (≥ 2).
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

/// Everything that decides a training run: the learner with its own options, and what
/// every learner reads. `Default` gives `mmp train`'s defaults.
///
/// ```
/// use mmp::train::{BundleOptions, LearnerParams, TrainConfig};
///
/// let config = TrainConfig {
///     learner: LearnerParams::Bundle(BundleOptions {
///         lambda: Some(0.01),
///         ..Default::default()
///     }),
///     threads: Some(2),
///     ..Default::default()
/// };
/// assert_eq!(config.algorithm().name(), "bundle");
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrainConfig {
    /// The learner and its options (λ among them: `None` lets the MMP learners choose it by
    /// cross-validation when the data allows, [`super::LambdaChoice`]).
    pub learner: LearnerParams,
    /// Default: the dataset's own (tabular), `State` (grid). Tabular data take `State` or
    /// `Action`, grids `State` or `Smoothed`.
    pub loss: Option<Loss>,
    /// Loss scale ℓ; default: the dataset's own (tabular), 1 (grid).
    pub loss_scale: Option<f64>,
    /// Tabular data: train on the T-step time-unrolled MDP (MaxEnt: T-step soft backups).
    /// Grid and graph data, MaxEnt only: the most moves (edges) a path (route) may take.
    pub horizon: Option<usize>,
    /// Worker threads for per-example planning, in a pool of the run's own (default: rayon's
    /// global pool, all cores).
    pub threads: Option<usize>,
    /// Choose λ by cross-validation first (MMP learners), whatever it costs; excludes a
    /// given λ.
    pub select: Option<SelectConfig>,
    /// Grid data with waypoint demonstrations: at most this many completion rounds
    /// (default [`super::latent::DEFAULT_LATENT_ROUNDS`]).
    pub latent_rounds: Option<usize>,
    /// Grid and graph data: `Some(true)`: weights of either sign, the cost kept ≥ ℓ + ε over
    /// the training features' range (complement features, [`super::signed`]; the model
    /// keeps a cost floor for maps outside that range); `Some(false)`: nonnegative weights
    /// (the positive-cost box). `None` (the default): chosen with λ by cross-validation
    /// when λ is chosen so and the data are grid or graph data ([`super::SignSelection`]),
    /// else nonnegative. `Some(true)` is refused with LEARCH, whose log-linear cost takes
    /// either sign already, and with tabular data, whose rewards do.
    pub signed_weights: Option<bool>,
}

impl From<LearnerParams> for TrainConfig {
    /// `learner` with the shared options' defaults.
    fn from(learner: LearnerParams) -> Self {
        TrainConfig {
            learner,
            ..Default::default()
        }
    }
}

impl TrainConfig {
    /// The learner.
    pub fn algorithm(&self) -> Algorithm {
        self.learner.algorithm()
    }

    /// The λ a fixed-λ run uses: the given one, else [`super::DEFAULT_LAMBDA`].
    pub fn lambda_value(&self) -> f64 {
        self.learner.lambda_value()
    }

    /// The loss named `name` with the smoothed loss's width `sigma`, as a command line or
    /// keyword arguments give them (`None`: not given); errors name `loss` or `loss_sigma`.
    pub fn loss_named(name: Option<&str>, sigma: Option<f64>) -> Result<Option<Loss>, TrainError> {
        let field = |f: &str| {
            if f == "loss_sigma" {
                "loss_sigma"
            } else {
                "loss"
            }
        };
        match (name, sigma) {
            (Some(name), _) => Loss::named(name, sigma)
                .map(Some)
                .map_err(|e| config_error(field(&e.field), e.message)),
            (None, Some(s)) => Err(config_error(
                "loss_sigma",
                format!("{s}: applies to the smoothed grid loss only (loss smoothed)"),
            )),
            (None, None) => Ok(None),
        }
    }

    /// The bundle learner that cross-validation fits (at each candidate λ): the run's
    /// iteration budget and tolerance, the tolerance no tighter than 1e-6.
    pub(crate) fn selection_learner(&self) -> BundleParams {
        let tolerance = match &self.learner {
            LearnerParams::Bundle(o) => o.tolerance,
            LearnerParams::Subgradient(o) => o.tolerance,
            _ => 1e-6,
        };
        BundleParams {
            lambda: self.lambda_value(),
            iterations: self.learner.iterations(),
            tolerance: tolerance.max(1e-6),
            ..Default::default()
        }
    }

    /// Checks every option against its range and against the learner and the data, before
    /// any work. An option that the chosen learner or data would ignore is an error.
    pub fn validate(&self, data: &Dataset) -> Result<(), TrainError> {
        self.validate_for_kind(data.kind())?;
        let waypoints = data.has_waypoints();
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
        if let (Dataset::Grid(_), true, Algorithm::MaxEnt, Some(_)) =
            (data, waypoints, self.algorithm(), self.latent_rounds)
        {
            return Err(config_error(
                "latent_rounds",
                "maxent (the default learner for grid waypoint demonstrations) learns them by their likelihood, without completion rounds; the rounds are CCCP's: give algorithm bundle, subgradient, qp or learch to complete them",
            ));
        }
        if waypoints && self.select.is_some() {
            return Err(config_error(
                "select",
                "cross-validation does not complete waypoint demonstrations; choose λ on data with full paths",
            ));
        }
        if self.algorithm() == Algorithm::MaxEnt && self.horizon.is_none() {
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

    /// The checks of [`TrainConfig::validate`] that need only the kind of data (grid,
    /// tabular or graph), not the data itself.
    pub fn validate_for_kind(&self, kind: ModelKind) -> Result<(), TrainError> {
        let grid = kind == ModelKind::Grid;
        let graph = kind == ModelKind::Graph;
        self.learner.validate()?;
        let algo = self.algorithm();
        let name = algo.name();
        if let (Some(lambda), Some(_)) = (self.learner.lambda(), &self.select) {
            return Err(config_error(
                "lambda",
                format!("{lambda} fixes λ, which selection would choose: give one of them"),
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
        if let Some(Loss::Smoothed { sigma }) = self.loss {
            if !(sigma.is_finite() && sigma > 0.0) {
                return Err(config_error(
                    "loss_sigma",
                    format!("{sigma} must be finite and > 0"),
                ));
            }
        }
        if self.horizon == Some(0) {
            return Err(config_error(
                "horizon",
                "0: the horizon must be at least 1 step",
            ));
        }
        if graph && algo == Algorithm::Projection {
            return Err(config_error(
                "algorithm",
                format!(
                    "{name}: graph datasets train with bundle, subgradient, qp, maxent or learch"
                ),
            ));
        }
        if graph && matches!(self.loss, Some(Loss::Action | Loss::Smoothed { .. })) {
            return Err(config_error(
                "loss",
                "graph datasets take the state loss (Hamming over edges, DESIGN §2b)",
            ));
        }
        if (grid || graph) && self.horizon.is_some() && algo != Algorithm::MaxEnt {
            let (data, paths) = if graph {
                ("graph", "routes")
            } else {
                ("grid", "grid paths")
            };
            return Err(config_error(
                "horizon",
                format!("applies to {data} datasets with algorithm maxent only ({paths} end at their goal), not algorithm {name}"),
            ));
        }
        if self.signed_weights == Some(true) {
            if !(grid || graph) {
                return Err(config_error(
                    "signed_weights",
                    "applies to grid and graph data: tabular rewards already take weights of either sign",
                ));
            }
            if algo == Algorithm::Learch {
                return Err(config_error(
                    "signed_weights",
                    "applies to the linear learners, not algorithm learch, whose log-linear cost exp(θ·φ + trees) takes weights of either sign already",
                ));
            }
        }
        if self.threads == Some(0) {
            return Err(config_error("threads", "0: give at least 1 worker thread"));
        }
        match (grid, self.loss) {
            _ if graph => {}
            (true, Some(Loss::Action)) => {
                return Err(config_error(
                    "loss",
                    "action: grid datasets take state or smoothed",
                ))
            }
            (false, Some(Loss::Smoothed { .. })) => {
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
        Ok(())
    }
}
