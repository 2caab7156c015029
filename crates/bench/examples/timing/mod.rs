//! What the profiling examples share: the wall time of one call and the median of a run's times.
//! (A folder with `mod.rs`, so that cargo does not take it for an example of its own.)

use std::time::Instant;

/// Milliseconds that `f` took.
pub fn time_ms(f: impl FnOnce()) -> f64 {
    let start = Instant::now();
    f();
    start.elapsed().as_secs_f64() * 1e3
}

/// The middle value (the upper one of an even count).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
