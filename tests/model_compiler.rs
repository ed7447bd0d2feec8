//! The objects `#[ocp_system]` generates, checked against independent formulas: the explicit
//! equations of MATH.md §7, hand-written analytic derivatives, finite differences, and the
//! identities between the Lagrangian and Hamiltonian pictures.

mod support;

use ocp::models::{CoupledPendulums, DoubleIntegrator, Kepler3, OrbitCartesian, OrbitPolar};
use ocp::{Discretisation, Scheme};
use ocp::{ModelError, State, System, Vector};
use support::{Rng, block_error, fd_jacobian, rel, state_error};

const POLAR: OrbitPolar = OrbitPolar { mu: 1.0 };

/// A random polar state `(y, ẏ)` away from the singularity at r = 0.
fn polar_point(rng: &mut Rng) -> (State<2>, State<2>) {
    let y = State::new(
        Vector::from([rng.uniform(0.7, 2.5), rng.uniform(-3.0, 3.0)]),
        rng.vector(-1.0, 1.0),
    );
    (y, rng.state(-1.0, 1.0))
}

#[test]
fn polar_euler_lagrange_matches_the_explicit_equations() {
    let mut rng = Rng::new(1);
    let mu = POLAR.mu;
    for _ in 0..200 {
        let (y, yd) = polar_point(&mut rng);
        let [r, _] = [y.q[0], y.q[1]];
        let [lr, lp] = [y.lam[0], y.lam[1]];
        let [rd, pd] = [yd.q[0], yd.q[1]];
        let [lrd, lpd] = [yd.lam[0], yd.lam[1]];
        let u = lp / r;
        let rdd = r * pd * pd - mu / (r * r);
        let pdd = -2.0 * rd * pd / r + lp / (r * r);
        let lrdd = lr * (pd * pd + 2.0 * mu / r.powi(3))
            + lp * (2.0 * pdd / r - u / (r * r))
            + 2.0 * lpd * pd / r;
        let lpdd = 2.0
            * (-lr * (r * pdd + rd * pd) + lp * (rdd / r - rd * rd / (r * r)) - r * pd * lrd
                + lpd * rd / r);
        let ydd = POLAR.euler_lagrange(&y, &yd).unwrap();
        let want = State::new(Vector::from([rdd, pdd]), Vector::from([lrdd, lpdd]));
        assert!(state_error(&ydd, &want) < 1e-12, "{ydd:?} vs {want:?}");
    }
}

#[test]
fn polar_lagrangian_and_momentum_map_match_the_paper() {
    let mut rng = Rng::new(2);
    for _ in 0..200 {
        let (y, yd) = polar_point(&mut rng);
        let (r, lr, lp) = (y.q[0], y.lam[0], y.lam[1]);
        let (rd, pd, lrd, lpd) = (yd.q[0], yd.q[1], yd.lam[0], yd.lam[1]);
        let l = -lrd * rd - lpd * pd - lr * (r * pd * pd - 1.0 / (r * r)) + 2.0 * lp * rd * pd / r
            - 0.5 * lp * lp / (r * r);
        assert!(rel(POLAR.lagrangian(&y, &yd).unwrap(), l) < 1e-13);
        let i = -lpd - 2.0 * r * lr * pd + 2.0 * lp * rd / r;
        assert!(rel(POLAR.momentum_map_at(0, &y, &yd).unwrap(), i) < 1e-13);
        assert!(POLAR.momentum_map_at(1, &y, &yd).is_none());
    }
    assert_eq!(OrbitPolar::SYMMETRIES, &["rotation"]);
    assert_eq!(OrbitPolar::NAME, "OrbitPolar");
}

/// The polar state `(y, ẏ)` in Cartesian coordinates: `q = χ(r, φ)`, `q̇ = Dχ q̇_p`, and the
/// velocity costate as a covector, `λ_c = Dχ⁻ᵀ λ_p` (so that `λ·q̈` is coordinate-free),
/// with `λ̇_c = d/dt(Dχ⁻ᵀ) λ_p + Dχ⁻ᵀ λ̇_p`.
fn polar_to_cartesian(y: &State<2>, yd: &State<2>) -> (State<2>, State<2>) {
    let (r, p) = (y.q[0], y.q[1]);
    let (rd, pd) = (yd.q[0], yd.q[1]);
    let (c, s) = (p.cos(), p.sin());
    let q = Vector::from([r * c, r * s]);
    let v = Vector::from([rd * c - r * s * pd, rd * s + r * c * pd]);
    let a = ocp::Matrix::<2>::new(c, -s / r, s, c / r); // Dχ⁻ᵀ
    let a_r = ocp::Matrix::<2>::new(0.0, s / (r * r), 0.0, -c / (r * r));
    let a_p = ocp::Matrix::<2>::new(-s, -c / r, c, -s / r);
    let lam = a * y.lam;
    let lamd = (a_r * rd + a_p * pd) * y.lam + a * yd.lam;
    (State::new(q, lam), State::new(v, lamd))
}

