//! Colour profiles through whole files: wide-gamut sources keep their
//! space and profile (or convert to sRGB), linear light follows each
//! profile's own curves, and broken profiles never fail a job. The
//! profiles are built in code by moxcms; the Python tests read the
//! results back through Little CMS.

use std::path::{Path, PathBuf};

use crate::common;

use image::{DynamicImage, ImageDecoder, ImageReader};
use moxcms::{ColorProfile, Layout as CmsLayout, TransformOptions};
use nyquist::image_io::{self, icc::Tag, Encoding, OutFormat};
use nyquist::{Backend, Light, ProfileMode, ResizeOptions, Resizer};

fn wide_gamut() -> [(&'static str, ColorProfile); 3] {
    [
        ("Adobe RGB", ColorProfile::new_adobe_rgb()),
        ("ProPhoto", ColorProfile::new_pro_photo_rgb()),
        ("Display P3", ColorProfile::new_display_p3()),
    ]
}

/// A 64×48 sRGB test card: saturated blocks, ramps and one-pixel stripes.
fn srgb_card() -> image::RgbImage {
    image::RgbImage::from_fn(64, 48, |x, y| {
        let block = [[230, 20, 20], [20, 200, 40], [30, 40, 220], [240, 220, 30], [200, 30, 200], [20, 210, 220]];
        match y / 16 {
            0 => image::Rgb(block[(x / 11) as usize % 6]),
            1 => image::Rgb([(x * 4) as u8, 255 - (x * 4) as u8, (y * 5) as u8]),
            _ => {
                let v = if x % 2 == 0 { 250 } else { 5 };
                image::Rgb([v, v / 2 + 60, 255 - v])
            }
        }
    })
}

/// An 8-bit RGB image converted between profiles by moxcms.
fn convert(img: &image::RgbImage, from: &ColorProfile, to: &ColorProfile) -> image::RgbImage {
    let t = from.create_transform_8bit(CmsLayout::Rgb, to, CmsLayout::Rgb, TransformOptions::default()).unwrap();
    let mut out = vec![0u8; img.as_raw().len()];
    t.transform(img.as_raw(), &mut out).unwrap();
    image::RgbImage::from_raw(img.width(), img.height(), out).unwrap()
}

fn save(img: &DynamicImage, path: &Path, icc: Option<&[u8]>) {
    let format = OutFormat::from_path(path).unwrap();
    let encoding = Encoding { quality: 100, lossless: true, ..Encoding::default() };
    image_io::save(img, path, format, encoding, icc).unwrap();
}

/// A file's pixels and the ICC profile it carries.
fn read(path: &Path) -> (DynamicImage, Option<Vec<u8>>) {
    let mut decoder = ImageReader::open(path).unwrap().with_guessed_format().unwrap().into_decoder().unwrap();
    let icc = decoder.icc_profile().unwrap();
    // The image crate's boxed TIFF decoder does not report the profile.
    let icc = match image_io::icc::tiff_tag(&std::fs::read(path).unwrap()) {
        Some(Tag::Icc(p)) => Some(p),
        _ => icc,
    };
    (DynamicImage::from_decoder(decoder).unwrap(), icc)
}

fn mean_abs(a: &image::RgbImage, b: &image::RgbImage) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let sum: f64 = a.as_raw().iter().zip(b.as_raw()).map(|(&x, &y)| f64::from(x.abs_diff(y))).sum();
    sum / a.as_raw().len() as f64
}

fn resize(input: &Path, output: &Path, options: &ResizeOptions) -> nyquist::FileReport {
    Resizer::new().resize_file(input, output, options).unwrap()
}

fn options(profile: ProfileMode) -> ResizeOptions {
    ResizeOptions { profile, backend: Backend::Cpu, quality: 100, lossless: true, ..ResizeOptions::width(24) }
}

