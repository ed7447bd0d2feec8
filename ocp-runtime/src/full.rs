//! The full-discretisation driver: Newton on all nodes `y_0 … y_N` (and `ν`) at once, with
//! the banded system of [`crate::kkt`]. Each step's discrete Lagrangian jet is computed once
//! per linearisation and shared by the two nodes it touches; the linearisation runs inside
//! the factorisation, one node ahead of the elimination.
//!
//! For the schemes with interior control points the interior stages `Y` of every step are
//! unknowns of the same Newton iteration: the residual has the stage rows `g_i = ∂A/∂Y_i`
//! after the node rows, each linearisation condenses a step's stage rows into its two slots
//! (rows `g_a + H_ai Δ`, blocks `H_ab − H_ai H_ii⁻¹ H_ib`, `Δ = −H_ii⁻¹ g_i`; see
//! [`crate::discretisation`]), the band system is solved for the nodes, and the stages move
//! by `α (Δ − Z δe)` with the step `α δe` of their ends. Trial points need first derivatives
//! of `L` only.

use alloc::{vec, vec::Vec};
use core::marker::PhantomData;

use crate::band::FactorError;
use crate::boundary::{Final, FinalRows, Initial};
use crate::certificate::{ActionHessian, Scratch};
use crate::discretisation::{Discretisation, StageUpdate, StageValues, StepJet, StepRows};
use crate::engine::{
    self, Direction, Driver, FLOOR_FACTOR, History, IterationReport, NewtonOptions,
    STAGNATION_FACTOR, SolveReport, row_floor_ratio,
};
use crate::error::{Iterate, SolveError};
use crate::guess::Guess;
use crate::kkt::{
    BandLu, Kkt, KktError, KktSolver, NodeJets, NodeSource, Regularisation, StoredJets,
};
use crate::problem::Problem;
use crate::scales::{self, Scales};
use crate::shape::{StepShape, with_step_shape};
use crate::solution::{Solution, Trajectory};
use crate::solve::workspace::{Layout, sealed::Driven};
use crate::state::{State, Vector};
use crate::system::System;

/// The workspace of the full discretisation: everything its solves need, allocated once for
/// a grid of `N` steps, `k` terminal multipliers and a scheme's interior points;
/// [`Solver::solve_in`](crate::Solver::solve_in) reuses it without allocating.
#[derive(Clone, Debug)]
pub struct FullDiscretisation<const D: usize> {
    steps: usize,
    /// Interior control points per step of the scheme it was made for.
    interior: usize,
    /// Whether `x` holds a start or a solve (the warm start of the next solve).
    loaded: bool,
    pub(crate) x: Vec<State<D>>,
    pub(crate) nu: Vec<f64>,
    /// Discrete momenta of `x`: `p⁻_k` for `k < N`, `p⁺_N`.
    pub(crate) momenta: Vec<State<D>>,
    trial_x: Vec<State<D>>,
    trial_nu: Vec<f64>,
    trial_momenta: Vec<State<D>>,
    /// `F`: the node rows, the final rows, then the stage rows of every step.
    residual: Vec<f64>,
    trial_residual: Vec<f64>,
    /// The right-hand side of the band system (the condensed rows), then its solution.
    delta: Vec<f64>,
    /// `|x|`, flat, and the round-off floor `Σ_j |J_ij||x_j|` of every node row.
    floor: Vec<f64>,
    row_floor: Vec<f64>,
    /// The scales of the current iterate (see [`crate::scales`]): per component, of every
    /// row of `F` and of every node unknown (the layout of `Δ`).
    scales: Scales<D>,
    row_scale: Vec<f64>,
    unknown_scale: Vec<f64>,
    /// The (condensed) step jets of the last linearisation that stored them (a large grid
    /// without inertia control has the factorisation take each jet as it is made, and stores
    /// none), and the final rows of the last linearisation. Made empty with room for all the
    /// jets: a grid that never stores them never writes their memory.
    jets: Vec<StepJet<D>>,
    fin_rows: FinalRows<D>,
    /// Interior stage values of every step (higher-order schemes): unknowns of the solve,
    /// kept as warm starts between solves.
    pub(crate) stages: Vec<StageValues<D>>,
    trial_stages: Vec<StageValues<D>>,
    /// How each step's stages move in the last linearisation's Newton step.
    updates: Vec<StageUpdate<D>>,
    solver: BandLu,
    /// The symmetric Hessian of the discrete action, for inertia-controlled steps and the
    /// certificate of a `Solution`: made by the first solve in the workspace that needs it
    /// (the only allocation of a solve in it), none otherwise.
    hessian: Option<ActionHessian>,
    pub(crate) history: History,
}

impl<const D: usize> FullDiscretisation<D> {
    /// The workspace for the grid, scheme and final conditions of `problem` (allocate once,
    /// reuse for repeated solves).
    pub fn new<S: System<D, M>, const M: usize>(problem: &Problem<'_, S, D, M>) -> Self {
        let l = Layout::of(problem);
        Self::with_layout(l.steps, l.multipliers, l.interior_points)
    }

    /// A workspace for `steps ≥ 1` intervals, `multipliers` terminal multipliers and
    /// `interior` interior control points per step.
    fn with_layout(steps: usize, multipliers: usize, interior: usize) -> Self {
        let steps = steps.max(1);
        let nodes = 2 * D * (steps + 1) + multipliers;
        let rows = nodes + 2 * D * interior * steps;
        let per_step = if interior > 0 { steps } else { 0 };
        Self {
            steps,
            interior,
            loaded: false,
            x: vec![State::zeros(); steps + 1],
            nu: vec![0.0; multipliers],
            momenta: vec![State::zeros(); steps + 1],
            trial_x: vec![State::zeros(); steps + 1],
            trial_nu: vec![0.0; multipliers],
            trial_momenta: vec![State::zeros(); steps + 1],
            residual: vec![0.0; rows],
            trial_residual: vec![0.0; rows],
            delta: vec![0.0; nodes],
            floor: vec![0.0; nodes],
            row_floor: vec![0.0; nodes],
            scales: Scales::new(1.0),
            row_scale: vec![0.0; rows],
            unknown_scale: vec![0.0; nodes],
            jets: Vec::with_capacity(steps),
            fin_rows: FinalRows::empty(multipliers),
            stages: vec![StageValues::new(); steps],
            trial_stages: vec![StageValues::new(); per_step],
            updates: vec![StageUpdate::none(); per_step],
            solver: BandLu::new::<D>(steps, multipliers),
            hessian: None,
            history: History::default(),
        }
    }

