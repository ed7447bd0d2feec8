//! The second-order certificate (MATH.md §9) against independent computations: the inertia
//! of a finite-difference Hessian of the discrete action (dense eigenvalues), convex problems
//! (every extremal a minimum), and the continuous second variation of a pendulum swing-up
//! with several extremals.

use std::f64::consts::PI;

use ocp::models::{CoupledPendulums, DoubleIntegrator, OrbitTransfer};
use ocp::nalgebra::{DMatrix, SymmetricEigen};
use ocp::prelude::*;
use ocp::{Condition, Discretisation, Extremal, Guess, Inertia, State, System, Vector};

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

fn inertia_of(m: &DMatrix<f64>) -> Inertia {
    let e = SymmetricEigen::new(m.clone()).eigenvalues;
    let scale = e.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
    let tiny = 1e-7 * scale;
    Inertia {
        positive: e.iter().filter(|&&x| x > tiny).count(),
        negative: e.iter().filter(|&&x| x < -tiny).count(),
        zero: e.iter().filter(|&&x| x.abs() <= tiny).count(),
    }
}

/// The discrete action `S̃` of a two-point scheme as a function of its free unknowns, written
/// from the public API in the natural order `λ_0, (q_k, λ_k)_{0<k<N}, q_N free, λ_N, w free`.
struct Action<'a, S, const D: usize, const M: usize> {
    disc: Discretisation<'a, S, D, M>,
    nodes: Vec<State<D>>,
    q_free: [bool; D],
    v_free: [bool; D],
    v_fixed: [f64; D],
}

impl<S: System<D, M>, const D: usize, const M: usize> Action<'_, S, D, M> {
    fn unknowns(&self, w: &Vector<D>) -> Vec<f64> {
        let n = self.nodes.len() - 1;
        let mut z: Vec<f64> = self.nodes[0].lam.iter().copied().collect();
        for y in &self.nodes[1..n] {
            z.extend(y.q.iter().chain(y.lam.iter()));
        }
        z.extend(
            (0..D)
                .filter(|&i| self.q_free[i])
                .map(|i| self.nodes[n].q[i]),
        );
        z.extend(self.nodes[n].lam.iter());
        z.extend((0..D).filter(|&i| self.v_free[i]).map(|i| w[i]));
        z
    }

    fn value(&self, z: &[f64]) -> f64 {
        let n = self.nodes.len() - 1;
        let mut nodes = self.nodes.clone();
        let mut it = z.iter().copied();
        let mut next = || it.next().expect("enough unknowns");
        for i in 0..D {
            nodes[0].lam[i] = next();
        }
        for y in &mut nodes[1..n] {
            for i in 0..2 * D {
                if i < D {
                    y.q[i] = next()
                } else {
                    y.lam[i - D] = next()
                }
            }
        }
        for i in (0..D).filter(|&i| self.q_free[i]) {
            nodes[n].q[i] = next();
        }
        for i in 0..D {
            nodes[n].lam[i] = next();
        }
        let w = Vector::<D>::from_fn(|i, _| {
            if self.v_free[i] {
                next()
            } else {
                self.v_fixed[i]
            }
        });
        let steps: f64 = (0..n)
            .map(|k| {
                self.disc
                    .discrete_lagrangian(&nodes[k], &nodes[k + 1])
                    .expect("L_d")
            })
            .sum();
        steps + nodes[n].lam.dot(&w) + self.disc.model().terminal_cost(&nodes[n].q, &w)
    }

    /// Central second differences of the value.
    fn hessian(&self, z: &[f64]) -> DMatrix<f64> {
        let (n, e) = (z.len(), 1e-4);
        let at = |i: usize, si: f64, j: usize, sj: f64| {
            let mut x = z.to_vec();
            x[i] += si * e;
            x[j] += sj * e;
            self.value(&x)
        };
        DMatrix::from_fn(n, n, |i, j| {
            (at(i, 1.0, j, 1.0) - at(i, 1.0, j, -1.0) - at(i, -1.0, j, 1.0) + at(i, -1.0, j, -1.0))
                / (4.0 * e * e)
        })
    }
}

