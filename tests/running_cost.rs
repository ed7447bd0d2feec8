//! A running cost of the state, `J = φ + ∫ [ℓ(t, q, q̇) + ½ uᵀgu] dt` (MATH.md §12): against the
//! closed-form solution of linear–quadratic problems (the Hamiltonian matrix exponential),
//! the orders of every scheme, the three drivers, the continuous Euler–Lagrange equations,
//! and discrete Noether with an invariant ℓ.

use ocp::nalgebra::{SMatrix, SVector};
use ocp::prelude::*;

/// `q̈ = u` with `ℓ = ½ w_q q² + ½ w_v q̇²` (a regulator; `J = ∫ ℓ + ½u²`).
pub struct Regulator {
    pub wq: f64,
    pub wv: f64,
}

#[ocp_system]
impl Regulator {
    fn drift<S: Scalar>(&self, _q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [S::zero()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
    fn running_cost<S: Scalar>(&self, q: [S; 1], v: [S; 1]) -> S {
        0.5 * self.wq * q[0] * q[0] + 0.5 * self.wv * v[0] * v[0]
    }
}

/// The polar transfer (MATH.md §7) with a cost on the radial motion, `ℓ = ½ w ((r − r_ref)² +
/// ṙ²)`: invariant under the rotation, so the discrete Noether momentum stays exact.
pub struct PolarWithRadialCost {
    pub w: f64,
    pub r_ref: f64,
}

#[ocp_system]
impl PolarWithRadialCost {
    fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        let [r, _phi] = q;
        let [rd, phid] = v;
        [r * phid * phid - 1.0 / (r * r), -2.0 * rd * phid / r]
    }
    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        [[S::zero()], [q[0].recip()]]
    }
    fn running_cost<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> S {
        let e = q[0] - self.r_ref;
        0.5 * self.w * (e * e + v[0] * v[0])
    }
    #[symmetry]
    fn rotation<S: Scalar>(&self, _q: [S; 2]) -> [S; 2] {
        [S::zero(), S::one()]
    }
}

/// The regulator's problem: from `(1, 0)` over `T = 2`, final state free or fixed to `(0.2, 0)`.
fn regulator_problem(
    model: &Regulator,
    steps: usize,
    scheme: Scheme,
    fixed: bool,
) -> Problem<'_, Regulator, 1, 1> {
    let fin = if fixed {
        Final::fixed([0.2], [0.0])
    } else {
        Final::free()
    };
    Problem::new(model, 2.0, steps)
        .scheme(scheme)
        .initial([1.0], [0.0])
        .final_conditions(fin)
}

/// The exact cost of the regulator, from the linear Hamiltonian system of PMP
/// `ẋ = Ax − BBᵀp`, `ṗ = −Qx − Aᵀp` (`x = (q, q̇)`, `u = −Bᵀp`): `[x(T); p(T)] = e^{HT}[x0; p0]`,
/// `p0` from the final condition, and `J = ½ (x0·p0 − x(T)·p(T))` (since
/// `d/dt (x·p) = −(xᵀQx + uᵀu)`).
fn regulator_exact(model: &Regulator, fixed: bool) -> f64 {
    let (t, x0, xt) = (
        2.0,
        SVector::<f64, 2>::new(1.0, 0.0),
        SVector::<f64, 2>::new(0.2, 0.0),
    );
    #[rustfmt::skip]
    let h = SMatrix::<f64, 4, 4>::from_row_slice(&[
        0.0, 1.0, 0.0, 0.0,
        0.0, 0.0, 0.0, -1.0,
        -model.wq, 0.0, 0.0, 0.0,
        0.0, -model.wv, -1.0, 0.0,
    ]);
    let phi = (h * t).exp();
    let block = |r: usize, c: usize| phi.fixed_view::<2, 2>(r, c).into_owned();
    let p0 = if fixed {
        block(0, 2).try_inverse().unwrap() * (xt - block(0, 0) * x0)
    } else {
        -block(2, 2).try_inverse().unwrap() * block(2, 0) * x0
    };
    let xt = block(0, 0) * x0 + block(0, 2) * p0;
    let pt = block(2, 0) * x0 + block(2, 2) * p0;
    0.5 * (x0.dot(&p0) - xt.dot(&pt))
}

/// Least-squares slope of `log e` against `log N`, negated.
fn fitted_order(grids: &[usize], errors: &[f64]) -> f64 {
    let n = grids.len() as f64;
    let x: Vec<f64> = grids.iter().map(|&g| (g as f64).ln()).collect();
    let y: Vec<f64> = errors.iter().map(|e| e.ln()).collect();
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    -sxy / sxx
}

