//! Small dense matrices of size `P·d × P·d` on the stack, and LU with partial pivoting on
//! row-major slices. The shooting drivers and the flow's implicit step need nothing larger:
//! `2d × 2d` (P = 2) for one step, `4d × 4d` (P = 4) for step sensitivities and the bordered
//! shooting systems (`2d + k ≤ 4d` unknowns).

use crate::state::{Block, State};

/// A `(P·D) × (P·D)` matrix stored row-major in nested arrays (no heap; const-generic sizes
/// without `generic_const_exprs`): entry `(r·D + i, c·D + j)` is `a[r][i][c][j]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Square<const D: usize, const P: usize>(pub [[[[f64; D]; P]; D]; P]);

impl<const D: usize, const P: usize> Square<D, P> {
    /// Order `P·D`.
    pub const N: usize = P * D;

    /// The zero matrix.
    pub fn zeros() -> Self {
        Self([[[[0.0; D]; P]; D]; P])
    }

    /// The identity.
    pub fn identity() -> Self {
        let mut m = Self::zeros();
        for i in 0..Self::N {
            m.set(i, i, 1.0);
        }
        m
    }

    /// Entry `(i, j)`.
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.0[i / D][i % D][j / D][j % D]
    }

    /// Sets entry `(i, j)`.
    #[inline]
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        self.0[i / D][i % D][j / D][j % D] = v;
    }

    /// The entries, row-major with row stride `P·D`.
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        self.0
            .as_flattened_mut()
            .as_flattened_mut()
            .as_flattened_mut()
    }

    /// The entries, row-major with row stride `P·D`.
    pub fn as_slice(&self) -> &[f64] {
        self.0.as_flattened().as_flattened().as_flattened()
    }

    /// `A B`.
    pub fn mul(&self, b: &Self) -> Self {
        self.mul_columns(b, Self::N)
    }

    /// The first `cols` columns of `A B` (the others zero): a chained sensitivity with respect
    /// to fewer parameters than its order needs no more.
    pub fn mul_columns(&self, b: &Self, cols: usize) -> Self {
        let n = Self::N;
        let mut out = Self::zeros();
        let (a, bs) = (self.as_slice(), b.as_slice());
        let o = out.as_mut_slice();
        for i in 0..n {
            let row = &mut o[i * n..i * n + cols];
            for k in 0..n {
                let aik = a[i * n + k];
                if aik != 0.0 {
                    for (r, bkj) in row.iter_mut().zip(&bs[k * n..k * n + cols]) {
                        *r += aik * bkj;
                    }
                }
            }
        }
        out
    }

    /// `Aᵀ`.
    pub fn transpose(&self) -> Self {
        let mut out = Self::zeros();
        for i in 0..Self::N {
            for j in 0..Self::N {
                out.set(j, i, self.get(i, j));
            }
        }
        out
    }

    /// Copies the `2d × 2d` block `b` to block position `(r, c)` (in units of `2d`).
    pub fn set_block(&mut self, r: usize, c: usize, b: &Block<D>) {
        for i in 0..2 * D {
            for j in 0..2 * D {
                self.set(r * 2 * D + i, c * 2 * D + j, b.get(i, j));
            }
        }
    }

    /// The `2d × 2d` block at block position `(r, c)`.
    pub fn block(&self, r: usize, c: usize) -> Block<D> {
        let mut b = Block::zeros();
        for i in 0..2 * D {
            for j in 0..2 * D {
                b.0[i / D][j / D][(i % D, j % D)] = self.get(r * 2 * D + i, c * 2 * D + j);
            }
        }
        b
    }
}

/// A pivot that is zero (or not finite): the matrix is singular to working precision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Singular {
    /// Row of the failing pivot.
    pub row: usize,
}

/// LU factorisation with partial pivoting (whole-row interchanges, as LAPACK's `getrf`) of
/// the leading `n × n` block of the row-major `a` (row stride `stride`), in place: `U` on and
/// above the diagonal, the multipliers of `L` below, the interchange of step `c` in
/// `pivots[c]`. A pivot at most `1e-14 · max |A|` (or not finite) counts as singular.
// Inlined so that each caller's constant order and stride specialise the loops (a 2d × 2d
// step Jacobian is factorised once per implicit iteration).
#[inline(always)]
pub fn factor_in_place(
    a: &mut [f64],
    stride: usize,
    n: usize,
    pivots: &mut [usize],
) -> Result<(), Singular> {
    let scale = (a.chunks(stride).take(n))
        .flat_map(|row| &row[..n])
        .fold(0.0_f64, |m, x| m.max(x.abs()));
    let tiny = 1e-14 * scale;
    for c in 0..n {
        let column = |i: usize| a[i * stride + c].abs();
        let p = (c + 1..n).fold(c, |p, i| if column(i) > column(p) { i } else { p });
        pivots[c] = p;
        let pivot = a[p * stride + c];
        if !pivot.is_finite() || pivot.abs() <= tiny {
            return Err(Singular { row: c });
        }
        if p != c {
            let (upper, lower) = a.split_at_mut(p * stride);
            upper[c * stride..c * stride + n].swap_with_slice(&mut lower[..n]);
        }
        let inv = 1.0 / pivot;
        // Rows below the pivot row, each minus its multiple of the pivot row.
        let (upper, lower) = a.split_at_mut((c + 1) * stride);
        let pivot_row = &upper[c * stride + c + 1..c * stride + n];
        for row in lower.chunks_mut(stride).take(n - c - 1) {
            let l = row[c] * inv;
            row[c] = l;
            if l != 0.0 {
                for (x, u) in row[c + 1..n].iter_mut().zip(pivot_row) {
                    *x -= l * u;
                }
            }
        }
    }
    Ok(())
}

