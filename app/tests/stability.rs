//! Stiff and extreme cases (docs/accuracy.md): each either agrees with the f64
//! reference to a stated bound or is refused with a typed error. Random
//! jobs are in `properties.rs`, fuzzing in `fuzz.rs`.

#[path = "../../tests/common/mod.rs"]
mod common;

use common::{f32_bound, gpu, max_abs_diff, random_image};
use nyquist::cpu::zoneplate::{render, RenderSpec, Spp};
use nyquist::filter::{sinc, Filter, FilterParams, Window};
use nyquist::gpu::{DeviceSource, GpuZonePlate};
use nyquist::image::Image;
use nyquist::plan::{Plan, PlanError, ResizeSpec};
use nyquist::stream;
use nyquist::zoneplate::pattern::Pattern;
use nyquist::zoneplate::ZonePlate;
use nyquist::EdgeMode;

fn zp_gpu() -> &'static GpuZonePlate {
    static G: std::sync::OnceLock<GpuZonePlate> = std::sync::OnceLock::new();
    G.get_or_init(|| GpuZonePlate::new(gpu().context()))
}

fn gpu_vs_cpu(spec: &ResizeSpec, input: &Image<f64>) -> (f64, f64) {
    let plan = Plan::new(spec).unwrap();
    let cpu = nyquist::cpu::resample(&plan, input);
    let g = gpu().run(&plan, &input.convert::<f32>()).unwrap().convert::<f64>();
    assert!(g.pixels.iter().flatten().all(|v| v.is_finite()), "{spec:?}: non-finite GPU output");
    (max_abs_diff(&cpu, &g), f32_bound(&plan))
}

#[test]
fn kernels_near_their_singular_points_are_finite_and_exact_in_f64() {
    // sinc at 0, near 0, at the f32 values nearest to integers, far out.
    assert_eq!(sinc(0.0), 1.0);
    assert!((sinc(1e-8) - 1.0).abs() < 1e-15);
    let mut worst = 0.0f64;
    for n in 1..20 {
        for x in [f64::from((n as f32) - 1e-7 * n as f32), f64::from((n as f32) + 1e-7 * n as f32)] {
            let want = (std::f64::consts::PI * x).sin() / (std::f64::consts::PI * x);
            assert!((sinc(x) - want).abs() < 1e-12, "sinc({x})");
            worst = worst.max((sinc(x) - want).abs());
        }
    }
    eprintln!("MEASURED f64 sinc near integers vs closed form: worst {worst:e}");
    let far = 1e6 + 0.5;
    assert!((sinc(far) - 1.0 / (std::f64::consts::PI * far)).abs() < 1e-15);
    for lobes in [1, 32] {
        let f = Filter::WindowedSinc { window: Window::Lanczos, lobes };
        let r = f64::from(lobes);
        assert_eq!(f.eval(0.0), 1.0);
        assert_eq!(f.eval(r), 0.0);
        assert!(f.eval(r - 1e-9).abs() < 1e-8);
    }
    for beta in [0.0, 50.0] {
        let f = Filter::WindowedSinc { window: Window::Kaiser { beta }, lobes: 3 };
        for i in 0..=300 {
            let v = f.eval(f64::from(i) / 100.0);
            assert!(v.is_finite(), "kaiser β={beta} at {}", f64::from(i) / 100.0);
        }
        assert!((f.eval(0.0) - 1.0).abs() < 1e-12);
    }
}

#[test]
fn gpu_kernels_at_their_singular_points_match_the_twin() {
    // The zone plate evaluates the kernels on the GPU at thousands of f32
    // arguments, exact multiples of 1/8192 px (integers among them).
    let n = |name: &str, p: FilterParams| Filter::from_name(name, &p).unwrap();
    for f in [
        n("lanczos", FilterParams { lobes: Some(1), ..Default::default() }),
        n("lanczos", FilterParams { lobes: Some(32), ..Default::default() }),
        n("kaiser", FilterParams { beta: Some(0.0), ..Default::default() }),
        n("kaiser", FilterParams { beta: Some(50.0), ..Default::default() }),
        Filter::Sinc { lobes: 4 },
    ] {
        let spec = RenderSpec {
            plate: ZonePlate::new(6, 6).unwrap(),
            filter: f,
            pattern: Pattern::Grid,
            seed: 0,
            spp: Spp::Uniform(4),
        };
        let (c, _) = render(&spec);
        let (g, _) = zp_gpu().render(&spec).unwrap();
        let err = c.max_abs_diff(&g);
        assert!(err <= 1e-5, "{f}: GPU vs twin {err:e}");
        eprintln!("MEASURED zone plate with {f}: GPU vs twin {err:e}");
    }
}

