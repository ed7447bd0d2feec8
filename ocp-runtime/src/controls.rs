//! The admissible controls `U` of a problem: unbounded, a box, or a ball (MATH.md §13).
//!
//! The control is eliminated from the direct Lagrangian by `min_{u ∈ U} [½uᵀgu − σ·u] =
//! −c*(σ)`, `σ = ρᵀλ`, with `c*` the convex conjugate of the control cost restricted to `U`.
//! For the three sets here the minimiser is in closed form: `u = g⁻¹σ` without bounds, a
//! clamp per component on a box (diagonal `g`), a radial projection on a ball (`g = γI`).

use nalgebra::SVector;

/// The set `U` the control takes its values in.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Controls<const M: usize> {
    /// `u ∈ R^m`: `c*(σ) = ½ σᵀg⁻¹σ`, `u = g⁻¹σ`.
    #[default]
    Unbounded,
    /// `lower_i ≤ u_i ≤ upper_i` (a diagonal metric `g = diag(g_i)`): per component
    /// `u_i = clamp(σ_i/g_i, lower_i, upper_i)` and `c*_i = σ_i u_i − ½ g_i u_i²` (a Huber
    /// function of σ_i: C¹, its second derivative jumps from `1/g_i` to 0 where `u_i` saturates).
    Box {
        /// Lower bounds.
        lower: [f64; M],
        /// Upper bounds.
        upper: [f64; M],
    },
    /// `|u| ≤ radius` (a thrust magnitude; `g = γI`): `u = σ/γ`, shortened to length `radius`
    /// when it is longer, `c* = |σ|²/(2γ)` or `radius |σ| − ½ γ radius²`.
    Ball {
        /// The largest `|u|`.
        radius: f64,
    },
    /// The box `lower < u < upper` (finite, a diagonal metric) reached through a logarithmic
    /// barrier: the control cost `½ g_i u_i² − weight · g_i w_i² ln(1 − x_i²)` with
    /// `u_i = c_i + w_i x_i` (centre c, half-width w). Its conjugate is smooth, the control
    /// strictly inside the box, and it tends to the box's as `weight → 0`: a smooth path to
    /// a saturated solution for a continuation in the weight.
    BarrierBox {
        /// Lower bounds.
        lower: [f64; M],
        /// Upper bounds.
        upper: [f64; M],
        /// The barrier's weight `ε > 0` (relative to the control cost at the box's edge).
        weight: f64,
    },
}

impl<const M: usize> Controls<M> {
    /// The symmetric box `|u_i| ≤ bound_i`.
    pub fn symmetric_box(bound: [f64; M]) -> Self {
        Controls::Box {
            lower: bound.map(|b| -b),
            upper: bound,
        }
    }

    /// The control `u` of `U` nearest to the unbounded optimum `free = g⁻¹σ` in the metric:
    /// the clamp per component on a box (diagonal g), the radial projection on a ball
    /// (`g = γI`) — the optimal control of the closed forms above.
    pub fn project(&self, free: SVector<f64, M>) -> SVector<f64, M> {
        match self {
            Controls::Unbounded => free,
            Controls::Box { lower, upper } => {
                SVector::from_fn(|a, _| free[a].clamp(lower[a], upper[a]))
            }
            Controls::BarrierBox {
                lower,
                upper,
                weight,
            } => SVector::from_fn(|a, _| {
                let (c, w) = (0.5 * (lower[a] + upper[a]), 0.5 * (upper[a] - lower[a]));
                c + w * barrier_point((free[a] - c) / w, *weight)
            }),
            Controls::Ball { radius } => {
                let norm = free.norm();
                if norm > *radius {
                    free * (*radius / norm)
                } else {
                    free
                }
            }
        }
    }

    /// The switching functions at the unbounded optimum `free`: one per face of `U`, positive
    /// where the control is saturated on that face and negative where it is not (`u_a − upper_a`
    /// and `lower_a − u_a` for a box, `|u| − radius` for a ball); `f(j, value)` for each. A
    /// switch is where one changes sign. None for unbounded controls and the smooth barrier.
    #[cfg(feature = "alloc")]
    pub(crate) fn switching_functions(
        &self,
        free: &SVector<f64, M>,
        mut f: impl FnMut(usize, f64),
    ) {
        match self {
            Controls::Box { lower, upper } => {
                for a in 0..M {
                    f(2 * a, free[a] - upper[a]);
                    f(2 * a + 1, lower[a] - free[a]);
                }
            }
            Controls::Ball { radius } => f(0, free.norm() - radius),
            Controls::Unbounded | Controls::BarrierBox { .. } => {}
        }
    }

