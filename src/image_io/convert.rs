//! Stored values to the working image and back: the transfer function,
//! grey replication and alpha (docs/theory.md, "Light, alpha and files").

use image::DynamicImage;

use super::normalise;
use crate::color::{decode_lut, linear_to_srgb, quantise, srgb_to_linear};
use crate::image::{Image, Sample};
use crate::pixel::{from_stored_bytes, Channels, Depth, Layout, Light};

/// Converts a stored image to the working RGBA image (not premultiplied).
/// Grey is replicated to R, G, B; missing alpha is 1.
pub fn to_working<T: Sample>(img: &DynamicImage, light: Light) -> Image<T> {
    let layout = Layout::of(img);
    let (w, h) = (img.width() as usize, img.height() as usize);
    let linear = light == Light::Linear;
    let lut8 = if linear && layout.depth == Depth::U8 { decode_lut(256) } else { Vec::new() };
    let lut16 = if linear && layout.depth == Depth::U16 { decode_lut(65536) } else { Vec::new() };
    let colour8 = |v: u8| if linear { lut8[v as usize] } else { f64::from(v) / 255.0 };
    let colour16 = |v: u16| if linear { lut16[v as usize] } else { f64::from(v) / 65535.0 };
    let t = T::from_f64;
    use DynamicImage::*;
    match img {
        ImageLuma8(b) => expand(w, h, b.as_raw(), 1, |s| [t(colour8(s[0])); 3], |_| t(1.0)),
        ImageLumaA8(b) => expand(w, h, b.as_raw(), 2, |s| [t(colour8(s[0])); 3], |s| t(f64::from(s[1]) / 255.0)),
        ImageRgb8(b) => expand(w, h, b.as_raw(), 3, |s| [0, 1, 2].map(|i| t(colour8(s[i]))), |_| t(1.0)),
        ImageRgba8(b) => {
            expand(w, h, b.as_raw(), 4, |s| [0, 1, 2].map(|i| t(colour8(s[i]))), |s| t(f64::from(s[3]) / 255.0))
        }
        ImageLuma16(b) => expand(w, h, b.as_raw(), 1, |s| [t(colour16(s[0])); 3], |_| t(1.0)),
        ImageLumaA16(b) => expand(w, h, b.as_raw(), 2, |s| [t(colour16(s[0])); 3], |s| t(f64::from(s[1]) / 65535.0)),
        ImageRgb16(b) => expand(w, h, b.as_raw(), 3, |s| [0, 1, 2].map(|i| t(colour16(s[i]))), |_| t(1.0)),
        ImageRgba16(b) => {
            expand(w, h, b.as_raw(), 4, |s| [0, 1, 2].map(|i| t(colour16(s[i]))), |s| t(f64::from(s[3]) / 65535.0))
        }
        ImageRgb32F(b) => expand(w, h, b.as_raw(), 3, |s| [0, 1, 2].map(|i| t(f64::from(s[i]))), |_| t(1.0)),
        ImageRgba32F(b) => {
            expand(w, h, b.as_raw(), 4, |s| [0, 1, 2].map(|i| t(f64::from(s[i]))), |s| t(f64::from(s[3])))
        }
        other => to_working(&normalise(other.clone()), light),
    }
}

fn expand<S: Copy, T: Sample>(
    w: usize,
    h: usize,
    raw: &[S],
    ch: usize,
    colour: impl Fn(&[S]) -> [T; 3],
    alpha: impl Fn(&[S]) -> T,
) -> Image<T> {
    let pixels = raw
        .chunks_exact(ch)
        .map(|s| {
            let [r, g, b] = colour(s);
            [r, g, b, alpha(s)]
        })
        .collect();
    Image { width: w, height: h, pixels }
}

/// Converts a working image (not premultiplied) back to stored values in
/// `layout`. `linear` says whether the working values are linear light.
/// Integer outputs are sRGB-encoded, clamped and rounded to nearest (ties
/// away from zero); float outputs are linear and unclamped.
pub fn from_working<T: Sample>(img: &Image<T>, layout: Layout, linear: bool) -> DynamicImage {
    let (w, h) = (img.width as u32, img.height as u32);
    let encode = |v: f64| if linear { linear_to_srgb(v) } else { v };
    let to_linear = |v: f64| if linear { v } else { srgb_to_linear(v) };
    let grey = |p: &[T; 4]| p[0].to_f64();
    let ch = layout.channels.count();
    let is_alpha = |c: usize| (ch == 2 && c == 1) || (ch == 4 && c == 3);
    // The working value behind channel `c` of the stored pixel.
    let sample = |p: &[T; 4], c: usize| -> f64 {
        if is_alpha(c) {
            p[3].to_f64()
        } else if ch <= 2 {
            grey(p)
        } else {
            p[c].to_f64()
        }
    };
    // Integer samples, sRGB-encoded (alpha stays linear) and quantised.
    let quantised = |max: f64| -> Vec<u32> {
        img.pixels
            .iter()
            .flat_map(|p| (0..ch).map(move |c| (p, c)))
            .map(|(p, c)| {
                let v = sample(p, c);
                quantise(if is_alpha(c) { v } else { encode(v) }, max)
            })
            .collect()
    };
    let (bytes, stored): (Vec<u8>, Layout) = match layout.depth {
        Depth::U8 => (quantised(255.0).into_iter().map(|v| v as u8).collect(), layout),
        Depth::U16 => (quantised(65535.0).into_iter().flat_map(|v| (v as u16).to_ne_bytes()).collect(), layout),
        Depth::F32 => {
            // Float layouts are colour (no grey f32 is kept).
            let alpha = layout.channels.has_alpha();
            let n = if alpha { 4 } else { 3 };
            let bytes = img
                .pixels
                .iter()
                .flat_map(|p| (0..n).map(move |c| (p, c)))
                .map(|(p, c)| f32::from_f64(if c == 3 { p[3].to_f64() } else { to_linear(p[c].to_f64()) }))
                .flat_map(f32::to_ne_bytes)
                .collect();
            (bytes, Layout { channels: if alpha { Channels::Rgba } else { Channels::Rgb }, depth: Depth::F32 })
        }
    };
    from_stored_bytes(w, h, stored, bytes).expect("buffer length matches its dimensions")
}
