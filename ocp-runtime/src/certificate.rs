//! The second-order certificate of a solution: a local minimum of the cost on the dynamics,
//! or a saddle (MATH.md §9).
//!
//! The discrete optimality system is `∇S̃ = 0` for the discrete action
//! `S̃ = Σ_k L_d(y_k, y_{k+1}) − v0·λ_0 + Σ_{free i} λ_{N,i} w_i + φ(q_N, w) + νᵀψ(q_N, w)` in
//! the unknowns `λ_0`, `(q_k, λ_k)` for `0 < k < N`, the free components of `q_N`, `λ_N`,
//! the free components of the final velocity `w` and `ν` (fixed components are constants).
//! `S̃` is the Lagrangian function of the direct transcription with the control eliminated,
//! so, as for the KKT matrix of a direct method, a strict local minimum (second-order
//! sufficient conditions) has a Hessian with exactly `n_q` positive and `n_λ + n_ν` negative
//! eigenvalues and none zero: `n_q` the free `q` and `w` unknowns (with the interior control
//! points of the higher-order schemes), `n_λ` the `λ` unknowns (also with the interior ones),
//! `n_ν` the multipliers. Every further negative eigenvalue is a direction along which the
//! cost decreases to second order on the linearised dynamics.
//!
//! The inertia is computed in O(N) from the condensed step Hessians (the solver's step jets)
//! and, by Haynsworth's formula, the inertias of the interior stage Hessians.

use core::borrow::Borrow;

use crate::boundary::{EndUnknown, Final};
use crate::discretisation::{StageValues, StepJet};
use crate::inertia::{Inertia, SymmetricBand};
use crate::problem::Problem;
use crate::state::{Block, State};
use crate::system::System;

/// What the second-order test says about an extremal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Extremal {
    /// The Hessian of the discrete action has the inertia of a strict local minimum: the
    /// second-order sufficient conditions hold.
    Minimum,
    /// `descent_directions` negative eigenvalues more than a minimum has: a saddle of the
    /// cost on the dynamics (it decreases along that many independent directions).
    Saddle {
        /// The excess of negative eigenvalues.
        descent_directions: usize,
    },
    /// No conclusion: the Hessian (or a pivot block of its elimination) is singular to
    /// working precision, it has fewer negative eigenvalues than a minimum (a degenerate
    /// constraint set), or the model could not be evaluated.
    Inconclusive,
}

/// The second-order certificate of a solution.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Certificate {
    /// The verdict.
    pub extremal: Extremal,
    /// The inertia of the Hessian of the discrete action at the solution (`None` when it
    /// could not be computed).
    pub inertia: Option<Inertia>,
    /// The inertia a strict local minimum has: `(n_q, n_λ + n_ν, 0)`.
    pub minimum: Inertia,
}

impl Certificate {
    /// Whether the solution is a certified strict local minimum.
    pub fn is_minimum(&self) -> bool {
        self.extremal == Extremal::Minimum
    }

    fn from_inertia(inertia: Option<Inertia>, minimum: Inertia) -> Self {
        let extremal = match inertia {
            Some(i) if i == minimum => Extremal::Minimum,
            Some(i) if i.zero == 0 && i.negative > minimum.negative => Extremal::Saddle {
                descent_directions: i.negative - minimum.negative,
            },
            _ => Extremal::Inconclusive,
        };
        Self {
            extremal,
            inertia,
            minimum,
        }
    }
}

/// The positions of a node's unknowns, `[part][component]` (`None`: a fixed component).
type NodeUnknowns<const D: usize> = [[Option<usize>; D]; 2];

/// Where each unknown of `S̃` sits in the elimination order.
///
/// Pivot blocks `(λ_j, q_{j+1})` for `j = 0 … N−2` (coupled through `−λ̇·q̇`, nonsingular for
/// small steps even where `b` is singular), then one final block
/// `(λ_{N−1}, q_N free, λ_N, w free, ν)`.
struct Layout<const D: usize> {
    steps: usize,
    /// Rank of each free component among the free ones (`None` if fixed).
    q_end: [Option<usize>; D],
    w_end: [Option<usize>; D],
    free_q: usize,
    free_w: usize,
    multipliers: usize,
}

impl<const D: usize> Layout<D> {
    fn new(fin: &Final<D>, steps: usize, multipliers: usize) -> Self {
        let (q_free, v_free) = fin.free_components();
        let ranks = |free: [bool; D]| {
            let mut next = 0;
            free.map(|f| {
                f.then(|| {
                    next += 1;
                    next - 1
                })
            })
        };
        Self {
            steps,
            q_end: ranks(q_free),
            w_end: ranks(v_free),
            free_q: q_free.iter().filter(|&&f| f).count(),
            free_w: v_free.iter().filter(|&&f| f).count(),
            multipliers,
        }
    }

