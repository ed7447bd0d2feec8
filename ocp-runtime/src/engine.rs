//! The Newton engine: the one loop every driver (full discretisation, single and multiple
//! shooting) runs.
//!
//! A driver owns its unknowns `x`, its residual `F(x)` and its linear algebra, and offers four
//! operations ([`Driver`]): linearise and compute the direction `Δ = −F'(x)⁻¹F(x)`, put the
//! trial point `x + αΔ` in place with its residual, accept it. The engine owns everything
//! else: the iteration count, the residual history, the convergence test, the backtracking
//! line search, the observer, `NotConverged`, and the final polishing step.
//!
//! # Convergence
//!
//! With `r_i = |F_i(x)|` and the round-off floor of each row
//! `ε_i = ε Σ_j |∂F_i/∂x_j| |x_j|` (what perturbing every unknown by one ulp does to the row;
//! it grows like `ε‖y‖/h` on fine grids, and with the size of a coordinate that is offset),
//! the solve stops when
//!
//! - `max_i r_i ≤ tol` ([`Termination::Tolerance`]; then, in the quadratic phase, one more
//!   full step is taken and kept if the residual stays within the tolerance), or
//! - every row satisfies `r_i ≤ tol + κ ε_i`, κ = 64, and the Newton correction changes no
//!   unknown by more than `tol + 10³ ε |x_j|` ([`Termination::RoundOff`]: the residual is as
//!   small as the arithmetic allows, and so is the step; also when a step from such a point no
//!   longer halves `‖F‖₂`), or
//! - a step no longer decreases `‖F‖₂` while every row satisfies `r_i ≤ tol + 16 κ ε_i`
//!   ([`Termination::Stagnation`]).
//!
//! A solve also gives up (`NotConverged`) after three consecutive line searches that end at
//! the smallest step without decreasing `‖F‖₂`.
//!
//! The residual rows are momenta and positions in the model's own units and do not depend on
//! an offset of a cyclic or decoupled coordinate, so neither does the test.

use crate::error::{Iterate, SolveError};

/// Multiple of the round-off floor within which a row counts as converged.
pub(crate) const FLOOR_FACTOR: f64 = 64.0;
/// The same for a step that no longer decreases the residual.
pub(crate) const STAGNATION_FACTOR: f64 = 16.0 * FLOOR_FACTOR;
/// The largest round-off floor of a shooting row, as a multiple of its integration floor
/// `ε √N (1 + ‖end‖∞)`. The floor `Σ_j |∂F_i/∂x_j||x_j|` of a shooting row grows with the
/// sensitivity of the end to the start, exponentially in the horizon where the extremals
/// diverge (a tracking cost over many time constants: 10²¹ over T = 50); past this cap a row
/// that no step can reduce further is not met, and the solve ends `NotConverged` instead of
/// returning an end that misses its conditions (the full discretisation has no such growth).
pub(crate) const SHOOTING_FLOOR_CAP: f64 = 1e3;

/// `floor` limited to [`SHOOTING_FLOOR_CAP`] times the integration floor `base`.
#[inline]
pub(crate) fn shooting_floor(floor: f64, base: f64) -> f64 {
    floor.min(SHOOTING_FLOOR_CAP * base)
}

/// Consecutive line searches without any decrease after which a solve gives up.
const FAILED_SEARCHES: usize = 3;
/// Residual-history entries a solve keeps (later iterations are counted, not stored).
pub const HISTORY: usize = 64;

/// One Newton iteration, as reported to an observer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterationReport {
    /// Iteration number (0-based).
    pub iteration: usize,
    /// Residual `‖F‖∞` before the step.
    pub residual: f64,
    /// Accepted line-search step length `α ∈ (0, 1]`.
    pub step_length: f64,
    /// `‖Δx‖∞` of the full Newton step.
    pub step_norm: f64,
}

/// Newton solver settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonOptions {
    /// Converged when `‖F‖∞` is at most this (default `1e-12`); see the round-off rule in
    /// [`Termination`].
    pub tolerance: f64,
    /// Iteration limit (default 100).
    pub max_iterations: usize,
    /// Smallest line-search step before the step is taken anyway (default `2⁻²⁰`).
    pub min_step: f64,
    /// Inertia-controlled steps (full discretisation): where the Hessian of the discrete
    /// action lacks the inertia of a minimum, its primal diagonal is shifted until it has it
    /// and the step is searched on the ℓ1 merit `cost + ν‖C‖₁` (MATH.md §9); elsewhere the
    /// plain Newton step. Default `false`.
    pub inertia_control: bool,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            max_iterations: 100,
            min_step: 1.0 / 1_048_576.0,
            inertia_control: false,
        }
    }
}

