//! The discrete flow of the variational integrator: symplecticity of each step, bounded
//! energy error on long runs, exact conservation of the momentum maps.

mod support;

use ocp::Discretisation;
use ocp::models::{CoupledPendulums, Kepler3, OrbitPolar};
use ocp::prelude::*;
use ocp::{Flow, Sensitivity};
use support::Rng;

/// `max |Φᵀ 𝕁 Φ − 𝕁|` with `𝕁 = [[0, I], [−I, 0]]` in `(y, p)`.
fn symplecticity_defect<const D: usize>(phi: &Sensitivity<D>) -> f64 {
    let n = 4 * D;
    let j = |a: usize, b: usize| -> f64 {
        if b == a + 2 * D {
            1.0
        } else if a == b + 2 * D {
            -1.0
        } else {
            0.0
        }
    };
    let mut worst: f64 = 0.0;
    for a in 0..n {
        for b in 0..n {
            let mut s = 0.0;
            for k in 0..n {
                for l in 0..n {
                    let jkl = j(k, l);
                    if jkl != 0.0 {
                        s += phi.get(k, a) * jkl * phi.get(l, b);
                    }
                }
            }
            worst = worst.max((s - j(a, b)).abs());
        }
    }
    worst
}

fn check_symplectic<S: System<D, M>, const D: usize, const M: usize>(
    model: &S,
    rng: &mut Rng,
    point: impl Fn(&mut Rng) -> State<D>,
) {
    for scheme in Scheme::ALL {
        for _ in 0..20 {
            let h = rng.uniform(0.01, 0.1);
            let y = point(rng);
            let p = model.momenta(&y, &rng.state(-1.0, 1.0));
            let flow = Flow::new(model, scheme, h);
            let (step, phi) = flow.step_with_sensitivity(0, &y, &p).unwrap();
            let defect = symplecticity_defect(&phi);
            assert!(
                defect < 1e-12,
                "{} {scheme:?}: ΦᵀJΦ − J = {defect:e}",
                S::NAME
            );
            // The step solves the discrete Legendre relations.
            let pm = Discretisation::new(model, scheme, h)
                .legendre_minus(&y, &step.y)
                .unwrap();
            assert!((pm - p).amax() < 1e-13 * (1.0 + p.amax()));
            // Φ against central differences of the step map.
            let eps = 1e-6;
            for c in 0..4 * D {
                let shift = |s: f64| {
                    let (mut y2, mut p2) = (y, p);
                    let v = match c / D {
                        0 => &mut y2.q[c % D],
                        1 => &mut y2.lam[c % D],
                        2 => &mut p2.q[c % D],
                        _ => &mut p2.lam[c % D],
                    };
                    *v += s;
                    flow.step(0, &y2, &p2).unwrap()
                };
                let (a, b) = (shift(eps), shift(-eps));
                for r in 0..4 * D {
                    let pick = |s: &ocp::FlowStep<D>| match r / D {
                        0 => s.y.q[r % D],
                        1 => s.y.lam[r % D],
                        2 => s.p.q[r % D],
                        _ => s.p.lam[r % D],
                    };
                    let fd = (pick(&a) - pick(&b)) / (2.0 * eps);
                    let e = (phi.get(r, c) - fd).abs() / (1.0 + fd.abs());
                    assert!(
                        e < 1e-6,
                        "{} Φ({r},{c}) = {} vs {fd}",
                        S::NAME,
                        phi.get(r, c)
                    );
                }
            }
        }
    }
}

#[test]
fn each_step_is_symplectic() {
    let mut rng = Rng::new(11);
    check_symplectic(&OrbitPolar { mu: 1.0 }, &mut rng, |r| {
        State::new(
            Vector::from([r.uniform(0.8, 2.0), r.uniform(-3.0, 3.0)]),
            r.vector(-1.0, 1.0),
        )
    });
    check_symplectic(&CoupledPendulums { k: 0.7, c: 0.3 }, &mut rng, |r| {
        r.state(-1.0, 1.0)
    });
}

fn rk4_step<S: System<D, M>, const D: usize, const M: usize>(
    m: &S,
    y: &mut State<D>,
    yd: &mut State<D>,
    h: f64,
) {
    let f = |y: &State<D>, yd: &State<D>| (*yd, m.euler_lagrange(y, yd).unwrap());
    let (k1y, k1v) = f(y, yd);
    let (k2y, k2v) = f(&(*y + (0.5 * h) * k1y), &(*yd + (0.5 * h) * k1v));
    let (k3y, k3v) = f(&(*y + (0.5 * h) * k2y), &(*yd + (0.5 * h) * k2v));
    let (k4y, k4v) = f(&(*y + h * k3y), &(*yd + h * k3v));
    *y += (h / 6.0) * (k1y + 2.0 * k2y + 2.0 * k3y + k4y);
    *yd += (h / 6.0) * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
}

