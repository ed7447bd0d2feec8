//! The physical scales of an iterate, which make the convergence test relative: the same
//! problem written in other units (`t → αt`, `q_i → β_i q_i`, the cost in other units) takes
//! the same Newton iterations and stops at the same relative accuracy.
//!
//! Every row of the discrete equations is a difference of two quantities of one kind, and is
//! measured against the largest quantity of that kind and component over the whole iterate:
//!
//! | row                                            | unit of           | scale                |
//! |------------------------------------------------|-------------------|----------------------|
//! | `p_{λ,0} + v0`, DEL and stage rows in `λ`, `q̇_N − v_T` | velocity `q̇_i`   | `V_i = max |q̇_i|`     |
//! | DEL and stage rows in `q`, free `q_N`          | momentum `p_{q,i}` | `P_i = max |p_{q,i}|` |
//! | `q_0 − q0`, `q_N − q_T`                          | position          | `T V_i`              |
//! | free `q̇_N`: `λ_N + ∂φ/∂q̇`                        | adjoint `λ_i`      | `Λ_i = max |λ_i|`     |
//! | `ψ_j = 0`                                      | `ψ_j`              | `Σ_i |∂ψ_j/∂q_i| T V_i + |∂ψ_j/∂q̇_i| V_i` |
//!
//! (`q̇ = −p_λ`: the discrete momentum conjugate to `λ` is the velocity.) The maxima run over
//! the nodes, the boundary velocities `v0`, `v_T` and the mean velocity `|q_T − q0| / T` of a
//! fixed displacement, and nothing else: an offset of a coordinate
//! changes no scale. The unknowns are measured the same way: `q_{k,i}` against `T V_i`,
//! `λ_{k,i}` against `Λ_i`, the multipliers against their largest magnitude.
//!
//! The scales are completed ([`Scales::complete`]) from the whole system. Since `λ_i q_i`
//! and `T p_{q,i} q_i` have one unit for every `i` (`p_q ≈ −λ̇`), `A = max_j max(Λ_j, T P_j)
//! T V_j` over the moving components is one scale of the system; at the start `λ = 0` and
//! `A` is what the control must do, change the velocity of an actuated component by `V_j`
//! over `T` through the coupling `b = ρ g⁻¹ ρᵀ` (`Λ_j = V_j / (T b_jj(q0))`). A component
//! at rest (its velocity at the resolution of the node differences, `16 ε max |q_i| / h`,
//! zero included) moves by what the control moves it with that action, `V_i = √(A b_ii)`,
//! or, unactuated, by its own size `max |q_i|` over `T`. No adjoint scale is below
//! `A / (T V_i)` nor a momentum scale below `A / (T² V_i)`: a quantity that vanishes on the
//! solution (the momentum of a free final coordinate) is measured by what its error does to
//! the system, not by its own round-off. A multiplier scale is `A` where no multiplier is
//! known. The same scales weigh the rows and unknowns of
//! the Newton matrix before its factorisation (see [`crate::kkt::BandLu`]), so that its pivot
//! test is invariant too.

use crate::boundary::{Final, FinalRows, Initial};
use crate::state::{State, Vector};

/// A velocity below `RESOLVED ε |q_i| / h` is round-off of the node differences.
const RESOLVED: f64 = 16.0;

/// The per-component scales of an iterate (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Scales<const D: usize> {
    /// The horizon `T`.
    pub horizon: f64,
    /// `V_i = max |q̇_i|`.
    pub velocity: Vector<D>,
    /// `P_i = max |p_{q,i}|`.
    pub momentum: Vector<D>,
    /// `Λ_i = max |λ_i|`.
    pub adjoint: Vector<D>,
    /// `max |ν_j|`.
    pub multiplier: f64,
    /// `max |q_i|` (the completion of a component at rest only).
    offset: Vector<D>,
}

impl<const D: usize> Scales<D> {
    /// No quantity seen yet, on a horizon `T`.
    pub fn new(horizon: f64) -> Self {
        Self {
            horizon,
            velocity: Vector::zeros(),
            momentum: Vector::zeros(),
            adjoint: Vector::zeros(),
            multiplier: 0.0,
            offset: Vector::zeros(),
        }
    }