impl NewtonOptions {
    /// Whether the settings can terminate: positive finite tolerance, `min_step ∈ (0, 1]`.
    pub(crate) fn check(&self) -> Result<(), &'static str> {
        let tol_ok = self.tolerance > 0.0 && self.tolerance.is_finite();
        let step_ok = self.min_step > 0.0 && self.min_step <= 1.0;
        if tol_ok && step_ok {
            Ok(())
        } else {
            Err("tolerance must be positive and finite, min_step in (0, 1]")
        }
    }
}

/// Why a solve stopped successfully.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Termination {
    /// `‖F‖∞ ≤ tolerance`.
    #[default]
    Tolerance,
    /// Every residual row is within the tolerance plus a small multiple of its round-off
    /// floor `ε Σ_j |∂F_i/∂x_j||x_j|`: no iterate in floating point does measurably better.
    RoundOff,
    /// A Newton step no longer decreased the residual, which was within a larger multiple of
    /// the round-off floor.
    Stagnation,
}

/// The residual history of a solve: the first [`HISTORY`] entries, the last one and the count
/// (fixed size: no allocation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct History {
    entries: [f64; HISTORY],
    count: usize,
    last: f64,
}

impl Default for History {
    fn default() -> Self {
        Self {
            entries: [0.0; HISTORY],
            count: 0,
            last: f64::NAN,
        }
    }
}

impl History {
    fn clear(&mut self) {
        *self = Self::default();
    }

    fn record(&mut self, residual: f64) {
        if self.count < HISTORY {
            self.entries[self.count] = residual;
        }
        self.count += 1;
        self.last = residual;
    }

    /// The recorded residuals (at most [`HISTORY`]).
    pub fn entries(&self) -> &[f64] {
        &self.entries[..self.count.min(HISTORY)]
    }

    /// The residual of the last iterate (also past the stored entries).
    pub fn last(&self) -> f64 {
        self.last
    }
}

/// What a solve in a workspace reports (the solution stays in the workspace).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveReport {
    /// Newton iterations (simplified steps included).
    pub iterations: usize,
    /// Linearisations (Jacobian evaluations and factorisations) among them: the others are
    /// simplified Newton steps with the last factorisation.
    pub linearisations: usize,
    /// Final residual `‖F‖∞`.
    pub residual: f64,
    /// Which test stopped the solve.
    pub termination: Termination,
}

/// The linearisation at the current iterate.
pub(crate) struct Direction {
    /// `‖Δ‖∞`.
    pub step_norm: f64,
    /// `max_i (|F_i| − tol)⁺ / ε_i`: at most [`FLOOR_FACTOR`] when every row is within that
    /// many floors of the tolerance.
    pub floor_ratio: f64,
    /// `max_j |Δ_j| / (tol + 10³ ε |x_j|)`: at most 1 when the correction is at round-off
    /// (∞ when the residual is not at its floor, where it is not needed).
    pub step_ratio: f64,
    /// Whether the Hessian was shifted to the inertia of a minimum (then the step is searched
    /// on the merit function instead of `‖F‖₂`).
    pub regularised: bool,
}

impl Direction {
    /// From the solved correction `Δ`, the residual, the floors `Σ_j |J_ij||x_j|` of its rows
    /// and their scales (`None`: absolute), and the unknowns `x` with their scales (in the
    /// order of `Δ`).
    pub(crate) fn new(
        delta: &[f64],
        (residual, floor, scale): (&[f64], &[f64], Option<&[f64]>),
        unknowns: impl Iterator<Item = (f64, f64)>,
        tolerance: f64,
    ) -> Result<Self, SolveError> {
        let mut direction = Self::untested(delta)?;
        direction.floor_ratio = floor_ratio(residual, floor, scale, tolerance);
        // The step only matters once the residual is at its floor.
        if direction.floor_ratio <= FLOOR_FACTOR {
            let triples = delta.iter().zip(unknowns).map(|(d, (x, s))| (*d, x, s));
            direction.step_ratio = step_ratio(triples, tolerance);
        }
        Ok(direction)
    }

