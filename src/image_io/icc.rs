//! Where each container keeps its colour profile: read from the bytes of a
//! JPEG (APP2 segments, in sequence), a PNG (cICP, iCCP, sRGB, gAMA), a
//! TIFF or a WebP, and written back into those that hold one. What the
//! profile does to the pixels is [`crate::profile`]'s business.

use image::ImageDecoder;

pub use crate::profile::Tag;

/// The ICC profile carried in a JPEG's APP2 `ICC_PROFILE` segments, which
/// split it in chunks of at most 65519 bytes, each numbered with the count.
/// A chunk missing or numbered twice gives an error (the profile is broken).
pub fn jpeg_profile(bytes: &[u8]) -> Result<Option<Vec<u8>>, String> {
    let mut chunks: Vec<(u8, u8, &[u8])> = Vec::new();
    for (marker, body) in super::jpeg::segments(bytes) {
        if marker == 0xE2 {
            if let Some([seq, count, data @ ..]) = body.strip_prefix(b"ICC_PROFILE\0") {
                chunks.push((*seq, *count, data));
            }
        }
    }
    if chunks.is_empty() {
        return Ok(None);
    }
    let count = chunks[0].1;
    chunks.sort_by_key(|c| c.0);
    let in_order = chunks.iter().enumerate().all(|(i, c)| usize::from(c.0) == i + 1 && c.1 == count);
    if !in_order || chunks.len() != usize::from(count) {
        return Err(format!("its ICC profile is split in APP2 segments that do not number 1 to {count}"));
    }
    Ok(Some(chunks.iter().flat_map(|c| c.2.iter().copied()).collect()))
}

/// The largest profile chunk one APP2 segment holds: 65535, less the
/// length field, the `ICC_PROFILE\0` signature and the two numbers.
const JPEG_CHUNK: usize = 65535 - 2 - 12 - 2;

/// `jpeg` with `profile` in APP2 segments after its JFIF or Exif header
/// segments (where readers look for it).
pub fn with_jpeg_profile(jpeg: &[u8], profile: &[u8]) -> Result<Vec<u8>, String> {
    if jpeg.get(..2) != Some(&[0xFF, 0xD8]) {
        return Err("the encoder's output is not a JPEG".into());
    }
    let chunks: Vec<&[u8]> = profile.chunks(JPEG_CHUNK).collect();
    if chunks.is_empty() || chunks.len() > 255 {
        return Err(format!("an ICC profile of {} bytes does not fit in 255 APP2 segments", profile.len()));
    }
    // After SOI and any APP0/APP1 segments.
    let mut at = 2;
    for (marker, body) in super::jpeg::segments(jpeg) {
        if marker != 0xE0 && marker != 0xE1 {
            break;
        }
        at += 4 + body.len();
    }
    let mut out = Vec::with_capacity(jpeg.len() + profile.len() + 18 * chunks.len());
    out.extend_from_slice(&jpeg[..at]);
    for (i, chunk) in chunks.iter().enumerate() {
        out.extend([0xFF, 0xE2]);
        out.extend(((chunk.len() + 16) as u16).to_be_bytes());
        out.extend(b"ICC_PROFILE\0");
        out.extend([(i + 1) as u8, chunks.len() as u8]);
        out.extend_from_slice(chunk);
    }
    out.extend_from_slice(&jpeg[at..]);
    Ok(out)
}

/// The colour chunks of a PNG before its image data, in the precedence
/// the PNG specification gives them (cICP, iCCP, sRGB, then gAMA and
/// cHRM). The iCCP profile comes from the decoder, which inflates it.
pub fn png_tag(bytes: &[u8], iccp: Option<Vec<u8>>) -> Option<Tag> {
    let mut cicp = None;
    let mut srgb = false;
    let mut gamma = None;
    let mut chrm = None;
    let mut i = 8;
    while let Some(head) = bytes.get(i..i + 8) {
        let len = u32::from_be_bytes(head[..4].try_into().expect("four bytes")) as usize;
        let kind = &head[4..8];
        let Some(data) = bytes.get(i + 8..i + 8 + len) else { break };
        match kind {
            b"IDAT" | b"IEND" => break,
            b"cICP" if len == 4 => cicp = Some([data[0], data[1], data[2], data[3]]),
            b"sRGB" => srgb = true,
            b"gAMA" if len == 4 => {
                let g = u32::from_be_bytes(data.try_into().expect("four bytes"));
                gamma = (g > 0).then(|| f64::from(g) / 100_000.0);
            }
            b"cHRM" if len == 32 => {
                let v: Vec<f64> = data
                    .chunks_exact(4)
                    .map(|c| f64::from(u32::from_be_bytes(c.try_into().expect("four bytes"))) / 100_000.0)
                    .collect();
                chrm = v.try_into().ok();
            }
            _ => {}
        }
        i += 12 + len;
    }
    if let Some(c) = cicp {
        return Some(Tag::Cicp(c));
    }
    if let Some(p) = iccp {
        return Some(Tag::Icc(p));
    }
    if srgb {
        return Some(Tag::Srgb);
    }
    gamma.map(|g| Tag::Gamma(g, chrm))
}

