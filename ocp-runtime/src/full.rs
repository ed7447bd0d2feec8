//! The full-discretisation driver: Newton on all nodes `y_0 … y_N` (and `ν`) at once, with
//! the banded system of [`crate::kkt`]. Each step's discrete Lagrangian jet is computed once
//! per linearisation and shared by the two nodes it touches.

use alloc::{vec, vec::Vec};

use crate::boundary::{Final, FinalRows, Initial};
use crate::certificate::ActionHessian;
use crate::discretisation::{
    Discretisation, NEWTON_STAGE_TOLERANCE, StageResponse, StageValues, StepJet,
};
use crate::engine::{self, Direction, Driver, History, STAGNATION_FACTOR, SolveReport};
use crate::error::{Iterate, SolveError};
use crate::guess::Guess;
use crate::kkt::{BandLu, Kkt, KktSolver, Part, Regularisation};
use crate::problem::{Problem, Solve};
use crate::scheme::MAX_INTERIOR;
use crate::solution::{Solution, Trajectory};
use crate::state::{Block, State};
use crate::system::System;

/// Everything a full-discretisation solve needs, allocated once for a grid of `N` steps and
/// `k` terminal multipliers; [`Problem::solve_in`] reuses it without allocating.
#[derive(Clone, Debug)]
pub struct Workspace<const D: usize> {
    steps: usize,
    pub(crate) x: Vec<State<D>>,
    pub(crate) nu: Vec<f64>,
    /// Discrete momenta of `x`: `p⁻_k` for `k < N`, `p⁺_N`.
    pub(crate) momenta: Vec<State<D>>,
    trial_x: Vec<State<D>>,
    trial_nu: Vec<f64>,
    trial_momenta: Vec<State<D>>,
    residual: Vec<f64>,
    trial_residual: Vec<f64>,
    delta: Vec<f64>,
    /// `|x|`, flat, and the round-off floor `Σ_j |J_ij||x_j|` of every row.
    floor: Vec<f64>,
    row_floor: Vec<f64>,
    /// The step jets and final rows at `x` (and at the trial point): every evaluation is a
    /// linearisation, so an accepted trial point needs no second one.
    jets: Vec<StepJet<D>>,
    trial_jets: Vec<StepJet<D>>,
    fin_rows: FinalRows<D>,
    trial_fin_rows: FinalRows<D>,
    /// Interior stage values of every step (higher-order schemes), kept as warm starts.
    pub(crate) stages: Vec<StageValues<D>>,
    trial_stages: Vec<StageValues<D>>,
    /// How each step's stages move with its ends (empty unless made for such a scheme).
    responses: Vec<StageResponse<D>>,
    trial_responses: Vec<StageResponse<D>>,
    solver: BandLu,
    /// The symmetric Hessian of the discrete action, for inertia-controlled steps: made by
    /// the first such solve in the workspace (the only allocation of a solve in it), none
    /// otherwise.
    hessian: Option<ActionHessian>,
    pub(crate) history: History,
}

impl<const D: usize> Workspace<D> {
    /// A workspace for `steps ≥ 1` intervals and `multipliers` terminal multipliers.
    /// [`Problem::workspace`] makes one that also suits its scheme (for the higher-order
    /// schemes, storage that lets each Newton iteration start the stages closer).
    pub fn new(steps: usize, multipliers: usize) -> Self {
        Self::for_scheme(steps, multipliers, false)
    }

    fn for_scheme(steps: usize, multipliers: usize, interior: bool) -> Self {
        let steps = steps.max(1);
        let responses = if interior { steps } else { 0 };
        let n = 2 * D * (steps + 1) + multipliers;
        Self {
            steps,
            x: vec![State::zeros(); steps + 1],
            nu: vec![0.0; multipliers],
            momenta: vec![State::zeros(); steps + 1],
            trial_x: vec![State::zeros(); steps + 1],
            trial_nu: vec![0.0; multipliers],
            trial_momenta: vec![State::zeros(); steps + 1],
            residual: vec![0.0; n],
            trial_residual: vec![0.0; n],
            delta: vec![0.0; n],
            floor: vec![0.0; n],
            row_floor: vec![0.0; n],
            jets: vec![StepJet::zeros(); steps],
            trial_jets: vec![StepJet::zeros(); responses],
            fin_rows: FinalRows::empty(multipliers),
            trial_fin_rows: FinalRows::empty(multipliers),
            stages: vec![StageValues::new(); steps],
            trial_stages: vec![StageValues::new(); steps],
            responses: vec![[[Block::zeros(); 2]; MAX_INTERIOR]; responses],
            trial_responses: vec![[[Block::zeros(); 2]; MAX_INTERIOR]; responses],
            solver: BandLu::new::<D>(steps, multipliers),
            hessian: None,
            history: History::default(),
        }
    }

