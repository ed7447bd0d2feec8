//! Newton's method on the full discretisation.
//!
//! Unknowns `x = (y_0, …, y_N, ν)`; equations, in this order (so that the Jacobian is banded
//! with `kl = 4d − 1 + k`, `ku = 4d − 1`):
//!
//! ```text
//! rows 0 .. 2d            q_0 − q0 = 0,  p⁻_{λ,0} + v0 = 0                       (y_0, y_1)
//! rows 2dk .. 2d(k+1)     D2 L_d(y_{k−1}, y_k) + D1 L_d(y_k, y_{k+1}) = 0        (y_{k−1}, y_k, y_{k+1})
//! rows 2dN .. 2d(N+1)+k   final conditions (boundary module)                    (y_{N−1}, y_N, ν)
//! ```
//!
//! Each step's discrete Lagrangian jet is computed once per iteration and shared by the two
//! nodes it touches. The Newton step is damped by backtracking on `‖F‖₂`.

use alloc::{vec, vec::Vec};

use crate::band::BandMatrix;
use crate::boundary;
use crate::error::SolveError;
use crate::problem::{IterationReport, Problem, backtracking};
use crate::scheme::{self, StepJet};
use crate::state::{Block, Matrix, State, Vector};
use crate::system::System;

/// Residual-history entries a workspace keeps (later iterations are not recorded).
const HISTORY: usize = 256;

/// Everything a solve needs, allocated once for a grid of `N` steps and `k` terminal
/// multipliers; [`Problem::solve_in`] reuses it without allocating per node.
pub struct Workspace<const D: usize> {
    steps: usize,
    pub(crate) x: Vec<State<D>>,
    pub(crate) nu: Vec<f64>,
    trial_x: Vec<State<D>>,
    trial_nu: Vec<f64>,
    residual: Vec<f64>,
    trial_residual: Vec<f64>,
    delta: Vec<f64>,
    jets: Vec<StepJet<D>>,
    band: BandMatrix,
    psi: Vec<f64>,
    psi_grad: Vec<[Vector<D>; 2]>,
    pub(crate) history: Vec<f64>,
}

