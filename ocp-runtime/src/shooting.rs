//! Shooting drivers on the variational integrator: they solve exactly the discrete
//! equations of the full-discretisation solver, by integrating the discrete flow.
//!
//! - Single shooting: unknowns `(λ_0, p_{q,0})` (and the terminal multipliers `ν`): from
//!   `y_0 = (q0, λ_0)`, `p_0 = (p_{q,0}, −v0)` the flow gives `(y_N, p_N)`, and Newton solves
//!   the final conditions, with the sensitivities chained step by step
//!   (`S_{k+1} = Φ_k S_k`, no finite differences). Memory is independent of `N`: the
//!   workspace [`SingleShooting`] is a fixed-size value (stack storage only).
//! - Multiple shooting with `K` segments: unknowns `(y, p)` at the segment starts (with
//!   `(λ_0, p_{q,0})` for the first), matching conditions `end_j − start_{j+1} = 0`, and the
//!   final conditions; the Jacobian is block bidiagonal, solved as a band matrix.

#[cfg(feature = "alloc")]
use crate::band::BandMatrix;
use crate::boundary::{self, FinalJacobian};
use crate::dense::{self, Square};
use crate::error::SolveError;
use crate::flow::{Flow, Sensitivity};
use crate::problem::{Guess, IterationReport, Problem, SolveReport, backtracking};
use crate::scheme;
#[cfg(feature = "alloc")]
use crate::solution::Solution;
use crate::state::{State, Vector};
use crate::system::System;

/// Residual-history entries the shooting workspaces keep.
const HISTORY: usize = 64;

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
    history: [f64; HISTORY],
    recorded: usize,
}

impl<const D: usize> SingleShooting<D> {
    /// A workspace for `multipliers ≤ 2d` terminal multipliers.
    pub fn new(multipliers: usize) -> Self {
        Self {
            lam0: Vector::zeros(),
            pq0: Vector::zeros(),
            nu: [[0.0; D]; 2],
            multipliers: multipliers.min(2 * D),
            history: [0.0; HISTORY],
            recorded: 0,
        }
    }

    /// The terminal multipliers `ν`.
    pub fn nu(&self) -> &[f64] {
        &self.nu.as_flattened()[..self.multipliers]
    }

    /// Scaled residual before every iteration of the last solve, and at its end.
    pub fn history(&self) -> &[f64] {
        &self.history[..self.recorded]
    }

    /// The initial point `(y_0, p_0)` of the current unknowns.
    pub fn start<S, const M: usize>(&self, problem: &Problem<'_, S, D, M>) -> (State<D>, State<D>) {
        (
            State::new(problem.q0, self.lam0),
            State::new(self.pq0, -problem.v0),
        )
    }

    fn record(&mut self, res: f64) {
        if self.recorded < HISTORY {
            self.history[self.recorded] = res;
            self.recorded += 1;
        }
    }
}

/// Fixed-size scratch of the final conditions (`2d + k ≤ 4d` rows).
struct FinalScratch<const D: usize> {
    rows: [[f64; D]; 4],
    psi: [[f64; D]; 2],
    psi_grad: [[[Vector<D>; 2]; D]; 2],
}

impl<const D: usize> FinalScratch<D> {
    fn new() -> Self {
        Self {
            rows: [[0.0; D]; 4],
            psi: [[0.0; D]; 2],
            psi_grad: [[[Vector::zeros(); 2]; D]; 2],
        }
    }
}

fn amax(x: &[f64]) -> f64 {
    x.iter().fold(0.0_f64, |m, v| m.max(v.abs()))
}

fn norm2(x: &[f64]) -> f64 {
    libm::sqrt(x.iter().map(|v| v * v).sum::<f64>())
}

/// Entry `(r, c)` of `∂(final rows)/∂(y_N, p_N)` for a row `r < 2d + k` and a flat column
/// `c < 4d` ordered `(q, λ, p_q, p_λ)`.
fn final_entry<const D: usize>(
    fj: &FinalJacobian<D>,
    psi_grad: &[[Vector<D>; 2]],
    r: usize,
    c: usize,
) -> f64 {
    if r < 2 * D {
        fj.rows[r / D][c / D][(r % D, c % D)]
    } else {
        let g = &psi_grad[r - 2 * D];
        match c / D {
            0 => g[0][c % D],
            3 => -g[1][c % D],
            _ => 0.0,
        }
    }
}