    /// Grid intervals `N` the workspace was made for.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Terminal multipliers `k` the workspace was made for.
    pub fn multipliers(&self) -> usize {
        self.nu.len()
    }

    /// Order of the Newton system, `2d(N + 1) + k`.
    pub fn unknowns(&self) -> usize {
        self.residual.len()
    }

    /// The current iterate `y_0 … y_N`.
    pub fn states(&self) -> &[State<D>] {
        &self.x
    }

    /// The discrete momenta of the current iterate: `p⁻_k` for `k < N`, `p⁺_N`.
    pub fn momenta(&self) -> &[State<D>] {
        &self.momenta
    }

    /// The current terminal multipliers.
    pub fn nu(&self) -> &[f64] {
        &self.nu
    }

    /// The residual history of the last solve.
    pub fn history(&self) -> &History {
        &self.history
    }

    /// Moves the iterate `shift` nodes to the left (the warm start of a receding-horizon
    /// solve one or more periods later), extrapolating the freed tail linearly from the last
    /// two kept nodes; a shift of `N` or more keeps only the last node (repeated).
    pub fn shift_left(&mut self, shift: usize) {
        let n = self.steps;
        let shift = shift.min(n);
        if shift == 0 {
            return;
        }
        self.x.copy_within(shift.., 0);
        self.stages.copy_within(shift.., 0);
        let kept = n + 1 - shift;
        self.stages[kept.saturating_sub(1)..].fill(StageValues::new());
        for k in kept..=n {
            self.x[k] = if k >= 2 && kept >= 2 {
                2.0 * self.x[k - 1] - self.x[k - 2]
            } else {
                self.x[k - 1]
            };
        }
    }
}

/// The full discretisation as a Newton [`Driver`].
pub(crate) struct FullDriver<'w, 'a, S, const D: usize, const M: usize> {
    pub disc: Discretisation<'a, S, D, M>,
    pub initial: Initial<D>,
    pub fin: crate::boundary::Final<D>,
    pub ws: &'w mut Workspace<D>,
    /// Whether `ws.jets` and `ws.fin_rows` are the linearisation at `ws.x`.
    linearised: bool,
    /// Trial points get first-order evaluations only (the two-point schemes, whose residual
    /// costs a tenth of their jets); otherwise a trial is a full linearisation, reused by
    /// the next direction once accepted (a higher-order step solves its stages with second
    /// derivatives either way).
    first_order_trials: bool,
    /// The problem (for the inertia of its Hessian).
    problem: Problem<'a, S, D, M>,
    /// Whether steps are inertia-controlled, and the last primal shift `δ` (0: none).
    inertia_control: bool,
    last_shift: f64,
}

impl<'w, 'a, S: System<D, M>, const D: usize, const M: usize> FullDriver<'w, 'a, S, D, M> {
    pub fn new(problem: &Problem<'a, S, D, M>, ws: &'w mut Workspace<D>) -> Self {
        Self {
            disc: problem.discretisation(),
            initial: problem.initial,
            fin: problem.fin,
            first_order_trials: problem.scheme.interior_points() == 0
                || ws.trial_jets.len() != ws.jets.len(),
            linearised: false,
            problem: *problem,
            inertia_control: false,
            last_shift: 0.0,
            ws,
        }
    }
}

