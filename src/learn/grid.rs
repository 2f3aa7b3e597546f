//! Grid examples (DESIGN §2): one expert path on a feature map; costs are
//! `c(x) = b + w·φ(x)` and the learners see rewards −cost.
//!
//! Weight layout: θ = (b, w_1, …, w_d), so `dim = d + 1`. The feature vector of a move
//! x → x' of length len is ψ = len · (1, (φ(x) + φ(x'))/2), and its reward-form feature row
//! is −ψ; loss-augmented planning is shortest-path planning on `c − ℓ·m`.

use super::{dot, Augmented, LearnError, MarginExample};
use crate::mdp::{Features, MdpError};
use crate::plan::grid::move_index;
use crate::plan::grid::move_length;
use crate::plan::{GridPlanner, GridSearch};
use std::cell::RefCell;
use std::sync::Arc;

/// Why a feature map cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GridMapError {
    #[error("map shape {rows}×{cols}×{dim} has an empty dimension")]
    /// A map with no rows, columns or features.
    Empty {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// Features per cell.
        dim: usize,
    },
    #[error("{found} feature values, expected {rows}×{cols}×{dim}")]
    /// The feature array's length is not rows × columns × features.
    FeatureCount {
        /// Values given.
        found: usize,
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// Features per cell.
        dim: usize,
    },
    #[error("feature {layer} at cell ({row}, {col}) is {value}: features must be finite and ≥ 0 so that learned costs stay positive")]
    /// A feature value that is not finite or is negative.
    Feature {
        /// The feature (layer).
        layer: usize,
        /// The cell's row.
        row: usize,
        /// The cell's column.
        col: usize,
        /// The value.
        value: f32,
    },
    #[error("blocked mask has {found} cells, expected {expected}")]
    /// The blocked mask has another number of cells than the map.
    Blocked {
        /// Cells in the mask.
        found: usize,
        /// Cells of the map.
        expected: usize,
    },
}

/// A feature map: H×W cells with d nonnegative layers, stored cell-major (`(r·W + c)·d + j`)
/// in one contiguous `f32` block, and an optional blocked mask.
#[derive(Debug, Clone, PartialEq)]
pub struct GridMap {
    rows: usize,
    cols: usize,
    dim: usize,
    features: crate::mem::F32Array,
    blocked: Option<Vec<bool>>,
}

impl GridMap {
    /// Validates the shape and that every feature is finite and ≥ 0 (positivity needs it).
    pub fn new(
        rows: usize,
        cols: usize,
        dim: usize,
        features: Vec<f32>,
        blocked: Option<Vec<bool>>,
    ) -> Result<Self, GridMapError> {
        Self::from_array(rows, cols, dim, features.into(), blocked)
    }

