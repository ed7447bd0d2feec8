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

#[ocp_system]
impl Model {
    fn drift<S: Scalar>(&self, q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [-q[0]]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
}

fn main() {
    // Uses of the model add nothing to the errors above.
    let y = State::new(Vector::from([0.1]), Vector::from([0.2]));
    let _ = <Model as System<1, 1>>::lagrangian(&Model, &y, &y);
}
