//! The planning oracle: given a reward per state-action row, return the optimal value, a
//! greedy policy and the visitation frequencies μ of that policy from the start distribution,
//! i.e. a maximiser of r·μ over the flow polytope G (DESIGN §1). No I/O happens here.

mod dijkstra;
pub mod graph;
pub mod graph_bidir;
mod graph_dial;
pub mod graph_goal;
pub mod graph_landmarks;
pub mod grid;
mod grid_dial;
pub mod grid_goal;
mod radix_heap;
mod value_iteration;
mod visitation;

pub use dijkstra::{astar, DeterministicPlanner};
pub use graph::{Graph, GraphError, GraphPath, GraphPlanner, GraphSearch};
pub use graph_bidir::{BidirectionalSearch, RowCosts};
pub use graph_goal::GraphGoalPaths;
pub use graph_landmarks::Landmarks;
pub use grid::{Connectivity, GridPath, GridPlanner, GridSearch};
pub use grid_goal::GoalPaths;
pub use radix_heap::RadixHeap;
pub use value_iteration::ValueIteration;
pub use visitation::{visitation, Policy, VisitationOptions};

use crate::mdp::Mdp;
use thiserror::Error;

/// The result of planning with reward `r` on an MDP.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Optimal value V*(x) per state (0 at terminals), in reward units.
    pub values: Vec<f64>,
    /// Greedy policy: the chosen state-action row per state (`None` at terminals).
    pub policy: Vec<Option<usize>>,
    /// Discounted visitation frequencies μ(x, a) of the policy from the start distribution,
    /// one per state-action row; μ satisfies the Bellman-flow equations.
    pub visitation: Vec<f64>,
    /// r·μ, the expected discounted return of the policy from the start distribution.
    pub objective: f64,
    /// Certified bound on V* − V^π in the max norm, when the planner can give one
    /// (0 for exact planners).
    pub suboptimality_bound: Option<f64>,
}

/// Anything that maximises r·μ over the flow polytope of an MDP.
///
/// ```
/// use mmp::mdp::MdpBuilder;
/// use mmp::plan::{Planner, ValueIteration};
///
/// // a chain 0 → 1 → 2 (terminal); in state 0, action 1 stays put
/// let mdp = MdpBuilder::new(3)
///     .n_actions(2)
///     .discount(0.9)
///     .terminal(2)
///     .start(vec![1.0, 0.0, 0.0])
///     .transition(0, 0, 1, 1.0)
///     .transition(0, 1, 0, 1.0)
///     .transition(1, 0, 2, 1.0)
///     .build()?;
/// // one reward per state-action row: moving on pays 1, staying costs 1
/// let reward = vec![1.0, -1.0, 1.0];
/// let plan = ValueIteration::default().plan(&mdp, &reward)?;
/// assert_eq!(plan.policy[0], Some(0)); // move on
/// assert!((plan.values[0] - 1.9).abs() < 1e-6); // 1 + 0.9 · 1
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub trait Planner: Send + Sync {
    /// Plans with `reward` (one entry per state-action row of `mdp`).
    fn plan(&self, mdp: &Mdp, reward: &[f64]) -> Result<Plan, PlanError>;
}

