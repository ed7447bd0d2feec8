//! The discretisation of a model: `{ model, scheme, h }`, the only route to the discrete
//! Lagrangian and everything derived from it (MATH.md §4).
//!
//! For a quadrature `(c_i, w_i)` on the linear interpolant of one step,
//!
//! ```text
//! L_d(y0, y1) = h Σ_i w_i L(y(c_i), ẏ),   y(c) = (1 − c) y0 + c y1,   ẏ = (y1 − y0)/h
//! D_a L_d = h Σ_i w_i (α_a L_y + β_a L_ẏ),          α = (1 − c, c),  β = (−1/h, 1/h)
//! ∂(D_a L_d)/∂y_b = h Σ_i w_i (α_a α_b L_yy + α_a β_b L_yẏ + β_a α_b L_ẏy + β_a β_b L_ẏẏ)
//! ```
//!
//! The discrete Legendre transforms are `p⁻_k = −D1 L_d(y_k, y_{k+1})`,
//! `p⁺_{k+1} = D2 L_d(y_k, y_{k+1})`, and the discrete Euler–Lagrange (DEL) equations
//! `D2 L_d(y_{k−1}, y_k) + D1 L_d(y_k, y_{k+1}) = 0` say `p⁺_k = p⁻_k`.
//!
//! The step interface is two slots `(y_k, y_{k+1})` with their four Jacobian blocks
//! ([`StepJet`]): a scheme with interior stage values eliminates them inside the step (static
//! condensation), so the solvers see the same shape for every scheme.

use nalgebra::SVector;

use crate::error::ModelError;
use crate::scheme::Scheme;
use crate::state::{Block, State};
use crate::system::System;

/// The discrete Lagrangian of one step with its slot derivatives and their Jacobians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepJet<const D: usize> {
    /// `L_d(y0, y1)`.
    pub value: f64,
    /// `D1 L_d(y0, y1)` (so `p⁻_0 = −d1`).
    pub d1: State<D>,
    /// `D2 L_d(y0, y1)` (so `p⁺_1 = d2`).
    pub d2: State<D>,
    /// `jac[a][b] = ∂(D_{a+1} L_d)/∂y_b`, `a, b ∈ {0, 1}`.
    pub jac: [[Block<D>; 2]; 2],
}

impl<const D: usize> StepJet<D> {
    /// All zero (storage before the first evaluation).
    pub fn zeros() -> Self {
        Self {
            value: 0.0,
            d1: State::zeros(),
            d2: State::zeros(),
            jac: [[Block::zeros(); 2]; 2],
        }
    }
}

/// A model discretised by a scheme with step `h`.
pub struct Discretisation<'a, S, const D: usize, const M: usize> {
    model: &'a S,
    scheme: Scheme,
    h: f64,
}

// Manual impls: `S` itself need not be `Clone`.
impl<S, const D: usize, const M: usize> Clone for Discretisation<'_, S, D, M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<S, const D: usize, const M: usize> Copy for Discretisation<'_, S, D, M> {}

impl<'a, S: System<D, M>, const D: usize, const M: usize> Discretisation<'a, S, D, M> {
    /// `model` discretised by `scheme` with step `h`.
    pub fn new(model: &'a S, scheme: Scheme, h: f64) -> Self {
        Self { model, scheme, h }
    }

