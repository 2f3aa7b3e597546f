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
//! * one `f64` per cell, with "closed" as its sign bit (−d): a closed neighbour fails
//!   `d < dist[y]` by itself, so relaxing needs no separate state;
//! * interior cells (not on the border) read their 3×3 costs and distances as three
//!   3-element rows, with no per-neighbour bounds tests, and compute the eight candidates
//!   together into a bit mask; border cells take the general path;
//! * the column from a multiply (Lemire's fastmod) instead of a division;
//! * no generation stamps: the cells touched by a search are reset by the next one (the
//!   whole array when it touched most of it).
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

/// Reusable buffers of the bucketed search (inside [`super::GridSearch`]).
#[derive(Debug, Clone, Default)]
pub(super) struct Dial {
    /// Tentative (≥ 0) or final (stored as −d; the source −0) distance per cell; +∞ unreached.
    dist: Vec<f64>,
    /// Cells reached by the last search (when it did not reach most of the map).
    touched: Vec<u32>,
    /// The last search may have reached any cell.
    touched_all: bool,
    /// The bucket ring (a power of two of buckets).
    ring: Vec<Vec<u32>>,
}

impl Dial {
    /// The distance of cell `x` found by the last search (+∞ when unreached).
    #[inline]
    pub(super) fn dist(&self, x: usize) -> f64 {
        self.dist[x].abs()
    }

    /// The optimal path from the last search's source to the settled cell `t`, as cell
    /// indices from the source, read back from the distances (no parent array is kept):
    /// from each cell, a settled neighbour y whose relaxation gave exactly its distance,
    /// fl(g_y + len·½·(c_y + c_x)) = g_x. One exists (the cell's parent); distances fall
    /// strictly along the way (every move costs ≥ the cheapest cell, far above the rounding
    /// of distances of at most 2³² cells × 2¹⁶ × that), so the walk ends at the source.
    pub(super) fn path_to(&self, p: &Shape, cost: &[f64], t: usize) -> Vec<usize> {
        let mut path = vec![t];
        let mut x = t;
        while self.dist[x] != 0.0 {
            let gx = -self.dist[x];
            let cx = cost[x];
            x = legal_moves(p, cost, x)
                .find(|&(y, half)| {
                    let gy = -self.dist[y];
                    self.dist[y].is_sign_negative() && gy < gx && gy + half * (cost[y] + cx) == gx
                })
                .expect("a settled cell has a settled predecessor")
                .0;
            path.push(x);
        }
        path.reverse();
        path
    }

    fn reset(&mut self, n: usize) {
        if self.dist.len() != n {
            self.dist = vec![INF; n];
        } else if self.touched_all {
            self.dist.fill(INF);
        } else {
            for &x in &self.touched {
                self.dist[x as usize] = INF;
            }
        }
        self.touched.clear();
        self.touched_all = false;
    }