    /// The current iterate as a trajectory for a [`Solution`], with the Hessian storage lent
    /// to its certificate (scratch once the solve has ended), and the residual history.
    pub(crate) fn trajectory(&mut self) -> (Trajectory<'_, D>, &History) {
        let trajectory = Trajectory {
            states: &self.x,
            momenta: &self.momenta,
            nu: &self.nu,
            stages: &self.stages,
            scratch: Some(Scratch {
                hessian: &mut self.hessian,
            }),
        };
        (trajectory, &self.history)
    }

    /// Grid intervals `N` the workspace was made for.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Terminal multipliers `k` the workspace was made for.
    pub fn multipliers(&self) -> usize {
        self.nu.len()
    }

    /// Interior control points per step of the scheme the workspace was made for.
    pub fn interior_points(&self) -> usize {
        self.interior
    }

    /// Order of the Newton system of the nodes, `2d(N + 1) + k` (the stage unknowns are
    /// eliminated step by step).
    pub fn unknowns(&self) -> usize {
        self.delta.len()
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

/// The equations of the full discretisation: the discretised model and the two ends.
#[derive(Clone, Copy)]
struct Transcription<'a, S, const D: usize, const M: usize> {
    disc: Discretisation<'a, S, D, M>,
    initial: Initial<D>,
    fin: Final<D>,
}

/// The full discretisation as a Newton [`Driver`], for the step shape `K` of its scheme.
pub(crate) struct FullDriver<'w, 'a, S, K, const D: usize, const M: usize> {
    equations: Transcription<'a, S, D, M>,
    pub ws: &'w mut FullDiscretisation<D>,
    /// The problem (for the inertia of its Hessian).
    problem: Problem<'a, S, D, M>,
    /// Whether steps are inertia-controlled, and the last primal shift `δ` (0: none).
    inertia_control: bool,
    last_shift: f64,
    /// The diagonal of the coupling `b(q0)`: the scale of `λ` at a start with `λ = 0` (see
    /// [`Scales::complete`]).
    coupling: Vector<D>,
    /// A linearisation at the current iterate that no direction has used yet (made by
    /// [`Driver::start`]), with the stage floor ratio it found.
    linearised: Option<f64>,
    /// Whether the last linearisation made the round-off floors of its rows.
    floors_made: bool,
    /// Whether it stored its jets: its floors can be made from them.
    stored: bool,
    /// The primal shift of the matrix in the solver (inertia control), or none: a simplified
    /// step reuses the factors only when they are of the Newton matrix itself.
    regularisation: Option<Regularisation<D>>,
    shape: PhantomData<K>,
}

impl<'w, 'a, S: System<D, M>, K: StepShape, const D: usize, const M: usize>
    FullDriver<'w, 'a, S, K, D, M>
{
    pub fn new(problem: &Problem<'a, S, D, M>, ws: &'w mut FullDiscretisation<D>) -> Self {
        Self {
            equations: Transcription {
                disc: problem.discretisation(),
                initial: problem.initial,
                fin: problem.fin,
            },
            problem: *problem,
            inertia_control: false,
            last_shift: 0.0,
            coupling: initial_coupling(problem),
            linearised: None,
            floors_made: false,
            stored: false,
            regularisation: None,
            ws,
            shape: PhantomData,
        }
    }

    /// The discrete cost `Σ_k c_d(y_k, Y_k, y_{k+1}) + φ(q_N, −λ_N)` of the current iterate
    /// (`trial = false`) or of the trial point; `None` where a step cannot be evaluated.
    fn cost(&self, trial: bool) -> Option<f64> {
        let ws = &*self.ws;
        let (x, momenta) = if trial {
            (&ws.trial_x, &ws.trial_momenta)
        } else {
            (&ws.x, &ws.momenta)
        };
        let stages = if trial && K::INTERIOR > 0 {
            &ws.trial_stages
        } else {
            &ws.stages
        };
        let n = x.len() - 1;
        let disc = &self.equations.disc;
        let mut cost = 0.0;
        for k in 0..n {
            cost += (disc.at_step(k))
                .step_cost_and_controls(&x[k], &x[k + 1], &stages[k], |_, _| {})
                .ok()?;
        }
        let fin = &self.equations.fin;
        Some(cost + fin.terminal_cost(disc.model(), &x[n].q, &(-momenta[n].lam)))
    }
}

/// The diagonal of the coupling `b(q0)` at the initial state (zeros where the model cannot
/// evaluate it).
fn initial_coupling<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
) -> Vector<D> {
    let b = problem.model().coupling(&problem.initial.q0);
    b.map_or(Vector::zeros(), |b| b.diagonal())
}

/// What a linearisation writes besides the residual: the condensed step jets, the stage
/// updates, the condensed rows (the right-hand side of the band system) and, with a
/// tolerance, the largest ratio of a stage row to its round-off floor.
struct Linearisation<'l, const D: usize> {
    jets: Jets<'l, D>,
    updates: &'l mut [StageUpdate<D>],
    rhs: &'l mut [f64],
    stage_floor_ratio: f64,
    tolerance: f64,
    /// The scales of the stage rows (those of the DEL rows at the current iterate).
    stage_scale: State<D>,
}

/// Where a linearisation keeps its step jets: all of them (the inertia of the Hessian reads
/// them before the factorisation), or the last two, which are all the factorisation reads
/// when it takes each node's rows as soon as they are made (the jets of a large grid do not
/// fit in the cache: stored, they are written to memory and read back).
enum Jets<'l, const D: usize> {
    All(&'l mut [StepJet<D>]),
    LastTwo([StepJet<D>; 2]),
}

