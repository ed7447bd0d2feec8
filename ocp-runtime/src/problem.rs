//! The optimal control problem: a model, a horizon, a grid, a scheme, boundary conditions,
//! an initial guess and solver options, assembled with a builder.

use crate::boundary::Final;
use crate::error::SolveError;
#[cfg(feature = "alloc")]
use crate::newton::{self, Workspace};
use crate::scheme::Scheme;
#[cfg(feature = "alloc")]
use crate::solution::Solution;
use crate::state::{State, Vector};
use crate::system::System;

/// Where Newton's method starts.
#[derive(Clone, Debug, Default)]
pub enum Guess<'a, const D: usize, const M: usize> {
    /// `q(t)` the cubic Hermite interpolant of the initial state and the final one (fixed
    /// final components; the ballistic extrapolation `q0 + v0 t` for free ones), `λ = 0`.
    #[default]
    Interpolate,
    /// A user trajectory `y_0 … y_N` (`N + 1` states `(q, λ)`).
    #[cfg(feature = "alloc")]
    States(alloc::vec::Vec<State<D>>),
    /// A previous solution (of any grid and horizon; resampled linearly in normalised time
    /// `t/T`), with its multipliers.
    #[cfg(feature = "alloc")]
    Solution(&'a Solution<D, M>),
    /// Whatever the workspace holds (the previous solve in it): the warm start of repeated
    /// solves, allocation-free.
    Current,
    /// (Keeps the parameters used in builds without `alloc`; cannot be constructed.)
    #[cfg(not(feature = "alloc"))]
    #[doc(hidden)]
    Unreachable(
        core::convert::Infallible,
        core::marker::PhantomData<&'a [State<D>; M]>,
    ),
}

/// One Newton iteration, as reported to an observer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterationReport {
    /// Iteration number (0-based).
    pub iteration: usize,
    /// Scaled residual `‖F‖∞ / (1 + max_k ‖y_k‖∞)` before the step.
    pub residual: f64,
    /// Accepted line-search step length `α ∈ (0, 1]`.
    pub step_length: f64,
    /// `‖Δx‖∞` of the full Newton step.
    pub step_norm: f64,
}

/// Newton solver settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonOptions {
    /// Converged when the scaled residual is at most this (default `1e-12`).
    pub tolerance: f64,
    /// Iteration limit (default 100).
    pub max_iterations: usize,
    /// Smallest line-search step before the step is taken anyway (default `2⁻²⁰`).
    pub min_step: f64,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            max_iterations: 100,
            min_step: 1.0 / 1_048_576.0,
        }
    }
}

/// Backtracking line search on `‖F‖₂` shared by the Newton drivers: tries `α = 1, ½, ¼, …`
/// and accepts the first `α` with `‖F(x + αΔ)‖ ≤ (1 − 10⁻⁴ α) ‖F(x)‖` (Armijo), or the first
/// `α ≤ min_step` at all. `trial(α)` puts `x + αΔ` in place and returns its `‖F‖₂`, or the
/// error of an evaluation outside the model's domain (a trial that is then retried shorter;
/// at `α ≤ min_step` the error is returned). Returns the accepted `α`.
pub(crate) fn backtracking<E>(
    f0: f64,
    min_step: f64,
    mut trial: impl FnMut(f64) -> Result<f64, E>,
) -> Result<f64, E> {
    let mut alpha = 1.0;
    loop {
        let outcome = trial(alpha);
        let f1 = match &outcome {
            Ok(f1) => *f1,
            Err(_) => f64::INFINITY,
        };
        if f1 <= (1.0 - 1e-4 * alpha) * f0 || alpha <= min_step {
            return outcome.map(|_| alpha);
        }
        alpha *= 0.5;
    }
}

