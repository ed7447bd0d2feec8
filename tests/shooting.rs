//! Single and multiple shooting solve the same discrete equations as the full-discretisation
//! Newton solver: all three agree on the orbital transfers to round-off level.

use ocp::models::OrbitTransfer;
use ocp::prelude::*;
use ocp::{Flow, FlowOptions, SingleShooting};

fn max_gap(a: &Solution<2, 1>, b: &Solution<2, 1>) -> f64 {
    a.states
        .iter()
        .zip(&b.states)
        .map(|(x, y)| (*x - *y).amax())
        .fold(0.0, f64::max)
}

#[test]
fn three_methods_agree_on_the_polar_transfer() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    let n = 200;
    for scheme in [Scheme::Midpoint, Scheme::Trapezoidal] {
        let full = transfer
            .polar_problem(&model, n)
            .scheme(scheme)
            .solve()
            .unwrap();
        // Both shooting drivers from a cold start (the interpolated guess).
        let single = transfer
            .polar_problem(&model, n)
            .scheme(scheme)
            .solver()
            .solve_single_shooting()
            .unwrap();
        let gap = max_gap(&single, &full);
        eprintln!(
            "{scheme:?}: single shooting vs full discretisation {gap:.2e} ({} iterations)",
            single.iterations()
        );
        assert!(gap < 1e-9, "single shooting: {gap:e}");
        for segments in [1, 4, 13] {
            let multi = transfer
                .polar_problem(&model, n)
                .scheme(scheme)
                .solver()
                .solve_multiple_shooting(segments)
                .unwrap();
            let gap = max_gap(&multi, &full);
            eprintln!("{scheme:?}: multiple shooting K = {segments} vs full {gap:.2e}");
            assert!(gap < 1e-9, "multiple shooting K = {segments}: {gap:e}");
            assert!((multi.cost() - full.cost()).abs() < 1e-11);
        }
    }
}

#[test]
fn three_methods_agree_on_the_cartesian_transfer_with_its_terminal_manifold() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.cartesian_model();
    let n = 200;
    let full = transfer.cartesian_problem(&model, n).solve().unwrap();
    let multi = transfer
        .cartesian_problem(&model, n)
        .solve_multiple_shooting(10)
        .unwrap();
    assert!(
        max_gap(&multi, &full) < 1e-9,
        "{:e}",
        max_gap(&multi, &full)
    );
    let single = transfer
        .cartesian_problem(&model, n)
        .initial_guess(Guess::Solution(&multi))
        .solve_single_shooting()
        .unwrap();
    assert!(
        max_gap(&single, &full) < 1e-9,
        "{:e}",
        max_gap(&single, &full)
    );
    for (a, b) in single.multipliers.iter().zip(&full.multipliers) {
        assert!((a - b).abs() < 1e-8, "ν: {a} vs {b}");
    }
}

#[test]
fn single_shooting_lives_on_the_stack_and_warm_starts() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    let problem = transfer.polar_problem(&model, 300);
    let mut ws = SingleShooting::new(&problem);
    let cold = problem.solver().solve_in(&mut ws).unwrap();
    // Memory independent of N: the whole workspace is a small fixed-size value.
    assert!(std::mem::size_of::<SingleShooting<2>>() < 1024);
    let mut again = transfer.polar_problem(&model, 300).solver();
    let warm = again.warm_start_in(&mut ws).unwrap();
    assert!(cold.iterations >= 3);
    assert_eq!(warm.iterations, 0, "{cold:?} {warm:?}");
    let (y0, p0) = again.problem().initial_state().start(&ws.lam0, &ws.pq0);
    let (yn, _) = Flow::new(&model, Scheme::Midpoint, again.problem().step())
        .integrate(y0, p0, 300, |_, _, _| {})
        .unwrap();
    assert!((yn.q[0] - 2.0).abs() < 1e-11);
}

#[test]
fn a_flow_step_that_cannot_converge_is_an_error() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    let flow =
        Flow::new(&model, Scheme::Midpoint, 0.1).with_options(FlowOptions { max_iterations: 0 });
    let y = State::new(Vector::from([1.0, 0.0]), Vector::from([0.1, 0.1]));
    let p = model.momenta(&y, &State::new(Vector::from([0.0, 1.0]), Vector::zeros()));
    match flow.step(7, &y, &p).unwrap_err() {
        SolveError::FlowStepFailed {
            iteration,
            node,
            residual,
        } => {
            assert_eq!((iteration, node), (0, 7));
            assert!(residual > 0.0 && residual.is_finite());
        }
        other => panic!("{other:?}"),
    }
}
