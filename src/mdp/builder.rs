//! Validating construction of [`Mdp`].

use super::{Mdp, MdpError};

/// Rows of the transition matrix and the start distribution must sum to 1 within this
/// absolute tolerance. Accepted rows are stored as given (not renormalised).
pub const PROBABILITY_TOLERANCE: f64 = 1e-6;

/// Collects transitions and checks them all at [`MdpBuilder::build`].
///
/// ```
/// use mmp::mdp::MdpBuilder;
/// let mdp = MdpBuilder::new(2)
///     .discount(0.9)
///     .transition(0, 0, 1, 1.0)
///     .transition(1, 0, 1, 0.5)
///     .transition(1, 0, 0, 0.5)
///     .build()
///     .unwrap();
/// assert_eq!(mdp.n_rows(), 2);
/// ```
#[derive(Debug, Clone)]
pub struct MdpBuilder {
    n_states: usize,
    n_actions: Option<usize>,
    discount: f64,
    terminals: Vec<usize>,
    start: Option<Vec<f64>>,
    transitions: Vec<(usize, u32, usize, f64)>,
}

impl MdpBuilder {
    /// An MDP with `n_states` states, discount 1 until set, uniform start over non-terminals
    /// until set.
    pub fn new(n_states: usize) -> Self {
        MdpBuilder {
            n_states,
            n_actions: None,
            discount: 1.0,
            terminals: Vec::new(),
            start: None,
            transitions: Vec::new(),
        }
    }
    /// Declares the size of the action alphabet; actions ≥ this are then an error.
    pub fn n_actions(mut self, n: usize) -> Self {
        self.n_actions = Some(n);
        self
    }
    /// Discount γ ∈ (0, 1].
    pub fn discount(mut self, gamma: f64) -> Self {
        self.discount = gamma;
        self
    }
    /// Marks `state` terminal (absorbing).
    pub fn terminal(mut self, state: usize) -> Self {
        self.terminals.push(state);
        self
    }
    /// Marks several states terminal.
    pub fn terminals(mut self, states: impl IntoIterator<Item = usize>) -> Self {
        self.terminals.extend(states);
        self
    }
    /// Start distribution (length n_states, sums to 1).
    pub fn start(mut self, start: Vec<f64>) -> Self {
        self.start = Some(start);
        self
    }
    /// Adds p(next | state, action) = p. Repeated triples add up.
    pub fn transition(mut self, state: usize, action: u32, next: usize, p: f64) -> Self {
        self.transitions.push((state, action, next, p));
        self
    }
    /// In-place variant of [`MdpBuilder::transition`] for loops.
    pub fn push_transition(&mut self, state: usize, action: u32, next: usize, p: f64) {
        self.transitions.push((state, action, next, p));
    }
    /// Reserves room for `n` more transitions.
    pub fn reserve(&mut self, n: usize) {
        self.transitions.reserve(n);
    }