impl<const D: usize> Workspace<D> {
    /// A workspace for `steps` intervals and `multipliers` terminal multipliers.
    pub fn new(steps: usize, multipliers: usize) -> Self {
        let n = 2 * D * (steps + 1) + multipliers;
        let zero_jet = StepJet {
            value: 0.0,
            d1: State::zeros(),
            d2: State::zeros(),
            jac: [[Block::zeros(); 2]; 2],
        };
        Self {
            steps,
            x: vec![State::zeros(); steps + 1],
            nu: vec![0.0; multipliers],
            trial_x: vec![State::zeros(); steps + 1],
            trial_nu: vec![0.0; multipliers],
            residual: vec![0.0; n],
            trial_residual: vec![0.0; n],
            delta: vec![0.0; n],
            jets: vec![zero_jet; steps],
            band: BandMatrix::zeros(n, 4 * D - 1 + multipliers, 4 * D - 1 + multipliers),
            psi: vec![0.0; multipliers],
            psi_grad: vec![[Vector::zeros(); 2]; multipliers],
            history: Vec::with_capacity(HISTORY),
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

    /// The current terminal multipliers.
    pub fn nu(&self) -> &[f64] {
        &self.nu
    }

    /// Scaled residual before every iteration of the last solve, and at its end.
    pub fn history(&self) -> &[f64] {
        &self.history
    }

    /// Moves the iterate `shift` nodes to the left (the warm start of a receding-horizon
    /// solve one or more periods later), extrapolating the freed tail linearly.
    pub fn shift_left(&mut self, shift: usize) {
        let n = self.steps;
        if n < 2 {
            return;
        }
        let shift = shift.min(n);
        self.x.copy_within(shift.., 0);
        for k in n + 1 - shift..=n {
            self.x[k] = 2.0 * self.x[k - 1] - self.x[k - 2];
        }
    }

    fn flat_iterate(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.unknowns());
        for y in &self.x {
            out.extend_from_slice(y.q.as_slice());
            out.extend_from_slice(y.lam.as_slice());
        }
        out.extend_from_slice(&self.nu);
        out
    }
}

/// `max |x|` over a slice.
fn amax(x: &[f64]) -> f64 {
    x.iter().fold(0.0_f64, |m, v| m.max(v.abs()))
}

fn norm2(x: &[f64]) -> f64 {
    libm::sqrt(x.iter().map(|v| v * v).sum::<f64>())
}

fn scale_of<const D: usize>(x: &[State<D>]) -> f64 {
    1.0 + x.iter().fold(0.0_f64, |m, y| m.max(y.amax()))
}

/// Runs Newton from the workspace's iterate; returns the number of iterations.
pub(crate) fn solve<S: System<D, M>, const D: usize, const M: usize>(
    problem: &mut Problem<'_, S, D, M>,
    ws: &mut Workspace<D>,
) -> Result<usize, SolveError> {
    let opts = problem.options;
    ws.history.clear();
    // F at the start; afterwards F at each accepted trial point comes from the line search,
    // so the step jets (for J) are only computed when another step is needed.
    {
        let Workspace {
            x,
            nu,
            residual,
            psi,
            psi_grad,
            ..
        } = ws;
        evaluate(problem, x, nu, residual, None, psi, psi_grad).map_err(|e| e.at_iteration(0))?;
    }
    let mut iteration = 0;
    let mut previous = f64::INFINITY;
    loop {
        let res = scaled_residual(ws);
        // A bounded history: the workspace never grows during a solve.
        if ws.history.len() < HISTORY {
            ws.history.push(res);
        }
        if res <= opts.tolerance {
            // In the quadratic phase (the last step gained more than 100×) one more full step
            // brings the iterate to round-off, and with it the discrete Noether momenta, whose
            // drift is the accumulated residual. Kept only if it helps; never an error.
            if previous > 100.0 * res {
                if let Some(step_norm) = polish(problem, ws, res, iteration) {
                    if let Some(obs) = problem.observer.as_mut() {
                        obs(&IterationReport {
                            iteration,
                            residual: res,
                            step_length: 1.0,
                            step_norm,
                        });
                    }
                    iteration += 1;
                }
            }
            return Ok(iteration);
        }
        if iteration >= opts.max_iterations {
            return Err(SolveError::NotConverged {
                iterations: iteration,
                residual: res,
                last_iterate: ws.flat_iterate(),
            });
        }
        let step_norm = newton_direction(problem, ws, iteration)?;

        // Backtracking on ‖F‖₂; the trial point and its residual land in the trial buffers.
        let f0 = norm2(&ws.residual);
        let alpha = backtracking(f0, opts.min_step, |alpha| {
            trial_point(problem, ws, alpha)?;
            Ok(norm2(&ws.trial_residual))
        })
        .map_err(|e: SolveError| e.at_iteration(iteration))?;
        accept_trial(ws);
        if let Some(obs) = problem.observer.as_mut() {
            obs(&IterationReport {
                iteration,
                residual: res,
                step_length: alpha,
                step_norm,
            });
        }
        previous = res;
        iteration += 1;
    }
}

/// `‖F‖∞ / (1 + max_k ‖y_k‖∞)` at the current iterate.
fn scaled_residual<const D: usize>(ws: &Workspace<D>) -> f64 {
    amax(&ws.residual) / scale_of(&ws.x)
}

/// The Newton step `Δ = −J⁻¹F` at the current iterate (whose F is in `ws.residual`), in
/// `ws.delta`; returns `‖Δ‖∞`.
fn newton_direction<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    ws: &mut Workspace<D>,
    iteration: usize,
) -> Result<f64, SolveError> {
    let Workspace {
        x,
        nu,
        residual,
        jets,
        psi,
        psi_grad,
        ..
    } = ws;
    evaluate(problem, x, nu, residual, Some(jets), psi, psi_grad)
        .map_err(|e| e.at_iteration(iteration))?;
    assemble(problem, ws);
    if let Err(p) = ws.band.factor() {
        return Err(SolveError::SingularJacobian {
            iteration,
            node: (p.row / (2 * D)).min(problem.steps),
        });
    }
    for (d, r) in ws.delta.iter_mut().zip(&ws.residual) {
        *d = -r;
    }
    // Factored just above, so this cannot fail.
    let _ = ws.band.solve_in_place(&mut ws.delta);
    let step_norm = amax(&ws.delta);
    if !step_norm.is_finite() {
        return Err(SolveError::SingularJacobian { iteration, node: 0 });
    }
    Ok(step_norm)
}

