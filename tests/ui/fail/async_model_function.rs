use ocp::prelude::*;

pub struct Model;

#[ocp_system]
impl Model {
    async fn drift<S: Scalar>(&self, q: [S; 1], v: [S; 1]) -> [S; 1] {
        [-q[0] - 0.5 * v[0]]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
}

fn main() {
    let y = State::new(Vector::from([0.1]), Vector::from([0.2]));
    let _ = Model.lagrangian(&y, &y);
}
