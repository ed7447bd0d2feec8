//! How often Newton converges from poor guesses, and to what: swing-ups and an orbit raising,
//! each from 50 straight-line-type guesses, with plain Newton and with the default solve
//! (plain Newton, then inertia-controlled steps and the other fallbacks of `Solve::solve`).
//!
//! ```text
//! cargo run --release --example hard_problems -- [--guesses K] [--scheme NAME] [--json]
//! ```
//!
//! For every problem it prints how many guesses converge, how many of those are certified
//! local minima (the second-order certificate), the distinct costs found, the mean Newton
//! iterations of the successful solves (with the failed attempts before them), and the
//! result from the default guess.

use std::error::Error;
use std::f64::consts::PI;
use std::time::Instant;

use ocp::models::{CartPole, OrbitTransfer, Pendubot, TwoLinkArm, TwoLinkParameters};
use ocp::prelude::*;
use ocp::{Guess, SolveError, State, System, Vector};

/// A torque-driven pendulum `q̈ = −sin q + u` (fully actuated, nonconvex).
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

/// What one way of solving did over the guesses.
#[derive(Default)]
struct Tally {
    converged: usize,
    minima: usize,
    costs: Vec<f64>,
    iterations: usize,
    seconds: f64,
}

impl Tally {
    fn record<const D: usize, const M: usize>(&mut self, r: &Result<Solution<D, M>, SolveError>) {
        let Ok(sol) = r else { return };
        self.converged += 1;
        self.minima += usize::from(sol.certificate().is_minimum());
        self.iterations += sol.iterations() + sol.failed_iterations;
        if !self
            .costs
            .iter()
            .any(|c| (c - sol.cost()).abs() <= 1e-6 * c.abs().max(1.0))
        {
            self.costs.push(sol.cost());
            self.costs.sort_by(f64::total_cmp);
        }
    }

    fn summary(&self, guesses: usize) -> String {
        let shown: Vec<String> = self
            .costs
            .iter()
            .take(4)
            .map(|c| format!("{c:.6}"))
            .collect();
        let more = if self.costs.len() > 4 { ", …" } else { "" };
        format!(
            "{:>2}/{guesses} converge, {:>2} minima, {:>5.1} iterations, {:>6.2} s; J ∈ {{{}{more}}}",
            self.converged,
            self.minima,
            self.iterations as f64 / self.converged.max(1) as f64,
            self.seconds,
            shown.join(", "),
        )
    }

    fn json(&self) -> String {
        let costs: Vec<String> = self.costs.iter().map(|c| format!("{c:.12e}")).collect();
        format!(
            "{{\"converged\":{},\"minima\":{},\"iterations\":{},\"seconds\":{:.4},\"costs\":[{}]}}",
            self.converged,
            self.minima,
            self.iterations,
            self.seconds,
            costs.join(",")
        )
    }
}

/// The guesses: the straight line from `q0` to `qT` plus `a (1 + i/2) sin((k + i) π s)` in
/// component i, `a` over [−2, 2), `k = 1 … 4` (guess 25 of 50 is the straight line), `λ = 0`.
fn guesses<const D: usize>(
    n: usize,
    q0: [f64; D],
    q1: [f64; D],
    count: usize,
) -> Vec<Vec<State<D>>> {
    (0..count)
        .map(|g| {
            let a = (g as f64 / count as f64 - 0.5) * 4.0;
            let k = 1 + g % 4;
            (0..=n)
                .map(|j| {
                    let s = j as f64 / n as f64;
                    let q = Vector::<D>::from_fn(|i, _| {
                        let wave = ((k + i) as f64 * PI * s).sin();
                        q0[i] + (q1[i] - q0[i]) * s + a * (1.0 + 0.5 * i as f64) * wave
                    });
                    State::new(q, Vector::zeros())
                })
                .collect()
        })
        .collect()
}

/// Plain Newton and the default solve from every guess, and the default guess.
fn survey<S: System<D, M>, const D: usize, const M: usize>(
    name: &str,
    problem: Problem<'_, S, D, M>,
    ends: ([f64; D], [f64; D]),
    count: usize,
) -> (String, String) {
    let starts = guesses(problem.steps(), ends.0, ends.1, count);
    let mut tallies = [Tally::default(), Tally::default()];
    for (tally, fallbacks) in tallies.iter_mut().zip([false, true]) {
        let clock = Instant::now();
        for guess in &starts {
            let solve = problem.solver().initial_guess(Guess::States(guess.clone()));
            tally.record(&solve.fallbacks(fallbacks).solve());
        }
        tally.seconds = clock.elapsed().as_secs_f64();
    }
    let default = describe(&problem.solver().fallbacks(false).solve());
    let fallback = describe(&problem.solve());
    let text = format!(
        "{name}\n  plain Newton:  {}\n  default solve: {}\n  default guess: plain {default}; default solve {fallback}",
        tallies[0].summary(count),
        tallies[1].summary(count),
    );
    let json = format!(
        "{{\"problem\":\"{name}\",\"plain\":{},\"default\":{}}}",
        tallies[0].json(),
        tallies[1].json()
    );
    (text, json)
}

