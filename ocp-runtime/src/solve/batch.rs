//! Many solves at once: a batch of problems on a pool of worker threads, with warm starts
//! along chains of neighbouring problems (the rows of a parameter sweep).
//!
//! The pool is `std::thread::scope` and one atomic counter that hands out chains. A job here
//! is a whole Newton solve (a millisecond or more), so claiming work through one shared
//! counter costs nothing measurable beside it, and scoped threads let the jobs borrow the
//! caller's models and data. A work-stealing pool such as rayon pays off for fine-grained
//! tasks; for coarse-grained solves it would only lengthen the dependency tree.
//!
//! Results come back in input order (result `i` belongs to job `i`) whatever the number of
//! threads, and they do not depend on it: a job's solve sees only its own problem and, in a
//! chain, the solutions before it in that chain, which one worker computes in order.

use std::num::NonZeroUsize;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::thread;

use crate::certificate::Extremal;
use crate::error::SolveError;
use crate::full::FullDiscretisation;
use crate::guess::Guess;
use crate::solution::Solution;
use crate::system::System;

use super::workspace::sealed::Driven;
use super::{Solver, Workspace};

/// The outcome of one job of a batch.
pub type BatchResult<const D: usize, const M: usize> = Result<Solution<D, M>, SolveError>;

/// How a batch of solves runs: the number of worker threads and the length of the warm-start
/// chains. Each job gives a [`Problem`](crate::Problem) (solved with the defaults) or a
/// [`Solver`] with its own settings.
///
/// ```
/// use ocp::models::DoubleIntegrator;
/// use ocp::{Batch, Final, Problem};
///
/// // q̈ = u from rest at 0 to rest at x in T = 1: J = 6 x².
/// let model = DoubleIntegrator { weight: 0.0, q_target: [0.0], v_target: [0.0] };
/// let targets: Vec<f64> = (1..=6).map(f64::from).collect();
/// let results = Batch::new(0) // all available threads
///     .chains(3) // jobs 0–2 and 3–5: each warm-starts from the one before it
///     .solve(&targets, |&&x| {
///         Problem::new(&model, 1.0, 50)
///             .initial([0.0], [0.0])
///             .final_conditions(Final::fixed([x], [0.0]))
///     });
/// for (x, result) in targets.iter().zip(&results) {
///     let cost = result.as_ref().map_err(Clone::clone)?.cost();
///     assert!((cost - 6.0 * x * x).abs() < 1e-3 * cost);
/// }
/// # Ok::<(), ocp::SolveError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Batch {
    threads: usize,
    chain: usize,
    stack_size: Option<usize>,
}

impl Batch {
    /// A batch on `threads` worker threads (0: [`thread::available_parallelism`]); the jobs
    /// are independent (chains of length 1).
    pub fn new(threads: usize) -> Self {
        Self {
            threads,
            chain: 1,
            stack_size: None,
        }
    }

    /// Consecutive runs of `length` jobs form a chain (the last one may be shorter): one
    /// worker solves a chain in order, and every job after the first starts from the latest
    /// converged solution of its chain ([`Guess::Solution`]), or from the job's own guess
    /// (with the fallbacks of [`Solver::solve`] if it has them) if that solve fails or no job
    /// of the chain has converged yet; when both fail, the job's result is the error from the
    /// job's own guess. Chains are
    /// distributed over the threads. `length` 0 or 1: independent jobs.
    pub fn chains(mut self, length: usize) -> Self {
        self.chain = length.max(1);
        self
    }

    /// The stack size of the spawned workers in bytes (default: the standard library's,
    /// 2 MiB unless `RUST_MIN_STACK` says otherwise; the calling thread is a worker too). Below
    /// [`Batch::MIN_STACK_SIZE`] every job fails with [`SolveError::InvalidProblem`] (a worker
    /// that overflows its stack aborts the process).
    pub fn stack_size(mut self, bytes: usize) -> Self {
        self.stack_size = Some(bytes);
        self
    }

