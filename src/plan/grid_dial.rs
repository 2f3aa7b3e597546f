//! The grid planner's Dijkstra on Dial's buckets, specialised to the grid: the search
//! the grid planner runs when no heuristic helps and the cost range keeps the bucket
//! ring short (passable cell costs within a factor 2¹⁶/√2 of each other).
//!
//! Keys are distances in units of q = 0.999·(cheapest cell): every move costs at least
//! len·(cheapest cell) ≥ 1.001 q, so a move from a cell in bucket k lands in bucket k + 1 or
//! later. Hence (i) the bucket being emptied never grows and is a plain list, and (ii) no
//! cell in a bucket can improve another in it: every cell popped is final, whatever the
//! order (Dial 1969; Dinitz's bucket width ≤ the cheapest edge). What makes it fast:
//!
//! * the search's own copy of the map, one-cell blocked border included, with each cell's
//!   distance beside its cost (16 bytes): every queued cell is interior, so settling one
//!   reads its 3×3 neighbourhood as three 48-byte runs with no bounds tests or column
//!   arithmetic, and the copy resets the last search's state;
//! * "closed" as the distance's sign bit (−d): a closed neighbour fails `d < dist[y]` by
//!   itself, so relaxing needs no separate state;
//! * the eight candidates computed together into a bit mask (packed SSE2 comparisons);
//! * software pipelining: the next cell's mask is computed before this cell's improving
//!   moves are pushed. How many moves improve varies from cell to cell (on random costs,
//!   0, 1, 2 and 3 each for 16–31 % of the cells), so the branches over them mispredict,
//!   and without the pipelining each misprediction also threw away the next cell's loads
//!   and arithmetic (1024², one-to-all: −18 %);
//! * no bounds or capacity tests in the loop: queued cells are interior, bucket indices
//!   masked, and every bucket keeps free slots past its end, restored after each cell;
//! * the neighbourhood of the cell a few bucket entries ahead prefetched (buckets are far
//!   from memory order).
//!
//! Distances are the generic search's bit for bit: each is the minimum over its settled
//! neighbours of fl(g + len·½·(c + c′)), whatever the order they settle in.

/// The grid's shape and move rules, as the search needs them.
#[derive(Debug, Clone, Copy)]
pub(super) struct Shape {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// 8-connected (else 4-connected).
    pub eight: bool,
    /// Diagonal moves may pass beside a blocked cell.
    pub corner_cutting: bool,
}

const SQRT2: f64 = std::f64::consts::SQRT_2;
const INF: f64 = f64::INFINITY;

/// What one pass over a cost map finds: the cheapest cell, the dearest passable one, and
/// whether any cost is NaN or ≤ 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct CostSummary {
    /// The smallest cost (+∞ when every cell is blocked).
    pub floor: f64,
    /// The largest finite cost (0 when every cell is blocked).
    pub ceiling: f64,
    /// Some cost is NaN or ≤ 0.
    pub invalid: bool,
    /// Some cell is blocked (cost +∞).
    pub blocked: bool,
}

impl CostSummary {
    /// The summary of no costs, to [`CostSummary::add`] to.
    pub(super) const EMPTY: CostSummary = CostSummary {
        floor: INF,
        ceiling: 0.0,
        invalid: false,
        blocked: false,
    };