impl<'a, S: System<D, M>, const D: usize, const M: usize> Problem<'a, S, D, M> {
    fn flow(&self) -> Flow<'a, S, D, M> {
        Flow::new(self.model, self.scheme, self.step())
    }

    /// `p⁻_0` of the guess's first step with `q_0 = q0`.
    fn guess_start(&self) -> (State<D>, State<D>) {
        #[cfg(feature = "alloc")]
        if let Guess::Solution(sol) = &self.guess {
            return (State::new(self.q0, sol.states[0].lam), sol.momenta[0]);
        }
        let mut y0 = self.guess_state(0);
        y0.q = self.q0;
        let y1 = self.guess_state(1);
        let p0 = scheme::legendre_minus(self.model, self.scheme, self.step(), &y0, &y1)
            .unwrap_or_else(|_| State::zeros());
        (y0, State::new(p0.q, -self.v0))
    }

    /// Integrates from `(y, p)` over nodes `from..to`; with `sens`, chains the sensitivity
    /// `sens ← Φ sens` along (its first `cols` columns: `2d` for single shooting's
    /// `(λ_0, p_{q,0})`, `4d` for a multiple-shooting segment).
    fn shoot(
        &self,
        flow: &Flow<'a, S, D, M>,
        from: usize,
        to: usize,
        y: State<D>,
        p: State<D>,
        mut sens: Option<(&mut Sensitivity<D>, usize)>,
    ) -> Result<(State<D>, State<D>), SolveError> {
        let (mut y, mut p) = (y, p);
        for k in from..to {
            match sens.as_mut() {
                Some((s, cols)) => {
                    let (step, phi) = flow.step_with_sensitivity(k, &y, &p)?;
                    **s = phi.mul_columns(s, *cols);
                    (y, p) = (step.y, step.p);
                }
                None => {
                    let step = flow.step(k, &y, &p)?;
                    (y, p) = (step.y, step.p);
                }
            }
        }
        Ok((y, p))
    }

    /// Solves the problem by single shooting.
    #[cfg(feature = "alloc")]
    pub fn solve_single_shooting(mut self) -> Result<Solution<D, M>, SolveError> {
        let mut ws = SingleShooting::new(self.multipliers());
        let report = self.single_shooting_in(&mut ws)?;
        let (y0, p0) = ws.start(&self);
        let mut states = alloc::vec::Vec::with_capacity(self.steps + 1);
        self.flow()
            .integrate(y0, p0, self.steps, |_, y, _| states.push(*y))?;
        Ok(Solution::new(
            &self,
            &states,
            ws.nu(),
            report.iterations,
            ws.history(),
        ))
    }

    /// Single shooting in a fixed-size workspace (no allocation; memory independent of `N`).
    /// With [`Guess::Current`] it starts from the workspace's unknowns.
    pub fn single_shooting_in(
        &mut self,
        ws: &mut SingleShooting<D>,
    ) -> Result<SolveReport, SolveError> {
        self.validate()?;
        let k = self.multipliers();
        if ws.multipliers != k {
            return Err(SolveError::InvalidProblem {
                reason: "the workspace was made for another number of multipliers",
            });
        }
        if !matches!(self.guess, Guess::Current) {
            let (y0, p0) = self.guess_start();
            ws.lam0 = y0.lam;
            ws.pq0 = p0.q;
            let mut nu = [[0.0; D]; 2];
            self.guess_multipliers(&mut nu.as_flattened_mut()[..k]);
            ws.nu = nu;
        }
        ws.recorded = 0;
        let n = 2 * D + k;
        let flow = self.flow();
        let opts = self.options;
        let mut scratch = FinalScratch::<D>::new();

        // F(u) at u = (λ_0, p_{q,0}, ν); returns the end point for the scale.
        let residual = |this: &Self,
                        lam0: &Vector<D>,
                        pq0: &Vector<D>,
                        nu: &[f64],
                        sens: Option<&mut Sensitivity<D>>,
                        scratch: &mut FinalScratch<D>| {
            let y0 = State::new(this.q0, *lam0);
            let p0 = State::new(*pq0, -this.v0);
            let (y, p) = this.shoot(&flow, 0, this.steps, y0, p0, sens.map(|s| (s, 2 * D)))?;
            let FinalScratch {
                rows,
                psi,
                psi_grad,
            } = scratch;
            boundary::final_residual(
                this.model,
                &this.fin,
                &y,
                &p,
                nu,
                &mut psi.as_flattened_mut()[..k],
                &mut psi_grad.as_flattened_mut()[..k],
                &mut rows.as_flattened_mut()[..n],
            );
            let r = &rows.as_flattened()[..n];
            if !r.iter().all(|v| v.is_finite()) {
                return Err(SolveError::NonFiniteResidual {
                    iteration: 0,
                    node: this.steps,
                });
            }
            Ok((y, p))
        };

        // S_0 = ∂(y_0, p_0)/∂(λ_0, p_{q,0}).
        let mut sens0 = Sensitivity::<D>::zeros();
        for i in 0..D {
            sens0.set(D + i, i, 1.0);
            sens0.set(2 * D + i, D + i, 1.0);
        }
        // The end point and sensitivity of the current unknowns when the line search already
        // computed them (a full step, tried with sensitivities): not integrated twice.
        let mut carried: Option<(State<D>, State<D>, Sensitivity<D>)> = None;
        let mut iteration = 0;
        loop {
            let nu = ws.nu;
            let (y, p, sens) = match carried.take() {
                Some(c) => c,
                None => {
                    let mut sens = sens0;
                    let (y, p) = residual(
                        self,
                        &ws.lam0,
                        &ws.pq0,
                        &nu.as_flattened()[..k],
                        Some(&mut sens),
                        &mut scratch,
                    )
                    .map_err(|e| e.at_iteration(iteration))?;
                    (y, p, sens)
                }
            };
            let scale = 1.0
                + ws.lam0
                    .amax()
                    .max(ws.pq0.amax())
                    .max(y.amax())
                    .max(p.amax());
            let res = amax(&scratch.rows.as_flattened()[..n]) / scale;
            ws.record(res);
            if res <= opts.tolerance {
                return Ok(SolveReport {
                    iterations: iteration,
                    residual: res,
                });
            }
            if iteration >= opts.max_iterations {
                #[cfg(feature = "alloc")]
                let last_iterate = {
                    let mut last = alloc::vec::Vec::with_capacity(n);
                    last.extend_from_slice(ws.lam0.as_slice());
                    last.extend_from_slice(ws.pq0.as_slice());
                    last.extend_from_slice(ws.nu());
                    last
                };
                return Err(SolveError::NotConverged {
                    iterations: iteration,
                    residual: res,
                    #[cfg(feature = "alloc")]
                    last_iterate,
                });
            }

            // The Newton matrix: [F_(y,p) S | ∂F/∂ν].
            let fj = {
                let FinalScratch { psi, psi_grad, .. } = &mut scratch;
                boundary::final_jacobian(
                    self.model,
                    &self.fin,
                    &y,
                    &p,
                    &nu.as_flattened()[..k],
                    &mut psi.as_flattened_mut()[..k],
                    &mut psi_grad.as_flattened_mut()[..k],
                )
            };
            let psi_grad = &scratch.psi_grad.as_flattened()[..k];
            let mut jac = Square::<D, 4>::zeros();
            for r in 0..n {
                for c in 0..2 * D {
                    let mut v = 0.0;
                    for e in 0..4 * D {
                        let f = final_entry(&fj, psi_grad, r, e);
                        if f != 0.0 {
                            v += f * sens.get(e, c);
                        }
                    }
                    jac.set(r, c, v);
                }
                if r < 2 * D {
                    for j in 0..k {
                        jac.set(r, 2 * D + j, psi_grad[j][r / D][r % D]);
                    }
                }
            }
            let mut delta = [[0.0; D]; 4];
            for (d, r) in delta
                .as_flattened_mut()
                .iter_mut()
                .zip(&scratch.rows.as_flattened()[..n])
            {
                *d = -r;
            }
            let mut pivots = [[0usize; D]; 4];
            let (lu, pivots) = (jac.as_mut_slice(), &mut pivots.as_flattened_mut()[..n]);
            dense::factor_in_place(lu, 4 * D, n, pivots)
                .map_err(|_| SolveError::SingularJacobian { iteration, node: 0 })?;
            dense::substitute_in_place(lu, 4 * D, n, pivots, &mut delta.as_flattened_mut()[..n]);
            let delta = delta.as_flattened();
            let step_norm = amax(&delta[..n]);

            // Backtracking on ‖F‖₂.
            let f0 = norm2(&scratch.rows.as_flattened()[..n]);
            let (lam_base, pq_base, nu_base) = (ws.lam0, ws.pq0, ws.nu);
            let mut full_step = None;
            let alpha = backtracking(f0, opts.min_step, |alpha| {
                ws.lam0 = lam_base + Vector::from_fn(|i, _| alpha * delta[i]);
                ws.pq0 = pq_base + Vector::from_fn(|i, _| alpha * delta[D + i]);
                ws.nu = nu_base;
                for j in 0..k {
                    ws.nu.as_flattened_mut()[j] += alpha * delta[2 * D + j];
                }
                let nu = ws.nu;
                // The full step, usually accepted, carries its sensitivity to the next
                // iteration; shorter ones do not need it.
                let mut sens = sens0;
                let with_sens = (alpha == 1.0).then_some(&mut sens);
                let (y, p) = residual(
                    self,
                    &ws.lam0,
                    &ws.pq0,
                    &nu.as_flattened()[..k],
                    with_sens,
                    &mut scratch,
                )?;
                full_step = (alpha == 1.0).then_some((y, p, sens));
                Ok(norm2(&scratch.rows.as_flattened()[..n]))
            })
            .map_err(|e: SolveError| e.at_iteration(iteration))?;
            if alpha == 1.0 {
                carried = full_step;
            }
            if let Some(obs) = self.observer.as_mut() {
                obs(&IterationReport {
                    iteration,
                    residual: res,
                    step_length: alpha,
                    step_norm,
                });
            }
            iteration += 1;
        }
    }
}

