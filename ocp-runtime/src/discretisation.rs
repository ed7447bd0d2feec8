//! The discretisation of a model: `{ model, scheme, h, t0 }`, the only route to the discrete
//! Lagrangian and everything derived from it (MATH.md §4 and §8).
//!
//! A step starts at `t0` (the step methods below are those of the step `[t0, t0 + h]`;
//! [`Discretisation::at_step`] gives step `k` of a grid); its quadrature nodes are at the
//! absolute times `t0 + c_i h`, where a time-dependent model is evaluated.
//!
//! A step is the polynomial through the control points `Y_0 = y0, Y_1 … Y_{s−1}, Y_s = y1`
//! (see [`crate::scheme`]); with `α_j = ℓ_j(c_i)` and `β_j = ℓ'_j(c_i)/h` at quadrature node
//! `(c_i, w_i)`, the step action and its derivatives are
//!
//! ```text
//! A = h Σ_i w_i L(Σ_j α_j Y_j, Σ_j β_j Y_j)
//! ∂A/∂Y_a = h Σ_i w_i (α_a L_y + β_a L_ẏ)
//! ∂²A/∂Y_a∂Y_b = h Σ_i w_i (α_a α_b L_yy + α_a β_b L_yẏ + β_a α_b L_ẏy + β_a β_b L_ẏẏ)
//! ```
//!
//! For the two-point schemes (`s = 1`) `L_d = A` and `D_a L_d = ∂A/∂Y_a`. For `s > 1` the
//! interior points are eliminated inside the step (static condensation): Newton on
//! `g_i = ∂A/∂Y_i = 0` from a warm start ([`StageValues`]) and, with `Δ = −H_ii⁻¹ g_i` of
//! the last linearisation,
//!
//! ```text
//! D_a L_d = g_a + H_ai Δ,      ∂(D_a L_d)/∂y_b = H_ab − H_ai H_ii⁻¹ H_ib,      a, b ∈ {0, s}
//! ```
//!
//! (the envelope theorem and the implicit-function theorem at the stationary point).
//!
//! The discrete Legendre transforms are `p⁻_k = −D1 L_d(y_k, y_{k+1})`,
//! `p⁺_{k+1} = D2 L_d(y_k, y_{k+1})`, and the discrete Euler–Lagrange (DEL) equations
//! `D2 L_d(y_{k−1}, y_k) + D1 L_d(y_k, y_{k+1}) = 0` say `p⁺_k = p⁻_k`.
//!
//! The step interface is two slots `(y_k, y_{k+1})` with their four Jacobian blocks
//! ([`StepJet`]) for every scheme, so the solvers see the same shape whatever the degree.

use nalgebra::SVector;

use crate::controls::Controls;
use crate::dense::{Square, factor_in_place, substitute_columns, substitute_in_place};
use crate::error::ModelError;
#[cfg(feature = "alloc")]
use crate::inertia::Inertia;
use crate::jet::LagrangianBlocks;
use crate::scheme::{MAX_INTERIOR, Scheme};
use crate::shape::{StepShape, with_step_shape};
use crate::state::{Block, Matrix, State, mix, scaled};
use crate::system::{AtTime, System};

/// The size of a stage correction `delta`: its largest entry in `q` relative to the largest
/// `|Y_q|` of the step's points `points`, and the same in `λ` (the two parts are in other
/// units: an absolute measure would judge the `q` stages by the size of `λ` on a short
/// horizon, and the reverse on a long one).
fn relative_correction<const D: usize, const N: usize>(
    delta: &[State<D>; N],
    points: &[State<D>; N],
) -> f64 {
    let largest = |of: &[State<D>], lam: bool| {
        let part = |y: &State<D>| if lam { y.lam.amax() } else { y.q.amax() };
        of.iter().fold(0.0_f64, |m, y| m.max(part(y)))
    };
    let (q, lam) = (false, true);
    let ratio = |d: f64, s: f64| {
        if d == 0.0 {
            0.0
        } else {
            d / s.max(f64::MIN_POSITIVE)
        }
    };
    ratio(largest(delta, q), largest(points, q))
        .max(ratio(largest(delta, lam), largest(points, lam)))
}

/// Newton iterations allowed on the interior stage equations of one step.
const STAGE_ITERATIONS: usize = 16;
/// Stop when the stage correction is below this, relative to the stages' size (see
/// [`relative_correction`]): the Hessian of
/// the last linearisation is then the one at the stationary point to round-off, so the
/// condensed blocks (and the flow's sensitivities built from them) are exact too.
const STAGE_TOLERANCE: f64 = 1e-14;
/// Or when a correction below this no longer shrinks by half: the round-off floor.
pub(crate) const STAGE_FLOOR: f64 = 1e-9;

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
    #[inline]
    pub fn zeros() -> Self {
        Self {
            value: 0.0,
            d1: State::zeros(),
            d2: State::zeros(),
            jac: [[Block::zeros(); 2]; 2],
        }
    }
}

/// The interior control points `Y_1 … Y_{s−1}` of one step, kept between evaluations as a
/// warm start (unused by the two-point schemes). Stored as offsets from the chord
/// `(1 − d_j) y0 + d_j y1`, so that a start for moved ends is already first-order right.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageValues<const D: usize> {
    offsets: [State<D>; MAX_INTERIOR],
}

impl<const D: usize> Default for StageValues<D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const D: usize> StageValues<D> {
    /// The chord: interior points on the straight line between the ends.
    pub fn new() -> Self {
        Self {
            offsets: [State::zeros(); MAX_INTERIOR],
        }
    }

