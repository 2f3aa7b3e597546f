//! A monotone radix heap over `u64` keys (Ahuja, Mehlhorn, Orlin & Tarjan 1990).
//!
//! Dijkstra and A* with a consistent heuristic extract keys in non-decreasing order, which
//! is all a radix heap needs. Non-negative `f64` values keep their order when read as `u64`
//! bit patterns, so float distances are used directly as keys. Push is O(1); pop is
//! amortised O(log C) with C the key range, and touches memory sequentially.

/// Min-heap of `(key, value)` with monotone extraction: a pushed key must be ≥ the last
/// popped key (smaller keys are raised to it, which only matters at the level of rounding).
#[derive(Debug, Clone)]
pub struct RadixHeap {
    buckets: Vec<Vec<(u64, u32)>>,
    /// Bit i set ⇔ bucket i is non-empty.
    nonempty: u128,
    last: u64,
    len: usize,
}

impl Default for RadixHeap {
    fn default() -> Self {
        RadixHeap {
            buckets: (0..65).map(|_| Vec::new()).collect(),
            nonempty: 0,
            last: 0,
            len: 0,
        }
    }
}

#[inline]
fn bucket(key: u64, last: u64) -> usize {
    (64 - (key ^ last).leading_zeros()) as usize
}

impl RadixHeap {
    /// Empties the heap (keeping its allocations) and resets the monotone floor to 0.
    pub fn clear(&mut self) {
        for b in &mut self.buckets {
            b.clear();
        }
        self.nonempty = 0;
        self.last = 0;
        self.len = 0;
    }
    /// Number of stored entries.
    pub fn len(&self) -> usize {
        self.len
    }
    /// Whether the heap is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Inserts `value` with priority `key`.
    #[inline]
    pub fn push(&mut self, key: u64, value: u32) {
        let key = key.max(self.last);
        let b = bucket(key, self.last);
        self.buckets[b].push((key, value));
        self.nonempty |= 1 << b;
        self.len += 1;
    }
    /// Removes an entry with the smallest key.
    #[inline]
    pub fn pop(&mut self) -> Option<(u64, u32)> {
        if self.len == 0 {
            return None;
        }
        if self.nonempty & 1 == 0 {
            let i = self.nonempty.trailing_zeros() as usize;
            let mut moved = std::mem::take(&mut self.buckets[i]);
            self.nonempty &= !(1 << i);
            let min = moved.iter().map(|e| e.0).min().unwrap();
            self.last = min;
            for &(k, v) in &moved {
                let b = bucket(k, min);
                self.buckets[b].push((k, v));
                self.nonempty |= 1 << b;
            }
            // hand the allocation back to bucket i (every entry moved to a lower bucket)
            moved.clear();
            self.buckets[i] = moved;
        }
        self.len -= 1;
        let e = self.buckets[0].pop();
        if self.buckets[0].is_empty() {
            self.nonempty &= !1;
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::RadixHeap;
    /// Pops come out in key order, and what comes out is exactly what went in: the sorted
    /// popped (key, value) pairs equal the sorted pushed ones (nothing dropped or doubled).
    #[test]
    fn pops_in_order_and_returns_every_entry_once() {
        let mut h = RadixHeap::default();
        let mut s = 12345u64;
        let mut pushed = Vec::new();
        let mut popped = Vec::new();
        let mut last = 0;
        for round in 0..2000u32 {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
            let k = last + (s >> 40);
            h.push(k, round);
            pushed.push((k, round));
            if round % 3 == 0 {
                let (k, v) = h.pop().unwrap();
                assert!(k >= last);
                last = k;
                popped.push((k, v));
            }
        }
        while let Some((k, v)) = h.pop() {
            assert!(k >= last);
            last = k;
            popped.push((k, v));
        }
        assert!(h.is_empty());
        pushed.sort_unstable();
        popped.sort_unstable();
        assert_eq!(pushed, popped);
    }
}

/// A monotone priority queue over integer keys, as the grid search needs it.
pub trait MonotoneQueue {
    /// Inserts `value` at `key` (≥ the last popped key).
    fn push(&mut self, key: u64, value: u32);
    /// Removes an entry with the smallest key.
    fn pop(&mut self) -> Option<(u64, u32)>;
}

impl MonotoneQueue for RadixHeap {
    #[inline]
    fn push(&mut self, key: u64, value: u32) {
        RadixHeap::push(self, key, value)
    }
    #[inline]
    fn pop(&mut self) -> Option<(u64, u32)> {
        RadixHeap::pop(self)
    }
}

/// Dial's bucket queue on a ring of `span` buckets: valid when every live key lies in
/// `[last popped, last popped + span)`, which holds for Dijkstra when keys are distances in
/// units of at most the cheapest edge and `span` exceeds the largest edge in those units.
/// Push and pop are O(1) (pop scans at most `span` empty buckets).
#[derive(Debug, Clone, Default)]
pub struct BucketQueue {
    buckets: Vec<Vec<u32>>,
    /// The ring's length − 1 (a power of two − 1: a bucket is `key & mask`).
    mask: u64,
    current: u64,
    len: usize,
}

impl BucketQueue {
    /// Empties the queue and sizes the ring to at least `span` buckets (the next power of
    /// two; allocations are kept).
    pub fn reset(&mut self, span: usize) {
        let span = span.max(1).next_power_of_two();
        for b in &mut self.buckets {
            b.clear();
        }
        if self.buckets.len() != span {
            self.buckets.resize_with(span, Vec::new);
        }
        self.mask = span as u64 - 1;
        self.current = 0;
        self.len = 0;
    }
}

impl MonotoneQueue for BucketQueue {
    #[inline]
    fn push(&mut self, key: u64, value: u32) {
        debug_assert!(key >= self.current && key <= self.current + self.mask);
        self.buckets[(key & self.mask) as usize].push(value);
        self.len += 1;
    }
    #[inline]
    fn pop(&mut self) -> Option<(u64, u32)> {
        if self.len == 0 {
            return None;
        }
        loop {
            let b = &mut self.buckets[(self.current & self.mask) as usize];
            if let Some(v) = b.pop() {
                self.len -= 1;
                return Some((self.current, v));
            }
            self.current += 1;
        }
    }
}