#[cfg(feature = "alloc")]
impl<'a, S: System<D, M>, const D: usize, const M: usize> Problem<'a, S, D, M> {
    /// A multiple-shooting workspace for `segments` segments (1 ≤ K ≤ N).
    pub fn multiple_shooting_workspace(&self, segments: usize) -> MultipleShooting<D> {
        MultipleShooting::new(self.steps, segments, self.multipliers())
    }

    /// Solves the problem by multiple shooting with `segments` segments.
    pub fn solve_multiple_shooting(
        mut self,
        segments: usize,
    ) -> Result<Solution<D, M>, SolveError> {
        self.validate()?;
        let mut ws = self.multiple_shooting_workspace(segments);
        let report = self.multiple_shooting_in(&mut ws)?;
        Ok(Solution::new(
            &self,
            &ws.states,
            &ws.nu,
            report.iterations,
            &ws.history,
        ))
    }

    /// Multiple shooting in a caller's workspace, without allocation. The trajectory is left
    /// in `workspace.states()`. With [`Guess::Current`] it starts from the workspace.
    pub fn multiple_shooting_in(
        &mut self,
        ws: &mut MultipleShooting<D>,
    ) -> Result<SolveReport, SolveError> {
        self.validate()?;
        if ws.steps != self.steps || ws.nu.len() != self.multipliers() {
            return Err(SolveError::InvalidProblem {
                reason: "the workspace was made for another grid",
            });
        }
        let kseg = ws.segments();
        if !matches!(self.guess, Guess::Current) {
            for j in 0..kseg {
                let node = ws.starts[j];
                let (y, p) = if j == 0 {
                    self.guess_start()
                } else if let Guess::Solution(sol) = &self.guess {
                    let s = node as f64 / self.steps as f64;
                    let (y0, y1) = (
                        sol.state_at_fraction(s),
                        sol.state_at_fraction(s + 1.0 / self.steps as f64),
                    );
                    let p = scheme::legendre_minus(self.model, self.scheme, self.step(), &y0, &y1)
                        .unwrap_or_else(|_| State::zeros());
                    (y0, p)
                } else {
                    let (y0, y1) = (self.guess_state(node), self.guess_state(node + 1));
                    let p = scheme::legendre_minus(self.model, self.scheme, self.step(), &y0, &y1)
                        .unwrap_or_else(|_| State::zeros());
                    (y0, p)
                };
                ws.x[j] = (y, p);
            }
            self.guess_multipliers(&mut ws.nu);
        }
        // The first start is pinned by the initial state.
        ws.x[0].0.q = self.q0;
        ws.x[0].1.lam = -self.v0;
        ws.history.clear();
        let flow = self.flow();
        let opts = self.options;
        let mut iteration = 0;
        self.ms_residual(&flow, ws, true)
            .map_err(|e| e.at_iteration(0))?;
        loop {
            let scale = 1.0
                + ws.x
                    .iter()
                    .fold(0.0_f64, |m, (y, p)| m.max(y.amax()).max(p.amax()));
            let res = amax(&ws.residual) / scale;
            if ws.history.len() < HISTORY {
                ws.history.push(res);
            }
            if res <= opts.tolerance {
                break;
            }
            if iteration >= opts.max_iterations {
                let mut last = alloc::vec::Vec::new();
                for (y, p) in &ws.x {
                    for part in [y.q, y.lam, p.q, p.lam] {
                        last.extend_from_slice(part.as_slice());
                    }
                }
                last.extend_from_slice(&ws.nu);
                return Err(SolveError::NotConverged {
                    iterations: iteration,
                    residual: res,
                    last_iterate: last,
                });
            }
            self.ms_assemble(ws);
            if let Err(e) = ws.band.factor() {
                // Row → segment → its first node.
                let seg = (e.row / (4 * D)).min(kseg - 1);
                return Err(SolveError::SingularJacobian {
                    iteration,
                    node: ws.starts[seg],
                });
            }
            for (d, r) in ws.delta.iter_mut().zip(&ws.residual) {
                *d = -r;
            }
            // Factored just above, so this cannot fail.
            let _ = ws.band.solve_in_place(&mut ws.delta);
            let step_norm = amax(&ws.delta);
            let f0 = norm2(&ws.residual);
            // The line search moves ws.x from a copy of the current starts (kept in the trial
            // buffers, which are moved out and back so that nothing allocates).
            let mut base_x = core::mem::take(&mut ws.trial_x);
            base_x.copy_from_slice(&ws.x);
            let mut base_nu = core::mem::take(&mut ws.trial_nu);
            base_nu.copy_from_slice(&ws.nu);
            // The full step, usually accepted, is integrated with sensitivities right away.
            let outcome = backtracking(f0, opts.min_step, |alpha| {
                ws.apply_step(&base_x, &base_nu, alpha);
                self.ms_residual(&flow, ws, alpha == 1.0)?;
                Ok(norm2(&ws.residual))
            });
            ws.trial_x = base_x;
            ws.trial_nu = base_nu;
            let alpha = outcome.map_err(|e: SolveError| e.at_iteration(iteration))?;
            if alpha != 1.0 {
                // A shortened step: its sensitivities are needed for the next matrix.
                self.ms_residual(&flow, ws, true)
                    .map_err(|e| e.at_iteration(iteration))?;
            }
            if let Some(obs) = self.observer.as_mut() {
                obs(&IterationReport {
                    iteration,
                    residual: res,
                    step_length: alpha,
                    step_norm,
                });
            }
            iteration += 1;
        }
        // The trajectory, segment by segment.
        for j in 0..kseg {
            let (from, to) = (ws.starts[j], ws.starts[j + 1]);
            let (mut y, mut p) = ws.x[j];
            ws.states[from] = y;
            for k in from..to {
                let s = flow
                    .step(k, &y, &p)
                    .map_err(|e| e.at_iteration(iteration))?;
                (y, p) = (s.y, s.p);
                ws.states[k + 1] = y;
            }
        }
        Ok(SolveReport {
            iterations: iteration,
            residual: ws.history.last().copied().unwrap_or(f64::NAN),
        })
    }

