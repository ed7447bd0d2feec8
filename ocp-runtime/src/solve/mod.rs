//! Every way to solve a [`Problem`]: the [`Solver`] (where Newton starts, its settings, the
//! observer, the fallbacks), the entry points of the three drivers, the [`Workspace`]s that
//! let repeated solves run without allocating, and [`Batch`]es of solves on worker threads.
//!
//! ```text
//! problem.solve()                                   full discretisation, defaults, fallbacks
//! problem.solver().initial_guess(g).tolerance(t)    a configured solve …
//!     .solve()                                      … on the full discretisation
//!     .solve_single_shooting()                      … by single shooting
//!     .solve_multiple_shooting(K)                   … by multiple shooting on K segments
//!     .solve_in(&mut workspace)                     … any driver, in a caller's workspace
//!     .warm_start_in(&mut workspace)                … from what the workspace holds
//! ```

#[cfg(feature = "std")]
mod batch;
#[cfg(feature = "alloc")]
mod estimate;
#[cfg(feature = "alloc")]
mod fallback;
#[cfg(feature = "alloc")]
mod free_time;
pub(crate) mod workspace;

#[cfg(feature = "std")]
pub use batch::{Batch, BatchResult, ExtremalFound, GuessFailed, MultiStart};
#[cfg(feature = "alloc")]
pub use estimate::{ErrorEstimate, control_samples};
#[cfg(feature = "alloc")]
pub use fallback::Start;
pub use workspace::{Layout, Workspace};

use crate::engine::{IterationReport, NewtonOptions, Observer, SolveReport};
use crate::error::SolveError;
use crate::guess::Guess;
use crate::problem::Problem;
use crate::system::System;
#[cfg(feature = "alloc")]
use crate::{full::FullDiscretisation, multiple_shooting::MultipleShooting};
#[cfg(feature = "alloc")]
use crate::{single_shooting::SingleShooting, solution::Solution};

/// One solve of a [`Problem`]: where Newton starts, its settings, an observer and whether
/// the fallbacks may run. Made by [`Problem::solver`]; every option of a solve is set here,
/// and every driver is reached from here.
///
/// ```
/// use ocp::models::DoubleIntegrator;
/// use ocp::{Final, Guess, Problem};
///
/// // q̈ = u from rest at 0 to rest at 1 in T = 1: u = 6 − 12t, J = 6.
/// let model = DoubleIntegrator { weight: 0.0, q_target: [0.0], v_target: [0.0] };
/// let problem = Problem::new(&model, 1.0, 100)
///     .initial([0.0], [0.0])
///     .final_conditions(Final::fixed([1.0], [0.0]));
/// let full = problem.solver().initial_guess(Guess::InverseDynamics).tolerance(1e-11).solve()?;
/// let shooting = problem.solver().solve_single_shooting()?;
/// assert!((full.cost() - shooting.cost()).abs() < 1e-9);
/// # Ok::<(), ocp::SolveError>(())
/// ```
pub struct Solver<'a, S, const D: usize, const M: usize> {
    pub(crate) problem: Problem<'a, S, D, M>,
    pub(crate) guess: Guess<'a, D, M>,
    pub(crate) options: NewtonOptions,
    pub(crate) observer: Option<Observer<'a>>,
    /// Whether [`Solver::solve`] may try other starts after the default guess fails.
    pub(crate) fallbacks: bool,
    /// Whether those starts include the terminal-weight path (not inside another fallback).
    #[cfg(feature = "alloc")]
    pub(crate) terminal_path: bool,
    /// Whether [`Solver::solve`] moves nodes to the switches of bounded controls.
    #[cfg(feature = "alloc")]
    pub(crate) nodes_at_switches: bool,
    /// Whether [`Solver::solve`] estimates the discretisation error of its solution.
    #[cfg(feature = "alloc")]
    pub(crate) error_estimate: bool,
}

impl<'a, S: System<D, M>, const D: usize, const M: usize> From<Problem<'a, S, D, M>>
    for Solver<'a, S, D, M>
{
    fn from(problem: Problem<'a, S, D, M>) -> Self {
        Self::new(problem)
    }
}

