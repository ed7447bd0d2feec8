//! The solution of a discrete optimal control problem and its outputs (CSV, JSON).

use alloc::{string::String, vec::Vec};
#[cfg(feature = "std")]
use std::io::{self, Write};

use nalgebra::SVector;

use crate::certificate::{Certificate, Scratch, certify};
use crate::controls::Controls;
use crate::discretisation::{Discretisation, StageValues};
use crate::engine::{History, SolveReport, Termination};
use crate::error::{ModelError, SolveError};
use crate::problem::Problem;
use crate::scheme::Scheme;
use crate::solve::Start;
use crate::state::{State, Vector};
use crate::system::System;

/// What a solver holds at the end of a solve: the nodes, their discrete momenta and the
/// terminal multipliers.
pub(crate) struct Trajectory<'s, const D: usize> {
    pub states: &'s [State<D>],
    pub momenta: &'s [State<D>],
    pub nu: &'s [f64],
    /// Interior stage values of every step, or empty (then recomputed from the nodes).
    pub stages: &'s [StageValues<D>],
    /// Storage for the certificate (a full-discretisation workspace's), or `None`.
    pub scratch: Option<Scratch<'s>>,
}

/// A converged discrete trajectory with everything derived from it.
///
/// Nodes `t_k = k h`, `k = 0 … N`. The momenta are the discrete Legendre transforms
/// `p_k = p⁻_k = −D1 L_d(y_k, y_{k+1})` for `k < N` and `p_N = p⁺_N = D2 L_d(y_{N−1}, y_N)`
/// (on a solution `p⁺_k = p⁻_k` at interior nodes), the discrete velocities `v_k = −p_{λ,k}`.
#[derive(Clone)]
pub struct Solution<const D: usize, const M: usize> {
    /// Name of the model.
    pub model: &'static str,
    /// The discrete Lagrangian used.
    pub scheme: Scheme,
    /// Horizon `T`.
    pub horizon: f64,
    /// Node times `t_k`.
    pub times: Vec<f64>,
    /// Nodes `y_k = (q_k, λ_k)`.
    pub states: Vec<State<D>>,
    /// Discrete momenta `p_k = (p_{q,k}, p_{λ,k})`.
    pub momenta: Vec<State<D>>,
    /// Controls `u = g(q)⁻¹ ρ(q)ᵀ λ` at the scheme's quadrature nodes of every step, in time
    /// order (for `Midpoint` the step midpoints, `u_{k+½}`; for `Trapezoidal` both ends of
    /// every step), at the times [`Self::control_times`].
    pub controls: Vec<SVector<f64, M>>,
    /// Times of the controls.
    pub control_times: Vec<f64>,
    /// Terminal multipliers `ν` (empty unless the final conditions are a manifold).
    pub multipliers: Vec<f64>,
    /// Discrete running cost `Σ_k h Σ_i w_i [ℓ(q, q̇) + ½ λᵀ b λ]` at the scheme's quadrature nodes.
    pub running_cost: f64,
    /// Terminal cost `φ(q_N, v_N)`.
    pub terminal_cost: f64,
    /// The cost of the time `w·T` of a free final time (0 on a fixed horizon).
    pub time_cost: f64,
    /// Fixed-horizon solves of a free final time (0 on a fixed horizon): the search for the
    /// `T` whose mean discrete energy is the weight `w`.
    pub final_time_solves: usize,
    /// Hamiltonian `H̃(t_k, y_k, p_k)` at every node (at the node's time for a time-dependent
    /// model, where it is not conserved: `dH̃/dt = −∂L/∂t`).
    pub hamiltonian: Vec<f64>,
    /// Discrete momentum maps `I_k = p_k·ξ_Y(y_k)`, one vector per symmetry.
    pub momentum_maps: Vec<Vec<f64>>,
    /// Names of the symmetries (as in the model).
    pub symmetry_names: &'static [&'static str],
    /// Newton iterations (simplified steps with the last factorisation included).
    pub iterations: usize,
    /// Linearisations (Jacobian evaluations and factorisations) among the iterations.
    pub linearisations: usize,
    /// Residual `‖F‖∞` before every iteration and at the end (the first 64 entries).
    pub residual_history: Vec<f64>,
    /// Final residual `‖F‖∞`.
    pub final_residual: f64,
    /// Which convergence test stopped the solve.
    pub termination: Termination,
    /// The second-order test: a certified local minimum, a saddle, or inconclusive.
    pub certificate: Certificate,
    /// Which start gave the solution (the guess, or a fallback of [`crate::Solver::solve`]).
    pub start: Start,
    /// Newton iterations of the other attempts of [`Solver::solve`](crate::Solver::solve)
    /// and of the coarser grids or path stages before it (0 from the guess alone).
    pub failed_iterations: usize,
    /// The other extremals [`Solver::solve`](crate::Solver::solve) reached from its other
    /// starts, by increasing cost (empty when every start that converged reached this one):
    /// the solution is the certified minimum of least cost among them.
    pub other_extremals: Vec<OtherExtremal>,
    /// The estimated discretisation errors, where the solve was asked for them
    /// ([`Solver::error_estimate`](crate::Solver::error_estimate)).
    pub error: Option<crate::solve::ErrorEstimate>,
    /// Whether the grid is uniform (else the steps are those of [`Self::times`]).
    uniform: bool,
    /// Interior control points of every step (empty for the two-point schemes).
    stages: Vec<StageValues<D>>,
    /// The unbounded optimum `g⁻¹ρᵀλ` at the `s + 1` control points of every step (dense
    /// output, projected on the admissible controls).
    knot_controls: Vec<SVector<f64, M>>,
    admissible_controls: Controls<M>,
}