    /// Takes `costs` into the summary.
    ///
    /// Four independent lanes of comparisons and selects (no `f64::min`, whose NaN rule
    /// keeps the loop scalar), so the pass vectorises; NaN compares false everywhere, so it
    /// moves neither bound and only sets `invalid`, as `f64::min`/`max` would leave them.
    #[inline]
    pub(super) fn add(&mut self, costs: &[f64]) {
        const LANES: usize = 4;
        let mut bad = [false; LANES];
        let mut inf = [false; LANES];
        let mut lo = [self.floor; LANES];
        let mut hi = [self.ceiling; LANES];
        let mut step = |k: usize, c: f64| {
            // a NaN or a cost ≤ 0 is invalid
            bad[k] |= c.is_nan() || c <= 0.0;
            inf[k] |= c == INF;
            lo[k] = if c < lo[k] { c } else { lo[k] };
            let finite = if c < INF { c } else { 0.0 };
            hi[k] = if finite > hi[k] { finite } else { hi[k] };
        };
        let mut chunks = costs.chunks_exact(LANES);
        for chunk in &mut chunks {
            for (k, &c) in chunk.iter().enumerate() {
                step(k, c);
            }
        }
        for (k, &c) in chunks.remainder().iter().enumerate() {
            step(k, c);
        }
        for k in 0..LANES {
            self.invalid |= bad[k];
            self.blocked |= inf[k];
            self.floor = if lo[k] < self.floor {
                lo[k]
            } else {
                self.floor
            };
            self.ceiling = if hi[k] > self.ceiling {
                hi[k]
            } else {
                self.ceiling
            };
        }
    }
}

/// One cell of the search's own copy of the map: its tentative (≥ 0) or final (stored as
/// −d; the source −0) distance, +∞ unreached, beside its cost, so that the 3×3
/// neighbourhood read when a cell is settled is three runs of 48 bytes.
#[derive(Debug, Clone, Copy)]
#[repr(C)]
struct Cell {
    d: f64,
    c: f64,
}

/// Move rules of [`Dial::run`]'s loop: the four straight moves.
const FOUR: u8 = 0;
/// All eight moves, no corner test.
const ALL_EIGHT: u8 = 1;
/// Eight moves, a diagonal only past two free cells.
const CORNER_TESTS: u8 = 2;

/// The border cell around the map: blocked (cost +∞, so every relaxation of it fails) and
/// never reached.
const BORDER: Cell = Cell { d: INF, c: INF };

/// How many bucket entries ahead the search prefetches the 3×3 neighbourhood (measured
/// best of 4, 8, 16, 32 on 1024², one-to-all).
const PREFETCH_AHEAD: usize = 8;

/// Reusable buffers of the bucketed search (inside [`super::GridSearch`]).
#[derive(Debug, Clone, Default)]
pub(super) struct Dial {
    /// The map with a one-cell blocked border, row-major, (rows + 2) × (cols + 2) cells:
    /// cell (r, c) of the map is `cells[(r + 1)·(cols + 2) + c + 1]`.
    cells: Vec<Cell>,
    /// Columns of the map the last search ran on.
    cols: usize,
    /// One row of scratch for [`Dial::load_rows`].
    row: Vec<f64>,
    /// The last copy has a blocked cell (else no diagonal needs its corner test).
    blocked: bool,
    /// The bucket ring (a power of two of buckets), each bucket its own `Vec`: memory in
    /// proportion to what the buckets hold, at any ring length up to 2¹⁶.
    ring: Vec<Vec<u32>>,
    /// [`Dial::run_moves`]'s view of `ring` (refreshed at the start of every search).
    slots: Vec<Bucket>,
}

impl Dial {
    /// The padded index of map cell `x`.
    #[inline]
    fn at(&self, x: usize) -> usize {
        let w = self.cols + 2;
        (x / self.cols + 1) * w + x % self.cols + 1
    }

    /// The distance of map cell `x` found by the last search (+∞ when unreached).
    #[inline]
    pub(super) fn dist(&self, x: usize) -> f64 {
        self.cells[self.at(x)].d.abs()
    }

    /// The distances of every map cell found by the last search, row-major (+∞ unreached).
    pub(super) fn distances(&self, rows: usize) -> Vec<f64> {
        self.map_of(rows, |c| c.d.abs())
    }

