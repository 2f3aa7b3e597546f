//! One protocol for every learner (linfa-style): parameters → `validate` → a learner that
//! fits examples over a box of weights, reporting each iteration to an [`Observer`].

use super::bundle::{BundleFit, BundleLearner};
use super::learch::{LearchFit, LearchParams};
use super::maxent::{MaxEntFit, MaxEntParams};
use super::maxent_grid::{GridMaxEntFit, GridMaxEntParams};
use super::projection::{ProjectionFit, ProjectionParams};
use super::qp::{QpFit, QpParams};
use super::subgradient::{SubgradientFit, SubgradientLearner};
use super::Observer;
use super::{Bounds, GridExample, LearnError, MarginExample, TabularExample};

/// A learner that fits examples of type `E`.
pub trait Fit<E> {
    /// What a fit returns.
    type Fitted;
    /// Fits `examples` over the weight box `bounds`, reporting to `observer` (which may stop
    /// the fit). Learners without a box (MaxEnt on tabular data, projection, LEARCH) require
    /// [`Bounds::free`] and refuse any other box rather than ignore it.
    fn fit_with(
        &self,
        examples: &[E],
        bounds: &Bounds,
        observer: &mut dyn Observer,
    ) -> Result<Self::Fitted, LearnError>;
}

fn require_free(bounds: &Bounds, learner: &'static str) -> Result<(), LearnError> {
    let free = bounds.lower.iter().all(|l| *l == f64::NEG_INFINITY)
        && bounds.upper.iter().all(|u| *u == f64::INFINITY);
    if free {
        Ok(())
    } else {
        Err(LearnError::Param {
            name: "bounds",
            message: format!("{learner} optimises over all weights: give Bounds::free"),
        })
    }
}

/// `impl Fit<$ex> for $learner`: `fit_with(ex, b, o)` runs `$body` (with `self` as `$s`);
/// `free: "name"` first refuses any box but [`Bounds::free`].
macro_rules! fit {
    // the MMP learners take any example with a loss-augmented planner
    (margin $learner:ty, $fitted:ty) => {
        impl<E: MarginExample> Fit<E> for $learner {
            type Fitted = $fitted;
            fn fit_with(
                &self,
                ex: &[E],
                b: &Bounds,
                o: &mut dyn Observer,
            ) -> Result<$fitted, LearnError> {
                self.fit(ex, b, o)
            }
        }
    };
    ($learner:ty, $ex:ty, $fitted:ty, $($free:literal,)? |$s:ident, $e:ident, $b:ident, $o:ident| $body:expr) => {
        impl Fit<$ex> for $learner {
            type Fitted = $fitted;
            fn fit_with(
                &self,
                $e: &[$ex],
                $b: &Bounds,
                $o: &mut dyn Observer,
            ) -> Result<$fitted, LearnError> {
                $(require_free($b, $free)?;)?
                let $s = self;
                $body
            }
        }
    };
}

fit!(margin BundleLearner, BundleFit);
fit!(margin SubgradientLearner, SubgradientFit);
fit!(QpParams, TabularExample, QpFit, |s, ex, b, o| s
    .fit_observed(ex, b, o));
fit!(
    MaxEntParams,
    TabularExample,
    MaxEntFit,
    "tabular MaxEnt",
    |s, ex, _b, o| s.fit_observed(ex, o)
);
fit!(
    GridMaxEntParams,
    GridExample,
    GridMaxEntFit,
    |s, ex, b, o| s.fit_observed(ex, b, o)
);
fit!(
    ProjectionParams,
    TabularExample,
    ProjectionFit,
    "the projection method",
    |s, ex, _b, o| s.fit_observed(ex, o)
);
fit!(
    LearchParams,
    TabularExample,
    LearchFit,
    "LEARCH (costs are positive by construction)",
    |s, ex, _b, o| s.fit_tabular_observed(ex, o)
);
fit!(
    LearchParams,
    GridExample,
    LearchFit,
    "LEARCH (costs are positive by construction)",
    |s, ex, _b, o| s.fit_observed(ex, o)
);