#[test]
fn long_free_flight_keeps_the_hamiltonian_error_bounded() {
    // Undamped coupled pendulums with a velocity-dependent drift, with small costates: a
    // bounded motion of the new Lagrangian's Euler–Lagrange system.
    let model = CoupledPendulums { k: 0.5, c: 0.0 };
    let y0 = State::new(
        Vector::from([0.3, -0.2, 0.1]),
        Vector::from([0.01, 0.0, -0.01]),
    );
    let yd0 = State::new(Vector::from([0.0, 0.2, 0.0]), Vector::zeros());
    let (h, n) = (0.1, 100_000);
    let p0 = model.momenta(&y0, &yd0);
    let h0 = model.hamiltonian(&y0, &p0).unwrap();
    let tenth = n / 10;
    let (mut vi_first, mut vi_last) = (0.0_f64, 0.0_f64);
    Flow::new(&model, Scheme::Midpoint, h)
        .integrate(y0, p0, n, |k, y, p| {
            let e = (model.hamiltonian(y, p).unwrap() - h0).abs();
            if k < tenth {
                vi_first = vi_first.max(e);
            } else if k >= n - tenth {
                vi_last = vi_last.max(e);
            }
        })
        .unwrap();
    let (mut y, mut yd) = (y0, yd0);
    let (mut rk_first, mut rk_last) = (0.0_f64, 0.0_f64);
    for k in 1..=n {
        rk4_step(&model, &mut y, &mut yd, h);
        let e = (model.hamiltonian(&y, &model.momenta(&y, &yd)).unwrap() - h0).abs();
        if k < tenth {
            rk_first = rk_first.max(e);
        } else if k >= n - tenth {
            rk_last = rk_last.max(e);
        }
    }
    eprintln!(
        "variational: first tenth {vi_first:.2e}, last tenth {vi_last:.2e}; RK4: {rk_first:.2e} → {rk_last:.2e}"
    );
    assert!(
        vi_last <= 2.0 * vi_first,
        "variational integrator drifts: {vi_first:e} → {vi_last:e}"
    );
    assert!(
        rk_last > 4.0 * rk_first,
        "RK4 should drift at this step: {rk_first:e} → {rk_last:e}"
    );
}

#[test]
fn momentum_maps_are_conserved_along_the_flow() {
    let polar = OrbitPolar { mu: 1.0 };
    let y0 = State::new(Vector::from([1.0, 0.0]), Vector::from([0.001, 0.001]));
    let p0 = polar.momenta(&y0, &State::new(Vector::from([0.05, 1.0]), Vector::zeros()));
    for scheme in Scheme::ALL {
        let i0 = polar.momentum_map(0, &y0, &p0).unwrap();
        let mut worst: f64 = 0.0;
        Flow::new(&polar, scheme, 0.01)
            .integrate(y0, p0, 1000, |_, y, p| {
                worst = worst.max((polar.momentum_map(0, y, p).unwrap() - i0).abs())
            })
            .unwrap();
        // Round-off accumulates over the 1000 steps (each step solves to ~ε).
        assert!(worst < 1e-12, "polar {scheme:?}: {worst:e}");
    }
    let kepler = Kepler3 {
        weight: 0.0,
        q_target: [0.0; 3],
        v_target: [0.0; 3],
    };
    let y0 = State::new(
        Vector::from([1.0, 0.1, -0.2]),
        Vector::from([0.01, -0.02, 0.03]),
    );
    let p0 = kepler.momenta(
        &y0,
        &State::new(
            Vector::from([0.0, 1.0, 0.2]),
            Vector::from([0.01, 0.0, 0.0]),
        ),
    );
    let i0: Vec<f64> = (0..3)
        .map(|i| kepler.momentum_map(i, &y0, &p0).unwrap())
        .collect();
    for scheme in Scheme::ALL {
        let mut worst: f64 = 0.0;
        Flow::new(&kepler, scheme, 0.01)
            .integrate(y0, p0, 2000, |_, y, p| {
                for i in 0..3 {
                    worst = worst.max((kepler.momentum_map(i, y, p).unwrap() - i0[i]).abs());
                }
            })
            .unwrap();
        assert!(worst < 1e-12, "SO(3) {scheme}: {worst:e}");
    }
}

#[test]
fn a_chained_sensitivity_is_the_product_with_the_step_jacobian() {
    let model = OrbitPolar { mu: 1.0 };
    let flow = Flow::new(&model, Scheme::Trapezoidal, 0.05);
    let y = State::new(Vector::from([1.1, 0.3]), Vector::from([0.2, -0.1]));
    let p = State::new(Vector::from([0.05, 0.02]), Vector::from([-0.1, -0.9]));
    // Any earlier sensitivity: here a full-rank pattern.
    let mut sens = Sensitivity::<2>::zeros();
    for i in 0..8 {
        for j in 0..8 {
            sens.set(
                i,
                j,
                ((i * 7 + j * 3) % 5) as f64 - 2.0 + if i == j { 3.0 } else { 0.0 },
            );
        }
    }
    let (step, phi) = flow.step_with_sensitivity(0, &y, &p).unwrap();
    let expected = phi.mul(&sens);
    let mut chained = sens;
    let chained_step = flow.step_chained(0, (&y, &p), &mut chained, 8).unwrap();
    assert_eq!((chained_step.y, chained_step.p), (step.y, step.p));
    let mut worst: f64 = 0.0;
    for i in 0..8 {
        for j in 0..8 {
            worst = worst.max((chained.get(i, j) - expected.get(i, j)).abs());
        }
    }
    assert!(worst < 1e-11, "{worst:e}");
    // Only the first columns asked for change.
    let mut partial = sens;
    flow.step_chained(0, (&y, &p), &mut partial, 4).unwrap();
    for i in 0..8 {
        assert_eq!(partial.get(i, 5), sens.get(i, 5));
        assert!((partial.get(i, 2) - expected.get(i, 2)).abs() < 1e-11);
    }
}
