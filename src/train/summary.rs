//! What a finished training run prints: the cross-validation table and the summary of the
//! model (objective, certified gap, bias, per-example policy agreement, weights).

use super::Trained;
use crate::model::{CostModel, ModelKind};
use crate::select::{HeldOut, Selection};
use std::fmt;

/// Beyond this many examples the summary gives their mean and the worst ones.
pub const SUMMARY_ROWS: usize = 5;
/// Beyond this many features the summary gives the largest weights only.
pub const SUMMARY_FEATURES: usize = 24;

impl fmt::Display for Selection {
    /// The validation table: one row per (λ, loss scale) with its score, the chosen row marked.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let held_out = match self.held_out {
            HeldOut::Examples => "examples",
            HeldOut::Demonstrations => "demonstrations",
        };
        writeln!(
            f,
            "selection by {}-fold cross-validation over held-out {held_out}; score: {} (lower is better)",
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
        let mut out = if m.objective.is_finite() {
            format!(
                "trained {} ({kind}) on {dataset}: objective {:.6} after {} iterations in {:.2} s\n",
                m.algorithm, m.objective, m.iterations, self.seconds
            )
        } else {
            format!(
                "trained {} ({kind}) on {dataset}: {} iterations in {:.2} s{}\n",
                m.algorithm,
                m.iterations,
                self.seconds,
                match &m.cost {
                    crate::model::CostModel::Learch(l)
                        if l.trees.is_empty() && l.base.is_some() =>
                        " (no trees: the linear model it boosts on alone scored best)",
                    _ => "",
                }
            )
        };
        match &self.trees_choice {
            Some(choice) => {
                let trees = m.training.trees.unwrap_or(m.iterations);
                out += &format!("trees = {trees} {choice}\n");
                if let crate::train::TreesChoice::Selected(s) = choice {
                    out += &format!("{s}");
                }
            }
            None => out += &format!("λ = {} {}\n", m.lambda, self.lambda_choice),
        }
        if let Some(s) = &self.signs {
            out += &if s.signed {
                format!("weights of either sign, chosen by cross-validation (score {:.4}; {:.4} with nonnegative weights, better by more than the standard error {:.4})\n", s.signed_score, s.nonnegative_score, s.difference_se)
            } else {
                format!("nonnegative weights, chosen by cross-validation (score {:.4}; {:.4} with weights of either sign, not better by more than the standard error {:.4})\n", s.nonnegative_score, s.signed_score, s.difference_se)
            };
        }
        if let Some(g) = m.training.gap {
            let rel = m.training.relative_gap.unwrap_or(f64::NAN);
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
        if let CostModel::Linear {
            floor: Some(floor), ..
        } = m.cost
        {
            out += &format!(
                "weights of either sign: cost = max({floor:.4}, bias + w·φ), ≥ {floor:.4} on the training features' range\n"
            );
        }
        let gaps: Vec<(usize, f64, f64)> = m
            .training
            .expert_policy_gap
            .iter()
            .flatten()
            .enumerate()
            .map(|(i, g)| (i, g.agreement, g.max_gap))
            .collect();
        let line = |(i, agreement, gap): (usize, f64, f64)| {
            format!(
                "example {i}: demonstrated actions optimal under the learned reward: {:.1}% (max Q-gap {gap:.3e})\n",
                100.0 * agreement
            )
        };
        if gaps.len() <= SUMMARY_ROWS {
            gaps.iter().for_each(|&g| out += &line(g));
        } else {
            let mean = gaps.iter().map(|g| g.1).sum::<f64>() / gaps.len() as f64;
            out += &format!(
                "{} examples: demonstrated actions optimal under the learned reward: {:.1}% on average; the {} worst:\n",
                gaps.len(),
                100.0 * mean,
                SUMMARY_ROWS
            );
            let mut worst = gaps.clone();
            worst.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
            worst
                .iter()
                .take(SUMMARY_ROWS)
                .for_each(|&g| out += &format!("  {}", line(g)));
            out += "  (every example: training.expert_policy_gap in the model file)\n";
        }
        let weights: Vec<(&String, f64)> = m
            .feature_names
            .iter()
            .zip(m.weights().iter().copied())
            .collect();
        if weights.len() <= SUMMARY_FEATURES {
            for (n, w) in weights {
                out += &format!("  {n:>12} {w:>10.4}\n");
            }
        } else {
            let mut largest = weights.clone();
            largest.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            out += &format!(
                "{} weights; the {SUMMARY_ROWS} largest in magnitude (all of them: the model file):\n",
                weights.len()
            );
            for (n, w) in largest.into_iter().take(SUMMARY_ROWS) {
                out += &format!("  {n:>12} {w:>10.4}\n");
            }
        }
        out
    }
}
