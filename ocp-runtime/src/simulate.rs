//! The plant under a given control, integrated by the classical fourth-order Runge–Kutta
//! method or by the implicit midpoint rule: an independent check of a computed control
//! against the model it came from (the solvers never integrate `q̈ = f + ρu` itself; they
//! solve the discrete Euler–Lagrange equations of the new Lagrangian).

use nalgebra::SVector;

use crate::error::SolveError;
use crate::state::Vector;
use crate::system::System;

/// `q̈ = f(t, q, q̇) + ρ(t, q) u(t)` from `(q0, v0)` over `[0, T]` in `steps` equal RK4 steps,
/// with `visit(k, t_k, q_k, q̇_k)` called at every node (`k = 0 … steps`); returns
/// `(q(T), q̇(T))`.
///
/// ```
/// use ocp::models::DoubleIntegrator;
/// use ocp::{simulate, Vector};
///
/// // q̈ = u with u = 6 − 12t from rest: q(1) = 1, q̇(1) = 0 (RK4 is exact on this cubic).
/// let model = DoubleIntegrator { weight: 0.0, q_target: [0.0], v_target: [0.0] };
/// let start = (Vector::from([0.0]), Vector::from([0.0]));
/// let (q, v) = simulate(&model, start, 1.0, 10, |t| [6.0 - 12.0 * t].into(), |_, _, _, _| {})?;
/// assert!((q[0] - 1.0).abs() < 1e-14 && v[0].abs() < 1e-14);
/// # Ok::<(), ocp::SolveError>(())
/// ```
///
/// # Errors
/// [`SolveError::InvalidProblem`] for `steps = 0`, more than [`MAX_SIMULATION_STEPS`], or a
/// horizon that is not positive and finite; [`SolveError::Simulation`] (with the step) when
/// the state stops being finite.
pub fn simulate<S: System<D, M>, const D: usize, const M: usize>(
    model: &S,
    start: (Vector<D>, Vector<D>),
    horizon: f64,
    steps: usize,
    control: impl FnMut(f64) -> SVector<f64, M>,
    visit: impl FnMut(usize, f64, &Vector<D>, &Vector<D>),
) -> Result<(Vector<D>, Vector<D>), SolveError> {
    march(
        model,
        (start, horizon, steps),
        control,
        visit,
        |t, h, (q, v), a| {
            let (k1q, k1v) = (v, a(t, &q, &v));
            let (q2, v2) = (q + (0.5 * h) * k1q, v + (0.5 * h) * k1v);
            let (k2q, k2v) = (v2, a(t + 0.5 * h, &q2, &v2));
            let (q3, v3) = (q + (0.5 * h) * k2q, v + (0.5 * h) * k2v);
            let (k3q, k3v) = (v3, a(t + 0.5 * h, &q3, &v3));
            let (q4, v4) = (q + h * k3q, v + h * k3v);
            let (k4q, k4v) = (v4, a(t + h, &q4, &v4));
            Some((
                q + (h / 6.0) * (k1q + 2.0 * k2q + 2.0 * k3q + k4q),
                v + (h / 6.0) * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
            ))
        },
    )
}

