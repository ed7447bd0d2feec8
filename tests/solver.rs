//! End-to-end solves checked against closed forms, convergence orders, a second formulation
//! of the same problem, discrete Noether conservation and a continuous reference solution.

mod support;

use ocp::models::{CoupledPendulums, DoubleIntegrator, Kepler3, OrbitTransfer};
use ocp::prelude::*;
use ocp::{Condition, Problem as _Problem, SolveError};

/// Least-squares slope of `log e` against `log h`.
fn fitted_order(h: &[f64], e: &[f64]) -> f64 {
    let n = h.len() as f64;
    let (x, y): (Vec<f64>, Vec<f64>) = h.iter().zip(e).map(|(h, e)| (h.ln(), e.ln())).unzip();
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// The exact optimum of the double integrator `q̈ = u` (per component) from `(q0, v0)`:
/// the costate of the velocity is linear, `λ(t) = a + b t = u(t)`, and
/// `q(t) = q0 + v0 t + a t²/2 + b t³/6`. With the terminal cost
/// `½ w (q(T) − qT)² + ½ w (v(T) − vT)²` transversality gives `λ(T) = −w (v(T) − vT)` and
/// `λ̇(T) = w (q(T) − qT)`; with the final state fixed, `q(T) = qT`, `v(T) = vT`.
struct Exact {
    q0: f64,
    v0: f64,
    a: f64,
    b: f64,
}

impl Exact {
    fn new(t: f64, q0: f64, v0: f64, qt: f64, vt: f64, weight: Option<f64>) -> Self {
        // Linear equations in (a, b): rows A [a, b] = r.
        let (m, r) = match weight {
            Some(w) => (
                [
                    [1.0 + w * t, t + w * t * t / 2.0],
                    [-w * t * t / 2.0, 1.0 - w * t.powi(3) / 6.0],
                ],
                [-w * (v0 - vt), w * (q0 + v0 * t - qt)],
            ),
            None => (
                [[t * t / 2.0, t.powi(3) / 6.0], [t, t * t / 2.0]],
                [qt - q0 - v0 * t, vt - v0],
            ),
        };
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let a = (r[0] * m[1][1] - m[0][1] * r[1]) / det;
        let b = (m[0][0] * r[1] - r[0] * m[1][0]) / det;
        Self { q0, v0, a, b }
    }
    fn q(&self, t: f64) -> f64 {
        self.q0 + self.v0 * t + self.a * t * t / 2.0 + self.b * t.powi(3) / 6.0
    }
    fn v(&self, t: f64) -> f64 {
        self.v0 + self.a * t + self.b * t * t / 2.0
    }
    fn running_cost(&self, t: f64) -> f64 {
        0.5 * (self.a * self.a * t + self.a * self.b * t * t + self.b * self.b * t.powi(3) / 3.0)
    }
}

fn check_double_integrator<const D: usize>(model: &DoubleIntegrator<D>, free: bool)
where
    DoubleIntegrator<D>: System<D, D>,
{
    let t_end = 2.0;
    let q0: [f64; D] = core::array::from_fn(|i| 0.3 * i as f64 - 0.5);
    let v0: [f64; D] = core::array::from_fn(|i| 1.0 - 0.7 * i as f64);
    let exact: Vec<Exact> = (0..D)
        .map(|i| {
            let w = free.then_some(model.weight);
            Exact::new(t_end, q0[i], v0[i], model.q_target[i], model.v_target[i], w)
        })
        .collect();
    let j_exact: f64 = exact
        .iter()
        .map(|e| {
            let mut j = e.running_cost(t_end);
            if free {
                let i = exact.iter().position(|x| std::ptr::eq(x, e)).unwrap();
                j += 0.5
                    * model.weight
                    * ((e.q(t_end) - model.q_target[i]).powi(2)
                        + (e.v(t_end) - model.v_target[i]).powi(2));
            }
            j
        })
        .sum();
    let fin = if free {
        Final::free()
    } else {
        Final::fixed(model.q_target, model.v_target)
    };
    for scheme in [Scheme::Midpoint, Scheme::Trapezoidal] {
        let (mut hs, mut ej, mut eq) = (vec![], vec![], vec![]);
        for n in [10, 20, 40, 80, 160] {
            let sol = Problem::new(model, t_end, n)
                .scheme(scheme)
                .initial(q0, v0)
                .final_conditions(fin)
                .solve()
                .unwrap();
            let h = t_end / n as f64;
            let mut e: f64 = 0.0;
            for k in 0..=n {
                for i in 0..D {
                    e = e.max((sol.q(k)[i] - exact[i].q(k as f64 * h)).abs());
                }
            }
            hs.push(h);
            ej.push((sol.cost() - j_exact).abs());
            eq.push(e);
        }
        let (pj, pq) = (fitted_order(&hs, &ej), fitted_order(&hs, &eq));
        eprintln!(
            "double integrator D = {D}, free = {free}, {scheme:?}: order J {pj:.3}, q {pq:.3}"
        );
        assert!(
            (1.9..=2.1).contains(&pj),
            "D = {D}, free = {free}, {scheme:?}: order of J {pj} ({ej:?})"
        );
        assert!(
            (1.9..=2.1).contains(&pq),
            "D = {D}, free = {free}, {scheme:?}: order of q {pq} ({eq:?})"
        );
    }
}

#[test]
fn double_integrator_converges_with_order_two_to_the_closed_form() {
    let one = DoubleIntegrator::<1> {
        weight: 3.0,
        q_target: [1.0],
        v_target: [-0.5],
    };
    let two = DoubleIntegrator::<2> {
        weight: 2.0,
        q_target: [1.0, -1.0],
        v_target: [0.0, 0.5],
    };
    for free in [true, false] {
        check_double_integrator(&one, free);
        check_double_integrator(&two, free);
    }
}

#[test]
fn double_integrator_transversality_conditions_hold_in_the_limit() {
    // Mixed final conditions: q(T) fixed, q̇(T) free: λ(T) = −w (v(T) − vT).
    let model = DoubleIntegrator::<1> {
        weight: 2.0,
        q_target: [1.0],
        v_target: [0.5],
    };
    let sol = Problem::new(&model, 1.0, 200)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([1.0], [0.5]).free_v(0))
        .solve()
        .unwrap();
    let n = sol.steps();
    assert!((sol.q(n)[0] - 1.0).abs() < 1e-12);
    let lam_t = sol.lam(n)[0];
    assert!((lam_t + 2.0 * (sol.v(n)[0] - 0.5)).abs() < 1e-11, "{lam_t}");
    assert!(matches!(
        Final::<1>::free().free_q(0).conditions(),
        Some(([Condition::Free], _))
    ));
}

