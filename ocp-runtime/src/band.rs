//! LU factorisation of banded matrices with partial pivoting (LAPACK's `dgbtrf` scheme).
//!
//! The discrete optimality system is block tridiagonal and indefinite (a Hamiltonian
//! saddle-point system): elimination that pivots only inside diagonal blocks can break down
//! on a nonsingular matrix. Pivoting across the whole band cannot, and costs
//! `O(n · kl · (kl + ku))` time and `O(n · (2 kl + ku))` memory.
//!
//! Storage is by rows: row `i` keeps columns `i − kl ..= i + kl + ku` (the `kl` extra columns
//! hold the fill that row interchanges bring in). The factorisation copies each row of `U`,
//! once final, into rows of its own (`U_jj ..= U_j,j+kl+ku` and `1 / U_jj`): the back
//! substitution reads only them, and a factorisation whose rows are produced as it needs them
//! keeps the rows it is eliminating in a window at the start of the storage, which stays in
//! the cache (see [`BandMatrix::factor_as_produced`]).

use alloc::{vec, vec::Vec};

/// A square banded matrix with `kl` sub- and `ku` super-diagonals, factorised in place.
#[derive(Clone, Debug)]
pub struct BandMatrix {
    n: usize,
    kl: usize,
    ku: usize,
    width: usize,
    data: Vec<f64>,
    /// The row held at the start of `data`: 0, except while a factorisation slides its window
    /// of rows (rows below it are finished).
    base: usize,
    /// Row `j` of `U` in `kl + ku + 2` slots: `U_jj ..= U_j,j+kl+ku`, then `1 / U_jj` (the back
    /// substitution multiplies by it, which keeps a division and its latency off the chain
    /// from one row to the next).
    upper: Vec<f64>,
    /// Multipliers of the elimination: `kl` per column.
    multipliers: Vec<f64>,
    pivots: Vec<usize>,
    /// A right-hand side written with the rows, `L⁻¹ P b` once [`Self::factor_and_forward`]
    /// has factorised them (`forwarded`).
    rhs: Vec<f64>,
    forwarded: bool,
    factored: bool,
    /// Largest `|A_ij|` of the matrix last factorised.
    max_abs: f64,
}

/// [`BandMatrix::solve_in_place`] was called without a successful factorisation (or with a
/// right-hand side shorter than the matrix).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NotFactored;

/// The factorisation met a zero pivot: the matrix is singular (to working precision).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SingularPivot {
    /// Row (and column) of the failing pivot.
    pub row: usize,
}

/// Why [`BandMatrix::factor_as_produced`] did not factorise its matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FactorError {
    /// A zero or non-finite pivot.
    Pivot(SingularPivot),
    /// The producer stopped (it keeps its reason) with `rows` rows written.
    Stopped { rows: usize },
}

/// What [`BandMatrix::factor_as_produced`] calls for the next rows: writes them and returns
/// how many rows are written so far, or `None` to stop. Not generic, so that the
/// factorisation, with its kernels for every width, is compiled once.
pub type RowProducer<'p> = dyn FnMut(&mut BandMatrix) -> Option<usize> + 'p;

impl FactorError {
    /// The singular pivot of a factorisation whose producer does not stop.
    fn pivot(self) -> SingularPivot {
        match self {
            Self::Pivot(p) => p,
            Self::Stopped { rows } => SingularPivot { row: rows },
        }
    }
}

/// The rows written so far in a factorisation as produced, and the largest entry among them.
struct Produced {
    rows: usize,
    scale: f64,
    /// The block structure to check in debug builds (`block`, `columns`; block 0: none).
    check: (usize, usize),
}

impl Produced {
    /// Has `produce` write rows until `reach` of them are written (or all), gathering their
    /// largest entry (slots `0 ..= L`) as written.
    #[inline(always)]
    fn reach<const L: usize>(
        &mut self,
        band: &mut BandMatrix,
        reach: usize,
        produce: &mut RowProducer<'_>,
    ) -> Result<(), FactorError> {
        let n = band.n;
        while self.rows < reach.min(n) {
            let stopped = FactorError::Stopped { rows: self.rows };
            let next = produce(band).ok_or(stopped)?.min(n);
            debug_assert!(next > self.rows, "the producer writes rows");
            let next = if next > self.rows { next } else { n };
            for i in self.rows..next {
                self.scale = max(self.scale, band_max::<L>(&band.data, band.row_at(i)));
            }
            let (block, columns) = self.check;
            debug_assert!(
                block == 0 || band.has_blocks_in(block, columns, self.rows..next),
                "rows outside their blocks' columns"
            );
            self.rows = next;
        }
        Ok(())
    }
}

/// The range of the largest entry of a weighed row within which [`BandMatrix::weigh_rows`]
/// leaves it as the physical weights made it.
const ROW_RANGE: (f64, f64) = (1.0 / 1048576.0, 1048576.0);

impl BandMatrix {
    /// The zero `n × n` matrix with bandwidths `kl`, `ku` (allocates; nothing else does).
    pub fn zeros(n: usize, kl: usize, ku: usize) -> Self {
        let width = 2 * kl + ku + 1;
        Self {
            n,
            kl,
            ku,
            width,
            data: vec![0.0; n * width],
            base: 0,
            upper: vec![0.0; n * (kl + ku + 2)],
            multipliers: vec![0.0; n * kl],
            pivots: vec![0; n],
            rhs: vec![0.0; n],
            forwarded: false,
            factored: false,
            max_abs: 0.0,
        }
    }

    /// Order of the matrix.
    pub fn size(&self) -> usize {
        self.n
    }

    /// Sets every entry to zero (before assembling a new matrix).
    pub fn clear(&mut self) {
        self.data.fill(0.0);
        self.factored = false;
    }

    /// Where row `i ≥ base` starts in `data`.
    #[inline(always)]
    fn row_at(&self, i: usize) -> usize {
        (i - self.base) * self.width
    }

    #[inline]
    fn index(&self, i: usize, j: usize) -> usize {
        debug_assert!(j + self.kl >= i && j <= i + self.kl + self.ku);
        self.row_at(i) + (j + self.kl - i)
    }

    /// Whether `(i, j)` lies inside the band `i − kl ≤ j ≤ i + ku` (and, while
    /// [`Self::factor_as_produced`] takes rows from a producer, in a row not yet finished).
    pub fn in_band(&self, i: usize, j: usize) -> bool {
        i < self.n && i >= self.base && j < self.n && j + self.kl >= i && j <= i + self.ku
    }