impl<'a, S: System<D, M>, const D: usize, const M: usize> Solver<'a, S, D, M> {
    /// A solve of `problem` from [`Guess::Interpolate`] with the default [`NewtonOptions`]
    /// and the fallbacks on.
    pub fn new(problem: Problem<'a, S, D, M>) -> Self {
        Self {
            problem,
            guess: Guess::Interpolate,
            options: NewtonOptions::default(),
            observer: None,
            fallbacks: true,
            #[cfg(feature = "alloc")]
            terminal_path: true,
            #[cfg(feature = "alloc")]
            nodes_at_switches: false,
            #[cfg(feature = "alloc")]
            error_estimate: false,
        }
    }

    /// The problem being solved.
    pub fn problem(&self) -> &Problem<'a, S, D, M> {
        &self.problem
    }

    /// Where Newton starts.
    pub fn initial_guess(mut self, guess: Guess<'a, D, M>) -> Self {
        self.guess = guess;
        self
    }

    /// All Newton settings at once.
    pub fn options(mut self, options: NewtonOptions) -> Self {
        self.options = options;
        self
    }

    /// Convergence tolerance on `‖F‖∞` ([`NewtonOptions::tolerance`]).
    pub fn tolerance(mut self, tolerance: f64) -> Self {
        self.options.tolerance = tolerance;
        self
    }

    /// Iteration limit ([`NewtonOptions::max_iterations`]).
    pub fn max_iterations(mut self, max_iterations: usize) -> Self {
        self.options.max_iterations = max_iterations;
        self
    }

    /// Inertia-controlled Newton steps ([`NewtonOptions::inertia_control`]; the full
    /// discretisation only: a shooting solve with it on is an invalid problem).
    pub fn inertia_control(mut self, on: bool) -> Self {
        self.options.inertia_control = on;
        self
    }

    /// Whether [`Solver::solve`] may try other starts when Newton from the default guess
    /// ([`Guess::Interpolate`]) fails or ends at a saddle (default `true`; see `Start`).
    /// `false` is plain Newton from the guess.
    pub fn fallbacks(mut self, fallbacks: bool) -> Self {
        self.fallbacks = fallbacks;
        self
    }

    /// With bounded controls, whether [`Solver::solve`] moves nodes to the switches (default
    /// `false`): the solution on the problem's grid is solved again, warm-started, on the grid
    /// of as many steps with a node at each of its [`Solution::switching_times`]
    /// ([`crate::grid_through`]), until the switches stop moving (at most 4 rounds; a round
    /// that fails keeps the last solution). No step then contains a switch, and J converges
    /// with the order of the scheme instead of about 2 (MATH.md §13: the bounded transfer at
    /// gauss3, N = 100, from 1.0e-6 to 4.2e-12 relative). The solution's
    /// [`times`](Solution::times) are the fitted grid.
    ///
    /// ```
    /// use ocp::models::DoubleIntegrator;
    /// use ocp::{Final, Problem, Scheme};
    ///
    /// // Rest to rest with |u| ≤ 1.2 in T = 2: saturated for |t − 1| ≥ a = √(3 (1 − 1/1.2)).
    /// let model = DoubleIntegrator { weight: 0.0, q_target: [0.0], v_target: [0.0] };
    /// let a = (3.0_f64 * (1.0 - 1.0 / 1.2)).sqrt();
    /// let sol = Problem::new(&model, 2.0, 20)
    ///     .scheme(Scheme::Gauss2)
    ///     .initial([0.0], [0.0])
    ///     .final_conditions(Final::fixed([1.0], [0.0]))
    ///     .control_bounds([-1.2], [1.2])
    ///     .solver()
    ///     .nodes_at_switches(true)
    ///     .solve()?;
    /// // Every step inside one arc, where q is a cubic: exact to round-off.
    /// assert!((sol.cost() - 1.44 * (1.0 - 2.0 * a / 3.0)).abs() < 1e-12);
    /// let switches = sol.switching_times();
    /// assert!((switches[0] - (1.0 - a)).abs() < 1e-12 && (switches[1] - (1.0 + a)).abs() < 1e-12);
    /// # Ok::<(), ocp::SolveError>(())
    /// ```
    #[cfg(feature = "alloc")]
    pub fn nodes_at_switches(mut self, on: bool) -> Self {
        self.nodes_at_switches = on;
        self
    }

    /// Whether [`Solver::solve`] estimates the discretisation error of its solution
    /// (default `false`): the same problem is solved on `N/2` and `N/4` steps, warm-started,
    /// and [`Solution::error`] gets Richardson's estimates for `J`, the final state and the
    /// control, with the scheme's order (raised by at most 2 where the grids converge faster;
    /// the grids' own where a bounded control switches; [`ErrorEstimate`]). About 0.75 of a
    /// solve more (fewer iterations: the coarse grids start from the solution). `None` under
    /// 16 steps, on a grid of given nodes, or where a coarser grid fails.
    ///
    /// ```
    /// use ocp::models::OrbitTransfer;
    ///
    /// let transfer = OrbitTransfer { r_target: 2.0, revolutions: 0.5 };
    /// let model = transfer.polar_model();
    /// let problem = transfer.polar_problem(&model, 40).scheme(ocp::Scheme::Gauss2);
    /// let sol = problem.solver().error_estimate(true).solve()?;
    /// let error = sol.error.unwrap();
    /// // J* = 0.0378533826489849 (MATH.md §7): the estimate is the true error within 2×.
    /// let true_error = (sol.cost() - 0.037_853_382_648_984_9).abs();
    /// assert!(error.cost > 0.5 * true_error && error.cost < 2.0 * true_error);
    /// # Ok::<(), ocp::SolveError>(())
    /// ```
    #[cfg(feature = "alloc")]
    pub fn error_estimate(mut self, on: bool) -> Self {
        self.error_estimate = on;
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
        let problem = &self.problem;
        self.guess
            .check(problem.steps, |k| problem.node_time(k))
            .map_err(invalid)
    }

    /// Solves in `workspace` (of any driver: [`FullDiscretisation`], [`SingleShooting`],
    /// [`MultipleShooting`]) from the solve's guess, without allocating; the trajectory stays
    /// in the workspace. No fallbacks and no certificate: this is the loop of repeated solves.
    ///
    /// # Errors
    /// As [`Solver::solve`], and a workspace made for another grid, scheme or number of
    /// terminal multipliers ([`Workspace::fits`]).
    pub fn solve_in<W: Workspace<D>>(
        &mut self,
        workspace: &mut W,
    ) -> Result<SolveReport, SolveError> {
        self.ready(workspace)?;
        workspace.start_from(&self.problem, &self.guess);
        self.run_in(workspace)
    }

    /// [`Solver::solve_in`] from what `workspace` holds (the last solve in it, moved along by
    /// e.g. [`FullDiscretisation::shift_left`]) instead of the guess: the warm start of a
    /// receding-horizon loop. A workspace that holds no iterate yet starts from the guess.
    ///
    /// # Errors
    /// As [`Solver::solve_in`].
    pub fn warm_start_in<W: Workspace<D>>(
        &mut self,
        workspace: &mut W,
    ) -> Result<SolveReport, SolveError> {
        self.ready(workspace)?;
        if !workspace.holds_iterate() {
            workspace.start_from(&self.problem, &self.guess);
        }
        self.run_in(workspace)
    }

    /// Validates the solve and checks that `workspace` fits it.
    fn ready<W: Workspace<D>>(&self, workspace: &W) -> Result<(), SolveError> {
        self.validate()?;
        if self.problem.free_time.is_some() {
            return Err(SolveError::InvalidProblem {
                reason: "a free final time is solved by solve() (on the full discretisation)",
            });
        }
        if self.options.inertia_control && !workspace.has_inertia_control() {
            return Err(SolveError::InvalidProblem {
                reason: "inertia-controlled steps are an option of the full discretisation only",
            });
        }
        if !(self.problem.is_uniform() || workspace.takes_node_times()) {
            return Err(SolveError::InvalidProblem {
                reason: "a grid of given node times is solved on the full discretisation only",
            });
        }
        workspace.fits(&self.problem)
    }

    fn run_in<W: Workspace<D>>(&mut self, workspace: &mut W) -> Result<SolveReport, SolveError> {
        let observer = self.observer.as_deref_mut();
        workspace.run(&self.problem, &self.options, observer)
    }
}

