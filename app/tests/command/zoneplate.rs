//! The zone plate: the exact reference against closed form and brute
//! force, the GPU against its CPU twin on the same samples, convergence with
//! spp, adaptive sampling, and bad input.

use crate::common;

use nyquist::cpu::zoneplate::{render, RenderSpec, Spp};
use nyquist::filter::{Filter, FilterParams};
use nyquist::gpu::GpuZonePlate;
use nyquist::zoneplate::exact::{exact_plane, integrals_1d, kernel_integral, Method};
use nyquist::zoneplate::pattern::Pattern;
use nyquist::zoneplate::{Plane, ZonePlate};

fn gpu_zp() -> &'static GpuZonePlate {
    static G: std::sync::OnceLock<GpuZonePlate> = std::sync::OnceLock::new();
    G.get_or_init(|| GpuZonePlate::new(common::gpu().context()))
}

fn filters() -> Vec<Filter> {
    let n = |s: &str| Filter::from_name(s, &FilterParams::default()).unwrap();
    vec![
        Filter::Box,
        Filter::Gaussian { sigma: 0.5 },
        Filter::MITCHELL,
        Filter::LANCZOS3,
        Filter::Triangle,
        n("kaiser"),
        n("hann"),
        n("blackman"),
        n("welch"),
        n("hamming"),
        Filter::Sinc { lobes: 2 },
        Filter::CATMULL_ROM,
        n("jinc"),
        Filter::from_name("jinc", &FilterParams { window: Some("jinc".into()), ..FilterParams::default() }).unwrap(),
        n("ginseng"),
        n("mks2013"),
        n("mks2021"),
    ]
}

/// Writes both renders and their difference under target/ and returns where.
fn dump(name: &str, cpu: &Plane, gpu: &Plane) -> std::path::PathBuf {
    let img = |p: &Plane| {
        nyquist::image::Image::from_fn(p.width, p.height, |x, y| {
            let v = p.data[y * p.width + x];
            [v, v, v, 1.0]
        })
    };
    common::dump_failure(name, &img(cpu), &img(gpu))
}

/// GPU against twin. Both use the same samples and the exact integer phase;
/// the GPU differs by its f32 arithmetic: the turn fraction rounded to f32
/// (≤ 2⁻²⁶ turns, 1e-7 rad), the sine polynomial (< 1e-9), the kernel
/// weights (relative 2⁻²⁴) and the sums, which run per cell and then over
/// cells, so about (spp + cells)·2⁻²⁴ relative: under 4e-6 for every case
/// here. Bound: 1e-5 (the project's stated GPU-vs-twin bound), 1e-4 far
/// off-centre.
fn twin_check(name: &str, spec: &RenderSpec<'_>, bound: f64) {
    let (c, cs) = render(spec);
    let (g, gs) = gpu_zp().render(spec).unwrap();
    let err = c.max_abs_diff(&g);
    if err > bound {
        let dir = dump(name, &c, &g);
        panic!("{name}: GPU vs twin {err:e} > {bound:e} (images in {})", dir.display());
    }
    assert_eq!(cs.guarded, gs.guarded, "{name}: guarded pixels");
    assert_eq!(cs.samples, gs.samples, "{name}: samples");
}

#[test]
fn gpu_matches_cpu_twin_past_lavapipes_loop_limit() {
    // llvmpipe stops an invocation's loops after 65535 iterations; each of
    // these needs more (cells × spp × inner loops), so the gather must be
    // split into chunks for the GPU to agree.
    let n = |s: &str, p: FilterParams| Filter::from_name(s, &p).unwrap();
    for (f, pattern, spp, w) in [
        (n("kaiser", FilterParams::default()), Pattern::Jitter, 64u32, 12usize),
        (Filter::LANCZOS3, Pattern::Jitter, 4096, 3),
        (Filter::Box, Pattern::Sobol, 9832, 1),
        (n("lanczos", FilterParams { lobes: Some(64), ..Default::default() }), Pattern::Jitter, 4, 3),
        (Filter::MITCHELL, Pattern::Sobol, 2704, 3),
    ] {
        let spec =
            RenderSpec { plate: ZonePlate::new(w, w).unwrap(), filter: f, pattern, seed: 1, spp: Spp::Uniform(spp) };
        twin_check(&format!("loops-{f}-{pattern:?}-{spp}"), &spec, 1e-5);
    }
}

