//! Maximum entropy IRL on grid maps (Ziebart, Maas, Bagnell & Dey 2008): a distribution over
//! the paths from an example's start to its goal,
//!
//! ```text
//! P(ξ) = exp(−cost_θ(ξ)) / Z,   cost_θ(ξ) = Σ_moves len · (c(x) + c(x'))/2,   c = θ·(1, φ)
//! ```
//!
//! over the paths that reach the goal (first arrival; the goal absorbs) within H moves. The
//! cost model and the move rules are exactly those of the grid planners (DESIGN §2), so a
//! learned model plans with `mmp plan` and is scored with `mmp eval` like any other.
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
//! plannable by Dijkstra/A*. The box-constrained problem is solved by the spectral projected
//! gradient method (Birgin, Martínez & Raydan 2000: Barzilai–Borwein steps, non-monotone
//! Armijo line search along the projection arc); it stops when the projected gradient
//! ‖P(θ − ∇J) − θ‖∞ falls below `gradient_tolerance`.
//!
//! Cost per evaluation and example: O(H · cells · neighbours) exp/log operations (soft values
//! in parallel over cells on large maps, examples in parallel).
#![allow(clippy::needless_range_loop)] // cell-indexed recursions read clearer with indices

use super::{dot, Bounds, GridExample, LearnError, MarginExample};
use crate::plan::grid::move_length;
use rayon::prelude::*;

const NONE: u32 = u32::MAX;
const SQRT2: f64 = std::f64::consts::SQRT_2;
/// Directions in the neighbour table (straight first), as the grid planner orders them.
const DIRS: [(isize, isize, f64); 8] = [
    (-1, 0, 1.0),
    (1, 0, 1.0),
    (0, -1, 1.0),
    (0, 1, 1.0),
    (-1, -1, SQRT2),
    (-1, 1, SQRT2),
    (1, -1, SQRT2),
    (1, 1, SQRT2),
];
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
    pub lambda: f64,
    /// Spectral projected gradient iterations.
    pub iterations: usize,
    pub horizon: GridHorizon,
    /// Stop when the projected gradient's sup-norm falls below this.
    pub gradient_tolerance: f64,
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
            memory_budget: 256 << 20,
        }
    }
}

/// The outcome of a grid MaxEnt fit (θ = (bias, w)).
#[derive(Debug, Clone, PartialEq)]
pub struct GridMaxEntFit {
    pub weights: Vec<f64>,
    /// J(θ): mean negative log-likelihood of the expert paths plus λ/2‖θ‖².
    pub objective: f64,
    /// ‖P(θ − ∇J) − θ‖∞ at the result.
    pub projected_gradient: f64,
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
    let m = &e.map;
    let unit: Vec<f64> = (0..m.rows * m.cols)
        .map(|x| if m.is_blocked(x) { f64::INFINITY } else { 1.0 })
        .collect();
    (0..m.rows * m.cols)
        .map(|x| {
            let (r, c) = (x / m.cols, x % m.cols);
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
                if e.planner.move_cost(&unit, (r, c), b).is_finite() {
                    nb[d] = (b.0 * m.cols + b.1) as u32;
                }
            }
            nb
        })
        .collect()
}

/// One backward layer: V_k from V_{k−1}.
fn backward_layer(nb: &[[u32; 8]], cost: &[f64], goal: usize, prev: &[f64], out: &mut [f64]) {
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
        m + q.iter().map(|v| (v - m).exp()).sum::<f64>().ln()
    };
    if out.len() >= PARALLEL_CELLS {
        out.par_chunks_mut(4096).enumerate().for_each(|(k, ch)| {
            for (i, o) in ch.iter_mut().enumerate() {
                *o = cell(k * 4096 + i);
            }
        });
    } else {
        for (x, o) in out.iter_mut().enumerate() {
            *o = cell(x);
        }
    }
}

