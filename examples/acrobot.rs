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
    let motor = gallery::SingleMotor {
        name: NAME,
        title: format!(
            "acrobot swing-up: two uniform rods 1 kg, 1 m, g = {}, elbow motor only; hanging → upright at rest, T = {horizon}",
            MODEL.links.gravity
        ),
        joint: "elbow",
    };
    gallery::finish_double_pendulum(
        (&args, &motor),
        (&MODEL, &MODEL.links),
        (&sol, &route, solve_seconds),
        |steps| problem(steps, args.scheme, horizon),
    )
}
