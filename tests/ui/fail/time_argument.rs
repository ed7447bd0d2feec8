use ocp::prelude::*;

pub struct Model;

#[ocp_system]
impl Model {
    fn drift<S: Scalar>(&self, t: f64, q: [S; 2], v: [S; 2]) -> [S; 2] {
        [v[1] * t, -q[0]]
    }
    fn anchor<S: Scalar>(&self, t: [S; 1], q: [S; 2]) -> [[S; 1]; 2] {
        [[t[0]], [q[0].recip()]]
    }
    fn metric<S: Scalar>(&self, q: [S; 2], t: S) -> [[S; 1]; 1] {
        [[q[0] * t]]
    }
    fn terminal<S: Scalar>(&self, t: S, q: [S; 2], v: [S; 2]) -> S {
        q[0] * v[0] * t
    }
    #[symmetry]
    fn shift<S: Scalar>(&self, _t: S, _q: [S; 2]) -> [S; 2] {
        [S::zero(), S::one()]
    }
}
fn main() {}
