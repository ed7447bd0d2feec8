//! Points of the extended configuration space `Y = Q × R^d` and the 2×2 block structure the
//! discrete equations have on it.

use core::ops::{Add, AddAssign, Mul, Neg, Sub};
use nalgebra::{SMatrix, SVector};

/// A vector in `R^d`.
pub type Vector<const D: usize> = SVector<f64, D>;
/// A `d × d` matrix.
pub type Matrix<const D: usize> = SMatrix<f64, D, D>;

/// An element of `R^{2d}` split as `(q, λ)`.
///
/// The same shape serves for a point `y = (q, λ)`, its velocity `ẏ = (q̇, λ̇)`, its momentum
/// `p = (p_q, p_λ)` and a residual row block of the discrete Euler–Lagrange equations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State<const D: usize> {
    /// Configuration part (or its velocity, or `p_q`).
    pub q: Vector<D>,
    /// Costate part (or its velocity, or `p_λ`).
    pub lam: Vector<D>,
}

impl<const D: usize> State<D> {
    /// `(q, λ)`.
    #[inline]
    pub fn new(q: Vector<D>, lam: Vector<D>) -> Self {
        Self { q, lam }
    }

    /// `(0, 0)`.
    #[inline]
    pub fn zeros() -> Self {
        Self::new(Vector::zeros(), Vector::zeros())
    }

    /// From the flat layout `[q_1 … q_d, λ_1 … λ_d]`.
    #[inline]
    pub fn from_slice(x: &[f64]) -> Self {
        Self::new(
            Vector::from_fn(|i, _| x[i]),
            Vector::from_fn(|i, _| x[D + i]),
        )
    }

    /// Writes the flat layout `[q_1 … q_d, λ_1 … λ_d]` into `out[..2d]`.
    #[inline]
    pub fn write_to(&self, out: &mut [f64]) {
        out[..D].copy_from_slice(self.q.as_slice());
        out[D..2 * D].copy_from_slice(self.lam.as_slice());
    }

    /// `(|q_i|, |λ_i|)`, entry by entry.
    #[inline]
    pub fn abs(&self) -> Self {
        Self::new(self.q.abs(), self.lam.abs())
    }

    /// The larger of `self` and `other`, entry by entry.
    #[inline]
    pub fn sup(&self, other: &Self) -> Self {
        Self::new(self.q.sup(&other.q), self.lam.sup(&other.lam))
    }

    /// Part `0` (q) or `1` (λ).
    #[inline]
    pub fn part(&self, i: usize) -> &Vector<D> {
        if i == 0 { &self.q } else { &self.lam }
    }

    /// Euclidean dot product in `R^{2d}`.
    #[inline]
    pub fn dot(&self, other: &Self) -> f64 {
        self.q.dot(&other.q) + self.lam.dot(&other.lam)
    }

    /// Largest absolute entry.
    #[inline]
    pub fn amax(&self) -> f64 {
        self.q.amax().max(self.lam.amax())
    }

    /// Whether every entry is finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.q.iter().chain(self.lam.iter()).all(|x| x.is_finite())
    }
}

impl<const D: usize> Add for State<D> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self::new(self.q + o.q, self.lam + o.lam)
    }
}
impl<const D: usize> AddAssign for State<D> {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        self.q += o.q;
        self.lam += o.lam;
    }
}
impl<const D: usize> Sub for State<D> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self::new(self.q - o.q, self.lam - o.lam)
    }
}
impl<const D: usize> Neg for State<D> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self::new(-self.q, -self.lam)
    }
}
impl<const D: usize> Mul<State<D>> for f64 {
    type Output = State<D>;
    #[inline]
    fn mul(self, s: State<D>) -> State<D> {
        State::new(s.q * self, s.lam * self)
    }
}

/// A `2d × 2d` matrix in `d × d` blocks, indexed `[row part][column part]` with part
/// `0 = q`, `1 = λ`: the Jacobian of a `State`-valued map with respect to a `State`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Block<const D: usize>(pub [[Matrix<D>; 2]; 2]);

impl<const D: usize> Block<D> {
    /// The zero block.
    #[inline]
    pub fn zeros() -> Self {
        Self([[Matrix::zeros(); 2]; 2])
    }