#[test]
fn extreme_cubics_never_divide_by_zero_and_match_the_reference() {
    let vals = [-2.0, 0.0, 1.0 / 3.0, 1.0, 5.0, 10.0];
    let input = random_image(23, 17, 3).convert::<f32>().convert::<f64>();
    let mut guarded = 0;
    let (mut worst, mut worst_abs) = (0.0f64, 0.0f64);
    for b in vals {
        for c in vals {
            for dst in [(23, 17), (50, 40), (9, 7)] {
                let mut spec = ResizeSpec::new(Filter::Cubic { b, c }, (23, 17), dst);
                spec.shift = (0.37, -0.21);
                let plan = Plan::new(&spec).unwrap();
                guarded += plan.guarded_rows();
                for t in [&plan.h, &plan.v] {
                    assert!(t.weights.iter().all(|w| w.is_finite()), "B={b} C={c}: non-finite weight");
                }
                let (err, bound) = gpu_vs_cpu(&spec, &input);
                assert!(err <= bound.max(1e-6), "B={b} C={c} {dst:?}: error {err:e} > {bound:e}");
                worst = worst.max(err / bound.max(1e-6));
                worst_abs = worst_abs.max(err);
            }
        }
    }
    eprintln!("MEASURED extreme cubics: {guarded} rows guarded over 108 jobs, worst error {worst_abs:e}, worst error/bound {worst:.3}");
}

#[test]
fn extreme_scale_factors_agree_with_the_reference() {
    type Size = (usize, usize);
    let cases: Vec<(&str, Size, Size)> = vec![
        ("strip 100000x1 -> 10x1", (100_000, 1), (10, 1)),
        // 140000 taps in one row: past lavapipe's 65535 loop iterations,
        // so the row runs in chunks (it was silently cut short before).
        ("strip 140000x1 -> 1x1", (140_000, 1), (1, 1)),
        ("strip 1x140000 -> 1x1", (1, 140_000), (1, 1)),
        ("1000x both axes", (2000, 2000), (2, 2)),
        ("10000x horizontally", (20_000, 3), (2, 3)),
        ("10000x vertically", (3, 20_000), (3, 2)),
        ("2x2 -> 2000x2000", (2, 2), (2000, 2000)),
        ("1x1 -> 1x1", (1, 1), (1, 1)),
        ("1x1 -> 64x64", (1, 1), (64, 64)),
        ("Nx1", (300, 1), (77, 1)),
        ("1xN", (1, 300), (1, 910)),
    ];
    for (name, src, dst) in cases {
        let mut worst = 0.0f64;
        let input = Image::from_fn(src.0, src.1, |x, y| {
            let v = ((x * 31 + y * 17) % 97) as f64 / 96.0;
            [v, 1.0 - v, 0.5, 1.0]
        });
        for filter in [Filter::LANCZOS3, Filter::MITCHELL, Filter::Box] {
            let mut spec = ResizeSpec::new(filter, src, dst);
            spec.force_both_passes = true;
            let (err, bound) = gpu_vs_cpu(&spec, &input);
            // Thousands of taps: the f32 bound grows with n (see f32_bound).
            assert!(err <= bound.max(1e-6), "{name} {filter}: error {err:e} > {bound:e}");
            worst = worst.max(err);
        }
        eprintln!("MEASURED {name}: worst error {worst:e} over lanczos3, mitchell, box");
    }
}

#[test]
fn outputs_past_the_documented_limits_are_typed_errors() {
    let too_wide = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (10, 10), ((1 << 20) + 1, 1)));
    assert!(matches!(too_wide, Err(PlanError::TooLarge(..))));
    let too_many = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (10, 10), (1 << 15, 1 << 15)));
    assert!(matches!(too_many, Err(PlanError::TooLarge(..))));
    let empty = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (0, 10), (5, 5)));
    assert!(matches!(empty, Err(PlanError::EmptySize(..))));
    // Device-resident jobs cannot chunk rows past the loop budget: refused,
    // not silently cut short (run() chunks them instead).
    let long = Plan::new(&ResizeSpec::new(Filter::Box, (140_000, 1), (1, 1))).unwrap();
    let dev = &gpu().context().device;
    let buf = |n: u64| {
        dev.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: n,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        })
    };
    let job = gpu().prepare(&long, DeviceSource::Buffer { channels: 1, src: &buf(140_000 * 4), dst: &buf(16) });
    assert!(matches!(job, Err(nyquist::gpu::GpuError::TooLarge(_))), "{:?}", job.err());
    // A kernel too wide for its ratio: lanczos64 downscaling 10⁶×.
    let wide = Filter::WindowedSinc { window: Window::Lanczos, lobes: 64 };
    let mut spec = ResizeSpec::new(wide, (1_000_000, 1), (1, 1));
    spec.crop = Some([0.0, 0.0, 1e9, 1.0]);
    assert!(matches!(Plan::new(&spec), Err(PlanError::Weights { .. })));
}

