//! The solution of a discrete optimal control problem and its outputs (CSV, JSON).

use alloc::vec::Vec;
#[cfg(feature = "std")]
use std::io::{self, Write};

use nalgebra::SVector;

use crate::problem::Problem;
use crate::scheme::{self, Scheme};
use crate::state::{State, Vector};
use crate::system::System;

/// A converged discrete trajectory with everything derived from it.
///
/// Nodes `t_k = k h`, `k = 0 … N`. The momenta are the discrete Legendre transforms
/// `p_k = p⁻_k = −D1 L_d(y_k, y_{k+1})` for `k < N` and `p_N = p⁺_N = D2 L_d(y_{N−1}, y_N)`
/// (on a solution `p⁺_k = p⁻_k` at interior nodes), the discrete velocities `v_k = −p_{λ,k}`.
#[derive(Clone, Debug)]
pub struct Solution<const D: usize, const M: usize> {
    /// Name of the model.
    pub model: &'static str,
    /// The discrete Lagrangian used.
    pub scheme: Scheme,
    /// Horizon `T`.
    pub horizon: f64,
    /// Node times `t_k`.
    pub times: Vec<f64>,
    /// Nodes `y_k = (q_k, λ_k)`.
    pub states: Vec<State<D>>,
    /// Discrete momenta `p_k = (p_{q,k}, p_{λ,k})`.
    pub momenta: Vec<State<D>>,
    /// Controls `u_{k+½} = g(q̄)⁻¹ ρ(q̄)ᵀ λ̄` at the step midpoints `ȳ = (y_k + y_{k+1})/2`
    /// (`N` of them).
    pub controls: Vec<SVector<f64, M>>,
    /// Terminal multipliers `ν` (empty unless the final conditions are a manifold).
    pub multipliers: Vec<f64>,
    /// Discrete running cost `Σ_k h Σ_i w_i ½ λᵀ b λ` at the scheme's quadrature nodes.
    pub running_cost: f64,
    /// Terminal cost `φ(q_N, v_N)`.
    pub terminal_cost: f64,
    /// Hamiltonian `H̃(y_k, p_k)` at every node.
    pub hamiltonian: Vec<f64>,
    /// Discrete momentum maps `I_k = p_k·ξ_Y(y_k)`, one vector per symmetry.
    pub momentum_maps: Vec<Vec<f64>>,
    /// Names of the symmetries (as in the model).
    pub symmetry_names: &'static [&'static str],
    /// Newton iterations.
    pub iterations: usize,
    /// Scaled residual before every iteration and at the end.
    pub residual_history: Vec<f64>,
}

