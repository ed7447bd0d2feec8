//! `ocp` as a dependency under another name (`ocp_renamed = { package = "ocp", … }` in
//! Cargo.toml, simulated here by `extern crate … as …`): `#[ocp_system(crate = …)]` says
//! where it is, as a path or as a string.
extern crate ocp as ocp_renamed;

mod model {
    use ocp_renamed::prelude::*;

    pub struct Oscillator;

    #[ocp_system(crate = ocp_renamed)]
    impl Oscillator {
        fn drift<S: Scalar>(&self, q: [S; 1], _v: [S; 1]) -> [S; 1] {
            [-q[0]]
        }
        fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
            [[S::one()]]
        }
    }

    pub struct Damped;

    #[ocp_system(crate = "ocp_renamed")]
    impl Damped {
        fn drift<S: Scalar>(&self, q: [S; 1], v: [S; 1]) -> [S; 1] {
            [-q[0] - 0.1 * v[0]]
        }
        fn anchor<S: Scalar>(&self, _q: [S; 1]) -> [[S; 1]; 1] {
            [[S::one()]]
        }
        fn terminal<S: Scalar>(&self, q: [S; 1], v: [S; 1]) -> S {
            q[0] * q[0] + v[0] * v[0]
        }
    }
}

use ocp_renamed::{Final, Problem};

fn main() {
    let sol = Problem::new(&model::Oscillator, 1.0, 20)
        .initial([0.0], [0.0])
        .final_conditions(Final::fixed([1.0], [0.0]))
        .solve()
        .unwrap();
    assert!(sol.cost() > 0.0);
    let sol = Problem::new(&model::Damped, 1.0, 20)
        .initial([1.0], [0.0])
        .final_conditions(Final::free())
        .solve()
        .unwrap();
    assert!(sol.cost().is_finite());
}
