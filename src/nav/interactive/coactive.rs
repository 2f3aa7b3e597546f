//! Coactive learning with a simulated user (see the module above).

use super::*;
use crate::data::{GraphDataset, GridDataset};
use crate::learn::Control;
use crate::learn::{Bounds, POSITIVITY_EPSILON};
use crate::model::{LossSpec, Model, Origin};
use crate::report::{Step, TrainingReport};
use crate::rng::Rng;

/// The outcome of [`coactive`].
pub type CoactiveOutcome = Outcome<CoactiveRound>;

impl CoactiveOutcome {
    /// One line: rounds, average regret, the last round's regret.
    pub fn summary(&self) -> String {
        let last = self.rounds.last();
        format!(
            "{} rounds: average regret {:.4} (last round {:.4}){}\n",
            self.rounds.len(),
            last.map_or(f64::NAN, |r| r.average_regret),
            last.map_or(f64::NAN, |r| r.regret),
            last.and_then(|r| r.held_out)
                .map_or(String::new(), |h| format!(", held-out ratio {h:.4}"))
        )
    }
}

/// Settings of [`coactive`].
#[derive(Debug, Clone, PartialEq)]
pub struct CoactiveConfig {
    /// Rounds (one query each).
    pub rounds: usize,
    /// The user improves `window` moves of the proposal (`usize::MAX`: the whole path, an
    /// always-optimal user). (The feature difference of the two paths is the window's alone:
    /// outside it they share their moves.)
    pub window: usize,
    /// Perceptron step η.
    pub step: f64,
    /// Normalise each update by the feature difference: θ ← Π(θ + η Δ/‖Δ‖), Δ = Φ(proposal) −
    /// Φ(improved), so every update moves θ by η whatever the paths' lengths (the plain
    /// perceptron's θ ← Π(θ + η Δ) otherwise).
    pub normalized: bool,
    /// The model returned is the averaged iterate θ̄_T = (1/T) Σ_t θ_t (the online-to-batch
    /// conversion of the perceptron's regret bound) rather than the last θ_T.
    pub averaged: bool,
    /// With a test set, score the returned model's iterate (averaged or last) every this many
    /// rounds (and at the last).
    pub eval_every: usize,
    /// Seed of the query order.
    pub seed: u64,
    /// Weights of either sign ([`crate::train::TrainConfig::signed_weights`]): the
    /// perceptron runs on each feature and its complement u_j − φ_j over the positive box,
    /// and every θ reported (rounds, model) is folded back onto the features, the model
    /// with its cost floor.
    pub signed_weights: bool,
}

impl Default for CoactiveConfig {
    fn default() -> Self {
        CoactiveConfig {
            rounds: 200,
            window: 16,
            step: 0.1,
            normalized: false,
            averaged: true,
            eval_every: 10,
            seed: 1,
            signed_weights: false,
        }
    }
}

/// One round of [`coactive`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CoactiveRound {
    /// Round t (from 1).
    pub round: usize,
    /// True cost of the proposal / true cost of the optimal path − 1.
    pub regret: f64,
    /// Mean regret over rounds 1..=round.
    pub average_regret: f64,
    /// Whether the user's improvement changed the proposal (else no update).
    pub improved: bool,
    /// θ after the round's update (bias first; with signed weights, folded onto the
    /// features).
    pub weights: Vec<f64>,
    /// θ̄ = the mean of θ over rounds 1..=round (folded alike: the fold is linear).
    pub averaged: Vec<f64>,
    /// Held-out mean cost ratio of the model's iterate (θ̄ when `averaged`, else θ) on the
    /// test set, on the rounds it was scored.
    pub held_out: Option<f64>,
}

/// Coactive learning with the simulated user on the queries of `ds` (cycled in a seeded
/// random order), from uniform cost θ = (1, 0, …); scored on `test` when given (every
/// `eval_every` rounds and at the last).
pub fn coactive(
    ds: &GridDataset,
    test: Option<&GridDataset>,
    c: &CoactiveConfig,
    progress: &mut dyn FnMut(&CoactiveRound) -> Control,
) -> Result<CoactiveOutcome, InteractiveError> {
    let train = GridTerrain::new(ds)?;
    let test = test.map(GridTerrain::new).transpose()?;
    coactive_on(&train, test.as_ref(), c, progress)
}

/// [`coactive`] on road networks: the user improves `window` edges of each proposed route
/// (the cheapest route under the true cost between two of its nodes).
pub fn coactive_graph(
    ds: &GraphDataset,
    test: Option<&GraphDataset>,
    c: &CoactiveConfig,
    progress: &mut dyn FnMut(&CoactiveRound) -> Control,
) -> Result<CoactiveOutcome, InteractiveError> {
    let train = GraphTerrain::new(ds)?;
    let test = test.map(GraphTerrain::new).transpose()?;
    coactive_on(&train, test.as_ref(), c, progress)
}