    /// [`GridMap::new`] on features owned or read in place from a mapped file
    /// ([`crate::mem::F32Array`]; `io::grid::read_map_in_place` makes one), checked alike.
    pub fn from_array(
        rows: usize,
        cols: usize,
        dim: usize,
        features: crate::mem::F32Array,
        blocked: Option<Vec<bool>>,
    ) -> Result<Self, GridMapError> {
        if rows == 0 || cols == 0 || dim == 0 {
            return Err(GridMapError::Empty { rows, cols, dim });
        }
        if features.len() != rows * cols * dim {
            return Err(GridMapError::FeatureCount {
                found: features.len(),
                rows,
                cols,
                dim,
            });
        }
        // each chunk tested without an early exit (vectorised), the culprit found after
        let bad = |v: &f32| !(v.is_finite() && *v >= 0.0);
        let chunk = features
            .chunks(4096)
            .position(|ch| ch.iter().fold(false, |any, v| any | bad(v)));
        if let Some(i) = chunk.and_then(|k| {
            features[k * 4096..]
                .iter()
                .position(bad)
                .map(|j| k * 4096 + j)
        }) {
            let (cell, layer) = (i / dim, i % dim);
            return Err(GridMapError::Feature {
                layer,
                row: cell / cols,
                col: cell % cols,
                value: features[i],
            });
        }
        if let Some(b) = &blocked {
            if b.len() != rows * cols {
                return Err(GridMapError::Blocked {
                    found: b.len(),
                    expected: rows * cols,
                });
            }
        }
        Ok(GridMap {
            rows,
            cols,
            dim,
            features,
            blocked,
        })
    }
    /// H, the number of rows.
    #[inline]
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// W, the number of columns.
    #[inline]
    pub fn cols(&self) -> usize {
        self.cols
    }
    /// d, the number of feature layers.
    #[inline]
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// H·W, the number of cells.
    #[inline]
    pub fn cells(&self) -> usize {
        self.rows * self.cols
    }
    /// All features, cell-major: `(r·W + c)·d + j`.
    #[inline]
    pub fn features(&self) -> &[f32] {
        &self.features
    }
    /// The blocked mask (H·W, row-major), when the map has one.
    #[inline]
    pub fn blocked(&self) -> Option<&[bool]> {
        self.blocked.as_deref()
    }
    /// Features of cell index `x`.
    #[inline]
    pub fn cell(&self, x: usize) -> &[f32] {
        &self.features[x * self.dim..(x + 1) * self.dim]
    }
    /// Whether cell index `x` is blocked.
    #[inline]
    pub fn is_blocked(&self, x: usize) -> bool {
        self.blocked.as_ref().is_some_and(|b| b[x])
    }
    /// Writes the cost map `b + w·φ(x)` (θ = (b, w)) into `out`, +∞ on blocked cells.
    pub fn cost_map_into(&self, theta: &[f64], out: &mut Vec<f64>) {
        out.clear();
        crate::mem::reserve_huge(out, self.rows * self.cols);
        for r in 0..self.rows {
            // the row's zeros are overwritten at once, in cache
            let start = out.len();
            out.resize(start + self.cols, 0.0);
            self.cost_row_into(theta, r, &mut out[start..]);
        }
    }

    /// Writes row `r` of the cost map of [`GridMap::cost_map_into`] into `out` (`cols`
    /// entries), bit for bit the same costs: a planner can take the map a row at a time
    /// ([`crate::plan::GridPlanner::shortest_path_by_rows`]).
    ///
    /// # Panics
    /// When θ does not have `dim + 1` entries, `r` is not a row of the map, or `out` is not
    /// `cols` long (caller errors, like an index out of bounds).
    pub fn cost_row_into(&self, theta: &[f64], r: usize, out: &mut [f64]) {
        assert_eq!(
            theta.len(),
            self.dim + 1,
            "θ = (b, w) needs one weight per layer"
        );
        assert!(
            r < self.rows && out.len() == self.cols,
            "row {r} of {} rows, {} columns into {}",
            self.rows,
            self.cols,
            out.len()
        );
        let (b, w) = (theta[0], &theta[1..]);
        let first = r * self.cols;
        let phis = &self.features[first * self.dim..(first + self.cols) * self.dim];
        // the few-layer maps of most data with the layer count known to the compiler (the
        // inner sum unrolled), the rest through the general loop; the same sum either way
        match self.dim {
            1 => linear_row::<1>(b, w, phis, out),
            2 => linear_row::<2>(b, w, phis, out),
            3 => linear_row::<3>(b, w, phis, out),
            4 => linear_row::<4>(b, w, phis, out),
            5 => linear_row::<5>(b, w, phis, out),
            6 => linear_row::<6>(b, w, phis, out),
            7 => linear_row::<7>(b, w, phis, out),
            8 => linear_row::<8>(b, w, phis, out),
            d => {
                for (o, phi) in out.iter_mut().zip(phis.chunks_exact(d)) {
                    *o = linear_cost(b, w, phi);
                }
            }
        }
        if let Some(blocked) = self.blocked.as_deref() {
            for (o, &bl) in out.iter_mut().zip(&blocked[first..first + self.cols]) {
                if bl {
                    *o = f64::INFINITY;
                }
            }
        }
    }
    /// The cost features of a path, Φ(ξ) = Σ_moves len · (f(x) + f(x'))/2 with f = (1, φ):
    /// its cost under θ is θ·Φ(ξ), as the grid planners charge it.
    pub fn path_features(&self, path: &[(usize, usize)]) -> Vec<f64> {
        let mut out = vec![0.0; self.dim + 1];
        for w in path.windows(2) {
            let (a, b) = (w[0], w[1]);
            let len = move_length(a, b);
            out[0] += len;
            let (fa, fb) = (
                self.cell(a.0 * self.cols + a.1),
                self.cell(b.0 * self.cols + b.1),
            );
            for j in 0..self.dim {
                out[j + 1] += len * 0.5 * (fa[j] as f64 + fb[j] as f64);
            }
        }
        out
    }

