//! LEARCH / MMPBoost (Ratliff, Silver & Bagnell 2009; Ratliff et al. 2007): functional-gradient
//! learning of nonlinear grid costs with exponentiated updates.
//!
//! The cost is `c(x) = exp(s(x))`, `s(x) = θ·(1, φ(x)) + Σ_k η_k h_k(φ(x))`, positive by
//! construction. Each iteration plans every example on the loss-augmented map
//! `c(x)·(1 − α m(x))` (a multiplicative margin, 0 ≤ α < 1, keeps it positive), and forms the
//! functional gradient of Σ_i [cost(expert_i) − cost_aug(plan_i)] with respect to c at each
//! visited cell: `g(x) = visits_expert(x) − visits_plan(x)` (a move of length len visits each
//! end by len/2). Descending means raising s where the plan went and lowering it where the
//! expert went:
//! * **trees** (MMPBoost): fit a small regression tree h to targets −sign(g) with weights |g|
//!   and set s ← s + η_t h;
//! * **log-linear**: step θ along −Σ_x g(x) c(x) (1, φ(x)) (the gradient in θ of the same
//!   objective), normalised, with size η_t.
//!
//! η_t = η/√t.

use super::tree::Tree;
use super::{GridExample, GridMap, LearnError, TabularExample};
use crate::plan::grid::move_length;
use crate::plan::Planner;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// A LEARCH cost model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearchModel {
    /// θ of the log-linear part, (bias, w_1..w_d).
    pub theta: Vec<f64>,
    /// The regression trees, in fitting order.
    pub trees: Vec<Tree>,
    /// η_k per tree.
    pub steps: Vec<f64>,
    /// A linear cost the boosted part multiplies, θ_b = (bias, w_1..w_d): c(x) =
    /// (θ_b·(1, x))·exp(s(x)). `None`: c(x) = exp(s(x)). LEARCH on graphs boosts on top of
    /// the default linear learner's model (edge costs grow with length, which piecewise
    /// constant trees alone cannot follow).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<Vec<f64>>,
}

impl LearchModel {
    /// c(x) = exp(s(x)), times the base cost θ_b·(1, x) when the model has one (x as the
    /// trees read it, `f32`).
    pub fn cost(&self, phi: &[f32]) -> f64 {
        let c = self.log_cost(phi).exp();
        match self.base {
            Some(_) => self.base_cost(phi) * c,
            None => c,
        }
    }
    /// The base cost θ_b·(1, x) (1 without a base).
    pub fn base_cost(&self, phi: &[f32]) -> f64 {
        match &self.base {
            Some(b) => {
                let mut lin = b[0];
                for (w, f) in b[1..].iter().zip(phi) {
                    lin += w * *f as f64;
                }
                lin
            }
            None => 1.0,
        }
    }
    /// s(x), the boosted log-cost (without the base).
    pub fn log_cost(&self, phi: &[f32]) -> f64 {
        let mut s = self.theta[0];
        for (w, f) in self.theta[1..].iter().zip(phi) {
            s += w * *f as f64;
        }
        for (t, e) in self.trees.iter().zip(&self.steps) {
            s += e * t.predict(phi);
        }
        s
    }
    /// The cost map of `map` (+∞ on blocked cells).
    pub fn cost_map(&self, map: &GridMap) -> Vec<f64> {
        (0..map.rows() * map.cols())
            .map(|x| {
                if map.is_blocked(x) {
                    f64::INFINITY
                } else {
                    self.cost(map.cell(x))
                }
            })
            .collect()
    }
    /// The cost [`LearchModel::cost`] of every edge of a graph (its features as `f32`, as
    /// the trees split them).
    pub fn edge_costs(&self, graph: &super::GraphMap) -> Vec<f64> {
        let mut phi = vec![0.0f32; graph.dim()];
        (0..graph.graph().n_edges())
            .map(|e| {
                for (p, v) in phi.iter_mut().zip(graph.edge_features(e)) {
                    *p = *v as f32;
                }
                self.cost(&phi)
            })
            .collect()
    }
    /// The reward −exp(s(f)) of every row of a tabular feature block.
    pub fn tabular_reward(&self, features: &crate::mdp::Features) -> Vec<f64> {
        let mut phi = vec![0.0f32; features.dim()];
        (0..features.n_rows())
            .map(|sa| {
                for (p, v) in phi.iter_mut().zip(features.row(sa)) {
                    *p = *v as f32;
                }
                -self.cost(&phi)
            })
            .collect()
    }
    /// Checks dimensions and tree structure.
    pub fn validate(&self, dim: usize) -> Result<(), super::FieldError> {
        use super::FieldError;
        if self.theta.len() != dim + 1 {
            return Err(FieldError::new(
                "theta",
                format!("{} entries, expected {}", self.theta.len(), dim + 1),
            ));
        }
        if self.trees.len() != self.steps.len() {
            return Err(FieldError::new("steps", "trees and steps differ in length"));
        }
        if let Some(b) = &self.base {
            if b.len() != dim + 1 {
                return Err(FieldError::new(
                    "base",
                    format!("{} entries, expected {}", b.len(), dim + 1),
                ));
            }
            if let Some(i) = b.iter().position(|v| !v.is_finite()) {
                return Err(FieldError::new(format!("base[{i}]"), "not a finite number"));
            }
        }
        for (k, t) in self.trees.iter().enumerate() {
            t.validate(dim)
                .map_err(|e| e.within(&format!("trees[{k}]")))?;
        }
        if let Some(i) = self.theta.iter().position(|v| !v.is_finite()) {
            return Err(FieldError::new(
                format!("theta[{i}]"),
                "not a finite number",
            ));
        }
        if let Some(i) = self.steps.iter().position(|v| !v.is_finite()) {
            return Err(FieldError::new(
                format!("steps[{i}]"),
                "not a finite number",
            ));
        }
        Ok(())
    }
}

