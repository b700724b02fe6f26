//! What a kernel does, in numbers: its samples, its frequency response, and
//! the facts a user weighs when choosing one (the viewer's readouts).

use nyquist::filter::Filter;

/// Samples of `k(x)` at `n` points over `[−R, R]`, R the support.
pub fn kernel_curve(filter: &Filter, n: usize) -> Vec<(f64, f64)> {
    let r = filter.support();
    (0..n)
        .map(|i| {
            let x = -r + 2.0 * r * i as f64 / (n - 1).max(1) as f64;
            (x, filter.eval(x))
        })
        .collect()
}

/// Composite Simpson over `[0, R]` with `m` (even) intervals of `f`.
fn simpson(r: f64, m: usize, f: impl Fn(f64) -> f64) -> f64 {
    let h = r / m as f64;
    let mut s = f(0.0) + f(r);
    for i in 1..m {
        s += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

/// Intervals per unit length in the kernel integrals: far finer than any
/// kernel's features (lobes are a pixel wide), so the rule's error is
/// below 1e-9 for the smooth pieces.
const PER_PIXEL: f64 = 512.0;

fn intervals(filter: &Filter) -> usize {
    let m = (filter.support() * PER_PIXEL).ceil() as usize;
    m + m % 2
}

/// |K(f)| / K(0) at frequency `f` in cycles per pixel: the kernels are even,
/// so K(f) = 2∫₀^R k(x) cos(2πfx) dx.
pub fn frequency_response(filter: &Filter, f: f64) -> f64 {
    frequency_responses(filter, &[f])[0]
}

/// [`frequency_response`] at each of `freqs`, with K(0) integrated once.
pub fn frequency_responses(filter: &Filter, freqs: &[f64]) -> Vec<f64> {
    let r = filter.support();
    let m = intervals(filter);
    let k0 = 2.0 * simpson(r, m, |x| filter.eval(x));
    freqs
        .iter()
        .map(|&f| (2.0 * simpson(r, m, |x| filter.eval(x) * (std::f64::consts::TAU * f * x).cos()) / k0).abs())
        .collect()
}

/// The facts the viewer prints under the plots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KernelFacts {
    /// k(0) = 1 and k(n) = 0 at every other integer: samples pass unchanged.
    pub interpolating: bool,
    /// ∫ of the negative parts over ∫ k (0 for positive kernels).
    pub negative_lobe_area: f64,
    /// The largest excess of the unit step's response over 1 (ringing).
    pub step_overshoot: f64,
    /// max over phases t of |Σₙ k(t + n) / ∫k − 1|: how far the kernel is
    /// from reproducing a constant on the integer grid.
    pub partition_error: f64,
}

/// Measures the facts of `filter` (numerically; about a millisecond).
pub fn facts(filter: &Filter) -> KernelFacts {
    let r = filter.support();
    let m = intervals(filter);
    let total = 2.0 * simpson(r, m, |x| filter.eval(x));
    let negative = 2.0 * simpson(r, m, |x| filter.eval(x).min(0.0));
    let n = r.ceil() as i64 + 1;
    let interpolating = (filter.eval(0.0) - 1.0).abs() < 1e-9 && (1..=n).all(|i| filter.eval(i as f64).abs() < 1e-9);
    // Step response s(x) = ∫_{−R}^{x} k / ∫k, on a fine grid.
    let h = 1.0 / PER_PIXEL;
    let steps = (2.0 * r / h).ceil() as usize;
    let mut s = 0.0;
    let mut overshoot = 0.0f64;
    let mut prev = filter.eval(-r);
    for i in 1..=steps {
        let x = -r + i as f64 * h;
        let v = filter.eval(x);
        s += 0.5 * (prev + v) * h;
        prev = v;
        overshoot = overshoot.max(s / total - 1.0);
    }
    let mut partition = 0.0f64;
    for i in 0..=64 {
        let t = i as f64 / 64.0;
        let sum: f64 = (-n - 1..=n + 1).map(|j| filter.eval(t + j as f64)).sum();
        partition = partition.max((sum / total - 1.0).abs());
    }
    KernelFacts {
        interpolating,
        negative_lobe_area: -negative / total,
        step_overshoot: overshoot.max(0.0),
        partition_error: partition,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn facts_of_known_kernels() {
        let cr = facts(&Filter::CATMULL_ROM);
        assert!(cr.interpolating && cr.negative_lobe_area > 0.01 && cr.step_overshoot > 0.01);
        assert!(cr.partition_error < 1e-9, "{cr:?}");
        let bs = facts(&Filter::BSPLINE);
        assert!(!bs.interpolating && bs.negative_lobe_area == 0.0 && bs.step_overshoot < 1e-6);
        // Off B + 2C = 1 a cubic still sums to 1 (any B, C); a Gaussian does not.
        let g = facts(&Filter::Gaussian { sigma: 0.3 });
        assert!(g.partition_error > 1e-3, "{g:?}");
    }

    #[test]
    fn the_box_response_is_a_sinc() {
        // |sinc(f)| at f = 0.5: 2/π.
        let v = frequency_response(&Filter::Box, 0.5);
        assert!((v - 2.0 / std::f64::consts::PI).abs() < 3e-3, "{v}");
        assert!((frequency_response(&Filter::MITCHELL, 0.0) - 1.0).abs() < 1e-12);
    }
}
