//! # ocp
//!
//! Optimal control of control-affine mechanical systems
//! `q̈ = f(q, q̇) + ρ(q) u` with cost `φ(q(T), q̇(T)) + ∫ ½ uᵀ g(q) u dt`, through the *new
//! Lagrangian* `L(q, λ, q̇, λ̇) = −λ̇·q̇ − λ·f(q, q̇) − ½ λᵀ ρ g⁻¹ ρᵀ λ` whose Euler–Lagrange
//! equations are the necessary conditions of Pontryagin's principle, discretised by
//! variational (symplectic, momentum-preserving) integrators.
//!
//! A model is ordinary Rust under [`ocp_system`]; the macro checks it at compile time and
//! implements [`System`] for it with allocation-free, monomorphised derivative code.
//!
//! ```
//! use ocp::prelude::*;
//!
//! /// Planar low-thrust transfer in polar coordinates q = (r, φ).
//! pub struct OrbitPolar { pub mu: f64 }
//!
//! #[ocp_system]
//! impl OrbitPolar {
//!     fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
//!         let [r, _phi] = q;
//!         let [rd, phid] = v;
//!         [r * phid * phid - self.mu / (r * r), -2.0 * rd * phid / r]
//!     }
//!     fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
//!         [[S::zero()], [q[0].recip()]]
//!     }
//!     #[symmetry]
//!     fn rotation<S: Scalar>(&self, _q: [S; 2]) -> [S; 2] {
//!         [S::zero(), S::one()]
//!     }
//! }
//!
//! let model = OrbitPolar { mu: 1.0 };
//! let y = State::new(Vector::from([1.0, 0.0]), Vector::from([0.1, 0.2]));
//! let ydot = State::new(Vector::from([0.0, 1.0]), Vector::from([0.3, -0.1]));
//! let ydd = model.euler_lagrange(&y, &ydot).unwrap();
//! assert!((ydd.q[1] - 0.2).abs() < 1e-15); // φ̈ = −2ṙφ̇/r + λ_φ/r²
//! ```

#![cfg_attr(not(feature = "std"), no_std)]

extern crate self as ocp;

pub use ocp_macros::ocp_system;
pub use ocp_runtime::*;

pub mod models;

/// Everything a model file needs: `use ocp::prelude::*;`.
pub mod prelude {
    pub use ocp_macros::ocp_system;
    pub use ocp_runtime::Scheme;
    #[cfg(feature = "alloc")]
    pub use ocp_runtime::Solution;
    pub use ocp_runtime::{
        Final, Guess, ModelError, Problem, Scalar, Solve, SolveError, State, System, Vector,
    };
}

/// The README's code blocks, compiled and run as doctests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
