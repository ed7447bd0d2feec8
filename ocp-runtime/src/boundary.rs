//! Boundary conditions of the optimal control problem, continuous (MATH.md §3) and in the
//! discrete form every solver uses (momenta replaced by the discrete Legendre transforms).
//!
//! Both ends are written as rows in the variables `(y, p) = (q, λ, p_q, p_λ)` of the end
//! node, with the discrete velocity `v = −p_λ`:
//!
//! - `t = 0` ([`Initial`]): `q_0 − q0 = 0` and `p_{λ,0} + v0 = 0` with `p_0 = p⁻_0`;
//! - `t = T` ([`Final`]), with `p_N = p⁺_N = D2 L_d(y_{N−1}, y_N)`:
//!   - component i of q fixed: `q_{N,i} − qT_i = 0`; free: `p_{q,N,i} + ∂φ/∂q_i = 0`;
//!   - component i of q̇ fixed: `v_{N,i} − vT_i = 0`; free: `λ_{N,i} + ∂φ/∂q̇_i = 0`;
//!   - or, on the model's terminal manifold `ψ(q, q̇) = 0` with multipliers `ν`:
//!     `p_{q,N} + ∇_q φ + (∂ψ/∂q)ᵀ ν = 0`, `λ_N + ∇_q̇ φ + (∂ψ/∂q̇)ᵀ ν = 0`, `ψ(q_N, v_N) = 0`.
//!
//! Each end returns complete rows (residual, Jacobian with respect to `(y, p)` and, at the
//! end, with respect to `ν`) from fixed-size storage; a solver only chains them with its own
//! sensitivity `∂(y, p)/∂(unknowns)`.

use crate::dense::Square;
use crate::jet::CostJet;
use crate::state::{Matrix, State, Vector};
use crate::system::System;

/// The initial state `q(0) = q0`, `q̇(0) = v0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Initial<const D: usize> {
    /// `q(0)`.
    pub q0: Vector<D>,
    /// `q̇(0)`.
    pub v0: Vector<D>,
}

impl<const D: usize> Initial<D> {
    /// `q(0) = q0`, `q̇(0) = v0`.
    pub fn new(q0: [f64; D], v0: [f64; D]) -> Self {
        Self {
            q0: Vector::from(q0),
            v0: Vector::from(v0),
        }
    }

    /// The `2d` initial rows `(q_0 − q0, p_{λ,0} + v0)`. Their Jacobian is constant: the
    /// identity on `q_0` for the first `d` rows and on `p_{λ,0}` for the last `d`.
    pub fn residual(&self, y0: &State<D>, p0: &State<D>) -> State<D> {
        State::new(y0.q - self.q0, p0.lam + self.v0)
    }

    /// The start `(y_0, p_0)` that satisfies the initial rows, parametrised by the free
    /// unknowns `(λ_0, p_{q,0})` (the shooting unknowns).
    pub fn start(&self, lam0: &Vector<D>, pq0: &Vector<D>) -> (State<D>, State<D>) {
        (State::new(self.q0, *lam0), State::new(*pq0, -self.v0))
    }

    /// Whether both vectors are finite.
    pub(crate) fn is_finite(&self) -> bool {
        self.q0.iter().chain(self.v0.iter()).all(|x| x.is_finite())
    }
}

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

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind<const D: usize> {
    Components {
        q: [Condition; D],
        v: [Condition; D],
    },
    Manifold,
}

/// The final conditions at `t = T`: per component of `q(T)` and `q̇(T)` fixed or free, or on
/// the model's terminal manifold.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Final<const D: usize> {
    kind: Kind<D>,
    /// A component index past `d` given to one of the per-component builders (reported as
    /// an invalid problem at solve time).
    out_of_range: Option<usize>,
    /// The factor `s` on the terminal cost, `s φ` (1; below 1 only on the terminal-weight
    /// path of [`Solver::solve`](crate::Solver::solve)).
    pub(crate) cost_scale: f64,
}

