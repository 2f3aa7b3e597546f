#![allow(dead_code)]
#![allow(clippy::needless_range_loop)]
//! Shared helpers for integration tests: small random MDPs, brute force, a seeded RNG, and
//! running the binary ([`cli`]).

pub mod cli;

use mmp::mdp::{Mdp, MdpBuilder};

pub use mmp::rng::Rng;

/// A random MDP: `n` states, 1..=max_actions actions each, up to 3 successors per row.
pub fn random_mdp(rng: &mut Rng, n: usize, max_actions: usize, gamma: f64) -> Mdp {
    let mut b = MdpBuilder::new(n).discount(gamma);
    for x in 0..n {
        let na = 1 + rng.below(max_actions);
        for a in 0..na {
            let k = 1 + rng.below(3);
            let ws: Vec<f64> = (0..k).map(|_| 0.1 + rng.uniform()).collect();
            let sum: f64 = ws.iter().sum();
            for w in ws {
                b.push_transition(x, a as u32, rng.below(n), w / sum);
            }
        }
    }
    let mut start: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
    let s: f64 = start.iter().sum();
    start.iter_mut().for_each(|p| *p /= s);
    b.start(start).build().unwrap()
}

/// Solves the dense linear system A x = b by Gaussian elimination with partial pivoting.
pub fn solve_dense(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| a[i][k].abs().partial_cmp(&a[j][k].abs()).unwrap())
            .unwrap();
        a.swap(k, p);
        b.swap(k, p);
        for i in k + 1..n {
            let f = a[i][k] / a[k][k];
            for j in k..n {
                a[i][j] -= f * a[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = vec![0.0; n];
    for k in (0..n).rev() {
        let s: f64 = (k + 1..n).map(|j| a[k][j] * x[j]).sum();
        x[k] = (b[k] - s) / a[k][k];
    }
    x
}

/// Exact value of a deterministic policy (row per state; `None` for terminals):
/// (I − γ P_π) V = r_π.
pub fn policy_value(mdp: &Mdp, reward: &[f64], policy: &[Option<usize>]) -> Vec<f64> {
    let n = mdp.n_states();
    let g = mdp.discount();
    let mut a = vec![vec![0.0; n]; n];
    let mut b = vec![0.0; n];
    for x in 0..n {
        a[x][x] = 1.0;
        if let Some(sa) = policy[x] {
            b[x] = reward[sa];
            for (y, p) in mdp.successors(sa) {
                a[x][y] -= g * p;
            }
        }
    }
    solve_dense(a, b)
}

/// Optimal values by enumerating every deterministic policy (small MDPs only).
pub fn brute_force_values(mdp: &Mdp, reward: &[f64]) -> Vec<f64> {
    let n = mdp.n_states();
    let mut best = vec![f64::NEG_INFINITY; n];
    let mut choice: Vec<usize> = vec![0; n];
    loop {
        let policy: Vec<Option<usize>> = (0..n)
            .map(|x| {
                let r = mdp.rows(x);
                (!r.is_empty()).then(|| r.start + choice[x])
            })
            .collect();
        let v = policy_value(mdp, reward, &policy);
        for x in 0..n {
            best[x] = best[x].max(v[x]);
        }
        // next combination
        let mut x = 0;
        loop {
            if x == n {
                return best;
            }
            choice[x] += 1;
            if choice[x] < mdp.rows(x).len().max(1) {
                break;
            }
            choice[x] = 0;
            x += 1;
        }
    }
}

/// Optimal values V*(x) = max_a r(x,a) + γ Σ p V*(x') and the first maximising row per
/// state, by plain value iteration to 1e-13 (independent of the library's planners).
pub fn brute_optimal(mdp: &Mdp, reward: &[f64]) -> (Vec<f64>, Vec<Option<usize>>) {
    let n = mdp.n_states();
    let q = |v: &[f64], sa: usize| {
        reward[sa] + mdp.discount() * mdp.successors(sa).map(|(y, p)| p * v[y]).sum::<f64>()
    };
    let v = fixed_point(n, 1e-13, |v| {
        (0..n)
            .map(|x| {
                mdp.rows(x)
                    .map(|sa| q(v, sa))
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .map(|m| if m == f64::NEG_INFINITY { 0.0 } else { m })
            .collect()
    });
    let policy = (0..n)
        .map(|x| {
            mdp.rows(x)
                .fold(None, |best: Option<usize>, sa| match best {
                    Some(b) if q(&v, b) >= q(&v, sa) => Some(b),
                    _ => Some(sa),
                })
        })
        .collect();
    (v, policy)
}

/// Iterates v ← step(v) from v = 0 (n entries) until no entry moves by `tolerance` (at most a
/// million steps): value iteration's and policy evaluation's loop, written once.
pub fn fixed_point(n: usize, tolerance: f64, step: impl Fn(&[f64]) -> Vec<f64>) -> Vec<f64> {
    let mut v = vec![0.0; n];
    for _ in 0..1_000_000 {
        let next = step(&v);
        let delta = next
            .iter()
            .zip(&v)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        v = next;
        if delta < tolerance {
            break;
        }
    }
    v
}

/// Asserts that `gradient` is the gradient of `f` at `theta`: central differences of step
/// 1e-6 agree to 1e-6 relative in every coordinate.
pub fn assert_gradient(f: impl Fn(&[f64]) -> f64, theta: &[f64], gradient: &[f64]) {
    for j in 0..theta.len() {
        let d = 1e-6;
        let (mut a, mut b) = (theta.to_vec(), theta.to_vec());
        a[j] += d;
        b[j] -= d;
        let fd = (f(&a) - f(&b)) / (2.0 * d);
        assert!(
            (fd - gradient[j]).abs() < 1e-6 * (1.0 + fd.abs()),
            "coordinate {j}: finite differences {fd} against {}",
            gradient[j]
        );
    }
}

/// Runs the `mmp` binary and returns its (stdout, stderr); panics naming the arguments and
/// the error when it fails.
pub fn mmp_ok(args: &[&str]) -> (String, String) {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_mmp"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "mmp {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    (
        String::from_utf8(o.stdout).unwrap(),
        String::from_utf8(o.stderr).unwrap(),
    )
}

/// Asserts that weights `b` equal `a` within `rel` of a's largest magnitude.
pub fn assert_same_weights(a: &[f64], b: &[f64], rel: f64) {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= rel * scale),
        "{a:?} vs {b:?}"
    );
}

/// Dijkstra over cells with the planner's move costs, written here from the definition.
pub fn grid_distance(
    p: &mmp::plan::GridPlanner,
    cost: &[f64],
    a: (usize, usize),
    b: (usize, usize),
) -> f64 {
    let n = p.rows * p.cols;
    let mut dist = vec![f64::INFINITY; n];
    let mut heap = std::collections::BinaryHeap::new();
    dist[a.0 * p.cols + a.1] = 0.0;
    heap.push(std::cmp::Reverse((0u64, a.0 * p.cols + a.1)));
    while let Some(std::cmp::Reverse((d, x))) = heap.pop() {
        let d = f64::from_bits(d);
        if d > dist[x] {
            continue;
        }
        let (r, c) = (x / p.cols, x % p.cols);
        for dr in -1i64..=1 {
            for dc in -1i64..=1 {
                let (nr, nc) = (r as i64 + dr, c as i64 + dc);
                if nr < 0 || nc < 0 || nr as usize >= p.rows || nc as usize >= p.cols {
                    continue;
                }
                let y = nr as usize * p.cols + nc as usize;
                let step = p.move_cost(cost, (r, c), (nr as usize, nc as usize));
                if step.is_finite() && d + step < dist[y] {
                    dist[y] = d + step;
                    heap.push(std::cmp::Reverse(((d + step).to_bits(), y)));
                }
            }
        }
    }
    dist[b.0 * p.cols + b.1]
}
