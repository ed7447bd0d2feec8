//! What a user's crate gets: the polar-transfer timings of `benches/solve.rs`, built with
//! cargo's default release profile (no LTO, 16 codegen units), with the hand-written analytic
//! baseline measured in the same run.
//!
//! `cd user-crate && cargo run --release`

#[path = "../../tests/support/polar_handwritten.rs"]
mod polar_handwritten;

#[path = "../../tests/support/polar_handwritten_solve.rs"]
mod polar_handwritten_solve;

#[path = "../../benches/support/timing.rs"]
mod timing;

#[path = "../../benches/support/step_timing.rs"]
mod step_timing;

#[path = "../../examples/support/counting_alloc.rs"]
mod counting_alloc;

#[path = "../../examples/support/receding.rs"]
mod receding;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

use std::hint::black_box;

use ocp::models::OrbitTransfer;
use ocp::prelude::*;
use step_timing::StepNodes;

fn main() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    let (generated, hand) = StepNodes::new(&transfer).step_times(&model, 51);
    println!("per step (residual + Jacobian blocks), polar midpoint, default release profile:");
    println!("  hand-written analytic   {:>9.1} ns", hand * 1e9);
    println!(
        "  generated              {:>9.1} ns   ratio {:.2}×",
        generated * 1e9,
        generated / hand
    );
    if std::env::args().any(|a| a == "--step-only") {
        return;
    }
    println!("whole solves (ratio: to the hand-written solve in the same run):");
    for n in [100, 1000] {
        let problem = transfer.polar_problem(&model, n);
        let t = timing::median(21, || drop(black_box(problem.solve())));
        let mut ws = FullDiscretisation::new(&problem);
        let (hand, t_in) = timing::medians_interleaved(
            21,
            || {
                let s = polar_handwritten_solve::solve(1.0, transfer.horizon(), 2.0, n);
                black_box(s.nodes[n][1]);
            },
            || drop(black_box(problem.solver().solve_in(&mut ws))),
        );
        println!(
            "  full, N = {n:<5} hand {:.3} ms, solve {:.3} ms ({:.2}×), solve_in {:.3} ms ({:.2}×)",
            hand * 1e3,
            t * 1e3,
            t / hand,
            t_in * 1e3,
            t_in / hand
        );
    }
    let problem = transfer.polar_problem(&model, 1000);
    let t = timing::median(11, || {
        drop(black_box(problem.solver().solve_single_shooting()))
    });
    println!("  single shooting, N = 1000     {:>9.3} ms", t * 1e3);
    let t = timing::median(11, || {
        drop(black_box(problem.solver().solve_multiple_shooting(10)))
    });
    println!("  multiple shooting, N = 1000   {:>9.3} ms", t * 1e3);
    for (scheme, n) in [
        (Scheme::Gauss4, 6),
        (Scheme::Gauss4, 12),
        (Scheme::Gauss4, 24),
    ] {
        let problem = transfer.polar_problem(&model, n).scheme(scheme);
        let mut ws = FullDiscretisation::new(&problem);
        let t = timing::median(51, || drop(black_box(problem.solver().solve_in(&mut ws))));
        println!("  full, {scheme}, N = {n:<3}        {:>9.3} ms", t * 1e3);
    }
    bounded_transfer(&transfer, &model);
    receding_horizon();
}

/// The bounded transfer of `benches/work_precision.rs` at its targets 1e-6 and 1e-8 (relative
/// J error against the direct reference): the fastest points there, on a uniform grid and
/// with nodes at the switches (`solve()` timed whole).
fn bounded_transfer(transfer: &OrbitTransfer, model: &ocp::models::OrbitPolar) {
    const J: f64 = 0.050_921_649_417_4;
    const U_MAX: f64 = 0.158_391;
    let bounded = |n, scheme| {
        (transfer.polar_problem(model, n).scheme(scheme)).control_bounds([-U_MAX], [U_MAX])
    };
    println!("bounded transfer (|u| ≤ {U_MAX}):");
    let problem = bounded(64, Scheme::Gauss2);
    let mut ws = FullDiscretisation::new(&problem);
    let t = timing::median(51, || drop(black_box(problem.solver().solve_in(&mut ws))));
    let error = problem
        .solve()
        .map_or(f64::NAN, |s| ((s.cost() - J) / J).abs());
    println!(
        "  uniform, gauss2, N = 64, solve_in           {:>7.3} ms (error {error:.1e})",
        t * 1e3
    );
    for (scheme, n) in [(Scheme::Gauss3, 12), (Scheme::Gauss3, 24)] {
        let solver = || bounded(n, scheme).solver().nodes_at_switches(true);
        let t = timing::median(51, || drop(black_box(solver().solve())));
        let error = solver()
            .solve()
            .map_or(f64::NAN, |s| ((s.cost() - J) / J).abs());
        println!(
            "  nodes at the switches, {scheme}, N = {n:<3} solve() {:>7.3} ms (error {error:.1e})",
            t * 1e3
        );
    }
}

/// The receding-horizon loop of `examples/receding_horizon.rs`, the least disturbed of five
/// runs (and the median of the five medians).
fn receding_horizon() {
    match receding::least_disturbed(receding::Settings::default(), 5) {
        Ok((out, typical)) if out.failed.is_none() => println!(
            "receding horizon (N = 40), {} warm-started re-solves, the least disturbed of 5 runs: median {:.1} µs (median of the medians {:.1} µs), p99 {:.1} µs, max {:.1} µs, {} allocations",
            out.times.len(),
            out.quantile(0.5) * 1e6,
            typical * 1e6,
            out.quantile(0.99) * 1e6,
            out.quantile(1.0) * 1e6,
            out.allocations
        ),
        Ok((out, _)) => println!("receding horizon: a solve failed: {:?}", out.failed),
        Err(e) => println!("receding horizon: the first solve failed: {e}"),
    }
}
