//! The image path (`shaders/resample_image.wgsl`): storage textures in,
//! storage buffers out, in row bands, against the f64 reference.

mod common;

use common::{buffer_gpu, dump_failure, gpu, max_abs_diff, random_image};
use nyquist::filter::Filter;
use nyquist::gpu::image_pass::{ImageJob, Rgba8Conv};
use nyquist::gpu::GpuResampler;
use nyquist::image::Image;
use nyquist::image_io::{Channels, Depth, Layout, Light};
use nyquist::plan::{PassOrder, Plan, ResizeSpec};
use nyquist::resize::{resize_stored, Engine};
use nyquist::EdgeMode;

fn premultiplied(img: &Image<f64>) -> Image<f64> {
    let mut p = img.clone();
    p.premultiply();
    p.convert::<f32>().convert::<f64>()
}

/// A resampler whose bindings hold 64 KiB, so that buffers of more than a
/// few hundred small rows run in several 64-row bands (and submissions
/// split after 20000 tap evaluations).
fn banded() -> GpuResampler {
    let mut r = GpuResampler::new(gpu().context());
    r.limits.max_binding_bytes = 65_536;
    r.limits.max_work = 20_000;
    r
}

/// `plan` bound to `input` in a source texture of its own.
fn f32_job(r: &GpuResampler, plan: &Plan, input: &Image<f64>, nonfinite: u32) -> ImageJob {
    let src = r.image_passes().source_texture(
        plan.spec.src,
        wgpu::TextureFormat::Rgba32Float,
        bytemuck::cast_slice(&input.convert::<f32>().pixels),
    );
    r.image_passes().prepare(plan, &src, false, Rgba8Conv::default(), nonfinite, &r.limits).unwrap()
}

#[test]
fn image_path_matches_cpu_for_every_edge_mode_shift_crop_and_band() {
    let small = banded();
    let input = premultiplied(&random_image(53, 141, 5));
    let mut worst = 0.0f64;
    for edge in EdgeMode::ALL {
        for (filter, dst, shift, crop) in [
            (Filter::LANCZOS3, (23, 267), (0.0, 0.0), None),
            (Filter::MITCHELL, (17, 19), (0.3, -2.7), None),
            (Filter::Gaussian { sigma: 0.8 }, (40, 130), (0.0, 0.0), Some([-3.5, 5.25, 60.0, 100.0])),
            (Filter::CATMULL_ROM, (70, 5), (0.5, 0.0), None),
            (Filter::Box, (7, 300), (0.0, 0.25), None),
        ] {
            let mut spec = ResizeSpec::new(filter, (53, 141), dst);
            spec.edge = edge;
            spec.shift = shift;
            spec.crop = crop;
            let plan = Plan::new(&spec).unwrap();
            let cpu = nyquist::cpu::resample(&plan, &input);
            for (what, r) in [("whole", gpu()), ("banded", &small)] {
                assert!(r.takes_image_path(&plan), "{what} {edge:?} {filter}: expected the image path");
                let g = r.run(&plan, &input.convert::<f32>()).unwrap().convert::<f64>();
                let err = max_abs_diff(&cpu, &g);
                if err > 1e-5 {
                    let dir = dump_failure(&format!("image-{what}-{}-{filter}", edge.name()), &cpu, &g);
                    panic!("{what} {edge:?} {filter}: error {err:e} (images in {})", dir.display());
                }
                worst = worst.max(err);
            }
        }
    }
    eprintln!("MEASURED image path vs f64, every edge mode, banded and whole: worst {worst:e}");
    // The banded resampler really splits: 23 x 267 f32 outputs are 98 KB.
    let plan = Plan::new(&ResizeSpec::new(Filter::LANCZOS3, (53, 141), (23, 267))).unwrap();
    let job = f32_job(&small, &plan, &input, 0);
    let bands = job.step_names().iter().filter(|n| n.starts_with("pass")).count();
    assert!(bands >= 4, "expected several bands, got {:?}", job.step_names());
}

#[test]
fn single_pass_jobs_write_the_output_directly() {
    // Only one axis changes: one pass, from the source texture to the output.
    let input = premultiplied(&random_image(31, 20, 8));
    for (dst, h, v) in [((31, 45), false, true), ((12, 20), true, false)] {
        let plan = Plan::new(&ResizeSpec::new(Filter::LANCZOS3, (31, 20), dst)).unwrap();
        assert_eq!((plan.run_h, plan.run_v), (h, v));
        let cpu = nyquist::cpu::resample(&plan, &input);
        let g = gpu().run(&plan, &input.convert::<f32>()).unwrap().convert::<f64>();
        assert!(max_abs_diff(&cpu, &g) <= 1e-5);
        let job = f32_job(gpu(), &plan, &input, 0);
        assert_eq!(job.step_names(), [if v { "pass_v" } else { "pass_h" }]);
    }
}