    /// Integrates every segment (with sensitivities if asked) and writes the residual.
    fn ms_residual(
        &self,
        flow: &Flow<'a, S, D, M>,
        ws: &mut MultipleShooting<D>,
        with_sens: bool,
    ) -> Result<(), SolveError> {
        let kseg = ws.segments();
        for j in 0..kseg {
            let (from, to) = (ws.starts[j], ws.starts[j + 1]);
            let (y, p) = ws.x[j];
            let mut sens = Sensitivity::<D>::identity();
            let end = self.shoot(
                flow,
                from,
                to,
                y,
                p,
                with_sens.then_some((&mut sens, 4 * D)),
            )?;
            ws.ends[j] = end;
            if with_sens {
                ws.phis[j] = sens;
            }
            if j + 1 < kseg {
                let (ny, np) = ws.x[j + 1];
                let row = 4 * D * j;
                for (part, (a, b)) in [
                    (end.0.q, ny.q),
                    (end.0.lam, ny.lam),
                    (end.1.q, np.q),
                    (end.1.lam, np.lam),
                ]
                .iter()
                .enumerate()
                {
                    for i in 0..D {
                        ws.residual[row + part * D + i] = a[i] - b[i];
                    }
                }
            }
        }
        let (y, p) = ws.ends[kseg - 1];
        let row = 4 * D * (kseg - 1);
        let k = ws.nu.len();
        let MultipleShooting {
            nu,
            psi,
            psi_grad,
            residual,
            ..
        } = ws;
        boundary::final_residual(
            self.model,
            &self.fin,
            &y,
            &p,
            nu,
            psi,
            psi_grad,
            &mut residual[row..row + 2 * D + k],
        );
        if !ws.residual.iter().all(|v| v.is_finite()) {
            return Err(SolveError::NonFiniteResidual {
                iteration: 0,
                node: self.steps,
            });
        }
        Ok(())
    }

