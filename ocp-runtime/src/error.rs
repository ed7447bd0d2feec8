//! Errors as values: what went wrong in a model evaluation or a solve, with the data to act on.

/// A model evaluation that has no valid result.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The metric `g(q)` is not symmetric positive definite, so `g⁻¹` (and the control law
    /// `u = g⁻¹ρᵀλ`) does not exist. `pivot` is the Cholesky pivot that failed.
    #[error("metric g(q) is not positive definite (Cholesky pivot {pivot} = {value:e})")]
    MetricNotPositiveDefinite {
        /// Index of the failing Cholesky pivot.
        pivot: usize,
        /// Value of the pivot (≤ 0, tiny, or not finite).
        value: f64,
    },
    /// The metric `g(q)` is not symmetric: `g[row][col] ≠ g[col][row]`.
    #[error("metric g(q) is not symmetric (entry ({row}, {col}))")]
    MetricNotSymmetric {
        /// Row of the offending entry.
        row: usize,
        /// Column of the offending entry.
        col: usize,
    },
}
