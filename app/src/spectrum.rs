//! Spectra behind the explorer's spectrum panel: the 2-D DFT of an image,
//! the slice through its centre, and the continuous spectrum of a zone
//! plate's slice, whose copies at every integer frequency sampling adds up.
//!
//! Frequencies are in cycles per pixel of the image they describe;
//! magnitudes are |DFT| with the mean removed (the DC term would dwarf the
//! rest), in the DFT's own units so that a sampled slice and the copies of
//! its continuous spectrum can share an axis.

use std::f64::consts::PI;

use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

use crate::analysis::frequency_responses;
use nyquist::filter::Filter;
use nyquist::zoneplate::exact::fresnel_box;
use nyquist::zoneplate::ZonePlate;

/// The magnitude of a 2-D DFT, zero frequency at `(width/2, height/2)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum2 {
    /// Bins across (the image's width).
    pub width: usize,
    /// Bins down.
    pub height: usize,
    /// `|X|`, row by row, shifted so that the centre bin is DC.
    pub magnitude: Vec<f32>,
}

impl Spectrum2 {
    /// The largest magnitude over the bins whose frequencies lie in
    /// `[fx0, fx1) × [fy0, fy1)` (cycles per pixel, wrapped: the DFT of
    /// samples is periodic), or the nearest bin where the cell holds none:
    /// a display cell shows the spectrum's envelope, not one bin of it.
    pub fn peak_in(&self, (fx0, fx1): (f64, f64), (fy0, fy1): (f64, f64)) -> f32 {
        let bins = |f0: f64, f1: f64, n: usize| -> (i64, i64) {
            let (a, b) = ((f0 * n as f64).ceil() as i64, (f1 * n as f64).ceil() as i64 - 1);
            if b < a {
                let m = (0.5 * (f0 + f1) * n as f64).round() as i64;
                (m, m)
            } else {
                (a, b)
            }
        };
        let (x0, x1) = bins(fx0, fx1, self.width);
        let (y0, y1) = bins(fy0, fy1, self.height);
        let (w, h) = (self.width as i64, self.height as i64);
        let mut peak = 0f32;
        for fy in y0..=y1 {
            let row = (fy + h / 2).rem_euclid(h) as usize * self.width;
            for fx in x0..=x1 {
                peak = peak.max(self.magnitude[row + (fx + w / 2).rem_euclid(w) as usize]);
            }
        }
        peak
    }
}

/// One line of spectrum: `magnitude[i]` at `f0 + i·df` cycles per pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct Slice {
    /// Frequency of the first bin.
    pub f0: f64,
    /// Bin spacing.
    pub df: f64,
    /// `|X|` per bin.
    pub magnitude: Vec<f64>,
    /// Whether the line repeats with period `len·df` (a sampled signal's).
    pub periodic: bool,
}

impl Slice {
    /// The largest magnitude over the bins in `[f0, f1)`, the nearest bin
    /// where there is none, and 0 outside a non-periodic line.
    pub fn peak_in(&self, f0: f64, f1: f64) -> f64 {
        let n = self.magnitude.len() as i64;
        let at = |i: i64| -> f64 {
            if self.periodic {
                self.magnitude[i.rem_euclid(n) as usize]
            } else if (0..n).contains(&i) {
                self.magnitude[i as usize]
            } else {
                0.0
            }
        };
        let (a, b) = (((f0 - self.f0) / self.df).ceil() as i64, ((f1 - self.f0) / self.df).ceil() as i64 - 1);
        if b < a {
            return at((((f0 + f1) / 2.0 - self.f0) / self.df).round() as i64);
        }
        (a..=b).map(at).fold(0.0, f64::max)
    }

    /// [`Self::peak_in`] over `cells` equal cells from `lo` to `hi`.
    pub fn envelope(&self, lo: f64, hi: f64, cells: usize) -> Vec<f64> {
        let step = (hi - lo) / cells as f64;
        (0..cells).map(|i| self.peak_in(lo + i as f64 * step, lo + (i + 1) as f64 * step)).collect()
    }
}

fn fft_rows(planner: &mut FftPlanner<f64>, data: &mut [Complex<f64>], n: usize) {
    let fft = planner.plan_fft_forward(n);
    for row in data.chunks_exact_mut(n) {
        fft.process(row);
    }
}

/// A taper applied before the 2-D DFT.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Window {
    /// None: the image's edges leak along the axes.
    Rectangular,
    /// Flat over the middle 80 % of each side, cosine tapers on the outer
    /// tenths: the edges' leakage goes, and a zone plate's high
    /// frequencies (which live near its edges) stay. A Hann window would
    /// hide the very aliasing the panel is there to show.
    Tukey,
}

