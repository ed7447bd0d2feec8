//! A seeded generator of hostile problems and a judge of what the solvers return: every input
//! must give a typed error, or an `Ok` that satisfies its own equations, without panicking and
//! within a bounded time.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use ocp::models::{DoubleIntegrator, OrbitCartesian, OrbitPolar};
use ocp::{
    ContinuationOptions, Discretisation, Final, Flow, Guess, Problem, Scalar, Scheme, Solution,
    State, System, Vector, continuation,
};

/// A small deterministic generator (64-bit LCG, high bits).
/// `q̈ = u` tracking `sin t` with a running cost of the state that takes the time.
pub struct Tracking;

#[ocp::ocp_system]
impl Tracking {
    fn drift<S: Scalar>(&self, _q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [S::zero()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
    fn running_cost<S: Scalar>(&self, t: S, q: [S; 1], v: [S; 1]) -> S {
        let e = q[0] - t.sin();
        0.5 * e * e + 0.1 * v[0] * v[0]
    }
}

pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(
            seed.wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407),
        )
    }
    pub fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    pub fn unit(&mut self) -> f64 {
        self.next() as f64 / (1u64 << 31) as f64
    }
    /// A number that is usually ordinary and sometimes hostile.
    pub fn value(&mut self, typical: f64) -> f64 {
        if self.below(10) != 0 {
            return typical * (2.0 * self.unit() - 1.0);
        }
        match self.below(10) {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => -f64::INFINITY,
            3 => 1e300,
            4 => 1e154,
            5 => 1e-300,
            6 => 0.0,
            7 => 1e10,
            8 => -1e8,
            _ => f64::MIN_POSITIVE,
        }
    }
}

/// What happened to one case.
#[derive(Debug, Default, Clone, Copy)]
pub struct Tally {
    pub cases: usize,
    pub ok: usize,
    pub errors: usize,
    pub panics: usize,
    pub runaways: usize,
    pub wrong_ok: usize,
}

/// Largest time a case may take: 5 s, plus 0.25 ms per unit of step work for the fine grids
/// (a solve is bounded by its iteration limit times its line-search trials, each linear in
/// `N`; 30 iterations of midpoint multiple shooting at N = 20 000 take about 5 s here).
fn runaway(work: usize) -> Duration {
    Duration::from_secs(5) + Duration::from_micros(250 * work as u64)
}

/// The work of one step of `scheme` relative to the midpoint rule: its quadrature nodes (one
/// Lagrangian jet each) times its unknowns per step (the stage systems grow with them).
fn step_work(scheme: Scheme) -> usize {
    scheme.nodes().len() * (1 + scheme.interior_points())
}

/// The attainable accuracy of a residual row whose terms are of size `scale` on a grid of
/// step `h`: the tolerance plus a generous multiple of `ε·scale/h`.
fn bound(scale: f64, h: f64) -> f64 {
    1e-9 + 1e5 * f64::EPSILON * scale / h.min(1.0)
}

