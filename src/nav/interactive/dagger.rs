//! DAgger with the simulated expert (see the module above).

use super::*;
use crate::data::{GraphDataset, GridDataset};
use crate::learn::{Control, Silent};
use crate::model::Model;
use crate::train::{Dataset, TrainConfig};
use serde_json::json;

/// Settings of [`dagger`].
#[derive(Debug, Clone, PartialEq)]
pub struct DaggerConfig {
    /// Rounds after the first fit on the expert's paths for the original queries.
    pub rounds: usize,
    /// Ask the expert from the start and every `every`-th cell of the learner's plan (not
    /// from cells on an expert path to the same goal already given this round: their
    /// answer is that path's suffix).
    pub every: usize,
    /// The learner retrained each round (bundle by default). Round 0 fits the original
    /// demonstrations as [`crate::train::train`] would (λ chosen by cross-validation when
    /// the learner gives none); every later round keeps round 0's regularisation per
    /// original demonstration, λ_r = λ₀·n₀/n_r (see [`dagger`]).
    pub train: TrainConfig,
    /// Compute the batch baseline: the same learner, with the same λ rule, on as many expert
    /// paths for random queries (the original queries first), one fit per round.
    pub baseline: bool,
    /// Seed of the baseline's and of the rounds' random queries.
    pub seed: u64,
    /// Which queries the learner plans in rounds ≥ 1 — fresh random ones (as many as the
    /// demonstrations, as Ross et al.'s DAgger samples new trajectories each iteration) or
    /// the original ones again; the expert labels each plan from its start and every
    /// `every`-th cell.
    pub queries: DaggerQueries,
    /// Candidates per query (fresh queries only; ≥ 1): each round plans `candidates` times
    /// as many random queries as it asks, asks the expert about the first half as they come
    /// and about the other half's most doubted plans ([`doubtful_queries`]); 1 asks about
    /// random queries as they come.
    /// `None`: [`DEFAULT_CANDIDATES`] with fresh queries, 1 with the original ones.
    pub candidates: Option<usize>,
}

/// The queries a DAgger round asks the learner to plan (see [`DaggerConfig::queries`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DaggerQueries {
    /// As many seeded random queries as there are demonstrations, new each round.
    #[default]
    Fresh,
    /// The demonstrations' own queries again (the label from each start is then the
    /// demonstration itself: asked, but not added again).
    Original,
}

crate::names::named_enum!(DaggerQueries, "queries", {
    Fresh => "fresh",
    Original => "original",
});

impl DaggerConfig {
    /// The candidates planned per query asked: [`DaggerConfig::candidates`] or its default.
    pub fn candidates_per_query(&self) -> usize {
        self.candidates.unwrap_or(match self.queries {
            DaggerQueries::Fresh => DEFAULT_CANDIDATES,
            DaggerQueries::Original => 1,
        })
    }
}

impl Default for DaggerConfig {
    fn default() -> Self {
        DaggerConfig {
            rounds: 5,
            every: 8,
            train: TrainConfig::default(),
            baseline: true,
            seed: 1,
            queries: DaggerQueries::Fresh,
            candidates: None,
        }
    }
}

/// [`DaggerConfig::candidates`]' default (BENCHMARKS.md, "DAgger chooses half its queries by the
/// model's doubt": measured against 1 and against asking about doubted plans only).
pub const DEFAULT_CANDIDATES: usize = 16;

/// A query and the model's plan for it.
pub type Planned<T> = (Query<<T as Terrain>::Node>, <T as Terrain>::Path);

