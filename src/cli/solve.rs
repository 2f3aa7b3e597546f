//! `mmp solve FILE`: forward planning on a grid world.

use anyhow::{Context, Result};
use mmp::mdp::gridworld::{GridWorld, ACTIONS};
use mmp::plan::{Planner, ValueIteration};
use serde_json::json;
use std::path::Path;

/// Optimal values and policy of a grid world, row-major.
pub struct Solution {
    pub values: Vec<f64>,
    pub policy: Vec<Option<usize>>, // index into ACTIONS
}

pub fn solve(world: &GridWorld) -> Result<Solution> {
    let (mdp, reward) = world.to_mdp().context("building the MDP")?;
    let plan = ValueIteration::default()
        .plan(&mdp, &reward)
        .context("value iteration")?;
    let policy = plan
        .policy
        .iter()
        .map(|p| p.map(|sa| mdp.action_of_row(sa) as usize))
        .collect();
    Ok(Solution {
        values: plan.values,
        policy,
    })
}

/// Rounds values that are integers up to solver noise, so exact answers print exactly.
fn clean(v: f64) -> f64 {
    let r = v.round();
    if (v - r).abs() < 1e-7 {
        r + 0.0
    } else {
        v
    }
}

pub fn render_text(world: &GridWorld, sol: &Solution) -> String {
    let mut out = String::from("policy:\n");
    for r in 0..world.rows {
        let cells: Vec<String> = (0..world.cols)
            .map(|c| {
                let x = r * world.cols + c;
                match sol.policy[x] {
                    Some(a) => format!("{:>6}", ACTIONS[a].arrow()),
                    None => format!("{:>6}", clean(world.rewards[x])),
                }
            })
            .collect();
        out.push_str(&cells.join(""));
        out.push('\n');
    }
    out.push_str("values:\n");
    for r in 0..world.rows {
        let cells: Vec<String> = (0..world.cols)
            .map(|c| {
                let v = clean(sol.values[r * world.cols + c]);
                if v.fract() == 0.0 {
                    format!("{v:>9}")
                } else {
                    format!("{v:>9.3}")
                }
            })
            .collect();
        out.push_str(&cells.join(""));
        out.push('\n');
    }
    out
}

pub fn render_json(world: &GridWorld, sol: &Solution) -> String {
    let values: Vec<Vec<f64>> = (0..world.rows)
        .map(|r| {
            (0..world.cols)
                .map(|c| clean(sol.values[r * world.cols + c]))
                .collect()
        })
        .collect();
    let policy: Vec<Vec<Option<&str>>> = (0..world.rows)
        .map(|r| {
            (0..world.cols)
                .map(|c| sol.policy[r * world.cols + c].map(|a| ACTIONS[a].name()))
                .collect()
        })
        .collect();
    serde_json::to_string_pretty(&json!({"values": values, "policy": policy})).unwrap()
}

pub fn run(file: &Path, as_json: bool) -> Result<()> {
    let world = mmp::io::gridworld::read_gridworld(file)?;
    let sol = solve(&world).with_context(|| format!("solving {}", file.display()))?;
    if as_json {
        println!("{}", render_json(&world, &sol));
    } else {
        print!("{}", render_text(&world, &sol));
    }
    Ok(())
}
