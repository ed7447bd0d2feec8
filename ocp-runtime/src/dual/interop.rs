//! num-dual's [`DualNum`] for this crate's dual numbers, so that with `std` they are a
//! [`Scalar`](crate::scalar::Scalar) too and the generated code evaluates model functions on
//! them: plain arrays of derivatives, which the compiler keeps in registers and vectorises,
//! where num-dual's `Dual2SVec64` stores each derivative part as an `Option` and branches on
//! it in every operation. A model sees the same `DualNum` methods either way.

use super::{Dual, Dual2};
use crate::scalar::Elementary;
use core::ops::{Add, Div, Mul, Rem, Sub};
use num_dual::{DualNum, DualStruct, Mappable};
use num_traits::{FromPrimitive, Inv, Num, One, Signed, Zero};

macro_rules! interop {
    ($t:ident, $order:expr) => {
        impl<const N: usize> Zero for $t<N> {
            #[inline]
            fn zero() -> Self {
                Self::from_re(0.0)
            }
            #[inline]
            fn is_zero(&self) -> bool {
                self.re == 0.0
            }
        }
        impl<const N: usize> One for $t<N> {
            #[inline]
            fn one() -> Self {
                Self::from_re(1.0)
            }
        }
        impl<const N: usize> Num for $t<N> {
            type FromStrRadixErr = <f64 as Num>::FromStrRadixErr;
            fn from_str_radix(s: &str, radix: u32) -> Result<Self, Self::FromStrRadixErr> {
                f64::from_str_radix(s, radix).map(Self::from_re)
            }
        }
        impl<const N: usize> Signed for $t<N> {
            fn abs(&self) -> Self {
                Elementary::abs(self)
            }
            fn abs_sub(&self, other: &Self) -> Self {
                Elementary::abs_sub(self, other)
            }
            fn signum(&self) -> Self {
                Elementary::signum(self)
            }
            fn is_positive(&self) -> bool {
                Elementary::is_positive(self)
            }
            fn is_negative(&self) -> bool {
                Elementary::is_negative(self)
            }
        }
        impl<const N: usize> Inv for $t<N> {
            type Output = Self;
            #[inline]
            fn inv(self) -> Self {
                Elementary::recip(&self)
            }
        }
        impl<const N: usize> FromPrimitive for $t<N> {
            fn from_i64(n: i64) -> Option<Self> {
                Some(Self::from_re(n as f64))
            }
            fn from_u64(n: u64) -> Option<Self> {
                Some(Self::from_re(n as f64))
            }
            fn from_f64(n: f64) -> Option<Self> {
                Some(Self::from_re(n))
            }
        }
        by_reference!($t, Add, add);
        by_reference!($t, Sub, sub);
        by_reference!($t, Mul, mul);
        by_reference!($t, Div, div);
        by_reference!($t, Rem, rem);
        impl<const N: usize> DualStruct for $t<N> {
            type Real = f64;
            type Inner = f64;
            #[inline]
            fn re(&self) -> f64 {
                self.re
            }
            #[inline]
            fn from_inner(inner: &f64) -> Self {
                Self::from_re(*inner)
            }
        }
        impl<const N: usize> Mappable<Self> for $t<N> {
            type Output<O> = O;
            #[inline]
            fn map_dual<G: Fn(Self) -> O, O>(self, g: G) -> O {
                g(self)
            }
        }
        impl<const N: usize> DualNum for $t<N> {
            type Primitive = f64;
            const NDERIV: usize = $order;
            type InnerDual = f64;
            #[inline]
            fn from_re(re: f64) -> Self {
                Self::from_re(re)
            }
            #[inline]
            fn scale(self, factor: &f64) -> Self {
                self * *factor
            }
            #[inline]
            fn recip(&self) -> Self {
                Elementary::recip(self)
            }
            #[inline]
            fn powi(&self, n: i32) -> Self {
                Elementary::powi(self, n)
            }
            #[inline]
            fn powf(&self, n: f64) -> Self {
                Elementary::powf(self, n)
            }
            #[inline]
            fn powd(&self, n: Self) -> Self {
                Elementary::powd(self, n)
            }
            #[inline]
            fn mul_add(&self, a: Self, b: Self) -> Self {
                Elementary::mul_add(self, a, b)
            }
            forward!(sqrt cbrt exp exp2 exp_m1 ln log2 log10 ln_1p sin cos tan asin acos atan
                sinh cosh tanh asinh acosh atanh sph_j0 sph_j1 sph_j2);
            #[inline]
            fn log(&self, base: f64) -> Self {
                Elementary::log(self, base)
            }
            #[inline]
            fn sin_cos(&self) -> (Self, Self) {
                Elementary::sin_cos(self)
            }
            #[inline]
            fn atan2(&self, x: Self) -> Self {
                Elementary::atan2(self, x)
            }
        }
    };
}

/// `a ∘ &b` as `a ∘ b` (the duals are `Copy`).
macro_rules! by_reference {
    ($t:ident, $op:ident, $f:ident) => {
        impl<'r, const N: usize> $op<&'r $t<N>> for $t<N> {
            type Output = Self;
            #[inline]
            fn $f(self, o: &'r Self) -> Self {
                $op::$f(self, *o)
            }
        }
    };
}

/// The one-argument elementary functions, as [`Elementary`] computes them.
macro_rules! forward {
    ($($f:ident)*) => {$(
        #[inline]
        fn $f(&self) -> Self {
            Elementary::$f(self)
        }
    )*};
}

interop!(Dual, 1);
interop!(Dual2, 2);