/// The `count` queries of a DAgger round with their plans under `model`, from the first
/// `count · candidates` seeded random queries ([`Terrain::random_queries`]): the first
/// ⌈count/2⌉ as they come, then the ⌊count/2⌋ of the rest whose plans `model` doubts most
/// ([`Terrain::doubt`] with loss `loss`; most doubtful first, ties in candidate order); with
/// `candidates` = 1, the first `count` queries in order.
///
/// A plan the model is sure of (every rival costlier by its loss) is the plan a label would
/// most likely confirm, so half the expert's effort goes where the model would be corrected,
/// as margin-based active learning asks about the examples nearest the decision boundary.
/// The random half keeps the aggregate covering the maps as the demonstrations do: asking
/// only about doubted plans concentrates on near-ties, and on one seed of our own terrain
/// (BENCHMARKS.md) it never asked about the terrain the held-out maps needed.
pub fn doubtful_queries<T: Terrain>(
    ds: &T,
    model: &Model,
    count: usize,
    candidates: usize,
    seed: u64,
    loss: f64,
) -> Result<Vec<Planned<T>>, InteractiveError> {
    let pool = ds.random_queries(count * candidates.max(1), seed);
    let plan = |q: Query<T::Node>| -> Result<Planned<T>, InteractiveError> {
        Ok((q, ds.plan_model(model, q.map, q.start, q.goal)?))
    };
    let random = if candidates > 1 {
        count.div_ceil(2)
    } else {
        count
    };
    let (first, rest) = pool.split_at(random.min(pool.len()));
    let mut chosen = first
        .iter()
        .map(|&q| plan(q))
        .collect::<Result<Vec<_>, _>>()?;
    let mut doubted = rest
        .iter()
        .map(|&q| {
            let (q, path) = plan(q)?;
            Ok((ds.doubt(model, q.map, &path, loss)?, (q, path)))
        })
        .collect::<Result<Vec<_>, InteractiveError>>()?;
    // stable: equal doubts keep the candidates' order
    doubted.sort_by(|a, b| b.0.total_cmp(&a.0));
    chosen.extend(
        doubted
            .into_iter()
            .take(count - chosen.len())
            .map(|(_, p)| p),
    );
    Ok(chosen)
}

/// One round of [`dagger`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DaggerRound {
    /// 0: the first fit, on the original queries.
    pub round: usize,
    /// Paths the expert has labelled so far (the expert's effort, repeats included).
    pub expert_paths: usize,
    /// Distinct paths in the aggregate this round's model was fitted to (a label equal to
    /// a path already there adds nothing and is not added again).
    pub aggregate: usize,
    /// Held-out mean cost ratio of this round's model (with a test set).
    pub held_out: Option<f64>,
    /// The batch baseline's held-out ratio with as many expert paths.
    pub batch_held_out: Option<f64>,
    /// The λ this round's fit used: λ₀·n₀/n_r (`None` for a learner without λ).
    pub lambda: Option<f64>,
}

/// The outcome of [`dagger`].
pub type DaggerOutcome = Outcome<DaggerRound>;
impl DaggerOutcome {
    /// The rounds as a table: round, expert paths, held-out ratio, batch ratio.
    pub fn table(&self) -> String {
        let f = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.4}"));
        let mut out = String::from("round  expert paths  held-out ratio  batch ratio\n");
        for r in &self.rounds {
            out += &format!(
                "{:>5}  {:>12}  {:>14}  {:>11}\n",
                r.round,
                r.expert_paths,
                f(r.held_out),
                f(r.batch_held_out)
            );
        }
        out
    }
}

fn fit(ds: Dataset, c: &TrainConfig) -> Result<Model, InteractiveError> {
    Ok(crate::train::train(&ds, c, &mut Silent)?.model)
}

/// `c` for a fit on `n` paths under the λ rule λ_n = λ₀·n₀/n (unchanged without λ₀),
/// with round 0's weight signs (given, or chosen with λ₀), warm-started at `start`.
fn per_demonstration(
    c: &TrainConfig,
    round0: Option<(f64, bool)>,
    n0: f64,
    n: usize,
    start: Option<Vec<f64>>,
) -> TrainConfig {
    let mut learner = c.learner.with_start(start);
    let mut signed_weights = c.signed_weights;
    if let Some((l, signed)) = round0 {
        learner = learner.with_lambda(l * n0 / n as f64);
        signed_weights = Some(signed);
    }
    TrainConfig {
        learner,
        signed_weights,
        ..c.clone()
    }
}

