//! Continuation (homotopy) in a problem parameter: re-solve along a path `s: from → to`,
//! each solve warm-started from the previous solution, with step-size control when a solve
//! fails.

use crate::error::SolveError;
use crate::solution::Solution;

/// Step-size control of [`continuation`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContinuationOptions {
    /// First step in the parameter (its sign is taken from `to − from`).
    pub initial_step: f64,
    /// Smallest step before giving up.
    pub min_step: f64,
    /// Largest step.
    pub max_step: f64,
    /// Factor on the step after a success.
    pub growth: f64,
    /// Factor on the step after a failure.
    pub shrink: f64,
    /// Most solves attempted before giving up (default 10 000).
    pub max_stages: usize,
}

impl Default for ContinuationOptions {
    fn default() -> Self {
        Self {
            initial_step: 0.25,
            min_step: 1e-4,
            max_step: f64::INFINITY,
            growth: 1.5,
            shrink: 0.5,
            max_stages: 10_000,
        }
    }
}

impl ContinuationOptions {
    /// Whether the step control can terminate: `0 < min_step ≤ initial_step`, `max_step ≥
    /// min_step`, `growth ≥ 1` and finite, `0 < shrink < 1`, all of them numbers.
    fn check(&self) -> Result<(), &'static str> {
        let ok = self.min_step > 0.0
            && self.min_step.is_finite()
            && self.initial_step.is_finite()
            && self.initial_step.abs() >= self.min_step
            && self.max_step >= self.min_step
            && self.growth >= 1.0
            && self.growth.is_finite()
            && self.shrink > 0.0
            && self.shrink < 1.0;
        if ok {
            Ok(())
        } else {
            Err(
                "continuation needs 0 < min_step ≤ |initial_step| (finite), max_step ≥ min_step, \
                 finite growth ≥ 1 and 0 < shrink < 1",
            )
        }
    }
}

/// One attempted stage, as reported to the observer.
#[derive(Clone, Debug, PartialEq)]
pub struct Stage {
    /// Parameter value tried.
    pub parameter: f64,
    /// Step taken from the last accepted value.
    pub step: f64,
    /// Newton iterations and cost on success, the error on failure.
    pub outcome: Result<(usize, f64), SolveError>,
}

/// Why a continuation stopped short.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ContinuationError {
    /// The path or the step control is malformed (caught before any solve).
    #[error("invalid continuation: {reason}")]
    InvalidOptions {
        /// What is wrong.
        reason: &'static str,
    },
    /// The stage limit was reached before the end of the path.
    #[error("continuation reached parameter {reached} after {stages} solves, not the end")]
    TooManyStages {
        /// Last parameter value that solved.
        reached: f64,
        /// Solves attempted.
        stages: usize,
    },
    /// The solve at the start of the path failed.
    #[error("the start of the path (parameter {parameter}) did not solve: {source}")]
    Start {
        /// Start value.
        parameter: f64,
        /// Why.
        source: SolveError,
    },
    /// The step shrank below the minimum.
    #[error("continuation stalled at parameter {reached} (step below {min_step}): {source}")]
    Stalled {
        /// Last parameter value that solved.
        reached: f64,
        /// The minimum step.
        min_step: f64,
        /// The last failure.
        source: SolveError,
    },
}

/// Follows the path `from → to`: `solve(s, previous)` solves the problem at parameter `s`,
/// warm-started from `previous` (None at the start). After a success the step grows by
/// `growth` (up to `max_step`), after a failure it shrinks by `shrink` and the stage is
/// retried from the last solution. Every attempt is reported to `observe`.
///
/// ```
/// use ocp::models::DoubleIntegrator;
/// use ocp::{ContinuationOptions, Final, Guess, Problem, continuation};
///
/// // Move the target of q̈ = u from 1 to 2, each solve warm-started from the last.
/// let model = DoubleIntegrator { weight: 0.0, q_target: [0.0], v_target: [0.0] };
/// let sol = continuation(
///     1.0,
///     2.0,
///     ContinuationOptions::default(),
///     |target, previous| {
///         let problem = Problem::new(&model, 1.0, 50)
///             .initial([0.0], [0.0])
///             .final_conditions(Final::fixed([target], [0.0]));
///         match previous {
///             Some(sol) => problem.solver().initial_guess(Guess::Solution(sol)).solve(),
///             None => problem.solve(),
///         }
///     },
///     |_| {},
/// )?;
/// assert!((sol.q(50)[0] - 2.0).abs() < 1e-12);
/// # Ok::<(), ocp::ContinuationError>(())
/// ```
///
/// # Errors
/// [`ContinuationError::InvalidOptions`] for a non-finite end or unusable step control, the
/// failure of the first solve, a step below `min_step`, or `max_stages` solves without reaching
/// `to`.
pub fn continuation<const D: usize, const M: usize>(
    from: f64,
    to: f64,
    options: ContinuationOptions,
    mut solve: impl FnMut(f64, Option<&Solution<D, M>>) -> Result<Solution<D, M>, SolveError>,
    mut observe: impl FnMut(&Stage),
) -> Result<Solution<D, M>, ContinuationError> {
    follow(from, to, options, |stage, previous| {
        let outcome = solve(stage.0, previous);
        observe(&Stage {
            parameter: stage.0,
            step: stage.1,
            outcome: match &outcome {
                Ok(sol) => Ok((sol.iterations(), sol.cost())),
                Err(e) => Err(e.clone()),
            },
        });
        outcome
    })
}

/// The step control of [`continuation`] for any point `T` of a path: `solve((s, step),
/// previous)` solves at parameter `s`, `step` from the last accepted value (`previous`, `None`
/// at the start).
pub(crate) fn follow<T>(
    from: f64,
    to: f64,
    options: ContinuationOptions,
    mut solve: impl FnMut((f64, f64), Option<&T>) -> Result<T, SolveError>,
) -> Result<T, ContinuationError> {
    if !(from.is_finite() && to.is_finite()) {
        return Err(ContinuationError::InvalidOptions {
            reason: "the ends of the path must be finite",
        });
    }
    options
        .check()
        .map_err(|reason| ContinuationError::InvalidOptions { reason })?;
    let mut stages = 1;
    let mut current = solve((from, 0.0), None).map_err(|source| ContinuationError::Start {
        parameter: from,
        source,
    })?;
    let direction = if to >= from { 1.0 } else { -1.0 };
    let mut s = from;
    let mut step = options.initial_step.abs().min(options.max_step);
    while (to - s) * direction > 0.0 {
        let next = if (to - s) * direction <= step {
            to
        } else {
            s + direction * step
        };
        let taken = (next - s).abs();
        if stages >= options.max_stages {
            return Err(ContinuationError::TooManyStages { reached: s, stages });
        }
        if taken == 0.0 {
            // The step is below the resolution of the parameter: no progress is possible.
            return Err(ContinuationError::InvalidOptions {
                reason: "the step is below the floating-point resolution of the parameter",
            });
        }
        stages += 1;
        match solve((next, taken), Some(&current)) {
            Ok(sol) => {
                current = sol;
                s = next;
                step = (step * options.growth).min(options.max_step);
            }
            Err(source) => {
                step = taken * options.shrink;
                if step < options.min_step {
                    return Err(ContinuationError::Stalled {
                        reached: s,
                        min_step: options.min_step,
                        source,
                    });
                }
            }
        }
    }
    Ok(current)
}
