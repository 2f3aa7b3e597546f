//! Grid worlds: a grid of per-cell rewards received on *entering* a cell, absorbing terminal
//! cells, a discount and a slip probability.
//!
//! Actions are `up, down, left, right` (ids 0..4). With slip 0 moves are deterministic; with
//! slip p the intended move happens with probability 1 − p and each other direction with p/3.
//! A move off the grid leaves the agent in place (and it receives its own cell's reward again).
//! State of cell (r, c) is `r·cols + c`.

use super::{Mdp, MdpBuilder, MdpError};

/// The four moves, in action-id order.
pub const ACTIONS: [Move; 4] = [Move::Up, Move::Down, Move::Left, Move::Right];

/// A grid move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Move {
    /// Row − 1.
    Up,
    /// Row + 1.
    Down,
    /// Column − 1.
    Left,
    /// Column + 1.
    Right,
}

impl Move {
    /// Row and column offset.
    pub fn delta(self) -> (isize, isize) {
        match self {
            Move::Up => (-1, 0),
            Move::Down => (1, 0),
            Move::Left => (0, -1),
            Move::Right => (0, 1),
        }
    }
    /// Lower-case name used in JSON output.
    pub fn name(self) -> &'static str {
        match self {
            Move::Up => "up",
            Move::Down => "down",
            Move::Left => "left",
            Move::Right => "right",
        }
    }
    /// Arrow glyph used in terminal output.
    pub fn arrow(self) -> char {
        match self {
            Move::Up => '↑',
            Move::Down => '↓',
            Move::Left => '←',
            Move::Right => '→',
        }
    }
}

/// A grid world specification (the `mmp solve` input).
#[derive(Debug, Clone, PartialEq)]
pub struct GridWorld {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Reward on entering each cell, row-major.
    pub rewards: Vec<f64>,
    /// Terminal (absorbing) cells, row-major flags.
    pub terminal: Vec<bool>,
    /// Discount γ ∈ (0, 1].
    pub discount: f64,
    /// Probability that a move goes to a random other direction.
    pub slip: f64,
}

impl GridWorld {
    /// Checks shape, finiteness and the slip range.
    pub fn new(
        rewards: Vec<Vec<f64>>,
        terminals: &[(usize, usize)],
        discount: f64,
        slip: f64,
    ) -> Result<Self, MdpError> {
        let rows = rewards.len();
        if rows == 0 || rewards[0].is_empty() {
            return Err(MdpError::Grid(
                "rewards must be a non-empty 2-D array".into(),
            ));
        }
        let cols = rewards[0].len();
        for (r, row) in rewards.iter().enumerate() {
            if row.len() != cols {
                return Err(MdpError::Grid(format!(
                    "rewards row {r} has {} entries, row 0 has {cols}",
                    row.len()
                )));
            }
            if let Some(c) = row.iter().position(|v| !v.is_finite()) {
                return Err(MdpError::Grid(format!("rewards[{r}][{c}] is not finite")));
            }
        }
        if !(0.0..=1.0).contains(&slip) {
            return Err(MdpError::Grid(format!("slip {slip} is outside [0, 1]")));
        }
        let mut terminal = vec![false; rows * cols];
        for (i, &(r, c)) in terminals.iter().enumerate() {
            if r >= rows || c >= cols {
                return Err(MdpError::Grid(format!(
                    "terminals[{i}] = [{r}, {c}] is outside the {rows}×{cols} grid"
                )));
            }
            terminal[r * cols + c] = true;
        }
        Ok(GridWorld {
            rows,
            cols,
            rewards: rewards.into_iter().flatten().collect(),
            terminal,
            discount,
            slip,
        })
    }

    /// The cell reached from `x` by `m` (staying put at the border).
    pub fn step(&self, x: usize, m: Move) -> usize {
        let (r, c) = ((x / self.cols) as isize, (x % self.cols) as isize);
        let (dr, dc) = m.delta();
        let (nr, nc) = (r + dr, c + dc);
        if nr < 0 || nc < 0 || nr >= self.rows as isize || nc >= self.cols as isize {
            x
        } else {
            nr as usize * self.cols + nc as usize
        }
    }

    /// The MDP and its reward per state-action row, r(x, a) = Σ_x' p(x'|x,a) R(x').
    pub fn to_mdp(&self) -> Result<(Mdp, Vec<f64>), MdpError> {
        let n = self.rows * self.cols;
        let mut b = MdpBuilder::new(n).n_actions(4).discount(self.discount);
        b = b.terminals((0..n).filter(|&x| self.terminal[x]));
        b.reserve(n * 4 * 4);
        for x in (0..n).filter(|&x| !self.terminal[x]) {
            for (a, &m) in ACTIONS.iter().enumerate() {
                for &o in &ACTIONS {
                    let p = if o == m {
                        1.0 - self.slip
                    } else {
                        self.slip / 3.0
                    };
                    if p > 0.0 {
                        b.push_transition(x, a as u32, self.step(x, o), p);
                    }
                }
            }
        }
        let mdp = b.build()?;
        let reward = (0..mdp.n_rows())
            .map(|sa| mdp.successors(sa).map(|(y, p)| p * self.rewards[y]).sum())
            .collect();
        Ok((mdp, reward))
    }
}