    /// `field` of every map cell of the copy (its border left out), row-major.
    fn map_of(&self, rows: usize, field: impl Fn(&Cell) -> f64) -> Vec<f64> {
        let (cols, w) = (self.cols, self.cols + 2);
        let mut out = Vec::with_capacity(rows * cols);
        for r in 0..rows {
            let row = &self.cells[(r + 1) * w + 1..(r + 1) * w + 1 + cols];
            out.extend(row.iter().map(&field));
        }
        out
    }

    /// The optimal path from the last search's source to the settled cell `t`, as map cell
    /// indices from the source, read back from the distances (no parent array is kept):
    /// from each cell, a settled neighbour y whose relaxation gave exactly its distance,
    /// fl(g_y + len·½·(c_y + c_x)) = g_x. One exists (the cell's parent); distances fall
    /// strictly along the way (every move costs ≥ the cheapest cell, far above the rounding
    /// of distances of at most 2³² cells × 2¹⁶ × that), so the walk ends at the source.
    ///
    /// The costs are read from the search's own copy of the map (the loaded costs, bit for
    /// bit), so the caller's cost map is not needed.
    pub(super) fn path_to(&self, p: &Shape, t: usize) -> Vec<usize> {
        let d = |x: usize| self.cells[self.at(x)].d;
        let cost = |x: usize| self.cost(x);
        let mut path = vec![t];
        let mut x = t;
        while d(x) != 0.0 {
            let gx = -d(x);
            let cx = cost(x);
            x = legal_moves(p, &cost, x)
                .find(|&(y, half)| {
                    let gy = -d(y);
                    d(y).is_sign_negative() && gy < gx && gy + half * (cost(y) + cx) == gx
                })
                .expect("a settled cell has a settled predecessor")
                .0;
            path.push(x);
        }
        path.reverse();
        path
    }

    /// Copies the map into `cells` inside a blocked border, every cell unreached: one pass
    /// that also resets the last search's distances, and measures the costs on the way
    /// (what [`super::GridPlanner::cost_range`] would find, without a pass of its own).
    pub(super) fn load(&mut self, p: &Shape, cost: &[f64]) -> CostSummary {
        self.begin_load(p);
        let mut summary = CostSummary::EMPTY;
        for (r, row) in cost.chunks_exact(p.cols).enumerate() {
            self.push_row(p, r, row, &mut summary);
        }
        self.end_load(p, summary)
    }

    /// [`Dial::load`] of the map whose row r (`cols` costs) `fill(r, row)` writes, in order
    /// r = 0, 1, …: the costs go straight into the copy through one row of scratch (no
    /// map-sized buffer of the caller's and no pass of its own over one).
    pub(super) fn load_rows(
        &mut self,
        p: &Shape,
        mut fill: impl FnMut(usize, &mut [f64]),
    ) -> CostSummary {
        self.begin_load(p);
        let mut row = std::mem::take(&mut self.row);
        row.clear();
        row.resize(p.cols, 0.0);
        let mut summary = CostSummary::EMPTY;
        for r in 0..p.rows {
            fill(r, &mut row);
            self.push_row(p, r, &row, &mut summary);
        }
        self.row = row;
        self.end_load(p, summary)
    }

    /// Ends a copy: notes whether it has a blocked cell (for [`Dial::run`]'s move rule) and
    /// hands back its summary.
    fn end_load(&mut self, p: &Shape, summary: CostSummary) -> CostSummary {
        debug_assert_eq!(self.cells.len(), (p.rows + 2) * (p.cols + 2));
        self.blocked = summary.blocked;
        summary
    }

    /// Starts a copy: clears `cells` and writes the top border and row 0's left border.
    fn begin_load(&mut self, p: &Shape) {
        let w = p.cols + 2;
        self.cols = p.cols;
        self.cells.clear();
        crate::mem::reserve_huge(&mut self.cells, (p.rows + 2) * w);
        self.cells.extend(std::iter::repeat_n(BORDER, w + 1));
    }