#[test]
fn cartesian_model_agrees_with_the_polar_one() {
    let cart = OrbitCartesian {
        mu: 1.0,
        r_target: 2.0,
    };
    let mut rng = Rng::new(3);
    for _ in 0..200 {
        let (yp, ydp) = polar_point(&mut rng);
        let (y, yd) = polar_to_cartesian(&yp, &ydp);
        let (x, yy, lx, ly) = (y.q[0], y.q[1], y.lam[0], y.lam[1]);
        let r2 = x * x + yy * yy;
        // The Cartesian Lagrangian with the ½ of MATH.md §6.1.
        let l = -yd.lam.dot(&yd.q) + (x * lx + yy * ly) / (r2 * r2.sqrt())
            - 0.5 * (x * ly - yy * lx).powi(2) / r2;
        assert!(rel(cart.lagrangian(&y, &yd).unwrap(), l) < 1e-12);
        // Same control and same Lagrangian value as in polar coordinates.
        let u_c = cart.control(&y.q, &y.lam).unwrap()[0];
        let u_p = POLAR.control(&yp.q, &yp.lam).unwrap()[0];
        assert!(rel(u_c, u_p) < 1e-12);
        assert!(
            rel(
                cart.lagrangian(&y, &yd).unwrap(),
                POLAR.lagrangian(&yp, &ydp).unwrap()
            ) < 1e-11
        );
        // I = p·ξ_Y = ẋλ_y − ẏλ_x − xλ̇_y + yλ̇_x, equal to the polar momentum map.
        let i = yd.q[0] * ly - yd.q[1] * lx - x * yd.lam[1] + yy * yd.lam[0];
        let i_c = cart.momentum_map_at(0, &y, &yd).unwrap();
        assert!(rel(i_c, i) < 1e-12);
        assert!(rel(i_c, POLAR.momentum_map_at(0, &yp, &ydp).unwrap()) < 1e-11);
    }
}

#[test]
fn kepler3_lagrangian_and_rotation_momenta() {
    let model = Kepler3 {
        weight: 0.0,
        q_target: [0.0; 3],
        v_target: [0.0; 3],
    };
    let mut rng = Rng::new(4);
    for _ in 0..100 {
        let y = State::<3>::new(rng.vector(0.5, 1.5), rng.vector(-1.0, 1.0));
        let yd = rng.state::<3>(-1.0, 1.0);
        let q = y.q;
        let l = -yd.lam.dot(&yd.q) + y.lam.dot(&q) / q.norm().powi(3) - 0.5 * y.lam.norm_squared();
        assert!(rel(model.lagrangian(&y, &yd).unwrap(), l) < 1e-13);
        // I_n = n · (q × p_q + λ × p_λ) for the rotations about e_x, e_y, e_z.
        let p = model.momenta(&y, &yd);
        let total = q.cross(&p.q) + y.lam.cross(&p.lam);
        for n in 0..3 {
            let i = model.momentum_map(n, &y, &p).unwrap();
            assert!(rel(i, total[n]) < 1e-13, "{i} vs {}", total[n]);
        }
    }
    assert_eq!(
        Kepler3::SYMMETRIES,
        &["rotation_x", "rotation_y", "rotation_z"]
    );
}

#[test]
fn generated_del_equals_the_hand_written_polar_baseline() {
    let mut rng = Rng::new(5);
    for _ in 0..100 {
        let h = rng.uniform(0.01, 0.2);
        let y0 = polar_point(&mut rng).0;
        let y1 = y0 + h * rng.state(-1.0, 1.0);
        let y2 = y1 + h * rng.state(-1.0, 1.0);
        let flat = |s: &State<2>| [s.q[0], s.q[1], s.lam[0], s.lam[1]];
        let (res, blocks) =
            support::polar_handwritten::del(1.0, h, &flat(&y0), &flat(&y1), &flat(&y2));
        let (gres, gblocks) = Discretisation::new(&POLAR, Scheme::Midpoint, h)
            .del_jacobian(&y0, &y1, &y2)
            .unwrap();
        let scale = res.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
        let g = flat(&gres);
        for i in 0..4 {
            assert!(
                (g[i] - res[i]).abs() <= 1e-12 * scale,
                "residual {i}: {} vs {}",
                g[i],
                res[i]
            );
        }
        for (blk, gblk) in blocks.iter().zip(&gblocks) {
            let scale = blk.iter().flatten().fold(1.0_f64, |m, x| m.max(x.abs()));
            for i in 0..4 {
                for j in 0..4 {
                    assert!(
                        (gblk.get(i, j) - blk[i][j]).abs() <= 1e-12 * scale,
                        "block ({i},{j}): {} vs {}",
                        gblk.get(i, j),
                        blk[i][j]
                    );
                }
            }
        }
    }
}

