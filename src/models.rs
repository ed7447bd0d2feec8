//! Ready-made models: the examples of the paper and a few test systems.
//!
//! Each one is written exactly as a user would write it, under `#[ocp_system]`.

use crate::prelude::*;

/// Planar low-thrust orbital transfer in polar coordinates `q = (r, φ)` with one tangential
/// control: `r̈ = r φ̇² − μ/r²`, `φ̈ = −2 ṙ φ̇ / r + u / r`, cost `∫ ½ u²`.
///
/// φ is cyclic: the translation `ξ = ∂_φ` is a symmetry with momentum map
/// `I = −λ̇_φ − 2 r λ_r φ̇ + 2 λ_φ ṙ / r`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitPolar {
    /// Gravitational parameter `μ = γM`.
    pub mu: f64,
}

#[ocp_system]
impl OrbitPolar {
    /// `f(q, q̇) = (r φ̇² − μ/r², −2 ṙ φ̇ / r)`.
    fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        let [r, _phi] = q;
        let [rd, phid] = v;
        [r * phid * phid - self.mu / (r * r), -2.0 * rd * phid / r]
    }

    /// `ρ(q) = (0, 1/r)ᵀ`.
    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        [[S::zero()], [q[0].recip()]]
    }

    /// Rotation of the plane: `ξ = ∂_φ`.
    #[symmetry]
    fn rotation<S: Scalar>(&self, _q: [S; 2]) -> [S; 2] {
        [S::zero(), S::one()]
    }
}

/// The same transfer in Cartesian coordinates `q = (x, y)`: `q̈ = −μ q/|q|³ + u (−y, x)/|q|`.
///
/// The target is the circular orbit of radius `r_target` at any angle, as the terminal
/// manifold `ψ = (|q| − r_T, q·q̇/|q|, (q × q̇)/|q| − r_T^{−1/2})` (for μ = 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCartesian {
    /// Gravitational parameter `μ`.
    pub mu: f64,
    /// Radius of the target circular orbit.
    pub r_target: f64,
}

#[ocp_system]
impl OrbitCartesian {
    /// `f(q) = −μ q / |q|³`.
    fn drift<S: Scalar>(&self, q: [S; 2], _v: [S; 2]) -> [S; 2] {
        let [x, y] = q;
        let r2 = x * x + y * y;
        let k = -self.mu / (r2 * r2.sqrt());
        [k * x, k * y]
    }

    /// `ρ(q) = (−y, x)ᵀ / |q|` (unit tangential direction).
    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        let [x, y] = q;
        let r = (x * x + y * y).sqrt();
        [[-y / r], [x / r]]
    }

    /// Circular orbit of radius `r_T`: radius, radial velocity and angular momentum per
    /// radius (the tangential velocity `√(μ/r_T)`).
    fn terminal_constraint<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 3] {
        let [x, y] = q;
        let [xd, yd] = v;
        let r = (x * x + y * y).sqrt();
        [
            r - self.r_target,
            (x * xd + y * yd) / r,
            (x * yd - y * xd) / r - (self.mu / self.r_target).sqrt(),
        ]
    }

    /// Rotation about the z axis: `ξ(q) = (−y, x)`.
    #[symmetry]
    fn rotation<S: Scalar>(&self, q: [S; 2]) -> [S; 2] {
        [-q[1], q[0]]
    }
}

/// The fully actuated Kepler problem in R³ (the paper's SO(3) example):
/// `q̈ = −q/|q|³ + u`, cost `∫ ½ |u|²` plus the terminal cost
/// `φ = ½ w |q(T) − q_T|² + ½ w |q̇(T) − v_T|²`, invariant under rotations only when `w = 0`
/// (the running part is invariant under all of SO(3)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kepler3 {
    /// Terminal weight `w` (0: no terminal cost).
    pub weight: f64,
    /// Terminal target position `q_T`.
    pub q_target: [f64; 3],
    /// Terminal target velocity `v_T`.
    pub v_target: [f64; 3],
}

#[ocp_system]
impl Kepler3 {
    /// `f(q) = −q/|q|³`.
    fn drift<S: Scalar>(&self, q: [S; 3], _v: [S; 3]) -> [S; 3] {
        let r2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
        let k = -(r2 * r2.sqrt()).recip();
        [k * q[0], k * q[1], k * q[2]]
    }

    /// `ρ = I`.
    fn anchor<S: Scalar>(&self, _q: [S; 3]) -> [[S; 3]; 3] {
        let (o, z) = (S::one(), S::zero());
        [[o, z, z], [z, o, z], [z, z, o]]
    }

    /// `φ = ½ w |q − q_T|² + ½ w |q̇ − v_T|²`.
    fn terminal<S: Scalar>(&self, q: [S; 3], v: [S; 3]) -> S {
        let mut acc = 0.0;
        for i in 0..3 {
            let dq = q[i] - self.q_target[i];
            let dv = v[i] - self.v_target[i];
            acc += dq * dq + dv * dv;
        }
        0.5 * self.weight * acc
    }

