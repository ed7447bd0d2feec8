//! Batches of solves: the same results as sequential solves, in input order, on any number of
//! threads; the porkchop sweep split into shards and merged gives the one-process map cell by
//! cell; a failing job keeps its error in its slot.

#[path = "../examples/support/sweep.rs"]
mod sweep;

use ocp::Batch;
use ocp::models::{DoubleIntegrator, OrbitPolar, OrbitTransfer};
use ocp::prelude::*;
use sweep::{Cell, Grid, Shard};

/// A porkchop grid small enough for the test profile: 6 radii × 5 times, N = 12. Its
/// shortest transfers to the largest radii do not converge, so failed cells are in it too.
fn small_grid() -> Grid {
    Grid {
        steps: 12,
        ..Grid::porkchop(6, 5)
    }
}

/// The sweep's rows solved one cell after another on this thread, with the warm starts of
/// `Batch::chains` written out: from the latest converged cell of the row, else cold (the
/// sweep turns the fallbacks of `solve()` off).
fn sequential_rows(grid: &Grid) -> Vec<Result<Solution<2, 1>, SolveError>> {
    let model = OrbitPolar { mu: 1.0 };
    let mut out = Vec::new();
    for row in 0..grid.rows() {
        let mut latest: Option<Solution<2, 1>> = None;
        for col in 0..grid.cols() {
            let problem = grid.problem(&model, (row, col));
            let warm = latest.as_ref().map(|prev| {
                problem
                    .solver()
                    .options(sweep::options())
                    .initial_guess(Guess::Solution(prev))
                    .solve()
            });
            let result = match warm {
                Some(Ok(sol)) => Ok(sol),
                _ => problem
                    .solver()
                    .options(sweep::options())
                    .fallbacks(false)
                    .solve(),
            };
            if let Ok(sol) = &result {
                latest = Some(sol.clone());
            }
            out.push(result);
        }
    }
    out
}

#[test]
fn chains_equal_sequential_solves_bit_for_bit() {
    let grid = small_grid();
    let expected = sequential_rows(&grid);
    let converged = expected.iter().filter(|r| r.is_ok()).count();
    assert!(
        converged > grid.rows() * grid.cols() / 2,
        "{converged} cells converged"
    );
    assert!(
        converged < expected.len(),
        "the grid should have failed cells"
    );
    let rows: Vec<usize> = (0..grid.rows()).collect();
    for threads in [1, 2, 3] {
        let cells = sweep::solve_rows(&grid, &rows, threads);
        assert_eq!(cells.len(), expected.len());
        for (k, (cell, want)) in cells.iter().zip(&expected).enumerate() {
            assert_eq!((cell.row, cell.col), (k / grid.cols(), k % grid.cols()));
            match want {
                Ok(sol) => {
                    assert_eq!(cell.cost.map(f64::to_bits), Some(sol.cost().to_bits()));
                    assert_eq!(cell.iterations, sol.iterations());
                }
                Err(e) => assert_eq!((cell.cost, &cell.status), (None, &e.to_string())),
            }
        }
    }
}

#[test]
fn independent_jobs_equal_fresh_solves_across_grids_and_schemes() {
    // Alternating grids and schemes: a worker's workspace is remade whenever the grid
    // changes and reused otherwise, and neither may change a result.
    let model = OrbitPolar { mu: 1.0 };
    let jobs: Vec<(f64, usize, Scheme)> = (0..12)
        .map(|k| {
            let scheme = if k % 3 == 0 {
                Scheme::Gauss2
            } else {
                Scheme::Midpoint
            };
            (1.5 + 0.1 * k as f64, [20, 20, 30][k % 3], scheme)
        })
        .collect();
    let problem = |&(r_target, steps, scheme): &(f64, usize, Scheme)| {
        let transfer = OrbitTransfer {
            r_target,
            revolutions: 0.5,
        };
        transfer.polar_problem(&model, steps).scheme(scheme)
    };
    let fresh: Vec<_> = jobs.iter().map(|job| problem(job).solve()).collect();
    for threads in [0, 1, 2] {
        let batch = Batch::new(threads).solve(&jobs, |job| problem(job));
        assert_eq!(batch.len(), jobs.len());
        for (got, want) in batch.iter().zip(&fresh) {
            let (got, want) = (got.as_ref().unwrap(), want.as_ref().unwrap());
            assert_eq!(got.cost().to_bits(), want.cost().to_bits());
            assert_eq!(got.iterations(), want.iterations());
            assert_eq!(got.states, want.states);
            assert_eq!(got.steps(), want.steps());
        }
    }
}

