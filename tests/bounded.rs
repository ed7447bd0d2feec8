//! Bounded controls through the convex conjugate of the control cost (MATH.md §13): the
//! saturated rest-to-rest manoeuvre of the double integrator in closed form, box and ball
//! agreeing in one dimension, the drivers, and invalid bounds as typed errors.

use ocp::models::DoubleIntegrator;
use ocp::prelude::*;

fn integrator() -> DoubleIntegrator<1> {
    DoubleIntegrator {
        weight: 0.0,
        q_target: [0.0],
        v_target: [0.0],
    }
}

/// `q̈ = u`, rest at 0 to rest at 1 in `T`, `|u| ≤ ū` with `ū < 6/T²` (the unbounded peak):
/// `λ = k(T/2 − t)` (λ̈ = 0), `u = clamp(λ, −ū, ū)`, saturated for `|T/2 − t| ≥ a`. The
/// position condition `ū (T²/4 − a²/3) = 1` gives `a`, and `J = ū² (T/2 − 2a/3)`.
fn saturated_exact(t: f64, u_max: f64) -> (f64, f64) {
    let a = (3.0 * (t * t / 4.0 - 1.0 / u_max)).sqrt();
    assert!(
        a > 0.0 && a < t / 2.0,
        "the bound must be active and not everywhere"
    );
    (u_max * u_max * (t / 2.0 - 2.0 * a / 3.0), a)
}

fn problem(
    model: &DoubleIntegrator<1>,
    steps: usize,
    scheme: Scheme,
) -> Problem<'_, DoubleIntegrator<1>, 1, 1> {
    Problem::new(model, 2.0, steps)
        .scheme(scheme)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([1.0], [0.0]))
}

#[test]
fn the_saturated_manoeuvre_converges_to_its_closed_form() {
    let model = integrator();
    let (exact, a) = saturated_exact(2.0, 1.2);
    eprintln!("J* = {exact}, saturated for |T/2 − t| ≥ {a}");
    for scheme in Scheme::ALL {
        let mut errors = Vec::new();
        for n in [20, 40, 80, 160] {
            let sol = problem(&model, n, scheme)
                .control_bounds([-1.2], [1.2])
                .solve()
                .unwrap();
            assert!(
                sol.controls.iter().all(|u| u[0].abs() <= 1.2 + 1e-12),
                "{scheme}"
            );
            errors.push((sol.cost() - exact).abs());
        }
        eprintln!("{scheme}: errors {errors:?}");
        assert!(
            errors[3] < 1e-3 * exact && errors[3] < errors[0],
            "{scheme}: {errors:?}"
        );
    }
}

#[test]
fn an_inactive_bound_changes_nothing_and_box_and_ball_agree_in_one_dimension() {
    let model = integrator();
    let free = problem(&model, 50, Scheme::Gauss2).solve().unwrap();
    let loose = problem(&model, 50, Scheme::Gauss2)
        .control_bounds([-10.0], [10.0])
        .solve()
        .unwrap();
    assert!((free.cost() - loose.cost()).abs() <= 1e-14 * free.cost());
    let boxed = problem(&model, 50, Scheme::Gauss2)
        .control_bounds([-1.2], [1.2])
        .solve()
        .unwrap();
    let ball = problem(&model, 50, Scheme::Gauss2)
        .control_norm_bound(1.2)
        .solve()
        .unwrap();
    assert!((boxed.cost() - ball.cost()).abs() <= 1e-12 * boxed.cost());
    assert!(boxed.cost() > free.cost());
}

#[test]
fn the_drivers_agree_on_a_saturated_solution() {
    let model = integrator();
    let p = problem(&model, 40, Scheme::Midpoint).control_bounds([-1.2], [1.2]);
    let full = p.solve().unwrap();
    let single = p.solver().solve_single_shooting().unwrap();
    let multiple = p.solver().solve_multiple_shooting(4).unwrap();
    for other in [&single, &multiple] {
        assert!((other.cost() - full.cost()).abs() <= 1e-10 * full.cost());
    }
}

