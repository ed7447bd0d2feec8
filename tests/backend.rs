//! Checks that run in either configuration: with `std` (default), where model functions are
//! compiled against num-dual's `DualNum`, and without (`--no-default-features --features
//! alloc`, the `no_std` configuration), where they are compiled against the crate's
//! `Elementary`: the generated code must give the same numbers.

mod support;

use ocp::models::{CoupledPendulums, OrbitPolar};
use ocp::prelude::*;
use ocp::{Discretisation, Scheme};
use ocp::{Final, Problem, SingleShooting};
use support::{Rng, block_error, fd_jacobian};

#[test]
fn generated_del_equals_the_hand_written_baseline() {
    let model = OrbitPolar { mu: 1.0 };
    let mut rng = Rng::new(21);
    for _ in 0..50 {
        let h = rng.uniform(0.01, 0.2);
        let y0 = State::new(
            Vector::from([rng.uniform(0.7, 2.5), rng.uniform(-3.0, 3.0)]),
            rng.vector(-1.0, 1.0),
        );
        let y1 = y0 + h * rng.state(-1.0, 1.0);
        let y2 = y1 + h * rng.state(-1.0, 1.0);
        let flat = |s: &State<2>| [s.q[0], s.q[1], s.lam[0], s.lam[1]];
        let (res, blocks) =
            support::polar_handwritten::del(1.0, h, &flat(&y0), &flat(&y1), &flat(&y2));
        let (gres, gblocks) = Discretisation::new(&model, Scheme::Midpoint, h)
            .del_jacobian(&y0, &y1, &y2)
            .unwrap();
        let g = flat(&gres);
        for i in 0..4 {
            assert!((g[i] - res[i]).abs() <= 1e-12 * (1.0 + res[i].abs()));
            for k in 0..3 {
                for j in 0..4 {
                    let (a, b) = (gblocks[k].get(i, j), blocks[k][i][j]);
                    assert!(
                        (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                        "block {k} ({i},{j}): {a} vs {b}"
                    );
                }
            }
        }
    }
}

#[test]
fn jacobians_of_a_model_with_metric_and_velocity_dependent_drift() {
    let model = CoupledPendulums { k: 0.7, c: 0.3 };
    let mut rng = Rng::new(22);
    for scheme in Scheme::ALL {
        for _ in 0..10 {
            let h = 0.1;
            let y0 = rng.state::<3>(-1.0, 1.0);
            let y1 = y0 + h * rng.state(-1.0, 1.0);
            let y2 = y1 + h * rng.state(-1.0, 1.0);
            let (_, blocks) = Discretisation::new(&model, scheme, h)
                .del_jacobian(&y0, &y1, &y2)
                .unwrap();
            let fd = fd_jacobian(&y1, 1e-6, |y| {
                Discretisation::new(&model, scheme, h)
                    .del_residual(&y0, y, &y2)
                    .unwrap()
            });
            assert!(block_error(&blocks[1], &fd) < 1e-7);
        }
    }
}

#[test]
fn single_shooting_solves_the_polar_transfer() {
    let model = OrbitPolar { mu: 1.0 };
    let rt: f64 = 2.0;
    let horizon = core::f64::consts::PI * ((1.0 + rt) / 2.0).powf(1.5);
    let problem = Problem::new(&model, horizon, 200)
        .initial([1.0, 0.0], [0.0, 1.0])
        .final_conditions(Final::fixed([rt, 0.0], [0.0, rt.powf(-1.5)]).free_q(1));
    let mut ws = SingleShooting::new(&problem);
    let report = problem.solver().solve_in(&mut ws).unwrap();
    assert!(report.residual <= 1e-12);
    // The same discrete problem by the full discretisation (needs `alloc`).
    let full = problem.solve().unwrap();
    assert!((full.lam(0) - ws.lam0).amax() < 1e-9);
    assert!((full.momenta[0].q - ws.pq0).amax() < 1e-9);
}

/// Every elementary function of `Scalar` beyond the arithmetic, in one model (its drift),
/// so that a model using them compiles with either backend and gives the same numbers:
/// `f_0 = Σ_k g_k(a_k + b_k q_0)` over the functions `g_k`, and
/// `f_1 = 2 sin q_1 + v_1 cos q_1 + (v_1 q_1 + v_1) + signum(q_1) v_1 + (q_1 ⊖ v_1)`
/// (`sin_cos`, `mul_add`, `signum`, `abs_sub`), evaluated where q_1 > 1 > 0 > v_1.
struct Elementary;

#[ocp::ocp_system]
impl Elementary {
    fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        let x = q[0];
        let two = x + 2.0;
        assert!(two.is_positive() && !two.is_negative() && !two.is_zero() && !two.is_one());
        let terms = [
            (x + 0.1).exp2(),
            x.exp_m1(),
            two.log(3.0),
            two.log2(),
            two.log10(),
            (x + 0.5).ln_1p(),
            x.asinh(),
            two.acosh(),
            (x * 0.5).atanh(),
            (x + 1.0).sph_j0(),
            (x + 1.0).sph_j1(),
            (x + 1.0).sph_j2(),
            two.inv(),
        ];
        let f0 = terms.into_iter().sum::<S>() + [x, two].into_iter().product::<S>();
        let (s, c) = q[1].sin_cos();
        let f1 = s * 2.0
            + c * v[1]
            + v[1].mul_add(q[1], v[1])
            + q[1].signum() * v[1]
            + q[1].abs_sub(&v[1]);
        [f0, f1]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 2]) -> [[S; 1]; 2] {
        [[S::zero()], [S::one()]]
    }
}