/// An extremal of the problem other than the one a [`Solution`] holds, reached from another
/// start of [`Solver::solve`](crate::Solver::solve).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OtherExtremal {
    /// The start that reached it.
    pub start: Start,
    /// Its cost.
    pub cost: f64,
    /// Its second-order verdict.
    pub extremal: crate::Extremal,
}

/// The interior stages of every step at their stationary values: the solver's, or solved
/// from the nodes when it kept none (empty for the two-point schemes). Errors carry the step.
fn stationary_stages<S: System<D, M>, const D: usize, const M: usize>(
    disc: &Discretisation<'_, S, D, M>,
    states: &[State<D>],
    stages: &[StageValues<D>],
) -> Result<Vec<StageValues<D>>, (usize, ModelError)> {
    let n = states.len().saturating_sub(1);
    if disc.scheme().interior_points() == 0 {
        return Ok(Vec::new());
    }
    if stages.len() == n {
        return Ok(stages.to_vec());
    }
    (0..n)
        .map(|k| {
            (disc.at_step(k))
                .stationary_stages(&states[k], &states[k + 1])
                .map_err(|e| (k, e))
        })
        .collect()
}

/// What the steps give at their quadrature nodes and control points.
struct StepOutputs<const M: usize> {
    controls: Vec<SVector<f64, M>>,
    control_times: Vec<f64>,
    knot_controls: Vec<SVector<f64, M>>,
    running_cost: f64,
}