/// Grids in the asymptotic range of each order, above the round-off floor of J.
fn grids(order: u32) -> [usize; 4] {
    match order {
        2 => [100, 200, 400, 800],
        4 => [10, 20, 40, 80],
        6 => [6, 8, 12, 16],
        _ => [4, 5, 6, 8],
    }
}

#[test]
fn the_regulator_converges_to_the_riccati_cost_at_every_scheme_order() {
    let model = Regulator { wq: 4.0, wv: 1.0 };
    for fixed in [false, true] {
        let exact = regulator_exact(&model, fixed);
        for scheme in Scheme::ALL {
            let order = scheme.order();
            let ns = grids(order);
            let costs: Vec<f64> = ns
                .iter()
                .map(|&n| {
                    regulator_problem(&model, n, scheme, fixed)
                        .solve()
                        .unwrap()
                        .cost()
                })
                .collect();
            let errors: Vec<f64> = costs.iter().map(|j| (j - exact).abs()).collect();
            let fitted = fitted_order(&ns, &errors);
            eprintln!("fixed {fixed} {scheme}: J* {exact:.15} errors {errors:?} order {fitted:.2}");
            assert!(
                (fitted - f64::from(order)).abs() < 0.3,
                "{scheme} (fixed {fixed}): order {fitted:.2}, errors {errors:?}"
            );
            // Richardson on the two finest grids (each a doubling or a known ratio).
            let (n1, n2) = (ns[2] as f64, ns[3] as f64);
            let r = (n2 / n1).powi(order as i32);
            let extrapolated = (r * costs[3] - costs[2]) / (r - 1.0);
            assert!(
                (extrapolated - exact).abs() <= 1e-10 * exact,
                "{scheme} (fixed {fixed}): Richardson {extrapolated} against {exact}"
            );
        }
    }
}

#[test]
fn the_three_drivers_solve_the_same_discrete_equations_with_a_running_cost() {
    let model = Regulator { wq: 4.0, wv: 1.0 };
    for scheme in [Scheme::Midpoint, Scheme::Gauss2, Scheme::Lobatto3] {
        let problem = regulator_problem(&model, 40, scheme, true);
        let full = problem.solve().unwrap();
        let single = problem.solver().solve_single_shooting().unwrap();
        let multiple = problem.solver().solve_multiple_shooting(5).unwrap();
        for other in [&single, &multiple] {
            assert!(
                (other.cost() - full.cost()).abs() <= 1e-11 * full.cost(),
                "{scheme}"
            );
            for (a, b) in full.states.iter().zip(&other.states) {
                assert!(
                    (a.q - b.q).amax() < 1e-10 && (a.lam - b.lam).amax() < 1e-9,
                    "{scheme}"
                );
            }
        }
    }
}

#[test]
fn the_continuous_equations_carry_the_running_cost() {
    // ℓ = ½ w_q q² + ½ w_v q̇²: q̈ = λ, λ̈ = −w_q q + w_v q̈ (from d/dt ∂L/∂q̇ = ∂L/∂q),
    // p_q = −λ̇ + w_v q̇, H̃ = −p_λ p_q + ½ λ² − ℓ(q, −p_λ).
    let model = Regulator { wq: 4.0, wv: 1.5 };
    let y = State::new(Vector::from([0.3]), Vector::from([-0.7]));
    let ydot = State::new(Vector::from([0.4]), Vector::from([0.9]));
    let ydd = model.euler_lagrange(&y, &ydot).unwrap();
    assert!((ydd.q[0] - y.lam[0]).abs() < 1e-15);
    assert!((ydd.lam[0] - (-4.0 * 0.3 + 1.5 * ydd.q[0])).abs() < 1e-14);
    let p = model.momenta(&y, &ydot);
    assert!((p.q[0] - (-0.9 + 1.5 * 0.4)).abs() < 1e-15 && (p.lam[0] + 0.4).abs() < 1e-15);
    let back = model.velocities(&y, &p);
    assert!((back - ydot).amax() < 1e-15);
    let ell = 0.5 * 4.0 * 0.09 + 0.5 * 1.5 * 0.16;
    let lagrangian = -0.9 * 0.4 + ell; // −λ̇q̇ − ½λ² shown apart below
    let l = model.lagrangian(&y, &ydot).unwrap();
    assert!((l - (lagrangian - 0.5 * 0.49)).abs() < 1e-15);
    let h = model.hamiltonian(&y, &p).unwrap();
    assert!((h - (p.dot(&ydot) - l)).abs() < 1e-14, "H̃ = p·ẏ − L");
}