/// The largest violation of its own discrete equations by a solution, as a multiple of
/// [`bound`] (≤ 1 is satisfied).
fn violation<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    sol: &Solution<D, M>,
) -> f64 {
    let disc = problem.discretisation();
    let h = problem.step();
    let y = &sol.states;
    let n = problem.steps();
    let verbose = std::env::var_os("HOSTILE_VERBOSE").is_some();
    if y.len() != n + 1 || !y.iter().all(State::is_finite) || !sol.cost().is_finite() {
        if verbose {
            eprintln!(
                "not a solution of N = {n}: {} nodes, cost {}",
                y.len(),
                sol.cost()
            );
        }
        return f64::INFINITY;
    }
    let scale = 1.0
        + y.iter().fold(0.0_f64, |m, s| m.max(s.amax()))
        + sol.momenta.iter().fold(0.0_f64, |m, p| m.max(p.amax()));
    let b = bound(scale, h);
    let mut worst = 0.0_f64;
    let mut check = |r: f64| {
        worst = worst.max(if r.is_finite() {
            r.abs() / b
        } else {
            f64::INFINITY
        })
    };
    let init = problem.initial_state();
    // Re-evaluate every step at the solution's own interior stages (higher-order schemes).
    let mut slots = Vec::with_capacity(n);
    for k in 0..n {
        let mut stages = sol.stage_values().get(k).copied().unwrap_or_default();
        match disc
            .at_step(k)
            .slot_derivatives_from(&y[k], &y[k + 1], &mut stages)
        {
            Ok(d) => slots.push(d),
            Err(e) => {
                if verbose {
                    eprintln!("step {k} cannot be evaluated at the solution: {e}");
                }
                return f64::INFINITY;
            }
        }
    }
    let p0 = -slots[0].0;
    for i in 0..D {
        check(y[0].q[i] - init.q0[i]);
        check(p0.lam[i] + init.v0[i]);
    }
    for k in 1..n {
        let r = slots[k - 1].1 + slots[k].0;
        r.q.iter().chain(r.lam.iter()).for_each(|v| check(*v));
    }
    let pn = slots[n - 1].1;
    final_violation(problem, (&y[n], &pn, &sol.multipliers), &mut |r, terms| {
        let b = bound(scale + terms, h);
        worst = worst.max(if r.is_finite() {
            r.abs() / b
        } else {
            f64::INFINITY
        });
    });
    worst
}

/// The per-component final conditions at `(y_N, p_N)` (the harness uses no manifold).
fn final_violation<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    (y, p, nu): (&State<D>, &State<D>, &[f64]),
    check: &mut impl FnMut(f64, f64),
) {
    let v = -p.lam;
    let phi = problem.model().terminal_jet(&y.q, &v);
    let Some((qc, vc)) = problem.final_state().conditions() else {
        // On the terminal manifold: ψ = 0 and the transversality rows with ν.
        let k = S::TERMINAL_CONSTRAINTS;
        if nu.len() != k {
            return check(f64::INFINITY, 0.0);
        }
        let (mut psi, mut grad) = (vec![0.0; k], vec![[Vector::zeros(); 2]; k]);
        problem
            .model()
            .terminal_constraint_jet(&y.q, &v, nu, &mut psi, &mut grad);
        for value in &psi {
            check(*value, y.q.amax() + v.amax());
        }
        for i in 0..D {
            let tq: f64 = (0..k).map(|j| grad[j][0][i] * nu[j]).sum();
            let tv: f64 = (0..k).map(|j| grad[j][1][i] * nu[j]).sum();
            check(p.q[i] + phi.grad[0][i] + tq, p.q[i].abs() + tq.abs());
            check(y.lam[i] + phi.grad[1][i] + tv, y.lam[i].abs() + tv.abs());
        }
        return;
    };
    // The size of the terms of a transversality row: the gradient of φ and what one ulp of
    // the end point does to it.
    let hess = phi
        .hess
        .iter()
        .flatten()
        .fold(0.0_f64, |m, b| m.max(b.amax()));
    let terms = |g: f64| g.abs() + hess * (y.q.amax() + v.amax());
    for i in 0..D {
        match qc[i].value() {
            Some(t) => check(y.q[i] - t, t.abs()),
            None => check(p.q[i] + phi.grad[0][i], terms(phi.grad[0][i])),
        }
        match vc[i].value() {
            Some(t) => check(v[i] - t, t.abs()),
            None => check(y.lam[i] + phi.grad[1][i], terms(phi.grad[1][i])),
        }
    }
}

