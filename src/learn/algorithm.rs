//! Which learner: the names every front end and file uses for them.

use serde::{Deserialize, Serialize};

/// The learner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// MMP by the bundle (cutting-plane) method, with a certified optimality gap.
    #[default]
    Bundle,
    /// MMP by the paper's subgradient method.
    Subgradient,
    /// MMP by the paper's "problem-specific" QP, solved exactly with Clarabel.
    Qp,
    /// Maximum (causal) entropy IRL.
    MaxEnt,
    /// Abbeel & Ng's projection method (tabular data).
    Projection,
    /// LEARCH/MMPBoost: nonlinear costs from regression trees.
    Learch,
}

crate::names::named_enum!(Algorithm, "learner", {
    Bundle => "bundle",
    Subgradient => "subgradient",
    Qp => "qp",
    MaxEnt => "maxent",
    Projection => "projection",
    Learch => "learch",
});

impl Algorithm {
    /// Whether it minimises the MMP objective (and so takes λ selection and checkpoints).
    pub fn is_mmp(self) -> bool {
        matches!(
            self,
            Algorithm::Bundle | Algorithm::Subgradient | Algorithm::Qp
        )
    }
}
