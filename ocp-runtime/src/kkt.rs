//! The Newton system of the full discretisation and the seam to its factorisation.
//!
//! Unknowns `x = (y_0, …, y_N, ν)`; rows, in this order (banded with `kl = ku = 4d − 1 + k`):
//!
//! ```text
//! rows 0 .. 2d            q_0 − q0,  p⁻_{λ,0} + v0                       (y_0, y_1)
//! rows 2dk .. 2d(k+1)     D2 L_d(y_{k−1}, y_k) + D1 L_d(y_k, y_{k+1})   (y_{k−1}, y_k, y_{k+1})
//! rows 2dN .. 2d(N+1)+k   final rows (boundary module)                 (y_{N−1}, y_N, ν)
//! ```
//!
//! [`Kkt`] is the matrix as the blocks the discretisation and the boundary conditions
//! produced; a [`KktSolver`] factorises it. The band LU with partial pivoting across the
//! band, which eliminates each column only over the structural extent of its blocks of `2d`
//! rows ([`BandMatrix::factor_in_blocks`]), is the one solver today; an inertia-revealing
//! factorisation reads the same blocks.

use crate::band::{BandMatrix, NotFactored};
use crate::boundary::FinalRows;
use crate::dense::Square;
use crate::discretisation::StepJet;
use crate::state::{Block, Matrix};

/// A part of the Newton matrix, as [`Kkt::visit`] reports it.
pub(crate) enum Part<'m, const D: usize> {
    /// `sign · m` at rows `row ..`, columns `col ..`.
    Block {
        row: usize,
        col: usize,
        m: &'m Matrix<D>,
        sign: f64,
    },
    /// One entry.
    Entry { row: usize, col: usize, value: f64 },
    /// A whole row: `values` in columns `col ..`, zero elsewhere. It comes before every other
    /// part of its row (which adds to it).
    Row {
        row: usize,
        col: usize,
        values: RowValues<'m, D>,
    },
}

/// The [`RowValues::LEN`] entries of a DEL row over the columns of `(y_{k−1}, y_k, y_{k+1})`:
/// row `index` of part `part` of the three `2d × 2d` blocks of those nodes. Read from the
/// blocks where they are, rather than gathered into a row first: a row copied out of a buffer
/// just written waits for those stores to reach the cache.
#[derive(Clone, Copy)]
pub(crate) struct RowValues<'m, const D: usize> {
    blocks: &'m [Block<D>; 3],
    part: usize,
    index: usize,
}

impl<const D: usize> RowValues<'_, D> {
    /// Entries in the row.
    pub const LEN: usize = 6 * D;

    /// Entry `j` (column `col + j` of the row).
    #[inline]
    pub fn get(&self, j: usize) -> f64 {
        let (b, c) = (j / (2 * D), j % (2 * D));
        self.blocks[b].0[self.part][c / D][(self.index, c % D)]
    }

    /// The entries into `out[.. LEN]`.
    #[inline]
    pub fn write_to(&self, out: &mut [f64]) {
        let out = &mut out[..Self::LEN];
        for (block, out) in self.blocks.iter().zip(out.chunks_exact_mut(2 * D)) {
            for (m, out) in block.0[self.part].iter().zip(out.chunks_exact_mut(D)) {
                for (j, v) in out.iter_mut().enumerate() {
                    *v = m[(self.index, j)];
                }
            }
        }
    }
}

/// The Jacobian of the full discretisation at one iterate, by blocks.
pub(crate) struct Kkt<'s, const D: usize> {
    /// The step jets `(y_k, y_{k+1})`, `k = 0 … N−1`.
    pub jets: &'s [StepJet<D>],
    /// The final rows at `(y_N, p⁺_N, ν)`.
    pub fin: &'s FinalRows<D>,
    /// `δ` on the primal diagonal (see [`Regularisation`]), or none.
    pub regularisation: Option<Regularisation<D>>,
}

/// `δ` added to the Hessian of the discrete action on its primal unknowns — `q_1 … q_N` (free
/// components at `N`) and the free final velocities `w = −p⁺_{λ,N}` —, written in the rows of
/// the Newton system: `+δ Δq_{k,i}` in the `q` rows of node `k` and in the free final `q` rows,
/// `+δ Δw_i = −δ Δp⁺_{λ,N,i}` in the free final velocity rows (MATH.md §9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Regularisation<const D: usize> {
    pub delta: f64,
    pub q_free: [bool; D],
    pub v_free: [bool; D],
}