impl<const M: usize> StepOutputs<M> {
    /// Controls and running cost at the quadrature nodes of every step, and the controls at
    /// its control points (for the dense output). Errors carry the step.
    fn of<S: System<D, M>, const D: usize>(
        (disc, horizon): (&Discretisation<'_, S, D, M>, f64),
        states: &[State<D>],
        stages: &[StageValues<D>],
    ) -> Result<Self, (usize, ModelError)> {
        let scheme = disc.scheme();
        let n = states.len().saturating_sub(1);
        let mut out = Self {
            controls: Vec::with_capacity(n * scheme.nodes().len()),
            control_times: Vec::with_capacity(n * scheme.nodes().len()),
            knot_controls: Vec::with_capacity(n * (scheme.degree() + 1)),
            running_cost: 0.0,
        };
        for k in 0..n {
            let (y0, y1) = (&states[k], &states[k + 1]);
            let step = stages.get(k).copied().unwrap_or_default();
            let at_step = disc.at_step(k);
            out.running_cost += at_step
                .step_cost_and_controls(y0, y1, &step, |c, u| {
                    out.controls.push(u);
                    out.control_times.push(match disc.nodes() {
                        Some(_) => at_step.start_time() + c * at_step.step_size(),
                        // (k + c)/N · T: the last end node is T exactly.
                        None => horizon * ((k as f64 + c) / n as f64),
                    });
                })
                .map_err(|e| (k, e))?;
            let knots = scheme.control_points().iter();
            for (y, &c) in step.points(scheme, y0, y1)[..=scheme.degree()]
                .iter()
                .zip(knots)
            {
                // The unbounded optimum g⁻¹ρᵀλ, projected on U where it is interpolated.
                let free =
                    at_step
                        .model_at(c)
                        .control_jet_within(&y.q, &y.lam, &Controls::Unbounded);
                let u = free.map_err(|e| (k, e))?.u;
                out.knot_controls.push(u);
            }
        }
        Ok(out)
    }
}

/// What the nodes give: `H̃(y_k, p_k)` at `t_k` and the discrete momentum maps of every
/// symmetry. Errors carry the node.
#[allow(clippy::type_complexity)]
fn node_outputs<S: System<D, M>, const D: usize, const M: usize>(
    disc: &Discretisation<'_, S, D, M>,
    (states, momenta): (&[State<D>], &[State<D>]),
) -> Result<(Vec<f64>, Vec<Vec<f64>>), (usize, ModelError)> {
    let hamiltonian = (states.iter().zip(momenta).enumerate())
        .map(|(k, (y, p))| {
            (disc.model_at_time(disc.node_time(k)).hamiltonian(y, p)).map_err(|e| (k, e))
        })
        .collect::<Result<Vec<f64>, _>>()?;
    let momentum_maps = (0..S::SYMMETRIES.len())
        .map(|i| {
            (states.iter().zip(momenta))
                .map_while(|(y, p)| disc.momentum_map(i, y, p))
                .collect()
        })
        .collect();
    Ok((hamiltonian, momentum_maps))
}

/// A summary a person can read: the cost and its parts, the end point, how the solve went
/// (never the thousands of numbers of the trajectory; they are fields).
impl<const D: usize, const M: usize> core::fmt::Debug for Solution<D, M> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let end = self.states.last().map(|y| y.q.as_slice().to_vec());
        f.debug_struct("Solution")
            .field("model", &self.model)
            .field("scheme", &self.scheme)
            .field("horizon", &self.horizon)
            .field("steps", &self.steps())
            .field("cost", &self.cost())
            .field("running_cost", &self.running_cost)
            .field("terminal_cost", &self.terminal_cost)
            .field("time_cost", &self.time_cost)
            .field("q_end", &end)
            .field("iterations", &self.iterations)
            .field("linearisations", &self.linearisations)
            .field("final_residual", &self.final_residual)
            .field("termination", &self.termination)
            .field("certificate", &self.certificate.extremal)
            .field("start", &self.start)
            .field("failed_iterations", &self.failed_iterations)
            .field("other_extremals", &self.other_extremals)
            .field("error", &self.error)
            .finish_non_exhaustive()
    }
}

impl<const D: usize, const M: usize> Solution<D, M> {
    /// The solution of `problem` from what its solver holds, with the costs, controls,
    /// Hamiltonian and momentum maps evaluated on it.
    pub(crate) fn new<S: System<D, M>>(
        problem: &Problem<'_, S, D, M>,
        trajectory: Trajectory<'_, D>,
        report: &SolveReport,
        history: &History,
    ) -> Result<Self, SolveError> {
        let (sys, disc) = (problem.model, problem.discretisation());
        let Trajectory {
            states,
            momenta,
            nu,
            stages,
            scratch,
        } = trajectory;
        let n = problem.steps;
        let at = |(node, source)| SolveError::Model {
            iteration: report.iterations,
            node,
            source,
        };
        let stages = stationary_stages(&disc, states, stages).map_err(at)?;
        let outputs = StepOutputs::of((&disc, problem.horizon), states, &stages).map_err(at)?;
        let StepOutputs {
            controls,
            control_times,
            knot_controls,
            running_cost,
        } = outputs;
        let (last, p_last) = (&states[n], &momenta[n]);
        let terminal_cost = problem.fin.terminal_cost(sys, &last.q, &(-p_last.lam));
        let cost = running_cost + terminal_cost;
        if !cost.is_finite() {
            return Err(SolveError::NonFiniteCost {
                iterations: report.iterations,
                cost,
            });
        }
        let (hamiltonian, momentum_maps) = node_outputs(&disc, (states, momenta)).map_err(at)?;
        let certificate = certify(problem, (states, &stages, nu), scratch);
        Ok(Self {
            model: S::NAME,
            scheme: problem.scheme,
            horizon: problem.horizon,
            // k/N · T on a uniform grid: t_N is T exactly.
            times: (0..=n).map(|k| problem.node_time(k)).collect(),
            states: states.to_vec(),
            momenta: momenta.to_vec(),
            controls,
            control_times,
            multipliers: nu.to_vec(),
            running_cost,
            terminal_cost,
            time_cost: 0.0,
            final_time_solves: 0,
            hamiltonian,
            momentum_maps,
            symmetry_names: S::SYMMETRIES,
            iterations: report.iterations,
            linearisations: report.linearisations,
            residual_history: history.entries().to_vec(),
            final_residual: report.residual,
            termination: report.termination,
            certificate,
            start: Start::Guess,
            failed_iterations: 0,
            other_extremals: Vec::new(),
            error: None,
            uniform: problem.is_uniform(),
            stages,
            knot_controls,
            admissible_controls: *disc.controls(),
        })
    }

