//! A free final time (MATH.md §14), `J = ∫ ½u² + w T` rest to rest over a unit distance with
//! the double integrator: `J(T) = 6/T³ + wT`, so `T* = (18/w)^{1/4}` and `J* = 6/T*³ + wT*`.
//! Both to 1e-10 by Richardson, for every scheme family and two weights; the mean discrete
//! energy at the answer is `w`; invalid free times are typed errors.

use ocp::models::DoubleIntegrator;
use ocp::prelude::*;

fn integrator() -> DoubleIntegrator<1> {
    DoubleIntegrator {
        weight: 0.0,
        q_target: [0.0],
        v_target: [0.0],
    }
}

fn problem(
    model: &DoubleIntegrator<1>,
    steps: usize,
    scheme: Scheme,
    w: f64,
) -> Problem<'_, DoubleIntegrator<1>, 1, 1> {
    Problem::new(model, 1.0, steps)
        .scheme(scheme)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([1.0], [0.0]))
        .free_final_time(w)
}

#[test]
fn the_free_time_of_the_double_integrator_is_18_over_w_to_the_quarter() {
    let model = integrator();
    for w in [1.0_f64, 0.05] {
        let t_exact = (18.0 / w).powf(0.25);
        let j_exact = 6.0 / t_exact.powi(3) + w * t_exact;
        for scheme in [
            Scheme::Midpoint,
            Scheme::Trapezoidal,
            Scheme::Gauss2,
            Scheme::Lobatto3,
            Scheme::Gauss3,
            Scheme::Gauss4,
        ] {
            let order = scheme.order() as i32;
            // After one Richardson step the h⁴ term remains: for the order-2 schemes it is
            // 2e-10 of T at N = 200/400 (trapezoidal), 1e-11 at N = 400/800.
            let grids = if order == 2 { [400, 800] } else { [10, 20] };
            let sols: Vec<Solution<1, 1>> = grids
                .iter()
                .map(|&n| problem(&model, n, scheme, w).solve().unwrap())
                .collect();
            let r = 2f64.powi(order);
            let richardson = |a: f64, b: f64| (r * b - a) / (r - 1.0);
            let t = richardson(sols[0].horizon, sols[1].horizon);
            let j = richardson(sols[0].cost(), sols[1].cost());
            eprintln!(
                "w {w} {scheme}: T {:?} J {:?} solves {:?}",
                sols.iter().map(|s| s.horizon - t_exact).collect::<Vec<_>>(),
                sols.iter().map(|s| s.cost() - j_exact).collect::<Vec<_>>(),
                sols.iter().map(|s| s.final_time_solves).collect::<Vec<_>>()
            );
            assert!(
                (t - t_exact).abs() <= 1e-10 * t_exact,
                "{scheme} w {w}: T {t} vs {t_exact}"
            );
            assert!(
                (j - j_exact).abs() <= 1e-10 * j_exact,
                "{scheme} w {w}: J {j} vs {j_exact}"
            );
            for sol in &sols {
                assert!((sol.time_cost - w * sol.horizon).abs() <= 1e-15 * sol.time_cost);
                assert!(sol.final_time_solves >= 2 && sol.final_time_solves <= 12);
                assert!(sol.certificate().is_minimum());
            }
        }
    }
}

#[test]
fn invalid_free_times_are_typed_errors() {
    let model = integrator();
    let base = || problem(&model, 20, Scheme::Midpoint, 1.0);
    let cases = [
        problem(&model, 20, Scheme::Midpoint, 0.0),
        problem(&model, 20, Scheme::Midpoint, -1.0),
        problem(&model, 20, Scheme::Midpoint, f64::NAN),
        base().final_time_bounds(2.0, 3.0),
        base().final_time_bounds(3.0, 2.0),
        base().final_time_bounds(-1.0, 2.0),
        base().final_time_bounds(0.5, f64::NAN),
    ];
    for p in cases {
        assert!(
            matches!(p.solve(), Err(SolveError::InvalidProblem { .. })),
            "{:?}",
            p.free_time()
        );
    }
    // A free time is solved by `solve()`: a workspace solve says so.
    let p = base();
    let mut ws = FullDiscretisation::new(&p);
    assert!(matches!(
        p.solver().solve_in(&mut ws),
        Err(SolveError::InvalidProblem { .. })
    ));
}

