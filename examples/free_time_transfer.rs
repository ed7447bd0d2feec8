//! Free final time: the low-thrust transfer from the circular orbit r = 1 to r = 2 (φ(T)
//! free) with `J = w·T + ∫ ½u²` (MATH.md §14), for a few time weights `w`, and the trade-off
//! it resolves: the fixed-horizon cost `J_T(T) = min ∫ ½u²` falls with the horizon, the time
//! cost `w·T` grows, and the free-time solution sits where `dJ_T/dT = −w`.
//!
//! Two formulations checked against each other: the free-time solve (one more unknown, the
//! mean discrete energy equal to `w`) and a sweep of fixed-horizon solves, whose sampled minimum
//! of `w·T + J_T(T)` and whose slope `dJ_T/dT` at `T*` (central difference of two fixed solves)
//! must agree with it.
//!
//! ```text
//! cargo run --release --example free_time_transfer -- [--steps N] [--scheme NAME] [--json] [--out DIR]
//! ```
//!
//! Prints `T*(w)`, `J` and the checks, writes `free_time_transfer.csv` (the solution for the
//! largest w) and `free_time_transfer.svg` (the trade-off curves with their minima, u(t) for
//! every w) to `DIR` (default `target/free_time_transfer`), and with `--json` prints one JSON
//! object as the last line.

#[path = "support/gallery.rs"]
mod gallery;
#[path = "support/svg.rs"]
mod svg;

use std::error::Error;
use std::time::Instant;

use ocp::models::OrbitPolar;
use ocp::prelude::*;

const NAME: &str = "free_time_transfer";
const WEIGHTS: [f64; 3] = [3e-2, 1e-2, 3e-3];
const R_TARGET: f64 = 2.0;
/// The horizons of the fixed-horizon sweep.
const SWEEP: (f64, f64, usize) = (3.0, 12.0, 37);

fn problem<'m>(
    model: &'m OrbitPolar,
    horizon: f64,
    args: &gallery::Args,
) -> Problem<'m, OrbitPolar, 2, 1> {
    let fin = Final::fixed([R_TARGET, 0.0], [0.0, R_TARGET.powf(-1.5)]).free_q(1);
    Problem::new(model, horizon, args.steps)
        .scheme(args.scheme)
        .initial([1.0, 0.0], [0.0, 1.0])
        .final_conditions(fin)
}

/// The fixed-horizon cost `J_T(T)`.
fn fixed_cost(model: &OrbitPolar, horizon: f64, args: &gallery::Args) -> Result<f64, SolveError> {
    Ok(problem(model, horizon, args).solve()?.cost())
}