    /// Multiplies entry `(i, j)` of rows `rows` by `row_weight[i] · column_weight[j]` (over the
    /// band of each row), then a row whose largest entry is out of `2^±20` by the power of
    /// two that brings it into `(1/2, 1]`, which `row_weight[i]` takes in: an equilibration
    /// of the rows before they are factorised. The physical weights alone leave a row whose quantity vanishes on
    /// the iterate (a tracking problem at its reference) many orders of magnitude from the
    /// others, where the pivot test against the largest entry fails; the second weight is
    /// invariant under the units too.
    pub fn weigh_rows(
        &mut self,
        rows: core::ops::Range<usize>,
        row_weight: &mut [f64],
        column_weight: &[f64],
    ) {
        for i in rows.start.max(self.base)..rows.end.min(self.n) {
            let first = i.saturating_sub(self.kl);
            let last = (i + self.ku).min(self.n - 1);
            let start = self.index(i, first);
            let row = &mut self.data[start..start + (last + 1 - first)];
            let w = row_weight[i];
            let columns = &column_weight[first..=last];
            // One weight at a time: `w · c` alone can overflow where the weighed entry does
            // not, and `0 · ∞` would fill the band's zeros with NaN. (Plain loops over equal
            // slices, which the compiler vectorises.)
            let mut largest = 0.0_f64;
            for (a, c) in row.iter_mut().zip(columns) {
                *a = (*a * w) * c;
                largest = max(a.abs(), largest);
            }
            // Only a row far out of scale is brought to its largest entry (a second pass):
            // within 2^±20 of 1 no row can fail the pivot test against the largest entry
            // of the matrix while it is regular. Powers of two: every product is exact.
            if !(ROW_RANGE.0..=ROW_RANGE.1).contains(&largest) {
                let normal = crate::dense::power_of_two(1.0 / largest);
                row.iter_mut().for_each(|a| *a *= normal);
                row_weight[i] = w * normal;
            }
        }
    }

    /// Sets rows `rows` to zero (before assembling them entry by entry).
    pub fn clear_rows(&mut self, rows: core::ops::Range<usize>) {
        let (start, end) = (rows.start.clamp(self.base, self.n), rows.end.min(self.n));
        let (from, to) = (self.row_at(start), self.row_at(end.max(start)));
        self.data[from..to].fill(0.0);
        self.factored = false;
    }

    /// Rows `rows` of the right-hand side that [`Self::factor_and_forward`] takes with the
    /// rows of the matrix.
    pub fn rhs_mut(&mut self, rows: core::ops::Range<usize>) -> &mut [f64] {
        let (start, end) = (rows.start.min(self.n), rows.end.min(self.n));
        &mut self.rhs[start..end.max(start)]
    }

    /// Sets row `i` to `values` in columns `col .. col + values.len()` and to zero everywhere
    /// else (the fill columns too): a whole row assembled in one pass. Returns `false` (and
    /// changes nothing) for values that do not lie inside the band.
    #[inline]
    pub fn set_row(&mut self, i: usize, col: usize, values: &[f64]) -> bool {
        self.set_row_with(i, col, values.len(), |row| row.copy_from_slice(values))
    }

    /// [`Self::set_row`] with the `len` values written by `write` into their slots (a slice
    /// of length `len`).
    #[inline(always)]
    pub fn set_row_with(
        &mut self,
        i: usize,
        col: usize,
        len: usize,
        write: impl FnOnce(&mut [f64]),
    ) -> bool {
        let Some(last) = (col + len).checked_sub(1) else {
            return true;
        };
        if !(self.in_band(i, col) && self.in_band(i, last)) {
            return false;
        }
        let (w, at) = (self.width, self.row_at(i));
        let start = self.index(i, col) - at;
        let row = &mut self.data[at..at + w];
        row[..start].fill(0.0);
        write(&mut row[start..start + len]);
        row[start + len..].fill(0.0);
        self.factored = false;
        true
    }