impl Window {
    /// The weight of sample `i` of `n`.
    fn weight(self, i: usize, n: usize) -> f64 {
        const TAPER: f64 = 0.1;
        match self {
            Window::Rectangular => 1.0,
            Window::Tukey => {
                let t = (i as f64 + 0.5) / n as f64;
                let edge = t.min(1.0 - t);
                if edge >= TAPER {
                    1.0
                } else {
                    0.5 - 0.5 * (PI * edge / TAPER).cos()
                }
            }
        }
    }
}

/// |DFT| of a `width × height` image (row-major), mean removed, tapered by
/// a separable `window`.
pub fn spectrum_2d(values: &[f32], width: usize, height: usize, window: Window) -> Spectrum2 {
    assert_eq!(values.len(), width * height, "spectrum_2d: {} values for {width}x{height}", values.len());
    let mean = values.iter().map(|&v| f64::from(v)).sum::<f64>() / values.len().max(1) as f64;
    let mut data: Vec<Complex<f64>> = values
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let w = window.weight(i % width, width) * window.weight(i / width, height);
            Complex::new((f64::from(v) - mean) * w, 0.0)
        })
        .collect();
    let mut planner = FftPlanner::new();
    fft_rows(&mut planner, &mut data, width);
    // Columns, gathered into rows: t[x·height + y].
    let mut t: Vec<Complex<f64>> =
        (0..width).flat_map(|x| (0..height).map(move |y| (x, y))).map(|(x, y)| data[y * width + x]).collect();
    fft_rows(&mut planner, &mut t, height);
    let mut magnitude = vec![0f32; data.len()];
    for x in 0..width {
        for y in 0..height {
            let (sx, sy) = ((x + width / 2) % width, (y + height / 2) % height);
            magnitude[sy * width + sx] = t[x * height + y].norm() as f32;
        }
    }
    Spectrum2 { width, height, magnitude }
}