/// Evaluates F at `(x, ν)` into `out`, the discrete momenta into `momenta` and the step jets
/// (kept for the Jacobian) into `jets`, solving the stage equations of higher-order schemes to
/// the relative `stage_tolerance`. Returns the final rows.
fn evaluate<S: System<D, M>, const D: usize, const M: usize>(
    driver: (
        &Discretisation<'_, S, D, M>,
        &Initial<D>,
        &crate::boundary::Final<D>,
    ),
    (x, nu, stages, responses): (
        &[State<D>],
        &[f64],
        &mut [StageValues<D>],
        &mut [StageResponse<D>],
    ),
    out: &mut [f64],
    momenta: &mut [State<D>],
    (mut jets, stage_tolerance): (Option<&mut [StepJet<D>]>, f64),
) -> Result<FinalRows<D>, SolveError> {
    let (disc, initial, fin) = driver;
    let n = x.len() - 1;
    let d2 = 2 * D;
    // D1 of step k is needed at node k, D2 at node k + 1: keep the previous D2.
    let mut prev_d2 = State::zeros();
    for k in 0..n {
        let jet = jets.as_deref_mut().map(|jets| &mut jets[k]);
        let step = (disc.at_step(k), &x[k], &x[k + 1]);
        let stage = (&mut stages[k], responses.get_mut(k));
        let (d1, d2_) =
            (step_slots(step, stage, jet, stage_tolerance)).map_err(|e| e.at_node(k))?;
        momenta[k] = -d1;
        let row = if k == 0 {
            initial.residual(&x[0], &momenta[0])
        } else {
            prev_d2 + d1
        };
        row.write_to(&mut out[d2 * k..d2 * (k + 1)]);
        prev_d2 = d2_;
    }
    momenta[n] = prev_d2;
    let rows = fin.rows(disc.model(), (&x[n], &prev_d2, nu), jets.is_some());
    out[d2 * n..].copy_from_slice(rows.residual());
    if !rows.residual().iter().all(|r| r.is_finite()) {
        return Err(SolveError::NonFiniteResidual {
            iteration: 0,
            node: n,
        });
    }
    Ok(rows)
}

