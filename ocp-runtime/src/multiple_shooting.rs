//! Multiple shooting on the discrete flow with `K` segments: unknowns `(y, p)` at the
//! segment starts (only `(λ_0, p_{q,0})` for the first, whose `q_0` and `p_{λ,0}` the initial
//! state fixes) and `ν`; rows: the matching conditions `end_j − start_{j+1} = 0` and the final
//! rows. The Jacobian is block bidiagonal, solved as a band matrix.
//!
//! Column layout: `(λ_0, p_{q,0})` in `0 .. 2d`, segment start `j ≥ 1` in
//! `2d + 4d(j − 1) ..`, ordered `(q, λ, p_q, p_λ)`, then `ν`.

use alloc::{vec, vec::Vec};

use crate::band::BandMatrix;
use crate::boundary::{Final, FinalRows, Initial};
use crate::discretisation::StageValues;
use crate::engine::{
    self, Direction, Driver, History, IterationReport, NewtonOptions, SolveReport,
};
use crate::error::{Iterate, SolveError};
use crate::flow::{Flow, Sensitivity};
use crate::guess::Guess;
use crate::problem::Problem;
use crate::scales::{self, Scales};
use crate::shape::{StepShape, with_step_shape};
use crate::solution::{Solution, Trajectory};
use crate::solve::workspace::{Layout, sealed::Driven};
use crate::state::{State, Vector};
use crate::system::System;
use core::marker::PhantomData;

/// A point `(y, p)` of the discrete phase space.
type Phase<const D: usize> = (State<D>, State<D>);

/// The unknowns of multiple shooting with what was computed at them.
#[derive(Clone, Debug)]
struct Point<const D: usize> {
    starts: Vec<Phase<D>>,
    nu: Vec<f64>,
    ends: Vec<Phase<D>>,
    /// `∂end_j/∂start_j` when integrated along.
    phis: Vec<Sensitivity<D>>,
    with_sens: bool,
    residual: Vec<f64>,
    fin: Option<FinalRows<D>>,
}

impl<const D: usize> Point<D> {
    fn new(segments: usize, multipliers: usize, rows: usize) -> Self {
        let zero = (State::zeros(), State::zeros());
        Self {
            starts: vec![zero; segments],
            nu: vec![0.0; multipliers],
            ends: vec![zero; segments],
            phis: vec![Sensitivity::zeros(); segments],
            with_sens: false,
            residual: vec![0.0; rows],
            fin: None,
        }
    }
}

/// The workspace of multiple shooting: allocated once for `N` steps, `K` segments and `k`
/// multipliers; [`Solver::solve_in`](crate::Solver::solve_in) then allocates nothing.
#[derive(Clone, Debug)]
pub struct MultipleShooting<const D: usize> {
    steps: usize,
    /// Whether the segment starts hold a start or a solve.
    loaded: bool,
    /// Segment boundaries `0 = n_0 < n_1 < … < n_K = N`.
    bounds: Vec<usize>,
    current: Point<D>,
    trial: Point<D>,
    delta: Vec<f64>,
    floor: Vec<f64>,
    /// The scales of the current point (see [`crate::scales`]): of every row and unknown.
    row_scale: Vec<f64>,
    unknown_scale: Vec<f64>,
    band: BandMatrix,
    pub(crate) history: History,
    /// The trajectory `y_0 … y_N` and momenta `p_0 … p_N` of the last solve.
    pub(crate) states: Vec<State<D>>,
    pub(crate) momenta: Vec<State<D>>,
    /// The interior stages of every step of that trajectory (higher-order schemes).
    pub(crate) stages: Vec<StageValues<D>>,
}

impl<const D: usize> MultipleShooting<D> {
    /// The workspace for the grid and final conditions of `problem` on `segments` segments
    /// (clamped to `1 ..= N`).
    pub fn new<S: System<D, M>, const M: usize>(
        problem: &Problem<'_, S, D, M>,
        segments: usize,
    ) -> Self {
        // An invalid grid (more than MAX_STEPS) gets a one-step workspace, as in `Layout::of`.
        let steps = Some(problem.steps()).filter(|&n| n <= crate::MAX_STEPS);
        Self::with_layout(steps.unwrap_or(1), segments, problem.multipliers())
    }

