//! What the full-discretisation solve does when Newton fails or ends at a saddle: other
//! attempts, tried in turn, each a complete Newton solve.
//!
//! 1. The same guess with inertia-controlled steps ([`crate::NewtonOptions::inertia_control`]):
//!    they do not converge to saddles and often get further from a poor guess, but on the
//!    problems where plain Newton converges they usually take more iterations, so they come
//!    second (plain Newton first keeps those solves as they were).
//! 2. From the default guess only:
//!    - [`Guess::InverseDynamics`]: the same interpolant with the costate from inverse
//!      dynamics instead of `λ = 0` (measured: `λ = 0` is the better start where little
//!      control is needed — the orbit transfers, where the interpolant is far from a free
//!      motion —, the inverse dynamics where the interpolant is a plausible motion —
//!      swing-ups), plain and then inertia-controlled;
//!    - grid sequencing: the problem on a grid `2^L` times coarser (at least 8 steps; with
//!      these fallbacks), then on each finer grid warm-started from the last
//!      (`Guess::Solution` resamples), up to `N`.
//!
//! A warm start ([`Guess::Solution`], [`Guess::Owned`]) gets no fallbacks: a failure there is
//! information (a continuation shortens its step on it).
//!
//! A solve that converged to a certified saddle keeps it unless an attempt finds a certified
//! minimum of no greater cost.

use crate::error::SolveError;
use crate::guess::Guess;
use crate::solution::Solution;
use crate::system::System;

use super::Solver;

/// How a solution was reached.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Start {
    /// Newton from the solve's guess, with the solve's settings.
    #[default]
    Guess,
    /// Inertia-controlled Newton from the solve's guess, after plain Newton failed or ended
    /// at a saddle.
    InertiaControl,
    /// Newton from [`Guess::InverseDynamics`] (inertia-controlled or not).
    InverseDynamics {
        /// Whether the steps were inertia-controlled.
        inertia_control: bool,
    },
    /// Grid sequencing: first solved on `coarsest` steps, then refined `levels` times by
    /// doubling (warm-started each time).
    GridSequencing {
        /// Steps of the first grid.
        coarsest: usize,
        /// Refinements up to the problem's grid.
        levels: usize,
    },
}

/// Refinements of grid sequencing (the coarsest grid is `N / 2^LEVELS`, at least 8 steps).
const LEVELS: u32 = 3;

/// What the attempts so far found: the best solution (a minimum, else a saddle) and the
/// iterations of the attempts that did not give it.
struct Outcome<const D: usize, const M: usize> {
    first: Result<Solution<D, M>, SolveError>,
    spent: usize,
}

impl<const D: usize, const M: usize> Outcome<D, M> {
    /// Whether an attempt has found a certified minimum (or, for a problem without a verdict,
    /// any solution that is not a saddle).
    fn done(&self) -> bool {
        matches!(&self.first, Ok(sol) if !is_saddle(sol))
    }

    /// Takes the result of another attempt, labelled `start`.
    fn offer(&mut self, attempt: Result<Solution<D, M>, SolveError>, start: Start) {
        match attempt {
            Ok(mut new) if self.improved_by(&new) => {
                new.start = start;
                let old = core::mem::replace(&mut self.first, Ok(new));
                self.spent += iterations(&old);
            }
            other => self.spent += iterations(&other),
        }
    }

    /// Whether `new` is better than what the attempts so far found: any solution after
    /// failures; a solution that is not a saddle and costs no more after a solution.
    fn improved_by(&self, new: &Solution<D, M>) -> bool {
        match &self.first {
            Err(_) => true,
            Ok(old) => !is_saddle(new) && new.cost() <= old.cost(),
        }
    }

    fn finish(self) -> Result<Solution<D, M>, SolveError> {
        self.first.map(|mut sol| {
            sol.failed_iterations += self.spent;
            sol
        })
    }
}

