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
//! [`Kkt`] is the layout: which blocks of which step jets make the rows of each node. A
//! [`KktSolver`] factorises the matrix node by node, taking each node's jets from a
//! [`NodeSource`] as the elimination reaches its rows: from jets stored for the whole grid,
//! or from a linearisation made as the factorisation goes, so that on a large grid the rows
//! are eliminated while they are still in the cache. The band LU with partial pivoting
//! across the band, which eliminates each column only over the structural extent of its
//! blocks of `2d` rows ([`BandMatrix::factor_as_produced`]), is the one solver today; it
//! also adds up the round-off floor `Σ_j |J_ij||x_j|` of every row as it writes it. An
//! inertia-revealing factorisation reads the same blocks.

use alloc::{vec, vec::Vec};

use crate::band::{BandMatrix, FactorError, NotFactored};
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

    /// `Σ_j |v_j x_j|` over the row's entries `v` (`x` from column `col` on), in two sums of
    /// the even and the odd entries: a round-off floor needs no particular order, and the
    /// entries are read from their blocks, not from the band row just written.
    #[inline(always)]
    pub fn abs_dot(&self, x: &[f64]) -> f64 {
        let x = &x[..Self::LEN];
        let mut sums = [0.0; 2];
        let mut j = 0;
        for block in self.blocks {
            for m in &block.0[self.part] {
                for c in 0..D {
                    sums[j % 2] += (m[(self.index, c)] * x[j]).abs();
                    j += 1;
                }
            }
        }
        sums[0] + sums[1]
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

/// The step jets the rows of one node read.
#[derive(Clone, Copy)]
pub(crate) enum NodeJets<'s, const D: usize> {
    /// Node 0 (with `N > 1`, or `N = 1`): the jet of step 0.
    First(&'s StepJet<D>),
    /// Node `0 < k < N`: the jets of steps `k − 1` and `k`.
    Between(&'s StepJet<D>, &'s StepJet<D>),
    /// Node `N`: the jet of step `N − 1` and the final rows at `(y_N, p⁺_N, ν)`.
    Last(&'s StepJet<D>, &'s FinalRows<D>),
}

impl<'s, const D: usize> NodeJets<'s, D> {
    /// The jets of node `k` among the stored jets of all `N = jets.len() ≥ 1` steps.
    pub fn stored(jets: &'s [StepJet<D>], fin: &'s FinalRows<D>, k: usize) -> Self {
        let n = jets.len();
        match k {
            _ if k >= n => Self::Last(&jets[n - 1], fin),
            0 => Self::First(&jets[0]),
            _ => Self::Between(&jets[k - 1], &jets[k]),
        }
    }
}

/// What the rows of each node read, made node by node as the factorisation reaches it: the
/// stored jets of a linearisation, or a linearisation made as the factorisation goes.
pub(crate) trait NodeSource<const D: usize> {
    /// Why the jets of a node could not be made.
    type Error;

    /// Whether the factorisation writes the rows of every node before it eliminates any
    /// (jets made already, and in the cache: an elimination right after the rows are written
    /// waits for their stores to reach the cache) rather than each node's rows as the
    /// elimination reaches them.
    const ALL_AT_ONCE: bool;

    /// Makes the jets of node `k` (called for `k = 0, 1, …, N` in order) and calls `rows`
    /// with them.
    fn node<R>(
        &mut self,
        k: usize,
        rows: impl FnOnce(NodeJets<'_, D>) -> R,
    ) -> Result<R, Self::Error>;

    /// The right-hand side `F` of the Newton system `J Δ = −F`, if the source has one: its
    /// rows of the nodes made so far.
    fn rhs(&self) -> Option<&[f64]>;
}

/// The stored jets of a linearisation, its final rows and the right-hand side, if any.
pub(crate) struct StoredJets<'s, const D: usize> {
    pub jets: &'s [StepJet<D>],
    pub fin: &'s FinalRows<D>,
    pub rhs: Option<&'s [f64]>,
}

impl<const D: usize> NodeSource<D> for StoredJets<'_, D> {
    type Error = core::convert::Infallible;
    const ALL_AT_ONCE: bool = true;

    fn node<R>(
        &mut self,
        k: usize,
        rows: impl FnOnce(NodeJets<'_, D>) -> R,
    ) -> Result<R, Self::Error> {
        Ok(rows(NodeJets::stored(self.jets, self.fin, k)))
    }

    fn rhs(&self) -> Option<&[f64]> {
        self.rhs
    }
}

/// The layout of the Jacobian of the full discretisation on a grid of `N` steps: which
/// blocks of which step jets go where.
pub(crate) struct Kkt<const D: usize> {
    pub steps: usize,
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

impl<const D: usize> Kkt<D> {
    /// Half-bandwidth `4d − 1 + k` (both sides).
    pub fn bandwidth(multipliers: usize) -> usize {
        4 * D - 1 + multipliers
    }

    /// The rows of node `k`: `2d k .. 2d(k + 1)`, and for `k = N` all the rows after them.
    fn rows_of(&self, k: usize, size: usize) -> core::ops::Range<usize> {
        let d2 = 2 * D;
        if k >= self.steps {
            d2 * self.steps..size
        } else {
            d2 * k..d2 * (k + 1)
        }
    }

    /// Calls `f` with every part of the rows of node `k` (jets `jets`): the one place the
    /// layout of the system is written. The DEL rows come as whole rows ([`Part::Row`]), the
    /// initial and final rows as `d × d` blocks and entries of rows cleared first.
    pub fn visit_node(&self, k: usize, jets: NodeJets<'_, D>, mut f: impl FnMut(Part<'_, D>)) {
        let d2 = 2 * D;
        match jets {
            NodeJets::First(first) => {
                let mut block =
                    |row, col, m: &Matrix<D>, sign| f(Part::Block { row, col, m, sign });
                // q_0 − q0.
                block(0, 0, &Matrix::identity(), 1.0);
                // p⁻_{λ,0} = −D1_λ L_d(y_0, y_1): the λ rows of −jac[0][b].
                for b in 0..2 {
                    for c in 0..2 {
                        block(D, d2 * b + c * D, &first.jac[0][b].0[1][c], -1.0);
                    }
                }
            }
            NodeJets::Between(before, after) => {
                // Whole rows over the columns of (y_{k−1}, y_k, y_{k+1}).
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
                if let Some(r) = &self.regularisation {
                    for i in 0..D {
                        let (row, col, value) = (d2 * k + i, d2 * k + i, r.delta);
                        f(Part::Entry { row, col, value });
                    }
                }
            }
            NodeJets::Last(last, fin) => {
                let mut entry = |row, col, value| f(Part::Entry { row, col, value });
                self.final_entries((last, fin), &mut entry);
                if let Some(r) = &self.regularisation {
                    self.final_regularisation(r, last, &mut entry);
                }
            }
        }
    }

    /// The [`Regularisation`] of the final rows.
    fn final_regularisation(
        &self,
        r: &Regularisation<D>,
        last: &StepJet<D>,
        f: &mut impl FnMut(usize, usize, f64),
    ) {
        let (n, d2) = (self.steps, 2 * D);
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
    fn final_entries(
        &self,
        (last, fin): (&StepJet<D>, &FinalRows<D>),
        f: &mut impl FnMut(usize, usize, f64),
    ) {
        let (n, d2) = (self.steps, 2 * D);
        let mut sens = Square::<D, 4>::zeros();
        for i in 0..d2 {
            sens.set(i, d2 + i, 1.0);
        }
        sens.set_block(1, 0, &last.jac[1][0]);
        sens.set_block(1, 1, &last.jac[1][1]);
        let (row0, col0) = (d2 * n, d2 * (n - 1));
        for r in 0..fin.count() {
            for c in 0..4 * D {
                let v = fin.chained(&sens, r, c);
                if v != 0.0 {
                    f(row0 + r, col0 + c, v);
                }
            }
        }
        let nu_col = d2 * (n + 1);
        for r in 0..d2 {
            for j in 0..fin.multipliers {
                let v = fin.d_nu.get(r, j);
                if v != 0.0 {
                    f(row0 + r, nu_col + j, v);
                }
            }
        }
    }
}

/// Writes the parts of the Newton matrix into a band and, with `floors = (xabs, floor)`,
/// adds up the round-off floor `Σ_j |J_ij||x_j|` of every row from them (`xabs`: `|x|`).
struct Assembly<'a> {
    band: &'a mut BandMatrix,
    floors: Option<(&'a [f64], &'a mut [f64])>,
    /// Whether every part so far lay inside the band.
    inside: bool,
}

impl Assembly<'_> {
    #[inline(always)]
    fn put<const D: usize>(&mut self, part: Part<'_, D>) {
        if let Some((xabs, floor)) = &mut self.floors {
            add_floor(&part, xabs, floor);
        }
        let band = &mut *self.band;
        self.inside &= match part {
            Part::Block { row, col, m, sign } => band.add_matrix(row, col, m, sign),
            Part::Entry { row, col, value } => band.add(row, col, value),
            Part::Row { row, col, values } => {
                band.set_row_with(row, col, RowValues::<D>::LEN, |out| values.write_to(out))
            }
        };
    }
}

