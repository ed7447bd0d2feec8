//! Everything a model may contain: parameters of several kinds, helpers, a metric, a
//! terminal cost and constraints, symmetries, loops, accumulators and mixed arithmetic.
use ocp::prelude::*;

pub struct Arm<const N: usize> {
    pub mass: [f64; N],
    pub gain: f64,
    pub steps: usize,
}

fn square<S: Scalar>(x: S) -> S {
    x * x
}

#[ocp_system]
impl Arm<2> {
    const GRAVITY: f64 = 9.81;

    fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        let mut acc = 0.0;
        for i in 0..2 {
            acc += self.mass[i] * v[i] * v[i];
        }
        let g = Self::GRAVITY;
        let n = self.steps as f64;
        [
            -g * q[0].sin() / self.mass[0] + 0.5 * acc - 2 * v[1],
            -self.gain * self.spring(q) + n * v[0] / 3.0 + 1.0 / 3.0,
        ]
    }

    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 2] {
        [[1.0 / self.mass[0] + S::zero()], [q[0].cos() / self.mass[1]]]
    }

    fn metric<S: Scalar>(&self, q: [S; 2]) -> [[S; 1]; 1] {
        [[2.0 + square(q[1]).powi(2)]]
    }

    fn terminal<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> S {
        (q[0] - 1.0).powi(2) + v[1].powf(2.0) + q[1].atan2(q[0]) + v[0].exp().ln().abs().sqrt()
    }

    fn terminal_constraint<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 1] {
        [q[0] * v[1] - 1.0]
    }

    #[symmetry]
    fn shift<S: Scalar>(&self, _q: [S; 2]) -> [S; 2] {
        [S::zero(), S::one()]
    }

    #[helper]
    fn spring<S: Scalar>(&self, q: [S; 2]) -> S {
        3.0 * q[1] - q[0].tan() * 0.1
    }
}

fn main() {
    let arm = Arm::<2> { mass: [1.0, 2.0], gain: 0.5, steps: 3 };
    let y = State::new(Vector::from([0.3, 0.2]), Vector::from([0.1, -0.4]));
    let yd = State::new(Vector::from([0.5, 0.1]), Vector::from([0.0, 0.2]));
    let l = arm.lagrangian(&y, &yd).unwrap();
    assert!(l.is_finite());
    assert_eq!(<Arm<2> as System<2, 1>>::TERMINAL_CONSTRAINTS, 1);
    assert_eq!(<Arm<2> as System<2, 1>>::SYMMETRIES, &["shift"]);
    // The user's functions stay callable on f64.
    let f = arm.drift::<f64>([0.3, 0.2], [0.5, 0.1]);
    assert!(f[0].is_finite());
}
