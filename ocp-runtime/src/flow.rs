//! The variational integrator as a forward map: the discrete flow
//! `(y_k, p_k) ↦ (y_{k+1}, p_{k+1})` of a discrete Lagrangian (MATH.md §4, "Shooting").
//!
//! One step solves `p_k = −D1 L_d(y_k, y_{k+1})` for `y_{k+1}` by Newton's method from the
//! explicit predictor `y_k + h ẏ(y_k, p_k)` (the inverse Legendre map), then sets
//! `p_{k+1} = D2 L_d(y_k, y_{k+1})`, step `k` on `[t0 + k h, t0 + (k + 1) h]` (what a
//! time-dependent model sees; `t0 = 0` unless [`Flow::starting_at`] says). The Jacobian `D12 L_d ≈ −(Hessian of L in ẏ)/h` is
//! invertible for small `h` because the new Lagrangian is hyperregular. The map is symplectic:
//! its Jacobian `Φ` satisfies `Φᵀ 𝕁 Φ = 𝕁`.
//!
//! With `J = ∂D1/∂y1`, `A = ∂D1/∂y0`, `B = ∂D2/∂y0`, `C = ∂D2/∂y1` (implicit-function theorem):
//!
//! ```text
//! ∂y1/∂y0 = −J⁻¹A    ∂y1/∂p0 = −J⁻¹    ∂p1/∂y0 = B − C J⁻¹ A    ∂p1/∂p0 = −C J⁻¹
//! ```

use crate::dense::{BlockLu, Square};
use crate::discretisation::{Discretisation, STAGE_FLOOR, StageUpdate, StageValues, StepJet};
use crate::error::SolveError;
use crate::scheme::Scheme;
use crate::shape::{StepShape, with_step_shape};
use crate::state::{Block, State, Vector};
use crate::system::System;

/// The Jacobian `∂(y_{k+1}, p_{k+1})/∂(y_k, p_k)` of one step, `4d × 4d`, ordered
/// `(q, λ, p_q, p_λ)`.
pub type Sensitivity<const D: usize> = Square<D, 4>;

/// Settings of the implicit step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowOptions {
    /// Newton iterations allowed per step (default 25).
    pub max_iterations: usize,
}

impl Default for FlowOptions {
    fn default() -> Self {
        Self { max_iterations: 25 }
    }
}

/// The discrete flow of a model's new Lagrangian for one scheme and step `h`.
///
/// ```
/// use ocp::models::OrbitPolar;
/// use ocp::{Flow, Scheme, State, System, Vector};
///
/// // An uncontrolled circular orbit (λ = 0) for about 1.6 revolutions, order 4: r stays 1.
/// let model = OrbitPolar { mu: 1.0 };
/// let y0 = State::new(Vector::from([1.0, 0.0]), Vector::zeros());
/// let p0 = model.momenta(&y0, &State::new(Vector::from([0.0, 1.0]), Vector::zeros()));
/// let flow = Flow::new(&model, Scheme::Gauss2, 0.05);
/// let (y, p) = flow.integrate(y0, p0, 200, |_, _, _| {})?;
/// assert!((y.q[0] - 1.0).abs() < 1e-8, "r = {}", y.q[0]);
/// assert!((y.q[1] - 10.0).abs() < 1e-6, "φ = {}", y.q[1]);
/// # Ok::<(), ocp::SolveError>(())
/// ```
pub struct Flow<'a, S, const D: usize, const M: usize> {
    disc: Discretisation<'a, S, D, M>,
    options: FlowOptions,
}

impl<S, const D: usize, const M: usize> Clone for Flow<'_, S, D, M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<S, const D: usize, const M: usize> Copy for Flow<'_, S, D, M> {}

/// A step of the flow with everything a shooting driver needs.
#[derive(Clone, Copy, Debug)]
pub struct FlowStep<const D: usize> {
    /// `y_{k+1}`.
    pub y: State<D>,
    /// `p_{k+1}`.
    pub p: State<D>,
    /// Newton iterations of the implicit equation.
    pub iterations: usize,
    /// The step's interior stages (higher-order schemes): with `y_k` and `y_{k+1}` the
    /// complete step, for re-evaluating it with
    /// [`Discretisation::step_jet_from`](crate::Discretisation::step_jet_from).
    pub stages: StageValues<D>,
}

impl<'a, S: System<D, M>, const D: usize, const M: usize> Flow<'a, S, D, M> {
    /// The flow of `sys` with `scheme` and step `h` (a step that is not positive and finite
    /// makes every step an [`SolveError::InvalidProblem`]).
    pub fn new(sys: &'a S, scheme: Scheme, h: f64) -> Self {
        Self::of(Discretisation::new(sys, scheme, h))
    }