#[test]
fn a_shift_or_crop_a_million_pixels_out_keeps_its_sub_pixel_part() {
    // With wrap edges, a window at 1e6 + 0.25 equals one at (1e6 mod 64) + 0.25.
    let input = random_image(64, 64, 9).convert::<f32>().convert::<f64>();
    let far = 1_000_000.0 + 0.25;
    let near = (1_000_000 % 64) as f64 + 0.25;
    let run = |x0: f64, shift: f64| {
        let mut spec = ResizeSpec::new(Filter::LANCZOS3, (64, 64), (40, 40));
        spec.edge = EdgeMode::Wrap;
        spec.crop = Some([x0, 3.0, 48.0, 48.0]);
        spec.shift = (shift, 0.0);
        let plan = Plan::new(&spec).unwrap();
        let g = gpu().run(&plan, &input.convert::<f32>()).unwrap().convert::<f64>();
        (nyquist::cpu::resample(&plan, &input), g)
    };
    let (cpu_far, gpu_far) = run(far, 0.0);
    let (cpu_near, _) = run(near, 0.0);
    assert!(max_abs_diff(&cpu_far, &cpu_near) < 1e-9, "the f64 reference loses the sub-pixel part far out");
    assert!(max_abs_diff(&cpu_far, &gpu_far) < 1e-5);
    let (cpu_shift, gpu_shift) = run(0.0, far);
    let (cpu_shift_near, _) = run(0.0, near);
    assert!(max_abs_diff(&cpu_shift, &cpu_shift_near) < 1e-9, "a far shift loses its sub-pixel part");
    assert!(max_abs_diff(&cpu_shift, &gpu_shift) < 1e-5);
    eprintln!(
        "MEASURED crop/shift at 1e6 + 0.25: far vs near (f64) {:e} / {:e}, GPU vs f64 {:e} / {:e}",
        max_abs_diff(&cpu_far, &cpu_near),
        max_abs_diff(&cpu_shift, &cpu_shift_near),
        max_abs_diff(&cpu_far, &gpu_far),
        max_abs_diff(&cpu_shift, &gpu_shift)
    );
}

#[test]
fn the_zone_plate_at_the_edges_of_its_range() {
    for (name, zp, spp, bound) in [
        ("radius 1e5", ZonePlate::with(32, 32, 1e-4, Some((100_000.0, 0.0))).unwrap(), 4, 1e-4),
        ("k = 1e-9", ZonePlate::with(32, 32, 1e-9, None).unwrap(), 4, 1e-5),
        ("past Nyquist everywhere", ZonePlate::with(32, 32, 50.0, None).unwrap(), 4, 1e-4),
        ("spp 1024", ZonePlate::new(16, 16).unwrap(), 1024, 1e-5),
    ] {
        let spec = RenderSpec {
            plate: zp,
            filter: Filter::MITCHELL,
            pattern: Pattern::Jitter,
            seed: 4,
            spp: Spp::Uniform(spp),
        };
        let (c, _) = render(&spec);
        let (g, _) = zp_gpu().render(&spec).unwrap();
        let err = c.max_abs_diff(&g);
        assert!(err <= bound, "{name}: GPU vs twin {err:e}");
        eprintln!("MEASURED zone plate {name}: GPU vs twin {err:e} (bound {bound:e})");
    }
}

