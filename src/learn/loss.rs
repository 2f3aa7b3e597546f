//! The loss of DESIGN §1 — how far a plan is from the expert's — as a user chooses it, for
//! either kind of data. The planners compute it in the form of their data: [`LossKind`] per
//! tabular state-action, [`GridLoss`] per grid cell; [`Loss::tabular`] and [`Loss::grid`]
//! give those forms (a loss of the other kind of data has none).

use super::{FieldError, GridLoss, LossKind};

/// The loss a model is trained with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Loss {
    /// Tabular: l(x,a) = ℓ where no demonstration visits x; grid: m(x) = 1 off the path.
    State,
    /// Tabular only: ℓ times the share of demonstrated visits to x whose action is not a.
    Action,
    /// Grid only: m(x) = 1 − exp(−d(x)²/(2σ²)), d the octile distance in cells to the path.
    Smoothed {
        /// σ, in cells (> 0).
        sigma: f64,
    },
}

/// The smoothed grid loss's default width σ, in cells.
pub const DEFAULT_LOSS_SIGMA: f64 = 2.0;

/// The names of the losses, as files and options spell them.
pub const LOSS_NAMES: [&str; 3] = ["state", "action", "smoothed"];

impl Loss {
    /// `state`, `action` or `smoothed`.
    pub fn name(&self) -> &'static str {
        match self {
            Loss::State => "state",
            Loss::Action => "action",
            Loss::Smoothed { .. } => "smoothed",
        }
    }

    /// The smoothed loss's σ.
    pub fn sigma(&self) -> Option<f64> {
        match self {
            Loss::Smoothed { sigma } => Some(*sigma),
            _ => None,
        }
    }

    /// The loss named `name` (one of [`LOSS_NAMES`]); `sigma` is the smoothed loss's width
    /// (default [`DEFAULT_LOSS_SIGMA`]). The error names the part that is wrong: `loss` or
    /// `loss_sigma`.
    pub fn named(name: &str, sigma: Option<f64>) -> Result<Loss, FieldError> {
        let loss = match name {
            "state" => Loss::State,
            "action" => Loss::Action,
            "smoothed" => Loss::Smoothed {
                sigma: sigma.unwrap_or(DEFAULT_LOSS_SIGMA),
            },
            other => {
                return Err(FieldError::new(
                    "loss",
                    format!("{other}: unknown loss (expected state, action or smoothed)"),
                ))
            }
        };
        match (sigma, loss) {
            (Some(s), Loss::Smoothed { .. }) if !(s.is_finite() && s > 0.0) => Err(
                FieldError::new("loss_sigma", format!("{s} must be finite and > 0")),
            ),
            (Some(s), Loss::State | Loss::Action) => Err(FieldError::new(
                "loss_sigma",
                format!("{s}: applies to the smoothed grid loss only (loss smoothed)"),
            )),
            _ => Ok(loss),
        }
    }

    /// The tabular form (`None` for the smoothed grid loss).
    pub fn tabular(&self) -> Option<LossKind> {
        match self {
            Loss::State => Some(LossKind::State),
            Loss::Action => Some(LossKind::Action),
            Loss::Smoothed { .. } => None,
        }
    }

    /// The grid form (`None` for the tabular action loss).
    pub fn grid(&self) -> Option<GridLoss> {
        match self {
            Loss::State => Some(GridLoss::State),
            Loss::Smoothed { sigma } => Some(GridLoss::Smoothed { sigma: *sigma }),
            Loss::Action => None,
        }
    }
}

impl From<LossKind> for Loss {
    fn from(k: LossKind) -> Self {
        match k {
            LossKind::State => Loss::State,
            LossKind::Action => Loss::Action,
        }
    }
}

impl From<GridLoss> for Loss {
    fn from(g: GridLoss) -> Self {
        match g {
            GridLoss::State => Loss::State,
            GridLoss::Smoothed { sigma } => Loss::Smoothed { sigma },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_forms_and_records_agree() {
        for name in LOSS_NAMES {
            let l = Loss::named(name, None).unwrap();
            assert_eq!(l.name(), name);
            assert_eq!(Loss::named(l.name(), l.sigma()).unwrap(), l);
            assert!(l.tabular().is_some() || l.grid().is_some());
            if let Some(t) = l.tabular() {
                assert_eq!(Loss::from(t), l);
            }
            if let Some(g) = l.grid() {
                assert_eq!(Loss::from(g), l);
            }
        }
        assert_eq!(
            Loss::named("smoothed", Some(3.0)).unwrap(),
            Loss::Smoothed { sigma: 3.0 }
        );
        assert_eq!(
            Loss::named("state", Some(3.0)).unwrap_err().field,
            "loss_sigma"
        );
        assert_eq!(
            Loss::named("smoothed", Some(-1.0)).unwrap_err().field,
            "loss_sigma"
        );
        assert_eq!(Loss::named("edge", None).unwrap_err().field, "loss");
    }
}