/// Every Jacobian block of the DEL equations and of the discrete Legendre maps against
/// central differences of the generated residuals, both schemes.
fn check_jacobians<S: System<D, M>, const D: usize, const M: usize>(
    model: &S,
    rng: &mut Rng,
    point: impl Fn(&mut Rng) -> State<D>,
) {
    for scheme in [Scheme::Midpoint, Scheme::Trapezoidal] {
        for _ in 0..20 {
            let h = rng.uniform(0.05, 0.2);
            let y0 = point(rng);
            let y1 = y0 + h * rng.state(-1.0, 1.0);
            let y2 = y1 + h * rng.state(-1.0, 1.0);
            let (_, blocks) = Discretisation::new(model, scheme, h)
                .del_jacobian(&y0, &y1, &y2)
                .unwrap();
            let del = |a: &State<D>, b: &State<D>, c: &State<D>| {
                Discretisation::new(model, scheme, h)
                    .del_residual(a, b, c)
                    .unwrap()
            };
            let eps = 1e-6;
            let fd = [
                fd_jacobian(&y0, eps, |y| del(y, &y1, &y2)),
                fd_jacobian(&y1, eps, |y| del(&y0, y, &y2)),
                fd_jacobian(&y2, eps, |y| del(&y0, &y1, y)),
            ];
            for (k, (a, b)) in blocks.iter().zip(&fd).enumerate() {
                let e = block_error(a, b);
                assert!(
                    e < 1e-7,
                    "{} {scheme:?} DEL block {k}: error {e:e}",
                    S::NAME
                );
            }
            // Legendre maps p⁻_0 = −D1 L_d, p⁺_1 = D2 L_d and their Jacobians.
            let jet = Discretisation::new(model, scheme, h)
                .step_jet(&y0, &y1)
                .unwrap();
            let pm = |a: &State<D>, b: &State<D>| {
                Discretisation::new(model, scheme, h)
                    .legendre_minus(a, b)
                    .unwrap()
            };
            let pp = |a: &State<D>, b: &State<D>| {
                Discretisation::new(model, scheme, h)
                    .legendre_plus(a, b)
                    .unwrap()
            };
            assert!(state_error(&(-jet.d1), &pm(&y0, &y1)) < 1e-13);
            assert!(state_error(&jet.d2, &pp(&y0, &y1)) < 1e-13);
            let checks = [
                (-jet.jac[0][0], fd_jacobian(&y0, eps, |y| pm(y, &y1))),
                (-jet.jac[0][1], fd_jacobian(&y1, eps, |y| pm(&y0, y))),
                (jet.jac[1][0], fd_jacobian(&y0, eps, |y| pp(y, &y1))),
                (jet.jac[1][1], fd_jacobian(&y1, eps, |y| pp(&y0, y))),
            ];
            for (k, (a, b)) in checks.iter().enumerate() {
                let e = block_error(a, b);
                assert!(
                    e < 1e-7,
                    "{} {scheme:?} Legendre block {k}: error {e:e}",
                    S::NAME
                );
            }
            // D1/D2 are the gradient of L_d itself.
            let ld = |a: &State<D>, b: &State<D>| {
                Discretisation::new(model, scheme, h)
                    .discrete_lagrangian(a, b)
                    .unwrap()
            };
            assert!(rel(jet.value, ld(&y0, &y1)) < 1e-13);
            for i in 0..2 * D {
                let fd1 = (ld(&support::perturb(&y0, i, eps), &y1)
                    - ld(&support::perturb(&y0, i, -eps), &y1))
                    / (2.0 * eps);
                let fd2 = (ld(&y0, &support::perturb(&y1, i, eps))
                    - ld(&y0, &support::perturb(&y1, i, -eps)))
                    / (2.0 * eps);
                let g1 = if i < D {
                    jet.d1.q[i]
                } else {
                    jet.d1.lam[i - D]
                };
                let g2 = if i < D {
                    jet.d2.q[i]
                } else {
                    jet.d2.lam[i - D]
                };
                assert!(
                    rel(g1, fd1) < 1e-7 && rel(g2, fd2) < 1e-7,
                    "{} D1/D2 {i}",
                    S::NAME
                );
            }
        }
    }
}

#[test]
fn jacobians_match_finite_differences() {
    let mut rng = Rng::new(6);
    check_jacobians(&POLAR, &mut rng, |r| polar_point(r).0);
    let cart = OrbitCartesian {
        mu: 1.0,
        r_target: 2.0,
    };
    check_jacobians(&cart, &mut rng, |r| {
        let (yp, ydp) = polar_point(r);
        polar_to_cartesian(&yp, &ydp).0
    });
    let kepler = Kepler3 {
        weight: 1.0,
        q_target: [1.0, 0.0, 0.0],
        v_target: [0.0, 1.0, 0.0],
    };
    check_jacobians(&kepler, &mut rng, |r| {
        State::new(r.vector(0.6, 1.4), r.vector(-1.0, 1.0))
    });
    let pend = CoupledPendulums { k: 0.7, c: 0.3 };
    check_jacobians(&pend, &mut rng, |r| r.state(-1.0, 1.0));
}