#[test]
fn integer_outputs_clamp_round_and_round_trip_exactly() {
    use nyquist::image_io::{Channels, Depth, Layout, Light};
    use nyquist::resize::{resize_stored, Engine};
    // A hard step: lanczos rings above 255 and below 0, and must clamp.
    let step = image::DynamicImage::ImageRgb8(image::RgbImage::from_fn(40, 8, |x, _| {
        if x < 20 {
            image::Rgb([0, 0, 0])
        } else {
            image::Rgb([255, 255, 255])
        }
    }));
    let plan = Plan::new(&ResizeSpec::new(Filter::Sinc { lobes: 8 }, (40, 8), (97, 8))).unwrap();
    let layout = Layout { channels: Channels::Rgb, depth: Depth::U8 };
    let out = resize_stored(&step, &plan, Light::Stored, layout, Engine::Gpu(gpu())).unwrap().into_rgb8();
    assert!(out.pixels().any(|p| p[0] == 255) && out.pixels().any(|p| p[0] == 0), "overshoot is clamped, not wrapped");
    // Scale 1 with both passes forced reproduces u8 and u16 exactly.
    let mut spec = ResizeSpec::new(Filter::CATMULL_ROM, (31, 9), (31, 9));
    spec.force_both_passes = true;
    let plan = Plan::new(&spec).unwrap();
    let u8img = image::DynamicImage::ImageRgba8(image::RgbaImage::from_fn(31, 9, |x, y| {
        image::Rgba([(x * 8) as u8, (y * 28) as u8, ((x * y) % 256) as u8, 255])
    }));
    let u16img = image::DynamicImage::ImageRgb16(image::ImageBuffer::from_fn(31, 9, |x, y| {
        image::Rgb([(x * 2100) as u16, (y * 7000) as u16, ((x * y * 97) % 65536) as u16])
    }));
    for (img, layout) in [
        (&u8img, Layout { channels: Channels::Rgba, depth: Depth::U8 }),
        (&u16img, Layout { channels: Channels::Rgb, depth: Depth::U16 }),
    ] {
        for light in [Light::Linear, Light::Stored] {
            let out = resize_stored(img, &plan, light, layout, Engine::Gpu(gpu())).unwrap();
            assert_eq!(out.as_bytes(), img.as_bytes(), "{layout:?} {light:?}: round trip at scale 1");
        }
    }
}

/// An image with NaN, ±Inf, a denormal and ±1e30 at known places.
fn with_specials() -> (Image<f64>, Vec<(usize, usize, usize)>) {
    let mut img = random_image(40, 30, 77).convert::<f32>().convert::<f64>();
    let bad = vec![(10, 10, 0), (30, 5, 1), (5, 25, 2), (33, 22, 3)];
    let set = |img: &mut Image<f64>, x: usize, y: usize, c: usize, v: f64| img.pixels[y * 40 + x][c] = v;
    set(&mut img, 10, 10, 0, f64::NAN);
    set(&mut img, 30, 5, 1, f64::INFINITY);
    set(&mut img, 5, 25, 2, f64::NEG_INFINITY);
    set(&mut img, 33, 22, 3, f64::NAN); // in alpha
    set(&mut img, 20, 20, 0, 1e-40); // denormal in f32 too
    set(&mut img, 2, 2, 1, 1e30);
    set(&mut img, 37, 27, 2, -1e30);
    (img, bad)
}

#[test]
fn non_finite_input_affects_only_the_outputs_whose_support_holds_it() {
    use nyquist::plan::NonFinite;
    let (img, bad) = with_specials();
    for filter in [Filter::LANCZOS3, Filter::MITCHELL, Filter::Box] {
        let mut spec = ResizeSpec::new(filter, (40, 30), (23, 47));
        spec.force_both_passes = true;
        let plan = Plan::new(&spec).unwrap();
        // The expected NaN set: output (x, y, c) whose taps reach a bad (i, j, c).
        let reach = |t: &nyquist::weights::WeightTable, o: usize, i: usize| {
            let r = t.rows[o];
            (r.first..r.first + i64::from(r.count)).any(|j| t.edge.map(j, t.n_in as i64) == i as i64)
        };
        let expected = |x: usize, y: usize, c: usize| {
            bad.iter().any(|&(i, j, bc)| bc == c && reach(&plan.h, x, i) && reach(&plan.v, y, j))
        };
        let cpu = nyquist::cpu::resample(&plan, &img);
        for (path, r) in common::gpu_paths() {
            let g = r.run(&plan, &img.convert::<f32>()).unwrap().convert::<f64>();
            let mut affected = 0;
            let mut worst_rel = 0.0f64;
            for y in 0..47 {
                for x in 0..23 {
                    for c in 0..4 {
                        let (a, b) = (cpu.get(x, y)[c], g.get(x, y)[c]);
                        let want = expected(x, y, c);
                        assert_eq!(a.is_nan(), want, "{filter} cpu ({x},{y},{c}) = {a}");
                        assert_eq!(b.is_nan(), want, "{path} {filter} gpu ({x},{y},{c}) = {b}");
                        if !want {
                            // ±1e30 inputs: the error scales with the values summed.
                            assert!((a - b).abs() <= 1e-5 * a.abs().max(1.0), "{filter} ({x},{y},{c}): {a} vs {b}");
                            worst_rel = worst_rel.max((a - b).abs() / a.abs().max(1.0));
                        }
                        affected += usize::from(want);
                    }
                }
            }
            assert!(affected > 0 && affected < 23 * 47, "{filter}: the bad values reach some, not all, outputs");
            eprintln!("MEASURED non-finite input, {path}, {filter}: {affected} NaN outputs as expected, others within relative {worst_rel:e}");
        }
        // zero: they read as 0, nothing is NaN, and both sides agree.
        let mut zspec = spec.clone();
        zspec.nonfinite = NonFinite::Zero;
        let zplan = Plan::new(&zspec).unwrap();
        let zc = nyquist::cpu::resample(&zplan, &img);
        for (path, r) in common::gpu_paths() {
            let zg = r.run(&zplan, &img.convert::<f32>()).unwrap().convert::<f64>();
            assert!(
                zg.pixels.iter().flatten().all(|v| v.is_finite()),
                "{path} {filter}: zero policy left a non-finite value"
            );
            for (p, q) in zc.pixels.iter().zip(&zg.pixels) {
                for c in 0..4 {
                    assert!((p[c] - q[c]).abs() <= 1e-5 * p[c].abs().max(1.0), "{path} {filter}");
                }
            }
            // error: refused with the first position in row order.
            let mut espec = spec.clone();
            espec.nonfinite = NonFinite::Error;
            let e = r.run(&Plan::new(&espec).unwrap(), &img.convert::<f32>()).unwrap_err();
            assert!(matches!(e, nyquist::gpu::GpuError::NonFinite(30, 5)), "{path}: {e}");
        }
    }
}