/// The distinct maps (by address) of `maps`, in first-seen order, and the index of each
/// item's map among them.
fn distinct<'a, T>(
    maps: impl Iterator<Item = &'a std::sync::Arc<T>>,
) -> (Vec<&'a std::sync::Arc<T>>, Vec<usize>) {
    let mut out: Vec<&std::sync::Arc<T>> = Vec::new();
    let index = maps
        .map(
            |m| match out.iter().position(|o| std::sync::Arc::ptr_eq(o, m)) {
                Some(k) => k,
                None => {
                    out.push(m);
                    out.len() - 1
                }
            },
        )
        .collect();
    (out, index)
}

/// Per example: the functional gradient per visited cell, and the hinge.
type Planned = (Vec<(usize, f64)>, f64);

/// Parameters of LEARCH.
#[derive(Debug, Clone, PartialEq)]
pub struct LearchParams {
    /// Trees to fit (iterations).
    pub iterations: usize,
    /// η of η_t = η/√t.
    pub step: f64,
    /// Tree depth (0: the log-linear variant, no trees).
    pub depth: usize,
    /// The fewest samples a tree leaf may hold.
    pub min_leaf: usize,
    /// Multiplicative margin α ∈ [0, 1): loss-augmented cost c·(1 − α m).
    pub margin: f64,
}

impl Default for LearchParams {
    fn default() -> Self {
        LearchParams {
            iterations: 100,
            step: 0.5,
            depth: 3,
            min_leaf: 5,
            margin: 0.5,
        }
    }
}

/// The fit and its history (Σ_i [cost(expert) − cost_aug(plan)] / n per iteration).
#[derive(Debug, Clone, PartialEq)]
pub struct LearchFit {
    /// The fitted model.
    pub model: LearchModel,
    /// Σ_i [cost(expert) − cost_aug(plan)] / n at each iteration.
    pub history: Vec<f64>,
}

fn visits(
    path: &[(usize, usize)],
    cols: usize,
    scale: &dyn Fn(usize) -> f64,
    out: &mut std::collections::HashMap<usize, f64>,
    sign: f64,
) {
    for w in path.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = move_length(a, b);
        for c in [a, b] {
            let x = c.0 * cols + c.1;
            *out.entry(x).or_insert(0.0) += sign * 0.5 * len * scale(x);
        }
    }
}