/// `(g(x), g'(x), g''(x))` for the terms of `f_0`, with std's `f64` functions, by the
/// chain rule through `x = a + b q_0`.
fn elementary_terms(q: f64) -> [(f64, f64, f64); 14] {
    let ln2 = std::f64::consts::LN_2;
    let ln3 = 3f64.ln();
    let ln10 = std::f64::consts::LN_10;
    let t = q + 2.0;
    let y = q + 1.0;
    let (s, c) = y.sin_cos();
    let j0 = s / y;
    let j1 = (s - y * c) / (y * y);
    let j2 = ((3.0 - y * y) * s - 3.0 * y * c) / (y * y * y);
    let d_j0 = -j1;
    let d_j1 = j0 - 2.0 * j1 / y;
    let d_j2 = j1 - 3.0 * j2 / y;
    let h = 0.5 * q;
    [
        {
            let e = (q + 0.1).exp2();
            (e, e * ln2, e * ln2 * ln2)
        },
        (q.exp_m1(), q.exp(), q.exp()),
        (t.log(3.0), 1.0 / (t * ln3), -1.0 / (t * t * ln3)),
        (t.log2(), 1.0 / (t * ln2), -1.0 / (t * t * ln2)),
        (t.log10(), 1.0 / (t * ln10), -1.0 / (t * t * ln10)),
        {
            let u = 1.5 + q;
            ((q + 0.5).ln_1p(), 1.0 / u, -1.0 / (u * u))
        },
        {
            let r = 1.0 + q * q;
            (q.asinh(), 1.0 / r.sqrt(), -q / (r * r.sqrt()))
        },
        {
            let r = t * t - 1.0;
            (t.acosh(), 1.0 / r.sqrt(), -t / (r * r.sqrt()))
        },
        {
            let r = 1.0 - h * h;
            (h.atanh(), 0.5 / r, 0.25 * 2.0 * h / (r * r))
        },
        (j0, d_j0, -d_j1),
        (j1, d_j1, d_j0 - 2.0 * (d_j1 * y - j1) / (y * y)),
        (j2, d_j2, d_j1 - 3.0 * (d_j2 * y - j2) / (y * y)),
        (1.0 / t, -1.0 / (t * t), 2.0 / (t * t * t)),
        // x (x + 2)
        (q * t, 2.0 * q + 2.0, 2.0),
    ]
}

