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
    ) -> Solver<'a, OrbitCartesian, 2, 1> {
        self.cartesian_definition(model, steps)
            .solver()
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

/// A cart on a rail with a pendulum hinged on it, pushed by one horizontal force `u` on the
/// cart (under-actuated: d = 2, m = 1). `q = (x, θ)`: cart position and pole angle from the
/// downward vertical (θ = 0 hanging, θ = π upright); the pole is a massless rod of length `l`
/// with a point mass `m` at its end, the cart has mass `M`.
///
/// From `T = ½ (M + m) ẋ² + m l ẋ θ̇ cos θ + ½ m l² θ̇²` and `V = −m g l cos θ`:
///
/// ```text
/// (M + m) ẍ + m l cos θ θ̈ − m l θ̇² sin θ = u
/// m l cos θ ẍ + m l² θ̈ + m g l sin θ     = 0
/// ```
///
/// so with `D = M + m sin² θ`
///
/// ```text
/// ẍ = [ m sin θ (l θ̇² + g cos θ) + u ] / D
/// θ̈ = −[ m l θ̇² sin θ cos θ + (M + m) g sin θ + u cos θ ] / (l D)
/// ```
///
/// The rail is homogeneous: the translation `ξ = ∂_x` is a symmetry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartPole {
    /// Cart mass `M`.
    pub cart_mass: f64,
    /// Mass `m` at the end of the pole.
    pub pole_mass: f64,
    /// Pole length `l`.
    pub length: f64,
    /// Gravitational acceleration `g`.
    pub gravity: f64,
}

impl CartPole {
    /// Mechanical energy `½ (M + m) ẋ² + m l ẋ θ̇ cos θ + ½ m l² θ̇² − m g l cos θ`, conserved
    /// when `u = 0`.
    pub fn energy<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> S {
        let (cart, pole) = (S::from(self.cart_mass), S::from(self.pole_mass));
        let (l, g, half) = (S::from(self.length), S::from(self.gravity), S::from(0.5));
        let [xd, thd] = v;
        let c = q[1].cos();
        half * (cart + pole) * xd * xd + pole * l * xd * thd * c + half * pole * l * l * thd * thd
            - pole * g * l * c
    }
}

#[ocp_system]
impl CartPole {
    /// `f = (m sin θ (l θ̇² + g cos θ) / D, −(m l θ̇² sin θ cos θ + (M + m) g sin θ) / (l D))`.
    fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        let (cart, pole, l, g) = (self.cart_mass, self.pole_mass, self.length, self.gravity);
        let (s, c) = q[1].sin_cos();
        let thd = v[1];
        let d = cart + pole * s * s;
        [
            pole * s * (l * thd * thd + g * c) / d,
            -(pole * l * thd * thd * s * c + (cart + pole) * g * s) / (l * d),
        ]
    }

    /// `ρ = (1/D, −cos θ / (l D))ᵀ`.
    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        let (s, c) = q[1].sin_cos();
        let d = self.cart_mass + self.pole_mass * s * s;
        [[d.recip()], [-c / (self.length * d)]]
    }

    /// Translation of the cart along the rail: `ξ = ∂_x`.
    #[symmetry]
    fn translation<S: Scalar>(&self, _q: [S; 2]) -> [S; 2] {
        [S::one(), S::zero()]
    }
}

