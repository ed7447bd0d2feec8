//! Cart-pole swing-up: a cart on a rail pushed by one horizontal force brings the pole from
//! hanging at rest to upright at rest, the cart back at x = 0, in T = 2 s (`--horizon`) with
//! minimal ∫ ½ u².
//! Under-actuated (d = 2, m = 1); the rail's translation symmetry gives a Noether momentum.
//!
//! ```text
//! cargo run --release --example cart_pole -- [--steps N] [--scheme NAME] [--horizon T] [--json] [--out DIR]
//! ```
//!
//! Prints a summary, writes `cart_pole.csv` and `cart_pole.svg` to `DIR` (default
//! `target/cart_pole`), and with `--json` prints one JSON object as the last line.

#[path = "support/gallery.rs"]
mod gallery;
#[path = "support/svg.rs"]
mod svg;

use std::error::Error;
use std::f64::consts::PI;
use std::time::Instant;

use ocp::models::CartPole;
use ocp::prelude::*;
use ocp::{ContinuationOptions, continuation};

const NAME: &str = "cart_pole";
const DEFAULT_HORIZON: f64 = 2.0;
const MODEL: CartPole = CartPole {
    cart_mass: 1.0,
    pole_mass: 0.3,
    length: 0.5,
    gravity: 9.81,
};

/// From hanging at rest at x = 0 to the pole at angle `theta_target` at rest, x(T) = 0.
fn problem(
    steps: usize,
    scheme: Scheme,
    horizon: f64,
    theta_target: f64,
) -> Problem<'static, CartPole, 2, 1> {
    Problem::new(&MODEL, horizon, steps)
        .scheme(scheme)
        .initial([0.0, 0.0], [0.0, 0.0])
        .final_conditions(Final::fixed([0.0, theta_target], [0.0, 0.0]))
}

