//! Reading and writing files, and converting between stored values and the
//! working image (docs/theory.md, "Light, alpha and files": 8/16-bit files
//! hold sRGB-encoded values, f32 TIFF and EXR hold linear values).

use std::io::BufWriter;
use std::path::{Path, PathBuf};

use image::{DynamicImage, ImageDecoder, ImageReader};

mod convert;
pub mod icc;
mod jpeg;
mod layout;
mod pnm;
mod tiff;
mod webp;

pub use crate::pixel::from_stored_bytes;
pub use crate::pixel::{working_is_linear, Channels, Depth, Layout, Light};
pub use crate::plan::{shrink_for, SHRINK_DENOMINATORS};
pub use crate::profile::{Colour, ProfileMode};
pub use convert::{from_working, to_working};
pub use layout::{
    is_image_name, output_extension_list, OutDepth, OutFormat, PnmKind, AVIF_NOTE, INPUT_EXTENSIONS, OUTPUT_EXTENSIONS,
    UNSUPPORTED_IMAGE_EXTENSIONS,
};

/// Largest input area the decoder accepts (a decompression-bomb guard).
pub const MAX_INPUT_PIXELS: u64 = 1 << 29;
/// Largest input width or height.
pub const MAX_INPUT_DIMENSION: u32 = 1 << 20;
/// Largest single allocation the decoder may make.
pub const MAX_DECODE_ALLOC: u64 = 8 << 30;
/// JPEG quality used when none is given.
pub const DEFAULT_JPEG_QUALITY: u8 = 90;

/// How hard the PNG encoder compresses (`--png-compression`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum PngCompression {
    /// The fastest deflate (the default: a few per cent larger files, many
    /// times quicker to write; docs/performance.md, "Codecs").
    #[default]
    Fast,
    /// zlib's usual level 6, as libvips and Pillow write by default.
    Default,
    /// The smallest files, slowest.
    Best,
}

/// What the encoders are asked for besides the format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Encoding {
    /// JPEG and lossy WebP quality, 1 to 100.
    pub quality: u8,
    /// PNG compression.
    pub png: PngCompression,
    /// WebP without loss (else lossy at `quality`).
    pub lossless: bool,
}

