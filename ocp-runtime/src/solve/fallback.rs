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

use alloc::vec::Vec;

use crate::continuation::{ContinuationOptions, follow};
use crate::engine::SolveReport;
use crate::error::SolveError;
use crate::full::FullDiscretisation;
use crate::guess::Guess;
use crate::simulate::simulate;
use crate::solution::{OtherExtremal, Solution};
use crate::solve::workspace::sealed::Driven;
use crate::state::{State, Vector};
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
    /// The terminal-weight path: the terminal cost scaled by `s` from `10⁻⁸` (started from
    /// the uncontrolled motion) to 1 in `stages` solves.
    TerminalWeightPath {
        /// Solves along the path (the failed ones included).
        stages: usize,
    },
}

/// Refinements of grid sequencing (the coarsest grid is `N / 2^LEVELS`, at least 8 steps).
const LEVELS: u32 = 3;

/// The coarsest grid of a sequence up to `n` steps and the refinements from it:
/// `(n / 2^L, L)` with the largest `L ≤ LEVELS` that keeps 8 steps (`None` under 16 steps).
fn coarsest_grid(n: usize) -> Option<(usize, u32)> {
    let levels = (1..=LEVELS).rev().find(|&l| n >> l >= 8)?;
    Some((n >> levels, levels))
}

/// `log₁₀ s` where the terminal-weight path starts: far enough below 1 that the first solve
/// is a small perturbation of the free motion (one decade is worth about one stage).
const PATH_START: f64 = -8.0;

/// The step control of the terminal-weight path in `log₁₀ s`.
const PATH_STEPS: ContinuationOptions = ContinuationOptions {
    initial_step: 0.5,
    min_step: 1.0 / 64.0,
    max_step: 4.0,
    growth: 1.5,
    shrink: 0.5,
    max_stages: 64,
};

