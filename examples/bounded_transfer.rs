//! The paper's low-thrust transfer with the thrust bounded: the polar transfer from r = 1 to
//! r = 2 at the Hohmann time with `|u| ≤ ū`, ū = 0.158391 = 0.6 of the unbounded optimum's
//! peak (MATH.md §13). The bound saturates at both ends of the transfer: `u = +ū` on
//! `[0, t₁]` and `[t₂, T]`, unsaturated between (the direct reference,
//! `scripts/reference/bounded_transfer.py`: J = 0.0509216494174, t₁ = 1.34770,
//! t₂ = 4.42418).
//!
//! ```text
//! cargo run --release --example bounded_transfer -- [--steps N] [--scheme NAME] [--json] [--out DIR]
//! ```
//!
//! Prints a summary (both costs, the saturated arcs located on the grid, the Noether drift,
//! the replay miss), writes `bounded_transfer.csv` and `bounded_transfer.svg` to `DIR`
//! (default `target/bounded_transfer`), and with `--json` prints one JSON object as the last
//! line.

#[path = "support/gallery.rs"]
mod gallery;
#[path = "support/svg.rs"]
mod svg;

use std::error::Error;
use std::time::Instant;

use ocp::models::{OrbitPolar, OrbitTransfer};
use ocp::prelude::*;

const NAME: &str = "bounded_transfer";
const U_MAX: f64 = 0.158_391;
const TRANSFER: OrbitTransfer = OrbitTransfer {
    r_target: 2.0,
    revolutions: 0.5,
};
const MODEL: OrbitPolar = OrbitPolar { mu: 1.0 };

fn problem(steps: usize, scheme: Scheme) -> Problem<'static, OrbitPolar, 2, 1> {
    TRANSFER.polar_problem(&MODEL, steps).scheme(scheme)
}

/// The saturated arcs `[start, end]` of the controls at their quadrature nodes: where
/// `|u| = ū` to round-off.
fn saturated_arcs(sol: &Solution<2, 1>) -> Vec<(f64, f64)> {
    let mut arcs: Vec<(f64, f64)> = vec![];
    let mut open = false;
    for (t, u) in sol.control_times.iter().zip(&sol.controls) {
        let on_bound = (u[0].abs() - U_MAX).abs() <= 1e-12;
        match (on_bound, open) {
            (true, false) => arcs.push((*t, *t)),
            (true, true) => arcs.last_mut().into_iter().for_each(|a| a.1 = *t),
            _ => {}
        }
        open = on_bound;
    }
    arcs
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = gallery::args_or_exit(NAME, 100, false);
    let unbounded = problem(args.steps, args.scheme).solve()?;
    let start = Instant::now();
    let (cold, cold_history) = gallery::recording_residuals(|record| {
        problem(args.steps, args.scheme)
            .control_bounds([-U_MAX], [U_MAX])
            .solver()
            .on_iteration(record)
            .solve()
    });
    let sol = cold?;
    let solve_seconds = start.elapsed().as_secs_f64();
    let route = gallery::default_route(&sol, cold_history);
    let n = sol.steps();
    let misses = gallery::replay_misses(&sol, &MODEL, &[n, 4 * n, 16 * n])?;
    let peak = unbounded
        .controls
        .iter()
        .fold(0.0_f64, |m, u| m.max(u[0].abs()));
    let arcs = saturated_arcs(&sol);
    let drift = sol.noether_drift(0).unwrap_or(f64::NAN);
    println!(
        "Polar transfer r = 1 → 2 at the Hohmann time T = {:.6}, thrust bounded |u| ≤ {U_MAX}",
        sol.horizon
    );
    gallery::print_solve(&sol, &route, solve_seconds);
    println!(
        "  unbounded: J = {:.10}, max |u| = {peak:.6} (the bound is {:.3} of it)",
        unbounded.cost(),
        U_MAX / peak
    );
    for (a, b) in &arcs {
        println!("  saturated u = +ū on [{a:.4}, {b:.4}] (quadrature nodes)");
    }
    println!(
        "  certificate {:?}, Noether drift {drift:.2e}",
        sol.certificate().extremal
    );
    for (k, miss) in &misses {
        println!("  replay with {k} RK4 steps: miss {miss:.2e}");
    }
    let picture = svg::render_grid(&panels(&sol, &unbounded, &route), 260.0, 2);
    gallery::write_outputs(&args.out, NAME, &sol, &picture)?;
    if args.json {
        let flat: Vec<f64> = arcs.iter().flat_map(|(a, b)| [*a, *b]).collect();
        gallery::json_base(NAME, &sol, &route, solve_seconds)
            .number("u_max", U_MAX)
            .number("unbounded_cost", unbounded.cost())
            .number("unbounded_peak", peak)
            .numbers("saturated_arcs", &flat)
            .number("noether_drift", drift)
            .numbers(
                "replay_misses",
                &misses.iter().map(|m| m.1).collect::<Vec<_>>(),
            )
            .print();
    }
    Ok(())
}

/// The two orbits in the plane, u(t) and |u(t)| against the bound for both solutions, and the
/// Newton residuals.
fn panels(
    sol: &Solution<2, 1>,
    unbounded: &Solution<2, 1>,
    route: &gallery::Route,
) -> Vec<svg::Panel> {
    let t = sol.horizon;
    let samples = |s: &Solution<2, 1>, f: &dyn Fn(&Solution<2, 1>, f64) -> (f64, f64)| {
        (0..=400)
            .map(|i| f(s, t * i as f64 / 400.0))
            .collect::<Vec<_>>()
    };
    let plane = |s: &Solution<2, 1>, t: f64| {
        let q = s.q_at(t);
        (q[0] * q[1].cos(), q[0] * q[1].sin())
    };
    let control = |s: &Solution<2, 1>, t: f64| (t, s.u_at(t)[0]);
    let magnitude = |s: &Solution<2, 1>, t: f64| (t, s.u_at(t)[0].abs());
    let bound = |v: f64| vec![(0.0, v), (t, v)];
    vec![
        svg::Panel {
            equal_axes: true,
            ..svg::curves(
                "orbit in the plane",
                "x",
                "y",
                vec![
                    ("bounded".into(), "crimson", samples(sol, &plane)),
                    ("unbounded".into(), "steelblue", samples(unbounded, &plane)),
                ],
            )
        },
        svg::curves(
            "control u(t)",
            "t",
            "u",
            vec![
                ("bounded".into(), "crimson", samples(sol, &control)),
                (
                    "unbounded".into(),
                    "steelblue",
                    samples(unbounded, &control),
                ),
                ("±ū".into(), "gray", bound(U_MAX)),
                ("".into(), "gray", bound(-U_MAX)),
            ],
        ),
        svg::curves(
            "thrust magnitude |u(t)|",
            "t",
            "|u|",
            vec![
                ("bounded".into(), "crimson", samples(sol, &magnitude)),
                (
                    "unbounded".into(),
                    "steelblue",
                    samples(unbounded, &magnitude),
                ),
                ("ū".into(), "gray", bound(U_MAX)),
            ],
        ),
        gallery::residual_panel(sol, route),
    ]
}