    /// Validates everything and lays out the CSR structure.
    pub fn build(self) -> Result<Mdp, MdpError> {
        let n = self.n_states;
        if n == 0 {
            return Err(MdpError::NoStates);
        }
        if n > u32::MAX as usize {
            return Err(MdpError::StateOutOfRange {
                state: n,
                n_states: u32::MAX as usize,
            });
        }
        if !(self.discount > 0.0 && self.discount <= 1.0) {
            return Err(MdpError::Discount(self.discount));
        }
        let mut terminal = vec![false; n];
        for &t in &self.terminals {
            if t >= n {
                return Err(MdpError::StateOutOfRange {
                    state: t,
                    n_states: n,
                });
            }
            terminal[t] = true;
        }
        for &(s, a, next, p) in &self.transitions {
            if s >= n {
                return Err(MdpError::StateOutOfRange {
                    state: s,
                    n_states: n,
                });
            }
            if let Some(na) = self.n_actions {
                if a as usize >= na {
                    return Err(MdpError::ActionOutOfRange {
                        state: s,
                        action: a,
                        n_actions: na,
                    });
                }
            }
            if next >= n {
                return Err(MdpError::NextStateOutOfRange {
                    state: s,
                    action: a,
                    next,
                    n_states: n,
                });
            }
            if !(p.is_finite() && p >= 0.0) {
                return Err(MdpError::BadProbability {
                    state: s,
                    action: a,
                    next,
                    p,
                });
            }
            if terminal[s] {
                return Err(MdpError::TerminalWithActions {
                    state: s,
                    action: a,
                });
            }
        }
        let mut tr = self.transitions;
        tr.sort_by_key(|a| (a.0, a.1, a.2));
        let mut state_ptr = Vec::with_capacity(n + 1);
        let mut action_id = Vec::new();
        let mut sa_ptr = vec![0usize];
        let mut succ: Vec<u32> = Vec::with_capacity(tr.len());
        let mut prob: Vec<f64> = Vec::with_capacity(tr.len());
        let mut i = 0;
        for s in 0..n {
            state_ptr.push(action_id.len());
            while i < tr.len() && tr[i].0 == s {
                let a = tr[i].1;
                let mut sum = 0.0;
                while i < tr.len() && tr[i].0 == s && tr[i].1 == a {
                    let (_, _, next, p) = tr[i];
                    sum += p;
                    if succ.len() > *sa_ptr.last().unwrap()
                        && *succ.last().unwrap() as usize == next
                    {
                        *prob.last_mut().unwrap() += p;
                    } else if p > 0.0 {
                        succ.push(next as u32);
                        prob.push(p);
                    }
                    i += 1;
                }
                if (sum - 1.0).abs() > PROBABILITY_TOLERANCE {
                    return Err(MdpError::RowSum {
                        state: s,
                        action: a,
                        sum,
                        tol: PROBABILITY_TOLERANCE,
                    });
                }
                action_id.push(a);
                sa_ptr.push(succ.len());
            }
            if !terminal[s] && action_id.len() == state_ptr[s] {
                return Err(MdpError::NoActions { state: s });
            }
        }
        state_ptr.push(action_id.len());
        let start = match self.start {
            Some(st) => {
                validate_start(n, &st)?;
                st
            }
            None => {
                let k = terminal.iter().filter(|&&t| !t).count().max(1) as f64;
                terminal
                    .iter()
                    .map(|&t| if t { 0.0 } else { 1.0 / k })
                    .collect()
            }
        };
        let mdp = Mdp {
            n_states: n,
            state_ptr,
            action_id,
            sa_ptr,
            succ,
            prob,
            discount: self.discount,
            terminal,
            start,
        };
        if mdp.discount == 1.0 {
            check_terminals_reachable(&mdp)?;
        }
        Ok(mdp)
    }
}

pub(crate) fn validate_start(n: usize, start: &[f64]) -> Result<(), MdpError> {
    if start.len() != n {
        return Err(MdpError::StartLength {
            len: start.len(),
            n_states: n,
        });
    }
    for (s, &p) in start.iter().enumerate() {
        if !(p.is_finite() && p >= 0.0) {
            return Err(MdpError::StartEntry { state: s, p });
        }
    }
    let sum: f64 = start.iter().sum();
    if (sum - 1.0).abs() > PROBABILITY_TOLERANCE {
        return Err(MdpError::StartSum { sum });
    }
    Ok(())
}

/// With γ = 1 the values are finite only if a terminal can be reached from every state.
/// Backward breadth-first search from the terminals over the reversed transition graph.
fn check_terminals_reachable(mdp: &Mdp) -> Result<(), MdpError> {
    let n = mdp.n_states;
    if !mdp.terminal.iter().any(|&t| t) {
        return Err(MdpError::UndiscountedWithoutTerminals);
    }
    // reverse adjacency: predecessors of each state
    let mut indeg = vec![0usize; n + 1];
    for x in 0..n {
        for sa in mdp.rows(x) {
            for (y, _) in mdp.successors(sa) {
                indeg[y + 1] += 1;
            }
        }
    }
    for i in 0..n {
        indeg[i + 1] += indeg[i];
    }
    let mut fill = indeg.clone();
    let mut pred = vec![0u32; indeg[n]];
    for x in 0..n {
        for sa in mdp.rows(x) {
            for (y, _) in mdp.successors(sa) {
                pred[fill[y]] = x as u32;
                fill[y] += 1;
            }
        }
    }
    let mut seen = mdp.terminal.clone();
    let mut queue: Vec<usize> = (0..n).filter(|&x| seen[x]).collect();
    while let Some(y) = queue.pop() {
        for &x in &pred[indeg[y]..indeg[y + 1]] {
            let x = x as usize;
            if !seen[x] {
                seen[x] = true;
                queue.push(x);
            }
        }
    }
    match seen.iter().position(|&s| !s) {
        Some(state) => Err(MdpError::TerminalUnreachable { state }),
        None => Ok(()),
    }
}
