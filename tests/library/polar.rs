//! Polar (EWA) resampling: the GPU kernel against the f64 twin, the radial table's error against f64, and the
//! stiff cases: a huge downscale (partial sums over strips), a large
//! radius, an ellipse, tiles forced small, edges and non-finite input.
//!
//! Tolerance: an f32 sum of n taps errs by about n·2⁻²⁴·Σ|wx| at worst,
//! and the table's weights by its stated error (1e-7 smooth, 2e-5 of the
//! peak at a kink), both divided by Σw. Rounding errors mostly cancel: with
//! values in [0, 1] and up to 600 taps in a disc the kernels land near
//! 2e-6 (MEASURED lines), so 1e-5 is the bound.

use crate::common;

use common::{gpu, max_abs_diff, random_image};
use nyquist::filter::{Filter, FilterParams};
use nyquist::gpu::{GpuResampler, Tuning};
use nyquist::image::Image;
use nyquist::kernel::{Geometry, Kernel, Shape};
use nyquist::plan::{NonFinite, Plan, ResizeSpec};
use nyquist::polar::PolarPlan;
use nyquist::EdgeMode;

fn kernels() -> Vec<(String, Kernel)> {
    let named = |n: &str, p: FilterParams| Kernel::resolve(Some(n), &p, "mitchell").unwrap();
    let polar = || FilterParams { polar: true, ..FilterParams::default() };
    let mut v: Vec<(String, Kernel)> = [
        "ewa-lanczos",
        "ewa-lanczossharp",
        "ewa-lanczos4sharpest",
        "ewa-robidoux",
        "ewa-robidouxsharp",
        "ewa-hann",
        "ewa-ginseng",
        "ewa-jinc",
    ]
    .iter()
    .map(|n| (n.to_string(), named(n, FilterParams::default())))
    .collect();
    for n in ["mitchell", "lanczos3", "mks2013", "mks2021", "gaussian", "triangle", "mitchell-clamp", "lanczossharp"] {
        v.push((format!("{n} --polar"), named(n, polar())));
    }
    v.push(("lanczos3 --polar --taper 0.3".into(), named("lanczos3", FilterParams { taper: Some(0.3), ..polar() })));
    v
}

/// A width and height.
type Size = (usize, usize);

/// (name, source size, output size): down, up, an ellipse each way, a column.
const GEOMETRIES: &[(&str, Size, Size)] = &[
    ("down2", (64, 48), (32, 24)),
    ("down3.7", (74, 37), (20, 10)),
    ("up2.5", (20, 16), (50, 40)),
    ("ellipse", (60, 40), (90, 15)),
    ("1px-wide", (1, 40), (1, 17)),
];

fn check(what: &str, spec: &ResizeSpec, input: &Image<f64>, tol: f64) -> f64 {
    let plan = Plan::new(spec).unwrap();
    assert!(plan.is_polar());
    let cpu = nyquist::cpu::resample(&plan, input);
    let out = gpu().run(&plan, &input.convert::<f32>()).unwrap().convert::<f64>();
    let err = max_abs_diff(&cpu, &out);
    assert!(err <= tol, "{what}: GPU differs from the f64 twin by {err:e} (tolerance {tol:e})");
    err
}

#[test]
fn polar_gpu_matches_the_f64_twin_for_every_kernel_and_geometry() {
    let mut worst = (0.0f64, String::new());
    for (kname, k) in kernels() {
        let tol = 1e-5;
        for &(gname, src, dst) in GEOMETRIES {
            let mut input = random_image(src.0, src.1, 11);
            input.premultiply();
            let input = input.convert::<f32>().convert::<f64>();
            let e = check(&format!("{kname} {gname}"), &ResizeSpec::new(k, src, dst), &input, tol);
            if e > worst.0 {
                worst = (e, format!("{kname} {gname}"));
            }
        }
    }
    println!("MEASURED polar GPU against f64: worst {:.2e} ({})", worst.0, worst.1);
}

