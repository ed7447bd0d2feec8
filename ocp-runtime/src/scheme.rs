//! The discrete Lagrangians (variational integrators) that discretise the new Lagrangian:
//! Galerkin discrete Lagrangians (MATH.md §8).
//!
//! On one step `y(t_k + τh) = Σ_j ℓ_j(τ) Y_j` is the polynomial of degree `s` through the
//! control points `Y_0 = y_k`, interior `Y_1 … Y_{s−1}` and `Y_s = y_{k+1}`, placed at the
//! Lobatto points `0 = d_0 < … < d_s = 1` of the step, and with a quadrature `(c_i, w_i)` on
//! `[0, 1]`
//!
//! ```text
//! A(Y_0 … Y_s) = h Σ_i w_i L( Σ_j ℓ_j(c_i) Y_j, (1/h) Σ_j ℓ'_j(c_i) Y_j ),
//! L_d(y_k, y_{k+1}) = A at the interior stationary point ∂A/∂Y_j = 0 (j = 1 … s − 1).
//! ```
//!
//! - [`Scheme::Midpoint`] (`gauss(1)`) and [`Scheme::Trapezoidal`] (`lobatto(2)`) are the
//!   two-point members (`s = 1`, the linear interpolant): order 2.
//! - Lobatto quadrature on the control points themselves (the Lobatto IIIA–IIIB partitioned
//!   Runge–Kutta method): `lobatto(n)` has `n = s + 1` stages and order `2n − 2`.
//! - Gauss quadrature with `s` points: `gauss(s)`, nominal order `2s`.
//!
//! Every value of [`Scheme`] is a valid scheme; [`Scheme::lobatto`] and [`Scheme::gauss`]
//! return `None` for a member that is not provided. Everything computed from a scheme (slot
//! derivatives, Legendre maps, DEL rows, cost and controls at the nodes) goes through a
//! [`Discretisation`](crate::Discretisation).

use core::fmt;
use core::str::FromStr;

/// The discrete Lagrangian of a variational integrator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Scheme {
    /// `L_d = h L((y0 + y1)/2, (y1 − y0)/h)` (`gauss(1)`, order 2).
    #[default]
    Midpoint,
    /// `L_d = h/2 [L(y0, (y1 − y0)/h) + L(y1, (y1 − y0)/h)]` (`lobatto(2)`, order 2).
    Trapezoidal,
    /// Lobatto IIIA–IIIB with 3 stages: quadratic `y`, Simpson's rule (order 4).
    Lobatto3,
    /// Lobatto IIIA–IIIB with 4 stages: cubic `y` (order 6).
    Lobatto4,
    /// Lobatto IIIA–IIIB with 5 stages: quartic `y` (order 8).
    Lobatto5,
    /// Galerkin with quadratic `y` and 2 Gauss points (order 4).
    Gauss2,
    /// Galerkin with cubic `y` and 3 Gauss points (order 6).
    Gauss3,
    /// Galerkin with quartic `y` and 4 Gauss points (order 8).
    Gauss4,
}

/// The largest number of interior control points of a provided scheme.
pub(crate) const MAX_INTERIOR: usize = 3;
const MAX_POINTS: usize = MAX_INTERIOR + 2;