    /// Start of the final block.
    fn last(&self) -> usize {
        2 * D * (self.steps - 1)
    }

    fn size(&self) -> usize {
        self.last() + 2 * D + self.free_q + self.free_w + self.multipliers
    }

    /// Component `i` of part `part` (0 = q, 1 = λ) of node `k`, if it is an unknown.
    fn node(&self, k: usize, part: usize, i: usize) -> Option<usize> {
        let (n, last) = (self.steps, self.last());
        match (part, k) {
            (0, 0) => None,
            (0, k) if k < n => Some(2 * D * (k - 1) + D + i),
            (0, _) => self.q_end[i].map(|r| last + D + r),
            (_, k) if k + 1 < n => Some(2 * D * k + i),
            (_, k) if k + 1 == n => Some(last + i),
            _ => Some(last + D + self.free_q + i),
        }
    }

    /// The unknowns of node `k`, by part (`q`, `λ`) and component.
    fn unknowns(&self, k: usize) -> NodeUnknowns<D> {
        [0, 1].map(|part| core::array::from_fn(|i| self.node(k, part, i)))
    }

    fn end(&self, u: EndUnknown) -> Option<usize> {
        let base = self.last() + 2 * D + self.free_q;
        match u {
            EndUnknown::Q(i) => self.node(self.steps, 0, i),
            EndUnknown::Lam(i) => self.node(self.steps, 1, i),
            EndUnknown::Velocity(i) => self.w_end[i].map(|r| base + r),
            EndUnknown::Nu(j) => (j < self.multipliers).then(|| base + self.free_w + j),
        }
    }

    /// Half-bandwidth: `4d − 1` between the pair blocks, the final block's size inside it.
    fn bandwidth(&self) -> usize {
        (4 * D - 1).max(self.size() - self.last() - 1)
    }
}

/// Adds a symmetric pair of entries reported once per triangle, averaged (the step jets are
/// symmetric to round-off only).
fn add_symmetric(band: &mut SymmetricBand, i: Option<usize>, j: Option<usize>, v: f64) {
    if let (Some(i), Some(j)) = (i, j) {
        if i > j {
            band.add(i, j, 0.5 * v);
        } else if i == j {
            band.add(i, i, v);
        } else {
            band.add(j, i, 0.5 * v);
        }
    }
}

/// The Hessian of the discrete action in the nodes (the steps' interior stages condensed),
/// assembled from step jets, with storage for its elimination (allocated once per grid).
#[derive(Clone, Debug)]
pub(crate) struct ActionHessian {
    band: SymmetricBand,
}

impl ActionHessian {
    /// Storage for every final condition on a grid of `steps` steps with `multipliers`
    /// terminal multipliers.
    pub fn with_capacity<const D: usize>(steps: usize, multipliers: usize) -> Self {
        let steps = steps.max(1);
        // The largest layout: every final component free.
        let (n, bw) = (
            2 * D * (steps + 1) + 2 * D + multipliers,
            4 * D + multipliers,
        );
        Self {
            band: SymmetricBand::zeros(n, bw, 2 * D),
        }
    }

    /// The inertia a strict local minimum has in the nodes, `(n_q, n_λ + n_ν, 0)` without
    /// the interior stages.
    pub fn minimum<S: System<D, M>, const D: usize, const M: usize>(
        problem: &Problem<'_, S, D, M>,
    ) -> Inertia {
        let layout = Layout::<D>::new(&problem.fin, problem.steps, problem.multipliers());
        let n = problem.steps;
        Inertia {
            positive: (n - 1) * D + layout.free_q + layout.free_w,
            negative: (n + 1) * D + layout.multipliers,
            zero: 0,
        }
    }