    /// From the solved correction `Δ`, with no round-off test (both ratios ∞): a simplified
    /// direction, or one from an iterate whose residual is known to be far above every floor.
    #[inline]
    pub(crate) fn untested(delta: &[f64]) -> Result<Self, SolveError> {
        let step_norm = amax(delta);
        if !step_norm.is_finite() {
            return Err(SolveError::SingularJacobian {
                iteration: 0,
                node: 0,
            });
        }
        Ok(Self {
            step_norm,
            floor_ratio: f64::INFINITY,
            step_ratio: f64::INFINITY,
            regularised: false,
        })
    }
}

/// The part of a Newton solve that depends on the unknowns and equations.
pub(crate) trait Driver {
    /// Where the residual history of the solve is kept.
    fn history(&mut self) -> &mut History;
    /// Whether one more full step after convergence pays: when the residual of the interior
    /// equations is the drift of the discrete momenta (full discretisation), not when the
    /// discrete flow satisfies them step by step (shooting).
    fn polishes(&self) -> bool {
        false
    }
    /// Evaluates `F` at the current iterate.
    fn evaluate(&mut self) -> Result<(), SolveError>;
    /// Evaluates `F` at the starting iterate ([`Self::evaluate`] by default). A driver whose
    /// linearisation gives `F` as well may linearise here instead: the first iteration
    /// linearises anyway, unless the start is already converged, and its
    /// [`Self::direction`] then uses this linearisation rather than evaluate `F` twice.
    fn start(&mut self, tolerance: f64) -> Result<(), SolveError> {
        let _ = tolerance;
        self.evaluate()
    }
    /// `‖F‖∞` at the current iterate.
    fn residual(&self) -> f64;
    /// `‖F‖₂` at the current iterate.
    fn residual_norm(&self) -> f64;
    /// Linearises at the current iterate and computes the Newton direction.
    fn direction(&mut self, tolerance: f64) -> Result<Direction, SolveError>;
    /// The simplified Newton direction `−F'(x₀)⁻¹F(x)` with the factorisation of the last
    /// linearisation (at `x₀`), if the driver keeps it and it is the plain Newton matrix (not
    /// shifted); `None` otherwise. Its floor and step ratios are ∞: the round-off test is made
    /// on full directions only.
    fn reused_direction(&mut self) -> Option<Result<Direction, SolveError>> {
        None
    }
    /// Puts `x + αΔ` in the trial slot with its residual; returns its `(‖F‖₂, ‖F‖∞)`.
    fn trial(&mut self, alpha: f64) -> Result<(f64, f64), SolveError>;
    /// The trial point becomes the current iterate.
    fn accept(&mut self);
    /// The ℓ1 merit parts `(cost, ‖C‖₁)` of the current iterate (`trial = false`) or of the
    /// trial point: the discrete cost and the ℓ1 norm of the rows that are constraints of the
    /// direct transcription (the dynamics and the fixed ends); `None` for a driver without
    /// inertia-controlled steps, or where the cost cannot be evaluated.
    fn merit(&self, _trial: bool) -> Option<(f64, f64)> {
        None
    }
    /// `max |λ + Δλ|` (and `|ν + Δν|`): the multipliers of the constraints after a full step,
    /// which the penalty weight of the merit must exceed.
    fn multiplier_bound(&self) -> f64 {
        0.0
    }
    /// The current iterate, flat (for [`SolveError::NotConverged`]).
    fn iterate(&self) -> Iterate;
}

/// An observer of the iterations of a solve.
pub type Observer<'a> = &'a mut (dyn FnMut(&IterationReport) + Send);