impl<const D: usize> Final<D> {
    /// Per component: `q` the conditions on `q(T)`, `v` those on `q̇(T)`.
    pub fn components(q: [Condition; D], v: [Condition; D]) -> Self {
        Self {
            kind: Kind::Components { q, v },
            out_of_range: None,
            cost_scale: 1.0,
        }
    }

    /// Final state fixed: `q(T) = q`, `q̇(T) = v`.
    pub fn fixed(q: [f64; D], v: [f64; D]) -> Self {
        Self::components(q.map(Condition::Fixed), v.map(Condition::Fixed))
    }

    /// Final state free (the terminal cost decides it).
    pub fn free() -> Self {
        Self::components([Condition::Free; D], [Condition::Free; D])
    }

    /// The model's terminal manifold `ψ(q(T), q̇(T)) = 0`.
    pub fn manifold() -> Self {
        Self {
            kind: Kind::Manifold,
            out_of_range: None,
            cost_scale: 1.0,
        }
    }

    /// Frees component `i` of `q(T)` (`i ≥ d` makes the problem invalid).
    pub fn free_q(self, i: usize) -> Self {
        self.set(i, false, Condition::Free)
    }

    /// Frees component `i` of `q̇(T)` (`i ≥ d` makes the problem invalid).
    pub fn free_v(self, i: usize) -> Self {
        self.set(i, true, Condition::Free)
    }

    /// Fixes component `i` of `q(T)` to `value` (`i ≥ d` makes the problem invalid).
    pub fn fix_q(self, i: usize, value: f64) -> Self {
        self.set(i, false, Condition::Fixed(value))
    }

    /// Fixes component `i` of `q̇(T)` to `value` (`i ≥ d` makes the problem invalid).
    pub fn fix_v(self, i: usize, value: f64) -> Self {
        self.set(i, true, Condition::Fixed(value))
    }

    /// The per-component conditions `(on q(T), on q̇(T))`; `None` for the manifold.
    pub fn conditions(&self) -> Option<([Condition; D], [Condition; D])> {
        match self.kind {
            Kind::Components { q, v } => Some((q, v)),
            Kind::Manifold => None,
        }
    }

    /// Whether the final state lies on the model's terminal manifold.
    pub fn is_manifold(&self) -> bool {
        matches!(self.kind, Kind::Manifold)
    }

    fn set(mut self, i: usize, velocity: bool, c: Condition) -> Self {
        if i >= D {
            self.out_of_range.get_or_insert(i);
            return self;
        }
        if let Kind::Components { q, v } = &mut self.kind {
            if velocity {
                v[i] = c;
            } else {
                q[i] = c;
            }
        }
        self
    }

    /// The terminal cost `s φ(q, q̇)` of the problem with its derivatives.
    pub(crate) fn terminal_jet<S: System<D, M>, const M: usize>(
        &self,
        sys: &S,
        q: &Vector<D>,
        v: &Vector<D>,
    ) -> CostJet<D> {
        let mut phi = sys.terminal_jet(q, v);
        let s = self.cost_scale;
        if s != 1.0 {
            phi.value *= s;
            phi.grad = phi.grad.map(|g| g * s);
            phi.hess = phi.hess.map(|row| row.map(|h| h * s));
        }
        phi
    }

    /// The terminal cost `s φ(q, q̇)`.
    #[cfg(feature = "alloc")]
    pub(crate) fn terminal_cost<S: System<D, M>, const M: usize>(
        &self,
        sys: &S,
        q: &Vector<D>,
        v: &Vector<D>,
    ) -> f64 {
        self.terminal_jet(sys, q, v).value
    }

    /// Whether some component of the final state is free (decided by the terminal cost).
    #[cfg(feature = "alloc")]
    pub(crate) fn has_free_component(&self) -> bool {
        let (q, v) = self.free_components();
        !self.is_manifold() && q.iter().chain(v.iter()).any(|&free| free)
    }

