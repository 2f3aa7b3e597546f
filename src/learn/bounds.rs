//! The feasible set W of the weights: a box, so the projection is a clip.

use super::LearnError;

/// Margin ε of the positivity constraint (DESIGN "Positivity"): loss-augmented grid costs
/// stay ≥ ε in cost units.
pub const POSITIVITY_EPSILON: f64 = 0.01;

/// Per-coordinate bounds `lower[j] ≤ w_j ≤ upper[j]` (±∞ for none). Both learners optimise
/// over the same box: the subgradient learner projects onto it, the QP carries it as linear
/// constraints.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// Lower bound of each weight (−∞: none).
    pub lower: Vec<f64>,
    /// Upper bound of each weight (+∞: none).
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
    /// Euclidean projection onto the box ∩ {‖w‖ ≤ radius}. The KKT conditions give
    /// u(τ) = clip(w/(1+τ)) for the smallest τ ≥ 0 with ‖u(τ)‖ ≤ radius, found by bisection
    /// (‖u(τ)‖ is non-increasing in τ). If the box lies outside the ball the box is kept.
    pub fn project_ball(&self, w: &mut [f64], radius: f64) {
        let y = w.to_vec();
        self.project(w);
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !(radius.is_finite()) || norm(w) <= radius {
            return;
        }
        let at = |tau: f64, out: &mut [f64]| {
            for (o, yi) in out.iter_mut().zip(&y) {
                *o = yi / (1.0 + tau);
            }
            self.project(out);
        };
        let mut u = vec![0.0; y.len()];
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        at(hi, &mut u);
        while norm(&u) > radius && hi < 1e300 {
            hi *= 2.0;
            at(hi, &mut u);
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            at(mid, &mut u);
            if norm(&u) > radius {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        at(hi, w);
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