impl<const D: usize> Jets<'_, D> {
    /// The slot of the jet of step `k`.
    #[inline(always)]
    fn slot(&mut self, k: usize) -> &mut StepJet<D> {
        match self {
            Self::All(jets) => &mut jets[k],
            Self::LastTwo(jets) => &mut jets[k % 2],
        }
    }

    /// The jet of step `k` (one of the last two made, for `LastTwo`).
    #[inline(always)]
    fn get(&self, k: usize) -> &StepJet<D> {
        match self {
            Self::All(jets) => &jets[k],
            Self::LastTwo(jets) => &jets[k % 2],
        }
    }
}

/// An evaluation of `F` at `(x, ν, stages)`, node by node: `F` into `out` and the discrete
/// momenta into `momenta` (and with a [`Linearisation`] that too).
struct Sweep<'e, const D: usize> {
    at: (&'e [State<D>], &'e [f64], &'e [StageValues<D>]),
    out: &'e mut [f64],
    momenta: &'e mut [State<D>],
    /// D1 of step k is needed at node k, D2 at node k + 1: the previous D2s (of the rows and
    /// of the condensed rows).
    prev: (State<D>, State<D>),
    /// Stands in for the stage update of a two-point step.
    spare: StageUpdate<D>,
}

impl<'e, const D: usize> Sweep<'e, D> {
    fn new(
        at: (&'e [State<D>], &'e [f64], &'e [StageValues<D>]),
        (out, momenta): (&'e mut [f64], &'e mut [State<D>]),
    ) -> Self {
        Self {
            at,
            out,
            momenta,
            prev: (State::zeros(), State::zeros()),
            spare: StageUpdate::none(),
        }
    }
}

impl<'a, S: System<D, M>, const D: usize, const M: usize> Transcription<'a, S, D, M> {
    /// `F` at the sweep's point, all of it (and with `lin` the linearisation), and the final
    /// rows (with their Jacobian with `lin`).
    fn evaluate<K: StepShape>(
        &self,
        sweep: &mut Sweep<'_, D>,
        mut lin: Option<&mut Linearisation<'_, D>>,
    ) -> Result<FinalRows<D>, SolveError> {
        for k in 0..sweep.at.0.len() - 1 {
            self.sweep_step::<K>(sweep, lin.as_deref_mut(), k)?;
        }
        self.sweep_end::<K>(sweep, lin)
    }

    /// The rows of node `k < N` of the sweep (and with its linearisation the jet of step `k`
    /// and its condensed rows).
    #[inline(always)]
    fn sweep_step<K: StepShape>(
        &self,
        sweep: &mut Sweep<'_, D>,
        mut lin: Option<&mut Linearisation<'_, D>>,
        k: usize,
    ) -> Result<(), SolveError> {
        let (x, nu, stages) = sweep.at;
        let (n, d2) = (x.len() - 1, 2 * D);
        let nodes = d2 * (n + 1) + nu.len();
        let (node_rows, stage_rows) = sweep.out.split_at_mut(nodes);
        let rows = self
            .step_rows::<K>(k, (x, stages), lin.as_deref_mut(), &mut sweep.spare)
            .map_err(|e| e.at_node(k))?;
        sweep.momenta[k] = -rows.d1;
        self.node_row(k, (x, &sweep.momenta[k]), sweep.prev.0 + rows.d1, node_rows);
        sweep.prev.0 = rows.d2;
        let stage_row = &mut stage_rows[d2 * K::INTERIOR * k..d2 * K::INTERIOR * (k + 1)];
        for (j, g) in rows.interior[..K::INTERIOR].iter().enumerate() {
            g.write_to(&mut stage_row[d2 * j..d2 * (j + 1)]);
        }
        if let Some(lin) = lin {
            let jet = lin.jets.get(k);
            let condensed = sweep.prev.1 + jet.d1;
            let (d1, d2) = (jet.d1, jet.d2);
            self.node_row(k, (x, &(-d1)), condensed, lin.rhs);
            sweep.prev.1 = d2;
            lin.stage_floor_ratio = lin.stage_floor_ratio.max(stage_floor_ratio(
                &rows,
                K::INTERIOR,
                (&lin.stage_scale, lin.tolerance),
            ));
        }
        Ok(())
    }

    /// The final rows of the sweep, after all its steps: returns them (with their Jacobian
    /// when it linearises).
    fn sweep_end<K: StepShape>(
        &self,
        sweep: &mut Sweep<'_, D>,
        lin: Option<&mut Linearisation<'_, D>>,
    ) -> Result<FinalRows<D>, SolveError> {
        let (x, nu, _) = sweep.at;
        let (n, d2) = (x.len() - 1, 2 * D);
        let prev = sweep.prev;
        sweep.momenta[n] = prev.0;
        let model = self.disc.model();
        let rows = self.fin.rows(model, (&x[n], &prev.0, nu), lin.is_some());
        let nodes = d2 * (n + 1) + nu.len();
        sweep.out[d2 * n..nodes].copy_from_slice(rows.residual());
        if !rows.residual().iter().all(|r| r.is_finite()) {
            return Err(SolveError::NonFiniteResidual {
                iteration: 0,
                node: n,
            });
        }
        let Some(lin) = lin else {
            return Ok(rows);
        };
        if K::INTERIOR == 0 {
            lin.rhs[d2 * n..].copy_from_slice(rows.residual());
        } else {
            // The final rows at the condensed momentum: the linearised rows to O(|Δ|²).
            let condensed = self.fin.rows(model, (&x[n], &prev.1, nu), false);
            lin.rhs[d2 * n..].copy_from_slice(condensed.residual());
        }
        Ok(rows)
    }