fn polar_and_cartesian(transfer: &OrbitTransfer, n: usize) -> (f64, f64) {
    let (pm, cm) = (transfer.polar_model(), transfer.cartesian_model());
    let p = transfer.polar_problem(&pm, n).solve().unwrap();
    let c = transfer.cartesian_problem(&cm, n).solve().unwrap();
    (p.cost(), c.cost())
}

#[test]
fn polar_and_cartesian_transfers_converge_to_the_same_cost() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let grids = [100, 200, 400, 800, 1600];
    let costs: Vec<(f64, f64)> = grids
        .iter()
        .map(|&n| polar_and_cartesian(&transfer, n))
        .collect();
    let diffs: Vec<f64> = costs.iter().map(|(p, c)| (p - c).abs()).collect();
    let hs: Vec<f64> = grids.iter().map(|&n| 1.0 / n as f64).collect();
    let order = fitted_order(&hs, &diffs);
    eprintln!("polar vs Cartesian: gaps {diffs:?}, order {order:.3}");
    assert!(
        (1.9..=2.1).contains(&order),
        "order of the polar–Cartesian gap {order}: {diffs:?}"
    );
    // Richardson extrapolation of the two finest grids (both schemes have even error
    // expansions): J ≈ (4 J_{2N} − J_N)/3.
    let rich = |a: f64, b: f64| (4.0 * b - a) / 3.0;
    let (p, c) = (rich(costs[3].0, costs[4].0), rich(costs[3].1, costs[4].1));
    eprintln!(
        "Richardson: polar {p:.14}, Cartesian {c:.14}, relative gap {:.2e}",
        ((p - c) / p).abs()
    );
    assert!(
        ((p - c) / p).abs() < 1e-8,
        "Richardson: polar {p}, Cartesian {c}"
    );
}