/// The Lagrangian jet (gradient, Hessian) against finite differences of the Lagrangian value,
/// and the Euler–Lagrange right-hand side against `L_ẏẏ ÿ + L_ẏy ẏ = L_y`.
fn check_continuous<S: System<D, M>, const D: usize, const M: usize>(
    model: &S,
    rng: &mut Rng,
    point: impl Fn(&mut Rng) -> State<D>,
) {
    for _ in 0..20 {
        let y = point(rng);
        let yd = rng.state::<D>(-1.0, 1.0);
        let jet = model.lagrangian_jet(&y, &yd).unwrap();
        assert!(rel(jet.value, model.lagrangian(&y, &yd).unwrap()) < 1e-13);
        // Flat variables z = (q, λ, q̇, λ̇).
        let get = |y: &State<D>, yd: &State<D>, i: usize| match i / D {
            0 => y.q[i % D],
            1 => y.lam[i % D],
            2 => yd.q[i % D],
            _ => yd.lam[i % D],
        };
        let moved = |i: usize, delta: f64| {
            let (mut a, mut b) = (y, yd);
            match i / D {
                0 => a.q[i % D] += delta,
                1 => a.lam[i % D] += delta,
                2 => b.q[i % D] += delta,
                _ => b.lam[i % D] += delta,
            }
            (a, b)
        };
        let eps = 1e-5;
        for i in 0..4 * D {
            let (ap, bp) = moved(i, eps);
            let (am, bm) = moved(i, -eps);
            let fd = (model.lagrangian(&ap, &bp).unwrap() - model.lagrangian(&am, &bm).unwrap())
                / (2.0 * eps);
            assert!(
                rel(jet.grad[i / D][i % D], fd) < 1e-8,
                "{} grad {i}",
                S::NAME
            );
            let jp = model.lagrangian_jet(&ap, &bp).unwrap();
            let jm = model.lagrangian_jet(&am, &bm).unwrap();
            for j in 0..4 * D {
                let fd = (jp.grad[j / D][j % D] - jm.grad[j / D][j % D]) / (2.0 * eps);
                assert!(
                    rel(jet.hess[j / D][i / D][(j % D, i % D)], fd) < 1e-7,
                    "{} hess {j},{i}",
                    S::NAME
                );
            }
        }
        let _ = get;
        // Euler–Lagrange: d/dt L_ẏ = L_y, i.e. L_ẏẏ ÿ + L_ẏy ẏ + … = L_y along the flow.
        let ydd = model.euler_lagrange(&y, &yd).unwrap();
        let h = &jet.hess;
        for r in 0..2 {
            let mut lhs = Vector::<D>::zeros();
            for c in 0..2 {
                let (vel, acc) = (yd.part(c), ydd.part(c));
                lhs += h[2 + r][c] * vel + h[2 + r][2 + c] * acc;
            }
            let err = (lhs - jet.grad[r]).amax();
            assert!(
                err < 1e-11 * (1.0 + jet.grad[r].amax()),
                "{} EL row {r}: {err:e}",
                S::NAME
            );
        }
        // Hamiltonian and Legendre maps.
        let p = model.momenta(&y, &yd);
        let back = model.velocities(&y, &p);
        assert!(
            state_error(&back, &yd) < 1e-14,
            "{} Legendre round trip",
            S::NAME
        );
        let hp = model.hamiltonian(&y, &p).unwrap();
        let want = p.dot(&yd) - jet.value;
        assert!(
            (hp - want).abs() < 1e-12 * (1.0 + want.abs()),
            "{} H = p·ẏ − L",
            S::NAME
        );
    }
}

#[test]
fn continuous_objects_are_consistent() {
    let mut rng = Rng::new(7);
    check_continuous(&POLAR, &mut rng, |r| polar_point(r).0);
    let cart = OrbitCartesian {
        mu: 1.0,
        r_target: 2.0,
    };
    check_continuous(&cart, &mut rng, |r| {
        State::new(r.vector(0.6, 1.4), r.vector(-1.0, 1.0))
    });
    let kepler = Kepler3 {
        weight: 1.0,
        q_target: [1.0, 0.0, 0.0],
        v_target: [0.0, 1.0, 0.0],
    };
    check_continuous(&kepler, &mut rng, |r| {
        State::new(r.vector(0.6, 1.4), r.vector(-1.0, 1.0))
    });
    let pend = CoupledPendulums { k: 0.7, c: 0.3 };
    check_continuous(&pend, &mut rng, |r| r.state(-1.0, 1.0));
    check_continuous(
        &DoubleIntegrator::<2> {
            weight: 1.0,
            q_target: [1.0, 0.0],
            v_target: [0.0; 2],
        },
        &mut rng,
        |r| r.state(-1.0, 1.0),
    );
}

#[test]
fn coupling_and_control_law_with_a_configuration_dependent_metric() {
    let pend = CoupledPendulums { k: 0.7, c: 0.3 };
    let mut rng = Rng::new(8);
    for _ in 0..50 {
        let y = rng.state::<3>(-1.0, 1.0);
        let rho = pend.anchor(&y.q);
        let g = pend.metric(&y.q);
        let ginv = g.try_inverse().unwrap();
        let b = rho * ginv * rho.transpose();
        assert!((pend.coupling(&y.q).unwrap() - b).amax() < 1e-14);
        let u = ginv * rho.transpose() * y.lam;
        assert!((pend.control(&y.q, &y.lam).unwrap() - u).amax() < 1e-14);
        let cost = 0.5 * (u.transpose() * g * u)[0];
        assert!(rel(pend.control_cost(&y.q, &y.lam).unwrap(), cost) < 1e-13);
        assert!(
            rel(
                pend.control_cost(&y.q, &y.lam).unwrap(),
                0.5 * y.lam.dot(&(b * y.lam))
            ) < 1e-13
        );
    }
}

#[test]
fn terminal_cost_gradients_match_finite_differences() {
    let pend = CoupledPendulums { k: 0.7, c: 0.3 };
    let mut rng = Rng::new(9);
    for _ in 0..20 {
        let (q, v) = (rng.vector::<3>(-1.0, 1.0), rng.vector::<3>(-1.0, 1.0));
        let jet = pend.terminal_jet(&q, &v);
        assert!(rel(jet.value, pend.terminal_cost(&q, &v)) < 1e-15);
        let eps = 1e-5;
        for i in 0..6 {
            let mv = |d: f64| {
                let (mut a, mut b) = (q, v);
                if i < 3 {
                    a[i] += d
                } else {
                    b[i - 3] += d
                }
                (a, b)
            };
            let ((a1, b1), (a2, b2)) = (mv(eps), mv(-eps));
            let fd = (pend.terminal_cost(&a1, &b1) - pend.terminal_cost(&a2, &b2)) / (2.0 * eps);
            assert!(rel(jet.grad[i / 3][i % 3], fd) < 1e-8);
            let (j1, j2) = (pend.terminal_jet(&a1, &b1), pend.terminal_jet(&a2, &b2));
            for k in 0..6 {
                let fd = (j1.grad[k / 3][k % 3] - j2.grad[k / 3][k % 3]) / (2.0 * eps);
                assert!(rel(jet.hess[k / 3][i / 3][(k % 3, i % 3)], fd) < 1e-7);
            }
        }
    }
}