    /// The block-bidiagonal Newton matrix of multiple shooting.
    fn ms_assemble(&self, ws: &mut MultipleShooting<D>) {
        let kseg = ws.segments();
        let k = ws.nu.len();
        ws.band.clear();
        // Column of flat entry `c` (q, λ, p_q, p_λ) of start j; None for the pinned entries of
        // the first start (q_0 and p_{λ,0}).
        let col = |j: usize, c: usize| -> Option<usize> {
            if j == 0 {
                match c / D {
                    1 => Some(c - D), // λ_0 → 0..d
                    2 => Some(c - D), // p_{q,0} → d..2d
                    _ => None,
                }
            } else {
                Some(2 * D + 4 * D * (j - 1) + c)
            }
        };
        for j in 0..kseg {
            let phi = &ws.phis[j];
            let row = 4 * D * j;
            if j + 1 < kseg {
                for r in 0..4 * D {
                    for c in 0..4 * D {
                        if let Some(cc) = col(j, c) {
                            let v = phi.get(r, c);
                            if v != 0.0 {
                                ws.band.add(row + r, cc, v);
                            }
                        }
                    }
                    if let Some(cc) = col(j + 1, r) {
                        ws.band.add(row + r, cc, -1.0);
                    }
                }
            } else {
                let (y, p) = ws.ends[j];
                let MultipleShooting {
                    nu, psi, psi_grad, ..
                } = ws;
                let fj = boundary::final_jacobian(self.model, &self.fin, &y, &p, nu, psi, psi_grad);
                for r in 0..2 * D + k {
                    for c in 0..4 * D {
                        let Some(cc) = col(j, c) else { continue };
                        let mut v = 0.0;
                        for e in 0..4 * D {
                            let f = final_entry(&fj, &ws.psi_grad, r, e);
                            if f != 0.0 {
                                v += f * phi.get(e, c);
                            }
                        }
                        if v != 0.0 {
                            ws.band.add(row + r, cc, v);
                        }
                    }
                }
                let nu_col = 2 * D + 4 * D * (kseg - 1);
                for jj in 0..k {
                    for r in 0..2 * D {
                        ws.band
                            .add(row + r, nu_col + jj, ws.psi_grad[jj][r / D][r % D]);
                    }
                }
            }
        }
    }
}

