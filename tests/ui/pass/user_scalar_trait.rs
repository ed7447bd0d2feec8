//! The generated code names nothing that user code can shadow: here a trait of the user's
//! own called `Scalar`, implemented for every type, with methods named like the ones the
//! generated code calls (`into`, `from`, `zeros`, …), is in scope next to the prelude.
use ocp::prelude::*;

pub trait Scalar {
    fn into(self) -> Self;
    fn from(self) -> Self;
    fn from_fn(self) -> Self;
    fn zeros() -> Self;
    fn identity() -> Self;
    fn lift(self) -> Self;
}

impl<T: Default> Scalar for T {
    fn into(self) -> Self {
        self
    }
    fn from(self) -> Self {
        self
    }
    fn from_fn(self) -> Self {
        self
    }
    fn zeros() -> Self {
        T::default()
    }
    fn identity() -> Self {
        T::default()
    }
    fn lift(self) -> Self {
        self
    }
}

/// And local items named like the generated code's helpers.
#[allow(dead_code)]
fn lift() {}
#[allow(dead_code, non_camel_case_types)]
struct usize;

pub struct Model {
    pub c: f64,
}

#[ocp_system]
impl Model {
    fn drift<S: ocp::Scalar>(&self, q: [S; 1], v: [S; 1]) -> [S; 1] {
        [-q[0] - self.c * v[0]]
    }
    fn anchor<S: ocp::Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
    fn metric<S: ocp::Scalar>(&self, q: [S; 1]) -> [[S; 1]; 1] {
        [[2.0 + q[0] * q[0]]]
    }
    fn terminal_constraint<S: ocp::Scalar>(&self, q: [S; 1], v: [S; 1]) -> [S; 1] {
        [q[0] + v[0]]
    }
    #[symmetry]
    fn nothing<S: ocp::Scalar>(&self, _q: [S; 1]) -> [S; 1] {
        [S::zero()]
    }
}

fn main() {
    let model = Model { c: 0.5 };
    let (q, v, lam) = (Vector::<1>::new(0.3), Vector::<1>::new(-0.2), Vector::<1>::new(1.5));
    let jet = model.drift_jet(&q, &v, &lam);
    assert_eq!(jet.jq[(0, 0)], -1.0);
    assert_eq!(jet.jv[(0, 0)], -0.5);
    let u = model.control(&q, &lam).unwrap()[0];
    assert!((u - 1.5 / 2.09).abs() < 1e-15);
}