    /// Rotation about e_x: `ξ = e_x × q`.
    #[symmetry]
    fn rotation_x<S: Scalar>(&self, q: [S; 3]) -> [S; 3] {
        [S::zero(), -q[2], q[1]]
    }

    /// Rotation about e_y: `ξ = e_y × q`.
    #[symmetry]
    fn rotation_y<S: Scalar>(&self, q: [S; 3]) -> [S; 3] {
        [q[2], S::zero(), -q[0]]
    }

    /// Rotation about e_z: `ξ = e_z × q`.
    #[symmetry]
    fn rotation_z<S: Scalar>(&self, q: [S; 3]) -> [S; 3] {
        [-q[1], q[0], S::zero()]
    }
}

/// The double integrator `q̈ = u` in R^D with terminal cost
/// `φ = ½ w |q(T) − q_T|² + ½ w |q̇(T) − v_T|²`: linear-quadratic, with a closed-form optimum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DoubleIntegrator<const D: usize> {
    /// Terminal weight `w` (0: no terminal cost).
    pub weight: f64,
    /// Terminal target position.
    pub q_target: [f64; D],
    /// Terminal target velocity.
    pub v_target: [f64; D],
}

#[ocp_system]
impl DoubleIntegrator<1> {
    /// `f = 0`.
    fn drift<S: Scalar>(&self, _q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [S::zero()]
    }
    /// `ρ = 1`.
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
    /// `φ = ½ w (q − q_T)² + ½ w (q̇ − v_T)²`.
    fn terminal<S: Scalar>(&self, q: [S; 1], v: [S; 1]) -> S {
        let dq = q[0] - self.q_target[0];
        let dv = v[0] - self.v_target[0];
        0.5 * self.weight * (dq * dq + dv * dv)
    }
    /// Translation, a symmetry when `w = 0`.
    #[symmetry]
    fn translation<S: Scalar>(&self, _q: [S; 1]) -> [S; 1] {
        [S::one()]
    }
}

#[ocp_system]
impl DoubleIntegrator<2> {
    /// `f = 0`.
    fn drift<S: Scalar>(&self, _q: [S; 2], _v: [S; 2]) -> [S; 2] {
        [S::zero(), S::zero()]
    }
    /// `ρ = I`.
    fn anchor<S: Scalar>(&self, _q: [S; 2]) -> [[S; 2]; 2] {
        [[S::one(), S::zero()], [S::zero(), S::one()]]
    }
    /// `φ = ½ w |q − q_T|² + ½ w |q̇ − v_T|²`.
    fn terminal<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> S {
        let mut acc = 0.0;
        for i in 0..2 {
            let dq = q[i] - self.q_target[i];
            let dv = v[i] - self.v_target[i];
            acc += dq * dq + dv * dv;
        }
        0.5 * self.weight * acc
    }
}

/// A test system with everything the orbital models lack: a drift that depends on the
/// velocity (damping, a centrifugal-like term), an anchor and a metric that depend on the
/// configuration, two controls on three degrees of freedom (under-actuated), and a
/// non-quadratic terminal cost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoupledPendulums {
    /// Stiffness.
    pub k: f64,
    /// Damping.
    pub c: f64,
}

#[ocp_system]
impl CoupledPendulums {
    /// Three pendulum angles with springs, damping and velocity coupling.
    fn drift<S: Scalar>(&self, q: [S; 3], v: [S; 3]) -> [S; 3] {
        let [a, b, e] = q;
        let [ad, bd, ed] = v;
        [
            -a.sin() - self.k * (a - b) - self.c * ad + 0.1 * bd * ed,
            -b.sin() + self.k * (a - b) - self.k * (b - e) - self.c * bd * (1.0 + a * a),
            -e.sin() + self.k * (b - e) - 0.2 * ad * ad.cos() * b,
        ]
    }

    /// Two control fields that turn with the configuration.
    fn anchor<S: Scalar>(&self, q: [S; 3]) -> [[S; 2]; 3] {
        let [a, b, _] = q;
        [
            [a.cos(), S::zero()],
            [0.5 * a.sin(), 1.0 + 0.1 * b * b],
            [S::zero(), b.cos()],
        ]
    }

    /// A configuration-dependent metric, positive definite for all q.
    fn metric<S: Scalar>(&self, q: [S; 3]) -> [[S; 2]; 2] {
        let [a, _, e] = q;
        let off = 0.3 * (a * e).sin();
        [[2.0 + a.cos(), off], [off, 1.5 + 0.5 * e * e]]
    }

