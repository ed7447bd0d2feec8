//! Regression tests of contracts the runtime once broke: panics on edge cases, runaway
//! loops, convergence tests fooled by scale, unreadable errors.

use ocp::models::{DoubleIntegrator, OrbitPolar, OrbitTransfer};
use ocp::{
    ContinuationError, ContinuationOptions, Final, Flow, FullDiscretisation, Guess,
    MultipleShooting, Problem, Scheme, SolveError, State, Termination, Vector, continuation,
};

fn integrator1() -> DoubleIntegrator<1> {
    DoubleIntegrator {
        weight: 0.0,
        q_target: [0.0],
        v_target: [0.0],
    }
}

fn transfer() -> OrbitTransfer {
    OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    }
}

#[test]
fn shifting_a_workspace_by_the_whole_horizon_or_more_does_not_panic() {
    let model = integrator1();
    let problem = Problem::new(&model, 1.0, 4)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([1.0], [0.0]));
    let mut ws = FullDiscretisation::new(&problem);
    problem.solver().solve_in(&mut ws).unwrap();
    let last = ws.states()[4];
    for shift in [4, 5, 1000] {
        ws.shift_left(shift);
        assert!(ws.states().iter().all(|y| *y == last), "shift {shift}");
    }
    // And the workspace still solves.
    problem.solver().solve_in(&mut ws).unwrap();
}

#[test]
fn continuation_options_that_cannot_terminate_are_errors() {
    let solve = |_: f64, _: Option<&ocp::Solution<1, 1>>| {
        let model = integrator1();
        Problem::new(&model, 1.0, 4).initial([0.0], [0.0]).solve()
    };
    let base = ContinuationOptions::default();
    let bad = [
        ContinuationOptions {
            initial_step: 0.0,
            ..base
        },
        ContinuationOptions {
            min_step: 0.0,
            ..base
        },
        ContinuationOptions {
            min_step: -1.0,
            ..base
        },
        ContinuationOptions {
            shrink: 1.0,
            ..base
        },
        ContinuationOptions {
            shrink: f64::NAN,
            ..base
        },
        ContinuationOptions {
            growth: 0.5,
            ..base
        },
        ContinuationOptions {
            max_step: 0.0,
            ..base
        },
    ];
    for opts in bad {
        let err = continuation(0.0, 1.0, opts, solve, |_| {}).unwrap_err();
        assert!(
            matches!(err, ContinuationError::InvalidOptions { .. }),
            "{opts:?}: {err:?}"
        );
    }
    for to in [f64::NAN, f64::INFINITY] {
        let err = continuation(0.0, to, base, solve, |_| {}).unwrap_err();
        assert!(matches!(err, ContinuationError::InvalidOptions { .. }));
    }
    // A path longer than the stage limit stops with an error, not after hours.
    let opts = ContinuationOptions {
        initial_step: 1.0,
        growth: 1.0,
        max_step: 1.0,
        max_stages: 5,
        ..base
    };
    let err = continuation(0.0, 100.0, opts, solve, |_| {}).unwrap_err();
    assert!(matches!(
        err,
        ContinuationError::TooManyStages { stages: 5, .. }
    ));
}

