//! Reading and writing files, and converting between stored values and the
//! working image (docs/theory.md, "Light, alpha and files": 8/16-bit PNG and JPEG hold sRGB-encoded
//! values, f32 TIFF and EXR hold linear values).

use std::io::BufWriter;
use std::path::{Path, PathBuf};

use image::{DynamicImage, ImageDecoder, ImageReader};

use crate::color::{decode_lut, linear_to_srgb, quantise, srgb_to_linear};
use crate::image::{Image, Sample};

/// Largest input area the decoder accepts (a decompression-bomb guard).
pub const MAX_INPUT_PIXELS: u64 = 1 << 29;
/// Largest input width or height.
pub const MAX_INPUT_DIMENSION: u32 = 1 << 20;
/// Largest single allocation the decoder may make.
pub const MAX_DECODE_ALLOC: u64 = 8 << 30;
/// JPEG quality used when none is given.
pub const DEFAULT_JPEG_QUALITY: u8 = 90;

/// Errors reading or writing image files.
#[derive(Debug, thiserror::Error)]
pub enum ImageIoError {
    /// The file could not be opened or read.
    #[error("{path}: cannot read: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a supported image, or is corrupt or truncated.
    #[error("{path}: cannot decode: {reason}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
        reason: String,
    },
    /// The image is larger than the decoder limits.
    #[error("{path}: image {width}x{height} is larger than the limit ({MAX_INPUT_DIMENSION} per side, {MAX_INPUT_PIXELS} pixels)")]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
    },
    /// The output extension is not one nyquist writes.
    #[error("{path}: cannot write this format (expected .png, .jpg, .jpeg, .tif, .tiff or .exr)")]
    UnsupportedOutput {
        /// The file.
        path: PathBuf,
    },
    /// Writing failed.
    #[error("{path}: cannot write: {reason}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        reason: String,
    },
}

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
}

/// How a stored image is laid out; outputs keep the input's layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Layout {
    /// Channels.
    pub channels: Channels,
    /// Sample depth.
    pub depth: Depth,
}

impl Layout {
    /// The layout of a decoded image. Palette images arrive expanded to
    /// RGB(A) by the decoder; other exotic layouts are converted to RGBA
    /// f32 or 16-bit by [`normalise`].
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
    /// Filter the stored sRGB-encoded values, as most peers do.
    Srgb,
}

/// Output file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OutFormat {
    /// PNG, 8- or 16-bit, sRGB-encoded.
    Png,
    /// JPEG, 8-bit, no alpha.
    Jpeg,
    /// TIFF, f32 linear.
    Tiff,
    /// OpenEXR, f32 linear.
    Exr,
}

impl OutFormat {
    /// The format named by a path's extension.
    pub fn from_path(path: &Path) -> Result<OutFormat, ImageIoError> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(OutFormat::Png),
            Some("jpg" | "jpeg") => Ok(OutFormat::Jpeg),
            Some("tif" | "tiff") => Ok(OutFormat::Tiff),
            Some("exr") => Ok(OutFormat::Exr),
            _ => Err(ImageIoError::UnsupportedOutput { path: path.to_path_buf() }),
        }
    }

    /// The stored layout this format uses for an input of layout `src`.
    pub fn layout_for(self, src: Layout) -> Layout {
        let no_alpha = |c: Channels| match c {
            Channels::La => Channels::L,
            Channels::Rgba => Channels::Rgb,
            c => c,
        };
        let colour = |c: Channels| match c {
            Channels::L => Channels::Rgb,
            Channels::La => Channels::Rgba,
            c => c,
        };
        match self {
            OutFormat::Png => {
                Layout { channels: src.channels, depth: if src.depth == Depth::U8 { Depth::U8 } else { Depth::U16 } }
            }
            OutFormat::Jpeg => Layout { channels: no_alpha(src.channels), depth: Depth::U8 },
            OutFormat::Tiff | OutFormat::Exr => Layout { channels: colour(src.channels), depth: Depth::F32 },
        }
    }
}

