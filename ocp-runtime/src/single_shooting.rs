//! Single shooting on the discrete flow: unknowns `(λ_0, p_{q,0})` and the terminal
//! multipliers `ν`. From `y_0 = (q0, λ_0)`, `p_0 = (p_{q,0}, −v0)` the flow gives
//! `(y_N, p_N)`, and Newton solves the final rows, with the sensitivities chained step by step
//! (`S_{k+1} = Φ_k S_k`, no finite differences). It solves exactly the discrete equations of
//! the full discretisation. Memory is independent of `N`: the workspace [`SingleShooting`] is
//! a fixed-size value (stack storage only).

use crate::boundary::{Final, FinalRows, Initial};
use crate::dense::{self, Square};
use crate::engine::{
    self, Direction, Driver, History, IterationReport, NewtonOptions, SolveReport,
};
use crate::error::{Iterate, SolveError};
use crate::flow::{Flow, Sensitivity};
use crate::guess::Guess;
use crate::problem::Problem;
use crate::scales::{self, Scales};
use crate::shape::{StepShape, with_step_shape};
#[cfg(feature = "alloc")]
use crate::solution::{Solution, Trajectory};
use crate::solve::workspace::{Layout, sealed::Driven};
use crate::state::{State, Vector};
use crate::system::System;
use core::marker::PhantomData;

/// The fixed-size workspace of single shooting (no heap; `Copy`, so it can live on the
/// stack of an embedded loop). Holds the unknowns between solves for warm starts.
#[derive(Clone, Copy, Debug)]
pub struct SingleShooting<const D: usize> {
    /// `λ_0`.
    pub lam0: Vector<D>,
    /// `p_{q,0}`.
    pub pq0: Vector<D>,
    /// Terminal multipliers (first `k` entries of the flat `2d` storage).
    nu: [[f64; D]; 2],
    multipliers: usize,
    /// Whether the unknowns hold a start or a solve.
    loaded: bool,
    pub(crate) history: History,
}

impl<const D: usize> SingleShooting<D> {
    /// The workspace for the final conditions of `problem` (its memory does not depend on
    /// the grid: one workspace serves every `N` and scheme).
    pub fn new<S: System<D, M>, const M: usize>(problem: &Problem<'_, S, D, M>) -> Self {
        Self::with_multipliers(problem.multipliers())
    }

    /// A workspace for `multipliers` terminal multipliers (at most `2d`; more make every
    /// solve in it an invalid problem).
    fn with_multipliers(multipliers: usize) -> Self {
        Self {
            loaded: false,
            lam0: Vector::zeros(),
            pq0: Vector::zeros(),
            nu: [[0.0; D]; 2],
            multipliers,
            history: History::default(),
        }
    }

    /// Terminal multipliers `k` the workspace was made for.
    pub fn multipliers(&self) -> usize {
        self.multipliers
    }

    /// The terminal multipliers `ν`.
    pub fn nu(&self) -> &[f64] {
        &self.nu.as_flattened()[..self.multipliers.min(2 * D)]
    }

    pub(crate) fn nu_mut(&mut self) -> &mut [f64] {
        &mut self.nu.as_flattened_mut()[..self.multipliers.min(2 * D)]
    }

    /// The residual history of the last solve.
    pub fn history(&self) -> &History {
        &self.history
    }
}

/// The unknowns `(λ_0, p_{q,0}, ν)` with what was computed at them.
#[derive(Clone, Copy)]
struct Point<const D: usize> {
    lam0: Vector<D>,
    pq0: Vector<D>,
    nu: [[f64; D]; 2],
    rows: Option<FinalRows<D>>,
    /// `(y_N, p_N)`.
    end: (State<D>, State<D>),
    /// `∂(y_N, p_N)/∂(λ_0, p_{q,0})` when it was integrated along.
    sens: Option<Sensitivity<D>>,
    /// The scales of the trajectory (see [`crate::scales`]): of the final rows and of the
    /// unknowns `(λ_0, p_{q,0}, ν)`.
    row_scale: [[f64; D]; 4],
    unknown_scale: [[f64; D]; 4],
}

/// Single shooting as a Newton [`Driver`], for the step shape `K` of its scheme.
pub(crate) struct SingleDriver<'w, 'a, S, K, const D: usize, const M: usize> {
    pub flow: Flow<'a, S, D, M>,
    pub initial: Initial<D>,
    pub fin: Final<D>,
    pub steps: usize,
    pub ws: &'w mut SingleShooting<D>,
    current: Point<D>,
    trial: Point<D>,
    delta: [[f64; D]; 4],
    /// The diagonal of `b(q0)` (see [`Scales::complete`]).
    coupling: Vector<D>,
    /// The row scales of the merit `‖F/s‖₂`, those of the starting point: fixed for the whole
    /// solve, since the trajectory's own scales move with λ_0 and a merit measured by a moving
    /// yardstick can undo across iterations what each line search gained.
    merit_scale: [[f64; D]; 4],
    shape: PhantomData<K>,
}

