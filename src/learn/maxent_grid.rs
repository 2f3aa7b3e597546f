//! Maximum entropy IRL on grid maps (Ziebart, Maas, Bagnell & Dey 2008): a distribution over
//! the paths from an example's start to its goal,
//!
//! ```text
//! P(ξ) = exp(−cost_θ(ξ)) / Z,   cost_θ(ξ) = Σ_moves len · (c(x) + c(x'))/2,   c = θ·(1, φ)
//! ```
//!
//! over the paths that reach the goal (first arrival; the goal absorbs) within H moves. The
//! cost model and the move rules are exactly those of the grid planners (DESIGN §2), so a
//! learned model plans with `mmp plan` and is scored with `mmp eval` like any other. Grid
//! moves are deterministic, so maximum causal entropy (Ziebart 2010) and maximum entropy over
//! paths (2008) are the same model here.
//!
//! **Soft values** (log-space, numerically stable log-sum-exp), with k = moves left:
//! `V_0 = 0` at the goal and −∞ elsewhere; `V_k(goal) = 0`;
//! `V_k(x) = log Σ_{x'} exp(−len·(c(x)+c(x'))/2 + V_{k−1}(x'))`; `log Z = V_H(start)`.
//! The policy with k moves left is `π_k(x'|x) = exp(−e(x,x') + V_{k−1}(x') − V_k(x))`; a
//! forward pass from the start gives the expected move flows and so the expected feature
//! counts. Memory: the H+1 soft-value layers are kept when they fit `memory_budget`, otherwise
//! only every ⌈√(H+1)⌉-th layer is kept and the others are recomputed segment by segment
//! during the forward pass (√H layers in memory, one extra backward pass).
//!
//! **Learning** minimises the convex negative log-likelihood
//! `J(θ) = λ/2‖θ‖² + (1/n) Σ_i β_i [cost_θ(ξ_i) + log Z_i(θ)]`, whose gradient is
//! `λθ + (1/n) Σ_i β_i (ψ(ξ_i) − E_θ[ψ])` in cost form, over the positivity box of the grid
//! planners (bias ≥ ε, w ≥ 0 with nonnegative features) so every learned cost is positive and
//! plannable by Dijkstra/A*. The box-constrained problem is solved by projected L-BFGS:
//! coordinates on a bound whose gradient points outside are held fixed, the L-BFGS direction
//! (memory 10) is computed on the others, and an Armijo backtracking search runs along the
//! projected path P(θ + α d). It stops when the projected gradient ‖P(θ − ∇J) − θ‖∞ falls
//! below `gradient_tolerance` or an iteration lowers J by less than `relative_tolerance`·|J|.
//!
//! Cost per evaluation and example: O(H · cells · neighbours) exp/log operations (soft values
//! in parallel over cells on large maps, examples in parallel).
#![allow(clippy::needless_range_loop)] // cell-indexed recursions read clearer with indices

use super::soft_paths::{
    check_params, combine, layered, logsumexp_with_max, minimise_in_box, relative_change,
    SoftPathFit, Stopping, NEGLIGIBLE_MASS,
};
use super::{dot, Bounds, GridExample, LearnError, MarginExample};
use rayon::prelude::*;

const NONE: u32 = u32::MAX;
/// Directions in the neighbour table (straight first), as the grid planner orders them.
use crate::plan::grid::MOVES as DIRS;
/// Maps with at least this many cells compute each soft-value layer in parallel.
const PARALLEL_CELLS: usize = 1 << 15;

/// How many moves a path may take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GridHorizon {
    /// H = ⌈factor · moves of the expert path⌉ per example (factor ≥ 1).
    Factor(f64),
    /// The same H for every example (≥ the longest expert path's moves).
    Steps(usize),
}

impl GridHorizon {
    /// The horizon for a demonstration of `moves` moves (example `example`, called `what`,
    /// its moves `unit` in the error when the horizon is shorter than it).
    pub(super) fn steps(
        self,
        moves: usize,
        example: usize,
        what: &str,
        unit: &str,
    ) -> Result<usize, LearnError> {
        let h = match self {
            GridHorizon::Factor(f) => (f * moves as f64).ceil() as usize,
            GridHorizon::Steps(s) => s,
        };
        if h < moves {
            return Err(LearnError::Example {
                example,
                message: format!("{what} takes {moves} {unit}, more than the horizon of {h}"),
            });
        }
        Ok(h)
    }
}

/// Hyper-parameters of grid MaxEnt.
#[derive(Debug, Clone, PartialEq)]
pub struct GridMaxEntParams {
    /// λ of λ/2‖θ‖² (≥ 0).
    pub lambda: f64,
    /// Projected L-BFGS iterations.
    pub iterations: usize,
    /// The most moves a path may take.
    pub horizon: GridHorizon,
    /// Stop when the projected gradient's sup-norm falls below this.
    pub gradient_tolerance: f64,
    /// Or when an iteration lowers J by less than this fraction of |J|.
    pub relative_tolerance: f64,
    /// Bytes of soft-value layers one example may keep before checkpointing (√H layers).
    pub memory_budget: usize,
}

