//! Every stored layout takes the device path: the image's samples go up as
//! they are, and the transfer function, premultiplication, quantisation and
//! packing run on the device. Each layout × light mode, downscaled (fused
//! and two-pass kernels, and pass_pack) and upscaled, matches the f64
//! reference: integer outputs within 1 LSB, f32 within a relative bound.

use crate::common;

use image::DynamicImage;
use nyquist::gpu::image_pass::Conv;
use nyquist::image_io::{from_stored_bytes, Channels, Depth, Layout, Light};
use nyquist::plan::{Plan, ResizeSpec};
use nyquist::resize::{resize_stored, Engine};
use nyquist::{Alpha, EdgeMode, Filter};

const LAYOUTS: [(Channels, Depth); 10] = [
    (Channels::L, Depth::U8),
    (Channels::La, Depth::U8),
    (Channels::Rgb, Depth::U8),
    (Channels::Rgba, Depth::U8),
    (Channels::L, Depth::U16),
    (Channels::La, Depth::U16),
    (Channels::Rgb, Depth::U16),
    (Channels::Rgba, Depth::U16),
    (Channels::Rgb, Depth::F32),
    (Channels::Rgba, Depth::F32),
];

/// A test picture in `layout`: a photo's detail with an alpha ramp (zero
/// alpha included, where colour is meaningless), widths that are not
/// multiples of 4 (the packing's ragged ends).
fn picture(layout: Layout, (w, h): (u32, u32)) -> DynamicImage {
    let photo =
        image::open(common::asset("chelsea.png")).unwrap().resize_exact(w, h, image::imageops::Triangle).to_rgb32f();
    let rgba = image::Rgba32FImage::from_fn(w, h, |x, y| {
        let p = photo.get_pixel(x, y);
        let a = if layout.channels.has_alpha() { ((x * 7 + y * 3) % 64) as f32 / 63.0 } else { 1.0 };
        image::Rgba([p[0], p[1], p[2], a])
    });
    let f = DynamicImage::ImageRgba32F(rgba);
    match (layout.channels, layout.depth) {
        (Channels::L, Depth::U8) => f.to_luma8().into(),
        (Channels::La, Depth::U8) => f.to_luma_alpha8().into(),
        (Channels::Rgb, Depth::U8) => f.to_rgb8().into(),
        (Channels::Rgba, Depth::U8) => f.to_rgba8().into(),
        (Channels::L, Depth::U16) => f.to_luma16().into(),
        (Channels::La, Depth::U16) => f.to_luma_alpha16().into(),
        (Channels::Rgb, Depth::U16) => f.to_rgb16().into(),
        (Channels::Rgba, Depth::U16) => f.to_rgba16().into(),
        (Channels::Rgb, Depth::F32) => f.to_rgb32f().into(),
        (Channels::Rgba, Depth::F32) => f,
        _ => unreachable!(),
    }
}

/// The largest difference, in LSB of the layout's depth (f32: relative to
/// the larger magnitude, at least 1).
fn worst(a: &DynamicImage, b: &DynamicImage, depth: Depth) -> f64 {
    let codes = |x: &[u16], y: &[u16]| x.iter().zip(y).map(|(&p, &q)| f64::from(p.abs_diff(q))).fold(0.0, f64::max);
    match depth {
        Depth::U8 => {
            let (x, y) = (a.to_rgba8(), b.to_rgba8());
            x.as_raw().iter().zip(y.as_raw()).map(|(&p, &q)| f64::from(p.abs_diff(q))).fold(0.0, f64::max)
        }
        Depth::U16 => codes(a.to_rgba16().as_raw(), b.to_rgba16().as_raw()),
        Depth::F32 => {
            let (x, y) = (a.to_rgba32f(), b.to_rgba32f());
            x.as_raw()
                .iter()
                .zip(y.as_raw())
                .map(|(&p, &q)| f64::from((p - q).abs()) / f64::from(p.abs().max(q.abs()).max(1.0)))
                .fold(0.0, f64::max)
        }
    }
}

#[test]
fn every_layout_and_light_matches_the_reference_on_the_device() {
    let gpu = common::gpu();
    // 2x down is fused (mitchell); 5x down runs two passes with per-output
    // kernels and pass_pack; the upscale runs the block kernels.
    let jobs = [((203, 151), (101, 75)), ((203, 151), (41, 30)), ((61, 45), (150, 111))];
    let mut steps = std::collections::BTreeSet::new();
    for (channels, depth) in LAYOUTS {
        let layout = Layout { channels, depth };
        for light in [Light::Linear, Light::Stored] {
            for &(src, dst) in &jobs {
                let img = picture(layout, (src.0, src.1));
                assert_eq!(Layout::of(&img), layout);
                let spec = ResizeSpec::new(Filter::MITCHELL, (src.0 as usize, src.1 as usize), dst);
                let plan = Plan::new(&spec).unwrap();
                assert!(gpu.takes_image_path(&plan), "{layout:?}: the image path takes {src:?} -> {dst:?}");
                let got = resize_stored(&img, &plan, light, layout, Engine::Gpu(gpu)).unwrap();
                steps.extend(gpu.image_passes().last_steps());
                let want = resize_stored(&img, &plan, light, layout, Engine::Cpu).unwrap();
                assert_eq!(Layout::of(&got), layout);
                let err = worst(&got, &want, depth);
                let bound = if depth == Depth::F32 { 1e-4 } else { 1.0 };
                assert!(err <= bound, "{layout:?} {light:?} {src:?} -> {dst:?}: off by {err} (bound {bound})");
            }
        }
    }
    for step in ["pass_hv", "pass_pack", "pass_h", "pass_v"] {
        assert!(steps.contains(step), "no job ran {step}: {steps:?}");
    }
}

