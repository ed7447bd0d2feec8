//! Shared helpers of the integration tests.
#![allow(dead_code)]

pub mod polar_handwritten;
pub mod polar_handwritten_solve;

use ocp::{Block, State, Vector};

/// A small deterministic generator (xorshift64*), so that tests need no extra crate.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * x
    }
    pub fn vector<const D: usize>(&mut self, lo: f64, hi: f64) -> Vector<D> {
        Vector::from_fn(|_, _| self.uniform(lo, hi))
    }
    pub fn state<const D: usize>(&mut self, lo: f64, hi: f64) -> State<D> {
        State::new(self.vector(lo, hi), self.vector(lo, hi))
    }
}

/// `|a − b| / max(1, |b|)` entrywise maximum over two states.
pub fn state_error<const D: usize>(a: &State<D>, b: &State<D>) -> f64 {
    let mut e: f64 = 0.0;
    for i in 0..D {
        e = e.max(rel(a.q[i], b.q[i])).max(rel(a.lam[i], b.lam[i]));
    }
    e
}

pub fn block_error<const D: usize>(a: &Block<D>, b: &Block<D>) -> f64 {
    let mut e: f64 = 0.0;
    for i in 0..2 * D {
        for j in 0..2 * D {
            e = e.max(rel(a.get(i, j), b.get(i, j)));
        }
    }
    e
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

/// `y` with entry `i` of its flat layout `(q, λ)` moved by `delta`.
pub fn perturb<const D: usize>(y: &State<D>, i: usize, delta: f64) -> State<D> {
    let mut out = *y;
    if i < D {
        out.q[i] += delta;
    } else {
        out.lam[i - D] += delta;
    }
    out
}

/// Central finite-difference Jacobian of a `State`-valued map.
pub fn fd_jacobian<const D: usize>(
    y: &State<D>,
    step: f64,
    mut map: impl FnMut(&State<D>) -> State<D>,
) -> Block<D> {
    let mut jac = Block::zeros();
    for j in 0..2 * D {
        let plus = map(&perturb(y, j, step));
        let minus = map(&perturb(y, j, -step));
        let col = (1.0 / (2.0 * step)) * (plus - minus);
        for i in 0..2 * D {
            let v = if i < D { col.q[i] } else { col.lam[i - D] };
            jac.0[i / D][j / D][(i % D, j % D)] = v;
        }
    }
    jac
}
