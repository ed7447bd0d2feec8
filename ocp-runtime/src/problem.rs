//! The optimal control problem as a definition: a model, a horizon, a grid, a scheme and the
//! boundary conditions. How it is solved (guess, options, observer, driver) is a [`Solver`].

use crate::boundary::{Final, Initial};
use crate::controls::Controls;
use crate::discretisation::Discretisation;
use crate::error::SolveError;
use crate::scheme::Scheme;
#[cfg(feature = "alloc")]
use crate::solution::Solution;
use crate::solve::Solver;
use crate::system::System;

/// The most steps a grid may have: 2²⁴ (about 16.8 million; a full discretisation of the
/// smallest models needs some 2 kB a step). More is an invalid problem, reported before
/// anything is allocated.
pub const MAX_STEPS: usize = 1 << 24;

/// An optimal control problem for the model `S`.
///
/// ```text
/// minimise φ(q(T), q̇(T)) + ∫₀ᵀ [ℓ(t, q, q̇) + ½ uᵀ g(q) u] dt   s.t.   q̈ = f(q, q̇) + ρ(q) u,
///          u(t) ∈ U, q(0) = q0, q̇(0) = v0, final conditions at T
/// ```
///
/// A `Problem` is a plain description (`Copy`, and `Send` when the model is `Sync`); the
/// solve methods take it by reference, so one problem can be solved by several drivers and
/// on several threads.
pub struct Problem<'a, S, const D: usize, const M: usize> {
    pub(crate) model: &'a S,
    pub(crate) horizon: f64,
    pub(crate) steps: usize,
    pub(crate) scheme: Scheme,
    pub(crate) initial: Initial<D>,
    /// Whether [`Problem::initial`] was called (solving without an initial state is an error,
    /// not a silent `q(0) = q̇(0) = 0`).
    initial_given: bool,
    pub(crate) fin: Final<D>,
    /// The problem's own bounds on the controls (within the model's).
    controls: Controls<M>,
    /// A free final time (the horizon is then its first guess).
    pub(crate) free_time: Option<FreeTime>,
    /// The node times of a non-uniform grid (`None`: `t_k = (k/N) T`).
    pub(crate) nodes: Option<&'a [f64]>,
}

/// A free final time: the cost gains `weight · T` and `T` is an unknown in `[min, max]`
/// (MATH.md §14); [`Problem::free_final_time`] makes one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreeTime {
    /// The weight `w > 0` of the time in the cost (`w = 1` and a small control cost on a box
    /// of controls is minimum time).
    pub weight: f64,
    /// The smallest admissible `T` (`> 0` is kept whatever it says).
    pub min: f64,
    /// The largest admissible `T`.
    pub max: f64,
}

impl<S, const D: usize, const M: usize> Clone for Problem<'_, S, D, M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<S, const D: usize, const M: usize> Copy for Problem<'_, S, D, M> {}

impl<'a, S: System<D, M>, const D: usize, const M: usize> Problem<'a, S, D, M> {
    /// A problem on `[0, horizon]` with `steps` grid intervals (`T > 0`, `N ≥ 2`; checked at
    /// solve time). Defaults: midpoint scheme, final state free. The initial state has no
    /// default: set it with [`Problem::initial`] (a solve without it is an
    /// [`SolveError::InvalidProblem`]).
    pub fn new(model: &'a S, horizon: f64, steps: usize) -> Self {
        Self {
            model,
            horizon,
            steps,
            scheme: Scheme::Midpoint,
            initial: Initial::new([0.0; D], [0.0; D]),
            initial_given: false,
            fin: Final::free(),
            controls: Controls::Unbounded,
            free_time: None,
            nodes: None,
        }
    }

    /// The discrete Lagrangian.
    pub fn scheme(mut self, scheme: Scheme) -> Self {
        self.scheme = scheme;
        self
    }

    /// The initial state `q(0)`, `q̇(0)`.
    pub fn initial(mut self, q0: [f64; D], v0: [f64; D]) -> Self {
        self.initial = Initial::new(q0, v0);
        self.initial_given = true;
        self
    }

    /// The final conditions.
    pub fn final_conditions(mut self, fin: Final<D>) -> Self {
        self.fin = fin;
        self
    }