impl LearchParams {
    /// Adds round `t`'s tree and reports the round (objective = the last entry of
    /// `history`); true when the observer asks to stop.
    fn boost(
        &self,
        model: &mut LearchModel,
        samples: &[(&[f32], f64)],
        t: usize,
        history: &[f64],
        n_examples: usize,
        observer: &mut dyn crate::learn::Observer,
    ) -> bool {
        self.update(model, samples, t);
        let record = crate::learn::IterationRecord::plain(
            t,
            history.last().copied().unwrap_or(f64::NAN),
            history.iter().copied().fold(f64::INFINITY, f64::min),
            (t * n_examples) as u64,
            &model.theta,
        );
        observer.observe(&record) == crate::learn::Control::Stop
    }

    /// One functional-gradient step from samples (φ, g): g > 0 where the expert goes more
    /// than the plan (lower the cost there), g < 0 where the plan goes more.
    fn update(&self, model: &mut LearchModel, samples: &[(&[f32], f64)], t: usize) {
        let d = model.theta.len() - 1;
        let eta = self.step / (t as f64).sqrt();
        if self.depth == 0 {
            // log-linear: θ ← θ − η normalise(Σ g c (1, φ))
            let mut grad = vec![0.0; d + 1];
            for &(phi, g) in samples {
                let c = model.log_cost(phi).exp();
                grad[0] += g * c;
                for j in 0..d {
                    grad[j + 1] += g * c * phi[j] as f64;
                }
            }
            let n = grad.iter().map(|v| v * v).sum::<f64>().sqrt();
            if n > 0.0 {
                model
                    .theta
                    .iter_mut()
                    .zip(&grad)
                    .for_each(|(th, gj)| *th -= eta * gj / n);
            }
        } else {
            let x: Vec<&[f32]> = samples.iter().map(|s| s.0).collect();
            let y: Vec<f64> = samples.iter().map(|s| -s.1.signum()).collect();
            let w: Vec<f64> = samples.iter().map(|s| s.1.abs()).collect();
            let tree = Tree::fit(&x, &y, &w, self.depth, self.min_leaf);
            model.trees.push(tree);
            model.steps.push(eta);
        }
    }

    /// Checks the parameters and that there are examples.
    fn check(&self, n_examples: usize) -> Result<(), LearnError> {
        if n_examples == 0 {
            return Err(LearnError::NoExamples);
        }
        let ok = (0.0..1.0).contains(&self.margin) && self.step.is_finite() && self.step > 0.0;
        if !ok || self.iterations == 0 {
            return Err(LearnError::Param {
                name: "learch",
                message: "margin must lie in [0, 1), step be > 0 and iterations ≥ 1".into(),
            });
        }
        Ok(())
    }

