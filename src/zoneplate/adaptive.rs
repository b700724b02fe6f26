//! Adaptive sample counts from the plate's analytic local frequency, for
//! jittered sampling (the model below is jitter's; it was checked against
//! measured errors per frequency band to within a few per cent).
//!
//! Model: near a pixel the plate is a plane wave `½ + ½·sin(2πf·x + φ)` of
//! its local frequency f (cycles per pixel). With N = n² jittered samples
//! per cell, one uniform sample per h×h stratum (h = 1/n), the estimate
//! `Σ K·z/N / Σ K/N` errs by about `Σ_strata Var(g) / (N²·(∫K)⁴)` with
//! `g = K(x)K(y)·(z − p)` (the ratio linearised); the stratum variances
//! factor into 1-D interval moments of `K·(z − p)` and of `K`, so
//! [`predicted_mse`] computes this exactly for the plane wave, averaged over
//! φ, for any separable kernel. It assumes the wave runs along x and that
//! every cell the filter reaches has the same N. For the box at low
//! frequency it is `π²f²/(24·N²)`, at high frequency `1/(8N)`; measured
//! errors per frequency band agree within a few per cent. [`spp_map`] then
//! spends samples where they lower the predicted error most (a Lagrangian
//! allocation over square counts up to 64²) until the predicted mean error
//! is `SAFETY·target`.

use super::ZonePlate;
use crate::filter::Filter;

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

/// Expected squared error of the jittered estimate with `n×n` samples per
/// cell for a plane wave of frequency `f` along x (see the module docs).
pub fn predicted_mse(filter: &Filter, f: f64, n: u32) -> f64 {
    use std::f64::consts::PI;
    let (lo, hi) = super::cell_reach(filter.support());
    let h = 1.0 / f64::from(n);
    // Strata boundaries relative to the pixel centre: cells start at c − ½.
    let x0 = lo as f64 - 0.5;
    let m = ((hi - lo + 1) as u32 * n) as usize;
    let (gx, gw) = crate::zoneplate::exact::gauss_legendre(8);
    // Points per stratum grow with the cycles it holds.
    let sub = (f * h * 4.0).ceil().max(1.0) as usize;
    let mean_over = |a: f64, g: &dyn Fn(f64) -> f64| -> f64 {
        let w = h / sub as f64;
        let mut acc = 0.0;
        for p in 0..sub {
            let mid = a + (p as f64 + 0.5) * w;
            for (t, wt) in gx.iter().zip(&gw) {
                acc += wt * 0.5 * w * g(mid + 0.5 * w * t);
            }
        }
        acc / h
    };
    let k = |x: f64| filter.eval(x);
    let (mut b1s, mut b2, mut int_k) = (0.0, 0.0, 0.0);
    for a in 0..m {
        let s = x0 + a as f64 * h;
        let m1 = mean_over(s, &k);
        b1s += m1 * m1;
        b2 += mean_over(s, &|x| k(x) * k(x));
        int_k += m1 * h;
    }
    // The variance is a degree-2 trigonometric polynomial in φ: four
    // equally spaced phases average it exactly.
    let mut total = 0.0;
    for q in 0..4 {
        let phi = PI * 0.5 * f64::from(q);
        let z = |x: f64| 0.5 + 0.5 * (2.0 * PI * f * x + phi).sin();
        let mut p_num = 0.0;
        for a in 0..m {
            let s = x0 + a as f64 * h;
            p_num += mean_over(s, &|x| k(x) * z(x)) * h;
        }
        let p = p_num / int_k;
        let (mut a1s, mut a2) = (0.0, 0.0);
        for a in 0..m {
            let s = x0 + a as f64 * h;
            let m1 = mean_over(s, &|x| k(x) * (z(x) - p));
            a1s += m1 * m1;
            a2 += mean_over(s, &|x| (k(x) * (z(x) - p)).powi(2));
        }
        total += (a2 * b2 - a1s * b1s) / 4.0;
    }
    let nn = f64::from(n * n);
    (total / (nn * nn * int_k.powi(4))).max(0.0)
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
    let budget = (SAFETY * target).powi(2);
    let freq: Vec<f64> = (0..rows * stride)
        .map(|idx| {
            let (x, y) = (idx % stride, idx / stride);
            zp.local_frequency(x as f64 - margin as f64 + 0.5, y as f64 - margin as f64 + 0.5)
        })
        .collect();
    // Cells are grouped into frequency bins; each bin takes its top
    // frequency (a slight overestimate), and the model is tabulated at a
    // few frequencies per bin range and interpolated.
    const BINS: usize = 4096;
    let f_max = freq.iter().copied().fold(0.0, f64::max).max(1e-9);
    let bin_of = |f: f64| ((f / f_max * BINS as f64) as usize).min(BINS - 1);
    let bin_f = |b: usize| (b + 1) as f64 / BINS as f64 * f_max;
    let mut counts = vec![0usize; BINS];
    for y in margin..margin + zp.height {
        for x in margin..margin + zp.width {
            counts[bin_of(freq[y * stride + x])] += 1;
        }
    }
    // The model at TAB frequencies spaced evenly in f^(1/2), for each level.
    const TAB: usize = 40;
    let tab_f: Vec<f64> = (0..=TAB).map(|t| f_max * (t as f64 / TAB as f64).powi(2)).collect();
    let model: Vec<Vec<f64>> = tab_f
        .iter()
        .map(|&f| LEVELS.iter().map(|&n| predicted_mse(filter, f, crate::zoneplate::pattern::isqrt(n))).collect())
        .collect();
    // Linear interpolation in f between table rows, per level.
    let mse_at = |f: f64, level: usize| -> f64 {
        let t = (f / f_max).sqrt() * TAB as f64;
        let i = (t.floor() as usize).min(TAB - 1);
        let u = t - i as f64;
        model[i][level] * (1.0 - u) + model[i + 1][level] * u
    };
    let image_cells = (zp.width * zp.height) as f64;
    let choose = |b: usize, lambda: f64| -> (u32, f64) {
        let f = bin_f(b);
        (0..LEVELS.len())
            .map(|l| (LEVELS[l], mse_at(f, l)))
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
            if hi / lo < 1.0 + 1e-9 {
                break;
            }
            let mid = (lo * hi).sqrt();
            if mean_mse(mid) <= budget {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    } else {
        lo = hi;
    }
    let table: Vec<u32> = (0..BINS).map(|b| choose(b, lo).0).collect();
    let spp = freq.iter().map(|&f| table[bin_of(f)]).collect();
    SppMap { margin, stride, rows, spp }
}