/// Why planning failed. Each variant names the state (and action) at fault.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum PlanError {
    #[error("reward has {got} entries, the MDP has {expected} state-action rows")]
    /// A reward vector of the wrong length.
    RewardLength {
        /// Entries given.
        got: usize,
        /// State-action rows of the MDP.
        expected: usize,
    },
    #[error("reward of state {state}, action {action} is {value}: not finite")]
    /// A reward that is not finite.
    RewardNotFinite {
        /// The state.
        state: usize,
        /// The action.
        action: u32,
        /// The reward.
        value: f64,
    },
    #[error("cost of state {state}, action {action} is {cost}: shortest-path planners need every cost > 0")]
    /// A cost ≤ 0 for a shortest-path planner.
    NonPositiveCost {
        /// The state.
        state: usize,
        /// The action.
        action: u32,
        /// The cost (−reward).
        cost: f64,
    },
    #[error(
        "cell ({row}, {col}) has cost {cost}: grid costs must be > 0 (use +inf for blocked cells)"
    )]
    /// A cell cost ≤ 0 (or not finite) for the grid planner.
    NonPositiveCellCost {
        /// The row.
        row: usize,
        /// The column.
        col: usize,
        /// The cost.
        cost: f64,
    },
    #[error("state {state}, action {action} has {successors} successors: this planner needs deterministic dynamics")]
    /// A stochastic transition for a planner that needs deterministic dynamics.
    NotDeterministic {
        /// The state.
        state: usize,
        /// The action.
        action: u32,
        /// Its successors.
        successors: usize,
    },
    #[error("this planner needs discount 1 (shortest paths to terminals), the MDP has {0}")]
    /// A discount < 1 for a planner that needs shortest paths (discount 1).
    Discounted(f64),
    #[error("value iteration did not converge in {sweeps} sweeps (last change {residual:e})")]
    /// Value iteration did not converge.
    NotConverged {
        /// Sweeps run.
        sweeps: usize,
        /// The last sup-norm change.
        residual: f64,
    },
    #[error("visitation frequencies did not converge in {iterations} iterations (last change {residual:e}); the policy may never reach a terminal")]
    /// Visitation frequencies did not converge.
    VisitationNotConverged {
        /// Iterations run.
        iterations: usize,
        /// The last change.
        residual: f64,
    },
    #[error("state {state} has no path to a terminal under this policy or reward")]
    /// A state with no path to a terminal.
    Unreachable {
        /// The state.
        state: usize,
    },
    #[error("cell ({row}, {col}) is outside the {rows}×{cols} map")]
    /// A cell outside the map.
    CellOutOfMap {
        /// The row.
        row: usize,
        /// The column.
        col: usize,
        /// Rows of the map.
        rows: usize,
        /// Columns of the map.
        cols: usize,
    },
    #[error("cell ({row}, {col}) is blocked")]
    /// A blocked start, goal or path cell.
    CellBlocked {
        /// The row.
        row: usize,
        /// The column.
        col: usize,
    },
    #[error("no path from ({}, {}) to ({}, {})", from.0, from.1, to.0, to.1)]
    /// No path between two cells.
    NoPath {
        /// The start cell.
        from: (usize, usize),
        /// The goal cell.
        to: (usize, usize),
    },
    #[error("cost map has {got} cells, the map has {expected}")]
    /// A cost map of the wrong size.
    CostLength {
        /// Cells given.
        got: usize,
        /// Cells of the map.
        expected: usize,
    },
    #[error("edge costs: {got} given, the graph has {expected} edges")]
    /// Edge costs of the wrong length.
    EdgeCostLength {
        /// Costs given.
        got: usize,
        /// Edges of the graph.
        expected: usize,
    },
    #[error("cost of edge {edge} is {cost}: route planners need every cost > 0 (or +∞ for an edge not to use)")]
    /// An edge cost ≤ 0 or NaN.
    NonPositiveEdgeCost {
        /// The edge.
        edge: usize,
        /// Its cost.
        cost: f64,
    },
    #[error("node {node} is out of range (the graph has {n_nodes} nodes)")]
    /// A start or goal node that does not exist.
    NodeOutOfRange {
        /// The node given.
        node: usize,
        /// Nodes of the graph.
        n_nodes: usize,
    },
    #[error("no route from node {from} to node {to}")]
    /// No route between two nodes.
    NoRoute {
        /// The start node.
        from: usize,
        /// The goal node.
        to: usize,
    },
}

pub(crate) fn check_reward(mdp: &Mdp, reward: &[f64]) -> Result<(), PlanError> {
    if reward.len() != mdp.n_rows() {
        return Err(PlanError::RewardLength {
            got: reward.len(),
            expected: mdp.n_rows(),
        });
    }
    if let Some(sa) = reward.iter().position(|r| !r.is_finite()) {
        return Err(PlanError::RewardNotFinite {
            state: mdp.state_of_row(sa),
            action: mdp.action_of_row(sa),
            value: reward[sa],
        });
    }
    Ok(())
}

/// Q-values `r(sa) + γ Σ p v` for every row: handy for inspecting ties.
pub fn q_values(mdp: &Mdp, reward: &[f64], values: &[f64]) -> Vec<f64> {
    (0..mdp.n_rows())
        .map(|sa| reward[sa] + mdp.discount() * mdp.expect(sa, values))
        .collect()
}