impl<const D: usize, const M: usize> Solution<D, M> {
    /// The solution of `problem` with nodes `states` and multipliers `nu`, with everything
    /// derived from them.
    pub fn new<S: System<D, M>>(
        problem: &Problem<'_, S, D, M>,
        states: &[State<D>],
        nu: &[f64],
        iterations: usize,
        residual_history: &[f64],
    ) -> Self {
        let sys = problem.model;
        let (sch, h, n) = (problem.scheme, problem.step(), problem.steps);
        let states = states.to_vec();
        let mut momenta = Vec::with_capacity(n + 1);
        let mut controls = Vec::with_capacity(n);
        let mut running_cost = 0.0;
        let mut p_plus = State::zeros();
        for k in 0..n {
            let (y0, y1) = (&states[k], &states[k + 1]);
            // The iterate converged, so the evaluations below succeeded inside Newton.
            let (d1, d2) = scheme::slot_derivatives(sys, sch, h, y0, y1)
                .unwrap_or((State::zeros(), State::zeros()));
            momenta.push(-d1);
            p_plus = d2;
            let mid = 0.5 * (*y0 + *y1);
            controls.push(
                sys.control(&mid.q, &mid.lam)
                    .unwrap_or_else(|_| SVector::repeat(f64::NAN)),
            );
            for &(c, w) in sch.nodes() {
                let node = (1.0 - c) * *y0 + c * *y1;
                running_cost += h * w * sys.running_cost(&node.q, &node.lam).unwrap_or(f64::NAN);
            }
        }
        momenta.push(p_plus);
        let last = &states[n];
        let terminal_cost = sys.terminal_cost(&last.q, &scheme::discrete_velocity(&p_plus));
        let hamiltonian = states
            .iter()
            .zip(&momenta)
            .map(|(y, p)| sys.hamiltonian(y, p).unwrap_or(f64::NAN))
            .collect();
        let momentum_maps = (0..S::SYMMETRIES.len())
            .map(|i| {
                states
                    .iter()
                    .zip(&momenta)
                    .map(|(y, p)| sys.momentum_map(i, y, p).unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        Self {
            model: S::NAME,
            scheme: sch,
            horizon: problem.horizon,
            times: (0..=n).map(|k| k as f64 * h).collect(),
            states,
            momenta,
            controls,
            multipliers: nu.to_vec(),
            running_cost,
            terminal_cost,
            hamiltonian,
            momentum_maps,
            symmetry_names: S::SYMMETRIES,
            iterations,
            residual_history: residual_history.to_vec(),
        }
    }

    /// Number of steps `N`.
    pub fn steps(&self) -> usize {
        self.states.len() - 1
    }

    /// The discrete cost `J_d = φ(q_N, v_N) + Σ_k h Σ_i w_i ½ λᵀ b(q) λ`.
    pub fn cost(&self) -> f64 {
        self.running_cost + self.terminal_cost
    }

    /// Newton iterations.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Final scaled residual.
    pub fn residual(&self) -> f64 {
        self.residual_history.last().copied().unwrap_or(f64::NAN)
    }

    /// `q_k`.
    pub fn q(&self, k: usize) -> Vector<D> {
        self.states[k].q
    }

    /// `λ_k`.
    pub fn lam(&self, k: usize) -> Vector<D> {
        self.states[k].lam
    }

    /// Discrete velocity `v_k = −p_{λ,k}`.
    pub fn v(&self, k: usize) -> Vector<D> {
        scheme::discrete_velocity(&self.momenta[k])
    }

    /// Largest `|I_k − I_0|` of symmetry `index` (the discrete Noether drift); `None` past
    /// the model's last symmetry.
    pub fn noether_drift(&self, index: usize) -> Option<f64> {
        let i = self.momentum_maps.get(index)?;
        let first = *i.first()?;
        Some(i.iter().fold(0.0, |m, x| m.max((x - first).abs())))
    }

    /// The state at time `t`, linear between nodes (clamped to `[0, T]`).
    pub fn state_at(&self, t: f64) -> State<D> {
        self.state_at_fraction(t / self.horizon)
    }

    /// The state at normalised time `s = t/T ∈ [0, 1]`, linear between nodes.
    pub fn state_at_fraction(&self, fraction: f64) -> State<D> {
        let n = self.steps();
        let s = (fraction * n as f64).clamp(0.0, n as f64);
        let k = (libm::floor(s) as usize).min(n - 1);
        let w = s - k as f64;
        (1.0 - w) * self.states[k] + w * self.states[k + 1]
    }

    #[cfg(feature = "std")]
    /// Writes one CSV row per node: `k, t, q_i…, lambda_i…, v_i…, u_a…` (the control of the
    /// step that starts at the node; empty on the last row), `H`, one column per symmetry.
    pub fn write_csv<W: Write>(&self, mut out: W) -> io::Result<()> {
        let mut header = vec!["k".to_string(), "t".to_string()];
        header.extend((0..D).map(|i| format!("q{i}")));
        header.extend((0..D).map(|i| format!("lambda{i}")));
        header.extend((0..D).map(|i| format!("v{i}")));
        header.extend((0..M).map(|a| format!("u{a}")));
        header.push("H".to_string());
        header.extend(self.symmetry_names.iter().map(|s| format!("I_{s}")));
        writeln!(out, "{}", header.join(","))?;
        for k in 0..self.states.len() {
            let mut row = vec![k.to_string(), self.times[k].to_string()];
            row.extend(self.states[k].q.iter().map(f64::to_string));
            row.extend(self.states[k].lam.iter().map(f64::to_string));
            row.extend(self.v(k).iter().map(f64::to_string));
            match self.controls.get(k) {
                Some(u) => row.extend(u.iter().map(f64::to_string)),
                None => row.extend((0..M).map(|_| String::new())),
            }
            row.push(self.hamiltonian[k].to_string());
            row.extend(self.momentum_maps.iter().map(|i| i[k].to_string()));
            writeln!(out, "{}", row.join(","))?;
        }
        Ok(())
    }

    #[cfg(feature = "std")]
    /// The CSV as a string.
    pub fn to_csv(&self) -> String {
        let mut buf = Vec::new();
        // Writing into a Vec cannot fail.
        let _ = self.write_csv(&mut buf);
        String::from_utf8_lossy(&buf).into_owned()
    }
}

#[cfg(feature = "serde")]
mod json {
    use super::Solution;
    use serde::ser::{Serialize, SerializeStruct, Serializer};

    impl<const D: usize, const M: usize> Serialize for Solution<D, M> {
        fn serialize<Z: Serializer>(&self, s: Z) -> Result<Z::Ok, Z::Error> {
            let q: Vec<&[f64]> = self.states.iter().map(|y| y.q.as_slice()).collect();
            let lam: Vec<&[f64]> = self.states.iter().map(|y| y.lam.as_slice()).collect();
            let v: Vec<Vec<f64>> = (0..self.states.len())
                .map(|k| self.v(k).as_slice().to_vec())
                .collect();
            let u: Vec<&[f64]> = self.controls.iter().map(|u| u.as_slice()).collect();
            let maps: Vec<(&str, &Vec<f64>)> = self
                .symmetry_names
                .iter()
                .copied()
                .zip(self.momentum_maps.iter())
                .collect();
            let mut st = s.serialize_struct("Solution", 15)?;
            st.serialize_field("model", self.model)?;
            st.serialize_field("scheme", self.scheme.name())?;
            st.serialize_field("horizon", &self.horizon)?;
            st.serialize_field("steps", &self.steps())?;
            st.serialize_field("cost", &self.cost())?;
            st.serialize_field("running_cost", &self.running_cost)?;
            st.serialize_field("terminal_cost", &self.terminal_cost)?;
            st.serialize_field("iterations", &self.iterations)?;
            st.serialize_field("residual_history", &self.residual_history)?;
            st.serialize_field("t", &self.times)?;
            st.serialize_field("q", &q)?;
            st.serialize_field("lambda", &lam)?;
            st.serialize_field("v", &v)?;
            st.serialize_field("u", &u)?;
            st.serialize_field("hamiltonian", &self.hamiltonian)?;
            st.serialize_field("momentum_maps", &maps)?;
            st.serialize_field("multipliers", &self.multipliers)?;
            st.end()
        }
    }

    impl<const D: usize, const M: usize> Solution<D, M> {
        /// The solution as one JSON object.
        pub fn to_json(&self) -> String {
            serde_json::to_string(self).unwrap_or_default()
        }
    }
}
