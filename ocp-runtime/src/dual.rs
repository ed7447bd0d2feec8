//! The dual numbers the generated code evaluates model functions on: first order in `N`
//! variables ([`Dual`]) and second order ([`Dual2`]), with the elementary functions through
//! `libm`. Same semantics as num-dual's `DualSVec64<N>` and `Dual2SVec64<N>`, and the same
//! methods (see [`crate::scalar::Elementary`]); with `std` they implement num-dual's
//! `DualNum` (see `interop.rs`).

#[cfg(feature = "std")]
mod interop;

/// The `f64` functions the value parts are computed with: std's with `std`, so that the value
/// part of a dual is the `f64` evaluation of the same model function to the bit (both go
/// through the platform's maths library); `libm`'s without.
mod float {
    macro_rules! unary {
        ($($name:ident => $method:ident),* $(,)?) => {$(
            #[cfg(feature = "std")]
            #[inline]
            pub fn $name(x: f64) -> f64 {
                x.$method()
            }
            #[cfg(not(feature = "std"))]
            pub use libm::$name;
        )*};
    }
    unary!(
        sqrt => sqrt, cbrt => cbrt, exp => exp, exp2 => exp2, expm1 => exp_m1, log => ln,
        log2 => log2, log10 => log10, log1p => ln_1p, sin => sin, cos => cos, tan => tan,
        asin => asin, acos => acos, atan => atan, sinh => sinh, cosh => cosh, tanh => tanh,
        asinh => asinh, acosh => acosh, atanh => atanh, fabs => abs,
    );
    /// `x^y`.
    #[inline]
    pub fn pow(x: f64, y: f64) -> f64 {
        #[cfg(feature = "std")]
        return x.powf(y);
        #[cfg(not(feature = "std"))]
        return libm::pow(x, y);
    }
    /// `x^n`, as `f64::powi` computes it with `std`.
    #[inline]
    pub fn powi(x: f64, n: i32) -> f64 {
        #[cfg(feature = "std")]
        return x.powi(n);
        #[cfg(not(feature = "std"))]
        return libm::pow(x, n as f64);
    }
    /// `atan2(y, x)`.
    #[inline]
    pub fn atan2(y: f64, x: f64) -> f64 {
        #[cfg(feature = "std")]
        return y.atan2(x);
        #[cfg(not(feature = "std"))]
        return libm::atan2(y, x);
    }
    /// `x` rounded to the nearest integer, halves away from zero.
    #[inline]
    pub fn round(x: f64) -> f64 {
        #[cfg(feature = "std")]
        return x.round();
        #[cfg(not(feature = "std"))]
        return libm::round(x);
    }
    /// `(sin x, cos x)`.
    #[inline]
    pub fn sincos(x: f64) -> (f64, f64) {
        #[cfg(feature = "std")]
        return x.sin_cos();
        #[cfg(not(feature = "std"))]
        return libm::sincos(x);
    }
}

use core::cmp::Ordering;
use core::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};

/// `re + Σ eps_i ε_i`: value and gradient.
#[derive(Clone, Copy, Debug)]
pub struct Dual<const N: usize> {
    /// Value.
    pub re: f64,
    /// Gradient.
    pub eps: [f64; N],
}

/// Value, gradient and Hessian.
#[derive(Clone, Copy, Debug)]
pub struct Dual2<const N: usize> {
    /// Value.
    pub re: f64,
    /// Gradient.
    pub v1: [f64; N],
    /// Hessian.
    pub v2: [[f64; N]; N],
}