    /// Whether `other` (of the same problem) is the same extremal: the same verdict and the
    /// same nodes `q_k` to `10⁻⁶` of their largest coordinate (a comparison of costs alone
    /// merges two mirror images of one manoeuvre, and splits one extremal whose cost is zero
    /// or at round-off).
    pub(crate) fn is_same_extremal(&self, other: &Self) -> bool {
        if self.certificate.extremal != other.certificate.extremal || self.steps() != other.steps()
        {
            return false;
        }
        let nodes = 0..=self.steps();
        let scale = nodes.clone().fold(0.0_f64, |m, k| {
            m.max(self.q(k).amax()).max(other.q(k).amax())
        });
        let gap = nodes.fold(0.0_f64, |m, k| m.max((self.q(k) - other.q(k)).amax()));
        gap <= 1e-6 * scale
    }

    /// The step containing time `t` (clamped to `[0, T]`) and the fraction `τ ∈ [0, 1]` of it,
    /// or `None` for a solution without steps.
    fn locate(&self, t: f64) -> Option<(usize, f64)> {
        let n = self.steps();
        if n == 0 {
            return None;
        }
        if let Some(times) = self.given_times() {
            let t = if t.is_nan() { 0.0 } else { t };
            let k = times.partition_point(|&x| x <= t).clamp(1, n) - 1;
            let tau = (t - times[k]) / (times[k + 1] - times[k]);
            return Some((k, tau.clamp(0.0, 1.0)));
        }
        let s = (t / self.horizon * n as f64).clamp(0.0, n as f64);
        let s = if s.is_nan() { 0.0 } else { s };
        let k = (libm::floor(s) as usize).min(n - 1);
        Some((k, s - k as f64))
    }

    /// The node times of a grid of given nodes (`None` on a uniform grid, or where the times
    /// were trimmed).
    fn given_times(&self) -> Option<&[f64]> {
        (!self.uniform && self.times.len() == self.states.len() && self.times.len() >= 2)
            .then_some(&self.times[..])
    }

    /// The length of step `k`.
    fn step_length(&self, k: usize) -> f64 {
        match self.given_times() {
            Some(times) => times[k + 1] - times[k],
            None => self.horizon / self.steps() as f64,
        }
    }

    /// `y(t) = Σ_j ℓ_j(τ) Y_j` and `ẏ(t)` on the step polynomial of the scheme (degree `s`:
    /// dense output accurate to `O(h^{s+1})`), clamped to `[0, T]`.
    pub fn polynomial_at(&self, t: f64) -> (State<D>, State<D>) {
        if t.is_nan() {
            let nan = State::new(Vector::repeat(f64::NAN), Vector::repeat(f64::NAN));
            return (nan, nan);
        }
        let Some((k, tau)) = self.locate(t) else {
            return (
                self.states.first().copied().unwrap_or_else(State::zeros),
                State::zeros(),
            );
        };
        self.step_polynomial(k, tau)
    }

