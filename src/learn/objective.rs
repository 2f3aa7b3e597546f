//! The max-margin objective c(w) and a subgradient, evaluated with per-example
//! loss-augmented planning in parallel and reduced in example order (so the result is the
//! same for any number of threads).

use super::{dot, Augmented, LearnError, MarginExample};
use rayon::prelude::*;

/// c(w), its parts and a subgradient at one point.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// c(w) = λ/2‖w‖² + (1/n) Σ β_i max(0, r_i).
    pub objective: f64,
    /// r_i(w) = max_μ (F_i w + l_i)·μ − (F_i w)·μ_i per example (negative when the expert
    /// beats every alternative by more than the loss).
    pub margins: Vec<f64>,
    /// l_i·μ*_i per example: the loss of the loss-augmented solution.
    pub losses: Vec<f64>,
    /// g = λ w + (1/n) Σ_{r_i > 0} β_i F_iᵀ(μ*_i − μ_i).
    pub subgradient: Vec<f64>,
}

/// What the batch MMP learners (bundle, batch subgradient) ask of a training set: its size,
/// each example's dimension, weight β_i and expert feature counts F_iᵀμ_i, and
/// loss-augmented planning of every example at one point w, returned in example order.
///
/// A slice (or `Vec`) of [`MarginExample`]s plans on this machine, in parallel; an oracle
/// whose examples live elsewhere (shards on a cluster, [`crate::train::remote`]) gives the
/// same learners the same numbers as long as it returns the same per-example results.
pub trait MaxOracle {
    /// Number of examples n.
    fn n_examples(&self) -> usize;
    /// Weight dimension of example i.
    fn example_dim(&self, i: usize) -> usize;
    /// Example weight β_i.
    fn example_weight(&self, i: usize) -> f64;
    /// The expert's feature counts F_iᵀμ_i of example i.
    fn expert_counts(&self, i: usize) -> &[f64];
    /// Loss-augmented (`with_loss`) or plain planning of every example at `w`, in example
    /// order; errors carry the example index.
    fn plan_all(&self, w: &[f64], with_loss: bool) -> Result<Vec<Augmented>, LearnError>;
    /// Loss-augmented planning of example i alone (the online subgradient method's step).
    fn plan_example(&self, i: usize, w: &[f64]) -> Result<Augmented, LearnError>;
}

/// Slices and vectors of examples plan on this machine, in parallel.
macro_rules! local_oracle {
    ($($t:ty),+) => {$(
        impl<E: MarginExample> MaxOracle for $t {
            fn n_examples(&self) -> usize {
                self.len()
            }
            fn example_dim(&self, i: usize) -> usize {
                self[i].dim()
            }
            fn example_weight(&self, i: usize) -> f64 {
                self[i].weight()
            }
            fn expert_counts(&self, i: usize) -> &[f64] {
                self[i].expert_feature_counts()
            }
            fn plan_all(&self, w: &[f64], with_loss: bool) -> Result<Vec<Augmented>, LearnError> {
                plan_all(self, w, with_loss)
            }
            fn plan_example(&self, i: usize, w: &[f64]) -> Result<Augmented, LearnError> {
                self[i].plan(w, true).map_err(|e| e.at(i))
            }
        }
    )+};
}

local_oracle!([E], &[E], Vec<E>);

/// Plans every example at `w` (in parallel) and returns the results in example order.
pub(crate) fn plan_all<E: MarginExample>(
    examples: &[E],
    w: &[f64],
    with_loss: bool,
) -> Result<Vec<Augmented>, LearnError> {
    examples
        .par_iter()
        .enumerate()
        .map(|(i, e)| e.plan(w, with_loss).map_err(|err| err.at(i)))
        .collect::<Vec<_>>()
        .into_iter()
        .collect()
}

/// Evaluates c(w) and a subgradient over all examples.
pub fn evaluate<O: MaxOracle + ?Sized>(
    examples: &O,
    w: &[f64],
    lambda: f64,
) -> Result<Evaluation, LearnError> {
    if examples.n_examples() == 0 {
        return Err(LearnError::NoExamples);
    }
    let plans = examples.plan_all(w, true)?;
    let n = examples.n_examples();
    let mut margins = Vec::with_capacity(n);
    let mut losses = Vec::with_capacity(n);
    let n = n as f64;
    let mut g: Vec<f64> = w.iter().map(|x| lambda * x).collect();
    let mut objective = 0.5 * lambda * dot(w, w);
    for (i, p) in plans.iter().enumerate() {
        let expert = examples.expert_counts(i);
        let r = p.value - dot(w, expert);
        margins.push(r);
        losses.push(p.loss);
        if r > 0.0 {
            let s = examples.example_weight(i) / n;
            objective += s * r;
            for ((gj, a), b) in g.iter_mut().zip(&p.feature_counts).zip(expert) {
                *gj += s * (a - b);
            }
        }
    }
    Ok(Evaluation {
        objective,
        margins,
        losses,
        subgradient: g,
    })
}

/// The stochastic subgradient of one example: λ w + β_i F_iᵀ(μ*_i − μ_i) if active.
pub(crate) fn example_subgradient<O: MaxOracle + ?Sized>(
    examples: &O,
    i: usize,
    w: &[f64],
    lambda: f64,
) -> Result<Vec<f64>, LearnError> {
    let p = examples.plan_example(i, w)?;
    let expert = examples.expert_counts(i);
    let r = p.value - dot(w, expert);
    let mut g: Vec<f64> = w.iter().map(|x| lambda * x).collect();
    if r > 0.0 {
        for ((gj, a), b) in g.iter_mut().zip(&p.feature_counts).zip(expert) {
            *gj += examples.example_weight(i) * (a - b);
        }
    }
    Ok(g)
}