/// The physical parameters of a planar chain of two rigid links in a vertical plane, hinged
/// at a fixed shoulder: `q = (θ₁, θ₂)` with θ₁ the first link's angle from the downward
/// vertical and θ₂ the elbow angle relative to the first link (`q = 0` hanging).
///
/// Link i has mass `mᵢ`, length `lᵢ`, its centre of mass at `cᵢ` from its inner joint and the
/// moment of inertia `Iᵢ` about its centre of mass. Lagrange's equations
/// `M(q) q̈ + C(q, q̇) q̇ + G(q) = τ` have
///
/// ```text
/// M₁₁ = I₁ + I₂ + m₁ c₁² + m₂ (l₁² + c₂² + 2 l₁ c₂ cos θ₂)
/// M₁₂ = I₂ + m₂ (c₂² + l₁ c₂ cos θ₂),   M₂₂ = I₂ + m₂ c₂²
/// C q̇ = (−h (2 θ̇₁ θ̇₂ + θ̇₂²), h θ̇₁²),    h = m₂ l₁ c₂ sin θ₂
/// G   = (m₁ g c₁ sin θ₁ + m₂ g (l₁ sin θ₁ + c₂ sin(θ₁ + θ₂)), m₂ g c₂ sin(θ₁ + θ₂))
/// ```
///
/// and `τ = (shoulder torque, elbow torque)`: the drift is `f = −M⁻¹ (C q̇ + G)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoLinkParameters {
    /// Link masses `(m₁, m₂)`.
    pub mass: [f64; 2],
    /// Link lengths `(l₁, l₂)`.
    pub length: [f64; 2],
    /// Distance of each link's centre of mass from its inner joint, `(c₁, c₂)`.
    pub centre_of_mass: [f64; 2],
    /// Moments of inertia about the centres of mass, `(I₁, I₂)`.
    pub inertia: [f64; 2],
    /// Gravitational acceleration `g`.
    pub gravity: f64,
}

impl TwoLinkParameters {
    /// Two uniform rods of mass 1 kg and length 1 m (`c = l/2`, `I = m l²/12`), `g = 9.81`.
    pub const UNIFORM_RODS: TwoLinkParameters = TwoLinkParameters {
        mass: [1.0, 1.0],
        length: [1.0, 1.0],
        centre_of_mass: [0.5, 0.5],
        inertia: [1.0 / 12.0, 1.0 / 12.0],
        gravity: 9.81,
    };

    /// The mass matrix `M(θ₂)` (it depends on the elbow angle only).
    pub fn mass_matrix<S: Scalar>(&self, elbow: S) -> [[S; 2]; 2] {
        let [m1, m2] = self.mass.map(S::from);
        let [l1, _] = self.length.map(S::from);
        let [c1, c2] = self.centre_of_mass.map(S::from);
        let [i1, i2] = self.inertia.map(S::from);
        let coupling = m2 * l1 * c2 * elbow.cos();
        let m22 = i2 + m2 * c2 * c2;
        let m12 = m22 + coupling;
        let m11 = i1 + m1 * c1 * c1 + m2 * l1 * l1 + m22 + S::from(2.0) * coupling;
        [[m11, m12], [m12, m22]]
    }

    /// `M(θ₂)⁻¹` in closed form (`det M ≥ (I₁ + m₁c₁²)(I₂ + m₂c₂²) + I₂ m₂ l₁² > 0` for
    /// positive masses and inertias).
    pub fn inverse_mass_matrix<S: Scalar>(&self, elbow: S) -> [[S; 2]; 2] {
        let [[a, b], [_, d]] = self.mass_matrix(elbow);
        let det = a * d - b * b;
        [[d / det, -b / det], [-b / det, a / det]]
    }

