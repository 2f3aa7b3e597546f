//! The objectworld benchmark (Levine, Popović & Koltun 2011), as fixed by this project.
//!
//! An N×N grid; 5 actions (stay, up, down, left, right) that succeed with probability 0.7 and
//! otherwise go to one of the other four outcomes uniformly (0.075 each); moves off the grid
//! stay. Each cell holds an object with probability 0.05; an object has one of 2 outer and one
//! of 2 inner colours. Distances are Euclidean between cell centres. Features per state:
//! *continuous* — the distance to the nearest object of each outer and each inner colour
//! (4 features, scaled by 1/N; distance N·√2 when a colour is absent); *discrete* —
//! indicators "distance < d" for d = 1..N−1 for each of the 4 colours. True reward: +5 within
//! distance 3 of outer colour 0 and within 2 of outer colour 1; −10 within 3 of outer colour 0
//! only; 0 otherwise. γ = 0.9. Demonstrations: 8 steps from uniformly random starts by the
//! optimal policy for the true reward.

mod results;
pub use results::{BenchCell, BenchResults};

use crate::learn::{Demo, LearnError, LossKind, TabularExample};
use crate::mdp::{Features, Mdp, MdpBuilder};
use crate::plan::{q_values, Planner, Policy, ValueIteration};
use crate::rng::Rng;
use crate::synth::rollout;
use crate::train::{Examples, FittedCost, LearnerParams, Problem, TrainError};

/// Which feature set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FeatureKind {
    /// Distances to the nearest object of each colour.
    Continuous,
    /// Indicators of an object of each colour within each distance.
    Discrete,
}

/// One generated world.
#[derive(Debug, Clone)]
pub struct ObjectWorld {
    /// World side in cells.
    pub size: usize,
    /// (cell, outer colour, inner colour).
    pub objects: Vec<(usize, usize, usize)>,
    /// The gridworld MDP.
    pub mdp: Mdp,
    /// State features repeated for every action row.
    pub features: Features,
    /// True reward per state-action row.
    pub reward: Vec<f64>,
    /// True optimal values and policy.
    pub values: Vec<f64>,
    /// True optimal Q-values per state-action row.
    pub q: Vec<f64>,
    /// The true optimal policy (`None` at terminals).
    pub policy: Vec<Option<usize>>,
}

const SUCCESS: f64 = 0.7;
/// stay, up, down, left, right
const MOVES: [(isize, isize); 5] = [(0, 0), (-1, 0), (1, 0), (0, -1), (0, 1)];

fn dynamics(n: usize) -> Mdp {
    let mut b = MdpBuilder::new(n * n).n_actions(5).discount(0.9);
    b.reserve(n * n * 25);
    for x in 0..n * n {
        let (r, c) = ((x / n) as isize, (x % n) as isize);
        let go = |(dr, dc): (isize, isize)| {
            let (rr, cc) = (r + dr, c + dc);
            if rr < 0 || cc < 0 || rr >= n as isize || cc >= n as isize {
                x
            } else {
                rr as usize * n + cc as usize
            }
        };
        for (a, &m) in MOVES.iter().enumerate() {
            for (o, &other) in MOVES.iter().enumerate() {
                let p = if o == a {
                    SUCCESS
                } else {
                    (1.0 - SUCCESS) / 4.0
                };
                b.push_transition(x, a as u32, go(if o == a { m } else { other }), p);
            }
        }
    }
    b.build().expect("valid objectworld dynamics")
}

/// About how many bytes one `size`² world and its 8-step unrolling need (5 actions with 5
/// successors each; 4 continuous features, or 4(size − 1) discrete ones).
pub fn memory_bytes(size: usize, kind: FeatureKind) -> u64 {
    let states = (size as u64).saturating_mul(size as u64);
    let dim = match kind {
        FeatureKind::Continuous => 4u64,
        FeatureKind::Discrete => 4 * (size as u64).saturating_sub(1),
    };
    let rows = states.saturating_mul(5);
    let per_layer = rows
        .saturating_mul(8u64.saturating_mul(dim) + 5 * 12 + 64)
        .saturating_add(states.saturating_mul(64));
    per_layer.saturating_mul(10)
}