impl<'a, S: System<D, M>, const D: usize, const M: usize> Solver<'a, S, D, M> {
    /// The fallbacks of [`Solver::solve`] after its first attempt ended in `first`.
    pub(crate) fn fall_back(
        &mut self,
        first: Result<Solution<D, M>, SolveError>,
    ) -> Result<Solution<D, M>, SolveError> {
        let warm = self.guess.solution().is_some();
        if !self.fallbacks || warm || matches!(first, Err(SolveError::InvalidProblem { .. })) {
            return first;
        }
        let mut outcome = Outcome { first, spent: 0 };
        let default_guess = matches!(self.guess, Guess::Interpolate);
        if !self.options.inertia_control && !outcome.done() {
            let attempt = self.attempt(self.guess.clone(), true).solve_from_guess();
            outcome.offer(attempt, Start::InertiaControl);
        }
        for inertia_control in [false, true] {
            if default_guess && !outcome.done() {
                let mut attempt = self.attempt(Guess::InverseDynamics, inertia_control);
                let start = Start::InverseDynamics { inertia_control };
                outcome.offer(attempt.solve_from_guess(), start);
            }
        }
        if default_guess && !outcome.done() {
            if let Some((attempt, start)) = self.grid_sequence() {
                outcome.offer(attempt, start);
            }
        }
        outcome.finish()
    }

    /// Grid sequencing from `N / 2^LEVELS` steps (at least 8; none for smaller grids).
    fn grid_sequence(&mut self) -> Option<(Result<Solution<D, M>, SolveError>, Start)> {
        let n = self.problem.steps;
        let levels = (1..=LEVELS).rev().find(|&l| n >> l >= 8)?;
        let coarsest = n >> levels;
        let mut coarse = self.attempt(Guess::Interpolate, self.options.inertia_control);
        (coarse.problem.steps, coarse.fallbacks) = (coarsest, true);
        let mut sol = coarse.solve();
        let mut spent = 0;
        for level in (0..levels).rev() {
            let previous = sol.ok()?;
            spent += previous.iterations() + previous.failed_iterations;
            let mut finer = self.attempt(Guess::Solution(&previous), false);
            finer.problem.steps = n >> level;
            sol = finer.solve_from_guess();
            if sol.is_err() {
                let mut again = self.attempt(Guess::Solution(&previous), true);
                again.problem.steps = n >> level;
                sol = again.solve_from_guess();
            }
        }
        let sol = sol.map(|mut sol| {
            sol.failed_iterations += spent;
            sol
        });
        let levels = levels as usize;
        Some((sol, Start::GridSequencing { coarsest, levels }))
    }

    /// A solve of the same problem with the same settings from `guess` (inertia-controlled
    /// or not), reporting to the same observer, without fallbacks.
    pub(super) fn attempt<'b>(
        &'b mut self,
        guess: Guess<'b, D, M>,
        inertia_control: bool,
    ) -> Solver<'b, S, D, M> {
        let mut options = self.options;
        options.inertia_control = inertia_control;
        Solver {
            problem: self.problem,
            guess,
            options,
            observer: self.observer.as_deref_mut().map(|o| o as _),
            fallbacks: false,
        }
    }
}

fn is_saddle<const D: usize, const M: usize>(sol: &Solution<D, M>) -> bool {
    matches!(sol.certificate().extremal, crate::Extremal::Saddle { .. })
}

/// Newton iterations an attempt took (0 for errors without a count).
fn iterations<const D: usize, const M: usize>(r: &Result<Solution<D, M>, SolveError>) -> usize {
    match r {
        Ok(sol) => sol.iterations() + sol.failed_iterations,
        Err(SolveError::NotConverged { iterations, .. }) => *iterations,
        Err(
            SolveError::SingularJacobian { iteration, .. }
            | SolveError::NonFiniteResidual { iteration, .. }
            | SolveError::Model { iteration, .. },
        ) => *iteration,
        Err(_) => 0,
    }
}