/// Adds the part's `Σ_j |J_ij||x_j|` to the round-off floor of its rows (`xabs`: `|x|`; a
/// whole row sets it).
#[inline(always)]
fn add_floor<const D: usize>(part: &Part<'_, D>, xabs: &[f64], floor: &mut [f64]) {
    match *part {
        Part::Block { row, col, m, .. } => {
            for i in 0..D {
                let sum = (0..D).map(|j| (m[(i, j)] * xabs[col + j]).abs());
                floor[row + i] += sum.sum::<f64>();
            }
        }
        Part::Entry { row, col, value } => floor[row] += (value * xabs[col]).abs(),
        Part::Row { row, col, values } => floor[row] = values.abs_dot(&xabs[col..]),
    }
}

impl<const D: usize> Kkt<D> {
    /// The round-off floor `Σ_j |J_ij||x_j|` of every row into `floor` (`xabs`: `|x|`), from
    /// the stored jets of a linearisation.
    pub fn row_floors(&self, stored: &StoredJets<'_, D>, xabs: &[f64], floor: &mut [f64]) {
        floor.fill(0.0);
        for k in 0..=self.steps {
            let jets = NodeJets::stored(stored.jets, stored.fin, k);
            self.visit_node(k, jets, |part| add_floor(&part, xabs, floor));
        }
    }
}

