//! Derivative bundles ("jets") of the model functions at one point, and the new Lagrangian's
//! jet built from them.
//!
//! The generated code evaluates each model function once on dual numbers seeded only in the
//! variables that matter and unpacks the result into these structs; everything else is linear
//! algebra on `d × d` blocks. With `s(q, q̇) = λ·f(q, q̇)` and `c(q) = ½ λᵀ b(q) λ`, the new
//! Lagrangian `L = −λ̇·q̇ − s − c` has gradient and Hessian entirely in terms of
//! `f, ∂f/∂q, ∂f/∂q̇, ∇²s, ∇c, ∇²c, b, ∂(bλ)/∂q` (see [`LagrangianJet::new`]).

use crate::controls::{Controls, barrier_point};
use crate::error::ModelError;
use crate::scalar::Scalar;
use crate::scalar::{Dual2SVec64, DualSVec64};
use crate::state::{Matrix, State, Vector};
use crate::system::System;
use nalgebra::{SMatrix, SVector};

/// The drift `f(q, q̇)` with its first derivatives and the second derivatives of the
/// costate-weighted drift `s = λ·f` (λ fixed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriftJet<const D: usize> {
    /// `f(q, q̇)`.
    pub f: Vector<D>,
    /// `∂f/∂q` (row i = component f_i).
    pub jq: Matrix<D>,
    /// `∂f/∂q̇`.
    pub jv: Matrix<D>,
    /// `∂²s/∂q²`.
    pub hqq: Matrix<D>,
    /// `∂²s/∂q∂q̇` (row: q, column: q̇).
    pub hqv: Matrix<D>,
    /// `∂²s/∂q̇²`.
    pub hvv: Matrix<D>,
}

/// The control terms at `(q, λ)` for the admissible controls `U`: the conjugate
/// `c*(q, ρᵀλ)` of the control cost on `U` (the term the control leaves in L), the optimal
/// control `u = ∇_σ c*`, with the derivatives the Euler–Lagrange equations need. Without
/// bounds `c* = ½ λᵀ b λ`, `b = ρ g⁻¹ ρᵀ`, `u = g⁻¹ ρᵀ λ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlJet<const D: usize, const M: usize> {
    /// The control cost at the optimum, `c(u) = ½ uᵀ g u` (`= σ·u − c*`, Fenchel–Young).
    pub cost: f64,
    /// `c*(q, ρᵀλ)` (`= ½ λᵀ b λ = cost` without bounds).
    pub conjugate: f64,
    /// `∇_q c*`.
    pub grad: Vector<D>,
    /// `∇²_q c*`.
    pub hess: Matrix<D>,
    /// `∇²_λ c* = ρ ∇²_σ c* ρᵀ` (`b(q) = ρ g⁻¹ ρᵀ` without bounds; only the unsaturated
    /// directions on a bound).
    pub b: Matrix<D>,
    /// `∇_λ c* = ρ u` (`b λ` without bounds).
    pub b_lam: Vector<D>,
    /// `∂(ρ u)/∂q` (row i = component i of ρu).
    pub d_b_lam: Matrix<D>,
    /// The optimal control `u = ∇_σ c*` (`g⁻¹ ρᵀ λ` without bounds).
    pub u: SVector<f64, M>,
}

/// A cost of the state `c(q, q̇)` — the terminal cost `φ(q(T), q̇(T))` or the running state
/// cost `ℓ(t, q, q̇)` at one time — with gradient and Hessian in `(q, q̇)` (parts 0 = q,
/// 1 = q̇).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostJet<const D: usize> {
    /// `c`.
    pub value: f64,
    /// `(∇_q c, ∇_q̇ c)`.
    pub grad: [Vector<D>; 2],
    /// Hessian blocks `[[c_qq, c_qq̇], [c_q̇q, c_q̇q̇]]`.
    pub hess: [[Matrix<D>; 2]; 2],
}

impl<const D: usize> CostJet<D> {
    /// `c ≡ 0`.
    pub fn zero() -> Self {
        Self {
            value: 0.0,
            grad: [Vector::zeros(); 2],
            hess: [[Matrix::zeros(); 2]; 2],
        }
    }
}

/// The new Lagrangian `L(q, λ, q̇, λ̇) = −λ̇·q̇ − λ·f(q, q̇) − ½ λᵀ b(q) λ + ℓ(q, q̇)` at one point
/// with its gradient and Hessian, in `d`-blocks ordered `(q, λ, q̇, λ̇)` = parts `0, 1, 2, 3`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LagrangianJet<const D: usize> {
    /// `L`.
    pub value: f64,
    /// `(L_q, L_λ, L_q̇, L_λ̇)`.
    pub grad: [Vector<D>; 4],
    /// `∂²L/∂(·)∂(·)` in blocks, symmetric.
    pub hess: [[Matrix<D>; 4]; 4],
}

