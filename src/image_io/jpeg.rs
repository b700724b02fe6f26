//! JPEG through libjpeg-turbo (the `turbojpeg` feature, on by default): the
//! fastest decoder and encoder measured here (docs/performance.md, "Codecs"),
//! and the one whose IDCT decodes at 1/2, 1/4 or 1/8 scale
//! (shrink-on-load). Without the feature, the image crate's codecs serve,
//! at full size.

use image::DynamicImage;

#[cfg(feature = "turbojpeg")]
use crate::plan::SHRINK_DENOMINATORS;

/// A decoded JPEG: the pixels, the oriented full size, the IDCT scale.
pub(super) type Decoded = (DynamicImage, (usize, usize), u32);

/// A pixel size.
#[cfg(feature = "turbojpeg")]
type Size = (usize, usize);

/// The marker segments before a JPEG's first scan, as (marker, body):
/// what the headers say (Exif, ICC profile) without decoding. Stops at the
/// first scan, or where the stream breaks.
pub(super) fn segments(bytes: &[u8]) -> impl Iterator<Item = (u8, &[u8])> {
    let mut i = if bytes.get(..2) == Some(&[0xFF, 0xD8]) { 2 } else { bytes.len() };
    std::iter::from_fn(move || {
        while i + 4 <= bytes.len() {
            if bytes[i] != 0xFF {
                return None;
            }
            let marker = bytes[i + 1];
            if marker == 0xFF {
                i += 1; // fill byte
                continue;
            }
            if marker == 0xDA || marker == 0xD9 {
                return None; // the scan starts
            }
            let len = usize::from(u16::from_be_bytes([bytes[i + 2], bytes[i + 3]]));
            let body = bytes.get(i + 4..i + 2 + len.max(2))?;
            i += 2 + len;
            return Some((marker, body));
        }
        None
    })
}

/// The orientation an Exif APP1 segment gives (none: no rotation). Only
/// libjpeg-turbo's path needs it; the image crate's decoder reads the
/// orientation itself.
#[cfg_attr(not(feature = "turbojpeg"), allow(dead_code))]
pub(super) fn orientation(bytes: &[u8]) -> image::metadata::Orientation {
    segments(bytes)
        .filter(|(marker, _)| *marker == 0xE1)
        .filter_map(|(_, body)| body.strip_prefix(b"Exif\0\0"))
        .find_map(image::metadata::Orientation::from_exif_chunk)
        .unwrap_or(image::metadata::Orientation::NoTransforms)
}

#[cfg(feature = "turbojpeg")]
mod turbo {
    use std::cell::RefCell;

    use image::DynamicImage;

    thread_local! {
        static DECOMPRESSOR: RefCell<Option<turbojpeg::Decompressor>> = const { RefCell::new(None) };
        static COMPRESSOR: RefCell<Option<turbojpeg::Compressor>> = const { RefCell::new(None) };
    }

    /// The stored size of a JPEG, and whether libjpeg-turbo decodes it to
    /// grey or RGB (CMYK and YCCK go to the image crate, which converts).
    pub fn header(bytes: &[u8]) -> Result<Option<(super::Size, bool)>, String> {
        let h = turbojpeg::read_header(bytes).map_err(|e| e.to_string())?;
        let grey = match h.colorspace {
            turbojpeg::Colorspace::Gray => true,
            turbojpeg::Colorspace::RGB | turbojpeg::Colorspace::YCbCr => false,
            _ => return Ok(None),
        };
        Ok(Some(((h.width, h.height), grey)))
    }

    /// Decodes at 1/`denom` scale (one of [`super::SHRINK_DENOMINATORS`]),
    /// grey as grey: `(w, h)` is the stored size.
    pub fn decode(bytes: &[u8], (w, h): (usize, usize), grey: bool, denom: u32) -> Result<DynamicImage, String> {
        let format = if grey { turbojpeg::PixelFormat::GRAY } else { turbojpeg::PixelFormat::RGB };
        let (pixels, (sw, sh)) = decompress(bytes, (w, h), format, denom)?;
        let (w32, h32) = (sw as u32, sh as u32);
        let sized = "the buffer holds the scaled size";
        Ok(if grey {
            DynamicImage::ImageLuma8(image::GrayImage::from_raw(w32, h32, pixels).expect(sized))
        } else {
            DynamicImage::ImageRgb8(image::RgbImage::from_raw(w32, h32, pixels).expect(sized))
        })
    }