/// Runs Newton from the driver's current iterate.
///
/// After a full step that reduced `‖F‖₂` a hundredfold (contraction at most
/// [`REUSE_CONTRACTION`]: the quadratic phase), the next iterations first try the simplified
/// Newton step with the same factorisation ([`Driver::reused_direction`]): kept when its full
/// step at least halves `‖F‖₂`, reused again while it contracts that well; otherwise the
/// iteration linearises afresh. (A tenfold threshold makes more, slower-contracting
/// simplified steps and costs more in all: 38.2 M instructions against 36.4 M for the polar
/// transfer at N = 1 000.) A simplified step costs a residual evaluation and a substitution instead of a
/// linearisation and a factorisation.
pub(crate) fn run<'o>(
    driver: &mut impl Driver,
    options: &NewtonOptions,
    mut observer: Option<&mut (dyn FnMut(&IterationReport) + Send + 'o)>,
) -> Result<SolveReport, SolveError> {
    driver.history().clear();
    driver
        .start(options.tolerance)
        .map_err(|e| e.at_iteration(0))?;
    let mut notify = |report: IterationReport| {
        if let Some(obs) = observer.as_mut() {
            obs(&report);
        }
    };
    let mut state = LoopState::default();
    let mut previous = f64::INFINITY;
    loop {
        let res = driver.residual();
        driver.history().record(res);
        let count = state.count;
        if res <= options.tolerance {
            let last = (state.simplified, &mut notify);
            return Ok(converged(driver, options, (count, previous, res), last));
        }
        if count.iterations >= options.max_iterations {
            return Err(SolveError::NotConverged {
                iterations: count.iterations,
                residual: res,
                last_iterate: driver.iterate(),
            });
        }
        let simplified = state
            .reuse
            .then(|| simplified_step(driver, count.iterations, res));
        let step = match simplified.flatten() {
            Some((step, contraction)) => {
                state.reuse = contraction <= REUSE_CONTRACTION;
                state.simplified = true;
                step
            }
            None => match newton_iteration(driver, options, &mut state, res) {
                Iteration::Step(step) => {
                    state.simplified = false;
                    step
                }
                Iteration::End(outcome) => return outcome,
            },
        };
        notify(step);
        previous = res;
        state.count.iterations += 1;
    }
}

/// What the loop carries from one iteration to the next.
#[derive(Clone, Copy, Debug, Default)]
struct LoopState {
    count: Count,
    /// Consecutive line searches without any decrease.
    failed_searches: usize,
    /// The penalty weight of the merit (inertia-controlled steps).
    penalty: f64,
    /// Whether the next iteration tries the simplified step first.
    reuse: bool,
    /// Whether the last step was a simplified one.
    simplified: bool,
}

/// What a full Newton iteration did.
enum Iteration {
    /// It took a step (accepted, the report of it).
    Step(IterationReport),
    /// The solve ends.
    End(Result<SolveReport, SolveError>),
}

/// One full Newton iteration from the current iterate (residual `res`): linearisation,
/// round-off test, line search, the tests after it, and the step.
fn newton_iteration(
    driver: &mut impl Driver,
    options: &NewtonOptions,
    state: &mut LoopState,
    res: f64,
) -> Iteration {
    let iteration = state.count.iterations;
    let direction = match driver.direction(options.tolerance) {
        Ok(d) => d,
        Err(e) => return Iteration::End(Err(e.at_iteration(iteration))),
    };
    state.count.linearisations += 1;
    if direction.floor_ratio <= FLOOR_FACTOR && direction.step_ratio <= 1.0 {
        // The correction is at round-off, but taking it is still a step of iterative
        // refinement where it lowers ‖F‖₂ (the momenta add up what is left of the residual).
        let f0 = driver.residual_norm();
        if matches!(driver.trial(1.0), Ok((f1, _)) if f1 < f0) {
            driver.accept();
            let r = driver.residual();
            driver.history().record(r);
            state.count.iterations += 1;
        }
        let done = report(state.count, Termination::RoundOff, driver.history());
        return Iteration::End(Ok(done));
    }
    let searched = match line_search(driver, options, &direction, &mut state.penalty) {
        Ok(s) => s,
        Err(e) => return Iteration::End(Err(e.at_iteration(iteration))),
    };
    let failed = &mut state.failed_searches;
    let ended = after_search(driver, (&direction, &searched), (state.count, res), failed);
    if let Some(outcome) = ended {
        return Iteration::End(outcome);
    }
    driver.accept();
    state.reuse = searched.alpha == 1.0
        && !direction.regularised
        && searched.f1 <= REUSE_CONTRACTION * searched.f0;
    Iteration::Step(IterationReport {
        iteration,
        residual: res,
        step_length: searched.alpha,
        step_norm: direction.step_norm,
    })
}

/// Iterations and linearisations so far.
#[derive(Clone, Copy, Debug, Default)]
struct Count {
    iterations: usize,
    linearisations: usize,
}

/// Contraction of `‖F‖₂` by the last step below which the next one reuses its factorisation.
const REUSE_CONTRACTION: f64 = 0.01;