/// Reads an image, applying EXIF orientation, under the decoder limits.
pub fn load(path: &Path) -> Result<DynamicImage, ImageIoError> {
    let decode_err = |e: image::ImageError| ImageIoError::Decode { path: path.to_path_buf(), reason: e.to_string() };
    let bytes = std::fs::read(path).map_err(|source| ImageIoError::Read { path: path.to_path_buf(), source })?;
    if bytes.is_empty() {
        return Err(ImageIoError::Decode { path: path.to_path_buf(), reason: "empty file".into() });
    }
    let reader = ImageReader::new(std::io::Cursor::new(&bytes[..]))
        .with_guessed_format()
        .map_err(|source| ImageIoError::Read { path: path.to_path_buf(), source })?;
    if reader.format() == Some(image::ImageFormat::Jpeg) && !jpeg_is_complete(&bytes) {
        // The JPEG decoder pads a truncated scan with grey instead of failing.
        return Err(ImageIoError::Decode {
            path: path.to_path_buf(),
            reason: "truncated JPEG (no end-of-image marker after the last scan)".into(),
        });
    }
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_INPUT_DIMENSION);
    limits.max_image_height = Some(MAX_INPUT_DIMENSION);
    limits.max_alloc = Some(MAX_DECODE_ALLOC);
    let mut decoder = {
        let mut reader = reader;
        reader.limits(limits);
        reader.into_decoder().map_err(decode_err)?
    };
    let (width, height) = decoder.dimensions();
    if u64::from(width) * u64::from(height) > MAX_INPUT_PIXELS {
        return Err(ImageIoError::TooLarge { path: path.to_path_buf(), width, height });
    }
    if width == 0 || height == 0 {
        return Err(ImageIoError::Decode { path: path.to_path_buf(), reason: "image has no pixels".into() });
    }
    let orientation = decoder.orientation().map_err(decode_err)?;
    let mut img = DynamicImage::from_decoder(decoder).map_err(decode_err)?;
    img.apply_orientation(orientation);
    Ok(normalise(img))
}

/// Whether a JPEG stream ends its last scan: an end-of-image marker
/// (FF D9) must follow the last start-of-scan marker (FF DA). Inside
/// entropy-coded data FF is always stuffed or a restart marker, so FF D9
/// cannot appear by accident; an embedded thumbnail's EOI comes before the
/// main image's scans.
pub fn jpeg_is_complete(bytes: &[u8]) -> bool {
    let last_sos = bytes.windows(2).rposition(|w| w == [0xFF, 0xDA]);
    match last_sos {
        Some(p) => bytes[p..].windows(2).any(|w| w == [0xFF, 0xD9]),
        None => false,
    }
}

/// Converts layouts nyquist does not keep (32F grey, and any future
/// variant) into one it does.
pub fn normalise(img: DynamicImage) -> DynamicImage {
    use DynamicImage::*;
    match img {
        ImageLuma8(_) | ImageLumaA8(_) | ImageRgb8(_) | ImageRgba8(_) | ImageLuma16(_) | ImageLumaA16(_)
        | ImageRgb16(_) | ImageRgba16(_) | ImageRgb32F(_) | ImageRgba32F(_) => img,
        other if other.color().has_alpha() => ImageRgba32F(other.to_rgba32f()),
        other => ImageRgb16(other.to_rgb16()),
    }
}