    /// A workspace for `steps` steps in `segments` segments (clamped to `1 ..= steps`) and
    /// `multipliers` terminal multipliers.
    fn with_layout(steps: usize, segments: usize, multipliers: usize) -> Self {
        let steps = steps.max(1);
        let kseg = segments.clamp(1, steps);
        let bounds: Vec<usize> = (0..=kseg).map(|j| j * steps / kseg).collect();
        let n = 2 * D + 4 * D * (kseg - 1) + multipliers;
        let width = 6 * D - 1 + multipliers;
        Self {
            steps,
            loaded: false,
            bounds,
            current: Point::new(kseg, multipliers, n),
            trial: Point::new(kseg, multipliers, n),
            delta: vec![0.0; n],
            floor: vec![0.0; n],
            row_scale: vec![1.0; n],
            unknown_scale: vec![1.0; n],
            band: BandMatrix::zeros(n, width, width),
            history: History::default(),
            states: vec![State::zeros(); steps + 1],
            momenta: vec![State::zeros(); steps + 1],
            stages: vec![StageValues::new(); steps],
        }
    }

    /// Number of segments `K`.
    pub fn segments(&self) -> usize {
        self.current.starts.len()
    }

    /// Grid intervals `N` the workspace was made for.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Terminal multipliers `k` the workspace was made for.
    pub fn multipliers(&self) -> usize {
        self.current.nu.len()
    }

    /// The first node of every segment, and `N`.
    pub fn bounds(&self) -> &[usize] {
        &self.bounds
    }

    /// The trajectory of the last solve.
    pub fn states(&self) -> &[State<D>] {
        &self.states
    }

    /// The terminal multipliers of the last solve.
    pub fn nu(&self) -> &[f64] {
        &self.current.nu
    }

    /// The residual history of the last solve.
    pub fn history(&self) -> &History {
        &self.history
    }
}

/// Multiple shooting as a Newton [`Driver`], for the step shape `K` of its scheme.
pub(crate) struct MultipleDriver<'w, 'a, S, K, const D: usize, const M: usize> {
    pub flow: Flow<'a, S, D, M>,
    pub initial: Initial<D>,
    pub fin: Final<D>,
    pub ws: &'w mut MultipleShooting<D>,
    /// The diagonal of `b(q0)` (see [`Scales::complete`]).
    pub coupling: Vector<D>,
    pub shape: PhantomData<K>,
}

/// Column of flat entry `c` (q, λ, p_q, p_λ) of segment start `j`; `None` for the entries of
/// the first start the initial state fixes (`q_0`, `p_{λ,0}`).
fn column<const D: usize>(j: usize, c: usize) -> Option<usize> {
    match (j, c / D) {
        (0, 1 | 2) => Some(c - D),
        (0, _) => None,
        _ => Some(2 * D + 4 * D * (j - 1) + c),
    }
}

