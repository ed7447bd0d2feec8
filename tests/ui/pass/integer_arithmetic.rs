//! Integer arithmetic in model bodies stays integer arithmetic: loop counters, `(i + 1) % 3`,
//! `j += 1`, `n as usize` of a local float, `.len() - 1`, next to scalar formulas.
//! (Also compiled into tests/model_compiler.rs, which checks the derivatives.)
use ocp::prelude::*;

/// Three masses on a ring, each coupled to its two neighbours:
/// `f_i = k (q_{i+1} + q_{i+2} − 2 q_i) − c (i + 1) v_i + ½ q_{i+1} v_{i+2}` (indices mod 3).
pub struct Ring {
    pub k: f64,
    pub c: f64,
}

#[ocp_system]
impl Ring {
    fn drift<S: Scalar>(&self, q: [S; 3], v: [S; 3]) -> [S; 3] {
        let mut f = [S::zero(); 3];
        for i in 0..3 {
            let next = (i + 1) % 3;
            let prev = (i + 2) % 3;
            // The two neighbours, by a counter that skips i.
            let mut neighbours = S::zero();
            let mut j = 0;
            while j < 3 {
                if j != i {
                    neighbours += q[j];
                }
                j += 1;
            }
            let mut acc = 0.0;
            acc += self.k * (neighbours - 2.0 * q[i]);
            acc -= (i + 1) as f64 * self.c * v[i];
            // ½ q_{i+1} v_{i+2} in `n` steps of ¼, with `n` a float turned into a count.
            let quarter = 0.25;
            let n = quarter * 8.0;
            for _ in 0..n as usize {
                acc += quarter * q[next] * v[prev];
            }
            f[i] = acc;
        }
        f
    }

    fn anchor<S: Scalar>(&self, _q: [S; 3]) -> [[S; 1]; 3] {
        let mut rho = [[S::zero()]; 3];
        let last = rho.len() - 1;
        rho[last][0] = S::one();
        rho
    }

    /// `φ = Σ_n (n + 1) v_n² + q_1 q_2`.
    fn terminal<S: Scalar>(&self, q: [S; 3], v: [S; 3]) -> S {
        let mut acc = 0.0;
        for (n, x) in v.into_iter().enumerate() {
            acc += (n + 1) * x * x;
        }
        let last = q.len() - 1;
        acc + q[last - 1] * q[last]
    }
}

/// The drift written out by hand.
pub fn ring_drift(k: f64, c: f64, q: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    [
        k * (q[1] + q[2] - 2.0 * q[0]) - c * v[0] + 0.5 * q[1] * v[2],
        k * (q[2] + q[0] - 2.0 * q[1]) - 2.0 * c * v[1] + 0.5 * q[2] * v[0],
        k * (q[0] + q[1] - 2.0 * q[2]) - 3.0 * c * v[2] + 0.5 * q[0] * v[1],
    ]
}

fn main() {
    let ring = Ring { k: 0.7, c: 0.2 };
    let (q, v) = ([0.3, -0.4, 0.9], [0.5, 0.1, -0.6]);
    let f = ring.drift::<f64>(q, v);
    let want = ring_drift(ring.k, ring.c, q, v);
    for i in 0..3 {
        assert!((f[i] - want[i]).abs() < 1e-15, "{f:?} vs {want:?}");
    }
    let phi = ring.terminal::<f64>(q, v);
    assert!((phi - (0.25 + 2.0 * 0.01 + 3.0 * 0.36 - 0.4 * 0.9)).abs() < 1e-15);
    let y = State::new(Vector::from(q), Vector::from([1.0, 0.0, -1.0]));
    assert!(ring.lagrangian(&y, &y).unwrap().is_finite());
}
