//! Replaying computed controls through the plant with an independent integrator (RK4): the
//! miss at T shrinks with the order of the scheme.

use ocp::models::{CoupledPendulums, OrbitPolar, OrbitTransfer};
use ocp::prelude::*;
use ocp::{SolveError, Vector, simulate};

#[test]
fn replayed_controls_land_on_the_solved_end_state() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = OrbitPolar { mu: 1.0 };
    for (scheme, grids) in [
        (Scheme::Midpoint, [64, 128, 256]),
        (Scheme::Gauss2, [16, 32, 64]),
        (Scheme::Gauss3, [16, 32, 64]),
    ] {
        let misses: Vec<f64> = (grids.iter())
            .map(|&n| {
                let sol = transfer
                    .polar_problem(&model, n)
                    .scheme(scheme)
                    .solve()
                    .unwrap();
                let (dq, dv) = sol.replay(&model, 20_000).unwrap();
                dq.max(dv)
            })
            .collect();
        let orders: Vec<f64> = misses.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        eprintln!("{scheme}: replay misses {misses:?}, orders {orders:.2?}");
        // The dense control is a polynomial of degree s per step, yet the miss at T
        // converges with the scheme's order 2s: the interpolation errors cancel over a step.
        let expected = f64::from(scheme.order());
        assert!(
            orders.iter().all(|&p| (p - expected).abs() < 0.15),
            "{scheme}: misses {misses:?}, orders {orders:?}"
        );
    }
}

#[test]
fn replay_of_an_under_actuated_model() {
    let model = CoupledPendulums { k: 0.7, c: 0.3 };
    let sol = Problem::new(&model, 2.0, 24)
        .initial([0.3, -0.2, 0.1], [0.0, 0.5, -0.4])
        .final_conditions(Final::free())
        .scheme(Scheme::Lobatto4)
        .solve()
        .unwrap();
    let (dq, dv) = sol.replay(&model, 4_000).unwrap();
    assert!(dq < 1e-6 && dv < 1e-6, "miss {dq:e}, {dv:e}");
}

#[test]
fn a_simulation_needs_steps_and_a_horizon() {
    let model = OrbitPolar { mu: 1.0 };
    let start = (Vector::from([1.0, 0.0]), Vector::from([0.0, 1.0]));
    let too_many = ocp::MAX_SIMULATION_STEPS + 1;
    for (t, steps) in [
        (1.0, 0),
        (0.0, 10),
        (f64::NAN, 10),
        (-1.0, 10),
        (1.0, too_many),
        (1.0, usize::MAX),
    ] {
        let out = simulate(&model, start, t, steps, |_| [0.0].into(), |_, _, _, _| {});
        assert!(
            matches!(out, Err(SolveError::InvalidProblem { .. })),
            "{t} {steps}"
        );
    }
    // A velocity that overflows the state: an error with its node, not an infinite answer.
    let fast = (Vector::from([1.0, 0.0]), Vector::from([1e308, 0.0]));
    let out = simulate(&model, fast, 10.0, 100, |_| [0.0].into(), |_, _, _, _| {});
    assert!(matches!(out, Err(SolveError::Simulation { .. })), "{out:?}");
}

#[test]
fn the_implicit_midpoint_simulation_has_order_two() {
    // The polar transfer's control replayed by the implicit midpoint rule against RK4 on a
    // fine grid: the miss at T falls with order 2 once the steps resolve the control (it is
    // constant on each of the solution's 200 steps; on 100 steps the order is 1.4).
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = OrbitPolar { mu: 1.0 };
    let sol = transfer.polar_problem(&model, 200).solve().unwrap();
    let start = (sol.q(0), sol.v(0));
    let run = |steps| {
        ocp::simulate_midpoint(
            &model,
            start,
            sol.horizon,
            steps,
            |t| sol.u_at(t),
            |_, _, _, _| {},
        )
    };
    let (q_ref, v_ref) = simulate(
        &model,
        start,
        sol.horizon,
        20_000,
        |t| sol.u_at(t),
        |_, _, _, _| {},
    )
    .unwrap();
    let misses: Vec<f64> = [200, 400, 800, 1600]
        .iter()
        .map(|&n| {
            let (q, v) = run(n).unwrap();
            (q - q_ref).amax().max((v - v_ref).amax())
        })
        .collect();
    let orders: Vec<f64> = misses.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    assert!(
        orders.iter().all(|&p| (p - 2.0).abs() < 0.1),
        "misses {misses:?}, orders {orders:?}"
    );
    // A step far too large for the plant: a typed error, not a wrong answer.
    let oscillator = ocp::models::WeightedOscillator;
    let start = (Vector::from([1.0, 0.0]), Vector::from([0.0, 1.0]));
    let far = ocp::simulate_midpoint(
        &oscillator,
        start,
        50.0,
        5,
        |_| Vector::zeros(),
        |_, _, _, _| {},
    );
    assert!(
        matches!(far, Err(SolveError::Simulation { step: 0, .. })),
        "{far:?}"
    );
}