#[test]
fn gpu_matches_cpu_twin_on_the_centred_plate() {
    let zp = ZonePlate::new(48, 40).unwrap();
    for filter in filters() {
        for pattern in [Pattern::Grid, Pattern::Jitter, Pattern::Sobol] {
            let spec = RenderSpec { plate: zp, filter, pattern, seed: 5, spp: Spp::Uniform(4) };
            twin_check(&format!("centred-{filter}-{pattern:?}"), &spec, 1e-5);
        }
    }
}

#[test]
fn gpu_matches_cpu_twin_far_off_centre() {
    let zp = ZonePlate::with(256, 256, 0.001, Some((20000.0, 20000.0))).unwrap();
    for pattern in [Pattern::Grid, Pattern::Jitter, Pattern::Sobol] {
        let spec = RenderSpec { plate: zp, filter: Filter::Box, pattern, seed: 1, spp: Spp::Uniform(16) };
        twin_check(&format!("far-{pattern:?}"), &spec, 1e-4);
    }
}

#[test]
fn a_resolved_plate_far_from_its_centre_matches_the_exact_reference() {
    // 28000 px out the phase is 24000 rad but the local frequency, 0.27
    // cycles/px, is resolved: a 16-spp render must track the exact values
    // (the jitter model predicts RMSE 1.1e-2). A phase error of 0.1 rad
    // alone would add about 0.035.
    let zp = ZonePlate::with(64, 64, 3e-5, Some((20000.0, 20000.0))).unwrap();
    let exact = exact_plane(&zp, &Filter::Box, Method::Best);
    let spec = RenderSpec { plate: zp, filter: Filter::Box, pattern: Pattern::Jitter, seed: 2, spp: Spp::Uniform(16) };
    let (g, _) = gpu_zp().render(&spec).unwrap();
    let e = g.rmse(&exact);
    assert!(e <= 0.02, "RMSE vs exact {e:e}");
}

/// Split RMSE (all, inside, outside the Nyquist radius).
fn split(zp: &ZonePlate, a: &Plane, b: &Plane) -> (f64, f64, f64) {
    let (cx, cy) = zp.centre();
    let rn = zp.nyquist_radius();
    let inside = |x: usize, y: usize| (x as f64 + 0.5 - cx).hypot(y as f64 + 0.5 - cy) <= rn;
    (a.rmse(b), a.rmse_where(b, inside), a.rmse_where(b, |x, y| !inside(x, y)))
}

#[test]
fn general_quadrature_on_the_box_matches_the_fresnel_closed_form() {
    // Both are f64; they differ by the rounding of sin(k·u²), whose
    // argument errs by about k·u²·2⁻⁵³, by the closed form's difference of
    // two Fresnel values scaled by √(π/2k) (cancellation when k is tiny),
    // and by GL16's error on panels of at most 1 rad (far below 1e-15).
    // Bound: 1e-12 + 8·k·(|d|+1)²·2⁻⁵³ + 4·√(π/2k)·2⁻⁵².
    let mut worst = 0.0f64;
    for k in [1e-9, 1e-3, std::f64::consts::PI / 512.0, 0.1, 1.0, 10.0] {
        for d in [0.0, 0.3, -5.5, 100.25, 2000.5, -20000.75] {
            let (qs, qc) = integrals_1d(&Filter::Box, k, d, Method::Quadrature);
            let (fs, fc) = integrals_1d(&Filter::Box, k, d, Method::Best);
            let bound = 1e-12
                + 8.0 * k * (d.abs() + 1.0).powi(2) * f64::EPSILON / 2.0
                + 4.0 * (std::f64::consts::PI / (2.0 * k)).sqrt() * f64::EPSILON;
            let err = (qs - fs).abs().max((qc - fc).abs());
            assert!(err <= bound, "k={k} d={d}: quadrature ({qs}, {qc}) vs Fresnel ({fs}, {fc}): {err:e} > {bound:e}");
            worst = worst.max(err / bound);
        }
    }
    eprintln!("worst quadrature/Fresnel difference: {worst:.3} of the bound");
}

