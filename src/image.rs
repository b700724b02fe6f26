//! The working image: interleaved RGBA in linear light (or stored values with
//! `--light srgb`), premultiplied by alpha while it is filtered.

/// A sample type the resamplers work in: f32 on the GPU path, f64 in the
/// reference.
pub trait Sample: Copy + Default + Send + Sync + PartialOrd + std::fmt::Debug + 'static {
    /// Converts from f64 (rounding for f32, where a finite value past the
    /// range saturates at ±`f32::MAX`: a finite input never filters to an
    /// infinity).
    fn from_f64(v: f64) -> Self;
    /// Converts to f64 (exact).
    fn to_f64(self) -> f64;
}

impl Sample for f32 {
    fn from_f64(v: f64) -> Self {
        let f = v as f32;
        if f.is_infinite() && v.is_finite() {
            f32::MAX.copysign(f)
        } else {
            f
        }
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

impl Sample for f64 {
    fn from_f64(v: f64) -> Self {
        v
    }
    fn to_f64(self) -> f64 {
        self
    }
}

/// An RGBA image, row-major, pixels interleaved as `[r, g, b, a]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Image<T> {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width·height` pixels, row after row.
    pub pixels: Vec<[T; 4]>,
}

impl<T: Sample> Image<T> {
    /// A transparent black image.
    pub fn new(width: usize, height: usize) -> Image<T> {
        Image { width, height, pixels: vec![[T::default(); 4]; width * height] }
    }

    /// Builds an image from a function of (x, y).
    pub fn from_fn(width: usize, height: usize, mut f: impl FnMut(usize, usize) -> [T; 4]) -> Image<T> {
        let mut pixels = Vec::with_capacity(width * height);
        for y in 0..height {
            for x in 0..width {
                pixels.push(f(x, y));
            }
        }
        Image { width, height, pixels }
    }

    /// The pixel at (x, y).
    pub fn get(&self, x: usize, y: usize) -> [T; 4] {
        self.pixels[y * self.width + x]
    }

    /// Converts every sample to another type.
    pub fn convert<U: Sample>(&self) -> Image<U> {
        Image {
            width: self.width,
            height: self.height,
            pixels: self.pixels.iter().map(|p| p.map(|v| U::from_f64(v.to_f64()))).collect(),
        }
    }

    /// True when every alpha is exactly 1: premultiplication is then a no-op
    /// and is skipped.
    pub fn is_opaque(&self) -> bool {
        self.pixels.iter().all(|p| p[3].to_f64() == 1.0)
    }

    /// The first pixel holding a NaN or an infinity, as (x, y).
    pub fn first_nonfinite(&self) -> Option<(usize, usize)> {
        Self::first_nonfinite_in(&self.pixels, self.width)
    }

    /// [`first_nonfinite`](Self::first_nonfinite) of row-major `pixels`,
    /// `width` to a row, for callers that hold the pixels without an image.
    pub fn first_nonfinite_in(pixels: &[[T; 4]], width: usize) -> Option<(usize, usize)> {
        let width = width.max(1);
        pixels.iter().position(|p| p.iter().any(|v| !v.to_f64().is_finite())).map(|i| (i % width, i / width))
    }

    /// Multiplies colour by alpha, so that filtering weighs colour by coverage.
    pub fn premultiply(&mut self) {
        for p in &mut self.pixels {
            let a = p[3].to_f64();
            for c in &mut p[..3] {
                *c = T::from_f64(c.to_f64() * a);
            }
        }
    }

    /// Divides colour by alpha. Where `α < 0.5/255` (below one 8-bit code)
    /// the colour is meaningless and is set to 0 (docs/theory.md, "Light, alpha and files").
    pub fn unpremultiply(&mut self) {
        for p in &mut self.pixels {
            let a = p[3].to_f64();
            for c in &mut p[..3] {
                *c = if a < 0.5 / 255.0 { T::default() } else { T::from_f64(c.to_f64() / a) };
            }
        }
    }
}
