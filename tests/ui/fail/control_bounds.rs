use ocp::prelude::*;

pub struct Arm {
    pub torque: f64,
}

// Three rows for two controls, an empty interval.
#[ocp_system]
impl Arm {
    fn drift<S: Scalar>(&self, _q: [S; 2], _v: [S; 2]) -> [S; 2] {
        [S::zero(), S::zero()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 2]) -> [[S; 2]; 2] {
        [[S::one(), S::zero()], [S::zero(), S::one()]]
    }
    fn control_bounds(&self) -> [[f64; 2]; 3] {
        [[-self.torque, self.torque], [1.0, -1.0], [-1.0, 1.0]]
    }
}

pub struct Thruster;

// A non-positive bound of |u|, and a second admissible set.
#[ocp_system]
impl Thruster {
    fn drift<S: Scalar>(&self, _q: [S; 2], _v: [S; 2]) -> [S; 2] {
        [S::zero(), S::zero()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 2]) -> [[S; 2]; 2] {
        [[S::one(), S::zero()], [S::zero(), S::one()]]
    }
    fn control_norm_bound(&self) -> f64 {
        -0.5
    }
    fn control_bounds(&self) -> [[f64; 2]; 2] {
        [[-1.0, 1.0], [-1.0, 1.0]]
    }
}

pub struct Generic;

// A bound that is not a plain function of the parameters.
#[ocp_system]
impl Generic {
    fn drift<S: Scalar>(&self, _q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [S::zero()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
    fn control_norm_bound<S: Scalar>(&self, q: [S; 1]) -> S {
        q[0]
    }
}
fn main() {}
