//! Minimum-of-N timing of the grid planner on a 1024² map with costs in [1, 10]: one-to-all
//! (`cost_to_go`) and corner-to-corner (`shortest_path`), on one thread. On a shared,
//! noisy machine the minimum over many runs moves far less between rounds than criterion's
//! mean, so this is how BENCHMARKS.md compares two builds of the search: build this example
//! at each commit, copy the binaries, and run them alternately, e.g.
//!
//! ```text
//! cargo build --release --example grid_timing && cp target/release/examples/grid_timing /tmp/new
//! for i in 1 2 3 4; do taskset -c 1 /tmp/old 25 0; taskset -c 1 /tmp/new 25 0; done
//! ```
//!
//! Arguments: runs (default 25), the share of blocked cells (default 0: the open map) and
//! the side of the square map (default 1024; a small side, whose search fits the caches,
//! tells time spent waiting on memory from time spent computing).

use mmp::plan::{GridPlanner, GridSearch};
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let runs: usize = args
        .next()
        .map_or(25, |s| s.parse().expect("runs: a count"));
    let blocked: f64 = args
        .next()
        .map_or(0.0, |s| s.parse().expect("blocked: a share"));
    let n: usize = args
        .next()
        .map_or(1024, |s| s.parse().expect("side: a count of cells"));
    let mut rng = mmp::rng::Rng(42);
    let mut cost: Vec<f64> = (0..n * n)
        .map(|_| {
            if rng.uniform() < blocked {
                f64::INFINITY
            } else {
                1.0 + 9.0 * rng.uniform()
            }
        })
        .collect();
    (cost[0], cost[n * n - 1]) = (1.0, 1.0);
    let planner = GridPlanner::new(n, n);
    let mut ws = GridSearch::new(n * n);
    let (mut all, mut one) = (Vec::new(), Vec::new());
    let mut checksum = 0.0;
    for _ in 0..runs {
        let t = Instant::now();
        let to_go = planner.cost_to_go(&cost, (0, 0), &mut ws).unwrap();
        all.push(t.elapsed().as_secs_f64() * 1e3);
        checksum += to_go.iter().filter(|d| d.is_finite()).sum::<f64>() * 1e-9;
        let t = Instant::now();
        match planner.shortest_path(&cost, (0, 0), (n - 1, n - 1), &mut ws) {
            Ok(path) => checksum += path.cost,
            Err(e) => eprintln!("corner to corner: {e}"),
        }
        one.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let summary = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        format!(
            "min {:.2} p25 {:.2} median {:.2} ms",
            v[0],
            v[v.len() / 4],
            v[v.len() / 2]
        )
    };
    println!(
        "one-to-all {} | corner to corner {} (checksum {checksum:.3})",
        summary(&mut all),
        summary(&mut one)
    );
}