/// `x + αΔ` and its residual into the trial buffers.
fn trial_point<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    ws: &mut Workspace<D>,
    alpha: f64,
) -> Result<(), SolveError> {
    let Workspace {
        x,
        nu,
        trial_x,
        trial_nu,
        trial_residual,
        delta,
        psi,
        psi_grad,
        ..
    } = ws;
    for (k, (t, y)) in trial_x.iter_mut().zip(x.iter()).enumerate() {
        let dy = State::<D>::from_slice(&delta[2 * D * k..2 * D * (k + 1)]);
        *t = *y + alpha * dy;
    }
    let off = 2 * D * (problem.steps + 1);
    for (j, (t, v)) in trial_nu.iter_mut().zip(nu.iter()).enumerate() {
        *t = v + alpha * delta[off + j];
    }
    evaluate(
        problem,
        trial_x,
        trial_nu,
        trial_residual,
        None,
        psi,
        psi_grad,
    )
}

/// The trial point becomes the iterate.
fn accept_trial<const D: usize>(ws: &mut Workspace<D>) {
    core::mem::swap(&mut ws.x, &mut ws.trial_x);
    core::mem::swap(&mut ws.nu, &mut ws.trial_nu);
    core::mem::swap(&mut ws.residual, &mut ws.trial_residual);
}

/// One full Newton step from a converged iterate, kept if it lowers the scaled residual;
/// returns its `‖Δ‖∞` when kept.
fn polish<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    ws: &mut Workspace<D>,
    res: f64,
    iteration: usize,
) -> Option<f64> {
    let step_norm = newton_direction(problem, ws, iteration).ok()?;
    trial_point(problem, ws, 1.0).ok()?;
    let polished = amax(&ws.trial_residual) / scale_of(&ws.trial_x);
    if polished >= res {
        return None;
    }
    accept_trial(ws);
    if ws.history.len() < HISTORY {
        ws.history.push(polished);
    }
    Some(step_norm)
}

/// Evaluates F at `(x, ν)`; with `jets`, also stores every step's jet for the Jacobian.
#[allow(clippy::too_many_arguments)]
fn evaluate<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    x: &[State<D>],
    nu: &[f64],
    out: &mut [f64],
    mut jets: Option<&mut Vec<StepJet<D>>>,
    psi: &mut [f64],
    psi_grad: &mut [[Vector<D>; 2]],
) -> Result<(), SolveError> {
    let sys = problem.model;
    let (scheme_, h, n) = (problem.scheme, problem.step(), problem.steps);
    let d2 = 2 * D;
    // D1 of step k is needed at node k, D2 at node k + 1: keep the previous D2.
    let mut prev_d2 = State::zeros();
    for k in 0..n {
        let (d1, d2_) =
            match jets.as_deref_mut() {
                Some(jets) => {
                    let jet =
                        scheme::step_jet(sys, scheme_, h, &x[k], &x[k + 1]).map_err(|source| {
                            SolveError::Model {
                                iteration: 0,
                                node: k,
                                source,
                            }
                        })?;
                    jets[k] = jet;
                    (jet.d1, jet.d2)
                }
                None => scheme::slot_derivatives(sys, scheme_, h, &x[k], &x[k + 1]).map_err(
                    |source| SolveError::Model {
                        iteration: 0,
                        node: k,
                        source,
                    },
                )?,
            };
        if !(d1.is_finite() && d2_.is_finite()) {
            return Err(SolveError::NonFiniteResidual {
                iteration: 0,
                node: k,
            });
        }
        if k == 0 {
            // q_0 − q0, p⁻_{λ,0} + v0 (p⁻ = −D1).
            let r = State::new(x[0].q - problem.q0, -d1.lam + problem.v0);
            r.write_to(&mut out[0..d2]);
        } else {
            (prev_d2 + d1).write_to(&mut out[d2 * k..d2 * (k + 1)]);
        }
        prev_d2 = d2_;
    }
    // Final conditions with p⁺_N = prev_d2.
    let rows = &mut out[d2 * n..];
    boundary::final_residual(sys, &problem.fin, &x[n], &prev_d2, nu, psi, psi_grad, rows);
    if !rows.iter().all(|r| r.is_finite()) {
        return Err(SolveError::NonFiniteResidual {
            iteration: 0,
            node: n,
        });
    }
    Ok(())
}

