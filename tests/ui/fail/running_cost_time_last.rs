use ocp::prelude::*;

pub struct Tracking;

#[ocp_system]
impl Tracking {
    fn drift<S: Scalar>(&self, _q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [S::zero()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
    fn running_cost<S: Scalar>(&self, q: [S; 1], v: [S; 1], t: S) -> S {
        let e = q[0] - t.sin();
        0.5 * e * e + v[0] * v[0]
    }
}
fn main() {}