impl<const D: usize> LagrangianJet<D> {
    /// Assembles the jet of L at `(y, ẏ)` from the drift and control jets and the running
    /// state cost ℓ (evaluated at the same point; [`CostJet::zero`] for none):
    ///
    /// ```text
    /// L_q = −(∂f/∂q)ᵀλ − ∇c + ℓ_q   L_λ = −f − bλ   L_q̇ = −λ̇ − (∂f/∂q̇)ᵀλ + ℓ_q̇   L_λ̇ = −q̇
    /// L_qq = −s_qq − c_qq + ℓ_qq   L_qλ = −(∂f/∂q + ∂(bλ)/∂q)ᵀ   L_qq̇ = −s_qq̇ + ℓ_qq̇
    /// L_λλ = −b   L_λq̇ = −∂f/∂q̇   L_q̇q̇ = −s_q̇q̇ + ℓ_q̇q̇   L_q̇λ̇ = −I   (all other blocks 0)
    /// ```
    pub fn new<const M: usize>(
        y: &State<D>,
        ydot: &State<D>,
        drift: &DriftJet<D>,
        control: &ControlJet<D, M>,
        state_cost: &CostJet<D>,
    ) -> Self {
        let mut blocks = LagrangianBlocks::new(y, ydot, drift, control);
        blocks.add_state_cost(state_cost);
        blocks.full()
    }
}

/// The new Lagrangian's value, gradient and the Hessian blocks of [`LagrangianJet::new`] that
/// are not structurally `0` or `−I` (`L_qλ̇ = L_λλ̇ = L_λ̇λ̇ = 0`, `L_q̇λ̇ = −I`): what the
/// discretisation accumulates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LagrangianBlocks<const D: usize> {
    /// `L`.
    pub value: f64,
    /// `(L_q, L_λ, L_q̇, L_λ̇)`.
    pub grad: [Vector<D>; 4],
    /// `L_qq`.
    pub qq: Matrix<D>,
    /// `L_qλ`.
    pub ql: Matrix<D>,
    /// `L_qq̇`.
    pub qv: Matrix<D>,
    /// `L_λλ`.
    pub ll: Matrix<D>,
    /// `L_λq̇`.
    pub lv: Matrix<D>,
    /// `L_q̇q̇`.
    pub vv: Matrix<D>,
}

impl<const D: usize> LagrangianBlocks<D> {
    /// The blocks of `model`'s new Lagrangian at `(y, ẏ)`.
    #[inline]
    pub(crate) fn of<S: System<D, M> + ?Sized, const M: usize>(
        model: &S,
        y: &State<D>,
        ydot: &State<D>,
    ) -> Result<Self, ModelError> {
        let drift = model.drift_jet(&y.q, &ydot.q, &y.lam);
        let control = model.control_jet(&y.q, &y.lam)?;
        let mut blocks = Self::new(y, ydot, &drift, &control);
        // A compile-time constant: a model without ℓ pays nothing for it.
        if S::RUNNING_COST {
            blocks.add_state_cost(&model.running_cost_jet(&y.q, &ydot.q));
        }
        Ok(blocks)
    }

    /// Adds the running state cost `+ℓ(q, q̇)` to L: its value, its gradient to `L_q`, `L_q̇`
    /// and its Hessian to `L_qq`, `L_qq̇`, `L_q̇q̇` (it does not involve λ).
    #[inline]
    pub(crate) fn add_state_cost(&mut self, ell: &CostJet<D>) {
        self.value += ell.value;
        self.grad[0] += ell.grad[0];
        self.grad[2] += ell.grad[1];
        self.qq += ell.hess[0][0];
        self.qv += ell.hess[0][1];
        self.vv += ell.hess[1][1];
    }

    /// The blocks at `(y, ẏ)` from the drift and control jets at the same point.
    #[inline]
    pub(crate) fn new<const M: usize>(
        y: &State<D>,
        ydot: &State<D>,
        drift: &DriftJet<D>,
        control: &ControlJet<D, M>,
    ) -> Self {
        let jq_lam = drift.jq.tr_mul(&y.lam);
        let jv_lam = drift.jv.tr_mul(&y.lam);
        let (value, ly, lw) = lagrangian_gradient(y, ydot, &drift.f, &jq_lam, &jv_lam, control);
        Self {
            value,
            grad: [ly.q, ly.lam, lw.q, lw.lam],
            qq: -drift.hqq - control.hess,
            ql: -(drift.jq + control.d_b_lam).transpose(),
            qv: -drift.hqv,
            ll: -control.b,
            lv: -drift.jv,
            vv: -drift.hvv,
        }
    }