/// What the attempts so far found: the best solution (a minimum, else a saddle), the other
/// extremals and the iterations of the attempts that did not give the best.
struct Outcome<const D: usize, const M: usize> {
    first: Result<Solution<D, M>, SolveError>,
    others: Vec<Solution<D, M>>,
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
        let Ok(mut new) = attempt else {
            self.spent += iterations(&attempt);
            return;
        };
        new.start = start;
        self.spent += new.iterations() + new.failed_iterations;
        if self
            .first
            .as_ref()
            .is_ok_and(|old| old.is_same_extremal(&new))
        {
            // Found again: the first start that reached it keeps it.
            return;
        }
        if self.improved_by(&new) {
            let old = core::mem::replace(&mut self.first, Ok(new));
            // The iterations of the best are its own, not spent on others; the old best's are.
            self.spent += iterations(&old);
            if let Ok(best) = &self.first {
                self.spent -= best.iterations() + best.failed_iterations;
            }
            if let Ok(old) = old {
                self.keep(old);
            }
        } else {
            self.keep(new);
        }
    }

    /// Keeps `sol` among the other extremals unless it is one already found.
    fn keep(&mut self, sol: Solution<D, M>) {
        let known = |s: &Solution<D, M>| s.is_same_extremal(&sol);
        if !(self.first.as_ref().is_ok_and(known) || self.others.iter().any(known)) {
            self.others.push(sol);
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
        let others = self.others;
        self.first.map(|mut sol| {
            sol.failed_iterations += self.spent;
            sol.other_extremals = others
                .iter()
                .map(|s| OtherExtremal {
                    start: s.start,
                    cost: s.cost(),
                    extremal: s.certificate().extremal,
                })
                .collect();
            sol.other_extremals
                .sort_by(|a, b| a.cost.total_cmp(&b.cost));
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
        let mut outcome = Outcome {
            first,
            others: Vec::new(),
            spent: 0,
        };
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
        if default_guess {
            self.terminal_weight_path(&mut outcome);
        }
        outcome.finish()
    }

    /// Offers the end of the terminal-weight path (see the module documentation), unless no
    /// component of the final state is free or the terminal cost leaves the uncontrolled
    /// motion as it is. The path is followed on the coarsest grid of grid sequencing, and
    /// refined to the problem's grid only where it found what the other attempts did not:
    /// a solution after failures or saddles, or one cheaper by more than the coarse grid's
    /// error can explain (1 %).
    fn terminal_weight_path(&mut self, outcome: &mut Outcome<D, M>) {
        let n = self.problem.steps;
        let (coarsest, levels) = coarsest_grid(n).unwrap_or((n, 0));
        if levels == 0 && !self.problem.is_uniform() {
            // The free motion is simulated on uniform grids only.
            return;
        }
        let Some(free_motion) = self.free_motion(coarsest) else {
            return;
        };
        let mut coarse = self.problem;
        coarse = coarse.with_steps(coarsest);
        let (mut stages, mut spent) = (0, 0);
        // Every stage solves in a copy of the last converged workspace (a stage that fails
        // leaves it as it was); only the end of the path becomes a `Solution`.
        let mut last = None;
        let path = follow(PATH_START, 0.0, PATH_STEPS, |(x, _), previous| {
            stages += 1;
            let mut attempt = self.attempt(Guess::Interpolate, false);
            attempt.problem = coarse;
            attempt.problem.fin.cost_scale = if x < 0.0 { libm::pow(10.0, x) } else { 1.0 };
            let report = match previous {
                Some(ws) => {
                    let mut ws: FullDiscretisation<D> = Clone::clone(ws);
                    attempt.warm_start_in(&mut ws).map(|r| (r, ws))
                }
                None => {
                    attempt.guess = Guess::States(free_motion.clone());
                    let mut ws = FullDiscretisation::new(&coarse);
                    attempt.solve_in(&mut ws).map(|r| (r, ws))
                }
            };
            spent += iterations_of(&report);
            report.map(|(report, ws)| {
                last = Some(report);
                ws
            })
        });
        let start = Start::TerminalWeightPath { stages };
        // The stages that failed are spent; why the path stopped is not the problem's error
        // (the first attempt's is).
        let (Ok(mut ws), Some(report)) = (path, last) else {
            outcome.spent += spent;
            return;
        };
        let Ok(mut end) = ws.solution(&coarse, &report) else {
            outcome.spent += spent;
            return;
        };
        end.failed_iterations += spent - end.iterations();
        let news = match &outcome.first {
            Ok(best) => {
                is_saddle(best) && !is_saddle(&end)
                    || end.cost() < best.cost() - 1e-2 * best.cost().abs()
            }
            Err(_) => true,
        };
        if levels == 0 {
            outcome.offer(Ok(end), start);
        } else if news {
            let refined = self.refine(end, levels);
            outcome.offer(refined, start);
        } else {
            outcome.spent += end.iterations() + end.failed_iterations;
        }
    }

    /// The nodes of the uncontrolled motion from the initial state on a grid of `steps`
    /// steps (with `λ = 0`), if some free component of the final state is pulled by the
    /// terminal cost there.
    fn free_motion(&self, steps: usize) -> Option<Vec<State<D>>> {
        let problem = &self.problem;
        let fin = &problem.fin;
        if !(self.terminal_path && fin.has_free_component()) {
            return None;
        }
        let mut nodes = Vec::with_capacity(steps + 1);
        let start = (problem.initial.q0, problem.initial.v0);
        let no_control = |_| nalgebra::SVector::<f64, M>::zeros();
        let visit =
            |_, _, q: &Vector<D>, _: &Vector<D>| nodes.push(State::new(*q, Vector::zeros()));
        let (q, v) = simulate(
            problem.model,
            start,
            problem.horizon,
            steps,
            no_control,
            visit,
        )
        .ok()?;
        let phi = fin.terminal_jet(problem.model, &q, &v);
        let (q_free, v_free) = fin.free_components();
        let pulled = (0..D)
            .any(|i| (q_free[i] && phi.grad[0][i] != 0.0) || (v_free[i] && phi.grad[1][i] != 0.0));
        pulled.then_some(nodes)
    }

    /// Grid sequencing from the coarsest grid (none for grids under 16 steps).
    fn grid_sequence(&mut self) -> Option<(Result<Solution<D, M>, SolveError>, Start)> {
        let (coarsest, levels) = coarsest_grid(self.problem.steps)?;
        let mut coarse = self.attempt(Guess::Interpolate, self.options.inertia_control);
        (coarse.problem, coarse.fallbacks) = (coarse.problem.with_steps(coarsest), true);
        let sol = coarse.solve().ok()?;
        let sol = self.refine(sol, levels);
        let levels = levels as usize;
        Some((sol, Start::GridSequencing { coarsest, levels }))
    }

    /// From `coarse`, a solution on the grid `N / 2^levels`, to the problem's grid by
    /// doubling, each grid warm-started from the last (inertia-controlled where plain Newton
    /// fails); the iterations on the coarser grids count as failed iterations.
    fn refine(
        &mut self,
        coarse: Solution<D, M>,
        levels: u32,
    ) -> Result<Solution<D, M>, SolveError> {
        let n = self.problem.steps;
        let mut sol = Ok(coarse);
        let mut spent = 0;
        for level in (0..levels).rev() {
            let previous = sol?;
            spent += previous.iterations() + previous.failed_iterations;
            let mut finer = self.attempt(Guess::Solution(&previous), false);
            finer.problem = finer.problem.with_steps(n >> level);
            sol = finer.solve_from_guess();
            if sol.is_err() {
                let mut again = self.attempt(Guess::Solution(&previous), true);
                again.problem = again.problem.with_steps(n >> level);
                sol = again.solve_from_guess();
            }
        }
        sol.map(|mut sol| {
            sol.failed_iterations += spent;
            sol
        })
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
            terminal_path: false,
            nodes_at_switches: false,
            error_estimate: false,
        }
    }
}

fn is_saddle<const D: usize, const M: usize>(sol: &Solution<D, M>) -> bool {
    matches!(sol.certificate().extremal, crate::Extremal::Saddle { .. })
}

/// Newton iterations of a solve in a workspace (0 for errors without a count).
fn iterations_of<W>(r: &Result<(SolveReport, W), SolveError>) -> usize {
    match r {
        Ok((report, _)) => report.iterations,
        Err(e) => error_iterations(e),
    }
}

/// Newton iterations an attempt took (0 for errors without a count).
fn iterations<const D: usize, const M: usize>(r: &Result<Solution<D, M>, SolveError>) -> usize {
    match r {
        Ok(sol) => sol.iterations() + sol.failed_iterations,
        Err(e) => error_iterations(e),
    }
}

/// Newton iterations a failed solve took (0 for errors without a count).
fn error_iterations(e: &SolveError) -> usize {
    match e {
        SolveError::NotConverged { iterations, .. } => *iterations,
        SolveError::SingularJacobian { iteration, .. }
        | SolveError::NonFiniteResidual { iteration, .. }
        | SolveError::Model { iteration, .. } => *iteration,
        _ => 0,
    }
}