    /// Whether `U` is bounded.
    pub fn is_bounded(&self) -> bool {
        !matches!(self, Controls::Unbounded)
    }

    /// What is wrong with the set, if anything: bounds must be finite (a box may leave a side
    /// open with ±∞), ordered `lower < upper` with 0 allowed anywhere, a radius finite and
    /// positive.
    pub(crate) fn check(&self) -> Result<(), &'static str> {
        match self {
            Controls::Unbounded => Ok(()),
            Controls::Box { lower, upper } => {
                let ordered = lower.iter().zip(upper).all(|(l, u)| l < u);
                let not_nan = lower.iter().chain(upper).all(|b| !b.is_nan());
                let open = lower.contains(&f64::INFINITY) || upper.contains(&f64::NEG_INFINITY);
                if !not_nan {
                    Err("a control bound is NaN")
                } else if open || !ordered {
                    Err("every control bound needs lower < upper")
                } else {
                    Ok(())
                }
            }
            Controls::Ball { radius } => {
                if radius.is_finite() && *radius > 0.0 {
                    Ok(())
                } else {
                    Err("the bound of |u| must be finite and positive")
                }
            }
            Controls::BarrierBox {
                lower,
                upper,
                weight,
            } => {
                let finite = lower.iter().chain(upper).all(|b| b.is_finite());
                let ordered = lower.iter().zip(upper).all(|(l, u)| l < u);
                if !(finite && ordered) {
                    Err("a barrier box needs finite bounds with lower < upper")
                } else if !(weight.is_finite() && *weight > 0.0) {
                    Err("the weight of a barrier must be finite and positive")
                } else {
                    Ok(())
                }
            }
        }
    }

    /// The intersection of two sets, where it is one of the three kinds (a box within a box,
    /// a ball within a ball, anything within the unbounded set).
    ///
    /// # Errors
    /// The reason when the intersection of a box and a ball is asked for (no closed form).
    pub fn intersect(&self, other: &Self) -> Result<Self, &'static str> {
        match (self, other) {
            (Controls::Unbounded, c) | (c, Controls::Unbounded) => Ok(*c),
            (
                Controls::Box {
                    lower: l1,
                    upper: u1,
                },
                Controls::Box {
                    lower: l2,
                    upper: u2,
                },
            ) => Ok(Controls::Box {
                lower: core::array::from_fn(|i| l1[i].max(l2[i])),
                upper: core::array::from_fn(|i| u1[i].min(u2[i])),
            }),
            (Controls::Ball { radius: r1 }, Controls::Ball { radius: r2 }) => Ok(Controls::Ball {
                radius: r1.min(*r2),
            }),
            _ => Err(
                "these bounds cannot be combined (a box with a bound of |u|, or a barrier \
                      box with other bounds)",
            ),
        }
    }
}

/// The point `x ∈ (−1, 1)` of the barrier box in normalised coordinates for the normalised
/// unbounded optimum `z = (g⁻¹σ − c)/w`: the root of `x + ε β'(x) = z`, `β = −ln(1 − x²)`
/// (increasing in x from −∞ to ∞: Newton inside a bracket that bisection keeps).
pub(crate) fn barrier_point(z: f64, weight: f64) -> f64 {
    let (mut lo, mut hi) = (-1.0_f64, 1.0_f64);
    let mut x = z.clamp(-0.5, 0.5);
    for _ in 0..200 {
        let d = 1.0 - x * x;
        let f = x + 2.0 * weight * x / d - z;
        if f == 0.0 {
            return x;
        }
        if f > 0.0 {
            hi = x;
        } else {
            lo = x;
        }
        let slope = 1.0 + 2.0 * weight * (1.0 + x * x) / (d * d);
        let mut next = x - f / slope;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - x).abs() <= 4.0 * f64::EPSILON * x.abs().max(f64::MIN_POSITIVE)
            || next == lo
            || next == hi
        {
            return next;
        }
        x = next;
    }
    x
}