    /// All `s + 1` control points of the step `(y0, y1)` (only the first `N` are meaningful).
    fn control_points<const N: usize>(
        &self,
        scheme: Scheme,
        y0: &State<D>,
        y1: &State<D>,
    ) -> [State<D>; N] {
        let d = scheme.control_points();
        core::array::from_fn(|j| match j {
            0 => *y0,
            j if j + 1 == N => *y1,
            j => (1.0 - d[j]) * *y0 + d[j] * *y1 + self.offsets[j - 1],
        })
    }

    fn store<const N: usize>(&mut self, scheme: Scheme, points: &[State<D>; N]) {
        let d = scheme.control_points();
        let (y0, y1) = (points[0], points[N - 1]);
        for j in 1..N - 1 {
            self.offsets[j - 1] = points[j] - ((1.0 - d[j]) * y0 + d[j] * y1);
        }
    }

    /// The control points `Y_0 … Y_s` of the step `(y0, y1)` of `scheme` in the first
    /// `s + 1` entries, zeros after them.
    pub(crate) fn points(
        &self,
        scheme: Scheme,
        y0: &State<D>,
        y1: &State<D>,
    ) -> [State<D>; MAX_INTERIOR + 2] {
        let d = scheme.control_points();
        core::array::from_fn(|j| match j {
            0 => *y0,
            j if j + 1 == d.len() => *y1,
            j if j < d.len() => (1.0 - d[j]) * *y0 + d[j] * *y1 + self.offsets[j - 1],
            _ => State::zeros(),
        })
    }
}

/// How the interior stages at their stationary values move with the ends, to first order:
/// `δY_j = −(H_ii⁻¹ H_ie)_j δe` (the implicit-function theorem on `g_i = 0`).
pub(crate) type StageResponse<const D: usize> = [[Block<D>; 2]; MAX_INTERIOR];

impl<const D: usize> StageValues<D> {
    /// Moves the stages with moves `dy0, dy1` of the ends along `response`, so that a
    /// re-evaluation at the moved ends starts within `O(|δe|²)` of its stationary point.
    pub(crate) fn follow(
        &mut self,
        scheme: Scheme,
        response: &StageResponse<D>,
        (dy0, dy1): (&State<D>, &State<D>),
    ) {
        let d = scheme.control_points();
        for j in 0..scheme.interior_points() {
            let [z0, z1] = &response[j];
            let chord = (1.0 - d[j + 1]) * *dy0 + d[j + 1] * *dy1;
            self.offsets[j] = self.offsets[j] - z0.mul_state(dy0) - z1.mul_state(dy1) - chord;
        }
    }
}

/// How the interior stages of a linearised step move: `Y_j += Δ_j − Z_j,0 δy0 − Z_j,1 δy1`
/// for moves `δy0, δy1` of the ends (`Δ = −H_ii⁻¹ g_i`, `Z = H_ii⁻¹ H_ie`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct StageUpdate<const D: usize> {
    delta: [State<D>; MAX_INTERIOR],
    response: StageResponse<D>,
    /// How far the stages were from their equations: `max |Δ|` relative to the stages, part
    /// by part (see [`relative_correction`]).
    pub size: f64,
}

impl<const D: usize> StageUpdate<D> {
    /// No move (storage before the first linearisation).
    pub(crate) fn none() -> Self {
        Self {
            delta: [State::zeros(); MAX_INTERIOR],
            response: [[Block::zeros(); 2]; MAX_INTERIOR],
            size: 0.0,
        }
    }
}

impl<const D: usize> StageValues<D> {
    /// Applies `alpha` times `update` for moves `dy0, dy1` of the ends (already scaled by
    /// `alpha`; the chord moves with them): `Y_j += α Δ_j − Z_j,0 δy0 − Z_j,1 δy1`.
    pub(crate) fn apply(
        &mut self,
        scheme: Scheme,
        (update, alpha): (&StageUpdate<D>, f64),
        (dy0, dy1): (&State<D>, &State<D>),
    ) {
        for j in 0..scheme.interior_points() {
            self.offsets[j] += alpha * update.delta[j];
        }
        self.follow(scheme, &update.response, (dy0, dy1));
    }
}

/// The first-order rows of one step at the current interior stages: the end derivatives
/// `∂A/∂y0`, `∂A/∂y1` of the step action (`D1 L_d`, `D2 L_d` once the stages are
/// stationary) and the stage residuals `g_i = ∂A/∂Y_i` (zero past the scheme's interior
/// points), with, when asked for, the sums `Σ_j |∂g_i/∂Y_j| |Y_j|` over all control points
/// that set the round-off floors of the stage rows.
#[derive(Clone, Copy, Debug)]
#[cfg_attr(not(feature = "alloc"), allow(dead_code))] // the rows serve the full discretisation
pub(crate) struct StepRows<const D: usize> {
    pub d1: State<D>,
    pub d2: State<D>,
    pub interior: [State<D>; MAX_INTERIOR],
    pub floors: [State<D>; MAX_INTERIOR],
}

impl<const D: usize> StepRows<D> {
    /// The rows of a two-point step (no interior rows).
    #[inline]
    pub(crate) fn ends(d1: State<D>, d2: State<D>) -> Self {
        Self {
            d1,
            d2,
            interior: [State::zeros(); MAX_INTERIOR],
            floors: [State::zeros(); MAX_INTERIOR],
        }
    }
}

