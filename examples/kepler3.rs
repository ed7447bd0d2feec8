//! The paper's SO(3) example: the fully actuated Kepler problem in R³, `q̈ = −q/|q|³ + u`,
//! from `q(0) = (1, 0, 0)`, `q̇(0) = (0, 1, 0.1)` over T = 2 with the cost
//! `∫ ½ |u|² + ½ w (|q(T) − q_T|² + |q̇(T) − v_T|²)` (w = 5, final state free). The running
//! part is invariant under all rotations, so the three momentum maps
//! `I_n = n · (q × p_q + λ × p_λ)` are conserved by the discrete flow exactly; the terminal
//! cost breaks the symmetry at T only, which makes them non-zero.
//!
//! ```text
//! cargo run --release --example kepler3 -- [--steps N] [--scheme NAME] [--json] [--out DIR]
//! ```
//!
//! Prints a summary, writes `kepler3.csv` and `kepler3.svg` to `DIR` (default
//! `target/kepler3`), and with `--json` prints one JSON object as the last line.

#[path = "support/gallery.rs"]
mod gallery;
#[path = "support/svg.rs"]
mod svg;

use std::error::Error;
use std::time::Instant;

use ocp::models::Kepler3;
use ocp::prelude::*;

const NAME: &str = "kepler3";
const HORIZON: f64 = 2.0;
const START: ([f64; 3], [f64; 3]) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.1]);
const MODEL: Kepler3 = Kepler3 {
    weight: 5.0,
    q_target: [0.0, 1.2, 0.3],
    v_target: [-0.8, 0.0, 0.2],
};

fn problem(steps: usize, scheme: Scheme) -> Problem<'static, Kepler3, 3, 3> {
    Problem::new(&MODEL, HORIZON, steps)
        .scheme(scheme)
        .initial(START.0, START.1)
        .final_conditions(Final::free())
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = gallery::args_or_exit(NAME, 24, false);
    let start = Instant::now();
    let (cold, cold_history) = gallery::recording_residuals(|record| {
        problem(args.steps, args.scheme)
            .solver()
            .on_iteration(record)
            .solve()
    });
    let sol = cold?;
    let solve_seconds = start.elapsed().as_secs_f64();
    let route = gallery::default_route(&sol, cold_history);
    let n = sol.steps();
    let misses = gallery::replay_misses(&sol, &MODEL, &[n, 4 * n, 16 * n])?;
    let rows = gallery::refinement_study(&MODEL, &sol, gallery::RK4_PER_STEP, |steps, fine| {
        problem(steps, args.scheme)
            .solver()
            .initial_guess(Guess::Solution(fine))
            .solve()
    })?;
    let drifts: Vec<f64> = (0..3)
        .map(|i| sol.noether_drift(i).unwrap_or(f64::NAN))
        .collect();
    println!(
        "SO(3) Kepler problem, fully actuated: q(0) = {:?}, q̇(0) = {:?}, T = {HORIZON}, terminal weight w = {}",
        START.0, START.1, MODEL.weight
    );
    gallery::print_solve(&sol, &route, solve_seconds);
    println!(
        "  running cost {:.10}, terminal cost {:.10}",
        sol.running_cost, sol.terminal_cost
    );
    let (q_end, v_end) = (sol.q(n), sol.v(n));
    println!(
        "  q(T) = ({:.5}, {:.5}, {:.5}) against q_T = {:?}; q̇(T) = ({:.5}, {:.5}, {:.5}) against v_T = {:?}",
        q_end[0], q_end[1], q_end[2], MODEL.q_target, v_end[0], v_end[1], v_end[2], MODEL.v_target
    );
    for (i, name) in sol.symmetry_names.iter().enumerate() {
        println!(
            "  Noether {name}: I_0 = {:+.10}, max |I_k − I_0| = {:.2e}",
            sol.momentum_maps[i][0], drifts[i]
        );
    }
    gallery::print_replay(&misses, &rows);
    let picture = svg::render_grid(&panels(&sol, &route, &rows)?, 260.0, 3);
    gallery::write_outputs(&args.out, NAME, &sol, &picture)?;
    if args.json {
        let momenta: Vec<f64> = sol.momentum_maps.iter().map(|m| m[0]).collect();
        gallery::json_base(NAME, &sol, &route, solve_seconds)
            .number("noether_drift", drifts.iter().fold(0.0, |a, d| a.max(*d)))
            .numbers("noether_drifts", &drifts)
            .numbers("momentum_maps", &momenta)
            .replay(&misses, &rows)
            .print();
    }
    Ok(())
}

/// The controlled and the free orbit seen from above (x, y) and from the side (x, z), the
/// control, the drift of the three momentum maps, the Newton residuals and the replay miss.
fn panels(
    sol: &Solution<3, 3>,
    route: &gallery::Route,
    rows: &[gallery::GridRow],
) -> Result<Vec<svg::Panel>, SolveError> {
    let mut free = vec![];
    let start = (Vector::from(START.0), Vector::from(START.1));
    let record = |_: usize, _: f64, q: &Vector<3>, _: &Vector<3>| free.push([q[0], q[1], q[2]]);
    ocp::simulate(&MODEL, start, HORIZON, 400, |_| Vector::zeros(), record)?;
    // The step polynomials between the nodes (the grid is coarse for a high-order scheme).
    let controlled: Vec<[f64; 3]> = (0..=400)
        .map(|i| {
            let q = sol.q_at(HORIZON * i as f64 / 400.0);
            [q[0], q[1], q[2]]
        })
        .collect();
    let orbits = [&controlled[..], &free[..]];
    let colours = ["crimson", "steelblue", "darkgreen"];
    let control = (0..3)
        .map(|a| {
            (
                format!("u_{}", ["x", "y", "z"][a]),
                colours[a],
                gallery::control(sol, a),
            )
        })
        .collect();
    let drift = (0..3)
        .map(|i| {
            (
                sol.symmetry_names[i].to_string(),
                colours[i],
                gallery::noether_drift(sol, i),
            )
        })
        .collect();
    Ok(vec![
        projection("orbit from above", orbits, (0, 1), ("x", "y")),
        projection("orbit from the side", orbits, (0, 2), ("x", "z")),
        svg::curves("control u(t)", "t", "u", control),
        svg::curves(
            "Noether drift of the three rotations",
            "t",
            "I_k − I_0",
            drift,
        ),
        gallery::residual_panel(sol, route),
        gallery::miss_panel(rows, sol.scheme.order()),
    ])
}

/// The controlled and the free orbit projected on the coordinates `(a, b)`, with crosses at
/// the target and at the attracting centre.
fn projection(
    title: &str,
    [controlled, free]: [&[[f64; 3]]; 2],
    (a, b): (usize, usize),
    (x_label, y_label): (&str, &str),
) -> svg::Panel {
    let view = |path: &[[f64; 3]]| path.iter().map(|p| (p[a], p[b])).collect();
    let cross = |p: [f64; 3]| {
        let r = 0.04;
        let (x, y) = (p[a], p[b]);
        vec![(x - r, y), (x + r, y), (x, y), (x, y - r), (x, y + r)]
    };
    svg::Panel {
        title: title.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        series: vec![
            ("controlled".into(), "crimson", view(controlled)),
            ("free (u = 0)".into(), "gray", view(free)),
            ("target q_T".into(), "black", cross(MODEL.q_target)),
            ("centre".into(), "orange", cross([0.0; 3])),
        ],
        equal_axes: true,
    }
}
