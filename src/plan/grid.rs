//! Shortest paths on an implicit 4- or 8-connected grid; no edge list is ever built.
//!
//! Semantics (DESIGN §2): a move between adjacent cells x, x' costs `len · (c(x) + c(x'))/2`
//! with len = 1 for straight and √2 for diagonal moves. A cell with cost `+∞` is blocked.
//! Without corner cutting (the default, as in the MovingAI benchmarks) a diagonal move is
//! allowed only when both cells it passes beside are passable.

use super::radix_heap::{MonotoneQueue, RadixHeap};
use super::PlanError;

/// Neighbourhood of a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Connectivity {
    /// The four axis moves (cost: the mean of the two cells' costs).
    Four,
    /// Also the diagonals (cost × √2).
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
pub(crate) const MOVES: [(isize, isize, f64); 8] = [
    (-1, 0, 1.0),
    (1, 0, 1.0),
    (0, -1, 1.0),
    (0, 1, 1.0),
    (-1, -1, SQRT2),
    (-1, 1, SQRT2),
    (1, -1, SQRT2),
    (1, 1, SQRT2),
];

/// Length of the move between adjacent cells `a` and `b`: √2 for a diagonal step, else 1.
#[inline]
pub fn move_length(a: (usize, usize), b: (usize, usize)) -> f64 {
    if a.0 != b.0 && a.1 != b.1 {
        SQRT2
    } else {
        1.0
    }
}

/// The move index (action id in [`GridPlanner::to_mdp`]) of the step (dr, dc).
pub fn move_index(dr: isize, dc: isize) -> Option<usize> {
    MOVES.iter().position(|m| m.0 == dr && m.1 == dc)
}

/// A grid shape and move rules. Cheap to copy; holds no buffers (see [`GridSearch`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GridPlanner {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// The moves allowed.
    pub connectivity: Connectivity,
    /// Allow diagonal moves that pass beside a blocked cell.
    pub corner_cutting: bool,
}

/// A path of cells `(row, col)` from start to goal and its cost.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPath {
    /// The cells, start first and goal last.
    pub cells: Vec<(usize, usize)>,
    /// The path's cost: the sum of its moves' costs.
    pub cost: f64,
}

/// Per-cell search state, packed so that relaxing a neighbour touches one cache line.
#[derive(Debug, Clone, Copy)]
struct Node {
    dist: f64,
    /// 2g: opened in generation g; 2g + 1: closed in generation g.
    stamp: u32,
    parent: u32,
}

/// Reusable search buffers: one allocation per map size, reused across queries. A
/// generation stamp per cell makes starting a new query O(1) instead of O(cells).
#[derive(Debug, Default, Clone)]
pub struct GridSearch {
    nodes: Vec<Node>,
    generation: u32,
    heap: RadixHeap,
    /// The bucketed search's buffers ([`super::grid_dial`]).
    dial: super::grid_dial::Dial,
    /// The last search was the bucketed one: its answers are in `dial`.
    via_dial: bool,
}

impl GridSearch {
    /// Buffers for maps of `cells` cells.
    pub fn new(cells: usize) -> Self {
        GridSearch {
            nodes: vec![
                Node {
                    dist: f64::INFINITY,
                    stamp: 0,
                    parent: u32::MAX
                };
                cells
            ],
            generation: 0,
            heap: RadixHeap::default(),
            dial: Default::default(),
            via_dial: false,
        }
    }

    fn reset(&mut self, cells: usize) {
        if self.nodes.len() != cells {
            *self = GridSearch::new(cells);
        }
        self.heap.clear();
        if self.generation >= u32::MAX / 2 - 1 {
            self.nodes.iter_mut().for_each(|n| n.stamp = 0);
            self.generation = 0;
        }
        self.generation += 1;
    }

