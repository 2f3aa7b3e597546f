//! Optimal routes from many starts to one goal on one graph under one set of edge costs,
//! sharing the work (the graph version of [`super::GoalPaths`]): the first query runs the
//! one-to-one search (early exit at the goal); the second computes the goal's cost-to-go
//! once — a one-to-all search from the goal over the incoming edges — and it and every
//! later query descend that field (O(route length × degree) each).

use super::graph::{GraphPath, GraphPlanner, GraphSearch};
use super::PlanError;

/// Optimal routes to `goal` under `costs` (one per edge, each > 0 or +∞), for any number
/// of starts; the borrow keeps the costs unchanged while the shared field is in use.
#[derive(Debug)]
pub struct GraphGoalPaths<'g, 'c> {
    planner: GraphPlanner<'g>,
    costs: &'c [f64],
    goal: usize,
    /// Queries answered so far.
    queries: usize,
    /// The goal's cost-to-go (+∞ where the goal cannot be reached), once a second query
    /// asked for it.
    to_go: Option<Vec<f64>>,
}

impl<'g, 'c> GraphGoalPaths<'g, 'c> {
    /// Routes to `goal` under `costs`; checks the costs and the goal (the errors of
    /// [`GraphPlanner::shortest_path`]) before any search.
    pub fn new(
        planner: &GraphPlanner<'g>,
        costs: &'c [f64],
        goal: usize,
    ) -> Result<Self, PlanError> {
        planner.check(costs, &[goal])?;
        Ok(GraphGoalPaths {
            planner: *planner,
            costs,
            goal,
            queries: 0,
            to_go: None,
        })
    }

    /// Whether the goal's cost-to-go has been computed (from the second query on).
    pub fn shares_a_search(&self) -> bool {
        self.to_go.is_some()
    }

    /// An optimal route from `start` to the goal (its cost within rounding of the
    /// one-to-one search's: ties between optimal routes may be broken differently).
    /// Errors: `start` out of range, or no route ([`PlanError::NoRoute`]).
    pub fn path_from(
        &mut self,
        start: usize,
        ws: &mut GraphSearch,
    ) -> Result<GraphPath, PlanError> {
        self.queries += 1;
        if self.queries == 1 {
            return self.planner.shortest_path(self.costs, start, self.goal, ws);
        }
        self.planner.check_nodes(&[start])?;
        if self.to_go.is_none() {
            self.to_go = Some(self.planner.distances_to(self.costs, self.goal, ws)?);
        }
        let to_go = self.to_go.as_deref().expect("just computed");
        match self.descend(to_go, start) {
            Some(path) => Ok(path),
            None if to_go[start].is_infinite() => Err(PlanError::NoRoute {
                from: start,
                to: self.goal,
            }),
            // rounding left no strictly falling step (costs over a range where sums
            // absorb the cheapest edge): the one-to-one search answers instead
            None => self.planner.shortest_path(self.costs, start, self.goal, ws),
        }
    }

    /// The route from `start` down the cost-to-go: from each node, its first out-edge
    /// (ascending id) e = u → v with to_go(v) < to_go(u) and fl(to_go(v) + c(e)) =
    /// to_go(u) — the edge the backward search settled u through, or one tied with it.
    /// `None` when the goal cannot be reached, or no such edge is found within as many
    /// steps as the graph has nodes.
    fn descend(&self, to_go: &[f64], start: usize) -> Option<GraphPath> {
        let g = self.planner.graph;
        if !to_go[start].is_finite() {
            return None;
        }
        let mut edges = Vec::new();
        let mut u = start;
        while u != self.goal {
            if edges.len() >= g.n_nodes() {
                return None;
            }
            let hu = to_go[u];
            let &e = g.out_edges(u).iter().find(|&&e| {
                let v = g.heads[e as usize] as usize;
                to_go[v] < hu && to_go[v] + self.costs[e as usize] == hu
            })?;
            edges.push(e as usize);
            u = g.heads[e as usize] as usize;
        }
        Some(self.planner.path_of(start, edges, |e| self.costs[e]))
    }
}