/// [`simulate`] by the implicit midpoint rule instead: the discrete flow of the plant with
/// the control held at each step's midpoint value,
/// `z_{k+1} = z_k + h F(t_k + h/2, (z_k + z_{k+1})/2)` for `z = (q, q̇)`, `F = (q̇, f + ρu)`
/// (symplectic when the controlled plant is Hamiltonian; order 2). Each step is solved by
/// fixed-point iteration from the explicit Euler predictor, to round-off.
///
/// # Errors
/// As [`simulate`], and [`SolveError::Simulation`] (with the step) for a step whose
/// iteration does not converge (a step too large for the plant's stiffness).
pub fn simulate_midpoint<S: System<D, M>, const D: usize, const M: usize>(
    model: &S,
    start: (Vector<D>, Vector<D>),
    horizon: f64,
    steps: usize,
    control: impl FnMut(f64) -> SVector<f64, M>,
    visit: impl FnMut(usize, f64, &Vector<D>, &Vector<D>),
) -> Result<(Vector<D>, Vector<D>), SolveError> {
    march(
        model,
        (start, horizon, steps),
        control,
        visit,
        |t, h, (q, v), a| {
            let mid = t + 0.5 * h;
            let (mut q1, mut v1) = (q + h * v, v + h * a(t, &q, &v));
            for _ in 0..MIDPOINT_ITERATIONS {
                let (qm, vm) = (0.5 * (q + q1), 0.5 * (v + v1));
                let (q_next, v_next) = (q + h * vm, v + h * a(mid, &qm, &vm));
                let change = (q_next - q1).amax().max((v_next - v1).amax());
                let scale = 1.0 + q_next.amax().max(v_next.amax());
                (q1, v1) = (q_next, v_next);
                if change <= 4.0 * f64::EPSILON * scale {
                    return Some((q1, v1));
                }
            }
            None
        },
    )
}

/// The most steps a simulation takes (about a minute of RK4 steps on a small model): more is
/// an error, not a hang.
pub const MAX_SIMULATION_STEPS: usize = 1 << 30;

/// Fixed-point iterations of one implicit midpoint step before it counts as failed.
const MIDPOINT_ITERATIONS: usize = 100;

/// The acceleration `f(t, q, q̇) + ρ(t, q) u` with the control `u` evaluated at `t`.
type Acceleration<'c, const D: usize> = dyn FnMut(f64, &Vector<D>, &Vector<D>) -> Vector<D> + 'c;

/// The loop both integrators share: the checks of the arguments, `steps` equal steps of
/// `advance(t_k, h, (q_k, q̇_k), acceleration)` (`None`: the step's equations did not
/// converge), the visits, and the finiteness check.
fn march<S: System<D, M>, const D: usize, const M: usize>(
    model: &S,
    ((q0, v0), horizon, steps): ((Vector<D>, Vector<D>), f64, usize),
    mut control: impl FnMut(f64) -> SVector<f64, M>,
    mut visit: impl FnMut(usize, f64, &Vector<D>, &Vector<D>),
    mut advance: impl FnMut(
        f64,
        f64,
        (Vector<D>, Vector<D>),
        &mut Acceleration<'_, D>,
    ) -> Option<(Vector<D>, Vector<D>)>,
) -> Result<(Vector<D>, Vector<D>), SolveError> {
    if steps == 0 || steps > MAX_SIMULATION_STEPS || !(horizon > 0.0 && horizon.is_finite()) {
        return Err(SolveError::InvalidProblem {
            reason: "a simulation needs from 1 to 2³⁰ steps and a positive, finite horizon",
        });
    }
    // t_k = (k/N) T: the last node is at T exactly.
    let time = |k: usize| horizon * (k as f64 / steps as f64);
    // `t_k + h` of the last step can round past T: no evaluation is.
    let mut acceleration = |t: f64, q: &Vector<D>, v: &Vector<D>| {
        let t = t.min(horizon);
        model.drift_at(t, q, v) + model.anchor_at(t, q) * control(t)
    };
    let (mut q, mut v) = (q0, v0);
    visit(0, 0.0, &q, &v);
    for k in 0..steps {
        let (t, t1) = (time(k), time(k + 1));
        let failed = |reason| SolveError::Simulation {
            step: k,
            time: t,
            reason,
        };
        let (q1, v1) = advance(t, t1 - t, (q, v), &mut acceleration).ok_or_else(|| {
            failed("the implicit step did not converge (too large for the plant)")
        })?;
        (q, v) = (q1, v1);
        if !(q.iter().chain(v.iter()).all(|x| x.is_finite())) {
            return Err(failed("the state is no longer finite"));
        }
        visit(k + 1, t1, &q, &v);
    }
    Ok((q, v))
}