#[test]
fn radial_table_error_against_f64_is_as_stated() {
    let mut report = Vec::new();
    for (name, k) in kernels() {
        let pp = PolarPlan::new(&ResizeSpec::new(k, (8, 8), (8, 8))).unwrap();
        let lut = pp.lut();
        let r = pp.radius();
        let n = 200_000;
        let err = (0..n)
            .map(|i| {
                let x = r * (i as f64 + 0.37) / n as f64;
                (PolarPlan::lut_weight(&lut, r, x) - k.eval(x)).abs()
            })
            .fold(0.0f64, f64::max);
        let bound = if k.shape.clamp > 0.0 { 2e-5 } else { 1e-7 };
        assert!(err < bound, "{name}: the table errs by {err:e} (stated {bound:e})");
        report.push(format!("{name} {err:.1e}"));
    }
    println!("MEASURED radial table error against f64: {}", report.join(", "));
}

#[test]
fn huge_downscale_runs_as_partial_sums_without_a_radius_cap() {
    // 1200x30 -> 3x1: each output's box is about 2600 x 30 pixels, past the
    // loop budget, so the input runs in strips whose raw sums add up.
    let input = random_image(1200, 30, 5).convert::<f32>().convert::<f64>();
    let k = Kernel::resolve(Some("ewa-lanczos"), &FilterParams::default(), "mitchell").unwrap();
    let spec = ResizeSpec::new(k, (1200, 30), (3, 1));
    let pp = PolarPlan::new(&spec).unwrap();
    let bx = pp.x.reaches.iter().map(|r| r.count).max().unwrap();
    let by = pp.y.reaches.iter().map(|r| r.count).max().unwrap();
    assert!(u64::from(bx) * u64::from(by) > nyquist::gpu::LOOP_BUDGET, "the box must exceed the loop budget");
    let e = check("ewa-lanczos 1200x30 -> 3x1", &spec, &input, 1e-5);
    println!("MEASURED polar huge downscale (partial sums): {e:.2e}");
}

#[test]
fn large_radius_and_strong_ellipse_match_the_twin() {
    let jinc16 = Kernel {
        filter: Filter::Jinc { window: Some(nyquist::Window::Jinc), lobes: 16 },
        shape: Shape::NONE,
        geometry: Geometry::Polar,
    };
    let input = random_image(30, 24, 9).convert::<f32>().convert::<f64>();
    check("jinc-jinc16 up", &ResizeSpec::new(jinc16, (30, 24), (45, 40)), &input, 2e-4);
    let input = random_image(120, 20, 3).convert::<f32>().convert::<f64>();
    let k = Kernel::resolve(Some("ewa-robidoux"), &FilterParams::default(), "mitchell").unwrap();
    check("ewa-robidoux 10x down, 2x up", &ResizeSpec::new(k, (120, 20), (12, 40)), &input, 1e-5);
}

#[test]
fn small_tiles_and_strips_give_the_untiled_result() {
    let mut small = GpuResampler::with_tuning(gpu().context(), Tuning::for_adapter(&gpu().context().info));
    small.limits_mut().max_binding_bytes = 16 * 2 * 700;
    small.limits_mut().max_work = 5_000;
    let input = random_image(90, 70, 4).convert::<f32>();
    let k = Kernel::resolve(Some("ewa-lanczossharp"), &FilterParams::default(), "mitchell").unwrap();
    // Many tiles down and up; at 15x down each box outgrows a binding, so
    // the job runs as partial sums over strips.
    for dst in [(40, 30), (200, 150), (6, 5)] {
        let plan = Plan::new(&ResizeSpec::new(k, (90, 70), dst)).unwrap();
        let cpu = nyquist::cpu::resample(&plan, &input.convert::<f64>());
        let whole = gpu().run(&plan, &input).unwrap().convert::<f64>();
        let tiled = small.run(&plan, &input).unwrap().convert::<f64>();
        for (what, out) in [("whole", &whole), ("small tiles", &tiled)] {
            let e = max_abs_diff(&cpu, out);
            assert!(e < 1e-5, "{dst:?}: {what} differ from the twin by {e:e}");
        }
    }
}

