use ocp::prelude::*;

pub struct Model;

#[ocp_system]
impl Model {
    fn drift<S: Scalar>(&self, q: [S; 1], v: [S; 1]) -> [S; 1] {
        [-q[0] - 0.5 * v[0]]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
}

// A second block for the same type, with other dimensions.
#[ocp_system]
impl Model {
    fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        [v[1], -q[0]]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 2]) -> [[S; 1]; 2] {
        [[S::zero()], [S::one()]]
    }
}

fn main() {}