    /// Fits on tabular examples (which must share one feature dimension): the reward of a
    /// state-action row with features f is r = −exp(s(f)). Loss-augmented planning maximises
    /// (r + l)·μ by value iteration (the loss is added, not multiplied: value iteration needs no
    /// positive costs, so `margin` is unused here). The functional gradient of
    /// Σ_i β_i [c·μ_i − min_μ (c − l)·μ] / n at a feature point is the sum of
    /// β_i (μ_i − μ*_i)/n over the rows that share those features.
    /// Reports every boosting round to `observer` (which may stop the fit).
    pub fn fit_tabular_observed(
        &self,
        examples: &[TabularExample],
        observer: &mut dyn crate::learn::Observer,
    ) -> Result<LearchFit, LearnError> {
        self.check(examples.len())?;
        let d = examples[0].features().dim();
        if let Some(i) = examples.iter().position(|e| e.features().dim() != d) {
            return Err(LearnError::Example {
                example: i,
                message: format!(
                    "{} features, example 0 has {d}",
                    examples[i].features().dim()
                ),
            });
        }
        // f32 feature rows (the trees split on f32) and, per example, each row's distinct
        // feature point
        let mut points: Vec<Vec<f32>> = Vec::new();
        let mut index = std::collections::HashMap::<Vec<u32>, usize>::new();
        let row_point: Vec<Vec<usize>> = examples
            .iter()
            .map(|e| {
                (0..e.features().n_rows())
                    .map(|sa| {
                        let p: Vec<f32> = e.features().row(sa).iter().map(|v| *v as f32).collect();
                        let key: Vec<u32> = p.iter().map(|v| v.to_bits()).collect();
                        *index.entry(key).or_insert_with(|| {
                            points.push(p);
                            points.len() - 1
                        })
                    })
                    .collect()
            })
            .collect();
        let mut model = LearchModel {
            theta: vec![0.0; d + 1],
            trees: Vec::new(),
            steps: Vec::new(),
            base: None,
        };
        let n = examples.len() as f64;
        let mut history = Vec::with_capacity(self.iterations);
        // s per feature point, kept up to date tree by tree as the grid fit does
        let incremental = self.depth > 0;
        let mut point_log: Vec<f64> = points.iter().map(|p| model.log_cost(p)).collect();
        for t in 1..=self.iterations {
            if !incremental {
                point_log = points.iter().map(|p| model.log_cost(p)).collect();
            }
            let point_cost: Vec<f64> = point_log.iter().map(|s| s.exp()).collect();
            let per: Vec<Result<Planned, LearnError>> = examples
                .par_iter()
                .zip(&row_point)
                .enumerate()
                .map(|(i, (e, rp))| {
                    let cost: Vec<f64> = rp.iter().map(|&k| point_cost[k]).collect();
                    let reward: Vec<f64> = cost.iter().zip(e.loss()).map(|(c, l)| l - c).collect();
                    let plan = e
                        .planner()
                        .plan(e.mdp(), &reward)
                        .map_err(|source| LearnError::Plan { example: i, source })?;
                    let s = e.weight() / n;
                    let hinge = s * (super::dot(&cost, e.expert_visitation()) + plan.objective);
                    let g: Vec<(usize, f64)> = rp
                        .iter()
                        .zip(e.expert_visitation())
                        .zip(&plan.visitation)
                        .map(|((&k, a), b)| (k, s * (a - b)))
                        .filter(|(_, v)| *v != 0.0)
                        .collect();
                    Ok((g, hinge))
                })
                .collect();
            let mut acc = vec![0.0; points.len()];
            let mut obj = 0.0;
            for r in per {
                let (g, h) = r?;
                obj += h;
                for (k, v) in g {
                    acc[k] += v;
                }
            }
            history.push(obj);
            let samples: Vec<(&[f32], f64)> = acc
                .iter()
                .enumerate()
                .filter(|&(_, &v)| v.abs() > 1e-12)
                .map(|(k, v)| (&points[k][..], *v))
                .collect();
            if samples.is_empty() {
                break;
            }
            let stop = self.boost(&mut model, &samples, t, &history, examples.len(), observer);
            if incremental {
                let (tree, eta) = (model.trees.last().expect("a tree"), model.steps[t - 1]);
                for (v, p) in point_log.iter_mut().zip(&points) {
                    *v += eta * tree.predict(p);
                }
            }
            if stop {
                break;
            }
        }
        Ok(LearchFit { model, history })
    }