#[test]
fn an_out_of_range_final_component_is_an_invalid_problem() {
    let model = DoubleIntegrator {
        weight: 0.0,
        q_target: [0.0; 2],
        v_target: [0.0; 2],
    };
    for fin in [
        Final::fixed([1.0, 1.0], [0.0, 0.0]).free_q(5),
        Final::free().fix_v(2, 1.0),
    ] {
        let err = Problem::new(&model, 1.0, 10)
            .initial([0.0, 0.0], [0.0, 0.0])
            .final_conditions(fin)
            .solve()
            .unwrap_err();
        match err {
            SolveError::InvalidProblem { reason } => assert!(reason.contains("index"), "{reason}"),
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn an_empty_solution_answers_without_panicking() {
    let model = integrator1();
    let mut sol = (Problem::new(&model, 1.0, 4).initial([0.0], [0.0]).solve()).unwrap();
    sol.states.clear();
    assert_eq!(sol.steps(), 0);
    assert_eq!(sol.state_at(0.5), State::zeros());
    assert!(!sol.to_csv().is_empty());
}

#[test]
fn the_debug_of_a_failure_prints_the_size_of_the_iterate_not_its_numbers() {
    let model = OrbitPolar { mu: 1.0 };
    let err = transfer()
        .polar_problem(&model, 2000)
        .solver()
        .max_iterations(1)
        .solve()
        .unwrap_err();
    let text = format!("{err:?}");
    assert!(text.len() < 200, "{} bytes: {text}", text.len());
    assert!(text.contains("len: 8004"), "{text}");
    let SolveError::NotConverged { last_iterate, .. } = err else {
        panic!()
    };
    assert_eq!(last_iterate.values().len(), 8004);
}

#[test]
fn fine_grids_converge_at_the_round_off_floor() {
    // At N = 100 000 the attainable residual (ε‖y‖/h) is above the default tolerance.
    let model = integrator1();
    let sol = Problem::new(&model, 1.0, 100_000)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([1.0], [0.0]))
        .solve()
        .unwrap();
    eprintln!(
        "double integrator N = 1e5: {} iterations, residual {:e}, {:?}",
        sol.iterations(),
        sol.residual(),
        sol.termination()
    );
    assert!((sol.cost() - 6.0).abs() < 1e-6, "{}", sol.cost());
    let model = OrbitPolar { mu: 1.0 };
    let sol = transfer().polar_problem(&model, 100_000).solve().unwrap();
    eprintln!(
        "polar N = 1e5: {} iterations, residual {:e}, {:?}",
        sol.iterations(),
        sol.residual(),
        sol.termination()
    );
    assert!(
        (sol.cost() - 0.0378533826489849).abs() < 1e-8,
        "{}",
        sol.cost()
    );
}

#[test]
fn the_convergence_test_is_invariant_to_an_offset_of_a_cyclic_coordinate() {
    let model = OrbitPolar { mu: 1.0 };
    let t = transfer();
    let plain = t.polar_problem(&model, 400).solve().unwrap();
    for offset in [1e6, 1e11] {
        let shifted = Problem::new(&model, t.horizon(), 400)
            .initial([1.0, offset], [0.0, 1.0])
            .final_conditions(Final::fixed([2.0, 0.0], [0.0, 2.0f64.powf(-1.5)]).free_q(1))
            .solve()
            .unwrap();
        let rel = (shifted.cost() - plain.cost()).abs() / plain.cost();
        eprintln!(
            "φ(0) = {offset:e}: J = {} ({rel:.1e} from {}), {} iterations, {:?}",
            shifted.cost(),
            plain.cost(),
            shifted.iterations(),
            shifted.termination()
        );
        // At φ = 1e11 the angle itself is resolved only to 1.5e-5.
        assert!(rel < if offset > 1e10 { 1e-3 } else { 1e-8 }, "{rel:e}");
    }
}

#[test]
fn the_convergence_test_is_invariant_to_an_offset_of_a_decoupled_coordinate() {
    let model = DoubleIntegrator {
        weight: 0.0,
        q_target: [0.0; 2],
        v_target: [0.0; 2],
    };
    let solve = |offset: f64| {
        Problem::new(&model, 1.0, 50)
            .initial([0.0, offset], [0.0, 0.0])
            .final_conditions(Final::fixed([1.0, offset], [0.0, 0.0]))
            .solve()
            .unwrap()
    };
    let (plain, shifted) = (solve(0.0), solve(1e10));
    assert!(plain.iterations() >= 1 && shifted.iterations() >= 1);
    assert!(
        (shifted.cost() - plain.cost()).abs() < 1e-9 * plain.cost(),
        "{} vs {}",
        shifted.cost(),
        plain.cost()
    );
}

#[test]
fn degenerate_horizons_and_steps_are_errors_not_answers() {
    let model = OrbitPolar { mu: 1.0 };
    // Single shooting on T = 1e-6 cannot reach r = 2: it must not claim it did.
    let t = transfer();
    let tiny = Problem::new(&model, 1e-6, 20)
        .initial([1.0, 0.0], [0.0, 1.0])
        .final_conditions(Final::fixed([1.5, 0.5], [0.0, 0.0]));
    if let Ok(sol) = tiny.solver().solve_single_shooting() {
        let n = sol.steps();
        assert!(
            (sol.q(n) - Vector::from([1.5, 0.5])).amax() < 1e-6,
            "{:?}",
            sol.q(n)
        );
    }
    // A flow step far below the resolution of y.
    let flow = Flow::new(&model, Scheme::Midpoint, 1e-300);
    let y = State::new(Vector::from([1.0, 0.0]), Vector::from([0.1, 0.2]));
    let p = State::new(Vector::from([0.3, 0.1]), Vector::from([0.0, -1.0]));
    assert!(flow.step(0, &y, &p).is_err());
    // Finite inputs with an infinite cost.
    let huge = Problem::new(&model, t.horizon(), 50)
        .initial([1.0, 0.0], [0.0, 1e154])
        .final_conditions(Final::fixed([2.0, 0.0], [0.0, 0.35]).free_q(1))
        .solve();
    if let Ok(sol) = huge {
        assert!(sol.cost().is_finite());
    }
}

#[test]
fn a_warm_started_solve_that_is_converged_takes_no_iteration() {
    let model = OrbitPolar { mu: 1.0 };
    let problem = transfer().polar_problem(&model, 100);
    let sol = problem.solve().unwrap();
    assert_eq!(sol.termination(), Termination::Tolerance);
    let again = problem
        .solver()
        .initial_guess(Guess::Solution(&sol))
        .solve()
        .unwrap();
    assert_eq!(again.iterations(), 0);
}

#[test]
fn problems_and_workspaces_are_send() {
    fn send<T: Send>(_: &T) {}
    let model = OrbitPolar { mu: 1.0 };
    let problem = transfer().polar_problem(&model, 10);
    send(&problem);
    send(&FullDiscretisation::new(&problem));
    send(&MultipleShooting::new(&problem, 2));
    send(&ocp::SingleShooting::new(&problem));
    let mut seen = 0;
    let mut observer = |_: &ocp::IterationReport| seen += 1;
    let solve = problem.solver().on_iteration(&mut observer);
    send(&solve);
    // Independent solves on threads.
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..2)
            .map(|_| s.spawn(|| problem.solve().map(|sol| sol.cost())))
            .collect();
        for h in handles {
            assert!(h.join().unwrap().is_ok());
        }
    });
}