/// DAgger with the simulated expert on the training queries of `ds`, scored on `test`
/// when given; `progress` sees every round and stops the run by returning `Stop`.
///
/// **The aggregate's objective.** The learners minimise λ/2‖w‖² + (1/n) Σ β_i r_i(w), an
/// *average* over the n examples. Refitting the growing aggregate at a fixed λ would make
/// the regulariser count n_r/n₀ times more against each original demonstration: the
/// expert's labels start on the learner's own, already good plans, so most of them are met
/// with margin (r_i ≤ 0, no pull), and every such label only dilutes the few examples that
/// carry the information — on terrain the defaults were not tuned on, the weight of the
/// costliest terrain fell by a third in five rounds and the held-out ratio rose from
/// 1.041 to 1.060. Round r therefore fits with λ_r = λ₀·n₀/n_r, which has the minimiser of
///
/// C_r(w) = λ₀/2‖w‖² + (1/n₀) Σ_{i ∈ aggregate_r} β_i max(0, r_i(w)) = C_{r−1}(w) + H_r(w),
///
/// with H_r the new labels' term. Two guarantees follow (w_r the minimiser of C_r): a round
/// raises the previous aggregate's objective by at most its labels' violation under the
/// previous model, C_{r−1}(w_r) − C_{r−1}(w_{r−1}) ≤ H_r(w_{r−1}) (up to the solver's
/// tolerance); and labels the model already explains (H_r(w_{r−1}) = 0 — e.g. the expert's
/// continuations of demonstrations the model reproduces with margin) leave it unchanged.
pub fn dagger(
    ds: &GridDataset,
    test: Option<&GridDataset>,
    c: &DaggerConfig,
    progress: &mut dyn FnMut(&DaggerRound) -> Control,
) -> Result<DaggerOutcome, InteractiveError> {
    let train = GridTerrain::new(ds)?;
    let test = test.map(GridTerrain::new).transpose()?;
    dagger_on(&train, test.as_ref(), c, progress)
}

/// [`dagger`] on road networks: the expert drives the cheapest route under each graph's
/// `true_cost`, labels start at every `every`-th node of the learner's route.
pub fn dagger_graph(
    ds: &GraphDataset,
    test: Option<&GraphDataset>,
    c: &DaggerConfig,
    progress: &mut dyn FnMut(&DaggerRound) -> Control,
) -> Result<DaggerOutcome, InteractiveError> {
    let train = GraphTerrain::new(ds)?;
    let test = test.map(GraphTerrain::new).transpose()?;
    dagger_on(&train, test.as_ref(), c, progress)
}