/// Generates a world from `seed`.
pub fn generate(size: usize, kind: FeatureKind, seed: u64) -> ObjectWorld {
    let n = size;
    let mut rng = Rng(seed ^ 0x000B_1EC7_u64);
    let mut objects = Vec::new();
    for x in 0..n * n {
        if rng.uniform() < 0.05 {
            objects.push((x, rng.below(2), rng.below(2)));
        }
    }
    let mdp = dynamics(n);
    // nearest distance per colour: [outer0, outer1, inner0, inner1]
    let far = n as f64 * std::f64::consts::SQRT_2;
    let mut dist = vec![[far; 4]; n * n];
    for (x, dx) in dist.iter_mut().enumerate() {
        let (r, c) = ((x / n) as f64, (x % n) as f64);
        for &(y, o, i) in &objects {
            let (yr, yc) = ((y / n) as f64, (y % n) as f64);
            let d = ((r - yr).powi(2) + (c - yc).powi(2)).sqrt();
            dx[o] = dx[o].min(d);
            dx[2 + i] = dx[2 + i].min(d);
        }
    }
    let state_features: Vec<Vec<f64>> = dist
        .iter()
        .map(|d| match kind {
            FeatureKind::Continuous => d.iter().map(|v| v / n as f64).collect(),
            FeatureKind::Discrete => d
                .iter()
                .flat_map(|&v| (1..n).map(move |k| (v < k as f64) as u8 as f64))
                .collect(),
        })
        .collect();
    let dim = state_features[0].len();
    let state_reward: Vec<f64> = dist
        .iter()
        .map(|d| {
            if d[0] <= 3.0 && d[1] <= 2.0 {
                5.0
            } else if d[0] <= 3.0 {
                -10.0
            } else {
                0.0
            }
        })
        .collect();
    let mut data = Vec::with_capacity(mdp.n_rows() * dim);
    let mut reward = Vec::with_capacity(mdp.n_rows());
    for x in 0..n * n {
        for _ in mdp.rows(x) {
            data.extend_from_slice(&state_features[x]);
            reward.push(state_reward[x]);
        }
    }
    let features = Features::new(mdp.n_rows(), dim, data).expect("finite features");
    let uniform = vec![1.0 / (n * n) as f64; n * n];
    let mdp = mdp.with_start(uniform).expect("uniform start");
    let plan = ValueIteration::default()
        .plan(&mdp, &reward)
        .expect("solvable");
    let q = q_values(&mdp, &reward, &plan.values);
    ObjectWorld {
        size: n,
        objects,
        mdp,
        features,
        reward,
        values: plan.values,
        q,
        policy: plan.policy,
    }
}

impl ObjectWorld {
    /// A one-example tabular dataset (`mmp-tabular/1`, state loss of scale 1) of this world
    /// with `demos` (start: the demos' first states).
    pub fn dataset(&self, demos: Vec<Demo>) -> crate::data::TabularDataset {
        crate::data::TabularDataset {
            loss: LossKind::State,
            loss_scale: 1.0,
            examples: vec![crate::data::TabularRecord {
                mdp: self.mdp.clone(),
                n_actions: MOVES.len(),
                features: self.features.clone(),
                demos,
                start: None,
                weight: 1.0,
            }],
        }
    }

    /// `count` demonstrations of `len` steps from uniform random starts.
    pub fn demos(&self, count: usize, len: usize, rng: &mut Rng) -> Vec<Demo> {
        (0..count)
            .map(|_| {
                let x0 = rng.below(self.mdp.n_states());
                rollout(&self.mdp, &self.policy, x0, len, rng)
            })
            .collect()
    }

    /// A learner example from demonstrations (start: uniform, as the metrics use).
    pub fn example(&self, demos: &[Demo], loss: LossKind) -> TabularExample {
        TabularExample::from_demos(
            self.mdp.clone(),
            self.features.clone(),
            demos,
            Some(self.mdp.start().to_vec()),
            loss,
            1.0,
            1.0,
        )
        .expect("valid demos")
    }

    /// Expected value difference and misprediction rate of the policy that is optimal for
    /// `learned` (reward per state-action row of this world), under the true reward from
    /// the uniform start: EVD = s·V*_true − s·V^π_true; misprediction = fraction of states
    /// whose learned action is not optimal under the true reward.
    pub fn score(&self, learned: &[f64]) -> (f64, f64) {
        let vi = ValueIteration::default();
        let plan = vi.plan(&self.mdp, learned).expect("solvable");
        let mu = crate::plan::visitation(
            &self.mdp,
            &Policy::Deterministic(plan.policy.clone()),
            &Default::default(),
        )
        .expect("visitation");
        let v_pi: f64 = self.reward.iter().zip(&mu).map(|(r, m)| r * m).sum();
        let v_star: f64 = self
            .mdp
            .start()
            .iter()
            .zip(&self.values)
            .map(|(s, v)| s * v)
            .sum();
        let mut wrong = 0usize;
        for x in 0..self.mdp.n_states() {
            if let Some(sa) = plan.policy[x] {
                if self.q[sa] < self.values[x] - 1e-9 * (1.0 + self.values[x].abs()) {
                    wrong += 1;
                }
            }
        }
        (v_star - v_pi, wrong as f64 / self.mdp.n_states() as f64)
    }
}