/// The largest model the macro accepts (d = 10, m = 10) solves with every scheme and driver on
/// a thread with the default 2 MiB stack: the fixed-size blocks of a step, the higher-order
/// stage systems included, fit (unoptimised, the deepest case needs about 1.8 MiB).
mod largest_model {
    use ocp::prelude::*;

    pub struct Ten;

    #[ocp_system]
    impl Ten {
        fn drift<S: Scalar>(&self, q: [S; 10], _v: [S; 10]) -> [S; 10] {
            let mut f = [S::zero(); 10];
            for i in 0..10 {
                f[i] = -q[i];
            }
            f
        }

        fn anchor<S: Scalar>(&self, _q: [S; 10]) -> [[S; 10]; 10] {
            let mut r = [[S::zero(); 10]; 10];
            for i in 0..10 {
                r[i][i] = S::one();
            }
            r
        }
    }
}

#[test]
fn the_largest_model_solves_on_a_default_thread_stack() {
    for scheme in [
        Scheme::Midpoint,
        Scheme::Gauss2,
        Scheme::Gauss4,
        Scheme::Lobatto5,
    ] {
        let costs = std::thread::Builder::new()
            .stack_size(2 << 20)
            .spawn(move || {
                let model = largest_model::Ten;
                let problem = Problem::new(&model, 1.0, 10)
                    .initial([1.0; 10], [0.0; 10])
                    .final_conditions(Final::fixed([0.0; 10], [0.0; 10]))
                    .scheme(scheme);
                [
                    problem.solve().map(|s| s.cost()),
                    problem.solver().solve_single_shooting().map(|s| s.cost()),
                    problem
                        .solver()
                        .solve_multiple_shooting(3)
                        .map(|s| s.cost()),
                ]
            })
            .unwrap()
            .join()
            .unwrap();
        let full = costs[0].clone().unwrap();
        for c in &costs[1..] {
            assert!(
                (c.clone().unwrap() - full).abs() < 1e-9 * full,
                "{scheme}: {costs:?}"
            );
        }
    }
}