/// Solves `A x = b` with the factors of [`factor_in_place`]; `b[..n]` becomes `x`.
#[inline(always)]
pub fn substitute_in_place(a: &[f64], stride: usize, n: usize, pivots: &[usize], b: &mut [f64]) {
    // Rows were interchanged whole during the factorisation: P first, then L, then U.
    for c in 0..n {
        b.swap(c, pivots[c]);
    }
    for i in 1..n {
        let row = &a[i * stride..i * stride + i];
        let s: f64 = row.iter().zip(&b[..i]).map(|(l, x)| l * x).sum();
        b[i] -= s;
    }
    for i in (0..n).rev() {
        let row = &a[i * stride + i + 1..i * stride + n];
        let s: f64 = row.iter().zip(&b[i + 1..n]).map(|(u, x)| u * x).sum();
        b[i] = (b[i] - s) / a[i * stride + i];
    }
}

/// Solves `A X = B` for `cols` right-hand sides at once with the factors of
/// [`factor_in_place`]: `b` is row-major `n × cols` (row stride `cols`) and becomes `X`.
#[inline(always)]
pub fn substitute_columns(
    a: &[f64],
    stride: usize,
    (n, pivots): (usize, &[usize]),
    b: &mut [f64],
    cols: usize,
) {
    let row = |i: usize| i * cols..(i + 1) * cols;
    for c in 0..n {
        let p = pivots[c];
        if p != c {
            let (upper, lower) = b.split_at_mut(p * cols);
            upper[row(c)].swap_with_slice(&mut lower[..cols]);
        }
    }
    for k in 0..n {
        let (upper, lower) = b.split_at_mut((k + 1) * cols);
        let xk = &upper[row(k)];
        for (i, target) in (k + 1..n).zip(lower.chunks_mut(cols)) {
            let l = a[i * stride + k];
            if l != 0.0 {
                target.iter_mut().zip(xk).for_each(|(t, x)| *t -= l * x);
            }
        }
    }
    for k in (0..n).rev() {
        let (upper, lower) = b.split_at_mut(k * cols);
        let xk = &mut lower[..cols];
        let inv = 1.0 / a[k * stride + k];
        xk.iter_mut().for_each(|x| *x *= inv);
        for (i, target) in upper.chunks_mut(cols).enumerate() {
            let u = a[i * stride + k];
            if u != 0.0 {
                target.iter_mut().zip(&*xk).for_each(|(t, x)| *t -= u * x);
            }
        }
    }
}

/// LU factors of a `2d × 2d` matrix for repeated solves.
#[derive(Clone, Copy, Debug)]
pub struct BlockLu<const D: usize> {
    lu: Square<D, 2>,
    pivots: [[usize; D]; 2],
    /// The equilibration `R J C` that was factorised (see [`equilibrate`]).
    row_weight: [[f64; D]; 2],
    column_weight: [[f64; D]; 2],
}

impl<const D: usize> BlockLu<D> {
    /// Factorises `J` (equilibrated, partial pivoting).
    pub fn new(j: &Block<D>) -> Result<Self, Singular> {
        let mut lu = Square::<D, 2>::zeros();
        lu.set_block(0, 0, j);
        let (mut row_weight, mut column_weight) = ([[1.0; D]; 2], [[1.0; D]; 2]);
        let weights = (
            row_weight.as_flattened_mut(),
            column_weight.as_flattened_mut(),
        );
        equilibrate(lu.as_mut_slice(), 2 * D, 2 * D, weights);
        let mut pivots = [[0usize; D]; 2];
        factor_in_place(lu.as_mut_slice(), 2 * D, 2 * D, pivots.as_flattened_mut())?;
        Ok(Self {
            lu,
            pivots,
            row_weight,
            column_weight,
        })
    }

