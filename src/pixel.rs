//! What a pixel is: its channels, its sample depth, and which values are
//! filtered. The bottom of the stack: the planner, both backends and the
//! file layer all read these, and this module reads none of them.

use image::DynamicImage;

/// Bits per stored sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Depth {
    /// 8-bit, sRGB-encoded.
    U8,
    /// 16-bit, sRGB-encoded.
    U16,
    /// 32-bit float, linear.
    F32,
}

/// The channels of a stored image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Channels {
    /// Grey.
    L,
    /// Grey and alpha.
    La,
    /// Colour.
    Rgb,
    /// Colour and alpha.
    Rgba,
}

impl Channels {
    /// Whether the layout carries alpha.
    pub fn has_alpha(self) -> bool {
        matches!(self, Channels::La | Channels::Rgba)
    }

    /// Whether the layout is grey.
    pub fn is_grey(self) -> bool {
        matches!(self, Channels::L | Channels::La)
    }

    /// Samples per pixel.
    pub fn count(self) -> usize {
        match self {
            Channels::L => 1,
            Channels::La => 2,
            Channels::Rgb => 3,
            Channels::Rgba => 4,
        }
    }

    pub(crate) fn without_alpha(self) -> Channels {
        match self {
            Channels::La => Channels::L,
            Channels::Rgba => Channels::Rgb,
            c => c,
        }
    }

    pub(crate) fn colour(self) -> Channels {
        match self {
            Channels::L => Channels::Rgb,
            Channels::La => Channels::Rgba,
            c => c,
        }
    }
}

/// How a stored image is laid out; outputs keep the input's layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Layout {
    /// Channels.
    pub channels: Channels,
    /// Sample depth.
    pub depth: Depth,
}

impl Depth {
    /// Bytes per sample.
    pub fn bytes(self) -> usize {
        match self {
            Depth::U8 => 1,
            Depth::U16 => 2,
            Depth::F32 => 4,
        }
    }
}

impl Layout {
    /// Bytes per pixel, as stored.
    pub fn bytes_per_pixel(self) -> usize {
        self.channels.count() * self.depth.bytes()
    }

    /// 8-bit RGBA, the layout of the image path's in-memory benchmark.
    pub const RGBA8: Layout = Layout { channels: Channels::Rgba, depth: Depth::U8 };

    /// The layout of a decoded image. Palette images arrive expanded to
    /// RGB(A) by the decoder; other exotic layouts are converted to RGBA
    /// f32 or 16-bit by [`crate::image_io::normalise`].
    pub fn of(img: &DynamicImage) -> Layout {
        use DynamicImage::*;
        let (channels, depth) = match img {
            ImageLuma8(_) => (Channels::L, Depth::U8),
            ImageLumaA8(_) => (Channels::La, Depth::U8),
            ImageRgb8(_) => (Channels::Rgb, Depth::U8),
            ImageRgba8(_) => (Channels::Rgba, Depth::U8),
            ImageLuma16(_) => (Channels::L, Depth::U16),
            ImageLumaA16(_) => (Channels::La, Depth::U16),
            ImageRgb16(_) => (Channels::Rgb, Depth::U16),
            ImageRgba16(_) => (Channels::Rgba, Depth::U16),
            ImageRgb32F(_) => (Channels::Rgb, Depth::F32),
            ImageRgba32F(_) => (Channels::Rgba, Depth::F32),
            // What `normalise` turns any other layout into.
            _ if img.color().has_alpha() => (Channels::Rgba, Depth::F32),
            _ => (Channels::Rgb, Depth::U16),
        };
        Layout { channels, depth }
    }
}

/// Which values are filtered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Light {
    /// Decode sRGB to linear light first (correct; the default).
    #[default]
    Linear,
    /// Filter the stored values as they are: a photo's sRGB-encoded values
    /// (as most peers do), or the numbers of data that is not light (a
    /// depth map, a mask). Spelled `stored`, or `srgb` as before.
    Stored,
}

/// What the alpha channel of a two- or four-channel image is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum Alpha {
    /// Coverage: colour is filtered premultiplied by it, so that
    /// transparent pixels lend no colour (the default).
    #[default]
    Premultiply,
    /// Not alpha (a flow field, four bands of data): every channel is
    /// filtered alone, the last as its stored value. Spelled `none`.
    Separate,
}

impl Alpha {
    /// The name the CLI and Python use.
    pub fn name(self) -> &'static str {
        match self {
            Alpha::Premultiply => "premultiply",
            Alpha::Separate => "none",
        }
    }

    /// The mode of a name (`separate` is accepted for `none`).
    pub fn from_name(name: &str) -> Option<Alpha> {
        match name.to_ascii_lowercase().as_str() {
            "premultiply" => Some(Alpha::Premultiply),
            "none" | "separate" => Some(Alpha::Separate),
            _ => None,
        }
    }
}

/// Whether the working values of an image of `depth` filtered in `light`
/// are linear (else they are the stored sRGB-encoded values): f32 samples
/// are stored linear, so they are linear whatever `light` says.
pub fn working_is_linear(depth: Depth, light: Light) -> bool {
    depth == Depth::F32 || light == Light::Linear
}

/// A stored image of `layout` from its samples' bytes (native-endian, as
/// [`DynamicImage::as_bytes`] gives them); `None` where the length does
/// not match `w × h`.
pub fn from_stored_bytes(w: u32, h: u32, layout: Layout, bytes: Vec<u8>) -> Option<DynamicImage> {
    use image::ImageBuffer as B;
    use DynamicImage::*;
    if bytes.len() as u64 != u64::from(w) * u64::from(h) * layout.bytes_per_pixel() as u64 {
        return None;
    }
    let u16s = || bytemuck::pod_collect_to_vec::<u8, u16>(&bytes);
    let f32s = || bytemuck::pod_collect_to_vec::<u8, f32>(&bytes);
    Some(match (layout.channels, layout.depth) {
        (Channels::L, Depth::U8) => ImageLuma8(B::from_raw(w, h, bytes)?),
        (Channels::La, Depth::U8) => ImageLumaA8(B::from_raw(w, h, bytes)?),
        (Channels::Rgb, Depth::U8) => ImageRgb8(B::from_raw(w, h, bytes)?),
        (Channels::Rgba, Depth::U8) => ImageRgba8(B::from_raw(w, h, bytes)?),
        (Channels::L, Depth::U16) => ImageLuma16(B::from_raw(w, h, u16s())?),
        (Channels::La, Depth::U16) => ImageLumaA16(B::from_raw(w, h, u16s())?),
        (Channels::Rgb, Depth::U16) => ImageRgb16(B::from_raw(w, h, u16s())?),
        (Channels::Rgba, Depth::U16) => ImageRgba16(B::from_raw(w, h, u16s())?),
        (Channels::Rgb, Depth::F32) => ImageRgb32F(B::from_raw(w, h, f32s())?),
        (Channels::Rgba, Depth::F32) => ImageRgba32F(B::from_raw(w, h, f32s())?),
        // Grey f32 is not a layout nyquist keeps (normalise).
        (Channels::L | Channels::La, Depth::F32) => return None,
    })
}
