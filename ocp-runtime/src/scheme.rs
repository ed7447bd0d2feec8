//! Discrete Lagrangians: the variational integrators that discretise the new Lagrangian.
//!
//! Both schemes here are quadrature rules on the linear interpolant of `y` over one step,
//!
//! ```text
//! L_d(y0, y1; h) = h Σ_i w_i L( (1 − c_i) y0 + c_i y1, (y1 − y0)/h ),
//! ```
//!
//! midpoint: one node `c = ½, w = 1`; trapezoidal: `c ∈ {0, 1}, w = ½` each. Both are
//! symmetric and of order 2. Their derivatives follow from the chain rule with
//! `α_0 = 1 − c, α_1 = c` (dependence of the node on `y0`, `y1`) and `β_0 = −1/h, β_1 = 1/h`
//! (dependence of the velocity):
//!
//! ```text
//! D_a L_d = h Σ_i w_i (α_a L_y + β_a L_ẏ)
//! ∂(D_a L_d)/∂y_b = h Σ_i w_i (α_a α_b L_yy + α_a β_b L_yẏ + β_a α_b L_ẏy + β_a β_b L_ẏẏ)
//! ```
//!
//! The discrete Legendre transforms are `p⁻_k = −D1 L_d(y_k, y_{k+1})`,
//! `p⁺_{k+1} = D2 L_d(y_k, y_{k+1})`, and the discrete Euler–Lagrange (DEL) equations
//! `D2 L_d(y_{k−1}, y_k) + D1 L_d(y_k, y_{k+1}) = 0` say `p⁺_k = p⁻_k`.

use crate::error::ModelError;
use crate::state::{Block, State, Vector};
use crate::system::System;

/// The discrete Lagrangian of a variational integrator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Scheme {
    /// `L_d = h L((y0 + y1)/2, (y1 − y0)/h)` (order 2).
    #[default]
    Midpoint,
    /// `L_d = h/2 [L(y0, (y1 − y0)/h) + L(y1, (y1 − y0)/h)]` (order 2).
    Trapezoidal,
}

impl Scheme {
    /// Quadrature nodes `(c_i, w_i)` of the scheme on the step.
    pub fn nodes(self) -> &'static [(f64, f64)] {
        match self {
            Scheme::Midpoint => &[(0.5, 1.0)],
            Scheme::Trapezoidal => &[(0.0, 0.5), (1.0, 0.5)],
        }
    }

    /// Order of accuracy of the discrete trajectory and cost.
    pub fn order(self) -> u32 {
        2
    }

    /// A short lowercase name (`"midpoint"`, `"trapezoidal"`).
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Midpoint => "midpoint",
            Scheme::Trapezoidal => "trapezoidal",
        }
    }
}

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

fn node<const D: usize>(c: f64, y0: &State<D>, y1: &State<D>) -> State<D> {
    (1.0 - c) * *y0 + c * *y1
}

/// The velocity `(y1 − y0)/h` of the step.
fn step_velocity<const D: usize>(h: f64, y0: &State<D>, y1: &State<D>) -> State<D> {
    (1.0 / h) * (*y1 - *y0)
}

/// `L_d(y0, y1; h)`.
pub fn discrete_lagrangian<S: System<D, M>, const D: usize, const M: usize>(
    sys: &S,
    scheme: Scheme,
    h: f64,
    y0: &State<D>,
    y1: &State<D>,
) -> Result<f64, ModelError> {
    let w = step_velocity(h, y0, y1);
    let mut sum = 0.0;
    for &(c, wt) in scheme.nodes() {
        sum += wt * sys.lagrangian(&node(c, y0, y1), &w)?;
    }
    Ok(h * sum)
}

/// `(L, L_y, L_ẏ)` at one point, first order only.
fn lagrangian_gradient<S: System<D, M>, const D: usize, const M: usize>(
    sys: &S,
    y: &State<D>,
    ydot: &State<D>,
) -> Result<(f64, State<D>, State<D>), ModelError> {
    let (v, mu) = (&ydot.q, &ydot.lam);
    let f = sys.drift(&y.q, v);
    let (jq_lam, jv_lam) = sys.drift_costate_gradient(&y.q, v, &y.lam);
    let control = sys.control_jet(&y.q, &y.lam)?;
    let value = -mu.dot(v) - y.lam.dot(&f) - control.cost;
    let ly = State::new(-jq_lam - control.grad, -f - control.b_lam);
    let lw = State::new(-mu - jv_lam, -v);
    Ok((value, ly, lw))
}

/// `(D1 L_d(y0, y1), D2 L_d(y0, y1))`, first derivatives only.
pub fn slot_derivatives<S: System<D, M>, const D: usize, const M: usize>(
    sys: &S,
    scheme: Scheme,
    h: f64,
    y0: &State<D>,
    y1: &State<D>,
) -> Result<(State<D>, State<D>), ModelError> {
    let w = step_velocity(h, y0, y1);
    let (mut d1, mut d2) = (State::zeros(), State::zeros());
    for &(c, wt) in scheme.nodes() {
        let (_, ly, lw) = lagrangian_gradient(sys, &node(c, y0, y1), &w)?;
        d1 += (h * wt * (1.0 - c)) * ly + (-wt) * lw;
        d2 += (h * wt * c) * ly + wt * lw;
    }
    Ok((d1, d2))
}

