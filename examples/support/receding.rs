//! The receding-horizon controller of `receding_horizon.rs`, shared with the `solve` bench and
//! the dependent-crate measurement: a tracking controller for the circular orbit of radius
//! `r_T`. At every control period it re-solves, from the plant's current state, the problem
//! "stay close to the circular orbit over the next `H` time units", the running cost
//! `ℓ = ½ w ((r − r_T)² + ṙ² + (φ̇ − Ω_T)²)` and a terminal cost of the same form, the final
//! state free, warm-started from the previous solution shifted by one period; the first
//! control goes to a simulated plant (RK4, with a 3 % thrust error the controller does not
//! know about). Heap allocations inside the loop are counted by the
//! [`counting_alloc`](super::counting_alloc) allocator, which the binary must install.

use std::time::Instant;

use super::counting_alloc::allocations;
use ocp::prelude::*;

/// The planar orbit (μ = 1) with one tangential thrust, `r̈ = r φ̇² − 1/r²`,
/// `φ̈ = −2 ṙ φ̇ / r + u / r`, and the cost of the distance to the circular orbit of radius
/// `r_ref` (angular velocity `Ω = r_ref^{−3/2}`): `ℓ = ½ w ((r − r_ref)² + ṙ² + (φ̇ − Ω)²)`,
/// `φ = ½ w_T ((r − r_ref)² + ṙ² + (φ̇ − Ω)²)`. Neither depends on φ: the rotation stays a
/// symmetry.
#[derive(Clone, Copy, Debug)]
pub struct OrbitTracking {
    pub r_ref: f64,
    /// `Ω = r_ref^{−3/2}` (a field: the cost functions run at every quadrature node).
    pub omega_ref: f64,
    pub weight: f64,
    pub terminal_weight: f64,
}

#[ocp_system]
impl OrbitTracking {
    fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        let [r, _phi] = q;
        let [rd, phid] = v;
        [r * phid * phid - 1.0 / (r * r), -2.0 * rd * phid / r]
    }

    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        [[S::zero()], [q[0].recip()]]
    }

    fn running_cost<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> S {
        let (e, w) = (q[0] - self.r_ref, v[1] - self.omega_ref);
        0.5 * self.weight * (e * e + v[0] * v[0] + w * w)
    }

    fn terminal<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> S {
        let (e, w) = (q[0] - self.r_ref, v[1] - self.omega_ref);
        0.5 * self.terminal_weight * (e * e + v[0] * v[0] + w * w)
    }

    #[symmetry]
    fn rotation<S: Scalar>(&self, _q: [S; 2]) -> [S; 2] {
        [S::zero(), S::one()]
    }
}

/// The settings: control periods, steps per horizon (one step is one control period), the
/// horizon `H` and the target radius.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    pub periods: usize,
    pub steps: usize,
    pub horizon: f64,
    pub r_target: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            periods: 240,
            steps: 40,
            horizon: 4.0,
            r_target: 1.5,
        }
    }
}

impl Settings {
    /// The tracking weights: `w = 1` on the way, `w_T = 10` at the end of the horizon.
    pub fn model(&self) -> OrbitTracking {
        OrbitTracking {
            r_ref: self.r_target,
            omega_ref: self.r_target.powf(-1.5),
            weight: 1.0,
            terminal_weight: 10.0,
        }
    }

    /// The control period `H / N`.
    pub fn period(&self) -> f64 {
        self.horizon / self.steps as f64
    }
}

/// What a run measured.
#[derive(Debug)]
pub struct Outcome {
    /// Wall-clock time of every warm-started solve, sorted.
    pub times: Vec<f64>,
    /// Newton iterations and linearisations over all of them.
    pub iterations: usize,
    pub linearisations: usize,
    /// Heap allocations inside the control loop.
    pub allocations: usize,
    /// The period and error of a failed solve, if one failed.
    pub failed: Option<(usize, SolveError)>,
    /// The plant's final state, the applied `∫ ½ u²` and the applied `∫ ℓ`.
    pub q: Vector<2>,
    pub v: Vector<2>,
    pub control_cost: f64,
    pub state_cost: f64,
}

impl Outcome {
    fn new(periods: usize, (q, v): (Vector<2>, Vector<2>)) -> Self {
        Self {
            times: Vec::with_capacity(periods),
            iterations: 0,
            linearisations: 0,
            allocations: 0,
            failed: None,
            q,
            v,
            control_cost: 0.0,
            state_cost: 0.0,
        }
    }

    /// The `p`-quantile of the solve times (`p` in `[0, 1]`).
    pub fn quantile(&self, p: f64) -> f64 {
        let n = self.times.len();
        if n == 0 {
            return f64::NAN;
        }
        self.times[((p * n as f64) as usize).min(n - 1)]
    }
}