/// `hess[a][b] += hw (α_a T_b + β_a U_b)` with `T_b = L_yy α_b + L_yẏ β_b` and
/// `U_b = L_ẏy α_b + L_ẏẏ β_b` (2N + N² block operations instead of 4N²), written out in
/// `(q, λ)` blocks so that the structural zeros of the new Lagrangian's Hessian cost nothing:
///
/// ```text
/// T_b = [α L_qq + β L_qq̇    α L_qλ]      U_b = [α L_q̇q + β L_q̇q̇    α L_q̇λ − β I]
///       [α L_λq + β L_λq̇    α L_λλ]            [−β I                0          ]
/// ```
///
/// (`α = α_b`, `β = β_b`). The remaining terms are formed and summed in the same order as the
/// full block expression, so the result is the same to the bit.
#[inline]
fn add_node_hessian<const D: usize, const N: usize>(
    hess: &mut [[Block<D>; N]; N],
    l: &LagrangianBlocks<D>,
    hw: f64,
    (alpha, beta): (&[f64; N], &[f64; N]),
) {
    let minus_id = -Matrix::<D>::identity();
    let (lq_l, lv_q, lv_l) = (l.ql.transpose(), l.qv.transpose(), l.lv.transpose());
    for b in 0..N {
        let (x, y) = (alpha[b], beta[b]);
        let t = [
            [mix(x, &l.qq, y, &l.qv), scaled(x, &l.ql)],
            [mix(x, &lq_l, y, &l.lv), scaled(x, &l.ll)],
        ];
        let u = [
            mix(x, &lv_q, y, &l.vv),
            mix(x, &lv_l, y, &minus_id),
            scaled(y, &minus_id),
        ];
        for a in 0..N {
            let (xa, ya) = (hw * alpha[a], hw * beta[a]);
            let block = &mut hess[a][b].0;
            block[0][0] += mix(xa, &t[0][0], ya, &u[0]);
            block[0][1] += mix(xa, &t[0][1], ya, &u[1]);
            block[1][0] += mix(xa, &t[1][0], ya, &u[2]);
            block[1][1] += scaled(xa, &t[1][1]);
        }
    }
}

/// The Hessian blocks `jac[a][b]` of a two-point step whose one quadrature node gives both
/// points the value weight `α` and the slopes `∓β` (the midpoint rule), written out: with
/// `P = hw α² H_yy`, `Q = hw α β H_yẏ`, `R = hw β² H_ẏẏ` (the parts of the new Lagrangian's
/// Hessian in `y = (q, λ)` and `ẏ`) block `[a][b]` is `P + s_b Q + s_a Qᵀ + s_a s_b R`
/// (`s_0 = −1`, `s_1 = 1`). In `(q, λ)` parts, with `A = hw α² L_qq`, `V = hw β² L_q̇q̇`,
/// `S± = hw α β (L_qq̇ ± L_qq̇ᵀ)`, `C = hw α² L_qλ`, `G = hw α β L_λq̇`, `Λ = hw α² L_λλ`,
/// `y = hw β²`:
///
/// ```text
/// [0][0] = [A + V − S₊   C − yI − Gᵀ]    [0][1] = [A − V + S₋   C + yI − Gᵀ]
///          [Cᵀ − yI − G  Λ          ]             [Cᵀ + yI + G  Λ          ]
/// [1][1] = [A + V + S₊   C − yI + Gᵀ]    [1][0] = [0][1]ᵀ
///          [Cᵀ − yI + G  Λ          ]
/// ```
#[inline]
fn mirrored_step_hessian<const D: usize>(
    l: &LagrangianBlocks<D>,
    hw: f64,
    (alpha, beta): (f64, f64),
) -> [[Block<D>; 2]; 2] {
    let (x, y, z) = (hw * alpha * alpha, hw * beta * beta, hw * alpha * beta);
    let (a, v, c, lam) = (l.qq * x, l.vv * y, l.ql * x, l.ll * x);
    let (zqv, g) = (l.qv * z, l.lv * z);
    let (s_plus, s_minus) = (zqv + zqv.transpose(), zqv - zqv.transpose());
    let y_id = Matrix::<D>::identity() * y;
    let (c_minus, c_plus) = (c - y_id, c + y_id);
    let (ct_minus, ct_plus) = (c_minus.transpose(), c_plus.transpose());
    let gt = g.transpose();
    let (a_plus_v, a_minus_v) = (a + v, a - v);
    let j01 = Block([[a_minus_v + s_minus, c_plus - gt], [ct_plus + g, lam]]);
    [
        [
            Block([[a_plus_v - s_plus, c_minus - gt], [ct_minus - g, lam]]),
            j01,
        ],
        [
            j01.transpose(),
            Block([[a_plus_v + s_plus, c_minus + gt], [ct_minus + g, lam]]),
        ],
    ]
}

/// What one quadrature node (weight `w`, `hw = h w`) adds to `∂A/∂Y_a`, for the point's value
/// weight `α_a = ℓ_a(c)` and slope `ℓ'_a(c)`: `h w (α_a L_y + (ℓ'_a / h) L_ẏ)`.
#[inline]
fn node_gradient<const D: usize>(
    (ly, lw): (&State<D>, &State<D>),
    (hw, w): (f64, f64),
    (alpha, slope): (f64, f64),
) -> State<D> {
    (hw * alpha) * *ly + (w * slope) * *lw
}

/// The step action `A` of `N` control points with its gradient and Hessian.
struct ActionJet<const D: usize, const N: usize> {
    value: f64,
    grad: [State<D>; N],
    hess: [[Block<D>; N]; N],
}

impl<const D: usize, const N: usize> ActionJet<D, N> {
    #[inline]
    fn zeros() -> Self {
        Self {
            value: 0.0,
            grad: [State::zeros(); N],
            hess: [[Block::zeros(); N]; N],
        }
    }
}

/// A model discretised by a scheme with step `h`, the step starting at `t0`.
pub struct Discretisation<'a, S, const D: usize, const M: usize> {
    model: &'a S,
    scheme: Scheme,
    h: f64,
    t0: f64,
    /// The end `T` of the grid (∞ if none): no point is evaluated past it, and a point within
    /// round-off of it is evaluated at it.
    end: f64,
    /// The admissible controls every step is evaluated with.
    controls: Controls<M>,
    /// The node times `t_0 … t_N` of a non-uniform grid (`None`: uniform, `t_k = t0 + k h`).
    nodes: Option<&'a [f64]>,
}