/// `(D1 L_d, D2 L_d)` of one step from `y0` to `y1` (its stages solved to the relative
/// `stage_tolerance`), and its jet into `jet` when linearising. Errors carry node 0 (the
/// caller's step is [`SolveError::at_node`]).
fn step_slots<S: System<D, M>, const D: usize, const M: usize>(
    (disc, y0, y1): (Discretisation<'_, S, D, M>, &State<D>, &State<D>),
    (stages, response): (&mut StageValues<D>, Option<&mut StageResponse<D>>),
    jet: Option<&mut StepJet<D>>,
    stage_tolerance: f64,
) -> Result<(State<D>, State<D>), SolveError> {
    let model = |source| SolveError::Model {
        iteration: 0,
        node: 0,
        source,
    };
    let (d1, d2) = match jet {
        Some(jet) => {
            let linearised = disc.step_jet_to(y0, y1, (stages, response), stage_tolerance);
            *jet = linearised.map_err(model)?;
            (jet.d1, jet.d2)
        }
        None => disc
            .slot_derivatives_to(y0, y1, stages, stage_tolerance)
            .map_err(model)?,
    };
    if d1.is_finite() && d2.is_finite() {
        Ok((d1, d2))
    } else {
        Err(SolveError::NonFiniteResidual {
            iteration: 0,
            node: 0,
        })
    }
}

/// The relative tolerance of the stage equations for a trial point of an iterate with residual
/// `‖F‖∞ = residual`: the condensed rows are exact up to `O(|Δ|²)`, so far from the solution
/// a coarse stage solve (usually a single linearisation) perturbs the trial residual by
/// about 1 %; near it the tolerance tightens to [`NEWTON_STAGE_TOLERANCE`].
fn stage_tolerance(residual: f64) -> f64 {
    libm::sqrt(1e-2 * residual).clamp(NEWTON_STAGE_TOLERANCE, 1e-3)
}

/// The round-off floor `Σ_j |J_ij||x_j|` of every row into `floor` (`xabs_buf` receives
/// `|x|`, flat).
fn row_floors<const D: usize>(
    kkt: &Kkt<'_, D>,
    (x, nu): (&[State<D>], &[f64]),
    xabs_buf: &mut [f64],
    floor: &mut [f64],
) {
    for (a, y) in xabs_buf.chunks_exact_mut(2 * D).zip(x.iter()) {
        for (a, v) in a.iter_mut().zip(y.q.iter().chain(y.lam.iter())) {
            *a = v.abs();
        }
    }
    let nu_col = 2 * D * x.len();
    for (a, v) in xabs_buf[nu_col..].iter_mut().zip(nu) {
        *a = v.abs();
    }
    let xabs = &*xabs_buf;
    floor.fill(0.0);
    kkt.visit(|part| match part {
        Part::Block { row, col, m, .. } => {
            for i in 0..D {
                let mut sum = 0.0;
                for j in 0..D {
                    sum += (m[(i, j)] * xabs[col + j]).abs();
                }
                floor[row + i] += sum;
            }
        }
        Part::Entry { row, col, value } => floor[row] += (value * xabs[col]).abs(),
    });
}

/// `‖C‖₁` over the rows of `residual` that are constraints of the direct transcription: the
/// initial rows, the `λ` rows of the DEL equations (the discrete dynamics), the final rows of
/// fixed components and the terminal constraints `ψ = 0` (not the stationarity rows in `q`
/// and the free final velocity).
fn constraint_violation<const D: usize>(fin: &Final<D>, n: usize, residual: &[f64]) -> f64 {
    let d2 = 2 * D;
    let l1 = |rows: &[f64]| rows.iter().map(|r| r.abs()).sum::<f64>();
    let mut sum = l1(&residual[..d2]);
    for k in 1..n {
        sum += l1(&residual[d2 * k + D..d2 * (k + 1)]);
    }
    let (q_free, v_free) = fin.free_components();
    for i in 0..D {
        if !q_free[i] {
            sum += residual[d2 * n + i].abs();
        }
        if !v_free[i] {
            sum += residual[d2 * n + D + i].abs();
        }
    }
    sum + l1(&residual[d2 * (n + 1)..])
}

/// The smallest shift `δ` of the Hessian's primal diagonal (from `δ₀ = 10⁻⁴ h`, growing by
/// 100 the first time and by 8 after, starting at a third of the last one: IPOPT's rule)
/// that gives it the inertia of a minimum at the current linearisation (in `ws.jets`): 0 when it has it
/// already, or when no shift up to `10¹⁰ h` does (then the plain Newton step is taken).
fn primal_shift<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    ws: &mut Workspace<D>,
    last: &mut f64,
) -> f64 {
    let n = problem.steps;
    let minimum = ActionHessian::minimum(problem);
    let end = (&ws.x[n], &ws.momenta[n], &ws.nu[..]);
    let hessian = ws
        .hessian
        .get_or_insert_with(|| ActionHessian::with_capacity::<D>(n, ws.nu.len()));
    let mut has_minimum_inertia =
        |delta: f64| hessian.inertia(problem, &ws.jets, end, delta) == Some(minimum);
    if has_minimum_inertia(0.0) {
        *last = 0.0;
        return 0.0;
    }
    let h = problem.step();
    let (mut delta, growth) = if *last == 0.0 {
        (1e-4 * h, 100.0)
    } else {
        ((*last / 3.0).max(1e-8 * h), 8.0)
    };
    while delta <= 1e10 * h {
        if has_minimum_inertia(delta) {
            *last = delta;
            return delta;
        }
        delta *= growth;
    }
    0.0
}

/// `Δ = −F'⁻¹F` into `delta` with the factors in `solver`.
fn newton_correction(
    solver: &mut BandLu,
    residual: &[f64],
    delta: &mut [f64],
) -> Result<(), SolveError> {
    for (d, r) in delta.iter_mut().zip(residual) {
        *d = -r;
    }
    solver
        .solve_in_place(delta)
        .map_err(|_| SolveError::SingularJacobian {
            iteration: 0,
            node: 0,
        })
}

