//! Work-precision: solve time against the relative error of the optimal cost, for every scheme
//! over a range of grids, on the polar transfer, the Cartesian transfer, the SO(3) Kepler
//! problem, the polar transfer with its thrust bounded, and a tracking problem with a
//! time-dependent running cost. For each target error the fastest scheme and grid are marked,
//! and for the last two the ratio to CasADi's times on the same problems
//! (`scripts/reference/timings.py`, measured on this machine; stored below).
//!
//! `cargo bench --bench work_precision` prints the table and writes
//! `target/work_precision/{results.json,work_precision.svg}`.

#[path = "support/timing.rs"]
mod timing;

use std::fmt::Write as _;

use ocp::models::{Kepler3, OrbitTransfer};
use ocp::prelude::*;

const TARGETS: [f64; 3] = [1e-6, 1e-8, 1e-10];

/// `q̈ = u` tracking `sin 2t` with `ℓ = ½·10·(q − sin 2t)²`, from rest over T = 3, final state
/// free: J* = 4.1360100257829738 (exact, `scripts/reference/tracking.py`).
pub struct Tracking;

#[ocp_system]
impl Tracking {
    fn drift<S: Scalar>(&self, _q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [S::zero()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
    fn running_cost<S: Scalar>(&self, t: S, q: [S; 1], _v: [S; 1]) -> S {
        let e = q[0] - (2.0 * t).sin();
        5.0 * e * e
    }
}

const TRACKING_J: f64 = 4.136_010_025_782_974;
/// The bounded transfer (`|u| ≤ 0.158391`, `scripts/reference/bounded_transfer.py`).
const BOUNDED_J: f64 = 0.050_921_649_417_4;
const BOUNDED_U_MAX: f64 = 0.158_391;

/// CasADi's times to a relative J error (ms: IPOPT, fatrop), degree-3 Legendre collocation on
/// uniform grids, the smallest listed grid that reaches the target
/// (`scripts/reference/timings.py`; `None`: not reached up to N = 320, the bounded transfer
/// stalling near 1e-7 with the switches inside intervals).
/// `(IPOPT, fatrop)` milliseconds.
type IpoptFatrop = Option<(f64, f64)>;

const CASADI_MS: [(&str, f64, IpoptFatrop); 6] = [
    ("bounded transfer", 1e-6, Some((108.0, 75.0))),
    ("bounded transfer", 1e-8, None),
    (FITTED, 1e-6, Some((108.0, 75.0))),
    (FITTED, 1e-8, None),
    ("tracking", 1e-6, Some((1.5, 0.44))),
    ("tracking", 1e-8, Some((2.2, 0.74))),
];

/// The bounded transfer solved by `solve()` with nodes moved to the switches (timed as a
/// whole: the solve on the uniform grid, the rounds on the fitted grids, the allocations).
const FITTED: &str = "bounded transfer, nodes at the switches";

/// One measured point: a scheme on a grid.
struct Point {
    scheme: Scheme,
    steps: usize,
    iterations: usize,
    seconds: f64,
    error: f64,
}

/// Grids for a scheme: from 4 steps up, until the error is at round-off or the grid reaches
/// what an order-2 scheme needs for 1e-6 on these problems.
fn grids(scheme: Scheme) -> impl Iterator<Item = usize> {
    let top = if scheme.order() == 2 { 8192 } else { 256 };
    [
        4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256, 512, 1024, 2048, 4096, 8192,
    ]
    .into_iter()
    .filter(move |&n| n <= top)
}

/// Measures every scheme on one problem: `solve(n, scheme)` returns (cost, iterations) of a
/// solve, `time(n, scheme)` the median time of the same solve in a reused workspace.
fn sweep(
    reference: f64,
    solve: impl Fn(usize, Scheme) -> (f64, usize),
    time: impl Fn(usize, Scheme) -> f64,
) -> Vec<Point> {
    let mut points = Vec::new();
    for scheme in Scheme::ALL {
        for steps in grids(scheme) {
            let (cost, iterations) = solve(steps, scheme);
            let error = ((cost - reference) / reference).abs();
            let seconds = time(steps, scheme);
            points.push(Point {
                scheme,
                steps,
                iterations,
                seconds,
                error,
            });
            if error < 1e-13 {
                break;
            }
        }
    }
    points
}

/// The cost and iterations of a solve (NaN if it failed).
fn outcome<const D: usize, const M: usize>(
    sol: Result<Solution<D, M>, SolveError>,
) -> (f64, usize) {
    sol.map_or((f64::NAN, 0), |s| (s.cost(), s.iterations()))
}

/// `; CasADi + IPOPT a×, + fatrop b×` for a problem and target with stored CasADi times.
fn casadi_ratio(name: &str, target: f64, seconds: f64) -> String {
    let ms = seconds * 1e3;
    match CASADI_MS
        .iter()
        .find(|(p, t, _)| *p == name && *t == target)
    {
        Some((_, _, Some((ipopt, fatrop)))) => format!(
            "; {:.1}× faster than CasADi + IPOPT, {:.1}× than + fatrop",
            ipopt / ms,
            fatrop / ms
        ),
        Some((_, _, None)) => "; CasADi did not reach it".into(),
        None => String::new(),
    }
}

/// Richardson extrapolation of an order-8 member on two grids.
fn richardson(coarse: f64, fine: f64) -> f64 {
    fine + (fine - coarse) / (2f64.powi(8) - 1.0)
}

fn report(name: &str, points: &[Point], json: &mut String) {
    println!("\n{name}");
    println!(
        "{:>12} {:>6} {:>4} {:>11} {:>10}",
        "scheme", "N", "its", "time [ms]", "rel. err"
    );
    for p in points {
        println!(
            "{:>12} {:>6} {:>4} {:>11.4} {:>10.2e}",
            p.scheme.name(),
            p.steps,
            p.iterations,
            p.seconds * 1e3,
            p.error
        );
        let _ = writeln!(
            json,
            r#"{{"problem":"{name}","scheme":"{}","steps":{},"iterations":{},"seconds":{:e},"relative_error":{:e}}}"#,
            p.scheme.name(),
            p.steps,
            p.iterations,
            p.seconds,
            p.error
        );
    }
    for target in TARGETS {
        let best = (points.iter().filter(|p| p.error <= target))
            .min_by(|a, b| a.seconds.total_cmp(&b.seconds));
        match best {
            Some(p) => println!(
                "  fastest to {target:.0e}: {} N = {} in {:.3} ms (error {:.1e}){}",
                p.scheme.name(),
                p.steps,
                p.seconds * 1e3,
                p.error,
                casadi_ratio(name, target, p.seconds)
            ),
            None => println!("  fastest to {target:.0e}: not reached"),
        }
    }
}

fn main() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    // The transfer's optimal cost (MATH.md §7), the same in both coordinate systems.
    let transfer_cost = 0.037_853_382_648_984_9;
    let polar = transfer.polar_model();
    let cartesian = transfer.cartesian_model();
    let kepler = Kepler3 {
        weight: 5.0,
        q_target: [0.0, 1.2, 0.3],
        v_target: [-0.8, 0.0, 0.2],
    };
    let kepler_problem = |n, scheme| {
        Problem::new(&kepler, 2.0, n)
            .initial([1.0, 0.0, 0.0], [0.0, 1.0, 0.1])
            .final_conditions(Final::free())
            .scheme(scheme)
    };
    let polar_problem = |n, scheme| transfer.polar_problem(&polar, n).scheme(scheme);
    let cartesian_problem = |n, scheme| {
        (transfer.cartesian_definition(&cartesian, n).scheme(scheme))
            .solver()
            .initial_guess(Guess::States(transfer.spiral_guess(n)))
    };

    let polar_reference = richardson(
        polar_problem(48, Scheme::Lobatto5).solve().unwrap().cost(),
        polar_problem(96, Scheme::Lobatto5).solve().unwrap().cost(),
    );
    let kepler_reference = richardson(
        kepler_problem(48, Scheme::Lobatto5).solve().unwrap().cost(),
        kepler_problem(96, Scheme::Lobatto5).solve().unwrap().cost(),
    );
    println!(
        "references: polar transfer J* = {transfer_cost} (Richardson on lobatto5: {:+.1e}), \
         SO(3) Kepler J = {kepler_reference:.15}",
        polar_reference - transfer_cost
    );

    let polar_points = sweep(
        transfer_cost,
        |n, s| outcome(polar_problem(n, s).solve()),
        |n, s| {
            let problem = polar_problem(n, s);
            let mut ws = FullDiscretisation::new(&problem);
            timing::median_of_50ms(|| drop(problem.solver().solve_in(&mut ws)))
        },
    );
    let cartesian_points = sweep(
        transfer_cost,
        |n, s| outcome(cartesian_problem(n, s).solve()),
        |n, s| {
            let mut solve = cartesian_problem(n, s);
            let mut ws = FullDiscretisation::new(solve.problem());
            timing::median_of_50ms(|| drop(solve.solve_in(&mut ws)))
        },
    );
    let kepler_points = sweep(
        kepler_reference,
        |n, s| outcome(kepler_problem(n, s).solve()),
        |n, s| {
            let problem = kepler_problem(n, s);
            let mut ws = FullDiscretisation::new(&problem);
            timing::median_of_50ms(|| drop(problem.solver().solve_in(&mut ws)))
        },
    );

    let bounded_problem =
        |n, scheme| polar_problem(n, scheme).control_bounds([-BOUNDED_U_MAX], [BOUNDED_U_MAX]);
    let bounded_points = sweep(
        BOUNDED_J,
        |n, s| outcome(bounded_problem(n, s).solve()),
        |n, s| {
            let problem = bounded_problem(n, s);
            let mut ws = FullDiscretisation::new(&problem);
            timing::median_of_50ms(|| drop(problem.solver().solve_in(&mut ws)))
        },
    );
    let fitted = |n, s| bounded_problem(n, s).solver().nodes_at_switches(true);
    let fitted_points = sweep(
        BOUNDED_J,
        |n, s| outcome(fitted(n, s).solve()),
        |n, s| timing::median_of_50ms(|| drop(fitted(n, s).solve())),
    );
    let tracking_problem = |n, scheme| {
        Problem::new(&Tracking, 3.0, n)
            .scheme(scheme)
            .initial([0.0], [0.0])
            .final_conditions(Final::free())
    };
    let tracking_points = sweep(
        TRACKING_J,
        |n, s| outcome(tracking_problem(n, s).solve()),
        |n, s| {
            let problem = tracking_problem(n, s);
            let mut ws = FullDiscretisation::new(&problem);
            timing::median_of_50ms(|| drop(problem.solver().solve_in(&mut ws)))
        },
    );

    let mut json = String::new();
    let panels = [
        ("polar transfer", &polar_points),
        ("Cartesian transfer", &cartesian_points),
        ("SO(3) Kepler", &kepler_points),
        ("bounded transfer", &bounded_points),
        (FITTED, &fitted_points),
        ("tracking", &tracking_points),
    ];
    for (name, points) in panels {
        report(name, points, &mut json);
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/work_precision");
    let written = std::fs::create_dir_all(&dir)
        .and_then(|()| std::fs::write(dir.join("results.json"), &json))
        .and_then(|()| std::fs::write(dir.join("work_precision.svg"), svg(&panels)));
    match written {
        Ok(()) => println!("\nwrote {}", dir.display()),
        Err(e) => eprintln!("could not write {}: {e}", dir.display()),
    }
}

/// Log-log panels of relative error against time, one line per scheme.
fn svg(panels: &[(&str, &Vec<Point>)]) -> String {
    let (w, h, margin) = (360.0, 300.0, 50.0);
    let colours = [
        "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf",
    ];
    let (t_lo, t_hi, e_lo, e_hi) = (-5.0_f64, -1.0_f64, -15.0_f64, 0.0_f64);
    let x = |t: f64| {
        margin + (t.log10().clamp(t_lo, t_hi) - t_lo) / (t_hi - t_lo) * (w - margin - 10.0)
    };
    let y = |e: f64| {
        10.0 + (e_hi - e.max(1e-15).log10().clamp(e_lo, e_hi)) / (e_hi - e_lo) * (h - margin - 10.0)
    };
    let mut out = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{}" font-family="sans-serif" font-size="11">"#,
        w * panels.len() as f64,
        h + 20.0
    );
    out.push_str(r#"<rect width="100%" height="100%" fill="white"/>"#);
    for (i, (name, points)) in panels.iter().enumerate() {
        let dx = i as f64 * w;
        let _ = write!(out, r#"<g transform="translate({dx},0)">"#);
        let _ = write!(
            out,
            r#"<rect x="{margin}" y="10" width="{}" height="{}" fill="none" stroke="black"/>"#,
            w - margin - 10.0,
            h - margin - 10.0
        );
        for decade in (t_lo as i32)..=(t_hi as i32) {
            let px = x(10f64.powi(decade));
            let _ = write!(
                out,
                r##"<line x1="{px}" y1="10" x2="{px}" y2="{}" stroke="#ddd"/><text x="{px}" y="{}" text-anchor="middle">1e{decade}</text>"##,
                h - margin,
                h - margin + 14.0
            );
        }
        for decade in ((e_lo as i32)..=(e_hi as i32)).step_by(3) {
            let py = y(10f64.powi(decade));
            let _ = write!(
                out,
                r##"<line x1="{margin}" y1="{py}" x2="{}" y2="{py}" stroke="#ddd"/><text x="{}" y="{}" text-anchor="end">1e{decade}</text>"##,
                w - 10.0,
                margin - 4.0,
                py + 4.0
            );
        }
        let _ = write!(
            out,
            r#"<text x="{}" y="{}" text-anchor="middle">{name}: time [s]</text><text x="12" y="{}" transform="rotate(-90 12 {})" text-anchor="middle">relative error of J</text>"#,
            (w + margin) / 2.0,
            h - margin + 30.0,
            h / 2.0,
            h / 2.0
        );
        for target in TARGETS {
            let py = y(target);
            let _ = write!(
                out,
                r##"<line x1="{margin}" y1="{py}" x2="{}" y2="{py}" stroke="#999" stroke-dasharray="4 3"/>"##,
                w - 10.0
            );
        }
        for (k, scheme) in Scheme::ALL.iter().enumerate() {
            let line: Vec<String> = (points.iter())
                .filter(|p| p.scheme == *scheme && p.error.is_finite())
                .map(|p| format!("{:.1},{:.1}", x(p.seconds), y(p.error)))
                .collect();
            let colour = colours[k % colours.len()];
            let _ = write!(
                out,
                r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="1.5"/>"#,
                line.join(" ")
            );
            if i == 0 {
                // Bottom left: fast and accurate is where no scheme gets.
                let ly = h - margin - 8.0 - 13.0 * (Scheme::ALL.len() - 1 - k) as f64;
                let _ = write!(
                    out,
                    r#"<line x1="{}" y1="{ly}" x2="{}" y2="{ly}" stroke="{colour}" stroke-width="2"/><text x="{}" y="{}">{}</text>"#,
                    margin + 8.0,
                    margin + 23.0,
                    margin + 27.0,
                    ly + 4.0,
                    scheme.name()
                );
            }
        }
        out.push_str("</g>");
    }
    out.push_str("</svg>\n");
    out
}
