//! Where Newton starts: the initial guess of a solve, and the starting points every driver
//! derives from it.

use crate::problem::Problem;
#[cfg(feature = "alloc")]
use crate::solution::Solution;
use crate::state::{State, Vector};
use crate::system::System;

/// Where Newton's method starts.
#[derive(Clone, Debug, Default)]
pub enum Guess<'a, const D: usize, const M: usize> {
    /// `q(t)` the cubic Hermite interpolant of the initial state and the final one (fixed
    /// final components; the ballistic extrapolation `q0 + v0 t` for free ones), `λ = 0`.
    #[default]
    Interpolate,
    /// A user trajectory `y_0 … y_N` (`N + 1` finite states `(q, λ)`).
    #[cfg(feature = "alloc")]
    States(alloc::vec::Vec<State<D>>),
    /// A previous solution (of any grid and horizon; resampled linearly in normalised time
    /// `t/T`), with its multipliers.
    #[cfg(feature = "alloc")]
    Solution(&'a Solution<D, M>),
    /// Whatever the workspace holds (the previous solve in it): the warm start of repeated
    /// solves, allocation-free.
    Current,
    /// (Keeps the parameters used in builds without `alloc`; cannot be constructed.)
    #[cfg(not(feature = "alloc"))]
    #[doc(hidden)]
    Unreachable(
        core::convert::Infallible,
        core::marker::PhantomData<&'a [State<D>; M]>,
    ),
}

impl<const D: usize, const M: usize> Guess<'_, D, M> {
    /// What is wrong with the guess for a grid of `steps` intervals, if anything.
    #[cfg_attr(not(feature = "alloc"), allow(unused_variables))]
    pub(crate) fn check(&self, steps: usize) -> Result<(), &'static str> {
        match self {
            #[cfg(feature = "alloc")]
            Guess::States(states) if states.len() != steps + 1 => {
                Err("a guess of states needs N + 1 states")
            }
            #[cfg(feature = "alloc")]
            Guess::States(states) if !states.iter().all(State::is_finite) => {
                Err("the guess is not finite")
            }
            #[cfg(feature = "alloc")]
            Guess::Solution(sol) if sol.states.len() < 2 => Err("the guess solution is empty"),
            _ => Ok(()),
        }
    }

    /// Node `k` of the guess on the problem's grid (for [`Guess::Current`]: of the
    /// interpolant).
    pub(crate) fn state<S: System<D, M>>(
        &self,
        problem: &Problem<'_, S, D, M>,
        k: usize,
    ) -> State<D> {
        match self {
            #[cfg(feature = "alloc")]
            Guess::States(states) => states[k],
            #[cfg(feature = "alloc")]
            Guess::Solution(sol) => sol.state_at_fraction(k as f64 / problem.steps as f64),
            Guess::Interpolate | Guess::Current => interpolated_state(problem, k),
            #[cfg(not(feature = "alloc"))]
            Guess::Unreachable(never, _) => match *never {},
        }
    }

    /// Terminal multipliers of the guess (zero unless it is a solution).
    pub(crate) fn multipliers(&self, nu: &mut [f64]) {
        nu.fill(0.0);
        #[cfg(feature = "alloc")]
        if let Guess::Solution(sol) = self {
            let m = nu.len().min(sol.multipliers.len());
            nu[..m].copy_from_slice(&sol.multipliers[..m]);
        }
    }

    /// `(y, p)` at node `k` of the guess, `p = p⁻_k` of the guess's step from `k` (zero where
    /// the model cannot be evaluated on the guess); at `k = 0` on the initial state.
    pub(crate) fn phase<S: System<D, M>>(
        &self,
        problem: &Problem<'_, S, D, M>,
        k: usize,
    ) -> (State<D>, State<D>) {
        #[cfg(feature = "alloc")]
        if let (Guess::Solution(sol), 0) = (self, k) {
            return problem.initial.start(&sol.states[0].lam, &sol.momenta[0].q);
        }
        let (mut y0, y1) = (self.state(problem, k), self.state(problem, k + 1));
        if k == 0 {
            y0.q = problem.initial.q0;
        }
        let p = problem
            .discretisation()
            .legendre_minus(&y0, &y1)
            .unwrap_or_else(|_| State::zeros());
        if k == 0 {
            problem.initial.start(&y0.lam, &p.q)
        } else {
            (y0, p)
        }
    }
}

/// Node `k` of [`Guess::Interpolate`]: `q` the cubic Hermite interpolant of `(q0, v0)` and
/// the final values (fixed components; `q0 + v0 T`, `v0` for free ones), `λ = 0`.
pub(crate) fn interpolated_state<S, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    k: usize,
) -> State<D> {
    let (q0, v0) = (problem.initial.q0, problem.initial.v0);
    let t_end = problem.horizon;
    let ballistic = q0 + v0 * t_end;
    let (q1, v1) = problem.fin.guess(&ballistic, &v0);
    let s = k as f64 / problem.steps as f64;
    let h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
    let h10 = s * (1.0 - s) * (1.0 - s);
    let h01 = s * s * (3.0 - 2.0 * s);
    let h11 = s * s * (s - 1.0);
    let q = q0 * h00 + v0 * (h10 * t_end) + q1 * h01 + v1 * (h11 * t_end);
    State::new(q, Vector::zeros())
}