/// Whether the working values of an image of `depth` filtered in `light`
/// are linear (else they are the stored sRGB-encoded values).
pub fn working_is_linear(depth: Depth, light: Light) -> bool {
    depth == Depth::F32 || light == Light::Linear
}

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
    let ch = match layout.channels {
        Channels::L => 1,
        Channels::La => 2,
        Channels::Rgb => 3,
        Channels::Rgba => 4,
    };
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
    let sized = "buffer length matches its dimensions";
    match layout.depth {
        Depth::U8 => {
            let raw: Vec<u8> = quantised(255.0).into_iter().map(|v| v as u8).collect();
            match layout.channels {
                Channels::L => DynamicImage::ImageLuma8(image::ImageBuffer::from_raw(w, h, raw).expect(sized)),
                Channels::La => DynamicImage::ImageLumaA8(image::ImageBuffer::from_raw(w, h, raw).expect(sized)),
                Channels::Rgb => DynamicImage::ImageRgb8(image::ImageBuffer::from_raw(w, h, raw).expect(sized)),
                Channels::Rgba => DynamicImage::ImageRgba8(image::ImageBuffer::from_raw(w, h, raw).expect(sized)),
            }
        }
        Depth::U16 => {
            let raw: Vec<u16> = quantised(65535.0).into_iter().map(|v| v as u16).collect();
            match layout.channels {
                Channels::L => DynamicImage::ImageLuma16(image::ImageBuffer::from_raw(w, h, raw).expect(sized)),
                Channels::La => DynamicImage::ImageLumaA16(image::ImageBuffer::from_raw(w, h, raw).expect(sized)),
                Channels::Rgb => DynamicImage::ImageRgb16(image::ImageBuffer::from_raw(w, h, raw).expect(sized)),
                Channels::Rgba => DynamicImage::ImageRgba16(image::ImageBuffer::from_raw(w, h, raw).expect(sized)),
            }
        }
        Depth::F32 => {
            let alpha = layout.channels.has_alpha();
            let n = if alpha { 4 } else { 3 };
            let raw: Vec<f32> = img
                .pixels
                .iter()
                .flat_map(|p| (0..n).map(move |c| (p, c)))
                .map(|(p, c)| if c == 3 { p[3].to_f64() as f32 } else { to_linear(p[c].to_f64()) as f32 })
                .collect();
            if alpha {
                DynamicImage::ImageRgba32F(image::ImageBuffer::from_raw(w, h, raw).expect(sized))
            } else {
                DynamicImage::ImageRgb32F(image::ImageBuffer::from_raw(w, h, raw).expect(sized))
            }
        }
    }
}

/// Writes `img` to `path` atomically: the bytes go to a temporary file in
/// the same directory, which is renamed over `path` only once complete, so
/// a failure or a kill never leaves a partial output.
pub fn save(img: &DynamicImage, path: &Path, format: OutFormat, jpeg_quality: u8) -> Result<(), ImageIoError> {
    let werr = |reason: String| ImageIoError::Write { path: path.to_path_buf(), reason };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    path.file_name().ok_or_else(|| werr("not a file name".into()))?;
    // A short name of its own (a long output name plus a suffix could pass
    // the file system's limit), unique per process and call.
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".nyquist-tmp-{}-{n}", std::process::id()));
    let result = (|| -> Result<(), String> {
        let file = std::fs::File::create(&tmp).map_err(|e| e.to_string())?;
        let mut out = BufWriter::new(file);
        match format {
            OutFormat::Png => img.write_to(&mut out, image::ImageFormat::Png).map_err(|e| e.to_string())?,
            OutFormat::Jpeg => {
                let enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, jpeg_quality);
                img.write_with_encoder(enc).map_err(|e| e.to_string())?
            }
            OutFormat::Tiff => img.write_to(&mut out, image::ImageFormat::Tiff).map_err(|e| e.to_string())?,
            OutFormat::Exr => img.write_to(&mut out, image::ImageFormat::OpenExr).map_err(|e| e.to_string())?,
        }
        let file = out.into_inner().map_err(|e| e.to_string())?;
        file.sync_all().map_err(|e| e.to_string())?;
        drop(file);
        std::fs::rename(&tmp, path).map_err(|e| e.to_string())
    })();
    if let Err(reason) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(werr(reason));
    }
    Ok(())
}
