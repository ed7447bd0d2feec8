//! Running state costs: autonomous (reading part of the state) and time-dependent (tracking a
//! reference), with plain numbers and fields in the arithmetic.
use ocp::prelude::*;

pub struct Regulator {
    pub weight: f64,
}

#[ocp_system]
impl Regulator {
    fn drift<S: Scalar>(&self, q: [S; 2], _v: [S; 2]) -> [S; 2] {
        [-q[0], S::zero()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 2]) -> [[S; 1]; 2] {
        [[S::zero()], [S::one()]]
    }
    fn running_cost<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> S {
        let [x, _y] = q;
        0.5 * self.weight * x * x + 0.5 * v[1] * v[1]
    }
}

pub struct Tracking {
    pub q_weight: f64,
    pub omega: f64,
}

#[ocp_system]
impl Tracking {
    fn drift<S: Scalar>(&self, _q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [S::zero()]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        [[S::one()]]
    }
    fn running_cost<S: Scalar>(&self, t: S, q: [S; 1], _v: [S; 1]) -> S {
        let e = q[0] - (self.omega * t).sin();
        0.5 * self.q_weight * e * e
    }
}

fn main() {
    assert!(<Regulator as System<2, 1>>::RUNNING_COST);
    assert!(!<Regulator as System<2, 1>>::TIME_DEPENDENT);
    assert!(<Tracking as System<1, 1>>::TIME_DEPENDENT);
    let model = Regulator { weight: 2.0 };
    let jet = model.running_cost_jet(&Vector::from([0.5, 7.0]), &Vector::from([3.0, 0.25]));
    // ℓ = ½·2·0.25 + ½·0.0625; y is never read and q̇₀ is not read: their derivatives are 0.
    assert!((jet.value - (0.25 + 0.031_25)).abs() < 1e-15);
    assert!((jet.grad[0][0] - 1.0).abs() < 1e-15 && jet.grad[0][1] == 0.0);
    assert!(jet.grad[1][0] == 0.0 && (jet.grad[1][1] - 0.25).abs() < 1e-15);
}