/// The simplified Newton step from the current iterate (residual `res`), kept if it at least
/// halves `‖F‖₂`: its report and the contraction `‖F(x⁺)‖₂ / ‖F(x)‖₂`. `None` (nothing
/// changed) when the driver has no factorisation to reuse, the step leaves the model's domain
/// or does not contract.
fn simplified_step(
    driver: &mut impl Driver,
    iteration: usize,
    res: f64,
) -> Option<(IterationReport, f64)> {
    let direction = driver.reused_direction()?.ok()?;
    let f0 = driver.residual_norm();
    let (f1, _) = driver.trial(1.0).ok()?;
    // NaN (a trial outside the model's domain) does not contract either.
    let contracts = f1 <= 0.5 * f0;
    if !contracts {
        return None;
    }
    driver.accept();
    let step = IterationReport {
        iteration,
        residual: res,
        step_length: 1.0,
        step_norm: direction.step_norm,
    };
    Some((step, f1 / f0))
}

/// What a line search found along a direction.
struct Searched {
    /// The accepted step length.
    alpha: f64,
    /// `‖F‖₂` before the step and at the trial point.
    f0: f64,
    f1: f64,
    /// Whether the merit of an inertia-controlled step accepted it.
    on_merit: bool,
}

/// The line search of one iteration: on the merit for an inertia-controlled direction (then
/// on `‖F‖₂` if the merit finds nothing), on `‖F‖₂` otherwise. The trial point stays in
/// place.
fn line_search(
    driver: &mut impl Driver,
    options: &NewtonOptions,
    direction: &Direction,
    penalty: &mut f64,
) -> Result<Searched, SolveError> {
    let f0 = driver.residual_norm();
    let on_merit = if direction.regularised {
        merit_search(driver, options.min_step, penalty)
    } else {
        None
    };
    let ((alpha, f1), on_merit) = match on_merit {
        Some(found) => (found, true),
        None => (
            backtracking(f0, options.min_step, |alpha| driver.trial(alpha))?,
            false,
        ),
    };
    Ok(Searched {
        alpha,
        f0,
        f1,
        on_merit,
    })
}

/// The tests after a line search that can end a solve at iteration `iteration` with residual
/// `res`: stagnation near the floor, repeated failed searches, a step at the floor that no
/// longer halves the residual (kept, and the solve ends). `None`: go on.
fn after_search(
    driver: &mut impl Driver,
    (direction, searched): (&Direction, &Searched),
    (count, res): (Count, f64),
    failed_searches: &mut usize,
) -> Option<Result<SolveReport, SolveError>> {
    let (f0, f1) = (searched.f0, searched.f1);
    let failed = !searched.on_merit && f1 >= f0;
    if failed && direction.floor_ratio <= STAGNATION_FACTOR {
        return Some(Ok(report(count, Termination::Stagnation, driver.history())));
    }
    // A line search that ends at the smallest step without any decrease, several times
    // in a row, means the linearisation no longer describes F: more iterations of the
    // same kind cannot help, and each one costs a full line search. (A step that
    // decreased the merit made progress, whatever it did to ‖F‖.)
    *failed_searches = if failed { *failed_searches + 1 } else { 0 };
    if *failed_searches >= FAILED_SEARCHES {
        return Some(Err(SolveError::NotConverged {
            iterations: count.iterations + 1,
            residual: res,
            last_iterate: driver.iterate(),
        }));
    }
    if direction.floor_ratio <= FLOOR_FACTOR && f1 > 0.5 * f0 {
        // At the floor, a step that no longer halves the residual is round-off noise:
        // keep it if it helped, and stop.
        driver.accept();
        let r = driver.residual();
        driver.history().record(r);
        let done = Count {
            iterations: count.iterations + 1,
            ..count
        };
        let done = report(done, Termination::RoundOff, driver.history());
        return Some(Ok(done));
    }
    None
}

/// The report of a solve that stopped after `iterations` iterations.
fn report(count: Count, termination: Termination, history: &History) -> SolveReport {
    SolveReport {
        iterations: count.iterations,
        linearisations: count.linearisations,
        residual: history.last(),
        termination,
    }
}

