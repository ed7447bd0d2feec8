//! Runtime of `ocp`: the model trait that `#[ocp_system]` implements, the discrete
//! Lagrangians, boundary conditions and solvers for optimal control problems of
//! control-affine mechanical systems with a quadratic running cost.
//!
//! See the `ocp` crate for the user-facing documentation.

#![deny(missing_docs)]

pub mod band;
pub mod boundary;
pub mod continuation;
pub mod dense;
pub mod error;
pub mod flow;
pub mod jet;
pub mod newton;
pub mod problem;
pub mod scalar;
pub mod scheme;
pub mod shooting;
pub mod solution;
pub mod state;
pub mod system;

pub use boundary::{Condition, Final};
pub use continuation::{ContinuationError, ContinuationOptions, Stage, continuation};
pub use error::{ModelError, SolveError};
pub use flow::{Flow, FlowOptions, FlowStep, Sensitivity};
pub use newton::Workspace;
pub use problem::{Guess, IterationReport, NewtonOptions, Problem, SolveReport};
pub use scalar::{IntoScalar, Scalar};
pub use scheme::Scheme;
pub use shooting::{MultipleShooting, SingleShooting};
pub use solution::Solution;
pub use state::{Block, Matrix, State, Vector};
pub use system::System;

#[doc(hidden)]
pub mod __private {
    pub use crate::jet::*;
    pub use crate::scalar::lift;
    pub use nalgebra::{SMatrix, SVector};
    pub use num_dual::{Dual2SVec64, DualSVec64};
}
