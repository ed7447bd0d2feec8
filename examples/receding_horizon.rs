//! Model-predictive tracking of a circular orbit: at every control period the optimal control
//! problem "stay close to the circular orbit of radius r_T over the next H time units"
//! (running cost `ℓ = ½ ((r − r_T)² + ṙ² + (φ̇ − Ω_T)²)`, terminal cost `10 ℓ`, final state
//! free) is re-solved from the plant's current state, warm-started from the previous solution
//! shifted by one period, and the first control is applied to a simulated plant (RK4, with a
//! 3 % thrust error the controller does not know about). The plant starts on the circular
//! orbit of radius 1: the controller raises it to r_T and holds it there.
//!
//! ```text
//! cargo run --release --example receding_horizon -- [--periods P] [--steps N] [--horizon H] [--rt R] [--json]
//! ```
//!
//! Prints the median, 99th percentile and maximum solve time, the Newton iterations and
//! linearisations per solve, the number of heap allocations inside the control loop (counted
//! by a global allocator; the solver runs in a preallocated workspace) and the final tracking
//! error; with `--json`, one JSON object as the last line.

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
#[path = "support/receding.rs"]
mod receding;

use counting_alloc::Counting;
use receding::Settings;

#[global_allocator]
static GLOBAL: Counting = Counting;

const USAGE: &str = "usage: receding_horizon [--periods P ≥ 1] [--steps N ≥ 2] [--horizon H > 0] [--rt R > 0] [--json]";

/// The settings and `--json`, or what is wrong with the command line.
fn parse_args() -> Result<(Settings, bool), String> {
    let mut settings = Settings::default();
    let mut json = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--json" {
            json = true;
            continue;
        }
        let value = args.next().ok_or(format!("{a} needs a value"))?;
        let count = |min: usize| match value.parse::<usize>() {
            Ok(n) if n >= min && n <= 1_000_000 => Ok(n),
            _ => Err(format!("{a} {value}: a whole number from {min} to 10⁶")),
        };
        let positive = || match value.parse::<f64>() {
            Ok(x) if x > 0.0 && x.is_finite() => Ok(x),
            _ => Err(format!("{a} {value}: a positive finite number")),
        };
        match a.as_str() {
            "--periods" => settings.periods = count(1)?,
            "--steps" => settings.steps = count(2)?,
            "--horizon" => settings.horizon = positive()?,
            "--rt" => settings.r_target = positive()?,
            _ => return Err(format!("unknown argument {a}")),
        }
    }
    Ok((settings, json))
}

fn main() {
    let (settings, json) = match parse_args() {
        Ok(parsed) => parsed,
        Err(e) => {
            eprintln!("{e}\n{USAGE}");
            std::process::exit(2);
        }
    };
    let Settings {
        periods,
        steps,
        horizon,
        r_target: rt,
    } = settings;
    println!(
        "receding-horizon tracking of the circular orbit r = {rt} from r = 1: horizon {horizon}, N = {steps}, period {:.4}, {periods} periods",
        settings.period()
    );
    let out = match receding::run(settings) {
        Ok(out) => out,
        Err(e) => {
            eprintln!("the first solve failed: {e}");
            std::process::exit(1);
        }
    };
    if let Some((period, e)) = &out.failed {
        println!("  solve failed at period {period}: {e}");
    }
    let solves = out.times.len().max(1) as f64;
    let (median, p99, max) = (
        out.quantile(0.5) * 1e6,
        out.quantile(0.99) * 1e6,
        out.quantile(1.0) * 1e6,
    );
    let (iterations, linearisations) = (
        out.iterations as f64 / solves,
        out.linearisations as f64 / solves,
    );
    println!(
        "  {} warm-started solves: median {median:.1} µs, p99 {p99:.1} µs, max {max:.1} µs; {iterations:.2} Newton iterations ({linearisations:.2} linearisations) per solve",
        out.times.len(),
    );
    println!(
        "  heap allocations inside the control loop: {}",
        out.allocations
    );
    let omega = rt.powf(-1.5);
    println!(
        "  final state: r = {:.6} (target {rt}), ṙ = {:.2e}, φ̇ = {:.6} (target {omega:.6}); applied ∫½u² = {:.6}, ∫ℓ = {:.6}",
        out.q[0], out.v[0], out.v[1], out.control_cost, out.state_cost
    );
    if json {
        println!(
            "{{\"example\":\"receding_horizon\",\"periods\":{periods},\"steps\":{steps},\"horizon\":{horizon},\"r_target\":{rt},\"solves\":{},\"failed\":{},\"median_us\":{median},\"p99_us\":{p99},\"max_us\":{max},\"iterations_per_solve\":{iterations},\"linearisations_per_solve\":{linearisations},\"allocations\":{},\"r\":{},\"r_dot\":{},\"phi_dot\":{},\"control_cost\":{},\"state_cost\":{}}}",
            out.times.len(),
            out.failed.is_some(),
            out.allocations,
            out.q[0],
            out.v[0],
            out.v[1],
            out.control_cost,
            out.state_cost
        );
    }
}