    /// Appends map row `r` to the copy, unreached, with the borders that follow it.
    #[inline]
    fn push_row(&mut self, p: &Shape, r: usize, row: &[f64], summary: &mut CostSummary) {
        self.cells.extend(row.iter().map(|&c| Cell { d: INF, c }));
        summary.add(row);
        // this row's right border and the next row's left one
        let tail = if r + 1 == p.rows { p.cols + 3 } else { 2 };
        self.cells.extend(std::iter::repeat_n(BORDER, tail));
    }

    /// The cost of map cell `x` in the last copy.
    #[inline]
    pub(super) fn cost(&self, x: usize) -> f64 {
        self.cells[self.at(x)].c
    }

    /// The costs of the last copy as a map, row-major: what was loaded, bit for bit.
    pub(super) fn costs(&self, rows: usize) -> Vec<f64> {
        self.map_of(rows, |c| c.c)
    }

    /// Dijkstra from `s` (stopping when `target` is settled), for passable costs in
    /// `[floor, ceiling]`; returns whether the target was reached (`true` without one).
    /// Needs `floor > 0` finite and √2·ceiling/(0.999·floor) + 2 ≤ 2¹⁶ (the caller checks).
    ///
    /// Each search copies the map (O(cells), like the cost check before it) so that every
    /// cell it settles is interior to the padded copy: no bounds tests and no column
    /// arithmetic in the loop, and no state to reset between searches.
    pub(super) fn search(
        &mut self,
        p: &Shape,
        cost: &[f64],
        s: usize,
        target: Option<usize>,
        floor: f64,
        ceiling: f64,
    ) -> bool {
        self.load(p, cost);
        self.run(p, s, target, floor, ceiling)
    }

    /// The search of [`Dial::search`] on the map [`Dial::load`] copied last (same
    /// requirements).
    pub(super) fn run(
        &mut self,
        p: &Shape,
        s: usize,
        target: Option<usize>,
        floor: f64,
        ceiling: f64,
    ) -> bool {
        // the move rule as a constant of the loop: 4-connected; 8-connected with every
        // diagonal open (corner cutting, or no blocked cell in the map: a diagonal between
        // two map cells passes two map cells, and the border is never an endpoint that
        // relaxes); 8-connected with the corner tests
        match (p.eight, p.corner_cutting || !self.blocked) {
            (false, _) => self.run_moves::<FOUR>(p, s, target, floor, ceiling),
            (true, true) => self.run_moves::<ALL_EIGHT>(p, s, target, floor, ceiling),
            (true, false) => self.run_moves::<CORNER_TESTS>(p, s, target, floor, ceiling),
        }
    }