    /// Number of terminal multipliers `ν` these conditions bring in for a model with `k`
    /// terminal constraints.
    pub(crate) fn multipliers(&self, k: usize) -> usize {
        if self.is_manifold() { k } else { 0 }
    }

    /// What is wrong with the conditions themselves, if anything.
    pub(crate) fn check(&self) -> Result<(), &'static str> {
        if self.out_of_range.is_some() {
            return Err("a final condition names a component index ≥ d");
        }
        if let Kind::Components { q, v } = &self.kind {
            if !q
                .iter()
                .chain(v.iter())
                .all(|c| c.value().is_none_or(f64::is_finite))
            {
                return Err("a final condition is not finite");
            }
        }
        Ok(())
    }

    /// End values for an initial guess: fixed values where given, else `fallback`.
    pub(crate) fn guess(
        &self,
        fallback_q: &Vector<D>,
        fallback_v: &Vector<D>,
    ) -> (Vector<D>, Vector<D>) {
        match &self.kind {
            Kind::Components { q, v } => (
                Vector::from_fn(|i, _| q[i].value().unwrap_or(fallback_q[i])),
                Vector::from_fn(|i, _| v[i].value().unwrap_or(fallback_v[i])),
            ),
            Kind::Manifold => (*fallback_q, *fallback_v),
        }
    }

    /// The complete final rows at `(y_N, p_N, ν)`; see [`FinalRows`] (its Jacobians only
    /// `with_jacobian`, zero otherwise). `nu` must have the model's number of terminal
    /// constraints for a manifold (≤ 2d) and be empty otherwise.
    pub(crate) fn rows<S: System<D, M>, const M: usize>(
        &self,
        sys: &S,
        (y, p, nu): (&State<D>, &State<D>, &[f64]),
        with_jacobian: bool,
    ) -> FinalRows<D> {
        let mut out = FinalRows::empty(nu.len().min(2 * D));
        let nu = &nu[..out.multipliers];
        let v = -p.lam;
        let phi = self.terminal_jet(sys, &y.q, &v);
        let mut hess = phi.hess;
        // ψ and its gradients: (∇_q ψ_j, ∇_q̇ ψ_j) per constraint.
        let mut psi = [[0.0; D]; 2];
        let mut psi_grad = [[[Vector::<D>::zeros(); 2]; D]; 2];
        let (q_free, v_free) = match &self.kind {
            Kind::Components { q, v: vc } => {
                for i in 0..D {
                    out.residual[0][i] = match q[i] {
                        Condition::Fixed(target) => y.q[i] - target,
                        Condition::Free => p.q[i] + phi.grad[0][i],
                    };
                    out.residual[1][i] = match vc[i] {
                        Condition::Fixed(target) => v[i] - target,
                        Condition::Free => y.lam[i] + phi.grad[1][i],
                    };
                }
                (
                    q.map(|c| c == Condition::Free),
                    vc.map(|c| c == Condition::Free),
                )
            }
            Kind::Manifold => {
                let k = out.multipliers;
                let psi = &mut psi.as_flattened_mut()[..k];
                let grad = &mut psi_grad.as_flattened_mut()[..k];
                let extra = sys.terminal_constraint_jet(&y.q, &v, nu, psi, grad);
                for r in 0..2 {
                    for c in 0..2 {
                        hess[r][c] += extra[r][c];
                    }
                }
                for i in 0..D {
                    let (mut tq, mut tv) = (0.0, 0.0);
                    for j in 0..k {
                        tq += grad[j][0][i] * nu[j];
                        tv += grad[j][1][i] * nu[j];
                    }
                    out.residual[0][i] = p.q[i] + phi.grad[0][i] + tq;
                    out.residual[1][i] = y.lam[i] + phi.grad[1][i] + tv;
                }
                for j in 0..k {
                    out.residual[2 + j / D][j % D] = psi[j];
                }
                ([true; D], [true; D])
            }
        };
        if with_jacobian {
            out.fill_jacobian(&hess, &q_free, &v_free, &psi_grad);
        }
        out
    }
}