#[test]
fn layouts_convert_between_depths_and_channels_on_the_device() {
    // What `--depth` and the formats ask for: 8-bit to 16-bit and f32,
    // grey to colour f32 (EXR holds no grey), RGBA f32 to 8-bit.
    let gpu = common::gpu();
    let l = |channels, depth| Layout { channels, depth };
    let pairs = [
        (l(Channels::Rgb, Depth::U8), l(Channels::Rgb, Depth::U16)),
        (l(Channels::Rgb, Depth::U8), l(Channels::Rgb, Depth::F32)),
        (l(Channels::L, Depth::U8), l(Channels::Rgb, Depth::F32)),
        (l(Channels::La, Depth::U16), l(Channels::Rgba, Depth::F32)),
        (l(Channels::Rgba, Depth::F32), l(Channels::Rgba, Depth::U8)),
        (l(Channels::Rgba, Depth::U8), l(Channels::Rgb, Depth::U8)),
    ];
    for (from, to) in pairs {
        for light in [Light::Linear, Light::Stored] {
            let img = picture(from, (99, 70));
            let plan = Plan::new(&ResizeSpec::new(Filter::LANCZOS3, (99, 70), (45, 32))).unwrap();
            let got = resize_stored(&img, &plan, light, to, Engine::Gpu(gpu)).unwrap();
            let want = resize_stored(&img, &plan, light, to, Engine::Cpu).unwrap();
            assert_eq!(Layout::of(&got), to);
            let err = worst(&got, &want, to.depth);
            let bound = if to.depth == Depth::F32 { 1e-4 } else { 1.0 };
            assert!(err <= bound, "{from:?} -> {to:?} {light:?}: off by {err}");
        }
    }
}

#[test]
fn zero_edges_unpremultiply_an_opaque_source_on_the_device() {
    // Zero edges make an opaque RGB image's borders partly transparent:
    // the host path divides colour by that alpha, and so must the device.
    let gpu = common::gpu();
    let layout = Layout { channels: Channels::Rgb, depth: Depth::U8 };
    let img = picture(layout, (80, 60));
    let spec = ResizeSpec { edge: EdgeMode::Zero, ..ResizeSpec::new(Filter::MITCHELL, (80, 60), (37, 29)) };
    let plan = Plan::new(&spec).unwrap();
    let got = resize_stored(&img, &plan, Light::Linear, layout, Engine::Gpu(gpu)).unwrap();
    let want = resize_stored(&img, &plan, Light::Linear, layout, Engine::Cpu).unwrap();
    assert!(worst(&got, &want, Depth::U8) <= 1.0);
    assert!(Conv::between(layout, layout, Light::Linear, true, Alpha::Premultiply).unpremultiply);
}

#[test]
fn stored_bytes_round_trip_through_their_layout() {
    for (channels, depth) in LAYOUTS {
        let layout = Layout { channels, depth };
        let img = picture(layout, (13, 5));
        let back = from_stored_bytes(13, 5, layout, img.as_bytes().to_vec()).unwrap();
        assert_eq!(back, img, "{layout:?}");
        assert!(from_stored_bytes(13, 4, layout, img.as_bytes().to_vec()).is_none(), "a short buffer");
    }
}

#[test]
fn jobs_run_in_bands_of_output_rows_match_the_whole_job_and_the_reference() {
    // Large jobs run band by band (resize::band_rows): each band reads the
    // source rows its taps reach, gathered through the edge mode at the
    // top and bottom. Small bands here, for every edge mode, down and up.
    let gpu = common::gpu();
    let jobs = [((203, 151), (81, 61)), ((61, 45), (130, 97))];
    let edges = [EdgeMode::Renormalise, EdgeMode::Clamp, EdgeMode::Reflect, EdgeMode::Wrap, EdgeMode::Zero];
    let layouts = [(Channels::Rgb, Depth::U8), (Channels::La, Depth::U16), (Channels::Rgba, Depth::F32)];
    for (channels, depth) in layouts {
        let layout = Layout { channels, depth };
        for edge in edges {
            for &(src, dst) in &jobs {
                let img = picture(layout, src);
                let spec =
                    ResizeSpec { edge, ..ResizeSpec::new(Filter::LANCZOS3, (src.0 as usize, src.1 as usize), dst) };
                let plan = Plan::new(&spec).unwrap();
                let conv = Conv::between(layout, layout, Light::Linear, edge == EdgeMode::Zero, Alpha::Premultiply);
                let whole = gpu.run_stored(&plan, img.as_bytes(), layout, layout, conv).unwrap().unwrap();
                for band_rows in [12, 32] {
                    let banded = nyquist::resize::run_stored_in_bands(
                        gpu,
                        &plan,
                        (img.as_bytes(), layout),
                        layout,
                        conv,
                        band_rows,
                    )
                    .unwrap()
                    .unwrap();
                    let (w, h) = (dst.0 as u32, dst.1 as u32);
                    let banded = from_stored_bytes(w, h, layout, banded).unwrap();
                    let whole = from_stored_bytes(w, h, layout, whole.clone()).unwrap();
                    let want = resize_stored(&img, &plan, Light::Linear, layout, Engine::Cpu).unwrap();
                    let what = format!("{layout:?} {edge:?} {src:?} -> {dst:?} in bands of {band_rows}");
                    let bound = if depth == Depth::F32 { 1e-4 } else { 1.0 };
                    assert!(worst(&banded, &whole, depth) <= bound, "{what}: banded against whole");
                    assert!(worst(&banded, &want, depth) <= bound, "{what}: banded against the reference");
                }
            }
        }
    }
}

