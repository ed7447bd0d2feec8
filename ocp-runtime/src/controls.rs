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
            _ => Err("a box of controls and a bound of |u| cannot be combined"),
        }
    }
}