#[test]
fn every_edge_mode_matches_the_twin() {
    let input = random_image(37, 29, 2).convert::<f32>().convert::<f64>();
    let k = Kernel::resolve(Some("ewa-lanczos"), &FilterParams::default(), "mitchell").unwrap();
    for edge in EdgeMode::ALL {
        for dst in [(15, 11), (80, 60)] {
            let spec = ResizeSpec { edge, crop: Some([-3.5, 2.0, 40.0, 20.0]), ..ResizeSpec::new(k, (37, 29), dst) };
            check(&format!("{} {dst:?}", edge.name()), &spec, &input, 1e-5);
        }
    }
}

#[test]
fn a_flat_image_comes_back_exactly_and_nan_stays_local() {
    let k = Kernel::resolve(Some("ewa-lanczossharp"), &FilterParams::default(), "mitchell").unwrap();
    for c in [0.3f32, 3.402_823e38, 1.175_494e-38, 1.192_093e-7] {
        let img = Image::<f32>::from_fn(50, 40, |_, _| [c, c, c, 1.0]);
        for dst in [(20, 16), (90, 70)] {
            let plan = Plan::new(&ResizeSpec::new(k, (50, 40), dst)).unwrap();
            let out = gpu().run(&plan, &img).unwrap();
            assert!(out.pixels.iter().all(|p| p[0] == c && p[3] == 1.0), "GPU {c:e} {dst:?}: not exact");
            let cpu = nyquist::cpu::resample(&plan, &img.convert::<f64>());
            assert!(cpu.pixels.iter().all(|p| p[0] == f64::from(c)), "twin {c:e} {dst:?}: not exact");
        }
    }
    // One NaN: only the outputs whose disc holds it are NaN, on both backends.
    let mut img = random_image(40, 30, 8).convert::<f32>();
    img.pixels[15 * 40 + 20][1] = f32::NAN;
    for policy in [NonFinite::Propagate, NonFinite::Zero] {
        let spec = ResizeSpec { nonfinite: policy, ..ResizeSpec::new(k, (40, 30), (20, 15)) };
        let plan = Plan::new(&spec).unwrap();
        let cpu = nyquist::cpu::resample(&plan, &img.convert::<f64>());
        let out = gpu().run(&plan, &img).unwrap();
        let nans = |i: &Image<f64>| i.pixels.iter().filter(|p| p[1].is_nan()).count();
        let g = out.convert::<f64>();
        assert_eq!(nans(&cpu), nans(&g), "{policy:?}: NaN outputs differ");
        assert!(policy == NonFinite::Zero || (nans(&cpu) > 0 && nans(&cpu) < 40), "{policy:?}: {} NaN", nans(&cpu));
        for (a, b) in cpu.pixels.iter().zip(&g.pixels) {
            assert!(a[1].is_nan() || (a[1] - b[1]).abs() < 1e-5 && (a[0] - b[0]).abs() < 1e-5);
        }
    }
}

#[test]
fn polar_stored_rgba8_matches_the_twin_within_one_lsb_in_both_lights() {
    use nyquist::image_io::{Channels, Depth, Layout, Light};
    use nyquist::resize::{resize_stored, Engine};
    let layout = Layout { channels: Channels::Rgba, depth: Depth::U8 };
    let mut rng = common::Rng::new(21);
    let raw: Vec<u8> = (0..48 * 40 * 4).map(|_| (rng.next_u64() >> 56) as u8).collect();
    let img = image::DynamicImage::ImageRgba8(image::ImageBuffer::from_raw(48, 40, raw).unwrap());
    for name in ["ewa-lanczossharp", "ewa-robidoux"] {
        let k = Kernel::resolve(Some(name), &FilterParams::default(), "mitchell").unwrap();
        for dst in [(20, 17), (100, 90)] {
            let plan = Plan::new(&ResizeSpec::new(k, (48, 40), dst)).unwrap();
            for light in [Light::Linear, Light::Stored] {
                let c = resize_stored(&img, &plan, light, layout, Engine::Cpu).unwrap().into_rgba8();
                let g = resize_stored(&img, &plan, light, layout, Engine::Gpu(gpu())).unwrap().into_rgba8();
                for (p, q) in c.pixels().zip(g.pixels()) {
                    let d = (0..4).map(|ch| (i32::from(p[ch]) - i32::from(q[ch])).abs()).max().unwrap();
                    assert!(d <= 1 || p[3] == 0, "{name} {dst:?} {light:?}: {p:?} against {q:?}");
                }
            }
        }
    }
}

