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
    if args.steps < 2 {
        return Err(format!("--steps {}: needs N ≥ 2", args.steps));
    }
    if !(args.r_target > 0.0 && args.r_target.is_finite()) {
        return Err(format!(
            "--rt {}: needs a positive, finite radius",
            args.r_target
        ));
    }
    if !(args.revolutions > 0.0 && args.revolutions.is_finite()) {
        return Err(format!(
            "--d {}: needs a positive, finite number of revolutions",
            args.revolutions
        ));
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
    let start = Instant::now();
    let (result, stages) = solve(&args);
    let seconds = start.elapsed().as_secs_f64();
    let sol = match result {
        Ok(sol) => sol,
        Err(e) => {
            eprintln!("solve failed: {e}");
            std::process::exit(1);
        }
    };
    let view = polar_view(&sol, args.cartesian);
    let report = Report::new(&args, &sol, &view, seconds, stages);
    print_summary(&args, &transfer, &sol, &report);
    write_outputs(&args, &transfer, &sol, &view, report.problem);
    if args.json {
        print_json(&args, &transfer, &sol, &report);
    }
}

/// The transfer to r_T = `rt` in `d` periods, in the chosen coordinates, from `guess` (a
/// previous solution) or else from the default initial guess.
fn solve_at(
    args: &Args,
    rt: f64,
    d: f64,
    guess: Option<&Solution<2, 1>>,
) -> Result<Solution<2, 1>, SolveError> {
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
            .solver()
            .initial_guess(guess)
            .solve()
    } else {
        let guess = guess.map_or(Guess::Interpolate, Guess::Solution);
        transfer
            .polar_problem(&polar, args.steps)
            .scheme(args.scheme)
            .solver()
            .initial_guess(guess)
            .solve()
    }
}

/// The transfer of `args`, from a cold start or else by continuation; with the number of
/// continuation stages (0 when the cold start succeeded).
fn solve(args: &Args) -> (Result<Solution<2, 1>, String>, usize) {
    let mut stages = 0;
    let result = match solve_at(args, args.r_target, args.revolutions, None) {
        Ok(sol) => Ok(sol),
        Err(e) => {
            println!("cold start failed ({e}); continuing from r_T = 2, d = 0.5");
            continue_from_hohmann(args, &mut stages)
        }
    };
    (result, stages)
}

