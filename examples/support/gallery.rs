//! What the gallery examples share: the command line, the replay and grid-refinement study,
//! the Newton residual histories, the summary lines and the JSON line.
#![allow(dead_code)]

use std::error::Error;
use std::path::{Path, PathBuf};

use ocp::Start;
use ocp::prelude::*;

use super::svg;

/// The options every gallery example accepts.
pub struct Args {
    pub steps: usize,
    pub scheme: Scheme,
    pub json: bool,
    pub out: PathBuf,
    /// `--horizon T`, for the examples that take one.
    pub horizon: Option<f64>,
}

/// `--steps N`, `--scheme NAME` (default gauss3, order 6), `--json`, `--out DIR` (default
/// `target/<name>`), and `--horizon T` where `takes_horizon`.
pub fn parse_args(name: &str, default_steps: usize, takes_horizon: bool) -> Result<Args, String> {
    let mut args = Args {
        steps: default_steps,
        scheme: Scheme::Gauss3,
        json: false,
        out: Path::new("target").join(name),
        horizon: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = |flag: &str| it.next().ok_or(format!("{flag} needs a value"));
        match a.as_str() {
            "--steps" => {
                args.steps = value("--steps")?
                    .parse()
                    .map_err(|e| format!("--steps: {e}"))?
            }
            "--scheme" => {
                let scheme = value("--scheme")?;
                args.scheme = scheme
                    .parse()
                    .map_err(|e| format!("--scheme {scheme}: {e}"))?
            }
            "--json" => args.json = true,
            "--horizon" if takes_horizon => {
                let t = value("--horizon")?;
                args.horizon = Some(t.parse().map_err(|e| format!("--horizon {t}: {e}"))?)
            }
            "--out" => args.out = value("--out")?.into(),
            "--help" | "-h" => {
                let horizon = if takes_horizon { " [--horizon T]" } else { "" };
                return Err(format!(
                    "usage: {name} [--steps N] [--scheme midpoint|trapezoidal|lobatto3..5|gauss2..4] \
                     [--json] [--out DIR]{horizon}"
                ));
            }
            other => return Err(format!("unknown argument `{other}` (try --help)")),
        }
    }
    if args.steps < 8 {
        return Err("--steps must be at least 8 (the refinement study solves on N/4)".into());
    }
    Ok(args)
}

/// The arguments, or the usage message and exit code 2.
pub fn args_or_exit(name: &str, default_steps: usize, takes_horizon: bool) -> Args {
    parse_args(name, default_steps, takes_horizon).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    })
}

/// The outcome of `solve` (a solve from the default guess, given the observer to pass to
/// `on_iteration`) with the residual `‖F‖∞` of every Newton iteration: the history of a solve
/// that fails is not in any `Solution`.
pub fn recording_residuals<const D: usize, const M: usize>(
    solve: impl FnOnce(
        &mut (dyn FnMut(&ocp::IterationReport) + Send),
    ) -> Result<Solution<D, M>, SolveError>,
) -> (Result<Solution<D, M>, SolveError>, Vec<f64>) {
    let mut history = Vec::new();
    let mut record = |report: &ocp::IterationReport| history.push(report.residual);
    let result = solve(&mut record);
    (result, history)
}

/// The route of a solution that Newton found from the default guess.
pub fn default_route<const D: usize, const M: usize>(
    sol: &Solution<D, M>,
    cold_history: Vec<f64>,
) -> Route {
    let description = match sol.start {
        Start::Guess => format!(
            "from the default guess (cubic q, λ = 0) in {} Newton iterations",
            sol.iterations()
        ),
        start => format!(
            "by the solve's fallback {start:?} in {} Newton iterations, after {} in the attempts \
             before it (plain Newton from the default guess first)",
            sol.iterations(),
            sol.failed_iterations
        ),
    };
    Route {
        description,
        default_guess_converged: sol.start == Start::Guess,
        stages: 0,
        path: vec![],
        cold_history,
    }
}

