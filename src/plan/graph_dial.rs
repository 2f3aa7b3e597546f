//! One-to-all Dijkstra over compressed rows on Dial's buckets: what
//! [`super::GraphPlanner::distances`] and the landmarks of A* ([`super::Landmarks`]) run
//! when the costs' range keeps the bucket ring short (finite costs within a factor 2¹⁶ of
//! each other, [`dial_ring`]).
//!
//! Keys are distances in units of q = 0.999·(cheapest edge): every edge costs ≥ 1.001 q, so
//! an edge out of a node in bucket k lands in bucket k + 1 or later. Hence the bucket being
//! emptied never grows (a plain list), and no node in a bucket can improve another in it:
//! every node popped is final, whatever the order (Dial 1969). What makes it fast against
//! the generic label-setting search:
//!
//! * one 8-byte word per node, its distance, "settled" as its sign bit (−d; the source −0):
//!   a settled head fails `d < dist[v]` by itself, so relaxing reads and writes one word
//!   and no parent is kept (a one-to-all search is asked for distances);
//! * the row of a node (heads and costs in row order) read as two sequential runs;
//! * the distance and row bounds of the node a few bucket entries ahead prefetched (the
//!   order nodes leave a bucket is far from memory order).
//!
//! Distances equal the generic search's bit for bit: each is the minimum over its settled
//! in-neighbours u of fl(d_u + c(u → v)), whatever the order they settle in.

use super::radix_heap::RadixHeap;

/// Dial's bucket ring for finite edge costs in `[floor, ceiling]`: (buckets, bucket width
/// 0.999·floor) when the ring needs at most 2¹⁶ buckets — two labels of one bucket then
/// differ by less than any edge, so neither can improve the other — else `None` (the radix
/// heap).
pub(super) fn dial_ring(floor: f64, ceiling: f64) -> Option<(usize, f64)> {
    if !floor.is_finite() {
        return None;
    }
    let width = 0.999 * floor;
    let span = (ceiling / width).ceil() + 2.0;
    (span <= (1 << 16) as f64).then_some((span as usize, width))
}

/// The distances from `source` to every node over `rows` (+∞ where no route leads), for
/// finite costs in `[floor, ceiling]`: [`one_to_all`] on Dial's buckets when [`dial_ring`]
/// allows, else Dijkstra on the radix heap (exact keys: the distances' bit patterns).
/// `ring` holds the buckets between searches.
pub(super) fn settle_all(
    rows: Rows<'_>,
    source: usize,
    (floor, ceiling): (f64, f64),
    ring: &mut Vec<Vec<u32>>,
) -> Vec<f64> {
    let mut dist = Vec::new();
    if let Some(r) = dial_ring(floor, ceiling) {
        one_to_all(rows, source, r, &mut dist, ring);
        return dist;
    }
    let Rows {
        offsets,
        ends,
        costs,
    } = rows;
    let n = offsets.len() - 1;
    dist.resize(n, f64::INFINITY);
    let mut settled = vec![false; n];
    dist[source] = 0.0;
    let mut q = RadixHeap::default();
    q.push(0.0f64.to_bits(), source as u32);
    while let Some((_, u)) = q.pop() {
        let u = u as usize;
        if settled[u] {
            continue;
        }
        settled[u] = true;
        let du = dist[u];
        for i in offsets[u] as usize..offsets[u + 1] as usize {
            let v = ends[i] as usize;
            let dv = du + costs[i];
            if dv < dist[v] && !settled[v] {
                dist[v] = dv;
                q.push(dv.to_bits(), v as u32);
            }
        }
    }
    dist
}

/// How many bucket entries ahead the search prefetches a node's distance and row bounds.
const PREFETCH_AHEAD: usize = 4;

/// Compressed rows to search: node u's edges are `offsets[u]..offsets[u + 1]`, each to
/// `ends[i]` at cost `costs[i]` (> 0, or +∞ for an edge that may not be used).
#[derive(Debug, Clone, Copy)]
pub(super) struct Rows<'a> {
    pub offsets: &'a [u32],
    pub ends: &'a [u32],
    pub costs: &'a [f64],
}

/// The distances from `source` to every node (+∞ where no route leads) into `dist`
/// (resized to the node count), on a ring of at least `span` buckets of `width` (from
/// [`dial_ring`]; `ring` is reused between searches).
pub(super) fn one_to_all(
    rows: Rows<'_>,
    source: usize,
    (span, width): (usize, f64),
    dist: &mut Vec<f64>,
    ring: &mut Vec<Vec<u32>>,
) {
    let Rows {
        offsets,
        ends,
        costs,
    } = rows;
    let n = offsets.len() - 1;
    debug_assert_eq!(ends.len(), costs.len());
    dist.clear();
    crate::mem::reserve_huge(dist, n);
    dist.resize(n, f64::INFINITY);
    let size = span.max(1).next_power_of_two();
    if ring.len() != size {
        ring.resize_with(size, Vec::new);
    }
    ring.iter_mut().for_each(Vec::clear);
    let mask = size - 1;
    let inv_q = 1.0 / width;
    let dist = &mut dist[..];
    dist[source] = 0.0;
    ring[0].push(source as u32);
    let mut live = 1usize;
    let mut cur = 0usize;
    while live > 0 {
        let mut bucket = std::mem::take(&mut ring[cur & mask]);
        for (k, &u) in bucket.iter().enumerate() {
            // three stages, so that each waits on lines the one before asked for: the
            // node's distance and row bounds, then its row, then its heads' distances
            if let Some(&a) = bucket.get(k + 2 * PREFETCH_AHEAD) {
                prefetch(&dist[a as usize]);
                prefetch(&offsets[a as usize]);
            }
            if let Some(&b) = bucket.get(k + PREFETCH_AHEAD) {
                let lo = offsets[b as usize] as usize;
                if lo < ends.len() {
                    prefetch(&ends[lo]);
                    prefetch(&costs[lo]);
                }
            }
            if let Some(&c) = bucket.get(k + PREFETCH_AHEAD / 2) {
                let c = c as usize;
                let (lo, hi) = (offsets[c] as usize, offsets[c + 1] as usize);
                for &v in &ends[lo..hi] {
                    prefetch(&dist[v as usize]);
                }
            }
            live -= 1;
            let u = u as usize;
            let du = dist[u];
            if du.is_sign_negative() {
                continue; // settled from an earlier entry
            }
            dist[u] = -du;
            let (lo, hi) = (offsets[u] as usize, offsets[u + 1] as usize);
            for (&v, &c) in ends[lo..hi].iter().zip(&costs[lo..hi]) {
                let v = v as usize;
                let dv = du + c;
                // settled heads (negative) and +∞ edges never improve
                if dv < dist[v] {
                    dist[v] = dv;
                    // dv/q < 2⁴⁸ (< 2³² nodes, each edge < 2¹⁶ q): exact in i64, whose
                    // conversion is one instruction where usize's is a saturating sequence
                    ring[((dv * inv_q) as i64 as usize) & mask].push(v as u32);
                    live += 1;
                }
            }
        }
        bucket.clear();
        ring[cur & mask] = bucket;
        cur += 1;
    }
    dist.iter_mut().for_each(|d| *d = d.abs());
}

/// Asks the cache for the line holding `x` (a hint: no memory effect).
#[inline(always)]
fn prefetch<T>(x: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        // SAFETY: prefetching is a hint with no memory effect; the address is a reference's.
        unsafe { _mm_prefetch(x as *const T as *const i8, _MM_HINT_T0) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = x;
}