    /// `A[i][j] += value` for `(i, j)` inside the band; returns `false` (and changes nothing)
    /// for an entry outside it, which the matrix cannot represent.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, value: f64) -> bool {
        if !self.in_band(i, j) {
            return false;
        }
        let k = self.index(i, j);
        self.data[k] += value;
        self.factored = false;
        true
    }

    /// `A[row + i][col + j] += sign · m[(i, j)]` for a `d × d` block that lies inside the band;
    /// returns `false` (and changes nothing) for a block that does not.
    #[inline]
    pub fn add_matrix<const D: usize>(
        &mut self,
        row: usize,
        col: usize,
        m: &nalgebra::SMatrix<f64, D, D>,
        sign: f64,
    ) -> bool {
        if D == 0 {
            return true;
        }
        let (last_row, last_col) = (row + D - 1, col + D - 1);
        // The block's corners far from the diagonal decide whether all of it is inside.
        if !(self.in_band(row, last_col) && self.in_band(last_row, col)) {
            return false;
        }
        for i in 0..D {
            let start = self.index(row + i, col);
            for (a, j) in self.data[start..start + D].iter_mut().zip(0..D) {
                *a += sign * m[(i, j)];
            }
        }
        self.factored = false;
        true
    }

    /// Largest `|A_ij|` of the matrix when it was last factorised.
    pub fn max_abs(&self) -> f64 {
        self.max_abs
    }

    /// `A[i][j]` of the (unfactored) matrix; zero outside the band.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        if self.in_band(i, j) {
            self.data[self.index(i, j)]
        } else {
            0.0
        }
    }

    /// `y = A x` (unfactored matrix).
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        for i in 0..self.n {
            let lo = i.saturating_sub(self.kl);
            let hi = (i + self.ku).min(self.n - 1);
            y[i] = (lo..=hi).map(|j| self.data[self.index(i, j)] * x[j]).sum();
        }
    }

    /// Whether every row among `rows` of a block `m ≤ columns / block` of `block` rows has
    /// entries only in the columns `block (m − 1) .. block (m + 2)` (the precondition of
    /// [`Self::factor_in_blocks`], checked as the rows are written; unfactored matrix).
    fn has_blocks_in(&self, block: usize, columns: usize, rows: core::ops::Range<usize>) -> bool {
        let last = (block * (columns / block.max(1) + 1)).min(self.n);
        (rows.start..rows.end.min(last)).all(|i| {
            let m = i / block.max(1);
            let (lo, hi) = ((m * block).saturating_sub(block), (m + 2) * block);
            let band = i.saturating_sub(self.kl)..(i + self.ku + 1).min(self.n);
            band.filter(|&j| j < lo || j >= hi)
                .all(|j| self.get(i, j) == 0.0)
        })
    }

    /// Rows `a < b` of the storage, both mutable.
    fn two_rows(&mut self, a: usize, b: usize) -> (&mut [f64], &mut [f64]) {
        let (w, a, b) = (self.width, self.row_at(a), self.row_at(b));
        let (head, tail) = self.data.split_at_mut(b);
        (&mut head[a..a + w], &mut tail[..w])
    }

    /// Factorises `P A = L U` in place. A pivot of magnitude at most `1e-14 · max |A|` (or
    /// not finite) is reported as singular.
    pub fn factor(&mut self) -> Result<(), SingularPivot> {
        (self.factored, self.forwarded) = (false, false);
        let mut assembled = self.assembled();
        macro_rules! widths {
            ($($k:literal)*) => {
                match (self.kl, self.ku) {
                    $(($k, $k) => self.factor_fixed::<$k, { $k + 1 }, { 2 * $k }>(
                        (0, 0, false, false),
                        |_, w, m, u| eliminate_column::<$k, { $k + 1 }, { 2 * $k }>(w, m, u),
                        &mut assembled,
                    ),)*
                    _ => {
                        self.max_abs = max_abs(&self.data);
                        let tiny = 1e-14 * self.max_abs;
                        self.eliminate_columns(0, tiny).map_err(FactorError::Pivot)
                    }
                }
            };
        }
        // kl = ku = 4d − 1 + k (full discretisation) or 6d − 1 + k (multiple shooting).
        widths!(3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23)
            .map_err(FactorError::pivot)?;
        self.factored = true;
        Ok(())
    }

    /// The producer of [`Self::factor_as_produced`] for a matrix assembled already: one more
    /// row each call.
    fn assembled(&self) -> impl FnMut(&mut Self) -> Option<usize> + use<> {
        let (n, mut rows) = (self.n, 0);
        move |_| {
            rows = (rows + 1).min(n);
            Some(rows)
        }
    }

    /// [`Self::factor`] of a matrix whose rows come in blocks of `block` and whose block `m`
    /// (rows `b m .. b(m + 1)`, `b = block`) has no entries outside the columns
    /// `b(m − 1) .. b(m + 2)`, for every block `m ≤ columns / b`: all the rows the first
    /// `columns` columns reach (the Newton matrix of the full discretisation, `b = 2d`, with
    /// `columns = 2d(N − 1)`: its final rows reach back to node `N − 1`). Column `j = b m + c`
    /// then has zeros below row `b(m + 2) − 1`, and its pivot row none right of column
    /// `b(m + 3) − 1`, which pivoting across the blocks keeps (only rows with an entry in the
    /// column take part), fill included: those columns eliminate `2b − 1 − c` rows over
    /// `3b − 1 − c` columns instead of `kl` over `kl + ku`, with the same arithmetic on every
    /// entry that is not structurally zero (for finite entries, and up to the signs of
    /// zeros; a non-finite entry makes both report a singular pivot, maybe at different
    /// rows). Widths or blocks without a kernel fall back to [`Self::factor`]; debug builds
    /// check the structure.
    pub fn factor_in_blocks(&mut self, block: usize, columns: usize) -> Result<(), SingularPivot> {
        let mut assembled = self.assembled();
        self.factor_rows(block, columns, (false, false), &mut assembled)
            .map_err(FactorError::pivot)
    }

    /// [`Self::factor_in_blocks`] of a matrix whose rows `produce` writes, in order, as the
    /// elimination first needs them: each call writes the next rows in full (every slot of
    /// them, fill columns too, as [`Self::set_row`] does) and returns how many rows are
    /// written so far. Column `j = b m + c` needs the rows up to the end of block `m + 1`,
    /// the columns after the first `columns` the `kl` rows below them. Rows written just
    /// before they are eliminated are still in the cache: the matrix is not read back from
    /// memory between its assembly and its factorisation.
    ///
    /// A producer that writes a few rows at a time has them written into a window of rows at
    /// the start of the storage: the factorisation slides the rows it has still to eliminate
    /// back to the start now and then, so that rows are written where finished ones were
    /// (and not to memory); the factors go to rows of their own. The producer writes through
    /// the matrix's methods ([`Self::set_row`], [`Self::add`], …), which take rows by their
    /// index in the matrix wherever they are held, and refuse the finished rows.
    ///
    /// # Errors
    /// The producer stopped (the factorisation stops there), or a singular pivot.
    pub fn factor_as_produced(
        &mut self,
        block: usize,
        columns: usize,
        produce: &mut RowProducer<'_>,
    ) -> Result<(), FactorError> {
        self.factor_rows(block, columns, (true, false), produce)
    }

    /// [`Self::factor_as_produced`] of rows written with their right-hand side `b`
    /// ([`Self::rhs_mut`]): applies `L⁻¹ P` to it column by column as the elimination goes,
    /// so that [`Self::solve_forwarded`] has only the back substitution left, and the
    /// multipliers are not read back from memory for it.
    ///
    /// # Errors
    /// As [`Self::factor_as_produced`].
    pub fn factor_and_forward(
        &mut self,
        block: usize,
        columns: usize,
        produce: &mut RowProducer<'_>,
    ) -> Result<(), FactorError> {
        self.factor_rows(block, columns, (true, true), produce)
    }

    /// [`Self::factor_as_produced`], the window of rows sliding or not (the rows of an
    /// assembled matrix are where it was assembled), and forward-substituting [`Self::rhs`]
    /// along or not; the rows held from the start of the storage again after it, whatever
    /// its outcome.
    fn factor_rows(
        &mut self,
        block: usize,
        columns: usize,
        (slide, forward): (bool, bool),
        produce: &mut RowProducer<'_>,
    ) -> Result<(), FactorError> {
        let result = self.factor_kernels(block, columns, (slide, forward), produce);
        self.base = 0;
        self.forwarded = forward && result.is_ok();
        result
    }

    /// [`Self::factor_rows`] through the kernels of its widths and blocks, or the general
    /// path for widths without them.
    fn factor_kernels(
        &mut self,
        block: usize,
        columns: usize,
        (slide, forward): (bool, bool),
        produce: &mut RowProducer<'_>,
    ) -> Result<(), FactorError> {
        // kl = ku = 2b − 1 + k for k ≤ b terminal multipliers, b = 2d ≤ 8.
        macro_rules! blocks {
            ($(($k:literal, $b:literal, [$($c:literal)*]))*) => {
                match (self.kl, self.ku, block) {
                    $(($k, $k, $b) => {
                        self.factored = false;
                        let columns = columns.min(self.n.saturating_sub($k + 1));
                        self.factor_fixed::<$k, { $k + 1 }, { 2 * $k }>(
                            (block, columns, slide, forward),
                            |j, w, m, u| match j % $b {
                                $($c => eliminate_column::<$k, { 2 * $b - $c }, { 3 * $b - 1 - $c }>(w, m, u),)*
                                _ => eliminate_column::<$k, { $k + 1 }, { 2 * $k }>(w, m, u),
                            },
                            produce,
                        )?;
                        self.factored = true;
                        Ok(())
                    })*
                    _ => {
                        // All the rows first, then the factorisation of any width.
                        let mut rows = Produced { rows: 0, scale: 0.0, check: (block, columns) };
                        rows.reach::<0>(self, self.n, produce)?;
                        self.factor().map_err(FactorError::Pivot)?;
                        if forward {
                            let factors = (&self.pivots[..], &self.multipliers[..], self.kl);
                            forward_substitute::<0>(factors, &mut self.rhs, 0..self.n);
                        }
                        Ok(())
                    }
                }
            };
        }
        blocks!(
            (3, 2, [0 1]) (4, 2, [0 1]) (5, 2, [0 1])
            (7, 4, [0 1 2 3]) (8, 4, [0 1 2 3]) (9, 4, [0 1 2 3]) (10, 4, [0 1 2 3])
            (11, 4, [0 1 2 3])
            (11, 6, [0 1 2 3 4 5]) (12, 6, [0 1 2 3 4 5]) (13, 6, [0 1 2 3 4 5])
            (14, 6, [0 1 2 3 4 5]) (15, 6, [0 1 2 3 4 5]) (16, 6, [0 1 2 3 4 5])
            (17, 6, [0 1 2 3 4 5])
            (15, 8, [0 1 2 3 4 5 6 7]) (16, 8, [0 1 2 3 4 5 6 7]) (17, 8, [0 1 2 3 4 5 6 7])
            (18, 8, [0 1 2 3 4 5 6 7]) (19, 8, [0 1 2 3 4 5 6 7]) (20, 8, [0 1 2 3 4 5 6 7])
            (21, 8, [0 1 2 3 4 5 6 7]) (22, 8, [0 1 2 3 4 5 6 7]) (23, 8, [0 1 2 3 4 5 6 7])
        )
    }

    /// [`Self::factor`] for `kl = ku = K` (`R = K + 1` rows per column, `L = 2K` entries right
    /// of each pivot), the rows from `produce` (see [`Self::factor_as_produced`]; blocks of
    /// `block` rows, `0` for none; the window of rows sliding with `slide`, [`Self::rhs`]
    /// forward-substituted along with `forward`). The first
    /// `structured` columns go through `kernel` (column, window, multipliers as for
    /// [`eliminate_column`]), the other columns with `K` rows below and `L` columns right of
    /// the pivot inside the matrix (all but the last `L`) through [`eliminate_column`], whose
    /// loops have lengths known at compile time; the rest through [`Self::eliminate_columns`].
    ///
    /// The test of the pivots waits until the end (the scale `max |A|` is gathered row by row
    /// as rows are written), off the chain of dependent operations from one column to the
    /// next: the loop keeps the smallest pivot magnitude, and only a failing test looks for
    /// the first failing pivot.
    #[inline(always)]
    fn factor_fixed<const K: usize, const R: usize, const L: usize>(
        &mut self,
        (block, structured, slide, forward): (usize, usize, bool, bool),
        mut kernel: impl FnMut(usize, &mut [f64], &mut [f64], &mut [f64]) -> usize,
        produce: &mut RowProducer<'_>,
    ) -> Result<(), FactorError> {
        debug_assert!(self.kl == K && self.ku == K && R == K + 1 && L == 2 * K);
        let interior = self.n.saturating_sub(L);
        let end = interior.max(structured);
        let mut rows = Produced {
            rows: 0,
            scale: 0.0,
            check: (block, structured),
        };
        // The smallest pivot magnitude, and whether one was not finite.
        let (mut smallest, mut not_finite) = (f64::INFINITY, false);
        // The window slides once the rows written fill three quarters of it and few of them
        // are left to eliminate; not at all on a matrix that fits in it.
        let w = self.width;
        let mut slide_after = if slide && self.n > WINDOW_ROWS_PER_SLOT * w {
            WINDOW_ROWS_PER_SLOT * w * 3 / 4
        } else {
            usize::MAX
        };
        for j in 0..end {
            // The rows column j reaches: to the end of the next block, or K below it.
            let reach = if j < structured {
                block * (j / block + 2)
            } else {
                j + K + 1
            };
            if rows.rows > slide_after && rows.rows - j <= WINDOW_ROWS_PER_SLOT * w / 8 {
                slide_after = self.slide_window(j, rows.rows);
            }
            rows.reach::<L>(self, reach, produce)?;
            let kernel = (j < structured).then_some(&mut kernel);
            let best = self.fixed_column::<K, R, L>(j, kernel, forward);
            not_finite |= !best.is_finite();
            smallest = if best < smallest { best } else { smallest };
        }
        rows.reach::<L>(self, self.n, produce)?;
        self.max_abs = rows.scale;
        let tiny = 1e-14 * rows.scale;
        if not_finite || smallest <= tiny {
            return Err(FactorError::Pivot(self.first_failing_pivot(end, tiny)));
        }
        self.eliminate_columns(end, tiny)
            .map_err(FactorError::Pivot)?;
        if forward {
            let factors = (&self.pivots[..], &self.multipliers[..], K);
            forward_substitute::<K>(factors, &mut self.rhs, end..self.n);
        }
        Ok(())
    }

    /// Column `j` of [`Self::factor_fixed`], through `kernel` if given: its pivot row (the
    /// offset of it into `pivots`), multipliers and row of `U`, and with `forward` the column
    /// of the forward substitution of [`Self::rhs`]. Returns the pivot's magnitude.
    #[inline(always)]
    fn fixed_column<const K: usize, const R: usize, const L: usize>(
        &mut self,
        j: usize,
        kernel: Option<&mut impl FnMut(usize, &mut [f64], &mut [f64], &mut [f64]) -> usize>,
        forward: bool,
    ) -> f64 {
        let at = self.row_at(j) + K;
        let window = &mut self.data[at..][..R * 3 * K];
        let multipliers = &mut self.multipliers[j * K..][..K];
        let u = &mut self.upper[j * (L + 2)..][..L + 2];
        let p = match kernel {
            Some(kernel) => kernel(j, window, multipliers, u),
            None => eliminate_column::<K, R, L>(window, multipliers, u),
        };
        self.pivots[j] = j + p;
        if forward {
            let factors = (&self.pivots[..], &self.multipliers[..], K);
            forward_substitute::<K>(factors, &mut self.rhs, j..j + 1);
        }
        self.upper[j * (L + 2)].abs()
    }

    /// The first of the columns `0 .. end` whose pivot is not finite or at most `tiny` in
    /// magnitude (column 0 if none is).
    fn first_failing_pivot(&self, end: usize, tiny: f64) -> SingularPivot {
        let stride = self.kl + self.ku + 2;
        let failing = (0..end).find(|&j| {
            let best = self.upper[j * stride].abs();
            !best.is_finite() || best <= tiny
        });
        SingularPivot {
            row: failing.unwrap_or(0),
        }
    }

    /// Before column `j` is eliminated, with `written` rows written: moves the rows `j ..
    /// written` to the start of the storage (rows below `j` are finished); returns the
    /// number of rows written after which the window is to slide next.
    #[inline(always)]
    fn slide_window(&mut self, j: usize, written: usize) -> usize {
        let (from, to) = (self.row_at(j), self.row_at(written));
        self.data.copy_within(from..to, 0);
        self.base = j;
        j + WINDOW_ROWS_PER_SLOT * self.width * 3 / 4
    }

    /// Columns `start .. n` of the factorisation, for any widths.
    fn eliminate_columns(&mut self, start: usize, tiny: f64) -> Result<(), SingularPivot> {
        let (n, kl, ku, w) = (self.n, self.kl, self.ku, self.width);
        for j in start..n {
            let last_row = (j + kl).min(n - 1);
            let last_col = (j + kl + ku).min(n - 1);
            // Pivot: largest |A[i][j]| among rows j..=last_row; row i holds column j at
            // i·w + j + kl − i: a stride of w − 1 down the column.
            let column = self.data[self.row_at(j) + kl..].iter().step_by(w - 1);
            let (mut p, mut best) = (j, f64::NEG_INFINITY);
            for (i, v) in (j..=last_row).zip(column) {
                let v = v.abs();
                // NaN is never greater: a NaN column leaves `best` at −∞ (caught below).
                if v > best {
                    (p, best) = (i, v);
                }
            }
            self.pivots[j] = p;
            if !best.is_finite() || best <= tiny {
                return Err(SingularPivot { row: j });
            }
            let len = last_col - j + 1; // columns j..=last_col
            if p != j {
                let (row_j, row_p) = self.two_rows(j, p);
                let off_p = j + kl - p;
                row_j[kl..kl + len].swap_with_slice(&mut row_p[off_p..off_p + len]);
            }
            // Eliminate below the pivot (row j above, rows j+1..=last_row below), the
            // multiplier by the reciprocal pivot.
            let at = self.row_at(j);
            let (head, tail) = self.data.split_at_mut(at + w);
            let row_j = &head[at..];
            let inv = 1.0 / row_j[kl];
            let u = &mut self.upper[j * (kl + ku + 2)..][..kl + ku + 2];
            u[..len].copy_from_slice(&row_j[kl..kl + len]);
            u[len..].fill(0.0);
            u[kl + ku + 1] = inv;
            let src = &row_j[kl + 1..kl + len];
            let multipliers = &mut self.multipliers[j * kl..(j + 1) * kl];
            for (r, m) in multipliers[..last_row - j].iter_mut().enumerate() {
                let off = r * w + (kl - 1 - r);
                let l = tail[off] * inv;
                tail[off] = 0.0;
                if l != 0.0 {
                    axpy(-l, src, &mut tail[off + 1..off + len]);
                }
                *m = l;
            }
        }
        Ok(())
    }

    /// Solves `A x = b` in place (`b` becomes `x`, of length at least `n`) with the
    /// factorisation; an error (and `b` untouched) without a successful [`Self::factor`].
    pub fn solve_in_place(&self, b: &mut [f64]) -> Result<(), NotFactored> {
        if !self.factored || b.len() < self.n {
            return Err(NotFactored);
        }
        self.substitute(b, true);
        Ok(())
    }

    /// The solution `x` (in `x[..n]`) for the right-hand side that [`Self::factor_and_forward`]
    /// took with the rows: its back substitution. An error (and `x` untouched) unless the
    /// last factorisation was one.
    pub fn solve_forwarded(&self, x: &mut [f64]) -> Result<(), NotFactored> {
        if !self.factored || !self.forwarded || x.len() < self.n {
            return Err(NotFactored);
        }
        x[..self.n].copy_from_slice(&self.rhs);
        self.substitute(x, false);
        Ok(())
    }

    /// The back substitution of `b`, after the forward one with `forward`; for
    /// `K = kl = ku > 0` the rows away from the end run as fixed-length loops (`K`
    /// multipliers, `2K` entries right of the diagonal), `K = 0` is the general case.
    fn substitute(&self, b: &mut [f64], forward: bool) {
        let b = &mut b[..self.n];
        let factors = (&self.pivots[..], &self.multipliers[..], self.kl);
        macro_rules! widths {
            ($($kl:literal)*) => {
                match (self.kl, self.ku) {
                    $(($kl, $kl) => {
                        if forward {
                            forward_substitute::<$kl>(factors, b, 0..self.n);
                        }
                        self.back_substitute::<$kl>(b);
                    })*
                    _ => {
                        if forward {
                            forward_substitute::<0>(factors, b, 0..self.n);
                        }
                        self.back_substitute::<0>(b);
                    }
                }
            };
        }
        // kl = ku = 4d − 1 + k for d ≤ 4 and k ≤ 2d terminal multipliers.
        widths!(3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23);
    }

    /// `b ← U⁻¹ b`, row by row from the last (the rows with all `2K` entries right of the
    /// diagonal as fixed-length loops): `x_i = ((b_i − Σ_{j ≥ i+2} U_ij x_j) − U_i,i+1 x_{i+1})
    /// · (1 / U_ii)`. Only the last product, difference and multiplication wait for the row
    /// below.
    #[inline(always)]
    fn back_substitute<const K: usize>(&self, b: &mut [f64]) {
        let (n, kl, ku) = (self.n, self.kl, self.ku);
        let rows = if K > 0 { n.saturating_sub(2 * K) } else { 0 };
        let uw = kl + ku + 2;
        // `b[i + 1]`, the unknown the row below has just found, kept in a register: read back
        // from memory it would wait for its own store.
        let mut newest = 0.0;
        for i in (0..n).rev() {
            let u = &self.upper[i * uw..(i + 1) * uw];
            let (right, x) = (&u[1..], &b[i + 1..]);
            let (rest, next) = if i < rows {
                // The general case's sum, with a length known at compile time.
                let rest = dot_from_the_right(&right[1..2 * K], &x[1..2 * K]);
                (rest, right[0] * newest)
            } else {
                match (i + kl + ku).min(n - 1) - i {
                    0 => (0.0, 0.0),
                    len => (
                        dot_from_the_right(&right[1..len], &x[1..len]),
                        right[0] * newest,
                    ),
                }
            };
            b[i] = ((b[i] - rest) - next) * u[uw - 1];
            newest = b[i];
        }
    }
}