/// A metric that stops being positive definite: an error value, never a panic or a NaN.
struct Degenerate;

#[ocp::ocp_system]
impl Degenerate {
    fn drift<S: ocp::Scalar>(&self, _q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [S::zero()]
    }
    fn anchor<S: ocp::Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
    fn metric<S: ocp::Scalar>(&self, q: [S; 1]) -> [[S; 1]; 1] {
        [[1.0 - q[0] * q[0]]]
    }
}

#[test]
fn a_metric_that_is_not_positive_definite_is_an_error() {
    let q = Vector::from([0.5]);
    assert!(Degenerate.control(&q, &Vector::from([1.0])).is_ok());
    for bad in [1.0, 2.0, f64::NAN] {
        let q = Vector::from([bad]);
        let err = Degenerate.control(&q, &Vector::from([1.0])).unwrap_err();
        assert!(
            matches!(err, ModelError::MetricNotPositiveDefinite { pivot: 0, .. }),
            "{err:?}"
        );
        let y = State::new(q, Vector::from([1.0]));
        assert!(Degenerate.lagrangian_jet(&y, &State::zeros()).is_err());
    }
}

#[test]
fn a_constant_metric_gives_the_same_control_terms() {
    use ocp::models::WeightedOscillator;
    let mut rng = Rng::new(10);
    let g = ocp::Matrix::<2>::new(2.0, 0.5, 0.5, 1.0);
    let ginv = g.try_inverse().unwrap();
    for _ in 0..20 {
        let y = rng.state::<2>(-1.0, 1.0);
        let jet = WeightedOscillator.control_jet(&y.q, &y.lam).unwrap();
        assert!((jet.u - ginv * y.lam).amax() < 1e-15);
        assert!((jet.b - ginv).amax() < 1e-15);
        assert!(rel(jet.cost, 0.5 * y.lam.dot(&(ginv * y.lam))) < 1e-15);
        assert_eq!(jet.grad, Vector::<2>::zeros());
    }
    check_jacobians(&WeightedOscillator, &mut rng, |r| r.state(-1.0, 1.0));
}

/// A drift whose velocity argument is named `_v` but read: its q̇-derivatives count.
struct UnderscoreNames;

#[ocp::ocp_system]
impl UnderscoreNames {
    fn drift<S: ocp::Scalar>(&self, q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [-q[0] - 0.5 * _v[0]]
    }
    fn anchor<S: ocp::Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
    fn metric<S: ocp::Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[2.0 + _q[0] * _q[0]]]
    }
}

/// The same model with plain names.
struct PlainNames;

#[ocp::ocp_system]
impl PlainNames {
    fn drift<S: ocp::Scalar>(&self, q: [S; 1], v: [S; 1]) -> [S; 1] {
        [-q[0] - 0.5 * v[0]]
    }
    fn anchor<S: ocp::Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
    fn metric<S: ocp::Scalar>(&self, q: [S; 1]) -> [[S; 1]; 1] {
        [[2.0 + q[0] * q[0]]]
    }
}

#[test]
fn arguments_named_with_a_leading_underscore_are_read_when_used() {
    let mut rng = Rng::new(11);
    for _ in 0..20 {
        let (y, yd) = (rng.state::<1>(-1.0, 1.0), rng.state::<1>(-1.0, 1.0));
        let a = UnderscoreNames.drift_jet(&y.q, &yd.q, &y.lam);
        assert_eq!(a.jv[(0, 0)], -0.5);
        assert_eq!(a, PlainNames.drift_jet(&y.q, &yd.q, &y.lam));
        assert_eq!(
            UnderscoreNames.drift_costate_gradient(&y.q, &yd.q, &y.lam),
            PlainNames.drift_costate_gradient(&y.q, &yd.q, &y.lam)
        );
        // The metric reads `_q`: its q-derivatives reach the control terms.
        let (ca, cb) = (
            UnderscoreNames.control_jet(&y.q, &y.lam).unwrap(),
            PlainNames.control_jet(&y.q, &y.lam).unwrap(),
        );
        assert_eq!(ca, cb);
        let (la, lb) = (
            UnderscoreNames.lagrangian_jet(&y, &yd).unwrap(),
            PlainNames.lagrangian_jet(&y, &yd).unwrap(),
        );
        assert_eq!(la, lb);
        // L_λq̇ = −∂f/∂q̇ = ½, and p_q = −λ̇ − (∂f/∂q̇)ᵀλ = −λ̇ + ½ λ.
        assert_eq!(la.hess[1][2][(0, 0)], 0.5);
        let p = UnderscoreNames.momenta(&y, &yd);
        assert!((p.q[0] - (-yd.lam[0] + 0.5 * y.lam[0])).abs() < 1e-15);
    }
    check_continuous(&UnderscoreNames, &mut rng, |r| r.state(-1.0, 1.0));
}

