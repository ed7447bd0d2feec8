//! Starts other than the default guess: a path of q alone and the inverse-dynamics costate,
//! and the fallbacks of `Solve::solve` (against plain Newton and against continuation).

use std::f64::consts::PI;

use ocp::models::{DoubleIntegrator, OrbitTransfer};
use ocp::prelude::*;
use ocp::{ContinuationOptions, Final, Guess, Problem, SolveError, Start, continuation};

/// A torque-driven pendulum `q̈ = −sin q + u`.
pub struct Pendulum;

#[ocp_system]
impl Pendulum {
    fn drift<S: Scalar>(&self, q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [-q[0].sin()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
}

/// The guess itself, as the last iterate of a solve allowed no iteration: `(q_k, λ_k)`.
fn guess_nodes(solve: ocp::Solver<'_, DoubleIntegrator<1>, 1, 1>) -> Vec<(f64, f64)> {
    match solve.max_iterations(0).solve() {
        Err(SolveError::NotConverged { last_iterate, .. }) => last_iterate
            .values()
            .chunks(2)
            .map(|c| (c[0], c[1]))
            .collect(),
        other => panic!("expected the guess back, got {other:?}"),
    }
}

#[test]
fn inverse_dynamics_gives_the_costate_of_the_path() {
    // q̈ = u from rest at 0 to rest at 1 in T = 1: q = 3t² − 2t³, λ = u = 6 − 12t.
    let model = DoubleIntegrator {
        weight: 0.0,
        q_target: [0.0],
        v_target: [0.0],
    };
    let n = 20;
    let problem = Problem::new(&model, 1.0, n)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([1.0], [0.0]));
    let path = |t: f64| [t * t * (3.0 - 2.0 * t)];
    for (name, guess, tol) in [
        ("interpolant", Guess::InverseDynamics, 1e-12),
        ("path", Guess::path(&path), 1e-6),
    ] {
        let nodes = guess_nodes(problem.solver().initial_guess(guess));
        for (k, (q, lam)) in nodes.iter().enumerate() {
            let t = k as f64 / n as f64;
            assert!((q - path(t)[0]).abs() < 1e-14, "{name}: q at {t}");
            assert!(
                (lam - (6.0 - 12.0 * t)).abs() < tol,
                "{name}: λ at {t}: {lam}"
            );
        }
    }
    // The default guess keeps λ = 0.
    let nodes = guess_nodes(problem.solver());
    assert!(nodes.iter().all(|&(_, lam)| lam == 0.0));
    // From the exact costate Newton has less to do.
    let from_zero = problem.solve().expect("from λ = 0");
    let from_costate = problem
        .solver()
        .initial_guess(Guess::InverseDynamics)
        .solve();
    let from_costate = from_costate.expect("from the costate");
    assert!(from_costate.iterations() <= from_zero.iterations());
    assert!((from_costate.cost() - from_zero.cost()).abs() < 1e-12);
}

#[test]
fn a_failed_default_start_falls_back_to_a_certified_minimum() {
    // Three half-turns in a long horizon: plain Newton from the default guess wanders
    // among the many extremals and does not converge.
    let model = Pendulum;
    let problem = Problem::new(&model, 30.0, 200)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([3.0 * PI], [0.0]));
    let plain = problem.solver().fallbacks(false).solve();
    assert!(
        matches!(plain, Err(SolveError::NotConverged { .. })),
        "{plain:?}"
    );
    let sol = problem.solve().expect("a fallback converges");
    assert_ne!(sol.start, Start::Guess);
    assert!(sol.failed_iterations > 0);
    assert!(sol.certificate().is_minimum());
    // The same answer as that attempt on its own.
    let direct = match sol.start {
        Start::InertiaControl => problem.solver().inertia_control(true),
        Start::InverseDynamics { inertia_control } => problem
            .solver()
            .initial_guess(Guess::InverseDynamics)
            .inertia_control(inertia_control),
        other => panic!("{other:?}"),
    };
    let direct = direct.fallbacks(false).solve().expect("direct");
    assert!((direct.cost() - sol.cost()).abs() < 1e-14);
}

