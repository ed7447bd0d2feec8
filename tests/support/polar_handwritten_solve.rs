//! The hand-written yardstick for whole solves: the polar transfer (r_T, φ(T) free, midpoint)
//! by Newton on the full discretisation with the analytic step of `polar_handwritten.rs` and a
//! tuned band LU whose widths are compile-time constants (kl = ku = 7 for d = 2). Same
//! unknowns, rows and guess as `ocp`'s full driver, full Newton steps, stopped at the
//! round-off floor. Written once, used only to measure against.
//!
//! The band LU ([`Band`]) is the tuned one of the benchmarks: fixed widths, `KL` zero rows of
//! padding after the last so that every column eliminates exactly `KL` rows with
//! fully unrolled fixed-length loops, the forward substitution fused into the elimination,
//! reciprocal pivots, and the scale of the singularity test gathered row by row as rows enter
//! the elimination. (The residual check still evaluates full step jets: the whole solve is a
//! plain one, its LU is not.)
#![allow(dead_code)]

use super::polar_handwritten::{Step, step};

/// Band half-widths of the Newton matrix for d = 2 (4d − 1).
pub const KL: usize = 7;
/// Entries right of the diagonal that a row update touches: the band and the fill.
const L: usize = 2 * KL;
/// Stored columns per row: `i − KL ..= i + 2 KL`.
const W: usize = 3 * KL + 1;

/// The result of a hand-written solve.
pub struct HandSolve {
    /// Nodes `(r, φ, λ_r, λ_φ)`.
    pub nodes: Vec<[f64; 4]>,
    pub iterations: usize,
    pub residual: f64,
}

/// A zero or non-finite pivot (at most `1e-14 · max |A|`) in this column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Singular(pub usize);

/// The `n × n` band matrix with `kl = ku = KL`, factorised and solved in one pass.
pub struct Band {
    n: usize,
    /// Rows `0 .. n + KL` (the last `KL` stay zero); row `i` keeps columns `i − KL ..= i + 2 KL`
    /// at `j + KL − i`.
    a: Vec<[f64; W]>,
    /// `1 / U_jj`.
    inverse: Vec<f64>,
    /// The right-hand side, then the solution, with `L` zeros after it.
    x: Vec<f64>,
}

impl Band {
    pub fn new(n: usize) -> Self {
        Self {
            n,
            a: vec![[0.0; W]; n + KL],
            inverse: vec![0.0; n],
            x: vec![0.0; n + L],
        }
    }

    /// Sets every entry to zero.
    pub fn clear(&mut self) {
        self.a.iter_mut().for_each(|row| *row = [0.0; W]);
    }

    /// `A[i][j] += v` (inside the band).
    #[inline(always)]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        self.a[i][j + KL - i] += v;
    }

    /// Solves `A x = b` in place (`b` becomes `x`), factorising `A` on the way.
    pub fn solve(&mut self, b: &mut [f64]) -> Result<(), Singular> {
        self.factor_forward(b)?;
        self.back_substitute();
        b[..self.n].copy_from_slice(&self.x[..self.n]);
        Ok(())
    }

    /// `P A = L U` with `L⁻¹ P b` alongside (into `x`).
    pub fn factor_forward(&mut self, b: &[f64]) -> Result<(), Singular> {
        let n = self.n;
        self.x[..n].copy_from_slice(&b[..n]);
        let mut scale = 0.0_f64;
        for row in &self.a[..KL] {
            scale = max_abs(scale, row);
        }
        for j in 0..n {
            // Row j + KL enters the elimination now, still as assembled.
            scale = max_abs(scale, &self.a[j + KL]);
            self.eliminate(j);
        }
        let tiny = 1e-14 * scale;
        match (0..n).find(|&j| {
            let p = self.a[j][KL].abs();
            !(p.is_finite() && p > tiny)
        }) {
            Some(j) => Err(Singular(j)),
            None => Ok(()),
        }
    }

    /// Column `j`: pivot among rows `j ..= j + KL`, swap, eliminate the `KL` rows below (and
    /// their right-hand sides).
    #[inline(always)]
    fn eliminate(&mut self, j: usize) {
        let rows: &mut [[f64; W]; KL + 1] = (&mut self.a[j..j + KL + 1])
            .try_into()
            .expect("fixed width");
        let x: &mut [f64; KL + 1] = (&mut self.x[j..j + KL + 1])
            .try_into()
            .expect("fixed width");
        let (mut p, mut best) = (0, rows[0][KL].abs());
        for r in 1..=KL {
            let v = rows[r][KL - r].abs();
            if v > best {
                (p, best) = (r, v);
            }
        }
        if p != 0 {
            let (top, below) = rows.split_at_mut(1);
            let off = KL - p;
            let other: &mut [f64; L + 1] = (&mut below[p - 1][off..off + L + 1])
                .try_into()
                .expect("fixed width");
            let mine: &mut [f64; L + 1] = (&mut top[0][KL..KL + L + 1])
                .try_into()
                .expect("fixed width");
            core::mem::swap(mine, other);
            x.swap(0, p);
        }
        let inv = 1.0 / rows[0][KL];
        self.inverse[j] = inv;
        let src: [f64; L] = core::array::from_fn(|c| rows[0][KL + 1 + c]);
        let xj = x[0];
        for r in 1..=KL {
            let off = KL - r;
            let l = rows[r][off] * inv;
            rows[r][off] = 0.0;
            for c in 0..L {
                rows[r][off + 1 + c] -= l * src[c];
            }
            x[r] -= l * xj;
        }
    }

    /// `x_i = (x_i − Σ_c U_ic x_c) / U_ii` from the last row up (the padding of `x` and of the
    /// rows past `n` is zero: every row has `L` terms).
    pub fn back_substitute(&mut self) {
        for i in (0..self.n).rev() {
            let row: &[f64; L] = (&self.a[i][KL + 1..]).try_into().expect("fixed width");
            let x: &[f64; L] = (&self.x[i + 1..i + 1 + L]).try_into().expect("fixed width");
            let mut s = 0.0;
            for c in 0..L {
                s += row[c] * x[c];
            }
            self.x[i] = (self.x[i] - s) * self.inverse[i];
        }
    }
}