impl Default for Encoding {
    fn default() -> Encoding {
        Encoding { quality: DEFAULT_JPEG_QUALITY, png: PngCompression::Fast, lossless: false }
    }
}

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
    #[error("{path}: {reason}")]
    UnsupportedOutput {
        /// The file.
        path: PathBuf,
        /// Which extensions are written, or why this one is not.
        reason: String,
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

/// Reads an image, applying EXIF orientation, under the decoder limits.
pub fn load(path: &Path) -> Result<DynamicImage, ImageIoError> {
    load_noted(path).map(|(img, _)| img)
}

/// [`load`], with a note for the user where the file held more than was
/// read (an animated GIF's later frames).
pub fn load_noted(path: &Path) -> Result<(DynamicImage, Option<String>), ImageIoError> {
    load_shrunk(path, &|_| 1).map(|l| (l.image, l.note))
}

/// A decoded image and what the decoder did to it.
#[derive(Debug)]
pub struct Loaded {
    /// The pixels, oriented.
    pub image: DynamicImage,
    /// A note for the user where the file held more than was read.
    pub note: Option<String>,
    /// The oriented size of the stored image, before any shrink.
    pub full: (usize, usize),
    /// The IDCT scale it was decoded at: 1 (full size), 2, 4 or 8.
    pub shrink: u32,
    /// Its colours, from its profile or colour chunks (sRGB where untagged).
    pub colour: Colour,
    /// A warning naming the file where its profile could not be used (it
    /// is then read as sRGB).
    pub colour_warning: Option<String>,
}

/// The colours `tag` describes for `img`, or sRGB with a warning naming
/// `path` where the profile is broken (`Err`: already found so by its
/// container) or does not fit the pixels.
fn colour_of(tag: Result<Option<icc::Tag>, String>, img: &DynamicImage, path: &Path) -> (Colour, Option<String>) {
    // A profile is untrusted input to a third-party parser: a panic there
    // is one more broken profile, never a failed batch.
    let parsed = tag.and_then(|tag| match tag {
        None => Ok(Colour::srgb()),
        Some(tag) => std::panic::catch_unwind(|| Colour::from_tag(&tag, Layout::of(img)))
            .unwrap_or_else(|_| Err("its ICC profile could not be parsed".into())),
    });
    match parsed {
        Ok(c) => (c, None),
        Err(reason) => (Colour::srgb(), Some(format!("{}: {reason}; read as sRGB", path.display()))),
    }
}

/// A CMYK JPEG with a CMYK profile, converted through it to sRGB
/// (docs/theory.md, "Colour profiles"): `None` leaves other files, and
/// CMYK without a profile, to the image crate (which converts naively).
/// A profile that gives no transform is a warning, and the naive
/// conversion.
fn cmyk_jpeg(bytes: &[u8], path: &Path, allow: &dyn Fn((usize, usize)) -> u32) -> Option<Result<Loaded, ImageIoError>> {
    let icc = icc::jpeg_profile(bytes).ok().flatten().filter(|p| p.get(16..20) == Some(b"CMYK"))?;
    let decoded = match jpeg::decode_cmyk(bytes, allow)? {
        Ok(d) => d,
        Err(reason) => return Some(Err(ImageIoError::Decode { path: path.to_path_buf(), reason })),
    };
    let converted = std::panic::catch_unwind(|| crate::profile::cmyk_to_srgb(&icc, &decoded.cmyk, decoded.size))
        .unwrap_or_else(|_| Err("its CMYK profile could not be parsed".into()));
    let (image, note, warning) = match converted {
        Ok((image, name)) => {
            (image, Some(format!("CMYK converted to sRGB through its profile ({name}), relative colorimetric")), None)
        }
        Err(reason) => (
            naive_cmyk(&decoded.cmyk, decoded.size),
            None,
            Some(format!("{}: {reason}; converted without it", path.display())),
        ),
    };
    let mut image = image;
    image.apply_orientation(decoded.orientation);
    Some(Ok(Loaded {
        image,
        note,
        full: decoded.full,
        shrink: decoded.shrink,
        colour: Colour::srgb(),
        colour_warning: warning,
    }))
}

/// CMYK ink amounts to sRGB without a profile: (1 − C)(1 − K) and its
/// like, as the image crate and browsers convert untagged CMYK.
fn naive_cmyk(cmyk: &[u8], (w, h): (usize, usize)) -> DynamicImage {
    let rgb = cmyk
        .chunks_exact(4)
        .flat_map(|p| {
            let k = 255 - u16::from(p[3]);
            [0, 1, 2].map(|c| ((255 - u16::from(p[c])) * k / 255) as u8)
        })
        .collect();
    DynamicImage::ImageRgb8(
        image::RgbImage::from_raw(w as u32, h as u32, rgb).expect("four samples a pixel in, three out"),
    )
}

/// [`load_noted`], letting a JPEG decode at 1/2, 1/4 or 1/8 scale in its
/// IDCT (shrink-on-load): `allow` maps the oriented full size to the
/// largest denominator the job allows ([`shrink_for`]; 1 decodes exactly).
pub fn load_shrunk(path: &Path, allow: &dyn Fn((usize, usize)) -> u32) -> Result<Loaded, ImageIoError> {
    let bytes = std::fs::read(path).map_err(|source| ImageIoError::Read { path: path.to_path_buf(), source })?;
    load_bytes(bytes, path, allow)
}

/// What standard input is called in messages.
pub const STDIN_NAME: &str = "standard input";
/// What standard output is called in messages.
pub const STDOUT_NAME: &str = "standard output";

/// Reads an image from standard input (`-` on the command line); the
/// format is found from its bytes. `allow` is [`load_shrunk`]'s.
pub fn load_stdin(allow: &dyn Fn((usize, usize)) -> u32) -> Result<Loaded, ImageIoError> {
    use std::io::Read;
    let path = Path::new(STDIN_NAME);
    let mut bytes = Vec::new();
    std::io::stdin()
        .lock()
        .read_to_end(&mut bytes)
        .map_err(|source| ImageIoError::Read { path: path.to_path_buf(), source })?;
    load_bytes(bytes, path, allow)
}

/// [`load_shrunk`] of a whole file's bytes, already in memory; `path`
/// names it in messages (and its extension names a format that has no
/// signature).
pub fn load_bytes(bytes: Vec<u8>, path: &Path, allow: &dyn Fn((usize, usize)) -> u32) -> Result<Loaded, ImageIoError> {
    // Some decoders end their messages with a newline: errors are one line.
    let decode_err = |e: image::ImageError| ImageIoError::Decode {
        path: path.to_path_buf(),
        reason: e.to_string().trim_end().into(),
    };
    if bytes.is_empty() {
        return Err(ImageIoError::Decode { path: path.to_path_buf(), reason: "empty file".into() });
    }
    let mut reader = ImageReader::new(std::io::Cursor::new(&bytes[..]))
        .with_guessed_format()
        .map_err(|source| ImageIoError::Read { path: path.to_path_buf(), source })?;
    if reader.format().is_none() {
        // TGA has no signature: its extension names it.
        if let Ok(f) = image::ImageFormat::from_path(path) {
            reader.set_format(f);
        }
    }
    if reader.format() == Some(image::ImageFormat::Avif) {
        return Err(ImageIoError::Decode { path: path.to_path_buf(), reason: AVIF_NOTE.into() });
    }
    if reader.format() == Some(image::ImageFormat::Jpeg) && !jpeg_is_complete(&bytes) {
        // The JPEG decoder pads a truncated scan with grey instead of failing.
        return Err(ImageIoError::Decode {
            path: path.to_path_buf(),
            reason: "truncated JPEG (no end-of-image marker after the last scan)".into(),
        });
    }
    if reader.format() == Some(image::ImageFormat::Jpeg) {
        if let Some(loaded) = cmyk_jpeg(&bytes, path, allow) {
            return loaded;
        }
    }
    if reader.format() == Some(image::ImageFormat::Jpeg) {
        // libjpeg-turbo, at the scale the job allows; a file it refuses
        // (a warning it treats as an error) gets the image crate's try.
        if let Some(Ok((image, full, shrink))) = jpeg::decode(&bytes, allow) {
            let tag = icc::jpeg_profile(&bytes).map(|p| p.map(icc::Tag::Icc));
            let (colour, colour_warning) = colour_of(tag, &image, path);
            return Ok(Loaded { image, note: None, full, shrink, colour, colour_warning });
        }
    }
    if reader.format() == Some(image::ImageFormat::Tiff) {
        // Float samples in layouts the image crate does not read (one or
        // two samples, 16-bit float).
        if let Some(r) = tiff::read_float(&bytes) {
            let image = r.map_err(|reason| ImageIoError::Decode { path: path.to_path_buf(), reason })?;
            let full = (image.width() as usize, image.height() as usize);
            let (colour, colour_warning) = colour_of(Ok(icc::tiff_tag(&bytes)), &image, path);
            return Ok(Loaded { image, note: None, full, shrink: 1, colour, colour_warning });
        }
    }
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_INPUT_DIMENSION);
    limits.max_image_height = Some(MAX_INPUT_DIMENSION);
    limits.max_alloc = Some(MAX_DECODE_ALLOC);
    let reader_format = reader.format();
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
    let tag = match reader_format {
        Some(image::ImageFormat::Png) => icc::png_tag(&bytes, decoder.icc_profile().ok().flatten()),
        Some(image::ImageFormat::Tiff) => icc::tiff_tag(&bytes),
        _ => icc::decoder_tag(&mut decoder),
    };
    let mut img = DynamicImage::from_decoder(decoder).map_err(decode_err)?;
    img.apply_orientation(orientation);
    let note = (reader_format == Some(image::ImageFormat::Gif) && gif_frames(&bytes) > 1)
        .then(|| format!("{}: animated GIF; only the first frame is read", path.display()));
    let full = (img.width() as usize, img.height() as usize);
    let image = normalise(img);
    let (colour, colour_warning) = colour_of(Ok(tag), &image, path);
    Ok(Loaded { image, note, full, shrink: 1, colour, colour_warning })
}

