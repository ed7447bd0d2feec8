//! The Galerkin discrete Lagrangians (Lobatto IIIA–IIIB and Gauss): their observed orders on
//! two models, exactness where the polynomial space and the quadrature contain the solution,
//! agreement of the three drivers, discrete Noether, dense output.

use ocp::models::{CoupledPendulums, DoubleIntegrator, OrbitPolar, OrbitTransfer};
use ocp::prelude::*;

/// J* of the polar transfer r_T = 2, d = 0.5 (independent reference, MATH.md §7).
const POLAR_J: f64 = 0.037_853_382_648_984_9;

/// Least-squares slope of `log e` against `log N` (so the order is its negative).
fn fitted_order(grids: &[usize], errors: &[f64]) -> f64 {
    let n = grids.len() as f64;
    let x: Vec<f64> = grids.iter().map(|&g| (g as f64).ln()).collect();
    let y: Vec<f64> = errors.iter().map(|e| e.ln()).collect();
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    -sxy / sxx
}

/// Four grids in the asymptotic range of each order and above round-off. The polar transfer
/// is pre-asymptotic longer (its order-4 angle error still fits 3.84 on N = 16 … 48); on the
/// pendulums the order-8 members reach the round-off floor of J (≈ 3e-14) at N = 16, so their
/// grids end at N = 14 (errors ≥ 1e-13), where q_N still approaches 8 from above (see
/// `check_order`).
fn grids(problem: &str, order: u32) -> [usize; 4] {
    match (problem, order) {
        (_, 2) => [16, 24, 32, 48],
        ("polar", 8) => [16, 20, 24, 28],
        ("polar", _) => [24, 32, 48, 64],
        (_, 4) => [8, 12, 16, 24],
        (_, 6) => [12, 16, 24, 32],
        ("pendulums", 8) => [8, 10, 12, 14],
        _ => [10, 12, 14, 16],
    }
}

/// The fitted order must be within 0.15 of the nominal one, except where a problem never
/// shows a clean asymptotic range (documented in `Scheme::order`).
fn check_order(name: &str, scheme: Scheme, what: &str, grids: &[usize], errors: &[f64]) {
    let order = fitted_order(grids, errors);
    eprintln!("{name} {scheme} {what}: N {grids:?} errors {errors:?} order {order:.2}");
    let nominal = f64::from(scheme.order());
    let tolerance = match (name, scheme.order()) {
        // The order-8 members on the polar transfer approach 8 from above below N = 16 and
        // meet the problem's round-off floor (J ≈ 1e-14, φ_N ≈ 1e-13) past N ≈ 28:
        // fits of 7.6 … 8.3 on N = 16 … 28.
        ("polar", 8) => 0.4,
        // On the pendulums, on N = 8 … 14, q_N of lobatto5 still approaches 8 from above:
        // fits of 7.87 … 8.18.
        ("pendulums", 8) => 0.25,
        _ => 0.15,
    };
    assert!(
        (order - nominal).abs() <= tolerance,
        "{name} {scheme} {what}: order {order:.2} (nominal {nominal}), errors {errors:?}"
    );
}

#[test]
fn every_member_has_its_order_on_the_polar_transfer() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = OrbitPolar { mu: 1.0 };
    let solve = |n, scheme| transfer.polar_problem(&model, n).scheme(scheme).solve();
    // The final angle of two order-8 members on a fine grid: they agree to round-off.
    let reference = solve(96, Scheme::Lobatto5).unwrap().q(96)[1];
    let other = solve(96, Scheme::Gauss4).unwrap().q(96)[1];
    assert!((reference - other).abs() < 1e-12, "{reference} vs {other}");
    for scheme in Scheme::ALL {
        let grids = grids("polar", scheme.order());
        let (mut ej, mut eq) = (vec![], vec![]);
        for &n in &grids {
            let sol = solve(n, scheme).unwrap();
            ej.push((sol.cost() - POLAR_J).abs());
            eq.push((sol.q(n)[1] - reference).abs());
            let drift = sol.noether_drift(0).unwrap();
            assert!(drift < 1e-12, "{scheme} N = {n}: Noether drift {drift:e}");
        }
        check_order("polar", scheme, "J", &grids, &ej);
        check_order("polar", scheme, "phi_N", &grids, &eq);
    }
}