/// [`coactive`] on any [`Terrain`].
pub fn coactive_on<T: Terrain>(
    ds: &T,
    test: Option<&T>,
    c: &CoactiveConfig,
    progress: &mut dyn FnMut(&CoactiveRound) -> Control,
) -> Result<CoactiveOutcome, InteractiveError> {
    if !(c.step.is_finite() && c.step > 0.0) {
        return Err(setting("step", c.step, "must be finite and > 0"));
    }
    if c.window == 0 {
        return Err(setting("window", 0, "must be at least 1 move"));
    }
    if c.eval_every == 0 {
        return Err(setting("eval_every", 0, "must be at least 1 round"));
    }
    let qs = ds.queries();
    if qs.is_empty() {
        return Err(InteractiveError::NoQueries(ds.demonstrations()));
    }
    // with signed weights θ = (b, a, c) over (1, φ, u − φ): a path's complement features
    // are u_j·Φ_0 − Φ_j (Φ_0 its length), and the planner takes the fold (b + c·u, a − c),
    // the same cost on every training cell
    let complements = c.signed_weights.then(|| ds.complements());
    let lift = |phi: Vec<f64>| match &complements {
        Some(k) => k.lift(phi),
        None => phi,
    };
    let fold = |theta: &[f64]| match &complements {
        Some(k) => k.fold(theta).0,
        None => theta.to_vec(),
    };
    let dim = match &complements {
        Some(k) => 2 * k.upper.len() + 1,
        None => ds.dim() + 1,
    };
    let model_of = |theta: &[f64]| {
        let mut model = Model::linear(
            ds.kind(),
            ds.feature_names(),
            &fold(theta),
            Origin::Coactive,
            0.0,
            ds.connectivity(),
            LossSpec::default(),
        );
        if let Some(k) = &complements {
            model.cost = k.cost(theta);
        }
        model
    };
    let bounds = Bounds::positive_costs(dim, 0.0, POSITIVITY_EPSILON);
    let mut theta = vec![0.0; dim];
    theta[0] = 1.0;
    bounds.project(&mut theta);
    let mut rng = Rng(c.seed);
    let mut ws = T::Search::default();
    // the true optimum of each query, for the regret
    let optimum: Vec<f64> = qs
        .iter()
        .map(|q| Ok(ds.expert(q.map, q.start, q.goal, &mut ws)?.1))
        .collect::<Result<_, InteractiveError>>()?;
    let mut rounds: Vec<CoactiveRound> = Vec::new();
    let mut mean = theta.clone();
    let mut regret_sum = 0.0;
    let mut interrupted = false;
    for t in 1..=c.rounds {
        let qi = rng.below(qs.len());
        let q = qs[qi];
        let proposal = ds.plan_linear(&fold(&theta), q.map, q.start, q.goal, &mut ws)?;
        let proposed_cost = ds.true_cost(q.map, &proposal);
        let regret = (proposed_cost / optimum[qi] - 1.0).max(0.0);
        // the user's improvement: the optimal sub-path over a window of the proposal
        let places = ds.places(q.map, &proposal);
        let moves = places.len() - 1;
        let i = if c.window >= moves {
            0
        } else {
            rng.below(moves - c.window + 1)
        };
        let j = i.saturating_add(c.window).min(moves);
        let fix = ds.expert(q.map, places[i], places[j], &mut ws)?.0;
        let improved_path = ds.splice(&proposal, i, j, &fix);
        let improved = ds.true_cost(q.map, &improved_path) < proposed_cost;
        if improved {
            let (fy, fi) = (
                lift(ds.features(q.map, &proposal)),
                lift(ds.features(q.map, &improved_path)),
            );
            let delta: Vec<f64> = fy.iter().zip(&fi).map(|(a, b)| a - b).collect();
            let norm = delta.iter().map(|d| d * d).sum::<f64>().sqrt();
            let eta = if c.normalized {
                c.step / norm.max(1e-300)
            } else {
                c.step
            };
            if norm > 0.0 {
                for (w, d) in theta.iter_mut().zip(&delta) {
                    *w += eta * d;
                }
                bounds.project(&mut theta);
            }
        }
        // θ̄_t = θ̄_{t−1} + (θ_t − θ̄_{t−1}) / t
        for (m, w) in mean.iter_mut().zip(&theta) {
            *m += (w - *m) / t as f64;
        }
        regret_sum += regret;
        let scored = if c.averaged { &mean } else { &theta };
        let held_out = match test {
            Some(test) if t % c.eval_every == 0 || t == c.rounds => match &complements {
                Some(_) => test.held_out_model(&model_of(scored))?,
                None => test.held_out_linear(scored)?,
            },
            _ => None,
        };
        let r = CoactiveRound {
            round: t,
            regret,
            average_regret: regret_sum / t as f64,
            improved,
            weights: fold(&theta),
            averaged: fold(&mean),
            held_out,
        };
        let stop = progress(&r) == Control::Stop;
        rounds.push(r);
        if stop {
            interrupted = t < c.rounds;
            break;
        }
    }
    let returned = if c.averaged { &mean } else { &theta };
    let mut model = model_of(returned);
    model.iterations = rounds.len();
    model.objective = rounds.last().map_or(f64::NAN, |r| r.average_regret);
    model.training = TrainingReport {
        objective_is: Some(
            "average regret: true cost of the proposal / optimal − 1, over the rounds".into(),
        ),
        window: Some(c.window),
        step: Some(Step::Size(c.step)),
        seed: Some(c.seed),
        normalized: Some(c.normalized),
        averaged: Some(c.averaged),
        iterate: Some(
            if c.averaged {
                "averaged: the mean of θ over the rounds"
            } else {
                "last"
            }
            .into(),
        ),
        regret: Some(rounds.iter().map(|r| r.regret).collect()),
        signed_weights: complements.map(|k| k.upper),
        ..Default::default()
    };
    Ok(CoactiveOutcome {
        model,
        rounds,
        interrupted,
    })
}
