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

#[path = "support/step_timing.rs"]
mod step_timing;

#[path = "../examples/support/counting_alloc.rs"]
mod counting_alloc;

#[path = "../examples/support/receding.rs"]
mod receding;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

use std::hint::black_box;

use ocp::__private::SMatrix;
use ocp::__private::band::BandMatrix;
use ocp::models::OrbitTransfer;
use ocp::{Discretisation, FullDiscretisation, Scheme};
use step_timing::StepNodes;

fn main() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();

    // Per-node cost: one step's L_d derivatives and Jacobian blocks (each DEL row combines
    // two neighbouring steps, each step is computed once per Newton iteration).
    let steps = StepNodes::new(&transfer);
    let (nodes, flat, h) = (&steps.nodes, &steps.flat, steps.h);
    let reps = 51;
    let (generated, hand) = steps.step_times(&model, reps);
    let residual_only = timing::median(reps, || {
        for k in 0..1000 {
            let rows = Discretisation::new(&model, Scheme::Midpoint, h)
                .slot_derivatives(black_box(&nodes[k]), &nodes[k + 1]);
            black_box(&rows);
        }
    }) / 1000.0;
    println!("per step (residual + Jacobian blocks), polar midpoint:");
    println!("  hand-written analytic   {:>9.1} ns", hand * 1e9);
    println!(
        "  generated              {:>9.1} ns   ratio {:.2}×",
        generated * 1e9,
        generated / hand
    );
    println!(
        "  generated residual only {:>9.1} ns   ratio {:.2}×",
        residual_only * 1e9,
        residual_only / hand
    );

    band_lu(flat, h);

    full_solves(&transfer, &model);

    receding_horizon();

    println!("shooting drivers, N = 1000 (same discrete equations):");
    let mut iterations = 0;
    let t = timing::median(11, || {
        let sol = transfer
            .polar_problem(&model, 1000)
            .solver()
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
            .solver()
            .solve_multiple_shooting(10)
            .expect("converges");
        iterations = sol.iterations();
    });
    println!(
        "  multiple shooting, K = 10  {:>9.3} ms ({iterations} iterations)",
        t * 1e3
    );
}

/// The band LU of one Newton iteration (clear, assemble, factor, solve) on the Newton matrix
/// of the polar transfer at `flat`: the tuned hand-written band solver of
/// `polar_handwritten_solve.rs` against `ocp`'s [`BandMatrix`], assembled as the full driver
/// does, from the same analytic step Jacobians (computed before
/// the timing). The two solutions are compared.
fn band_lu(flat: &[[f64; 4]], h: f64) {
    use polar_handwritten_solve::{Band, KL, add_step};
    let steps = flat.len() - 1;
    let n = 4 * (steps + 1);
    let jets: Vec<_> = (0..steps)
        .map(|k| polar_handwritten::step(1.0, h, &flat[k], &flat[k + 1]))
        .collect();
    // jac[a][b] of every step as 2 × 2 blocks [r][c].
    let blocks: Vec<StepBlocks> = (jets.iter())
        .map(|s| {
            std::array::from_fn(|a| {
                std::array::from_fn(|b| {
                    std::array::from_fn(|r| {
                        std::array::from_fn(|c| {
                            SMatrix::from_fn(|i, j| s.jac[a][b][2 * r + i][2 * c + j])
                        })
                    })
                })
            })
        })
        .collect();
    let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();

    let mut band = Band::new(n);
    let mut x_hand = rhs.clone();
    let mut ocp_band = BandMatrix::zeros(n, KL, KL);
    let mut x_ocp = rhs.clone();
    let (hand, ocp) = timing::medians_interleaved(
        101,
        || {
            band.clear();
            for (k, s) in jets.iter().enumerate() {
                add_step(&mut band, k, steps, s);
            }
            x_hand.copy_from_slice(&rhs);
            band.solve(&mut x_hand).expect("nonsingular");
            black_box(&x_hand);
        },
        || {
            // As the full driver factorises: node by node (blocks of 2d = 4 rows) as the
            // elimination reaches them, the right-hand side taken along.
            let mut k = 0;
            let mut produce = |band: &mut BandMatrix| {
                let (start, end) = (4 * k, assemble_node(band, &blocks, k));
                band.rhs_mut(start..end).copy_from_slice(&rhs[start..end]);
                k += 1;
                Some(end)
            };
            ocp_band
                .factor_and_forward(4, 4 * (steps - 1), &mut produce)
                .expect("nonsingular");
            ocp_band.solve_forwarded(&mut x_ocp).expect("factored");
            black_box(&x_ocp);
        },
    );
    let scale = x_ocp.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let gap = (x_hand.iter().zip(&x_ocp)).fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(
        gap <= 1e-10 * scale,
        "the two band solves differ by {gap:e}"
    );
    let nodes = (steps + 1) as f64;
    println!("band LU of the Newton matrix (assemble + factor + solve), n = {n}, kl = ku = {KL}:");
    println!(
        "  hand-written tuned {:>7.3} ms ({:>5.1} ns/node)   ocp {:>7.3} ms ({:>5.1} ns/node)   \
         ratio {:.2}×",
        hand * 1e3,
        hand / nodes * 1e9,
        ocp * 1e3,
        ocp / nodes * 1e9,
        ocp / hand
    );
    println!("  (solutions agree to {:.1e} relative)", gap / scale);
}