impl ObjectWorld {
    /// A learner example for `horizon`-step demonstrations on the time-unrolled MDP: states
    /// (x, t) for t < horizon, with (x, horizon) absorbing; features φ(x); the start is the
    /// demos' empirical first states at t = 0. Flows on this MDP have exactly the mass of
    /// `horizon`-step demonstrations, so the expert's μ lies in the flow polytope.
    pub fn unrolled_example(
        &self,
        demos: &[Demo],
        loss: LossKind,
        scale: f64,
        horizon: usize,
    ) -> TabularExample {
        let (mdp, features) = unroll(&self.mdp, &self.features, horizon);
        let demos: Vec<Demo> = demos
            .iter()
            .map(|d| {
                d.iter()
                    .take(horizon)
                    .enumerate()
                    .map(|(t, &(x, a))| (t * self.mdp.n_states() + x, a))
                    .collect()
            })
            .collect();
        TabularExample::from_demos(mdp, features, &demos, None, loss, scale, 1.0)
            .expect("valid unrolled demos")
    }
}

/// The `horizon`-step time-unrolled MDP (see [`crate::mdp::unroll`]).
pub fn unroll(mdp: &Mdp, features: &Features, horizon: usize) -> (Mdp, Features) {
    crate::mdp::unroll(mdp, features, horizon).expect("unrolled MDP is valid")
}

/// The learners of the objectworld comparison (`mmp bench objectworld --learners`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BenchLearner {
    /// The paper's subgradient method (1/(λt) steps, the iteration budget, no early stop).
    Mmp,
    /// The exact compact QP (same objective).
    Qp,
    /// Maximum causal entropy IRL (discounted soft backups).
    MaxEnt,
    /// LEARCH with regression trees.
    Learch,
    /// LEARCH as `mmp train --algo learch --horizon 8` runs it: the number of trees and the
    /// step chosen by cross-validation on held-out demonstrations ([`crate::train::trees`]),
    /// the benchmark's iteration count unused.
    LearchAuto,
    /// Abbeel & Ng's projection method (ε = 1e-3, 30 rounds).
    Projection,
}

crate::names::named_enum!(BenchLearner, "learner", {
    Mmp => "mmp",
    Qp => "qp",
    MaxEnt => "maxent",
    Learch => "learch",
    LearchAuto => "learch-auto",
    Projection => "projection",
});

/// A learned reward: linear weights, or a LEARCH model.
#[derive(Debug, Clone, PartialEq)]
pub enum LearnedReward {
    /// Linear reward weights.
    Linear(Vec<f64>),
    /// A LEARCH model (reward −c).
    Learch(crate::learn::learch::LearchModel),
}

impl LearnedReward {
    /// The reward per state-action row on `features`.
    pub fn reward(&self, features: &Features) -> Vec<f64> {
        match self {
            LearnedReward::Linear(w) => features.dot(w),
            LearnedReward::Learch(m) => m.tabular_reward(features),
        }
    }
}

impl BenchLearner {
    /// The benchmark's settings of the learner, through the training pipeline's own
    /// options: `lambda` and `iterations` where the learner has them (`LearchAuto`: the
    /// pipeline's defaults, whose trees and step [`fit_learner`] has the pipeline choose).
    pub fn params(self, lambda: f64, iterations: usize) -> LearnerParams {
        use crate::train::{
            LearchOptions, MaxEntOptions, ProjectionOptions, QpOptions, SubgradientOptions,
        };
        match self {
            BenchLearner::Mmp => LearnerParams::Subgradient(SubgradientOptions {
                lambda: Some(lambda),
                iterations,
                tolerance: 0.0,
                ..Default::default()
            }),
            BenchLearner::Qp => LearnerParams::Qp(QpOptions {
                lambda: Some(lambda),
                ..Default::default()
            }),
            BenchLearner::MaxEnt => LearnerParams::MaxEnt(MaxEntOptions {
                lambda: Some(lambda),
                iterations,
            }),
            BenchLearner::Learch => LearnerParams::Learch(LearchOptions {
                iterations: Some(iterations),
                ..Default::default()
            }),
            BenchLearner::LearchAuto => LearnerParams::Learch(LearchOptions::default()),
            BenchLearner::Projection => LearnerParams::Projection(ProjectionOptions {
                iterations: 30,
                tolerance: 1e-3,
            }),
        }
    }
}

