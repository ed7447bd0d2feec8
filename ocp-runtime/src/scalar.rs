//! The scalar type model functions are written in.
//!
//! A model function is written once, generic over `S: Scalar`, and is evaluated on `f64` for
//! values and on dual numbers for derivatives: this crate's own ([`crate::dual`]), whose
//! derivative parts are plain arrays. With the `std` feature (default) `Scalar` is num-dual's
//! [`DualNum`](num_dual::DualNum) over `f64` (which the crate's duals implement, and which
//! num-dual's own types satisfy too); without it, the same operations are provided by
//! [`Elementary`], so that a model that compiles in one configuration compiles in the other.
//! Either way a model can use `+ - * /`, `%`, unary `-`, `S * f64`, `==`, `<`, `S::from(f64)`,
//! `S::zero()`, `S::one()`, `.sum()` and `.product()` of scalars, and the methods of
//! [`Elementary`]: `recip powi powf powd sqrt cbrt exp exp2 exp_m1 ln log log2 log10 ln_1p sin
//! cos tan sin_cos asin acos atan atan2 sinh cosh tanh asinh acosh atanh sph_j0 sph_j1 sph_j2
//! mul_add abs signum abs_sub is_positive is_negative is_zero is_one inv re`.
//! [`IntoScalar`] is the conversion that the `#[ocp_system]` macro uses to let users write
//! `2.0 * x` or `self.mu / r` (an `f64` on the left of an operator).

#[cfg(not(feature = "std"))]
use core::fmt::{Debug, Display};
#[cfg(not(feature = "std"))]
use core::iter::{Product, Sum};
#[cfg(not(feature = "std"))]
use core::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};

/// The elementary functions of a scalar: the no-`std` counterpart of the methods that
/// num-dual's `DualNum` has (with its supertraits `Signed`, `Zero`, `One` and `Inv`), with the
/// same names, signatures and meanings.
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
    /// `2ˣ`.
    fn exp2(&self) -> Self;
    /// `eˣ − 1`.
    fn exp_m1(&self) -> Self;
    /// `log_base x`.
    fn log(&self, base: f64) -> Self;
    /// `log₂ x`.
    fn log2(&self) -> Self;
    /// `log₁₀ x`.
    fn log10(&self) -> Self;
    /// `ln(1 + x)`.
    fn ln_1p(&self) -> Self;
    /// `(sin x, cos x)`.
    fn sin_cos(&self) -> (Self, Self);
    /// `asinh x`.
    fn asinh(&self) -> Self;
    /// `acosh x`.
    fn acosh(&self) -> Self;
    /// `atanh x`.
    fn atanh(&self) -> Self;
    /// Spherical Bessel function `j₀(x) = sin x / x`.
    fn sph_j0(&self) -> Self;
    /// Spherical Bessel function `j₁(x) = (sin x − x cos x) / x²`.
    fn sph_j1(&self) -> Self;
    /// Spherical Bessel function `j₂(x) = ((3 − x²) sin x − 3x cos x) / x³`.
    fn sph_j2(&self) -> Self;
    /// `x a + b`.
    fn mul_add(&self, a: Self, b: Self) -> Self;
    /// `1` for a positive real part (`+0.0` included), `0` for `-0.0`, `−1` for a negative
    /// one (as num-dual's `Signed::signum`).
    fn signum(&self) -> Self;
    /// `x − y` when the real part of x is the larger one, else `0`.
    fn abs_sub(&self, other: &Self) -> Self;
    /// Whether the real part is positive (`+0.0` included).
    fn is_positive(&self) -> bool;
    /// Whether the real part is negative (`-0.0` included).
    fn is_negative(&self) -> bool;
    /// Whether the real part is `0`.
    fn is_zero(&self) -> bool;
    /// Whether the real part is `1`.
    fn is_one(&self) -> bool;
    /// Sets `x = 0`.
    fn set_zero(&mut self) {
        *self = Self::zero();
    }
    /// Sets `x = 1`.
    fn set_one(&mut self) {
        *self = Self::one();
    }
    /// `1/x`.
    fn inv(self) -> Self {
        self.recip()
    }
}

/// The scalar of a model function: `f64` or one of the dual numbers the generated code uses.
#[cfg(feature = "std")]
pub trait Scalar:
    num_dual::DualNum<Primitive = f64> + Copy + IntoScalar<Self> + Operand<Self>
{
}

/// The scalar of a model function: `f64` or one of the dual numbers the generated code uses.
#[cfg(not(feature = "std"))]
pub trait Scalar:
    Elementary
    + Copy
    + Debug
    + Display
    + PartialEq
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
    + Rem<Output = Self>
    + Rem<f64, Output = Self>
    + RemAssign
    + RemAssign<f64>
    + Sum
    + Product
    + IntoScalar<Self>
    + Operand<Self>
    + 'static
{
}

