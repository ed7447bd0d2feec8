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
//! `target/acrobot`), and with `--json` prints one JSON object as the last line. Newton from
//! the default guess fails, with every fallback of `problem.solve()`; a multi-start over 40
//! swing guesses finds certified minima, and the example keeps the cheapest one that persists
//! under grid refinement (see docs/GALLERY.md).

#[path = "support/gallery.rs"]
mod gallery;
#[path = "support/svg.rs"]
mod svg;

use std::error::Error;
use std::f64::consts::PI;
use std::time::Instant;

use ocp::Extremal;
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
/// Where the default solve fails, the certified minima of a multi-start over [`SWINGS`] are
/// tried in order of cost, and the first that persists under the refinement is kept (a
/// minimum of the coarse grid that has no counterpart on the finer ones is an artefact of the
/// grid).
fn solve(
    args: &gallery::Args,
    horizon: f64,
) -> Result<(Solution<2, 1>, gallery::Route), Box<dyn Error>> {
    let first = FIRST_GRID.min(args.steps);
    let coarse = problem(first, args.scheme, horizon);
    let (cold, cold_history) =
        gallery::recording_residuals(|record| coarse.solver().on_iteration(record).solve());
    let error = match cold {
        Ok(sol) => {
            let route = gallery::default_route(&sol, cold_history);
            return refine(args, horizon, sol, route);
        }
        Err(error) => error,
    };
    let paths = swing_paths(horizon);
    let guesses: Vec<Guess<'_, 2, 1>> = paths.iter().map(|p| Guess::path(p.as_ref())).collect();
    let found = ocp::Batch::new(2).multi_start(|| coarse, &guesses);
    let minima = found
        .extremals
        .iter()
        .filter(|e| e.extremal == Extremal::Minimum);
    for (tried, extremal) in minima.enumerate() {
        let guess = guesses[extremal.first_guess].clone();
        let Ok(sol) = coarse.solver().initial_guess(guess).solve() else {
            continue;
        };
        let description = format!(
            "by a multi-start over {} swing guesses after the default solve failed ({error}): \
             its certified minimum number {} by cost (J = {:.4}; {} failed guesses)",
            guesses.len(),
            tried + 1,
            sol.cost(),
            found.failures.len()
        );
        let route = gallery::Route {
            description,
            default_guess_converged: false,
            stages: 0,
            path: vec![],
            cold_history: cold_history.clone(),
        };
        if let Ok(refined) = refine(args, horizon, sol, route) {
            return Ok(refined);
        }
    }
    Err(format!(
        "no certified minimum of the multi-start persists to N = {}",
        args.steps
    )
    .into())
}

/// Warm-started solves on grids doubling from the solution's up to the requested one.
fn refine(
    args: &gallery::Args,
    horizon: f64,
    mut sol: Solution<2, 1>,
    mut route: gallery::Route,
) -> Result<(Solution<2, 1>, gallery::Route), Box<dyn Error>> {
    let first = sol.steps();
    let mut steps = first;
    while steps < args.steps {
        steps = (2 * steps).min(args.steps);
        let mut finer = problem(steps, args.scheme, horizon)
            .solver()
            .initial_guess(Guess::Solution(&sol));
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

/// Guesses `q = (πs + a sin kπs, 1.5 a sin (k+1)πs)`, `s = t/T`, `λ = 0`, for
/// `a = −3, −2.4, … 2.4` and `k = 1 … 4`: swings of both links of several sizes and shapes.
const SWINGS: [(f64, f64); 40] = {
    let mut out = [(0.0, 0.0); 40];
    let mut i = 0;
    while i < 40 {
        out[i] = (-3.0 + 0.6 * (i % 10) as f64, (1 + i / 10) as f64);
        i += 1;
    }
    out
};

/// The paths of [`SWINGS`] over `horizon`.
fn swing_paths(horizon: f64) -> Vec<Box<dyn Fn(f64) -> [f64; 2] + Sync>> {
    (SWINGS.iter())
        .map(|&(a, k)| {
            Box::new(move |t: f64| {
                let s = t / horizon;
                let q1 = PI * s + a * (k * PI * s).sin();
                [q1, 1.5 * a * ((k + 1.0) * PI * s).sin()]
            }) as Box<dyn Fn(f64) -> [f64; 2] + Sync>
        })
        .collect()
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