    /// [`Dial::run`] under the move rule `MOVES` (one of [`FOUR`], [`ALL_EIGHT`],
    /// [`CORNER_TESTS`]).
    ///
    /// The loop has no bounds or capacity tests: the buckets keep [`SPARE`] free slots
    /// past their end, so a push just writes, and a cell whose pushes leave a bucket short
    /// grows it afterwards ([`grow_buckets`], cold). It is software-pipelined (see the loop).
    fn run_moves<const MOVES: u8>(
        &mut self,
        p: &Shape,
        s: usize,
        target: Option<usize>,
        floor: f64,
        ceiling: f64,
    ) -> bool {
        let span = ((SQRT2 * ceiling / (0.999 * floor)).ceil() + 2.0) as usize;
        let ring = span.next_power_of_two();
        let mask = ring - 1;
        let inv_q = 1.0 / (0.999 * floor);
        let w = p.cols + 2;
        let (s, target) = (self.at(s), target.map(|t| self.at(t)));
        let t = target.unwrap_or(usize::MAX);
        debug_assert!(s < self.cells.len() && target.is_none_or(|t| t < self.cells.len()));
        // one `Vec` per bucket, kept at its length (initialised storage, the bucket's
        // capacity): memory in proportion to what the buckets have held, at any ring up
        // to 2¹⁶ (a flat ring costs ring × the fullest bucket); the loop's view of each,
        // refreshed here, every bucket empty
        self.ring.resize_with(ring, Vec::new);
        self.slots.clear();
        self.slots.extend(self.ring.iter_mut().map(|v| {
            if v.len() < 2 * SPARE {
                v.resize(2 * SPARE, 0);
            }
            Bucket {
                entries: v.as_mut_ptr(),
                len: 0,
                cap: v.len(),
            }
        }));
        let buckets = &mut self.slots[..];
        let store = &mut self.ring;
        let cells = self.cells.as_mut_ptr();
        // neighbours: up, down, left, right, then the diagonals
        let offsets = [
            -(w as isize),
            w as isize,
            -1,
            1,
            -(w as isize) - 1,
            -(w as isize) + 1,
            w as isize - 1,
            w as isize + 1,
        ];
        let moves = if MOVES == FOUR { 4 } else { 8 };
        // SAFETY (the whole loop): `s`, `t` index `cells` (`at`); every queued cell is
        // interior to the padded copy, so x ± w ± 1 indexes it; bucket indices are masked
        // to the ring; a bucket's writes land below len + 8 ≤ len + SPARE ≤ cap (at most
        // eight per settled cell, and the invariant len + SPARE ≤ cap is restored after
        // each cell); the prefetch reads entry i + PREFETCH_AHEAD < len + SPARE ≤ cap of
        // initialised storage; the bucket being emptied gets no entries (every move lands
        // ≥ 1 bucket later, < ring later) and so is never grown while it is read.
        unsafe {
            (*cells.add(s)).d = 0.0;
            buckets[0].entries.write(s as u32);
            buckets[0].len = 1;
            let mut live = 1usize;
            let mut cur = 0usize;
            while live > 0 {
                let b = cur & mask;
                let Bucket { entries, len, cap } = *buckets.get_unchecked(b);
                debug_assert!(len + PREFETCH_AHEAD <= cap, "bucket {b}: {len} of {cap}");
                // software-pipelined: the next fresh cell's improving moves are found
                // before this one's are pushed, so the branches on this cell's moves
                // (their number varies and mispredicts) resolve on values already
                // computed, and a misprediction does not discard the next cell's work. The
                // next cell's mask may then be one cell stale: distances only fall, so a
                // stale mask can only claim too much, and each claimed move is re-checked
                // against the current distance before it is pushed.
                let mut pending = Settled::NONE;
                let mut i = 0;
                loop {
                    let mut next = Settled::NONE;
                    while i < len {
                        let ahead = *entries.add(i + PREFETCH_AHEAD) as usize;
                        prefetch_neighbourhood(cells.wrapping_add(ahead), w);
                        let x = *entries.add(i) as usize;
                        i += 1;
                        let gx = (*cells.add(x)).d;
                        if gx.is_sign_negative() {
                            continue; // settled from an earlier entry
                        }
                        (*cells.add(x)).d = -gx;
                        if x == t {
                            return true;
                        }
                        next = relax::<MOVES>(cells, x, gx, &offsets);
                        break;
                    }
                    if pending.push(cells, &offsets, buckets, inv_q, &mut live) {
                        grow_buckets(
                            store,
                            buckets,
                            cells,
                            pending.x,
                            &offsets[..moves],
                            inv_q,
                            b,
                        );
                    }
                    if next.x == usize::MAX {
                        break;
                    }
                    pending = next;
                }
                live -= len;
                buckets.get_unchecked_mut(b).len = 0;
                cur += 1;
            }
        }
        target.is_none()
    }
}

/// A settled cell of [`Dial::run_moves`] whose moves are still to be pushed: its padded
/// index, the moves that improved on the distances it read (bit k: move k), and their
/// candidate distances.
#[derive(Debug, Clone, Copy)]
struct Settled {
    x: usize,
    better: u32,
    cand: [f64; 8],
}

