//! The feasible set W of the weights: a box, so the projection is a clip.

use super::LearnError;

/// Per-coordinate bounds `lower[j] ≤ w_j ≤ upper[j]` (±∞ for none). Both learners optimise
/// over the same box: the subgradient learner projects onto it, the QP carries it as linear
/// constraints.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl Bounds {
    /// No constraint in `dim` dimensions.
    pub fn free(dim: usize) -> Self {
        Bounds {
            lower: vec![f64::NEG_INFINITY; dim],
            upper: vec![f64::INFINITY; dim],
        }
    }
    /// Positivity for cost-form (grid) problems with nonnegative features (DESIGN
    /// "Positivity"): bias `w_0 ≥ loss_scale + epsilon`, every other weight ≥ 0, so each
    /// loss-augmented cell cost `b + w·φ − ℓ·m ≥ ε`.
    pub fn positive_costs(dim: usize, loss_scale: f64, epsilon: f64) -> Self {
        let mut b = Bounds {
            lower: vec![0.0; dim],
            upper: vec![f64::INFINITY; dim],
        };
        b.lower[0] = loss_scale + epsilon;
        b
    }
    /// Dimension.
    pub fn dim(&self) -> usize {
        self.lower.len()
    }
    /// Clips `w` into the box.
    pub fn project(&self, w: &mut [f64]) {
        for ((x, lo), hi) in w.iter_mut().zip(&self.lower).zip(&self.upper) {
            *x = x.clamp(*lo, *hi);
        }
    }
    /// The point of the box nearest to the origin (the natural start).
    pub fn origin(&self) -> Vec<f64> {
        let mut w = vec![0.0; self.dim()];
        self.project(&mut w);
        w
    }
    /// Checks `lower ≤ upper` and no NaN.
    pub fn validate(&self) -> Result<(), LearnError> {
        if self.lower.len() != self.upper.len() {
            return Err(LearnError::Param {
                name: "bounds",
                message: "lower and upper differ in length".into(),
            });
        }
        for (j, (lo, hi)) in self.lower.iter().zip(&self.upper).enumerate() {
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(LearnError::Param {
                    name: "bounds",
                    message: format!("coordinate {j}: [{lo}, {hi}] is empty"),
                });
            }
        }
        Ok(())
    }
}