    /// Takes in a node `y = (q, λ)` with its discrete momenta `p = (p_q, p_λ = −q̇)`.
    #[inline]
    pub fn observe(&mut self, y: &State<D>, p: &State<D>) {
        for i in 0..D {
            self.velocity[i] = self.velocity[i].max(p.lam[i].abs());
            self.momentum[i] = self.momentum[i].max(p.q[i].abs());
            self.adjoint[i] = self.adjoint[i].max(y.lam[i].abs());
            self.offset[i] = self.offset[i].max(y.q[i].abs());
        }
    }

    /// Takes in a velocity given by the problem (`v0`, a fixed `v_T`).
    pub fn observe_velocity(&mut self, i: usize, v: f64) {
        if v.is_finite() {
            self.velocity[i] = self.velocity[i].max(v.abs());
        }
    }

    /// Takes in a displacement given by the problem (a fixed `q_T,i − q0_i`): the mean
    /// velocity `|d| / T` it needs.
    pub fn observe_displacement(&mut self, i: usize, d: f64) {
        self.observe_velocity(i, d / self.horizon);
    }

    /// Takes in the ends the problem gives: `v0`, and the fixed components of `q_T` (as a
    /// displacement from `q0`) and `q̇_T`.
    pub fn observe_ends(&mut self, initial: &Initial<D>, fin: &Final<D>) {
        let fixed = fin.conditions();
        for i in 0..D {
            self.observe_velocity(i, initial.v0[i]);
            if let Some((q, v)) = fixed {
                if let Some(target) = q[i].value() {
                    self.observe_displacement(i, target - initial.q0[i]);
                }
                self.observe_velocity(i, v[i].value().unwrap_or(0.0));
            }
        }
    }

    /// Takes in the terminal multipliers.
    pub fn observe_multipliers(&mut self, nu: &[f64]) {
        self.multiplier = nu.iter().fold(self.multiplier, |m, v| m.max(v.abs()));
    }

    /// Completes the scales as the module documentation says; `coupling` is the diagonal of
    /// `b(q0)` (zeros if unknown), `steps` the number of steps of the grid.
    pub fn complete(&mut self, coupling: &Vector<D>, steps: usize) {
        let horizon = self.horizon;
        let actuated = |i: usize| coupling[i] > 0.0 && coupling[i].is_finite();
        let moving = self.moving(steps);
        let mut action = self.action(&moving, |i| moving[i] && actuated(i), coupling);
        for i in (0..D).filter(|&i| !moving[i]) {
            // At rest: what the control moves it by with the system's action, or the size
            // of the coordinate over the horizon, if it has one.
            let q = self.offset[i];
            self.velocity[i] = if action > 0.0 && actuated(i) {
                libm::sqrt(action * coupling[i])
            } else if q > 0.0 {
                q / horizon
            } else {
                1.0
            };
        }
        if action == 0.0 {
            // Nothing moves: the known adjoints and momenta at the completed positions.
            action = self.action(&[true; D], |_| false, coupling);
        }
        if !(action > 0.0 && action.is_finite()) {
            action = 1.0;
        }
        // A floor, not only a completion: an adjoint or a momentum that vanishes on the
        // solution (the momentum of a free final coordinate, the adjoint of a component the
        // control does not reach) is observed at its round-off, and measured against that it
        // would never converge; against the system's action it is measured by what its error
        // does to the action.
        for i in 0..D {
            let x = self.position(i);
            self.adjoint[i] = self.adjoint[i].max(action / x);
            self.momentum[i] = self.momentum[i].max(action / (horizon * x));
        }
        if self.multiplier == 0.0 {
            self.multiplier = action;
        }
    }

    /// Which components move: a velocity from node differences is resolved only to
    /// `ε |q_i| / h`, and below a few times that (zero included) the component is at rest.
    fn moving(&self, steps: usize) -> [bool; D] {
        let resolution = RESOLVED * f64::EPSILON * steps.max(1) as f64 / self.horizon;
        core::array::from_fn(|i| {
            let v = self.velocity[i];
            v > 0.0 && v > resolution * self.offset[i]
        })
    }

    /// The action scale `max_i max(Λ_i, T P_i) T V_i` over the components `counted`, or,
    /// where that is zero, what the components `needing` need: `V_i T V_i / (T b_ii)`.
    fn action(
        &self,
        counted: &[bool; D],
        needing: impl Fn(usize) -> bool,
        coupling: &Vector<D>,
    ) -> f64 {
        let horizon = self.horizon;
        let known = (0..D).filter(|&i| counted[i]);
        let known =
            known.map(|i| self.adjoint[i].max(horizon * self.momentum[i]) * self.position(i));
        let action = known.fold(0.0_f64, f64::max);
        if action > 0.0 {
            return action;
        }
        let needed = (0..D).filter(|&i| needing(i));
        let needed = needed.map(|i| self.velocity[i] * self.position(i) / (horizon * coupling[i]));
        needed.fold(0.0_f64, f64::max)
    }