/// Lobatto points on `[0, 1]` for 2 … 5 points (the control points of degree 1 … 4).
const LOBATTO_POINTS: [&[f64]; 4] = [
    &[0.0, 1.0],
    &[0.0, 0.5, 1.0],
    &[0.0, 0.276_393_202_250_021, 0.723_606_797_749_979, 1.0],
    &[
        0.0,
        0.172_673_164_646_011_43,
        0.5,
        0.827_326_835_353_988_5,
        1.0,
    ],
];
const LOBATTO_NODES: [&[(f64, f64)]; 4] = [
    &[(0.0, 0.5), (1.0, 0.5)],
    &[(0.0, 1.0 / 6.0), (0.5, 4.0 / 6.0), (1.0, 1.0 / 6.0)],
    &[
        (0.0, 1.0 / 12.0),
        (0.276_393_202_250_021, 5.0 / 12.0),
        (0.723_606_797_749_979, 5.0 / 12.0),
        (1.0, 1.0 / 12.0),
    ],
    &[
        (0.0, 1.0 / 20.0),
        (0.172_673_164_646_011_43, 49.0 / 180.0),
        (0.5, 64.0 / 180.0),
        (0.827_326_835_353_988_5, 49.0 / 180.0),
        (1.0, 1.0 / 20.0),
    ],
];
/// Gauss–Legendre points and weights on `[0, 1]` for 1 … 4 points.
const GAUSS_NODES: [&[(f64, f64)]; 4] = [
    &[(0.5, 1.0)],
    &[
        (0.211_324_865_405_187_1, 0.5),
        (0.788_675_134_594_812_9, 0.5),
    ],
    &[
        (0.112_701_665_379_258_31, 5.0 / 18.0),
        (0.5, 8.0 / 18.0),
        (0.887_298_334_620_741_7, 5.0 / 18.0),
    ],
    &[
        (0.069_431_844_202_973_71, 0.173_927_422_568_726_92),
        (0.330_009_478_207_571_87, 0.326_072_577_431_273_05),
        (0.669_990_521_792_428_1, 0.326_072_577_431_273_05),
        (0.930_568_155_797_026_3, 0.173_927_422_568_726_92),
    ],
];

/// The Lagrange basis of a scheme's control points evaluated at its quadrature nodes.
#[derive(Debug)]
pub(crate) struct Tableau {
    /// Control points `d_0 … d_s` (`s + 1` of them).
    pub points: &'static [f64],
    /// Quadrature `(c_i, w_i)`.
    pub nodes: &'static [(f64, f64)],
    /// `basis[i][j] = ℓ_j(c_i)`.
    pub basis: [[f64; MAX_POINTS]; MAX_POINTS],
    /// `slope[i][j] = ℓ'_j(c_i)` (on `[0, 1]`; divide by `h` for time derivatives).
    pub slope: [[f64; MAX_POINTS]; MAX_POINTS],
}

/// `(ℓ_j(x), ℓ'_j(x))` for the Lagrange basis on `points`.
const fn lagrange(points: &[f64], j: usize, x: f64) -> (f64, f64) {
    let n = points.len();
    let (mut value, mut slope) = (1.0, 0.0);
    let mut m = 0;
    while m < n {
        if m != j {
            let denominator = points[j] - points[m];
            // Product rule, one factor at a time: (v·f)' = v'·f + v·f'.
            slope = slope * (x - points[m]) / denominator + value / denominator;
            value = value * (x - points[m]) / denominator;
        }
        m += 1;
    }
    (value, slope)
}

const fn tableau(points: &'static [f64], nodes: &'static [(f64, f64)]) -> Tableau {
    let mut basis = [[0.0; MAX_POINTS]; MAX_POINTS];
    let mut slope = [[0.0; MAX_POINTS]; MAX_POINTS];
    let mut i = 0;
    while i < nodes.len() {
        let mut j = 0;
        while j < points.len() {
            let (l, dl) = lagrange(points, j, nodes[i].0);
            basis[i][j] = l;
            slope[i][j] = dl;
            j += 1;
        }
        i += 1;
    }
    Tableau {
        points,
        nodes,
        basis,
        slope,
    }
}

static TABLEAUX: [Tableau; 8] = [
    tableau(LOBATTO_POINTS[0], GAUSS_NODES[0]),
    tableau(LOBATTO_POINTS[0], LOBATTO_NODES[0]),
    tableau(LOBATTO_POINTS[1], LOBATTO_NODES[1]),
    tableau(LOBATTO_POINTS[2], LOBATTO_NODES[2]),
    tableau(LOBATTO_POINTS[3], LOBATTO_NODES[3]),
    tableau(LOBATTO_POINTS[1], GAUSS_NODES[1]),
    tableau(LOBATTO_POINTS[2], GAUSS_NODES[2]),
    tableau(LOBATTO_POINTS[3], GAUSS_NODES[3]),
];