/// An unknown of the end of the discrete action `S̃` (MATH.md §9): a free component of
/// `q_N`, of `λ_N`, of the final velocity `w = v_N` (free components only; the rows
/// `p⁺_{λ,N} + w = 0` make it the discrete velocity), or a terminal multiplier.
#[cfg(feature = "alloc")]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum EndUnknown {
    Q(usize),
    Lam(usize),
    Velocity(usize),
    Nu(usize),
}

impl<const D: usize> Final<D> {
    /// Which components of `q(T)` and `q̇(T)` are unknowns of the discrete action (free; all
    /// of them on a manifold).
    pub(crate) fn free_components(&self) -> ([bool; D], [bool; D]) {
        match &self.kind {
            Kind::Components { q, v } => (
                q.map(|c| c == Condition::Free),
                v.map(|c| c == Condition::Free),
            ),
            Kind::Manifold => ([true; D], [true; D]),
        }
    }
}

#[cfg(feature = "alloc")]
impl<const D: usize> Final<D> {
    /// The Hessian of the terminal part of the discrete action,
    /// `T = Σ_{free i} λ_{N,i} w_i + φ(q_N, w) + νᵀψ(q_N, w)` at `w = v_N = −p_{λ,N}`, over
    /// the free unknowns: `f(a, b, ∂²T/∂a∂b)` for every nonzero entry, both triangles.
    /// (Its gradient is the final rows of [`Final::rows`], up to their order and sign.)
    pub(crate) fn terminal_hessian<S: System<D, M>, const M: usize>(
        &self,
        sys: &S,
        (y, p, nu): (&State<D>, &State<D>, &[f64]),
        mut f: impl FnMut(EndUnknown, EndUnknown, f64),
    ) {
        use EndUnknown::{Lam, Nu, Q, Velocity};
        let v = -p.lam;
        let mut hess = self.terminal_jet(sys, &y.q, &v).hess;
        let k = nu.len().min(2 * D);
        let mut psi = [[0.0; D]; 2];
        let mut grad = [[[Vector::<D>::zeros(); 2]; D]; 2];
        let (psi, grad) = (
            &mut psi.as_flattened_mut()[..k],
            &mut grad.as_flattened_mut()[..k],
        );
        if self.is_manifold() && k > 0 {
            let extra = sys.terminal_constraint_jet(&y.q, &v, &nu[..k], psi, grad);
            for r in 0..2 {
                for c in 0..2 {
                    hess[r][c] += extra[r][c];
                }
            }
        }
        let (q_free, v_free) = self.free_components();
        let var = |part: usize, i: usize| if part == 0 { Q(i) } else { Velocity(i) };
        let free = |part: usize, i: usize| if part == 0 { q_free[i] } else { v_free[i] };
        for (r, c) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            for i in (0..D).filter(|&i| free(r, i)) {
                for j in (0..D).filter(|&j| free(c, j)) {
                    let value = hess[r][c][(i, j)];
                    if value != 0.0 {
                        f(var(r, i), var(c, j), value);
                    }
                }
            }
        }
        for i in (0..D).filter(|&i| v_free[i]) {
            f(Lam(i), Velocity(i), 1.0);
            f(Velocity(i), Lam(i), 1.0);
        }
        if !self.is_manifold() {
            return;
        }
        for (j, g) in grad.iter().enumerate() {
            for i in 0..D {
                for (part, value) in [(0, g[0][i]), (1, g[1][i])] {
                    if value != 0.0 {
                        f(var(part, i), Nu(j), value);
                        f(Nu(j), var(part, i), value);
                    }
                }
            }
        }
    }
}

