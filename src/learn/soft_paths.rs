//! What goal-conditioned MaxEnt on grids ([`super::maxent_grid`]) and on graphs
//! ([`super::maxent_graph`]) share: the layered soft-value recursion with its memory
//! checkpoints, and projected L-BFGS over the positive-cost box.
//!
//! Both model P(ξ) ∝ exp(−cost_θ(ξ)) over the paths from a start to the first arrival at a
//! goal within H moves; `V_0` is 0 at the goal and −∞ elsewhere, `V_k` (k moves left) is a
//! log-sum-exp over the moves out of each node of `−cost(move) + V_{k−1}(head)`, and
//! `log Z = V_H(start)`. The forward pass from the start uses the policy with k moves left,
//! `π_k(y|x) = exp(−cost(x→y) + V_{k−1}(y) − V_k(x))`.

use super::{dot, Bounds, LearnError};

/// Probability mass below which a node is not propagated by the forward pass (the start has
/// mass 1; what is dropped changes expected feature counts by ≲ 1e-18 · nodes · H).
pub(super) const NEGLIGIBLE_MASS: f64 = 1e-18;

/// Soft values stop changing (to this relative precision, a few ulps) once the partition
/// function has converged; later layers are then taken equal to the last one computed.
///
/// Why this is safe: if Z_k(y) ≤ (1 + δ) Z_{k−1}(y) at every node, the mass of the paths of
/// exactly k moves is m_k(y) ≤ δ Z_k(y), and since a path of k + j moves is j moves followed
/// by a path of k moves, m_{k+j}(x) ≤ δ Σ_y A^j(x, y) Z_k(y) ≤ δ Z_{k+j}(x): every later
/// layer grows by a factor ≤ 1 + δ too. Stopping at k therefore changes log Z_H by at most
/// (H − k)·δ (1e-9 for a horizon of 10⁵ moves), whether or not the partition function over
/// unbounded paths converges.
pub(super) const STATIONARY: f64 = 1e-14;

/// The relative change of one soft value between layers (∞ when it became finite).
#[inline]
pub(super) fn relative_change(new: f64, old: f64) -> f64 {
    if new == old {
        0.0
    } else if old == f64::NEG_INFINITY {
        f64::INFINITY
    } else {
        (new - old).abs() / (1.0 + new.abs())
    }
}

/// log Σ exp over the finite entries of `q` with its largest entry `m` (−∞ when none):
/// terms below e^-40 of the largest cannot change the f64 sum of a few terms and are not
/// exponentiated.
#[inline]
pub(super) fn logsumexp_with_max(q: &[f64], m: f64) -> f64 {
    if m == f64::NEG_INFINITY {
        return m;
    }
    let mut sum = 0.0;
    for &v in q {
        if v - m > -40.0 {
            sum += (v - m).exp();
        }
    }
    m + sum.ln()
}