    /// The full Hessian in `(q, λ, q̇, λ̇)` blocks.
    pub(crate) fn full(&self) -> LagrangianJet<D> {
        let z = Matrix::<D>::zeros();
        let id = Matrix::<D>::identity();
        let hess = [
            [self.qq, self.ql, self.qv, z],
            [self.ql.transpose(), self.ll, self.lv, z],
            [self.qv.transpose(), self.lv.transpose(), self.vv, -id],
            [z, z, -id, z],
        ];
        LagrangianJet {
            value: self.value,
            grad: self.grad,
            hess,
        }
    }
}

/// `L = −λ̇·q̇ − λ·f − c*` from `f = f(q, q̇)` and the conjugate of the control cost
/// `c* = ½ λᵀbλ` (without bounds): the one place the value of the new Lagrangian is written
/// (the running state cost ℓ is added to it where the model has one).
#[inline]
pub(crate) fn lagrangian_value<const D: usize>(
    y: &State<D>,
    ydot: &State<D>,
    f: &Vector<D>,
    conjugate: f64,
) -> f64 {
    -ydot.lam.dot(&ydot.q) - y.lam.dot(f) - conjugate
}

/// `(L, L_y, L_ẏ)` from `f`, `(∂f/∂q)ᵀλ`, `(∂f/∂q̇)ᵀλ` and the control terms:
///
/// ```text
/// L_q = −(∂f/∂q)ᵀλ − ∇c     L_λ = −f − bλ     L_q̇ = −λ̇ − (∂f/∂q̇)ᵀλ     L_λ̇ = −q̇
/// ```
#[inline]
pub(crate) fn lagrangian_gradient<const D: usize, const M: usize>(
    y: &State<D>,
    ydot: &State<D>,
    f: &Vector<D>,
    jq_lam: &Vector<D>,
    jv_lam: &Vector<D>,
    control: &ControlJet<D, M>,
) -> (f64, State<D>, State<D>) {
    let value = lagrangian_value(y, ydot, f, control.conjugate);
    let ly = State::new(-jq_lam - control.grad, -f - control.b_lam);
    let lw = State::new(-ydot.lam - jv_lam, -ydot.q);
    (value, ly, lw)
}

// ----------------------------------------------------------------------------------------
// Seeding and unpacking of dual numbers, used by the generated code.

/// `x` as first-order duals seeded in the variables `offset .. offset + D` of `N`.
pub fn seed_dual<const D: usize, const N: usize>(
    x: &Vector<D>,
    offset: usize,
) -> [DualSVec64<N>; D] {
    core::array::from_fn(|i| DualSVec64::from_re(x[i]).derivative(offset + i))
}

/// The variables of a dual-number evaluation that the components of `q` and `q̇` are:
/// `Some(j)` for variable `j`, `None` for a component the model function does not read (it is
/// passed as a constant, and its derivatives are zero). `#[ocp_system]` numbers only the
/// components a function reads, so a cyclic coordinate costs nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Seeds<const D: usize> {
    /// Variables of the components of `q`.
    pub q: [Option<usize>; D],
    /// Variables of the components of `q̇`.
    pub v: [Option<usize>; D],
}

/// `x` as first-order duals in `N` variables, component `i` seeded in variable `vars[i]` (a
/// constant where `None`).
#[inline]
pub fn seed_dual_with<const D: usize, const N: usize>(
    x: &Vector<D>,
    vars: &[Option<usize>; D],
) -> [DualSVec64<N>; D] {
    core::array::from_fn(|i| match vars[i] {
        Some(j) => DualSVec64::from_re(x[i]).derivative(j),
        None => DualSVec64::from_re(x[i]),
    })
}

/// `x` as second-order duals seeded in the variables `offset .. offset + D` of `N`.
pub fn seed_dual2<const D: usize, const N: usize>(
    x: &Vector<D>,
    offset: usize,
) -> [Dual2SVec64<N>; D] {
    core::array::from_fn(|i| Dual2SVec64::from_re(x[i]).derivative(offset + i))
}

/// `x` as second-order duals in `N` variables, component `i` seeded in variable `vars[i]`
/// (a constant where `None`).
#[inline]
pub fn seed_dual2_with<const D: usize, const N: usize>(
    x: &Vector<D>,
    vars: &[Option<usize>; D],
) -> [Dual2SVec64<N>; D] {
    core::array::from_fn(|i| match vars[i] {
        Some(j) => Dual2SVec64::from_re(x[i]).derivative(j),
        None => Dual2SVec64::from_re(x[i]),
    })
}