fn final_conditions<const D: usize>(rng: &mut Rng, typical: f64) -> Final<D> {
    let mut fin = match rng.below(3) {
        0 => Final::free(),
        _ => Final::fixed(
            core::array::from_fn(|_| rng.value(typical)),
            core::array::from_fn(|_| rng.value(typical)),
        ),
    };
    for _ in 0..rng.below(3) {
        let i = rng.below(D + 1); // sometimes out of range
        fin = if rng.below(2) == 0 {
            fin.free_q(i)
        } else {
            fin.free_v(i)
        };
    }
    fin
}

fn grid(rng: &mut Rng, long: bool) -> usize {
    let choices: &[usize] = if long {
        &[0, 1, 2, 3, 5, 10, 40, 200, 1000, 20_000]
    } else {
        &[0, 1, 2, 3, 5, 10, 40, 200]
    };
    choices[rng.below(choices.len())]
}

fn horizon(rng: &mut Rng) -> f64 {
    [
        -1.0,
        0.0,
        1e-6,
        0.5,
        1.0,
        1.0,
        3.0,
        3.0,
        50.0,
        f64::NAN,
        f64::INFINITY,
        1e-300,
    ][rng.below(12)]
}

/// Node times for a grid of `n` steps over `horizon`, for one case in eight: graded, or one
/// of the malformed kinds (each must be an invalid problem).
fn node_times(rng: &mut Rng, horizon: f64, n: usize) -> Option<Vec<f64>> {
    if rng.below(8) != 0 {
        return None;
    }
    let graded = |k: usize| {
        let s = k as f64 / n.max(1) as f64;
        horizon * s * s * (3.0 - 2.0 * s)
    };
    let mut nodes: Vec<f64> = (0..=n).map(graded).collect();
    match rng.below(6) {
        0 if n >= 2 => nodes.swap(1, 2),
        1 if n >= 2 => nodes[1] = nodes[2],
        2 => nodes[n / 2] = f64::NAN,
        3 => nodes.push(2.0 * horizon),
        4 => {
            nodes.pop();
        }
        _ => {}
    }
    Some(nodes)
}

