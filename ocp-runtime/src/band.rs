//! LU factorisation of banded matrices with partial pivoting (LAPACK's `dgbtrf` scheme).
//!
//! The discrete optimality system is block tridiagonal and indefinite (a Hamiltonian
//! saddle-point system): elimination that pivots only inside diagonal blocks can break down
//! on a nonsingular matrix. Pivoting across the whole band cannot, and costs
//! `O(n · kl · (kl + ku))` time and `O(n · (2 kl + ku))` memory.
//!
//! Storage is by rows: row `i` keeps columns `i − kl ..= i + kl + ku` (the `kl` extra columns
//! hold the fill that row interchanges bring in).

use alloc::{vec, vec::Vec};

/// A square banded matrix with `kl` sub- and `ku` super-diagonals, factorised in place.
#[derive(Clone, Debug)]
pub struct BandMatrix {
    n: usize,
    kl: usize,
    ku: usize,
    width: usize,
    data: Vec<f64>,
    /// Multipliers of the elimination: `kl` per column.
    multipliers: Vec<f64>,
    pivots: Vec<usize>,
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
            multipliers: vec![0.0; n * kl],
            pivots: vec![0; n],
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

    #[inline]
    fn index(&self, i: usize, j: usize) -> usize {
        debug_assert!(j + self.kl >= i && j <= i + self.kl + self.ku);
        i * self.width + (j + self.kl - i)
    }

    /// Whether `(i, j)` lies inside the band `i − kl ≤ j ≤ i + ku`.
    pub fn in_band(&self, i: usize, j: usize) -> bool {
        i < self.n && j < self.n && j + self.kl >= i && j <= i + self.ku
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

    /// Rows `a < b` of the storage, both mutable.
    fn two_rows(&mut self, a: usize, b: usize) -> (&mut [f64], &mut [f64]) {
        let w = self.width;
        let (head, tail) = self.data.split_at_mut(b * w);
        (&mut head[a * w..(a + 1) * w], &mut tail[..w])
    }

    /// Factorises `P A = L U` in place. A pivot of magnitude at most `1e-14 · max |A|` (or
    /// not finite) is reported as singular.
    pub fn factor(&mut self) -> Result<(), SingularPivot> {
        let (n, kl, ku) = (self.n, self.kl, self.ku);
        let scale = max_abs(&self.data);
        self.max_abs = scale;
        let tiny = 1e-14 * scale;
        for j in 0..n {
            let last_row = (j + kl).min(n - 1);
            let last_col = (j + kl + ku).min(n - 1);
            // Pivot: largest |A[i][j]| among rows j..=j+kl (column j sits at offset
            // j + kl − i of row i).
            // Row i holds column j at i·w + j + kl − i: a stride of w − 1 down the column.
            let w = self.width;
            let column = self.data[j * w + kl..].iter().step_by(w - 1);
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
                self.factored = false;
                return Err(SingularPivot { row: j });
            }
            let len = last_col - j + 1; // columns j..=last_col
            if p != j {
                let (row_j, row_p) = self.two_rows(j, p);
                let off_p = j + kl - p;
                row_j[kl..kl + len].swap_with_slice(&mut row_p[off_p..off_p + len]);
            }
            // Eliminate below the pivot: one split of the storage per column (row j above,
            // rows j+1..=last_row below), the multiplier by the reciprocal pivot.
            let (head, tail) = self.data.split_at_mut((j + 1) * w);
            let row_j = &head[j * w..];
            let inv = 1.0 / row_j[kl];
            let src = &row_j[kl + 1..kl + len];
            let multipliers = &mut self.multipliers[j * kl..(j + 1) * kl];
            let rows = last_row - j;
            if !eliminate_fixed(tail, (w, kl), rows, src, inv, multipliers) {
                for (r, m) in multipliers[..rows].iter_mut().enumerate() {
                    let off = r * w + (kl - 1 - r);
                    let l = tail[off] * inv;
                    tail[off] = 0.0;
                    if l != 0.0 {
                        axpy(-l, src, &mut tail[off + 1..off + len]);
                    }
                    *m = l;
                }
            }
        }
        self.factored = true;
        Ok(())
    }

    /// Solves `A x = b` in place (`b` becomes `x`, of length at least `n`) with the
    /// factorisation; an error (and `b` untouched) without a successful [`Self::factor`].
    pub fn solve_in_place(&self, b: &mut [f64]) -> Result<(), NotFactored> {
        if !self.factored || b.len() < self.n {
            return Err(NotFactored);
        }
        macro_rules! widths {
            ($($kl:literal)*) => {
                match (self.kl, self.ku) {
                    $(($kl, $kl) => self.substitute::<$kl>(b),)*
                    _ => self.substitute::<0>(b),
                }
            };
        }
        // kl = ku = 4d − 1 + k for d ≤ 4 and k ≤ 2d terminal multipliers.
        widths!(3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23);
        Ok(())
    }

