//! What the full-discretisation solve does when Newton from the default guess fails or ends
//! at a saddle: other starts, tried in turn, each a complete Newton solve.
//!
//! 1. [`Guess::InverseDynamics`]: the same interpolant with the costate from inverse dynamics
//!    instead of `λ = 0` (measured: `λ = 0` is the better start where little control is
//!    needed — the orbit transfers, where the interpolant is far from a free motion —, the
//!    inverse dynamics where the interpolant is a plausible motion — swing-ups).
//! 2. Grid sequencing: the problem on a grid `2^L` times coarser (at least 8 steps), then on
//!    each finer grid warm-started from the last (`Guess::Solution` resamples), up to `N`.
//!
//! A solve that converged to a certified saddle keeps it unless a fallback finds a certified
//! minimum of no greater cost.

use crate::error::SolveError;
use crate::guess::Guess;
use crate::problem::Solve;
use crate::solution::Solution;
use crate::system::System;

/// How a solution was reached.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Start {
    /// Newton from the solve's guess.
    #[default]
    Guess,
    /// Newton from [`Guess::InverseDynamics`], after the default guess failed or ended at a
    /// saddle.
    InverseDynamics,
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

impl<'a, S: System<D, M>, const D: usize, const M: usize> Solve<'a, S, D, M> {
    /// Solves the discrete optimality system by Newton's method on the full discretisation.
    ///
    /// From the default guess ([`Guess::Interpolate`]) and with [`Solve::fallbacks`] on (the
    /// default), a start that fails or ends at a certified saddle is followed by the
    /// fallbacks of [`crate::Start`]; [`Solution::start`] says which one gave the answer,
    /// [`Solution::failed_iterations`] what the failed attempts cost.
    ///
    /// # Errors
    /// Any [`SolveError`]: an invalid problem, no convergence, a singular Jacobian, a model
    /// evaluation that fails on an iterate (the error of the first attempt when every
    /// fallback fails too).
    pub fn solve(&mut self) -> Result<Solution<D, M>, SolveError> {
        let first = self.solve_from_guess();
        let may_retry = self.fallbacks && matches!(self.guess, Guess::Interpolate);
        match first {
            Ok(sol) if !may_retry || !is_saddle(&sol) => Ok(sol),
            Err(e) if !may_retry || matches!(e, SolveError::InvalidProblem { .. }) => Err(e),
            first => {
                let mut spent = spent_iterations(&first);
                let found = self.fallback_solve(&mut spent);
                let better = match (&first, &found) {
                    (Ok(saddle), Some(min)) => min.cost() <= saddle.cost(),
                    (Err(_), Some(_)) => true,
                    (_, None) => false,
                };
                match (first, found) {
                    (_, Some(mut sol)) if better => {
                        sol.failed_iterations = spent;
                        Ok(sol)
                    }
                    (first, _) => first,
                }
            }
        }
    }

    /// The fallbacks in turn: the first certified minimum (or, when the default guess failed
    /// outright, the first solution). Adds the iterations of failed attempts to `spent`.
    fn fallback_solve(&mut self, spent: &mut usize) -> Option<Solution<D, M>> {
        let mut attempt = self.attempt(Guess::InverseDynamics);
        match attempt.solve_from_guess() {
            Ok(mut sol) if !is_saddle(&sol) => {
                sol.start = crate::Start::InverseDynamics;
                return Some(sol);
            }
            other => *spent += spent_iterations(&other),
        }
        self.grid_sequence(spent)
    }

    /// Grid sequencing from `N / 2^LEVELS` steps (at least 8; none for smaller grids).
    fn grid_sequence(&mut self, spent: &mut usize) -> Option<Solution<D, M>> {
        let n = self.problem.steps;
        let levels = (1..=LEVELS).rev().find(|&l| n >> l >= 8)?;
        let coarsest = n >> levels;
        let mut coarse = self.attempt(Guess::Interpolate);
        coarse.problem.steps = coarsest;
        let mut sol = coarse
            .solve()
            .map_err(|e| *spent += iterations_of(&e))
            .ok()?;
        for level in (0..levels).rev() {
            let mut finer = self.attempt(Guess::Solution(&sol));
            finer.problem.steps = if level == 0 { n } else { n >> level };
            *spent += sol.iterations() + sol.failed_iterations;
            sol = finer
                .solve_from_guess()
                .map_err(|e| *spent += iterations_of(&e))
                .ok()?;
        }
        sol.start = crate::Start::GridSequencing {
            coarsest,
            levels: levels as usize,
        };
        (!is_saddle(&sol)).then_some(sol)
    }

    /// A solve of the same problem with the same settings from `guess`, reporting to the same
    /// observer, without fallbacks.
    fn attempt<'b>(&'b mut self, guess: Guess<'b, D, M>) -> Solve<'b, S, D, M> {
        Solve {
            problem: self.problem,
            guess,
            options: self.options,
            observer: self.observer.as_deref_mut().map(|o| o as _),
            fallbacks: false,
        }
    }
}

fn is_saddle<const D: usize, const M: usize>(sol: &Solution<D, M>) -> bool {
    matches!(sol.certificate().extremal, crate::Extremal::Saddle { .. })
}

/// Newton iterations an error reports (0 for errors without a count).
fn iterations_of(e: &SolveError) -> usize {
    match e {
        SolveError::NotConverged { iterations, .. } => *iterations,
        SolveError::SingularJacobian { iteration, .. }
        | SolveError::NonFiniteResidual { iteration, .. }
        | SolveError::Model { iteration, .. } => *iteration,
        _ => 0,
    }
}

fn spent_iterations<const D: usize, const M: usize>(
    r: &Result<Solution<D, M>, SolveError>,
) -> usize {
    match r {
        Ok(sol) => sol.iterations(),
        Err(e) => iterations_of(e),
    }
}