/// Rows of the window of a factorisation whose rows are produced as it goes, per entry of a
/// row of the storage: 8 (176 rows for kl = ku = 7, 31 KB), in the L1 cache.
const WINDOW_ROWS_PER_SLOT: usize = 8;

/// One interior column of a band with `kl = ku = K`: `window` holds at least its `R ≤ K + 1`
/// rows that can have an entry in this column (`K + 1` in general, fewer by blocks: see
/// [`BandMatrix::factor_in_blocks`]), from their entry in this column on (row `r` at `3K · r`:
/// row stride `3K + 1`, one column further right per row). Chooses the pivot row among them
/// (the first of the largest magnitude; NaN never chosen), writes it as the row of `U` into
/// `upper` (its `2K + 2` slots, zeros past the `L` columns, then the reciprocal pivot) and the
/// top row in its place, eliminates the `R − 1` rows below over the `L ≤ 2K` columns right of
/// the pivot that can have entries, and stores their multipliers (zero for the other rows of
/// the `K`). Returns the pivot's offset. The window's top row and the column's entries below
/// it are left as they are: nothing reads them again. A zero or non-finite pivot leaves
/// infinities or NaN, harmless: the caller reports it.
///
/// The arithmetic is that of the general path (`l = a · (1 / pivot)`, `a −= l · u`). The
/// reciprocal is taken of the largest magnitude as soon as it is known (`1 / |p|` is
/// `|1 / p|` exactly) and signed when the pivot row is; no loop has a length unknown at
/// compile time or index arithmetic per row. The column is read from the rows, one entry
/// each: carried over from the previous column in an array, its entries went through the
/// stack and came back as pairs, which wait for the single stores to reach the cache.
#[inline(always)]
fn eliminate_column<const K: usize, const R: usize, const L: usize>(
    window: &mut [f64],
    multipliers: &mut [f64],
    upper: &mut [f64],
) -> usize {
    let stride = 3 * K;
    let window = &mut window[..R * stride];
    // Rows past the `R − 1` below the pivot have a zero in this column: no multiplier.
    for m in multipliers.iter_mut().skip(R - 1) {
        *m = 0.0;
    }
    // NaN compares false: as −∞ it loses to every number, as in a scan that skips it. (Plain
    // loops: `array::map` was left out of line in the large factorisation, and its result
    // went through memory on the chain from one column to the next.)
    let mut magnitude = [f64::NEG_INFINITY; R];
    for (r, m) in magnitude.iter_mut().enumerate() {
        let a = window[r * stride].abs();
        if a > f64::NEG_INFINITY {
            *m = a;
        }
    }
    let largest = tree_max(magnitude);
    let reciprocal = 1.0 / largest;
    let p = first_equal(&magnitude, largest);
    let at = p * stride;
    let Ok(pivot_row) = <[f64; L]>::try_from(&window[at + 1..at + 1 + L]) else {
        return p;
    };
    let sign = window[at].to_bits() & (1 << 63);
    let inv = f64::from_bits(reciprocal.to_bits() | sign);
    if let Some(u) = upper.get_mut(..2 * K + 2) {
        u[0] = window[at];
        u[1..=L].copy_from_slice(&pivot_row);
        u[L + 1..=2 * K].fill(0.0);
        u[2 * K + 1] = inv;
    }
    let mut rows = window.chunks_exact_mut(stride);
    let Some(top) = rows.next() else {
        return p;
    };
    if p != 0 {
        if let Some(other) = rows.nth(p - 1) {
            other[..=L].copy_from_slice(&top[..=L]);
        }
        rows = window[stride..].chunks_exact_mut(stride);
    }
    for (row, m) in rows.zip(multipliers) {
        let l = row[0] * inv;
        *m = l;
        // A zero multiplier changes nothing (up to the sign of zeros): no branch for it.
        if let Ok(row) = <&mut [f64; L]>::try_from(&mut row[1..=L]) {
            for c in 0..L {
                row[c] -= l * pivot_row[c];
            }
        }
    }
    p
}