    /// `y` and `ẏ` at the fraction `τ ∈ [0, 1]` of step `k < N` on its polynomial (both ends
    /// of a step on its own polynomial).
    pub(crate) fn step_polynomial(&self, k: usize, tau: f64) -> (State<D>, State<D>) {
        let stages = self.stages.get(k).copied().unwrap_or_default();
        let points = stages.points(self.scheme, &self.states[k], &self.states[k + 1]);
        let (value, slope) = self.scheme.basis_at(tau);
        let h = self.step_length(k);
        let (mut y, mut ydot) = (State::zeros(), State::zeros());
        for j in 0..=self.scheme.degree() {
            y += value[j] * points[j];
            ydot += (slope[j] / h) * points[j];
        }
        (y, ydot)
    }

    /// Replays the solution's control `u_at(t)` through the plant `q̈ = f + ρu` of `model` with
    /// `steps` RK4 steps from `(q_0, v_0)`, and returns how far the end lands from `(q_N, v_N)`:
    /// `(max |q(T) − q_N|, max |q̇(T) − v_N|)`. Once `steps` resolves the control, it shrinks
    /// with the order of the scheme as the grid is refined (measured on the polar transfer:
    /// 2.0, 3.9–4.0, 6.0 for midpoint, gauss2, gauss3; tests/simulate.rs).
    ///
    /// # Errors
    /// As [`crate::simulate`].
    pub fn replay<S: System<D, M>>(
        &self,
        model: &S,
        steps: usize,
    ) -> Result<(f64, f64), SolveError> {
        let n = self.steps();
        let start = (self.q(0), self.v(0));
        let (q, v) = crate::simulate(
            model,
            start,
            self.horizon,
            steps,
            |t| self.u_at(t),
            |_, _, _, _| {},
        )?;
        Ok(((q - self.q(n)).amax(), (v - self.v(n)).amax()))
    }

    /// The interior control points of every step at their stationary values (empty for the
    /// two-point schemes): with the nodes, the complete discrete solution; pass a copy to
    /// [`Discretisation::step_jet_from`](crate::Discretisation::step_jet_from) to re-evaluate a
    /// step at this solution.
    pub fn stage_values(&self) -> &[StageValues<D>] {
        &self.stages
    }

    /// `q(t)` on the step polynomial (see [`Self::polynomial_at`]).
    pub fn q_at(&self, t: f64) -> Vector<D> {
        self.polynomial_at(t).0.q
    }

    /// `q̇(t)`, the derivative of the step polynomial.
    pub fn v_at(&self, t: f64) -> Vector<D> {
        self.polynomial_at(t).1.q
    }

    /// `λ(t)` on the step polynomial.
    pub fn lam_at(&self, t: f64) -> Vector<D> {
        self.polynomial_at(t).0.lam
    }

    /// `u(t)`: the polynomial of degree `s` through the unbounded optimum `g⁻¹ρᵀλ` at the
    /// step's control points (the same order as [`Self::q_at`]), projected on the admissible
    /// controls (clamped to a box, shortened to a ball: a saturated arc stays on its bound and
    /// a switch falls inside its step); zero without steps.
    pub fn u_at(&self, t: f64) -> SVector<f64, M> {
        if t.is_nan() {
            return SVector::repeat(f64::NAN);
        }
        let Some((k, tau)) = self.locate(t) else {
            return SVector::zeros();
        };
        self.admissible_controls.project(self.free_control(k, tau))
    }

    /// The times where the control enters or leaves a bound, in increasing order: the sign
    /// changes of the switching functions of the admissible set along the dense output of the
    /// unbounded optimum `g⁻¹ρᵀλ` (sampled 8 times per step, each change located by bisection
    /// on the step polynomial to round-off). Empty for unbounded controls.
    ///
    /// With nodes at these times ([`crate::grid_through`], [`Problem::node_times`](crate::Problem::node_times))
    /// no step contains a switch, and J converges with the order of the scheme again instead of
    /// about 2.
    pub fn switching_times(&self) -> Vec<f64> {
        const SAMPLES: usize = 8;
        let mut times = Vec::new();
        let switching = |k: usize, tau: f64, j: usize| {
            let mut value = f64::NAN;
            let free = self.free_control(k, tau);
            self.admissible_controls.switching_functions(&free, |i, v| {
                if i == j {
                    value = v
                }
            });
            value
        };
        let faces = {
            let mut count = 0;
            self.admissible_controls
                .switching_functions(&SVector::zeros(), |_, _| count += 1);
            count
        };
        for k in 0..self.steps() {
            let start = self
                .times
                .get(k)
                .copied()
                .unwrap_or(k as f64 * self.step_length(k));
            for j in 0..faces {
                for i in 0..SAMPLES {
                    let (a, b) = (i as f64 / SAMPLES as f64, (i + 1) as f64 / SAMPLES as f64);
                    let (fa, fb) = (switching(k, a, j), switching(k, b, j));
                    if !(fa * fb < 0.0 || (fb == 0.0 && fa != 0.0)) {
                        continue;
                    }
                    let tau = bisect(|tau| switching(k, tau, j), (a, fa), b);
                    times.push(start + tau * self.step_length(k));
                }
            }
        }
        times.sort_by(f64::total_cmp);
        times
    }