/// A TIFF's ICC profile (tag 34675), read with the tiff crate: the image
/// crate's boxed TIFF decoder does not report it.
pub fn tiff_tag(bytes: &[u8]) -> Option<Tag> {
    let mut d = ::tiff::decoder::Decoder::new(std::io::Cursor::new(bytes)).ok()?;
    d.get_tag_u8_vec(::tiff::tags::Tag::IccProfile).ok().filter(|p| !p.is_empty()).map(Tag::Icc)
}

/// The profile a decoder reports (WebP, and the image crate's JPEG
/// decoder); a decoder that cannot read it reports none.
pub fn decoder_tag(decoder: &mut dyn ImageDecoder) -> Option<Tag> {
    decoder.icc_profile().ok().flatten().filter(|p| !p.is_empty()).map(Tag::Icc)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny_jpeg() -> Vec<u8> {
        let img = image::RgbImage::from_pixel(8, 8, image::Rgb([200, 100, 50]));
        let mut out = std::io::Cursor::new(Vec::new());
        image::DynamicImage::ImageRgb8(img).write_to(&mut out, image::ImageFormat::Jpeg).unwrap();
        out.into_inner()
    }

    #[test]
    fn a_jpeg_profile_round_trips_across_several_app2_segments() {
        let profile: Vec<u8> = (0..150_000u32).map(|i| (i * 7 % 251) as u8).collect();
        let jpeg = with_jpeg_profile(&tiny_jpeg(), &profile).unwrap();
        assert_eq!(jpeg_profile(&jpeg).unwrap().as_deref(), Some(&profile[..]));
        let decoded = image::load_from_memory(&jpeg).unwrap();
        assert_eq!(decoded.width(), 8, "the segments leave the JPEG readable");
        assert_eq!(jpeg_profile(&tiny_jpeg()).unwrap(), None);
    }

    #[test]
    fn a_jpeg_profile_with_a_missing_segment_is_refused() {
        let profile = vec![7u8; 2 * JPEG_CHUNK + 10];
        let jpeg = with_jpeg_profile(&tiny_jpeg(), &profile).unwrap();
        // Drop the second segment.
        let first = jpeg.windows(2).position(|w| w == [0xFF, 0xE2]).unwrap();
        let len = |at: usize| usize::from(u16::from_be_bytes([jpeg[at + 2], jpeg[at + 3]]));
        let second = first + 2 + len(first);
        let cut = [&jpeg[..second], &jpeg[second + 2 + len(second)..]].concat();
        assert!(jpeg_profile(&cut).unwrap_err().contains("1 to 3"));
    }

    #[test]
    fn png_colour_chunks_follow_the_specifications_precedence() {
        let chunk = |kind: &[u8], data: &[u8]| {
            let mut c = (data.len() as u32).to_be_bytes().to_vec();
            c.extend(kind);
            c.extend(data);
            c.extend([0; 4]); // the CRC is not checked here
            c
        };
        let png = |chunks: &[Vec<u8>]| {
            let mut p = b"\x89PNG\r\n\x1a\n".to_vec();
            p.extend(chunk(b"IHDR", &[0; 13]));
            for c in chunks {
                p.extend(c);
            }
            p.extend(chunk(b"IDAT", &[]));
            p
        };
        let gama = chunk(b"gAMA", &45455u32.to_be_bytes());
        let srgb = chunk(b"sRGB", &[0]);
        let cicp = chunk(b"cICP", &[12, 13, 0, 1]);
        assert_eq!(png_tag(&png(std::slice::from_ref(&gama)), None), Some(Tag::Gamma(0.45455, None)));
        assert_eq!(png_tag(&png(&[gama.clone(), srgb.clone()]), None), Some(Tag::Srgb));
        assert_eq!(png_tag(&png(&[gama.clone(), srgb]), Some(vec![1])), Some(Tag::Icc(vec![1])));
        assert_eq!(png_tag(&png(&[gama, cicp]), Some(vec![1])), Some(Tag::Cicp([12, 13, 0, 1])));
        assert_eq!(png_tag(&png(&[]), None), None);
    }
}
