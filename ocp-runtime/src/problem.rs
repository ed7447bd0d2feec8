//! The optimal control problem as a definition: a model, a horizon, a grid, a scheme and the
//! boundary conditions. How it is solved (guess, options, observer) is a [`Solve`].

use crate::boundary::{Final, Initial};
use crate::discretisation::Discretisation;
use crate::engine::{IterationReport, NewtonOptions, Observer};
use crate::error::SolveError;
use crate::guess::Guess;
use crate::scheme::Scheme;
use crate::system::System;

/// An optimal control problem for the model `S`.
///
/// ```text
/// minimise φ(q(T), q̇(T)) + ∫₀ᵀ ½ uᵀ g(q) u dt   s.t.   q̈ = f(q, q̇) + ρ(q) u,
///          q(0) = q0, q̇(0) = v0, final conditions at T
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

    /// The step `h = T/N`.
    pub fn step(&self) -> f64 {
        self.horizon / self.steps as f64
    }

    /// The initial state.
    pub fn initial_state(&self) -> &Initial<D> {
        &self.initial
    }

    /// The final conditions.
    pub fn final_state(&self) -> &Final<D> {
        &self.fin
    }

    /// The model discretised by the problem's scheme and step.
    pub fn discretisation(&self) -> Discretisation<'a, S, D, M> {
        Discretisation::new(self.model, self.scheme, self.step())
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
        if !(self.step() > 0.0 && self.step().is_finite()) {
            return invalid("the step h = T/N must be positive and finite");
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
        Ok(())
    }

    /// Whether a workspace made for `steps` steps and `multipliers` terminal multipliers
    /// fits this problem.
    #[cfg(feature = "alloc")]
    pub(crate) fn check_workspace(
        &self,
        steps: usize,
        multipliers: usize,
    ) -> Result<(), SolveError> {
        if steps == self.steps && multipliers == self.multipliers() {
            Ok(())
        } else {
            Err(SolveError::InvalidProblem {
                reason: "the workspace was made for another grid",
            })
        }
    }

    /// A solve of this problem with default settings, to configure.
    pub fn solver(&self) -> Solve<'a, S, D, M> {
        Solve {
            problem: *self,
            guess: Guess::Interpolate,
            options: NewtonOptions::default(),
            observer: None,
            fallbacks: true,
        }
    }

    /// A solve that starts from `guess`.
    pub fn initial_guess(self, guess: Guess<'a, D, M>) -> Solve<'a, S, D, M> {
        self.solver().initial_guess(guess)
    }

    /// A solve with these Newton settings.
    pub fn options(self, options: NewtonOptions) -> Solve<'a, S, D, M> {
        self.solver().options(options)
    }

    /// A solve with this convergence tolerance on `‖F‖∞`.
    pub fn tolerance(self, tolerance: f64) -> Solve<'a, S, D, M> {
        self.solver().tolerance(tolerance)
    }

    /// A solve with this iteration limit.
    pub fn max_iterations(self, max_iterations: usize) -> Solve<'a, S, D, M> {
        self.solver().max_iterations(max_iterations)
    }

    /// A solve that reports every Newton iteration to `observer`.
    pub fn on_iteration(
        self,
        observer: &'a mut (dyn FnMut(&IterationReport) + Send),
    ) -> Solve<'a, S, D, M> {
        self.solver().on_iteration(observer)
    }
}

/// One solve of a [`Problem`]: where Newton starts, its settings and an observer. The
/// drivers (`solve`, `solve_single_shooting`, `solve_multiple_shooting` and their `_in`
/// forms in caller workspaces) are methods of this type, and of [`Problem`] with defaults.
pub struct Solve<'a, S, const D: usize, const M: usize> {
    pub(crate) problem: Problem<'a, S, D, M>,
    pub(crate) guess: Guess<'a, D, M>,
    pub(crate) options: NewtonOptions,
    pub(crate) observer: Option<Observer<'a>>,
    /// Whether [`Solve::solve`] may try other starts after the default guess fails.
    pub(crate) fallbacks: bool,
}

impl<'a, S: System<D, M>, const D: usize, const M: usize> Solve<'a, S, D, M> {
    /// The problem being solved.
    pub fn problem(&self) -> &Problem<'a, S, D, M> {
        &self.problem
    }

    /// Where Newton starts.
    pub fn initial_guess(mut self, guess: Guess<'a, D, M>) -> Self {
        self.guess = guess;
        self
    }

    /// Solver settings.
    pub fn options(mut self, options: NewtonOptions) -> Self {
        self.options = options;
        self
    }

    /// Convergence tolerance on `‖F‖∞`.
    pub fn tolerance(mut self, tolerance: f64) -> Self {
        self.options.tolerance = tolerance;
        self
    }

    /// Iteration limit.
    pub fn max_iterations(mut self, max_iterations: usize) -> Self {
        self.options.max_iterations = max_iterations;
        self
    }

    /// Inertia-controlled Newton steps ([`NewtonOptions::inertia_control`]).
    pub fn inertia_control(mut self, on: bool) -> Self {
        self.options.inertia_control = on;
        self
    }

    /// Whether [`Solve::solve`] may try other starts when Newton from the default guess
    /// ([`Guess::Interpolate`]) fails or ends at a saddle (default `true`; see
    /// [`crate::Start`]). `false` is plain Newton from the guess.
    pub fn fallbacks(mut self, fallbacks: bool) -> Self {
        self.fallbacks = fallbacks;
        self
    }

    /// Calls `observer` after every Newton iteration.
    pub fn on_iteration(mut self, observer: &'a mut (dyn FnMut(&IterationReport) + Send)) -> Self {
        self.observer = Some(observer);
        self
    }

    /// Checks the problem, the settings and the guess before any work.
    ///
    /// # Errors
    /// [`SolveError::InvalidProblem`] saying what is wrong.
    pub fn validate(&self) -> Result<(), SolveError> {
        self.problem.validate()?;
        let invalid = |reason: &'static str| SolveError::InvalidProblem { reason };
        self.options.check().map_err(invalid)?;
        self.guess.check(self.problem.steps).map_err(invalid)
    }
}
