//! Adaptive sample counts from the plate's analytic local frequency, for
//! jittered sampling (the model below is jitter's; it was checked against
//! measured errors per frequency band to within a few per cent).
//!
//! Model: a cell whose signal has local frequency f (cycles per pixel),
//! split into N strata of width h = 1/√N, sees within each stratum the
//! variance of a sinusoid of amplitude ½ over an interval of f·h cycles,
//! `v = ⅛·(1 − sinc²(f·h))`. A pixel averages the N samples of each of the
//! cells its filter covers, so its mean squared error is about
//! `v / (N · n_eff)`, with `n_eff = (∫K)² / ∫K²` cells' worth of samples
//! (1 for the box). Each cell gets the smallest level of
//! [`LEVELS`] whose predicted error is below `SAFETY · target`: smooth
//! centres need one sample, corners past Nyquist need thousands.

use super::ZonePlate;
use crate::filter::{sinc, Filter};

/// Sample counts a cell may get: every square up to 64², so that every
/// pattern stratifies.
pub const LEVELS: [u32; 64] = {
    let mut l = [0u32; 64];
    let mut i = 0;
    while i < 64 {
        l[i] = ((i + 1) * (i + 1)) as u32;
        i += 1;
    }
    l
};

/// Uniform rates the CLI tries first when it measures the uniform cost of
/// an adaptive render's error.
pub const UNIFORM_LADDER: [u32; 7] = [1, 4, 16, 64, 256, 1024, 4096];
/// Predicted error is kept below this fraction of the target.
pub const SAFETY: f64 = 0.9;

/// Per-cell sample counts over the image plus a margin of cells on every
/// side (the filter reaches that far outside).
#[derive(Debug, Clone, PartialEq)]
pub struct SppMap {
    /// Cells left of and above the image that the map covers.
    pub margin: usize,
    /// Cells per map row (`width + 2·margin`).
    pub stride: usize,
    /// Map rows (`height + 2·margin`).
    pub rows: usize,
    /// Sample counts, row-major.
    pub spp: Vec<u32>,
}

impl SppMap {
    /// The count of cell `(cx, cy)` in image coordinates; cells past the
    /// map clamp to its edge.
    pub fn get(&self, cx: i64, cy: i64) -> u32 {
        let m = self.margin as i64;
        let x = (cx + m).clamp(0, self.stride as i64 - 1) as usize;
        let y = (cy + m).clamp(0, self.rows as i64 - 1) as usize;
        self.spp[y * self.stride + x]
    }

    /// Samples taken over the image's own cells.
    pub fn total_in_image(&self, width: usize, height: usize) -> u64 {
        let mut t = 0u64;
        for y in 0..height {
            for x in 0..width {
                t += u64::from(self.get(x as i64, y as i64));
            }
        }
        t
    }
}

/// `∫K² / (∫K)²` in 2-D, i.e. `1/n_eff`, by quadrature.
fn inverse_effective_cells(filter: &Filter) -> f64 {
    let r = filter.support();
    let n = 4096;
    let h = 2.0 * r / f64::from(n);
    let (mut s1, mut s2) = (0.0, 0.0);
    for i in 0..n {
        let k = filter.eval(-r + (f64::from(i) + 0.5) * h);
        s1 += k * h;
        s2 += k * k * h;
    }
    (s2 / (s1 * s1)).powi(2)
}

/// Predicted per-pixel MSE with `n` samples per cell at local frequency `f`.
pub fn predicted_mse(f: f64, n: u32, inv_cells: f64) -> f64 {
    let h = 1.0 / f64::from(n).sqrt();
    let s = sinc(f * h);
    0.125 * (1.0 - s * s) / f64::from(n) * inv_cells
}

/// Builds the map for an RMSE `target`. The allocation minimises the
/// samples subject to the predicted mean squared error over the image being
/// `(SAFETY·target)²`: each cell takes the level minimising
/// `mse(N) + λ·N`, and λ is found by bisection (the classic Lagrangian
/// allocation; it spends samples where they buy the most error).
pub fn spp_map(zp: &ZonePlate, filter: &Filter, target: f64) -> SppMap {
    let margin = filter.support().ceil() as usize + 1;
    let stride = zp.width + 2 * margin;
    let rows = zp.height + 2 * margin;
    let inv_cells = inverse_effective_cells(filter);
    let budget = (SAFETY * target).powi(2);
    let freq: Vec<f64> = (0..rows * stride)
        .map(|idx| {
            let (x, y) = (idx % stride, idx / stride);
            zp.local_frequency(x as f64 - margin as f64 + 0.5, y as f64 - margin as f64 + 0.5)
        })
        .collect();
    // Cells are grouped into frequency bins (each takes its bin's top
    // frequency, a slight overestimate) so that the search is cheap.
    const BINS: usize = 4096;
    let f_max = freq.iter().copied().fold(0.0, f64::max).max(1e-12);
    let bin_of = |f: f64| ((f / f_max * BINS as f64) as usize).min(BINS - 1);
    let bin_f = |b: usize| (b + 1) as f64 / BINS as f64 * f_max;
    let mut counts = vec![0usize; BINS];
    for y in margin..margin + zp.height {
        for x in margin..margin + zp.width {
            counts[bin_of(freq[y * stride + x])] += 1;
        }
    }
    let image_cells = (zp.width * zp.height) as f64;
    let choose = |b: usize, lambda: f64| -> (u32, f64) {
        let f = bin_f(b);
        LEVELS
            .iter()
            .map(|&n| (n, predicted_mse(f, n, inv_cells)))
            .min_by(|a, b| (a.1 + lambda * f64::from(a.0)).total_cmp(&(b.1 + lambda * f64::from(b.0))))
            .expect("LEVELS is not empty")
    };
    let mean_mse = |lambda: f64| -> f64 {
        (0..BINS).filter(|&b| counts[b] > 0).map(|b| choose(b, lambda).1 * counts[b] as f64).sum::<f64>() / image_cells
    };
    // Larger λ: fewer samples, more error. Find the largest λ within budget;
    // if even the densest level misses it, use the densest level.
    let (mut lo, mut hi) = (1e-30f64, 1.0f64);
    if mean_mse(hi) > budget {
        if mean_mse(lo) > budget {
            hi = lo;
        }
        for _ in 0..200 {
            if hi <= lo {
                break;
            }
            let mid = (lo * hi).sqrt();
            if mean_mse(mid) <= budget {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi / lo < 1.0 + 1e-9 {
                break;
            }
        }
    } else {
        lo = hi;
    }
    let table: Vec<u32> = (0..BINS).map(|b| choose(b, lo).0).collect();
    let spp = freq.iter().map(|&f| table[bin_of(f)]).collect();
    SppMap { margin, stride, rows, spp }
}