/// Entry `vars[i]` of `g` (0 for a component that is not a variable).
#[inline]
fn spread<const D: usize, const N: usize>(
    g: &SVector<f64, N>,
    vars: &[Option<usize>; D],
) -> Vector<D> {
    Vector::from_fn(|i, _| vars[i].map_or(0.0, |k| g[k]))
}

/// The `(vars_a[i], vars_b[j])` entries of `h` (0 where either is not a variable).
#[inline]
fn spread_block<const D: usize, const N: usize>(
    h: &SMatrix<f64, N, N>,
    vars: (&[Option<usize>; D], &[Option<usize>; D]),
) -> Matrix<D> {
    spread_block_with(vars, |k, l| h[(k, l)])
}

/// `entry(vars_a[i], vars_b[j])` at `(i, j)` where both are variables, 0 elsewhere (a
/// component that is not a variable has no derivatives). The one home of that rule: the
/// Hessian blocks of the drift and the control terms, and the Jacobians of the drift
/// (`vars_a` the identity on the components of f). Always inlined: left out of line, with
/// its closure, it costs the step jet a third more instructions.
#[inline(always)]
fn spread_block_with<const D: usize>(
    (vars_a, vars_b): (&[Option<usize>; D], &[Option<usize>; D]),
    entry: impl Fn(usize, usize) -> f64,
) -> Matrix<D> {
    let mut out = Matrix::zeros();
    for j in 0..D {
        for i in 0..D {
            if let (Some(k), Some(l)) = (vars_a[i], vars_b[j]) {
                out[(i, j)] = entry(k, l);
            }
        }
    }
    out
}

/// A constant `M × M` matrix as second-order duals (no derivative parts).
#[inline]
pub fn constant_matrix_dual2<const N: usize, const M: usize>(
    g: &[[f64; M]; M],
) -> [[Dual2SVec64<N>; M]; M] {
    g.map(|row| row.map(Dual2SVec64::from_re))
}

/// Gradient of a first-order dual (zero where nothing was seeded).
#[inline]
pub fn gradient<const N: usize>(x: &DualSVec64<N>) -> SVector<f64, N> {
    SVector::from(x.eps)
}

/// Gradient of a second-order dual.
#[inline]
pub fn gradient2<const N: usize>(x: &Dual2SVec64<N>) -> SVector<f64, N> {
    SVector::from(x.v1)
}

/// Hessian of a second-order dual.
#[inline]
pub fn hessian2<const N: usize>(x: &Dual2SVec64<N>) -> SMatrix<f64, N, N> {
    SMatrix::from_fn(|i, j| x.v2[i][j])
}

/// Copies the `(r, c)` `D × D` block of an `N × N` matrix.
fn sub_block<const D: usize, const N: usize>(
    m: &SMatrix<f64, N, N>,
    r: usize,
    c: usize,
) -> Matrix<D> {
    Matrix::from_fn(|i, j| m[(r * D + i, c * D + j)])
}

/// Unpacks `f(q, q̇)` evaluated on `Dual2SVec64<N>` (seeded as `seeds` says) into a
/// [`DriftJet`], contracting the component Hessians with `λ`: `∇²s = Σ_i λ_i ∇²f_i`.
#[inline]
pub fn drift_jet<const D: usize, const N: usize>(
    f: &[Dual2SVec64<N>; D],
    lam: &Vector<D>,
    seeds: &Seeds<D>,
) -> DriftJet<D> {
    // ∇²s = Σ_i λ_i ∇²f_i, entry by entry on the duals' own arrays.
    let mut h = [[0.0; N]; N];
    for (fi, l) in f.iter().zip(lam.iter()) {
        for (row, fi_row) in h.iter_mut().zip(fi.v2.iter()) {
            for (e, x) in row.iter_mut().zip(fi_row.iter()) {
                *e += *l * *x;
            }
        }
    }
    let components: [Option<usize>; D] = core::array::from_fn(Some);
    let jacobian = |vars| spread_block_with((&components, vars), |i, k| f[i].v1[k]);
    let hessian = |a, b| spread_block_with((a, b), |k, l| h[k][l]);
    DriftJet {
        f: Vector::from_fn(|i, _| f[i].re),
        jq: jacobian(&seeds.q),
        jv: jacobian(&seeds.v),
        hqq: hessian(&seeds.q, &seeds.q),
        hqv: hessian(&seeds.q, &seeds.v),
        hvv: hessian(&seeds.v, &seeds.v),
    }
}

/// `(∂f/∂q)ᵀλ` and `(∂f/∂q̇)ᵀλ` from `f` evaluated on first-order duals (seeded as `seeds`
/// says).
#[inline]
pub fn drift_costate_gradient<const D: usize, const N: usize>(
    f: &[DualSVec64<N>; D],
    lam: &Vector<D>,
    seeds: &Seeds<D>,
) -> (Vector<D>, Vector<D>) {
    let mut g = SVector::<f64, N>::zeros();
    for (fi, l) in f.iter().zip(lam.iter()) {
        g += gradient(fi) * *l;
    }
    (spread(&g, &seeds.q), spread(&g, &seeds.v))
}