/// [`dagger`] on any [`Terrain`].
pub fn dagger_on<T: Terrain>(
    ds: &T,
    test: Option<&T>,
    c: &DaggerConfig,
    progress: &mut dyn FnMut(&DaggerRound) -> Control,
) -> Result<DaggerOutcome, InteractiveError> {
    if c.every == 0 {
        return Err(setting("every", 0, "must be at least 1"));
    }
    let candidates = c.candidates_per_query();
    if candidates == 0 {
        return Err(setting("candidates", 0, "must be at least 1"));
    }
    if candidates > 1 && c.queries == DaggerQueries::Original {
        return Err(setting(
            "candidates",
            candidates,
            "applies to fresh queries only (the original queries are asked again as they are)",
        ));
    }
    if c.train.select.is_some() || c.train.latent_rounds.is_some() {
        return Err(setting(
            "select",
            "",
            "does not apply to interactive learning",
        ));
    }
    let qs = ds.queries();
    if qs.is_empty() {
        return Err(InteractiveError::NoQueries(ds.demonstrations()));
    }
    let mut ws = T::Search::default();
    let mut aggregate = Vec::new();
    for q in &qs {
        aggregate.push((q.map, ds.expert(q.map, q.start, q.goal, &mut ws)?.0));
    }
    let mut seen: std::collections::HashSet<(usize, T::Path)> = aggregate.iter().cloned().collect();
    let mut labelled = aggregate.len();
    // the batch baseline's expert paths: the original queries', then random queries'
    let mut batch = aggregate.clone();
    let mut rounds = Vec::new();
    let mut model;
    let mut round = 0;
    let warm = c.train.learner.resumable();
    let mut start: Option<Vec<f64>> = None;
    // λ₀ and the weights' signs: round 0's, given or chosen on the original demonstrations
    let mut round0: Option<(f64, bool)> = None;
    let n0 = qs.len() as f64;
    loop {
        // retrain on the aggregate, warm-started at the previous round's weights, with the
        // regularisation per original demonstration of round 0
        let lambda = round0.map(|(l, _)| l * n0 / aggregate.len() as f64);
        let config = per_demonstration(&c.train, round0, n0, aggregate.len(), start.clone());
        model = fit(ds.with_paths(&aggregate), &config)?;
        if round == 0 && c.train.learner.has_lambda() {
            round0 = Some((model.lambda, model.training.signed_weights.is_some()));
        }
        if warm {
            start = Some(model.theta());
        }
        let score = |m: &Model| -> Result<Option<f64>, InteractiveError> {
            Ok(test.map(|t| t.held_out_model(m)).transpose()?.flatten())
        };
        let batch_held_out = if c.baseline && test.is_some() && round == 0 {
            // the batch baseline's round 0 is DAgger's (the same fit)
            score(&model)?
        } else if c.baseline && test.is_some() {
            // random_queries(n) is a prefix of random_queries(m) for n < m
            let extra = ds.random_queries(labelled - qs.len(), c.seed);
            for q in &extra[batch.len() - qs.len()..] {
                batch.push((q.map, ds.expert(q.map, q.start, q.goal, &mut ws)?.0));
            }
            let config = per_demonstration(&c.train, round0, n0, batch.len(), None);
            score(&fit(ds.with_paths(&batch), &config)?)?
        } else {
            None
        };
        let r = DaggerRound {
            round,
            expert_paths: labelled,
            aggregate: aggregate.len(),
            held_out: score(&model)?,
            batch_held_out,
            lambda: lambda.or(round0.map(|(l, _)| l)),
        };
        let stop = progress(&r) == Control::Stop;
        rounds.push(r);
        if stop || round == c.rounds {
            model.algorithm = crate::model::Origin::Dagger(c.train.algorithm());
            model.training.dagger = Some(json!({
                "rounds": rounds,
                "every": c.every,
                "candidates": candidates,
            }));
            return Ok(DaggerOutcome {
                model,
                interrupted: stop && round < c.rounds,
                rounds,
            });
        }
        round += 1;
        // the learner's plans for this round's queries, labelled by the expert from the
        // start and every k-th cell off the expert paths already known
        let round_queries = match c.queries {
            DaggerQueries::Fresh => doubtful_queries(
                ds,
                &model,
                qs.len(),
                candidates,
                round_seed(c.seed, round),
                c.train.loss_scale.unwrap_or(1.0),
            )?,
            DaggerQueries::Original => qs
                .iter()
                .map(|q| Ok((*q, ds.plan_model(&model, q.map, q.start, q.goal)?)))
                .collect::<Result<_, InteractiveError>>()?,
        };
        for (q, plan) in &round_queries {
            // places on an expert path to this goal already labelled this round: their
            // optimal continuation is known (that path's suffix) and its margin constraints
            // are implied by the whole path's, so the expert is not asked
            let starts: Vec<T::Node> = ds
                .places(q.map, plan)
                .into_iter()
                .step_by(c.every)
                .collect();
            for path in ds.expert_labels(q.map, &starts, q.goal, &mut ws)? {
                labelled += 1;
                let label = (q.map, path);
                if !seen.contains(&label) {
                    seen.insert(label.clone());
                    aggregate.push(label);
                }
            }
        }
    }
}

/// The seed of round `round`'s fresh queries (apart from the batch baseline's, `seed`).
fn round_seed(seed: u64, round: usize) -> u64 {
    seed ^ (round as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
}