#[test]
fn nonfinite_policies_from_the_command_line() {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (img, _) = with_specials();
    let raw: Vec<f32> = img.pixels.iter().flat_map(|p| p.map(|v| v as f32)).collect();
    let src = d.path().join("specials.exr");
    image::DynamicImage::ImageRgba32F(image::Rgba32FImage::from_raw(40, 30, raw).unwrap()).save(&src).unwrap();
    let run = |policy: &str, out: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_nyquist"))
            .args([
                "resize",
                src.to_str().unwrap(),
                "-o",
                d.path().join(out).to_str().unwrap(),
                "--size",
                "20x15",
                "--nonfinite",
                policy,
                "-q",
            ])
            .output()
            .unwrap()
    };
    let o = run("error", "e.exr");
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("non-finite input value"));
    assert!(!d.path().join("e.exr").exists());
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_nyquist"))
        .args([
            "resize",
            src.to_str().unwrap(),
            "-o",
            d.path().join("c.exr").to_str().unwrap(),
            "--size",
            "20x15",
            "--nonfinite",
            "error",
            "--backend",
            "cpu",
            "-q",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "the CPU reference refuses too");
    assert!(run("zero", "z.exr").status.success());
    let z = image::open(d.path().join("z.exr")).unwrap().into_rgba32f();
    assert!(z.as_raw().iter().all(|v| v.is_finite()));
    assert!(run("propagate", "p.exr").status.success());
    let p = image::open(d.path().join("p.exr")).unwrap().into_rgba32f();
    let nans = p.as_raw().iter().filter(|v| v.is_nan()).count();
    assert!(nans > 0 && nans < p.as_raw().len() / 2, "{nans} NaN samples");
}

