//! The mechanics of the gallery models: the equations of motion are checked against the
//! energy written independently from the kinematics (point velocities of the bodies).
//!
//! - With `u = 0` the mechanical energy is conserved along an RK4 integration (`simulate`).
//! - With a constant control the energy changes by the work of the generalised forces,
//!   `ΔE = Σ uᵢ Δqᵢ` over the actuated coordinates (this checks the anchor ρ = M⁻¹B).
//! - The hanging configuration at rest is an equilibrium: `f = 0`.

use ocp::models::{Acrobot, CartPole, Pendubot, TwoLinkArm, TwoLinkParameters};
use ocp::{System, Vector, simulate};

const CART_POLE: CartPole = CartPole {
    cart_mass: 1.0,
    pole_mass: 0.3,
    length: 0.5,
    gravity: 9.81,
};

/// Unequal links, so that a swapped index or a wrong inertia term would show.
const LINKS: TwoLinkParameters = TwoLinkParameters {
    mass: [1.3, 0.7],
    length: [1.1, 0.8],
    centre_of_mass: [0.45, 0.35],
    inertia: [0.12, 0.05],
    gravity: 9.81,
};

/// Cart-pole energy from the point velocities: cart `(ẋ, 0)`, bob
/// `(ẋ + l θ̇ cos θ, l θ̇ sin θ)` at height `−l cos θ`.
fn cart_pole_energy(q: &Vector<2>, v: &Vector<2>) -> f64 {
    let p = CART_POLE;
    let (x_dot, theta, theta_dot) = (v[0], q[1], v[1]);
    let bob = (
        x_dot + p.length * theta_dot * theta.cos(),
        p.length * theta_dot * theta.sin(),
    );
    0.5 * p.cart_mass * x_dot * x_dot + 0.5 * p.pole_mass * (bob.0 * bob.0 + bob.1 * bob.1)
        - p.pole_mass * p.gravity * p.length * theta.cos()
}

/// Two-link energy from the centre-of-mass velocities and the link rotation rates.
fn two_link_energy(links: &TwoLinkParameters, q: &Vector<2>, v: &Vector<2>) -> f64 {
    let [m1, m2] = links.mass;
    let [c1, c2] = links.centre_of_mass;
    let [i1, i2] = links.inertia;
    let l1 = links.length[0];
    let (a1, a2) = (q[0], q[0] + q[1]);
    let (w1, w2) = (v[0], v[0] + v[1]);
    let vc1 = (c1 * w1 * a1.cos(), c1 * w1 * a1.sin());
    let vc2 = (
        l1 * w1 * a1.cos() + c2 * w2 * a2.cos(),
        l1 * w1 * a1.sin() + c2 * w2 * a2.sin(),
    );
    let kinetic = 0.5 * m1 * (vc1.0 * vc1.0 + vc1.1 * vc1.1)
        + 0.5 * m2 * (vc2.0 * vc2.0 + vc2.1 * vc2.1)
        + 0.5 * i1 * w1 * w1
        + 0.5 * i2 * w2 * w2;
    let heights = (-c1 * a1.cos(), -l1 * a1.cos() - c2 * a2.cos());
    kinetic + links.gravity * (m1 * heights.0 + m2 * heights.1)
}

/// Integrates `model` under the constant control `u` with RK4 and returns the relative
/// error of the energy balance `E(T) − E(0) = Σ_i work[i]·(q_i(T) − q_i(0))`.
fn energy_balance_error<S: System<2, M>, const M: usize>(
    model: &S,
    energy: impl Fn(&Vector<2>, &Vector<2>) -> f64,
    u: [f64; M],
    work: [f64; 2],
) -> f64 {
    let start = (Vector::from([0.3, 2.0]), Vector::from([0.5, -1.0]));
    let (q, v) = simulate(model, start, 3.0, 6000, |_| u.into(), |_, _, _, _| {})
        .expect("the integration stays finite");
    let e0 = energy(&start.0, &start.1);
    let work_done: f64 = (0..2).map(|i| work[i] * (q[i] - start.0[i])).sum();
    let scale = e0.abs().max(work_done.abs()).max(1.0);
    (energy(&q, &v) - e0 - work_done).abs() / scale
}

