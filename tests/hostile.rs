//! The hostile-input harness: NaN, ∞ and huge data, empty and fine grids, non-positive
//! horizons, wrong-length guesses, unusable step controls, on the three drivers, the discrete
//! flow and continuation; one problem in units from 10⁻⁶ to 10¹² (its ends met relative to
//! its size); simulations with hostile horizons, step counts and starts; bounded controls and
//! free final times with hostile bounds, weights and time bounds; given node times (graded or
//! malformed), nodes moved to the switches and error bars. Every case must end in a typed error or in an `Ok` that satisfies
//! its own equations, without a panic and within its time budget (5 s, plus 0.25 ms per step
//! and unit of step work on the fine grids: a higher-order step does the work of several
//! midpoint steps).
//!
//! `cargo test --test hostile` runs the quick form (10 000 cases, grids up to N = 200);
//! `cargo test --release --test hostile -- --ignored` the long ones (12 000 more cases with
//! another seed; 2 000 with grids up to N = 20 000).

#[path = "support/hostile.rs"]
mod hostile;

fn check(seed: u64, cases: usize, long: bool) {
    // The panics this harness provokes are counted, not printed.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let tally = hostile::run(seed, cases, long);
    std::panic::set_hook(hook);
    eprintln!("{tally:?}");
    assert_eq!(tally.cases, cases);
    assert_eq!(
        (tally.panics, tally.runaways, tally.wrong_ok),
        (0, 0, 0),
        "{tally:?}"
    );
}

#[test]
fn hostile_inputs_quick() {
    check(1, 10_000, false);
}

#[test]
#[ignore = "long: run with --release -- --ignored"]
fn hostile_inputs_many() {
    check(3, 12_000, false);
}

#[test]
#[ignore = "long: run with --release -- --ignored"]
fn hostile_inputs_fine_grids() {
    check(2, 2_000, true);
}