/// The miss of the replayed control at T, `max(|q(T) − q_N|, |q̇(T) − v_N|)`, for RK4 with
/// `rk4_steps` steps.
pub fn replay_miss<S: System<D, M>, const D: usize, const M: usize>(
    sol: &Solution<D, M>,
    model: &S,
    rk4_steps: usize,
) -> Result<f64, SolveError> {
    let (dq, dv) = sol.replay(model, rk4_steps)?;
    Ok(dq.max(dv))
}

/// One grid of the refinement study: steps, cost, Newton iterations and the replay miss
/// (NaN when Newton did not converge on that grid).
pub struct GridRow {
    pub steps: usize,
    pub cost: f64,
    pub iterations: usize,
    pub miss: f64,
}

/// The replay miss on coarser grids: the problem solved again on `N/4` and `N/2` steps, each
/// warm-started from `sol` (resampled), with the control replayed by RK4 on `rk4_per_step`
/// steps per solver step (fine enough that RK4's own error stays below the miss). The last
/// row is `sol` itself. A coarse grid on which Newton does not converge (too coarse for the
/// motion) gives a row of NaN.
pub fn refinement_study<S: System<D, M>, const D: usize, const M: usize>(
    model: &S,
    sol: &Solution<D, M>,
    rk4_per_step: usize,
    mut solve_on: impl FnMut(usize, &Solution<D, M>) -> Result<Solution<D, M>, SolveError>,
) -> Result<Vec<GridRow>, SolveError> {
    let n = sol.steps();
    let mut rows = Vec::new();
    for steps in [n / 4, n / 2] {
        let row = match solve_on(steps, sol) {
            Ok(coarse) => GridRow {
                steps,
                cost: coarse.cost(),
                iterations: coarse.iterations(),
                miss: replay_miss(&coarse, model, rk4_per_step * steps)?,
            },
            Err(_) => GridRow {
                steps,
                cost: f64::NAN,
                iterations: 0,
                miss: f64::NAN,
            },
        };
        rows.push(row);
    }
    rows.push(GridRow {
        steps: n,
        cost: sol.cost(),
        iterations: sol.iterations(),
        miss: replay_miss(sol, model, rk4_per_step * n)?,
    });
    Ok(rows)
}

/// Observed orders `log₂(miss_{N/2} / miss_N)` between consecutive rows (grids halve `h`).
pub fn observed_orders(rows: &[GridRow]) -> Vec<f64> {
    rows.windows(2)
        .map(|w| {
            (w[0].miss / w[1].miss).log2() * (w[1].steps as f64 / w[0].steps as f64).log2().recip()
        })
        .collect()
}

/// Prints the replay misses at the given RK4 step counts and the refinement table.
pub fn print_replay(misses: &[(usize, f64)], rows: &[GridRow]) {
    let list: Vec<String> = misses
        .iter()
        .map(|(n, m)| format!("{m:.2e} ({n} RK4 steps)"))
        .collect();
    println!(
        "  replay miss max(|q(T) − q_N|, |q̇(T) − v_N|): {}",
        list.join(", ")
    );
    println!(
        "  grid refinement (RK4 replay on the solver's grid × {}):",
        RK4_PER_STEP
    );
    let orders = observed_orders(rows);
    for (i, row) in rows.iter().enumerate() {
        let order = if i == 0 || orders[i - 1].is_nan() {
            String::new()
        } else {
            format!(", observed order {:.2}", orders[i - 1])
        };
        if row.miss.is_nan() {
            println!(
                "    N = {:5}: Newton did not converge on this grid",
                row.steps
            );
            continue;
        }
        println!(
            "    N = {:5}: J = {:.10}, {:2} iterations, miss {:.2e}{order}",
            row.steps, row.cost, row.iterations, row.miss
        );
    }
}

/// RK4 steps per solver step in the refinement study.
pub const RK4_PER_STEP: usize = 16;

/// Creates `dir` and writes `name.csv` (the solution) and `name.svg` (the picture).
pub fn write_outputs<const D: usize, const M: usize>(
    dir: &Path,
    name: &str,
    sol: &Solution<D, M>,
    svg: &str,
) -> Result<(), Box<dyn Error>> {
    std::fs::create_dir_all(dir)?;
    let (csv, picture) = (
        dir.join(format!("{name}.csv")),
        dir.join(format!("{name}.svg")),
    );
    std::fs::write(&csv, sol.to_csv())?;
    std::fs::write(&picture, svg)?;
    println!("  wrote {} and {}", csv.display(), picture.display());
    Ok(())
}