/// The slice of an image's DFT through its centre along x (`fy = 0`), mean
/// removed, unwindowed: by the projection-slice theorem, the 1-D DFT of the
/// image's column sums.
pub fn centre_slice(values: &[f32], width: usize, height: usize) -> Slice {
    assert_eq!(values.len(), width * height, "centre_slice: {} values for {width}x{height}", values.len());
    let mut sums = vec![0f64; width];
    for row in values.chunks_exact(width) {
        for (s, &v) in sums.iter_mut().zip(row) {
            *s += f64::from(v);
        }
    }
    let mean = sums.iter().sum::<f64>() / width as f64;
    let mut data: Vec<Complex<f64>> = sums.iter().map(|&s| Complex::new(s - mean, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(width).process(&mut data);
    let magnitude = (0..width).map(|i| data[(i + width - width / 2) % width].norm()).collect();
    Slice { f0: -((width / 2) as f64) / width as f64, df: 1.0 / width as f64, magnitude, periodic: true }
}

/// Spacing of the pixel filter's response in [`zone_plate_slice`], cycles
/// per pixel.
const RESPONSE_STEP: f64 = 0.005;

/// Most points the continuous slice is sampled at.
const MAX_POINTS: usize = 1 << 21;

/// The continuous spectrum behind [`centre_slice`] of a zone plate rendered
/// with `pixel`: the column integral of `z − ½` over the plate (closed form
/// in y, sampled densely in x), transformed, and multiplied by the pixel
/// filter's response, for `|f| ≤ reach`. Sampling the plate at integer
/// pixels adds up copies of it shifted by every integer; where they overlap,
/// frequencies alias.
pub fn zone_plate_slice(zp: &ZonePlate, pixel: &Filter, reach: f64) -> Slice {
    let (cx, cy) = zp.centre();
    let (sy, cy_int) = fresnel_box(zp.k, -cy, zp.height as f64 - cy);
    // Points per pixel: twice the highest frequency in play (the plate's
    // own and the reach), within the budget.
    let f_top = zp.local_frequency(0.0, cy).max(zp.local_frequency(zp.width as f64, cy)) + reach;
    let per_px = ((2.0 * f_top).ceil() as usize + 2).clamp(8, (MAX_POINTS / zp.width.max(1)).max(2));
    let n = zp.width * per_px;
    let padded = (2 * n).next_power_of_two();
    let h = 1.0 / per_px as f64;
    let mut data = vec![Complex::new(0.0, 0.0); padded];
    for (i, d) in data.iter_mut().take(n).enumerate() {
        let dx = (i as f64 + 0.5) * h - cx;
        let (s, c) = (zp.k * dx * dx).sin_cos();
        // ∫ ½·sin(k(dx² + dy²)) dy over the plate, times the point's width.
        d.re = 0.5 * (s * cy_int + c * sy) * h;
    }
    FftPlanner::new().plan_fft_forward(padded).process(&mut data);
    let df = per_px as f64 / padded as f64;
    let bins = ((reach / df).ceil() as usize).min(padded / 2 - 1);
    // The pixel filter's response is smooth: a grid of RESPONSE_STEP,
    // interpolated, costs a few thousand integrals instead of one per bin.
    let grid = (reach / RESPONSE_STEP).ceil() as usize + 1;
    let response = frequency_responses(pixel, &(0..=grid).map(|i| i as f64 * RESPONSE_STEP).collect::<Vec<_>>());
    let at = |f: f64| {
        let t = f / RESPONSE_STEP;
        let i = (t.floor() as usize).min(grid - 1);
        response[i] + (response[i + 1] - response[i]) * (t - i as f64)
    };
    // Bins −bins..=bins; the plate is real, so |X(−f)| = |X(f)|.
    let magnitude = (0..=2 * bins)
        .map(|j| {
            let i = j.abs_diff(bins);
            data[i].norm() * at(i as f64 * df)
        })
        .collect();
    Slice { f0: -(bins as f64) * df, df, magnitude, periodic: false }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cosine_puts_its_energy_at_its_frequency() {
        let (w, h) = (64, 32);
        let f = 5.0 / 64.0;
        let img: Vec<f32> = (0..w * h).map(|i| (2.0 * PI * f * (i % w) as f64).cos() as f32).collect();
        let s = spectrum_2d(&img, w, h, Window::Rectangular);
        let peak = s.peak_in((f - 0.001, f + 0.001), (-0.001, 0.001));
        assert!((f64::from(peak) / ((w * h) as f64 / 2.0) - 1.0).abs() < 1e-5, "{peak}");
        assert!(s.peak_in((0.2, 0.3), (0.1, 0.2)) < 1e-6);
        // Wrapped: one period on, the same bin.
        assert_eq!(s.peak_in((f + 1.0 - 0.001, f + 1.0 + 0.001), (-0.001, 0.001)), peak);
        let slice = centre_slice(&img, w, h);
        let p = slice.peak_in(-f - 0.001, -f + 0.001);
        assert!((p / ((w * h) as f64 / 2.0) - 1.0).abs() < 1e-5, "{p}");
        assert!(slice.peak_in(0.2, 0.4) < 1e-3);
    }

    #[test]
    fn the_sampled_slice_is_the_sum_of_the_continuous_copies() {
        // A plate whose frequencies stay under 0.3 cycles per pixel: the
        // copies do not overlap, so the sampled slice follows the centre
        // copy, times the pixel filter (box) it was rendered with.
        let zp = ZonePlate::with(256, 256, 0.6 * PI / 256.0, None).unwrap();
        let plane = nyquist::zoneplate::exact::exact_plane(&zp, &Filter::Box, nyquist::zoneplate::exact::Method::Best);
        let values: Vec<f32> = plane.data.iter().map(|&v| v as f32).collect();
        let sampled = centre_slice(&values, 256, 256);
        let continuous = zone_plate_slice(&zp, &Filter::Box, 1.5);
        // Energy per band of 0.04 cycles, at the DFT's own bins m/256.
        let band = |line: &Slice, lo: f64| -> f64 {
            (0..10)
                .map(|j| ((lo * 256.0).round() + j as f64) / 256.0)
                .map(|f| line.peak_in(f - 1e-4, f + 1e-4).powi(2))
                .sum()
        };
        for lo in [0.02, 0.06, 0.1, 0.14, 0.18, 0.22] {
            let (a, b) = (band(&sampled, lo), band(&continuous, lo));
            assert!((a / b - 1.0).abs() < 0.05, "band at {lo}: sampled {a} against continuous {b}");
        }
        let b: Vec<f64> = continuous.envelope(0.02, 0.28, 26);
        // Past the plate's top frequency the continuous spectrum falls away.
        let far = continuous.peak_in(0.5, 1.0);
        assert!(far < 0.05 * b.iter().cloned().fold(0.0, f64::max), "{far}");
    }
}
