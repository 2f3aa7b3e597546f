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
pub fn evaluate<E: MarginExample>(
    examples: &[E],
    w: &[f64],
    lambda: f64,
) -> Result<Evaluation, LearnError> {
    if examples.is_empty() {
        return Err(LearnError::NoExamples);
    }
    let plans = plan_all(examples, w, true)?;
    let n = examples.len() as f64;
    let mut g: Vec<f64> = w.iter().map(|x| lambda * x).collect();
    let mut objective = 0.5 * lambda * dot(w, w);
    let mut margins = Vec::with_capacity(examples.len());
    let mut losses = Vec::with_capacity(examples.len());
    for (e, p) in examples.iter().zip(&plans) {
        let expert = e.expert_feature_counts();
        let r = p.value - dot(w, expert);
        margins.push(r);
        losses.push(p.loss);
        if r > 0.0 {
            let s = e.weight() / n;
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
pub(crate) fn example_subgradient<E: MarginExample>(
    e: &E,
    w: &[f64],
    lambda: f64,
) -> Result<Vec<f64>, LearnError> {
    let p = e.plan(w, true)?;
    let expert = e.expert_feature_counts();
    let r = p.value - dot(w, expert);
    let mut g: Vec<f64> = w.iter().map(|x| lambda * x).collect();
    if r > 0.0 {
        for ((gj, a), b) in g.iter_mut().zip(&p.feature_counts).zip(expert) {
            *gj += e.weight() * (a - b);
        }
    }
    Ok(g)
}
