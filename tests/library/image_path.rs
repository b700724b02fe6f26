//! The image path (`shaders/resample_image.wgsl`): storage textures in,
//! storage buffers out, in row bands, against the f64 reference.

use crate::common;

use common::{buffer_gpu, dump_failure, gpu, max_abs_diff, random_image};
use nyquist::filter::Filter;
use nyquist::fused::{Schedule, MAX_SLOTS, SEGMENT_ROWS};
use nyquist::gpu::image_pass::{ImageJob, Rgba8Conv};
use nyquist::gpu::{DeviceSource, GpuResampler, PreparedJob, RowSync, Tuning};
use nyquist::image::Image;
use nyquist::image_io::{Channels, Depth, Layout, Light};
use nyquist::plan::{PassOrder, Plan, ResizeSpec, TapGuard};
use nyquist::resize::{resize_stored, Engine};
use nyquist::EdgeMode;

fn premultiplied(img: &Image<f64>) -> Image<f64> {
    let mut p = img.clone();
    p.premultiply();
    p.convert::<f32>().convert::<f64>()
}

/// The default routes on the test adapter.
fn defaults() -> Tuning {
    // Plain sums, so that f32 jobs give the bits these tests compare
    // across routes (the reference's own tests are in extremes.rs).
    Tuning { reference: false, ..Tuning::for_adapter(&gpu().context().info) }
}

/// A resampler on the test device taking the routes `tuning` chooses.
fn make(tuning: Tuning) -> GpuResampler {
    GpuResampler::with_tuning(gpu().context(), tuning)
}

/// `r` with bindings of 64 KiB, so that buffers of more than a few
/// hundred small rows run in several 64-row bands (and submissions split
/// after 20000 tap evaluations).
fn banded(mut r: GpuResampler) -> GpuResampler {
    r.limits_mut().max_binding_bytes = 65_536;
    r.limits_mut().max_work = 20_000;
    r
}

/// Routes that always run two passes (never the fused kernel), for tests
/// of the two-pass routes.
fn two_pass() -> Tuning {
    Tuning { fuse: false, ..defaults() }
}

/// Routes whose uploads go through the staging buffer, as on a GPU, never
/// into a texture the host writes in place (the default on CPU adapters
/// under Vulkan), for tests of the staging routes.
fn staged() -> Tuning {
    Tuning { host_write: false, ..defaults() }
}

/// Staged routes whose fused kernel never runs with its row barriers.
fn without_row_sync() -> Tuning {
    Tuning { row_sync: RowSync::Never, ..staged() }
}

/// The bits of every channel of `pixels`, for comparisons to the bit.
fn bits(pixels: &[[f32; 4]]) -> Vec<u32> {
    pixels.iter().flat_map(|p| p.map(f32::to_bits)).collect()
}

/// Whether `steps` ran the fused kernel (`pass_hv`).
fn fused(steps: &[&str]) -> bool {
    steps.iter().any(|s| s.starts_with("pass_hv"))
}

/// A bit-identity test's job: a premultiplied f32 image and stored RGBA8
/// bytes of `src` pixels (both from `seed`), and the spec to `dst` under
/// `edge`.
fn job_inputs(
    (edge, filter, src, dst): (EdgeMode, Filter, (usize, usize), (usize, usize)),
    seed: u64,
) -> (Image<f32>, Vec<u8>, ResizeSpec) {
    let input = premultiplied(&random_image(src.0, src.1, seed)).convert::<f32>();
    let raw: Vec<u8> = (0..src.0 * src.1 * 4).map(|i| ((i as u64 * (seed + 24)) % 251) as u8).collect();
    let mut spec = ResizeSpec::new(filter, src, dst);
    spec.edge = edge;
    (input, raw, spec)
}

/// `plan` bound to `input` in a source texture of its own.
fn f32_job(r: &GpuResampler, plan: &Plan, input: &Image<f64>, nonfinite: TapGuard) -> ImageJob {
    let src = r.source_texture(
        plan.spec.src,
        wgpu::TextureFormat::Rgba32Float,
        bytemuck::cast_slice(&input.convert::<f32>().pixels),
    );
    let source = DeviceSource::Texture { src: &src, rgba8_out: false, conv: Rgba8Conv::default(), guard: nonfinite };
    image_job(r.prepare(plan, source).unwrap())
}