/// Why a factorisation of the Newton matrix failed: the band LU, or the jets of a node.
pub(crate) enum KktError<E> {
    Band(FactorError),
    Source(E),
}

impl KktError<core::convert::Infallible> {
    /// The same error for a source of any error type.
    pub fn map_source<E>(self) -> KktError<E> {
        match self {
            Self::Band(e) => KktError::Band(e),
            Self::Source(never) => match never {},
        }
    }
}

/// A factorisation of the full-discretisation system.
pub(crate) trait KktSolver {
    /// Factorises the system of layout `kkt` whose nodes' jets `source` makes as the
    /// factorisation reaches them, and with `floors = (xabs, floor)` writes the round-off
    /// floor `Σ_j |J_ij||x_j|` of every row into `floor` (`xabs`: `|x|`). A source with a
    /// right-hand side `F` has the factorisation take `−F` along, for
    /// [`Self::solve_forwarded`].
    fn factor<const D: usize, J: NodeSource<D>>(
        &mut self,
        kkt: &Kkt<D>,
        source: &mut J,
        floors: Option<(&[f64], &mut [f64])>,
    ) -> Result<(), KktError<J::Error>>;
    /// Largest `|entry|` of the last matrix factorised (weighed, for a weighing solver).
    fn max_abs(&self) -> f64;
    /// Overwrites `rhs` with the solution of the factorised system.
    fn solve_in_place(&self, rhs: &mut [f64]) -> Result<(), NotFactored>;
    /// Writes the Newton correction `Δ = −J⁻¹ F` for the right-hand side the last
    /// factorisation took from its source into `delta` (an error, `delta` untouched, if it
    /// took none).
    fn solve_forwarded(&self, delta: &mut [f64]) -> Result<(), NotFactored>;
}

/// Band LU with partial pivoting across the whole band (see [`crate::band`]), of the Newton
/// matrix weighed by the scales of its rows and unknowns: row `i` times `w_i = 1/s_i`,
/// column `j` times `c_j = X_j` (powers of two, which scale without rounding; see
/// [`crate::scales`]). The matrix factorised is then the same for the problem in any units, and
/// so are its pivots and its test for a singular pivot (`|pivot| ≤ 10⁻¹⁴ max |entry|`); the
/// solves take the right-hand side and return the correction in the model's units.
#[derive(Clone, Debug)]
pub(crate) struct BandLu {
    band: BandMatrix,
    /// `w_i` and `c_j` of the factorisation held (all 1 until the first after
    /// [`Self::weigh`]): its solves weigh with these, whatever the next one is weighed by.
    row_weight: Vec<f64>,
    column_weight: Vec<f64>,
    /// The weights [`Self::weigh`] set for the next factorisation.
    next_row_weight: Vec<f64>,
    next_column_weight: Vec<f64>,
}

