//! Wall-clock medians for the benchmarks (and `user-crate/`, which includes this file).
// Each includer uses a part of it.
#![allow(dead_code)]

use std::time::Instant;

/// Median wall time of `f` in seconds over `reps` runs (after one warm-up).
pub fn median(reps: usize, mut f: impl FnMut()) -> f64 {
    f();
    let t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    middle(t)
}

/// The median of the samples `t` (the upper one of the two middle ones for an even count).
fn middle(mut t: Vec<f64>) -> f64 {
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// [`median`] over enough runs to fill about 50 ms (at least 3).
pub fn median_of_50ms(mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    f();
    let once = start.elapsed().as_secs_f64();
    let reps = ((0.05 / once.max(1e-7)) as usize).clamp(3, 2000);
    median(reps, f)
}

/// The median over `pairs` pairs of `t(g) / t(f)`, each pair timing `f` and then `g` (after
/// one warm-up of each): the ratio of two sizes of one problem, each pair of times taken in
/// the same state of a noisy machine.
pub fn paired_ratio(pairs: usize, mut f: impl FnMut(), mut g: impl FnMut()) -> f64 {
    f();
    g();
    let ratios: Vec<f64> = (0..pairs)
        .map(|_| {
            let s = Instant::now();
            f();
            let tf = s.elapsed().as_secs_f64();
            let s = Instant::now();
            g();
            s.elapsed().as_secs_f64() / tf
        })
        .collect();
    middle(ratios)
}

/// Median wall times of `f` and `g` over `reps` runs each, the runs interleaved (`f, g, f, g,
/// …` after one warm-up of each), so that both see the same state of a noisy machine and their
/// ratio does not drift with it.
pub fn medians_interleaved(reps: usize, mut f: impl FnMut(), mut g: impl FnMut()) -> (f64, f64) {
    f();
    g();
    let (mut tf, mut tg) = (Vec::with_capacity(reps), Vec::with_capacity(reps));
    for _ in 0..reps {
        let s = Instant::now();
        f();
        tf.push(s.elapsed().as_secs_f64());
        let s = Instant::now();
        g();
        tg.push(s.elapsed().as_secs_f64());
    }
    (middle(tf), middle(tg))
}
