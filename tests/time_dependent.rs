//! Non-autonomous models: a drift, anchor or metric that takes the time `t` first. The
//! discrete Lagrangian of step k integrates `L(t, y, ẏ)` at the absolute times `t_k + c_i h`
//! of its quadrature nodes; checked against an autonomous twin (bit for bit), a linear-
//! quadratic problem with an independently computed optimum, discrete Noether, the balance
//! `dH̃/dt = −∂L/∂t`, the solvers against each other and the plant under RK4.

use ocp::prelude::*;
use ocp::{Flow, Solution};

// ----------------------------------------------------------------------------------------
// Models.

/// `q̈ = a(t) + c(t) u`, cost `∫ ½ g(t) u²`: forcing `a = A sin(ωt)`, actuator gain
/// `c = 1 + ε sin(νt)`, metric `g = 1 + γt` (so `b = w(t) = c²/g`).
struct ForcedLine {
    amplitude: f64,
    omega: f64,
    epsilon: f64,
    nu: f64,
    gamma: f64,
}

#[ocp_system]
impl ForcedLine {
    fn drift<S: Scalar>(&self, t: S, _q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [self.amplitude * (self.omega * t).sin()]
    }
    fn anchor<S: Scalar>(&self, t: S, _q: [S; 1]) -> [[S; 1]; 1] {
        [[1.0 + self.epsilon * (self.nu * t).sin()]]
    }
    fn metric<S: Scalar>(&self, t: S, _q: [S; 1]) -> [[S; 1]; 1] {
        [[1.0 + self.gamma * t]]
    }
}

impl ForcedLine {
    fn a(&self, t: f64) -> f64 {
        self.amplitude * (self.omega * t).sin()
    }
    fn a_dot(&self, t: f64) -> f64 {
        self.amplitude * self.omega * (self.omega * t).cos()
    }
    fn w(&self, t: f64) -> f64 {
        let c = 1.0 + self.epsilon * (self.nu * t).sin();
        c * c / (1.0 + self.gamma * t)
    }
    fn w_dot(&self, t: f64) -> f64 {
        let c = 1.0 + self.epsilon * (self.nu * t).sin();
        let c_dot = self.epsilon * self.nu * (self.nu * t).cos();
        let g = 1.0 + self.gamma * t;
        2.0 * c * c_dot / g - c * c * self.gamma / (g * g)
    }
}

/// A cart (x) with a pendulum-like second coordinate (θ), a periodic push on the cart and on
/// θ, velocity damping, a time-varying actuator and metric. Nothing depends on x: the
/// translation in x is a symmetry at every time.
struct Swing;

#[ocp_system]
impl Swing {
    fn drift<S: Scalar>(&self, t: S, q: [S; 2], v: [S; 2]) -> [S; 2] {
        [
            0.8 * (2.0 * t).cos() - 0.2 * v[0] * v[1],
            -q[1].sin() - 0.1 * v[1] + 0.3 * (3.0 * t).sin(),
        ]
    }
    fn anchor<S: Scalar>(&self, t: S, q: [S; 2]) -> [[S; 2]; 2] {
        [
            [S::one(), S::zero()],
            [0.3 * q[1].cos(), 1.0 + 0.3 * t.sin()],
        ]
    }
    fn metric<S: Scalar>(&self, t: S, q: [S; 2]) -> [[S; 2]; 2] {
        let s = q[1].sin();
        [[1.0 + 0.25 * t, S::zero()], [S::zero(), 1.0 + 0.5 * s * s]]
    }
    #[symmetry]
    fn translation<S: Scalar>(&self, _q: [S; 2]) -> [S; 2] {
        [S::one(), S::zero()]
    }
}

/// An autonomous nonlinear model and its twin written with a time argument it never reads.
struct Autonomous;
struct Twin;

#[ocp_system]
impl Autonomous {
    fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        [-q[0].sin() - 0.2 * v[0] * v[1], q[0] * q[1] - 0.1 * v[1]]
    }
    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 2]; 2] {
        [[S::one(), S::zero()], [0.5 * q[0].cos(), S::one()]]
    }
    fn metric<S: Scalar>(&self, q: [S; 2]) -> [[S; 2]; 2] {
        [
            [1.0 + 0.5 * q[1] * q[1], 0.2 * q[0]],
            [0.2 * q[0], 2.0 + S::zero()],
        ]
    }
}

