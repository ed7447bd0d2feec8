//! The same problem in any units. `q̈ = u` from rest at 0 to rest at `x` over `T` is one
//! problem for every horizon and displacement in rescaled time and length: `J·T³/x²` is the
//! same (exactly 6 for the continuous problem), and Newton must take the same iterations to
//! the same relative accuracy whatever `T` and `x` are — with row and unknown scales and a
//! relative convergence test (`crate::scales`), and an equilibrated band LU. The same for the
//! polar orbit transfer with lengths × 10⁶ and times × 10³.

use ocp::models::{DoubleIntegrator, OrbitPolar};
use ocp::prelude::*;

fn rest_to_rest(
    scheme: Scheme,
    steps: usize,
    horizon: f64,
    x: f64,
) -> Result<Solution<1, 1>, SolveError> {
    let model = DoubleIntegrator::<1> {
        weight: 0.0,
        q_target: [0.0],
        v_target: [0.0],
    };
    Problem::new(&model, horizon, steps)
        .scheme(scheme)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([x], [0.0]))
        .solve()
}

const HORIZONS: [f64; 7] = [1e-6, 1e-4, 1e-2, 1.0, 1e3, 1e6, 1e12];
const DISPLACEMENTS: [f64; 5] = [1e-12, 1e-6, 1.0, 1e6, 1e12];

#[test]
fn the_double_integrator_takes_the_same_iterations_to_the_same_cost_in_any_units() {
    for scheme in Scheme::ALL {
        for steps in [2, 10, 200] {
            let unit = rest_to_rest(scheme, steps, 1.0, 1.0).expect("the unit problem");
            let (j_unit, iterations) = (unit.cost(), unit.iterations());
            for horizon in HORIZONS {
                for x in DISPLACEMENTS {
                    let case = format!("{scheme} N = {steps}, T = {horizon:e}, x = {x:e}");
                    let sol = rest_to_rest(scheme, steps, horizon, x)
                        .unwrap_or_else(|e| panic!("{case}: {e}"));
                    let scaled = sol.cost() * horizon.powi(3) / (x * x);
                    assert!(
                        (scaled / j_unit - 1.0).abs() <= 1e-10,
                        "{case}: J T³/x² = {scaled} against {j_unit} at T = x = 1"
                    );
                    assert!(
                        sol.iterations().abs_diff(iterations) <= 1,
                        "{case}: {} iterations against {iterations}",
                        sol.iterations()
                    );
                    // The ends are met relative to the displacement, whatever its size.
                    let n = sol.steps();
                    assert!((sol.q(n)[0] - x).abs() <= 1e-12 * x, "{case}");
                    assert!(sol.v(n)[0].abs() * horizon <= 1e-10 * x, "{case}");
                }
            }
        }
    }
}

#[test]
fn the_schemes_exact_on_cubics_give_the_exact_cost_in_any_units() {
    // The optimal q is a cubic: the Galerkin schemes from quadratics on and the Lobatto
    // schemes from cubics on reproduce it, and J = 6x²/T³ to round-off.
    for scheme in [
        Scheme::Gauss2,
        Scheme::Gauss3,
        Scheme::Gauss4,
        Scheme::Lobatto4,
        Scheme::Lobatto5,
    ] {
        for horizon in HORIZONS {
            for x in DISPLACEMENTS {
                let sol = rest_to_rest(scheme, 10, horizon, x).expect("solves");
                let scaled = sol.cost() * horizon.powi(3) / (x * x);
                assert!(
                    (scaled / 6.0 - 1.0).abs() <= 1e-10,
                    "{scheme}, T = {horizon:e}, x = {x:e}: J T³/x² = {scaled}"
                );
            }
        }
    }
}