#[test]
fn second_passes_read_the_intermediate_buffer_unless_a_window_does_not_fit() {
    // An RGBA8 job: the vertical pass reads the horizontal pass's buffer.
    let plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (40, 30), (20, 60))).unwrap();
    let src = gpu().image_passes().source_texture((40, 30), wgpu::TextureFormat::Rgba8Unorm, &vec![128u8; 40 * 30 * 4]);
    let conv = Rgba8Conv { decode: true, premultiply: true };
    let job = gpu().image_passes().prepare(&plan, &src, true, conv, 2, &gpu().limits).unwrap();
    assert_eq!(job.step_names(), ["pass_h", "pass_v"]);
    assert!(job.rgba8 && job.size == (20, 60));
    // A 20x vertical downscale reads all 600 intermediate rows (300 KiB) for
    // its 30 output rows: in place with the default limits, through a copy
    // into a texture where one binding holds 64 KiB.
    let input = premultiplied(&random_image(40, 600, 31));
    let mut plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (40, 600), (20, 30))).unwrap();
    plan.order = PassOrder::HorizontalFirst;
    let cpu = nyquist::cpu::resample(&plan, &input);
    let tight = banded();
    for (r, copies) in [(gpu(), 0), (&tight, 1)] {
        let job = f32_job(r, &plan, &input, 0);
        let names = job.step_names();
        assert_eq!(names.iter().filter(|n| **n == "copy").count(), copies, "{names:?}");
        let g = r.run(&plan, &input.convert::<f32>()).unwrap().convert::<f64>();
        assert!(max_abs_diff(&cpu, &g) <= 1e-5, "{copies} copies: error {:e}", max_abs_diff(&cpu, &g));
    }
    // Bands shrink until their windows fit: 64 output rows of a 2x
    // downscale read about 136 rows of 256 bytes, 128 rows would not fit.
    // Each window starts where its band's taps do, through the edge mode.
    let input = premultiplied(&random_image(12, 2000, 32));
    for edge in EdgeMode::ALL {
        let mut spec = ResizeSpec::new(Filter::MITCHELL, (12, 2000), (8, 1000));
        spec.edge = edge;
        spec.shift = (0.0, 0.7);
        let mut plan = Plan::new(&spec).unwrap();
        plan.order = PassOrder::HorizontalFirst;
        let job = f32_job(&tight, &plan, &input, 0);
        let names = job.step_names();
        let count = |n: &str| names.iter().filter(|s| **s == n).count();
        if edge == EdgeMode::Wrap {
            // The first and last bands wrap to the far end: their windows
            // span the image, so the intermediate goes through a texture.
            assert_eq!(count("copy"), 1, "{edge:?}: {names:?}");
        } else {
            assert_eq!((count("copy"), count("pass_v")), (0, 16), "{edge:?}: {names:?}");
        }
        let cpu = nyquist::cpu::resample(&plan, &input);
        let g = tight.run(&plan, &input.convert::<f32>()).unwrap().convert::<f64>();
        assert!(max_abs_diff(&cpu, &g) <= 1e-5, "{edge:?}: error {:e}", max_abs_diff(&cpu, &g));
    }
}

#[test]
fn rgba8_jobs_convert_on_the_device_as_the_host_does() {
    // Odd sizes (rows that are not a multiple of the copy alignment), a
    // transparent corner, and both light modes, whole and banded.
    let layout = Layout { channels: Channels::Rgba, depth: Depth::U8 };
    let (w, h) = (37, 90);
    let raw: Vec<u8> = (0..w * h * 4)
        .map(|i| {
            let (p, c) = (i / 4, i % 4);
            let (x, y) = (p % w, p / w);
            if c == 3 {
                if x < 5 && y < 5 {
                    0
                } else {
                    (255 - (x * 3 + y) % 200) as u8
                }
            } else {
                ((x * 7 + y * 11 + c * 50) % 256) as u8
            }
        })
        .collect();
    let img = image::DynamicImage::ImageRgba8(image::RgbaImage::from_raw(w as u32, h as u32, raw).unwrap());
    let small = banded();
    for (filter, dst) in [(Filter::MITCHELL, (20, 180)), (Filter::LANCZOS3, (75, 41))] {
        let plan = Plan::new(&ResizeSpec::new(filter, (w, h), dst)).unwrap();
        for light in [Light::Linear, Light::Srgb] {
            let cpu = resize_stored(&img, &plan, light, layout, Engine::Cpu).unwrap().into_rgba8();
            let host = resize_stored(&img, &plan, light, layout, Engine::Gpu(buffer_gpu())).unwrap().into_rgba8();
            for (what, r) in [("whole", gpu()), ("banded", &small)] {
                assert!(r.takes_image_path(&plan));
                let dev = resize_stored(&img, &plan, light, layout, Engine::Gpu(r)).unwrap().into_rgba8();
                let mut off = 0;
                for ((p, q), o) in cpu.pixels().zip(dev.pixels()).zip(host.pixels()) {
                    for c in 0..4 {
                        let d = (i32::from(p[c]) - i32::from(q[c])).abs();
                        let colour_hidden = c < 3 && (p[3] == 0 || q[3] == 0);
                        assert!(d <= 1 || colour_hidden, "{what} {filter} {light:?}: {p:?} vs {q:?}");
                        off += usize::from(q[c] != o[c]);
                    }
                }
                eprintln!(
                    "MEASURED rgba8 {what} {filter} {light:?}: {off} channels differ by 1 from the host conversion"
                );
            }
        }
    }
}