#[test]
fn gpu_kernels_match_f64_at_the_same_f32_arguments() {
    // The WGSL kernels run in f32 with our own sine (a polynomial on
    // arguments reduced to [−π/2, π/2], never outside [−π, π]); they must
    // match f64 evaluated at the very same f32 argument. Error sources: the
    // f32 reduction and product π·r (relative 2⁻²³), the polynomial (1e-9),
    // the window's own f32 terms. Bound: 2e-6 absolute.
    let n = |name: &str, p: FilterParams| Filter::from_name(name, &p).unwrap();
    let mut xs: Vec<f32> = vec![0.0, 1e-8, -1e-8, 1e-4, 0.5, -0.5, 1_000_000.5, -1_000_000.5];
    for k in 1..=40 {
        let k = k as f32;
        xs.extend([k, -k, k.next_up(), k.next_down(), k + 1e-7 * k, k - 1e-7 * k, k / 3.0, k + 0.5]);
    }
    let filters = [
        n("lanczos", FilterParams { lobes: Some(1), ..Default::default() }),
        n("lanczos", FilterParams { lobes: Some(32), ..Default::default() }),
        Filter::Sinc { lobes: 64 },
        n("kaiser", FilterParams { beta: Some(0.0), ..Default::default() }),
        n("kaiser", FilterParams { beta: Some(50.0), ..Default::default() }),
        n("hann", FilterParams { lobes: Some(8), ..Default::default() }),
        n("blackman", FilterParams::default()),
        Filter::MITCHELL,
        Filter::Cubic { b: 10.0, c: -2.0 },
        Filter::Gaussian { sigma: 0.5 },
        Filter::Box,
        Filter::Triangle,
        // J1 from its rational form (πx < 8) and its asymptotic one, out to
        // the 16th zero; windowed by jinc (ewa-lanczos's kernel) and by
        // hann; jinc as a window (ginseng); the piecewise quadratics.
        n("jinc", FilterParams { lobes: Some(16), ..Default::default() }),
        n("jinc", FilterParams { window: Some("jinc".into()), ..Default::default() }),
        n("jinc", FilterParams { window: Some("hann".into()), lobes: Some(4), ..Default::default() }),
        n("ginseng", FilterParams::default()),
        n("mks2013", FilterParams::default()),
        n("mks2021", FilterParams::default()),
    ];
    let mut worst = 0.0f64;
    for f in filters {
        let g = zp_gpu().kernel_values(&f, &xs).unwrap();
        for (&x, &v) in xs.iter().zip(&g) {
            let want = f.eval(f64::from(x));
            // Cubics with large B, C have values up to ~50: relative there.
            let err = (f64::from(v) - want).abs() / want.abs().max(1.0);
            assert!(err <= 2e-6, "{f} at {x:e}: GPU {v:e} vs f64 {want:e}");
            worst = worst.max(err);
        }
    }
    eprintln!("MEASURED GPU kernels vs f64 at the same f32 arguments: worst {worst:e}");
}

fn cpu_engine(p: &Plan, img: Image<f64>) -> Result<Image<f64>, std::convert::Infallible> {
    Ok(nyquist::cpu::resample(p, &img))
}

#[test]
fn streamed_tiles_and_chunks_add_up_to_the_whole_job() {
    // Every edge mode, crops and shifts, up- and downscales, an identity
    // axis, and downscales whose single pixels need more than the budget
    // (chunked): the streamed f64 result equals the whole-image one.
    let input = random_image(300, 210, 41);
    let mut chunked = 0;
    let mut jobs = 0;
    for edge in EdgeMode::ALL {
        for (dst, crop, shift) in [
            ((97, 61), None, (0.0, 0.0)),
            ((450, 320), Some([3.5, -7.25, 280.0, 230.0]), (0.3, -0.6)),
            ((300, 53), None, (0.0, 0.0)),
            ((2, 3), None, (0.0, 0.0)),
            ((1, 1), Some([-40.0, -30.0, 400.0, 300.0]), (0.0, 0.0)),
        ] {
            for filter in [Filter::LANCZOS3, Filter::MITCHELL, Filter::Box] {
                let mut spec = ResizeSpec::new(filter, (300, 210), dst);
                (spec.crop, spec.shift, spec.edge) = (crop, shift, edge);
                let plan = Plan::new(&spec).unwrap();
                let whole = nyquist::cpu::resample(&plan, &input);
                for budget in [300, 3000, 1 << 22] {
                    let budget = stream::Budget::with_pixels(budget);
                    let t = stream::tiling(&plan, budget);
                    chunked += usize::from(t.chunked(&plan));
                    jobs += 1;
                    let out = stream::resample_tiled(&plan, budget, &input, cpu_engine).unwrap();
                    let err = max_abs_diff(&whole, &out);
                    assert!(err <= 1e-12, "{spec:?} {budget:?} ({t:?}): error {err:e}");
                }
            }
        }
    }
    eprintln!("MEASURED streamed f64 vs whole: {chunked} of {jobs} jobs chunked, all within 1e-12");
    assert!(chunked >= 30, "only {chunked} of {jobs} jobs were chunked");
}

