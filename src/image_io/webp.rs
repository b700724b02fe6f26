//! WebP output: lossy through libwebp (the `webp` crate), lossless through
//! the image crate's encoder, and the colour profile put into either
//! container (an ICCP chunk after VP8X, as the WebP container specifies).

use image::DynamicImage;

/// `img` as WebP: lossy at `quality` (1 to 100), or lossless; 8-bit grey
/// is written as RGB (WebP holds no grey).
pub(super) fn encode(img: &DynamicImage, quality: u8, lossless: bool, icc: Option<&[u8]>) -> Result<Vec<u8>, String> {
    let bytes = if lossless {
        let mut out = Vec::new();
        let enc = image::codecs::webp::WebPEncoder::new_lossless(&mut out);
        img.write_with_encoder(enc).map_err(|e| e.to_string())?;
        out
    } else {
        let (w, h) = (img.width(), img.height());
        let rgba;
        let rgb;
        let encoder = if img.color().has_alpha() {
            rgba = img.to_rgba8();
            webp::Encoder::from_rgba(rgba.as_raw(), w, h)
        } else {
            rgb = img.to_rgb8();
            webp::Encoder::from_rgb(rgb.as_raw(), w, h)
        };
        let memory = encoder.encode(f32::from(quality.clamp(1, 100)));
        if memory.is_empty() {
            return Err(format!("libwebp could not encode a {w}x{h} image"));
        }
        memory.to_vec()
    };
    match icc {
        Some(p) => with_profile(&bytes, p, (img.width(), img.height()), img.color().has_alpha()),
        None => Ok(bytes),
    }
}

/// One RIFF chunk: its four-character code, length and data, padded to an
/// even length.
fn chunk(out: &mut Vec<u8>, code: &[u8; 4], data: &[u8]) {
    out.extend(code);
    out.extend((data.len() as u32).to_le_bytes());
    out.extend(data);
    if data.len() % 2 == 1 {
        out.push(0);
    }
}

/// A WebP file with `profile` in an ICCP chunk: the simple container (one
/// VP8 or VP8L chunk) becomes the extended one, whose VP8X header flags
/// the profile (and alpha).
fn with_profile(webp: &[u8], profile: &[u8], (w, h): (u32, u32), alpha: bool) -> Result<Vec<u8>, String> {
    if webp.len() < 12 || &webp[..4] != b"RIFF" || &webp[8..12] != b"WEBP" {
        return Err("the encoder's output is not a WebP file".into());
    }
    // The chunks after the header, as (code, data).
    let mut chunks = Vec::new();
    let mut i = 12;
    while i + 8 <= webp.len() {
        let code: [u8; 4] = webp[i..i + 4].try_into().expect("four bytes");
        let len = u32::from_le_bytes(webp[i + 4..i + 8].try_into().expect("four bytes")) as usize;
        let data = webp.get(i + 8..i + 8 + len).ok_or("the encoder's WebP output is cut short")?;
        chunks.push((code, data));
        i += 8 + len + len % 2;
    }
    let mut body = b"WEBP".to_vec();
    match chunks.first() {
        Some((code, data)) if code == b"VP8X" && data.len() >= 10 => {
            let mut header = data.to_vec();
            header[0] |= 0x20; // ICC profile
            chunk(&mut body, b"VP8X", &header);
            chunk(&mut body, b"ICCP", profile);
            for (code, data) in &chunks[1..] {
                chunk(&mut body, code, data);
            }
        }
        Some(_) => {
            let mut header = vec![0x20 | if alpha { 0x10 } else { 0 }, 0, 0, 0];
            header.extend(&(w - 1).to_le_bytes()[..3]);
            header.extend(&(h - 1).to_le_bytes()[..3]);
            chunk(&mut body, b"VP8X", &header);
            chunk(&mut body, b"ICCP", profile);
            for (code, data) in &chunks {
                chunk(&mut body, code, data);
            }
        }
        None => return Err("the encoder's WebP output holds no image".into()),
    }
    let mut out = b"RIFF".to_vec();
    out.extend((body.len() as u32).to_le_bytes());
    out.extend(body);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::ImageDecoder;

    fn card(alpha: bool) -> DynamicImage {
        let img = image::RgbaImage::from_fn(37, 23, |x, y| {
            image::Rgba([(x * 7) as u8, (y * 11) as u8, 128, if alpha { (x * 6) as u8 } else { 255 }])
        });
        if alpha {
            DynamicImage::ImageRgba8(img)
        } else {
            DynamicImage::ImageRgb8(DynamicImage::ImageRgba8(img).to_rgb8())
        }
    }

    #[test]
    fn every_webp_holds_its_profile_and_its_pixels() {
        let profile: Vec<u8> = (0..301u32).map(|i| (i % 251) as u8).collect();
        for alpha in [false, true] {
            for lossless in [false, true] {
                let img = card(alpha);
                let bytes = encode(&img, 80, lossless, Some(&profile)).unwrap();
                let mut d = image::codecs::webp::WebPDecoder::new(std::io::Cursor::new(&bytes)).unwrap();
                assert_eq!(
                    d.icc_profile().unwrap().as_deref(),
                    Some(&profile[..]),
                    "alpha {alpha} lossless {lossless}"
                );
                let back = DynamicImage::from_decoder(d).unwrap();
                assert_eq!((back.width(), back.height()), (37, 23));
                assert_eq!(back.color().has_alpha(), alpha);
                if lossless {
                    assert_eq!(back.to_rgba8(), img.to_rgba8(), "lossless is exact");
                }
            }
        }
    }
}