impl Default for GridMaxEntParams {
    fn default() -> Self {
        GridMaxEntParams {
            lambda: 0.01,
            iterations: 100,
            horizon: GridHorizon::Factor(2.0),
            gradient_tolerance: 1e-5,
            relative_tolerance: 1e-9,
            memory_budget: 256 << 20,
        }
    }
}

/// The outcome of a grid MaxEnt fit (θ = (bias, w)).
pub type GridMaxEntFit = super::soft_paths::SoftPathFit;

/// Soft planning result for one example.
#[derive(Debug, Clone, PartialEq)]
pub struct GridSoftPlan {
    /// log Z = V_H(start).
    pub log_partition: f64,
    /// h(x) = expected length-weighted visits: every move x → x' of length len taken with
    /// probability p adds p·len/2 to both ends. Expected cost-form features: Σ_x h(x)(1, φ(x)).
    pub cell_weights: Vec<f64>,
}

/// Legal moves of each cell (the grid planner's rules, blocked cells have none).
pub(super) fn neighbour_table(e: &GridExample) -> Vec<[u32; 8]> {
    let m = &e.map();
    let unit: Vec<f64> = (0..m.rows() * m.cols())
        .map(|x| if m.is_blocked(x) { f64::INFINITY } else { 1.0 })
        .collect();
    (0..m.rows() * m.cols())
        .map(|x| {
            let (r, c) = (x / m.cols(), x % m.cols());
            let mut nb = [NONE; 8];
            if m.is_blocked(x) {
                return nb;
            }
            for (d, &(dr, dc, _)) in DIRS.iter().enumerate() {
                let (rr, cc) = (r as isize + dr, c as isize + dc);
                if rr < 0 || cc < 0 {
                    continue;
                }
                let b = (rr as usize, cc as usize);
                if e.planner().move_cost(&unit, (r, c), b).is_finite() {
                    nb[d] = (b.0 * m.cols() + b.1) as u32;
                }
            }
            nb
        })
        .collect()
}

/// Rows and columns of the cells within `k` moves of cell `(r, c)` (a box: Chebyshev
/// distance, which contains the 4-connected diamond too), on a `rows × cols` map.
#[derive(Debug, Clone, Copy)]
struct Window {
    r0: usize,
    r1: usize,
    c0: usize,
    c1: usize,
}

fn window(rows: usize, cols: usize, (r, c): (usize, usize), k: usize) -> Window {
    Window {
        r0: r.saturating_sub(k),
        r1: (r + k + 1).min(rows),
        c0: c.saturating_sub(k),
        c1: (c + k + 1).min(cols),
    }
}

/// One backward layer: V_k from V_{k−1}, inside the window of cells within k moves of the
/// goal (outside it V_k = −∞: `out` must hold −∞ there already); returns the largest
/// relative change |V_k − V_{k−1}| / (1 + |V_k|) over the window (∞ if a cell became finite).
fn backward_layer(
    nb: &[[u32; 8]],
    cost: &[f64],
    goal: usize,
    cols: usize,
    win: Window,
    prev: &[f64],
    out: &mut [f64],
) -> f64 {
    let cell = |x: usize| -> f64 {
        if x == goal {
            return 0.0;
        }
        let mut q = [f64::NEG_INFINITY; 8];
        let mut m = f64::NEG_INFINITY;
        for (d, &y) in nb[x].iter().enumerate() {
            if y != NONE {
                let v = prev[y as usize];
                if v > f64::NEG_INFINITY {
                    q[d] = v - DIRS[d].2 * 0.5 * (cost[x] + cost[y as usize]);
                    m = m.max(q[d]);
                }
            }
        }
        logsumexp_with_max(&q, m)
    };
    let row = |r: usize, line: &mut [f64]| -> f64 {
        let mut change: f64 = 0.0;
        for c in win.c0..win.c1 {
            let x = r * cols + c;
            let v = cell(x);
            let old = prev[x];
            change = change.max(relative_change(v, old));
            line[c] = v;
        }
        change
    };
    let lines = &mut out[win.r0 * cols..win.r1 * cols];
    if (win.r1 - win.r0) * (win.c1 - win.c0) >= PARALLEL_CELLS {
        lines
            .par_chunks_mut(cols)
            .enumerate()
            .map(|(i, line)| row(win.r0 + i, line))
            .reduce(|| 0.0, f64::max)
    } else {
        lines
            .chunks_mut(cols)
            .enumerate()
            .map(|(i, line)| row(win.r0 + i, line))
            .fold(0.0, f64::max)
    }
}