#[test]
fn jobs_outside_the_texture_limits_fall_back_to_the_buffer_path() {
    let dim = gpu().context().device.limits().max_texture_dimension_2d as usize;
    // A single row wider than any texture.
    let (w, h) = (dim + 10, 1);
    let input = Image::from_fn(w, h, |x, _| [(x % 17) as f64 / 17.0, 0.5, 0.25, 1.0]);
    let plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (w, h), (w / 3, 2))).unwrap();
    assert!(!gpu().takes_image_path(&plan));
    let cpu = nyquist::cpu::resample(&plan, &input);
    let g = gpu().run(&plan, &input.convert::<f32>()).unwrap().convert::<f64>();
    assert!(max_abs_diff(&cpu, &g) <= 1e-5);
    // Rows past the loop budget run as chunks on the buffer path.
    let long = Plan::new(&ResizeSpec::new(Filter::Box, (40_000, 1), (1, 1))).unwrap();
    assert!(!gpu().takes_image_path(&long));
}

#[test]
fn repeated_jobs_reuse_the_kept_resources_and_agree() {
    let r = GpuResampler::new(gpu().context());
    let input = premultiplied(&random_image(64, 48, 12)).convert::<f32>();
    let plan = Plan::new(&ResizeSpec::new(Filter::LANCZOS3, (64, 48), (30, 100))).unwrap();
    let first = r.run(&plan, &input).unwrap();
    let other = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (64, 48), (100, 30))).unwrap();
    let between = r.run(&other, &input).unwrap();
    let again = r.run(&plan, &input).unwrap();
    assert_eq!(first, again, "a job after another shape gives the same pixels");
    assert_eq!((between.width, between.height), (100, 30));
}

#[test]
fn opaque_images_stay_exactly_opaque() {
    let input = Image::from_fn(61, 43, |x, y| [(x % 9) as f32 / 9.0, (y % 4) as f32 / 4.0, 0.5, 1.0]);
    for (filter, dst) in [(Filter::LANCZOS3, (29, 87)), (Filter::MITCHELL, (120, 20))] {
        let plan = Plan::new(&ResizeSpec::new(filter, (61, 43), dst)).unwrap();
        assert!(gpu().takes_image_path(&plan));
        let g = gpu().run(&plan, &input).unwrap();
        assert!(g.pixels.iter().all(|p| p[3] == 1.0), "{filter}: alpha left 1");
    }
    // Zero edges make an opaque image transparent at its borders.
    let mut spec = ResizeSpec::new(Filter::LANCZOS3, (61, 43), (29, 87));
    spec.edge = EdgeMode::Zero;
    let g = gpu().run(&Plan::new(&spec).unwrap(), &input).unwrap();
    assert!(g.pixels.iter().any(|p| p[3] < 0.999), "zero edges must show in alpha");
}

#[test]
fn one_band_never_exceeds_the_work_budget() {
    let mut r = GpuResampler::new(gpu().context());
    r.limits.max_work = 64 * 40 * 12; // 64 rows of a 40-wide, 12-tap pass
    let input = premultiplied(&random_image(80, 300, 14));
    let plan = Plan::new(&ResizeSpec::new(Filter::LANCZOS3, (80, 300), (40, 600))).unwrap();
    let job = f32_job(&r, &plan, &input, 2);
    // Horizontal: 480 tap evaluations a row, so 64-row bands over 300 rows.
    // Vertical (6 taps): 240 a row, so 128-row bands over 600 rows.
    let names = job.step_names();
    let count = |n: &str| names.iter().filter(|s| **s == n).count();
    assert_eq!((count("pass_h"), count("pass_v")), (5, 5), "{names:?}");
    let cpu = nyquist::cpu::resample(&plan, &input);
    let g = r.run(&plan, &input.convert::<f32>()).unwrap().convert::<f64>();
    assert!(max_abs_diff(&cpu, &g) <= 1e-5);
}