    /// Fits on grid examples (which must share one feature dimension), reporting every
    /// boosting round to `observer` (which may stop the fit).
    pub fn fit_observed(
        &self,
        examples: &[GridExample],
        observer: &mut dyn crate::learn::Observer,
    ) -> Result<LearchFit, LearnError> {
        self.check(examples.len())?;
        let d = examples[0].map().dim();
        let mut model = LearchModel {
            theta: vec![0.0; d + 1],
            trees: Vec::new(),
            steps: Vec::new(),
            base: None,
        };
        let mut history = Vec::with_capacity(self.iterations);
        // s(x) per distinct map, kept up to date tree by tree (O(cells) per round instead of
        // every tree at every cell); the same additions in the same order as
        // `LearchModel::log_cost`, so the same costs bit for bit
        let (maps, map_of) = distinct(examples.iter().map(|e| e.map()));
        let incremental = self.depth > 0;
        let mut log_cost: Vec<Vec<f64>> = if incremental {
            maps.iter()
                .map(|m| (0..m.cells()).map(|x| model.log_cost(m.cell(x))).collect())
                .collect()
        } else {
            Vec::new()
        };
        for t in 1..=self.iterations {
            // this round's cost map of every distinct map, once
            let costs: Vec<Vec<f64>> = if incremental {
                maps.iter()
                    .zip(&log_cost)
                    .map(|(m, s)| {
                        (0..m.cells())
                            .map(|x| {
                                if m.is_blocked(x) {
                                    f64::INFINITY
                                } else {
                                    s[x].exp()
                                }
                            })
                            .collect()
                    })
                    .collect()
            } else {
                maps.iter().map(|m| model.cost_map(m)).collect()
            };
            // plan every example on its loss-augmented map
            let per: Vec<Result<Planned, LearnError>> = examples
                .par_iter()
                .enumerate()
                .map_init(crate::plan::GridSearch::default, |ws, (i, e)| {
                    let map = &e.map();
                    let c = &costs[map_of[i]];
                    let margin = e.margin_map();
                    let aug: Vec<f64> = c
                        .iter()
                        .zip(margin)
                        .map(|(c, m)| c * (1.0 - self.margin * *m as f64))
                        .collect();
                    let plan = e
                        .planner()
                        .shortest_path(&aug, e.start(), e.goal(), ws)
                        .map_err(|source| LearnError::Plan { example: i, source })?;
                    let hinge = e.planner().path_cost(c, e.path()) - plan.cost;
                    let mut g = std::collections::HashMap::new();
                    visits(e.path(), map.cols(), &|_| 1.0, &mut g, 1.0);
                    let scale = |x: usize| 1.0 - self.margin * margin[x] as f64;
                    visits(&plan.cells, map.cols(), &scale, &mut g, -1.0);
                    let mut g: Vec<(usize, f64)> =
                        g.into_iter().filter(|(_, v)| v.abs() > 1e-12).collect();
                    g.sort_by_key(|e| e.0);
                    Ok((g, hinge))
                })
                .collect();
            let mut samples: Vec<(&[f32], f64)> = Vec::new(); // (φ, g)
            let mut obj = 0.0;
            for (i, r) in per.into_iter().enumerate() {
                let (g, h) = r?;
                obj += h / examples.len() as f64;
                samples.extend(g.into_iter().map(|(x, v)| (examples[i].map().cell(x), v)));
            }
            history.push(obj);
            if samples.is_empty() {
                break; // every plan follows its expert exactly
            }
            let stop = self.boost(&mut model, &samples, t, &history, examples.len(), observer);
            if incremental {
                let (tree, eta) = (model.trees.last().expect("a tree"), model.steps[t - 1]);
                for (m, s) in maps.iter().zip(&mut log_cost) {
                    s.par_iter_mut()
                        .enumerate()
                        .for_each(|(x, v)| *v += eta * tree.predict(m.cell(x)));
                }
            }
            if stop {
                break;
            }
        }
        Ok(LearchFit { model, history })
    }