impl<const D: usize> Kkt<'_, D> {
    /// The rows [`Self::visit`] reports as whole rows ([`Part::Row`]): the DEL rows.
    pub fn whole_rows(&self) -> core::ops::Range<usize> {
        2 * D..2 * D * self.jets.len().max(1)
    }

    /// Half-bandwidth `4d − 1 + k` (both sides).
    pub fn bandwidth(multipliers: usize) -> usize {
        4 * D - 1 + multipliers
    }

    /// Calls `f` with every `d × d` block of the initial and DEL rows and every nonzero entry
    /// of the final rows: the one place the layout of the system is written.
    pub fn visit(&self, mut f: impl FnMut(Part<'_, D>)) {
        let mut blocks =
            |row: usize, col: usize, m: &Matrix<D>, sign: f64| f(Part::Block { row, col, m, sign });
        let n = self.jets.len();
        let d2 = 2 * D;
        // q_0 − q0.
        blocks(0, 0, &Matrix::identity(), 1.0);
        // p⁻_{λ,0} = −D1_λ L_d(y_0, y_1): the λ rows of −jac[0][b].
        for b in 0..2 {
            for c in 0..2 {
                blocks(D, d2 * b + c * D, &self.jets[0].jac[0][b].0[1][c], -1.0);
            }
        }
        // DEL rows, whole rows over the columns of (y_{k−1}, y_k, y_{k+1}).
        for k in 1..n {
            let (before, after) = (&self.jets[k - 1], &self.jets[k]);
            let row_blocks = [
                before.jac[1][0],
                before.jac[1][1] + after.jac[0][0],
                after.jac[0][1],
            ];
            for part in 0..2 {
                for index in 0..D {
                    let values = RowValues {
                        blocks: &row_blocks,
                        part,
                        index,
                    };
                    let (row, col) = (d2 * k + part * D + index, d2 * (k - 1));
                    f(Part::Row { row, col, values });
                }
            }
        }
        self.final_entries(&mut |row, col, value| f(Part::Entry { row, col, value }));
        if let Some(r) = &self.regularisation {
            self.regularisation_entries(r, &mut |row, col, value| {
                f(Part::Entry { row, col, value })
            });
        }
    }

    /// The entries of a [`Regularisation`].
    fn regularisation_entries(&self, r: &Regularisation<D>, f: &mut impl FnMut(usize, usize, f64)) {
        let n = self.jets.len();
        let d2 = 2 * D;
        for k in 1..n {
            for i in 0..D {
                f(d2 * k + i, d2 * k + i, r.delta);
            }
        }
        let last = &self.jets[n - 1];
        for i in 0..D {
            if r.q_free[i] {
                f(d2 * n + i, d2 * n + i, r.delta);
            }
            if r.v_free[i] {
                // ∂p⁺_{λ,N,i}/∂(y_{N−1}, y_N): the λ rows of jac[1][·].
                for (b, block) in last.jac[1].iter().enumerate() {
                    for c in 0..2 {
                        for j in 0..D {
                            let v = block.0[1][c][(i, j)];
                            if v != 0.0 {
                                f(d2 * n + D + i, d2 * (n - 1 + b) + c * D + j, -r.delta * v);
                            }
                        }
                    }
                }
            }
        }
    }

    /// The final rows through `∂(y_N, p⁺_N)/∂(y_{N−1}, y_N) = [[0, I], [jac[1][0], jac[1][1]]]`,
    /// and their ν columns.
    fn final_entries(&self, f: &mut impl FnMut(usize, usize, f64)) {
        let n = self.jets.len();
        let d2 = 2 * D;
        let last = &self.jets[n - 1];
        let mut sens = Square::<D, 4>::zeros();
        for i in 0..d2 {
            sens.set(i, d2 + i, 1.0);
        }
        sens.set_block(1, 0, &last.jac[1][0]);
        sens.set_block(1, 1, &last.jac[1][1]);
        let (row0, col0) = (d2 * n, d2 * (n - 1));
        for r in 0..self.fin.count() {
            for c in 0..4 * D {
                let v = self.fin.chained(&sens, r, c);
                if v != 0.0 {
                    f(row0 + r, col0 + c, v);
                }
            }
        }
        let nu_col = d2 * (n + 1);
        for r in 0..d2 {
            for j in 0..self.fin.multipliers {
                let v = self.fin.d_nu.get(r, j);
                if v != 0.0 {
                    f(row0 + r, nu_col + j, v);
                }
            }
        }
    }
}

/// A pivot that is zero or not finite, in row `row` of the system.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct SingularRow {
    pub row: usize,
}

/// A factorisation of the full-discretisation system.
pub(crate) trait KktSolver {
    /// Factorises the system.
    fn factor<const D: usize>(&mut self, kkt: &Kkt<'_, D>) -> Result<(), SingularRow>;
    /// Largest `|entry|` of the last matrix factorised.
    fn max_abs(&self) -> f64;
    /// Overwrites `rhs` with the solution of the factorised system.
    fn solve_in_place(&self, rhs: &mut [f64]) -> Result<(), NotFactored>;
}

/// Band LU with partial pivoting across the whole band (see [`crate::band`]).
#[derive(Clone, Debug)]
pub(crate) struct BandLu {
    band: BandMatrix,
}

impl BandLu {
    /// Storage for `steps` steps and `multipliers` terminal multipliers.
    pub fn new<const D: usize>(steps: usize, multipliers: usize) -> Self {
        let n = 2 * D * (steps + 1) + multipliers;
        let w = Kkt::<D>::bandwidth(multipliers);
        Self {
            band: BandMatrix::zeros(n, w, w),
        }
    }
}

impl KktSolver for BandLu {
    fn factor<const D: usize>(&mut self, kkt: &Kkt<'_, D>) -> Result<(), SingularRow> {
        // Whole rows are written as they come; the others are cleared and accumulated.
        let whole = kkt.whole_rows();
        let band = &mut self.band;
        band.clear_rows(0..whole.start);
        band.clear_rows(whole.end..band.size());
        let mut inside = true;
        kkt.visit(|part| {
            inside &= match part {
                Part::Block { row, col, m, sign } => band.add_matrix(row, col, m, sign),
                Part::Entry { row, col, value } => band.add(row, col, value),
                Part::Row { row, col, values } => {
                    band.set_row_with(row, col, RowValues::<D>::LEN, |out| values.write_to(out))
                }
            }
        });
        debug_assert!(inside, "the layout fits the band");
        // Rows in blocks of 2d, block m over the nodes m − 1 ..= m + 1, up to the DEL rows
        // of node N − 1 (the final rows reach back to node N − 1 and into ν).
        let columns = 2 * D * kkt.jets.len().saturating_sub(1);
        (self.band.factor_in_blocks(2 * D, columns)).map_err(|p| SingularRow { row: p.row })
    }

    fn solve_in_place(&self, rhs: &mut [f64]) -> Result<(), NotFactored> {
        self.band.solve_in_place(rhs)
    }

    fn max_abs(&self) -> f64 {
        self.band.max_abs()
    }
}