/// The plate integrated by brute force: the midpoint rule with n×n points
/// per pixel over the kernel's support, self-normalised.
fn brute_force(zp: &ZonePlate, filter: &Filter, n: usize) -> Plane {
    let r = filter.support();
    let h = 1.0 / n as f64;
    let steps = (2.0 * r * n as f64).round() as usize;
    let mut data = Vec::new();
    for j in 0..zp.height {
        for i in 0..zp.width {
            let (px, py) = (i as f64 + 0.5, j as f64 + 0.5);
            let k: Vec<f64> = (0..steps).map(|s| filter.eval(-r + (s as f64 + 0.5) * h)).collect();
            let (mut sw, mut swz) = (0.0, 0.0);
            for (b, kb) in k.iter().enumerate() {
                let y = py - r + (b as f64 + 0.5) * h;
                for (a, ka) in k.iter().enumerate() {
                    let w = ka * kb;
                    if w != 0.0 {
                        sw += w;
                        swz += w * zp.z(px - r + (a as f64 + 0.5) * h, y);
                    }
                }
            }
            data.push(swz / sw);
        }
    }
    Plane { width: zp.width, height: zp.height, data }
}

#[test]
fn exact_reference_matches_brute_force_supersampling_for_every_kernel() {
    // Every kernel here is smooth between knots that fall on the brute
    // force's cell boundaries, so the midpoint rule's error expands in even
    // powers of h and Richardson's (4·B(h/2) − B(h))/3 leaves O(h⁴): with
    // h = 1/64 that is ~1e-8 for this plate's derivatives. Bound: 2e-6.
    let zp = ZonePlate::with(6, 6, std::f64::consts::PI / 12.0, None).unwrap();
    for filter in filters() {
        let exact = exact_plane(&zp, &filter, Method::Best);
        let (b1, b2) = (brute_force(&zp, &filter, 32), brute_force(&zp, &filter, 64));
        let rich =
            Plane { data: b1.data.iter().zip(&b2.data).map(|(a, b)| (4.0 * b - a) / 3.0).collect(), ..b1.clone() };
        let err = exact.max_abs_diff(&rich);
        eprintln!(
            "{filter}: exact vs brute force {err:.2e} (plain midpoint at h=1/64: {:.2e})",
            exact.max_abs_diff(&b2)
        );
        // Unwindowed jinc stops at its third zero, 3.2383, with a kink off
        // the brute force's cells: there its error is O(h²) (4.2e-6 seen),
        // the exact quadrature's panels end at the kink.
        let bound = if matches!(filter, Filter::Jinc { window: None, .. }) { 1e-5 } else { 2e-6 };
        assert!(err <= bound, "{filter}: exact vs brute force {err:e}");
    }
}

#[test]
fn kernels_integrate_as_documented() {
    let n = |s: &str| kernel_integral(&Filter::from_name(s, &FilterParams::default()).unwrap());
    assert!((n("lanczos3") - 0.9971).abs() < 1e-4, "lanczos3 {}", n("lanczos3"));
    assert!((n("sinc") - 1.066).abs() < 1e-3, "sinc3 {}", n("sinc"));
    assert!((n("box") - 1.0).abs() < 1e-14 && (n("mitchell") - 1.0).abs() < 1e-14);
}