    /// The smallest stack size [`Batch::stack_size`] accepts: 256 KiB, several times what a
    /// solve of the largest models in the repository uses.
    pub const MIN_STACK_SIZE: usize = 256 * 1024;

    /// The error of every job when the stack size is below [`Self::MIN_STACK_SIZE`].
    fn stack_error(&self) -> Option<SolveError> {
        let small = self.stack_size.is_some_and(|b| b < Self::MIN_STACK_SIZE);
        small.then_some(SolveError::InvalidProblem {
            reason: "the batch's stack size is below Batch::MIN_STACK_SIZE (256 KiB)",
        })
    }

    /// The number of workers a batch of `jobs` jobs runs on: the requested threads (all
    /// available ones for 0), at most one per chain, at least one.
    pub fn workers(&self, jobs: usize) -> usize {
        let threads = match self.threads {
            0 => thread::available_parallelism().map_or(1, NonZeroUsize::get),
            n => n,
        };
        threads.min(jobs.div_ceil(self.chain)).max(1)
    }

    /// Solves the problem `problem(&job)` of every job (a [`Problem`](crate::Problem) or a
    /// configured [`Solver`]), by Newton on the full discretisation as [`Solver::solve`]
    /// does, and returns the outcomes in the order of `jobs`. Each worker keeps one
    /// [`FullDiscretisation`] and reuses it while it [fits](Workspace::fits) the jobs.
    ///
    /// The closure runs on the worker threads, so it and the jobs are shared between them
    /// (`Sync`; a model the problems borrow must be `Sync`). The problems may borrow what
    /// outlives the call: the models, and the jobs themselves when they are references (the
    /// items of `&[T]`). If the closure or a model function panics, the panic reaches the
    /// caller once the other workers have stopped (they finish the chain they are on and take
    /// no new one); the results of the other jobs are lost with it.
    pub fn solve<'a, J, S, P, F, const D: usize, const M: usize>(
        &self,
        jobs: impl IntoIterator<Item = J>,
        problem: F,
    ) -> Vec<BatchResult<D, M>>
    where
        J: Sync,
        S: System<D, M> + 'a,
        P: Into<Solver<'a, S, D, M>>,
        F: Fn(&J) -> P + Sync,
    {
        let jobs: Vec<J> = jobs.into_iter().collect();
        if let Some(e) = self.stack_error() {
            return jobs.iter().map(|_| Err(e.clone())).collect();
        }
        let chains: Vec<&[J]> = jobs.chunks(self.chain).collect();
        let mut done = self.run_chains(&chains, &problem);
        // Every chain index was claimed exactly once: sorting restores the input order.
        done.sort_unstable_by_key(|(index, _)| *index);
        done.into_iter().flat_map(|(_, results)| results).collect()
    }

    /// Solves every chain on the pool; returns `(chain index, its results)` in any order.
    fn run_chains<'a, J, S, P, F, const D: usize, const M: usize>(
        &self,
        chains: &[&[J]],
        problem: &F,
    ) -> Vec<(usize, Vec<BatchResult<D, M>>)>
    where
        J: Sync,
        S: System<D, M> + 'a,
        P: Into<Solver<'a, S, D, M>>,
        F: Fn(&J) -> P + Sync,
    {
        let workers = self.workers(chains.iter().map(|c| c.len()).sum());
        self.pool(
            chains,
            workers,
            |workspace: &mut Option<FullDiscretisation<D>>, chain| {
                self.solve_chain(chain, problem, workspace)
            },
        )
    }

    /// `work(state, item)` for every item on `workers` threads (the calling one included),
    /// each thread with its own `state` (starting from `W::default()`); returns
    /// `(item index, result)` in any order.
    fn pool<T, R, W>(
        &self,
        items: &[T],
        workers: usize,
        work: impl Fn(&mut W, &T) -> R + Sync,
    ) -> Vec<(usize, R)>
    where
        T: Sync,
        R: Send,
        W: Default,
    {
        let next = AtomicUsize::new(0);
        let abort = AtomicBool::new(false);
        let worker = || {
            let _guard = AbortOnPanic(&abort);
            let mut state = W::default();
            let mut done = Vec::new();
            while !abort.load(Ordering::Relaxed) {
                let index = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(index) else {
                    break;
                };
                done.push((index, work(&mut state, item)));
            }
            done
        };
        if workers <= 1 {
            return worker();
        }
        thread::scope(|scope| {
            // A worker that cannot be spawned is no loss of work: the others, and the
            // calling thread, claim its items. (`worker` only borrows, so each thread gets a
            // copy of it.)
            let handles: Vec<_> = (1..workers)
                .filter_map(|i| self.builder(i).spawn_scoped(scope, worker).ok())
                .collect();
            let mut done = worker();
            for handle in handles {
                match handle.join() {
                    Ok(more) => done.extend(more),
                    Err(panic) => std::panic::resume_unwind(panic),
                }
            }
            done
        })
    }

    /// Multi-start: solves the problem of `solver()` (a [`Problem`](crate::Problem) or a
    /// configured [`Solver`]) from every guess, as [`Solver::solve`] does (with its
    /// fallbacks unless the solver turns them off), on the pool, and sorts what they reach
    /// into distinct extremals (the same nodes to 10⁻⁶ relative, the same certificate); the best
    /// is the certified minimum of least cost (or, without one, the solution of least cost).
    /// Deterministic: the outcome does not depend on the number of threads.
    pub fn multi_start<'a, S, P, F, const D: usize, const M: usize>(
        &self,
        solver: F,
        guesses: &[Guess<'a, D, M>],
    ) -> MultiStart<D, M>
    where
        S: System<D, M> + 'a,
        P: Into<Solver<'a, S, D, M>>,
        F: Fn() -> P + Sync,
    {
        if let Some(e) = self.stack_error() {
            return MultiStart::from_outcomes(guesses.iter().map(|_| Err(e.clone())));
        }
        let workers = self.workers(guesses.len()).min(guesses.len()).max(1);
        let mut done = self.pool(guesses, workers, |_: &mut (), guess| {
            solver().into().initial_guess(guess.clone()).solve()
        });
        done.sort_unstable_by_key(|(index, _)| *index);
        MultiStart::from_outcomes(done.into_iter().map(|(_, r)| r))
    }

    /// The builder of spawned worker `index`.
    fn builder(&self, index: usize) -> thread::Builder {
        let builder = thread::Builder::new().name(format!("ocp-batch-{index}"));
        match self.stack_size {
            Some(bytes) => builder.stack_size(bytes),
            None => builder,
        }
    }

    /// The jobs of one chain, in order, each warm-started from the latest converged solution
    /// before it and solved again from its own guess if that fails.
    fn solve_chain<'a, J, S, P, F, const D: usize, const M: usize>(
        &self,
        chain: &[J],
        problem: &F,
        workspace: &mut Option<FullDiscretisation<D>>,
    ) -> Vec<BatchResult<D, M>>
    where
        S: System<D, M> + 'a,
        P: Into<Solver<'a, S, D, M>>,
        F: Fn(&J) -> P,
    {
        let mut results: Vec<BatchResult<D, M>> = Vec::with_capacity(chain.len());
        let mut latest: Option<usize> = None;
        for job in chain {
            let mut solver: Solver<'a, S, D, M> = problem(job).into();
            let previous = latest.and_then(|i| results[i].as_ref().ok());
            let warm = previous.map(|sol| {
                let inertia_control = solver.options.inertia_control;
                solve_reusing(
                    &mut solver.attempt(Guess::Solution(sol), inertia_control),
                    workspace,
                )
            });
            let result = match warm {
                Some(Ok(sol)) => Ok(sol),
                _ => {
                    let first = solve_reusing(&mut solver, workspace);
                    solver.fall_back(first)
                }
            };
            if result.is_ok() {
                latest = Some(results.len());
            }
            results.push(result);
        }
        results
    }
}