fn assert_hanging_equilibrium<S: System<2, M>, const M: usize>(model: &S) {
    let f = model.drift(&Vector::from([0.0, 0.0]), &Vector::from([0.0, 0.0]));
    assert!(
        f.amax() == 0.0,
        "hanging at rest is not an equilibrium: f = {f}"
    );
}

#[test]
fn cart_pole_conserves_energy_and_balances_work() {
    let energy = cart_pole_energy;
    let free = energy_balance_error(&CART_POLE, energy, [0.0], [0.0, 0.0]);
    let pushed = energy_balance_error(&CART_POLE, energy, [1.7], [1.7, 0.0]);
    eprintln!("cart-pole energy error: free {free:.1e}, pushed {pushed:.1e}");
    assert!(free < 1e-8 && pushed < 1e-8, "{free:e} {pushed:e}");
    // The library's energy is the same function.
    let (q, v) = (Vector::from([0.4, 2.5]), Vector::from([-0.3, 1.2]));
    let library = CART_POLE.energy([q[0], q[1]], [v[0], v[1]]);
    assert!((library - energy(&q, &v)).abs() < 1e-14);
    assert_hanging_equilibrium(&CART_POLE);
}

#[test]
fn acrobot_conserves_energy_and_balances_work() {
    let model = Acrobot { links: LINKS };
    let energy = |q: &Vector<2>, v: &Vector<2>| two_link_energy(&LINKS, q, v);
    let free = energy_balance_error(&model, energy, [0.0], [0.0, 0.0]);
    let pushed = energy_balance_error(&model, energy, [0.9], [0.0, 0.9]);
    eprintln!("acrobot energy error: free {free:.1e}, pushed {pushed:.1e}");
    assert!(free < 1e-8 && pushed < 1e-8, "{free:e} {pushed:e}");
    assert_hanging_equilibrium(&model);
}

#[test]
fn pendubot_conserves_energy_and_balances_work() {
    let model = Pendubot { links: LINKS };
    let energy = |q: &Vector<2>, v: &Vector<2>| two_link_energy(&LINKS, q, v);
    let free = energy_balance_error(&model, energy, [0.0], [0.0, 0.0]);
    let pushed = energy_balance_error(&model, energy, [1.4], [1.4, 0.0]);
    eprintln!("pendubot energy error: free {free:.1e}, pushed {pushed:.1e}");
    assert!(free < 1e-8 && pushed < 1e-8, "{free:e} {pushed:e}");
    assert_hanging_equilibrium(&model);
}

#[test]
fn two_link_arm_conserves_energy_and_balances_work() {
    let model = TwoLinkArm { links: LINKS };
    let energy = |q: &Vector<2>, v: &Vector<2>| two_link_energy(&LINKS, q, v);
    let free = energy_balance_error(&model, energy, [0.0, 0.0], [0.0, 0.0]);
    let pushed = energy_balance_error(&model, energy, [2.0, -0.8], [2.0, -0.8]);
    eprintln!("two-link arm energy error: free {free:.1e}, pushed {pushed:.1e}");
    assert!(free < 1e-8 && pushed < 1e-8, "{free:e} {pushed:e}");
    let (q, v) = (Vector::from([0.4, 2.5]), Vector::from([-0.3, 1.2]));
    let library = LINKS.energy([q[0], q[1]], [v[0], v[1]]);
    assert!((library - energy(&q, &v)).abs() < 1e-13);
    assert_hanging_equilibrium(&model);
}

#[test]
fn upright_configurations_are_equilibria_too() {
    use std::f64::consts::PI;
    let rest = Vector::from([0.0, 0.0]);
    let cart = CART_POLE.drift(&Vector::from([0.7, PI]), &rest);
    let arm = TwoLinkArm { links: LINKS }.drift(&Vector::from([PI, 0.0]), &rest);
    assert!(cart.amax() < 1e-14 && arm.amax() < 1e-13, "{cart} {arm}");
}

#[test]
fn joint_positions_follow_the_angles() {
    let [elbow, tip] = TwoLinkParameters::UNIFORM_RODS.joints([std::f64::consts::FRAC_PI_2, 0.0]);
    assert!((elbow[0] - 1.0).abs() < 1e-15 && elbow[1].abs() < 1e-15);
    assert!((tip[0] - 2.0).abs() < 1e-15 && tip[1].abs() < 1e-15);
}
