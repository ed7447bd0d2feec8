//! Where Newton starts: the initial guess of a solve, and the starting points every driver
//! derives from it.

use crate::problem::Problem;
#[cfg(feature = "alloc")]
use crate::solution::Solution;
use crate::state::{State, Vector};
use crate::system::System;

/// Where Newton's method starts.
#[derive(Clone, Default)]
pub enum Guess<'a, const D: usize, const M: usize> {
    /// `q(t)` the cubic Hermite interpolant of the initial state and the final one (fixed
    /// final components; the ballistic extrapolation `q0 + v0 t` for free ones), `λ = 0`
    /// (no control: near the answer when little control is needed, as in the orbit
    /// transfers).
    #[default]
    Interpolate,
    /// The interpolant of [`Guess::Interpolate`] with `λ` from inverse dynamics on it: the
    /// minimum-norm costate whose control `u = g⁻¹ρᵀλ` best reproduces `q̈ − f(q, q̇)` (near
    /// the answer when the interpolant is a plausible motion, as in swing-ups).
    InverseDynamics,
    /// A path of the configuration alone, `t ↦ q(t)` on `[0, T]` (the fixed ends are the
    /// problem's): `λ` from inverse dynamics on it, as for [`Guess::Interpolate`].
    /// [`Guess::path`] makes one from a closure.
    Path(PathFn<'a, D>),
    /// A user trajectory `y_0 … y_N` (`N + 1` finite states `(q, λ)`).
    #[cfg(feature = "alloc")]
    States(alloc::vec::Vec<State<D>>),
    /// A previous solution (of any grid and horizon; resampled linearly in normalised time
    /// `t/T`), with its multipliers.
    #[cfg(feature = "alloc")]
    Solution(&'a Solution<D, M>),
    /// A previous solution, owned (`Guess::from(solution)`): the same warm start as
    /// [`Guess::Solution`] without a borrow to keep alive, e.g. for a solve set up in a helper
    /// function or kept next to its problem.
    #[cfg(feature = "alloc")]
    Owned(alloc::boxed::Box<Solution<D, M>>),
    /// (Keeps the parameters used in builds without `alloc`; cannot be constructed.)
    #[cfg(not(feature = "alloc"))]
    #[doc(hidden)]
    Unreachable(
        core::convert::Infallible,
        core::marker::PhantomData<&'a [State<D>; M]>,
    ),
}

#[cfg(feature = "alloc")]
impl<const D: usize, const M: usize> From<Solution<D, M>> for Guess<'_, D, M> {
    fn from(solution: Solution<D, M>) -> Self {
        Guess::Owned(alloc::boxed::Box::new(solution))
    }
}

impl<const D: usize, const M: usize> core::fmt::Debug for Guess<'_, D, M> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Guess::Interpolate => f.write_str("Interpolate"),
            Guess::InverseDynamics => f.write_str("InverseDynamics"),
            Guess::Path(_) => f.write_str("Path(..)"),
            #[cfg(feature = "alloc")]
            Guess::States(states) => write!(f, "States({} states)", states.len()),
            #[cfg(feature = "alloc")]
            Guess::Solution(sol) => write!(f, "Solution({} steps)", sol.steps()),
            #[cfg(feature = "alloc")]
            Guess::Owned(sol) => write!(f, "Owned({} steps)", sol.steps()),
            #[cfg(not(feature = "alloc"))]
            Guess::Unreachable(never, _) => match *never {},
        }
    }
}

impl<'a, const D: usize, const M: usize> Guess<'a, D, M> {
    /// The guess of a path of the configuration alone ([`Guess::Path`]):
    ///
    /// ```
    /// use ocp::models::DoubleIntegrator;
    /// use ocp::{Final, Guess, Problem};
    ///
    /// let model = DoubleIntegrator { weight: 0.0, q_target: [0.0], v_target: [0.0] };
    /// let path = |t: f64| [t * t * (3.0 - 2.0 * t)];
    /// let sol = Problem::new(&model, 1.0, 50)
    ///     .initial([0.0], [0.0])
    ///     .final_conditions(Final::fixed([1.0], [0.0]))
    ///     .solver()
    ///     .initial_guess(Guess::path(&path))
    ///     .solve()?;
    /// assert!((sol.cost() - 6.0).abs() < 1e-2);
    /// # Ok::<(), ocp::SolveError>(())
    /// ```
    pub fn path(path: PathFn<'a, D>) -> Self {
        Guess::Path(path)
    }