    /// Bounds the controls component by component, `lower_i ≤ u_i ≤ upper_i` (within the
    /// model's own bounds, if it has any; ±∞ leaves a side open). The model's metric must be
    /// diagonal. A sweep over the bounds solves one model type: nothing is recompiled.
    ///
    /// ```
    /// use ocp::models::DoubleIntegrator;
    /// use ocp::{Final, Problem};
    ///
    /// // Rest to rest over a unit distance in T = 2.5 with |u| ≤ 1: the unbounded optimum
    /// // u = 6/T² − 12t/T³ starts at 0.96, so the bound is inactive: J = 6/T³.
    /// let model = DoubleIntegrator { weight: 0.0, q_target: [0.0], v_target: [0.0] };
    /// let sol = Problem::new(&model, 2.5, 200)
    ///     .initial([0.0], [0.0])
    ///     .final_conditions(Final::fixed([1.0], [0.0]))
    ///     .control_bounds([-1.0], [1.0])
    ///     .solve()?;
    /// assert!((sol.cost() - 6.0 / 2.5f64.powi(3)).abs() < 1e-4);
    /// # Ok::<(), ocp::SolveError>(())
    /// ```
    pub fn control_bounds(mut self, lower: [f64; M], upper: [f64; M]) -> Self {
        self.controls = Controls::Box { lower, upper };
        self
    }

    /// Bounds the magnitude of the control, `|u| ≤ radius` (a thrust bound; within the model's
    /// own bound, if it has one). The model's metric must be `γI`.
    pub fn control_norm_bound(mut self, radius: f64) -> Self {
        self.controls = Controls::Ball { radius };
        self
    }

    /// Bounds the controls by any admissible set ([`Controls`]; within the model's own set):
    /// [`Self::control_bounds`] and [`Self::control_norm_bound`] are its common cases, and
    /// [`Controls::BarrierBox`] the box reached through a barrier.
    pub fn controls(mut self, controls: Controls<M>) -> Self {
        self.controls = controls;
        self
    }

    /// Leaves the final time free: the cost gains `weight · T` and `T` is found with the
    /// trajectory, from the problem's horizon as the first guess (MATH.md §14: the `T` whose
    /// mean discrete energy `−∂L_d/∂h` is `weight`). Solved by [`Solver::solve`] on the full
    /// discretisation, for autonomous models.
    ///
    /// ```
    /// use ocp::models::DoubleIntegrator;
    /// use ocp::{Final, Problem};
    ///
    /// // Rest to rest over a unit distance, J = ∫ ½u² + T: T* = 18^¼.
    /// let model = DoubleIntegrator { weight: 0.0, q_target: [0.0], v_target: [0.0] };
    /// let sol = Problem::new(&model, 1.0, 200)
    ///     .initial([0.0], [0.0])
    ///     .final_conditions(Final::fixed([1.0], [0.0]))
    ///     .free_final_time(1.0)
    ///     .solve()?;
    /// assert!((sol.horizon - 18f64.powf(0.25)).abs() < 1e-4);
    /// # Ok::<(), ocp::SolveError>(())
    /// ```
    pub fn free_final_time(mut self, weight: f64) -> Self {
        self.free_time = Some(FreeTime {
            weight,
            min: 0.0,
            max: f64::INFINITY,
        });
        self
    }

    /// Bounds of a free final time, `min ≤ T ≤ max` (after [`Self::free_final_time`]).
    pub fn final_time_bounds(mut self, min: f64, max: f64) -> Self {
        if let Some(free) = &mut self.free_time {
            (free.min, free.max) = (min, max);
        }
        self
    }

    /// The free final time, if the problem has one.
    pub fn free_time(&self) -> Option<&FreeTime> {
        self.free_time.as_ref()
    }

    /// The same problem with its horizon fixed (the stages of a free final time).
    #[cfg(feature = "alloc")]
    pub(crate) fn with_fixed_horizon(mut self) -> Self {
        self.free_time = None;
        self
    }

    /// The same problem on the horizon `horizon` (a stage of a free final time).
    #[cfg(feature = "alloc")]
    pub(crate) fn with_horizon(mut self, horizon: f64) -> Self {
        self.horizon = horizon;
        self
    }

