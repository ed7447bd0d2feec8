//! Error bars from a second and a third grid: the solution on `N` steps against the same
//! problem on `N/2` and `N/4` (warm-started from it), Richardson's estimate with the order the
//! three grids show.

use alloc::vec::Vec;

use crate::guess::Guess;
use crate::solution::Solution;
use crate::system::System;

use super::Solver;

/// The estimated discretisation errors of a [`Solution`] ([`Solver::error_estimate`]): how far
/// its values are from those of the continuous problem. Each is Richardson's estimate
/// `|x_N − x_{N/2}| / (2^p − 1)` with the order `p` the grids `N/4, N/2, N` show for that
/// value (`log₂` of the ratio of its successive differences) kept within `[p₀, p₀ + 2]` of
/// the nominal order `p₀` (the scheme's; for the control that of the dense output, at most
/// the degree of the step polynomial plus one), or within `[1, p₀]` where a bounded control
/// switches (the order falls to about 2 there).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorEstimate {
    /// Of the cost `J`.
    pub cost: f64,
    /// Of the final state: the largest over the components of `q_N` and `v_N`.
    pub final_state: f64,
    /// Of the control `u_at(t)`: the largest over [`control_samples`].
    pub control: f64,
    /// The order used for `J`.
    pub cost_order: f64,
    /// The coarser grids solved for the estimate (`N/2`, `N/4`).
    pub grids: [usize; 2],
}

/// The smallest grid that has an estimate: `N/4` keeps 4 steps (on 2 the differences are
/// rarely in their asymptotic ratio: lobatto3 on the polar transfer at N = 8 overestimates 20×).
const SMALLEST: usize = 16;

impl<S: System<D, M>, const D: usize, const M: usize> Solver<'_, S, D, M> {
    /// The estimate of `sol` (a solution of this solver's problem on its uniform grid);
    /// `None` under 16 steps, on a grid of given nodes, or where a coarser grid fails.
    pub(crate) fn estimate_error(&mut self, sol: &Solution<D, M>) -> Option<ErrorEstimate> {
        let n = self.problem.steps;
        if n < SMALLEST || !self.problem.is_uniform() || sol.steps() != n {
            return None;
        }
        let grids = [n / 2, n / 4];
        let half = self.coarse(sol, grids[0])?;
        let quarter = self.coarse(&half, grids[1])?;
        let order = f64::from(self.problem.scheme.order());
        // The scheme's order holds asymptotically on smooth solutions, and three grids down to
        // N/4 are often not yet asymptotic (lobatto4 at N = 16 on the polar transfer: the
        // observed order of φ_N gives 12× the true error). A switch of a bounded control
        // inside a step lowers the order to about 2 (MATH.md §13): there the grids' own.
        let observed = !sol.switching_times().is_empty();
        // The refinement ratio (2 for even N, a little more for odd).
        let ratio = n as f64 / grids[0] as f64;
        let estimate = |values: &dyn Fn(&Solution<D, M>) -> Vec<f64>, order: f64| {
            let (fine, mid, coarse) = (values(sol), values(&half), values(&quarter));
            let gap = |a: &[f64], b: &[f64]| {
                a.iter()
                    .zip(b)
                    .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
            };
            richardson(
                gap(&fine, &mid),
                gap(&mid, &coarse),
                (order, ratio),
                observed,
            )
        };
        let (cost, cost_order) = estimate(&|s| alloc::vec![s.cost()], order);
        let (final_state, _) = estimate(
            &|s| {
                let last = s.steps();
                s.q(last).iter().chain(s.v(last).iter()).copied().collect()
            },
            order,
        );
        // The control as `u_at` gives it, between the nodes too: the step polynomial of
        // degree s, accurate to O(h^{s+1}) where the scheme's order is higher.
        let times = control_samples(sol.horizon, n);
        let dense = order.min((self.problem.scheme.degree() + 1) as f64);
        let (control, _) = estimate(
            &|s| {
                times
                    .iter()
                    .flat_map(|&t| s.u_at(t).iter().copied().collect::<Vec<_>>())
                    .collect()
            },
            dense,
        );
        Some(ErrorEstimate {
            cost,
            final_state,
            control,
            cost_order,
            grids,
        })
    }

    /// The problem on the uniform grid of `steps` steps, warm-started from `from`.
    fn coarse(&mut self, from: &Solution<D, M>, steps: usize) -> Option<Solution<D, M>> {
        let mut attempt = self.attempt(Guess::Solution(from), self.options.inertia_control);
        attempt.problem = attempt.problem.with_steps(steps);
        attempt.solve_from_guess().ok()
    }
}

/// The times where [`ErrorEstimate::control`] measures the control on a grid of `steps`
/// steps over `horizon`: four per step, `(k + (j + ½)/4) h`.
pub fn control_samples(horizon: f64, steps: usize) -> Vec<f64> {
    (0..4 * steps)
        .map(|i| horizon * ((i as f64 + 0.5) / (4 * steps) as f64))
        .collect()
}

/// Richardson's estimate of the error of the finest of three values from the differences
/// `fine = |x_N − x_{N/2}|` and `coarse = |x_{N/2} − x_{N/4}|` on grids refined by `ratio`,
/// with the `nominal` order or (`observed`) the order they show: `(estimate, order)`.
fn richardson(fine: f64, coarse: f64, (nominal, ratio): (f64, f64), observed: bool) -> (f64, f64) {
    let order = if fine > 0.0 && coarse > fine {
        let shown = libm::log(coarse / fine) / libm::log(ratio);
        if observed {
            shown.clamp(1.0, nominal)
        } else {
            // On coarse grids the high-order members converge faster than their order
            // (gauss4 on the polar transfer from N = 8 to 16): the data may raise it.
            shown.clamp(nominal, nominal + 2.0)
        }
    } else {
        nominal
    };
    (fine / (libm::pow(ratio, order) - 1.0), order)
}
