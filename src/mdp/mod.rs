//! The Markov decision process model: finite states, per-state action sets, sparse
//! transitions, discount, absorbing terminals and a start distribution.
//!
//! Layout: every state `x` owns a contiguous block of *state-action rows*
//! `state_ptr[x]..state_ptr[x+1]` (empty for terminals). Each row `sa` owns the successor list
//! `sa_ptr[sa]..sa_ptr[sa+1]` in `succ` / `prob` (one CSR over state-action rows; there is never
//! a dense S×A×S array). Rewards, losses, features and visitation frequencies are all indexed by
//! state-action row.

mod builder;
mod features;
pub mod gridworld;
mod unroll;

pub use builder::{MdpBuilder, PROBABILITY_TOLERANCE};
pub use features::Features;
pub use unroll::{unroll, unroll_rows};

use thiserror::Error;

/// A validated MDP. Construct it with [`MdpBuilder`]; every instance satisfies:
/// probabilities are finite, ≥ 0 and sum to 1 within [`PROBABILITY_TOLERANCE`] per row;
/// every non-terminal state has at least one action; terminals have none; the start
/// distribution is a probability vector; γ ∈ (0, 1], and with γ = 1 every non-terminal state
/// can reach a terminal.
#[derive(Debug, Clone, PartialEq)]
pub struct Mdp {
    pub(crate) n_states: usize,
    pub(crate) state_ptr: Vec<usize>,
    pub(crate) action_id: Vec<u32>,
    pub(crate) sa_ptr: Vec<usize>,
    pub(crate) succ: Vec<u32>,
    pub(crate) prob: Vec<f64>,
    pub(crate) discount: f64,
    pub(crate) terminal: Vec<bool>,
    pub(crate) start: Vec<f64>,
}

impl Mdp {
    /// Number of states |X|.
    pub fn n_states(&self) -> usize {
        self.n_states
    }
    /// Number of state-action rows Σ_x |A(x)|.
    pub fn n_rows(&self) -> usize {
        self.action_id.len()
    }
    /// Number of stored transitions (non-zeros of the sparse dynamics).
    pub fn n_transitions(&self) -> usize {
        self.succ.len()
    }
    /// Discount factor γ ∈ (0, 1].
    pub fn discount(&self) -> f64 {
        self.discount
    }
    /// Whether state `x` is terminal (absorbing, no actions, no reward).
    pub fn is_terminal(&self, x: usize) -> bool {
        self.terminal[x]
    }
    /// Terminal flags, one per state.
    pub fn terminals(&self) -> &[bool] {
        &self.terminal
    }
    /// Start distribution s (sums to 1).
    pub fn start(&self) -> &[f64] {
        &self.start
    }
    /// State-action rows of state `x`.
    pub fn rows(&self, x: usize) -> std::ops::Range<usize> {
        self.state_ptr[x]..self.state_ptr[x + 1]
    }
    /// The user-facing action id of row `sa` (the `a` of `(s, a)` given to the builder).
    pub fn action_of_row(&self, sa: usize) -> u32 {
        self.action_id[sa]
    }
    /// The state that owns row `sa` (binary search; O(log S)).
    pub fn state_of_row(&self, sa: usize) -> usize {
        self.state_ptr.partition_point(|&p| p <= sa) - 1
    }
    /// Row of action `a` in state `x`, if that action exists there.
    pub fn row_of(&self, x: usize, a: u32) -> Option<usize> {
        let r = self.rows(x);
        let ids = &self.action_id[r.clone()];
        ids.iter().position(|&id| id == a).map(|k| r.start + k)
    }
    /// Successors of row `sa` as `(next_state, probability)` pairs.
    pub fn successors(&self, sa: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.sa_ptr[sa]..self.sa_ptr[sa + 1];
        self.succ[r.clone()]
            .iter()
            .zip(&self.prob[r])
            .map(|(&s, &p)| (s as usize, p))
    }
    /// Raw successor slices of row `sa` (hot loops).
    #[inline]
    pub(crate) fn succ_slices(&self, sa: usize) -> (&[u32], &[f64]) {
        let r = self.sa_ptr[sa]..self.sa_ptr[sa + 1];
        (&self.succ[r.clone()], &self.prob[r])
    }
    /// True when every row has exactly one successor (with probability 1).
    pub fn is_deterministic(&self) -> bool {
        self.sa_ptr.windows(2).all(|w| w[1] - w[0] == 1)
    }
    /// The same dynamics with another start distribution (validated).
    pub fn with_start(&self, start: Vec<f64>) -> Result<Mdp, MdpError> {
        builder::validate_start(self.n_states, &start)?;
        let mut m = self.clone();
        m.start = start;
        Ok(m)
    }
    /// One-step expectation `Σ_x' p(x'|sa) v(x')`.
    #[inline]
    pub fn expect(&self, sa: usize, v: &[f64]) -> f64 {
        let (s, p) = self.succ_slices(sa);
        s.iter().zip(p).map(|(&x, &q)| q * v[x as usize]).sum()
    }
}

