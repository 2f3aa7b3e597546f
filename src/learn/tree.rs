//! Small weighted regression trees (CART, squared error) for functional-gradient learners.

use serde::{Deserialize, Serialize};

/// A node: a split `feature < threshold → left else right`, or a leaf value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Node {
    /// An inner node.
    Split(Split),
    /// A leaf.
    Leaf {
        /// The leaf's value.
        value: f64,
    },
}

/// An inner node: `x[feature] < threshold` goes to node `left`, otherwise to `right`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Split {
    /// The feature compared.
    pub feature: usize,
    /// The threshold t.
    pub threshold: f64,
    /// Node index when x < t.
    pub left: usize,
    /// Node index otherwise.
    pub right: usize,
}

/// A regression tree; node 0 is the root.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tree {
    /// The nodes; node 0 is the root.
    pub nodes: Vec<Node>,
}

impl Tree {
    /// The tree's value at feature vector `x`.
    pub fn predict(&self, x: &[f32]) -> f64 {
        let mut i = 0;
        loop {
            match &self.nodes[i] {
                Node::Leaf { value } => return *value,
                Node::Split(s) => {
                    i = if (x[s.feature] as f64) < s.threshold {
                        s.left
                    } else {
                        s.right
                    };
                }
            }
        }
    }

    /// Checks that every index is in range and the tree is acyclic (children after parents).
    pub fn validate(&self, dim: usize) -> Result<(), super::FieldError> {
        if self.nodes.is_empty() {
            return Err(super::FieldError::new(
                "nodes",
                "a tree needs at least one node",
            ));
        }
        for (i, n) in self.nodes.iter().enumerate() {
            match n {
                Node::Leaf { value } if !value.is_finite() => {
                    return Err(super::FieldError::new(
                        format!("nodes[{i}]"),
                        "leaf value is not finite",
                    ))
                }
                Node::Split(Split {
                    feature,
                    threshold,
                    left,
                    right,
                }) => {
                    if *feature >= dim {
                        return Err(super::FieldError::new(
                            format!("nodes[{i}]"),
                            format!("feature {feature} out of range ({dim} features)"),
                        ));
                    }
                    if !threshold.is_finite() {
                        return Err(super::FieldError::new(
                            format!("nodes[{i}]"),
                            "threshold is not finite",
                        ));
                    }
                    if *left <= i
                        || *right <= i
                        || *left >= self.nodes.len()
                        || *right >= self.nodes.len()
                    {
                        return Err(super::FieldError::new(
                            format!("nodes[{i}]"),
                            "children must come after their parent and exist",
                        ));
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Fits a tree of at most `depth` levels to weighted targets (`rows[i]` has features
    /// `x[i]`, target `y[i]`, weight `w[i]`), minimising weighted squared error; leaves hold
    /// weighted means. Leaves need at least `min_leaf` samples.
    pub fn fit(x: &[&[f32]], y: &[f64], w: &[f64], depth: usize, min_leaf: usize) -> Tree {
        let mut t = Tree { nodes: Vec::new() };
        let idx: Vec<usize> = (0..y.len()).collect();
        t.grow(x, y, w, idx, depth, min_leaf.max(1));
        t
    }

    #[allow(clippy::needless_range_loop)]
    fn grow(
        &mut self,
        x: &[&[f32]],
        y: &[f64],
        w: &[f64],
        idx: Vec<usize>,
        depth: usize,
        min_leaf: usize,
    ) -> usize {
        let me = self.nodes.len();
        let (sw, swy) = idx
            .iter()
            .fold((0.0, 0.0), |(a, b), &i| (a + w[i], b + w[i] * y[i]));
        let mean = if sw > 0.0 { swy / sw } else { 0.0 };
        self.nodes.push(Node::Leaf { value: mean });
        if depth == 0 || idx.len() < 2 * min_leaf || sw <= 0.0 {
            return me;
        }
        let dim = x[idx[0]].len();
        // best split by weighted SSE reduction: maximise S_L²/W_L + S_R²/W_R
        let mut best: Option<(f64, usize, f64)> = None;
        let base = swy * swy / sw;
        for f in 0..dim {
            let mut order = idx.clone();
            order.sort_by(|&a, &b| {
                x[a][f]
                    .partial_cmp(&x[b][f])
                    .unwrap_or(std::cmp::Ordering::Equal)
            });
            let (mut lw, mut ly) = (0.0, 0.0);
            for k in 0..order.len() - 1 {
                let i = order[k];
                lw += w[i];
                ly += w[i] * y[i];
                let (a, b) = (x[i][f], x[order[k + 1]][f]);
                if a == b || k + 1 < min_leaf || order.len() - k - 1 < min_leaf {
                    continue;
                }
                let (rw, ry) = (sw - lw, swy - ly);
                if lw <= 0.0 || rw <= 0.0 {
                    continue;
                }
                let gain = ly * ly / lw + ry * ry / rw - base;
                if gain > 1e-12 && best.is_none_or(|bst| gain > bst.0) {
                    best = Some((gain, f, 0.5 * (a as f64 + b as f64)));
                }
            }
        }
        let Some((_, feature, threshold)) = best else {
            return me;
        };
        let (l, r): (Vec<usize>, Vec<usize>) = idx
            .into_iter()
            .partition(|&i| (x[i][feature] as f64) < threshold);
        let left = self.grow(x, y, w, l, depth - 1, min_leaf);
        let right = self.grow(x, y, w, r, depth - 1, min_leaf);
        self.nodes[me] = Node::Split(Split {
            feature,
            threshold,
            left,
            right,
        });
        me
    }
}