/// One random case on model `S`; returns whether an `Ok` satisfied its equations (`None`
/// for an error).
fn solve_case<S: System<D, M>, const D: usize, const M: usize>(
    rng: &mut Rng,
    model: &S,
    long: bool,
) -> Option<bool> {
    let fin = if S::TERMINAL_CONSTRAINTS > 0 && rng.below(4) != 0 {
        Final::manifold()
    } else {
        final_conditions(rng, 2.0)
    };
    let first_horizon = horizon(rng);
    let fixed = Problem::new(model, first_horizon, grid(rng, long))
        .scheme(Scheme::ALL[rng.below(Scheme::ALL.len())])
        .initial(
            core::array::from_fn(|_| 1.0 + rng.value(0.2)),
            core::array::from_fn(|_| rng.value(1.0)),
        )
        .final_conditions(fin);
    // The admissible controls (none, a box, a ball, a barrier box) and a free final time, with
    // hostile values among them (NaN, reversed or empty intervals, non-positive radii and
    // weights, bounds of T that exclude the horizon).
    let fixed = match rng.below(8) {
        0 => fixed.control_bounds(
            core::array::from_fn(|_| -rng.value(1.0).abs()),
            core::array::from_fn(|_| rng.value(1.0)),
        ),
        1 => fixed.control_norm_bound(rng.value(1.0)),
        2 => fixed.controls(ocp::Controls::BarrierBox {
            lower: [-1.0; M],
            upper: core::array::from_fn(|_| rng.value(1.0)),
            weight: rng.value(0.1),
        }),
        _ => fixed,
    };
    let problem = match rng.below(6) {
        0 => fixed.free_final_time(rng.value(1.0)),
        1 => fixed
            .free_final_time(1.0)
            .final_time_bounds(rng.value(1.0).abs(), rng.value(10.0)),
        _ => fixed,
    };
    let n = problem.steps();
    let work = n * step_work(problem.discretisation().scheme());
    STEPS.with(|s| s.set(work));
    // A path guess that leaves the domain for some draws (a pole, NaN, huge values).
    let (wild, scale) = (rng.below(3), 10f64.powi(rng.below(8) as i32 - 2));
    let path = move |t: f64| -> [f64; D] {
        let x = match wild {
            0 => 1.0 + scale * t,
            1 => 1.0 / (t - 0.5 * scale),
            _ => (scale * t).sqrt() - (t - 1.0).sqrt(),
        };
        core::array::from_fn(|i| x + i as f64)
    };
    let guess_kind = rng.below(8);
    let guess = match guess_kind {
        0 | 1 => Guess::States(vec![
            State::zeros();
            (n + 1).saturating_sub(rng.below(2) * rng.below(2))
        ]),
        2 => Guess::InverseDynamics,
        3 => Guess::path(&path),
        _ => Guess::Interpolate,
    };
    let inertia_control = rng.below(4) == 0;
    // Given node times (graded, or hostile: unsorted, repeated, NaN, not ending at T, of the
    // wrong length), nodes moved to the switches, error bars: drawn from a generator of their
    // own (seeded by this case's draws), so that the cases above stay those of earlier
    // versions of the harness.
    let extra =
        &mut Rng::new(first_horizon.to_bits() ^ (n as u64).rotate_left(32) ^ scale.to_bits());
    let nodes = node_times(extra, problem.horizon(), n);
    let problem = match &nodes {
        Some(nodes) => problem.node_times(nodes),
        None => problem,
    };
    let (at_switches, error_bars) = (extra.below(6) == 0, extra.below(6) == 0);
    let mut solve = problem
        .solver()
        .initial_guess(guess)
        .max_iterations(30)
        .inertia_control(inertia_control)
        .nodes_at_switches(at_switches)
        .error_estimate(error_bars);
    let driver = rng.below(3);
    let start = Instant::now();
    let outcome = match driver {
        0 => solve.solve(),
        1 => solve.solve_single_shooting(),
        _ => solve.solve_multiple_shooting(1 + rng.below(6)),
    };
    if start.elapsed() > runaway(work) {
        eprintln!(
            "slow: driver {driver}, N = {n}, {}, T = {}, {:?} {:?} {}, {:.1} s, {:?}",
            problem.discretisation().scheme(),
            problem.horizon(),
            problem.initial_state(),
            problem.final_state(),
            S::NAME,
            start.elapsed().as_secs_f64(),
            outcome
                .as_ref()
                .map(|s| (s.iterations(), s.termination()))
                .map_err(|e| e.to_string())
        );
    }
    outcome.ok().map(|sol| {
        // A free final time is checked on the fixed horizon it found.
        let at = |t: f64| {
            let p = Problem::new(model, t, n)
                .scheme(problem.discretisation().scheme())
                .initial(
                    problem.initial_state().q0.into(),
                    problem.initial_state().v0.into(),
                )
                .final_conditions(*problem.final_state());
            p.controls(problem.admissible_controls())
        };
        let solved = if problem.free_time().is_some() {
            at(sol.horizon)
        } else {
            problem
        };
        // On the grid the solution was solved on (nodes at the switches move them).
        let m = solved.steps();
        let moved = sol.times.len() == m + 1 && (0..=m).any(|k| solved.node_time(k) != sol.times[k]);
        let solved = if moved {
            solved.node_times(&sol.times)
        } else {
            solved
        };
        let error_ok = sol.error.is_none_or(|e| {
            e.cost.is_finite() && e.cost >= 0.0 && e.final_state >= 0.0 && e.control >= 0.0
        });
        let v = if error_ok { violation(&solved, &sol) } else { f64::INFINITY };
        if v > 1.0 && std::env::var_os("HOSTILE_VERBOSE").is_some() {
            eprintln!(
                "violation {v:e}: driver {driver}, guess {guess_kind} (wild {wild}, scale {scale}), inertia control {inertia_control}, node times {}, at switches {at_switches}, error bars {error_bars}, {}, {:?}, {:?}, T = {} (from {first_horizon}), N = {n}, {:?} {:?}, J = {}, {:?}",
                nodes.is_some(),
                problem.discretisation().scheme(),
                problem.admissible_controls(),
                problem.free_time(),
                sol.horizon,
                problem.initial_state(),
                problem.final_state(),
                sol.cost(),
                sol.termination
            );
        }
        v <= 1.0
    })
}

