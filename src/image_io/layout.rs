//! What a stored image is (channels, depth) and what each output format
//! keeps of it: the one table of extensions read and written.

use std::path::Path;

use super::ImageIoError;
use crate::pixel::{Channels, Depth, Layout};

/// The sample depth asked of an output (`--depth`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum OutDepth {
    /// The input's depth where the format holds it, else the nearest the
    /// format holds: what other tools expect to read back.
    #[default]
    Keep,
    /// 8 bits, sRGB-encoded.
    U8,
    /// 16 bits, sRGB-encoded.
    U16,
    /// 32-bit float, linear light.
    F32,
}

impl OutDepth {
    fn name(self) -> &'static str {
        match self {
            OutDepth::Keep => "keep",
            OutDepth::U8 => "8",
            OutDepth::U16 => "16",
            OutDepth::F32 => "f32",
        }
    }
}

/// The Netpbm variants, each named by its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PnmKind {
    /// `.pgm`: grey (P5).
    Pgm,
    /// `.ppm`: colour (P6).
    Ppm,
    /// `.pnm`: P5 for grey, P6 for colour.
    Pnm,
    /// `.pam`: any channels, alpha kept (P7).
    Pam,
}

/// Output file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OutFormat {
    /// PNG, 8- or 16-bit, sRGB-encoded.
    Png,
    /// JPEG, 8-bit, no alpha.
    Jpeg,
    /// TIFF: the input's depth (8 or 16 bits sRGB, or f32 linear tagged
    /// with a linear ICC profile).
    Tiff,
    /// OpenEXR, f32 linear.
    Exr,
    /// WebP, lossless, 8-bit.
    Webp,
    /// BMP, 8-bit.
    Bmp,
    /// Netpbm, 8- or 16-bit.
    Pnm(PnmKind),
    /// QOI, 8-bit colour.
    Qoi,
}

/// Every output extension, lowercase, with its format.
pub const OUTPUT_EXTENSIONS: &[(&str, OutFormat)] = &[
    ("png", OutFormat::Png),
    ("jpg", OutFormat::Jpeg),
    ("jpeg", OutFormat::Jpeg),
    ("tif", OutFormat::Tiff),
    ("tiff", OutFormat::Tiff),
    ("exr", OutFormat::Exr),
    ("webp", OutFormat::Webp),
    ("bmp", OutFormat::Bmp),
    ("pgm", OutFormat::Pnm(PnmKind::Pgm)),
    ("ppm", OutFormat::Pnm(PnmKind::Ppm)),
    ("pnm", OutFormat::Pnm(PnmKind::Pnm)),
    ("pam", OutFormat::Pnm(PnmKind::Pam)),
    ("qoi", OutFormat::Qoi),
];

/// Every input extension the decoders take (GIF: the first frame).
pub const INPUT_EXTENSIONS: &[&str] = &[
    "png", "jpg", "jpeg", "jpe", "jfif", "tif", "tiff", "exr", "webp", "gif", "bmp", "dib", "pbm", "pgm", "ppm", "pnm",
    "pam", "tga", "qoi",
];

/// Image formats nyquist knows but cannot decode: files with these
/// extensions are images that fail, not other files to skip.
pub const UNSUPPORTED_IMAGE_EXTENSIONS: &[&str] = &["avif", "heic", "heif", "jxl", "jp2", "psd", "svg"];

/// Why AVIF is left out, for the messages that meet it.
pub const AVIF_NOTE: &str = "AVIF is not supported: its only pure-Rust encoder (rav1e) adds minutes to every build and decoding needs the C library dav1d (docs/cli.md, \"Formats\")";

fn extension(path: &Path) -> Option<String> {
    path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase)
}

/// Whether `path` is named as an image: an extension nyquist reads, or an
/// image format it knows but cannot read (which then fails with a reason).
pub fn is_image_name(path: &Path) -> bool {
    extension(path)
        .is_some_and(|e| INPUT_EXTENSIONS.contains(&e.as_str()) || UNSUPPORTED_IMAGE_EXTENSIONS.contains(&e.as_str()))
}

/// The extensions written, as a help text lists them (".png .jpg ...").
pub fn output_extension_list() -> String {
    OUTPUT_EXTENSIONS.iter().map(|(e, _)| format!(".{e}")).collect::<Vec<_>>().join(" ")
}

impl OutFormat {
    /// The format an extension (`png`, `JPEG`, ...) names.
    pub fn from_extension(ext: &str) -> Option<OutFormat> {
        let ext = ext.to_ascii_lowercase();
        OUTPUT_EXTENSIONS.iter().find(|(e, _)| *e == ext).map(|&(_, f)| f)
    }

