//! TIFF through the `tiff` crate directly. Output, so that every tag is one
//! that libtiff, Pillow, ImageMagick and libvips know: Deflate compression
//! (its Predictor tag is then a known field), alpha marked as an
//! unassociated extra sample, and f32 tagged linear by an ICC profile.
//! Input of float samples in every layout (one to four samples, 16- or
//! 32-bit), which the image crate reads only as RGB(A) f32.

use std::io::{Seek, Write};

use ::tiff::encoder::compression::DeflateLevel;
use ::tiff::encoder::{colortype, Compression, TiffEncoder};
use ::tiff::tags::{ExtraSamples, Tag};
use image::DynamicImage;

/// Writes `img` as a Deflate-compressed TIFF in its own layout, with the
/// profile `icc` where given (else f32 is tagged linear sRGB).
pub(super) fn write<W: Write + Seek>(img: &DynamicImage, icc: Option<&[u8]>, out: W) -> Result<(), String> {
    use DynamicImage::*;
    let (w, h) = (img.width(), img.height());
    let mut enc =
        TiffEncoder::new(out).map_err(|e| e.to_string())?.with_compression(Compression::Deflate(DeflateLevel::Fast));
    let alpha = [ExtraSamples::UnassociatedAlpha];
    // One arm per stored layout: the colour type, the extra alpha sample,
    // and the linear profile for f32.
    macro_rules! put {
        ($ct:ty, $data:expr, $extra:expr, $linear:expr) => {{
            let mut image = enc.new_image::<$ct>(w, h).map_err(|e| e.to_string())?;
            let extra: &[ExtraSamples] = $extra;
            if !extra.is_empty() {
                image.extra_samples(extra).map_err(|e| e.to_string())?;
            }
            let linear: bool = $linear;
            let profile = match icc {
                Some(p) => Some(p.to_vec()),
                None => linear.then(linear_srgb_icc),
            };
            if let Some(p) = profile {
                image.encoder().write_tag(Tag::IccProfile, &p[..]).map_err(|e| e.to_string())?;
            }
            image.write_data($data).map_err(|e| e.to_string())
        }};
    }
    match img {
        ImageLuma8(b) => put!(colortype::Gray8, b.as_raw(), &[], false),
        ImageRgb8(b) => put!(colortype::RGB8, b.as_raw(), &[], false),
        ImageRgba8(b) => put!(colortype::RGB8, b.as_raw(), &alpha, false),
        ImageLuma16(b) => put!(colortype::Gray16, b.as_raw(), &[], false),
        ImageRgb16(b) => put!(colortype::RGB16, b.as_raw(), &[], false),
        ImageRgba16(b) => put!(colortype::RGB16, b.as_raw(), &alpha, false),
        ImageRgb32F(b) => put!(colortype::RGB32Float, b.as_raw(), &[], true),
        ImageRgba32F(b) => put!(colortype::RGB32Float, b.as_raw(), &alpha, true),
        other => Err(format!("no TIFF layout for {:?}", other.color())),
    }
}

/// A float TIFF (SampleFormat IEEEFP, 16 or 32 bits, one to four samples)
/// as linear f32 RGB(A), oriented: grey is replicated, as nyquist keeps no
/// grey f32. `None` for any other TIFF (the image crate reads it).
pub(super) fn read_float(bytes: &[u8]) -> Option<Result<DynamicImage, String>> {
    use ::tiff::decoder::{Decoder, DecodingResult, Limits};
    use ::tiff::ColorType as C;
    let mut d = Decoder::new(std::io::Cursor::new(bytes)).ok()?;
    let float = d
        .find_tag(Tag::SampleFormat)
        .ok()
        .flatten()
        .and_then(|v| v.into_u16_vec().ok())
        .is_some_and(|f| !f.is_empty() && f.iter().all(|&f| f == 3));
    let (ch, bits) = match d.colortype().ok()? {
        C::Gray(b) => (1, b),
        // Grey and an extra sample: the tiff crate names it so, or as two
        // bands when the extra sample is not marked as alpha.
        C::GrayA(b) | C::Multiband { bit_depth: b, num_samples: 2 } => (2, b),
        C::RGB(b) => (3, b),
        C::RGBA(b) => (4, b),
        _ => return None,
    };
    if !float || !(bits == 16 || bits == 32) {
        return None;
    }
    Some((|| {
        let (w, h) = d.dimensions().map_err(|e| e.to_string())?;
        if u64::from(w) * u64::from(h) > super::MAX_INPUT_PIXELS || w.max(h) > super::MAX_INPUT_DIMENSION {
            return Err(format!("image {w}x{h} is larger than the limit"));
        }
        let mut limits = Limits::default();
        limits.decoding_buffer_size = super::MAX_DECODE_ALLOC as usize;
        limits.intermediate_buffer_size = super::MAX_DECODE_ALLOC as usize;
        d = d.with_limits(limits);
        let samples: Vec<f32> = match d.read_image().map_err(|e| e.to_string())? {
            DecodingResult::F32(v) => v,
            DecodingResult::F16(v) => v.into_iter().map(|x| x.to_f32()).collect(),
            _ => return Err("float samples of an unexpected width".into()),
        };
        if samples.len() != (w as usize) * (h as usize) * ch {
            return Err("the image data is shorter than its size".into());
        }
        let alpha = ch % 2 == 0;
        let out_ch = if alpha { 4 } else { 3 };
        let mut out = Vec::with_capacity(samples.len() / ch * out_ch);
        for px in samples.chunks_exact(ch) {
            match ch {
                1 | 2 => out.extend([px[0]; 3]),
                _ => out.extend(&px[..3]),
            }
            if alpha {
                out.push(px[ch - 1]);
            }
        }
        let mut img = if alpha {
            DynamicImage::ImageRgba32F(image::ImageBuffer::from_raw(w, h, out).expect("sized above"))
        } else {
            DynamicImage::ImageRgb32F(image::ImageBuffer::from_raw(w, h, out).expect("sized above"))
        };
        let orientation = d
            .find_tag(Tag::Orientation)
            .ok()
            .flatten()
            .and_then(|v| v.into_u16().ok())
            .and_then(|o| image::metadata::Orientation::from_exif(o.min(255) as u8));
        if let Some(o) = orientation {
            img.apply_orientation(o);
        }
        Ok(img)
    })())
}

