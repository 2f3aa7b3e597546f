//! Tabular examples: an explicit MDP, features per state-action row, the expert's
//! visitation from demonstrations and a loss vector.

use super::FieldError;
use super::{dot, Augmented, LearnError, MarginExample};
use crate::mdp::{Features, Mdp};
use crate::plan::{Planner, ValueIteration};

/// The per-state-action loss l_i of DESIGN §1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LossKind {
    /// l(x,a) = ℓ if no demo visits x, else 0.
    State,
    /// l(x,a) = ℓ · (fraction of demo visits to x whose action is not a); unvisited x: ℓ.
    Action,
}

crate::names::named_enum!(LossKind, "loss", { State => "state", Action => "action" });

/// A demonstration: the visited (state, action) pairs in order.
pub type Demo = Vec<(usize, u32)>;

/// Checks demos against the dynamics and returns, per demo, the state-action rows visited.
/// Errors name the demo and step: `demos[k][t]`.
pub fn demo_rows(mdp: &Mdp, demos: &[Demo]) -> Result<Vec<Vec<usize>>, FieldError> {
    if demos.is_empty() {
        return Err(FieldError::new(
            "demos",
            "an example needs at least one demonstration",
        ));
    }
    let mut out = Vec::with_capacity(demos.len());
    for (k, demo) in demos.iter().enumerate() {
        if demo.is_empty() {
            return Err(FieldError::new(
                format!("demos[{k}]"),
                "empty demonstration",
            ));
        }
        let mut rows = Vec::with_capacity(demo.len());
        for (t, &(x, a)) in demo.iter().enumerate() {
            if x >= mdp.n_states() {
                return Err(FieldError::new(
                    format!("demos[{k}][{t}]"),
                    format!(
                        "state {x} is out of range (the MDP has {} states)",
                        mdp.n_states()
                    ),
                ));
            }
            let sa = mdp.row_of(x, a).ok_or_else(|| {
                FieldError::new(
                    format!("demos[{k}][{t}]"),
                    if mdp.is_terminal(x) {
                        format!("state {x} is terminal and has no actions")
                    } else {
                        format!("action {a} does not exist in state {x}")
                    },
                )
            })?;
            if t > 0 {
                let prev = rows[t - 1];
                if !mdp.successors(prev).any(|(y, p)| y == x && p > 0.0) {
                    let (px, pa) = demo[t - 1];
                    return Err(FieldError::new(
                        format!("demos[{k}][{t}]"),
                        format!(
                            "state {x} cannot follow state {px} under action {pa} (probability 0)"
                        ),
                    ));
                }
            }
            rows.push(sa);
        }
        out.push(rows);
    }
    Ok(out)
}

/// μ(x,a) = (1/K) Σ_k Σ_t γ^t [x_t^k = x, a_t^k = a], one entry per state-action row.
pub fn expert_visitation(mdp: &Mdp, rows: &[Vec<usize>]) -> Vec<f64> {
    let mut mu = vec![0.0; mdp.n_rows()];
    let k = rows.len() as f64;
    for demo in rows {
        let mut g = 1.0;
        for &sa in demo {
            mu[sa] += g / k;
            g *= mdp.discount();
        }
    }
    mu
}

/// The empirical distribution of the demos' first states.
pub fn empirical_start(n_states: usize, demos: &[Demo]) -> Vec<f64> {
    let mut s = vec![0.0; n_states];
    for d in demos {
        s[d[0].0] += 1.0 / demos.len() as f64;
    }
    s
}

/// The loss vector of DESIGN §1 for the given demos.
pub fn loss_vector(mdp: &Mdp, rows: &[Vec<usize>], kind: LossKind, scale: f64) -> Vec<f64> {
    let mut visits = vec![0.0; mdp.n_rows()];
    for demo in rows {
        for &sa in demo {
            visits[sa] += 1.0;
        }
    }
    let mut loss = vec![0.0; mdp.n_rows()];
    for x in 0..mdp.n_states() {
        let r = mdp.rows(x);
        let total: f64 = r.clone().map(|sa| visits[sa]).sum();
        for sa in r {
            loss[sa] = match (kind, total > 0.0) {
                (_, false) => scale,
                (LossKind::State, true) => 0.0,
                (LossKind::Action, true) => scale * (1.0 - visits[sa] / total),
            };
        }
    }
    loss
}

/// A tabular example: MDP (its start distribution is s_i), features F_i (one row per
/// state-action row), expert visitation μ_i, loss l_i and weight β_i. Planning is value
/// iteration.
#[derive(Debug, Clone)]
pub struct TabularExample {
    mdp: Mdp,
    features: Features,
    expert_visitation: Vec<f64>,
    loss: Vec<f64>,
    weight: f64,
    planner: ValueIteration,
    expert_counts: Vec<f64>,
}

impl TabularExample {
    /// The MDP (its start distribution is s_i).
    #[inline]
    pub fn mdp(&self) -> &Mdp {
        &self.mdp
    }
    /// F_i, one feature row per state-action row.
    #[inline]
    pub fn features(&self) -> &Features {
        &self.features
    }
    /// μ_i, the expert's discounted visitation of each state-action row.
    #[inline]
    pub fn expert_visitation(&self) -> &[f64] {
        &self.expert_visitation
    }
    /// l_i, the loss of each state-action row.
    #[inline]
    pub fn loss(&self) -> &[f64] {
        &self.loss
    }
    /// β_i, the example's weight in the objective.
    #[inline]
    pub fn weight(&self) -> f64 {
        self.weight
    }
    /// The value-iteration settings the example plans with.
    #[inline]
    pub fn planner(&self) -> ValueIteration {
        self.planner
    }
    /// The example with other value-iteration settings (tolerance, sweeps, threads).
    pub fn with_planner(mut self, planner: ValueIteration) -> Self {
        self.planner = planner;
        self
    }