    /// The cost map as a new vector.
    pub fn cost_map(&self, theta: &[f64]) -> Vec<f64> {
        let mut v = Vec::new();
        self.cost_map_into(theta, &mut v);
        v
    }
}

/// b + w·φ, summed in feature order (the one expression every linear cost map uses).
#[inline(always)]
fn linear_cost(b: f64, w: &[f64], phi: &[f32]) -> f64 {
    let mut c = b;
    for (wj, f) in w.iter().zip(phi) {
        c += wj * *f as f64;
    }
    c
}

/// [`linear_cost`] of every cell of a row of `D`-layer features (`phis` cell-major).
#[inline(always)]
fn linear_row<const D: usize>(b: f64, w: &[f64], phis: &[f32], out: &mut [f64]) {
    let w: &[f64; D] = w.try_into().expect("one weight per layer");
    for (o, phi) in out.iter_mut().zip(phis.chunks_exact(D)) {
        let phi: &[f32; D] = phi.try_into().expect("D layers");
        *o = linear_cost(b, w, phi);
    }
}

/// The loss over cells for a grid example.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GridLoss {
    /// m(x) = 1 off the expert's path, 0 on it.
    State,
    /// m(x) = 1 − exp(−d(x)²/(2σ²)), d = octile distance in cells to the nearest path cell:
    /// the loss grows with the distance from the expert's path.
    Smoothed {
        /// σ, in cells (> 0).
        sigma: f64,
    },
}

/// A problem with an expert path or example settings; `cell` is the index into the path of
/// the offending cell, when one is at fault.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq)]
pub struct PathError {
    /// The index into the path of the offending cell, when one is at fault.
    pub cell: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for PathError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.cell {
            Some(i) => write!(f, "cell {i}: {}", self.message),
            None => write!(f, "{}", self.message),
        }
    }
}

fn path_err(cell: Option<usize>, message: String) -> PathError {
    PathError { cell, message }
}

/// Checks an expert path on `map` without building an example: at least 2 cells, every
/// cell in the map and free, every step a legal move of `planner` (adjacent, no corner cut).
/// Needs no per-cell buffers.
/// A cell of a path or waypoint list must lie in the map and be free.
pub(crate) fn check_cell(map: &GridMap, (r, c): (usize, usize)) -> Result<(), String> {
    if r >= map.rows || c >= map.cols {
        return Err(format!(
            "[{r}, {c}] is outside the {}×{} map",
            map.rows, map.cols
        ));
    }
    if map.is_blocked(r * map.cols + c) {
        return Err(format!("[{r}, {c}] is a blocked cell"));
    }
    Ok(())
}

/// Checks that `path` is a demonstration on `map`: at least 2 cells, each inside the map and
/// free, consecutive cells one move apart under `planner`'s connectivity.
pub fn check_path(
    map: &GridMap,
    path: &[(usize, usize)],
    planner: &GridPlanner,
) -> Result<(), PathError> {
    if path.len() < 2 {
        return Err(path_err(
            None,
            format!(
                "a path needs at least 2 cells (start and goal), this one has {}",
                path.len()
            ),
        ));
    }
    for (k, &(r, c)) in path.iter().enumerate() {
        check_cell(map, (r, c)).map_err(|m| path_err(Some(k), m))?;
        if k > 0 && !planner.is_legal_move(|x| map.is_blocked(x), path[k - 1], (r, c)) {
            let (pr, pc) = path[k - 1];
            return Err(path_err(Some(k), format!(
                "[{r}, {c}] is not a legal {}-connected move from [{pr}, {pc}] (steps must go to an adjacent free cell, without cutting corners)",
                planner.connectivity.count()
            )));
        }
    }
    Ok(())
}

/// One expert path on a shared map.
#[derive(Debug, Clone)]
pub struct GridExample {
    map: Arc<GridMap>,
    path: Vec<(usize, usize)>,
    weight: f64,
    loss_scale: f64,
    loss: GridLoss,
    planner: GridPlanner,
    /// m(x) per cell (0 on the path).
    margin_map: Vec<f32>,
    expert_counts: Vec<f64>,
}

thread_local! {
    static SCRATCH: RefCell<(Vec<f64>, GridSearch)> = RefCell::new((Vec::new(), GridSearch::default()));
}

