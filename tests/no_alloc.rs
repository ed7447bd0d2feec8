//! Repeated warm-started solves in preallocated workspaces perform no heap allocation, for
//! the full-discretisation solver and both shooting drivers, with a two-point and a
//! higher-order scheme. (One test in this binary, so
//! that no other thread allocates while it counts.)

#[path = "../examples/support/counting_alloc.rs"]
mod counting_alloc;

use counting_alloc::{Counting, allocations};
use ocp::SingleShooting;
use ocp::models::OrbitTransfer;
use ocp::prelude::*;

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn warm_started_solves_do_not_allocate() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    let n = 100;
    let rt: f64 = 2.0;
    let fin = Final::fixed([rt, 0.0], [0.0, rt.powf(-1.5)]).free_q(1);
    let problem = |v0: f64| {
        Problem::new(&model, transfer.horizon(), n)
            .initial([1.0, 0.0], [0.0, v0])
            .final_conditions(fin)
    };
    // A higher-order scheme: its stage solves and condensation run on the stack.
    let gauss = |v0: f64| problem(v0).scheme(Scheme::Gauss3);

    // Workspaces and first (cold) solves: these may allocate.
    let mut full = FullDiscretisation::new(&problem(1.0));
    problem(1.0).solver().solve_in(&mut full).unwrap();
    let mut single = SingleShooting::new(&problem(1.0));
    problem(1.0).solver().solve_in(&mut single).unwrap();
    let mut multi = MultipleShooting::new(&problem(1.0), 5);
    problem(1.0).solver().solve_in(&mut multi).unwrap();
    let mut full_gauss = FullDiscretisation::new(&gauss(1.0));
    gauss(1.0).solver().solve_in(&mut full_gauss).unwrap();
    let mut single_gauss = SingleShooting::new(&gauss(1.0));
    gauss(1.0).solver().solve_in(&mut single_gauss).unwrap();

    let before = allocations();
    let mut iterations = 0;
    for i in 0..20 {
        // A slightly different initial state each time, warm-started from the last solve.
        let v0 = 1.0 + 1e-3 * (i as f64).sin();
        iterations += problem(v0)
            .solver()
            .warm_start_in(&mut full)
            .unwrap()
            .iterations;
        iterations += problem(v0)
            .solver()
            .warm_start_in(&mut single)
            .unwrap()
            .iterations;
        iterations += problem(v0)
            .solver()
            .warm_start_in(&mut multi)
            .unwrap()
            .iterations;
        iterations += gauss(v0)
            .solver()
            .warm_start_in(&mut full_gauss)
            .unwrap()
            .iterations;
        iterations += gauss(v0)
            .solver()
            .warm_start_in(&mut single_gauss)
            .unwrap()
            .iterations;
    }
    let during = allocations() - before;
    assert!(
        iterations >= 100,
        "the solves did work: {iterations} iterations"
    );
    assert_eq!(
        during, 0,
        "{during} heap allocations in 100 warm-started solves"
    );
}
