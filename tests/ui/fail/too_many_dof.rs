use ocp::prelude::*;

pub struct Chain;

#[ocp_system]
impl Chain {
    fn drift<S: Scalar>(&self, _q: [S; 64], v: [S; 64]) -> [S; 64] {
        v.map(|x| -0.1 * x)
    }
    fn anchor<S: Scalar>(&self, _q: [S; 64]) -> [[S; 1]; 64] {
        [[S::one()]; 64]
    }
}

fn main() {
    let _ = Problem::new(&Chain, 1.0, 10)
        .initial([0.0; 64], [0.0; 64])
        .final_conditions(Final::fixed([1.0; 64], [0.0; 64]))
        .solve();
}