/// The end of a solve whose residual `res` met the tolerance after `count`.
///
/// While the solve contracts (never on a warm start that is converged already) more steps
/// bring the iterate to round-off, and with it the discrete Noether momenta, whose drift is
/// the accumulated residual:
///
/// - after a step that gained more than [`QUADRATIC_GAIN`]× (a full step of the quadratic
///   phase, or a simplified one that contracts that fast), one step with the last
///   factorisation where the driver keeps it (see [`Driver::reused_direction`]);
/// - after a simplified step that gained `g` > [`POLISH_GAIN`]×, `⌈3 / log₁₀ g⌉` of them: a
///   simplified step leaves the old Jacobian's error in the residual, smooth along the grid,
///   where the momenta add it up, and each one shrinks it by about `g`, whatever `‖F‖∞`
///   (already at its noise) shows;
/// - after a simplified step that gained less, one full step.
///
/// Each is kept if the residual stays within the tolerance; never an error.
fn converged(
    driver: &mut impl Driver,
    options: &NewtonOptions,
    (mut count, previous, res): (Count, f64, f64),
    (simplified, notify): (bool, &mut impl FnMut(IterationReport)),
) -> SolveReport {
    let gain = previous / res;
    let (steps, full) = if gain > QUADRATIC_GAIN {
        (1, false)
    } else if simplified && gain > POLISH_GAIN {
        // Each simplified step shrinks the old Jacobian's error by about the last gain,
        // whatever ‖F‖∞ (at its noise floor) shows: enough of them for a thousandfold.
        (steps_for_a_thousandfold(gain), false)
    } else if simplified {
        (1, true)
    } else {
        (0, false)
    };
    let steps = if driver.polishes() && count.iterations > 0 {
        steps
    } else {
        0
    };
    let mut res = res;
    for _ in 0..steps {
        let Some(step) = polish(driver, options, &mut count, (res, full)) else {
            break;
        };
        res = driver.residual();
        driver.history().record(res);
        notify(step);
        count.iterations += 1;
    }
    report(count, Termination::Tolerance, driver.history())
}

/// The number of steps that each gain `gain` (> 1) takes to gain a thousandfold,
/// `⌈3 / log₁₀ gain⌉`.
fn steps_for_a_thousandfold(gain: f64) -> usize {
    let (mut steps, mut gained) = (1, gain);
    while gained < 1e3 && steps < 10 {
        gained *= gain;
        steps += 1;
    }
    steps
}

/// The gain of a simplified step after which a converged solve polishes.
const POLISH_GAIN: f64 = 10.0;
/// The same after a full step.
const QUADRATIC_GAIN: f64 = 100.0;

/// One Newton step from a converged iterate (simplified unless `full`, where the driver
/// can), accepted if it lowers `‖F‖∞` or keeps it within the tolerance: from an iterate in
/// the quadratic phase the step takes the unknowns to round-off, while a residual already at
/// its round-off floor (the stage rows of the higher-order schemes sit at `ε |∂g/∂Y| |Y|`,
/// which grows with the degree and with `1/h`) only shows noise.
fn polish(
    driver: &mut impl Driver,
    options: &NewtonOptions,
    count: &mut Count,
    (res, full): (f64, bool),
) -> Option<IterationReport> {
    let reused = if full {
        None
    } else {
        driver.reused_direction()
    };
    let direction = match reused {
        Some(direction) => direction.ok()?,
        None => {
            count.linearisations += 1;
            driver.direction(options.tolerance).ok()?
        }
    };
    let (_, polished) = driver.trial(1.0).ok()?;
    if !(polished < res || polished <= options.tolerance) {
        return None;
    }
    driver.accept();
    Some(IterationReport {
        iteration: count.iterations,
        residual: res,
        step_length: 1.0,
        step_norm: direction.step_norm,
    })
}

/// Backtracking line search on `‖F‖₂`: tries `α = 1, ½, ¼, …` and accepts the first `α`
/// with `‖F(x + αΔ)‖ ≤ (1 − 10⁻⁴ α) ‖F(x)‖` (Armijo), or the first `α ≤ min_step` at all.
/// `trial(α)` puts `x + αΔ` in place and returns its `(‖F‖₂, ‖F‖∞)`, or the error of an
/// evaluation outside the model's domain (a trial that is then retried shorter; at
/// `α ≤ min_step` the error is returned). Returns the accepted `α` and its `‖F‖₂`.
fn backtracking(
    f0: f64,
    min_step: f64,
    mut trial: impl FnMut(f64) -> Result<(f64, f64), SolveError>,
) -> Result<(f64, f64), SolveError> {
    let mut alpha = 1.0;
    loop {
        let outcome = trial(alpha);
        let f1 = match &outcome {
            Ok((f1, _)) if f1.is_finite() => *f1,
            _ => f64::INFINITY,
        };
        if f1 <= (1.0 - 1e-4 * alpha) * f0 || alpha <= min_step {
            return outcome.map(|(f1, _)| (alpha, f1));
        }
        alpha *= 0.5;
    }
}