    /// The last search's distance of cell `x` (+∞ unreached).
    #[inline]
    fn g(&self, x: usize) -> f64 {
        if self.via_dial {
            return self.dial.dist(x);
        }
        let n = &self.nodes[x];
        if n.stamp >> 1 == self.generation {
            n.dist
        } else {
            f64::INFINITY
        }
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
    /// The shape and move rules for the bucketed search.
    fn shape(&self) -> super::grid_dial::Shape {
        super::grid_dial::Shape {
            rows: self.rows,
            cols: self.cols,
            eight: self.connectivity == Connectivity::Eight,
            corner_cutting: self.corner_cutting,
        }
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.rows * self.cols
    }

    /// Checks a cost map (every cell > 0, +∞ = blocked, no NaN) and returns the smallest
    /// passable cost (+∞ if every cell is blocked).
    pub fn check_costs(&self, cost: &[f64]) -> Result<f64, PlanError> {
        self.cost_range(cost).map(|r| r.0)
    }

    /// Like [`GridPlanner::check_costs`], returning the smallest and largest passable cost.
    pub fn cost_range(&self, cost: &[f64]) -> Result<(f64, f64), PlanError> {
        self.check_length(cost)?;
        let mut summary = super::grid_dial::CostSummary::EMPTY;
        summary.add(cost);
        self.summary_range(cost, summary)
    }

    /// Whether `cost` has one entry per cell.
    fn check_length(&self, cost: &[f64]) -> Result<(), PlanError> {
        if cost.len() != self.cells() {
            return Err(PlanError::CostLength {
                got: cost.len(),
                expected: self.cells(),
            });
        }
        Ok(())
    }

    /// The range of a summary of `cost`, or the error naming its first invalid cell.
    fn summary_range(
        &self,
        cost: &[f64],
        summary: super::grid_dial::CostSummary,
    ) -> Result<(f64, f64), PlanError> {
        if summary.invalid {
            let i = cost.iter().position(|&c| c.is_nan() || c <= 0.0).unwrap();
            return Err(PlanError::NonPositiveCellCost {
                row: i / self.cols,
                col: i % self.cols,
                cost: cost[i],
            });
        }
        Ok((summary.floor, summary.ceiling))
    }

    /// The index of cell (r, c), which must lie on the map and be passable (`cost` of the
    /// map's length, as [`GridPlanner::cost_range`] checks).
    pub(super) fn check_cell(
        &self,
        cost: &[f64],
        cell: (usize, usize),
    ) -> Result<usize, PlanError> {
        self.check_cell_by(|x| cost[x].is_infinite(), cell)
    }

    /// [`GridPlanner::check_cell`] with `blocked(x)` telling blocked cells by index.
    fn check_cell_by(
        &self,
        blocked: impl Fn(usize) -> bool,
        (r, c): (usize, usize),
    ) -> Result<usize, PlanError> {
        if r >= self.rows || c >= self.cols {
            return Err(PlanError::CellOutOfMap {
                row: r,
                col: c,
                rows: self.rows,
                cols: self.cols,
            });
        }
        let i = r * self.cols + c;
        if blocked(i) {
            return Err(PlanError::CellBlocked { row: r, col: c });
        }
        Ok(i)
    }

    /// Whether `a → b` is a legal move (adjacent under the connectivity, both cells in the
    /// grid and free, no corner cut past a blocked cell unless allowed), with `blocked(x)`
    /// telling blocked cells by index; needs no cost map.
    pub fn is_legal_move(
        &self,
        blocked: impl Fn(usize) -> bool,
        a: (usize, usize),
        b: (usize, usize),
    ) -> bool {
        let dr = b.0 as isize - a.0 as isize;
        let dc = b.1 as isize - a.1 as isize;
        if b.0 >= self.rows || b.1 >= self.cols || a.0 >= self.rows || a.1 >= self.cols {
            return false;
        }
        let diag = dr != 0 && dc != 0;
        if dr.abs() > 1 || dc.abs() > 1 || (dr == 0 && dc == 0) {
            return false;
        }
        if diag && self.connectivity == Connectivity::Four {
            return false;
        }
        let at = |r: usize, c: usize| blocked(r * self.cols + c);
        if at(a.0, a.1) || at(b.0, b.1) {
            return false;
        }
        !(diag && !self.corner_cutting && (at(a.0, b.1) || at(b.0, a.1)))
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

    /// Optimal path from `start` to `goal`.
    ///
    /// When the passable costs lie within a factor 2 of each other the search is A* with
    /// the heuristic `octile(x, goal) · min_cost` (admissible and consistent: every move of
    /// length len costs at least len · min_cost), which is then informative. Otherwise the
    /// heuristic would barely prune, and a bucketed Dijkstra with early exit at the goal is
    /// faster. Both return an optimal path.
    pub fn shortest_path(
        &self,
        cost: &[f64],
        start: (usize, usize),
        goal: (usize, usize),
        ws: &mut GridSearch,
    ) -> Result<GridPath, PlanError> {
        let (floor, ceiling) = self.cost_range(cost)?;
        let s = self.check_cell(cost, start)?;
        let t = self.check_cell(cost, goal)?;
        let astar = ceiling <= 2.0 * floor;
        let found = self.search(cost, s, Some(t), (floor, ceiling), astar, ws);
        if !found {
            return Err(PlanError::NoPath {
                from: start,
                to: goal,
            });
        }
        let cells = if ws.via_dial {
            ws.dial
                .path_to(&self.shape(), t)
                .into_iter()
                .map(|c| (c / self.cols, c % self.cols))
                .collect()
        } else {
            let mut cells = vec![goal];
            let mut c = t;
            while c != s {
                c = ws.nodes[c].parent as usize;
                cells.push((c / self.cols, c % self.cols));
            }
            cells.reverse();
            cells
        };
        Ok(GridPath {
            cells,
            cost: ws.g(t),
        })
    }

    /// [`GridPlanner::shortest_path`] on the cost map whose row r (`cols` costs, blocked
    /// cells +∞) `fill(r, row)` writes, called once per row in order r = 0, 1, …: the same
    /// path, cost and errors, without a cost map. When the search is the bucketed Dijkstra
    /// (costs spanning more than a factor 2, a short bucket ring) the costs are written
    /// straight into its own copy of the map and checked on the way, which saves the
    /// caller's map-sized buffer and the passes over it (writing it, checking it, copying
    /// it). Otherwise (near-uniform costs: A*; very wide ranges: the radix heap) the map is
    /// taken back out of that copy and searched as by `shortest_path`.
    pub fn shortest_path_by_rows(
        &self,
        fill: impl FnMut(usize, &mut [f64]),
        start: (usize, usize),
        goal: (usize, usize),
        ws: &mut GridSearch,
    ) -> Result<GridPath, PlanError> {
        if self.cells() == 0 || !self.dial_indexes_fit() {
            let cost = self.collect_rows(fill);
            return self.shortest_path(&cost, start, goal, ws);
        }
        ws.via_dial = false;
        let shape = self.shape();
        let summary = ws.dial.load_rows(&shape, fill);
        if summary.invalid {
            let cost = ws.dial.costs(self.rows);
            return Err(self.summary_range(&cost, summary).unwrap_err());
        }
        let range = (summary.floor, summary.ceiling);
        if range.1 <= 2.0 * range.0 || !self.dial_fits(range) {
            let cost = ws.dial.costs(self.rows);
            return self.shortest_path(&cost, start, goal, ws);
        }
        let blocked = |x: usize| ws.dial.cost(x).is_infinite();
        let s = self.check_cell_by(blocked, start)?;
        let t = self.check_cell_by(blocked, goal)?;
        ws.via_dial = true;
        if !ws.dial.run(&shape, s, Some(t), range.0, range.1) {
            return Err(PlanError::NoPath {
                from: start,
                to: goal,
            });
        }
        Ok(GridPath {
            cells: (ws.dial.path_to(&shape, t).into_iter())
                .map(|c| (c / self.cols, c % self.cols))
                .collect(),
            cost: ws.dial.dist(t),
        })
    }

    /// The cost map `fill` writes row by row (see [`GridPlanner::shortest_path_by_rows`]).
    fn collect_rows(&self, mut fill: impl FnMut(usize, &mut [f64])) -> Vec<f64> {
        let mut cost = vec![0.0; self.cells()];
        if self.cols > 0 {
            for (r, row) in cost.chunks_exact_mut(self.cols).enumerate() {
                fill(r, row);
            }
        }
        cost
    }

    /// The cheapest path that visits `waypoints` in order (start first, goal last;
    /// consecutive waypoints need not be adjacent): the optimal paths between consecutive
    /// waypoints, joined (no waypoints: the empty path). Optimal because the legs are independent: any path through the
    /// waypoints in order splits at them into legs, each costing at least its leg's optimum.
    pub fn path_through(
        &self,
        cost: &[f64],
        waypoints: &[(usize, usize)],
        ws: &mut GridSearch,
    ) -> Result<GridPath, PlanError> {
        let Some(&first) = waypoints.first() else {
            return Ok(GridPath {
                cells: Vec::new(),
                cost: 0.0,
            });
        };
        let mut cells = vec![first];
        let mut total = 0.0;
        for leg in waypoints.windows(2) {
            let p = self.shortest_path(cost, leg[0], leg[1], ws)?;
            total += p.cost;
            cells.extend_from_slice(&p.cells[1..]);
        }
        Ok(GridPath { cells, cost: total })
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
        self.check_length(cost)?;
        ws.via_dial = false;
        // the bucketed search's copy of the map measures the costs as it is made: one pass
        // over the map instead of a check and then a copy
        let loaded = self.dial_indexes_fit();
        let range = if loaded {
            let summary = ws.dial.load(&self.shape(), cost);
            self.summary_range(cost, summary)?
        } else {
            self.cost_range(cost)?
        };
        let t = self.check_cell(cost, goal)?;
        if loaded && self.dial_fits(range) {
            ws.via_dial = true;
            ws.dial.run(&self.shape(), t, None, range.0, range.1);
            return Ok(ws.dial.distances(self.rows));
        }
        self.search(cost, t, None, range, false, ws);
        Ok((0..self.cells()).map(|x| ws.g(x)).collect())
    }

    /// The core search: A* with heuristic weight `floor` (the cheapest cell) on the radix
    /// heap when `heuristic`, else Dijkstra — the grid-specialised bucketed search of
    /// [`super::grid_dial`] when the cost range keeps its bucket ring short, the radix heap
    /// with integer keys otherwise. Stops at `target` if given. Returns whether the target
    /// was reached.
    fn search(
        &self,
        cost: &[f64],
        s: usize,
        target: Option<usize>,
        (floor, ceiling): (f64, f64),
        heuristic: bool,
        ws: &mut GridSearch,
    ) -> bool {
        let n = self.cells();
        let use_h = heuristic && target.is_some() && floor.is_finite();
        if !use_h && self.dial_fits((floor, ceiling)) {
            // the grid-specialised bucketed Dijkstra (no heuristic, a short bucket ring)
            ws.via_dial = true;
            return ws
                .dial
                .search(&self.shape(), cost, s, target, floor, ceiling);
        }
        ws.via_dial = false;
        ws.reset(n);
        let mut q = std::mem::take(&mut ws.heap);
        q.clear();
        let r = self.search_with(cost, s, target, floor, use_h, ws, &mut q);
        ws.heap = q;
        r
    }

    /// Whether a Dijkstra (no heuristic) for passable costs in `[floor, ceiling]` runs the
    /// grid-specialised bucketed search: its ring of buckets, one per 0.999·floor of
    /// distance up to the dearest move, must stay within 2¹⁶ buckets, and the indices of
    /// its padded copy of the map ((rows + 2) × (cols + 2) cells) must fit in u32.
    fn dial_fits(&self, (floor, ceiling): (f64, f64)) -> bool {
        // the largest move in key units (keys = distance / (0.999 · floor))
        let span = if floor.is_finite() && floor > 0.0 {
            (SQRT2 * ceiling / (0.999 * floor)).ceil() + 2.0
        } else {
            f64::INFINITY
        };
        span <= (1 << 16) as f64 && self.dial_indexes_fit()
    }

    /// Whether the bucketed search's padded copy of the map ((rows + 2) × (cols + 2)
    /// cells) has u32 indices.
    fn dial_indexes_fit(&self) -> bool {
        let padded = (self.rows + 2).checked_mul(self.cols + 2);
        padded.is_some_and(|p| p <= u32::MAX as usize)
    }

    #[allow(clippy::too_many_arguments)]
    fn search_with<Q: MonotoneQueue>(
        &self,
        cost: &[f64],
        s: usize,
        target: Option<usize>,
        floor: f64,
        use_h: bool,
        ws: &mut GridSearch,
        heap: &mut Q,
    ) -> bool {
        let gen = ws.generation;
        let (open, closed) = (2 * gen, 2 * gen + 1);
        let (rows, cols) = (self.rows, self.cols);
        let k = self.connectivity.count() as usize;
        let octile = self.connectivity == Connectivity::Eight;
        let (tr, tc) = target.map_or((0, 0), |t| (t / cols, t % cols));
        // Without a heuristic, keys are distances in units of 0.999·(cheapest move); two
        // labels in one unit differ by less than any move, so neither can improve the other
        // and the search stays exact (Dial's buckets of width ≤ the minimum edge weight).
        let inv_q = if floor.is_finite() && floor > 0.0 {
            1.0 / (0.999 * floor)
        } else {
            1.0
        };
        let key = |d: f64, hy: f64| -> u64 {
            if use_h {
                (d + hy).to_bits()
            } else {
                (d * inv_q) as u64
            }
        };
        let h = |r: usize, c: usize| -> f64 {
            if !use_h {
                return 0.0;
            }
            let dr = r.abs_diff(tr) as f64;
            let dc = c.abs_diff(tc) as f64;
            floor
                * if octile {
                    dr.max(dc) + (SQRT2 - 1.0) * dr.min(dc)
                } else {
                    dr + dc
                }
        };
        let w = cols as isize;
        let offsets: [isize; 8] = [-w, w, -1, 1, -w - 1, -w + 1, w - 1, w + 1];
        let nodes = &mut ws.nodes;
        nodes[s] = Node {
            dist: 0.0,
            stamp: open,
            parent: u32::MAX,
        };
        heap.push(key(0.0, h(s / cols, s % cols)), s as u32);
        while let Some((_, x)) = heap.pop() {
            let x = x as usize;
            if nodes[x].stamp == closed {
                continue;
            }
            nodes[x].stamp = closed;
            if Some(x) == target {
                return true;
            }
            let gx = nodes[x].dist;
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
            for m in 0..k {
                if !ok[m] {
                    continue;
                }
                let y = (x as isize + offsets[m]) as usize;
                let cy = cost[y];
                if cy == f64::INFINITY {
                    continue;
                }
                let len = if m >= 4 {
                    if !self.corner_cutting {
                        let (dr, dc) = (MOVES[m].0, MOVES[m].1);
                        let s1 = cost[(x as isize + dr * w) as usize];
                        let s2 = cost[(x as isize + dc) as usize];
                        if s1 == f64::INFINITY || s2 == f64::INFINITY {
                            continue;
                        }
                    }
                    SQRT2
                } else {
                    1.0
                };
                let ny = &mut nodes[y];
                if ny.stamp == closed {
                    continue;
                }
                let d = gx + len * 0.5 * (cx + cy);
                if ny.stamp != open || d < ny.dist {
                    *ny = Node {
                        dist: d,
                        stamp: open,
                        parent: x as u32,
                    };
                    let (ry, cy) = (
                        (r as isize + MOVES[m].0) as usize,
                        (c as isize + MOVES[m].1) as usize,
                    );
                    heap.push(key(d, h(ry, cy)), y as u32);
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

impl GridPlanner {
    /// The same problem as an explicit deterministic MDP (for the generic planners, the QP
    /// and tests): states are cells, actions are the legal moves (action id = move index:
    /// up, down, left, right, then the diagonals up-left, up-right, down-left, down-right),
    /// `goal` is the absorbing terminal, blocked cells are terminals that no move enters,
    /// γ = 1, and the start distribution is the point mass on `start`. The returned reward is
    /// −(move cost) per state-action row.
    pub fn to_mdp(
        &self,
        cost: &[f64],
        start: (usize, usize),
        goal: (usize, usize),
    ) -> Result<(crate::mdp::Mdp, Vec<f64>), crate::mdp::MdpError> {
        use crate::mdp::MdpBuilder;
        let n = self.cells();
        let g = goal.0 * self.cols + goal.1;
        let mut b = MdpBuilder::new(n).discount(1.0);
        let mut start_v = vec![0.0; n];
        start_v[(start.0 * self.cols + start.1).min(n - 1)] = 1.0;
        b = b.start(start_v);
        let mut rewards = Vec::new();
        for x in 0..n {
            if x == g || cost[x].is_infinite() {
                b = b.terminal(x);
                continue;
            }
            let a = (x / self.cols, x % self.cols);
            for (m, &(dr, dc, _)) in MOVES
                .iter()
                .enumerate()
                .take(self.connectivity.count() as usize)
            {
                let (r, c) = (a.0 as isize + dr, a.1 as isize + dc);
                if r < 0 || c < 0 || r >= self.rows as isize || c >= self.cols as isize {
                    continue;
                }
                let bcell = (r as usize, c as usize);
                let mc = self.move_cost(cost, a, bcell);
                if mc.is_finite() {
                    b.push_transition(x, m as u32, bcell.0 * self.cols + bcell.1, 1.0);
                    rewards.push((x, m as u32, -mc));
                }
            }
        }
        let mdp = b.build()?;
        // builder sorts rows by (state, action); `rewards` was pushed in the same order
        let reward = rewards.into_iter().map(|(_, _, r)| r).collect();
        Ok((mdp, reward))
    }
}
