//! What a training run reports beside the weights: the model file's `training` object
//! (DESIGN §3), typed. Every field is optional — a learner fills the ones that mean
//! something for it — and keys this version does not know (files written by a later one)
//! are kept in [`TrainingReport::other`] and written back, so a model read and written
//! loses nothing. Non-finite numbers (an infinite gap before the first bound) are absent.

use crate::learn::subgradient::Mode;
use crate::learn::{PolicyGap, StopReason};
use serde::{Deserialize, Serialize};

/// The `training` object of a model file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct TrainingReport {
    // ---- the data and the run ----
    /// The dataset file trained on (set by the command line).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dataset: Option<String>,
    /// Learner examples: grid paths, graph routes, tabular examples.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub examples: Option<usize>,
    /// Grid maps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub maps: Option<usize>,
    /// Graphs (of a graph dataset).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub graphs: Option<usize>,
    /// Tabular: the time-unrolled horizon trained on, in steps; grid MaxEnt: its horizon,
    /// in steps or as a multiple of the expert's moves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub horizon: Option<HorizonReport>,
    /// Wall-clock seconds of the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seconds: Option<f64>,
    /// Weights of either sign (`--signed-weights`): the complement offsets u_j, the
    /// largest training value of each feature (`mmp::train::signed`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub signed_weights: Option<Vec<f64>>,
    /// How cross-validation chose the weights' signs: `{"signed": bool, "signed_score",
    /// "nonnegative_score", "difference_se"}` (`mmp::train::SignSelection`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sign_selection: Option<serde_json::Value>,
    /// Where λ came from: `given`, `chosen` (cross-validation) or why the default was used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda_choice: Option<String>,
    /// The cross-validation table ([`crate::select::Selection`], serialised).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub selection: Option<serde_json::Value>,
    /// LEARCH: where the number of trees came from: `given`, `automatic cross-validation`
    /// or `default`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trees_choice: Option<String>,
    /// LEARCH: the cross-validation table of the number of trees
    /// ([`crate::train::trees::TreeSelection`], serialised).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tree_selection: Option<serde_json::Value>,
    /// Tabular: per example, how far the demonstrated actions are from optimal under the
    /// learned reward.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expert_policy_gap: Option<Vec<PolicyGap>>,

    // ---- the certificate (bundle, subgradient) ----
    /// The relative gap asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Why the learner stopped.
    pub stop: Option<StopReason>,
    /// A proven lower bound on the optimum of the objective.
    #[serde(default, skip_serializing_if = "absent", with = "finite")]
    pub lower_bound: Option<f64>,
    /// objective − lower bound (≥ the true suboptimality of the weights).
    #[serde(default, skip_serializing_if = "absent", with = "finite")]
    pub gap: Option<f64>,
    /// gap / |objective|.
    #[serde(default, skip_serializing_if = "absent", with = "finite")]
    pub relative_gap: Option<f64>,
    /// Loss-augmented planning calls.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub oracle_calls: Option<u64>,
    /// Bundle: cached cutting planes at the end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planes: Option<usize>,
    /// Subgradient: the step rule (`1/t`, `const:A`, `sqrt:C`); LEARCH and coactive: the
    /// step size.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<Step>,
    /// Subgradient: batch or online.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<Mode>,
    /// Subgradient: the shuffling seed (online mode); coactive: the query order's seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Subgradient: c(best iterate) and c(averaged iterate).
    #[serde(default, skip_serializing_if = "absent", with = "finite")]
    pub best_objective: Option<f64>,
    #[serde(default, skip_serializing_if = "absent", with = "finite")]
    /// Subgradient: c(averaged iterate).
    pub averaged_objective: Option<f64>,

    // ---- other learners ----
    /// QP: Clarabel's status, and the size of the compact QP.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub status: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// QP: its variables.
    pub variables: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// QP: its constraints.
    pub constraints: Option<usize>,
    /// MaxEnt: ‖∇‖ at the end (tabular), the projected gradient's norm and the objective
    /// of every iteration (grid).
    #[serde(default, skip_serializing_if = "absent", with = "finite")]
    pub gradient_norm: Option<f64>,
    #[serde(default, skip_serializing_if = "absent", with = "finite")]
    /// Grid MaxEnt: the projected gradient's norm at the end.
    pub projected_gradient: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Grid MaxEnt: the objective of every iteration.
    pub history: Option<Vec<f64>>,
    /// Projection and LEARCH: what the model's `objective` measures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objective_is: Option<String>,
    /// Projection: whether the margin fell below ε, the margins, the mixture weights over
    /// the `rewards` found, and the mixture's distance to the expert.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub converged: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Projection: the margin of each round.
    pub margins: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Projection: the mixture weights over `rewards`.
    pub mixture: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "absent", with = "finite")]
    /// Projection: the mixture's distance to the expert's feature expectations.
    pub mixture_distance: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Projection: the reward of each round.
    pub rewards: Option<Vec<Vec<f64>>>,
    /// LEARCH: tree depth, multiplicative margin (grid) and number of trees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// LEARCH on grids: the multiplicative margin α.
    pub margin: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// LEARCH: trees fitted.
    pub trees: Option<usize>,
    /// Waypoint demonstrations: the CCCP rounds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latent: Option<LatentReport>,
    /// Coactive learning (`mmp interactive --mode coactive`): the user's window in moves,
    /// the step rule's options, which iterate is the model, and the regret of each round.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Coactive: whether each update is normalised by ‖Δ‖.
    pub normalized: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Coactive: whether the model is the averaged iterate.
    pub averaged: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Coactive: which iterate the model is (`averaged` or `last`).
    pub iterate: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Coactive: the regret of each round.
    pub regret: Option<Vec<f64>>,
    /// `mmp interactive --mode dagger`: its rounds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dagger: Option<serde_json::Value>,

    /// Keys this version does not know, kept as they were.
    #[serde(flatten)]
    pub other: serde_json::Map<String, serde_json::Value>,
}

