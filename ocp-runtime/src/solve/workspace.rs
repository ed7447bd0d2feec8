//! Workspaces: the memory of a driver, allocated once for a problem's shape and reused by
//! every solve in it, with the one test of whether a workspace fits a problem.

use crate::engine::{IterationReport, NewtonOptions, SolveReport};
use crate::error::SolveError;
use crate::guess::Guess;
use crate::problem::Problem;
#[cfg(feature = "alloc")]
use crate::solution::Solution;
use crate::system::System;

/// The memory of one driver for the solves of problems of one shape, allocated once:
/// [`FullDiscretisation`](crate::FullDiscretisation) (Newton on every node, banded LU),
/// [`SingleShooting`](crate::SingleShooting) (fixed size, no heap) and
/// [`MultipleShooting`](crate::MultipleShooting). [`Solver::solve_in`](crate::Solver::solve_in)
/// solves in any of them without allocating.
///
/// ```
/// use ocp::models::DoubleIntegrator;
/// use ocp::{Final, FullDiscretisation, Problem, Scheme, Workspace};
///
/// let model = DoubleIntegrator { weight: 0.0, q_target: [0.0], v_target: [0.0] };
/// let problem = Problem::new(&model, 1.0, 40).initial([0.0], [0.0]).final_conditions(Final::fixed([1.0], [0.0]));
/// let mut ws = FullDiscretisation::new(&problem);
/// let report = problem.solver().solve_in(&mut ws)?;
/// assert!(report.residual <= 1e-12);
/// // Another grid or another number of stages does not fit.
/// assert!(ws.fits(&problem.scheme(Scheme::Gauss3)).is_err());
/// # Ok::<(), ocp::SolveError>(())
/// ```
pub trait Workspace<const D: usize>: sealed::Driven<D> {
    /// Whether the workspace was made for problems like `problem` (its grid, its scheme's
    /// interior stages, its terminal multipliers; what matters to the driver).
    ///
    /// # Errors
    /// [`SolveError::InvalidProblem`] saying what differs.
    fn fits<S: System<D, M>, const M: usize>(
        &self,
        problem: &Problem<'_, S, D, M>,
    ) -> Result<(), SolveError> {
        self.layout_fits(&Layout::of(problem))
            .map_err(|reason| SolveError::InvalidProblem { reason })
    }
}

impl<const D: usize, W: sealed::Driven<D>> Workspace<D> for W {}

/// The sizes of a problem a workspace is allocated for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Grid intervals `N`.
    pub steps: usize,
    /// Terminal multipliers `ν`.
    pub multipliers: usize,
    /// Interior control points per step of the scheme.
    pub interior_points: usize,
}

impl Layout {
    /// The layout of `problem`; a grid of more than [`MAX_STEPS`](crate::MAX_STEPS) steps
    /// (an invalid problem) is laid out as one step, so that making its workspace allocates
    /// almost nothing and every solve in it reports the invalid problem.
    pub fn of<S: System<D, M>, const D: usize, const M: usize>(
        problem: &Problem<'_, S, D, M>,
    ) -> Self {
        let steps = problem.steps();
        Self {
            steps: if steps > crate::MAX_STEPS { 1 } else { steps },
            multipliers: problem.multipliers(),
            interior_points: problem.scheme.interior_points(),
        }
    }

    /// Whether a workspace made for `self` can hold the problems of `other`, comparing the
    /// grid only where the driver stores the grid.
    pub(crate) fn holds(&self, other: &Layout, grid: bool) -> Result<(), &'static str> {
        if grid && self.steps != other.steps {
            Err("the workspace was made for another grid")
        } else if self.multipliers != other.multipliers {
            Err("the workspace was made for another number of terminal multipliers")
        } else if grid && self.interior_points != other.interior_points {
            Err("the workspace was made for a scheme with another number of stages")
        } else {
            Ok(())
        }
    }
}

pub(crate) mod sealed {
    use super::*;

    /// What the solve entry points need of a workspace; implemented by the drivers.
    pub trait Driven<const D: usize> {
        /// Why the workspace cannot hold a problem of `layout`, if it cannot.
        fn layout_fits(&self, layout: &Layout) -> Result<(), &'static str>;

        /// Whether the workspace holds an iterate (a start or a solve) to warm-start from.
        fn holds_iterate(&self) -> bool;

        /// Whether the driver takes inertia-controlled steps.
        fn has_inertia_control(&self) -> bool {
            false
        }

        /// Whether the driver solves on a grid of given node times (not only uniform ones).
        fn takes_node_times(&self) -> bool {
            false
        }

        /// Puts the start of `guess` for `problem` in place.
        fn start_from<S: System<D, M>, const M: usize>(
            &mut self,
            problem: &Problem<'_, S, D, M>,
            guess: &Guess<'_, D, M>,
        );

        /// Runs the Newton engine from what the workspace holds.
        fn run<'o, S: System<D, M>, const M: usize>(
            &mut self,
            problem: &Problem<'_, S, D, M>,
            options: &NewtonOptions,
            observer: Option<&mut (dyn FnMut(&IterationReport) + Send + 'o)>,
        ) -> Result<SolveReport, SolveError>;

        /// The solution of `problem` that the workspace holds after the solve of `report`.
        #[cfg(feature = "alloc")]
        fn solution<S: System<D, M>, const M: usize>(
            &mut self,
            problem: &Problem<'_, S, D, M>,
            report: &SolveReport,
        ) -> Result<Solution<D, M>, SolveError>;
    }
}