#[test]
fn invalid_bounds_are_typed_errors() {
    let model = integrator();
    let cases = [
        problem(&model, 20, Scheme::Midpoint).control_bounds([1.0], [-1.0]),
        problem(&model, 20, Scheme::Midpoint).control_bounds([f64::NAN], [1.0]),
        problem(&model, 20, Scheme::Midpoint).control_bounds([0.5], [0.5]),
        problem(&model, 20, Scheme::Midpoint).control_norm_bound(0.0),
        problem(&model, 20, Scheme::Midpoint).control_norm_bound(-1.0),
        problem(&model, 20, Scheme::Midpoint).control_norm_bound(f64::NAN),
    ];
    for p in cases {
        assert!(matches!(p.solve(), Err(SolveError::InvalidProblem { .. })));
    }
}

#[test]
fn the_replayed_saturated_control_stays_on_its_bound_and_lands_at_the_end() {
    let model = integrator();
    let mut misses = Vec::new();
    for n in [40, 80, 160] {
        let sol = problem(&model, n, Scheme::Gauss2)
            .control_bounds([-1.2], [1.2])
            .solve()
            .unwrap();
        for i in 0..=1000 {
            let u = sol.u_at(2.0 * f64::from(i) / 1000.0)[0];
            assert!(u.abs() <= 1.2, "u_at stays within the bound: {u}");
        }
        // Saturated at the start (|T/2 − t| ≥ a ≈ 0.707): u = +1.2 on [0, 0.29].
        assert_eq!(sol.u_at(0.1)[0], 1.2);
        let (dq, dv) = sol.replay(&model, 20_000).unwrap();
        misses.push(dq.max(dv));
    }
    eprintln!("replay misses {misses:?}");
    assert!(misses[2] < misses[0] && misses[2] < 1e-4, "{misses:?}");
}

/// `q̈ = u` with the model's own bound `|u| ≤ u_max` (a field).
pub struct LimitedIntegrator {
    pub u_max: f64,
}

#[ocp_system]
impl LimitedIntegrator {
    fn drift<S: Scalar>(&self, _q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [S::zero()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
    fn control_bounds(&self) -> [[f64; 2]; 1] {
        [[-self.u_max, self.u_max]]
    }
}

#[test]
fn a_model_declares_its_bounds_and_a_problem_tightens_them() {
    let model = LimitedIntegrator { u_max: 1.2 };
    let plain = integrator();
    let problem = |m| limited(m);
    let declared = problem(&model).solve().unwrap();
    let asked = problem_of(&plain)
        .control_bounds([-1.2], [1.2])
        .solve()
        .unwrap();
    assert!((declared.cost() - asked.cost()).abs() <= 1e-14 * asked.cost());
    // A sweep over the bound on one model type: tighter bounds cost more, and a looser one
    // than the model's is the model's.
    let mut last = declared.cost();
    for u_max in [1.15, 1.1, 1.05] {
        let sol = problem(&model)
            .control_bounds([-u_max], [u_max])
            .solve()
            .unwrap();
        assert!(sol.cost() > last, "{u_max}");
        let exact = saturated_exact(2.0, u_max).0;
        eprintln!("u_max {u_max}: J {} exact {exact}", sol.cost());
        assert!((sol.cost() - exact).abs() < 1e-3 * exact);
        last = sol.cost();
    }
    let looser = problem(&model)
        .control_bounds([-5.0], [5.0])
        .solve()
        .unwrap();
    assert!((looser.cost() - declared.cost()).abs() <= 1e-14 * declared.cost());
    // Bounds outside the model's leave nothing admissible.
    let disjoint = problem(&model).control_bounds([2.0], [3.0]).solve();
    assert!(matches!(disjoint, Err(SolveError::InvalidProblem { .. })));
}

fn limited(model: &LimitedIntegrator) -> Problem<'_, LimitedIntegrator, 1, 1> {
    Problem::new(model, 2.0, 80)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([1.0], [0.0]))
}

fn problem_of(model: &DoubleIntegrator<1>) -> Problem<'_, DoubleIntegrator<1>, 1, 1> {
    problem(model, 80, Scheme::Midpoint)
}