    /// The same flow with step `k` starting at `t0 + k h`.
    pub fn starting_at(self, t0: f64) -> Self {
        Self {
            disc: self.disc.starting_at(t0),
            ..self
        }
    }

    /// The flow of a discretisation (step `k` starts at its start time plus `k h`).
    pub fn of(disc: Discretisation<'a, S, D, M>) -> Self {
        Self {
            disc,
            options: FlowOptions::default(),
        }
    }

    /// The discretisation that defines the flow.
    pub fn discretisation(&self) -> &Discretisation<'a, S, D, M> {
        &self.disc
    }

    /// The model.
    pub fn model(&self) -> &'a S {
        self.disc.model()
    }

    /// With other step settings.
    pub fn with_options(mut self, options: FlowOptions) -> Self {
        self.options = options;
        self
    }

    /// The step `h`.
    pub fn step_size(&self) -> f64 {
        self.disc.step_size()
    }

    /// Solves `p = −D1 L_d(y, y1)` for `y1`; returns `y1`, the Newton iterations and the
    /// step jet at `(y, y1)`.
    ///
    /// Converged when `|g| ≤ 8ε |p|` for `g = p + D1 L_d`, part by part (`p_q` and `p_λ` are
    /// in other units), or when every row of `g` is within its round-off floor
    /// `ε (Σ_j |∂g_i/∂y1_j||y1_j| + |p_i|)` (64 times it once a Newton correction no longer
    /// moves `y1`) — provided
    /// that floor is below `10⁻⁸` of the momenta it balances: a step so small that `y1 − y`
    /// cannot be resolved has no meaningful solution.
    fn implicit<K: StepShape>(
        &self,
        k: usize,
        y: &State<D>,
        p: &State<D>,
    ) -> Result<(State<D>, usize, StepJet<D>, StageValues<D>), SolveError> {
        let disc = self.disc.at_step(k);
        let h = disc.step_size();
        if !(h > 0.0 && h.is_finite()) {
            return Err(SolveError::InvalidProblem {
                reason: "the flow step h must be positive and finite",
            });
        }
        let model = |source| SolveError::Model {
            iteration: 0,
            node: k,
            source,
        };
        if !(y.is_finite() && p.is_finite()) {
            return Err(SolveError::NonFiniteResidual {
                iteration: 0,
                node: k,
            });
        }
        // Explicit predictor.
        let mut y1 = *y + h * disc.model_at(0.0).velocities(y, p);
        let mut iterations = 0;
        let mut stalled = false;
        // The interior stages (higher-order schemes) are solved together with y1: one
        // linearisation per iteration, the stages moved with y1 by the condensed Newton step.
        let mut stages = StageValues::new();
        let (mut jet, mut update) = (StepJet::zeros(), StageUpdate::none());
        loop {
            let out = (&mut jet, &mut update);
            K::linearise(&disc, (y, &y1), &stages, out, false).map_err(model)?;
            let g = *p + jet.d1;
            if !g.is_finite() {
                return Err(SolveError::NonFiniteResidual {
                    iteration: iterations,
                    node: k,
                });
            }
            // Stages at their round-off floor too: the returned blocks are those of L_d.
            let stages_done = update.size <= STAGE_FLOOR;
            // Each row of g = p + D1 L_d against the size of its terms (p_q and p_λ are in
            // other units, and either can be zero).
            let floors = round_off_floors(&jet.jac[0][1], &y1, p);
            let residual = part_relative(&g, &floors);
            // Converged at `8ε` of the momenta, part by part; or at the round-off floor of
            // every row (64 times it once Newton no longer moves y1), if that is meaningful.
            let tight = part_relative(&g, &(8.0 * f64::EPSILON * part_sizes(p))) <= 1.0;
            let at_floor = residual <= 1.0 || (stalled && residual <= 64.0);
            if stages_done && (tight || (at_floor && meaningful(&floors, p))) {
                return Ok((y1, iterations, jet, stages));
            }
            if iterations >= self.options.max_iterations {
                return Err(SolveError::FlowStepFailed {
                    iteration: 0,
                    node: k,
                    residual,
                });
            }
            let lu = BlockLu::new(&jet.jac[0][1]).map_err(|_| SolveError::SingularJacobian {
                iteration: 0,
                node: k,
            })?;
            let delta = lu.solve(&g);
            y1 = y1 - delta;
            if K::INTERIOR > 0 {
                stages.apply(disc.scheme(), (&update, 1.0), (&State::zeros(), &(-delta)));
            }
            iterations += 1;
            stalled = part_relative(&delta, &(4.0 * f64::EPSILON * part_sizes(&y1))) <= 1.0;
        }
    }

    /// The implicit step with the LU factors of `J = ∂D1/∂y1` at its solution (what the
    /// sensitivities need).
    fn linearised<K: StepShape>(
        &self,
        k: usize,
        y: &State<D>,
        p: &State<D>,
    ) -> Result<(State<D>, usize, StepJet<D>, BlockLu<D>, StageValues<D>), SolveError> {
        let (y1, iterations, jet, stages) = self.implicit::<K>(k, y, p)?;
        let lu = BlockLu::new(&jet.jac[0][1]).map_err(|_| SolveError::SingularJacobian {
            iteration: 0,
            node: k,
        })?;
        Ok((y1, iterations, jet, lu, stages))
    }

    /// One step `(y_k, p_k) ↦ (y_{k+1}, p_{k+1})`, the step `[t0 + k h, t0 + (k + 1) h]`
    /// (for an autonomous model `k` only labels errors).
    pub fn step(&self, k: usize, y: &State<D>, p: &State<D>) -> Result<FlowStep<D>, SolveError> {
        with_step_shape!(self.disc.scheme(), K => self.step_as::<K>(k, y, p))
    }

    /// [`Self::step`] for the step shape `K` of the scheme (what a solver that dispatched on
    /// the scheme once calls).
    pub(crate) fn step_as<K: StepShape>(
        &self,
        k: usize,
        y: &State<D>,
        p: &State<D>,
    ) -> Result<FlowStep<D>, SolveError> {
        let (y1, iterations, jet, stages) = self.implicit::<K>(k, y, p)?;
        Ok(FlowStep {
            y: y1,
            p: jet.d2,
            iterations,
            stages,
        })
    }

    /// One step, chaining a sensitivity through it: the first `cols` columns of `sens`
    /// (`∂(y_k, p_k)/∂(parameters)`) become `Φ sens`, without forming `Φ`: with
    /// `sens = [S_y; S_p]`, `S_y ← −J⁻¹(A S_y + S_p)` and `S_p ← B S_y_old + C S_y_new`.
    ///
    /// # Errors
    /// As [`Self::step`], and a singular `J = ∂D1/∂y1`.
    pub fn step_chained(
        &self,
        k: usize,
        ends: (&State<D>, &State<D>),
        sens: &mut Sensitivity<D>,
        cols: usize,
    ) -> Result<FlowStep<D>, SolveError> {
        with_step_shape!(self.disc.scheme(), K => self.step_chained_as::<K>(k, ends, sens, cols))
    }

    /// [`Self::step_chained`] for the step shape `K` of the scheme.
    pub(crate) fn step_chained_as<K: StepShape>(
        &self,
        k: usize,
        (y, p): (&State<D>, &State<D>),
        sens: &mut Sensitivity<D>,
        cols: usize,
    ) -> Result<FlowStep<D>, SolveError> {
        let (y1, iterations, jet, lu, stages) = self.linearised::<K>(k, y, p)?;
        let (a, b, c) = (&jet.jac[0][0], &jet.jac[1][0], &jet.jac[1][1]);
        let column = |sens: &Sensitivity<D>, col: usize, offset: usize| {
            State::new(
                crate::state::Vector::from_fn(|i, _| sens.get(offset + i, col)),
                crate::state::Vector::from_fn(|i, _| sens.get(offset + D + i, col)),
            )
        };
        for col in 0..cols.min(4 * D) {
            let (sy, sp) = (column(sens, col, 0), column(sens, col, 2 * D));
            let ny = -lu.solve(&(a.mul_state(&sy) + sp));
            let np = b.mul_state(&sy) + c.mul_state(&ny);
            for i in 0..D {
                sens.set(i, col, ny.q[i]);
                sens.set(D + i, col, ny.lam[i]);
                sens.set(2 * D + i, col, np.q[i]);
                sens.set(3 * D + i, col, np.lam[i]);
            }
        }
        Ok(FlowStep {
            y: y1,
            p: jet.d2,
            iterations,
            stages,
        })
    }

    /// One step with its sensitivity `Φ = ∂(y_{k+1}, p_{k+1})/∂(y_k, p_k)`.
    pub fn step_with_sensitivity(
        &self,
        k: usize,
        y: &State<D>,
        p: &State<D>,
    ) -> Result<(FlowStep<D>, Sensitivity<D>), SolveError> {
        let (y1, iterations, jet, lu, stages) =
            with_step_shape!(self.disc.scheme(), K => self.linearised::<K>(k, y, p))?;
        let (a, b, c) = (&jet.jac[0][0], &jet.jac[1][0], &jet.jac[1][1]);
        let jinv_a = lu.solve_block(a);
        let mut id = Block::<D>::zeros();
        for r in 0..2 {
            id.0[r][r] = crate::state::Matrix::identity();
        }
        let jinv = lu.solve_block(&id);
        let mut phi = Sensitivity::<D>::zeros();
        phi.set_block(0, 0, &(-jinv_a));
        phi.set_block(0, 1, &(-jinv));
        phi.set_block(1, 0, &(*b + -c.mul(&jinv_a)));
        phi.set_block(1, 1, &(-c.mul(&jinv)));
        Ok((
            FlowStep {
                y: y1,
                p: jet.d2,
                iterations,
                stages,
            },
            phi,
        ))
    }

    /// Integrates `steps` steps from `(y, p)`, calling `visit(k, y_k, p_k)` at every node
    /// `k = 0 … steps`; returns the end point. Allocates nothing.
    ///
    /// # Errors
    /// [`SolveError::InvalidProblem`] for a start that is not finite, and the error of the
    /// first step that fails.
    pub fn integrate(
        &self,
        y: State<D>,
        p: State<D>,
        steps: usize,
        visit: impl FnMut(usize, &State<D>, &State<D>),
    ) -> Result<(State<D>, State<D>), SolveError> {
        with_step_shape!(self.disc.scheme(), K => self.integrate_as::<K>((y, p), steps, visit))
    }

    fn integrate_as<K: StepShape>(
        &self,
        (mut y, mut p): (State<D>, State<D>),
        steps: usize,
        mut visit: impl FnMut(usize, &State<D>, &State<D>),
    ) -> Result<(State<D>, State<D>), SolveError> {
        // Checked here, not left to the first step: with no step to take, a NaN start would
        // come back as an end point.
        if !(y.is_finite() && p.is_finite()) {
            return Err(SolveError::InvalidProblem {
                reason: "the flow starts from a state or momentum that is not finite",
            });
        }
        visit(0, &y, &p);
        for k in 0..steps {
            let s = self.step_as::<K>(k, &y, &p)?;
            (y, p) = (s.y, s.p);
            visit(k + 1, &y, &p);
        }
        Ok((y, p))
    }
}