/// Runs a prepared job and reads its RGBA f32 output (`out`, or the job's own).
fn read_job(job: &nyquist::gpu::PreparedJob, out: Option<&wgpu::Buffer>, (w, h): Size) -> Image<f64> {
    let ctx = gpu().context();
    let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    job.encode(&mut encoder);
    let buf = out.or(job.output()).expect("an output buffer");
    let flat: Vec<f32> = ctx.read_buffer(encoder, buf, w * h * 4).unwrap();
    let pixels = flat.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
    Image { width: w, height: h, pixels }.convert::<f64>()
}

#[test]
fn a_device_resident_polar_job_maps_edges_in_the_shader_as_the_host_gathers_them() {
    use nyquist::gpu::DeviceSource;
    use wgpu::util::DeviceExt;
    let ctx = gpu().context();
    let input = random_image(37, 29, 6).convert::<f32>();
    let src = ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("polar test src"),
        contents: bytemuck::cast_slice(&input.pixels),
        usage: wgpu::BufferUsages::STORAGE,
    });
    // Bindings of 20 source rows force bands, each binding a window of the
    // buffers that starts off the rows (offsets are aligned down).
    let mut banded = GpuResampler::with_tuning(ctx, Tuning::for_adapter(&ctx.info));
    banded.limits_mut().max_binding_bytes = 16 * 37 * 20;
    let k = Kernel::resolve(Some("ewa-lanczossharp"), &FilterParams::default(), "mitchell").unwrap();
    for edge in EdgeMode::ALL {
        for (dst, antiring, crop) in [((15, 11), 0.0, None), ((80, 61), 0.7, Some([-3.5, 2.0, 40.0, 20.0]))] {
            let spec = ResizeSpec { edge, antiring, crop, ..ResizeSpec::new(k, (37, 29), dst) };
            let plan = Plan::new(&spec).unwrap();
            let out = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("polar test dst"),
                size: (dst.0 * dst.1 * 16) as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let host = gpu().run(&plan, &input).unwrap().convert::<f64>();
            let name = edge.name();
            let buffer = DeviceSource::Buffer { channels: 4, src: &src, dst: &out };
            let whole = gpu().prepare(&plan, buffer).unwrap();
            let e = max_abs_diff(&host, &read_job(&whole, Some(&out), dst));
            assert!(e < 1e-6, "{name} {dst:?}: the device-resident job differs from the host's by {e:e}");
            if edge != EdgeMode::Wrap {
                let job = banded.prepare(&plan, buffer).unwrap();
                assert!(job.step_names().len() > 2, "{name} {dst:?}: {:?}", job.step_names());
                let e = max_abs_diff(&host, &read_job(&job, Some(&out), dst));
                assert!(e < 1e-6, "{name} {dst:?}: the banded job differs from the host's by {e:e}");
            }
            let from_host = banded.prepare(&plan, DeviceSource::Host(&input));
            if edge == EdgeMode::Wrap {
                // Wrapped top and bottom rows read both ends: no band fits.
                let e = from_host.unwrap_err().to_string();
                assert!(e.contains("wrap edges reach the far side"), "{e}");
            } else {
                let e = max_abs_diff(&host, &read_job(&from_host.unwrap(), None, dst));
                assert!(e < 1e-6, "{name} {dst:?}: the job from a host image differs from run() by {e:e}");
            }
        }
    }
    // Other channel counts and short buffers are refused in words.
    let plan = Plan::new(&ResizeSpec::new(k, (37, 29), (15, 11))).unwrap();
    let e = gpu().prepare(&plan, DeviceSource::Buffer { channels: 1, src: &src, dst: &src }).unwrap_err();
    assert!(e.to_string().contains("4 channels"), "{e}");
    let big = Plan::new(&ResizeSpec::new(k, (37, 29), (150, 110))).unwrap();
    let e = gpu().prepare(&big, DeviceSource::Buffer { channels: 4, src: &src, dst: &src }).unwrap_err();
    assert!(e.to_string().contains("the output buffer holds"), "{e}");
}