/// The polar transfer r = 1 → 2 at the Hohmann time with the thrust bounded to 0.6 of the
/// unbounded optimum's peak: u = +ū on [0, t₁] and [t₂, T], unsaturated between
/// (`scripts/reference/bounded_transfer.py`: three-phase collocation with the switching times
/// as unknowns, degree up to 11; refinements agree to 6e-13).
const BOUNDED_TRANSFER_J: f64 = 0.050_921_649_417_4;
const BOUNDED_TRANSFER_U_MAX: f64 = 0.158_391;
const BOUNDED_TRANSFER_SWITCHES: [f64; 2] = [1.347_697_375_7, 4.424_175_444_9];

#[test]
fn the_bounded_orbit_transfer_matches_the_direct_reference() {
    let transfer = ocp::models::OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    let u_max = BOUNDED_TRANSFER_U_MAX;
    for (scheme, grids) in [
        (Scheme::Midpoint, [200, 400, 800, 1600]),
        (Scheme::Gauss2, [50, 100, 200, 400]),
        (Scheme::Gauss3, [50, 100, 200, 400]),
    ] {
        let (mut errors, mut costs) = (Vec::new(), Vec::new());
        for n in grids {
            let sol = transfer
                .polar_problem(&model, n)
                .scheme(scheme)
                .control_bounds([-u_max], [u_max])
                .solve()
                .unwrap();
            errors.push((sol.cost() - BOUNDED_TRANSFER_J).abs() / BOUNDED_TRANSFER_J);
            costs.push(sol.cost());
            // The saturated arcs, located to the grid: saturated a step away from the
            // switches on the outside, unsaturated a step away on the inside.
            let h = sol.horizon / n as f64;
            let [t1, t2] = BOUNDED_TRANSFER_SWITCHES;
            for (t, u) in sol.control_times.iter().zip(&sol.controls) {
                let saturated = (u[0] - u_max).abs() <= 1e-12;
                if *t < t1 - h || *t > t2 + h {
                    assert!(saturated, "{scheme} N = {n}: u({t}) = {} < ū", u[0]);
                } else if *t > t1 + h && *t < t2 - h {
                    assert!(!saturated && u[0].abs() < u_max, "{scheme} N = {n}: u({t})");
                }
            }
        }
        eprintln!("{scheme}: relative J errors {errors:?}");
        // Order 2 through the switches for midpoint (clean: Richardson applies), about 3 for
        // gauss2; gauss3 is erratic (where the switches fall inside their steps).
        let last = errors[3];
        match scheme {
            Scheme::Midpoint => {
                let richardson = (4.0 * costs[3] - costs[2]) / 3.0;
                let error = (richardson - BOUNDED_TRANSFER_J).abs() / BOUNDED_TRANSFER_J;
                assert!(error <= 1e-7, "midpoint Richardson: {error:e}");
            }
            _ => assert!(last <= 1e-7, "{scheme}: {last:e}"),
        }
    }
}

#[test]
fn the_barrier_box_tends_to_the_box_as_its_weight_vanishes() {
    let model = integrator();
    let (exact, _) = saturated_exact(2.0, 1.2);
    let boxed = problem(&model, 200, Scheme::Gauss2)
        .control_bounds([-1.2], [1.2])
        .solve()
        .unwrap();
    let mut previous: Option<Solution<1, 1>> = None;
    let mut gaps = Vec::new();
    for weight in [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6] {
        let p = problem(&model, 200, Scheme::Gauss2).controls(ocp::Controls::BarrierBox {
            lower: [-1.2],
            upper: [1.2],
            weight,
        });
        let sol = match &previous {
            Some(prev) => p.solver().initial_guess(Guess::Solution(prev)).solve(),
            None => p.solve(),
        }
        .unwrap();
        // Strictly inside the box, and costlier than it (the barrier is positive there).
        assert!(sol.controls.iter().all(|u| u[0].abs() < 1.2));
        gaps.push(sol.cost() - boxed.cost());
        previous = Some(sol);
    }
    eprintln!("J(ε) − J_box: {gaps:?}");
    assert!(
        gaps.windows(2).all(|w| w[1] < w[0] && w[1] > 0.0),
        "{gaps:?}"
    );
    assert!(gaps[5] < 1e-4 && (boxed.cost() - exact).abs() < 1e-6);
    // The exact box from the end of the path: the box's own solution.
    let last = previous.unwrap();
    let finish = problem(&model, 200, Scheme::Gauss2)
        .control_bounds([-1.2], [1.2])
        .solver()
        .initial_guess(Guess::Solution(&last))
        .solve()
        .unwrap();
    assert!((finish.cost() - boxed.cost()).abs() <= 1e-13 * boxed.cost());
}