    /// `C(q, q̇) q̇ + G(q)`: the velocity and gravity forces, left of the equals sign.
    pub fn bias_forces<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        let [m1, m2] = self.mass.map(S::from);
        let [l1, _] = self.length.map(S::from);
        let [c1, c2] = self.centre_of_mass.map(S::from);
        let g = S::from(self.gravity);
        let [w1, w2] = v;
        let h = m2 * l1 * c2 * q[1].sin();
        let outer = m2 * g * c2 * (q[0] + q[1]).sin();
        [
            -h * (S::from(2.0) * w1 * w2 + w2 * w2) + (m1 * c1 + m2 * l1) * g * q[0].sin() + outer,
            h * w1 * w1 + outer,
        ]
    }

    /// The drift `f = −M⁻¹ (C q̇ + G)`.
    pub fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        let [[a, b], [_, d]] = self.inverse_mass_matrix(q[1]);
        let [r1, r2] = self.bias_forces(q, v);
        [-(a * r1 + b * r2), -(b * r1 + d * r2)]
    }

    /// Mechanical energy `½ q̇ᵀ M q̇ + V` with
    /// `V = −m₁ g c₁ cos θ₁ − m₂ g (l₁ cos θ₁ + c₂ cos(θ₁ + θ₂))`, conserved when `τ = 0`.
    pub fn energy<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> S {
        let [[a, b], [_, d]] = self.mass_matrix(q[1]);
        let [w1, w2] = v;
        let kinetic = S::from(0.5) * (a * w1 * w1 + S::from(2.0) * b * w1 * w2 + d * w2 * w2);
        let [m1, m2] = self.mass.map(S::from);
        let [l1, _] = self.length.map(S::from);
        let [c1, c2] = self.centre_of_mass.map(S::from);
        let g = S::from(self.gravity);
        kinetic - (m1 * c1 + m2 * l1) * g * q[0].cos() - m2 * g * c2 * (q[0] + q[1]).cos()
    }

    /// The joint positions `(elbow, tip)` in the plane, y up, shoulder at the origin.
    pub fn joints<S: Scalar>(&self, q: [S; 2]) -> [[S; 2]; 2] {
        let [l1, l2] = self.length.map(S::from);
        let outer = q[0] + q[1];
        let elbow = [l1 * q[0].sin(), -l1 * q[0].cos()];
        [
            elbow,
            [elbow[0] + l2 * outer.sin(), elbow[1] - l2 * outer.cos()],
        ]
    }
}

/// The acrobot: a two-link chain ([`TwoLinkParameters`]) with a free shoulder and one torque
/// `u` at the elbow (under-actuated: d = 2, m = 1):
/// `M(q) q̈ + C(q, q̇) q̇ + G(q) = (0, u)`, i.e. `f = −M⁻¹ (C q̇ + G)`, `ρ = M⁻¹ (0, 1)ᵀ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Acrobot {
    /// The links.
    pub links: TwoLinkParameters,
}

#[ocp_system]
impl Acrobot {
    /// `f = −M⁻¹ (C q̇ + G)`.
    fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        self.links.drift(q, v)
    }

    /// `ρ = M⁻¹ (0, 1)ᵀ`, the second column of `M⁻¹`.
    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        let [[_, b], [_, d]] = self.links.inverse_mass_matrix(q[1]);
        [[b], [d]]
    }
}

/// A fully actuated planar two-link arm ([`TwoLinkParameters`]) with a torque at each joint
/// (d = m = 2): `M(q) q̈ + C(q, q̇) q̇ + G(q) = u`, i.e. `f = −M⁻¹ (C q̇ + G)`, `ρ = M⁻¹`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoLinkArm {
    /// The links.
    pub links: TwoLinkParameters,
}

#[ocp_system]
impl TwoLinkArm {
    /// `f = −M⁻¹ (C q̇ + G)`.
    fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        self.links.drift(q, v)
    }

    /// `ρ = M⁻¹`: shoulder torque in column 0, elbow torque in column 1.
    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 2]; 2] {
        self.links.inverse_mass_matrix(q[1])
    }
}

/// The pendubot: a two-link chain ([`TwoLinkParameters`]) with one torque `u` at the shoulder
/// and a free elbow (under-actuated: d = 2, m = 1):
/// `M(q) q̈ + C(q, q̇) q̇ + G(q) = (u, 0)`, i.e. `f = −M⁻¹ (C q̇ + G)`, `ρ = M⁻¹ (1, 0)ᵀ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pendubot {
    /// The links.
    pub links: TwoLinkParameters,
}

#[ocp_system]
impl Pendubot {
    /// `f = −M⁻¹ (C q̇ + G)`.
    fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        self.links.drift(q, v)
    }

    /// `ρ = M⁻¹ (1, 0)ᵀ`, the first column of `M⁻¹`.
    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        let [[a, _], [b, _]] = self.links.inverse_mass_matrix(q[1]);
        [[a], [b]]
    }
}
