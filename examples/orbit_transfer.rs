//! The planar low-thrust orbital transfer of the paper: from the circular orbit r = 1 to
//! r = r_T (μ = 1) with minimal ∫ ½ u², the final angle free.
//!
//! ```text
//! cargo run --release --example orbit_transfer -- [--steps N] [--rt R] [--d D]
//!     [--cartesian] [--scheme midpoint|trapezoidal|lobatto3..5|gauss2..4] [--json] [--out DIR]
//! ```
//!
//! Prints a summary, writes the trajectory as CSV and a picture (SVG) to `DIR` (default
//! `target/orbit_transfer`), and with `--json` prints one JSON object as the last line.

#[path = "support/svg.rs"]
mod svg;

use std::time::Instant;

use ocp::models::OrbitTransfer;
use ocp::prelude::*;
use ocp::{ContinuationOptions, continuation};

struct Args {
    steps: usize,
    r_target: f64,
    revolutions: f64,
    cartesian: bool,
    scheme: Scheme,
    json: bool,
    out: std::path::PathBuf,
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args {
        steps: 1000,
        r_target: 2.0,
        revolutions: 0.5,
        cartesian: false,
        scheme: Scheme::Midpoint,
        json: false,
        out: "target/orbit_transfer".into(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value"));
        match a.as_str() {
            "--steps" => {
                args.steps = value("--steps")?
                    .parse()
                    .map_err(|e| format!("--steps: {e}"))?
            }
            "--rt" => args.r_target = value("--rt")?.parse().map_err(|e| format!("--rt: {e}"))?,
            "--d" => args.revolutions = value("--d")?.parse().map_err(|e| format!("--d: {e}"))?,
            "--cartesian" => args.cartesian = true,
            "--json" => args.json = true,
            "--out" => args.out = value("--out")?.into(),
            "--scheme" => {
                let name = value("--scheme")?;
                args.scheme = name.parse().map_err(|e| format!("--scheme {name}: {e}"))?
            }
            "--help" | "-h" => {
                return Err(
                    "usage: orbit_transfer [--steps N] [--rt R] [--d D] [--cartesian] \
                            [--scheme midpoint|trapezoidal|lobatto3..5|gauss2..4] [--json] [--out DIR]"
                        .into(),
                );
            }
            other => return Err(format!("unknown argument `{other}` (try --help)")),
        }
    }
    Ok(args)
}

/// Polar view of a Cartesian or polar solution: (r, φ, ṙ, φ̇) per node.
fn polar_view(sol: &Solution<2, 1>, cartesian: bool) -> Vec<[f64; 4]> {
    (0..sol.states.len())
        .map(|k| {
            let (q, v) = (sol.q(k), sol.v(k));
            if cartesian {
                let r = q.norm();
                let phi = q[1].atan2(q[0]);
                [r, phi, q.dot(&v) / r, (q[0] * v[1] - q[1] * v[0]) / (r * r)]
            } else {
                [q[0], q[1], v[0], v[1]]
            }
        })
        .collect()
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let transfer = OrbitTransfer {
        r_target: args.r_target,
        revolutions: args.revolutions,
    };
    // `solve(r_T, d, guess)`: the transfer in the chosen coordinates.
    let solve = |rt: f64, d: f64, guess: Option<&Solution<2, 1>>| {
        let transfer = OrbitTransfer {
            r_target: rt,
            revolutions: d,
        };
        let (polar, cart) = (transfer.polar_model(), transfer.cartesian_model());
        if args.cartesian {
            let guess = guess.map_or_else(
                || Guess::States(transfer.spiral_guess(args.steps)),
                Guess::Solution,
            );
            transfer
                .cartesian_definition(&cart, args.steps)
                .scheme(args.scheme)
                .initial_guess(guess)
                .solve()
        } else {
            let guess = guess.map_or(Guess::Interpolate, Guess::Solution);
            transfer
                .polar_problem(&polar, args.steps)
                .scheme(args.scheme)
                .initial_guess(guess)
                .solve()
        }
    };
    let start = Instant::now();
    let mut stages = 0;
    let result = match solve(args.r_target, args.revolutions, None) {
        Ok(sol) => Ok(sol),
        Err(e) => {
            // From a cold start Newton may not find this extremal: reach it by continuation
            // from the Hohmann-time transfer to r_T = 2, along (r_T, d)(s), s: 0 → 1.
            println!("cold start failed ({e}); continuing from r_T = 2, d = 0.5");
            let path = |s: f64| {
                (
                    2.0 + s * (args.r_target - 2.0),
                    0.5 + s * (args.revolutions - 0.5),
                )
            };
            continuation(
                0.0,
                1.0,
                ContinuationOptions {
                    initial_step: 0.2,
                    ..Default::default()
                },
                |s, prev| {
                    let (rt, d) = path(s);
                    solve(rt, d, prev)
                },
                |stage| {
                    stages += 1;
                    let (rt, d) = path(stage.parameter);
                    match &stage.outcome {
                        Ok((it, cost)) => {
                            println!("  r_T = {rt:.4}, d = {d:.4}: {it} iterations, J = {cost:.10}")
                        }
                        Err(_) => println!("  r_T = {rt:.4}, d = {d:.4}: failed, shorter step"),
                    }
                },
            )
            .map_err(|e| e.to_string())
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    let sol = match result {
        Ok(sol) => sol,
        Err(e) => {
            eprintln!("solve failed: {e}");
            std::process::exit(1);
        }
    };

    let view = polar_view(&sol, args.cartesian);
    let last = view[view.len() - 1];
    let rt = args.r_target;
    let final_error = (last[0] - rt)
        .abs()
        .max(last[2].abs())
        .max((last[3] - rt.powf(-1.5)).abs());
    let drift = sol.noether_drift(0).unwrap_or(f64::NAN);
    let problem = if args.cartesian {
        "orbit_cartesian"
    } else {
        "orbit_polar"
    };
    println!(
        "low-thrust transfer r = 1 → {rt}, T = {:.6} ({} periods), {} coordinates",
        transfer.horizon(),
        args.revolutions,
        if args.cartesian { "Cartesian" } else { "polar" }
    );
    println!("  scheme {}, N = {} steps", sol.scheme.name(), sol.steps());
    println!("  cost J = {:.12}", sol.cost());
    println!(
        "  Newton iterations {}, final residual ‖F‖∞ {:.2e} ({:?})",
        sol.iterations(),
        sol.residual(),
        sol.termination()
    );
    println!("  solve time {:.3} ms", seconds * 1e3);
    println!("  final-condition error {final_error:.2e} (r, ṙ, φ̇ at T)");
    println!("  final angle φ(T) = {:.6} rad", last[1]);
    println!(
        "  Noether: I_0 = {:.3e}, max |I_k − I_0| = {drift:.2e}",
        sol.momentum_maps[0][0]
    );

    if let Err(e) = std::fs::create_dir_all(&args.out) {
        eprintln!("cannot create {}: {e}", args.out.display());
        std::process::exit(1);
    }
    let csv = args.out.join(format!("{problem}.csv"));
    let svg_path = args.out.join(format!("{problem}.svg"));
    let written = std::fs::write(&csv, sol.to_csv()).and_then(|_| {
        let xy: Vec<(f64, f64)> = view
            .iter()
            .map(|p| (p[0] * p[1].cos(), p[0] * p[1].sin()))
            .collect();
        let circle = |r: f64| {
            (0..=200)
                .map(|i| {
                    let a = i as f64 / 200.0 * std::f64::consts::TAU;
                    (r * a.cos(), r * a.sin())
                })
                .collect::<Vec<_>>()
        };
        let h = transfer.horizon() / sol.steps() as f64;
        let u: Vec<(f64, f64)> = sol
            .controls
            .iter()
            .enumerate()
            .map(|(k, u)| ((k as f64 + 0.5) * h, u[0]))
            .collect();
        let i0 = sol.momentum_maps[0][0];
        let noether: Vec<(f64, f64)> = sol
            .times
            .iter()
            .zip(&sol.momentum_maps[0])
            .map(|(t, i)| (*t, i - i0))
            .collect();
        let panels = [
            svg::Panel {
                title: "trajectory in the plane".into(),
                x_label: "x".into(),
                y_label: "y".into(),
                equal_axes: true,
                series: vec![
                    ("transfer".into(), "crimson", xy),
                    ("r = 1".into(), "gray", circle(1.0)),
                    (format!("r = {rt}"), "steelblue", circle(rt)),
                ],
            },
            svg::Panel {
                title: "control u(t) (tangential)".into(),
                x_label: "t".into(),
                y_label: "u".into(),
                equal_axes: false,
                series: vec![("u".into(), "darkgreen", u)],
            },
            svg::Panel {
                title: "Noether drift I_k − I_0".into(),
                x_label: "t".into(),
                y_label: "I − I_0".into(),
                equal_axes: false,
                series: vec![("I − I_0".into(), "purple", noether)],
            },
        ];
        std::fs::write(&svg_path, svg::render(&panels, 320.0))
    });
    match written {
        Ok(()) => println!("  wrote {} and {}", csv.display(), svg_path.display()),
        Err(e) => eprintln!("  could not write the outputs: {e}"),
    }
    if args.json {
        println!(
            "{{\"problem\":\"{problem}\",\"scheme\":\"{}\",\"steps\":{},\"r_target\":{rt},\"revolutions\":{},\"horizon\":{},\"cost\":{},\"iterations\":{},\"residual\":{:e},\"solve_seconds\":{seconds},\"continuation_stages\":{stages},\"final_error\":{final_error:e},\"noether_drift\":{drift:e},\"final_angle\":{}}}",
            sol.scheme.name(),
            sol.steps(),
            args.revolutions,
            transfer.horizon(),
            sol.cost(),
            sol.iterations(),
            sol.residual(),
            last[1]
        );
    }
}
