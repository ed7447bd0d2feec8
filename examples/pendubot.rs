//! Pendubot swing-up: a double pendulum (two uniform 1 kg, 1 m rods) with one motor at the
//! shoulder and a free elbow goes from hanging at rest to balancing upright at rest,
//! θ = (π, 0), in T = 2 s with minimal ∫ ½ u². Under-actuated (d = 2, m = 1).
//!
//! ```text
//! cargo run --release --example pendubot -- [--steps N] [--scheme NAME] [--horizon T] [--json] [--out DIR]
//! ```
//!
//! Prints a summary, writes `pendubot.csv` and `pendubot.svg` to `DIR` (default
//! `target/pendubot`), and with `--json` prints one JSON object as the last line. A horizon
//! from which Newton does not find the swing-up (e.g. `--horizon 2.5`) is reached by
//! continuation in T from 2 s.

#[path = "support/gallery.rs"]
mod gallery;
#[path = "support/svg.rs"]
mod svg;

use std::error::Error;
use std::f64::consts::PI;
use std::time::Instant;

use ocp::models::{Pendubot, TwoLinkParameters};
use ocp::prelude::*;
use ocp::{ContinuationOptions, continuation};

const NAME: &str = "pendubot";
const DEFAULT_HORIZON: f64 = 2.0;
const UPRIGHT: [f64; 2] = [PI, 0.0];
const MODEL: Pendubot = Pendubot {
    links: TwoLinkParameters::UNIFORM_RODS,
};

/// From hanging at rest to upright at rest in `horizon`.
fn problem(steps: usize, scheme: Scheme, horizon: f64) -> Problem<'static, Pendubot, 2, 1> {
    Problem::new(&MODEL, horizon, steps)
        .scheme(scheme)
        .initial([0.0, 0.0], [0.0, 0.0])
        .final_conditions(Final::fixed(UPRIGHT, [0.0, 0.0]))
}

/// The swing-up from the default guess; if Newton does not converge from there, by
/// continuation in the horizon from T = 2 s (where it does), each stage warm-started from the
/// last (resampled in t/T).
fn solve(
    args: &gallery::Args,
    horizon: f64,
) -> Result<(Solution<2, 1>, gallery::Route), Box<dyn Error>> {
    let (cold, cold_history) = gallery::recording_residuals(|record| {
        problem(args.steps, args.scheme, horizon)
            .solver()
            .on_iteration(record)
            .solve()
    });
    let error = match cold {
        Ok(sol) => {
            let route = gallery::default_route(&sol, cold_history);
            return Ok((sol, route));
        }
        Err(error) => error,
    };
    let next = format!("continuing in T from {DEFAULT_HORIZON}");
    gallery::print_cold_failure(&error, &next);
    let mut path = vec![];
    let sol = continuation(
        DEFAULT_HORIZON,
        horizon,
        ContinuationOptions {
            initial_step: 0.1,
            ..Default::default()
        },
        |t, previous| {
            let p = problem(args.steps, args.scheme, t);
            match previous {
                Some(prev) => p.solver().initial_guess(Guess::Solution(prev)).solve(),
                None => p.solve(),
            }
        },
        |stage| match &stage.outcome {
            Ok((iterations, cost)) => {
                let t = stage.parameter;
                println!("    T = {t:.4}: {iterations} iterations, J = {cost:.6}");
                path.push((t, *cost));
            }
            Err(_) => println!(
                "    T = {:.4}: no convergence, shorter step",
                stage.parameter
            ),
        },
    )?;
    let route = gallery::Route {
        description: format!(
            "continuation in T from {DEFAULT_HORIZON} s: {} stages",
            path.len()
        ),
        default_guess_converged: false,
        stages: path.len(),
        path,
        cold_history,
    };
    Ok((sol, route))
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = gallery::args_or_exit(NAME, 200, true);
    let horizon = args.horizon.unwrap_or(DEFAULT_HORIZON);
    let start = Instant::now();
    let (sol, route) = solve(&args, horizon)?;
    let solve_seconds = start.elapsed().as_secs_f64();
    let motor = gallery::SingleMotor {
        name: NAME,
        title: format!(
            "pendubot swing-up: two uniform rods 1 kg, 1 m, g = {}, shoulder motor only; hanging → upright at rest, T = {horizon}",
            MODEL.links.gravity
        ),
        joint: "shoulder",
    };
    gallery::finish_double_pendulum(
        (&args, &motor),
        (&MODEL, &MODEL.links),
        (&sol, &route, solve_seconds),
        |steps| problem(steps, args.scheme, horizon),
    )
}
