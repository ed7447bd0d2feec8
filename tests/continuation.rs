//! Continuation: step-size control on failure, and a multi-revolution orbital transfer
//! reached from the Hohmann time.

use ocp::models::{OrbitPolar, OrbitTransfer};
use ocp::prelude::*;
use ocp::{ContinuationError, ContinuationOptions, Stage, continuation};

#[test]
fn the_step_shrinks_after_a_failure_and_grows_after_a_success() {
    // A "solver" that only succeeds within 0.3 of the last solution it was given.
    let model = OrbitPolar { mu: 1.0 };
    let transfer = OrbitTransfer {
        r_target: 1.5,
        revolutions: 0.5,
    };
    let base = transfer.polar_problem(&model, 20).solve().unwrap();
    let mut last = 0.0;
    let solve = |s: f64, prev: Option<&Solution<2, 1>>| {
        if prev.is_some() && (s - last) > 0.3 {
            return Err(SolveError::NotConverged {
                iterations: 1,
                residual: 1.0,
                last_iterate: Default::default(),
            });
        }
        last = s;
        Ok(base.clone())
    };
    let mut stages: Vec<Stage> = Vec::new();
    let opts = ContinuationOptions {
        initial_step: 0.5,
        growth: 2.0,
        ..Default::default()
    };
    continuation(0.0, 1.0, opts, solve, |s| stages.push(s.clone())).unwrap();
    let tried: Vec<(f64, bool)> = stages
        .iter()
        .map(|s| (s.parameter, s.outcome.is_ok()))
        .collect();
    assert_eq!(
        tried,
        vec![
            (0.0, true),
            (0.5, false),
            (0.25, true),
            (0.75, false),
            (0.5, true),
            (1.0, false),
            (0.75, true),
            (1.0, true)
        ]
    );

    // Below the minimum step it gives up, with where it got to.
    let never = |s: f64, prev: Option<&Solution<2, 1>>| {
        if prev.is_some() {
            Err(SolveError::NotConverged {
                iterations: 1,
                residual: s,
                last_iterate: Default::default(),
            })
        } else {
            Ok(base.clone())
        }
    };
    let opts = ContinuationOptions {
        min_step: 0.1,
        ..Default::default()
    };
    match continuation(0.0, 1.0, opts, never, |_| {}).unwrap_err() {
        ContinuationError::Stalled {
            reached, min_step, ..
        } => assert_eq!((reached, min_step), (0.0, 0.1)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn continuation_in_the_number_of_revolutions() {
    let model = OrbitPolar { mu: 1.0 };
    let steps = 400;
    let solve = |d: f64, prev: Option<&Solution<2, 1>>| {
        let transfer = OrbitTransfer {
            r_target: 2.0,
            revolutions: d,
        };
        transfer
            .polar_problem(&model, steps)
            .solver()
            .initial_guess(prev.map_or(Guess::Interpolate, Guess::Solution))
            .solve()
    };
    let sol = continuation(0.5, 1.5, ContinuationOptions::default(), solve, |_| {}).unwrap();
    // The end point is a converged solution of the d = 1.5 problem: re-solving from it takes
    // no further iteration, and it conserves the rotation momentum at I = 0.
    let check = solve(1.5, Some(&sol)).unwrap();
    assert!(check.iterations() <= 1);
    assert!((check.cost() - sol.cost()).abs() < 1e-12);
    assert!(sol.noether_drift(0).unwrap() < 1e-10 && sol.momentum_maps[0][0].abs() < 1e-10);
    // More time for the transfer: a cheaper one.
    let hohmann = solve(0.5, None).unwrap();
    assert!(sol.cost() < hohmann.cost());
}

/// A failed start keeps the solver's error as its `source()`, for `?` and error reporters.
#[test]
fn a_failed_start_reports_the_solve_error_as_its_source() {
    let model = OrbitPolar { mu: 1.0 };
    let solve = |_: f64, _: Option<&Solution<2, 1>>| {
        // N = 0 steps: an invalid problem.
        Problem::new(&model, 1.0, 0).solve()
    };
    let err = continuation(0.0, 1.0, ContinuationOptions::default(), solve, |_| {}).unwrap_err();
    assert!(matches!(err, ContinuationError::Start { .. }), "{err:?}");
    let source = std::error::Error::source(&err).expect("a source");
    assert!(source.to_string().contains("invalid problem"), "{source}");
    // The linear-algebra types are reachable without a separate nalgebra dependency.
    let m: ocp::nalgebra::Matrix2<f64> = ocp::nalgebra::Matrix2::identity();
    assert_eq!(m[(1, 1)], 1.0);
}