#[test]
fn with_nodes_at_the_switches_the_cubic_members_are_exact_on_the_saturated_manoeuvre() {
    // Every step inside one arc, where q is a cubic in t: the members that integrate the
    // double integrator exactly on smooth arcs do so here, to round-off.
    let model = integrator();
    let (exact, a) = saturated_exact(2.0, 1.2);
    for scheme in Scheme::ALL {
        let sol = problem(&model, 20, scheme)
            .control_bounds([-1.2], [1.2])
            .solver()
            .nodes_at_switches(true)
            .solve()
            .unwrap();
        let switches = sol.switching_times();
        assert_eq!(switches.len(), 2, "{scheme}");
        let off = (switches[0] - (1.0 - a))
            .abs()
            .max((switches[1] - (1.0 + a)).abs());
        let error = (sol.cost() - exact).abs();
        eprintln!("{scheme}: J error {error:e}, switches off by {off:e}");
        if scheme.order() >= 4 {
            assert!(error < 1e-12 && off < 1e-8, "{scheme}: {error:e}, {off:e}");
        }
    }
}

#[test]
fn nodes_at_the_switches_restore_the_order_of_the_schemes() {
    // On uniform grids J converges with order about 2 through the switches (above); with
    // nodes moved to the switches, with the order of the scheme, to the reference's accuracy.
    let transfer = ocp::models::OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    let u_max = BOUNDED_TRANSFER_U_MAX;
    let solve = |scheme: Scheme, n: usize| {
        transfer
            .polar_problem(&model, n)
            .scheme(scheme)
            .control_bounds([-u_max], [u_max])
            .solver()
            .nodes_at_switches(true)
            .solve()
            .unwrap()
    };
    let error =
        |sol: &ocp::Solution<2, 1>| (sol.cost() - BOUNDED_TRANSFER_J).abs() / BOUNDED_TRANSFER_J;
    for (scheme, grids, order) in [
        (Scheme::Gauss2, [50, 100, 200], 4.0),
        (Scheme::Lobatto4, [25, 50, 100], 6.0),
    ] {
        let sols: Vec<_> = grids.iter().map(|&n| solve(scheme, n)).collect();
        let errors: Vec<f64> = sols.iter().map(error).collect();
        eprintln!("{scheme} with nodes at the switches: relative J errors {errors:?}");
        for pair in errors.windows(2) {
            let observed = (pair[0] / pair[1]).log2();
            assert!(observed > order - 0.5, "{scheme}: {errors:?}");
        }
        for sol in &sols {
            // A node at each switch (to a thousandth of a step), where the reference has it.
            let switches = sol.switching_times();
            assert_eq!(switches.len(), 2, "{scheme}");
            for (t, reference) in switches.iter().zip(BOUNDED_TRANSFER_SWITCHES) {
                assert!(
                    (t - reference).abs() < 1e-5,
                    "{scheme}: {t} against {reference}"
                );
                let h = sol.horizon / sol.steps() as f64;
                let gap = sol
                    .times
                    .iter()
                    .fold(f64::INFINITY, |m, node| m.min((node - t).abs()));
                assert!(
                    gap < 1e-3 * h,
                    "{scheme}: the nearest node is {gap:e} from {t}"
                );
            }
            // The discrete Noether theorem holds on a non-uniform grid too.
            assert!(sol.noether_drift(0).unwrap() < 1e-12, "{scheme}");
        }
    }
    // Gauss4 on 50 steps: at the accuracy of the reference (its refinements agree to 6e-13).
    let sol = solve(Scheme::Gauss4, 50);
    assert!(error(&sol) < 1e-10, "gauss4: {:e}", error(&sol));
}