/// A model whose functions read only some components: the drift `q_0, q_2, q̇_1`, the anchor
/// `q_2`, the metric `q_0` (through indices and destructuring). Its derivatives are taken on
/// dual numbers in those variables only.
struct SparseReads;

#[ocp::ocp_system]
impl SparseReads {
    fn drift<S: ocp::Scalar>(&self, q: [S; 3], v: [S; 3]) -> [S; 3] {
        let [a, _b, c] = q;
        let [_, w, _] = v;
        [a * c.sin() - w * w, w / (2.0 + a * a), c * w * a]
    }
    fn anchor<S: ocp::Scalar>(&self, q: [S; 3]) -> [[S; 2]; 3] {
        [
            [q[2].cos(), S::zero()],
            [S::zero(), S::one()],
            [q[2], S::one()],
        ]
    }
    fn metric<S: ocp::Scalar>(&self, [a, _, _]: [S; 3]) -> [[S; 2]; 2] {
        [[2.0 + a * a, 0.5 * a], [0.5 * a, 1.0 + a * a]]
    }
}

/// The same model with every argument read in full (`let _all = q;` defeats the analysis).
struct DenseReads;

#[ocp::ocp_system]
impl DenseReads {
    fn drift<S: ocp::Scalar>(&self, q: [S; 3], v: [S; 3]) -> [S; 3] {
        let _all = (q, v);
        let [a, _b, c] = q;
        let [_, w, _] = v;
        [a * c.sin() - w * w, w / (2.0 + a * a), c * w * a]
    }
    fn anchor<S: ocp::Scalar>(&self, q: [S; 3]) -> [[S; 2]; 3] {
        let _all = q;
        [
            [q[2].cos(), S::zero()],
            [S::zero(), S::one()],
            [q[2], S::one()],
        ]
    }
    fn metric<S: ocp::Scalar>(&self, q: [S; 3]) -> [[S; 2]; 2] {
        let _all = q;
        let [a, _, _] = q;
        [[2.0 + a * a, 0.5 * a], [0.5 * a, 1.0 + a * a]]
    }
}

#[test]
fn components_a_function_does_not_read_change_no_derivative() {
    let mut rng = Rng::new(17);
    for _ in 0..20 {
        let (y, yd) = (rng.state::<3>(-1.0, 1.0), rng.state::<3>(-1.0, 1.0));
        let jet = SparseReads.drift_jet(&y.q, &yd.q, &y.lam);
        assert_eq!(jet, DenseReads.drift_jet(&y.q, &yd.q, &y.lam));
        assert_eq!(
            SparseReads.drift_costate_gradient(&y.q, &yd.q, &y.lam),
            DenseReads.drift_costate_gradient(&y.q, &yd.q, &y.lam)
        );
        assert_eq!(
            SparseReads.control_jet(&y.q, &y.lam).unwrap(),
            DenseReads.control_jet(&y.q, &y.lam).unwrap()
        );
        assert_eq!(
            SparseReads.lagrangian_jet(&y, &yd).unwrap(),
            DenseReads.lagrangian_jet(&y, &yd).unwrap()
        );
        // The unread components have no derivatives; the read ones do.
        assert_eq!(jet.jq.column(1).amax(), 0.0);
        assert!(jet.jq.column(0).amax() > 0.0 && jet.jq.column(2).amax() > 0.0);
        assert_eq!(jet.jv.column(0).amax() + jet.jv.column(2).amax(), 0.0);
    }
    check_continuous(&SparseReads, &mut rng, |r| r.state(-1.0, 1.0));
}

/// num-dual's second-order duals in `N` variables, `x` seeded from variable `offset`.
fn num_dual_seeded<const D: usize, const N: usize>(
    x: &Vector<D>,
    offset: usize,
) -> [num_dual::Dual2SVec64<N>; D] {
    core::array::from_fn(|i| num_dual::Dual2SVec64::from_re(x[i]).derivative(offset + i))
}

/// Gradient and Hessian of a num-dual second-order dual.
fn num_dual_parts<const N: usize>(
    x: &num_dual::Dual2SVec64<N>,
) -> (
    ocp::nalgebra::SVector<f64, N>,
    ocp::nalgebra::SMatrix<f64, N, N>,
) {
    let g =
        x.v1.0
            .map_or_else(ocp::nalgebra::SVector::zeros, |m| m.transpose());
    (g, x.v2.0.unwrap_or_else(ocp::nalgebra::SMatrix::zeros))
}