/// The node and control times end at T exactly (no node past the horizon), and the dense
/// output at `t = NaN` is NaN, not the state at t = 0.
#[test]
fn times_end_at_the_horizon_and_nan_times_give_nan() {
    let model = integrator1();
    for (horizon, steps) in [(0.1, 3), (1.0 / 3.0, 7), (7.3, 11), (1e-3, 9)] {
        for scheme in [Scheme::Trapezoidal, Scheme::Lobatto3, Scheme::Gauss2] {
            let sol = Problem::new(&model, horizon, steps)
                .scheme(scheme)
                .initial([0.0], [0.0])
                .final_conditions(Final::fixed([1.0], [0.0]))
                .solve()
                .unwrap();
            assert_eq!(
                *sol.times.last().unwrap(),
                horizon,
                "{scheme} T = {horizon}"
            );
            assert!(
                sol.control_times
                    .iter()
                    .all(|&t| (0.0..=horizon).contains(&t))
            );
            if scheme != Scheme::Gauss2 {
                // The last quadrature node of a Lobatto scheme is the end of the last step.
                assert_eq!(*sol.control_times.last().unwrap(), horizon);
            }
            assert!(sol.q_at(f64::NAN)[0].is_nan() && sol.u_at(f64::NAN)[0].is_nan());
            assert!(sol.state_at(f64::NAN).q[0].is_nan() && sol.v_at(f64::NAN)[0].is_nan());
        }
    }
}

/// `q̈ = √(T − t) + u`: a model defined only on `[0, T]` (NaN past it).
pub struct EndsAtTheHorizon {
    pub end: f64,
}