/// A JSON object written field by field on one line (numbers in Rust's round-trip format).
#[derive(Default)]
pub struct JsonLine(Vec<String>);

impl JsonLine {
    pub fn text(mut self, key: &str, value: &str) -> Self {
        let escaped = value.replace('\\', "\\\\").replace('"', "\\\"");
        self.0.push(format!("\"{key}\":\"{escaped}\""));
        self
    }
    pub fn number(mut self, key: &str, value: f64) -> Self {
        let v = if value.is_finite() {
            format!("{value:e}")
        } else {
            "null".into()
        };
        self.0.push(format!("\"{key}\":{v}"));
        self
    }
    pub fn count(mut self, key: &str, value: usize) -> Self {
        self.0.push(format!("\"{key}\":{value}"));
        self
    }
    pub fn flag(mut self, key: &str, value: bool) -> Self {
        self.0.push(format!("\"{key}\":{value}"));
        self
    }
    pub fn numbers(mut self, key: &str, values: &[f64]) -> Self {
        let list: Vec<String> = values
            .iter()
            .map(|v| {
                if v.is_finite() {
                    format!("{v:e}")
                } else {
                    "null".into()
                }
            })
            .collect();
        self.0.push(format!("\"{key}\":[{}]", list.join(",")));
        self
    }
    /// The replay misses as `[{"rk4_steps":n,"miss":m}, …]` and the refinement rows.
    pub fn replay(mut self, misses: &[(usize, f64)], rows: &[GridRow]) -> Self {
        let m: Vec<String> = misses
            .iter()
            .map(|(n, m)| format!("{{\"rk4_steps\":{n},\"miss\":{m:e}}}"))
            .collect();
        self.0.push(format!("\"replay_miss\":[{}]", m.join(",")));
        let r: Vec<String> = rows
            .iter()
            .map(|r| {
                let number = |x: f64| {
                    if x.is_finite() {
                        format!("{x:e}")
                    } else {
                        "null".into()
                    }
                };
                format!(
                    "{{\"steps\":{},\"cost\":{},\"iterations\":{},\"miss\":{}}}",
                    r.steps,
                    number(r.cost),
                    r.iterations,
                    number(r.miss)
                )
            })
            .collect();
        self.0.push(format!("\"refinement\":[{}]", r.join(",")));
        self.numbers("miss_order", &observed_orders(rows))
    }
    pub fn print(self) {
        println!("{{{}}}", self.0.join(","));
    }
}

/// How a solution was reached, for the summary, the JSON line and the residual panel.
pub struct Route {
    pub description: String,
    pub default_guess_converged: bool,
    /// Solves of the continuation that converged (0 without one).
    pub stages: usize,
    /// The accepted continuation stages as (parameter, J).
    pub path: Vec<(f64, f64)>,
    /// Newton residuals of the solve from the default guess (converged or not).
    pub cold_history: Vec<f64>,
}

/// The lines every summary has: scheme and grid, the route, cost, Newton, time.
pub fn print_solve<const D: usize, const M: usize>(
    sol: &Solution<D, M>,
    route: &Route,
    seconds: f64,
) {
    println!("  scheme {}, N = {} steps", sol.scheme.name(), sol.steps());
    println!("  reached {}", route.description);
    println!("  cost J = {:.10}", sol.cost());
    println!(
        "  Newton iterations {} (final solve), residual ‖F‖∞ {:.2e} ({:?})",
        sol.iterations(),
        sol.residual(),
        sol.termination()
    );
    println!(
        "  solve time {:.1} ms (all solves of the route)",
        seconds * 1e3
    );
}