/// Integrates every segment of `point` (with sensitivities if asked) and writes its residual
/// and final rows.
fn shoot<S: System<D, M>, K: StepShape, const D: usize, const M: usize>(
    (flow, fin_conditions): (&Flow<'_, S, D, M>, &Final<D>),
    bounds: &[usize],
    point: &mut Point<D>,
    with_sens: bool,
) -> Result<(), SolveError> {
    let kseg = point.starts.len();
    for j in 0..kseg {
        let (mut y, mut p) = point.starts[j];
        let mut phi = Sensitivity::<D>::identity();
        for k in bounds[j]..bounds[j + 1] {
            if with_sens {
                let step = flow.step_chained_as::<K>(k, (&y, &p), &mut phi, 4 * D)?;
                (y, p) = (step.y, step.p);
            } else {
                let step = flow.step_as::<K>(k, &y, &p)?;
                (y, p) = (step.y, step.p);
            }
        }
        point.ends[j] = (y, p);
        point.phis[j] = phi;
        if j + 1 < kseg {
            let (ny, np) = point.starts[j + 1];
            let row = &mut point.residual[4 * D * j..4 * D * (j + 1)];
            (y - ny).write_to(&mut row[..2 * D]);
            (p - np).write_to(&mut row[2 * D..]);
        }
    }
    point.with_sens = with_sens;
    let (y, p) = point.ends[kseg - 1];
    let fin = fin_conditions.rows(flow.model(), (&y, &p, &point.nu), with_sens);
    let row = 4 * D * (kseg - 1);
    point.residual[row..].copy_from_slice(fin.residual());
    point.fin = Some(fin);
    if !point.residual.iter().all(|v| v.is_finite()) {
        return Err(SolveError::NonFiniteResidual {
            iteration: 0,
            node: bounds[kseg],
        });
    }
    Ok(())
}

impl<S: System<D, M>, K: StepShape, const D: usize, const M: usize>
    MultipleDriver<'_, '_, S, K, D, M>
{
    /// Measures the scales of the current point: its segment starts and ends, the ends the
    /// problem gives, completed with the coupling (see [`crate::scales`]); the continuity rows
    /// and the unknowns of a phase `(q, λ, p_q, p_λ)` take the phase scales, the final rows
    /// theirs.
    fn measure(&mut self) {
        let ws = &mut *self.ws;
        let point = &ws.current;
        let horizon = self.flow.step_size() * ws.steps as f64;
        let mut s = Scales::new(horizon);
        for (y, p) in point.starts.iter().chain(&point.ends) {
            s.observe(y, p);
        }
        s.observe_ends(&self.initial, &self.fin);
        s.observe_multipliers(&point.nu);
        s.complete(&self.coupling, ws.steps);
        let kseg = point.starts.len();
        let d4 = 4 * D;
        for row in ws.row_scale[..d4 * (kseg - 1)].chunks_exact_mut(d4) {
            s.phase(row);
        }
        if let Some(fin) = &point.fin {
            s.final_rows(&self.fin, fin, &mut ws.row_scale[d4 * (kseg - 1)..]);
        }
        let mut phase = [[0.0; D]; 4];
        s.phase(phase.as_flattened_mut());
        let phase = phase.as_flattened();
        // The first start: λ_0 and p_{q,0}; then whole phases; then ν.
        ws.unknown_scale[..2 * D].copy_from_slice(&phase[D..3 * D]);
        let nu_col = 2 * D + d4 * (kseg - 1);
        for unknown in ws.unknown_scale[2 * D..nu_col].chunks_exact_mut(d4) {
            unknown.copy_from_slice(phase);
        }
        ws.unknown_scale[nu_col..].fill(s.multiplier);
    }

    /// Calls `f(row, column, value)` for every entry of the block-bidiagonal Newton matrix.
    fn entries(point: &Point<D>, fin: &FinalRows<D>, mut f: impl FnMut(usize, usize, f64)) {
        let kseg = point.starts.len();
        for j in 0..kseg - 1 {
            let row = 4 * D * j;
            for r in 0..4 * D {
                for c in 0..4 * D {
                    let v = point.phis[j].get(r, c);
                    if let (Some(cc), true) = (column::<D>(j, c), v != 0.0) {
                        f(row + r, cc, v);
                    }
                }
                if let Some(cc) = column::<D>(j + 1, r) {
                    f(row + r, cc, -1.0);
                }
            }
        }
        let (j, row) = (kseg - 1, 4 * D * (kseg - 1));
        for r in 0..fin.count() {
            for c in 0..4 * D {
                let Some(cc) = column::<D>(j, c) else {
                    continue;
                };
                let v = fin.chained(&point.phis[j], r, c);
                if v != 0.0 {
                    f(row + r, cc, v);
                }
            }
        }
        let nu_col = 2 * D + 4 * D * (kseg - 1);
        for jj in 0..fin.multipliers {
            for r in 0..2 * D {
                f(row + r, nu_col + jj, fin.d_nu.get(r, jj));
            }
        }
    }

    /// The value of unknown `col` at `point`.
    fn unknown(point: &Point<D>, col: usize) -> f64 {
        let part = |phase: &Phase<D>, c: usize| {
            let s = if c < 2 * D { &phase.0 } else { &phase.1 };
            let c = c % (2 * D);
            if c < D { s.q[c] } else { s.lam[c - D] }
        };
        let nu_col = 2 * D + 4 * D * (point.starts.len() - 1);
        if col < 2 * D {
            part(&point.starts[0], col + D)
        } else if col < nu_col {
            let off = col - 2 * D;
            part(&point.starts[1 + off / (4 * D)], off % (4 * D))
        } else {
            point.nu[col - nu_col]
        }
    }
}

impl<S: System<D, M>, K: StepShape, const D: usize, const M: usize> Driver
    for MultipleDriver<'_, '_, S, K, D, M>
{
    fn history(&mut self) -> &mut History {
        &mut self.ws.history
    }

    fn evaluate(&mut self) -> Result<(), SolveError> {
        let ws = &mut *self.ws;
        let (y, p) = ws.current.starts[0];
        ws.current.starts[0] = self.initial.start(&y.lam, &p.q);
        shoot::<S, K, D, M>((&self.flow, &self.fin), &ws.bounds, &mut ws.current, true)?;
        self.measure();
        Ok(())
    }

    fn residual(&self) -> f64 {
        scales::relative_norms(&self.ws.current.residual, &self.ws.row_scale).1
    }

    fn residual_norm(&self) -> f64 {
        scales::relative_norms(&self.ws.current.residual, &self.ws.row_scale).0
    }

    fn direction(&mut self, tolerance: f64) -> Result<Direction, SolveError> {
        let ws = &mut *self.ws;
        if !ws.current.with_sens {
            shoot::<S, K, D, M>((&self.flow, &self.fin), &ws.bounds, &mut ws.current, true)?;
        }
        let Some(fin) = ws.current.fin else {
            return Err(SolveError::NonFiniteResidual {
                iteration: 0,
                node: ws.steps,
            });
        };
        ws.band.clear();
        // Integration adds rounding at every step: ε √N s_i for a row of scale s_i. The matrix
        // is weighed, row i by 1/s_i and column j by X_j (powers of two): its pivot test does
        // not depend on the problem's units.
        let root = libm::sqrt(ws.steps as f64);
        for (f, s) in ws.floor.iter_mut().zip(&ws.row_scale) {
            *f = root * s;
        }
        let (band, floor, point) = (&mut ws.band, &mut ws.floor, &ws.current);
        let (rows, columns) = (&ws.row_scale, &ws.unknown_scale);
        Self::entries(point, &fin, |i, j, v| {
            band.add(
                i,
                j,
                v * crate::scales::row_weight(rows[i]) * crate::scales::column_weight(columns[j]),
            );
            floor[i] += (v * Self::unknown(point, j)).abs();
        });
        for (f, s) in ws.floor.iter_mut().zip(&ws.row_scale) {
            *f = engine::shooting_floor(*f, root * s);
        }
        if let Err(e) = ws.band.factor() {
            // Row → segment → its first node.
            let seg = (e.row / (4 * D)).min(ws.segments() - 1);
            return Err(SolveError::SingularJacobian {
                iteration: 0,
                node: ws.bounds[seg],
            });
        }
        let residual = ws.current.residual.iter().zip(&ws.row_scale);
        for (d, (r, s)) in ws.delta.iter_mut().zip(residual) {
            *d = -r * crate::scales::row_weight(*s);
        }
        if ws.band.solve_in_place(&mut ws.delta).is_err() {
            return Err(SolveError::SingularJacobian {
                iteration: 0,
                node: 0,
            });
        }
        for (d, x) in ws.delta.iter_mut().zip(&ws.unknown_scale) {
            *d *= crate::scales::column_weight(*x);
        }
        let point = &ws.current;
        let scales = ws.unknown_scale.iter().copied();
        let unknowns = (0..ws.delta.len())
            .map(|j| Self::unknown(point, j))
            .zip(scales);
        let rows = (
            ws.current.residual.as_slice(),
            ws.floor.as_slice(),
            Some(&ws.row_scale[..]),
        );
        Direction::new(&ws.delta, rows, unknowns, tolerance)
    }

    fn trial(&mut self, alpha: f64) -> Result<(f64, f64), SolveError> {
        let ws = &mut *self.ws;
        let trial = &mut ws.trial;
        trial.nu.copy_from_slice(&ws.current.nu);
        for (j, (t, s)) in trial.starts.iter_mut().zip(&ws.current.starts).enumerate() {
            *t = *s;
            for c in 0..4 * D {
                let Some(col) = column::<D>(j, c) else {
                    continue;
                };
                let (state, i) = if c < 2 * D {
                    (&mut t.0, c)
                } else {
                    (&mut t.1, c - 2 * D)
                };
                let v = alpha * ws.delta[col];
                if i < D {
                    state.q[i] += v
                } else {
                    state.lam[i - D] += v
                }
            }
        }
        let nu_col = 2 * D + 4 * D * (trial.starts.len() - 1);
        for (j, v) in trial.nu.iter_mut().enumerate() {
            *v += alpha * ws.delta[nu_col + j];
        }
        // The full step, usually accepted, is integrated with sensitivities right away.
        shoot::<S, K, D, M>((&self.flow, &self.fin), &ws.bounds, trial, alpha == 1.0)?;
        // Measured by the scales of the current point, as its residual is.
        Ok(scales::relative_norms(&trial.residual, &ws.row_scale))
    }

    fn accept(&mut self) {
        let ws = &mut *self.ws;
        core::mem::swap(&mut ws.current, &mut ws.trial);
        self.measure();
    }

    fn iterate(&self) -> Iterate {
        let point = &self.ws.current;
        let starts = point.starts.iter().flat_map(|(y, p)| {
            y.q.iter()
                .chain(y.lam.iter())
                .chain(p.q.iter())
                .chain(p.lam.iter())
        });
        Iterate::new(starts.chain(point.nu.iter()).copied())
    }
}

impl<S: System<D, M>, K: StepShape, const D: usize, const M: usize>
    MultipleDriver<'_, '_, S, K, D, M>
{
    /// Integrates the converged segments into the workspace's trajectory.
    pub fn trajectory(&mut self) -> Result<(), SolveError> {
        let ws = &mut *self.ws;
        for j in 0..ws.current.starts.len() {
            let (from, to) = (ws.bounds[j], ws.bounds[j + 1]);
            let (mut y, mut p) = ws.current.starts[j];
            for k in from..to {
                ws.states[k] = y;
                ws.momenta[k] = p;
                let s = self.flow.step(k, &y, &p)?;
                (y, p) = (s.y, s.p);
                ws.stages[k] = s.stages;
            }
            ws.states[to] = y;
            ws.momenta[to] = p;
        }
        Ok(())
    }
}

impl<const D: usize> Driven<D> for MultipleShooting<D> {
    fn layout_fits(&self, layout: &Layout) -> Result<(), &'static str> {
        let own = Layout {
            steps: self.steps,
            multipliers: self.current.nu.len(),
            // The stages of the trajectory are stored per step whatever their number.
            interior_points: layout.interior_points,
        };
        own.holds(layout, true)
    }

    fn holds_iterate(&self) -> bool {
        self.loaded
    }

    fn start_from<S: System<D, M>, const M: usize>(
        &mut self,
        problem: &Problem<'_, S, D, M>,
        guess: &Guess<'_, D, M>,
    ) {
        for (start, &node) in self.current.starts.iter_mut().zip(&self.bounds) {
            *start = guess.phase(problem, node);
        }
        guess.multipliers(&mut self.current.nu);
        self.loaded = true;
    }

    fn run<'o, S: System<D, M>, const M: usize>(
        &mut self,
        problem: &Problem<'_, S, D, M>,
        options: &NewtonOptions,
        observer: Option<&mut (dyn FnMut(&IterationReport) + Send + 'o)>,
    ) -> Result<SolveReport, SolveError> {
        with_step_shape!(problem.scheme, K => {
            let mut driver = MultipleDriver::<S, K, D, M> {
                flow: Flow::of(problem.discretisation()),
                initial: problem.initial,
                fin: problem.fin,
                ws: self,
                coupling: problem
                    .model()
                    .coupling(&problem.initial.q0)
                    .map_or(Vector::zeros(), |b| b.diagonal()),
                shape: PhantomData,
            };
            let report = engine::run(&mut driver, options, observer)?;
            driver
                .trajectory()
                .map(|()| report)
                .map_err(|e| e.at_iteration(report.iterations))
        })
    }

    fn solution<S: System<D, M>, const M: usize>(
        &mut self,
        problem: &Problem<'_, S, D, M>,
        report: &SolveReport,
    ) -> Result<Solution<D, M>, SolveError> {
        let trajectory = Trajectory {
            states: &self.states,
            momenta: &self.momenta,
            nu: self.nu(),
            stages: &self.stages,
            scratch: None,
        };
        Solution::new(problem, trajectory, report, &self.history)
    }
}
