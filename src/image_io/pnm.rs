//! Netpbm output: P5 (grey) and P6 (colour) for `.pgm`, `.ppm` and `.pnm`,
//! P7 (PAM, any channels) for `.pam`; 8 or 16 bits, samples big-endian as
//! the format asks. Written here because the image crate writes PAM for
//! every extension.

use std::io::Write;

use image::DynamicImage;

use super::layout::PnmKind;
use crate::pixel::{Channels, Depth, Layout};

/// Writes `img`, already in the layout [`super::OutFormat::layout_for`] chose.
pub(super) fn write(img: &DynamicImage, kind: PnmKind, out: &mut impl Write) -> std::io::Result<()> {
    let layout = Layout::of(img);
    let (w, h) = (img.width(), img.height());
    let maxval = match layout.depth {
        Depth::U8 => 255,
        Depth::U16 => 65535,
        Depth::F32 => return Err(std::io::Error::other("Netpbm holds 8 or 16 bits, not f32")),
    };
    if kind == PnmKind::Pam {
        let tupltype = match layout.channels {
            Channels::L => "GRAYSCALE",
            Channels::La => "GRAYSCALE_ALPHA",
            Channels::Rgb => "RGB",
            Channels::Rgba => "RGB_ALPHA",
        };
        let depth = layout.channels.count();
        write!(out, "P7\nWIDTH {w}\nHEIGHT {h}\nDEPTH {depth}\nMAXVAL {maxval}\nTUPLTYPE {tupltype}\nENDHDR\n")?;
    } else {
        let magic = if layout.channels == Channels::L { "P5" } else { "P6" };
        write!(out, "{magic}\n{w} {h}\n{maxval}\n")?;
    }
    match img {
        DynamicImage::ImageLuma16(b) => write_u16(out, b.as_raw()),
        DynamicImage::ImageLumaA16(b) => write_u16(out, b.as_raw()),
        DynamicImage::ImageRgb16(b) => write_u16(out, b.as_raw()),
        DynamicImage::ImageRgba16(b) => write_u16(out, b.as_raw()),
        other => out.write_all(other.as_bytes()),
    }
}

fn write_u16(out: &mut impl Write, samples: &[u16]) -> std::io::Result<()> {
    let bytes: Vec<u8> = samples.iter().flat_map(|v| v.to_be_bytes()).collect();
    out.write_all(&bytes)
}