impl<'w, 'a, S: System<D, M>, K: StepShape, const D: usize, const M: usize>
    SingleDriver<'w, 'a, S, K, D, M>
{
    pub fn new(
        flow: Flow<'a, S, D, M>,
        (initial, fin, steps): (Initial<D>, Final<D>, usize),
        ws: &'w mut SingleShooting<D>,
    ) -> Self {
        let current = Point {
            lam0: ws.lam0,
            pq0: ws.pq0,
            nu: ws.nu,
            rows: None,
            end: (State::zeros(), State::zeros()),
            sens: None,
            row_scale: [[1.0; D]; 4],
            unknown_scale: [[1.0; D]; 4],
        };
        let b = flow.model().coupling(&initial.q0);
        Self {
            coupling: b.map_or(Vector::zeros(), |b| b.diagonal()),
            merit_scale: [[1.0; D]; 4],
            flow,
            initial,
            fin,
            steps,
            ws,
            current,
            trial: current,
            delta: [[0.0; D]; 4],
            shape: PhantomData,
        }
    }

    fn unknowns(&self) -> usize {
        2 * D + self.ws.multipliers
    }

    /// Integrates from the point's unknowns (with the sensitivity if asked) and fills in its
    /// end, final rows and sensitivity.
    fn shoot(&self, point: &mut Point<D>, with_sens: bool) -> Result<(), SolveError> {
        let (mut y, mut p) = self.initial.start(&point.lam0, &point.pq0);
        // S_0 = ∂(y_0, p_0)/∂(λ_0, p_{q,0}).
        let mut sens = Sensitivity::<D>::zeros();
        for i in 0..D {
            sens.set(D + i, i, 1.0);
            sens.set(2 * D + i, D + i, 1.0);
        }
        let mut scales = Scales::new(self.flow.step_size() * self.steps as f64);
        for k in 0..self.steps {
            scales.observe(&y, &p);
            if with_sens {
                let step = self
                    .flow
                    .step_chained_as::<K>(k, (&y, &p), &mut sens, 2 * D)?;
                (y, p) = (step.y, step.p);
            } else {
                let step = self.flow.step_as::<K>(k, &y, &p)?;
                (y, p) = (step.y, step.p);
            }
        }
        scales.observe(&y, &p);
        let k = self.ws.multipliers;
        let rows = self.fin.rows(
            self.flow.model(),
            (&y, &p, &point.nu.as_flattened()[..k]),
            with_sens,
        );
        let nu = &point.nu.as_flattened()[..k];
        (point.row_scale, point.unknown_scale) = self.scales_of(scales, &rows, nu);
        if !rows.residual().iter().all(|v| v.is_finite()) {
            return Err(SolveError::NonFiniteResidual {
                iteration: 0,
                node: self.steps,
            });
        }
        point.rows = Some(rows);
        point.end = (y, p);
        point.sens = with_sens.then_some(sens);
        Ok(())
    }

    /// The scales of the final rows `rows` and of the unknowns, from the trajectory's
    /// `scales` (completed here; `ν` the multipliers).
    fn scales_of(
        &self,
        mut scales: Scales<D>,
        rows: &FinalRows<D>,
        nu: &[f64],
    ) -> ([[f64; D]; 4], [[f64; D]; 4]) {
        scales.observe_ends(&self.initial, &self.fin);
        scales.observe_multipliers(nu);
        scales.complete(&self.coupling, self.steps);
        let mut row = [[1.0; D]; 4];
        scales.final_rows(&self.fin, rows, &mut row.as_flattened_mut()[..rows.count()]);
        let mut unknown = [[scales.multiplier; D]; 4];
        unknown[0].copy_from_slice(scales.adjoint.as_slice());
        unknown[1].copy_from_slice(scales.momentum.as_slice());
        (row, unknown)
    }

    /// `(‖F/s‖₂, ‖F/s‖∞)` of the final rows of `point`, measured by the scales `scale`.
    fn relative_norms(point: &Point<D>, scale: &[[f64; D]; 4]) -> (f64, f64) {
        scales::relative_norms(Self::rows(point), scale.as_flattened())
    }

    fn rows(point: &Point<D>) -> &[f64] {
        point.rows.as_ref().map_or(&[], |r| r.residual())
    }

    /// The Newton matrix `[F_(y,p) S | ∂F/∂ν]` and the round-off floor of each row.
    fn matrix(&self, rows: &FinalRows<D>, sens: &Sensitivity<D>) -> (Square<D, 4>, [[f64; D]; 4]) {
        let (n, k) = (self.unknowns(), self.ws.multipliers);
        let p = &self.current;
        let mut u = [[0.0; D]; 4];
        u[0].copy_from_slice(p.lam0.as_slice());
        u[1].copy_from_slice(p.pq0.as_slice());
        u.as_flattened_mut()[2 * D..2 * D + k].copy_from_slice(&p.nu.as_flattened()[..k]);
        let u = u.as_flattened();
        // Integration adds rounding at every step: ε √N s_i for a row of scale s_i.
        let root = libm::sqrt(self.steps as f64);
        let mut floor = p.row_scale.map(|row| row.map(|s| root * s));
        let base = floor;
        let mut jac = Square::<D, 4>::zeros();
        for r in 0..n {
            for c in 0..n {
                let v = if c < 2 * D {
                    rows.chained(sens, r, c)
                } else if r < 2 * D && c - 2 * D < k {
                    rows.d_nu.get(r, c - 2 * D)
                } else {
                    0.0
                };
                jac.set(r, c, v);
                floor[r / D][r % D] += (v * u[c]).abs();
            }
        }
        for (f, base) in floor.as_flattened_mut().iter_mut().zip(base.as_flattened()) {
            *f = engine::shooting_floor(*f, *base);
        }
        (jac, floor)
    }

    fn apply(&self, alpha: f64) -> Point<D> {
        let (d, base) = (self.delta.as_flattened(), &self.current);
        let mut nu = base.nu;
        for (j, v) in nu.as_flattened_mut()[..self.ws.multipliers]
            .iter_mut()
            .enumerate()
        {
            *v += alpha * d[2 * D + j];
        }
        Point {
            lam0: base.lam0 + Vector::from_fn(|i, _| alpha * d[i]),
            pq0: base.pq0 + Vector::from_fn(|i, _| alpha * d[D + i]),
            nu,
            rows: None,
            end: base.end,
            sens: None,
            ..*base
        }
    }
}