fn describe<const D: usize, const M: usize>(r: &Result<Solution<D, M>, SolveError>) -> String {
    match r {
        Ok(sol) => format!(
            "J = {:.8} ({:?}, {} + {} failed iterations, {:?})",
            sol.cost(),
            sol.certificate().extremal,
            sol.iterations(),
            sol.failed_iterations,
            sol.start
        ),
        Err(e) => format!("fails ({e})"),
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().collect();
    let json = args.iter().any(|a| a == "--json");
    let count = match args.iter().position(|a| a == "--guesses") {
        Some(i) => args.get(i + 1).ok_or("--guesses needs a number")?.parse()?,
        None => 50,
    };
    let scheme: Scheme = match args.iter().position(|a| a == "--scheme") {
        Some(i) => args.get(i + 1).ok_or("--scheme needs a name")?.parse()?,
        None => Scheme::Midpoint,
    };
    let n = 100;
    let pendulum = Pendulum;
    let cart_pole = CartPole {
        cart_mass: 1.0,
        pole_mass: 0.3,
        length: 0.5,
        gravity: 9.81,
    };
    let arm = TwoLinkArm {
        links: TwoLinkParameters::UNIFORM_RODS,
    };
    let pendubot = Pendubot {
        links: TwoLinkParameters::UNIFORM_RODS,
    };
    let swing = |model, t, end: [f64; 1]| {
        Problem::new(model, t, n)
            .scheme(scheme)
            .initial([0.0], [0.0])
            .final_conditions(Final::fixed(end, [0.0]))
    };
    let mut reports = vec![
        survey(
            "pendulum swing-up, T = 6",
            swing(&pendulum, 6.0, [PI]),
            ([0.0], [PI]),
            count,
        ),
        survey(
            "pendulum swing-up, T = 10",
            swing(&pendulum, 10.0, [PI]),
            ([0.0], [PI]),
            count,
        ),
    ];
    for t in [3.0, 5.0] {
        let problem = Problem::new(&cart_pole, t, n)
            .scheme(scheme)
            .initial([0.0, 0.0], [0.0, 0.0])
            .final_conditions(Final::fixed([0.0, PI], [0.0, 0.0]));
        let name = format!("cart-pole swing-up, T = {t}");
        reports.push(survey(&name, problem, ([0.0, 0.0], [0.0, PI]), count));
    }
    let raised = [PI / 2.0, PI / 2.0];
    let problem = Problem::new(&arm, 2.0, n)
        .scheme(scheme)
        .initial([0.0, 0.0], [0.0, 0.0])
        .final_conditions(Final::fixed(raised, [0.0, 0.0]));
    reports.push(survey(
        "two-link arm, hanging to raised, T = 2",
        problem,
        ([0.0; 2], raised),
        count,
    ));
    let problem = Problem::new(&pendubot, 2.0, n)
        .scheme(scheme)
        .initial([0.0, 0.0], [0.0, 0.0])
        .final_conditions(Final::fixed([PI, 0.0], [0.0, 0.0]));
    reports.push(survey(
        "pendubot swing-up, T = 2",
        problem,
        ([0.0; 2], [PI, 0.0]),
        count,
    ));
    let transfer = OrbitTransfer {
        r_target: 4.0,
        revolutions: 0.5,
    };
    let polar = transfer.polar_model();
    let problem = transfer.polar_problem(&polar, 200).scheme(scheme);
    let end = [4.0, PI];
    reports.push(survey(
        "orbit raising to r = 4, polar, N = 200",
        problem,
        ([1.0, 0.0], end),
        count,
    ));
    // Orbit raising over several revolutions: r = 1 → 3 in 1.5 periods of the transfer ellipse.
    let spiral = OrbitTransfer {
        r_target: 3.0,
        revolutions: 1.5,
    };
    let problem = spiral.polar_problem(&polar, 200).scheme(scheme);
    let end = [3.0, 3.0 * PI];
    let name = "orbit raising to r = 3 over 1.5 revolutions, polar, N = 200";
    reports.push(survey(name, problem, ([1.0, 0.0], end), count));
    for (text, _) in &reports {
        println!("{text}");
    }
    if json {
        let all: Vec<&str> = reports.iter().map(|(_, j)| j.as_str()).collect();
        println!("[{}]", all.join(","));
    }
    Ok(())
}