/// One solve from the solver's guess (no fallbacks) in the worker's workspace, made anew
/// only when the problem does not fit the one it holds. A free final time is a sequence of
/// solves on other horizons, made by `Solver::solve` itself.
fn solve_reusing<S: System<D, M>, const D: usize, const M: usize>(
    solver: &mut Solver<'_, S, D, M>,
    workspace: &mut Option<FullDiscretisation<D>>,
) -> BatchResult<D, M> {
    // An invalid problem is reported before a workspace is made for it.
    solver.validate()?;
    let problem = solver.problem;
    if problem.free_time.is_some() {
        return solver.solve();
    }
    if workspace
        .as_ref()
        .is_some_and(|ws| ws.fits(&problem).is_err())
    {
        *workspace = None;
    }
    let ws = workspace.get_or_insert_with(|| FullDiscretisation::new(&problem));
    let report = solver.solve_in(ws)?;
    ws.solution(&problem, &report)
}

/// What a multi-start found ([`Batch::multi_start`]).
#[derive(Clone, Debug)]
pub struct MultiStart<const D: usize, const M: usize> {
    /// The certified minimum of least cost, else the solution of least cost (`None` when no
    /// guess converged).
    pub best: Option<Solution<D, M>>,
    /// The distinct extremals reached, by increasing cost.
    pub extremals: Vec<ExtremalFound>,
    /// The guesses that failed, each with its error (an invalid problem fails every guess
    /// with the same [`SolveError::InvalidProblem`]).
    pub failures: Vec<GuessFailed>,
}

