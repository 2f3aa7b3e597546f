//! Weights of either sign for grid and graph costs, by complement features.
//!
//! The learners optimise over the positive-cost box (bias b ≥ ℓ + ε, every weight ≥ 0,
//! DESIGN "Positivity"), so a cost that *falls* with a feature (a track that is cheaper to
//! walk than open ground) cannot be represented. With signed weights each feature φ_j gets
//! its complement u_j − φ_j, u_j = max φ_j over the training cells (edges), and the learner
//! fits c(x) = b + Σ_j a_j·φ_j(x) + Σ_j c_j·(u_j − φ_j(x)) over the same box (a, c ≥ 0), so
//! every training cost stays ≥ b. The model folds it back onto the original features:
//!
//! c(x) = b' + Σ_j w_j·φ_j(x),  w_j = a_j − c_j,  b' = b + Σ_j c_j·u_j,
//!
//! which is exactly the set {(b', w): b' + Σ_j min(0, w_j)·u_j ≥ ℓ + ε}, i.e. every weight of
//! either sign with the cost ≥ ℓ + ε on the whole box [0, u] of the training features. On a
//! map with a feature above its training range a negative weight could take the cost lower,
//! so the model keeps b as its floor: c(x) = max(b, b' + w·φ(x)) (`cost_floor` in the file).
//! The regulariser acts on (b, a, c), λ/2(b² + ‖a‖² + ‖c‖²), and the stored objective is
//! that of the complement problem.

use super::{config_error, Dataset, TrainError, Trained};
use crate::data::{GraphDataset, GraphRecord, GridDataset, GridRecord};
use crate::learn::{GraphMap, GridMap};
use crate::model::CostModel;
use std::sync::Arc;

/// The complement offsets u_j (the largest value of each feature over the training cells
/// or edges) of a dataset.
#[derive(Debug, Clone, PartialEq)]
pub struct Complements {
    /// u_j, one per original feature.
    pub upper: Vec<f64>,
}

impl Complements {
    /// u_j = max φ_j over the unblocked cells of every map (0 for a feature that is 0
    /// everywhere: its complement is then 0 as well).
    pub fn of_grid(ds: &GridDataset) -> Complements {
        let d = ds.feature_names.len();
        let mut upper = vec![0.0f32; d];
        for rec in &ds.maps {
            let m = &rec.map;
            for (x, phi) in m.features().chunks_exact(d).enumerate() {
                if m.is_blocked(x) {
                    continue;
                }
                for (u, &f) in upper.iter_mut().zip(phi) {
                    *u = u.max(f);
                }
            }
        }
        Complements {
            upper: upper.into_iter().map(f64::from).collect(),
        }
    }

    /// u_j = max φ_j over the edges of every graph.
    pub fn of_graph(ds: &GraphDataset) -> Complements {
        let d = ds.feature_names.len();
        let mut upper = vec![0.0f64; d];
        for rec in &ds.graphs {
            for e in 0..rec.map.graph().n_edges() {
                for (u, &f) in upper.iter_mut().zip(rec.map.edge_features(e)) {
                    *u = u.max(f);
                }
            }
        }
        Complements { upper }
    }

    /// The dataset with every feature's complement appended (`not <name>`), layer d + j
    /// holding max(0, u_j − φ_j) (blocked cells, which may exceed u_j, get 0).
    pub fn expand_grid(&self, ds: &GridDataset) -> Result<GridDataset, TrainError> {
        let d = ds.feature_names.len();
        let upper: Vec<f32> = self.upper.iter().map(|&u| u as f32).collect();
        let maps = ds
            .maps
            .iter()
            .map(|rec| {
                let m = &rec.map;
                let mut features = Vec::with_capacity(m.features().len() * 2);
                for phi in m.features().chunks_exact(d) {
                    features.extend_from_slice(phi);
                    features.extend(phi.iter().zip(&upper).map(|(&f, &u)| (u - f).max(0.0)));
                }
                let blocked = m.blocked().map(<[bool]>::to_vec);
                let map = GridMap::new(m.rows(), m.cols(), 2 * d, features, blocked)
                    .map_err(|e| config_error("signed_weights", e.to_string()))?;
                Ok(GridRecord {
                    map: Arc::new(map),
                    ..rec.clone()
                })
            })
            .collect::<Result<Vec<_>, TrainError>>()?;
        GridDataset::new(self.names(&ds.feature_names), ds.connectivity, maps)
            .map_err(|e| config_error("signed_weights", e.to_string()))
    }

    /// The graph dataset with every edge feature's complement appended.
    pub fn expand_graph(&self, ds: &GraphDataset) -> Result<GraphDataset, TrainError> {
        let d = ds.feature_names.len();
        let graphs = ds
            .graphs
            .iter()
            .map(|rec| {
                let g = &rec.map;
                let mut features = Vec::with_capacity(g.graph().n_edges() * 2 * d);
                for e in 0..g.graph().n_edges() {
                    let phi = g.edge_features(e);
                    features.extend_from_slice(phi);
                    features.extend(phi.iter().zip(&self.upper).map(|(&f, &u)| (u - f).max(0.0)));
                }
                let map = GraphMap::new(g.graph().clone(), 2 * d, features)
                    .map_err(|e| config_error("signed_weights", e.to_string()))?;
                Ok(GraphRecord {
                    map: Arc::new(map),
                    ..rec.clone()
                })
            })
            .collect::<Result<Vec<_>, TrainError>>()?;
        GraphDataset::new_part(ds.origin, self.names(&ds.feature_names), graphs)
            .map_err(|e| config_error("signed_weights", e.to_string()))
    }

