//! The model trait: what `#[ocp_system]` generates for a control system, and the continuous
//! objects of the new Lagrangian that follow from it.

use crate::controls::Controls;
use crate::error::ModelError;
use crate::jet::{self, ControlJet, CostJet, DriftJet, LagrangianBlocks, LagrangianJet};
use crate::state::{Matrix, State, Vector};
use nalgebra::{SMatrix, SVector};

/// A control-affine mechanical system `q̈ = f(q, q̇) + ρ(q) u` with running cost
/// `ℓ(q, q̇) + ½ uᵀ g(q) u` and terminal cost `φ(q(T), q̇(T))`, with `D` degrees of freedom and
/// `M ≤ D` controls.
///
/// Implemented by `#[ocp_system]`: the required methods evaluate the user's model functions
/// on `f64` or on dual numbers seeded where derivatives are needed. The provided methods are
/// the continuous objects of the new Lagrangian (MATH.md §2)
///
/// ```text
/// L(q, λ, q̇, λ̇) = −λ̇·q̇ − λ·f(q, q̇) − ½ λᵀ b(q) λ + ℓ(q, q̇),     b = ρ g⁻¹ ρᵀ,
/// ```
///
/// where `λ` is the costate of the velocity with the normal multiplier `λ0 = −1`. A point of
/// `Y` is a [`State`] `y = (q, λ)`; its velocity `ẏ = (q̇, λ̇)` and momentum `p = (p_q, p_λ)` use
/// the same type.
///
/// A non-autonomous model (`f(t, q, q̇)`, `ρ(t, q)`, `g(t, q)`, [`Self::TIME_DEPENDENT`])
/// implements the `…_at` methods; its methods without the time are the model at `t = 0`, and
/// [`Self::at_time`] gives all the objects above at any `t`: `L(t, y, ẏ)`, its jets,
/// `H̃(t, y, p)`.
pub trait System<const D: usize, const M: usize> {
    /// The model's name (the implementing type).
    const NAME: &'static str;
    /// Names of the `#[symmetry]` generators, in declaration order.
    const SYMMETRIES: &'static [&'static str];
    /// Number `k` of terminal constraints `ψ(q(T), q̇(T)) = 0` the model declares (0: none).
    const TERMINAL_CONSTRAINTS: usize;

    /// The drift `f(q, q̇)`.
    fn drift(&self, q: &Vector<D>, v: &Vector<D>) -> Vector<D>;

    /// `f`, `∂f/∂q`, `∂f/∂q̇` and the Hessian of `s = λ·f` in `(q, q̇)`.
    fn drift_jet(&self, q: &Vector<D>, v: &Vector<D>, lam: &Vector<D>) -> DriftJet<D>;

    /// `((∂f/∂q)ᵀλ, (∂f/∂q̇)ᵀλ)`, first order only.
    fn drift_costate_gradient(
        &self,
        q: &Vector<D>,
        v: &Vector<D>,
        lam: &Vector<D>,
    ) -> (Vector<D>, Vector<D>);

    /// The anchor `ρ(q)` (column α = control field α).
    fn anchor(&self, q: &Vector<D>) -> SMatrix<f64, D, M>;

    /// The metric `g(q)` of the running cost (identity unless the model declares one).
    fn metric(&self, q: &Vector<D>) -> SMatrix<f64, M, M>;

    /// The control terms for the admissible controls `controls` ([`ControlJet`]: `u`, the
    /// conjugate `c*` of the control cost, `∇_λ c*`, `∇²_λ c*` and their `q`-derivatives);
    /// an error if `g(q)` is not symmetric positive definite, or not of the bounds' shape.
    fn control_jet_within(
        &self,
        q: &Vector<D>,
        lam: &Vector<D>,
        controls: &Controls<M>,
    ) -> Result<ControlJet<D, M>, ModelError>;

    /// The admissible controls the model declares (unbounded unless it declares bounds; a
    /// problem may tighten them).
    #[inline]
    fn admissible_controls(&self) -> Controls<M> {
        Controls::Unbounded
    }

    /// [`Self::control_jet_within`] the model's admissible controls.
    #[inline]
    fn control_jet(&self, q: &Vector<D>, lam: &Vector<D>) -> Result<ControlJet<D, M>, ModelError> {
        self.control_jet_within(q, lam, &self.admissible_controls())
    }

    /// The terminal cost `φ(q, q̇)` with gradient and Hessian (`φ ≡ 0` unless declared).
    fn terminal_jet(&self, q: &Vector<D>, v: &Vector<D>) -> CostJet<D>;

    /// The terminal constraints `ψ(q, q̇)`: writes `ψ_j` into `value[j]` and
    /// `(∇_q ψ_j, ∇_q̇ ψ_j)` into `grad[j]` (both of length [`Self::TERMINAL_CONSTRAINTS`]), and
    /// returns `Σ_j ν_j ∇²ψ_j` in `(q, q̇)` blocks. A model without constraints writes nothing.
    fn terminal_constraint_jet(
        &self,
        q: &Vector<D>,
        v: &Vector<D>,
        nu: &[f64],
        value: &mut [f64],
        grad: &mut [[Vector<D>; 2]],
    ) -> [[Matrix<D>; 2]; 2];

    /// Symmetry generator `index`: `(ξ(q), Dξ(q))`, or `None` past the last one.
    fn symmetry_generator(&self, index: usize, q: &Vector<D>) -> Option<(Vector<D>, Matrix<D>)>;

    // ------------------------------------------------------------------------------------
    // Time. A model whose drift, anchor or metric takes the time `t` first implements these;
    // for it the methods above are the model at `t = 0`. The defaults (autonomous models)
    // ignore `t`, so that the time-taking calls of the solvers cost nothing there.

    /// Whether `f`, `ρ`, `g` or `ℓ` depend on time (one of them takes `t` first); then the
    /// methods without the time evaluate the model at `t = 0`.
    const TIME_DEPENDENT: bool = false;

    /// Whether the model has a running state cost `ℓ` (a `running_cost` function).
    const RUNNING_COST: bool = false;

    /// The running state cost `ℓ(q, q̇)` with its gradient and Hessian (zero for a model
    /// without one; the model at `t = 0` for a time-dependent one).
    #[inline]
    fn running_cost_jet(&self, q: &Vector<D>, v: &Vector<D>) -> CostJet<D> {
        let _ = (q, v);
        CostJet::zero()
    }

    /// [`Self::running_cost_jet`] at time `t` (derivatives in `(q, q̇)` only).
    #[inline]
    fn running_cost_jet_at(&self, t: f64, q: &Vector<D>, v: &Vector<D>) -> CostJet<D> {
        let _ = t;
        self.running_cost_jet(q, v)
    }

    /// The drift `f(t, q, q̇)`.
    #[inline]
    fn drift_at(&self, t: f64, q: &Vector<D>, v: &Vector<D>) -> Vector<D> {
        let _ = t;
        self.drift(q, v)
    }

    /// [`Self::drift_jet`] at time `t` (derivatives in `(q, q̇)` only).
    #[inline]
    fn drift_jet_at(&self, t: f64, q: &Vector<D>, v: &Vector<D>, lam: &Vector<D>) -> DriftJet<D> {
        let _ = t;
        self.drift_jet(q, v, lam)
    }

    /// [`Self::drift_costate_gradient`] at time `t`.
    #[inline]
    fn drift_costate_gradient_at(
        &self,
        t: f64,
        q: &Vector<D>,
        v: &Vector<D>,
        lam: &Vector<D>,
    ) -> (Vector<D>, Vector<D>) {
        let _ = t;
        self.drift_costate_gradient(q, v, lam)
    }

    /// The anchor `ρ(t, q)`.
    #[inline]
    fn anchor_at(&self, t: f64, q: &Vector<D>) -> SMatrix<f64, D, M> {
        let _ = t;
        self.anchor(q)
    }

    /// The metric `g(t, q)`.
    #[inline]
    fn metric_at(&self, t: f64, q: &Vector<D>) -> SMatrix<f64, M, M> {
        let _ = t;
        self.metric(q)
    }

    /// [`Self::control_jet_within`] at time `t` (derivatives in `q` only).
    #[inline]
    fn control_jet_within_at(
        &self,
        t: f64,
        q: &Vector<D>,
        lam: &Vector<D>,
        controls: &Controls<M>,
    ) -> Result<ControlJet<D, M>, ModelError> {
        let _ = t;
        self.control_jet_within(q, lam, controls)
    }

    /// The model with its time frozen at `t`: an autonomous [`System`] whose methods (the
    /// Lagrangian `L(t, y, ẏ)`, its jets, the Legendre maps, `H̃`, …) are those of this model
    /// at time `t`. For an autonomous model it is the model itself.
    #[inline]
    fn at_time(&self, t: f64) -> AtTime<'_, Self, M>
    where
        Self: Sized,
    {
        AtTime {
            model: self,
            t,
            controls: self.admissible_controls(),
        }
    }

    // ------------------------------------------------------------------------------------
    // Continuous objects of the new Lagrangian (provided).

    /// `b(q) = ρ(q) g(q)⁻¹ ρ(q)ᵀ` (d × d, symmetric positive semi-definite, rank m).
    fn coupling(&self, q: &Vector<D>) -> Result<Matrix<D>, ModelError> {
        Ok(self.control_jet(q, &Vector::zeros())?.b)
    }

    /// The optimal control law `u = g(q)⁻¹ ρ(q)ᵀ λ`.
    fn control(&self, q: &Vector<D>, lam: &Vector<D>) -> Result<SVector<f64, M>, ModelError> {
        Ok(self.control_jet(q, lam)?.u)
    }

    /// The control cost `½ uᵀ g(q) u` at the optimal control (`= ½ λᵀ b(q) λ` without bounds).
    fn control_cost(&self, q: &Vector<D>, lam: &Vector<D>) -> Result<f64, ModelError> {
        Ok(self.control_jet(q, lam)?.cost)
    }

    /// The running state cost `ℓ(q, q̇)` (0 for a model without one).
    #[inline]
    fn state_cost(&self, q: &Vector<D>, v: &Vector<D>) -> f64 {
        if Self::RUNNING_COST {
            self.running_cost_jet(q, v).value
        } else {
            0.0
        }
    }

    /// `∇_q̇ ℓ(q, q̇)`, the running state cost's share of the momentum `p_q`.
    #[inline]
    fn state_cost_velocity_gradient(&self, q: &Vector<D>, v: &Vector<D>) -> Vector<D> {
        if Self::RUNNING_COST {
            self.running_cost_jet(q, v).grad[1]
        } else {
            Vector::zeros()
        }
    }

    /// The terminal cost `φ(q, q̇)`.
    fn terminal_cost(&self, q: &Vector<D>, v: &Vector<D>) -> f64 {
        self.terminal_jet(q, v).value
    }

    /// The new Lagrangian `L(y, ẏ) = −λ̇·q̇ − λ·f(q, q̇) − ½ λᵀ b(q) λ + ℓ(q, q̇)`.
    fn lagrangian(&self, y: &State<D>, ydot: &State<D>) -> Result<f64, ModelError> {
        let f = self.drift(&y.q, &ydot.q);
        let c = self.control_jet(&y.q, &y.lam)?.conjugate;
        Ok(jet::lagrangian_value(y, ydot, &f, c) + self.state_cost(&y.q, &ydot.q))
    }

    /// `L` with its first derivatives `(L, L_y, L_ẏ)` (see [`LagrangianJet::new`] for the
    /// formulas), without second-order duals.
    #[inline]
    fn lagrangian_gradient(
        &self,
        y: &State<D>,
        ydot: &State<D>,
    ) -> Result<(f64, State<D>, State<D>), ModelError> {
        let f = self.drift(&y.q, &ydot.q);
        let (jq_lam, jv_lam) = self.drift_costate_gradient(&y.q, &ydot.q, &y.lam);
        let control = self.control_jet(&y.q, &y.lam)?;
        let (mut value, mut ly, mut lw) =
            jet::lagrangian_gradient(y, ydot, &f, &jq_lam, &jv_lam, &control);
        if Self::RUNNING_COST {
            let ell = self.running_cost_jet(&y.q, &ydot.q);
            value += ell.value;
            ly.q += ell.grad[0];
            lw.q += ell.grad[1];
        }
        Ok((value, ly, lw))
    }

    /// `L` with its gradient and Hessian in `(q, λ, q̇, λ̇)` (see [`LagrangianJet::new`]).
    fn lagrangian_jet(
        &self,
        y: &State<D>,
        ydot: &State<D>,
    ) -> Result<LagrangianJet<D>, ModelError> {
        Ok(LagrangianBlocks::of(self, y, ydot)?.full())
    }

    /// The Legendre transform `p = ∂L/∂ẏ`:
    /// `p_q = −λ̇ − (∂f/∂q̇)ᵀ λ + ∂ℓ/∂q̇`, `p_λ = −q̇`.
    fn momenta(&self, y: &State<D>, ydot: &State<D>) -> State<D> {
        let (_, jv_lam) = self.drift_costate_gradient(&y.q, &ydot.q, &y.lam);
        let ell_v = self.state_cost_velocity_gradient(&y.q, &ydot.q);
        State::new(-ydot.lam - jv_lam + ell_v, -ydot.q)
    }

    /// The inverse Legendre transform (L is hyperregular):
    /// `q̇ = −p_λ`, `λ̇ = −p_q − (∂f/∂q̇(q, −p_λ))ᵀ λ + ∂ℓ/∂q̇(q, −p_λ)`.
    fn velocities(&self, y: &State<D>, p: &State<D>) -> State<D> {
        let v = -p.lam;
        let (_, jv_lam) = self.drift_costate_gradient(&y.q, &v, &y.lam);
        let ell_v = self.state_cost_velocity_gradient(&y.q, &v);
        State::new(v, -p.q - jv_lam + ell_v)
    }

    /// The Hamiltonian `H̃(q, λ, p_q, p_λ) = −p_λ·p_q + λ·f(q, −p_λ) + ½ λᵀ b(q) λ − ℓ(q, −p_λ)`
    /// (`= p·ẏ − L`; conserved when f, ρ, g, ℓ do not depend on time, otherwise
    /// `dH̃/dt = −∂L/∂t`: take it from [`Self::at_time`]).
    fn hamiltonian(&self, y: &State<D>, p: &State<D>) -> Result<f64, ModelError> {
        let v = -p.lam;
        let f = self.drift(&y.q, &v);
        let c = self.control_jet(&y.q, &y.lam)?.conjugate;
        Ok(-p.lam.dot(&p.q) + y.lam.dot(&f) + c - self.state_cost(&y.q, &v))
    }

    /// The Euler–Lagrange equations of L solved for `ÿ` (the PMP necessary conditions):
    ///
    /// ```text
    /// q̈ = f + b λ
    /// λ̈ = (∂f/∂q)ᵀλ + ∇_q c − s_q̇q q̇ − s_q̇q̇ q̈ − (∂f/∂q̇)ᵀ λ̇ − ℓ_q + ℓ_q̇q q̇ + ℓ_q̇q̇ q̈,
    ///     s = λ·f, c = ½ λᵀbλ
    /// ```
    fn euler_lagrange(&self, y: &State<D>, ydot: &State<D>) -> Result<State<D>, ModelError> {
        let (v, mu) = (&ydot.q, &ydot.lam);
        let drift = self.drift_jet(&y.q, v, &y.lam);
        let control = self.control_jet(&y.q, &y.lam)?;
        let qdd = drift.f + control.b_lam;
        let mut ldd = drift.jq.tr_mul(&y.lam) + control.grad
            - drift.hqv.tr_mul(v)
            - drift.hvv * qdd
            - drift.jv.tr_mul(mu);
        if Self::RUNNING_COST {
            // d/dt ∂ℓ/∂q̇ − ∂ℓ/∂q, from the q-row d/dt ∂L/∂q̇ = ∂L/∂q.
            let ell = self.running_cost_jet(&y.q, v);
            ldd += ell.hess[0][1].tr_mul(v) + ell.hess[1][1] * qdd - ell.grad[0];
        }
        Ok(State::new(qdd, ldd))
    }

    /// The cotangent lift of symmetry `index` at `y`: `ξ_Y(q, λ) = (ξ(q), −Dξ(q)ᵀ λ)`.
    fn symmetry_lift(&self, index: usize, y: &State<D>) -> Option<State<D>> {
        let (xi, dxi) = self.symmetry_generator(index, &y.q)?;
        Some(State::new(xi, -dxi.tr_mul(&y.lam)))
    }

    /// The Noether momentum map of symmetry `index` from a momentum:
    /// `I = p·ξ_Y(y) = p_q·ξ(q) − p_λ·(Dξ(q))ᵀ λ`.
    fn momentum_map(&self, index: usize, y: &State<D>, p: &State<D>) -> Option<f64> {
        Some(p.dot(&self.symmetry_lift(index, y)?))
    }

    /// The momentum map of symmetry `index` along a curve: `I(y, ẏ) = p(y, ẏ)·ξ_Y(y)`.
    fn momentum_map_at(&self, index: usize, y: &State<D>, ydot: &State<D>) -> Option<f64> {
        self.momentum_map(index, y, &self.momenta(y, ydot))
    }
}

