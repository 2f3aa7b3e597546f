//! Dense feature rows f(x, a) ∈ R^d, one per state-action row, stored row-major in one block.

use super::MdpError;

/// A dense `n_rows × dim` matrix, row-major, in one contiguous allocation.
#[derive(Debug, Clone, PartialEq)]
pub struct Features {
    n_rows: usize,
    dim: usize,
    data: Vec<f64>,
}

impl Features {
    /// Wraps `data` (length `n_rows·dim`); every entry must be finite.
    pub fn new(n_rows: usize, dim: usize, data: Vec<f64>) -> Result<Self, MdpError> {
        if data.len() != n_rows * dim {
            return Err(MdpError::FeatureRows {
                rows: data.len().checked_div(dim).unwrap_or(0),
                expected: n_rows,
            });
        }
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(MdpError::FeatureNotFinite {
                row: i / dim,
                col: i % dim,
                value: data[i],
            });
        }
        Ok(Features { n_rows, dim, data })
    }
    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.n_rows
    }
    /// Feature dimension d.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Row `i` as a slice of length d.
    #[inline]
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.dim..(i + 1) * self.dim]
    }
    /// All entries, row-major.
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }
    /// `F w`: the linear reward w·f per row.
    pub fn dot(&self, w: &[f64]) -> Vec<f64> {
        assert_eq!(w.len(), self.dim);
        (0..self.n_rows)
            .map(|i| self.row(i).iter().zip(w).map(|(a, b)| a * b).sum())
            .collect()
    }
    /// `Fᵀ μ`: feature expectations under visitation μ (length d).
    pub fn weighted_sum(&self, mu: &[f64]) -> Vec<f64> {
        assert_eq!(mu.len(), self.n_rows);
        let mut out = vec![0.0; self.dim];
        for (i, &m) in mu.iter().enumerate() {
            if m != 0.0 {
                for (o, f) in out.iter_mut().zip(self.row(i)) {
                    *o += m * f;
                }
            }
        }
        out
    }
}