impl<const N: usize> Dual<N> {
    /// A constant.
    pub fn from_re(re: f64) -> Self {
        Self { re, eps: [0.0; N] }
    }
    /// Variable `i`: `re + ε_i`.
    pub fn derivative(mut self, i: usize) -> Self {
        self.eps = [0.0; N];
        self.eps[i] = 1.0;
        self
    }
    /// `f(x)` from `f(re)`, `f'(re)`, `f''(re)` (the last unused at first order).
    #[inline]
    fn chain(self, f0: f64, f1: f64, _f2: f64) -> Self {
        Self {
            re: f0,
            eps: self.eps.map(|e| e * f1),
        }
    }
    #[inline]
    fn product(self, o: Self) -> Self {
        let mut eps = [0.0; N];
        for i in 0..N {
            eps[i] = self.eps[i] * o.re + o.eps[i] * self.re;
        }
        Self {
            re: self.re * o.re,
            eps,
        }
    }
    /// `q = a / b` from `a = q b`: `q' = (a' − q b') / b`.
    #[inline]
    fn quotient(self, o: Self) -> Self {
        let (q, r) = (self.re / o.re, 1.0 / o.re);
        let mut eps = [0.0; N];
        for i in 0..N {
            eps[i] = (self.eps[i] - q * o.eps[i]) * r;
        }
        Self { re: q, eps }
    }
    #[inline]
    fn sum(self, o: Self, sign: f64) -> Self {
        let mut eps = self.eps;
        for i in 0..N {
            eps[i] += sign * o.eps[i];
        }
        Self {
            re: self.re + sign * o.re,
            eps,
        }
    }
    #[inline]
    fn scaled(self, k: f64) -> Self {
        Self {
            re: self.re * k,
            eps: self.eps.map(|e| e * k),
        }
    }
}

impl<const N: usize> Dual<N> {
    fn derivatives(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, " + {:?}ε", self.eps)
    }
}

impl<const N: usize> Dual2<N> {
    fn derivatives(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, " + {:?}ε1 + {:?}ε1²", self.v1, self.v2)
    }
}

impl<const N: usize> Dual2<N> {
    /// A constant.
    pub fn from_re(re: f64) -> Self {
        Self {
            re,
            v1: [0.0; N],
            v2: [[0.0; N]; N],
        }
    }
    /// Variable `i`.
    pub fn derivative(mut self, i: usize) -> Self {
        self.v1 = [0.0; N];
        self.v1[i] = 1.0;
        self
    }
    /// `f(x)`: `f1 g` and `f1 H + f2 g gᵀ`.
    #[inline]
    fn chain(self, f0: f64, f1: f64, f2: f64) -> Self {
        let mut v2 = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                v2[i][j] = f1 * self.v2[i][j] + f2 * self.v1[i] * self.v1[j];
            }
        }
        Self {
            re: f0,
            v1: self.v1.map(|g| g * f1),
            v2,
        }
    }
    #[inline]
    fn product(self, o: Self) -> Self {
        let mut v1 = [0.0; N];
        let mut v2 = [[0.0; N]; N];
        for i in 0..N {
            v1[i] = self.v1[i] * o.re + o.v1[i] * self.re;
            for j in 0..N {
                v2[i][j] = self.v2[i][j] * o.re
                    + o.v2[i][j] * self.re
                    + self.v1[i] * o.v1[j]
                    + o.v1[i] * self.v1[j];
            }
        }
        Self {
            re: self.re * o.re,
            v1,
            v2,
        }
    }
    /// `q = a / b` from `a = q b`: `q' = (a' − q b') / b`,
    /// `q'' = (a'' − q b'' − q' b'ᵀ − b' q'ᵀ) / b`.
    #[inline]
    fn quotient(self, o: Self) -> Self {
        let (q, r) = (self.re / o.re, 1.0 / o.re);
        let mut v1 = [0.0; N];
        for i in 0..N {
            v1[i] = (self.v1[i] - q * o.v1[i]) * r;
        }
        let mut v2 = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                v2[i][j] = (self.v2[i][j] - q * o.v2[i][j] - v1[i] * o.v1[j] - o.v1[i] * v1[j]) * r;
            }
        }
        Self { re: q, v1, v2 }
    }
    #[inline]
    fn sum(self, o: Self, sign: f64) -> Self {
        let mut out = self;
        out.re += sign * o.re;
        for i in 0..N {
            out.v1[i] += sign * o.v1[i];
            for j in 0..N {
                out.v2[i][j] += sign * o.v2[i][j];
            }
        }
        out
    }
    #[inline]
    fn scaled(self, k: f64) -> Self {
        Self {
            re: self.re * k,
            v1: self.v1.map(|g| g * k),
            v2: self.v2.map(|r| r.map(|h| h * k)),
        }
    }
}