/// An optimal control problem for the model `S`, ready to solve.
///
/// ```text
/// minimise φ(q(T), q̇(T)) + ∫₀ᵀ ½ uᵀ g(q) u dt   s.t.   q̈ = f(q, q̇) + ρ(q) u,
///          q(0) = q0, q̇(0) = v0, final conditions at T
/// ```
pub struct Problem<'a, S, const D: usize, const M: usize> {
    pub(crate) model: &'a S,
    pub(crate) horizon: f64,
    pub(crate) steps: usize,
    pub(crate) scheme: Scheme,
    pub(crate) q0: Vector<D>,
    pub(crate) v0: Vector<D>,
    pub(crate) fin: Final<D>,
    pub(crate) guess: Guess<'a, D, M>,
    pub(crate) options: NewtonOptions,
    pub(crate) observer: Option<&'a mut dyn FnMut(&IterationReport)>,
}

impl<'a, S: System<D, M>, const D: usize, const M: usize> Problem<'a, S, D, M> {
    /// A problem on `[0, horizon]` with `steps` grid intervals (`T > 0`, `N ≥ 2`; checked at
    /// solve time). Defaults: midpoint scheme, `q(0) = 0`, `q̇(0) = 0`, final state free,
    /// interpolated guess.
    pub fn new(model: &'a S, horizon: f64, steps: usize) -> Self {
        Self {
            model,
            horizon,
            steps,
            scheme: Scheme::Midpoint,
            q0: Vector::zeros(),
            v0: Vector::zeros(),
            fin: Final::free(),
            guess: Guess::Interpolate,
            options: NewtonOptions::default(),
            observer: None,
        }
    }

    /// The discrete Lagrangian.
    pub fn scheme(mut self, scheme: Scheme) -> Self {
        self.scheme = scheme;
        self
    }

    /// The initial state `q(0)`, `q̇(0)`.
    pub fn initial(mut self, q0: [f64; D], v0: [f64; D]) -> Self {
        self.q0 = Vector::from(q0);
        self.v0 = Vector::from(v0);
        self
    }

