//! Errors as values: what went wrong in a model evaluation or a solve, with the data to act on.

/// A model evaluation that has no valid result.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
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
    /// Bounded controls need a metric of the bound's shape: diagonal for a box of controls,
    /// `γI` for a bound of `|u|` (where the minimiser over the bounds has a closed form).
    #[error("bounded controls need a {needed} metric g(q) (entry ({row}, {col}) breaks it)")]
    MetricNotOfTheBoundsShape {
        /// `"diagonal"` or `"scalar (γI)"`.
        needed: &'static str,
        /// Row of the offending entry.
        row: usize,
        /// Column of the offending entry.
        col: usize,
    },
    /// The interior stage equations `∂A/∂Y_j = 0` of a higher-order step have no solution
    /// near the guess: their Jacobian is singular, or Newton on them did not converge.
    #[error("the interior stage equations of a step did not converge")]
    StageEquations,
}

/// Why a solve failed. Every variant carries the data to act on; none is a panic.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SolveError {
    /// The problem is malformed (caught before any work).
    #[error("invalid problem: {reason}")]
    InvalidProblem {
        /// What is wrong.
        reason: &'static str,
    },
    /// Newton did not reach the tolerance within the iteration limit, or gave up after line
    /// searches that no longer decreased the residual.
    #[error("Newton did not converge in {iterations} iterations (residual ‖F‖∞ {residual:e})")]
    NotConverged {
        /// Iterations performed.
        iterations: usize,
        /// Residual `‖F‖∞` of the last iterate.
        residual: f64,
        /// The last iterate, flat: `[q_0, λ_0, q_1, λ_1, …, q_N, λ_N, ν]` for the full
        /// discretisation, `[λ_0, p_{q,0}, ν]` for single shooting, the segment starts
        /// `(q, λ, p_q, p_λ)` and `ν` for multiple shooting. Its `Debug` shows its size only.
        last_iterate: Iterate,
    },
    /// The Jacobian of the discrete equations is singular (to working precision).
    #[error("singular Jacobian at node {node} (iteration {iteration})")]
    SingularJacobian {
        /// Newton iteration (0-based).
        iteration: usize,
        /// Node whose equations have the failing pivot.
        node: usize,
    },
    /// The residual is not finite (the iterate left the model's domain).
    #[error("non-finite residual at node {node} (iteration {iteration})")]
    NonFiniteResidual {
        /// Newton iteration (0-based).
        iteration: usize,
        /// First node `k` of the first step `(y_k, y_{k+1})` whose discrete Lagrangian is not
        /// finite (`N` if only the final conditions are).
        node: usize,
    },
    /// An implicit step of the discrete flow (shooting) did not converge.
    #[error(
        "implicit flow step from node {node} did not converge (iteration {iteration}, residual {residual:e})"
    )]
    FlowStepFailed {
        /// Newton iteration of the shooting driver (0-based).
        iteration: usize,
        /// Node the failing step starts from.
        node: usize,
        /// `‖p + D1 L_d‖∞ / (1 + ‖p‖∞)` of the implicit equation when it gave up.
        residual: f64,
    },
    /// The solve converged, but the cost of the solution is not finite (e.g. a terminal cost
    /// that overflows, or a model parameter that is not a number).
    #[error("the cost of the solution is not finite ({cost}) after {iterations} iterations")]
    NonFiniteCost {
        /// Newton iterations performed.
        iterations: usize,
        /// The cost.
        cost: f64,
    },
    /// A simulation of the plant under a given control ([`simulate`](crate::simulate),
    /// [`Solution::replay`](crate::Solution::replay)) failed: no Newton iteration is involved.
    #[error("the simulation failed at step {step} (t = {time:e}): {reason}")]
    Simulation {
        /// The step (0-based) that failed.
        step: usize,
        /// Its start time.
        time: f64,
        /// What went wrong.
        reason: &'static str,
    },
    /// A model evaluation failed on the iterate, e.g. the metric `g(q)` is not positive
    /// definite there.
    #[error("model evaluation failed at node {node} (iteration {iteration}): {source}")]
    Model {
        /// Newton iteration (0-based).
        iteration: usize,
        /// Node at the start of the step where the model failed.
        node: usize,
        /// What the model reported.
        source: ModelError,
    },
}

/// The last iterate of a solve that did not converge. `Debug` prints its length and largest
/// entry, not the numbers (which can be millions); [`Iterate::values`] has them.
#[derive(Clone, Default, PartialEq)]
pub struct Iterate {
    #[cfg(feature = "alloc")]
    values: alloc::vec::Vec<f64>,
    len: usize,
    max_abs: f64,
}

impl Iterate {
    /// The iterate from its entries (kept only with `alloc`).
    pub(crate) fn new(values: impl Iterator<Item = f64>) -> Self {
        let mut out = Self::default();
        for v in values {
            out.len += 1;
            out.max_abs = out.max_abs.max(v.abs());
            #[cfg(feature = "alloc")]
            out.values.push(v);
        }
        out
    }

    /// Number of unknowns.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no unknowns.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The entries.
    #[cfg(feature = "alloc")]
    pub fn values(&self) -> &[f64] {
        &self.values
    }
}

impl core::fmt::Debug for Iterate {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Iterate")
            .field("len", &self.len)
            .field("max_abs", &self.max_abs)
            .finish_non_exhaustive()
    }
}

impl SolveError {
    /// The same error attributed to Newton iteration `iteration` of an outer driver.
    pub(crate) fn at_iteration(mut self, iteration: usize) -> Self {
        match &mut self {
            SolveError::SingularJacobian { iteration: i, .. }
            | SolveError::NonFiniteResidual { iteration: i, .. }
            | SolveError::FlowStepFailed { iteration: i, .. }
            | SolveError::Model { iteration: i, .. } => *i = iteration,
            SolveError::InvalidProblem { .. }
            | SolveError::NotConverged { .. }
            | SolveError::NonFiniteCost { .. }
            | SolveError::Simulation { .. } => {}
        }
        self
    }

    /// The same error at node `node` (for errors that name a node).
    #[cfg(feature = "alloc")]
    pub(crate) fn at_node(mut self, node: usize) -> Self {
        match &mut self {
            SolveError::SingularJacobian { node: n, .. }
            | SolveError::NonFiniteResidual { node: n, .. }
            | SolveError::FlowStepFailed { node: n, .. }
            | SolveError::Model { node: n, .. } => *n = node,
            SolveError::InvalidProblem { .. }
            | SolveError::NotConverged { .. }
            | SolveError::NonFiniteCost { .. }
            | SolveError::Simulation { .. } => {}
        }
        self
    }
}