#[test]
fn bounds_of_the_final_time_hold() {
    let model = integrator();
    // T* = 18^{1/4} ≈ 2.06 lies outside [0.5, 1.5]: the answer is on the bound.
    let sol = problem(&model, 100, Scheme::Gauss2, 1.0)
        .final_time_bounds(0.5, 1.5)
        .solve()
        .unwrap();
    assert!((sol.horizon - 1.5).abs() < 1e-12, "{}", sol.horizon);
}

/// `q̈ = u` with the control cost `ε·½u²` (the metric is the field `eps`).
pub struct CheapControl {
    pub eps: f64,
}

#[ocp_system]
impl CheapControl {
    fn drift<S: Scalar>(&self, _q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [S::zero()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
    fn metric<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::from(self.eps)]]
    }
}

/// Minimum time as the limit of `J = T + ε ∫ ½u²` on the box `|u| ≤ 1`: rest to rest over a
/// unit distance the answer is bang–bang in `T = 2`. Each ε from the default guess and the
/// horizon of the last as the first guess of T (the costate of the last, scaled by its ε,
/// would saturate every control and leave Newton no direction).
#[test]
fn minimum_time_is_the_limit_of_a_vanishing_control_cost() {
    let mut previous: Option<Solution<1, 1>> = None;
    let mut horizons = Vec::new();
    for eps in [1.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7] {
        let model = CheapControl { eps };
        let p = Problem::new(&model, previous.as_ref().map_or(1.0, |s| s.horizon), 100)
            .initial([0.0], [0.0])
            .final_conditions(Final::fixed([1.0], [0.0]))
            .control_bounds([-1.0], [1.0])
            .free_final_time(1.0);
        let sol = p.solve().unwrap();
        eprintln!(
            "ε {eps}: T {} J {} solves {}",
            sol.horizon,
            sol.cost(),
            sol.final_time_solves
        );
        horizons.push(sol.horizon);
        previous = Some(sol);
    }
    // T(ε) does not increase as ε decreases (the argmin of T + ε C(T) with C decreasing);
    // below ε ≈ 1e-2 it is at the discrete minimum time within the search's 1e-10.
    assert!(
        horizons.windows(2).all(|w| w[1] < w[0] + 1e-10),
        "{horizons:?}"
    );
    let last = previous.unwrap();
    assert!((last.horizon - 2.0).abs() <= 1e-6, "T = {}", last.horizon);
    // Bang–bang: +1 on the first half, −1 on the second, away from the switch.
    for (t, u) in last.control_times.iter().zip(&last.controls) {
        if (t - 1.0).abs() > 0.05 {
            assert!(
                (u[0] - if *t < 1.0 { 1.0 } else { -1.0 }).abs() < 1e-9,
                "u({t}) = {}",
                u[0]
            );
        }
    }
}

#[test]
fn a_batch_solves_free_final_times_as_solve_does() {
    let model = integrator();
    let weights = [1.0, 0.5, 0.25, 0.1];
    let results = ocp::Batch::new(2)
        .chains(2)
        .solve(&weights, |&&w| problem(&model, 40, Scheme::Gauss2, w));
    for (w, result) in weights.iter().zip(&results) {
        let sol = result.as_ref().unwrap();
        let alone = problem(&model, 40, Scheme::Gauss2, *w).solve().unwrap();
        assert!((sol.horizon - (18.0 / w).powf(0.25)).abs() < 1e-10 && sol.time_cost > 0.0);
        assert!((sol.cost() - alone.cost()).abs() <= 1e-12 * alone.cost());
    }
}

#[test]
fn where_time_is_the_only_cost_the_final_time_is_its_lower_bound() {
    // No control is needed (the final state is free, no terminal cost): J = w·T grows with T
    // (dJ/dT = w − Ē = w), and the answer is the smallest admissible horizon, from above or
    // below it, on every scheme.
    let model = integrator();
    for scheme in [Scheme::Midpoint, Scheme::Gauss2, Scheme::Lobatto4] {
        for first in [0.7, 3.0] {
            let sol = Problem::new(&model, first, 20)
                .scheme(scheme)
                .initial([0.3], [-0.2])
                .free_final_time(1.0)
                .final_time_bounds(0.5, 8.0)
                .solve()
                .unwrap();
            assert_eq!(sol.horizon, 0.5, "{scheme} from T = {first}");
            assert!(
                (sol.cost() - 0.5).abs() < 1e-12,
                "{scheme}: J = {}",
                sol.cost()
            );
        }
    }
}
