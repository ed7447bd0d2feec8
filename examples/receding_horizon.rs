//! Model-predictive control of the low-thrust orbit raising: at every control period the
//! optimal control problem "reach the circular orbit r_T within the horizon" is re-solved from
//! the plant's current state, warm-started from the previous solution shifted by one period,
//! and the first control is applied to a simulated plant (RK4, with a 3 % thrust error the
//! controller does not know about).
//!
//! ```text
//! cargo run --release --example receding_horizon -- [--periods P] [--steps N] [--rt R]
//! ```
//!
//! Prints the median, 99th percentile and maximum solve time, the Newton iterations and
//! linearisations per solve, and the number of heap allocations inside the control loop
//! (counted by a global allocator; the solver runs in a preallocated workspace).

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
#[path = "support/receding.rs"]
mod receding;

use counting_alloc::Counting;
use receding::Settings;

#[global_allocator]
static GLOBAL: Counting = Counting;

fn main() {
    let mut settings = Settings::default();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let value = args.next().and_then(|v| v.parse::<f64>().ok());
        match (a.as_str(), value) {
            ("--periods", Some(v)) => settings.periods = v as usize,
            ("--steps", Some(v)) => settings.steps = v as usize,
            ("--rt", Some(v)) => settings.r_target = v,
            _ => {
                eprintln!("usage: receding_horizon [--periods P] [--steps N] [--rt R]");
                std::process::exit(2);
            }
        }
    }
    let Settings {
        periods,
        steps,
        r_target: rt,
    } = settings;
    let horizon = receding::horizon(rt);
    println!(
        "receding-horizon orbit raising r = 1 → {rt}: horizon {horizon:.3}, N = {steps}, period {:.4}, {periods} periods",
        horizon / steps as f64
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
    println!(
        "  {} warm-started solves: median {:.1} µs, p99 {:.1} µs, max {:.1} µs; {:.2} Newton iterations ({:.2} linearisations) per solve",
        out.times.len(),
        out.quantile(0.5) * 1e6,
        out.quantile(0.99) * 1e6,
        out.quantile(1.0) * 1e6,
        out.iterations as f64 / solves,
        out.linearisations as f64 / solves,
    );
    println!(
        "  heap allocations inside the control loop: {}",
        out.allocations
    );
    println!(
        "  final state: r = {:.6} (target {rt}), ṙ = {:.2e}, φ̇ = {:.6} (target {:.6}); applied ∫½u² = {:.6}",
        out.q[0],
        out.v[0],
        out.v[1],
        rt.powf(-1.5),
        out.cost
    );
}