/// From a cold start Newton may not find this extremal: reach it by continuation from the
/// Hohmann-time transfer to r_T = 2, along (r_T, d)(s), s: 0 → 1, printing each stage and
/// counting them in `stages`.
fn continue_from_hohmann(args: &Args, stages: &mut usize) -> Result<Solution<2, 1>, String> {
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
            solve_at(args, rt, d, prev)
        },
        |stage| {
            *stages += 1;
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

/// What the summary and the JSON line report besides the solution itself.
struct Report {
    /// `orbit_polar` or `orbit_cartesian`: the name of the outputs.
    problem: &'static str,
    solve_seconds: f64,
    continuation_stages: usize,
    /// The largest error in the final conditions r(T) = r_T, ṙ(T) = 0, φ̇(T) = r_T^(-3/2).
    final_error: f64,
    /// max |I_k − I_0| of the first momentum map.
    noether_drift: f64,
    final_angle: f64,
}

impl Report {
    fn new(
        args: &Args,
        sol: &Solution<2, 1>,
        view: &[[f64; 4]],
        solve_seconds: f64,
        continuation_stages: usize,
    ) -> Report {
        let last = view[view.len() - 1];
        let rt = args.r_target;
        let final_error = (last[0] - rt)
            .abs()
            .max(last[2].abs())
            .max((last[3] - rt.powf(-1.5)).abs());
        Report {
            problem: if args.cartesian {
                "orbit_cartesian"
            } else {
                "orbit_polar"
            },
            solve_seconds,
            continuation_stages,
            final_error,
            noether_drift: sol.noether_drift(0).unwrap_or(f64::NAN),
            final_angle: last[1],
        }
    }
}

fn print_summary(args: &Args, transfer: &OrbitTransfer, sol: &Solution<2, 1>, report: &Report) {
    println!(
        "low-thrust transfer r = 1 → {}, T = {:.6} ({} periods), {} coordinates",
        args.r_target,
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
    if sol.start != ocp::Start::Guess {
        println!(
            "  reached by the solve's fallback {:?}, after {} iterations of plain Newton and other attempts",
            sol.start, sol.failed_iterations
        );
    }
    println!(
        "  second-order certificate: {:?}",
        sol.certificate().extremal
    );
    println!("  solve time {:.3} ms", report.solve_seconds * 1e3);
    println!(
        "  final-condition error {:.2e} (r, ṙ, φ̇ at T)",
        report.final_error
    );
    println!("  final angle φ(T) = {:.6} rad", report.final_angle);
    println!(
        "  Noether: I_0 = {:.3e}, max |I_k − I_0| = {:.2e}",
        sol.momentum_maps[0][0], report.noether_drift
    );
}

/// Writes the trajectory as CSV and the picture as SVG to `args.out`, named after `problem`.
fn write_outputs(
    args: &Args,
    transfer: &OrbitTransfer,
    sol: &Solution<2, 1>,
    view: &[[f64; 4]],
    problem: &str,
) {
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        eprintln!("cannot create {}: {e}", args.out.display());
        std::process::exit(1);
    }
    let csv = args.out.join(format!("{problem}.csv"));
    let svg_path = args.out.join(format!("{problem}.svg"));
    let written = std::fs::write(&csv, sol.to_csv()).and_then(|_| {
        let panels = panels(args.r_target, transfer, sol, view);
        std::fs::write(&svg_path, svg::render(&panels, 320.0))
    });
    match written {
        Ok(()) => println!("  wrote {} and {}", csv.display(), svg_path.display()),
        Err(e) => eprintln!("  could not write the outputs: {e}"),
    }
}

/// The picture: the trajectory in the plane between the circles r = 1 and r = `rt`, the
/// control, and the drift of the first momentum map.
fn panels(
    rt: f64,
    transfer: &OrbitTransfer,
    sol: &Solution<2, 1>,
    view: &[[f64; 4]],
) -> [svg::Panel; 3] {
    let xy: Vec<(f64, f64)> = view
        .iter()
        .map(|p| (p[0] * p[1].cos(), p[0] * p[1].sin()))
        .collect();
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
    [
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
    ]
}

/// The circle of radius `r` about the origin, as a closed polyline.
fn circle(r: f64) -> Vec<(f64, f64)> {
    (0..=200)
        .map(|i| {
            let a = i as f64 / 200.0 * std::f64::consts::TAU;
            (r * a.cos(), r * a.sin())
        })
        .collect()
}

/// The run as one JSON object on one line.
fn print_json(args: &Args, transfer: &OrbitTransfer, sol: &Solution<2, 1>, report: &Report) {
    let Report {
        problem,
        solve_seconds,
        continuation_stages,
        final_error,
        noether_drift,
        final_angle,
    } = report;
    let rt = args.r_target;
    println!(
        "{{\"problem\":\"{problem}\",\"scheme\":\"{}\",\"steps\":{},\"r_target\":{rt},\"revolutions\":{},\"horizon\":{},\"cost\":{},\"iterations\":{},\"failed_iterations\":{},\"start\":\"{:?}\",\"certificate\":\"{:?}\",\"residual\":{:e},\"solve_seconds\":{solve_seconds},\"continuation_stages\":{continuation_stages},\"final_error\":{final_error:e},\"noether_drift\":{noether_drift:e},\"final_angle\":{final_angle}}}",
        sol.scheme.name(),
        sol.steps(),
        args.revolutions,
        transfer.horizon(),
        sol.cost(),
        sol.iterations(),
        sol.failed_iterations,
        sol.start,
        sol.certificate().extremal,
        sol.residual(),
    );
}