/// The [`Direction`] of the correction `delta` at `(x, ν)` with residual `residual`, with the
/// round-off floors of the rows of `kkt` (largest entry `max_abs`) into `row_floor` once
/// they matter (`xabs` is scratch).
fn measured_direction<const D: usize>(
    kkt: &Kkt<'_, D>,
    (x, nu): (&[State<D>], &[f64]),
    (residual, delta, max_abs): (&[f64], &[f64], f64),
    (xabs, row_floor): (&mut [f64], &mut [f64]),
    tolerance: f64,
) -> Result<Direction, SolveError> {
    // The round-off floors matter only near convergence: skip them while the residual is
    // above STAGNATION_FACTOR · (tol + ε·U) for the bound U = max|J| · (6d + k) · max|x| ≥ every floor.
    let x_max = x.iter().fold(0.0_f64, |m, y| m.max(y.amax()));
    let x_max = nu.iter().fold(x_max, |m, v| m.max(v.abs()));
    let bound = max_abs * (6 * D + nu.len()) as f64 * x_max;
    let far = engine::amax(residual) > STAGNATION_FACTOR * (tolerance + f64::EPSILON * bound);
    if far {
        row_floor.fill(0.0);
    } else {
        row_floors(kkt, (x, nu), xabs, row_floor);
    }
    let unknowns = x.iter().flat_map(|y| y.q.iter().chain(y.lam.iter()));
    let unknowns = unknowns.chain(nu.iter()).copied();
    let mut direction = Direction::new(delta, (residual, &*row_floor), unknowns, tolerance)?;
    if far {
        direction.floor_ratio = f64::INFINITY;
    }
    Ok(direction)
}

impl<S: System<D, M>, const D: usize, const M: usize> Driver for FullDriver<'_, '_, S, D, M> {
    fn history(&mut self) -> &mut History {
        &mut self.ws.history
    }

    fn polishes(&self) -> bool {
        true
    }

    fn evaluate(&mut self) -> Result<(), SolveError> {
        let ws = &mut *self.ws;
        let linearise = !self.first_order_trials;
        let rows = evaluate(
            (&self.disc, &self.initial, &self.fin),
            (&ws.x, &ws.nu, &mut ws.stages, &mut ws.responses),
            &mut ws.residual,
            &mut ws.momenta,
            (
                linearise.then_some(&mut ws.jets[..]),
                NEWTON_STAGE_TOLERANCE,
            ),
        )?;
        if linearise {
            ws.fin_rows = rows;
        }
        self.linearised = linearise;
        Ok(())
    }

    fn residual(&self) -> f64 {
        engine::amax(&self.ws.residual)
    }

    fn residual_norm(&self) -> f64 {
        engine::norm2(&self.ws.residual)
    }

    fn direction(&mut self, tolerance: f64) -> Result<Direction, SolveError> {
        let ws = &mut *self.ws;
        if !self.linearised {
            ws.fin_rows = evaluate(
                (&self.disc, &self.initial, &self.fin),
                (&ws.x, &ws.nu, &mut ws.stages, &mut ws.responses),
                &mut ws.residual,
                &mut ws.momenta,
                (Some(&mut ws.jets), NEWTON_STAGE_TOLERANCE),
            )?;
            self.linearised = true;
        }
        let shift = if self.inertia_control {
            primal_shift(&self.problem, ws, &mut self.last_shift)
        } else {
            0.0
        };
        let (q_free, v_free) = self.fin.free_components();
        let kkt = Kkt {
            jets: &ws.jets,
            fin: &ws.fin_rows,
            regularisation: (shift > 0.0).then_some(Regularisation {
                delta: shift,
                q_free,
                v_free,
            }),
        };
        let steps = ws.jets.len();
        ws.solver
            .factor(&kkt)
            .map_err(|p| SolveError::SingularJacobian {
                iteration: 0,
                node: (p.row / (2 * D)).min(steps),
            })?;
        newton_correction(&mut ws.solver, &ws.residual, &mut ws.delta)?;
        let mut direction = measured_direction(
            &kkt,
            (&ws.x, &ws.nu),
            (&ws.residual, &ws.delta, ws.solver.max_abs()),
            (&mut ws.floor, &mut ws.row_floor),
            tolerance,
        )?;
        direction.regularised = shift > 0.0;
        Ok(direction)
    }