    /// Whether a JPEG holds CMYK (or YCCK, which decodes to CMYK), and its
    /// stored size.
    pub fn cmyk_size(bytes: &[u8]) -> Option<super::Size> {
        let h = turbojpeg::read_header(bytes).ok()?;
        matches!(h.colorspace, turbojpeg::Colorspace::CMYK | turbojpeg::Colorspace::YCCK).then_some((h.width, h.height))
    }

    /// Decodes a JPEG of stored size `(w, h)` at 1/`denom` scale into
    /// `format`'s samples (CMYK as stored: Adobe's files hold them
    /// inverted), with the scaled size.
    pub fn decompress(
        bytes: &[u8],
        (w, h): super::Size,
        format: turbojpeg::PixelFormat,
        denom: u32,
    ) -> Result<(Vec<u8>, super::Size), String> {
        let d = denom as usize;
        let (sw, sh) = (w.div_ceil(d), h.div_ceil(d));
        let ch = format.size();
        let mut pixels = vec![0u8; sw * sh * ch];
        let image = turbojpeg::Image { pixels: &mut pixels[..], width: sw, pitch: sw * ch, height: sh, format };
        DECOMPRESSOR.with(|cell| {
            let mut cell = cell.borrow_mut();
            if cell.is_none() {
                *cell = Some(turbojpeg::Decompressor::new().map_err(|e| e.to_string())?);
            }
            cell.as_mut().expect("made above").decompress(bytes, image).map_err(|e| e.to_string())
        })?;
        Ok((pixels, (sw, sh)))
    }

    /// Encodes 8-bit grey or RGB (what [`super::super::OutFormat::Jpeg`]
    /// keeps): chroma at full resolution from quality 90 up, halved on
    /// both axes below it (libvips's rule).
    pub fn encode(img: &DynamicImage, quality: u8) -> Option<Result<Vec<u8>, String>> {
        let (format, ch, subsamp) = match img {
            DynamicImage::ImageLuma8(_) => (turbojpeg::PixelFormat::GRAY, 1, turbojpeg::Subsamp::Gray),
            DynamicImage::ImageRgb8(_) if quality >= 90 => (turbojpeg::PixelFormat::RGB, 3, turbojpeg::Subsamp::None),
            DynamicImage::ImageRgb8(_) => (turbojpeg::PixelFormat::RGB, 3, turbojpeg::Subsamp::Sub2x2),
            _ => return None,
        };
        let (w, h) = (img.width() as usize, img.height() as usize);
        let image = turbojpeg::Image { pixels: img.as_bytes(), width: w, pitch: w * ch, height: h, format };
        Some(COMPRESSOR.with(|cell| {
            let mut cell = cell.borrow_mut();
            if cell.is_none() {
                *cell = Some(turbojpeg::Compressor::new().map_err(|e| e.to_string())?);
            }
            let enc = cell.as_mut().expect("made above");
            enc.set_quality(i32::from(quality.clamp(1, 100)));
            enc.set_subsamp(subsamp);
            enc.compress_to_vec(image).map_err(|e| e.to_string())
        }))
    }
}

/// A JPEG decoded at 1/`denom` scale, where libjpeg-turbo takes it:
/// `allow` maps the oriented full size to the largest denominator the job
/// allows. `None` leaves the file to the image crate (CMYK, or the
/// feature off), which decodes at full size. `Some(Err)` is a file
/// libjpeg-turbo refuses.
pub(super) fn decode(bytes: &[u8], allow: &dyn Fn((usize, usize)) -> u32) -> Option<Result<Decoded, String>> {
    #[cfg(feature = "turbojpeg")]
    {
        let (size, grey) = match turbo::header(bytes) {
            Ok(Some(h)) => h,
            Ok(None) => return None,
            Err(e) => return Some(Err(e)),
        };
        let (o, full, denom) = match scaling(bytes, size, allow) {
            Ok(s) => s,
            Err(e) => return Some(Err(e)),
        };
        Some(turbo::decode(bytes, size, grey, denom).map(|mut img| {
            img.apply_orientation(o);
            (img, full, denom)
        }))
    }
    #[cfg(not(feature = "turbojpeg"))]
    {
        let _ = (bytes, allow);
        None
    }
}