impl BandLu {
    /// Storage for `steps` steps and `multipliers` terminal multipliers.
    pub fn new<const D: usize>(steps: usize, multipliers: usize) -> Self {
        let n = 2 * D * (steps + 1) + multipliers;
        let w = Kkt::<D>::bandwidth(multipliers);
        Self {
            band: BandMatrix::zeros(n, w, w),
            row_weight: vec![1.0; n],
            column_weight: vec![1.0; n],
            next_row_weight: vec![1.0; n],
            next_column_weight: vec![1.0; n],
        }
    }

    /// The weights of the next factorisation: `w_i = 1/s_i` for the row scales `row_scale`,
    /// `c_j = X_j` for the unknown scales `unknown_scale`.
    pub fn weigh(&mut self, row_scale: &[f64], unknown_scale: &[f64]) {
        for (w, s) in self.next_row_weight.iter_mut().zip(row_scale) {
            *w = crate::scales::row_weight(*s);
        }
        for (c, x) in self.next_column_weight.iter_mut().zip(unknown_scale) {
            *c = crate::scales::column_weight(*x);
        }
    }

    /// `Δ = C y` for the solution `y` of the weighed system.
    fn unweigh(&self, y: &mut [f64]) {
        for (y, c) in y.iter_mut().zip(&self.column_weight) {
            *y *= c;
        }
    }
}

impl KktSolver for BandLu {
    fn factor<const D: usize, J: NodeSource<D>>(
        &mut self,
        kkt: &Kkt<D>,
        source: &mut J,
        mut floors: Option<(&[f64], &mut [f64])>,
    ) -> Result<(), KktError<J::Error>> {
        let (mut next, mut inside, mut failure) = (0, true, Ok(()));
        let size = self.band.size();
        // Rows in blocks of 2d, block m over the nodes m − 1 ..= m + 1, up to the DEL rows
        // of node N − 1 (the final rows reach back to node N − 1 and into ν).
        let columns = 2 * D * kkt.steps.saturating_sub(1);
        let forward = source.rhs().is_some();
        // The weights of this factorisation: those set for it, each row's then brought to
        // its largest entry as the row is written (see `BandMatrix::weigh_rows`).
        self.row_weight.copy_from_slice(&self.next_row_weight);
        self.column_weight.copy_from_slice(&self.next_column_weight);
        let (row_weight, column_weight) = (&mut self.row_weight[..], &self.column_weight[..]);
        let mut produce = |band: &mut BandMatrix| {
            let last = if J::ALL_AT_ONCE { kkt.steps } else { next };
            let mut written = 0;
            while next <= last && failure.is_ok() {
                let k = next;
                next += 1;
                let rows = kkt.rows_of(k, size);
                let mut floors = floors.as_mut().map(|(xabs, floor)| (*xabs, &mut **floor));
                // Whole rows are written as they come; the others are cleared and accumulated.
                if k == 0 || k >= kkt.steps {
                    band.clear_rows(rows.clone());
                    if let Some((_, floor)) = &mut floors {
                        floor[rows.clone()].fill(0.0);
                    }
                }
                let mut assembly = Assembly {
                    band: &mut *band,
                    floors,
                    inside: true,
                };
                failure = source.node(k, |jets| {
                    kkt.visit_node(k, jets, |part| assembly.put(part));
                });
                inside &= assembly.inside;
                band.weigh_rows(rows.clone(), row_weight, column_weight);
                if let (Ok(()), Some(rhs)) = (&failure, source.rhs()) {
                    let out = band.rhs_mut(rows.clone());
                    let weights = &row_weight[rows.clone()];
                    for ((o, f), w) in out.iter_mut().zip(&rhs[rows.clone()]).zip(weights) {
                        *o = -f * w;
                    }
                }
                written = rows.end;
            }
            failure.is_ok().then_some(written)
        };
        let result = if forward {
            self.band.factor_and_forward(2 * D, columns, &mut produce)
        } else {
            self.band.factor_as_produced(2 * D, columns, &mut produce)
        };
        debug_assert!(inside, "the layout fits the band");
        failure.map_err(KktError::Source)?;
        result.map_err(KktError::Band)
    }

    fn solve_in_place(&self, rhs: &mut [f64]) -> Result<(), NotFactored> {
        for (r, w) in rhs.iter_mut().zip(&self.row_weight) {
            *r *= w;
        }
        self.band.solve_in_place(rhs)?;
        self.unweigh(rhs);
        Ok(())
    }

    fn solve_forwarded(&self, delta: &mut [f64]) -> Result<(), NotFactored> {
        self.band.solve_forwarded(delta)?;
        self.unweigh(delta);
        Ok(())
    }

    fn max_abs(&self) -> f64 {
        self.band.max_abs()
    }
}