/// A horizon: a number of steps, or a rule (`"2 × expert moves"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum HorizonReport {
    /// A number of steps.
    Steps(usize),
    /// A rule, such as `2 × expert moves`.
    Rule(String),
}

/// A step rule (subgradient, written as text) or a step size (LEARCH).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Step {
    /// A step rule, as text (`1/t`, `const:A`, `sqrt:C`).
    Rule(String),
    /// A step size.
    Size(f64),
}

/// How CCCP completed waypoint demonstrations (`stopped` and `best_round` are absent from
/// files written before November 2026).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct LatentReport {
    /// Waypoint demonstrations completed.
    pub waypoint_demos: usize,
    /// Every round of the kept run: its objective and how many completed paths changed.
    pub rounds: Vec<LatentRound>,
    /// Whether the kept round is the one where the completions settled.
    pub converged: bool,
    /// Why the run ended.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub stopped: String,
    #[serde(skip_serializing_if = "is_zero")]
    /// The round kept (the lowest objective).
    pub best_round: usize,
    /// Which of the `starts` starting costs gave the kept run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    /// Starting costs tried.
    pub starts: Option<usize>,
}

/// One CCCP round.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatentRound {
    /// Round k (from 1).
    pub round: usize,
    #[serde(with = "finite_plain")]
    /// The objective of the round's model.
    pub objective: f64,
    /// Completed paths that changed after it.
    pub changed: usize,
}

/// Reads a `training` object whatever it holds: typed where its known keys have the types
/// this version writes, otherwise (a file from another version) kept whole in
/// [`TrainingReport::other`] — a model never fails to load over its report.
pub fn lenient<'de, D: serde::Deserializer<'de>>(d: D) -> Result<TrainingReport, D::Error> {
    let value = serde_json::Value::deserialize(d)?;
    Ok(
        match serde_json::from_value::<TrainingReport>(value.clone()) {
            Ok(r) => r,
            Err(_) => TrainingReport {
                other: match value {
                    serde_json::Value::Object(map) => map,
                    other => [("report".to_string(), other)].into_iter().collect(),
                },
                ..Default::default()
            },
        },
    )
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// Whether an optional number is left out of the file (absent or not finite).
fn absent(v: &Option<f64>) -> bool {
    !v.is_some_and(f64::is_finite)
}

/// `Some(x)` when `x` is finite, else `None` (JSON has no infinities).
pub fn finite_value(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Optional numbers that are absent, or `null` in older files, when not finite.
mod finite {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(x) if x.is_finite() => s.serialize_some(x),
            _ => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.filter(|x| x.is_finite()))
    }
}

/// A number written as `null` when not finite and read back as NaN.
mod finite_plain {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_keys_are_typed_and_unknown_ones_survive_a_round_trip() {
        let text = r#"{"gap": 1e-7, "lower_bound": null, "stop": "converged", "step": "1/t",
            "oracle_calls": 40, "from_the_future": {"x": [1, 2]}}"#;
        let r: TrainingReport = serde_json::from_str(text).unwrap();
        assert_eq!(r.gap, Some(1e-7));
        assert_eq!(r.lower_bound, None);
        assert_eq!(r.stop, Some(StopReason::Converged));
        assert_eq!(r.step, Some(Step::Rule("1/t".into())));
        assert_eq!(r.oracle_calls, Some(40));
        let back: serde_json::Value = serde_json::to_value(&r).unwrap();
        assert_eq!(back["from_the_future"]["x"][1], 2);
        assert!(back.get("lower_bound").is_none(), "{back}");
        let learch: TrainingReport = serde_json::from_str(r#"{"step": 0.5, "trees": 3}"#).unwrap();
        assert_eq!(learch.step, Some(Step::Size(0.5)));
        let infinite = TrainingReport {
            gap: Some(f64::INFINITY),
            ..Default::default()
        };
        assert_eq!(serde_json::to_string(&infinite).unwrap(), "{}");
        // a known key of another type: the report is kept whole, not refused
        #[derive(serde::Deserialize)]
        struct File {
            #[serde(deserialize_with = "lenient")]
            training: TrainingReport,
        }
        let odd: File =
            serde_json::from_str(r#"{"training": {"gap": "small", "trees": 2}}"#).unwrap();
        assert_eq!(odd.training.gap, None);
        assert_eq!(odd.training.other["gap"], "small");
        assert_eq!(odd.training.other["trees"], 2);
    }
}