fn fd_inertia<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    sol: &Solution<D, M>,
) -> Inertia {
    let (q, v) = problem
        .final_state()
        .conditions()
        .expect("per-component conditions");
    let free = |c: [Condition; D]| c.map(|c| c == Condition::Free);
    let action = Action {
        disc: problem.discretisation(),
        nodes: sol.states.clone(),
        q_free: free(q),
        v_free: free(v),
        v_fixed: v.map(|c| c.value().unwrap_or(0.0)),
    };
    let w = -sol.momenta[problem.steps()].lam;
    inertia_of(&action.hessian(&action.unknowns(&w)))
}

/// The distinct extremals Newton reaches from the guesses `q = πs + a sin(kπs)`, `λ = 0`.
fn pendulum_extremals(problem: &Problem<'_, Pendulum, 1, 1>) -> Vec<Solution<1, 1>> {
    let n = problem.steps();
    let mut extremals: Vec<Solution<1, 1>> = Vec::new();
    for (k, a) in (1..=3).flat_map(|k| [-2.0, -1.0, 1.0, 2.0].map(|a| (k, a))) {
        let guess = (0..=n)
            .map(|i| {
                let s = i as f64 / n as f64;
                let q = PI * s + a * (k as f64 * PI * s).sin();
                State::new(Vector::from([q]), Vector::zeros())
            })
            .collect();
        let mut solve = problem
            .solver()
            .initial_guess(Guess::States(guess))
            .fallbacks(false);
        let Ok(sol) = solve.solve() else {
            continue;
        };
        if !extremals
            .iter()
            .any(|e| (e.cost() - sol.cost()).abs() < 1e-6)
        {
            extremals.push(sol);
        }
    }
    extremals
}

#[test]
fn the_band_inertia_is_that_of_the_dense_finite_difference_hessian() {
    let pendulum = Pendulum;
    let coupled = CoupledPendulums { k: 0.7, c: 0.3 };
    for scheme in [Scheme::Midpoint, Scheme::Trapezoidal] {
        // Fixed final state, fully actuated: minima and saddles from several guesses.
        let n = 16;
        let problem = Problem::new(&pendulum, 6.0, n)
            .scheme(scheme)
            .initial([0.0], [0.0])
            .final_conditions(Final::fixed([PI], [0.0]));
        let mut saddles = 0;
        for sol in pendulum_extremals(&problem) {
            let found = sol.certificate().inertia.expect("an inertia");
            assert_eq!(found, fd_inertia(&problem, &sol), "pendulum, {scheme:?}");
            saddles += usize::from(!sol.certificate().is_minimum());
        }
        assert!(
            saddles > 0,
            "{scheme:?}: no saddle among the pendulum's extremals"
        );
        // Under-actuated, free final state with a non-quadratic terminal cost (free w).
        let problem = Problem::new(&coupled, 2.0, 6)
            .scheme(scheme)
            .initial([0.3, -0.2, 0.1], [0.0, 0.1, 0.0])
            .final_conditions(Final::free());
        let sol = problem.solve().expect("coupled pendulums");
        let found = sol.certificate().inertia.expect("an inertia");
        assert_eq!(found, fd_inertia(&problem, &sol), "coupled, {scheme:?}");
        // Mixed: one q and one q̇ component free.
        let problem = problem.final_conditions(
            Final::fixed([0.0, 0.1, 0.0], [0.0, 0.0, 0.0])
                .free_q(0)
                .free_v(2),
        );
        let sol = problem.solve().expect("coupled pendulums, mixed");
        let found = sol.certificate().inertia.expect("an inertia");
        assert_eq!(
            found,
            fd_inertia(&problem, &sol),
            "coupled mixed, {scheme:?}"
        );
    }
}