#[test]
fn streamed_gpu_tiles_match_the_whole_reference() {
    // Random alpha, and opaque input, whose chunks must still carry alpha
    // (a chunk's weights do not sum to 1). Budgets that chunk one axis only
    // (narrow or short tiles) and both.
    let mut opaque = random_image(300, 210, 43);
    opaque.pixels.iter_mut().for_each(|p| p[3] = 1.0);
    let mut worst = 0.0f64;
    for input in [random_image(300, 210, 43), opaque] {
        let input32 = input.convert::<f32>();
        for (src, dst, budget) in [
            ((300, 210), (150, 105), stream::Budget::with_pixels(5000)),
            ((300, 210), (2, 2), stream::Budget::with_pixels(2000)),
            ((300, 210), (640, 480), stream::Budget::with_pixels(20_000)),
            ((300, 210), (3, 210), stream::Budget { pixels: 1 << 20, taps: 40 }),
            ((300, 210), (300, 2), stream::Budget { pixels: 1 << 20, taps: 40 }),
        ] {
            let plan = Plan::new(&ResizeSpec::new(Filter::LANCZOS3, src, dst)).unwrap();
            assert!(budget.taps == usize::MAX || stream::tiling(&plan, budget).chunked(&plan));
            let whole = nyquist::cpu::resample(&plan, &input);
            let out = stream::resample_tiled(&plan, budget, &input32, |p, img| gpu().run(p, &img)).unwrap();
            let err = max_abs_diff(&whole, &out.convert());
            assert!(err <= 2.0 * f32_bound(&plan), "{dst:?}: error {err:e}");
            worst = worst.max(err);
        }
    }
    eprintln!("MEASURED streamed GPU vs whole f64 (chunked, opaque and not): worst {worst:e}");
}

#[test]
fn streamed_nonfinite_error_names_the_input_pixel() {
    let mut input = random_image(120, 90, 47);
    input.pixels[77 * 120 + 101][2] = f64::INFINITY;
    let mut spec = ResizeSpec::new(Filter::MITCHELL, (120, 90), (40, 30));
    spec.nonfinite = nyquist::plan::NonFinite::Error;
    let plan = Plan::new(&spec).unwrap();
    match stream::resample_tiled(&plan, stream::Budget::with_pixels(500), &input, cpu_engine) {
        Err(stream::StreamError::NonFinite(x, y)) => assert_eq!((x, y), (101, 77)),
        other => panic!("expected a non-finite refusal, got {:?}", other.map(|_| ())),
    }
}

/// The procedural input of the bounded-memory test: premultiplied, neither
/// grey nor opaque (all four channels run), exact in f32 and f64.
fn huge_pixel(x: usize, y: usize) -> [f32; 4] {
    let h = (x as u32).wrapping_mul(0x9E37_79B1) ^ (y as u32).wrapping_mul(0x85EB_CA77);
    let v = ((h >> 16) & 0xFF) as f32 / 255.0;
    let a = 0.25 + ((x + 3 * y) % 64) as f32 / 84.0;
    [v * a, (1.0 - v) * a, 0.5 * a, a]
}

/// Peak resident memory of this process (VmHWM), in MiB.
fn peak_rss_mib() -> f64 {
    common::status_mib("VmHWM")
}

#[test]
#[ignore = "run in a process of its own by a_multi_gigabyte_rgba_f32_image_streams_in_bounded_memory"]
fn huge_streaming_child() {
    use std::cell::RefCell;
    // 20000² is 6.4 GB as RGBA f32 (NYQUIST_LONG_TESTS=1); CI's 10000² is
    // 1.6 GB, still past the peak bound, so it too cannot be held whole.
    let n = common::long_or(20_000, 10_000);
    for (name, dst) in
        [(format!("{n}² -> {}²", n / 2), (n / 2, n / 2)), (format!("{}x in both axes, {n}² -> 2²", n / 2), (2, 2))]
    {
        let started = std::time::Instant::now();
        let plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (n, n), dst)).unwrap();
        let budget = stream::Budget::DEFAULT;
        let t = stream::tiling(&plan, budget);
        // The f64 twin runs every chunk the GPU runs, and their sums are
        // compared tile by tile; nothing of the image is ever held whole.
        let cpu_tile: RefCell<Option<(Image<f64>, f64)>> = RefCell::new(None);
        let (mut worst, mut worst_bound, mut tiles) = (0.0f64, 0.0f64, 0usize);
        stream::resample_streamed(
            &plan,
            budget,
            |y, xs, px: &mut Vec<[f32; 4]>| {
                px.extend(xs.map(|x| huge_pixel(x, y)));
                Ok(())
            },
            |p, img: Image<f32>| {
                let cpu = nyquist::cpu::resample(p, &img.convert());
                // Each chunk's bound, plus one f32 rounding of the running sum.
                let bound = f32_bound(p) + 2f64.powi(-22);
                let mut acc = cpu_tile.borrow_mut();
                *acc = Some(match acc.take() {
                    None => (cpu, bound),
                    Some((mut a, b)) => {
                        a.pixels.iter_mut().zip(&cpu.pixels).for_each(|(p, q)| (0..4).for_each(|c| p[c] += q[c]));
                        (a, b + bound)
                    }
                });
                gpu().run(p, &img)
            },
            |_, _, tile: Image<f32>| {
                let (cpu, bound) = cpu_tile.borrow_mut().take().expect("a tile ran");
                let err = max_abs_diff(&cpu, &tile.convert());
                assert!(err <= bound, "{name}: error {err:e} > {bound:e}");
                (worst, worst_bound, tiles) = (worst.max(err), worst_bound.max(bound), tiles + 1);
                Ok(())
            },
        )
        .unwrap();
        eprintln!(
            "MEASURED {name}: {tiles} tiles ({t:?}), worst error {worst:e} (bound {worst_bound:e}), {:.1} s",
            started.elapsed().as_secs_f64()
        );
    }
    eprintln!("MEASURED peak resident memory {:.0} MiB", peak_rss_mib());
}

