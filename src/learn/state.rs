//! The learners' resumable states as plain serialisable data (checkpoints store them):
//! the subgradient learner's [`LearnerState`], the bundle learner's [`BundleState`] and its
//! cached [`Plane`]s, and the [`Incumbent`] both keep. The steps that change them live with
//! their learners.

use serde::{Deserialize, Serialize};

/// Everything needed to continue a run exactly where it stopped (serialisable for
/// checkpoints; non-finite numbers are stored as the strings "inf", "-inf", "nan", since JSON
/// has no such numbers, and finite ones round-trip exactly).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearnerState {
    /// Completed iterations.
    pub iteration: usize,
    /// Completed individual steps (t of the step rule).
    pub steps: u64,
    /// The current iterate w_t.
    pub weights: Vec<f64>,
    /// The best point so far and the certified lower bound (stored flat in checkpoints).
    #[serde(flatten)]
    pub incumbent: Incumbent,
    /// Σ_t t·w_t and Σ_t t (the t-weighted average of Lacoste-Julien et al. 2012).
    pub weighted_sum: Vec<f64>,
    /// Σ_t t.
    pub weight_total: f64,
    /// The online order's generator state.
    pub rng: u64,
    /// R = √(2 c(w_0)/λ), set at the first evaluation (∞ before).
    #[serde(with = "extended_f64")]
    pub radius: f64,
}

/// The best point evaluated so far and the best certified lower bound on the optimum, kept
/// by the bundle and the subgradient learner alike.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Incumbent {
    /// The best weights so far.
    pub best_weights: Vec<f64>,
    /// c(best_weights); +∞ before the first evaluation.
    #[serde(with = "extended_f64")]
    pub best_objective: f64,
    /// A proven lower bound on min_W c; −∞ before the first.
    #[serde(with = "extended_f64")]
    pub lower_bound: f64,
}

impl Incumbent {
    /// Nothing evaluated yet (`w0` stands in as the best point).
    pub fn new(w0: Vec<f64>) -> Self {
        Incumbent {
            best_weights: w0,
            best_objective: f64::INFINITY,
            lower_bound: f64::NEG_INFINITY,
        }
    }
    /// Keeps `w` if c(w) = `objective` beats the best so far.
    pub fn offer(&mut self, w: &[f64], objective: f64) {
        if objective < self.best_objective {
            self.best_objective = objective;
            self.best_weights = w.to_vec();
        }
    }
    /// Keeps `bound` if it is higher than the best lower bound so far.
    pub fn raise(&mut self, bound: f64) {
        if bound > self.lower_bound {
            self.lower_bound = bound;
        }
    }
    /// best_objective − lower_bound: the certified suboptimality of `best_weights`.
    pub fn gap(&self) -> f64 {
        self.best_objective - self.lower_bound
    }
}

pub(crate) mod extended_f64 {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else if v.is_nan() {
            s.serialize_str("nan")
        } else if *v > 0.0 {
            s.serialize_str("inf")
        } else {
            s.serialize_str("-inf")
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Num {
            F(f64),
            S(String),
        }
        match Num::deserialize(d)? {
            Num::F(x) => Ok(x),
            Num::S(s) => match s.as_str() {
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                "nan" => Ok(f64::NAN),
                _ => Err(serde::de::Error::custom(format!("not a number: {s:?}"))),
            },
        }
    }
}

/// One cutting plane a·w + b ≤ H_i(w) of one example.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    /// a = F_iᵀ(μ − μ_i).
    pub slope: Vec<f64>,
    /// b = l_i·μ.
    pub offset: f64,
    /// Consecutive iterations with a zero multiplier.
    pub idle: usize,
}

/// Everything needed to continue a run exactly where it stopped (serialisable for
/// checkpoints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BundleState {
    /// Completed iterations.
    pub iteration: usize,
    /// Loss-augmented planning calls so far (n per iteration).
    pub oracle_calls: u64,
    /// The next point to evaluate (the last master minimiser).
    pub weights: Vec<f64>,
    /// The best point so far and the certified lower bound (stored flat in checkpoints).
    #[serde(flatten)]
    pub incumbent: Incumbent,
    /// The cached planes of each example.
    pub planes: Vec<Vec<Plane>>,
}

impl BundleState {
    /// A fresh state at `w0` for `n` examples.
    pub fn new(w0: Vec<f64>, n: usize) -> Self {
        BundleState {
            iteration: 0,
            oracle_calls: 0,
            incumbent: Incumbent::new(w0.clone()),
            weights: w0,
            planes: vec![Vec::new(); n],
        }
    }
    /// Number of cached planes.
    pub fn n_planes(&self) -> usize {
        self.planes.iter().map(Vec::len).sum()
    }
}