#[test]
fn large_jobs_are_cut_into_bands_that_hold_a_bounded_share() {
    let layout = Layout { channels: Channels::Rgb, depth: Depth::U8 };
    let big = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (12000, 8000), (3000, 2000))).unwrap();
    let rows = nyquist::resize::band_rows(&big, layout, layout);
    assert!(rows < 2000 && rows % 4 == 0, "{rows}");
    // A band's source rows, intermediate and output stay near BAND_BYTES.
    let per_row = 4 * 12000 * 3 + 16 * 12000 + 3000 * 3;
    assert!(rows * per_row <= nyquist::resize::BAND_BYTES + 64 * per_row, "{rows} rows");
    // Equal bands: a 6 MP photo at half size in two of 500 rows.
    let photo = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (3000, 2000), (1500, 1000))).unwrap();
    assert_eq!(nyquist::resize::band_rows(&photo, layout, layout), 500);
    let small = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (1000, 800), (500, 400))).unwrap();
    assert_eq!(nyquist::resize::band_rows(&small, layout, layout), 400, "a small job runs whole");
}

#[test]
fn a_refused_nan_in_a_banded_job_is_named_at_its_pixel_in_the_image() {
    let gpu = common::gpu();
    let layout = Layout { channels: Channels::Rgba, depth: Depth::F32 };
    let (w, h) = (64u32, 96u32);
    let mut img = picture(layout, (w, h)).to_rgba32f();
    img.put_pixel(17, 70, image::Rgba([f32::NAN, 0.0, 0.0, 1.0]));
    let img = DynamicImage::ImageRgba32F(img);
    for edge in [EdgeMode::Clamp, EdgeMode::Reflect] {
        let spec = ResizeSpec {
            edge,
            nonfinite: nyquist::plan::NonFinite::Error,
            ..ResizeSpec::new(Filter::MITCHELL, (w as usize, h as usize), (32, 48))
        };
        let plan = Plan::new(&spec).unwrap();
        let conv = Conv::between(layout, layout, Light::Linear, false, Alpha::Premultiply);
        let e = nyquist::resize::run_stored_in_bands(gpu, &plan, (img.as_bytes(), layout), layout, conv, 8)
            .unwrap()
            .unwrap_err();
        assert!(matches!(e, nyquist::gpu::GpuError::NonFinite(17, 70)), "{edge:?}: {e}");
    }
}

#[test]
fn banded_jobs_with_a_crop_and_a_shift_match_the_whole_job() {
    // The bands' tables are windows of the plan's, whatever window of the
    // source the plan reads: a crop off the top and a sub-pixel shift.
    let gpu = common::gpu();
    let layout = Layout { channels: Channels::Rgb, depth: Depth::U8 };
    let img = picture(layout, (180, 140));
    for edge in [EdgeMode::Clamp, EdgeMode::Reflect] {
        let spec = ResizeSpec {
            edge,
            crop: Some([10.0, 23.5, 150.0, 100.0]),
            shift: (0.25, -0.4),
            ..ResizeSpec::new(Filter::LANCZOS3, (180, 140), (70, 47))
        };
        let plan = Plan::new(&spec).unwrap();
        let conv = Conv::between(layout, layout, Light::Linear, false, Alpha::Premultiply);
        let whole = gpu.run_stored(&plan, img.as_bytes(), layout, layout, conv).unwrap().unwrap();
        for band_rows in [8, 20] {
            let banded =
                nyquist::resize::run_stored_in_bands(gpu, &plan, (img.as_bytes(), layout), layout, conv, band_rows)
                    .unwrap()
                    .unwrap();
            let (a, b) = (
                from_stored_bytes(70, 47, layout, banded).unwrap(),
                from_stored_bytes(70, 47, layout, whole.clone()).unwrap(),
            );
            assert!(worst(&a, &b, Depth::U8) <= 1.0, "{edge:?} in bands of {band_rows}");
        }
    }
}