/// The bound the test asserts on the child's peak resident memory: the
/// budget's buffers (64 MiB each, a few copies in f32 and f64), the
/// device's copies, and the driver. The image itself is 1.6 GB (6.4 GB in
/// the long run).
const HUGE_PEAK_MIB: f64 = 1024.0;

#[test]
fn a_multi_gigabyte_rgba_f32_image_streams_in_bounded_memory() {
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["huge_streaming_child", "--exact", "--ignored", "--nocapture", "--test-threads=1"])
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the streaming child failed:\n{log}");
    for line in log.lines().filter(|l| l.starts_with("MEASURED")) {
        eprintln!("{line}");
    }
    let peak: f64 = log
        .lines()
        .find_map(|l| l.strip_prefix("MEASURED peak resident memory "))
        .and_then(|v| v.trim_end_matches(" MiB").parse().ok())
        .expect("the child reports its peak");
    assert!(peak <= HUGE_PEAK_MIB, "peak resident memory {peak} MiB > {HUGE_PEAK_MIB} MiB");
}

#[test]
#[ignore = "run in a process of its own by a_96_megapixel_rgb_image_resizes_in_memory_near_its_stored_size"]
fn big_stored_child() {
    use nyquist::image_io::{Layout, Light};
    use nyquist::resize::{resize_stored, Engine};
    // The device, its pipelines and tables first: the base the image adds to.
    let small =
        image::DynamicImage::ImageRgb8(image::RgbImage::from_fn(400, 300, |x, y| image::Rgb([x as u8, y as u8, 7])));
    let plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (400, 300), (100, 75))).unwrap();
    let layout = Layout::of(&small);
    resize_stored(&small, &plan, Light::Linear, layout, Engine::Gpu(gpu())).unwrap();
    let base = common::status_mib("VmRSS");
    let (w, h) = (12_000u32, 8_000u32);
    let img = image::DynamicImage::ImageRgb8(image::RgbImage::from_fn(w, h, |x, y| {
        let [r, g, b, _] = huge_pixel(x as usize, y as usize);
        image::Rgb([(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8])
    }));
    let stored = img.as_bytes().len() as f64 / (1 << 20) as f64;
    let plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (w as usize, h as usize), (3000, 2000))).unwrap();
    let started = std::time::Instant::now();
    let out = resize_stored(&img, &plan, Light::Linear, layout, Engine::Gpu(gpu())).unwrap();
    assert_eq!((out.width(), out.height()), (3000, 2000));
    eprintln!(
        "MEASURED 12000x8000 RGB8 -> 3000x2000 in {:.1} s: stored {stored:.0} MiB, base {base:.0} MiB, peak {:.0} MiB",
        started.elapsed().as_secs_f64(),
        peak_rss_mib()
    );
}

#[test]
fn a_96_megapixel_rgb_image_resizes_in_memory_near_its_stored_size() {
    // The case: 288 MB stored, resized to 25 %. The device path
    // runs it in bands (resize::band_rows), so the job adds at most half
    // the stored size on top of the image and the process's base.
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["big_stored_child", "--exact", "--ignored", "--nocapture", "--test-threads=1"])
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the child failed:\n{log}");
    let line = log.lines().find(|l| l.starts_with("MEASURED 12000x8000")).expect("the child reports");
    eprintln!("{line}");
    let num = |key: &str| -> f64 {
        let rest = &line[line.find(key).unwrap() + key.len()..];
        rest.trim_start().split(' ').next().unwrap().parse().unwrap()
    };
    let (stored, base, peak) = (num("stored"), num("base"), num("peak"));
    assert!(peak - base <= 1.5 * stored, "peak {peak} MiB over a base of {base} MiB: more than 1.5x {stored} MiB");
}
