//! Shortest paths on an implicit 4- or 8-connected grid; no edge list is ever built.
//!
//! Semantics (DESIGN §2): a move between adjacent cells x, x' costs `len · (c(x) + c(x'))/2`
//! with len = 1 for straight and √2 for diagonal moves. A cell with cost `+∞` is blocked.
//! Without corner cutting (the default, as in the MovingAI benchmarks) a diagonal move is
//! allowed only when both cells it passes beside are passable.

use super::PlanError;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Neighbourhood of a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Connectivity {
    Four,
    Eight,
}

impl Connectivity {
    /// 4 or 8.
    pub fn from_count(n: u32) -> Option<Self> {
        match n {
            4 => Some(Connectivity::Four),
            8 => Some(Connectivity::Eight),
            _ => None,
        }
    }
    /// The number of neighbours.
    pub fn count(self) -> u32 {
        match self {
            Connectivity::Four => 4,
            Connectivity::Eight => 8,
        }
    }
}

const SQRT2: f64 = std::f64::consts::SQRT_2;
/// (dr, dc, length); straight moves first.
const MOVES: [(isize, isize, f64); 8] = [
    (-1, 0, 1.0),
    (1, 0, 1.0),
    (0, -1, 1.0),
    (0, 1, 1.0),
    (-1, -1, SQRT2),
    (-1, 1, SQRT2),
    (1, -1, SQRT2),
    (1, 1, SQRT2),
];

/// A grid shape and move rules. Cheap to copy; holds no buffers (see [`GridSearch`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GridPlanner {
    pub rows: usize,
    pub cols: usize,
    pub connectivity: Connectivity,
    /// Allow diagonal moves that pass beside a blocked cell.
    pub corner_cutting: bool,
}

/// A path of cells `(row, col)` from start to goal and its cost.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPath {
    pub cells: Vec<(usize, usize)>,
    pub cost: f64,
}

/// Reusable search buffers: one allocation per map size, reused across queries. A
/// generation stamp per cell makes starting a new query O(1) instead of O(cells).
#[derive(Debug, Default, Clone)]
pub struct GridSearch {
    stamp: Vec<u32>,
    generation: u32,
    dist: Vec<f64>,
    parent: Vec<u32>,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
}

impl GridSearch {
    /// Buffers for maps of `cells` cells.
    pub fn new(cells: usize) -> Self {
        GridSearch {
            stamp: vec![0; cells],
            generation: 0,
            dist: vec![f64::INFINITY; cells],
            parent: vec![u32::MAX; cells],
            heap: BinaryHeap::new(),
        }
    }

    fn reset(&mut self, cells: usize) {
        if self.stamp.len() != cells {
            *self = GridSearch::new(cells);
        }
        self.heap.clear();
        // stamps 2g (open) and 2g+1 (closed) belong to generation g
        if self.generation >= u32::MAX / 2 - 1 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.generation = 0;
        }
        self.generation += 1;
    }

    #[inline]
    fn g(&self, x: usize) -> f64 {
        if self.stamp[x] >> 1 == self.generation {
            self.dist[x]
        } else {
            f64::INFINITY
        }
    }
    #[inline]
    fn closed(&self, x: usize) -> bool {
        self.stamp[x] == 2 * self.generation + 1
    }
}

