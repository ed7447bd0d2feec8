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
//! Prints the median and maximum solve time and the number of heap allocations inside the
//! control loop (counted by a global allocator; the solver runs in a preallocated workspace).

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

use std::time::Instant;

use counting_alloc::{Counting, allocations};
use ocp::models::OrbitPolar;
use ocp::prelude::*;

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The true plant `q̈ = f(q, q̇) + ρ(q) u` over one period with `u` held, by RK4 substeps.
fn advance(
    model: &OrbitPolar,
    q: &mut Vector<2>,
    v: &mut Vector<2>,
    u: f64,
    dt: f64,
    substeps: usize,
) {
    let h = dt / substeps as f64;
    let acc = |q: &Vector<2>, v: &Vector<2>| model.drift(q, v) + model.anchor(q) * u;
    for _ in 0..substeps {
        let (k1q, k1v) = (*v, acc(q, v));
        let (q2, v2) = (*q + k1q * (0.5 * h), *v + k1v * (0.5 * h));
        let (k2q, k2v) = (v2, acc(&q2, &v2));
        let (q3, v3) = (*q + k2q * (0.5 * h), *v + k2v * (0.5 * h));
        let (k3q, k3v) = (v3, acc(&q3, &v3));
        let (q4, v4) = (*q + k3q * h, *v + k3v * h);
        let (k4q, k4v) = (v4, acc(&q4, &v4));
        *q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0);
        *v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
    }
}

fn main() {
    let (mut periods, mut steps, mut rt) = (240usize, 40usize, 1.5f64);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let value = args.next().and_then(|v| v.parse::<f64>().ok());
        match (a.as_str(), value) {
            ("--periods", Some(v)) => periods = v as usize,
            ("--steps", Some(v)) => steps = v as usize,
            ("--rt", Some(v)) => rt = v,
            _ => {
                eprintln!("usage: receding_horizon [--periods P] [--steps N] [--rt R]");
                std::process::exit(2);
            }
        }
    }
    let model = OrbitPolar { mu: 1.0 };
    // Horizon: the Hohmann transfer time; the control period is one grid step.
    let horizon = std::f64::consts::PI * ((1.0 + rt) / 2.0).powf(1.5);
    let dt = horizon / steps as f64;
    let target = Final::fixed([rt, 0.0], [0.0, rt.powf(-1.5)]).free_q(1);
    let problem = |q: &Vector<2>, v: &Vector<2>| {
        Problem::new(&model, horizon, steps)
            .initial([q[0], q[1]], [v[0], v[1]])
            .final_conditions(target)
    };
    let thrust_error = 1.03;

    let (mut q, mut v) = (Vector::from([1.0, 0.0]), Vector::from([0.0, 1.0]));
    let mut ws = problem(&q, &v).workspace();
    let first = problem(&q, &v).solve_in(&mut ws);
    if let Err(e) = first {
        eprintln!("the first solve failed: {e}");
        std::process::exit(1);
    }
    let mut times = Vec::with_capacity(periods);
    let mut iterations = 0usize;
    let mut cost = 0.0;
    println!(
        "receding-horizon orbit raising r = 1 → {rt}: horizon {horizon:.3}, N = {steps}, period {dt:.4}, {periods} periods"
    );

    let before = allocations();
    let mut failed = None;
    for period in 0..periods {
        if period > 0 {
            ws.shift_left(1);
            let start = Instant::now();
            let report = problem(&q, &v)
                .initial_guess(Guess::Current)
                .solve_in(&mut ws);
            let elapsed = start.elapsed().as_secs_f64();
            match report {
                Ok(r) => iterations += r.iterations,
                Err(e) => {
                    failed = Some((period, e));
                    break;
                }
            }
            times.push(elapsed);
        }
        // First control of the plan: at the midpoint of the first step.
        let (y0, y1) = (ws.states()[0], ws.states()[1]);
        let mid = 0.5 * (y0 + y1);
        let u = match model.control(&mid.q, &mid.lam) {
            Ok(u) => u[0],
            Err(e) => {
                failed = Some((
                    period,
                    SolveError::Model {
                        iteration: 0,
                        node: 0,
                        source: e,
                    },
                ));
                break;
            }
        };
        cost += 0.5 * u * u * dt;
        advance(&model, &mut q, &mut v, thrust_error * u, dt, 8);
    }
    let allocations = allocations() - before;

    if let Some((period, e)) = failed {
        println!("  solve failed at period {period}: {e}");
    }
    times.sort_by(f64::total_cmp);
    let median = times.get(times.len() / 2).copied().unwrap_or(f64::NAN);
    let max = times.last().copied().unwrap_or(f64::NAN);
    println!(
        "  {} warm-started solves: median {:.1} µs, max {:.1} µs, {:.2} Newton iterations per solve",
        times.len(),
        median * 1e6,
        max * 1e6,
        iterations as f64 / times.len().max(1) as f64
    );
    println!("  heap allocations inside the control loop: {allocations}");
    println!(
        "  final state: r = {:.6} (target {rt}), ṙ = {:.2e}, φ̇ = {:.6} (target {:.6}); applied ∫½u² = {cost:.6}",
        q[0],
        v[0],
        v[1],
        rt.powf(-1.5)
    );
}