impl Scheme {
    /// Every provided scheme, the two-point ones first.
    pub const ALL: [Scheme; 8] = [
        Scheme::Midpoint,
        Scheme::Trapezoidal,
        Scheme::Lobatto3,
        Scheme::Lobatto4,
        Scheme::Lobatto5,
        Scheme::Gauss2,
        Scheme::Gauss3,
        Scheme::Gauss4,
    ];

    /// Lobatto IIIA–IIIB with `stages` Lobatto points (degree `stages − 1`, order
    /// `2·stages − 2`): `lobatto(2)` is [`Scheme::Trapezoidal`]; `None` outside `2 ..= 5`.
    pub const fn lobatto(stages: usize) -> Option<Scheme> {
        match stages {
            2 => Some(Scheme::Trapezoidal),
            3 => Some(Scheme::Lobatto3),
            4 => Some(Scheme::Lobatto4),
            5 => Some(Scheme::Lobatto5),
            _ => None,
        }
    }

    /// Galerkin with degree `points` and `points` Gauss nodes (order `2·points`):
    /// `gauss(1)` is [`Scheme::Midpoint`]; `None` outside `1 ..= 4`.
    pub const fn gauss(points: usize) -> Option<Scheme> {
        match points {
            1 => Some(Scheme::Midpoint),
            2 => Some(Scheme::Gauss2),
            3 => Some(Scheme::Gauss3),
            4 => Some(Scheme::Gauss4),
            _ => None,
        }
    }

    pub(crate) fn tableau(self) -> &'static Tableau {
        let index = match self {
            Scheme::Midpoint => 0,
            Scheme::Trapezoidal => 1,
            Scheme::Lobatto3 => 2,
            Scheme::Lobatto4 => 3,
            Scheme::Lobatto5 => 4,
            Scheme::Gauss2 => 5,
            Scheme::Gauss3 => 6,
            Scheme::Gauss4 => 7,
        };
        &TABLEAUX[index]
    }

    /// Quadrature nodes `(c_i, w_i)` of the scheme on the step `[0, 1]`.
    pub fn nodes(self) -> &'static [(f64, f64)] {
        self.tableau().nodes
    }

    /// The control points `0 = d_0 < … < d_s = 1` of the step polynomial (Lobatto points).
    pub fn control_points(self) -> &'static [f64] {
        self.tableau().points
    }

    /// The polynomial degree `s` of `y` on a step.
    pub fn degree(self) -> usize {
        self.control_points().len() - 1
    }

    /// The number `s − 1` of interior control points, eliminated inside each step.
    pub fn interior_points(self) -> usize {
        self.degree() - 1
    }

    /// Order of accuracy of the discrete trajectory and cost: `2s` for `gauss(s)`, `2n − 2` for
    /// `lobatto(n)`. Measured (tests/schemes.rs, least-squares fits over four grids) on the
    /// coupled pendulums, whose drift depends on the velocity, within 0.15 of these for J and
    /// `q_N` for every member. On the polar transfer the order-8 members approach 8 from above
    /// on coarse grids and meet the problem's round-off floor (J ≈ 1e-14, final angle ≈ 1e-13)
    /// past N ≈ 28: fits of 7.6 … 8.3 on N = 16 … 28.
    pub fn order(self) -> u32 {
        match self {
            Scheme::Midpoint | Scheme::Trapezoidal => 2,
            Scheme::Lobatto3 | Scheme::Gauss2 => 4,
            Scheme::Lobatto4 | Scheme::Gauss3 => 6,
            Scheme::Lobatto5 | Scheme::Gauss4 => 8,
        }
    }

    /// A short lowercase name (`"midpoint"`, `"trapezoidal"`, `"lobatto3"`, `"gauss2"`, …),
    /// accepted back by [`str::parse`].
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Midpoint => "midpoint",
            Scheme::Trapezoidal => "trapezoidal",
            Scheme::Lobatto3 => "lobatto3",
            Scheme::Lobatto4 => "lobatto4",
            Scheme::Lobatto5 => "lobatto5",
            Scheme::Gauss2 => "gauss2",
            Scheme::Gauss3 => "gauss3",
            Scheme::Gauss4 => "gauss4",
        }
    }

    /// `(ℓ_j(τ), ℓ'_j(τ))` of the step polynomial's basis at `τ ∈ [0, 1]` (dense output).
    #[cfg(feature = "alloc")]
    pub(crate) fn basis_at(self, tau: f64) -> ([f64; MAX_POINTS], [f64; MAX_POINTS]) {
        let points = self.control_points();
        let (mut value, mut slope) = ([0.0; MAX_POINTS], [0.0; MAX_POINTS]);
        for j in 0..points.len() {
            (value[j], slope[j]) = lagrange(points, j, tau);
        }
        (value, slope)
    }
}

