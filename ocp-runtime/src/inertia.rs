//! Inertia of symmetric indefinite matrices: dense, and banded with fixed pivot blocks, in
//! O(n · bw²) (MATH.md §9).
//!
//! By Sylvester's law of inertia a congruence `K = L D Lᵀ` keeps the numbers of positive,
//! negative and zero eigenvalues; by Haynsworth's formula eliminating a nonsingular block `P`
//! splits them as `In(K) = In(P) + In(K / P)` (the Schur complement). The band elimination
//! below eliminates one pivot block at a time (a dense symmetric window around it), each with
//! Bunch–Kaufman pivoting (1 × 1 and 2 × 2 pivots, interchanges inside the block only, so the
//! band is kept) and adds up the inertias of the pivots.
//!
//! The pivot blocks matter: the discrete action's Hessian has a singular `λλ` block when the
//! system is under-actuated, so a block `(λ_k)` alone can be singular while `(λ_k, q_{k+1})`,
//! coupled through `−λ̇·q̇`, is not.

use alloc::{vec, vec::Vec};

/// Numbers of positive, negative and zero eigenvalues of a symmetric matrix.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Inertia {
    /// Positive eigenvalues.
    pub positive: usize,
    /// Negative eigenvalues.
    pub negative: usize,
    /// Zero eigenvalues (to working precision).
    pub zero: usize,
}

impl core::ops::Add for Inertia {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            positive: self.positive + o.positive,
            negative: self.negative + o.negative,
            zero: self.zero + o.zero,
        }
    }
}

