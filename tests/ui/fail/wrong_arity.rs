use ocp::prelude::*;

pub struct Model;

#[ocp_system]
impl Model {
    fn drift<S: Scalar>(&self, q: [S; 2]) -> [S; 2] {
        q
    }
    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        [[S::zero()], [q[0].recip()]]
    }
}
fn main() {}