/// `jac[a][b]` of one step as `2 × 2` blocks `[r][c]`.
type StepBlocks = [[[[SMatrix<f64, 2, 2>; 2]; 2]; 2]; 2];

/// The rows of node `k` of the Newton matrix from the 2 × 2 blocks of the step Jacobians, in
/// the layout and the way of the full driver (`Kkt::visit_node`, `BandLu`): initial rows by
/// blocks, DEL rows as whole rows, final rows by entries, the rows not written whole cleared
/// first. Returns the rows written so far.
fn assemble_node(band: &mut BandMatrix, blocks: &[StepBlocks], k: usize) -> usize {
    let steps = blocks.len();
    let n = band.size();
    if k == 0 {
        band.clear_rows(0..4);
        band.add(0, 0, 1.0);
        band.add(1, 1, 1.0);
        for b in 0..2 {
            for c in 0..2 {
                band.add_matrix(2, 4 * b + 2 * c, &blocks[0][0][b][1][c], -1.0);
            }
        }
        return 4;
    }
    if k < steps {
        let (before, after) = (&blocks[k - 1], &blocks[k]);
        for r in 0..2 {
            for i in 0..2 {
                let mut values = [0.0; 12];
                for c in 0..2 {
                    for j in 0..2 {
                        let (before, after) = (&before[1], &after[0]);
                        values[2 * c + j] = before[0][r][c][(i, j)];
                        values[4 + 2 * c + j] = before[1][r][c][(i, j)] + after[0][r][c][(i, j)];
                        values[8 + 2 * c + j] = after[1][r][c][(i, j)];
                    }
                }
                band.set_row(4 * k + 2 * r + i, 4 * (k - 1), &values);
            }
        }
        return 4 * (k + 1);
    }
    // p⁺_φ, −p⁺_λ of the last step.
    band.clear_rows(4 * steps..n);
    let last = &blocks[steps - 1];
    for b in 0..2 {
        for c in 0..2 {
            let col = 4 * (steps - 1 + b) + 2 * c;
            for i in 1..4 {
                let sign = if i == 1 { 1.0 } else { -1.0 };
                for j in 0..2 {
                    band.add(
                        4 * steps + i,
                        col + j,
                        sign * last[1][b][i / 2][c][(i % 2, j)],
                    );
                }
            }
        }
    }
    band.add(4 * steps, 4 * steps, 1.0);
    n
}