/// One extremal a multi-start reached.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtremalFound {
    /// Its cost.
    pub cost: f64,
    /// Its second-order verdict.
    pub extremal: Extremal,
    /// How many guesses reached it.
    pub count: usize,
    /// The first guess (index) that reached it.
    pub first_guess: usize,
}

/// A guess of a multi-start whose solve failed.
#[derive(Clone, Debug, PartialEq)]
pub struct GuessFailed {
    /// Its index in the guesses.
    pub guess: usize,
    /// Why.
    pub error: SolveError,
}

impl<const D: usize, const M: usize> MultiStart<D, M> {
    fn from_outcomes(outcomes: impl Iterator<Item = BatchResult<D, M>>) -> Self {
        let mut found = Self {
            best: None,
            extremals: Vec::new(),
            failures: Vec::new(),
        };
        // One solution of each extremal found, in the order of `found.extremals`.
        let mut representatives: Vec<Solution<D, M>> = Vec::new();
        for (guess, outcome) in outcomes.enumerate() {
            let sol = match outcome {
                Ok(sol) => sol,
                Err(error) => {
                    found.failures.push(GuessFailed { guess, error });
                    continue;
                }
            };
            match representatives
                .iter()
                .position(|r| r.is_same_extremal(&sol))
            {
                Some(i) => found.extremals[i].count += 1,
                None => {
                    found.extremals.push(ExtremalFound {
                        cost: sol.cost(),
                        extremal: sol.certificate().extremal,
                        count: 1,
                        first_guess: guess,
                    });
                    representatives.push(sol.clone());
                }
            }
            let rank = |s: &Solution<D, M>| (!s.certificate().is_minimum(), s.cost());
            if found.best.as_ref().is_none_or(|b| rank(&sol) < rank(b)) {
                found.best = Some(sol);
            }
        }
        found.extremals.sort_by(|a, b| a.cost.total_cmp(&b.cost));
        found
    }
}

/// Tells the other workers to take no new chain when the worker holding it unwinds.
struct AbortOnPanic<'a>(&'a AtomicBool);

impl Drop for AbortOnPanic<'_> {
    fn drop(&mut self) {
        if thread::panicking() {
            self.0.store(true, Ordering::Relaxed);
        }
    }
}