#[test]
fn discrete_noether_for_the_polar_transfer() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    for scheme in [Scheme::Midpoint, Scheme::Trapezoidal] {
        let sol = transfer
            .polar_problem(&model, 500)
            .scheme(scheme)
            .solve()
            .unwrap();
        let drift = sol.noether_drift(0).unwrap();
        eprintln!(
            "polar {scheme:?}: Noether drift {drift:.2e}, I_0 = {:.2e}",
            sol.momentum_maps[0][0]
        );
        assert!(drift <= 1e-10, "{scheme:?}: max |I_k − I_0| = {drift:e}");
        // φ(T) free: transversality λ_φ… gives I ≡ 0.
        assert!(
            sol.momentum_maps[0][0].abs() <= 1e-10,
            "I_0 = {:e}",
            sol.momentum_maps[0][0]
        );
        assert!(sol.residual() <= 1e-12);
    }
}

/// The simplified Newton steps (the last factorisation reused) leave the old Jacobian's error
/// in the residual, smooth along the grid, which the discrete momenta would add up; the
/// polishing keeps them conserved to round-off all the same.
#[test]
fn simplified_steps_keep_the_noether_momenta_at_round_off() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    for scheme in [Scheme::Midpoint, Scheme::Trapezoidal] {
        for n in [1000, 2000] {
            let sol = transfer
                .polar_problem(&model, n)
                .scheme(scheme)
                .solve()
                .unwrap();
            let drift = sol.noether_drift(0).unwrap();
            eprintln!(
                "{scheme:?} N = {n}: {} iterations, {} linearisations, drift {drift:.2e}",
                sol.iterations, sol.linearisations
            );
            assert!(sol.linearisations < sol.iterations, "no simplified steps");
            assert!(
                drift < 1e-12,
                "{scheme:?} N = {n}: max |I_k − I_0| = {drift:e}"
            );
        }
    }
}

#[test]
fn discrete_noether_for_the_three_rotations_of_so3() {
    let model = Kepler3 {
        weight: 5.0,
        q_target: [0.0, 1.2, 0.3],
        v_target: [-0.8, 0.0, 0.2],
    };
    let sol = Problem::new(&model, 2.0, 400)
        .initial([1.0, 0.0, 0.0], [0.0, 1.0, 0.1])
        .final_conditions(Final::free())
        .solve()
        .unwrap();
    for i in 0..3 {
        let drift = sol.noether_drift(i).unwrap();
        eprintln!(
            "SO(3) rotation {i}: I_0 = {:.4}, drift {drift:.2e}",
            sol.momentum_maps[i][0]
        );
        assert!(drift <= 1e-10, "rotation {i}: {drift:e}");
    }
    // The terminal cost breaks the symmetry, so the momenta are not zero: a real check.
    assert!(sol.momentum_maps.iter().any(|m| m[0].abs() > 1e-3));
}