#[test]
fn rmse_falls_as_spp_rises_for_every_pattern_inside_and_outside_nyquist() {
    let zp = ZonePlate::new(128, 128).unwrap();
    let exact = exact_plane(&zp, &Filter::Box, Method::Best);
    for pattern in [Pattern::Grid, Pattern::Jitter, Pattern::Sobol] {
        let mut prev: Option<(f64, f64, f64)> = None;
        for spp in [1, 4, 16, 64] {
            let spec = RenderSpec { plate: zp, filter: Filter::Box, pattern, seed: 3, spp: Spp::Uniform(spp) };
            let (g, _) = gpu_zp().render(&spec).unwrap();
            let e = split(&zp, &g, &exact);
            eprintln!("{pattern:?} spp {spp:>2}: RMSE {:.3e} inside {:.3e} outside {:.3e}", e.0, e.1, e.2);
            if let Some(p) = prev {
                assert!(e.0 < p.0 && e.1 < p.1 && e.2 < p.2, "{pattern:?} spp {spp}: {e:?} after {p:?}");
            }
            prev = Some(e);
        }
    }
}

#[test]
fn adaptive_sampling_meets_its_target_with_fewer_samples_than_uniform() {
    use nyquist::zoneplate::adaptive::spp_map;
    for (zp, filter, target) in [
        (ZonePlate::new(256, 256).unwrap(), Filter::Box, 0.01),
        (ZonePlate::with(256, 256, 0.004, None).unwrap(), Filter::Box, 0.01),
        (ZonePlate::new(128, 128).unwrap(), Filter::Gaussian { sigma: 0.5 }, 0.005),
    ] {
        let exact = exact_plane(&zp, &filter, Method::Best);
        let map = spp_map(&zp, &filter, target);
        let spec = RenderSpec { plate: zp, filter, pattern: Pattern::Jitter, seed: 0, spp: Spp::Map(&map) };
        let (a, _) = gpu_zp().render(&spec).unwrap();
        let err = a.rmse(&exact);
        let used = map.total_in_image(zp.width, zp.height);
        assert!(err <= target, "{filter} k={}: adaptive RMSE {err:e} misses {target}", zp.k);
        // The smallest uniform square rate with an error at most as small.
        let uniform = (1..=64u32)
            .map(|n| n * n)
            .find(|&n| {
                let (u, _) = gpu_zp().render(&RenderSpec { spp: Spp::Uniform(n), ..spec }).unwrap();
                u.rmse(&exact) <= err
            })
            .expect("some uniform rate reaches it");
        let uniform_samples = u64::from(uniform) * (zp.width * zp.height) as u64;
        eprintln!("{filter} k={:.4}: adaptive {used} samples, RMSE {err:.3e}; uniform needs {uniform} spp = {uniform_samples}", zp.k);
        assert!(used < uniform_samples, "adaptive {used} vs uniform {uniform_samples}");
    }
}

#[test]
fn the_phase_stays_exact_at_the_edges_of_the_range() {
    // A corner window of a 16384² plate, k = 1e-9 (nearly constant), and a
    // plate far past Nyquist everywhere (centre 1400 px away, k = 0.01:
    // at least 4 cycles per pixel).
    for (name, zp, bound) in [
        (
            "16384² corner",
            ZonePlate::with(96, 96, std::f64::consts::PI / 16384.0, Some((-8064.0, -8064.0))).unwrap(),
            1e-4,
        ),
        // 20000 px out, k = 1e-9 still turns the phase by 0.8 rad.
        ("k=1e-9", ZonePlate::with(64, 64, 1e-9, Some((-20000.0, -20000.0))).unwrap(), 1e-5),
        ("past Nyquist", ZonePlate::with(64, 64, 0.01, Some((-1000.0, -1000.0))).unwrap(), 1e-4),
    ] {
        let spec =
            RenderSpec { plate: zp, filter: Filter::Box, pattern: Pattern::Jitter, seed: 9, spp: Spp::Uniform(16) };
        let (c, _) = render(&spec);
        let (g, _) = gpu_zp().render(&spec).unwrap();
        let exact = exact_plane(&zp, &Filter::Box, Method::Best);
        let err = c.max_abs_diff(&g);
        assert!(err <= bound, "{name}: GPU vs twin {err:e}");
        let (ec, eg) = (c.rmse(&exact), g.rmse(&exact));
        eprintln!("{name}: GPU vs twin {err:.2e}; RMSE vs exact: twin {ec:.3e}, GPU {eg:.3e}");
        assert!((ec - eg).abs() <= 1e-5, "{name}: the GPU's error differs from the twin's");
    }
}