impl Settled {
    /// No cell.
    const NONE: Settled = Settled {
        x: usize::MAX,
        better: 0,
        cand: [INF; 8],
    };

    /// Pushes the claimed moves that still improve on their neighbour's distance (the
    /// claim may be one cell stale; see [`Dial::run_moves`]): writes the distance and
    /// appends the neighbour to the bucket ⌊d/q⌋ mod ring (`inv_q` = 1/q), counting each
    /// push in `live`. Returns whether some bucket was left with fewer than [`SPARE`] free
    /// slots.
    ///
    /// # Safety
    /// `x` is an interior cell of the padded copy at `cells` (rows `offsets`' `w` apart);
    /// `buckets` is a power of two of buckets, each with ≥ [`SPARE`] free slots, none the
    /// bucket being read (every move lands ≥ 1 and < ring buckets after it).
    #[inline(always)]
    unsafe fn push(
        &self,
        cells: *mut Cell,
        offsets: &[isize; 8],
        buckets: &mut [Bucket],
        inv_q: f64,
        live: &mut usize,
    ) -> bool {
        let mask = buckets.len() - 1;
        let mut short = false;
        let mut better = self.better;
        while better != 0 {
            let k = better.trailing_zeros() as usize;
            better &= better - 1;
            let y = self.x.wrapping_add_signed(offsets[k]);
            let d = self.cand[k];
            // SAFETY: x is interior, so y indexes the copy; the bucket index is masked to
            // the ring, and its ≥ SPARE ≥ 8 free slots take this cell's ≤ 8 entries
            unsafe {
                let cell = &mut *cells.add(y);
                if d < cell.d {
                    cell.d = d;
                    let key = bucket_key(d, inv_q);
                    let slot = buckets.get_unchecked_mut(key & mask);
                    let l = slot.len;
                    debug_assert!(l < slot.cap, "bucket {} full", key & mask);
                    slot.entries.add(l).write(y as u32);
                    slot.len = l + 1;
                    short |= l + 1 + SPARE > slot.cap;
                    *live += 1;
                }
            }
        }
        short
    }
}

/// Relaxes the moves of cell `x`, just settled at distance `gx`, under move rule `MOVES`:
/// each move's candidate distance and whether it improves on the neighbour's.
///
/// # Safety
/// `x` is an interior cell of the padded copy at `cells` whose rows are `offsets`' `w` apart.
#[inline(always)]
unsafe fn relax<const MOVES: u8>(
    cells: *const Cell,
    x: usize,
    gx: f64,
    offsets: &[isize; 8],
) -> Settled {
    const H: f64 = SQRT2 * 0.5;
    const HALF: [f64; 8] = [0.5, 0.5, 0.5, 0.5, H, H, H, H];
    let moves = if MOVES == FOUR { 4 } else { 8 };
    let mut cy = [0.0f64; 8];
    let mut dy = [0.0f64; 8];
    // SAFETY: x is interior, so x + offsets[k] indexes the copy
    let cx = unsafe { (*cells.add(x)).c };
    for k in 0..moves {
        let y = unsafe { cells.add(x.wrapping_add_signed(offsets[k])) };
        (cy[k], dy[k]) = unsafe { ((*y).c, (*y).d) };
    }
    let mut cand = [INF; 8];
    for k in 0..moves {
        // the generic search's expression, len·½·(c + c′), for equal sums
        cand[k] = gx + HALF[k] * (cx + cy[k]);
    }
    // under FOUR the diagonals' candidates stay +∞ and never improve
    let mut better = improving(&cand, &dy);
    if MOVES == CORNER_TESTS {
        // a diagonal only past two free cells
        let free = |k: usize| (cy[k] < INF) as u32;
        better &= 0b1111
            | (free(0) & free(2)) << 4
            | (free(0) & free(3)) << 5
            | (free(1) & free(2)) << 6
            | (free(1) & free(3)) << 7;
    }
    Settled { x, better, cand }
}