/// Soft planning on one example's map with cell costs `cost` (+∞ blocked), horizon `h`.
///
/// Work is confined to where it matters: layer k of the backward pass only to the cells
/// within k moves of the goal, step t of the forward pass only to those within t moves of
/// the start, and once a layer equals the previous one (the partition function has
/// converged, |ΔV| ≤ 1e-14·(1 + |V|) everywhere) the remaining layers are that layer.
pub(super) fn soft_plan_with(
    e: &GridExample,
    nb: &[[u32; 8]],
    cost: &[f64],
    h: usize,
    memory_budget: usize,
) -> Result<GridSoftPlan, String> {
    let n = cost.len();
    let (rows, cols) = (e.map().rows(), e.map().cols());
    let (s, g) = (e.start(), e.goal());
    let (start, goal) = (s.0 * cols + s.1, g.0 * cols + g.1);
    // V_k from V_{k−1} inside the window of cells within k moves of the goal
    let layer = |k: usize, prev: &[f64]| -> (Vec<f64>, f64) {
        let mut next = prev.to_vec();
        let win = window(rows, cols, g, k);
        let change = backward_layer(nb, cost, goal, cols, win, prev, &mut next);
        (next, change)
    };
    let mut next = vec![0.0; n]; // zero between steps
    let mut weights = vec![0.0; n];
    let step = |vk: &[f64], vkm: &[f64], t: usize, rho: &mut Vec<f64>| {
        // mass at step t lies within t moves of the start
        let win = window(rows, cols, s, t);
        for r in win.r0..win.r1 {
            for x in r * cols + win.c0..r * cols + win.c1 {
                let mass = rho[x];
                if mass <= NEGLIGIBLE_MASS || x == goal {
                    continue;
                }
                for (d, &y) in nb[x].iter().enumerate() {
                    if y == NONE {
                        continue;
                    }
                    let y = y as usize;
                    let len = DIRS[d].2;
                    let p = (vkm[y] - len * 0.5 * (cost[x] + cost[y]) - vk[x]).exp();
                    if p > 0.0 {
                        let f = mass * p;
                        next[y] += f;
                        weights[x] += 0.5 * len * f;
                        weights[y] += 0.5 * len * f;
                    }
                }
            }
        }
        next[goal] = 0.0; // absorbed
        for r in win.r0..win.r1 {
            rho[r * cols + win.c0..r * cols + win.c1].fill(0.0);
        }
        std::mem::swap(rho, &mut next);
    };
    let log_partition = layered(n, (start, goal), h, memory_budget, layer, step)?;
    Ok(GridSoftPlan {
        log_partition,
        cell_weights: weights,
    })
}

/// An example prepared for soft planning.
struct Prepared<'a> {
    example: &'a GridExample,
    neighbours: Vec<[u32; 8]>,
    horizon: usize,
    /// Cost-form expert features ψ(ξ) = −(reward-form counts).
    expert: Vec<f64>,
}

fn prepare<'a>(
    examples: &'a [GridExample],
    horizon: GridHorizon,
) -> Result<Vec<Prepared<'a>>, LearnError> {
    examples
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let moves = e.path().len() - 1;
            let goal = e.goal();
            if let Some(k) = e.path()[..moves].iter().position(|&c| c == goal) {
                return Err(LearnError::Example {
                    example: i,
                    message: format!(
                        "the path visits its goal at cell index {k} before its end; MaxEnt's paths end at their first arrival at the goal"
                    ),
                });
            }
            let h = horizon.steps(moves, i, "the expert path", "moves")?;
            Ok(Prepared {
                example: e,
                neighbours: neighbour_table(e),
                horizon: h,
                expert: e.expert_feature_counts().iter().map(|v| -v).collect(),
            })
        })
        .collect()
}

/// Soft planning for one example at θ (public for tests and diagnostics).
pub fn soft_plan(
    e: &GridExample,
    theta: &[f64],
    horizon: usize,
) -> Result<GridSoftPlan, LearnError> {
    soft_plan_budget(e, theta, horizon, usize::MAX)
}

/// Like [`soft_plan`] but keeping at most `memory_budget` bytes of soft values.
pub fn soft_plan_budget(
    e: &GridExample,
    theta: &[f64],
    horizon: usize,
    memory_budget: usize,
) -> Result<GridSoftPlan, LearnError> {
    let nb = neighbour_table(e);
    let cost = e.map().cost_map(theta);
    check_costs(&cost, 0)?;
    soft_plan_with(e, &nb, &cost, horizon, memory_budget).map_err(|message| LearnError::Example {
        example: 0,
        message,
    })
}