#[cfg(feature = "alloc")]
use alloc::{vec, vec::Vec};

/// The workspace of multiple shooting: allocated once for `N` steps, `K` segments and `k`
/// multipliers; [`Problem::multiple_shooting_in`] then allocates nothing.
#[cfg(feature = "alloc")]
pub struct MultipleShooting<const D: usize> {
    steps: usize,
    /// Segment boundaries `0 = n_0 < n_1 < … < n_K = N`.
    starts: Vec<usize>,
    /// `(y, p)` at the segment starts.
    x: Vec<(State<D>, State<D>)>,
    nu: Vec<f64>,
    trial_x: Vec<(State<D>, State<D>)>,
    trial_nu: Vec<f64>,
    ends: Vec<(State<D>, State<D>)>,
    phis: Vec<Sensitivity<D>>,
    residual: Vec<f64>,
    delta: Vec<f64>,
    band: BandMatrix,
    psi: Vec<f64>,
    psi_grad: Vec<[Vector<D>; 2]>,
    history: Vec<f64>,
    states: Vec<State<D>>,
}

#[cfg(feature = "alloc")]
impl<const D: usize> MultipleShooting<D> {
    /// A workspace for `steps` steps in `segments` segments (clamped to `1 ..= steps`) and
    /// `multipliers` terminal multipliers.
    pub fn new(steps: usize, segments: usize, multipliers: usize) -> Self {
        let kseg = segments.clamp(1, steps.max(1));
        let starts: Vec<usize> = (0..=kseg).map(|j| j * steps / kseg).collect();
        let n = 2 * D + 4 * D * (kseg - 1) + multipliers;
        let width = 6 * D - 1 + multipliers;
        let zero = (State::zeros(), State::zeros());
        Self {
            steps,
            starts,
            x: vec![zero; kseg],
            nu: vec![0.0; multipliers],
            trial_x: vec![zero; kseg],
            trial_nu: vec![0.0; multipliers],
            ends: vec![zero; kseg],
            phis: vec![Sensitivity::zeros(); kseg],
            residual: vec![0.0; n],
            delta: vec![0.0; n],
            band: BandMatrix::zeros(n, width, width),
            psi: vec![0.0; multipliers],
            psi_grad: vec![[Vector::zeros(); 2]; multipliers],
            history: Vec::with_capacity(HISTORY),
            states: vec![State::zeros(); steps + 1],
        }
    }