    /// `J⁻¹ b`.
    pub fn solve(&self, rhs: &State<D>) -> State<D> {
        let mut b = [[0.0; D]; 2];
        b[0].copy_from_slice(rhs.q.as_slice());
        b[1].copy_from_slice(rhs.lam.as_slice());
        let b = b.as_flattened_mut();
        for (x, w) in b.iter_mut().zip(self.row_weight.as_flattened()) {
            *x *= w;
        }
        let lu = self.lu.0.as_flattened().as_flattened().as_flattened();
        substitute_in_place(lu, 2 * D, 2 * D, self.pivots.as_flattened(), b);
        for (x, c) in b.iter_mut().zip(self.column_weight.as_flattened()) {
            *x *= c;
        }
        State::from_slice(b)
    }

    /// `J⁻¹ B` for a `2d × 2d` `B`.
    pub fn solve_block(&self, b: &Block<D>) -> Block<D> {
        let mut out = Block::zeros();
        for j in 0..2 * D {
            let col = State::new(
                crate::state::Vector::from_fn(|i, _| b.get(i, j)),
                crate::state::Vector::from_fn(|i, _| b.get(D + i, j)),
            );
            let x = self.solve(&col);
            for i in 0..D {
                out.0[0][j / D][(i, j % D)] = x.q[i];
                out.0[1][j / D][(i, j % D)] = x.lam[i];
            }
        }
        out
    }
}

/// The power of two at most `x` (`x` positive, normal and finite; 1 otherwise): a weight that
/// scales without rounding.
#[inline]
pub(crate) fn power_of_two(x: f64) -> f64 {
    if x.is_normal() && x > 0.0 {
        f64::from_bits(x.to_bits() & 0xfff0_0000_0000_0000)
    } else {
        1.0
    }
}

/// Equilibrates the leading `n × n` block of the row-major `a` (row stride `stride`) in
/// place: row `i` times `rows[i] = 1 / max_j |a_ij|`, then column `j` times
/// `columns[j] = 1 / max_i |a_ij|`, both rounded to powers of two. Solve `(R A C) y = R b`
/// and take `x = C y`: the pivots of a factorisation of `R A C`, and its test for a singular
/// pivot, no longer depend on the units of the rows and unknowns (the `q` and `λ` parts of a
/// step's equations are `1/h` against `h b` apart).
pub fn equilibrate(
    a: &mut [f64],
    stride: usize,
    n: usize,
    (rows, columns): (&mut [f64], &mut [f64]),
) {
    for (i, w) in rows[..n].iter_mut().enumerate() {
        let row = &mut a[i * stride..i * stride + n];
        *w = power_of_two(1.0 / row.iter().fold(0.0_f64, |m, x| m.max(x.abs())));
        row.iter_mut().for_each(|x| *x *= *w);
    }
    for (j, c) in columns[..n].iter_mut().enumerate() {
        let largest = (0..n).fold(0.0_f64, |m, i| m.max(a[i * stride + j].abs()));
        *c = power_of_two(1.0 / largest);
        (0..n).for_each(|i| a[i * stride + j] *= *c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_match() {
        let mut j = Block::<2>::zeros();
        let vals = [
            [0.0, 2.0, 1.0, -1.0],
            [1.0, 0.0, 3.0, 0.5],
            [0.0, 1.0, 0.0, 2.0],
            [4.0, 0.0, 1.0, 0.0],
        ];
        for i in 0..4 {
            for k in 0..4 {
                j.0[i / 2][k / 2][(i % 2, k % 2)] = vals[i][k];
            }
        }
        let b = State::from_slice(&[1.0, 2.0, 3.0, 4.0]);
        let x1 = BlockLu::new(&j).unwrap().solve(&b);
        // The same system as a 4d-strided slice (as the shooting drivers use it).
        let mut big = Square::<2, 4>::zeros();
        big.set_block(0, 0, &j);
        let mut rhs = [1.0, 2.0, 3.0, 4.0];
        let mut pivots = [0usize; 4];
        factor_in_place(big.as_mut_slice(), 8, 4, &mut pivots).unwrap();
        substitute_in_place(big.as_mut_slice(), 8, 4, &pivots, &mut rhs);
        let x2 = State::<2>::from_slice(&rhs);
        let back = j.mul_state(&x1);
        for i in 0..2 {
            assert!((back.q[i] - b.q[i]).abs() < 1e-14 && (back.lam[i] - b.lam[i]).abs() < 1e-14);
            assert!((x1.q[i] - x2.q[i]).abs() < 1e-14 && (x1.lam[i] - x2.lam[i]).abs() < 1e-14);
        }
        let inv = BlockLu::new(&j).unwrap().solve_block(&j);
        for i in 0..4 {
            for k in 0..4 {
                assert!((inv.get(i, k) - if i == k { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
        assert!(BlockLu::new(&Block::<2>::zeros()).is_err());
    }
}