    /// A non-quadratic terminal cost.
    fn terminal<S: Scalar>(&self, q: [S; 3], v: [S; 3]) -> S {
        (q[0] - 1.0).powi(2) + q[1].cos() * v[2] + 0.5 * (v[0] * v[1]).exp()
    }
}

#[cfg(feature = "std")]
/// The low-thrust transfer of MATH.md §7 between circular orbits (μ = 1): from `r = 1` to
/// `r = r_target`, over a horizon of `revolutions` times the period of the Hohmann ellipse
/// (`revolutions = 0.5` is the Hohmann transfer time), with the final angle free.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitTransfer {
    /// Radius of the target orbit `r_T`.
    pub r_target: f64,
    /// The horizon in periods of the transfer ellipse, `d` in `T = d · 2π ((1 + r_T)/2)^{3/2}`.
    pub revolutions: f64,
}

#[cfg(feature = "std")]
impl OrbitTransfer {
    /// `T = d · 2π ((1 + r_T)/2)^{3/2}`.
    pub fn horizon(&self) -> f64 {
        self.revolutions * 2.0 * core::f64::consts::PI * ((1.0 + self.r_target) / 2.0).powf(1.5)
    }

    /// The polar model.
    pub fn polar_model(&self) -> OrbitPolar {
        OrbitPolar { mu: 1.0 }
    }

    /// The Cartesian model with the target orbit as its terminal manifold.
    pub fn cartesian_model(&self) -> OrbitCartesian {
        OrbitCartesian {
            mu: 1.0,
            r_target: self.r_target,
        }
    }

    /// Polar problem: `r(0) = 1, φ(0) = 0, ṙ(0) = 0, φ̇(0) = 1`; `r(T) = r_T`, `ṙ(T) = 0`,
    /// `φ̇(T) = r_T^{−3/2}`, `φ(T)` free.
    pub fn polar_problem<'a>(
        &self,
        model: &'a OrbitPolar,
        steps: usize,
    ) -> Problem<'a, OrbitPolar, 2, 1> {
        let rt = self.r_target;
        Problem::new(model, self.horizon(), steps)
            .initial([1.0, 0.0], [0.0, 1.0])
            .final_conditions(Final::fixed([rt, 0.0], [0.0, rt.powf(-1.5)]).free_q(1))
    }

    /// Cartesian problem: `q(0) = (1, 0)`, `q̇(0) = (0, 1)`, final state on the target orbit
    /// at any angle (the model's terminal manifold).
    pub fn cartesian_definition<'a>(
        &self,
        model: &'a OrbitCartesian,
        steps: usize,
    ) -> Problem<'a, OrbitCartesian, 2, 1> {
        Problem::new(model, self.horizon(), steps)
            .initial([1.0, 0.0], [0.0, 1.0])
            .final_conditions(Final::manifold())
    }

    /// [`Self::cartesian_definition`] started from the spiral guess.
    pub fn cartesian_problem<'a>(
        &self,
        model: &'a OrbitCartesian,
        steps: usize,
    ) -> Solve<'a, OrbitCartesian, 2, 1> {
        self.cartesian_definition(model, steps)
            .initial_guess(Guess::States(self.spiral_guess(steps)))
    }

    /// A spiral from the initial to the target orbit: `r` by cubic Hermite interpolation (zero
    /// radial velocity at both ends), the angle at the mean of the two angular rates, `λ = 0`.
    pub fn spiral_guess(&self, steps: usize) -> Vec<State<2>> {
        let rt = self.r_target;
        let rate_end = rt.powf(-1.5);
        (0..=steps)
            .map(|k| {
                let s = k as f64 / steps as f64;
                let r = 1.0 + (rt - 1.0) * s * s * (3.0 - 2.0 * s);
                // φ̇ interpolated linearly between 1 and r_T^{−3/2}.
                let phi = self.horizon() * (s + 0.5 * (rate_end - 1.0) * s * s);
                State::new(
                    Vector::from([r * phi.cos(), r * phi.sin()]),
                    Vector::zeros(),
                )
            })
            .collect()
    }
}

/// A spacecraft-like rigid point in the plane with two thrusters of different cost: a constant
/// non-diagonal metric, `q̈ = −q + u`, the metric `g = [[2, ½], [½, 1]]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WeightedOscillator;

#[ocp_system]
impl WeightedOscillator {
    /// `f = −q`.
    fn drift<S: Scalar>(&self, q: [S; 2], _v: [S; 2]) -> [S; 2] {
        [-q[0], -q[1]]
    }
    /// `ρ = I`.
    fn anchor<S: Scalar>(&self, _q: [S; 2]) -> [[S; 2]; 2] {
        [[S::one(), S::zero()], [S::zero(), S::one()]]
    }
    /// A constant metric.
    fn metric<S: Scalar>(&self, _q: [S; 2]) -> [[S; 2]; 2] {
        [[S::from(2.0), S::from(0.5)], [S::from(0.5), S::one()]]
    }
}