impl<S: System<D, M>, K: StepShape, const D: usize, const M: usize> Driver
    for SingleDriver<'_, '_, S, K, D, M>
{
    fn history(&mut self) -> &mut History {
        &mut self.ws.history
    }

    fn evaluate(&mut self) -> Result<(), SolveError> {
        let mut current = self.current;
        self.shoot(&mut current, true)?;
        self.current = current;
        self.merit_scale = current.row_scale;
        Ok(())
    }

    /// `‖F/s‖∞` by the scales of the current trajectory: the convergence test is relative to
    /// the solution's own scales.
    fn residual(&self) -> f64 {
        Self::relative_norms(&self.current, &self.current.row_scale).1
    }

    fn residual_norm(&self) -> f64 {
        Self::relative_norms(&self.current, &self.merit_scale).0
    }

    fn direction(&mut self, tolerance: f64) -> Result<Direction, SolveError> {
        if self.current.sens.is_none() {
            let mut current = self.current;
            self.shoot(&mut current, true)?;
            self.current = current;
        }
        let (Some(rows), Some(sens)) = (self.current.rows, self.current.sens) else {
            return Err(SolveError::NonFiniteResidual {
                iteration: 0,
                node: self.steps,
            });
        };
        let n = self.unknowns();
        let (mut jac, floor) = self.matrix(&rows, &sens);
        let mut delta = [[0.0; D]; 4];
        for (d, r) in delta.as_flattened_mut().iter_mut().zip(rows.residual()) {
            *d = -r;
        }
        // Rows weighed by 1/s_i and columns by the unknowns' scales (powers of two): the pivot
        // test of the factorisation does not depend on the problem's units.
        let p = &self.current;
        let (row_scale, unknown_scale) =
            (p.row_scale.as_flattened(), p.unknown_scale.as_flattened());
        let (mut weights, mut columns) = ([[1.0; D]; 4], [[1.0; D]; 4]);
        for (w, s) in weights.as_flattened_mut().iter_mut().zip(row_scale) {
            *w = crate::scales::row_weight(*s);
        }
        for (c, x) in columns.as_flattened_mut().iter_mut().zip(unknown_scale) {
            *c = crate::scales::column_weight(*x);
        }
        let (weights, columns) = (weights.as_flattened(), columns.as_flattened());
        for r in 0..n {
            for c in 0..n {
                jac.set(r, c, jac.get(r, c) * weights[r] * columns[c]);
            }
        }
        for (d, w) in delta.as_flattened_mut().iter_mut().zip(weights) {
            *d *= w;
        }
        let mut pivots = [[0usize; D]; 4];
        let pivots = &mut pivots.as_flattened_mut()[..n];
        dense::factor_in_place(jac.as_mut_slice(), 4 * D, n, pivots).map_err(|_| {
            SolveError::SingularJacobian {
                iteration: 0,
                node: 0,
            }
        })?;
        dense::substitute_in_place(jac.as_slice(), 4 * D, n, pivots, delta.as_flattened_mut());
        for (d, c) in delta.as_flattened_mut().iter_mut().zip(columns) {
            *d *= c;
        }
        self.delta = delta;
        let unknowns = p.lam0.iter().chain(p.pq0.iter()).chain(p.nu.as_flattened());
        let unknowns = unknowns.zip(unknown_scale).map(|(x, s)| (*x, *s));
        let rows = (
            rows.residual(),
            &floor.as_flattened()[..n],
            Some(&row_scale[..n]),
        );
        Direction::new(&delta.as_flattened()[..n], rows, unknowns, tolerance)
    }

    fn trial(&mut self, alpha: f64) -> Result<(f64, f64), SolveError> {
        let mut trial = self.apply(alpha);
        // The full step, usually accepted, carries its sensitivity to the next iteration.
        self.shoot(&mut trial, alpha == 1.0)?;
        self.trial = trial;
        // The merit by its fixed scales, as the current residual norm is; the largest entry by
        // the current iterate's, as its residual is.
        let merit = Self::relative_norms(&self.trial, &self.merit_scale).0;
        let largest = Self::relative_norms(&self.trial, &self.current.row_scale).1;
        Ok((merit, largest))
    }

    fn accept(&mut self) {
        self.current = self.trial;
        self.ws.lam0 = self.current.lam0;
        self.ws.pq0 = self.current.pq0;
        self.ws.nu = self.current.nu;
    }

    fn iterate(&self) -> Iterate {
        let p = &self.current;
        let values = p.lam0.iter().chain(p.pq0.iter()).copied();
        Iterate::new(values.chain(self.ws.nu().iter().copied()))
    }
}

