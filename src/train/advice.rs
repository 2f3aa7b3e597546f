//! What a user should know before and after a run: [`Advice`].

use super::{Algorithm, Dataset, LambdaChoice, TrainConfig, Trained};
use thiserror::Error;

/// Something worth saying before a run ([`Dataset::advice`]).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Advice {
    #[error("example {example}: the demonstrations stop after at most {steps} steps without reaching a terminal, but the discount gives the later steps {:.0}% of the flow, so the expert's visitation is under-counted; train with horizon {steps} (steps) on the {steps}-step time-unrolled MDP", 100.0 * tail)]
    /// Tabular demonstrations that end before a terminal, where a horizon would model them.
    TruncatedDemos {
        /// The example, in file order.
        example: usize,
        /// The longest demonstration, in steps.
        steps: usize,
        /// γ^T, the share of the discounted flow after the demonstrations end.
        tail: f64,
    },
    #[error("the QP has about {variables} variables (one per state of every example) and may take minutes and gigabytes; algorithm bundle reaches the same optimum, with a certified gap, in seconds (Ctrl-C stops the solve)")]
    /// The QP would be large.
    LargeQp {
        /// Its variables, about one per state of every example.
        variables: usize,
    },
    /// After training: the learned reward's greedy policy disagrees with most demonstrated
    /// actions of an example ([`Trained::advice`]).
    #[error("example {example}: only {:.1}% of the demonstrated actions are optimal under the learned reward, so the model disagrees with most of the demonstrations; {}", 100.0 * agreement, if *selected { "λ was already chosen by cross-validation: try the action loss, other features, or the maxent learner" } else { "try choosing λ by cross-validation (select), a smaller λ, or the action loss" })]
    PolicyDisagrees {
        /// The example, in file order.
        example: usize,
        /// The share of demonstrated actions that are optimal (0–1).
        agreement: f64,
        /// Whether λ was chosen by cross-validation already.
        selected: bool,
    },
}

/// Below this share of optimal demonstrated actions [`Trained::advice`] warns.
pub const POLICY_AGREEMENT_WARNING: f64 = 0.5;

impl Trained {
    /// Records where λ came from, here and in the model's `training.lambda_choice`.
    pub(crate) fn set_lambda_choice(&mut self, choice: LambdaChoice) {
        self.model.training.lambda_choice = Some(choice.tag().to_string());
        self.lambda_choice = choice;
    }

    /// What a user should know about the trained model: tabular examples whose demonstrated
    /// actions are mostly not optimal under the learned reward (agreement below
    /// [`POLICY_AGREEMENT_WARNING`]).
    pub fn advice(&self) -> Vec<Advice> {
        let selected = matches!(self.lambda_choice, LambdaChoice::Selected { .. });
        let gaps = self.model.training.expert_policy_gap.as_deref();
        gaps.into_iter()
            .flatten()
            .enumerate()
            .filter_map(|(example, g)| {
                let agreement = g.agreement;
                (agreement < POLICY_AGREEMENT_WARNING).then_some(Advice::PolicyDisagrees {
                    example,
                    agreement,
                    selected,
                })
            })
            .collect()
    }
}

/// What training needs to know of a dataset beyond its contents.
impl Dataset {
    /// What a user should know before training `config` on this data (the run goes ahead
    /// either way): demonstrations cut short where `--horizon` is the right model, and a QP
    /// that will take minutes.
    pub fn advice(&self, config: &TrainConfig) -> Vec<Advice> {
        let mut out = Vec::new();
        if let (Dataset::Tabular(t), None) = (self, config.horizon) {
            for (example, steps, tail) in t.truncated_demos() {
                out.push(Advice::TruncatedDemos {
                    example,
                    steps,
                    tail,
                });
            }
        }
        if config.algorithm() == Algorithm::Qp {
            let variables = self.qp_variables();
            if variables > 50_000 {
                out.push(Advice::LargeQp { variables });
            }
        }
        out
    }
}
