//! Band-limited analytic images for the reconstruction scene, defined on
//! the unit square so that one function serves every resolution: pixel
//! `i` of an `n`-pixel side sits at `(i + ½)/n`.

use std::f64::consts::TAU;

use super::scene::SignalName;
use nyquist::image::Image;

/// The signal's value at `(u, v)` in the unit square.
pub fn value(signal: SignalName, u: f64, v: f64) -> f64 {
    match signal {
        // Frequencies (1, 2), (3, −1), (0, 4) cycles per side: at most 4,
        // far below Nyquist for any grid of 16 or more; periodic, so wrap
        // edges make the sampled image exactly periodic too.
        SignalName::Sinusoids => {
            0.5 + 0.2 * (TAU * (u + 2.0 * v) + 0.3).sin()
                + 0.15 * (TAU * (3.0 * u - v) + 1.1).cos()
                + 0.1 * (TAU * 4.0 * v + 0.5).sin()
        }
        // σ = 0.08: about 3e-9 at the edges, so the wrap is smooth to f32.
        SignalName::Gaussian => {
            let (du, dv) = (u - 0.5, v - 0.5);
            (-(du * du + dv * dv) / (2.0 * 0.08 * 0.08)).exp()
        }
    }
}

/// The signal point-sampled at the centres of an `n × n` grid, as an
/// opaque grey image whose values are exact in f32 (the GPU's data).
pub fn sampled(signal: SignalName, n: usize) -> Image<f64> {
    Image::from_fn(n, n, |x, y| {
        let s = f64::from(value(signal, (x as f64 + 0.5) / n as f64, (y as f64 + 0.5) / n as f64) as f32);
        [s, s, s, 1.0]
    })
}

/// RMSE and max abs error of channel 0 of `img` against the signal at its
/// pixel centres.
pub fn error(signal: SignalName, img: &Image<f64>) -> (f64, f64) {
    let (w, h) = (img.width as f64, img.height as f64);
    let mut sq = 0.0;
    let mut max = 0.0f64;
    for y in 0..img.height {
        for x in 0..img.width {
            let want = value(signal, (x as f64 + 0.5) / w, (y as f64 + 0.5) / h);
            let d = img.get(x, y)[0] - want;
            sq += d * d;
            max = max.max(if d.is_nan() { f64::INFINITY } else { d.abs() });
        }
    }
    ((sq / (w * h)).sqrt(), max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinusoids_are_periodic_on_the_unit_square() {
        for (u, v) in [(0.1, 0.7), (0.93, 0.02)] {
            let a = value(SignalName::Sinusoids, u, v);
            assert!((a - value(SignalName::Sinusoids, u + 1.0, v)).abs() < 1e-12);
            assert!((a - value(SignalName::Sinusoids, u, v + 1.0)).abs() < 1e-12);
        }
    }

    #[test]
    fn samples_stay_in_the_unit_range() {
        for s in [SignalName::Sinusoids, SignalName::Gaussian] {
            assert!(sampled(s, 64).pixels.iter().all(|p| (0.0..=1.0).contains(&p[0])));
        }
    }
}