/// The fields every JSON line has.
pub fn json_base<const D: usize, const M: usize>(
    name: &str,
    sol: &Solution<D, M>,
    route: &Route,
    seconds: f64,
) -> JsonLine {
    JsonLine::default()
        .text("problem", name)
        .text("scheme", sol.scheme.name())
        .count("steps", sol.steps())
        .number("horizon", sol.horizon)
        .number("cost", sol.cost())
        .count("iterations", sol.iterations())
        .number("residual", sol.residual())
        .number("solve_seconds", seconds)
        .flag("default_guess_converged", route.default_guess_converged)
        .count("continuation_stages", route.stages)
        .text("route", &route.description)
}

/// log₁₀ ‖F‖∞ per Newton iteration of the final solve and, when it failed, of the solve from
/// the default guess.
pub fn residual_panel<const D: usize, const M: usize>(
    sol: &Solution<D, M>,
    route: &Route,
) -> svg::Panel {
    let mut series = vec![];
    if !route.default_guess_converged {
        let cold = svg::log10_by_index(&route.cold_history);
        series.push(("default guess (failed)".into(), "crimson", cold));
    }
    let last = svg::log10_by_index(&sol.residual_history);
    series.push(("final solve".into(), "black", last));
    svg::curves("Newton residual", "iteration", "log₁₀ ‖F‖∞", series)
}

/// log₁₀ of the replay miss against log₁₀ N, with a line of slope −(scheme order).
pub fn miss_panel(rows: &[GridRow], order: u32) -> svg::Panel {
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| ((r.steps as f64).log10(), r.miss.log10()))
        .collect();
    let slope = f64::from(order);
    let reference = pts.first().map_or_else(Vec::new, |&(x0, y0)| {
        let x1 = pts.last().map_or(x0, |p| p.0);
        vec![(x0, y0), (x1, y0 - slope * (x1 - x0))]
    });
    svg::curves(
        "replay miss under refinement",
        "log₁₀ N",
        "log₁₀ miss",
        vec![
            (format!("slope −{order}"), "gray", reference),
            ("miss".into(), "black", pts),
        ],
    )
}

/// The replay misses of `sol` at `rk4_steps` RK4 step counts.
pub fn replay_misses<S: System<D, M>, const D: usize, const M: usize>(
    sol: &Solution<D, M>,
    model: &S,
    rk4_steps: &[usize],
) -> Result<Vec<(usize, f64)>, SolveError> {
    rk4_steps
        .iter()
        .map(|&k| Ok((k, replay_miss(sol, model, k)?)))
        .collect()
}

/// Prints why the solve from the default guess failed and what comes next.
pub fn print_cold_failure(error: &SolveError, next: &str) {
    println!("  default guess: {error}; {next}");
}

/// A chain of two links at nine instants from t = 0 (light) to T (dark), shoulder at the
/// origin, with the path of its tip; `q_at` is the solution's configuration at time t.
pub fn two_link_snapshots(
    title: &str,
    links: &ocp::models::TwoLinkParameters,
    horizon: f64,
    q_at: impl Fn(f64) -> Vector<2>,
) -> svg::Panel {
    let joints = |t: f64| {
        let q = q_at(t);
        links.joints([q[0], q[1]])
    };
    let figures = (0..9)
        .map(|i| {
            let [elbow, tip] = joints(horizon * i as f64 / 8.0);
            vec![(0.0, 0.0), (elbow[0], elbow[1]), (tip[0], tip[1])]
        })
        .collect();
    let mut series = svg::snapshots(figures);
    let tip_path = (0..=200)
        .map(|i| {
            let [_, tip] = joints(horizon * i as f64 / 200.0);
            (tip[0], tip[1])
        })
        .collect();
    series.push(("tip".into(), "orange", tip_path));
    svg::Panel {
        title: title.into(),
        x_label: "x [m]".into(),
        y_label: "y [m]".into(),
        series,
        equal_axes: true,
    }
}

/// Component `i` of the node coordinates against time.
pub fn coordinate<const D: usize, const M: usize>(
    sol: &Solution<D, M>,
    i: usize,
) -> Vec<(f64, f64)> {
    (0..=sol.steps())
        .map(|k| (sol.times[k], sol.q(k)[i]))
        .collect()
}