/// One weight's free-time solution and its checks against the fixed-horizon formulation.
struct Row {
    weight: f64,
    solution: Solution<2, 1>,
    /// The minimum of `w·T + J_T(T)` over the sweep (a parabola through the three samples
    /// around the smallest).
    sampled_minimum: f64,
    /// `dJ_T/dT` at `T*` by a central difference of two fixed-horizon solves.
    slope: f64,
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = gallery::args_or_exit(NAME, 40, false);
    let model = OrbitPolar { mu: 1.0 };
    let start = Instant::now();
    let (t0, t1, count) = SWEEP;
    let sweep: Vec<(f64, f64)> = (0..count)
        .map(|i| {
            let t = t0 + (t1 - t0) * i as f64 / (count - 1) as f64;
            fixed_cost(&model, t, &args).map(|j| (t, j))
        })
        .collect::<Result<_, _>>()?;
    let sweep_seconds = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let mut rows = vec![];
    for weight in WEIGHTS {
        let solution = problem(&model, 6.0, &args)
            .free_final_time(weight)
            .solve()?;
        let (t, dt) = (solution.horizon, 1e-3);
        let slope =
            (fixed_cost(&model, t + dt, &args)? - fixed_cost(&model, t - dt, &args)?) / (2.0 * dt);
        rows.push(Row {
            weight,
            sampled_minimum: sampled_minimum(&sweep, weight),
            slope,
            solution,
        });
    }
    let solve_seconds = start.elapsed().as_secs_f64();
    println!(
        "Free-time transfer r = 1 → {R_TARGET} (φ(T) free), J = w·T + ∫ ½u²; scheme {}, N = {}",
        args.scheme.name(),
        args.steps
    );
    for r in &rows {
        let s = &r.solution;
        println!(
            "  w = {:.0e}: T* = {:.9}, J = {:.9} (w·T = {:.6}, ∫½u² = {:.9}), {} fixed-horizon solves, {:?}",
            r.weight,
            s.horizon,
            s.cost(),
            s.time_cost,
            s.cost() - s.time_cost,
            s.final_time_solves,
            s.certificate().extremal
        );
        println!(
            "           sampled minimum of w·T + J_T(T) at T = {:.4}; dJ_T/dT at T* = {:.6e} (−w = {:.1e}, relative gap {:.1e})",
            r.sampled_minimum,
            r.slope,
            -r.weight,
            (r.slope + r.weight).abs() / r.weight
        );
    }
    println!(
        "  fixed-horizon sweep ({count} solves) {:.1} ms, free-time solves and checks {:.1} ms",
        sweep_seconds * 1e3,
        solve_seconds * 1e3
    );
    let picture = svg::render_grid(&panels(&sweep, &rows), 300.0, 2);
    gallery::write_outputs(&args.out, NAME, &rows[0].solution, &picture)?;
    if args.json {
        let pick = |f: fn(&Row) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
        gallery::JsonLine::default()
            .text("problem", NAME)
            .text("scheme", args.scheme.name())
            .count("steps", args.steps)
            .numbers("weights", &WEIGHTS)
            .numbers("horizons", &pick(|r| r.solution.horizon))
            .numbers("costs", &pick(|r| r.solution.cost()))
            .numbers("sampled_minima", &pick(|r| r.sampled_minimum))
            .numbers("slopes", &pick(|r| r.slope))
            .number("solve_seconds", solve_seconds)
            .print();
    }
    Ok(())
}

/// The `T` that minimises the parabola through the three samples of `w·T + J_T(T)` around
/// the smallest one (the smallest sample itself at either end of the sweep).
fn sampled_minimum(sweep: &[(f64, f64)], weight: f64) -> f64 {
    let total: Vec<(f64, f64)> = sweep.iter().map(|&(t, j)| (t, weight * t + j)).collect();
    let best = (0..total.len())
        .min_by(|&a, &b| total[a].1.total_cmp(&total[b].1))
        .unwrap_or(0);
    if best == 0 || best + 1 == total.len() {
        return total[best].0;
    }
    let ((a, fa), (b, fb), (c, fc)) = (total[best - 1], total[best], total[best + 1]);
    let num = (b - a).powi(2) * (fb - fc) - (b - c).powi(2) * (fb - fa);
    let den = (b - a) * (fb - fc) - (b - c) * (fb - fa);
    b - 0.5 * num / den
}

/// `w·T + J_T(T)` for every weight with its free-time minimum marked, and u(t) for every w.
fn panels(sweep: &[(f64, f64)], rows: &[Row]) -> Vec<svg::Panel> {
    let colours = ["crimson", "darkgreen", "steelblue"];
    let mut totals = vec![];
    let mut controls = vec![];
    for (r, colour) in rows.iter().zip(colours) {
        let curve = sweep.iter().map(|&(t, j)| (t, r.weight * t + j)).collect();
        totals.push((format!("w = {:.0e}", r.weight), colour, curve));
        let (t, j) = (r.solution.horizon, r.solution.cost());
        let marker = vec![(t, j - 0.004), (t, j + 0.004)];
        totals.push((format!("T* = {t:.3}"), colour, marker));
        let s = &r.solution;
        let u = (0..=400)
            .map(|i| {
                let t = s.horizon * i as f64 / 400.0;
                (t, s.u_at(t)[0])
            })
            .collect();
        controls.push((format!("w = {:.0e}", r.weight), colour, u));
    }
    vec![
        svg::curves(
            "w·T + J_T(T): the fixed-horizon sweep and T* (bar)",
            "T",
            "J",
            totals,
        ),
        svg::curves("control u(t) at T*", "t", "u", controls),
    ]
}