    /// The admissible controls: the model's, within the problem's bounds.
    pub fn admissible_controls(&self) -> Controls<M> {
        let model = self.model.admissible_controls();
        model.intersect(&self.controls).unwrap_or(self.controls)
    }

    /// The model.
    pub fn model(&self) -> &'a S {
        self.model
    }

    /// The horizon `T`.
    pub fn horizon(&self) -> f64 {
        self.horizon
    }

    /// Number of grid intervals `N`.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The step `h = T/N` (the mean step on a grid of given nodes).
    pub fn step(&self) -> f64 {
        self.horizon / self.steps as f64
    }

    /// The time `t_k` of node `k`: `(k/N) T` (`t_N = T` exactly; `k h` can round past it), or
    /// the given node on a grid of [`Problem::node_times`].
    pub fn node_time(&self, k: usize) -> f64 {
        match self.nodes {
            Some(nodes) => nodes.get(k).copied().unwrap_or(f64::NAN),
            None => self.horizon * (k as f64 / self.steps as f64),
        }
    }

    /// The same problem on the grid with node times `nodes = [t_0, …, t_N]`: `t_0 = 0`,
    /// increasing, `t_N` the horizon; `N` and `T` are taken from it. Steps of their own
    /// length put nodes where the solution needs them, e.g. at the switching times of a
    /// bounded control ([`crate::Solution::switching_times`], [`crate::grid_through`]).
    /// Solved on the full discretisation (shooting and a free final time need a uniform
    /// grid).
    ///
    /// ```
    /// use ocp::models::DoubleIntegrator;
    /// use ocp::{Final, Problem};
    ///
    /// let model = DoubleIntegrator { weight: 0.0, q_target: [0.0], v_target: [0.0] };
    /// // Finer at both ends.
    /// let nodes: Vec<f64> = (0..=40).map(|k| 0.5 - 0.5 * (k as f64 * std::f64::consts::PI / 40.0).cos()).collect();
    /// let sol = Problem::new(&model, 1.0, 40)
    ///     .node_times(&nodes)
    ///     .initial([0.0], [0.0])
    ///     .final_conditions(Final::fixed([1.0], [0.0]))
    ///     .solve()?;
    /// assert!((sol.cost() - 6.0).abs() < 1e-2);
    /// assert_eq!(sol.times, nodes);
    /// # Ok::<(), ocp::SolveError>(())
    /// ```
    pub fn node_times(mut self, nodes: &'a [f64]) -> Self {
        self.nodes = Some(nodes);
        self.steps = nodes.len().saturating_sub(1);
        self.horizon = nodes.last().copied().unwrap_or(f64::NAN);
        self
    }

    /// The same problem on `steps` steps: itself if it has as many, else on the uniform grid
    /// of `steps` steps (the coarser grids of grid sequencing).
    #[cfg(feature = "alloc")]
    pub(crate) fn with_steps(self, steps: usize) -> Self {
        if steps == self.steps {
            self
        } else {
            Self {
                steps,
                nodes: None,
                ..self
            }
        }
    }

    /// Whether the grid is uniform (no [`Problem::node_times`]).
    pub fn is_uniform(&self) -> bool {
        self.nodes.is_none()
    }

    /// The initial state.
    pub fn initial_state(&self) -> &Initial<D> {
        &self.initial
    }

    /// The final conditions.
    pub fn final_state(&self) -> &Final<D> {
        &self.fin
    }

    /// The model discretised by the problem's scheme and step, with its admissible controls.
    pub fn discretisation(&self) -> Discretisation<'a, S, D, M> {
        let disc = Discretisation::new(self.model, self.scheme, self.step())
            .with_controls(self.admissible_controls())
            .ending_at(self.horizon);
        match self.nodes {
            Some(nodes) => disc.on_nodes(nodes),
            None => disc,
        }
    }

    /// Number of terminal multipliers ν the final conditions bring in.
    pub fn multipliers(&self) -> usize {
        self.fin.multipliers(S::TERMINAL_CONSTRAINTS)
    }

    /// Checks everything about the definition that can be checked before any work.
    ///
    /// # Errors
    /// [`SolveError::InvalidProblem`] saying what is wrong.
    pub fn validate(&self) -> Result<(), SolveError> {
        let invalid = |reason: &'static str| Err(SolveError::InvalidProblem { reason });
        if !(self.horizon.is_finite() && self.horizon > 0.0) {
            return invalid("the horizon T must be finite and positive");
        }
        if self.steps < 2 {
            return invalid("the grid needs at least N = 2 steps");
        }
        if self.steps > MAX_STEPS {
            return invalid("the grid has more than MAX_STEPS = 2²⁴ steps");
        }
        if !(self.step() > 0.0 && self.step().is_finite()) {
            return invalid("the step h = T/N must be positive and finite");
        }
        if let Some(nodes) = self.nodes {
            let increasing = nodes.windows(2).all(|w| w[1] > w[0] && w[1].is_finite());
            if nodes.len() != self.steps + 1 || nodes.first() != Some(&0.0) || !increasing {
                return invalid("the node times must start at 0, be finite and increase");
            }
            if self.free_time.is_some() {
                return invalid("a free final time needs a uniform grid");
            }
        }
        if !self.initial_given {
            return invalid("the initial state is not set: call .initial(q0, v0)");
        }
        if !self.initial.is_finite() {
            return invalid("the initial state is not finite");
        }
        self.fin.check().or_else(invalid)?;
        if self.fin.is_manifold() && S::TERMINAL_CONSTRAINTS == 0 {
            return invalid("Final::manifold() needs a model with a `terminal_constraint`");
        }
        if S::TERMINAL_CONSTRAINTS > 2 * D {
            return invalid("a terminal manifold has at most 2d constraints");
        }
        let model = self.model.admissible_controls();
        model.check().or_else(invalid)?;
        self.controls.check().or_else(invalid)?;
        if let Some(free) = &self.free_time {
            free.check(self.horizon, S::TIME_DEPENDENT)
                .or_else(invalid)?;
        }
        let reason = |reason| SolveError::InvalidProblem { reason };
        let admissible = model.intersect(&self.controls).map_err(reason)?;
        admissible
            .check()
            .map_err(|_| reason("the problem's control bounds leave no admissible control"))
    }

    /// A solve of this problem to configure: guess, settings, observer, driver.
    pub fn solver(&self) -> Solver<'a, S, D, M> {
        Solver::new(*self)
    }

    /// Solves the problem on the full discretisation with the default guess and settings,
    /// and the fallbacks ([`Solver::solve`]).
    ///
    /// ```
    /// use ocp::models::DoubleIntegrator;
    /// use ocp::{Final, Problem};
    ///
    /// // Steer q̈ = u from rest at 0 to rest at 1 in T = 1: u = 6 − 12t, J = 6.
    /// let model = DoubleIntegrator { weight: 0.0, q_target: [0.0], v_target: [0.0] };
    /// let sol = Problem::new(&model, 1.0, 100)
    ///     .initial([0.0], [0.0])
    ///     .final_conditions(Final::fixed([1.0], [0.0]))
    ///     .solve()?;
    /// assert!((sol.cost() - 6.0).abs() < 1e-3);
    /// # Ok::<(), ocp::SolveError>(())
    /// ```
    ///
    /// # Errors
    /// As [`Solver::solve`].
    #[cfg(feature = "alloc")]
    pub fn solve(&self) -> Result<Solution<D, M>, SolveError> {
        self.solver().solve()
    }
}

impl FreeTime {
    /// What is wrong with the free final time for a first guess `horizon`, if anything.
    fn check(&self, horizon: f64, time_dependent: bool) -> Result<(), &'static str> {
        if !(self.weight.is_finite() && self.weight > 0.0) {
            Err("the weight of a free final time must be finite and positive")
        } else if !(self.min >= 0.0 && self.min < self.max) || self.max.is_nan() {
            Err("the bounds of a free final time need 0 ≤ min < max")
        } else if !(horizon >= self.min && horizon <= self.max) {
            Err("the horizon (the first guess of a free final time) must lie within its bounds")
        } else if time_dependent {
            Err("a free final time needs an autonomous model (f, ρ, g and ℓ without t)")
        } else {
            Ok(())
        }
    }
}
