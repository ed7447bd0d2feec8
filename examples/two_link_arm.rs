//! A fully actuated planar two-link arm (two uniform 1 kg, 1 m rods, a torque at each joint)
//! swings from hanging at rest to the raised pose θ₁ = θ₂ = π/2 at rest (upper arm
//! horizontal, forearm pointing up) in T = 2 s with minimal ∫ ½ |u|². d = m = 2.
//!
//! ```text
//! cargo run --release --example two_link_arm -- [--steps N] [--scheme NAME] [--json] [--out DIR]
//! ```
//!
//! Prints a summary, writes `two_link_arm.csv` and `two_link_arm.svg` to `DIR` (default
//! `target/two_link_arm`), and with `--json` prints one JSON object as the last line.

#[path = "support/gallery.rs"]
mod gallery;
#[path = "support/svg.rs"]
mod svg;

use std::error::Error;
use std::f64::consts::FRAC_PI_2;
use std::time::Instant;

use ocp::models::{TwoLinkArm, TwoLinkParameters};
use ocp::prelude::*;
use ocp::{ContinuationOptions, continuation};

const NAME: &str = "two_link_arm";
const HORIZON: f64 = 2.0;
const RAISED: [f64; 2] = [FRAC_PI_2, FRAC_PI_2];
const MODEL: TwoLinkArm = TwoLinkArm {
    links: TwoLinkParameters::UNIFORM_RODS,
};

/// From hanging at rest to the raised pose at rest.
fn problem(model: &TwoLinkArm, steps: usize, scheme: Scheme) -> Problem<'_, TwoLinkArm, 2, 2> {
    Problem::new(model, HORIZON, steps)
        .scheme(scheme)
        .initial([0.0, 0.0], [0.0, 0.0])
        .final_conditions(Final::fixed(RAISED, [0.0, 0.0]))
}

/// The arm under gravity `g` (the rods unchanged).
fn arm_with_gravity(gravity: f64) -> TwoLinkArm {
    let mut links = MODEL.links;
    links.gravity = gravity;
    TwoLinkArm { links }
}

/// The swing from the default guess; if Newton does not converge from there, by continuation
/// in the gravitational acceleration from g = 0 (a weightless arm, whose swing Newton finds
/// from the default guess) to 9.81, each stage warm-started from the last.
fn solve(args: &gallery::Args) -> Result<(Solution<2, 2>, gallery::Route), Box<dyn Error>> {
    let (cold, cold_history) = gallery::recording_residuals(|record| {
        problem(&MODEL, args.steps, args.scheme)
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
    gallery::print_cold_failure(&error, "continuing in g from 0");
    let mut path = vec![];
    let sol = continuation(
        0.0,
        MODEL.links.gravity,
        ContinuationOptions {
            initial_step: 2.0,
            ..Default::default()
        },
        |gravity, previous| {
            let model = arm_with_gravity(gravity);
            let p = problem(&model, args.steps, args.scheme);
            match previous {
                Some(prev) => p.solver().initial_guess(Guess::Solution(prev)).solve(),
                None => p.solve(),
            }
        },
        |stage| match &stage.outcome {
            Ok((iterations, cost)) => {
                println!(
                    "    g = {:.3}: {iterations} iterations, J = {cost:.6}",
                    stage.parameter
                );
                path.push((stage.parameter, *cost));
            }
            Err(_) => println!(
                "    g = {:.3}: no convergence, shorter step",
                stage.parameter
            ),
        },
    )?;
    let description = format!("continuation in g from 0: {} stages", path.len());
    let route = gallery::Route {
        description,
        default_guess_converged: false,
        stages: path.len(),
        path,
        cold_history,
    };
    Ok((sol, route))
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = gallery::args_or_exit(NAME, 200, false);
    let start = Instant::now();
    let (sol, route) = solve(&args)?;
    let solve_seconds = start.elapsed().as_secs_f64();
    let n = sol.steps();
    let misses = gallery::replay_misses(&sol, &MODEL, &[n, 4 * n, 16 * n])?;
    let rows = gallery::refinement_study(&MODEL, &sol, gallery::RK4_PER_STEP, |steps, fine| {
        let guess = Guess::Solution(fine);
        problem(&MODEL, steps, args.scheme)
            .solver()
            .initial_guess(guess)
            .solve()
    })?;
    println!(
        "two-link arm: two uniform rods 1 kg, 1 m, g = {}; hanging → θ = (π/2, π/2) at rest, T = {HORIZON}",
        MODEL.links.gravity
    );
    gallery::print_solve(&sol, &route, solve_seconds);
    let peak = sol.controls.iter().fold([0.0_f64; 2], |a, u| {
        [a[0].max(u[0].abs()), a[1].max(u[1].abs())]
    });
    println!(
        "  peak torques |u₁| {:.3} N·m (shoulder), |u₂| {:.3} N·m (elbow)",
        peak[0], peak[1]
    );
    gallery::print_replay(&misses, &rows);
    let picture = svg::render_grid(&panels(&sol, &route, &rows), 260.0, 3);
    gallery::write_outputs(&args.out, NAME, &sol, &picture)?;
    if args.json {
        gallery::json_base(NAME, &sol, &route, solve_seconds)
            .numbers("peak_torque", &peak)
            .replay(&misses, &rows)
            .print();
    }
    Ok(())
}

/// The arm at nine instants, the torques, the joint angles, the continuation path, the
/// Newton residuals and the replay miss against N.
fn panels(
    sol: &Solution<2, 2>,
    route: &gallery::Route,
    rows: &[gallery::GridRow],
) -> Vec<svg::Panel> {
    let title = "swing, t = 0 (light) … T (dark)";
    vec![
        gallery::two_link_snapshots(title, &MODEL.links, HORIZON, |t| sol.q_at(t)),
        svg::curves(
            "joint torques u(t)",
            "t [s]",
            "u [N·m]",
            vec![
                ("u₁ shoulder".into(), "darkgreen", gallery::control(sol, 0)),
                ("u₂ elbow".into(), "steelblue", gallery::control(sol, 1)),
            ],
        ),
        svg::curves(
            "joint angles",
            "t [s]",
            "θ [rad]",
            vec![
                ("θ₁".into(), "crimson", gallery::coordinate(sol, 0)),
                ("θ₂".into(), "steelblue", gallery::coordinate(sol, 1)),
            ],
        ),
        svg::curves(
            "continuation in g (accepted stages)",
            "g [m/s²]",
            "J",
            vec![("J(g)".into(), "purple", route.path.clone())],
        ),
        gallery::residual_panel(sol, route),
        gallery::miss_panel(rows, sol.scheme.order()),
    ]
}