    fn polishing_direction(&mut self, _tolerance: f64) -> Result<Direction, SolveError> {
        // The factors of the last direction are still in the solver.
        let ws = &mut *self.ws;
        newton_correction(&mut ws.solver, &ws.residual, &mut ws.delta)?;
        let step_norm = engine::amax(&ws.delta);
        if !step_norm.is_finite() {
            return Err(SolveError::SingularJacobian {
                iteration: 0,
                node: 0,
            });
        }
        Ok(Direction {
            step_norm,
            floor_ratio: f64::INFINITY,
            step_ratio: f64::INFINITY,
            regularised: false,
        })
    }

    fn trial(&mut self, alpha: f64) -> Result<(f64, f64), SolveError> {
        let ws = &mut *self.ws;
        for (k, (t, y)) in ws.trial_x.iter_mut().zip(&ws.x).enumerate() {
            let dy = State::<D>::from_slice(&ws.delta[2 * D * k..2 * D * (k + 1)]);
            *t = *y + alpha * dy;
        }
        let off = 2 * D * ws.x.len();
        for (j, (t, v)) in ws.trial_nu.iter_mut().zip(&ws.nu).enumerate() {
            *t = v + alpha * ws.delta[off + j];
        }
        let scheme = self.disc.scheme();
        if scheme.interior_points() > 0 {
            ws.trial_stages.copy_from_slice(&ws.stages);
        }
        for (k, response) in ws.responses.iter().enumerate() {
            let dy =
                |k: usize| alpha * State::<D>::from_slice(&ws.delta[2 * D * k..2 * D * (k + 1)]);
            ws.trial_stages[k].follow(scheme, response, (&dy(k), &dy(k + 1)));
        }
        let linearise = !self.first_order_trials;
        let rows = evaluate(
            (&self.disc, &self.initial, &self.fin),
            (
                &ws.trial_x,
                &ws.trial_nu,
                &mut ws.trial_stages,
                &mut ws.trial_responses,
            ),
            &mut ws.trial_residual,
            &mut ws.trial_momenta,
            (
                linearise.then_some(&mut ws.trial_jets[..]),
                stage_tolerance(engine::amax(&ws.residual)),
            ),
        )?;
        if linearise {
            ws.trial_fin_rows = rows;
        }
        Ok(engine::norms(&ws.trial_residual))
    }

    fn accept(&mut self) {
        let ws = &mut *self.ws;
        core::mem::swap(&mut ws.x, &mut ws.trial_x);
        core::mem::swap(&mut ws.nu, &mut ws.trial_nu);
        core::mem::swap(&mut ws.momenta, &mut ws.trial_momenta);
        core::mem::swap(&mut ws.residual, &mut ws.trial_residual);
        core::mem::swap(&mut ws.stages, &mut ws.trial_stages);
        core::mem::swap(&mut ws.responses, &mut ws.trial_responses);
        self.linearised = !self.first_order_trials;
        if self.linearised {
            core::mem::swap(&mut ws.jets, &mut ws.trial_jets);
            core::mem::swap(&mut ws.fin_rows, &mut ws.trial_fin_rows);
        }
    }

    fn merit(&self, trial: bool) -> Option<(f64, f64)> {
        let ws = &*self.ws;
        let (x, stages, momenta, residual) = if trial {
            (
                &ws.trial_x,
                &ws.trial_stages,
                &ws.trial_momenta,
                &ws.trial_residual,
            )
        } else {
            (&ws.x, &ws.stages, &ws.momenta, &ws.residual)
        };
        let n = x.len() - 1;
        let mut cost = 0.0;
        for k in 0..n {
            let step = stages.get(k).copied().unwrap_or_default();
            cost += (self.disc.at_step(k))
                .step_cost_and_controls(&x[k], &x[k + 1], &step, |_, _| {})
                .ok()?;
        }
        cost += (self.disc.model()).terminal_cost(&x[n].q, &(-momenta[n].lam));
        cost.is_finite()
            .then(|| (cost, constraint_violation(&self.fin, n, residual)))
    }

    fn multiplier_bound(&self) -> f64 {
        let ws = &*self.ws;
        let lam = ws.x.iter().enumerate().fold(0.0_f64, |m, (k, y)| {
            let dlam = &ws.delta[2 * D * k + D..2 * D * (k + 1)];
            (y.lam.iter().zip(dlam)).fold(m, |m, (l, d)| m.max((l + d).abs()))
        });
        let off = 2 * D * ws.x.len();
        (ws.nu.iter().zip(&ws.delta[off..])).fold(lam, |m, (v, d)| m.max((v + d).abs()))
    }