#[test]
fn run_into_reuses_the_callers_output_and_matches_run() {
    let input = premultiplied(&random_image(70, 50, 21)).convert::<f32>();
    let plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (70, 50), (33, 81))).unwrap();
    let fresh = gpu().run(&plan, &input).unwrap();
    let mut out = Image { width: 0, height: 0, pixels: Vec::new() };
    gpu().run_into(&plan, &input, &mut out).unwrap();
    assert_eq!(out, fresh);
    let at = out.pixels.as_ptr();
    // Stale values from another image must all be overwritten.
    out.pixels.iter_mut().for_each(|p| *p = [f32::NAN; 4]);
    gpu().run_into(&plan, &input, &mut out).unwrap();
    assert_eq!(out, fresh);
    assert_eq!(out.pixels.as_ptr(), at, "an output of the right size is overwritten in place");
    // RGBA8 likewise.
    let raw: Vec<u8> = (0..70 * 50 * 4).map(|i| (i * 37 % 251) as u8).collect();
    let conv = Rgba8Conv { decode: true, premultiply: true };
    let once = gpu().run_rgba8(&plan, &raw, conv).unwrap().unwrap();
    let mut out8 = vec![7u8; 33 * 81 * 4];
    gpu().run_rgba8_into(&plan, &raw, conv, &mut out8).unwrap().unwrap();
    assert_eq!(out8, once);
}

#[test]
fn cpu_adapters_read_the_output_buffer_in_place() {
    // GpuContext::new asks for mappable storage buffers on CPU adapters,
    // and the image path then maps its output instead of copying it.
    let ctx = gpu().context();
    let mappable = ctx.device.features().contains(wgpu::Features::MAPPABLE_PRIMARY_BUFFERS);
    if ctx.info.device_type == wgpu::DeviceType::Cpu {
        assert!(mappable, "a CPU adapter offers MAPPABLE_PRIMARY_BUFFERS and nyquist asks for it");
    }
    let plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (40, 30), (20, 60))).unwrap();
    let src = gpu().image_passes().source_texture((40, 30), wgpu::TextureFormat::Rgba8Unorm, &vec![9u8; 40 * 30 * 4]);
    let job = gpu().image_passes().prepare(&plan, &src, true, Rgba8Conv::default(), 2, &gpu().limits).unwrap();
    assert_eq!(job.out.usage().contains(wgpu::BufferUsages::MAP_READ), mappable);
}

#[test]
fn f32_uploads_are_read_in_place_unless_a_window_does_not_fit() {
    // Vertical first: the first pass reads the upload buffer itself, in
    // windows of source rows; with wrapping edges a band's taps reach the
    // far end, the window cannot fit 64 KiB, and the upload is copied into
    // a texture instead. Both agree with the reference.
    let mappable = gpu().context().device.features().contains(wgpu::Features::MAPPABLE_PRIMARY_BUFFERS);
    let input = premultiplied(&random_image(12, 2000, 33));
    // Resamplers of its own: last_steps is per resampler, and tests run
    // side by side.
    let whole = GpuResampler::new(gpu().context());
    let tight = banded();
    for edge in [EdgeMode::Clamp, EdgeMode::Wrap] {
        let mut spec = ResizeSpec::new(Filter::MITCHELL, (12, 2000), (8, 1000));
        spec.edge = edge;
        let mut plan = Plan::new(&spec).unwrap();
        plan.order = PassOrder::VerticalFirst;
        let cpu = nyquist::cpu::resample(&plan, &input);
        for (what, r) in [("whole", &whole), ("banded", &tight)] {
            let g = r.run(&plan, &input.convert::<f32>()).unwrap().convert::<f64>();
            assert!(max_abs_diff(&cpu, &g) <= 1e-5, "{what} {edge:?}: error {:e}", max_abs_diff(&cpu, &g));
            let steps = r.image_passes().last_steps();
            let copied = steps[0] == "copy";
            let expect = !mappable || (what == "banded" && edge == EdgeMode::Wrap);
            assert_eq!(copied, expect, "{what} {edge:?}: {steps:?}");
        }
    }
    // RGBA8 sources always go through a texture.
    let plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (12, 20), (8, 10))).unwrap();
    whole.run_rgba8(&plan, &vec![200u8; 12 * 20 * 4], Rgba8Conv::default()).unwrap().unwrap();
    assert_eq!(whole.image_passes().last_steps()[0], "copy");
}
