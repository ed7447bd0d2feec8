//! A hand-written midpoint discretisation of the polar orbital transfer (MATH.md §7), with
//! analytic derivatives: the baseline the generated code is checked and timed against.
//!
//! Variables of one step: `y = (r, φ, λ_r, λ_φ)`, the midpoint `ȳ = (y0 + y1)/2` and the
//! velocity `w = (y1 − y0)/h = (ṙ, φ̇, λ̇_r, λ̇_φ)`;
//! `L = −λ̇_r ṙ − λ̇_φ φ̇ − λ_r (r φ̇² − μ/r²) + 2 λ_φ ṙ φ̇ / r − ½ λ_φ² / r²`.
#![allow(dead_code)]

/// `D1 L_d`, `D2 L_d` and `jac[a][b] = ∂(D_{a+1} L_d)/∂y_b` (4 × 4 each, rows and columns
/// ordered `(r, φ, λ_r, λ_φ)`) of the midpoint step `L_d = h L(ȳ, w)`.
pub struct Step {
    pub d1: [f64; 4],
    pub d2: [f64; 4],
    pub jac: [[[[f64; 4]; 4]; 2]; 2],
}

/// One midpoint step of the polar transfer, everything analytic.
#[inline]
pub fn step(mu: f64, h: f64, y0: &[f64; 4], y1: &[f64; 4]) -> Step {
    let m = |i: usize| 0.5 * (y0[i] + y1[i]);
    let w = |i: usize| (y1[i] - y0[i]) / h;
    let (r, lr, lp) = (m(0), m(2), m(3));
    let (vr, vp, mr, mp) = (w(0), w(1), w(2), w(3));
    let ir = 1.0 / r;
    let ir2 = ir * ir;
    let ir3 = ir2 * ir;
    let ir4 = ir2 * ir2;

    // Gradient (L_y, L_w).
    let gy = [
        -lr * (vp * vp + 2.0 * mu * ir3) - 2.0 * lp * vr * vp * ir2 + lp * lp * ir3,
        0.0,
        -(r * vp * vp - mu * ir2),
        2.0 * vr * vp * ir - lp * ir2,
    ];
    let gw = [
        -mr + 2.0 * lp * vp * ir,
        -mp - 2.0 * lr * r * vp + 2.0 * lp * vr * ir,
        -vr,
        -vp,
    ];

    // Hessian blocks (y,y), (y,w), (w,w); (w,y) is the transpose of (y,w).
    let mut hyy = [[0.0; 4]; 4];
    hyy[0][0] = 6.0 * mu * lr * ir4 + 4.0 * lp * vr * vp * ir3 - 3.0 * lp * lp * ir4;
    hyy[0][2] = -(vp * vp + 2.0 * mu * ir3);
    hyy[0][3] = -2.0 * vr * vp * ir2 + 2.0 * lp * ir3;
    hyy[3][3] = -ir2;
    hyy[2][0] = hyy[0][2];
    hyy[3][0] = hyy[0][3];
    let mut hyw = [[0.0; 4]; 4];
    hyw[0][0] = -2.0 * lp * vp * ir2;
    hyw[0][1] = -2.0 * lr * vp - 2.0 * lp * vr * ir2;
    hyw[2][1] = -2.0 * r * vp;
    hyw[3][0] = 2.0 * vp * ir;
    hyw[3][1] = 2.0 * vr * ir;
    let mut hww = [[0.0; 4]; 4];
    hww[0][1] = 2.0 * lp * ir;
    hww[1][0] = hww[0][1];
    hww[1][1] = -2.0 * lr * r;
    hww[0][2] = -1.0;
    hww[2][0] = -1.0;
    hww[1][3] = -1.0;
    hww[3][1] = -1.0;

    let mut out = Step {
        d1: [0.0; 4],
        d2: [0.0; 4],
        jac: [[[[0.0; 4]; 4]; 2]; 2],
    };
    for i in 0..4 {
        out.d1[i] = 0.5 * h * gy[i] - gw[i];
        out.d2[i] = 0.5 * h * gy[i] + gw[i];
    }
    // ∂(D_a L_d)/∂y_b = h [α² H_yy + α β_b H_yw + β_a α H_wy + β_a β_b H_ww], α = ½, β = ∓1/h.
    let beta = [-1.0 / h, 1.0 / h];
    for a in 0..2 {
        for b in 0..2 {
            for i in 0..4 {
                for j in 0..4 {
                    out.jac[a][b][i][j] = h
                        * (0.25 * hyy[i][j]
                            + 0.5 * beta[b] * hyw[i][j]
                            + 0.5 * beta[a] * hyw[j][i]
                            + beta[a] * beta[b] * hww[i][j]);
                }
            }
        }
    }
    out
}

/// The DEL residual at a node and its three Jacobian blocks (w.r.t. `y_{k−1}, y_k, y_{k+1}`).
pub fn del(
    mu: f64,
    h: f64,
    y_prev: &[f64; 4],
    y: &[f64; 4],
    y_next: &[f64; 4],
) -> ([f64; 4], [[[f64; 4]; 4]; 3]) {
    let before = step(mu, h, y_prev, y);
    let after = step(mu, h, y, y_next);
    let mut res = [0.0; 4];
    let mut blocks = [[[0.0; 4]; 4]; 3];
    for i in 0..4 {
        res[i] = before.d2[i] + after.d1[i];
        for j in 0..4 {
            blocks[0][i][j] = before.jac[1][0][i][j];
            blocks[1][i][j] = before.jac[1][1][i][j] + after.jac[0][0][i][j];
            blocks[2][i][j] = after.jac[0][1][i][j];
        }
    }
    (res, blocks)
}
