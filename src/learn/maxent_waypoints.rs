//! Latent maximum entropy IRL for waypoint demonstrations on grid maps: the likelihood that
//! a path of the goal-conditioned MaxEnt distribution ([`super::maxent_grid`]) from a
//! demonstration's start to its goal visits its waypoints in order,
//!
//! ```text
//! P(w_1, …, w_m | s, g) = Π_legs Z(w_k → w_{k+1}) / Z(s → g),
//! ```
//!
//! where Z(u → v) sums exp(−cost_θ(ξ)) over the paths from u to their first arrival at v
//! that do not pass through the goal g before the last leg (the s → g distribution absorbs
//! at g): a path from s to its first arrival at g that visits the waypoints in order splits
//! uniquely at its first arrival at each one, so the product counts each such path once. A
//! leg between adjacent waypoints is the move the demonstration shows: its "partition
//! function" is that move's exp(−cost), so waypoints on every cell of a path give grid
//! MaxEnt's likelihood of that path. Learning minimises the (non-convex) negative log-
//! likelihood
//!
//! ```text
//! J(θ) = λ/2‖θ‖² + (1/n) Σ_i β_i [log Z_i(s → g) − Σ_k log Z_i(leg k)],
//! ∇J  = λθ + (1/n) Σ_i β_i [Σ_k E_leg k[ψ] − E_{s→g}[ψ]]
//! ```
//!
//! (ψ the cost-form features of a path) by projected L-BFGS over the positive-cost box, as
//! grid MaxEnt does. Unlike the hard completions of CCCP, every path through the waypoints
//! counts with its probability, so the fit does not commit to one completion between
//! waypoints far apart; a demonstration without interior waypoints has likelihood 1 under
//! every cost and is left out. Horizons truncate each distribution to paths of at most H
//! moves (see [`WaypointExample::new`]); the identity above is exact for unbounded paths.
//!
//! Cost per evaluation and demonstration: one soft plan for s → g and one per leg between
//! waypoints apart, each O(H · cells · neighbours).

use super::maxent_grid::{
    check_costs, expected_features, neighbour_table, soft_plan_with, GridHorizon, GridMaxEntParams,
};
use super::soft_paths::{combine, SoftPathFit};
use super::{dot, Bounds, GridExample, GridLoss, GridMap, LearnError, MarginExample};
use crate::plan::{GridPlanner, GridSearch};
use rayon::prelude::*;
use std::sync::Arc;

/// One leg of a waypoint demonstration.
#[derive(Debug, Clone)]
enum Leg {
    /// Adjacent waypoints: the demonstrated move, its cost-form features.
    Move(Vec<f64>),
    /// Waypoints apart: the soft paths between them (the example's path is any path from
    /// the one to the other; only its ends and its length, for the horizon, are used).
    Soft(GridExample, usize),
}

/// A waypoint demonstration prepared for latent MaxEnt.
#[derive(Debug, Clone)]
pub struct WaypointExample {
    full: GridExample,
    /// The map's legal moves, shared by start → goal and every leg.
    neighbours: Vec<[u32; 8]>,
    horizon: usize,
    legs: Vec<Leg>,
}

impl WaypointExample {
    /// The demonstration with waypoints `waypoints` (start first, goal last, consecutive ones
    /// distinct) on `map`, planned by `planner`, with weight β. `None` when it says nothing
    /// about the cost: no interior waypoint and a start not adjacent to the goal (its
    /// likelihood is 1 under every cost). Horizons: with `GridHorizon::Factor(f)`, a leg
    /// between waypoints apart takes at most ⌈f·m⌉ moves, m the moves of the shortest path
    /// between them on the unblocked cells, and start → goal at most ⌈f·M⌉, M the sum of the
    /// legs' m (1 per adjacent pair), so waypoints on every cell of a path give grid MaxEnt's
    /// horizon; with `Steps(h)`, h for start → goal and for every leg. Errors: fewer than two
    /// waypoints, a waypoint outside the map or blocked, or one the previous cannot reach (the
    /// message names the waypoint's index).
    pub fn new(
        map: Arc<GridMap>,
        waypoints: &[(usize, usize)],
        planner: GridPlanner,
        weight: f64,
        horizon: GridHorizon,
    ) -> Result<Option<WaypointExample>, String> {
        let n = waypoints.len();
        if n < 2 {
            return Err(format!(
                "{n} waypoint(s): a waypoint demonstration needs a start and a goal"
            ));
        }
        if !(weight.is_finite() && weight >= 0.0) {
            return Err(format!("weight {weight} must be finite and ≥ 0"));
        }
        let unit: Vec<f64> = (0..map.cells())
            .map(|x| {
                if map.is_blocked(x) {
                    f64::INFINITY
                } else {
                    1.0
                }
            })
            .collect();
        let mut ws = GridSearch::default();
        // the soft paths from u to v; the example's path is the shortest one (its moves m)
        let mut soft = |u: (usize, usize), v: (usize, usize)| {
            let path = planner
                .shortest_path(&unit, u, v, &mut ws)
                .map_err(|e| format!("{u:?} → {v:?}: {e}"))?;
            let moves = path.cells.len() - 1;
            let e = GridExample::new(
                map.clone(),
                path.cells,
                planner,
                GridLoss::State,
                0.0,
                weight,
            )
            .map_err(|e| format!("{u:?} → {v:?}: {e}"))?;
            Ok::<_, String>((e, moves))
        };
        let leg_horizon = |m: usize| match horizon {
            GridHorizon::Factor(f) => ((f * m as f64).ceil() as usize).max(1),
            GridHorizon::Steps(h) => h,
        };
        let goal = waypoints[n - 1];
        if let Some(k) = waypoints[..n - 1].iter().position(|&w| w == goal) {
            return Err(format!(
                "waypoint {k} is the goal {goal:?}: a path ends at its first arrival at its goal (split the demonstration there)"
            ));
        }
        let mut legs = Vec::with_capacity(n - 1);
        let mut moves = 0;
        for (k, leg) in waypoints.windows(2).enumerate() {
            let (u, v) = (leg[0], leg[1]);
            let at = |m: String| format!("waypoint {}: {m}", k + 1);
            if u == v {
                return Err(at(format!("{v:?} repeats the waypoint before it")));
            }
            if planner.is_legal_move(|x| map.is_blocked(x), u, v) {
                legs.push(Leg::Move(map.path_features(&[u, v])));
                moves += 1;
            } else {
                let (e, m) = soft(u, v).map_err(at)?;
                legs.push(Leg::Soft(e, leg_horizon(m)));
                moves += m;
            }
        }
        if n == 2 && matches!(legs[0], Leg::Soft(..)) {
            return Ok(None);
        }
        let (full, _) = soft(waypoints[0], waypoints[n - 1])?;
        Ok(Some(WaypointExample {
            neighbours: neighbour_table(&full),
            full,
            horizon: leg_horizon(moves),
            legs,
        }))
    }