#[test]
fn inertia_control_leaves_a_saddle_for_a_minimum_and_changes_nothing_at_a_minimum() {
    let model = Pendulum;
    let n = 100;
    let problem = Problem::new(&model, 6.0, n)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([PI], [0.0]));
    // A guess from which plain Newton ends at a saddle (the mountain pass between two
    // minima), from the family q = πs + a sin(kπs), λ = 0.
    let guess = |k: f64, a: f64| {
        let guess = (0..=n).map(|i| {
            let s = i as f64 / n as f64;
            let q = PI * s + a * (k * PI * s).sin();
            ocp::State::new(ocp::Vector::from([q]), ocp::Vector::zeros())
        });
        Guess::States(guess.collect())
    };
    let family = (1..=4).flat_map(|k| [-2.0, -1.0, 1.0, 2.0].map(|a| (k as f64, a)));
    let (plain, (k, a)) = family
        .filter_map(|(k, a)| {
            let plain = problem
                .solver()
                .initial_guess(guess(k, a))
                .fallbacks(false)
                .solve();
            plain.ok().map(|sol| (sol, (k, a)))
        })
        .find(|(sol, _)| matches!(sol.certificate().extremal, ocp::Extremal::Saddle { .. }))
        .expect("a guess that leads plain Newton to a saddle");
    let saddle_guess = || guess(k, a);
    let sol = problem
        .solver()
        .initial_guess(saddle_guess())
        .solve()
        .expect("default");
    assert!(sol.certificate().is_minimum(), "{:?}", sol.certificate());
    assert!(sol.cost() < plain.cost());
    // Where the Hessian has the inertia of a minimum all along, the steps are plain Newton.
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let polar = transfer.polar_model();
    for scheme in [Scheme::Midpoint, Scheme::Gauss3] {
        let problem = transfer.polar_problem(&polar, 200).scheme(scheme);
        let plain = problem.solver().fallbacks(false).solve().expect("plain");
        let controlled = problem
            .solver()
            .inertia_control(true)
            .solve()
            .expect("controlled");
        assert_eq!(plain.iterations(), controlled.iterations());
        assert!((plain.cost() - controlled.cost()).abs() < 1e-15);
    }
}

#[test]
fn the_fallbacks_reach_the_transfer_continuation_reaches() {
    let (n, r_target) = (200, 4.0);
    let transfer = OrbitTransfer {
        r_target,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    let problem = transfer.polar_problem(&model, n);
    assert!(problem.solver().fallbacks(false).solve().is_err());
    let sol = problem.solve().expect("a fallback");
    assert_ne!(sol.start, Start::Guess);
    assert!(sol.certificate().is_minimum());
    // Continuation in r_T from the transfer that converges from the default guess.
    let path = continuation(
        2.0,
        r_target,
        ContinuationOptions::default(),
        |r, previous: Option<&Solution<2, 1>>| {
            let transfer = OrbitTransfer {
                r_target: r,
                revolutions: 0.5,
            };
            let problem = transfer.polar_problem(&model, n);
            match previous {
                Some(sol) => problem.solver().initial_guess(Guess::Solution(sol)).solve(),
                None => problem.solve(),
            }
        },
        |_| {},
    )
    .expect("continuation");
    assert!(
        (sol.cost() - path.cost()).abs() < 1e-10,
        "{} vs {}",
        sol.cost(),
        path.cost()
    );
}

#[test]
fn multi_start_returns_the_best_certified_minimum_whatever_the_threads() {
    let model = Pendulum;
    let n = 60;
    let problem = Problem::new(&model, 10.0, n)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([PI], [0.0]));
    let guesses: Vec<Guess<'_, 1, 1>> = (1..=3)
        .flat_map(|k| [-2.0, -1.0, 1.0, 2.0].map(|a| (k, a)))
        .map(|(k, a)| {
            let states = (0..=n).map(|i| {
                let s = i as f64 / n as f64;
                let q = PI * s + a * (k as f64 * PI * s).sin();
                ocp::State::new(ocp::Vector::from([q]), ocp::Vector::zeros())
            });
            Guess::States(states.collect())
        })
        .collect();
    let one = ocp::Batch::new(1).multi_start(|| problem, &guesses);
    let two = ocp::Batch::new(2).multi_start(|| problem, &guesses);
    assert_eq!(one.extremals, two.extremals);
    assert!(one.extremals.len() >= 2, "{:?}", one.extremals);
    let total: usize = one.extremals.iter().map(|e| e.count).sum();
    assert_eq!(total + one.failures.len(), guesses.len());
    let best = one.best.expect("a solution");
    assert!(best.certificate().is_minimum());
    // The least cost among the certified minima found, and each one reproducible alone.
    let least = one
        .extremals
        .iter()
        .filter(|e| e.extremal == ocp::Extremal::Minimum)
        .map(|e| e.cost)
        .fold(f64::INFINITY, f64::min);
    assert!((best.cost() - least).abs() <= 1e-8 * least);
    for e in &one.extremals {
        let alone = problem
            .solver()
            .initial_guess(guesses[e.first_guess].clone())
            .solve();
        assert_eq!(alone.expect("reproducible").cost(), e.cost);
    }
}