#[ocp_system]
impl Twin {
    fn drift<S: Scalar>(&self, _t: S, q: [S; 2], v: [S; 2]) -> [S; 2] {
        [-q[0].sin() - 0.2 * v[0] * v[1], q[0] * q[1] - 0.1 * v[1]]
    }
    fn anchor<S: Scalar>(&self, _t: S, q: [S; 2]) -> [[S; 2]; 2] {
        [[S::one(), S::zero()], [0.5 * q[0].cos(), S::one()]]
    }
    fn metric<S: Scalar>(&self, _t: S, q: [S; 2]) -> [[S; 2]; 2] {
        [
            [1.0 + 0.5 * q[1] * q[1], 0.2 * q[0]],
            [0.2 * q[0], 2.0 + S::zero()],
        ]
    }
}

// ----------------------------------------------------------------------------------------
// An independent reference for `ForcedLine`.

/// `∫_0^T f` by composite 5-point Gauss–Legendre on 400 panels (exact to round-off for the
/// smooth integrands here).
fn integrate(f: impl Fn(f64) -> f64, horizon: f64) -> f64 {
    const X: [f64; 5] = [
        -0.906_179_845_938_664,
        -0.538_469_310_105_683_1,
        0.0,
        0.538_469_310_105_683_1,
        0.906_179_845_938_664,
    ];
    const W: [f64; 5] = [
        0.236_926_885_056_189_1,
        0.478_628_670_499_366_5,
        0.568_888_888_888_888_9,
        0.478_628_670_499_366_5,
        0.236_926_885_056_189_1,
    ];
    let panels = 400;
    let h = horizon / panels as f64;
    let mut sum = 0.0;
    for p in 0..panels {
        let mid = (p as f64 + 0.5) * h;
        for (x, w) in X.iter().zip(W) {
            sum += 0.5 * h * w * f(mid + 0.5 * h * x);
        }
    }
    sum
}

/// The exact optimum of `ForcedLine` from rest to `(q_T, v_T)` at `T`. Pontryagin: λ̈ = 0
/// (f and b do not depend on q, q̇), so `λ = α + βt`, `q̈ = a + wλ`, and `(α, β)` solve the
/// two linear end conditions `q(T) = ∫(T − s)(a + wλ) ds`, `q̇(T) = ∫(a + wλ) ds`. Returns
/// `(α, β, J = ∫ ½ wλ²)`.
fn forced_line_optimum(model: &ForcedLine, horizon: f64, (q_t, v_t): (f64, f64)) -> [f64; 3] {
    let t = horizon;
    let moment = |j: i32, lever: bool| {
        integrate(
            |s| if lever { t - s } else { 1.0 } * model.w(s) * s.powi(j),
            t,
        )
    };
    let (q_a, v_a) = (
        integrate(|s| (t - s) * model.a(s), t),
        integrate(|s| model.a(s), t),
    );
    // [[m00, m01], [n0, n1]] (α, β) = (q_T − q_a, v_T − v_a).
    let (m0, m1, n0, n1) = (
        moment(0, true),
        moment(1, true),
        moment(0, false),
        moment(1, false),
    );
    let (r0, r1) = (q_t - q_a, v_t - v_a);
    let det = m0 * n1 - m1 * n0;
    let alpha = (r0 * n1 - m1 * r1) / det;
    let beta = (m0 * r1 - n0 * r0) / det;
    let cost = integrate(|s| 0.5 * model.w(s) * (alpha + beta * s).powi(2), t);
    [alpha, beta, cost]
}

fn forced_line() -> ForcedLine {
    ForcedLine {
        amplitude: 1.5,
        omega: 3.0,
        epsilon: 0.4,
        nu: 2.0,
        gamma: 0.5,
    }
}

const LINE_T: f64 = 2.0;
const LINE_END: (f64, f64) = (1.0, -0.5);

fn solve_line(model: &ForcedLine, scheme: Scheme, n: usize) -> Solution<1, 1> {
    Problem::new(model, LINE_T, n)
        .scheme(scheme)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([LINE_END.0], [LINE_END.1]))
        .solve()
        .unwrap()
}

fn orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

fn swing_problem(model: &Swing, scheme: Scheme, n: usize) -> Problem<'_, Swing, 2, 2> {
    Problem::new(model, 2.0, n)
        .scheme(scheme)
        .initial([0.0, 0.3], [0.0, 0.0])
        .final_conditions(Final::fixed([1.0, 0.0], [0.0, 0.0]))
}

// ----------------------------------------------------------------------------------------
// (a) A time argument that is never read changes nothing.

