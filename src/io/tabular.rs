//! The tabular dataset file `mmp-tabular/1` (DESIGN §3).

use super::json::Located;
use super::{write_json, IoError};
use crate::data::{TabularDataset, TabularRecord};
use crate::learn::{demo_rows, LossKind};
use crate::mdp::{Features, MdpBuilder};
use serde_json::{json, Value};
use std::path::Path;

/// The format tag.
pub const TABULAR_FORMAT: &str = "mmp-tabular/1";

pub(crate) fn check_format(root: &Located, expected: &str) -> Result<(), IoError> {
    let tag = root.get("format")?;
    let s = tag.str()?;
    if s != expected {
        return Err(tag.err(format!("expected \"{expected}\", found \"{s}\"")));
    }
    Ok(())
}

pub(crate) fn read_loss(root: &Located) -> Result<(LossKind, f64), IoError> {
    let Some(loss) = root.opt("loss")? else {
        return Ok((LossKind::State, 1.0));
    };
    let kind = match loss.opt("kind")? {
        Some(k) => k
            .str()?
            .parse::<LossKind>()
            .map_err(|m| k.err(m.to_string()))?,
        None => LossKind::State,
    };
    let scale = match loss.opt("scale")? {
        Some(s) => {
            let v = s.f64()?;
            if v < 0.0 {
                return Err(s.err(format!("{v} must be ≥ 0")));
            }
            v
        }
        None => 1.0,
    };
    Ok((kind, scale))
}

/// Reads and validates a tabular dataset: shapes, indices, probabilities, discount,
/// terminals, start distribution and demonstrations are all checked here, and every error
/// names the file and the field path.
pub fn read_tabular(path: &Path) -> Result<TabularDataset, IoError> {
    parse_tabular(&super::read_bytes(path)?, path)
}

/// [`read_tabular`] on bytes already in memory (`path` is only named in errors).
pub fn parse_tabular(bytes: &[u8], path: &Path) -> Result<TabularDataset, IoError> {
    let value: Value = super::parse_json(bytes, path)?;
    let root = Located::root(&value, path);
    check_format(&root, TABULAR_FORMAT)?;
    let (loss, loss_scale) = read_loss(&root)?;
    let list = root.get("examples")?;
    let items = list.items()?;
    if items.is_empty() {
        return Err(list.err("the dataset has no examples"));
    }
    let mut examples = Vec::with_capacity(items.len());
    let mut dim = None;
    for ex in &items {
        let n = ex.get("n_states")?;
        let n_states = n.usize()?;
        if n_states == 0 {
            return Err(n.err("must be at least 1"));
        }
        let na = ex.get("n_actions")?;
        let n_actions = na.usize()?;
        if n_actions == 0 {
            return Err(na.err("must be at least 1"));
        }
        // features: s·A + a rows, or state features
        let (frows, per_state, fnode) = match (ex.opt("features")?, ex.opt("state_features")?) {
            (Some(f), None) => (f.items()?, false, f),
            (None, Some(f)) => (f.items()?, true, f),
            (Some(_), Some(_)) => {
                return Err(ex.err("give either \"features\" or \"state_features\", not both"))
            }
            (None, None) => {
                return Err(ex.err("missing field \"features\" (or \"state_features\")"))
            }
        };
        let expected = if per_state {
            Some(n_states)
        } else {
            n_states.checked_mul(n_actions)
        };
        let expected = expected.unwrap_or(usize::MAX);
        if frows.len() != expected {
            return Err(fnode.err(format!(
                "{} rows, expected {expected} ({})",
                frows.len(),
                if per_state {
                    "one per state"
                } else {
                    "one per state-action pair, row s·n_actions + a"
                }
            )));
        }
        let disc = ex.get("discount")?;
        let discount = disc.f64()?;
        if !(discount > 0.0 && discount <= 1.0) {
            return Err(disc.err(format!("{discount} is outside (0, 1]")));
        }
        let mut b = MdpBuilder::new(n_states)
            .n_actions(n_actions)
            .discount(discount);
        if let Some(t) = ex.opt("terminals")? {
            for node in t.items()? {
                let s = node.usize()?;
                if s >= n_states {
                    return Err(
                        node.err(format!("state {s} is out of range (n_states = {n_states})"))
                    );
                }
                b = b.terminal(s);
            }
        }
        let tr = ex.get("transitions")?;
        let tr_items = tr.items()?;
        b.reserve(tr_items.len());
        for t in &tr_items {
            let f = t.items()?;
            if f.len() != 4 {
                return Err(t.err(format!(
                    "expected [state, action, next_state, probability], found {} entries",
                    f.len()
                )));
            }
            let (s, a, s2) = (f[0].usize()?, f[1].usize()?, f[2].usize()?);
            let p = f[3].f64()?;
            if s >= n_states {
                return Err(f[0].err(format!("state {s} is out of range (n_states = {n_states})")));
            }
            if a >= n_actions {
                return Err(f[1].err(format!(
                    "action {a} is out of range (n_actions = {n_actions})"
                )));
            }
            if s2 >= n_states {
                return Err(f[2].err(format!(
                    "next state {s2} is out of range (n_states = {n_states})"
                )));
            }
            if p < 0.0 {
                return Err(f[3].err(format!("probability {p} is negative")));
            }
            b.push_transition(s, a as u32, s2, p);
        }
        if let Some(st) = ex.opt("start")? {
            b = b.start(st.f64s()?);
        }
        let mdp = b.build().map_err(|e| ex.err(e.to_string()))?;
        let mut table: Vec<Vec<f64>> = Vec::with_capacity(frows.len());
        for r in &frows {
            let row = r.f64s()?;
            let d = *dim.get_or_insert(row.len());
            if row.len() != d || d == 0 {
                return Err(r.err(format!(
                    "{} features, expected {d} (as in the first row)",
                    row.len()
                )));
            }
            table.push(row);
        }
        let d = dim.unwrap();
        let mut data = Vec::with_capacity(mdp.n_rows() * d);
        for x in 0..n_states {
            for sa in mdp.rows(x) {
                let i = if per_state {
                    x
                } else {
                    x * n_actions + mdp.action_of_row(sa) as usize
                };
                data.extend_from_slice(&table[i]);
            }
        }
        let features =
            Features::new(mdp.n_rows(), d, data).map_err(|e| fnode.err(e.to_string()))?;
        let dnode = ex.get("demos")?;
        let mut demos = Vec::new();
        for demo in dnode.items()? {
            let mut steps = Vec::new();
            for step in demo.items()? {
                let (s, a) = step.pair("[state, action]")?;
                steps.push((s, a as u32));
            }
            demos.push(steps);
        }
        demo_rows(&mdp, &demos)
            .map_err(|e| IoError::invalid(path, format!("{}.{}", ex.path(), e.field), e.message))?;
        let weight = match ex.opt("weight")? {
            Some(w) => {
                let v = w.f64()?;
                if v < 0.0 {
                    return Err(w.err(format!("{v} must be ≥ 0")));
                }
                v
            }
            None => 1.0,
        };
        let start = ex.opt("start")?.map(|s| s.f64s()).transpose()?;
        examples.push(TabularRecord {
            mdp,
            n_actions,
            features,
            demos,
            start,
            weight,
        });
    }
    Ok(TabularDataset {
        loss,
        loss_scale,
        examples,
    })
}