/// The round-off floor `ε (|p_i| + Σ_j |∂g_i/∂y1_j||y1_j|)` of every row of the implicit
/// residual `g = p + D1 L_d(y, y1)` (see [`Flow::implicit`]).
fn round_off_floors<const D: usize>(jac: &Block<D>, y1: &State<D>, p: &State<D>) -> State<D> {
    let y1 = y1.abs();
    let mut floors = p.abs();
    for i in 0..2 * D {
        let row =
            (0..2 * D).map(|j| jac.get(i, j).abs() * if j < D { y1.q[j] } else { y1.lam[j - D] });
        let sum: f64 = row.sum();
        if i < D {
            floors.q[i] += sum;
        } else {
            floors.lam[i - D] += sum;
        }
    }
    f64::EPSILON * floors
}

/// `max_i |p_{q,i}|` in every `q` entry and `max_i |p_{λ,i}|` in every `λ` entry: the size
/// of each part of the momenta (the parts are in other units).
fn part_sizes<const D: usize>(p: &State<D>) -> State<D> {
    State::new(Vector::repeat(p.q.amax()), Vector::repeat(p.lam.amax()))
}

/// Whether the floors of an implicit step leave its solution meaningful: at most `10⁻⁸`
/// of the momenta `p` it balances, part by part (a step so small that `y1 − y`
/// cannot be resolved has none).
fn meaningful<const D: usize>(floors: &State<D>, p: &State<D>) -> bool {
    let sizes = part_sizes(p);
    // A part of p that is zero (a start at rest, λ = 0) asks D1 L_d to cancel: its floor
    // measures the cancellation, not the resolution of the step.
    let part = |floor: f64, size: f64| size == 0.0 || floor <= 1e-8 * size;
    part(floors.q.amax(), sizes.q[0]) && part(floors.lam.amax(), sizes.lam[0])
}

/// `max_i |a_i| / s_i` over the entries of `a` and the scales `s` (a zero entry counts 0;
/// against a zero scale, the smallest normal number).
fn part_relative<const D: usize>(a: &State<D>, s: &State<D>) -> f64 {
    let ratio = |a: f64, s: f64| {
        if a == 0.0 {
            0.0
        } else {
            a.abs() / s.max(f64::MIN_POSITIVE)
        }
    };
    let q = a.q.iter().zip(s.q.iter()).map(|(a, s)| ratio(*a, *s));
    let lam = a.lam.iter().zip(s.lam.iter()).map(|(a, s)| ratio(*a, *s));
    q.chain(lam).fold(0.0, f64::max)
}