/// `b ← L⁻¹ P b` over the columns `columns` of the factors `(pivots, multipliers, kl)` (the
/// columns before them applied already; `b` of the matrix's order): the row swaps and
/// multipliers of the elimination, column by column (the columns with all `K` multipliers
/// inside the matrix as fixed-length loops; `K = 0` is the general case).
#[inline(always)]
fn forward_substitute<const K: usize>(
    (pivots, multipliers, kl): (&[usize], &[f64], usize),
    b: &mut [f64],
    columns: core::ops::Range<usize>,
) {
    let n = b.len();
    let interior = if K > 0 { n.saturating_sub(K) } else { 0 };
    // `b[j]` as the column before left it, kept in a register: read back from memory it
    // would wait for its own store, and it is on the chain from one column to the next.
    let mut current = b.get(columns.start).copied().unwrap_or(0.0);
    for j in columns {
        let p = pivots[j];
        let bj = if p == j {
            current
        } else {
            core::mem::replace(&mut b[p], current)
        };
        b[j] = bj;
        let (m, t) = (&multipliers[j * kl..], &mut b[j + 1..]);
        match (m.first_chunk::<K>(), t.first_chunk_mut::<K>()) {
            (Some(m), Some(t)) if j < interior => {
                for r in 0..K {
                    t[r] -= bj * m[r];
                }
                current = t[0];
            }
            _ => {
                let rows = (j + kl).min(n - 1) - j;
                axpy(-bj, &multipliers[j * kl..j * kl + rows], &mut t[..rows]);
                current = t.first().copied().unwrap_or(0.0);
            }
        }
    }
}