/// Whole full-discretisation solves against the hand-written solve (analytic step, the tuned
/// band LU, the same guess, rows and stopping point; the rest of it plain), in the same run:
/// `solve()` (with the `Solution` and its certificate) and `solve_in` (in a workspace); then
/// how the times grow from N = 10⁴ to 10⁵ ([`growth`]).
fn full_solves(transfer: &OrbitTransfer, model: &ocp::models::OrbitPolar) {
    println!("full solves (polar transfer, r_T = 2, d = 0.5, φ(T) free):");
    println!(
        "  {:>6} {:>10} {:>8} {:>12} {:>12} {:>9} {:>9}",
        "N", "hand [ms]", "iters", "solve [ms]", "solve_in", "ratio", "ratio_in"
    );
    for n in [100, 1000, 10_000, 100_000] {
        let reps = match n {
            100_000 => 3,
            10_000 => 5,
            _ => 21,
        };
        let (mut iterations, mut hand_iterations) = ((0, 0), 0);
        let problem = transfer.polar_problem(model, n);
        let t = timing::median(reps, || {
            let sol = problem.solve().expect("converges");
            iterations = (sol.iterations, sol.linearisations);
            black_box(sol.cost());
        });
        let mut ws = FullDiscretisation::new(&problem);
        let (hand, t_in) = timing::medians_interleaved(
            reps,
            || {
                let s = polar_handwritten_solve::solve(1.0, transfer.horizon(), 2.0, n);
                hand_iterations = s.iterations;
                black_box(s.nodes[n][1]);
            },
            || {
                black_box(problem.solver().solve_in(&mut ws).expect("converges"));
            },
        );
        println!(
            "  {:>6} {:>10.3} {:>8} {:>12.3} {:>12.3} {:>8.2}× {:>8.2}×",
            n,
            hand * 1e3,
            format!("{hand_iterations}/{}({})", iterations.0, iterations.1),
            t * 1e3,
            t_in * 1e3,
            t / hand,
            t_in / hand
        );
    }
    println!("  (hand: a hand-written solve with the tuned band LU, the rest plain; iters:");
    println!(
        "  hand / ocp (its linearisations; the other iterations reuse the last factorisation))"
    );
    growth(transfer, model);
}

/// `t(10⁵)/t(10⁴)` of the hand-written solve, `solve()` and `solve_in`, each the median of
/// pairs of solves timed back to back: a slow phase of the machine during one size and not
/// the other would otherwise show as growth.
fn growth(transfer: &OrbitTransfer, model: &ocp::models::OrbitPolar) {
    const PAIRS: usize = 7;
    let (small, large) = (10_000, 100_000);
    let hand = |n| {
        black_box(polar_handwritten_solve::solve(1.0, transfer.horizon(), 2.0, n).nodes[n][1]);
    };
    let hand = timing::paired_ratio(PAIRS, || hand(small), || hand(large));
    let problems = [small, large].map(|n| transfer.polar_problem(model, n));
    let solve = |p: &ocp::Problem<_, 2, 1>| {
        black_box(p.solve().expect("converges").cost());
    };
    let solve = timing::paired_ratio(PAIRS, || solve(&problems[0]), || solve(&problems[1]));
    let [mut ws_small, mut ws_large] = problems.map(|p| FullDiscretisation::new(&p));
    let solve_in = timing::paired_ratio(
        PAIRS,
        || {
            black_box(
                problems[0]
                    .solver()
                    .solve_in(&mut ws_small)
                    .expect("converges"),
            );
        },
        || {
            black_box(
                problems[1]
                    .solver()
                    .solve_in(&mut ws_large)
                    .expect("converges"),
            );
        },
    );
    println!(
        "  t(10⁵)/t(10⁴), the median of {PAIRS} pairs timed back to back: hand {hand:.1}, \
         solve {solve:.1}, solve_in {solve_in:.1}"
    );
}

/// The warm-started re-solves of the receding-horizon example (N = 40, 240 periods), the
/// least disturbed of five runs (and the median of the five medians).
fn receding_horizon() {
    let settings = receding::Settings::default();
    let (out, typical) = receding::least_disturbed(settings, 5).expect("the first solve converges");
    if let Some((period, e)) = &out.failed {
        println!("receding horizon: a solve failed at period {period}: {e}");
        return;
    }
    let solves = out.times.len().max(1) as f64;
    println!(
        "receding horizon (N = {}, {} warm-started re-solves, the least disturbed of 5 runs): \
         median {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        settings.steps,
        out.times.len(),
        out.quantile(0.5) * 1e6,
        out.quantile(0.99) * 1e6,
        out.quantile(1.0) * 1e6
    );
    println!(
        "  median of the 5 runs' medians {:.1} µs; {:.2} iterations ({:.2} linearisations) per \
         solve, {} heap allocations in the loop",
        typical * 1e6,
        out.iterations as f64 / solves,
        out.linearisations as f64 / solves,
        out.allocations
    );
}
