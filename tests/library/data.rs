//! Data that is not a photo: point sampling keeps every value an input's,
//! `alpha=none` filters every channel alone, stored light filters the
//! numbers as they are, and float TIFFs are read in every sample layout.

use image::DynamicImage;
use nyquist::image_io::{self, Channels, Depth, Layout};
use nyquist::{Alpha, Backend, Filter, Light, ResizeOptions, Resizer};

use crate::common;

/// A label mask of {10, 30, 200}, in blocks of uneven sizes with one-pixel
/// islands.
fn labels(w: u32, h: u32) -> image::GrayImage {
    image::GrayImage::from_fn(w, h, |x, y| {
        let v = match ((x * 7 + y * 3) / 5) % 3 {
            0 => 10,
            1 => 30,
            _ => 200,
        };
        image::Luma([if (x * y) % 17 == 3 { 200 } else { v }])
    })
}

#[test]
fn nearest_keeps_only_the_labels_of_a_mask_at_every_scale_on_both_backends() {
    let mask = DynamicImage::ImageLuma8(labels(97, 61));
    let r = Resizer::with_context(common::gpu().context());
    for size in [(31, 20), (9, 7), (200, 133), (97, 30)] {
        for backend in [Backend::Cpu, Backend::Gpu] {
            for light in [Light::Linear, Light::Stored] {
                let o = ResizeOptions { backend, light, ..ResizeOptions::size(size.0, size.1) }.filter(Filter::Nearest);
                let out = r.resize(&mask, &o).unwrap().to_luma8();
                assert_eq!(out.dimensions(), (size.0 as u32, size.1 as u32));
                let odd: Vec<u8> = out.pixels().map(|p| p[0]).filter(|v| ![10, 30, 200].contains(v)).collect();
                assert!(odd.is_empty(), "{size:?} {backend:?} {light:?}: values {odd:?} are not labels");
            }
        }
    }
    // The pixel under each centre: output x samples input floor((x + ½)·97/31).
    let o = ResizeOptions { backend: Backend::Cpu, ..ResizeOptions::size(31, 61) }.filter(Filter::Nearest);
    let out = r.resize(&mask, &o).unwrap().to_luma8();
    let src = labels(97, 61);
    for x in 0..31u32 {
        let sx = ((f64::from(x) + 0.5) * 97.0 / 31.0).floor() as u32;
        assert_eq!(out.get_pixel(x, 5)[0], src.get_pixel(sx, 5)[0], "column {x}");
    }
    // The box, by contrast, averages the labels when it shrinks.
    let o = ResizeOptions { backend: Backend::Cpu, light: Light::Stored, ..ResizeOptions::size(31, 20) }
        .filter(Filter::Box);
    let out = r.resize(&mask, &o).unwrap().to_luma8();
    assert!(out.pixels().any(|p| ![10, 30, 200].contains(&p[0])));
    assert_eq!(Filter::from_name("point", &Default::default()).unwrap(), Filter::Nearest);
}

#[test]
fn alpha_none_filters_every_channel_alone() {
    let (w, h) = (53u32, 41u32);
    // Four bands of data: the fourth is no coverage (zeros included).
    let bands: Vec<image::GrayImage> = (0..4)
        .map(|k| image::GrayImage::from_fn(w, h, |x, y| image::Luma([((x * (k + 3) + y * 11 + k * 40) % 256) as u8])))
        .collect();
    let rgba = image::RgbaImage::from_fn(w, h, |x, y| image::Rgba([0, 1, 2, 3].map(|k| bands[k].get_pixel(x, y)[0])));
    let r = Resizer::with_context(common::gpu().context());
    for backend in [Backend::Cpu, Backend::Gpu] {
        let o = ResizeOptions { backend, light: Light::Stored, alpha: Alpha::Separate, ..ResizeOptions::size(20, 30) }
            .filter(Filter::CATMULL_ROM);
        let out = r.resize(&DynamicImage::ImageRgba8(rgba.clone()), &o).unwrap().to_rgba8();
        let alone = ResizeOptions { alpha: Alpha::Premultiply, ..o.clone() };
        for (k, band) in bands.iter().enumerate() {
            let want = r.resize(&DynamicImage::ImageLuma8(band.clone()), &alone).unwrap().to_luma8();
            let most = out.pixels().zip(want.pixels()).map(|(a, b)| a[k].abs_diff(b[0])).max().unwrap();
            assert!(most <= u8::from(backend == Backend::Gpu), "{backend:?} band {k}: {most} LSB from the band alone");
        }
        // Premultiplied, the bands bleed into each other where the fourth is small.
        let premultiplied = r.resize(&DynamicImage::ImageRgba8(rgba.clone()), &alone).unwrap().to_rgba8();
        assert_ne!(premultiplied, out);
    }
}

#[test]
fn stored_light_filters_a_depth_maps_numbers_and_srgb_is_its_old_name() {
    let depth = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(8, 4, |x, _| {
        image::Luma([[10000u16, 50000][x as usize % 2]])
    });
    let img = DynamicImage::ImageLuma16(depth);
    let r = Resizer::with_context(common::gpu().context());
    for backend in [Backend::Cpu, Backend::Gpu] {
        let o = ResizeOptions { backend, light: Light::Stored, ..ResizeOptions::size(4, 4) }.filter(Filter::Box);
        let out = r.resize(&img, &o).unwrap().to_luma16();
        assert!(out.pixels().all(|p| p[0] == 30000), "{backend:?}: {:?}", out.as_raw());
        let linear = r.resize(&img, &ResizeOptions { light: Light::Linear, ..o }).unwrap().to_luma16();
        assert!(linear.get_pixel(0, 0)[0].abs_diff(30000) > 1000, "the default decodes the numbers as sRGB");
    }
}