/// At N = 1000 the nodes carry `q ~ x` while the DEL rows balance second differences of size
/// `x/N²`: rounding each `q_k` to a double moves the controls by `ε N²` of themselves, so the
/// cost is known to `≈ 2εN² = 4.4e-10` (the unit problem is off by 1.6e-10, a scaled one by
/// 1.8e-10; `q_k` that happen to be exact doubles give 1e-15). Against the exact discrete cost
/// (midpoint: `6/(1 − N⁻²)`; Gauss4 reproduces the cubic: 6).
#[test]
fn a_thousand_steps_in_any_units() {
    let steps = 1000;
    let representation = 2.0 * f64::EPSILON * (steps * steps) as f64;
    let exact_midpoint = 6.0 / (1.0 - 1.0 / (steps * steps) as f64);
    for (scheme, exact) in [(Scheme::Midpoint, exact_midpoint), (Scheme::Gauss4, 6.0)] {
        let unit = rest_to_rest(scheme, steps, 1.0, 1.0).expect("the unit problem");
        let cases = [
            (1.0, 1.0),
            (1e-6, 1e12),
            (1e12, 1e-12),
            (1e-6, 1e-12),
            (1e12, 1e12),
        ];
        for (horizon, x) in cases {
            let sol = rest_to_rest(scheme, steps, horizon, x).expect("solves");
            let scaled = sol.cost() * horizon.powi(3) / (x * x);
            assert!(
                (scaled / exact - 1.0).abs() <= representation,
                "{scheme} T = {horizon:e}, x = {x:e}: J T³/x² = {scaled} against {exact}"
            );
            // Gauss4's floor at N = 1000 (3e-12) is above the tolerance: the steps taken
            // there are refinement in round-off noise, as many as the noise decides. The
            // iterations that do the work, from residuals above 1e-9, are the same.
            let working = |s: &Solution<1, 1>| {
                let history = &s.residual_history[..s.residual_history.len() - 1];
                history.iter().filter(|&&r| r > 1e-9).count()
            };
            assert_eq!(working(&sol), working(&unit), "{scheme} {horizon:e} {x:e}");
            assert!(
                sol.iterations() <= working(&sol) + 4,
                "{:?}",
                sol.residual_history
            );
        }
    }
}

/// The polar transfer r = 1 → 2 (φ(T) free) in units where lengths are `length` and times
/// `time` of the originals: μ' = μ L³/τ², and J' = J L²/τ³.
fn scaled_transfer(scheme: Scheme, length: f64, time: f64) -> Solution<2, 1> {
    let model = OrbitPolar {
        mu: length.powi(3) / (time * time),
    };
    let horizon = std::f64::consts::PI * 1.5_f64.powf(1.5);
    let fin = Final::fixed([2.0 * length, 0.0], [0.0, 2.0_f64.powf(-1.5) / time]).free_q(1);
    Problem::new(&model, horizon * time, 60)
        .scheme(scheme)
        .initial([length, 0.0], [0.0, 1.0 / time])
        .final_conditions(fin)
        .solve()
        .unwrap_or_else(|e| panic!("{scheme} L = {length:e}, τ = {time:e}: {e}"))
}

#[test]
fn the_polar_transfer_in_other_units_is_the_same_solve() {
    for scheme in [Scheme::Midpoint, Scheme::Lobatto3, Scheme::Gauss3] {
        let unit = scaled_transfer(scheme, 1.0, 1.0);
        for (length, time) in [(1e6, 1e3), (1e-6, 1e-3), (1e6, 1.0), (1.0, 1e3)] {
            let sol = scaled_transfer(scheme, length, time);
            let j = sol.cost() * time.powi(3) / (length * length);
            assert!(
                (j / unit.cost() - 1.0).abs() <= 1e-10,
                "{scheme} L = {length:e}, τ = {time:e}: J {j} against {}",
                unit.cost()
            );
            assert!(
                sol.iterations().abs_diff(unit.iterations()) <= 1,
                "{scheme} L = {length:e}, τ = {time:e}: {} iterations against {}",
                sol.iterations(),
                unit.iterations()
            );
        }
    }
}

#[test]
fn single_shooting_in_any_units() {
    let model = DoubleIntegrator::<1> {
        weight: 0.0,
        q_target: [0.0],
        v_target: [0.0],
    };
    let solve = |horizon: f64, x: f64| {
        Problem::new(&model, horizon, 20)
            .scheme(Scheme::Gauss2)
            .initial([0.0], [0.0])
            .final_conditions(Final::fixed([x], [0.0]))
            .solver()
            .solve_single_shooting()
    };
    let unit = solve(1.0, 1.0).expect("the unit problem");
    for horizon in HORIZONS {
        for x in DISPLACEMENTS {
            let case = format!("T = {horizon:e}, x = {x:e}");
            let sol = solve(horizon, x).unwrap_or_else(|e| panic!("{case}: {e}"));
            let scaled = sol.cost() * horizon.powi(3) / (x * x);
            assert!(
                (scaled / unit.cost() - 1.0).abs() <= 1e-10,
                "{case}: {scaled}"
            );
            assert!(sol.iterations().abs_diff(unit.iterations()) <= 1, "{case}");
            let n = sol.steps();
            assert!(
                (sol.q(n)[0] - x).abs() <= 1e-10 * x,
                "{case}: q(T) = {}",
                sol.q(n)[0]
            );
        }
    }
}
