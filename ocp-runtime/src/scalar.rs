//! The scalar type model functions are written in.
//!
//! A model function is written once, generic over `S: Scalar`, and is evaluated on `f64` for
//! values and on dual numbers for derivatives. With the `std` feature (default) `Scalar` is
//! num-dual's [`DualNum`](num_dual::DualNum) over `f64`; without it, the same operations are
//! provided by [`Elementary`] on this crate's own dual numbers ([`crate::dual`]). Either way
//! a model can use `+ - * /`, unary `-`, `S * f64`, `S::from(f64)`, `S::zero()`, `S::one()`,
//! and `sin cos tan asin acos atan atan2 sinh cosh tanh sqrt cbrt exp ln powi powf recip abs`.
//! [`IntoScalar`] is the conversion that the `#[ocp_system]` macro uses to let users write
//! `2.0 * x` or `self.mu / r` (an `f64` on the left of an operator).

#[cfg(not(feature = "std"))]
use core::fmt::Debug;
#[cfg(not(feature = "std"))]
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// The elementary functions of a scalar (the no-`std` counterpart of num-dual's `DualNum`
/// methods, with the same names and meanings).
pub trait Elementary: Sized {
    /// `0`.
    fn zero() -> Self;
    /// `1`.
    fn one() -> Self;
    /// The real (value) part.
    fn re(&self) -> f64;
    /// `1/x`.
    fn recip(&self) -> Self;
    /// `x^n`.
    fn powi(&self, n: i32) -> Self;
    /// `x^n`.
    fn powf(&self, n: f64) -> Self;
    /// `x^y` with a scalar exponent.
    fn powd(&self, n: Self) -> Self;
    /// `√x`.
    fn sqrt(&self) -> Self;
    /// `∛x`.
    fn cbrt(&self) -> Self;
    /// `eˣ`.
    fn exp(&self) -> Self;
    /// `ln x`.
    fn ln(&self) -> Self;
    /// `sin x`.
    fn sin(&self) -> Self;
    /// `cos x`.
    fn cos(&self) -> Self;
    /// `tan x`.
    fn tan(&self) -> Self;
    /// `asin x`.
    fn asin(&self) -> Self;
    /// `acos x`.
    fn acos(&self) -> Self;
    /// `atan x`.
    fn atan(&self) -> Self;
    /// `atan2(self, x)`.
    fn atan2(&self, x: Self) -> Self;
    /// `sinh x`.
    fn sinh(&self) -> Self;
    /// `cosh x`.
    fn cosh(&self) -> Self;
    /// `tanh x`.
    fn tanh(&self) -> Self;
    /// `|x|`.
    fn abs(&self) -> Self;
}

/// The scalar of a model function: `f64` or one of the dual numbers the generated code uses.
#[cfg(feature = "std")]
pub trait Scalar: num_dual::DualNum<Primitive = f64> + Copy + IntoScalar<Self> {}

/// The scalar of a model function: `f64` or one of the dual numbers the generated code uses.
#[cfg(not(feature = "std"))]
pub trait Scalar:
    Elementary
    + Copy
    + Debug
    + PartialOrd
    + PartialOrd<f64>
    + From<f64>
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + AddAssign<f64>
    + SubAssign<f64>
    + MulAssign<f64>
    + DivAssign<f64>
    + IntoScalar<Self>
    + 'static
{
}

/// Conversion of an operand into the scalar `S` of the surrounding model function.
///
/// Implemented for `S` itself (identity) and for the plain numbers `f64`, `f32`, `i32`,
/// `u32`, `i64`, `u64`, `usize`, `isize`, which become constants. The `#[ocp_system]` macro
/// wraps both operands of every arithmetic operator in a model body in [`lift`], so that
/// mixed expressions such as `2.0 * r * phid` or `-self.mu / (r * r)` compile without
/// `S::from`.
pub trait IntoScalar<S> {
    /// The operand as a scalar `S`.
    fn into_scalar(self) -> S;
}

/// `a` as the scalar `S` (identity for `S`, a constant for plain numbers).
#[inline(always)]
pub fn lift<S, A: IntoScalar<S>>(a: A) -> S {
    a.into_scalar()
}

macro_rules! plain_number {
    ($($t:ty),*) => {$(
        impl<S: Scalar> IntoScalar<S> for $t {
            #[inline(always)]
            fn into_scalar(self) -> S {
                S::from(self as f64)
            }
        }
    )*};
}
plain_number!(f64, f32, i32, u32, i64, u64, usize, isize);

impl Scalar for f64 {}