#[test]
fn linear_quadratic_problems_are_certified_minima_for_every_scheme() {
    let weighted = DoubleIntegrator::<2> {
        weight: 3.0,
        q_target: [1.0, -1.0],
        v_target: [0.5, 0.0],
    };
    let finals = [
        Final::fixed([1.0, 2.0], [0.0, -1.0]),
        Final::free(),
        Final::fixed([1.0, 2.0], [0.0, -1.0]).free_q(1).free_v(0),
    ];
    for scheme in Scheme::ALL {
        for fin in finals {
            let sol = Problem::new(&weighted, 1.5, 10)
                .scheme(scheme)
                .initial([0.0, 0.5], [1.0, 0.0])
                .final_conditions(fin)
                .solve()
                .expect("LQ problem");
            let c = sol.certificate();
            assert_eq!(c.extremal, Extremal::Minimum, "{scheme:?} {fin:?}: {c:?}");
        }
    }
}

#[test]
fn the_orbit_transfers_are_certified_minima() {
    let transfer = OrbitTransfer {
        r_target: 2.0,
        revolutions: 0.5,
    };
    let (polar, cartesian) = (transfer.polar_model(), transfer.cartesian_model());
    for scheme in Scheme::ALL {
        let sol = transfer.polar_problem(&polar, 40).scheme(scheme).solve();
        let c = *sol.expect("polar").certificate();
        assert_eq!(c.extremal, Extremal::Minimum, "polar {scheme:?}: {c:?}");
    }
    // The terminal manifold brings three multipliers.
    let sol = transfer
        .cartesian_problem(&cartesian, 60)
        .solve()
        .expect("cartesian");
    let c = sol.certificate();
    assert_eq!(c.extremal, Extremal::Minimum, "cartesian: {c:?}");
    assert_eq!(c.minimum.negative, 61 * 2 + 3);
}

/// The continuous second variation of `J[q] = ∫ ½ (q̈ + sin q)² dt` at the extremal `sol`,
/// `δ²J[η] = ∫ (η̈ + cos q η)² − u sin q η² dt`, on `modes` functions that vanish with their
/// derivative at both ends; returns the number of negative eigenvalues of its matrix.
fn second_variation_negatives(sol: &Solution<1, 1>, modes: usize) -> usize {
    let t_end = sol.horizon;
    let eta = |m: usize, t: f64| {
        let s = PI * t / t_end;
        s.sin().powi(2) * ((m + 1) as f64 * s).sin()
    };
    let eta_dd = |m: usize, t: f64| {
        let e = 1e-3;
        (eta(m, t + e) - 2.0 * eta(m, t) + eta(m, t - e)) / (e * e)
    };
    let points = 4000;
    let mut q = DMatrix::<f64>::zeros(modes, modes);
    for p in 0..points {
        let t = (p as f64 + 0.5) * t_end / points as f64;
        let (x, u) = (sol.q_at(t)[0], sol.u_at(t)[0]);
        let a: Vec<f64> = (0..modes)
            .map(|m| eta_dd(m, t) + x.cos() * eta(m, t))
            .collect();
        let b: Vec<f64> = (0..modes).map(|m| eta(m, t)).collect();
        for i in 0..modes {
            for j in 0..modes {
                q[(i, j)] += (a[i] * a[j] - u * x.sin() * b[i] * b[j]) * t_end / points as f64;
            }
        }
    }
    let e = SymmetricEigen::new(q).eigenvalues;
    e.iter().filter(|&&x| x < 0.0).count()
}

#[test]
fn pendulum_extremals_are_classified_as_the_second_variation_says() {
    let model = Pendulum;
    let n = 200;
    let problem = Problem::new(&model, 6.0, n)
        .scheme(Scheme::Gauss2)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([PI], [0.0]));
    let (mut minima, mut saddles) = (0, 0);
    for sol in &pendulum_extremals(&problem) {
        let negatives = second_variation_negatives(sol, 16);
        match sol.certificate().extremal {
            Extremal::Minimum => {
                minima += 1;
                assert_eq!(negatives, 0, "J = {}: a minimum", sol.cost());
            }
            Extremal::Saddle { descent_directions } => {
                saddles += 1;
                assert_eq!(negatives, descent_directions, "J = {}", sol.cost());
            }
            other => panic!("J = {}: {other:?}", sol.cost()),
        }
    }
    assert!(
        minima >= 2 && saddles >= 1,
        "{minima} minima, {saddles} saddles"
    );
}
