//! A pendulum swing-up with a torque limit: `θ̈ = −sin θ + u`, from hanging at rest to upright
//! at rest in T = 6, `J = ∫ ½u²`, with `|u| ≤ ū` for ū from the unbounded optimum's peak down
//! to 0.8 of it (MATH.md §13). One model type: the sweep tightens the bound per problem
//! (`problem.control_bounds`), nothing is recompiled.
//!
//! ```text
//! cargo run --release --example torque_limited_swing_up -- [--steps N] [--scheme NAME] [--json] [--out DIR]
//! ```
//!
//! Prints J and the saturated time for every bound, writes `torque_limited_swing_up.csv` (the
//! tightest bound) and `.svg` (θ(t) and u(t) for every bound) to `DIR` (default
//! `target/torque_limited_swing_up`), and with `--json` prints one JSON object as the last line.

#[path = "support/gallery.rs"]
mod gallery;
#[path = "support/svg.rs"]
mod svg;

use std::error::Error;
use std::f64::consts::PI;
use std::time::Instant;

use ocp::prelude::*;

const NAME: &str = "torque_limited_swing_up";
const HORIZON: f64 = 6.0;
const FRACTIONS: [f64; 5] = [1.0, 0.95, 0.9, 0.85, 0.8];

/// The pendulum `θ̈ = −sin θ + u` (unit length, mass and gravity).
pub struct Pendulum;

#[ocp_system]
impl Pendulum {
    fn drift<S: Scalar>(&self, q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [-q[0].sin()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
}

fn problem(steps: usize, scheme: Scheme) -> Problem<'static, Pendulum, 1, 1> {
    Problem::new(&Pendulum, HORIZON, steps)
        .scheme(scheme)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([PI], [0.0]))
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = gallery::args_or_exit(NAME, 100, false);
    let start = Instant::now();
    let free = problem(args.steps, args.scheme).solve()?;
    let peak = free.controls.iter().fold(0.0_f64, |m, u| m.max(u[0].abs()));
    let mut solutions = vec![];
    for fraction in FRACTIONS {
        let u_max = fraction * peak;
        let sol = problem(args.steps, args.scheme)
            .control_bounds([-u_max], [u_max])
            .solve()?;
        // The quadrature weight of the nodes on the bound, in time.
        let h = HORIZON / args.steps as f64;
        let saturated: f64 = (sol.controls.iter())
            .zip(args.scheme.nodes().iter().cycle())
            .filter(|(u, _)| (u[0].abs() - u_max).abs() <= 1e-12)
            .map(|(_, (_, w))| w * h)
            .sum();
        solutions.push((u_max, saturated, sol));
    }
    let solve_seconds = start.elapsed().as_secs_f64();
    println!("Pendulum swing-up in T = {HORIZON} with |u| ≤ ū (unbounded peak {peak:.6})");
    println!("  scheme {}, N = {} steps", args.scheme.name(), args.steps);
    println!("  unbounded: J = {:.10}", free.cost());
    for (u_max, saturated, sol) in &solutions {
        println!(
            "  ū = {u_max:.4}: J = {:.10}, on the bound for {saturated:.3} of {HORIZON} s, {} Newton iterations, {:?}",
            sol.cost(),
            sol.iterations(),
            sol.certificate().extremal
        );
    }
    println!("  all solves {:.1} ms", solve_seconds * 1e3);
    let last = &solutions[solutions.len() - 1].2;
    let picture = svg::render_grid(&panels(&free, &solutions), 300.0, 2);
    gallery::write_outputs(&args.out, NAME, last, &picture)?;
    if args.json {
        let bounds: Vec<f64> = solutions.iter().map(|s| s.0).collect();
        let saturated: Vec<f64> = solutions.iter().map(|s| s.1).collect();
        let costs: Vec<f64> = solutions.iter().map(|s| s.2.cost()).collect();
        gallery::JsonLine::default()
            .text("problem", NAME)
            .text("scheme", args.scheme.name())
            .count("steps", args.steps)
            .number("unbounded_cost", free.cost())
            .number("unbounded_peak", peak)
            .numbers("bounds", &bounds)
            .numbers("costs", &costs)
            .numbers("saturated_seconds", &saturated)
            .number("solve_seconds", solve_seconds)
            .print();
    }
    Ok(())
}

/// θ(t) and u(t) of the unbounded and every bounded swing-up.
fn panels(free: &Solution<1, 1>, solutions: &[(f64, f64, Solution<1, 1>)]) -> Vec<svg::Panel> {
    let colours = ["darkgreen", "orange", "crimson", "purple", "black"];
    let sample = |f: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
        (0..=400)
            .map(|i| HORIZON * i as f64 / 400.0)
            .map(|t| (t, f(t)))
            .collect()
    };
    let mut angles = vec![(
        "unbounded".to_string(),
        "steelblue",
        sample(&|t| free.q_at(t)[0]),
    )];
    let mut controls = vec![(
        "unbounded".to_string(),
        "steelblue",
        sample(&|t| free.u_at(t)[0]),
    )];
    for ((u_max, _, sol), colour) in solutions.iter().zip(colours) {
        let label = format!("ū = {u_max:.3}");
        angles.push((label.clone(), colour, sample(&|t| sol.q_at(t)[0])));
        controls.push((label, colour, sample(&|t| sol.u_at(t)[0])));
    }
    vec![
        svg::curves("angle θ(t)", "t", "θ", angles),
        svg::curves("torque u(t)", "t", "u", controls),
    ]
}
