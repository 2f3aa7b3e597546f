//! Minimum-of-N timing of every one-to-one case of `benches/planners.rs` (`grid_cases` and
//! `grid_shortest_path`: uniform costs, wide cost ranges, a long bucket ring, mazes from the
//! MovingAI map, random costs from 256² to 4096²), one thread: the check that a change to
//! a grid search is no slower anywhere. Build it at two commits, copy the binaries and run
//! them alternately, as with `examples/grid_timing.rs`:
//!
//! ```text
//! cargo build --release --example grid_cases_timing
//! cp target/release/examples/grid_cases_timing /tmp/new
//! for i in 1 2 3; do taskset -c 1 /tmp/old 9; taskset -c 1 /tmp/new 9; done
//! ```
//!
//! Argument: runs per case (default 9; the 4096² case runs a third as often, at least 3).

#[path = "../benches/common/grid_maps.rs"]
mod grid_maps;

use mmp::plan::{GridPlanner, GridSearch};
use std::time::Instant;

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .map_or(9, |s| s.parse().expect("runs: a count"));
    let mut cases = grid_maps::grid_cases();
    for n in [256usize, 1024, 4096] {
        let name = match n {
            256 => "corner_to_corner_256",
            1024 => "corner_to_corner_1024",
            _ => "corner_to_corner_4096",
        };
        cases.push((name, n, n, grid_maps::random_costs(n, 42)));
    }
    let mut line = Vec::new();
    for (name, rows, cols, cost) in cases {
        let planner = GridPlanner::new(rows, cols);
        let free = |i: usize| cost[i].is_finite();
        let s = (0..rows * cols).find(|&i| free(i)).expect("a free cell");
        let t = (0..rows * cols)
            .rev()
            .find(|&i| free(i))
            .expect("a free cell");
        let (s, t) = ((s / cols, s % cols), (t / cols, t % cols));
        let mut ws = GridSearch::new(rows * cols);
        let n = if rows * cols > 4_000_000 {
            (runs / 3).max(3)
        } else {
            runs
        };
        let mut best = f64::INFINITY;
        let mut cost_found = 0.0;
        for _ in 0..n {
            let clock = Instant::now();
            let path = planner.shortest_path(&cost, s, t, &mut ws).expect("a path");
            best = best.min(clock.elapsed().as_secs_f64() * 1e3);
            cost_found = path.cost;
        }
        line.push(format!("{name} {best:.2} ms (cost {cost_found:.6})"));
    }
    println!("{}", line.join(" | "));
}
