//! Adaptive sample counts from the plate's analytic local frequency.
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

use super::pattern::Pattern;
use super::ZonePlate;
use crate::filter::{sinc, Filter};

/// Sample counts a cell may get (squares, so that every pattern stratifies).
pub const LEVELS: [u32; 7] = [1, 4, 16, 64, 256, 1024, 4096];
/// Predicted error is kept below this fraction of the target.
pub const SAFETY: f64 = 0.7;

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

/// Builds the map for an RMSE `target`.
pub fn spp_map(zp: &ZonePlate, filter: &Filter, _pattern: Pattern, target: f64) -> SppMap {
    let margin = filter.support().ceil() as usize + 1;
    let stride = zp.width + 2 * margin;
    let rows = zp.height + 2 * margin;
    let inv_cells = inverse_effective_cells(filter);
    let budget = (SAFETY * target).powi(2);
    let mut spp = Vec::with_capacity(stride * rows);
    for y in 0..rows {
        for x in 0..stride {
            // The highest frequency in the cell: at its corner farthest out.
            let (cx, cy) = (x as f64 - margin as f64 + 0.5, y as f64 - margin as f64 + 0.5);
            let f = zp.local_frequency(cx, cy) + zp.k * std::f64::consts::FRAC_1_SQRT_2 / std::f64::consts::PI;
            let n = LEVELS
                .iter()
                .copied()
                .find(|&n| predicted_mse(f, n, inv_cells) <= budget)
                .unwrap_or(LEVELS[LEVELS.len() - 1]);
            spp.push(n);
        }
    }
    SppMap { margin, stride, rows, spp }
}