pub(super) fn check_costs(cost: &[f64], example: usize) -> Result<(), LearnError> {
    if let Some(x) = cost.iter().position(|c| c.is_nan() || *c <= 0.0) {
        return Err(LearnError::Example {
            example,
            message: format!(
                "cell {x} has cost {}: MaxEnt on grids needs positive costs",
                cost[x]
            ),
        });
    }
    Ok(())
}

/// Expected cost-form features Σ_x h(x)(1, φ(x)).
pub(super) fn expected_features(e: &GridExample, h: &[f64]) -> Vec<f64> {
    let m = &e.map();
    let mut out = vec![0.0; m.dim() + 1];
    for (x, &w) in h.iter().enumerate() {
        if w != 0.0 {
            out[0] += w;
            for (o, f) in out[1..].iter_mut().zip(m.cell(x)) {
                *o += w * *f as f64;
            }
        }
    }
    out
}

/// (NLL, expected cost-form features, β) of one example.
type PerExample = (f64, Vec<f64>, f64);

/// J(θ) and ∇J(θ).
fn objective(
    prepared: &[Prepared],
    theta: &[f64],
    lambda: f64,
    budget: usize,
) -> Result<(f64, Vec<f64>), LearnError> {
    let per: Vec<Result<PerExample, LearnError>> = prepared
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let cost = p.example.map().cost_map(theta);
            check_costs(&cost, i)?;
            let plan = soft_plan_with(p.example, &p.neighbours, &cost, p.horizon, budget).map_err(
                |message| LearnError::Example {
                    example: i,
                    message,
                },
            )?;
            let nll = dot(theta, &p.expert) + plan.log_partition;
            Ok((
                nll,
                expected_features(p.example, &plan.cell_weights),
                p.example.weight(),
            ))
        })
        .collect();
    combine(
        theta,
        lambda,
        per.into_iter()
            .zip(prepared)
            .map(|(r, p)| r.map(|v| (v, &p.expert[..]))),
    )
}

/// The NLL objective and its gradient at θ (cost form; public for tests).
pub fn objective_at(
    examples: &[GridExample],
    theta: &[f64],
    lambda: f64,
    horizon: GridHorizon,
) -> Result<(f64, Vec<f64>), LearnError> {
    objective(&prepare(examples, horizon)?, theta, lambda, usize::MAX)
}

impl GridMaxEntParams {
    /// Minimises J over `bounds` (normally the positivity box with margin ε) from the point of
    /// the box nearest to (1, 0, …, 0).
    pub fn fit(
        &self,
        examples: &[GridExample],
        bounds: &Bounds,
    ) -> Result<GridMaxEntFit, LearnError> {
        self.fit_observed(examples, bounds, &mut super::Silent)
    }

    /// [`GridMaxEntParams::fit`], reporting every projected L-BFGS iteration to `observer`
    /// (which may stop it; the fit then returns the latest iterate).
    pub fn fit_observed(
        &self,
        examples: &[GridExample],
        bounds: &Bounds,
        observer: &mut dyn super::Observer,
    ) -> Result<GridMaxEntFit, LearnError> {
        let dim = examples.first().map(|e| e.dim());
        self.fit_prepared(
            dim,
            examples.len(),
            bounds,
            || prepare(examples, self.horizon),
            |prepared, theta| objective(prepared, theta, self.lambda, self.memory_budget),
            observer,
        )
    }

    /// What both goal-conditioned MaxEnts do around their own soft planning: the checks
    /// (examples of `dim` weights, λ, horizon, box), `prepare` once, then projected L-BFGS on
    /// `objective(prepared, θ)` → (J, ∇J).
    pub(super) fn fit_prepared<P>(
        &self,
        dim: Option<usize>,
        n_examples: usize,
        bounds: &Bounds,
        prepare: impl FnOnce() -> Result<P, LearnError>,
        objective: impl Fn(&P, &[f64]) -> Result<(f64, Vec<f64>), LearnError>,
        observer: &mut dyn super::Observer,
    ) -> Result<SoftPathFit, LearnError> {
        let Some(dim) = dim else {
            return Err(LearnError::NoExamples);
        };
        let factor = match self.horizon {
            GridHorizon::Factor(f) => Some(f),
            GridHorizon::Steps(_) => None,
        };
        check_params(self.lambda, factor, bounds, dim)?;
        let prepared = prepare()?;
        let stopping = Stopping {
            iterations: self.iterations,
            gradient_tolerance: self.gradient_tolerance,
            relative_tolerance: self.relative_tolerance,
        };
        minimise_in_box(
            &stopping,
            bounds,
            n_examples,
            |theta| objective(&prepared, theta),
            observer,
        )
    }
}

/// Cost-form features of a path: ψ = Σ_moves len·(1, (φ(x)+φ(x'))/2) (for tests).
pub fn path_features(e: &GridExample, path: &[(usize, usize)]) -> Vec<f64> {
    e.reward_features(path).iter().map(|v| -v).collect()
}