#[ocp::ocp_system]
impl EndsAtTheHorizon {
    fn drift<S: ocp::Scalar>(&self, t: S, _q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [(self.end - t).sqrt()]
    }
    fn anchor<S: ocp::Scalar>(&self, _t: S, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
}

/// The grid ends at T exactly: no quadrature node, guess, simulation or replay step evaluates
/// the model past it, whatever T/N rounds to, for every scheme and driver.
#[test]
fn a_model_defined_only_up_to_the_horizon_solves_on_every_grid() {
    // Grids where `(N − 1)h + h` or `N h` rounds past T.
    for (end, steps) in [
        (1.0 / 3.0, 6),
        (1.3, 6),
        (7.3, 7),
        (0.9, 7),
        (0.3, 10),
        (0.1, 11),
    ] {
        let model = EndsAtTheHorizon { end };
        let path = |t: f64| [t / end];
        for scheme in Scheme::ALL {
            let problem = Problem::new(&model, end, steps)
                .scheme(scheme)
                .initial([0.0], [0.0])
                .final_conditions(Final::fixed([1.0], [0.0]));
            let case = format!("{scheme} T = {end}, N = {steps}");
            let sol = problem.solve().unwrap_or_else(|e| panic!("{case}: {e}"));
            assert!(sol.cost().is_finite() && sol.hamiltonian.iter().all(|h| h.is_finite()));
            let from_path = problem.solver().initial_guess(Guess::path(&path)).solve();
            let from_path = from_path.unwrap_or_else(|e| panic!("{case}, path: {e}"));
            assert!(
                (from_path.cost() - sol.cost()).abs() <= 1e-9 * sol.cost(),
                "{case}"
            );
            let shooting = problem
                .solver()
                .solve_in(&mut MultipleShooting::new(&problem, 2));
            shooting.unwrap_or_else(|e| panic!("{case}, multiple shooting: {e}"));
            for replay_steps in [1, 7, 64] {
                let (miss_q, _) = sol
                    .replay(&model, replay_steps)
                    .unwrap_or_else(|e| panic!("{case}, replay {replay_steps}: {e}"));
                assert!(miss_q.is_finite(), "{case}");
            }
        }
    }
}

/// Sizes beyond what memory allows are typed errors before anything is allocated: a grid of
/// more than `MAX_STEPS` steps (its workspace is laid out as one step), a batch stack below
/// `Batch::MIN_STACK_SIZE` (a worker that overflows its stack aborts the process).
#[test]
fn sizes_beyond_memory_are_errors_before_allocating() {
    let model = integrator1();
    for steps in [ocp::MAX_STEPS + 1, usize::MAX / 2, usize::MAX] {
        let problem = Problem::new(&model, 1.0, steps)
            .initial([0.0], [0.0])
            .final_conditions(Final::fixed([1.0], [0.0]));
        assert!(
            matches!(problem.solve(), Err(SolveError::InvalidProblem { .. })),
            "N = {steps}"
        );
        let mut ws = FullDiscretisation::new(&problem);
        let out = problem.solver().solve_in(&mut ws);
        assert!(matches!(out, Err(SolveError::InvalidProblem { .. })));
    }
    let jobs = [1.0, 2.0];
    for bytes in [0, 1, ocp::Batch::MIN_STACK_SIZE - 1] {
        let results = ocp::Batch::new(2).stack_size(bytes).solve(&jobs, |&&x| {
            Problem::new(&model, 1.0, 10)
                .initial([0.0], [0.0])
                .final_conditions(Final::fixed([x], [0.0]))
        });
        assert!(
            results
                .iter()
                .all(|r| matches!(r, Err(SolveError::InvalidProblem { .. }))),
            "stack {bytes}"
        );
    }
}

/// Errors that name the cause: a NaN in a path guess is a bad guess (not a non-finite residual
/// at node 0), and a multi-start keeps every guess's own error.
#[test]
fn a_bad_guess_and_a_failed_multi_start_say_why() {
    let model = integrator1();
    let problem = || {
        Problem::new(&model, 1.0, 10)
            .initial([0.0], [0.0])
            .final_conditions(Final::fixed([1.0], [0.0]))
    };
    let nan_path = |t: f64| [if t > 0.5 { f64::NAN } else { t }];
    let out = problem()
        .solver()
        .initial_guess(Guess::path(&nan_path))
        .solve();
    match out {
        Err(SolveError::InvalidProblem { reason }) => assert!(reason.contains("path"), "{reason}"),
        other => panic!("{other:?}"),
    }
    // An invalid problem: every guess fails with that problem's error, kept with its index.
    let good_path = |t: f64| [t];
    let guesses = [
        Guess::Interpolate,
        Guess::path(&good_path),
        Guess::path(&nan_path),
    ];
    let invalid = ocp::Batch::new(1).multi_start(
        || problem().final_conditions(Final::fixed([f64::NAN], [0.0])),
        &guesses,
    );
    assert!(invalid.best.is_none() && invalid.extremals.is_empty());
    assert_eq!(invalid.failures.len(), 3);
    for (i, failed) in invalid.failures.iter().enumerate() {
        assert_eq!(failed.guess, i);
        assert!(
            matches!(failed.error, SolveError::InvalidProblem { .. }),
            "{failed:?}"
        );
    }
    // A valid problem: the bad guess alone fails, with its own reason.
    let valid = ocp::Batch::new(2).multi_start(problem, &guesses);
    assert_eq!(valid.failures.len(), 1);
    assert_eq!(valid.failures[0].guess, 2);
    assert!(matches!(
        valid.failures[0].error,
        SolveError::InvalidProblem { .. }
    ));
    assert_eq!(valid.extremals.len(), 1);
    assert_eq!(valid.extremals[0].count, 2);
}

/// A `Solution` whose public fields were trimmed by its user still answers without a panic:
/// its CSV and JSON, its dense output, and a single-shooting solve started from it.
#[test]
fn a_trimmed_solution_answers_without_panicking() {
    let model = integrator1();
    let problem = Problem::new(&model, 1.0, 10)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([1.0], [0.0]));
    let sol = problem.solve().unwrap();
    let trims: [fn(&mut ocp::Solution<1, 1>); 5] = [
        |s| s.momenta.clear(),
        |s| s.controls.truncate(1),
        |s| s.times.truncate(2),
        |s| s.hamiltonian.clear(),
        |s| {
            s.states.truncate(3);
            s.control_times.clear();
        },
    ];
    for (i, trim) in trims.iter().enumerate() {
        let mut t = sol.clone();
        trim(&mut t);
        let _ = t.to_csv();
        #[cfg(feature = "std")]
        let _ = t.to_json();
        let _ = (t.q_at(0.5), t.u_at(0.5), t.v_at(0.5), t.lam_at(0.5));
        let _ = format!("{t:?}");
        let mut shooting = problem.solver().initial_guess(Guess::Solution(&t));
        let out = shooting.solve_in(&mut ocp::SingleShooting::new(&problem));
        assert!(
            out.is_ok() || matches!(out, Err(SolveError::InvalidProblem { .. })),
            "trim {i}: {out:?}"
        );
    }
}