/// Classical RK4 on the Euler–Lagrange equations `ÿ = F(y, ẏ)` of the new Lagrangian.
fn rk4<S: System<D, M>, const D: usize, const M: usize>(
    model: &S,
    y0: State<D>,
    yd0: State<D>,
    t_end: f64,
    steps: usize,
    every: usize,
) -> Vec<State<D>> {
    let h = t_end / steps as f64;
    let f = |y: &State<D>, yd: &State<D>| (*yd, model.euler_lagrange(y, yd).unwrap());
    let (mut y, mut yd) = (y0, yd0);
    let mut out = vec![y];
    for s in 1..=steps {
        let (k1y, k1v) = f(&y, &yd);
        let (k2y, k2v) = f(&(y + (0.5 * h) * k1y), &(yd + (0.5 * h) * k1v));
        let (k3y, k3v) = f(&(y + (0.5 * h) * k2y), &(yd + (0.5 * h) * k2v));
        let (k4y, k4v) = f(&(y + h * k3y), &(yd + h * k3v));
        y += (h / 6.0) * (k1y + 2.0 * k2y + 2.0 * k3y + k4y);
        yd += (h / 6.0) * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if s % every == 0 {
            out.push(y);
        }
    }
    out
}

/// The discrete trajectory against the continuous flow of the Euler–Lagrange equations from
/// the discrete initial data `(y_0, ẏ(y_0, p_0))`: an independent check of the boundary
/// conditions and the discrete Legendre maps. The gap must shrink with order 2.
fn check_against_continuous<S: System<D, M>, const D: usize, const M: usize>(
    name: &str,
    solve: impl Fn(usize) -> Solution<D, M>,
    model: &S,
) {
    let (mut hs, mut es) = (vec![], vec![]);
    for n in [40, 80, 160, 320] {
        let sol = solve(n);
        let yd0 = model.velocities(&sol.states[0], &sol.momenta[0]);
        let fine = 40;
        let reference = rk4(model, sol.states[0], yd0, sol.horizon, n * fine, fine);
        let e = sol
            .states
            .iter()
            .zip(&reference)
            .map(|(a, b)| (*a - *b).amax())
            .fold(0.0, f64::max);
        hs.push(sol.horizon / n as f64);
        es.push(e);
    }
    let order = fitted_order(&hs, &es);
    eprintln!("{name} vs RK4 reference: errors {es:?}, order {order:.3}");
    assert!(
        (1.9..=2.1).contains(&order),
        "{name}: order {order}, errors {es:?}"
    );
}

#[test]
fn discrete_solutions_converge_to_the_continuous_extremal() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let polar = transfer.polar_model();
    check_against_continuous(
        "polar transfer",
        |n| transfer.polar_problem(&polar, n).solve().unwrap(),
        &polar,
    );
    let pend = CoupledPendulums { k: 0.7, c: 0.3 };
    check_against_continuous(
        "coupled pendulums",
        |n| {
            Problem::new(&pend, 2.0, n)
                .initial([0.3, -0.2, 0.1], [0.0, 0.5, -0.4])
                .final_conditions(Final::free())
                .scheme(Scheme::Trapezoidal)
                .solve()
                .unwrap()
        },
        &pend,
    );
}

#[test]
fn solution_outputs() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    let mut reports = Vec::new();
    let mut observer = |r: &ocp::IterationReport| reports.push(*r);
    let sol = transfer
        .polar_problem(&model, 50)
        .solver()
        .on_iteration(&mut observer)
        .solve()
        .unwrap();
    assert_eq!(reports.len(), sol.iterations());
    assert_eq!(sol.residual_history.len(), sol.iterations() + 1);
    assert!(
        reports
            .iter()
            .all(|r| r.step_length > 0.0 && r.step_length <= 1.0)
    );
    let csv = sol.to_csv();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "k,t,q0,q1,lambda0,lambda1,v0,v1,u0,H,I_rotation");
    assert_eq!(lines.len(), 52);
    assert_eq!(lines[1].split(',').count(), 11);
    let json: String = sol.to_json().unwrap();
    assert!(json.starts_with("{\"model\":\"OrbitPolar\",\"scheme\":\"midpoint\""));
    assert!(json.contains("\"momentum_maps\":[[\"rotation\","));
    assert!(json.contains("\"certificate\":\"minimum\",\"inertia\":[99,102,0]"));
    // Controls are the control law at the step midpoints.
    let mid = 0.5 * (sol.states[3] + sol.states[4]);
    assert!((sol.controls[3][0] - mid.lam[1] / mid.q[0]).abs() < 1e-15);
    // The Hamiltonian is conserved by the exact flow; the discrete one stays O(h²) close.
    let h0 = sol.hamiltonian[0];
    assert!(sol.hamiltonian.iter().all(|h| (h - h0).abs() < 1e-2));
    // A warm start from a previous solution converges at once.
    let warm = transfer
        .polar_problem(&model, 50)
        .solver()
        .initial_guess(Guess::Solution(&sol))
        .solve()
        .unwrap();
    assert!(warm.iterations() <= 1, "{}", warm.iterations());
}