/// Adds the `2d × 2d` block `b` at (row, col).
fn add_block<const D: usize>(band: &mut BandMatrix, row: usize, col: usize, b: &Block<D>) {
    for r in 0..2 {
        for c in 0..2 {
            add_matrix(band, row + r * D, col + c * D, &b.0[r][c]);
        }
    }
}

fn add_matrix<const D: usize>(band: &mut BandMatrix, row: usize, col: usize, m: &Matrix<D>) {
    for i in 0..D {
        for j in 0..D {
            let v = m[(i, j)];
            if v != 0.0 {
                band.add(row + i, col + j, v);
            }
        }
    }
}

/// Assembles the Jacobian from the stored step jets.
fn assemble<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    ws: &mut Workspace<D>,
) {
    let sys = problem.model;
    let n = problem.steps;
    let d2 = 2 * D;
    let band = &mut ws.band;
    let jets = &ws.jets;
    band.clear();

    // Initial rows.
    for i in 0..D {
        band.add(i, i, 1.0);
    }
    // p⁻_{λ,0} = −D1_λ: rows D.., λ-row blocks of −jac[0][b].
    for (b, col) in [(0, 0), (1, d2)] {
        let blk = &jets[0].jac[0][b].0[1];
        add_matrix(band, D, col, &(-blk[0]));
        add_matrix(band, D, col + D, &(-blk[1]));
    }
    // DEL rows.
    for k in 1..n {
        let (before, after) = (&jets[k - 1], &jets[k]);
        let row = d2 * k;
        add_block(band, row, d2 * (k - 1), &before.jac[1][0]);
        add_block(band, row, d2 * k, &(before.jac[1][1] + after.jac[0][0]));
        add_block(band, row, d2 * (k + 1), &after.jac[0][1]);
    }

    // Final rows: through p⁺_N = D2 L_d(y_{N−1}, y_N) they depend on y_{N−1} (b = 0) and
    // y_N (b = 1): ∂/∂y_b = F_y δ_{b1} + F_p ∂p⁺_N/∂y_b.
    let last = &jets[n - 1];
    let multipliers = ws.nu.len();
    let fj = boundary::final_jacobian(
        sys,
        &problem.fin,
        &ws.x[n],
        &last.d2,
        &ws.nu,
        &mut ws.psi,
        &mut ws.psi_grad,
    );
    let row0 = d2 * n;
    for b in 0..2 {
        let dp = &last.jac[1][b].0;
        let col = d2 * (n - 1 + b);
        for r in 0..2 {
            for c in 0..2 {
                let mut m = fj.rows[r][2] * dp[0][c] + fj.rows[r][3] * dp[1][c];
                if b == 1 {
                    m += fj.rows[r][c];
                }
                add_matrix(band, row0 + r * D, col + c * D, &m);
            }
        }
    }
    let nu_col = d2 * (n + 1);
    for j in 0..multipliers {
        let g = ws.psi_grad[j];
        for i in 0..D {
            // ∂/∂ν_j of the transversality rows.
            band.add(row0 + i, nu_col + j, g[0][i]);
            band.add(row0 + D + i, nu_col + j, g[1][i]);
        }
        // ψ_j rows: ∇_q ψ_j · ∂q_N/∂y_b − ∇_q̇ ψ_j · ∂p⁺_{λ,N}/∂y_b.
        for b in 0..2 {
            let dp = &last.jac[1][b].0;
            let col = d2 * (n - 1 + b);
            for c in 0..2 {
                let mut row = -(g[1].transpose() * dp[1][c]);
                if b == 1 && c == 0 {
                    row += g[0].transpose();
                }
                for e in 0..D {
                    if row[e] != 0.0 {
                        band.add(row0 + d2 + j, col + c * D + e, row[e]);
                    }
                }
            }
        }
    }
}