/// The generated code evaluates model functions on the crate's own dual numbers, seeded only
/// where a function reads; num-dual evaluates the same functions here with every variable
/// seeded, and the control terms are formed from its results by hand.
#[test]
fn generated_jets_equal_num_dual_on_the_same_model_functions() {
    let mut rng = Rng::new(18);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-13 * (1.0 + b.abs());
    for _ in 0..20 {
        let (y, yd) = (rng.state::<3>(-1.0, 1.0), rng.state::<3>(-1.0, 1.0));
        let jet = SparseReads.drift_jet(&y.q, &yd.q, &y.lam);
        // The value parts are the f64 evaluation to the bit.
        let plain = SparseReads.drift::<f64>(y.q.into(), yd.q.into());
        assert_eq!(jet.f, Vector::from(plain));
        let f = SparseReads.drift(num_dual_seeded::<3, 6>(&y.q, 0), num_dual_seeded(&yd.q, 3));
        let mut s_hess = ocp::nalgebra::SMatrix::<f64, 6, 6>::zeros();
        for i in 0..3 {
            let (g, h) = num_dual_parts(&f[i]);
            assert!(close(jet.f[i], f[i].re));
            for j in 0..3 {
                assert!(close(jet.jq[(i, j)], g[j]) && close(jet.jv[(i, j)], g[3 + j]));
            }
            s_hess += h * y.lam[i];
        }
        for i in 0..3 {
            for j in 0..3 {
                assert!(close(jet.hqq[(i, j)], s_hess[(i, j)]));
                assert!(close(jet.hqv[(i, j)], s_hess[(i, 3 + j)]));
                assert!(close(jet.hvv[(i, j)], s_hess[(3 + i, 3 + j)]));
            }
        }
        // c = ½ wᵀ g⁻¹ w with w = ρᵀλ, the 2 × 2 metric inverted by its adjugate.
        let q = num_dual_seeded::<3, 3>(&y.q, 0);
        let (rho, g) = (SparseReads.anchor(q), SparseReads.metric(q));
        let w: [_; 2] = core::array::from_fn(|a| {
            (0..3).fold(num_dual::Dual2SVec64::from(0.0), |acc, i| {
                acc + rho[i][a] * y.lam[i]
            })
        });
        let det = g[0][0] * g[1][1] - g[0][1] * g[1][0];
        let z = [
            (g[1][1] * w[0] - g[0][1] * w[1]) / det,
            (g[0][0] * w[1] - g[1][0] * w[0]) / det,
        ];
        let cost = (w[0] * z[0] + w[1] * z[1]) * 0.5;
        let control = SparseReads.control_jet(&y.q, &y.lam).unwrap();
        let (cg, ch) = num_dual_parts(&cost);
        assert!(close(control.cost, cost.re));
        for i in 0..3 {
            assert!(close(control.grad[i], cg[i]));
            let b_lam = rho[i][0] * z[0] + rho[i][1] * z[1];
            assert!(close(control.b_lam[i], b_lam.re));
            let (bg, _) = num_dual_parts(&b_lam);
            for j in 0..3 {
                assert!(close(control.hess[(i, j)], ch[(i, j)]));
                assert!(close(control.d_b_lam[(i, j)], bg[j]));
            }
        }
        assert!(close(control.u[0], z[0].re) && close(control.u[1], z[1].re));
    }
}

/// A free function generic over the scalar, which the macro cannot see into.
fn square<S: ocp::Scalar>(x: S) -> S {
    x * x
}

/// Operands whose kind the macro cannot tell (a free function's result, `S::…` calls with
/// arguments, closures, folds) beside a scalar: they compile, as `S` itself or as plain
/// numbers, and give the same derivatives as the plainly written twin below.
struct OpaqueOperands {
    k: f64,
}

#[ocp::ocp_system]
impl OpaqueOperands {
    fn drift<S: ocp::Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        let scale = |x: S| x * self.k;
        let total = q.iter().fold(S::zero(), |acc, x| acc + *x);
        [
            q[0] * square(q[1]) - S::sqrt(&(2.0 + q[0] * q[0])) * v[1],
            scale(v[0]) * q[1] + total * v[0] - 1.0 / (2.0 + square(q[0])),
        ]
    }
    fn anchor<S: ocp::Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        [[S::zero()], [q[0].cos()]]
    }
}

struct PlainOperands {
    k: f64,
}

#[ocp::ocp_system]
impl PlainOperands {
    fn drift<S: ocp::Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        let (a, b) = (q[0], q[1]);
        [
            a * (b * b) - (2.0 + a * a).sqrt() * v[1],
            v[0] * self.k * b + (a + b) * v[0] - 1.0 / (2.0 + a * a),
        ]
    }
    fn anchor<S: ocp::Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        [[S::zero()], [q[0].cos()]]
    }
}

#[test]
fn operands_the_macro_cannot_classify_compile_and_differentiate() {
    let mut rng = Rng::new(19);
    let (opaque, plain) = (OpaqueOperands { k: 0.7 }, PlainOperands { k: 0.7 });
    for _ in 0..20 {
        let (y, yd) = (rng.state::<2>(-1.0, 1.0), rng.state::<2>(-1.0, 1.0));
        let (a, b) = (
            opaque.drift_jet(&y.q, &yd.q, &y.lam),
            plain.drift_jet(&y.q, &yd.q, &y.lam),
        );
        for (x, z) in [(a.f, b.f), (a.jq.column(0).into(), b.jq.column(0).into())] {
            assert!((x - z).amax() <= 1e-14, "{x} vs {z}");
        }
        let gap = [
            (a.jq, b.jq),
            (a.jv, b.jv),
            (a.hqq, b.hqq),
            (a.hqv, b.hqv),
            (a.hvv, b.hvv),
        ]
        .iter()
        .fold(0.0_f64, |m, (x, z)| m.max((x - z).amax()));
        assert!(gap <= 1e-14, "jets differ by {gap:e}");
    }
    check_continuous(&opaque, &mut rng, |r| r.state(-1.0, 1.0));
}

/// The model of the trybuild case with integer arithmetic in its bodies.
#[allow(dead_code)]
#[path = "ui/pass/integer_arithmetic.rs"]
mod integer_arithmetic;