/// One step of the discrete flow from a random point.
fn flow_case<S: System<D, M>, const D: usize, const M: usize>(
    rng: &mut Rng,
    model: &S,
) -> Option<bool> {
    let h = [1e-300, 1e-8, 1e-3, 0.1, 1.0, -0.1, 0.0, f64::NAN][rng.below(8)];
    let flow = Flow::new(model, Scheme::ALL[rng.below(Scheme::ALL.len())], h);
    let y = State::new(
        Vector::from_fn(|_, _| rng.value(2.0)),
        Vector::from_fn(|_, _| rng.value(2.0)),
    );
    let p = State::new(
        Vector::from_fn(|_, _| rng.value(2.0)),
        Vector::from_fn(|_, _| rng.value(2.0)),
    );
    let step = flow.step(0, &y, &p).ok()?;
    let disc = Discretisation::new(model, flow.discretisation().scheme(), h);
    // At the step's own interior stages (a long step of a higher-order scheme may have more
    // than one stationary point of its stage equations).
    let mut stages = step.stages;
    let Ok((d1, d2)) = disc.slot_derivatives_from(&y, &step.y, &mut stages) else {
        return Some(false);
    };
    let g = p + d1;
    let scale = 1.0 + y.amax().max(step.y.amax()) + p.amax();
    // p_{k+1} = D2 L_d(y_k, y_{k+1}): the step's value and a first-order re-evaluation differ by
    // rounding only, which the model's terms (e.g. 1/r³ near r = 0) can amplify.
    let consistent = (d2 - step.p).amax() <= 1e-6 * (1.0 + d2.amax());
    let ok = g.amax() <= bound(scale, h) && consistent && step.y.is_finite();
    if !ok && std::env::var_os("HOSTILE_VERBOSE").is_some() {
        eprintln!(
            "flow h = {h:e}: |g| = {:e}, |Δp| = {:e}, bound {:e}, y = {y:?}, p = {p:?}, y1 = {:?}",
            g.amax(),
            (d2 - step.p).amax(),
            bound(scale, h),
            step.y
        );
    }
    Some(ok)
}

/// A continuation along a random path with random step control.
fn continuation_case(rng: &mut Rng) -> Option<bool> {
    let model = DoubleIntegrator {
        weight: 0.0,
        q_target: [0.0],
        v_target: [0.0],
    };
    let to = [1.0, 2.0, f64::NAN, f64::INFINITY, 1e300, 1.0 + 1e-15][rng.below(6)];
    let options = ContinuationOptions {
        initial_step: [0.0, 0.25, -0.5, 1e-300, f64::NAN][rng.below(5)],
        min_step: [0.0, -1.0, 1e-4, 0.5, f64::NAN][rng.below(5)],
        max_step: [0.0, 0.1, f64::INFINITY][rng.below(3)],
        growth: [0.5, 1.0, 1.5, f64::INFINITY][rng.below(4)],
        shrink: [0.5, 1.0, 2.0, 0.0][rng.below(4)],
        max_stages: [0, 10, 10_000][rng.below(3)],
    };
    let fails_above = 1.0 + rng.unit();
    let sol = continuation(
        1.0,
        to,
        options,
        |target, previous: Option<&Solution<1, 1>>| {
            let problem = Problem::new(&model, 1.0, 10)
                .initial([0.0], [0.0])
                .final_conditions(Final::fixed([target], [0.0]));
            if target > fails_above {
                // A solver that fails on part of the path.
                return Problem::new(&model, -1.0, 10).solve();
            }
            match previous {
                Some(p) => problem.solver().initial_guess(Guess::Solution(p)).solve(),
                None => problem.solve(),
            }
        },
        |_| {},
    )
    .ok()?;
    Some(sol.q(10)[0].is_finite() && (sol.q(10)[0] - to).abs() <= 1e-9)
}

