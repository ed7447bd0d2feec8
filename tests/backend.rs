//! Checks that run with either derivative backend: num-dual (default, `std`) and the crate's
//! own dual numbers (`--no-default-features --features alloc`, the `no_std` configuration):
//! the generated code must give the same numbers.

mod support;

use ocp::models::{CoupledPendulums, OrbitPolar};
use ocp::prelude::*;
use ocp::{Discretisation, Scheme};
use ocp::{Final, Problem, SingleShooting};
use support::{Rng, block_error, fd_jacobian};

#[test]
fn generated_del_equals_the_hand_written_baseline() {
    let model = OrbitPolar { mu: 1.0 };
    let mut rng = Rng::new(21);
    for _ in 0..50 {
        let h = rng.uniform(0.01, 0.2);
        let y0 = State::new(
            Vector::from([rng.uniform(0.7, 2.5), rng.uniform(-3.0, 3.0)]),
            rng.vector(-1.0, 1.0),
        );
        let y1 = y0 + h * rng.state(-1.0, 1.0);
        let y2 = y1 + h * rng.state(-1.0, 1.0);
        let flat = |s: &State<2>| [s.q[0], s.q[1], s.lam[0], s.lam[1]];
        let (res, blocks) =
            support::polar_handwritten::del(1.0, h, &flat(&y0), &flat(&y1), &flat(&y2));
        let (gres, gblocks) = Discretisation::new(&model, Scheme::Midpoint, h)
            .del_jacobian(&y0, &y1, &y2)
            .unwrap();
        let g = flat(&gres);
        for i in 0..4 {
            assert!((g[i] - res[i]).abs() <= 1e-12 * (1.0 + res[i].abs()));
            for k in 0..3 {
                for j in 0..4 {
                    let (a, b) = (gblocks[k].get(i, j), blocks[k][i][j]);
                    assert!(
                        (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                        "block {k} ({i},{j}): {a} vs {b}"
                    );
                }
            }
        }
    }
}

#[test]
fn jacobians_of_a_model_with_metric_and_velocity_dependent_drift() {
    let model = CoupledPendulums { k: 0.7, c: 0.3 };
    let mut rng = Rng::new(22);
    for scheme in [Scheme::Midpoint, Scheme::Trapezoidal] {
        for _ in 0..10 {
            let h = 0.1;
            let y0 = rng.state::<3>(-1.0, 1.0);
            let y1 = y0 + h * rng.state(-1.0, 1.0);
            let y2 = y1 + h * rng.state(-1.0, 1.0);
            let (_, blocks) = Discretisation::new(&model, scheme, h)
                .del_jacobian(&y0, &y1, &y2)
                .unwrap();
            let fd = fd_jacobian(&y1, 1e-6, |y| {
                Discretisation::new(&model, scheme, h)
                    .del_residual(&y0, y, &y2)
                    .unwrap()
            });
            assert!(block_error(&blocks[1], &fd) < 1e-7);
        }
    }
}

#[test]
fn single_shooting_solves_the_polar_transfer() {
    let model = OrbitPolar { mu: 1.0 };
    let rt: f64 = 2.0;
    let horizon = core::f64::consts::PI * ((1.0 + rt) / 2.0).powf(1.5);
    let problem = Problem::new(&model, horizon, 200)
        .initial([1.0, 0.0], [0.0, 1.0])
        .final_conditions(Final::fixed([rt, 0.0], [0.0, rt.powf(-1.5)]).free_q(1));
    let mut ws = SingleShooting::<2>::new(0);
    let report = problem.single_shooting_in(&mut ws).unwrap();
    assert!(report.residual <= 1e-12);
    // The same discrete problem by the full discretisation (needs `alloc`).
    let full = problem.solve().unwrap();
    assert!((full.lam(0) - ws.lam0).amax() < 1e-9);
    assert!((full.momenta[0].q - ws.pq0).amax() < 1e-9);
}