#[test]
fn wide_gamut_files_resize_to_the_colours_of_the_srgb_original_in_both_profile_modes() {
    let dir = tempfile::tempdir().unwrap();
    let srgb = ColorProfile::new_srgb();
    let card = srgb_card();
    for ext in ["png", "tif", "webp", "jpg"] {
        // The sRGB original's resize, as every mode should show it.
        let original = dir.path().join(format!("srgb.{ext}"));
        save(&DynamicImage::ImageRgb8(card.clone()), &original, None);
        let reference_out = dir.path().join(format!("srgb-out.{ext}"));
        resize(&original, &reference_out, &options(ProfileMode::Keep));
        let reference = read(&reference_out).0.to_rgb8();
        for (name, profile) in wide_gamut() {
            let icc = profile.encode().unwrap();
            let tagged = dir.path().join(format!("{name}.{ext}"));
            save(&DynamicImage::ImageRgb8(convert(&card, &srgb, &profile)), &tagged, Some(&icc));
            for mode in ProfileMode::ALL {
                let out = dir.path().join(format!("{name}-{}.{ext}", mode.name()));
                let report = resize(&tagged, &out, &options(mode));
                let (pixels, carried) = read(&out);
                let shown = match mode {
                    ProfileMode::Keep => {
                        assert_eq!(carried.as_deref(), Some(&icc[..]), "{name} {ext}: the profile is carried");
                        convert(&pixels.to_rgb8(), &profile, &srgb)
                    }
                    ProfileMode::Srgb => {
                        assert_eq!(carried, None, "{name} {ext}: sRGB is written untagged");
                        assert!(
                            report.resampled.summary.contains("to sRGB (--profile srgb)"),
                            "{}",
                            report.resampled.summary
                        );
                        pixels.to_rgb8()
                    }
                };
                let err = mean_abs(&shown, &reference);
                assert!(err <= 2.0, "{name} {ext} {}: mean error {err:.2} LSB against the sRGB original", mode.name());
            }
        }
    }
}

/// A 2×1 grey or colour file of 0 and 255, halved: the mean in linear
/// light, encoded by the curve the file states.
fn halved(path: &Path, light: Light) -> u8 {
    let out = path.with_extension("out.png");
    let o = ResizeOptions { backend: Backend::Cpu, light, ..ResizeOptions::size(1, 1) }.filter(nyquist::Filter::Box);
    resize(path, &out, &o);
    read(&out).0.to_rgb8().get_pixel(0, 0)[0]
}

#[test]
fn linear_light_follows_the_profiles_own_curve() {
    let dir = tempfile::tempdir().unwrap();
    let expect = |gamma: f64| (255.0 * 0.5f64.powf(1.0 / gamma)).round() as u8;
    // A grey profile of gamma 1.8, an RGB one of gamma 2.2 (Adobe RGB's
    // 563/256), and an untagged file (sRGB's curve: 188).
    let grey = ColorProfile::new_gray_with_gamma(1.8).encode().unwrap();
    let path = dir.path().join("grey.png");
    save(&DynamicImage::ImageLuma8(image::GrayImage::from_raw(2, 1, vec![0, 255]).unwrap()), &path, Some(&grey));
    assert_eq!(halved(&path, Light::Linear), expect(1.8));
    let adobe = ColorProfile::new_adobe_rgb().encode().unwrap();
    let path = dir.path().join("adobe.png");
    let px = image::RgbImage::from_raw(2, 1, vec![0, 0, 0, 255, 255, 255]).unwrap();
    save(&DynamicImage::ImageRgb8(px.clone()), &path, Some(&adobe));
    let adobe_gamma = 563.0 / 256.0;
    assert!(halved(&path, Light::Linear).abs_diff(expect(adobe_gamma)) <= 1);
    assert_eq!(halved(&path, Light::Stored), 128, "stored light averages the stored values");
    let path = dir.path().join("untagged.png");
    save(&DynamicImage::ImageRgb8(px), &path, None);
    assert_eq!(halved(&path, Light::Linear), 188);
}

#[test]
fn a_png_gamma_chunk_is_the_files_curve() {
    // gAMA 1/1.8 without sRGB or iCCP, written by hand after the header.
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.png");
    save(&DynamicImage::ImageLuma8(image::GrayImage::from_raw(2, 1, vec![0, 255]).unwrap()), &plain, None);
    let bytes = std::fs::read(&plain).unwrap();
    let mut chunk = 4u32.to_be_bytes().to_vec();
    chunk.extend(b"gAMA");
    chunk.extend(55556u32.to_be_bytes());
    let crc = crc32(&chunk[4..]);
    chunk.extend(crc.to_be_bytes());
    let at = 8 + 25; // the signature and IHDR
    let png = [&bytes[..at], &chunk[..], &bytes[at..]].concat();
    assert_eq!(image_io::icc::png_tag(&png, None), Some(Tag::Gamma(0.55556, None)));
    let path = dir.path().join("gamma.png");
    std::fs::write(&path, png).unwrap();
    assert_eq!(halved(&path, Light::Linear), (255.0 * 0.5f64.powf(1.0 / 1.8)).round() as u8);
}