impl<const D: usize> Driven<D> for SingleShooting<D> {
    fn layout_fits(&self, layout: &Layout) -> Result<(), &'static str> {
        let own = Layout {
            multipliers: self.multipliers,
            ..*layout
        };
        own.holds(layout, false)
    }

    fn holds_iterate(&self) -> bool {
        self.loaded
    }

    fn start_from<S: System<D, M>, const M: usize>(
        &mut self,
        problem: &Problem<'_, S, D, M>,
        guess: &Guess<'_, D, M>,
    ) {
        let (y0, p0) = guess.phase(problem, 0);
        (self.lam0, self.pq0) = (y0.lam, p0.q);
        guess.multipliers(self.nu_mut());
        self.loaded = true;
    }

    fn run<'o, S: System<D, M>, const M: usize>(
        &mut self,
        problem: &Problem<'_, S, D, M>,
        options: &NewtonOptions,
        observer: Option<&mut (dyn FnMut(&IterationReport) + Send + 'o)>,
    ) -> Result<SolveReport, SolveError> {
        let flow = Flow::of(problem.discretisation());
        let ends = (problem.initial, problem.fin, problem.steps);
        with_step_shape!(problem.scheme, K => {
            let mut driver = SingleDriver::<S, K, D, M>::new(flow, ends, self);
            engine::run(&mut driver, options, observer)
        })
    }

    /// The trajectory is integrated again from the unknowns (the workspace keeps only them).
    #[cfg(feature = "alloc")]
    fn solution<S: System<D, M>, const M: usize>(
        &mut self,
        problem: &Problem<'_, S, D, M>,
        report: &SolveReport,
    ) -> Result<Solution<D, M>, SolveError> {
        let (y0, p0) = problem.initial.start(&self.lam0, &self.pq0);
        let n = problem.steps;
        let (mut states, mut momenta) = (alloc::vec![y0], alloc::vec![p0]);
        let mut stages = alloc::vec::Vec::with_capacity(n);
        let flow = Flow::of(problem.discretisation());
        for k in 0..n {
            let step = flow.step(k, &states[k], &momenta[k])?;
            states.push(step.y);
            momenta.push(step.p);
            stages.push(step.stages);
        }
        let trajectory = Trajectory {
            states: &states,
            momenta: &momenta,
            nu: self.nu(),
            stages: &stages,
            scratch: None,
        };
        Solution::new(problem, trajectory, report, &self.history)
    }
}