/// Conversion of an operand into the scalar `S` of the surrounding model function.
///
/// Implemented for `S` itself (identity) and for the plain numbers `f64`, `f32`, `i32`,
/// `u32`, `i64`, `u64`, `usize`, `isize`, which become constants. The `#[ocp_system]` macro
/// wraps in [`lift`] both operands of an arithmetic operator in a model body when it cannot
/// tell that one of them is a scalar (otherwise it uses [`Operand`]), so that mixed
/// expressions such as `2.0 * r * phid` or `-self.mu / (r * r)` compile without `S::from`.
pub trait IntoScalar<S> {
    /// The operand as a scalar `S`.
    fn into_scalar(self) -> S;
}

/// `a` as the scalar `S` (identity for `S`, a constant for plain numbers).
#[inline(always)]
pub fn lift<S, A: IntoScalar<S>>(a: A) -> S {
    a.into_scalar()
}

/// The operand beside a scalar `s` in a model body's arithmetic, when the macro cannot tell
/// from the syntax that it is a scalar too: a plain number, which stays a constant (`s * c`
/// scales the derivative parts instead of multiplying by a dual number whose derivatives are
/// zero), or `S` itself. Each method gives the same value as the operation on
/// [`lift`]ed operands (products and sums commute exactly, `c − s = (−s) + c` exactly).
pub trait Operand<S> {
    /// `self · s`.
    fn times(self, s: S) -> S;
    /// `self + s`.
    fn plus(self, s: S) -> S;
    /// `self − s`.
    fn minus(self, s: S) -> S;
    /// `self / s`.
    fn over(self, s: S) -> S;
    /// `s − self`.
    fn subtracted_from(self, s: S) -> S;
    /// `s / self`.
    fn divides(self, s: S) -> S;
}