// ----------------------------------------------------------------------------------------
// Every SolveError variant, with its data.

fn invalid(err: SolveError) -> &'static str {
    match err {
        SolveError::InvalidProblem { reason } => reason,
        other => panic!("expected InvalidProblem, got {other:?}"),
    }
}

#[test]
fn invalid_problems_are_caught_before_any_work() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    let base = || transfer.polar_problem(&model, 10);
    for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let p: _Problem<'_, _, 2, 1> = Problem::new(&model, t, 10);
        assert!(invalid(p.solve().unwrap_err()).contains("horizon"));
    }
    assert!(invalid(Problem::new(&model, 1.0, 1).solve().unwrap_err()).contains("N = 2"));
    // No initial state given: an error, not a silent q(0) = q̇(0) = 0.
    let unset = Problem::new(&model, 1.0, 10).final_conditions(*base().final_state());
    assert!(invalid(unset.solve().unwrap_err()).contains(".initial(q0, v0)"));
    assert!(invalid(unset.solver().solve_single_shooting().unwrap_err()).contains("initial state"));
    assert!(
        invalid(
            base()
                .initial([f64::NAN, 0.0], [0.0, 1.0])
                .solve()
                .unwrap_err()
        )
        .contains("initial")
    );
    assert!(
        invalid(
            base()
                .final_conditions(Final::fixed([f64::INFINITY, 0.0], [0.0; 2]))
                .solve()
                .unwrap_err()
        )
        .contains("final")
    );
    assert!(
        invalid(
            base()
                .final_conditions(Final::manifold())
                .solve()
                .unwrap_err()
        )
        .contains("terminal_constraint")
    );
    assert!(
        invalid(
            base()
                .solver()
                .initial_guess(Guess::States(vec![State::zeros(); 3]))
                .solve()
                .unwrap_err()
        )
        .contains("N + 1")
    );
    let mut ws = FullDiscretisation::new(&transfer.polar_problem(&model, 20));
    assert!(invalid(base().solver().solve_in(&mut ws).unwrap_err()).contains("workspace"));
}

#[test]
fn not_converged_reports_iterations_residual_and_the_last_iterate() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    match transfer
        .polar_problem(&model, 30)
        .solver()
        .max_iterations(2)
        .solve()
        .unwrap_err()
    {
        SolveError::NotConverged {
            iterations,
            residual,
            last_iterate,
        } => {
            assert_eq!(iterations, 2);
            assert!(residual > 1e-12 && residual.is_finite());
            assert_eq!(last_iterate.len(), 4 * 31);
            assert!((last_iterate.values()[0] - 1.0).abs() < 1e-12); // q_0 = (1, 0) holds (linear rows)
        }
        other => panic!("{other:?}"),
    }
}

/// The double integrator without actuation: the fixed final state cannot be reached and the
/// costate is undetermined, so the Jacobian is singular.
struct Unactuated;

#[ocp_system]
impl Unactuated {
    fn drift<S: Scalar>(&self, _q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [S::zero()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::zero()]]
    }
}

#[test]
fn a_singular_jacobian_is_reported_with_its_node() {
    let err = Problem::new(&Unactuated, 1.0, 8)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([1.0], [0.0]))
        .solve()
        .unwrap_err();
    match err {
        SolveError::SingularJacobian { iteration, node } => {
            assert_eq!(iteration, 0);
            assert!(node <= 8);
        }
        other => panic!("{other:?}"),
    }
}