/// The swing-up from the default guess (cubic interpolation of q, λ = 0); if Newton does not
/// converge from there, by continuation in the target angle θ_T from 0 (the pole at rest
/// hanging, where u = 0 is optimal) to π.
fn solve(
    args: &gallery::Args,
    horizon: f64,
) -> Result<(Solution<2, 1>, gallery::Route), Box<dyn Error>> {
    let (cold, cold_history) = gallery::recording_residuals(|record| {
        problem(args.steps, args.scheme, horizon, PI)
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
    gallery::print_cold_failure(&error, "continuing in θ_T from 0");
    let mut path = vec![];
    let sol = continuation(
        0.0,
        PI,
        ContinuationOptions {
            initial_step: PI / 4.0,
            ..Default::default()
        },
        |theta, previous| {
            let p = problem(args.steps, args.scheme, horizon, theta);
            match previous {
                Some(prev) => p.solver().initial_guess(Guess::Solution(prev)).solve(),
                None => p.solve(),
            }
        },
        |stage| match &stage.outcome {
            Ok((iterations, cost)) => {
                let theta = stage.parameter;
                println!("    θ_T = {theta:.4}: {iterations} iterations, J = {cost:.6}");
                path.push((theta, *cost));
            }
            Err(_) => println!(
                "    θ_T = {:.4}: no convergence, shorter step",
                stage.parameter
            ),
        },
    )?;
    let description = format!("continuation in θ_T: {} stages", path.len());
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
    let args = gallery::args_or_exit(NAME, 200, true);
    let horizon = args.horizon.unwrap_or(DEFAULT_HORIZON);
    let start = Instant::now();
    let (sol, route) = solve(&args, horizon)?;
    let solve_seconds = start.elapsed().as_secs_f64();
    let n = sol.steps();
    let replay_steps = [n, 4 * n, 16 * n];
    let misses = gallery::replay_misses(&sol, &MODEL, &replay_steps)?;
    let rows = gallery::refinement_study(&MODEL, &sol, gallery::RK4_PER_STEP, |steps, fine| {
        let guess = Guess::Solution(fine);
        problem(steps, args.scheme, horizon, PI)
            .solver()
            .initial_guess(guess)
            .solve()
    })?;
    let noether = sol.noether_drift(0).unwrap_or(f64::NAN);
    print_summary(&sol, &route, solve_seconds, noether);
    gallery::print_replay(&misses, &rows);
    let picture = svg::render_grid(&panels(&sol, &route, &rows), 260.0, 3);
    gallery::write_outputs(&args.out, NAME, &sol, &picture)?;
    if args.json {
        gallery::json_base(NAME, &sol, &route, solve_seconds)
            .number("noether_drift", noether)
            .replay(&misses, &rows)
            .print();
    }
    Ok(())
}

fn print_summary(sol: &Solution<2, 1>, route: &gallery::Route, seconds: f64, noether: f64) {
    let m = MODEL;
    println!(
        "cart-pole swing-up: cart {} kg, pole {} kg at {} m; hanging → upright at rest, x(T) = 0, T = {}",
        m.cart_mass, m.pole_mass, m.length, sol.horizon
    );
    gallery::print_solve(sol, route, seconds);
    let peak = sol.controls.iter().fold(0.0_f64, |a, u| a.max(u[0].abs()));
    let reach = (0..=sol.steps()).fold(0.0_f64, |a, k| a.max(sol.q(k)[0].abs()));
    println!("  peak force |u| {peak:.3} N, cart travel max |x| {reach:.3} m");
    println!(
        "  Noether (rail translation): I_0 = {:.6}, max |I_k − I_0| = {noether:.2e}",
        sol.momentum_maps[0][0]
    );
}

/// The cart and pole at nine instants, the force, the coordinates, the Noether drift, the
/// Newton residuals and the replay miss against N.
fn panels(
    sol: &Solution<2, 1>,
    route: &gallery::Route,
    rows: &[gallery::GridRow],
) -> Vec<svg::Panel> {
    vec![
        snapshots(sol),
        svg::curves(
            "force on the cart u(t)",
            "t [s]",
            "u [N]",
            vec![("u".into(), "darkgreen", gallery::control(sol, 0))],
        ),
        svg::curves(
            "coordinates",
            "t [s]",
            "x [m], θ [rad]",
            vec![
                ("x".into(), "steelblue", gallery::coordinate(sol, 0)),
                ("θ".into(), "crimson", gallery::coordinate(sol, 1)),
            ],
        ),
        svg::curves(
            "Noether drift (rail translation)",
            "t [s]",
            "I_k − I_0",
            vec![("I − I_0".into(), "purple", gallery::noether_drift(sol, 0))],
        ),
        gallery::residual_panel(sol, route),
        gallery::miss_panel(rows, sol.scheme.order()),
    ]
}

/// The cart (a box on the rail) and the pole at nine instants, light to dark, with the path
/// of the pole's tip.
fn snapshots(sol: &Solution<2, 1>) -> svg::Panel {
    let l = MODEL.length;
    let tip = |t: f64| {
        let q = sol.q_at(t);
        (q[0] + l * q[1].sin(), -l * q[1].cos())
    };
    let figure = |t: f64| {
        let x = sol.q_at(t)[0];
        let (w, h) = (0.12, 0.06);
        let cart = [
            (x - w, -h),
            (x + w, -h),
            (x + w, h),
            (x - w, h),
            (x - w, -h),
        ];
        // Back along the box's left side to the hinge, then up the pole.
        let mut figure = cart.to_vec();
        figure.extend([(x - w, 0.0), (x, 0.0), tip(t)]);
        figure
    };
    let figures = (0..9)
        .map(|i| figure(sol.horizon * i as f64 / 8.0))
        .collect();
    let mut series = svg::snapshots(figures);
    let tip_path = (0..=200)
        .map(|i| tip(sol.horizon * i as f64 / 200.0))
        .collect();
    series.push(("pole tip".into(), "orange", tip_path));
    series.push(("rail".into(), "gray", vec![(-1.0, -0.07), (1.0, -0.07)]));
    svg::Panel {
        title: "swing-up, t = 0 (light) … T (dark)".into(),
        x_label: "x [m]".into(),
        y_label: "height [m]".into(),
        series,
        equal_axes: true,
    }
}