macro_rules! dual_impls {
    ($t:ident) => {
        impl<const N: usize> From<f64> for $t<N> {
            fn from(re: f64) -> Self {
                Self::from_re(re)
            }
        }
        impl<const N: usize> Add for $t<N> {
            type Output = Self;
            #[inline]
            fn add(self, o: Self) -> Self {
                self.sum(o, 1.0)
            }
        }
        impl<const N: usize> Sub for $t<N> {
            type Output = Self;
            #[inline]
            fn sub(self, o: Self) -> Self {
                self.sum(o, -1.0)
            }
        }
        impl<const N: usize> Mul for $t<N> {
            type Output = Self;
            #[inline]
            fn mul(self, o: Self) -> Self {
                self.product(o)
            }
        }
        impl<const N: usize> Div for $t<N> {
            type Output = Self;
            #[inline]
            fn div(self, o: Self) -> Self {
                self.quotient(o)
            }
        }
        impl<const N: usize> Neg for $t<N> {
            type Output = Self;
            #[inline]
            fn neg(self) -> Self {
                self.scaled(-1.0)
            }
        }
        impl<const N: usize> Add<f64> for $t<N> {
            type Output = Self;
            #[inline]
            fn add(mut self, o: f64) -> Self {
                self.re += o;
                self
            }
        }
        impl<const N: usize> Sub<f64> for $t<N> {
            type Output = Self;
            #[inline]
            fn sub(mut self, o: f64) -> Self {
                self.re -= o;
                self
            }
        }
        impl<const N: usize> Mul<f64> for $t<N> {
            type Output = Self;
            #[inline]
            fn mul(self, o: f64) -> Self {
                self.scaled(o)
            }
        }
        impl<const N: usize> Div<f64> for $t<N> {
            type Output = Self;
            /// The value a true division (as the quotient of two duals has it), the derivative
            /// parts scaled by `1/o`.
            #[inline]
            fn div(self, o: f64) -> Self {
                let mut out = self.scaled(1.0 / o);
                out.re = self.re / o;
                out
            }
        }
        impl<const N: usize> AddAssign for $t<N> {
            fn add_assign(&mut self, o: Self) {
                *self = *self + o;
            }
        }
        impl<const N: usize> SubAssign for $t<N> {
            fn sub_assign(&mut self, o: Self) {
                *self = *self - o;
            }
        }
        impl<const N: usize> MulAssign for $t<N> {
            fn mul_assign(&mut self, o: Self) {
                *self = *self * o;
            }
        }
        impl<const N: usize> DivAssign for $t<N> {
            fn div_assign(&mut self, o: Self) {
                *self = *self / o;
            }
        }
        impl<const N: usize> AddAssign<f64> for $t<N> {
            fn add_assign(&mut self, o: f64) {
                self.re += o;
            }
        }
        impl<const N: usize> SubAssign<f64> for $t<N> {
            fn sub_assign(&mut self, o: f64) {
                self.re -= o;
            }
        }
        impl<const N: usize> MulAssign<f64> for $t<N> {
            fn mul_assign(&mut self, o: f64) {
                *self = *self * o;
            }
        }
        impl<const N: usize> DivAssign<f64> for $t<N> {
            fn div_assign(&mut self, o: f64) {
                *self = *self / o;
            }
        }
        /// `x mod y = x − t y` with the integer `t` that `%` used held constant (the
        /// derivative of the remainder wherever it is continuous).
        impl<const N: usize> Rem for $t<N> {
            type Output = Self;
            fn rem(self, o: Self) -> Self {
                let r = self.re % o.re;
                let t = float::round((self.re - r) / o.re);
                let mut out = self - o * t;
                out.re = r;
                out
            }
        }
        impl<const N: usize> Rem<f64> for $t<N> {
            type Output = Self;
            fn rem(self, o: f64) -> Self {
                self % Self::from_re(o)
            }
        }
        impl<const N: usize> RemAssign for $t<N> {
            fn rem_assign(&mut self, o: Self) {
                *self = *self % o;
            }
        }
        impl<const N: usize> RemAssign<f64> for $t<N> {
            fn rem_assign(&mut self, o: f64) {
                *self = *self % o;
            }
        }
        /// Compares the values only (as num-dual does), so that a model function takes the
        /// same branches on dual numbers as on `f64`.
        impl<const N: usize> PartialEq for $t<N> {
            fn eq(&self, o: &Self) -> bool {
                self.re == o.re
            }
        }
        impl<const N: usize> PartialOrd for $t<N> {
            fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
                self.re.partial_cmp(&o.re)
            }
        }
        impl<const N: usize> PartialEq<f64> for $t<N> {
            fn eq(&self, o: &f64) -> bool {
                self.re == *o
            }
        }
        impl<const N: usize> PartialOrd<f64> for $t<N> {
            fn partial_cmp(&self, o: &f64) -> Option<Ordering> {
                self.re.partial_cmp(o)
            }
        }
        impl<const N: usize> $t<N> {
            #[inline]
            fn recip_dual(self) -> Self {
                let r = 1.0 / self.re;
                self.chain(r, -r * r, 2.0 * r * r * r)
            }
        }
        impl<const N: usize> crate::scalar::Elementary for $t<N> {
            fn zero() -> Self {
                Self::from_re(0.0)
            }
            fn one() -> Self {
                Self::from_re(1.0)
            }
            fn re(&self) -> f64 {
                self.re
            }
            fn recip(&self) -> Self {
                self.recip_dual()
            }
            fn powi(&self, n: i32) -> Self {
                let x = self.re;
                match n {
                    0 => Self::from_re(1.0),
                    1 => *self,
                    _ => {
                        let p2 = float::pow(x, (n - 2) as f64);
                        let nf = n as f64;
                        self.chain(float::powi(x, n), nf * p2 * x, nf * (nf - 1.0) * p2)
                    }
                }
            }
            fn powf(&self, n: f64) -> Self {
                let x = self.re;
                let p = float::pow(x, n - 2.0);
                self.chain(float::pow(x, n), n * p * x, n * (n - 1.0) * p)
            }
            fn powd(&self, n: Self) -> Self {
                (self.ln() * n).exp()
            }
            fn sqrt(&self) -> Self {
                let s = float::sqrt(self.re);
                self.chain(s, 0.5 / s, -0.25 / (s * self.re))
            }
            fn cbrt(&self) -> Self {
                let c = float::cbrt(self.re);
                let d = c / (3.0 * self.re);
                self.chain(c, d, -2.0 * d / (3.0 * self.re))
            }
            fn exp(&self) -> Self {
                let e = float::exp(self.re);
                self.chain(e, e, e)
            }
            fn ln(&self) -> Self {
                let r = 1.0 / self.re;
                self.chain(float::log(self.re), r, -r * r)
            }
            fn sin(&self) -> Self {
                let (s, c) = (float::sin(self.re), float::cos(self.re));
                self.chain(s, c, -s)
            }
            fn cos(&self) -> Self {
                let (s, c) = (float::sin(self.re), float::cos(self.re));
                self.chain(c, -s, -c)
            }
            fn tan(&self) -> Self {
                let t = float::tan(self.re);
                let sec2 = 1.0 + t * t;
                self.chain(t, sec2, 2.0 * t * sec2)
            }
            fn asin(&self) -> Self {
                let x = self.re;
                let d = 1.0 / float::sqrt(1.0 - x * x);
                self.chain(float::asin(x), d, x * d * d * d)
            }
            fn acos(&self) -> Self {
                let x = self.re;
                let d = 1.0 / float::sqrt(1.0 - x * x);
                self.chain(float::acos(x), -d, -x * d * d * d)
            }
            fn atan(&self) -> Self {
                let x = self.re;
                let d = 1.0 / (1.0 + x * x);
                self.chain(float::atan(x), d, -2.0 * x * d * d)
            }
            fn atan2(&self, x: Self) -> Self {
                // atan(y/x) carries the derivatives; the value is the quadrant-correct one.
                let mut z = (*self / x).atan();
                z.re = float::atan2(self.re, x.re);
                z
            }
            fn sinh(&self) -> Self {
                let (s, c) = (float::sinh(self.re), float::cosh(self.re));
                self.chain(s, c, s)
            }
            fn cosh(&self) -> Self {
                let (s, c) = (float::sinh(self.re), float::cosh(self.re));
                self.chain(c, s, c)
            }
            fn tanh(&self) -> Self {
                let t = float::tanh(self.re);
                let d = 1.0 - t * t;
                self.chain(t, d, -2.0 * t * d)
            }
            fn abs(&self) -> Self {
                if self.re < 0.0 { -*self } else { *self }
            }
            fn exp2(&self) -> Self {
                let e = float::exp2(self.re);
                let l = core::f64::consts::LN_2;
                self.chain(e, e * l, e * l * l)
            }
            fn exp_m1(&self) -> Self {
                let e = float::exp(self.re);
                self.chain(float::expm1(self.re), e, e)
            }
            fn log(&self, base: f64) -> Self {
                let r = 1.0 / self.re;
                let l = float::log(base);
                self.chain(float::log(self.re) / l, r / l, -r * r / l)
            }
            fn log2(&self) -> Self {
                let r = 1.0 / self.re;
                let l = core::f64::consts::LN_2;
                self.chain(float::log2(self.re), r / l, -r * r / l)
            }
            fn log10(&self) -> Self {
                let r = 1.0 / self.re;
                let l = core::f64::consts::LN_10;
                self.chain(float::log10(self.re), r / l, -r * r / l)
            }
            fn ln_1p(&self) -> Self {
                let r = 1.0 / (1.0 + self.re);
                self.chain(float::log1p(self.re), r, -r * r)
            }
            fn sin_cos(&self) -> (Self, Self) {
                let (s, c) = float::sincos(self.re);
                (self.chain(s, c, -s), self.chain(c, -s, -c))
            }
            fn asinh(&self) -> Self {
                let x = self.re;
                let r = 1.0 / (1.0 + x * x);
                let d = float::sqrt(r);
                self.chain(float::asinh(x), d, -x * d * r)
            }
            fn acosh(&self) -> Self {
                let x = self.re;
                let r = 1.0 / (x * x - 1.0);
                let d = float::sqrt(r);
                self.chain(float::acosh(x), d, -x * d * r)
            }
            fn atanh(&self) -> Self {
                let x = self.re;
                let r = 1.0 / (1.0 - x * x);
                self.chain(float::atanh(x), r, 2.0 * x * r * r)
            }
            // The spherical Bessel functions as num-dual composes them on dual numbers.
            fn sph_j0(&self) -> Self {
                let x = *self;
                if float::fabs(x.re) < f64::EPSILON {
                    Self::one() - x * x / 6.0
                } else {
                    x.sin() / x
                }
            }
            fn sph_j1(&self) -> Self {
                let x = *self;
                if float::fabs(x.re) < f64::EPSILON {
                    x / 3.0
                } else {
                    let (s, c) = x.sin_cos();
                    (s - x * c) / (x * x)
                }
            }
            fn sph_j2(&self) -> Self {
                let x = *self;
                if float::fabs(x.re) < f64::EPSILON {
                    x * x / 15.0
                } else {
                    let (s, c) = x.sin_cos();
                    let x2 = x * x;
                    ((s - x * c) * 3.0 - x2 * s) / (x2 * x)
                }
            }
            fn mul_add(&self, a: Self, b: Self) -> Self {
                *self * a + b
            }
            fn signum(&self) -> Self {
                if self.is_positive() {
                    Self::one()
                } else if self.is_zero() {
                    Self::zero()
                } else {
                    -Self::one()
                }
            }
            fn abs_sub(&self, other: &Self) -> Self {
                if self.re > other.re {
                    *self - *other
                } else {
                    Self::zero()
                }
            }
            fn is_positive(&self) -> bool {
                self.re.is_sign_positive()
            }
            fn is_negative(&self) -> bool {
                self.re.is_sign_negative()
            }
            fn is_zero(&self) -> bool {
                self.re == 0.0
            }
            fn is_one(&self) -> bool {
                self.re == 1.0
            }
        }
        impl<const N: usize> core::iter::Sum for $t<N> {
            fn sum<I: Iterator<Item = Self>>(iter: I) -> Self {
                iter.fold(Self::from_re(0.0), |a, b| a + b)
            }
        }
        impl<const N: usize> core::iter::Product for $t<N> {
            fn product<I: Iterator<Item = Self>>(iter: I) -> Self {
                iter.fold(Self::from_re(1.0), |a, b| a * b)
            }
        }
        impl<const N: usize> core::fmt::Display for $t<N> {
            /// The value, then the derivative parts.
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                write!(f, "{}", self.re)?;
                self.derivatives(f)
            }
        }
    };
}

dual_impls!(Dual);
dual_impls!(Dual2);