/// `max |A_ij|` over the band of the row stored at `data[start..]` (its slots `0 ..= L`; the
/// fill slots right of them are zero until the elimination writes them), NaN ignored.
#[inline(always)]
fn band_max<const L: usize>(data: &[f64], start: usize) -> f64 {
    let Some(row) = data.get(start..start + L + 1) else {
        return 0.0;
    };
    let (mut even, mut odd) = (0.0, 0.0);
    for pair in row.chunks_exact(2) {
        (even, odd) = (max(pair[0].abs(), even), max(pair[1].abs(), odd));
    }
    let last = row[L].abs();
    max(last, max(even, odd))
}

/// `a` or `b`, whichever is larger (`b` if they are equal or either is NaN): one `maxsd`.
#[inline(always)]
fn max(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// The largest of `v` (no NaN), by a tree of comparisons of depth `⌈log₂ R⌉`: the order
/// does not change the result.
#[inline(always)]
fn tree_max<const R: usize>(mut v: [f64; R]) -> f64 {
    let mut len = R;
    while len > 1 {
        let half = len.div_ceil(2);
        for i in 0..len / 2 {
            v[i] = max(v[i + half], v[i]);
        }
        len = half;
    }
    v[0]
}

/// The first index of `value` in `v` (the last index if it is absent), without branches.
#[inline(always)]
fn first_equal<const R: usize>(v: &[f64; R], value: f64) -> usize {
    let mut first = R - 1;
    for i in (0..R - 1).rev() {
        if v[i] == value {
            first = i;
        }
    }
    first
}

/// `max |x_i|` (NaN entries ignored), with four running maxima so that it vectorises.
fn max_abs(x: &[f64]) -> f64 {
    let mut acc = [0.0_f64; 4];
    let chunks = x.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..4 {
            let v = c[k].abs();
            acc[k] = if v > acc[k] { v } else { acc[k] };
        }
    }
    let m = rest
        .iter()
        .fold(0.0_f64, |m, v| if v.abs() > m { v.abs() } else { m });
    acc.iter().fold(m, |m, &v| if v > m { v } else { m })
}

/// `x · y` over the common length, summed right to left in two interleaved sums (the
/// products of pairs `(k − 1, k)` from the right end, which vectorise; an odd first entry is
/// added last). In the back substitution the rightmost unknowns are the oldest: the newest
/// enter last, so only they are on the path from one row to the next.
#[inline(always)]
fn dot_from_the_right(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let (xs, ys) = (x.rchunks_exact(2), y.rchunks_exact(2));
    let first = match (xs.remainder(), ys.remainder()) {
        ([a], [b]) => a * b,
        _ => 0.0,
    };
    let mut sums = [0.0; 2];
    for (a, b) in xs.zip(ys) {
        sums[0] += a[0] * b[0];
        sums[1] += a[1] * b[1];
    }
    (sums[1] + sums[0]) + first
}

