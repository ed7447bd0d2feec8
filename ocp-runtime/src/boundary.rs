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

use crate::state::{Matrix, State, Vector};
use crate::system::System;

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

/// The Jacobian of the `2d` final rows (part 0: the conditions on `q(T)`, part 1: on `q̇(T)`)
/// with respect to `(y_N, p_N)`, in `d × d` blocks ordered `(q, λ, p_q, p_λ)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FinalJacobian<const D: usize> {
    /// `rows[r][c]`: row part `r`, column part `c`.
    pub rows: [[Matrix<D>; 4]; 2],
}

/// The final rows as functions of `(y_N, p_N, ν)` with `v_N = −p_{λ,N}`, written into
/// `out[..2d + k]` (MATH.md §3 with the discrete momentum): see the module documentation.
/// `psi` and `psi_grad` (length k) receive `ψ` and its gradients at the end point.
#[allow(clippy::too_many_arguments)]
pub(crate) fn final_residual<S: System<D, M>, const D: usize, const M: usize>(
    sys: &S,
    fin: &Final<D>,
    y: &State<D>,
    p: &State<D>,
    nu: &[f64],
    psi: &mut [f64],
    psi_grad: &mut [[Vector<D>; 2]],
    out: &mut [f64],
) {
    let v = -p.lam;
    let phi = sys.terminal_jet(&y.q, &v);
    match fin {
        Final::Components { q, v: vc } => {
            for i in 0..D {
                out[i] = match q[i] {
                    Condition::Fixed(target) => y.q[i] - target,
                    Condition::Free => p.q[i] + phi.grad[0][i],
                };
                out[D + i] = match vc[i] {
                    Condition::Fixed(target) => v[i] - target,
                    Condition::Free => y.lam[i] + phi.grad[1][i],
                };
            }
        }
        Final::Manifold => {
            sys.terminal_constraint_jet(&y.q, &v, nu, psi, psi_grad);
            for i in 0..D {
                let (mut tq, mut tv) = (0.0, 0.0);
                for j in 0..nu.len() {
                    tq += psi_grad[j][0][i] * nu[j];
                    tv += psi_grad[j][1][i] * nu[j];
                }
                out[i] = p.q[i] + phi.grad[0][i] + tq;
                out[D + i] = y.lam[i] + phi.grad[1][i] + tv;
            }
            out[2 * D..2 * D + nu.len()].copy_from_slice(&psi[..nu.len()]);
        }
    }
}

/// The Jacobian of the final rows with respect to `(y_N, p_N)` (the `ψ` rows and `ν` columns
/// follow from `psi_grad`: `∂ψ_j/∂(y, p) = (∇_q ψ_j, 0, 0, −∇_q̇ ψ_j)` and
/// `∂(row part r)/∂ν_j = psi_grad[j][r]`). Call after [`final_residual`] at the same point.
pub(crate) fn final_jacobian<S: System<D, M>, const D: usize, const M: usize>(
    sys: &S,
    fin: &Final<D>,
    y: &State<D>,
    p: &State<D>,
    nu: &[f64],
    psi: &mut [f64],
    psi_grad: &mut [[Vector<D>; 2]],
) -> FinalJacobian<D> {
    let v = -p.lam;
    let mut hess = sys.terminal_jet(&y.q, &v).hess;
    if let Final::Manifold = fin {
        let extra = sys.terminal_constraint_jet(&y.q, &v, nu, psi, psi_grad);
        for r in 0..2 {
            for c in 0..2 {
                hess[r][c] += extra[r][c];
            }
        }
    }
    let z = Matrix::<D>::zeros();
    let id = Matrix::<D>::identity();
    // ∂q/∂(y, p), ∂v/∂(y, p) with v = −p_λ.
    let dq = [id, z, z, z];
    let dv = [z, z, z, -id];
    let dpq = [z, z, id, z];
    let dlam = [z, id, z, z];
    // Free rows: p_q + ∇_q φ̃ and λ + ∇_q̇ φ̃ with φ̃ = φ + νᵀψ.
    let free_q: [Matrix<D>; 4] =
        core::array::from_fn(|c| dpq[c] + hess[0][0] * dq[c] + hess[0][1] * dv[c]);
    let free_v: [Matrix<D>; 4] =
        core::array::from_fn(|c| dlam[c] + hess[1][0] * dq[c] + hess[1][1] * dv[c]);
    let (q_free, v_free) = match fin {
        Final::Components { q, v } => (
            q.map(|c| c == Condition::Free),
            v.map(|c| c == Condition::Free),
        ),
        Final::Manifold => ([true; D], [true; D]),
    };
    let mut rows = [[z; 4]; 2];
    for c in 0..4 {
        for i in 0..D {
            let (qrow, vrow) = (
                if q_free[i] { &free_q[c] } else { &dq[c] },
                if v_free[i] { &free_v[c] } else { &dv[c] },
            );
            for j in 0..D {
                rows[0][c][(i, j)] = qrow[(i, j)];
                rows[1][c][(i, j)] = vrow[(i, j)];
            }
        }
    }
    FinalJacobian { rows }
}