/// The final rows at one end point: `2d` conditions on `(q(T), q̇(T))` and, for a terminal
/// manifold, `k ≤ 2d` rows `ψ = 0`, with their derivatives. Fixed-size storage (no heap).
#[derive(Clone, Copy, Debug)]
pub(crate) struct FinalRows<const D: usize> {
    /// Number `k` of terminal multipliers.
    pub multipliers: usize,
    /// The residual, flat: first `2d + k` entries.
    pub residual: [[f64; D]; 4],
    /// `∂rows/∂(q, λ, p_q, p_λ)` of the end point: rows `0 .. 2d + k`, `4d` columns.
    pub d_end: Square<D, 4>,
    /// `∂rows/∂ν`: rows `0 .. 2d` (the ψ rows do not depend on ν), columns `0 .. k`.
    pub d_nu: Square<D, 2>,
}

impl<const D: usize> FinalRows<D> {
    pub(crate) fn empty(multipliers: usize) -> Self {
        Self {
            multipliers,
            residual: [[0.0; D]; 4],
            d_end: Square::zeros(),
            d_nu: Square::zeros(),
        }
    }

    /// Number of rows, `2d + k`.
    pub fn count(&self) -> usize {
        2 * D + self.multipliers
    }

    /// The residual rows.
    pub fn residual(&self) -> &[f64] {
        &self.residual.as_flattened()[..self.count()]
    }

    /// Entry `(row, c)` of `(∂rows/∂(y, p)) · sens`, for a column `c` of the sensitivity
    /// `sens = ∂(y_N, p_N)/∂(unknowns)`.
    pub fn chained(&self, sens: &Square<D, 4>, row: usize, c: usize) -> f64 {
        let mut v = 0.0;
        for e in 0..4 * D {
            let f = self.d_end.get(row, e);
            if f != 0.0 {
                v += f * sens.get(e, c);
            }
        }
        v
    }

    /// Jacobian of the rows from the (ν-weighted) Hessian of `φ + νᵀψ` and the gradients of ψ.
    fn fill_jacobian(
        &mut self,
        hess: &[[Matrix<D>; 2]; 2],
        q_free: &[bool; D],
        v_free: &[bool; D],
        psi_grad: &[[[Vector<D>; 2]; D]; 2],
    ) {
        // Columns: q → 0, λ → D, p_q → 2D, p_λ → 3D; v = −p_λ.
        for i in 0..D {
            if q_free[i] {
                // p_q + ∇_q φ̃: ∂/∂q = φ̃_qq, ∂/∂p_λ = −φ̃_qq̇.
                self.d_end.set(i, 2 * D + i, 1.0);
                for j in 0..D {
                    self.d_end.set(i, j, hess[0][0][(i, j)]);
                    self.d_end.set(i, 3 * D + j, -hess[0][1][(i, j)]);
                }
            } else {
                self.d_end.set(i, i, 1.0);
            }
            let r = D + i;
            if v_free[i] {
                // λ + ∇_q̇ φ̃.
                self.d_end.set(r, D + i, 1.0);
                for j in 0..D {
                    self.d_end.set(r, j, hess[1][0][(i, j)]);
                    self.d_end.set(r, 3 * D + j, -hess[1][1][(i, j)]);
                }
            } else {
                self.d_end.set(r, 3 * D + i, -1.0);
            }
        }
        let grads = psi_grad.as_flattened();
        for j in 0..self.multipliers {
            let g = &grads[j];
            for i in 0..D {
                // ψ_j rows: (∇_q ψ_j, 0, 0, −∇_q̇ ψ_j).
                self.d_end.set(2 * D + j, i, g[0][i]);
                self.d_end.set(2 * D + j, 3 * D + i, -g[1][i]);
                // ∂(transversality rows)/∂ν_j.
                self.d_nu.set(i, j, g[0][i]);
                self.d_nu.set(D + i, j, g[1][i]);
            }
        }
    }
}