fn crc32(data: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in data {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}

#[test]
fn the_profile_is_carried_at_every_depth_and_the_f32_output_is_tagged_linear_in_its_primaries() {
    let dir = tempfile::tempdir().unwrap();
    let profile = ColorProfile::new_pro_photo_rgb();
    let icc = profile.encode().unwrap();
    let card = convert(&srgb_card(), &ColorProfile::new_srgb(), &profile);
    let sixteen = DynamicImage::ImageRgb16(DynamicImage::ImageRgb8(card.clone()).to_rgb16());
    for (ext, img) in [("png", &sixteen), ("tif", &sixteen)] {
        let input = dir.path().join(format!("in16.{ext}"));
        save(img, &input, Some(&icc));
        let out = dir.path().join(format!("out16.{ext}"));
        resize(&input, &out, &options(ProfileMode::Keep));
        let (pixels, carried) = read(&out);
        assert!(matches!(pixels, DynamicImage::ImageRgb16(_)), "{ext}: 16-bit stays 16-bit");
        assert_eq!(carried.as_deref(), Some(&icc[..]), "{ext}: 16-bit carries the profile");
    }
    // An f32 output holds linear values: its profile has the primaries and
    // a linear curve.
    let input = dir.path().join("in8.png");
    save(&DynamicImage::ImageRgb8(card), &input, Some(&icc));
    let out = dir.path().join("out.tif");
    let o = ResizeOptions { depth: image_io::OutDepth::F32, ..options(ProfileMode::Keep) };
    resize(&input, &out, &o);
    let (_, carried) = read(&out);
    let linear = ColorProfile::new_from_slice(&carried.unwrap()).unwrap();
    assert_eq!(linear.red_colorant, ColorProfile::new_from_slice(&icc).unwrap().red_colorant);
    let curve = linear.red_trc.unwrap().make_linear_evaluator().unwrap();
    assert!((curve.evaluate_value(0.5) - 0.5).abs() < 1e-3, "the f32 output's curve is linear");
}

#[test]
fn a_format_without_profiles_is_converted_to_srgb_and_the_summary_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let profile = ColorProfile::new_adobe_rgb();
    let srgb = ColorProfile::new_srgb();
    let card = srgb_card();
    let input = dir.path().join("adobe.png");
    save(&DynamicImage::ImageRgb8(convert(&card, &srgb, &profile)), &input, Some(&profile.encode().unwrap()));
    let original = dir.path().join("srgb.png");
    save(&DynamicImage::ImageRgb8(card), &original, None);
    let reference = dir.path().join("reference.bmp");
    resize(&original, &reference, &options(ProfileMode::Keep));
    let out = dir.path().join("out.bmp");
    let report = resize(&input, &out, &options(ProfileMode::Keep));
    assert!(report.resampled.summary.contains("to sRGB (BMP holds no profile)"), "{}", report.resampled.summary);
    let err = mean_abs(&read(&out).0.to_rgb8(), &read(&reference).0.to_rgb8());
    assert!(err <= 2.0, "mean error {err:.2}");
}

#[test]
fn a_broken_or_mismatched_profile_warns_naming_the_file_and_reads_as_srgb() {
    let dir = tempfile::tempdir().unwrap();
    let card = DynamicImage::ImageRgb8(srgb_card());
    let untagged = dir.path().join("untagged.png");
    save(&card, &untagged, None);
    let grey = ColorProfile::new_gray_with_gamma(2.2).encode().unwrap();
    let cases: [(&str, Vec<u8>, &str); 3] = [
        ("garbage", b"not a profile at all".to_vec(), "unreadable"),
        ("cut", ColorProfile::new_adobe_rgb().encode().unwrap()[..200].to_vec(), "unreadable"),
        ("grey-for-colour", grey, "not colour pixels"),
    ];
    let reference = dir.path().join("reference.png");
    resize(&untagged, &reference, &options(ProfileMode::Keep));
    for (name, icc, why) in cases {
        for ext in ["png", "jpg"] {
            let input = dir.path().join(format!("{name}.{ext}"));
            save(&card, &input, Some(&icc));
            let out = dir.path().join(format!("{name}-out.{ext}"));
            let report = resize(&input, &out, &options(ProfileMode::Keep));
            let w = &report.resampled.warnings;
            assert!(
                w.iter().any(|w| w.starts_with(&input.display().to_string())
                    && w.contains(why)
                    && w.ends_with("read as sRGB")),
                "{name} {ext}: {w:?}"
            );
            assert_eq!(read(&out).1, None, "{name} {ext}: nothing broken is written");
            if ext == "png" {
                assert_eq!(read(&out).0, read(&reference).0, "{name}: read exactly as sRGB");
            }
        }
    }
}