/// The image-path job of a prepared texture job.
fn image_job(job: PreparedJob) -> ImageJob {
    match job {
        PreparedJob::Image(job, _) => job,
        other => panic!("a texture source took another path: {:?}", other.step_names()),
    }
}

#[test]
fn image_path_matches_cpu_for_every_edge_mode_shift_crop_and_band() {
    let small = banded(make(defaults()));
    // The same jobs as two passes: the fused kernel takes most of them.
    let (two, two_small) = (make(two_pass()), banded(make(two_pass())));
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
            for (what, r) in [("whole", gpu()), ("banded", &small), ("two-pass", &two), ("two-pass banded", &two_small)]
            {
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
    let job = f32_job(&small, &plan, &input, TapGuard::Propagate);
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
        let job = f32_job(gpu(), &plan, &input, TapGuard::Propagate);
        assert_eq!(job.step_names(), [if v { "pass_v" } else { "pass_h" }]);
    }
}

#[test]
fn second_passes_read_the_intermediate_buffer_unless_a_window_does_not_fit() {
    // An RGBA8 job: the vertical pass reads the horizontal pass's buffer.
    let whole = make(two_pass());
    let plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (40, 30), (20, 60))).unwrap();
    let src = whole.source_texture((40, 30), wgpu::TextureFormat::Rgba8Unorm, &vec![128u8; 40 * 30 * 4]);
    let conv = Rgba8Conv { decode: true, premultiply: true };
    let source = DeviceSource::Texture { src: &src, rgba8_out: true, conv, guard: TapGuard::Unneeded };
    let job = image_job(whole.prepare(&plan, source).unwrap());
    // pass_v stores single pixels: pass_pack turns its working values into
    // stored ones.
    assert_eq!(job.step_names(), ["pass_h", "pass_v", "pass_pack"]);
    assert!(job.dst == Some(nyquist::image_io::Layout::RGBA8) && job.size == (20, 60));
    // A 20x vertical downscale reads all 600 intermediate rows (300 KiB) for
    // its 30 output rows: in place with the default limits, through a copy
    // into a texture where one binding holds 64 KiB.
    let input = premultiplied(&random_image(40, 600, 31));
    let mut plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (40, 600), (20, 30))).unwrap();
    plan.order = PassOrder::HorizontalFirst;
    let cpu = nyquist::cpu::resample(&plan, &input);
    let tight = banded(make(two_pass()));
    for (r, copies) in [(&whole, 0), (&tight, 1)] {
        let job = f32_job(r, &plan, &input, TapGuard::Propagate);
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
        let job = f32_job(&tight, &plan, &input, TapGuard::Propagate);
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
    let small = banded(make(defaults()));
    for (filter, dst) in [(Filter::MITCHELL, (20, 180)), (Filter::LANCZOS3, (75, 41))] {
        let plan = Plan::new(&ResizeSpec::new(filter, (w, h), dst)).unwrap();
        for light in [Light::Linear, Light::Stored] {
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
    let r = make(defaults());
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
    let mut r = make(two_pass());
    r.limits_mut().max_work = 64 * 40 * 12; // 64 rows of a 40-wide, 12-tap pass
    let input = premultiplied(&random_image(80, 300, 14));
    let plan = Plan::new(&ResizeSpec::new(Filter::LANCZOS3, (80, 300), (40, 600))).unwrap();
    let job = f32_job(&r, &plan, &input, TapGuard::Unneeded);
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
    let src = gpu().source_texture((40, 30), wgpu::TextureFormat::Rgba8Unorm, &vec![9u8; 40 * 30 * 4]);
    let source =
        DeviceSource::Texture { src: &src, rgba8_out: true, conv: Rgba8Conv::default(), guard: TapGuard::Unneeded };
    let job = image_job(gpu().prepare(&plan, source).unwrap());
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
    let whole = make(staged());
    let tight = banded(make(staged()));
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

#[test]
fn fused_jobs_match_the_reference_and_the_two_pass_kernels() {
    // Both axes in one dispatch (pass_hv): every edge mode, down- and
    // upscales (up to 14 outputs in flight), trimmed lanczos rows (an
    // output on an input pixel keeps one tap), f32 and RGBA8, whole and in
    // bands of 128 rows (bindings of 256 KiB), from a source texture (a
    // staged f32 upload is copied into one: the fused kernel never reads a
    // buffer in place). The two-pass block kernels add the same nonzero
    // products in the same order.
    let narrow = |mut r: GpuResampler| {
        r.limits_mut().max_binding_bytes = 262_144;
        r
    };
    let whole = make(staged());
    let small = narrow(make(staged()));
    let (whole2, small2) = (make(two_pass()), narrow(make(two_pass())));
    let mut most_bands = 0;
    let mut most_slots = 0;
    let mut worst = (0.0f64, 0.0f64);
    for edge in EdgeMode::ALL {
        for (filter, src, dst) in [
            (Filter::MITCHELL, (53, 141), (26, 70)),
            (Filter::LANCZOS3, (53, 141), (120, 300)),
            (Filter::LANCZOS3, (53, 141), (60, 70)),
            (Filter::LANCZOS3, (37, 150), (50, 310)),
            (Filter::Box, (53, 141), (20, 13)),
            (Filter::Gaussian { sigma: 0.8 }, (53, 141), (40, 200)),
        ] {
            let input = premultiplied(&random_image(src.0, src.1, 41));
            let raw: Vec<u8> = (0..src.0 * src.1 * 4).map(|i| (i * 29 % 253) as u8).collect();
            let mut spec = ResizeSpec::new(filter, src, dst);
            spec.edge = edge;
            let mut plan = Plan::new(&spec).unwrap();
            plan.order = PassOrder::HorizontalFirst;
            let schedule = Schedule::new(&plan.v, SEGMENT_ROWS, MAX_SLOTS).expect("streams");
            most_slots = most_slots.max(schedule.slots);
            let cpu = nyquist::cpu::resample(&plan, &input);
            let routes = [("whole", &whole), ("banded", &small)];
            for ((what, r), r2) in routes.into_iter().zip([&whole2, &small2]) {
                let g = r.run(&plan, &input.convert::<f32>()).unwrap();
                let steps = r.image_passes().last_steps();
                let copied = steps[0] == "copy";
                let kernels = &steps[usize::from(copied)..];
                assert!(
                    kernels.iter().all(|s| s.starts_with("pass_hv")),
                    "{what} {edge:?} {filter} {dst:?}: {steps:?}"
                );
                assert!(copied, "{what}: {steps:?}");
                most_bands = most_bands.max(kernels.len());
                let g2 = r2.run(&plan, &input.convert::<f32>()).unwrap();
                assert!(!fused(&r2.image_passes().last_steps()));
                let err = max_abs_diff(&cpu, &g.convert::<f64>());
                let between = max_abs_diff(&g.convert::<f64>(), &g2.convert::<f64>());
                assert!(err <= 1e-5, "{what} {edge:?} {filter} {dst:?}: error {err:e}");
                assert!(between <= 1e-6, "{what} {edge:?} {filter} {dst:?}: {between:e} from two passes");
                worst = (worst.0.max(err), worst.1.max(between));
                let conv = Rgba8Conv { decode: true, premultiply: true };
                let fused8 = r.run_rgba8(&plan, &raw, conv).unwrap().unwrap();
                assert!(fused(&r.image_passes().last_steps()));
                let two8 = r2.run_rgba8(&plan, &raw, conv).unwrap().unwrap();
                let off = fused8.iter().zip(&two8).filter(|(a, b)| a != b).count();
                assert!(
                    fused8.iter().zip(&two8).all(|(&a, &b)| a.abs_diff(b) <= 1),
                    "{what} {edge:?} {filter} {dst:?}: rgba8 differs by more than 1"
                );
                if off > 0 {
                    eprintln!("MEASURED fused rgba8 {what} {edge:?} {filter} {dst:?}: {off} channels off by 1");
                }
            }
        }
    }
    eprintln!("MEASURED fused vs f64: worst {:e}; vs two passes: worst {:e}", worst.0, worst.1);
    assert!(most_bands >= 3, "some job ran in bands");
    assert!(most_slots >= 13, "an upscale kept {most_slots} outputs in flight at most");
}

#[test]
fn reach_changes_no_output_bit() {
    // Block kernels skip the products outside each output's reach: zero
    // weights times finite values, which add nothing. With the reach off
    // they walk the whole span; every output must agree to the bit, fused
    // and as two passes in both orders (the second pass reading the first
    // one's buffer), f32 and RGBA8. The images are finite and every span
    // is at most 24, so the two-pass jobs run the block kernels.
    // And so with sums from a reference pixel (f32 outputs), the fused
    // ones telescoped.
    for reference in [false, true] {
        let on = make(Tuning { reference, ..defaults() });
        let off = make(Tuning { reach: false, reference, ..defaults() });
        let two = Tuning { reference, ..two_pass() };
        let (on2, off2) = (make(two), make(Tuning { reach: false, ..two }));
        for job in [
            (EdgeMode::Renormalise, Filter::MITCHELL, (64, 96), (32, 48)),
            (EdgeMode::Clamp, Filter::MITCHELL, (40, 30), (80, 60)),
            (EdgeMode::Reflect, Filter::LANCZOS3, (53, 141), (120, 300)),
            (EdgeMode::Wrap, Filter::LANCZOS3, (90, 70), (37, 29)),
            (EdgeMode::Zero, Filter::Gaussian { sigma: 0.8 }, (53, 141), (40, 200)),
        ] {
            let (edge, filter, _, dst) = job;
            let (input, raw, spec) = job_inputs(job, 7);
            for (what, a, b, order) in [
                ("fused", &on, &off, PassOrder::HorizontalFirst),
                ("two-pass", &on2, &off2, PassOrder::HorizontalFirst),
                ("two-pass", &on2, &off2, PassOrder::VerticalFirst),
            ] {
                let mut plan = Plan::new(&spec).unwrap();
                plan.order = order;
                let (ga, gb) = (a.run(&plan, &input).unwrap(), b.run(&plan, &input).unwrap());
                let fused = fused(&a.image_passes().last_steps());
                assert_eq!(fused, what == "fused", "{what} {edge:?} {filter}: {:?}", a.image_passes().last_steps());
                assert!(
                    bits(&ga.pixels) == bits(&gb.pixels),
                    "{what} {order:?} {edge:?} {filter} {dst:?} reference {reference}: f32 outputs differ"
                );
                let conv = Rgba8Conv { decode: true, premultiply: true };
                let (a8, b8) = (
                    a.run_rgba8(&plan, &raw, conv).unwrap().unwrap(),
                    b.run_rgba8(&plan, &raw, conv).unwrap().unwrap(),
                );
                assert!(a8 == b8, "{what} {order:?} {edge:?} {filter} {dst:?}: rgba8 outputs differ");
            }
        }
    }
}

#[test]
fn row_sync_changes_no_output_bit() {
    // The fused kernel's barrier per step (on by default on CPU adapters)
    // changes only the order in which invocations run. Every output must
    // agree to the bit with and without it: from a source texture (as an
    // engine binds one), and host to host (through a texture copy, staged),
    // f32 and RGBA8; and both must match the reference. Rows of 7, 10, 38 and 68
    // blocks leave 57, 54, 26 and 60 of their last workgroup's 64
    // invocations past the row's end (the last job in a second
    // workgroup): those must store nothing.
    // With plain sums and with sums from a reference (telescoped).
    for reference in [false, true] {
        let on = make(Tuning { row_sync: RowSync::Always, reference, ..staged() });
        let off = make(Tuning { reference, ..without_row_sync() });
        for job in [
            (EdgeMode::Renormalise, Filter::MITCHELL, (53, 141), (26, 70)),
            (EdgeMode::Clamp, Filter::LANCZOS3, (37, 150), (40, 310)),
            (EdgeMode::Wrap, Filter::Gaussian { sigma: 0.8 }, (300, 90), (150, 200)),
            (EdgeMode::Reflect, Filter::MITCHELL, (540, 40), (270, 30)),
        ] {
            let (edge, filter, _, dst) = job;
            let (input, raw, spec) = job_inputs(job, 53);
            let mut plan = Plan::new(&spec).unwrap();
            plan.order = PassOrder::HorizontalFirst;
            let what = format!("{edge:?} {filter} {dst:?} reference {reference}");
            let resident = |r: &GpuResampler| {
                let job = f32_job(r, &plan, &input.convert::<f64>(), TapGuard::Unneeded);
                let kernels = job.step_names();
                assert!(kernels.iter().all(|s| s.starts_with("pass_hv")), "{what}: {kernels:?}");
                let ctx = gpu().context();
                let mut e = ctx.device.create_command_encoder(&Default::default());
                job.encode(&mut e);
                ctx.read_buffer::<[f32; 4]>(e, &job.out, dst.0 * dst.1).unwrap()
            };
            assert!(bits(&resident(&on)) == bits(&resident(&off)), "{what}: device-resident f32 outputs differ");
            let (a, b) = (on.run(&plan, &input).unwrap(), off.run(&plan, &input).unwrap());
            let (sa, sb) = (on.image_passes().last_steps(), off.image_passes().last_steps());
            assert!(sa[0] == "copy" && fused(&sa), "{what}: {sa:?}");
            assert!(sb[0] == "copy" && fused(&sb), "{what}: {sb:?}");
            assert!(bits(&a.pixels) == bits(&b.pixels), "{what}: host-to-host f32 outputs differ");
            let cpu = nyquist::cpu::resample(&plan, &input.convert::<f64>());
            let err = max_abs_diff(&cpu, &a.convert::<f64>());
            assert!(err <= 1e-5, "{what}: error {err:e} against the reference");
            let conv = Rgba8Conv { decode: true, premultiply: true };
            let a8 = on.run_rgba8(&plan, &raw, conv).unwrap().unwrap();
            assert!(fused(&on.image_passes().last_steps()), "{what}");
            let b8 = off.run_rgba8(&plan, &raw, conv).unwrap().unwrap();
            assert!(fused(&off.image_passes().last_steps()), "{what}");
            assert!(a8 == b8, "{what}: rgba8 outputs differ");
        }
    }
}

#[test]
fn host_written_sources_give_the_bits_of_staged_uploads() {
    // On a CPU adapter under Vulkan, run() writes each source straight into
    // a linear image the host maps (the default there), a fresh one or the
    // last job's, with no staging copy. Every output must be the same bits
    // as through the staging buffer: fused and two-pass jobs, widths of 37
    // to 300 pixels, an f32 source with a NaN (the per-output kernels),
    // RGBA8.
    let ctx = gpu().context();
    let in_place = ctx.info.device_type == wgpu::DeviceType::Cpu && ctx.info.backend == wgpu::Backend::Vulkan;
    let host = make(defaults());
    let staged = make(staged());
    for (job, order, nan) in [
        ((EdgeMode::Renormalise, Filter::MITCHELL, (53, 141), (26, 70)), PassOrder::HorizontalFirst, false),
        ((EdgeMode::Clamp, Filter::LANCZOS3, (37, 150), (40, 310)), PassOrder::HorizontalFirst, false),
        ((EdgeMode::Wrap, Filter::Gaussian { sigma: 0.8 }, (300, 90), (150, 200)), PassOrder::HorizontalFirst, false),
        ((EdgeMode::Reflect, Filter::MITCHELL, (61, 40), (30, 90)), PassOrder::VerticalFirst, false),
        ((EdgeMode::Clamp, Filter::LANCZOS3, (45, 60), (20, 30)), PassOrder::HorizontalFirst, true),
    ] {
        let (edge, filter, (sw, _), dst) = job;
        // Each job of a size gets other pixels, so that a write that never
        // reached the image would show.
        let inputs = [59, 60].map(|seed| {
            let (mut input, raw, spec) = job_inputs(job, seed);
            if nan {
                input.pixels[7 * sw + 11][2] = f32::NAN;
            }
            (input, raw, spec)
        });
        let mut plan = Plan::new(&inputs[0].2).unwrap();
        plan.order = order;
        let what = format!("{edge:?} {filter} {dst:?} {order:?}");
        for (round, (input, _, _)) in inputs.iter().enumerate() {
            let a = host.run(&plan, input).unwrap();
            let steps = host.image_passes().last_steps();
            if in_place {
                assert!(!steps.contains(&"copy"), "{what}, f32 job {round}: {steps:?}");
            }
            let b = staged.run(&plan, input).unwrap();
            assert!(bits(&a.pixels) == bits(&b.pixels), "{what}, f32 job {round}: outputs differ");
        }
        let input = &inputs[0].0;
        let cpu = nyquist::cpu::resample(&plan, &input.convert::<f64>());
        let g = host.run(&plan, input).unwrap().convert::<f64>();
        let (pa, pc) = (g.pixels.iter().flatten(), cpu.pixels.iter().flatten());
        assert!(
            pa.zip(pc).all(|(a, c)| (a - c).abs() <= 1e-5 || (a.is_nan() && c.is_nan())),
            "{what}: not the reference"
        );
        let conv = Rgba8Conv { decode: true, premultiply: true };
        for (round, (_, raw, _)) in inputs.iter().enumerate() {
            let a8 = host.run_rgba8(&plan, raw, conv).unwrap().unwrap();
            let steps = host.image_passes().last_steps();
            if in_place {
                assert!(!steps.contains(&"copy"), "{what}, rgba8 job {round}: {steps:?}");
            }
            let b8 = staged.run_rgba8(&plan, raw, conv).unwrap().unwrap();
            assert!(a8 == b8, "{what}, rgba8 job {round}: outputs differ");
        }
    }
}

#[test]
fn fused_jobs_read_f32_source_textures_too() {
    // pass_hv reading an rgba32float storage texture, as an engine's
    // texture is bound (run() also reads f32 sources from one: host-written
    // on CPU adapters under Vulkan, else a copy of the upload on devices
    // whose buffers do not map and for the row barriers).
    let input = premultiplied(&random_image(61, 90, 47));
    let plan = Plan::new(&ResizeSpec::new(Filter::LANCZOS3, (61, 90), (30, 170))).unwrap();
    let plain = make(defaults());
    let job = f32_job(&plain, &plan, &input, TapGuard::Unneeded);
    assert!(job.step_names().iter().all(|s| *s == "pass_hv"), "{:?}", job.step_names());
    let ctx = gpu().context();
    let mut e = ctx.device.create_command_encoder(&Default::default());
    job.encode(&mut e);
    let out: Vec<[f32; 4]> = ctx.read_buffer(e, &job.out, 30 * 170).unwrap();
    let g = Image { width: 30, height: 170, pixels: out }.convert::<f64>();
    let cpu = nyquist::cpu::resample(&plan, &input);
    assert!(max_abs_diff(&cpu, &g) <= 1e-5, "error {:e}", max_abs_diff(&cpu, &g));
}

#[test]
fn devices_with_default_limits_run_two_passes() {
    // WebGPU's default limits allow four storage textures per stage; the
    // fused kernel binds five. A device made with them still resamples.
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&Default::default())).expect("an adapter");
    let (device, queue) =
        pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            required_limits: wgpu::Limits::default(),
            ..Default::default()
        }))
        .expect("a device with default limits");
    assert_eq!(device.limits().max_storage_textures_per_shader_stage, 4);
    let ctx = nyquist::gpu::GpuContext::from_device(device, queue);
    let r = GpuResampler::new(&ctx);
    let input = premultiplied(&random_image(40, 60, 49));
    let plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (40, 60), (20, 30))).unwrap();
    let g = r.run(&plan, &input.convert::<f32>()).unwrap().convert::<f64>();
    let steps = r.image_passes().last_steps();
    assert!(steps.contains(&"pass_v") && !fused(&steps), "{steps:?}");
    let cpu = nyquist::cpu::resample(&plan, &input);
    assert!(max_abs_diff(&cpu, &g) <= 1e-5);
}