impl fmt::Display for Scheme {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A scheme name that [`Scheme`] does not know.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown scheme (expected midpoint, trapezoidal, lobatto2..5 or gauss1..4)")]
pub struct UnknownScheme;

impl FromStr for Scheme {
    type Err = UnknownScheme;

    /// Parses [`Scheme::name`], and `lobatto2` / `gauss1` as the two-point members.
    fn from_str(name: &str) -> Result<Self, UnknownScheme> {
        let family = |prefix: &str, make: fn(usize) -> Option<Scheme>| {
            let n = name.strip_prefix(prefix)?.parse().ok()?;
            make(n)
        };
        match name {
            "midpoint" => Some(Scheme::Midpoint),
            "trapezoidal" => Some(Scheme::Trapezoidal),
            _ => family("lobatto", Scheme::lobatto).or_else(|| family("gauss", Scheme::gauss)),
        }
        .ok_or(UnknownScheme)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each quadrature integrates the monomials its order promises: Lobatto with n points to
    /// degree 2n − 3, Gauss with s points to degree 2s − 1.
    #[test]
    fn quadratures_are_exact_to_their_degree() {
        for scheme in Scheme::ALL {
            let n = scheme.nodes().len();
            let exact_to = match scheme {
                Scheme::Trapezoidal | Scheme::Lobatto3 | Scheme::Lobatto4 | Scheme::Lobatto5 => {
                    2 * n - 3
                }
                _ => 2 * n - 1,
            };
            for p in 0..=exact_to {
                let sum: f64 = scheme
                    .nodes()
                    .iter()
                    .map(|(c, w)| w * c.powi(p as i32))
                    .sum();
                let err = (sum - 1.0 / (p as f64 + 1.0)).abs();
                assert!(err < 1e-15, "{scheme} degree {p}: {err:e}");
            }
        }
    }

    /// The Lagrange basis is a partition of unity with slopes summing to zero, and interpolates
    /// polynomials of its degree exactly (value and slope).
    #[test]
    fn basis_interpolates_its_degree() {
        for scheme in Scheme::ALL {
            let t = scheme.tableau();
            let s = scheme.degree();
            for (i, &(c, _)) in t.nodes.iter().enumerate() {
                let poly = |x: f64| (0..=s).map(|p| x.powi(p as i32)).sum::<f64>();
                let dpoly = |x: f64| {
                    (1..=s)
                        .map(|p| p as f64 * x.powi(p as i32 - 1))
                        .sum::<f64>()
                };
                let value: f64 = (0..=s).map(|j| t.basis[i][j] * poly(t.points[j])).sum();
                let slope: f64 = (0..=s).map(|j| t.slope[i][j] * poly(t.points[j])).sum();
                assert!((value - poly(c)).abs() < 1e-13, "{scheme}");
                assert!((slope - dpoly(c)).abs() < 1e-12, "{scheme}");
            }
        }
    }

    #[test]
    fn names_round_trip() {
        for scheme in Scheme::ALL {
            assert_eq!(scheme.name().parse::<Scheme>(), Ok(scheme));
        }
        assert_eq!("lobatto2".parse::<Scheme>(), Ok(Scheme::Trapezoidal));
        assert_eq!("gauss1".parse::<Scheme>(), Ok(Scheme::Midpoint));
        assert_eq!("gauss5".parse::<Scheme>(), Err(UnknownScheme));
        assert_eq!(Scheme::lobatto(6), None);
        assert_eq!(Scheme::gauss(0), None);
        assert_eq!(Scheme::Gauss3.interior_points(), 2);
    }
}
