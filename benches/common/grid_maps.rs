//! The grid maps the planner benchmarks run on, shared by `benches/planners.rs` (criterion)
//! and `examples/grid_cases_timing.rs` (minimum of N runs, to compare two builds).

#![allow(dead_code)] // each includer uses part of it

/// An n × n map of costs uniform in [1, 10), from a seeded LCG.
pub fn random_costs(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n * n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            1.0 + 9.0 * ((s >> 11) as f64 / (1u64 << 53) as f64)
        })
        .collect()
}

/// The MovingAI `arena` map (49², '.' passable) tiled `k` × `k` times with each tile's
/// outer wall opened into a corridor between tiles, its passable cells costed by
/// `passable(i)` and the rest blocked; `tests/data/movingai/arena.map`.
pub fn tiled_arena(k: usize, mut passable: impl FnMut(usize) -> f64) -> (usize, usize, Vec<f64>) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/movingai/arena.map");
    let text = std::fs::read_to_string(path).expect("tests/data/movingai/arena.map");
    let rows: Vec<&[u8]> = text
        .lines()
        .skip_while(|l| l.trim() != "map")
        .skip(1)
        .map(str::as_bytes)
        .collect();
    let (h, w) = (rows.len(), rows[0].len());
    let (big_h, big_w) = (h * k, w * k);
    let cost = (0..big_h * big_w)
        .map(|i| {
            let (r, c) = (i / big_w, i % big_w);
            let (tr, tc) = (r % h, c % w);
            // the map's own walls (its outer ring) open into corridors joining the tiles
            let ring = tr == 0 || tc == 0 || tr == h - 1 || tc == w - 1;
            if ring || rows[tr][tc] == b'.' {
                passable(i)
            } else {
                f64::INFINITY
            }
        })
        .collect();
    (big_h, big_w, cost)
}

/// The maps of the one-to-one benchmarks, as (name, rows, cols, costs), each the kind one of
/// the grid planner's searches is for: uniform costs (A* with the octile heuristic), random costs spanning 1–10⁶ (the
/// radix heap: the bucket ring would be too long), random costs spanning 1–20 000 (the
/// bucketed Dijkstra on a ring of 2¹⁵ buckets, nearly all empty at any time: what a
/// loss-augmented cost map with a small floor gives; a search that walks the whole ring
/// per bucket is quadratic here), and mazes, the MovingAI `arena` map
/// tiled 21 × 21 (1 029²) with random costs in [1, 10] (the bucketed
/// Dijkstra) and with uniform costs (A*). Queries join two passable cells near opposite
/// corners.
pub fn grid_cases() -> Vec<(&'static str, usize, usize, Vec<f64>)> {
    let n = 1024;
    let random = random_costs(n, 7);
    let mut cases: Vec<(&'static str, usize, usize, Vec<f64>)> = vec![
        ("uniform_1024", n, n, vec![1.0; n * n]),
        (
            "wide_range_1024",
            n,
            n,
            random
                .iter()
                .map(|&c| 10f64.powf(6.0 * (c - 1.0) / 9.0))
                .collect(),
        ),
        (
            "long_ring_1024",
            n,
            n,
            random
                .iter()
                .map(|&c| 1.0 + 19_999.0 * ((c - 1.0) / 9.0).powi(3))
                .collect(),
        ),
    ];
    let (h, w, maze) = tiled_arena(21, |i| random[i % random.len()]);
    cases.push(("arena_maze_random_1029", h, w, maze));
    let (h, w, maze) = tiled_arena(21, |_| 1.0);
    cases.push(("arena_maze_uniform_1029", h, w, maze));
    cases
}
