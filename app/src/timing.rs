//! Timing done one way everywhere (report, bench, viewer): the median of N
//! runs after one warm-up, GPU work by timestamp markers where the device
//! has them.

use std::time::Instant;

use nyquist::gpu::{GpuContext, GpuError};

/// How GPU rows were timed, with timestamp queries.
pub const TIMESTAMPS: &str = "gpu timestamps";
/// How GPU rows were timed, without them.
pub const WALL_QUEUE: &str = "wall clock to queue completion";
/// How CPU rows were timed.
pub const WALL_CPU: &str = "wall clock";

/// The median (the mean of the middle two for an even count; NaN if empty).
pub fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => v[n / 2],
        _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// Runs `f` once to warm up, then `runs` times (at least once); returns the
/// last result and the median wall-clock time in ms.
pub fn wall_median<R, E>(runs: usize, mut f: impl FnMut() -> Result<R, E>) -> Result<(R, f64), E> {
    let mut last = f()?;
    let mut times = Vec::with_capacity(runs.max(1));
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        last = f()?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    Ok((last, median(&times)))
}

/// [`wall_median`] for GPU work that submits and waits: each run is
/// bracketed by [`GpuContext::gpu_time`]; returns the last result, the
/// median in ms and which method timed it.
pub fn gpu_median<R>(
    ctx: &GpuContext,
    runs: usize,
    mut f: impl FnMut() -> Result<R, GpuError>,
) -> Result<(R, f64, &'static str), GpuError> {
    let mut last = f()?;
    let mut times = Vec::with_capacity(runs.max(1));
    let mut method = TIMESTAMPS;
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        let (r, gpu_ms) = ctx.gpu_time(&mut f)?;
        if gpu_ms.is_none() {
            method = WALL_QUEUE;
        }
        times.push(gpu_ms.unwrap_or(t.elapsed().as_secs_f64() * 1e3));
        last = r;
    }
    Ok((last, median(&times), method))
}

#[cfg(test)]
mod tests {
    #[test]
    fn medians_of_odd_even_and_empty_sets() {
        assert_eq!(super::median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(super::median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(super::median(&[]).is_nan());
    }
}