/// Solves `g z = w` by Cholesky (`g` symmetric positive definite; only its lower triangle is
/// read), in any scalar. The pivots are checked on their real parts.
#[inline]
pub fn cholesky_solve<S: Scalar, const M: usize>(
    g: &[[S; M]; M],
    w: &[S; M],
) -> Result<[S; M], ModelError> {
    let scale = (0..M).map(|i| g[i][i].re().abs()).fold(0.0, f64::max);
    let mut l = [[S::zero(); M]; M];
    for j in 0..M {
        let mut d = g[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        let dv = d.re();
        if !(dv.is_finite() && dv > 1e-14 * scale) {
            return Err(ModelError::MetricNotPositiveDefinite {
                pivot: j,
                value: dv,
            });
        }
        let djj = d.sqrt();
        l[j][j] = djj;
        for i in j + 1..M {
            let mut s = g[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / djj;
        }
    }
    let mut z = *w;
    for i in 0..M {
        for k in 0..i {
            let t = l[i][k] * z[k];
            z[i] -= t;
        }
        z[i] /= l[i][i];
    }
    for i in (0..M).rev() {
        for k in i + 1..M {
            let t = l[k][i] * z[k];
            z[i] -= t;
        }
        z[i] /= l[i][i];
    }
    Ok(z)
}

/// Checks that the (real part of the) metric is symmetric.
fn check_symmetric<S: Scalar, const M: usize>(g: &[[S; M]; M]) -> Result<(), ModelError> {
    for row in 0..M {
        for col in 0..row {
            let (a, b) = (g[row][col].re(), g[col][row].re());
            if (a - b).abs() > 1e-12 * (1.0 + a.abs().max(b.abs())) {
                return Err(ModelError::MetricNotSymmetric { row, col });
            }
        }
    }
    Ok(())
}

/// Builds the [`ControlJet`] from `ρ(q)` and `g(q)` evaluated on `Dual2SVec64<N>`, `q`
/// seeded in the variables `q_vars` (`metric = None` means `g = I`), for the admissible
/// controls `controls`: `σ = ρᵀλ`, then `u`, `c*` by [`Controls`]' closed forms, `ρu`, and
/// `∇²_λ c* = ρ ∇²_σ c* ρᵀ`.
#[inline]
pub fn control_jet<const D: usize, const M: usize, const N: usize>(
    anchor: &[[Dual2SVec64<N>; M]; D],
    metric: Option<&[[Dual2SVec64<N>; M]; M]>,
    lam: &Vector<D>,
    q_vars: &[Option<usize>; D],
    controls: &Controls<M>,
) -> Result<ControlJet<D, M>, ModelError> {
    if controls.is_bounded() {
        // Out of line: the unbounded jet, the hot path of most models, stays small enough to
        // be inlined into the generated code.
        return bounded_control_jet(anchor, metric, lam, q_vars, controls);
    }
    let w = sigma(anchor, lam);
    let z = match metric {
        Some(g) => {
            check_symmetric(g)?;
            cholesky_solve(g, &w)?
        }
        None => w,
    };
    let mut c = Dual2SVec64::<N>::from_re(0.0);
    for a in 0..M {
        c += w[a] * z[a];
    }
    c *= 0.5;
    let b_lam: [Dual2SVec64<N>; D] = core::array::from_fn(|i| {
        let mut s = Dual2SVec64::<N>::from_re(0.0);
        for a in 0..M {
            s += anchor[i][a] * z[a];
        }
        s
    });
    // b = ρ g⁻¹ ρᵀ on real parts: column by column through g⁻¹ ρᵀ.
    let rho = SMatrix::<f64, D, M>::from_fn(|i, a| anchor[i][a].re);
    let ginv_rhot = match metric {
        Some(g) => {
            let g0: [[f64; M]; M] = core::array::from_fn(|a| core::array::from_fn(|b| g[a][b].re));
            let mut out = SMatrix::<f64, M, D>::zeros();
            for i in 0..D {
                let col: [f64; M] = core::array::from_fn(|a| rho[(i, a)]);
                let sol = cholesky_solve(&g0, &col)?;
                for a in 0..M {
                    out[(a, i)] = sol[a];
                }
            }
            out
        }
        None => rho.transpose(),
    };
    Ok(ControlJet {
        cost: c.re,
        conjugate: c.re,
        grad: spread(&gradient2(&c), q_vars),
        hess: spread_block(&hessian2(&c), (q_vars, q_vars)),
        b: rho * ginv_rhot,
        b_lam: Vector::from_fn(|i, _| b_lam[i].re),
        d_b_lam: Matrix::from_fn(|i, j| q_vars[j].map_or(0.0, |k| gradient2(&b_lam[i])[k])),
        u: SVector::from_fn(|a, _| z[a].re),
    })
}

/// Unpacks a cost `ℓ(q, q̇)` evaluated on `Dual2SVec64<N>`, seeded as `seeds` says (the
/// components it does not read have no derivatives).
#[inline]
pub fn cost_jet_with<const D: usize, const N: usize>(
    value: &Dual2SVec64<N>,
    seeds: &Seeds<D>,
) -> CostJet<D> {
    let hessian = |a, b| spread_block_with((a, b), |k, l| value.v2[k][l]);
    CostJet {
        value: value.re,
        grad: [
            spread(&gradient2(value), &seeds.q),
            spread(&gradient2(value), &seeds.v),
        ],
        hess: [
            [hessian(&seeds.q, &seeds.q), hessian(&seeds.q, &seeds.v)],
            [hessian(&seeds.v, &seeds.q), hessian(&seeds.v, &seeds.v)],
        ],
    }
}

/// `σ = ρᵀλ` on the duals of the anchor.
#[inline]
fn sigma<const D: usize, const M: usize, const N: usize>(
    anchor: &[[Dual2SVec64<N>; M]; D],
    lam: &Vector<D>,
) -> [Dual2SVec64<N>; M] {
    let mut w = [Dual2SVec64::<N>::from_re(0.0); M];
    for (a, wa) in w.iter_mut().enumerate() {
        for i in 0..D {
            *wa += anchor[i][a] * lam[i];
        }
    }
    w
}

/// [`control_jet`] on a bounded set: the closed forms of [`Controls`].
#[inline(never)]
fn bounded_control_jet<const D: usize, const M: usize, const N: usize>(
    anchor: &[[Dual2SVec64<N>; M]; D],
    metric: Option<&[[Dual2SVec64<N>; M]; M]>,
    lam: &Vector<D>,
    q_vars: &[Option<usize>; D],
    controls: &Controls<M>,
) -> Result<ControlJet<D, M>, ModelError> {
    let w = sigma(anchor, lam);
    let bounded = match controls {
        Controls::Box { lower, upper } => box_conjugate(&w, metric, lower, upper)?,
        Controls::Ball { radius } => ball_conjugate(&w, metric, *radius)?,
        Controls::BarrierBox {
            lower,
            upper,
            weight,
        } => barrier_conjugate(&w, metric, (lower, upper), *weight)?,
        Controls::Unbounded => unreachable!("an unbounded set takes the inline path"),
    };
    Ok(bounded.jet(anchor, &w, q_vars))
}

/// The control of a bounded set with its conjugate (both on duals in q) and the Hessian of
/// the conjugate in σ (real).
struct Bounded<const M: usize, const N: usize> {
    u: [Dual2SVec64<N>; M],
    conjugate: Dual2SVec64<N>,
    hess_sigma: SMatrix<f64, M, M>,
}

impl<const M: usize, const N: usize> Bounded<M, N> {
    /// The control jet: `c(u) = σ·u − c*`, `ρu` and its q-derivatives on the duals,
    /// `∇²_λ c* = ρ ∇²_σ c* ρᵀ`.
    fn jet<const D: usize>(
        &self,
        anchor: &[[Dual2SVec64<N>; M]; D],
        w: &[Dual2SVec64<N>; M],
        q_vars: &[Option<usize>; D],
    ) -> ControlJet<D, M> {
        let rho_u: [Dual2SVec64<N>; D] = core::array::from_fn(|i| {
            let mut s = Dual2SVec64::<N>::from_re(0.0);
            for a in 0..M {
                s += anchor[i][a] * self.u[a];
            }
            s
        });
        let rho = SMatrix::<f64, D, M>::from_fn(|i, a| anchor[i][a].re);
        let sigma_u: f64 = (0..M).map(|a| w[a].re * self.u[a].re).sum();
        let c = &self.conjugate;
        ControlJet {
            cost: sigma_u - c.re,
            conjugate: c.re,
            grad: spread(&gradient2(c), q_vars),
            hess: spread_block(&hessian2(c), (q_vars, q_vars)),
            b: rho * self.hess_sigma * rho.transpose(),
            b_lam: Vector::from_fn(|i, _| rho_u[i].re),
            d_b_lam: Matrix::from_fn(|i, j| q_vars[j].map_or(0.0, |k| gradient2(&rho_u[i])[k])),
            u: SVector::from_fn(|a, _| self.u[a].re),
        }
    }
}

/// The diagonal of the metric (1 without one), checked to be the whole metric.
fn metric_diagonal<const M: usize, const N: usize>(
    metric: Option<&[[Dual2SVec64<N>; M]; M]>,
    needed: &'static str,
) -> Result<[Dual2SVec64<N>; M], ModelError> {
    let Some(g) = metric else {
        return Ok([Dual2SVec64::<N>::from_re(1.0); M]);
    };
    let scale = (0..M).map(|a| g[a][a].re.abs()).fold(0.0, f64::max);
    for row in 0..M {
        for col in 0..M {
            if row != col && g[row][col].re.abs() > 1e-14 * scale {
                return Err(ModelError::MetricNotOfTheBoundsShape { needed, row, col });
            }
        }
        let d = g[row][row].re;
        if !(d.is_finite() && d > 1e-14 * scale) {
            return Err(ModelError::MetricNotPositiveDefinite {
                pivot: row,
                value: d,
            });
        }
    }
    Ok(core::array::from_fn(|a| g[a][a]))
}

/// The box `lower ≤ u ≤ upper` with `g = diag(g_a)`: per component
/// `u_a = clamp(σ_a/g_a, lower_a, upper_a)`, `c*_a = σ_a u_a − ½ g_a u_a²`, and
/// `∂²c*_a/∂σ_a² = 1/g_a` where `u_a` is inside its bounds, 0 where it saturates (the
/// one-sided derivative of a semismooth Newton method: a control exactly at its bound counts
/// as saturated).
fn box_conjugate<const M: usize, const N: usize>(
    w: &[Dual2SVec64<N>; M],
    metric: Option<&[[Dual2SVec64<N>; M]; M]>,
    lower: &[f64; M],
    upper: &[f64; M],
) -> Result<Bounded<M, N>, ModelError> {
    let g = metric_diagonal(metric, "diagonal")?;
    let mut hess_sigma = SMatrix::<f64, M, M>::zeros();
    let mut conjugate = Dual2SVec64::<N>::from_re(0.0);
    let u: [Dual2SVec64<N>; M] = core::array::from_fn(|a| {
        let free = w[a] / g[a];
        let ua = if free.re <= lower[a] {
            Dual2SVec64::<N>::from_re(lower[a])
        } else if free.re >= upper[a] {
            Dual2SVec64::<N>::from_re(upper[a])
        } else {
            hess_sigma[(a, a)] = 1.0 / g[a].re;
            free
        };
        conjugate += w[a] * ua - g[a] * ua * ua * 0.5;
        ua
    });
    Ok(Bounded {
        u,
        conjugate,
        hess_sigma,
    })
}

/// The box with a logarithmic barrier of weight ε ([`Controls::BarrierBox`]), `g = diag(g_a)`:
/// per component, with `u = c + w x`, the minimiser solves `x + ε β'(x) = z`,
/// `z = (σ/g − c)/w`, `β = −ln(1 − x²)`; `c* = σu − ½gu² − ε g w² β(x)` and
/// `∂²c*/∂σ² = 1/(g (1 + ε β''(x)))`. The root is found on the real parts; two Newton steps
/// on the duals from it give its first and second derivatives in q exactly.
fn barrier_conjugate<const M: usize, const N: usize>(
    w: &[Dual2SVec64<N>; M],
    metric: Option<&[[Dual2SVec64<N>; M]; M]>,
    (lower, upper): (&[f64; M], &[f64; M]),
    weight: f64,
) -> Result<Bounded<M, N>, ModelError> {
    let g = metric_diagonal(metric, "diagonal")?;
    let mut hess_sigma = SMatrix::<f64, M, M>::zeros();
    let mut conjugate = Dual2SVec64::<N>::from_re(0.0);
    let u: [Dual2SVec64<N>; M] = core::array::from_fn(|a| {
        let (centre, half) = (0.5 * (lower[a] + upper[a]), 0.5 * (upper[a] - lower[a]));
        let z = (w[a] / g[a] - centre) / half;
        let mut x = Dual2SVec64::<N>::from_re(barrier_point(z.re, weight));
        for _ in 0..2 {
            let d = -(x * x) + 1.0;
            let residual = x + x * (2.0 * weight) / d - z;
            let slope = (x * x + 1.0) * (2.0 * weight) / (d * d) + 1.0;
            x -= residual / slope;
        }
        let d = 1.0 - x.re * x.re;
        hess_sigma[(a, a)] = 1.0 / (g[a].re * (1.0 + 2.0 * weight * (1.0 + x.re * x.re) / (d * d)));
        let ua = x * half + centre;
        let barrier = -crate::scalar::Elementary::ln(&(-(x * x) + 1.0));
        conjugate += w[a] * ua - g[a] * ua * ua * 0.5 - g[a] * barrier * (weight * half * half);
        ua
    });
    Ok(Bounded {
        u,
        conjugate,
        hess_sigma,
    })
}

/// The ball `|u| ≤ radius` with `g = γI`: `u = σ/γ` and `c* = |σ|²/(2γ)` inside, else
/// `u = radius σ/|σ|`, `c* = radius |σ| − ½ γ radius²` and
/// `∇²_σ c* = (radius/|σ|)(I − σσᵀ/|σ|²)`.
fn ball_conjugate<const M: usize, const N: usize>(
    w: &[Dual2SVec64<N>; M],
    metric: Option<&[[Dual2SVec64<N>; M]; M]>,
    radius: f64,
) -> Result<Bounded<M, N>, ModelError> {
    let g = metric_diagonal(metric, "scalar (γI)")?;
    for a in 1..M {
        if (g[a].re - g[0].re).abs() > 1e-14 * g[0].re {
            return Err(ModelError::MetricNotOfTheBoundsShape {
                needed: "scalar (γI)",
                row: a,
                col: a,
            });
        }
    }
    let gamma = g[0];
    let norm_re = libm::sqrt(w.iter().map(|x| x.re * x.re).sum::<f64>());
    if norm_re <= gamma.re * radius {
        let mut conjugate = Dual2SVec64::<N>::from_re(0.0);
        for x in w {
            conjugate += *x * *x;
        }
        return Ok(Bounded {
            u: core::array::from_fn(|a| w[a] / gamma),
            conjugate: conjugate / (gamma * 2.0),
            hess_sigma: SMatrix::identity() / gamma.re,
        });
    }
    let mut square = Dual2SVec64::<N>::from_re(0.0);
    for x in w {
        square += *x * *x;
    }
    let norm = crate::scalar::Elementary::sqrt(&square);
    let unit = SVector::<f64, M>::from_fn(|a, _| w[a].re / norm_re);
    Ok(Bounded {
        u: core::array::from_fn(|a| w[a] * radius / norm),
        conjugate: norm * radius - gamma * (0.5 * radius * radius),
        hess_sigma: (SMatrix::identity() - unit * unit.transpose()) * (radius / norm_re),
    })
}

/// Unpacks `φ(q, q̇)` evaluated on `Dual2SVec64<N>` (N = 2d, seeds `q` then `q̇`).
pub fn terminal_jet<const D: usize, const N: usize>(phi: &Dual2SVec64<N>) -> CostJet<D> {
    const { assert!(N == 2 * D) };
    let g = gradient2(phi);
    let h = hessian2(phi);
    CostJet {
        value: phi.re,
        grad: [
            Vector::from_fn(|i, _| g[i]),
            Vector::from_fn(|i, _| g[D + i]),
        ],
        hess: [
            [sub_block(&h, 0, 0), sub_block(&h, 0, 1)],
            [sub_block(&h, 1, 0), sub_block(&h, 1, 1)],
        ],
    }
}

/// Unpacks terminal constraints `ψ(q, q̇)` evaluated on `Dual2SVec64<N>` (N = 2d): writes
/// `ψ_j` into `value[j]`, `(∇_q ψ_j, ∇_q̇ ψ_j)` into `grad[j]` and returns the
/// multiplier-weighted Hessian `Σ_j ν_j ∇²ψ_j` in blocks.
pub fn constraint_jet<const D: usize, const N: usize, const K: usize>(
    psi: &[Dual2SVec64<N>; K],
    nu: &[f64],
    value: &mut [f64],
    grad: &mut [[Vector<D>; 2]],
) -> [[Matrix<D>; 2]; 2] {
    const { assert!(N == 2 * D) };
    let mut h = SMatrix::<f64, N, N>::zeros();
    for (j, p) in psi.iter().enumerate() {
        value[j] = p.re;
        let g = gradient2(p);
        grad[j] = [
            Vector::from_fn(|i, _| g[i]),
            Vector::from_fn(|i, _| g[D + i]),
        ];
        h += hessian2(p) * nu[j];
    }
    [
        [sub_block(&h, 0, 0), sub_block(&h, 0, 1)],
        [sub_block(&h, 1, 0), sub_block(&h, 1, 1)],
    ]
}

/// Unpacks a symmetry generator `ξ(q)` evaluated on `DualSVec64<d>` seeded in `q` into
/// `(ξ(q), Dξ(q))`.
pub fn generator_jet<const D: usize>(xi: &[DualSVec64<D>; D]) -> (Vector<D>, Matrix<D>) {
    (
        Vector::from_fn(|i, _| xi[i].re),
        Matrix::from_fn(|i, j| gradient(&xi[i])[j]),
    )
}
