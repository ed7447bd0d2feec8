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
use crate::state::{Block, State};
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
    /// Converged when `|g| ≤ 8ε(1 + |p|)` for `g = p + D1 L_d`, or when a Newton correction no
    /// longer moves `y1` and every row of `g` is within 64 times its round-off floor
    /// `ε (Σ_j |∂g_i/∂y1_j||y1_j| + |p_i|)` — provided that floor is below `10⁻⁸(1 + |p|)`:
    /// a step so small that `y1 − y` cannot be resolved has no meaningful solution.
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
        let scale = 1.0 + p.amax();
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
            let stage_size = update.size;
            let stages_done = stage_size <= STAGE_FLOOR * (1.0 + y1.amax().max(y.amax()));
            if stages_done
                && (g.amax() <= 8.0 * f64::EPSILON * scale
                    || (stalled && at_round_off(&g, &jet.jac[0][1], &y1, p, scale)))
            {
                return Ok((y1, iterations, jet, stages));
            }
            if iterations >= self.options.max_iterations {
                return Err(SolveError::FlowStepFailed {
                    iteration: 0,
                    node: k,
                    residual: g.amax() / scale,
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
            stalled = delta.amax() <= 4.0 * f64::EPSILON * (1.0 + y1.amax());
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
        visit(0, &y, &p);
        for k in 0..steps {
            let s = self.step_as::<K>(k, &y, &p)?;
            (y, p) = (s.y, s.p);
            visit(k + 1, &y, &p);
        }
        Ok((y, p))
    }
}

/// Whether every row of the implicit residual `g` is within 64 times its round-off floor
/// (see [`Flow::implicit`]) and that floor is meaningful.
fn at_round_off<const D: usize>(
    g: &State<D>,
    jac: &Block<D>,
    y1: &State<D>,
    p: &State<D>,
    scale: f64,
) -> bool {
    let mut worst_floor = 0.0_f64;
    let part = |s: &State<D>, i: usize| if i < D { s.q[i] } else { s.lam[i - D] };
    for i in 0..2 * D {
        let mut floor = part(p, i).abs();
        for j in 0..2 * D {
            floor += (jac.get(i, j) * part(y1, j)).abs();
        }
        let floor = f64::EPSILON * floor;
        let gi = part(g, i);
        if gi.abs() > 64.0 * floor {
            return false;
        }
        worst_floor = worst_floor.max(floor);
    }
    worst_floor <= 1e-8 * scale
}
