//! Timings of the polar orbital transfer, each reported with the hand-written analytic
//! baseline measured in the same run (the machine is noisy: read the ratios and medians).
//!
//! `cargo bench --bench solve`

#[path = "../tests/support/polar_handwritten.rs"]
mod polar_handwritten;

#[path = "../tests/support/polar_handwritten_solve.rs"]
mod polar_handwritten_solve;

#[path = "support/timing.rs"]
mod timing;

use std::hint::black_box;

use ocp::models::OrbitTransfer;
use ocp::{Discretisation, Scheme};
use ocp::{State, Vector};

fn main() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    let h = transfer.horizon() / 1000.0;

    // Per-node cost: one step's L_d derivatives and Jacobian blocks (each DEL row combines
    // two neighbouring steps, each step is computed once per Newton iteration).
    let nodes: Vec<State<2>> = (0..=1000)
        .map(|k| {
            let t = k as f64 * h;
            State::new(
                Vector::from([1.0 + 0.1 * t, t]),
                Vector::from([0.01 * t, 0.05 - 0.01 * t]),
            )
        })
        .collect();
    let flat: Vec<[f64; 4]> = nodes
        .iter()
        .map(|s| [s.q[0], s.q[1], s.lam[0], s.lam[1]])
        .collect();
    let reps = 51;
    let generated = timing::median(reps, || {
        for k in 0..1000 {
            black_box(
                Discretisation::new(&model, Scheme::Midpoint, h)
                    .step_jet(black_box(&nodes[k]), &nodes[k + 1])
                    .ok(),
            );
        }
    }) / 1000.0;
    let hand = timing::median(reps, || {
        for k in 0..1000 {
            black_box(polar_handwritten::step(
                1.0,
                h,
                black_box(&flat[k]),
                &flat[k + 1],
            ));
        }
    }) / 1000.0;
    let residual_only = timing::median(reps, || {
        for k in 0..1000 {
            black_box(
                Discretisation::new(&model, Scheme::Midpoint, h)
                    .slot_derivatives(black_box(&nodes[k]), &nodes[k + 1])
                    .ok(),
            );
        }
    }) / 1000.0;
    println!("per step (residual + Jacobian blocks), polar midpoint:");
    println!("  hand-written analytic   {:>9.1} ns", hand * 1e9);
    println!(
        "  generated (num-dual)    {:>9.1} ns   ratio {:.2}×",
        generated * 1e9,
        generated / hand
    );
    println!(
        "  generated residual only {:>9.1} ns   ratio {:.2}×",
        residual_only * 1e9,
        residual_only / hand
    );

    println!("band LU of the Newton matrix alone (N = 1000, n = 4004, kl = ku = 7):");
    {
        let n = 4 * 1001;
        let mut band = ocp::__private::band::BandMatrix::zeros(n, 7, 7);
        let fill = |band: &mut ocp::__private::band::BandMatrix| {
            band.clear();
            for i in 0..n {
                for j in i.saturating_sub(7)..(i + 8).min(n) {
                    band.add(
                        i,
                        j,
                        if i == j {
                            4.0
                        } else {
                            ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.5
                        },
                    );
                }
            }
        };
        let mut rhs = vec![1.0; n];
        let t = timing::median(21, || {
            fill(&mut band);
            band.factor().expect("nonsingular");
            band.solve_in_place(&mut rhs).expect("factored");
            black_box(&rhs);
        });
        println!("  assemble + factor + solve {:>9.3} ms", t * 1e3);
    }

    full_solves(&transfer, &model);

    println!("shooting drivers, N = 1000 (same discrete equations):");
    let mut iterations = 0;
    let t = timing::median(11, || {
        let sol = transfer
            .polar_problem(&model, 1000)
            .solve_single_shooting()
            .expect("converges");
        iterations = sol.iterations();
    });
    println!(
        "  single shooting            {:>9.3} ms ({iterations} iterations)",
        t * 1e3
    );
    let t = timing::median(11, || {
        let sol = transfer
            .polar_problem(&model, 1000)
            .solve_multiple_shooting(10)
            .expect("converges");
        iterations = sol.iterations();
    });
    println!(
        "  multiple shooting, K = 10  {:>9.3} ms ({iterations} iterations)",
        t * 1e3
    );
}

/// Whole full-discretisation solves against the plain hand-written solve (analytic step, band
/// LU with compile-time widths, the same guess, rows and stopping point; not a tuned one), in
/// the same run:
/// `solve()` (with the `Solution` and its certificate) and `solve_in` (in a workspace).
fn full_solves(transfer: &OrbitTransfer, model: &ocp::models::OrbitPolar) {
    println!("full solves (polar transfer, r_T = 2, d = 0.5, φ(T) free):");
    println!(
        "  {:>6} {:>10} {:>6} {:>12} {:>12} {:>9} {:>9}",
        "N", "hand [ms]", "iters", "solve [ms]", "solve_in", "ratio", "ratio_in"
    );
    for n in [100, 1000, 10_000] {
        let reps = if n >= 10_000 { 5 } else { 21 };
        let (mut iterations, mut hand_iterations) = (0, 0);
        let hand = timing::median(reps, || {
            let s = polar_handwritten_solve::solve(1.0, transfer.horizon(), 2.0, n);
            hand_iterations = s.iterations;
            black_box(s.nodes[n][1]);
        });
        let problem = transfer.polar_problem(model, n);
        let t = timing::median(reps, || {
            let sol = problem.solve().expect("converges");
            iterations = sol.iterations();
            black_box(sol.cost());
        });
        let mut ws = problem.workspace();
        let t_in = timing::median(reps, || {
            black_box(problem.solve_in(&mut ws).expect("converges"));
        });
        println!(
            "  {:>6} {:>10.3} {:>6} {:>12.3} {:>12.3} {:>8.2}× {:>8.2}×",
            n,
            hand * 1e3,
            format!("{hand_iterations}/{iterations}"),
            t * 1e3,
            t_in * 1e3,
            t / hand,
            t_in / hand
        );
    }
    println!("  (hand: a plain hand-written solve, not a tuned one; iters: hand / ocp, whose");
    println!("  last is the polishing step)");
}