#[cfg(feature = "alloc")]
impl<S: System<D, M>, const D: usize, const M: usize> Solver<'_, S, D, M> {
    /// Solves the discrete optimality system by Newton's method on the full discretisation.
    ///
    /// With [`Solver::fallbacks`] on (the default), a start that fails or ends at a certified
    /// saddle is followed by the attempts of [`Start`]; [`Solution::start`] says which one
    /// gave the answer, [`Solution::failed_iterations`] what the others cost.
    ///
    /// # Errors
    /// Any [`SolveError`]: an invalid problem, no convergence, a singular Jacobian, a model
    /// evaluation that fails on an iterate (the error of the first attempt when every
    /// fallback fails too).
    pub fn solve(&mut self) -> Result<Solution<D, M>, SolveError> {
        if let Some(free) = self.problem.free_time {
            self.validate()?;
            return self.solve_free_time(free);
        }
        let first = self.solve_from_guess();
        let sol = self.fall_back(first)?;
        let mut sol = self.fit_switches(sol);
        if self.error_estimate {
            sol.error = self.estimate_error(&sol);
        }
        Ok(sol)
    }

    /// The rounds of [`Solver::nodes_at_switches`] from `sol` (itself when off or unbounded).
    fn fit_switches(&mut self, mut sol: Solution<D, M>) -> Solution<D, M> {
        const ROUNDS: usize = 4;
        if !(self.nodes_at_switches && self.problem.admissible_controls().is_bounded()) {
            return sol;
        }
        let (horizon, steps) = (self.problem.horizon, self.problem.steps);
        let mut spent = sol.iterations() + sol.failed_iterations;
        for _ in 0..ROUNDS {
            let nodes = crate::grid_through(horizon, steps, &sol.switching_times());
            let moved =
                (nodes.iter().zip(&sol.times)).fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
            if nodes.len() == sol.times.len() && moved <= 1e-10 * horizon {
                break;
            }
            let mut round = self.attempt(Guess::Solution(&sol), self.options.inertia_control);
            round.problem = round.problem.node_times(&nodes);
            let Ok(next) = round.solve_from_guess() else {
                break;
            };
            sol = next;
            spent += sol.iterations();
        }
        sol.failed_iterations = spent - sol.iterations();
        sol
    }

    /// Solves the problem by single shooting: Newton on `(λ_0, p_{q,0}, ν)` through the
    /// discrete flow (no fallbacks).
    ///
    /// # Errors
    /// As [`Solver::solve`], and a failing implicit step of the flow.
    pub fn solve_single_shooting(&mut self) -> Result<Solution<D, M>, SolveError> {
        self.validate()?;
        self.solve_with(SingleShooting::new(&self.problem))
    }

    /// Solves the problem by multiple shooting on `segments` segments (clamped to `1 ..= N`;
    /// no fallbacks).
    ///
    /// # Errors
    /// As [`Solver::solve`], and a failing implicit step of the flow.
    pub fn solve_multiple_shooting(
        &mut self,
        segments: usize,
    ) -> Result<Solution<D, M>, SolveError> {
        self.validate()?;
        self.solve_with(MultipleShooting::new(&self.problem, segments))
    }

    /// Newton on the full discretisation from the solve's guess alone (no fallbacks).
    pub(crate) fn solve_from_guess(&mut self) -> Result<Solution<D, M>, SolveError> {
        // Validated before the workspace is allocated for the problem's grid.
        self.validate()?;
        self.solve_with(FullDiscretisation::new(&self.problem))
    }

    /// Solves in a new workspace and makes the [`Solution`] of what it holds.
    fn solve_with<W: Workspace<D>>(
        &mut self,
        mut workspace: W,
    ) -> Result<Solution<D, M>, SolveError> {
        let report = self.solve_in(&mut workspace)?;
        workspace.solution(&self.problem, &report)
    }
}