#[test]
fn integer_arithmetic_in_bodies_stays_integer() {
    use integer_arithmetic::{Ring, ring_drift};
    let ring = Ring { k: 0.7, c: 0.2 };
    let mut rng = Rng::new(12);
    for _ in 0..50 {
        let (y, yd) = (rng.state::<3>(-1.0, 1.0), rng.state::<3>(-1.0, 1.0));
        let (q, v) = (y.q, yd.q);
        let f = ring.drift(&q, &v);
        let want = ring_drift(ring.k, ring.c, q.into(), v.into());
        assert!((f - Vector::from(want)).amax() < 1e-15);
        // ∂f/∂q and ∂f/∂q̇ written out.
        let jet = ring.drift_jet(&q, &v, &y.lam);
        for i in 0..3 {
            let (next, prev) = ((i + 1) % 3, (i + 2) % 3);
            for j in 0..3 {
                let mut jq = if j == i { -2.0 * ring.k } else { ring.k };
                let mut jv = if j == i {
                    -((i + 1) as f64) * ring.c
                } else {
                    0.0
                };
                if j == next {
                    jq += 0.5 * v[prev];
                }
                if j == prev {
                    jv += 0.5 * q[next];
                }
                assert!((jet.jq[(i, j)] - jq).abs() < 1e-15, "jq {i}{j}");
                assert!((jet.jv[(i, j)] - jv).abs() < 1e-15, "jv {i}{j}");
            }
        }
        // φ = Σ (n + 1) v_n² + q_1 q_2.
        let t = ring.terminal_jet(&q, &v);
        let phi = v[0] * v[0] + 2.0 * v[1] * v[1] + 3.0 * v[2] * v[2] + q[1] * q[2];
        assert!((t.value - phi).abs() < 1e-15);
        assert_eq!(
            t.grad[1],
            Vector::from([2.0 * v[0], 4.0 * v[1], 6.0 * v[2]])
        );
    }
    check_jacobians(&ring, &mut rng, |r| r.state(-1.0, 1.0));
    check_continuous(&ring, &mut rng, |r| r.state(-1.0, 1.0));
}

#[test]
fn terminal_constraints_write_only_what_fits() {
    let cart = OrbitCartesian {
        mu: 1.0,
        r_target: 2.0,
    };
    assert_eq!(OrbitCartesian::TERMINAL_CONSTRAINTS, 3);
    let (q, v) = (Vector::from([1.5, 0.5]), Vector::from([-0.2, 0.8]));
    let nu = [0.3, -0.7, 1.1];
    let mut value = [0.0; 3];
    let mut grad = [[Vector::zeros(); 2]; 3];
    let full = cart.terminal_constraint_jet(&q, &v, &nu, &mut value, &mut grad);
    // Short (and empty) slices: no panic, the entries that fit are the same, a missing
    // multiplier counts as zero.
    for len in 0..3 {
        let mut short_value = vec![0.0; len];
        let mut short_grad = vec![[Vector::zeros(); 2]; len];
        let h = cart.terminal_constraint_jet(&q, &v, &nu, &mut short_value, &mut short_grad);
        assert_eq!(h, full);
        assert_eq!(short_value[..], value[..len]);
        assert_eq!(short_grad[..], grad[..len]);
        let partial = cart.terminal_constraint_jet(&q, &v, &nu[..len], &mut [], &mut []);
        let mut nu_padded = [0.0; 3];
        nu_padded[..len].copy_from_slice(&nu[..len]);
        let want = cart.terminal_constraint_jet(&q, &v, &nu_padded, &mut value, &mut grad);
        assert_eq!(partial, want);
    }
    // Longer slices: the rest is left as it was.
    let mut long_value = [9.0; 5];
    let mut long_grad = [[Vector::from([9.0, 9.0]); 2]; 5];
    let nu_long = [0.3, -0.7, 1.1, 5.0, 5.0];
    let h = cart.terminal_constraint_jet(&q, &v, &nu_long, &mut long_value, &mut long_grad);
    assert_eq!(h, full);
    assert_eq!(long_value[..3], value[..]);
    assert_eq!(long_value[3..], [9.0, 9.0]);
    assert_eq!(long_grad[4], [Vector::from([9.0, 9.0]); 2]);
}

#[path = "ui/pass/array_literals.rs"]
mod array_literals;

#[test]
fn plain_numbers_in_scalar_array_literals_are_lifted() {
    use array_literals::{Literals, literals_metric};
    let model = Literals { a: 0.2, d: 1.5 };
    let mut rng = Rng::new(13);
    for _ in 0..20 {
        let (y, yd) = (rng.state::<2>(-1.0, 1.0), rng.state::<2>(-1.0, 1.0));
        let g = System::metric(&model, &y.q);
        let want = literals_metric(1.5, y.q[0]);
        for (i, row) in want.iter().enumerate() {
            for (j, w) in row.iter().enumerate() {
                assert!((g[(i, j)] - w).abs() < 1e-15);
            }
        }
        let f = System::drift(&model, &y.q, &yd.q);
        assert!((f[0] - (0.2 - y.q[0])).abs() < 1e-15);
        assert!((f[1] - (-y.q[1] - 0.1 * yd.q[1])).abs() < 1e-15);
    }
    check_jacobians(&model, &mut rng, |r| r.state(-1.0, 1.0));
    check_continuous(&model, &mut rng, |r| r.state(-1.0, 1.0));
}
