//! The hand-written yardstick for whole solves: the polar transfer (r_T, φ(T) free, midpoint)
//! by Newton on the full discretisation with the analytic step of `polar_handwritten.rs` and a
//! band LU whose widths are compile-time constants (kl = ku = 7 for d = 2). Same unknowns,
//! rows and guess as `ocp`'s full driver, full Newton steps, stopped at the round-off floor.
//! Written once, used only to measure against. It is a plain version of the expert's code
//! (fixed-width row updates and reciprocal pivots, but no column-block elimination with
//! const-generic row counts, and a full step jet also for the residual check), so it is a
//! lower bar than a tuned one.
#![allow(dead_code)]

use super::polar_handwritten::step;

/// Band half-widths of the Newton matrix for d = 2 (4d − 1).
const KL: usize = 7;
/// Stored columns per row: the band and the fill of row interchanges.
const W: usize = 2 * KL + KL + 1;

/// The result of a hand-written solve.
pub struct HandSolve {
    /// Nodes `(r, φ, λ_r, λ_φ)`.
    pub nodes: Vec<[f64; 4]>,
    pub iterations: usize,
    pub residual: f64,
}

/// Band storage by rows (row i keeps columns i − KL ..= i + 2 KL), factorised in place.
struct Band {
    n: usize,
    a: Vec<[f64; W]>,
    pivots: Vec<usize>,
}

impl Band {
    fn add(&mut self, i: usize, j: usize, v: f64) {
        self.a[i][j + KL - i] += v;
    }

    /// LU with partial pivoting, forward substitution of `b` fused in; then back substitution
    /// with the reciprocal pivots.
    fn solve(&mut self, b: &mut [f64]) {
        let n = self.n;
        let mut inverse = vec![0.0; n];
        for j in 0..n {
            let last = (j + KL).min(n - 1);
            let (mut p, mut best) = (j, self.a[j][KL].abs());
            for i in j + 1..=last {
                let v = self.a[i][j + KL - i].abs();
                if v > best {
                    (p, best) = (i, v);
                }
            }
            self.pivots[j] = p;
            if p != j {
                let (row_j, row_p) = (self.a[j], self.a[p]);
                let off = j + KL - p;
                self.a[j][KL..=3 * KL].copy_from_slice(&row_p[off..=off + 2 * KL]);
                self.a[p][off..=off + 2 * KL].copy_from_slice(&row_j[KL..=3 * KL]);
                b.swap(j, p);
            }
            inverse[j] = 1.0 / self.a[j][KL];
            let pivot: [f64; 2 * KL] = core::array::from_fn(|c| self.a[j][KL + 1 + c]);
            for i in j + 1..=last {
                let off = j + KL - i;
                let l = self.a[i][off] * inverse[j];
                self.a[i][off] = 0.0;
                let row: &mut [f64; 2 * KL] = (&mut self.a[i][off + 1..off + 1 + 2 * KL])
                    .try_into()
                    .expect("fixed width");
                for c in 0..2 * KL {
                    row[c] -= l * pivot[c];
                }
                b[i] -= l * b[j];
            }
        }
        for i in (0..n).rev() {
            let hi = (i + 2 * KL).min(n - 1);
            let row = &self.a[i][KL + 1..KL + 1 + (hi - i)];
            let s: f64 = row.iter().zip(&b[i + 1..=hi]).map(|(a, x)| a * x).sum();
            b[i] = (b[i] - s) * inverse[i];
        }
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
            for i in 0..4 {
                for j in 0..4 {
                    for b in 0..2 {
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
        }
        prev_d2 = s.d2;
    }
    if let Some(band) = band {
        band.add(4 * n, 4 * n, 1.0);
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
    let mut band = Band {
        n,
        a: vec![[0.0; W]; n],
        pivots: vec![0; n],
    };
    let mut f = vec![0.0; n];
    let mut iterations = 0;
    let norm = |f: &[f64]| f.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    loop {
        band.a.iter_mut().for_each(|row| *row = [0.0; W]);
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
        band.solve(&mut f);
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
