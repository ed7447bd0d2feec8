//! Boundary conditions of the optimal control problem, continuous (MATH.md §3) and in the
//! discrete form the solvers use (momenta replaced by the discrete Legendre transforms).
//!
//! At `t = 0` the state is fixed: `q_0 = q0` and `p⁻_{λ,0} = −v0` (the discrete velocity is
//! `v = −p_λ`). At `t = T`, with `p⁺_N = D2 L_d(y_{N−1}, y_N)` and `v_N = −p⁺_{λ,N}`:
//!
//! - component i of q fixed: `q_{N,i} = qT_i`; free: `p⁺_{q,N,i} + ∂φ/∂q_i = 0`;
//! - component i of q̇ fixed: `v_{N,i} = vT_i`; free: `λ_{N,i} + ∂φ/∂q̇_i = 0`;
//! - or, on the model's terminal manifold `ψ(q, q̇) = 0` with multipliers `ν`:
//!   `p⁺_{q,N} + ∇_q φ + (∂ψ/∂q)ᵀ ν = 0`, `λ_N + ∇_q̇ φ + (∂ψ/∂q̇)ᵀ ν = 0`, `ψ(q_N, v_N) = 0`.

use crate::state::Vector;

/// One final condition on a component of `q(T)` or `q̇(T)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Condition {
    /// The component is fixed to this value.
    Fixed(f64),
    /// The component is free (its transversality condition holds instead).
    Free,
}

impl Condition {
    /// The fixed value, if any.
    pub fn value(self) -> Option<f64> {
        match self {
            Condition::Fixed(v) => Some(v),
            Condition::Free => None,
        }
    }
}

/// The final conditions at `t = T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Final<const D: usize> {
    /// Per component of `q(T)` and `q̇(T)`: fixed or free.
    Components {
        /// Conditions on `q(T)`.
        q: [Condition; D],
        /// Conditions on `q̇(T)`.
        v: [Condition; D],
    },
    /// On the model's terminal manifold `ψ(q(T), q̇(T)) = 0` (its `terminal_constraint`).
    Manifold,
}

impl<const D: usize> Final<D> {
    /// Final state fixed: `q(T) = q`, `q̇(T) = v`.
    pub fn fixed(q: [f64; D], v: [f64; D]) -> Self {
        Final::Components {
            q: q.map(Condition::Fixed),
            v: v.map(Condition::Fixed),
        }
    }

    /// Final state free (the terminal cost decides it).
    pub fn free() -> Self {
        Final::Components {
            q: [Condition::Free; D],
            v: [Condition::Free; D],
        }
    }

    /// The model's terminal manifold `ψ(q(T), q̇(T)) = 0`.
    pub fn manifold() -> Self {
        Final::Manifold
    }

    /// Frees component `i` of `q(T)`.
    pub fn free_q(self, i: usize) -> Self {
        self.set(i, false, Condition::Free)
    }

    /// Frees component `i` of `q̇(T)`.
    pub fn free_v(self, i: usize) -> Self {
        self.set(i, true, Condition::Free)
    }

    /// Fixes component `i` of `q(T)` to `value`.
    pub fn fix_q(self, i: usize, value: f64) -> Self {
        self.set(i, false, Condition::Fixed(value))
    }

    /// Fixes component `i` of `q̇(T)` to `value`.
    pub fn fix_v(self, i: usize, value: f64) -> Self {
        self.set(i, true, Condition::Fixed(value))
    }

    fn set(self, i: usize, velocity: bool, c: Condition) -> Self {
        match self {
            Final::Components { mut q, mut v } => {
                if i < D {
                    if velocity {
                        v[i] = c;
                    } else {
                        q[i] = c;
                    }
                }
                Final::Components { q, v }
            }
            Final::Manifold => Final::Manifold,
        }
    }

    /// Whether every given value is finite and every index was in range.
    pub(crate) fn is_finite(&self) -> bool {
        match self {
            Final::Components { q, v } => q
                .iter()
                .chain(v.iter())
                .all(|c| c.value().is_none_or(f64::is_finite)),
            Final::Manifold => true,
        }
    }

    /// End values for an initial guess: fixed values where given, else `fallback`.
    pub(crate) fn guess(
        &self,
        fallback_q: &Vector<D>,
        fallback_v: &Vector<D>,
    ) -> (Vector<D>, Vector<D>) {
        match self {
            Final::Components { q, v } => (
                Vector::from_fn(|i, _| q[i].value().unwrap_or(fallback_q[i])),
                Vector::from_fn(|i, _| v[i].value().unwrap_or(fallback_v[i])),
            ),
            Final::Manifold => (*fallback_q, *fallback_v),
        }
    }
}
