//! The per-step timing of the polar transfer, shared by `benches/solve.rs` and `user-crate/`
//! (which include this file next to `polar_handwritten` and `timing`): 1 000 generated
//! midpoint step jets against as many hand-written analytic steps, timed interleaved.

use std::hint::black_box;

use ocp::models::{OrbitPolar, OrbitTransfer};
use ocp::{Discretisation, Scheme, State, Vector};

use super::{polar_handwritten, timing};

/// Steps of the timing.
pub const STEPS: usize = 1000;

/// The nodes the steps are timed at: a smooth path over the transfer's horizon, as states and
/// as the hand-written code's flat `[r, φ, λ_r, λ_φ]`, with the step `h`.
pub struct StepNodes {
    pub h: f64,
    pub nodes: Vec<State<2>>,
    pub flat: Vec<[f64; 4]>,
}

impl StepNodes {
    pub fn new(transfer: &OrbitTransfer) -> Self {
        let h = transfer.horizon() / STEPS as f64;
        let nodes: Vec<State<2>> = (0..=STEPS)
            .map(|k| {
                let t = k as f64 * h;
                State::new(
                    Vector::from([1.0 + 0.1 * t, t]),
                    Vector::from([0.01 * t, 0.05 - 0.01 * t]),
                )
            })
            .collect();
        let flat = (nodes.iter())
            .map(|s| [s.q[0], s.q[1], s.lam[0], s.lam[1]])
            .collect();
        Self { h, nodes, flat }
    }

    /// Median seconds per step `(generated, hand-written)` over `reps` interleaved runs.
    pub fn step_times(&self, model: &OrbitPolar, reps: usize) -> (f64, f64) {
        let (nodes, flat, h) = (&self.nodes, &self.flat, self.h);
        let (generated, hand) = timing::medians_interleaved(
            reps,
            || {
                for k in 0..STEPS {
                    let jet = Discretisation::new(model, Scheme::Midpoint, h)
                        .step_jet(black_box(&nodes[k]), &nodes[k + 1]);
                    black_box(&jet);
                }
            },
            || {
                for k in 0..STEPS {
                    let step = polar_handwritten::step(1.0, h, black_box(&flat[k]), &flat[k + 1]);
                    black_box(step);
                }
            },
        );
        (generated / STEPS as f64, hand / STEPS as f64)
    }
}