/// An ICC v2 display profile for linear-light sRGB: the sRGB primaries
/// (adapted to D50, as ICC asks) with a gamma-1.0 curve on each channel.
/// It tells colour-managed readers that f32 values are linear.
pub fn linear_srgb_icc() -> Vec<u8> {
    fn s15(v: f64) -> [u8; 4] {
        ((v * 65536.0).round() as i32).to_be_bytes()
    }
    fn xyz(v: [f64; 3]) -> Vec<u8> {
        let mut t = b"XYZ \0\0\0\0".to_vec();
        for c in v {
            t.extend(s15(c));
        }
        t
    }
    // curveType with one entry: a gamma of 1.0 in u8Fixed8.
    let curve = b"curv\0\0\0\0\0\0\0\x01\x01\x00".to_vec();
    let text = |s: &str| {
        let mut t = b"text\0\0\0\0".to_vec();
        t.extend(s.as_bytes());
        t.push(0);
        t
    };
    let desc = |s: &str| {
        let mut t = b"desc\0\0\0\0".to_vec();
        t.extend(((s.len() + 1) as u32).to_be_bytes());
        t.extend(s.as_bytes());
        t.push(0);
        t.extend([0u8; 4 + 4 + 2 + 1 + 67]); // no Unicode, no ScriptCode
        t
    };
    let tags: Vec<(&[u8; 4], Vec<u8>)> = vec![
        (b"desc", desc("Linear sRGB (nyquist)")),
        (b"cprt", text("No copyright, use freely")),
        (b"wtpt", xyz([0.9642, 1.0, 0.8249])),
        (b"rXYZ", xyz([0.4360747, 0.2225045, 0.0139322])),
        (b"gXYZ", xyz([0.3850649, 0.7168786, 0.0971045])),
        (b"bXYZ", xyz([0.1430804, 0.0606169, 0.7141733])),
        (b"rTRC", curve.clone()),
        (b"gTRC", curve.clone()),
        (b"bTRC", curve),
    ];
    let table_len = 4 + 12 * tags.len();
    let mut data = Vec::new();
    let mut table = (tags.len() as u32).to_be_bytes().to_vec();
    for (sig, body) in &tags {
        let offset = 128 + table_len + data.len();
        table.extend(*sig);
        table.extend((offset as u32).to_be_bytes());
        table.extend((body.len() as u32).to_be_bytes());
        data.extend(body);
        while data.len() % 4 != 0 {
            data.push(0);
        }
    }
    let size = 128 + table_len + data.len();
    let mut header = vec![0u8; 128];
    header[0..4].copy_from_slice(&(size as u32).to_be_bytes());
    header[8..12].copy_from_slice(&[2, 0x10, 0, 0]); // version 2.1
    header[12..16].copy_from_slice(b"mntr");
    header[16..20].copy_from_slice(b"RGB ");
    header[20..24].copy_from_slice(b"XYZ ");
    header[36..40].copy_from_slice(b"acsp");
    // The PCS illuminant, D50.
    header[68..72].copy_from_slice(&s15(0.9642));
    header[72..76].copy_from_slice(&s15(1.0));
    header[76..80].copy_from_slice(&s15(0.8249));
    [header, table, data].concat()
}

#[cfg(test)]
mod tests {
    use super::linear_srgb_icc;

    #[test]
    fn icc_profile_is_well_formed() {
        let p = linear_srgb_icc();
        let u32_at = |i: usize| u32::from_be_bytes(p[i..i + 4].try_into().unwrap()) as usize;
        assert_eq!(u32_at(0), p.len(), "the header states the profile's size");
        assert_eq!(&p[36..40], b"acsp");
        let n = u32_at(128);
        assert_eq!(n, 9);
        for i in 0..n {
            let (off, len) = (u32_at(128 + 4 + 12 * i + 4), u32_at(128 + 4 + 12 * i + 8));
            assert!(off % 4 == 0 && off + len <= p.len(), "tag {i} lies inside the profile, aligned");
        }
    }
}