/// The layered soft-value recursion over `n` nodes with horizon `h`: the backward pass by
/// `layer(k, V_{k−1}) → (V_k, largest relative change)` until the horizon or a stationary
/// layer, then the forward pass by `step(V_k, V_{k−1}, t, ρ)` (step t has k = h − t moves
/// left; it moves the mass ρ one step and accumulates what it needs). Returns log Z.
///
/// Memory: the H+1 layers are kept when they fit `memory_budget` bytes, otherwise only every
/// ⌈√(H+1)⌉-th layer is kept and the others are recomputed segment by segment during the
/// forward pass (√H layers in memory, one extra backward pass).
pub(super) fn layered<L, S>(
    n: usize,
    (start, goal): (usize, usize),
    h: usize,
    memory_budget: usize,
    layer: L,
    mut step: S,
) -> Result<f64, String>
where
    L: Fn(usize, &[f64]) -> (Vec<f64>, f64),
    S: FnMut(&[f64], &[f64], usize, &mut Vec<f64>),
{
    let mut base = vec![f64::NEG_INFINITY; n];
    base[goal] = 0.0;
    let layers = h + 1;
    let seg = if layers.saturating_mul(n).saturating_mul(8) <= memory_budget {
        layers
    } else {
        ((layers as f64).sqrt().ceil() as usize).max(1)
    };
    let mut checkpoints: Vec<Vec<f64>> = vec![base.clone()];
    // the layers since the last checkpoint, V_{top_start}..V_k (V_0 is the first checkpoint)
    let mut top: Vec<Vec<f64>> = vec![base];
    let mut top_start = 0;
    let mut k_last = h;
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
    let vh = top.last().unwrap().clone();
    let log_partition = vh[start];
    if log_partition == f64::NEG_INFINITY {
        return Err(format!(
            "the goal cannot be reached from the start within the horizon of {h} moves"
        ));
    }
    if !log_partition.is_finite() {
        return Err("soft values are not finite".into());
    }
    let mut rho = vec![0.0; n];
    rho[start] = 1.0;
    let mut t = 0usize;
    // the stationary part (k > K), then K..1 segment by segment from the top
    while h - t > k_last {
        step(&vh, &vh, t, &mut rho);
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
    Ok(log_partition)
}

/// The outcome of a goal-conditioned MaxEnt fit (θ = (bias, w)).
#[derive(Debug, Clone, PartialEq)]
pub struct SoftPathFit {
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

/// Checks what both goal-conditioned MaxEnt learners require of their parameters and box:
/// λ ≥ 0, a horizon factor ≥ 1, a box of `d` coordinates that keeps costs positive.
pub(super) fn check_params(
    lambda: f64,
    factor: Option<f64>,
    bounds: &Bounds,
    d: usize,
) -> Result<(), LearnError> {
    let bad = |message: String| LearnError::Param {
        name: "maxent",
        message,
    };
    if !(lambda.is_finite() && lambda >= 0.0) {
        return Err(bad(format!("lambda {lambda} must be ≥ 0")));
    }
    if let Some(f) = factor {
        if !(f.is_finite() && f >= 1.0) {
            return Err(bad(format!("horizon factor {f} must be ≥ 1")));
        }
    }
    bounds.validate()?;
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
    Ok(())
}

fn projected_gradient_norm(bounds: &Bounds, theta: &[f64], g: &[f64]) -> f64 {
    let mut p: Vec<f64> = theta.iter().zip(g).map(|(t, gi)| t - gi).collect();
    bounds.project(&mut p);
    p.iter()
        .zip(theta)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// When projected L-BFGS stops.
pub(super) struct Stopping {
    pub iterations: usize,
    pub gradient_tolerance: f64,
    pub relative_tolerance: f64,
}

/// Minimises a smooth J over `bounds` by projected L-BFGS from the point of the box nearest
/// to (1, 0, …, 0): coordinates on a bound whose gradient points outside are held fixed, the
/// L-BFGS direction (memory 10) is computed on the others, and an Armijo backtracking search
/// runs along the projected path P(θ + α d). It stops when the projected gradient
/// ‖P(θ − ∇J) − θ‖∞ falls below the gradient tolerance, when an iteration lowers J by less
/// than the relative tolerance·|J|, or when `observer` says so. `objective(θ)` gives
/// (J, ∇J); `calls_per_evaluation` is the number of soft plans one evaluation makes.
pub(super) fn minimise_in_box(
    stopping: &Stopping,
    bounds: &Bounds,
    calls_per_evaluation: usize,
    objective: impl Fn(&[f64]) -> Result<(f64, Vec<f64>), LearnError>,
    observer: &mut dyn super::Observer,
) -> Result<SoftPathFit, LearnError> {
    use super::{Control, IterationRecord};
    let d = bounds.dim();
    let mut theta = vec![0.0; d];
    theta[0] = 1.0;
    bounds.project(&mut theta);
    let (mut f, mut g) = objective(&theta)?;
    let mut history = vec![f];
    let mut s_hist: Vec<Vec<f64>> = Vec::new();
    let mut y_hist: Vec<Vec<f64>> = Vec::new();
    let mut it = 0;
    let done = |theta: &[f64], g: &[f64]| {
        projected_gradient_norm(bounds, theta, g) <= stopping.gradient_tolerance
    };
    while it < stopping.iterations && !done(&theta, &g) {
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
                let (fv, gv) = objective(&nt)?;
                if fv.is_finite() && fv <= f + 1e-4 * decrease {
                    break (nt, fv, gv);
                }
            }
            step *= 0.5;
            if step < 1e-12 {
                return Ok(SoftPathFit {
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
        if rel <= stopping.relative_tolerance {
            break;
        }
        let calls = (calls_per_evaluation * history.len()) as u64;
        if observer.observe(&IterationRecord::plain(it, f, f, calls, &theta)) == Control::Stop {
            break;
        }
    }
    Ok(SoftPathFit {
        projected_gradient: projected_gradient_norm(bounds, &theta, &g),
        weights: theta,
        objective: f,
        iterations: it,
        history,
    })
}

/// Combines per-example (NLL, expected cost-form features, β) with the expert features ψ
/// into J(θ) = λ/2‖θ‖² + (1/n) Σ β NLL and ∇J = λθ + (1/n) Σ β (ψ − E[ψ]).
pub(super) fn combine<'a>(
    theta: &[f64],
    lambda: f64,
    per: impl ExactSizeIterator<Item = Result<((f64, Vec<f64>, f64), &'a [f64]), LearnError>>,
) -> Result<(f64, Vec<f64>), LearnError> {
    let n = per.len() as f64;
    let mut j = 0.5 * lambda * dot(theta, theta);
    let mut g: Vec<f64> = theta.iter().map(|t| lambda * t).collect();
    for r in per {
        let ((nll, expected, beta), expert) = r?;
        let s = beta / n;
        j += s * nll;
        for ((gj, a), b) in g.iter_mut().zip(expert).zip(&expected) {
            *gj += s * (a - b);
        }
    }
    Ok((j, g))
}