/// The coupled pendulums from a fixed start over T = 2, final state free.
fn pendulums(model: &CoupledPendulums, n: usize, scheme: Scheme) -> Solution<3, 2> {
    Problem::new(model, 2.0, n)
        .initial([0.3, -0.2, 0.1], [0.0, 0.5, -0.4])
        .final_conditions(Final::free())
        .scheme(scheme)
        .solve()
        .unwrap()
}

#[test]
fn every_member_has_its_order_on_the_coupled_pendulums() {
    // Velocity-dependent drift, configuration-dependent anchor and metric, under-actuated,
    // non-quadratic terminal cost, final state free.
    let model = CoupledPendulums { k: 0.7, c: 0.3 };
    let solve = |n, scheme| pendulums(&model, n, scheme);
    let reference = solve(96, Scheme::Lobatto5);
    let other = solve(96, Scheme::Gauss4);
    assert!((reference.cost() - other.cost()).abs() < 1e-13);
    assert!((reference.q(96) - other.q(96)).amax() < 1e-12);
    for scheme in Scheme::ALL {
        let grids = grids("pendulums", scheme.order());
        let (mut ej, mut eq) = (vec![], vec![]);
        for &n in &grids {
            let sol = solve(n, scheme);
            ej.push((sol.cost() - reference.cost()).abs());
            eq.push((sol.q(n) - reference.q(96)).amax());
        }
        check_order("pendulums", scheme, "J", &grids, &ej);
        check_order("pendulums", scheme, "q_N", &grids, &eq);
    }
}

/// `q̈ = u` from rest at 0 to rest at 1 in T = 1: `q = 3t² − 2t³`, `u = λ = 6 − 12t`, J = 6.
/// With `L = −λ̇q̇ − ½λ²` the stationarity conditions test variations of degree s against a
/// cubic q and a linear λ, integrands of degree s + 1: the members with a cubic (or higher)
/// polynomial, whose quadratures are exact to degree 2s − 1 ≥ s + 1, reproduce the whole
/// trajectory exactly on any grid. The quadratic members cannot hold q, but λ (linear, from
/// `λ̈ = 0`, tested against q-variations of degree s − 1 only) is exact in them, and so is
/// `J = ∫ ½λ²` with their degree-3 quadratures; the two-point members integrate `λ²` with
/// rules of degree 1 and get neither.
#[test]
fn cubic_members_reproduce_the_double_integrator_exactly_at_two_steps() {
    let model = DoubleIntegrator::<1> {
        weight: 0.0,
        q_target: [0.0],
        v_target: [0.0],
    };
    for scheme in Scheme::ALL {
        let sol = Problem::new(&model, 1.0, 2)
            .initial([0.0], [0.0])
            .final_conditions(Final::fixed([1.0], [0.0]))
            .scheme(scheme)
            .solve()
            .unwrap();
        let cost_error = (sol.cost() - 6.0).abs();
        let mut path_error: f64 = 0.0;
        for i in 0..=20 {
            let t = f64::from(i) / 20.0;
            let q = 3.0 * t * t - 2.0 * t * t * t;
            let v = 6.0 * t - 6.0 * t * t;
            let u = 6.0 - 12.0 * t;
            path_error = path_error
                .max((sol.q_at(t)[0] - q).abs())
                .max((sol.v_at(t)[0] - v).abs())
                .max((sol.u_at(t)[0] - u).abs())
                .max((sol.lam_at(t)[0] - u).abs());
        }
        eprintln!("{scheme}: J − 6 = {cost_error:e}, path error {path_error:e}");
        match scheme.degree() {
            1 => assert!(cost_error > 0.1 && path_error > 0.1, "{scheme}"),
            2 => assert!(cost_error < 1e-12 && path_error > 1e-2, "{scheme}"),
            _ => assert!(cost_error < 1e-12 && path_error < 1e-11, "{scheme}"),
        }
    }
}