/// `y += a x` for slices of equal length (written so that the loop vectorises: one bounds
/// check, no iterator adapters).
#[inline(always)]
fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &mut y[..n]);
    for k in 0..n {
        y[k] += a * x[k];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seeded uniform numbers in `[−½, ½)` (a linear congruential generator).
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        }
    }

    fn dense_solve(a: &[Vec<f64>], b: &[f64]) -> Vec<f64> {
        // Gaussian elimination with full-column partial pivoting, for reference.
        let n = b.len();
        let mut m: Vec<Vec<f64>> = a.to_vec();
        let mut x = b.to_vec();
        for j in 0..n {
            let p = (j..n)
                .max_by(|&r, &s| m[r][j].abs().total_cmp(&m[s][j].abs()))
                .unwrap();
            m.swap(j, p);
            x.swap(j, p);
            for i in j + 1..n {
                let l = m[i][j] / m[j][j];
                for c in j..n {
                    m[i][c] -= l * m[j][c];
                }
                x[i] -= l * x[j];
            }
        }
        for i in (0..n).rev() {
            let s: f64 = (i + 1..n).map(|c| m[i][c] * x[c]).sum();
            x[i] = (x[i] - s) / m[i][i];
        }
        x
    }

    /// A block-tridiagonal saddle-point matrix whose diagonal blocks are all singular
    /// (zero), yet nonsingular: block elimination without pivoting across blocks fails on
    /// it, band LU with partial pivoting must not.
    #[test]
    fn nonsingular_matrix_with_singular_diagonal_blocks() {
        let (blocks, bs) = (6, 2);
        let n = blocks * bs;
        let mut dense = vec![vec![0.0; n]; n];
        let mut rnd = uniform(1);
        for k in 0..blocks {
            for i in 0..bs {
                for j in 0..bs {
                    if k + 1 < blocks {
                        let v = rnd() + if i == j { 2.0 } else { 0.0 };
                        dense[k * bs + i][(k + 1) * bs + j] = v;
                        dense[(k + 1) * bs + j][k * bs + i] = v; // symmetric, indefinite
                    }
                }
            }
        }
        let (kl, ku) = (2 * bs - 1, 2 * bs - 1);
        let mut band = BandMatrix::zeros(n, kl, ku);
        for i in 0..n {
            for j in 0..n {
                if dense[i][j] != 0.0 {
                    assert!(band.in_band(i, j));
                    band.add(i, j, dense[i][j]);
                }
            }
        }
        for k in 0..blocks {
            assert!(band.get(k * bs, k * bs) == 0.0 && band.get(k * bs + 1, k * bs + 1) == 0.0);
        }
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let want = dense_solve(&dense, &b);
        let mut ax = vec![0.0; n];
        band.mul_vec(&want, &mut ax);
        let mut x = b.clone();
        band.factor().expect("nonsingular");
        band.solve_in_place(&mut x).unwrap();
        for i in 0..n {
            assert!(
                (x[i] - want[i]).abs() < 1e-12 * (1.0 + want[i].abs()),
                "{i}"
            );
            assert!((ax[i] - b[i]).abs() < 1e-12);
        }
    }

    /// The fixed-width path (`kl = ku` in the dispatch list) and the general one
    /// ([`BandMatrix::eliminate_columns`] for every column) must agree to the last bit, on a
    /// saddle-point matrix whose pivoting crosses blocks, for several widths.
    #[test]
    fn fixed_width_factorisation_is_the_general_one_bit_for_bit() {
        let mut rnd = uniform(7);
        for (k, n) in [(3, 40), (7, 103), (11, 60), (7, 12)] {
            let mut fixed = BandMatrix::zeros(n, k, k);
            for i in 0..n {
                for j in i.saturating_sub(k)..(i + k + 1).min(n) {
                    // Zero diagonal blocks of 2 × 2, some exact zeros elsewhere.
                    let v = if i / 2 == j / 2 || (i + j) % 5 == 0 {
                        0.0
                    } else {
                        rnd()
                    };
                    fixed.add(i, j, v);
                }
            }
            let mut general = fixed.clone();
            let b: Vec<f64> = (0..n).map(|i| (i as f64).cos()).collect();
            fixed.factor().expect("nonsingular");
            general.max_abs = max_abs(&general.data);
            general
                .eliminate_columns(0, 1e-14 * general.max_abs)
                .expect("nonsingular");
            general.factored = true;
            assert_eq!(fixed.pivots, general.pivots, "kl = {k}");
            assert_eq!(fixed.max_abs.to_bits(), general.max_abs.to_bits());
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(&fixed.multipliers),
                bits(&general.multipliers),
                "kl = {k}"
            );
            assert_eq!(bits(&fixed.upper), bits(&general.upper), "kl = {k}");
            let (mut x, mut y) = (b.clone(), b.clone());
            fixed.solve_in_place(&mut x).unwrap();
            general.solve_in_place(&mut y).unwrap();
            assert_eq!(bits(&x), bits(&y), "kl = {k}");
        }
    }

    /// On matrices with the block rows of the full discretisation ([`block_rows`]) the blocked
    /// factorisation pivots as the plain one and solves to the same numbers, and so does the
    /// factorisation of rows produced block by block.
    #[test]
    fn blocked_factorisation_is_the_plain_one() {
        let mut rnd = uniform(11);
        // The last four are long enough for the produced factorisation to slide its window.
        let shapes = [(2, 0, 9), (2, 2, 7), (4, 0, 12), (4, 2, 10), (6, 1, 6)];
        for (b, k, blocks) in
            shapes
                .into_iter()
                .chain([(2, 0, 89), (2, 2, 89), (4, 0, 150), (4, 2, 150)])
        {
            let mut plain = block_rows((b, k, blocks), &mut rnd);
            let n = plain.n;
            let mut blocked = plain.clone();
            let produced = factor_block_by_block(&plain, b, b * (blocks - 1), b);
            let at_once = factor_block_by_block(&plain, b, b * (blocks - 1), n);
            assert_eq!(at_once.upper, produced.upper, "b = {b}, k = {k}");
            plain.factor().expect("nonsingular");
            blocked
                .factor_in_blocks(b, b * (blocks - 1))
                .expect("nonsingular");
            assert_eq!(plain.pivots, blocked.pivots, "b = {b}, k = {k}");
            assert_eq!(blocked.upper, produced.upper, "b = {b}, k = {k}");
            assert_eq!(blocked.multipliers, produced.multipliers);
            assert_eq!(blocked.pivots, produced.pivots);
            assert_eq!(blocked.max_abs, produced.max_abs);
            assert!(
                plain
                    .pivots
                    .iter()
                    .enumerate()
                    .any(|(j, &p)| p >= (j / b + 1) * b)
            );
            let rhs: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
            let (mut x, mut y) = (rhs.clone(), rhs);
            plain.solve_in_place(&mut x).unwrap();
            blocked.solve_in_place(&mut y).unwrap();
            assert_eq!(x, y, "b = {b}, k = {k}");
        }
    }

    /// A matrix with the block rows of the full discretisation for `(b, k, blocks)`: blocks
    /// of `b` rows, block `m` over the columns `b(m − 1) .. b(m + 2)`, the last block `b + k`
    /// rows over the last `2b + k` columns; zero 2 × 2 diagonal blocks, so that pivoting
    /// crosses blocks, and the other entries from `rnd`.
    fn block_rows(
        (b, k, blocks): (usize, usize, usize),
        rnd: &mut impl FnMut() -> f64,
    ) -> BandMatrix {
        let (n, kl) = (b * (blocks + 1) + k, 2 * b - 1 + k);
        let mut band = BandMatrix::zeros(n, kl, kl);
        for i in 0..n {
            let m = (i / b).min(blocks);
            let (lo, hi) = if m == blocks {
                (b * (blocks - 1), n)
            } else {
                ((b * m).saturating_sub(b), (b * (m + 2)).min(n))
            };
            for j in lo..hi {
                assert!(band.add(i, j, if i / 2 == j / 2 { 0.0 } else { rnd() }));
            }
        }
        band
    }

    /// `source` factorised by [`BandMatrix::factor_as_produced`] (blocks of `b`), its rows
    /// written `per_call` at a time (a row requested after the elimination has written into
    /// it would undo the elimination there: the factors would differ); checks that the
    /// window slides on a long matrix written block by block.
    fn factor_block_by_block(
        source: &BandMatrix,
        b: usize,
        columns: usize,
        per_call: usize,
    ) -> BandMatrix {
        let mut band = BandMatrix::zeros(source.n, source.kl, source.ku);
        let (n, w) = (source.n, source.width);
        let (mut rows, mut slid) = (0, false);
        let mut produce = |band: &mut BandMatrix| {
            let end = (rows + per_call).min(n);
            slid |= band.base > 0;
            let slots = band.row_at(rows)..band.row_at(end);
            band.data[slots].copy_from_slice(&source.data[rows * w..end * w]);
            rows = end;
            Some(end)
        };
        band.factor_as_produced(b, columns, &mut produce)
            .expect("nonsingular");
        assert!(
            slid || n <= WINDOW_ROWS_PER_SLOT * w || per_call > b,
            "n = {n}: the window did not slide"
        );
        assert_eq!(band.base, 0);
        band
    }

    /// The forward substitution taken along with the factorisation, rows and right-hand side
    /// written block by block, leaves the back substitution to solve as the plain solve does
    /// (the window sliding on the longer matrices; widths with and without kernels).
    #[test]
    fn forward_substitution_along_the_factorisation_is_the_solve() {
        let mut rnd = uniform(5);
        for (b, k, blocks) in [(2, 0, 9), (4, 2, 10), (2, 2, 89), (4, 0, 150), (10, 0, 8)] {
            let mut plain = block_rows((b, k, blocks), &mut rnd);
            let (n, kl) = (plain.n, plain.kl);
            let rhs: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
            let mut along = BandMatrix::zeros(n, kl, kl);
            let (w, mut rows) = (plain.width, 0);
            let mut produce = |band: &mut BandMatrix| {
                let end = (rows + b).min(n);
                let slots = band.row_at(rows)..band.row_at(end);
                band.data[slots].copy_from_slice(&plain.data[rows * w..end * w]);
                band.rhs_mut(rows..end).copy_from_slice(&rhs[rows..end]);
                rows = end;
                Some(end)
            };
            along
                .factor_and_forward(b, b * (blocks - 1), &mut produce)
                .expect("nonsingular");
            plain.factor().expect("nonsingular");
            let (mut x, mut y) = (rhs.clone(), vec![f64::NAN; n]);
            plain.solve_in_place(&mut x).unwrap();
            along.solve_forwarded(&mut y).unwrap();
            assert_eq!(x, y, "b = {b}, k = {k}");
            // Only the factorisation that took it along has a right-hand side to finish.
            assert_eq!(plain.solve_forwarded(&mut y), Err(NotFactored));
        }
    }

    /// A producer that stops ends the factorisation, which reports how far it got.
    #[test]
    fn a_failing_producer_stops_the_factorisation() {
        let mut band = BandMatrix::zeros(12, 3, 3);
        let mut calls = 0_usize;
        let result = band.factor_as_produced(2, 8, &mut |band| {
            calls += 1;
            for i in 2 * (calls - 1)..2 * calls {
                band.set_row(i, i.saturating_sub(1), &[1.0, 2.0]);
            }
            (calls < 3).then_some(2 * calls)
        });
        assert_eq!(result, Err(FactorError::Stopped { rows: 4 }));
        assert_eq!(calls, 3);
        assert!(band.solve_in_place(&mut [0.0; 12]).is_err());
    }

    /// The structure `factor_in_blocks` relies on is checked on every block its columns reach:
    /// a block that meets none of them but supplies rows to them (block 1's rows reach the
    /// eliminations of block 0's columns) must keep to its columns too.
    #[test]
    fn rows_outside_their_blocks_are_detected() {
        let (b, n) = (2, 14);
        let mut band = BandMatrix::zeros(n, 5, 5);
        for i in 0..n {
            let m = i / b;
            for j in (b * m).saturating_sub(b)..(b * (m + 2)).min(n) {
                band.add(i, j, 1.0 + (i + j) as f64);
            }
        }
        assert!(band.has_blocks_in(b, 4, 0..n));
        assert!(band.add(3, 8, 0.5));
        assert!(!band.has_blocks_in(b, 4, 0..n));
    }

    #[test]
    fn singular_matrix_is_reported() {
        let mut band = BandMatrix::zeros(4, 1, 1);
        for i in 0..4 {
            band.add(i, i, 1.0);
        }
        band.add(2, 1, 0.0);
        let mut b2 = BandMatrix::zeros(4, 1, 1);
        // Rows 1 and 2 equal: [0 1 1 0].
        b2.add(0, 0, 1.0);
        b2.add(1, 1, 1.0);
        b2.add(1, 2, 1.0);
        b2.add(2, 1, 1.0);
        b2.add(2, 2, 1.0);
        b2.add(3, 3, 1.0);
        assert!(band.factor().is_ok());
        assert_eq!(b2.factor(), Err(SingularPivot { row: 2 }));
    }

    #[test]
    fn a_whole_row_replaces_everything_in_its_row_and_nothing_else() {
        let mut band = BandMatrix::zeros(6, 1, 1);
        for i in 0..6_usize {
            for j in i.saturating_sub(1)..(i + 2).min(6) {
                band.add(i, j, 9.0);
            }
        }
        assert!(band.set_row(2, 2, &[5.0, 6.0]));
        assert_eq!(
            (band.get(2, 1), band.get(2, 2), band.get(2, 3)),
            (0.0, 5.0, 6.0)
        );
        assert_eq!((band.get(1, 2), band.get(3, 2)), (9.0, 9.0));
        assert!(!band.set_row(2, 0, &[1.0, 2.0, 3.0]));
        assert_eq!(band.get(2, 2), 5.0);
        band.clear_rows(3..5);
        assert_eq!(
            (band.get(3, 3), band.get(4, 5), band.get(5, 5)),
            (0.0, 0.0, 9.0)
        );
    }

    #[test]
    fn entries_outside_the_band_are_refused_not_written() {
        let mut band = BandMatrix::zeros(6, 1, 1);
        assert!(band.add(1, 2, 1.0));
        assert!(!band.add(0, 4, 1.0));
        assert!(!band.add(9, 9, 1.0));
        assert_eq!(band.get(0, 4), 0.0);
        let m = nalgebra::SMatrix::<f64, 2, 2>::new(1.0, 2.0, 3.0, 4.0);
        assert!(band.add_matrix(2, 2, &m, -1.0));
        assert_eq!(band.get(3, 2), -3.0);
        assert!(!band.add_matrix(0, 3, &m, 1.0));
        assert_eq!(band.get(0, 3), 0.0);
    }
}