#[test]
fn a_non_finite_start_or_cost_is_an_error_on_every_route() {
    // The flow from a NaN start, even with no step to take.
    let model = OrbitPolar { mu: 1.0 };
    let flow = Flow::new(&model, Scheme::Midpoint, 0.1);
    let y = State::new(Vector::from([f64::NAN, 0.0]), Vector::from([0.1, 0.2]));
    let p = State::new(Vector::from([0.3, 0.1]), Vector::from([0.0, -1.0]));
    for steps in [0, 3] {
        let err = flow.integrate(y, p, steps, |_, _, _| {}).unwrap_err();
        assert!(matches!(err, SolveError::InvalidProblem { .. }), "{err:?}");
    }
    // Targets so far off that the cost overflows: solve() and a workspace (cold and warm
    // after a shift) give the same error.
    let far = DoubleIntegrator {
        weight: 1.0,
        q_target: [1e300],
        v_target: [0.0],
    };
    let problem = Problem::new(&far, 1.0, 10).initial([0.0], [0.0]);
    let overflow = |r: &SolveError| matches!(r, SolveError::NonFiniteCost { cost, .. } if *cost == f64::INFINITY);
    assert!(overflow(&problem.solve().unwrap_err()));
    let mut ws = FullDiscretisation::new(&problem);
    assert!(overflow(&problem.solver().solve_in(&mut ws).unwrap_err()));
    ws.shift_left(3);
    assert!(overflow(
        &problem.solver().warm_start_in(&mut ws).unwrap_err()
    ));
}

#[test]
fn multiple_shooting_on_one_step_segments_from_a_noisy_guess_ends() {
    // 5 000 one-step segments from a guess with O(1) noise at every node: a typed error or a
    // solution, after a bounded number of iterations.
    let model = OrbitPolar { mu: 1.0 };
    let problem = Problem::new(&model, 3.0, 5000)
        .initial([1.0, 0.0], [0.0, 1.0])
        .final_conditions(Final::fixed([1.5, 1.0], [0.0, 0.5]));
    let noisy = |t: f64| {
        let s = (t * 1.29898e4).sin() * 43758.5453;
        let n = s - s.floor() - 0.5;
        [1.0 + t / 6.0 + n, t / 3.0 + n]
    };
    match problem
        .solver()
        .initial_guess(Guess::path(&noisy))
        .solve_multiple_shooting(5000)
    {
        Ok(sol) => assert!((sol.q(5000) - Vector::from([1.5, 1.0])).amax() < 1e-9),
        Err(err) => assert!(!matches!(err, SolveError::InvalidProblem { .. }), "{err:?}"),
    }
}

#[test]
fn node_times_that_are_not_a_grid_are_errors() {
    let model = integrator1();
    let base = Problem::new(&model, 1.0, 4)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([1.0], [0.0]));
    let bad: [&[f64]; 5] = [
        &[],
        &[0.0],
        &[0.1, 0.5, 1.0],
        &[0.0, 0.5, 0.5, 1.0],
        &[0.0, f64::NAN, 1.0],
    ];
    for nodes in bad {
        let err = base.node_times(nodes).solve().unwrap_err();
        assert!(
            matches!(err, SolveError::InvalidProblem { .. }),
            "{nodes:?}: {err:?}"
        );
    }
    // Shooting and a free final time need a uniform grid.
    let nodes = [0.0, 0.1, 0.5, 1.0];
    let graded = base.node_times(&nodes);
    assert!(graded.solve().is_ok());
    for err in [
        graded.solver().solve_single_shooting().unwrap_err(),
        graded.solver().solve_multiple_shooting(2).unwrap_err(),
        graded.free_final_time(1.0).solve().unwrap_err(),
    ] {
        assert!(matches!(err, SolveError::InvalidProblem { .. }), "{err:?}");
    }
}