    /// Assembles an example; checks that the shapes agree and the weight is ≥ 0.
    pub fn new(
        mdp: Mdp,
        features: Features,
        expert_visitation: Vec<f64>,
        loss: Vec<f64>,
        weight: f64,
    ) -> Result<Self, FieldError> {
        if features.n_rows() != mdp.n_rows() {
            return Err(FieldError::new(
                "features",
                format!(
                    "{} rows, the MDP has {} state-action rows",
                    features.n_rows(),
                    mdp.n_rows()
                ),
            ));
        }
        if expert_visitation.len() != mdp.n_rows() || loss.len() != mdp.n_rows() {
            return Err(FieldError::new(
                "expert_visitation",
                "visitation and loss need one entry per state-action row",
            ));
        }
        if let Some(i) = loss.iter().position(|l| !(l.is_finite() && *l >= 0.0)) {
            return Err(FieldError::new(
                format!("loss[{i}]"),
                format!("{}: losses must be finite and ≥ 0", loss[i]),
            ));
        }
        if !(weight.is_finite() && weight >= 0.0) {
            return Err(FieldError::new(
                "weight",
                format!("{weight} must be finite and ≥ 0"),
            ));
        }
        let expert_counts = features.weighted_sum(&expert_visitation);
        Ok(TabularExample {
            mdp,
            features,
            expert_visitation,
            loss,
            weight,
            planner: ValueIteration::default(),
            expert_counts,
        })
    }

    /// Builds an example from demonstrations: μ_i from the demos, the start distribution
    /// from their first states unless `start` is given, and the loss of `kind` and `scale`.
    pub fn from_demos(
        mdp: Mdp,
        features: Features,
        demos: &[Demo],
        start: Option<Vec<f64>>,
        kind: LossKind,
        scale: f64,
        weight: f64,
    ) -> Result<Self, FieldError> {
        let rows = demo_rows(&mdp, demos)?;
        let start = start.unwrap_or_else(|| empirical_start(mdp.n_states(), demos));
        let mdp = mdp
            .with_start(start)
            .map_err(|e| FieldError::new("start", e.to_string()))?;
        let mu = expert_visitation(&mdp, &rows);
        let loss = loss_vector(&mdp, &rows, kind, scale);
        TabularExample::new(mdp, features, mu, loss, weight)
    }

    /// The reward F w (+ l when `with_loss`) per state-action row.
    pub fn reward(&self, w: &[f64], with_loss: bool) -> Vec<f64> {
        let mut r = self.features.dot(w);
        if with_loss {
            r.iter_mut().zip(&self.loss).for_each(|(r, l)| *r += l);
        }
        r
    }
}

impl MarginExample for TabularExample {
    fn dim(&self) -> usize {
        self.features.dim()
    }
    fn weight(&self) -> f64 {
        self.weight
    }
    fn expert_feature_counts(&self) -> &[f64] {
        &self.expert_counts
    }
    fn plan(&self, w: &[f64], with_loss: bool) -> Result<Augmented, LearnError> {
        let reward = self.reward(w, with_loss);
        let plan = self
            .planner
            .plan(&self.mdp, &reward)
            .map_err(|source| LearnError::Plan { example: 0, source })?;
        let loss = if with_loss {
            dot(&self.loss, &plan.visitation)
        } else {
            0.0
        };
        Ok(Augmented {
            value: plan.objective,
            feature_counts: self.features.weighted_sum(&plan.visitation),
            loss,
        })
    }
}

/// How far the demonstrated actions are from optimal under a reward.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PolicyGap {
    /// Fraction of demonstrated (state, action) visits whose action is optimal (Q within
    /// `1e-9·(1 + |V|)` of V*).
    pub agreement: f64,
    /// max over demonstrated visits of V*(x) − Q*(x, a) ≥ 0 (0: every demonstrated action is
    /// optimal), in reward units.
    pub max_gap: f64,
    /// Mean of V*(x) − Q*(x, a) over demonstrated visits.
    pub mean_gap: f64,
}

impl TabularExample {
    /// Compares the demonstrated actions with the optimal policy for reward `F w`.
    pub fn policy_gap(&self, w: &[f64], demos: &[Demo]) -> Result<PolicyGap, LearnError> {
        self.policy_gap_for(&self.reward(w, false), demos)
    }

    /// Compares the demonstrated actions with the optimal policy for a reward per row.
    pub fn policy_gap_for(&self, reward: &[f64], demos: &[Demo]) -> Result<PolicyGap, LearnError> {
        let (v, _, _) = self
            .planner
            .values(&self.mdp, reward)
            .map_err(|source| LearnError::Plan { example: 0, source })?;
        let q = crate::plan::q_values(&self.mdp, reward, &v);
        let rows = demo_rows(&self.mdp, demos).map_err(|e| LearnError::Example {
            example: 0,
            message: e.to_string(),
        })?;
        let (mut n, mut agree, mut max_gap, mut sum) = (0usize, 0usize, 0.0f64, 0.0);
        for demo in &rows {
            for &sa in demo {
                let x = self.mdp.state_of_row(sa);
                let gap = (v[x] - q[sa]).max(0.0);
                n += 1;
                if gap <= 1e-9 * (1.0 + v[x].abs()) {
                    agree += 1;
                }
                max_gap = max_gap.max(gap);
                sum += gap;
            }
        }
        Ok(PolicyGap {
            agreement: agree as f64 / n.max(1) as f64,
            max_gap,
            mean_gap: sum / n.max(1) as f64,
        })
    }
}