/// The true plant `q̈ = f(q, q̇) + ρ(q) u` over one period with `u` held, by RK4 substeps.
fn advance(model: &OrbitTracking, (q, v): (&mut Vector<2>, &mut Vector<2>), u: f64, dt: f64) {
    let substeps = 8;
    let h = dt / substeps as f64;
    // The model's `System` functions (its own generic ones have the same names).
    let acc = |q: &Vector<2>, v: &Vector<2>| {
        System::<2, 1>::drift(model, q, v) + System::<2, 1>::anchor(model, q) * u
    };
    for _ in 0..substeps {
        let (k1q, k1v) = (*v, acc(q, v));
        let (q2, v2) = (*q + k1q * (0.5 * h), *v + k1v * (0.5 * h));
        let (k2q, k2v) = (v2, acc(&q2, &v2));
        let (q3, v3) = (*q + k2q * (0.5 * h), *v + k2v * (0.5 * h));
        let (k3q, k3v) = (v3, acc(&q3, &v3));
        let (q4, v4) = (*q + k3q * h, *v + k3v * h);
        let (k4q, k4v) = (v4, acc(&q4, &v4));
        *q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0);
        *v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
    }
}

/// The control of the plan's first step (at its midpoint), which the plant gets.
fn first_control(
    model: &OrbitTracking,
    ws: &ocp::FullDiscretisation<2>,
) -> Result<f64, SolveError> {
    let (y0, y1) = (ws.states()[0], ws.states()[1]);
    let mid = 0.5 * (y0 + y1);
    let u = model
        .control(&mid.q, &mid.lam)
        .map_err(|source| SolveError::Model {
            iteration: 0,
            node: 0,
            source,
        })?;
    Ok(u[0])
}

/// Runs the control loop from the circular orbit of radius 1; `Err` when the first (cold)
/// solve fails.
pub fn run(settings: Settings) -> Result<Outcome, SolveError> {
    let Settings {
        periods,
        steps,
        horizon,
        ..
    } = settings;
    let model = settings.model();
    let dt = settings.period();
    let problem = |q: &Vector<2>, v: &Vector<2>| {
        Problem::new(&model, horizon, steps)
            .initial([q[0], q[1]], [v[0], v[1]])
            .final_conditions(Final::free())
    };
    let thrust_error = 1.03;
    let (mut q, mut v) = (Vector::from([1.0, 0.0]), Vector::from([0.0, 1.0]));
    let mut ws = FullDiscretisation::new(&problem(&q, &v));
    problem(&q, &v).solver().solve_in(&mut ws)?;
    let mut out = Outcome::new(periods, (q, v));
    let before = allocations();
    for period in 0..periods {
        if period > 0 {
            ws.shift_left(1);
            let start = Instant::now();
            let report = problem(&q, &v).solver().warm_start_in(&mut ws);
            let elapsed = start.elapsed().as_secs_f64();
            match report {
                Ok(r) => {
                    out.iterations += r.iterations;
                    out.linearisations += r.linearisations;
                }
                Err(e) => {
                    out.failed = Some((period, e));
                    break;
                }
            }
            out.times.push(elapsed);
        }
        let u = match first_control(&model, &ws) {
            Ok(u) => u,
            Err(e) => {
                out.failed = Some((period, e));
                break;
            }
        };
        out.control_cost += 0.5 * u * u * dt;
        out.state_cost += model.state_cost(&q, &v) * dt;
        advance(&model, (&mut q, &mut v), thrust_error * u, dt);
    }
    out.allocations = allocations() - before;
    out.times.sort_by(f64::total_cmp);
    (out.q, out.v) = (q, v);
    Ok(out)
}

/// [`run`] `runs` times (at least once): the run with the lowest median solve time, the one
/// the rest of a shared machine disturbed least, and the median of the runs' medians. A run
/// with a failed solve is returned at once.
// For the timings of the bench and the user crate; the example itself runs once.
#[allow(dead_code)]
pub fn least_disturbed(settings: Settings, runs: usize) -> Result<(Outcome, f64), SolveError> {
    let mut best = run(settings)?;
    let mut medians = vec![best.quantile(0.5)];
    for _ in 1..runs {
        if best.failed.is_some() {
            break;
        }
        let out = run(settings)?;
        medians.push(out.quantile(0.5));
        if out.failed.is_some() || out.quantile(0.5) < best.quantile(0.5) {
            best = out;
        }
    }
    medians.sort_by(f64::total_cmp);
    Ok((best, medians[medians.len() / 2]))
}