impl GridExample {
    /// The feature map the path lies on (shared between the examples of one map).
    #[inline]
    pub fn map(&self) -> &Arc<GridMap> {
        &self.map
    }
    /// The expert's path, (row, column) cells from start to goal.
    #[inline]
    pub fn path(&self) -> &[(usize, usize)] {
        &self.path
    }
    /// The example's weight in the objective.
    #[inline]
    pub fn weight(&self) -> f64 {
        self.weight
    }
    /// ℓ, the loss scale.
    #[inline]
    pub fn loss_scale(&self) -> f64 {
        self.loss_scale
    }
    /// The loss over cells.
    #[inline]
    pub fn loss(&self) -> GridLoss {
        self.loss
    }
    /// The planner (map size, connectivity) the example plans with.
    #[inline]
    pub fn planner(&self) -> GridPlanner {
        self.planner
    }

    /// Validates the path (≥ 2 cells, inside the map, not blocked, each step a legal move)
    /// and precomputes the loss map and the expert's feature counts. Errors name the index
    /// of the offending cell in the path.
    pub fn new(
        map: Arc<GridMap>,
        path: Vec<(usize, usize)>,
        planner: GridPlanner,
        loss: GridLoss,
        loss_scale: f64,
        weight: f64,
    ) -> Result<Self, PathError> {
        check_path(&map, &path, &planner)?;
        if !(loss_scale.is_finite() && loss_scale >= 0.0) {
            return Err(path_err(
                None,
                format!("loss scale {loss_scale} must be finite and ≥ 0"),
            ));
        }
        if !(weight.is_finite() && weight >= 0.0) {
            return Err(path_err(
                None,
                format!("weight {weight} must be finite and ≥ 0"),
            ));
        }
        let margin_map = margin_map(&map, &path, loss);
        let mut e = GridExample {
            map,
            path,
            weight,
            loss_scale,
            loss,
            planner,
            margin_map,
            expert_counts: Vec::new(),
        };
        e.expert_counts = e.reward_features(&e.path);
        Ok(e)
    }

    /// Start cell.
    pub fn start(&self) -> (usize, usize) {
        self.path[0]
    }
    /// Goal cell.
    pub fn goal(&self) -> (usize, usize) {
        *self.path.last().unwrap()
    }
    /// m(x) per cell.
    pub fn margin_map(&self) -> &[f32] {
        &self.margin_map
    }

    /// Reward-form feature counts −ψ(path) = −Σ_moves len · (1, (φ(x) + φ(x'))/2).
    pub fn reward_features(&self, path: &[(usize, usize)]) -> Vec<f64> {
        self.map.path_features(path).iter().map(|x| -x).collect()
    }

    /// Loss of a path: Σ_moves len · ℓ (m(x) + m(x'))/2.
    pub fn path_loss(&self, path: &[(usize, usize)]) -> f64 {
        let cols = self.map.cols;
        path.windows(2)
            .map(|w| {
                let (a, b) = (w[0], w[1]);
                let len = move_length(a, b);
                len * 0.5
                    * self.loss_scale
                    * (self.margin_map[a.0 * cols + a.1] as f64
                        + self.margin_map[b.0 * cols + b.1] as f64)
            })
            .sum()
    }

    /// The planned path (loss-augmented or not) at weights θ.
    pub fn plan_path(
        &self,
        theta: &[f64],
        with_loss: bool,
    ) -> Result<Vec<(usize, usize)>, LearnError> {
        SCRATCH.with(|s| {
            let (cost, ws) = &mut *s.borrow_mut();
            self.map.cost_map_into(theta, cost);
            if with_loss && self.loss_scale > 0.0 {
                for (c, m) in cost.iter_mut().zip(&self.margin_map) {
                    *c -= self.loss_scale * *m as f64;
                }
            }
            self.planner
                .shortest_path(cost, self.start(), self.goal(), ws)
                .map(|p| p.cells)
                .map_err(|source| LearnError::Plan { example: 0, source })
        })
    }