/// Orbit raising by a terminal penalty in polar coordinates, `q = (r, φ)`: the final state
/// free, `φ_T = ½ w [(r − r_T)² + ṙ² + (φ̇ − r_T^{−3/2})²]` (μ = 1).
pub struct PenaltyRaise {
    weight: f64,
    r_target: f64,
}

#[ocp_system]
impl PenaltyRaise {
    fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        let [r, _] = q;
        let [rd, phid] = v;
        [r * phid * phid - 1.0 / (r * r), -2.0 * rd * phid / r]
    }
    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        [[S::zero()], [q[0].recip()]]
    }
    fn terminal<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> S {
        let dr = q[0] - self.r_target;
        let dw = v[1] - self.r_target.powf(-1.5);
        0.5 * self.weight * (dr * dr + v[0] * v[0] + dw * dw)
    }
}

#[test]
fn a_terminal_penalty_on_a_free_final_state_is_followed_from_the_free_motion() {
    // Against the same transfer with the final orbit imposed exactly (free angle): a penalty
    // solution costs less (the exact one is admissible with φ = 0) and tends to it as w grows.
    for (revolutions, weight) in [(0.5, 1000.0), (1.5, 100.0)] {
        let transfer = OrbitTransfer {
            r_target: 2.0,
            revolutions,
        };
        let steps = (200.0 * revolutions) as usize;
        let polar = transfer.polar_model();
        let exact = transfer
            .polar_problem(&polar, steps)
            .solve()
            .unwrap()
            .cost();
        let model = PenaltyRaise {
            weight,
            r_target: 2.0,
        };
        let problem = Problem::new(&model, transfer.horizon(), steps)
            .initial([1.0, 0.0], [0.0, 1.0])
            .final_conditions(Final::free());
        let sol = problem.solve().unwrap();
        let case = format!("{revolutions} revolutions, w = {weight}");
        assert!(sol.certificate().is_minimum(), "{case}");
        assert!(
            sol.cost() < exact && sol.cost() > exact * (1.0 - 1e-2),
            "{case}: {} against {exact}",
            sol.cost()
        );
        assert!(
            matches!(sol.start, Start::TerminalWeightPath { .. }),
            "{case}: {:?}",
            sol.start
        );
        // What the other starts reached is reported, and is worse by far.
        assert!(!sol.other_extremals.is_empty(), "{case}");
        for other in &sol.other_extremals {
            assert!(other.cost > 10.0 * sol.cost(), "{case}: {other:?}");
        }
        // Plain Newton from the default guess does not find it.
        match problem.solver().fallbacks(false).solve() {
            Ok(plain) => assert!(plain.cost() > 10.0 * sol.cost(), "{case}"),
            Err(e) => assert!(
                matches!(e, SolveError::NotConverged { .. }),
                "{case}: {e:?}"
            ),
        }
    }
}

#[test]
fn a_convex_problem_with_a_free_final_state_reports_one_extremal() {
    // q̈ = u with φ = ½|q − 1|² + ½|q̇|²: one extremal, reached from the guess and again at
    // the end of the terminal-weight path (counted once).
    let model = DoubleIntegrator {
        weight: 1.0,
        q_target: [1.0],
        v_target: [0.0],
    };
    let sol = Problem::new(&model, 1.0, 100)
        .initial([0.0], [0.0])
        .solve()
        .unwrap();
    assert_eq!(sol.start, Start::Guess);
    assert!(sol.other_extremals.is_empty());
    assert!(sol.failed_iterations > 0, "the path was followed");
}