#[test]
fn an_srgb_profile_runs_as_untagged_and_is_carried() {
    let dir = tempfile::tempdir().unwrap();
    let card = DynamicImage::ImageRgb8(srgb_card());
    let icc = ColorProfile::new_srgb().encode().unwrap();
    let (tagged, untagged) = (dir.path().join("tagged.png"), dir.path().join("untagged.png"));
    save(&card, &tagged, Some(&icc));
    save(&card, &untagged, None);
    let outs: Vec<PathBuf> = ["a.png", "b.png"].iter().map(|n| dir.path().join(n)).collect();
    let report = resize(&tagged, &outs[0], &options(ProfileMode::Keep));
    resize(&untagged, &outs[1], &options(ProfileMode::Keep));
    assert!(!report.resampled.summary.contains("converted"));
    let (a, b) = (read(&outs[0]), read(&outs[1]));
    assert_eq!(a.0, b.0, "the same pixels as an untagged file");
    assert_eq!(a.1.as_deref(), Some(&icc[..]), "its profile is carried");
    assert_eq!(b.1, None);
}

#[test]
fn the_gpu_keeps_a_wide_gamut_space_as_the_reference_does() {
    let dir = tempfile::tempdir().unwrap();
    let profile = ColorProfile::new_display_p3();
    let card = convert(&srgb_card(), &ColorProfile::new_srgb(), &profile);
    let rgba = DynamicImage::ImageRgba8(image::RgbaImage::from_fn(64, 48, |x, y| {
        let p = card.get_pixel(x, y);
        image::Rgba([p[0], p[1], p[2], (x * 4) as u8])
    }));
    let grey = DynamicImage::ImageLuma16(DynamicImage::ImageRgb8(card.clone()).to_luma16());
    let grey_icc = ColorProfile::new_gray_with_gamma(2.2).encode().unwrap();
    let icc = profile.encode().unwrap();
    for (name, img, icc) in [("rgba", &rgba, &icc), ("grey16", &grey, &grey_icc)] {
        let input = dir.path().join(format!("{name}.png"));
        save(img, &input, Some(icc));
        let mut outs = Vec::new();
        for backend in [Backend::Cpu, Backend::Gpu] {
            for mode in ProfileMode::ALL {
                let out = dir.path().join(format!("{name}-{backend:?}-{mode:?}.png"));
                resize(&input, &out, &ResizeOptions { backend, ..options(mode) });
                outs.push(read(&out).0.to_rgba16());
            }
        }
        for (cpu, gpu) in outs[..2].iter().zip(&outs[2..]) {
            let most = cpu.as_raw().iter().zip(gpu.as_raw()).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
            // One 8-bit step (257) for 8-bit data, two 16-bit steps for 16-bit.
            let bound = if name == "rgba" { 257 } else { 2 };
            assert!(most <= bound, "{name}: the GPU is {most} 16-bit steps from the reference");
        }
    }
}

/// The profiles the Python tests read through Little CMS, kept in
/// `tests/data/profiles` (moxcms's own spaces, written by
/// `NYQUIST_WRITE_PROFILES=1 cargo test --test library profiles::`).
#[test]
fn the_test_profiles_are_moxcms_own_spaces() {
    let dir = common::repo_root().join("tests/data/profiles");
    let files = [("adobe-rgb.icc", 0), ("prophoto.icc", 1), ("display-p3.icc", 2)];
    let spaces = wide_gamut();
    if std::env::var_os("NYQUIST_WRITE_PROFILES").is_some() {
        std::fs::create_dir_all(&dir).unwrap();
        for (file, i) in files {
            std::fs::write(dir.join(file), spaces[i].1.encode().unwrap()).unwrap();
        }
        let grey = ColorProfile::new_gray_with_gamma(1.8).encode().unwrap();
        std::fs::write(dir.join("grey-gamma-1.8.icc"), grey).unwrap();
    }
    for (file, i) in files {
        let stored = ColorProfile::new_from_slice(&std::fs::read(dir.join(file)).unwrap()).unwrap();
        let own = &spaces[i].1;
        // As ICC stores them: s15Fixed16 colorants, 16-bit curve parameters.
        let near =
            |a: moxcms::Xyzd, b: moxcms::Xyzd| (a.x - b.x).abs().max((a.y - b.y).abs()).max((a.z - b.z).abs()) < 1e-4;
        assert!(near(stored.red_colorant, own.red_colorant), "{file}: red");
        assert!(near(stored.green_colorant, own.green_colorant), "{file}: green");
        assert!(near(stored.blue_colorant, own.blue_colorant), "{file}: blue");
        let (a, b) = (stored.red_trc.unwrap().make_linear_evaluator().unwrap(), own.red_trc.clone().unwrap());
        let b = b.make_linear_evaluator().unwrap();
        for v in [0.1f32, 0.5, 0.9] {
            assert!((a.evaluate_value(v) - b.evaluate_value(v)).abs() < 1e-4, "{file}: the curve at {v}");
        }
    }
    let grey = ColorProfile::new_from_slice(&std::fs::read(dir.join("grey-gamma-1.8.icc")).unwrap()).unwrap();
    assert_eq!(grey.gray_trc, ColorProfile::new_gray_with_gamma(1.8).gray_trc);
}