    /// The same example as an explicit tabular MDP (one state per cell, one row per legal
    /// move), for the QP learner on small maps.
    pub fn to_tabular(&self) -> Result<super::TabularExample, super::FieldError> {
        let m = &self.map;
        let unit: Vec<f64> = (0..m.rows * m.cols)
            .map(|x| if m.is_blocked(x) { f64::INFINITY } else { 1.0 })
            .collect();
        let (mdp, _) = self
            .planner
            .to_mdp(&unit, self.start(), self.goal())
            .map_err(|e: MdpError| super::FieldError::new("map", e.to_string()))?;
        let d = m.dim + 1;
        let mut data = Vec::with_capacity(mdp.n_rows() * d);
        let mut loss = Vec::with_capacity(mdp.n_rows());
        for x in 0..mdp.n_states() {
            for sa in mdp.rows(x) {
                let (y, _) = mdp.successors(sa).next().unwrap();
                let a = (x / m.cols, x % m.cols);
                let b = (y / m.cols, y % m.cols);
                data.extend(self.reward_features(&[a, b]));
                loss.push(self.path_loss(&[a, b]));
            }
        }
        let features = Features::new(mdp.n_rows(), d, data)
            .map_err(|e| super::FieldError::new("features", e.to_string()))?;
        let mut mu = vec![0.0; mdp.n_rows()];
        for w in self.path.windows(2) {
            let (a, b) = (w[0], w[1]);
            let mv = move_index(b.0 as isize - a.0 as isize, b.1 as isize - a.1 as isize)
                .expect("validated path");
            let sa = mdp
                .row_of(a.0 * m.cols + a.1, mv as u32)
                .ok_or_else(|| super::FieldError::new("path", "passes through its own goal"))?;
            mu[sa] += 1.0;
        }
        super::TabularExample::new(mdp, features, mu, loss, self.weight)
    }
}

impl MarginExample for GridExample {
    fn dim(&self) -> usize {
        self.map.dim + 1
    }
    fn weight(&self) -> f64 {
        self.weight
    }
    fn expert_feature_counts(&self) -> &[f64] {
        &self.expert_counts
    }
    fn plan(&self, theta: &[f64], with_loss: bool) -> Result<Augmented, LearnError> {
        let path = self.plan_path(theta, with_loss)?;
        let feature_counts = self.reward_features(&path);
        let loss = if with_loss {
            self.path_loss(&path)
        } else {
            0.0
        };
        Ok(Augmented {
            value: dot(theta, &feature_counts) + loss,
            feature_counts,
            loss,
        })
    }
}

/// m(x) per cell for the chosen loss (multi-source Dijkstra with octile steps from the
/// path cells for the smoothed loss).
fn margin_map(map: &GridMap, path: &[(usize, usize)], loss: GridLoss) -> Vec<f32> {
    let n = map.rows * map.cols;
    let mut m = vec![1.0f32; n];
    for &(r, c) in path {
        m[r * map.cols + c] = 0.0;
    }
    if let GridLoss::Smoothed { sigma } = loss {
        // distance transform by a two-pass chamfer (octile weights 1, √2)
        let (h, w) = (map.rows, map.cols);
        let mut d: Vec<f64> = m
            .iter()
            .map(|&v| if v == 0.0 { 0.0 } else { f64::INFINITY })
            .collect();
        let s2 = std::f64::consts::SQRT_2;
        for r in 0..h {
            for c in 0..w {
                let i = r * w + c;
                let mut v = d[i];
                if c > 0 {
                    v = v.min(d[i - 1] + 1.0);
                }
                if r > 0 {
                    v = v.min(d[i - w] + 1.0);
                    if c > 0 {
                        v = v.min(d[i - w - 1] + s2);
                    }
                    if c + 1 < w {
                        v = v.min(d[i - w + 1] + s2);
                    }
                }
                d[i] = v;
            }
        }
        for r in (0..h).rev() {
            for c in (0..w).rev() {
                let i = r * w + c;
                let mut v = d[i];
                if c + 1 < w {
                    v = v.min(d[i + 1] + 1.0);
                }
                if r + 1 < h {
                    v = v.min(d[i + w] + 1.0);
                    if c + 1 < w {
                        v = v.min(d[i + w + 1] + s2);
                    }
                    if c > 0 {
                        v = v.min(d[i + w - 1] + s2);
                    }
                }
                d[i] = v;
            }
        }
        for (mi, di) in m.iter_mut().zip(&d) {
            *mi = (1.0 - (-di * di / (2.0 * sigma * sigma)).exp()) as f32;
        }
    }
    m
}
