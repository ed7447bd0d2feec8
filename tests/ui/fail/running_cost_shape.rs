use ocp::prelude::*;

pub struct Model {
    pub weight: f64,
}

#[ocp_system]
impl Model {
    fn drift<S: Scalar>(&self, _q: [S; 2], v: [S; 2]) -> [S; 2] {
        [v[1], -v[0]]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 2]) -> [[S; 1]; 2] {
        [[S::zero()], [S::one()]]
    }
    // A cost per component instead of a scalar, and a velocity of the wrong size.
    fn running_cost<S: Scalar>(&self, q: [S; 2], v: [S; 3]) -> [S; 2] {
        [self.weight * q[0] * q[0], v[2]]
    }
}
fn main() {}