#[test]
fn jobs_the_fused_kernel_cannot_take_run_as_two_passes() {
    let input = premultiplied(&random_image(40, 60, 43));
    let r = make(defaults());
    let run = |plan: &Plan, img: &Image<f64>| {
        let g = r.run(plan, &img.convert::<f32>()).unwrap().convert::<f64>();
        let cpu = nyquist::cpu::resample(plan, img);
        let steps = r.image_passes().last_steps();
        (g, cpu, steps)
    };
    // Vertical first; a 5x upscale with more outputs in flight than slots;
    // zero edges with a crop past the image (outputs without taps).
    let mut vfirst = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (40, 60), (20, 30))).unwrap();
    vfirst.order = PassOrder::VerticalFirst;
    let many = Plan::new(&ResizeSpec::new(Filter::LANCZOS3, (40, 60), (20, 300))).unwrap();
    let mut spec = ResizeSpec::new(Filter::MITCHELL, (40, 60), (20, 30));
    spec.edge = EdgeMode::Zero;
    spec.crop = Some([0.0, -30.0, 40.0, 60.0]);
    let mut empty = Plan::new(&spec).unwrap();
    empty.order = PassOrder::HorizontalFirst;
    assert!(empty.v.rows.iter().any(|r| r.count == 0));
    assert!(Schedule::new(&many.v, SEGMENT_ROWS, MAX_SLOTS).is_none());
    for (what, plan) in [("vertical first", &vfirst), ("many in flight", &many), ("no taps", &empty)] {
        let (g, cpu, steps) = run(plan, &input);
        assert!(!fused(&steps) && steps.contains(&"pass_v"), "{what}: {steps:?}");
        assert!(max_abs_diff(&cpu, &g) <= 1e-5, "{what}");
    }
    // A NaN under the propagating policy needs the one-output kernels.
    let mut bad = input.clone();
    bad.pixels[100][1] = f64::NAN;
    let plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (40, 60), (20, 30))).unwrap();
    let (g, cpu, steps) = run(&plan, &bad);
    assert!(!fused(&steps), "{steps:?}");
    assert!(g.pixels.iter().zip(&cpu.pixels).all(|(p, q)| (0..4).all(|c| p[c].is_nan() == q[c].is_nan())));
    // The same plan on a clean image fuses (after the upload's copy into a
    // texture, where the row barriers are on).
    let steps = run(&plan, &input).2;
    let kernels = &steps[usize::from(steps[0] == "copy")..];
    assert!(!kernels.is_empty() && kernels.iter().all(|s| s.starts_with("pass_hv")), "{steps:?}");
}

