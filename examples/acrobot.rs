//! Acrobot swing-up: a double pendulum (two uniform 1 kg, 1 m rods) with one motor at the
//! elbow and a free shoulder goes from hanging at rest to balancing upright at rest,
//! θ = (π, 0), in T = 5 s with minimal ∫ ½ u². Under-actuated (d = 2, m = 1), and harder than
//! the pendubot: the shoulder swings only through the reaction of the elbow.
//!
//! ```text
//! cargo run --release --example acrobot -- [--steps N] [--scheme NAME] [--horizon T] [--json] [--out DIR]
//! ```
//!
//! Prints a summary, writes `acrobot.csv` and `acrobot.svg` to `DIR` (default
//! `target/acrobot`), and with `--json` prints one JSON object as the last line. Plain Newton
//! from the default guess fails; `problem.solve()` reaches a certified minimum through its
//! inertia-controlled fallback (for T = 5 s; for T ≤ 4 s it takes a multi-start, see
//! docs/GALLERY.md).

#[path = "support/gallery.rs"]
mod gallery;
#[path = "support/svg.rs"]
mod svg;

use std::error::Error;
use std::f64::consts::PI;
use std::time::Instant;

use ocp::models::{Acrobot, TwoLinkParameters};
use ocp::prelude::*;

const NAME: &str = "acrobot";
const DEFAULT_HORIZON: f64 = 5.0;
const UPRIGHT: [f64; 2] = [PI, 0.0];
const MODEL: Acrobot = Acrobot {
    links: TwoLinkParameters::UNIFORM_RODS,
};

/// From hanging at rest to upright at rest in `horizon`.
fn problem(steps: usize, scheme: Scheme, horizon: f64) -> Problem<'static, Acrobot, 2, 1> {
    Problem::new(&MODEL, horizon, steps)
        .scheme(scheme)
        .initial([0.0, 0.0], [0.0, 0.0])
        .final_conditions(Final::fixed(UPRIGHT, [0.0, 0.0]))
}

/// Steps of the grid the swing-up is first found on.
const FIRST_GRID: usize = 100;

/// The swing-up by `problem.solve()` from the default guess (with its fallbacks) on
/// [`FIRST_GRID`] steps, then on finer grids by doubling up to the requested one, each
/// warm-started from the last (from the default guess Newton does not find it on fine grids).
fn solve(
    args: &gallery::Args,
    horizon: f64,
) -> Result<(Solution<2, 1>, gallery::Route), Box<dyn Error>> {
    let first = FIRST_GRID.min(args.steps);
    let (cold, cold_history) = gallery::recording_residuals(|record| {
        problem(first, args.scheme, horizon)
            .on_iteration(record)
            .solve()
    });
    let mut sol = cold?;
    let mut route = gallery::default_route(&sol, cold_history);
    let mut steps = first;
    while steps < args.steps {
        steps = (2 * steps).min(args.steps);
        let mut finer = problem(steps, args.scheme, horizon).initial_guess(Guess::Solution(&sol));
        let next = finer.solve()?;
        route.path.push((steps as f64, next.cost()));
        sol = next;
    }
    if steps > first {
        route.description = format!(
            "{} on N = {first}, then warm-started on N = {}",
            route.description,
            (route.path.iter().map(|(n, _)| format!("{n}")))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok((sol, route))
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = gallery::args_or_exit(NAME, 400, true);
    let horizon = args.horizon.unwrap_or(DEFAULT_HORIZON);
    let start = Instant::now();
    let (sol, route) = solve(&args, horizon)?;
    let solve_seconds = start.elapsed().as_secs_f64();
    let n = sol.steps();
    let misses = gallery::replay_misses(&sol, &MODEL, &[n, 4 * n, 16 * n])?;
    let rows = gallery::refinement_study(&MODEL, &sol, gallery::RK4_PER_STEP, |steps, fine| {
        let guess = Guess::Solution(fine);
        problem(steps, args.scheme, horizon)
            .initial_guess(guess)
            .solve()
    })?;
    println!(
        "acrobot swing-up: two uniform rods 1 kg, 1 m, g = {}, elbow motor only; hanging → upright at rest, T = {horizon}",
        MODEL.links.gravity
    );
    gallery::print_solve(&sol, &route, solve_seconds);
    let peak = sol.controls.iter().fold(0.0_f64, |a, u| a.max(u[0].abs()));
    println!("  peak elbow torque |u| {peak:.3} N·m");
    gallery::print_replay(&misses, &rows);
    let picture = svg::render_grid(&panels(&sol, &route, &rows), 260.0, 3);
    gallery::write_outputs(&args.out, NAME, &sol, &picture)?;
    if args.json {
        gallery::json_base(NAME, &sol, &route, solve_seconds)
            .number("peak_torque", peak)
            .replay(&misses, &rows)
            .print();
    }
    Ok(())
}

/// The pendulum at nine instants, the torque, the angles, the mechanical energy, the Newton
/// residuals and the replay miss against N.
fn panels(
    sol: &Solution<2, 1>,
    route: &gallery::Route,
    rows: &[gallery::GridRow],
) -> Vec<svg::Panel> {
    let links = MODEL.links;
    let title = "swing-up, t = 0 (light) … T (dark)";
    let energy = (0..=sol.steps())
        .map(|k| {
            let (q, v) = (sol.q(k), sol.v(k));
            (sol.times[k], links.energy([q[0], q[1]], [v[0], v[1]]))
        })
        .collect();
    vec![
        gallery::two_link_snapshots(title, &links, sol.horizon, |t| sol.q_at(t)),
        svg::curves(
            "elbow torque u(t)",
            "t [s]",
            "u [N·m]",
            vec![("u".into(), "darkgreen", gallery::control(sol, 0))],
        ),
        svg::curves(
            "joint angles",
            "t [s]",
            "θ [rad]",
            vec![
                ("θ₁ shoulder".into(), "crimson", gallery::coordinate(sol, 0)),
                ("θ₂ elbow".into(), "steelblue", gallery::coordinate(sol, 1)),
            ],
        ),
        svg::curves(
            "mechanical energy",
            "t [s]",
            "E [J]",
            vec![("E".into(), "purple", energy)],
        ),
        gallery::residual_panel(sol, route),
        gallery::miss_panel(rows, sol.scheme.order()),
    ]
}