impl core::ops::AddAssign for Inertia {
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

/// A pivot block was singular to working precision: its inertia (and, when the matrix is
/// nonsingular, the elimination order's) cannot be read off.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct SingularPivot;

/// Bunch–Kaufman's growth bound `(1 + √17)/8`.
const ALPHA: f64 = 0.640_388_203_202_208;

/// Eliminates the first `pivots` unknowns of the symmetric `n × n` row-major matrix `a` (both
/// triangles stored) by Bunch–Kaufman, with interchanges among those unknowns only; leaves the
/// Schur complement in the trailing `(n − pivots)` block and returns the pivots' inertia.
/// A pivot of magnitude at most `tiny` (a 2 × 2 one: `|det| ≤ tiny²`) is singular.
pub(crate) fn eliminate(
    a: &mut [f64],
    n: usize,
    pivots: usize,
    tiny: f64,
) -> Result<Inertia, SingularPivot> {
    let mut inertia = Inertia::default();
    let mut k = 0;
    while k < pivots {
        let (r, colmax) = (k + 1..pivots).fold((k, 0.0_f64), |(r, m), i| {
            let v = a[i * n + k].abs();
            if v > m { (i, v) } else { (r, m) }
        });
        let akk = a[k * n + k].abs();
        if akk.max(colmax) <= tiny {
            return Err(SingularPivot);
        }
        let two = if akk >= ALPHA * colmax {
            false
        } else {
            let rowmax = (k..pivots)
                .filter(|&j| j != r)
                .fold(0.0_f64, |m, j| m.max(a[r * n + j].abs()));
            if akk * rowmax >= ALPHA * colmax * colmax {
                false
            } else if a[r * n + r].abs() >= ALPHA * rowmax {
                swap(a, n, k, r);
                false
            } else {
                swap(a, n, k + 1, r);
                true
            }
        };
        if two {
            inertia += pivot_2x2(a, n, k, tiny)?;
            k += 2;
        } else {
            inertia += pivot_1x1(a, n, k, tiny)?;
            k += 1;
        }
    }
    Ok(inertia)
}

/// Symmetric interchange of unknowns `i` and `j` (rows and columns).
fn swap(a: &mut [f64], n: usize, i: usize, j: usize) {
    if i == j {
        return;
    }
    for c in 0..n {
        a.swap(i * n + c, j * n + c);
    }
    for r in 0..n {
        a.swap(r * n + i, r * n + j);
    }
}

/// Eliminates unknown `k` with the pivot `a_kk`.
fn pivot_1x1(a: &mut [f64], n: usize, k: usize, tiny: f64) -> Result<Inertia, SingularPivot> {
    let d = a[k * n + k];
    if d.is_nan() || d.abs() <= tiny {
        return Err(SingularPivot);
    }
    let (head, tail) = a.split_at_mut((k + 1) * n);
    let pivot_row = &head[k * n + k + 1..(k + 1) * n];
    for row in tail.chunks_exact_mut(n) {
        let l = row[k] / d;
        if l != 0.0 {
            for (x, p) in row[k + 1..].iter_mut().zip(pivot_row) {
                *x -= l * p;
            }
        }
    }
    Ok(if d > 0.0 {
        Inertia {
            positive: 1,
            ..Inertia::default()
        }
    } else {
        Inertia {
            negative: 1,
            ..Inertia::default()
        }
    })
}

/// Eliminates unknowns `k, k + 1` with the 2 × 2 pivot `E` they span.
fn pivot_2x2(a: &mut [f64], n: usize, k: usize, tiny: f64) -> Result<Inertia, SingularPivot> {
    let (e11, e12, e22) = (a[k * n + k], a[k * n + k + 1], a[(k + 1) * n + k + 1]);
    let det = e11 * e22 - e12 * e12;
    if det.is_nan() || det.abs() <= tiny * tiny {
        return Err(SingularPivot);
    }
    let (i11, i12, i22) = (e22 / det, -e12 / det, e11 / det);
    let (head, tail) = a.split_at_mut((k + 2) * n);
    let (first, second) = (
        &head[k * n + k + 2..(k + 1) * n],
        &head[(k + 1) * n + k + 2..],
    );
    for row in tail.chunks_exact_mut(n) {
        let (x, y) = (row[k], row[k + 1]);
        // [x y] E⁻¹
        let (l1, l2) = (x * i11 + y * i12, x * i12 + y * i22);
        if l1 != 0.0 || l2 != 0.0 {
            for ((v, p), q) in row[k + 2..].iter_mut().zip(first).zip(second) {
                *v -= l1 * p + l2 * q;
            }
        }
    }
    // det < 0: one eigenvalue of each sign; det > 0: both of the sign of the trace.
    Ok(if det < 0.0 {
        Inertia {
            positive: 1,
            negative: 1,
            zero: 0,
        }
    } else if e11 + e22 > 0.0 {
        Inertia {
            positive: 2,
            ..Inertia::default()
        }
    } else {
        Inertia {
            negative: 2,
            ..Inertia::default()
        }
    })
}

/// A symmetric `n × n` band matrix with half-bandwidth `bw` (lower triangle stored by rows),
/// with the dense window its elimination works in (allocated once).
#[derive(Clone, Debug)]
pub(crate) struct SymmetricBand {
    n: usize,
    bw: usize,
    data: Vec<f64>,
    window: Vec<f64>,
}

impl SymmetricBand {
    /// The zero matrix, eliminated in pivot blocks of at most `block` unknowns (the final
    /// block may be larger: it is at most `bw + 1`).
    pub fn zeros(n: usize, bw: usize, block: usize) -> Self {
        let m = (block + bw).max(bw + 1).min(n);
        Self {
            n,
            bw,
            data: vec![0.0; n * (bw + 1)],
            window: vec![0.0; m * m],
        }
    }

    /// Makes it the zero `n × n` matrix of half-bandwidth `bw`, if that fits the storage
    /// (with pivot blocks of at most `block` unknowns).
    pub fn reset(&mut self, n: usize, bw: usize, block: usize) -> bool {
        let m = (block + bw).max(bw + 1).min(n);
        if n * (bw + 1) > self.data.len() || m * m > self.window.len() {
            return false;
        }
        (self.n, self.bw) = (n, bw);
        self.data[..n * (bw + 1)].fill(0.0);
        true
    }

    fn index(&self, i: usize, j: usize) -> Option<usize> {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        (i < self.n && i - j <= self.bw).then(|| i * (self.bw + 1) + (j + self.bw - i))
    }

    /// `K_ij += v` and `K_ji += v` (once for `i = j`); `false` outside the band.
    pub fn add(&mut self, i: usize, j: usize, v: f64) -> bool {
        match self.index(i, j) {
            Some(k) => {
                self.data[k] += v;
                true
            }
            None => false,
        }
    }