/// A violation found while building an [`Mdp`]; each names the state (and action) at fault.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum MdpError {
    #[error("the MDP has no states")]
    /// No states.
    NoStates,
    #[error("discount {0} is outside (0, 1]")]
    /// A discount outside (0, 1].
    Discount(f64),
    #[error("discount 1 needs at least one terminal state")]
    /// Discount 1 without a terminal state.
    UndiscountedWithoutTerminals,
    #[error("discount 1: no terminal state is reachable from state {state}")]
    /// Discount 1 and no terminal reachable from a state.
    TerminalUnreachable {
        /// The state.
        state: usize,
    },
    #[error("state {state} is out of range (the MDP has {n_states} states)")]
    /// A state index out of range.
    StateOutOfRange {
        /// The state.
        state: usize,
        /// States of the MDP.
        n_states: usize,
    },
    #[error("transition from state {state}, action {action} to state {next}: next state out of range (the MDP has {n_states} states)")]
    /// A transition to a state out of range.
    NextStateOutOfRange {
        /// The state.
        state: usize,
        /// The action.
        action: u32,
        /// The next state given.
        next: usize,
        /// States of the MDP.
        n_states: usize,
    },
    #[error("action {action} of state {state} is out of range (the MDP has {n_actions} actions)")]
    /// An action index out of range.
    ActionOutOfRange {
        /// The state.
        state: usize,
        /// The action.
        action: u32,
        /// Actions of the MDP.
        n_actions: usize,
    },
    #[error("transition from state {state}, action {action} to state {next}: probability {p} is negative or not finite")]
    /// A transition probability that is negative or not finite.
    BadProbability {
        /// The state.
        state: usize,
        /// The action.
        action: u32,
        /// The next state.
        next: usize,
        /// The probability.
        p: f64,
    },
    #[error("state {state}, action {action}: probabilities sum to {sum}, not 1 (tolerance {tol})")]
    /// A state-action's probabilities do not sum to 1.
    RowSum {
        /// The state.
        state: usize,
        /// The action.
        action: u32,
        /// Their sum.
        sum: f64,
        /// The tolerance.
        tol: f64,
    },
    #[error("non-terminal state {state} has no actions")]
    /// A non-terminal state without actions.
    NoActions {
        /// The state.
        state: usize,
    },
    #[error("terminal state {state} has transitions (action {action}); terminals are absorbing and take no actions")]
    /// A terminal state with transitions.
    TerminalWithActions {
        /// The state.
        state: usize,
        /// The action it has.
        action: u32,
    },
    #[error("start distribution has length {len}, expected {n_states}")]
    /// A start distribution of the wrong length.
    StartLength {
        /// Its length.
        len: usize,
        /// States of the MDP.
        n_states: usize,
    },
    #[error("start distribution entry {state} is {p}: negative or not finite")]
    /// A start probability that is negative or not finite.
    StartEntry {
        /// The state.
        state: usize,
        /// The probability.
        p: f64,
    },
    #[error("start distribution sums to {sum}, not 1")]
    /// A start distribution that does not sum to 1.
    StartSum {
        /// Its sum.
        sum: f64,
    },
    #[error("features have {rows} rows, expected {expected}")]
    /// A feature matrix with the wrong number of rows.
    FeatureRows {
        /// Rows given.
        rows: usize,
        /// Rows expected (state-action rows, or states).
        expected: usize,
    },
    #[error("feature row {row}, column {col} is {value}: not finite")]
    /// A feature that is not finite.
    FeatureNotFinite {
        /// The row.
        row: usize,
        /// The column (feature).
        col: usize,
        /// The value.
        value: f64,
    },
    #[error("grid world: {0}")]
    /// A grid world specification that does not make an MDP.
    Grid(String),
}