    /// The unbounded optimum `g⁻¹ρᵀλ` at the fraction `τ` of step `k` (dense output).
    fn free_control(&self, k: usize, tau: f64) -> SVector<f64, M> {
        let knots = self.scheme.degree() + 1;
        let (value, _) = self.scheme.basis_at(tau);
        (self.knot_controls.iter().skip(k * knots).take(knots))
            .zip(value)
            .fold(SVector::zeros(), |u, (uj, l)| u + l * uj)
    }

    /// The admissible controls the solution was computed with.
    pub fn admissible_controls(&self) -> &Controls<M> {
        &self.admissible_controls
    }

    /// Number of steps `N` (0 for a solution without nodes).
    pub fn steps(&self) -> usize {
        self.states.len().saturating_sub(1)
    }

    /// The discrete cost `J_d = φ(q_N, v_N) + Σ_k h Σ_i w_i ½ λᵀ b(q) λ`.
    pub fn cost(&self) -> f64 {
        self.running_cost + self.terminal_cost + self.time_cost
    }

    /// Newton iterations.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Final residual `‖F‖∞`.
    pub fn residual(&self) -> f64 {
        self.final_residual
    }

    /// Which convergence test stopped the solve.
    pub fn termination(&self) -> Termination {
        self.termination
    }

    /// The second-order certificate (MATH.md §9): whether the solution is a strict local
    /// minimum of the cost on the discrete dynamics, a saddle, or neither can be told.
    pub fn certificate(&self) -> &Certificate {
        &self.certificate
    }

    /// `q_k` (panics past `N`, like slice indexing).
    pub fn q(&self, k: usize) -> Vector<D> {
        self.states[k].q
    }

    /// `λ_k`.
    pub fn lam(&self, k: usize) -> Vector<D> {
        self.states[k].lam
    }

    /// Discrete velocity `v_k = −p_{λ,k}`.
    pub fn v(&self, k: usize) -> Vector<D> {
        -self.momenta[k].lam
    }

    /// Largest `|I_k − I_0|` of symmetry `index` (the discrete Noether drift); `None` past
    /// the model's last symmetry.
    pub fn noether_drift(&self, index: usize) -> Option<f64> {
        let i = self.momentum_maps.get(index)?;
        let first = *i.first()?;
        Some(i.iter().fold(0.0, |m, x| m.max((x - first).abs())))
    }

    /// The state at time `t`, linear between nodes (clamped to `[0, T]`; NaN at `t = NaN`).
    pub fn state_at(&self, t: f64) -> State<D> {
        self.state_at_fraction(t / self.horizon)
    }

    /// The state at normalised time `s = t/T ∈ [0, 1]`, linear between nodes (zero for a
    /// solution without nodes).
    pub fn state_at_fraction(&self, fraction: f64) -> State<D> {
        let n = self.steps();
        if fraction.is_nan() {
            return State::new(Vector::repeat(f64::NAN), Vector::repeat(f64::NAN));
        }
        match self.states.as_slice() {
            [] => State::zeros(),
            [only] => *only,
            states if self.given_times().is_some() => {
                let (k, w) = self.locate(fraction * self.horizon).unwrap_or((0, 0.0));
                (1.0 - w) * states[k] + w * states[k + 1]
            }
            states => {
                let s = (fraction * n as f64).clamp(0.0, n as f64);
                let k = (libm::floor(s) as usize).min(n - 1);
                let w = s - k as f64;
                (1.0 - w) * states[k] + w * states[k + 1]
            }
        }
    }