macro_rules! plain_number {
    ($($t:ty),*) => {$(
        impl<S: Scalar> IntoScalar<S> for $t {
            #[inline(always)]
            fn into_scalar(self) -> S {
                S::from(self as f64)
            }
        }
        impl<S: Scalar> Operand<S> for $t {
            #[inline(always)]
            fn times(self, s: S) -> S {
                s * (self as f64)
            }
            #[inline(always)]
            fn plus(self, s: S) -> S {
                s + (self as f64)
            }
            #[inline(always)]
            fn minus(self, s: S) -> S {
                // `c + (−s)`, which is `c − s` to the bit (the sign of a zero result too).
                -s + (self as f64)
            }
            #[inline(always)]
            fn over(self, s: S) -> S {
                S::from(self as f64) / s
            }
            #[inline(always)]
            fn subtracted_from(self, s: S) -> S {
                s - (self as f64)
            }
            #[inline(always)]
            fn divides(self, s: S) -> S {
                s / (self as f64)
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
        impl$(<const $generic: usize>)? Operand<$t> for $t {
            #[inline(always)]
            fn times(self, s: $t) -> $t {
                self * s
            }
            #[inline(always)]
            fn plus(self, s: $t) -> $t {
                self + s
            }
            #[inline(always)]
            fn minus(self, s: $t) -> $t {
                self - s
            }
            #[inline(always)]
            fn over(self, s: $t) -> $t {
                self / s
            }
            #[inline(always)]
            fn subtracted_from(self, s: $t) -> $t {
                s - self
            }
            #[inline(always)]
            fn divides(self, s: $t) -> $t {
                s / self
            }
        }
    )*};
}

#[cfg(feature = "std")]
mod backend {
    use super::{IntoScalar, Operand, Scalar};
    use num_dual::{Dual2_64, Dual64, HyperDual64};
    // num-dual's own types stay scalars: a model can be evaluated on them directly.
    dual_scalar!(Dual64, Dual2_64, HyperDual64, #[N] num_dual::DualSVec64<N>,
        #[N] num_dual::Dual2SVec64<N>);
}

/// First-order duals in `N` variables: what the generated code evaluates first derivatives on.
pub type DualSVec64<const N: usize> = crate::dual::Dual<N>;
/// Second-order duals in `N` variables: what the generated code evaluates second derivatives on.
pub type Dual2SVec64<const N: usize> = crate::dual::Dual2<N>;
dual_scalar!(#[N] DualSVec64<N>, #[N] Dual2SVec64<N>);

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
    fn exp2(&self) -> Self {
        libm::exp2(*self)
    }
    fn exp_m1(&self) -> Self {
        libm::expm1(*self)
    }
    fn log(&self, base: f64) -> Self {
        libm::log(*self) / libm::log(base)
    }
    fn log2(&self) -> Self {
        libm::log2(*self)
    }
    fn log10(&self) -> Self {
        libm::log10(*self)
    }
    fn ln_1p(&self) -> Self {
        libm::log1p(*self)
    }
    fn sin_cos(&self) -> (Self, Self) {
        libm::sincos(*self)
    }
    fn asinh(&self) -> Self {
        libm::asinh(*self)
    }
    fn acosh(&self) -> Self {
        libm::acosh(*self)
    }
    fn atanh(&self) -> Self {
        libm::atanh(*self)
    }
    // The spherical Bessel functions as num-dual evaluates them on f64.
    fn sph_j0(&self) -> Self {
        let x = *self;
        if libm::fabs(x) < f64::EPSILON {
            1.0 - x * x / 6.0
        } else {
            libm::sin(x) / x
        }
    }
    fn sph_j1(&self) -> Self {
        let x = *self;
        if libm::fabs(x) < f64::EPSILON {
            x / 3.0
        } else {
            let (s, c) = libm::sincos(x);
            let rec = 1.0 / x;
            (s * rec - c) * rec
        }
    }
    fn sph_j2(&self) -> Self {
        let x = *self;
        if libm::fabs(x) < f64::EPSILON {
            x * x / 15.0
        } else {
            let (s, c) = libm::sincos(x);
            let x2 = x * x;
            ((3.0 - x2) * s - 3.0 * x * c) / (x * x2)
        }
    }
    fn mul_add(&self, a: Self, b: Self) -> Self {
        libm::fma(*self, a, b)
    }
    fn signum(&self) -> Self {
        if self.is_nan() {
            f64::NAN
        } else {
            libm::copysign(1.0, *self)
        }
    }
    fn abs_sub(&self, other: &Self) -> Self {
        if *self <= *other { 0.0 } else { *self - *other }
    }
    fn is_positive(&self) -> bool {
        self.is_sign_positive()
    }
    fn is_negative(&self) -> bool {
        self.is_sign_negative()
    }
    fn is_zero(&self) -> bool {
        *self == 0.0
    }
    fn is_one(&self) -> bool {
        *self == 1.0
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

    // `abs`, `signum`, `abs_sub` and `inv` come from supertraits of `DualNum`, reachable
    // through the bound.
    fn abs<T: DualNum>(x: T) -> T {
        x.abs()
    }
    fn signum<T: DualNum>(x: T) -> T {
        x.signum()
    }
    fn abs_sub<T: DualNum>(x: T, y: T) -> T {
        x.abs_sub(&y)
    }
    fn inv<T: DualNum>(x: T) -> T {
        x.inv()
    }

    /// The elementary functions of `own_duals_agree_with_num_dual` on the crate's duals.
    fn elementary_on_ours(
        xo: crate::dual::Dual2<2>,
        yo: crate::dual::Dual2<2>,
    ) -> [crate::dual::Dual2<2>; 38] {
        [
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
            Elementary::exp2(&xo),
            Elementary::exp_m1(&(xo * yo)),
            Elementary::log(&(xo + yo), 3.0),
            Elementary::log2(&(xo + yo)),
            Elementary::log10(&(xo + yo)),
            Elementary::ln_1p(&(xo * yo)),
            Elementary::sin_cos(&(xo * yo)).0,
            Elementary::sin_cos(&(xo * yo)).1,
            Elementary::asinh(&(xo - yo)),
            Elementary::acosh(&(xo + yo + 1.0)),
            Elementary::atanh(&(xo * yo)),
            Elementary::sph_j0(&(xo + yo)),
            Elementary::sph_j1(&(xo + yo)),
            Elementary::sph_j2(&(xo + yo)),
            Elementary::mul_add(&xo, yo, xo),
            Elementary::signum(&(-xo * yo)),
            Elementary::abs_sub(&xo, &yo),
            Elementary::inv(xo * yo),
            Elementary::powd(&xo, yo),
        ]
    }

    /// The same on num-dual's.
    fn elementary_on_num_dual(xn: NumDual2<2>, yn: NumDual2<2>) -> [NumDual2<2>; 38] {
        [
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
            xn.exp2(),
            (xn * yn).exp_m1(),
            (xn + yn).log(3.0),
            (xn + yn).log2(),
            (xn + yn).log10(),
            (xn * yn).ln_1p(),
            (xn * yn).sin_cos().0,
            (xn * yn).sin_cos().1,
            (xn - yn).asinh(),
            (xn + yn + 1.0).acosh(),
            (xn * yn).atanh(),
            (xn + yn).sph_j0(),
            (xn + yn).sph_j1(),
            (xn + yn).sph_j2(),
            xn.mul_add(yn, xn),
            signum(-xn * yn),
            abs_sub(xn, yn),
            inv(xn * yn),
            xn.powd(yn),
        ]
    }

    /// The crate's dual numbers agree with num-dual on every elementary function.
    #[test]
    fn own_duals_agree_with_num_dual() {
        use crate::dual::Dual2;
        type Ours = Dual2<2>;
        let (a, b) = (0.7, 0.3);
        let xo = Ours::from_re(a).derivative(0);
        let yo = Ours::from_re(b).derivative(1);
        let xn = NumDual2::<2>::from_re(a).derivative(0);
        let yn = NumDual2::<2>::from_re(b).derivative(1);
        let ours = elementary_on_ours(xo, yo);
        let theirs = elementary_on_num_dual(xn, yn);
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