    /// What is wrong with the guess for a grid of `steps` intervals with node times
    /// `node_time(k)`, if anything (a path is evaluated at the node times: a NaN there is a
    /// bad guess, not a non-finite residual of the solve).
    #[cfg_attr(not(feature = "alloc"), allow(unused_variables))]
    pub(crate) fn check(
        &self,
        steps: usize,
        node_time: impl Fn(usize) -> f64,
    ) -> Result<(), &'static str> {
        match self {
            Guess::Path(path) => {
                let node = |k: usize| path(node_time(k));
                let finite = (0..=steps).all(|k| node(k).iter().all(|x| x.is_finite()));
                if finite {
                    Ok(())
                } else {
                    Err("the path guess is not finite at some node time t_k")
                }
            }
            #[cfg(feature = "alloc")]
            Guess::States(states) if states.len() != steps + 1 => {
                Err("a guess of states needs N + 1 states")
            }
            #[cfg(feature = "alloc")]
            Guess::States(states) if !states.iter().all(State::is_finite) => {
                Err("the guess is not finite")
            }
            _ => match self.solution() {
                #[cfg(feature = "alloc")]
                Some(sol) if sol.states.len() < 2 => Err("the guess solution is empty"),
                _ => Ok(()),
            },
        }
    }

    /// Node `k` of the guess on the problem's grid.
    pub(crate) fn state<S: System<D, M>>(
        &self,
        problem: &Problem<'_, S, D, M>,
        k: usize,
    ) -> State<D> {
        match self {
            #[cfg(feature = "alloc")]
            Guess::States(states) => states[k],
            #[cfg(feature = "alloc")]
            Guess::Solution(sol) => sol.state_at_fraction(problem.node_time(k) / problem.horizon),
            #[cfg(feature = "alloc")]
            Guess::Owned(sol) => sol.state_at_fraction(problem.node_time(k) / problem.horizon),
            Guess::Interpolate => interpolated_state(problem, k, false),
            Guess::InverseDynamics => interpolated_state(problem, k, true),
            Guess::Path(path) => path_state(problem, *path, k),
            #[cfg(not(feature = "alloc"))]
            Guess::Unreachable(never, _) => match *never {},
        }
    }

    /// The previous solution of a warm start ([`Guess::Solution`], [`Guess::Owned`]).
    #[cfg(feature = "alloc")]
    pub fn solution(&self) -> Option<&Solution<D, M>> {
        match self {
            Guess::Solution(sol) => Some(sol),
            Guess::Owned(sol) => Some(sol),
            _ => None,
        }
    }

    /// No solution without `alloc`.
    #[cfg(not(feature = "alloc"))]
    pub(crate) fn solution(&self) -> Option<&()> {
        None
    }

    /// Terminal multipliers of the guess (zero unless it is a solution).
    pub(crate) fn multipliers(&self, nu: &mut [f64]) {
        nu.fill(0.0);
        #[cfg(feature = "alloc")]
        if let Some(sol) = self.solution() {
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
        // A solution's own start where it has one (its fields are public: its momenta may
        // have been cleared); else as for any guess.
        #[cfg(feature = "alloc")]
        if let (Some(sol), 0) = (self.solution(), k) {
            if let (Some(y), Some(p)) = (sol.states.first(), sol.momenta.first()) {
                return problem.initial.start(&y.lam, &p.q);
            }
        }
        let (mut y0, y1) = (self.state(problem, k), self.state(problem, k + 1));
        if k == 0 {
            y0.q = problem.initial.q0;
        }
        let p = problem
            .discretisation()
            .at_step(k)
            .legendre_minus(&y0, &y1)
            .unwrap_or_else(|_| State::zeros());
        if k == 0 {
            problem.initial.start(&y0.lam, &p.q)
        } else {
            (y0, p)
        }
    }
}

/// A path `t ↦ q(t)` given by the caller ([`Guess::Path`]).
pub type PathFn<'a, const D: usize> = &'a (dyn Fn(f64) -> [f64; D] + Sync);