    /// The position scale `T V_i` of component `i`.
    #[inline]
    pub fn position(&self, i: usize) -> f64 {
        self.horizon * self.velocity[i]
    }

    #[cfg_attr(not(feature = "alloc"), allow(dead_code))]
    /// The scales of the rows of a node `(q part, λ part)` of the DEL equations (and of the
    /// interior stage equations): momenta `P` and velocities `V`.
    #[inline]
    pub fn del_rows(&self) -> State<D> {
        State::new(self.momentum, self.velocity)
    }

    #[cfg_attr(not(feature = "alloc"), allow(dead_code))]
    /// The scales of the `2d + k` final rows `rows` (their Jacobian gives the `ψ` rows their
    /// gradients) into `out`: a fixed `q_T` a position, a free one a momentum; a fixed `q̇_T`
    /// a velocity, a free one an adjoint; `ψ_j` against `Σ_i |∂ψ_j/∂q_i| T V_i + |∂ψ_j/∂q̇_i| V_i`
    /// (1 where `ψ_j` has no gradient yet).
    pub fn final_rows(&self, fin: &Final<D>, rows: &FinalRows<D>, out: &mut [f64]) {
        let (q_free, v_free) = fin.free_components();
        for i in 0..D {
            out[i] = if q_free[i] {
                self.momentum[i]
            } else {
                self.position(i)
            };
            out[D + i] = if v_free[i] {
                self.adjoint[i]
            } else {
                self.velocity[i]
            };
        }
        for j in 0..rows.multipliers {
            // Columns q and p_λ = −q̇ of the end point.
            let gradient = |i: usize, c: usize| rows.d_end.get(2 * D + j, c + i).abs();
            let scale: f64 = (0..D)
                .map(|i| gradient(i, 0) * self.position(i) + gradient(i, 3 * D) * self.velocity[i])
                .sum();
            out[2 * D + j] = if scale > 0.0 { scale } else { 1.0 };
        }
    }

    /// The scales of a phase `(q, λ, p_q, p_λ)`, flat: `T V`, `Λ`, `P`, `V`.
    #[cfg_attr(not(feature = "alloc"), allow(dead_code))]
    pub fn phase(&self, out: &mut [f64]) {
        for i in 0..D {
            out[i] = self.position(i);
            out[D + i] = self.adjoint[i];
            out[2 * D + i] = self.momentum[i];
            out[3 * D + i] = self.velocity[i];
        }
    }

    /// The scales of the unknowns of a node `(q, λ)`: `T V` and `Λ`.
    #[cfg_attr(not(feature = "alloc"), allow(dead_code))]
    #[inline]
    pub fn node_unknowns(&self) -> State<D> {
        State::new(self.velocity * self.horizon, self.adjoint)
    }
}

/// The weight of a row of scale `s` in a Newton matrix: `1/s` rounded down to a power of two
/// (which scales without rounding). The one rule of every driver's equilibration.
#[inline]
pub(crate) fn row_weight(s: f64) -> f64 {
    crate::dense::power_of_two(1.0 / s)
}

/// The weight of the column of an unknown of scale `x`: `x` rounded down to a power of two.
#[inline]
pub(crate) fn column_weight(x: f64) -> f64 {
    crate::dense::power_of_two(x)
}

/// `r / s`: the residual `r` relative to its scale `s ≥ 0`; a row without a scale (`s = 0`, a
/// terminal constraint with no gradient) is measured in units of the smallest normal number,
/// so that only a zero meets a relative tolerance there (the round-off test of the engine can
/// still end the solve).
#[inline]
pub(crate) fn relative(r: f64, s: f64) -> f64 {
    r.abs() / s.max(f64::MIN_POSITIVE)
}

/// `(‖F/s‖₂, ‖F/s‖∞)`: the residual rows `residual` relative to their scales `row_scale`.
pub(crate) fn relative_norms(residual: &[f64], row_scale: &[f64]) -> (f64, f64) {
    let (mut sum, mut max) = (0.0, 0.0_f64);
    for (r, s) in residual.iter().zip(row_scale) {
        let r = relative(*r, *s);
        (sum, max) = (sum + r * r, max.max(r));
    }
    (libm::sqrt(sum), max)
}