/// The same rest-to-rest problem `q̈ = u`, 0 → x over T, in units from micro to mega and a
/// random scheme and grid: an `Ok` must meet its ends relative to the displacement, whatever
/// its size (an absolute test once passed at the guess with J = 0 and every control 0).
fn units_case(rng: &mut Rng) -> Option<bool> {
    let model = DoubleIntegrator::<1> {
        weight: 0.0,
        q_target: [0.0],
        v_target: [0.0],
    };
    let horizon = [1e-6, 1e-3, 1.0, 1e3, 1e6, 1e10][rng.below(6)];
    let x = [1e-12, 1e-6, 1.0, 1e6, 1e12, -1e3][rng.below(6)];
    let steps = [2, 3, 10, 40][rng.below(4)];
    STEPS.with(|s| s.set(steps));
    let scheme = Scheme::ALL[rng.below(Scheme::ALL.len())];
    let sol = Problem::new(&model, horizon, steps)
        .scheme(scheme)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([x], [0.0]))
        .solve()
        .ok()?;
    let n = sol.steps();
    let ends =
        (sol.q(n)[0] - x).abs() <= 1e-9 * x.abs() && sol.v(n)[0].abs() * horizon <= 1e-9 * x.abs();
    // The exact discrete optimum moves the point: J·T³/x² is 6 to the scheme's accuracy.
    let scaled = sol.cost() * horizon.powi(3) / (x * x);
    Some(ends && (scaled / 6.0 - 1.0).abs() < 0.5)
}

/// Simulations with hostile horizons, step counts, starts and controls: an error, or an end
/// state that is finite.
fn simulation_case(rng: &mut Rng, polar: &OrbitPolar) -> Option<bool> {
    let steps = [0, 1, 10, 1000, ocp::MAX_SIMULATION_STEPS + 1, usize::MAX][rng.below(6)];
    let horizon = horizon(rng);
    let start = (
        Vector::from([1.0 + rng.value(0.5), rng.value(1.0)]),
        Vector::from([rng.value(1.0), 1.0 + rng.value(0.5)]),
    );
    let u = rng.value(0.1);
    let midpoint = rng.below(2) == 0;
    let control = |_: f64| [u].into();
    let out = if midpoint {
        ocp::simulate_midpoint(polar, start, horizon, steps, control, |_, _, _, _| {})
    } else {
        ocp::simulate(polar, start, horizon, steps, control, |_, _, _, _| {})
    };
    let (q, v) = out.ok()?;
    Some(q.iter().chain(v.iter()).all(|x| x.is_finite()))
}