/// Writes a tabular dataset (features in the `s·A + a` layout, zeros for missing actions).
pub fn write_tabular(path: &Path, ds: &TabularDataset) -> Result<(), IoError> {
    write_json(path, &tabular_json(ds))
}

/// The `mmp-tabular/1` document of a dataset (what [`write_tabular`] writes; numbers
/// round-trip exactly through [`parse_tabular`]).
pub fn tabular_json(ds: &TabularDataset) -> Value {
    let examples: Vec<Value> = ds
        .examples
        .iter()
        .map(|r| {
            let m = &r.mdp;
            let d = r.features.dim();
            let mut transitions = Vec::new();
            let mut feats = vec![vec![0.0; d]; m.n_states() * r.n_actions];
            for x in 0..m.n_states() {
                for sa in m.rows(x) {
                    let a = m.action_of_row(sa);
                    for (y, p) in m.successors(sa) {
                        transitions.push(json!([x, a, y, p]));
                    }
                    feats[x * r.n_actions + a as usize] = r.features.row(sa).to_vec();
                }
            }
            let terminals: Vec<usize> = (0..m.n_states()).filter(|&x| m.is_terminal(x)).collect();
            let demos: Vec<Vec<[usize; 2]>> = r
                .demos
                .iter()
                .map(|d| d.iter().map(|&(s, a)| [s, a as usize]).collect())
                .collect();
            let mut e = json!({
                "n_states": m.n_states(),
                "n_actions": r.n_actions,
                "discount": m.discount(),
                "terminals": terminals,
                "transitions": transitions,
                "features": feats,
                "demos": demos,
                "weight": r.weight,
            });
            if let Some(s) = &r.start {
                e["start"] = json!(s);
            }
            e
        })
        .collect();
    json!({
        "format": TABULAR_FORMAT,
        "loss": {"kind": ds.loss.name(), "scale": ds.loss_scale},
        "examples": examples,
    })
}