#[test]
fn mutated_profiles_are_read_or_refused_never_a_panic() {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let img = DynamicImage::ImageRgb8(srgb_card());
    let seeds: Vec<Vec<u8>> = wide_gamut().iter().map(|(_, p)| p.encode().unwrap()).collect();
    let (mut read, mut refused) = (0, 0);
    for n in 0..600 {
        let mut icc = seeds[n % seeds.len()].clone();
        match next() % 3 {
            0 => icc.truncate((next() as usize) % icc.len()),
            1 => {
                for _ in 0..1 + next() % 8 {
                    let i = (next() as usize) % icc.len();
                    icc[i] ^= 1 << (next() % 8);
                }
            }
            _ => {
                let i = 128 + (next() as usize) % (icc.len() - 128);
                icc[i] = (next() % 256) as u8;
            }
        }
        let layout = image_io::Layout::of(&img);
        let r = std::panic::catch_unwind(|| {
            let c = image_io::Colour::from_tag(&Tag::Icc(icc.clone()), layout)?;
            if !c.is_srgb() {
                let _ = c.to_srgb(&img, true)?;
                if c.keeps_linear() {
                    let lin = c.linearise(&img)?;
                    let _ = c.encode(&lin, layout)?;
                }
            }
            Ok::<_, String>(())
        });
        match r {
            Ok(Ok(())) => read += 1,
            Ok(Err(_)) => refused += 1,
            Err(_) => panic!("mutation {n} panicked"),
        }
    }
    assert!(read > 0 && refused > 0, "{read} read, {refused} refused");
}

#[test]
fn png_chromaticities_give_the_files_primaries() {
    // gAMA 1/2.2 with Adobe RGB's cHRM (D65 white): the primaries are read,
    // not taken as sRGB's.
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.png");
    let adobe = ColorProfile::new_adobe_rgb();
    let card = convert(&srgb_card(), &ColorProfile::new_srgb(), &adobe);
    save(&DynamicImage::ImageRgb8(card), &plain, None);
    let bytes = std::fs::read(&plain).unwrap();
    let chunk = |kind: &[u8; 4], data: &[u8]| {
        let mut c = (data.len() as u32).to_be_bytes().to_vec();
        c.extend(kind);
        c.extend(data);
        let crc = crc32(&c[4..]);
        c.extend(crc.to_be_bytes());
        c
    };
    let chrm: Vec<u8> = [0.3127, 0.329, 0.64, 0.33, 0.21, 0.71, 0.15, 0.06]
        .iter()
        .flat_map(|v: &f64| ((v * 100_000.0).round() as u32).to_be_bytes())
        .collect();
    let at = 8 + 25;
    let png = [&bytes[..at], &chunk(b"gAMA", &45455u32.to_be_bytes()), &chunk(b"cHRM", &chrm), &bytes[at..]].concat();
    let path = dir.path().join("chrm.png");
    std::fs::write(&path, png).unwrap();
    let out = dir.path().join("out.png");
    resize(&path, &out, &options(ProfileMode::Keep));
    let carried = ColorProfile::new_from_slice(&read(&out).1.expect("the chunks' space is written as ICC")).unwrap();
    let near =
        |a: moxcms::Xyzd, b: moxcms::Xyzd| (a.x - b.x).abs().max((a.y - b.y).abs()).max((a.z - b.z).abs()) < 2e-3;
    assert!(near(carried.green_colorant, adobe.green_colorant), "{:?}", carried.green_colorant);
    assert!(near(carried.red_colorant, adobe.red_colorant), "{:?}", carried.red_colorant);
}