#[test]
fn shards_merged_equal_the_one_process_map() {
    let grid = small_grid();
    let rows: Vec<usize> = (0..grid.rows()).collect();
    let whole = sweep::solve_rows(&grid, &rows, 2);
    let dir = std::env::temp_dir().join(format!("ocp-batch-shards-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let count = 4;
    for index in 0..count {
        sweep::write_shard(&grid, Shard { index, count }, 1, &dir).unwrap();
    }
    let merged = sweep::merge(&grid, &dir).unwrap();
    assert_eq!(
        merged, whole,
        "the merged map differs from the one-process map"
    );
    assert_eq!(sweep::csv(&merged), sweep::csv(&whole));
    assert!(merged.iter().any(|c| c.cost.is_none()));

    // Merging checks completeness and the grid.
    let other = Grid {
        steps: 13,
        ..small_grid()
    };
    assert!(
        sweep::merge(&other, &dir)
            .unwrap_err()
            .contains("not made for this grid")
    );
    std::fs::remove_file(Shard { index: 2, count }.path(&dir)).unwrap();
    assert!(sweep::merge(&grid, &dir).unwrap_err().contains("missing"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cell_lines_round_trip() {
    let cell = Cell {
        row: 3,
        col: 7,
        r_target: 1.2 + 0.1 * 3.0,
        horizon: 2.5 + 1.0 / 3.0,
        cost: Some(0.1 + 0.2),
        iterations: 6,
        status: "converged".into(),
    };
    let failed = Cell {
        cost: None,
        iterations: 0,
        status: "Newton did not converge \"here\" \\ ‖F‖∞\n".into(),
        ..cell.clone()
    };
    for c in [cell, failed] {
        assert_eq!(sweep::parse_cell(&sweep::cell_line(&c)).unwrap(), c);
    }
    assert!(sweep::parse_cell("{\"row\":1}").is_err());
    assert!(sweep::parse_cell("not json").is_err());
}

#[test]
fn a_failing_job_keeps_its_error_in_its_slot() {
    let model = DoubleIntegrator {
        weight: 0.0,
        q_target: [0.0],
        v_target: [0.0],
    };
    // Job 2 has the horizon T = 0, job 5 a single step: invalid problems.
    let jobs: Vec<(f64, usize)> = vec![
        (1.0, 20),
        (2.0, 20),
        (0.0, 20),
        (1.0, 20),
        (3.0, 20),
        (1.0, 1),
    ];
    let problem = |&(horizon, steps): &(f64, usize)| {
        Problem::new(&model, horizon, steps)
            .initial([0.0], [0.0])
            .final_conditions(Final::fixed([1.0], [0.0]))
    };
    for batch in [
        Batch::new(2),
        Batch::new(2).chains(3),
        Batch::new(1).chains(6),
    ] {
        let results = batch.solve(&jobs, |job| problem(job));
        assert_eq!(results.len(), jobs.len());
        for (k, (result, job)) in results.iter().zip(&jobs).enumerate() {
            match k {
                2 | 5 => assert!(
                    matches!(result, Err(SolveError::InvalidProblem { .. })),
                    "job {k}: {result:?}"
                ),
                _ => {
                    // J = 6/T³ for rest to rest over a unit distance in time T.
                    let cost = result.as_ref().unwrap().cost();
                    let exact = 6.0 / job.0.powi(3);
                    assert!(
                        (cost - exact).abs() < 1e-2 * exact,
                        "job {k}: {cost} vs {exact}"
                    );
                    let fresh = problem(job).solve().unwrap().cost();
                    assert!((cost - fresh).abs() <= 1e-12 * fresh, "job {k}");
                }
            }
        }
    }
}

#[test]
fn a_panicking_closure_reaches_the_caller() {
    let model = DoubleIntegrator {
        weight: 0.0,
        q_target: [0.0],
        v_target: [0.0],
    };
    let outcome = std::panic::catch_unwind(|| {
        Batch::new(2).solve(0..8, |&i: &i32| {
            assert!(i != 5, "job 5 refuses");
            Problem::new(&model, 1.0, 10)
                .initial([0.0], [0.0])
                .final_conditions(Final::fixed([1.0], [0.0]))
        })
    });
    assert!(outcome.is_err());
}

#[test]
fn workers_are_bounded_by_the_chains() {
    assert_eq!(Batch::new(8).workers(3), 3);
    assert_eq!(Batch::new(8).chains(4).workers(10), 3);
    assert_eq!(Batch::new(2).workers(0), 1);
    assert!(Batch::new(0).workers(1000) >= 1);
    let model = OrbitPolar { mu: 1.0 };
    let none = Batch::new(0).solve(Vec::<f64>::new(), |_| Problem::new(&model, 1.0, 10));
    assert!(none.is_empty());
}

/// Jobs of every scheme (0 to 3 interior stages) and of several grids, interleaved so that a
/// worker's workspace meets each change: every job gives bit for bit its solo solve, on 1,
/// 2, 3 and 7 threads, with independent jobs and with chains (the warm start of a chain
/// crosses schemes and grids).
#[test]
fn mixed_schemes_and_grids_give_the_same_results_on_any_number_of_threads() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let model = transfer.polar_model();
    let jobs: Vec<(Scheme, usize)> = [
        Scheme::Gauss2,
        Scheme::Gauss3,
        Scheme::Midpoint,
        Scheme::Lobatto3,
        Scheme::Gauss4,
        Scheme::Lobatto5,
    ]
    .iter()
    .flat_map(|&s| [(s, 24), (s, 32)])
    .collect();
    let problem =
        |&(scheme, steps): &(Scheme, usize)| transfer.polar_problem(&model, steps).scheme(scheme);
    let solo: Vec<f64> = jobs
        .iter()
        .map(|j| problem(j).solve().unwrap().cost())
        .collect();
    for chain in [1, 4] {
        let reference: Vec<f64> = Batch::new(1)
            .chains(chain)
            .solve(&jobs, |job| problem(job))
            .into_iter()
            .map(|r| r.unwrap().cost())
            .collect();
        if chain == 1 {
            assert_eq!(reference, solo, "independent jobs are their solo solves");
        }
        for threads in [2, 3, 7] {
            let costs: Vec<f64> = Batch::new(threads)
                .chains(chain)
                .solve(&jobs, |job| problem(job))
                .into_iter()
                .map(|r| r.unwrap().cost())
                .collect();
            assert_eq!(costs, reference, "chains of {chain} on {threads} threads");
        }
    }
}