#[test]
fn patterns_are_deterministic_for_a_seed() {
    let zp = ZonePlate::new(32, 32).unwrap();
    for pattern in [Pattern::Jitter, Pattern::Sobol] {
        let at = |seed| {
            gpu_zp()
                .render(&RenderSpec { plate: zp, filter: Filter::Box, pattern, seed, spp: Spp::Uniform(4) })
                .unwrap()
                .0
        };
        assert_eq!(at(1), at(1), "{pattern:?}");
        assert_ne!(at(1), at(2), "{pattern:?}");
    }
}

fn nyquist(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_nyquist")).args(args).output().unwrap()
}

#[test]
fn zoneplate_bad_input_gets_a_clear_usage_error() {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let out = d.path().join("zp.png");
    let o = out.to_str().unwrap();
    for (args, needle) in [
        (vec!["--size", "0x10"], "size"),
        (vec!["--size", "65536x65536"], "size"),
        (vec!["--k", "0"], "--k"),
        (vec!["--k", "-1"], "--k"),
        (vec!["--k", "nan"], "--k"),
        (vec!["--k", "inf"], "--k"),
        (vec!["--spp", "0"], "--spp"),
        (vec!["--pattern", "halton"], "unknown pattern"),
        (vec!["--pattern", "grid", "--spp", "5"], "square"),
        (vec!["--adaptive", "--pattern", "sobol"], "jitter"),
        (vec!["--center", "1e9,0"], "--center"),
        (vec!["--k", "1e-320"], "--k"),
        (vec!["--k", "1e7"], "--k"),
        (vec!["--filter", "nope"], "unknown filter"),
    ] {
        let mut a = vec!["zoneplate", "-o", o];
        a.extend(args.iter());
        let r = nyquist(&a);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: '{needle}' not in {err}");
        assert!(!err.contains("panicked"));
        assert!(!out.exists(), "{args:?} wrote a file");
    }
}

#[test]
fn zoneplate_writes_stored_values() {
    let d = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (png, exr, p16) = (d.path().join("e.png"), d.path().join("e.exr"), d.path().join("e16.png"));
    for (p, extra) in [(&png, vec![]), (&exr, vec![]), (&p16, vec!["--bits", "16"])] {
        let mut a = vec!["zoneplate", "-o", p.to_str().unwrap(), "--size", "40x30", "--exact", "-q"];
        a.extend(extra.iter());
        assert!(nyquist(&a).status.success());
    }
    let zp = ZonePlate::new(40, 30).unwrap();
    let exact = exact_plane(&zp, &Filter::Box, Method::Best);
    let g8 = image::open(&png).unwrap().into_luma8();
    let g16 = image::open(&p16).unwrap().into_luma16();
    let f = image::open(&exr).unwrap().into_rgb32f();
    for (i, v) in exact.data.iter().enumerate() {
        let (x, y) = ((i % 40) as u32, (i / 40) as u32);
        assert_eq!(g8.get_pixel(x, y)[0], (v * 255.0).round() as u8);
        assert_eq!(g16.get_pixel(x, y)[0], (v * 65535.0).round() as u16);
        assert!((f64::from(f.get_pixel(x, y)[0]) - v).abs() < 1e-7);
    }
}