/// The discrete Legendre transform `p⁻_0 = −D1 L_d(y0, y1)`.
pub fn legendre_minus<S: System<D, M>, const D: usize, const M: usize>(
    sys: &S,
    scheme: Scheme,
    h: f64,
    y0: &State<D>,
    y1: &State<D>,
) -> Result<State<D>, ModelError> {
    Ok(-slot_derivatives(sys, scheme, h, y0, y1)?.0)
}

/// The discrete Legendre transform `p⁺_1 = D2 L_d(y0, y1)`.
pub fn legendre_plus<S: System<D, M>, const D: usize, const M: usize>(
    sys: &S,
    scheme: Scheme,
    h: f64,
    y0: &State<D>,
    y1: &State<D>,
) -> Result<State<D>, ModelError> {
    Ok(slot_derivatives(sys, scheme, h, y0, y1)?.1)
}

/// `L_d`, `D1 L_d`, `D2 L_d` and the four Jacobian blocks `∂(D_a L_d)/∂y_b` of one step.
///
/// The Jacobians of the Legendre transforms follow: `∂p⁻_0/∂y_b = −jac[0][b]`,
/// `∂p⁺_1/∂y_b = jac[1][b]`.
pub fn step_jet<S: System<D, M>, const D: usize, const M: usize>(
    sys: &S,
    scheme: Scheme,
    h: f64,
    y0: &State<D>,
    y1: &State<D>,
) -> Result<StepJet<D>, ModelError> {
    let w = step_velocity(h, y0, y1);
    let mut out = StepJet {
        value: 0.0,
        d1: State::zeros(),
        d2: State::zeros(),
        jac: [[Block::zeros(); 2]; 2],
    };
    for &(c, wt) in scheme.nodes() {
        let jet = sys.lagrangian_jet(&node(c, y0, y1), &w)?;
        let g = &jet.grad;
        let hs = &jet.hess;
        let alpha = [1.0 - c, c];
        let beta = [-1.0 / h, 1.0 / h];
        let hw = h * wt;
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
pub fn del_residual<S: System<D, M>, const D: usize, const M: usize>(
    sys: &S,
    scheme: Scheme,
    h: f64,
    y_prev: &State<D>,
    y: &State<D>,
    y_next: &State<D>,
) -> Result<State<D>, ModelError> {
    let (_, d2) = slot_derivatives(sys, scheme, h, y_prev, y)?;
    let (d1, _) = slot_derivatives(sys, scheme, h, y, y_next)?;
    Ok(d2 + d1)
}

/// The DEL residual at an interior node and its three Jacobian blocks with respect to
/// `y_{k−1}`, `y_k`, `y_{k+1}`:
/// `(∂D2L_d⁻/∂y0, ∂D2L_d⁻/∂y1 + ∂D1L_d⁺/∂y0, ∂D1L_d⁺/∂y1)` with `L_d⁻ = L_d(y_{k−1}, y_k)`,
/// `L_d⁺ = L_d(y_k, y_{k+1})`. A solver that sweeps the grid should call [`step_jet`] once
/// per step and combine neighbours instead (each step is shared by two nodes).
pub fn del_jacobian<S: System<D, M>, const D: usize, const M: usize>(
    sys: &S,
    scheme: Scheme,
    h: f64,
    y_prev: &State<D>,
    y: &State<D>,
    y_next: &State<D>,
) -> Result<(State<D>, [Block<D>; 3]), ModelError> {
    let before = step_jet(sys, scheme, h, y_prev, y)?;
    let after = step_jet(sys, scheme, h, y, y_next)?;
    Ok((
        before.d2 + after.d1,
        [
            before.jac[1][0],
            before.jac[1][1] + after.jac[0][0],
            after.jac[0][1],
        ],
    ))
}

/// The discrete momentum map of symmetry `index` at node `k` with momentum `p_k` (either
/// `p⁺_k` or `p⁻_k`; they agree on solutions of the DEL equations):
/// `I_k = p_k·ξ_Y(y_k)`. Exactly conserved when `L_d` is invariant (discrete Noether).
pub fn discrete_momentum_map<S: System<D, M>, const D: usize, const M: usize>(
    sys: &S,
    index: usize,
    y: &State<D>,
    p: &State<D>,
) -> Option<f64> {
    sys.momentum_map(index, y, p)
}

/// The discrete velocity `v_k = −p_{λ,k}` from a discrete momentum.
pub fn discrete_velocity<const D: usize>(p: &State<D>) -> Vector<D> {
    -p.lam
}