    fn iterate(&self) -> Iterate {
        let states = self
            .ws
            .x
            .iter()
            .flat_map(|y| y.q.iter().chain(y.lam.iter()));
        Iterate::new(states.chain(self.ws.nu.iter()).copied())
    }
}

impl<'a, S: System<D, M>, const D: usize, const M: usize> Solve<'a, S, D, M> {
    /// Newton on the full discretisation from the solve's guess alone (no fallbacks).
    pub(crate) fn solve_from_guess(&mut self) -> Result<Solution<D, M>, SolveError> {
        self.validate()?;
        let mut ws = self.problem.workspace();
        let report = self.solve_in(&mut ws)?;
        let trajectory = Trajectory {
            states: &ws.x,
            momenta: &ws.momenta,
            nu: &ws.nu,
            stages: &ws.stages,
        };
        Solution::new(&self.problem, trajectory, &report, &ws.history)
    }

    /// [`Solve::solve`] in a caller's workspace (made for the same `N` and multipliers),
    /// without allocating: the trajectory stays in the workspace (`workspace.states()`).
    /// With [`Guess::Current`] Newton starts from what the workspace holds.
    ///
    /// # Errors
    /// As [`Solve::solve`], and a workspace made for another grid.
    pub fn solve_in(&mut self, ws: &mut Workspace<D>) -> Result<SolveReport, SolveError> {
        self.validate()?;
        let problem = self.problem;
        problem.check_workspace(ws.steps(), ws.multipliers())?;
        if !matches!(self.guess, Guess::Current) {
            for k in 0..=problem.steps {
                ws.x[k] = self.guess.state(&problem, k);
            }
            self.guess.multipliers(&mut ws.nu);
            // A previous solution on the same grid and scheme also gives its stages.
            match self.guess.solution() {
                Some(sol)
                    if sol.scheme == problem.scheme
                        && sol.stage_values().len() == ws.stages.len() =>
                {
                    ws.stages.copy_from_slice(sol.stage_values())
                }
                _ => ws.stages.fill(StageValues::new()),
            }
        }
        let mut driver = FullDriver::new(&problem, ws);
        driver.inertia_control = self.options.inertia_control;
        engine::run(&mut driver, &self.options, self.observer.as_deref_mut())
    }
}

impl<'a, S: System<D, M>, const D: usize, const M: usize> Problem<'a, S, D, M> {
    /// The workspace of the full discretisation (allocate once, reuse for repeated solves).
    pub fn workspace(&self) -> Workspace<D> {
        Workspace::for_scheme(
            self.steps,
            self.multipliers(),
            self.scheme.interior_points() > 0,
        )
    }

    /// [`Solve::solve`] with the default guess and settings.
    ///
    /// ```
    /// use ocp::models::DoubleIntegrator;
    /// use ocp::{Final, Problem};
    ///
    /// // Steer q̈ = u from rest at 0 to rest at 1 in T = 1: u = 6 − 12t, J = 6.
    /// let model = DoubleIntegrator { weight: 0.0, q_target: [0.0], v_target: [0.0] };
    /// let sol = Problem::new(&model, 1.0, 100)
    ///     .initial([0.0], [0.0])
    ///     .final_conditions(Final::fixed([1.0], [0.0]))
    ///     .solve()?;
    /// assert!((sol.cost() - 6.0).abs() < 1e-3);
    /// # Ok::<(), ocp::SolveError>(())
    /// ```
    ///
    /// # Errors
    /// As [`Solve::solve`].
    pub fn solve(&self) -> Result<Solution<D, M>, SolveError> {
        self.solver().solve()
    }

    /// [`Solve::solve_in`] with the default guess and settings.
    ///
    /// # Errors
    /// As [`Solve::solve_in`].
    pub fn solve_in(&self, ws: &mut Workspace<D>) -> Result<SolveReport, SolveError> {
        self.solver().solve_in(ws)
    }
}
