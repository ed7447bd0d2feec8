//! The discrete Lagrangians (variational integrators) that discretise the new Lagrangian.
//!
//! Both schemes here are quadrature rules on the linear interpolant of `y` over one step,
//!
//! ```text
//! L_d(y0, y1; h) = h Σ_i w_i L( (1 − c_i) y0 + c_i y1, (y1 − y0)/h ),
//! ```
//!
//! midpoint: one node `c = ½, w = 1`; trapezoidal: `c ∈ {0, 1}, w = ½` each. Both are
//! symmetric and of order 2. Everything computed from them (slot derivatives, Legendre maps,
//! DEL rows, cost and controls at the nodes) goes through a
//! [`Discretisation`](crate::Discretisation).

/// The discrete Lagrangian of a variational integrator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Scheme {
    /// `L_d = h L((y0 + y1)/2, (y1 − y0)/h)` (order 2).
    #[default]
    Midpoint,
    /// `L_d = h/2 [L(y0, (y1 − y0)/h) + L(y1, (y1 − y0)/h)]` (order 2).
    Trapezoidal,
}

impl Scheme {
    /// Quadrature nodes `(c_i, w_i)` of the scheme on the step `[0, 1]`.
    pub fn nodes(self) -> &'static [(f64, f64)] {
        match self {
            Scheme::Midpoint => &[(0.5, 1.0)],
            Scheme::Trapezoidal => &[(0.0, 0.5), (1.0, 0.5)],
        }
    }

    /// Order of accuracy of the discrete trajectory and cost.
    pub fn order(self) -> u32 {
        2
    }

    /// A short lowercase name (`"midpoint"`, `"trapezoidal"`).
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Midpoint => "midpoint",
            Scheme::Trapezoidal => "trapezoidal",
        }
    }
}