#[test]
fn every_elementary_function_has_the_same_value_and_derivatives_on_either_backend() {
    let mut rng = Rng::new(23);
    for _ in 0..50 {
        let q = Vector::from([rng.uniform(-0.5, 0.5), rng.uniform(1.0, 2.0)]);
        let v = Vector::from([rng.uniform(-1.0, 1.0), rng.uniform(-1.0, -0.1)]);
        let lam = rng.vector::<2>(-1.0, 1.0);
        let jet = Elementary.drift_jet(&q, &v, &lam);
        let terms = elementary_terms(q[0]);
        let (f0, d0, dd0) = terms.iter().fold((0.0, 0.0, 0.0), |(a, b, c), (x, y, z)| {
            (a + x, b + y, c + z)
        });
        let (q1, v1) = (q[1], v[1]);
        let (s, c) = (q1.sin(), q1.cos());
        let f1 = 2.0 * s + v1 * c + v1 * q1 + v1 + v1 + (q1 - v1);
        let close = |a: f64, b: f64, what: &str| {
            assert!(
                (a - b).abs() <= 1e-13 * (1.0 + b.abs()),
                "{what}: {a} vs {b}"
            );
        };
        close(jet.f[0], f0, "f0");
        close(jet.f[1], f1, "f1");
        close(jet.jq[(0, 0)], d0, "∂f0/∂q0");
        close(jet.jq[(1, 1)], 2.0 * c - v1 * s + v1 + 1.0, "∂f1/∂q1");
        close(jet.jv[(1, 1)], c + q1 + 1.0 + 1.0 - 1.0, "∂f1/∂v1");
        assert_eq!(
            (jet.jq[(0, 1)], jet.jq[(1, 0)], jet.jv[(0, 0)]),
            (0.0, 0.0, 0.0)
        );
        // ∇²(λ·f): λ_0 f0'' in q0, λ_1 (−2 sin q1 − v1 cos q1) in q1, λ_1 (1 − sin q1) across.
        close(jet.hqq[(0, 0)], lam[0] * dd0, "s_q0q0");
        close(jet.hqq[(1, 1)], lam[1] * (-2.0 * s - v1 * c), "s_q1q1");
        close(jet.hqv[(1, 1)], lam[1] * (1.0 - s), "s_q1v1");
        close(jet.hvv[(1, 1)], 0.0, "s_v1v1");
        // The plain-f64 evaluation agrees with the jet's values.
        let f = System::drift(&Elementary, &q, &v);
        close(f[0], f0, "f64 f0");
        close(f[1], f1, "f64 f1");
    }
}

/// `%` on scalars, in either configuration.
struct Remainders;

#[ocp::ocp_system]
impl Remainders {
    fn drift<S: Scalar>(&self, q: [S; 1], v: [S; 1]) -> [S; 1] {
        [(q[0] * 3.0) % 2.0 + v[0] % q[0]]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
}

/// `x mod y` is differentiated as `x − t y` with the integer `t` that `%` used held constant:
/// at q = 0.4, q̇ = 0.9, `(3q) mod 2 = 3q` and `q̇ mod q = q̇ − 2q`.
#[test]
fn remainders_are_differentiated_as_x_minus_t_y() {
    let (q, v, lam) = (
        Vector::from([0.4]),
        Vector::from([0.9]),
        Vector::from([1.0]),
    );
    let jet = Remainders.drift_jet(&q, &v, &lam);
    assert!((jet.f[0] - (1.2 + 0.1)).abs() < 1e-15, "{}", jet.f[0]);
    assert!((jet.jq[(0, 0)] - 1.0).abs() < 1e-15 && (jet.jv[(0, 0)] - 1.0).abs() < 1e-15);
    assert_eq!(jet.hqq[(0, 0)] + jet.hqv[(0, 0)] + jet.hvv[(0, 0)], 0.0);
}