    /// The model.
    pub fn model(&self) -> &'a S {
        self.model
    }

    /// The scheme.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }

    /// The step `h`.
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// The quadrature points of the step `(y0, y1)`: `(c_i, w_i, y(c_i))` and the step
    /// velocity `ẏ = (y1 − y0)/h` shared by all of them.
    fn points(
        &self,
        y0: &State<D>,
        y1: &State<D>,
    ) -> (
        impl Iterator<Item = (f64, f64, State<D>)> + use<'_, S, D, M>,
        State<D>,
    ) {
        let (y0, y1) = (*y0, *y1);
        let velocity = (1.0 / self.h) * (y1 - y0);
        let points =
            (self.scheme.nodes().iter()).map(move |&(c, w)| (c, w, (1.0 - c) * y0 + c * y1));
        (points, velocity)
    }

    /// `L_d(y0, y1)`.
    ///
    /// # Errors
    /// A model error at a quadrature point (e.g. a metric that is not positive definite).
    pub fn discrete_lagrangian(&self, y0: &State<D>, y1: &State<D>) -> Result<f64, ModelError> {
        let (points, velocity) = self.points(y0, y1);
        let mut sum = 0.0;
        for (_, w, y) in points {
            sum += w * self.model.lagrangian(&y, &velocity)?;
        }
        Ok(self.h * sum)
    }

    /// `(D1 L_d(y0, y1), D2 L_d(y0, y1))`, first derivatives only.
    ///
    /// # Errors
    /// A model error at a quadrature point.
    pub fn slot_derivatives(
        &self,
        y0: &State<D>,
        y1: &State<D>,
    ) -> Result<(State<D>, State<D>), ModelError> {
        let (points, velocity) = self.points(y0, y1);
        let (mut d1, mut d2) = (State::zeros(), State::zeros());
        for (c, w, y) in points {
            let (_, ly, lw) = self.model.lagrangian_gradient(&y, &velocity)?;
            d1 += (self.h * w * (1.0 - c)) * ly + (-w) * lw;
            d2 += (self.h * w * c) * ly + w * lw;
        }
        Ok((d1, d2))
    }

    /// The discrete Legendre transform `p⁻_0 = −D1 L_d(y0, y1)`.
    ///
    /// # Errors
    /// A model error at a quadrature point.
    pub fn legendre_minus(&self, y0: &State<D>, y1: &State<D>) -> Result<State<D>, ModelError> {
        Ok(-self.slot_derivatives(y0, y1)?.0)
    }

    /// The discrete Legendre transform `p⁺_1 = D2 L_d(y0, y1)`.
    ///
    /// # Errors
    /// A model error at a quadrature point.
    pub fn legendre_plus(&self, y0: &State<D>, y1: &State<D>) -> Result<State<D>, ModelError> {
        Ok(self.slot_derivatives(y0, y1)?.1)
    }

    /// `L_d`, `D1 L_d`, `D2 L_d` and the four Jacobian blocks `∂(D_a L_d)/∂y_b` of one step.
    ///
    /// The Jacobians of the Legendre transforms follow: `∂p⁻_0/∂y_b = −jac[0][b]`,
    /// `∂p⁺_1/∂y_b = jac[1][b]`.
    ///
    /// # Errors
    /// A model error at a quadrature point.
    pub fn step_jet(&self, y0: &State<D>, y1: &State<D>) -> Result<StepJet<D>, ModelError> {
        let (points, velocity) = self.points(y0, y1);
        let h = self.h;
        let beta = [-1.0 / h, 1.0 / h];
        let mut out = StepJet::zeros();
        for (c, w, y) in points {
            let jet = self.model.lagrangian_jet(&y, &velocity)?;
            let (g, hs) = (&jet.grad, &jet.hess);
            let alpha = [1.0 - c, c];
            let hw = h * w;
            out.value += hw * jet.value;
            let ly = State::new(g[0], g[1]);
            let lw = State::new(g[2], g[3]);
            out.d1 += hw * (alpha[0] * ly + beta[0] * lw);
            out.d2 += hw * (alpha[1] * ly + beta[1] * lw);
            // jac[a][b] += hw (α_a T_b + β_a U_b) with T_b = L_yy α_b + L_yẏ β_b and
            // U_b = L_ẏy α_b + L_ẏẏ β_b: 16 block operations instead of 64.
            let quadrant = |r0: usize, c0: usize| {
                Block([
                    [hs[r0][c0], hs[r0][c0 + 1]],
                    [hs[r0 + 1][c0], hs[r0 + 1][c0 + 1]],
                ])
            };
            let (lyy, lyw, lwy, lww) = (
                quadrant(0, 0),
                quadrant(0, 2),
                quadrant(2, 0),
                quadrant(2, 2),
            );
            for b in 0..2 {
                let t = Block::combine(alpha[b], &lyy, beta[b], &lyw);
                let u = Block::combine(alpha[b], &lwy, beta[b], &lww);
                for a in 0..2 {
                    out.jac[a][b] += Block::combine(hw * alpha[a], &t, hw * beta[a], &u);
                }
            }
        }
        Ok(out)
    }

    /// The DEL residual at an interior node, `D2 L_d(y_{k−1}, y_k) + D1 L_d(y_k, y_{k+1})`.
    ///
    /// # Errors
    /// A model error at a quadrature point of either step.
    pub fn del_residual(
        &self,
        y_prev: &State<D>,
        y: &State<D>,
        y_next: &State<D>,
    ) -> Result<State<D>, ModelError> {
        let (_, d2) = self.slot_derivatives(y_prev, y)?;
        let (d1, _) = self.slot_derivatives(y, y_next)?;
        Ok(d2 + d1)
    }

    /// The DEL residual at an interior node and its three Jacobian blocks with respect to
    /// `y_{k−1}`, `y_k`, `y_{k+1}`:
    /// `(∂D2L_d⁻/∂y0, ∂D2L_d⁻/∂y1 + ∂D1L_d⁺/∂y0, ∂D1L_d⁺/∂y1)` with `L_d⁻ = L_d(y_{k−1}, y_k)`,
    /// `L_d⁺ = L_d(y_k, y_{k+1})`. A solver that sweeps the grid calls [`Self::step_jet`] once
    /// per step and combines neighbours instead (each step is shared by two nodes).
    ///
    /// # Errors
    /// A model error at a quadrature point of either step.
    pub fn del_jacobian(
        &self,
        y_prev: &State<D>,
        y: &State<D>,
        y_next: &State<D>,
    ) -> Result<(State<D>, [Block<D>; 3]), ModelError> {
        let before = self.step_jet(y_prev, y)?;
        let after = self.step_jet(y, y_next)?;
        Ok((
            before.d2 + after.d1,
            [
                before.jac[1][0],
                before.jac[1][1] + after.jac[0][0],
                after.jac[0][1],
            ],
        ))
    }

    /// The discrete running cost of one step, `h Σ_i w_i ½ λ(c_i)ᵀ b(q(c_i)) λ(c_i)`, and the
    /// controls `u(c_i) = g⁻¹ρᵀλ` at its quadrature nodes, passed to `control(c_i, u)`.
    ///
    /// # Errors
    /// A model error at a quadrature point.
    pub fn step_cost_and_controls(
        &self,
        y0: &State<D>,
        y1: &State<D>,
        mut control: impl FnMut(f64, SVector<f64, M>),
    ) -> Result<f64, ModelError> {
        let (points, _) = self.points(y0, y1);
        let mut cost = 0.0;
        for (c, w, y) in points {
            let jet = self.model.control_jet(&y.q, &y.lam)?;
            cost += self.h * w * jet.cost;
            control(c, jet.u);
        }
        Ok(cost)
    }

    /// The discrete momentum map of symmetry `index` at a node with momentum `p` (either
    /// `p⁺_k` or `p⁻_k`; they agree on solutions of the DEL equations):
    /// `I_k = p_k·ξ_Y(y_k)`. Exactly conserved when `L_d` is invariant (discrete Noether);
    /// `None` past the model's last symmetry.
    pub fn momentum_map(&self, index: usize, y: &State<D>, p: &State<D>) -> Option<f64> {
        self.model.momentum_map(index, y, p)
    }
}