/// A model with its time frozen at `t` ([`System::at_time`]): the autonomous system
/// `f(t, ·)`, `ρ(t, ·)`, `g(t, ·)`, through which the solvers evaluate the new Lagrangian
/// `L(t, y, ẏ)` at the absolute time of each quadrature node.
#[derive(Debug)]
pub struct AtTime<'a, S, const M: usize> {
    model: &'a S,
    t: f64,
    controls: Controls<M>,
}

// Manual impls: `S` itself need not be `Clone`.
impl<S, const M: usize> Clone for AtTime<'_, S, M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<S, const M: usize> Copy for AtTime<'_, S, M> {}

impl<'a, S, const M: usize> AtTime<'a, S, M> {
    /// The same model with the admissible controls `controls` (a problem's, which may be
    /// tighter than the model's).
    pub fn with_controls(self, controls: Controls<M>) -> Self {
        Self { controls, ..self }
    }

    /// The model.
    pub fn model(&self) -> &'a S {
        self.model
    }

    /// The time `t`.
    pub fn time(&self) -> f64 {
        self.t
    }
}

impl<S: System<D, M>, const D: usize, const M: usize> System<D, M> for AtTime<'_, S, M> {
    const NAME: &'static str = S::NAME;
    const SYMMETRIES: &'static [&'static str] = S::SYMMETRIES;
    const TERMINAL_CONSTRAINTS: usize = S::TERMINAL_CONSTRAINTS;
    const RUNNING_COST: bool = S::RUNNING_COST;

    #[inline]
    fn drift(&self, q: &Vector<D>, v: &Vector<D>) -> Vector<D> {
        self.model.drift_at(self.t, q, v)
    }

    #[inline]
    fn running_cost_jet(&self, q: &Vector<D>, v: &Vector<D>) -> CostJet<D> {
        self.model.running_cost_jet_at(self.t, q, v)
    }

    #[inline]
    fn drift_jet(&self, q: &Vector<D>, v: &Vector<D>, lam: &Vector<D>) -> DriftJet<D> {
        self.model.drift_jet_at(self.t, q, v, lam)
    }

    #[inline]
    fn drift_costate_gradient(
        &self,
        q: &Vector<D>,
        v: &Vector<D>,
        lam: &Vector<D>,
    ) -> (Vector<D>, Vector<D>) {
        self.model.drift_costate_gradient_at(self.t, q, v, lam)
    }

    #[inline]
    fn anchor(&self, q: &Vector<D>) -> SMatrix<f64, D, M> {
        self.model.anchor_at(self.t, q)
    }

    #[inline]
    fn metric(&self, q: &Vector<D>) -> SMatrix<f64, M, M> {
        self.model.metric_at(self.t, q)
    }

    #[inline]
    fn admissible_controls(&self) -> Controls<M> {
        self.controls
    }

    #[inline]
    fn control_jet_within(
        &self,
        q: &Vector<D>,
        lam: &Vector<D>,
        controls: &Controls<M>,
    ) -> Result<ControlJet<D, M>, ModelError> {
        self.model.control_jet_within_at(self.t, q, lam, controls)
    }

    #[inline]
    fn terminal_jet(&self, q: &Vector<D>, v: &Vector<D>) -> CostJet<D> {
        self.model.terminal_jet(q, v)
    }

    #[inline]
    fn terminal_constraint_jet(
        &self,
        q: &Vector<D>,
        v: &Vector<D>,
        nu: &[f64],
        value: &mut [f64],
        grad: &mut [[Vector<D>; 2]],
    ) -> [[Matrix<D>; 2]; 2] {
        self.model.terminal_constraint_jet(q, v, nu, value, grad)
    }

    #[inline]
    fn symmetry_generator(&self, index: usize, q: &Vector<D>) -> Option<(Vector<D>, Matrix<D>)> {
        self.model.symmetry_generator(index, q)
    }
}
