//! The grid-world file of `mmp solve`:
//! `{"rewards": [[...]], "terminals": [[r, c], ...], "discount": 1.0, "slip": 0.0}`.

use super::{read_json, IoError};
use crate::mdp::gridworld::GridWorld;
use serde::Deserialize;
use std::path::Path;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GridWorldFile {
    rewards: Vec<Vec<f64>>,
    #[serde(default)]
    terminals: Vec<Vec<usize>>,
    #[serde(default = "one")]
    discount: f64,
    #[serde(default)]
    slip: f64,
}

fn one() -> f64 {
    1.0
}

/// Reads and validates a grid-world file. `discount` defaults to 1, `slip` to 0.
pub fn read_gridworld(path: &Path) -> Result<GridWorld, IoError> {
    let f: GridWorldFile = read_json(path)?;
    let mut terminals = Vec::with_capacity(f.terminals.len());
    for (i, t) in f.terminals.iter().enumerate() {
        if t.len() != 2 {
            return Err(IoError::invalid(
                path,
                format!("terminals[{i}]"),
                format!("expected a [row, col] pair, got {} numbers", t.len()),
            ));
        }
        terminals.push((t[0], t[1]));
    }
    if !(f.discount > 0.0 && f.discount <= 1.0) {
        return Err(IoError::invalid(
            path,
            "discount",
            format!("{} is outside (0, 1]", f.discount),
        ));
    }
    GridWorld::new(f.rewards, &terminals, f.discount, f.slip)
        .map_err(|e| IoError::invalid(path, "rewards/terminals/slip", e.to_string()))
}