#[test]
fn an_unread_time_argument_gives_the_autonomous_numbers_bit_for_bit() {
    const { assert!(!<Autonomous as System<2, 2>>::TIME_DEPENDENT) };
    const { assert!(<Twin as System<2, 2>>::TIME_DEPENDENT) };
    for scheme in [Scheme::Midpoint, Scheme::Gauss2, Scheme::Lobatto3] {
        let fin = Final::fixed([0.5, 0.2], [0.0, 0.0]);
        let a = Problem::new(&Autonomous, 1.5, 20)
            .scheme(scheme)
            .initial([0.0, 0.0], [0.1, 0.0])
            .final_conditions(fin)
            .solve()
            .unwrap();
        let b = Problem::new(&Twin, 1.5, 20)
            .scheme(scheme)
            .initial([0.0, 0.0], [0.1, 0.0])
            .final_conditions(fin)
            .solve()
            .unwrap();
        assert_eq!(a.iterations(), b.iterations(), "{scheme}");
        assert_eq!(a.cost().to_bits(), b.cost().to_bits(), "{scheme}");
        assert_eq!(a.states, b.states, "{scheme}");
        assert_eq!(a.momenta, b.momenta, "{scheme}");
        assert_eq!(a.controls, b.controls, "{scheme}");
        assert_eq!(a.hamiltonian, b.hamiltonian, "{scheme}");
        eprintln!("{scheme}: J = {} in both", a.cost());
    }
}

// ----------------------------------------------------------------------------------------
// (b) A non-autonomous linear-quadratic problem against its exact optimum.

#[test]
fn the_forced_line_converges_to_its_exact_cost_with_the_scheme_order() {
    let model = forced_line();
    let [alpha, beta, exact] = forced_line_optimum(&model, LINE_T, LINE_END);
    eprintln!("exact: λ = {alpha} + {beta} t, J* = {exact}");
    for (scheme, grids) in [
        (Scheme::Midpoint, [16, 32, 64]),
        (Scheme::Trapezoidal, [16, 32, 64]),
        (Scheme::Gauss2, [8, 16, 32]),
        (Scheme::Lobatto3, [8, 16, 32]),
        (Scheme::Gauss3, [4, 8, 16]),
    ] {
        let errors: Vec<f64> = (grids.iter())
            .map(|&n| (solve_line(&model, scheme, n).cost() - exact).abs())
            .collect();
        let p = orders(&errors);
        eprintln!("{scheme}: J errors {errors:?}, orders {p:.2?}");
        let expected = f64::from(scheme.order());
        assert!(
            p.iter().all(|&p| (p - expected).abs() < 0.3),
            "{scheme}: errors {errors:?}, orders {p:?}"
        );
    }
    // And the costate is the exact line, to the scheme's accuracy.
    let sol = solve_line(&model, Scheme::Gauss3, 32);
    let worst = (0..=32).fold(0.0_f64, |m, k| {
        let t = k as f64 * LINE_T / 32.0;
        m.max((sol.lam(k)[0] - (alpha + beta * t)).abs())
    });
    assert!(worst < 1e-8, "λ off the exact line by {worst:e}");
}

// ----------------------------------------------------------------------------------------
// (c) Noether for a symmetry that does not involve t.

#[test]
fn the_translation_momentum_is_conserved_under_time_dependent_forcing() {
    for scheme in [Scheme::Midpoint, Scheme::Gauss2, Scheme::Lobatto4] {
        let sol = swing_problem(&Swing, scheme, 40).solve().unwrap();
        let i = &sol.momentum_maps[0];
        let drift = sol.noether_drift(0).unwrap();
        let scale = i.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        eprintln!("{scheme}: I_0 = {:.6}, Noether drift {drift:.2e}", i[0]);
        assert!(scale > 0.1, "{scheme}: a trivial momentum {scale}");
        assert!(drift < 1e-12 * scale.max(1.0), "{scheme}: drift {drift:e}");
    }
}

// ----------------------------------------------------------------------------------------
// (d) The Hamiltonian: dH̃/dt = −∂L/∂t.

/// Along the exact optimum of `ForcedLine`, `∂L/∂t = −λ ȧ − ½ ẇ λ²`, so
/// `H̃(T) − H̃(0) = ∫ (λ ȧ + ½ ẇ λ²) dt`.
fn forced_line_hamiltonian_change(model: &ForcedLine, alpha: f64, beta: f64) -> f64 {
    integrate(
        |t| {
            let lam = alpha + beta * t;
            lam * model.a_dot(t) + 0.5 * model.w_dot(t) * lam * lam
        },
        LINE_T,
    )
}