/// Soft planning on one example's map with cell costs `cost` (+∞ blocked), horizon `h`.
fn soft_plan_with(
    e: &GridExample,
    nb: &[[u32; 8]],
    cost: &[f64],
    h: usize,
    memory_budget: usize,
) -> Result<GridSoftPlan, String> {
    let n = cost.len();
    let cols = e.map.cols;
    let (s, g) = (e.start(), e.goal());
    let (start, goal) = (s.0 * cols + s.1, g.0 * cols + g.1);
    let mut base = vec![f64::NEG_INFINITY; n];
    base[goal] = 0.0;
    // segment length: all layers when they fit, else ⌈√(H+1)⌉
    let layers = h + 1;
    let seg = if layers.saturating_mul(n).saturating_mul(8) <= memory_budget {
        layers
    } else {
        ((layers as f64).sqrt().ceil() as usize).max(1)
    };
    // backward: keep checkpoints V_{j·seg}, and the top segment in full
    let top_start = ((h / seg) * seg).min(h);
    let mut checkpoints: Vec<Vec<f64>> = vec![base.clone()];
    let mut top: Vec<Vec<f64>> = Vec::new();
    if top_start == 0 {
        top.push(base.clone());
    }
    let mut prev = base;
    for k in 1..=h {
        let mut next = vec![0.0; n];
        backward_layer(nb, cost, goal, &prev, &mut next);
        if k % seg == 0 && k < top_start {
            checkpoints.push(next.clone());
        }
        if k >= top_start {
            top.push(next.clone());
        }
        prev = next;
    }
    let log_partition = prev[start];
    if log_partition == f64::NEG_INFINITY {
        return Err(format!(
            "the goal cannot be reached from the start within the horizon of {h} moves"
        ));
    }
    if !log_partition.is_finite() {
        return Err("soft values are not finite".into());
    }
    // forward, segment by segment from the top: layers[k − lo] = V_k for k ∈ [lo, hi]
    let mut rho = vec![0.0; n];
    rho[start] = 1.0;
    let mut weights = vec![0.0; n];
    let mut hi = h;
    let mut layers_buf = top;
    let mut lo = top_start;
    loop {
        for k in (lo + 1..=hi).rev() {
            let (vk, vkm) = (&layers_buf[k - lo], &layers_buf[k - 1 - lo]);
            let mut next = vec![0.0; n];
            for x in 0..n {
                let mass = rho[x];
                if mass == 0.0 || x == goal {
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
            next[goal] = 0.0; // absorbed
            rho = next;
        }
        if lo == 0 {
            break;
        }
        // recompute the segment below from its checkpoint
        hi = lo;
        lo -= seg;
        let mut buf = vec![checkpoints[lo / seg].clone()];
        for _ in lo + 1..=hi {
            let mut next = vec![0.0; n];
            backward_layer(nb, cost, goal, buf.last().unwrap(), &mut next);
            buf.push(next);
        }
        layers_buf = buf;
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
            let moves = e.path.len() - 1;
            let goal = e.goal();
            if let Some(k) = e.path[..moves].iter().position(|&c| c == goal) {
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
    let nb = neighbour_table(e);
    let cost = e.map.cost_map(theta);
    check_costs(&cost, 0)?;
    soft_plan_with(e, &nb, &cost, horizon, usize::MAX).map_err(|message| LearnError::Example {
        example: 0,
        message,
    })
}

/// Like [`soft_plan`] but keeping at most `memory_budget` bytes of soft values.
pub fn soft_plan_budget(
    e: &GridExample,
    theta: &[f64],
    horizon: usize,
    memory_budget: usize,
) -> Result<GridSoftPlan, LearnError> {
    let nb = neighbour_table(e);
    let cost = e.map.cost_map(theta);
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
    let m = &e.map;
    let mut out = vec![0.0; m.dim + 1];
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
            let cost = p.example.map.cost_map(theta);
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
                p.example.weight,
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
        let mut recent = vec![f]; // non-monotone reference: max of the last M values
        const M: usize = 10;
        let (alpha_min, alpha_max) = (1e-10, 1e10);
        let mut alpha = 1.0 / g.iter().map(|v| v.abs()).fold(1e-12, f64::max);
        let mut it = 0;
        while it < self.iterations
            && projected_gradient_norm(bounds, &theta, &g) > self.gradient_tolerance
        {
            it += 1;
            // direction along the projection arc at the spectral step
            let mut trial: Vec<f64> = theta.iter().zip(&g).map(|(t, gi)| t - alpha * gi).collect();
            bounds.project(&mut trial);
            let dir: Vec<f64> = trial.iter().zip(&theta).map(|(a, b)| a - b).collect();
            let slope = dot(&g, &dir);
            let f_ref = recent.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let mut step = 1.0;
            let (nt, nf, ng) = loop {
                let nt: Vec<f64> = theta
                    .iter()
                    .zip(&dir)
                    .map(|(t, di)| t + step * di)
                    .collect();
                match objective(&prepared, &nt, self.lambda, budget) {
                    Ok((fv, gv)) if fv.is_finite() && fv <= f_ref + 1e-4 * step * slope => {
                        break (nt, fv, gv)
                    }
                    Ok(_) => {}
                    // a step whose costs leave the box's promise cannot happen (the box keeps
                    // costs positive); other failures (horizon) are real errors
                    Err(e) => return Err(e),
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
            let s: Vec<f64> = nt.iter().zip(&theta).map(|(a, b)| a - b).collect();
            let y: Vec<f64> = ng.iter().zip(&g).map(|(a, b)| a - b).collect();
            let sy = dot(&s, &y);
            alpha = if sy > 0.0 {
                (dot(&s, &s) / sy).clamp(alpha_min, alpha_max)
            } else {
                alpha_max.min(1e3 * alpha)
            };
            theta = nt;
            f = nf;
            g = ng;
            history.push(f);
            recent.push(f);
            if recent.len() > M {
                recent.remove(0);
            }
            if super::interrupt_requested() {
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
    let m = &e.map;
    let mut out = vec![0.0; m.dim + 1];
    for w in path.windows(2) {
        let len = move_length(w[0], w[1]);
        out[0] += len;
        let (a, b) = (
            m.cell(w[0].0 * m.cols + w[0].1),
            m.cell(w[1].0 * m.cols + w[1].1),
        );
        for j in 0..m.dim {
            out[j + 1] += len * 0.5 * (a[j] as f64 + b[j] as f64);
        }
    }
    out
}
