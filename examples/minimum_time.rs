//! Minimum time, rest to rest: `q̈ = u`, `|u| ≤ 1`, from 0 to 1, `J = T + ε ∫ ½u²` with the
//! final time free (MATH.md §14). As ε → 0 the control becomes bang–bang, `u = +1` then `−1`,
//! and `T → 2`; each ε is solved from the default guess with the last T as the first guess.
//!
//! ```text
//! cargo run --release --example minimum_time -- [--steps N] [--scheme NAME] [--json] [--out DIR]
//! ```
//!
//! Prints `T(ε)` and the costs, writes `minimum_time.csv` (the ε → 0 solution) and
//! `minimum_time.svg` (u(t) for every ε, T(ε) − 2) to `DIR` (default `target/minimum_time`),
//! and with `--json` prints one JSON object as the last line.

#[path = "support/gallery.rs"]
mod gallery;
#[path = "support/svg.rs"]
mod svg;

use std::error::Error;
use std::time::Instant;

use ocp::prelude::*;

const NAME: &str = "minimum_time";
const WEIGHTS: [f64; 6] = [1.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-6];

/// `q̈ = u` with the control cost `ε·½u²` (the metric is the field `eps`).
pub struct CheapControl {
    pub eps: f64,
}

#[ocp_system]
impl CheapControl {
    fn drift<S: Scalar>(&self, _q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [S::zero()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
    fn metric<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::from(self.eps)]]
    }
    fn control_bounds(&self) -> [[f64; 2]; 1] {
        [[-1.0, 1.0]]
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = gallery::args_or_exit(NAME, 100, false);
    let start = Instant::now();
    let mut solutions: Vec<(f64, Solution<1, 1>)> = vec![];
    let mut guess = 3.0;
    for eps in WEIGHTS {
        let model = CheapControl { eps };
        let sol = Problem::new(&model, guess, args.steps)
            .scheme(args.scheme)
            .initial([0.0], [0.0])
            .final_conditions(Final::fixed([1.0], [0.0]))
            .free_final_time(1.0)
            .solve()?;
        guess = sol.horizon;
        solutions.push((eps, sol));
    }
    let solve_seconds = start.elapsed().as_secs_f64();
    println!("Minimum time rest to rest over a unit distance with |u| ≤ 1 (T* = 2, bang–bang)");
    println!(
        "  scheme {}, N = {} steps; J = T + ε ∫ ½u², the final time free",
        args.scheme.name(),
        args.steps
    );
    for (eps, sol) in &solutions {
        println!(
            "  ε = {eps:.0e}: T = {:.9} (T − 2 = {:+.2e}), J = {:.9}, {} fixed-horizon solves, {:?}",
            sol.horizon,
            sol.horizon - 2.0,
            sol.cost(),
            sol.final_time_solves,
            sol.certificate().extremal
        );
    }
    println!("  all solves {:.1} ms", solve_seconds * 1e3);
    let last = &solutions[solutions.len() - 1].1;
    let picture = svg::render_grid(&panels(&solutions), 300.0, 2);
    gallery::write_outputs(&args.out, NAME, last, &picture)?;
    if args.json {
        let horizons: Vec<f64> = solutions.iter().map(|(_, s)| s.horizon).collect();
        let costs: Vec<f64> = solutions.iter().map(|(_, s)| s.cost()).collect();
        gallery::JsonLine::default()
            .text("problem", NAME)
            .text("scheme", args.scheme.name())
            .count("steps", args.steps)
            .numbers("weights", &WEIGHTS)
            .numbers("horizons", &horizons)
            .numbers("costs", &costs)
            .number("solve_seconds", solve_seconds)
            .print();
    }
    Ok(())
}

/// u(t) for every ε (on t/T) and log₁₀ (T(ε) − 2) against log₁₀ ε.
fn panels(solutions: &[(f64, Solution<1, 1>)]) -> Vec<svg::Panel> {
    let colours = [
        "steelblue",
        "darkgreen",
        "orange",
        "crimson",
        "purple",
        "black",
    ];
    let controls = solutions
        .iter()
        .zip(colours)
        .map(|((eps, sol), colour)| {
            let u = (0..=400)
                .map(|i| {
                    let s = i as f64 / 400.0;
                    (s, sol.u_at(s * sol.horizon)[0])
                })
                .collect();
            (format!("ε = {eps:.0e}"), colour, u)
        })
        .collect();
    let gap = solutions
        .iter()
        .filter(|(_, s)| s.horizon > 2.0)
        .map(|(eps, s)| (eps.log10(), (s.horizon - 2.0).log10()))
        .collect();
    vec![
        svg::curves("control u against t/T", "t/T", "u", controls),
        svg::curves(
            "distance to the minimum time",
            "log₁₀ ε",
            "log₁₀ (T − 2)",
            vec![("T(ε) − 2".into(), "black", gap)],
        ),
    ]
}