/// `max(m, max |row_c|)`, vectorisable (NaN entries are ignored: they fail the pivot test).
#[inline(always)]
fn max_abs(m: f64, row: &[f64; W]) -> f64 {
    let mut acc = [m; 2];
    for c in 0..W - 1 {
        let v = row[c].abs();
        acc[c % 2] = if v > acc[c % 2] { v } else { acc[c % 2] };
    }
    let v = row[W - 1].abs();
    let m = if acc[1] > acc[0] { acc[1] } else { acc[0] };
    if v > m { v } else { m }
}

/// The Jacobian rows of step `k` of `n` (rows of nodes `k` and `k + 1`, columns of both).
#[inline]
pub fn add_step(band: &mut Band, k: usize, n: usize, s: &Step) {
    for i in 0..4 {
        for b in 0..2 {
            for j in 0..4 {
                let col = 4 * (k + b) + j;
                if k == 0 {
                    if i >= 2 {
                        band.add(i, col, -s.jac[0][b][i][j]);
                    }
                } else {
                    band.add(4 * k + i, col, s.jac[0][b][i][j]);
                }
                if k + 1 < n {
                    band.add(4 * (k + 1) + i, col, s.jac[1][b][i][j]);
                } else if i >= 1 {
                    // Final rows: p⁺_φ (φ free), −p⁺_λ − v_T.
                    let sign = if i == 1 { 1.0 } else { -1.0 };
                    band.add(4 * n + i, col, sign * s.jac[1][b][i][j]);
                }
            }
        }
    }
    if k == 0 {
        band.add(0, 0, 1.0);
        band.add(1, 1, 1.0);
    }
    if k + 1 == n {
        band.add(4 * n, 4 * n, 1.0);
    }
}

/// The Newton rows at `nodes` into `f` and, with `band`, their Jacobian.
fn linearise(
    mu: f64,
    h: f64,
    r_t: f64,
    nodes: &[[f64; 4]],
    f: &mut [f64],
    band: Option<&mut Band>,
) {
    let n = nodes.len() - 1;
    let mut band = band;
    let mut prev_d2 = [0.0; 4];
    for k in 0..n {
        let s = step(mu, h, &nodes[k], &nodes[k + 1]);
        if k == 0 {
            // q_0 − q0, p⁻_λ = −D1_λ: p⁻_λ + v0 with v0 = (0, 1).
            f[0] = nodes[0][0] - 1.0;
            f[1] = nodes[0][1];
            f[2] = -s.d1[2];
            f[3] = -s.d1[3] + 1.0;
        } else {
            for i in 0..4 {
                f[4 * k + i] = prev_d2[i] + s.d1[i];
            }
        }
        if let Some(band) = band.as_deref_mut() {
            add_step(band, k, n, &s);
        }
        prev_d2 = s.d2;
    }
    f[4 * n] = nodes[n][0] - r_t;
    f[4 * n + 1] = prev_d2[1];
    f[4 * n + 2] = -prev_d2[2];
    f[4 * n + 3] = -prev_d2[3] - r_t.powf(-1.5);
}

/// The interpolated guess of `ocp`: cubic Hermite `q` from `(1, 0)`, `(0, 1)` to `(r_T, T)`,
/// `(0, r_T^{−3/2})` (the final angle extrapolated ballistically), `λ = 0`.
fn guess(t_end: f64, r_t: f64, steps: usize) -> Vec<[f64; 4]> {
    (0..=steps)
        .map(|k| {
            let s = k as f64 / steps as f64;
            let h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
            let h10 = s * (1.0 - s) * (1.0 - s);
            let h01 = s * s * (3.0 - 2.0 * s);
            let h11 = s * s * (s - 1.0);
            let r = h00 + r_t * h01;
            let phi = t_end * h10 + t_end * h01 + r_t.powf(-1.5) * t_end * h11;
            [r, phi, 0.0, 0.0]
        })
        .collect()
}

/// Newton from the interpolated guess with full steps, until `‖F‖∞ ≤ 1e-12` or a step no
/// longer halves it (the round-off floor).
pub fn solve(mu: f64, t_end: f64, r_t: f64, steps: usize) -> HandSolve {
    let h = t_end / steps as f64;
    let n = 4 * (steps + 1);
    let mut nodes = guess(t_end, r_t, steps);
    let mut band = Band::new(n);
    let mut f = vec![0.0; n];
    let mut iterations = 0;
    let norm = |f: &[f64]| f.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    loop {
        band.clear();
        linearise(mu, h, r_t, &nodes, &mut f, Some(&mut band));
        let before = norm(&f);
        if before <= 1e-12 || iterations >= 50 {
            return HandSolve {
                nodes,
                iterations,
                residual: before,
            };
        }
        f.iter_mut().for_each(|v| *v = -*v);
        if band.solve(&mut f).is_err() {
            return HandSolve {
                nodes,
                iterations,
                residual: before,
            };
        }
        for (k, y) in nodes.iter_mut().enumerate() {
            for i in 0..4 {
                y[i] += f[4 * k + i];
            }
        }
        iterations += 1;
        linearise(mu, h, r_t, &nodes, &mut f, None);
        let after = norm(&f);
        if after > 0.5 * before && after <= 1e-9 {
            return HandSolve {
                nodes,
                iterations,
                residual: after,
            };
        }
    }
}