    /// Number of segments `K`.
    pub fn segments(&self) -> usize {
        self.x.len()
    }

    /// The trajectory of the last solve.
    pub fn states(&self) -> &[State<D>] {
        &self.states
    }

    /// The terminal multipliers of the last solve.
    pub fn nu(&self) -> &[f64] {
        &self.nu
    }

    /// `x = base + α Δ` for the unknown layout `(λ_0, p_{q,0}, (y, p)_1, …, ν)`.
    fn apply_step(&mut self, base: &[(State<D>, State<D>)], base_nu: &[f64], alpha: f64) {
        let d = &self.delta;
        for (j, ((y, p), (by, bp))) in self.x.iter_mut().zip(base).enumerate() {
            *y = *by;
            *p = *bp;
            if j == 0 {
                for i in 0..D {
                    y.lam[i] += alpha * d[i];
                    p.q[i] += alpha * d[D + i];
                }
            } else {
                let off = 2 * D + 4 * D * (j - 1);
                for i in 0..D {
                    y.q[i] += alpha * d[off + i];
                    y.lam[i] += alpha * d[off + D + i];
                    p.q[i] += alpha * d[off + 2 * D + i];
                    p.lam[i] += alpha * d[off + 3 * D + i];
                }
            }
        }
        let off = 2 * D + 4 * D * (self.x.len() - 1);
        for (j, (v, b)) in self.nu.iter_mut().zip(base_nu).enumerate() {
            *v = b + alpha * d[off + j];
        }
    }
}
