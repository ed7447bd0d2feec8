//! The lifting rule: values become scalars exactly where a scalar is expected — next to a
//! scalar in arithmetic, and in what a model function returns — and arithmetic on plain
//! numbers and parameters stays plain.
use ocp::prelude::*;

pub struct Lever {
    pub k: f64,
    pub arm: f64,
    pub inertia: f64,
}

#[ocp_system]
impl Lever {
    fn drift<S: Scalar>(&self, q: [S; 1], _v: [S; 1]) -> [S; 1] {
        // Two parameters: an f64, which `S::from` takes.
        let gain = self.arm / self.inertia;
        [S::from(gain) * q[0] - S::from(self.k * self.k)]
    }
    fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        // A parameter as the only element of the returned matrix.
        [[self.k]]
    }
    fn metric<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
        let g = 2.0 * self.inertia;
        [[g]]
    }
    fn terminal<S: Scalar>(&self, _q: [S; 1], _v: [S; 1]) -> S {
        if self.k > 1.0 { self.arm } else { 0.5 * self.arm }
    }
}

fn main() {
    let model = Lever { k: 2.0, arm: 3.0, inertia: 4.0 };
    let f = model.drift::<f64>([1.0], [0.0]);
    assert_eq!(f[0], 0.75 - 4.0);
    assert_eq!(model.anchor::<f64>([0.0]), [[2.0]]);
    assert_eq!(model.metric::<f64>([0.0]), [[8.0]]);
    assert_eq!(model.terminal::<f64>([0.0], [0.0]), 3.0);
    // The generated derivatives see the same model.
    let u = model.control(&Vector::from([0.0]), &Vector::from([1.0])).unwrap();
    assert!((u[0] - 2.0 / 8.0).abs() < 1e-15);
}
