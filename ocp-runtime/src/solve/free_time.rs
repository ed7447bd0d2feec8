//! A free final time (MATH.md §14): `J = w·T + …` with `T` unknown. With `h = T/N` the
//! discrete action is stationary in `h` where `Σ_k ∂L_d/∂h + N w = 0`; at fixed nodes
//! `∂L_d/∂h = −Σ_i w_i E_i`, `E = L_ẏ·ẏ − L` the energy at the quadrature nodes (the step
//! action is `h Σ_i w_i L(Y(c_i), Y'(c_i)/h)`; the interior stages are stationary, so they
//! do not count). The condition reads: the mean discrete energy `Ē(T)` equals `w`.
//!
//! The search for that `T` is a secant iteration on `g(T) = w − Ē(T)`, each step a
//! fixed-horizon solve warm-started from the last (resampled in `t/T`), kept inside a bracket
//! once one is found and inside `[min, max]`: `T` stays positive, away from the mirrored root
//! `h < 0` of the discrete equations.

use crate::error::SolveError;
use crate::guess::Guess;
use crate::problem::{FreeTime, Problem};
use crate::solution::Solution;
use crate::system::System;

use super::Solver;

/// Fixed-horizon solves a free final time may take.
const MAX_SOLVES: usize = 60;

/// `Ē(T)`: the energy `E = L_ẏ·ẏ − L` at the quadrature nodes of every step of `sol`, weighted
/// by the quadrature and averaged over the steps.
fn mean_energy<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    sol: &Solution<D, M>,
) -> Result<f64, SolveError> {
    let disc = problem.discretisation();
    let n = problem.steps();
    let mut total = 0.0;
    for k in 0..n {
        let step = disc.at_step(k);
        for &(c, w) in problem.scheme.nodes() {
            let (y, ydot) = sol.step_polynomial(k, c);
            let (l, _, lw) = step
                .model_at(c)
                .lagrangian_gradient(&y, &ydot)
                .map_err(|source| SolveError::Model {
                    iteration: sol.iterations(),
                    node: k,
                    source,
                })?;
            total += w * (lw.dot(&ydot) - l);
        }
    }
    Ok(total / n as f64)
}

/// One point of the search: `T`, `g(T)` and the solution there.
struct Point<const D: usize, const M: usize> {
    horizon: f64,
    gap: f64,
    sol: Solution<D, M>,
}