/// How many image descriptors a GIF holds, counted by walking its blocks
/// (nothing is decompressed); stops at two, or where the stream breaks.
fn gif_frames(bytes: &[u8]) -> usize {
    // Sub-blocks: a length byte, that many bytes, until a zero length.
    let skip_sub_blocks = |mut i: usize| {
        while let Some(&n) = bytes.get(i) {
            i += 1 + usize::from(n);
            if n == 0 {
                return Some(i);
            }
        }
        None
    };
    // The header (6 bytes) and the logical screen descriptor (7), then the
    // global colour table if its flag is set.
    let Some(&flags) = bytes.get(10) else { return 0 };
    let table = |flags: u8| if flags & 0x80 != 0 { 3 << ((flags & 7) + 1) } else { 0 };
    let mut i = 13 + table(flags);
    let mut frames = 0;
    while frames < 2 {
        match bytes.get(i) {
            // An extension: its label, then sub-blocks.
            Some(0x21) => match skip_sub_blocks(i + 2) {
                Some(next) => i = next,
                None => break,
            },
            // An image: the descriptor (10 bytes), its colour table, the LZW
            // code size, then sub-blocks.
            Some(0x2C) => {
                frames += 1;
                let Some(&local) = bytes.get(i + 9) else { break };
                match skip_sub_blocks(i + 10 + table(local) + 1) {
                    Some(next) => i = next,
                    None => break,
                }
            }
            _ => break,
        }
    }
    frames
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

/// Encodes `img` in `format` into `out`.
///
/// `icc` is the colour profile to embed, for a format that holds one
/// ([`OutFormat::holds_profile`]; the others are written without it).
pub fn encode<W: std::io::Write + std::io::Seek>(
    img: &DynamicImage,
    format: OutFormat,
    encoding: Encoding,
    icc: Option<&[u8]>,
    out: &mut W,
) -> Result<(), String> {
    use image::ImageEncoder;
    let to = |f: image::ImageFormat, out: &mut W| img.write_to(out, f).map_err(|e| e.to_string());
    let quality = encoding.quality;
    let tagged = |enc: &mut dyn ImageEncoder| -> Result<(), String> {
        match icc {
            Some(p) => enc.set_icc_profile(p.to_vec()).map_err(|e| e.to_string()),
            None => Ok(()),
        }
    };
    match format {
        OutFormat::Png => {
            use image::codecs::png::{CompressionType, FilterType, PngEncoder};
            let (c, f) = match encoding.png {
                PngCompression::Fast => (CompressionType::Fast, FilterType::Adaptive),
                PngCompression::Default => (CompressionType::Default, FilterType::Adaptive),
                PngCompression::Best => (CompressionType::Best, FilterType::Adaptive),
            };
            let mut enc = PngEncoder::new_with_quality(out, c, f);
            tagged(&mut enc)?;
            img.write_with_encoder(enc).map_err(|e| e.to_string())
        }
        OutFormat::Jpeg => match jpeg::encode(img, quality) {
            Some(bytes) => {
                let bytes = bytes?;
                let bytes = match icc {
                    Some(p) => icc::with_jpeg_profile(&bytes, p)?,
                    None => bytes,
                };
                out.write_all(&bytes).map_err(|e| e.to_string())
            }
            None => {
                let mut enc = image::codecs::jpeg::JpegEncoder::new_with_quality(out, quality);
                tagged(&mut enc)?;
                img.write_with_encoder(enc).map_err(|e| e.to_string())
            }
        },
        OutFormat::Tiff => tiff::write(img, icc, out),
        OutFormat::Exr => to(image::ImageFormat::OpenExr, out),
        OutFormat::Webp => {
            let bytes = webp::encode(img, encoding.quality, encoding.lossless, icc)?;
            out.write_all(&bytes).map_err(|e| e.to_string())
        }
        OutFormat::Bmp => to(image::ImageFormat::Bmp, out),
        OutFormat::Pnm(kind) => pnm::write(img, kind, out).map_err(|e| e.to_string()),
        OutFormat::Qoi => to(image::ImageFormat::Qoi, out),
    }
}

/// Writes `img` to standard output (`-o -`), whole: encoded in memory
/// first, since some encoders seek.
pub fn save_stdout(
    img: &DynamicImage,
    format: OutFormat,
    encoding: Encoding,
    icc: Option<&[u8]>,
) -> Result<(), ImageIoError> {
    use std::io::Write;
    let werr = |reason: String| ImageIoError::Write { path: PathBuf::from(STDOUT_NAME), reason };
    let mut buf = std::io::Cursor::new(Vec::new());
    encode(img, format, encoding, icc, &mut buf).map_err(werr)?;
    let mut stdout = std::io::stdout().lock();
    stdout.write_all(buf.get_ref()).and_then(|()| stdout.flush()).map_err(|e| werr(e.to_string()))
}

/// Writes `img` to `path` atomically: the bytes go to a temporary file in
/// the same directory, which is renamed over `path` only once complete, so
/// a failure or a kill never leaves a partial output.
pub fn save(
    img: &DynamicImage,
    path: &Path,
    format: OutFormat,
    encoding: Encoding,
    icc: Option<&[u8]>,
) -> Result<(), ImageIoError> {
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
        encode(img, format, encoding, icc, &mut out)?;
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

#[cfg(test)]
mod tests {
    use super::gif_frames;

    fn gif(frames: usize) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut enc = image::codecs::gif::GifEncoder::new(&mut out);
            for k in 0..frames {
                let img =
                    image::RgbaImage::from_fn(9, 7, |x, y| image::Rgba([(x * 20) as u8, (y * 30) as u8, k as u8, 255]));
                enc.encode_frame(image::Frame::new(img)).unwrap();
            }
        }
        out
    }

    #[test]
    fn gif_frames_are_counted_without_decoding() {
        assert_eq!(gif_frames(&gif(1)), 1);
        assert_eq!(gif_frames(&gif(3)), 2, "counting stops at two");
        let two = gif(2);
        assert_eq!(gif_frames(&two[..two.len() / 2]), 1, "a broken stream counts what it holds");
        assert_eq!(gif_frames(b"GIF89a"), 0);
    }
}