    /// One CSV row per node: `k, t, q_i…, lambda_i…, v_i…, u_a…` (the control at the first
    /// quadrature node of the step that starts at the node; empty on the last row), `H`, one
    /// column per symmetry.
    pub fn to_csv(&self) -> String {
        use alloc::{format, string::ToString};
        let nodes = self.scheme.nodes().len();
        let mut header = alloc::vec!["k".to_string(), "t".to_string()];
        header.extend((0..D).map(|i| format!("q{i}")));
        header.extend((0..D).map(|i| format!("lambda{i}")));
        header.extend((0..D).map(|i| format!("v{i}")));
        header.extend((0..M).map(|a| format!("u{a}")));
        header.push("H".to_string());
        header.extend(self.symmetry_names.iter().map(|s| format!("I_{s}")));
        let mut out = header.join(",");
        out.push('\n');
        // The fields are public: a row takes what each of them has (a user may have trimmed
        // one), empty cells for the rest.
        let cells = |x: Option<Vector<D>>| match x {
            Some(x) => x.iter().map(f64::to_string).collect::<Vec<_>>(),
            None => (0..D).map(|_| String::new()).collect(),
        };
        for (k, y) in self.states.iter().enumerate() {
            let t = self.times.get(k).map_or(String::new(), f64::to_string);
            let mut row = alloc::vec![k.to_string(), t];
            row.extend(y.q.iter().map(f64::to_string));
            row.extend(y.lam.iter().map(f64::to_string));
            row.extend(cells(self.momenta.get(k).map(|p| -p.lam)));
            match self.controls.get(k * nodes).filter(|_| k < self.steps()) {
                Some(u) => row.extend(u.iter().map(f64::to_string)),
                None => row.extend((0..M).map(|_| String::new())),
            }
            row.push(
                self.hamiltonian
                    .get(k)
                    .map_or(String::new(), f64::to_string),
            );
            row.extend(
                (self.momentum_maps.iter()).map(|i| i.get(k).map_or(String::new(), f64::to_string)),
            );
            out.push_str(&row.join(","));
            out.push('\n');
        }
        out
    }

    #[cfg(feature = "std")]
    /// Writes [`Self::to_csv`] to `out`.
    ///
    /// # Errors
    /// The writer's.
    pub fn write_csv<W: Write>(&self, mut out: W) -> io::Result<()> {
        out.write_all(self.to_csv().as_bytes())
    }
}

#[cfg(feature = "serde")]
mod json {
    use super::Solution;
    use serde::ser::{Serialize, SerializeStruct, Serializer};

    impl<const D: usize, const M: usize> Serialize for Solution<D, M> {
        fn serialize<Z: Serializer>(&self, s: Z) -> Result<Z::Ok, Z::Error> {
            let q: Vec<&[f64]> = self.states.iter().map(|y| y.q.as_slice()).collect();
            let lam: Vec<&[f64]> = self.states.iter().map(|y| y.lam.as_slice()).collect();
            let v: Vec<Vec<f64>> = (self.momenta.iter())
                .map(|p| (-p.lam).as_slice().to_vec())
                .collect();
            let u: Vec<&[f64]> = self.controls.iter().map(|u| u.as_slice()).collect();
            let maps: Vec<(&str, &Vec<f64>)> = self
                .symmetry_names
                .iter()
                .copied()
                .zip(self.momentum_maps.iter())
                .collect();
            let mut st = s.serialize_struct("Solution", 20)?;
            st.serialize_field("model", self.model)?;
            st.serialize_field("scheme", self.scheme.name())?;
            st.serialize_field("horizon", &self.horizon)?;
            st.serialize_field("steps", &self.steps())?;
            st.serialize_field("cost", &self.cost())?;
            st.serialize_field("running_cost", &self.running_cost)?;
            st.serialize_field("terminal_cost", &self.terminal_cost)?;
            st.serialize_field("iterations", &self.iterations)?;
            st.serialize_field("residual_history", &self.residual_history)?;
            st.serialize_field("t", &self.times)?;
            st.serialize_field("q", &q)?;
            st.serialize_field("lambda", &lam)?;
            st.serialize_field("v", &v)?;
            st.serialize_field("u", &u)?;
            st.serialize_field("hamiltonian", &self.hamiltonian)?;
            st.serialize_field("momentum_maps", &maps)?;
            st.serialize_field("multipliers", &self.multipliers)?;
            let certificate = match self.certificate.extremal {
                crate::Extremal::Minimum => "minimum",
                crate::Extremal::Saddle { .. } => "saddle",
                _ => "inconclusive",
            };
            st.serialize_field("certificate", certificate)?;
            let inertia = self
                .certificate
                .inertia
                .map(|i| [i.positive, i.negative, i.zero]);
            st.serialize_field("inertia", &inertia)?;
            st.serialize_field("failed_iterations", &self.failed_iterations)?;
            st.end()
        }
    }

