use ocp::prelude::*;

pub struct Model;

#[ocp_system]
impl Model {
    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        [[S::zero()], [q[0].recip()]]
    }
}
fn main() {
    // Uses of the model elsewhere add no secondary errors.
    let q = Vector::<2>::zeros();
    let _ = Model.drift(&q, &q);
}
