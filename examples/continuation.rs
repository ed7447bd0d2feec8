//! The orbital transfer over several revolutions (d = 3 periods of the transfer ellipse),
//! reached by continuation in d from the Hohmann time d = 0.5, each stage warm-started from
//! the previous one; then the same problem from a cold start for comparison.
//!
//! ```text
//! cargo run --release --example continuation -- [--to D] [--steps N] [--rt R] [--json]
//! ```
//!
//! With `--json`, one JSON object as the last line: the settings, the continuation's end
//! (cost, time, Noether drift) and the cold start's (cost, iterations), `null` where one failed.

use std::time::Instant;

use ocp::models::{OrbitPolar, OrbitTransfer};
use ocp::prelude::*;
use ocp::{ContinuationOptions, continuation};

fn main() {
    let mut to = 3.0;
    let mut steps = 1200;
    let mut rt = 2.0;
    let mut json = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--json" {
            json = true;
            continue;
        }
        let value = args.next().and_then(|v| v.parse::<f64>().ok());
        let positive = |v: &f64| *v > 0.0 && v.is_finite();
        match (a.as_str(), value) {
            ("--to", Some(v)) if positive(&v) => to = v,
            ("--steps", Some(v)) if v >= 2.0 && v.fract() == 0.0 && v <= 1e7 => steps = v as usize,
            ("--rt", Some(v)) if positive(&v) => rt = v,
            _ => {
                eprintln!(
                    "usage: continuation [--to D > 0] [--steps N ≥ 2] [--rt R > 0] [--json] (at `{a}`)"
                );
                std::process::exit(2);
            }
        }
    }
    let model = OrbitPolar { mu: 1.0 };
    let solve = |d: f64, previous: Option<&Solution<2, 1>>| {
        let transfer = OrbitTransfer {
            r_target: rt,
            revolutions: d,
        };
        let guess = previous.map_or(Guess::Interpolate, Guess::Solution);
        transfer
            .polar_problem(&model, steps)
            .solver()
            .initial_guess(guess)
            .max_iterations(40)
            .solve()
    };

    println!("continuation in d from 0.5 to {to} (r_T = {rt}, N = {steps}):");
    let start = Instant::now();
    let result = continuation(
        0.5,
        to,
        ContinuationOptions {
            initial_step: 0.25,
            ..Default::default()
        },
        solve,
        |stage| match &stage.outcome {
            Ok((iterations, cost)) => println!(
                "  d = {:.4} (step {:.4}): converged in {iterations} iterations, J = {cost:.10}",
                stage.parameter, stage.step
            ),
            Err(e) => println!(
                "  d = {:.4} (step {:.4}): failed ({e}); shrinking the step",
                stage.parameter, stage.step
            ),
        },
    );
    let elapsed = start.elapsed().as_secs_f64();
    let warm = match result {
        Ok(sol) => {
            println!(
                "reached d = {to} in {:.1} ms: J = {:.10}, φ(T) = {:.4} rad ({:.2} revolutions), Noether drift {:.1e}",
                elapsed * 1e3,
                sol.cost(),
                sol.q(sol.steps())[1],
                sol.q(sol.steps())[1] / std::f64::consts::TAU,
                sol.noether_drift(0).unwrap_or(f64::NAN)
            );
            Some(sol)
        }
        Err(e) => {
            println!("continuation failed: {e}");
            None
        }
    };

    print!("cold start at d = {to} (interpolated guess): ");
    let start = Instant::now();
    let cold = solve(to, None);
    let warm_json = warm.as_ref().map_or("null".to_string(), |s| {
        format!(
            "{{\"cost\":{},\"ms\":{},\"noether_drift\":{}}}",
            s.cost(),
            elapsed * 1e3,
            s.noether_drift(0).unwrap_or(f64::NAN)
        )
    });
    let cold_json = cold.as_ref().map_or("null".to_string(), |s| {
        format!(
            "{{\"cost\":{},\"iterations\":{}}}",
            s.cost(),
            s.iterations()
        )
    });
    match cold {
        Ok(sol) => {
            let same = warm
                .as_ref()
                .map(|w| (w.cost() - sol.cost()).abs() < 1e-9 * w.cost());
            println!(
                "converged in {} iterations ({:.1} ms), J = {:.10}{}",
                sol.iterations(),
                start.elapsed().as_secs_f64() * 1e3,
                sol.cost(),
                match same {
                    Some(true) => " — the same extremal",
                    Some(false) => " — a different extremal than the continuation's",
                    None => "",
                }
            );
        }
        Err(e) => println!("failed: {e}"),
    }
    if json {
        println!(
            "{{\"to\":{to},\"r_target\":{rt},\"steps\":{steps},\"continuation\":{warm_json},\"cold\":{cold_json}}}"
        );
    }
}