/// Bounded controls and free final times with hostile bounds, weights and time bounds: a
/// typed error, or an `Ok` whose controls are admissible and whose ends are met.
fn bounded_case(rng: &mut Rng) -> Option<bool> {
    let model = DoubleIntegrator::<1> {
        weight: 0.0,
        q_target: [0.0],
        v_target: [0.0],
    };
    let upper = [1.0, 10.0, 0.1, 0.0, -1.0, f64::NAN, f64::INFINITY][rng.below(7)];
    let lower = [-1.0, -upper, 0.5, f64::NAN][rng.below(4)];
    let steps = [2, 10, 40][rng.below(3)];
    STEPS.with(|s| s.set(steps));
    let scheme = [Scheme::Midpoint, Scheme::Gauss2, Scheme::Lobatto3][rng.below(3)];
    let mut problem = Problem::new(&model, [0.5, 1.0, 3.0, -1.0][rng.below(4)], steps)
        .scheme(scheme)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([1.0], [0.0]))
        .control_bounds([lower], [upper]);
    let free = rng.below(2) == 0;
    if free {
        problem = problem.free_final_time([1.0, 0.1, 0.0, -1.0, f64::NAN][rng.below(5)]);
        if rng.below(2) == 0 {
            let (a, b) = (
                [0.1, 0.0, -1.0, 2.0][rng.below(4)],
                [5.0, 1.0, f64::NAN][rng.below(3)],
            );
            problem = problem.final_time_bounds(a, b);
        }
    }
    let sol = problem.solve().ok()?;
    let n = sol.steps();
    let tol = 1e-9;
    let ends = (sol.q(n)[0] - 1.0).abs() <= tol && sol.v(n)[0].abs() <= tol;
    let admissible = sol
        .controls
        .iter()
        .all(|u| u[0] >= lower - tol && u[0] <= upper + tol);
    Some(ends && admissible && sol.cost().is_finite() && sol.horizon > 0.0)
}

std::thread_local! {
    /// The grid of the case being run (for its time limit).
    static STEPS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Runs `cases` seeded cases; `long` adds fine grids.
pub fn run(seed: u64, cases: usize, long: bool) -> Tally {
    let mut rng = Rng::new(seed);
    let mut tally = Tally::default();
    let polar = OrbitPolar { mu: 1.0 };
    for _ in 0..cases {
        let kind = rng.below(13);
        let cartesian = OrbitCartesian {
            mu: 1.0,
            r_target: [1.5, 2.0, 0.0, f64::NAN, 1e300][rng.below(5)],
        };
        let weight = [0.0, 1.0, 1.0, 0.0, 1e300, f64::NAN][rng.below(6)];
        let di1 = DoubleIntegrator {
            weight,
            q_target: [rng.value(1.0)],
            v_target: [rng.value(1.0)],
        };
        let di2 = DoubleIntegrator {
            weight,
            q_target: [rng.value(1.0), 1e10],
            v_target: [rng.value(1.0), 0.0],
        };
        let start = Instant::now();
        STEPS.with(|s| s.set(0));
        let outcome = catch_unwind(AssertUnwindSafe(|| match kind {
            0 | 1 => solve_case(&mut rng, &di1, long),
            2 => solve_case(&mut rng, &di2, long),
            3 | 4 => solve_case(&mut rng, &polar, long),
            5 => flow_case(&mut rng, &polar),
            6 => flow_case(&mut rng, &di2),
            7 => solve_case(&mut rng, &cartesian, long),
            8 => solve_case(&mut rng, &Tracking, long),
            9 => continuation_case(&mut rng),
            10 => units_case(&mut rng),
            11 => simulation_case(&mut rng, &polar),
            _ => bounded_case(&mut rng),
        }));
        tally.cases += 1;
        if start.elapsed() > runaway(STEPS.with(|s| s.get())) {
            eprintln!(
                "runaway: case kind {kind}, {:.1} s",
                start.elapsed().as_secs_f64()
            );
            tally.runaways += 1;
        }
        match outcome {
            Err(payload) => {
                if std::env::var_os("HOSTILE_VERBOSE").is_some() {
                    let message = payload
                        .downcast_ref::<String>()
                        .map(String::as_str)
                        .or_else(|| payload.downcast_ref::<&str>().copied())
                        .unwrap_or("?");
                    eprintln!("panic: case {} kind {kind}: {message}", tally.cases - 1);
                }
                tally.panics += 1
            }
            Ok(None) => tally.errors += 1,
            Ok(Some(true)) => tally.ok += 1,
            Ok(Some(false)) => {
                if std::env::var_os("HOSTILE_VERBOSE").is_some() {
                    eprintln!("wrong Ok: case kind {kind}");
                }
                tally.wrong_ok += 1
            }
        }
    }
    tally
}
