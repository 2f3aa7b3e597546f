//! One protocol for every learner (linfa-style): parameters → `validate` → a learner that
//! fits examples over a box of weights, reporting each iteration to an [`Observer`].

use super::bundle::{BundleFit, BundleLearner};
use super::learch::{LearchFit, LearchParams};
use super::maxent::{MaxEntFit, MaxEntParams};
use super::maxent_grid::{GridMaxEntFit, GridMaxEntParams};
use super::projection::{ProjectionFit, ProjectionParams};
use super::qp::{QpFit, QpParams};
use super::subgradient::{Observer, SubgradientFit, SubgradientLearner};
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

impl<E: MarginExample> Fit<E> for BundleLearner {
    type Fitted = BundleFit;
    fn fit_with(
        &self,
        ex: &[E],
        b: &Bounds,
        o: &mut dyn Observer,
    ) -> Result<BundleFit, LearnError> {
        self.fit(ex, b, o)
    }
}

impl<E: MarginExample> Fit<E> for SubgradientLearner {
    type Fitted = SubgradientFit;
    fn fit_with(
        &self,
        ex: &[E],
        b: &Bounds,
        o: &mut dyn Observer,
    ) -> Result<SubgradientFit, LearnError> {
        self.fit(ex, b, o)
    }
}

impl Fit<TabularExample> for QpParams {
    type Fitted = QpFit;
    fn fit_with(
        &self,
        ex: &[TabularExample],
        b: &Bounds,
        o: &mut dyn Observer,
    ) -> Result<QpFit, LearnError> {
        self.fit_observed(ex, b, o)
    }
}

impl Fit<TabularExample> for MaxEntParams {
    type Fitted = MaxEntFit;
    fn fit_with(
        &self,
        ex: &[TabularExample],
        b: &Bounds,
        o: &mut dyn Observer,
    ) -> Result<MaxEntFit, LearnError> {
        require_free(b, "tabular MaxEnt")?;
        self.fit_observed(ex, o)
    }
}

impl Fit<GridExample> for GridMaxEntParams {
    type Fitted = GridMaxEntFit;
    fn fit_with(
        &self,
        ex: &[GridExample],
        b: &Bounds,
        o: &mut dyn Observer,
    ) -> Result<GridMaxEntFit, LearnError> {
        self.fit_observed(ex, b, o)
    }
}

impl Fit<TabularExample> for ProjectionParams {
    type Fitted = ProjectionFit;
    fn fit_with(
        &self,
        ex: &[TabularExample],
        b: &Bounds,
        o: &mut dyn Observer,
    ) -> Result<ProjectionFit, LearnError> {
        require_free(b, "the projection method")?;
        self.fit_observed(ex, o)
    }
}

impl Fit<TabularExample> for LearchParams {
    type Fitted = LearchFit;
    fn fit_with(
        &self,
        ex: &[TabularExample],
        b: &Bounds,
        o: &mut dyn Observer,
    ) -> Result<LearchFit, LearnError> {
        require_free(b, "LEARCH (costs are positive by construction)")?;
        self.fit_tabular_observed(ex, o)
    }
}

impl Fit<GridExample> for LearchParams {
    type Fitted = LearchFit;
    fn fit_with(
        &self,
        ex: &[GridExample],
        b: &Bounds,
        o: &mut dyn Observer,
    ) -> Result<LearchFit, LearnError> {
        require_free(b, "LEARCH (costs are positive by construction)")?;
        self.fit_observed(ex, o)
    }
}
