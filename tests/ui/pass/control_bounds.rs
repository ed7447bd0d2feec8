//! Admissible controls declared by the model: a box read from fields and literals, and a
//! bound of the thrust magnitude.
use ocp::prelude::*;
use ocp::Controls;

pub struct Arm {
    pub shoulder: f64,
}

#[ocp_system]
impl Arm {
    fn drift<S: Scalar>(&self, q: [S; 2], _v: [S; 2]) -> [S; 2] {
        [-q[0].sin(), -q[1].sin()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 2]) -> [[S; 2]; 2] {
        [[S::one(), S::zero()], [S::zero(), S::one()]]
    }
    /// The shoulder's torque limit, and an elbow that only pushes.
    fn control_bounds(&self) -> [[f64; 2]; 2] {
        [[-self.shoulder, self.shoulder], [0.0, 2.0]]
    }
}

pub struct Thruster {
    pub u_max: f64,
}

#[ocp_system]
impl Thruster {
    fn drift<S: Scalar>(&self, _q: [S; 2], _v: [S; 2]) -> [S; 2] {
        [S::zero(), S::zero()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 2]) -> [[S; 2]; 2] {
        [[S::one(), S::zero()], [S::zero(), S::one()]]
    }
    fn control_norm_bound(&self) -> f64 {
        self.u_max
    }
}

fn main() {
    let arm = Arm { shoulder: 3.0 };
    assert_eq!(
        arm.admissible_controls(),
        Controls::Box { lower: [-3.0, 0.0], upper: [3.0, 2.0] }
    );
    // The declared method stays callable.
    assert_eq!(arm.control_bounds()[1], [0.0, 2.0]);
    let thruster = Thruster { u_max: 0.1 };
    assert_eq!(thruster.admissible_controls(), Controls::Ball { radius: 0.1 });
    // u = σ = λ = (1, 1) is shortened to |u| = 0.1.
    let u = thruster.control(&Vector::from([0.0, 0.0]), &Vector::from([1.0, 1.0])).unwrap();
    assert!((u.norm() - 0.1).abs() < 1e-15);
}