macro_rules! dual_scalar {
    ($($(#[$generic:ident])? $t:ty),*) => {$(
        impl$(<const $generic: usize>)? Scalar for $t {}
        impl$(<const $generic: usize>)? IntoScalar<$t> for $t {
            #[inline(always)]
            fn into_scalar(self) -> $t {
                self
            }
        }
    )*};
}

#[cfg(feature = "std")]
mod backend {
    use num_dual::{Dual2_64, Dual64, HyperDual64};
    dual_scalar!(Dual64, Dual2_64, HyperDual64, #[N] DualSVec64<N>, #[N] Dual2SVec64<N>);

    use super::{IntoScalar, Scalar};
    pub use num_dual::{Dual2SVec64, DualSVec64};
}

#[cfg(not(feature = "std"))]
mod backend {
    /// First-order duals in `N` variables (this crate's, as num-dual needs `std`).
    pub type DualSVec64<const N: usize> = crate::dual::Dual<N>;
    /// Second-order duals in `N` variables.
    pub type Dual2SVec64<const N: usize> = crate::dual::Dual2<N>;
    dual_scalar!(#[N] DualSVec64<N>, #[N] Dual2SVec64<N>);
    use super::{IntoScalar, Scalar};
}

pub use backend::{Dual2SVec64, DualSVec64};

#[cfg(not(feature = "std"))]
impl Elementary for f64 {
    fn zero() -> Self {
        0.0
    }
    fn one() -> Self {
        1.0
    }
    fn re(&self) -> f64 {
        *self
    }
    fn recip(&self) -> Self {
        1.0 / self
    }
    fn powi(&self, n: i32) -> Self {
        libm::pow(*self, n as f64)
    }
    fn powf(&self, n: f64) -> Self {
        libm::pow(*self, n)
    }
    fn powd(&self, n: Self) -> Self {
        libm::pow(*self, n)
    }
    fn sqrt(&self) -> Self {
        libm::sqrt(*self)
    }
    fn cbrt(&self) -> Self {
        libm::cbrt(*self)
    }
    fn exp(&self) -> Self {
        libm::exp(*self)
    }
    fn ln(&self) -> Self {
        libm::log(*self)
    }
    fn sin(&self) -> Self {
        libm::sin(*self)
    }
    fn cos(&self) -> Self {
        libm::cos(*self)
    }
    fn tan(&self) -> Self {
        libm::tan(*self)
    }
    fn asin(&self) -> Self {
        libm::asin(*self)
    }
    fn acos(&self) -> Self {
        libm::acos(*self)
    }
    fn atan(&self) -> Self {
        libm::atan(*self)
    }
    fn atan2(&self, x: Self) -> Self {
        libm::atan2(*self, x)
    }
    fn sinh(&self) -> Self {
        libm::sinh(*self)
    }
    fn cosh(&self) -> Self {
        libm::cosh(*self)
    }
    fn tanh(&self) -> Self {
        libm::tanh(*self)
    }
    fn abs(&self) -> Self {
        libm::fabs(*self)
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;
    use num_dual::{Dual2SVec64 as NumDual2, DualNum};

    fn mixed<S: Scalar>(x: S) -> S {
        lift::<S, _>(2.0) * lift::<S, _>(x) + lift::<S, _>(x) * 3.0 - S::one()
    }

    #[test]
    fn mixed_arithmetic_on_every_scalar() {
        assert_eq!(mixed(2.0), 9.0);
        let x = num_dual::Dual64::from_re(2.0).derivative();
        let y = mixed(x);
        assert_eq!((y.re, y.eps), (9.0, 5.0));
    }

    // `abs` comes from a supertrait of `DualNum`, reachable through the bound.
    fn abs<T: DualNum>(x: T) -> T {
        x.abs()
    }

    /// The no-std dual numbers agree with num-dual on every elementary function.
    #[test]
    fn own_duals_agree_with_num_dual() {
        use crate::dual::Dual2;
        type Ours = Dual2<2>;
        let (a, b) = (0.7, 0.3);
        let xo = Ours::from_re(a).derivative(0);
        let yo = Ours::from_re(b).derivative(1);
        let xn = NumDual2::<2>::from_re(a).derivative(0);
        let yn = NumDual2::<2>::from_re(b).derivative(1);
        let ours: [Ours; 19] = [
            xo * yo,
            xo / yo,
            xo + yo * 2.0,
            -xo - yo,
            Elementary::recip(&xo),
            Elementary::powi(&xo, 3),
            Elementary::powf(&xo, 2.5),
            Elementary::sqrt(&(xo * yo)),
            Elementary::cbrt(&xo),
            Elementary::exp(&(xo * yo)),
            Elementary::ln(&(xo + yo)),
            Elementary::sin(&(xo * yo)),
            Elementary::cos(&(xo * yo)),
            Elementary::tan(&xo),
            Elementary::asin(&yo),
            Elementary::acos(&yo),
            Elementary::atan2(&yo, xo),
            Elementary::tanh(&(xo * yo)),
            Elementary::abs(&(-xo * yo)),
        ];
        let theirs: [NumDual2<2>; 19] = [
            xn * yn,
            xn / yn,
            xn + yn * 2.0,
            -xn - yn,
            xn.recip(),
            xn.powi(3),
            xn.powf(2.5),
            (xn * yn).sqrt(),
            xn.cbrt(),
            (xn * yn).exp(),
            (xn + yn).ln(),
            (xn * yn).sin(),
            (xn * yn).cos(),
            xn.tan(),
            yn.asin(),
            yn.acos(),
            yn.atan2(xn),
            (xn * yn).tanh(),
            abs(-xn * yn),
        ];
        for (k, (o, t)) in ours.iter().zip(&theirs).enumerate() {
            let g = t.v1.0.unwrap_or_else(nalgebra::SMatrix::zeros);
            let h = t.v2.0.unwrap_or_else(nalgebra::SMatrix::zeros);
            assert!((o.re - t.re).abs() < 1e-14, "{k}: value");
            for i in 0..2 {
                assert!((o.v1[i] - g[i]).abs() < 1e-13, "{k}: gradient {i}");
                for j in 0..2 {
                    assert!(
                        (o.v2[i][j] - h[(i, j)]).abs() < 1e-12,
                        "{k}: hessian {i}{j}: {} vs {}",
                        o.v2[i][j],
                        h[(i, j)]
                    );
                }
            }
        }
    }
}
