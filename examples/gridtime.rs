use mmp::plan::{GridPlanner, GridSearch};
use std::time::Instant;
fn main() {
    let n = 1024;
    let mut s = 42u64;
    let cost: Vec<f64> = (0..n * n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            1.0 + 9.0 * ((s >> 11) as f64 / (1u64 << 53) as f64)
        })
        .collect();
    let gp = GridPlanner::new(n, n);
    let mut ws = GridSearch::new(n * n);
    for _ in 0..3 {
        let t = Instant::now();
        let p = gp
            .shortest_path(&cost, (0, 0), (n - 1, n - 1), &mut ws)
            .unwrap();
        let a = t.elapsed();
        let t = Instant::now();
        let _ = gp.cost_to_go(&cost, (n - 1, n - 1), &mut ws).unwrap();
        let b = t.elapsed();
        let t = Instant::now();
        let _ = gp.check_costs(&cost);
        println!(
            "astar {:?} full dijkstra {:?} check {:?} cost {}",
            a,
            b,
            t.elapsed(),
            p.cost
        );
    }
}
