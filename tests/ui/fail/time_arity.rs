use ocp::prelude::*;

pub struct Model;

#[ocp_system]
impl Model {
    fn drift<S: Scalar>(&self, t: S, s: S, q: [S; 2], v: [S; 2]) -> [S; 2] {
        [v[1] * t * s, -q[0]]
    }
    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        [[S::zero()], [q[0].recip()]]
    }
}
fn main() {}