#[test]
fn host_sources_prepare_once_give_the_bits_of_run_and_keep_the_nonfinite_policy() {
    // DeviceSource::Host uploads the image once into a texture the job
    // keeps; encoded twice, the job writes the bits run() gives, finite or
    // with a NaN (then the per-output kernels propagate it), and a NaN under
    // --nonfinite error or a source of the wrong size is refused.
    let ctx = gpu().context();
    let r = make(defaults());
    let mut input = premultiplied(&random_image(53, 141, 71)).convert::<f32>();
    let spec = ResizeSpec::new(Filter::MITCHELL, (53, 141), (26, 70));
    let plan = Plan::new(&spec).unwrap();
    for nan in [false, true] {
        if nan {
            input.pixels[53 * 70 + 20] = [f32::NAN, 0.5, 0.5, 1.0];
        }
        let job = r.prepare(&plan, DeviceSource::Host(&input)).unwrap();
        assert_eq!(fused(&job.step_names()), !nan, "nan {nan}: {:?}", job.step_names());
        let out = job.output().expect("the job owns its output");
        let read = || {
            let mut e = ctx.device.create_command_encoder(&Default::default());
            job.encode(&mut e);
            ctx.read_buffer::<[f32; 4]>(e, out, 26 * 70).unwrap()
        };
        let (a, b) = (read(), read());
        let want = r.run(&plan, &input).unwrap();
        assert!(bits(&a) == bits(&want.pixels) && bits(&b) == bits(&a), "nan {nan}: prepared job differs from run()");
        assert_eq!(a.iter().any(|p| p[0].is_nan()), nan);
    }
    let mut refuse = spec;
    refuse.nonfinite = nyquist::plan::NonFinite::Error;
    let e = r.prepare(&Plan::new(&refuse).unwrap(), DeviceSource::Host(&input)).unwrap_err();
    assert!(matches!(e, nyquist::gpu::GpuError::NonFinite(20, 70)), "{e}");
    let small = Image::<f32>::new(10, 10);
    assert!(r.prepare(&plan, DeviceSource::Host(&small)).is_err());
}