    /// The inertia of `H + δE` for the step jets `jets` (of steps `0, 1, …`, in order; each
    /// is read once, so they can be made as they are read) and the end `(y_N, p⁺_N, ν)`, `E`
    /// the identity on the `q` and free final-velocity unknowns (the primal ones); `None` when
    /// a pivot block is singular, the jets are not one per step or the storage does not fit
    /// the problem.
    pub fn inertia<S: System<D, M>, const D: usize, const M: usize>(
        &mut self,
        problem: &Problem<'_, S, D, M>,
        jets: impl IntoIterator<Item = impl Borrow<StepJet<D>>>,
        end: (&State<D>, &State<D>, &[f64]),
        delta: f64,
    ) -> Option<Inertia> {
        let layout = Layout::new(&problem.fin, problem.steps, problem.multipliers());
        let band = &mut self.band;
        if !band.reset(layout.size(), layout.bandwidth(), 2 * D) {
            return None;
        }
        let mut ends = [layout.unknowns(0), layout.unknowns(1)];
        let mut steps = 0;
        for (k, jet) in jets.into_iter().take(layout.steps).enumerate() {
            if k > 0 {
                ends = [ends[1], layout.unknowns(k + 1)];
            }
            for (a, b) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                add_step_block(band, (&ends[a], &ends[b]), &jet.borrow().jac[a][b]);
            }
            steps += 1;
        }
        if steps != layout.steps {
            return None;
        }
        problem.fin.terminal_hessian(problem.model, end, |a, b, v| {
            add_symmetric(band, layout.end(a), layout.end(b), v)
        });
        let tiny = 1e3 * f64::EPSILON * band.max_abs();
        if delta != 0.0 {
            let primal = (1..=layout.steps).flat_map(|k| (0..D).map(move |i| (k, i)));
            for (k, i) in primal {
                add_symmetric(band, layout.node(k, 0, i), layout.node(k, 0, i), delta);
            }
            for i in 0..D {
                let w = layout.end(EndUnknown::Velocity(i));
                add_symmetric(band, w, w, delta);
            }
        }
        band.inertia((2 * D, layout.steps - 1), tiny).ok()
    }
}

/// Storage a certificate works in instead of allocating its own (a full-discretisation
/// workspace's Hessian).
pub(crate) struct Scratch<'s> {
    pub hessian: &'s mut Option<ActionHessian>,
}

/// The certificate of the discrete trajectory `states` (with its interior `stages`, empty for
/// the two-point schemes) and terminal multipliers `nu`, in `scratch` if given.
pub(crate) fn certify<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    (states, stages, nu): (&[State<D>], &[StageValues<D>], &[f64]),
    scratch: Option<Scratch<'_>>,
) -> Certificate {
    let n = problem.steps;
    let interior = problem.scheme.interior_points() * D * n;
    let nodes = ActionHessian::minimum(problem);
    let minimum = Inertia {
        positive: nodes.positive + interior,
        negative: nodes.negative + interior,
        zero: 0,
    };
    let mut hessian = None;
    let scratch = scratch.unwrap_or(Scratch {
        hessian: &mut hessian,
    });
    let inertia = (states.len() == n + 1)
        .then(|| hessian_inertia(problem, (states, stages, nu), scratch))
        .flatten();
    Certificate::from_inertia(inertia, minimum)
}

/// The inertia of the uncondensed Hessian of `S̃`, or `None` (singular, or a model error):
/// the condensed one plus the interior stages' (Haynsworth). Each step jet is made as the
/// Hessian is assembled (none is stored), the last one first as well, for `p⁺_N`.
fn hessian_inertia<S: System<D, M>, const D: usize, const M: usize>(
    problem: &Problem<'_, S, D, M>,
    (states, stages, nu): (&[State<D>], &[StageValues<D>], &[f64]),
    scratch: Scratch<'_>,
) -> Option<Inertia> {
    let disc = problem.discretisation();
    // Step k's condensed jet, with its interior stages' inertia.
    let step_jet = |k: usize| {
        let (y0, y1) = (&states[k], &states[k + 1]);
        let mut st = stages.get(k).copied().unwrap_or_default();
        let step = disc.at_step(k);
        let jet = step.step_jet_from(y0, y1, &mut st).ok()?;
        Some((jet, step.interior_inertia(y0, y1, &st).ok()??))
    };
    let last = step_jet(problem.steps.checked_sub(1)?)?.0.d2;
    let end = (&states[problem.steps], &last, nu);
    let hessian = (scratch.hessian).get_or_insert_with(|| {
        ActionHessian::with_capacity::<D>(problem.steps, problem.multipliers())
    });
    let mut stage_inertia = Inertia::default();
    let jets = (0..problem.steps).map_while(|k| {
        let (jet, inertia) = step_jet(k)?;
        stage_inertia += inertia;
        Some(jet)
    });
    // Jets missing after a model error make it `None`.
    let condensed = hessian.inertia(problem, jets, end, 0.0)?;
    Some(condensed + stage_inertia)
}

/// Adds the step Hessian block `∂²L_d/∂y_a∂y_b` with the unknowns of nodes `a` and `b`.
fn add_step_block<const D: usize>(
    band: &mut SymmetricBand,
    (rows, cols): (&NodeUnknowns<D>, &NodeUnknowns<D>),
    block: &Block<D>,
) {
    // In the order of `Block::entries`, the unknown of a row looked up once.
    for (r, row_unknowns) in rows.iter().enumerate() {
        for (c, col_unknowns) in cols.iter().enumerate() {
            let m = &block.0[r][c];
            for (i, row) in row_unknowns.iter().enumerate() {
                let Some(row) = *row else { continue };
                for (j, col) in col_unknowns.iter().enumerate() {
                    add_symmetric(band, Some(row), *col, m[(i, j)]);
                }
            }
        }
    }
}