    /// Weight dimension (bias first).
    pub fn dim(&self) -> usize {
        self.full.dim()
    }

    /// The example's weight β.
    pub fn weight(&self) -> f64 {
        self.full.weight()
    }

    /// The horizon of the start → goal distribution.
    pub fn horizon(&self) -> usize {
        self.horizon
    }
}

/// (NLL, expected features of s → g, Σ legs' expected features, β) of one demonstration.
type PerDemo = ((f64, Vec<f64>, f64), Vec<f64>);

/// One demonstration (example `i`) at θ.
fn per_demo(
    i: usize,
    d: &WaypointExample,
    theta: &[f64],
    budget: usize,
) -> Result<PerDemo, LearnError> {
    let at = |message: String| LearnError::Example {
        example: i,
        message,
    };
    let cost = d.full.map().cost_map(theta);
    check_costs(&cost, i)?;
    let full = soft_plan_with(&d.full, &d.neighbours, &cost, d.horizon, budget).map_err(at)?;
    let mut nll = full.log_partition;
    let mut legs = vec![0.0; theta.len()];
    // the legs before the last avoid the goal (the s → g paths end at their first arrival),
    // on a copy of the costs made when the first such leg needs it
    let mut avoiding: Option<Vec<f64>> = None;
    let last = d.legs.len() - 1;
    for (k, leg) in d.legs.iter().enumerate() {
        match leg {
            Leg::Move(psi) => {
                nll += dot(theta, psi);
                for (a, b) in legs.iter_mut().zip(psi) {
                    *a += b;
                }
            }
            Leg::Soft(e, h) => {
                let c = if k == last {
                    &cost
                } else {
                    avoiding.get_or_insert_with(|| {
                        let (g, cols) = (d.full.goal(), d.full.map().cols());
                        let mut c = cost.clone();
                        c[g.0 * cols + g.1] = f64::INFINITY;
                        c
                    })
                };
                let p = soft_plan_with(e, &d.neighbours, c, *h, budget)
                    .map_err(|m| at(format!("leg {k} ({:?} → {:?}): {m}", e.start(), e.goal())))?;
                nll -= p.log_partition;
                for (a, b) in legs.iter_mut().zip(expected_features(e, &p.cell_weights)) {
                    *a += b;
                }
            }
        }
    }
    Ok((
        (
            nll,
            expected_features(&d.full, &full.cell_weights),
            d.weight(),
        ),
        legs,
    ))
}

/// J(θ) and ∇J(θ) of latent MaxEnt (see the module docs).
pub fn latent_objective(
    demos: &[WaypointExample],
    theta: &[f64],
    lambda: f64,
    budget: usize,
) -> Result<(f64, Vec<f64>), LearnError> {
    let per: Vec<Result<PerDemo, LearnError>> = demos
        .par_iter()
        .enumerate()
        .map(|(i, d)| per_demo(i, d, theta, budget))
        .collect();
    let per: Vec<PerDemo> = per.into_iter().collect::<Result<_, _>>()?;
    combine(
        theta,
        lambda,
        per.iter().map(|(a, legs)| Ok((a.clone(), &legs[..]))),
    )
}

impl GridMaxEntParams {
    /// Minimises latent MaxEnt's J over `bounds` from the point of the box nearest to
    /// (1, 0, …, 0) (a uniform cost), reporting each iteration to `observer`.
    pub fn fit_waypoints(
        &self,
        demos: &[WaypointExample],
        bounds: &Bounds,
        observer: &mut dyn super::Observer,
    ) -> Result<SoftPathFit, LearnError> {
        let dim = demos.first().map(|d| d.dim());
        // soft plans per evaluation: start → goal and each leg between waypoints apart
        let calls = demos
            .iter()
            .map(|d| 1 + d.legs.iter().filter(|l| matches!(l, Leg::Soft(..))).count())
            .sum();
        self.fit_prepared(
            dim,
            calls,
            bounds,
            || Ok(()),
            |_, theta| latent_objective(demos, theta, self.lambda, self.memory_budget),
            observer,
        )
    }
}