impl GridPlanner {
    /// An 8-connected planner without corner cutting.
    pub fn new(rows: usize, cols: usize) -> Self {
        GridPlanner {
            rows,
            cols,
            connectivity: Connectivity::Eight,
            corner_cutting: false,
        }
    }
    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.rows * self.cols
    }

    /// Checks a cost map (every cell > 0, +∞ = blocked, no NaN) and returns the smallest
    /// passable cost (+∞ if every cell is blocked).
    pub fn check_costs(&self, cost: &[f64]) -> Result<f64, PlanError> {
        if cost.len() != self.cells() {
            return Err(PlanError::CostLength {
                got: cost.len(),
                expected: self.cells(),
            });
        }
        let mut min = f64::INFINITY;
        let mut bad = false;
        for &c in cost {
            // NaN and ≤ 0 both fail `c > 0`
            bad |= !(c > 0.0);
            min = min.min(c);
        }
        if bad {
            let i = cost.iter().position(|&c| !(c > 0.0)).unwrap();
            return Err(PlanError::NonPositiveCellCost {
                row: i / self.cols,
                col: i % self.cols,
                cost: cost[i],
            });
        }
        Ok(min)
    }

    fn check_cell(&self, cost: &[f64], (r, c): (usize, usize)) -> Result<usize, PlanError> {
        if r >= self.rows || c >= self.cols {
            return Err(PlanError::CellOutOfMap {
                row: r,
                col: c,
                rows: self.rows,
                cols: self.cols,
            });
        }
        let i = r * self.cols + c;
        if cost[i].is_infinite() {
            return Err(PlanError::CellBlocked { row: r, col: c });
        }
        Ok(i)
    }

    /// Cost of a move from `a` to the adjacent cell `b` (∞ if not a legal move).
    pub fn move_cost(&self, cost: &[f64], a: (usize, usize), b: (usize, usize)) -> f64 {
        let dr = b.0 as isize - a.0 as isize;
        let dc = b.1 as isize - a.1 as isize;
        if b.0 >= self.rows || b.1 >= self.cols || a.0 >= self.rows || a.1 >= self.cols {
            return f64::INFINITY;
        }
        let diag = dr != 0 && dc != 0;
        if dr.abs() > 1 || dc.abs() > 1 || (dr == 0 && dc == 0) {
            return f64::INFINITY;
        }
        if diag && self.connectivity == Connectivity::Four {
            return f64::INFINITY;
        }
        let ca = cost[a.0 * self.cols + a.1];
        let cb = cost[b.0 * self.cols + b.1];
        if diag && !self.corner_cutting {
            let s1 = cost[a.0 * self.cols + b.1];
            let s2 = cost[b.0 * self.cols + a.1];
            if s1.is_infinite() || s2.is_infinite() {
                return f64::INFINITY;
            }
        }
        let len = if diag { SQRT2 } else { 1.0 };
        len * (ca + cb) / 2.0
    }

    /// Total cost of a path given as cells (∞ if some step is not a legal move).
    pub fn path_cost(&self, cost: &[f64], cells: &[(usize, usize)]) -> f64 {
        cells
            .windows(2)
            .map(|w| self.move_cost(cost, w[0], w[1]))
            .sum()
    }

    /// Octile distance between cells in move lengths.
    #[inline]
    fn octile(&self, a: usize, b: usize) -> f64 {
        let (ar, ac) = ((a / self.cols) as isize, (a % self.cols) as isize);
        let (br, bc) = ((b / self.cols) as isize, (b % self.cols) as isize);
        let dr = (ar - br).unsigned_abs() as f64;
        let dc = (ac - bc).unsigned_abs() as f64;
        match self.connectivity {
            Connectivity::Eight => dr.max(dc) + (SQRT2 - 1.0) * dr.min(dc),
            Connectivity::Four => dr + dc,
        }
    }

    /// Optimal path from `start` to `goal` by A* with the heuristic
    /// `octile(x, goal) · min_cost` (admissible and consistent: every move of length len
    /// costs at least len · min_cost).
    pub fn shortest_path(
        &self,
        cost: &[f64],
        start: (usize, usize),
        goal: (usize, usize),
        ws: &mut GridSearch,
    ) -> Result<GridPath, PlanError> {
        let floor = self.check_costs(cost)?;
        let s = self.check_cell(cost, start)?;
        let t = self.check_cell(cost, goal)?;
        let found = self.search(cost, s, Some(t), floor, ws);
        if !found {
            return Err(PlanError::NoPath {
                from: start,
                to: goal,
            });
        }
        let mut cells = vec![goal];
        let mut c = t;
        while c != s {
            c = ws.parent[c] as usize;
            cells.push((c / self.cols, c % self.cols));
        }
        cells.reverse();
        Ok(GridPath {
            cells,
            cost: ws.dist[t],
        })
    }

    /// Cost-to-go to `goal` from every cell (+∞ where unreachable or blocked), by a full
    /// Dijkstra from the goal (moves are symmetric, so distances from the goal are distances
    /// to it).
    pub fn cost_to_go(
        &self,
        cost: &[f64],
        goal: (usize, usize),
        ws: &mut GridSearch,
    ) -> Result<Vec<f64>, PlanError> {
        self.check_costs(cost)?;
        let t = self.check_cell(cost, goal)?;
        self.search(cost, t, None, 0.0, ws);
        Ok((0..self.cells()).map(|x| ws.g(x)).collect())
    }

    /// The core search. With `target`, A* with heuristic weight `floor`; without, Dijkstra
    /// to exhaustion. Returns whether the target was reached.
    fn search(
        &self,
        cost: &[f64],
        s: usize,
        target: Option<usize>,
        floor: f64,
        ws: &mut GridSearch,
    ) -> bool {
        let n = self.cells();
        ws.reset(n);
        let gen = ws.generation;
        let (rows, cols) = (self.rows, self.cols);
        let k = self.connectivity.count() as usize;
        let h = |x: usize| match target {
            Some(t) if floor.is_finite() => floor * self.octile(x, t),
            _ => 0.0,
        };
        ws.stamp[s] = 2 * gen;
        ws.dist[s] = 0.0;
        ws.parent[s] = u32::MAX;
        ws.heap.push(Reverse((h(s).to_bits(), s as u32)));
        while let Some(Reverse((_, x))) = ws.heap.pop() {
            let x = x as usize;
            if ws.stamp[x] == 2 * gen + 1 {
                continue;
            }
            ws.stamp[x] = 2 * gen + 1;
            if Some(x) == target {
                return true;
            }
            let gx = ws.dist[x];
            let cx = cost[x];
            let (r, c) = (x / cols, x % cols);
            let up = r > 0;
            let down = r + 1 < rows;
            let left = c > 0;
            let right = c + 1 < cols;
            let ok = [
                up,
                down,
                left,
                right,
                up && left,
                up && right,
                down && left,
                down && right,
            ];
            for (m, &(dr, dc, len)) in MOVES.iter().enumerate().take(k) {
                if !ok[m] {
                    continue;
                }
                let y = (x as isize + dr * cols as isize + dc) as usize;
                let cy = cost[y];
                if cy == f64::INFINITY || ws.closed(y) {
                    continue;
                }
                if m >= 4 && !self.corner_cutting {
                    let s1 = cost[(x as isize + dr * cols as isize) as usize];
                    let s2 = cost[(x as isize + dc) as usize];
                    if s1 == f64::INFINITY || s2 == f64::INFINITY {
                        continue;
                    }
                }
                let d = gx + len * 0.5 * (cx + cy);
                if d < ws.g(y) {
                    ws.stamp[y] = 2 * gen;
                    ws.dist[y] = d;
                    ws.parent[y] = x as u32;
                    ws.heap.push(Reverse(((d + h(y)).to_bits(), y as u32)));
                }
            }
        }
        target.is_none()
    }

    /// Follows the steepest descent of a cost-to-go field from `start` (ties broken by move
    /// order); the path of an optimal policy for that goal.
    pub fn descend(
        &self,
        cost: &[f64],
        to_go: &[f64],
        start: (usize, usize),
    ) -> Result<GridPath, PlanError> {
        let mut x = self.check_cell(cost, start)?;
        if !to_go[x].is_finite() {
            return Err(PlanError::Unreachable { state: x });
        }
        let mut cells = vec![start];
        let mut total = 0.0;
        while to_go[x] > 0.0 {
            let a = (x / self.cols, x % self.cols);
            let mut best = (f64::INFINITY, x, 0.0);
            for &(dr, dc, _) in MOVES.iter().take(self.connectivity.count() as usize) {
                let (r, c) = (a.0 as isize + dr, a.1 as isize + dc);
                if r < 0 || c < 0 || r >= self.rows as isize || c >= self.cols as isize {
                    continue;
                }
                let b = (r as usize, c as usize);
                let mc = self.move_cost(cost, a, b);
                let y = b.0 * self.cols + b.1;
                let v = mc + to_go[y];
                if v < best.0 {
                    best = (v, y, mc);
                }
            }
            if best.1 == x || to_go[best.1] >= to_go[x] {
                return Err(PlanError::Unreachable { state: x });
            }
            x = best.1;
            total += best.2;
            cells.push((x / self.cols, x % self.cols));
        }
        Ok(GridPath { cells, cost: total })
    }
}
