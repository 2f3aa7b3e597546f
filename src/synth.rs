//! Synthetic problems with known answers: seeded random tabular grid worlds with experts
//! that act optimally under a hidden reward in the span of the features.

use crate::data::{TabularDataset, TabularRecord};
use crate::learn::{Demo, LossKind};
use crate::mdp::gridworld::GridWorld;
use crate::mdp::{Features, Mdp};
use crate::plan::{Planner, ValueIteration};

pub use crate::rng::Rng;

/// Samples a successor of row `sa`.
pub fn sample_next(mdp: &Mdp, sa: usize, rng: &mut Rng) -> usize {
    let u = rng.uniform();
    let mut acc = 0.0;
    let mut last = 0;
    for (y, p) in mdp.successors(sa) {
        acc += p;
        last = y;
        if u < acc {
            return y;
        }
    }
    last
}

/// Follows `policy` from `start` for at most `len` steps (stopping at a terminal).
pub fn rollout(
    mdp: &Mdp,
    policy: &[Option<usize>],
    start: usize,
    len: usize,
    rng: &mut Rng,
) -> Demo {
    let mut demo = Vec::with_capacity(len);
    let mut x = start;
    for _ in 0..len {
        let Some(sa) = policy[x] else { break };
        demo.push((x, mdp.action_of_row(sa)));
        x = sample_next(mdp, sa, rng);
    }
    demo
}

/// Settings of [`tabular_gridworlds`].
#[derive(Debug, Clone, PartialEq)]
pub struct TabularSynth {
    /// Grid side in cells.
    pub size: usize,
    /// Worlds (examples).
    pub examples: usize,
    /// Features per state.
    pub dim: usize,
    /// Probability that a move slips to a random direction.
    pub slip: f64,
    /// Discount γ.
    pub discount: f64,
    /// Demonstrations per world.
    pub demos_per_example: usize,
    /// Steps per demonstration.
    pub demo_len: usize,
    /// Seed.
    pub seed: u64,
}

impl Default for TabularSynth {
    fn default() -> Self {
        TabularSynth {
            size: 5,
            examples: 3,
            dim: 4,
            slip: 0.3,
            discount: 0.9,
            demos_per_example: 8,
            demo_len: 60,
            seed: 1,
        }
    }
}

/// Random stochastic grid worlds (each with its own random state features φ(x) ∈ \[0, 1\]^d)
/// and demonstrations by the optimal policy for the hidden reward w_true·f, where the
/// A generator setting out of range, or a request larger than the machine.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SynthError {
    #[error("{option} {value}: {message}")]
    /// A setting out of range.
    Setting {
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
}

/// `Err(SynthError::Setting)` unless `ok`.
pub(crate) fn require(
    ok: bool,
    option: &'static str,
    value: impl std::fmt::Display,
    message: &'static str,
) -> Result<(), SynthError> {
    if ok {
        Ok(())
    } else {
        Err(SynthError::Setting {
            option,
            value: value.to_string(),
            message,
        })
    }
}

impl TabularSynth {
    /// Checks every setting (size ≥ 2; examples, dim, demos and demo length ≥ 1; slip in
    /// [0, 1]; discount in (0, 1), as these worlds have no terminals) and that the dataset
    /// fits in the available memory, before anything is allocated.
    pub fn check(&self) -> Result<(), SynthError> {
        require(self.size >= 2, "size", self.size, "must be ≥ 2")?;
        require(self.examples >= 1, "examples", self.examples, "must be ≥ 1")?;
        require(self.dim >= 1, "dim", self.dim, "must be ≥ 1")?;
        require(
            self.demos_per_example >= 1,
            "demos",
            self.demos_per_example,
            "must be ≥ 1",
        )?;
        require(self.demo_len >= 1, "demo_len", self.demo_len, "must be ≥ 1")?;
        require(
            (0.0..=1.0).contains(&self.slip),
            "slip",
            self.slip,
            "is outside [0, 1]",
        )?;
        require(
            self.discount > 0.0 && self.discount < 1.0,
            "discount",
            self.discount,
            "must lie in (0, 1) (these worlds have no terminals)",
        )?;
        crate::resources::check_request("size", self.size, self.memory_bytes())?;
        Ok(())
    }

    /// About how many bytes the generated dataset needs (states = size², 4 actions, up to 4
    /// successors per action, `dim` features per row), with the planner's scratch.
    pub fn memory_bytes(&self) -> u64 {
        let states = (self.size as u64).saturating_mul(self.size as u64);
        let rows = states.saturating_mul(4);
        let per_example = rows
            .saturating_mul(8 * self.dim as u64 + 4 * 12 + 64)
            .saturating_add(states.saturating_mul(64));
        per_example.saturating_mul(self.examples as u64 + 1)
    }
}

/// feature of a state-action is the expected next-state feature f(x,a) = Σ p(x'|x,a) φ(x').
/// Returns the dataset and w_true.
pub fn tabular_gridworlds(s: &TabularSynth) -> (TabularDataset, Vec<f64>) {
    let mut rng = Rng(s.seed);
    let w_true: Vec<f64> = (0..s.dim).map(|_| rng.normal()).collect();
    let world = GridWorld::new(vec![vec![0.0; s.size]; s.size], &[], s.discount, s.slip)
        .expect("valid grid world");
    let (mdp, _) = world.to_mdp().expect("valid MDP");
    let mut examples = Vec::with_capacity(s.examples);
    for _ in 0..s.examples {
        let phi: Vec<f64> = (0..mdp.n_states() * s.dim).map(|_| rng.uniform()).collect();
        let mut data = Vec::with_capacity(mdp.n_rows() * s.dim);
        for sa in 0..mdp.n_rows() {
            let mut f = vec![0.0; s.dim];
            for (y, p) in mdp.successors(sa) {
                for j in 0..s.dim {
                    f[j] += p * phi[y * s.dim + j];
                }
            }
            data.extend(f);
        }
        let features = Features::new(mdp.n_rows(), s.dim, data).expect("finite");
        let reward = features.dot(&w_true);
        let plan = ValueIteration::default()
            .plan(&mdp, &reward)
            .expect("solvable");
        let demos = (0..s.demos_per_example)
            .map(|_| {
                let x0 = rng.below(mdp.n_states());
                rollout(&mdp, &plan.policy, x0, s.demo_len, &mut rng)
            })
            .collect();
        examples.push(TabularRecord {
            mdp: mdp.clone(),
            n_actions: 4,
            features,
            demos,
            start: None,
            weight: 1.0,
        });
    }
    (
        TabularDataset {
            loss: LossKind::State,
            loss_scale: 1.0,
            examples,
        },
        w_true,
    )
}
