//! The scalar type model functions are written in.
//!
//! A model function is written once, generic over `S: Scalar`, and is evaluated on `f64` for
//! values and on num-dual's dual numbers for derivatives. `Scalar` is num-dual's [`DualNum`]
//! over `f64` (so `+ - * /`, unary `-`, `S * f64`, `S::from(f64)`, `S::zero()`, `S::one()`,
//! `sin cos tan sqrt exp ln powi powf recip abs atan2 …` are all available) plus the
//! [`IntoScalar`] conversion that the `#[ocp_system]` macro uses to let users write `2.0 * x`
//! or `self.mu / r` (an `f64` on the left of an operator, which num-dual's types do not accept).

use num_dual::{Dual2_64, Dual2SVec64, Dual64, DualNum, DualSVec64, HyperDual64};

/// The scalar of a model function: `f64` or one of the dual numbers the generated code uses.
pub trait Scalar: DualNum<Primitive = f64> + Copy + IntoScalar<Self> {}

/// Conversion of an operand into the scalar `S` of the surrounding model function.
///
/// Implemented for `S` itself (identity) and for the plain numbers `f64`, `f32`, `i32`,
/// `u32`, `usize`, which become constants. The `#[ocp_system]` macro wraps both operands of
/// every arithmetic operator in a model body in [`lift`], so that mixed expressions such as
/// `2.0 * r * phid` or `-self.mu / (r * r)` compile without `S::from`.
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
dual_scalar!(Dual64, Dual2_64, HyperDual64, #[N] DualSVec64<N>, #[N] Dual2SVec64<N>);

#[cfg(test)]
mod tests {
    use super::*;

    fn mixed<S: Scalar>(x: S) -> S {
        lift::<S, _>(2.0) * lift::<S, _>(x) + lift::<S, _>(x) * 3.0 - S::one()
    }

    #[test]
    fn mixed_arithmetic_on_every_scalar() {
        assert_eq!(mixed(2.0), 9.0);
        let x = Dual64::from_re(2.0).derivative();
        let y = mixed(x);
        assert_eq!((y.re, y.eps), (9.0, 5.0));
    }
}
