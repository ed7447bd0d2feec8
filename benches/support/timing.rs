//! Wall-clock medians for the benchmarks (and `user-crate/`, which includes this file).
// Each includer uses a part of it.
#![allow(dead_code)]

use std::time::Instant;

/// Median wall time of `f` in seconds over `reps` runs (after one warm-up).
pub fn median(reps: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

/// [`median`] over enough runs to fill about 50 ms (at least 3).
pub fn median_of_50ms(mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    f();
    let once = start.elapsed().as_secs_f64();
    let reps = ((0.05 / once.max(1e-7)) as usize).clamp(3, 2000);
    median(reps, f)
}