/// The moves whose candidate improves on the neighbour's distance, bit k for move k:
/// `cand[k] < dy[k]` (false with a NaN, as the comparison is).
#[inline(always)]
fn improving(cand: &[f64; 8], dy: &[f64; 8]) -> u32 {
    #[cfg(target_arch = "x86_64")]
    {
        // SSE2, part of every x86-64: four packed comparisons and their sign masks (the
        // scalar form compiles to eight compare-and-set sequences)
        use std::arch::x86_64::{_mm_cmplt_pd, _mm_loadu_pd, _mm_movemask_pd};
        let mut better = 0u32;
        for j in 0..4 {
            // SAFETY: 2j + 1 < 8, inside both arrays; SSE2 is always present on x86-64
            let lane = unsafe {
                let c = _mm_loadu_pd(cand.as_ptr().add(2 * j));
                let d = _mm_loadu_pd(dy.as_ptr().add(2 * j));
                _mm_movemask_pd(_mm_cmplt_pd(c, d)) as u32
            };
            better |= lane << (2 * j);
        }
        better
    }
    #[cfg(not(target_arch = "x86_64"))]
    improving_scalar(cand, dy)
}

/// [`improving`] written lane by lane (what it compiles to off x86-64, and its test oracle).
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
#[inline(always)]
fn improving_scalar(cand: &[f64; 8], dy: &[f64; 8]) -> u32 {
    let mut better = 0u32;
    for k in 0..8 {
        better |= ((cand[k] < dy[k]) as u32) << k;
    }
    better
}

/// A bucket of [`Dial::run_moves`]'s ring as the loop sees it: entries `entries[..len]`,
/// initialised storage `entries[..cap]` (a `Vec<u32>` of `Dial::ring` kept at length `cap`).
#[derive(Debug, Clone, Copy)]
struct Bucket {
    entries: *mut u32,
    len: usize,
    cap: usize,
}

// SAFETY: a `Bucket`'s pointer is dereferenced only inside `Dial::run_moves`, which first
// sets it from the `Vec` of `Dial::ring` that the same `&mut Dial` owns; a `Dial` sent or
// shared between threads (or cloned) carries stale pointers that nothing reads.
unsafe impl Send for Bucket {}
unsafe impl Sync for Bucket {}

/// The bucket key ⌊d/q⌋ of distance `d` (`inv_q` = 1/q), before it is taken mod the ring.
///
/// # Safety
/// `d` is finite and ≥ 0: then d/q < 2⁴⁸ (at most 2³² cells, each move < 2¹⁶ q), exact in
/// i64, whose conversion is one instruction where usize's is a saturating sequence.
#[inline(always)]
unsafe fn bucket_key(d: f64, inv_q: f64) -> usize {
    // SAFETY: finite, ≥ 0 and < 2⁴⁸ by the caller's guarantee, so in range of i64
    unsafe { (d * inv_q).to_int_unchecked::<i64>() as usize }
}

/// Free slots every bucket keeps past its end between settled cells: at least the eight
/// entries one settled cell writes, and the prefetch distance.
const SPARE: usize = 8;
const _: () = assert!(SPARE >= 8 && SPARE >= PREFETCH_AHEAD);

/// Restores len + [`SPARE`] ≤ cap for every bucket that settled cell `x` pushed into (the
/// buckets of its neighbours' tentative distances), doubling their storage; never the
/// bucket `reading`, which is being emptied (it gets no entries, so it never needs to).
///
/// # Safety
/// `x` is an interior cell of the padded copy at `cells`, and every `buckets[b]` describes
/// `store[b]` (its pointer, its length as `cap`).
#[cold]
#[inline(never)]
unsafe fn grow_buckets(
    store: &mut [Vec<u32>],
    buckets: &mut [Bucket],
    cells: *const Cell,
    x: usize,
    offsets: &[isize],
    inv_q: f64,
    reading: usize,
) {
    let mask = buckets.len() - 1;
    for &o in offsets {
        // SAFETY: x is interior, so x + o indexes the copy
        let d = unsafe { (*cells.add(x.wrapping_add_signed(o))).d };
        if !(0.0..INF).contains(&d) {
            continue; // settled, the border, blocked or unreached: not queued by x
        }
        // SAFETY: d is a tentative distance, finite and ≥ 0
        let b = unsafe { bucket_key(d, inv_q) } & mask;
        let slot = &mut buckets[b];
        if b != reading && slot.len + SPARE > slot.cap {
            let v = &mut store[b];
            v.resize(2 * v.len(), 0);
            (slot.entries, slot.cap) = (v.as_mut_ptr(), v.len());
        }
    }
}