    /// The forward and back substitutions of [`Self::solve_in_place`]; for `K = kl = ku > 0`
    /// the rows away from the end run as fixed-length loops (`K` multipliers, `2K` entries
    /// right of the diagonal), `K = 0` is the general case.
    #[inline(always)]
    fn substitute<const K: usize>(&self, b: &mut [f64]) {
        let (n, kl, ku) = (self.n, self.kl, self.ku);
        for j in 0..n {
            let p = self.pivots[j];
            if p != j {
                b.swap(j, p);
            }
            let bj = b[j];
            if bj == 0.0 {
                continue;
            }
            let rows = (j + kl).min(n - 1) - j;
            let multipliers = &self.multipliers[j * kl..j * kl + rows];
            let target = &mut b[j + 1..j + 1 + rows];
            match (
                <&[f64; K]>::try_from(multipliers),
                <&mut [f64; K]>::try_from(target),
            ) {
                (Ok(m), Ok(t)) if K > 0 => {
                    for r in 0..K {
                        t[r] -= bj * m[r];
                    }
                }
                _ => axpy(-bj, multipliers, &mut b[j + 1..j + 1 + rows]),
            }
        }
        for i in (0..n).rev() {
            let hi = (i + kl + ku).min(n - 1);
            let row = &self.data[i * self.width + kl..i * self.width + kl + (hi - i) + 1];
            let (pivot, right) = (row[0], &row[1..]);
            let x = &b[i + 1..=hi];
            let s = match fixed_halves::<K>(right).zip(fixed_halves::<K>(x)) {
                Some(((a0, a1), (x0, x1))) if K > 0 => {
                    // Left to right, as the general case: the same rounding for every width.
                    let mut sum = 0.0;
                    for k in 0..K {
                        sum += a0[k] * x0[k];
                    }
                    for k in 0..K {
                        sum += a1[k] * x1[k];
                    }
                    sum
                }
                _ => dot(right, x),
            };
            b[i] = (b[i] - s) / pivot;
        }
    }
}

/// `x` as two arrays of `K` entries, if it has exactly `2K`.
#[inline(always)]
fn fixed_halves<const K: usize>(x: &[f64]) -> Option<(&[f64; K], &[f64; K])> {
    if x.len() != 2 * K {
        return None;
    }
    let (a, b) = x.split_at(K);
    Some((a.try_into().ok()?, b.try_into().ok()?))
}

/// The elimination below a pivot for the common widths: `src` (the pivot row right of the
/// pivot) of a length known at compile time, so that each row update is a fixed-length,
/// unrolled and vectorised loop. Returns `false` (and does nothing) for another length.
#[inline(always)]
fn eliminate_fixed(
    tail: &mut [f64],
    (w, kl): (usize, usize),
    rows: usize,
    src: &[f64],
    inv: f64,
    multipliers: &mut [f64],
) -> bool {
    macro_rules! widths {
        ($($l:literal)*) => {
            match src.len() {
                $($l => eliminate_rows::<$l>(tail, (w, kl), rows, src, inv, multipliers),)*
                _ => return false,
            }
        };
    }
    // kl + ku = 8d − 2 + 2k for d ≤ 4 and k ≤ 2d terminal multipliers.
    widths!(6 8 10 12 14 16 18 20 22 24 26 28 30 32 34 36 38 40 42 44 46);
    true
}

/// [`eliminate_fixed`] for one width `L`.
#[inline(always)]
fn eliminate_rows<const L: usize>(
    tail: &mut [f64],
    (w, kl): (usize, usize),
    rows: usize,
    src: &[f64],
    inv: f64,
    multipliers: &mut [f64],
) {
    let Ok(src) = <&[f64; L]>::try_from(src) else {
        return;
    };
    for (r, m) in multipliers[..rows].iter_mut().enumerate() {
        let off = r * w + (kl - 1 - r);
        let l = tail[off] * inv;
        tail[off] = 0.0;
        *m = l;
        if l != 0.0 {
            if let Ok(row) = <&mut [f64; L]>::try_from(&mut tail[off + 1..off + 1 + L]) {
                for k in 0..L {
                    row[k] -= l * src[k];
                }
            }
        }
    }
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

/// `x · y` over the common length, summed left to right (no iterator adapters, one bounds
/// check).
#[inline(always)]
fn dot(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let mut sum = 0.0;
    for k in 0..n {
        sum += x[k] * y[k];
    }
    sum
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
        let mut seed = 1u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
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
