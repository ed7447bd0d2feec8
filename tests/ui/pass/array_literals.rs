//! Plain numbers and `f64` fields as elements of scalar array literals are lifted to the
//! model's scalar: `[[self.d, c], [c, 2.0]]`, `[self.a, v[0]]`, nested and flat.
//! (Also compiled into tests/model_compiler.rs, which checks the values.)
use ocp::prelude::*;

/// A damped oscillator pair with a configuration-dependent metric written with plain numbers
/// and fields among the scalar entries.
pub struct Literals {
    pub a: f64,
    pub d: f64,
}

#[ocp_system]
impl Literals {
    fn drift<S: Scalar>(&self, q: [S; 2], v: [S; 2]) -> [S; 2] {
        let f = [self.a, -q[1] - 0.1 * v[1]];
        [f[0] - q[0], f[1]]
    }

    fn anchor<S: Scalar>(&self, q: [S; 2]) -> [[S; 2]; 2] {
        [[1.0, 0.0], [0.5 * q[0].sin(), 1.0]]
    }

    fn metric<S: Scalar>(&self, q: [S; 2]) -> [[S; 2]; 2] {
        let c = 0.3 * q[0].cos();
        [[self.d, c], [c, 2.0]]
    }
}

/// The metric above, written out on `f64`.
pub fn literals_metric(d: f64, q0: f64) -> [[f64; 2]; 2] {
    let c = 0.3 * q0.cos();
    [[d, c], [c, 2.0]]
}

#[allow(dead_code)]
fn main() {
    let model = Literals { a: 0.2, d: 1.5 };
    let g = model.metric::<f64>([0.4, 0.0]);
    assert!((g[0][0] - 1.5).abs() < 1e-15);
}