    /// The dense symmetric `m × m` block at `(start, start)` into the window: each stored row
    /// segment copied once and mirrored.
    fn fill_window(&mut self, start: usize, m: usize) {
        let w = self.bw + 1;
        for r in 0..m {
            let i = start + r;
            // Columns max(start, i − bw) ..= i of row i.
            let first = (i.saturating_sub(self.bw)).max(start);
            let row = &self.data[i * w + (first + self.bw - i)..i * w + w];
            for (c, &v) in (first - start..=r).zip(row) {
                self.window[r * m + c] = v;
                self.window[c * m + r] = v;
            }
            // Outside the band (left of it): zero.
            for c in 0..first - start {
                self.window[r * m + c] = 0.0;
                self.window[c * m + r] = 0.0;
            }
        }
    }

    /// Largest `|K_ij|`.
    pub fn max_abs(&self) -> f64 {
        let used = &self.data[..self.n * (self.bw + 1)];
        used.iter().fold(0.0_f64, |m, v| m.max(v.abs()))
    }

    /// The inertia, eliminating `pairs` pivot blocks of `block` unknowns in turn and then the
    /// rest as one block; a pivot smaller than `tiny` makes it [`SingularPivot`]. The matrix
    /// is overwritten (by Schur complements).
    pub fn inertia(
        &mut self,
        (block, pairs): (usize, usize),
        tiny: f64,
    ) -> Result<Inertia, SingularPivot> {
        let mut total = Inertia::default();
        for b in 0..=pairs {
            let start = b * block;
            let (end, last) = if b == pairs {
                (self.n, self.n)
            } else {
                // Rows coupled to the block: within bw of its last column.
                ((b + 1) * block, ((b + 1) * block + self.bw).min(self.n))
            };
            let m = last - start;
            if m * m > self.window.len() {
                return Err(SingularPivot);
            }
            self.fill_window(start, m);
            total += eliminate(&mut self.window[..m * m], m, end - start, tiny)?;
            // The Schur complement back into the band (it stays inside it).
            for i in end..last {
                for j in end..=i {
                    if let Some(k) = self.index(i, j) {
                        self.data[k] = self.window[(i - start) * m + (j - start)];
                    }
                }
            }
        }
        Ok(total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, SymmetricEigen};

    /// A deterministic pseudo-random number in [−1, 1).
    fn noise(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    fn eigen_inertia(m: &DMatrix<f64>) -> Inertia {
        let e = SymmetricEigen::new(m.clone()).eigenvalues;
        Inertia {
            positive: e.iter().filter(|&&x| x > 1e-10).count(),
            negative: e.iter().filter(|&&x| x < -1e-10).count(),
            zero: e.iter().filter(|&&x| x.abs() <= 1e-10).count(),
        }
    }

    /// Saddle-point band matrices with singular diagonal blocks, as the discrete action's.
    #[test]
    fn band_inertia_matches_eigenvalues() {
        let mut seed = 7;
        for trial in 0..40 {
            let (blocks, bs) = (3 + trial % 5, 2 + trial % 3);
            let n = blocks * bs + trial % 4;
            let bw = 2 * bs - 1;
            let mut band = SymmetricBand::zeros(n, bw, bs);
            let mut dense = DMatrix::<f64>::zeros(n, n);
            for i in 0..n {
                for j in i.saturating_sub(bw)..=i {
                    // Zero diagonal in every other unknown (a singular λλ block).
                    let v = if i == j && i % 2 == 0 {
                        0.0
                    } else {
                        noise(&mut seed)
                    };
                    band.add(i, j, v);
                    dense[(i, j)] = v;
                    dense[(j, i)] = v;
                }
            }
            let expected = eigen_inertia(&dense);
            match band.inertia((bs, blocks - 1), 1e-12) {
                Ok(found) => assert_eq!(found, expected, "trial {trial}"),
                Err(SingularPivot) => panic!("trial {trial}: a random block was singular"),
            }
        }
    }

    #[test]
    fn singular_matrices_are_reported() {
        // [[0, 0], [0, 1]]: the first pivot block (size 1) is singular.
        let mut band = SymmetricBand::zeros(2, 1, 1);
        band.add(1, 1, 1.0);
        assert_eq!(band.inertia((1, 1), 1e-14), Err(SingularPivot));
        // [[0, 1], [1, 0]] as one block: a 2 × 2 pivot, one of each sign.
        let mut band = SymmetricBand::zeros(2, 1, 2);
        band.add(1, 0, 1.0);
        let found = band.inertia((2, 0), 1e-14);
        assert_eq!(
            found,
            Ok(Inertia {
                positive: 1,
                negative: 1,
                zero: 0
            })
        );
    }
}