    fn names(&self, names: &[String]) -> Vec<String> {
        names
            .iter()
            .cloned()
            .chain(names.iter().map(|n| format!("not {n}")))
            .collect()
    }

    /// θ' = (b, a, c) of the complement problem folded onto the original features:
    /// (b + Σ c_j·u_j, a − c), and the floor b.
    pub fn fold(&self, theta: &[f64]) -> (Vec<f64>, f64) {
        let d = self.upper.len();
        let (b, a, c) = (theta[0], &theta[1..=d], &theta[d + 1..]);
        let bias = b + c.iter().zip(&self.upper).map(|(c, u)| c * u).sum::<f64>();
        let folded = std::iter::once(bias)
            .chain(a.iter().zip(c).map(|(a, c)| a - c))
            .collect();
        (folded, b)
    }

    /// The folded cost of θ' = (b, a, c): the linear model (b + Σ c_j·u_j, a − c) with
    /// its floor b.
    pub fn cost(&self, theta: &[f64]) -> CostModel {
        let (folded, floor) = self.fold(theta);
        CostModel::Linear {
            bias: folded[0],
            weights: folded[1..].to_vec(),
            floor: Some(floor),
        }
    }

    /// Cost-form path features Φ = (Φ₀, Φ_1..d) (Φ₀ the path's length, or edges) with the
    /// complements' appended: Σ over the path of u_j − φ_j is u_j·Φ₀ − Φ_j (the features
    /// within their training range).
    pub fn lift(&self, phi: Vec<f64>) -> Vec<f64> {
        let extra: Vec<f64> = self
            .upper
            .iter()
            .zip(&phi[1..])
            .map(|(u, p)| u * phi[0] - p)
            .collect();
        phi.into_iter().chain(extra).collect()
    }

    /// θ = (b', w) of a signed model as a start of the complement problem: a = max(w, 0),
    /// c = max(−w, 0), b = b' − Σ c_j·u_j (its fold is θ again); the learner clips it into
    /// its box.
    pub fn unfold(&self, theta: &[f64]) -> Vec<f64> {
        let w = &theta[1..];
        let c: Vec<f64> = w.iter().map(|w| (-w).max(0.0)).collect();
        let b = theta[0] - c.iter().zip(&self.upper).map(|(c, u)| c * u).sum::<f64>();
        std::iter::once(b)
            .chain(w.iter().map(|w| w.max(0.0)))
            .chain(c)
            .collect()
    }
}

/// What [`train_signed`] trains: the expanded dataset and its complements.
pub(crate) fn expand(dataset: &Dataset) -> Result<(Dataset, Complements), TrainError> {
    match dataset {
        Dataset::Grid(ds) => {
            let k = Complements::of_grid(ds);
            Ok((Dataset::Grid(k.expand_grid(ds)?), k))
        }
        Dataset::Graph(ds) => {
            let k = Complements::of_graph(ds);
            Ok((Dataset::Graph(k.expand_graph(ds)?), k))
        }
        Dataset::Tabular(_) => Err(config_error(
            "signed_weights",
            "tabular rewards already take weights of either sign",
        )),
    }
}

/// Trains with weights of either sign: the complement problem through `train` (λ chosen,
/// waypoints completed, checkpoints written and resumed as for any run), its model folded
/// back onto the original features with its floor.
pub(crate) fn train_signed(
    dataset: &Dataset,
    config: &super::TrainConfig,
    train: impl FnOnce(&Dataset, &super::TrainConfig) -> Result<Trained, TrainError>,
) -> Result<Trained, TrainError> {
    let (expanded, complements) = expand(dataset)?;
    train_expanded(dataset, &expanded, &complements, config, train)
}

/// [`train_signed`] on `expanded`, the dataset [`expand`] made of `dataset` with
/// `complements`.
pub(crate) fn train_expanded(
    dataset: &Dataset,
    expanded: &Dataset,
    complements: &Complements,
    config: &super::TrainConfig,
    train: impl FnOnce(&Dataset, &super::TrainConfig) -> Result<Trained, TrainError>,
) -> Result<Trained, TrainError> {
    let inner = super::TrainConfig {
        signed_weights: Some(false),
        learner: config
            .learner
            .with_start(config.learner.start().map(|s| complements.unfold(s))),
        ..config.clone()
    };
    let mut t = train(expanded, &inner)?;
    t.model.feature_names = dataset_feature_names(dataset);
    t.model.cost = complements.cost(&t.model.theta());
    t.model.training.signed_weights = Some(complements.upper.clone());
    Ok(t)
}

fn dataset_feature_names(dataset: &Dataset) -> Vec<String> {
    match dataset {
        Dataset::Grid(ds) => ds.feature_names.clone(),
        Dataset::Graph(ds) => ds.feature_names.clone(),
        Dataset::Tabular(_) => Vec::new(),
    }
}