    impl<const D: usize, const M: usize> Solution<D, M> {
        /// The solution as one JSON object.
        ///
        /// # Errors
        /// The serializer's (none for finite numbers; JSON has no NaN or ∞, which become `null`).
        pub fn to_json(&self) -> Result<String, serde_json::Error> {
            serde_json::to_string(self)
        }
    }
}

/// A root of `f` in `[a, b]` where `f(a) = fa` and `f(b)` have opposite signs (or `f(b) = 0`),
/// by bisection to the resolution of `τ`.
fn bisect(f: impl Fn(f64) -> f64, (mut a, mut fa): (f64, f64), mut b: f64) -> f64 {
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let fm = f(m);
        if (fm < 0.0) == (fa < 0.0) && fm != 0.0 {
            (a, fa) = (m, fm);
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Node times `0 = t_0 < … < t_N = horizon` of `steps` steps with a node at every time of
/// `through` inside `(0, horizon)`: each interval between those times gets a share of the
/// steps in proportion to its length (at least one), uniform within it. Times closer than
/// `10⁻⁶ T` to another are merged. The grid for [`crate::Problem::node_times`] that puts nodes
/// at the switches of a bounded control ([`Solution::switching_times`]).
///
/// ```
/// let nodes = ocp::grid_through(2.0, 8, &[0.5]);
/// assert_eq!(nodes.len(), 9);
/// assert!(nodes.contains(&0.5) && nodes[0] == 0.0 && nodes[8] == 2.0);
/// ```
pub fn grid_through(horizon: f64, steps: usize, through: &[f64]) -> Vec<f64> {
    let merge = 1e-6 * horizon;
    let mut breaks = alloc::vec![0.0];
    let mut inner: Vec<f64> = through
        .iter()
        .copied()
        .filter(|t| t.is_finite() && *t > merge && *t < horizon - merge)
        .collect();
    inner.sort_by(f64::total_cmp);
    for t in inner {
        if t - breaks[breaks.len() - 1] > merge {
            breaks.push(t);
        }
    }
    breaks.push(horizon);
    let intervals = breaks.len() - 1;
    if steps < intervals {
        // Too few steps for a node at every time: the uniform grid.
        return (0..=steps)
            .map(|k| horizon * (k as f64 / steps.max(1) as f64))
            .collect();
    }
    // Largest remainders: every interval at least one step, the shares summing to `steps`.
    let extra = (steps - intervals) as f64;
    let share = |i: usize| extra * (breaks[i + 1] - breaks[i]) / horizon;
    let mut counts: Vec<usize> = (0..intervals).map(|i| 1 + share(i) as usize).collect();
    let mut left = steps - counts.iter().sum::<usize>();
    let mut order: Vec<usize> = (0..intervals).collect();
    order.sort_by(|&a, &b| {
        let frac = |i: usize| share(i) - libm::floor(share(i));
        frac(b).total_cmp(&frac(a))
    });
    for &i in order.iter().cycle() {
        if left == 0 {
            break;
        }
        counts[i] += 1;
        left -= 1;
    }
    let mut nodes = Vec::with_capacity(steps + 1);
    for (i, &count) in counts.iter().enumerate() {
        let (a, b) = (breaks[i], breaks[i + 1]);
        nodes.extend((0..count).map(|j| a + (b - a) * (j as f64 / count as f64)));
    }
    nodes.push(horizon);
    nodes
}