#[test]
fn the_three_drivers_agree_for_gauss3_and_lobatto4() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = OrbitPolar { mu: 1.0 };
    for scheme in [Scheme::Gauss3, Scheme::Lobatto4] {
        let n = 16;
        let problem = transfer.polar_problem(&model, n).scheme(scheme);
        let full = problem.solve().unwrap();
        let single = problem.solver().solve_single_shooting().unwrap();
        let multiple = problem.solver().solve_multiple_shooting(4).unwrap();
        for (name, other) in [("single", &single), ("multiple", &multiple)] {
            let dj = (other.cost() - full.cost()).abs();
            let dy = (full.states.iter().zip(&other.states))
                .fold(0.0_f64, |m, (a, b)| m.max((*a - *b).amax()));
            assert!(
                dj < 1e-9 && dy < 1e-9,
                "{scheme} {name}: ΔJ {dj:e}, Δy {dy:e}"
            );
        }
    }
}

/// Dense output is the step polynomial: between nodes it converges with order s + 1.
#[test]
fn dense_output_converges_with_the_polynomial_degree() {
    let model = CoupledPendulums { k: 0.7, c: 0.3 };
    let solve = |n, scheme| pendulums(&model, n, scheme);
    let reference = solve(128, Scheme::Gauss4);
    for scheme in [Scheme::Gauss2, Scheme::Lobatto4, Scheme::Gauss3] {
        let grids = [8, 12, 16, 24];
        let errors: Vec<f64> = (grids.iter())
            .map(|&n| {
                let sol = solve(n, scheme);
                // Points inside steps, away from the nodes.
                (0..50).fold(0.0_f64, |m, i| {
                    let t = 2.0 * (f64::from(i) + 0.37) / 50.0;
                    m.max((sol.q_at(t) - reference.q_at(t)).amax())
                })
            })
            .collect();
        let order = fitted_order(&grids, &errors);
        let expected = (scheme.degree() + 1) as f64;
        eprintln!("{scheme} dense output: errors {errors:?} order {order:.2}");
        assert!(
            order >= expected - 0.3,
            "{scheme}: dense output order {order:.2} (expected {expected}), {errors:?}"
        );
    }
}

/// A solve warm-started from a solution of the same problem starts from its nodes and its
/// stages: it is converged at once.
#[test]
fn a_warm_start_from_a_solution_reuses_its_stages() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = OrbitPolar { mu: 1.0 };
    for scheme in [Scheme::Gauss3, Scheme::Lobatto5] {
        let problem = transfer.polar_problem(&model, 16).scheme(scheme);
        let first = problem.solve().unwrap();
        let again = problem
            .solver()
            .initial_guess(Guess::Solution(&first))
            .solve()
            .unwrap();
        assert!(
            again.iterations() <= 1,
            "{scheme}: {} iterations",
            again.iterations()
        );
        assert!((again.cost() - first.cost()).abs() < 1e-14);
    }
}

#[test]
fn every_member_keeps_its_order_and_noether_on_a_non_uniform_grid() {
    // Steps of length h_k ∝ 1 + 0.6 cos(2π s): three times longer at the ends than in the
    // middle, the same order (the DEL equations take each side's step).
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = OrbitPolar { mu: 1.0 };
    let horizon = transfer.horizon();
    let graded = |n: usize| -> Vec<f64> {
        let tau = std::f64::consts::TAU;
        let mut nodes: Vec<f64> = (0..=n)
            .map(|k| {
                let s = k as f64 / n as f64;
                horizon * (s + 0.6 * (tau * s).sin() / tau)
            })
            .collect();
        nodes[n] = horizon;
        nodes
    };
    for scheme in [Scheme::Midpoint, Scheme::Gauss2, Scheme::Lobatto4] {
        let grids = grids("polar", scheme.order());
        let mut errors = vec![];
        for &n in &grids {
            let nodes = graded(n);
            let sol = transfer
                .polar_problem(&model, n)
                .node_times(&nodes)
                .scheme(scheme)
                .solve()
                .unwrap();
            assert_eq!(sol.times, nodes);
            errors.push((sol.cost() - POLAR_J).abs());
            let drift = sol.noether_drift(0).unwrap();
            assert!(drift < 1e-12, "{scheme} N = {n}: Noether drift {drift:e}");
        }
        check_order("polar", scheme, "J on a graded grid", &grids, &errors);
    }
}