// Manual impls: `S` itself need not be `Clone`.
impl<S, const D: usize, const M: usize> Clone for Discretisation<'_, S, D, M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<S, const D: usize, const M: usize> Copy for Discretisation<'_, S, D, M> {}

impl<'a, S: System<D, M>, const D: usize, const M: usize> Discretisation<'a, S, D, M> {
    /// `model` discretised by `scheme` with step `h`, the step starting at `t0 = 0`, with the
    /// model's admissible controls.
    pub fn new(model: &'a S, scheme: Scheme, h: f64) -> Self {
        Self {
            model,
            scheme,
            h,
            t0: 0.0,
            end: f64::INFINITY,
            controls: model.admissible_controls(),
            nodes: None,
        }
    }

    /// The same discretisation on the grid with node times `nodes` (`t_0 … t_N`, increasing):
    /// step `k` is `[t_k, t_{k+1}]`, of length `h_k = t_{k+1} − t_k`. The discrete action is
    /// `Σ_k L_d(y_k, y_{k+1}; h_k)`; its DEL equations `D2 L_d(·; h_{k−1}) + D1 L_d(·; h_k) = 0`
    /// are those of the uniform grid with the step of each side.
    pub fn on_nodes(self, nodes: &'a [f64]) -> Self {
        Self {
            nodes: Some(nodes),
            ..self
        }
    }

    /// The same discretisation on a grid that ends at `end`: the points `t0 + c h` of its
    /// last step, which can round past `end` (`(N − 1)h + h ≠ T` in floating point), are
    /// evaluated at `end` exactly, so that a model defined only on `[0, T]` is never
    /// evaluated outside it.
    pub fn ending_at(self, end: f64) -> Self {
        Self { end, ..self }
    }

    /// The same discretisation with the admissible controls `controls` (a problem's).
    pub fn with_controls(self, controls: Controls<M>) -> Self {
        Self { controls, ..self }
    }

    /// The admissible controls of the steps.
    pub fn controls(&self) -> &Controls<M> {
        &self.controls
    }

    /// The same discretisation with its step starting at `t0` (the start of a grid
    /// `t_k = t0 + k h`; only a time-dependent model sees it).
    pub fn starting_at(self, t0: f64) -> Self {
        Self { t0, ..self }
    }

    /// The start `t0` of the step.
    pub fn start_time(&self) -> f64 {
        self.t0
    }

    /// Step `k` of the grid that starts here: the step `[t0 + k h, t0 + (k + 1) h]`, or
    /// `[t_k, t_{k+1}]` on a grid of given nodes ([`Self::on_nodes`]; a `k` past its last step
    /// continues with the last step's length).
    pub fn at_step(&self, k: usize) -> Self {
        match self.nodes {
            Some(nodes) if nodes.len() >= 2 => {
                let last = nodes.len() - 2;
                let (t0, h) = if k <= last {
                    (nodes[k], nodes[k + 1] - nodes[k])
                } else {
                    let h = nodes[last + 1] - nodes[last];
                    (nodes[last + 1] + (k - last - 1) as f64 * h, h)
                };
                Self { t0, h, ..*self }
            }
            _ => self.starting_at(self.t0 + k as f64 * self.h),
        }
    }

