//! Runtime of `ocp`: the model trait that `#[ocp_system]` implements, the discrete
//! Lagrangians, boundary conditions and solvers for optimal control problems of
//! control-affine mechanical systems with a quadratic running cost.
//!
//! See the `ocp` crate for the user-facing documentation.

#![deny(missing_docs)]
#![cfg_attr(not(feature = "std"), no_std)]

#[cfg(feature = "alloc")]
extern crate alloc;

#[cfg(feature = "alloc")]
pub mod band;
pub mod boundary;
#[cfg(feature = "alloc")]
pub mod continuation;
pub mod dense;
pub mod dual;
pub mod error;
pub mod flow;
pub mod jet;
#[cfg(feature = "alloc")]
pub mod newton;
pub mod problem;
pub mod scalar;
pub mod scheme;
pub mod shooting;
#[cfg(feature = "alloc")]
pub mod solution;
pub mod state;
pub mod system;

pub use boundary::{Condition, Final};
#[cfg(feature = "alloc")]
pub use continuation::{ContinuationError, ContinuationOptions, Stage, continuation};
pub use error::{ModelError, SolveError};
pub use flow::{Flow, FlowOptions, FlowStep, Sensitivity};
#[cfg(feature = "alloc")]
pub use newton::Workspace;
pub use problem::{Guess, IterationReport, NewtonOptions, Problem, SolveReport};
pub use scalar::{IntoScalar, Scalar};
pub use scheme::Scheme;
#[cfg(feature = "alloc")]
pub use shooting::MultipleShooting;
pub use shooting::SingleShooting;
#[cfg(feature = "alloc")]
pub use solution::Solution;
pub use state::{Block, Matrix, State, Vector};
pub use system::System;

#[doc(hidden)]
pub mod __private {
    pub use crate::jet::*;
    pub use crate::scalar::lift;
    pub use crate::scalar::{Dual2SVec64, DualSVec64};
    pub use nalgebra::{SMatrix, SVector};
}
