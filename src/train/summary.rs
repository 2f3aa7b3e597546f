//! What a finished training run prints: the cross-validation table and the summary of the
//! model (objective, certified gap, bias, per-example policy agreement, weights).

use super::Trained;
use crate::model::{CostModel, ModelKind};
use crate::select::{HeldOut, Selection};
use std::fmt;

impl fmt::Display for Selection {
    /// The validation table: one row per (λ, loss scale) with its score, the chosen row marked.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let held_out = match self.held_out {
            HeldOut::Examples => "examples",
            HeldOut::Demonstrations => "demonstrations",
        };
        writeln!(
            f,
            "selection by {}-fold cross-validation over held-out {held_out} ; score: {} (lower is better)",
            self.folds, self.metric
        )?;
        writeln!(f, "{:>10} {:>10} {:>10}", "lambda", "loss scale", "score")?;
        for (i, t) in self.trials.iter().enumerate() {
            let mark = if i == self.best { "  ← chosen" } else { "" };
            writeln!(
                f,
                "{:>10} {:>10} {:>10.4}{mark}",
                t.lambda, t.loss_scale, t.score
            )?;
        }
        Ok(())
    }
}

impl Trained {
    /// A human-readable summary of the run on the dataset called `dataset`: learner, kind,
    /// objective, iterations and time; the certified gap where there is one; the bias (grid)
    /// or LEARCH's log-cost bias; per tabular example the share of demonstrated actions that
    /// are optimal under the learned reward; one line per feature weight.
    pub fn summary(&self, dataset: &str) -> String {
        let m = &self.model;
        let kind = m.kind.name();
        let mut out = format!(
            "trained {} ({kind}) on {dataset}: objective {:.6} after {} iterations in {:.2} s\n",
            m.algorithm, m.objective, m.iterations, self.seconds
        );
        out += &format!("λ = {} {}\n", m.lambda, self.lambda_choice);
        if let Some(g) = m.training.get("gap").and_then(|g| g.as_f64()) {
            let rel = m.training["relative_gap"].as_f64().unwrap_or(f64::NAN);
            out += &format!(
                "certified gap {g:.3e} (relative {rel:.1e}): the optimum of the objective is ≥ {:.6}\n",
                m.objective - g
            );
        }
        if matches!(m.cost, CostModel::Learch(_)) {
            out += &format!(
                "log-cost bias {:.4} (LEARCH: log c = bias + w·φ + trees)\n",
                m.bias()
            );
        } else if m.kind == ModelKind::Grid {
            out += &format!("bias {:.4}\n", m.bias());
        }
        let gaps = m
            .training
            .get("expert_policy_gap")
            .and_then(|g| g.as_array());
        for (i, g) in gaps.into_iter().flatten().enumerate() {
            out += &format!(
                "example {i}: demonstrated actions optimal under the learned reward: {:.1}% (max Q-gap {:.3e})\n",
                100.0 * g["agreement"].as_f64().unwrap_or(0.0),
                g["max_gap"].as_f64().unwrap_or(0.0)
            );
        }
        for (n, w) in m.feature_names.iter().zip(m.weights()) {
            out += &format!("  {n:>12} {w:>10.4}\n");
        }
        out
    }
}