    /// Dijkstra from `s` (stopping when `target` is settled), for passable costs in
    /// `[floor, ceiling]`; returns whether the target was reached (`true` without one).
    /// Needs `floor > 0` finite and √2·ceiling/(0.999·floor) + 2 ≤ 2¹⁶ (the caller checks).
    pub(super) fn search(
        &mut self,
        p: &Shape,
        cost: &[f64],
        s: usize,
        target: Option<usize>,
        floor: f64,
        ceiling: f64,
    ) -> bool {
        let (rows, cols) = (p.rows, p.cols);
        let n = rows * cols;
        self.reset(n);
        // one-to-all touches every reachable cell: reset the whole array next time; so does
        // a one-to-one search once it has touched a quarter of the map
        let mut track = target.is_some();
        let most = n / 4;
        let span = ((SQRT2 * ceiling / (0.999 * floor)).ceil() + 2.0) as usize;
        let ring = span.next_power_of_two();
        let mask = ring - 1;
        if self.ring.len() != ring {
            self.ring = vec![Vec::new(); ring];
        }
        self.ring.iter_mut().for_each(Vec::clear);
        let inv_q = 1.0 / (0.999 * floor);
        let (eight, cut) = (p.eight, p.corner_cutting);
        let w = cols;
        // Lemire's fastmod: x mod cols = ((m·x mod 2⁶⁴)·cols) >> 64 for x < 2³²
        let fm = u64::MAX / cols as u64 + 1;
        // the whole array is reset next time unless the touched list stays complete
        self.touched_all = true;
        let Dial {
            dist,
            touched,
            touched_all,
            ring: buckets,
        } = self;
        let dist = &mut dist[..];
        dist[s] = 0.0;
        if track {
            touched.push(s as u32);
        }
        buckets[0].push(s as u32);
        let mut live = 1usize;
        let mut cur = 0usize;
        while live > 0 {
            let mut bucket = std::mem::take(&mut buckets[cur & mask]);
            for &xu in &bucket {
                live -= 1;
                let x = xu as usize;
                let gx = dist[x];
                if gx.is_sign_negative() {
                    continue; // settled from an earlier entry
                }
                dist[x] = -gx;
                if Some(x) == target {
                    bucket.clear();
                    buckets[cur & mask] = bucket;
                    *touched_all = !track;
                    return true;
                }
                let cx = cost[x];
                let c = (((fm.wrapping_mul(x as u64)) as u128 * cols as u128) >> 64) as usize;
                // y improves to d: record it and file it under its key
                macro_rules! improve {
                    ($y:expr, $d:expr) => {{
                        let (y, d): (usize, f64) = ($y, $d);
                        if track && dist[y] == INF {
                            touched.push(y as u32);
                            track = touched.len() < most;
                        }
                        dist[y] = d;
                        buckets[((d * inv_q) as usize) & mask].push(y as u32);
                        live += 1;
                    }};
                }
                if x >= w && x + w < n && c > 0 && c + 1 < cols {
                    let cu: &[f64; 3] = cost[x - w - 1..x - w + 2].try_into().expect("3");
                    let cm: &[f64; 3] = cost[x - 1..x + 2].try_into().expect("3");
                    let cd: &[f64; 3] = cost[x + w - 1..x + w + 2].try_into().expect("3");
                    let du: [f64; 3] = dist[x - w - 1..x - w + 2].try_into().expect("3");
                    let dm: [f64; 3] = dist[x - 1..x + 2].try_into().expect("3");
                    let dd: [f64; 3] = dist[x + w - 1..x + w + 2].try_into().expect("3");
                    // neighbours: up, down, left, right, then the diagonals
                    const H: f64 = SQRT2 * 0.5;
                    let half = [0.5, 0.5, 0.5, 0.5, H, H, H, H];
                    let cy = [cu[1], cd[1], cm[0], cm[2], cu[0], cu[2], cd[0], cd[2]];
                    let dy = [du[1], dd[1], dm[0], dm[2], du[0], du[2], dd[0], dd[2]];
                    let at = [
                        x - w,
                        x + w,
                        x - 1,
                        x + 1,
                        x - w - 1,
                        x - w + 1,
                        x + w - 1,
                        x + w + 1,
                    ];
                    let mut cand = [0.0f64; 8];
                    let mut better = 0u32;
                    for i in 0..8 {
                        // the generic search's expression, len·½·(c + c′), for equal sums
                        let d = gx + half[i] * (cx + cy[i]);
                        cand[i] = d;
                        better |= ((d < dy[i]) as u32) << i;
                    }
                    let allowed = if !eight {
                        0b1111
                    } else if cut {
                        0xff
                    } else {
                        let (u, dn, l, r) = (cu[1] < INF, cd[1] < INF, cm[0] < INF, cm[2] < INF);
                        0b1111
                            | ((u && l) as u32) << 4
                            | ((u && r) as u32) << 5
                            | ((dn && l) as u32) << 6
                            | ((dn && r) as u32) << 7
                    };
                    let mut m = better & allowed;
                    while m != 0 {
                        let i = m.trailing_zeros() as usize;
                        m &= m - 1;
                        improve!(at[i], cand[i]);
                    }
                } else {
                    for (y, half) in legal_moves(p, cost, x) {
                        let d = gx + half * (cx + cost[y]);
                        if d < dist[y] {
                            improve!(y, d);
                        }
                    }
                }
            }
            bucket.clear();
            buckets[cur & mask] = bucket;
            cur += 1;
        }
        *touched_all = !track;
        target.is_none()
    }
}

/// The moves from cell `x` as (neighbour, len·½): inside the grid, under the connectivity,
/// and (without corner cutting) diagonals only past two free cells. Blocked neighbours are
/// included: their cost +∞ makes every relaxation of them fail.
fn legal_moves<'a>(
    p: &'a Shape,
    cost: &'a [f64],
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
        if diag && !p.corner_cutting && (cost[r2 * cols + c] == INF || cost[r * cols + c2] == INF) {
            return None;
        }
        Some((r2 * cols + c2, if diag { SQRT2 * 0.5 } else { 0.5 }))
    })
}