    /// Fits on graph route examples (which must share one feature dimension): the cost of
    /// an edge is c(e) = exp(s(φ(e))); each round plans every route on the loss-augmented
    /// costs c(e)·(1 − α m(e)) (m = 1 off the demonstrated route) and the functional gradient
    /// at an edge is (times the expert's route uses it) − (1 − α m(e))·(times the plan
    /// does). Reports every boosting round to `observer` (which may stop the fit).
    pub fn fit_graph_observed(
        &self,
        examples: &[super::GraphExample],
        base: Option<&[f64]>,
        observer: &mut dyn crate::learn::Observer,
    ) -> Result<LearchFit, LearnError> {
        // with a base cost, no trees is a model too (the base alone)
        if base.is_some() && self.iterations == 0 {
            LearchParams {
                iterations: 1,
                ..self.clone()
            }
            .check(examples.len())?;
        } else {
            self.check(examples.len())?;
        }
        let d = examples[0].map().dim();
        let mut model = LearchModel {
            theta: vec![0.0; d + 1],
            trees: Vec::new(),
            steps: Vec::new(),
            base: base.map(<[f64]>::to_vec),
        };
        let mut history = Vec::with_capacity(self.iterations);
        // each distinct graph's features as f32 (what the trees split) and its s(e), kept
        // up to date tree by tree, as on grids
        let (graphs, graph_of) = distinct(examples.iter().map(|e| e.shared_map()));
        let phi: Vec<Vec<f32>> = graphs
            .iter()
            .map(|g| {
                (0..g.graph().n_edges())
                    .flat_map(|e| g.edge_features(e).iter().map(|&v| v as f32))
                    .collect()
            })
            .collect();
        let row = |k: usize, e: usize| &phi[k][e * d..(e + 1) * d];
        // the base cost θ_b·(1, φ) per edge (1 without one)
        let base_cost: Vec<Vec<f64>> = (0..graphs.len())
            .map(|k| {
                (0..graphs[k].graph().n_edges())
                    .map(|e| model.base_cost(row(k, e)))
                    .collect()
            })
            .collect();
        if let Some((k, e)) = (0..graphs.len())
            .flat_map(|k| (0..base_cost[k].len()).map(move |e| (k, e)))
            .find(|&(k, e)| base_cost[k][e].is_nan() || base_cost[k][e] <= 0.0)
        {
            return Err(LearnError::Param {
                name: "learch base",
                message: format!(
                    "the base cost of edge {e} (graph {k}) is {}: it must be > 0",
                    base_cost[k][e]
                ),
            });
        }
        let mut log_cost: Vec<Vec<f64>> = graphs
            .iter()
            .enumerate()
            .map(|(k, g)| {
                (0..g.graph().n_edges())
                    .map(|e| model.log_cost(row(k, e)))
                    .collect()
            })
            .collect();
        for t in 1..=self.iterations {
            // c(e) = base(e)·exp(s(e)): the model's cost, as `LearchModel::cost` gives it
            let costs: Vec<Vec<f64>> = if self.depth > 0 {
                log_cost
                    .iter()
                    .zip(&base_cost)
                    .map(|(s, b)| s.iter().zip(b).map(|(v, b)| b * v.exp()).collect())
                    .collect()
            } else {
                (0..graphs.len())
                    .map(|k| {
                        (0..graphs[k].graph().n_edges())
                            .map(|e| base_cost[k][e] * model.log_cost(row(k, e)).exp())
                            .collect()
                    })
                    .collect()
            };
            let per: Vec<Result<Planned, LearnError>> = examples
                .par_iter()
                .enumerate()
                .map_init(crate::plan::GraphSearch::default, |ws, (i, e)| {
                    let c = &costs[graph_of[i]];
                    let mut aug: Vec<f64> = c.iter().map(|c| c * (1.0 - self.margin)).collect();
                    // no margin on the route's own edges
                    for &x in e.route() {
                        aug[x] = c[x];
                    }
                    let plan = crate::plan::GraphPlanner::new(e.map().graph())
                        .shortest_path(&aug, e.start(), e.goal(), ws)
                        .map_err(|source| LearnError::Plan { example: i, source })?;
                    let hinge = e.route().iter().map(|&x| c[x]).sum::<f64>() - plan.cost;
                    let mut g = std::collections::HashMap::new();
                    for &x in e.route() {
                        *g.entry(x).or_insert(0.0) += 1.0;
                    }
                    for &x in &plan.edges {
                        let scale = if e.is_on_route(x) {
                            1.0
                        } else {
                            1.0 - self.margin
                        };
                        *g.entry(x).or_insert(0.0) -= scale;
                    }
                    let mut g: Vec<(usize, f64)> =
                        g.into_iter().filter(|(_, v)| v.abs() > 1e-12).collect();
                    g.sort_by_key(|e| e.0);
                    Ok((g, hinge))
                })
                .collect();
            let mut samples: Vec<(&[f32], f64)> = Vec::new();
            let mut obj = 0.0;
            for (i, r) in per.into_iter().enumerate() {
                let (g, h) = r?;
                obj += h / examples.len() as f64;
                samples.extend(g.into_iter().map(|(x, v)| (row(graph_of[i], x), v)));
            }
            history.push(obj);
            if samples.is_empty() {
                break;
            }
            let stop = self.boost(&mut model, &samples, t, &history, examples.len(), observer);
            if self.depth > 0 {
                let (tree, eta) = (model.trees.last().expect("a tree"), model.steps[t - 1]);
                for (k, s) in log_cost.iter_mut().enumerate() {
                    s.par_iter_mut()
                        .enumerate()
                        .for_each(|(e, v)| *v += eta * tree.predict(&phi[k][e * d..(e + 1) * d]));
                }
            }
            if stop {
                break;
            }
        }
        Ok(LearchFit { model, history })
    }
}