/// 16-bit float RGB, which the tiff crate has no colour type for: its
/// samples written as raw u16 bits.
struct Rgb16Float;
impl tiff::encoder::colortype::ColorType for Rgb16Float {
    type Inner = u16;
    const TIFF_VALUE: tiff::tags::PhotometricInterpretation = tiff::tags::PhotometricInterpretation::RGB;
    const BITS_PER_SAMPLE: &'static [u16] = &[16, 16, 16];
    const SAMPLE_FORMAT: &'static [tiff::tags::SampleFormat] = &[tiff::tags::SampleFormat::IEEEFP; 3];
    fn horizontal_predict(_: &[u16], _: &mut Vec<u16>) {
        unreachable!("written uncompressed")
    }
}

/// The half-float bits of `v`, a normal value that half floats hold exactly.
fn f16_bits(v: f32) -> u16 {
    if v == 0.0 {
        return 0;
    }
    let b = v.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = (((b >> 23) & 0xff) as i32 - 127 + 15) as u16;
    sign | (exp << 10) | ((b >> 13) & 0x3ff) as u16
}

/// A float TIFF of `ch` samples per pixel (`half`: 16-bit), written with
/// the tiff crate.
fn float_tiff(path: &std::path::Path, ch: usize, half: bool, (w, h): (u32, u32), v: impl Fn(u32, u32, usize) -> f32) {
    use tiff::encoder::{colortype, TiffEncoder};
    let data: Vec<f32> = (0..h)
        .flat_map(|y| (0..w).flat_map(move |x| (0..ch).map(move |c| (x, y, c))))
        .map(|(x, y, c)| v(x, y, c))
        .collect();
    let mut enc = TiffEncoder::new(std::fs::File::create(path).unwrap()).unwrap();
    match (ch, half) {
        (1, false) => enc.write_image::<colortype::Gray32Float>(w, h, &data).unwrap(),
        (2, false) => {
            // Grey and one extra sample, as the tiff crate counts them.
            let mut image = enc.new_image::<colortype::Gray32Float>(w, h).unwrap();
            image.extra_samples(&[tiff::tags::ExtraSamples::UnassociatedAlpha]).unwrap();
            image.write_data(&data).unwrap();
        }
        (3, false) => enc.write_image::<colortype::RGB32Float>(w, h, &data).unwrap(),
        (4, false) => enc.write_image::<colortype::RGBA32Float>(w, h, &data).unwrap(),
        (3, true) => {
            let bits: Vec<u16> = data.iter().map(|&v| f16_bits(v)).collect();
            enc.write_image::<Rgb16Float>(w, h, &bits).unwrap();
        }
        _ => unreachable!("the tests write these layouts"),
    }
}

#[test]
fn float_tiffs_are_read_in_every_sample_layout() {
    let dir = tempfile::tempdir().unwrap();
    for (ch, half) in [(1usize, false), (2, false), (3, false), (4, false), (3, true)] {
        // Exact in half floats too: quarters, a few units.
        let scale = if half { 4.0 } else { 1e3 };
        let value = move |x: u32, y: u32, c: usize| (x as f32 * 0.25 - y as f32 * 0.5 + c as f32) * scale;
        let path = dir.path().join(format!("f{ch}-{half}.tif"));
        float_tiff(&path, ch, half, (6, 5), value);
        let loaded = image_io::load(&path).unwrap_or_else(|e| panic!("{ch} samples, half {half}: {e}"));
        let want = if ch % 2 == 0 { Channels::Rgba } else { Channels::Rgb };
        assert_eq!(Layout::of(&loaded), Layout { channels: want, depth: Depth::F32 }, "{ch} samples");
        let px = loaded.to_rgba32f();
        for (x, y) in [(0, 0), (5, 4), (2, 3)] {
            let p = px.get_pixel(x, y);
            for c in 0..3 {
                let src = if ch <= 2 { 0 } else { c };
                assert_eq!(p[c], value(x, y, src), "{ch} samples at ({x}, {y}) channel {c}");
            }
            if ch % 2 == 0 {
                assert_eq!(p[3], value(x, y, ch - 1), "{ch} samples: alpha at ({x}, {y})");
            }
        }
        // And through a whole job, as floats are: linear, unclamped.
        let out = dir.path().join(format!("out{ch}-{half}.tif"));
        let o = ResizeOptions { backend: Backend::Cpu, alpha: Alpha::Separate, ..ResizeOptions::size(3, 5) }
            .filter(Filter::Box);
        Resizer::new().resize_file(&path, &out, &o).unwrap();
        let back = image_io::load(&out).unwrap().to_rgba32f();
        let mean = (value(0, 1, 0) + value(1, 1, 0)) / 2.0;
        let got = back.get_pixel(0, 1)[0];
        assert!((got - mean).abs() <= 1e-4 * mean.abs().max(1.0), "{ch} samples: {got} vs {mean}");
    }
}
