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
#[derive(Debug, Clone, PartialEq)]
pub struct GridMaxEntFit {
    /// The learned cost weights θ (bias first).
    pub weights: Vec<f64>,
    /// J(θ): mean negative log-likelihood of the expert paths plus λ/2‖θ‖².
    pub objective: f64,
    /// ‖P(θ − ∇J) − θ‖∞ at the result.
    pub projected_gradient: f64,
    /// Iterations run.
    pub iterations: usize,
    /// J per iteration (the start first).
    pub history: Vec<f64>,
}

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
fn neighbour_table(e: &GridExample) -> Vec<[u32; 8]> {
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
        if m == f64::NEG_INFINITY {
            return m;
        }
        // terms below e^-40 of the largest cannot change the f64 sum (7 of them add less
        // than half an ulp of 1), so they are not exponentiated
        let mut sum = 0.0;
        for &v in &q {
            if v - m > -40.0 {
                sum += (v - m).exp();
            }
        }
        m + sum.ln()
    };
    let row = |r: usize, line: &mut [f64]| -> f64 {
        let mut change: f64 = 0.0;
        for c in win.c0..win.c1 {
            let x = r * cols + c;
            let v = cell(x);
            let old = prev[x];
            change = change.max(if v == old {
                0.0
            } else if old == f64::NEG_INFINITY {
                f64::INFINITY
            } else {
                (v - old).abs() / (1.0 + v.abs())
            });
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

/// Probability mass below which a cell is not propagated by the forward pass (the start has
/// mass 1; what is dropped changes expected feature counts by ≲ 1e-18 · cells · H).
const NEGLIGIBLE_MASS: f64 = 1e-18;

/// Soft values stop changing (to this relative precision, a few ulps) once the partition
/// function has converged; later layers are then taken equal to the last one computed.
///
/// Why this is safe: if Z_k(y) ≤ (1 + δ) Z_{k−1}(y) at every cell, the mass of the paths of
/// exactly k moves is m_k(y) ≤ δ Z_k(y), and since a path of k + j moves is j moves followed
/// by a path of k moves, m_{k+j}(x) ≤ δ Σ_y A^j(x, y) Z_k(y) ≤ δ Z_{k+j}(x): every later
/// layer grows by a factor ≤ 1 + δ too. Stopping at k therefore changes log Z_H by at most
/// (H − k)·δ (1e-9 for a horizon of 10⁵ moves), whether or not the partition function over
/// unbounded paths converges.
const STATIONARY: f64 = 1e-14;

/// Soft planning on one example's map with cell costs `cost` (+∞ blocked), horizon `h`.
///
/// Work is confined to where it matters: layer k of the backward pass only to the cells
/// within k moves of the goal, step t of the forward pass only to those within t moves of
/// the start, and once a layer equals the previous one (the partition function has
/// converged, |ΔV| ≤ 1e-14·(1 + |V|) everywhere) the remaining layers are that layer.
fn soft_plan_with(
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
    let mut base = vec![f64::NEG_INFINITY; n];
    base[goal] = 0.0;
    // backward, until the horizon or a stationary layer; `computed` layers exist: V_0..V_K
    let layers = h + 1;
    let seg = if layers.saturating_mul(n).saturating_mul(8) <= memory_budget {
        layers
    } else {
        ((layers as f64).sqrt().ceil() as usize).max(1)
    };
    let mut checkpoints: Vec<Vec<f64>> = vec![base.clone()];
    // the layers since the last checkpoint, V_{top_start}..V_k (V_0 is the first checkpoint)
    let mut top: Vec<Vec<f64>> = vec![base.clone()];
    let mut top_start = 0;
    let mut k_last = h;
    // V_k from V_{k−1}, and the largest relative change
    let layer = |k: usize, prev: &Vec<f64>| -> (Vec<f64>, f64) {
        let mut next = prev.clone();
        let win = window(rows, cols, g, k);
        let change = backward_layer(nb, cost, goal, cols, win, prev, &mut next);
        (next, change)
    };
    for k in 1..=h {
        let (next, change) = layer(k, top.last().unwrap());
        let stationary = change <= STATIONARY;
        if k % seg == 0 {
            checkpoints.push(next.clone());
            top.clear();
            top_start = k;
        }
        top.push(next);
        if stationary {
            k_last = k;
            break;
        }
    }
    let vh = top.last().unwrap();
    let log_partition = vh[start];
    if log_partition == f64::NEG_INFINITY {
        return Err(format!(
            "the goal cannot be reached from the start within the horizon of {h} moves"
        ));
    }
    if !log_partition.is_finite() {
        return Err("soft values are not finite".into());
    }
    // forward from the start: step t (k = h − t moves left) uses V_k and V_{k−1}, where
    // V_k = V_{K} for k ≥ K
    let mut rho = vec![0.0; n];
    rho[start] = 1.0;
    let mut next = vec![0.0; n]; // zero between steps
    let mut weights = vec![0.0; n];
    let mut t = 0usize;
    let mut step = |vk: &[f64], vkm: &[f64], t: usize, rho: &mut Vec<f64>| {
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
    // the stationary part (k > K), then K..1 segment by segment from the top
    while h - t > k_last {
        step(vh, vh, t, &mut rho);
        t += 1;
    }
    let (mut lo, mut hi) = (top_start, k_last);
    let mut buf = top;
    loop {
        for k in (lo + 1..=hi).rev() {
            step(&buf[k - lo], &buf[k - 1 - lo], t, &mut rho);
            t += 1;
        }
        if lo == 0 {
            break;
        }
        // recompute the segment below from its checkpoint
        hi = lo;
        lo -= seg;
        let mut seg_layers = vec![checkpoints[lo / seg].clone()];
        for k in lo + 1..=hi {
            let (next, _) = layer(k, seg_layers.last().unwrap());
            seg_layers.push(next);
        }
        buf = seg_layers;
    }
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
            let h = match horizon {
                GridHorizon::Factor(f) => (f * moves as f64).ceil() as usize,
                GridHorizon::Steps(s) => s,
            };
            if h < moves {
                return Err(LearnError::Example {
                    example: i,
                    message: format!(
                        "the expert path takes {moves} moves, more than the horizon of {h}"
                    ),
                });
            }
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

fn check_costs(cost: &[f64], example: usize) -> Result<(), LearnError> {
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
fn expected_features(e: &GridExample, h: &[f64]) -> Vec<f64> {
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
    let n = prepared.len() as f64;
    let mut j = 0.5 * lambda * dot(theta, theta);
    let mut g: Vec<f64> = theta.iter().map(|t| lambda * t).collect();
    for (p, r) in prepared.iter().zip(per) {
        let (nll, expected, beta) = r?;
        let s = beta / n;
        j += s * nll;
        for ((gj, a), b) in g.iter_mut().zip(&p.expert).zip(&expected) {
            *gj += s * (a - b);
        }
    }
    Ok((j, g))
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

fn projected_gradient_norm(bounds: &Bounds, theta: &[f64], g: &[f64]) -> f64 {
    let mut p: Vec<f64> = theta.iter().zip(g).map(|(t, gi)| t - gi).collect();
    bounds.project(&mut p);
    p.iter()
        .zip(theta)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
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
        use super::{Control, IterationRecord};
        if examples.is_empty() {
            return Err(LearnError::NoExamples);
        }
        let bad = |message: String| LearnError::Param {
            name: "maxent",
            message,
        };
        if !(self.lambda.is_finite() && self.lambda >= 0.0) {
            return Err(bad(format!("lambda {} must be ≥ 0", self.lambda)));
        }
        if let GridHorizon::Factor(f) = self.horizon {
            if !(f.is_finite() && f >= 1.0) {
                return Err(bad(format!("horizon factor {f} must be ≥ 1")));
            }
        }
        bounds.validate()?;
        let d = examples[0].dim();
        if bounds.dim() != d {
            return Err(bad(format!(
                "bounds have {} coordinates, the examples {d}",
                bounds.dim()
            )));
        }
        if bounds.lower[0] <= 0.0 || bounds.lower[1..].iter().any(|l| *l < 0.0) {
            return Err(bad(
                "the box must keep costs positive (bias > 0, weights ≥ 0)".into(),
            ));
        }
        let prepared = prepare(examples, self.horizon)?;
        let budget = self.memory_budget;
        let mut theta = vec![0.0; d];
        theta[0] = 1.0;
        bounds.project(&mut theta);
        let (mut f, mut g) = objective(&prepared, &theta, self.lambda, budget)?;
        let mut history = vec![f];
        let mut s_hist: Vec<Vec<f64>> = Vec::new();
        let mut y_hist: Vec<Vec<f64>> = Vec::new();
        let mut it = 0;
        let done = |theta: &[f64], g: &[f64]| {
            projected_gradient_norm(bounds, theta, g) <= self.gradient_tolerance
        };
        while it < self.iterations && !done(&theta, &g) {
            it += 1;
            // free coordinates: off their bound, or on it with the gradient pointing inside
            let free: Vec<bool> = (0..d)
                .map(|j| {
                    let at_lo = theta[j] <= bounds.lower[j] && g[j] > 0.0;
                    let at_hi = theta[j] >= bounds.upper[j] && g[j] < 0.0;
                    !(at_lo || at_hi)
                })
                .collect();
            let mask = |v: &[f64]| -> Vec<f64> {
                v.iter()
                    .zip(&free)
                    .map(|(x, &f)| if f { *x } else { 0.0 })
                    .collect()
            };
            // L-BFGS on the free coordinates
            let mut dir = super::lbfgs::direction(&g, &s_hist, &y_hist, Some(&free));
            if s_hist.is_empty() || dot(&dir, &g) >= 0.0 {
                // first step, or not a descent direction: steepest descent, unit length
                let gm = mask(&g);
                let n = dot(&gm, &gm).sqrt().max(1e-300);
                dir = gm.iter().map(|v| -v / n).collect();
                s_hist.clear();
                y_hist.clear();
            }
            // backtracking (Armijo) along the projected path θ(α) = P(θ + α d)
            let mut step = 1.0;
            let (nt, nf, ng) = loop {
                let mut nt: Vec<f64> = theta
                    .iter()
                    .zip(&dir)
                    .map(|(t, di)| t + step * di)
                    .collect();
                bounds.project(&mut nt);
                let moved: Vec<f64> = nt.iter().zip(&theta).map(|(a, b)| a - b).collect();
                let decrease = dot(&g, &moved);
                if decrease < 0.0 {
                    let (fv, gv) = objective(&prepared, &nt, self.lambda, budget)?;
                    if fv.is_finite() && fv <= f + 1e-4 * decrease {
                        break (nt, fv, gv);
                    }
                }
                step *= 0.5;
                if step < 1e-12 {
                    return Ok(GridMaxEntFit {
                        projected_gradient: projected_gradient_norm(bounds, &theta, &g),
                        weights: theta,
                        objective: f,
                        iterations: it,
                        history,
                    });
                }
            };
            let sv: Vec<f64> = nt.iter().zip(&theta).map(|(a, b)| a - b).collect();
            let yv: Vec<f64> = ng.iter().zip(&g).map(|(a, b)| a - b).collect();
            if dot(&sv, &yv) > 1e-12 * dot(&sv, &sv).sqrt() * dot(&yv, &yv).sqrt() {
                s_hist.push(sv);
                y_hist.push(yv);
                if s_hist.len() > 10 {
                    s_hist.remove(0);
                    y_hist.remove(0);
                }
            }
            let rel = (f - nf) / f.abs().max(1e-300);
            theta = nt;
            f = nf;
            g = ng;
            history.push(f);
            if rel <= self.relative_tolerance {
                break;
            }
            let calls = (examples.len() * history.len()) as u64;
            if observer.observe(&IterationRecord::plain(it, f, f, calls, &theta)) == Control::Stop {
                break;
            }
        }
        Ok(GridMaxEntFit {
            projected_gradient: projected_gradient_norm(bounds, &theta, &g),
            weights: theta,
            objective: f,
            iterations: it,
            history,
        })
    }
}

/// Cost-form features of a path: ψ = Σ_moves len·(1, (φ(x)+φ(x'))/2) (for tests).
pub fn path_features(e: &GridExample, path: &[(usize, usize)]) -> Vec<f64> {
    e.reward_features(path).iter().map(|v| -v).collect()
}