#[test]
fn a_polar_job_from_a_texture_matches_the_host_routes_in_f32_and_stored_rgba8() {
    use nyquist::gpu::image_pass::Rgba8Conv;
    use nyquist::gpu::DeviceSource;
    use nyquist::image_io::{Channels, Depth, Layout, Light};
    use nyquist::plan::TapGuard;
    use nyquist::resize::{resize_stored, Engine};
    let k = Kernel::resolve(Some("ewa-lanczossharp"), &FilterParams::default(), "mitchell").unwrap();
    // Working values from an Rgba32Float texture: the host run's values.
    let input = random_image(37, 29, 9).convert::<f32>();
    let tex = gpu().source_texture((37, 29), wgpu::TextureFormat::Rgba32Float, bytemuck::cast_slice(&input.pixels));
    for dst in [(15, 11), (80, 61)] {
        let plan = Plan::new(&ResizeSpec::new(k, (37, 29), dst)).unwrap();
        let source = DeviceSource::Texture {
            src: &tex,
            rgba8_out: false,
            conv: Rgba8Conv::default(),
            guard: TapGuard::Propagate,
        };
        let job = gpu().prepare(&plan, source).unwrap();
        assert_eq!(job.output_stride(), Some(dst.0));
        let e = max_abs_diff(&gpu().run(&plan, &input).unwrap().convert::<f64>(), &read_job(&job, None, dst));
        assert!(e < 1e-6, "{dst:?}: the texture job differs from run() by {e:e}");
    }
    // Stored RGBA8 in and out, converted on the device: within 1 LSB of the
    // CPU reference, in both lights.
    let mut rng = common::Rng::new(4);
    let raw: Vec<u8> = (0..37 * 29 * 4).map(|_| (rng.next_u64() >> 56) as u8).collect();
    let tex8 = gpu().source_texture((37, 29), wgpu::TextureFormat::Rgba8Unorm, &raw);
    let img = image::DynamicImage::ImageRgba8(image::ImageBuffer::from_raw(37, 29, raw).unwrap());
    let layout = Layout { channels: Channels::Rgba, depth: Depth::U8 };
    let ctx = gpu().context();
    for dst in [(15, 11), (80, 61)] {
        let plan = Plan::new(&ResizeSpec::new(k, (37, 29), dst)).unwrap();
        for light in [Light::Linear, Light::Stored] {
            let conv = Rgba8Conv { decode: light == Light::Linear, premultiply: true };
            let source = DeviceSource::Texture { src: &tex8, rgba8_out: true, conv, guard: TapGuard::Unneeded };
            let job = gpu().prepare(&plan, source).unwrap();
            let names = job.step_names();
            assert!(names.contains(&"polar"), "{names:?}");
            let stride = job.output_stride().unwrap();
            let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
            job.encode(&mut encoder);
            let words: Vec<u32> = ctx.read_buffer(encoder, job.output().unwrap(), stride * dst.1).unwrap();
            let bytes: Vec<u8> = bytemuck::cast_slice(&words).to_vec();
            let want = resize_stored(&img, &plan, light, layout, Engine::Cpu).unwrap().into_rgba8();
            for (i, p) in want.pixels().enumerate() {
                let (x, y) = (i % dst.0, i / dst.0);
                let q = &bytes[(y * stride + x) * 4..][..4];
                let d = (0..4).map(|c| (i32::from(p[c]) - i32::from(q[c])).abs()).max().unwrap();
                assert!(d <= 1 || p[3] == 0, "{dst:?} {light:?} at ({x}, {y}): {p:?} against {q:?}");
            }
        }
    }
}

#[test]
fn a_polar_job_past_the_work_limit_is_refused_before_any_work() {
    let p = FilterParams { sigma: Some(1000.0), polar: true, ..FilterParams::default() };
    let k = Kernel::resolve(Some("gaussian"), &p, "mitchell").unwrap();
    let e = Plan::new(&ResizeSpec::new(k, (512, 512), (4000, 4000))).unwrap_err();
    assert!(matches!(e, nyquist::plan::PlanError::Polar(nyquist::weights::WeightsError::TooMuchWork { .. })), "{e}");
    assert!(e.to_string().contains("too wide for this size"), "{e}");
}
