//! Time unrolling: the T-step MDP whose flows are exactly those of T-step behaviour.

use super::{Features, Mdp, MdpBuilder, MdpError};

/// The `horizon`-step time-unrolled MDP (DESIGN §1, finite-length demonstrations): state
/// (x, t) has id `t·S + x` for t ≤ T = `horizon`; states of layer T are absorbing, and so is
/// (x, t) when x is terminal; (x, t) has the actions of x with the same probabilities to
/// layer t + 1; the discount is unchanged; the start is the original start on layer 0. Row
/// features are copied from `features`, so a row of (x, t) has the features of its row of x.
///
/// Row order: layer by layer, state by state, each state's rows in the original order, so
/// row `k` of (x, t) corresponds to row `mdp.rows(x).start + k`.
pub fn unroll(mdp: &Mdp, features: &Features, horizon: usize) -> Result<(Mdp, Features), MdpError> {
    let s = mdp.n_states();
    let mut start = vec![0.0; s * (horizon + 1)];
    start[..s].copy_from_slice(mdp.start());
    let mut b = MdpBuilder::new(s * (horizon + 1))
        .discount(mdp.discount())
        .start(start);
    b = b.terminals((0..s).map(|x| horizon * s + x));
    b.reserve(mdp.n_transitions() * horizon);
    let mut data = Vec::with_capacity(mdp.n_rows() * horizon * features.dim());
    for t in 0..horizon {
        for x in 0..s {
            if mdp.is_terminal(x) {
                continue;
            }
            for sa in mdp.rows(x) {
                for (y, p) in mdp.successors(sa) {
                    b.push_transition(t * s + x, mdp.action_of_row(sa), (t + 1) * s + y, p);
                }
                data.extend_from_slice(features.row(sa));
            }
        }
    }
    for t in 0..horizon {
        for x in (0..s).filter(|&x| mdp.is_terminal(x)) {
            b = b.terminal(t * s + x);
        }
    }
    let m = b.build()?;
    let f = Features::new(m.n_rows(), features.dim(), data)?;
    Ok((m, f))
}

/// Copies a per-row vector of `mdp` (a loss) onto the rows of its `horizon`-step unrolling.
pub fn unroll_rows(mdp: &Mdp, values: &[f64], horizon: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(mdp.n_rows() * horizon);
    for _ in 0..horizon {
        for x in 0..mdp.n_states() {
            for sa in mdp.rows(x) {
                out.push(values[sa]);
            }
        }
    }
    out
}