    /// The format's usual extension: the first the table lists for it.
    pub fn extension(self) -> &'static str {
        OUTPUT_EXTENSIONS.iter().find(|(_, f)| *f == self).map_or("png", |(e, _)| *e)
    }

    /// The format named by a path's extension.
    pub fn from_path(path: &Path) -> Result<OutFormat, ImageIoError> {
        let ext = extension(path);
        if let Some(f) = ext.as_deref().and_then(OutFormat::from_extension) {
            return Ok(f);
        }
        let reason = match ext.as_deref() {
            Some("avif") => AVIF_NOTE.to_string(),
            _ => format!("cannot write this format (expected {})", output_extension_list()),
        };
        Err(ImageIoError::UnsupportedOutput { path: path.to_path_buf(), reason })
    }

    /// The format's usual name, for messages.
    pub fn name(self) -> &'static str {
        match self {
            OutFormat::Png => "PNG",
            OutFormat::Jpeg => "JPEG",
            OutFormat::Tiff => "TIFF",
            OutFormat::Exr => "EXR",
            OutFormat::Webp => "WebP",
            OutFormat::Bmp => "BMP",
            OutFormat::Pnm(PnmKind::Pgm) => "PGM",
            OutFormat::Pnm(PnmKind::Ppm) => "PPM",
            OutFormat::Pnm(PnmKind::Pnm) => "PNM",
            OutFormat::Pnm(PnmKind::Pam) => "PAM",
            OutFormat::Qoi => "QOI",
        }
    }

    /// Whether the format carries an ICC profile (as nyquist writes it):
    /// the others are converted to sRGB, which readers assume for them.
    pub fn holds_profile(self) -> bool {
        matches!(self, OutFormat::Png | OutFormat::Jpeg | OutFormat::Tiff | OutFormat::Webp)
    }

    /// The depths the format holds, for `--depth`.
    fn depths(self) -> &'static [OutDepth] {
        match self {
            OutFormat::Png | OutFormat::Pnm(_) => &[OutDepth::U8, OutDepth::U16],
            OutFormat::Tiff => &[OutDepth::U8, OutDepth::U16, OutDepth::F32],
            OutFormat::Exr => &[OutDepth::F32],
            OutFormat::Jpeg | OutFormat::Webp | OutFormat::Bmp | OutFormat::Qoi => &[OutDepth::U8],
        }
    }

    /// Whether the format holds `depth`; the error names what it holds.
    pub fn check_depth(self, depth: OutDepth) -> Result<(), String> {
        let held = self.depths();
        if depth == OutDepth::Keep || held.contains(&depth) {
            return Ok(());
        }
        let names: Vec<&str> = held.iter().map(|d| d.name()).collect();
        Err(format!("{} holds depth {}, not {}", self.name(), names.join(" or "), depth.name()))
    }

    /// The stored layout this format writes for an input of layout `src`
    /// at `depth`; an error names what the format cannot hold.
    pub fn layout_for(self, src: Layout, depth: OutDepth) -> Result<Layout, String> {
        self.check_depth(depth)?;
        let held = self.depths();
        let depth = match depth {
            OutDepth::Keep => {
                let want = match src.depth {
                    Depth::U8 => OutDepth::U8,
                    Depth::U16 => OutDepth::U16,
                    Depth::F32 => OutDepth::F32,
                };
                // The nearest the format holds: 16 bits for a float input
                // to PNG, 8 for anything to JPEG.
                if held.contains(&want) {
                    want
                } else if held.contains(&OutDepth::U16) && want == OutDepth::F32 {
                    OutDepth::U16
                } else {
                    held[0]
                }
            }
            d => d,
        };
        let depth = match depth {
            OutDepth::U16 => Depth::U16,
            OutDepth::F32 => Depth::F32,
            _ => Depth::U8,
        };
        let c = src.channels;
        let channels = match self {
            OutFormat::Png | OutFormat::Webp | OutFormat::Bmp | OutFormat::Pnm(PnmKind::Pam) => c,
            // Grey and alpha becomes RGBA: the image crate's TIFF reader
            // (nyquist's own) takes no two-sample grey.
            OutFormat::Tiff if depth != Depth::F32 && c == Channels::La => Channels::Rgba,
            OutFormat::Tiff if depth != Depth::F32 => c,
            OutFormat::Tiff | OutFormat::Exr | OutFormat::Qoi => c.colour(),
            OutFormat::Jpeg | OutFormat::Pnm(PnmKind::Pnm) => c.without_alpha(),
            OutFormat::Pnm(PnmKind::Ppm) => c.without_alpha().colour(),
            OutFormat::Pnm(PnmKind::Pgm) if c.is_grey() => Channels::L,
            OutFormat::Pnm(PnmKind::Pgm) => {
                return Err("PGM holds grey and this image is colour; write .ppm, .pnm or .pam".into())
            }
        };
        Ok(Layout { channels, depth })
    }
}