/// Fits `learner` on `world`'s demonstrations `demos` with the benchmark's settings: on
/// their unrolled example `ex` through the learner's [`crate::train::Fit`] as training does,
/// except [`BenchLearner::LearchAuto`], which trains through the whole pipeline (its trees
/// and step are chosen there, not by the learner).
pub fn fit_learner(
    learner: BenchLearner,
    (world, demos): (&ObjectWorld, &[Demo]),
    ex: &TabularExample,
    lambda: f64,
    iterations: usize,
) -> Result<LearnedReward, TrainError> {
    if learner == BenchLearner::LearchAuto {
        return train_default_learch(world, demos);
    }
    let params = learner.params(lambda, iterations);
    let problem = Problem {
        examples: Examples::Tabular(std::slice::from_ref(ex)),
        bounds: &crate::learn::Bounds::free(ex.features().dim()),
        horizon: None,
    };
    let fitted = params.as_fit().fit(problem, &mut crate::learn::Silent)?;
    Ok(match fitted.cost {
        FittedCost::Linear(w) => LearnedReward::Linear(w),
        FittedCost::Learch(m) => LearnedReward::Learch(m),
    })
}

/// LEARCH through the training pipeline on `world`'s dataset with `demos` (8 steps each),
/// as `mmp train --algo learch --horizon 8` runs it: trees and step chosen by
/// cross-validation.
fn train_default_learch(world: &ObjectWorld, demos: &[Demo]) -> Result<LearnedReward, TrainError> {
    let data = crate::train::Dataset::Tabular(world.dataset(demos.to_vec()));
    let config = crate::train::TrainConfig {
        learner: crate::train::LearnerParams::Learch(crate::train::LearchOptions::default()),
        horizon: Some(8),
        ..Default::default()
    };
    let t = crate::train::train(&data, &config, &mut crate::learn::Silent)?;
    match t.model.cost {
        crate::model::CostModel::Learch(m) => Ok(LearnedReward::Learch(m)),
        crate::model::CostModel::Linear { .. } => unreachable!("LEARCH fits a LEARCH model"),
    }
}

crate::names::named_enum!(FeatureKind, "feature set", {
    Continuous => "continuous",
    Discrete => "discrete",
});

/// A generated objectworld dataset (`mmp gen objectworld`): one world and `demos`
/// demonstrations of `demo_len` steps of its optimal policy from random starts.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetSynth {
    /// World side in cells.
    pub size: usize,
    /// Demonstrations.
    pub demos: usize,
    /// Steps per demonstration.
    pub demo_len: usize,
    /// The feature set.
    pub features: FeatureKind,
    /// Seed of the world and the demonstrations.
    pub seed: u64,
}

impl DatasetSynth {
    /// Checks size ∈ [2, 1024], demos ≥ 1, demo_len ≥ 1 and the memory the world needs.
    pub fn check(&self) -> Result<(), crate::synth::SynthError> {
        use crate::synth::require;
        require(
            (2..=1024).contains(&self.size),
            "size",
            self.size,
            "must lie in [2, 1024]",
        )?;
        require(self.demos >= 1, "demos", self.demos, "must be at least 1")?;
        require(
            self.demo_len >= 1,
            "demo_len",
            self.demo_len,
            "must be at least 1",
        )?;
        crate::resources::check_request("size", self.size, memory_bytes(self.size, self.features))?;
        Ok(())
    }

    /// The checked dataset (world seed `seed`, demonstration starts from `seed + 1`).
    pub fn generate(&self) -> Result<crate::data::TabularDataset, crate::synth::SynthError> {
        self.check()?;
        let world = generate(self.size, self.features, self.seed);
        let mut rng = Rng(self.seed.wrapping_add(1));
        Ok(world.dataset(world.demos(self.demos, self.demo_len, &mut rng)))
    }
}

