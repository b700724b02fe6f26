//! Stiff and extreme cases (issue 5), the ones nyquist already answers:
//! each either agrees with the f64 reference to a stated bound or is
//! refused with a typed error. Still to come: non-finite input policies,
//! 20000² images in bounded memory, property tests and fuzzing.

mod common;

use common::{gpu, max_abs_diff, random_image};
use nyquist::cpu::zoneplate::{render, RenderSpec, Spp};
use nyquist::filter::{sinc, Filter, FilterParams, Window};
use nyquist::gpu::GpuZonePlate;
use nyquist::image::Image;
use nyquist::plan::{Plan, PlanError, ResizeSpec};
use nyquist::zoneplate::pattern::Pattern;
use nyquist::zoneplate::ZonePlate;
use nyquist::EdgeMode;

fn zp_gpu() -> &'static GpuZonePlate {
    static G: std::sync::OnceLock<GpuZonePlate> = std::sync::OnceLock::new();
    G.get_or_init(|| GpuZonePlate::new(gpu().context()))
}

/// The f32 bound of a plan: n·2⁻²⁴·Σ|wᵢxᵢ| per pass with |x| ≤ 1, i.e. the
/// product of the two axes' largest row L1 norms times their tap counts,
/// with a factor 4 for the weights' own rounding and the intermediate.
fn f32_bound(plan: &Plan) -> f64 {
    let l1 = |t: &nyquist::weights::WeightTable| {
        (0..t.n_out()).map(|i| t.row_weights(i).iter().map(|w| w.abs()).sum::<f64>()).fold(0.0, f64::max)
    };
    let n = (plan.h.max_taps() + plan.v.max_taps()) as f64;
    4.0 * n * 2f64.powi(-24) * l1(&plan.h) * l1(&plan.v)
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
    for n in 1..20 {
        for x in [f64::from((n as f32) - 1e-7 * n as f32), f64::from((n as f32) + 1e-7 * n as f32)] {
            let want = (std::f64::consts::PI * x).sin() / (std::f64::consts::PI * x);
            assert!((sinc(x) - want).abs() < 1e-12, "sinc({x})");
        }
    }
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
    }
}

#[test]
fn extreme_cubics_never_divide_by_zero_and_match_the_reference() {
    let vals = [-2.0, 0.0, 1.0 / 3.0, 1.0, 5.0, 10.0];
    let input = random_image(23, 17, 3).convert::<f32>().convert::<f64>();
    let mut guarded = 0;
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
            }
        }
    }
    eprintln!("{guarded} rows guarded over the 108 extreme-cubic jobs");
}

#[test]
fn extreme_scale_factors_agree_with_the_reference() {
    type Size = (usize, usize);
    let cases: Vec<(&str, Size, Size)> = vec![
        ("strip 100000x1 -> 10x1", (100_000, 1), (10, 1)),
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
        }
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
    let (cpu_shift, _) = run(0.0, far);
    let (cpu_shift_near, _) = run(0.0, near);
    assert!(max_abs_diff(&cpu_shift, &cpu_shift_near) < 1e-9, "a far shift loses its sub-pixel part");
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
    let out = resize_stored(&step, &plan, Light::Srgb, layout, Engine::Gpu(gpu())).unwrap().into_rgb8();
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
        for light in [Light::Linear, Light::Srgb] {
            let out = resize_stored(img, &plan, light, layout, Engine::Gpu(gpu())).unwrap();
            assert_eq!(out.as_bytes(), img.as_bytes(), "{layout:?} {light:?}: round trip at scale 1");
        }
    }
}