/// Asks the cache for the 3×3 neighbourhood of padded cell `z` (three runs of 48 bytes,
/// each in at most two cache lines), which the search will read a few entries later: the
/// order cells leave a bucket in is far from memory order, and without it each settled
/// cell waits on its rows' cache misses (1024², one-to-all: about 18 % of the time).
#[inline(always)]
fn prefetch_neighbourhood(z: *const Cell, w: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        for row in [
            z.wrapping_sub(w + 1),
            z.wrapping_sub(1),
            z.wrapping_add(w - 1),
        ] {
            let row = row as *const i8;
            // SAFETY: prefetching is a hint with no memory effect, valid at any address
            // (the pointers are formed with wrapping arithmetic, never dereferenced).
            unsafe {
                _mm_prefetch(row, _MM_HINT_T0);
                _mm_prefetch(row.wrapping_add(40), _MM_HINT_T0);
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (z, w);
}

/// The moves from cell `x` as (neighbour, len·½): inside the grid, under the connectivity,
/// and (without corner cutting) diagonals only past two free cells. Blocked neighbours are
/// included: their cost +∞ makes every relaxation of them fail.
fn legal_moves<'a>(
    p: &'a Shape,
    cost: &'a impl Fn(usize) -> f64,
    x: usize,
) -> impl Iterator<Item = (usize, f64)> + 'a {
    const EIGHT: [(isize, isize); 8] = [
        (-1, 0),
        (1, 0),
        (0, -1),
        (0, 1),
        (-1, -1),
        (-1, 1),
        (1, -1),
        (1, 1),
    ];
    let (rows, cols) = (p.rows, p.cols);
    let k = if p.eight { 8 } else { 4 };
    let (r, c) = (x / cols, x % cols);
    EIGHT[..k].iter().filter_map(move |&(dr, dc)| {
        let (r2, c2) = (r as isize + dr, c as isize + dc);
        if r2 < 0 || c2 < 0 || r2 as usize >= rows || c2 as usize >= cols {
            return None;
        }
        let (r2, c2) = (r2 as usize, c2 as usize);
        let diag = dr != 0 && dc != 0;
        if diag && !p.corner_cutting && (cost(r2 * cols + c) == INF || cost(r * cols + c2) == INF) {
            return None;
        }
        Some((r2 * cols + c2, if diag { SQRT2 * 0.5 } else { 0.5 }))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The packed comparison is the lane-by-lane one, on the values the search meets
    /// (finite, +∞, closed −d, the source's −0) and on NaN.
    #[test]
    fn improving_equals_the_scalar_comparison() {
        let values = [0.0, -0.0, 1.0, -1.0, 2.5, 1e300, -3.0, INF, f64::NAN];
        let mut rng = crate::rng::Rng(7);
        for _ in 0..20_000 {
            let mut pick = || values[(rng.uniform() * values.len() as f64) as usize % values.len()];
            let cand: [f64; 8] = std::array::from_fn(|_| pick());
            let dy: [f64; 8] = std::array::from_fn(|_| pick());
            assert_eq!(
                improving(&cand, &dy),
                improving_scalar(&cand, &dy),
                "{cand:?} < {dy:?}"
            );
        }
    }
}