/// A drift with a logarithm: undefined for q ≤ 0; and a metric `1 − q²`, positive definite
/// only for |q| < 1.
struct Fragile;

#[ocp_system]
impl Fragile {
    fn drift<S: Scalar>(&self, q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [q[0].ln()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
    fn metric<S: Scalar>(&self, q: [S; 1]) -> [[S; 1]; 1] {
        [[4.0 - q[0] * q[0]]]
    }
}

#[test]
fn non_finite_residuals_and_model_failures_are_reported_with_their_node() {
    let guess = |bad: f64| {
        let mut states = vec![State::new(Vector::from([1.0]), Vector::zeros()); 11];
        states[6].q[0] = bad;
        Guess::States(states)
    };
    let problem = |bad: f64| {
        Problem::new(&Fragile, 1.0, 10)
            .initial([1.0], [0.0])
            .final_conditions(Final::fixed([1.0], [0.0]))
            .solver()
            .initial_guess(guess(bad))
    };
    // ln of a negative midpoint (q_5 = 1, q_6 = −3): the step from node 5.
    match problem(-3.0).solve().unwrap_err() {
        SolveError::NonFiniteResidual { iteration, node } => assert_eq!((iteration, node), (0, 5)),
        other => panic!("{other:?}"),
    }
    // g = 4 − q̄² < 0 at the midpoint of steps 5 and 6 (q̄ = 3).
    match problem(5.0).solve().unwrap_err() {
        SolveError::Model {
            iteration,
            node,
            source,
        } => {
            assert_eq!((iteration, node), (0, 5));
            assert!(matches!(
                source,
                ModelError::MetricNotPositiveDefinite { pivot: 0, .. }
            ));
        }
        other => panic!("{other:?}"),
    }
    // From a sound guess it solves.
    assert!(problem(1.0).solve().is_ok());
}

/// A solve set up in a helper function that takes the previous solution by value: no borrow of
/// it has to outlive the helper.
fn refined<'a>(
    transfer: &OrbitTransfer,
    model: &'a ocp::models::OrbitPolar,
    previous: ocp::Solution<2, 1>,
    steps: usize,
) -> ocp::Solver<'a, ocp::models::OrbitPolar, 2, 1> {
    transfer
        .polar_problem(model, steps)
        .solver()
        .initial_guess(Guess::from(previous))
}

#[test]
fn an_owned_solution_warm_starts_like_a_borrowed_one() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    let coarse = transfer.polar_problem(&model, 50).solve().expect("coarse");
    let borrowed = transfer
        .polar_problem(&model, 200)
        .solver()
        .initial_guess(Guess::Solution(&coarse))
        .solve()
        .expect("borrowed");
    let owned = refined(&transfer, &model, coarse, 200)
        .solve()
        .expect("owned");
    assert_eq!(owned.iterations(), borrowed.iterations());
    assert_eq!(owned.cost(), borrowed.cost());
}

#[test]
fn the_hand_written_yardstick_solves_the_same_discrete_problem() {
    // The benchmarks' hand-written full solve (analytic step, its own band LU) against the
    // full driver: the same nodes.
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    for n in [50, 400] {
        let sol = transfer.polar_problem(&model, n).solve().expect("ocp");
        let hand = support::polar_handwritten_solve::solve(1.0, transfer.horizon(), 2.0, n);
        assert!(
            hand.residual < 1e-9,
            "hand-written residual {}",
            hand.residual
        );
        let gap = (sol.states.iter().zip(&hand.nodes))
            .map(|(y, z)| {
                let d = [
                    y.q[0] - z[0],
                    y.q[1] - z[1],
                    y.lam[0] - z[2],
                    y.lam[1] - z[3],
                ];
                d.iter().fold(0.0_f64, |m, v| m.max(v.abs()))
            })
            .fold(0.0_f64, f64::max);
        assert!(gap < 1e-10, "N = {n}: nodes differ by {gap:e}");
        eprintln!(
            "N = {n}: hand-written {} iterations, ocp {} (+ polishing)",
            hand.iterations,
            sol.iterations()
        );
    }
}