impl<S: System<D, M>, const D: usize, const M: usize> Solver<'_, S, D, M> {
    /// Solves a problem with a free final time: the first horizon as [`Solver::solve`] would
    /// (guess, fallbacks), then the secant search on `T`.
    pub(crate) fn solve_free_time(&mut self, free: FreeTime) -> Result<Solution<D, M>, SolveError> {
        let w = free.weight;
        let mut current = self.first_point(&free)?;
        let fixed = self
            .problem
            .with_fixed_horizon()
            .with_horizon(current.horizon);
        // A first step exact where Ē ∝ T⁻⁴ (rest-to-rest manoeuvres of a double integrator),
        // clamped to a factor 4 otherwise. Where the energy is not positive, g = dJ/dT ≥ w > 0:
        // J grows with T, and the horizon is halved.
        let energy = w - current.gap;
        let factor = if energy > 0.0 {
            libm::pow(energy / w, 0.25)
        } else {
            0.5
        };
        let mut next = clamp(current.horizon * factor.clamp(0.25, 4.0), &free);
        // Two horizons where g has opposite signs, once the search has seen them, and the
        // nearest horizon where a solve failed (too short for bounded controls, typically).
        let mut bracket: Option<[(f64, f64); 2]> = None;
        let mut failed: Option<f64> = None;
        for solves in 2..=MAX_SOLVES {
            if current.gap.abs() <= 1e-12 * w || next == current.horizon {
                return Ok(finish(current, w, solves - 1));
            }
            let point = self.stage(fixed, &current, next, (w, &mut failed))?;
            let new = (point.horizon, point.gap);
            bracket = match bracket {
                Some([a, b]) if a.1.signum() == new.1.signum() => Some([new, b]),
                Some([a, _]) => Some([a, new]),
                None if current.gap.signum() != new.1.signum() => {
                    Some([(current.horizon, current.gap), new])
                }
                None => None,
            };
            let secant = secant(&current, &point, w);
            next = match bracket {
                Some([a, b]) => {
                    let (lo, hi) = (a.0.min(b.0), a.0.max(b.0));
                    if secant > lo && secant < hi {
                        secant
                    } else {
                        0.5 * (lo + hi)
                    }
                }
                None if secant.is_finite() => {
                    secant.clamp(0.25 * point.horizon, 4.0 * point.horizon)
                }
                // g = dJ/dT did not change: downhill in J, by a factor 2.
                None if point.gap > 0.0 => 0.5 * point.horizon,
                None => 2.0 * point.horizon,
            };
            next = clamp(next, &free);
            if let Some(f) = failed {
                // Not past (or onto) a horizon that failed: halfway to it at most.
                if (next - point.horizon) * (f - point.horizon) > 0.0
                    && (next - point.horizon).abs() >= 0.5 * (f - point.horizon).abs()
                {
                    next = point.horizon + 0.5 * (f - point.horizon);
                }
            }
            // The secant converges superlinearly: a step this small is the error of T (and J,
            // stationary in T, moves by its square).
            if (next - point.horizon).abs() <= 1e-11 * point.horizon {
                next = point.horizon;
            }
            current = point;
        }
        Err(SolveError::NotConverged {
            iterations: MAX_SOLVES,
            residual: current.gap.abs(),
            last_iterate: crate::error::Iterate::new([current.horizon].into_iter()),
        })
    }

    /// The first point of the search: the problem's horizon solved as [`Solver::solve`]
    /// would (guess, fallbacks). A first horizon too short for bounded controls has no
    /// solution: longer ones are tried (doubling, within the bounds, up to 16 times the
    /// first) before the error is returned.
    fn first_point(&mut self, free: &FreeTime) -> Result<Point<D, M>, SolveError> {
        let fixed = self.problem.with_fixed_horizon();
        let mut first = Solver {
            problem: fixed,
            guess: self.guess.clone(),
            options: self.options,
            observer: self.observer.as_deref_mut().map(|o| o as _),
            fallbacks: self.fallbacks,
            terminal_path: self.terminal_path,
            nodes_at_switches: false,
            error_estimate: false,
        };
        let mut horizon = fixed.horizon;
        loop {
            first.problem = fixed.with_horizon(horizon);
            match first.solve() {
                Ok(sol) => {
                    let gap = free.weight - mean_energy(&first.problem, &sol)?;
                    return Ok(Point { horizon, gap, sol });
                }
                Err(e @ SolveError::InvalidProblem { .. }) => return Err(e),
                Err(e) if 2.0 * horizon > free.max || horizon >= 16.0 * fixed.horizon => {
                    return Err(e);
                }
                Err(_) => horizon *= 2.0,
            }
        }
    }

    /// The fixed-horizon solve at `horizon`, warm-started from `from`; a quarter of the way
    /// there while it fails (up to 12 times: within 6e-8 of the step), recording in `failed`
    /// the nearest horizon that failed.
    fn stage(
        &mut self,
        fixed: Problem<'_, S, D, M>,
        from: &Point<D, M>,
        horizon: f64,
        (weight, failed): (f64, &mut Option<f64>),
    ) -> Result<Point<D, M>, SolveError> {
        let mut last = None;
        let mut step = horizon - from.horizon;
        for _ in 0..12 {
            let horizon = from.horizon + step;
            let problem = fixed.with_horizon(horizon);
            let mut stage = self.attempt(Guess::Solution(&from.sol), self.options.inertia_control);
            stage.problem = problem;
            match stage.solve_from_guess() {
                Ok(sol) => {
                    let gap = weight - mean_energy(&problem, &sol)?;
                    return Ok(Point { horizon, gap, sol });
                }
                Err(e) => {
                    last = Some(e);
                    *failed = Some(horizon);
                }
            }
            step *= 0.25;
        }
        Err(last.unwrap_or(SolveError::InvalidProblem {
            reason: "the free final time found no horizon to solve on",
        }))
    }
}

/// The secant step from two points: on `ln Ē` against `ln T` where both energies are positive
/// (exact for a power law `Ē ∝ T⁻ᵖ`, the shape of rest-to-rest manoeuvres), on `g` against `T`
/// otherwise.
fn secant<const D: usize, const M: usize>(a: &Point<D, M>, b: &Point<D, M>, w: f64) -> f64 {
    let (ea, eb) = (w - a.gap, w - b.gap);
    if ea > 0.0 && eb > 0.0 {
        let (xa, xb) = (libm::log(a.horizon), libm::log(b.horizon));
        let (ra, rb) = (libm::log(ea / w), libm::log(eb / w));
        libm::exp(xb - rb * (xb - xa) / (rb - ra))
    } else {
        b.horizon - b.gap * (b.horizon - a.horizon) / (b.gap - a.gap)
    }
}

/// `T` within the bounds of the free final time, and positive.
fn clamp(horizon: f64, free: &FreeTime) -> f64 {
    horizon.clamp(free.min.max(f64::MIN_POSITIVE), free.max)
}

/// The solution of the search with its time cost `w T` and the number of solves.
fn finish<const D: usize, const M: usize>(
    point: Point<D, M>,
    w: f64,
    solves: usize,
) -> Solution<D, M> {
    let mut sol = point.sol;
    sol.time_cost = w * point.horizon;
    sol.final_time_solves = solves;
    sol
}