    /// The index tuples `(row part, column part, i, j)` of all entries, entry `(i, j)` of
    /// block `[row part][column part]`.
    #[inline]
    pub fn entries() -> impl Iterator<Item = (usize, usize, usize, usize)> {
        (0..4 * D * D).map(|e| (e / (2 * D * D), (e / (D * D)) % 2, (e / D) % D, e % D))
    }

    /// Entry `(i, j)` of the full `2d × 2d` matrix.
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.0[i / D][j / D][(i % D, j % D)]
    }

    /// `A x`.
    #[inline]
    pub fn mul_state(&self, x: &State<D>) -> State<D> {
        let b = &self.0;
        State::new(
            b[0][0] * x.q + b[0][1] * x.lam,
            b[1][0] * x.q + b[1][1] * x.lam,
        )
    }

    /// `|A| |x|` (entrywise absolute values): how far a row of `A x` can move when every
    /// entry of `x` moves by its own size.
    #[inline]
    pub fn abs_mul_state(&self, x: &State<D>) -> State<D> {
        let b = &self.0;
        let (q, lam) = (x.q.abs(), x.lam.abs());
        State::new(
            b[0][0].abs() * q + b[0][1].abs() * lam,
            b[1][0].abs() * q + b[1][1].abs() * lam,
        )
    }

    /// `x A + y B`, skipping a term whose coefficient is zero.
    #[inline]
    pub fn combine(x: f64, a: &Self, y: f64, b: &Self) -> Self {
        Self(core::array::from_fn(|r| {
            core::array::from_fn(|c| mix(x, &a.0[r][c], y, &b.0[r][c]))
        }))
    }

    /// `A B`.
    #[inline]
    pub fn mul(&self, other: &Self) -> Self {
        let (a, b) = (&self.0, &other.0);
        Self([
            [
                a[0][0] * b[0][0] + a[0][1] * b[1][0],
                a[0][0] * b[0][1] + a[0][1] * b[1][1],
            ],
            [
                a[1][0] * b[0][0] + a[1][1] * b[1][0],
                a[1][0] * b[0][1] + a[1][1] * b[1][1],
            ],
        ])
    }

    /// Sets column `j` of the full `2d × 2d` matrix.
    #[inline]
    pub fn set_column(&mut self, j: usize, column: &State<D>) {
        let (part, c) = (j / D, j % D);
        self.0[0][part].set_column(c, &column.q);
        self.0[1][part].set_column(c, &column.lam);
    }

    /// Column `j` of the full `2d × 2d` matrix.
    #[inline]
    pub fn column(&self, j: usize) -> State<D> {
        let (part, c) = (j / D, j % D);
        State::new(
            self.0[0][part].column(c).into(),
            self.0[1][part].column(c).into(),
        )
    }

    /// `Aᵀ`.
    #[inline]
    pub fn transpose(&self) -> Self {
        let b = &self.0;
        Self([
            [b[0][0].transpose(), b[1][0].transpose()],
            [b[0][1].transpose(), b[1][1].transpose()],
        ])
    }
}

impl<const D: usize> Add for Block<D> {
    type Output = Self;
    #[inline]
    fn add(mut self, o: Self) -> Self {
        self += o;
        self
    }
}
impl<const D: usize> AddAssign for Block<D> {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        for r in 0..2 {
            for c in 0..2 {
                self.0[r][c] += o.0[r][c];
            }
        }
    }
}
impl<const D: usize> Neg for Block<D> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self(self.0.map(|row| row.map(|m| -m)))
    }
}

/// `x A + y B` of `d × d` blocks, skipping a term whose coefficient is zero (exact zeros where
/// a coefficient is, whatever the other matrix holds).
#[inline]
pub(crate) fn mix<const D: usize>(x: f64, a: &Matrix<D>, y: f64, b: &Matrix<D>) -> Matrix<D> {
    match (x == 0.0, y == 0.0) {
        (true, true) => Matrix::zeros(),
        (false, true) => a * x,
        (true, false) => b * y,
        (false, false) => a * x + b * y,
    }
}

/// `x A`, zero when `x` is.
#[inline]
pub(crate) fn scaled<const D: usize>(x: f64, a: &Matrix<D>) -> Matrix<D> {
    if x == 0.0 { Matrix::zeros() } else { a * x }
}
