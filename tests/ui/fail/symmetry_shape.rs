use ocp::prelude::*;

pub struct Model;

#[ocp_system]
impl Model {
    fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        [v[0] * q[1], -2.0 * q[0]]
    }
    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        [[S::zero()], [q[0].recip()]]
    }
    #[symmetry]
    fn rotation<S: Scalar>(&self, q: [S; 2]) -> [S; 3] {
        [q[0], q[1], S::zero()]
    }
}
fn main() {}
