use ocp::prelude::*;

pub struct Model;

const N: usize = 2;

#[ocp_system]
impl Model {
    fn drift<S: Scalar>(&self, q: [S; N], v: [S; N]) -> [S; N] {
        [v[0] * q[1], v[1]]
    }
    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        [[S::zero()], [q[0].recip()]]
    }
}
fn main() {}