/// A JPEG of stored `size`: its orientation, its oriented full size (an
/// error past the input limit), and the IDCT scale `allow` gives it.
#[cfg(feature = "turbojpeg")]
fn scaling(
    bytes: &[u8],
    size: Size,
    allow: &dyn Fn((usize, usize)) -> u32,
) -> Result<(image::metadata::Orientation, Size, u32), String> {
    let o = orientation(bytes);
    use image::metadata::Orientation as O;
    let swaps = matches!(o, O::Rotate90 | O::Rotate270 | O::Rotate90FlipH | O::Rotate270FlipH);
    let full = if swaps { (size.1, size.0) } else { size };
    if u64::try_from(full.0 * full.1).map_or(true, |n| n > super::MAX_INPUT_PIXELS) {
        return Err(format!("image {}x{} is larger than the limit", full.0, full.1));
    }
    let denom = allow(full).clamp(1, 8);
    Ok((o, full, SHRINK_DENOMINATORS.into_iter().filter(|&d| d <= denom).max().unwrap_or(1)))
}

/// A CMYK JPEG's samples as ink amounts (0 none, 255 full: an Adobe
/// APP14 segment means they are stored inverted, as Photoshop writes
/// them, and libvips and Pillow read them), decoded at the scale `allow`
/// gives (as [`decode`]), with the scaled size, the oriented full size, the
/// scale and the orientation to apply. `None` where the file is not CMYK
/// or the feature is off.
pub(super) fn decode_cmyk(bytes: &[u8], allow: &dyn Fn((usize, usize)) -> u32) -> Option<Result<CmykDecoded, String>> {
    #[cfg(feature = "turbojpeg")]
    {
        let size = turbo::cmyk_size(bytes)?;
        let (o, full, denom) = match scaling(bytes, size, allow) {
            Ok(s) => s,
            Err(e) => return Some(Err(e)),
        };
        let adobe = segments(bytes).any(|(marker, body)| marker == 0xEE && body.starts_with(b"Adobe"));
        Some(turbo::decompress(bytes, size, turbojpeg::PixelFormat::CMYK, denom).map(|(mut cmyk, scaled)| {
            if adobe {
                cmyk.iter_mut().for_each(|v| *v = 255 - *v);
            }
            CmykDecoded { cmyk, size: scaled, full, shrink: denom, orientation: o }
        }))
    }
    #[cfg(not(feature = "turbojpeg"))]
    {
        let _ = (bytes, allow);
        None
    }
}

/// A CMYK JPEG as [`decode_cmyk`] gives it.
pub(super) struct CmykDecoded {
    /// C, M, Y, K per pixel, 0 for no ink.
    pub cmyk: Vec<u8>,
    /// The decoded (scaled, unoriented) size.
    pub size: (usize, usize),
    /// The oriented full size.
    pub full: (usize, usize),
    /// The IDCT scale.
    pub shrink: u32,
    /// What to apply once the pixels are RGB.
    pub orientation: image::metadata::Orientation,
}

/// Encodes grey or RGB 8-bit with libjpeg-turbo; `None` where the feature
/// is off or the layout is another (the image crate's encoder serves).
pub(super) fn encode(img: &DynamicImage, quality: u8) -> Option<Result<Vec<u8>, String>> {
    #[cfg(feature = "turbojpeg")]
    {
        turbo::encode(img, quality)
    }
    #[cfg(not(feature = "turbojpeg"))]
    {
        let _ = (img, quality);
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_is_read_from_the_exif_segment() {
        // APP1 "Exif\0\0" + a little-endian TIFF with one IFD entry:
        // Orientation (0x0112) = 6 (rotate 90).
        let mut tiff = vec![b'I', b'I', 42, 0, 8, 0, 0, 0, 1, 0];
        tiff.extend([0x12, 0x01, 3, 0, 1, 0, 0, 0, 6, 0, 0, 0]);
        tiff.extend([0, 0, 0, 0]);
        let mut app1 = b"Exif\0\0".to_vec();
        app1.extend(&tiff);
        let mut jpeg = vec![0xFF, 0xD8, 0xFF, 0xE1];
        jpeg.extend(((app1.len() + 2) as u16).to_be_bytes());
        jpeg.extend(&app1);
        jpeg.extend([0xFF, 0xDA, 0, 2]);
        assert_eq!(orientation(&jpeg), image::metadata::Orientation::Rotate90);
        assert_eq!(orientation(&jpeg[..6]), image::metadata::Orientation::NoTransforms, "cut short");
        assert_eq!(orientation(b"not a jpeg"), image::metadata::Orientation::NoTransforms);
    }
}
