//! Error bars (`Solver::error_estimate`): Richardson's estimate from the grids N/2 and N/4
//! against the true error, on the polar transfer (J* of MATH.md §7; the final angle and the
//! control against an order-8 solution on a fine grid) and on the regulator with a running
//! cost (J in closed form, `tests/running_cost.rs`), for every scheme, wherever the true error
//! lies in 1e-3 … 1e-12 (1e-10 for the control): within a factor 10.

use ocp::models::{OrbitPolar, OrbitTransfer};
use ocp::prelude::*;

const POLAR_J: f64 = 0.037_853_382_648_984_9;

/// The transfer r = 1 → 2 at the Hohmann time.
const TRANSFER: OrbitTransfer = OrbitTransfer {
    r_target: 2.0,
    revolutions: 0.5,
};

fn within_ten(what: &str, estimate: f64, truth: f64, floor: f64) {
    if truth < floor || truth > 1e-3 {
        return;
    }
    let ratio = estimate / truth;
    eprintln!("{what}: estimate {estimate:.2e}, true {truth:.2e} (×{ratio:.2})");
    assert!(
        ratio > 0.1 && ratio < 10.0,
        "{what}: estimate {estimate:e}, true {truth:e}"
    );
}

#[test]
fn the_estimates_are_the_true_errors_within_a_factor_ten_on_the_polar_transfer() {
    let (transfer, model) = (TRANSFER, OrbitPolar { mu: 1.0 });
    let reference = transfer
        .polar_problem(&model, 96)
        .scheme(Scheme::Lobatto5)
        .solve()
        .unwrap();
    let mut checked = 0;
    for scheme in Scheme::ALL {
        for n in [8, 16, 32, 64, 128, 256] {
            if scheme.order() > 2 && n > 64 {
                continue;
            }
            let sol = transfer
                .polar_problem(&model, n)
                .scheme(scheme)
                .solver()
                .error_estimate(true)
                .solve()
                .unwrap();
            // None under 16 steps; the transfer does not solve on the 4 steps of N/4 = 4
            // for every scheme.
            let Some(error) = sol.error else {
                assert!(n <= 16, "{scheme} N = {n}: no estimate");
                continue;
            };
            assert_eq!(error.grids, [n / 2, n / 4]);
            let case = format!("{scheme} N = {n}");
            within_ten(
                &format!("{case} J"),
                error.cost,
                (sol.cost() - POLAR_J).abs(),
                1e-12,
            );
            let angle = (sol.q(n)[1] - reference.q(96)[1]).abs();
            within_ten(&format!("{case} φ_N"), error.final_state, angle, 1e-11);
            let control = ocp::control_samples(sol.horizon, n)
                .iter()
                .fold(0.0_f64, |m, &t| {
                    m.max((sol.u_at(t) - reference.u_at(t)).amax())
                });
            within_ten(&format!("{case} u"), error.control, control, 1e-10);
            checked += 1;
        }
    }
    assert_eq!(checked, 28);
}

#[test]
fn no_estimate_where_the_grids_cannot_be_coarsened() {
    let (transfer, model) = (TRANSFER, OrbitPolar { mu: 1.0 });
    let sol = transfer
        .polar_problem(&model, 12)
        .solver()
        .error_estimate(true)
        .solve()
        .unwrap();
    assert!(sol.error.is_none());
    let sol = transfer.polar_problem(&model, 40).solve().unwrap();
    assert!(sol.error.is_none(), "not asked for");
}