    /// The rows of step `k` (a linearisation with `lin`; `spare` stands in for the stage
    /// update of a two-point step). Errors carry node 0.
    #[inline(always)]
    fn step_rows<K: StepShape>(
        &self,
        k: usize,
        (x, stages): (&[State<D>], &[StageValues<D>]),
        lin: Option<&mut Linearisation<'_, D>>,
        spare: &mut StageUpdate<D>,
    ) -> Result<StepRows<D>, SolveError> {
        let disc = self.disc.at_step(k);
        let ends = (&x[k], &x[k + 1]);
        let stage = &stages[k];
        let rows = match lin {
            Some(lin) => {
                let update = lin.updates.get_mut(k).unwrap_or(spare);
                K::linearise(&disc, ends, stage, (lin.jets.slot(k), update), true)
            }
            None => K::rows(&disc, ends, stage),
        };
        let rows = rows.map_err(|source| SolveError::Model {
            iteration: 0,
            node: 0,
            source,
        })?;
        let interior = rows.interior[..K::INTERIOR].iter().all(State::is_finite);
        if rows.d1.is_finite() && rows.d2.is_finite() && interior {
            Ok(rows)
        } else {
            Err(SolveError::NonFiniteResidual {
                iteration: 0,
                node: 0,
            })
        }
    }

    /// Writes the row of node `k`: the initial rows at `p⁻_0 = momentum` for `k = 0`, else
    /// the DEL row `del`.
    fn node_row(
        &self,
        k: usize,
        (x, momentum): (&[State<D>], &State<D>),
        del: State<D>,
        out: &mut [f64],
    ) {
        let row = if k == 0 {
            self.initial.residual(&x[0], momentum)
        } else {
            del
        };
        row.write_to(&mut out[2 * D * k..2 * D * (k + 1)]);
    }
}

/// The largest [`row_floor_ratio`] over the `interior` stage rows of a step (floors
/// `Σ_j |∂g_i/∂Y_j||Y_j|`), `s_i` the scales of DEL rows (`scale`).
fn stage_floor_ratio<const D: usize>(
    rows: &StepRows<D>,
    interior: usize,
    (scale, tol): (&State<D>, f64),
) -> f64 {
    let mut ratio = 0.0_f64;
    let scale = scale.q.iter().chain(scale.lam.iter());
    for (g, floor) in rows.interior[..interior].iter().zip(&rows.floors) {
        let parts = g.q.iter().chain(g.lam.iter());
        let floors = floor.q.iter().chain(floor.lam.iter());
        for ((g, f), s) in parts.zip(floors).zip(scale.clone()) {
            ratio = ratio.max(row_floor_ratio(*g, *f, *s, tol));
        }
    }
    ratio
}

/// The scales of the iterate `(x, ν)` (see [`crate::scales`]; its velocities and momenta
/// from the differences of its nodes, `q̇ ≈ Δq/h`, `p_q ≈ −Δλ/h`, so that they are known
/// before any evaluation), completed with the coupling `b̄`; from them the scale of every row
/// of `F` (`row_scale`: the node rows, the final rows, the stage rows) and of every node
/// unknown (`unknown_scale`). The `ψ` rows take their gradients from `fin_rows`, the last
/// final rows with a Jacobian.
fn measure_scales<const D: usize>(
    ends: (&Initial<D>, &Final<D>, &FinalRows<D>),
    (x, nu): (&[State<D>], &[f64]),
    (horizon, nodes, coupling): (f64, Option<&[f64]>, &Vector<D>),
    (row_scale, unknown_scale): (&mut [f64], &mut [f64]),
) -> Scales<D> {
    let (initial, fin, fin_rows) = ends;
    let (n, d2) = (x.len() - 1, 2 * D);
    let step = |k: usize| match nodes {
        Some(t) if k + 1 < t.len() => t[k + 1] - t[k],
        _ => horizon / n as f64,
    };
    let mut s = Scales::new(horizon);
    for (k, y) in x.iter().enumerate() {
        let next = x.get(k + 1).unwrap_or(y);
        let h = step(k);
        let p = State::new((y.lam - next.lam) / h, (y.q - next.q) / h);
        s.observe(y, &p);
    }
    s.observe_ends(initial, fin);
    s.observe_multipliers(nu);
    s.complete(coupling, n);
    let nodes = d2 * (n + 1) + nu.len();
    let (node_rows, stage_rows) = row_scale.split_at_mut(nodes);
    for i in 0..D {
        (node_rows[i], node_rows[D + i]) = (s.position(i), s.velocity[i]);
    }
    for row in node_rows[d2..d2 * n].chunks_exact_mut(d2) {
        s.del_rows().write_to(row);
    }
    s.final_rows(fin, fin_rows, &mut node_rows[d2 * n..]);
    for row in stage_rows.chunks_exact_mut(d2) {
        s.del_rows().write_to(row);
    }
    for unknown in unknown_scale[..d2 * (n + 1)].chunks_exact_mut(d2) {
        s.node_unknowns().write_to(unknown);
    }
    unknown_scale[d2 * (n + 1)..].fill(s.multiplier);
    s
}

/// The unknowns `(x, ν)`, flat, in the order of the Newton system.
fn unknowns<'x, const D: usize>(
    (x, nu): (&'x [State<D>], &'x [f64]),
) -> impl Iterator<Item = f64> + 'x {
    let nodes = x.iter().flat_map(|y| y.q.iter().chain(y.lam.iter()));
    nodes.chain(nu.iter()).copied()
}

/// `|x|`, flat (the unknowns in the order of the Newton system).
fn absolute_values<const D: usize>((x, nu): (&[State<D>], &[f64]), out: &mut [f64]) {
    for (a, y) in out.chunks_exact_mut(2 * D).zip(x.iter()) {
        for (a, v) in a.iter_mut().zip(y.q.iter().chain(y.lam.iter())) {
            *a = v.abs();
        }
    }
    let nu_col = 2 * D * x.len();
    for (a, v) in out[nu_col..].iter_mut().zip(nu) {
        *a = v.abs();
    }
}