    /// The final conditions.
    pub fn final_conditions(mut self, fin: Final<D>) -> Self {
        self.fin = fin;
        self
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

    /// Convergence tolerance on the scaled residual.
    pub fn tolerance(mut self, tolerance: f64) -> Self {
        self.options.tolerance = tolerance;
        self
    }

    /// Iteration limit.
    pub fn max_iterations(mut self, max_iterations: usize) -> Self {
        self.options.max_iterations = max_iterations;
        self
    }

    /// Calls `observer` after every Newton iteration.
    pub fn on_iteration(mut self, observer: &'a mut dyn FnMut(&IterationReport)) -> Self {
        self.observer = Some(observer);
        self
    }

    /// The step `h = T/N`.
    pub fn step(&self) -> f64 {
        self.horizon / self.steps as f64
    }

    /// Number of terminal multipliers ν the final conditions bring in.
    pub fn multipliers(&self) -> usize {
        match self.fin {
            Final::Manifold => S::TERMINAL_CONSTRAINTS,
            Final::Components { .. } => 0,
        }
    }

    /// Checks everything that can be checked before any work.
    pub fn validate(&self) -> Result<(), SolveError> {
        let invalid = |reason: &'static str| Err(SolveError::InvalidProblem { reason });
        if !(self.horizon.is_finite() && self.horizon > 0.0) {
            return invalid("the horizon T must be finite and positive");
        }
        if self.steps < 2 {
            return invalid("the grid needs at least N = 2 steps");
        }
        if !(self.q0.iter().chain(self.v0.iter()).all(|x| x.is_finite())) {
            return invalid("the initial state is not finite");
        }
        if !self.fin.is_finite() {
            return invalid("a final condition is not finite");
        }
        if let Final::Manifold = self.fin {
            if S::TERMINAL_CONSTRAINTS == 0 {
                return invalid("Final::manifold() needs a model with a `terminal_constraint`");
            }
        }
        if !(self.options.tolerance > 0.0 && self.options.min_step > 0.0) {
            return invalid("tolerance and min_step must be positive");
        }
        match &self.guess {
            #[cfg(feature = "alloc")]
            Guess::States(states) if states.len() != self.steps + 1 => {
                invalid("a guess of states needs N + 1 states")
            }
            #[cfg(feature = "alloc")]
            Guess::States(states) if !states.iter().all(State::is_finite) => {
                invalid("the guess is not finite")
            }
            #[cfg(feature = "alloc")]
            Guess::Solution(sol) if sol.states.len() < 2 => invalid("the guess solution is empty"),
            _ => Ok(()),
        }
    }

    #[cfg(feature = "alloc")]
    /// The workspace this problem needs (allocate once, reuse for repeated solves).
    pub fn workspace(&self) -> Workspace<D> {
        Workspace::new(self.steps, self.multipliers())
    }

    #[cfg(feature = "alloc")]
    /// Solves the discrete optimality system by Newton's method on the full discretisation.
    pub fn solve(mut self) -> Result<Solution<D, M>, SolveError> {
        self.validate()?;
        let mut workspace = self.workspace();
        let report = self.solve_in(&mut workspace)?;
        Ok(Solution::new(
            &self,
            workspace.states(),
            workspace.nu(),
            report.iterations,
            workspace.history(),
        ))
    }

    #[cfg(feature = "alloc")]
    /// [`Problem::solve`] in a caller's workspace (made for the same `N` and multipliers),
    /// without allocating: the trajectory stays in the workspace (`workspace.states()`).
    /// With [`Guess::Current`] Newton starts from what the workspace holds.
    pub fn solve_in(&mut self, workspace: &mut Workspace<D>) -> Result<SolveReport, SolveError> {
        self.validate()?;
        if workspace.steps() != self.steps || workspace.multipliers() != self.multipliers() {
            return Err(SolveError::InvalidProblem {
                reason: "the workspace was made for another grid",
            });
        }
        self.fill_guess(workspace);
        let iterations = newton::solve(self, workspace)?;
        Ok(SolveReport {
            iterations,
            residual: workspace.history().last().copied().unwrap_or(f64::NAN),
        })
    }

    /// The initial-guess node `k` of [`Guess::Interpolate`]: `q` the cubic Hermite
    /// interpolant of `(q0, v0)` and the final values (fixed components; `q0 + v0 T`, `v0`
    /// for free ones), `λ = 0`.
    pub fn interpolated_state(&self, k: usize) -> State<D> {
        let t_end = self.horizon;
        let ballistic = self.q0 + self.v0 * t_end;
        let (q1, v1) = self.fin.guess(&ballistic, &self.v0);
        let s = k as f64 / self.steps as f64;
        let h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
        let h10 = s * (1.0 - s) * (1.0 - s);
        let h01 = s * s * (3.0 - 2.0 * s);
        let h11 = s * s * (s - 1.0);
        let q = self.q0 * h00 + self.v0 * (h10 * t_end) + q1 * h01 + v1 * (h11 * t_end);
        State::new(q, Vector::zeros())
    }

    /// Node `k` of the initial guess (for [`Guess::Current`]: of the interpolant).
    pub(crate) fn guess_state(&self, k: usize) -> State<D> {
        match &self.guess {
            #[cfg(feature = "alloc")]
            Guess::States(states) => states[k],
            #[cfg(feature = "alloc")]
            Guess::Solution(sol) => sol.state_at_fraction(k as f64 / self.steps as f64),
            Guess::Interpolate | Guess::Current => self.interpolated_state(k),
            #[cfg(not(feature = "alloc"))]
            Guess::Unreachable(never, _) => match *never {},
        }
    }

    /// Terminal multipliers of the guess (zero unless it is a solution).
    pub(crate) fn guess_multipliers(&self, nu: &mut [f64]) {
        nu.fill(0.0);
        #[cfg(feature = "alloc")]
        if let Guess::Solution(sol) = &self.guess {
            let m = nu.len().min(sol.multipliers.len());
            nu[..m].copy_from_slice(&sol.multipliers[..m]);
        }
    }

    #[cfg(feature = "alloc")]
    fn fill_guess(&self, ws: &mut Workspace<D>) {
        if let Guess::Current = self.guess {
            return;
        }
        for k in 0..=self.steps {
            ws.x[k] = self.guess_state(k);
        }
        self.guess_multipliers(&mut ws.nu);
    }
}

/// What a solve in a workspace reports (the trajectory stays in the workspace).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveReport {
    /// Newton iterations.
    pub iterations: usize,
    /// Final scaled residual.
    pub residual: f64,
}