    /// The node times of a grid of given nodes ([`Self::on_nodes`]); `None` on a uniform one.
    pub fn nodes(&self) -> Option<&'a [f64]> {
        self.nodes
    }

    /// The time of node `k` of the grid that starts here (`t0 + k h`, or `t_k`).
    pub fn node_time(&self, k: usize) -> f64 {
        match self.nodes {
            Some(nodes) => nodes.get(k).copied().unwrap_or(f64::NAN),
            None => self.t0 + k as f64 * self.h,
        }
    }

    /// The model at the time `t0 + c h` of the point `c ∈ [0, 1]` of the step, with the
    /// discretisation's admissible controls.
    pub fn model_at(&self, c: f64) -> AtTime<'a, S, M> {
        self.model_at_time(self.t0 + c * self.h)
    }

    /// The model at the absolute time `t`, with the discretisation's admissible controls
    /// (at the grid's end for a `t` past it or within a few ulps of it).
    pub fn model_at_time(&self, t: f64) -> AtTime<'a, S, M> {
        let end = self.end;
        let t = if end.is_finite() && (t > end || end - t <= 4.0 * f64::EPSILON * end.abs()) {
            end
        } else {
            t
        };
        self.model.at_time(t).with_controls(self.controls)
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

    /// The quadrature points of the step through `points`: `(c_i, w_i, α, β, y(c_i),
    /// ẏ(c_i))` with `α_j = ℓ_j(c_i)`, `β_j = ℓ'_j(c_i)` (not yet divided by `h`).
    #[inline]
    fn quadrature<'p, const N: usize>(
        &self,
        points: &'p [State<D>; N],
    ) -> impl Iterator<Item = (f64, f64, [f64; N], [f64; N], State<D>, State<D>)> + use<'p, S, D, M, N>
    {
        let tableau = self.scheme.tableau();
        let inv_h = 1.0 / self.h;
        tableau.nodes.iter().enumerate().map(move |(i, &(c, w))| {
            let alpha: [f64; N] = core::array::from_fn(|j| tableau.basis[i][j]);
            let beta: [f64; N] = core::array::from_fn(|j| tableau.slope[i][j]);
            let (mut y, mut v) = (State::zeros(), State::zeros());
            for j in 0..N {
                y += alpha[j] * points[j];
                v += beta[j] * points[j];
            }
            (c, w, alpha, beta, y, inv_h * v)
        })
    }

    /// `A`, its gradient and Hessian in the control points, into `out` (a large value for
    /// d = 10 and five control points: filled in place, not returned).
    #[inline]
    fn action_jet<const N: usize>(
        &self,
        points: &[State<D>; N],
        out: &mut ActionJet<D, N>,
    ) -> Result<(), ModelError> {
        let h = self.h;
        *out = ActionJet::zeros();
        for (c, w, alpha, slope, y, velocity) in self.quadrature(points) {
            let jet = LagrangianBlocks::of(&self.model_at(c), &y, &velocity)?;
            let g = &jet.grad;
            let beta = slope.map(|s| s / h);
            let hw = h * w;
            out.value += hw * jet.value;
            let (ly, lw) = (State::new(g[0], g[1]), State::new(g[2], g[3]));
            for a in 0..N {
                out.grad[a] += node_gradient((&ly, &lw), (hw, w), (alpha[a], slope[a]));
            }
            add_node_hessian(&mut out.hess, &jet, hw, (&alpha, &beta));
        }
        Ok(())
    }

    /// The step jet of a two-point scheme: `L_d = A`.
    #[inline(always)]
    pub(crate) fn two_point_jet(
        &self,
        y0: &State<D>,
        y1: &State<D>,
    ) -> Result<StepJet<D>, ModelError> {
        let points = [*y0, *y1];
        let mut nodes = self.quadrature(&points);
        if let (Some(node), None) = (nodes.next(), nodes.next()) {
            let (alpha, slope) = (node.2, node.3);
            if alpha[0] == alpha[1] && slope[0] == -slope[1] {
                return self.mirrored_node_jet(node);
            }
        }
        let mut jet = ActionJet::zeros();
        self.action_jet::<2>(&points, &mut jet)?;
        Ok(StepJet {
            value: jet.value,
            d1: jet.grad[0],
            d2: jet.grad[1],
            jac: jet.hess,
        })
    }

    /// [`Self::two_point_jet`] of a scheme with one quadrature node at which both points have
    /// the same value weight and opposite slopes (the midpoint rule): the accumulation of
    /// [`Self::action_jet`] for that one node, written straight into the step jet. `node` is
    /// what [`Self::quadrature`] gives for it.
    #[inline(always)]
    fn mirrored_node_jet(
        &self,
        (c, w, alpha, slope, y, velocity): (f64, f64, [f64; 2], [f64; 2], State<D>, State<D>),
    ) -> Result<StepJet<D>, ModelError> {
        let jet = LagrangianBlocks::of(&self.model_at(c), &y, &velocity)?;
        let hw = self.h * w;
        let g = &jet.grad;
        let (ly, lw) = (State::new(g[0], g[1]), State::new(g[2], g[3]));
        let grad = |a: usize| node_gradient((&ly, &lw), (hw, w), (alpha[a], slope[a]));
        Ok(StepJet {
            value: hw * jet.value,
            d1: grad(0),
            d2: grad(1),
            jac: mirrored_step_hessian(&jet, hw, (alpha[0], slope[1] / self.h)),
        })
    }

    /// The step jet of a scheme with `N − 2` interior points (`P = 2(N − 2)` parts of `D`):
    /// Newton on the stage equations from `stages`, backtracking on `‖g_i‖` (the step action
    /// is a saddle, so its value cannot serve), then the condensed rows and blocks.
    pub(crate) fn condensed_jet<const N: usize, const P: usize>(
        &self,
        (y0, y1): (&State<D>, &State<D>),
        stages: &mut StageValues<D>,
    ) -> Result<StepJet<D>, ModelError> {
        let mut points = stages.control_points::<N>(self.scheme, y0, y1);
        let (mut step, mut step_size) = ([State::zeros(); N], 0.0);
        let (mut previous, mut last_norm) = (f64::INFINITY, f64::INFINITY);
        let mut jet = ActionJet::zeros();
        for _ in 0..STAGE_ITERATIONS {
            let evaluated = self.action_jet::<N>(&points, &mut jet);
            let norm = evaluated.as_ref().map_or(f64::NAN, |()| {
                (jet.grad[1..N - 1].iter()).fold(0.0, |m, g| m + g.dot(g))
            });
            // A correction that did not decrease ‖g_i‖ (or left the model's domain) is halved,
            // unless it was already at the round-off floor.
            let decreased = norm <= last_norm;
            if !decreased && step_size > STAGE_FLOOR {
                step = step.map(|s| 0.5 * s);
                step_size *= 0.5;
                for j in 1..N - 1 {
                    points[j] = points[j] - step[j];
                }
                continue;
            }
            evaluated?;
            last_norm = norm;
            let system = StageSystem::<D, N, P>::new(&jet)?;
            let delta = system.solve(|j| -jet.grad[j]);
            if !delta.iter().all(State::is_finite) {
                return Err(ModelError::StageEquations);
            }
            for j in 1..N - 1 {
                points[j] += delta[j];
            }
            let size = relative_correction(&delta, &points);
            let stalled = size <= STAGE_FLOOR && size > 0.5 * previous;
            (previous, step, step_size) = (size, delta, size);
            if size <= STAGE_TOLERANCE || stalled {
                stages.store(self.scheme, &points);
                return Ok(condense(&jet, &delta, &system.response(&jet)));
            }
        }
        Err(ModelError::StageEquations)
    }

    /// `L_d(y0, y1)`.
    ///
    /// # Errors
    /// A model error at a quadrature point (e.g. a metric that is not positive definite), or
    /// interior stage equations without a solution.
    pub fn discrete_lagrangian(&self, y0: &State<D>, y1: &State<D>) -> Result<f64, ModelError> {
        if self.scheme.interior_points() > 0 {
            return Ok(self.step_jet(y0, y1)?.value);
        }
        let mut sum = 0.0;
        for (c, w, _, _, y, velocity) in self.quadrature(&[*y0, *y1]) {
            sum += w * self.model_at(c).lagrangian(&y, &velocity)?;
        }
        Ok(self.h * sum)
    }

    /// `(D1 L_d(y0, y1), D2 L_d(y0, y1))` (first derivatives only for the two-point schemes).
    ///
    /// # Errors
    /// As [`Self::discrete_lagrangian`].
    pub fn slot_derivatives(
        &self,
        y0: &State<D>,
        y1: &State<D>,
    ) -> Result<(State<D>, State<D>), ModelError> {
        self.slot_derivatives_from(y0, y1, &mut StageValues::new())
    }

    /// [`Self::slot_derivatives`] with the interior stages warm-started from (and updated in)
    /// `stages`.
    ///
    /// # Errors
    /// As [`Self::discrete_lagrangian`].
    pub fn slot_derivatives_from(
        &self,
        y0: &State<D>,
        y1: &State<D>,
        stages: &mut StageValues<D>,
    ) -> Result<(State<D>, State<D>), ModelError> {
        if self.scheme.interior_points() > 0 {
            let jet = self.step_jet_from(y0, y1, stages)?;
            return Ok((jet.d1, jet.d2));
        }
        self.two_point_rows(y0, y1)
    }

    /// The discrete Legendre transform `p⁻_0 = −D1 L_d(y0, y1)`.
    ///
    /// # Errors
    /// As [`Self::discrete_lagrangian`].
    pub fn legendre_minus(&self, y0: &State<D>, y1: &State<D>) -> Result<State<D>, ModelError> {
        Ok(-self.slot_derivatives(y0, y1)?.0)
    }

    /// The discrete Legendre transform `p⁺_1 = D2 L_d(y0, y1)`.
    ///
    /// # Errors
    /// As [`Self::discrete_lagrangian`].
    pub fn legendre_plus(&self, y0: &State<D>, y1: &State<D>) -> Result<State<D>, ModelError> {
        Ok(self.slot_derivatives(y0, y1)?.1)
    }

    /// `L_d`, `D1 L_d`, `D2 L_d` and the four Jacobian blocks `∂(D_a L_d)/∂y_b` of one step.
    ///
    /// The Jacobians of the Legendre transforms follow: `∂p⁻_0/∂y_b = −jac[0][b]`,
    /// `∂p⁺_1/∂y_b = jac[1][b]`.
    ///
    /// # Errors
    /// As [`Self::discrete_lagrangian`].
    pub fn step_jet(&self, y0: &State<D>, y1: &State<D>) -> Result<StepJet<D>, ModelError> {
        self.step_jet_from(y0, y1, &mut StageValues::new())
    }

    /// The interior stages of the step `(y0, y1)` at a stationary point of its stage
    /// equations, found by Newton from the chord (empty for the two-point schemes).
    ///
    /// # Errors
    /// As [`Self::discrete_lagrangian`].
    pub fn stationary_stages(
        &self,
        y0: &State<D>,
        y1: &State<D>,
    ) -> Result<StageValues<D>, ModelError> {
        let mut stages = StageValues::new();
        self.step_jet_from(y0, y1, &mut stages)?;
        Ok(stages)
    }

    /// [`Self::step_jet`] with the interior stages warm-started from (and updated in)
    /// `stages`: what a solver that keeps one [`StageValues`] per step calls.
    ///
    /// # Errors
    /// As [`Self::discrete_lagrangian`].
    pub fn step_jet_from(
        &self,
        y0: &State<D>,
        y1: &State<D>,
        stages: &mut StageValues<D>,
    ) -> Result<StepJet<D>, ModelError> {
        with_step_shape!(self.scheme, K => K::solved_jet(self, (y0, y1), stages))
    }

    /// One linearisation of a step with `N − 2` interior points at the current stage values,
    /// without iterating on the stage equations: the condensed jet into `jet` (its rows
    /// `g_a + H_ai Δ`, exact to first order in the stage residual), the [`StageUpdate`] that
    /// moves the stages with the ends into `update`, and the step's rows (with the floors of
    /// the stage rows when `floors`). A Newton iteration on the ends and the stages together
    /// (the full discretisation, the discrete flow) calls this once per iteration.
    pub(crate) fn linearise_interior<const N: usize, const P: usize>(
        &self,
        (y0, y1): (&State<D>, &State<D>),
        stages: &StageValues<D>,
        (jet, update): (&mut StepJet<D>, &mut StageUpdate<D>),
        floors: bool,
    ) -> Result<StepRows<D>, ModelError> {
        let points = stages.control_points::<N>(self.scheme, y0, y1);
        let mut action = ActionJet::zeros();
        self.action_jet::<N>(&points, &mut action)?;
        let system = StageSystem::<D, N, P>::new(&action)?;
        let delta = system.solve(|j| -action.grad[j]);
        if !delta.iter().all(State::is_finite) {
            return Err(ModelError::StageEquations);
        }
        update.response = system.response(&action);
        *jet = condense(&action, &delta, &update.response);
        update.delta[..N - 2].copy_from_slice(&delta[1..N - 1]);
        let mut moved = points;
        for j in 1..N - 1 {
            moved[j] += delta[j];
        }
        update.size = relative_correction(&delta, &moved);
        let mut rows = StepRows::ends(action.grad[0], action.grad[N - 1]);
        rows.interior[..N - 2].copy_from_slice(&action.grad[1..N - 1]);
        if floors {
            for j in 1..N - 1 {
                for (b, y) in points.iter().enumerate() {
                    rows.floors[j - 1] += action.hess[j][b].abs_mul_state(y);
                }
            }
        }
        Ok(rows)
    }

    /// The rows of a step with `N − 2` interior points at the current stage values, from
    /// first derivatives of `L` only (what a trial point of a Newton iteration needs).
    #[cfg_attr(not(feature = "alloc"), allow(dead_code))]
    pub(crate) fn interior_rows<const N: usize>(
        &self,
        (y0, y1): (&State<D>, &State<D>),
        stages: &StageValues<D>,
    ) -> Result<StepRows<D>, ModelError> {
        let points = stages.control_points::<N>(self.scheme, y0, y1);
        let mut grad = [State::zeros(); N];
        for (c, w, alpha, slope, y, velocity) in self.quadrature(&points) {
            let (_, ly, lw) = self.model_at(c).lagrangian_gradient(&y, &velocity)?;
            let hw = self.h * w;
            for a in 0..N {
                grad[a] += node_gradient((&ly, &lw), (hw, w), (alpha[a], slope[a]));
            }
        }
        let mut rows = StepRows::ends(grad[0], grad[N - 1]);
        rows.interior[..N - 2].copy_from_slice(&grad[1..N - 1]);
        Ok(rows)
    }

    /// `(D1 L_d, D2 L_d)` of a two-point step (the module formula with `α = (1 − c, c)`,
    /// `ℓ' = (−1, 1)`, written out: the residual is the hot path of every line search).
    #[inline]
    pub(crate) fn two_point_rows(
        &self,
        y0: &State<D>,
        y1: &State<D>,
    ) -> Result<(State<D>, State<D>), ModelError> {
        let (mut d1, mut d2) = (State::zeros(), State::zeros());
        let velocity = (1.0 / self.h) * (*y1 - *y0);
        for &(c, w) in self.scheme.nodes() {
            let y = (1.0 - c) * *y0 + c * *y1;
            let (_, ly, lw) = self.model_at(c).lagrangian_gradient(&y, &velocity)?;
            d1 += (self.h * w * (1.0 - c)) * ly + (-w) * lw;
            d2 += (self.h * w * c) * ly + w * lw;
        }
        Ok((d1, d2))
    }

    /// The inertia of the interior Hessian `H_ii = ∂²A/∂Y_i∂Y_j` of the step action at the
    /// stage values `stages` (empty for the two-point schemes): by Haynsworth's formula the
    /// inertia of the uncondensed Hessian is that of the condensed one plus these.
    /// `Ok(None)` when `H_ii` is singular to working precision.
    ///
    /// # Errors
    /// A model error at a quadrature point.
    #[cfg(feature = "alloc")]
    pub(crate) fn interior_inertia(
        &self,
        y0: &State<D>,
        y1: &State<D>,
        stages: &StageValues<D>,
    ) -> Result<Option<Inertia>, ModelError> {
        with_step_shape!(self.scheme, K => K::interior_inertia(self, (y0, y1), stages))
    }

    #[cfg(feature = "alloc")]
    pub(crate) fn interior_inertia_of<const N: usize>(
        &self,
        (y0, y1): (&State<D>, &State<D>),
        stages: &StageValues<D>,
    ) -> Result<Option<Inertia>, ModelError> {
        let points = stages.control_points::<N>(self.scheme, y0, y1);
        let mut jet = ActionJet::zeros();
        self.action_jet::<N>(&points, &mut jet)?;
        let n = (N - 2) * 2 * D;
        let mut h = alloc::vec![0.0; n * n];
        for a in 1..N - 1 {
            for b in 1..N - 1 {
                for (r, c, i, j) in Block::<D>::entries() {
                    let (row, col) = ((a - 1) * 2 * D + r * D + i, (b - 1) * 2 * D + c * D + j);
                    // Averaged with the transpose: exactly symmetric.
                    let v = 0.5 * jet.hess[a][b].0[r][c][(i, j)];
                    h[row * n + col] += v;
                    h[col * n + row] += v;
                }
            }
        }
        let tiny = 1e3 * f64::EPSILON * h.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        Ok(crate::inertia::eliminate(&mut h, n, n, tiny).ok())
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

    /// The discrete running cost of one step, `h Σ_i w_i [ℓ(q(c_i), q̇(c_i)) + ½ λ(c_i)ᵀ b(q(c_i))
    /// λ(c_i)]`, and the controls `u(c_i) = g⁻¹ρᵀλ` at its quadrature nodes, passed to
    /// `control(c_i, u)`;
    /// `stages` holds the step's interior points at their stationary values (as left by
    /// [`Self::step_jet_from`]).
    ///
    /// # Errors
    /// A model error at a quadrature point.
    pub fn step_cost_and_controls(
        &self,
        y0: &State<D>,
        y1: &State<D>,
        stages: &StageValues<D>,
        mut control: impl FnMut(f64, SVector<f64, M>),
    ) -> Result<f64, ModelError> {
        let points = stages.points(self.scheme, y0, y1);
        let mut cost = 0.0;
        for (c, w, _, _, y, velocity) in self.quadrature(&points) {
            let model = self.model_at(c);
            let jet = model.control_jet(&y.q, &y.lam)?;
            cost += self.h * w * (jet.cost + model.state_cost(&y.q, &velocity.q));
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

/// The LU factors of the interior Hessian `H_ii` of a step action (`N − 2` interior points,
/// `P = 2(N − 2)` parts of `D`).
struct StageSystem<const D: usize, const N: usize, const P: usize> {
    lu: Square<D, P>,
    pivots: [[usize; D]; P],
    /// The equilibration `R H_ii C` that was factorised (powers of two, flat by row and by
    /// column): the stage rows in `q` and in `λ` and the stage unknowns in `q` and in `λ` are
    /// in other units, whose ratio moves with `h` (`1/h` against `h b`), and the test for a
    /// singular pivot must not depend on them.
    row_weight: [[f64; D]; P],
    column_weight: [[f64; D]; P],
}

impl<const D: usize, const N: usize, const P: usize> StageSystem<D, N, P> {
    const ORDER: usize = (N - 2) * 2 * D;

    fn new(jet: &ActionJet<D, N>) -> Result<Self, ModelError> {
        let mut lu = Square::<D, P>::zeros();
        for a in 1..N - 1 {
            for b in 1..N - 1 {
                lu.set_block(a - 1, b - 1, &jet.hess[a][b]);
            }
        }
        let (n, stride) = (Self::ORDER, P * D);
        let (mut row_weight, mut column_weight) = ([[1.0; D]; P], [[1.0; D]; P]);
        let a = lu.as_mut_slice();
        let weights = (
            row_weight.as_flattened_mut(),
            column_weight.as_flattened_mut(),
        );
        crate::dense::equilibrate(a, stride, n, weights);
        let mut pivots = [[0usize; D]; P];
        factor_in_place(a, stride, n, pivots.as_flattened_mut())
            .map_err(|_| ModelError::StageEquations)?;
        Ok(Self {
            lu,
            pivots,
            row_weight,
            column_weight,
        })
    }

    /// The interior response `Z_j,b = (H_ii⁻¹ H_ib)_j` to the ends `b = 0, 1` (entry `j − 1`
    /// for interior point `j`), all `4d` columns in one substitution.
    fn response(&self, jet: &ActionJet<D, N>) -> StageResponse<D> {
        // Rows: interior j, part (q, λ), index; columns: end b, part, index.
        let mut x = [[[[0.0; D]; 4]; D]; P];
        for j in 1..N - 1 {
            for (b, end) in [0, N - 1].into_iter().enumerate() {
                let block = &jet.hess[j][end];
                for (r, row) in x[2 * (j - 1)..2 * j].iter_mut().enumerate() {
                    for (i, cells) in row.iter_mut().enumerate() {
                        for c in 0..2 {
                            for (m, cell) in cells[2 * b + c].iter_mut().enumerate() {
                                *cell = block.0[r][c][(i, m)];
                            }
                        }
                    }
                }
            }
        }
        let flat = x.as_flattened_mut().as_flattened_mut().as_flattened_mut();
        let weights = self.row_weight.as_flattened().iter();
        for (row, w) in flat.chunks_exact_mut(4 * D).zip(weights.clone()) {
            row.iter_mut().for_each(|x| *x *= w);
        }
        let factors = (Self::ORDER, self.pivots.as_flattened());
        substitute_columns(self.lu.as_slice(), P * D, factors, flat, 4 * D);
        let weights = self.column_weight.as_flattened().iter();
        for (row, c) in flat.chunks_exact_mut(4 * D).zip(weights) {
            row.iter_mut().for_each(|x| *x *= c);
        }
        core::array::from_fn(|k| {
            let mut z = [Block::zeros(); 2];
            if k < N - 2 {
                for (b, zb) in z.iter_mut().enumerate() {
                    for r in 0..2 {
                        for c in 0..2 {
                            zb.0[r][c] = Matrix::from_fn(|i, m| x[2 * k + r][i][2 * b + c][m]);
                        }
                    }
                }
            }
            z
        })
    }

    /// `H_ii⁻¹ r` for the interior entries `r(j)`, `j = 1 … N − 2` (the ends are zero).
    fn solve(&self, rhs: impl Fn(usize) -> State<D>) -> [State<D>; N] {
        let mut x = [[0.0; D]; P];
        let flat = x.as_flattened_mut();
        for j in 1..N - 1 {
            rhs(j).write_to(&mut flat[(j - 1) * 2 * D..j * 2 * D]);
        }
        for (x, w) in flat.iter_mut().zip(self.row_weight.as_flattened()) {
            *x *= w;
        }
        let pivots = self.pivots.as_flattened();
        substitute_in_place(self.lu.as_slice(), P * D, Self::ORDER, pivots, flat);
        for (x, c) in flat.iter_mut().zip(self.column_weight.as_flattened()) {
            *x *= c;
        }
        core::array::from_fn(|j| match j {
            j if j == 0 || j == N - 1 => State::zeros(),
            j => State::from_slice(&flat[(j - 1) * 2 * D..j * 2 * D]),
        })
    }
}

/// The condensed step jet from the action jet at the last linearisation, with
/// `Δ = −H_ii⁻¹ g_i` and the interior response `Z_j,b = (H_ii⁻¹ H_ib)_j` to a move of end `b`:
/// `D_a L_d = g_a + H_ai Δ`, `∂(D_a L_d)/∂y_b = H_ab − H_ai Z_ib`, `L_d = A + ½ g_i·Δ`.
fn condense<const D: usize, const N: usize>(
    jet: &ActionJet<D, N>,
    delta: &[State<D>; N],
    response: &StageResponse<D>,
) -> StepJet<D> {
    let ends = [0, N - 1];
    let mut out = StepJet::zeros();
    out.value = jet.value;
    for j in 1..N - 1 {
        out.value += 0.5 * jet.grad[j].dot(&delta[j]);
    }
    for (a, &ea) in ends.iter().enumerate() {
        let mut row = jet.grad[ea];
        for j in 1..N - 1 {
            row += jet.hess[ea][j].mul_state(&delta[j]);
        }
        if a == 0 {
            out.d1 = row;
        } else {
            out.d2 = row;
        }
        for (b, &eb) in ends.iter().enumerate() {
            let mut block = jet.hess[ea][eb];
            for j in 1..N - 1 {
                block += -jet.hess[ea][j].mul(&response[j - 1][b]);
            }
            out.jac[a][b] = block;
        }
    }
    out
}
