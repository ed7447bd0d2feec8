//! A non-autonomous model: the drift, the anchor and the metric take the time `t: S` first
//! (any of them may, each on its own); the others cannot depend on time.
use ocp::prelude::*;

pub struct Forced {
    pub omega: f64,
}

#[ocp_system]
impl Forced {
    fn drift<S: Scalar>(&self, t: S, q: [S; 2], v: [S; 2]) -> [S; 2] {
        [(self.omega * t).cos() - 0.1 * v[0] * v[1], -q[1].sin() + 0.5 * t]
    }

    fn anchor<S: Scalar>(&self, time: S, _q: [S; 2]) -> [[S; 1]; 2] {
        [[S::one()], [1.0 + 0.3 * time.sin()]]
    }

    fn metric<S: Scalar>(&self, t: S, q: [S; 2]) -> [[S; 1]; 1] {
        [[2.0 + t * t + q[1] * q[1]]]
    }

    fn terminal<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> S {
        q[0] * q[0] + v[1] * v[1]
    }

    #[symmetry]
    fn translation<S: Scalar>(&self, _q: [S; 2]) -> [S; 2] {
        [S::one(), S::zero()]
    }
}

/// Only the anchor depends on time; a drift without `t` is unchanged.
pub struct Pulsed;

#[ocp_system]
impl Pulsed {
    fn drift<S: Scalar>(&self, q: [S; 1], _v: [S; 1]) -> [S; 1] {
        [-q[0]]
    }

    fn anchor<S: Scalar>(&self, t: S, _q: [S; 1]) -> [[S; 1]; 1] {
        [[t.cos()]]
    }
}

fn main() {
    let model = Forced { omega: 2.0 };
    assert!(<Forced as System<2, 1>>::TIME_DEPENDENT);
    assert!(<Pulsed as System<1, 1>>::TIME_DEPENDENT);
    let (q, v) = (Vector::from([0.3, 0.2]), Vector::from([0.1, -0.4]));
    // The System methods receive the time; the autonomous ones are the model at t = 0.
    let f = model.drift_at(1.5, &q, &v);
    assert_eq!(f[0], (2.0_f64 * 1.5).cos() - 0.1 * 0.1 * -0.4);
    assert_eq!(System::drift(&model, &q, &v), model.drift_at(0.0, &q, &v));
    assert_eq!(model.anchor_at(1.0, &q)[(1, 0)], 1.0 + 0.3 * 1.0_f64.sin());
    assert_eq!(model.metric_at(2.0, &q)[(0, 0)], 2.0 + 4.0 + 0.04);
    let y = State::new(q, Vector::from([0.5, -0.2]));
    let yd = State::new(v, Vector::from([0.0, 0.2]));
    let l = model.at_time(0.7).lagrangian(&y, &yd).unwrap();
    assert!(l.is_finite());
    let u = Pulsed.at_time(3.0).control(&Vector::from([0.0]), &Vector::from([2.0])).unwrap();
    assert_eq!(u[0], 3.0_f64.cos() * 2.0);
    // The user's functions stay callable on f64, with the time first.
    assert_eq!(model.drift::<f64>(0.0, [0.3, 0.2], [0.5, 0.1])[1], -(0.2_f64).sin());
}