#[test]
fn the_hamiltonian_changes_by_the_time_derivative_of_the_lagrangian() {
    let model = forced_line();
    let [alpha, beta, _] = forced_line_optimum(&model, LINE_T, LINE_END);
    let exact = forced_line_hamiltonian_change(&model, alpha, beta);
    eprintln!("exact H̃(T) − H̃(0) = {exact}");
    assert!(exact.abs() > 0.1, "a test that cannot tell: {exact}");
    for (scheme, grids) in [
        (Scheme::Midpoint, [16, 32, 64]),
        (Scheme::Gauss2, [8, 16, 32]),
    ] {
        let errors: Vec<f64> = (grids.iter())
            .map(|&n| {
                let h = &solve_line(&model, scheme, n).hamiltonian;
                (h[n] - h[0] - exact).abs()
            })
            .collect();
        let p = orders(&errors);
        eprintln!("{scheme}: H̃ balance errors {errors:?}, orders {p:.2?}");
        let expected = f64::from(scheme.order());
        assert!(
            p.iter().all(|&p| (p - expected).abs() < 0.3),
            "{scheme}: errors {errors:?}, orders {p:?}"
        );
    }
    // The autonomous twin (constant forcing, gain and metric) conserves H̃: it is a
    // quadratic invariant of this linear problem, kept to round-off by the Galerkin schemes.
    let frozen = ForcedLine {
        amplitude: 0.0,
        omega: 0.0,
        epsilon: 0.0,
        nu: 0.0,
        gamma: 0.0,
    };
    for scheme in [Scheme::Midpoint, Scheme::Gauss2] {
        let h = &solve_line(&frozen, scheme, 32).hamiltonian;
        let drift = h.iter().fold(0.0_f64, |m, x| m.max((x - h[0]).abs()));
        eprintln!("{scheme}, autonomous: H̃ drift {drift:.2e} (H̃ = {})", h[0]);
        assert!(drift < 1e-12, "{scheme}: {drift:e}");
    }
}

// ----------------------------------------------------------------------------------------
// (e) The solvers agree.

#[test]
fn full_discretisation_and_shooting_agree_on_a_time_dependent_problem() {
    for scheme in [Scheme::Midpoint, Scheme::Gauss2] {
        let problem = swing_problem(&Swing, scheme, 40);
        let full = problem.solve().unwrap();
        let single = problem.solver().solve_single_shooting().unwrap();
        let multiple = problem.solver().solve_multiple_shooting(4).unwrap();
        for other in [&single, &multiple] {
            let dj = (full.cost() - other.cost()).abs();
            let dy = (full.states.iter().zip(&other.states))
                .fold(0.0_f64, |m, (a, b)| m.max((*a - *b).amax()));
            eprintln!(
                "{scheme}: J = {}, ΔJ = {dj:.1e}, Δy = {dy:.1e}",
                full.cost()
            );
            assert!(dj < 1e-9 && dy < 1e-9, "{scheme}: ΔJ {dj:e}, Δy {dy:e}");
        }
    }
}

#[test]
fn a_flow_started_later_is_the_same_flow_at_a_later_step() {
    let h = 0.05;
    let y = State::new(Vector::from([0.1, 0.3]), Vector::from([0.2, -0.1]));
    let p = Swing
        .at_time(0.0)
        .momenta(&y, &State::new(Vector::from([0.4, 0.0]), Vector::zeros()));
    for scheme in [Scheme::Midpoint, Scheme::Gauss2] {
        let flow = Flow::new(&Swing, scheme, h);
        let later = flow.step(7, &y, &p).unwrap();
        let started = flow.starting_at(7.0 * h).step(0, &y, &p).unwrap();
        assert_eq!((later.y, later.p), (started.y, started.p), "{scheme}");
        // The time matters: the step from t = 0 is another one.
        let first = flow.step(0, &y, &p).unwrap();
        assert!((first.y - later.y).amax() > 1e-6, "{scheme}");
    }
}

// ----------------------------------------------------------------------------------------
// (f) The plant q̈ = f(t, q, q̇) + ρ(t, q) u(t) under the computed control.

#[test]
fn replayed_time_dependent_controls_miss_with_the_scheme_order() {
    for (scheme, grids) in [
        (Scheme::Midpoint, [32, 64, 128]),
        (Scheme::Gauss2, [8, 16, 32]),
    ] {
        let misses: Vec<f64> = (grids.iter())
            .map(|&n| {
                let sol = swing_problem(&Swing, scheme, n).solve().unwrap();
                let (dq, dv) = sol.replay(&Swing, 20_000).unwrap();
                dq.max(dv)
            })
            .collect();
        let p = orders(&misses);
        eprintln!("{scheme}: replay misses {misses:?}, orders {p:.2?}");
        let expected = f64::from(scheme.order());
        assert!(
            p.iter().all(|&p| (p - expected).abs() < 0.3),
            "{scheme}: misses {misses:?}, orders {p:?}"
        );
    }
}