/// Control component `a` against time, at the scheme's quadrature nodes.
pub fn control<const D: usize, const M: usize>(sol: &Solution<D, M>, a: usize) -> Vec<(f64, f64)> {
    (sol.control_times.iter().zip(&sol.controls))
        .map(|(t, u)| (*t, u[a]))
        .collect()
}

/// `I_k − I_0` of symmetry `i` against time.
pub fn noether_drift<const D: usize, const M: usize>(
    sol: &Solution<D, M>,
    i: usize,
) -> Vec<(f64, f64)> {
    let first = sol.momentum_maps[i][0];
    (sol.times.iter().zip(&sol.momentum_maps[i]))
        .map(|(t, m)| (*t, m - first))
        .collect()
}

/// One motor of a double pendulum: its name (in the summary and the picture).
pub struct SingleMotor<'a> {
    /// The example's name.
    pub name: &'a str,
    /// What the summary's first line says about the problem.
    pub title: String,
    /// Where the motor sits ("shoulder" or "elbow").
    pub joint: &'a str,
}

/// The rest of a single-motor double-pendulum example once its swing-up is solved: the
/// replay and refinement study (the coarser grids warm-started from `sol` through
/// `problem(steps)`), the summary, the picture, the CSV and the JSON line.
pub fn finish_double_pendulum<S: System<2, 1> + 'static>(
    (args, motor): (&Args, &SingleMotor<'_>),
    (model, links): (&S, &ocp::models::TwoLinkParameters),
    (sol, route, solve_seconds): (&Solution<2, 1>, &Route, f64),
    problem: impl Fn(usize) -> Problem<'static, S, 2, 1>,
) -> Result<(), Box<dyn Error>> {
    let n = sol.steps();
    let misses = replay_misses(sol, model, &[n, 4 * n, 16 * n])?;
    let rows = refinement_study(model, sol, RK4_PER_STEP, |steps, fine| {
        problem(steps)
            .solver()
            .initial_guess(Guess::Solution(fine))
            .solve()
    })?;
    println!("{}", motor.title);
    print_solve(sol, route, solve_seconds);
    let peak = sol.controls.iter().fold(0.0_f64, |a, u| a.max(u[0].abs()));
    println!("  peak {} torque |u| {peak:.3} N·m", motor.joint);
    print_replay(&misses, &rows);
    let panels = double_pendulum_panels(sol, route, &rows, (links, motor.joint));
    let picture = svg::render_grid(&panels, 260.0, 3);
    write_outputs(&args.out, motor.name, sol, &picture)?;
    if args.json {
        json_base(motor.name, sol, route, solve_seconds)
            .number("peak_torque", peak)
            .replay(&misses, &rows)
            .print();
    }
    Ok(())
}

/// The pendulum at nine instants, the torque, the angles, the mechanical energy, the Newton
/// residuals and the replay miss against N.
fn double_pendulum_panels(
    sol: &Solution<2, 1>,
    route: &Route,
    rows: &[GridRow],
    (links, joint): (&ocp::models::TwoLinkParameters, &str),
) -> Vec<svg::Panel> {
    let title = "swing-up, t = 0 (light) … T (dark)";
    let energy = (0..=sol.steps())
        .map(|k| {
            let (q, v) = (sol.q(k), sol.v(k));
            (sol.times[k], links.energy([q[0], q[1]], [v[0], v[1]]))
        })
        .collect();
    vec![
        two_link_snapshots(title, links, sol.horizon, |t| sol.q_at(t)),
        svg::curves(
            &format!("{joint} torque u(t)"),
            "t [s]",
            "u [N·m]",
            vec![("u".into(), "darkgreen", control(sol, 0))],
        ),
        svg::curves(
            "joint angles",
            "t [s]",
            "θ [rad]",
            vec![
                ("θ₁ shoulder".into(), "crimson", coordinate(sol, 0)),
                ("θ₂ elbow".into(), "steelblue", coordinate(sol, 1)),
            ],
        ),
        svg::curves(
            "mechanical energy",
            "t [s]",
            "E [J]",
            vec![("E".into(), "purple", energy)],
        ),
        residual_panel(sol, route),
        miss_panel(rows, sol.scheme.order()),
    ]
}