/// Node `k` of [`Guess::Interpolate`]: `q` the cubic Hermite interpolant of `(q0, v0)` and
/// the final values (fixed components; `q0 + v0 T`, `v0` for free ones), `λ = 0` or, with
/// `costate` ([`Guess::InverseDynamics`]), from inverse dynamics on it.
pub(crate) fn interpolated_state<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    k: usize,
    costate: bool,
) -> State<D> {
    let (q0, v0) = (problem.initial.q0, problem.initial.v0);
    let t_end = problem.horizon;
    let ballistic = q0 + v0 * t_end;
    let (q1, v1) = problem.fin.guess(&ballistic, &v0);
    let s = problem.node_time(k) / t_end;
    // The Hermite basis and its first two derivatives in s.
    let h = [
        [
            (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s),
            6.0 * s * s - 6.0 * s,
            12.0 * s - 6.0,
        ],
        [
            s * (1.0 - s) * (1.0 - s),
            3.0 * s * s - 4.0 * s + 1.0,
            6.0 * s - 4.0,
        ],
        [
            s * s * (3.0 - 2.0 * s),
            6.0 * s - 6.0 * s * s,
            6.0 - 12.0 * s,
        ],
        [s * s * (s - 1.0), 3.0 * s * s - 2.0 * s, 6.0 * s - 2.0],
    ];
    let derivative = |order: usize| {
        let scale = [1.0, 1.0 / t_end, 1.0 / (t_end * t_end)][order];
        (q0 * h[0][order] + v0 * (h[1][order] * t_end) + q1 * h[2][order]).scale(scale)
            + v1 * (h[3][order] * t_end * scale)
    };
    let (q, v, a) = (derivative(0), derivative(1), derivative(2));
    let lam = if costate {
        let model = problem.model.at_time(problem.node_time(k));
        inverse_dynamics_costate(&model, &q, &v, &a)
    } else {
        Vector::zeros()
    };
    State::new(q, lam)
}

/// Node `k` of [`Guess::Path`]: `q(t_k)`, `λ` from inverse dynamics with `q̇`, `q̈` by central
/// differences of the path.
fn path_state<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    path: PathFn<'_, D>,
    k: usize,
) -> State<D> {
    let t = problem.node_time(k);
    // Differences of step δ: truncation O(δ²), rounding O(ε/δ²) in q̈.
    let delta = 1e-4 * problem.horizon;
    let at = |t: f64| Vector::<D>::from(path(t));
    let q = at(t);
    // Second-order stencils inside [0, T], where the path is defined: one-sided at the ends
    // (the sign of the step mirrors the forward one at T).
    let (v, a) = if t - delta >= 0.0 && t + delta <= problem.horizon {
        let (before, after) = (at(t - delta), at(t + delta));
        let v = (after - before) / (2.0 * delta);
        (v, (after - 2.0 * q + before) / (delta * delta))
    } else {
        let e = if t - delta < 0.0 { delta } else { -delta };
        let (q1, q2, q3) = (at(t + e), at(t + 2.0 * e), at(t + 3.0 * e));
        let v = (q1 * 4.0 - q * 3.0 - q2) / (2.0 * e);
        (v, (q * 2.0 - q1 * 5.0 + q2 * 4.0 - q3) / (e * e))
    };
    State::new(
        q,
        inverse_dynamics_costate(&problem.model.at_time(t), &q, &v, &a),
    )
}

/// The costate that makes the optimal control reproduce an acceleration as far as the
/// actuators can: `u = ρ⁺(q̈ − f(q, q̇))` (least squares), and `λ` the minimum-norm solution of
/// `ρᵀλ = g u`, i.e. `λ = ρ(ρᵀρ)⁻¹ g u` (then `bλ = ρu`, the part of `q̈ − f` the controls
/// reach). Zero where `ρᵀρ` is singular or the model gives no finite value.
pub(crate) fn inverse_dynamics_costate<S: System<D, M>, const D: usize, const M: usize>(
    model: &S,
    q: &Vector<D>,
    v: &Vector<D>,
    a: &Vector<D>,
) -> Vector<D> {
    let rho = model.anchor(q);
    let Some(gram) = (rho.transpose() * rho).cholesky() else {
        return Vector::zeros();
    };
    let u = gram.solve(&(rho.transpose() * (a - model.drift(q, v))));
    let lam = rho * gram.solve(&(model.metric(q) * u));
    if lam.iter().all(|x| x.is_finite()) {
        lam
    } else {
        Vector::zeros()
    }
}
