//! Optimal paths from many starts to one goal on one cost map, sharing the work: the
//! first query runs the one-to-one search (early exit at the goal); the second computes
//! the goal's cost-to-go once (one search from the goal: moves are symmetric, so distances
//! from the goal are distances to it), and it and every later query descend that field
//! (O(path length) each).

use super::grid::{GridPath, GridPlanner, GridSearch};
use super::PlanError;

/// Optimal paths to `goal` on the cost map `cost`, for any number of starts; the borrow
/// keeps the cost map unchanged while the shared field is in use.
#[derive(Debug)]
pub struct GoalPaths<'c> {
    planner: GridPlanner,
    cost: &'c [f64],
    goal: (usize, usize),
    /// Queries answered so far.
    queries: usize,
    /// The goal's cost-to-go, once a second query asked for it.
    to_go: Option<Vec<f64>>,
}

impl<'c> GoalPaths<'c> {
    /// Paths to `goal` on `cost`; checks the cost map and the goal (the errors of
    /// [`GridPlanner::shortest_path`]) before any search.
    pub fn new(
        planner: &GridPlanner,
        cost: &'c [f64],
        goal: (usize, usize),
    ) -> Result<Self, PlanError> {
        planner.cost_range(cost)?;
        planner.check_cell(cost, goal)?;
        Ok(GoalPaths {
            planner: *planner,
            cost,
            goal,
            queries: 0,
            to_go: None,
        })
    }

    /// Whether the goal's cost-to-go has been computed (from the second query on).
    pub fn shares_a_search(&self) -> bool {
        self.to_go.is_some()
    }

    /// An optimal path from `start` to the goal, and its cost (within rounding of the
    /// one-to-one search's: ties between optimal paths may be broken differently).
    /// Errors: `start` off the map or blocked, or no path ([`PlanError::NoPath`]).
    pub fn path_from(
        &mut self,
        start: (usize, usize),
        ws: &mut GridSearch,
    ) -> Result<GridPath, PlanError> {
        self.queries += 1;
        if self.queries == 1 {
            return self.planner.shortest_path(self.cost, start, self.goal, ws);
        }
        if self.to_go.is_none() {
            self.to_go = Some(self.planner.cost_to_go(self.cost, self.goal, ws)?);
        }
        let to_go = self.to_go.as_deref().expect("just computed");
        match self.planner.descend(self.cost, to_go, start) {
            Err(PlanError::Unreachable { .. }) => Err(PlanError::NoPath {
                from: start,
                to: self.goal,
            }),
            other => other,
        }
    }
}