/// `‖C‖₁` over the rows of `residual` that are constraints of the direct transcription: the
/// initial rows, the `λ` rows of the DEL equations (the discrete dynamics), the final rows of
/// fixed components, the terminal constraints `ψ = 0` and the `λ` rows of the interior stages
/// (not the stationarity rows in `q` and the free final velocity).
fn constraint_violation<const D: usize>(
    fin: &Final<D>,
    (n, multipliers): (usize, usize),
    residual: &[f64],
) -> f64 {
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
    let nodes = d2 * (n + 1) + multipliers;
    sum += l1(&residual[d2 * (n + 1)..nodes]);
    let stages = residual[nodes..].chunks_exact(d2);
    sum + stages.map(|row| l1(&row[D..])).sum::<f64>()
}

/// The smallest shift `δ` of the Hessian's primal diagonal (from `δ₀ = 10⁻⁴ h`, growing by
/// 100 the first time and by 8 after, starting at a third of the last one: IPOPT's rule)
/// that gives it the inertia of a minimum at the current linearisation (in `ws.jets`): 0 when it has it
/// already, or when no shift up to `10¹⁰ h` does (then the plain Newton step is taken).
fn primal_shift<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    ws: &mut FullDiscretisation<D>,
    last: &mut f64,
) -> f64 {
    let n = problem.steps;
    let minimum = ActionHessian::minimum(problem);
    let end = (&ws.x[n], &ws.momenta[n], &ws.nu[..]);
    let hessian = ws
        .hessian
        .get_or_insert_with(|| ActionHessian::with_capacity::<D>(n, ws.nu.len()));
    let mut has_minimum_inertia =
        |delta: f64| hessian.inertia(problem, &ws.jets[..], end, delta) == Some(minimum);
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

/// The error of a factorisation of the Newton matrix on `steps` steps.
fn singular<const D: usize>(e: KktError<SolveError>, steps: usize) -> SolveError {
    let row = match e {
        KktError::Source(e) => return e,
        KktError::Band(FactorError::Pivot(p)) => p.row,
        KktError::Band(FactorError::Stopped { rows }) => rows,
    };
    SolveError::SingularJacobian {
        iteration: 0,
        node: (row / (2 * D)).min(steps),
    }
}

/// `Δ = −F'⁻¹ r` in place of the rows `r` in `delta`, with the factors in `solver`; with
/// `forwarded`, `r` is the right-hand side the factorisation took along (see
/// [`KktSolver::solve_forwarded`]).
fn newton_correction(
    solver: &mut BandLu,
    delta: &mut [f64],
    forwarded: bool,
) -> Result<(), SolveError> {
    if forwarded && solver.solve_forwarded(delta).is_ok() {
        return Ok(());
    }
    for d in delta.iter_mut() {
        *d = -*d;
    }
    solver
        .solve_in_place(delta)
        .map_err(|_| SolveError::SingularJacobian {
            iteration: 0,
            node: 0,
        })
}

/// Whether the residual rows `residual` (scales `row_scale`) at `(x, ν)` (scales
/// `unknown_scale`) are so far above the round-off floors of a weighed matrix with largest
/// entry `max_abs` (see [`BandLu`]) that the floors cannot matter: some row above
/// STAGNATION_FACTOR · s_i (tol + ε·U) for the bound
/// U = 4 max|Ĵ| · (6d + k) · max_j |x_j|/X_j ≥ every floor / s_i (the 4 for the weights'
/// rounding to powers of two).
fn far_from_round_off(
    x: impl Iterator<Item = f64>,
    (residual, row_scale, unknown_scale): (&[f64], &[f64], &[f64]),
    (max_abs, row_entries): (f64, usize),
    tolerance: f64,
) -> bool {
    let x_max = x
        .zip(unknown_scale)
        .fold(0.0_f64, |m, (x, s)| m.max(scales::relative(x, *s)));
    let bound = 4.0 * f64::EPSILON * max_abs * row_entries as f64 * x_max;
    let mut rows = residual.iter().zip(row_scale);
    rows.any(|(r, s)| scales::relative(*r, *s) > STAGNATION_FACTOR * (tolerance + bound))
}

/// The scales of the rows of `F` and of the unknowns (see [`measure_scales`]).
type RowAndUnknownScales<'s> = (&'s [f64], &'s [f64]);

/// The [`Direction`] of the correction `delta` at `(x, ν)` with residual `residual`: tested
/// against the round-off floors `row_floor` of its rows when they are given (near round-off),
/// untested otherwise; the rows and unknowns measured by their `scales`.
fn measured_direction<const D: usize>(
    (x, nu): (&[State<D>], &[f64]),
    (residual, delta): (&[f64], &[f64]),
    (row_floor, scales): (Option<&[f64]>, RowAndUnknownScales<'_>),
    tolerance: f64,
) -> Result<Direction, SolveError> {
    let Some(row_floor) = row_floor else {
        return Direction::untested(delta);
    };
    let (row_scale, unknown_scale) = scales;
    let unknowns = unknowns((x, nu)).zip(unknown_scale.iter().copied());
    let rows = (residual, row_floor, Some(&row_scale[..residual.len()]));
    Direction::new(delta, rows, unknowns, tolerance)
}

/// The nodes of a linearisation made as the factorisation reaches them (see
/// [`NodeSource`]): the sweep linearises step `k` for node `k`, the final rows for node `N`.
struct Linearising<'t, 'e, 'a, S, K, const D: usize, const M: usize> {
    equations: &'t Transcription<'a, S, D, M>,
    sweep: Sweep<'e, D>,
    lin: Linearisation<'e, D>,
    fin: &'e mut FinalRows<D>,
    shape: PhantomData<K>,
}

impl<S: System<D, M>, K: StepShape, const D: usize, const M: usize> NodeSource<D>
    for Linearising<'_, '_, '_, S, K, D, M>
{
    type Error = SolveError;
    const ALL_AT_ONCE: bool = false;

    #[inline(always)]
    fn node<R>(
        &mut self,
        k: usize,
        rows: impl FnOnce(NodeJets<'_, D>) -> R,
    ) -> Result<R, SolveError> {
        let n = self.sweep.at.0.len() - 1;
        let (sweep, lin) = (&mut self.sweep, Some(&mut self.lin));
        if k >= n {
            *self.fin = self.equations.sweep_end::<K>(sweep, lin)?;
        } else {
            self.equations.sweep_step::<K>(sweep, lin, k)?;
        }
        let lin = &self.lin;
        Ok(rows(match k {
            _ if k >= n => NodeJets::Last(lin.jets.get(n - 1), self.fin),
            0 => NodeJets::First(lin.jets.get(0)),
            _ => NodeJets::Between(lin.jets.get(k - 1), lin.jets.get(k)),
        }))
    }

    fn rhs(&self) -> Option<&[f64]> {
        Some(self.lin.rhs)
    }
}

/// Bytes of step jets above which a linearisation runs inside the factorisation instead of
/// storing all its jets first: about what a core's L2 cache holds beside the band. Below it
/// the stored jets are still in the cache when the factorisation reads them, and a jet read
/// right after it is written waits for its stores to reach the cache (a receding-horizon
/// re-solve at N = 40 took 19.5 µs streamed, 17–18 µs stored); above it the stored jets go
/// to memory and back (at N = 10⁵, 58 MB each way per linearisation).
const STREAMED_JETS: usize = 1 << 20;

impl<S: System<D, M>, K: StepShape, const D: usize, const M: usize> FullDriver<'_, '_, S, K, D, M> {
    /// Linearises at the current iterate and factorises the Newton matrix there: the
    /// residual, the stage updates, the final rows, the right-hand side of the band system (in
    /// `ws.delta`) and, unless the residual already there (`known`) is far from round-off for
    /// the last matrix factorised, the round-off floors of its rows (in `ws.row_floor`);
    /// returns the largest ratio of a stage row to its round-off floor.
    ///
    /// On a large grid (see [`STREAMED_JETS`]) without inertia control each node's rows are
    /// made just before the factorisation eliminates them, from the last two step jets:
    /// nothing is written to memory between the model's derivatives and the elimination but
    /// the factors. Otherwise all the jets are stored first (the inertia of the Hessian that
    /// sets the shift of inertia control reads them all), and the factorisation reads them
    /// node by node.
    fn linearise_and_factor(&mut self, tolerance: f64, known: bool) -> Result<f64, SolveError> {
        let ws = &mut *self.ws;
        let jet_bytes = ws.steps * core::mem::size_of::<StepJet<D>>();
        let streamed = !self.inertia_control && jet_bytes > STREAMED_JETS;
        // Stored jets give the floors later, when the direction needs them; streamed ones
        // only now, as the rows are written.
        let at = (&ws.x[..], &ws.nu[..]);
        let rows = (&ws.residual[..], &ws.row_scale[..], &ws.unknown_scale[..]);
        let matrix = (ws.solver.max_abs(), 6 * D + ws.nu.len());
        let far = || far_from_round_off(unknowns(at), rows, matrix, tolerance);
        self.floors_made = streamed && (!known || !far());
        if self.floors_made {
            absolute_values(at, &mut ws.floor);
        }
        (self.stored, self.regularisation) = (!streamed, None);
        let jets = if streamed {
            Jets::LastTwo([StepJet::zeros(); 2])
        } else {
            // Within the capacity the workspace was made with: no allocation.
            ws.jets.resize(ws.steps, StepJet::zeros());
            Jets::All(&mut ws.jets)
        };
        let mut lin = Linearisation {
            jets,
            updates: &mut ws.updates,
            rhs: &mut ws.delta,
            stage_floor_ratio: 0.0,
            tolerance,
            stage_scale: ws.scales.del_rows(),
        };
        let mut sweep = Sweep::new(
            (&ws.x, &ws.nu, &ws.stages),
            (&mut ws.residual, &mut ws.momenta),
        );
        let steps = ws.steps;
        if !streamed {
            ws.fin_rows = self.equations.evaluate::<K>(&mut sweep, Some(&mut lin))?;
            let ratio = lin.stage_floor_ratio;
            self.factor_stored()?;
            return Ok(ratio);
        }
        let floors = (self.floors_made).then_some((&ws.floor[..], &mut ws.row_floor[..]));
        let mut source = Linearising::<S, K, D, M> {
            equations: &self.equations,
            sweep,
            lin,
            fin: &mut ws.fin_rows,
            shape: PhantomData,
        };
        let kkt = Kkt {
            steps,
            regularisation: None,
        };
        let factored = ws.solver.factor(&kkt, &mut source, floors);
        factored.map_err(|e| singular::<D>(e, steps))?;
        Ok(source.lin.stage_floor_ratio)
    }

    /// Measures the scales of the current iterate (whenever it changes), and weighs the
    /// rows and columns of the next factorisation by them.
    fn measure(&mut self) {
        let ws = &mut *self.ws;
        let eq = &self.equations;
        ws.scales = measure_scales(
            (&eq.initial, &eq.fin, &ws.fin_rows),
            (&ws.x, &ws.nu),
            (self.problem.horizon(), self.problem.nodes, &self.coupling),
            (&mut ws.row_scale, &mut ws.unknown_scale),
        );
        let nodes = ws.unknown_scale.len();
        ws.solver.weigh(&ws.row_scale[..nodes], &ws.unknown_scale);
    }

    /// Factorises the Newton matrix of the stored linearisation (shifted with inertia
    /// control).
    fn factor_stored(&mut self) -> Result<(), SolveError> {
        if self.inertia_control {
            self.regularisation = self.shifted();
        }
        let ws = &mut *self.ws;
        let kkt = Kkt {
            steps: ws.steps,
            regularisation: self.regularisation,
        };
        let mut stored = StoredJets {
            jets: &ws.jets,
            fin: &ws.fin_rows,
            rhs: Some(&ws.delta),
        };
        let factored = ws.solver.factor(&kkt, &mut stored, None);
        factored.map_err(|e| singular::<D>(e.map_source(), kkt.steps))
    }

    /// The primal shift that gives the Hessian at the stored linearisation the inertia of a
    /// minimum (see [`primal_shift`]), as the regularisation of the Newton matrix.
    fn shifted(&mut self) -> Option<Regularisation<D>> {
        let shift = primal_shift(&self.problem, self.ws, &mut self.last_shift);
        let (q_free, v_free) = self.equations.fin.free_components();
        (shift > 0.0).then_some(Regularisation {
            delta: shift,
            q_free,
            v_free,
        })
    }

    /// `max |ΔY_j| / (tol s_j + 10³ ε |Y_j|)` over the stage corrections
    /// `ΔY_j = Δ_j − Z_j,0 δy_k − Z_j,1 δy_{k+1}` of the Newton step in `ws.delta`, `s_j` the
    /// scales of node unknowns.
    fn stage_step_ratio(&self, tolerance: f64) -> f64 {
        let ws = &*self.ws;
        let scheme = self.equations.disc.scheme();
        let dy = |k: usize| State::<D>::from_slice(&ws.delta[2 * D * k..2 * D * (k + 1)]);
        let scale = ws.scales.node_unknowns();
        let scale = scale.q.iter().chain(scale.lam.iter());
        let mut ratio = 0.0_f64;
        for (k, update) in ws.updates.iter().enumerate() {
            let points = ws.stages[k].points(scheme, &ws.x[k], &ws.x[k + 1]);
            let mut moved = ws.stages[k];
            moved.apply(scheme, (update, 1.0), (&dy(k), &dy(k + 1)));
            let after = moved.points(scheme, &(ws.x[k] + dy(k)), &(ws.x[k + 1] + dy(k + 1)));
            for j in 1..=K::INTERIOR {
                let step = after[j] - points[j];
                let pairs = (step.q.iter().chain(step.lam.iter()))
                    .zip(points[j].q.iter().chain(points[j].lam.iter()))
                    .zip(scale.clone());
                let triples = pairs.map(|((d, y), s)| (*d, *y, *s));
                ratio = ratio.max(engine::step_ratio(triples, tolerance));
            }
        }
        ratio
    }
}

impl<S: System<D, M>, K: StepShape, const D: usize, const M: usize> Driver
    for FullDriver<'_, '_, S, K, D, M>
{
    fn history(&mut self) -> &mut History {
        &mut self.ws.history
    }

    fn polishes(&self) -> bool {
        true
    }

    fn evaluate(&mut self) -> Result<(), SolveError> {
        self.linearised = None;
        let ws = &mut *self.ws;
        let mut sweep = Sweep::new(
            (&ws.x, &ws.nu, &ws.stages),
            (&mut ws.residual, &mut ws.momenta),
        );
        self.equations.evaluate::<K>(&mut sweep, None)?;
        Ok(())
    }

    fn start(&mut self, tolerance: f64) -> Result<(), SolveError> {
        self.measure();
        // Two-point steps only: linearising a step with stages also solves its stage
        // equations, which moves the stages away from the starting point.
        if K::INTERIOR == 0 {
            if let Ok(ratio) = self.linearise_and_factor(tolerance, false) {
                self.linearised = Some(ratio);
                return Ok(());
            }
        }
        self.evaluate()
    }

    fn residual(&self) -> f64 {
        scales::relative_norms(&self.ws.residual, &self.ws.row_scale).1
    }

    fn residual_norm(&self) -> f64 {
        scales::relative_norms(&self.ws.residual, &self.ws.row_scale).0
    }

    fn direction(&mut self, tolerance: f64) -> Result<Direction, SolveError> {
        let stage_floor_ratio = match self.linearised.take() {
            Some(ratio) => ratio,
            None => self.linearise_and_factor(tolerance, true)?,
        };
        let ws = &mut *self.ws;
        newton_correction(&mut ws.solver, &mut ws.delta, true)?;
        let nodes = ws.delta.len();
        let at = (&ws.x[..], &ws.nu[..]);
        let residual = &ws.residual[..nodes];
        let rows = (residual, &ws.row_scale[..nodes], &ws.unknown_scale[..]);
        let matrix = (ws.solver.max_abs(), 6 * D + ws.nu.len());
        let near = !far_from_round_off(unknowns(at), rows, matrix, tolerance);
        if near && !self.floors_made && self.stored {
            absolute_values(at, &mut ws.floor);
            let kkt = Kkt {
                steps: ws.steps,
                regularisation: self.regularisation,
            };
            let stored = StoredJets {
                jets: &ws.jets,
                fin: &ws.fin_rows,
                rhs: None,
            };
            kkt.row_floors(&stored, &ws.floor, &mut ws.row_floor);
            self.floors_made = true;
        }
        // Floors not made near round-off (a streamed linearisation skipped them, the last
        // matrix allowing it and this one not): the test waits for the next linearisation.
        let floors = (near && self.floors_made).then_some(&ws.row_floor[..]);
        let scales = (&ws.row_scale[..], &ws.unknown_scale[..]);
        let mut direction =
            measured_direction(at, (residual, &ws.delta), (floors, scales), tolerance)?;
        direction.regularised = self.regularisation.is_some();
        if K::INTERIOR > 0 && direction.floor_ratio.is_finite() {
            direction.floor_ratio = direction.floor_ratio.max(stage_floor_ratio);
            if direction.floor_ratio <= FLOOR_FACTOR {
                direction.step_ratio = direction.step_ratio.max(self.stage_step_ratio(tolerance));
            }
        }
        Ok(direction)
    }

    fn reused_direction(&mut self) -> Option<Result<Direction, SolveError>> {
        // The condensed rows need the stages' Hessians at the new point; a shifted matrix is
        // not the Newton matrix.
        if K::INTERIOR > 0 || self.regularisation.is_some() {
            return None;
        }
        let ws = &mut *self.ws;
        let nodes = ws.delta.len();
        ws.delta.copy_from_slice(&ws.residual[..nodes]);
        if let Err(e) = newton_correction(&mut ws.solver, &mut ws.delta, false) {
            return Some(Err(e));
        }
        Some(Direction::untested(&ws.delta))
    }

    fn trial(&mut self, alpha: f64) -> Result<(f64, f64), SolveError> {
        let ws = &mut *self.ws;
        let dy = |k: usize| alpha * State::<D>::from_slice(&ws.delta[2 * D * k..2 * D * (k + 1)]);
        for (k, (t, y)) in ws.trial_x.iter_mut().zip(&ws.x).enumerate() {
            *t = *y + dy(k);
        }
        let off = 2 * D * ws.x.len();
        for (j, (t, v)) in ws.trial_nu.iter_mut().zip(&ws.nu).enumerate() {
            *t = v + alpha * ws.delta[off + j];
        }
        // Two-point steps have no stages to move.
        let stages = if K::INTERIOR > 0 {
            let scheme = self.equations.disc.scheme();
            for (k, (t, update)) in ws.trial_stages.iter_mut().zip(&ws.updates).enumerate() {
                *t = ws.stages[k];
                t.apply(scheme, (update, alpha), (&dy(k), &dy(k + 1)));
            }
            &ws.trial_stages
        } else {
            &ws.stages
        };
        let mut sweep = Sweep::new(
            (&ws.trial_x, &ws.trial_nu, stages),
            (&mut ws.trial_residual, &mut ws.trial_momenta),
        );
        self.equations.evaluate::<K>(&mut sweep, None)?;
        // Measured by the scales of the current iterate, as its residual is.
        Ok(scales::relative_norms(&ws.trial_residual, &ws.row_scale))
    }

    fn accept(&mut self) {
        self.linearised = None;
        let ws = &mut *self.ws;
        core::mem::swap(&mut ws.x, &mut ws.trial_x);
        core::mem::swap(&mut ws.nu, &mut ws.trial_nu);
        core::mem::swap(&mut ws.momenta, &mut ws.trial_momenta);
        core::mem::swap(&mut ws.residual, &mut ws.trial_residual);
        if K::INTERIOR > 0 {
            core::mem::swap(&mut ws.stages, &mut ws.trial_stages);
        }
        self.measure();
    }

    fn merit(&self, trial: bool) -> Option<(f64, f64)> {
        let cost = self.cost(trial).filter(|c| c.is_finite())?;
        let ws = &*self.ws;
        let residual = if trial {
            &ws.trial_residual
        } else {
            &ws.residual
        };
        let (n, fin) = (ws.x.len() - 1, &self.equations.fin);
        Some((cost, constraint_violation(fin, (n, ws.nu.len()), residual)))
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

impl<const D: usize> Driven<D> for FullDiscretisation<D> {
    fn layout_fits(&self, layout: &Layout) -> Result<(), &'static str> {
        let own = Layout {
            steps: self.steps,
            multipliers: self.nu.len(),
            interior_points: self.interior,
        };
        own.holds(layout, true)
    }

    fn holds_iterate(&self) -> bool {
        self.loaded
    }

    fn has_inertia_control(&self) -> bool {
        true
    }

    fn takes_node_times(&self) -> bool {
        true
    }

    fn start_from<S: System<D, M>, const M: usize>(
        &mut self,
        problem: &Problem<'_, S, D, M>,
        guess: &Guess<'_, D, M>,
    ) {
        for k in 0..=problem.steps {
            self.x[k] = guess.state(problem, k);
        }
        guess.multipliers(&mut self.nu);
        // A previous solution on the same grid and scheme also gives its stages; one on
        // another grid gives nodes close to the solution, whose stages are then solved for
        // (from a cold guess the stages start on the chord: solving for them there costs
        // about a quarter of a solve and does not pay).
        match guess.solution() {
            Some(sol)
                if sol.scheme == problem.scheme
                    && sol.stage_values().len() == self.stages.len() =>
            {
                self.stages.copy_from_slice(sol.stage_values())
            }
            Some(_) => stationary_stages(problem, self),
            None => self.stages.fill(StageValues::new()),
        }
        self.loaded = true;
    }

    fn run<'o, S: System<D, M>, const M: usize>(
        &mut self,
        problem: &Problem<'_, S, D, M>,
        options: &NewtonOptions,
        observer: Option<&mut (dyn FnMut(&IterationReport) + Send + 'o)>,
    ) -> Result<SolveReport, SolveError> {
        with_step_shape!(problem.scheme, K => {
            let mut driver = FullDriver::<S, K, D, M>::new(problem, self);
            driver.inertia_control = options.inertia_control;
            let report = engine::run(&mut driver, options, observer)?;
            // A solve in a workspace answers as `solve()` does: converged equations with a
            // cost that overflows (far-off targets) are not a solution.
            match driver.cost(false) {
                Some(cost) if cost.is_finite() => Ok(report),
                cost => Err(SolveError::NonFiniteCost {
                    iterations: report.iterations,
                    cost: cost.unwrap_or(f64::NAN),
                }),
            }
        })
    }

    fn solution<S: System<D, M>, const M: usize>(
        &mut self,
        problem: &Problem<'_, S, D, M>,
        report: &SolveReport,
    ) -> Result<Solution<D, M>, SolveError> {
        let (trajectory, history) = self.trajectory();
        Solution::new(problem, trajectory, report, history)
    }
}

/// Starts the interior stages of every step at a stationary point of its stage equations for
/// the guessed nodes (the chord where the step has none within reach): a warm start from a
/// solution on another grid then starts the joint iteration as close as its nodes allow.
fn stationary_stages<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    ws: &mut FullDiscretisation<D>,
) {
    ws.stages.fill(StageValues::new());
    if problem.scheme.interior_points() == 0 {
        return;
    }
    let disc = problem.discretisation();
    for (k, stages) in ws.stages.iter_mut().enumerate() {
        if let Ok(solved) = disc.at_step(k).stationary_stages(&ws.x[k], &ws.x[k + 1]) {
            *stages = solved;
        }
    }
}