/// Armijo backtracking on the ℓ1 merit `φ_ν = cost + ν‖C‖₁` along an inertia-controlled
/// direction: with the Hessian shifted to the inertia of a minimum, the direction descends on
/// `φ_ν` once the penalty `ν` exceeds the multipliers (kept at least `2 max |λ + Δλ|`, never
/// lowered). The directional derivative of the cost is a forward difference. Returns the
/// accepted `α` and the trial's `‖F‖₂` (the trial stays in place), or `None` when the
/// direction does not descend or no step decreases `φ_ν` (then the caller searches on
/// `‖F‖₂`).
fn merit_search(driver: &mut impl Driver, min_step: f64, penalty: &mut f64) -> Option<(f64, f64)> {
    let f0 = driver.residual_norm();
    let (cost0, violation0) = driver.merit(false)?;
    *penalty = penalty.max(2.0 * driver.multiplier_bound());
    let eps = 1e-7;
    driver.trial(eps).ok()?;
    let (cost_eps, _) = driver.merit(true)?;
    let slope = (cost_eps - cost0) / eps - *penalty * violation0;
    if !(slope < 0.0 && slope.is_finite()) {
        return None;
    }
    let phi0 = cost0 + *penalty * violation0;
    let mut alpha = 1.0;
    loop {
        if let Ok((f1, _)) = driver.trial(alpha) {
            // Either measure of progress will do: the merit, or the residual (Armijo).
            if f1 <= (1.0 - 1e-4 * alpha) * f0 {
                return Some((alpha, f1));
            }
            if let Some((cost, violation)) = driver.merit(true) {
                if cost + *penalty * violation <= phi0 + 1e-4 * alpha * slope {
                    return Some((alpha, f1));
                }
            }
        }
        if alpha <= min_step {
            return None;
        }
        alpha *= 0.5;
    }
}

/// `max |x|` over a slice. (These small helpers are called from code generic over the
/// model, which a dependent crate instantiates: inlined there only with `#[inline]`.)
#[inline]
pub(crate) fn amax(x: &[f64]) -> f64 {
    x.iter().fold(0.0_f64, |m, v| m.max(v.abs()))
}

/// `max_i (|F_i| − tol s_i)⁺ / (ε floor_i)` with `floor_i = Σ_j |J_ij||x_j|` and the row
/// scales `s_i` given (`None`: every `s_i = 1`, an absolute tolerance): 0 when every row meets
/// the tolerance, at most κ when every row is within `κ` floors of it.
#[inline]
pub(crate) fn floor_ratio(
    residual: &[f64],
    floor: &[f64],
    scale: Option<&[f64]>,
    tolerance: f64,
) -> f64 {
    let ratio = |m: f64, (r, f, s): (f64, f64, f64)| m.max(row_floor_ratio(r, f, s, tolerance));
    let rows = residual.iter().zip(floor);
    match scale {
        Some(scale) => rows
            .zip(scale)
            .map(|((r, f), s)| (*r, *f, *s))
            .fold(0.0, ratio),
        None => rows.map(|(r, f)| (*r, *f, 1.0)).fold(0.0, ratio),
    }
}

/// `(|r| − tol s)⁺ / (ε floor)` for one row: its excess over the tolerance against its
/// round-off floor, so that `r ≤ tol s + κ ε floor` reads ratio ≤ κ whatever κ (a multiple of
/// the floor never loosens the tolerance).
#[inline]
pub(crate) fn row_floor_ratio(r: f64, floor: f64, scale: f64, tolerance: f64) -> f64 {
    let excess = r.abs() - tolerance * scale;
    if excess <= 0.0 {
        0.0
    } else {
        excess / (f64::EPSILON * floor).max(f64::MIN_POSITIVE)
    }
}

/// `max_j |Δ_j| / (tol s_j + 10³ ε |x_j|)` over the triples `(Δ_j, x_j, s_j)` (`s_j` the
/// scale of the unknown: 1 for an absolute tolerance).
#[inline]
pub(crate) fn step_ratio(triples: impl Iterator<Item = (f64, f64, f64)>, tolerance: f64) -> f64 {
    triples.fold(0.0_f64, |m, (d, x, s)| {
        m.max(d.abs() / (tolerance * s + 1e3 * f64::EPSILON * x.abs()))
    })
}