/// The `mmp bench objectworld` experiment: for each restart r a training world and a transfer
/// world (seeds from `seed` and r), for each number of demonstrations k that many 8-step
/// demonstrations, every learner trained on the 8-step time-unrolled MDP and scored on both
/// worlds.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchConfig {
    /// Numbers of demonstrations to try.
    pub demos: Vec<usize>,
    /// Worlds per number of demonstrations.
    pub restarts: usize,
    /// World side in cells.
    pub size: usize,
    /// The feature set.
    pub features: FeatureKind,
    /// The learners compared.
    pub learners: Vec<BenchLearner>,
    /// The loss.
    pub loss: LossKind,
    /// The loss scale ℓ.
    pub loss_scale: f64,
    /// λ of the learners that have one.
    pub lambda: f64,
    /// Iterations of the iterative learners.
    pub iterations: usize,
    /// Seed of the worlds and demonstrations.
    pub seed: u64,
}

/// One learner's score on one world.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BenchScore {
    /// Expected value difference on the training world.
    pub evd: f64,
    /// The same on a fresh transfer world.
    pub transfer_evd: f64,
    /// Fraction of states whose greedy action differs from the optimal one.
    pub misprediction: f64,
    /// Time of the fit.
    pub seconds: f64,
}

/// Why the benchmark stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    #[error("{option} {value}: {message}")]
    /// A setting out of range.
    Config {
        /// The setting, by field name.
        option: &'static str,
        /// Its value.
        value: String,
        /// What is wrong with it.
        message: &'static str,
    },
    #[error(transparent)]
    /// A request too large for this machine.
    Request(#[from] crate::resources::RequestError),
    #[error(transparent)]
    /// A learner failed.
    Learn(#[from] LearnError),
    #[error(transparent)]
    /// Training failed.
    Train(#[from] TrainError),
    #[error("interrupted")]
    /// The caller stopped the run.
    Interrupted,
}

/// Mean and (population) standard deviation.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt();
    (m, s)
}

impl BenchConfig {
    /// Checks the sizes (and that the worlds fit in memory) before any work.
    pub fn check(&self) -> Result<(), BenchError> {
        let bad = |option, value: String, message| BenchError::Config {
            option,
            value,
            message,
        };
        if self.size < 4 {
            return Err(bad("size", self.size.to_string(), "must be ≥ 4"));
        }
        if self.restarts == 0 {
            return Err(bad("restarts", "0".into(), "must be ≥ 1"));
        }
        if self.demos.is_empty() || self.demos.contains(&0) {
            return Err(bad(
                "demos",
                format!("{:?}", self.demos),
                "needs at least one count, each ≥ 1",
            ));
        }
        if self.learners.is_empty() {
            return Err(bad("learners", String::new(), "needs at least one learner"));
        }
        crate::resources::check_request(
            "size",
            self.size,
            2 * memory_bytes(self.size, self.features),
        )?;
        Ok(())
    }

    /// Runs the benchmark: `scores[learner][count][restart]`. `progress(r, c)` is told when
    /// count `c` of restart `r` is done and stops the run by returning false.
    pub fn run(
        &self,
        progress: &mut dyn FnMut(usize, usize) -> bool,
    ) -> Result<BenchResults, BenchError> {
        self.check()?;
        let mut scores = vec![vec![Vec::new(); self.demos.len()]; self.learners.len()];
        for r in 0..self.restarts {
            let world_seed = self.seed.wrapping_mul(7919).wrapping_add(r as u64);
            let world = generate(self.size, self.features, world_seed);
            let transfer = generate(self.size, self.features, world_seed.wrapping_add(100_000));
            for (ci, &k) in self.demos.iter().enumerate() {
                let mut rng = Rng(self.seed ^ ((r as u64) << 20) ^ k as u64);
                let demos = world.demos(k, 8, &mut rng);
                let ex = world.unrolled_example(&demos, self.loss, self.loss_scale, 8);
                for (li, &learner) in self.learners.iter().enumerate() {
                    let t = std::time::Instant::now();
                    let fit =
                        fit_learner(learner, (&world, &demos), &ex, self.lambda, self.iterations)?;
                    let (learned, learned_transfer) =
                        (fit.reward(&world.features), fit.reward(&transfer.features));
                    let seconds = t.elapsed().as_secs_f64();
                    let (evd, misprediction) = world.score(&learned);
                    let (transfer_evd, _) = transfer.score(&learned_transfer);
                    scores[li][ci].push(BenchScore {
                        evd,
                        transfer_evd,
                        misprediction,
                        seconds,
                    });
                }
                if !progress(r, ci) {
                    return Err(BenchError::Interrupted);
                }
            }
        }
        Ok(BenchResults {
            config: self.clone(),
            scores,
        })
    }
}