#[test]
fn discrete_noether_stays_exact_with_an_invariant_running_cost() {
    let model = PolarWithRadialCost {
        w: 0.05,
        r_ref: 1.5,
    };
    let rt: f64 = 2.0;
    let horizon = std::f64::consts::PI * 1.5_f64.powf(1.5);
    for scheme in [Scheme::Midpoint, Scheme::Gauss2, Scheme::Lobatto4] {
        let sol = Problem::new(&model, horizon, 60)
            .scheme(scheme)
            .initial([1.0, 0.0], [0.0, 1.0])
            .final_conditions(Final::fixed([rt, 0.0], [0.0, rt.powf(-1.5)]).free_q(1))
            .solve()
            .unwrap();
        let drift = sol.noether_drift(0).unwrap();
        assert!(drift <= 1e-12, "{scheme}: Noether drift {drift:e}");
        // φ(T) free: transversality gives I = 0.
        assert!(sol.momentum_maps[0][0].abs() <= 1e-11, "{scheme}");
        // The state cost is part of J: J exceeds the transfer's control cost alone.
        assert!(
            sol.running_cost > 0.037_853 && sol.certificate().is_minimum(),
            "{scheme}"
        );
    }
}

/// `q̈ = u` tracking `r(t) = sin 2t` with `ℓ = ½·10·(q − r)²`, from rest over T = 3.
pub struct Tracking {
    pub weight: f64,
}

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
        0.5 * self.weight * e * e
    }
}

/// The exact tracking costs (`scripts/reference/tracking.py`: the matrix exponential of the
/// linear Hamiltonian system augmented with the reference's exosystem, at 40 digits), with
/// the final state free and fixed to `(0.5, 0)`.
const TRACKING_J_FREE: f64 = 4.136_010_025_782_974;
const TRACKING_J_FIXED: f64 = 10.556_468_044_904_06;

#[test]
fn time_dependent_tracking_converges_to_the_exact_cost_at_every_scheme_order() {
    let model = Tracking { weight: 10.0 };
    for (fin, exact) in [
        (Final::free(), TRACKING_J_FREE),
        (Final::fixed([0.5], [0.0]), TRACKING_J_FIXED),
    ] {
        for scheme in Scheme::ALL {
            let order = scheme.order();
            let ns = match order {
                2 => [200, 400, 800, 1600],
                4 => [20, 40, 80, 160],
                6 => [10, 14, 20, 28],
                _ => [8, 10, 12, 16],
            };
            let costs: Vec<f64> = ns
                .iter()
                .map(|&n| {
                    let problem = Problem::new(&model, 3.0, n)
                        .scheme(scheme)
                        .initial([0.0], [0.0])
                        .final_conditions(fin);
                    problem.solve().unwrap().cost()
                })
                .collect();
            let errors: Vec<f64> = costs.iter().map(|j| (j - exact).abs()).collect();
            let fitted = fitted_order(&ns, &errors);
            eprintln!("tracking {scheme}: errors {errors:?} order {fitted:.2}");
            assert!(
                (fitted - f64::from(order)).abs() < 0.35,
                "{scheme}: order {fitted:.2}"
            );
            let r = (ns[3] as f64 / ns[2] as f64).powi(order as i32);
            let extrapolated = (r * costs[3] - costs[2]) / (r - 1.0);
            assert!(
                (extrapolated - exact).abs() <= 1e-10 * exact,
                "{scheme}: Richardson {extrapolated} against {exact}"
            );
        }
    }
}

#[test]
fn the_error_estimate_brackets_the_true_error_of_the_regulator() {
    // Richardson's estimate from N/2 and N/4 (`Solver::error_estimate`) against the closed
    // form: within a factor 10 wherever the true error lies in 1e-3 … 1e-12.
    let model = Regulator { wq: 4.0, wv: 1.0 };
    let mut checked = 0;
    for fixed in [false, true] {
        let exact = regulator_exact(&model, fixed);
        for scheme in Scheme::ALL {
            for n in [16, 32, 64, 128, 256] {
                let sol = regulator_problem(&model, n, scheme, fixed)
                    .solver()
                    .error_estimate(true)
                    .solve()
                    .unwrap();
                let truth = (sol.cost() - exact).abs();
                if !(1e-12..=1e-3).contains(&truth) {
                    continue;
                }
                let estimate = sol.error.unwrap().cost;
                let ratio = estimate / truth;
                eprintln!(
                    "fixed {fixed} {scheme} N = {n}: estimate {estimate:.2e}, true {truth:.2e} (×{ratio:.2})"
                );
                assert!(ratio > 0.1 && ratio < 10.0, "{scheme} N = {n}: ×{ratio}");
                checked += 1;
            }
        }
    }
    assert!(checked >= 20, "{checked} cases in range");
}
